//! Where a signal lies against a pair of breakpoints `[lo, hi]` — below, between or above — as
//! a hybrid mode with two guards, for the piecewise-linear blocks of the converter controls
//! (reference models.md §0.3): a windup clamp, a deadband, a curve that is flat outside its
//! two points and a line between them (a low-voltage gain), a rate limit on a lag's free
//! derivative. The residual evaluates the piece of the current side, so it stays smooth within a
//! mode and its Jacobian exact; the solver locates the crossing of a breakpoint and switches.
//!
//! The signal of a band is computed by the model from its local vector; a band whose breakpoint
//! is `±∞` never leaves that side.

use super::super::{Scalar, c};

/// A signal's side of its breakpoints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Side {
    /// `x < lo`.
    Below,
    /// `lo ≤ x ≤ hi`.
    #[default]
    Inside,
    /// `x > hi`.
    Above,
}

impl Side {
    /// The side `x` is on (between when on a breakpoint).
    pub fn of(x: f64, lo: f64, hi: f64) -> Side {
        if x < lo {
            Side::Below
        } else if x > hi {
            Side::Above
        } else {
            Side::Inside
        }
    }

    /// The two guards, positive while `x` stays on this side: Inside `x − lo`, `hi − x`; Below
    /// `lo − x`; Above `x − hi` (the unused slot `+∞`).
    pub fn guards(self, x: f64, lo: f64, hi: f64) -> [f64; 2] {
        let finite = |g: f64| if g.is_nan() { f64::INFINITY } else { g };
        match self {
            Side::Inside => [finite(x - lo), finite(hi - x)],
            Side::Below => [finite(lo - x), f64::INFINITY],
            Side::Above => [finite(x - hi), f64::INFINITY],
        }
    }

    /// The side after guard `k` of this side reached zero.
    #[must_use]
    pub fn cross(self, k: usize) -> Side {
        match (self, k) {
            (Side::Inside, 0) => Side::Below,
            (Side::Inside, _) => Side::Above,
            _ => Side::Inside,
        }
    }

    /// `clamp(x, lo, hi)` on this side.
    #[inline]
    pub fn clamp<T: Scalar>(self, x: T, lo: T, hi: T) -> T {
        match self {
            Side::Below => lo,
            Side::Inside => x,
            Side::Above => hi,
        }
    }

    /// The deadband `x − lo` below, 0 between, `x − hi` above; a deadband of zero width
    /// (`lo = hi`) is the line `x − lo` on every side (its probe is [`deadband_points`]).
    #[inline]
    pub fn deadband<T: Scalar>(self, x: T, lo: f64, hi: f64) -> T {
        if lo == hi {
            return x - lo;
        }
        match self {
            Side::Below => x - lo,
            Side::Inside => c(0.0),
            Side::Above => x - hi,
        }
    }

    /// The curve through `(lo, y_lo)` and `(hi, y_hi)`, flat outside the two points.
    #[inline]
    pub fn ramp<T: Scalar>(self, x: T, (lo, y_lo): (f64, f64), (hi, y_hi): (f64, f64)) -> T {
        match self {
            Side::Below => c(y_lo),
            Side::Inside => (x - lo) * ((y_hi - y_lo) / (hi - lo)) + y_lo,
            Side::Above => c(y_hi),
        }
    }

    /// The polyline through four points `(x0, y0) … (x3, y3)` whose corners `x1`, `x2` are the
    /// band's breakpoints: the line through the first two points below `x1` (extended past
    /// `x0`), the middle line between, the line through the last two above `x2` (extended). A
    /// turbine's gate-to-power table of three segments.
    #[inline]
    pub fn polyline<T: Scalar>(self, x: T, pts: &[(f64, f64); 4]) -> T {
        let (a, b) = match self {
            Side::Below => (pts[0], pts[1]),
            Side::Inside => (pts[1], pts[2]),
            Side::Above => (pts[2], pts[3]),
        };
        (x - a.0) * ((b.1 - a.1) / (b.0 - a.0)) + a.1
    }

    /// True between the breakpoints.
    pub fn inside(self) -> bool {
        self == Side::Inside
    }

    /// A name for the event log.
    pub fn name(self) -> &'static str {
        match self {
            Side::Below => "below",
            Side::Inside => "between",
            Side::Above => "above",
        }
    }
}

/// The breakpoints a deadband's guards watch: none (`±∞`) for a deadband of zero width, which
/// has no corners.
pub fn deadband_points(lo: f64, hi: f64) -> (f64, f64) {
    if lo == hi { (f64::NEG_INFINITY, f64::INFINITY) } else { (lo, hi) }
}

