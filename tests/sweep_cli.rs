//! Integration tests of `trackplan sweep` and `trackplan merge` through the real binary: the same
//! bytes on any thread count, resuming, sharding and merging.

mod common;

use std::collections::BTreeSet;
use std::path::Path;

use common::*;

const RUNS_HEADER: &str = "bs,run,seed,delta,status,hops,length_m,delay_s,delivery_ratio,shortest_length_m,lower_bound_hops,solve_ms";

/// The files a finished sweep leaves, all compared byte for byte.
const OUTPUTS: [&str; 6] = [
    "runs.csv",
    "summary.csv",
    "fig5.png",
    "fig5.svg",
    "fig6.png",
    "fig6.svg",
];

/// A small sweep: 2 station counts x 2 deltas x 3 runs = 12 instances.
fn sweep_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "sweep",
        "--preset",
        "demo",
        "--bs",
        "5,15",
        "--delta",
        "0.5,0.9",
        "--runs",
        "3",
        "--seed",
        "4",
        "--no-timing",
        "--out",
        out,
    ];
    args.extend_from_slice(extra);
    args
}

const INSTANCES: usize = 12;

/// The head of a journal of the sweep in `dir`: the fingerprint of its `sweep.json`, then the
/// column names.
fn journal_head(dir: &Path) -> String {
    trackplan::sweep::journal_header(trackplan::sweep::fingerprint(&read_text(
        &dir.join("sweep.json"),
    )))
}

