//! Sparse LU, the only place faer's sparse API is used (faer breaks its API between minor
//! versions; keep it behind this wall).
//!
//! The pattern is analysed once (fill-reducing column order and elimination structure); every
//! refactorisation is numeric only, with fresh partial pivoting, into buffers sized once.
//!
//! Shared by the power flow (`network::powerflow`) and the integrator (`solver`), so neither
//! imports the other; it uses nothing else of the crate.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::{LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::sparse::{Pair, SparseColMat, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Spec};

/// Why a factorisation failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinalgError {
    /// The pattern could not be analysed (a bug upstream: rows or columns out of range).
    #[error("sparse pattern rejected: {0}")]
    Pattern(String),
    /// A pivot was zero or not finite.
    #[error("the Jacobian is singular")]
    Singular,
}

/// A square sparse matrix with a fixed pattern and its LU factors.
pub struct SparseLu {
    n: usize,
    matrix: SparseColMat<usize, f64>,
    /// CSC slot of each triplet.
    slots: Vec<usize>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factor_buf: MemBuffer,
    solve_buf: MemBuffer,
    factored: bool,
}

impl std::fmt::Debug for SparseLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SparseLu").field("n", &self.n).field("factored", &self.factored).finish_non_exhaustive()
    }
}

impl SparseLu {
    /// Analyses an `n × n` pattern given as `(row, col)` triplets; duplicates are summed when
    /// values are supplied in the same order.
    pub fn new(n: usize, pattern: &[(usize, usize)]) -> Result<Self, LinalgError> {
        let pairs: Vec<Pair<usize, usize>> = pattern.iter().map(|&(row, col)| Pair { row, col }).collect();
        let (sym, order) = SymbolicSparseColMat::<usize>::try_new_from_indices(n, n, &pairs)
            .map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let symbolic = factorize_symbolic_lu(sym.as_ref(), LuSymbolicParams::default())
            .map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let par = Par::Seq;
        let factor_buf = MemBuffer::new(symbolic.factorize_numeric_lu_scratch::<f64>(par, Spec::default()));
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let zeros = vec![0.0; pattern.len()];
        let matrix =
            SparseColMat::new_from_argsort(sym, &order, &zeros).map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let slots = csc_slots(n, pattern, &matrix)?;
        Ok(SparseLu { n, matrix, slots, symbolic, numeric: NumericLu::new(), factor_buf, solve_buf, factored: false })
    }

    /// Dimension.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Refactors with new values, in the pattern's triplet order.
    pub fn factor(&mut self, values: &[f64]) -> Result<(), LinalgError> {
        self.factored = false;
        let val = self.matrix.val_mut();
        val.fill(0.0);
        for (&slot, &v) in self.slots.iter().zip(values) {
            val[slot] += v;
        }
        self.symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                self.matrix.as_ref(),
                Par::Seq,
                MemStack::new(&mut self.factor_buf),
                Spec::default(),
            )
            .map_err(|_| LinalgError::Singular)?;
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place. Fails when the factors are missing or the result is not
    /// finite (a numerically singular matrix).
    pub fn solve(&mut self, b: &mut [f64]) -> Result<(), LinalgError> {
        if !self.factored {
            return Err(LinalgError::Singular);
        }
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let rhs = MatMut::from_column_major_slice_mut(b, self.n, 1);
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.solve_buf));
        if b.iter().all(|v| v.is_finite()) { Ok(()) } else { Err(LinalgError::Singular) }
    }
}

/// The direction a singular matrix leaves undetermined: `v` with `A·v ≈ 0`, by inverse
/// iteration on `A + ε·I` with the rows of `A` scaled to a largest entry of 1 (which leaves the
/// null space alone and keeps a row of 1e300 from hiding the others). Sparse, so any size; only
/// for a diagnosis after a failure. The right vector, not the left: for a DAE with its states
/// held (`h = 0`), a singular `g_y` shows in the left vector's state rows as `−g_xᵀ·u`, while
/// `v` is zero on the states. `None` when values are not finite or the shifted matrix is
/// singular too.
pub fn singular_direction(n: usize, pattern: &[(usize, usize)], values: &[f64]) -> Option<Vec<f64>> {
    if n == 0 || values.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let mut row_max = vec![0.0f64; n];
    for (&(r, _), &v) in pattern.iter().zip(values) {
        row_max[r] = row_max[r].max(v.abs());
    }
    let shift = 1e-9;
    let mut shifted: Vec<(usize, usize)> = pattern.to_vec();
    shifted.extend((0..n).map(|i| (i, i)));
    let mut scaled: Vec<f64> =
        pattern.iter().zip(values).map(|(&(r, _), &v)| if row_max[r] > 0.0 { v / row_max[r] } else { 0.0 }).collect();
    scaled.extend(std::iter::repeat_n(shift, n));
    let mut lu = SparseLu::new(n, &shifted).ok()?;
    lu.factor(&scaled).ok()?;
    // A start with a component along any direction (not symmetric in the indices).
    let mut x: Vec<f64> = (0..n).map(|i| 1.0 + 0.1 * (i % 7) as f64).collect();
    for _ in 0..4 {
        lu.solve(&mut x).ok()?;
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return None;
        }
        for v in &mut x {
            *v /= norm;
        }
    }
    Some(x)
}

