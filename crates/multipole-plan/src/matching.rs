//! Causal assignment: which node computes which unknown class.
//!
//! Relation blocks compute their outputs (their direction is fixed), parameter definitions their
//! parameter. Equations are then assigned in two passes: propagation (an equation with one
//! unknown left must compute it, as CoCoViLa's forward chaining does), then a matching of least
//! cost in the bipartite equation-unknown graph of what remains (the loops), where explicit
//! directions are cheap and numerical or branch-choosing ones dear (see [`cost`]).

use std::collections::{BTreeMap, HashMap, VecDeque};

use multipole_model::VarId;
use nonmax::NonMaxU32;
use petgraph::unionfind::UnionFind;

use crate::invert::{Direction, Inversion};
use crate::problem::{NodeKind, Problem};
use multipole_model::groups::Groups;

/// The result: for each node the classes it computes, for each class the node computing it.
#[derive(Debug)]
pub(crate) struct Assignment {
    /// The classes each node computes: see [`Assignment::outputs`].
    outputs: Groups<VarId>,
    /// The node computing each class, by representative: see [`Assignment::computed_by`]. Four
    /// bytes a class: a large model has millions.
    computed_by: Vec<Option<NonMaxU32>>,
    /// Nodes that could compute nothing: over-determined.
    pub left_over: Vec<usize>,
    /// Nodes whose output was already computed by another fixed-direction node.
    pub conflicts: Vec<(usize, VarId, usize)>,
}

impl Assignment {
    /// The classes node `n` computes.
    pub fn outputs(&self, n: usize) -> &[VarId] {
        self.outputs.get(n)
    }

    /// The node computing the class `rep` represents, if any.
    pub fn computed_by(&self, rep: VarId) -> Option<usize> {
        self.computed_by[rep.index()].map(|n| n.get() as usize)
    }
}

pub(crate) fn assign(p: &Problem<'_>) -> Assignment {
    let n_nodes = p.nodes.len();
    let n_vars = p.rep.len();
    // A large model has millions of nodes and classes: four bytes a node for its one output
    // (`single`; a relation block's, the only node that may compute several, aside), four a
    // class for the node computing it.
    let mut single: Vec<u32> = vec![NONE; n_nodes];
    let mut block_outputs: Vec<(usize, Vec<VarId>)> = Vec::new();
    let mut computed_by: Vec<Option<NonMaxU32>> = vec![None; n_vars];
    let mut conflicts = Vec::new();
    let mut left_over = Vec::new();

    // Fixed directions first.
    for (i, node) in p.nodes.iter().enumerate() {
        let outs: &[VarId] = match &node.kind {
            NodeKind::Directed(d) => &d.outputs,
            NodeKind::Fixed { var, .. } => std::slice::from_ref(var),
            NodeKind::Equation(_) => continue,
        };
        let mut computes = Vec::new();
        for &o in outs {
            if p.known[o.index()].is_some() {
                // Computing something known: over-determined.
                continue;
            }
            match computed_by[o.index()] {
                Some(other) => conflicts.push((i, o, other.get() as usize)),
                None => {
                    computed_by[o.index()] = NonMaxU32::new(i as u32);
                    computes.push(o);
                }
            }
        }
        match computes[..] {
            [] => left_over.push(i),
            [o] if matches!(node.kind, NodeKind::Fixed { .. }) => single[i] = o.0,
            _ => block_outputs.push((i, computes)),
        }
    }

    // Propagation: an equation with one uncomputed unknown must compute it.
    let is_eq = |i: usize| matches!(p.nodes[i].kind, NodeKind::Equation(_));
    let mut open: Vec<u32> = vec![0; n_nodes];
    let mut queue = VecDeque::new();
    for (i, count) in open.iter_mut().enumerate() {
        if !is_eq(i) {
            continue;
        }
        *count = p.unknowns(i).len() as u32;
        if *count == 1 {
            queue.push_back(i);
        }
    }
    // Newly computed classes lower the count of the equations that mention them.
    let settle = |v: VarId, open: &mut Vec<u32>, queue: &mut VecDeque<usize>| {
        for m in p.uses(v) {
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
        let Some(&u) = p
            .unknowns(i)
            .iter()
            .find(|u| computed_by[u.index()].is_none())
        else {
            continue;
        };
        assigned[i] = true;
        computed_by[u.index()] = NonMaxU32::new(i as u32);
        single[i] = u.0;
        open[i] = 0;
        settle(u, &mut open, &mut queue);
    }
    drop(open);

    // Matching over what is left: the loops. Each direction has a cost (below); within each
    // connected part of what is left, a matching of least total cost is found by successive
    // shortest augmenting paths; a part too large for that is matched greedily, cheap
    // directions first.
    let rest: Vec<usize> = (0..n_nodes).filter(|&i| is_eq(i) && !assigned[i]).collect();
    drop(assigned);
    let mut candidates = Candidates {
        rest: &rest,
        lists: Vec::with_capacity(rest.len()),
    };
    for &e in &rest {
        let mut c: Vec<(u32, VarId)> = p
            .unknowns(e)
            .iter()
            .filter(|u| computed_by[u.index()].is_none())
            .map(|&u| (cost(&p.direction(e, u)), u))
            .collect();
        c.sort_unstable();
        candidates
            .lists
            .push(c.into_iter().map(|(c, u)| (u, c)).collect());
    }
    let mut matched_node = Matched {
        rest: &rest,
        classes: vec![None; rest.len()],
    };
    for part in parts(&rest, &candidates) {
        if part.len() <= MAX_OPTIMAL {
            least_cost(&part, &candidates, &mut matched_node, &mut computed_by);
        } else {
            for limit in [COST_INVERTED, COST_BRANCH, COST_LOSSY] {
                for &e in &part {
                    if matched_node.get(e).is_none() {
                        augment(e, limit, &candidates, &mut matched_node, &mut computed_by);
                    }
                }
            }
        }
    }
    for (&e, matched) in rest.iter().zip(&matched_node.classes) {
        match matched {
            Some(v) => single[e] = v.0,
            None => left_over.push(e),
        }
    }
    drop(candidates);
    drop(matched_node);
    left_over.sort_unstable();
    // One table, not a vector a node: a large model has millions of nodes.
    let mut table = Groups::with_capacity(n_nodes, n_nodes);
    let mut blocks = block_outputs.into_iter().peekable();
    for (i, &o) in single.iter().enumerate() {
        match blocks.next_if(|b| b.0 == i) {
            Some((_, outs)) => table.push(outs),
            None => table.push((o != NONE).then_some(VarId(o))),
        }
    }
    Assignment {
        outputs: table,
        computed_by,
        left_over,
        conflicts,
    }
}

/// The directions each equation left to match may take, with their costs, cheapest first: by
/// node, for the equations left only (`rest`, in node order). A large model has millions of
/// nodes and few of them, or none, in loops: a list for every node was 120 MB at the 10⁶ mesh,
/// which has no loop.
struct Candidates<'r> {
    rest: &'r [usize],
    lists: Vec<Vec<(VarId, u32)>>,
}

