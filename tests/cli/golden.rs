//! Golden-output regression test: runs the real `trackplan` binary on a fixed set of cases and
//! compares the SHA-256 of every file it writes with `tests/golden/manifest.txt`.
//!
//! Each case runs in its own folder of a temporary directory; every file found there afterwards
//! is hashed as `<case>/<relative path>`. Standard output is pinned only where it is the product
//! (`scenario` prints the TOML); elsewhere it carries solve times and is not compared. Plans and
//! sweeps run with `--no-timing`, so that no file holds a measured time.
//!
//! A failure lists every file whose hash changed, every pinned file that was not written and
//! every written file that is not pinned, and keeps the outputs (the folder is named in the
//! message) so that they can be compared with those of the previous version.
//!
//! **Bless mode.** When an output changes on purpose, rewrite the manifest with
//!
//! ```text
//! TRACKPLAN_BLESS=1 cargo test --release --test cli golden
//! ```
//!
//! and review the diff of `tests/golden/manifest.txt` (it names exactly the files that changed)
//! before committing it. See also `tests/golden/README.md`.

use crate::common;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use common::*;
use sha2::{Digest, Sha256};

/// Environment variable that switches the test to rewriting the manifest.
const BLESS_VAR: &str = "TRACKPLAN_BLESS";

/// The manifest: one line `<case>/<file> <sha256>` per pinned file, sorted.
fn manifest_path() -> PathBuf {
    repo_root().join("tests/golden/manifest.txt")
}

/// The scenario with a `[geo]` origin (input of the `geo` case).
fn geo_scenario() -> String {
    repo_root()
        .join("tests/golden/geo.toml")
        .display()
        .to_string()
}

/// One command of a case and, if its standard output is pinned, the file it is saved to.
struct Step {
    args: Vec<String>,
    stdout_to: Option<&'static str>,
}

/// A named case: commands run in turn in one fresh folder.
struct Case {
    name: String,
    steps: Vec<Step>,
}

impl Case {
    fn new(name: impl Into<String>) -> Self {
        Case {
            name: name.into(),
            steps: Vec::new(),
        }
    }

    /// Adds `trackplan ARGS`; its files are pinned, its standard output is not.
    fn run(mut self, args: &[&str]) -> Self {
        self.steps.push(Step {
            args: args.iter().map(|s| s.to_string()).collect(),
            stdout_to: None,
        });
        self
    }

    /// Adds `trackplan ARGS` and pins its standard output as the file `file`.
    fn stdout(mut self, args: &[&str], file: &'static str) -> Self {
        self.steps.push(Step {
            args: args.iter().map(|s| s.to_string()).collect(),
            stdout_to: Some(file),
        });
        self
    }
}

/// Planner instances of the bench (`trackplan bench --only planner`: presets paper and demo on the
/// 250 m grid, 5-35 stations, seeds from 0, deltas 0.1-0.9): (preset, stations, seed, delta).
/// On `paper` every threshold is met by the shortest path; the `demo` ones include planned paths
/// of 145, 110 and 75 hops (shortest: 45) and one that meets delta with another path of the
/// shortest length.
const PLAN_INSTANCES: &[(&str, &str, &str, &str)] = &[
    ("paper", "5", "0", "0.1"),
    ("paper", "15", "1", "0.5"),
    ("paper", "25", "2", "0.9"),
    ("paper", "35", "0", "0.5"),
    ("demo", "5", "0", "0.1"),
    ("demo", "5", "0", "0.5"),
    ("demo", "5", "0", "0.9"),
    ("demo", "5", "3", "0.9"),
    ("demo", "15", "0", "0.9"),
    ("demo", "15", "3", "0.5"),
    ("demo", "25", "0", "0.9"),
    ("demo", "35", "3", "0.1"),
];

