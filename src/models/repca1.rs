//! PSS/E REPCA1 (WECC REPC_A): the plant controller of a renewable plant (docs/models.md,
//! REPCA1), in the `plant` block of its generator. It regulates the plant's reactive power or
//! its voltage and, with FFLAG 1, its active power with a frequency droop, and writes the
//! references `Pref`, `Qext` of the electrical control.
//!
//! ```text
//! y = Qe (REFFLAG 0)  or  vt + Kc·Qe (REFFLAG 1, VCFLAG 0)                      (eq. 1)
//! Tfltr·dyf/dt = y − yf                                                         (eq. 2)
//! e   = clamp(db(ref − yf, dbd1, dbd2), emin, emax),  ref = Qref or Vref        (eq. 3)
//! Qpi = clamp(Kp·e + Ki·xpi, Qmin, Qmax),  dxpi/dt = e (frozen when clamped or vt < Vfrz)
//! Tfv·dxll/dt = Qpi − xll,  Qext = xll + (Tft/Tfv)·(Qpi − xll)                   (eq. 4)
//! FFLAG 1:  Tp·dpf/dt = Pe − pf                                                  (eq. 5)
//!   ferr = db(−Δf, fdbd1, fdbd2);  droop = Ddn·ferr (ferr < 0) or Dup·ferr (ferr > 0)
//!   perr = clamp(Plant_pref + droop − pf, femin, femax)
//!   Ppi  = clamp(Kpg·perr + Kig·xp, Pmin, Pmax),  dxp/dt = perr (frozen when clamped)
//!   Tg·dpext/dt = Ppi − pext,  Pref = pext
//! FFLAG 0:  Pref = Plant_pref (its initial value)
//! ```
//!
//! `Δf` is the frequency deviation (pu) of the plant's bus meter; `Qref`, `Vref` and
//! `Plant_pref` are set from the operating point. Refused: a remote regulated bus (IREG not
//! 0), a monitored branch (BUSFROM, BUSTO not 0), the line-drop compensation VCFLAG 1.
//! Every clamp and deadband is a side of a band (models/blocks/breakpoints.rs).

