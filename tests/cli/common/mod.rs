//! Harness of the command-line tests: runs the real `trackplan` binary and checks that it never
//! panics, whatever it is given.

#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The binary under test, built by Cargo for the integration tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_trackplan");

/// The root of the repository (the root package's manifest folder).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What a run of the binary gave.
#[derive(Debug)]
pub struct Output {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Longest a single run of the binary may take before the test fails (every command of these tests
/// finishes in well under a second; the limit only turns a hang into a failure).
pub const TIMEOUT: Duration = Duration::from_secs(60);

/// Runs `trackplan ARGS` in the folder `dir` and returns (exit code, stdout, stderr).
///
/// Fails the test if the process was killed by a signal, ran longer than [`TIMEOUT`] (it is then
/// killed), or if stderr mentions a panic.
pub fn run_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {BIN}: {e}"));
    // Drain both pipes on their own threads, so that a full pipe cannot block the child.
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            let _ = pipe.read_to_end(&mut buf);
            buf
        })
    };
    let out_thread = drain(Box::new(child.stdout.take().expect("stdout")));
    let err_thread = drain(Box::new(child.stderr.take().expect("stderr")));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("cannot wait for trackplan") {
            break status;
        }
        if start.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("trackplan {args:?} ran longer than {TIMEOUT:?} and was killed");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let stdout = String::from_utf8_lossy(&out_thread.join().unwrap()).into_owned();
    let stderr = String::from_utf8_lossy(&err_thread.join().unwrap()).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "trackplan {args:?} panicked:\n{stderr}"
    );
    let code = status
        .code()
        .unwrap_or_else(|| panic!("trackplan {args:?} was killed by a signal:\n{stderr}"));
    (code, stdout, stderr)
}

/// Runs `trackplan ARGS` in the repository root.
pub fn run(args: &[&str]) -> (i32, String, String) {
    run_in(&repo_root(), args)
}

/// Runs in `dir` and requires exit code 0; returns (stdout, stderr).
pub fn ok_in(dir: &Path, args: &[&str]) -> (String, String) {
    let (code, stdout, stderr) = run_in(dir, args);
    assert_eq!(code, 0, "trackplan {args:?} failed:\n{stderr}");
    (stdout, stderr)
}

/// Runs in `dir` and requires exit code 2 (bad input) with every one of `needles` in stderr;
/// returns stderr.
pub fn bad_in(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let (code, _stdout, stderr) = run_in(dir, args);
    assert_eq!(
        code, 2,
        "trackplan {args:?}: expected exit code 2, stderr:\n{stderr}"
    );
    for n in needles {
        assert!(
            stderr.contains(n),
            "trackplan {args:?}: stderr does not name {n:?}:\n{stderr}"
        );
    }
    stderr
}

/// Runs [`bad_in`] on each `(args, needles)` case in turn, in `dir`.
pub fn bad_cases_in(dir: &Path, cases: &[(&[&str], &[&str])]) {
    for (args, needles) in cases {
        bad_in(dir, args, needles);
    }
}

/// A fresh temporary folder (removed when dropped).
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("cannot create a temporary folder")
}

/// The names of the entries of a folder, sorted.
pub fn list_dir(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Reads a file as bytes, failing the test with the path if it cannot.
pub fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// Reads a file as text.
pub fn read_text(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// Parses a JSON file.
pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&read_text(path))
        .unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// The PNG signature.
pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

/// Width and height of a PNG from its IHDR chunk (which the format requires to come first), after
/// checking the signature and the chunk type.
pub fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
    assert_eq!(bytes[..8], PNG_SIGNATURE, "not a PNG signature");
    let ihdr_len = u32::from_be_bytes(bytes[8..12].try_into().unwrap());
    assert_eq!(ihdr_len, 13, "IHDR length");
    assert_eq!(&bytes[12..16], b"IHDR", "first chunk is not IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    // The file must also end with the IEND chunk (a truncated file would not).
    assert_eq!(
        &bytes[bytes.len() - 8..bytes.len() - 4],
        b"IEND",
        "no IEND chunk at the end"
    );
    (w, h)
}

/// The six axial offsets of the hexagonal neighbours.
pub const HEX_OFFSETS: [(i64, i64); 6] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)];

/// Hex distance between two axial coordinates.
pub fn hex_distance(a: (i64, i64), b: (i64, i64)) -> i64 {
    let (dq, dr) = (a.0 - b.0, a.1 - b.1);
    (dq.abs() + dr.abs() + (dq + dr).abs()) / 2
}

/// One row of a coverage CSV.
#[derive(Clone, Debug)]
pub struct CoverageRow {
    pub id: u64,
    pub q: i64,
    pub r: i64,
    pub x_m: f64,
    pub y_m: f64,
    pub serving_bs: usize,
    pub rx_power_dbm: f64,
    pub sinr_db: f64,
    pub mcs: Option<usize>,
    pub ber: f64,
    pub frame_success: f64,
    pub p_loss: f64,
}

