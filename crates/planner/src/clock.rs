//! When a solve must give up: its deadline and its cancel flag, read together.
//!
//! Every pass that can run long (the Dijkstra passes behind the bounds, the tables' growth, the
//! heuristic, the search's levels, the tie-break) reads one [`Until`]: it has expired once the
//! time budget is spent or the caller has raised the [`CancelFlag`] of the [`crate::Budget`].

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// A flag another thread raises to stop a running [`crate::solve`]: clone it, put one clone in
/// the [`crate::Budget`] and keep the other; [`CancelFlag::cancel`] makes the solve return soon
/// (within a few milliseconds of work) with [`crate::Status::BudgetExhausted`], the best path
/// found so far and the proven lower bound, as if its time budget had run out. Clones share
/// one flag, and compare equal exactly when they do.
#[derive(Clone, Default)]
pub struct CancelFlag(Arc<AtomicBool>);

impl CancelFlag {
    /// A new flag, not raised.
    pub fn new() -> CancelFlag {
        CancelFlag::default()
    }

    /// Raises the flag: every solve holding a clone of it gives up at its next clock read.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether the flag has been raised.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

impl PartialEq for CancelFlag {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Eq for CancelFlag {}

impl fmt::Debug for CancelFlag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("CancelFlag")
            .field(&self.is_cancelled())
            .finish()
    }
}

/// Nodes of a table layer between two reads of the clock (a layer of 1.5 M nodes takes about
/// 0.1 s).
pub(crate) const LAYER_CLOCK_NODES: usize = 4096;

/// A deadline and a cancel flag, either optional: the one test of "give up now" in the crate.
#[derive(Clone, Debug, Default)]
pub(crate) struct Until {
    at: Option<Instant>,
    cancel: Option<CancelFlag>,
}

impl Until {
    /// Never expires.
    pub(crate) const NEVER: Until = Until {
        at: None,
        cancel: None,
    };

    /// Expires at `at` (if any) or when `cancel` (if any) is raised.
    pub(crate) fn new(at: Option<Instant>, cancel: Option<CancelFlag>) -> Until {
        Until { at, cancel }
    }

    /// Expires at `at` (if any).
    #[cfg(test)]
    pub(crate) fn at(at: Option<Instant>) -> Until {
        Until { at, cancel: None }
    }

    /// Whether the deadline has passed or the flag is raised.
    #[inline]
    pub(crate) fn expired(&self) -> bool {
        self.cancel.as_ref().is_some_and(CancelFlag::is_cancelled)
            || self.at.is_some_and(|t| Instant::now() >= t)
    }

    /// The deadline, if any.
    #[cfg(test)]
    pub(crate) fn deadline(&self) -> Option<Instant> {
        self.at
    }

    /// The same flag with the deadline moved to `share` (in [0, 1]) of the time left from now.
    pub(crate) fn share_of_rest(&self, share: f64) -> Until {
        let at = self.at.map(|t| {
            let now = Instant::now();
            now + t.saturating_duration_since(now).mul_f64(share)
        });
        Until {
            at,
            cancel: self.cancel.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_raised_flag_expires_every_clone_and_only_those() {
        let flag = CancelFlag::new();
        let until = Until::new(None, Some(flag.clone()));
        let other = CancelFlag::new();
        assert!(!until.expired());
        assert_eq!(flag, flag.clone());
        assert_ne!(flag, other);
        flag.cancel();
        assert!(until.expired() && flag.is_cancelled() && !other.is_cancelled());
        assert_eq!(format!("{flag:?}"), "CancelFlag(true)");
    }

    #[test]
    fn deadlines_expire_and_shares_shrink_them() {
        assert!(!Until::NEVER.expired());
        let past = Until::at(Some(Instant::now() - Duration::from_millis(1)));
        assert!(past.expired());
        let later = Until::at(Some(Instant::now() + Duration::from_secs(3600)));
        assert!(!later.expired());
        let half = later.share_of_rest(0.5);
        assert!(half.deadline() < later.deadline() && !half.expired());
        assert!(later.share_of_rest(0.0).expired());
        assert!(!Until::NEVER.share_of_rest(0.0).expired());
    }
}