impl Candidates<'_> {
    /// Node `e`'s candidates; none for a node not left to match.
    fn get(&self, e: usize) -> &[(VarId, u32)] {
        self.rest
            .binary_search(&e)
            .map_or(&[], |i| self.lists[i].as_slice())
    }
}

/// The class each equation left to match computes, if matched so far: by node, for those
/// equations only, as [`Candidates`].
struct Matched<'r> {
    rest: &'r [usize],
    classes: Vec<Option<VarId>>,
}

impl Matched<'_> {
    /// The class node `e` is matched with; none for a node not left to match.
    fn get(&self, e: usize) -> Option<VarId> {
        self.rest
            .binary_search(&e)
            .ok()
            .and_then(|i| self.classes[i])
    }

    /// Matches node `e`, one of the equations left, with `v`; returns what it was matched with.
    fn set(&mut self, e: usize, v: VarId) -> Option<VarId> {
        let i = self
            .rest
            .binary_search(&e)
            .expect("only an equation left to match is matched");
        self.classes[i].replace(v)
    }
}

/// No output in `assign`'s table of single outputs.
const NONE: u32 = u32::MAX;

/// The cost of computing a variable in a direction: alone on one side 0; by inverting
/// arithmetic 1; through an inverse defined everywhere (a square root squared, `ln`
/// exponentiated) 2; numerically, as a residual, because it occurs more than once 3; through an
/// inverse with a restricted domain or a branch (`ln` of an `exp`, an even root) 10, which may fail
/// or pick another solution; under a lossy function (only as a residual) 12.
fn cost<E>(d: &Direction<E>) -> u32 {
    match d {
        Direction::Explicit(s) => match s.inversion {
            Inversion::None => 0,
            Inversion::Linear => COST_INVERTED,
            Inversion::Total => 2,
            Inversion::Restricted => COST_BRANCH,
        },
        Direction::Implicit => 3,
        Direction::Lossy(_) => COST_LOSSY,
    }
}

const COST_INVERTED: u32 = 1;
const COST_BRANCH: u32 = 10;
const COST_LOSSY: u32 = 12;

