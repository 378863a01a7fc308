//! The loss map: for every AU, the radio chain of `docs/model.md` (paper Section 3.3).
//!
//! For AU `i` and station `s`, the mean received power over the hexagon (eq. 5-8) is
//! `Pr_s(i) = P_t,s + G_e + G_r,s + 10 log10(mean gain over the hexagon)`; the AU is served by the
//! station with the highest `Pr_s(i)`; then SINR (eq. 9), the MCS, BER and frame success
//! (eq. 10-12) and `P_i = 1 - P_succ(i)` follow from [`trackplan_radio::evaluate_link`].
//!
//! Only stations that can be the best server are averaged: for each station the gain over the
//! hexagon lies between its values at the nearest and farthest ground distances of the hexagon
//! (each propagation branch decreases with distance; a branch switch inside that range is checked
//! on both sides). A station whose upper bound is below the best lower bound cannot serve the AU and
//! is never averaged; stations are bucketed on a grid of near-square buckets (about two stations each,
//! shaped to the area so that a long strip costs no more per AU than a square) and visited ring by
//! ring outwards, so that far stations are not even bounded once no station that far can beat the
//! best lower bound. Each AU's search visits only buckets that exist, and stops at the first ring
//! beyond which no station can serve it: the work is near-linear in the number of AUs.

use serde::Serialize;
use trackplan_hex::{AuId, HexGrid, PointM};
use trackplan_radio::{evaluate_link, Db, Dbm, Propagation};

pub use crate::lossmap::AuCoverage;
use crate::networks::NetworkMap;
use crate::scenario::Scenario;

/// The loss map of a scenario over its grid, in AU id order.
#[derive(Clone, Debug)]
pub struct CoverageMap {
    cells: Vec<AuCoverage>,
    cellular: bool,
    /// Over a map (terrain, buildings): the serving link's diffraction loss per AU, dB.
    obstruction_db: Option<Vec<f64>>,
    /// With several networks: each network's map (empty with one network).
    networks: Vec<NetworkMap>,
    /// With several networks: per AU, the index of the network with the lowest loss.
    best_network: Vec<u8>,
}

/// Summary numbers of a loss map.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CoverageSummary {
    /// Number of AUs.
    pub aus: usize,
    /// Share of AUs with a link (an MCS; cellular models: a loss below 0.5).
    pub linked_share: f64,
    /// Mean of `P_i` over the AUs.
    pub mean_p_loss: f64,
    /// Lowest SINR of any AU, dB.
    pub min_sinr_db: f64,
    /// Highest SINR of any AU, dB.
    pub max_sinr_db: f64,
}

impl CoverageMap {
    /// Whether the map comes from a cellular model (its cells have a serving sector).
    pub fn is_cellular(&self) -> bool {
        self.cellular
    }

    /// Over a map of terrain or buildings (the paper's WiFi link): the diffraction loss of each
    /// AU's serving link, dB, in id order ([`crate::obstruction`]).
    pub fn obstruction_db(&self) -> Option<&[f64]> {
        self.obstruction_db.as_deref()
    }

    /// Every AU, in id order.
    pub fn cells(&self) -> &[AuCoverage] {
        &self.cells
    }

    /// With several networks, each network's map, in the scenario's order (empty with one
    /// network); [`CoverageMap::cells`] is their combination ([`crate::networks::combine`]).
    pub fn networks(&self) -> &[NetworkMap] {
        &self.networks
    }

    /// With several networks, the network of the lowest loss at AU `id` (whose values the
    /// map's other columns are); `None` with one network.
    pub fn best_network(&self, id: AuId) -> Option<usize> {
        self.best_network.get(id.index()).map(|&k| usize::from(k))
    }

    /// The AU `id`.
    pub fn cell(&self, id: AuId) -> &AuCoverage {
        &self.cells[id.index()]
    }

