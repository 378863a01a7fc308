//! The hexagonal Area Units (AUs) of trackplan: the one place that converts positions in metres to
//! hexagons and back.
//!
//! Flat-topped regular hexagons of circumradius (= side) `a` tile the plane. A hexagon is named by
//! its axial coordinates `(q, r)`; its centre is
//!
//! ```text
//! x = 1.5 * a * q
//! y = sqrt(3) * a * (r + q / 2)
//! ```
//!
//! so `(0, 0)` sits on the area's south-west corner. [`HexLayout`] holds `a` and does every
//! conversion (centres, vertices, point location); [`HexGrid`] is a set of hexagons over the
//! rectangle `[0, X] x [0, Y]`, chosen by an [`AuSet`] rule:
//!
//! - [`AuSet::Centres`], the paper's rule: every hexagon whose centre lies in the closed rectangle
//!   (986 AUs for the paper's Table 1: X = Y = 250 m, a = 5 m). Slivers along the edges, between
//!   the outermost centres and the boundary, lie in no AU.
//! - [`AuSet::Cover`]: every hexagon that overlaps the rectangle by more than zero area (1,003 AUs
//!   for Table 1), so that every point of the area lies in an AU. A hexagon whose centre is at
//!   distances `dx` and `dy` from the rectangle (0 inside it) overlaps it exactly when
//!   `dy < sqrt(3) a / 2` and `dx + dy / sqrt(3) < a` (the hexagon is `|y| < sqrt(3) a / 2`,
//!   `|x| + |y| / sqrt(3) < a` around its centre). Centres of edge AUs lie outside the area, at
//!   most `a` east or west and `sqrt(3) a / 2` north or south of it.
//!
//! The AUs are stored densely column by column (`q` ascending, then `r` ascending); an AU's
//! [`AuId`] is its index in that order.
//!
//! The six neighbours, in the order [`NEIGHBOUR_OFFSETS`] lists them:
//!
//! ```text
//!            (0,+1)
//!   (-1,+1)  _____  (+1,0)
//!           /     \
//!          /  q,r  \
//!          \       /
//!   (-1,0)  \_____/  (+1,-1)
//!            (0,-1)
//! ```
//!
//! Every move between neighbours has length `sqrt(3) * a`.
//!
//! ```
//! use trackplan_hex::{HexGrid, PointM};
//! use trackplan_hex::AuSet;
//! let grid = HexGrid::new(250.0, 250.0, 5.0);
//! assert_eq!(grid.len(), 986);
//! assert_eq!(HexGrid::with_set(250.0, 250.0, 5.0, AuSet::Cover).len(), 1003);
//! let au = grid.au_containing(PointM::new(125.0, 125.0)).unwrap();
//! assert_eq!(grid.neighbours(au).count(), 6);
//! assert!((grid.layout().move_length_m() - 8.660254037844387).abs() < 1e-12);
//! ```

// Libraries print nothing and touch no files (ARCHITECTURE.md); `crates/clippy.toml` lists the
// file functions these deny.
#![deny(
    clippy::print_stdout,
    clippy::print_stderr,
    clippy::disallowed_methods,
    clippy::disallowed_types
)]
#![deny(missing_docs)]

use serde::{Deserialize, Serialize};

/// A point on the area's plane, metres east (`x_m`) and north (`y_m`) of the south-west corner.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PointM {
    /// Metres east of the area's south-west corner.
    pub x_m: f64,
    /// Metres north of the area's south-west corner.
    pub y_m: f64,
}

impl PointM {
    /// The point `(x_m, y_m)`.
    pub const fn new(x_m: f64, y_m: f64) -> PointM {
        PointM { x_m, y_m }
    }

    /// Euclidean distance to `other`, m.
    pub fn distance_m(self, other: PointM) -> f64 {
        (self.x_m - other.x_m).hypot(self.y_m - other.y_m)
    }

