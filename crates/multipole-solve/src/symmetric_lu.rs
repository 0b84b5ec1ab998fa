//! A supernodal LU on a symmetric structure, pivoting on the diagonal: the symmetric strategy
//! of UMFPACK's and SuperLU's (T. A. Davis, *Direct Methods for Sparse Linear Systems*, SIAM
//! 2006, §7.3 and §8; J. W. Demmel et al., *A supernodal approach to sparse partial
//! pivoting*, SIAM J. Matrix Anal. Appl. 20 (1999), for the left-looking supernodal updates).
//!
//! A Newton matrix `I - h γ J` of a network (a mesh of volumes joined by resistors) has a
//! pattern that is symmetric, or nearly, and a strong diagonal. Ordered for a symmetric
//! pattern (approximate minimum degree on `A + Aᵀ`) and factorised with its diagonal as the
//! pivots, its factors `L` and `U` have the structure of the Cholesky factor of `A + Aᵀ` and
//! its transpose, known before any number is computed. A partial-pivoting LU must instead
//! allow for any row interchange: faer's bounds the factors by the Cholesky factor of `AᵀA`
//! in a column order (COLAMD), which on a 316 x 316 mesh holds about twice the entries, and
//! every solve reads them all.
//!
//! A diagonal pivot is taken only where it is at least [`PIVOT_THRESHOLD`] times the largest
//! entry below it in its column (every multiplier at most `1 / PIVOT_THRESHOLD`); where one is
//! not, the factorisation fails with the column, and [`crate::sparse_lu`] factorises the
//! matrix with partial pivoting instead.
//!
//! The structure (faer's symbolic supernodal Cholesky of `A + Aᵀ` in its AMD order, with
//! faer's relaxed supernodes) is analysed once; each factorisation scatters the matrix's
//! values into it through a table made at the analysis, then factorises supernode by
//! supernode, left-looking: the updates from the earlier supernodes that reach a supernode's
//! columns, as dense products (faer's matrix product where they are large), then the
//! supernode's own dense diagonal block.

use faer::linalg::matmul::matmul;
use faer::sparse::SymbolicSparseColMat;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::{Accum, MatMut, MatRef, Par, Side};

/// A diagonal pivot is taken where it is at least this many times the largest entry below it
/// in its column (after the updates): every multiplier of `L` is then at most 100. The solves
/// are those of Newton's iterations, which tolerate a less accurate step, but not a growth of
/// the factors without bound.
pub const PIVOT_THRESHOLD: f64 = 0.01;

/// Products smaller than this many multiply-adds are done by the loops here: faer's matrix
/// product costs more to set up than they do.
const SMALL_PRODUCT: usize = 4096;

/// Why a factorisation on the diagonal failed: the column (of the matrix as given) whose
/// diagonal pivot was zero, or too small against the entries below it. A value that is not a
/// number is carried through, as the band LU and faer's carry it, for Newton's iteration to
/// reject: partial pivoting would do no better with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PivotRefused {
    pub column: usize,
}

/// The fraction of a pattern's off-diagonal entries whose transposed entry is in it too.
/// `pattern` is column-compressed: `col_ptr` (`n + 1`) and `row_idx`, each column's rows
/// sorted and distinct.
pub fn symmetry(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> f64 {
    let has = |i: usize, j: usize| {
        row_idx[col_ptr[j]..col_ptr[j + 1]]
            .binary_search(&i)
            .is_ok()
    };
    let (mut off, mut matched) = (0usize, 0usize);
    for j in 0..n {
        for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
            if i != j {
                off += 1;
                matched += usize::from(has(j, i));
            }
        }
    }
    if off == 0 {
        1.0
    } else {
        matched as f64 / off as f64
    }
}

