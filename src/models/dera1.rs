//! WECC DER_A (PSS/E DERA1): the aggregate distributed energy resource model (docs/models.md,
//! DERA1), in the machine slot of its generator: measurement lags, a reactive current from a
//! constant power factor or reactive power and a voltage-dependent injection, an active power
//! order with an optional frequency droop and PI (FREQFLAG 1), current limits with P or Q
//! priority and the converter's current lags.
//!
//! ```text
//! Trv·dVm/dt = |V| − Vm,  Tp·dPm/dt = Pe − Pm,  Trf·dFm/dt = 1 + Δf − Fm            (eq. 1)
//! Vd    = max(Vm, 0.01)                                                           (eq. 2)
//! Tiq·dQv/dt = Qcmd/Vd − Qv,   Qcmd = tan(pfa)·Pm (PFFLAG 1), Qref (PFFLAG 0)         (eq. 3)
//! Iqinj = clamp(Kqv·db(Vref0 − Vm, dbd1, dbd2), Iql1, Iqh1)                          (eq. 4)
//! Iqcmd = clamp(Qv + Iqinj, −Iqmax, Iqmax)                                          (eq. 5)
//! FREQFLAG 1: ef = db(1 − Fm, fdbd1, fdbd2),  D = Ddn·ef (ef < 0), Dup·ef (ef > 0)      (eq. 6)
//!             e = clamp(Pref + D − Pm, femin, femax)
//!             y = clamp(Kpg·e + xi, Pmin, Pmax),  dxi/dt = Kig·e, frozen while clamped  (eq. 7)
//! FREQFLAG 0: y = Pref
//! Tpord·dPord/dt = y − Pord, rate in [dPmin, dPmax], non-windup [Pmin, Pmax]           (eq. 8)
//! Ipcmd = clamp(Pord/Vd, Ipmin, Ipmax)                                              (eq. 9)
//! PQFLAG 0 (Q priority): Iqmax = Imax, Ipmax = √(Imax² − Iqcmd²)                    (eq. 10)
//! PQFLAG 1 (P priority): Ipmax = Imax, Iqmax = √(Imax² − Ipcmd²)
//! Ipmin = 0 (GENFLAG 1, a generator), −Ipmax (GENFLAG 0, storage)
//! Tg·dIp/dt = Ipcmd − Ip, rate ≤ rrpwr (storage: |rate| ≤ rrpwr)                     (eq. 11)
//! Tg·dIq/dt = Iqcmd − Iq                                                            (eq. 12)
//! I = (Ip − j·Iq)·V/|V|,   so  P + jQ = |V|·(Ip + j·Iq)                               (eq. 13)
//! ```
//!
//! `Δf` is the frequency deviation of the bus meter (pu). Left out: the voltage and frequency
//! trips and their partial recovery (Vrfrac, the multiplier held at 1): VTRIPFLAG or FTRIPFLAG 1
//! is refused, so their points, times, Vrfrac, Tv and Vpr are read but unused. Every clamp,
//! deadband and rate limit is a side of a band (models/blocks/breakpoints.rs), the power order's
//! limit a non-windup mode (models/nonwindup.rs). Own variables: states `Vm`, `Pm`, `Fm`,
//! `Qv`, `xi` (FREQFLAG 1), `Pord`, `Ip`, `Iq`; algebraics `Ipcmd`, `Iqcmd`, `dw` (0: no
//! rotor), `Pe`, `vt`, `Qe`; inputs `Vr`, `Vi`, `Pm` (unused), `df`.

use super::blocks::breakpoints::{self, Probe, Side};
use super::nonwindup::Limit;
use super::spec::{self, Build, InitError, Kind, Limits, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar, c, magnitude};