use super::blocks::breakpoints::{self, Probe, Side};
use super::spec::{self, Build, InitError, Kind, Limits, ModelSpec, PlantStart, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// REPCA1 parameters, PSS/E DYR order (the seven ICONs first), on the generator's rating.
    pub struct Repca1Params {
        ireg: "IREG", Switch, NonNegative, "remote bus whose voltage is regulated (0: the terminal)";
        busfrom: "BUSFROM", Switch, NonNegative, "monitored branch, from bus (0: the plant's own output)";
        busto: "BUSTO", Switch, NonNegative, "monitored branch, to bus";
        ckt: "CKT", Switch, NonNegative, "monitored branch, circuit id";
        vcflag: "VCFLAG", Switch, ZeroOrOne, "0: reactive droop Kc, 1: line-drop compensation Rc, Xc";
        refflag: "REFFLAG", Switch, ZeroOrOne, "0: reactive power control, 1: voltage control";
        fflag: "FFLAG", Switch, ZeroOrOne, "1: active power control with frequency droop";
        tfltr: "Tfltr", Time, Positive, "voltage or reactive power measurement filter";
        kp: "Kp", PerUnit, NonNegative, "reactive PI proportional gain";
        ki: "Ki", PerUnit, NonNegative, "reactive PI integral gain (1/s)";
        tft: "Tft", Time, NonNegative, "lead time constant";
        tfv: "Tfv", Time, Positive, "lag time constant";
        vfrz: "Vfrz", PerUnit, NonNegative, "voltage below which the reactive PI is frozen";
        rc: "Rc", PerUnit, Any, "line-drop compensation resistance (VCFLAG 1)";
        xc: "Xc", PerUnit, Any, "line-drop compensation reactance (VCFLAG 1)";
        kc: "Kc", PerUnit, Any, "reactive current compensation gain (VCFLAG 0)";
        emax: "emax", PerUnit, Any, "largest error";
        emin: "emin", PerUnit, Any, "smallest error";
        dbd1: "dbd1", PerUnit, Any, "error deadband, lower side (negative)";
        dbd2: "dbd2", PerUnit, Any, "error deadband, upper side";
        qmax: "Qmax", PerUnit, Any, "largest reactive power reference";
        qmin: "Qmin", PerUnit, Any, "smallest reactive power reference";
        kpg: "Kpg", PerUnit, NonNegative, "active power PI proportional gain";
        kig: "Kig", PerUnit, NonNegative, "active power PI integral gain (1/s)";
        tp: "Tp", Time, Positive, "active power measurement filter";
        fdbd1: "fdbd1", PerUnit, Any, "frequency error deadband, lower side (pu, negative)";
        fdbd2: "fdbd2", PerUnit, Any, "frequency error deadband, upper side (pu)";
        femax: "femax", PerUnit, Any, "largest power error";
        femin: "femin", PerUnit, Any, "smallest power error";
        pmax: "Pmax", PerUnit, Any, "largest power reference";
        pmin: "Pmin", PerUnit, Any, "smallest power reference";
        tg: "Tg", Time, Positive, "power reference lag";
        ddn: "Ddn", PerUnit, NonNegative, "down-regulation droop gain, above nominal frequency";
        dup: "Dup", PerUnit, NonNegative, "up-regulation droop gain, below nominal frequency";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "repca1",
    dyr: &["REPCA1"],
    dyr_icons: &[],
    kind: Kind::Plant,
    params: Repca1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "emin", hi: "emax", zero_hi_computed: false },
        Limits { lo: "Qmin", hi: "Qmax", zero_hi_computed: false },
        Limits { lo: "femin", hi: "femax", zero_hi_computed: false },
        Limits { lo: "Pmin", hi: "Pmax", zero_hi_computed: false },
    ],
    variables: &["yf", "xpi", "xll", "pf", "xp", "pext", "Pref", "Qext"],
    channels: &[("pref", "Pref"), ("qext", "Qext")],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, REPCA1",
    build: Build::Plant(build),
};
const _: () = spec::check(&SPEC);

/// Bands, in guard order.
const FRZ: usize = 0;
const DB: usize = 1;
const ERR: usize = 2;
const QPI: usize = 3;
const FDB: usize = 4;
const FE: usize = 5;
const PPI: usize = 6;
const BANDS: usize = 7;
const BAND_NAMES: [&str; BANDS] = [
    "reactive PI freeze: voltage against Vfrz",
    "reactive error: deadband",
    "reactive error: against emin/emax",
    "reactive reference: against Qmin/Qmax",
    "frequency error: deadband",
    "power error: against femin/femax",
    "power reference: against Pmin/Pmax",
];

/// The REPCA1 plant controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Repca1 {
    /// Parameters.
    pub p: Repca1Params,
    /// The regulated quantity's reference (Qref or Vref), set at rest.
    pub reference: f64,
    /// Plant_pref, set at rest.
    pub plant_pref: f64,
    /// The sides of the bands.
    pub sides: [Side; BANDS],
}

const REMOTE: InitError = InitError::Parameters {
    param: "IREG",
    message: "REPCA1 regulates its own terminal: a remote bus (IREG not 0) is not supported",
    help: "set IREG 0",
};
const BRANCH: InitError = InitError::Parameters {
    param: "BUSFROM",
    message: "REPCA1 measures the plant's own output: a monitored branch (BUSFROM, BUSTO, CKT not 0) is not supported",
    help: "set BUSFROM, BUSTO and CKT 0",
};
const COMPENSATION: InitError = InitError::Parameters {
    param: "VCFLAG",
    message: "REPCA1's line-drop compensation (VCFLAG 1) is not supported",
    help: "set VCFLAG 0 (reactive droop Kc)",
};
const NO_KI: InitError = InitError::Parameters {
    param: "Ki",
    message: "REPCA1 needs an integral gain Ki above 0 to hold its electrical control's Qext at rest",
    help: "give Ki a positive value",
};
const NO_KIG: InitError = InitError::Parameters {
    param: "Kig",
    message: "REPCA1's active power control (FFLAG 1) needs an integral gain Kig above 0",
    help: "give Kig a positive value, or set FFLAG 0",
};