    /// Squared distance to `other`, m^2.
    pub fn distance2_m2(self, other: PointM) -> f64 {
        (self.x_m - other.x_m).powi(2) + (self.y_m - other.y_m).powi(2)
    }
}

impl From<(f64, f64)> for PointM {
    fn from((x_m, y_m): (f64, f64)) -> PointM {
        PointM { x_m, y_m }
    }
}

impl From<PointM> for (f64, f64) {
    fn from(p: PointM) -> (f64, f64) {
        (p.x_m, p.y_m)
    }
}

/// The id of an AU in a [`HexGrid`]: its index in the grid's column-major order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct AuId(u32);

impl AuId {
    /// The id with index `index` (ids are dense: `0..grid.len()`).
    pub fn new(index: usize) -> AuId {
        AuId(u32::try_from(index).expect("AU index fits in u32"))
    }

    /// The index of this AU in the grid's order (and in every per-AU vector).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for AuId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

/// Axial offsets of the six neighbours: up-right, down-right, down, down-left, up-left, up.
pub const NEIGHBOUR_OFFSETS: [(i32, i32); 6] = [(1, 0), (1, -1), (0, -1), (-1, 0), (-1, 1), (0, 1)];

/// sqrt(3).
pub const SQRT_3: f64 = 1.732_050_807_568_877_2;

/// Tolerance (m) with which a centre on the area's boundary counts as inside it.
const EDGE_TOLERANCE_M: f64 = 1e-9;

/// Axial coordinates of a hexagon.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Axial {
    /// Column: `x = 1.5 a q`.
    pub q: i32,
    /// Row within the column: `y = sqrt(3) a (r + q / 2)`.
    pub r: i32,
}

impl Axial {
    /// The hexagon `(q, r)`.
    pub const fn new(q: i32, r: i32) -> Axial {
        Axial { q, r }
    }

    /// The six neighbouring hexagons, in [`NEIGHBOUR_OFFSETS`] order.
    pub fn neighbours(self) -> impl Iterator<Item = Axial> {
        NEIGHBOUR_OFFSETS
            .iter()
            .map(move |&(dq, dr)| Axial::new(self.q + dq, self.r + dr))
    }
}

/// Flat-topped hexagons of circumradius `a`: the conversions between metres and hexagons.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HexLayout {
    radius_m: f64,
}

impl HexLayout {
    /// Hexagons of circumradius (= side) `radius_m` > 0, with hexagon `(0, 0)` centred on the origin.
    pub fn new(radius_m: f64) -> HexLayout {
        HexLayout { radius_m }
    }

    /// Circumradius `a`, m.
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Distance between neighbouring centres: `sqrt(3) a`, m.
    pub fn move_length_m(&self) -> f64 {
        SQRT_3 * self.radius_m
    }

    /// Area of one hexagon: `3 sqrt(3) / 2 a^2`, m^2.
    pub fn area_m2(&self) -> f64 {
        1.5 * SQRT_3 * self.radius_m * self.radius_m
    }

    /// Centre of hexagon `(q, r)`: `x = 1.5 a q`, `y = sqrt(3) a (r + q / 2)`, m.
    pub fn centre(&self, axial: Axial) -> PointM {
        let a = self.radius_m;
        PointM::new(
            1.5 * a * axial.q as f64,
            SQRT_3 * a * (axial.r as f64 + axial.q as f64 / 2.0),
        )
    }

    /// The six vertices of the hexagon centred at `centre`, counter-clockwise from `(x + a, y)`, m.
    pub fn vertices(&self, centre: PointM) -> [PointM; 6] {
        let PointM { x_m: x, y_m: y } = centre;
        let a = self.radius_m;
        let h = a * SQRT_3 / 2.0;
        [
            PointM::new(x + a, y),
            PointM::new(x + a / 2.0, y + h),
            PointM::new(x - a / 2.0, y + h),
            PointM::new(x - a, y),
            PointM::new(x - a / 2.0, y - h),
            PointM::new(x + a / 2.0, y - h),
        ]
    }