/// The `x` at which the polyline of [`Side::polyline`] takes the value `y`, with the side it lies
/// on; `None` unless the abscissae and the ordinates both rise strictly (then the curve has one
/// inverse).
pub fn polyline_inverse(y: f64, pts: &[(f64, f64); 4]) -> Option<(f64, Side)> {
    let rising = pts.windows(2).all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1);
    if !rising || !y.is_finite() {
        return None;
    }
    let side = if y < pts[1].1 {
        Side::Below
    } else if y > pts[2].1 {
        Side::Above
    } else {
        Side::Inside
    };
    let (a, b) = match side {
        Side::Below => (pts[0], pts[1]),
        Side::Inside => (pts[1], pts[2]),
        Side::Above => (pts[2], pts[3]),
    };
    Some(((y - a.1) * ((b.0 - a.0) / (b.1 - a.1)) + a.0, side))
}

/// A signal's value and its breakpoints, as the guards read them.
pub type Probe = (f64, f64, f64);

/// Writes the guards of `sides` (two each, in order) for the probes `at`.
pub fn guards(sides: &[Side], at: &[Probe], out: &mut [f64]) {
    for (k, (s, &(x, lo, hi))) in sides.iter().zip(at).enumerate() {
        let [a, b] = s.guards(x, lo, hi);
        out[2 * k] = a;
        out[2 * k + 1] = b;
    }
}

/// Switches band `k / 2` on guard `k`; returns a line for the event log, `what` naming the
/// bands.
pub fn cross(sides: &mut [Side], k: usize, what: &[&str]) -> String {
    let b = k / 2;
    let from = sides[b];
    sides[b] = from.cross(k % 2);
    format!("{} {} → {}", what.get(b).copied().unwrap_or("signal"), from.name(), sides[b].name())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_switch_on_their_guards_and_evaluate_their_piece() {
        let (lo, hi) = (-0.1, 0.2);
        assert_eq!(Side::of(0.0, lo, hi), Side::Inside);
        assert_eq!(Side::of(0.3, lo, hi), Side::Above);
        let g = Side::Inside.guards(0.25, lo, hi);
        assert!(g[0] > 0.0 && g[1] < 0.0, "{g:?}");
        assert_eq!(Side::Inside.cross(1), Side::Above);
        assert_eq!(Side::Above.cross(0), Side::Inside);
        assert!(Side::Above.guards(0.15, lo, hi)[0] < 0.0, "back between");
        assert_eq!(Side::Above.clamp(0.3, lo, hi), hi);
        assert_eq!(Side::Above.deadband(0.3, lo, hi), 0.3 - hi);
        assert_eq!(Side::Inside.deadband(0.1f64, lo, hi), 0.0);
        assert_eq!(Side::Inside.deadband(0.1f64, 0.0, 0.0), 0.1);
        assert_eq!(deadband_points(0.0, 0.0), (f64::NEG_INFINITY, f64::INFINITY));
        assert!((Side::Inside.ramp(0.7f64, (0.5, 0.0), (0.9, 1.0)) - 0.5).abs() < 1e-15);
        assert_eq!(Side::Inside.guards(0.0, f64::NEG_INFINITY, f64::INFINITY), [f64::INFINITY; 2]);
        let mut sides = [Side::Inside, Side::Inside];
        let mut out = [0.0; 4];
        guards(&sides, &[(0.0, lo, hi), (0.5, lo, hi)], &mut out);
        assert!(out[3] < 0.0);
        assert_eq!(cross(&mut sides, 3, &["a", "b"]), "b between → above");
        assert_eq!(sides[1], Side::Above);
    }

    #[test]
    fn a_polyline_and_its_inverse_agree_on_every_segment() {
        let pts = [(0.1, 0.0), (0.7, 0.3), (0.9, 0.5), (1.0, 0.9)];
        for y in [-0.05, 0.1, 0.3, 0.4, 0.7, 0.95] {
            let (x, side) = polyline_inverse(y, &pts).expect("rising");
            assert_eq!(side, Side::of(x, 0.7, 0.9));
            assert!((side.polyline(x, &pts) - y).abs() < 1e-15, "{y}");
        }
        assert!((polyline_inverse(0.7, &pts).expect("rising").0 - 0.95).abs() < 1e-15);
        assert!(polyline_inverse(0.2, &[(0.1, 0.0), (0.1, 0.3), (0.9, 0.5), (1.0, 0.9)]).is_none());
    }
}
