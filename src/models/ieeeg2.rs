//! PSS/E IEEEG2: IEEE type 2 speed-governing model, a hydro governor with the ideal water
//! column (PSS/E Model Library, IEEEG2; IEEE Committee Report 1973, Fig. 6).
//!
//! States `x1` (governor lead–lag), `x2` (gate actuator lag), `xw` (water column); algebraic
//! `Pm` and the gate `g`; input `Δω`.
//!
//! ```text
//! T1 dx1/dt = K·Δω − x1                         (eq. 1: lag of K(1 + sT2)/(1 + sT1))
//! y1        = x1 + (T2/T1)(K·Δω − x1)           (eq. 2: its output)
//! T3 dx2/dt = y1 − x2                           (eq. 3: gate actuator 1/(1 + sT3))
//! g         = clamp(P0 − x2, PMIN, PMAX)        (eq. 4: the gate, a static limit)
//! (T4/2) dxw/dt = 3g − xw                       (eq. 5: (1 − sT4)/(1 + sT4/2) = −2 + 3/(1 + sT4/2))
//! Pm        = xw − 2g                           (eq. 6)
//! ```
//!
//! In steady state `Pm = P0 − K·Δω`: `1/K` is the permanent droop. The limit of eq. 4 is a
//! static clamp (the lags before it hold no memory of the limit), realised as hybrid modes:
//! at a limit `g` is the bound and the mode leaves it when `P0 − x2` comes back inside.
//! `T1`, `T3` and `T4` must be positive (PSS/E's bypass of a zero `T1` or `T4` is not taken
//! over: a zero there is refused by the range check); `T2 = 0` makes eq. 1–2 a plain lag.

use super::spec::{self, Build, GovernorStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// IEEEG2 parameters, PSS/E DYR order, on the unit's rating.
    pub struct Ieeeg2Params {
        k: "K", PerUnit, NonNegative, "governor gain (1/droop)";
        t1: "T1", Time, Positive, "governor lag";
        t2: "T2", Time, NonNegative, "governor lead";
        t3: "T3", Time, Positive, "gate actuator time constant";
        pmax: "PMAX", PerUnit, Any, "maximum gate";
        pmin: "PMIN", PerUnit, Any, "minimum gate";
        t4: "T4", Time, Positive, "water starting time";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "ieeeg2",
    dyr: &["IEEEG2"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: Ieeeg2Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[Limits { lo: "PMIN", hi: "PMAX", zero_hi_computed: false }],
    variables: &["x1", "x2", "xw", "Pm", "g"],
    channels: &[("gate", "g")],
    source_reactance: None,
    grid_following: false,
    reference: Some("P0"),
    doc: "docs/models.md, IEEEG2",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Ieeeg2Params::from_slice)?;
    let (gov, own) = Ieeeg2::init(p, at.pm0)?;
    Ok(Started::new(Device::Ieeeg2(gov), own))
}

/// Index of the reference `P0` in [`Model::set`]: right after the parameters.
pub const P0: usize = Ieeeg2Params::COUNT;

/// Where the gate is (eq. 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GateMode {
    /// `g = P0 − x2`.
    Free,
    /// `g = PMAX`.
    AtMax,
    /// `g = PMIN`.
    AtMin,
}

/// An IEEEG2 instance.
#[derive(Debug, Clone)]
pub struct Ieeeg2 {
    /// Parameters.
    pub p: Ieeeg2Params,
    /// The load reference `P0`, set at initialisation (`P0 = Pm0`).
    pub p0: f64,
    /// Limit mode of the gate.
    pub mode: GateMode,
}