    /// The hexagon that contains `point`: the point is converted to fractional axial coordinates and
    /// rounded in cube coordinates (x + y + z = 0).
    pub fn axial_containing(&self, point: PointM) -> Axial {
        let a = self.radius_m;
        let qf = point.x_m / (1.5 * a);
        let rf = point.y_m / (SQRT_3 * a) - qf / 2.0;
        cube_round(qf, rf)
    }
}

/// Which hexagons are the AUs of an area (see the crate docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AuSet {
    /// Every hexagon whose centre lies in the closed area (the paper's rule).
    #[default]
    Centres,
    /// Every hexagon that overlaps the area by more than zero area: every point of the area lies
    /// in an AU.
    Cover,
}

impl AuSet {
    /// Both rules, in the order the docs list them.
    pub const ALL: [AuSet; 2] = [AuSet::Centres, AuSet::Cover];

    /// The rule's name as written in scenario files: `centres` or `cover`.
    pub fn name(self) -> &'static str {
        match self {
            AuSet::Centres => "centres",
            AuSet::Cover => "cover",
        }
    }
}

impl std::fmt::Display for AuSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The grid of AUs over `[0, width_m] x [0, height_m]`.
#[derive(Clone, Debug)]
pub struct HexGrid {
    layout: HexLayout,
    set: AuSet,
    width_m: f64,
    height_m: f64,
    /// Axial coordinates by id.
    cells: Vec<Axial>,
    /// For column `q` (index `q`): the first `r` and the id of that first cell.
    columns: Vec<Column>,
}

#[derive(Clone, Copy, Debug)]
struct Column {
    r_min: i32,
    len: u32,
    first_id: u32,
}

impl HexGrid {
    /// Bytes per AU of a grid: its axial coordinates (the column index adds a few bytes per
    /// column).
    pub const BYTES_PER_AU: u64 = std::mem::size_of::<Axial>() as u64;

    /// At least the number of AUs of `HexGrid::with_set(width_m, height_m, au_radius_m, set)`,
    /// without building it: `floor(X / 1.5a) + 1` columns of at most `Y / (sqrt(3) a) + 1` AUs
    /// for [`AuSet::Centres`], one more column and row for [`AuSet::Cover`].
    pub fn count_bound(width_m: f64, height_m: f64, au_radius_m: f64, set: AuSet) -> u64 {
        let a = au_radius_m;
        let extra = match set {
            AuSet::Centres => 0.0,
            AuSet::Cover => 1.0,
        };
        let columns = (width_m / (1.5 * a)).floor() + 1.0 + extra;
        let rows = height_m / (SQRT_3 * a) + 1.0 + extra;
        (columns * rows).ceil() as u64
    }

    /// The grid of the paper's rule, [`AuSet::Centres`]. The caller guarantees `au_radius_m > 0`
    /// and a positive, finite area (the validated scenario does).
    pub fn new(width_m: f64, height_m: f64, au_radius_m: f64) -> HexGrid {
        HexGrid::with_set(width_m, height_m, au_radius_m, AuSet::Centres)
    }