fn assert_same_outputs(a: &Path, b: &Path) {
    for name in OUTPUTS {
        let (x, y) = (read(&a.join(name)), read(&b.join(name)));
        assert!(
            x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// Checks runs.csv: the header, one row per instance, every field well formed; returns the rows'
/// fields.
fn check_runs_csv(path: &Path, counts: &[usize], deltas: &[&str], runs: usize) -> Vec<Vec<String>> {
    let text = read_text(path);
    assert!(text.ends_with('\n'));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(RUNS_HEADER), "runs.csv header");
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(
        rows.len(),
        counts.len() * deltas.len() * runs,
        "one row per instance"
    );
    let mut keys = BTreeSet::new();
    for r in &rows {
        assert_eq!(r.len(), 12, "{r:?}");
        let bs: usize = r[0].parse().unwrap();
        let run: usize = r[1].parse().unwrap();
        assert!(counts.contains(&bs) && run < runs, "{r:?}");
        assert!(deltas.contains(&r[3].as_str()), "{r:?}");
        assert!(keys.insert((bs, run, r[3].clone())), "duplicate row {r:?}");
        let _seed: u64 = r[2].parse().unwrap();
        match r[4].as_str() {
            "optimal" => {
                let hops: usize = r[5].parse().unwrap();
                let length: f64 = r[6].parse().unwrap();
                let ratio: f64 = r[8].parse().unwrap();
                let delta: f64 = r[3].parse().unwrap();
                assert!(
                    (length - hops as f64 * 5.0 * 3f64.sqrt()).abs() < 0.01,
                    "{r:?}"
                );
                assert!(ratio >= delta - 1e-6, "{r:?}");
                let shortest: f64 = r[9].parse().unwrap();
                assert!(length >= shortest - 1e-3, "{r:?}");
                let lb: usize = r[10].parse().unwrap();
                assert!(lb <= hops, "{r:?}");
            }
            "infeasible" => assert!(r[5].is_empty() && r[6].is_empty(), "{r:?}"),
            other => panic!("status {other} in {r:?}: the default budget proves these"),
        }
        assert!(r[11].is_empty(), "--no-timing leaves solve_ms empty: {r:?}");
    }
    // One layout seed per (bs, run), shared by its deltas.
    for r in &rows {
        for s in &rows {
            if r[0] == s[0] && r[1] == s[1] {
                assert_eq!(r[2], s[2], "rows of one layout have different seeds");
            }
        }
    }
    rows
}

#[test]
fn sweep_gives_the_same_bytes_on_one_and_two_threads() {
    let dir = tempdir();
    let d = dir.path();
    let (_, err) = ok_in(d, &sweep_args("J1", &["--jobs", "1"]));
    assert!(err.contains(&format!("{INSTANCES} instances")), "{err}");
    // Not a terminal: no progress bar.
    assert!(
        !err.contains("ETA") && !err.contains('\r'),
        "a progress bar on a pipe: {err:?}"
    );
    ok_in(d, &sweep_args("J2", &["--jobs", "2"]));
    for name in OUTPUTS {
        assert!(d.join("J1").join(name).exists(), "{name} missing");
    }
    assert!(
        !d.join("J1/journal.csv").exists(),
        "the journal is removed at the end"
    );
    assert_same_outputs(&d.join("J1"), &d.join("J2"));
    let rows = check_runs_csv(&d.join("J1/runs.csv"), &[5, 15], &["0.5", "0.9"], 3);
    assert_eq!(png_size(&read(&d.join("J1/fig5.png"))).0, 900);
    assert_eq!(png_size(&read(&d.join("J1/fig6.png"))).0, 900);
    assert!(read_text(&d.join("J1/fig5.svg")).contains("<svg"));

    // summary.csv: one row per (bs, delta) with the run count.
    let summary = read_text(&d.join("J1/summary.csv"));
    let mut lines = summary.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..3], &["bs", "delta", "runs"]);
    let srows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(srows.len(), 4);
    for s in &srows {
        assert_eq!(s.len(), header.len());
        assert_eq!(s[2], "3", "{s:?}");
        let get = |name: &str| -> f64 {
            let k = header
                .iter()
                .position(|h| *h == name)
                .unwrap_or_else(|| panic!("summary.csv lacks {name}"));
            s[k].parse()
                .unwrap_or_else(|_| panic!("{name} = {:?} in {s:?}", s[k]))
        };
        // Recomputed from runs.csv: the feasible runs of this (bs, delta).
        let feasible: Vec<&Vec<String>> = rows
            .iter()
            .filter(|r| r[0] == s[0] && r[3] == s[1] && r[4] == "optimal")
            .collect();
        assert!(
            (get("feasible_share") - feasible.len() as f64 / 3.0).abs() < 1e-3,
            "{s:?}"
        );
        if feasible.is_empty() {
            continue;
        }
        let mut lengths: Vec<f64> = feasible.iter().map(|r| r[6].parse().unwrap()).collect();
        lengths.sort_by(f64::total_cmp);
        let n = lengths.len();
        let mean = lengths.iter().sum::<f64>() / n as f64;
        let median = if n % 2 == 1 {
            lengths[n / 2]
        } else {
            (lengths[n / 2 - 1] + lengths[n / 2]) / 2.0
        };
        let ratio = feasible
            .iter()
            .map(|r| r[6].parse::<f64>().unwrap() / r[9].parse::<f64>().unwrap())
            .sum::<f64>()
            / n as f64;
        assert!(
            (get("mean_length_m") - mean).abs() < 2e-3,
            "mean of {lengths:?}: {s:?}"
        );
        assert!(
            (get("median_length_m") - median).abs() < 2e-3,
            "median of {lengths:?}: {s:?}"
        );
        assert!(
            (get("mean_ratio_to_shortest") - ratio).abs() < 2e-4,
            "{s:?}"
        );
        // The interval of a path length holds the mean and no impossible length.
        let (lo, hi) = (get("ci95_low_m"), get("ci95_high_m"));
        assert!(lo <= mean + 2e-3 && mean <= hi + 2e-3, "{s:?}");
        assert!(
            lo >= lengths[0] - 2e-3 && hi <= lengths[n - 1] + 2e-3,
            "interval beyond the data: {s:?}"
        );
    }

    // A row of the sweep is the plan of its layout: `plan --preset demo --bs B --seed SEED`.
    let r = rows
        .iter()
        .find(|r| r[4] == "optimal" && r[3] == "0.9")
        .unwrap();
    ok_in(
        d,
        &[
            "plan", "--preset", "demo", "--bs", &r[0], "--seed", &r[2], "--delta", "0.9", "--out",
            "p.json",
        ],
    );
    let v = read_json(&d.join("p.json"));
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["hops"].as_u64().unwrap().to_string(), r[5]);
    assert_eq!(format!("{:.3}", v["length_m"].as_f64().unwrap()), r[6]);
    assert_eq!(
        format!("{:.6}", v["delivery_ratio"].as_f64().unwrap()),
        r[8]
    );
}

