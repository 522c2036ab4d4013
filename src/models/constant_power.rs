//! A converter-interfaced source held at constant power: the seed's wind park (reference
//! models.md §9.1), and, with the optional parameters, a park or battery with fast frequency
//! response (REPCA1's droop path) and synthetic inertia. It is the machine of its generator, as
//! PSS/E puts a converter model where a synchronous machine would be.
//!
//! ```text
//! I = (P − jQ)·V/|V| · k,   k = min(1/max(|V|, Vbrk), Imax/|S|)        (eq. 1)
//! Tf·dxf/dt = Δf − xf                                                   (eq. 2: measurement lag)
//! ΔPf = −Dup·(xf + fdb/f0) below −fdb/f0, −Ddn·(xf − fdb/f0) above fdb/f0, else 0   (eq. 3)
//! ΔPi = −2·Hsyn·dxf/dt = −2·Hsyn·(Δf − xf)/Tf                           (eq. 4: s/(1 + sTf))
//! Pcmd = Pm + ΔPf + ΔPi                                                (eq. 5)
//! Tp·dPord/dt = Pcmd − Pord,  Pord ∈ [Pmin, Pmax] non-windup,  P = Pord  (eq. 6)
//! ```
//!
//! Above `Vbrk` the source delivers `P + jQ` (`I = (S/V)*`); below it the current keeps the
//! magnitude it has at `Vbrk`, its angle following `V` (the PQBRAK idea of §7.1, so a fault does
//! not draw unbounded current); the magnitude never exceeds `Imax`. `Pm` is the dispatched
//! power (the generator has no governor: a constant), `Q` the dispatched reactive power.
//!
//! Without a response (no `Dup`, `Ddn` or `Hsyn` above 0) `P = Pm` and the source has no states:
//! variables `dw` (always 0: no rotor), `Pe`, `vt`, inputs `Vr`, `Vi`, `Pm`. With one, `Δf` is
//! the `df` of its bus's frequency meter (pu), the states `xf`, `Pord` and the algebraic `Pcmd`
//! are added; the deadband (eq. 3) and the limit on `Pord` (eq. 6, REECA's `Pord` lag) are
//! hybrid modes.

use super::spec::{self, Build, InitError, Kind, Limits, MachineStart, ModelSpec, Started, StartedMachine, Values};
use super::nonwindup::Limit;
use super::{Device, Model, Scalar, c, magnitude};

crate::params! {
    /// Constant-power source parameters, on the generator's rating. All but `Vbrk` and `Imax`
    /// are optional; left out, the response is off (`Dup`, `Ddn`, `fdb`, `Hsyn` 0) and the power
    /// unlimited (`Pmax` +∞, `Pmin` −∞).
    pub struct ConstantPowerParams {
        vbrk: "Vbrk", PerUnit, Positive, "voltage below which the current stops rising (PQBRAK)";
        imax: "Imax", PerUnit, Positive, "largest current magnitude, on the rating";
        dup: "Dup", PerUnit, NonNegative, "up-regulation droop gain, below nominal frequency (pu power per pu frequency, REPCA1)";
        ddn: "Ddn", PerUnit, NonNegative, "down-regulation droop gain, above nominal frequency (pu power per pu frequency, REPCA1)";
        fdb: "fdb", Frequency, NonNegative, "droop deadband, either side of nominal";
        hsyn: "Hsyn", Time, NonNegative, "synthetic inertia constant, on the rating";
        tf: "Tf", Time, Positive, "frequency measurement lag (and the derivative's filter)";
        tp: "Tp", Time, Positive, "power response lag";
        pmax: "Pmax", Power, Any, "largest power (the headroom of a curtailed park or a battery)";
        pmin: "Pmin", Power, Any, "smallest power";
    }
}

