//! When the work before the search must give up: a request's deadline and cancel flag, read
//! together by every long pass (the loss maps, the planning graph, dropping dominated moves, the
//! solver's graph).
//!
//! The planner reads the same two things during its search (`trackplan_planner::Budget`); a
//! [`Stop`] is their reading for the passes that come before it, so that a time budget holds from
//! the request's start and a superseded plan stops within one pass's slice of work.

use std::time::{Duration, Instant};

use rayon::prelude::*;
use trackplan_planner::{Budget, CancelFlag};

/// A deadline and a cancel flag, either optional.
#[derive(Clone, Debug, Default)]
pub struct Stop {
    at: Option<Instant>,
    cancel: Option<CancelFlag>,
}

impl Stop {
    /// Never stops.
    pub const NEVER: Stop = Stop {
        at: None,
        cancel: None,
    };

    /// Stops at `at` (if any) or when `cancel` (if any) is raised.
    pub fn new(at: Option<Instant>, cancel: Option<CancelFlag>) -> Stop {
        Stop { at, cancel }
    }

    /// Stops at `at`, if any.
    pub fn at(at: Option<Instant>) -> Stop {
        Stop { at, cancel: None }
    }

    /// The stop of a solver budget counted from `started`: `started + time_ms` and the budget's
    /// cancel flag (a label budget is the search's alone).
    pub fn of_budget(budget: &Budget, started: Instant) -> Stop {
        Stop {
            at: budget.time_ms.map(|ms| started + Duration::from_millis(ms)),
            cancel: budget.cancel.clone(),
        }
    }

    /// Whether the deadline has passed or the flag is raised.
    #[inline]
    pub fn expired(&self) -> bool {
        self.cancelled() || self.at.is_some_and(|t| Instant::now() >= t)
    }

    /// Whether the flag is raised.
    #[inline]
    pub fn cancelled(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelFlag::is_cancelled)
    }

    /// The deadline, if any.
    pub fn deadline(&self) -> Option<Instant> {
        self.at
    }
}

/// Wall time aimed at for one slice of [`par_map_until`]: the stop is read between slices.
const SLICE: Duration = Duration::from_millis(10);

/// `(0..n).map(f)` in parallel (rayon, `init` once per worker and slice), in index order, or
/// `None` once `stop` has expired.
///
/// The indices are taken in slices whose size adapts to about 10 ms of work (from 16 items,
/// doubling or halving, never below 4 items per thread), and the stop is read between slices, so the call returns within about
/// one slice of work after the stop. Each slice is written in place into the result, so a stop
/// costs nothing but the slice running. The result does not depend on the slicing or the thread
/// count as long as `f(k)` depends only on `k` (a scratch from `init` is only scratch).
pub fn par_map_until<T, S>(
    n: usize,
    stop: &Stop,
    init: impl Fn() -> S + Sync + Send,
    f: impl Fn(&mut S, usize) -> T + Sync + Send,
) -> Option<Vec<T>>
where
    T: Send,
{
    let mut out = Vec::with_capacity(n);
    let least = 4 * rayon::current_num_threads();
    let mut slice = 16usize.max(least);
    let mut k = 0;
    while k < n {
        if stop.expired() {
            return None;
        }
        let end = n.min(k + slice);
        let t = Instant::now();
        out.par_extend((k..end).into_par_iter().map_init(&init, &f));
        let took = t.elapsed();
        if took < SLICE / 2 {
            slice = slice.saturating_mul(2).min(1 << 22);
        } else if took > SLICE * 2 {
            slice = (slice / 2).max(least);
        }
        k = end;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_raised_flag_or_a_past_deadline_stops_and_nothing_else() {
        assert!(!Stop::NEVER.expired());
        assert!(!Stop::default().expired());
        let flag = CancelFlag::new();
        let stop = Stop::new(None, Some(flag.clone()));
        assert!(!stop.expired() && !stop.cancelled());
        flag.cancel();
        assert!(stop.expired() && stop.cancelled());
        let past = Stop::at(Some(Instant::now() - Duration::from_millis(1)));
        assert!(past.expired() && !past.cancelled());
        let later = Stop::at(Some(Instant::now() + Duration::from_secs(3600)));
        assert!(!later.expired());
    }

    #[test]
    fn a_budget_stops_at_its_time_from_its_start_with_its_flag() {
        let flag = CancelFlag::new();
        let started = Instant::now() - Duration::from_millis(50);
        let budget = Budget {
            time_ms: Some(20),
            max_labels: Some(1),
            cancel: None,
        };
        let stop = Stop::of_budget(&budget, started);
        assert_eq!(stop.deadline(), Some(started + Duration::from_millis(20)));
        assert!(stop.expired(), "20 ms from 50 ms ago");
        let stop = Stop::of_budget(&Budget::default().with_cancel(flag.clone()), started);
        assert_eq!(stop.deadline(), None);
        assert!(!stop.expired());
        flag.cancel();
        assert!(stop.expired());
    }

    #[test]
    fn the_parallel_map_is_the_serial_map_in_order() {
        for n in [0, 1, 15, 16, 17, 1000, 100_003] {
            let got = par_map_until(n, &Stop::NEVER, Vec::<u64>::new, |scratch, k| {
                scratch.push(k as u64);
                (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (k as u64 >> 3)
            })
            .unwrap();
            let want: Vec<u64> = (0..n as u64)
                .map(|k| k.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ (k >> 3))
                .collect();
            assert_eq!(got, want, "n = {n}");
        }
    }

    #[test]
    fn the_parallel_map_stops_between_slices() {
        let flag = CancelFlag::new();
        let stop = Stop::new(None, Some(flag.clone()));
        let done = std::sync::atomic::AtomicUsize::new(0);
        let got = par_map_until(
            1_000_000,
            &stop,
            || (),
            |_, k| {
                if done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) == 100 {
                    flag.cancel();
                }
                k
            },
        );
        assert!(got.is_none());
        let done = done.into_inner();
        assert!(done <= 1_000, "stopped after {done} items");
        let past = Stop::at(Some(Instant::now() - Duration::from_millis(1)));
        assert!(par_map_until(10, &past, || (), |_, k| k).is_none());
        assert_eq!(par_map_until(0, &past, || (), |_, k| k), Some(vec![]));
    }
}
