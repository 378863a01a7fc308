//! Integration tests of `trackplan scenario|coverage|plan|export|demo` through the real binary.

use crate::common;

use std::path::Path;

use common::*;
use serde_json::Value;

// ---------------------------------------------------------------------------------------------
// Bad input: exit code 2, a message naming the field, no panic, no output file.
// ---------------------------------------------------------------------------------------------

/// Scenario files that must be refused, and what the message must name.
const BAD_SCENARIOS: &[(&str, &str, &[&str])] = &[
    (
        "unknown_field",
        "[area]\nwidthh = 3.0\n[stations]\nrandom = { count = 3 }\n",
        &["widthh"],
    ),
    (
        "unknown_top_level",
        "colour = \"red\"\n[stations]\nrandom = { count = 3 }\n",
        &["colour"],
    ),
    (
        "delta_above_one",
        "[mission]\ndelta = 1.5\n[stations]\nrandom = { count = 3 }\n",
        &["mission.delta", "1.5"],
    ),
    (
        "delta_zero",
        "[mission]\ndelta = 0.0\n[stations]\nrandom = { count = 3 }\n",
        &["mission.delta"],
    ),
    (
        "delta_negative",
        "[mission]\ndelta = -0.2\n[stations]\nrandom = { count = 3 }\n",
        &["mission.delta"],
    ),
    (
        "au_radius_zero",
        "[area]\nau_radius_m = 0.0\n[stations]\nrandom = { count = 3 }\n",
        &["area.au_radius_m"],
    ),
    (
        "au_radius_negative",
        "[area]\nau_radius_m = -5.0\n[stations]\nrandom = { count = 3 }\n",
        &["area.au_radius_m"],
    ),
    (
        "width_zero",
        "[area]\nwidth_m = 0.0\n[stations]\nrandom = { count = 3 }\n",
        &["area.width_m"],
    ),
    (
        "nan_altitude",
        "[uav]\naltitude_m = nan\n[stations]\nrandom = { count = 3 }\n",
        &["uav.altitude_m"],
    ),
    (
        "nan_delta",
        "[mission]\ndelta = nan\n[stations]\nrandom = { count = 3 }\n",
        &["mission.delta"],
    ),
    (
        "nan_station",
        "[stations]\n[[stations.list]]\nx_m = nan\ny_m = 10.0\n",
        &["stations.list[0].x_m"],
    ),
    (
        "inf_power",
        "[uav]\ntx_power_dbm = inf\n[stations]\nrandom = { count = 3 }\n",
        &["uav.tx_power_dbm"],
    ),
    (
        "station_outside",
        "[stations]\n[[stations.list]]\nx_m = 10.0\ny_m = 10.0\n[[stations.list]]\nx_m = 500.0\ny_m = 1.0\n",
        &["stations.list[1]", "outside"],
    ),
    (
        "origin_outside",
        "[mission]\norigin_m = [-5.0, 0.0]\n[stations]\nrandom = { count = 3 }\n",
        &["mission.origin_m", "outside"],
    ),
    (
        "destination_outside",
        "[mission]\ndestination_m = [10.0, 900.0]\n[stations]\nrandom = { count = 3 }\n",
        &["mission.destination_m", "outside"],
    ),
    ("no_stations", "[stations]\n", &["stations"]),
    (
        "zero_random_stations",
        "[stations]\nrandom = { count = 0 }\n",
        &["stations.random.count"],
    ),
    (
        "stations_table_missing",
        "[area]\nwidth_m = 100.0\n",
        &["stations"],
    ),
    (
        "wrong_type",
        "[area]\nwidth_m = \"wide\"\n[stations]\nrandom = { count = 3 }\n",
        &["width_m"],
    ),
];

#[test]
fn bad_scenario_files_exit_2_naming_the_field_and_write_nothing() {
    let dir = tempdir();
    for (k, (name, text, needles)) in BAD_SCENARIOS.iter().enumerate() {
        // A neutral file name: the message must name the field, not merely echo the file name.
        let file = format!("case{k}.toml");
        std::fs::write(dir.path().join(&file), text).unwrap();
        let before = list_dir(dir.path());
        let err = bad_in(dir.path(), &["coverage", &file, "--out", "x.csv"], needles);
        assert!(
            err.contains(&file),
            "{name}: the message should name the file:\n{err}"
        );
        bad_in(
            dir.path(),
            &["plan", &file, "--out", "p.json", "--map", "m.svg"],
            needles,
        );
        bad_in(
            dir.path(),
            &["export", &file, "--instance", "i.json"],
            needles,
        );
        bad_in(dir.path(), &["scenario", &file, "--out", "s.toml"], needles);
        // Nothing written: no output, no temporary file left behind.
        assert_eq!(list_dir(dir.path()), before, "{name}: files appeared");
    }
}

#[test]
fn bad_flags_exit_2_and_write_nothing() {
    let dir = tempdir();
    let d = dir.path();
    bad_cases_in(
        d,
        &[
            (
                &[
                    "plan", "--preset", "paper", "--delta", "1.5", "--out", "p.json",
                ],
                &["--delta", "1.5"],
            ),
            (
                &[
                    "plan", "--preset", "paper", "--delta", "0", "--out", "p.json",
                ],
                &["--delta"],
            ),
            (
                &[
                    "plan", "--preset", "paper", "--delta", "NaN", "--out", "p.json",
                ],
                &["--delta"],
            ),
            (
                &[
                    "export",
                    "--preset",
                    "demo",
                    "--delta",
                    "2",
                    "--instance",
                    "i.json",
                ],
                &["--delta"],
            ),
            // An unknown preset (a usage error: clap's exit code is 2 as well).
            (
                &["coverage", "--preset", "nope", "--out", "x.csv"],
                &["nope"],
            ),
            // Neither a file nor a preset.
            (&["coverage", "--out", "x.csv"], &["--preset"]),
            // Unsupported output extensions.
            (
                &["coverage", "--preset", "paper", "--out", "x.txt"],
                &["x.txt"],
            ),
            (&["coverage", "--preset", "paper", "--out", "x"], &[".csv"]),
            (
                &[
                    "coverage", "--preset", "paper", "--out", "x.csv", "--map", "m.gif",
                ],
                &["gif"],
            ),
            (&["plan", "--preset", "paper", "--out", "p.txt"], &["json"]),
            (&["plan", "--preset", "paper", "--map", "m.jpg"], &["jpg"]),
            (
                &[
                    "plan", "--preset", "paper", "--export", "m.gpx", "--origin", "45,10",
                ],
                &["gpx"],
            ),
            // Output into a folder that does not exist.
            (
                &["coverage", "--preset", "paper", "--out", "nowhere/x.csv"],
                &["nowhere"],
            ),
        ],
    );
    assert_eq!(list_dir(d), Vec::<String>::new(), "files appeared");
}

// ---------------------------------------------------------------------------------------------
// coverage
// ---------------------------------------------------------------------------------------------

/// The AMC thresholds, the noise level and the station count of a scenario, read from the file that
/// `trackplan scenario` prints (an independent source for the checks of the coverage rows).
struct RadioFacts {
    thresholds_db: Vec<f64>,
    noise_dbm: f64,
    stations: usize,
}