    /// The grid of the AUs that `set` chooses. The caller guarantees `au_radius_m > 0` and a
    /// positive, finite area (the validated scenario does).
    ///
    /// Column `q` (centre `x = 1.5 a q`) holds the rows `r` whose centre `y = sqrt(3) a (r + q/2)`
    /// is in range: `[0, Y]` for [`AuSet::Centres`]; for [`AuSet::Cover`] the open interval
    /// `(-m, Y + m)` with `m = min(sqrt(3) a / 2, sqrt(3) (a - dx))`, `dx` the column's distance
    /// to `[0, X]`, and only the columns with `dx < a` (so no column west of `q = 0`). A hexagon
    /// that only touches the area (within 1e-9 m) is not in it.
    pub fn with_set(width_m: f64, height_m: f64, au_radius_m: f64, set: AuSet) -> HexGrid {
        let a = au_radius_m;
        let q_max = match set {
            AuSet::Centres => ((width_m + EDGE_TOLERANCE_M) / (1.5 * a)).floor() as i32,
            // 1.5 a q - X < a
            AuSet::Cover => ((width_m + a - EDGE_TOLERANCE_M) / (1.5 * a)).ceil() as i32 - 1,
        };
        let mut cells = Vec::new();
        let mut columns = Vec::with_capacity(q_max.max(0) as usize + 1);
        for q in 0..=q_max {
            let half_q = q as f64 / 2.0;
            let row = SQRT_3 * a;
            let (r_min, r_max) = match set {
                AuSet::Centres => (
                    // y = sqrt(3) a (r + q/2) in [0, Y]  <=>  r in [-q/2, Y/(sqrt(3) a) - q/2]
                    (-half_q - EDGE_TOLERANCE_M).ceil() as i32,
                    ((height_m + EDGE_TOLERANCE_M) / row - half_q).floor() as i32,
                ),
                AuSet::Cover => {
                    let x = 1.5 * a * q as f64;
                    let dx = (x - width_m).max(0.0);
                    let m = (row / 2.0).min(SQRT_3 * (a - dx)) - EDGE_TOLERANCE_M;
                    // y in (-m, Y + m), open at both ends
                    (
                        (-m / row - half_q).floor() as i32 + 1,
                        ((height_m + m) / row - half_q).ceil() as i32 - 1,
                    )
                }
            };
            let first_id = cells.len() as u32;
            for r in r_min..=r_max {
                cells.push(Axial { q, r });
            }
            let len = (r_max - r_min + 1).max(0) as u32;
            columns.push(Column {
                r_min,
                len,
                first_id,
            });
        }
        HexGrid {
            layout: HexLayout::new(au_radius_m),
            set,
            width_m,
            height_m,
            cells,
            columns,
        }
    }

    /// The rule that chose the AUs.
    pub fn au_set(&self) -> AuSet {
        self.set
    }

    /// How far beyond the area any AU reaches at most, m: `a` under [`AuSet::Centres`] (a centre
    /// on the boundary, its hexagon `a` to either side), `2 a` under [`AuSet::Cover`] (a centre
    /// up to `a` outside).
    pub fn reach_m(&self) -> f64 {
        match self.set {
            AuSet::Centres => self.layout.radius_m,
            AuSet::Cover => 2.0 * self.layout.radius_m,
        }
    }

    /// Number of AUs.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether the grid has no AU.
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// Every AU id, in order.
    pub fn ids(&self) -> impl ExactSizeIterator<Item = AuId> {
        (0..self.cells.len()).map(AuId::new)
    }

    /// The hexagon layout (AU radius, centres, vertices, point location).
    pub fn layout(&self) -> &HexLayout {
        &self.layout
    }

    /// Circumradius `a` of every hexagon, m.
    pub fn au_radius_m(&self) -> f64 {
        self.layout.radius_m
    }

    /// Width `X` of the area, m.
    pub fn width_m(&self) -> f64 {
        self.width_m
    }

    /// Height `Y` of the area, m.
    pub fn height_m(&self) -> f64 {
        self.height_m
    }

    /// Axial coordinates of AU `id`.
    pub fn axial(&self, id: AuId) -> Axial {
        self.cells[id.index()]
    }

    /// The id of the AU at `(q, r)`, if it is in the grid.
    pub fn id_of(&self, axial: Axial) -> Option<AuId> {
        let column = self.columns.get(usize::try_from(axial.q).ok()?)?;
        let offset = axial.r.checked_sub(column.r_min)?;
        if offset < 0 || offset as u32 >= column.len {
            return None;
        }
        Some(AuId(column.first_id + offset as u32))
    }

    /// Centre of AU `id`, m.
    pub fn centre(&self, id: AuId) -> PointM {
        self.layout.centre(self.cells[id.index()])
    }

