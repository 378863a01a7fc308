//! Property tests: the exact planner against brute-force enumeration of every elementary o-d
//! path on small hex grids, for every combination of the model's features: message weights,
//! parallel moves, an energy budget, a gap limit and the tie rule; plus the flat model of the
//! paper on grids of up to 20 cells.

use proptest::prelude::*;
use trackplan_planner::{
    check_path, shortest_path, solve, Budget, Graph, InfeasibleReason, Move, MoveId, NodeId,
    Problem, Status, TieProof, Ties, FEAS_TOL,
};
use trackplan_synth::HEX_DIRECTIONS;

/// Every elementary o-d path of `g` as `(cost_s, delivery ratio, feasible)`, by enumeration.
fn brute(p: &Problem) -> Vec<(f64, f64, bool)> {
    struct Walk<'a, 'b> {
        p: &'b Problem<'a>,
        seen: Vec<bool>,
        out: Vec<(f64, f64, bool)>,
    }
    impl Walk<'_, '_> {
        #[allow(clippy::too_many_arguments)]
        fn rec(&mut self, v: usize, cost: f64, msgs: f64, deliv: f64, en: f64, run: f64, gap: f64) {
            let p = self.p;
            if v == p.d().index() {
                let ok_delta = deliv - p.delta() * msgs >= -FEAS_TOL;
                let ok_energy = p
                    .energy_budget_j()
                    .is_none_or(|b| en <= b + 1e-9 * b.max(1.0));
                let ok_gap = p.max_gap_s().is_none_or(|g| gap <= g + 1e-9 * g.max(1.0));
                let ratio = if msgs > 0.0 { deliv / msgs } else { 1.0 };
                self.out
                    .push((cost, ratio, ok_delta && ok_energy && ok_gap));
                return;
            }
            let g = p.graph();
            for id in g.moves_from(NodeId(v)).collect::<Vec<_>>() {
                let m = *g.get(id);
                let u = m.to.index();
                if self.seen[u] {
                    continue;
                }
                let run2 = if 1.0 - m.score >= p.outage_loss() {
                    run + m.cost_s
                } else {
                    0.0
                };
                self.seen[u] = true;
                self.rec(
                    u,
                    cost + m.cost_s,
                    msgs + m.messages,
                    deliv + m.messages * m.score,
                    en + m.energy_j,
                    run2,
                    gap.max(run2),
                );
                self.seen[u] = false;
            }
        }
    }
    let mut w = Walk {
        p,
        seen: vec![false; p.graph().n_nodes()],
        out: Vec::new(),
    };
    w.seen[p.o().index()] = true;
    w.rec(p.o().index(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    w.out
}

/// `(least cost, highest ratio among least-cost paths)` of the feasible paths, if any.
fn optimum(paths: &[(f64, f64, bool)]) -> Option<(f64, f64)> {
    let cost = paths
        .iter()
        .filter(|x| x.2)
        .map(|x| x.0)
        .fold(f64::INFINITY, f64::min);
    if !cost.is_finite() {
        return None;
    }
    let tol = 1e-9 * cost.max(1.0);
    let ratio = paths
        .iter()
        .filter(|x| x.2 && x.0 <= cost + tol)
        .map(|x| x.1)
        .fold(f64::NEG_INFINITY, f64::max);
    Some((cost, ratio))
}

fn score_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![3 => Just(1.0), 2 => Just(0.0), 2 => Just(0.5), 1 => Just(0.75), 2 => 0.0f64..=1.0]
}

fn delta_strategy() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.1),
        Just(0.3),
        Just(0.5),
        Just(0.7),
        Just(0.9),
        Just(1.0),
        0.01f64..=1.0
    ]
}

/// One move's numbers: score, cost, messages, energy, and whether a second, parallel move
/// (faster: half the time and messages, more energy, its own score) is added.
type MoveSpec = (f64, f64, f64, f64, bool, f64);