/// The declaration (models/spec.rs).
pub const SPEC: ModelSpec = ModelSpec {
    name: "constant_power",
    dyr: &[],
    dyr_icons: &[],
    kind: Kind::Machine,
    params: ConstantPowerParams::SPECS,
    optional: &["Dup", "Ddn", "fdb", "Hsyn", "Tf", "Tp", "Pmax", "Pmin"],
    one_of: None,
    limits: &[Limits { lo: "Pmin", hi: "Pmax", zero_hi_computed: false }],
    variables: &["xf", "Pord", "dw", "Pe", "vt", "Pcmd"],
    channels: &[],
    source_reactance: None,
    grid_following: true,
    reference: None,
    doc: "docs/models.md, Constant-power source",
    build: Build::Machine(build),
};
const _: () = spec::check(&SPEC);

/// Index of `connected` for [`Model::set`] (1 in service, 0 tripped).
pub const CONNECTED: usize = ConstantPowerParams::COUNT;

const TOO_MUCH_CURRENT: InitError = InitError::Parameters {
    param: "Imax",
    message: "the dispatched power needs more current than Imax at the power-flow voltage",
    help: "raise Imax (pu of the rating), raise the rating, or dispatch less power",
};

/// What a parameter left out stands for (see [`ConstantPowerParams`]): no response, no limit.
/// `Tf` and `Tp` have no default (a response needs them written) and stand at 0, unused,
/// without one; `Vbrk` and `Imax` are required.
fn filled(values: Values<'_>) -> Result<ConstantPowerParams, InitError> {
    let default = |name: &str| match name {
        "Vbrk" | "Imax" => None,
        "Pmax" => Some(f64::INFINITY),
        "Pmin" => Some(f64::NEG_INFINITY),
        _ => Some(0.0),
    };
    let missing = || InitError::Internal("constant_power: Vbrk or Imax is missing".into());
    let v: Vec<f64> = values
        .iter()
        .zip(ConstantPowerParams::SPECS)
        .map(|(v, spec)| v.or_else(|| default(spec.name)).ok_or_else(missing))
        .collect::<Result<_, _>>()?;
    ConstantPowerParams::from_slice(&v).ok_or_else(|| InitError::Internal("constant_power: parameter count".into()))
}

/// `Pm0` outside `[Pmin, Pmax]`: the source cannot start at its dispatch.
fn outside_limits(p: &ConstantPowerParams, pm0: f64) -> Option<InitError> {
    let (param, side, bound) = if pm0 > p.pmax {
        ("Pmax", "above", p.pmax)
    } else if pm0 < p.pmin {
        ("Pmin", "below", p.pmin)
    } else {
        return None;
    };
    let reason = format!("the dispatched power P = {pm0:.4} pu of the rating is {side} {param} = {bound} pu");
    Some(InitError::OutsideLimits { param, reason })
}

fn build(values: Values<'_>, at: MachineStart) -> Result<StartedMachine, InitError> {
    let p = filled(values)?;
    let v0 = at.v0.norm();
    if at.s0.norm() / v0.max(p.vbrk) > p.imax * (1.0 + 1e-9) {
        return Err(TOO_MUCH_CURRENT);
    }
    if let Some(e) = outside_limits(&p, at.s0.re) {
        return Err(e);
    }
    let response = Response::of(&p, at.wb / std::f64::consts::TAU)?;
    let source = ConstantPower { p, q: at.s0.im, base_ratio: at.base_ratio, connected: true, response };
    // At rest: Δf = 0, so xf = 0 and Pord = Pcmd = Pm0 (eq. 2–6 with zero derivatives).
    let pm0 = at.s0.re;
    let own = match response {
        None => vec![0.0, pm0, v0],
        Some(_) => vec![0.0, pm0, 0.0, pm0, v0, pm0],
    };
    let note = response.map_or_else(String::new, |_| describe(&p));
    let started = Started { device: Device::ConstantPower(source), own, note };
    Ok(StartedMachine { started, pm0, efd0: None, inertia: 0.0, connected: CONNECTED })
}

/// The response in words, for the run's notes.
fn describe(p: &ConstantPowerParams) -> String {
    let limit = |x: f64| if x.is_finite() { format!("{x} pu") } else { "none".into() };
    format!(
        "frequency response: Dup {}, Ddn {}, fdb {} Hz, Hsyn {} s, Tf {} s, Tp {} s, Pmax {}, Pmin {}",
        p.dup,
        p.ddn,
        p.fdb,
        p.hsyn,
        p.tf,
        p.tp,
        limit(p.pmax),
        limit(p.pmin)
    )
}

