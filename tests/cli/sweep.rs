//! Integration tests of `trackplan sweep` and `trackplan merge` through the real binary: the same
//! bytes on any thread count, resuming, sharding and merging.

use crate::common;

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

/// Runs `trackplan ARGS` in `dir` with the job-array variables `env` and no other `SLURM_*`
/// variable; returns (exit code, stderr).
fn run_slurm_env(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut cmd = std::process::Command::new(BIN);
    cmd.args(args).current_dir(dir);
    for (k, _) in std::env::vars() {
        if k.starts_with("SLURM_") {
            cmd.env_remove(k);
        }
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().expect("cannot run trackplan");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (out.status.code().expect("killed by a signal"), err)
}

/// A journal of the sweep in `dir` holding `lines`, each followed by a newline.
fn write_journal(dir: &Path, lines: &[String]) {
    let mut text = journal_head(dir);
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    std::fs::write(dir.join("journal.csv"), text).unwrap();
}

/// `line` with field `k` (0-based) replaced by `value`.
fn with_field(line: &str, k: usize, value: &str) -> String {
    let mut f: Vec<&str> = line.split(',').collect();
    f[k] = value;
    f.join(",")
}

#[test]
fn a_resume_takes_in_no_row_that_lies() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("full", &["--jobs", "2"]));
    let full = read_text(&d.join("full/runs.csv"));
    let body: Vec<String> = full.lines().skip(1).map(str::to_string).collect();
    let optimal = body
        .iter()
        .find(|l| l.split(',').nth(4) == Some("optimal"))
        .unwrap()
        .clone();
    let hops: usize = optimal.split(',').nth(5).unwrap().parse().unwrap();
    let cut = d.join("cut");
    ok_in(d, &sweep_args("cut", &["--jobs", "2"]));
    std::fs::remove_file(cut.join("runs.csv")).unwrap();

    // Each lie, alone in the journal: refused with exit 2, naming the journal, its line and the
    // field; the folder keeps its journal and gets no runs.csv.
    let lies: Vec<(String, &str)> = vec![
        (with_field(&optimal, 3, "0.15"), "delta 0.15"),
        (with_field(&optimal, 0, "7"), "bs 7"),
        (with_field(&optimal, 1, "3"), "run 3"),
        (with_field(&optimal, 2, "12345"), "seed 12345"),
        (
            with_field(&optimal, 4, "infeasible"),
            "infeasible with a path",
        ),
        (
            with_field(
                &with_field(&optimal, 5, &(hops + 1).to_string()),
                10,
                &(hops + 1).to_string(),
            ),
            "is not hops",
        ),
        (with_field(&optimal, 8, "0.100000"), "delivery_ratio"),
        (with_field(&optimal, 8, "NaN"), "finite"),
        (with_field(&optimal, 7, "1.000"), "delay_s"),
        (with_field(&optimal, 10, "1"), "lower_bound_hops"),
        (with_field(&optimal, 6, ""), "all given or all empty"),
        (with_field(&optimal, 4, "great"), "status"),
        (format!("{optimal},"), "12 fields"),
    ];
    for (line, needle) in &lies {
        write_journal(&cut, &[body[0].clone(), line.clone()]);
        let before = read(&cut.join("journal.csv"));
        let err = bad_in(
            d,
            &sweep_args("cut", &[]),
            &["journal.csv", "line 4", needle],
        );
        assert!(!cut.join("runs.csv").exists(), "{err}");
        assert_eq!(
            read(&cut.join("journal.csv")),
            before,
            "the journal is left as it was"
        );
    }
    // One instance twice with different results.
    write_journal(
        &cut,
        &[optimal.clone(), with_field(&optimal, 8, "0.999999")],
    );
    bad_in(
        d,
        &sweep_args("cut", &[]),
        &["appears twice with different results"],
    );

    // A journal of another scenario (the paper's, same grid) is refused, whatever its rows.
    ok_in(
        d,
        &[
            "sweep",
            "--preset",
            "paper",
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
            "paper",
        ],
    );
    let paper_body: Vec<String> = read_text(&d.join("paper/runs.csv"))
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect();
    let mut foreign = journal_head(&d.join("paper"));
    foreign.push_str(&paper_body[0]);
    foreign.push('\n');
    std::fs::write(cut.join("journal.csv"), &foreign).unwrap();
    bad_in(
        d,
        &sweep_args("cut", &[]),
        &["journal.csv", "another sweep"],
    );
    // A journal with no head (as written by hand or by an older version) is refused.
    std::fs::write(cut.join("journal.csv"), format!("{}\n", body[0])).unwrap();
    bad_in(d, &sweep_args("cut", &[]), &["journal.csv", "line 1"]);
    // Binary, a folder.
    std::fs::write(cut.join("journal.csv"), b"\x00\xff\xfe\x89PNG\n").unwrap();
    bad_in(d, &sweep_args("cut", &[]), &["journal.csv", "not text"]);
    std::fs::remove_file(cut.join("journal.csv")).unwrap();
    std::fs::create_dir(cut.join("journal.csv")).unwrap();
    bad_in(d, &sweep_args("cut", &[]), &["journal.csv", "folder"]);
    std::fs::remove_dir(cut.join("journal.csv")).unwrap();

    // A lie in runs.csv is refused too.
    let mut lying = full.clone();
    lying.push_str(&with_field(&optimal, 3, "0.15"));
    lying.push('\n');
    std::fs::write(cut.join("runs.csv"), &lying).unwrap();
    bad_in(d, &sweep_args("cut", &[]), &["runs.csv", "delta 0.15"]);
    std::fs::remove_file(cut.join("runs.csv")).unwrap();

    // Without sweep.json, rows are not resumed (nothing says which sweep they are of).
    write_journal(&cut, &[body[0].clone()]);
    std::fs::remove_file(cut.join("sweep.json")).unwrap();
    bad_in(
        d,
        &sweep_args("cut", &[]),
        &["no sweep.json", "journal.csv"],
    );
    assert!(!cut.join("sweep.json").exists() && !cut.join("runs.csv").exists());
    std::fs::remove_file(cut.join("journal.csv")).unwrap();
    std::fs::copy(d.join("full/runs.csv"), cut.join("runs.csv")).unwrap();
    bad_in(d, &sweep_args("cut", &[]), &["no sweep.json", "runs.csv"]);
    std::fs::remove_file(cut.join("runs.csv")).unwrap();

    // The honest journal still resumes to the single run's files.
    ok_in(d, &sweep_args("cut", &[]));
    std::fs::remove_file(cut.join("runs.csv")).unwrap();
    write_journal(&cut, &body[..7]);
    let (_, err) = ok_in(d, &sweep_args("cut", &[]));
    assert!(err.contains(&format!("7 of {INSTANCES}")), "{err}");
    assert_same_outputs(&d.join("full"), &cut);
}

