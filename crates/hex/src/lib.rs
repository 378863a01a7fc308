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
//! conversion (centres, vertices, point location); [`HexGrid`] is the set of hexagons whose centre
//! lies in the closed rectangle `[0, X] x [0, Y]` (986 AUs for the paper's Table 1: X = Y = 250 m,
//! a = 5 m), stored densely column by column (`q` ascending, then `r` ascending). An AU's [`AuId`] is
//! its index in that order.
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
//! let grid = HexGrid::new(250.0, 250.0, 5.0);
//! assert_eq!(grid.len(), 986);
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

/// The grid of AUs over `[0, width_m] x [0, height_m]`.
#[derive(Clone, Debug)]
pub struct HexGrid {
    layout: HexLayout,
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

    /// At least the number of AUs of `HexGrid::new(width_m, height_m, au_radius_m)`, without
    /// building it: `floor(X / 1.5a) + 1` columns of at most `Y / (sqrt(3) a) + 1` AUs.
    pub fn count_bound(width_m: f64, height_m: f64, au_radius_m: f64) -> u64 {
        let a = au_radius_m;
        let columns = (width_m / (1.5 * a)).floor() + 1.0;
        let rows = height_m / (SQRT_3 * a) + 1.0;
        (columns * rows).ceil() as u64
    }

    /// Builds the grid. The caller guarantees `au_radius_m > 0` and a positive, finite area (the
    /// validated scenario does).
    pub fn new(width_m: f64, height_m: f64, au_radius_m: f64) -> HexGrid {
        let a = au_radius_m;
        let q_max = ((width_m + EDGE_TOLERANCE_M) / (1.5 * a)).floor() as i32;
        let mut cells = Vec::new();
        let mut columns = Vec::with_capacity(q_max.max(0) as usize + 1);
        for q in 0..=q_max {
            // y = sqrt(3) a (r + q/2) in [0, Y]  <=>  r in [-q/2, Y/(sqrt(3) a) - q/2]
            let half_q = q as f64 / 2.0;
            let r_min = (-half_q - EDGE_TOLERANCE_M).ceil() as i32;
            let r_max = ((height_m + EDGE_TOLERANCE_M) / (SQRT_3 * a) - half_q).floor() as i32;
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
            width_m,
            height_m,
            cells,
            columns,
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

    /// The AU that contains the point; where that hexagon's centre lies outside the area (a point near
    /// the boundary), the AU whose centre is nearest. `None` only for an empty grid.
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
            let bound = HexGrid::count_bound(w, h, a);
            assert!(
                bound >= n && bound <= n + n / 20 + 2,
                "{w} {h} {a}: {bound} {n}"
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
}
