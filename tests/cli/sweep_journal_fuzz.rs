//! A bounded mutation fuzz of the sweep's journal parser (`trackplan::sweep::parse_journal`), on
//! stable Rust: the seed corpus in `tests/sweep_journal_corpus/` (journals of a real 1 km sweep:
//! optimal, infeasible and budget rows, with and without solve times, cut lines, cut heads,
//! repeated rows) is mutated by a deterministic generator, and every input must either be refused
//! with an error or give rows that an independent oracle, written here from the rules and not from
//! the parser, accepts.
//!
//! The default run is 100,000 inputs (about 3 s); a longer run:
//!
//! ```text
//! TRACKPLAN_FUZZ_INPUTS=2000000 TRACKPLAN_FUZZ_SEED=7 cargo test --release --test cli sweep_journal_fuzz -- --nocapture
//! ```

use std::collections::{BTreeMap, HashSet};
use std::path::PathBuf;

use trackplan::sweep::{
    fingerprint, layout_seed, parse_journal, LayoutKey, RowCheck, RunRow, SweepSpec,
};

/// The sweep of the corpus: `sweep km.toml --bs 5,25 --runs 3 --delta 0.5,0.9` (seed 1) on the
/// demo's radio over 1 km x 1 km, a = 5 m, 10 m/s.
fn corpus_spec() -> SweepSpec {
    SweepSpec {
        station_counts: vec![5, 25],
        deltas: vec![0.5, 0.9],
        runs: 3,
        seed: 1,
    }
}

const MOVE_M: f64 = 8.660_254_037_844_386; // 5 sqrt(3)
const SPEED: f64 = 10.0;

/// The corpus journals' fingerprint.
fn corpus_fingerprint() -> u64 {
    fingerprint("journal fuzz corpus")
}

fn corpus() -> Vec<(String, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/sweep_journal_corpus");
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .expect("the seed corpus")
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    assert!(files.len() >= 6, "seed corpus incomplete: {files:?}");
    files
}

/// SplitMix64 (Steele, Lea, Flood 2014): a small deterministic generator.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Field values that parsers get wrong: empty, special floats, overflow, values of other cells.
const TOKENS: &[&str] = &[
    "",
    "0",
    "-0",
    "1",
    "-1",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "infinity",
    "1e309",
    "-1e-320",
    "18446744073709551615",
    "18446744073709551616",
    "0.15",
    "0.5",
    "0.9",
    "0.50000",
    "5e-1",
    "optimal",
    "infeasible",
    "budget",
    "OPTIMAL",
    " 5",
    "5 ",
    "45",
    "181",
    "182",
    "0.999999",
    "1.000001",
    "1567.506",
    "1567.507",
    "156.751",
    "2442.192",
    "+5",
    "0x10",
    "25",
    "3",
    "2",
    "15212506146343009075",
    "10980608030883503142",
    "\u{feff}5",
    "0.5000000001",
    "0.8999999999",
    "2442.1925",
    "0.900000000",
    "é",
];

const BYTES: &[u8] = b",\n\r0123456789.-+e#\x00\xff\xc3 ";

/// One mutation of `input` (which may draw on `other`, another corpus entry).
fn mutate(rng: &mut Rng, input: &mut Vec<u8>, other: &[u8]) {
    let len = input.len();
    match rng.below(9) {
        0 if len > 0 => {
            let k = rng.below(len);
            input[k] ^= 1 << rng.below(8);
        }
        1 if len > 0 => {
            let k = rng.below(len);
            input[k] = BYTES[rng.below(BYTES.len())];
        }
        2 if len > 0 => {
            let a = rng.below(len);
            let b = (a + 1 + rng.below(16)).min(len);
            input.drain(a..b);
        }
        3 => {
            let k = rng.below(len + 1);
            input.insert(k, BYTES[rng.below(BYTES.len())]);
        }
        4 => input.truncate(rng.below(len + 1)),
        5 | 6 => {
            // Replace one comma-separated field of one line by a token.
            let text = String::from_utf8_lossy(input).into_owned();
            let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
            let l = rng.below(lines.len());
            let mut fields: Vec<String> = lines[l].split(',').map(str::to_string).collect();
            let f = rng.below(fields.len());
            fields[f] = TOKENS[rng.below(TOKENS.len())].to_string();
            lines[l] = fields.join(",");
            *input = lines.join("\n").into_bytes();
        }
        7 => {
            // Repeat, swap or drop whole lines.
            let text = String::from_utf8_lossy(input).into_owned();
            let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
            let (a, b) = (rng.below(lines.len()), rng.below(lines.len()));
            match rng.below(3) {
                0 => {
                    let copy = lines[a].clone();
                    lines.insert(b, copy);
                }
                1 => lines.swap(a, b),
                _ => {
                    lines.remove(a);
                }
            }
            *input = lines.join("\n").into_bytes();
        }
        _ => {
            // Splice: a line of another journal.
            let other = String::from_utf8_lossy(other).into_owned();
            let theirs: Vec<&str> = other.split('\n').collect();
            let text = String::from_utf8_lossy(input).into_owned();
            let mut lines: Vec<String> = text.split('\n').map(str::to_string).collect();
            let at = rng.below(lines.len() + 1);
            lines.insert(at, theirs[rng.below(theirs.len())].to_string());
            *input = lines.join("\n").into_bytes();
        }
    }
}

