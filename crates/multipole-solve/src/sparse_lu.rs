//! The sparse LU that BDF solves its Newton systems with, behind diffsol's [`LinearSolver`]
//! interface, chosen once per pattern:
//! - a **band** LU ([`crate::band`]) where the pattern lies in a band whose storage is at most
//!   [`BAND_RATIO`] times the pattern's non-zeros: a chain of volumes or a long line, whose
//!   Newton matrix is tri- or pentadiagonal in the states' own order. It streams through the
//!   band with no index arrays and no permutations: on the 10⁵-volume chain the solves and
//!   factorisations took a third of the run in faer's general sparse LU;
//! - otherwise, where the pattern is symmetric or nearly (at least [`SYMMETRY`] of its
//!   off-diagonal entries have their transposed entry: a mesh, a network), the **supernodal LU
//!   on the symmetric structure** ([`crate::symmetric_lu`]): an order for `A + Aᵀ` and the
//!   diagonal as the pivots, each checked against the entries below it. On the 316 x 316
//!   mesh its factors hold about half the entries of faer's, and the run took half the time.
//!   Where a diagonal pivot is refused, the matrix is factorised by faer's LU instead, for
//!   the rest of the run;
//! - otherwise **faer's** sparse LU (a COLAMD column order, and a simplicial or supernodal
//!   factorisation as faer judges from the fill), analysed once and factorised at every
//!   update of the Jacobian.
//!
//! The band LU and faer's pivot the rows (partial pivoting: the largest entry of the column).
//!
//! diffsol has a sparse LU of its own (`FaerSparseLU`), which this replaces because
//! - it solves through a one-column view of the right-hand side, which faer permutes a row at
//!   a time (a call per entry: 18 % of a 10⁴-volume chain's run went to those copies); here
//!   the solve is given the whole vector as a matrix, which faer permutes in one pass;
//! - a factorisation that fails panics there; here it is kept, and the solves after it fail
//!   with what the factorisation found, so that the step fails and the run reports where.

use std::cell::RefCell;

use diffsol_la::error::{LaError, LinearSolverError};
use diffsol_la::{
    FaerContext, FaerSparseMat, FaerVec, LinearOp, LinearSolver, Matrix, MatrixCommon, Vector,
};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

use crate::band::Band;
use crate::symmetric_lu::{self, SymmetricLu};

/// The LU on the symmetric structure is taken where at least this fraction of the pattern's
/// off-diagonal entries have their transposed entry in it too (UMFPACK's threshold for its
/// symmetric strategy).
pub const SYMMETRY: f64 = 0.5;

/// The band LU is taken where the band's storage (`2 kl + ku + 1` entries a row, `kl` and
/// `ku` the sub- and super-diagonals the pattern reaches) is at most this many times the
/// pattern's non-zeros: a tridiagonal pattern stores 4 entries a row for its 3.
pub const BAND_RATIO: usize = 4;

/// Whether a band holds a matrix of `n` rows with `kl` sub- and `ku` super-diagonals and `nnz`
/// non-zeros cheaply enough to be solved in it (see [`BAND_RATIO`]).
fn band_fits(n: usize, kl: usize, ku: usize, nnz: usize) -> bool {
    Band::len(n, kl, ku) <= BAND_RATIO.saturating_mul(nnz)
}

/// Whether the Newton matrix of a Jacobian's pattern (`pattern[i]`: the columns of row `i`'s
/// non-zeros, each once) is solved in its band, as [`PatternLu`] will choose.
pub(crate) fn banded(pattern: &[Vec<usize>]) -> bool {
    let n = pattern.len();
    let entries = pattern
        .iter()
        .enumerate()
        .flat_map(|(i, row)| row.iter().map(move |&j| (i, j)));
    let (kl, ku) = Band::widths(entries);
    // The diagonal is in the Newton matrix whether or not the Jacobian has it.
    let nnz = pattern
        .iter()
        .enumerate()
        .map(|(i, row)| row.len() + usize::from(!row.contains(&i)))
        .sum();
    band_fits(n, kl, ku, nnz)
}

