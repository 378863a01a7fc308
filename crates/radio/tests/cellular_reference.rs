//! Reference tests of the cellular models: the values of the issue (computed from TR 36.777
//! Annex B), values computed independently (Python, `math` only) from the formulas as printed
//! in TR 36.777 Tables B-1 to B-3 and TR 38.901 Tables 7.4.1-1 and 7.4.2-1, the published
//! TR 38.901 Table 7.3-1 pattern values, and the expected loss of the LTE chain against brute
//! force integration.

use trackplan_radio::*;

fn strict(s: AerialScenario, f: f64) -> AerialChannel {
    AerialChannel::new(s, f, RangePolicy::Strict).unwrap()
}

/// `(scenario, frequency, d2d, h_bs, h_ut) -> (p_los, pl_los, pl_nlos or NaN, sigma_los)`.
type Case = (AerialScenario, f64, f64, f64, f64, f64, f64, f64, f64);

#[test]
fn issue_values() {
    // UMa-AV, 100 m, 1000 m, station 25 m, 2 GHz: 0.8533, 100.05 dB, 117.00 dB.
    let l = strict(AerialScenario::UmaAv, 2e9)
        .large_scale(1000.0, 25.0, 100.0)
        .unwrap();
    assert_eq!(format!("{:.4}", l.p_los), "0.8533");
    assert_eq!(format!("{:.2}", l.los.loss_db.0), "100.05");
    assert_eq!(format!("{:.2}", l.nlos.unwrap().loss_db.0), "117.00");
    // UMi-AV, 50 m, 500 m, station 10 m, 2 GHz: 0.3789, 94.71 dB.
    let l = strict(AerialScenario::UmiAv, 2e9)
        .large_scale(500.0, 10.0, 50.0)
        .unwrap();
    assert_eq!(format!("{:.4}", l.p_los), "0.3789");
    assert_eq!(format!("{:.2}", l.los.loss_db.0), "94.71");
    // RMa-AV, 30 m, 1000 m, station 35 m, 0.7 GHz: 0.9087, 93.07 dB.
    let l = strict(AerialScenario::RmaAv, 0.7e9)
        .large_scale(1000.0, 35.0, 30.0)
        .unwrap();
    assert_eq!(format!("{:.4}", l.p_los), "0.9087");
    assert_eq!(format!("{:.2}", l.los.loss_db.0), "93.07");
}

#[test]
fn independent_values_aerial_and_terrestrial() {
    use AerialScenario::*;
    let nan = f64::NAN;
    let cases: [Case; 9] = [
        // Aerial rows (TR 36.777).
        (
            UmaAv,
            2e9,
            300.0,
            25.0,
            50.0,
            0.940_270_337_040_128_5,
            88.550_328_128_649_17,
            105.501_321_637_030_17,
            3.335_806_123_124_137_4,
        ),
        (
            UmiAv,
            2e9,
            1500.0,
            10.0,
            100.0,
            0.139_552_626_215_177_5,
            104.429_121_102_540_2,
            127.373_004_304_833_83,
            2.0,
        ),
        (
            RmaAv,
            0.7e9,
            2000.0,
            35.0,
            20.0,
            0.597_674_760_411_662_6,
            100.508_082_924_266_4,
            110.118_009_191_732_34,
            3.830_841_628_089_379_6,
        ),
        (
            RmaAv,
            0.7e9,
            3000.0,
            35.0,
            120.0,
            1.0,
            99.437_225_889_545_89,
            nan,
            2.418_347_668_339_950_7,
        ),
        // Terrestrial rows (TR 38.901), beyond and before the breakpoints.
        (
            UmaAv,
            2e9,
            500.0,
            25.0,
            1.5,
            0.036_344_584_256_616_304,
            96.884_843_473_643_68,
            125.055_072_837_462_62,
            4.0,
        ),
        (
            UmaAv,
            2e9,
            200.0,
            25.0,
            20.0,
            0.325_726_320_045_488_4,
            84.646_244_659_784_34,
            98.390_154_308_438_43,
            4.0,
        ),
        (
            UmiAv,
            2e9,
            300.0,
            10.0,
            1.5,
            0.060_225_947_307_834_36,
            97.987_327_610_878_68,
            116.260_470_261_187,
            4.0,
        ),
        (
            RmaAv,
            0.7e9,
            2000.0,
            35.0,
            1.5,
            0.136_695_425_445_523_85,
            105.415_501_119_093_14,
            128.067_658_851_096_7,
            6.0,
        ),
        (
            RmaAv,
            0.7e9,
            500.0,
            35.0,
            1.5,
            (-0.49f64).exp(),
            84.632_521_720_874_66,
            nan,
            4.0,
        ),
    ];
    for (s, f, d, hb, hu, p, los, nlos, sig) in cases {
        let l = strict(s, f).large_scale(d, hb, hu).unwrap();
        let at = format!("{} d={d} h_bs={hb} h_ut={hu}", s.name());
        assert!((l.p_los - p).abs() < 1e-9, "{at}: p_los {}", l.p_los);
        assert!(
            (l.los.loss_db.0 - los).abs() < 1e-6,
            "{at}: los {:?}",
            l.los
        );
        assert!(
            (l.los.sigma_db.0 - sig).abs() < 1e-9,
            "{at}: sigma {:?}",
            l.los
        );
        if nlos.is_finite() {
            let n = l.nlos.unwrap();
            assert!((n.loss_db.0 - nlos).abs() < 1e-6, "{at}: nlos {n:?}");
        }
    }
    // σ of the NLoS rows.
    let l = strict(UmaAv, 2e9).large_scale(300.0, 25.0, 50.0).unwrap();
    assert_eq!(l.nlos.unwrap().sigma_db, Db(6.0));
    let l = strict(UmiAv, 2e9).large_scale(300.0, 10.0, 50.0).unwrap();
    assert_eq!(l.nlos.unwrap().sigma_db, Db(8.0));
    // Breakpoints of the terrestrial rows.
    assert!((effective_breakpoint_distance_m(25.0, 1.5, 2e9) - 320.0).abs() < 1e-9);
    assert!((effective_breakpoint_distance_m(10.0, 1.5, 2e9) - 120.0).abs() < 1e-9);
    assert!((rma_breakpoint_distance_m(35.0, 1.5, 0.7e9) - 769.690_200_129_499_3).abs() < 1e-6);
}

