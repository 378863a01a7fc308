//! Reference tests: published values and the independent scipy vectors of
//! `tests/data/radio_vectors.json` (independently computed values of the radio formulas).

use serde_json::Value;
use trackplan_radio::*;

fn vectors() -> Value {
    let text = include_str!("data/radio_vectors.json");
    serde_json::from_str(text).expect("radio_vectors.json parses")
}

fn f(v: &Value) -> f64 {
    v.as_f64().expect("number")
}

/// `|got - want| <= rel * |want| + abs`.
fn close(got: f64, want: f64, rel: f64, abs: f64) -> bool {
    (got - want).abs() <= rel * want.abs() + abs
}

#[test]
fn free_space_loss_published_and_vectors() {
    // 2.4 GHz, 100 m: 80.05 dB.
    assert!((free_space_path_loss_db(100.0, 2.4e9).0 - 80.05).abs() < 0.005);
    let v = vectors();
    let freq = f(&v["constants"]["frequency_hz"]);
    assert!(close(
        wavelength_m(freq),
        f(&v["constants"]["wavelength_m"]),
        1e-15,
        0.0
    ));
    for case in v["free_space_path_loss_db"].as_array().unwrap() {
        let d = f(&case["distance_m"]);
        let got = free_space_path_loss_db(d, freq).0;
        assert!(close(got, f(&case["loss_db"]), 1e-9, 0.0), "d {d}: {got}");
        // The gain is the inverse of the loss.
        let g = friis_gain(d, wavelength_m(freq));
        assert!(close(-Db::from_linear(g).0, got, 1e-12, 0.0));
    }
}

#[test]
fn bpsk_eq10_published_and_vectors() {
    for (db, want) in [
        (0.0, 7.865e-2),
        (4.0, 1.250e-2),
        (8.0, 1.909e-4),
        (10.0, 3.872e-6),
    ] {
        let got = bpsk_ser(Db(db).to_linear());
        // Published to 4 significant digits.
        assert!(close(got, want, 5e-4, 0.0), "{db} dB: {got}");
    }
    for case in vectors()["bpsk_ber_eq10"].as_array().unwrap() {
        let x = Db(f(&case["es_n0_db"])).to_linear();
        let want = f(&case["ber"]);
        assert!(close(bpsk_ser(x), want, 1e-9, 0.0), "{case}");
        assert!(close(ber_gray(Modulation::Bpsk, x), want, 1e-9, 0.0));
    }
}

#[test]
fn mqam_eq11_vectors() {
    // Tolerance: relative 1e-9 plus absolute 1e-15. scipy evaluated 1 - (1 - q)^2 literally,
    // which loses everything below ~1e-16 (its 0.0 at M = 4, 20-25 dB, and 2.66e-15 at M = 16,
    // 25 dB are cancellation residues) and carries an absolute error of a few 1e-16 elsewhere
    // (rel. 1e-8 at M = 4, 15 dB where SER = 1.9e-8). We evaluate q (2 - q), exact to rounding.
    for case in vectors()["mqam_ser_eq11"].as_array().unwrap() {
        let m = case["m"].as_u64().unwrap() as u32;
        let x = Db(f(&case["es_n0_db"])).to_linear();
        let ser = mqam_ser(m, x);
        assert!(close(ser, f(&case["ser"]), 1e-9, 1e-15), "{case}: {ser}");
        let modulation = match m {
            4 => Modulation::Qpsk,
            16 => Modulation::Qam16,
            64 => Modulation::Qam64,
            _ => unreachable!("vectors hold M = 4, 16, 64"),
        };
        let ber = ber_gray(modulation, x);
        assert!(
            close(ber, f(&case["ber_gray"]), 1e-9, 1e-15),
            "{case}: {ber}"
        );
    }
}

#[test]
fn binomial_cdf_vector() {
    let got = binomial_cdf(45, 3000, 0.01);
    assert!(close(got, 0.996_213_912_691_592, 1e-9, 0.0), "{got}");
    for case in vectors()["binomial_cdf"].as_array().unwrap() {
        let got = binomial_cdf(
            case["k"].as_u64().unwrap(),
            case["n"].as_u64().unwrap(),
            f(&case["p"]),
        );
        assert!(close(got, f(&case["cdf"]), 1e-9, 0.0), "{case}: {got}");
    }
}

#[test]
fn frame_success_eq12_vectors() {
    // JSON uses k = 1600 (D = 200 bytes) and n = floor(k / CR) (2133 for CR = 3/4, 1920 for
    // CR = 0.8333333333333334). Tolerance: relative 1e-6 plus absolute 1e-12, as asked; the
    // second check shows the tails down to 1e-86 are also right in relative terms (measured
    // worst relative error 1.8e-12).
    for case in vectors()["frame_success_eq12_paper_decoder"]
        .as_array()
        .unwrap()
    {
        let k = case["k_bits"].as_u64().unwrap();
        let cr = f(&case["code_rate"]);
        assert_eq!(
            coded_bits(k, cr),
            case["n_bits"].as_u64().unwrap(),
            "{case}"
        );
        let got = paper_frame_success(f(&case["ber"]), cr, k);
        let want = f(&case["frame_success"]);
        assert!(close(got, want, 1e-6, 1e-12), "{case}: {got}");
        // The tiny tails are accurate in relative terms as well.
        assert!(close(got, want, 1e-6, 1e-300), "{case}: {got} (relative)");
    }
}

