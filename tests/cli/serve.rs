//! `trackplan serve` through the real binary: the JSON API over HTTP (answers, the CLI's messages on
//! bad requests, the size limit), then the page in headless Chromium (load, drag D, press Plan, read
//! the statistics from the page and compare them with `trackplan plan` on the same scenario).
//!
//! Without Chromium the browser tests print "skipped: chromium not installed" and pass, except under
//! `CI=true`, where they fail (Debian: `apt-get install chromium`). `TRACKPLAN_SCREENSHOTS=DIR` saves
//! the page's screenshots there; `TRACKPLAN_MEASURE=N` repeats N drags and prints the timings (never
//! asserted).

mod cdp;
use crate::common;

use std::path::Path;
use std::time::Duration;

use common::run_in;
use common::server::Server;
use serde_json::{json, Value};

/// `trackplan plan SCENARIO --out plan.json --no-timing` in `dir`: the plan file's text.
fn cli_plan(dir: &Path, scenario_toml: &[u8]) -> String {
    std::fs::write(dir.join("scenario.toml"), scenario_toml).unwrap();
    let (code, _, stderr) = run_in(
        dir,
        &["plan", "scenario.toml", "--out", "plan.json", "--no-timing"],
    );
    assert_eq!(code, 0, "{stderr}");
    std::fs::read_to_string(dir.join("plan.json")).unwrap()
}

fn error_of(v: &Value) -> &str {
    v["error"]
        .as_str()
        .unwrap_or_else(|| panic!("no error in {v}"))
}

// ---------------------------------------------------------------------------------------------
// The JSON API

#[test]
fn the_api_answers_as_the_cli_does() {
    let server = Server::start(&["--preset", "demo", "--bs", "5", "--seed", "7"]);
    let dir = tempfile::tempdir().unwrap();

    let (status, page) = server.get("/");
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&page).contains("<canvas id=\"map\""));
    assert_eq!(server.get("/app.js").0, 200);
    assert_eq!(server.get("/style.css").0, 200);

    let sc = server.get_json("/api/scenario");
    assert_eq!(sc["summary"]["aus"], 986);
    assert_eq!(sc["summary"]["stations"].as_array().unwrap().len(), 5);
    assert_eq!(sc["summary"]["name"], "demo");

    // The loss map is `trackplan coverage`'s, AU by AU.
    let cov = server.get_json("/api/coverage");
    let (code, _, stderr) = run_in(
        dir.path(),
        &[
            "coverage", "--preset", "demo", "--bs", "5", "--seed", "7", "--out", "c.json",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    let cli: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("c.json")).unwrap()).unwrap();
    let cli = cli.as_array().unwrap();
    assert_eq!(cov["x_m"].as_array().unwrap().len(), cli.len());
    for (k, row) in cli.iter().enumerate() {
        assert_eq!(cov["x_m"][k], row["x_m"]);
        assert_eq!(cov["y_m"][k], row["y_m"]);
        assert_eq!(cov["sinr_db"][k], row["sinr_db"]);
        assert_eq!(cov["p_loss"][k], row["p_loss"]);
        assert_eq!(cov["mcs"][k], row["mcs"]);
        assert_eq!(cov["serving_bs"][k], row["serving_bs"]);
    }
    assert_eq!(cov["colours"]["palette"].as_array().unwrap().len(), 256);

    // A plan with a new D and delta; the plan file is `trackplan plan --out`'s on the scenario file
    // the server gives.
    let (status, plan) = server.post_json(
        "/api/plan",
        &json!({"origin_m": [20.0, 30.0], "destination_m": [230.0, 200.0], "delta": 0.8}),
    );
    assert_eq!(status, 200, "{plan}");
    assert_eq!(plan["destination_m"], json!([230.0, 200.0]));
    let (status, toml) = server.get("/api/download/scenario.toml");
    assert_eq!(status, 200);
    let toml_text = String::from_utf8(toml.clone()).unwrap();
    assert!(toml_text.contains("destination_m = [230.0, 200.0]"));
    assert!(toml_text.contains("delta = 0.8"));
    let cli_file = cli_plan(dir.path(), &toml);
    let (status, ours) = server.get("/api/download/plan.json?timing=0");
    assert_eq!(status, 200);
    assert_eq!(String::from_utf8(ours).unwrap(), cli_file);
    let cli_json: Value = serde_json::from_str(&cli_file).unwrap();
    assert_eq!(plan["status"], cli_json["status"]);
    assert_eq!(plan["planned"]["length_m"], cli_json["length_m"]);
    assert_eq!(
        plan["planned"]["delivery_ratio"],
        cli_json["delivery_ratio"]
    );
    assert_eq!(plan["shortest"], cli_json["shortest"]);
    // With timing, as `trackplan plan --out` writes it.
    let timed: Value = serde_json::from_slice(&server.get("/api/download/plan.json").1).unwrap();
    assert!(timed["stats"]["solve_ms"].is_f64());

    // The AU read-out is the coverage row of the AU under the point.
    let au = server.get_json("/api/au?x_m=125&y_m=125");
    let id = au["id"].as_u64().unwrap() as usize;
    assert_eq!(au["sinr_db"], cli[id]["sinr_db"]);
    assert_eq!(au["serving"]["index"], cli[id]["serving_bs"]);

    // Stations: added, moved, removed; the map is recomputed.
    let (status, added) = server.post_json(
        "/api/stations",
        &json!({"action": "add", "x_m": 60.0, "y_m": 200.0}),
    );
    assert_eq!(status, 200, "{added}");
    assert_eq!(added["summary"]["stations"].as_array().unwrap().len(), 6);
    assert_eq!(added["version"], 2);
    let (status, moved) = server.post_json(
        "/api/stations",
        &json!({"action": "move", "index": 5, "x_m": 70.0, "y_m": 190.0}),
    );
    assert_eq!(status, 200);
    assert_eq!(moved["summary"]["stations"][5]["x_m"], 70.0);
    // O, D and delta of the plan are kept through the edits.
    assert_eq!(
        moved["summary"]["mission"]["destination_m"],
        json!([230.0, 200.0])
    );
    let (status, removed) =
        server.post_json("/api/stations", &json!({"action": "remove", "index": 0}));
    assert_eq!(status, 200);
    assert_eq!(removed["summary"]["stations"].as_array().unwrap().len(), 5);
    // The edited scenario plans as its file does.
    let (status, plan) = server.post_json("/api/plan", &json!({}));
    assert_eq!(status, 200, "{plan}");
    let (_, toml) = server.get("/api/download/scenario.toml");
    let cli_file = cli_plan(dir.path(), &toml);
    assert_eq!(
        String::from_utf8(server.get("/api/download/plan.json?timing=0").1).unwrap(),
        cli_file
    );

    // A new scenario as TOML, then as a preset.
    let (status, body) = server.request(
        "POST",
        "/api/scenario",
        Some("application/toml"),
        b"name = \"small\"\n[area]\nwidth_m = 100.0\nheight_m = 80.0\n[stations]\nrandom = { count = 3 }\n",
    );
    assert_eq!(status, 200, "{}", String::from_utf8_lossy(&body));
    let v: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(v["summary"]["name"], "small");
    assert_eq!(
        server.get("/api/download/plan.json").0,
        404,
        "a new scenario has no plan yet"
    );
    let (status, v) = server.post_json(
        "/api/scenario",
        &json!({"preset": "paper", "bs": 7, "seed": 3}),
    );
    assert_eq!(status, 200, "{v}");
    assert_eq!(v["summary"]["stations"].as_array().unwrap().len(), 7);
    let cancel = server.post_json("/api/plan/cancel", &json!({}));
    assert_eq!(cancel.0, 200);
}

