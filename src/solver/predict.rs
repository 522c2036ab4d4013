//! The Newton starting point of a step: extrapolation of the last accepted points
//! (docs/solver.md, "One step").
//!
//! Polynomial extrapolation through the last three points (quadratic; linear with two), with
//! the network's phasors extrapolated in polar form: off nominal frequency every bus voltage
//! turns at the frequency deviation, which a polynomial in `Vr`, `Vi` follows only to
//! `h³·Δω³·|V|` while magnitude and angle are close to linear in time. On a grid settled at
//! −0.08 Hz that was most of the residual the first Newton iteration had to remove.

/// Lagrange weights at `τ = h` of the points at `τ = 0, −h1, −h1 − h2` (the accepted point
/// and the ones before it); `h2 = None` for linear extrapolation from two points.
pub fn weights(h: f64, h1: f64, h2: Option<f64>) -> [f64; 3] {
    match h2 {
        Some(h2) => [
            (h + h1) * (h + h1 + h2) / (h1 * (h1 + h2)),
            -h * (h + h1 + h2) / (h1 * h2),
            h * (h + h1) / ((h1 + h2) * h2),
        ],
        None => [1.0 + h / h1, -h / h1, 0.0],
    }
}

/// `z = Σ w_k·p_k` (written as `zn + Σ w_k·(p_k − zn)`) over the points `p = [zn, zprev, zprev2]`, then each phasor pair redone in
/// polar form (magnitude and angle relative to `zn`'s, each extrapolated with the same
/// weights). A pair whose magnitude is near zero at any point (a bolted fault, a dead bus)
/// keeps the Cartesian value: its angle means nothing there.
pub fn extrapolate(z: &mut [f64], points: [&[f64]; 3], w: [f64; 3], phasors: &[(usize, usize)]) {
    let [p0, p1, p2] = points;
    // In differences from `zn` (the weights sum to 1): a variable that has not moved is
    // predicted exactly, bit for bit (a held state, a flat run).
    let (p0, p1, p2) = (&p0[..z.len()], &p1[..z.len()], &p2[..z.len()]);
    for (((zi, &a), &b), &c) in z.iter_mut().zip(p0).zip(p1).zip(p2) {
        *zi = a + w[1] * (b - a) + w[2] * (c - a);
    }
    for &(re, im) in phasors {
        if let Some((r, i)) = polar(points, w, re, im) {
            z[re] = r;
            z[im] = i;
        }
    }
}

fn polar(points: [&[f64]; 3], w: [f64; 3], re: usize, im: usize) -> Option<(f64, f64)> {
    const SMALLEST: f64 = 1e-6;
    let (r0, i0) = (points[0][re], points[0][im]);
    // Magnitudes are of order 1 pu: no overflow to guard against as `hypot` does.
    let m0 = (r0 * r0 + i0 * i0).sqrt();
    if m0 < SMALLEST {
        return None;
    }
    let (mut magnitude, mut angle) = (m0, 0.0);
    for k in 1..3 {
        if w[k] == 0.0 {
            continue;
        }
        let (rk, ik) = (points[k][re], points[k][im]);
        let mk = (rk * rk + ik * ik).sqrt();
        if mk < SMALLEST {
            return None;
        }
        // Angle of p_k relative to p_0: arg(p_k · conj(p_0)), in (−π, π].
        let relative = small_atan2(ik * r0 - rk * i0, rk * r0 + ik * i0);
        magnitude += w[k] * (mk - m0);
        angle += w[k] * relative;
    }
    if angle == 0.0 && magnitude == m0 {
        return Some((r0, i0)); // a phasor that has not moved stays where it is, exactly
    }
    let (sin, cos) = small_sin_cos(angle);
    let scale = magnitude / m0;
    Some((scale * (r0 * cos - i0 * sin), scale * (r0 * sin + i0 * cos)))
}

