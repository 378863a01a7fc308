//! Integer linear programs of an instance in CPLEX LP format (readable by HiGHS, CBC, CPLEX,
//! Gurobi): [`write_lp`] is a correct model of the planning problem (`docs/model.md`, sections 5 and 8.7),
//! [`write_lp_paper`] is eq. (1a)-(1g) exactly as printed.
//!
//! Variables: `x_<from id>_<to id>` (binary, one per move; `x_<from id>_<to id>_<k>` for the
//! k-th of several parallel moves, k from 0 in file order) and, in the correct model, `u_<id>`
//! (continuous MTZ position of a node on the path).
//!
//! The delivery row weighs each move by its messages, `sum n_e ((1 - P_e) - delta) x_e >= 0`
//! (`n_e = 1` when the file gives none); an energy budget adds `energy: sum energy_j x_e <= E`.
//! The gap limit is **not** in the LP: it constrains runs of consecutive moves, which needs
//! per-node run variables; the LP is then a relaxation of an instance with a gap limit, and a
//! comment in the file says so.

use crate::instance::{index_in, Instance};
use std::fmt::Write;

/// The variable name of every move (see the module docs), in file order.
fn var_names(inst: &Instance) -> Vec<String> {
    let mut order: Vec<usize> = (0..inst.moves.len()).collect();
    order.sort_by_key(|&k| (inst.moves[k].from, inst.moves[k].to, k));
    let mut names = vec![String::new(); inst.moves.len()];
    let mut i = 0;
    while i < order.len() {
        let m = &inst.moves[order[i]];
        let mut j = i;
        while j < order.len()
            && inst.moves[order[j]].from == m.from
            && inst.moves[order[j]].to == m.to
        {
            j += 1;
        }
        for (rank, &k) in order[i..j].iter().enumerate() {
            names[k] = if j - i == 1 {
                format!("x_{}_{}", m.from, m.to)
            } else {
                format!("x_{}_{}_{rank}", m.from, m.to)
            };
        }
        i = j;
    }
    names
}

/// Writes `coef var` terms, eight per line, as the right-hand part of an LP row.
fn terms(out: &mut String, items: &[(f64, String)]) {
    if items.is_empty() {
        out.push_str(" 0");
        return;
    }
    for (k, (c, v)) in items.iter().enumerate() {
        if k > 0 && k % 6 == 0 {
            out.push_str("\n   ");
        }
        let sign = if *c < 0.0 { "-" } else { "+" };
        let a = c.abs();
        if a == 1.0 {
            let _ = write!(out, " {sign} {v}");
        } else {
            let _ = write!(out, " {sign} {a} {v}");
        }
    }
}

fn row(out: &mut String, name: &str, items: &[(f64, String)], sense: &str, rhs: f64) {
    let _ = write!(out, " {name}:");
    terms(out, items);
    let _ = writeln!(out, " {sense} {rhs}");
}

/// The terms `coef x_e` of the moves with indices `ks` in `inst.moves`.
fn move_terms(adj: &Adj, ks: &[usize], coef: f64) -> Vec<(f64, String)> {
    ks.iter().map(|&k| (coef, adj.names[k].clone())).collect()
}

struct Adj {
    ids: Vec<u64>,
    ins: Vec<Vec<usize>>,
    outs: Vec<Vec<usize>>,
    names: Vec<String>,
}

fn adjacency(inst: &Instance) -> Adj {
    let order = inst.id_index();
    let pos = |id: u64| index_in(&order, id);
    let n = inst.nodes.len();
    let mut ins = vec![Vec::new(); n];
    let mut outs = vec![Vec::new(); n];
    for (k, m) in inst.moves.iter().enumerate() {
        if let (Some(a), Some(b)) = (pos(m.from), pos(m.to)) {
            outs[a].push(k);
            ins[b].push(k);
        }
    }
    Adj {
        ids: inst.nodes.iter().map(|n| n.id).collect(),
        ins,
        outs,
        names: var_names(inst),
    }
}