fn build(values: Values<'_>, at: PlantStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, Repca1Params::from_slice)?;
    if p.ireg != 0.0 {
        return Err(REMOTE);
    }
    if p.busfrom != 0.0 || p.busto != 0.0 || p.ckt != 0.0 {
        return Err(BRANCH);
    }
    if p.vcflag != 0.0 {
        return Err(COMPENSATION);
    }
    if p.ki == 0.0 && at.qext0 != 0.0 {
        return Err(NO_KI);
    }
    if p.fflag == 1.0 && p.kig == 0.0 && at.pref0 != 0.0 {
        return Err(NO_KIG);
    }
    let outside = |param: &'static str, what: &str, x: f64, lo: f64, hi: f64| InitError::OutsideLimits {
        param,
        reason: format!("the electrical control needs {what} {x:.4} pu at rest, outside [{lo}, {hi}]"),
    };
    if Side::of(at.qext0, p.qmin, p.qmax) != Side::Inside {
        return Err(outside("Qmax", "Qext", at.qext0, p.qmin, p.qmax));
    }
    let fflag = p.fflag == 1.0;
    if fflag && Side::of(at.pref0, p.pmin, p.pmax) != Side::Inside {
        return Err(outside("Pmax", "Pref", at.pref0, p.pmin, p.pmax));
    }
    // At rest (eqs. 1–5 with zero derivatives): yf = y, e = 0, Qpi = Qext = xll, perr = 0.
    let y0 = if p.refflag == 1.0 { at.vt0 + p.kc * at.qe0 } else { at.qe0 };
    let xpi = if p.ki > 0.0 { at.qext0 / p.ki } else { 0.0 };
    let mut own = vec![y0, xpi, at.qext0];
    if fflag {
        let xp = if p.kig > 0.0 { at.pref0 / p.kig } else { 0.0 };
        own.extend([at.pe0, xp, at.pref0]);
    }
    own.extend([at.pref0, at.qext0]);
    let plant_pref = if fflag { at.pe0 } else { at.pref0 };
    let mut m = Repca1 { p, reference: y0, plant_pref, sides: [Side::Inside; BANDS] };
    let mut v = own.clone();
    v.extend([at.vt0, at.pe0, at.qe0, 0.0]);
    let probes = m.probes(&v);
    for (s, (x, lo, hi)) in m.sides.iter_mut().zip(probes) {
        *s = Side::of(x, lo, hi);
    }
    Ok(Started::new(Device::Repca1(m), own))
}

/// What the equations compute from the local vector.
struct Signals<T> {
    y: T,
    e: T,
    qpi: T,
    perr: T,
    ppi: T,
    x: [T; BANDS],
}

impl Repca1 {
    fn fflag(&self) -> bool {
        self.p.fflag == 1.0
    }

    /// Local indices of `Pref`, `Qext` and the first input.
    fn at(&self) -> [usize; 3] {
        let n = if self.fflag() { 6 } else { 3 };
        [n, n + 1, n + 2]
    }

    fn signals<T: Scalar>(&self, v: &[T]) -> Signals<T> {
        let p = &self.p;
        let s = &self.sides;
        let [_, _, inp] = self.at();
        let (vt, qe) = (v[inp], v[inp + 2]);
        let y = if p.refflag == 1.0 { vt + qe * p.kc } else { qe };
        let err = -v[0] + self.reference;
        let db = s[DB].deadband(err, p.dbd1, p.dbd2);
        let e = s[ERR].clamp(db, c(p.emin), c(p.emax));
        let pi = e * p.kp + v[1] * p.ki;
        let qpi = s[QPI].clamp(pi, c(p.qmin), c(p.qmax));
        let (mut ferr, mut perr_in, mut pi_p) = (c(0.0), c(0.0), c(0.0));
        let (mut perr, mut ppi) = (c(0.0), c(0.0));
        if self.fflag() {
            ferr = -v[inp + 3];
            let fdb = s[FDB].deadband(ferr, p.fdbd1, p.fdbd2);
            // Between the points the deadband is 0 (or, of zero width, `ferr − fdbd1` with
            // one gain: see `probes`).
            let droop = match s[FDB] {
                Side::Below | Side::Inside => fdb * p.ddn,
                Side::Above => fdb * p.dup,
            };
            perr_in = droop - v[3] + self.plant_pref;
            perr = s[FE].clamp(perr_in, c(p.femin), c(p.femax));
            pi_p = perr * p.kpg + v[4] * p.kig;
            ppi = s[PPI].clamp(pi_p, c(p.pmin), c(p.pmax));
        }
        Signals { y, e, qpi, perr, ppi, x: [vt, err, db, pi, ferr, perr_in, pi_p] }
    }