/// The oracle: what an accepted row must be, checked from the rules (not from the parser).
fn oracle(row: &RunRow) -> Result<(), String> {
    let spec = corpus_spec();
    let pos = spec
        .station_counts
        .iter()
        .position(|&b| b == row.bs)
        .ok_or("bs outside the grid")?;
    let _ = pos;
    if row.run >= spec.runs {
        return Err("run outside the grid".into());
    }
    if !spec
        .deltas
        .iter()
        .any(|d| d.to_bits() == row.delta.to_bits())
    {
        return Err(format!("delta {} outside the grid", row.delta));
    }
    if row.seed
        != layout_seed(
            spec.seed,
            LayoutKey {
                bs: row.bs,
                run: row.run,
            },
        )
    {
        return Err("wrong seed".into());
    }
    let path = [
        row.hops.is_some(),
        row.length_m.is_some(),
        row.delay_s.is_some(),
        row.delivery_ratio.is_some(),
    ];
    match row.status.as_str() {
        "optimal" if path != [true; 4] => return Err("optimal without a whole path".into()),
        "infeasible" if path != [false; 4] => return Err("infeasible with a path".into()),
        "budget" if path != [true; 4] && path != [false; 4] => {
            return Err("budget with part of a path".into())
        }
        "optimal" | "infeasible" | "budget" => {}
        other => return Err(format!("status {other}")),
    }
    for v in [
        row.length_m,
        row.delay_s,
        row.delivery_ratio,
        row.shortest_length_m,
        row.solve_ms,
    ]
    .into_iter()
    .flatten()
    {
        if !(v.is_finite() && v.is_sign_positive()) {
            return Err(format!("number {v}"));
        }
    }
    if let (Some(h), Some(l), Some(t), Some(r)) =
        (row.hops, row.length_m, row.delay_s, row.delivery_ratio)
    {
        if h == 0 {
            return Err("0 hops".into());
        }
        if (l - h as f64 * MOVE_M).abs() > 0.0011 {
            return Err(format!("length {l} for {h} hops"));
        }
        if (t - l / SPEED).abs() > 0.0021 {
            return Err(format!("delay {t} for length {l}"));
        }
        if r < row.delta - 2e-6 || r > 1.0 + 2e-6 {
            return Err(format!("ratio {r} at delta {}", row.delta));
        }
        if let Some(s) = row.shortest_length_m {
            if l < s - 0.0011 {
                return Err("shorter than the shortest".into());
            }
        }
        match row.lower_bound_hops {
            Some(lb) if lb > h => return Err("bound above the hops".into()),
            Some(lb) if row.status == "optimal" && lb != h => {
                return Err("optimal below its bound".into())
            }
            None if row.status == "optimal" => return Err("optimal without bound".into()),
            _ => {}
        }
    }
    if let Some(s) = row.shortest_length_m {
        let moves = (s / MOVE_M).round();
        if (s - moves * MOVE_M).abs() > 0.0011 {
            return Err("shortest not a whole number of moves".into());
        }
    }
    Ok(())
}

