//! Constant mechanical power (a unit without governor, `0 = Pm − P0`) or constant field
//! voltage (a machine without exciter, `0 = Efd − Efd0`). A hydro governor switched off
//! (`governor G off`) also holds its gate and flow where it initialised them, so a study can
//! record them in every case.

use super::{Model, Scalar, c};

/// Holds `Pm` (or `Efd`) at `p0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedPower {
    /// The value held, pu of rating.
    pub p0: f64,
    /// True for a field voltage (variable `Efd`), false for a mechanical power (`Pm`).
    pub field: bool,
    /// A held hydro governor's gate and turbine flow, `(g0, q0)` pu.
    pub gate_flow: Option<(f64, f64)>,
}

impl Model for FixedPower {
    fn kind(&self) -> &'static str {
        if self.field { "constant field" } else { "constant power" }
    }

    fn states(&self) -> &'static [&'static str] {
        &[]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        match (self.field, self.gate_flow) {
            (true, _) => &["Efd"],
            (false, None) => &["Pm"],
            (false, Some(_)) => &["Pm", "g", "q"],
        }
    }

    fn inputs(&self) -> &'static [&'static str] {
        &[]
    }

    fn equations(&self) -> &'static [&'static str] {
        match (self.field, self.gate_flow) {
            (true, _) => &["0 = Efd − Efd0 (constant field voltage)"],
            (false, None) => &["0 = Pm − P0 (constant mechanical power)"],
            (false, Some(_)) => &[
                "0 = Pm − P0 (mechanical power held)",
                "0 = g − g0 (gate held)",
                "0 = q − q0 (flow held)",
            ],
        }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        out[0] = v[0] - c::<T>(self.p0);
        if let Some((g0, q0)) = self.gate_flow {
            out[1] = v[1] - c::<T>(g0);
            out[2] = v[2] - c::<T>(q0);
        }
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
        let pm = FixedPower { p0: 0.7, field: false, gate_flow: None };
        assert!(jacobian_mismatch(&Device::FixedPower(pm), &[0.69]) < 1e-9);
        let held = FixedPower { gate_flow: Some((0.9, 0.8)), ..pm };
        assert!(jacobian_mismatch(&Device::FixedPower(held), &[0.69, 0.91, 0.78]) < 1e-9);
    }

    #[test]
    fn a_held_governor_rests_at_its_initial_gate_and_flow() {
        let held = FixedPower { p0: 0.7, field: false, gate_flow: Some((0.9, 0.8)) };
        let mut out = [1.0; 3];
        held.residual(&[0.7, 0.9, 0.8], &mut out);
        assert_eq!(out, [0.0; 3]);
        assert_eq!(held.algebraics(), &["Pm", "g", "q"]);
    }
}
