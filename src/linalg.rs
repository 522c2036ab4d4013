//! Sparse LU, the only place faer's sparse API is used (faer breaks its API between minor
//! versions; keep it behind this wall).
//!
//! The pattern is analysed once (fill-reducing column order and elimination structure); every
//! refactorisation is numeric only, with fresh partial pivoting, into buffers sized once.
//!
//! When faer's analysis picks its simplicial LU (the DAEs of up to a few thousand unknowns),
//! the factors are copied after each factorisation into flat arrays with 32-bit indices, and
//! the triangular solves run over those: a Newton step solves many times per factorisation,
//! and faer's general solve (permutations through a workspace, bounds-checked scatter) cost
//! several times the multiply-adds themselves (docs/performance.md, "Per-step work").
//!
//! Shared by the power flow (`network::powerflow`) and the integrator (`solver`), so neither
//! imports the other; it uses nothing else of the crate.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::lu::simplicial::{
    SimplicialLu, factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch,
};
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
    numeric: Numeric,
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
        let scratch = symbolic.factorize_numeric_lu_scratch::<f64>(par, Spec::default());
        // faer does not say which variant its analysis chose; the simplicial one asks for
        // exactly its own workspace (the supernodal one also for a copy of the matrix).
        let simplicial = scratch == factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n);
        let factor_buf = MemBuffer::new(scratch);
        let solve_buf = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(1, par));
        let zeros = vec![0.0; pattern.len()];
        let matrix =
            SparseColMat::new_from_argsort(sym, &order, &zeros).map_err(|e| LinalgError::Pattern(format!("{e:?}")))?;
        let slots = csc_slots(n, pattern, &matrix)?;
        let numeric = if simplicial {
            Numeric::Simplicial(Box::new(Simplicial::new(n, &symbolic)?))
        } else {
            Numeric::General(Box::new(NumericLu::new()))
        };
        Ok(SparseLu { n, matrix, slots, symbolic, numeric, factor_buf, solve_buf, factored: false })
    }

    /// Another set of factors for the same pattern: the analysis is shared, the numeric
    /// factors and workspaces are new (unfactored).
    pub fn another(&self) -> Result<Self, LinalgError> {
        let par = Par::Seq;
        let numeric = match &self.numeric {
            Numeric::Simplicial(_) => Numeric::Simplicial(Box::new(Simplicial::new(self.n, &self.symbolic)?)),
            Numeric::General(_) => Numeric::General(Box::new(NumericLu::new())),
        };
        Ok(SparseLu {
            n: self.n,
            matrix: self.matrix.clone(),
            slots: self.slots.clone(),
            symbolic: self.symbolic.clone(),
            numeric,
            factor_buf: MemBuffer::new(self.symbolic.factorize_numeric_lu_scratch::<f64>(par, Spec::default())),
            solve_buf: MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(1, par)),
            factored: false,
        })
    }

    /// Whether the solves run over the flat copy of faer's simplicial factors.
    #[cfg(test)]
    fn is_flat(&self) -> bool {
        matches!(self.numeric, Numeric::Simplicial(_))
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
        let stack = MemStack::new(&mut self.factor_buf);
        match &mut self.numeric {
            Numeric::General(numeric) => {
                self.symbolic
                    .factorize_numeric_lu(numeric, self.matrix.as_ref(), Par::Seq, stack, Spec::default())
                    .map_err(|_| LinalgError::Singular)?;
            }
            Numeric::Simplicial(s) => s.factor(&self.matrix, self.symbolic.col_perm(), stack)?,
        }
        self.factored = true;
        Ok(())
    }

    /// Solves `A x = b` in place. Fails when the factors are missing or the result is not
    /// finite (a numerically singular matrix).
    pub fn solve(&mut self, b: &mut [f64]) -> Result<(), LinalgError> {
        if !self.factored {
            return Err(LinalgError::Singular);
        }
        match &mut self.numeric {
            Numeric::General(numeric) => {
                let lu = LuRef::new_unchecked(&self.symbolic, numeric);
                let rhs = MatMut::from_column_major_slice_mut(b, self.n, 1);
                lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.solve_buf));
            }
            Numeric::Simplicial(s) => s.flat.solve(b),
        }
        if b.iter().all(|v| v.is_finite()) { Ok(()) } else { Err(LinalgError::Singular) }
    }
}