crate::params! {
    /// DER_A parameters, PSS/E DERA1 DYR order (the six ICONs first), on the generator's rating.
    pub struct Dera1Params {
        pfflag: "PFFLAG", Switch, ZeroOrOne, "1: constant power factor, 0: constant reactive power";
        freqflag: "FREQFLAG", Switch, ZeroOrOne, "1: frequency droop and active power PI, 0: power order from Pref";
        pqflag: "PQFLAG", Switch, ZeroOrOne, "current priority: 0 reactive, 1 active";
        genflag: "GENFLAG", Switch, ZeroOrOne, "1: generator (Ip ≥ 0), 0: storage";
        vtripflag: "VTRIPFLAG", Switch, ZeroOrOne, "voltage trip (only 0 is supported)";
        ftripflag: "FTRIPFLAG", Switch, ZeroOrOne, "frequency trip (only 0 is supported)";
        trv: "Trv", Time, Positive, "voltage measurement lag";
        trf: "Trf", Time, Positive, "frequency measurement lag";
        dbd1: "dbd1", PerUnit, Any, "voltage error deadband, lower side (negative)";
        dbd2: "dbd2", PerUnit, Any, "voltage error deadband, upper side";
        kqv: "Kqv", PerUnit, NonNegative, "reactive current per pu voltage error";
        vref0: "Vref0", PerUnit, NonNegative, "voltage reference of the injection (0: the initial voltage)";
        tp: "Tp", Time, Positive, "active power measurement lag";
        tiq: "Tiq", Time, Positive, "reactive current command lag";
        ddn: "Ddn", PerUnit, NonNegative, "down-regulation droop gain, above nominal frequency";
        dup: "Dup", PerUnit, NonNegative, "up-regulation droop gain, below nominal frequency";
        fdbd1: "fdbd1", PerUnit, Any, "frequency error deadband, lower side (pu, negative)";
        fdbd2: "fdbd2", PerUnit, Any, "frequency error deadband, upper side (pu)";
        femax: "femax", PerUnit, Any, "largest power error of the PI";
        femin: "femin", PerUnit, Any, "smallest power error of the PI";
        pmax: "Pmax", PerUnit, Any, "largest power order";
        pmin: "Pmin", PerUnit, Any, "smallest power order";
        dpmax: "dPmax", Rate, Any, "largest rate of rise of the power order";
        dpmin: "dPmin", Rate, Any, "largest rate of fall of the power order (negative)";
        tpord: "Tpord", Time, Positive, "power order lag";
        kpg: "Kpg", PerUnit, NonNegative, "active power PI proportional gain";
        kig: "Kig", PerUnit, NonNegative, "active power PI integral gain (1/s)";
        imax: "Imax", PerUnit, Positive, "largest converter current";
        vl0: "vl0", PerUnit, Any, "voltage trip: first low-voltage point (unused)";
        vl1: "vl1", PerUnit, Any, "voltage trip: second low-voltage point (unused)";
        vh0: "vh0", PerUnit, Any, "voltage trip: first high-voltage point (unused)";
        vh1: "vh1", PerUnit, Any, "voltage trip: second high-voltage point (unused)";
        tvl0: "tvl0", Time, NonNegative, "voltage trip: time at vl0 (unused)";
        tvl1: "tvl1", Time, NonNegative, "voltage trip: time at vl1 (unused)";
        tvh0: "tvh0", Time, NonNegative, "voltage trip: time at vh0 (unused)";
        tvh1: "tvh1", Time, NonNegative, "voltage trip: time at vh1 (unused)";
        vrfrac: "Vrfrac", PerUnit, Any, "fraction that recovers after a voltage trip (unused)";
        fl: "fl", PerUnit, Any, "frequency trip: low point (unused)";
        fh: "fh", PerUnit, Any, "frequency trip: high point (unused)";
        tfl: "tfl", Time, NonNegative, "frequency trip: time at fl (unused)";
        tfh: "tfh", Time, NonNegative, "frequency trip: time at fh (unused)";
        tg: "Tg", Time, Positive, "converter current lag";
        rrpwr: "rrpwr", Rate, Positive, "largest rate of rise of the active current";
        tv: "Tv", Time, Positive, "trip multiplier lag (unused)";
        vpr: "Vpr", PerUnit, Any, "voltage below which the frequency trip is off (unused)";
        iqh1: "Iqh1", PerUnit, Any, "largest voltage-dependent reactive current";
        iql1: "Iql1", PerUnit, Any, "smallest voltage-dependent reactive current";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "dera1",
    dyr: &["DERA1"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: Dera1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "Iql1", hi: "Iqh1", zero_hi_computed: false },
        Limits { lo: "femin", hi: "femax", zero_hi_computed: false },
        Limits { lo: "Pmin", hi: "Pmax", zero_hi_computed: false },
        Limits { lo: "dPmin", hi: "dPmax", zero_hi_computed: false },
    ],
    variables: &["Vmeas", "Pmeas", "Fmeas", "Qv", "xi", "Pord", "Ip", "Iq", "Ipcmd", "Iqcmd", "dw", "Pe", "vt", "Qe"],
    channels: &[("pord", "Pord"), ("ip", "Ip"), ("iq", "Iq"), ("qe", "Qe")],
    source_reactance: None,
    grid_following: true,
    reference: None,
    doc: "docs/models.md, DERA1",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

/// Index of `connected` for [`Model::set`] (1 in service, 0 tripped).
pub const CONNECTED: usize = Dera1Params::COUNT;

/// Bands, in guard order (then the two of the power order's non-windup limit).
const VFLOOR: usize = 0;
const VDB: usize = 1;
const INJ: usize = 2;
const IQ: usize = 3;
const IP: usize = 4;
const PRATE: usize = 5;
const IPRATE: usize = 6;
const FDB: usize = 7;
const FE: usize = 8;
const PI: usize = 9;
const BANDS: usize = 10;
const BAND_NAMES: [&str; BANDS] = [
    "measured voltage: against its 0.01 pu floor",
    "voltage error: deadband",
    "voltage-dependent reactive current: against Iql1/Iqh1",
    "reactive current command: against Iqmax",
    "active current command: against Ipmin/Ipmax",
    "power order: rate",
    "active current: rate",
    "frequency error: deadband",
    "power error: against femin/femax",
    "power PI output: against Pmin/Pmax",
];

/// The smallest voltage the commands divide by (eq. 2).
const VFLOOR_PU: f64 = 0.01;

/// A DER_A instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Dera1 {
    /// Parameters.
    pub p: Dera1Params,
    /// The injection's voltage reference (Vref0, or the initial voltage for 0).
    pub vref: f64,
    /// The active power reference, pu of the rating.
    pub pref: f64,
    /// The reactive power reference (PFFLAG 0), pu of the rating.
    pub qref: f64,
    /// `tan(pfa)`, the ratio Q/P held by the power factor control (PFFLAG 1).
    pub tan_pfa: f64,
    /// Rating over the system base (the injection is on the system base).
    pub base_ratio: f64,
    /// In service.
    pub connected: bool,
    /// The sides of the bands.
    pub sides: [Side; BANDS],
    /// The power order's non-windup limit.
    pub pord: Limit,
}

