//! Bus frequency measurement, PSS/E style: the filtered derivative of the bus voltage angle
//! (reference models.md §10.5, ANDES's BusFreq without its washout).
//!
//! ```text
//! Tf·dx/dt = wrap(θ − θ0 − x),   Δf = wrap(θ − θ0 − x)/(Tf·ω_b),   f = f0·(1 + Δf)
//! ```
//!
//! `θ = atan2(Vi, Vr)`; taking the difference `θ − θ0 − x` modulo 2π keeps the measurement
//! continuous as the angle rotates through ±π in an island that runs off nominal frequency
//! (x tracks the unwrapped angle).

use super::{Model, Scalar, c};
use std::f64::consts::{PI, TAU};

/// The measurement at one bus.
#[derive(Debug, Clone, PartialEq)]
pub struct BusFrequency {
    /// Filter time constant, s.
    pub tf: f64,
    /// Initial angle, rad.
    pub theta0: f64,
    /// ω_b, rad/s.
    pub wb: f64,
    /// Nominal frequency, Hz.
    pub f0: f64,
    /// False once the bus is de-energised: the meter then reads 0 Hz (Δf = −1 pu), as
    /// PowerFactory shows a dead bus, and its filter holds.
    pub energised: bool,
}

/// Parameter index of the energised flag.
pub const ENERGISED: usize = 1;

/// Default filter time constant, s (the reference's "≈ 0.02 s").
pub const TF: f64 = 0.02;

impl BusFrequency {
    /// `wrap(θ − θ0 − x)` from the local vector `[x, df, f, Vr, Vi]`.
    fn error<T: Scalar>(&self, v: &[T]) -> T {
        let theta = v[4].atan2(v[3]);
        let d = theta - self.theta0 - v[0];
        // Wrap into (−π, π]: the shift is piecewise constant, so its derivative is zero.
        let k = ((d.re() + PI) / TAU).floor();
        d - k * TAU
    }
}

impl Model for BusFrequency {
    fn kind(&self) -> &'static str {
        "frequency"
    }

    fn states(&self) -> &'static [&'static str] {
        &["x"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["df", "f"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Vr", "Vi"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "Tf·dx/dt = θ − θ0 − x (angle filter, models.md §10.5)",
            "0 = Δf − (θ − θ0 − x)/(Tf·ω_b) (frequency deviation, pu)",
            "0 = f − f0·(1 + Δf) (frequency, Hz)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        if !self.energised {
            out[0] = c(0.0);
            out[1] = v[1] + 1.0;
            out[2] = v[2];
            return;
        }
        let e = self.error(v);
        out[0] = e / self.tf;
        out[1] = v[1] - e / (self.tf * self.wb);
        out[2] = v[2] - (c::<T>(1.0) + v[1]) * self.f0;
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        match p {
            0 => self.tf = value,
            ENERGISED => self.energised = value != 0.0,
            _ => return false,
        }
        true
    }

    fn get(&self, p: usize) -> Option<f64> {
        match p {
            0 => Some(self.tf),
            ENERGISED => Some(if self.energised { 1.0 } else { 0.0 }),
            _ => None,
        }
    }

    fn mode(&self) -> &'static str {
        if self.energised { "normal" } else { "de-energised" }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    fn meter() -> BusFrequency {
        BusFrequency { tf: TF, theta0: 0.3, wb: 2.0 * PI * 50.0, f0: 50.0, energised: true }
    }

    #[test]
    fn a_rotating_angle_reads_as_its_frequency_once_filtered() {
        // θ(t) = θ0 + ω_b·Δf·t: after the filter settles x lags θ − θ0 by Tf·ω_b·Δf, and the
        // measured Δf equals the rotation's.
        let m = meter();
        let df = -0.004;
        let (mut x, dt) = (0.0, 1e-4);
        for k in 0..20_000 {
            let theta: f64 = 0.3 + m.wb * df * (f64::from(k) * dt);
            let v = [x, 0.0, 0.0, theta.cos(), theta.sin()];
            let mut out = [0.0; 3];
            m.residual(&v, &mut out);
            x += dt * out[0];
        }
        let theta: f64 = 0.3 + m.wb * df * 2.0;
        let mut out = [0.0; 3];
        m.residual(&[x, 0.0, 0.0, theta.cos(), theta.sin()], &mut out);
        assert!((-out[1] - df).abs() < 1e-6, "measured {}", -out[1]);
    }

    #[test]
    fn the_measurement_is_continuous_through_plus_minus_pi() {
        let m = BusFrequency { theta0: 0.0, ..meter() };
        let at = |theta: f64, x: f64| {
            let mut out = [0.0; 3];
            m.residual(&[x, 0.0, 0.0, theta.cos(), theta.sin()], &mut out);
            out[0]
        };
        // x just below π, the angle just past it (atan2 has jumped to −π).
        let (below, above) = (at(PI - 0.01, PI - 0.02), at(-PI + 0.01, PI - 0.02));
        assert!((below * TF - 0.01).abs() < 1e-12 && (above * TF - 0.03).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        assert!(model_jacobian_mismatch(&meter(), &[0.01, -0.001, 49.95, 0.98, 0.31]) < 1e-8);
    }
}