#[test]
fn a_shard_resumes_only_its_own_rows() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("A", &["--shard", "0/2"]));
    ok_in(d, &sweep_args("B", &["--shard", "1/2"]));
    let b_rows: Vec<String> = read_text(&d.join("B/runs.csv"))
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect();
    std::fs::remove_file(d.join("A/runs.csv")).unwrap();
    write_journal(&d.join("A"), &b_rows[..1]);
    bad_in(
        d,
        &sweep_args("A", &["--shard", "0/2"]),
        &["journal.csv", "shard 1/2"],
    );
    // B's journal in A: its head names shard 1/2's settings.
    let mut text = journal_head(&d.join("B"));
    text.push_str(&b_rows[0]);
    text.push('\n');
    std::fs::write(d.join("A/journal.csv"), text).unwrap();
    bad_in(d, &sweep_args("A", &["--shard", "0/2"]), &["another sweep"]);
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_shards() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("single", &[]));
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out = format!("S{i}");
        ok_in(d, &sweep_args(&out, &["--shard", &shard]));
    }
    ok_in(d, &["merge", "S0", "S1", "S2", "--out", "M"]);
    assert_same_outputs(&d.join("M"), &d.join("single"));
    assert_eq!(
        read(&d.join("M/sweep.json")),
        read(&d.join("single/sweep.json"))
    );

    // Missing: names the shard; nothing written.
    bad_in(
        d,
        &["merge", "S0", "S2", "--out", "X1"],
        &["missing shard 1/3", "of 12 instances missing"],
    );
    // Duplicated: the same folder twice, or a copy of a shard.
    bad_in(
        d,
        &["merge", "S0", "S1", "S2", "S1", "--out", "X2"],
        &["duplicated shard", "S1"],
    );
    std::fs::create_dir(d.join("S1copy")).unwrap();
    for f in list_dir(&d.join("S1")) {
        std::fs::copy(d.join("S1").join(&f), d.join("S1copy").join(&f)).unwrap();
    }
    bad_in(
        d,
        &["merge", "S0", "S1", "S2", "S1copy", "--out", "X3"],
        &["duplicated shard", "S1 (shard 1/3)", "S1copy (shard 1/3)"],
    );
    bad_in(
        d,
        &["merge", "single", "S1", "--out", "X4"],
        &["duplicated shard", "whole sweep"],
    );
    // Foreign: another seed, another split.
    let mut other = sweep_args("F", &["--shard", "1/3"]);
    let k = other.iter().position(|a| *a == "--seed").unwrap();
    other[k + 1] = "9";
    ok_in(d, &other);
    bad_in(
        d,
        &["merge", "S0", "F", "S2", "--out", "X5"],
        &["foreign shard", "F (shard 1/3)", "--seed"],
    );
    ok_in(d, &sweep_args("H", &["--shard", "1/2"]));
    bad_in(
        d,
        &["merge", "S0", "H", "--out", "X6"],
        &["foreign shard", "H (shard 1/2)", "different splits"],
    );
    for x in ["X1", "X2", "X3", "X4", "X5", "X6"] {
        assert!(!d.join(x).exists(), "{x} written by a refused merge");
    }
    // --allow-incomplete does not let a foreign or duplicated shard in.
    bad_in(
        d,
        &[
            "merge",
            "S0",
            "F",
            "S2",
            "--out",
            "X7",
            "--allow-incomplete",
        ],
        &["foreign shard"],
    );
    bad_in(
        d,
        &[
            "merge",
            "S0",
            "S1",
            "S1copy",
            "--out",
            "X8",
            "--allow-incomplete",
        ],
        &["duplicated shard"],
    );

    // An unfinished shard (killed: a journal, no runs.csv).
    let s1_rows: Vec<String> = read_text(&d.join("S1/runs.csv"))
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect();
    std::fs::remove_file(d.join("S1/runs.csv")).unwrap();
    write_journal(&d.join("S1"), &s1_rows[..1]);
    bad_in(
        d,
        &["merge", "S0", "S1", "S2", "--out", "X9"],
        &["S1 (shard 1/3) has not finished: 1 of", "in its journal"],
    );
    let missing = s1_rows.len() - 1;
    let (_, err) = ok_in(
        d,
        &[
            "merge",
            "S0",
            "S1",
            "S2",
            "--out",
            "P",
            "--allow-incomplete",
        ],
    );
    assert!(
        err.contains(&format!("{missing} of {INSTANCES} instances missing")),
        "{err}"
    );
    let record = read_json(&d.join("P/sweep.json"));
    assert_eq!(record["missing_instances"], missing as u64);
    let summary = read_text(&d.join("P/summary.csv"));
    let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"missing_runs"));
    let missing_runs: usize = summary
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse::<usize>().unwrap())
        .sum();
    assert_eq!(missing_runs, missing, "{summary}");
    assert_eq!(
        read_text(&d.join("P/runs.csv")).lines().count() - 1,
        INSTANCES - missing
    );
    assert!(read_text(&d.join("P/fig5.svg")).contains("incomplete"));
    // Running the sweep in the incomplete merge computes what it lacks: the single run's files.
    let (_, err) = ok_in(d, &sweep_args("P", &[]));
    assert!(err.contains(&format!("{missing} computed now")), "{err}");
    assert_same_outputs(&d.join("P"), &d.join("single"));
    assert_eq!(
        read(&d.join("P/sweep.json")),
        read(&d.join("single/sweep.json"))
    );
    // A missing shard with --allow-incomplete.
    ok_in(
        d,
        &["merge", "S0", "S2", "--out", "Q", "--allow-incomplete"],
    );
    assert!(
        read_json(&d.join("Q/sweep.json"))["missing_instances"]
            .as_u64()
            .unwrap()
            > 0
    );
}