#[test]
fn bad_requests_get_4xx_with_the_cli_messages() {
    let server = Server::start(&["--preset", "demo", "--bs", "5"]);
    let dir = tempfile::tempdir().unwrap();

    // delta out of range: the scenario file's message, word for word.
    let (status, v) = server.post_json("/api/plan", &json!({"delta": 1.5}));
    assert_eq!(status, 400);
    assert_eq!(error_of(&v), "mission.delta: must be in (0, 1], got 1.5");
    let bad_toml = "[mission]\ndelta = 1.5\n[stations]\nrandom = { count = 3 }\n";
    std::fs::write(dir.path().join("bad.toml"), bad_toml).unwrap();
    let (code, _, stderr) = run_in(dir.path(), &["plan", "bad.toml"]);
    assert_eq!(code, 2);
    assert_eq!(
        stderr.trim(),
        "trackplan: error: bad.toml: mission.delta: must be in (0, 1], got 1.5"
    );
    let (status, body) = server.request(
        "POST",
        "/api/scenario",
        Some("application/toml"),
        bad_toml.as_bytes(),
    );
    assert_eq!(status, 400);
    let v: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(
        error_of(&v),
        "scenario: mission.delta: must be in (0, 1], got 1.5"
    );

    // O outside the area, unknown fields, a bad preset, a bad index.
    let (status, v) = server.post_json("/api/plan", &json!({"origin_m": [-5.0, 0.0]}));
    assert_eq!(status, 400);
    assert!(error_of(&v).starts_with("mission.origin_m (O)"), "{v}");
    let (status, v) = server.post_json("/api/plan", &json!({"delta": 0.5, "speed": 3}));
    assert_eq!(status, 400);
    assert!(error_of(&v).contains("unknown field `speed`"), "{v}");
    let (status, v) = server.post_json("/api/plan", &json!({"budget_ms": 0}));
    assert_eq!(status, 400);
    assert!(
        error_of(&v).starts_with("budget_ms: give 1 to 600000 ms"),
        "{v}"
    );
    let (status, v) = server.post_json("/api/scenario", &json!({"preset": "moon"}));
    assert_eq!(status, 400);
    assert_eq!(
        error_of(&v),
        "unknown preset `moon`: use one of paper, demo, city"
    );
    let (status, v) = server.post_json("/api/scenario", &json!({"preset": "demo", "bs": 0}));
    assert_eq!(status, 400);
    assert_eq!(
        error_of(&v),
        "preset demo: stations.random.count: must be at least 1"
    );
    let (status, v) = server.post_json("/api/stations", &json!({"action": "remove", "index": 9}));
    assert_eq!(status, 400);
    assert_eq!(
        error_of(&v),
        "index: no station 9; the scenario has 5 stations (0 to 4)"
    );
    let (status, v) = server.post_json(
        "/api/stations",
        &json!({"action": "add", "x_m": 900.0, "y_m": 1.0}),
    );
    assert_eq!(status, 400);
    assert!(error_of(&v).starts_with("stations.list[5]"), "{v}");
    let (status, v) = server.post_json("/api/stations", &json!({"action": "teleport"}));
    assert_eq!(status, 400);
    assert!(error_of(&v).contains("teleport"), "{v}");

    // Not JSON, not the media type, over the size limit.
    let (status, _) = server.request("POST", "/api/plan", Some("application/json"), b"{delta");
    assert_eq!(status, 400);
    let (status, _) = server.request("POST", "/api/plan", Some("text/plain"), b"{}");
    assert_eq!(status, 415);
    let (status, _) = server.request("POST", "/api/plan", None, b"{}");
    assert_eq!(status, 415);
    let huge = vec![b'#'; 2 * 1024 * 1024 + 1];
    let (status, body) = server.request("POST", "/api/scenario", Some("application/toml"), &huge);
    assert_eq!(status, 413, "{}", String::from_utf8_lossy(&body));
    let v: Value = serde_json::from_slice(&body).unwrap();
    assert!(error_of(&v).contains("over the limit"), "{v}");
    // The scenario is unchanged after every refusal.
    let sc = server.get_json("/api/scenario");
    assert_eq!(sc["version"], 1);
    assert_eq!(sc["summary"]["stations"].as_array().unwrap().len(), 5);

    // The read-out: outside the area, not a number, missing.
    let (status, body) = server.get("/api/au?x_m=900&y_m=1");
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("outside the area"));
    assert_eq!(server.get("/api/au?x_m=abc&y_m=1").0, 400);
    assert_eq!(server.get("/api/au?x_m=1").0, 400);

    // Downloads: only the named files; missions need [geo] and a plan.
    assert_eq!(server.get("/api/download/plan.json").0, 404);
    assert_eq!(server.get("/api/download/..%2F..%2Fetc%2Fpasswd").0, 404);
    assert_eq!(server.get("/api/download/mission.exe").0, 404);
    assert_eq!(server.get("/api/download/plan.json?timing=2").0, 400);
    assert_eq!(server.get("/etc/passwd").0, 404);
    let (status, _) = server.post_json("/api/plan", &json!({}));
    assert_eq!(status, 200);
    let (status, body) = server.get("/api/download/mission.kml");
    assert_eq!(status, 400);
    assert!(String::from_utf8_lossy(&body).contains("[geo]"));

    // A page served from another name (DNS rebinding) is refused.
    let (status, _) =
        server.request_with_host("GET", "/api/scenario", None, b"", Some("evil.example"));
    assert_eq!(status, 403);
}

