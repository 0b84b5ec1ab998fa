//! Lowering of syntax-tree expressions and relation blocks to flat expressions over variable ids,
//! with the name, function and argument checks.

use std::collections::HashMap;

use crate::eval;
use multipole_syntax::ast::{self, ExprKind, StmtKind};
use multipole_syntax::{Code, Diagnostic, Span};

use crate::builtins::{self, Builtin};
use crate::flat::{Expr, Stmt, VarId};

/// What a name in an expression may refer to.
pub(crate) trait Names {
    /// The variable with this name, or an error message why it may not be used here.
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>>;
    /// Names that exist, for "did you mean" notes.
    fn candidates(&self) -> Vec<String>;
    /// A dotted name (`inst.member`), where the context allows one (a process's source
    /// arguments); `None` where it does not (in a class, a class reaches others through poles).
    fn dotted(&self, _path: &str) -> Option<Result<VarId, (Code, String)>> {
        None
    }
}

pub(crate) struct Lowerer<'a> {
    pub diags: &'a mut Vec<Diagnostic>,
}

/// The character classes of a name, for comparing shapes: `K` and `E` are alike (capitals),
/// `K` and `d` are not.
fn shape(c: char) -> u8 {
    if c.is_uppercase() {
        0
    } else if c.is_lowercase() {
        1
    } else if c.is_ascii_digit() {
        2
    } else {
        3
    }
}

/// A "did you mean" note for a misspelt `name`: the candidates within an edit distance of a
/// third of its length (Damerau-Levenshtein, by strsim), nearest first; among equals, the one of
/// the same shape (capitals, small letters, digits where `name` has them), then the closest in
/// length, the longest shared start, and the alphabet, so the hint never depends on the order
/// of `candidates`. Up to three are named (one for a name of one or two letters): the nearest,
/// and those at most one edit further.
pub(crate) fn did_you_mean<S: AsRef<str>>(name: &str, candidates: &[S]) -> Option<String> {
    nearest(name, candidates.iter().map(|c| (c.as_ref(), 0)))
}

/// [`did_you_mean`] with a rank of each candidate's kind (lower first), after the distance and
/// the shape: what the user is likelier to have meant (a given parameter before a derived one).
pub(crate) fn did_you_mean_ranked(name: &str, candidates: &[(String, u8)]) -> Option<String> {
    nearest(name, candidates.iter().map(|(c, rank)| (c.as_str(), *rank)))
}

/// The least number of edits between two ASCII names that their letters alone show, whatever
/// their order (the larger of the two counts of letters one has and the other has not): never
/// more than the Damerau-Levenshtein distance, since an insertion, a deletion or a substitution
/// changes either count by at most one and a transposition changes neither. It takes a pass
/// over each name where the distance takes a table of both, and rules out nearly every name of
/// a large scheme. None when either name is not ASCII.
fn letters_apart(a: &str, b: &str) -> Option<usize> {
    if !a.is_ascii() || !b.is_ascii() {
        return None;
    }
    let mut count = [0i32; 128];
    for c in a.bytes() {
        count[c as usize] += 1;
    }
    for c in b.bytes() {
        count[c as usize] -= 1;
    }
    let (more, fewer) = count.iter().fold((0, 0), |(m, f), &c| {
        (m + c.max(0) as usize, f + (-c).max(0) as usize)
    });
    Some(more.max(fewer))
}