    /// Ids of the neighbours of AU `id` that are in the grid, in [`NEIGHBOUR_OFFSETS`] order.
    pub fn neighbours(&self, id: AuId) -> impl Iterator<Item = AuId> + '_ {
        self.axial(id).neighbours().filter_map(|n| self.id_of(n))
    }

    /// The AU that contains the point; where that hexagon is not in the grid (a point near the
    /// boundary: under [`AuSet::Centres`] one in an edge sliver, under [`AuSet::Cover`] one on the
    /// boundary where two hexagons meet), the AU whose centre is nearest. `None` only for an empty
    /// grid.
    pub fn au_containing(&self, point: PointM) -> Option<AuId> {
        let axial = self.layout.axial_containing(point);
        if let Some(id) = self.id_of(axial) {
            return Some(id);
        }
        // Near the edge: the nearest centre among the ring of hexagons around, then a full scan as a
        // last resort (never reached for points inside the area).
        let nearest = |ids: &mut dyn Iterator<Item = AuId>| {
            ids.map(|id| (self.centre(id).distance2_m2(point), id))
                .fold(None, |best: Option<(f64, AuId)>, (d2, id)| {
                    if best.is_none_or(|(b, _)| d2 < b) {
                        Some((d2, id))
                    } else {
                        best
                    }
                })
        };
        let mut ring = (-2..=2).flat_map(|dq| {
            (-2..=2).filter_map(move |dr| self.id_of(Axial::new(axial.q + dq, axial.r + dr)))
        });
        nearest(&mut ring)
            .or_else(|| nearest(&mut self.ids()))
            .map(|(_, id)| id)
    }
}