#[test]
fn published_pattern_values() {
    // TR 38.901 Table 7.3-1: 8 dBi, -3 dB at 32.5°, 30 dB floor.
    assert_eq!(element_gain_dbi(90.0, 0.0), Db(8.0));
    assert!((element_gain_dbi(90.0, 32.5).0 - 5.0).abs() < 1e-12);
    assert!((element_gain_dbi(122.5, 0.0).0 - 5.0).abs() < 1e-12);
    assert!((element_gain_dbi(90.0, 180.0).0 + 22.0).abs() < 1e-12);
    // A tri-sector site: the sector at 150° sees a point at azimuth 150° on its boresight, and
    // a point at 30° (another sector's boresight) 120° off: at the floor's neighbourhood.
    let t = Sector::tri_sector(0.0, 0.0, 1, 0.5).unwrap();
    let off = |az: f64| [az.to_radians().cos(), az.to_radians().sin(), 0.0];
    assert!((t[1].gain_dbi_towards(off(150.0)).0 - 8.0).abs() < 1e-9);
    assert!((t[1].gain_dbi_towards(off(30.0)).0 + 22.0).abs() < 1e-9);
    // Halfway between two boresights (90°): 60° off each, 12 (60/65)² = 10.2 dB down.
    let g = t[0].gain_dbi_towards(off(90.0)).0;
    assert!(
        (g - (8.0 - 12.0 * (60.0f64 / 65.0).powi(2))).abs() < 1e-9,
        "{g}"
    );
}

#[test]
fn noise_and_sinr() {
    let n = thermal_noise_dbm(10e6, Db(9.0)).unwrap();
    assert!((n.0 + 95.0).abs() < 1e-12);
    let load = Load::new(1.0).unwrap();
    // Serving -70 dBm, two interferers at -75 dBm, noise -95 dBm.
    let sinr = downlink_sinr(Dbm(-70.0), n, [Dbm(-75.0), Dbm(-75.0)], load);
    let want = -70.0 - 10.0 * (10f64.powf(-9.5) + 2.0 * 10f64.powf(-7.5)).log10();
    assert!((sinr.0 - want).abs() < 1e-9);
}

#[test]
fn lte_expected_loss_matches_brute_force() {
    let table = cqi_amc_table(10e6).unwrap();
    let breaks = lte_breakpoints_db(&table);
    let loss = |s: f64| evaluate_lte_link(Db(s), &table).p_loss;
    let brute = |mu: f64, sigma: f64| {
        let n = 400_000;
        let h = 20.0 / n as f64;
        let mut s = 0.0;
        for i in 0..=n {
            let z = -10.0 + i as f64 * h;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 };
            s += w * loss(mu + sigma * z) * (-0.5 * z * z).exp();
        }
        s * h / (2.0 * std::f64::consts::PI).sqrt()
    };
    let mut worst: f64 = 0.0;
    for sigma in [3.0, 6.0] {
        for k in 0..=6 {
            let mu = -10.0 + 5.0 * k as f64;
            let a = expect_normal_piecewise(mu, sigma, &breaks, loss);
            worst = worst.max((a - brute(mu, sigma)).abs());
        }
    }
    // Measured: 1.1e-5; the bound is 1e-4 in absolute loss probability.
    assert!(worst < 1e-4, "worst {worst}");
    // At high SINR the BLER vanishes, at low SINR nothing is decoded.
    assert!(loss(40.0) < 1e-12 && loss(-20.0) == 1.0);
    assert_eq!(CQI_TABLE.len(), 15);
}
