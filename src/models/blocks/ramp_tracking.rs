//! The ramp-tracking path the dual-input stabilisers PSS2A, PSS2B and PSS2C share (PSS/E,
//! IEEE 421.5; reference models.md, PSS2A eqs. P1–P6), written once: the two washed-out inputs,
//! the integral of the power, the ramp-tracking filter and the `Ks1` sum that feeds the
//! models' own lead–lags.
//!
//! ```text
//! Tw1 dxw1/dt = u1 − xw1,        yw1 = u1 − xw1        (washout sTw1/(1 + sTw1), eq. P1)
//! Tw2 dxw2/dt = yw1 − xw2,       yw2 = yw1 − xw2       (Tw2 = 0: bypassed, 0 = xw2)
//! T6  dx6/dt  = yw2 − x6,        yt1 = x6              (1/(1 + sT6); T6 = 0: 0 = x6 − yw2, eq. P2)
//! Tw3 dxw3/dt = u2 − xw3,  Tw4 dxw4/dt = yw3 − xw4     (the second input's washouts, eq. P3)
//! T7  dx7/dt  = Ks2·yw4 − x7,    yt2 = x7              (Ks2/(1 + sT7), the integral of the
//!                                                       power; T7 = 0: 0 = x7 − Ks2·yw4, eq. P4)
//! y_r = R(s)·(yt1 + Ks3·yt2),  R(s) = [(1 + sT8)/(1 + sT9)^M]^N, M·N ≤ 8    (eq. P5)
//! e   = Ks1·(y_r − yt2)                                                      (eq. P6)
//! ```
//!
//! `R(s)` is a cascade of `M·N` first-order stages of time constant `T9`: each of the `N`
//! sections opens with the lead–lag `(1 + sT8)/(1 + sT9)` and goes on with `M − 1` lags
//! `1/(1 + sT9)`; stage `k` has the state `xr_k`, `T9 dxr_k/dt = in_k − xr_k`, and the output
//! `xr_k + (T8/T9)(in_k − xr_k)` when it opens a section, `xr_k` otherwise. `M = 0` or `N = 0`
//! bypasses it (`R = 1`). The path has 14 canonical variables, `xw1 xw2 x6 xw3 xw4 x7` and
//! `xr1…xr8`, first in each model; reserved stages beyond `M·N` are algebraic zeros
//! (`0 = xr_k`). At rest the washouts hold their inputs and everything else is 0.

use super::super::bypass;
use super::super::spec::InitError;
use super::super::{Scalar, c};

/// Most stages (PSS/E: `M·N ≤ 8`).
pub const STAGES: usize = 8;

/// The reserved variables' names.
pub const NAMES: [&str; STAGES] = ["xr1", "xr2", "xr3", "xr4", "xr5", "xr6", "xr7", "xr8"];

/// Their equations as states.
pub const STATE_EQ: [&str; STAGES] = [
    "T9 dxr1/dt = in − xr1 (stage 1 of the ramp-tracking filter [(1 + sT8)/(1 + sT9)^M]^N, models.md PSS2A eq. P5)",
    "T9 dxr2/dt = stage 1 output − xr2 (stage 2 of the ramp-tracking filter, eq. P5)",
    "T9 dxr3/dt = stage 2 output − xr3 (stage 3 of the ramp-tracking filter, eq. P5)",
    "T9 dxr4/dt = stage 3 output − xr4 (stage 4 of the ramp-tracking filter, eq. P5)",
    "T9 dxr5/dt = stage 4 output − xr5 (stage 5 of the ramp-tracking filter, eq. P5)",
    "T9 dxr6/dt = stage 5 output − xr6 (stage 6 of the ramp-tracking filter, eq. P5)",
    "T9 dxr7/dt = stage 6 output − xr7 (stage 7 of the ramp-tracking filter, eq. P5)",
    "T9 dxr8/dt = stage 7 output − xr8 (stage 8 of the ramp-tracking filter, eq. P5)",
];