fn move_strategy() -> impl Strategy<Value = MoveSpec> {
    (
        score_strategy(),
        prop_oneof![Just(1.0), Just(2.0), 0.2f64..=3.0],
        prop_oneof![Just(1.0), Just(2.0), 0.5f64..=3.0],
        prop_oneof![Just(0.0), Just(1.0), 0.0f64..=10.0],
        prop_oneof![3 => Just(false), 1 => Just(true)],
        score_strategy(),
    )
}

#[derive(Debug, Clone)]
struct Case {
    w: i32,
    h: i32,
    moves: Vec<MoveSpec>,
    keep: Vec<bool>,
    o: usize,
    d: usize,
    delta: f64,
    energy_factor: Option<f64>,
    gap: Option<(f64, f64)>,
    most_delivered: bool,
}

fn case_strategy() -> impl Strategy<Value = Case> {
    (2i32..=4, 2i32..=4)
        .prop_filter("at most 12 cells", |(w, h)| w * h <= 12)
        .prop_flat_map(|(w, h)| {
            let n = (w * h) as usize;
            (
                Just(w),
                Just(h),
                prop::collection::vec(move_strategy(), 1..=80),
                prop::collection::vec(prop_oneof![6 => Just(true), 1 => Just(false)], 1..=80),
                0..n,
                0..n,
                delta_strategy(),
                prop_oneof![Just(None), (0.9f64..=1.6).prop_map(Some)],
                prop_oneof![
                    Just(None),
                    (prop_oneof![Just(0.5), Just(0.3), Just(0.8)], 0.0f64..=4.0).prop_map(Some)
                ],
                any::<bool>(),
            )
        })
        .prop_map(
            |(w, h, moves, keep, o, d, delta, energy_factor, gap, most_delivered)| Case {
                w,
                h,
                moves,
                keep,
                o,
                d,
                delta,
                energy_factor,
                gap,
                most_delivered,
            },
        )
}

fn build(c: &Case) -> Graph {
    let id = |q: i32, r: i32| (q * c.h + r) as usize;
    let mut moves = Vec::new();
    let mut k = 0;
    for q in 0..c.w {
        for r in 0..c.h {
            for (dq, dr) in HEX_DIRECTIONS {
                let (q2, r2) = (q + dq, r + dr);
                if q2 < 0 || q2 >= c.w || r2 < 0 || r2 >= c.h {
                    continue;
                }
                let (score, cost_s, messages, energy_j, parallel, score2) =
                    c.moves[k % c.moves.len()];
                if c.keep[k % c.keep.len()] {
                    let m = Move {
                        messages,
                        energy_j,
                        ..Move::flat(id(q, r), id(q2, r2), cost_s, score)
                    };
                    moves.push(m);
                    if parallel {
                        moves.push(Move {
                            cost_s: cost_s / 2.0,
                            messages: messages / 2.0,
                            energy_j: energy_j * 1.3,
                            score: score2,
                            ..m
                        });
                    }
                }
                k += 1;
            }
        }
    }
    Graph::from_moves((c.w * c.h) as usize, &moves).unwrap()
}

/// The problem of a case; the energy budget is a factor of the least energy of any path.
fn problem_of<'a>(c: &Case, g: &'a Graph) -> Problem<'a> {
    let mut p = Problem::new(g, NodeId(c.o), NodeId(c.d), c.delta).unwrap();
    if c.most_delivered {
        p = p.with_ties(Ties::MostDelivered);
    }
    if let Some((thr, max_s)) = c.gap {
        p = p.with_gap_limit(thr, max_s).unwrap();
    }
    if let Some(f) = c.energy_factor {
        // least energy over all elementary paths (by enumeration with no constraints)
        let free = Problem::new(g, NodeId(c.o), NodeId(c.d), 1e-9).unwrap();
        let least = least_energy(&free);
        if least.is_finite() {
            p = p.with_energy_budget(f * least).unwrap();
        }
    }
    p
}

