//! Bounded resources: memory estimated before anything large is allocated, and the time budget
//! of `plan` shared by every phase.
//!
//! The estimate counts the large tables of a command, per AU: the grid (axial coordinates), the
//! loss map, the planning graph (nodes and six moves per AU and speed), the planner's graph and
//! tables, and the output text held in memory before it is written. Each crate publishes the
//! figures of what it allocates (`HexGrid::BYTES_PER_AU`, `trackplan::memory`,
//! `trackplan::planner::memory`, the bytes per AU of each output format); this module adds them
//! up and refuses. Measured peak resident memory stayed below the estimate (`plan` on 1.54
//! million AUs: 1.49 GB measured, 2.7 GiB estimated; see the README, "Exit codes, outputs and
//! limits"). The limit is `--max-memory` if given, else the memory the machine has available
//! (`MemAvailable` in `/proc/meminfo`, or the cgroup's remaining limit if lower).

use std::time::{Duration, Instant};

use anyhow::Result;

use trackplan::hex::HexGrid;
use trackplan::memory::{self as domain, COVERAGE_CSV_BYTES_PER_AU, COVERAGE_JSON_BYTES_PER_AU};
use trackplan::planner::memory::{self as planner, LP_BYTES_PER_AU};
use trackplan::scenario::Scenario;

use super::exit::limit;
use super::files::bad;

/// Fixed overhead of the process (code, thread stacks, the rendered picture), bytes.
const BASE_BYTES: u64 = 64 << 20;

/// What a command keeps in memory at its peak.
#[derive(Clone, Copy, Debug, Default)]
pub struct Work {
    /// The loss map is computed.
    pub coverage: bool,
    /// The planning graph is built.
    pub instance: bool,
    /// The planner runs on it.
    pub plan: bool,
    /// Output text, bytes per AU, held at once.
    pub text_bytes_per_au: u64,
}

/// Output text per AU of a coverage file with extension `ext`.
pub fn coverage_text_per_au(ext: &str) -> u64 {
    if ext == "json" {
        COVERAGE_JSON_BYTES_PER_AU
    } else {
        COVERAGE_CSV_BYTES_PER_AU
    }
}

/// Output text per AU of the instance JSON.
pub const INSTANCE_TEXT_PER_AU: u64 = trackplan::instance_file::JSON_BYTES_PER_AU;
/// Output text per AU of one LP model.
pub const LP_TEXT_PER_AU: u64 = LP_BYTES_PER_AU;
/// Output text per AU of an SVG map.
pub const SVG_TEXT_PER_AU: u64 = trackplan::render::SVG_BYTES_PER_CELL;

/// Number of AUs of a scenario's grid (at least; without building it).
pub fn au_count(sc: &Scenario) -> u64 {
    domain::au_count(sc)
}

/// The estimate: total bytes and its parts.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// AUs of the grid.
    pub aus: u64,
    /// Named parts, bytes.
    pub parts: Vec<(&'static str, u64)>,
}

impl Estimate {
    /// Total bytes.
    pub fn total(&self) -> u64 {
        BASE_BYTES + self.parts.iter().map(|p| p.1).sum::<u64>()
    }
}

/// Estimates the peak memory of `work` on `aus` AUs at one altitude and one speed.
pub fn estimate(aus: u64, work: Work) -> Estimate {
    estimate_flight(aus, 1, 1, work)
}

/// Estimates the peak memory of `work` on `aus` AUs flown on `layers` altitude layers at `speeds`
/// speeds: a node per AU and layer, a move per neighbour and speed, and two vertical moves per
/// node between layers.
pub fn estimate_flight(aus: u64, layers: u64, speeds: u64, work: Work) -> Estimate {
    let layers = layers.max(1);
    let speeds = speeds.max(1);
    let nodes = aus * layers;
    let moves = nodes * domain::moves_per_node(layers, speeds);
    let mut parts = vec![("grid", aus * HexGrid::BYTES_PER_AU)];
    if work.coverage {
        parts.push(("loss map", domain::loss_map_bytes(nodes)));
    }
    if work.instance {
        parts.push(("planning graph", domain::planning_graph_bytes(nodes, moves)));
    }
    if work.plan {
        parts.extend(planner::estimate_bytes(
            nodes,
            moves,
            layers > 1 || speeds > 1,
        ));
    }
    if work.text_bytes_per_au > 0 {
        parts.push(("output text", nodes * work.text_bytes_per_au));
    }
    Estimate { aus, parts }
}

/// Parses `--max-memory`: bytes, or a number with K, M, G or T (powers of 1024, an optional `iB`
/// or `B`), e.g. `512M`, `16G`, `1.5GiB`.
pub fn parse_size(text: &str) -> Result<u64> {
    let t = text.trim();
    let err = || {
        bad(format!(
            "--max-memory {text}: give a size such as 512M, 16G or 2000000000 (bytes)"
        ))
    };
    let upper = t.to_ascii_uppercase();
    let body = upper
        .strip_suffix("IB")
        .or_else(|| upper.strip_suffix('B'))
        .unwrap_or(&upper);
    let (number, scale) = match body.chars().last() {
        Some('K') => (&body[..body.len() - 1], 1u64 << 10),
        Some('M') => (&body[..body.len() - 1], 1 << 20),
        Some('G') => (&body[..body.len() - 1], 1 << 30),
        Some('T') => (&body[..body.len() - 1], 1 << 40),
        _ => (body, 1),
    };
    let v: f64 = number.trim().parse().map_err(|_| err())?;
    if !v.is_finite() || v <= 0.0 || v * scale as f64 > 1.0e18 {
        return Err(err());
    }
    Ok((v * scale as f64) as u64)
}

