//! PSS/E REECB1 (WECC REEC_B): the electrical control of a renewable plant without a turbine
//! (docs/models.md, REECB1), in the `electrical` block of its generator. It reads its
//! converter's terminal voltage and powers and the plant controller's references (`Pref`,
//! `Qext`; held at their initial values without a plant controller) and writes the converter's
//! current commands `Ipcmd`, `Iqcmd`.
//!
//! ```text
//! Trv·dVf/dt = vt − Vf                                                         (eq. 1)
//! dip        = Vf < Vdip or Vf > Vup: the integrators and Pord are frozen,      (eq. 2)
//!              Iqinj = clamp(Kqv·db(Vref0 − Vf, dbd1, dbd2), Iql1, Iqh1) (0 outside a dip)
//! Qlim       = clamp(Qext, Qmin, Qmax)                 (PFFLAG 0)              (eq. 3)
//! VFLAG 1:  Vcmd = clamp(Kqp·(Qlim − Qe) + Kqi·xq, Vmin, Vmax), dxq/dt = Qlim − Qe   (eq. 4)
//! VFLAG 0:  Vcmd = clamp(Qext, Vmin, Vmax)
//! QFLAG 1:  Iqv = Kvp·(Vcmd − Vf) + Kvi·xi,  dxi/dt = Vcmd − Vf                 (eq. 5)
//! QFLAG 0:  Iqv = xi,  Tiq·dxi/dt = Qlim/Vf − xi
//! Iqcmd      = clamp(Iqv + Iqinj, −Iqmax, Iqmax)                                (eq. 6)
//! Tpord·dPord/dt = Pref − Pord, rate in [dPmin, dPmax], non-windup [Pmin, Pmax]  (eq. 7)
//! Ipcmd      = clamp(Pord/Vf, 0, Ipmax)                                         (eq. 8)
//! PQFLAG 0 (Q priority): Iqmax = Imax, Ipmax = √(Imax² − Iqcmd²)                (eq. 9)
//! PQFLAG 1 (P priority): Ipmax = Imax, Iqmax = √(Imax² − Ipcmd²)
//! ```
//!
//! A PI's integrator is frozen while its output is clamped (the non-windup PI). Vref0 = 0 is
//! the initial voltage, as in PSS/E. Refused: a remote regulated bus (IREG ≠ 0), the power
//! factor control PFFLAG = 1. Every clamp and the deadband are sides of bands (models/blocks/breakpoints.rs).