fn least_energy(p: &Problem) -> f64 {
    fn rec(p: &Problem, v: usize, e: f64, seen: &mut Vec<bool>, best: &mut f64) {
        if v == p.d().index() {
            *best = best.min(e);
            return;
        }
        let g = p.graph();
        for id in g.moves_from(NodeId(v)).collect::<Vec<MoveId>>() {
            let m = g.get(id);
            if !seen[m.to.index()] {
                seen[m.to.index()] = true;
                rec(p, m.to.index(), e + m.energy_j, seen, best);
                seen[m.to.index()] = false;
            }
        }
    }
    let mut seen = vec![false; p.graph().n_nodes()];
    seen[p.o().index()] = true;
    let mut best = f64::INFINITY;
    rec(p, p.o().index(), 0.0, &mut seen, &mut best);
    best
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Same feasibility, same optimal time, and (with the tie rule) the same delivery ratio as
    /// brute force, for every combination of weights, parallel moves, budget, gap limit, ties.
    #[test]
    fn solve_matches_brute_force_on_every_feature(c in case_strategy()) {
        let g = build(&c);
        let problem = problem_of(&c, &g);
        let sol = solve(&problem, &Budget::default());
        if let Some(p) = &sol.path {
            prop_assert_eq!(check_path(&problem, p), Ok(()));
        }
        if c.o == c.d {
            prop_assert_eq!(sol.status, Status::Optimal);
            return Ok(());
        }
        let paths = brute(&problem);
        match optimum(&paths) {
            Some((cost, ratio)) => {
                prop_assert_eq!(&sol.status, &Status::Optimal, "brute force: cost {} ratio {}", cost, ratio);
                let p = sol.path.as_ref().unwrap();
                prop_assert!((p.cost_s - cost).abs() <= 1e-9 * cost.max(1.0), "solve {} brute {}", p.cost_s, cost);
                prop_assert!(sol.lower_bound_cost_s.unwrap() <= p.cost_s + 1e-9);
                if c.most_delivered {
                    prop_assert_eq!(sol.ties, TieProof::Proven);
                    prop_assert!(p.delivery_ratio() >= ratio - 2e-8, "solve ratio {} brute {}", p.delivery_ratio(), ratio);
                }
                if let (Some(b), Some(left)) = (problem.energy_budget_j(), sol.energy_left_j) {
                    prop_assert!((b - p.energy_j - left).abs() <= 1e-9 * b.max(1.0));
                }
            }
            None => {
                prop_assert!(matches!(sol.status, Status::Infeasible(_)), "status {:?}", sol.status);
                prop_assert!(sol.path.is_none());
                if paths.is_empty() {
                    prop_assert_eq!(sol.status, Status::Infeasible(InfeasibleReason::Unreachable));
                }
            }
        }
    }

    /// Under tiny label budgets, every answer is valid: a returned path passes the checker and
    /// every lower bound is below the optimum.
    #[test]
    fn small_budgets_give_valid_bounds_on_every_feature(c in case_strategy(), labels in 0u64..30) {
        let g = build(&c);
        let problem = problem_of(&c, &g);
        let full = solve(&problem, &Budget::default());
        let cut = solve(&problem, &Budget { time_ms: None, max_labels: Some(labels), ..Budget::default() });
        if let Some(p) = &cut.path {
            prop_assert_eq!(check_path(&problem, p), Ok(()));
        }
        match cut.status {
            Status::BudgetExhausted => {
                if let Some(opt) = &full.path {
                    prop_assert!(cut.lower_bound_cost_s.unwrap() <= opt.cost_s + 1e-9);
                }
            }
            ref s => {
                prop_assert_eq!(s, &full.status);
                prop_assert_eq!(cut.path.as_ref().map(|p| p.cost_s), full.path.as_ref().map(|p| p.cost_s));
            }
        }
    }
}

// ---- the flat model of the paper: equal weights, one move per pair, up to 20 cells ----

/// Brute force on the flat model: (least cost of any simple o-d path, least cost (then fewest
/// hops) of a simple o-d path meeting delta).
fn brute_flat(p: &Problem) -> (Option<f64>, Option<(f64, usize)>) {
    let paths = brute(p);
    let any = paths.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
    let feasible = optimum(&paths).map(|(c, _)| c);
    (any.is_finite().then_some(any), feasible.map(|c| (c, 0)))
}