/// The machine's available memory, bytes, and where the figure comes from.
pub fn available_memory() -> Option<(u64, &'static str)> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kib: u64 = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    let mut best = (kib * 1024, "MemAvailable in /proc/meminfo");
    // A cgroup (v2) limit below that is the real ceiling.
    let read_u64 = |p: &str| {
        std::fs::read_to_string(p)
            .ok()
            .and_then(|t| t.trim().parse::<u64>().ok())
    };
    if let (Some(max), Some(current)) = (
        read_u64("/sys/fs/cgroup/memory.max"),
        read_u64("/sys/fs/cgroup/memory.current"),
    ) {
        let left = max.saturating_sub(current);
        if left < best.0 {
            best = (left, "the cgroup's memory.max less memory.current");
        }
    }
    Some(best)
}

/// A size for messages: `13.2 GiB`, `640 MiB`.
pub fn human(bytes: u64) -> String {
    let b = bytes as f64;
    if b >= (1u64 << 30) as f64 {
        format!("{:.1} GiB", b / (1u64 << 30) as f64)
    } else {
        format!("{:.0} MiB", (b / (1u64 << 20) as f64).ceil())
    }
}

/// Refuses (a resource-limit error) work whose estimate exceeds the limit: `--max-memory`, else the
/// available memory. Without either figure (no `/proc/meminfo`), nothing is refused.
pub fn check_memory(what: &str, est: &Estimate, max_memory: Option<u64>) -> Result<()> {
    let total = est.total();
    let (limit_bytes, source) = match max_memory {
        Some(m) => (m, "--max-memory".to_string()),
        None => match available_memory() {
            Some((m, src)) => (m, src.to_string()),
            None => return Ok(()),
        },
    };
    if total <= limit_bytes {
        return Ok(());
    }
    let parts: Vec<String> = est
        .parts
        .iter()
        .map(|(n, b)| format!("{n} {}", human(*b)))
        .collect();
    let available = match available_memory() {
        Some((m, src)) => format!("; {} available ({src})", human(m)),
        None => String::new(),
    };
    Err(limit(format!(
        "{what} would need about {} of memory for {} AUs ({}), more than the limit of {} ({source}){available}; \
         use a larger area.au_radius_m or a smaller area, or raise the limit with --max-memory {}",
        human(total),
        est.aus,
        parts.join(", "),
        human(limit_bytes),
        human(total.saturating_mul(11) / 10).replace(' ', "").replace("GiB", "G").replace("MiB", "M"),
    )))
}

/// The time budget of one command, shared by its phases (preprocessing included).
#[derive(Clone, Copy, Debug)]
pub struct Deadline {
    start: Instant,
    budget: Option<Duration>,
}

impl Deadline {
    /// A budget of `ms` milliseconds from now; `None`: no limit.
    pub fn new(ms: Option<u64>) -> Deadline {
        Deadline {
            start: Instant::now(),
            budget: ms.map(Duration::from_millis),
        }
    }

    /// The instant the budget runs out, if any.
    pub fn at(&self) -> Option<Instant> {
        self.budget.map(|b| self.start + b)
    }

    /// Milliseconds left (at least 1, so that a solver given it still returns its first path).
    pub fn remaining_ms(&self) -> Option<u64> {
        self.budget
            .map(|b| (b.saturating_sub(self.start.elapsed()).as_millis() as u64).max(1))
    }

    /// Whether the budget has run out.
    pub fn passed(&self) -> bool {
        self.at().is_some_and(|t| Instant::now() > t)
    }

    /// Milliseconds since the start.
    pub fn elapsed_ms(&self) -> u64 {
        self.start.elapsed().as_millis() as u64
    }

    /// The resource-limit error of a budget that ran out during `phase`.
    pub fn ran_out(&self, phase: &str) -> anyhow::Error {
        limit(format!(
            "the time budget of {} ms ran out while {phase} (after {} ms), before the planner could start; \
             raise --budget-ms (0: no time limit)",
            self.budget.map(|b| b.as_millis()).unwrap_or(0),
            self.elapsed_ms()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_with_binary_suffixes() {
        assert_eq!(parse_size("512M").unwrap(), 512 << 20);
        assert_eq!(parse_size("16g").unwrap(), 16 << 30);
        assert_eq!(parse_size("1.5GiB").unwrap(), 3 << 29);
        assert_eq!(parse_size("2000").unwrap(), 2000);
        for bad in ["", "-1G", "0", "x", "nanG", "1e30"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn estimates_grow_with_the_work() {
        let cov = estimate(
            1_000_000,
            Work {
                coverage: true,
                ..Work::default()
            },
        )
        .total();
        let plan = estimate(
            1_000_000,
            Work {
                coverage: true,
                instance: true,
                plan: true,
                text_bytes_per_au: 0,
            },
        )
        .total();
        assert!(plan > cov && cov > BASE_BYTES);
        let work = Work {
            coverage: true,
            instance: true,
            plan: true,
            text_bytes_per_au: 0,
        };
        // one layer and one speed is the 2-D estimate; four layers at three speeds far more
        assert_eq!(estimate_flight(1_000_000, 1, 1, work).total(), plan);
        assert!(estimate_flight(1_000_000, 4, 3, work).total() > 10 * plan);
    }
}