/// The symmetric structure, its factors and their working space.
pub struct SymmetricLu {
    /// `fwd[k]`: the original index of the `k`-th in the order; `inv` its inverse.
    fwd: Vec<usize>,
    inv: Vec<usize>,
    /// The first column of each supernode, and `n` last.
    begin: Vec<usize>,
    /// Each supernode's rows below its diagonal block (in the order, ascending), from
    /// `pattern_ptr[s]`.
    pattern_ptr: Vec<usize>,
    pattern: Vec<usize>,
    /// The supernode of each column.
    supernode_of: Vec<u32>,
    /// Where each supernode's `L` (its rows, diagonal block first, by its columns, column-major)
    /// and `U` (its columns by the rows below, column-major) begin in `l` and `u`.
    l_ptr: Vec<usize>,
    u_ptr: Vec<usize>,
    l: Vec<f64>,
    u: Vec<f64>,
    /// Where each entry of the matrix (in its column-compressed order) goes: an index of `l`,
    /// or of `u` offset by `l.len()`.
    dest: Vec<usize>,
    /// Working space: each row's place in the supernode being factorised; the supernodes
    /// waiting to update each supernode (linked lists), and where each is in its pattern.
    place: Vec<usize>,
    head: Vec<usize>,
    next: Vec<usize>,
    at: Vec<usize>,
    product: Vec<f64>,
    /// The right-hand side in the order, for the solves.
    work: std::cell::RefCell<Vec<f64>>,
}

const NONE: usize = usize::MAX;

