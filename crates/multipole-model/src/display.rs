//! The readable text form of a flat model (`multipole flat`). Expressions are printed by the
//! syntax crate's printer, so they read as the language does.

use std::fmt::Write as _;

use multipole_syntax::ast::{self, ExprKind};
use multipole_syntax::{Span, print_expr};

use crate::flat::*;
use crate::process::*;

fn ident(name: String) -> ast::Path {
    ast::Path::plain(
        &[ast::Ident {
            name: name.into(),
            span: Span::default(),
        }],
        Span::default(),
    )
}

fn num(v: f64) -> ast::Expr {
    let e = |kind| ast::Expr {
        kind,
        span: Span::default(),
    };
    if v < 0.0 {
        e(ExprKind::Unary {
            op: ast::UnaryOp::Neg,
            operand: Box::new(num(-v)),
        })
    } else {
        e(ExprKind::Number {
            value: v,
            text: format!("{v:?}"),
            unit: None,
        })
    }
}

fn to_ast(e: &Expr, name: &dyn Fn(VarId) -> String) -> ast::Expr {
    let mk = |kind| ast::Expr {
        kind,
        span: Span::default(),
    };
    match e {
        Expr::Num(v) => num(*v),
        Expr::Var(v) => mk(ExprKind::Path(ident(name(*v)))),
        Expr::Local(l) => mk(ExprKind::Path(ident(format!("_{l}")))),
        Expr::List(items) => mk(ExprKind::List(items.iter().map(|v| num(*v)).collect())),
        Expr::Unary(op, a) => mk(ExprKind::Unary {
            op: *op,
            operand: Box::new(to_ast(a, name)),
        }),
        Expr::Binary(op, a, b) => mk(ExprKind::Binary {
            op: *op,
            lhs: Box::new(to_ast(a, name)),
            rhs: Box::new(to_ast(b, name)),
        }),
        Expr::Call(f, args) => mk(ExprKind::Call {
            func: ast::Ident {
                name: f.name().into(),
                span: Span::default(),
            },
            args: args.iter().map(|a| to_ast(a, name)).collect(),
        }),
        Expr::If(c, a, b) => mk(ExprKind::If {
            cond: Box::new(to_ast(c, name)),
            then: Box::new(to_ast(a, name)),
            otherwise: Box::new(to_ast(b, name)),
        }),
    }
}

/// An expression of `model` as text, variables by dotted name, locals as `_0`, `_1`, ...
pub fn expr_text(model: &FlatModel, e: &Expr) -> String {
    print_expr(&to_ast(e, &|v| model.var_name(v).to_string()))
}

fn stmts_text(model: &FlatModel, stmts: &[Stmt], indent: usize, out: &mut String) {
    let pad = "    ".repeat(indent);
    for s in stmts {
        match s {
            Stmt::Set(l, e) => {
                let _ = writeln!(out, "{pad}_{l} = {};", expr_text(model, e));
            }
            Stmt::Break => {
                let _ = writeln!(out, "{pad}break;");
            }
            Stmt::Repeat(n, body) => {
                let _ = writeln!(out, "{pad}repeat {n} {{");
                stmts_text(model, body, indent + 1, out);
                let _ = writeln!(out, "{pad}}}");
            }
            Stmt::If(c, a, b) => {
                let _ = writeln!(out, "{pad}if {} {{", expr_text(model, c));
                stmts_text(model, a, indent + 1, out);
                if !b.is_empty() {
                    let _ = writeln!(out, "{pad}}} else {{");
                    stmts_text(model, b, indent + 1, out);
                }
                let _ = writeln!(out, "{pad}}}");
            }
        }
    }
}

fn names(model: &FlatModel, vars: &[VarId]) -> String {
    let n: Vec<_> = vars.iter().map(|v| model.var_name(*v)).collect();
    n.join(", ")
}