#[test]
fn missions_download_with_a_geo_origin() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = "name = \"geo\"\n[geo]\norigin_lat_deg = 48.85\norigin_lon_deg = 2.35\n[stations]\nrandom = { count = 25 }\n";
    std::fs::write(dir.path().join("geo.toml"), scenario).unwrap();
    let path = dir.path().join("geo.toml");
    let server = Server::start(&[path.to_str().unwrap()]);
    let sc = server.get_json("/api/scenario");
    assert!(sc["summary"]["geo"]["m_per_deg_lat"].as_f64().unwrap() > 111_000.0);
    let (status, _) = server.post_json("/api/plan", &json!({"delta": 0.5}));
    assert_eq!(status, 200);
    // The same files as `trackplan plan --export`.
    let (_, toml) = server.get("/api/download/scenario.toml");
    std::fs::write(dir.path().join("s.toml"), &toml).unwrap();
    for ext in ["plan", "waypoints", "kml", "geojson"] {
        let (status, body) = server.get(&format!("/api/download/mission.{ext}"));
        assert_eq!(status, 200, "{ext}");
        let out = format!("m.{ext}");
        let (code, _, stderr) = run_in(dir.path(), &["plan", "s.toml", "--export", &out]);
        assert_eq!(code, 0, "{stderr}");
        assert_eq!(body, std::fs::read(dir.path().join(&out)).unwrap(), "{ext}");
    }
}