fn radio_facts(scenario_args: &[&str]) -> RadioFacts {
    let mut args = vec!["scenario"];
    args.extend_from_slice(scenario_args);
    let (text, _) = ok_in(&repo_root(), &args);
    let v: toml::Value = toml::from_str(&text).expect("printed scenario is TOML");
    let thresholds_db = v["radio"]["amc"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["min_sinr_db"].as_float().unwrap())
        .collect();
    RadioFacts {
        thresholds_db,
        noise_dbm: v["radio"]["noise_plus_interference_dbm"]
            .as_float()
            .unwrap(),
        stations: v["stations"]["list"].as_array().unwrap().len(),
    }
}

/// Checks the rows of a coverage file for the consistency the code promises.
fn check_coverage_rows(rows: &[CoverageRow], facts: &RadioFacts) {
    assert_eq!(rows.len(), 986, "Table 1 gives 986 AUs");
    for (k, c) in rows.iter().enumerate() {
        assert_eq!(c.id, k as u64, "ids are 0..n in order");
        // Centre from axial coordinates, flat-topped hexagons of radius 5 m (`docs/model.md`, section 1).
        let (x, y) = (
            7.5 * c.q as f64,
            5.0 * 3f64.sqrt() * (c.r as f64 + c.q as f64 / 2.0),
        );
        assert!(
            (c.x_m - x).abs() < 1e-3 && (c.y_m - y).abs() < 1e-3,
            "AU {k} centre"
        );
        assert!(c.serving_bs < facts.stations, "AU {k}: serving_bs");
        // SINR = received power - (noise + interference), eq. 9 in dB.
        assert!(
            (c.sinr_db - (c.rx_power_dbm - facts.noise_dbm)).abs() < 2e-4,
            "AU {k}: sinr {} rx {}",
            c.sinr_db,
            c.rx_power_dbm
        );
        // P_i = 1 - frame success.
        assert!(
            (c.p_loss - (1.0 - c.frame_success)).abs() < 1e-12,
            "AU {k}: p_loss"
        );
        assert!(
            (0.0..=1.0).contains(&c.p_loss) && (0.0..=0.5).contains(&c.ber),
            "AU {k}"
        );
        // The AMC: the highest MCS whose threshold is met; none below the lowest.
        let near_threshold = facts
            .thresholds_db
            .iter()
            .any(|t| (c.sinr_db - t).abs() < 1e-3);
        if !near_threshold {
            let expected = facts.thresholds_db.iter().rposition(|&t| c.sinr_db >= t);
            assert_eq!(c.mcs, expected, "AU {k}: sinr {} dB", c.sinr_db);
        }
        if c.mcs.is_none() {
            assert_eq!(c.p_loss, 1.0, "AU {k}: no link but p_loss {}", c.p_loss);
            assert_eq!(c.frame_success, 0.0, "AU {k}");
        }
    }
}

#[test]
fn coverage_csv_of_the_paper_preset() {
    let dir = tempdir();
    let (_, err) = ok_in(
        dir.path(),
        &["coverage", "--preset", "paper", "--out", "c.csv"],
    );
    assert!(err.contains("986 AUs"), "summary: {err}");
    assert!(
        err.contains("with a link") && err.contains("mean loss"),
        "summary: {err}"
    );
    let text = read_text(&dir.path().join("c.csv"));
    assert!(text.starts_with(&format!("{COVERAGE_HEADER}\n")));
    assert!(text.ends_with('\n'));
    let rows = parse_coverage_csv(&text);
    check_coverage_rows(&rows, &radio_facts(&["--preset", "paper"]));
    // Table 1 as printed: every AU has a link (the paper's map has no hole).
    assert!(rows.iter().all(|c| c.mcs.is_some()));
}

#[test]
fn coverage_of_the_demo_preset_has_holes_and_json_matches_csv() {
    let dir = tempdir();
    let args = ["--preset", "demo", "--bs", "5", "--seed", "1"];
    let mut csv_args = vec!["coverage"];
    csv_args.extend_from_slice(&args);
    csv_args.extend_from_slice(&["--out", "c.csv"]);
    let (_, err) = ok_in(dir.path(), &csv_args);
    assert!(err.contains("986 AUs"), "{err}");
    assert!(err.contains("5 stations"), "{err}");
    let rows = parse_coverage_csv(&read_text(&dir.path().join("c.csv")));
    check_coverage_rows(&rows, &radio_facts(&args));
    let holes = rows.iter().filter(|c| c.mcs.is_none()).count();
    assert!(
        holes > 50,
        "the demo preset with 5 stations should have holes, got {holes}"
    );

    let mut json_args = vec!["coverage"];
    json_args.extend_from_slice(&args);
    json_args.extend_from_slice(&["--out", "c.JSON"]);
    ok_in(dir.path(), &json_args);
    let v = read_json(&dir.path().join("c.JSON"));
    let cells = v.as_array().expect("a JSON array");
    assert_eq!(cells.len(), 986);
    for (c, row) in cells.iter().zip(&rows) {
        let obj = c.as_object().unwrap();
        let keys: Vec<&str> = COVERAGE_HEADER.split(',').collect();
        for key in &keys {
            assert!(obj.contains_key(*key), "JSON cell lacks {key}: {c}");
        }
        assert_eq!(obj.len(), keys.len(), "JSON cell has extra fields: {c}");
        assert_eq!(c["id"].as_u64(), Some(row.id));
        assert_eq!(c["mcs"].as_u64().map(|m| m as usize), row.mcs);
        assert!(c["mcs"].is_null() == row.mcs.is_none());
        assert_eq!(c["p_loss"].as_f64(), Some(row.p_loss));
        assert!((c["sinr_db"].as_f64().unwrap() - row.sinr_db).abs() < 1e-4);
    }
}

#[test]
fn coverage_map_png_has_the_default_size() {
    let dir = tempdir();
    ok_in(
        dir.path(),
        &[
            "coverage", "--preset", "demo", "--out", "c.csv", "--map", "sinr.png",
        ],
    );
    assert_eq!(png_size(&read(&dir.path().join("sinr.png"))), (900, 800));
    ok_in(
        dir.path(),
        &[
            "coverage",
            "--preset",
            "demo",
            "--out",
            "c.csv",
            "--map",
            "loss.svg",
            "--map-value",
            "loss",
        ],
    );
    assert_eq!(
        count_hexagons(&read_text(&dir.path().join("loss.svg"))),
        986
    );
}

// ---------------------------------------------------------------------------------------------
// scenario
// ---------------------------------------------------------------------------------------------

