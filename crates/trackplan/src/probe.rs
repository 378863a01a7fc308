//! The whole link budget at one point: why is this AU good or bad?
//!
//! For every station (every sector of a cellular scenario): the 3-D distance, the LoS probability,
//! the LoS and NLoS path losses, the antenna gain and the received power; then the serving one, the
//! noise and interference, the SINR, the MCS and the loss. The paper's models are evaluated at the
//! point itself (not averaged over the hexagon); the AU that contains the point is reported beside
//! it with the values of the loss map, which are hexagon means.

use serde::Serialize;
use trackplan_hex::PointM;
use trackplan_radio::{evaluate_link, Db, Dbm};

use crate::cellular::{self, LinkBudget, SectorBudget};
use crate::coverage::{self, AuCoverage};
use crate::scenario::Scenario;

/// The link budget at a point, and the AU that contains it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Probe {
    /// The point, metres east.
    pub x_m: f64,
    /// The point, metres north.
    pub y_m: f64,
    /// The drone's altitude, m.
    pub altitude_m: f64,
    /// The propagation model's name.
    pub model: &'static str,
    /// The link budget at the point.
    #[serde(flatten)]
    pub budget: LinkBudget,
    /// The AU that contains the point, as the loss map has it.
    pub au: AuCoverage,
    /// With several networks, each network's link budget and AU (station indices count every
    /// network's stations); the budget above is then the best network's (the lowest loss at the
    /// point) with the combined loss, and the AU the map's (combined).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub networks: Vec<NetworkProbe>,
}

/// One network's part of a [`Probe`] of a scenario with several networks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NetworkProbe {
    /// The network's name.
    pub name: String,
    /// Its propagation model's name.
    pub model: &'static str,
    /// Its link budget at the point.
    #[serde(flatten)]
    pub budget: LinkBudget,
    /// The AU that contains the point, in the network's map.
    pub au: AuCoverage,
}

/// The link budget at `point` with the drone at `altitude_m` (the scenario's altitude when
/// `None`). The point must lie in the area (the caller checks it).
pub fn probe(scenario: &Scenario, point: PointM, altitude_m: Option<f64>) -> Probe {
    let z = altitude_m.unwrap_or(scenario.uav().altitude_m);
    let grid = scenario.area().grid();
    let au_id = grid
        .au_containing(point)
        .unwrap_or(trackplan_hex::AuId::new(0));
    if scenario.networks().is_empty() {
        return Probe {
            x_m: point.x_m,
            y_m: point.y_m,
            altitude_m: z,
            model: scenario.radio().model().name(),
            budget: budget_at(scenario, point, z),
            au: coverage::cell_at(scenario, &grid, au_id, z),
            networks: Vec::new(),
        };
    }
    let aus = coverage::network_cells_at(scenario, &grid, au_id, z);
    let networks: Vec<NetworkProbe> = scenario
        .networks()
        .iter()
        .zip(aus)
        .enumerate()
        .map(|(k, (n, au))| {
            let view = scenario.network_view(k);
            let mut budget = budget_at(&view, point, z);
            for s in &mut budget.sectors {
                s.station += n.station_range().start;
            }
            if let Some(s) = &mut budget.serving_sector {
                s.station += n.station_range().start;
            }
            NetworkProbe {
                name: n.name().to_string(),
                model: n.radio().model().name(),
                budget,
                au,
            }
        })
        .collect();
    let losses: Vec<f64> = networks.iter().map(|n| n.budget.p_loss).collect();
    let best = (0..networks.len()).fold(0, |b, k| if losses[k] < losses[b] { k } else { b });
    let mut budget = networks[best].budget.clone();
    budget.p_loss = crate::networks::combined_loss(&losses);
    let au_row: Vec<&AuCoverage> = networks.iter().map(|n| &n.au).collect();
    Probe {
        x_m: point.x_m,
        y_m: point.y_m,
        altitude_m: z,
        model: networks[best].model,
        budget,
        au: crate::networks::combine_cell(&au_row).1,
        networks,
    }
}

