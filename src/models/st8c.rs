//! PSS/E ST8C: IEEE 421.5-2016 type ST8C static exciter with a PI voltage regulator that sets a
//! field current reference, a PI field current regulator, a controlled rectifier bridge and a
//! rectified power source (docs/models.md, ST8C).
//!
//! Canonical variables `Vm` (transducer), `xR` (integrator of the voltage regulator), `xA`
//! (integrator of the field current regulator), `VR` (the bridge), `xF` (field current
//! feedback); algebraics `VB` (rectified source) and `Efd`; inputs `vt` (terminal voltage
//! magnitude), `ifd` (`XadIfd`), and `vs` (VOTHSG) with a stabiliser.
//!
//! ```text
//! TR dVm/dt = vt − Vm                                          (eq. 1; TR = 0: 0 = Vm − vt)
//! e         = V_ref − Vm + V_S                                 (eq. 2)
//! IFDREF    = clamp(KPR·e + xR, VPIMIN, VPIMAX), dxR/dt = KIR·e, non-windup
//!                                                              (eq. 3; KIR = 0: 0 = xR)
//! TF dxF/dt = KF·ifd − xF                                      (eq. 4; TF = 0: 0 = xF − KF·ifd)
//! VA        = clamp(KPA(IFDREF − xF) + xA, VAMIN, VAMAX), dxA/dt = KIA(IFDREF − xF),
//!             non-windup                                       (eq. 5; KIA = 0: 0 = xA)
//! TA dVR/dt = KA·VA − VR, VR ∈ [VRMIN, VRMAX] non-windup       (eq. 6; TA = 0: VR = clamp(KA·VA))
//! VB        = min(VE·FEX(KC1·ifd/VE), VB1MAX), VE = KP         (eq. 7: SW1 = 0, independent source)
//! Efd       = VB·VR                                            (eq. 8; VB2 = 0: KI2 = 0)
//! ```
//!
//! The DYR record has 4 ICONs (`OEL`, `UEL`, `SCL` input places, the power source switch
//! `SW1`) and 24 CONs, in PowerSystems.jl's PSS/E mapping order (`psse_dynamic_mapping.yaml`,
//! `ST8C`). `SW1 = 0` is read as PowerSimulationsDynamics reads it: the bridge is fed by a
//! source independent of the terminal, `VE = KP` (its benchmark initial state confirms it,
//! docs/validation.md). The three limiter places need limiter models, which do not exist here,
//! and `SW1 ≠ 0` (the terminal-fed compound source) and the terminal current feed-forward
//! `KI2 ≠ 0` (`VB2`) are not built: all are refused (§0.3). The three PIs' and the bridge's
//! limits, the `VB1MAX` ceiling and the `FEX` branches are modes (§11.2).

use super::bypass::{self, lag};
use super::exciter::rectifier::Fex;
use super::exciter::{Ecomp, ExciterInitError, Vothsg, pi_guards};
use super::nonwindup::{Limit, clamp_cross, clamp_guards, clamped, first_held};
use super::spec::{self, Build, ExciterStart, InitError, Kind, Limits, ModelSpec, Started, Values};
use super::{Device, Model, Scalar, c};

crate::params! {
    /// ST8C parameters, PSS/E DYR order (the ICONs `OEL`, `UEL`, `SCL`, `SW1`, then the 24 CONs).
    pub struct St8cParams {
        oel: "OEL", Switch, NonNegative, "OEL input place (0 none; 1 and 2 need a limiter model, not available)";
        uel: "UEL", Switch, NonNegative, "UEL input place (0 none; 1 and 2 need a limiter model, not available)";
        scl: "SCL", Switch, NonNegative, "SCL input place (0 none; 1 and 2 need a limiter model, not available)";
        sw1: "SW1", Switch, NonNegative, "power source (0 independent of the terminal, VE = KP; 1 not available)";
        tr: "TR", Time, NonNegative, "voltage transducer time constant";
        kpr: "KPR", PerUnit, NonNegative, "voltage regulator proportional gain";
        kir: "KIR", PerUnit, NonNegative, "voltage regulator integral gain (1/s)";
        vpimax: "VPIMAX", PerUnit, Any, "maximum voltage regulator output (field current reference)";
        vpimin: "VPIMIN", PerUnit, Any, "minimum voltage regulator output (field current reference)";
        kpa: "KPA", PerUnit, NonNegative, "field current regulator proportional gain";
        kia: "KIA", PerUnit, NonNegative, "field current regulator integral gain (1/s)";
        vamax: "VAMAX", PerUnit, Any, "maximum field current regulator output";
        vamin: "VAMIN", PerUnit, Any, "minimum field current regulator output";
        ka: "KA", PerUnit, NonNegative, "controlled rectifier bridge gain";
        ta: "TA", Time, NonNegative, "controlled rectifier bridge time constant";
        vrmax: "VRMAX", PerUnit, Any, "maximum bridge output";
        vrmin: "VRMIN", PerUnit, Any, "minimum bridge output";
        kf: "KF", PerUnit, NonNegative, "field current feedback gain";
        tf: "TF", Time, NonNegative, "field current feedback time constant";
        kc1: "KC1", PerUnit, NonNegative, "rectifier loading factor of the source";
        kp: "KP", PerUnit, NonNegative, "potential circuit gain (the source voltage VE with SW1 = 0)";
        ki1: "KI1", PerUnit, NonNegative, "potential circuit current gain (SW1 = 1 only, not used)";
        xl: "XL", PerUnit, NonNegative, "reactance of the potential source (SW1 = 1 only, not used)";
        thetap: "THETAP", PerUnit, Any, "angle of the potential circuit gain, degrees (SW1 = 1 only, not used)";
        vb1max: "VB1MAX", PerUnit, Any, "maximum available exciter voltage of the source";
        kc2: "KC2", PerUnit, NonNegative, "rectifier loading factor of the current source (KI2 = 0: not used)";
        ki2: "KI2", PerUnit, NonNegative, "terminal current feed-forward gain (0 only)";
        vb2max: "VB2MAX", PerUnit, Any, "maximum voltage of the current source (KI2 = 0: not used)";
    }
}