#[test]
fn printed_scenario_gives_the_same_coverage_as_the_preset() {
    let dir = tempdir();
    let d = dir.path();
    let (text, _) = ok_in(
        d,
        &["scenario", "--preset", "paper", "--bs", "25", "--seed", "7"],
    );
    assert!(text.contains('#'), "the scenario should be commented");
    std::fs::write(d.join("s.toml"), &text).unwrap();
    ok_in(d, &["coverage", "s.toml", "--out", "a.csv"]);
    ok_in(
        d,
        &[
            "coverage", "--preset", "paper", "--bs", "25", "--seed", "7", "--out", "b.csv",
        ],
    );
    let (a, b) = (read(&d.join("a.csv")), read(&d.join("b.csv")));
    assert!(
        a == b,
        "coverage from the printed scenario differs from the preset's"
    );
    // `--out` writes the same text as stdout, and printing the printed file gives it back.
    ok_in(
        d,
        &[
            "scenario", "--preset", "paper", "--bs", "25", "--seed", "7", "--out", "s2.toml",
        ],
    );
    assert_eq!(read_text(&d.join("s2.toml")), text);
    let (again, _) = ok_in(d, &["scenario", "s.toml"]);
    let stations = |t: &str| t.matches("[[stations.list]]").count();
    assert_eq!(stations(&again), 25);
    assert_eq!(stations(&text), 25);
    // Another seed gives another layout.
    let (other, _) = ok_in(
        d,
        &["scenario", "--preset", "paper", "--bs", "25", "--seed", "8"],
    );
    assert_ne!(other, text);
}

// ---------------------------------------------------------------------------------------------
// plan
// ---------------------------------------------------------------------------------------------

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {}", v[key]))
}

/// The points of a path array as (id, q, r, x, y), after checking each object's fields.
fn path_points(path: &Value) -> Vec<(u64, i64, i64, f64, f64)> {
    path.as_array()
        .expect("path is an array")
        .iter()
        .map(|p| {
            let obj = p.as_object().unwrap();
            for key in ["id", "q", "r", "x_m", "y_m"] {
                assert!(obj.contains_key(key), "path point lacks {key}: {p}");
            }
            (
                p["id"].as_u64().unwrap(),
                p["q"].as_i64().unwrap(),
                p["r"].as_i64().unwrap(),
                f(p, "x_m"),
                f(p, "y_m"),
            )
        })
        .collect()
}

/// Checks a path report (the plan itself or its `shortest`) independently of the planner: AUs of
/// the coverage map, contiguous, elementary, from O to D, with the figures recomputed from the AUs.
/// Returns the recomputed delivery ratio.
fn check_path(
    report: &Value,
    rows: &[CoverageRow],
    o: &CoverageRow,
    d: &CoverageRow,
    speed_m_per_s: f64,
) -> f64 {
    let pts = path_points(&report["path"]);
    assert!(pts.len() >= 2, "path too short: {pts:?}");
    assert_eq!(pts[0].0, o.id, "path does not start at O's AU");
    assert_eq!(pts[pts.len() - 1].0, d.id, "path does not end at D's AU");
    let mut seen = std::collections::BTreeSet::new();
    for p in &pts {
        assert!(
            seen.insert(p.0),
            "AU {} repeats: the path is not elementary",
            p.0
        );
        let row = &rows[p.0 as usize];
        assert_eq!((p.1, p.2), (row.q, row.r), "AU {} axial coordinates", p.0);
        assert!(
            (p.3 - row.x_m).abs() < 1e-3 && (p.4 - row.y_m).abs() < 1e-3,
            "AU {} centre",
            p.0
        );
    }
    for w in pts.windows(2) {
        let diff = (w[1].1 - w[0].1, w[1].2 - w[0].2);
        assert!(
            HEX_OFFSETS.contains(&diff),
            "AUs {} and {} are not neighbours",
            w[0].0,
            w[1].0
        );
    }
    let hops = pts.len() - 1;
    assert_eq!(report["hops"].as_u64(), Some(hops as u64), "hops = len - 1");
    let length_m: f64 = pts
        .windows(2)
        .map(|w| ((w[1].3 - w[0].3).powi(2) + (w[1].4 - w[0].4).powi(2)).sqrt())
        .sum();
    assert!((f(report, "length_m") - length_m).abs() < 1e-6, "length_m");
    assert!((length_m - hops as f64 * 5.0 * 3f64.sqrt()).abs() < 1e-6);
    assert!(
        (f(report, "delay_s") - length_m / speed_m_per_s).abs() < 1e-6,
        "delay_s"
    );
    // Eq. 16 with half of each move in each AU: a move delivers 1 - (P_i + P_j) / 2.
    let ratio = pts
        .windows(2)
        .map(|w| 1.0 - (rows[w[0].0 as usize].p_loss + rows[w[1].0 as usize].p_loss) / 2.0)
        .sum::<f64>()
        / hops as f64;
    assert!(
        (f(report, "delivery_ratio") - ratio).abs() < 1e-9,
        "delivery_ratio {} against {ratio} recomputed from the AUs",
        report["delivery_ratio"]
    );
    ratio
}

/// Coverage rows of a preset (for the independent checks).
fn coverage_rows(dir: &Path, preset_args: &[&str]) -> Vec<CoverageRow> {
    let mut args = vec!["coverage"];
    args.extend_from_slice(preset_args);
    args.extend_from_slice(&["--out", "rows.csv"]);
    ok_in(dir, &args);
    parse_coverage_csv(&read_text(&dir.join("rows.csv")))
}

/// Plans with `args` into p.json and checks everything against the coverage map; returns the JSON.
fn plan_and_check(dir: &Path, preset_args: &[&str], delta: &str) -> Value {
    let rows = coverage_rows(dir, preset_args);
    let mut args = vec!["plan"];
    args.extend_from_slice(preset_args);
    args.extend_from_slice(&["--delta", delta, "--out", "p.json"]);
    let (_, err) = ok_in(dir, &args);
    let v = read_json(&dir.join("p.json"));
    for key in [
        "status",
        "delta",
        "path",
        "hops",
        "length_m",
        "delay_s",
        "delivery_ratio",
        "lower_bound_hops",
        "shortest",
        "stats",
        "seed",
    ] {
        assert!(v.get(key).is_some(), "plan JSON lacks {key}");
    }
    for key in ["solve_ms", "labels", "iterations"] {
        assert!(v["stats"].get(key).is_some(), "stats lacks {key}");
    }
    assert!(v["stats"]["solve_ms"].as_f64().is_some_and(|t| t >= 0.0));
    let delta_f: f64 = delta.parse().unwrap();
    assert_eq!(v["delta"].as_f64(), Some(delta_f));
    assert!(
        err.contains(&format!("status: {}", v["status"].as_str().unwrap())),
        "{err}"
    );
    // O = (0, 0) and D = (X, Y) by default (`docs/model.md`), snapped to their AUs.
    let o = nearest_au(&rows, 0.0, 0.0);
    let dd = nearest_au(&rows, 250.0, 250.0);
    let sh = &v["shortest"];
    check_path(sh, &rows, o, dd, 10.0);
    // The shortest path has as many hops as the hex distance from O to D.
    assert_eq!(
        sh["hops"].as_u64().unwrap() as i64,
        hex_distance((o.q, o.r), (dd.q, dd.r))
    );
    if v["status"] == "optimal" {
        let ratio = check_path(&v, &rows, o, dd, 10.0);
        assert!(
            ratio >= delta_f - 1e-9,
            "delivery {ratio} < delta {delta_f}"
        );
        let hops = v["hops"].as_u64().unwrap();
        assert!(hops >= sh["hops"].as_u64().unwrap());
        assert!(v["lower_bound_hops"].as_u64().unwrap() <= hops);
        assert!(err.contains("planned"), "{err}");
    }
    v
}