/// The link budget of a scenario of one network at `point`.
fn budget_at(scenario: &Scenario, point: PointM, z: f64) -> LinkBudget {
    match &scenario.radio().cellular {
        Some(c) => cellular::link_budget(scenario, c, point, z),
        None => paper_budget(scenario, point, z),
    }
}

/// The paper's link at a point: one omnidirectional antenna per station, LoS always; over a map
/// of terrain or buildings, each station's power less the diffraction loss of the straight line
/// ([`crate::obstruction`]), `p_los` 0 where the line is blocked.
fn paper_budget(scenario: &Scenario, point: PointM, z: f64) -> LinkBudget {
    let radio = scenario.radio();
    let uav = scenario.uav();
    let model = radio.propagation_model();
    let map = scenario.obstacles();
    let mut scratch = crate::obstruction::LinkScratch::default();
    let drone = map.and_then(|m| m.above_ground(point.x_m, point.y_m, z));
    let sectors: Vec<SectorBudget> = scenario
        .stations()
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let gain = model.gain([point.x_m, point.y_m, z], [s.x_m, s.y_m, s.height_m]);
            let loss_db = -10.0 * gain.log10();
            let p = s.power.unwrap_or(uav.tx_power);
            // Over a map: the straight line's diffraction loss, added to the path loss.
            let link = map.zip(drone).and_then(|(m, drone)| {
                let station = m.above_ground(s.x_m, s.y_m, s.height_m)?;
                Some(m.link(station, drone, model.wavelength_m, &mut scratch))
            });
            let obstruction_db = link.map_or(0.0, |l| l.obstruction_db);
            let rx: Dbm = p + uav.antenna_gain + s.antenna_gain + Db(-loss_db - obstruction_db);
            let d = ((s.x_m - point.x_m).powi(2)
                + (s.y_m - point.y_m).powi(2)
                + (s.height_m - z).powi(2))
            .sqrt();
            SectorBudget {
                station: k,
                sector: 0,
                azimuth_deg: 0.0,
                distance_m: d,
                p_los: if link.is_some_and(|l| l.blocked) {
                    0.0
                } else {
                    1.0
                },
                pathloss_los_db: loss_db,
                pathloss_nlos_db: None,
                antenna_gain_db: s.antenna_gain.0,
                rx_power_dbm: rx.0,
                los_source: map.map(|_| match link {
                    Some(_) => crate::obstruction::LosSource::Map.name(),
                    None => crate::obstruction::LosSource::Statistical.name(),
                }),
                obstruction_db: link.map(|l| l.obstruction_db),
            }
        })
        .collect();
    let serving = cellular::best_server(&sectors);
    let n = radio.noise_plus_interference;
    let sinr = serving.map_or(Db(f64::NEG_INFINITY), |i| Dbm(sectors[i].rx_power_dbm) - n);
    let link = evaluate_link(sinr, &radio.amc, &radio.link);
    LinkBudget {
        serving_sector: serving.map(|i| crate::cellular::ServingSector {
            station: sectors[i].station,
            sector: sectors[i].sector,
        }),
        sectors,
        serving,
        noise_dbm: n.0,
        interference_dbm: None,
        sinr_db: sinr.0,
        mcs: link.mcs,
        p_loss: link.p_loss,
        states: None,
        directions: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Preset;

    #[test]
    fn the_paper_probe_names_the_nearest_station_and_agrees_with_free_space() {
        let sc = Scenario::preset(Preset::Paper, 5, 7).unwrap();
        let st = &sc.stations()[2];
        let p = probe(&sc, PointM::new(st.x_m + 30.0, st.y_m), None);
        let s = &p.budget.sectors[2];
        let d = (30.0f64.powi(2) + 2.0f64.powi(2)).sqrt();
        assert!((s.distance_m - d).abs() < 1e-9);
        // Free space at 2.4 GHz: 20 log10(4 pi d / lambda).
        let lambda = 299_792_458.0 / 2.4e9;
        let fspl = 20.0 * (4.0 * std::f64::consts::PI * d / lambda).log10();
        assert!(
            (s.pathloss_los_db - fspl).abs() < 1e-9,
            "{}",
            s.pathloss_los_db
        );
        assert_eq!(p.budget.serving, Some(2));
        assert!((p.budget.sinr_db - (s.rx_power_dbm + 60.0)).abs() < 1e-9);
        assert_eq!(p.au.p_loss, 0.0);
    }

    #[test]
    fn a_path_loss_offset_lowers_every_received_power_by_itself() {
        let base = Scenario::preset(Preset::City, 0, 7).unwrap();
        let mut raw = crate::scenario::RawScenario::preset(Preset::City, 0, 7);
        raw.radio.pathloss_offset_db = 6.0;
        let shifted = raw.validate().unwrap();
        let c = shifted.radio().cellular.as_ref().unwrap();
        assert_eq!(c.pathloss_offset(), Db(6.0));
        let point = PointM::new(1130.0, 870.0);
        for z in [1.5, 30.0, 60.0, 120.0] {
            let (a, b) = (
                probe(&base, point, Some(z)),
                probe(&shifted, point, Some(z)),
            );
            assert_eq!(a.budget.sectors.len(), b.budget.sectors.len());
            for (sa, sb) in a.budget.sectors.iter().zip(&b.budget.sectors) {
                assert!((sa.pathloss_los_db + 6.0 - sb.pathloss_los_db).abs() < 1e-9);
                let drop = sa.rx_power_dbm - sb.rx_power_dbm;
                assert!((drop - 6.0).abs() < 1e-9, "z {z}: {drop}");
            }
        }
    }

    #[test]
    fn a_probe_names_its_server_and_gives_both_directions_of_a_two_way_link() {
        let sc = Scenario::preset(Preset::City, 0, 7).unwrap();
        let p = probe(&sc, PointM::new(1100.0, 1050.0), Some(60.0));
        let i = p.budget.serving.unwrap();
        let named = p.budget.serving_sector.unwrap();
        assert_eq!(
            (named.station, named.sector),
            (p.budget.sectors[i].station, p.budget.sectors[i].sector)
        );
        // The city's link is "both": each direction with its own noise and SINR.
        let d = p.budget.directions.expect("link = both");
        assert_eq!(
            d.downlink.sinr_db, p.budget.sinr_db,
            "the fields above show the downlink"
        );
        assert_eq!(d.downlink.interference_dbm, p.budget.interference_dbm);
        assert_eq!(d.uplink.interference_dbm, None);
        assert_eq!(d.uplink.noise_dbm, sc.radio().noise_plus_interference.0);
        // The uplink SINR is its received power over its level, by definition.
        assert!((d.uplink.rx_power_dbm - d.uplink.noise_dbm - d.uplink.sinr_db).abs() < 1e-9);
        assert!(d.downlink.noise_dbm.is_finite() && d.uplink.sinr_db.is_finite());
        let json = serde_json::to_value(&p).unwrap();
        assert_eq!(json["serving_sector"]["station"], named.station);
        assert!(json["directions"]["uplink"]["sinr_db"].is_number());
        // The paper's WiFi probe names its station (one sector, 0) and has one direction.
        let paper = Scenario::preset(Preset::Paper, 25, 7).unwrap();
        let q = probe(&paper, PointM::new(300.0, 300.0), None);
        assert_eq!(q.budget.serving_sector.unwrap().sector, 0);
        assert!(q.budget.directions.is_none());
    }

    #[test]
    fn the_city_probe_lists_every_sector_and_its_map_value() {
        let sc = Scenario::preset(Preset::City, 0, 7).unwrap();
        let p = probe(&sc, PointM::new(1100.0, 1050.0), Some(100.0));
        assert_eq!(p.model, "uma-av");
        assert_eq!(p.budget.sectors.len(), 57);
        let i = p.budget.serving.unwrap();
        let best = p
            .budget
            .sectors
            .iter()
            .map(|s| s.rx_power_dbm)
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(p.budget.sectors[i].rx_power_dbm, best);
        assert!(p.budget.interference_dbm.is_some());
        assert!((0.0..=1.0).contains(&p.budget.p_loss));
        // UMa-AV at 100 m is in the aerial band: LoS probability and NLoS loss both present.
        assert!(p
            .budget
            .sectors
            .iter()
            .all(|s| s.pathloss_nlos_db.is_some()));
    }
}