/// Where the filtered frequency is against the deadband (eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// `|xf| ≤ fdb/f0`: no droop.
    Inside,
    /// `xf < −fdb/f0`: up-regulation, gain `Dup`.
    Below,
    /// `xf > fdb/f0`: down-regulation, gain `Ddn`.
    Above,
}

/// The frequency response of a source that has one: the deadband in pu and the two modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Response {
    /// `fdb/f0`, pu.
    pub band_pu: f64,
    /// Deadband mode.
    pub band: Band,
    /// Where `Pord` is against `[Pmin, Pmax]`.
    pub limit: Limit,
}

impl Response {
    /// The response of `p` at nominal frequency `f0` (Hz), if a gain is above 0; refuses one
    /// without its time constants.
    fn of(p: &ConstantPowerParams, f0: f64) -> Result<Option<Response>, InitError> {
        if p.dup == 0.0 && p.ddn == 0.0 && p.hsyn == 0.0 {
            return Ok(None);
        }
        // Point at the gain that asked for the response.
        let param = [("Hsyn", p.hsyn), ("Dup", p.dup), ("Ddn", p.ddn)].iter().find(|g| g.1 > 0.0).map_or("Hsyn", |g| g.0);
        if p.tf == 0.0 {
            let message = "a frequency response (Dup, Ddn or Hsyn above 0) needs its measurement lag Tf";
            return Err(InitError::Parameters { param, message, help: "write Tf (s), e.g. `Tf 0.05 s`" });
        }
        if p.tp == 0.0 {
            let message = "a frequency response (Dup, Ddn or Hsyn above 0) needs its power lag Tp";
            return Err(InitError::Parameters { param, message, help: "write Tp (s), e.g. `Tp 0.1 s`" });
        }
        Ok(Some(Response { band_pu: p.fdb / f0, band: Band::Inside, limit: Limit::Free }))
    }
}

/// A constant-power source.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstantPower {
    /// Its parameters.
    pub p: ConstantPowerParams,
    /// Reactive power delivered, pu on the rating.
    pub q: f64,
    /// Rating over the system base.
    pub base_ratio: f64,
    /// In service (a trip opens the breaker).
    pub connected: bool,
    /// The frequency response, if it has one (it then has states and reads `df`).
    pub response: Option<Response>,
}

impl ConstantPower {
    /// The current delivered, `(Ir, Ii)` on the rating (eq. 1).
    fn current<T: Scalar>(&self, vr: T, vi: T, p: T) -> (T, T) {
        let vm = magnitude(vr, vi);
        let s = (p * p + self.q * self.q).sqrt();
        let by_voltage = if vm.re() >= self.p.vbrk { vm.recip() } else { c(1.0 / self.p.vbrk) };
        let k = if (s * by_voltage).re() > self.p.imax { s.recip() * self.p.imax } else { by_voltage };
        ((p * vr + vi * self.q) * k / vm, (p * vi - vr * self.q) * k / vm)
    }

    /// The droop's power (eq. 3) at filtered deviation `xf` in deadband mode `band`.
    fn droop<T: Scalar>(&self, r: &Response, xf: T) -> T {
        match r.band {
            Band::Inside => c(0.0),
            Band::Below => -(xf + r.band_pu) * self.p.dup,
            Band::Above => -(xf - r.band_pu) * self.p.ddn,
        }
    }

    /// The power command `Pm + ΔPf + ΔPi` (eq. 3–5), from `xf`, `Pm`, `Δf`.
    fn command<T: Scalar>(&self, r: &Response, xf: T, pm: T, df: T) -> T {
        pm + self.droop(r, xf) - (df - xf) * (2.0 * self.p.hsyn / self.p.tf)
    }