#[test]
fn plan_json_on_the_paper_preset_at_low_delta_has_the_shortest_length() {
    let dir = tempdir();
    let v = plan_and_check(dir.path(), &["--preset", "paper"], "0.1");
    assert_eq!(v["status"], "optimal");
    assert!((f(&v, "length_m") - f(&v["shortest"], "length_m")).abs() < 1e-9);
    assert_eq!(
        v["seed"].as_u64(),
        Some(7),
        "the preset's default seed is recorded"
    );
}

#[test]
fn plan_json_on_the_demo_preset_detours_to_meet_a_high_delta() {
    let dir = tempdir();
    let v = plan_and_check(
        dir.path(),
        &["--preset", "demo", "--bs", "5", "--seed", "1"],
        "0.9",
    );
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["seed"].as_u64(), Some(1));
    // This layout's shortest path misses delta, so the plan must be longer than the shortest.
    assert!(f(&v["shortest"], "delivery_ratio") < 0.9);
    assert!(f(&v, "length_m") > f(&v["shortest"], "length_m") + 1.0);
}

/// A planning instance on a row of cells `0 - 1 - 2` (D = 2) with a lossless side cell 3 beside O:
/// every route to D crosses cell 1, whose moves lose half of the messages.
fn row_instance(delta: f64) -> String {
    row_instance_with(delta, true)
}

/// [`row_instance`], with or without the lossless side cell's moves.
fn row_instance_with(delta: f64, side_cell: bool) -> String {
    let node = |id: u64, x: f64, p: f64| {
        format!(r#"{{"id":{id},"q":{id},"r":0,"x_m":{x},"y_m":0.0,"p_loss":{p}}}"#)
    };
    let mv = |a: u64, b: u64, p: f64| {
        format!(
            r#"{{"from":{a},"to":{b},"cost_s":1.0,"p_ij":{p}}},{{"from":{b},"to":{a},"cost_s":1.0,"p_ij":{p}}}"#
        )
    };
    let mut moves = vec![mv(0, 1, 0.5), mv(1, 2, 0.5)];
    if side_cell {
        moves.push(mv(0, 3, 0.0));
    }
    format!(
        r#"{{"nodes":[{},{},{},{}],"moves":[{}],"o":0,"d":2,"delta":{delta}}}"#,
        node(0, 0.0, 0.0),
        node(1, 1.0, 1.0),
        node(2, 2.0, 0.0),
        node(3, -1.0, 0.0),
        moves.join(","),
    )
}

#[test]
fn plan_infeasible_answers_have_no_path_and_say_why() {
    let dir = tempdir();
    // The only elementary path 0-1-2 delivers 0.5. A walk that shuttles 0-3-0 k times before leaving
    // delivers (2k + 1) / (2k + 2), which reaches any delta < 1: walks meet delta, no path does.
    for (delta, needle) in [("0.6", "at most once"), ("0.9", "at most once")] {
        std::fs::write(
            dir.path().join("row.json"),
            row_instance(delta.parse().unwrap()),
        )
        .unwrap();
        ok_in(
            dir.path(),
            &["plan", "--instance", "row.json", "--out", "p.json"],
        );
        let v = read_json(&dir.path().join("p.json"));
        assert_eq!(v["status"], "infeasible", "delta {delta}: {v}");
        assert_eq!(v["path"].as_array().map(Vec::len), Some(0));
        assert!(v["hops"].is_null() && v["length_m"].is_null());
        let reason = v["reason"].as_str().unwrap_or_default();
        assert!(reason.contains(needle), "delta {delta}: {reason}");
        // The shortest path is still reported, with its delivery ratio.
        assert_eq!(v["shortest"]["hops"], 2);
        assert!((f(&v["shortest"], "delivery_ratio") - 0.5).abs() < 1e-12);
    }
    // Without the lossless side cell no walk can do better than 0.5.
    let text = row_instance_with(0.6, false);
    std::fs::write(dir.path().join("row.json"), text).unwrap();
    ok_in(
        dir.path(),
        &["plan", "--instance", "row.json", "--out", "p.json"],
    );
    let v = read_json(&dir.path().join("p.json"));
    assert_eq!(v["status"], "infeasible", "{v}");
    let reason = v["reason"].as_str().unwrap_or_default();
    assert!(reason.contains("no route of any length"), "{reason}");
}

// ---------------------------------------------------------------------------------------------
// export and plan --instance
// ---------------------------------------------------------------------------------------------

#[test]
fn exported_instance_plans_like_the_scenario_and_lp_files_are_complete() {
    let dir = tempdir();
    let d = dir.path();
    let (_, err) = ok_in(
        d,
        &[
            "export",
            "--preset",
            "demo",
            "--instance",
            "i.json",
            "--lp",
            "m.lp",
            "--lp-paper",
            "mp.lp",
        ],
    );
    assert!(err.contains("986 nodes"), "{err}");
    let inst = read_json(&d.join("i.json"));
    assert_eq!(inst["nodes"].as_array().unwrap().len(), 986);
    for key in ["id", "q", "r", "x_m", "y_m", "p_loss"] {
        assert!(inst["nodes"][0].get(key).is_some(), "node lacks {key}");
    }
    for key in ["from", "to", "cost_s", "p_ij"] {
        assert!(inst["moves"][0].get(key).is_some(), "move lacks {key}");
    }
    for key in ["o", "d", "delta"] {
        assert!(inst.get(key).is_some(), "instance lacks {key}");
    }

    ok_in(d, &["plan", "--instance", "i.json", "--out", "pi.json"]);
    ok_in(d, &["plan", "--preset", "demo", "--out", "ps.json"]);
    let (pi, ps) = (read_json(&d.join("pi.json")), read_json(&d.join("ps.json")));
    for key in [
        "status",
        "path",
        "hops",
        "length_m",
        "delivery_ratio",
        "delta",
        "lower_bound_hops",
    ] {
        assert_eq!(
            pi[key], ps[key],
            "{key} differs between --instance and --preset"
        );
    }
    assert_eq!(pi["shortest"]["hops"], ps["shortest"]["hops"]);
    // The instance's delta can be overridden too.
    ok_in(
        d,
        &[
            "plan",
            "--instance",
            "i.json",
            "--delta",
            "0.9",
            "--out",
            "pi9.json",
        ],
    );
    ok_in(
        d,
        &[
            "plan", "--preset", "demo", "--delta", "0.9", "--out", "ps9.json",
        ],
    );
    let (pi9, ps9) = (
        read_json(&d.join("pi9.json")),
        read_json(&d.join("ps9.json")),
    );
    assert_eq!(pi9["path"], ps9["path"]);
    assert_eq!(pi9["hops"], ps9["hops"]);
    // --map on an instance draws it.
    ok_in(d, &["plan", "--instance", "i.json", "--map", "inst.svg"]);
    assert_eq!(count_hexagons(&read_text(&d.join("inst.svg"))), 986);

    for lp in ["m.lp", "mp.lp"] {
        let text = read_text(&d.join(lp));
        for section in ["Minimize", "Subject To", "Binaries", "End"] {
            assert!(text.contains(section), "{lp} lacks {section:?}");
        }
        let (min, st, bin, end) = (
            text.find("Minimize").unwrap(),
            text.find("Subject To").unwrap(),
            text.find("Binaries").unwrap(),
            text.rfind("End").unwrap(),
        );
        assert!(
            min < st && st < bin && bin < end,
            "{lp}: sections out of order"
        );
        // A binary variable per move (x_ij), give or take moves that cannot be used.
        let binaries = text[bin + "Binaries".len()..end]
            .split_whitespace()
            .take_while(|t| !["General", "Generals", "Bounds", "Semi-continuous"].contains(t))
            .count();
        let moves = inst["moves"].as_array().unwrap().len();
        assert!(
            binaries >= moves - 12 && binaries <= 2 * moves + 986,
            "{lp}: {binaries} binaries for {moves} moves"
        );
    }
    // The correct model adds subtour elimination to the paper's.
    let (m, mp) = (read_text(&d.join("m.lp")), read_text(&d.join("mp.lp")));
    assert!(
        m.len() > mp.len(),
        "m.lp should be larger than the paper's model"
    );
}

#[test]
fn malformed_instances_exit_2_naming_the_problem() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &["export", "--preset", "paper", "--instance", "i.json"]);
    let text = read_text(&d.join("i.json"));
    let good: Value = serde_json::from_str(&text).unwrap();

    std::fs::write(d.join("broken.json"), &text[..text.len() / 2]).unwrap();
    bad_in(
        d,
        &["plan", "--instance", "broken.json", "--out", "p.json"],
        &["broken.json", "JSON"],
    );

    std::fs::write(d.join("empty.json"), "").unwrap();
    bad_in(d, &["plan", "--instance", "empty.json"], &["empty.json"]);

    let mut unknown = good.clone();
    unknown["colour"] = Value::from("red");
    std::fs::write(d.join("unknown.json"), unknown.to_string()).unwrap();
    bad_in(
        d,
        &["plan", "--instance", "unknown.json", "--out", "p.json"],
        &["colour"],
    );

    let mut node_field = good.clone();
    node_field["nodes"][3]["height"] = Value::from(1.0);
    std::fs::write(d.join("node_field.json"), node_field.to_string()).unwrap();
    bad_in(d, &["plan", "--instance", "node_field.json"], &["height"]);

    let mut missing = good.clone();
    missing["moves"][0]["to"] = Value::from(999_999u64);
    std::fs::write(d.join("missing.json"), missing.to_string()).unwrap();
    bad_in(
        d,
        &["plan", "--instance", "missing.json", "--out", "p.json"],
        &["999999"],
    );

    let mut bad_o = good.clone();
    bad_o["o"] = Value::from(123_456u64);
    std::fs::write(d.join("bad_o.json"), bad_o.to_string()).unwrap();
    bad_in(d, &["plan", "--instance", "bad_o.json"], &["123456"]);

    let mut bad_p = good.clone();
    bad_p["moves"][5]["p_ij"] = Value::from(1.5);
    std::fs::write(d.join("bad_p.json"), bad_p.to_string()).unwrap();
    bad_in(d, &["plan", "--instance", "bad_p.json"], &["moves[5].p_ij"]);

    let mut bad_delta = good.clone();
    bad_delta["delta"] = Value::from(0.0);
    std::fs::write(d.join("case_d.json"), bad_delta.to_string()).unwrap();
    bad_in(d, &["plan", "--instance", "case_d.json"], &["delta"]);

    // A missing file is an I/O failure (exit 1), named.
    let (code, _, stderr) = run_in(d, &["plan", "--instance", "no-such.json"]);
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("no-such.json"), "{stderr}");
    // An instance and a scenario at once is a usage error.
    bad_in(
        d,
        &["plan", "--instance", "i.json", "--preset", "paper"],
        &["--instance"],
    );
    // Nothing to export.
    bad_in(d, &["export", "--preset", "paper"], &["--instance"]);
    assert!(!d.join("p.json").exists());
}