fn header(out: &mut String, inst: &Instance, title: &str) {
    let _ = writeln!(out, "\\ trackplan planning ILP: {title}");
    let _ = writeln!(out, "\\ {}", inst.summary());
}

fn objective_and_delta(out: &mut String, inst: &Instance, adj: &Adj) -> String {
    if inst.gap.is_some() {
        out.push_str("\\ the instance's gap limit is not modelled here: this LP relaxes it\n");
    }
    out.push_str("Minimize\n");
    let obj: Vec<(f64, String)> = inst
        .moves
        .iter()
        .zip(&adj.names)
        .map(|(m, v)| (m.cost_s, v.clone()))
        .collect();
    let _ = write!(out, " delay:");
    terms(out, &obj);
    out.push_str("\nSubject To\n");
    let mut dl: Vec<(f64, String)> = inst
        .moves
        .iter()
        .zip(&adj.names)
        .map(|(m, v)| {
            let w = (1.0 - m.p_ij) - inst.delta;
            (m.messages.map_or(w, |n| n * w), v.clone())
        })
        .filter(|(c, _)| *c != 0.0)
        .collect();
    if dl.is_empty() {
        if let Some(v) = adj.names.first() {
            dl.push((0.0, v.clone()));
        }
    }
    let mut s = String::new();
    row(&mut s, "delta_1f", &dl, ">=", 0.0);
    if let Some(budget_j) = inst.energy_budget_j {
        let en: Vec<(f64, String)> = inst
            .moves
            .iter()
            .zip(&adj.names)
            .filter_map(|(m, v)| m.energy_j.filter(|&e| e != 0.0).map(|e| (e, v.clone())))
            .collect();
        row(&mut s, "energy", &en, "<=", budget_j);
    }
    s
}

/// The start shared by both writers: the header comment, the objective and `Subject To`; returns
/// that text, the `delta_1f` row (written last by the callers) and the adjacency.
fn prologue(inst: &Instance, title: &str) -> (String, String, Adj) {
    let mut out = String::new();
    header(&mut out, inst, title);
    let adj = adjacency(inst);
    let delta_row = objective_and_delta(&mut out, inst, &adj);
    (out, delta_row, adj)
}

fn binaries(out: &mut String, adj: &Adj) {
    out.push_str("Binaries\n");
    for (k, v) in adj.names.iter().enumerate() {
        let sep = if k % 8 == 7 { "\n" } else { "" };
        let _ = write!(out, " {v}{sep}");
    }
    out.push_str("\nEnd\n");
}

