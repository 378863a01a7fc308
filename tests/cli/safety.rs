//! Outputs that never hurt the user, bounded resources, one exit-code table, a strict schema: each
//! case runs the real binary. Special files and links live in a temporary folder (FIFOs made
//! with `mkfifo`); the real `/dev` is never written, only the test's own standard output through
//! `/dev/stdout`.

use crate::common;

use std::fs;
use std::io::Read;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn mkfifo(path: &Path) {
    let st = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(st.success(), "mkfifo {}", path.display());
}

/// Temporary files of outputs left in `dir`.
fn temps_in(dir: &Path) -> Vec<String> {
    list_dir(dir)
        .into_iter()
        .filter(|n| n.starts_with(".trackplan-") && n.ends_with(".tmp"))
        .collect()
}

/// Runs the binary in `dir` with `stdout` as its standard output; returns (code, stderr).
fn run_with_stdout(dir: &Path, args: &[&str], stdout: Stdio) -> (i32, String) {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(Stdio::piped())
        .output()
        .expect("run trackplan");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{args:?} panicked:\n{stderr}");
    (out.status.code().expect("killed by a signal"), stderr)
}

/// Runs and requires exit code `code` with every needle in stderr.
fn code_in(dir: &Path, args: &[&str], code: i32, needles: &[&str]) -> String {
    let (c, _out, err) = run_in(dir, args);
    assert_eq!(
        c, code,
        "trackplan {args:?}: expected exit code {code}:\n{err}"
    );
    for n in needles {
        assert!(
            err.contains(n),
            "trackplan {args:?}: stderr lacks {n:?}:\n{err}"
        );
    }
    err
}