impl St8cParams {
    /// Refuses what the model does not have or the residual cannot represent (models.md §0.3):
    /// a limiter input, the terminal-fed source, the current feed-forward, a PI with neither
    /// gain, a bridge without gain, a source without voltage.
    fn validate(&self) -> Result<(), ExciterInitError> {
        let bad = |param: &'static str, what: String| Err(ExciterInitError { what, param });
        for (name, flag, what) in [
            ("OEL", self.oel, "an overexcitation limiter's output"),
            ("UEL", self.uel, "an underexcitation limiter's output"),
            ("SCL", self.scl, "a stator current limiter's output"),
        ] {
            if flag != 0.0 {
                return bad(
                    name,
                    format!("ST8C {name} = {flag} places {what}, and no limiter model reads into it; set {name} = 0"),
                );
            }
        }
        if self.sw1 != 0.0 {
            return bad(
                "SW1",
                format!(
                    "ST8C SW1 = {} selects a power source other than the independent one (VE = KP), which is not built; set SW1 = 0",
                    self.sw1
                ),
            );
        }
        if self.ki2 != 0.0 {
            return bad(
                "KI2",
                format!("ST8C KI2 = {}: the terminal current feed-forward source VB2 is not built; set KI2 = 0", self.ki2),
            );
        }
        for (name, t) in [("TR", self.tr), ("TA", self.ta), ("TF", self.tf)] {
            if t.is_nan() || t < 0.0 {
                return bad(name, format!("ST8C needs {name} ≥ 0 ({name} = {t})"));
            }
        }
        for (name, k) in
            [("KPR", self.kpr), ("KIR", self.kir), ("KPA", self.kpa), ("KIA", self.kia), ("KF", self.kf), ("KC1", self.kc1)]
        {
            if !(k.is_finite() && k >= 0.0) {
                return bad(name, format!("ST8C needs a finite {name} ≥ 0 ({name} = {k})"));
            }
        }
        for (kp, ki, kp_name, ki_name) in [(self.kpr, self.kir, "KPR", "KIR"), (self.kpa, self.kia, "KPA", "KIA")] {
            if ki == 0.0 && kp == 0.0 {
                return bad(kp_name, format!("ST8C {ki_name} = 0 makes the regulator proportional, which needs {kp_name} > 0"));
            }
        }
        if !(self.ka.is_finite() && self.ka > 0.0) {
            return bad("KA", format!("ST8C needs a bridge gain KA > 0 (KA = {})", self.ka));
        }
        if !(self.kp.is_finite() && self.kp > 0.0) {
            return bad("KP", format!("ST8C's source VE = KP needs KP > 0 (KP = {})", self.kp));
        }
        Ok(())
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "st8c",
    dyr: &["ST8C"],
    dyr_icons: &[],
    kind: Kind::Exciter,
    params: St8cParams::SPECS,
    optional: &[],
    one_of: None,
    limits: &[
        Limits { lo: "VPIMIN", hi: "VPIMAX", zero_hi_computed: false },
        Limits { lo: "VAMIN", hi: "VAMAX", zero_hi_computed: false },
        Limits { lo: "VRMIN", hi: "VRMAX", zero_hi_computed: false },
    ],
    variables: &["Vm", "xR", "xA", "VR", "xF", "VB", "Efd"],
    channels: &[],
    source_reactance: None,
    grid_following: false,
    reference: Some("Vref"),
    doc: "docs/models.md, ST8C",
    build: Build::Exciter(build),
};
const _: () = spec::check(&SPEC);

fn build(values: Values<'_>, at: ExciterStart) -> Result<Started, InitError> {
    let p = spec::params(values, SPEC.name, St8cParams::from_slice)?;
    let (mut m, own) = St8c::init(p, at)?;
    m.vs = Vothsg::new(at.stabiliser, IN_IFD + 1);
    m.vc = Ecomp::after(at.compensator, m.vs, IN_IFD + 1);
    Ok(Started::new(Device::St8c(m), own))
}

/// Index of `V_ref` in [`Model::set`]: right after the parameters.
pub const VREF: usize = St8cParams::COUNT;

const VM: usize = 0;
const XR: usize = 1;
const XA: usize = 2;
const VR: usize = 3;
const XF: usize = 4;
const N: usize = 5;
/// Own variables: the canonical ones, then `VB`, `Efd`.
const L: usize = N + 2;
const IN_VT: usize = L;
const IN_IFD: usize = L + 1;

const BLOCKS: bypass::Spec<N> = bypass::Spec {
    names: ["Vm", "xR", "xA", "VR", "xF"],
    state_eq: [
        "TR dVm/dt = vt − Vm (voltage transducer, models.md ST8C eq. 1)",
        "dxR/dt = KIR·e, held while IFDREF = clamp(KPR·e + xR, VPIMIN, VPIMAX) is clamped (voltage regulator, eqs. 2–3)",
        "dxA/dt = KIA(IFDREF − xF), held while VA = clamp(KPA(IFDREF − xF) + xA, VAMIN, VAMAX) is clamped (field current regulator, eq. 5)",
        "TA dVR/dt = KA·VA − VR, VR ∈ [VRMIN, VRMAX] non-windup (bridge, eq. 6)",
        "TF dxF/dt = KF·ifd − xF (field current feedback, eq. 4)",
    ],
    bypass_eq: [
        "0 = Vm − vt (TR = 0: transducer bypassed, §0.3)",
        "0 = xR (KIR = 0: a proportional voltage regulator, eq. 3)",
        "0 = xA (KIA = 0: a proportional field current regulator, eq. 5)",
        "0 = VR − clamp(KA·VA, VRMIN, VRMAX) (TA = 0: bridge lag bypassed, eq. 6)",
        "0 = xF − KF·ifd (TF = 0: feedback lag bypassed, eq. 4)",
    ],
    fixed: &[
        ("VB", "0 = VB − min(KP·FEX(KC1·ifd/KP), VB1MAX) (independent source, rectifier regulation, eq. 7)"),
        ("Efd", "0 = Efd − VB·VR (eq. 8)"),
    ],
};
type Layout = bypass::Layout<N, L>;
static LAYOUTS: [Layout; 1 << N] = bypass::all::<N, L, { 1 << N }>(&BLOCKS);

/// The independent parts of the hybrid mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Modes {
    /// The voltage regulator's output clamp (eq. 3).
    pub pi: Limit,
    /// The field current regulator's output clamp (eq. 5).
    pub va: Limit,
    /// The bridge's non-windup limit (a clamp with `TA = 0`, eq. 6).
    pub vr: Limit,
    /// The source's ceiling `VB1MAX` (eq. 7; never `AtMin`).
    pub vb: Limit,
    /// The branch of `FEX` (eq. 7).
    pub fex: Fex,
}

