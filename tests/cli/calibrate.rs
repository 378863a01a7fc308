//! `trackplan calibrate`: a synthetic log in, a fitted scenario, a report and a residual map out;
//! bad logs refused with their line and nothing written.

use crate::common;

use std::fs;

use common::run_in;

#[test]
fn a_synthetic_log_is_fitted_and_the_fitted_scenario_is_used_by_coverage() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (code, _, err) = run_in(
        d,
        &[
            "calibrate",
            "--preset",
            "city",
            "--origin",
            "48.1,11.5",
            "--synthesize",
            "--positions",
            "1000",
            "--true-offset-db",
            "6",
            "--true-shadowing-scale",
            "1.2",
            "--synth-seed",
            "3",
            "--out",
            "log.csv",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let log = fs::read_to_string(d.join("log.csv")).unwrap();
    assert!(log.starts_with("time_s,lat_deg,lon_deg,alt_m,cell,rsrp_dbm,serving\n"));
    assert_eq!(log.lines().count(), 1 + 4000);
    let (code, _, err) = run_in(
        d,
        &[
            "calibrate",
            "--preset",
            "city",
            "--origin",
            "48.1,11.5",
            "--measurements",
            "log.csv",
            "--out",
            "fitted.toml",
            "--report",
            "report.json",
            "--map",
            "residuals.png",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("1000 positions, 4000 cells"), "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("report.json")).unwrap()).unwrap();
    let offset = report["offset_db"].as_f64().unwrap();
    let se = report["offset_se_db"].as_f64().unwrap();
    assert!((offset - 6.0).abs() < 0.5 && se > 0.0, "{report}");
    assert!((report["shadowing_scale"].as_f64().unwrap() - 1.2).abs() < 0.15);
    assert!(report["naive_offset_db"].as_f64().unwrap() < 5.0);
    let cv = &report["cross_validation"];
    assert!(cv["before"]["bias_db"].as_f64().unwrap() < -4.0, "{cv}");
    assert!(cv["after"]["bias_db"].as_f64().unwrap().abs() < 1.0, "{cv}");
    assert!(fs::read(d.join("residuals.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let fitted = fs::read_to_string(d.join("fitted.toml")).unwrap();
    assert!(fitted.contains("pathloss_offset_db = ") && fitted.contains("shadowing_scale = "));
    // Every command reads the fitted values: the coverage map differs from the preset's.
    let (code, _, err) = run_in(d, &["coverage", "fitted.toml", "--out", "fitted.csv"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run_in(d, &["coverage", "--preset", "city", "--out", "base.csv"]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(
        fs::read(d.join("fitted.csv")).unwrap(),
        fs::read(d.join("base.csv")).unwrap()
    );
}

#[test]
fn bad_logs_are_refused_with_their_line_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let header = "time_s,x_m,y_m,alt_m,cell,rsrp_dbm,serving\n";
    for (body, want) in [
        (
            "0,500,500,50,0:0,-80,1\n0,500,500,50,42:0,-85,0\n",
            "line 3: cell \"42:0\": unknown station",
        ),
        (
            "0,500,500,50,0:0,-80,1\n0,500,500,50,0:0,-80,0\n",
            "line 3: cell 0:0 is logged twice",
        ),
        ("0,500,500,50,0:0,-5,1\n", "line 2: RSRP -5 dBm"),
        (
            "0,500,500,50,0:0,nan,1\n",
            "line 2: rsrp_dbm: must be finite",
        ),
        (
            "0,-20,500,50,0:0,-80,1\n",
            "line 2: the position (-20.0, 500.0) m is outside the area",
        ),
    ] {
        fs::write(d.join("bad.csv"), format!("{header}{body}")).unwrap();
        let (code, _, err) = run_in(
            d,
            &[
                "calibrate",
                "--preset",
                "city",
                "--measurements",
                "bad.csv",
                "--out",
                "f.toml",
                "--report",
                "r.json",
            ],
        );
        assert_eq!(code, 2, "{body}: {err}");
        assert!(
            err.contains("bad.csv") && err.contains(want),
            "{body}: {err}"
        );
        assert!(!d.join("f.toml").exists() && !d.join("r.json").exists());
    }
    fs::write(
        d.join("cols.csv"),
        "time_s,x_m,y_m,alt_m,cell,serving\n0,1,1,50,0:0,1\n",
    )
    .unwrap();
    let (code, _, err) = run_in(
        d,
        &[
            "calibrate",
            "--preset",
            "city",
            "--measurements",
            "cols.csv",
            "--out",
            "f.toml",
        ],
    );
    assert_eq!(code, 2);
    assert!(err.contains("line 1: missing column `rsrp_dbm`"), "{err}");
    // A paper scenario has no cellular model to calibrate.
    fs::write(
        d.join("ok.csv"),
        format!("{header}0,500,500,50,0:0,-80,1\n"),
    )
    .unwrap();
    let (code, _, err) = run_in(
        d,
        &[
            "calibrate",
            "--preset",
            "demo",
            "--measurements",
            "ok.csv",
            "--out",
            "f.toml",
        ],
    );
    assert_eq!(code, 2);
    assert!(err.contains("needs a cellular scenario"), "{err}");
    assert!(!d.join("f.toml").exists());
}