/// The hint of [`did_you_mean_ranked`] over any candidates.
fn nearest<'c>(name: &str, candidates: impl Iterator<Item = (&'c str, u8)>) -> Option<String> {
    let len = |c: &str| c.chars().count();
    let limit = (len(name).max(2) / 3).max(1);
    let prefix = |c: &str| {
        name.chars()
            .zip(c.chars())
            .take_while(|(a, b)| a == b)
            .count()
    };
    let unlike = |c: &str| {
        name.chars()
            .zip(c.chars())
            .filter(|(a, b)| shape(*a) != shape(*b))
            .count()
    };
    let mut near: Vec<(usize, &str, u8)> = candidates
        .filter(|&(c, _)| c != name && letters_apart(name, c).is_none_or(|d| d <= limit))
        .map(|(c, rank)| (strsim::damerau_levenshtein(name, c), c, rank))
        .filter(|(d, _, _)| *d <= limit)
        .collect();
    // The parts a name is made of (its runs of letters and of digits) say more of what was
    // meant than the edit distance: `IEH4_12_3` shares `IEH`, `12` and `3` with `IEH3_12`, a
    // junction of that shape, and only `IEH` and `4` with `IEH4_13`, which is nearer by edits.
    let mine = parts(name);
    let shared = |c: &str| parts(c).iter().filter(|p| mine.contains(p)).count();
    near.sort_by(|(da, a, ra), (db, b, rb)| {
        shared(b)
            .cmp(&shared(a))
            .then_with(|| da.cmp(db))
            .then_with(|| unlike(a).cmp(&unlike(b)))
            .then_with(|| ra.cmp(rb))
            .then_with(|| len(name).abs_diff(len(a)).cmp(&len(name).abs_diff(len(b))))
            .then_with(|| prefix(b).cmp(&prefix(a)))
            .then_with(|| a.cmp(b))
    });
    near.dedup_by(|x, y| x.1 == y.1);
    let best = near.iter().map(|x| x.0).min()?;
    // A name of one or two letters is near too many: only the nearest is named.
    let most = if len(name) <= 2 { 1 } else { 3 };
    let named: Vec<String> = near
        .iter()
        .filter(|(d, _, _)| *d <= best + 1)
        .take(most)
        .map(|(_, c, _)| format!("`{c}`"))
        .collect();
    Some(match named.as_slice() {
        [one] => format!("did you mean {one}?"),
        [rest @ .., last] => format!("did you mean {} or {last}?", rest.join(", ")),
        [] => return None,
    })
}

/// The runs of letters and of digits of a name, in lower case: `IEH4_12_3` is `ieh`, `4`,
/// `12`, `3`.
fn parts(name: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut last: Option<bool> = None;
    for c in name.chars() {
        let kind = if c.is_ascii_digit() {
            Some(true)
        } else if c.is_alphabetic() {
            Some(false)
        } else {
            None
        };
        match kind {
            None => last = None,
            Some(k) if last == Some(k) => {
                if let Some(p) = out.last_mut() {
                    p.extend(c.to_lowercase());
                }
            }
            Some(k) => {
                out.push(c.to_lowercase().collect());
                last = Some(k);
            }
        }
    }
    out
}