/// An ST8C instance.
#[derive(Debug, Clone)]
pub struct St8c {
    /// Parameters.
    pub p: St8cParams,
    /// Voltage reference, set at initialisation, pu.
    pub vref: f64,
    /// Hybrid mode.
    pub mode: Modes,
    bypass: usize,
    /// The stabiliser input, after `vt`, `ifd` (eq. 2).
    pub vs: Vothsg,
    /// The compensated-voltage input, after the others (IEEEVC, `exciter` module docs): the
    /// voltage the transducer reads.
    pub vc: Ecomp,
}

impl St8c {
    /// Initialises at the machine's operating point (models.md ST8C, "Init"): `VB0 =
    /// min(KP·FEX(KC1·ifd0/KP), VB1MAX)`, `VR0 = Efd0/VB0`, `VA0 = VR0/KA`, `xF0 = KF·ifd0`;
    /// with `KIA > 0` the field current error is zero (`xA0 = VA0`, `IFDREF0 = xF0`), with
    /// `KIA = 0` `IFDREF0 = xF0 + VA0/KPA`; with `KIR > 0` the voltage error is zero (`xR0 =
    /// IFDREF0`, `V_ref = vt0`), with `KIR = 0` `V_ref = vt0 + IFDREF0/KPR`. Refuses a source
    /// that gives no voltage and `VR0`, `VA0`, `IFDREF0` outside their limits.
    pub fn init(p: St8cParams, at: ExciterStart) -> Result<(St8c, Vec<f64>), ExciterInitError> {
        p.validate()?;
        let (efd0, ifd0) = (at.efd0, at.ifd0);
        let q = p.kc1 * ifd0;
        let fex = Fex::at(p.kp, q);
        let vb_free = fex.efd(p.kp, q);
        let (vb0, vb_mode) = if vb_free > p.vb1max { (p.vb1max, Limit::AtMax) } else { (vb_free, Limit::Free) };
        if vb0.is_nan() || vb0 <= 0.0 {
            return Err(ExciterInitError {
                what: format!("ST8C's rectified source VB0 = {vb0:.4} (VE = KP = {}) cannot give Efd0 = {efd0:.4}", p.kp),
                param: if p.vb1max <= 0.0 { "VB1MAX" } else { "KC1" },
            });
        }
        let vr0 = efd0 / vb0;
        ExciterInitError::check("VR0 = Efd0/VB0", vr0, ("VRMIN", p.vrmin), ("VRMAX", p.vrmax))?;
        let va0 = vr0 / p.ka;
        ExciterInitError::check("VA0 = VR0/KA", va0, ("VAMIN", p.vamin), ("VAMAX", p.vamax))?;
        let xf0 = p.kf * ifd0;
        let (ifdref0, xa0) = if p.kia > 0.0 { (xf0, va0) } else { (xf0 + va0 / p.kpa, 0.0) };
        ExciterInitError::check("IFDREF0", ifdref0, ("VPIMIN", p.vpimin), ("VPIMAX", p.vpimax))?;
        let (e0, xr0) = if p.kir > 0.0 { (0.0, ifdref0) } else { (ifdref0 / p.kpr, 0.0) };
        let bypass = [(VM, p.tr), (XR, p.kir), (XA, p.kia), (VR, p.ta), (XF, p.tf)]
            .iter()
            .fold(0, |m, &(k, t)| if t == 0.0 { m | (1 << k) } else { m });
        let free = Limit::Free;
        let mode = Modes { pi: free, va: free, vr: free, vb: vb_mode, fex };
        // The regulated voltage: a compensator's VC0, or vt0.
        let m = St8c { p, vref: at.vc0 + e0, mode, bypass, vs: Vothsg::default(), vc: Ecomp::default() };
        let l = m.layout();
        let mut own = vec![0.0; L];
        for (k, value) in [at.vc0, xr0, xa0, vr0, xf0].into_iter().enumerate() {
            own[l.at[k]] = value;
        }
        (own[l.n_states], own[l.n_states + 1]) = (vb0, efd0);
        Ok((m, own))
    }