// ---------------------------------------------------------------------------------------------
// demo and maps
// ---------------------------------------------------------------------------------------------

#[test]
fn demo_is_reproducible_and_complete() {
    let dir = tempdir();
    let d = dir.path();
    let (stdout, _) = ok_in(d, &["demo", "--out", "A"]);
    ok_in(d, &["demo", "--out", "B"]);
    let (a, b) = (list_dir(&d.join("A")), list_dir(&d.join("B")));
    assert_eq!(a, b, "the two demo folders hold different files");
    for name in [
        "scenario.toml",
        "coverage.csv",
        "sinr.png",
        "plan-0.1.json",
        "plan-0.1.png",
        "plan-0.1.svg",
        "plan-0.9.json",
        "plan-0.9.png",
        "plan-0.9.svg",
        "scenario-3d.toml",
        "coverage-3d.csv",
        "plan-3d-0.8.json",
        "plan-3d-0.9.json",
        "plan-3d-0.9.png",
        "profile-3d-0.9.png",
        "mission-3d-0.9.plan",
    ] {
        assert!(a.contains(&name.to_string()), "demo lacks {name}: {a:?}");
    }
    for name in &a {
        let (x, y) = (read(&d.join("A").join(name)), read(&d.join("B").join(name)));
        assert!(x == y, "{name} differs between two demo runs");
        if name.starts_with("profile") {
            assert_eq!(png_size(&x), (900, 560), "{name}");
        } else if name.ends_with(".png") {
            assert_eq!(png_size(&x), (900, 800), "{name}");
        }
        if name.ends_with(".svg") {
            let svg = String::from_utf8(x).unwrap();
            assert_eq!(count_hexagons(&svg), 986, "{name}");
        }
    }
    for delta in ["0.1", "0.9"] {
        let v = read_json(&d.join("A").join(format!("plan-{delta}.json")));
        let status = v["status"].as_str().unwrap();
        assert!(
            status == "optimal" || status == "infeasible",
            "{delta}: {status}"
        );
        assert_eq!(v["delta"].as_f64(), Some(delta.parse().unwrap()));
        // The table has a row for this delta.
        assert!(
            stdout
                .lines()
                .any(|l| l.trim_start().starts_with(delta) && l.contains(status)),
            "no table row for delta {delta}:\n{stdout}"
        );
    }
    assert!(
        stdout.contains("delta") && stdout.contains("status"),
        "{stdout}"
    );
    assert!(
        stdout.contains("shortest") && stdout.contains("planned"),
        "{stdout}"
    );
    // The demo's scenario file is a valid scenario that gives the demo's coverage.
    ok_in(d, &["coverage", "A/scenario.toml", "--out", "c.csv"]);
    assert!(read(&d.join("c.csv")) == read(&d.join("A/coverage.csv")));
}

/// Number of `<polygon>` elements with exactly six points.
fn count_hexagons(svg: &str) -> usize {
    svg.split("<polygon")
        .skip(1)
        .filter(|el| {
            let el = &el[..el.find('>').unwrap_or(el.len())];
            let points = el
                .split("points=\"")
                .nth(1)
                .and_then(|p| p.split('"').next())
                .unwrap_or("");
            points.split_whitespace().count() == 6
        })
        .count()
}