#[test]
fn shard_slurm_reads_the_job_array() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("B", &["--shard", "1/2"]));
    // Task 1 of an array 0-1, then task 4 of an array 3-4 (MIN 3): both shard 1/2.
    for (out, env) in [
        (
            "T1",
            vec![
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "1"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ],
        ),
        (
            "T2",
            vec![
                ("SLURM_ARRAY_TASK_ID", "4"),
                ("SLURM_ARRAY_TASK_MIN", "3"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ],
        ),
    ] {
        let (code, err) = run_slurm_env(d, &sweep_args(out, &["--shard", "slurm"]), &env);
        assert_eq!(code, 0, "{err}");
        assert!(err.contains("shard 1/2"), "{err}");
        assert_eq!(
            read(&d.join(out).join("runs.csv")),
            read(&d.join("B/runs.csv"))
        );
        assert_eq!(
            read(&d.join(out).join("sweep.json")),
            read(&d.join("B/sweep.json"))
        );
    }
    let cases: &[(&[(&str, &str)], &str)] = &[
        (&[], "SLURM_ARRAY_TASK_ID is not set"),
        (
            &[("SLURM_ARRAY_TASK_ID", "0")],
            "neither SLURM_ARRAY_TASK_MAX",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "x"),
                ("SLURM_ARRAY_TASK_COUNT", "2"),
            ],
            "not a whole number",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "2"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "3"),
            ],
            "a step or a list",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_ID", "5"),
                ("SLURM_ARRAY_TASK_MIN", "0"),
                ("SLURM_ARRAY_TASK_MAX", "3"),
            ],
            "outside the array",
        ),
    ];
    for (env, needle) in cases {
        let (code, err) = run_slurm_env(d, &sweep_args("U", &["--shard", "slurm"]), env);
        assert_eq!(code, 2, "{env:?}: {err}");
        assert!(
            err.contains(needle) && err.contains("--shard slurm"),
            "{env:?}: {err}"
        );
    }
    assert!(
        !d.join("U").exists(),
        "a refused --shard slurm created its folder"
    );
}

