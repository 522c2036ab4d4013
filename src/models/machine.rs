//! Pieces shared by the synchronous machines (reference models.md §0.2, §4.1, §4.3): the
//! rotor-frame transform, PSS/E's swing equation and quadratic saturation.

use super::{Scalar, c, magnitude};

/// Network phasor `(re, im)` into the rotor frame `(d, q)` at angle `δ` (q axis leads d by
/// 90°, models.md §0.2): `X_d = X_r sin δ − X_i cos δ`, `X_q = X_r cos δ + X_i sin δ`.
#[inline]
pub fn to_dq<T: Scalar>(sin: T, cos: T, re: T, im: T) -> (T, T) {
    (re * sin - im * cos, re * cos + im * sin)
}

/// Rotor-frame `(d, q)` back to the network frame (models.md §0.2).
#[inline]
pub fn from_dq<T: Scalar>(sin: T, cos: T, d: T, q: T) -> (T, T) {
    (d * sin + q * cos, -d * cos + q * sin)
}

/// Stator currents behind the subtransient reactance `X''` (models.md §4.4, `X''q = X''d`):
/// `(Id, Iq)` from `ψ'' = (ψ''d, ψ''q)` = `(ed2, eq2)` and the terminal voltage `(vd, vq)`;
/// none through an open breaker.
#[inline]
pub fn stator_currents<T: Scalar>(connected: bool, ra: f64, x2: f64, (ed2, eq2): (T, T), (vd, vq): (T, T)) -> (T, T) {
    if !connected {
        return (c(0.0), c(0.0));
    }
    let z2 = ra * ra + x2 * x2;
    (((eq2 - vq) * x2 - (vd - ed2) * ra) / z2, ((vd - ed2) * x2 + (eq2 - vq) * ra) / z2)
}

/// A machine's terminal quantities in both frames, for [`Terminal::rows`].
pub struct Terminal<T> {
    /// Rotor angle δ, rad, and its sine and cosine.
    pub delta: (T, T, T),
    /// Terminal voltage, network frame.
    pub v: (T, T),
    /// Terminal voltage, rotor frame.
    pub v_dq: (T, T),
    /// Stator current, rotor frame.
    pub i_dq: (T, T),
}

impl<T: Scalar> Terminal<T> {
    /// The rows GENROU and GENSAL write after their states: `0 = Pe − Re(V·I*)`,
    /// `0 = Qe − Im(V·I*)`, `0 = vt − |V|`, `0 = angle − δ·180/π`, `0 = XadIfd − field`, then
    /// the two injections (the current on the system base). `own` = `[Pe, Qe, vt, angle,
    /// XadIfd]`.
    #[inline]
    pub fn rows(&self, out: &mut [T], [pe, qe, vt, angle, xadifd]: [T; 5], field: T, base_ratio: f64) {
        let ((delta, s, co), (vr, vi), (vd, vq), (id, iq)) = (self.delta, self.v, self.v_dq, self.i_dq);
        out[0] = pe - (vd * id + vq * iq);
        out[1] = qe - (vq * id - vd * iq);
        out[2] = vt - magnitude(vr, vi);
        out[3] = angle - delta * (180.0 / std::f64::consts::PI);
        out[4] = xadifd - field;
        let (ir, ii) = from_dq(s, co, id, iq);
        out[5] = ir * base_ratio;
        out[6] = ii * base_ratio;
    }
}

/// Which swing equation a machine integrates (models.md §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum SwingForm {
    /// PSS/E: the governor gives power, the shaft torque is `(PMECH − D·Δω)/(1 + Δω)`.
    #[default]
    Psse,
    /// ANDES: the governor output is the shaft torque, `PMECH − D·Δω` (`M dω/dt = τm − τe −
    /// D(ω − 1)`); for comparisons with ANDES runs of the same data.
    Andes,
}

