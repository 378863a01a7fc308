//! The planner on synthetic 986-AU grids (the paper's area): answers are checked, never timed.

use trackplan_planner::{
    check_path, shortest_path, solve, solve_since, Budget, Graph, Instance, NodeId, Problem,
    Solution, Status,
};
use trackplan_synth::{synth_instance, SynthConfig};

fn problem_of(inst: &Instance) -> (Graph, NodeId, NodeId) {
    inst.graph().expect("synthetic instances are valid")
}

/// A synthetic instance on the paper's area (default grid) with these stations, delta and seed.
fn paper_instance(n_stations: usize, delta: f64, seed: u64) -> Instance {
    synth_instance(&SynthConfig {
        n_stations,
        delta,
        seed,
        ..SynthConfig::default()
    })
}

fn problem(graph: &Graph, o: NodeId, d: NodeId, delta: f64) -> Problem<'_> {
    Problem::new(graph, o, d, delta).expect("a valid problem")
}

/// A deterministic budget: at most `max_labels` labels, no time limit.
fn label_budget(max_labels: u64) -> Budget {
    Budget {
        time_ms: None,
        max_labels: Some(max_labels),
        ..Budget::default()
    }
}

/// A returned path passes the checker and is no shorter than the proven hop bound.
fn check_path_and_bound(p: &Problem, sol: &Solution) {
    if let Some(path) = &sol.path {
        check_path(p, path).unwrap();
        assert!(path.hops() >= sol.lower_bound_hops.unwrap());
    }
}

#[test]
fn paper_grid_low_delta_keeps_the_shortest_length() {
    for seed in 0..4 {
        let inst = paper_instance(25, 0.1, seed);
        assert_eq!(inst.nodes.len(), 986);
        let (g, o, d) = problem_of(&inst);
        let p = problem(&g, o, d, 0.1);
        let sol = solve(&p, &Budget::default());
        assert_eq!(sol.status, Status::Optimal);
        let path = sol.path.unwrap();
        check_path(&p, &path).unwrap();
        assert_eq!(path.hops(), shortest_path(&p).unwrap().hops());
    }
}

#[test]
fn paper_grid_answers_are_checked_and_deterministic() {
    let budget = label_budget(200_000);
    let mut detours = 0;
    for seed in 0..6 {
        for delta in [0.5, 0.7, 0.9] {
            let inst = paper_instance(15, delta, seed);
            let (g, o, d) = problem_of(&inst);
            let p = problem(&g, o, d, delta);
            let sol = solve(&p, &budget);
            let shortest = shortest_path(&p).unwrap();
            if let Some(path) = &sol.path {
                check_path(&p, path).unwrap();
                assert!(path.hops() >= shortest.hops());
                if path.hops() > shortest.hops() {
                    detours += 1;
                }
            }
            match &sol.status {
                Status::Optimal => {
                    assert_eq!(sol.lower_bound_hops, sol.path.as_ref().map(|x| x.hops()))
                }
                Status::BudgetExhausted => {
                    assert!(sol.lower_bound_hops.unwrap() >= shortest.hops())
                }
                Status::Infeasible(_) => assert!(sol.path.is_none()),
            }
            let again = solve(&p, &budget);
            assert_eq!(
                (&again.status, &again.path, again.stats.labels),
                (&sol.status, &sol.path, sol.stats.labels)
            );
        }
    }
    assert!(detours > 0, "some instances need a detour");
}

#[test]
fn label_budget_returns_a_checked_path_and_a_valid_bound() {
    // delta 0.9 with few stations: the optimum must snake through covered regions far apart;
    // the exact search cannot close the gap within the budget, the primal heuristic finds a path
    let inst = paper_instance(5, 0.9, 4005);
    let (g, o, d) = problem_of(&inst);
    let p = problem(&g, o, d, 0.9);
    let budget = label_budget(30_000);
    let sol = solve(&p, &budget);
    assert_eq!(sol.status, Status::BudgetExhausted);
    assert!(sol.stats.labels <= 30_001);
    let lb = sol.lower_bound_hops.unwrap();
    assert!(lb > shortest_path(&p).unwrap().hops());
    assert!(
        sol.lower_bound_cost_s.unwrap()
            >= lb as f64 * g.get(g.moves_from(o).next().unwrap()).cost_s - 1e-9
    );
    let path = sol.path.as_ref().expect("the heuristic finds a path");
    check_path(&p, path).unwrap();
    assert!(path.delivery_ratio() >= 0.9 - 1e-12);
    assert!(path.hops() >= lb);
    assert!(path.cost_s >= sol.lower_bound_cost_s.unwrap() - 1e-9);
    // deterministic under a label budget: same path, same bound, same label count
    let again = solve(&p, &budget);
    assert_eq!(again.path, sol.path);
    assert_eq!(again.lower_bound_hops, sol.lower_bound_hops);
    assert_eq!(again.stats.labels, sol.stats.labels);
}

