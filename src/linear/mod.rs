//! Linear analysis: the state matrix of a compiled study at its initial operating point, its
//! eigenvalues and the modes an engineer reads from them.
//!
//! The Jacobian is the solver's (automatic differentiation of every model's residual), so the
//! linear model is exactly the nonlinear one linearised; the algebraic variables are
//! eliminated, `A = f_x − f_y·g_y⁻¹·g_x` (PSID and ANDES do the same), and the dense
//! eigenproblem of `A` is solved with faer. Limit modes are those at the operating point.

use crate::dae::Dae;
use faer::Mat;
use faer::linalg::solvers::{DenseSolveCore, Solve};
use serde::Serialize;

/// Why a linearisation failed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LinearError {
    /// `g_y` is singular: the algebraic variables are not determined by the states.
    #[error("the algebraic Jacobian g_y is singular: the algebraic equations do not fix the algebraic variables")]
    SingularAlgebraic,
    /// The eigenvalue iteration failed.
    #[error("the eigenvalue computation did not converge: {0}")]
    Eigen(String),
    /// The Jacobian holds NaN or infinity.
    #[error("the Jacobian at the operating point is not finite")]
    NotFinite,
    /// A model has a dead time, which a state matrix cannot hold.
    #[error("{0} has a dead time, which the linear analysis does not represent (set its TD to 0 for the eigenvalues)")]
    DeadTime(String),
}

/// The reduced state matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct StateMatrix {
    /// Row-major `n × n`, `n` = number of states.
    pub a: Vec<f64>,
    /// State names, `DEVICE.model.state`.
    pub states: Vec<String>,
}

impl StateMatrix {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.states.len()
    }

    /// Entry `(i, j)`.
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.a[i * self.n() + j]
    }
}

/// Linearises `dae` at `z` and eliminates the algebraic variables; states that neither move
/// nor act on another are left out.
pub fn state_matrix(dae: &mut Dae, z: &[f64]) -> Result<StateMatrix, LinearError> {
    if let Some(slot) = dae.slots.iter().find(|s| s.device.dead_time().is_some()) {
        return Err(LinearError::DeadTime(format!("{} ({})", slot.name, slot.device.kind())));
    }
    let n = dae.len();
    let nx = dae.n_states;
    let ny = n - nx;
    let mut values = vec![0.0; dae.pattern.len()];
    dae.jacobian(z, &mut values);
    if values.iter().any(|v| !v.is_finite()) {
        return Err(LinearError::NotFinite);
    }
    let mut j = Mat::<f64>::zeros(n, n);
    for (&(r, c), v) in dae.pattern.iter().zip(&values) {
        j[(r, c)] += v;
    }
    let fx = j.submatrix(0, 0, nx, nx).to_owned();
    let a = if ny == 0 {
        fx
    } else {
        let fy = j.submatrix(0, nx, nx, ny);
        let gx = j.submatrix(nx, 0, ny, nx);
        let gy = j.submatrix(nx, nx, ny, ny).to_owned();
        let lu = gy.partial_piv_lu();
        let x = lu.solve(gx);
        if x.col_iter().flat_map(|c| c.iter().copied().collect::<Vec<_>>()).any(|v| !v.is_finite()) {
            return Err(LinearError::SingularAlgebraic);
        }
        &fx - fy * &x
    };
    // A state whose row and column are both zero neither moves nor acts on anything: a
    // protection timer that is not timing, a tripped motor's hold. It is no mode of the
    // system, only a zero eigenvalue that would read as one; it is left out.
    let keep: Vec<usize> = (0..nx).filter(|&i| (0..nx).any(|k| a[(i, k)] != 0.0 || a[(k, i)] != 0.0)).collect();
    let states = keep.iter().map(|&i| dae.names[i].clone()).collect();
    let a = keep.iter().flat_map(|&i| keep.iter().map(move |&k| (i, k))).map(|(i, k)| a[(i, k)]).collect();
    Ok(StateMatrix { a, states })
}

/// One eigenvalue and what it means.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mode {
    /// Real part σ, 1/s.
    pub re: f64,
    /// Imaginary part ω, rad/s.
    pub im: f64,
    /// Frequency `|ω|/2π`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio `ζ = −σ/|λ|` (1 for a stable real mode, −1 for an unstable one); NaN for
    /// an eigenvalue at the origin ([`ORIGIN`]), where it has no meaning.
    pub damping: f64,
    /// Time constant `−1/σ` of the mode (of its envelope when oscillatory), s; negative when
    /// unstable, infinite at the origin.
    pub time_constant: f64,
    /// Participation factor of each state (`|u_ki·w_ik|`, normalised to sum 1), in state order.
    pub participation: Vec<f64>,
}

