//! The default budgets of the front ends, and the rule that turns a user's limits into a
//! [`Budget`]: one place for the CLI, the web server, Python and the sweep.

use trackplan_planner::Budget;

/// Default time budget of a single plan (`trackplan plan`, the web page, Python's `Scenario.plan`):
/// a minute.
pub const DEFAULT_PLAN_BUDGET_MS: u64 = 60_000;
/// Default label budget of a sweep and of the benches: deterministic (unlike a time budget), a few
/// seconds of search per instance.
pub const DEFAULT_SWEEP_BUDGET_LABELS: u64 = 20_000_000;

/// The budget of a single plan when the user sets no limit: [`DEFAULT_PLAN_BUDGET_MS`], no label
/// limit.
pub fn default_plan_budget() -> Budget {
    Budget {
        time_ms: Some(DEFAULT_PLAN_BUDGET_MS),
        max_labels: None,
        ..Budget::default()
    }
}

/// The budget of a sweep (and of the benches) when the user sets no limit:
/// [`DEFAULT_SWEEP_BUDGET_LABELS`], no time limit.
pub fn default_sweep_budget() -> Budget {
    Budget {
        time_ms: None,
        max_labels: Some(DEFAULT_SWEEP_BUDGET_LABELS),
        ..Budget::default()
    }
}

/// A budget from the user's limits: `None` keeps `default`'s limit, `Some(0)` means no limit, any
/// other value is the limit.
pub fn budget_with(time_ms: Option<u64>, max_labels: Option<u64>, default: &Budget) -> Budget {
    let pick = |given: Option<u64>, def: Option<u64>| match given {
        Some(0) => None,
        Some(v) => Some(v),
        None => def,
    };
    Budget {
        time_ms: pick(time_ms, default.time_ms),
        max_labels: pick(max_labels, default.max_labels),
        ..Budget::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_lifts_a_limit_and_none_keeps_the_default() {
        let plan = default_plan_budget();
        let b = budget_with(None, None, &plan);
        assert_eq!(
            (b.time_ms, b.max_labels),
            (Some(DEFAULT_PLAN_BUDGET_MS), None)
        );
        let b = budget_with(Some(0), Some(5), &plan);
        assert_eq!((b.time_ms, b.max_labels), (None, Some(5)));
        let b = budget_with(Some(250), Some(0), &default_sweep_budget());
        assert_eq!((b.time_ms, b.max_labels), (Some(250), None));
    }
}