/// A parallelogram of hex cells `w x h`, flat moves kept where `keep` says.
fn hex_graph(
    w: i32,
    h: i32,
    node_p: &[f64],
    move_p: &[f64],
    keep: &[bool],
    costs: &[f64],
    node_based: bool,
) -> Graph {
    let id = |q: i32, r: i32| (q * h + r) as usize;
    let mut moves = Vec::new();
    let mut k = 0;
    for q in 0..w {
        for r in 0..h {
            for (dq, dr) in HEX_DIRECTIONS {
                let (q2, r2) = (q + dq, r + dr);
                if q2 < 0 || q2 >= w || r2 < 0 || r2 >= h {
                    continue;
                }
                let (a, b) = (id(q, r), id(q2, r2));
                let score = if node_based {
                    1.0 - (node_p[a] + node_p[b]) / 2.0
                } else {
                    move_p[k % move_p.len()]
                };
                if keep[k % keep.len()] {
                    moves.push(Move::flat(a, b, costs[k % costs.len()], score));
                }
                k += 1;
            }
        }
    }
    Graph::from_moves((w * h) as usize, &moves).unwrap()
}

#[derive(Debug, Clone)]
struct FlatCase {
    w: i32,
    h: i32,
    node_p: Vec<f64>,
    move_s: Vec<f64>,
    keep: Vec<bool>,
    costs: Vec<f64>,
    node_based: bool,
    o: usize,
    d: usize,
    delta: f64,
}

