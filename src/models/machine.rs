//! Pieces shared by the synchronous machines (reference models.md §0.2, §4.1, §4.3): the
//! rotor-frame transform, PSS/E's swing equation, the saturation curves (quadratic and
//! exponential) and the round-rotor equations, written once for every saturation curve.

use super::{Scalar, c, magnitude};
use num_complex::Complex64;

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

/// S12 ≤ S10 gives no quadratic curve (models.md §4.3): the error of the machines with a
/// quadratic curve.
pub const NO_SATURATION_CURVE: super::spec::InitError = super::spec::InitError::Parameters {
    param: "S12",
    message: "S12 must exceed S10 (or both be 0)",
    help: "the quadratic saturation passes through S(1.0) = S10 and S(1.2) = S12 with S12 > S10 ≥ 0 (models.md §4.3)",
};

/// S12 ≤ S10 gives no exponential curve (docs/models.md, "Exponential saturation"): the error
/// of the machines with an exponential curve.
pub const NO_EXPONENTIAL_CURVE: super::spec::InitError = super::spec::InitError::Parameters {
    param: "S12",
    message: "S12 must exceed S10 (or S10 be 0)",
    help: "the exponential saturation Se(x) = S10·x^A passes through S(1.0) = S10 and S(1.2) = S12 with S12 > S10 > 0, A = ln(S12/S10)/ln 1.2; S10 = 0 means none (docs/models.md, \"Exponential saturation\")",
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

/// [`super::Model::set`] of the machines with a field winding: a DYR parameter by index (the
/// last two are S10, S12: the curve, of the same form, is refitted, and refused when it would
/// not exist), or the in-service flag at `connected_at`.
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
            let Some(fitted) = Saturation::fitted(sat.curve, q[P - 2], q[P - 1]) else { return false };
            (*p, *sat) = (q, fitted);
        }
        i if i == connected_at => *connected = value != 0.0,
        _ => return false,
    }
    true
}

/// [`super::Model::get`] of the machines with a field winding (see [`set_param`]).
pub fn get_param<const P: usize>(p: &[f64; P], connected: bool, connected_at: usize, param: usize) -> Option<f64> {
    match param {
        i if i < P => Some(p[i]),
        i if i == connected_at => Some(if connected { 1.0 } else { 0.0 }),
        _ => None,
    }
}

/// The form of a [`Saturation`] curve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Curve {
    /// `Se(x) = B(x − A)²/x` above the knee `A` (models.md §4.3).
    Quadratic,
    /// `Se(x) = B·x^A` for `x > 0` (docs/models.md, "Exponential saturation", (X1)).
    Exponential,
}

/// A PSS/E saturation curve fitted through `Se(1.0) = S10` and `Se(1.2) = S12`: quadratic,
/// `Se(x) = B(x − A)²/x` for `x > A` (models.md §4.3), or exponential, `Se(x) = B·x^A`
/// (docs/models.md, "Exponential saturation").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Saturation {
    /// Quadratic: the knee `A`; exponential: the exponent `A`.
    pub a: f64,
    /// Gain `B` (0: no saturation).
    pub b: f64,
    /// The form.
    pub curve: Curve,
}

impl Saturation {
    /// The curve of form `curve` through `(1.0, s10)` and `(1.2, s12)`, if it exists.
    pub fn fitted(curve: Curve, s10: f64, s12: f64) -> Option<Saturation> {
        match curve {
            Curve::Quadratic => Saturation::quadratic(s10, s12),
            Curve::Exponential => Saturation::exponential(s10, s12),
        }
    }

    /// The exponential curve `Se(x) = B·x^A` through `(1.0, s10)` and `(1.2, s12)`:
    /// `B = S10`, `A = ln(S12/S10)/ln 1.2` (docs/models.md, "Exponential saturation", (X2));
    /// `None` unless `s12 > s10 > 0`. `S10 = 0` means no saturation whatever `S12` is, as for
    /// the quadratic curve.
    pub fn exponential(s10: f64, s12: f64) -> Option<Saturation> {
        if s10 == 0.0 && s12 >= 0.0 {
            return Some(Saturation { a: 0.0, b: 0.0, curve: Curve::Exponential });
        }
        if !(s10 > 0.0 && s12 > s10 && s12.is_finite()) {
            return None;
        }
        Some(Saturation { a: (s12 / s10).ln() / 1.2f64.ln(), b: s10, curve: Curve::Exponential })
    }