/// Every case, in order.
fn cases() -> Vec<Case> {
    let geo = geo_scenario();
    let mut cases = Vec::new();

    cases.push(Case::new("demo").run(&["demo", "--out", "out"]));

    for preset in ["paper", "demo"] {
        cases.push(
            Case::new(format!("scenario-{preset}"))
                .stdout(&["scenario", "--preset", preset], "scenario.toml"),
        );
    }

    for preset in ["paper", "demo"] {
        let p = ["--preset", preset];
        cases.push(
            Case::new(format!("coverage-{preset}"))
                .run(
                    &[
                        &["coverage"],
                        &p[..],
                        &["--out", "coverage.csv", "--map", "sinr.png"],
                    ]
                    .concat(),
                )
                .run(
                    &[
                        &["coverage"],
                        &p[..],
                        &["--out", "coverage.json", "--map", "sinr.svg"],
                    ]
                    .concat(),
                )
                .run(
                    &[
                        &["coverage"],
                        &p[..],
                        &["--bs", "5", "--seed", "3", "--out", "bs5.csv"],
                        &["--map-value", "loss", "--map", "bs5-loss.png"],
                    ]
                    .concat(),
                ),
        );
    }

    for (k, &(preset, bs, seed, delta)) in PLAN_INSTANCES.iter().enumerate() {
        // PNG and SVG maps in turn, so that both renderers are pinned on either preset.
        let map = if k % 2 == 0 { "map.png" } else { "map.svg" };
        cases.push(
            Case::new(format!("plan-{preset}-bs{bs}-s{seed}-d{delta}")).run(&[
                "plan",
                "--preset",
                preset,
                "--bs",
                bs,
                "--seed",
                seed,
                "--delta",
                delta,
                "--no-timing",
                "--out",
                "plan.json",
                "--map",
                map,
            ]),
        );
    }
    // Beyond the bench's instances: an infeasible plan (delta = 1 with coverage holes), a loss
    // map, and a simulated flight.
    cases.push(Case::new("plan-demo-bs5-s0-d1.0-infeasible").run(&[
        "plan",
        "--preset",
        "demo",
        "--bs",
        "5",
        "--seed",
        "0",
        "--delta",
        "1.0",
        "--no-timing",
        "--out",
        "plan.json",
        "--map",
        "map.svg",
    ]));
    cases.push(Case::new("plan-demo-bs5-s1-d0.7-loss-simulate").run(&[
        "plan",
        "--preset",
        "demo",
        "--bs",
        "5",
        "--seed",
        "1",
        "--delta",
        "0.7",
        "--simulate",
        "200",
        "--sim-seed",
        "5",
        "--no-timing",
        "--out",
        "plan.json",
        "--map-value",
        "loss",
        "--map",
        "map.png",
    ]));

    // Small but real sweeps; the demo one also exercises the A..B:STEP syntax.
    cases.push(Case::new("sweep-paper").run(&[
        "sweep",
        "--preset",
        "paper",
        "--bs",
        "5,15,25",
        "--runs",
        "2",
        "--delta",
        "0.1,0.5,0.9",
        "--no-timing",
        "--out",
        "out",
    ]));
    cases.push(Case::new("sweep-demo").run(&[
        "sweep",
        "--preset",
        "demo",
        "--bs",
        "5..35:15",
        "--runs",
        "3",
        "--delta",
        "0.1..0.9:0.4",
        "--seed",
        "2",
        "--no-timing",
        "--out",
        "out",
    ]));

    // The instance and both ILPs, and a plan made from the written instance.
    for preset in ["paper", "demo"] {
        cases.push(
            Case::new(format!("export-{preset}"))
                .run(&[
                    "export",
                    "--preset",
                    preset,
                    "--bs",
                    "15",
                    "--seed",
                    "3",
                    "--delta",
                    "0.5",
                    "--instance",
                    "instance.json",
                    "--lp",
                    "model.lp",
                    "--lp-paper",
                    "paper.lp",
                ])
                .run(&[
                    "plan",
                    "--instance",
                    "instance.json",
                    "--no-timing",
                    "--out",
                    "plan.json",
                ]),
        );
    }

    // Mission files: a scenario with a [geo] table, and a preset with --origin.
    let mut geo_case = Case::new("geo")
        .stdout(&["scenario", &geo], "scenario.toml")
        .run(&[
            "plan",
            &geo,
            "--no-timing",
            "--out",
            "plan.json",
            "--map",
            "map.svg",
        ]);
    let mut origin_case = Case::new("geo-origin");
    for ext in ["plan", "waypoints", "kml", "geojson"] {
        let file = format!("mission.{ext}");
        geo_case = geo_case.run(&["plan", &geo, "--export", &file]);
        origin_case = origin_case.run(&[
            "plan",
            "--preset",
            "demo",
            "--bs",
            "5",
            "--seed",
            "4",
            "--delta",
            "0.9",
            "--origin",
            "45.0,10.0",
            "--export",
            &file,
        ]);
    }
    cases.push(geo_case);
    cases.push(origin_case);
    cases
}