    fn layout(&self) -> &'static Layout {
        &LAYOUTS[self.bypass]
    }

    fn is_bypassed(&self, k: usize) -> bool {
        self.bypass & (1 << k) != 0
    }

    #[inline]
    fn x<T: Scalar>(&self, v: &[T], k: usize) -> T {
        v[self.layout().at[k]]
    }

    /// `(VB, Efd)`, the fixed algebraics.
    #[inline]
    fn fixed<T: Scalar>(&self, v: &[T]) -> (T, T) {
        let n = self.layout().n_states;
        (v[n], v[n + 1])
    }

    /// The voltage error `e` and the voltage regulator's unclamped sum `KPR·e + xR` (eqs. 2–3).
    #[inline]
    fn outer<T: Scalar>(&self, v: &[T]) -> (T, T) {
        let e = self.vs.add(c::<T>(self.vref) - self.x(v, VM), v);
        (e, e * self.p.kpr + self.x(v, XR))
    }

    /// The field current error `IFDREF − xF` and the field current regulator's unclamped sum
    /// (eqs. 3–5), for the voltage regulator's mode.
    #[inline]
    fn inner<T: Scalar>(&self, v: &[T]) -> (T, T) {
        let p = &self.p;
        let ifdref = clamped(self.mode.pi, self.outer(v).1, c(p.vpimin), c(p.vpimax));
        let e = ifdref - self.x(v, XF);
        (e, e * p.kpa + self.x(v, XA))
    }

    /// The bridge's input `KA·VA` (eq. 6), for the field current regulator's mode.
    #[inline]
    fn bridge_input<T: Scalar>(&self, v: &[T]) -> T {
        let p = &self.p;
        clamped(self.mode.va, self.inner(v).1, c(p.vamin), c(p.vamax)) * p.ka
    }

    /// `KP·FEX(KC1·ifd/KP)` in the present branch (eq. 7).
    #[inline]
    fn rectified<T: Scalar>(&self, v: &[T]) -> T {
        self.mode.fex.efd(c(self.p.kp), v[IN_IFD] * self.p.kc1)
    }
}