fn write(path: &Path, text: &str) {
    fs::write(path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

/// The `paper` scenario as printed by `trackplan scenario`.
fn paper_toml() -> String {
    ok_in(&repo_root(), &["scenario", "--preset", "paper"]).0
}

// ---------------------------------------------------------------------------------------------
// Safe writes

#[test]
fn a_symlinked_output_replaces_its_target_and_keeps_the_link() {
    let dir = tempdir();
    let d = dir.path();
    write(&d.join("target.toml"), "old\n");
    std::os::unix::fs::symlink("target.toml", d.join("link.toml")).unwrap();
    ok_in(d, &["scenario", "--preset", "paper", "--out", "link.toml"]);
    assert!(fs::symlink_metadata(d.join("link.toml"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(read_text(&d.join("target.toml")), paper_toml());
    // A dangling link: its target is created.
    std::os::unix::fs::symlink("new.toml", d.join("dangling.toml")).unwrap();
    ok_in(
        d,
        &["scenario", "--preset", "paper", "--out", "dangling.toml"],
    );
    assert!(fs::symlink_metadata(d.join("dangling.toml"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(read_text(&d.join("new.toml")), paper_toml());
    assert!(temps_in(d).is_empty());
}

#[test]
fn a_replaced_file_keeps_its_permissions_and_hard_links() {
    let dir = tempdir();
    let d = dir.path();
    let private = d.join("private.toml");
    write(&private, "old\n");
    fs::set_permissions(&private, fs::Permissions::from_mode(0o600)).unwrap();
    ok_in(
        d,
        &["scenario", "--preset", "paper", "--out", "private.toml"],
    );
    assert_eq!(fs::metadata(&private).unwrap().mode() & 0o7777, 0o600);
    assert_eq!(read_text(&private), paper_toml());
    let exec = d.join("group.toml");
    write(&exec, "old\n");
    fs::set_permissions(&exec, fs::Permissions::from_mode(0o640)).unwrap();
    ok_in(d, &["scenario", "--preset", "paper", "--out", "group.toml"]);
    assert_eq!(fs::metadata(&exec).unwrap().mode() & 0o7777, 0o640);
    // Hard links keep sharing the file.
    let a = d.join("a.toml");
    write(&a, "old\n");
    fs::hard_link(&a, d.join("b.toml")).unwrap();
    let ino = fs::metadata(&a).unwrap().ino();
    ok_in(d, &["scenario", "--preset", "paper", "--out", "a.toml"]);
    assert_eq!(fs::metadata(&a).unwrap().ino(), ino);
    assert_eq!(read_text(&d.join("b.toml")), paper_toml());
    assert!(temps_in(d).is_empty());
}

#[test]
fn a_fifo_output_is_written_in_place() {
    let dir = tempdir();
    let d = dir.path();
    let fifo = d.join("out.toml");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut text = String::new();
            fs::File::open(&fifo)
                .unwrap()
                .read_to_string(&mut text)
                .unwrap();
            text
        })
    };
    ok_in(d, &["scenario", "--preset", "paper", "--out", "out.toml"]);
    assert_eq!(reader.join().unwrap(), paper_toml());
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert!(temps_in(d).is_empty());
}

#[test]
fn dev_stdout_is_written_in_place() {
    let dir = tempdir();
    let d = dir.path();
    // Standard output a pipe.
    let (out, _) = ok_in(
        d,
        &["scenario", "--preset", "paper", "--out", "/dev/stdout"],
    );
    assert_eq!(out, paper_toml());
    // Standard output a file of the temporary folder: written, not replaced.
    let file = d.join("captured.toml");
    write(&file, "");
    let ino = fs::metadata(&file).unwrap().ino();
    let (code, err) = run_with_stdout(
        d,
        &["scenario", "--preset", "paper", "--out", "/dev/stdout"],
        Stdio::from(fs::File::create(&file).unwrap()),
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(fs::metadata(&file).unwrap().ino(), ino);
    assert_eq!(read_text(&file), paper_toml());
    assert!(temps_in(d).is_empty());
}

#[test]
fn outputs_that_are_one_file_or_an_input_are_refused_before_any_work() {
    let dir = tempdir();
    let d = dir.path();
    write(&d.join("s.toml"), &paper_toml());
    ok_in(d, &["export", "s.toml", "--instance", "j.json"]);
    let instance = read(&d.join("j.json"));
    code_in(
        d,
        &["export", "s.toml", "--instance", "x.out", "--lp", "x.out"],
        2,
        &["--lp x.out", "--instance x.out", "same file"],
    );
    assert!(!d.join("x.out").exists());
    code_in(
        d,
        &["plan", "--instance", "j.json", "--out", "j.json"],
        2,
        &["--out j.json", "input"],
    );
    assert_eq!(read(&d.join("j.json")), instance);
    code_in(d, &["scenario", "s.toml", "--out", "s.toml"], 2, &["input"]);
    // Through a link, and through another spelling of the path.
    std::os::unix::fs::symlink("s.toml", d.join("alias.toml")).unwrap();
    code_in(
        d,
        &["scenario", "s.toml", "--out", "alias.toml"],
        2,
        &["input"],
    );
    code_in(
        d,
        &["scenario", "s.toml", "--out", "./s.toml"],
        2,
        &["input"],
    );
    code_in(
        d,
        &["export", "s.toml", "--lp", "a.lp", "--lp-paper", "./a.lp"],
        2,
        &["same file"],
    );
    // A station file as input.
    write(&d.join("bs.csv"), "x_m,y_m\n10,10\n100,100\n");
    code_in(
        d,
        &[
            "scenario",
            "--bs-file",
            "bs.csv",
            "--size",
            "250x250",
            "--out",
            "bs.csv",
        ],
        2,
        &["input"],
    );
    assert_eq!(read_text(&d.join("bs.csv")), "x_m,y_m\n10,10\n100,100\n");
    assert_eq!(list_dir(d), ["alias.toml", "bs.csv", "j.json", "s.toml"]);
}

#[test]
fn multi_output_commands_write_all_or_none() {
    let dir = tempdir();
    let d = dir.path();
    write(&d.join("keep.json"), "keep\n");
    // A folder that does not exist: refused before any work.
    code_in(
        d,
        &[
            "plan",
            "--preset",
            "demo",
            "--out",
            "keep.json",
            "--map",
            "ro/m.png",
        ],
        2,
        &["ro"],
    );
    assert_eq!(read_text(&d.join("keep.json")), "keep\n");
    code_in(
        d,
        &[
            "export",
            "--preset",
            "demo",
            "--instance",
            "i.json",
            "--lp",
            "ro/x.lp",
        ],
        2,
        &["ro"],
    );
    assert!(!d.join("i.json").exists());
    // An output that fails at the commit (a FIFO whose reader leaves): the other is untouched.
    let fifo = d.join("m.svg");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || drop(fs::File::open(&fifo).unwrap()))
    };
    let err = code_in(
        d,
        &[
            "plan",
            "--preset",
            "demo",
            "--out",
            "keep.json",
            "--map",
            "m.svg",
        ],
        1,
        &["m.svg"],
    );
    reader.join().unwrap();
    assert_eq!(read_text(&d.join("keep.json")), "keep\n", "{err}");
    assert!(temps_in(d).is_empty(), "{:?}", list_dir(d));
}

/// Starts `coverage --out big.csv --map m.svg` with `m.svg` a FIFO nobody reads: the CSV is staged
/// as a temporary file and the command then waits on the FIFO. Returns the child once the
/// temporary file exists.
fn start_blocked_write(d: &Path) -> std::process::Child {
    mkfifo(&d.join("m.svg"));
    let child = Command::new(BIN)
        .args([
            "coverage", "--preset", "demo", "--out", "big.csv", "--map", "m.svg",
        ])
        .current_dir(d)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while temps_in(d).is_empty() {
        assert!(start.elapsed() < TIMEOUT, "no temporary file appeared");
        std::thread::sleep(Duration::from_millis(10));
    }
    child
}

fn wait_code(mut child: std::process::Child) -> (Option<i32>, String) {
    let start = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            let mut err = String::new();
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (st.code(), err);
        }
        assert!(start.elapsed() < TIMEOUT, "the child did not exit");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn temporary_files_are_removed_on_sigint_and_sigterm() {
    for (signal, code) in [("INT", 130), ("TERM", 143)] {
        let dir = tempdir();
        let d = dir.path();
        let child = start_blocked_write(d);
        let st = Command::new("kill")
            .args([format!("-{signal}"), child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let (c, err) = wait_code(child);
        assert_eq!(c, Some(code), "SIG{signal}: {err}");
        assert!(temps_in(d).is_empty(), "SIG{signal}: {:?}", list_dir(d));
        assert!(!d.join("big.csv").exists());
    }
}

#[test]
fn a_stale_temporary_file_of_a_killed_run_is_cleaned_by_the_next_write() {
    let dir = tempdir();
    let d = dir.path();
    let mut child = start_blocked_write(d);
    child.kill().unwrap();
    child.wait().unwrap();
    let stale = temps_in(d);
    assert_eq!(stale.len(), 1, "{stale:?}");
    // Another output's temporary file is left alone.
    write(&d.join(".trackplan-1-other.csv.abc.tmp"), "x");
    ok_in(d, &["coverage", "--preset", "demo", "--out", "big.csv"]);
    assert_eq!(temps_in(d), [".trackplan-1-other.csv.abc.tmp"]);
}

// ---------------------------------------------------------------------------------------------
// Exit codes

/// Makes a character device node `major:minor` in the temporary folder, if allowed (root).
fn mknod_char(path: &Path, major: u32, minor: u32) -> bool {
    Command::new("mknod")
        .arg(path)
        .args(["c", &major.to_string(), &minor.to_string()])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn a_failing_standard_output_is_named_and_exits_1() {
    let dir = tempdir();
    let d = dir.path();
    // A "full" device (1:7, as /dev/full) made in the temporary folder: every write fails with
    // ENOSPC. Creating a device node needs root: skipped elsewhere, failed under CI.
    let full = d.join("full");
    if !require(
        "making a device node",
        mknod_char(&full, 1, 7),
        "run as root",
    ) {
        return;
    }
    for args in [
        &["scenario", "--preset", "paper"][..],
        &["scenario", "--preset", "paper", "--out", "/dev/stdout"][..],
    ] {
        let out = fs::OpenOptions::new().write(true).open(&full).unwrap();
        let (code, err) = run_with_stdout(d, args, Stdio::from(out));
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(err.contains("standard output"), "{args:?}: {err}");
    }
    // As an output file: named, exit 1, still a device.
    let err = code_in(
        d,
        &["scenario", "--preset", "paper", "--out", "full"],
        1,
        &["full"],
    );
    assert!(err.contains("No space left"), "{err}");
    assert!(fs::metadata(&full).unwrap().file_type().is_char_device());
}

#[test]
fn a_device_output_is_written_in_place() {
    let dir = tempdir();
    let d = dir.path();
    // A null device (1:3, as /dev/null) made in the temporary folder.
    let null = d.join("null");
    if !require(
        "making a device node",
        mknod_char(&null, 1, 3),
        "run as root",
    ) {
        return;
    }
    ok_in(d, &["scenario", "--preset", "paper", "--out", "null"]);
    ok_in(
        d,
        &["plan", "--preset", "demo", "--out", "null", "--no-timing"],
    );
    assert!(fs::metadata(&null).unwrap().file_type().is_char_device());
    assert_eq!(list_dir(d), ["null"]);
}

#[test]
fn exit_codes_follow_one_table() {
    let dir = tempdir();
    let d = dir.path();
    // 0: a proven infeasible plan.
    let (out, _) = ok_in(
        d,
        &[
            "plan",
            "--preset",
            "demo",
            "--bs",
            "1",
            "--delta",
            "1",
            "--out",
            "p.json",
            "--no-timing",
        ],
    );
    let _ = out;
    assert_eq!(read_json(&d.join("p.json"))["status"], "infeasible");
    // 1: a missing input file.
    code_in(d, &["plan", "missing.toml"], 1, &["missing.toml"]);
    // 2: bad input of every kind.
    code_in(
        d,
        &["plan", "--preset", "demo", "--delta", "2"],
        2,
        &["--delta"],
    );
    code_in(
        d,
        &["coverage", "--preset", "demo", "--out", "x.txt"],
        2,
        &["x.txt"],
    );
    fs::create_dir(d.join("dir.csv")).unwrap();
    code_in(
        d,
        &["coverage", "--preset", "demo", "--out", "dir.csv"],
        2,
        &["folder"],
    );
    // 3: a resource limit.
    code_in(
        d,
        &[
            "coverage",
            "--preset",
            "demo",
            "--out",
            "c.csv",
            "--max-memory",
            "1M",
        ],
        3,
        &["--max-memory", "AUs"],
    );
    // 1: an I/O failure names its file (a FIFO whose reader left).
    let fifo = d.join("f.csv");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || drop(fs::File::open(&fifo).unwrap()))
    };
    code_in(
        d,
        &["coverage", "--preset", "demo", "--out", "f.csv"],
        1,
        &["f.csv"],
    );
    reader.join().unwrap();
}

// ---------------------------------------------------------------------------------------------
// Bounded resources

#[test]
fn memory_is_estimated_before_allocating() {
    let dir = tempdir();
    let d = dir.path();
    // 50 km at a = 5 m: about 38 million AUs, refused at once with the estimate and the limit.
    write(
        &d.join("big.toml"),
        "[area]\nwidth_m = 50000.0\nheight_m = 50000.0\nau_radius_m = 5.0\n[stations]\nrandom = { count = 25 }\n",
    );
    let err = code_in(
        d,
        &["plan", "big.toml", "--max-memory", "2G", "--out", "p.json"],
        3,
        &["GiB", "--max-memory", "available", "AUs"],
    );
    assert!(err.contains("planner"), "{err}");
    assert!(!d.join("p.json").exists());
    code_in(
        d,
        &["plan", "--preset", "demo", "--max-memory", "lots"],
        2,
        &["--max-memory"],
    );
    // An instance file is estimated from its size.
    ok_in(d, &["export", "--preset", "demo", "--instance", "i.json"]);
    code_in(
        d,
        &["plan", "--instance", "i.json", "--max-memory", "1M"],
        3,
        &["--max-memory"],
    );
}

#[test]
fn binary_and_endless_inputs_are_refused_while_reading() {
    let dir = tempdir();
    let d = dir.path();
    // A sparse file of 2 GiB of zeros stands for /dev/zero: refused at its first byte.
    let zeros = d.join("zeros.toml");
    fs::File::create(&zeros).unwrap().set_len(2 << 30).unwrap();
    code_in(d, &["plan", "zeros.toml"], 2, &["NUL", "zeros.toml"]);
    code_in(d, &["plan", "--instance", "zeros.toml"], 2, &["NUL"]);
    fs::write(d.join("latin1.toml"), b"name = \"\xe9\"\n").unwrap();
    code_in(d, &["plan", "latin1.toml"], 2, &["UTF-8"]);
    // A FIFO input that never ends is read until the first NUL.
    let fifo = d.join("endless.json");
    mkfifo(&fifo);
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            let mut f = fs::OpenOptions::new().write(true).open(&fifo).unwrap();
            let _ = f.write_all(b"{\"nodes\": [");
            let zeros = vec![0u8; 1 << 16];
            // Stops when the reader goes away.
            while f.write_all(&zeros).is_ok() {}
        })
    };
    code_in(d, &["plan", "--instance", "endless.json"], 2, &["NUL"]);
    writer.join().unwrap();
}

#[test]
fn the_plan_budget_covers_preprocessing() {
    let dir = tempdir();
    let d = dir.path();
    // About 6 million AUs: the loss map alone takes far longer than 100 ms.
    write(
        &d.join("wide.toml"),
        "[area]\nwidth_m = 20000.0\nheight_m = 20000.0\nau_radius_m = 5.0\n[stations]\nrandom = { count = 25 }\n",
    );
    code_in(
        d,
        &[
            "plan",
            "wide.toml",
            "--budget-ms",
            "100",
            "--max-memory",
            "1T",
            "--out",
            "p.json",
        ],
        3,
        &["time budget of 100 ms", "loss map", "--budget-ms"],
    );
    assert!(!d.join("p.json").exists());
}

#[test]
fn absurd_physical_values_are_refused_with_their_range() {
    let dir = tempdir();
    let d = dir.path();
    let cases = [
        (
            "[uav]\nspeed_m_per_s = 1e-9\n",
            "uav.speed_m_per_s",
            "[0.1, 10000]",
        ),
        (
            "[uav]\nmessage_period_s = 1e-300\n",
            "uav.message_period_s",
            "[0.001, 1000000]",
        ),
        (
            "[radio]\nfrequency_hz = 1.0\n",
            "radio.frequency_hz",
            "[1000000,",
        ),
    ];
    for (k, (extra, field, range)) in cases.iter().enumerate() {
        let name = format!("s{k}.toml");
        write(
            &d.join(&name),
            &format!("{extra}[stations]\nrandom = {{ count = 3 }}\n"),
        );
        code_in(d, &["plan", &name], 2, &[field, range]);
    }
    // --simulate's work is bounded by the number of simulated messages.
    write(
        &d.join("fast.toml"),
        "[uav]\nmessage_period_s = 0.001\n[stations]\nrandom = { count = 25 }\n",
    );
    code_in(
        d,
        &["plan", "fast.toml", "--simulate", "10000000"],
        2,
        &["--simulate", "simulated messages", "at most"],
    );
}

#[test]
fn a_long_strip_is_covered() {
    // A strip 80 times longer than wide (the speed on 1000 km strips is measured in bench runs).
    let dir = tempdir();
    let d = dir.path();
    write(
        &d.join("strip.toml"),
        "[area]\nwidth_m = 250.0\nheight_m = 20000.0\nau_radius_m = 5.0\n[stations]\nrandom = { count = 25 }\n",
    );
    ok_in(d, &["coverage", "strip.toml", "--out", "c.csv"]);
    let rows = parse_coverage_csv(&read_text(&d.join("c.csv")));
    assert!(rows.len() > 70_000, "{}", rows.len());
}

// ---------------------------------------------------------------------------------------------
// A strict schema

#[test]
fn tables_and_pairs_have_their_shape() {
    let dir = tempdir();
    let d = dir.path();
    let cases: &[(&str, &[&str])] = &[
        ("area = [250.0, 250.0, 5.0, 7, \"junk\"]\n", &["table"]),
        ("uav = [10.0]\n", &["table"]),
        ("mission = [0.5]\n", &["table"]),
        ("geo = [45.0, 10.0]\n", &["table"]),
        (
            "[mission]\ndestination_m = [250.0, 250.0, \"junk\", {a=1}]\n",
            &["destination_m"],
        ),
        (
            "[mission]\ndestination_m = [250.0, 250.0, 3.0]\n",
            &["destination_m", "two numbers"],
        ),
        (
            "[mission]\norigin_m = [1.0]\n",
            &["origin_m", "two numbers"],
        ),
    ];
    for (k, (head, needles)) in cases.iter().enumerate() {
        let name = format!("t{k}.toml");
        write(
            &d.join(&name),
            &format!("{head}[stations]\nrandom = {{ count = 3 }}\n"),
        );
        code_in(d, &["plan", &name], 2, needles);
    }
    write(&d.join("r.toml"), "[stations]\nrandom = [3]\n");
    code_in(d, &["plan", "r.toml"], 2, &["table"]);
    write(&d.join("l.toml"), "[stations]\nlist = [[10.0, 10.0]]\n");
    code_in(d, &["plan", "l.toml"], 2, &["table"]);
}

#[test]
fn origin_equal_to_destination_is_refused() {
    let dir = tempdir();
    let d = dir.path();
    write(
        &d.join("od.toml"),
        "[mission]\norigin_m = [100.0, 100.0]\ndestination_m = [100.0, 100.0]\n[stations]\nrandom = { count = 3 }\n",
    );
    for cmd in ["plan", "export"] {
        let mut args = vec![cmd, "od.toml"];
        if cmd == "export" {
            args.extend(["--lp", "x.lp"]);
        }
        code_in(d, &args, 2, &["same AU", "mission.destination_m"]);
    }
    // An instance file with o == d.
    ok_in(d, &["export", "--preset", "demo", "--instance", "i.json"]);
    let mut inst = read_json(&d.join("i.json"));
    inst["d"] = inst["o"].clone();
    write(&d.join("same.json"), &inst.to_string());
    code_in(d, &["plan", "--instance", "same.json"], 2, &["same node"]);
}

#[test]
fn latitudes_stay_where_the_tangent_plane_is_defined() {
    let dir = tempdir();
    let d = dir.path();
    for (k, (lat, needle)) in [
        ("90.0", "[-89, 89]"),
        ("-89.5", "[-89, 89]"),
        ("88.999", "north edge"),
    ]
    .iter()
    .enumerate()
    {
        let name = format!("g{k}.toml");
        let height = if *lat == "88.999" {
            "[area]\nheight_m = 1000.0\n"
        } else {
            ""
        };
        write(
            &d.join(&name),
            &format!("{height}[geo]\norigin_lat_deg = {lat}\norigin_lon_deg = 10.0\n[stations]\nrandom = {{ count = 3 }}\n"),
        );
        code_in(d, &["plan", &name], 2, &["geo.origin_lat_deg", needle]);
    }
}

#[test]
fn control_characters_are_refused_in_names() {
    let dir = tempdir();
    let d = dir.path();
    for (k, c) in ["\\u0000", "\\u001b", "\\n", "\\u007f"].iter().enumerate() {
        let name = format!("n{k}.toml");
        write(
            &d.join(&name),
            &format!("name = \"a{c}b\"\n[stations]\nrandom = {{ count = 3 }}\n"),
        );
        code_in(d, &["plan", &name], 2, &["name", "control character"]);
    }
    write(
        &d.join("label.toml"),
        "[stations]\n[[stations.list]]\nx_m = 10.0\ny_m = 10.0\nlabel = \"x\\u001by\"\n",
    );
    code_in(
        d,
        &["plan", "label.toml"],
        2,
        &["stations.list[0].label", "control character"],
    );
}

#[test]
fn a_byte_order_mark_is_accepted_in_every_text_input() {
    let dir = tempdir();
    let d = dir.path();
    let bom = "\u{feff}";
    write(&d.join("s.toml"), &format!("{bom}{}", paper_toml()));
    ok_in(d, &["plan", "s.toml", "--out", "a.json", "--no-timing"]);
    ok_in(
        d,
        &[
            "plan",
            "--preset",
            "paper",
            "--out",
            "b.json",
            "--no-timing",
        ],
    );
    assert_eq!(read(&d.join("a.json")), read(&d.join("b.json")));
    ok_in(d, &["export", "--preset", "demo", "--instance", "i.json"]);
    write(
        &d.join("bom.json"),
        &format!("{bom}{}", read_text(&d.join("i.json"))),
    );
    ok_in(d, &["plan", "--instance", "bom.json"]);
    let cell = repo_root().join("crates/geo/tests/data/synthetic_opencellid.csv");
    write(&d.join("cells.csv"), &format!("{bom}{}", read_text(&cell)));
    let geo = [
        "--origin",
        "45.0,10.0",
        "--size",
        "2000x2000",
        "--skip-bad-rows",
    ];
    let mut a = vec!["scenario", "--bs-file"];
    let cell_s = s(&cell).to_string();
    a.push(&cell_s);
    a.extend(geo);
    let (plain, _) = ok_in(d, &a);
    let mut b = vec!["scenario", "--bs-file", "cells.csv"];
    b.extend(geo);
    let (with_bom, _) = ok_in(d, &b);
    // The scenario is named after the station file; the stations are the same.
    assert_eq!(
        plain.lines().skip(3).collect::<Vec<_>>(),
        with_bom.lines().skip(3).collect::<Vec<_>>()
    );
    write(
        &d.join("xy.csv"),
        &format!("{bom}x_m,y_m\n10,10\n100,100\n"),
    );
    ok_in(d, &["scenario", "--bs-file", "xy.csv", "--size", "250x250"]);
    write(
        &d.join("pts.geojson"),
        &format!("{bom}{{\"type\":\"FeatureCollection\",\"features\":[{{\"type\":\"Feature\",\"geometry\":{{\"type\":\"Point\",\"coordinates\":[10.001,45.001]}},\"properties\":{{}}}}]}}"),
    );
    ok_in(
        d,
        &[
            "scenario",
            "--bs-file",
            "pts.geojson",
            "--origin",
            "45.0,10.0",
            "--size",
            "500x500",
        ],
    );
}

#[test]
fn option_checks_do_not_depend_on_the_station_format() {
    let dir = tempdir();
    let d = dir.path();
    write(&d.join("xy.csv"), "x_m,y_m\n10,10\n100,100\n");
    let cell = repo_root().join("crates/geo/tests/data/synthetic_opencellid.csv");
    for m in ["=-1", "=nan", "=inf"] {
        let m = &format!("--merge-m{m}");
        code_in(
            d,
            &["scenario", "--bs-file", "xy.csv", "--size", "250x250", m],
            2,
            &["--merge-m"],
        );
        code_in(
            d,
            &[
                "scenario",
                "--bs-file",
                s(&cell),
                "--origin",
                "45,10",
                "--size",
                "2000x2000",
                m,
            ],
            2,
            &["--merge-m"],
        );
    }
}

#[test]
fn refused_commands_leave_no_file() {
    let dir = tempdir();
    let d = dir.path();
    write(
        &d.join("bad.toml"),
        "area = [1.0]\n[stations]\nrandom = { count = 3 }\n",
    );
    code_in(
        d,
        &["plan", "bad.toml", "--out", "p.json", "--map", "m.png"],
        2,
        &["area"],
    );
    assert_eq!(list_dir(d), ["bad.toml"]);
}

#[test]
fn a_million_stations_on_the_paper_area_are_refused_at_once() {
    let dir = tempdir();
    bad_in(
        dir.path(),
        &[
            "coverage", "--preset", "paper", "--bs", "1000000", "--out", "c.csv",
        ],
        &["stations", "at most one station per AU"],
    );
    assert!(!dir.path().join("c.csv").exists());
}

/// Runs `trackplan ARGS` in `dir` with `feed` written to its standard input until it stops
/// reading; returns (exit code, stderr).
fn run_with_stdin(dir: &Path, args: &[&str], feed: &'static [u8]) -> (i32, String) {
    use std::io::Write;
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("cannot start trackplan");
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        let block = feed.repeat((1 << 16) / feed.len());
        // Until the reader stops (a broken pipe) or 64 MiB have gone: a reader that takes it all
        // would fail the test below.
        for _ in 0..1024 {
            if stdin.write_all(&block).is_err() {
                return;
            }
        }
    });
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    writer.join().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    (status.code().expect("killed by a signal"), err)
}