const TRIPS: InitError = InitError::Parameters {
    param: "VTRIPFLAG",
    message: "DER_A's voltage and frequency trips (VTRIPFLAG, FTRIPFLAG 1) and their partial recovery (Vrfrac) are not modelled",
    help: "set VTRIPFLAG 0 and FTRIPFLAG 0, and model the protection with a relay if it matters",
};
const FREQUENCY_TRIP: InitError = InitError::Parameters {
    param: "FTRIPFLAG",
    message: "DER_A's voltage and frequency trips (VTRIPFLAG, FTRIPFLAG 1) and their partial recovery (Vrfrac) are not modelled",
    help: "set VTRIPFLAG 0 and FTRIPFLAG 0, and model the protection with a relay if it matters",
};
const CONTROLLED: InitError = InitError::Parameters {
    param: "PFFLAG",
    message: "DER_A holds its own electrical control: it takes no electrical block",
    help: "remove the generator's electrical block",
};
const NO_POWER_FACTOR: InitError = InitError::Parameters {
    param: "PFFLAG",
    message: "a constant power factor (PFFLAG 1) needs an active power at the operating point",
    help: "set PFFLAG 0 (constant reactive power) for a unit dispatched at 0 MW",
};

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, Dera1Params::from_slice)?;
    let (m, own) = Dera1::init(p, at)?;
    let started = Started { device: Device::Dera1(m), own, note: String::new() };
    Ok(StartedMachine { started, pm0: at.s0.re, efd0: None, inertia: 0.0, connected: CONNECTED })
}

/// `(Ipmax, Iqmax)` at the commands `ip`, `iq` (eq. 10).
fn current_limits<T: Scalar>(p: &Dera1Params, ip: T, iq: T) -> (T, T) {
    let root = |x: T| {
        let d = -(x * x) + p.imax * p.imax;
        if d.re() > 0.0 { d.sqrt() } else { c(0.0) }
    };
    if p.pqflag == 1.0 { (c(p.imax), root(ip)) } else { (root(iq), c(p.imax)) }
}

/// What the equations compute from the local vector.
struct Signals<T> {
    vd: T,
    iq_cmd: T,
    ip_cmd: T,
    /// The PI's power error `e` (0 for FREQFLAG 0).
    e: T,
    free_pord: T,
    free_ip: T,
    ipmax: T,
    iqmax: T,
    x: [T; BANDS],
}

