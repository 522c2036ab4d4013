//! The entries of the Newton matrix the LU is analysed for (docs/solver.md, "The pattern the
//! factors are analysed for").
//!
//! A device's Jacobian block is declared dense — each of its outputs against each of its local
//! variables — while most of those entries are zero at every point (a lag's output does not
//! depend on the bus voltage). Analysed for the declared pattern, the factors of npcc hold
//! 26 000 entries; for the entries that are ever nonzero, 8 700. So the factors are analysed
//! for the entries seen nonzero so far, and a factorisation that meets a nonzero outside them
//! widens the set and analyses again. Dropping an entry that is zero where the matrix is built
//! leaves that matrix exactly as it was: the factors are never an approximation for it.

/// The entries of the full pattern (the DAE's, then one diagonal entry per row) that the
/// factors are analysed for: every entry at a position `(row, column)` seen nonzero. Seen is
/// by position, not by entry: two devices that write the same position (a bus row against its
/// own voltage) make one entry of the matrix, and the second turning nonzero changes nothing
/// the analysis depends on.
pub struct Learnt {
    /// The position of each entry of the full pattern.
    position: Vec<usize>,
    /// Per position: seen nonzero (every diagonal position counts as seen).
    seen: Vec<bool>,
    /// The full-pattern indices of the analysed entries, in order.
    keep: Vec<usize>,
    /// The analysed entries' values for one factorisation ([`Learnt::gather`]).
    values: Vec<f64>,
}

impl Learnt {
    /// For the full pattern `full`, whose first `n_dae` entries are the DAE's and the rest the
    /// diagonal: nothing seen yet but the diagonal.
    pub fn new(full: &[(usize, usize)], n_dae: usize) -> Self {
        let mut order: Vec<usize> = (0..full.len()).collect();
        order.sort_unstable_by_key(|&k| full[k]);
        let mut position = vec![0; full.len()];
        let mut count = 0;
        for (i, &k) in order.iter().enumerate() {
            if i > 0 && full[order[i - 1]] != full[k] {
                count += 1;
            }
            position[k] = count;
        }
        let mut seen = vec![false; if full.is_empty() { 0 } else { count + 1 }];
        for &k in &order {
            if k >= n_dae {
                seen[position[k]] = true;
            }
        }
        let mut learnt = Learnt { position, seen, keep: Vec::new(), values: Vec::new() };
        learnt.rebuild();
        learnt
    }

    /// Marks the positions of the DAE entries whose Jacobian value `jac` is nonzero (or not
    /// finite) as seen; true when one was not seen before (the factors must be analysed again).
    pub fn see(&mut self, jac: &[f64]) -> bool {
        let mut widened = false;
        for (&p, &v) in self.position.iter().zip(jac) {
            if v != 0.0 && !self.seen[p] {
                self.seen[p] = true;
                widened = true;
            }
        }
        if widened {
            self.rebuild();
        }
        widened
    }

    fn rebuild(&mut self) {
        self.keep = (0..self.position.len()).filter(|&k| self.seen[self.position[k]]).collect();
        self.values = vec![0.0; self.keep.len()];
    }

    /// The analysed entries of `full`, in order.
    pub fn pattern(&self, full: &[(usize, usize)]) -> Vec<(usize, usize)> {
        self.keep.iter().map(|&k| full[k]).collect()
    }

    /// The analysed entries' values out of the full matrix `mat`.
    pub fn gather(&mut self, mat: &[f64]) -> &[f64] {
        for (v, &k) in self.values.iter_mut().zip(&self.keep) {
            *v = mat[k];
        }
        &self.values
    }

    /// How many entries the factors are analysed for.
    pub fn len(&self) -> usize {
        self.keep.len()
    }

    /// Whether none is (only for a DAE without unknowns).
    pub fn is_empty(&self) -> bool {
        self.keep.is_empty()
    }
}

/// A point near `z0` in every variable at once (`1e-3·(1 + |z|)`, signs and sizes from a fixed
/// sequence), where an entry that vanishes at the initial steady state by coincidence (a speed
/// deviation of zero times a gain) shows as nonzero.
pub fn nearby(z0: &[f64]) -> Vec<f64> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    z0.iter()
        .map(|&z| {
            // xorshift64: deterministic, so the pattern and every result repeat run to run.
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
            let signed = if state & 1 == 0 { 0.5 + 0.5 * unit } else { -0.5 - 0.5 * unit };
            z + 1e-3 * (1.0 + z.abs()) * signed
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_diagonal_is_always_analysed_and_new_nonzeros_widen_the_set() {
        let full = [(0, 1), (1, 0), (0, 0), (1, 1)];
        let mut learnt = Learnt::new(&full, 2);
        assert_eq!(learnt.pattern(&full), vec![(0, 0), (1, 1)]);
        assert!(learnt.see(&[0.0, 2.5]), "a new nonzero widens");
        assert_eq!(learnt.pattern(&full), vec![(1, 0), (0, 0), (1, 1)]);
        assert!(!learnt.see(&[0.0, -1.0]), "a seen entry does not");
        assert!(!learnt.see(&[0.0, 0.0]), "an entry once seen stays analysed when it is zero again");
        assert_eq!(learnt.gather(&[9.0, 7.0, 1.0, 3.0]), &[7.0, 1.0, 3.0]);
        assert!(learnt.see(&[f64::NAN, 0.0]), "a value that is not finite counts as nonzero");
        assert_eq!(learnt.len(), 4);
    }

    #[test]
    fn an_entry_at_a_seen_position_is_analysed_without_widening() {
        // Two devices write (1, 0); a DAE entry on the diagonal shares the diagonal's position.
        let full = [(1, 0), (1, 0), (0, 0), (0, 0), (1, 1)];
        let mut learnt = Learnt::new(&full, 3);
        assert_eq!(learnt.pattern(&full), vec![(0, 0), (0, 0), (1, 1)], "the diagonal's positions");
        assert!(!learnt.see(&[0.0, 0.0, 4.0]), "the diagonal was seen");
        assert!(learnt.see(&[0.0, 1.0, 0.0]));
        assert_eq!(learnt.len(), 5, "both entries at (1, 0) are analysed");
        assert!(!learnt.see(&[2.0, 0.0, 0.0]), "the other entry at (1, 0) changes nothing");
    }

    #[test]
    fn the_nearby_point_moves_every_variable_and_repeats() {
        let z0 = [0.0, 1.0, -3.0, 1e6];
        let (a, b) = (nearby(&z0), nearby(&z0));
        assert_eq!(a, b);
        for (z, p) in z0.iter().zip(&a) {
            let d = (p - z).abs() / (1.0 + z.abs());
            assert!((5e-4..=1e-3).contains(&d), "{z} → {p}");
        }
        assert!(a.iter().zip(&z0).any(|(p, z)| p > z) && a.iter().zip(&z0).any(|(p, z)| p < z));
    }
}