/// The factors, of one kind or another.
enum Lu {
    Band(Band),
    Symmetric(Box<Symmetric>),
    Faer(Box<FaerLu>),
}

/// The LU on the symmetric structure ([`SymmetricLu`]), and faer's partial-pivoting LU of the
/// same matrix once a diagonal pivot has been refused: from then on, for the rest of the run.
struct Symmetric {
    lu: SymmetricLu,
    pivoted: Option<Box<FaerLu>>,
}

/// faer's analysis of a pattern, its numeric factors, and their scratch space.
struct FaerLu {
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_scratch: MemBuffer,
    solve_scratch: RefCell<MemBuffer>,
}

impl FaerLu {
    fn new(matrix: SymbolicSparseColMatRef<'_, usize>) -> Result<FaerLu, String> {
        let no_memory = |what: &str| format!("no memory for the {what}'s scratch space");
        let symbolic = factorize_symbolic_lu(matrix, Default::default())
            .map_err(|e| format!("the analysis of the pattern failed: {e:?}"))?;
        let factor = symbolic.factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default());
        let solve = symbolic
            .solve_in_place_scratch::<f64>(1, Par::Seq)
            .or(symbolic.solve_transpose_in_place_scratch::<f64>(1, Par::Seq));
        Ok(FaerLu {
            symbolic,
            numeric: NumericLu::new(),
            factor_scratch: MemBuffer::try_new(factor).map_err(|_| no_memory("factorisation"))?,
            solve_scratch: RefCell::new(MemBuffer::try_new(solve).map_err(|_| no_memory("solve"))?),
        })
    }

    /// Factorises `a`; why it failed, if it did.
    fn factor(&mut self, a: SparseColMatRef<'_, usize, f64>) -> Option<String> {
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                a,
                Par::Seq,
                MemStack::new(&mut self.factor_scratch),
                Default::default(),
            )
            .err()
            .map(|e| format!("the factorisation failed: {e:?}"))
    }

    fn solve(&self, rhs: MatMut<'_, f64>, transpose: bool) {
        let mut scratch = self.solve_scratch.borrow_mut();
        let stack = MemStack::new(&mut scratch);
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        if transpose {
            lu.solve_transpose_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
        } else {
            lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
        }
    }
}

/// A factorisation and what it needs: the matrix (refilled at every linearisation), the
/// factors, and scratch space.
struct Factors {
    a: FaerSparseMat<f64>,
    lu: Lu,
    /// Why the last factorisation failed, if it did.
    failed: Option<String>,
}

/// The sparse LU of the Newton matrix (see the module's documentation).
#[derive(Default)]
pub struct PatternLu {
    /// The factors of the pattern set, or why it could not be analysed.
    factors: Option<Result<Factors, String>>,
}

fn failure(why: impl std::fmt::Display) -> LaError {
    LaError::from(LinearSolverError::Other(format!(
        "the sparse LU of the Newton matrix: {why}"
    )))
}