    /// Summary numbers.
    pub fn summary(&self) -> CoverageSummary {
        let n = self.cells.len().max(1) as f64;
        CoverageSummary {
            aus: self.cells.len(),
            // Cellular: a link is a loss below one half (an MCS at the mean power says little
            // when the loss is an expectation over large-scale states).
            linked_share: self
                .cells
                .iter()
                .filter(|c| match c.states {
                    Some(_) => c.p_loss < 0.5,
                    None => c.mcs.is_some(),
                })
                .count() as f64
                / n,
            mean_p_loss: self.cells.iter().map(|c| c.p_loss).sum::<f64>() / n,
            min_sinr_db: self
                .cells
                .iter()
                .map(|c| c.sinr_db)
                .fold(f64::INFINITY, f64::min),
            max_sinr_db: self
                .cells
                .iter()
                .map(|c| c.sinr_db)
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// A station reduced to what the power computation needs.
struct Emitter {
    position: [f64; 3],
    /// `P_t + G_e + G_r`, converted to mW.
    budget_mw: f64,
}

/// Stations bucketed on a grid of rectangular buckets over the area, with a distance bound valid
/// for every station, so that an AU looks at the stations near it first and stops once no farther
/// one can serve it.
///
/// The buckets hold about two stations each and are as square as the area allows: on a strip
/// narrower than a square bucket, the buckets span the strip's width and are taller, so the number
/// of buckets stays proportional to the number of stations whatever the aspect ratio.
struct StationIndex {
    cell_x_m: f64,
    cell_y_m: f64,
    nx: usize,
    ny: usize,
    /// Station indices per bucket, bucket `(ix, iy)` at `iy * nx + ix`, ascending within a bucket.
    buckets: Vec<Vec<u32>>,
    /// Largest `budget_mw` of any station.
    max_budget_mw: f64,
    /// Largest station height, m.
    max_height_m: f64,
}

/// Most buckets of a [`StationIndex`] (about two stations each, so 1 million stations fit).
const MAX_BUCKETS: f64 = 1.0e6;

impl StationIndex {
    fn new(emitters: &[Emitter], width_m: f64, height_m: f64) -> StationIndex {
        let (w, h) = (width_m.max(1e-3), height_m.max(1e-3));
        // Bucket area for about two stations per bucket, and at most MAX_BUCKETS buckets.
        let per_bucket_m2 = (w * h * 2.0 / emitters.len().max(1) as f64).max(w * h / MAX_BUCKETS);
        let side_m = per_bucket_m2.sqrt();
        // As square as the area allows: a side longer than the area's narrow side is cut to it,
        // and the other side grows to keep the bucket's area.
        let (cell_x_m, cell_y_m) = if side_m >= w {
            (w, (per_bucket_m2 / w).min(h))
        } else if side_m >= h {
            ((per_bucket_m2 / h).min(w), h)
        } else {
            (side_m, side_m)
        };
        let nx = ((w / cell_x_m).ceil() as usize).max(1);
        let ny = ((h / cell_y_m).ceil() as usize).max(1);
        let mut buckets = vec![Vec::new(); nx * ny];
        let mut index = StationIndex {
            cell_x_m,
            cell_y_m,
            nx,
            ny,
            buckets: Vec::new(),
            max_budget_mw: emitters.iter().map(|e| e.budget_mw).fold(0.0, f64::max),
            max_height_m: emitters.iter().map(|e| e.position[2]).fold(0.0, f64::max),
        };
        for (k, e) in emitters.iter().enumerate() {
            let (ix, iy) = index.bucket_of(e.position[0], e.position[1]);
            buckets[iy * nx + ix].push(k as u32);
        }
        index.buckets = buckets;
        index
    }

    fn bucket_of(&self, x: f64, y: f64) -> (usize, usize) {
        let ix = ((x / self.cell_x_m).floor().max(0.0) as usize).min(self.nx - 1);
        let iy = ((y / self.cell_y_m).floor().max(0.0) as usize).min(self.ny - 1);
        (ix, iy)
    }

    /// The smallest distance from `(x, y)` to any station outside the buckets
    /// `[ix0, ix1] x [iy0, iy1]`: to the nearest side of that block that has buckets beyond it
    /// (infinite once the block covers the whole grid). A station on the edge of a bucket is
    /// counted in that bucket or the next, so the distance to the block's edge bounds both.
    fn beyond_m(
        &self,
        x: f64,
        y: f64,
        (ix0, ix1): (usize, usize),
        (iy0, iy1): (usize, usize),
    ) -> f64 {
        let mut d = f64::INFINITY;
        if ix0 > 0 {
            d = d.min(x - ix0 as f64 * self.cell_x_m);
        }
        if ix1 + 1 < self.nx {
            d = d.min((ix1 + 1) as f64 * self.cell_x_m - x);
        }
        if iy0 > 0 {
            d = d.min(y - iy0 as f64 * self.cell_y_m);
        }
        if iy1 + 1 < self.ny {
            d = d.min((iy1 + 1) as f64 * self.cell_y_m - y);
        }
        d.max(0.0)
    }

    /// An upper bound of `budget_mw * gain` for every station at ground distance >= `d_m` from any
    /// point of interest: the largest budget times the larger of Friis with no height difference and
    /// two-ray with the tallest station (each branch of every rule is below one of them), capped at 1.
    fn upper_bound_mw(&self, model: &Propagation, d_m: f64, z_uav: f64) -> f64 {
        if d_m.is_infinite() {
            return 0.0;
        }
        if d_m <= 0.0 {
            return self.max_budget_mw;
        }
        let g = trackplan_radio::friis_gain(d_m, model.wavelength_m)
            .max(trackplan_radio::two_ray_gain(d_m, z_uav, self.max_height_m));
        self.max_budget_mw * g.min(1.0)
    }
}

/// Computes the loss map at the scenario's altitude. Runs on rayon's pool; the result does not
/// depend on the thread count.
pub fn compute(scenario: &Scenario, grid: &HexGrid) -> CoverageMap {
    compute_at(scenario, grid, scenario.uav.altitude_m)
}

/// Computes the loss map with the drone at `altitude_m` (a validated altitude of the scenario).
pub fn compute_at(scenario: &Scenario, grid: &HexGrid, altitude_m: f64) -> CoverageMap {
    match compute_until_at(scenario, grid, altitude_m, None) {
        Some(map) => map,
        // Without a deadline every AU is computed.
        None => CoverageMap {
            cells: Vec::new(),
            cellular: false,
            obstruction_db: None,
            networks: Vec::new(),
            best_network: Vec::new(),
        },
    }
}

/// [`compute`], given up (`None`) once `deadline` has passed: the clock is read between slices of
/// AUs of about 10 ms ([`crate::stop::par_map_until`]), so the call returns within about that much
/// work after the deadline.
pub fn compute_until(
    scenario: &Scenario,
    grid: &HexGrid,
    deadline: Option<std::time::Instant>,
) -> Option<CoverageMap> {
    compute_until_at(scenario, grid, scenario.uav.altitude_m, deadline)
}

/// [`compute_at`] with a deadline, as [`compute_until`].
pub fn compute_until_at(
    scenario: &Scenario,
    grid: &HexGrid,
    altitude_m: f64,
    deadline: Option<std::time::Instant>,
) -> Option<CoverageMap> {
    if !scenario.networks().is_empty() {
        return compute_networks(scenario, grid, altitude_m, deadline);
    }
    if let Some(cellular) = &scenario.radio.cellular {
        return Some(CoverageMap {
            cells: crate::cellular::compute_until(scenario, cellular, grid, altitude_m, deadline)?,
            cellular: true,
            obstruction_db: None,
            networks: Vec::new(),
            best_network: Vec::new(),
        });
    }
    if let Some(map) = scenario.obstacles() {
        return compute_over_map(scenario, grid, altitude_m, map, deadline);
    }
    let model = scenario.radio.propagation_model();
    let z = altitude_m;
    let emitters: Vec<Emitter> = scenario
        .stations
        .iter()
        .map(|s| {
            let p = s.power.unwrap_or(scenario.uav.tx_power);
            Emitter {
                position: [s.x_m, s.y_m, s.height_m],
                budget_mw: (p + scenario.uav.antenna_gain + s.antenna_gain).to_mw(),
            }
        })
        .collect();
    let index = StationIndex::new(&emitters, grid.width_m(), grid.height_m());
    let a = grid.au_radius_m();
    let stop = crate::stop::Stop::at(deadline);
    let cells = crate::stop::par_map_until(grid.len(), &stop, Vec::new, |scratch, k| {
        let id = AuId::new(k);
        let centre = grid.centre(id);
        let (serving_bs, pr_mw) = best_server(&model, &emitters, &index, scratch, centre, a, z);
        paper_cell(scenario, grid, id, serving_bs, pr_mw)
    })?;
    Some(CoverageMap {
        cells,
        cellular: false,
        obstruction_db: None,
        networks: Vec::new(),
        best_network: Vec::new(),
    })
}

/// The map of a scenario with several networks: each network's map alone (its own radio,
/// stations and seed, one after the other, each parallel over AUs), then their combination
/// ([`crate::networks::combine`]).
fn compute_networks(
    scenario: &Scenario,
    grid: &HexGrid,
    altitude_m: f64,
    deadline: Option<std::time::Instant>,
) -> Option<CoverageMap> {
    let mut maps = Vec::with_capacity(scenario.networks().len());
    for (k, n) in scenario.networks().iter().enumerate() {
        let view = scenario.network_view(k);
        let mut map = compute_until_at(&view, grid, altitude_m, deadline)?;
        let first = n.station_range().start;
        for c in &mut map.cells {
            c.serving_bs += first;
        }
        maps.push(NetworkMap::new(
            n.name(),
            map.cellular,
            map.cells,
            map.obstruction_db,
        ));
    }
    let (cells, best_network) = crate::networks::combine(&maps);
    Some(CoverageMap {
        cells,
        cellular: maps.iter().any(NetworkMap::is_cellular),
        obstruction_db: None,
        networks: maps,
        best_network,
    })
}

/// The paper's loss map over the map of obstacles (terrain, buildings; [`crate::obstruction`]):
/// each station's mean power over the hexagon (eq. 5-8, heights above ground as without a map)
/// less the diffraction loss of the straight line from the station's antenna to the drone above
/// the AU's centre (both at their ground elevation plus their height;
/// [`crate::obstruction::Obstacles::link`]); the best server is the highest of those. Stations
/// are taken in decreasing unobstructed power and the search stops at the first whose
/// unobstructed power is below the best obstructed one (a loss is never negative). Where the
/// model has no data under the AU or a station, that link has no loss. For `amsl` layers the
/// drone's height above ground is the layer less the AU's ground
/// ([`height_above_ground_m`]).
fn compute_over_map(
    scenario: &Scenario,
    grid: &HexGrid,
    altitude_m: f64,
    map: crate::obstruction::Obstacles<'_>,
    deadline: Option<std::time::Instant>,
) -> Option<CoverageMap> {
    let ctx = MapContext::new(scenario, grid, altitude_m, map);
    let stop = crate::stop::Stop::at(deadline);
    let cells =
        crate::stop::par_map_until(grid.len(), &stop, MapScratch::default, |scratch, k| {
            ctx.cell(AuId::new(k), scratch)
        })?;
    let (cells, obstruction): (Vec<AuCoverage>, Vec<f64>) = cells.into_iter().unzip();
    Some(CoverageMap {
        cells,
        cellular: false,
        obstruction_db: Some(obstruction),
        networks: Vec::new(),
        best_network: Vec::new(),
    })
}

/// What every AU of a map over obstacles needs.
struct MapContext<'a> {
    scenario: &'a Scenario,
    grid: &'a HexGrid,
    altitude_m: f64,
    /// `amsl` layers over a model: `altitude_m` is above the datum, the height above ground
    /// varies by AU.
    amsl: bool,
    map: crate::obstruction::Obstacles<'a>,
    model: Propagation,
    /// Per station: its antenna on the plane, its antenna above the datum (`None` without
    /// ground), its budget in mW.
    stations: Vec<([f64; 3], Option<f64>, f64)>,
}

/// Buffers of one thread.
#[derive(Default)]
struct MapScratch {
    order: Vec<(usize, f64)>,
    link: crate::obstruction::LinkScratch,
}

impl<'a> MapContext<'a> {
    fn new(
        scenario: &'a Scenario,
        grid: &'a HexGrid,
        altitude_m: f64,
        map: crate::obstruction::Obstacles<'a>,
    ) -> MapContext<'a> {
        let stations = scenario
            .stations
            .iter()
            .map(|s| {
                let p = s.power.unwrap_or(scenario.uav.tx_power);
                (
                    [s.x_m, s.y_m, s.height_m],
                    map.ground_m(s.x_m, s.y_m).map(|g| g + s.height_m),
                    (p + scenario.uav.antenna_gain + s.antenna_gain).to_mw(),
                )
            })
            .collect();
        MapContext {
            scenario,
            grid,
            altitude_m,
            amsl: scenario.flight().amsl_over_terrain,
            map,
            model: scenario.radio.propagation_model(),
            stations,
        }
    }

    /// The AU's map value and the serving link's obstruction loss, dB.
    fn cell(&self, id: AuId, scratch: &mut MapScratch) -> (AuCoverage, f64) {
        let c = self.grid.centre(id);
        let a = self.grid.au_radius_m();
        // An edge AU's centre may lie outside the area, beyond the model: then the ground at the
        // nearest point of the area.
        let ground = self.map.ground_m(c.x_m, c.y_m).or_else(|| {
            let x = c.x_m.clamp(0.0, self.grid.width_m());
            self.map.ground_m(x, c.y_m.clamp(0.0, self.grid.height_m()))
        });
        let h = height_above_ground_m(self.amsl, self.altitude_m, ground);
        let order = &mut scratch.order;
        order.clear();
        order.extend(
            self.stations
                .iter()
                .enumerate()
                .map(|(i, (pos, _, budget))| {
                    (
                        i,
                        budget * self.model.hex_mean_gain(c.x_m, c.y_m, a, h, *pos),
                    )
                }),
        );
        // Decreasing power, ties to the lower index.
        order.sort_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)));
        let drone = ground.map(|g| [c.x_m, c.y_m, g + h]);
        let mut best = (0usize, f64::NEG_INFINITY, 0.0);
        for &(i, pr_mw) in order.iter() {
            if pr_mw < best.1 {
                break;
            }
            let (pos, amsl, _) = self.stations[i];
            let loss_db = match (amsl, drone) {
                (Some(z), Some(drone)) => {
                    self.map
                        .link(
                            [pos[0], pos[1], z],
                            drone,
                            self.model.wavelength_m,
                            &mut scratch.link,
                        )
                        .obstruction_db
                }
                _ => 0.0,
            };
            let pr = pr_mw * Db(-loss_db).to_linear();
            if pr > best.1 {
                best = (i, pr, loss_db);
            }
        }
        (
            paper_cell(self.scenario, self.grid, id, best.0, best.1),
            best.2,
        )
    }
}