/// The header the coverage CSV must have.
pub const COVERAGE_HEADER: &str =
    "id,q,r,x_m,y_m,serving_bs,rx_power_dbm,sinr_db,mcs,ber,frame_success,p_loss";

/// Parses a coverage CSV (after checking its header), failing the test on a malformed row.
pub fn parse_coverage_csv(text: &str) -> Vec<CoverageRow> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(COVERAGE_HEADER), "coverage header");
    lines
        .enumerate()
        .map(|(k, line)| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 12, "row {}: {line:?}", k + 2);
            let num = |i: usize| -> f64 {
                f[i].parse()
                    .unwrap_or_else(|e| panic!("row {} column {i} {:?}: {e}", k + 2, f[i]))
            };
            CoverageRow {
                id: f[0].parse().unwrap(),
                q: f[1].parse().unwrap(),
                r: f[2].parse().unwrap(),
                x_m: num(3),
                y_m: num(4),
                serving_bs: f[5].parse().unwrap(),
                rx_power_dbm: num(6),
                sinr_db: num(7),
                mcs: if f[8].is_empty() {
                    None
                } else {
                    Some(f[8].parse().unwrap())
                },
                ber: num(9),
                frame_success: num(10),
                p_loss: num(11),
            }
        })
        .collect()
}

/// The AU whose centre is nearest to (x, y): on a hexagonal grid, the one that contains the point.
pub fn nearest_au(rows: &[CoverageRow], x: f64, y: f64) -> &CoverageRow {
    rows.iter()
        .min_by(|a, b| {
            let da = (a.x_m - x).powi(2) + (a.y_m - y).powi(2);
            let db = (b.x_m - x).powi(2) + (b.y_m - y).powi(2);
            da.total_cmp(&db)
        })
        .expect("no AU")
}

/// Whether the tests run under continuous integration (`CI=true`, or any value but `false`/`0`),
/// where every external tool a test needs must be there.
pub fn under_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0")
}

/// Whether `what` (a tool, a Python module, a capability such as making device nodes) is
/// available: `true` when it is. When it is not, under CI ([`under_ci`]) the test fails here
/// naming it and `how` (how to install it); elsewhere it says "skipped" on stderr and the caller
/// returns.
pub fn require(what: &str, available: bool, how: &str) -> bool {
    if available {
        return true;
    }
    assert!(
        !under_ci(),
        "CI=true and {what} is missing ({how}): a test under CI does not skip"
    );
    eprintln!("skipped: {what} is missing ({how})");
    false
}

/// The first executable file called `name` in a folder of `PATH`.
pub fn find_tool(name: &str) -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| {
            std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        })
}

/// [`require`] for an executable on `PATH`: `true` when `name` is there; missing, the test fails
/// under CI and is skipped (with a note on stderr) elsewhere.
pub fn require_tool(name: &str) -> bool {
    require(
        &format!("the tool `{name}`"),
        find_tool(name).is_some(),
        "install it, or run without CI=true to skip this test",
    )
}

/// Whether `python3` can import `module`.
pub fn has_python_module(module: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// [`require`] for a Python module.
pub fn require_python_module(module: &str) -> bool {
    require(
        &format!("the Python module `{module}`"),
        has_python_module(module),
        &format!("pip install {module}"),
    )
}

pub mod server;

/// The `city` preset's text (`au_radius_m` coarsened to `a`) rewritten as a scenario of two
/// networks: the city's LTE as `lte`, and a WiFi network of 40 random stations as `wifi`.
pub fn lte_and_wifi(city: &str, a: &str) -> String {
    let text = city.replacen("au_radius_m = 10.0", &format!("au_radius_m = {a}"), 1);
    let (radio_at, mission_at, stations_at) = (
        text.find("[radio]\n").expect("the city has [radio]"),
        text.find("[mission]").expect("the city has [mission]"),
        text.find("[stations]\n").expect("the city has [stations]"),
    );
    let radio = &text[radio_at + "[radio]\n".len()..mission_at];
    let stations = text[stations_at + "[stations]\n".len()..]
        .replace("[stations.sectors]", "[networks.stations.sectors]")
        .replace("[[stations.list]]", "[[networks.stations.list]]");
    format!(
        "{}{}[[networks]]\nname = \"lte\"\n[networks.radio]\n{radio}[networks.stations]\n{stations}\n\
         [[networks]]\nname = \"wifi\"\n[networks.radio]\nfrequency_hz = 2.4e9\n\
         [networks.stations]\nantenna_gain_dbi = 0.0\nrandom = {{ count = 40, seed = 3 }}\n",
        &text[..radio_at],
        &text[mission_at..stations_at],
    )
}
