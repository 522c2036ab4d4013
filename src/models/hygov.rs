//! PSS/E HYGOV: hydro turbine and governor (docs/models.md §1.2).
//!
//! States `e` (filtered error), `c` (desired gate, the PI output), `g` (gate), `q` (flow);
//! algebraic `Pm`; input `Δω`.
//!
//! ```text
//! u_f   = nref − Δω − R·c                      (eq. 1: droop feedback from c)
//! de/dt = (u_f − e)/Tf                         (eq. 2)
//! v     = (e + Tr·de/dt)/(r·Tr)                (eq. 3: derivative of the PI (1+sTr)/(r Tr s))
//! dc/dt = clamp(v, ±VELM), non-windup c ∈ [Gmin, Gmax]   (eq. 4)
//! dg/dt = (c − g)/Tg                           (eq. 5)
//! h     = (q/g)²                               (eq. 6)
//! dq/dt = (1 − h)/Tw                           (eq. 7)
//! Pm    = At·h·(q − qNL) − Dturb·g·Δω          (eq. 8)
//! ```
//!
//! The rate limit and the position limits on `c` are hybrid modes, not clipping: in a
//! rate-limited mode `dc/dt = ±VELM` exactly; at a position limit `dc/dt = 0` with `c` on the
//! bound. The solver switches mode where a guard crosses zero, located inside the step.
//!
//! **Elastic water column** (`Te > 0`, not a PSS/E CON; reference models.md §1.5, lumped
//! n = 1): with `b = (2Te/π)²` and two more states `y1`, `y2`, eq. 7 becomes
//!
//! ```text
//! dq/dt  = 4(1 − h)/Tw − 3·y2      (eq. E1)
//! dy1/dt = y2                      (eq. E2)
//! dy2/dt = (q − y1)/b              (eq. E3)
//! ```
//!
//! so that `Δh = −(Tw/Te)·tanh(Te·s)·Δq` with `tanh(x) ≈ x(1 + x²/π²)/(1 + 4x²/π²)`. At rest
//! `y1 = q`, `y2 = 0`; as `Te → 0`, `y1 → q`, `y2 → dq/dt` and eq. E1 is 4 × eq. 7.

use super::spec::{
    self, Bound, Build, Dim, GovernorStart, InitError, Kind, Limits, ModelSpec, ParamSpec, Started, Values,
};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// HYGOV parameters, PSS/E DYR order (all on the unit's rating).
    pub struct HygovParams {
        r_perm: "R" | "Rp" | "RP", PerUnit, NonNegative, "permanent droop";
        r_temp: "r" | "RT" | "Rt", PerUnit, Positive, "temporary droop";
        tr: "Tr" | "TR", Time, Positive, "governor (dashpot reset) time constant";
        tf: "Tf" | "TF", Time, Positive, "filter time constant";
        tg: "Tg" | "TG", Time, Positive, "gate servo time constant";
        velm: "VELM" | "Velm", Rate, Positive, "gate velocity limit";
        gmax: "Gmax" | "GMAX", PerUnit, Positive, "maximum gate opening";
        gmin: "Gmin" | "GMIN", PerUnit, NonNegative, "minimum gate opening";
        tw: "Tw" | "TW", Time, Positive, "water time constant";
        at: "At" | "AT", PerUnit, Positive, "turbine gain";
        dturb: "Dturb" | "DTURB", PerUnit, NonNegative, "turbine damping";
        qnl: "qNL" | "QNL", PerUnit, NonNegative, "no-load flow";
    }
}

/// The elastic column's wave travel time: not a PSS/E CON, so after them and optional.
const TE: ParamSpec = spec::param(
    "Te",
    &["TE"],
    Dim::Time,
    Bound::NonNegative,
    "elastic wave travel time L/a of the penstock (0 or left out: rigid water column; not a PSS/E CON)",
);

/// The CONs in DYR order, then `Te`.
const PARAMS: [ParamSpec; HygovParams::COUNT + 1] = {
    let mut out = [TE; HygovParams::COUNT + 1];
    let mut i = 0;
    while i < HygovParams::COUNT {
        out[i] = HygovParams::SPECS[i];
        i += 1;
    }
    out
};

