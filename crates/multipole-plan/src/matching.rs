//! Causal assignment: which node computes which unknown class.
//!
//! Relation blocks compute their outputs (their direction is fixed), parameter definitions their
//! parameter. Equations are then assigned in two passes: propagation (an equation with one
//! unknown left must compute it, as CoCoViLa's forward chaining does), then a maximum matching in
//! the bipartite equation-unknown graph of what remains (augmenting paths, found breadth-first),
//! first over the explicit directions only, then over every direction.

use std::collections::VecDeque;

use multipole_model::VarId;

use crate::invert::Direction;
use crate::problem::{NodeKind, Problem};

/// The result: for each node the classes it computes, for each class the node computing it.
#[derive(Debug)]
pub(crate) struct Assignment {
    pub outputs: Vec<Vec<VarId>>,
    pub computed_by: Vec<Option<usize>>,
    /// Nodes that could compute nothing: over-determined.
    pub left_over: Vec<usize>,
    /// Nodes whose output was already computed by another fixed-direction node.
    pub conflicts: Vec<(usize, VarId, usize)>,
}

pub(crate) fn assign(p: &Problem<'_>) -> Assignment {
    let n_nodes = p.nodes.len();
    let n_vars = p.rep.len();
    let mut outputs: Vec<Vec<VarId>> = vec![Vec::new(); n_nodes];
    let mut computed_by: Vec<Option<usize>> = vec![None; n_vars];
    let mut conflicts = Vec::new();
    let mut left_over = Vec::new();

    // Fixed directions first.
    for (i, node) in p.nodes.iter().enumerate() {
        let outs: Vec<VarId> = match &node.kind {
            NodeKind::Directed { outputs, .. } => outputs.clone(),
            NodeKind::Fixed { var, .. } => vec![*var],
            NodeKind::Equation { .. } => continue,
        };
        let mut any = false;
        for o in outs {
            if p.known[o.index()].is_some() {
                // Computing something known: over-determined.
                continue;
            }
            match computed_by[o.index()] {
                Some(other) => conflicts.push((i, o, other)),
                None => {
                    computed_by[o.index()] = Some(i);
                    outputs[i].push(o);
                    any = true;
                }
            }
        }
        if !any {
            left_over.push(i);
        }
    }

    // Propagation: an equation with one uncomputed unknown must compute it.
    let is_eq = |i: usize| matches!(p.nodes[i].kind, NodeKind::Equation { .. });
    let mut open: Vec<usize> = vec![0; n_nodes];
    let mut queue = VecDeque::new();
    for (i, count) in open.iter_mut().enumerate() {
        if !is_eq(i) {
            continue;
        }
        *count = p.nodes[i].unknowns.len();
        if *count == 1 {
            queue.push_back(i);
        }
    }
    // Newly computed classes lower the count of the equations that mention them.
    let settle = |v: VarId, open: &mut Vec<usize>, queue: &mut VecDeque<usize>| {
        for &m in &p.uses[v.index()] {
            if is_eq(m) && open[m] > 0 {
                open[m] -= 1;
                if open[m] == 1 {
                    queue.push_back(m);
                }
            }
        }
    };
    // Classes computed by the fixed directions.
    for (v, by) in computed_by.iter().enumerate() {
        if by.is_some() {
            settle(VarId(v as u32), &mut open, &mut queue);
        }
    }
    let mut assigned = vec![false; n_nodes];
    while let Some(i) = queue.pop_front() {
        if assigned[i] || open[i] != 1 {
            continue;
        }
        let Some(&u) = p.nodes[i]
            .unknowns
            .iter()
            .find(|u| computed_by[u.index()].is_none())
        else {
            continue;
        };
        assigned[i] = true;
        computed_by[u.index()] = Some(i);
        outputs[i].push(u);
        open[i] = 0;
        settle(u, &mut open, &mut queue);
    }

    // Matching over what is left. Each equation lists its candidates best first: a variable
    // alone on one side, then one the equation can be solved for, then the rest (numerically).
    let rest: Vec<usize> = (0..n_nodes).filter(|&i| is_eq(i) && !assigned[i]).collect();
    let mut candidates: Vec<Vec<(VarId, bool)>> = vec![Vec::new(); n_nodes];
    for &e in &rest {
        let mut c: Vec<(u8, VarId)> = p.nodes[e]
            .unknowns
            .iter()
            .filter(|u| computed_by[u.index()].is_none())
            .map(|&u| {
                let rank = match p.nodes[e].direction(u) {
                    Direction::Explicit(s) if !s.inverted => 0,
                    Direction::Explicit(_) => 1,
                    _ => 2,
                };
                (rank, u)
            })
            .collect();
        c.sort_unstable();
        candidates[e] = c.into_iter().map(|(rank, u)| (u, rank < 2)).collect();
    }
    let mut matched_node: Vec<Option<VarId>> = vec![None; n_nodes];
    for pass in 0..2 {
        for &e in &rest {
            if matched_node[e].is_some() {
                continue;
            }
            augment(
                e,
                pass == 0,
                &candidates,
                &mut matched_node,
                &mut computed_by,
            );
        }
    }
    for &e in &rest {
        match matched_node[e] {
            Some(v) => outputs[e].push(v),
            None => left_over.push(e),
        }
    }
    left_over.sort_unstable();
    Assignment {
        outputs,
        computed_by,
        left_over,
        conflicts,
    }
}

/// Looks for an augmenting path from the free equation `start`, breadth-first; flips it when
/// found. Only classes not computed by a fixed direction or by propagation take part.
fn augment(
    start: usize,
    explicit_only: bool,
    candidates: &[Vec<(VarId, bool)>],
    matched_node: &mut [Option<VarId>],
    computed_by: &mut [Option<usize>],
) -> bool {
    // parent of a class: the equation that reached it.
    let mut parent: std::collections::HashMap<VarId, usize> = std::collections::HashMap::new();
    let mut queue = VecDeque::from([start]);
    let mut visited_eq = std::collections::HashSet::from([start]);
    while let Some(e) = queue.pop_front() {
        for &(v, explicit) in &candidates[e] {
            if parent.contains_key(&v) || (explicit_only && !explicit) {
                continue;
            }
            match computed_by[v.index()] {
                None => {
                    // Found a free class: flip the path back to `start`.
                    parent.insert(v, e);
                    let mut v = v;
                    loop {
                        let e = parent[&v];
                        let prev = matched_node[e];
                        matched_node[e] = Some(v);
                        computed_by[v.index()] = Some(e);
                        match prev {
                            Some(pv) if e != start => v = pv,
                            _ => return true,
                        }
                    }
                }
                Some(owner) if matched_node[owner] == Some(v) => {
                    // Matched in this phase: it may move.
                    parent.insert(v, e);
                    if visited_eq.insert(owner) {
                        queue.push_back(owner);
                    }
                }
                // Computed by a fixed direction or by propagation: it stays.
                Some(_) => {}
            }
        }
    }
    false
}