/// A pattern's columns compressed (the rows of each column as faer keeps them).
fn compressed(matrix: SymbolicSparseColMatRef<'_, usize>) -> (Vec<usize>, Vec<usize>) {
    let n = matrix.ncols();
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(matrix.compute_nnz());
    col_ptr.push(0);
    for j in 0..n {
        row_idx.extend(matrix.row_idx_of_col(j));
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

impl Factors {
    fn new(a: FaerSparseMat<f64>) -> Result<Factors, String> {
        let matrix = &a.inner()[0];
        let n = matrix.ncols();
        let entries = (0..n).flat_map(|j| matrix.row_idx_of_col(j).map(move |i| (i, j)));
        let (kl, ku) = Band::widths(entries);
        let lu = if band_fits(n, kl, ku, matrix.compute_nnz()) {
            Lu::Band(Band::new(n, kl, ku))
        } else {
            let (col_ptr, row_idx) = compressed(matrix.symbolic());
            if symmetric_lu::symmetry(n, &col_ptr, &row_idx) >= SYMMETRY {
                let lu = SymmetricLu::new(n, &col_ptr, &row_idx)?;
                Lu::Symmetric(Box::new(Symmetric { lu, pivoted: None }))
            } else {
                Lu::Faer(Box::new(FaerLu::new(matrix.symbolic())?))
            }
        };
        Ok(Factors {
            a,
            lu,
            failed: None,
        })
    }

    fn factor(&mut self) {
        let a = self.a.inner()[0].as_ref();
        self.failed = match &mut self.lu {
            Lu::Band(band) => {
                band.clear();
                for j in 0..a.ncols() {
                    for (i, v) in a.row_idx_of_col(j).zip(a.val_of_col(j)) {
                        band.add(i, j, *v);
                    }
                }
                band.factor().err().map(|j| {
                    format!(
                        "the factorisation found no pivot in column {j}: the matrix is singular"
                    )
                })
            }
            Lu::Symmetric(sym) => {
                if sym.pivoted.is_none() {
                    let values = (0..a.ncols()).flat_map(|j| a.val_of_col(j).iter().copied());
                    if sym.lu.factor(values).is_err() {
                        match FaerLu::new(a.symbolic()) {
                            Ok(lu) => sym.pivoted = Some(Box::new(lu)),
                            Err(why) => {
                                self.failed = Some(why);
                                return;
                            }
                        }
                    }
                }
                sym.pivoted.as_mut().and_then(|lu| lu.factor(a))
            }
            Lu::Faer(lu) => lu.factor(a),
        };
    }
}

impl PatternLu {
    fn factors(&self) -> Result<&Factors, LaError> {
        match &self.factors {
            None => Err(LaError::from(LinearSolverError::LuNotInitialized)),
            Some(Err(why)) => Err(failure(why)),
            Some(Ok(f)) => match &f.failed {
                Some(why) => Err(failure(why)),
                None => Ok(f),
            },
        }
    }

    fn solve(&self, x: &mut FaerVec<f64>, transpose: bool) -> Result<(), LaError> {
        let f = self.factors()?;
        let x = x.inner_mut();
        match &f.lu {
            Lu::Band(band) => {
                for k in 0..x.ncols() {
                    let b = x.col_as_slice_mut(k);
                    if transpose {
                        band.solve_transpose(b);
                    } else {
                        band.solve(b);
                    }
                }
            }
            Lu::Symmetric(sym) => match &sym.pivoted {
                Some(lu) => lu.solve(x.as_mut(), transpose),
                None => {
                    for k in 0..x.ncols() {
                        sym.lu.solve(x.col_as_slice_mut(k), transpose);
                    }
                }
            },
            // The whole vector as one matrix (its column stride the allocation's), which faer
            // permutes in one pass; a column's view would be permuted entry by entry.
            Lu::Faer(lu) => lu.solve(x.as_mut(), transpose),
        }
        Ok(())
    }

    /// Which LU the pattern set took: `band`, `symmetric`, `symmetric, then pivoted` (a
    /// diagonal pivot refused), or `faer`.
    #[cfg(test)]
    fn kind(&self) -> &'static str {
        match &self.factors {
            Some(Ok(f)) => match &f.lu {
                Lu::Band(_) => "band",
                Lu::Symmetric(s) if s.pivoted.is_some() => "symmetric, then pivoted",
                Lu::Symmetric(_) => "symmetric",
                Lu::Faer(_) => "faer",
            },
            _ => "none",
        }
    }
}

impl LinearSolver<FaerSparseMat<f64>> for PatternLu {
    fn set_linearisation<
        C: LinearOp<V = FaerVec<f64>, T = f64, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        if let Some(Ok(f)) = self.factors.as_mut() {
            op.matrix_inplace(&mut f.a);
            f.factor();
        }
    }

    fn set_sparsity<
        C: LinearOp<V = FaerVec<f64>, T = f64, M = FaerSparseMat<f64>, C = FaerContext>,
    >(
        &mut self,
        op: &C,
    ) {
        let a =
            FaerSparseMat::new_from_sparsity(op.nrows(), op.ncols(), op.sparsity(), *op.context());
        self.factors = Some(Factors::new(a));
    }

    fn solve_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        self.solve(x, false)
    }

    fn solve_transpose_in_place(&self, x: &mut FaerVec<f64>) -> Result<(), LaError> {
        self.solve(x, true)
    }
}

