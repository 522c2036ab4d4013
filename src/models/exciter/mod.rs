//! What the exciters share (reference models.md §5): the saturation curve of a DC exciter or
//! an alternator through two general points (§4.3), the lead–lag block with its zero-time-
//! constant bypass (§0.3), and the error an exciter returns when it cannot start at the
//! machine's field voltage; and in `dc.rs` the DC commutator exciter core that IEEET1, EXDC2
//! and IEEEX1 are variants of.
//!
//! Every exciter owns a variable `Efd` (the machine's field voltage on the `XadIfd` base) and
//! reads the machine's terminal voltage magnitude `vt`; the AC (rotating-rectifier) types also read the field current
//! `ifd` (`XadIfd`) and the DC types may read the speed deviation `dw`. Its reference `V_ref`
//! is set at initialisation and sits at parameter index "catalogue length" for [`super::Model::set`].
//!
//! **Stabiliser input.** An exciter of a generator with a stabiliser reads its output as one
//! more input, the last one, `vs` (PSS/E's VOTHSG), and adds it at its voltage summing junction
//! ([`Vothsg`]); an exciter without one has no such input and `V_S = 0` exactly (the input
//! list, and so the DAE, is that of an exciter that never had one).
//!
//! **Compensated voltage.** An exciter of a generator with a voltage compensator (IEEEVC)
//! reads its output `VC` as one more input after those, `vc` ([`Ecomp`]), and regulates it
//! where it would regulate the terminal voltage (the transducer's or the summing junction's
//! input); `vt` stays the terminal voltage where the exciter uses it as a supply (a source
//! voltage such as ESST3A's `VE`, a bus-fed ceiling such as EXST1's `vt·VRMAX`). Without a
//! compensator there is no such input and the regulated voltage is `vt` itself, so the DAE is
//! that of an exciter that never had one. The inputs are written with [`inputs!`].

pub mod dc;
pub mod rectifier;

use super::machine::Saturation;
use super::nonwindup::{Limit, clamp_guards};
use super::{Scalar, magnitude};

/// Why an exciter cannot start at the machine's field voltage (models.md §0.4 step 4).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{what}")]
pub struct ExciterInitError {
    /// What is wrong, with the values (`VR0 = 7.2 outside [VRMIN, VRMAX] = [-5, 5]`).
    pub what: String,
    /// Catalogue name of the parameter to change.
    pub param: &'static str,
}