#[test]
fn an_endless_station_file_stops_at_the_row_limit() {
    let dir = tempdir();
    let d = dir.path();
    // `yes | trackplan scenario --bs-file /dev/stdin`: refused a few MB in, with the limit.
    let (code, err) = run_with_stdin(
        d,
        &["scenario", "--bs-file", "/dev/stdin", "--out", "s.toml"],
        b"y\n",
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("5000000 rows"), "{err}");
    assert!(!d.join("s.toml").exists());
}

#[test]
fn a_gzip_bomb_station_file_is_stopped_at_its_ratio() {
    use std::io::Write;
    let dir = tempdir();
    let d = dir.path();
    // 64 MiB of one line in about 64 KB: stopped once it expands 100 times.
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    enc.write_all(b"x_m,y_m\n1,").unwrap();
    for _ in 0..64 {
        enc.write_all(&[b'0'; 1 << 20]).unwrap();
    }
    enc.write_all(b"\n").unwrap();
    fs::write(d.join("bomb.csv.gz"), enc.finish().unwrap()).unwrap();
    bad_in(
        d,
        &["scenario", "--bs-file", "bomb.csv.gz", "--out", "s.toml"],
        &["bomb.csv.gz", "100 times"],
    );
    assert!(!d.join("s.toml").exists());
}

