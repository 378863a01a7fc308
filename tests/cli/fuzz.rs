//! A bounded mutation fuzzer on stable Rust for the text inputs: the scenario TOML, the instance
//! JSON and the station files (OpenCelliD CSV, plain CSV, GeoJSON, and each through gzip, which
//! must read as its text).
//!
//! Each seed of `tests/fuzz/corpus/<target>/` is mutated (byte flips, insertions of tokens that
//! have broken parsers before, deletions, duplications, truncations, line swaps, splices with
//! another seed) by a fixed-seed generator, so a run is reproducible. Every input goes through
//! the library exactly as the binary takes it (parse, validate, then the work on it when the input
//! is small enough), under `catch_unwind`: a panic fails the test and prints the input. A sample
//! also runs through the binary, which must exit 0 or 2, never panic, and leave no file behind
//! when it refuses.
//!
//! The test runs [`DEFAULT_CASES`] inputs per target; a longer run:
//!
//! ```text
//! TRACKPLAN_FUZZ_CASES=20000 TRACKPLAN_FUZZ_SEED=7 cargo test --release --test cli fuzz:: -- --nocapture
//! ```

use crate::common;

use std::panic::{catch_unwind, AssertUnwindSafe};

use common::*;
use trackplan::pipeline::{self, Prepared};
use trackplan::planner::Budget;
use trackplan::scenario::{self, RawScenario};
use trackplan::stations::{apply_station_file, StationFileOptions};

/// Inputs per target of the short run in `cargo test`.
const DEFAULT_CASES: usize = 400;
/// Inputs of each target also run through the binary.
const BINARY_CASES: usize = 12;
/// Largest grid (AUs times stations) whose loss map a fuzzed scenario computes.
const MAX_WORK: u64 = 2_000_000;

/// xorshift64*: a small deterministic generator (no dependency, same stream everywhere).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Tokens that have broken parsers and validators before.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "-0.0",
    "1e308",
    "1e-300",
    "1e-9",
    "18446744073709551616",
    "[",
    "]",
    "{",
    "}",
    "\"",
    "'",
    "=",
    ",",
    ":",
    "\n",
    "\r\n",
    "\u{feff}",
    "\u{1b}",
    "\\u0000",
    "[[stations.list]]",
    "[area]",
    "[geo]",
    "[mission]",
    "area = [1.0, 2.0, 3.0]",
    "origin_m = [1.0, 2.0, 3.0]",
    "random = { count = 1000000 }",
    "x_m = nan",
    "delta = 0",
    "{\"a\": 1}",
    "null",
    "true",
    "\"junk\"",
    "90",
    "-180.5",
    "9999999",
    "LTE,",
    "GSM,1,1,1,1,0,",
    "{\"type\":\"Point\",\"coordinates\":[1e300,45]}",
    "\"nodes\": []",
    "\"moves\": [{}]",
];

fn mutate(rng: &mut Rng, seed: &[u8], other: &[u8]) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(2) {
        let len = v.len();
        let at = rng.below(len + 1);
        match rng.below(8) {
            0 if len > 0 => {
                let k = rng.below(len);
                v[k] ^= 1 << rng.below(8);
            }
            1 => v.insert(at, rng.next() as u8),
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                v.splice(at..at, t.iter().copied());
            }
            3 if len > 0 => {
                let end = (at + 1 + rng.below(64)).min(len);
                v.drain(at.min(end)..end);
            }
            4 if len > 0 => {
                let start = rng.below(len);
                let end = (start + 1 + rng.below(256)).min(len);
                let piece: Vec<u8> = v[start..end].to_vec();
                v.splice(at..at, piece);
            }
            5 => v.truncate(at),
            6 => {
                let text = String::from_utf8_lossy(&v).into_owned();
                let mut lines: Vec<&str> = text.lines().collect();
                if lines.len() > 1 {
                    let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
                    lines.swap(a, b);
                }
                v = lines.join("\n").into_bytes();
            }
            _ if !other.is_empty() => {
                let cut = rng.below(other.len());
                v.truncate(at);
                v.extend_from_slice(&other[cut..]);
            }
            _ => {}
        }
    }
    v
}

fn corpus(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = repo_root().join("tests/fuzz/corpus").join(target);
    let mut seeds: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                read(&p),
            )
        })
        .collect();
    seeds.sort();
    assert!(!seeds.is_empty(), "no seeds in {}", dir.display());
    seeds
}

