//! PSS/E REGCA1 (WECC REGC_A): the generator/converter interface of a renewable plant, in the
//! machine slot of its generator as PSS/E places it (docs/models.md, REGCA1). It turns the
//! active and reactive current commands of its electrical control (`electrical` block) into
//! the current it injects; without one the commands hold their initial values.
//!
//! ```text
//! Ipin  = min(Ipcmd, LVPL(Vf))   (LVPLSW 1; LVPLSW 0: Ipin = Ipcmd)              (eq. 1)
//! Tg·dIp/dt = Ipin − Ip,   dIp/dt ≤ Rrpwr                                       (eq. 2)
//! Tg·dIq/dt = Iqcmd − Iq,  Iqrmin ≤ dIq/dt ≤ Iqrmax                              (eq. 3)
//! Tfltr·dVf/dt = |V| − Vf                                                        (eq. 4)
//! LVPL(Vf) = 0 below Zerox, Lvpl1 above Brkpt, the line between                  (eq. 5)
//! Glv(|V|) = 0 below Lvpnt0, 1 above Lvpnt1, the line between                    (eq. 6)
//! Ip_out = Glv·Ip,   Iq_out = max(Iq − Khv·max(|V| − Volim, 0), Iolim)            (eq. 7)
//! I = (Ip_out − j·Iq_out)·V/|V|,   so  P + jQ = |V|·(Ip_out + j·Iq_out)           (eq. 8)
//! ```
//!
//! `Iq` is positive when the converter injects reactive power (it delivers `Q = |V|·Iq`).
//! Every piecewise part (eqs. 1–3, 5–7) is a side of a band (models/blocks/breakpoints.rs), a hybrid mode.
//! Own variables: states `Ip`, `Iq`, `Vf`; algebraics `dw` (0: no rotor), `Pe`, `vt`, `Qe`;
//! inputs `Vr`, `Vi`, `Pm` (unused: a converter has no turbine), and the commands `Ipcmd`,
//! `Iqcmd` when the generator has an electrical control.