impl Lowerer<'_> {
    fn error(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    /// Lowers an expression; `locals` are the names of a relation block in scope.
    pub fn expr(&mut self, e: &ast::Expr, names: &dyn Names, locals: &Scopes) -> Expr {
        match &e.kind {
            ExprKind::Number { value, .. } => Expr::Num(*value),
            ExprKind::Bool(b) => Expr::Num(if *b { 1.0 } else { 0.0 }),
            ExprKind::Path(p) => self.name(p, names, locals),
            ExprKind::Unary { op, operand } => {
                Expr::Unary(*op, Box::new(self.expr(operand, names, locals)))
            }
            ExprKind::Binary { op, lhs, rhs } => Expr::Binary(
                *op,
                Box::new(self.expr(lhs, names, locals)),
                Box::new(self.expr(rhs, names, locals)),
            ),
            ExprKind::If {
                cond,
                then,
                otherwise,
            } => Expr::If(
                Box::new(self.expr(cond, names, locals)),
                Box::new(self.expr(then, names, locals)),
                Box::new(self.expr(otherwise, names, locals)),
            ),
            ExprKind::List(_) => {
                self.error(
                    Diagnostic::new(
                        Code::ListMisuse,
                        e.span,
                        "a list where a number is expected",
                    )
                    .with_primary_label("lists are only table columns of `interp`"),
                );
                Expr::Num(f64::NAN)
            }
            ExprKind::Call { func, args } => self.call(e.span, func, args, names, locals),
        }
    }

    fn name(&mut self, p: &ast::Path, names: &dyn Names, locals: &Scopes) -> Expr {
        if p.len() != 1
            && let Some(found) = names.dotted(&p.dotted())
        {
            return match found {
                Ok(v) => Expr::Var(v),
                Err((code, why)) => {
                    self.error(
                        Diagnostic::new(
                            code,
                            p.span,
                            format!("`{}` cannot be used here", p.dotted()),
                        )
                        .with_primary_label(why),
                    );
                    Expr::Num(f64::NAN)
                }
            };
        }
        if p.len() != 1 {
            self.error(
                Diagnostic::new(
                    Code::UnknownName,
                    p.span,
                    format!("dotted name `{}` in a class", p.dotted()),
                )
                .with_primary_label("a class reaches other components only through its poles")
                .with_note("connect a pole in the scheme instead"),
            );
            return Expr::Num(f64::NAN);
        }
        let name = p.first_name();
        if let Some(l) = locals.get(name) {
            return Expr::Local(l);
        }
        match names.var(name) {
            Some(Ok(v)) => return Expr::Var(v),
            Some(Err((code, why))) => {
                self.error(
                    Diagnostic::new(code, p.span, format!("`{name}` cannot be used here"))
                        .with_primary_label(why),
                );
                return Expr::Num(f64::NAN);
            }
            None => {}
        }
        if let Some(c) = builtins::constant(name) {
            return Expr::Num(c);
        }
        let mut d = Diagnostic::new(Code::UnknownName, p.span, format!("unknown name `{name}`"))
            .with_primary_label("not a member, local or constant");
        let mut cands = names.candidates();
        cands.extend(locals.names());
        if let Some(note) = did_you_mean(name, &cands) {
            d = d.with_note(note);
        }
        self.error(d);
        Expr::Num(f64::NAN)
    }

    fn call(
        &mut self,
        span: Span,
        func: &ast::Ident,
        args: &[ast::Expr],
        names: &dyn Names,
        locals: &Scopes,
    ) -> Expr {
        let Some(b) = Builtin::from_name(&func.name) else {
            let all: Vec<String> = Builtin::ALL.iter().map(|b| b.name().to_string()).collect();
            let mut d = Diagnostic::new(
                Code::UnknownFunction,
                func.span,
                format!("unknown function `{}`", func.name),
            )
            .with_primary_label("not a built-in function");
            if let Some(note) = did_you_mean(&func.name, &all) {
                d = d.with_note(note);
            }
            self.error(d);
            return Expr::Num(f64::NAN);
        };
        if args.len() != b.arity() {
            self.error(
                Diagnostic::new(
                    Code::WrongArguments,
                    span,
                    format!(
                        "`{}` takes {} argument{}, {} given",
                        b.name(),
                        b.arity(),
                        if b.arity() == 1 { "" } else { "s" },
                        args.len()
                    ),
                )
                .with_note(format!("{}: {}", b.name(), b.doc())),
            );
            return Expr::Num(f64::NAN);
        }
        let mut lowered = Vec::with_capacity(args.len());
        for (i, a) in args.iter().enumerate() {
            if b.list_argument(i) {
                lowered.push(self.list(a));
            } else {
                lowered.push(self.expr(a, names, locals));
            }
        }
        if b == Builtin::Interp
            && let (Expr::List(xs), Expr::List(ys)) = (&lowered[1], &lowered[2])
        {
            if xs.len() != ys.len() || xs.is_empty() {
                self.error(
                    Diagnostic::new(
                        Code::ListMisuse,
                        args[2].span,
                        format!(
                            "table columns of different lengths ({} and {})",
                            xs.len(),
                            ys.len()
                        ),
                    )
                    .with_label(args[1].span, "the x column"),
                );
            } else if xs.windows(2).any(|w| w[1] <= w[0]) {
                self.error(
                    Diagnostic::new(
                        Code::ListMisuse,
                        args[1].span,
                        "the x column of a table must increase",
                    )
                    .with_primary_label("not strictly increasing"),
                );
            }
        }
        Expr::Call(b, lowered)
    }

    /// A constant list, such as a table column.
    pub fn list(&mut self, e: &ast::Expr) -> Expr {
        let ExprKind::List(items) = &e.kind else {
            self.error(
                Diagnostic::new(Code::ListMisuse, e.span, "a list `[...]` is expected here")
                    .with_primary_label("a table column"),
            );
            return Expr::List(vec![]);
        };
        let mut values = Vec::with_capacity(items.len());
        for item in items {
            match self.constant(item) {
                Some(v) => values.push(v),
                None => values.push(f64::NAN),
            }
        }
        Expr::List(values)
    }

    /// Evaluates a constant expression (numbers, constants, functions; no variables).
    pub fn constant(&mut self, e: &ast::Expr) -> Option<f64> {
        let lowered = self.expr(e, &NoNames, &Scopes::default());
        let mut ok = true;
        lowered.visit_vars(&mut |_| ok = false);
        let v = eval(&lowered, &|_| f64::NAN, &[]);
        ok.then_some(v)
    }

    /// Lowers a relation block. `outputs` take locals `0..outputs.len()`; the inputs are
    /// variables.
    pub fn rel_body(
        &mut self,
        body: &ast::Block,
        names: &dyn Names,
        outputs: &[(String, Span)],
        inputs: &HashMap<String, VarId>,
        params: &dyn Fn(&str) -> Option<VarId>,
    ) -> (Vec<Stmt>, u32) {
        let mut rel = RelCx {
            outputs: outputs.iter().map(|o| o.0.clone()).collect(),
            inputs,
            params,
            next_local: outputs.len() as u32,
            in_repeat: 0,
        };
        let mut scopes = Scopes::default();
        scopes.push();
        for (i, (name, _)) in outputs.iter().enumerate() {
            scopes.define_hidden(name, i as u32);
        }
        let mut assigned = vec![false; outputs.len()];
        let stmts = self.block(&body.stmts, names, &mut scopes, &mut rel, &mut assigned);
        for (i, (name, span)) in outputs.iter().enumerate() {
            if !assigned[i] {
                self.error(
                    Diagnostic::new(
                        Code::RelOutputUnassigned,
                        *span,
                        format!("output `{name}` is not assigned on every path"),
                    )
                    .with_label(body.span, "in this block")
                    .with_note("assign it in every branch of every `if`, and outside `repeat`"),
                );
            }
        }
        (stmts, rel.next_local)
    }

    fn block(
        &mut self,
        stmts: &[ast::Stmt],
        names: &dyn Names,
        scopes: &mut Scopes,
        rel: &mut RelCx<'_>,
        assigned: &mut [bool],
    ) -> Vec<Stmt> {
        let mut out = Vec::with_capacity(stmts.len());
        for s in stmts {
            match &s.kind {
                StmtKind::Let { name, value } => {
                    let v = self.rel_expr(value, names, scopes, rel, assigned);
                    if rel.outputs.iter().any(|o| *o == name.name)
                        || rel.inputs.contains_key(name.name.as_str())
                    {
                        self.error(
                            Diagnostic::new(
                                Code::RelScope,
                                name.span,
                                format!(
                                    "`let {}` hides an input or output of the relation",
                                    name.name
                                ),
                            )
                            .with_primary_label("choose another name"),
                        );
                    }
                    let local = rel.next_local;
                    rel.next_local += 1;
                    scopes.define(&name.name, local);
                    out.push(Stmt::Set(local, v));
                }
                StmtKind::Assign { name, value } => {
                    let v = self.rel_expr(value, names, scopes, rel, assigned);
                    if let Some(i) = rel.outputs.iter().position(|o| *o == name.name) {
                        assigned[i] = true;
                        out.push(Stmt::Set(i as u32, v));
                    } else if let Some(l) = scopes.get(&name.name) {
                        out.push(Stmt::Set(l, v));
                    } else {
                        let mut d = Diagnostic::new(
                            Code::RelScope,
                            name.span,
                            format!(
                                "`{}` is not an output or a `let` of this relation",
                                name.name
                            ),
                        )
                        .with_primary_label("cannot assign here");
                        if rel.inputs.contains_key(name.name.as_str()) {
                            d = d.with_note("inputs of a relation are read-only");
                        } else {
                            d = d
                                .with_note("list it among the outputs: `rel (.., name) from (..)`");
                        }
                        self.error(d);
                    }
                }
                StmtKind::If {
                    cond,
                    then,
                    otherwise,
                } => {
                    let c = self.rel_expr(cond, names, scopes, rel, assigned);
                    let mut a_then = assigned.to_vec();
                    scopes.push();
                    let t = self.block(&then.stmts, names, scopes, rel, &mut a_then);
                    scopes.pop();
                    let mut a_else = assigned.to_vec();
                    scopes.push();
                    let e = match otherwise.as_deref() {
                        None => vec![],
                        Some(ast::Else::Block(b)) => {
                            self.block(&b.stmts, names, scopes, rel, &mut a_else)
                        }
                        Some(ast::Else::If(s)) => {
                            self.block(std::slice::from_ref(s), names, scopes, rel, &mut a_else)
                        }
                    };
                    scopes.pop();
                    for i in 0..assigned.len() {
                        assigned[i] = a_then[i] && a_else[i];
                    }
                    out.push(Stmt::If(c, t, e));
                }
                StmtKind::Repeat { count, body } => {
                    // Assignments inside a loop are not definite: `break` may leave it early.
                    let mut inner = assigned.to_vec();
                    scopes.push();
                    rel.in_repeat += 1;
                    let b = self.block(&body.stmts, names, scopes, rel, &mut inner);
                    rel.in_repeat -= 1;
                    scopes.pop();
                    out.push(Stmt::Repeat(*count, b));
                }
                StmtKind::Break => {
                    if rel.in_repeat == 0 {
                        self.error(
                            Diagnostic::new(
                                Code::BreakOutsideRepeat,
                                s.span,
                                "`break` outside `repeat`",
                            )
                            .with_primary_label("nothing to leave"),
                        );
                    }
                    out.push(Stmt::Break);
                }
            }
        }
        out
    }

    fn rel_expr(
        &mut self,
        e: &ast::Expr,
        names: &dyn Names,
        scopes: &Scopes,
        rel: &RelCx<'_>,
        assigned: &[bool],
    ) -> Expr {
        let view = RelNames { rel, names };
        let lowered = self.expr(e, &view, scopes);
        // Outputs read before they are surely assigned.
        let mut bad = Vec::new();
        visit_locals(&lowered, &mut |l| {
            let i = l as usize;
            if i < assigned.len() && !assigned[i] {
                bad.push(i);
            }
        });
        bad.sort_unstable();
        bad.dedup();
        for i in bad {
            self.error(
                Diagnostic::new(
                    Code::RelScope,
                    e.span,
                    format!("output `{}` is read before it is assigned", rel.outputs[i]),
                )
                .with_primary_label("in this expression"),
            );
        }
        lowered
    }
}