use super::blocks::breakpoints::{self, Probe, Side};
use super::nonwindup::Limit;
use super::spec::{self, Build, ElectricalStart, InitError, Kind, Limits, ModelSpec, Started, StartedElectrical, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// REECB1 parameters, PSS/E DYR order (the five ICONs first), on the generator's rating.
    pub struct Reecb1Params {
        ireg: "IREG", Switch, NonNegative, "remote bus whose voltage is regulated (0: the terminal)";
        pfflag: "PFFLAG", Switch, ZeroOrOne, "1: constant power factor, 0: reactive power from Qext";
        vflag: "VFLAG", Switch, ZeroOrOne, "1: reactive power PI, 0: Qext is the voltage command";
        qflag: "QFLAG", Switch, ZeroOrOne, "1: voltage PI, 0: reactive current Qlim/Vf through Tiq";
        pqflag: "PQFLAG", Switch, ZeroOrOne, "current priority: 0 reactive, 1 active";
        vdip: "Vdip", PerUnit, Any, "voltage below which the control is in a dip";
        vup: "Vup", PerUnit, Any, "voltage above which the control is in a dip";
        trv: "Trv", Time, Positive, "terminal voltage filter";
        dbd1: "dbd1", PerUnit, Any, "voltage error deadband, lower side (negative)";
        dbd2: "dbd2", PerUnit, Any, "voltage error deadband, upper side";
        kqv: "Kqv", PerUnit, NonNegative, "reactive current injection gain in a dip";
        iqh1: "Iqh1", PerUnit, Any, "largest reactive current injection";
        iql1: "Iql1", PerUnit, Any, "smallest reactive current injection";
        vref0: "Vref0", PerUnit, NonNegative, "voltage reference of the injection (0: the initial voltage)";
        tp: "Tp", Time, NonNegative, "electrical power filter (power factor control only)";
        qmax: "Qmax", PerUnit, Any, "largest reactive power command";
        qmin: "Qmin", PerUnit, Any, "smallest reactive power command";
        vmax: "Vmax", PerUnit, Any, "largest voltage command";
        vmin: "Vmin", PerUnit, Any, "smallest voltage command";
        kqp: "Kqp", PerUnit, NonNegative, "reactive power PI proportional gain";
        kqi: "Kqi", PerUnit, NonNegative, "reactive power PI integral gain (1/s)";
        kvp: "Kvp", PerUnit, NonNegative, "voltage PI proportional gain";
        kvi: "Kvi", PerUnit, NonNegative, "voltage PI integral gain (1/s)";
        tiq: "Tiq", Time, Positive, "reactive current lag (QFLAG 0)";
        dpmax: "dPmax", Rate, Any, "largest rate of rise of the power order";
        dpmin: "dPmin", Rate, Any, "largest rate of fall of the power order (negative)";
        pmax: "Pmax", PerUnit, Any, "largest power order";
        pmin: "Pmin", PerUnit, Any, "smallest power order";
        imax: "Imax", PerUnit, Positive, "largest converter current";
        tpord: "Tpord", Time, Positive, "power order lag";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "reecb1",
    dyr: &["REECB1"],
    dyr_icons: &[],
    kind: Kind::Electrical,
    params: Reecb1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "Vdip", hi: "Vup", zero_hi_computed: false },
        Limits { lo: "Iql1", hi: "Iqh1", zero_hi_computed: false },
        Limits { lo: "Qmin", hi: "Qmax", zero_hi_computed: false },
        Limits { lo: "Vmin", hi: "Vmax", zero_hi_computed: false },
        Limits { lo: "dPmin", hi: "dPmax", zero_hi_computed: false },
        Limits { lo: "Pmin", hi: "Pmax", zero_hi_computed: false },
    ],
    variables: &["Vf", "xq", "xi", "Pord", "Ipcmd", "Iqcmd"],
    channels: &[("pord", "Pord"), ("ipcmd", "Ipcmd"), ("iqcmd", "Iqcmd")],
    source_reactance: None,
    grid_following: false,
    reference: None,
    doc: "docs/models.md, REECB1",
    build: Build::Electrical(build),
};
const _: () = spec::check(&SPEC);

/// Bands, in guard order (then the two of the power order's non-windup limit).
const DIP: usize = 0;
const QLIM: usize = 1;
const VCMD: usize = 2;
const IQ: usize = 3;
const DB: usize = 4;
const INJ: usize = 5;
const PRATE: usize = 6;
const IP: usize = 7;
const BANDS: usize = 8;
const BAND_NAMES: [&str; BANDS] = [
    "voltage dip: filtered voltage",
    "reactive power command: against Qmin/Qmax",
    "voltage command: against Vmin/Vmax",
    "reactive current command: against Iqmax",
    "voltage error: deadband",
    "reactive current injection: against Iql1/Iqh1",
    "power order: rate",
    "active current command: against Ipmax",
];

/// The REECB1 electrical control.
#[derive(Debug, Clone, PartialEq)]
pub struct Reecb1 {
    /// Parameters.
    pub p: Reecb1Params,
    /// The injection's voltage reference (Vref0, or the initial voltage for 0).
    pub vref0: f64,
    /// The references held without a plant controller: `(Pref, Qext)`; `None` when a plant
    /// controller drives them (inputs 3 and 4).
    pub held: Option<(f64, f64)>,
    /// The sides of the bands.
    pub sides: [Side; BANDS],
    /// The power order's non-windup limit.
    pub pord: Limit,
}

const REMOTE: InitError = InitError::Parameters {
    param: "IREG",
    message: "REECB1 regulates its own terminal voltage only: a remote bus (IREG not 0) is not supported",
    help: "set IREG 0",
};
const POWER_FACTOR: InitError = InitError::Parameters {
    param: "PFFLAG",
    message: "REECB1's constant power factor control (PFFLAG 1) is not supported",
    help: "set PFFLAG 0 (reactive power from the plant controller's Qext)",
};
const NO_KQI: InitError = InitError::Parameters {
    param: "Kqi",
    message: "the reactive power PI (VFLAG 1) needs an integral gain Kqi above 0",
    help: "give Kqi a positive value, or set VFLAG 0",
};
const NO_KVI: InitError = InitError::Parameters {
    param: "Kvi",
    message: "the voltage PI (QFLAG 1) needs an integral gain Kvi above 0",
    help: "give Kvi a positive value, or set QFLAG 0",
};