impl Dera1 {
    /// Initialises at rest at the power flow's point: `Vm = |V0|`, `Pm = P0`, `Fm = 1`,
    /// `Ip = P0/|V0|`, `Iq = Q0/|V0|`, `Qv = Iq − Iqinj`, `Pord = P0`, `Pref = P0` (the droop
    /// is zero inside its deadband at nominal frequency), `xi = P0`; the reactive reference
    /// holds `Qv` (`Qref = Qv·Vm`, or `tan(pfa) = Qv·Vm/P0`). Refuses the trips, an electrical
    /// block, and currents or orders beyond their limits.
    pub fn init(p: Dera1Params, at: MachineStart) -> Result<(Dera1, Vec<f64>), InitError> {
        if p.vtripflag != 0.0 {
            return Err(TRIPS);
        }
        if p.ftripflag != 0.0 {
            return Err(FREQUENCY_TRIP);
        }
        if at.controlled {
            return Err(CONTROLLED);
        }
        let vt0 = at.v0.norm();
        let (p0, q0) = (at.s0.re, at.s0.im);
        let vd = vt0.max(VFLOOR_PU);
        let pord0 = spec::in_band(p0, p.pmin, p.pmax).ok_or_else(|| InitError::outside("Pmax", "power order", p0, p.pmin, p.pmax))?;
        let (ip0, iq0) = (pord0 / vd, q0 / vt0);
        let (ipmax, iqmax) = current_limits(&p, ip0, iq0);
        let ipmin = if p.genflag == 1.0 { 0.0 } else { -ipmax };
        let ip0 = spec::in_band(ip0, ipmin, ipmax).ok_or_else(|| InitError::outside("Imax", "active current", ip0, ipmin, ipmax))?;
        let iq0 = spec::in_band(iq0, -iqmax, iqmax).ok_or_else(|| InitError::outside("Imax", "reactive current", iq0, -iqmax, iqmax))?;
        let vref = if p.vref0 == 0.0 { vt0 } else { p.vref0 };
        let sides = [Side::Inside; BANDS];
        let mut m =
            Dera1 { p, vref, pref: pord0, qref: 0.0, tan_pfa: 0.0, base_ratio: at.base_ratio, connected: true, sides, pord: Limit::Free };
        // The voltage-dependent injection at the initial voltage (0 unless Vref0 is set).
        m.sides[VDB] = Side::of(vref - vt0, p.dbd1, p.dbd2);
        let inj_in = m.sides[VDB].deadband(vref - vt0, p.dbd1, p.dbd2) * p.kqv;
        m.sides[INJ] = Side::of(inj_in, p.iql1, p.iqh1);
        let inj = m.sides[INJ].clamp(inj_in, p.iql1, p.iqh1);
        let qv0 = iq0 - inj;
        if p.pfflag == 1.0 {
            if pord0.abs() < 1e-9 {
                if (qv0 * vd).abs() > 1e-9 {
                    return Err(NO_POWER_FACTOR);
                }
            } else {
                m.tan_pfa = qv0 * vd / pord0;
            }
        } else {
            m.qref = qv0 * vd;
        }
        let xi0 = if m.freq() { pord0 } else { 0.0 };
        let mut own = vec![vt0, p0, 1.0, qv0];
        if m.freq() {
            own.push(xi0);
        }
        own.extend([pord0, ip0, iq0, ip0, iq0, 0.0, vt0 * ip0, vt0, vt0 * iq0]);
        // The sides the initial point is on.
        let mut v = own.clone();
        v.extend([at.v0.re, at.v0.im, p0, 0.0]);
        let probes = m.probes(&v);
        for (s, (x, lo, hi)) in m.sides.iter_mut().zip(probes) {
            *s = Side::of(x, lo, hi);
        }
        if m.freq() && m.sides[PI] != Side::Inside {
            return Err(InitError::outside("Pmax", "power PI output", pord0, p.pmin, p.pmax));
        }
        Ok((m, own))
    }

    fn freq(&self) -> bool {
        self.p.freqflag == 1.0
    }

    /// Local indices: `xi` (FREQFLAG 1, else `Pord`'s), `Pord`, `Ip`, `Iq`, `Ipcmd`, `Iqcmd`,
    /// `dw`, then the inputs `Vr`.
    fn at(&self) -> [usize; 8] {
        let o = usize::from(self.freq());
        [4, 4 + o, 5 + o, 6 + o, 7 + o, 8 + o, 9 + o, 13 + o]
    }