#[cfg(test)]
mod tests {
    use diffsol_la::matrix::sparsity::MatrixSparsityRef;

    use super::*;

    /// A matrix given as itself.
    struct Given(FaerSparseMat<f64>);

    impl LinearOp for Given {
        type T = f64;
        type V = FaerVec<f64>;
        type M = FaerSparseMat<f64>;
        type C = FaerContext;
        fn nrows(&self) -> usize {
            self.0.nrows()
        }
        fn ncols(&self) -> usize {
            self.0.ncols()
        }
        fn context(&self) -> &FaerContext {
            self.0.context()
        }
        fn matrix_inplace(&self, y: &mut FaerSparseMat<f64>) {
            y.copy_from(&self.0);
        }
        fn sparsity(&self) -> Option<<FaerSparseMat<f64> as Matrix>::Sparsity> {
            self.0
                .sparsity()
                .map(|s| MatrixSparsityRef::<FaerSparseMat<f64>>::to_owned(&s))
        }
    }

    /// A k × k mesh's Newton-like matrix: each node joined to its four neighbours, the values
    /// unsymmetric and some diagonals small, so that the rows must be pivoted.
    fn mesh(k: usize) -> (Vec<(usize, usize)>, Vec<f64>) {
        let n = k * k;
        let (mut at, mut values) = (Vec::new(), Vec::new());
        let mut push = |i: usize, j: usize, v: f64| {
            at.push((i, j));
            values.push(v);
        };
        for i in 0..n {
            let (r, c) = (i / k, i % k);
            // A small diagonal every seventh node: pivoting moves another row up.
            push(
                i,
                i,
                if i % 7 == 3 {
                    0.5
                } else {
                    12.0 + (i % 5) as f64
                },
            );
            let mut near =
                |j: usize, w: f64| push(i, j, -1.0 - w * ((i * 31 + j * 17) % 11) as f64);
            if c > 0 {
                near(i - 1, 0.1);
            }
            if c + 1 < k {
                near(i + 1, 0.2);
            }
            if r > 0 {
                near(i - k, 0.3);
            }
            if r + 1 < k {
                near(i + k, 0.05);
            }
        }
        (at, values)
    }

    /// A chain's Newton-like matrix of `n` rows: `kl` sub- and `ku` super-diagonals,
    /// unsymmetric, with small diagonals every fifth row, so that the rows must be pivoted.
    fn chain(n: usize, kl: usize, ku: usize) -> (Vec<(usize, usize)>, Vec<f64>) {
        let (mut at, mut values) = (Vec::new(), Vec::new());
        for j in 0..n {
            for i in j.saturating_sub(ku)..(j + kl + 1).min(n) {
                at.push((i, j));
                values.push(if i == j {
                    if i % 5 == 2 {
                        0.01
                    } else {
                        3.0 + (i % 3) as f64
                    }
                } else {
                    -0.5 - ((i * 13 + j * 7) % 9) as f64 / 9.0
                });
            }
        }
        (at, values)
    }

    /// The matrix of `at` and `values` (triplets, `n` rows) solved for a right-hand side, or
    /// its transpose: the right-hand side, the solution, and which LU was taken
    /// ([`PatternLu::kind`]).
    fn solved(
        n: usize,
        at: &[(usize, usize)],
        values: &[f64],
        transpose: bool,
    ) -> (Vec<f64>, Vec<f64>, &'static str) {
        let a = FaerSparseMat::try_from_triplets(
            n,
            n,
            at.to_vec(),
            values.to_vec(),
            FaerContext::default(),
        )
        .unwrap();
        let op = Given(a);
        let mut lu = PatternLu::default();
        lu.set_sparsity(&op);
        lu.set_linearisation(&op);
        let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
        let mut x = FaerVec::from_slice(&b, FaerContext::default());
        if transpose {
            lu.solve_transpose_in_place(&mut x).unwrap();
        } else {
            lu.solve_in_place(&mut x).unwrap();
        }
        (b, x.clone_as_vec(), lu.kind())
    }

