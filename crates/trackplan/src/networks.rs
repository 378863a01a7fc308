//! Several networks (`[[networks]]`): a message is delivered when any network delivers it.
//!
//! The drone sends each position message over every network (one modem per network, or a modem
//! that keeps several links at once). With the networks independent, the message is lost only if
//! every network loses it, so an AU's loss is the product of the networks' losses:
//!
//! `P_i = Π_k P_i,k`
//!
//! (`docs/model.md` says when the networks are not independent and what trackplan then
//! assumes). Each network's map is computed alone, with its own radio, stations and seed
//! ([`crate::scenario::network_seed`]); [`combine`] then makes the scenario's map, whose every
//! column but the loss is the best network's (the lowest loss at the AU, ties to the first).

use crate::lossmap::{AuCoverage, CellStates};

/// The loss of a message sent over independent networks whose losses are `losses`:
/// `P = Π_k P_k` (1 for no network).
pub fn combined_loss(losses: &[f64]) -> f64 {
    losses.iter().product()
}

/// The standard error of [`combined_loss`] from independent estimates `(P_k, se_k)`, by the delta
/// method: `se² = Σ_k (se_k Π_{j≠k} P_j)²`.
pub fn combined_loss_se(estimates: &[(f64, f64)]) -> f64 {
    (0..estimates.len())
        .map(|k| {
            let others: f64 = estimates
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != k)
                .map(|(_, e)| e.0)
                .product();
            (estimates[k].1 * others).powi(2)
        })
        .sum::<f64>()
        .sqrt()
}

/// One network's loss map inside a map of several networks. Its `serving_bs` are indices into
/// the scenario's stations (every network's, in network order).
#[derive(Clone, Debug)]
pub struct NetworkMap {
    name: String,
    cellular: bool,
    cells: Vec<AuCoverage>,
    obstruction_db: Option<Vec<f64>>,
}

impl NetworkMap {
    /// A network's map.
    pub fn new(
        name: &str,
        cellular: bool,
        cells: Vec<AuCoverage>,
        obstruction_db: Option<Vec<f64>>,
    ) -> NetworkMap {
        NetworkMap {
            name: name.to_string(),
            cellular,
            cells,
            obstruction_db,
        }
    }

    /// The network's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Whether the network's model is cellular.
    pub fn is_cellular(&self) -> bool {
        self.cellular
    }

    /// Every AU, in id order.
    pub fn cells(&self) -> &[AuCoverage] {
        &self.cells
    }

    /// With an elevation model (a paper network): the serving link's diffraction loss per AU, dB.
    pub fn obstruction_db(&self) -> Option<&[f64]> {
        self.obstruction_db.as_deref()
    }
}

/// One AU over several networks, `cells` its value in each: the best network (lowest loss, ties
/// to the first) and the AU's value, which is the best network's with the loss and frame success
/// of [`combined_loss`]. With any cellular network the state columns are kept: the best
/// network's percentiles and serving share (for a paper network, whose SINR does not vary over
/// states, its SINR and 1), and the standard error of [`combined_loss_se`].
pub fn combine_cell(cells: &[&AuCoverage]) -> (usize, AuCoverage) {
    let best = (0..cells.len()).fold(0, |b, k| {
        if cells[k].p_loss < cells[b].p_loss {
            k
        } else {
            b
        }
    });
    let losses: Vec<f64> = cells.iter().map(|c| c.p_loss).collect();
    let p_loss = combined_loss(&losses);
    let mut out = cells[best].clone();
    out.p_loss = p_loss;
    out.frame_success = 1.0 - p_loss;
    if cells.iter().any(|c| c.states.is_some()) {
        let estimates: Vec<(f64, f64)> = cells
            .iter()
            .map(|c| (c.p_loss, c.states.map_or(0.0, |s| s.p_loss_se)))
            .collect();
        let b = cells[best];
        out.states = Some(CellStates {
            p_loss_se: combined_loss_se(&estimates),
            ..b.states.unwrap_or(CellStates {
                sinr_p10_db: b.sinr_db,
                sinr_p50_db: b.sinr_db,
                serving_share: 1.0,
                p_loss_se: 0.0,
            })
        });
    }
    (best, out)
}