use super::blocks::breakpoints::{self, Probe, Side};
use super::spec::{self, Build, InitError, Kind, Limits, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::{Device, Model, Scalar, c, magnitude};

crate::params! {
    /// REGCA1 parameters, PSS/E DYR order (the ICON LVPLSW first), on the generator's rating.
    pub struct Regca1Params {
        lvplsw: "LVPLSW", Switch, ZeroOrOne, "low-voltage power logic switch (1 on)";
        tg: "Tg", Time, Positive, "converter current lag";
        rrpwr: "Rrpwr", Rate, Positive, "largest rate of rise of the active current";
        brkpt: "Brkpt", PerUnit, Positive, "LVPL breakpoint voltage";
        zerox: "Zerox", PerUnit, NonNegative, "LVPL zero-crossing voltage";
        lvpl1: "Lvpl1", PerUnit, Positive, "LVPL active current limit above Brkpt";
        volim: "Volim", PerUnit, Positive, "voltage above which the high-voltage reactive current management acts";
        lvpnt1: "Lvpnt1", PerUnit, Positive, "voltage above which the active current is not reduced";
        lvpnt0: "Lvpnt0", PerUnit, NonNegative, "voltage below which the active current is zero";
        iolim: "Iolim", PerUnit, Any, "smallest reactive current (negative: absorbing)";
        tfltr: "Tfltr", Time, Positive, "voltage filter of the LVPL";
        khv: "Khv", PerUnit, NonNegative, "high-voltage reactive current gain";
        iqrmax: "Iqrmax", Rate, Any, "largest rate of rise of the reactive current";
        iqrmin: "Iqrmin", Rate, Any, "largest rate of fall of the reactive current (negative)";
        accel: "Accel", PerUnit, NonNegative, "acceleration factor of PSS/E's network solution (not used)";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "regca1",
    dyr: &["REGCA1"],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: Regca1Params::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "Zerox", hi: "Brkpt", zero_hi_computed: false },
        Limits { lo: "Lvpnt0", hi: "Lvpnt1", zero_hi_computed: false },
        Limits { lo: "Iqrmin", hi: "Iqrmax", zero_hi_computed: false },
    ],
    variables: &["Ip", "Iq", "Vf", "dw", "Pe", "vt", "Qe"],
    channels: &[("ip", "Ip"), ("iq", "Iq"), ("qe", "Qe")],
    source_reactance: None,
    grid_following: true,
    reference: None,
    doc: "docs/models.md, REGCA1",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

/// Index of `connected` for [`Model::set`] (1 in service, 0 tripped).
pub const CONNECTED: usize = Regca1Params::COUNT;

/// Bands, in guard order.
const GLV: usize = 0;
const LVPL_CURVE: usize = 1;
const LVPL: usize = 2;
const IP_RATE: usize = 3;
const IQ_RATE: usize = 4;
const HV: usize = 5;
const IOLIM: usize = 6;
const BANDS: usize = 7;
const BAND_NAMES: [&str; BANDS] = [
    "low-voltage active current gain: voltage",
    "LVPL curve: filtered voltage",
    "active current command: against LVPL",
    "active current: rate",
    "reactive current: rate",
    "high-voltage reactive current management: voltage",
    "reactive current: against Iolim",
];

/// The REGCA1 converter interface.
#[derive(Debug, Clone, PartialEq)]
pub struct Regca1 {
    /// Parameters.
    pub p: Regca1Params,
    /// Rating over the system base (the injection is on the system base).
    pub base_ratio: f64,
    /// In service.
    pub connected: bool,
    /// True when an electrical control drives `Ipcmd`, `Iqcmd` (inputs 3 and 4).
    pub controlled: bool,
    /// The held commands without an electrical control.
    pub held: (f64, f64),
    /// The sides of the bands.
    pub sides: [Side; BANDS],
}

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = spec::params(values, SPEC.name, Regca1Params::from_slice)?;
    let vt0 = at.v0.norm();
    let mut m = Regca1 {
        p,
        base_ratio: at.base_ratio,
        connected: true,
        controlled: at.controlled,
        held: (0.0, 0.0),
        sides: [Side::Inside; BANDS],
    };
    // At rest (eqs. 1–8 with zero derivatives): Vf = |V|, Ip = Ipcmd, Iq = Iqcmd.
    m.sides[GLV] = Side::of(vt0, p.lvpnt0, p.lvpnt1);
    let glv = m.sides[GLV].ramp(vt0, (p.lvpnt0, 0.0), (p.lvpnt1, 1.0));
    if glv <= 0.0 && at.s0.re.abs() > 0.0 {
        return Err(InitError::OutsideLimits {
            param: "Lvpnt0",
            reason: format!("the power-flow voltage {vt0:.4} pu is below Lvpnt0 = {}: no active current", p.lvpnt0),
        });
    }
    let ip0 = if at.s0.re == 0.0 { 0.0 } else { at.s0.re / (vt0 * glv) };
    m.sides[HV] = Side::of(vt0, f64::NEG_INFINITY, p.volim);
    let hv = m.sides[HV].deadband(vt0, f64::NEG_INFINITY, p.volim) * p.khv;
    let iq_out = at.s0.im / vt0;
    if iq_out < p.iolim {
        let reason = format!("the power flow's reactive current {iq_out:.4} pu is below Iolim = {}", p.iolim);
        return Err(InitError::OutsideLimits { param: "Iolim", reason });
    }
    let iq0 = iq_out + hv;
    if p.lvplsw == 1.0 {
        m.sides[LVPL_CURVE] = Side::of(vt0, p.zerox, p.brkpt);
        let lvpl = m.sides[LVPL_CURVE].ramp(vt0, (p.zerox, 0.0), (p.brkpt, p.lvpl1));
        if ip0 > lvpl * (1.0 + 1e-9) {
            let reason = format!("the active current {ip0:.4} pu is above the LVPL limit {lvpl:.4} pu at the power-flow voltage");
            return Err(InitError::OutsideLimits { param: "Lvpl1", reason });
        }
    }
    m.held = (ip0, iq0);
    let own = vec![ip0, iq0, vt0, 0.0, at.s0.re, vt0, at.s0.im];
    let note = if at.controlled { String::new() } else { "current commands held at their initial values".into() };
    let started = Started { device: Device::Regca1(m), own, note };
    Ok(StartedMachine { started, pm0: at.s0.re, efd0: None, inertia: 0.0, connected: CONNECTED })
}

/// What the network interface computes from the local vector.
struct Signals<T> {
    ip_out: T,
    iq_out: T,
    free_ip: T,
    free_iq: T,
    /// Band probes: the signal of each band.
    x: [T; BANDS],
}

impl Regca1 {
    fn lvpl_on(&self) -> bool {
        self.p.lvplsw == 1.0
    }

    /// The breakpoints of each band (LVPL's upper one is the curve's value, `lvpl`).
    fn limits(&self, lvpl: f64) -> [(f64, f64); BANDS] {
        let p = &self.p;
        let (ninf, inf) = (f64::NEG_INFINITY, f64::INFINITY);
        let lvpl_on = self.lvpl_on();
        [
            (p.lvpnt0, p.lvpnt1),
            if lvpl_on { (p.zerox, p.brkpt) } else { (ninf, inf) },
            (ninf, if lvpl_on { lvpl } else { inf }),
            (ninf, p.rrpwr),
            (p.iqrmin, p.iqrmax),
            (ninf, p.volim),
            (p.iolim, inf),
        ]
    }