impl Mode {
    fn new(re: f64, im: f64, participation: Vec<f64>) -> Self {
        let mag = re.hypot(im);
        // Round-off puts the angle reference's zero at ±10⁻⁸, which would read as ζ = ∓1 and
        // τ = ∓10⁸ s: at the origin neither means anything.
        let at_origin = mag <= ORIGIN;
        Mode {
            re,
            im,
            frequency_hz: im.abs() / std::f64::consts::TAU,
            damping: if at_origin { f64::NAN } else { -re / mag },
            time_constant: if at_origin { f64::INFINITY } else { -1.0 / re },
            participation,
        }
    }

    /// True for an eigenvalue at the origin ([`ORIGIN`]): no mode of the dynamics.
    pub fn at_origin(&self) -> bool {
        self.re.hypot(self.im) <= ORIGIN
    }
}

/// The eigenvalues of `a` only, sorted as [`modes`] sorts them (cheaper: no eigenvectors).
pub fn eigenvalues(a: &StateMatrix) -> Result<Vec<(f64, f64)>, LinearError> {
    let n = a.n();
    if n == 0 {
        return Ok(Vec::new());
    }
    let m = Mat::from_fn(n, n, |i, j| a.at(i, j));
    let mut ev: Vec<(f64, f64)> =
        m.eigenvalues().map_err(|e| LinearError::Eigen(format!("{e:?}")))?.iter().map(|c| (c.re, c.im)).collect();
    ev.sort_by(order);
    Ok(ev)
}

/// All modes of `a` with participation factors, sorted by real part (least damped first), then
/// by imaginary part (positive first), so conjugate pairs sit together.
pub fn modes(a: &StateMatrix) -> Result<Vec<Mode>, LinearError> {
    let n = a.n();
    if n == 0 {
        return Ok(Vec::new());
    }
    let m = Mat::from_fn(n, n, |i, j| a.at(i, j));
    let eig = m.eigen().map_err(|e| LinearError::Eigen(format!("{e:?}")))?;
    let (u, s) = (eig.U(), eig.S().column_vector());
    let w = u.partial_piv_lu().inverse(); // rows of U⁻¹ are the left eigenvectors
    let mut out: Vec<Mode> = (0..n)
        .map(|i| {
            let p: Vec<f64> = (0..n).map(|k| (u[(k, i)] * w[(i, k)]).norm()).collect();
            let sum: f64 = p.iter().sum();
            let p = if sum > 0.0 && sum.is_finite() { p.iter().map(|v| v / sum).collect() } else { p };
            Mode::new(s[i].re, s[i].im, p)
        })
        .collect();
    out.sort_by(|a, b| order(&(a.re, a.im), &(b.re, b.im)));
    Ok(out)
}

/// Least damped first (largest real part), then positive imaginary part first. Real parts
/// within 1e-12 of each other count as equal, so conjugate pairs stay together.
fn order(a: &(f64, f64), b: &(f64, f64)) -> std::cmp::Ordering {
    if (a.0 - b.0).abs() <= 1e-12 * (1.0 + a.0.abs()) { b.1.total_cmp(&a.1) } else { b.0.total_cmp(&a.0) }
}

/// Eigenvalues within this distance of the origin, 1/s, are no mode of a frequency study:
/// shifting every angle of a network by the same amount changes nothing, so the state matrix
/// of a network without an infinite bus has an exact zero eigenvalue (the angle reference),
/// which comes out of the eigen solver as round-off (1.4e-8 on `tests/network/ufls.study`),
/// and an infinite bus's held angle and speed add two more. A time constant of 10⁶ s (11
/// days) is far beyond any model's; the system metrics of sweeps and tunes leave these out
/// (docs/metrics.md, "Eigenvalue metrics").
pub const ORIGIN: f64 = 1e-6;

/// The eigenvalues that are modes of the dynamics: those at the origin ([`ORIGIN`]) left out.
pub fn dynamic_modes(eigenvalues: &[(f64, f64)]) -> Vec<(f64, f64)> {
    eigenvalues.iter().copied().filter(|(re, im)| re.hypot(*im) > ORIGIN).collect()
}