/// S12 ≤ S10 gives no quadratic curve (models.md §4.3): GENROU's and GENSAL's error.
pub const NO_SATURATION_CURVE: super::spec::InitError = super::spec::InitError::Parameters {
    param: "S12",
    message: "S12 must exceed S10 (or both be 0)",
    help: "the quadratic saturation passes through S(1.0) = S10 and S(1.2) = S12 with S12 > S10 ≥ 0 (models.md §4.3)",
};

impl SwingForm {
    /// The swing equation of a study's conventions (models.md §4.1).
    pub fn of(conventions: super::spec::Conventions) -> Self {
        match conventions {
            super::spec::Conventions::Psse => SwingForm::Psse,
            super::spec::Conventions::Andes => SwingForm::Andes,
        }
    }
}

/// The swing equation (models.md §4.1), `dΔω/dt`, with the air-gap torque `te`.
#[inline]
pub fn swing<T: Scalar>(form: SwingForm, h: f64, damping: f64, pm: T, dw: T, te: T) -> T {
    let shaft = match form {
        SwingForm::Psse => (pm - dw * damping) / (c::<T>(1.0) + dw),
        SwingForm::Andes => pm - dw * damping,
    };
    (shaft - te) / (2.0 * h)
}

/// [`super::Model::set`] of GENROU/GENSAL: a DYR parameter by index (the last two are S10, S12:
/// the curve is refitted, and refused when it would not exist), or the in-service flag at
/// `connected_at`.
pub fn set_param<const P: usize>(
    p: &mut [f64; P],
    sat: &mut Saturation,
    connected: &mut bool,
    connected_at: usize,
    (param, value): (usize, f64),
) -> bool {
    match param {
        i if i + 2 < P => p[i] = value,
        i if i < P => {
            let mut q = *p;
            q[i] = value;
            let Some(fitted) = Saturation::quadratic(q[P - 2], q[P - 1]) else { return false };
            (*p, *sat) = (q, fitted);
        }
        i if i == connected_at => *connected = value != 0.0,
        _ => return false,
    }
    true
}

/// [`super::Model::get`] of GENROU/GENSAL (see [`set_param`]).
pub fn get_param<const P: usize>(p: &[f64; P], connected: bool, connected_at: usize, param: usize) -> Option<f64> {
    match param {
        i if i < P => Some(p[i]),
        i if i == connected_at => Some(if connected { 1.0 } else { 0.0 }),
        _ => None,
    }
}

/// PSS/E quadratic saturation `Se(x) = B(x − A)²/x` for `x > A` (models.md §4.3), fitted
/// through `Se(1.0) = S10` and `Se(1.2) = S12`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// Knee `A`.
    pub a: f64,
    /// Gain `B` (0: no saturation).
    pub b: f64,
}

impl Saturation {
    /// The curve through `(1.0, s10)` and `(1.2, s12)`; `None` unless `s12 > s10 ≥ 0`.
    /// `S10 = 0` means no saturation whatever `S12` is (PSS/E; the reference trace
    /// `TEST_GENROU_NO_SAT` has S10 = 0, S12 = 1).
    pub fn quadratic(s10: f64, s12: f64) -> Option<Saturation> {
        if s10 == 0.0 && s12 >= 0.0 {
            return Some(Saturation { a: 0.0, b: 0.0 });
        }
        if !(s10 > 0.0 && s12 > s10) {
            return None;
        }
        let ratio = (s10 / (1.2 * s12)).sqrt();
        let a = 1.2 - 0.2 / (1.0 - ratio);
        Some(Saturation { a, b: 1.2 * s12 * (ratio - 1.0).powi(2) / 0.04 })
    }

    /// `Se(x)·x = B(x − A)²` above the knee: the exciters' form, which never divides by `x`
    /// (a knee `A < 0` is possible, and `x` may pass through zero).
    #[inline]
    pub fn times<T: Scalar>(&self, x: T) -> T {
        if self.b == 0.0 || x.re() <= self.a {
            c(0.0)
        } else {
            let e = x - self.a;
            e * e * self.b
        }
    }