/// The `<polyline>` elements with the given stroke, as lists of points.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .map(|el| &el[..el.find('>').unwrap_or(el.len())])
        .filter(|el| el.contains(&format!("stroke=\"{stroke}\"")))
        .map(|el| {
            let points = el
                .split("points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            points
                .split_whitespace()
                .map(|p| {
                    let (x, y) = p.split_once(',').unwrap();
                    (x.parse().unwrap(), y.parse().unwrap())
                })
                .collect()
        })
        .collect()
}

#[test]
fn plan_maps_show_every_au_and_both_paths() {
    let dir = tempdir();
    let d = dir.path();
    let args = [
        "plan", "--preset", "demo", "--bs", "5", "--seed", "1", "--delta", "0.9",
    ];
    let mut svg_args = args.to_vec();
    svg_args.extend_from_slice(&["--map", "m.svg", "--out", "p.json"]);
    ok_in(d, &svg_args);
    let svg = read_text(&d.join("m.svg"));
    assert!(svg.contains("<svg"));
    assert_eq!(count_hexagons(&svg), 986);
    let v = read_json(&d.join("p.json"));
    let planned = polylines(&svg, "#FF00FF");
    let shortest = polylines(&svg, "#FFFFFF");
    assert_eq!(planned.len(), 1, "one planned path");
    assert_eq!(shortest.len(), 1, "one shortest path");
    // Each path is drawn through its AUs (a polyline may merge collinear points, never add).
    let n_planned = v["path"].as_array().unwrap().len();
    let n_shortest = v["shortest"]["path"].as_array().unwrap().len();
    assert!(planned[0].len() >= 2 && planned[0].len() <= n_planned);
    assert!(shortest[0].len() >= 2 && shortest[0].len() <= n_shortest);
    // The two paths differ here (the plan detours), and they share their end points.
    assert_ne!(planned[0], shortest[0]);
    let close = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1.5 && (a.1 - b.1).abs() < 1.5;
    assert!(close(planned[0][0], shortest[0][0]), "paths start apart");
    assert!(
        close(*planned[0].last().unwrap(), *shortest[0].last().unwrap()),
        "paths end apart"
    );

    let mut png_args = args.to_vec();
    png_args.extend_from_slice(&["--map", "m.png"]);
    ok_in(d, &png_args);
    assert_eq!(png_size(&read(&d.join("m.png"))), (900, 800));
}

// ---------------------------------------------------------------------------------------------
// plan --simulate
// ---------------------------------------------------------------------------------------------

/// Plans with a simulation and checks that the simulated 95% interval holds the analytic ratio.
fn check_simulation(dir: &Path, scenario_args: &[&str], delta: &str) -> Value {
    let mut args = vec!["plan"];
    args.extend_from_slice(scenario_args);
    args.extend_from_slice(&[
        "--delta",
        delta,
        "--simulate",
        "2000",
        "--sim-seed",
        "3",
        "--out",
        "p.json",
    ]);
    let (_, err) = ok_in(dir, &args);
    assert!(err.contains("simulated delivery"), "{err}");
    let v = read_json(&dir.join("p.json"));
    assert_eq!(v["status"], "optimal", "a path must exist at this delta");
    let sim = &v["simulation"];
    for key in [
        "flights",
        "seed",
        "messages_sent",
        "messages_delivered",
        "delivery_ratio",
        "ci95",
    ] {
        assert!(sim.get(key).is_some(), "simulation lacks {key}: {sim}");
    }
    assert_eq!(sim["flights"].as_u64(), Some(2000));
    assert_eq!(sim["seed"].as_u64(), Some(3));
    let sent = sim["messages_sent"].as_u64().unwrap();
    let delivered = sim["messages_delivered"].as_u64().unwrap();
    assert!(delivered <= sent);
    // One message every second over the flight, per flight: about delay_s messages.
    let delay_s = f(&v, "delay_s");
    let per_flight = sent as f64 / 2000.0;
    assert!(
        (per_flight - delay_s).abs() <= 1.0,
        "{per_flight} messages a flight, delay {delay_s} s"
    );
    let ratio = f(sim, "delivery_ratio");
    assert!((ratio - delivered as f64 / sent as f64).abs() < 1e-12);
    let ci = sim["ci95"].as_array().unwrap();
    let (lo, hi) = (ci[0].as_f64().unwrap(), ci[1].as_f64().unwrap());
    let analytic = f(&v, "delivery_ratio");
    assert!(
        lo <= ratio && ratio <= hi,
        "simulated {ratio} outside its own interval [{lo}, {hi}]"
    );
    assert!(
        lo <= analytic && analytic <= hi,
        "analytic {analytic} outside the simulated interval [{lo}, {hi}]"
    );
    // The same seed gives the same simulation.
    ok_in(dir, &args);
    assert_eq!(read_json(&dir.join("p.json"))["simulation"], *sim);
    v
}

#[test]
fn simulated_delivery_interval_holds_the_analytic_ratio_on_both_presets() {
    let dir = tempdir();
    let d = dir.path();
    // The demo preset: lossy AUs on the path, a non-trivial interval.
    let v = check_simulation(d, &["--preset", "demo", "--bs", "5", "--seed", "1"], "0.5");
    let analytic = f(&v, "delivery_ratio");
    assert!((0.5..1.0).contains(&analytic), "{analytic}");
    let v = check_simulation(d, &["--preset", "demo", "--bs", "5", "--seed", "2"], "0.3");
    assert!(f(&v, "delivery_ratio") < 1.0);
    // The paper preset as printed: full coverage.
    let v = check_simulation(d, &["--preset", "paper"], "0.5");
    assert_eq!(f(&v, "delivery_ratio"), 1.0);
    // The paper preset's scenario with 30 dB more noise: holes, and a non-trivial interval.
    let (text, _) = ok_in(
        d,
        &["scenario", "--preset", "paper", "--bs", "5", "--seed", "1"],
    );
    let noisy = text.replace(
        "noise_plus_interference_dbm = -60.0",
        "noise_plus_interference_dbm = -30.0",
    );
    assert_ne!(
        noisy, text,
        "the printed scenario should give the noise level"
    );
    std::fs::write(d.join("noisy.toml"), noisy).unwrap();
    let v = check_simulation(d, &["noisy.toml"], "0.3");
    assert!(
        f(&v, "delivery_ratio") < 1.0,
        "the noisy paper scenario should have loss"
    );
    // No simulation of zero flights.
    bad_in(
        d,
        &["plan", "--preset", "paper", "--simulate", "0"],
        &["--simulate"],
    );
}

// ---------------------------------------------------------------------------------------------
// Output files are ordinary files
// ---------------------------------------------------------------------------------------------