/// The smallest damping ratio over all modes (1 when every mode is real and stable; negative
/// when any mode is unstable). NaN for a system without states.
pub fn min_damping(eigenvalues: &[(f64, f64)]) -> f64 {
    eigenvalues
        .iter()
        .map(|&(re, im)| {
            let mag = re.hypot(im);
            if mag == 0.0 { 0.0 } else { -re / mag }
        })
        .fold(f64::NAN, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(rows: &[&[f64]]) -> StateMatrix {
        let n = rows.len();
        StateMatrix {
            a: rows.iter().flat_map(|r| r.iter().copied()).collect(),
            states: (0..n).map(|i| format!("x{i}")).collect(),
        }
    }

    #[test]
    fn damped_oscillator() {
        // x'' + 2ζω x' + ω² x = 0 with ω = 3, ζ = 0.2: λ = −0.6 ± j·3·√(1 − 0.04).
        let a = matrix(&[&[0.0, 1.0], &[-9.0, -1.2]]);
        let m = modes(&a).expect("eigen");
        assert_eq!(m.len(), 2);
        assert!((m[0].re + 0.6).abs() < 1e-12);
        assert!((m[0].im - 3.0 * 0.96f64.sqrt()).abs() < 1e-12);
        assert!(m[0].im > 0.0 && m[1].im < 0.0, "conjugates together, positive first");
        assert!((m[0].damping - 0.2).abs() < 1e-12);
        assert!((m[0].frequency_hz - 3.0 * 0.96f64.sqrt() / std::f64::consts::TAU).abs() < 1e-12);
        assert!((m[0].time_constant - 1.0 / 0.6).abs() < 1e-12);
        assert!((m[0].participation.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((min_damping(&eigenvalues(&a).expect("eigen")) - 0.2).abs() < 1e-12);
    }

    #[test]
    fn the_zero_of_an_angle_reference_is_no_dynamic_mode() {
        // Two rotors swinging against each other, each angle driven by its speed:
        // δ1' = ω1, δ2' = ω2, ω1' = −k(δ1 − δ2) − d·ω1, ω2' = k(δ1 − δ2) − d·ω2. Shifting both
        // angles changes nothing (λ = 0); the common speed decays at −d; the swing mode is
        // λ² + dλ + 2k = 0, ζ = d/(2√(2k)).
        let (k, d) = (4.5, 0.6);
        let a = matrix(&[&[0.0, 0.0, 1.0, 0.0], &[0.0, 0.0, 0.0, 1.0], &[-k, k, -d, 0.0], &[k, -k, 0.0, -d]]);
        let ev = eigenvalues(&a).expect("eigen");
        assert_eq!(ev.iter().filter(|(re, im)| re.hypot(*im) <= ORIGIN).count(), 1, "{ev:?}");
        let dynamic = dynamic_modes(&ev);
        assert_eq!(dynamic.len(), 3);
        let zeta = d / (2.0 * (2.0 * k).sqrt());
        assert!((min_damping(&dynamic) - zeta).abs() < 1e-12, "{dynamic:?}");
    }

    #[test]
    fn participation_of_decoupled_states_is_one_to_one() {
        let a = matrix(&[&[-1.0, 0.0], &[0.0, -5.0]]);
        let m = modes(&a).expect("eigen");
        assert_eq!((m[0].re, m[1].re), (-1.0, -5.0));
        assert!((m[0].participation[0] - 1.0).abs() < 1e-12 && m[0].participation[1].abs() < 1e-12);
        assert_eq!(m[0].damping, 1.0);
    }

    #[test]
    fn a_zero_mode_has_no_damping_ratio_and_an_infinite_time_constant() {
        // Two rotors coupled by a spring: the common angle is a zero eigenvalue, which the
        // eigen solver returns as round-off of either sign.
        let (k, d) = (4.5, 0.6);
        let a = matrix(&[&[0.0, 0.0, 1.0, 0.0], &[0.0, 0.0, 0.0, 1.0], &[-k, k, -d, 0.0], &[k, -k, 0.0, -d]]);
        let m = modes(&a).expect("eigen");
        let zero: Vec<&Mode> = m.iter().filter(|m| m.at_origin()).collect();
        assert_eq!(zero.len(), 1, "{m:?}");
        assert!(zero[0].damping.is_nan() && zero[0].time_constant == f64::INFINITY, "{:?}", zero[0]);
        assert!(m.iter().filter(|m| !m.at_origin()).all(|m| m.damping > 0.0 && m.time_constant > 0.0));
        let tiny = Mode::new(-2.5e-14, 0.0, vec![1.0]);
        assert!(tiny.damping.is_nan() && tiny.time_constant.is_infinite());
    }
}