/// The map's value of one AU, with the paper's link from the serving station's mean power.
fn paper_cell(
    scenario: &Scenario,
    grid: &HexGrid,
    id: AuId,
    serving_bs: usize,
    pr_mw: f64,
) -> AuCoverage {
    let centre = grid.centre(id);
    let rx = Dbm::from_mw(pr_mw);
    let sinr: Db = rx - scenario.radio.noise_plus_interference;
    let link = evaluate_link(sinr, &scenario.radio.amc, &scenario.radio.link);
    let axial = grid.axial(id);
    AuCoverage {
        id,
        q: axial.q,
        r: axial.r,
        x_m: centre.x_m,
        y_m: centre.y_m,
        serving_bs,
        rx_power_dbm: rx.0,
        sinr_db: sinr.0,
        mcs: link.mcs,
        ber: link.ber,
        frame_success: link.frame_success,
        p_loss: link.p_loss,
        serving_sector: None,
        p_los: None,
        states: None,
    }
}

/// The map's value of the single AU `id` with the drone at `altitude_m`, computed alone: the same
/// value as [`compute_at`] gives it (the best server by an exhaustive search over the stations).
pub fn cell_at(scenario: &Scenario, grid: &HexGrid, id: AuId, altitude_m: f64) -> AuCoverage {
    if !scenario.networks().is_empty() {
        let cells: Vec<AuCoverage> = network_cells_at(scenario, grid, id, altitude_m);
        return crate::networks::combine_cell(&cells.iter().collect::<Vec<_>>()).1;
    }
    if let Some(cellular) = &scenario.radio.cellular {
        return crate::cellular::cell(scenario, cellular, grid, id, altitude_m);
    }
    if let Some(map) = scenario.obstacles() {
        return MapContext::new(scenario, grid, altitude_m, map)
            .cell(id, &mut Default::default())
            .0;
    }
    let model = scenario.radio.propagation_model();
    let centre = grid.centre(id);
    let a = grid.au_radius_m();
    let mut best = (0usize, f64::NEG_INFINITY);
    for (k, s) in scenario.stations.iter().enumerate() {
        let budget =
            (s.power.unwrap_or(scenario.uav.tx_power) + scenario.uav.antenna_gain + s.antenna_gain)
                .to_mw();
        let pr = budget
            * model.hex_mean_gain(
                centre.x_m,
                centre.y_m,
                a,
                altitude_m,
                [s.x_m, s.y_m, s.height_m],
            );
        if pr > best.1 {
            best = (k, pr);
        }
    }
    paper_cell(scenario, grid, id, best.0, best.1)
}

