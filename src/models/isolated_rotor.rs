//! Rotor of a unit feeding its own load (seed section IV.B; docs/models.md §4.1 in torque form):
//!
//! ```text
//! TM·dΔω/dt = (Pm − PL)/(1 + Δω) − KD·Δω
//! ```
//!
//! `PL` is the constant-power load on the unit's rating; `KD` the load damping. The division
//! by `1 + Δω` turns the power difference into a torque, as PSS/E's swing equation does.
//!
//! For a governor with electrical-power feedback (a droop on Pe) the rotor also owns `Pe`, the
//! power its load draws: the power the swing equation balances against `Pm`,
//!
//! ```text
//! 0 = Pe − (PL + KD·Δω·(1 + Δω)),   so that  TM·dΔω/dt = (Pm − Pe)/(1 + Δω)
//! ```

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
    /// Whether the rotor owns the electrical power `Pe` (a governor reads it).
    pub pe: bool,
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
        if self.pe { &["Pe"] } else { &[] }
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn equations(&self) -> &'static [&'static str] {
        const SWING: &str = "TM·dΔω/dt = (Pm − PL)/(1 + Δω) − KD·Δω (rotor, isolated unit)";
        if self.pe { &[SWING, "0 = Pe − (PL + KD·Δω·(1 + Δω)) (power the load draws)"] } else { &[SWING] }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let dw = v[0];
        let pm = v[1 + usize::from(self.pe)];
        out[0] = ((pm - self.pl) / (c::<T>(1.0) + dw) - dw * self.kd) / self.tm;
        if self.pe {
            out[1] = v[1] - (dw * self.kd * (c::<T>(1.0) + dw) + self.pl);
        }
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
        let r = IsolatedRotor { tm: 2.87, kd: 1.0, pl: 0.8, pe: false };
        let mut out = [0.0f64];
        r.residual(&[-0.01f64, 0.75], &mut out);
        let want: f64 = ((0.75 - 0.8) / 0.99 + 0.01) / 2.87;
        assert!((out[0] - want).abs() < 1e-15);
    }

    #[test]
    fn its_electrical_power_is_what_the_swing_equation_balances() {
        // With Pe: the same swing equation, and TM·dΔω/dt = (Pm − Pe)/(1 + Δω) at its Pe.
        let r = IsolatedRotor { tm: 2.87, kd: 1.5, pl: 0.8, pe: true };
        assert_eq!((r.algebraics(), r.equations().len()), (&["Pe"][..], 2));
        let (dw, pm) = (-0.01, 0.75);
        let pe = 0.8 + 1.5 * dw * (1.0 + dw);
        let mut out = [0.0f64; 2];
        r.residual(&[dw, pe, pm], &mut out);
        assert!(out[1].abs() < 1e-15, "{}", out[1]);
        assert!((out[0] - (pm - pe) / (1.0 + dw) / 2.87).abs() < 1e-15);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let d = Device::IsolatedRotor(IsolatedRotor { tm: 2.87, kd: 1.0, pl: 0.8, pe: false });
        assert!(jacobian_mismatch(&d, &[-0.013, 0.77]) < 1e-8);
        let d = Device::IsolatedRotor(IsolatedRotor { tm: 2.87, kd: 1.0, pl: 0.8, pe: true });
        assert!(jacobian_mismatch(&d, &[-0.013, 0.79, 0.77]) < 1e-8);
    }
}
