//! A small reference evaluator of plans, for tests: it runs the steps on an array of values,
//! solves blocks by Newton's method with a finite-difference Jacobian and Gaussian elimination,
//! and runs relation blocks statement by statement. It is an oracle for the planner's tests,
//! written plainly; the interpreter of the run crate is the fast one.

use multipole_model::{Expr, FlatModel, RelKind, Stmt, VarId, eval};
use multipole_plan::{Block, Plan, ResidualForm, Step};

/// Values of every variable after running `plan` on `model`'s given values (parameters,
/// inputs, states); connected variables get their representative's value.
pub fn run_plan(model: &FlatModel, plan: &Plan) -> Result<Vec<f64>, String> {
    let mut x: Vec<f64> = model
        .vars
        .iter()
        .map(|v| v.value.get().unwrap_or(f64::NAN))
        .collect();
    steps(model, &plan.steps, &mut x)?;
    for &(alias, rep) in &plan.aliases {
        x[alias.index()] = x[rep.index()];
    }
    Ok(x)
}

fn steps(model: &FlatModel, steps_: &[Step], x: &mut [f64]) -> Result<(), String> {
    for s in steps_ {
        match s {
            Step::Assign(a) => {
                let v = eval(&a.expr.get(), &|id| x[id.index()], &[]);
                x[a.var.index()] = v;
            }
            Step::Call(c) => call(model, c.rel.index(), &c.outputs, x),
            Step::Block(b) => block(model, b, x)?,
        }
    }
    Ok(())
}

fn call(model: &FlatModel, rel: usize, outputs: &[VarId], x: &mut [f64]) {
    let kind = model.relations[rel].kind.get();
    let RelKind::Directed {
        outputs: outs,
        locals,
        body,
        ..
    } = &*kind
    else {
        return;
    };
    let mut l = vec![f64::NAN; *locals as usize];
    run_stmts(body, x, &mut l);
    for (i, (_, local)) in outs.iter().enumerate() {
        if let Some(v) = outputs.get(i) {
            x[v.index()] = l[*local as usize];
        }
    }
}

/// Runs statements; returns true when a `break` leaves them.
fn run_stmts(stmts: &[Stmt], x: &[f64], l: &mut Vec<f64>) -> bool {
    for s in stmts {
        match s {
            Stmt::Set(i, e) => {
                let v = eval(e, &|id| x[id.index()], l);
                l[*i as usize] = v;
            }
            Stmt::If(c, a, b) => {
                let branch = if eval(c, &|id| x[id.index()], l) != 0.0 {
                    a
                } else {
                    b
                };
                if run_stmts(branch, x, l) {
                    return true;
                }
            }
            Stmt::Repeat(n, body) => {
                for _ in 0..*n {
                    if run_stmts(body, x, l) {
                        break;
                    }
                }
            }
            Stmt::Break => return true,
        }
    }
    false
}

/// The residuals of a block at the guesses `g`.
fn residuals(model: &FlatModel, b: &Block, g: &[f64], x: &mut [f64]) -> Result<Vec<f64>, String> {
    for (t, v) in b.tears.iter().zip(g) {
        x[t.var.index()] = *v;
    }
    steps(model, &b.steps, x)?;
    let r = b
        .residuals
        .iter()
        .zip(g)
        .map(|(r, guess)| match &r.form {
            ResidualForm::Update => x[r.tear.index()] - guess,
            ResidualForm::Zero(e) => eval(e, &|id| x[id.index()], &[]),
        })
        .collect();
    Ok(r)
}

fn norm(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn block(model: &FlatModel, b: &Block, x: &mut [f64]) -> Result<(), String> {
    let n = b.tears.len();
    let mut g: Vec<f64> = b.tears.iter().map(|t| t.start).collect();
    // Residuals are listed per tear in the same order as the tears.
    let mut r = residuals(model, b, &g, x)?;
    for _ in 0..200 {
        let scale = g.iter().map(|v| v.abs()).fold(1.0, f64::max);
        if norm(&r) <= 1e-12 * scale {
            break;
        }
        // Jacobian by forward differences.
        let mut jac = vec![vec![0.0; n]; n];
        for j in 0..n {
            let h = 1e-7 * g[j].abs().max(1.0);
            let mut gp = g.clone();
            gp[j] += h;
            let rp = residuals(model, b, &gp, x)?;
            for i in 0..n {
                jac[i][j] = (rp[i] - r[i]) / h;
            }
        }
        let dx = solve_linear(jac, r.iter().map(|v| -v).collect()).ok_or("singular Jacobian")?;
        // Damped step: halve until the residual falls.
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = g.iter().zip(&dx).map(|(a, d)| a + lambda * d).collect();
            let rt = residuals(model, b, &trial, x)?;
            if norm(&rt) < norm(&r) || lambda < 1e-6 {
                g = trial;
                r = rt;
                break;
            }
            lambda *= 0.5;
        }
    }
    // Leave the slots at the converged guesses.
    residuals(model, b, &g, x)?;
    for (t, v) in b.tears.iter().zip(&g) {
        x[t.var.index()] = *v;
    }
    let scale = g.iter().map(|v| v.abs()).fold(1.0, f64::max);
    if norm(&r) > 1e-9 * scale {
        return Err(format!(
            "block {} did not converge: residual {:e}",
            b.id,
            norm(&r)
        ));
    }
    Ok(())
}

/// Gaussian elimination with partial pivoting.
fn solve_linear(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let pivot_row = a[col].clone();
        for row in col + 1..n {
            let f = a[row][col] / pivot_row[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| a[i][k] * x[k]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    Some(x)
}

/// Evaluates an expression on computed values (for checks).
pub fn value_of(e: &Expr, x: &[f64]) -> f64 {
    eval(e, &|id| x[id.index()], &[])
}