fn build(values: Values<'_>, at: ElectricalStart) -> Result<StartedElectrical, InitError> {
    let p = spec::params(values, SPEC.name, Reecb1Params::from_slice)?;
    if p.ireg != 0.0 {
        return Err(REMOTE);
    }
    if p.pfflag != 0.0 {
        return Err(POWER_FACTOR);
    }
    if p.vflag == 1.0 && p.qflag == 1.0 && p.kqi == 0.0 {
        return Err(NO_KQI);
    }
    if p.qflag == 1.0 && p.kvi == 0.0 {
        return Err(NO_KVI);
    }
    let vt0 = at.vt0;
    let vref0 = if p.vref0 == 0.0 { vt0 } else { p.vref0 };
    if Side::of(vt0, p.vdip, p.vup) != Side::Inside {
        return Err(InitError::outside("Vdip", "terminal voltage", vt0, p.vdip, p.vup));
    }
    // At rest (eqs. 1–9 with zero derivatives and no dip): Vf = vt, Pord = Ipcmd·Vf.
    let pord0 = spec::in_band(at.ip0 * vt0, p.pmin, p.pmax).ok_or_else(|| InitError::outside("Pmax", "power order", at.ip0 * vt0, p.pmin, p.pmax))?;
    let (ipmax, iqmax) = current_limits(&p, at.ip0, at.iq0);
    if at.ip0 > ipmax * (1.0 + 1e-9) || at.iq0.abs() > iqmax * (1.0 + 1e-9) {
        let reason = format!("the initial currents Ip {:.4}, Iq {:.4} pu exceed Imax = {}", at.ip0, at.iq0, p.imax);
        return Err(InitError::OutsideLimits { param: "Imax", reason });
    }
    // The reactive path: Qlim, Vcmd and the integrators that hold Iqcmd = Iq0.
    let (qlim0, vcmd0, xq0, xi0) = match (p.vflag == 1.0, p.qflag == 1.0) {
        (v, false) => (at.iq0 * vt0, vt0, if v && p.kqi > 0.0 { vt0 / p.kqi } else { 0.0 }, at.iq0),
        (true, true) => (at.qe0, vt0, vt0 / p.kqi, at.iq0 / p.kvi),
        (false, true) => (vt0, vt0, 0.0, at.iq0 / p.kvi),
    };
    let limited = p.vflag == 1.0 || p.qflag == 0.0;
    if limited && Side::of(qlim0, p.qmin, p.qmax) != Side::Inside {
        return Err(InitError::outside("Qmax", "reactive power command", qlim0, p.qmin, p.qmax));
    }
    if p.qflag == 1.0 && Side::of(vcmd0, p.vmin, p.vmax) != Side::Inside {
        return Err(InitError::outside("Vmax", "voltage command", vcmd0, p.vmin, p.vmax));
    }
    let mut m = Reecb1 {
        p,
        vref0,
        held: (!at.plant).then_some((pord0, qlim0)),
        sides: [Side::Inside; BANDS],
        pord: Limit::Free,
    };
    let mut own = vec![vt0];
    if p.vflag == 1.0 {
        own.push(xq0);
    }
    own.extend([xi0, pord0, at.ip0, at.iq0]);
    // The sides the initial point is on.
    let mut v = own.clone();
    v.extend([vt0, at.pe0, at.qe0, pord0, qlim0]);
    let probes = m.probes(&v);
    for (s, (x, lo, hi)) in m.sides.iter_mut().zip(probes) {
        *s = Side::of(x, lo, hi);
    }
    m.sides[DIP] = Side::Inside;
    let note = if at.plant { String::new() } else { "references Pref, Qext held at their initial values".into() };
    Ok(StartedElectrical { started: Started { device: Device::Reecb1(m), own, note }, pref0: pord0, qext0: qlim0 })
}