#[cfg(unix)]
#[test]
fn output_files_have_ordinary_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempdir();
    let d = dir.path();
    // What this process's umask gives a new file.
    std::fs::write(d.join("reference.txt"), b"x").unwrap();
    let mode = |name: &str| {
        std::fs::metadata(d.join(name))
            .unwrap()
            .permissions()
            .mode()
            & 0o777
    };
    let expected = mode("reference.txt");
    ok_in(
        d,
        &[
            "coverage", "--preset", "paper", "--out", "c.csv", "--map", "m.png",
        ],
    );
    ok_in(d, &["plan", "--preset", "paper", "--out", "p.json"]);
    for name in ["c.csv", "m.png", "p.json"] {
        assert_eq!(
            mode(name),
            expected,
            "{name} has mode {:o}, a new file here gets {expected:o}",
            mode(name)
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Budgets and reproducible plan files
// ---------------------------------------------------------------------------------------------

#[test]
fn a_label_budget_gives_a_proven_bound_and_no_timing_gives_identical_files() {
    let dir = tempdir();
    let d = dir.path();
    let scen = [
        "--preset", "demo", "--bs", "5", "--seed", "1", "--delta", "0.9",
    ];
    let with = |extra: &[&'static str]| -> Vec<&'static str> {
        let mut a = vec!["plan"];
        a.extend_from_slice(&scen);
        a.extend_from_slice(extra);
        a
    };
    ok_in(d, &with(&["--out", "full.json", "--no-timing"]));
    let full = read_json(&d.join("full.json"));
    assert_eq!(full["status"], "optimal");
    assert!(
        full["stats"]["solve_ms"].is_null(),
        "--no-timing leaves solve_ms null"
    );
    let optimum = full["hops"].as_u64().unwrap();

    let (_, err) = ok_in(d, &with(&["--budget-labels", "10", "--out", "b.json"]));
    let b = read_json(&d.join("b.json"));
    assert_eq!(
        b["status"], "budget",
        "10 labels cannot prove this instance: {b}"
    );
    assert!(err.contains("budget"), "{err}");
    assert!(b["reason"].as_str().is_some_and(|r| !r.is_empty()));
    let lb = b["lower_bound_hops"]
        .as_u64()
        .expect("a budget answer keeps its bound");
    assert!(lb <= optimum, "bound {lb} above the optimum {optimum}");
    assert!(lb >= full["shortest"]["hops"].as_u64().unwrap());
    if let Some(h) = b["hops"].as_u64() {
        // A path found within the budget meets delta and cannot beat the optimum.
        assert!(h >= optimum);
        assert!(b["delivery_ratio"].as_f64().unwrap() >= 0.9 - 1e-9);
    } else {
        assert_eq!(b["path"].as_array().map(Vec::len), Some(0));
    }

    // The same command twice with --no-timing: the same bytes.
    ok_in(d, &with(&["--out", "again.json", "--no-timing"]));
    assert!(read(&d.join("full.json")) == read(&d.join("again.json")));
}

// ---------------------------------------------------------------------------------------------
// What the map shows: the colour bar's range is the map's SINR range
// ---------------------------------------------------------------------------------------------

/// The numeric tick labels of the colour bar: the `<text>` elements anchored at their start (the
/// axes' labels are centred or end-anchored), as (y pixel, value).
fn colour_bar_ticks(svg: &str) -> Vec<(f64, f64)> {
    svg.split("<text")
        .skip(1)
        .filter_map(|el| {
            let (attrs, rest) = el.split_once('>')?;
            let body = rest.split("</text>").next()?.trim();
            if !attrs.contains("text-anchor=\"start\"") {
                return None;
            }
            let value: f64 = body.parse().ok()?;
            let y: f64 = attrs
                .split(" y=\"")
                .nth(1)?
                .split('"')
                .next()?
                .parse()
                .ok()?;
            Some((y, value))
        })
        .collect()
}

#[test]
fn colour_bar_spans_the_robust_sinr_range_of_the_linked_aus() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(
        d,
        &[
            "coverage", "--preset", "demo", "--bs", "5", "--seed", "1", "--out", "c.csv", "--map",
            "m.svg",
        ],
    );
    let rows = parse_coverage_csv(&read_text(&d.join("c.csv")));
    let linked: Vec<f64> = rows
        .iter()
        .filter(|c| c.mcs.is_some())
        .map(|c| c.sinr_db)
        .collect();
    // The scale runs from the 2nd to the 98th percentile (Hyndman and Fan's type 7), as the legend
    // says.
    let mut sorted = linked.clone();
    sorted.sort_by(f64::total_cmp);
    let percentile = |p: f64| {
        let h = (sorted.len() - 1) as f64 * p / 100.0;
        let k = h.floor() as usize;
        let next = sorted[(k + 1).min(sorted.len() - 1)];
        sorted[k] + (h - k as f64) * (next - sorted[k])
    };
    let (lo, hi) = (percentile(2.0), percentile(98.0));
    let svg = read_text(&d.join("m.svg"));
    assert!(
        svg.contains("percentiles 2-98"),
        "the legend states the clipping"
    );
    let ticks = colour_bar_ticks(&svg);
    assert!(ticks.len() >= 3, "colour bar ticks: {ticks:?}");
    let step = ticks[1].1 - ticks[0].1;
    assert!(step > 0.0, "{ticks:?}");
    for t in &ticks {
        assert!(
            t.1 >= lo - 1e-6 && t.1 <= hi + 1e-6,
            "tick {} outside the SINR range [{lo}, {hi}] of the linked AUs",
            t.1
        );
    }
    // The ticks cover the range: no gap of a whole step at either end.
    assert!(
        ticks[0].1 - lo < step && hi - ticks[ticks.len() - 1].1 < step,
        "{ticks:?} for [{lo}, {hi}]"
    );
    // Higher values are drawn higher (smaller y), at a constant scale.
    let scale = (ticks[1].0 - ticks[0].0) / step;
    assert!(scale < 0.0);
    for w in ticks.windows(2) {
        let s = (w[1].0 - w[0].0) / (w[1].1 - w[0].1);
        assert!(
            (s - scale).abs() < 0.02 * scale.abs(),
            "uneven colour bar {ticks:?}"
        );
    }

    // The loss map's bar is P_i in [0, 1].
    ok_in(
        d,
        &[
            "coverage",
            "--preset",
            "demo",
            "--bs",
            "5",
            "--seed",
            "1",
            "--out",
            "c.csv",
            "--map",
            "loss.svg",
            "--map-value",
            "loss",
        ],
    );
    let ticks = colour_bar_ticks(&read_text(&d.join("loss.svg")));
    assert!(ticks.len() >= 2, "{ticks:?}");
    assert!(
        ticks.iter().all(|t| (0.0..=1.0).contains(&t.1)),
        "{ticks:?}"
    );
    assert!(
        ticks.iter().any(|t| t.1 <= 0.2) && ticks.iter().any(|t| t.1 >= 0.8),
        "{ticks:?}"
    );
}

#[test]
fn huge_simulation_counts_are_refused() {
    let dir = tempdir();
    for n in ["18446744073709551615", "10000000000000"] {
        bad_in(
            dir.path(),
            &[
                "plan",
                "--preset",
                "demo",
                "--simulate",
                n,
                "--out",
                "p.json",
            ],
            &["--simulate"],
        );
    }
    bad_in(
        dir.path(),
        &["plan", "--preset", "demo", "--simulate", "-5"],
        &["-5"],
    );
    assert!(!dir.path().join("p.json").exists());
}

#[test]
fn origin_and_destination_in_one_au_are_refused() {
    // A zero-move plan was reported "optimal" and its LP could not be solved: O and D in one AU
    // are refused with a message naming the field (tests/cli/safety.rs has the other cases).
    let dir = tempdir();
    let d = dir.path();
    std::fs::write(
        d.join("od.toml"),
        "[mission]\norigin_m = [100.0, 100.0]\ndestination_m = [101.0, 101.0]\n[stations]\nrandom = { count = 3 }\n",
    )
    .unwrap();
    bad_in(
        d,
        &["plan", "od.toml", "--out", "od.json", "--map", "od.svg"],
        &["mission.destination_m", "same AU"],
    );
    assert_eq!(list_dir(d), ["od.toml"]);
}

#[test]
fn impossible_latitudes_are_named() {
    let dir = tempdir();
    let d = dir.path();
    let geo = "[geo]\norigin_lat_deg = 45.0\norigin_lon_deg = 10.0\n";
    let cases = [
        (
            "station_lat",
            format!("{geo}[stations]\n[[stations.list]]\nlat_deg = 95.0\nlon_deg = 10.001\n"),
            "lat",
        ),
        (
            "station_lon",
            format!("{geo}[stations]\n[[stations.list]]\nlat_deg = 45.001\nlon_deg = 190.0\n"),
            "lon",
        ),
        (
            "origin_lat",
            format!("{geo}[mission]\norigin_latlon = [-91.0, 10.0]\n[stations]\nrandom = {{ count = 3 }}\n"),
            "lat",
        ),
        (
            "geo_origin",
            "[geo]\norigin_lat_deg = 91.0\norigin_lon_deg = 10.0\n[stations]\nrandom = { count = 3 }\n"
                .to_string(),
            "geo.origin_lat_deg",
        ),
        (
            "no_geo",
            "[stations]\n[[stations.list]]\nlat_deg = 45.001\nlon_deg = 10.001\n".to_string(),
            "[geo]",
        ),
    ];
    for (k, (name, text, needle)) in cases.into_iter().enumerate() {
        // Neutral file names: the message must name the field, not merely echo the file name.
        let file = format!("case{k}.toml");
        std::fs::write(d.join(&file), text).unwrap();
        let err = bad_in(d, &["plan", &file, "--out", "p.json"], &[needle]);
        assert!(
            !err.contains("outside the area"),
            "{name}: misleading message:\n{err}"
        );
    }
    assert!(!d.join("p.json").exists());
}

#[test]
fn a_refused_command_writes_none_of_its_outputs() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &["export", "--preset", "demo", "--instance", "i.json"]);
    let cases: &[(&[&str], &str)] = &[
        (
            &[
                "plan", "--preset", "demo", "--export", "x.plan", "--out", "p.json", "--map",
                "m.svg",
            ],
            "origin",
        ),
        (
            &[
                "coverage",
                "--preset",
                "paper",
                "--out",
                "c.csv",
                "--map",
                "nowhere/m.png",
            ],
            "nowhere",
        ),
        (
            &[
                "plan",
                "--preset",
                "demo",
                "--out",
                "p.json",
                "--map",
                "nowhere/m.svg",
            ],
            "nowhere",
        ),
        (
            &[
                "plan",
                "--preset",
                "demo",
                "--out",
                "p.json",
                "--map",
                "m.png",
                "--export",
                "nowhere/x.plan",
                "--origin",
                "45,10",
            ],
            "nowhere",
        ),
        (
            &[
                "plan",
                "--instance",
                "i.json",
                "--export",
                "y.plan",
                "--origin",
                "45,10",
                "--out",
                "p.json",
            ],
            "--export",
        ),
        (
            &[
                "export",
                "--preset",
                "demo",
                "--instance",
                "j.json",
                "--lp",
                "nowhere/m.lp",
            ],
            "nowhere",
        ),
    ];
    for (args, needle) in cases {
        bad_in(d, args, &[needle]);
        assert_eq!(
            list_dir(d),
            vec!["i.json".to_string()],
            "trackplan {args:?} was refused but left files"
        );
    }
}