struct RelCx<'a> {
    outputs: Vec<String>,
    inputs: &'a HashMap<String, VarId>,
    params: &'a dyn Fn(&str) -> Option<VarId>,
    next_local: u32,
    in_repeat: u32,
}

/// Inside a relation block only its inputs are visible as variables.
struct RelNames<'a, 'b> {
    rel: &'a RelCx<'b>,
    names: &'a dyn Names,
}

impl Names for RelNames<'_, '_> {
    fn var(&self, name: &str) -> Option<Result<VarId, (Code, String)>> {
        if let Some(v) = self.rel.inputs.get(name) {
            return Some(Ok(*v));
        }
        // Parameters are known before any relation runs: a block may read them unlisted.
        if let Some(v) = (self.rel.params)(name) {
            return Some(Ok(v));
        }
        self.names.var(name).map(|_| {
            Err((
                Code::RelScope,
                format!("`{name}` is a member of the class but not an input of this relation"),
            ))
        })
    }

    fn candidates(&self) -> Vec<String> {
        self.rel.inputs.keys().cloned().collect()
    }
}

/// No variables at all: constant expressions.
pub(crate) struct NoNames;

impl Names for NoNames {
    fn var(&self, _: &str) -> Option<Result<VarId, (Code, String)>> {
        None
    }
    fn candidates(&self) -> Vec<String> {
        vec![]
    }
}