/// `(Ipmax, Iqmax)` at the commands `ip`, `iq` (eq. 9).
fn current_limits<T: Scalar>(p: &Reecb1Params, ip: T, iq: T) -> (T, T) {
    let root = |x: T| {
        let d = -(x * x) + p.imax * p.imax;
        if d.re() > 0.0 { d.sqrt() } else { c(0.0) }
    };
    if p.pqflag == 1.0 { (c(p.imax), root(ip)) } else { (root(iq), c(p.imax)) }
}

/// What the equations compute from the local vector.
struct Signals<T> {
    qlim: T,
    vcmd: T,
    iq_cmd: T,
    ip_cmd: T,
    free_pord: T,
    ipmax: T,
    iqmax: T,
    x: [T; BANDS],
}

impl Reecb1 {
    fn vflag(&self) -> bool {
        self.p.vflag == 1.0
    }

    fn qflag(&self) -> bool {
        self.p.qflag == 1.0
    }

    /// Local indices: `xq` (VFLAG 1), `xi`, `Pord`, `Ipcmd`, `Iqcmd`, then the inputs.
    fn at(&self) -> [usize; 6] {
        let o = usize::from(self.vflag());
        [1, 1 + o, 2 + o, 3 + o, 4 + o, 5 + o]
    }

    fn in_dip(&self) -> bool {
        self.sides[DIP] != Side::Inside
    }

    fn signals<T: Scalar>(&self, v: &[T]) -> Signals<T> {
        let p = &self.p;
        let s = &self.sides;
        let [xq, xi, pord, ipcmd_v, iqcmd_v, inp] = self.at();
        let vf = v[0];
        let (_vt, _pe, qe) = (v[inp], v[inp + 1], v[inp + 2]);
        let (pref, qext) = match self.held {
            Some((pr, q)) => (c(pr), c(q)),
            None => (v[inp + 3], v[inp + 4]),
        };
        let (ipmax, iqmax) = current_limits(p, v[ipcmd_v], v[iqcmd_v]);
        let qlim = s[QLIM].clamp(qext, c(p.qmin), c(p.qmax));
        // VFLAG 0: Qext is the voltage command itself (not limited by Qmin/Qmax).
        let vcmd_in = if self.vflag() { (qlim - qe) * p.kqp + v[xq] * p.kqi } else { qext };
        let vcmd = s[VCMD].clamp(vcmd_in, c(p.vmin), c(p.vmax));
        let iqv = if self.qflag() { (vcmd - vf) * p.kvp + v[xi] * p.kvi } else { v[xi] };
        let e = -vf + self.vref0;
        let inj_in = s[DB].deadband(e, p.dbd1, p.dbd2) * p.kqv;
        let inj = if self.in_dip() { s[INJ].clamp(inj_in, c(p.iql1), c(p.iqh1)) } else { c(0.0) };
        let iq_in = iqv + inj;
        let iq_cmd = s[IQ].clamp(iq_in, -iqmax, iqmax);
        let free_in = (pref - v[pord]) / p.tpord;
        let free_pord = s[PRATE].clamp(free_in, c(p.dpmin), c(p.dpmax));
        let ip_in = v[pord] / vf;
        let ip_cmd = s[IP].clamp(ip_in, c(0.0), ipmax);
        Signals {
            qlim,
            vcmd,
            iq_cmd,
            ip_cmd,
            free_pord,
            ipmax,
            iqmax,
            x: [vf, qext, vcmd_in, iq_in, e, inj_in, free_in, ip_in],
        }
    }

    fn probes(&self, v: &[f64]) -> [Probe; BANDS] {
        let s = self.signals(v);
        let p = &self.p;
        let lim = [
            (p.vdip, p.vup),
            (p.qmin, p.qmax),
            (p.vmin, p.vmax),
            (-s.iqmax, s.iqmax),
            breakpoints::deadband_points(p.dbd1, p.dbd2),
            (p.iql1, p.iqh1),
            (p.dpmin, p.dpmax),
            (0.0, s.ipmax),
        ];
        std::array::from_fn(|k| (s.x[k], lim[k].0, lim[k].1))
    }
}