#[test]
fn interrupted_sweep_resumes_to_the_same_files() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("full", &["--jobs", "2"]));
    let full = read_text(&d.join("full/runs.csv"));
    let body: Vec<&str> = full.lines().skip(1).collect();

    // A sweep interrupted after 5 rows, the 6th half written (no newline).
    ok_in(d, &sweep_args("cut", &["--jobs", "2"]));
    std::fs::remove_file(d.join("cut/runs.csv")).unwrap();
    let head = journal_head(&d.join("cut"));
    let mut journal = head.clone();
    for line in &body[..5] {
        journal.push_str(line);
        journal.push('\n');
    }
    journal.push_str(&body[5][..body[5].len() / 2]);
    std::fs::write(d.join("cut/journal.csv"), &journal).unwrap();
    let (_, err) = ok_in(d, &sweep_args("cut", &["--jobs", "2"]));
    assert!(
        err.contains("resuming") && err.contains(&format!("5 of {INSTANCES}")),
        "{err}"
    );
    assert_eq!(read_text(&d.join("cut/runs.csv")), full);
    assert_same_outputs(&d.join("full"), &d.join("cut"));
    assert!(!d.join("cut/journal.csv").exists());

    // Interrupted just before the end: all rows but the last come from the journal.
    std::fs::remove_file(d.join("cut/runs.csv")).unwrap();
    let last = body[body.len() - 1];
    let mut journal = head.clone();
    for line in &body[..body.len() - 1] {
        journal.push_str(line);
        journal.push('\n');
    }
    journal.push_str(&last[..last.len() - 3]);
    std::fs::write(d.join("cut/journal.csv"), &journal).unwrap();
    let (_, err) = ok_in(d, &sweep_args("cut", &["--jobs", "1"]));
    assert!(
        err.contains(&format!("{} of {INSTANCES}", INSTANCES - 1)),
        "{err}"
    );
    assert_eq!(read_text(&d.join("cut/runs.csv")), full);
    assert_same_outputs(&d.join("full"), &d.join("cut"));

    // Done instances are not computed again: a journal row with a marker (a solve time, which a
    // --no-timing sweep never writes) survives into runs.csv.
    std::fs::remove_file(d.join("cut/runs.csv")).unwrap();
    let marked = format!("{head}{}7.000\n", body[0]);
    std::fs::write(d.join("cut/journal.csv"), &marked).unwrap();
    ok_in(d, &sweep_args("cut", &["--jobs", "1"]));
    let resumed = read_text(&d.join("cut/runs.csv"));
    assert!(
        resumed.lines().any(|l| l == format!("{}7.000", body[0])),
        "the journal's row was recomputed:\n{resumed}"
    );
    assert_eq!(resumed.lines().count(), INSTANCES + 1);

    // A finished sweep run again computes nothing and changes nothing.
    ok_in(d, &sweep_args("full", &["--jobs", "2"]));
    assert_eq!(read_text(&d.join("full/runs.csv")), full);

    // The same folder with another sweep is refused, and the folder is left as it was.
    let mut other = sweep_args("full", &[]);
    let k = other.iter().position(|a| *a == "--runs").unwrap();
    other[k + 1] = "4";
    bad_in(d, &other, &["sweep.json"]);
    let mut other = sweep_args("full", &[]);
    let k = other.iter().position(|a| *a == "--delta").unwrap();
    other[k + 1] = "0.5";
    bad_in(d, &other, &["sweep.json"]);
    assert_eq!(read_text(&d.join("full/runs.csv")), full);
    assert!(!d.join("full/journal.csv").exists());
}

#[test]
fn shards_merge_into_the_single_run_files() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("single", &["--jobs", "2"]));
    let (_, err0) = ok_in(d, &sweep_args("A", &["--shard", "0/2", "--jobs", "1"]));
    ok_in(d, &sweep_args("B", &["--shard", "1/2", "--jobs", "1"]));
    assert!(
        !err0.contains(&format!("{INSTANCES} instances")),
        "a shard runs a share: {err0}"
    );
    let a_rows = read_text(&d.join("A/runs.csv")).lines().count() - 1;
    let b_rows = read_text(&d.join("B/runs.csv")).lines().count() - 1;
    assert_eq!(a_rows + b_rows, INSTANCES, "the shards split the instances");
    assert!(a_rows > 0 && b_rows > 0, "each shard does some work");
    let (_, err) = ok_in(d, &["merge", "A", "B", "--out", "M"]);
    assert!(!err.contains("incomplete"), "{err}");
    for name in ["runs.csv", "summary.csv"] {
        assert_eq!(
            read_text(&d.join("M").join(name)),
            read_text(&d.join("single").join(name)),
            "merged {name}"
        );
    }
    assert_same_outputs(&d.join("M"), &d.join("single"));
    // Order of the shards does not matter.
    ok_in(d, &["merge", "B", "A", "--out", "M2"]);
    assert_same_outputs(&d.join("M2"), &d.join("single"));

    // One shard alone is refused, naming the missing one; with --allow-incomplete it merges, and
    // the files say what is missing.
    bad_in(d, &["merge", "A", "--out", "MA"], &["missing shard 1/2"]);
    assert!(!d.join("MA/runs.csv").exists());
    let (_, err) = ok_in(d, &["merge", "A", "--out", "MA", "--allow-incomplete"]);
    assert!(err.contains("incomplete"), "{err}");

    // Bad shards.
    for bad in ["2/2", "3/2", "0/0", "1", "a/b", "-1/2"] {
        // `--shard=V`, so that `-1/2` is read as a value, not a flag.
        let flag = format!("--shard={bad}");
        let mut args = sweep_args("S", &[]);
        args.push(&flag);
        bad_in(d, &args, &["--shard"]);
    }
    assert!(!d.join("S/runs.csv").exists());
    // A shard of another sweep does not merge.
    let mut other = sweep_args("C", &["--shard", "1/2"]);
    let k = other.iter().position(|a| *a == "--seed").unwrap();
    other[k + 1] = "5";
    ok_in(d, &other);
    bad_in(d, &["merge", "A", "C", "--out", "MC"], &["C"]);
    assert!(!d.join("MC/runs.csv").exists());
    // A folder that is not a sweep.
    std::fs::create_dir(d.join("empty")).unwrap();
    bad_in(d, &["merge", "A", "empty", "--out", "ME"], &["empty"]);
}