/// Index of `Te` in [`Model::set`].
pub const TE_PARAM: usize = HygovParams::COUNT;

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "hygov",
    dyr: &["HYGOV"],
    dyr_icons: &[],
    kind: Kind::Governor,
    params: &PARAMS,
    optional: &["Te"],
    one_of: None,
    limits: &[Limits { lo: "Gmin", hi: "Gmax", zero_hi_computed: false }],
    variables: &["e", "c", "g", "q", "y1", "y2", "Pm"],
    channels: &[("gate", "g"), ("flow", "q")],
    source_reactance: None,
    grid_following: false,
    reference: Some("nref"),
    doc: "docs/models.md, HYGOV",
    build: Build::Governor(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: GovernorStart) -> Result<Started, InitError> {
    let (cons, te) = values.split_at(HygovParams::COUNT.min(values.len()));
    let p = spec::params(cons, SPEC.name, HygovParams::from_slice)?;
    let (mut gov, init) = Hygov::init(p, at.pm0)
        .map_err(|HygovInitError::GateOutsideLimits { c0 }| InitError::GateOutsideLimits { c0 })?;
    gov.te = te.first().copied().flatten().unwrap_or(0.0);
    let mut own = init.states.to_vec();
    if gov.elastic() {
        own.extend([init.states[3], 0.0]); // y1 = q0, y2 = 0
    }
    own.push(at.pm0);
    Ok(Started::new(Device::Hygov(gov), own))
}

/// Where the gate command `c` is (models.md §0.3: rate limit plus non-windup position limit):
/// the shared gate block, opening and closing at ±VELM between Gmin and Gmax.
pub use super::blocks::gate::GateMode;
use super::blocks::gate::GateLimits;

/// A HYGOV instance.
#[derive(Debug, Clone)]
pub struct Hygov {
    /// Parameters.
    pub p: HygovParams,
    /// Speed/load reference, set at initialisation (`nref = R·c0`).
    pub nref: f64,
    /// Limiter mode.
    pub mode: GateMode,
    /// Elastic wave travel time `Te`, s; 0: the rigid water column of eq. 7.
    pub te: f64,
}

/// Initial state of a HYGOV for a mechanical power `pm0` at `Δω = 0`, `h = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HygovInit {
    /// `[e, c, g, q]`.
    pub states: [f64; 4],
    /// Speed reference.
    pub nref: f64,
}

/// Why a HYGOV cannot start at the requested power.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HygovInitError {
    /// `c0 = Pm0/At + qNL` lies outside `[Gmin, Gmax]`.
    GateOutsideLimits {
        /// The gate the power needs.
        c0: f64,
    },
}

/// Index of `nref` in [`Model::set`]: right after the parameters, `Te` included (the convention
/// of every governor model).
pub const NREF: usize = HygovParams::COUNT + 1;

impl Hygov {
    /// The gate command's rates (±VELM) and positions (Gmax, Gmin) for the gate block.
    fn gate_limits(&self) -> GateLimits {
        GateLimits { up: self.p.velm, down: -self.p.velm, gmax: self.p.gmax, gmin: self.p.gmin }
    }

    /// Initialises for mechanical power `pm0` (models.md §1.2, "Initialisation"):
    /// `q0 = Pm0/At + qNL; g0 = q0; c0 = g0; e0 = 0; nref = R·c0`.
    pub fn init(p: HygovParams, pm0: f64) -> Result<(Hygov, HygovInit), HygovInitError> {
        let q0 = pm0 / p.at + p.qnl;
        let Some(c0) = spec::in_band(q0, p.gmin, p.gmax) else {
            return Err(HygovInitError::GateOutsideLimits { c0: q0 });
        };
        let q0 = c0;
        let nref = p.r_perm * c0;
        let gov = Hygov { p, nref, mode: GateMode::Free, te: 0.0 };
        Ok((gov, HygovInit { states: [0.0, c0, c0, q0], nref }))
    }

    /// The free rate of the gate command, `v` of eq. 3, from `e`, `c`, `Δω`.
    #[inline]
    fn pi_rate<T: Scalar>(&self, e: T, cmd: T, dw: T) -> T {
        let p = &self.p;
        let uf = c::<T>(self.nref) - dw - cmd * p.r_perm;
        let de = (uf - e) / p.tf;
        (e + de * p.tr) / (p.r_temp * p.tr)
    }

    /// True with an elastic water column (`Te > 0`).
    pub fn elastic(&self) -> bool {
        self.te > 0.0
    }

