//! Rotor of a unit feeding its own load (seed section IV.B; docs/models.md §4.1 in torque form):
//!
//! ```text
//! TM·dΔω/dt = (Pm − PL)/(1 + Δω) − KD·Δω
//! ```
//!
//! `PL` is the constant-power load on the unit's rating; `KD` the load damping. The division
//! by `1 + Δω` turns the power difference into a torque, as PSS/E's swing equation does.

use super::{Model, Scalar, c};

/// The rotor and its load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsolatedRotor {
    /// Mechanical starting time TM = 2H, s.
    pub tm: f64,
    /// Load damping KD, pu power per pu speed.
    pub kd: f64,
    /// Load PL, pu of rating.
    pub pl: f64,
}

/// Parameter indices for [`Model::set`].
pub mod param {
    /// TM.
    pub const TM: usize = 0;
    /// KD.
    pub const KD: usize = 1;
    /// PL.
    pub const PL: usize = 2;
}

impl Model for IsolatedRotor {
    fn kind(&self) -> &'static str {
        "rotor"
    }

    fn states(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &[]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &["TM·dΔω/dt = (Pm − PL)/(1 + Δω) − KD·Δω (rotor, isolated unit)"]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let (dw, pm) = (v[0], v[1]);
        out[0] = ((pm - self.pl) / (c::<T>(1.0) + dw) - dw * self.kd) / self.tm;
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        match p {
            param::TM => self.tm = value,
            param::KD => self.kd = value,
            param::PL => self.pl = value,
            _ => return false,
        }
        true
    }

    fn get(&self, p: usize) -> Option<f64> {
        match p {
            param::TM => Some(self.tm),
            param::KD => Some(self.kd),
            param::PL => Some(self.pl),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{Device, testing::jacobian_mismatch};

    #[test]
    fn torque_form() {
        let r = IsolatedRotor { tm: 2.87, kd: 1.0, pl: 0.8 };
        let mut out = [0.0f64];
        r.residual(&[-0.01f64, 0.75], &mut out);
        let want: f64 = ((0.75 - 0.8) / 0.99 + 0.01) / 2.87;
        assert!((out[0] - want).abs() < 1e-15);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let d = Device::IsolatedRotor(IsolatedRotor { tm: 2.87, kd: 1.0, pl: 0.8 });
        assert!(jacobian_mismatch(&d, &[-0.013, 0.77]) < 1e-8);
    }
}
