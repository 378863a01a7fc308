//! 3-D flights and cellular scenarios through the real binary: altitude layers, speeds, a battery,
//! no-fly zones, the gap limit, the 3GPP aerial channels and `probe`.

use crate::common;

use std::path::Path;

use common::*;
use serde_json::Value;

/// The `demo` preset at a = 10 m with two layers, two speeds, a battery, and `extra` appended to
/// `[uav]`; `zones` become `[airspace]`.
fn flight_scenario(dir: &Path, name: &str, uav_extra: &str, airspace: &str) {
    let (text, _) = ok_in(
        dir,
        &["scenario", "--preset", "demo", "--bs", "25", "--seed", "11"],
    );
    let text = text
        .replace("au_radius_m = 5.0", "au_radius_m = 10.0")
        .replacen(
            "message_bytes = 200\n",
            &format!("message_bytes = 200\n{uav_extra}\n"),
            1,
        )
        .replacen("[stations]\n", &format!("{airspace}\n[stations]\n"), 1);
    std::fs::write(dir.join(name), text).unwrap();
}

const LAYERS: &str =
    "altitudes_m = [10.0, 30.0]\nspeeds_m_per_s = [10.0]\nbattery_wh = 20.0\nbattery_reserve = 0.2";

#[test]
fn a_3d_path_takes_off_at_o_and_lands_at_d_with_its_figures() {
    let dir = tempdir();
    let d = dir.path();
    let zone = "[airspace]\n[[airspace.no_fly]]\nname = \"school\"\npolygon_m = [[100.0, 100.0], [150.0, 100.0], [150.0, 150.0], [100.0, 150.0]]\nceiling_m = 20.0\n";
    flight_scenario(d, "f.toml", LAYERS, zone);
    ok_in(
        d,
        &[
            "plan",
            "f.toml",
            "--delta",
            "0.5",
            "--out",
            "p.json",
            "--map",
            "m.png",
            "--profile",
            "pr.png",
            "--export",
            "m.plan",
            "--origin",
            "45,10",
        ],
    );
    let v = read_json(&d.join("p.json"));
    assert_eq!(v["status"], "optimal", "{v}");
    let path = v["path"].as_array().unwrap();
    let (first, last) = (&path[0], &path[path.len() - 1]);
    assert_eq!(first["z_m"].as_f64(), Some(0.0), "on the ground at O");
    assert_eq!(first["t_s"].as_f64(), Some(0.0));
    assert_eq!(last["z_m"].as_f64(), Some(0.0), "on the ground at D");
    let mut t = 0.0;
    for p in &path[1..] {
        let z = p["z_m"].as_f64().unwrap();
        assert!(z == 0.0 || z == 10.0 || z == 30.0, "{p}");
        assert!(p["speed_m_per_s"].as_f64().unwrap() > 0.0, "{p}");
        let tp = p["t_s"].as_f64().unwrap();
        assert!(tp > t, "time grows along the path");
        t = tp;
    }
    assert!(
        (t - v["delay_s"].as_f64().unwrap()).abs() < 1e-6,
        "the last t_s is the flight time"
    );
    let energy = v["energy_j"].as_f64().unwrap();
    assert!(energy > 0.0);
    let left = v["battery_left_wh"].as_f64().unwrap();
    assert!((left - (20.0 - energy / 3600.0)).abs() < 1e-9);
    assert!(
        v["longest_gap_s"].as_f64().is_some(),
        "every answer reports its longest gap"
    );
    // No planned move enters the school below its ceiling: the points inside its square fly above.
    for p in path {
        let (x, y, z) = (
            p["x_m"].as_f64().unwrap(),
            p["y_m"].as_f64().unwrap(),
            p["z_m"].as_f64().unwrap(),
        );
        if (100.0..=150.0).contains(&x) && (100.0..=150.0).contains(&y) {
            assert!(z > 20.0, "inside the zone below its ceiling: {p}");
        }
    }
    // The mission: take-off, the zone as an exclusion fence, the landing at D.
    let qgc = read_json(&d.join("m.plan"));
    let items = qgc["mission"]["items"].as_array().unwrap();
    assert_eq!(items[0]["command"], 22);
    assert_eq!(items[items.len() - 1]["command"], 21);
    let fences = qgc["geoFence"]["polygons"].as_array().unwrap();
    assert!(
        fences.iter().any(|f| f["inclusion"] == false),
        "the zone is excluded"
    );
    assert!(png_size(&read(&d.join("pr.png"))).0 > 0);
}

