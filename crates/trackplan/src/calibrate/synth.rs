//! Seeded synthetic logs drawn from the scenario's own model (for recovery tests and trials).
//!
//! Each position is drawn uniformly over the area's AUs at an altitude uniform in a range; each
//! site in range draws its LoS state (probability `p_los`) and one shadowing value
//! `X ~ N(0, (s sigma_state)^2)` shared by its sectors; every sector's RSRP is
//! `P_RE + G_kj + G_uav - (PL_state + theta + X)`. The strongest `1 + neighbours` cells are
//! logged (the strongest as serving); cells below -160 dBm are not. The rows are the CSV format
//! of [`super::parse_log`].

use std::fmt::Write;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trackplan_geo::LocalTangentPlane;
use trackplan_hex::PointM;
use trackplan_radio::lte_resource_blocks;
use trackplan_radio::{AerialChannel, Direction, RangePolicy, SectorPattern};

use super::{CalibrationError, RSRP_RANGE_DBM};
use crate::scenario::Scenario;

/// What to draw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SynthSpec {
    /// Number of positions.
    pub positions: usize,
    /// Neighbour cells logged beside the serving one.
    pub neighbours: usize,
    /// True path-loss offset, dB.
    pub offset_db: f64,
    /// True shadowing scale.
    pub shadowing_scale: f64,
    /// Altitudes above ground, drawn uniformly in `[lo, hi]`, m.
    pub altitude_m: (f64, f64),
    /// Seed of every draw (ChaCha8).
    pub seed: u64,
}

fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    // Box-Muller; 1 - u keeps the logarithm finite.
    let u: f64 = 1.0 - rng.random::<f64>();
    let v: f64 = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// A synthetic log of `scenario` (module docs) as CSV text, with `lat_deg, lon_deg` through
/// `plane` if given, else `x_m, y_m`.
///
/// # Errors
/// [`CalibrationError::NotCellular`]; [`CalibrationError::Input`] for a spec out of range.
pub fn synthesize(
    scenario: &Scenario,
    spec: &SynthSpec,
    plane: Option<&LocalTangentPlane>,
) -> Result<String, CalibrationError> {
    let cellular = scenario
        .radio()
        .cellular
        .as_ref()
        .ok_or(CalibrationError::NotCellular)?;
    let (z_lo, z_hi) = spec.altitude_m;
    if !(z_lo.is_finite() && z_hi.is_finite() && z_lo <= z_hi) {
        return Err(CalibrationError::Input(format!(
            "altitude range {z_lo}..{z_hi} m is not a range"
        )));
    }
    if !(spec.offset_db.is_finite()
        && spec.shadowing_scale.is_finite()
        && spec.shadowing_scale > 0.0)
    {
        return Err(CalibrationError::Input(
            "the offset must be finite and the shadowing scale positive".into(),
        ));
    }
    let channel = AerialChannel {
        policy: RangePolicy::Clamp,
        ..cellular.channel
    };
    for z in [z_lo, z_hi] {
        cellular
            .channel
            .at_height(z)
            .map_err(|e| CalibrationError::Input(format!("altitude: {e}")))?;
    }
    let n_rb = lte_resource_blocks(scenario.radio().link.bandwidth_hz)
        .map_err(|e| CalibrationError::Input(format!("radio.bandwidth_hz: {e}")))?;
    let p_re = cellular.sector_power.0 - 10.0 * (12.0 * f64::from(n_rb)).log10();
    let g_uav = scenario.uav().antenna_gain.0;
    let max_d = channel.scenario.aerial_max_distance_m();
    let area = scenario.area();
    let grid = area.grid();
    let stations = scenario.stations();
    let patterns: Vec<Vec<SectorPattern>> = stations
        .iter()
        .map(|s| s.sectors.iter().map(SectorPattern::new).collect())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut out = String::new();
    out.push_str(if plane.is_some() {
        "time_s,lat_deg,lon_deg,alt_m,cell,rsrp_dbm,serving\n"
    } else {
        "time_s,x_m,y_m,alt_m,cell,rsrp_dbm,serving\n"
    });
    let mut written = 0;
    let mut attempts = 0usize;
    let mut cells: Vec<(f64, usize, usize)> = Vec::new();
    while written < spec.positions {
        attempts += 1;
        if attempts > 100 * spec.positions + 1000 {
            return Err(CalibrationError::Input(
                "too few positions with a loggable cell: the area or altitude gives no signal"
                    .into(),
            ));
        }
        let point = PointM::new(
            rng.random::<f64>() * area.width_m,
            rng.random::<f64>() * area.height_m,
        );
        let z = z_lo + rng.random::<f64>() * (z_hi - z_lo);
        if grid.au_containing(point).is_none() {
            continue;
        }
        let at = channel
            .at_height(z)
            .map_err(|e| CalibrationError::Input(format!("altitude: {e}")))?;
        cells.clear();
        for (k, st) in stations.iter().enumerate() {
            let d2d = PointM::new(st.x_m, st.y_m).distance_m(point);
            if d2d > max_d {
                continue;
            }
            let Ok(ls) = at.large_scale(d2d, st.height_m) else {
                continue;
            };
            let los = rng.random::<f64>() < ls.p_los;
            let pl = if los {
                ls.los
            } else {
                ls.nlos.unwrap_or(ls.los)
            };
            let x = spec.shadowing_scale * pl.sigma_db.0 * standard_normal(&mut rng);
            let l = pl.loss_db.0 + spec.offset_db + x;
            let direction =
                Direction::towards([point.x_m - st.x_m, point.y_m - st.y_m, z - st.height_m]);
            for (j, pattern) in patterns[k].iter().enumerate() {
                let rsrp = p_re + g_uav + pattern.gain_dbi(direction.as_ref()).0 - l;
                cells.push((rsrp, k, j));
            }
        }
        cells.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        let (lo, hi) = RSRP_RANGE_DBM;
        if cells.is_empty() || cells[0].0 > hi || cells[0].0 < lo {
            continue;
        }
        let (c1, c2) = match plane {
            Some(pl) => pl.to_geodetic(point.x_m, point.y_m),
            None => (point.x_m, point.y_m),
        };
        for (i, &(rsrp, k, j)) in cells.iter().take(1 + spec.neighbours).enumerate() {
            if rsrp < lo {
                break;
            }
            let station = stations[k].label.clone().unwrap_or_else(|| k.to_string());
            let place = if plane.is_some() {
                format!("{c1:.9},{c2:.9}")
            } else {
                format!("{c1:.4},{c2:.4}")
            };
            writeln!(
                out,
                "{written},{place},{z:.3},{station}:{j},{rsrp:.4},{}",
                u8::from(i == 0)
            )
            .expect("writing to a String cannot fail");
        }
        written += 1;
    }
    Ok(out)
}