/// Their equations beyond the filter's order.
pub const UNUSED_EQ: [&str; STAGES] = [
    "0 = xr1 (ramp-tracking filter bypassed: M = 0 or N = 0, eq. P5)",
    "0 = xr2 (beyond the ramp-tracking filter's order M·N, eq. P5)",
    "0 = xr3 (beyond the ramp-tracking filter's order M·N, eq. P5)",
    "0 = xr4 (beyond the ramp-tracking filter's order M·N, eq. P5)",
    "0 = xr5 (beyond the ramp-tracking filter's order M·N, eq. P5)",
    "0 = xr6 (beyond the ramp-tracking filter's order M·N, eq. P5)",
    "0 = xr7 (beyond the ramp-tracking filter's order M·N, eq. P5)",
    "0 = xr8 (beyond the ramp-tracking filter's order M·N, eq. P5)",
];

/// `head` followed by `tail` (a model's canonical arrays built from the shared ones); `N`
/// must be `A + B`.
pub const fn splice<const A: usize, const B: usize, const N: usize>(
    head: [&'static str; A],
    tail: [&'static str; B],
) -> [&'static str; N] {
    assert!(N == A + B, "the spliced array holds both parts");
    let mut out = [""; N];
    let mut k = 0;
    while k < N {
        out[k] = if k < A { head[k] } else { tail[k - A] };
        k += 1;
    }
    out
}

/// A ramp-tracking filter's data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampTracking {
    /// Lags per section `M`.
    pub m: usize,
    /// Sections `N`.
    pub n: usize,
    /// Lead time constant.
    pub t8: f64,
    /// Lag time constant.
    pub t9: f64,
}

impl RampTracking {
    /// From the DYR values `M`, `N`, `T8`, `T9`; refuses non-integer or negative `M`, `N`,
    /// `M·N > 8` and a live filter with `T9 = 0`.
    pub fn new(m: f64, n: f64, t8: f64, t9: f64) -> Result<RampTracking, InitError> {
        let count = |v: f64, param: &'static str| {
            if v >= 0.0 && v.fract() == 0.0 && v <= STAGES as f64 {
                Ok(v as usize)
            } else {
                Err(InitError::Parameters {
                    param,
                    message: "the ramp-tracking filter's M and N are whole numbers from 0 to 8",
                    help: "give M (lags per section) and N (sections) as whole numbers with M·N ≤ 8; M = 0 or N = 0 bypasses the filter",
                })
            }
        };
        let (m, n) = (count(m, "M")?, count(n, "N")?);
        if m * n > STAGES {
            return Err(InitError::Parameters {
                param: "N",
                message: "the ramp-tracking filter's order M·N is above 8",
                help: "PSS/E allows M·N ≤ 8 (typically M = 5, N = 1 or M = 2, N = 4)",
            });
        }
        let f = RampTracking { m, n, t8, t9 };
        if f.order() > 0 && t9 <= 0.0 {
            return Err(InitError::Parameters {
                param: "T9",
                message: "the ramp-tracking filter's lag time constant T9 must be positive when M·N > 0",
                help: "set T9 above zero, or M = N = 0 to bypass the filter",
            });
        }
        Ok(f)
    }

    /// Number of stages in use, `M·N` (0 when bypassed).
    pub fn order(&self) -> usize {
        self.m * self.n
    }

    /// Bits of the reserved variables beyond the order (bit `k` for `xr(k+1)`), to shift onto a
    /// model's bypass mask.
    pub fn unused(&self) -> usize {
        ((1 << STAGES) - 1) & !((1 << self.order()) - 1)
    }

    /// The filter's output for input `u` and states `x`, and the residual of each reserved
    /// variable: `dxr_k/dt` of a stage in use, `xr_k` (`0 = xr_k`) beyond the order.
    #[inline]
    pub fn residual<T: Scalar>(&self, u: T, x: &[T; STAGES]) -> (T, [T; STAGES]) {
        let mut out = [c::<T>(0.0); STAGES];
        let mut y = u;
        for k in 0..STAGES {
            if k < self.order() {
                out[k] = (y - x[k]) / self.t9;
                y = if k % self.m == 0 { x[k] + (y - x[k]) * (self.t8 / self.t9) } else { x[k] };
            } else {
                out[k] = x[k];
            }
        }
        (y, out)
    }
}