/// Lowercase hexadecimal SHA-256 of `bytes`.
fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .fold(String::with_capacity(64), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

/// Every file under `dir` (recursively), as paths relative to `dir` with `/` separators.
fn files_under(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![PathBuf::new()];
    while let Some(rel) = stack.pop() {
        for name in list_dir(&dir.join(&rel)) {
            let rel_child = rel.join(&name);
            let path = dir.join(&rel_child);
            if path.is_dir() {
                stack.push(rel_child);
            } else {
                let parts: Vec<String> = rel_child
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                out.push(parts.join("/"));
            }
        }
    }
    out.sort();
    out
}

/// Runs every case under `root` and returns `<case>/<file>` -> SHA-256.
fn run_cases(root: &Path) -> BTreeMap<String, String> {
    let mut hashes = BTreeMap::new();
    for case in cases() {
        let dir = root.join(&case.name);
        std::fs::create_dir(&dir)
            .unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
        for step in &case.steps {
            let args: Vec<&str> = step.args.iter().map(String::as_str).collect();
            let (stdout, _stderr) = ok_in(&dir, &args);
            if let Some(file) = step.stdout_to {
                let path = dir.join(file);
                assert!(!path.exists(), "{}: {file} written twice", case.name);
                std::fs::write(&path, stdout)
                    .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
            }
        }
        let files = files_under(&dir);
        assert!(!files.is_empty(), "case {} wrote no file", case.name);
        for file in files {
            let hash = sha256_hex(&read(&dir.join(&file)));
            hashes.insert(format!("{}/{file}", case.name), hash);
        }
    }
    hashes
}

/// Parses the manifest: `<case>/<file> <sha256>` per line; blank lines and `#` comments skipped.
fn parse_manifest(text: &str) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (file, hash) = line
            .rsplit_once(' ')
            .unwrap_or_else(|| panic!("manifest line {}: no hash: {line:?}", k + 1));
        assert!(
            hash.len() == 64 && hash.bytes().all(|b| b.is_ascii_hexdigit()),
            "manifest line {}: not a SHA-256: {hash:?}",
            k + 1
        );
        let previous = map.insert(file.to_string(), hash.to_ascii_lowercase());
        assert!(previous.is_none(), "manifest line {}: {file} twice", k + 1);
    }
    map
}

/// The manifest's text for `hashes`.
fn format_manifest(hashes: &BTreeMap<String, String>) -> String {
    let mut text = String::from(
        "# SHA-256 of every file the golden cases write (tests/cli/golden.rs); see tests/golden/README.md.\n\
         # Regenerate with TRACKPLAN_BLESS=1 cargo test --release --test cli golden\n",
    );
    for (file, hash) in hashes {
        let _ = writeln!(text, "{file} {hash}");
    }
    text
}

/// What differs between the pinned and the actual hashes, one line per file (empty if nothing).
fn differences(
    expected: &BTreeMap<String, String>,
    actual: &BTreeMap<String, String>,
) -> Vec<String> {
    let mut lines = Vec::new();
    for (file, want) in expected {
        match actual.get(file) {
            Some(got) if got == want => {}
            Some(got) => lines.push(format!("changed   {file}: pinned {want}, now {got}")),
            None => lines.push(format!("missing   {file}: pinned but not written")),
        }
    }
    for file in actual.keys().filter(|f| !expected.contains_key(*f)) {
        lines.push(format!("unpinned  {file}: written but not in the manifest"));
    }
    lines
}