impl ExciterInitError {
    /// `value` (the initial `quantity`) outside `[lo, hi]`; names the bound it passes.
    pub fn outside(
        quantity: &str,
        value: f64,
        (lo_name, lo): (&'static str, f64),
        (hi_name, hi): (&'static str, f64),
    ) -> Self {
        ExciterInitError {
            what: format!("{quantity} = {value:.4} outside [{lo_name}, {hi_name}] = [{lo}, {hi}]"),
            param: if value > hi { hi_name } else { lo_name },
        }
    }

    /// Checks `value ∈ [lo, hi]`.
    pub fn check(quantity: &str, value: f64, lo: (&'static str, f64), hi: (&'static str, f64)) -> Result<(), Self> {
        if (lo.1..=hi.1).contains(&value) { Ok(()) } else { Err(Self::outside(quantity, value, lo, hi)) }
    }
}

impl From<ExciterInitError> for super::spec::InitError {
    fn from(e: ExciterInitError) -> Self {
        super::spec::InitError::OutsideLimits { param: e.param, reason: e.what }
    }
}

/// The PSS/E quadratic saturation through `(E1, SE1)` and `(E2, SE2)` (models.md §4.3, general
/// points): `Se(x) = B(x − A)²/x` for `x > A`. `E1·SE1 = 0` or `E2·SE2 = 0` means no saturation
/// (PSS/E; fitting through a zero would give a large spurious curve, §5.4). `SE1` and `SE2`
/// are the names of the two factors for the error.
pub fn saturation_through(e1: f64, s1: f64, e2: f64, s2: f64) -> Result<Saturation, ExciterInitError> {
    if e1 * s1 == 0.0 || e2 * s2 == 0.0 {
        return Ok(Saturation::knee(0.0, 0.0));
    }
    let bad = |why: &str| ExciterInitError {
        what: format!("saturation points (E1, SE1) = ({e1}, {s1}) and (E2, SE2) = ({e2}, {s2}) {why}"),
        param: "SE2",
    };
    if e1 == e2 || e1 * s1 / (e2 * s2) <= 0.0 {
        return Err(bad("do not define a curve"));
    }
    let a = (e1 * s1 / (e2 * s2)).sqrt();
    if a == 1.0 {
        return Err(bad("give a constant saturation (E1·SE1 = E2·SE2)"));
    }
    let knee = e2 - (e1 - e2) / (a - 1.0);
    if knee >= e1.min(e2) {
        return Err(bad("put the knee above a point (SE must grow with E)"));
    }
    Ok(Saturation::knee(knee, e2 * s2 * (a - 1.0).powi(2) / (e1 - e2).powi(2)))
}

/// Output of the lead–lag `(1 + sTC)/(1 + sTB)` (models.md §0.3) from its input `u` and its
/// state `x` (`TB dx/dt = u − x`); bypassed (`TB = 0`), `x` is algebraic `x = u` and `y = x`.
#[inline]
pub fn lead_lag<T: Scalar>(bypassed: bool, tc: f64, tb: f64, u: T, x: T) -> T {
    if bypassed { x } else { x + (u - x) * (tc / tb) }
}

/// The compound source voltage `VE = |K̄P·V + j(KI + K̄P·XL)·I|` of ST3A and ST4B exciters, with
/// `K̄P = KP∠THETAP` (THETAP in degrees, as PSS/E enters it). `VE` depends on the magnitudes of
/// the terminal phasors and the angle between them only, so it is computed in a frame where
/// `V = vt`: `I = (Pe − jQe)/vt`.
#[inline]
pub fn compound_source<T: Scalar>(kp: f64, thetap: f64, ki: f64, xl: f64, vt: T, pe: T, qe: T) -> T {
    let th = thetap.to_radians();
    let (kr, kim) = (kp * th.cos(), kp * th.sin());
    // w = KI + K̄P·XL; VE = |K̄P·vt + j·w·I|.
    let (ir, ii) = (pe / vt, -qe / vt);
    let (wr, wi) = (ki + kr * xl, kim * xl);
    let (jwr, jwi) = (-(ir * wi + ii * wr), ir * wr - ii * wi);
    magnitude(vt * kr + jwr, vt * kim + jwi)
}

/// Guards of a non-windup PI's output clamp (IEEE 421.5 annex E; ESST4B, ST6B): free, the
/// clamp's on the unclamped sum `v`; at a bound, `v` back inside, or without a direct path
/// from the input to the output (no proportional gain) the input `u` turning inwards.
pub fn pi_guards(m: Limit, direct: bool, u: f64, v: f64, lo: f64, hi: f64) -> [f64; 2] {
    match (m, direct) {
        (Limit::AtMax, false) => [u, f64::INFINITY],
        (Limit::AtMin, false) => [-u, f64::INFINITY],
        _ => clamp_guards(m, v, lo, hi),
    }
}

/// Where an exciter reads the stabiliser output VOTHSG, if it has a stabiliser (module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Vothsg(Option<usize>);

/// The name of the stabiliser input.
pub const VS: &str = "vs";

impl Vothsg {
    /// The input at local index `at` when `present`, else none.
    pub fn new(present: bool, at: usize) -> Self {
        Vothsg(present.then_some(at))
    }

    /// True when the exciter reads a stabiliser.
    pub fn present(self) -> bool {
        self.0.is_some()
    }

    /// `u + V_S` at the summing junction; `u` itself (not `u + 0`) without a stabiliser.
    #[inline]
    pub fn add<T: Scalar>(self, u: T, v: &[T]) -> T {
        match self.0 {
            Some(k) => u + v[k],
            None => u,
        }
    }

    /// `inputs` (the exciter's without a stabiliser) or `with` (the same, then `vs`).
    pub fn inputs(self, without: &'static [&'static str], with: &'static [&'static str]) -> &'static [&'static str] {
        debug_assert!(with.len() == without.len() + 1 && with.last() == Some(&VS));
        if self.present() { with } else { without }
    }
}

/// Where an exciter reads the compensated voltage `VC`, if it has a compensator (module docs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Ecomp(Option<usize>);

/// The name of the compensated-voltage input.
pub const VC: &str = "vc";

impl Ecomp {
    /// The input right after the stabiliser's slot `vs_at` (at it when there is no stabiliser)
    /// when `present`, else none.
    pub fn after(present: bool, vs: Vothsg, vs_at: usize) -> Self {
        Ecomp(present.then_some(vs_at + usize::from(vs.present())))
    }

    /// True when the exciter reads a compensator.
    pub fn present(self) -> bool {
        self.0.is_some()
    }

    /// The regulated voltage: `vc` with a compensator, `vt` itself without one.
    #[inline]
    pub fn regulated<T: Scalar>(self, vt: T, v: &[T]) -> T {
        match self.0 {
            Some(k) => v[k],
            None => vt,
        }
    }
}

