//! Centre-of-inertia frequency (reference models.md §10.4):
//! `f_COI = f0·(1 + Σ H_i·S_i·Δω_i / Σ H_i·S_i)` over the machines in service.

use super::{Model, Scalar, c};

/// The COI frequency over machines with weights `H·MBASE`.
#[derive(Debug, Clone, PartialEq)]
pub struct InertiaCentre {
    /// One weight per machine input (0 once the machine trips).
    pub weights: Vec<f64>,
    /// Nominal frequency, Hz.
    pub f0: f64,
}

impl Model for InertiaCentre {
    fn kind(&self) -> &'static str {
        "inertia_centre"
    }

    fn states(&self) -> &'static [&'static str] {
        &[]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["f"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &[]
    }

    fn n_inputs(&self) -> usize {
        self.weights.len()
    }

    fn equations(&self) -> &'static [&'static str] {
        &["0 = f − f0·(1 + Σ w_i·Δω_i / Σ w_i) (centre-of-inertia frequency, models.md §10.4)"]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let total: f64 = self.weights.iter().sum();
        let mut dw = c::<T>(0.0);
        if total > 0.0 {
            for (k, w) in self.weights.iter().enumerate() {
                dw += v[1 + k] * (w / total);
            }
        }
        out[0] = v[0] - (c::<T>(1.0) + dw) * self.f0;
    }

    /// Parameter `k` is the weight of machine `k` (a trip sets it to 0).
    fn set(&mut self, p: usize, value: f64) -> bool {
        let Some(w) = self.weights.get_mut(p) else { return false };
        *w = value;
        true
    }

    fn get(&self, p: usize) -> Option<f64> {
        self.weights.get(p).copied()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weighted_mean_of_the_speeds() {
        let coi = InertiaCentre { weights: vec![3.0 * 100.0, 6.0 * 50.0], f0: 50.0 };
        let mut out = [0.0f64];
        coi.residual(&[50.0, -0.01, 0.01], &mut out);
        // Equal weights: mean speed 0, f = 50 Hz.
        assert!(out[0].abs() < 1e-12);
    }
}