/// Nested scopes of a relation block's locals.
#[derive(Default)]
pub(crate) struct Scopes {
    frames: Vec<Vec<(String, u32, bool)>>,
}

impl Scopes {
    fn push(&mut self) {
        self.frames.push(Vec::new());
    }
    fn pop(&mut self) {
        self.frames.pop();
    }
    fn define(&mut self, name: &str, local: u32) {
        if let Some(f) = self.frames.last_mut() {
            f.push((name.to_string(), local, true));
        }
    }
    /// An output's local: reachable by name, but not listed as a `let`.
    fn define_hidden(&mut self, name: &str, local: u32) {
        if let Some(f) = self.frames.last_mut() {
            f.push((name.to_string(), local, false));
        }
    }
    fn get(&self, name: &str) -> Option<u32> {
        self.frames
            .iter()
            .rev()
            .flat_map(|f| f.iter().rev())
            .find(|(n, _, _)| n == name)
            .map(|(_, l, _)| *l)
    }
    fn names(&self) -> Vec<String> {
        self.frames
            .iter()
            .flatten()
            .filter(|(_, _, listed)| *listed)
            .map(|(n, _, _)| n.clone())
            .collect()
    }
}

fn visit_locals(e: &Expr, f: &mut impl FnMut(u32)) {
    match e {
        Expr::Local(l) => f(*l),
        Expr::Num(_) | Expr::Var(_) | Expr::List(_) => {}
        Expr::Unary(_, a) => visit_locals(a, f),
        Expr::Binary(_, a, b) => {
            visit_locals(a, f);
            visit_locals(b, f);
        }
        Expr::Call(_, args) => args.iter().for_each(|a| visit_locals(a, f)),
        Expr::If(c, a, b) => {
            visit_locals(c, f);
            visit_locals(a, f);
            visit_locals(b, f);
        }
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    proptest! {
        /// The letters two names differ by never exceed their Damerau-Levenshtein distance, so
        /// that ruling a candidate out by them never loses a hint: names over a few letters,
        /// so that many are near one another, transpositions and repeats included.
        #[test]
        fn letters_apart_is_at_most_the_edit_distance(a in "[ab1_]{0,8}", b in "[ab1_]{0,8}") {
            let d = strsim::damerau_levenshtein(&a, &b);
            prop_assert!(letters_apart(&a, &b).unwrap() <= d, "{a} {b} {d}");
        }
    }

    #[test]
    fn letters_apart_counts_what_one_name_has_and_the_other_has_not() {
        assert_eq!(letters_apart("n1_0", "m1_0"), Some(1));
        assert_eq!(letters_apart("ab", "ba"), Some(0));
        assert_eq!(letters_apart("n12_3", "n1"), Some(3));
        assert_eq!(letters_apart("p", "π"), None);
    }
}