#[test]
fn bench_quick_runs_and_reports_without_writing_files() {
    let dir = tempdir();
    let (out, err) = ok_in(
        dir.path(),
        &[
            "bench", "--quick", "--only", "coverage", "--only", "planner",
        ],
    );
    let all = format!("{out}{err}");
    assert!(all.contains("986 AUs"), "{all}");
    assert!(all.contains("proven"), "{all}");
    // Figures, not verdicts on speed: no timing is asserted here.
    assert!(all.contains(" ms"), "{all}");
    assert_eq!(
        list_dir(dir.path()),
        Vec::<String>::new(),
        "bench wrote files"
    );
    bad_in(
        dir.path(),
        &["bench", "--only", "everything"],
        &["everything"],
    );
}

// ---------------------------------------------------------------------------------------------
// Findings of the review: outputs that are folders, absurd physical values, folders as files.
// ---------------------------------------------------------------------------------------------

#[test]
fn an_output_that_is_a_folder_is_refused_before_anything_is_written() {
    let dir = tempdir();
    std::fs::create_dir(dir.path().join("m.png")).unwrap();
    bad_in(
        dir.path(),
        &[
            "plan", "--preset", "demo", "--out", "p.json", "--map", "m.png",
        ],
        &["m.png", "folder"],
    );
    assert!(!dir.path().join("p.json").exists(), "p.json was written");
    std::fs::write(dir.path().join("afile"), b"x").unwrap();
    bad_in(
        dir.path(),
        &["demo", "--out", "afile"],
        &["afile", "not a folder"],
    );
}

#[test]
fn absurd_physical_values_are_refused_with_their_field() {
    let dir = tempdir();
    for (text, field) in [
        ("[uav]\ntx_power_dbm = 1e300\n", "uav.tx_power_dbm"),
        ("[uav]\nmessage_bytes = 100000000000\n", "uav.message_bytes"),
        ("[area]\nwidth_m = 1e300\n", "area.width_m"),
        (
            "[radio]\nnoise_plus_interference_dbm = 1e9\n",
            "radio.noise_plus_interference_dbm",
        ),
    ] {
        let path = dir.path().join("s.toml");
        std::fs::write(
            &path,
            format!("{text}[stations]\nrandom = {{ count = 3 }}\n"),
        )
        .unwrap();
        bad_in(
            dir.path(),
            &["coverage", "s.toml", "--out", "c.csv"],
            &[field],
        );
        assert!(!dir.path().join("c.csv").exists());
    }
}

#[test]
fn plan_flags_are_checked_before_solving() {
    let dir = tempdir();
    bad_in(
        dir.path(),
        &["plan", "--preset", "demo", "--origin", "45,10"],
        &["--origin", "--export"],
    );
    bad_in(
        dir.path(),
        &["plan", "--preset", "demo", "--simulate", "0"],
        &["--simulate"],
    );
}

#[test]
fn a_missing_input_file_is_an_io_failure_that_names_it() {
    let dir = tempdir();
    for args in [
        &["coverage", "no-such-file.toml", "--out", "x.csv"][..],
        &["plan", "no-such-file.toml"][..],
    ] {
        let (code, _, stderr) = run_in(dir.path(), args);
        assert_eq!(code, 1, "{args:?}: {stderr}");
        assert!(stderr.contains("no-such-file.toml"), "{stderr}");
    }
    assert!(!dir.path().join("x.csv").exists());
}
