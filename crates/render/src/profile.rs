//! A profile along a flight path: stacked panels against the distance flown.
//!
//! Each panel ([`ProfilePanel`]) is one quantity (altitude, SINR or loss, energy left, ...) drawn
//! as a line over the same x axis, the distance flown from `O` in metres, so that a pilot reads
//! at a glance where the path climbs, where the link is weak and how much battery is left. Panels
//! are stacked top to bottom in the given order, each with its own y axis and label; the title is
//! above the first.
//!
//! SVG contract (used by the tests): each panel's line is one `<polyline>` whose `stroke` is the
//! panel's colour from [`PROFILE_PALETTE`] (cycled), with one vertex per point.
//!
//! A panel may have the ground under it ([`ProfileGround`], e.g. the terrain under an altitude
//! line above mean sea level): a filled area from the panel's bottom up to the ground line, in
//! [`GROUND_FILL`], drawn before the panel's line, its top one `<polyline>` stroked
//! [`GROUND_LINE`].

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::colour::Rgb;
use crate::map::check_text;
use crate::output::{check_size, drawing_err, font, render, tick_label, Painter};
use crate::{Format, RenderError};

/// Panel line colours, in order (Okabe-Ito: blue, vermillion, bluish green, reddish purple).
pub const PROFILE_PALETTE: [Rgb; 4] = [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167)];

/// Fill of the ground under a panel (a soil brown).
pub const GROUND_FILL: Rgb = (205, 186, 150);
/// Line on top of the ground.
pub const GROUND_LINE: Rgb = (120, 90, 50);

/// The ground under one panel: heights at distances along the path (sampled as finely as the
/// caller likes, independently of the panel's points).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ProfileGround {
    /// The panel it is drawn in (index into [`Profile::panels`]).
    pub panel: usize,
    /// Distance flown from `O`, metres, non-decreasing.
    pub distance_m: Vec<f64>,
    /// The ground's height at each distance, in the panel's unit.
    pub height_m: Vec<f64>,
}

/// One panel: a quantity against the distance flown.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct ProfilePanel {
    /// y axis label with its unit, e.g. `"altitude (m)"`, `"SINR (dB)"`, `"energy left (Wh)"`.
    pub y_label: String,
    /// The value at each of [`Profile::distance_m`]; `None` where it has none (e.g. no link),
    /// which breaks the line.
    pub values: Vec<Option<f64>>,
    /// y range; `None`: the values' min..max with 5 % padding.
    pub y_range: Option<(f64, f64)>,
}

/// A profile: distances along the path and one panel per quantity.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Profile {
    /// Title above the panels.
    pub title: String,
    /// Distance flown from `O` at each point, metres, non-decreasing.
    pub distance_m: Vec<f64>,
    /// The panels, top to bottom (at least one).
    pub panels: Vec<ProfilePanel>,
    /// The ground under a panel, if any.
    pub ground: Option<ProfileGround>,
}

fn invalid(field: String, reason: String) -> RenderError {
    RenderError::InvalidInput { field, reason }
}

fn validate(p: &Profile) -> Result<(), RenderError> {
    check_text("title", &p.title)?;
    if p.panels.is_empty() {
        return Err(invalid(
            "panels".into(),
            "at least one panel is needed".into(),
        ));
    }
    for (i, d) in p.distance_m.iter().enumerate() {
        if !d.is_finite() || (i > 0 && *d < p.distance_m[i - 1]) {
            return Err(invalid(
                format!("distance_m[{i}]"),
                format!("must be finite and non-decreasing, got {d}"),
            ));
        }
    }
    for (k, panel) in p.panels.iter().enumerate() {
        check_text(&format!("panels[{k}].y_label"), &panel.y_label)?;
        if panel.values.len() != p.distance_m.len() {
            return Err(invalid(
                format!("panels[{k}].values"),
                format!(
                    "{} values for {} distances",
                    panel.values.len(),
                    p.distance_m.len()
                ),
            ));
        }
        if let Some(v) = panel.values.iter().flatten().find(|v| !v.is_finite()) {
            return Err(invalid(
                format!("panels[{k}].values"),
                format!("must be finite (use None for no value), got {v}"),
            ));
        }
        if let Some((lo, hi)) = panel.y_range {
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(invalid(
                    format!("panels[{k}].y_range"),
                    format!("must be finite with low < high, got ({lo}, {hi})"),
                ));
            }
        }
    }
    if let Some(g) = &p.ground {
        if g.panel >= p.panels.len() {
            return Err(invalid(
                "ground.panel".into(),
                format!("{} is not a panel (there are {})", g.panel, p.panels.len()),
            ));
        }
        if g.height_m.len() != g.distance_m.len() {
            return Err(invalid(
                "ground.height_m".into(),
                format!(
                    "{} heights for {} distances",
                    g.height_m.len(),
                    g.distance_m.len()
                ),
            ));
        }
        for (i, d) in g.distance_m.iter().enumerate() {
            if !d.is_finite() || (i > 0 && *d < g.distance_m[i - 1]) {
                return Err(invalid(
                    format!("ground.distance_m[{i}]"),
                    format!("must be finite and non-decreasing, got {d}"),
                ));
            }
        }
        if let Some(h) = g.height_m.iter().find(|h| !h.is_finite()) {
            return Err(invalid(
                "ground.height_m".into(),
                format!("must be finite, got {h}"),
            ));
        }
    }
    Ok(())
}