#[test]
fn the_coverage_of_several_layers_has_an_altitude_column() {
    let dir = tempdir();
    let d = dir.path();
    flight_scenario(d, "f.toml", LAYERS, "");
    ok_in(d, &["coverage", "f.toml", "--out", "c.csv"]);
    let text = read_text(&d.join("c.csv"));
    let mut lines = text.lines();
    assert!(lines.next().unwrap().starts_with("altitude_m,id,q,r,"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len() % 2, 0);
    let half = rows.len() / 2;
    assert!(rows[0].starts_with("10,") && rows[half].starts_with("30,"));
    // One layer: the paper's columns, unchanged.
    ok_in(
        d,
        &["coverage", "f.toml", "--altitude", "30", "--out", "one.csv"],
    );
    assert!(read_text(&d.join("one.csv")).starts_with("id,q,r,"));
}

#[test]
fn a_zone_that_closes_every_route_is_an_infeasible_answer() {
    let dir = tempdir();
    let d = dir.path();
    // A wall across the whole area at every altitude.
    let wall = "[airspace]\n[[airspace.no_fly]]\nname = \"wall\"\npolygon_m = [[-10.0, 120.0], [260.0, 120.0], [260.0, 130.0], [-10.0, 130.0]]\n";
    flight_scenario(d, "w.toml", LAYERS, wall);
    ok_in(d, &["plan", "w.toml", "--out", "p.json"]);
    let v = read_json(&d.join("p.json"));
    assert_eq!(v["status"], "infeasible", "{v}");
    assert!(
        v["reason"].as_str().unwrap().contains("cannot be reached"),
        "{v}"
    );
}

#[test]
fn bad_flight_values_name_their_field() {
    let dir = tempdir();
    let d = dir.path();
    let cases: &[(&str, &str, &[&str])] = &[
        ("altitudes_m = [30.0, 10.0]", "", &["uav.altitudes_m[1]", "ascending"]),
        ("altitudes_m = [-10.0, 30.0]", "", &["uav.altitudes_m[0]"]),
        ("altitudes_m = [30.0, 150.0]", "", &["uav.altitudes_m[1]", "max_altitude_m"]),
        ("speeds_m_per_s = [0.0, 10.0]", "", &["uav.speeds_m_per_s[0]"]),
        ("battery_wh = 0.0", "", &["uav.battery_wh"]),
        (
            "payload_kg = 5.0\nmax_takeoff_mass_kg = 4.0",
            "",
            &["uav.payload_kg", "maximum take-off mass"],
        ),
        (
            "altitudes_m = [10.0, 30.0]",
            "[airspace]\n[[airspace.no_fly]]\nname = \"x\"\npolygon_m = [[0.0, 0.0], [1.0, 1.0]]\n",
            &["airspace.no_fly[0]", "3 distinct vertices"],
        ),
        (
            "altitudes_m = [10.0, 30.0]",
            "[airspace]\n[[airspace.no_fly]]\npolygon_m = [[50.0, 50.0, 1.0], [60.0, 50.0], [60.0, 60.0]]\n",
            &["airspace.no_fly[0].polygon_m[0]", "2 numbers"],
        ),
        (
            "altitudes_m = [10.0, 30.0]",
            "[airspace]\n[[airspace.no_fly]]\nname = \"depot\"\npolygon_m = [[-5.0, -5.0], [20.0, -5.0], [20.0, 20.0], [-5.0, 20.0]]\n",
            &["airspace.no_fly[0]", "O", "depot"],
        ),
    ];
    for (k, (uav, airspace, needles)) in cases.iter().enumerate() {
        let name = format!("bad{k}.toml");
        flight_scenario(d, &name, uav, airspace);
        bad_in(d, &["plan", &name, "--out", "p.json"], needles);
        assert!(!d.join("p.json").exists());
    }
}

#[test]
fn the_city_loses_downlink_quality_with_altitude_and_probe_explains_an_au() {
    let dir = tempdir();
    let d = dir.path();
    let mut max_sinr = Vec::new();
    for z in ["30", "120"] {
        let (_, err) = ok_in(
            d,
            &[
                "coverage",
                "--preset",
                "city",
                "--altitude",
                z,
                "--out",
                "c.csv",
            ],
        );
        // "... SINR a to b dB ..."
        let b: f64 = err
            .split(" to ")
            .nth(1)
            .and_then(|t| t.split(' ').next())
            .and_then(|t| t.parse().ok())
            .unwrap_or_else(|| panic!("{err}"));
        max_sinr.push(b);
    }
    assert!(
        max_sinr[1] < max_sinr[0] - 5.0,
        "interference grows with altitude: {max_sinr:?}"
    );
    let (out, _) = ok_in(
        d,
        &[
            "probe",
            "--preset",
            "city",
            "--at",
            "1100,1050,100",
            "--json",
        ],
    );
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["sectors"].as_array().map(Vec::len), Some(57));
    for key in [
        "serving",
        "noise_dbm",
        "interference_dbm",
        "sinr_db",
        "mcs",
        "p_loss",
    ] {
        assert!(v.get(key).is_some(), "{key} in the probe");
    }
    let s = &v["sectors"][0];
    for key in [
        "distance_m",
        "p_los",
        "pathloss_los_db",
        "pathloss_nlos_db",
        "antenna_gain_db",
        "rx_power_dbm",
    ] {
        assert!(s.get(key).is_some(), "{key} per sector");
    }
    // Out of the model's validity, or above the airspace: the range is in the message.
    bad_in(
        d,
        &[
            "probe",
            "--preset",
            "city",
            "--at",
            "10,10",
            "--altitude",
            "1",
        ],
        &["--altitude", "1.5"],
    );
    bad_in(
        d,
        &[
            "probe",
            "--preset",
            "city",
            "--at",
            "10,10",
            "--altitude",
            "400",
        ],
        &["--altitude", "max_altitude_m = 120"],
    );
    bad_in(
        d,
        &["probe", "--preset", "city", "--at", "5000,10"],
        &["--at", "outside the area"],
    );
    bad_in(
        d,
        &[
            "coverage", "--preset", "city", "--bs", "5", "--out", "x.csv",
        ],
        &["--bs"],
    );
}