/// Canonical variables of the path: the washouts and lags, then the filter's stages.
pub const XW1: usize = 0;
/// Second washout of the first input.
pub const XW2: usize = 1;
/// Lag `1/(1 + sT6)`.
pub const X6: usize = 2;
/// First washout of the second input.
pub const XW3: usize = 3;
/// Second washout of the second input.
pub const XW4: usize = 4;
/// Lag `Ks2/(1 + sT7)`.
pub const X7: usize = 5;
/// The filter's first stage.
pub const XR: usize = 6;
/// Number of the path's canonical variables.
pub const PATH: usize = XR + STAGES;

/// The path's canonical names.
pub const PATH_NAMES: [&str; PATH] = splice(["xw1", "xw2", "x6", "xw3", "xw4", "x7"], NAMES);

/// Their equations as states.
pub const PATH_STATE_EQ: [&str; PATH] = splice(
    [
        "Tw1 dxw1/dt = u1 − xw1 (washout sTw1/(1 + sTw1) of the first input, models.md PSS2A eq. P1)",
        "Tw2 dxw2/dt = yw1 − xw2 (second washout of the first input, eq. P1)",
        "T6 dx6/dt = yw2 − x6 (lag 1/(1 + sT6), eq. P2)",
        "Tw3 dxw3/dt = u2 − xw3 (washout sTw3/(1 + sTw3) of the second input, eq. P3)",
        "Tw4 dxw4/dt = yw3 − xw4 (second washout of the second input, eq. P3)",
        "T7 dx7/dt = Ks2·yw4 − x7 (integral of the power Ks2/(1 + sT7), eq. P4)",
    ],
    STATE_EQ,
);

/// Their equations when bypassed (or beyond the filter's order).
pub const PATH_BYPASS_EQ: [&str; PATH] = splice(
    [
        "",
        "0 = xw2 (Tw2 = 0: second washout bypassed, §0.3)",
        "0 = x6 − yw2 (T6 = 0: lag bypassed, §0.3)",
        "",
        "0 = xw4 (Tw4 = 0: second washout bypassed, §0.3)",
        "0 = x7 − Ks2·yw4 (T7 = 0: the lag becomes the gain Ks2, §0.3)",
    ],
    UNUSED_EQ,
);

/// The path's data (PSS/E names).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Path {
    /// Washouts of the first input.
    pub tw1: f64,
    /// Second washout of the first input (0: bypassed).
    pub tw2: f64,
    /// Lag of the first input (0: bypassed).
    pub t6: f64,
    /// Washouts of the second input.
    pub tw3: f64,
    /// Second washout of the second input (0: bypassed).
    pub tw4: f64,
    /// Lag of the power integral (0: a gain).
    pub t7: f64,
    /// Gain of the power integral.
    pub ks2: f64,
    /// Gain of the integral into the filter.
    pub ks3: f64,
    /// The stabiliser's gain.
    pub ks1: f64,
    /// The ramp-tracking filter.
    pub filter: RampTracking,
}

impl Path {
    /// The path's bypass mask over its 14 canonical variables.
    pub fn bypass(&self) -> usize {
        let bit = |k: usize, zero: bool| usize::from(zero) << k;
        bit(XW2, self.tw2 == 0.0)
            | bit(X6, self.t6 == 0.0)
            | bit(XW4, self.tw4 == 0.0)
            | bit(X7, self.t7 == 0.0)
            | self.filter.unused() << XR
    }

    /// The values at rest with the inputs at `u0`: each first washout holds its input, all
    /// else 0 (every washout output is 0, so is every signal after them).
    pub fn rest(&self, u0: [f64; 2]) -> [f64; PATH] {
        let mut x = [0.0; PATH];
        (x[XW1], x[XW3]) = (u0[0], u0[1]);
        x
    }