    /// Local index of `Pm` (`Δω` follows): after the four states, or the six of the elastic
    /// column.
    fn pm_index(&self) -> usize {
        if self.elastic() { 6 } else { 4 }
    }

    /// `b = (2·Te/π)²` of eq. E3.
    fn b(&self) -> f64 {
        (2.0 * self.te / std::f64::consts::PI).powi(2)
    }
}

/// Smallest gate used in `h = (q/g)²` (models.md §1.2, implementation notes).
const G_FLOOR: f64 = 1e-6;

impl Model for Hygov {
    fn kind(&self) -> &'static str {
        SPEC.name
    }

    fn states(&self) -> &'static [&'static str] {
        if self.elastic() { &["e", "c", "g", "q", "y1", "y2"] } else { &["e", "c", "g", "q"] }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pm"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["dw"]
    }

    fn equations(&self) -> &'static [&'static str] {
        const GOVERNOR: [&str; 3] = [
            "de/dt = (u_f − e)/Tf (speed error filter, models.md §1.2 eq. 2)",
            "dc/dt = clamp(v, ±VELM) (gate command, eq. 3–4)",
            "dg/dt = (c − g)/Tg (gate servo, eq. 5)",
        ];
        const TURBINE: &str = "0 = Pm − At·h·(q − qNL) + Dturb·g·Δω (turbine power, eq. 8)";
        const RIGID: [&str; 5] = [GOVERNOR[0], GOVERNOR[1], GOVERNOR[2], "dq/dt = (1 − h)/Tw (water column, eq. 7)", TURBINE];
        const ELASTIC: [&str; 7] = [
            GOVERNOR[0],
            GOVERNOR[1],
            GOVERNOR[2],
            "dq/dt = 4(1 − h)/Tw − 3·y2 (elastic water column, lumped n = 1, eq. E1)",
            "dy1/dt = y2 (elastic water column, eq. E2)",
            "dy2/dt = (q − y1)/b, b = (2Te/π)² (elastic water column, eq. E3)",
            TURBINE,
        ];
        if self.elastic() { &ELASTIC } else { &RIGID }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let k = self.pm_index();
        let (e, cmd, g, q, pm, dw) = (v[0], v[1], v[2], v[3], v[k], v[k + 1]);
        let uf = c::<T>(self.nref) - dw - cmd * p.r_perm;
        let de = (uf - e) / p.tf;
        let dc = self.mode.rate(|| self.pi_rate(e, cmd, dw), &self.gate_limits());
        let g_safe = if g.re() < G_FLOOR { c(G_FLOOR) } else { g };
        let ratio = q / g_safe;
        let h = ratio * ratio;
        out[0] = de;
        out[1] = dc;
        out[2] = (cmd - g) / p.tg;
        let rigid = (c::<T>(1.0) - h) / p.tw;
        if self.elastic() {
            let (y1, y2) = (v[4], v[5]);
            out[3] = rigid * 4.0 - y2 * 3.0;
            out[4] = y2;
            out[5] = (q - y1) / self.b();
        } else {
            out[3] = rigid;
        }
        out[k] = pm - (h * (q - p.qnl) * p.at - g * dw * p.dturb);
    }

    fn n_guards(&self) -> usize {
        4
    }

    /// Guards (positive while the mode holds), models.md §0.3 and §11.2:
    /// Free: `VELM − v`, `v + VELM`, `Gmax − c`, `c − Gmin`; RateUp: `v − VELM`, `Gmax − c`;
    /// RateDown: `−VELM − v`, `c − Gmin`; AtMax: `v`; AtMin: `−v`.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let rate = self.pi_rate(v[0], v[1], v[self.pm_index() + 1]);
        out[..4].copy_from_slice(&self.mode.guards(rate, v[1], &self.gate_limits()));
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let from = self.mode;
        // On reaching a position limit c is put exactly on it: the crossing was located to the
        // solver's time tolerance, so this moves c by at most VELM times that tolerance.
        let to = from.cross(k, &mut v[1], &self.gate_limits());
        self.mode = to;
        format!("gate command {} → {}", mode_name(from), mode_name(to))
    }

    fn mode(&self) -> &'static str {
        mode_name(self.mode)
    }

    /// `Te` may change but not across zero: that adds or removes the wave states.
    fn set(&mut self, param: usize, value: f64) -> bool {
        match param {
            TE_PARAM if value >= 0.0 && (value > 0.0) == self.elastic() => {
                self.te = value;
                true
            }
            TE_PARAM => false,
            NREF => {
                self.nref = value;
                true
            }
            _ => self.p.set(param, value),
        }
    }

    fn get(&self, param: usize) -> Option<f64> {
        match param {
            TE_PARAM => Some(self.te),
            NREF => Some(self.nref),
            _ => self.p.get(param),
        }
    }
}