    fn signals<T: Scalar>(&self, v: &[T]) -> Signals<T> {
        let p = &self.p;
        let s = &self.sides;
        let (ip, iq, vf) = (v[0], v[1], v[2]);
        let (vr, vi) = (v[7], v[8]);
        let (ipcmd, iqcmd) = if self.controlled { (v[10], v[11]) } else { (c(self.held.0), c(self.held.1)) };
        let vm = magnitude(vr, vi);
        let glv = s[GLV].ramp(vm, (p.lvpnt0, 0.0), (p.lvpnt1, 1.0));
        let ip_in = if self.lvpl_on() {
            let lvpl = s[LVPL_CURVE].ramp(vf, (p.zerox, 0.0), (p.brkpt, p.lvpl1));
            s[LVPL].clamp(ipcmd, c(f64::NEG_INFINITY), lvpl)
        } else {
            ipcmd
        };
        let free_ip = (ip_in - ip) / p.tg;
        let free_iq = (iqcmd - iq) / p.tg;
        let hv = s[HV].deadband(vm, f64::NEG_INFINITY, p.volim) * p.khv;
        let iq_unl = iq - hv;
        let iq_out = s[IOLIM].clamp(iq_unl, c(p.iolim), c(f64::INFINITY));
        Signals {
            ip_out: ip * glv,
            iq_out,
            free_ip,
            free_iq,
            x: [vm, vf, ipcmd, free_ip, free_iq, vm, iq_unl],
        }
    }

    /// The probes of the guards: each band's signal and breakpoints.
    fn probes(&self, v: &[f64]) -> [Probe; BANDS] {
        let s = self.signals(v);
        let p = &self.p;
        let lvpl = if self.lvpl_on() {
            self.sides[LVPL_CURVE].ramp(v[2], (p.zerox, 0.0), (p.brkpt, p.lvpl1))
        } else {
            f64::INFINITY
        };
        let lim = self.limits(lvpl);
        std::array::from_fn(|k| (s.x[k], lim[k].0, lim[k].1))
    }
}