/// Checks one input; returns the outcome's name for the tally.
fn run_one(input: &[u8], check: &RowCheck, fp: u64) -> String {
    let outcome = std::panic::catch_unwind(|| parse_journal(input, fp, check));
    let Ok(result) = outcome else {
        panic!(
            "parse_journal panicked on {:?}",
            String::from_utf8_lossy(input)
        );
    };
    match result {
        Err(e) => {
            let name = format!("{e:?}");
            name.split([' ', '(', '{']).next().unwrap_or("").to_string()
        }
        Ok(j) => {
            let show = || String::from_utf8_lossy(input).into_owned();
            assert!(
                j.keep_len <= input.len(),
                "keep_len past the end: {}",
                show()
            );
            let kept = &input[..j.keep_len];
            assert!(
                kept.is_empty() || kept.ends_with(b"\n"),
                "kept part does not end a line: {}",
                show()
            );
            let text = std::str::from_utf8(kept).expect("kept part is text");
            let lines: HashSet<&str> = text.lines().collect();
            let mut keys = HashSet::new();
            for row in &j.rows {
                if let Err(why) = oracle(row) {
                    panic!(
                        "accepted a row the oracle refuses ({why}): {row:?}\ninput:\n{}",
                        show()
                    );
                }
                assert!(keys.insert(row.key()), "one instance twice: {}", show());
                assert!(
                    lines.iter().any(|l| RunRow::parse(l).as_ref() == Ok(row)),
                    "a row that is not a line of the kept part: {row:?}\n{}",
                    show()
                );
            }
            // Resuming from the kept part gives the same rows (what the sweep does after a cut).
            let again = parse_journal(kept, fp, check).expect("the kept part parses");
            assert_eq!(
                again.rows,
                j.rows,
                "the kept part gives other rows: {}",
                show()
            );
            if j.rows.is_empty() {
                "Ok(empty)".into()
            } else {
                "Ok(rows)".into()
            }
        }
    }
}

#[test]
fn the_seed_corpus_parses() {
    let check = RowCheck::new(&corpus_spec(), None, (1000.0, 1000.0, 5.0), SPEED);
    let fp = corpus_fingerprint();
    let mut rows = BTreeMap::new();
    for (name, bytes) in corpus() {
        let j = parse_journal(&bytes, fp, &check).unwrap_or_else(|e| panic!("{name}: {e}"));
        for r in &j.rows {
            oracle(r).unwrap_or_else(|e| panic!("{name}: {e}: {r:?}"));
        }
        rows.insert(name, j.rows.len());
    }
    assert_eq!(rows["journal-full.csv"], 12);
    assert_eq!(rows["journal-no-timing.csv"], 12);
    assert_eq!(
        rows["journal-cut.csv"], 5,
        "the half-written last line is dropped"
    );
    assert_eq!(rows["journal-head-only.csv"], 0);
    assert_eq!(rows["journal-head-cut.csv"], 0);
    assert_eq!(
        rows["journal-shuffled.csv"], 6,
        "an identical repeat is kept once"
    );
    // Every corpus row passes the oracle, and the oracle refuses what the parser refuses on a
    // sample of hand-made lies.
    let good = "5,0,15212506146343009075,0.5,optimal,282,2442.192,244.219,0.500000,1567.506,282,";
    for lie in [
        "5,0,15212506146343009075,0.15,optimal,282,2442.192,244.219,0.500000,1567.506,282,",
        "5,0,15212506146343009075,0.5,infeasible,282,2442.192,244.219,0.500000,1567.506,282,",
        "5,0,15212506146343009075,0.5,optimal,283,2442.192,244.219,0.500000,1567.506,283,",
        "5,0,15212506146343009076,0.5,optimal,282,2442.192,244.219,0.500000,1567.506,282,",
    ] {
        let row = RunRow::parse(lie).unwrap();
        assert!(oracle(&row).is_err() && check.check(&row).is_err(), "{lie}");
    }
    assert!(oracle(&RunRow::parse(good).unwrap()).is_ok());
}

#[test]
fn mutated_journals_never_panic_and_never_lie() {
    let inputs: usize = std::env::var("TRACKPLAN_FUZZ_INPUTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100_000);
    let seed: u64 = std::env::var("TRACKPLAN_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let check = RowCheck::new(&corpus_spec(), None, (1000.0, 1000.0, 5.0), SPEED);
    let fp = corpus_fingerprint();
    let corpus = corpus();
    let mut rng = Rng(seed);
    let mut tally: BTreeMap<String, usize> = BTreeMap::new();
    for _ in 0..inputs {
        let (_, base) = &corpus[rng.below(corpus.len())];
        let (_, other) = &corpus[rng.below(corpus.len())];
        let mut input = base.clone();
        for _ in 0..1 + rng.below(4) {
            mutate(&mut rng, &mut input, other);
        }
        *tally.entry(run_one(&input, &check, fp)).or_default() += 1;
    }
    eprintln!("journal fuzz: {inputs} inputs (seed {seed}): {tally:?}");
    // The mutations reach both sides: accepted journals with rows, and refusals of several kinds.
    if inputs >= 10_000 {
        assert!(
            tally.get("Ok(rows)").copied().unwrap_or(0) > inputs / 20,
            "{tally:?}"
        );
        for kind in ["BadRow", "BadLine", "NoHeader", "Foreign"] {
            assert!(tally.contains_key(kind), "no {kind} among {tally:?}");
        }
    }
}