    /// The sum `e = Ks1·(y_r − yt2)` fed to the lead–lags (eq. P6), and the residual of each
    /// path variable (`dx/dt` of a state, `0 = …` of a bypassed one), for inputs `u` and path
    /// values `x` (canonical order); `bypassed` is the path's mask.
    #[inline]
    pub fn residual<T: Scalar>(&self, u: [T; 2], x: &[T; PATH], bypassed: usize) -> (T, [T; PATH]) {
        let off = |k: usize| bypassed & (1 << k) != 0;
        let mut out = [c::<T>(0.0); PATH];
        let yw1 = u[0] - x[XW1];
        out[XW1] = yw1 / self.tw1;
        let yw2 = yw1 - x[XW2];
        out[XW2] = if off(XW2) { x[XW2] } else { yw2 / self.tw2 };
        out[X6] = bypass::lag(off(X6), self.t6, yw2, x[X6]);
        let yw3 = u[1] - x[XW3];
        out[XW3] = yw3 / self.tw3;
        let yw4 = yw3 - x[XW4];
        out[XW4] = if off(XW4) { x[XW4] } else { yw4 / self.tw4 };
        out[X7] = bypass::lag(off(X7), self.t7, yw4 * self.ks2, x[X7]);
        let (yt1, yt2) = (x[X6], x[X7]);
        let stages: [T; STAGES] = std::array::from_fn(|k| x[XR + k]);
        let (yr, r) = self.filter.residual(yt1 + yt2 * self.ks3, &stages);
        out[XR..].copy_from_slice(&r);
        ((yr - yt2) * self.ks1, out)
    }
}

/// What a change of one of the parameters PSS2A and PSS2B share (0 to 20 in their DYR order)
/// is checked against: the old values of the time constants whose zero bypasses a block, and
/// the filter's order.
pub struct Settable {
    pub tw2: f64,
    pub t6: f64,
    pub tw4: f64,
    pub t7: f64,
    pub t2: f64,
    pub t4: f64,
    pub order: usize,
}