/// Rounds fractional axial coordinates to the nearest hexagon (cube rounding: round the three cube
/// coordinates, then fix the one with the largest rounding error so that they sum to zero).
fn cube_round(qf: f64, rf: f64) -> Axial {
    let sf = -qf - rf;
    let (mut q, mut r, s) = (qf.round(), rf.round(), sf.round());
    let (dq, dr, ds) = ((q - qf).abs(), (r - rf).abs(), (s - sf).abs());
    if dq > dr && dq > ds {
        q = -r - s;
    } else if dr > ds {
        r = -q - s;
    }
    Axial {
        q: q as i32,
        r: r as i32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table1() -> HexGrid {
        HexGrid::new(250.0, 250.0, 5.0)
    }

    #[test]
    fn table1_has_986_aus() {
        assert_eq!(table1().len(), 986);
    }

    #[test]
    fn the_count_bound_holds_without_the_grid() {
        for (w, h, a) in [(250.0, 250.0, 5.0), (2000.0, 700.0, 7.5), (10.0, 3.0, 4.0)] {
            let n = HexGrid::new(w, h, a).len() as u64;
            let bound = HexGrid::count_bound(w, h, a, AuSet::Centres);
            assert!(
                bound >= n && bound <= n + n / 20 + 2,
                "{w} {h} {a}: {bound} {n}"
            );
            let cover = HexGrid::with_set(w, h, a, AuSet::Cover).len() as u64;
            assert!(
                HexGrid::count_bound(w, h, a, AuSet::Cover) >= cover,
                "{w} {h} {a}"
            );
        }
    }

    #[test]
    fn ids_round_trip_and_centres_are_inside() {
        let g = table1();
        for id in g.ids() {
            assert_eq!(g.id_of(g.axial(id)), Some(id));
            let c = g.centre(id);
            assert!((0.0..=250.0 + 1e-9).contains(&c.x_m) && (0.0..=250.0 + 1e-9).contains(&c.y_m));
        }
    }

    #[test]
    fn every_neighbour_is_at_sqrt3_a_and_symmetric() {
        let g = table1();
        for id in g.ids() {
            for n in g.neighbours(id) {
                let d = g.centre(n).distance_m(g.centre(id));
                assert!((d - g.layout().move_length_m()).abs() < 1e-9);
                assert!(g.neighbours(n).any(|m| m == id));
            }
        }
        // An interior AU has six neighbours.
        let mid = g.au_containing(PointM::new(125.0, 125.0)).unwrap();
        assert_eq!(g.neighbours(mid).count(), 6);
    }

    #[test]
    fn point_location_finds_the_containing_hexagon() {
        let g = table1();
        let id = AuId::new(500);
        let c = g.centre(id);
        // Points well inside the hexagon, including near a vertex.
        for (dx, dy) in [
            (0.0, 0.0),
            (4.9, 0.0),
            (-2.4, 4.2),
            (1.0, -4.3),
            (-4.9, 0.05),
        ] {
            assert_eq!(
                g.au_containing(PointM::new(c.x_m + dx, c.y_m + dy)),
                Some(id),
                "offset {dx},{dy}"
            );
        }
        // Corners snap to the AUs at the corners.
        assert_eq!(g.au_containing(PointM::new(0.0, 0.0)), Some(AuId::new(0)));
        let corner = g.au_containing(PointM::new(250.0, 250.0)).unwrap();
        assert!(g.centre(corner).distance_m(PointM::new(250.0, 250.0)) < 10.0);
    }

    #[test]
    fn hexagon_area_matches_vertices() {
        let g = table1();
        let v = g.layout().vertices(g.centre(AuId::new(10)));
        let mut twice_area = 0.0;
        for k in 0..6 {
            let (p0, p1) = (v[k], v[(k + 1) % 6]);
            twice_area += p0.x_m * p1.y_m - p1.x_m * p0.y_m;
        }
        assert!((twice_area / 2.0 - g.layout().area_m2()).abs() < 1e-9);
        for p in v {
            assert!((p.distance_m(g.centre(AuId::new(10))) - 5.0).abs() < 1e-12);
        }
    }

    /// Area of the part of a hexagon inside `[0, w] x [0, h]`: the polygon clipped by each side in
    /// turn (Sutherland-Hodgman), then the shoelace formula.
    fn overlap_m2(v: &[PointM; 6], w: f64, h: f64) -> f64 {
        let mut poly: Vec<PointM> = v.to_vec();
        // (coordinate, limit, +1 to keep above it or -1 to keep below it)
        type Side = (fn(PointM) -> f64, f64, f64);
        let sides: [Side; 4] = [
            (|p| p.x_m, 0.0, 1.0),
            (|p| p.x_m, w, -1.0),
            (|p| p.y_m, 0.0, 1.0),
            (|p| p.y_m, h, -1.0),
        ];
        for (coord, limit, sign) in sides {
            let inside = |p: PointM| sign * (coord(p) - limit) >= 0.0;
            let mut out = Vec::new();
            for k in 0..poly.len() {
                let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
                if inside(p) {
                    out.push(p);
                }
                if inside(p) != inside(q) {
                    let t = (limit - coord(p)) / (coord(q) - coord(p));
                    out.push(PointM::new(
                        p.x_m + t * (q.x_m - p.x_m),
                        p.y_m + t * (q.y_m - p.y_m),
                    ));
                }
            }
            poly = out;
            if poly.is_empty() {
                return 0.0;
            }
        }
        let mut twice = 0.0;
        for k in 0..poly.len() {
            let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
            twice += p.x_m * q.y_m - q.x_m * p.y_m;
        }
        twice.abs() / 2.0
    }

    /// Whether `p` lies in the closed hexagon of circumradius `a` centred at `c`.
    fn in_hexagon(p: PointM, c: PointM, a: f64) -> bool {
        let (dx, dy) = ((p.x_m - c.x_m).abs(), (p.y_m - c.y_m).abs());
        dy <= SQRT_3 * a / 2.0 + 1e-9 && dx + dy / SQRT_3 <= a + 1e-9
    }

    #[test]
    fn the_cover_is_every_hexagon_that_overlaps_the_area() {
        for (w, h, a) in [
            (250.0, 250.0, 5.0),
            (2000.0, 2000.0, 25.0),
            (37.0, 11.0, 3.0),
            (100.0, 7.5, 5.0),
            (9.0, 9.0, 5.0),
        ] {
            let g = HexGrid::with_set(w, h, a, AuSet::Cover);
            assert_eq!(g.au_set(), AuSet::Cover);
            let layout = g.layout();
            // Every hexagon of a window around the area: in the grid exactly when it overlaps.
            let q_hi = (w / (1.5 * a)) as i32 + 3;
            let r_hi = (h / (SQRT_3 * a)) as i32 + 3;
            let mut inside = 0;
            for q in -3..=q_hi {
                for r in (-q_hi - 3)..=(r_hi + 3) {
                    let ax = Axial::new(q, r);
                    let area = overlap_m2(&layout.vertices(layout.centre(ax)), w, h);
                    let expected = area > 1e-6;
                    assert_eq!(
                        g.id_of(ax).is_some(),
                        expected,
                        "{w}x{h} a={a} ({q},{r}): {area}"
                    );
                    inside += usize::from(expected);
                }
            }
            assert_eq!(inside, g.len());
            for id in g.ids() {
                assert_eq!(g.id_of(g.axial(id)), Some(id));
            }
        }
    }

    #[test]
    fn every_point_of_the_area_lies_in_an_au_of_the_cover() {
        for (w, h, a) in [
            (250.0, 250.0, 5.0),
            (2000.0, 2000.0, 25.0),
            (37.0, 11.0, 3.0),
        ] {
            let cover = HexGrid::with_set(w, h, a, AuSet::Cover);
            let centres = HexGrid::new(w, h, a);
            let n = 200;
            let mut outside_centres = 0;
            for i in 0..=n {
                for j in 0..=n {
                    let p = PointM::new(w * i as f64 / n as f64, h * j as f64 / n as f64);
                    let id = cover.au_containing(p).unwrap();
                    assert!(
                        in_hexagon(p, cover.centre(id), a),
                        "{p:?} not in its AU {id} at {:?}",
                        cover.centre(id)
                    );
                    let c = centres.au_containing(p).unwrap();
                    outside_centres += usize::from(!in_hexagon(p, centres.centre(c), a));
                }
            }
            // The paper's rule leaves slivers along the edges.
            assert!(outside_centres > 0, "{w}x{h} a={a}");
        }
        // A point in the sliver above the top centre of column 32 (at y = 242.49 m, reaching
        // 246.82 m): in no centre-rule AU, in a cover AU whose centre is north of the area.
        let p = PointM::new(240.0, 248.0);
        let centres = HexGrid::new(250.0, 250.0, 5.0);
        let c = centres.centre(centres.au_containing(p).unwrap());
        let cover = HexGrid::with_set(250.0, 250.0, 5.0, AuSet::Cover);
        let k = cover.centre(cover.au_containing(p).unwrap());
        assert!(in_hexagon(p, k, 5.0) && k.y_m > 250.0, "{k:?}");
        assert!(!in_hexagon(p, c, 5.0), "{c:?}");
    }

    #[test]
    fn the_cover_contains_the_centres_and_reaches_at_most_a_beyond() {
        let (w, h, a) = (250.0, 250.0, 5.0);
        let centres = HexGrid::new(w, h, a);
        let cover = HexGrid::with_set(w, h, a, AuSet::Cover);
        assert!(cover.len() > centres.len());
        for id in centres.ids() {
            assert!(cover.id_of(centres.axial(id)).is_some());
        }
        for (grid, reach) in [(&centres, a), (&cover, 2.0 * a)] {
            assert_eq!(grid.reach_m(), reach);
            for id in grid.ids() {
                let c = grid.centre(id);
                assert!(
                    c.x_m > -a && c.x_m < w + a && c.y_m > -a && c.y_m < h + a,
                    "{c:?}"
                );
                for v in grid.layout().vertices(c) {
                    let r = reach + 1e-9;
                    assert!(v.x_m >= -r && v.x_m <= w + r && v.y_m >= -r && v.y_m <= h + r);
                }
            }
        }
        assert_eq!(AuSet::default(), AuSet::Centres);
        assert_eq!(AuSet::Cover.to_string(), "cover");
    }
}