impl Ieeeg2 {
    /// Initialises for mechanical power `pm0` at `Δω = 0`: `x1 = x2 = 0`, `g = P0 = Pm0`,
    /// `xw = 3·Pm0`; refuses `Pm0 ∉ [PMIN, PMAX]`. Returns the instance and
    /// `[x1, x2, xw, Pm, g]`.
    pub fn init(p: Ieeeg2Params, pm0: f64) -> Result<(Ieeeg2, Vec<f64>), InitError> {
        let Some(pm0) = spec::in_band(pm0, p.pmin, p.pmax) else {
            return Err(InitError::OutsideLimits {
                param: if pm0 > p.pmax { "PMAX" } else { "PMIN" },
                reason: format!("IEEEG2 gate g = Pm0 = {pm0} outside [PMIN, PMAX] = [{}, {}]", p.pmin, p.pmax),
            });
        };
        let gov = Ieeeg2 { p, p0: pm0, mode: GateMode::Free };
        Ok((gov, vec![0.0, 0.0, 3.0 * pm0, pm0, pm0]))
    }

    /// The gate demand before the limit, `P0 − x2` (eq. 4).
    fn demand<T: Scalar>(&self, x2: T) -> T {
        c::<T>(self.p0) - x2
    }
}

impl Model for Ieeeg2 {
    fn kind(&self) -> &'static str {
        SPEC.name
    }

    fn states(&self) -> &'static [&'static str] {
        &["x1", "x2", "xw"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm", "g"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "T1 dx1/dt = K·Δω − x1 (governor lead–lag, IEEEG2 eq. 1)",
            "T3 dx2/dt = x1 + (T2/T1)(K·Δω − x1) − x2 (gate actuator, eq. 2–3)",
            "(T4/2) dxw/dt = 3g − xw (water column, eq. 5)",
            "0 = Pm − (xw − 2g) (turbine power, eq. 6)",
            "0 = g − clamp(P0 − x2, PMIN, PMAX) (gate limit, eq. 4)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let (x1, x2, xw, pm, g, dw) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let u = dw * p.k;
        out[0] = (u - x1) / p.t1;
        let y1 = x1 + (u - x1) * (p.t2 / p.t1);
        out[1] = (y1 - x2) / p.t3;
        out[2] = (g * 3.0 - xw) / (0.5 * p.t4);
        out[3] = pm - (xw - g * 2.0);
        out[4] = g - match self.mode {
            GateMode::Free => self.demand(x2),
            GateMode::AtMax => c(p.pmax),
            GateMode::AtMin => c(p.pmin),
        };
    }

    fn n_guards(&self) -> usize {
        2
    }

    /// Guards (positive while the mode holds), with `d = P0 − x2`: Free: `PMAX − d`,
    /// `d − PMIN`; AtMax: `d − PMAX`; AtMin: `PMIN − d`.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let (p, d) = (&self.p, self.demand(v[1]));
        let g = match self.mode {
            GateMode::Free => [p.pmax - d, d - p.pmin],
            GateMode::AtMax => [d - p.pmax, f64::INFINITY],
            GateMode::AtMin => [p.pmin - d, f64::INFINITY],
        };
        out[..2].copy_from_slice(&g);
    }

    fn cross(&mut self, k: usize, _v: &mut [f64]) -> String {
        let from = self.mode;
        self.mode = match (from, k) {
            (GateMode::Free, 0) => GateMode::AtMax,
            (GateMode::Free, _) => GateMode::AtMin,
            _ => GateMode::Free,
        };
        format!("gate {} → {}", mode_name(from), mode_name(self.mode))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    fn set(&mut self, param: usize, value: f64) -> bool {
        self.p.set_or_reference(param, value, &mut self.p0)
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get_or_reference(param, self.p0)
    }
}

