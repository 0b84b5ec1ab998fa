//! LU with partial pivoting of a banded matrix, in the band's own storage: Gaussian
//! elimination by columns as LAPACK's unblocked band factorisation (`dgbtf2`) and its solves
//! (`dgbtrs`) do it (Golub and Van Loan, *Matrix Computations*, 4th ed., §4.3.5: the row
//! interchanges widen U's band from `ku` to `kl + ku`).
//!
//! The storage is by columns, `2 kl + ku + 1` entries each: entry `(i, j)` of the matrix at
//! `kl + ku + i - j` in column `j`, the top `kl` rows of each column holding the fill that the
//! interchanges bring into U. A chain of volumes (a tridiagonal Newton matrix) is factorised
//! and solved by streaming through 4 entries a row, with no index arrays.
//!
//! Once factorised, each row of U off its diagonal is kept divided by its diagonal entry
//! (`U = D U'`, `U'` with a unit diagonal, `D⁻¹` held as [`Band::recips`]): the back
//! substitution `x = U'⁻¹ (D⁻¹ y)` then has one multiplication and one subtraction a row on
//! its chain of dependent values, not a third for the division (Golub and Van Loan, §3.1, the
//! `LDU` form of the factors).

/// A banded matrix and, once factorised, its LU factors and row interchanges.
#[derive(Clone, Debug)]
pub(crate) struct Band {
    n: usize,
    /// The number of sub- and super-diagonals of the matrix.
    kl: usize,
    ku: usize,
    /// The columns, `2 kl + ku + 1` entries each.
    ab: Vec<f64>,
    /// The row interchanged with row `j` at step `j`.
    pivots: Vec<usize>,
    /// The reciprocals of U's diagonal, which the solves multiply by: a division's latency
    /// would lie on the back substitution's chain, one a row.
    recips: Vec<f64>,
    /// Whether the factorisation interchanged any rows (a diagonally dominant Newton matrix
    /// never does: its solves then read no pivots).
    interchanged: bool,
}

impl Band {
    /// The band of an `n` × `n` matrix with `kl` sub- and `ku` super-diagonals, zero.
    pub(crate) fn new(n: usize, kl: usize, ku: usize) -> Band {
        Band {
            n,
            kl,
            ku,
            ab: vec![0.0; Band::len(n, kl, ku)],
            pivots: vec![0; n],
            recips: vec![0.0; n],
            interchanged: false,
        }
    }

    /// The entries a column holds.
    fn ld(&self) -> usize {
        2 * self.kl + self.ku + 1
    }

    /// Where entry `(i, j)` is, for `j - kl - ku <= i <= j + kl`.
    fn at(&self, i: usize, j: usize) -> usize {
        j * self.ld() + self.kl + self.ku + i - j
    }

    /// The sub- and super-diagonals a pattern's entries reach (`(row, column)` pairs).
    pub(crate) fn widths(entries: impl Iterator<Item = (usize, usize)>) -> (usize, usize) {
        entries.fold((0, 0), |(kl, ku), (i, j)| {
            (kl.max(i.saturating_sub(j)), ku.max(j.saturating_sub(i)))
        })
    }

    /// The entries the band stores.
    pub(crate) fn len(n: usize, kl: usize, ku: usize) -> usize {
        n.saturating_mul(2 * kl + ku + 1)
    }

    /// Clears the matrix (to be filled again by [`Band::add`]).
    pub(crate) fn clear(&mut self) {
        self.ab.fill(0.0);
    }

    /// Adds `v` to entry `(i, j)`, which must lie in the band.
    pub(crate) fn add(&mut self, i: usize, j: usize, v: f64) {
        let k = self.at(i, j);
        self.ab[k] += v;
    }