    /// The network interface, `[Pe, vt, Ir, Ii]` rows (eq. 1), delivering `p`.
    fn terminal<T: Scalar>(&self, [pe, vt, vr, vi, p]: [T; 5]) -> [T; 4] {
        let (ir, ii) = if self.connected { self.current(vr, vi, p) } else { (c(0.0), c(0.0)) };
        [pe - (vr * ir + vi * ii), vt - magnitude(vr, vi), ir * self.base_ratio, ii * self.base_ratio]
    }

    /// Residual with a response: `v = [xf, Pord, dw, Pe, vt, Pcmd, Vr, Vi, Pm, Δf]`.
    fn residual_with<T: Scalar>(&self, r: &Response, v: &[T], out: &mut [T]) {
        let (xf, pord, dw, pcmd, pm, df) = (v[0], v[1], v[2], v[5], v[8], v[9]);
        out[0] = (df - xf) / self.p.tf;
        out[1] = r.limit.rate((pcmd - pord) / self.p.tp);
        out[2] = dw;
        let [pe, vt, ir, ii] = self.terminal([v[3], v[4], v[6], v[7], pord]);
        (out[3], out[4]) = (pe, vt);
        out[5] = pcmd - self.command(r, xf, pm, df);
        (out[6], out[7]) = (ir, ii);
    }
}

impl Model for ConstantPower {
    fn kind(&self) -> &'static str {
        "constant_power"
    }

    fn states(&self) -> &'static [&'static str] {
        if self.response.is_some() { &["xf", "Pord"] } else { &[] }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        if self.response.is_some() { &["dw", "Pe", "vt", "Pcmd"] } else { &["dw", "Pe", "vt"] }
    }

    fn inputs(&self) -> &'static [&'static str] {
        if self.response.is_some() { &["Vr", "Vi", "Pm", "df"] } else { &["Vr", "Vi", "Pm"] }
    }

    fn n_injections(&self) -> usize {
        2
    }

    fn equations(&self) -> &'static [&'static str] {
        if self.response.is_some() {
            &[
                "Tf·dxf/dt = Δf − xf (frequency measurement, constant-power source eq. 2)",
                "Tp·dPord/dt = Pcmd − Pord, non-windup Pord ∈ [Pmin, Pmax] (power response, eq. 6)",
                "0 = dw (no rotor, models.md §9.1)",
                "0 = Pe − Re(V·I*) (terminal power, eq. 1)",
                "0 = vt − |V| (terminal voltage)",
                "0 = Pcmd − (Pm + ΔPf + ΔPi) (droop and synthetic inertia, eq. 3–5)",
            ]
        } else {
            &[
                "0 = dw (no rotor, models.md §9.1)",
                "0 = Pe − Re(V·I*) (terminal power)",
                "0 = vt − |V| (terminal voltage)",
            ]
        }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        if let Some(r) = &self.response {
            return self.residual_with(r, v, out);
        }
        let (dw, pe, vt, vr, vi, pm) = (v[0], v[1], v[2], v[3], v[4], v[5]);
        let (ir, ii) = if self.connected { self.current(vr, vi, pm) } else { (c(0.0), c(0.0)) };
        out[0] = dw;
        out[1] = pe - (vr * ir + vi * ii);
        out[2] = vt - magnitude(vr, vi);
        out[3] = ir * self.base_ratio;
        out[4] = ii * self.base_ratio;
    }

    fn n_guards(&self) -> usize {
        if self.response.is_some() { 4 } else { 0 }
    }

    /// Guards 0–1 the deadband's (Inside: `xf + b`, `b − xf`; Below: `−b − xf`; Above:
    /// `xf − b`, with `b = fdb/f0`), 2–3 the non-windup limit's on `Pord` (models/nonwindup.rs).
    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let Some(r) = &self.response else { return };
        let (xf, b, inf) = (v[0], r.band_pu, f64::INFINITY);
        let band = match r.band {
            Band::Inside => [xf + b, b - xf],
            Band::Below => [-b - xf, inf],
            Band::Above => [xf - b, inf],
        };
        let free = (v[5] - v[1]) / self.p.tp;
        let limit = r.limit.guards(v[1], free, self.p.pmin, self.p.pmax);
        out[..4].copy_from_slice(&[band[0], band[1], limit[0], limit[1]]);
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let (pmin, pmax) = (self.p.pmin, self.p.pmax);
        let Some(r) = &mut self.response else { return String::new() };
        if k < 2 {
            let from = r.band;
            r.band = match (from, k) {
                (Band::Inside, 0) => Band::Below,
                (Band::Inside, _) => Band::Above,
                _ => Band::Inside,
            };
            return format!("frequency {} → {}", band_name(from), band_name(r.band));
        }
        let from = r.limit;
        r.limit = from.cross(k - 2, &mut v[1], pmin, pmax);
        format!("power order {} → {}", limit_name(from), limit_name(r.limit))
    }

    fn mode(&self) -> &'static str {
        match self.response.map(|r| (r.band, r.limit)) {
            None | Some((Band::Inside, Limit::Free)) => "normal",
            Some((_, Limit::AtMax)) => "at Pmax",
            Some((_, Limit::AtMin)) => "at Pmin",
            Some((Band::Below | Band::Above, Limit::Free)) => "responding",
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

fn band_name(b: Band) -> &'static str {
    match b {
        Band::Inside => "inside the deadband",
        Band::Below => "below the deadband",
        Band::Above => "above the deadband",
    }
}

