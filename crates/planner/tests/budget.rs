//! What a solve answers when its budget stops it: cancelled from another thread on a large
//! graph, or cut in the tie-breaking passes after the least time is proven.

use std::time::Duration;
use trackplan_planner::{
    check_path, solve, Budget, CancelFlag, Graph, Move, NodeId, Problem, Status, TieProof, Ties,
};
use trackplan_synth::{synth_instance, LayeredConfig, SynthConfig};

#[test]
fn a_solve_cancelled_from_another_thread_stops_early_with_a_sound_answer() {
    // a city-sized layered grid (2 km x 2 km at a = 10 m, 4 layers, 3 speeds: 61,908 nodes,
    // 1.2 M moves) at delta 0.9, which takes far longer than the cancel to solve
    let inst = synth_instance(&SynthConfig {
        width_m: 2000.0,
        height_m: 2000.0,
        a_m: 10.0,
        n_stations: 25,
        delta: 0.9,
        seed: 3,
        layered: Some(LayeredConfig::default()),
        ..SynthConfig::default()
    });
    let (g, o, d) = inst.graph().unwrap();
    assert!(g.n_nodes() > 60_000);
    let p = Problem::new(&g, o, d, 0.9).unwrap();
    let flag = CancelFlag::new();
    let budget = Budget {
        time_ms: Some(600_000),
        ..Budget::default()
    }
    .with_cancel(flag.clone());
    let canceller = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(50));
        flag.cancel();
    });
    let sol = solve(&p, &budget);
    canceller.join().unwrap();
    assert_eq!(sol.status, Status::BudgetExhausted);
    // far from the 600 s budget (a loose bound: the machine may be busy)
    assert!(sol.stats.solve_ms < 2_000.0, "{} ms", sol.stats.solve_ms);
    if let Some(path) = &sol.path {
        check_path(&p, path).unwrap();
    }
    if let Some(lb) = sol.lower_bound_cost_s {
        assert!(lb.is_finite() && lb > 0.0);
    }
}

#[test]
fn a_flag_raised_before_the_solve_stops_it_at_once_and_clones_share_it() {
    // the paper's area at delta 0.7: not settled by the screens
    let inst = synth_instance(&SynthConfig {
        delta: 0.7,
        ..SynthConfig::default()
    });
    let (g, o, d) = inst.graph().unwrap();
    let p = Problem::new(&g, o, d, 0.7).unwrap();
    let flag = CancelFlag::new();
    let budget = Budget::default().with_cancel(flag.clone());
    assert_eq!(budget.cancel.as_ref(), Some(&flag));
    flag.cancel();
    let sol = solve(&p, &budget);
    assert_eq!(sol.status, Status::BudgetExhausted);
    assert_eq!(sol.stats.labels, 0);
    // the same problem without the flag is solved
    let free = solve(&p, &Budget::default());
    assert_eq!(free.status, Status::Optimal);
}

/// Two paths of 2 s from o (0) to d (3): through node 1 (score 0.7, the one Dijkstra takes,
/// which meets delta = 0.5 at once) and through node 2 (score 0.9), and a near-zero move of
/// 1e-10 s into a dead end (4), too short for the exact tie-break on the tight moves, so the
/// tie passes run the search.
fn near_zero_instance() -> Graph {
    let moves = [
        Move::flat(0, 1, 1.0, 0.7),
        Move::flat(1, 3, 1.0, 0.7),
        Move::flat(0, 2, 1.0, 0.9),
        Move::flat(2, 3, 1.0, 0.9),
        Move::flat(0, 4, 1e-10, 0.0),
    ];
    Graph::from_moves(5, &moves).unwrap()
}

#[test]
fn a_tie_pass_cut_by_the_budget_is_not_called_optimal() {
    let g = near_zero_instance();
    let p = Problem::new(&g, NodeId(0), NodeId(3), 0.5)
        .unwrap()
        .with_ties(Ties::MostDelivered);
    // no labels at all: the least time is proven by the shortest path, the tie pass cut
    let cut = solve(
        &p,
        &Budget {
            max_labels: Some(0),
            ..Budget::default()
        },
    );
    assert_eq!(cut.status, Status::BudgetExhausted);
    assert_eq!(cut.ties, TieProof::Unproven);
    assert!(cut.least_time_proven());
    let path = cut.path.as_ref().unwrap();
    assert_eq!(path.cost_s, 2.0);
    assert_eq!(cut.lower_bound_cost_s, Some(2.0));
    assert!((path.delivery_ratio() - 0.7).abs() < 1e-12);
    // a large budget proves the tie rule: the path through node 2
    let full = solve(&p, &Budget::default());
    assert_eq!(full.status, Status::Optimal);
    assert_eq!(full.ties, TieProof::Proven);
    assert!(full.least_time_proven());
    let best = full.path.as_ref().unwrap();
    assert_eq!(best.cost_s, 2.0);
    assert!((best.delivery_ratio() - 0.9).abs() < 1e-12);
    // without the tie rule the first least-time path is optimal, and no tie rule is claimed
    let any = solve(&p.with_ties(Ties::Any), &Budget::default());
    assert_eq!(any.status, Status::Optimal);
    assert_eq!(any.ties, TieProof::NotAsked);
}