#[test]
fn antipodal_positions_are_not_folded_onto_the_area() {
    let dir = tempdir();
    let d = dir.path();
    // The origin at (45, 10): (-45.3, -170.05) is its near-antipode, which the tangent plane
    // alone would place a few km from the origin.
    let geo = "[area]\nwidth_m = 20000.0\nheight_m = 20000.0\nau_radius_m = 50.0\n[geo]\norigin_lat_deg = 45.0\norigin_lon_deg = 10.0\n";
    fs::write(
        d.join("st.toml"),
        format!("{geo}[[stations.list]]\nlat_deg = -45.3\nlon_deg = -170.05\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["scenario", "st.toml"],
        &["stations.list[0]", "12735 km", "1000 km"],
    );
    fs::write(
        d.join("od.toml"),
        format!("{geo}[mission]\ndestination_latlon = [-45.3, -170.05]\n[stations]\nrandom = {{ count = 3 }}\n"),
    )
    .unwrap();
    bad_in(
        d,
        &["scenario", "od.toml"],
        &["mission.destination_latlon", "1000 km"],
    );
    // An OpenCelliD row there is left out and named; the other row is kept.
    fs::write(
        d.join("cells.csv"),
        "radio,mcc,net,area,cell,unit,lon,lat,range,samples,changeable,created,updated,averageSignal\n\
         LTE,1,1,1,1,,10.05,45.05,0,0,0,0,0,0\n\
         LTE,1,1,1,2,,-170.05,-45.3,0,0,0,0,0,0\n",
    )
    .unwrap();
    let (_, err) = ok_in(
        d,
        &[
            "scenario",
            "--bs-file",
            "cells.csv",
            "--origin",
            "45,10",
            "--size",
            "20000x20000",
            "--out",
            "c.toml",
        ],
    );
    assert!(
        err.contains("1 row farther than 1000 km") && err.contains("line 3"),
        "{err}"
    );
    let toml = read_text(&d.join("c.toml"));
    assert_eq!(toml.matches("[[stations.list]]").count(), 1, "{toml}");
}

#[test]
fn a_huge_no_fly_polygon_is_refused_at_once_and_a_large_one_validated() {
    let dir = tempdir();
    let d = dir.path();
    let circle = |n: usize| -> String {
        let pts: Vec<String> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                format!(
                    "[{:.6}, {:.6}]",
                    500.0 + 100.0 * t.cos(),
                    500.0 + 100.0 * t.sin()
                )
            })
            .collect();
        format!(
            "[area]\nwidth_m = 1000.0\nheight_m = 1000.0\nau_radius_m = 25.0\n[stations]\nrandom = {{ count = 3 }}\n[[airspace.no_fly]]\npolygon_m = [{}]\n",
            pts.join(", ")
        )
    };
    fs::write(d.join("big.toml"), circle(40_000)).unwrap();
    bad_in(
        d,
        &["scenario", "big.toml"],
        &["airspace.no_fly[0]", "40000 vertices", "at most 5000"],
    );
    fs::write(d.join("ok.toml"), circle(5_000)).unwrap();
    ok_in(d, &["scenario", "ok.toml", "--out", "ok.out.toml"]);
}

