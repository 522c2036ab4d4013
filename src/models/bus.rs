//! A bus of the network: its current balance `Σ injections − (Y·V)_k = 0` in rectangular
//! coordinates (reference models.md §10.1). The bus owns its voltage `Vr + jVi`; its residual
//! is its row of `−Y·V`, and the devices at the bus add their injected currents to the same
//! rows. Inputs are the neighbours' voltages, so the Jacobian stays sparse.
//!
//! A de-energised bus (its island has no source, models.md §10.2) holds `V = 0`: its rows
//! become `Vr = 0`, `Vi = 0` (and `V = 0`, `angle = 0`); every device at it injects nothing
//! then (its loads are switched off, its machine is tripped).

use super::{Model, Scalar, c, magnitude};
use num_complex::Complex64;

/// A bus node with its admittance-matrix row.
#[derive(Debug, Clone, PartialEq)]
pub struct BusNode {
    /// `Y_kk` followed by `Y_kj` for each neighbour, in input order (system base).
    pub y: Vec<Complex64>,
    /// Also carries the voltage magnitude `V` and angle (degrees) (a recorded bus).
    pub measured: bool,
    /// False once an event leaves the bus's island without a source.
    pub energised: bool,
}

/// Parameter index of the energised flag (1, or 0 to de-energise).
pub const ENERGISED: usize = 0;

impl BusNode {
    /// Parameter index of the real part of entry `k` (0: the bus itself); the imaginary part
    /// follows it. Topology events (trips, faults) set these.
    pub fn param(entry: usize) -> usize {
        1 + 2 * entry
    }

    /// Local index of entry `k`'s real voltage part (0: the bus's own).
    fn neighbour(&self, k: usize) -> usize {
        if k == 0 { 0 } else { self.algebraics().len() + 2 * (k - 1) }
    }
}

impl Model for BusNode {
    fn kind(&self) -> &'static str {
        "bus"
    }

    fn states(&self) -> &'static [&'static str] {
        &[]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        if self.measured { &["Vr", "Vi", "V", "angle"] } else { &["Vr", "Vi"] }
    }

    fn phasors(&self) -> &'static [(usize, usize)] {
        &[(0, 1)]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &[]
    }

    fn n_inputs(&self) -> usize {
        2 * (self.y.len() - 1)
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "0 = Re(Σ I_injected − (Y·V)_k) (active current balance, models.md §10.1)",
            "0 = Im(Σ I_injected − (Y·V)_k) (reactive current balance)",
            "0 = V − |Vr + j·Vi| (voltage magnitude)",
            "0 = angle − atan2(Vi, Vr)·180/π (voltage angle)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        if !self.energised {
            let own = if self.measured { 4 } else { 2 };
            out[..own].copy_from_slice(&v[..own]);
            return;
        }
        let (mut re, mut im) = (c::<T>(0.0), c::<T>(0.0));
        for (k, y) in self.y.iter().enumerate() {
            let j = self.neighbour(k);
            let (vr, vi) = (v[j], v[j + 1]);
            re += vr * y.re - vi * y.im;
            im += vr * y.im + vi * y.re;
        }
        out[0] = -re;
        out[1] = -im;
        if self.measured {
            out[2] = v[2] - magnitude(v[0], v[1]);
            out[3] = v[3] - v[1].atan2(v[0]) * (180.0 / std::f64::consts::PI);
        }
    }

    fn mode(&self) -> &'static str {
        if self.energised { "normal" } else { "de-energised" }
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        if p == ENERGISED {
            self.energised = value != 0.0;
            return true;
        }
        let Some(y) = self.y.get_mut((p - 1) / 2) else { return false };
        if (p - 1).is_multiple_of(2) {
            y.re = value;
        } else {
            y.im = value;
        }
        true
    }

    fn get(&self, p: usize) -> Option<f64> {
        if p == ENERGISED {
            return Some(if self.energised { 1.0 } else { 0.0 });
        }
        self.y.get((p - 1) / 2).map(|y| if (p - 1).is_multiple_of(2) { y.re } else { y.im })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    #[test]
    fn residual_is_minus_y_times_v() {
        let y = vec![Complex64::new(1.0, -10.0), Complex64::new(-0.5, 5.0)];
        for measured in [false, true] {
            let b = BusNode { y: y.clone(), measured, energised: true };
            let v: Vec<f64> =
                if measured { vec![1.02, 0.1, 1.0249, 5.6, 0.98, -0.05] } else { vec![1.02, 0.1, 0.98, -0.05] };
            let mut out = [0.0; 4];
            b.residual(&v, &mut out);
            let far = if measured { 4 } else { 2 };
            let i = y[0] * Complex64::new(v[0], v[1]) + y[1] * Complex64::new(v[far], v[far + 1]);
            assert!((out[0] + i.re).abs() < 1e-15 && (out[1] + i.im).abs() < 1e-15);
            assert!(model_jacobian_mismatch(&b, &v) < 1e-9);
        }
    }

    #[test]
    fn a_de_energised_bus_holds_zero_voltage_with_a_finite_jacobian() {
        let mut b = BusNode { y: vec![Complex64::new(1.0, -10.0)], measured: true, energised: true };
        assert!(b.set(ENERGISED, 0.0) && b.mode() == "de-energised");
        let v = [0.3, -0.2, 0.5, 7.0];
        let mut out = [0.0; 4];
        b.residual(&v, &mut out);
        assert_eq!(out, v, "each row is its own variable");
        assert!(model_jacobian_mismatch(&b, &[0.0; 4]) < 1e-12);
    }
}