    /// The curve through `(1.0, s10)` and `(1.2, s12)`; `None` unless `s12 > s10 ≥ 0`.
    /// `S10 = 0` means no saturation whatever `S12` is (PSS/E; the reference trace
    /// `TEST_GENROU_NO_SAT` has S10 = 0, S12 = 1).
    pub fn quadratic(s10: f64, s12: f64) -> Option<Saturation> {
        if s10 == 0.0 && s12 >= 0.0 {
            return Some(Saturation::knee(0.0, 0.0));
        }
        if !(s10 > 0.0 && s12 > s10) {
            return None;
        }
        let ratio = (s10 / (1.2 * s12)).sqrt();
        let a = 1.2 - 0.2 / (1.0 - ratio);
        Some(Saturation::knee(a, 1.2 * s12 * (ratio - 1.0).powi(2) / 0.04))
    }

    /// The quadratic curve of knee `a` and gain `b`.
    pub const fn knee(a: f64, b: f64) -> Saturation {
        Saturation { a, b, curve: Curve::Quadratic }
    }

    /// `Se(x)·x`: `B(x − A)²` above the knee, the exciters' form, which never divides by `x`
    /// (a knee `A < 0` is possible, and `x` may pass through zero); `B·x^(A+1)` for `x > 0`
    /// (exponential).
    #[inline]
    pub fn times<T: Scalar>(&self, x: T) -> T {
        match self.curve {
            Curve::Quadratic => {
                if self.b == 0.0 || x.re() <= self.a {
                    c(0.0)
                } else {
                    let e = x - self.a;
                    e * e * self.b
                }
            }
            Curve::Exponential => {
                if self.b == 0.0 || x.re() <= 0.0 {
                    c(0.0)
                } else {
                    x.powf(self.a + 1.0) * self.b
                }
            }
        }
    }

    /// `Se(x)`; the quadratic curve is continuous with a continuous first derivative at the
    /// knee, the exponential one is 0 for `x ≤ 0`.
    #[inline]
    pub fn of<T: Scalar>(&self, x: T) -> T {
        match self.curve {
            Curve::Quadratic => {
                if self.b == 0.0 || x.re() <= self.a {
                    c(0.0)
                } else {
                    let e = x - self.a;
                    e * e * self.b / x
                }
            }
            Curve::Exponential => {
                if self.b == 0.0 || x.re() <= 0.0 {
                    c(0.0)
                } else {
                    x.powf(self.a) * self.b
                }
            }
        }
    }
}

/// The round-rotor machine of models.md §4.4 with any saturation curve: the DYR data before
/// S10/S12 and the instance's settings. The models of this form build one per call
/// (a copy of a few numbers) and share its initialisation and residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundRotor {
    /// `[T'do, T''do, T'qo, T''qo, H, D, Xd, Xq, X'd, X'q, X''d, Xl]`, machine base.
    pub p: [f64; 12],
    /// Stator resistance (ZSORCE).
    pub ra: f64,
    /// Saturation of the subtransient flux magnitude.
    pub sat: Saturation,
    /// Machine base / system base.
    pub base_ratio: f64,
    /// ω_b, rad/s.
    pub wb: f64,
    /// In service.
    pub connected: bool,
    /// Swing equation form (models.md §4.1).
    pub swing: SwingForm,
}

/// Derived constants of models.md §4.4.
struct RoundRotorConstants {
    k3d: f64,
    k4d: f64,
    gd2: f64,
    k3q: f64,
    k4q: f64,
    gq2: f64,
    gqd: f64,
}

/// The equations of [`RoundRotor`], for [`super::Model::equations`] (a model's own section
/// of docs/models.md names the same rows).
pub const ROUND_ROTOR_EQUATIONS: &[&str] = &[
    "dδ/dt = ω_b·Δω (models.md §4.1)",
    "2H·dΔω/dt = (Pm − D·Δω)/(1 + Δω) − Te (swing, §4.1; ANDES convention: Pm − D·Δω − Te)",
    "T'do·dE'q/dt = Efd − XadIfd (§4.4)",
    "T'qo·dE'd/dt = −XaqIlq (§4.4)",
    "T''do·dψkd/dt = E'q − ψkd − (X'd − Xl)·Id (§4.4)",
    "T''qo·dψkq/dt = E'd − ψkq + (X'q − Xl)·Iq (§4.4)",
    "0 = Pe − Re(V·I*) (terminal active power)",
    "0 = Qe − Im(V·I*) (terminal reactive power)",
    "0 = vt − |V| (terminal voltage)",
    "0 = angle − δ·180/π (rotor angle in degrees)",
    "0 = XadIfd − field current expression (§4.4)",
];

impl RoundRotor {
    fn constants(&self) -> RoundRotorConstants {
        let [.., xd, xq, xd1, xq1, x2, xl] = self.p;
        RoundRotorConstants {
            k3d: (x2 - xl) / (xd1 - xl),
            k4d: (xd1 - x2) / (xd1 - xl),
            gd2: (xd1 - x2) / (xd1 - xl).powi(2),
            k3q: (x2 - xl) / (xq1 - xl),
            k4q: (xq1 - x2) / (xq1 - xl),
            gq2: (xq1 - x2) / (xq1 - xl).powi(2),
            gqd: (xq - xl) / (xd - xl),
        }
    }