fn cases() -> usize {
    std::env::var("TRACKPLAN_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

fn base_seed() -> u64 {
    std::env::var("TRACKPLAN_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1)
}

/// Text as the binary reads it: UTF-8 without NUL, the byte-order mark dropped.
fn as_text(bytes: &[u8]) -> Option<String> {
    if bytes.contains(&0) {
        return None;
    }
    let t = String::from_utf8(bytes.to_vec()).ok()?;
    Some(t.strip_prefix('\u{feff}').unwrap_or(&t).to_string())
}

/// What one run of a target found.
#[derive(Default, Debug)]
struct Tally {
    inputs: usize,
    accepted: usize,
    panics: Vec<String>,
}

/// Runs `work` on every mutated input of `target` and fails on any panic.
fn fuzz(target: &str, salt: u64, work: impl Fn(&str, &str) -> bool) -> Tally {
    let seeds = corpus(target);
    let mut rng = Rng(base_seed().wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt | 1);
    let mut tally = Tally::default();
    let n = cases();
    for k in 0..n {
        let (name, seed) = &seeds[k % seeds.len()];
        let other = &seeds[rng.below(seeds.len())].1;
        // The seeds themselves first, then mutants.
        let bytes = if k < seeds.len() {
            seed.clone()
        } else {
            mutate(&mut rng, seed, other)
        };
        tally.inputs += 1;
        let Some(text) = as_text(&bytes) else {
            continue;
        };
        match catch_unwind(AssertUnwindSafe(|| work(name, &text))) {
            Ok(true) => tally.accepted += 1,
            Ok(false) => {}
            Err(_) => tally.panics.push(text),
        }
    }
    eprintln!(
        "fuzz {target}: {} inputs, {} accepted, {} panics",
        tally.inputs,
        tally.accepted,
        tally.panics.len()
    );
    assert!(
        tally.panics.is_empty(),
        "{target}: {} inputs panicked; the first:\n{}",
        tally.panics.len(),
        tally.panics[0]
    );
    tally
}

fn au_count(sc: &scenario::Scenario) -> u64 {
    let a = sc.area();
    ((a.width_m / (1.5 * a.au_radius_m) + 1.0) * (a.height_m / (1.732 * a.au_radius_m) + 1.0))
        as u64
}

/// Parses and validates a scenario; when small, computes its loss map, instance and plan, and
/// checks that the printed scenario reads back to the same one.
fn scenario_target(_name: &str, text: &str) -> bool {
    let Ok(raw) = RawScenario::from_toml(text) else {
        return false;
    };
    let Ok(sc) = raw.validate() else { return false };
    // The printed scenario reads back to the same scenario. (An `amc` table written out equal to
    // the built-in one is printed once with a note, so the text is compared from the second print.)
    let printed = scenario::to_toml(&sc);
    let back = scenario::Scenario::from_toml(&printed)
        .unwrap_or_else(|e| panic!("the printed scenario does not read back: {e}"));
    assert!(
        back.stations() == sc.stations()
            && back.uav() == sc.uav()
            && back.mission() == sc.mission()
            && back.radio().amc == sc.radio().amc,
        "the printed scenario reads back to another scenario"
    );
    let again = scenario::to_toml(&back);
    let back2 = scenario::Scenario::from_toml(&again).expect("the second print reads back");
    assert!(scenario::to_toml(&back2) == again, "printing is not stable");
    if au_count(&sc) * sc.stations().len() as u64 <= MAX_WORK {
        let p = Prepared::new(sc);
        let budget = Budget {
            time_ms: Some(200),
            max_labels: Some(50_000),
            ..Budget::default()
        };
        let _ = p.plan(&pipeline::PlanRequest::new().with_budget(budget));
    }
    true
}

fn instance_target(_name: &str, text: &str) -> bool {
    let Ok(instance) = trackplan::instance_file::parse(text) else {
        return false;
    };
    let budget = Budget {
        time_ms: Some(200),
        max_labels: Some(50_000),
        ..Budget::default()
    };
    if instance.nodes.len() > 100_000 {
        return false;
    }
    pipeline::plan_instance(&instance, &budget).is_ok()
}

fn stations_target(name: &str, text: &str) -> bool {
    let extension = if name.ends_with(".geojson") {
        "geojson"
    } else {
        "csv"
    };
    let mut raw = RawScenario::from_toml(
        "[area]\nwidth_m = 2000.0\nheight_m = 2000.0\n[geo]\norigin_lat_deg = 45.0\norigin_lon_deg = 10.0\n[stations]\nrandom = { count = 1 }\n",
    )
    .unwrap();
    let mut ok = false;
    for skip in [false, true] {
        let options = StationFileOptions {
            format: None,
            radios: Vec::new(),
            merge_m: 50.0,
            skip_bad_rows: skip,
        };
        if apply_station_file(&mut raw, text.as_bytes(), extension, &options, Some("fuzz")).is_ok()
        {
            ok |= raw.clone().validate().is_ok();
        }
    }
    ok
}

#[test]
fn fuzzed_scenarios_never_panic() {
    let t = fuzz("scenario", 1, scenario_target);
    assert!(
        t.accepted > 0,
        "no input was accepted: the mutations are too strong"
    );
}

#[test]
fn fuzzed_instances_never_panic() {
    let t = fuzz("instance", 2, instance_target);
    assert!(t.accepted > 0);
}

#[test]
fn fuzzed_station_files_never_panic() {
    let t = fuzz("stations", 3, stations_target);
    assert!(t.accepted > 0);
}

/// A sample of mutants through the binary: exit 0 or 2, never a panic (checked by `run_in`), and
/// no file left behind by a refusal.
#[test]
fn fuzzed_inputs_through_the_binary_exit_0_or_2() {
    let mut rng = Rng(base_seed() ^ 0xF00D);
    for (target, ext) in [
        ("scenario", "toml"),
        ("instance", "json"),
        ("stations", "csv"),
    ] {
        let seeds = corpus(target);
        for k in 0..BINARY_CASES {
            let dir = tempdir();
            let d = dir.path();
            let (name, seed) = &seeds[k % seeds.len()];
            let other = &seeds[rng.below(seeds.len())].1;
            let ext = if name.ends_with(".geojson") {
                "geojson"
            } else {
                ext
            };
            let input = format!("in.{ext}");
            std::fs::write(d.join(&input), mutate(&mut rng, seed, other)).unwrap();
            let args: Vec<&str> = match target {
                "scenario" => vec![
                    "plan",
                    &input,
                    "--out",
                    "p.json",
                    "--budget-labels",
                    "50000",
                ],
                "instance" => vec![
                    "plan",
                    "--instance",
                    &input,
                    "--out",
                    "p.json",
                    "--budget-labels",
                    "50000",
                ],
                _ => vec![
                    "scenario",
                    "--bs-file",
                    &input,
                    "--origin",
                    "45,10",
                    "--size",
                    "2000x2000",
                    "--out",
                    "s.toml",
                ],
            };
            let (code, _, err) = run_in(d, &args);
            assert!(
                code == 0 || code == 2,
                "{target} {args:?}: exit {code}\n{err}"
            );
            if code == 2 {
                assert_eq!(
                    list_dir(d),
                    std::slice::from_ref(&input),
                    "{args:?}: a refusal left a file"
                );
            }
        }
    }
}

/// The gzip reader: every station seed, and a sample of its mutants, read through gzip gives
/// exactly what its plain text gives (the same stations, or the same refusal).
#[test]
fn gzipped_station_files_read_as_their_text() {
    use std::io::Write;
    let gzip = |bytes: &[u8]| {
        let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        enc.write_all(bytes).unwrap();
        enc.finish().unwrap()
    };
    let read = |name: &str, bytes: &[u8]| {
        let extension = if name.ends_with(".geojson") {
            "geojson"
        } else {
            "csv"
        };
        let mut raw = RawScenario::from_toml(
            "[area]\nwidth_m = 2000.0\nheight_m = 2000.0\n[geo]\norigin_lat_deg = 45.0\norigin_lon_deg = 10.0\n[stations]\nrandom = { count = 1 }\n",
        )
        .unwrap();
        let options = StationFileOptions {
            format: None,
            radios: Vec::new(),
            merge_m: 50.0,
            skip_bad_rows: true,
        };
        let r = apply_station_file(&mut raw, bytes, extension, &options, Some("fuzz"))
            .map_err(|e| e.to_string());
        (r, format!("{:?}", raw.stations))
    };
    let seeds = corpus("stations");
    let mut rng = Rng(base_seed() ^ 0x6A11);
    for k in 0..(4 * seeds.len()) {
        let (name, seed) = &seeds[k % seeds.len()];
        let input = if k < seeds.len() {
            seed.clone()
        } else {
            let other = rng.below(seeds.len());
            mutate(&mut rng, seed, &seeds[other].1)
        };
        assert_eq!(
            read(name, &gzip(&input)),
            read(name, &input),
            "{name}: {:?}",
            String::from_utf8_lossy(&input)
        );
    }
}