#[test]
fn cellular_values_out_of_range_are_refused() {
    let dir = tempdir();
    let d = dir.path();
    let (text, _) = ok_in(d, &["scenario", "--preset", "city"]);
    for (from, to, needles) in [
        (
            "frequency_hz = 2000000000.0",
            "frequency_hz = 300000000.0",
            &["radio.frequency_hz", "0.5"][..],
        ),
        ("load = 0.5", "load = 1.5", &["radio.load"][..]),
        (
            "mech_tilt_deg = 6.0",
            "mech_tilt_deg = 120.0",
            &["mech_tilt_deg", "[-90, 90]"][..],
        ),
        (
            "height_m = 25.0",
            "height_m = 500.0",
            &["height_m", "[10, 150]"][..],
        ),
    ] {
        assert!(text.contains(from), "{from}");
        std::fs::write(d.join("c.toml"), text.replacen(from, to, 1)).unwrap();
        bad_in(d, &["coverage", "c.toml", "--out", "x.csv"], needles);
        assert!(!d.join("x.csv").exists());
    }
    // The printed city reads back to the same scenario.
    std::fs::write(d.join("c.toml"), &text).unwrap();
    let (again, _) = ok_in(d, &["scenario", "c.toml"]);
    assert_eq!(again, text);
}

#[test]
fn a_3d_sweep_resumes_its_own_rows() {
    let dir = tempdir();
    let d = dir.path();
    flight_scenario(d, "f.toml", LAYERS, "");
    let args = [
        "sweep",
        "f.toml",
        "--bs",
        "5,15",
        "--runs",
        "1",
        "--delta",
        "0.3,0.5",
        "--no-timing",
        "--out",
        "s",
    ];
    ok_in(d, &args);
    let first = read(&d.join("s/runs.csv"));
    // Run again on the same folder: every row is resumed (checked against the 3-D grid), none
    // computed anew, and the files are the same.
    ok_in(d, &args);
    assert_eq!(read(&d.join("s/runs.csv")), first);
    let text = String::from_utf8(first).unwrap();
    assert_eq!(text.lines().count(), 1 + 4, "{text}");
}