#[test]
fn a_newer_plan_request_supersedes_an_older_one() {
    // A large map, so that the first plan is still running when the second one comes in; if the
    // machine is fast enough to finish it first, both are answered and the check below is moot
    // (said in the output).
    let dir = tempfile::tempdir().unwrap();
    let scenario = "[area]\nwidth_m = 1000.0\nheight_m = 1000.0\nau_radius_m = 1.5\n[mission]\ndelta = 0.95\n[stations]\nrandom = { count = 200 }\n";
    std::fs::write(dir.path().join("big.toml"), scenario).unwrap();
    let server = Server::start(&[dir.path().join("big.toml").to_str().unwrap()]);
    let client = server.client;
    let first =
        std::thread::spawn(move || client.post_json("/api/plan", &json!({"budget_ms": 3000})));
    std::thread::sleep(Duration::from_millis(200));
    let (status, second) =
        server.post_json("/api/plan", &json!({"delta": 0.1, "budget_ms": 20000}));
    assert_eq!(status, 200, "{second}");
    let (status, first) = first.join().unwrap();
    match status {
        409 => {
            assert_eq!(first["superseded"], true);
            assert!(error_of(&first).starts_with("superseded"));
        }
        200 => println!("the first plan finished before the second came in"),
        other => panic!("first plan: {other} {first}"),
    }
    // The plan kept is the second one.
    let kept: Value = serde_json::from_slice(&server.get("/api/download/plan.json").1).unwrap();
    assert_eq!(kept["delta"], 0.1);
}

// ---------------------------------------------------------------------------------------------
// The page in headless Chromium

/// The statistics the page shows, read from the DOM (`data-value`, the full-precision numbers).
fn page_stats(page: &mut cdp::Page) -> Value {
    page.eval(
        "(() => { const o = {}; for (const el of document.querySelectorAll('#stats td')) { o[el.id] = el.dataset.value ?? null; } o.seq = document.getElementById('plan-state').dataset.seq; return o; })()",
    )
}