    /// Initial own values `[δ, Δω, E'q, E'd, ψkd, ψkq, Pe, Qe, vt, angle, XadIfd]`, `Pm0` and
    /// `Efd0` from the terminal voltage and the power delivered (machine base), models.md
    /// §4.4: exact for any saturation curve, since `|ψ''|` does not depend on δ.
    pub fn init(&self, v0: Complex64, s0: Complex64) -> ([f64; 11], f64, f64) {
        let [.., xd, xq, xd1, xq1, x2, xl] = self.p;
        let d = self.constants();
        let i0 = (s0 / v0).conj();
        let se = self.sat.of((v0 + Complex64::new(self.ra, x2) * i0).norm());
        let xqs = (xq + se * d.gqd * x2) / (1.0 + se * d.gqd);
        let delta = (v0 + Complex64::new(self.ra, xqs) * i0).arg();
        let (s, co) = delta.sin_cos();
        let (vd, vq) = to_dq(s, co, v0.re, v0.im);
        let (id, iq) = to_dq(s, co, i0.re, i0.im);
        let eq2 = vq + self.ra * iq + x2 * id;
        let ed2 = vd + self.ra * id - x2 * iq;
        let eq1 = eq2 + (xd1 - x2) * id;
        let ed1 = ed2 - (xq1 - x2) * iq;
        let efd0 = eq1 + (xd - xd1) * id + se * eq2;
        let pm0 = ed2 * id + eq2 * iq;
        let own = [
            delta,
            0.0,
            eq1,
            ed1,
            eq1 - (xd1 - xl) * id,
            ed1 + (xq1 - xl) * iq,
            s0.re,
            s0.im,
            v0.norm(),
            delta.to_degrees(),
            efd0,
        ];
        (own, pm0, efd0)
    }

    /// The residual of [`ROUND_ROTOR_EQUATIONS`]: `v` = the 11 own values, then the inputs
    /// `Vr, Vi, Pm, Efd`; `out` = 11 rows and the two injections.
    #[inline]
    pub fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let [td1, td2, tq1, tq2, h, damping, xd, xq, xd1, xq1, x2, xl] = self.p;
        let d = self.constants();
        let (delta, dw, eq1, ed1, psikd, psikq) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let (pe, qe, vt, angle, xadifd) = (v[6], v[7], v[8], v[9], v[10]);
        let (vr, vi, pm, efd) = (v[11], v[12], v[13], v[14]);
        let (s, co) = delta.sin_cos();
        let (vd, vq) = to_dq(s, co, vr, vi);
        let eq2 = eq1 * d.k3d + psikd * d.k4d;
        let ed2 = ed1 * d.k3q + psikq * d.k4q;
        let (id, iq) = stator_currents(self.connected, self.ra, x2, (ed2, eq2), (vd, vq));
        let se = self.sat.of((ed2 * ed2 + eq2 * eq2).sqrt());
        let field = eq1 + (id + (eq1 - psikd - id * (xd1 - xl)) * d.gd2) * (xd - xd1) + se * eq2;
        let xaqilq = ed1 - (iq - (ed1 - psikq + iq * (xq1 - xl)) * d.gq2) * (xq - xq1) + se * ed2 * d.gqd;
        let te = ed2 * id + eq2 * iq;
        let moving = self.connected;
        out[0] = if moving { dw * self.wb } else { c(0.0) };
        out[1] = if moving { swing(self.swing, h, damping, pm, dw, te) } else { c(0.0) };
        out[2] = if moving { (efd - field) / td1 } else { c(0.0) };
        out[3] = if moving { -xaqilq / tq1 } else { c(0.0) };
        out[4] = if moving { (eq1 - psikd - id * (xd1 - xl)) / td2 } else { c(0.0) };
        out[5] = if moving { (ed1 - psikq + iq * (xq1 - xl)) / tq2 } else { c(0.0) };
        let terminal = Terminal { delta: (delta, s, co), v: (vr, vi), v_dq: (vd, vq), i_dq: (id, iq) };
        terminal.rows(&mut out[6..], [pe, qe, vt, angle, xadifd], field, self.base_ratio);
    }
}

/// The first 12 of a round-rotor machine's 14 DYR values (without S10, S12).
pub fn round_rotor_data(p: &[f64; 14]) -> [f64; 12] {
    let mut out = [0.0; 12];
    out.copy_from_slice(&p[..12]);
    out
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