#[test]
fn the_memory_estimate_counts_every_layer_and_speed() {
    let d = tempdir();
    let big = |name: &str, extra: &str| {
        flight_scenario(d.path(), name, extra, "");
        let text = read_text(&d.path().join(name))
            .replace("width_m = 250.0", "width_m = 5000.0")
            .replace("height_m = 250.0", "height_m = 5000.0")
            .replace(
                "destination_m = [250.0, 250.0]",
                "destination_m = [5000.0, 5000.0]",
            );
        std::fs::write(d.path().join(name), text).unwrap();
    };
    big("flat.toml", "");
    big(
        "layers.toml",
        "altitudes_m = [10.0, 30.0, 60.0, 90.0]\nspeeds_m_per_s = [5.0, 10.0, 15.0]",
    );
    let refused = |name: &str| {
        let (code, _, err) = run_in(d.path(), &["plan", name, "--max-memory", "100M"]);
        assert_eq!(code, 3, "{err}");
        err
    };
    let flat = refused("flat.toml");
    let layers = refused("layers.toml");
    assert!(flat.contains("MiB of memory for 96752 AUs"), "{flat}");
    assert!(!flat.contains("time table"), "{flat}");
    // 4 layers x 3 speeds: a node per AU and layer, 18 moves and 2 vertical ones per node
    assert!(layers.contains("GiB of memory for 96752 AUs"), "{layers}");
    assert!(layers.contains("planner time table"), "{layers}");
}

#[test]
fn two_networks_add_their_columns_and_bad_network_lists_are_refused() {
    let dir = tempdir();
    let d = dir.path();
    let (city, _) = ok_in(d, &["scenario", "--preset", "city"]);
    let text = common::lte_and_wifi(&city, "80.0");
    std::fs::write(d.join("two.toml"), &text).unwrap();
    ok_in(d, &["coverage", "two.toml", "--out", "two.csv"]);
    let csv = read_text(&d.join("two.csv"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("no column {name}: {header:?}"))
    };
    let (p, lte, wifi, net) = (
        col("p_loss"),
        col("p_loss_lte"),
        col("p_loss_wifi"),
        col("network"),
    );
    col("sinr_p50_db_lte");
    assert!(!header.contains(&"sinr_p50_db_wifi"));
    let mut rows = 0;
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        let f = |k: usize| v[k].parse::<f64>().unwrap();
        // The written values have 17 significant digits: the product to rounding.
        assert!((f(p) - f(lte) * f(wifi)).abs() <= 1e-15, "{line}");
        let best = if f(wifi) < f(lte) { "wifi" } else { "lte" };
        assert_eq!(v[net], best, "{line}");
        rows += 1;
    }
    assert!(rows > 100);
    // probe gives each network's budget.
    let (out, _) = ok_in(d, &["probe", "two.toml", "--at", "1000,700,60"]);
    assert!(
        out.contains("network lte (model uma-av)") && out.contains("network wifi"),
        "{out}"
    );
    let cut = text.find("[[networks]]\nname = \"wifi\"").unwrap();
    let cases: [(String, &[&str]); 4] = [
        (
            format!(
                "networks = []\n{}",
                &text[..text.find("[[networks]]").unwrap()]
            ),
            &["networks", "empty"],
        ),
        (
            text.replace("name = \"wifi\"", "name = \"lte\""),
            &["networks[1].name", "unique"],
        ),
        (
            format!("{}[[networks]]\nname = \"wifi\"\n", &text[..cut]),
            &["networks[1].stations"],
        ),
        (
            text.replace(
                "random = { count = 40, seed = 3 }",
                "[[networks.stations.list]]\nx_m = 5.0\ny_m = 5.0\nlabel = \"site 3\"",
            ),
            &[
                "networks[1].stations.list[0].label",
                "unique across the networks",
            ],
        ),
    ];
    for (bad, needles) in cases {
        std::fs::write(d.join("bad.toml"), bad).unwrap();
        bad_in(d, &["coverage", "bad.toml", "--out", "x.csv"], needles);
        assert!(!d.join("x.csv").exists());
    }
}