impl Model for Reecb1 {
    fn kind(&self) -> &'static str {
        "reecb1"
    }

    fn states(&self) -> &'static [&'static str] {
        if self.vflag() { &["Vf", "xq", "xi", "Pord"] } else { &["Vf", "xi", "Pord"] }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Ipcmd", "Iqcmd"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        if self.held.is_some() { &["vt", "Pe", "Qe"] } else { &["vt", "Pe", "Qe", "Pref", "Qext"] }
    }

    fn equations(&self) -> &'static [&'static str] {
        const V: [&str; 6] = [
            "Trv·dVf/dt = vt − Vf (REECB1 eq. 1)",
            "dxq/dt = Qlim − Qe, frozen when clamped or in a dip (eq. 4)",
            "dxi/dt: voltage PI (QFLAG 1) or Tiq lag of Qlim/Vf (QFLAG 0) (eq. 5)",
            "Tpord·dPord/dt = Pref − Pord, rate and non-windup limits (eq. 7)",
            "0 = Ipcmd − clamp(Pord/Vf, 0, Ipmax) (eq. 8)",
            "0 = Iqcmd − clamp(Iqv + Iqinj, −Iqmax, Iqmax) (eq. 6)",
        ];
        const W: [&str; 5] = [V[0], V[2], V[3], V[4], V[5]];
        if self.vflag() { &V } else { &W }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let s = self.signals(v);
        let [xq, xi, pord, ipcmd, iqcmd, inp] = self.at();
        let (vf, qe) = (v[0], v[inp + 2]);
        let frozen = self.in_dip();
        out[0] = (v[inp] - vf) / p.trv;
        if self.vflag() {
            let free = self.sides[VCMD].inside() && !frozen;
            out[xq] = if free { s.qlim - qe } else { c(0.0) };
        }
        out[xi] = match (self.qflag(), frozen) {
            (_, true) => c(0.0),
            (true, false) => {
                if self.sides[IQ].inside() { s.vcmd - vf } else { c(0.0) }
            }
            (false, false) => (s.qlim / vf - v[xi]) / p.tiq,
        };
        out[pord] = if frozen { c(0.0) } else { self.pord.rate(s.free_pord) };
        out[ipcmd] = v[ipcmd] - s.ip_cmd;
        out[iqcmd] = v[iqcmd] - s.iq_cmd;
    }

    fn n_guards(&self) -> usize {
        2 * BANDS + 2
    }

    fn guards(&self, v: &[f64], out: &mut [f64]) {
        breakpoints::guards(&self.sides, &self.probes(v), out);
        let pord = self.at()[2];
        let free = self.signals(v).free_pord;
        let g = self.pord.guards(v[pord], free, self.p.pmin, self.p.pmax);
        out[2 * BANDS..2 * BANDS + 2].copy_from_slice(&g);
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        if k < 2 * BANDS {
            return breakpoints::cross(&mut self.sides, k, &BAND_NAMES);
        }
        let pord = self.at()[2];
        let from = self.pord;
        self.pord = from.cross(k - 2 * BANDS, &mut v[pord], self.p.pmin, self.p.pmax);
        format!("power order {from:?} → {:?}", self.pord)
    }

    fn mode(&self) -> &'static str {
        if self.in_dip() {
            "voltage dip"
        } else if self.pord != Limit::Free || self.sides[IP] != Side::Inside || self.sides[IQ] != Side::Inside {
            "current or power limited"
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
pub(crate) mod tests {
    use super::*;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    /// The DYR data of the PSS/E RENA benchmark with the flags given.
    pub fn values(vflag: f64, qflag: f64, pqflag: f64) -> Vec<Option<f64>> {
        let flags = [0.0, 0.0, vflag, qflag, pqflag];
        let cons = [
            -99.0, 99.0, 0.02, -0.01, 0.01, 1.0, 1.1, -1.1, 0.0, 0.0, 0.44, -0.44, 1.05, 0.9, 0.0, 0.01, 10.0, 60.0,
            0.02, 99.0, -99.0, 1.2, 0.0, 1.11, 0.02,
        ];
        flags.into_iter().chain(cons).map(Some).collect()
    }

    pub fn start(plant: bool) -> ElectricalStart {
        let vt0 = 1.015;
        ElectricalStart { vt0, pe0: 0.4, qe0: 0.0995, ip0: 0.4 / vt0, iq0: 0.0995 / vt0, plant }
    }

    fn started(values: &[Option<f64>], plant: bool) -> (Reecb1, Vec<f64>, (f64, f64)) {
        let s = build(values, start(plant)).expect("starts");
        let Device::Reecb1(d) = s.started.device else { panic!("a REECB1") };
        (d, s.started.own, (s.pref0, s.qext0))
    }

    fn local(own: &[f64], at: ElectricalStart, refs: (f64, f64)) -> Vec<f64> {
        own.iter().copied().chain([at.vt0, at.pe0, at.qe0, refs.0, refs.1]).collect()
    }

    const FLAGS: [(f64, f64, f64); 5] = [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, 0.0), (0.0, 1.0, 0.0), (1.0, 1.0, 1.0)];

    #[test]
    fn starts_at_rest_with_the_converters_commands() {
        for (vf, qf, pq) in FLAGS {
            for plant in [false, true] {
                let (m, own, refs) = started(&values(vf, qf, pq), plant);
                let v = local(&own, start(plant), refs);
                let r = own_residual(&m, &v);
                assert!(r.iter().all(|x| x.abs() < 1e-13), "VFLAG {vf} QFLAG {qf} PQFLAG {pq}: {r:?}");
                let n = m.states().len();
                assert!((own[n] - 0.4 / 1.015).abs() < 1e-15 && (own[n + 1] - 0.0995 / 1.015).abs() < 1e-15);
                let mut g = vec![0.0; m.n_guards()];
                m.guards(&v, &mut g);
                assert!(g.iter().all(|x| *x >= 0.0), "VFLAG {vf} QFLAG {qf}: {g:?}");
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for (vf, qf, pq) in FLAGS {
            let (m, own, refs) = started(&values(vf, qf, pq), true);
            let mut v = local(&own, start(true), (refs.0 + 0.05, refs.1 - 0.03));
            v[0] = 0.93;
            for k in 0..BANDS {
                for side in [Side::Below, Side::Inside, Side::Above] {
                    for pord in [Limit::Free, Limit::AtMax] {
                        let mut d = m.clone();
                        d.sides[k] = side;
                        d.pord = pord;
                        let err = model_jacobian_mismatch(&d, &v);
                        assert!(err < 1e-7, "flags {vf} {qf} {pq}, band {k} {side:?} {pord:?}: {err}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_dip_freezes_the_order_and_injects_reactive_current() {
        let mut vals = values(0.0, 0.0, 0.0);
        (vals[5], vals[6]) = (Some(0.9), Some(1.1));
        let (mut m, own, refs) = started(&vals, true);
        let mut v = local(&own, start(true), (refs.0 + 0.1, refs.1));
        v[0] = 0.8;
        let mut g = vec![0.0; m.n_guards()];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "below Vdip: {g:?}");
        assert_eq!(m.cross(0, &mut v), "voltage dip: filtered voltage between → below");
        m.guards(&v, &mut g);
        let k = g.iter().position(|x| *x < 0.0).expect("the deadband is left");
        m.cross(k, &mut v);
        let r = own_residual(&m, &v);
        assert_eq!((r[1], r[2]), (0.0, 0.0), "frozen: {r:?}");
        // Iqinj = Kqv·(1.015 − 0.8 − 0.01) = 0.205 on top of the lag's xi.
        assert!((r[4] - (v[4] - (own[1] + 0.205))).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn unsupported_flags_are_refused_by_name() {
        let mut v = values(0.0, 0.0, 0.0);
        v[1] = Some(1.0);
        assert!(matches!(build(&v, start(true)), Err(InitError::Parameters { param: "PFFLAG", .. })));
        let mut v = values(0.0, 0.0, 0.0);
        v[0] = Some(103.0);
        assert!(matches!(build(&v, start(true)), Err(InitError::Parameters { param: "IREG", .. })));
        let mut v = values(0.0, 1.0, 0.0);
        v[22] = Some(0.0);
        assert!(matches!(build(&v, start(true)), Err(InitError::Parameters { param: "Kvi", .. })));
    }
}
