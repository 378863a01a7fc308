//! One planning path for every front end: the same scenario files planned through the CLI and the
//! web API give the same plan file, byte for byte (timing left out), and the same mission file.
//! (Python's side of the same comparison is `python/tests/test_front_ends.py`.)
//!
//! The scenarios: the paper's preset, the demo preset, the demo's 3-D flight (four layers, two
//! speeds, a battery, a no-fly zone), a cellular scenario and one of two networks (LTE and WiFi).

use crate::common;

use std::path::Path;

use common::server::Server;
use common::{lte_and_wifi, ok_in, read_text, tempdir};
use serde_json::json;

/// A `[geo]` table for scenarios written without one (missions need an origin).
const GEO: &str = "\n[geo]\norigin_lat_deg = 48.137\norigin_lon_deg = 11.575\n";

fn with_geo(dir: &Path, name: &str, text: String) -> String {
    let text = if text.contains("\n[geo]") {
        text
    } else {
        text + GEO
    };
    std::fs::write(dir.join(name), &text).unwrap();
    name.to_string()
}

/// The CLI's plan file and mission for `scenario` at `delta`.
fn cli(dir: &Path, scenario: &str, delta: &str) -> (String, String) {
    ok_in(
        dir,
        &[
            "plan",
            scenario,
            "--delta",
            delta,
            "--out",
            "cli.json",
            "--no-timing",
        ],
    );
    ok_in(
        dir,
        &["plan", scenario, "--delta", delta, "--export", "cli.plan"],
    );
    (
        read_text(&dir.join("cli.json")),
        read_text(&dir.join("cli.plan")),
    )
}

/// The web API's plan file and mission for `scenario` at `delta`.
fn web(dir: &Path, scenario: &str, delta: f64) -> (String, String, serde_json::Value) {
    let server = Server::start(&[dir.join(scenario).to_str().unwrap()]);
    let (status, view) = server.post_json("/api/plan", &json!({ "delta": delta }));
    assert_eq!(status, 200, "{view}");
    let file = |path: &str| {
        let (status, body) = server.get(path);
        assert_eq!(status, 200, "{path}: {}", String::from_utf8_lossy(&body));
        String::from_utf8(body).unwrap()
    };
    (
        file("/api/download/plan.json?timing=0"),
        file("/api/download/mission.plan"),
        view,
    )
}

fn same_through_every_front_end(dir: &Path, scenario: &str, delta: f64) -> serde_json::Value {
    let (cli_plan, cli_mission) = cli(dir, scenario, &delta.to_string());
    let (web_plan, web_mission, view) = web(dir, scenario, delta);
    assert_eq!(cli_plan, web_plan, "{scenario}: the plan files differ");
    assert_eq!(cli_mission, web_mission, "{scenario}: the missions differ");
    // The page's view is the same plan: its planned path is the file's.
    let file: serde_json::Value = serde_json::from_str(&cli_plan).unwrap();
    assert_eq!(view["planned"]["path"], file["path"], "{scenario}");
    file
}

#[test]
fn the_paper_and_demo_presets_plan_the_same_through_the_cli_and_the_web() {
    let dir = tempdir();
    for preset in ["paper", "demo"] {
        let (text, _) = ok_in(
            dir.path(),
            &["scenario", "--preset", preset, "--bs", "25", "--seed", "11"],
        );
        let name = with_geo(dir.path(), &format!("{preset}.toml"), text);
        let file = same_through_every_front_end(dir.path(), &name, 0.9);
        assert_eq!(file["status"], "optimal", "{preset}");
        assert!(file.get("lower_bound_s").is_none(), "{preset}: a flat plan");
    }
}

#[test]
fn the_3d_demo_plans_the_same_through_the_cli_and_the_web() {
    let dir = tempdir();
    ok_in(dir.path(), &["demo", "--out", "demo"]);
    let text = read_text(&dir.path().join("demo/scenario-3d.toml"));
    let name = with_geo(dir.path(), "city-3d.toml", text);
    let file = same_through_every_front_end(dir.path(), &name, 0.9);
    // The web page's plan is the 3-D plan, not a flattened one: it takes off from the ground and
    // lands on it, flies the scenario's layers, and has a time bound, energy and battery.
    let zs: Vec<f64> = file["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["z_m"].as_f64().expect("every point has z_m"))
        .collect();
    assert_eq!((zs[0], zs[zs.len() - 1]), (0.0, 0.0), "{zs:?}");
    assert!(
        zs[1..zs.len() - 1]
            .iter()
            .all(|z| [30.0, 60.0, 90.0, 120.0].contains(z)),
        "{zs:?}"
    );
    assert!(file["lower_bound_s"].as_f64().is_some());
    assert!(file["battery_left_wh"].as_f64().is_some());
    assert!(file["energy_j"].as_f64().is_some());
}

#[test]
fn a_cellular_scenario_plans_the_same_through_the_cli_and_the_web() {
    let dir = tempdir();
    let (text, _) = ok_in(dir.path(), &["scenario", "--preset", "city"]);
    // Coarser AUs keep the test short; the model is the city's.
    let text = text.replacen("au_radius_m = 10.0", "au_radius_m = 40.0", 1);
    assert!(
        text.contains("au_radius_m = 40.0"),
        "the city's AU radius moved"
    );
    let name = with_geo(dir.path(), "city.toml", text);
    same_through_every_front_end(dir.path(), &name, 0.8);
}

#[test]
fn a_scenario_of_two_networks_plans_the_same_through_the_cli_and_the_web() {
    let dir = tempdir();
    let (city, _) = ok_in(dir.path(), &["scenario", "--preset", "city"]);
    let text = lte_and_wifi(&city, "40.0");
    let name = with_geo(dir.path(), "two.toml", text);
    // The printed scenario is the file's (the web server plans what `scenario` prints).
    let (printed, _) = ok_in(dir.path(), &["scenario", &name]);
    assert!(
        printed.contains("[[networks]]\nname = \"wifi\""),
        "{printed}"
    );
    let file = same_through_every_front_end(dir.path(), &name, 0.95);
    assert_eq!(file["status"], "optimal");
}