/// With several networks: the value of the single AU `id` in each network's map, as
/// [`compute_at`] gives it (`serving_bs` into the scenario's stations).
pub fn network_cells_at(
    scenario: &Scenario,
    grid: &HexGrid,
    id: AuId,
    altitude_m: f64,
) -> Vec<AuCoverage> {
    scenario
        .networks()
        .iter()
        .enumerate()
        .map(|(k, n)| {
            let mut c = cell_at(&scenario.network_view(k), grid, id, altitude_m);
            c.serving_bs += n.station_range().start;
            c
        })
        .collect()
}

/// The station with the highest mean received power over the hexagon at `centre`, and that power in
/// mW. Ties go to the lower index.
///
/// Rings of buckets are visited outwards from the AU's bucket; for each station seen, its gain bounds
/// over the hexagon ([`gain_bounds`]). Once the best lower bound exceeds what any station beyond the
/// next ring could reach, the search stops; then only stations whose upper bound reaches the best
/// lower bound are averaged.
#[allow(clippy::too_many_arguments)]
fn best_server(
    model: &Propagation,
    emitters: &[Emitter],
    index: &StationIndex,
    candidates: &mut Vec<(u32, f64)>,
    centre: PointM,
    a: f64,
    z: f64,
) -> (usize, f64) {
    let PointM { x_m: x, y_m: y } = centre;
    candidates.clear();
    let mut best_lower = f64::NEG_INFINITY;
    let (bx, by) = index.bucket_of(x, y);
    let visit = |ix: usize, iy: usize, candidates: &mut Vec<(u32, f64)>, best_lower: &mut f64| {
        for &k in &index.buckets[iy * index.nx + ix] {
            let e = &emitters[k as usize];
            let dg = ((e.position[0] - x).powi(2) + (e.position[1] - y).powi(2)).sqrt();
            let (lo, hi) = gain_bounds(model, (dg - a).max(0.0), dg + a, z, e.position[2]);
            *best_lower = best_lower.max(lo * e.budget_mw);
            candidates.push((k, hi * e.budget_mw));
        }
    };
    // The block of buckets visited so far, `[ix0, ix1] x [iy0, iy1]`, grown by one ring at a time;
    // each ring visits only the buckets that exist (its sides clipped to the grid), so a ring costs
    // what it holds, not its nominal perimeter.
    let (mut ix0, mut ix1, mut iy0, mut iy1) = (bx, bx, by, by);
    visit(bx, by, candidates, &mut best_lower);
    loop {
        // Every station outside the block is at least `beyond` from (x, y), so at least
        // `beyond - a` from any point of the hexagon.
        let beyond_m = index.beyond_m(x, y, (ix0, ix1), (iy0, iy1));
        if beyond_m.is_infinite() || best_lower > index.upper_bound_mw(model, beyond_m - a, z) {
            break;
        }
        let (nx0, nx1) = (ix0.saturating_sub(1), (ix1 + 1).min(index.nx - 1));
        let (ny0, ny1) = (iy0.saturating_sub(1), (iy1 + 1).min(index.ny - 1));
        if ny0 < iy0 {
            for ix in nx0..=nx1 {
                visit(ix, ny0, candidates, &mut best_lower);
            }
        }
        if ny1 > iy1 {
            for ix in nx0..=nx1 {
                visit(ix, ny1, candidates, &mut best_lower);
            }
        }
        for iy in iy0..=iy1 {
            if nx0 < ix0 {
                visit(nx0, iy, candidates, &mut best_lower);
            }
            if nx1 > ix1 {
                visit(nx1, iy, candidates, &mut best_lower);
            }
        }
        (ix0, ix1, iy0, iy1) = (nx0, nx1, ny0, ny1);
    }
    // Station order, so that ties go to the lower index whatever the ring order.
    candidates.sort_unstable_by_key(|c| c.0);
    let mut best = (0usize, f64::NEG_INFINITY);
    for &(k, hi) in candidates.iter() {
        if hi < best_lower || hi <= best.1 {
            continue;
        }
        let e = &emitters[k as usize];
        let pr = e.budget_mw * model.hex_mean_gain(x, y, a, z, e.position);
        if pr > best.1 {
            best = (k as usize, pr);
        }
    }
    best
}