#[test]
fn small_input_checks_name_their_field() {
    let dir = tempdir();
    let d = dir.path();
    let cases: [(&str, &[&str]); 3] = [
        (
            "[area]\nwidth_m = 0.001\n[stations]\nrandom = { count = 3 }\n",
            &["area.width_m", "one AU across"],
        ),
        (
            "[geo]\norigin_lat_deg = 45.0\norigin_lon_deg = 10.0\nground_alt_m = -1e6\n[stations]\nrandom = { count = 3 }\n",
            &["geo.ground_alt_m", "[-1000, 9000]"],
        ),
        (
            "[stations]\nrandom = { count = 3 }\n[[radio.amc]]\nname = \"A\"\nmodulation = \"bpsk\"\ncode_rate = 0.5\nrate_mbps = 6.5\nmin_sinr_db = 4.0\n[[radio.amc]]\nname = \"B\"\nmodulation = \"qpsk\"\ncode_rate = 0.5\nrate_mbps = 13.0\nmin_sinr_db = 4.0\n",
            &["radio.amc[1].min_sinr_db", "increase strictly"],
        ),
    ];
    for (k, (toml, needles)) in cases.iter().enumerate() {
        let name = format!("c{k}.toml");
        fs::write(d.join(&name), toml).unwrap();
        bad_in(d, &["scenario", &name], needles);
    }
    bad_in(
        d,
        &["scenario", "--bs-file", "x.csv", "--ground-alt-m", "-1e6"],
        &["--ground-alt-m", "[-1000, 9000]"],
    );
    // An output that is an input is named by its flag.
    fs::write(d.join("p.csv"), "x_m,y_m\n10,10\n").unwrap();
    bad_in(
        d,
        &[
            "scenario",
            "--preset",
            "demo",
            "--bs-file",
            "p.csv",
            "--out",
            "p.csv",
        ],
        &["--out p.csv would overwrite --bs-file p.csv"],
    );
}