/// The largest part (in equations) matched at least cost; larger ones are matched greedily.
const MAX_OPTIMAL: usize = 400;

/// The connected parts of the equations left and their candidates, each in equation order.
fn parts(rest: &[usize], candidates: &Candidates<'_>) -> Vec<Vec<usize>> {
    // Equations joined through the candidates they share (indices into `rest`).
    let mut sets = UnionFind::<usize>::new(rest.len());
    let mut first_eq: HashMap<VarId, usize> = HashMap::new();
    for (i, list) in candidates.lists.iter().enumerate() {
        for &(v, _) in list {
            let other = *first_eq.entry(v).or_insert(i);
            sets.union(i, other);
        }
    }
    // Keyed by each part's first equation, so parts come in equation order.
    let mut first: HashMap<usize, usize> = HashMap::new();
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (i, &e) in rest.iter().enumerate() {
        let key = *first.entry(sets.find_mut(i)).or_insert(e);
        groups.entry(key).or_default().push(e);
    }
    groups.into_values().collect()
}

/// A matching of least total cost in one part, by successive shortest augmenting paths
/// (Bellman-Ford on the residual graph, whose matched edges cost their negative).
fn least_cost(
    part: &[usize],
    candidates: &Candidates<'_>,
    matched_node: &mut Matched<'_>,
    computed_by: &mut [Option<NonMaxU32>],
) {
    let cost_of = |e: usize, v: VarId| {
        candidates
            .get(e)
            .iter()
            .find(|c| c.0 == v)
            .map_or(i64::MAX / 4, |c| i64::from(c.1))
    };
    for &start in part {
        let mut dist_eq: HashMap<usize, i64> = HashMap::from([(start, 0)]);
        let mut dist_var: BTreeMap<VarId, i64> = BTreeMap::new();
        let mut reached_by: HashMap<VarId, usize> = HashMap::new();
        let mut queue = VecDeque::from([start]);
        while let Some(a) = queue.pop_front() {
            let da = dist_eq[&a];
            for &(v, c) in candidates.get(a) {
                if matched_node.get(a) == Some(v) {
                    continue;
                }
                let dv = da + i64::from(c);
                if dist_var.get(&v).is_none_or(|&old| dv < old) {
                    dist_var.insert(v, dv);
                    reached_by.insert(v, a);
                    if let Some(b) = computed_by[v.index()]
                        .map(|b| b.get() as usize)
                        .filter(|&b| matched_node.get(b) == Some(v))
                    {
                        let db = dv - cost_of(b, v);
                        if dist_eq.get(&b).is_none_or(|&old| db < old) {
                            dist_eq.insert(b, db);
                            queue.push_back(b);
                        }
                    }
                }
            }
        }
        // The cheapest free class reached (the smallest id among equals).
        let best = dist_var
            .iter()
            .filter(|(v, _)| computed_by[v.index()].is_none())
            .min_by_key(|(v, d)| (**d, **v))
            .map(|(v, _)| *v);
        let Some(mut v) = best else { continue };
        loop {
            let a = reached_by[&v];
            let prev = matched_node.set(a, v);
            computed_by[v.index()] = NonMaxU32::new(a as u32);
            match prev {
                Some(pv) if a != start => v = pv,
                _ => break,
            }
        }
    }
}

/// Looks for an augmenting path from the free equation `start`, breadth-first, through
/// directions costing at most `limit`; flips it when found. Only classes not computed by a fixed
/// direction or by propagation take part.
fn augment(
    start: usize,
    limit: u32,
    candidates: &Candidates<'_>,
    matched_node: &mut Matched<'_>,
    computed_by: &mut [Option<NonMaxU32>],
) -> bool {
    // parent of a class: the equation that reached it.
    let mut parent: HashMap<VarId, usize> = HashMap::new();
    let mut queue = VecDeque::from([start]);
    let mut visited_eq = std::collections::HashSet::from([start]);
    while let Some(e) = queue.pop_front() {
        for &(v, c) in candidates.get(e) {
            if parent.contains_key(&v) || c > limit {
                continue;
            }
            match computed_by[v.index()] {
                None => {
                    // Found a free class: flip the path back to `start`.
                    parent.insert(v, e);
                    let mut v = v;
                    loop {
                        let e = parent[&v];
                        let prev = matched_node.set(e, v);
                        computed_by[v.index()] = NonMaxU32::new(e as u32);
                        match prev {
                            Some(pv) if e != start => v = pv,
                            _ => return true,
                        }
                    }
                }
                Some(owner) if matched_node.get(owner.get() as usize) == Some(v) => {
                    let owner = owner.get() as usize;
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