/// The numeric factors, in the variant faer's analysis chose.
enum Numeric {
    Simplicial(Box<Simplicial>),
    General(Box<NumericLu<usize, f64>>),
}

/// faer's simplicial LU with its row pivoting, and the flat copy the solves use.
struct Simplicial {
    lu: SimplicialLu<usize, f64>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
    flat: Flat,
}

impl Simplicial {
    fn new(n: usize, symbolic: &SymbolicLu<usize>) -> Result<Self, LinalgError> {
        let too_big = || LinalgError::Pattern(format!("{n} unknowns do not fit 32-bit indices"));
        let col_inv = symbolic.col_perm().arrays().1.iter().map(|&k| u32::try_from(k)).collect::<Result<_, _>>();
        let flat = Flat { col_inv: col_inv.map_err(|_| too_big())?, work: vec![0.0; n], ..Flat::default() };
        Ok(Simplicial { lu: SimplicialLu::new(), row_fwd: vec![0; n], row_inv: vec![0; n], flat })
    }

    fn factor(
        &mut self,
        matrix: &SparseColMat<usize, f64>,
        col_perm: faer::perm::PermRef<'_, usize>,
        stack: &mut MemStack,
    ) -> Result<(), LinalgError> {
        factorize_simplicial_numeric_lu(
            &mut self.row_fwd,
            &mut self.row_inv,
            &mut self.lu,
            matrix.as_ref(),
            col_perm,
            stack,
        )
        .map_err(|_| LinalgError::Singular)?;
        self.flat.copy(&self.lu, &self.row_fwd)
    }
}

/// `P_r·A·P_c = L·U` in flat arrays: `L` unit lower triangular and `U` upper triangular, both
/// by columns without their diagonals, `U`'s diagonal kept inverted.
#[derive(Default)]
struct Flat {
    /// `x[i] = b[row_perm[i]]` before the solves.
    row_perm: Vec<u32>,
    /// `b[i] = x[col_inv[i]]` after them.
    col_inv: Vec<u32>,
    l_ptr: Vec<u32>,
    l_row: Vec<u32>,
    l_val: Vec<f64>,
    u_ptr: Vec<u32>,
    u_row: Vec<u32>,
    u_val: Vec<f64>,
    u_inv_diag: Vec<f64>,
    work: Vec<f64>,
}

impl Flat {
    /// Copies faer's factors: in each column `L`'s diagonal is its first entry and `U`'s its last.
    fn copy(&mut self, lu: &SimplicialLu<usize, f64>, row_fwd: &[usize]) -> Result<(), LinalgError> {
        let n = self.work.len();
        let index =
            |k: usize| u32::try_from(k).map_err(|_| LinalgError::Pattern("factor too large for 32-bit indices".into()));
        let row = |i: usize| if i < n { index(i) } else { Err(LinalgError::Pattern(format!("factor row {i} of {n}"))) };
        self.row_perm.clear();
        for &k in row_fwd {
            self.row_perm.push(row(k)?);
        }
        let (l, u) = (lu.l_factor_unsorted(), lu.u_factor_unsorted());
        for v in [&mut self.l_ptr, &mut self.l_row, &mut self.u_ptr, &mut self.u_row] {
            v.clear();
        }
        self.l_val.clear();
        self.u_val.clear();
        self.u_inv_diag.clear();
        self.l_ptr.push(0);
        self.u_ptr.push(0);
        for j in 0..n {
            let (rows, vals) = (l.row_idx_of_col_raw(j), l.val_of_col(j));
            for (&i, &v) in rows.iter().zip(vals).skip(1) {
                self.l_row.push(row(i)?);
                self.l_val.push(v);
            }
            self.l_ptr.push(index(self.l_row.len())?);
            let (rows, vals) = (u.row_idx_of_col_raw(j), u.val_of_col(j));
            let Some((&diag, off)) = vals.split_last() else { return Err(LinalgError::Singular) };
            for (&i, &v) in rows.iter().zip(off) {
                self.u_row.push(row(i)?);
                self.u_val.push(v);
            }
            self.u_ptr.push(index(self.u_row.len())?);
            self.u_inv_diag.push(1.0 / diag);
        }
        Ok(())
    }