/// An exciter's input names: its own (`["vt", "ifd"]`), then `vs` with a stabiliser, then
/// `vc` with a compensator (module docs), as one static list.
macro_rules! inputs {
    ($vs:expr, $vc:expr, [$($name:literal),* $(,)?]) => {
        match ($vs.present(), $vc.present()) {
            (false, false) => &[$($name),*],
            (true, false) => &[$($name,)* "vs"],
            (false, true) => &[$($name,)* "vc"],
            (true, true) => &[$($name,)* "vs", "vc"],
        }
    };
}
pub(crate) use inputs;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vothsg_is_read_only_when_present() {
        let v = [1.0, 2.0, 0.25];
        assert_eq!(Vothsg::new(true, 2).add(1.0, &v), 1.25);
        assert_eq!(Vothsg::new(false, 2).add(1.0, &v), 1.0);
        assert_eq!(Vothsg::default().inputs(&["vt"], &["vt", "vs"]), &["vt"]);
        assert_eq!(Vothsg::new(true, 1).inputs(&["vt"], &["vt", "vs"]), &["vt", "vs"]);
    }

    #[test]
    fn the_compensated_voltage_is_read_only_when_present() {
        let v = [1.0, 2.0, 0.25, 1.05];
        let (none, vs) = (Vothsg::default(), Vothsg::new(true, 2));
        assert_eq!(Ecomp::after(false, vs, 2).regulated(2.0, &v), 2.0);
        assert_eq!(Ecomp::after(true, vs, 2).regulated(2.0, &v), 1.05);
        assert_eq!(Ecomp::after(true, none, 2).regulated(2.0, &v), 0.25);
        let names = |vs: Vothsg, vc: Ecomp| -> &'static [&'static str] { inputs!(vs, vc, ["vt", "ifd"]) };
        assert_eq!(names(none, Ecomp::default()), &["vt", "ifd"]);
        assert_eq!(names(vs, Ecomp::after(true, vs, 2)), &["vt", "ifd", "vs", "vc"]);
        assert_eq!(names(none, Ecomp::after(true, none, 2)), &["vt", "ifd", "vc"]);
    }

    #[test]
    fn saturation_passes_through_both_points() {
        // NPCC IEEEX1 data (models.md §5.5) and the AC exciter's sample data (§5.3).
        for (e1, s1, e2, s2) in [(2.0, 0.0016, 3.0, 1.73), (5.25, 0.03, 7.0, 0.1), (2.47, 0.035, 4.5, 0.47)] {
            let s = saturation_through(e1, s1, e2, s2).expect("a curve");
            assert!((s.of(e1) - s1).abs() < 1e-12, "{e1}: {}", s.of(e1));
            assert!((s.of(e2) - s2).abs() < 1e-12, "{e2}: {}", s.of(e2));
            assert!(s.a < e1 && s.b > 0.0);
        }
    }

    #[test]
    fn a_zero_point_means_no_saturation() {
        // The Kundur EXDC2 data: (0, 0) and (1, 1) (models.md §5.4).
        for (e1, s1, e2, s2) in [(0.0, 0.0, 1.0, 1.0), (2.0, 0.0, 3.0, 0.5), (0.0, 0.0, 0.0, 0.0)] {
            let s = saturation_through(e1, s1, e2, s2).expect("none");
            assert_eq!(s.of(2.5f64), 0.0);
        }
    }

    #[test]
    fn points_that_define_no_curve_are_refused() {
        assert!(saturation_through(2.0, 0.5, 2.0, 0.7).is_err(), "same E");
        assert!(saturation_through(2.0, 0.5, 4.0, 0.25).is_err(), "E·SE equal");
        let e = saturation_through(3.0, 0.5, 4.0, 0.3).expect_err("falling");
        assert_eq!(e.param, "SE2");
    }

    #[test]
    fn outside_names_the_bound_it_passes() {
        let e = ExciterInitError::check("VR0", 7.0, ("VRMIN", -5.0), ("VRMAX", 5.0)).expect_err("above");
        assert_eq!(e.param, "VRMAX");
        assert!(e.what.contains("VR0 = 7.0000"), "{}", e.what);
        let e = ExciterInitError::check("VR0", -7.0, ("VRMIN", -5.0), ("VRMAX", 5.0)).expect_err("below");
        assert_eq!(e.param, "VRMIN");
        assert!(ExciterInitError::check("VR0", 1.0, ("VRMIN", -5.0), ("VRMAX", 5.0)).is_ok());
    }

    #[test]
    fn lead_lag_is_a_gain_when_bypassed() {
        assert_eq!(lead_lag(true, 0.0, 0.0, 2.0f64, 2.0), 2.0);
        assert_eq!(lead_lag(false, 3.0, 1.0, 2.0f64, 1.0), 1.0 + 3.0);
    }
}