    fn signals<T: Scalar>(&self, v: &[T]) -> Signals<T> {
        let p = &self.p;
        let s = &self.sides;
        let [xi, pord, ip, _iq, ipcmd_v, iqcmd_v, ..] = self.at();
        let (vm, pm, fm, qv) = (v[0], v[1], v[2], v[3]);
                let vd = s[VFLOOR].clamp(vm, c(VFLOOR_PU), c(f64::INFINITY));
        let (ipmax, iqmax) = current_limits(p, v[ipcmd_v], v[iqcmd_v]);
        let ipmin = if p.genflag == 1.0 { c(0.0) } else { -ipmax };
        // Reactive current (eqs. 4–5).
        let ev = -vm + self.vref;
        let inj_in = s[VDB].deadband(ev, p.dbd1, p.dbd2) * p.kqv;
        let inj = s[INJ].clamp(inj_in, c(p.iql1), c(p.iqh1));
        let iq_in = qv + inj;
        let iq_cmd = s[IQ].clamp(iq_in, -iqmax, iqmax);
        // Active power (eqs. 6–8).
        let ef_in = -fm + 1.0;
        let (e_in, y_in, y, e) = if self.freq() {
            let ef = s[FDB].deadband(ef_in, p.fdbd1, p.fdbd2);
            let droop = match s[FDB] {
                Side::Below => ef * p.ddn,
                Side::Above => ef * p.dup,
                Side::Inside => c(0.0),
            };
            let e_in = droop + self.pref - pm;
            let e = s[FE].clamp(e_in, c(p.femin), c(p.femax));
            let y_in = e * p.kpg + v[xi];
            (e_in, y_in, s[PI].clamp(y_in, c(p.pmin), c(p.pmax)), e)
        } else {
            (c(0.0), c(self.pref), c(self.pref), c(0.0))
        };
        let free_in = (y - v[pord]) / p.tpord;
        let free_pord = s[PRATE].clamp(free_in, c(p.dpmin), c(p.dpmax));
        let ip_in = v[pord] / vd;
        let ip_cmd = s[IP].clamp(ip_in, ipmin, ipmax);
        let free_ip_in = (v[ipcmd_v] - v[ip]) / p.tg;
        let lo = if p.genflag == 1.0 { f64::NEG_INFINITY } else { -p.rrpwr };
        let free_ip = s[IPRATE].clamp(free_ip_in, c(lo), c(p.rrpwr));
        Signals {
            vd,
            iq_cmd,
            ip_cmd,
            e,
            free_pord,
            free_ip,
            ipmax,
            iqmax,
            x: [vm, ev, inj_in, iq_in, ip_in, free_in, free_ip_in, ef_in, e_in, y_in],
        }
    }

    fn probes(&self, v: &[f64]) -> [Probe; BANDS] {
        let s = self.signals(v);
        let p = &self.p;
        let (ninf, inf) = (f64::NEG_INFINITY, f64::INFINITY);
        let ipmin = if p.genflag == 1.0 { 0.0 } else { -s.ipmax };
        let f = self.freq();
        let lim = [
            (VFLOOR_PU, inf),
            breakpoints::deadband_points(p.dbd1, p.dbd2),
            (p.iql1, p.iqh1),
            (-s.iqmax, s.iqmax),
            (ipmin, s.ipmax),
            (p.dpmin, p.dpmax),
            (if p.genflag == 1.0 { ninf } else { -p.rrpwr }, p.rrpwr),
            if f { breakpoints::deadband_points(p.fdbd1, p.fdbd2) } else { (ninf, inf) },
            if f { (p.femin, p.femax) } else { (ninf, inf) },
            if f { (p.pmin, p.pmax) } else { (ninf, inf) },
        ];
        std::array::from_fn(|k| (s.x[k], lim[k].0, lim[k].1))
    }
}