/// `atan2(y, x)`, by its series when the angle is below 0.1 rad (a step turns a phasor by a
/// few hundredths of a radian; the series' error there is below 1e-11 rad, well inside what
/// Newton removes from a prediction), by the library function otherwise.
fn small_atan2(y: f64, x: f64) -> f64 {
    if x > 0.0 && y.abs() < 0.1 * x {
        let t = y / x;
        let t2 = t * t;
        t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0 - t2 / 9.0))))
    } else {
        y.atan2(x)
    }
}

/// `(sin a, cos a)`, by their series below 0.1 rad (error below 1e-12), else the library's.
fn small_sin_cos(a: f64) -> (f64, f64) {
    if a.abs() < 0.1 {
        let a2 = a * a;
        let sin = a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0)));
        let cos = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0)));
        (sin, cos)
    } else {
        a.sin_cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_weights_reproduce_a_parabola_on_uneven_steps() {
        let f = |t: f64| 0.3 - 1.7 * t + 2.9 * t * t;
        let (h, h1, h2) = (0.004, 0.005, 0.0021);
        let w = weights(h, h1, Some(h2));
        let guess = w[0] * f(0.0) + w[1] * f(-h1) + w[2] * f(-h1 - h2);
        assert!((guess - f(h)).abs() < 1e-14, "{guess} vs {}", f(h));
        let w = weights(h, h1, None);
        let line = |t: f64| 0.3 - 1.7 * t;
        assert!((w[0] * line(0.0) + w[1] * line(-h1) - line(h)).abs() < 1e-15);
    }

    #[test]
    fn a_turning_phasor_is_extrapolated_exactly() {
        // |V| = 1.02 turning at −0.08 Hz: exact in polar form, O(h³) off in Cartesian form.
        let omega = -2.0 * std::f64::consts::PI * 0.08;
        let phasor = |t: f64| {
            let a = 0.3 + omega * t;
            [1.02 * a.cos(), 1.02 * a.sin()]
        };
        let h = 0.005;
        let points = [phasor(0.0), phasor(-h), phasor(-2.0 * h)];
        let w = weights(h, h, Some(h));
        let mut z = [0.0; 2];
        extrapolate(&mut z, [&points[0], &points[1], &points[2]], w, &[(0, 1)]);
        let exact = phasor(h);
        let polar_error = (z[0] - exact[0]).hypot(z[1] - exact[1]);
        extrapolate(&mut z, [&points[0], &points[1], &points[2]], w, &[]);
        let cartesian_error = (z[0] - exact[0]).hypot(z[1] - exact[1]);
        assert!(polar_error < 1e-15, "{polar_error:e}");
        assert!(cartesian_error > 1e-9, "{cartesian_error:e}");
    }

    #[test]
    fn the_small_angle_series_agree_with_the_library() {
        for k in -200..=200 {
            let a = f64::from(k) * 1e-3;
            let (sin, cos) = small_sin_cos(a);
            assert!((sin - a.sin()).abs() < 1e-14 && (cos - a.cos()).abs() < 1e-14, "{a}");
            let (y, x) = (1.7 * a.sin(), 1.7 * a.cos());
            assert!((small_atan2(y, x) - y.atan2(x)).abs() < 2e-11, "{a}");
        }
        assert_eq!(small_atan2(1.0, -1.0), 1.0f64.atan2(-1.0));
    }

    #[test]
    fn what_has_not_moved_is_predicted_exactly() {
        let still = [0.123_456_789, 1.000_000_000_000_4, -3.3];
        let w = weights(0.005, 0.0031, Some(0.0047));
        let mut z = [0.0; 3];
        extrapolate(&mut z, [&still, &still, &still], w, &[(0, 1)]);
        assert_eq!(z, still);
    }

    #[test]
    fn a_phasor_through_zero_stays_cartesian() {
        let points = [[0.0, 0.0], [0.5, 0.1], [0.9, 0.2]];
        let w = weights(0.01, 0.01, Some(0.01));
        let mut z = [0.0; 2];
        extrapolate(&mut z, [&points[0], &points[1], &points[2]], w, &[(0, 1)]);
        assert!((z[0] - (-0.6)).abs() < 1e-12 && (z[1] - (-0.1)).abs() < 1e-12, "{z:?}");
    }
}