    /// Factorises the matrix in place: `P A = L D U'`. `Err(j)` where column `j` has no
    /// non-zero pivot (the matrix is singular).
    pub(crate) fn factor(&mut self) -> Result<(), usize> {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        self.interchanged = false;
        // The last column that the interchanges so far have reached.
        let mut ju = 0;
        for j in 0..n {
            let km = kl.min(n - 1 - j);
            let mut p = 0;
            let mut best = self.ab[self.at(j, j)].abs();
            for i in 1..=km {
                let v = self.ab[self.at(j + i, j)].abs();
                // The first of the largest; a NaN is taken, so that it shows.
                if v > best || (v.is_nan() && !best.is_nan()) {
                    (p, best) = (i, v);
                }
            }
            self.pivots[j] = j + p;
            if self.ab[self.at(j + p, j)] == 0.0 {
                return Err(j);
            }
            ju = ju.max((j + ku + p).min(n - 1));
            if p != 0 {
                self.interchanged = true;
                for c in j..=ju {
                    let (a, b) = (self.at(j, c), self.at(j + p, c));
                    self.ab.swap(a, b);
                }
            }
            let r = 1.0 / self.ab[self.at(j, j)];
            self.recips[j] = r;
            // Row j of U is final once its column is the pivot's; `U'` keeps it divided by
            // the diagonal. The update below uses the undivided entry.
            if km > 0 {
                let col = self.at(j + 1, j);
                for v in &mut self.ab[col..col + km] {
                    *v *= r;
                }
                for c in j + 1..=ju {
                    let u = self.ab[self.at(j, c)];
                    if u != 0.0 {
                        let target = self.at(j + 1, c);
                        for i in 0..km {
                            self.ab[target + i] -= self.ab[col + i] * u;
                        }
                    }
                }
            }
            for c in j + 1..=ju {
                let k = self.at(j, c);
                self.ab[k] *= r;
            }
        }
        Ok(())
    }

    /// Solves `A x = b` in place with the factors of [`Band::factor`].
    pub(crate) fn solve(&self, b: &mut [f64]) {
        // One sub-diagonal (a chain's tridiagonal matrix, U widened to two super-diagonals by
        // the interchanges): the substitutions carry their last values in registers.
        match (self.kl, self.kl + self.ku) {
            (1, 1) => self.solve_one_below::<1>(b),
            (1, 2) => self.solve_one_below::<2>(b),
            (1, 3) => self.solve_one_below::<3>(b),
            (1, 4) => self.solve_one_below::<4>(b),
            _ => self.solve_any(b),
        }
    }

    /// [`Band::solve`] for one sub-diagonal and `KV` super-diagonals of U (`kl + ku`). The
    /// forward substitution carries the running entry (`b[j + 1] -= l_j b[j]` after the
    /// interchange of step `j`, which can only be with row `j + 1`; none to look for where
    /// the factorisation made none) and stores it divided by U's diagonal; the back
    /// substitution goes by rows, `x_j = b_j - Σ_k u'_{j,j+k} x_{j+k}`, with the last `KV`
    /// values of `x` held in an array the compiler keeps in registers. Without them each row
    /// waited for the store of the row before (the general loops: 1.45 ms a solve of a
    /// 10⁵-row chain, against 0.52 ms).
    fn solve_one_below<const KV: usize>(&self, b: &mut [f64]) {
        let n = self.n;
        let ld = self.ld();
        if n == 0 {
            return;
        }
        let mut cur = b[0];
        if self.interchanged {
            for j in 0..n - 1 {
                let mut next = b[j + 1];
                if self.pivots[j] != j {
                    std::mem::swap(&mut cur, &mut next);
                }
                b[j] = cur * self.recips[j];
                cur = next - self.ab[j * ld + KV + 1] * cur;
            }
        } else {
            for j in 0..n - 1 {
                b[j] = cur * self.recips[j];
                cur = b[j + 1] - self.ab[j * ld + KV + 1] * cur;
            }
        }
        b[n - 1] = cur * self.recips[n - 1];
        // `w[k - 1]` is x_{j+k}; the last KV rows have fewer terms.
        let mut w = [0.0f64; KV];
        let tail = n.saturating_sub(KV);
        for j in (0..n).rev() {
            let mut s = b[j];
            if j >= tail {
                for k in 1..=KV.min(n - 1 - j) {
                    s -= self.ab[(j + k) * ld + KV - k] * w[k - 1];
                }
            } else {
                for k in (1..=KV).rev() {
                    s -= self.ab[(j + k) * ld + KV - k] * w[k - 1];
                }
            }
            b[j] = s;
            w.rotate_right(1);
            w[0] = s;
        }
    }