fn mode_name(m: GateMode) -> &'static str {
    match m {
        GateMode::Free => "free",
        GateMode::AtMax => "at PMAX",
        GateMode::AtMin => "at PMIN",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;
    use num_complex::Complex64;
    use num_dual::Dual64;

    /// Typical hydro data (the CIM GovHydroIEEE0 typical values with a lead): K 20 (5 %
    /// droop), T1 0.25 s, T2 0.1 s, T3 0.1 s, PMAX 1, PMIN 0, T4 1.5 s.
    fn typical() -> Ieeeg2Params {
        Ieeeg2Params::from_slice(&[20.0, 0.25, 0.1, 0.1, 1.0, 0.0, 1.5]).expect("7 values")
    }

    fn residual(gov: &Ieeeg2, v: &[f64]) -> [f64; 5] {
        let mut out = [f64::NAN; 5];
        gov.residual(v, &mut out);
        out
    }

    #[test]
    fn parameters_are_in_dyr_order() {
        let p = typical();
        assert_eq!(p.to_array(), [20.0, 0.25, 0.1, 0.1, 1.0, 0.0, 1.5]);
        assert_eq!(SPEC.params.iter().map(|s| s.name).collect::<Vec<_>>(), ["K", "T1", "T2", "T3", "PMAX", "PMIN", "T4"]);
        assert!(Ieeeg2Params::from_slice(&[0.0; 6]).is_none());
        assert_eq!(P0, 7);
    }

    #[test]
    fn initialisation_is_a_steady_state() {
        for pm0 in [0.0, 0.35, 0.7, 1.0] {
            let (gov, own) = Ieeeg2::init(typical(), pm0).expect("inside limits");
            let v: Vec<f64> = own.iter().copied().chain([0.0]).collect();
            for (i, r) in residual(&gov, &v).iter().enumerate() {
                assert!(r.abs() < 1e-15, "Pm0 {pm0}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn steady_state_is_the_droop_line() {
        // At a held Δω the equilibrium is x1 = x2 = K·Δω, g = P0 − K·Δω, xw = 3g, Pm = g:
        // the residual must vanish there, for any Δω that keeps the gate inside its limits.
        let (gov, _) = Ieeeg2::init(typical(), 0.6).expect("inside limits");
        for dw in [-0.01, -0.002, 0.003, 0.02] {
            let g = 0.6 - 20.0 * dw;
            let v = [20.0 * dw, 20.0 * dw, 3.0 * g, g, g, dw];
            for (i, r) in residual(&gov, &v).iter().enumerate() {
                assert!(r.abs() < 1e-14, "Δω {dw}, equation {i}: {r}");
            }
        }
    }

    #[test]
    fn initial_power_outside_the_gate_limits_is_refused() {
        let err = Ieeeg2::init(typical(), 1.2).expect_err("above PMAX");
        assert!(matches!(err, InitError::OutsideLimits { param: "PMAX", .. }), "{err:?}");
        let err = Ieeeg2::init(typical(), -0.1).expect_err("below PMIN");
        assert!(matches!(err, InitError::OutsideLimits { param: "PMIN", .. }), "{err:?}");
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (gov, _) = Ieeeg2::init(typical(), 0.6).expect("inside limits");
        let v = [0.031, -0.024, 1.9, 0.58, 0.61, -0.004];
        for mode in [GateMode::Free, GateMode::AtMax, GateMode::AtMin] {
            let err = model_jacobian_mismatch(&Ieeeg2 { mode, ..gov.clone() }, &v);
            assert!(err < 1e-8, "{mode:?}: {err}");
        }
    }

    /// `∂out/∂v` at `v` by dual numbers, one column per local variable.
    fn jacobian(gov: &Ieeeg2, v: &[f64]) -> Vec<Vec<f64>> {
        let mut columns = Vec::new();
        for k in 0..v.len() {
            let vd: Vec<Dual64> = v.iter().enumerate().map(|(j, &x)| Dual64::new(x, f64::from(j == k))).collect();
            let mut out = [Dual64::from(0.0); 5];
            gov.residual(&vd, &mut out);
            columns.push(out.iter().map(|o| o.eps).collect());
        }
        (0..5).map(|i| columns.iter().map(|col: &Vec<f64>| col[i]).collect()).collect()
    }

    /// Solves the complex `n×n` system `a·x = b` by Gaussian elimination with partial pivoting.
    fn solve(mut a: Vec<Vec<Complex64>>, mut b: Vec<Complex64>) -> Vec<Complex64> {
        let n = b.len();
        for col in 0..n {
            let pivot = (col..n).max_by(|&i, &j| a[i][col].norm().total_cmp(&a[j][col].norm())).expect("rows");
            a.swap(col, pivot);
            b.swap(col, pivot);
            let pivot_row = a[col].clone();
            for row in col + 1..n {
                let f = a[row][col] / pivot_row[col];
                for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                    *x -= f * p;
                }
                let sub = f * b[col];
                b[row] -= sub;
            }
        }
        let mut x = vec![Complex64::new(0.0, 0.0); n];
        for row in (0..n).rev() {
            let s: Complex64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
            x[row] = (b[row] - s) / a[row][row];
        }
        x
    }

    #[test]
    fn linearisation_is_the_transfer_function_of_the_definition() {
        // With the gate inside its limits, ΔPm/Δω(s) = −K(1 + sT2)/((1 + sT1)(1 + sT3)) ·
        // (1 − sT4)/(1 + sT4/2). From the residual's Jacobian: solve [sI − f_x, −f_y; −g_x,
        // −g_y]·[x; y] = [f_u; g_u] for a unit Δω at s = jω and read Pm.
        let p = typical();
        let (gov, own) = Ieeeg2::init(p, 0.6).expect("inside limits");
        let v: Vec<f64> = own.iter().copied().chain([0.0]).collect();
        let j = jacobian(&gov, &v);
        for w in [0.05, 0.4, 1.0, 3.0, 12.0] {
            let s = Complex64::new(0.0, w);
            let a: Vec<Vec<Complex64>> = (0..5)
                .map(|i| {
                    (0..5)
                        .map(|k| {
                            let d = if i < 3 && i == k { s } else { Complex64::new(0.0, 0.0) };
                            d - j[i][k]
                        })
                        .collect()
                })
                .collect();
            // Algebraic rows read 0 = g(x, y, u): −g_z·z = g_u·u, the same sign as the states'.
            let b: Vec<Complex64> = (0..5).map(|i| Complex64::new(j[i][5], 0.0)).collect();
            let z = solve(a, b);
            let want = -p.k * (1.0 + s * p.t2) / ((1.0 + s * p.t1) * (1.0 + s * p.t3)) * (1.0 - s * p.t4)
                / (1.0 + s * (0.5 * p.t4));
            assert!((z[3] - want).norm() < 1e-12 * (1.0 + want.norm()), "ω {w}: {} against {want}", z[3]);
        }
    }

    #[test]
    fn the_gate_clamps_and_comes_back() {
        let (mut gov, _) = Ieeeg2::init(typical(), 0.9).expect("inside limits");
        let mut guards = [0.0; 2];
        // Underspeed: the demand P0 − x2 rises past PMAX.
        let mut v = [-0.01, -0.2, 3.3, 1.1, 1.1, -0.01];
        gov.guards(&v, &mut guards);
        assert!(guards[0] < 0.0 && guards[1] > 0.0);
        assert_eq!(gov.cross(0, &mut v), "gate free → at PMAX");
        assert_eq!(residual(&gov, &[-0.01, -0.2, 3.0, 1.0, 1.0, -0.01])[4], 0.0, "g held at PMAX");
        gov.guards(&[0.0, -0.05, 0.0, 0.0, 0.0, 0.0], &mut guards);
        assert!(guards[0] < 0.0, "demand 0.95 is back inside: the AtMax guard turns negative");
        assert_eq!(gov.cross(0, &mut v), "gate at PMAX → free");
        assert_eq!(gov.mode, GateMode::Free);
    }

    #[test]
    fn set_and_get_by_dyr_index_then_p0() {
        let (mut gov, _) = Ieeeg2::init(typical(), 0.5).expect("inside limits");
        assert!(gov.set(0, 25.0) && gov.get(0) == Some(25.0) && gov.p.k == 25.0);
        assert!(gov.set(6, 2.0) && gov.p.t4 == 2.0);
        assert!(gov.set(P0, 0.55) && gov.get(P0) == Some(0.55));
        assert!(!gov.set(P0 + 1, 0.0) && gov.get(P0 + 1).is_none());
    }
}