    /// `Se(x)`, continuous with a continuous first derivative at the knee.
    #[inline]
    pub fn of<T: Scalar>(&self, x: T) -> T {
        if self.b == 0.0 || x.re() <= self.a {
            c(0.0)
        } else {
            let e = x - self.a;
            e * e * self.b / x
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_two_swing_forms_differ_by_the_speed_on_the_shaft() {
        let (h, d, pm, dw, te) = (3.0, 2.0, 0.8, 0.01, 0.75);
        let psse = swing(SwingForm::Psse, h, d, pm, dw, te);
        let andes = swing(SwingForm::Andes, h, d, pm, dw, te);
        assert!((psse - ((pm - d * dw) / (1.0 + dw) - te) / (2.0 * h)).abs() < 1e-16);
        assert!((andes - (pm - d * dw - te) / (2.0 * h)).abs() < 1e-16);
        assert_eq!(swing(SwingForm::Psse, h, d, pm, 0.0, te), swing(SwingForm::Andes, h, d, pm, 0.0, te));
    }

    #[test]
    fn set_refits_saturation_and_refuses_a_curve_that_does_not_exist() {
        let mut p = [1.0, 2.0, 0.1, 0.3];
        let mut sat = Saturation::quadratic(0.1, 0.3).expect("curve");
        let mut connected = true;
        assert!(set_param(&mut p, &mut sat, &mut connected, 4, (0, 5.0)) && p[0] == 5.0);
        assert!(set_param(&mut p, &mut sat, &mut connected, 4, (3, 0.5)));
        assert!((sat.of(1.2f64) - 0.5).abs() < 1e-12, "refitted through S12 = 0.5");
        assert!(!set_param(&mut p, &mut sat, &mut connected, 4, (3, 0.05)), "S12 < S10");
        assert_eq!(p[3], 0.5, "a refused value leaves the data as it was");
        assert!(set_param(&mut p, &mut sat, &mut connected, 4, (4, 0.0)) && !connected);
        assert!(!set_param(&mut p, &mut sat, &mut connected, 4, (5, 1.0)));
        assert_eq!((get_param(&p, connected, 4, 3), get_param(&p, connected, 4, 4)), (Some(0.5), Some(0.0)));
    }

    #[test]
    fn saturation_passes_through_its_two_points() {
        for (s10, s12) in [(0.1, 0.3), (0.05, 0.8), (0.3, 0.31)] {
            let s = Saturation::quadratic(s10, s12).expect("valid");
            assert!((s.of(1.0f64) - s10).abs() < 1e-12, "{s10} {s12}: {}", s.of(1.0f64));
            assert!((s.of(1.2f64) - s12).abs() < 1e-12);
            if s.a > 0.0 {
                assert_eq!(s.of(0.99 * s.a), 0.0, "below the knee");
            }
        }
        assert!(Saturation::quadratic(0.3, 0.1).is_none());
        assert_eq!(Saturation::quadratic(0.0, 0.0).map(|s| s.of(1.1f64)), Some(0.0));
        assert_eq!(Saturation::quadratic(0.0, 1.0).map(|s| s.of(1.3f64)), Some(0.0), "S10 = 0: none");
    }

    #[test]
    fn rotor_frame_round_trip() {
        let (s, co) = 0.7f64.sin_cos();
        let (d, q) = to_dq(s, co, 0.9, -0.3);
        let (re, im) = from_dq(s, co, d, q);
        assert!((re - 0.9).abs() < 1e-15 && (im + 0.3).abs() < 1e-15);
        // The q axis is at δ: a phasor at angle δ has no d component.
        let (d, q) = to_dq(s, co, 2.0 * co, 2.0 * s);
        assert!(d.abs() < 1e-15 && (q - 2.0).abs() < 1e-15);
    }
}