/// The scenario's map from its networks' maps (all over the same grid): per AU, the best
/// network's index and the combined value ([`combine_cell`]).
pub fn combine(maps: &[NetworkMap]) -> (Vec<AuCoverage>, Vec<u8>) {
    let n = maps.first().map_or(0, |m| m.cells.len());
    let mut cells = Vec::with_capacity(n);
    let mut best = Vec::with_capacity(n);
    let mut row: Vec<&AuCoverage> = Vec::with_capacity(maps.len());
    for i in 0..n {
        row.clear();
        row.extend(maps.iter().map(|m| &m.cells[i]));
        let (k, c) = combine_cell(&row);
        best.push(k as u8);
        cells.push(c);
    }
    (cells, best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use trackplan_hex::AuId;

    fn au(p_loss: f64, sinr_db: f64, states: Option<(f64, f64)>) -> AuCoverage {
        AuCoverage {
            id: AuId::new(3),
            q: 1,
            r: 2,
            x_m: 15.0,
            y_m: 8.66,
            serving_bs: 0,
            rx_power_dbm: -70.0,
            sinr_db,
            mcs: Some(2),
            ber: 1e-6,
            frame_success: 1.0 - p_loss,
            p_loss,
            serving_sector: states.map(|_| 1),
            p_los: states.map(|_| 0.5),
            states: states.map(|(p50, se)| CellStates {
                sinr_p10_db: p50 - 6.0,
                sinr_p50_db: p50,
                serving_share: 0.75,
                p_loss_se: se,
            }),
        }
    }

    #[test]
    fn two_independent_networks_lose_a_message_with_the_product_of_their_losses() {
        // By hand: LTE loses 0.2 (se 0.02), WiFi 0.35 (exact): 0.2 x 0.35 = 0.07, delivered
        // with 0.93; se = 0.02 x 0.35 = 0.007.
        let lte = au(0.2, 3.0, Some((2.5, 0.02)));
        let wifi = au(0.35, 12.0, None);
        let (best, c) = combine_cell(&[&wifi, &lte]);
        assert_eq!(best, 1);
        assert!((c.p_loss - 0.07).abs() < 1e-15, "{}", c.p_loss);
        assert!((c.frame_success - 0.93).abs() < 1e-15);
        let st = c.states.unwrap();
        assert!((st.p_loss_se - 0.007).abs() < 1e-15, "{}", st.p_loss_se);
        // The other columns are the best network's (LTE here).
        assert_eq!(
            (c.sinr_db, st.sinr_p50_db, c.serving_sector),
            (3.0, 2.5, Some(1))
        );
        // A paper network as the best one keeps its SINR as the percentiles, served always.
        let good_wifi = au(0.01, 20.0, None);
        let (best, c) = combine_cell(&[&lte, &good_wifi]);
        assert_eq!(best, 1);
        let st = c.states.unwrap();
        assert_eq!(
            (st.sinr_p10_db, st.sinr_p50_db, st.serving_share),
            (20.0, 20.0, 1.0)
        );
        assert!((c.p_loss - 0.002).abs() < 1e-15);
        // se = sqrt((0.02 x 0.01)^2 + 0) = 0.0002.
        assert!((st.p_loss_se - 0.0002).abs() < 1e-15);
        // Three networks: 0.5 x 0.4 x 0.1 = 0.02; the delta method by hand:
        // se^2 = (0.05 x 0.04)^2 + (0.04 x 0.05)^2 + (0.01 x 0.2)^2 = 3 x 0.002^2.
        let est = [(0.5, 0.05), (0.4, 0.04), (0.1, 0.01)];
        assert!((combined_loss(&[0.5, 0.4, 0.1]) - 0.02).abs() < 1e-15);
        assert!((combined_loss_se(&est) - 3f64.sqrt() * 0.002).abs() < 1e-15);
        // Two paper networks: no state columns; a network that always loses changes nothing.
        let (_, c) = combine_cell(&[&wifi, &au(1.0, -5.0, None)]);
        assert!(c.states.is_none());
        assert_eq!(c.p_loss, 0.35);
        // Ties go to the first network.
        assert_eq!(combine_cell(&[&wifi, &wifi.clone()]).0, 0);
    }
}