#[test]
fn slurm_script_runs_the_sweep_as_an_array_and_merges_it() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("single", &[]));
    let (_, err) = ok_in(
        d,
        &sweep_args(
            "cluster",
            &["--slurm-script", "sweep.sh", "--slurm-tasks", "3"],
        ),
    );
    assert!(err.contains("3 tasks"), "{err}");
    assert!(
        !d.join("cluster").exists(),
        "writing the script runs nothing"
    );
    let script = read_text(&d.join("sweep.sh"));
    let abs_out = d.canonicalize().unwrap().join("cluster");
    let abs_out = abs_out.to_str().unwrap();
    for needle in [
        "#!/bin/bash",
        "#SBATCH --array=0-2\n",
        "#SBATCH --cpus-per-task=1\n",
        "#SBATCH --time=00:10:00\n",
        "#SBATCH --mem=256M\n",
        "#SBATCH --requeue\n",
        &format!("#SBATCH --output={abs_out}/logs/shard-%a.log\n"),
        "--dependency=afterok:\"$array\"",
        "--kill-on-invalid-dep=yes",
        "--shard slurm",
        "SWEEP=(sweep --preset demo --bs 5,15 --delta 0.5,0.9 --runs 3 --seed 4 --no-timing)",
        "merge \"$OUT\"/shards/* --out \"$OUT\"",
        "12 instances in 6 layouts",
    ] {
        assert!(
            script.contains(needle),
            "the script lacks {needle:?}:\n{script}"
        );
    }
    let syntax = std::process::Command::new("bash")
        .args(["-n", "sweep.sh"])
        .current_dir(d)
        .status()
        .unwrap();
    assert!(syntax.success(), "bash -n sweep.sh failed");

    // The array's tasks, run here as Slurm would run them (its variables set), then the merge
    // command of the script: the single run's files.
    std::fs::create_dir_all(d.join("cluster/shards")).unwrap();
    for task in ["0", "1", "2"] {
        let mut cmd = std::process::Command::new("bash");
        cmd.arg("sweep.sh").current_dir(d);
        for (k, _) in std::env::vars() {
            if k.starts_with("SLURM_") {
                cmd.env_remove(k);
            }
        }
        let out = cmd
            .env("TRACKPLAN", BIN)
            .env("SLURM_ARRAY_TASK_ID", task)
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_MAX", "2")
            .env("SLURM_ARRAY_TASK_COUNT", "3")
            .env("SLURM_CPUS_PER_TASK", "1")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "task {task}: {err}");
        assert!(err.contains(&format!("shard {task}/3")), "{err}");
    }
    ok_in(
        d,
        &[
            "merge",
            "cluster/shards/0",
            "cluster/shards/1",
            "cluster/shards/2",
            "--out",
            "cluster",
        ],
    );
    assert_same_outputs(&d.join("cluster"), &d.join("single"));

    // The task count follows the estimate when not given: this small sweep is one task.
    ok_in(d, &sweep_args("c2", &["--slurm-script", "one.sh"]));
    assert!(read_text(&d.join("one.sh")).contains("#SBATCH --array=0-0\n"));
    // Threads per task: --jobs.
    ok_in(
        d,
        &sweep_args("c3", &["--slurm-script", "two.sh", "--jobs", "2"]),
    );
    assert!(read_text(&d.join("two.sh")).contains("#SBATCH --cpus-per-task=2\n"));
    bad_in(
        d,
        &sweep_args("c4", &["--slurm-script", "x.sh", "--slurm-tasks", "0"]),
        &["--slurm-tasks"],
    );
    let (code, _, err) = run_in(
        d,
        &sweep_args("c5", &["--slurm-script", "y.sh", "--shard", "0/2"]),
    );
    assert_eq!(code, 2, "{err}");
    assert!(!d.join("x.sh").exists() && !d.join("y.sh").exists());
}