impl Settable {
    /// Whether shared parameter `param` may become `value` (`None` past the shared ones): the
    /// codes, buses and the filter's order are fixed (they decide the inputs and the layout);
    /// a time constant whose zero bypasses a block cannot cross zero, nor a lead become
    /// non-zero without its lag; `Tw1`, `Tw3` and a live filter's `T9` stay positive.
    pub fn allows(&self, param: usize, value: f64) -> Option<bool> {
        let same_zero = |old: f64| (value == 0.0) == (old == 0.0);
        Some(match param {
            0..=5 => false,
            6 | 9 => value > 0.0,
            7 => same_zero(self.tw2),
            8 => same_zero(self.t6),
            10 => same_zero(self.tw4),
            11 => same_zero(self.t7),
            15 => self.order == 0 || value > 0.0,
            17 => self.t2 != 0.0 || value == 0.0,
            18 => same_zero(self.t2),
            19 => self.t4 != 0.0 || value == 0.0,
            20 => same_zero(self.t4),
            12..=14 | 16 => true,
            _ => return None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// RK4 of the filter alone from rest with input `u(t)`; the output at each step.
    fn response(f: &RampTracking, u: impl Fn(f64) -> f64, t_end: f64, h: f64) -> Vec<(f64, f64)> {
        let mut x = [0.0; STAGES];
        let rate = |t: f64, x: &[f64; STAGES]| f.residual(u(t), x).1;
        let mut out = Vec::new();
        for k in 0..(t_end / h).round() as usize {
            let t = k as f64 * h;
            let add = |d: &[f64; STAGES], s: f64| {
                let mut w = x;
                (0..f.order()).for_each(|i| w[i] += s * d[i]);
                w
            };
            let k1 = rate(t, &x);
            let k2 = rate(t + h / 2.0, &add(&k1, h / 2.0));
            let k3 = rate(t + h / 2.0, &add(&k2, h / 2.0));
            let k4 = rate(t + h, &add(&k3, h));
            for i in 0..f.order() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            out.push((t + h, f.residual(u(t + h), &x).0));
        }
        out
    }

    #[test]
    fn the_step_response_is_the_closed_form() {
        // (1 + sT8)/(1 + sT9)²: y(t) = 1 − e^(−t/T9)·(1 + t/T9) + (T8/T9²)·t·e^(−t/T9) for a unit
        // step (the inverse transforms of 1/(s(1 + sT9)²) and T8/(1 + sT9)²).
        let f = RampTracking::new(2.0, 1.0, 0.3, 0.1).expect("valid");
        for (t, y) in response(&f, |_| 1.0, 2.0, 1e-4) {
            let e = (-t / f.t9).exp();
            let want = 1.0 - e * (1.0 + t / f.t9) + f.t8 / (f.t9 * f.t9) * t * e;
            assert!((y - want).abs() < 1e-9, "t {t}: {y} vs {want}");
        }
    }

    #[test]
    fn a_ramp_is_tracked_without_error_when_t8_is_m_times_t9() {
        // R(s) − 1 has a double zero at s = 0 when T8 = M·T9 (R(s) = 1 + O(s²)), so a ramp
        // passes with no steady-state error: the filter's defining property.
        for (m, n) in [(5.0, 1.0), (2.0, 4.0), (4.0, 2.0), (1.0, 8.0)] {
            let f = RampTracking::new(m, n, m * 0.1, 0.1).expect("valid");
            let last = *response(&f, |t| 0.2 * t, 6.0, 1e-3).last().expect("samples");
            assert!((last.1 - 0.2 * last.0).abs() < 1e-8, "M {m} N {n}: {last:?}");
            // With T8 off the tracking value the ramp lags by 0.2·N·(M·T9 − T8).
            let g = RampTracking { t8: 0.0, ..f };
            let last = *response(&g, |t| 0.2 * t, 8.0, 1e-3).last().expect("samples");
            let lag = 0.2 * n * (m * 0.1);
            assert!((last.1 - (0.2 * last.0 - lag)).abs() < 1e-6, "M {m} N {n}: {last:?}");
        }
    }

    #[test]
    fn bypassed_or_short_filters_pass_their_input_and_zero_the_rest() {
        for (m, n) in [(0.0, 0.0), (0.0, 3.0), (5.0, 0.0)] {
            let f = RampTracking::new(m, n, 0.5, 0.0).expect("bypassed: T9 not needed");
            let x = [0.3; STAGES];
            let (y, r) = f.residual(0.7, &x);
            assert_eq!((f.order(), y, r, f.unused()), (0, 0.7, x, 0xff));
        }
        let f = RampTracking::new(3.0, 1.0, 0.3, 0.1).expect("valid");
        assert_eq!(f.unused(), 0b1111_1000);
        let (_, r) = f.residual(0.0, &[0.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0, 0.0]);
        assert_eq!(r[3], 0.4, "0 = xr4 beyond the order");
    }

    #[test]
    fn bad_orders_are_refused() {
        for (m, n, param) in [(3.0, 3.0, "N"), (1.5, 1.0, "M"), (-1.0, 1.0, "M"), (5.0, 1.0, "T9")] {
            match RampTracking::new(m, n, 0.5, 0.0) {
                Err(InitError::Parameters { param: p, .. }) => assert_eq!(p, param, "M {m} N {n}"),
                other => panic!("M {m} N {n}: {other:?}"),
            }
        }
    }

    #[test]
    fn the_path_has_the_filter_last() {
        let a: [&str; 10] = splice(["a", "b"], NAMES);
        assert_eq!((a[0], a[1], a[2], a[9]), ("a", "b", "xr1", "xr8"));
        assert_eq!((PATH_NAMES[X7], PATH_NAMES[XR], PATH_NAMES[PATH - 1]), ("x7", "xr1", "xr8"));
    }
}
