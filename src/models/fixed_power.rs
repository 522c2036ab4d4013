//! Constant mechanical power (a unit without governor, `0 = Pm − P0`) or constant field
//! voltage (a machine without exciter, `0 = Efd − Efd0`).

use super::{Model, Scalar, c};

/// Holds `Pm` (or `Efd`) at `p0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedPower {
    /// The value held, pu of rating.
    pub p0: f64,
    /// True for a field voltage (variable `Efd`), false for a mechanical power (`Pm`).
    pub field: bool,
}

impl Model for FixedPower {
    fn kind(&self) -> &'static str {
        if self.field { "constant field" } else { "constant power" }
    }

    fn states(&self) -> &'static [&'static str] {
        &[]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        if self.field { &["Efd"] } else { &["Pm"] }
    }

    fn inputs(&self) -> &'static [&'static str] {
        &[]
    }

    fn equations(&self) -> &'static [&'static str] {
        if self.field {
            &["0 = Efd − Efd0 (constant field voltage)"]
        } else {
            &["0 = Pm − P0 (constant mechanical power)"]
        }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        out[0] = v[0] - c::<T>(self.p0);
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        if p == 0 {
            self.p0 = value;
        }
        p == 0
    }

    fn get(&self, p: usize) -> Option<f64> {
        (p == 0).then_some(self.p0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{Device, testing::jacobian_mismatch};

    #[test]
    fn jacobian_matches_finite_differences() {
        assert!(jacobian_mismatch(&Device::FixedPower(FixedPower { p0: 0.7, field: false }), &[0.69]) < 1e-9);
    }
}