impl Model for St8c {
    fn kind(&self) -> &'static str {
        "st8c"
    }

    fn states(&self) -> &'static [&'static str] {
        self.layout().states()
    }

    fn algebraics(&self) -> &'static [&'static str] {
        self.layout().algebraics()
    }

    fn inputs(&self) -> &'static [&'static str] {
        super::exciter::inputs!(self.vs, self.vc, ["vt", "ifd"])
    }

    fn equations(&self) -> &'static [&'static str] {
        &self.layout().equations
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let p = &self.p;
        let l = self.layout();
        out[l.at[VM]] = lag(self.is_bypassed(VM), p.tr, self.vc.regulated(v[IN_VT], v), self.x(v, VM));
        let (e, _) = self.outer(v);
        out[l.at[XR]] = if self.is_bypassed(XR) { self.x(v, XR) } else { self.mode.pi.rate(e * p.kir) };
        let (e_a, _) = self.inner(v);
        out[l.at[XA]] = if self.is_bypassed(XA) { self.x(v, XA) } else { self.mode.va.rate(e_a * p.kia) };
        let (u, vr) = (self.bridge_input(v), self.x(v, VR));
        out[l.at[VR]] = if self.is_bypassed(VR) {
            vr - clamped(self.mode.vr, u, c(p.vrmin), c(p.vrmax))
        } else {
            self.mode.vr.rate((u - vr) / p.ta)
        };
        out[l.at[XF]] = lag(self.is_bypassed(XF), p.tf, v[IN_IFD] * p.kf, self.x(v, XF));
        let (vb, efd) = self.fixed(v);
        let n = l.n_states;
        out[n] = vb - clamped(self.mode.vb, self.rectified(v), c(f64::NEG_INFINITY), c(p.vb1max));
        out[n + 1] = efd - vb * vr;
    }

    fn n_guards(&self) -> usize {
        9
    }

    /// In pairs of slots: the voltage regulator's clamp (0, 1) and the field current
    /// regulator's (2, 3), as [`pi_guards`]; the bridge (4, 5): [`Limit::guards`] on `VR`
    /// with its free rate, or a clamp's with `TA = 0`; the `VB1MAX` ceiling (6); the `FEX`
    /// branch (7 down, 8 up) as the rectifier's.
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let p = &self.p;
        let (e, sum_r) = self.outer(v);
        out[0..2].copy_from_slice(&pi_guards(self.mode.pi, p.kpr > 0.0, e, sum_r, p.vpimin, p.vpimax));
        let (e_a, sum_a) = self.inner(v);
        out[2..4].copy_from_slice(&pi_guards(self.mode.va, p.kpa > 0.0, e_a, sum_a, p.vamin, p.vamax));
        let (u, vr) = (self.bridge_input(v), self.x(v, VR));
        out[4..6].copy_from_slice(&if self.is_bypassed(VR) {
            clamp_guards(self.mode.vr, u, p.vrmin, p.vrmax)
        } else {
            self.mode.vr.guards(vr, (u - vr) / p.ta, p.vrmin, p.vrmax)
        });
        out[6] = clamp_guards(self.mode.vb, self.rectified(v), f64::NEG_INFINITY, p.vb1max)[0];
        out[7..9].copy_from_slice(&self.mode.fex.guards(p.kp, p.kc1 * v[IN_IFD]));
    }

    /// A PI without proportional gain reaches its bound through its integrator, and the bridge
    /// through its state: each is snapped onto the bound (the crossing is located to the
    /// solver's tolerance only).
    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let p = self.p;
        let (from, at) = (self.mode, self.layout().at);
        let pi_cross = |integral: bool, kp: f64, m: Limit, k: usize, x: &mut f64, lo: f64, hi: f64| {
            if integral && kp == 0.0 { m.cross(k, x, lo, hi) } else { clamp_cross(m, k) }
        };
        let (what, a, b) = match k {
            0 | 1 => {
                let integral = !self.is_bypassed(XR);
                self.mode.pi = pi_cross(integral, p.kpr, from.pi, k, &mut v[at[XR]], p.vpimin, p.vpimax);
                ("IFDREF", from.pi, self.mode.pi)
            }
            2 | 3 => {
                let integral = !self.is_bypassed(XA);
                self.mode.va = pi_cross(integral, p.kpa, from.va, k - 2, &mut v[at[XA]], p.vamin, p.vamax);
                ("VA", from.va, self.mode.va)
            }
            4 | 5 => {
                self.mode.vr = if self.is_bypassed(VR) {
                    clamp_cross(from.vr, k - 4)
                } else {
                    from.vr.cross(k - 4, &mut v[at[VR]], p.vrmin, p.vrmax)
                };
                ("VR", from.vr, self.mode.vr)
            }
            6 => {
                self.mode.vb = clamp_cross(from.vb, 0);
                ("VB", from.vb, self.mode.vb)
            }
            7 | 8 => {
                self.mode.fex = from.fex.step(k == 8);
                return format!("FEX {} → {}", from.fex.name(), self.mode.fex.name());
            }
            _ => return String::new(),
        };
        format!("{what} {} → {}", a.side(), b.side())
    }

    /// The first limit held, in the order `VB`, `VR`, `VA`, `IFDREF` (the log of crossings
    /// names every change).
    fn mode(&self) -> &'static str {
        let m = self.mode;
        let parts = [
            (m.vb, "VB at VB1MAX", ""),
            (m.vr, "VR at VRMAX", "VR at VRMIN"),
            (m.va, "VA at VAMAX", "VA at VAMIN"),
            (m.pi, "IFDREF at VPIMAX", "IFDREF at VPIMIN"),
        ];
        first_held(&parts).unwrap_or("free")
    }

    /// Sets a parameter by catalogue index, or `V_ref` at [`VREF`]; refuses (false) to move
    /// `TR`, `KIR`, `KIA`, `TA`, `TF` across zero (the layout) and values [`St8c::init`]
    /// refuses.
    fn set(&mut self, param: usize, value: f64) -> bool {
        self.p.set_checked((param, value), &mut self.vref, &[4, 6, 10, 14, 18], |p| p.validate().is_ok())
    }

    fn get(&self, param: usize) -> Option<f64> {
        self.p.get_or_reference(param, self.vref)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::spec::Conventions;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};

    const LIMITS: [Limit; 3] = [Limit::Free, Limit::AtMax, Limit::AtMin];

    fn start(efd0: f64, vt0: f64, ifd0: f64) -> ExciterStart {
        ExciterStart { efd0, vt0, ifd0, pe0: 0.7, qe0: 0.2, conventions: Conventions::Psse, stabiliser: false, vc0: vt0, compensator: false }
    }

    /// The benchmark record (tests/reference/psse/ST8C/ThreeBus_ST8C.dyr).
    fn data() -> St8cParams {
        St8cParams::from_slice(&[
            0.0, 0.0, 0.0, 0.0, 0.01, 5.0, 5.0, 99.99, 0.0, 4.0, 0.1, 99.9962, -99.866, 1.35, 0.003, 99.3449, -99.1691,
            0.5, 0.005, 0.1, 4.0, 0.0, 0.0, 0.0, 99.0, 0.0, 0.0, 99.0,
        ])
        .expect("28 values")
    }

    /// The data with the blocks of `mask` bypassed (bit 0 TR, 1 KIR, 2 KIA, 3 TA, 4 TF).
    fn with_bypass(mask: usize) -> St8cParams {
        let mut p = data();
        if mask & 1 != 0 {
            p.tr = 0.0;
        }
        if mask & 2 != 0 {
            p.kir = 0.0;
        }
        if mask & 4 != 0 {
            p.kia = 0.0;
        }
        if mask & 8 != 0 {
            p.ta = 0.0;
        }
        if mask & 16 != 0 {
            p.tf = 0.0;
        }
        p
    }

    fn local(own: &[f64], at: &ExciterStart) -> Vec<f64> {
        own.iter().copied().chain([at.vt0, at.ifd0]).collect()
    }

    /// Operating points: the benchmark's, a heavier one, and one in FEX's second branch.
    const AT: [(f64, f64, f64); 3] = [(1.588_252_945_527_362_2, 1.02, 1.588_252_945_527_362_2), (2.5, 0.98, 2.4), (1.0, 1.0, 20.0)];

    #[test]
    fn the_benchmark_record_reads_in_dyr_order() {
        let p = data();
        assert_eq!((p.oel, p.uel, p.scl, p.sw1, p.tr, p.kpr, p.kir), (0.0, 0.0, 0.0, 0.0, 0.01, 5.0, 5.0));
        assert_eq!((p.vpimax, p.vpimin, p.kpa, p.kia, p.vamax, p.vamin), (99.99, 0.0, 4.0, 0.1, 99.9962, -99.866));
        assert_eq!((p.ka, p.ta, p.vrmax, p.vrmin, p.kf, p.tf), (1.35, 0.003, 99.3449, -99.1691, 0.5, 0.005));
        assert_eq!((p.kc1, p.kp, p.ki1, p.xl, p.thetap, p.vb1max), (0.1, 4.0, 0.0, 0.0, 0.0, 99.0));
        assert_eq!((p.kc2, p.ki2, p.vb2max), (0.0, 0.0, 99.0));
    }

    #[test]
    fn the_benchmark_starts_where_power_simulations_dynamics_does() {
        // PowerSimulationsDynamics' test61_x0_init (test/results/results_initial_conditions.jl):
        // Vm = 1.02, x_a1 = 0.15882529455273622, x_a2 = 3.0101738941140193, x_a3 =
        // 0.4063734757053926, x_a4 = 0.7941264727636811. Its integrators hold ∫u (output
        // Ki·x), ours the output: xR = KIR·x_a1, xA = KIA·x_a2; VR = x_a3, xF = x_a4. Its
        // x_a4 = KF·ifd0 gives ifd0, and at rest Efd0 = ifd0 (GENROU). VR0 = Efd0/(KP·FEX)
        // holds only with the independent source VE = KP (VE = KP·vt0 would give 0.398).
        let (efd0, vt0, ifd0) = AT[0];
        let (m, own) = St8c::init(data(), start(efd0, vt0, ifd0)).expect("init");
        let l = m.layout();
        assert_eq!(m.states(), ["Vm", "xR", "xA", "VR", "xF"]);
        let want = [
            (VM, 1.02),
            (XR, 5.0 * 0.158_825_294_552_736_22),
            (XA, 0.1 * 3.010_173_894_114_019_3),
            (VR, 0.406_373_475_705_392_6),
            (XF, 0.794_126_472_763_681_1),
        ];
        for (k, w) in want {
            assert!((own[l.at[k]] - w).abs() < 1e-9, "{}: {} vs {w}", BLOCKS.names[k], own[l.at[k]]);
        }
        assert_eq!(m.vref, 1.02, "V_ref = vt0 with KIR > 0");
        assert_eq!(m.mode.fex, Fex::Mode1);
    }

    #[test]
    fn initialisation_is_a_steady_state_in_every_layout() {
        for mask in 0..32 {
            let p = with_bypass(mask);
            for (efd0, vt0, ifd0) in AT {
                let at = start(efd0, vt0, ifd0);
                let (m, own) = St8c::init(p, at).expect("inside limits");
                let v = local(&own, &at);
                let r = own_residual(&m, &v);
                // 1e-11: the bridge's rate divides a rounding of KA·VA by TA = 3 ms.
                assert!(r.iter().all(|r| r.abs() < 1e-11), "mask {mask}: {r:?}");
                let mut g = [0.0; 9];
                m.guards(&v, &mut g);
                assert!(g.iter().all(|g| *g >= 0.0), "mask {mask}: {g:?}");
                // V_ref absorbs the regulators: the error is zero with an integrator, else it is
                // IFDREF0/KPR, IFDREF0 = KF·ifd0 (+ VA0/KPA without the field integrator).
                let vb0 = own[m.layout().n_states];
                let va0 = efd0 / vb0 / p.ka;
                let ifdref0 = p.kf * ifd0 + if p.kia > 0.0 { 0.0 } else { va0 / p.kpa };
                let e0 = if p.kir > 0.0 { 0.0 } else { ifdref0 / p.kpr };
                assert!((m.vref - vt0 - e0).abs() < 1e-12, "mask {mask}");
                assert_eq!(m.states().len(), 5 - mask.count_ones() as usize);
            }
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode_and_layout() {
        let at = start(2.5, 0.98, 2.4);
        for mask in 0..32 {
            let (mut m, own) = St8c::init(with_bypass(mask), at).expect("init");
            m.vs = Vothsg::new(true, IN_IFD + 1);
            let v: Vec<f64> = own.iter().map(|x| x * 1.03 + 0.01).chain([0.99, 2.45, 0.01]).collect();
            for pi in LIMITS {
                for va in LIMITS {
                    for vr in LIMITS {
                        for vb in [Limit::Free, Limit::AtMax] {
                            for fex in Fex::ALL {
                                m.mode = Modes { pi, va, vr, vb, fex };
                                let e = model_jacobian_mismatch(&m, &v);
                                assert!(e < 1e-6, "mask {mask} {:?}: {e}", m.mode);
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn proportional_regulators_have_the_closed_form_static_gain() {
        // KIR = KIA = 0, no lags, KC1 = 0 (VB = KP), limits idle: IFDREF = KPR·e, VA =
        // KPA(IFDREF − KF·ifd), VR = KA·VA, Efd = KP·VR, so Efd = KP·KA·KPA(KPR·e − KF·ifd)
        // (eqs. 3–8). After a V_ref step of 0.01 that is the rest point the residual accepts.
        let p = St8cParams { kir: 0.0, kia: 0.0, tr: 0.0, ta: 0.0, tf: 0.0, kc1: 0.0, kpr: 3.0, kpa: 2.0, ..data() };
        let at = start(2.0, 1.0, 1.9);
        let (mut m, own) = St8c::init(p, at).expect("init");
        m.vref += 0.01;
        let e = m.vref - at.vt0;
        let ifd = at.ifd0;
        let ifdref = p.kpr * e;
        let va = p.kpa * (ifdref - p.kf * ifd);
        let efd = p.kp * p.ka * va;
        let l = m.layout();
        let mut v = local(&own, &at);
        v[l.at[VR]] = p.ka * va;
        let n = l.n_states;
        (v[n], v[n + 1]) = (p.kp, efd);
        let r = own_residual(&m, &v);
        assert!(r.iter().all(|r| r.abs() < 1e-12), "{r:?}");
        assert!((efd - 2.0 - p.kp * p.ka * p.kpa * p.kpr * 0.01).abs() < 1e-12, "the step moved Efd by the loop gain");
    }

    #[test]
    fn the_integrators_remove_both_errors_at_rest() {
        // A rest point needs dxR/dt = KIR·e = 0 and dxA/dt = KIA(IFDREF − xF) = 0: V_ref = Vm
        // and IFDREF = KF·ifd whatever the load (zero steady-state error, eqs. 3, 5). Off it,
        // the integrators move at their gains times the errors.
        let at = start(2.5, 0.98, 2.4);
        let (m, own) = St8c::init(data(), at).expect("init");
        assert_eq!(m.vref, 0.98);
        let l = m.layout();
        let mut v = local(&own, &at);
        v[l.at[VM]] = 0.97;
        let r = own_residual(&m, &v);
        assert!((r[l.at[XR]] - 5.0 * 0.01).abs() < 1e-12);
        // e = 0.01 raises IFDREF by KPR·e = 0.05 above xF: the field integrator moves at KIA·0.05.
        assert!((r[l.at[XA]] - 0.1 * 0.05).abs() < 1e-12, "{r:?}");
    }

    #[test]
    fn a_clamped_voltage_regulator_holds_its_integrator() {
        let p = St8cParams { vpimax: 1.3, ..data() };
        let at = start(2.5, 0.98, 2.4);
        let (mut m, own) = St8c::init(p, at).expect("init");
        let l = m.layout();
        let mut v = local(&own, &at);
        m.vref += 0.2; // KPR·0.2 + 1.2 = 2.2 > VPIMAX
        let mut g = [0.0; 9];
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "{g:?}");
        assert_eq!(m.cross(0, &mut v), "IFDREF free → at its maximum");
        let r = own_residual(&m, &v);
        assert_eq!(r[l.at[XR]], 0.0, "held");
        let (e_a, _) = m.inner(&v);
        assert!((e_a - (1.3 - 1.2)).abs() < 1e-12, "the field regulator sees VPIMAX − xF");
        assert_eq!(m.mode(), "IFDREF at VPIMAX");
        m.vref -= 0.4;
        m.guards(&v, &mut g);
        assert!(g[0] < 0.0, "the free sum is back inside: {g:?}");
        assert_eq!(m.cross(0, &mut v), "IFDREF at its maximum → free");
    }

    #[test]
    fn without_proportional_gain_the_bound_is_left_when_the_input_turns() {
        let p = St8cParams { kpa: 0.0, vamax: 1.0, ..data() };
        let at = start(2.5, 0.98, 2.4);
        let (mut m, own) = St8c::init(p, at).expect("init");
        let mut v = local(&own, &at);
        let xa = m.layout().at[XA];
        v[xa] = 1.0 + 1e-9;
        assert_eq!(m.cross(2, &mut v), "VA free → at its maximum");
        assert_eq!(v[xa], 1.0, "snapped onto VAMAX");
        let mut g = [0.0; 9];
        m.vref += 0.01;
        m.guards(&v, &mut g);
        assert!(g[2] > 0.0, "the error still pushes up: {g:?}");
        m.vref -= 0.02;
        m.guards(&v, &mut g);
        assert!(g[2] < 0.0, "the error turned: {g:?}");
    }

    #[test]
    fn the_bridge_is_a_non_windup_lag() {
        // TA dVR/dt = KA·VA − VR with VR ∈ [VRMIN, VRMAX]: at VRMAX the state is held (rate 0)
        // while KA·VA > VRMAX, and leaves when the free rate turns negative (eq. 6).
        let p = St8cParams { vrmax: 0.7, ..data() };
        let at = start(2.5, 0.98, 2.4);
        let (mut m, own) = St8c::init(p, at).expect("init");
        let l = m.layout();
        let mut v = local(&own, &at);
        v[l.at[XA]] += 0.5; // KA·VA ≈ 1.35·(0.48 + 0.5) > 0.7
        v[l.at[VR]] = 0.7 + 1e-9;
        let mut g = [0.0; 9];
        m.guards(&v, &mut g);
        assert!(g[4] < 0.0, "{g:?}");
        assert_eq!(m.cross(4, &mut v), "VR free → at its maximum");
        assert_eq!(v[l.at[VR]], 0.7, "snapped");
        let r = own_residual(&m, &v);
        assert_eq!(r[l.at[VR]], 0.0);
        let n = l.n_states;
        assert!((r[n + 1] - (v[n + 1] - v[n] * 0.7)).abs() < 1e-12, "Efd = VB·VRMAX");
        m.guards(&v, &mut g);
        assert!(g[4] > 0.0 && m.mode() == "VR at VRMAX", "{g:?}");
        v[l.at[XA]] -= 0.8;
        m.guards(&v, &mut g);
        assert!(g[4] < 0.0, "the free rate turned inwards: {g:?}");
        // With TA = 0 the bridge is a windup clamp of KA·VA.
        let p = St8cParams { vrmax: 0.7, ta: 0.0, ..data() };
        let (mut m, own) = St8c::init(p, at).expect("init");
        let mut v = local(&own, &at);
        v[m.layout().at[XA]] += 0.5;
        m.guards(&v, &mut g);
        assert!(g[4] < 0.0, "{g:?}");
        assert_eq!(m.cross(4, &mut v), "VR free → at its maximum");
        let r = own_residual(&m, &v);
        assert!((r[m.layout().at[VR]] - (v[m.layout().at[VR]] - 0.7)).abs() < 1e-12);
    }

    #[test]
    fn the_source_follows_the_rectifier_and_its_ceiling() {
        // VB = KP·FEX(KC1·ifd/KP): KC1·ifd/KP = 0.1·20/4 = 0.5 is FEX's second branch,
        // VB = √(0.75·KP² − (KC1·ifd)²) (eq. 7); as ifd rises past 0.75·KP/KC1 = 30 the branch
        // changes.
        let at = start(1.0, 1.0, 20.0);
        let (mut m, own) = St8c::init(data(), at).expect("init");
        assert_eq!(m.mode.fex, Fex::Mode2);
        let n = m.layout().n_states;
        assert!((own[n] - (0.75f64 * 16.0 - 4.0).sqrt()).abs() < 1e-12);
        let mut v = local(&own, &at);
        v[IN_IFD] = 30.0 + 1e-6;
        let mut g = [0.0; 9];
        m.guards(&v, &mut g);
        assert!(g[8] < 0.0, "{g:?}");
        assert_eq!(m.cross(8, &mut v), "FEX 0.433 < I_N < 0.75 → 0.75 ≤ I_N ≤ 1");
        // The ceiling: VB1MAX below the source's voltage holds VB there from the start.
        let (m, own) = St8c::init(St8cParams { vb1max: 3.0, ..data() }, start(1.5, 1.0, 1.5)).expect("init");
        assert_eq!((m.mode.vb, own[m.layout().n_states]), (Limit::AtMax, 3.0));
        assert_eq!(m.mode(), "VB at VB1MAX");
    }

    #[test]
    fn init_refuses_what_cannot_start_or_is_not_built() {
        let at = start(2.5, 0.98, 2.4);
        for (name, p) in [
            ("OEL", St8cParams { oel: 1.0, ..data() }),
            ("UEL", St8cParams { uel: 2.0, ..data() }),
            ("SCL", St8cParams { scl: 1.0, ..data() }),
            ("SW1", St8cParams { sw1: 1.0, ..data() }),
            ("KI2", St8cParams { ki2: 0.5, ..data() }),
        ] {
            let e = St8c::init(p, at).expect_err(name);
            assert_eq!(e.param, name);
            assert!(e.what.contains(&format!("set {name} = 0")), "{}", e.what);
        }
        let e = St8c::init(St8cParams { vrmax: 0.5, ..data() }, at).expect_err("VR0 above VRMAX");
        assert_eq!(e.param, "VRMAX");
        let e = St8c::init(St8cParams { vamax: 0.4, ..data() }, at).expect_err("VA0 above VAMAX");
        assert_eq!(e.param, "VAMAX");
        let e = St8c::init(St8cParams { vpimax: 1.0, ..data() }, at).expect_err("IFDREF0 above VPIMAX");
        assert_eq!(e.param, "VPIMAX");
        let e = St8c::init(St8cParams { kc1: 4.0, ..data() }, at).expect_err("no rectified voltage");
        assert_eq!(e.param, "KC1");
        let e = St8c::init(St8cParams { kir: 0.0, kpr: 0.0, ..data() }, at).expect_err("no voltage regulator gain");
        assert_eq!(e.param, "KPR");
        let e = St8c::init(St8cParams { kia: 0.0, kpa: 0.0, ..data() }, at).expect_err("no field regulator gain");
        assert_eq!(e.param, "KPA");
        let e = St8c::init(St8cParams { ka: 0.0, ..data() }, at).expect_err("no bridge gain");
        assert_eq!(e.param, "KA");
        let e = St8c::init(St8cParams { kp: 0.0, ..data() }, at).expect_err("no source");
        assert_eq!(e.param, "KP");
    }

    #[test]
    fn set_refuses_to_change_the_layout() {
        let (mut m, _) = St8c::init(data(), start(2.5, 0.98, 2.4)).expect("init");
        assert!(!m.set(4, 0.0) && !m.set(6, 0.0) && !m.set(10, 0.0) && !m.set(14, 0.0) && !m.set(18, 0.0));
        assert!(!m.set(0, 1.0) && !m.set(3, 1.0) && !m.set(26, 1.0), "a limiter place, SW1, KI2");
        assert!(m.set(5, 6.0) && m.get(5) == Some(6.0) && m.set(VREF, 1.1) && m.get(VREF) == Some(1.1));
    }
}