    fn probes(&self, v: &[f64]) -> [Probe; BANDS] {
        let s = self.signals(v);
        let p = &self.p;
        let (ninf, inf) = (f64::NEG_INFINITY, f64::INFINITY);
        let f = self.fflag();
        let lim = [
            (p.vfrz, inf),
            breakpoints::deadband_points(p.dbd1, p.dbd2),
            (p.emin, p.emax),
            (p.qmin, p.qmax),
            // A zero-width deadband keeps its corner when the two droops differ.
            match (f, p.ddn == p.dup) {
                (false, _) => (ninf, inf),
                (true, true) => breakpoints::deadband_points(p.fdbd1, p.fdbd2),
                (true, false) => (p.fdbd1, p.fdbd2),
            },
            if f { (p.femin, p.femax) } else { (ninf, inf) },
            if f { (p.pmin, p.pmax) } else { (ninf, inf) },
        ];
        std::array::from_fn(|k| (s.x[k], lim[k].0, lim[k].1))
    }
}

impl Model for Repca1 {
    fn kind(&self) -> &'static str {
        "repca1"
    }

    fn states(&self) -> &'static [&'static str] {
        if self.fflag() { &["yf", "xpi", "xll", "pf", "xp", "pext"] } else { &["yf", "xpi", "xll"] }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Pref", "Qext"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        if self.fflag() { &["vt", "Pe", "Qe", "df"] } else { &["vt", "Pe", "Qe"] }
    }

    fn equations(&self) -> &'static [&'static str] {
        const F: [&str; 8] = [
            "Tfltr·dyf/dt = y − yf (REPCA1 eq. 1–2)",
            "dxpi/dt = e, frozen when clamped or below Vfrz (eq. 3)",
            "Tfv·dxll/dt = Qpi − xll (eq. 4)",
            "Tp·dpf/dt = Pe − pf (eq. 5)",
            "dxp/dt = perr, frozen when clamped (eq. 5)",
            "Tg·dpext/dt = Ppi − pext (eq. 5)",
            "0 = Pref − pext, or its initial value with FFLAG 0",
            "0 = Qext − (xll + (Tft/Tfv)·(Qpi − xll)) (eq. 4)",
        ];
        const N: [&str; 5] = [F[0], F[1], F[2], F[6], F[7]];
        if self.fflag() { &F } else { &N }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let s = self.signals(v);
        let [pref, qext, inp] = self.at();
        out[0] = (s.y - v[0]) / p.tfltr;
        let free = self.sides[QPI].inside() && self.sides[FRZ] != Side::Below;
        out[1] = if free { s.e } else { c(0.0) };
        out[2] = (s.qpi - v[2]) / p.tfv;
        if self.fflag() {
            out[3] = (v[inp + 1] - v[3]) / p.tp;
            out[4] = if self.sides[PPI].inside() { s.perr } else { c(0.0) };
            out[5] = (s.ppi - v[5]) / p.tg;
            out[pref] = v[pref] - v[5];
        } else {
            out[pref] = v[pref] - self.plant_pref;
        }
        out[qext] = v[qext] - (v[2] + (s.qpi - v[2]) * (p.tft / p.tfv));
    }

    fn n_guards(&self) -> usize {
        2 * BANDS
    }

    fn guards(&self, v: &[f64], out: &mut [f64]) {
        breakpoints::guards(&self.sides, &self.probes(v), out);
    }

    fn cross(&mut self, k: usize, _v: &mut [f64]) -> String {
        breakpoints::cross(&mut self.sides, k, &BAND_NAMES)
    }

    fn mode(&self) -> &'static str {
        let s = &self.sides;
        if s[FDB] != Side::Inside {
            "frequency response"
        } else if s[QPI] != Side::Inside || s[PPI] != Side::Inside {
            "reference limited"
        } else {
            "normal"
        }
    }

    fn set(&mut self, i: usize, value: f64) -> bool {
        self.p.set(i, value)
    }

    fn get(&self, i: usize) -> Option<f64> {
        self.p.get(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    /// The DYR data of the PSS/E RENA benchmark (default flags), REFFLAG and FFLAG given.
    fn values(refflag: f64, fflag: f64) -> Vec<Option<f64>> {
        let flags = [0.0, 0.0, 0.0, 0.0, 0.0, refflag, fflag];
        let cons = [
            0.02, 18.0, 5.0, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.1, -0.1, -0.01, 0.01, 0.43, -0.43, 1.0, 0.05, 0.25, -0.01,
            0.01, 99.0, -99.0, 1.2, 0.0, 0.1, 20.0, 10.0,
        ];
        flags.into_iter().chain(cons).map(Some).collect()
    }

    fn start() -> PlantStart {
        PlantStart { vt0: 1.015, pe0: 0.4, qe0: 0.0995, pref0: 0.4, qext0: 0.0995 }
    }

    fn started(refflag: f64, fflag: f64) -> (Repca1, Vec<f64>) {
        let s = build(&values(refflag, fflag), start()).expect("starts");
        let Device::Repca1(d) = s.device else { panic!("a REPCA1") };
        (d, s.own)
    }

    fn local(own: &[f64], df: f64) -> Vec<f64> {
        let at = start();
        own.iter().copied().chain([at.vt0, at.pe0, at.qe0, df]).collect()
    }

    #[test]
    fn starts_at_rest_with_the_references_its_control_needs() {
        for (refflag, fflag) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let (m, own) = started(refflag, fflag);
            let v = local(&own, 0.0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| x.abs() < 1e-14), "REFFLAG {refflag} FFLAG {fflag}: {r:?}");
            let [pref, qext, _] = m.at();
            assert_eq!((v[pref], v[qext]), (0.4, 0.0995));
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for (refflag, fflag) in [(0.0, 0.0), (1.0, 1.0)] {
            let (m, own) = started(refflag, fflag);
            let mut v = local(&own, -0.02);
            v[0] += 0.03;
            for k in 0..BANDS {
                for side in [Side::Below, Side::Inside, Side::Above] {
                    let mut d = m.clone();
                    d.sides[k] = side;
                    let err = model_jacobian_mismatch(&d, &v);
                    assert!(err < 1e-7, "REFFLAG {refflag} FFLAG {fflag}, band {k} {side:?}: {err}");
                }
            }
        }
    }

    #[test]
    fn the_droop_raises_the_power_below_nominal_frequency() {
        let (mut m, own) = started(0.0, 1.0);
        // Δf = −0.02 pu: ferr = 0.02, past the deadband 0.01 by 0.01, times Dup 10.
        let mut v = local(&own, -0.02);
        let mut g = [0.0; 2 * BANDS];
        m.guards(&v, &mut g);
        assert!(g[2 * FDB + 1] < 0.0, "{g:?}");
        assert_eq!(m.cross(2 * FDB + 1, &mut v), "frequency error: deadband between → above");
        let r = own_residual(&m, &v);
        assert!((r[4] - 0.1).abs() < 1e-12, "perr = 0.1: {r:?}");
    }

    #[test]
    fn unsupported_flags_are_refused_by_name() {
        for (k, name) in [(0, "IREG"), (1, "BUSFROM"), (4, "VCFLAG")] {
            let mut v = values(0.0, 0.0);
            v[k] = Some(1.0);
            let e = build(&v, start()).expect_err("refused");
            assert!(matches!(e, InitError::Parameters { param, .. } if param == name), "{e:?}");
        }
    }
}