#[test]
fn outputs_match_the_golden_manifest() {
    let root = tempdir();
    let actual = run_cases(root.path());
    let manifest = manifest_path();

    if std::env::var(BLESS_VAR).is_ok_and(|v| v == "1") {
        std::fs::write(&manifest, format_manifest(&actual))
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", manifest.display()));
        eprintln!(
            "{BLESS_VAR}=1: wrote {} hashes to {}",
            actual.len(),
            manifest.display()
        );
        return;
    }

    let text = std::fs::read_to_string(&manifest).unwrap_or_else(|e| {
        panic!(
            "cannot read {}: {e}; create it with {BLESS_VAR}=1",
            manifest.display()
        )
    });
    let expected = parse_manifest(&text);
    let diff = differences(&expected, &actual);
    if !diff.is_empty() {
        let kept = root.keep();
        panic!(
            "{} golden files differ ({} pinned, {} written; outputs kept in {}):\n{}\n\
             If the change is intended, rerun with {BLESS_VAR}=1 and commit tests/golden/manifest.txt.",
            diff.len(),
            expected.len(),
            actual.len(),
            kept.display(),
            diff.join("\n")
        );
    }
}

/// `sweep` sizes its own thread pool (`--jobs`, default all cores; `RAYON_NUM_THREADS` does not
/// reach it), so the golden run alone would not see a dependence on the thread count: the demo
/// sweep on 1 and on 4 threads must write the same bytes.
#[test]
fn sweep_files_do_not_depend_on_the_thread_count() {
    let root = tempdir();
    let mut files = Vec::new();
    for jobs in ["1", "4"] {
        let out = format!("out-{jobs}");
        ok_in(
            root.path(),
            &[
                "sweep",
                "--preset",
                "demo",
                "--bs",
                "5,15",
                "--runs",
                "3",
                "--delta",
                "0.3,0.9",
                "--no-timing",
                "--jobs",
                jobs,
                "--out",
                &out,
            ],
        );
        let dir = root.path().join(&out);
        let listed = files_under(&dir);
        let contents: Vec<(String, Vec<u8>)> = listed
            .into_iter()
            .map(|f| {
                let bytes = read(&dir.join(&f));
                (f, bytes)
            })
            .collect();
        files.push(contents);
    }
    let names = |v: &[(String, Vec<u8>)]| v.iter().map(|(f, _)| f.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&files[0]),
        names(&files[1]),
        "different files written"
    );
    for ((file, one), (_, four)) in files[0].iter().zip(&files[1]) {
        assert!(one == four, "{file} differs between --jobs 1 and --jobs 4");
    }
}

#[test]
fn manifest_round_trips_and_differences_name_each_file() {
    let mut a = BTreeMap::new();
    a.insert("c/x.json".to_string(), "a".repeat(64));
    a.insert("c/out/y.csv".to_string(), "b".repeat(64));
    assert_eq!(parse_manifest(&format_manifest(&a)), a);
    assert!(differences(&a, &a).is_empty());

    let mut b = a.clone();
    b.insert("c/x.json".to_string(), "c".repeat(64));
    b.remove("c/out/y.csv");
    b.insert("c/z.png".to_string(), "d".repeat(64));
    let diff = differences(&a, &b);
    assert_eq!(diff.len(), 3, "{diff:?}");
    for line in [
        "changed   c/x.json",
        "missing   c/out/y.csv",
        "unpinned  c/z.png",
    ] {
        assert!(diff.iter().any(|d| d.starts_with(line)), "{line}: {diff:?}");
    }

    // The known SHA-256 of "abc" (FIPS 180-2, appendix B.1).
    assert_eq!(
        sha256_hex(b"abc"),
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
    );
}