    /// [`Band::solve`] for any widths, by columns as LAPACK's `dgbtrs`.
    fn solve_any(&self, b: &mut [f64]) {
        let (n, kl) = (self.n, self.kl);
        let kv = self.kl + self.ku;
        for j in 0..n {
            let p = self.pivots[j];
            if p != j {
                b.swap(j, p);
            }
            let km = kl.min(n - 1 - j);
            let bj = b[j];
            if km > 0 && bj != 0.0 {
                let col = self.at(j + 1, j);
                for (x, l) in b[j + 1..=j + km].iter_mut().zip(&self.ab[col..col + km]) {
                    *x -= l * bj;
                }
            }
        }
        for (x, r) in b.iter_mut().zip(&self.recips) {
            *x *= r;
        }
        for j in (0..n).rev() {
            let bj = b[j];
            let lo = j.saturating_sub(kv);
            if bj != 0.0 && lo < j {
                let col = self.at(lo, j);
                for (x, u) in b[lo..j].iter_mut().zip(&self.ab[col..col + (j - lo)]) {
                    *x -= u * bj;
                }
            }
        }
    }

    /// Solves `Aᵀ x = b` in place with the factors of [`Band::factor`].
    pub(crate) fn solve_transpose(&self, b: &mut [f64]) {
        let (n, kl) = (self.n, self.kl);
        let kv = self.kl + self.ku;
        for j in 0..n {
            let lo = j.saturating_sub(kv);
            let col = self.at(lo, j);
            let mut s = b[j];
            for (x, u) in b[lo..j].iter().zip(&self.ab[col..col + (j - lo)]) {
                s -= u * x;
            }
            b[j] = s;
        }
        // `Uᵀ = U'ᵀ D`: the unit triangle solved above, then the diagonal.
        for (x, r) in b.iter_mut().zip(&self.recips) {
            *x *= r;
        }
        for j in (0..n).rev() {
            let km = kl.min(n - 1 - j);
            if km > 0 {
                let col = self.at(j + 1, j);
                let mut s = b[j];
                for (x, l) in b[j + 1..=j + km].iter().zip(&self.ab[col..col + km]) {
                    s -= l * x;
                }
                b[j] = s;
            }
            let p = self.pivots[j];
            if p != j {
                b.swap(j, p);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Band;

    /// A tridiagonal matrix of `n` rows with `diag` on its diagonal and off-diagonal entries
    /// of at most 1.5, as a dense matrix beside its band.
    fn tridiagonal(n: usize, diag: impl Fn(usize) -> f64) -> (Band, nalgebra::DMatrix<f64>) {
        let mut band = Band::new(n, 1, 1);
        let mut dense = nalgebra::DMatrix::zeros(n, n);
        for i in 0..n {
            for j in i.saturating_sub(1)..(i + 2).min(n) {
                let v = if i == j {
                    diag(i)
                } else {
                    -0.5 - ((i * 13 + j * 7) % 9) as f64 / 9.0
                };
                band.add(i, j, v);
                dense[(i, j)] = v;
            }
        }
        (band, dense)
    }

    /// The factorisation interchanges rows exactly where partial pivoting must (a diagonal
    /// that dominates its column needs none: the solves then read no pivots), and both solves,
    /// with and without interchanges, give a dense LU's solutions.
    #[test]
    fn solves_with_and_without_interchanges_agree_with_a_dense_lu() {
        let n = 30;
        let strong = tridiagonal(n, |i| 3.5 + (i % 3) as f64);
        let weak = tridiagonal(n, |i| if i % 5 == 2 { 0.01 } else { 3.0 });
        for ((mut band, dense), interchanges) in [(strong, false), (weak, true)] {
            band.factor().unwrap();
            assert_eq!(band.interchanged, interchanges);
            assert_eq!(
                band.pivots.iter().enumerate().any(|(j, &p)| p != j),
                interchanges
            );
            let b: Vec<f64> = (0..n).map(|i| ((i * 7919) % 13) as f64 - 6.0).collect();
            for transpose in [false, true] {
                let mut x = b.clone();
                let a = if transpose {
                    band.solve_transpose(&mut x);
                    dense.transpose()
                } else {
                    band.solve(&mut x);
                    dense.clone()
                };
                let want = a
                    .lu()
                    .solve(&nalgebra::DVector::from_vec(b.clone()))
                    .unwrap();
                for (got, want) in x.iter().zip(want.iter()) {
                    assert!(
                        (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                        "{got} against {want} (transposed: {transpose})"
                    );
                }
            }
        }
    }
}