/// The correct ILP (`docs/model.md`, sections 5 and 8.7), in CPLEX LP format:
/// - objective (1a): minimise `sum c_ij x_ij`;
/// - `flow_<p>`: one conservation row per node: `out - in = 1` at o, `in - out = 1` at d, `in - out = 0` elsewhere;
/// - `no_in_o`: nothing enters o; `no_out_d`: nothing leaves d;
/// - `indeg_<p>`: in-degree <= 1 (eq. 1e) for every p other than o;
/// - `delta_1f`: `sum n_e ((1 - P_e) - delta) x_e >= 0` (eq. 1f, weighted by messages);
/// - `energy`: `sum energy_j x_e <= E` when the instance has an energy budget;
/// - subtour elimination by Miller-Tucker-Zemlin (1960): `mtz_<i>_<j>`:
///   `u_i - u_j + n x_ij <= n - 1` for every move with head not o, `0 <= u_p <= n - 1`, `u_o = 0`;
///   along a used move `u_j >= u_i + 1`, so no cycle can be used;
/// - binaries `x_ij`.
pub fn write_lp(instance: &Instance) -> String {
    let (mut out, delta_row, adj) = prologue(
        instance,
        "correct model (conservation off o and d, MTZ subtour elimination)",
    );
    let n = instance.nodes.len();
    for p in 0..n {
        let id = adj.ids[p];
        let (sign_in, rhs) = if id == instance.o {
            (-1.0, 1.0)
        } else {
            (1.0, if id == instance.d { 1.0 } else { 0.0 })
        };
        let mut items = move_terms(&adj, &adj.ins[p], sign_in);
        items.extend(move_terms(&adj, &adj.outs[p], -sign_in));
        row(&mut out, &format!("flow_{id}"), &items, "=", rhs);
    }
    for p in 0..n {
        let id = adj.ids[p];
        let ins = move_terms(&adj, &adj.ins[p], 1.0);
        if id == instance.o {
            if !ins.is_empty() {
                row(&mut out, "no_in_o", &ins, "=", 0.0);
            }
        } else if !ins.is_empty() {
            row(&mut out, &format!("indeg_{id}"), &ins, "<=", 1.0);
        }
        if id == instance.d {
            let outs = move_terms(&adj, &adj.outs[p], 1.0);
            if !outs.is_empty() {
                row(&mut out, "no_out_d", &outs, "=", 0.0);
            }
        }
    }
    out.push_str(&delta_row);
    let nn = n as f64;
    for (m, v) in instance.moves.iter().zip(&adj.names) {
        if m.to == instance.o {
            continue;
        }
        let items = vec![
            (1.0, format!("u_{}", m.from)),
            (-1.0, format!("u_{}", m.to)),
            (nn, v.clone()),
        ];
        row(
            &mut out,
            &format!("mtz_{}", &v[2..]),
            &items,
            "<=",
            nn - 1.0,
        );
    }
    out.push_str("Bounds\n");
    for &id in &adj.ids {
        if id == instance.o {
            let _ = writeln!(out, " u_{id} = 0");
        } else {
            let _ = writeln!(out, " 0 <= u_{id} <= {}", n.saturating_sub(1));
        }
    }
    binaries(&mut out, &adj);
    out
}