    /// The solution against nalgebra's dense LU of the same matrix; which LU was taken.
    fn against_dense(
        n: usize,
        at: &[(usize, usize)],
        values: &[f64],
        transpose: bool,
    ) -> &'static str {
        let (b, x, kind) = solved(n, at, values, transpose);
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for (&(i, j), v) in at.iter().zip(values) {
            dense[(i, j)] += v;
        }
        if transpose {
            dense.transpose_mut();
        }
        let expected = dense.lu().solve(&nalgebra::DVector::from_vec(b)).unwrap();
        for (got, want) in x.iter().zip(expected.iter()) {
            assert!(
                (got - want).abs() <= 1e-11 * want.abs().max(1.0),
                "{got} against {want}"
            );
        }
        kind
    }

    /// The largest entry of `A x - b` (or `Aᵀ x - b`) against the sizes of its terms.
    fn residual(
        n: usize,
        at: &[(usize, usize)],
        values: &[f64],
        transpose: bool,
    ) -> (f64, &'static str) {
        let (b, x, kind) = solved(n, at, values, transpose);
        let mut r: Vec<f64> = b.iter().map(|v| -v).collect();
        let mut size = vec![0.0f64; b.len()];
        for (&(i, j), v) in at.iter().zip(values) {
            let (i, j) = if transpose { (j, i) } else { (i, j) };
            r[i] += v * x[j];
            size[i] += (v * x[j]).abs();
        }
        let worst = r
            .iter()
            .zip(&size)
            .map(|(r, s)| r.abs() / s.max(1.0))
            .fold(0.0, f64::max);
        (worst, kind)
    }

    #[test]
    fn band_solves_agree_with_a_dense_lu() {
        // Tridiagonal (a chain of volumes), and wider and lopsided bands: one sub-diagonal
        // and up to four super-diagonals of U with the interchanges (the solves that keep
        // their running values in registers), and two or three sub-diagonals (the general
        // solve).
        for (kl, ku) in [(1, 0), (1, 1), (1, 2), (1, 3), (2, 1), (3, 2)] {
            let (at, values) = chain(40, kl, ku);
            // What BDF is told of the pattern beforehand is what the LU then takes.
            let mut rows = vec![Vec::new(); 40];
            for &(i, j) in &at {
                rows[i].push(j);
            }
            assert!(banded(&rows), "({kl}, {ku})");
            // And with a strong diagonal, as a Newton matrix `I - c J` of a chain of volumes
            // has: no interchanges (the solves that read no pivots).
            let strong: Vec<f64> = at
                .iter()
                .zip(&values)
                .map(|(&(i, j), &v)| if i == j { 10.0 + v } else { v })
                .collect();
            for values in [&values, &strong] {
                for transpose in [false, true] {
                    assert_eq!(
                        against_dense(40, &at, values, transpose),
                        "band",
                        "({kl}, {ku})"
                    );
                }
            }
        }
    }

    #[test]
    fn mesh_solves_agree_with_a_dense_lu() {
        let (at, values) = mesh(8);
        let mut rows = vec![Vec::new(); 64];
        for &(i, j) in &at {
            rows[i].push(j);
        }
        assert!(!banded(&rows));
        // Its small diagonals may be refused as pivots once updated (then faer pivots it):
        // the answer is the dense LU's either way.
        for transpose in [false, true] {
            let kind = against_dense(64, &at, &values, transpose);
            assert!(kind.starts_with("symmetric"), "{kind}");
        }
        // With its diagonals as large as the rest, the matrix is factorised on its diagonal.
        let strong: Vec<f64> = at
            .iter()
            .zip(&values)
            .map(|(&(i, j), &v)| if i == j { v.max(12.0) } else { v })
            .collect();
        for transpose in [false, true] {
            assert_eq!(against_dense(64, &at, &strong, transpose), "symmetric");
        }
        // Most of the mesh's entries above the diagonal left out: a pattern too unsymmetric for
        // the LU on the symmetric structure (fewer than half its entries have their transposed
        // one), solved by faer's.
        let (at, values): (Vec<_>, Vec<_>) = at
            .into_iter()
            .zip(values)
            .filter(|&((i, j), _)| i >= j || (i + 3 * j) % 5 == 0)
            .unzip();
        for transpose in [false, true] {
            assert_eq!(against_dense(64, &at, &values, transpose), "faer");
        }
    }

    #[test]
    fn a_value_that_is_not_a_number_is_carried_through_not_pivoted() {
        // As the band LU and faer's carry it, for Newton's iteration to reject: a NaN on the
        // diagonal and one below it leave the LU on its symmetric structure, and the solve
        // gives NaN where they reach.
        let (at, values) = mesh(8);
        let values: Vec<f64> = at
            .iter()
            .zip(&values)
            .map(|(&(i, j), &v)| match (i, j) {
                (10, 10) | (30, 22) => f64::NAN,
                (i, j) if i == j => v.max(12.0),
                _ => v,
            })
            .collect();
        let (_, x, kind) = solved(64, &at, &values, false);
        assert_eq!(kind, "symmetric");
        assert!(x.iter().any(|v| v.is_nan()));
    }

    #[test]
    fn a_refused_diagonal_pivot_is_pivoted_by_faer() {
        // The mesh and two more unknowns that swap: zero diagonals, a one in each other's row.
        let (mut at, mut values) = mesh(8);
        at.extend([(64, 65), (65, 64)]);
        values.extend([1.0, 1.0]);
        for transpose in [false, true] {
            assert_eq!(
                against_dense(66, &at, &values, transpose),
                "symmetric, then pivoted"
            );
        }
    }

    #[test]
    fn large_solves_leave_residuals_of_round_off() {
        // 3,600 unknowns of a mesh (a dense LU of the same matrix leaves 8e-15), and 10⁵ of a
        // chain.
        let (at, values) = mesh(60);
        let (chain_at, chain_values) = chain(100_000, 1, 1);
        for transpose in [false, true] {
            let (r, kind) = residual(3600, &at, &values, transpose);
            assert!(
                r < 1e-13 && kind != "band",
                "mesh ({kind}): relative residual {r:e}"
            );
            let (r, kind) = residual(100_000, &chain_at, &chain_values, transpose);
            assert!(
                r < 1e-13 && kind == "band",
                "chain ({kind}): relative residual {r:e}"
            );
        }
    }

    #[test]
    fn a_singular_matrix_fails_the_solve_instead_of_panicking() {
        // Banded, a zero pivot: the second column's only entry is zero.
        let small = (
            3,
            vec![(0, 0), (1, 1), (2, 2), (1, 2)],
            vec![1.0, 0.0, 0.0, 1.0],
            true,
        );
        // Through faer's LU, an empty column: a diagonal with its column 20 left out, and two
        // corner entries that make its band far wider than its non-zeros.
        let n = 40;
        let mut at: Vec<(usize, usize)> = (0..n).filter(|&i| i != 20).map(|i| (i, i)).collect();
        at.extend([(0, n - 1), (n - 1, 0)]);
        let wide = (n, at.clone(), vec![2.0; at.len()], false);
        for (n, at, values, banded) in [small, wide] {
            let a =
                FaerSparseMat::try_from_triplets(n, n, at, values, FaerContext::default()).unwrap();
            let op = Given(a);
            let mut lu = PatternLu::default();
            lu.set_sparsity(&op);
            lu.set_linearisation(&op);
            assert_eq!(lu.kind() == "band", banded);
            let mut x = FaerVec::from_slice(&vec![1.0; n], FaerContext::default());
            let err = lu.solve_in_place(&mut x).unwrap_err().to_string();
            assert!(err.contains("the sparse LU of the Newton matrix"), "{err}");
        }
    }
}