#[test]
fn heuristic_reaches_the_bound_on_snaking_instances() {
    // instances whose optimum snakes through coverage at delta 0.7-0.9 (the search alone ran out
    // of 300 000 labels on each): the heuristic path meets the walk lower bound, so each answer
    // is proven optimal within a tiny label budget; equal inputs give equal paths
    let budget = label_budget(5_000);
    let mut proven = 0;
    for (seed, delta) in [
        (5u64, 0.7),
        (13005, 0.7),
        (1005, 0.9),
        (3005, 0.9),
        (18005, 0.9),
    ] {
        let inst = paper_instance(5, delta, seed);
        let (g, o, d) = problem_of(&inst);
        let p = problem(&g, o, d, delta);
        let sol = solve(&p, &budget);
        check_path_and_bound(&p, &sol);
        if sol.status == Status::Optimal {
            proven += 1;
            assert_eq!(sol.lower_bound_hops, sol.path.as_ref().map(|x| x.hops()));
        }
        assert_eq!(solve(&p, &budget).path, sol.path);
    }
    assert_eq!(proven, 5);
}

#[test]
fn expired_time_budget_still_answers_validly() {
    // a time budget already spent: whatever comes back must be consistent (no timing asserted)
    for seed in [4005u64, 1005] {
        let inst = paper_instance(5, 0.9, seed);
        let (g, o, d) = problem_of(&inst);
        let p = problem(&g, o, d, 0.9);
        let sol = solve(
            &p,
            &Budget {
                time_ms: Some(0),
                max_labels: None,
                ..Budget::default()
            },
        );
        assert!(matches!(
            sol.status,
            Status::Optimal | Status::BudgetExhausted
        ));
        check_path_and_bound(&p, &sol);
    }
}

#[test]
fn a_budget_spent_before_the_solve_starts_ends_it_with_a_valid_bound() {
    // what a caller that built a large graph first sees: the time went into its own work, and
    // the solve must stop at once (in its preprocessing) and still answer soundly
    let inst = paper_instance(15, 0.9, 3);
    let (g, o, d) = problem_of(&inst);
    let p = problem(&g, o, d, 0.9);
    let exact = solve(&p, &label_budget(u64::MAX));
    let started = std::time::Instant::now() - std::time::Duration::from_secs(5);
    let budget = Budget {
        time_ms: Some(1_000),
        max_labels: None,
        ..Budget::default()
    };
    let late = solve_since(&p, &budget, started);
    check_path_and_bound(&p, &late);
    // the solve's own time is reported, not the caller's
    assert!(late.stats.solve_ms < 5_000.0);
    match (&exact.status, &late.status) {
        // the screens before the search may still prove the answer
        (Status::Infeasible(a), Status::Infeasible(b)) => assert_eq!(a, b),
        (_, Status::BudgetExhausted) => {
            assert_eq!(late.stats.labels, 0);
            if let (Some(lb), Some(best)) = (late.lower_bound_cost_s, &exact.path) {
                assert!(lb <= best.cost_s + 1e-9);
            }
        }
        (_, Status::Optimal) => {
            let (a, b) = (exact.path.as_ref().unwrap(), late.path.as_ref().unwrap());
            assert!((a.cost_s - b.cost_s).abs() < 1e-9);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn layered_battery_instance_is_proven_by_the_speeds_along_a_base_route() {
    // the layered benchmark's hardest instance (35 stations, delta 0.9, seed 35, a battery of
    // 1.2 times the least energy): walks meet delta, time and battery at once, and the exact
    // search alone found no path in 240 s; the heuristic's least-time choice of speeds along a
    // base route meets the root bound, so it is proven at once. A MIP solver (HiGHS, on the
    // flow model with subtour cuts) finds the same optimum, 32.0429 s.
    let inst = synth_instance(&SynthConfig {
        n_stations: 35,
        delta: 0.9,
        seed: 35,
        layered: Some(trackplan_synth::LayeredConfig::default()),
        ..SynthConfig::default()
    });
    let (g, _, _) = problem_of(&inst);
    let p = inst.problem(&g).unwrap();
    let sol = solve(&p, &label_budget(10_000));
    assert_eq!(sol.status, Status::Optimal);
    check_path_and_bound(&p, &sol);
    let path = sol.path.as_ref().unwrap();
    assert!(
        (path.cost_s - 32.042_939_94).abs() < 1e-6,
        "{}",
        path.cost_s
    );
    assert!(sol.energy_left_j.unwrap() >= 0.0);
    assert_eq!(solve(&p, &label_budget(10_000)).path, sol.path);
}

#[test]
fn a_gap_limit_near_the_shortest_time_is_settled_by_dominance_across_node_sets() {
    // 5 stations, a gap limit of 10 s and a battery of 1.1 times the least energy: the optimum
    // lies within one cycle of the shortest time, where every walk within a level's cap is
    // elementary, so partial paths at the same node compare whatever cells they visited (the
    // search ran out of 5 M labels on the first level before)
    for delta in [0.1, 0.3] {
        let inst = synth_instance(&SynthConfig {
            n_stations: 5,
            delta,
            seed: 2005,
            layered: Some(trackplan_synth::LayeredConfig {
                energy_budget_factor: 1.1,
                ..trackplan_synth::LayeredConfig::default()
            }),
            ..SynthConfig::default()
        });
        let (g, _, _) = problem_of(&inst);
        let p = inst.problem(&g).unwrap().with_gap_limit(0.5, 10.0).unwrap();
        let sol = solve(&p, &label_budget(20_000));
        assert_eq!(sol.status, Status::Optimal, "delta {delta}");
        check_path_and_bound(&p, &sol);
        let path = sol.path.as_ref().unwrap();
        assert!(path.longest_gap_s <= 10.0 + 1e-9);
        assert_eq!(sol.lower_bound_cost_s, Some(path.cost_s));
    }
}