/// For each triplet, its slot in the CSC value array (columns in order, rows sorted within a
/// column, duplicates merged), checked against the structure faer built.
fn csc_slots(n: usize, pattern: &[(usize, usize)], m: &SparseColMat<usize, f64>) -> Result<Vec<usize>, LinalgError> {
    let mut sorted: Vec<(usize, usize)> = pattern.iter().map(|&(r, c)| (c, r)).collect();
    sorted.sort_unstable();
    sorted.dedup();
    let sym = m.symbolic();
    let rows: Vec<usize> = sorted.iter().map(|&(_, r)| r).collect();
    let mut col_ptr = vec![0usize; n + 1];
    for &(c, _) in &sorted {
        col_ptr[c + 1] += 1;
    }
    for j in 0..n {
        col_ptr[j + 1] += col_ptr[j];
    }
    if sym.row_idx() != rows.as_slice() || sym.col_ptr() != col_ptr.as_slice() {
        return Err(LinalgError::Pattern("unexpected CSC layout".into()));
    }
    Ok(pattern
        .iter()
        .map(|&(r, c)| col_ptr[c] + rows[col_ptr[c]..col_ptr[c + 1]].partition_point(|&x| x < r))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_and_refactors_on_a_fixed_pattern() {
        let pattern = [(0, 0), (1, 1), (2, 2), (0, 2), (2, 0), (1, 0), (0, 0)];
        let mut lu = SparseLu::new(3, &pattern).expect("valid pattern");
        for k in 0..3 {
            let h = 0.01 * f64::from(k);
            // (0,0) appears twice: 1.5 + 0.5 + h.
            let vals = [1.5 + h, 3.0, 4.0, 1.0, 1.0, -h, 0.5];
            lu.factor(&vals).expect("nonsingular");
            let mut x = [1.0, 2.0, 3.0];
            lu.solve(&mut x).expect("finite");
            let a = [[2.0 + h, 0.0, 1.0], [-h, 3.0, 0.0], [1.0, 0.0, 4.0]];
            for (i, row) in a.iter().enumerate() {
                let ax: f64 = row.iter().zip(&x).map(|(a, x)| a * x).sum();
                assert!((ax - (i + 1) as f64).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn the_singular_direction_is_the_undetermined_variable() {
        // Row 0 fixes x0; rows 1 and 2 both fix only x1 + x2, so x1 − x2 is free.
        let pattern = [(0, 0), (1, 1), (1, 2), (2, 1), (2, 2)];
        let v = singular_direction(3, &pattern, &[2.0, 1.0, 1.0, 3.0, 3.0]).expect("small, finite");
        let norm = (v[1] * v[1] + v[2] * v[2]).sqrt();
        assert!(v[0].abs() < 1e-8 && (norm - 1.0).abs() < 1e-8 && (v[1] + v[2]).abs() < 1e-8, "{v:?}");
        // Rows of very different size: the same direction.
        let big = singular_direction(3, &pattern, &[2e300, 1.0, 1.0, 3e-300, 3e-300]).expect("scaled");
        assert!(big.iter().zip(&v).all(|(a, b)| (a - b).abs() < 1e-8), "{big:?}");
        assert_eq!(singular_direction(3, &pattern, &[f64::NAN, 1.0, 1.0, 3.0, 3.0]), None);
    }

    #[test]
    fn solves_a_matrix_that_needs_pivoting_and_reordering() {
        // 300 unknowns, a scattered non-symmetric pattern, tiny diagonal entries on every third
        // row (so the LU must pivot), checked by its residual.
        let n = 300;
        let mut pattern = Vec::new();
        let mut vals = Vec::new();
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for i in 0..n {
            pattern.push((i, i));
            vals.push(if i % 3 == 0 { 1e-9 } else { 4.0 + next() });
            for _ in 0..3 {
                let j = (next() * n as f64) as usize % n;
                pattern.push((i, j));
                vals.push(next() - 0.5);
                pattern.push((j, i));
                vals.push(2.0 * next() - 1.0);
            }
        }
        let mut lu = SparseLu::new(n, &pattern).expect("valid pattern");
        lu.factor(&vals).expect("nonsingular");
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = b.clone();
        lu.solve(&mut x).expect("finite");
        let mut ax = vec![0.0; n];
        for (&(r, c), &v) in pattern.iter().zip(&vals) {
            ax[r] += v * x[c];
        }
        let worst = ax.iter().zip(&b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst < 1e-10, "residual {worst}");
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let mut lu = SparseLu::new(2, &[(0, 0), (1, 0), (0, 1), (1, 1)]).expect("valid pattern");
        let r = lu.factor(&[1.0, 2.0, 2.0, 4.0]).and_then(|()| lu.solve(&mut [1.0, 1.0]));
        assert_eq!(r, Err(LinalgError::Singular));
    }
}