/// min..max padded by 5 % (1 each way when flat, (0, 1) when empty).
fn padded(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        (0.0, 1.0)
    } else if lo == hi {
        (lo - 1.0, hi + 1.0)
    } else {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

/// Draws `profile` as a PNG or SVG picture of `width_px` x `height_px`.
///
/// # Errors
/// Invalid input ([`RenderError::InvalidInput`] naming the field: no panel, distances not finite or
/// decreasing, values not one per distance or not finite, a bad `y_range`), a size under 300 px
/// wide or under 120 px per panel ([`RenderError::BadSize`]), or a failure of the drawing or
/// encoding library.
pub fn render_profile(
    profile: &Profile,
    format: Format,
    width_px: u32,
    height_px: u32,
) -> Result<Vec<u8>, RenderError> {
    validate(profile)?;
    let min_h = 60 + 120 * profile.panels.len() as u32;
    check_size(width_px, height_px, (300, min_h))?;
    render(&ProfilePainter { profile }, format, width_px, height_px)
}

struct ProfilePainter<'a> {
    profile: &'a Profile,
}

impl Painter for ProfilePainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), RenderError> {
        let p = self.profile;
        let root = root.titled(&p.title, font(18)).map_err(drawing_err)?;
        let panels = root.split_evenly((p.panels.len(), 1));
        let xr = padded(p.distance_m.iter().copied());
        let xr = (xr.0.max(0.0), xr.1);
        let last = p.panels.len() - 1;
        for (k, (panel, area)) in p.panels.iter().zip(&panels).enumerate() {
            let ground = p.ground.as_ref().filter(|g| g.panel == k);
            let yr = panel.y_range.unwrap_or_else(|| {
                padded(
                    panel
                        .values
                        .iter()
                        .flatten()
                        .chain(ground.iter().flat_map(|g| &g.height_m))
                        .copied(),
                )
            });
            let mut ctx = ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(if k == last { 44 } else { 24 })
                .y_label_area_size(76)
                .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
                .map_err(drawing_err)?;
            let fx = |v: &f64| tick_label(*v, xr.1 - xr.0);
            let fy = |v: &f64| tick_label(*v, yr.1 - yr.0);
            let mut mesh = ctx.configure_mesh();
            mesh.y_desc(panel.y_label.as_str())
                .label_style(font(12))
                .axis_desc_style(font(14))
                .light_line_style(RGBColor(235, 235, 235))
                .bold_line_style(RGBColor(210, 210, 210))
                .x_label_formatter(&fx)
                .y_label_formatter(&fy)
                .y_labels(5);
            if k == last {
                mesh.x_desc("distance flown (m)");
            }
            mesh.draw().map_err(drawing_err)?;
            if let Some(g) = ground {
                let (r, gr, b) = GROUND_FILL;
                let (lr, lg, lb) = GROUND_LINE;
                let top: Vec<(f64, f64)> = g
                    .distance_m
                    .iter()
                    .zip(&g.height_m)
                    .map(|(&d, &h)| (d, h.clamp(yr.0, yr.1)))
                    .collect();
                if let (Some(first), Some(last)) = (top.first(), top.last()) {
                    let mut area = top.clone();
                    area.push((last.0, yr.0));
                    area.push((first.0, yr.0));
                    ctx.draw_series(std::iter::once(Polygon::new(
                        area,
                        RGBColor(r, gr, b).filled(),
                    )))
                    .map_err(drawing_err)?;
                }
                ctx.draw_series(LineSeries::new(top, RGBColor(lr, lg, lb).stroke_width(1)))
                    .map_err(drawing_err)?;
            }
            let (r, g, b) = PROFILE_PALETTE[k % PROFILE_PALETTE.len()];
            let colour = RGBColor(r, g, b);
            // One polyline per run of points with values.
            let mut run: Vec<(f64, f64)> = Vec::new();
            let mut flush = |run: &mut Vec<(f64, f64)>| -> Result<(), RenderError> {
                if !run.is_empty() {
                    ctx.draw_series(LineSeries::new(run.drain(..), colour.stroke_width(2)))
                        .map_err(drawing_err)?;
                }
                Ok(())
            };
            for (&d, v) in p.distance_m.iter().zip(&panel.values) {
                match v {
                    Some(v) => run.push((d, *v)),
                    None => flush(&mut run)?,
                }
            }
            flush(&mut run)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile() -> Profile {
        let d: Vec<f64> = (0..=10).map(|i| 100.0 * f64::from(i)).collect();
        Profile {
            title: "profile".into(),
            panels: vec![
                ProfilePanel {
                    y_label: "altitude (m)".into(),
                    values: d.iter().map(|x| Some(30.0 + x / 20.0)).collect(),
                    y_range: None,
                },
                ProfilePanel {
                    y_label: "SINR (dB)".into(),
                    values: d
                        .iter()
                        .map(|x| (*x != 500.0).then_some(10.0 - x / 100.0))
                        .collect(),
                    y_range: None,
                },
                ProfilePanel {
                    y_label: "energy left (Wh)".into(),
                    values: d.iter().map(|x| Some(50.0 - x / 100.0)).collect(),
                    y_range: Some((0.0, 60.0)),
                },
            ],
            distance_m: d,
            ground: None,
        }
    }

    fn polylines(svg: &str, stroke: &str) -> Vec<usize> {
        svg.split("<polyline ")
            .skip(1)
            .map(|rest| &rest[..rest.find("/>").unwrap_or(rest.len())])
            .filter(|a| a.contains(stroke))
            .map(|a| {
                let start = a.find("points=\"").unwrap() + 8;
                let end = start + a[start..].find('"').unwrap();
                a[start..end].split_whitespace().count()
            })
            .collect()
    }

    #[test]
    fn one_line_per_panel_broken_where_values_are_missing() {
        let svg =
            String::from_utf8(render_profile(&profile(), Format::Svg, 800, 600).unwrap()).unwrap();
        let hex = |(r, g, b): Rgb| format!("stroke=\"#{r:02X}{g:02X}{b:02X}\"");
        assert_eq!(polylines(&svg, &hex(PROFILE_PALETTE[0])), vec![11]);
        assert_eq!(
            polylines(&svg, &hex(PROFILE_PALETTE[1])),
            vec![5, 5],
            "a gap at 500 m"
        );
        assert_eq!(polylines(&svg, &hex(PROFILE_PALETTE[2])), vec![11]);
        for text in [
            "altitude (m)",
            "SINR (dB)",
            "energy left (Wh)",
            "distance flown (m)",
            "profile",
        ] {
            assert!(svg.contains(text), "{text}");
        }
        let png = render_profile(&profile(), Format::Png, 800, 600).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn the_ground_is_filled_under_its_panel_and_checked() {
        let mut p = profile();
        let d: Vec<f64> = (0..=40).map(|i| 25.0 * f64::from(i)).collect();
        p.ground = Some(ProfileGround {
            panel: 0,
            height_m: d.iter().map(|x| 20.0 + 5.0 * (x / 100.0).sin()).collect(),
            distance_m: d,
        });
        let svg = String::from_utf8(render_profile(&p, Format::Svg, 800, 600).unwrap()).unwrap();
        let hex = |(r, g, b): Rgb| format!("#{r:02X}{g:02X}{b:02X}");
        assert!(
            svg.contains(&format!("fill=\"{}\"", hex(GROUND_FILL))),
            "filled"
        );
        assert_eq!(
            polylines(&svg, &format!("stroke=\"{}\"", hex(GROUND_LINE))),
            vec![41]
        );
        // The altitude line is still one polyline over it.
        assert_eq!(
            polylines(&svg, &format!("stroke=\"{}\"", hex(PROFILE_PALETTE[0]))),
            vec![11]
        );
        let mut bad = p.clone();
        bad.ground.as_mut().unwrap().panel = 3;
        let e = render_profile(&bad, Format::Svg, 800, 600).unwrap_err();
        assert!(e.to_string().contains("ground.panel"), "{e}");
        let mut bad = p.clone();
        bad.ground.as_mut().unwrap().height_m.pop();
        let e = render_profile(&bad, Format::Svg, 800, 600).unwrap_err();
        assert!(e.to_string().contains("ground.height_m"), "{e}");
        let mut bad = p;
        bad.ground.as_mut().unwrap().distance_m[5] = f64::NAN;
        let e = render_profile(&bad, Format::Svg, 800, 600).unwrap_err();
        assert!(e.to_string().contains("ground.distance_m[5]"), "{e}");
    }

    #[test]
    fn bad_profiles_name_the_field() {
        let mut p = profile();
        p.panels[1].values.pop();
        let e = render_profile(&p, Format::Svg, 800, 600).unwrap_err();
        assert!(e.to_string().contains("panels[1].values"), "{e}");
        let mut p = profile();
        p.distance_m[3] = 1.0;
        assert!(render_profile(&p, Format::Svg, 800, 600)
            .unwrap_err()
            .to_string()
            .contains("distance_m[3]"));
        let mut p = profile();
        p.panels.clear();
        assert!(render_profile(&p, Format::Svg, 800, 600).is_err());
        assert!(matches!(
            render_profile(&profile(), Format::Svg, 800, 200),
            Err(RenderError::BadSize { .. })
        ));
    }
}