/// The flat model as text, for people: instances, variables, relations, states, splits, modes,
/// connections and processes, in the model's order.
pub fn flat_text(model: &FlatModel) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "scheme {}", model.name);
    let _ = writeln!(out, "\ninstances:");
    for i in &model.instances {
        let _ = writeln!(out, "    {}: {}", i.name, i.class);
    }
    let _ = writeln!(out, "\nvariables:");
    let vars: Vec<VarView> = (0..model.vars.len() as u32)
        .map(|i| model.view(VarId(i)))
        .collect();
    let width = vars.iter().map(|v| v.name.len()).max().unwrap_or(0);
    for (v, definition) in vars.iter().zip(model.definition_of_each()) {
        let mut line = format!("    {:width$}  {:6}", v.name, v.kind.keyword());
        if let Some(u) = &v.unit {
            let _ = write!(line, " [{u}]");
        }
        if let Some(x) = v.value.get() {
            let _ = write!(line, " = {x:?}");
        }
        if let Some(d) = definition {
            let _ = write!(line, " (= {})", expr_text(model, &d.get()));
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
    let _ = writeln!(out, "\nrelations:");
    for (i, r) in model.relations.iter().enumerate() {
        match &*r.kind.get() {
            RelKind::Equation { lhs, rhs } => {
                let _ = writeln!(
                    out,
                    "    r{i}: {} = {};",
                    expr_text(model, lhs),
                    expr_text(model, rhs)
                );
            }
            RelKind::Directed {
                inputs,
                outputs,
                body,
                ..
            } => {
                let outs: Vec<String> = outputs
                    .iter()
                    .map(|(v, l)| format!("{} <- _{l}", model.var_name(*v)))
                    .collect();
                let _ = writeln!(
                    out,
                    "    r{i}: rel ({}) from ({}) {{",
                    outs.join(", "),
                    names(model, inputs)
                );
                stmts_text(model, body, 2, &mut out);
                let _ = writeln!(out, "    }}");
            }
        }
    }
    if !model.states.is_empty() {
        let _ = writeln!(out, "\nstates:");
        for s in &model.states {
            let mut line = format!(
                "    der {} = {};",
                model.var_name(s.var),
                expr_text(model, &s.der.get())
            );
            if let Some((lo, hi)) = s.limit.as_deref() {
                let _ = write!(
                    line,
                    "  limit [{}, {}]",
                    expr_text(model, lo),
                    expr_text(model, hi)
                );
            }
            let _ = writeln!(out, "{line}");
        }
    }
    if !model.splits.is_empty() {
        let _ = writeln!(out, "\nsplits:");
        for s in &model.splits {
            let _ = writeln!(
                out,
                "    {} stands for {}",
                model.var_name(s.var),
                model.var_name(s.partner)
            );
        }
    }
    if !model.modes.is_empty() {
        let _ = writeln!(out, "\nmodes:");
        for m in &model.modes {
            let _ = writeln!(
                out,
                "    {}: on {}; off {};",
                model.var_name(m.var),
                expr_text(model, &m.on),
                expr_text(model, &m.off)
            );
        }
    }
    let _ = writeln!(out, "\nconnections:");
    for b in &model.bindings {
        let _ = writeln!(out, "    {} = {}", model.var_name(b.a), model.var_name(b.b));
    }
    if let Some(p) = &model.static_process {
        let _ = writeln!(out, "\nstatic:");
        sweeps_text(model, &p.sweeps, &mut out);
        iterate_text(&p.iterate, &mut out);
        inputs_text(model, &p.inputs, &mut out);
        records_text(model, &p.records, &p.plots, &mut out);
    }
    if let Some(p) = &model.dynamic_process {
        let _ = writeln!(out, "\ndynamic:");
        sweeps_text(model, &p.sweeps, &mut out);
        let _ = writeln!(
            out,
            "    method {:?}, step {}, until {:?}, init {:?}",
            p.method,
            p.step.map_or("default".to_string(), |s| format!("{s:?}")),
            p.until,
            p.init
        );
        if p.rtol.is_some() || p.atol.is_some() {
            let tol = |t: Option<f64>| t.map_or("default".to_string(), |v| format!("{v:?}"));
            let _ = writeln!(
                out,
                "    tolerance rel {}, abs {}",
                tol(p.rtol),
                tol(p.atol)
            );
        }
        iterate_text(&p.iterate, &mut out);
        inputs_text(model, &p.inputs, &mut out);
        records_text(model, &p.records, &p.plots, &mut out);
    }
    out
}

fn sweeps_text(model: &FlatModel, sweeps: &[Sweep], out: &mut String) {
    for s in sweeps {
        let _ = writeln!(
            out,
            "    sweep {} over {} values from {:?} to {:?}",
            model.var_name(s.var),
            s.values.len(),
            s.values.first().copied().unwrap_or(f64::NAN),
            s.values.last().copied().unwrap_or(f64::NAN)
        );
    }
}

fn iterate_text(it: &LoopSettings, out: &mut String) {
    let _ = writeln!(
        out,
        "    iterate {:?} max {} adjust {:?} abs {:?} rel {:?}",
        it.method, it.max_iter, it.adjust, it.abs_tol, it.rel_tol
    );
}

fn inputs_text(model: &FlatModel, inputs: &[InputSource], out: &mut String) {
    for i in inputs {
        let _ = writeln!(out, "    input {} = {:?}", model.var_name(i.var), i.source);
    }
}

fn records_text(model: &FlatModel, records: &[Record], plots: &[Plot], out: &mut String) {
    for r in records {
        let rate = match r.rate {
            None => String::new(),
            Some(RecordRate::Every(dt)) => format!(" every {dt:?}"),
            Some(RecordRate::Each(n)) => format!(" each {n}"),
        };
        let _ = writeln!(out, "    record {}{rate}", names(model, &r.vars));
    }
    for p in plots {
        let x = match p.x {
            PlotAxis::Time => "time".to_string(),
            PlotAxis::Var(v) => model.var_name(v).to_string(),
        };
        let _ = writeln!(
            out,
            "    plot {:?} {} against {x}",
            p.title,
            names(model, &p.ys)
        );
    }
}