fn limit_name(m: Limit) -> &'static str {
    match m {
        Limit::Free => "free",
        Limit::AtMax => "at Pmax",
        Limit::AtMin => "at Pmin",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::spec::Conventions;
    use crate::models::testing::{model_jacobian_mismatch, own_residual};
    use num_complex::Complex64;

    fn plain(vbrk: f64, imax: f64) -> ConstantPowerParams {
        let off = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, f64::INFINITY, f64::NEG_INFINITY];
        let v: Vec<f64> = [vbrk, imax].into_iter().chain(off).collect();
        ConstantPowerParams::from_slice(&v).expect("10 values")
    }

    fn source() -> ConstantPower {
        ConstantPower { p: plain(0.7, 1.1), q: 0.1, base_ratio: 0.09, connected: true, response: None }
    }

    /// The power delivered at `v` with `P = 0.8`.
    fn power_at(s: &ConstantPower, v: Complex64) -> Complex64 {
        let (ir, ii) = s.current(v.re, v.im, 0.8);
        v * Complex64::new(ir, ii).conj()
    }

    /// A park with every part of the response: Dup 20, Ddn 10, fdb 0.1 Hz, Hsyn 4 s, Tf 0.1 s,
    /// Tp 0.2 s, Pmax 0.9, Pmin 0.1, written as a block's values (50 Hz).
    fn values() -> Vec<Option<f64>> {
        [0.7, 1.1, 20.0, 10.0, 0.1, 4.0, 0.1, 0.2, 0.9, 0.1].map(Some).to_vec()
    }

    fn start(pm0: f64) -> MachineStart {
        MachineStart {
            v0: Complex64::from_polar(1.01, 0.2),
            s0: Complex64::new(pm0, 0.05),
            source: (0.0, 0.0),
            base_ratio: 0.09,
            wb: std::f64::consts::TAU * 50.0,
            conventions: Conventions::Psse,
            controlled: false,
        }
    }

    fn responding(values: &[Option<f64>], pm0: f64) -> (ConstantPower, Vec<f64>) {
        let m = build(values, start(pm0)).expect("starts");
        let Device::ConstantPower(s) = m.started.device else { panic!("a constant-power source") };
        (s, m.started.own)
    }

    /// The local vector `[own…, Vr, Vi, Pm, Δf]` at the start point with the frequency at `df`.
    fn at(own: &[f64], pm: f64, df: f64) -> Vec<f64> {
        let v0 = start(pm).v0;
        own.iter().copied().chain([v0.re, v0.im, pm, df]).collect()
    }

    #[test]
    fn delivers_its_power_above_vbrk_and_a_held_current_below() {
        let s = source();
        let at = |m: f64| Complex64::from_polar(m, 0.3);
        assert!((power_at(&s, at(0.95)) - Complex64::new(0.8, 0.1)).norm() < 1e-14);
        // Below Vbrk the power falls with the voltage: the current is |S|/Vbrk (1.15 pu, so
        // with Imax above it).
        let roomy = ConstantPower { p: plain(0.7, 1.3), ..s.clone() };
        let low = power_at(&roomy, at(0.35));
        assert!((low - Complex64::new(0.8, 0.1) * (0.35 / 0.7)).norm() < 1e-14, "{low}");
        // With Imax below |S|/Vbrk the current is clamped at Imax.
        let tight = ConstantPower { p: plain(0.7, 0.9), ..s };
        let (ir, ii) = tight.current(0.6, 0.0, 0.8);
        assert!((Complex64::new(ir, ii).norm() - 0.9).abs() < 1e-14);
    }

    #[test]
    fn starts_at_rest_and_its_jacobian_is_exact() {
        let s = source();
        let v0 = Complex64::from_polar(1.01, 0.2);
        let pe = power_at(&s, v0).re;
        let v = [0.0, pe, v0.norm(), v0.re, v0.im, 0.8];
        let mut out = [f64::NAN; 5];
        s.residual(&v, &mut out);
        assert!(out[..3].iter().all(|x| x.abs() < 1e-15), "{out:?}");
        for m in [1.01, 0.5, 0.3] {
            let w = Complex64::from_polar(m, 0.2);
            assert!(model_jacobian_mismatch(&s, &[0.0, 0.5, m, w.re, w.im, 0.8]) < 1e-7, "|V| = {m}");
        }
    }

    #[test]
    fn without_a_gain_the_source_keeps_its_plain_layout() {
        // Time constants and limits alone leave the response off: no states, no `df` input.
        let mut v = values();
        (v[2], v[3], v[5]) = (Some(0.0), None, None);
        let (s, own) = responding(&v, 0.5);
        assert_eq!((s.response, s.states().len(), s.inputs(), own.len()), (None, 0, &["Vr", "Vi", "Pm"][..], 3));
        // Only the required two written: off, unlimited.
        let (s, _) = responding(&[Some(0.7), Some(1.1), None, None, None, None, None, None, None, None], 0.5);
        assert_eq!(s.p, plain(0.7, 1.1));
    }

    #[test]
    fn with_a_response_it_starts_at_rest() {
        for pm0 in [0.1, 0.5, 0.9] {
            let (s, own) = responding(&values(), pm0);
            assert_eq!((s.states(), s.inputs().len(), s.n_guards()), (&["xf", "Pord"][..], 4, 4));
            let v = at(&own, pm0, 0.0);
            let pe = own[3];
            assert!(pe > 0.0, "the power flow's Pe");
            let r = own_residual(&s, &v);
            // Pe is set by build from the dispatch; the interface rows are exact there.
            assert!(r.iter().all(|x| x.abs() < 1e-15), "P0 {pm0}: {r:?}");
        }
    }

    #[test]
    fn its_power_rows_are_the_plain_sources_at_the_same_power() {
        // With Pord = Pm the network sees exactly the plain source: the same Pe, vt and current.
        let (s, own) = responding(&values(), 0.6);
        let plain = ConstantPower { response: None, ..s.clone() };
        let v = at(&own, 0.6, -0.003);
        let mut with = [f64::NAN; 8];
        s.residual(&v, &mut with);
        let mut without = [f64::NAN; 5];
        plain.residual(&[v[2], v[3], v[4], v[6], v[7], 0.6], &mut without);
        assert_eq!([with[2], with[3], with[4], with[6], with[7]], without);
    }

    #[test]
    fn a_dispatch_outside_its_limits_or_a_response_without_its_lags_is_refused() {
        let e = build(&values(), start(0.95)).expect_err("above Pmax");
        assert!(matches!(e, InitError::OutsideLimits { param: "Pmax", .. }), "{e:?}");
        let e = build(&values(), start(0.05)).expect_err("below Pmin");
        assert!(matches!(e, InitError::OutsideLimits { param: "Pmin", .. }), "{e:?}");
        let mut v = values();
        (v[5], v[6]) = (None, None);
        let e = build(&v, start(0.5)).expect_err("no Tf");
        assert!(matches!(e, InitError::Parameters { param: "Dup", .. }), "{e:?}");
        let mut v = values();
        v[7] = None;
        let e = build(&v, start(0.5)).expect_err("no Tp");
        assert!(matches!(e, InitError::Parameters { param: "Hsyn", .. }), "{e:?}");
    }

    #[test]
    fn the_steady_state_is_the_droop_outside_the_deadband() {
        // At a held Δf the equilibrium is xf = Δf, Pord = Pcmd = Pm − D·(Δf ∓ fdb/f0): the
        // residual of the states and of Pcmd vanishes there (eq. 2–6).
        let (mut s, own) = responding(&values(), 0.5);
        let b = 0.1 / 50.0;
        for (df, band, want) in
            [(-0.004, Band::Below, 0.5 + 20.0 * (0.004 - b)), (0.003, Band::Above, 0.5 - 10.0 * (0.003 - b)), (0.001, Band::Inside, 0.5)]
        {
            s.response = s.response.map(|r| Response { band, ..r });
            let mut v = at(&own, 0.5, df);
            (v[0], v[1], v[5]) = (df, want, want);
            let r = own_residual(&s, &v);
            assert!([r[0], r[1], r[5]].iter().all(|x| x.abs() < 1e-15), "Δf {df}: {r:?}");
        }
    }

    #[test]
    fn jacobian_matches_finite_differences_in_every_mode() {
        let (s, own) = responding(&values(), 0.5);
        let mut v = at(&own, 0.5, -0.0041);
        (v[0], v[1], v[3], v[5]) = (-0.0032, 0.57, 0.55, 0.61);
        for band in [Band::Inside, Band::Below, Band::Above] {
            for limit in [Limit::Free, Limit::AtMax, Limit::AtMin] {
                let m = ConstantPower { response: Some(Response { band, limit, band_pu: 0.002 }), ..s.clone() };
                let err = model_jacobian_mismatch(&m, &v);
                assert!(err < 1e-8, "{band:?}, {limit:?}: {err}");
            }
        }
    }

    #[test]
    fn guards_leave_the_deadband_and_hold_the_order_at_pmax() {
        let (mut s, own) = responding(&values(), 0.85);
        let mut g = [0.0; 4];
        // Δf = −0.004 pu (−0.2 Hz), filtered to −0.0025: below the 0.1 Hz deadband; the order
        // has risen past Pmax 0.9 under the command 0.85 + 20·0.0005 + 2·4·0.0015/0.1 = 0.98.
        let mut v = at(&own, 0.85, -0.004);
        (v[0], v[1], v[5]) = (-0.0025, 0.9001, 0.98);
        s.guards(&v, &mut g);
        assert!(g[0] < 0.0 && g[1] > 0.0 && g[2] < 0.0 && g[3] > 0.0, "{g:?}");
        assert_eq!(s.cross(0, &mut v), "frequency inside the deadband → below the deadband");
        assert!(own_residual(&s, &v)[5].abs() < 1e-15, "the command of eq. 3–5 below the deadband");
        assert_eq!(s.cross(2, &mut v), "power order free → at Pmax");
        assert_eq!((s.mode(), v[1]), ("at Pmax", 0.9), "snapped onto Pmax");
        assert_eq!(own_residual(&s, &v)[1], 0.0, "Pord held");
        s.guards(&v, &mut g);
        assert!(g[0] > 0.0 && g[2] > 0.0, "still below the deadband and pushing up: {g:?}");
        // Back at nominal the command is Pm again: both modes leave.
        let mut rest = at(&own, 0.85, 0.0);
        (rest[1], rest[5]) = (0.9, 0.85);
        s.guards(&rest, &mut g);
        assert!(g[0] < 0.0 && g[2] < 0.0, "{g:?}");
    }
}