#[test]
fn bad_sweep_arguments_exit_2() {
    let dir = tempdir();
    let d = dir.path();
    let cases: &[(&[&str], &str)] = &[
        (&["--delta", "0.5,1.5"], "--delta"),
        (&["--delta", "0,0.5"], "--delta"),
        (&["--bs", "0,5"], "--bs"),
        (&["--bs", "five"], "--bs"),
        (&["--runs", "0"], "--runs"),
        (&["--jobs", "0"], "--jobs"),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["sweep", "--preset", "demo", "--out", "X"];
        args.extend_from_slice(extra);
        bad_in(d, &args, &[needle]);
    }
    std::fs::write(
        d.join("bad.toml"),
        "[area]\nau_radius_m = -1.0\n[stations]\nrandom = { count = 3 }\n",
    )
    .unwrap();
    bad_in(
        d,
        &[
            "sweep", "bad.toml", "--bs", "5", "--delta", "0.5", "--runs", "1", "--out", "Y",
        ],
        &["area.au_radius_m"],
    );
    assert!(!d.join("X/runs.csv").exists() && !d.join("Y/runs.csv").exists());
}

#[test]
fn absurd_sweep_sizes_are_refused_at_once() {
    let dir = tempdir();
    let d = dir.path();
    let base = [
        "sweep", "--preset", "demo", "--bs", "5", "--delta", "0.5", "--out", "H",
    ];
    for (extra, needle) in [
        (["--runs", "18446744073709551615"], "--runs"),
        (["--runs", "1000000000000"], "--runs"),
        (["--jobs", "100000"], "--jobs"),
    ] {
        let mut args = base.to_vec();
        args.extend_from_slice(&extra);
        bad_in(d, &args, &[needle]);
    }
    // Many station counts times many runs: too many instances.
    bad_in(
        d,
        &[
            "sweep",
            "--preset",
            "demo",
            "--bs",
            "1..1000:1",
            "--delta",
            "0.1..0.9:0.1",
            "--runs",
            "100000",
            "--out",
            "H",
        ],
        &["instances"],
    );
    assert!(!d.join("H/runs.csv").exists());
}

#[test]
fn a_sweep_over_a_scenario_file_equals_the_sweep_over_its_preset() {
    let dir = tempdir();
    let d = dir.path();
    let (text, _) = ok_in(d, &["scenario", "--preset", "demo"]);
    std::fs::write(d.join("demo.toml"), text).unwrap();
    let tail = [
        "--bs",
        "5,15",
        "--delta",
        "0.5,0.9",
        "--runs",
        "2",
        "--no-timing",
    ];
    let mut a = vec!["sweep", "demo.toml"];
    a.extend_from_slice(&tail);
    a.extend_from_slice(&["--out", "F"]);
    ok_in(d, &a);
    let mut b = vec!["sweep", "--preset", "demo"];
    b.extend_from_slice(&tail);
    b.extend_from_slice(&["--out", "P"]);
    ok_in(d, &b);
    // The file's stations are replaced by the random layouts; everything else is the preset's.
    assert_same_outputs(&d.join("F"), &d.join("P"));
    check_runs_csv(&d.join("F/runs.csv"), &[5, 15], &["0.5", "0.9"], 2);
}

#[test]
fn merge_refuses_to_write_into_a_shard() {
    let dir = tempdir();
    let args = |runs: &str, shard: &str, out: &str| -> Vec<String> {
        [
            "sweep",
            "--preset",
            "demo",
            "--bs",
            "5",
            "--delta",
            "0.5",
            "--runs",
            runs,
            "--no-timing",
            "--shard",
            shard,
            "--out",
            out,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    };
    for (shard, out) in [("0/2", "A"), ("1/2", "B")] {
        let a = args("2", shard, out);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        ok_in(dir.path(), &a);
    }
    let before = read(&dir.path().join("A").join("runs.csv"));
    bad_in(dir.path(), &["merge", "A", "B", "--out", "A"], &["shard"]);
    assert_eq!(read(&dir.path().join("A").join("runs.csv")), before);
    let a = args("3", "0/2", "A");
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    bad_in(dir.path(), &a, &["--runs"]);
}