    /// `b ← A⁻¹·b`.
    fn solve(&mut self, b: &mut [f64]) {
        let n = self.work.len();
        let sizes = [
            self.row_perm.len(),
            self.col_inv.len(),
            self.u_inv_diag.len(),
            self.l_ptr.len() - 1,
            self.u_ptr.len() - 1,
        ];
        assert!(b.len() == n && sizes.iter().all(|&k| k == n), "solve of a different size");
        let x = &mut self.work;
        for (xi, &k) in x.iter_mut().zip(&self.row_perm) {
            *xi = b[k as usize];
        }
        for j in 0..n {
            let xj = x[j];
            if xj != 0.0 {
                // SAFETY: `copy` built the column pointers increasing up to the entries' count
                // and stored only row indices below n = x.len().
                unsafe { eliminate(x, (&self.l_ptr, &self.l_row, &self.l_val), j, xj) };
            }
        }
        for j in (0..n).rev() {
            let xj = x[j] * self.u_inv_diag[j];
            x[j] = xj;
            if xj != 0.0 {
                // SAFETY: as above.
                unsafe { eliminate(x, (&self.u_ptr, &self.u_row, &self.u_val), j, xj) };
            }
        }
        for (bi, &k) in b.iter_mut().zip(&self.col_inv) {
            *bi = x[k as usize];
        }
    }
}

/// `x[i] −= v·xj` over the entries `(i, v)` of column `j`.
///
/// # Safety
/// `ptr[j] ≤ ptr[j + 1] ≤ row.len() = val.len()`, and every row index is below `x.len()`.
#[inline]
unsafe fn eliminate(x: &mut [f64], (ptr, row, val): (&[u32], &[u32], &[f64]), j: usize, xj: f64) {
    // SAFETY: the caller's bounds.
    unsafe {
        let (start, end) = (*ptr.get_unchecked(j) as usize, *ptr.get_unchecked(j + 1) as usize);
        for p in start..end {
            *x.get_unchecked_mut(*row.get_unchecked(p) as usize) -= *val.get_unchecked(p) * xj;
        }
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
    fn the_flat_solves_of_a_grid_like_pattern_match_the_matrix() {
        // A 20 × 20 mesh (each unknown coupled to its four neighbours, unsymmetric values,
        // tiny diagonals on every fifth row): sparse enough for faer's simplicial LU, whose
        // factors the flat solves read. Refactored with new values, solved, checked by residual.
        let (side, n) = (20, 400);
        let mut pattern = Vec::new();
        for i in 0..n {
            pattern.push((i, i));
            let (r, c) = (i / side, i % side);
            for (dr, dc) in [(0, 1), (1, 0)] {
                let (r2, c2) = (r + dr, c + dc);
                if r2 < side && c2 < side {
                    pattern.push((i, r2 * side + c2));
                    pattern.push((r2 * side + c2, i));
                }
            }
        }
        let mut lu = SparseLu::new(n, &pattern).expect("valid pattern");
        assert!(lu.is_flat(), "a mesh this size takes faer's simplicial LU");
        for round in 0..2 {
            let vals: Vec<f64> = pattern
                .iter()
                .enumerate()
                .map(|(k, &(r, c))| match (r == c, r % 5 == 0) {
                    (true, true) => 1e-9,
                    (true, false) => 4.0 + f64::from(round),
                    _ => ((k * 7 + round as usize) % 11) as f64 / 11.0 - 0.4,
                })
                .collect();
            lu.factor(&vals).expect("nonsingular");
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut x = b.clone();
            lu.solve(&mut x).expect("finite");
            let mut ax = vec![0.0; n];
            for (&(r, c), &v) in pattern.iter().zip(&vals) {
                ax[r] += v * x[c];
            }
            let worst = ax.iter().zip(&b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst < 1e-9, "round {round}: residual {worst}");
        }
    }

    #[test]
    fn singular_matrix_is_an_error() {
        let mut lu = SparseLu::new(2, &[(0, 0), (1, 0), (0, 1), (1, 1)]).expect("valid pattern");
        let r = lu.factor(&[1.0, 2.0, 2.0, 4.0]).and_then(|()| lu.solve(&mut [1.0, 1.0]));
        assert_eq!(r, Err(LinalgError::Singular));
    }
}