impl Model for Dera1 {
    fn kind(&self) -> &'static str {
        "dera1"
    }

    fn states(&self) -> &'static [&'static str] {
        if self.freq() {
            &["Vmeas", "Pmeas", "Fmeas", "Qv", "xi", "Pord", "Ip", "Iq"]
        } else {
            &["Vmeas", "Pmeas", "Fmeas", "Qv", "Pord", "Ip", "Iq"]
        }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["Ipcmd", "Iqcmd", "dw", "Pe", "vt", "Qe"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["Vr", "Vi", "Pm", "df"]
    }

    fn n_injections(&self) -> usize {
        2
    }

    fn equations(&self) -> &'static [&'static str] {
        const F: [&str; 14] = [
            "Trv·dVmeas/dt = |V| − Vmeas (DERA1 eq. 1)",
            "Tp·dPmeas/dt = Pe − Pmeas (eq. 1)",
            "Trf·dFmeas/dt = 1 + df − Fmeas (eq. 1)",
            "Tiq·dQv/dt = Qcmd/max(Vmeas, 0.01) − Qv (eqs. 2–3)",
            "dxi/dt = Kig·e, frozen while the PI output is clamped (eqs. 6–7)",
            "Tpord·dPord/dt = y − Pord, rate and non-windup limits (eq. 8)",
            "Tg·dIp/dt = Ipcmd − Ip, rate ≤ rrpwr (eq. 11)",
            "Tg·dIq/dt = Iqcmd − Iq (eq. 12)",
            "0 = Ipcmd − clamp(Pord/max(Vmeas, 0.01), Ipmin, Ipmax) (eqs. 9–10)",
            "0 = Iqcmd − clamp(Qv + Iqinj, −Iqmax, Iqmax) (eqs. 4–5, 10)",
            "0 = dw (no rotor)",
            "0 = Pe − |V|·Ip (eq. 13)",
            "0 = vt − |V|",
            "0 = Qe − |V|·Iq (eq. 13)",
        ];
        const Z: [&str; 13] = [F[0], F[1], F[2], F[3], F[5], F[6], F[7], F[8], F[9], F[10], F[11], F[12], F[13]];
        if self.freq() { &F } else { &Z }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let s = self.signals(v);
        let [xi, pord, ip, iq, ipcmd, iqcmd, dw, inp] = self.at();
        let (vr, vi, df) = (v[inp], v[inp + 1], v[inp + 3]);
        let vm = magnitude(vr, vi);
        let (pe, vt, qe) = (v[dw + 1], v[dw + 2], v[dw + 3]);
        out[0] = (vm - v[0]) / p.trv;
        out[1] = (pe - v[1]) / p.tp;
        out[2] = (df + 1.0 - v[2]) / p.trf;
        let qcmd = if p.pfflag == 1.0 { v[1] * self.tan_pfa } else { c(self.qref) };
        out[3] = (qcmd / s.vd - v[3]) / p.tiq;
        if self.freq() {
            out[xi] = if self.sides[PI].inside() { s.e * p.kig } else { c(0.0) };
        }
        out[pord] = self.pord.rate(s.free_pord);
        out[ip] = s.free_ip;
        out[iq] = (v[iqcmd] - v[iq]) / p.tg;
        out[ipcmd] = v[ipcmd] - s.ip_cmd;
        out[iqcmd] = v[iqcmd] - s.iq_cmd;
        let (ip_out, iq_out) = if self.connected { (v[ip], v[iq]) } else { (c(0.0), c(0.0)) };
        out[dw] = v[dw];
        out[dw + 1] = pe - vm * ip_out;
        out[dw + 2] = vt - vm;
        out[dw + 3] = qe - vm * iq_out;
        // I = (Ip − j·Iq)·V/|V| (eq. 13), on the system base.
        let l = dw + 4;
        out[l] = (ip_out * vr + iq_out * vi) / vm * self.base_ratio;
        out[l + 1] = (ip_out * vi - iq_out * vr) / vm * self.base_ratio;
    }

    fn n_guards(&self) -> usize {
        2 * BANDS + 2
    }

    fn guards(&self, v: &[f64], out: &mut [f64]) {
        breakpoints::guards(&self.sides, &self.probes(v), out);
        let pord = self.at()[1];
        let free = self.signals(v).free_pord;
        let g = self.pord.guards(v[pord], free, self.p.pmin, self.p.pmax);
        out[2 * BANDS..2 * BANDS + 2].copy_from_slice(&g);
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        if k < 2 * BANDS {
            return breakpoints::cross(&mut self.sides, k, &BAND_NAMES);
        }
        let pord = self.at()[1];
        let from = self.pord;
        self.pord = from.cross(k - 2 * BANDS, &mut v[pord], self.p.pmin, self.p.pmax);
        format!("power order {from:?} → {:?}", self.pord)
    }

    fn mode(&self) -> &'static str {
        let s = &self.sides;
        if s[IP] != Side::Inside || s[IQ] != Side::Inside {
            "current limited"
        } else if self.pord != Limit::Free || s[PI] != Side::Inside || s[PRATE] != Side::Inside || s[IPRATE] != Side::Inside {
            "power limited"
        } else if s[FDB] != Side::Inside {
            "frequency response"
        } else if s[VDB] != Side::Inside {
            "voltage response"
        } else {
            "normal"
        }
    }

    fn set(&mut self, i: usize, value: f64) -> bool {
        if i == CONNECTED {
            self.connected = value != 0.0;
            return true;
        }
        self.p.set(i, value)
    }

    fn get(&self, i: usize) -> Option<f64> {
        if i == CONNECTED { Some(if self.connected { 1.0 } else { 0.0 }) } else { self.p.get(i) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::spec::Conventions;
    use crate::models::testing::{model_jacobian_mismatch, own_residual, transfer_at};
    use num_complex::Complex64;

    /// The benchmark's data (docs/validation.md, DERA1), trips off, with the flags given.
    fn values(pf: f64, freq: f64, pq: f64, gen_flag: f64) -> Vec<f64> {
        let flags = [pf, freq, pq, gen_flag, 0.0, 0.0];
        let cons = [
            0.02, 0.02, -99.0, 99.0, 5.0, 0.0, 0.02, 0.02, 20.0, 0.0, -0.0006, 0.0006, 99.0, -99.0, 1.1, 0.0, 0.5, -0.5,
            0.02, 0.1, 10.0, 1.2, 0.44, 0.49, 1.2, 1.15, 0.16, 0.16, 0.16, 0.16, 0.7, 0.0, 2.0, 99.0, 99.0, 0.02, 99.0,
            0.02, 0.8, 1.0, -1.0,
        ];
        flags.into_iter().chain(cons).collect()
    }

    fn params(v: &[f64]) -> Dera1Params {
        Dera1Params::from_slice(v).expect("47 values")
    }

    fn start() -> MachineStart {
        MachineStart {
            v0: Complex64::from_polar(1.0, -0.0219),
            s0: Complex64::new(1.0, 0.36983),
            source: (0.0, 9999.0),
            base_ratio: 1.0,
            wb: std::f64::consts::TAU * 60.0,
            conventions: Conventions::Psse,
            controlled: false,
        }
    }

    fn local(own: &[f64], v: Complex64, df: f64) -> Vec<f64> {
        own.iter().copied().chain([v.re, v.im, 0.0, df]).collect()
    }

    const FLAGS: [(f64, f64, f64, f64); 5] =
        [(1.0, 0.0, 0.0, 1.0), (1.0, 1.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0), (0.0, 1.0, 1.0, 0.0), (1.0, 1.0, 1.0, 0.0)];

    #[test]
    fn starts_at_rest_injecting_the_power_flows_power() {
        for (pf, f, pq, g) in FLAGS {
            let (m, own) = Dera1::init(params(&values(pf, f, pq, g)), start()).expect("starts");
            let v = local(&own, start().v0, 0.0);
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| x.abs() < 1e-13), "flags {pf} {f} {pq} {g}: {r:?}");
            let n = m.states().len() + m.algebraics().len();
            let mut out = vec![0.0; n + 2];
            m.residual(&v, &mut out);
            let s = start().v0 * Complex64::new(out[n], out[n + 1]).conj();
            assert!((s - start().s0).norm() < 1e-13, "{s}");
            let mut g = vec![0.0; m.n_guards()];
            m.guards(&v, &mut g);
            assert!(g.iter().all(|x| *x >= 0.0), "flags {pf} {f} {pq}: {g:?}");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        for (pf, f, pq, g) in FLAGS {
            let (m, own) = Dera1::init(params(&values(pf, f, pq, g)), start()).expect("starts");
            let mut v = local(&own, Complex64::from_polar(0.93, -0.1), 0.004);
            v[0] = 0.95;
            v[1] = 0.9;
            v[2] = 1.003;
            for k in 0..BANDS {
                for side in [Side::Below, Side::Inside, Side::Above] {
                    for pord in [Limit::Free, Limit::AtMax] {
                        let mut d = m.clone();
                        d.sides[k] = side;
                        d.pord = pord;
                        let err = model_jacobian_mismatch(&d, &v);
                        assert!(err < 1e-7, "flags {pf} {f} {pq} {g}, band {k} {side:?} {pord:?}: {err}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_droop_settles_at_ddn_times_the_frequency_error_beyond_the_deadband() {
        // FREQFLAG 1 at a frequency 0.01 pu high: ef = −0.01 + 0.0006, so the PI settles where
        // Pe = Pref + Ddn·ef = 1 − 20·0.0094 = 0.812 pu, Pord = xi = Pe, Ip = Pe/|V|.
        let (mut m, own) = Dera1::init(params(&values(1.0, 1.0, 0.0, 1.0)), start()).expect("starts");
        let vt = start().v0.norm();
        let pe = 1.0 - 20.0 * (0.01 - 0.0006);
        let mut v = local(&own, start().v0, 0.01);
        let mut g = vec![0.0; m.n_guards()];
        m.guards(&v, &mut g);
        assert!(g.iter().all(|x| *x >= 0.0), "Fm still at 1: {g:?}");
        v[2] = 1.01;
        m.guards(&v, &mut g);
        assert!(g[2 * FDB] < 0.0, "below the deadband: {g:?}");
        assert_eq!(m.cross(2 * FDB, &mut v), "frequency error: deadband between → below");
        let [xi, pord, ip, _, ipcmd, _, dw, _] = m.at();
        v[1] = pe;
        v[3] = m.tan_pfa * pe / vt;
        v[xi] = pe;
        v[pord] = pe;
        v[ip] = pe / vt;
        v[ipcmd] = pe / vt;
        v[dw + 1] = pe;
        // The reactive current follows the power factor: Iq = tan(pfa)·Pe/|V|.
        let iq = m.tan_pfa * pe / vt;
        v[ip + 1] = iq;
        v[ipcmd + 1] = iq;
        v[dw + 3] = vt * iq;
        let r = own_residual(&m, &v);
        assert!(r.iter().all(|x| x.abs() < 1e-12), "{r:?}");
        // Below nominal frequency Dup = 0: no response; inside the deadband none either.
        for df in [-0.01, 0.0005] {
            let (mut m, own) = Dera1::init(params(&values(1.0, 1.0, 0.0, 1.0)), start()).expect("starts");
            let mut v = local(&own, start().v0, df);
            v[2] = 1.0 + df;
            m.guards(&v, &mut g);
            if let Some(k) = g.iter().position(|x| *x < 0.0) {
                m.cross(k, &mut v);
            }
            let r = own_residual(&m, &v);
            assert!(r.iter().skip(3).all(|x| x.abs() < 1e-12), "Δf {df}: {r:?}");
        }
    }

    #[test]
    fn the_voltage_path_is_a_lagged_constant_power_factor_and_the_kqv_injection() {
        // FREQFLAG 0, PFFLAG 0 (constant Q), from |V| (Vi = 0) to Iq: a step in |V| lowers
        // Qref/Vm through Trv and Tiq, then Tg: dIq/d|V| = −Qref/V²/((1+sTrv)(1+sTiq)(1+sTg)).
        let mut vals = values(0.0, 0.0, 0.0, 1.0);
        (vals[6], vals[13], vals[41]) = (0.05, 0.3, 0.1);
        let mut at = start();
        at.v0 = Complex64::new(1.0, 0.0);
        let (m, own) = Dera1::init(params(&vals), at).expect("starts");
        let v = local(&own, at.v0, 0.0);
        let iq = m.at()[3];
        let n = m.states().len() + m.algebraics().len();
        for s in [0.0, 2.0, 15.0] {
            let want = -m.qref / ((1.0 + s * 0.05) * (1.0 + s * 0.3) * (1.0 + s * 0.1));
            let got = transfer_at(&m, &v, n, iq, s);
            assert!((got - want).abs() < 1e-9, "s = {s}: {got} vs {want}");
        }
        // Outside the deadband Kqv adds its gain: −Kqv/((1+sTrv)(1+sTg)) on top.
        let mut d = m.clone();
        d.sides[VDB] = Side::Above;
        for s in [0.0, 2.0] {
            let want = -m.qref / ((1.0 + s * 0.05) * (1.0 + s * 0.3) * (1.0 + s * 0.1)) - 5.0 / ((1.0 + s * 0.05) * (1.0 + s * 0.1));
            let got = transfer_at(&d, &v, n, iq, s);
            assert!((got - want).abs() < 1e-9, "s = {s}: {got} vs {want}");
        }
    }

    #[test]
    fn q_priority_cuts_the_active_current_at_the_current_limit() {
        let (mut m, own) = Dera1::init(params(&values(0.0, 0.0, 0.0, 1.0)), start()).expect("starts");
        let [_, _, _, _, ipcmd, iqcmd, ..] = m.at();
        let mut v = local(&own, start().v0, 0.0);
        // Iqcmd 0.9 pu leaves √(1.2² − 0.9²) = 0.794 pu for Ip, below the 1.0 the order asks.
        v[iqcmd] = 0.9;
        v[3] = 0.9;
        let mut g = vec![0.0; m.n_guards()];
        m.guards(&v, &mut g);
        assert!(g[2 * IP + 1] < 0.0, "{g:?}");
        assert_eq!(m.cross(2 * IP + 1, &mut v), "active current command: against Ipmin/Ipmax between → above");
        let r = own_residual(&m, &v);
        assert!((v[ipcmd] - r[ipcmd] - (1.2f64 * 1.2 - 0.81).sqrt()).abs() < 1e-12, "{r:?}");
        // P priority: the same command keeps its active current and cuts the reactive one.
        let (mut m, own) = Dera1::init(params(&values(0.0, 0.0, 1.0, 1.0)), start()).expect("starts");
        let mut v = local(&own, start().v0, 0.0);
        v[3] = 0.9;
        m.guards(&v, &mut g);
        assert!(g[2 * IQ + 1] < 0.0, "{g:?}");
        m.cross(2 * IQ + 1, &mut v);
        let r = own_residual(&m, &v);
        let ip0 = v[ipcmd];
        assert!((v[iqcmd] - r[iqcmd] - (1.44 - ip0 * ip0).sqrt()).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn trips_and_an_electrical_block_are_refused_by_name() {
        let mut v = values(1.0, 0.0, 0.0, 1.0);
        v[4] = 1.0;
        assert!(matches!(Dera1::init(params(&v), start()), Err(InitError::Parameters { param: "VTRIPFLAG", .. })));
        let mut v = values(1.0, 0.0, 0.0, 1.0);
        v[5] = 1.0;
        assert!(matches!(Dera1::init(params(&v), start()), Err(InitError::Parameters { param: "FTRIPFLAG", .. })));
        let mut at = start();
        at.controlled = true;
        assert!(matches!(Dera1::init(params(&values(1.0, 0.0, 0.0, 1.0)), at), Err(InitError::Parameters { .. })));
        // 1.3 pu of power is beyond Pmax = 1.1.
        at = start();
        at.s0.re = 1.3;
        assert!(matches!(Dera1::init(params(&values(1.0, 0.0, 0.0, 1.0)), at), Err(InitError::OutsideLimits { .. })));
    }
}