fn num(v: &Value) -> f64 {
    v.as_str()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The page's figures equal those of the plan file.
fn assert_page_matches(stats: &Value, plan: &Value) {
    assert_eq!(stats["stat-planned-status"], plan["status"]);
    for field in ["length_m", "delay_s", "delivery_ratio"] {
        assert_eq!(
            num(&stats[format!("stat-planned-{field}")]),
            plan[field].as_f64().unwrap(),
            "planned {field}"
        );
        assert_eq!(
            num(&stats[format!("stat-shortest-{field}")]),
            plan["shortest"][field].as_f64().unwrap(),
            "shortest {field}"
        );
    }
    assert_eq!(
        num(&stats["stat-planned-hops"]) as u64,
        plan["hops"].as_u64().unwrap()
    );
}

fn wait_plan_after(page: &mut cdp::Page, seq: u64) -> u64 {
    page.wait_for(
        &format!(
            "document.getElementById('plan-state').dataset.state === 'done' && Number(document.getElementById('plan-state').dataset.seq) > {seq}"
        ),
        Duration::from_secs(60),
    );
    page.eval("Number(document.getElementById('plan-state').dataset.seq)")
        .as_u64()
        .unwrap()
}

/// Types a delta into its box (the page plans on change).
fn set_delta(page: &mut cdp::Page, value: &str) {
    page.eval(&format!(
        "(() => {{ const e = document.getElementById('delta-value'); e.value = '{value}'; e.dispatchEvent(new Event('change')); }})()"
    ));
}

fn save_screenshot(page: &mut cdp::Page, name: &str) {
    if let Some(dir) = std::env::var_os("TRACKPLAN_SCREENSHOTS") {
        let png = page.screenshot();
        assert!(png.starts_with(b"\x89PNG"));
        std::fs::write(Path::new(&dir).join(name), png).unwrap();
    }
}

/// The Chromium binary; `None` when it is not installed (the test then says it is skipped), except
/// under `CI=true`, where a missing Chromium fails the test.
fn chromium_or_skip() -> Option<std::path::PathBuf> {
    let found = cdp::chromium_path();
    if found.is_none() {
        assert_ne!(
            std::env::var("CI").as_deref(),
            Ok("true"),
            "chromium is not installed (apt-get install chromium); under CI=true the browser tests do not skip"
        );
        println!("skipped: chromium not installed");
    }
    found
}

#[test]
fn the_page_plans_in_a_real_browser_as_the_cli_does() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let server = Server::start(&["--preset", "demo", "--bs", "25", "--seed", "11"]);
    let dir = tempfile::tempdir().unwrap();
    let browser = cdp::Browser::start(&chromium, 1280, 900);
    let mut page = browser.page(1280, 900);
    page.goto(&server.url("/"));
    page.wait_for(
        "document.body.dataset.ready === '1'",
        Duration::from_secs(60),
    );
    let mut seq = wait_plan_after(&mut page, 0);

    // The paper's Fig. 4 case: delta 0.9 from corner to corner, around the coverage hole; the
    // pointer over a hexagon of the hole.
    set_delta(&mut page, "0.9");
    seq = wait_plan_after(&mut page, seq);
    let stats = page_stats(&mut page);
    let (_, toml) = server.get("/api/download/scenario.toml");
    let cli: Value = serde_json::from_str(&cli_plan(dir.path(), &toml)).unwrap();
    assert_page_matches(&stats, &cli);
    assert_ne!(
        cli["hops"], cli["shortest"]["hops"],
        "a detour at delta 0.9"
    );
    let p = page.eval("trackplan.toClient(215, 200)");
    page.hover(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    page.wait_for(
        "document.getElementById('readout').textContent.includes('no link')",
        Duration::from_secs(30),
    );
    save_screenshot(&mut page, "serve-plan.png");

    // Drag D from its corner to a point in the area; the page plans on release.
    let d = page.eval("trackplan.state.d");
    let from = page.eval(&format!("trackplan.toClient({}, {})", d[0], d[1]));
    let to = page.eval("trackplan.toClient(150, 210)");
    page.drag(
        (from[0].as_f64().unwrap(), from[1].as_f64().unwrap()),
        (to[0].as_f64().unwrap(), to[1].as_f64().unwrap()),
        12,
    );
    seq = wait_plan_after(&mut page, seq);
    let d_after = page.eval("trackplan.state.d");
    assert!(
        (d_after[0].as_f64().unwrap() - 150.0).abs() < 1.0,
        "{d_after}"
    );
    assert!(
        (d_after[1].as_f64().unwrap() - 210.0).abs() < 1.0,
        "{d_after}"
    );
    let stats = page_stats(&mut page);
    let (_, toml) = server.get("/api/download/scenario.toml");
    let cli: Value = serde_json::from_str(&cli_plan(dir.path(), &toml)).unwrap();
    assert_page_matches(&stats, &cli);

    // A higher delta, typed in, then the Plan button.
    set_delta(&mut page, "0.95");
    seq = wait_plan_after(&mut page, seq);
    let (bx, by) = page.centre_of("#plan-button");
    page.click(bx, by);
    seq = wait_plan_after(&mut page, seq);
    let stats = page_stats(&mut page);
    let (_, toml) = server.get("/api/download/scenario.toml");
    assert!(String::from_utf8_lossy(&toml).contains("delta = 0.95"));
    let cli_text = cli_plan(dir.path(), &toml);
    let cli: Value = serde_json::from_str(&cli_text).unwrap();
    assert_page_matches(&stats, &cli);
    assert_eq!(
        String::from_utf8(server.get("/api/download/plan.json?timing=0").1).unwrap(),
        cli_text
    );

    // The hover read-out shows the AU under the pointer.
    let p = page.eval("trackplan.toClient(60, 60)");
    page.hover(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    page.wait_for(
        "document.getElementById('readout').textContent.includes('SINR')",
        Duration::from_secs(30),
    );
    let au = server.get_json("/api/au?x_m=60&y_m=60");
    let shown = page
        .eval("document.getElementById('readout').textContent")
        .to_string();
    assert!(
        shown.contains(&format!("{} (q {}, r {})", au["id"], au["q"], au["r"])),
        "{shown}"
    );

    // A station added by a click: the map is recomputed and the page plans again.
    page.eval("document.querySelector('input[name=tool][value=add]').click()");
    let p = page.eval("trackplan.toClient(200, 60)");
    page.click(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    seq = wait_plan_after(&mut page, seq);
    assert_eq!(page.eval("trackplan.state.summary.stations.length"), 26);
    let stats = page_stats(&mut page);
    let (_, toml) = server.get("/api/download/scenario.toml");
    let cli: Value = serde_json::from_str(&cli_plan(dir.path(), &toml)).unwrap();
    assert_page_matches(&stats, &cli);

    // A bad value typed in: the server's message is shown, nothing planned.
    set_delta(&mut page, "1.5");
    page.wait_for(
        "document.getElementById('plan-state').dataset.state === 'error'",
        Duration::from_secs(30),
    );
    let msg = page.eval("document.getElementById('message').textContent");
    assert_eq!(msg, "mission.delta: must be in (0, 1], got 1.5");

    // The loss view.
    set_delta(&mut page, "0.9");
    seq = wait_plan_after(&mut page, seq);
    page.eval("(() => { const e = document.getElementById('value'); e.value = 'loss'; e.dispatchEvent(new Event('change')); })()");
    page.eval("document.querySelector('input[name=tool][value=od]').click()");
    page.wait_for(
        "document.getElementById('legend-label').textContent === 'loss P_i'",
        Duration::from_secs(10),
    );

    measure(&mut page, seq);
}

/// `TRACKPLAN_MEASURE=N`: N drags of D, the page's and the server's times printed (not asserted).
fn measure(page: &mut cdp::Page, mut seq: u64) {
    let Some(n) = std::env::var("TRACKPLAN_MEASURE")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
    else {
        return;
    };
    let first_load = page.eval("(() => { const e = performance.getEntriesByType('navigation')[0]; return [e.domContentLoadedEventEnd, e.loadEventEnd, trackplan.readyMs]; })()");
    page.eval("trackplan.timings.length = 0");
    for k in 0..n {
        let d = page.eval("trackplan.state.d");
        let from = page.eval(&format!("trackplan.toClient({}, {})", d[0], d[1]));
        let (x, y) = (
            40.0 + f64::from(k % 8) * 25.0,
            120.0 + f64::from(k % 5) * 25.0,
        );
        let to = page.eval(&format!("trackplan.toClient({x}, {y})"));
        page.drag(
            (from[0].as_f64().unwrap(), from[1].as_f64().unwrap()),
            (to[0].as_f64().unwrap(), to[1].as_f64().unwrap()),
            4,
        );
        seq = wait_plan_after(page, seq);
    }
    let t = page.eval("trackplan.timings");
    let col = |name: &str| -> Vec<f64> {
        let mut v: Vec<f64> = t
            .as_array()
            .unwrap()
            .iter()
            .map(|e| e[name].as_f64().unwrap())
            .collect();
        v.sort_by(f64::total_cmp);
        v
    };
    for name in [
        "server_ms",
        "solve_ms",
        "round_trip_ms",
        "page_ms",
        "release_to_drawn_ms",
    ] {
        let v = col(name);
        println!(
            "measured {name}: median {:.1} ms, max {:.1} ms over {} drags",
            v[v.len() / 2],
            v[v.len() - 1],
            v.len()
        );
    }
    println!(
        "measured first load: DOMContentLoaded {:.0} ms, load {:.0} ms, ready (map and first plan drawn) {:.0} ms",
        first_load[0].as_f64().unwrap(),
        first_load[1].as_f64().unwrap(),
        first_load[2].as_f64().unwrap()
    );
}

/// The Web Mercator tile (x, y) that holds a point at zoom `z` (the OpenStreetMap wiki's formula).
fn tile_of(lat_deg: f64, lon_deg: f64, z: u32) -> (u64, u64) {
    let n = f64::from(1u32 << z);
    let lat = lat_deg.to_radians();
    let x = ((lon_deg + 180.0) / 360.0 * n).floor() as u64;
    let y = ((1.0 - (lat.tan() + 1.0 / lat.cos()).ln() / std::f64::consts::PI) / 2.0 * n).floor()
        as u64;
    (x, y)
}

#[test]
fn the_base_map_is_off_until_asked_and_follows_the_template() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("geo.toml");
    std::fs::write(
        &path,
        "name = \"geo\"\n[geo]\norigin_lat_deg = 48.85\norigin_lon_deg = 2.35\n[stations]\nrandom = { count = 25 }\n",
    )
    .unwrap();
    let server = Server::start(&[path.to_str().unwrap()]);
    let browser = cdp::Browser::start(&chromium, 1280, 900);
    let mut page = browser.page(1280, 900);
    page.goto(&server.url("/"));
    page.wait_for(
        "document.body.dataset.ready === '1'",
        Duration::from_secs(60),
    );
    let tiles_asked = "performance.getEntriesByType('resource').map((e) => e.name).filter((n) => n.includes('/tiles/'))";
    assert_eq!(page.eval(tiles_asked), json!([]));
    // Tiles from this server's (missing) /tiles/ path: asked for, answered 404, drawn as nothing.
    let template = server.url("/tiles/{z}/{x}/{y}.png");
    page.eval(&format!(
        "(() => {{ const t = document.getElementById('tiles'); t.value = {}; t.dispatchEvent(new Event('change')); const b = document.getElementById('basemap'); b.click(); }})()",
        json!(template)
    ));
    page.wait_for(
        &format!("{tiles_asked}.length > 0"),
        Duration::from_secs(30),
    );
    let z = page.eval("(() => { const v = trackplan.state.view; return Math.round(Math.log2(156543.03 * Math.cos(48.85 * Math.PI / 180) * v.s)); })()").as_u64().unwrap() as u32;
    let (x, y) = tile_of(48.85, 2.35, z);
    let corner = server.url(&format!("/tiles/{z}/{x}/{y}.png"));
    // The tiles are asked for one by one: wait for the corner's (or time out and report).
    page.wait_for(
        &format!("{tiles_asked}.includes({})", json!(corner)),
        Duration::from_secs(30),
    );
    let asked = page.eval(tiles_asked);
    assert!(
        asked
            .as_array()
            .unwrap()
            .iter()
            .any(|u| u == &json!(corner)),
        "{corner} not in {asked}"
    );
    // The page still plans with the base map on.
    let seq = page
        .eval("Number(document.getElementById('plan-state').dataset.seq)")
        .as_u64()
        .unwrap();
    let (bx, by) = page.centre_of("#plan-button");
    page.click(bx, by);
    wait_plan_after(&mut page, seq);
}

/// The page's value of a stats cell as a number.
fn stat(stats: &Value, id: &str) -> f64 {
    num(&stats[id])
}

/// Relative closeness, for values a text file prints with 16 significant digits.
fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

#[test]
fn the_page_plans_the_3d_city_demo_as_the_cli_does() {
    let Some(chromium) = chromium_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (code, _, stderr) = run_in(dir.path(), &["demo", "--out", "demo"]);
    assert_eq!(code, 0, "{stderr}");
    let scenario = dir.path().join("demo/scenario-3d.toml");
    let server = Server::start(&[scenario.to_str().unwrap()]);
    let browser = cdp::Browser::start(&chromium, 1400, 1100);
    let mut page = browser.page(1400, 1100);
    page.goto(&server.url("/"));
    page.wait_for(
        "document.body.dataset.ready === '1'",
        Duration::from_secs(120),
    );
    let mut seq = wait_plan_after(&mut page, 0);

    // Every layer is offered; the no-fly zone is drawn with its band.
    let layers =
        page.eval("[...document.getElementById('layer').options].map((o) => o.textContent)");
    let layers = layers.as_array().unwrap();
    assert_eq!(layers.len(), 4, "{layers:?}");
    assert!(layers[2].as_str().unwrap().starts_with("altitude 90 m"));
    assert_eq!(
        page.eval("document.getElementById('layer').disabled"),
        false
    );
    assert_eq!(
        page.eval("document.getElementById('zone-key').hidden"),
        false
    );
    let options = page.eval("document.getElementById('options').textContent");
    assert!(
        options.as_str().unwrap().contains("1 no-fly zone"),
        "{options}"
    );
    assert!(
        options.as_str().unwrap().contains("speeds 10, 15 m/s"),
        "{options}"
    );

    // A layer or a firmware the scenario or the CLI does not have: refused, named.
    let (status, body) = server.get("/api/coverage?layer=4");
    assert_eq!(status, 400);
    let body: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(
        error_of(&body),
        "layer: no layer 4; the scenario has 4 layers (0 to 3)"
    );
    let (status, body) = server.get("/api/download/mission.plan?firmware=inav");
    assert_eq!(status, 400);
    let body: Value = serde_json::from_slice(&body).unwrap();
    assert_eq!(
        error_of(&body),
        "firmware: give px4 or ardupilot, got \"inav\""
    );

    // The map of the 90 m layer is the CLI's layer at 90 m.
    page.eval("(() => { const e = document.getElementById('layer'); e.value = '2'; e.dispatchEvent(new Event('change')); })()");
    page.wait_for(
        "trackplan.state.coverage.layer === 2",
        Duration::from_secs(30),
    );
    let shown = page.eval("trackplan.state.coverage.p_loss");
    let (code, _, stderr) = run_in(
        dir.path(),
        &["coverage", "demo/scenario-3d.toml", "--out", "layers.csv"],
    );
    assert_eq!(code, 0, "{stderr}");
    let csv = std::fs::read_to_string(dir.path().join("layers.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (alt, loss) = (col("altitude_m"), col("p_loss"));
    let cli: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[alt].parse::<f64>().unwrap() == 90.0)
        .map(|f| f[loss].parse().unwrap())
        .collect();
    let shown: Vec<f64> = shown
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(shown.len(), cli.len());
    assert!(shown.iter().zip(&cli).all(|(a, b)| close(*a, *b)));

    // Plan at delta 0.9: the page's figures are the CLI's, the flight's included.
    set_delta(&mut page, "0.9");
    seq = wait_plan_after(&mut page, seq);
    let stats = page_stats(&mut page);
    let (_, toml) = server.get("/api/download/scenario.toml");
    let cli_text = cli_plan(dir.path(), &toml);
    let cli: Value = serde_json::from_str(&cli_text).unwrap();
    assert_page_matches(&stats, &cli);
    for field in ["energy_j", "battery_left_wh", "longest_gap_s"] {
        assert_eq!(
            stat(&stats, &format!("stat-planned-{field}")),
            cli[field].as_f64().unwrap(),
            "planned {field}"
        );
        assert_eq!(
            stat(&stats, &format!("stat-shortest-{field}")),
            cli["shortest"][field].as_f64().unwrap(),
            "shortest {field}"
        );
    }
    assert_eq!(
        stat(&stats, "stat-planned-proof"),
        cli["lower_bound_s"].as_f64().unwrap()
    );
    let altitudes: std::collections::BTreeSet<String> = cli["path"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["z_m"].as_f64().unwrap())
        .filter(|z| *z > 0.0)
        .map(|z| z.to_string())
        .collect();
    assert_eq!(
        stats["stat-planned-altitudes"].as_str().unwrap(),
        altitudes.into_iter().collect::<Vec<_>>().join(",")
    );
    assert_eq!(
        String::from_utf8(server.get("/api/download/plan.json?timing=0").1).unwrap(),
        cli_text
    );
    page.wait_for(
        &format!("document.getElementById('profile').dataset.seq === '{seq}'"),
        Duration::from_secs(30),
    );

    // Downloads: the mission for the firmware and vehicle chosen on the page, and the profile,
    // are the bytes of `trackplan plan --export --firmware --vehicle --profile`.
    page.eval("(() => { for (const [id, v] of [['firmware', 'ardupilot'], ['vehicle', 'vtol']]) { const e = document.getElementById(id); e.value = v; e.dispatchEvent(new Event('change')); } })()");
    let href = page.eval(
        "document.querySelector('#dl-missions a[data-file=\"mission.plan\"]').getAttribute('href')",
    );
    let href = href.as_str().unwrap();
    assert_eq!(
        href,
        "/api/download/mission.plan?firmware=ardupilot&vehicle=vtol"
    );
    let (code, _, stderr) = run_in(
        dir.path(),
        &[
            "plan",
            "scenario.toml",
            "--export",
            "m.plan",
            "--firmware",
            "ardupilot",
            "--vehicle",
            "vtol",
            "--profile",
            "profile.png",
        ],
    );
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        server.get(href).1,
        std::fs::read(dir.path().join("m.plan")).unwrap()
    );
    assert_eq!(
        server.get("/api/download/profile.png").1,
        std::fs::read(dir.path().join("profile.png")).unwrap()
    );
    let (code, _, stderr) = run_in(
        dir.path(),
        &["coverage", "scenario.toml", "--out", "loss.geojson"],
    );
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        server.get("/api/download/coverage.geojson").1,
        std::fs::read(dir.path().join("loss.geojson")).unwrap()
    );
    let (code, _, stderr) = run_in(
        dir.path(),
        &["coverage", "scenario.toml", "--out", "loss.tif"],
    );
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(
        server.get("/api/download/coverage.tif").1,
        std::fs::read(dir.path().join("loss.tif")).unwrap(),
        "the page's GeoTIFF is the CLI's"
    );

    // The read-out of a cellular scenario is probe's link budget on the layer shown.
    let p = page.eval("trackplan.toClient(600, 400)");
    page.hover(p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    page.wait_for(
        "document.getElementById('readout').textContent.includes('serving sector')",
        Duration::from_secs(30),
    );
    let shown = page.eval("document.getElementById('readout').textContent");
    let shown = shown.as_str().unwrap();
    assert!(shown.contains("at 90 m"), "{shown}");
    // `trackplan probe --at X,Y,90`'s SINR percentiles per link direction, at the pointer's point.
    let at = page.eval("[trackplan.state.hover.probe.x_m, trackplan.state.hover.probe.y_m]");
    let at = format!("{},{},90", at[0], at[1]);
    let (code, out, stderr) = run_in(
        dir.path(),
        &["probe", "scenario.toml", "--at", &at, "--json"],
    );
    assert_eq!(code, 0, "{stderr}");
    let probe: Value = serde_json::from_str(&out).unwrap();
    for dir in ["downlink", "uplink"] {
        let d = &probe["states"][dir];
        if d.is_null() {
            continue;
        }
        let want = format!(
            "SINR {dir} p10 / p50 / p90{:.1} / {:.1} / {:.1} dB",
            d["p10_db"].as_f64().unwrap(),
            d["p50_db"].as_f64().unwrap(),
            d["p90_db"].as_f64().unwrap()
        );
        assert!(shown.contains(&want), "{want} in {shown}");
    }
    save_screenshot(&mut page, "serve-3d.png");

    // A refused delta: said beside the delta, the old figures greyed.
    set_delta(&mut page, "1.5");
    page.wait_for(
        "document.getElementById('plan-state').dataset.state === 'error'",
        Duration::from_secs(30),
    );
    assert_eq!(
        page.eval("document.getElementById('err-delta').textContent"),
        "mission.delta: must be in (0, 1], got 1.5"
    );
    assert_eq!(
        page.eval("document.getElementById('stats').classList.contains('stale')"),
        true
    );
    set_delta(&mut page, "0.8");
    seq = wait_plan_after(&mut page, seq);
    assert_eq!(
        page.eval("document.getElementById('stats').classList.contains('stale') || document.getElementById('err-delta').textContent !== ''"),
        false
    );

    // Drag D to five points: the time from the release to the drawn plan (printed, not asserted).
    page.eval("trackplan.timings.length = 0");
    for (x, y) in [
        (1500.0, 1700.0),
        (1900.0, 1000.0),
        (1000.0, 1900.0),
        (1300.0, 300.0),
        (1950.0, 1950.0),
    ] {
        let d = page.eval("trackplan.state.d");
        let from = page.eval(&format!("trackplan.toClient({}, {})", d[0], d[1]));
        let to = page.eval(&format!("trackplan.toClient({x}, {y})"));
        page.drag(
            (from[0].as_f64().unwrap(), from[1].as_f64().unwrap()),
            (to[0].as_f64().unwrap(), to[1].as_f64().unwrap()),
            6,
        );
        seq = wait_plan_after(&mut page, seq);
    }
    let t = page.eval("trackplan.timings");
    let mut drawn: Vec<f64> = t
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["trigger"] == "drag")
        .map(|e| e["release_to_drawn_ms"].as_f64().unwrap())
        .collect();
    assert_eq!(drawn.len(), 5);
    drawn.sort_by(f64::total_cmp);
    println!(
        "measured 3-D city demo: release to drawn median {:.0} ms, max {:.0} ms over 5 drags",
        drawn[2], drawn[4]
    );
    let stats = page_stats(&mut page);
    let (_, toml) = server.get("/api/download/scenario.toml");
    let cli: Value = serde_json::from_str(&cli_plan(dir.path(), &toml)).unwrap();
    assert_page_matches(&stats, &cli);
    assert_eq!(stats["seq"], seq.to_string());

    // A preset loaded through the API: the page shows it, `city` in the selector.
    let (status, _) = server.post_json("/api/scenario", &json!({"preset": "city"}));
    assert_eq!(status, 200);
    page.wait_for(
        "document.getElementById('preset').value === 'city' && document.getElementById('bs').disabled",
        Duration::from_secs(60),
    );
}