#[test]
fn frame_success_through_the_mcs_path() {
    // frame_success(Paper, ..) = eq. 12 on ber_gray(Es/N0).
    let table = default_amc_table();
    let esn0 = Db(2.0);
    let want = paper_frame_success(ber_gray(Modulation::Qpsk, esn0.to_linear()), 0.75, 1600);
    let got = frame_success(Decoder::Paper, &table[2], esn0, Db(0.0), 1600);
    assert!(close(got, want, 1e-15, 0.0));
}

#[test]
fn hexagon_means_table1_vectors() {
    let v = vectors();
    let h = &v["hexagon_mean_friis_table1"];
    let a = f(&h["au_radius_m"]);
    let pt = f(&h["tx_power_dbm"]);
    let gains: f64 = h["gains_dbi"].as_array().unwrap().iter().map(f).sum();
    let prop = Propagation::new(
        PropagationRule::FreeSpace,
        f(&v["constants"]["frequency_hz"]),
    )
    .unwrap();
    let crossover = Propagation::new(PropagationRule::Crossover, 2.4e9).unwrap();
    for case in h["cases"].as_array().unwrap() {
        let off = case["station_offset_m"].as_array().unwrap();
        let dz = f(&case["height_difference_m"]);
        let (cx, cy) = (120.0, 80.0);
        let bs = [cx + f(&off[0]), cy + f(&off[1]), 8.0];
        let z_uav = 8.0 + dz;
        let mean = prop.hex_mean_gain(cx, cy, a, z_uav, bs);
        let got = Dbm(pt) + Db(gains) + Db::from_linear(mean);
        let want = f(&case["mean_rx_power_dbm"]);
        assert!((got.0 - want).abs() < 1e-3, "{case}: {got:?}");
        let centre = Dbm(pt) + Db(gains) + Db::from_linear(prop.gain([cx, cy, z_uav], bs));
        assert!(
            (centre.0 - f(&case["centre_rx_power_dbm"])).abs() < 1e-9,
            "{case}"
        );
        // Within 250 m the default (crossover) rule is free space.
        let m2 = crossover.hex_mean_gain(cx, cy, a, z_uav, bs);
        assert!((m2 / mean - 1.0).abs() < 1e-12);
    }
}

#[test]
fn two_ray_switch_points() {
    let v = vectors();
    let t = &v["two_ray"];
    let (ht, hr) = (f(&t["ht_m"]), f(&t["hr_m"]));
    let lambda = wavelength_m(2.4e9);
    let dc = crossover_distance_m(ht, hr, lambda);
    assert!(close(dc, f(&t["crossover_m"]), 1e-12, 0.0));
    assert!((dc - 8048.04).abs() < 0.005);
    // Exactly equal at d_c: two-ray and Friis both on the ground distance (to rounding).
    assert!(close(
        two_ray_gain(dc, ht, hr),
        friis_gain(dc, lambda),
        1e-14,
        0.0
    ));
    // With Friis on the 3-D distance (Δz = 2 m), as Propagation::gain does, they differ by
    // 10 log10(1 + Δz²/d_c²) = 2.7e-7 dB.
    let p = Propagation::default();
    let below = p.gain([0.0, 0.0, ht], [dc * (1.0 - 1e-12), 0.0, hr]);
    let above = p.gain([0.0, 0.0, ht], [dc * (1.0 + 1e-12), 0.0, hr]);
    let gap_db = Db::from_linear(above / below).0;
    let want_gap = 10.0 * (1.0 + 4.0 / (dc * dc)).log10();
    assert!((gap_db - want_gap).abs() < 1e-9, "{gap_db} vs {want_gap}");

    let ds = fresnel_switch_distance_m(ht, hr, lambda);
    assert!(close(ds, f(&t["fresnel_switch_m"]), 1e-12, 0.0));
    assert!((ds - 2049.42).abs() < 0.005);
    // Jump at the Fresnel switch, ground-distance forms: 11.88 dB.
    let jump = Db::from_linear(two_ray_gain(ds, ht, hr) / friis_gain(ds, lambda)).0;
    assert!(close(jump, f(&t["jump_db_at_fresnel_switch"]), 1e-12, 0.0));
    assert!((jump - 11.88).abs() < 0.005);
    // Equal heights: 10 log10(π²) = 9.94 dB.
    let ds_eq = fresnel_switch_distance_m(10.0, 10.0, lambda);
    let jump_eq = Db::from_linear(two_ray_gain(ds_eq, 10.0, 10.0) / friis_gain(ds_eq, lambda)).0;
    assert!((jump_eq - 9.94).abs() < 0.005, "{jump_eq}");
    assert!((jump_eq - 20.0 * std::f64::consts::PI.log10()).abs() < 1e-12);
    // Through Propagation::gain with the Fresnel rule (3-D Friis): the same jump to 1e-5 dB.
    let fr = Propagation::new(PropagationRule::Fresnel, 2.4e9).unwrap();
    let lo = fr.gain([0.0, 0.0, ht], [ds * (1.0 - 1e-12), 0.0, hr]);
    let hi = fr.gain([0.0, 0.0, ht], [ds * (1.0 + 1e-12), 0.0, hr]);
    assert!((Db::from_linear(hi / lo).0 - jump).abs() < 1e-5);
}