impl Model for Regca1 {
    fn kind(&self) -> &'static str {
        "regca1"
    }

    fn states(&self) -> &'static [&'static str] {
        &["Ip", "Iq", "Vf"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["dw", "Pe", "vt", "Qe"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        if self.controlled { &["Vr", "Vi", "Pm", "Ipcmd", "Iqcmd"] } else { &["Vr", "Vi", "Pm"] }
    }

    fn n_injections(&self) -> usize {
        2
    }

    fn equations(&self) -> &'static [&'static str] {
        &[
            "Tg·dIp/dt = min(Ipcmd, LVPL) − Ip, rate ≤ Rrpwr (REGCA1 eq. 1–2)",
            "Tg·dIq/dt = Iqcmd − Iq, rate in [Iqrmin, Iqrmax] (eq. 3)",
            "Tfltr·dVf/dt = |V| − Vf (eq. 4)",
            "0 = dw (no rotor)",
            "0 = Pe − |V|·Ip_out (eq. 8)",
            "0 = vt − |V|",
            "0 = Qe − |V|·Iq_out (eq. 8)",
        ]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let s = self.signals(v);
        let (dw, pe, vt, qe, vr, vi) = (v[3], v[4], v[5], v[6], v[7], v[8]);
        out[0] = self.sides[IP_RATE].clamp(s.free_ip, c(f64::NEG_INFINITY), c(p.rrpwr));
        out[1] = self.sides[IQ_RATE].clamp(s.free_iq, c(p.iqrmin), c(p.iqrmax));
        let vm = magnitude(vr, vi);
        out[2] = (vm - v[2]) / p.tfltr;
        out[3] = dw;
        let (ip, iq) = if self.connected { (s.ip_out, s.iq_out) } else { (c(0.0), c(0.0)) };
        out[4] = pe - vm * ip;
        out[5] = vt - vm;
        out[6] = qe - vm * iq;
        // I = (Ip − j·Iq)·V/|V| (eq. 8), on the system base.
        out[7] = (ip * vr + iq * vi) / vm * self.base_ratio;
        out[8] = (ip * vi - iq * vr) / vm * self.base_ratio;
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
        if s[GLV] != Side::Above || s[LVPL] == Side::Above {
            "low-voltage current limit"
        } else if s[IP_RATE] != Side::Inside || s[IQ_RATE] != Side::Inside {
            "rate limited"
        } else if s[HV] == Side::Above || s[IOLIM] == Side::Below {
            "high-voltage reactive current"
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
pub(crate) mod tests {
    use super::*;
    use crate::models::spec::Conventions;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};
    use num_complex::Complex64;

    /// The DYR data of the PSS/E RENA benchmark, LVPLSW as given.
    pub fn values(lvplsw: f64) -> Vec<Option<f64>> {
        [lvplsw, 0.02, 10.0, 0.9, 0.4, 1.22, 1.2, 0.9, 0.5, -1.3, 0.2, 0.7, 100.0, -100.0, 0.0].map(Some).to_vec()
    }

    pub fn start(controlled: bool) -> MachineStart {
        MachineStart {
            v0: Complex64::from_polar(1.015, 0.005),
            s0: Complex64::new(0.4, 0.0995),
            source: (0.0, 0.0),
            base_ratio: 1.0,
            wb: std::f64::consts::TAU * 60.0,
            conventions: Conventions::Psse,
            controlled,
        }
    }

    fn started(lvplsw: f64, controlled: bool) -> (Regca1, Vec<f64>) {
        let m = build(&values(lvplsw), start(controlled)).expect("starts");
        let Device::Regca1(d) = m.started.device else { panic!("a REGCA1") };
        (d, m.started.own)
    }

    /// `[own…, Vr, Vi, Pm, Ipcmd, Iqcmd]`.
    fn local(own: &[f64], v: Complex64, cmd: (f64, f64)) -> Vec<f64> {
        own.iter().copied().chain([v.re, v.im, 0.4, cmd.0, cmd.1]).collect()
    }

    #[test]
    fn starts_at_rest_delivering_the_power_flow() {
        for (lvplsw, controlled) in [(0.0, false), (1.0, false), (0.0, true), (1.0, true)] {
            let (m, own) = started(lvplsw, controlled);
            let v0 = start(controlled).v0;
            let v = local(&own, v0, (own[0], own[1]));
            let r = own_residual(&m, &v);
            assert!(r.iter().all(|x| x.abs() < 1e-14), "{lvplsw} {controlled}: {r:?}");
            let mut out = [0.0; 9];
            m.residual(&v, &mut out);
            let s = v0 * Complex64::new(out[7], out[8]).conj();
            assert!((s - Complex64::new(0.4, 0.0995)).norm() < 1e-14, "{s}");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (m, own) = started(1.0, true);
        let v = local(&own, Complex64::from_polar(0.7, 0.1), (0.5, 0.3));
        for k in 0..BANDS {
            for side in [Side::Below, Side::Inside, Side::Above] {
                let mut d = m.clone();
                d.sides[k] = side;
                if own_residual(&d, &v).iter().any(|x| !x.is_finite()) {
                    continue; // the side of an infinite breakpoint: never reached
                }
                let err = model_jacobian_mismatch(&d, &v);
                assert!(err < 1e-7, "band {k} {side:?}: {err}");
            }
        }
    }

    #[test]
    fn low_voltage_and_rate_limits_switch_on_guards() {
        let (mut m, own) = started(1.0, true);
        // A sag to 0.7 pu: the LV gain leaves its flat part, the LVPL curve too (Vf 0.7 is below
        // Brkpt 0.9), and the command 1.2 is above the curve's value 1.22·0.3/0.5.
        let mut v = local(&own, Complex64::from_polar(0.7, 0.1), (1.2, 0.1));
        v[2] = 0.7;
        let mut g = [0.0; 2 * BANDS];
        m.guards(&v, &mut g);
        assert!(g[2 * GLV] < 0.0 && g[2 * LVPL_CURVE] < 0.0, "{g:?}");
        assert_eq!(m.cross(2 * GLV, &mut v), "low-voltage active current gain: voltage above → between");
        m.cross(2 * LVPL_CURVE, &mut v);
        m.guards(&v, &mut g);
        assert!(g[2 * LVPL + 1] < 0.0, "above LVPL: {g:?}");
        assert_eq!(m.cross(2 * LVPL + 1, &mut v), "active current command: against LVPL between → above");
        let r = own_residual(&m, &v);
        let lvpl = 1.22 * (0.7 - 0.4) / 0.5;
        assert!((r[0] - (lvpl - own[0]) / 0.02).abs() < 1e-12, "the lag follows LVPL: {r:?}");
        // The LV gain at 0.7 pu is (0.7 − 0.5)/0.4 = 0.5 of the active current.
        assert!((r[4] - (own[4] - 0.7 * 0.5 * own[0])).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn a_voltage_below_lvpnt0_or_a_current_above_lvpl_is_refused() {
        let mut at = start(false);
        at.v0 = Complex64::new(0.45, 0.0);
        let e = build(&values(0.0), at).expect_err("below Lvpnt0");
        assert!(matches!(e, InitError::OutsideLimits { param: "Lvpnt0", .. }), "{e:?}");
        at.v0 = Complex64::new(0.6, 0.0);
        let e = build(&values(1.0), at).expect_err("above LVPL at 0.6 pu");
        assert!(matches!(e, InitError::OutsideLimits { param: "Lvpl1", .. }), "{e:?}");
    }
}