#[test]
fn a_writable_file_in_a_read_only_folder_is_updated_in_place() {
    let dir = tempdir();
    let d = dir.path();
    let ro = d.join("ro");
    fs::create_dir(&ro).unwrap();
    fs::write(ro.join("s.toml"), "old\n").unwrap();
    fs::set_permissions(ro.join("s.toml"), fs::Permissions::from_mode(0o666)).unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o555)).unwrap();
    fs::set_permissions(d, fs::Permissions::from_mode(0o755)).unwrap();
    // Root may write anywhere: the binary then runs as `nobody`, for whom the folder is read-only.
    let root = real_uid() == 0;
    if root && !require_tool("setpriv") {
        return;
    }
    let mut cmd = if root {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups", BIN]);
        c
    } else {
        Command::new(BIN)
    };
    let out = cmd
        .args(["scenario", "--preset", "demo", "--out", "ro/s.toml"])
        .current_dir(d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let text = fs::read_to_string(ro.join("s.toml")).unwrap();
    assert!(text.contains("name = \"demo\""), "{text}");
    assert_eq!(list_dir(&ro), ["s.toml"], "a temporary file was left");
    // A new file there is still refused, naming the folder.
    let mut cmd = if root {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups", BIN]);
        c
    } else {
        Command::new(BIN)
    };
    let out = cmd
        .args(["scenario", "--preset", "demo", "--out", "ro/new.toml"])
        .current_dir(d)
        .output()
        .unwrap();
    assert_ne!(out.status.code(), Some(0));
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o755)).unwrap();
}

/// The real user id of this process (from `/proc/self/status`).
fn real_uid() -> u32 {
    fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .and_then(|l| l.split_whitespace().nth(1).map(str::to_string))
        })
        .and_then(|u| u.parse().ok())
        .unwrap_or(u32::MAX)
}