#[test]
fn a_sweep_folder_in_use_is_refused_and_a_stale_lock_taken_over() {
    let dir = tempdir();
    let d = dir.path();
    std::fs::create_dir(d.join("L")).unwrap();
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .to_string();
    // Held by a process that runs (this test): refused, and nothing is written.
    let lock = d.join("L").join("sweep.lock");
    std::fs::write(&lock, format!("{} {host}\n", std::process::id())).unwrap();
    bad_in(
        d,
        &sweep_args("L", &[]),
        &["in use by another sweep", "sweep.lock"],
    );
    assert_eq!(list_dir(&d.join("L")), ["sweep.lock"]);
    // Left by a process that has gone (no such process id): taken over, and removed at the end.
    std::fs::write(&lock, format!("{} {host}\n", u32::MAX)).unwrap();
    ok_in(d, &sweep_args("L", &[]));
    assert!(!lock.exists(), "the lock outlived its sweep");
    assert!(d.join("L").join("runs.csv").exists());
}

#[test]
fn verify_recomputes_the_rows_and_names_a_forged_one() {
    let dir = tempdir();
    let d = dir.path();
    ok_in(d, &sweep_args("V", &[]));
    let (_, err) = ok_in(d, &["sweep", "--verify", "--out", "V"]);
    assert!(
        err.contains(&format!("{INSTANCES} rows recomputed, all equal")),
        "{err}"
    );
    // A forged row that every check of a resume accepts: an optimal row's delivery ratio raised
    // to 1 (still >= delta, still a ratio).
    let runs = read_text(&d.join("V").join("runs.csv"));
    let mut lines: Vec<String> = runs.lines().map(str::to_string).collect();
    let k = lines
        .iter()
        .position(|l| {
            l.split(',').nth(4) == Some("optimal") && l.split(',').nth(8) != Some("1.000000")
        })
        .expect("an optimal row below 1");
    lines[k] = with_field(&lines[k], 8, "1.000000");
    std::fs::write(d.join("V").join("runs.csv"), lines.join("\n") + "\n").unwrap();
    let f: Vec<&str> = lines[k].split(',').collect();
    let err = bad_in(
        d,
        &["sweep", "--verify", "--out", "V"],
        &[
            "1 of 12 rows differ",
            &format!("bs={} run={} delta={}", f[0], f[1], f[3]),
        ],
    );
    assert!(err.contains("1.000000"), "{err}");
    // A seeded sample recomputes that many rows.
    let (code, _, err) = run_in(
        d,
        &[
            "sweep",
            "--verify",
            "--verify-sample",
            "3",
            "--verify-seed",
            "5",
            "--out",
            "V",
        ],
    );
    assert!(
        (code == 0 && err.contains("3 rows recomputed"))
            || (code == 2 && err.contains("of 3 rows differ")),
        "{err}"
    );
}