fn flat_strategy() -> impl Strategy<Value = FlatCase> {
    (2i32..=5, 2i32..=5)
        .prop_filter("at most 20 cells", |(w, h)| w * h <= 20)
        .prop_flat_map(|(w, h)| {
            let n = (w * h) as usize;
            (
                Just(w),
                Just(h),
                prop::collection::vec(
                    prop_oneof![Just(0.0), Just(1.0), Just(0.5), 0.0f64..=1.0],
                    n,
                ),
                prop::collection::vec(score_strategy(), 1..=200),
                prop::collection::vec(prop_oneof![6 => Just(true), 1 => Just(false)], 1..=150),
                prop_oneof![
                    Just(vec![0.866]),
                    prop::collection::vec(prop_oneof![Just(1.0), 0.2f64..=3.0], 1..=150)
                ],
                any::<bool>(),
                0..n,
                0..n,
                delta_strategy(),
            )
        })
        .prop_map(
            |(w, h, node_p, move_s, keep, costs, node_based, o, d, delta)| FlatCase {
                w,
                h,
                node_p,
                move_s,
                keep,
                costs,
                node_based,
                o,
                d,
                delta,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn flat_solve_matches_brute_force(c in flat_strategy()) {
        let g = hex_graph(c.w, c.h, &c.node_p, &c.move_s, &c.keep, &c.costs, c.node_based);
        let problem = Problem::new(&g, NodeId(c.o), NodeId(c.d), c.delta).unwrap();
        let sol = solve(&problem, &Budget::default());
        if c.o == c.d {
            prop_assert_eq!(sol.status, Status::Optimal);
            prop_assert_eq!(sol.path.unwrap().hops(), 0);
            return Ok(());
        }
        let (shortest, best) = brute_flat(&problem);
        let sp = shortest_path(&problem);
        prop_assert_eq!(sp.is_some(), shortest.is_some());
        if let (Some(p), Some(bc)) = (&sp, shortest) {
            prop_assert!((p.cost_s - bc).abs() <= 1e-9, "dijkstra {} brute {}", p.cost_s, bc);
        }
        match best {
            Some((cost, _)) => {
                prop_assert_eq!(&sol.status, &Status::Optimal);
                let p = sol.path.clone().unwrap();
                prop_assert_eq!(check_path(&problem, &p), Ok(()));
                prop_assert!((p.cost_s - cost).abs() <= 1e-9, "solve {} brute {}", p.cost_s, cost);
                prop_assert!(sol.lower_bound_cost_s.unwrap() <= p.cost_s + 1e-9);
            }
            None => {
                prop_assert!(matches!(sol.status, Status::Infeasible(_)), "status {:?}", sol.status);
                if shortest.is_none() {
                    prop_assert_eq!(sol.status, Status::Infeasible(InfeasibleReason::Unreachable));
                }
            }
        }
    }
}

/// A walk meets delta (oscillating on the covered pair 1 <-> 2) but no elementary path does.
#[test]
fn walk_feasible_but_no_elementary_path() {
    let m = |from, to, score| Move::flat(from, to, 1.0, score);
    // 0 - 1 = 2 - 3 with a covered middle edge; ends uncovered
    let moves = [
        m(0, 1, 0.0),
        m(1, 0, 0.0),
        m(1, 2, 1.0),
        m(2, 1, 1.0),
        m(2, 3, 0.0),
        m(3, 2, 0.0),
    ];
    let g = Graph::from_moves(4, &moves).unwrap();
    let at = |delta| Problem::new(&g, NodeId(0), NodeId(3), delta).unwrap();
    let sol = solve(&at(0.6), &Budget::default());
    assert_eq!(
        sol.status,
        Status::Infeasible(InfeasibleReason::NoElementaryPath)
    );
    assert!(sol.path.is_none());
    // the walk 0 1 2 1 2 1 2 3 has mean score 5/7 >= 0.6: walks would meet delta
    assert_eq!(
        solve(&at(0.9), &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::NoElementaryPath)
    );
    // with delta = 1 no walk can: every walk uses the two uncovered end moves
    assert_eq!(
        solve(&at(1.0), &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::NoWalk)
    );
    // at delta 1/3 the direct path meets it exactly
    let sol = solve(&at(1.0 / 3.0), &Budget::default());
    assert_eq!(sol.status, Status::Optimal);
    let nodes: Vec<usize> = sol.path.unwrap().nodes.iter().map(|v| v.index()).collect();
    assert_eq!(nodes, vec![0, 1, 2, 3]);
}

#[test]
fn typed_reasons_for_battery_gap_and_reachability() {
    let m = |from, to, score, energy_j| Move {
        energy_j,
        ..Move::flat(from, to, 1.0, score)
    };
    let g = Graph::from_moves(3, &[m(0, 1, 0.0, 5.0), m(1, 2, 1.0, 5.0)]).unwrap();
    let p = Problem::new(&g, NodeId(0), NodeId(2), 0.5).unwrap();
    assert_eq!(solve(&p, &Budget::default()).status, Status::Optimal);
    let low = p.with_energy_budget(9.0).unwrap();
    assert_eq!(
        solve(&low, &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::BatteryCannotReachD)
    );
    let ok = p.with_energy_budget(10.0).unwrap();
    let sol = solve(&ok, &Budget::default());
    assert_eq!(sol.status, Status::Optimal);
    assert_eq!(sol.energy_left_j, Some(0.0));
    let gap = p.with_gap_limit(0.5, 0.5).unwrap();
    assert_eq!(
        solve(&gap, &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::NoPathWithinGap)
    );
    let sol = solve(&p.with_gap_limit(0.5, 1.0).unwrap(), &Budget::default());
    assert_eq!(sol.path.unwrap().longest_gap_s, 1.0);
    let back = Problem::new(&g, NodeId(2), NodeId(0), 0.5).unwrap();
    assert_eq!(
        solve(&back, &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::Unreachable)
    );
}

#[test]
fn a_battery_that_no_walk_meeting_delta_fits_is_named() {
    // o = 0, d = 2: uncovered routes 0-1-2 and 0-4-2, a half-covered 0-3-2 and the covered
    // 0-3-4-2 (ratio 2/3, 4.5 J): at delta 0.6 only the last meets delta
    let m = |from, to, score, energy_j| Move {
        energy_j,
        ..Move::flat(from, to, 1.0, score)
    };
    let moves = [
        m(0, 1, 0.0, 1.0),
        m(1, 2, 0.0, 1.0),
        m(0, 4, 0.0, 1.0),
        m(0, 3, 1.0, 1.5),
        m(3, 2, 0.0, 1.0),
        m(3, 4, 1.0, 2.0),
        m(4, 2, 0.0, 1.0),
    ];
    let g = Graph::from_moves(5, &moves).unwrap();
    let p = Problem::new(&g, NodeId(0), NodeId(2), 0.6).unwrap();
    let sol = solve(&p.with_energy_budget(4.5).unwrap(), &Budget::default());
    assert_eq!(sol.status, Status::Optimal);
    let nodes: Vec<usize> = sol.path.unwrap().nodes.iter().map(|v| v.index()).collect();
    assert_eq!(nodes, vec![0, 3, 4, 2]);
    // 3 J: every node is on a route within the battery, yet no walk within it meets delta
    assert_eq!(
        solve(&p.with_energy_budget(3.0).unwrap(), &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::NoWalkWithinBattery)
    );
    // 2 J: node 3 is on no route within the battery, so no walk is left that meets delta;
    // beyond the battery one does
    assert_eq!(
        solve(&p.with_energy_budget(2.0).unwrap(), &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::NoWalkWithinBattery)
    );
    // at delta 0.9 no walk meets delta at all, whatever the battery
    let high = Problem::new(&g, NodeId(0), NodeId(2), 0.9).unwrap();
    assert_eq!(
        solve(&high.with_energy_budget(3.0).unwrap(), &Budget::default()).status,
        Status::Infeasible(InfeasibleReason::NoWalk)
    );
}

#[test]
fn ties_prefer_the_higher_delivery_ratio() {
    // two routes of equal time: 0-1-3 (poorly covered) found first by index, 0-2-3 covered
    let m = |from, to, score| Move::flat(from, to, 1.0, score);
    let g =
        Graph::from_moves(4, &[m(0, 1, 0.6), m(1, 3, 0.6), m(0, 2, 0.9), m(2, 3, 1.0)]).unwrap();
    let p = Problem::new(&g, NodeId(0), NodeId(3), 0.5).unwrap();
    let any = solve(&p, &Budget::default());
    assert_eq!(any.path.as_ref().unwrap().nodes[1], NodeId(1));
    let best = solve(&p.with_ties(Ties::MostDelivered), &Budget::default());
    assert_eq!(best.ties, TieProof::Proven);
    let path = best.path.unwrap();
    assert_eq!(path.nodes[1], NodeId(2));
    assert!((path.delivery_ratio() - 0.95).abs() < 1e-12);
}

/// A budget that runs out before any path is found still answers with a proven lower bound
/// (checked against the optimum on cases drawn deterministically).
#[test]
fn exhausted_budget_without_a_path_still_bounds_the_optimum() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut seen = 0;
    for _ in 0..3000 {
        let c = case_strategy().new_tree(&mut runner).unwrap().current();
        let g = build(&c);
        let problem = problem_of(&c, &g);
        let cut = solve(
            &problem,
            &Budget {
                time_ms: None,
                max_labels: Some(0),
                ..Budget::default()
            },
        );
        if cut.status != Status::BudgetExhausted || cut.path.is_some() {
            continue;
        }
        let full = solve(&problem, &Budget::default());
        let lb = cut.lower_bound_cost_s.expect("a bound without a path");
        if let Some(opt) = &full.path {
            assert!(
                lb <= opt.cost_s + 1e-9,
                "bound {lb} above the optimum {}",
                opt.cost_s
            );
            seen += 1;
        }
    }
    assert!(
        seen > 0,
        "some drawn case exhausts the budget before finding a feasible path"
    );
}

// ---- layered 3-D flights: several speeds, climbs and descents, take-off, landing, a battery ----

/// A small layered flight: `w x h` hex cells at `layers` altitudes, level moves at each of
/// `speeds` (time `L / v` for the hexagon step `L = sqrt(3) a`), climbs and descents between
/// adjacent layers at 3 and 2 m/s, a take-off from the ground under `o` and a landing under `d`;
/// messages every `period_s`; rotary-wing-like energies. Move times then share two units (the
/// level step and the vertical one), which the exact time bound counts.
#[derive(Debug, Clone)]
struct Flight {
    w: i32,
    h: i32,
    a_m: f64,
    /// altitudes, increasing
    z_m: Vec<f64>,
    speeds: Vec<f64>,
    /// loss per (layer, cell)
    loss: Vec<f64>,
    /// which level moves exist (no-fly zones)
    keep: Vec<bool>,
    o: usize,
    d: usize,
    delta: f64,
    energy_factor: Option<f64>,
    most_delivered: bool,
}

fn flight_strategy() -> impl Strategy<Value = Flight> {
    (1i32..=3, 1i32..=3, 2usize..=3, 1usize..=3)
        .prop_filter("at most 9 air nodes, 2 cells", |(w, h, l, _)| {
            (w * h) as usize * l <= 9 && w * h >= 2
        })
        .prop_flat_map(|(w, h, layers, n_speeds)| {
            let cells = (w * h) as usize;
            (
                Just(w),
                Just(h),
                prop_oneof![Just(5.0), Just(10.0)],
                prop::collection::vec(prop_oneof![Just(10.0), Just(20.0), Just(30.0)], layers),
                prop::sample::subsequence(vec![5.0, 8.0, 10.0, 15.0], n_speeds),
                prop::collection::vec(
                    prop_oneof![2 => Just(0.0), 2 => Just(1.0), 1 => Just(0.5), 2 => 0.0f64..=1.0],
                    cells * layers,
                ),
                prop::collection::vec(prop_oneof![6 => Just(true), 1 => Just(false)], 1..=40),
                0..cells,
                0..cells,
                delta_strategy(),
                prop_oneof![Just(None), (0.95f64..=1.5).prop_map(Some)],
                any::<bool>(),
            )
        })
        .prop_map(
            |(w, h, a_m, dz, speeds, loss, keep, o, d, delta, energy_factor, most_delivered)| {
                let z_m = dz
                    .iter()
                    .scan(0.0, |z, dz| {
                        *z += dz;
                        Some(*z)
                    })
                    .collect();
                Flight {
                    w,
                    h,
                    a_m,
                    z_m,
                    speeds,
                    loss,
                    keep,
                    o,
                    d,
                    delta,
                    energy_factor,
                    most_delivered,
                }
            },
        )
}

/// The graph of a flight: air node `layer * cells + cell`, then the ground under o and under d.
fn build_flight(f: &Flight) -> (Graph, usize, usize) {
    let cells = (f.w * f.h) as usize;
    let layers = f.z_m.len();
    let air = |layer: usize, q: i32, r: i32| layer * cells + (q * f.h + r) as usize;
    let (ground_o, ground_d) = (layers * cells, layers * cells + 1);
    let period_s = 0.5;
    let (climb, descent) = (3.0, 2.0);
    let step_m = 3f64.sqrt() * f.a_m;
    let mut moves = Vec::new();
    let mut push = |from: usize, to: usize, t: f64, loss: f64, e: f64| {
        moves.push(Move {
            messages: t / period_s,
            energy_j: e,
            ..Move::flat(from, to, t, 1.0 - loss)
        });
    };
    let loss = |v: usize| f.loss[v];
    let mut k = 0;
    for (l, &z) in f.z_m.iter().enumerate() {
        for q in 0..f.w {
            for r in 0..f.h {
                let a = air(l, q, r);
                for (dq, dr) in HEX_DIRECTIONS {
                    let (q2, r2) = (q + dq, r + dr);
                    if q2 < 0 || q2 >= f.w || r2 < 0 || r2 >= f.h {
                        continue;
                    }
                    k += 1;
                    if !f.keep[k % f.keep.len()] {
                        continue;
                    }
                    let b = air(l, q2, r2);
                    for &v in &f.speeds {
                        // power 80 + 0.5 v^2 + 400 / v W, for the time of the move
                        let t = step_m / v;
                        push(
                            a,
                            b,
                            t,
                            (loss(a) + loss(b)) / 2.0,
                            t * (80.0 + 0.5 * v * v + 400.0 / v),
                        );
                    }
                }
                if let Some(&z_up) = f.z_m.get(l + 1) {
                    let (up, dz) = (air(l + 1, q, r), z_up - z);
                    let p = (loss(a) + loss(up)) / 2.0;
                    push(a, up, dz / climb, p, dz * 60.0);
                    push(up, a, dz / descent, p, dz * 30.0);
                }
            }
        }
    }
    let (oq, or) = ((f.o / f.h as usize) as i32, (f.o % f.h as usize) as i32);
    let (dq, dr) = ((f.d / f.h as usize) as i32, (f.d % f.h as usize) as i32);
    let z0 = f.z_m[0];
    push(
        ground_o,
        air(0, oq, or),
        z0 / climb,
        loss(air(0, oq, or)),
        z0 * 60.0,
    );
    push(
        air(0, dq, dr),
        ground_d,
        z0 / descent,
        loss(air(0, dq, dr)),
        z0 * 30.0,
    );
    (
        Graph::from_moves(layers * cells + 2, &moves).unwrap(),
        ground_o,
        ground_d,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    /// On layered flights with several speeds, climbs and a battery, the planner proves the
    /// optimum of brute-force enumeration (same time; with the tie rule, the same ratio), or
    /// the same infeasibility; under a small label budget its bound stays below the optimum.
    #[test]
    fn layered_flights_match_brute_force(f in flight_strategy(), labels in 0u64..200) {
        let (g, o, d) = build_flight(&f);
        let mut problem = Problem::new(&g, NodeId(o), NodeId(d), f.delta).unwrap();
        if f.most_delivered {
            problem = problem.with_ties(Ties::MostDelivered);
        }
        if let Some(factor) = f.energy_factor {
            let free = Problem::new(&g, NodeId(o), NodeId(d), 1e-9).unwrap();
            let least = least_energy(&free);
            if least.is_finite() {
                problem = problem.with_energy_budget(factor * least).unwrap();
            }
        }
        let sol = solve(&problem, &Budget::default());
        if let Some(p) = &sol.path {
            prop_assert_eq!(check_path(&problem, p), Ok(()));
        }
        let paths = brute(&problem);
        let opt = optimum(&paths);
        match opt {
            Some((cost, ratio)) => {
                prop_assert_eq!(&sol.status, &Status::Optimal, "brute force: cost {} ratio {}", cost, ratio);
                let p = sol.path.as_ref().unwrap();
                prop_assert!((p.cost_s - cost).abs() <= 1e-9 * cost.max(1.0), "solve {} brute {}", p.cost_s, cost);
                prop_assert!(sol.lower_bound_cost_s.unwrap() <= p.cost_s + 1e-9);
                if f.most_delivered {
                    prop_assert!(p.delivery_ratio() >= ratio - 2e-8, "solve ratio {} brute {}", p.delivery_ratio(), ratio);
                }
            }
            None => {
                prop_assert!(matches!(sol.status, Status::Infeasible(_)), "status {:?}", sol.status);
            }
        }
        let cut = solve(&problem, &Budget { time_ms: None, max_labels: Some(labels), ..Budget::default() });
        if let Some(p) = &cut.path {
            prop_assert_eq!(check_path(&problem, p), Ok(()));
        }
        match (&cut.status, opt) {
            (Status::BudgetExhausted, Some((cost, _))) => {
                prop_assert!(cut.lower_bound_cost_s.unwrap() <= cost + 1e-9 * cost.max(1.0));
            }
            (Status::BudgetExhausted, None) => {}
            (s, _) => prop_assert_eq!(s, &sol.status),
        }
    }
}