/// The ILP exactly as printed in the paper, eq. (1a)-(1g), in CPLEX LP format: `out_o_1b`
/// (`sum_j x_oj = 1`), `in_d_1c` (`sum_i x_id = 1`), `cons_<p>_1d` (`in - out = 0` for **every**
/// p, o and d included), `indeg_<p>_1e` (`sum_i x_ip <= 1`), `delta_1f`, binaries (1g).
///
/// Why it is not a model of the planning problem: (1d) at o and d forces one move into o and one
/// out of d, so a solution is a closed circuit o -> ... -> d -> ... -> o, not a path; and nothing
/// eliminates subtours, so a cycle disjoint from the route (for instance a triangle of three
/// well-covered AUs, each move with `1 - P_ij - delta > 0`) satisfies (1d)-(1e) and adds slack to
/// (1f): the solver may buy the delivery ratio with moves the UAV never flies. Use [`write_lp`]
/// for the correct model.
pub fn write_lp_paper(instance: &Instance) -> String {
    let (mut out, delta_row, adj) = prologue(
        instance,
        "eq. (1a)-(1g) as printed in the paper (admits subtours; see trackplan docs)",
    );
    for p in 0..instance.nodes.len() {
        let id = adj.ids[p];
        if id == instance.o {
            let items = move_terms(&adj, &adj.outs[p], 1.0);
            row(&mut out, "out_o_1b", &items, "=", 1.0);
        }
        if id == instance.d {
            let items = move_terms(&adj, &adj.ins[p], 1.0);
            row(&mut out, "in_d_1c", &items, "=", 1.0);
        }
    }
    for p in 0..instance.nodes.len() {
        let id = adj.ids[p];
        let mut items = move_terms(&adj, &adj.ins[p], 1.0);
        items.extend(move_terms(&adj, &adj.outs[p], -1.0));
        row(&mut out, &format!("cons_{id}_1d"), &items, "=", 0.0);
    }
    for p in 0..instance.nodes.len() {
        let id = adj.ids[p];
        let items = move_terms(&adj, &adj.ins[p], 1.0);
        if !items.is_empty() {
            row(&mut out, &format!("indeg_{id}_1e"), &items, "<=", 1.0);
        }
    }
    out.push_str(&delta_row);
    binaries(&mut out, &adj);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{synth_instance, SynthConfig};

    fn small() -> Instance {
        synth_instance(&SynthConfig {
            width_m: 20.0,
            height_m: 20.0,
            n_stations: 2,
            seed: 3,
            ..SynthConfig::default()
        })
    }

    fn count(text: &str, prefix: &str) -> usize {
        text.lines()
            .filter(|l| l.trim_start().starts_with(prefix))
            .count()
    }

    #[test]
    fn correct_lp_structure() {
        let inst = small();
        let lp = write_lp(&inst);
        let n = inst.nodes.len();
        let m = inst.moves.len();
        for section in ["Minimize", "Subject To", "Bounds", "Binaries", "End"] {
            assert_eq!(count(&lp, section), 1, "{section}");
        }
        assert_eq!(count(&lp, "flow_"), n, "one conservation row per node");
        assert_eq!(count(&lp, "indeg_"), n - 1);
        assert_eq!(count(&lp, "no_in_o:"), 1);
        assert_eq!(count(&lp, "no_out_d:"), 1);
        assert_eq!(count(&lp, "delta_1f:"), 1);
        let into_o = inst.moves.iter().filter(|x| x.to == inst.o).count();
        assert_eq!(count(&lp, "mtz_"), m - into_o);
        let bin = lp.split("Binaries").nth(1).unwrap();
        assert_eq!(
            bin.split_whitespace()
                .filter(|t| t.starts_with("x_"))
                .count(),
            m
        );
        assert_eq!(count(&lp, &format!("u_{} = 0", inst.o)), 1);
        assert!(lp.lines().all(|l| l.len() < 255), "LP lines stay short");
    }

    #[test]
    fn parallel_moves_energy_and_gap() {
        use crate::synth::LayeredConfig;
        let mut inst = synth_instance(&SynthConfig {
            width_m: 20.0,
            height_m: 20.0,
            n_stations: 2,
            seed: 3,
            layered: Some(LayeredConfig {
                layers: 2,
                ..LayeredConfig::default()
            }),
            ..SynthConfig::default()
        });
        inst.gap = Some(crate::instance::InstanceGap {
            loss_threshold: 0.5,
            max_s: 3.0,
        });
        let lp = write_lp(&inst);
        let bin = lp.split("Binaries").nth(1).unwrap();
        let vars: Vec<&str> = bin
            .split_whitespace()
            .filter(|t| t.starts_with("x_"))
            .collect();
        let distinct: std::collections::BTreeSet<&str> = vars.iter().copied().collect();
        assert_eq!(vars.len(), inst.moves.len());
        assert_eq!(
            distinct.len(),
            vars.len(),
            "parallel moves get distinct names"
        );
        assert_eq!(count(&lp, "energy:"), 1);
        assert!(lp.contains("gap limit is not modelled"));
        let m = &inst.moves[0];
        let w = m.messages.unwrap() * ((1.0 - m.p_ij) - inst.delta);
        let delta_row = lp.split("delta_1f:").nth(1).unwrap();
        assert!(delta_row.contains(&format!("{}", w.abs())) || w == 0.0);
    }

    #[test]
    fn paper_lp_structure() {
        let inst = small();
        let lp = write_lp_paper(&inst);
        let n = inst.nodes.len();
        assert_eq!(count(&lp, "cons_"), n, "(1d) for every p, o and d included");
        assert_eq!(count(&lp, "out_o_1b:"), 1);
        assert_eq!(count(&lp, "in_d_1c:"), 1);
        assert_eq!(count(&lp, "mtz_"), 0, "no subtour elimination");
        assert!(!lp.contains("Bounds"));
        assert_eq!(count(&lp, "delta_1f:"), 1);
    }
}