impl SymmetricLu {
    /// The analysis of a square pattern (column-compressed, each column's rows sorted and
    /// distinct): its order, its supernodes and where each entry goes. `Err` where faer's
    /// analysis fails (out of memory).
    pub fn new(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Result<SymmetricLu, String> {
        // The upper triangle of A + Aᵀ with the diagonal, column by column.
        let mut upper: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                let (lo, hi) = if i < j { (i, j) } else { (j, i) };
                if lo != hi {
                    upper[hi].push(lo);
                }
            }
        }
        let mut s_ptr = Vec::with_capacity(n + 1);
        let mut s_idx = Vec::new();
        s_ptr.push(0usize);
        for col in &mut upper {
            col.sort_unstable();
            col.dedup();
            s_idx.extend_from_slice(col);
            s_ptr.push(s_idx.len());
        }
        drop(upper);
        let s = SymbolicSparseColMat::new_checked(n, n, s_ptr, None, s_idx);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(s.as_ref(), Side::Upper, SymmetricOrdering::Amd, params)
                .map_err(|e| format!("the analysis of the pattern failed: {e:?}"))?;
        let (fwd, inv): (Vec<usize>, Vec<usize>) = match symbolic.perm() {
            Some(p) => {
                let (f, i) = p.arrays();
                (f.to_vec(), i.to_vec())
            }
            None => ((0..n).collect(), (0..n).collect()),
        };
        // The supernodes and the rows below each. faer takes a simplicial structure where the
        // factor is too sparse to gain from supernodes (a diagonal): a supernode a column.
        let mut begin = Vec::new();
        let mut pattern_ptr = Vec::new();
        let mut pattern = Vec::new();
        match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(sn) => {
                begin.extend_from_slice(sn.supernode_begin());
                for s in 0..sn.n_supernodes() {
                    pattern_ptr.push(pattern.len());
                    pattern.extend_from_slice(sn.supernode(s).pattern());
                }
            }
            SymbolicCholeskyRaw::Simplicial(sc) => {
                let (ptr, idx) = (sc.col_ptr(), sc.row_idx());
                for j in 0..n {
                    begin.push(j);
                    pattern_ptr.push(pattern.len());
                    pattern.extend(idx[ptr[j]..ptr[j + 1]].iter().filter(|&&i| i > j));
                }
            }
        }
        begin.push(n);
        pattern_ptr.push(pattern.len());
        let ns = begin.len() - 1;
        let mut supernode_of = vec![0u32; n];
        let (mut l_ptr, mut u_ptr) = (Vec::with_capacity(ns + 1), Vec::with_capacity(ns + 1));
        let (mut l_len, mut u_len) = (0usize, 0usize);
        for s in 0..ns {
            let (f, e) = (begin[s], begin[s + 1]);
            supernode_of[f..e].fill(s as u32);
            let (w, r) = (e - f, pattern_ptr[s + 1] - pattern_ptr[s]);
            l_ptr.push(l_len);
            u_ptr.push(u_len);
            l_len += (w + r) * w;
            u_len += w * r;
        }
        l_ptr.push(l_len);
        u_ptr.push(u_len);
        let mut lu = SymmetricLu {
            fwd,
            inv,
            begin,
            pattern_ptr,
            pattern,
            supernode_of,
            l_ptr,
            u_ptr,
            l: Vec::new(),
            u: Vec::new(),
            dest: Vec::with_capacity(row_idx.len()),
            place: vec![0; n],
            head: vec![NONE; ns],
            next: vec![NONE; ns],
            at: vec![0; ns],
            product: Vec::new(),
            work: std::cell::RefCell::new(vec![0.0; n]),
        };
        lu.l = try_zeroed(l_len)?;
        lu.u = try_zeroed(u_len)?;
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                let d = lu.destination(lu.inv[i], lu.inv[j]).ok_or_else(|| {
                    format!("the analysis left out the entry ({i}, {j}) of the pattern")
                })?;
                lu.dest.push(d);
            }
        }
        Ok(lu)
    }

    /// The number of entries the factors hold (with the zeros of relaxed supernodes).
    #[cfg(test)]
    pub fn factor_len(&self) -> usize {
        self.l.len() + self.u.len()
    }

    fn supernodes(&self) -> usize {
        self.begin.len() - 1
    }

    fn pattern_of(&self, s: usize) -> &[usize] {
        &self.pattern[self.pattern_ptr[s]..self.pattern_ptr[s + 1]]
    }

    /// Supernode `s`'s factors, for the solves.
    fn panel(&self, s: usize) -> Panel<'_> {
        let (f, e) = (self.begin[s], self.begin[s + 1]);
        let pattern = self.pattern_of(s);
        Panel {
            f,
            e,
            w: e - f,
            m: e - f + pattern.len(),
            pattern,
            l: &self.l[self.l_ptr[s]..self.l_ptr[s + 1]],
            u: &self.u[self.u_ptr[s]..self.u_ptr[s + 1]],
        }
    }

    /// Where entry `(i, j)` of the ordered matrix is kept: an index of `l`, or of `u` offset by
    /// `l.len()`.
    fn destination(&self, i: usize, j: usize) -> Option<usize> {
        if i >= j {
            let s = self.supernode_of[j] as usize;
            let (f, e) = (self.begin[s], self.begin[s + 1]);
            let m = e - f + self.pattern_of(s).len();
            let row = if i < e {
                i - f
            } else {
                e - f + self.pattern_of(s).binary_search(&i).ok()?
            };
            Some(self.l_ptr[s] + (j - f) * m + row)
        } else {
            let s = self.supernode_of[i] as usize;
            let (f, e) = (self.begin[s], self.begin[s + 1]);
            if j < e {
                let m = e - f + self.pattern_of(s).len();
                Some(self.l_ptr[s] + (j - f) * m + (i - f))
            } else {
                let k = self.pattern_of(s).binary_search(&j).ok()?;
                Some(self.l.len() + self.u_ptr[s] + k * (e - f) + (i - f))
            }
        }
    }

    /// Factorises the matrix whose values, in the analysed pattern's column-compressed order,
    /// are `values`.
    pub fn factor(&mut self, values: impl IntoIterator<Item = f64>) -> Result<(), PivotRefused> {
        self.l.fill(0.0);
        self.u.fill(0.0);
        let l_len = self.l.len();
        for (&d, v) in self.dest.iter().zip(values) {
            if d < l_len {
                self.l[d] += v;
            } else {
                self.u[d - l_len] += v;
            }
        }
        self.head.fill(NONE);
        for s in 0..self.supernodes() {
            self.update(s);
            self.factor_supernode(s)?;
            self.wait(s, 0);
        }
        Ok(())
    }

    /// Puts supernode `d` in the list of the supernode its pattern reaches at `at`, to update
    /// it; nowhere if its pattern ends before.
    fn wait(&mut self, d: usize, at: usize) {
        if let Some(&row) = self.pattern_of(d).get(at) {
            let t = self.supernode_of[row] as usize;
            self.at[d] = at;
            self.next[d] = self.head[t];
            self.head[t] = d;
        }
    }

    /// Subtracts from supernode `s` the products of the earlier supernodes that reach its
    /// columns, and moves each on to the next supernode it reaches.
    fn update(&mut self, s: usize) {
        let (f, e) = (self.begin[s], self.begin[s + 1]);
        let w = e - f;
        let (p0, p1) = (self.pattern_ptr[s], self.pattern_ptr[s + 1]);
        let m = w + (p1 - p0);
        for (k, i) in (f..e).enumerate() {
            self.place[i] = k;
        }
        for k in p0..p1 {
            self.place[self.pattern[k]] = w + k - p0;
        }
        let mut d = std::mem::replace(&mut self.head[s], NONE);
        while d != NONE {
            let following = self.next[d];
            let (q0, q1) = (self.pattern_ptr[d], self.pattern_ptr[d + 1]);
            let rd = &self.pattern[q0..q1];
            let wd = self.begin[d + 1] - self.begin[d];
            let md = wd + rd.len();
            let a = self.at[d];
            let b = a + rd[a..].partition_point(|&i| i < e);
            // The product of d's L rows `rd[a..]` and its U columns `rd[a..]`: the block of
            // s's columns `rd[a..b]` (all of it) and s's U rows `rd[a..b]` beyond them.
            let rows = rd.len() - a;
            let (ld, ud) = (self.l_ptr[d], self.u_ptr[d]);
            let l_rows = ld + wd + a..ld + md * wd;
            self.product.clear();
            self.product.resize(rows * (b - a), 0.0);
            product(
                &mut self.product,
                rows,
                b - a,
                &self.l[l_rows.clone()],
                md,
                &self.u[ud + a * wd..ud + rd.len() * wd],
                wd,
                wd,
            );
            let ls = self.l_ptr[s];
            for (jj, &j) in rd[a..b].iter().enumerate() {
                let col = &mut self.l[ls + (j - f) * m..ls + (j - f + 1) * m];
                let t = &self.product[jj * rows..(jj + 1) * rows];
                for (&i, &v) in rd[a..].iter().zip(t) {
                    col[self.place[i]] -= v;
                }
            }
            if b < rd.len() {
                let (rows, cols) = (b - a, rd.len() - b);
                self.product.clear();
                self.product.resize(rows * cols, 0.0);
                product(
                    &mut self.product,
                    rows,
                    cols,
                    &self.l[l_rows],
                    md,
                    &self.u[ud + b * wd..ud + rd.len() * wd],
                    wd,
                    wd,
                );
                let us = self.u_ptr[s];
                for (kk, &k) in rd[b..].iter().enumerate() {
                    let c = self.place[k] - w;
                    let col = &mut self.u[us + c * w..us + (c + 1) * w];
                    let t = &self.product[kk * rows..(kk + 1) * rows];
                    for (&i, &v) in rd[a..b].iter().zip(t) {
                        col[i - f] -= v;
                    }
                }
            }
            self.wait(d, b);
            d = following;
        }
    }

    /// Factorises supernode `s`, its updates done: its diagonal block `L₁₁ U₁₁` on the
    /// diagonal, then `L₂₁ = A₂₁ U₁₁⁻¹` and `U₁₂ = L₁₁⁻¹ A₁₂`.
    fn factor_supernode(&mut self, s: usize) -> Result<(), PivotRefused> {
        let (f, e) = (self.begin[s], self.begin[s + 1]);
        let w = e - f;
        let r = self.pattern_ptr[s + 1] - self.pattern_ptr[s];
        let m = w + r;
        let block = &mut self.l[self.l_ptr[s]..self.l_ptr[s + 1]];
        for k in 0..w {
            let (done, rest) = block.split_at_mut((k + 1) * m);
            let col = &mut done[k * m..];
            let pivot = col[k];
            let refused = PivotRefused {
                column: self.fwd[f + k],
            };
            // `max` passes over a NaN, and a NaN pivot fails no comparison: it is carried on.
            let largest = col[k + 1..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if pivot == 0.0 || largest * PIVOT_THRESHOLD > pivot.abs() {
                return Err(refused);
            }
            let inverse = 1.0 / pivot;
            for v in &mut col[k + 1..] {
                *v *= inverse;
            }
            // The rest of the supernode's columns: right-looking within the block.
            let col = &done[k * m..];
            for j in 0..w - k - 1 {
                let target = &mut rest[j * m..(j + 1) * m];
                let ukj = target[k];
                if ukj != 0.0 {
                    for (t, &l) in target[k + 1..].iter_mut().zip(&col[k + 1..]) {
                        *t -= l * ukj;
                    }
                }
            }
        }
        // U₁₂ = L₁₁⁻¹ A₁₂, column by column of U₁₂ (w rows each).
        let u = &mut self.u[self.u_ptr[s]..self.u_ptr[s + 1]];
        for c in 0..r {
            let x = &mut u[c * w..(c + 1) * w];
            for t in 0..w {
                let xt = x[t];
                if xt != 0.0 {
                    let l = &block[t * m + t + 1..t * m + w];
                    for (xi, &li) in x[t + 1..].iter_mut().zip(l) {
                        *xi -= li * xt;
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A x = b` (or `Aᵀ x = b` where `transpose`) in place, with the factors of the last
    /// factorisation that succeeded.
    pub fn solve(&self, b: &mut [f64], transpose: bool) {
        let mut y = self.work.borrow_mut();
        for (k, yk) in y.iter_mut().enumerate() {
            *yk = b[self.fwd[k]];
        }
        if transpose {
            self.solve_ut(&mut y);
            self.solve_lt(&mut y);
        } else {
            self.solve_l(&mut y);
            self.solve_u(&mut y);
        }
        for (k, &yk) in y.iter().enumerate() {
            b[self.fwd[k]] = yk;
        }
    }

    /// `y ← L⁻¹ y`, `L` unit lower triangular.
    fn solve_l(&self, y: &mut [f64]) {
        for s in 0..self.supernodes() {
            let Panel {
                f,
                e,
                w,
                m,
                pattern: pat,
                l: block,
                ..
            } = self.panel(s);
            for t in 0..w {
                let yt = y[f + t];
                if yt == 0.0 {
                    continue;
                }
                let col = &block[t * m..(t + 1) * m];
                for (yi, &l) in y[f + t + 1..e].iter_mut().zip(&col[t + 1..w]) {
                    *yi -= l * yt;
                }
                for (&i, &l) in pat.iter().zip(&col[w..]) {
                    y[i] -= l * yt;
                }
            }
        }
    }

    /// `y ← U⁻¹ y`, `U` upper triangular.
    fn solve_u(&self, y: &mut [f64]) {
        for s in (0..self.supernodes()).rev() {
            let Panel {
                f,
                e,
                w,
                m,
                pattern: pat,
                l: block,
                u,
            } = self.panel(s);
            for (c, &k) in pat.iter().enumerate() {
                let yk = y[k];
                if yk != 0.0 {
                    for (yi, &v) in y[f..e].iter_mut().zip(&u[c * w..(c + 1) * w]) {
                        *yi -= v * yk;
                    }
                }
            }
            for t in (0..w).rev() {
                let col = &block[t * m..t * m + w];
                let yt = y[f + t] / col[t];
                y[f + t] = yt;
                if yt != 0.0 {
                    for (yi, &v) in y[f..f + t].iter_mut().zip(&col[..t]) {
                        *yi -= v * yt;
                    }
                }
            }
        }
    }

    /// `y ← U⁻ᵀ y`.
    fn solve_ut(&self, y: &mut [f64]) {
        for s in 0..self.supernodes() {
            let Panel {
                f,
                e,
                w,
                m,
                pattern: pat,
                l: block,
                u,
            } = self.panel(s);
            for t in 0..w {
                let col = &block[t * m..t * m + w];
                let dot: f64 = y[f..f + t].iter().zip(&col[..t]).map(|(a, b)| a * b).sum();
                y[f + t] = (y[f + t] - dot) / col[t];
            }
            for (c, &k) in pat.iter().enumerate() {
                let dot: f64 = y[f..e]
                    .iter()
                    .zip(&u[c * w..(c + 1) * w])
                    .map(|(a, b)| a * b)
                    .sum();
                y[k] -= dot;
            }
        }
    }

    /// `y ← L⁻ᵀ y`.
    fn solve_lt(&self, y: &mut [f64]) {
        for s in (0..self.supernodes()).rev() {
            let Panel {
                f,
                e,
                w,
                m,
                pattern: pat,
                l: block,
                ..
            } = self.panel(s);
            for t in (0..w).rev() {
                let col = &block[t * m..(t + 1) * m];
                let below: f64 = pat.iter().zip(&col[w..]).map(|(&i, &l)| l * y[i]).sum();
                let within: f64 = y[f + t + 1..e]
                    .iter()
                    .zip(&col[t + 1..w])
                    .map(|(a, b)| a * b)
                    .sum();
                y[f + t] -= below + within;
            }
        }
    }
}

/// A supernode's factors: its columns `f..e` (`w` of them), its rows (`m`: the diagonal
/// block's, then `pattern`), its `L` (`m × w`) and its `U` beyond the diagonal block
/// (`w × pattern.len()`), both column-major.
struct Panel<'a> {
    f: usize,
    e: usize,
    w: usize,
    m: usize,
    pattern: &'a [usize],
    l: &'a [f64],
    u: &'a [f64],
}

/// `out (rows × cols, column-major) = A (rows × inner, column stride lda) · B (inner × cols,
/// column stride ldb)`.
#[allow(clippy::too_many_arguments)]
fn product(
    out: &mut [f64],
    rows: usize,
    cols: usize,
    a: &[f64],
    lda: usize,
    b: &[f64],
    ldb: usize,
    inner: usize,
) {
    if rows == 0 || cols == 0 {
        return;
    }
    if rows * cols * inner < SMALL_PRODUCT {
        for j in 0..cols {
            let o = &mut out[j * rows..(j + 1) * rows];
            for t in 0..inner {
                let btj = b[j * ldb + t];
                if btj != 0.0 {
                    for (oi, &ai) in o.iter_mut().zip(&a[t * lda..t * lda + rows]) {
                        *oi += ai * btj;
                    }
                }
            }
        }
    } else {
        let a = MatRef::from_column_major_slice_with_stride(
            &a[..(inner - 1) * lda + rows],
            rows,
            inner,
            lda,
        );
        let b = MatRef::from_column_major_slice_with_stride(
            &b[..(cols - 1) * ldb + inner],
            inner,
            cols,
            ldb,
        );
        let o = MatMut::from_column_major_slice_mut(out, rows, cols);
        matmul(o, Accum::Replace, a, b, 1.0, Par::Seq);
    }
}

fn try_zeroed(len: usize) -> Result<Vec<f64>, String> {
    let mut v = Vec::new();
    v.try_reserve_exact(len).map_err(|_| {
        format!(
            "no memory for the factors ({} MB)",
            len.saturating_mul(8) / 1_000_000
        )
    })?;
    v.resize(len, 0.0);
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic sequence in [0, 1) (a linear congruential generator).
    struct Lcg(u64);

    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// A matrix as columns of (row, value), the rows of each column sorted and distinct.
    type Columns = Vec<Vec<(usize, f64)>>;

    fn compress(cols: &Columns) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let (mut ptr, mut idx, mut val) = (vec![0], Vec::new(), Vec::new());
        for c in cols {
            for &(i, v) in c {
                idx.push(i);
                val.push(v);
            }
            ptr.push(idx.len());
        }
        (ptr, idx, val)
    }

    /// A k x k mesh (four neighbours) with `extra` random entries more, of which the
    /// transposed entry is left out for `lopsided` of them, and a dense block of `dense`
    /// columns joined to everything near it (large supernodes, the matrix product of faer);
    /// the values unsymmetric, the diagonal strong enough for diagonal pivots.
    fn matrix(k: usize, extra: usize, lopsided: f64, dense: usize, seed: u64) -> Columns {
        let mut rng = Lcg(seed);
        let n = k * k + dense;
        let mut at = std::collections::BTreeMap::new();
        let mut off = |i: usize, j: usize, rng: &mut Lcg| {
            at.insert((i, j), -0.2 - rng.next());
        };
        for i in 0..k * k {
            let (r, c) = (i / k, i % k);
            if c + 1 < k {
                off(i, i + 1, &mut rng);
                off(i + 1, i, &mut rng);
            }
            if r + 1 < k {
                off(i, i + k, &mut rng);
                off(i + k, i, &mut rng);
            }
        }
        for _ in 0..extra {
            let i = (rng.next() * n as f64) as usize;
            let j = (rng.next() * n as f64) as usize;
            if i != j {
                off(i, j, &mut rng);
                if rng.next() >= lopsided {
                    off(j, i, &mut rng);
                }
            }
        }
        for d in k * k..n {
            for i in (0..n).step_by(3) {
                if i != d {
                    off(i, d, &mut rng);
                    off(d, i, &mut rng);
                }
            }
        }
        let mut cols: Columns = vec![Vec::new(); n];
        let mut row_sum = vec![0.0f64; n];
        for (&(i, j), &v) in &at {
            cols[j].push((i, v));
            row_sum[i] += f64::abs(v);
            row_sum[j] += f64::abs(v);
        }
        for (j, col) in cols.iter_mut().enumerate() {
            let p = col.partition_point(|&(i, _)| i < j);
            col.insert(p, (j, 0.6 * row_sum[j] + 0.1));
        }
        cols
    }

    /// `A x` (or `Aᵀ x`).
    fn times(cols: &Columns, x: &[f64], transpose: bool) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        for (j, col) in cols.iter().enumerate() {
            for &(i, v) in col {
                if transpose {
                    y[j] += v * x[i];
                } else {
                    y[i] += v * x[j];
                }
            }
        }
        y
    }

    /// The solution of `A x = b` and of `Aᵀ x = b` for a known `x`, and nalgebra's dense LU of
    /// the same matrix: the largest relative difference of each.
    fn errors(cols: &Columns) -> (f64, f64, SymmetricLu) {
        let n = cols.len();
        let (ptr, idx, val) = compress(cols);
        let mut lu = SymmetricLu::new(n, &ptr, &idx).unwrap();
        lu.factor(val).unwrap();
        let x: Vec<f64> = (0..n).map(|i| ((i * 37) % 11) as f64 - 5.0).collect();
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for (j, col) in cols.iter().enumerate() {
            for &(i, v) in col {
                dense[(i, j)] = v;
            }
        }
        let dense_lu = dense.clone().lu();
        let dense_t = dense.transpose().lu();
        let mut worst = [0.0f64; 2];
        for (t, transpose) in [false, true].into_iter().enumerate() {
            let mut b = times(cols, &x, transpose);
            let expected = if transpose { &dense_t } else { &dense_lu }
                .solve(&nalgebra::DVector::from_vec(b.clone()))
                .unwrap();
            lu.solve(&mut b, transpose);
            for ((got, want), exact) in b.iter().zip(expected.iter()).zip(&x) {
                worst[t] = worst[t]
                    .max((got - exact).abs() / exact.abs().max(1.0))
                    .max((got - want).abs() / want.abs().max(1.0));
            }
        }
        (worst[0], worst[1], lu)
    }

    #[test]
    fn solves_agree_with_the_known_solution_and_a_dense_lu() {
        // Symmetric meshes, meshes with entries whose transpose is missing, and dense blocks
        // (supernodes wide enough for faer's matrix product).
        for (k, extra, lopsided, dense, seed) in [
            (1, 0, 0.0, 0, 1),
            (6, 0, 0.0, 0, 2),
            (12, 40, 0.5, 0, 3),
            (20, 100, 1.0, 0, 4),
            (16, 30, 0.3, 40, 5),
            (10, 200, 0.2, 70, 6),
        ] {
            let cols = matrix(k, extra, lopsided, dense, seed);
            let (direct, transposed, _) = errors(&cols);
            assert!(
                direct < 1e-11 && transposed < 1e-11,
                "k {k}, extra {extra}, dense {dense}: {direct:e}, {transposed:e}"
            );
        }
    }

    #[test]
    fn a_mesh_factors_into_fewer_entries_than_partial_pivoting_keeps() {
        // SuperLU (scipy 1.17's `splu`) factorises a 40 x 40 mesh (`I + 50 L`, L the
        // five-point Laplacian) with partial pivoting in its COLAMD order into 64,902 entries
        // of L and U, and on the diagonal in an order for A + Aᵀ into 39,942. These factors,
        // with the zeros of the relaxed supernodes, must stay well below the first.
        let cols = matrix(40, 0, 0.0, 0, 7);
        let (_, _, lu) = errors(&cols);
        assert!(lu.factor_len() < 55_000, "{} entries", lu.factor_len());
    }

    #[test]
    fn a_zero_diagonal_pivot_is_refused_with_its_column() {
        // Columns 2 and 7 swap: their diagonals are zero and each has a one in the other's row,
        // joined to nothing else. Whichever is eliminated first has no pivot on the diagonal.
        let n = 10;
        let cols: Columns = (0..n)
            .map(|j| match j {
                2 => vec![(7, 1.0)],
                7 => vec![(2, 1.0)],
                _ => vec![(j, 2.0 + j as f64)],
            })
            .collect();
        let (ptr, idx, val) = compress(&cols);
        let mut lu = SymmetricLu::new(n, &ptr, &idx).unwrap();
        let refused = lu.factor(val).unwrap_err();
        assert!(matches!(refused.column, 2 | 7), "{refused:?}");
        // Diagonals a thousandth of the entries below them, with nothing else to change them.
        let cols: Columns = (0..n)
            .map(|j| match j {
                2 => vec![(2, 1e-3), (7, 1.0)],
                7 => vec![(2, 1.0), (7, 1e-3)],
                _ => vec![(j, 1.0)],
            })
            .collect();
        let (ptr, idx, val) = compress(&cols);
        let mut lu = SymmetricLu::new(n, &ptr, &idx).unwrap();
        let refused = lu.factor(val).unwrap_err();
        assert!(matches!(refused.column, 2 | 7), "{refused:?}");
    }
}