fn mode_name(m: GateMode) -> &'static str {
    match m {
        GateMode::Free => "free",
        GateMode::RateUp => "opening at +VELM",
        GateMode::RateDown => "closing at −VELM",
        GateMode::AtMax => "at Gmax",
        GateMode::AtMin => "at Gmin",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::{Device, testing::jacobian_mismatch};

    /// Seed Table V with Tw 0.89 s, qNL 0.07, r 0.85, Tr 1.1 s.
    pub fn seed() -> HygovParams {
        HygovParams {
            r_perm: 0.05,
            r_temp: 0.85,
            tr: 1.1,
            tf: 0.05,
            tg: 0.2,
            velm: 0.0333,
            gmax: 1.0,
            gmin: 0.07,
            tw: 0.89,
            at: 0.86,
            dturb: 2.0,
            qnl: 0.07,
        }
    }

    #[test]
    fn initialisation_is_a_steady_state() {
        let (gov, init) = Hygov::init(seed(), 0.7).expect("inside limits");
        let [e, cmd, g, q] = init.states;
        assert!((q - (0.7 / 0.86 + 0.07)).abs() < 1e-15);
        // Pm from eq. 8 at the initial point, and every derivative zero.
        let v = [e, cmd, g, q, 0.7, 0.0];
        let mut out = [f64::NAN; 5];
        gov.residual(&v, &mut out);
        for (i, r) in out.iter().enumerate() {
            assert!(r.abs() < 1e-14, "equation {i}: {r}");
        }
    }

    #[test]
    fn initial_gate_outside_limits_is_refused() {
        let err = Hygov::init(seed(), 0.95).expect_err("c0 = 0.95/0.86 + 0.07 > Gmax");
        let HygovInitError::GateOutsideLimits { c0 } = err;
        assert!((c0 - (0.95 / 0.86 + 0.07)).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (gov, _) = Hygov::init(seed(), 0.7).expect("inside limits");
        // An arbitrary point away from equilibrium, with every term active.
        let v = [0.013, 0.91, 0.87, 0.84, 0.71, -0.012];
        for mode in [GateMode::Free, GateMode::RateUp, GateMode::RateDown, GateMode::AtMax, GateMode::AtMin] {
            let d = Device::Hygov(Hygov { mode, ..gov.clone() });
            let err = jacobian_mismatch(&d, &v);
            assert!(err < 1e-7, "{mode:?}: {err}");
        }
    }

    #[test]
    fn rate_is_the_pi_derivative() {
        // v = (e + Tr de/dt)/(r Tr) with de/dt = (u_f − e)/Tf: check one point by hand.
        let (gov, _) = Hygov::init(seed(), 0.7).expect("inside limits");
        let (e, cmd, dw) = (0.01, 0.9, -0.02);
        let uf = gov.nref - dw - 0.05 * cmd;
        let de = (uf - e) / 0.05;
        let want = (e + 1.1 * de) / (0.85 * 1.1);
        let mut out = [0.0; 5];
        gov.residual(&[e, cmd, 0.9, 0.9, 0.0, dw], &mut out);
        assert!((out[1] - want).abs() < 1e-12);
        assert!((out[0] - de).abs() < 1e-12);
    }

    /// The seed's unit on an elastic column of wave travel time `te`, with its own initial values
    /// and `Δω = 0` appended.
    fn elastic(te: f64) -> (Hygov, Vec<f64>) {
        let (mut gov, init) = Hygov::init(seed(), 0.7).expect("inside limits");
        gov.te = te;
        let [e, cmd, g, q] = init.states;
        (gov, vec![e, cmd, g, q, q, 0.0, 0.7, 0.0])
    }

    #[test]
    fn the_elastic_column_starts_at_rest_with_its_jacobian_the_derivative_in_every_mode() {
        let (gov, z) = elastic(0.5);
        assert_eq!(gov.states(), ["e", "c", "g", "q", "y1", "y2"]);
        let mut out = [f64::NAN; 7];
        gov.residual(&z, &mut out);
        assert!(out.iter().all(|r| r.abs() < 1e-14), "{out:?}");
        let v = [0.013, 0.91, 0.87, 0.84, 0.83, -0.02, 0.71, -0.012];
        for mode in [GateMode::Free, GateMode::RateUp, GateMode::RateDown, GateMode::AtMax, GateMode::AtMin] {
            let err = jacobian_mismatch(&Device::Hygov(Hygov { mode, ..gov.clone() }), &v);
            assert!(err < 1e-7, "{mode:?}: {err}");
        }
        // The guards read Δω where the elastic layout keeps it.
        let (mut at, mut shifted) = ([0.0; 4], [0.0; 4]);
        gov.guards(&v, &mut at);
        let rigid = Hygov { te: 0.0, ..gov.clone() };
        rigid.guards(&[v[0], v[1], v[2], v[3], v[6], v[7]], &mut shifted);
        assert_eq!(at, shifted);
    }

    /// The water column alone (the gate held at `g0 = q0`): the matrix of `q, y1, y2` has the
    /// characteristic polynomial of `s·Δq·(4 + b·s²) = −(4/Tw)·Δh·(1 + b·s²)` with
    /// `Δh = (2/g0)·Δq`: `s³ + a·s² + (4/b)·s + a/b`, `a = 8/(g0·Tw)` (reference models.md §1.5).
    #[test]
    fn the_elastic_column_alone_has_the_lumped_tanh_characteristic_polynomial() {
        for te in [0.1, 0.5, 1.0, 2.0] {
            let (gov, z) = elastic(te);
            let mut a = [[0.0; 3]; 3];
            for (j, col) in (3..6).enumerate() {
                let step = 1e-6;
                let (mut up, mut down) = (z.clone(), z.clone());
                up[col] += step;
                down[col] -= step;
                let (mut fu, mut fd) = ([0.0; 7], [0.0; 7]);
                gov.residual(&up, &mut fu);
                gov.residual(&down, &mut fd);
                for (i, row) in a.iter_mut().enumerate() {
                    row[j] = (fu[3 + i] - fd[3 + i]) / (2.0 * step);
                }
            }
            let trace = a[0][0] + a[1][1] + a[2][2];
            let minor = |i: usize, j: usize| a[i][i] * a[j][j] - a[i][j] * a[j][i];
            let det = a[0][0] * minor(1, 2) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
                + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
            let k = 8.0 / (z[2] * gov.p.tw);
            let got = [-trace, minor(0, 1) + minor(0, 2) + minor(1, 2), -det];
            let want = [k, 4.0 / gov.b(), k / gov.b()];
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-6 * w.abs(), "Te {te}: {got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn te_moves_but_not_across_zero_and_nref_follows_it() {
        let (mut gov, _) = elastic(0.5);
        assert!(gov.set(TE_PARAM, 0.8) && gov.get(TE_PARAM) == Some(0.8));
        assert!(!gov.set(TE_PARAM, 0.0) && !gov.set(TE_PARAM, -1.0));
        let (mut rigid, _) = Hygov::init(seed(), 0.7).expect("inside limits");
        assert!(!rigid.set(TE_PARAM, 0.5) && rigid.set(TE_PARAM, 0.0));
        assert!(gov.set(NREF, 0.04) && gov.get(NREF) == Some(0.04) && gov.get(0) == Some(0.05));
    }

    #[test]
    fn guards_switch_to_the_right_modes() {
        let (mut gov, _) = Hygov::init(seed(), 0.7).expect("inside limits");
        let mut v = [0.0, 0.9999, 0.9, 0.9, 0.7, 0.0];
        assert_eq!(gov.cross(0, &mut v), "gate command free → opening at +VELM");
        assert_eq!(gov.mode, GateMode::RateUp);
        gov.cross(1, &mut v);
        assert_eq!(gov.mode, GateMode::AtMax);
        assert_eq!(v[1], 1.0, "c snapped onto Gmax");
        gov.cross(0, &mut v);
        assert_eq!(gov.mode, GateMode::Free);
    }
}