/// Lower and upper bounds of the gain over ground distances `[d_min, d_max]`: every branch of every
/// rule decreases with distance, so the extremes are at the ends and on either side of a switch.
fn gain_bounds(model: &Propagation, d_min: f64, d_max: f64, z_uav: f64, z_bs: f64) -> (f64, f64) {
    let g = |d: f64| model.gain([d, 0.0, z_uav], [0.0, 0.0, z_bs]);
    let (mut lo, mut hi) = (g(d_max), g(d_min));
    // Free space switches at infinity and forced two-ray at 0: neither lies inside the range.
    let s = model.switch_distance_m(z_uav, z_bs);
    if s > d_min && s < d_max {
        for d in [s * (1.0 - 1e-12), s, s * (1.0 + 1e-12)] {
            let v = g(d);
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo, hi)
}

/// The drone's height above ground over `ground_m` (m above the datum) at a layer of altitude
/// `layer_m`, m: the layer itself for `agl` layers; `layer_m - ground_m` for `amsl` layers, at
/// least [`crate::scenario::MIN_HEIGHT_AGL_M`] (where the layer is lower it is not flyable, and
/// the radio map is evaluated at that least height). Without ground data, the layer.
fn height_above_ground_m(amsl: bool, layer_m: f64, ground_m: Option<f64>) -> f64 {
    match ground_m {
        Some(g) if amsl => (layer_m - g).max(crate::scenario::MIN_HEIGHT_AGL_M),
        _ => layer_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Preset;
    use trackplan_radio::PropagationRule;

    #[test]
    fn paper_preset_is_covered_everywhere_and_demo_has_holes() {
        let paper = Scenario::preset(Preset::Paper, 5, 7).unwrap();
        let grid = HexGrid::new(250.0, 250.0, 5.0);
        let map = compute(&paper, &grid);
        let s = map.summary();
        assert_eq!(s.aus, 986);
        // docs/model.md: with Table 1 SINR is at least about 9 dB everywhere (even with few stations).
        assert!(s.min_sinr_db > 8.0, "{s:?}");
        assert_eq!(s.linked_share, 1.0);
        let demo = Scenario::preset(Preset::Demo, 5, 7).unwrap();
        let holes = compute(&demo, &grid).summary();
        assert!(holes.linked_share < 0.9, "{holes:?}");
        let dense = Scenario::preset(Preset::Demo, 35, 7).unwrap();
        let full = compute(&dense, &grid).summary();
        assert!(full.linked_share > 0.97, "{full:?}");
    }

    #[test]
    fn pruned_best_server_equals_exhaustive_search() {
        for preset in [Preset::Paper, Preset::Demo] {
            let mut sc = Scenario::preset(preset, 60, 3).unwrap();
            // Mixed heights and powers, so that the nearest station is not always the best.
            for (k, st) in sc.stations.iter_mut().enumerate() {
                st.height_m = 2.0 + (k % 7) as f64 * 4.0;
                st.power = (k % 3 == 0).then_some(Dbm(30.0));
            }
            for rule in [PropagationRule::Crossover, PropagationRule::Fresnel] {
                sc.radio.propagation = rule;
                // Small area so that the fresnel switch (~2 km) is not reached; use a large one too.
                for (w, a) in [(250.0, 5.0), (6000.0, 150.0)] {
                    sc.area.width_m = w;
                    sc.area.height_m = w;
                    sc.area.au_radius_m = a;
                    let positions = crate::scenario::random_positions(60, 3, &sc.area);
                    for (st, (x, y)) in sc.stations.iter_mut().zip(positions) {
                        st.x_m = x;
                        st.y_m = y;
                    }
                    let grid = HexGrid::new(w, w, a);
                    let model = sc.radio.propagation_model();
                    let map = compute(&sc, &grid);
                    for cell in map.cells.iter().step_by(3) {
                        let best = sc
                            .stations
                            .iter()
                            .enumerate()
                            .map(|(k, s)| {
                                let p = (s.power.unwrap_or(sc.uav.tx_power)
                                    + sc.uav.antenna_gain
                                    + s.antenna_gain)
                                    .to_mw()
                                    * model.hex_mean_gain(
                                        cell.x_m,
                                        cell.y_m,
                                        a,
                                        sc.uav.altitude_m,
                                        [s.x_m, s.y_m, s.height_m],
                                    );
                                (k, p)
                            })
                            .fold((0, f64::NEG_INFINITY), |b, c| if c.1 > b.1 { c } else { b });
                        assert_eq!(cell.serving_bs, best.0, "{rule:?} w={w} cell {}", cell.id);
                    }
                }
            }
        }
    }

    #[test]
    fn several_networks_multiply_their_losses_and_each_network_is_its_map_alone() {
        use crate::scenario::{city_two_operators, network_seed, RawScenario};
        // Full load, so that both operators lose messages somewhere.
        let loaded = || {
            let mut raw = city_two_operators(7);
            for n in raw.networks.as_mut().unwrap() {
                n.radio.load = 1.0;
            }
            raw
        };
        let two = loaded().validate().unwrap();
        let grid = HexGrid::new(2000.0, 2000.0, 80.0);
        for z in [30.0, 120.0] {
            let map = compute_at(&two, &grid, z);
            assert_eq!(map.networks().len(), 2);
            assert!(map.is_cellular());
            // Operator a alone is the city preset (same stations, same seed): the same values.
            let mut city = RawScenario::preset(Preset::City, 0, 7);
            city.radio.load = 1.0;
            let alone = compute_at(&city.validate().unwrap(), &grid, z);
            assert_eq!(map.networks()[0].cells(), alone.cells());
            // Operator b alone, with its own seed and its stations first in the list.
            let mut raw = RawScenario::preset(Preset::City, 0, 7);
            raw.radio.load = 1.0;
            let nb = loaded().networks.unwrap().remove(1);
            raw.stations = nb.stations.unwrap();
            raw.seed = network_seed(7, 1);
            let b_alone = compute_at(&raw.validate().unwrap(), &grid, z);
            for (got, want) in map.networks()[1].cells().iter().zip(b_alone.cells()) {
                assert_eq!(got.p_loss, want.p_loss);
                assert_eq!(got.serving_bs, want.serving_bs + 19);
            }
            let mut better = 0;
            for (k, c) in map.cells().iter().enumerate() {
                let (a, b) = (alone.cells()[k].p_loss, b_alone.cells()[k].p_loss);
                assert_eq!(c.p_loss, a * b, "AU {k}");
                assert!(c.p_loss <= a.min(b));
                if a.min(b) > 0.0 && a.max(b) < 1.0 {
                    assert!(c.p_loss < a.min(b));
                    better += 1;
                }
                let best = map.best_network(c.id).unwrap();
                assert_eq!(c.serving_bs, map.networks()[best].cells()[k].serving_bs);
            }
            assert!(better > 20, "z {z}: {better}");
            // A single AU alone has its map value.
            for k in (0..grid.len()).step_by(97) {
                assert_eq!(
                    &cell_at(&two, &grid, AuId::new(k), z),
                    map.cell(AuId::new(k))
                );
            }
        }
    }

    #[test]
    fn wifi_and_lte_together_cover_what_either_misses() {
        // The demo's WiFi (holes between 5 stations) over the city's LTE on the demo's area.
        let text = "[area]\nwidth_m = 250.0\nheight_m = 250.0\n[uav]\nantenna_gain_dbi = 0.0\n\n\
             [[networks]]\nname = \"wifi\"\n[networks.stations]\nantenna_gain_dbi = 0.0\n\
             random = { count = 5, seed = 7 }\n\n\
             [[networks]]\nname = \"lte\"\n[networks.radio]\npropagation = \"uma-av\"\n\
             frequency_hz = 2.0e9\nbandwidth_hz = 10.0e6\nnoise_plus_interference_dbm = -96.0\n\
             [networks.stations]\nheight_m = 25.0\n[[networks.stations.list]]\nx_m = 240.0\ny_m = 10.0\n";
        let sc = Scenario::from_toml(text).unwrap();
        let grid = HexGrid::new(250.0, 250.0, 5.0);
        let map = compute(&sc, &grid);
        let (wifi, lte) = (&map.networks()[0], &map.networks()[1]);
        assert!(!wifi.is_cellular() && lte.is_cellular());
        let holes = wifi.cells().iter().filter(|c| c.p_loss > 0.5).count();
        assert!(holes > 50, "{holes}");
        for (k, c) in map.cells().iter().enumerate() {
            assert_eq!(c.p_loss, wifi.cells()[k].p_loss * lte.cells()[k].p_loss);
            // The WiFi station indices come first, the LTE station is index 5.
            if map.best_network(c.id) == Some(1) {
                assert_eq!(c.serving_bs, 5);
            }
        }
        assert!(
            map.summary().mean_p_loss
                < wifi.cells().iter().map(|c| c.p_loss).sum::<f64>() / grid.len() as f64
        );
    }
}
