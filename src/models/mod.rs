//! Dynamic models, one file each (docs/models.md holds the equations).
//!
//! Each model implements [`Model`]: it names its states, algebraic variables and inputs, and
//! writes its residual **once**, generic over the scalar type. The solver evaluates it with
//! `f64`; the Jacobian comes from the same code evaluated with dual numbers (forward-mode
//! automatic differentiation), so the two can never disagree. Limits are hybrid: a model has a
//! discrete mode, and *guards* — signed functions that stay positive while the mode is valid;
//! the solver locates a guard's zero inside the step and calls [`Model::cross`].
//!
//! Local variable layout, the same for every model: `[own states…, own algebraics…, inputs…]`.
//! The residual writes one equation per own variable: `dx/dt` for a state, `0 = g` for an
//! algebraic.

pub mod blocks;
pub mod bypass;
pub mod exciter;
pub mod machine;
pub mod nonwindup;
pub mod pickup;
#[macro_use]
pub mod registry;
pub mod spec;

use num_dual::DualNum;

/// Scalars the residuals are written over: `f64` and dual numbers.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// `|re + j·im|` with a derivative at zero (the voltage of a de-energised bus):
/// `√(re² + im² + 10⁻³⁰)`. The 10⁻³⁰ is below the rounding of the square of any magnitude
/// above 10⁻⁷, so no live result changes.
#[inline]
pub fn magnitude<T: Scalar>(re: T, im: T) -> T {
    (re * re + im * im + 1e-30).sqrt()
}

/// Converts a constant into the scalar type.
#[inline]
pub fn c<T: Scalar>(v: f64) -> T {
    T::from(v)
}

// The registry: one line per device. A model a study may name ends in `: SPEC`, its
// declaration in its own file (models/spec.rs).
registry! { $
    /// Rotor of a unit feeding its own load.
    IsolatedRotor(isolated_rotor::IsolatedRotor),
    /// Constant mechanical power or field voltage (a unit without governor or exciter).
    FixedPower(fixed_power::FixedPower),
    /// A bus of the network.
    Bus(bus::BusNode),
    /// A ZIP load.
    Load(zip_load::ZipLoad),
    /// An induction motor (single cage) with its trips.
    Motor(motor::InductionMotor),
    /// Bus frequency measurement.
    BusFrequency(bus_frequency::BusFrequency),
    /// Centre-of-inertia frequency.
    InertiaCentre(inertia_centre::InertiaCentre),
    /// A load-shedding relay (under-frequency or df/dt).
    LoadShedding(load_shedding::LoadShedding),
    /// A device that fails on purpose (solver tests).
    #[cfg(test)]
    Probe(probe::Probe),
    /// PSS/E HYGOV.
    Hygov(hygov::Hygov): SPEC,
    /// PSS/E HYGOV2 hydro turbine and governor (speed PI, governor integrator, linear turbine).
    Hygov2(hygov2::Hygov2): SPEC,
    /// Kundur's linear hydro governor and turbine.
    HydroLinear(hydro_linear::HydroLinear): SPEC,
    /// PSS/E TGOV1 steam turbine–governor.
    Tgov1(tgov1::Tgov1): SPEC,
    /// PSS/E IEEEG1 IEEE type 1 steam turbine–governor.
    Ieeeg1(ieeeg1::Ieeeg1): SPEC,
    /// PSS/E IEEEG2 IEEE type 2 hydro governor.
    Ieeeg2(ieeeg2::Ieeeg2): SPEC,
    /// PSS/E PIDGOV hydro turbine and PID governor.
    Pidgov(pidgov::Pidgov): SPEC,
    /// PSS/E WPIDHY Woodward PID hydro governor.
    Wpidhy(wpidhy::Wpidhy): SPEC,
    /// PSS/E GAST gas turbine–governor.
    Gast(gast::Gast): SPEC,
    /// PSS/E IEESGO IEEE standard steam turbine–governor.
    Ieesgo(ieesgo::Ieesgo): SPEC,
    /// PSS/E DEGOV Woodward diesel governor.
    Degov(degov::Degov): SPEC,
    /// PSS/E DEGOV1 Woodward diesel governor with droop.
    Degov1(degov1::Degov1): SPEC,
    /// PSS/E GGOV1 GE general-purpose turbine–governor.
    Ggov1(ggov1::Ggov1): SPEC,
    /// GENCLS classical machine.
    Gencls(gencls::Gencls): SPEC,
    /// GENROU round-rotor machine.
    Genrou(genrou::Genrou): SPEC,
    /// GENROE round-rotor machine, exponential saturation.
    Genroe(genroe::Genroe): SPEC,
    /// GENSAL salient-pole machine.
    Gensal(gensal::Gensal): SPEC,
    /// GENSAE salient-pole machine, exponential saturation.
    Gensae(gensae::Gensae): SPEC,
    /// A converter-interfaced source at constant power (a wind park).
    ConstantPower(constant_power::ConstantPower): SPEC,
    /// PSS/E SEXS simplified excitation system.
    Sexs(sexs::Sexs): SPEC,
    /// PSS/E ESAC1A IEEE type AC1A alternator–rectifier exciter.
    Esac1a(esac1a::Esac1a): SPEC,
    /// PSS/E EXAC1 IEEE type AC1 alternator–rectifier exciter.
    Exac1(exac1::Exac1): SPEC,
    /// PSS/E IEEET1 IEEE type 1 DC exciter.
    Ieeet1(ieeet1::Ieeet1): SPEC,
    /// PSS/E EXDC2 IEEE type DC2 exciter (bus-fed regulator).
    Exdc2(exdc2::Exdc2): SPEC,
    /// PSS/E IEEEX1 IEEE type 1 / DC1 exciter.
    Ieeex1(ieeex1::Ieeex1): SPEC,
    /// PSS/E ESDC2A IEEE type DC2A exciter (bus-fed regulator).
    Esdc2a(esdc2a::Esdc2a): SPEC,
    /// PSS/E IEEET2 IEEE type 2 DC exciter (rate feedback from the regulator).
    Ieeet2(ieeet2::Ieeet2): SPEC,
    /// PSS/E SCRX bus-fed or solid-fed static exciter.
    Scrx(scrx::Scrx): SPEC,
    /// PSS/E ESST3A IEEE type ST3A compound-source static exciter.
    Esst3a(esst3a::Esst3a): SPEC,
    /// PSS/E ESST4B IEEE type ST4B potential- or compound-source controlled-rectifier exciter.
    Esst4b(esst4b::Esst4b): SPEC,
    /// PSS/E ESST6B (ST6B) IEEE type ST6B static exciter with a PID and a field current limiter.
    St6b(st6b::St6b): SPEC,
    /// PSS/E ST8C IEEE 421.5-2016 type ST8C static exciter with a field current regulator.
    St8c(st8c::St8c): SPEC,
    /// PSS/E EXST1 IEEE type ST1 static exciter.
    Exst1(exst1::Exst1): SPEC,
    /// PSS/E ESST1A IEEE type ST1A static exciter with a field current limiter.
    Esst1a(esst1a::Esst1a): SPEC,
    /// PSS/E IEEEST IEEE standard power system stabiliser.
    Ieeest(ieeest::Ieeest): SPEC,
    /// PSS/E ST2CUT dual-input power system stabiliser with a voltage cutoff.
    St2cut(st2cut::St2cut): SPEC,
    /// PSS/E PSS2A IEEE dual-input power system stabiliser type 2A.
    Pss2a(pss2a::Pss2a): SPEC,
    /// PSS/E PSS2B IEEE dual-input power system stabiliser type 2B.
    Pss2b(pss2b::Pss2b): SPEC,
    /// IEEE 421.5-2016 PSS2C dual-input power system stabiliser type 2C (study syntax only).
    Pss2c(pss2c::Pss2c): SPEC,
    /// PSS/E STAB1 speed-input power system stabiliser.
    Stab1(stab1::Stab1): SPEC,
    /// PSS/E STAB2A power-sensitive stabiliser.
    Stab2a(stab2a::Stab2a): SPEC,
    /// PSS/E IEEEVC voltage compensator.
    Ieeevc(ieeevc::Ieeevc): SPEC,
    /// PSS/E REGCA1 renewable generator/converter interface (WECC REGC_A).
    Regca1(regca1::Regca1): SPEC,
    /// PSS/E REECB1 renewable electrical control (WECC REEC_B).
    Reecb1(reecb1::Reecb1): SPEC,
    /// PSS/E REPCA1 renewable plant controller (WECC REPC_A).
    Repca1(repca1::Repca1): SPEC,
    /// PSS/E CSVGN1 static var compensator.
    Csvgn1(csvgn1::Csvgn1): SPEC,
    /// WECC DER_A (PSS/E DERA1) aggregate distributed energy resource.
    Dera1(dera1::Dera1): SPEC,
}

/// A dynamic model.
pub trait Model {
    /// Model name as in the language (`hygov`).
    fn kind(&self) -> &'static str;
    /// Own state names, in local order.
    fn states(&self) -> &'static [&'static str];
    /// Own algebraic variable names, in local order.
    fn algebraics(&self) -> &'static [&'static str];
    /// Input names, in local order (variables owned by other devices). A model whose number of
    /// inputs depends on the instance (a bus node reads its neighbours) names the first ones
    /// and overrides [`Model::n_inputs`].
    fn inputs(&self) -> &'static [&'static str];
    /// Number of inputs.
    fn n_inputs(&self) -> usize {
        self.inputs().len()
    }
    /// Number of injections: outputs the residual writes after its own equations, each added
    /// to another variable's equation row (a machine's current into its bus's balance).
    fn n_injections(&self) -> usize {
        0
    }
    /// One line per own variable saying which equation it carries (for failure reports).
    fn equations(&self) -> &'static [&'static str];
    /// The residual: `out[i] = dx_i/dt` for own states, `out[j] = g_j` for own algebraics,
    /// then the injections.
    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]);
    /// Number of guard functions (fixed for the model, whatever its mode).
    fn n_guards(&self) -> usize {
        0
    }
    /// Guards of the current mode; `out[k] > 0` while the mode stays valid. Unused slots are
    /// `+∞`.
    fn guards(&self, _v: &[f64], _out: &mut [f64]) {}
    /// Guard `k` reached zero: switch mode. May reset own states in `v` (e.g. snap a state onto
    /// the limit it reached). Returns a short description for the event log.
    fn cross(&mut self, _k: usize, _v: &mut [f64]) -> String {
        String::new()
    }
    /// The current mode, for logs and failure reports.
    fn mode(&self) -> &'static str {
        "normal"
    }
    /// True once protection stage `k` (the stage whose guard is `k`) has operated: a relay's
    /// stage shed its load, a motor's trip opened its breaker. The solver compares it before
    /// and after a crossing to log the operation.
    fn operated(&self, _k: usize) -> bool {
        false
    }
    /// Sets a parameter by index (the model's documented order); returns false when the
    /// index does not exist.
    fn set(&mut self, param: usize, value: f64) -> bool;
    /// Reads a parameter by index.
    fn get(&self, param: usize) -> Option<f64>;
    /// A dead time in the model, if any: the solver keeps the history of the own variable
    /// `var` and, before every solve for time `t`, sets parameter `param` to its value at
    /// `t − delay` (models.md §3.1; the residual stays free of memory).
    fn dead_time(&self) -> Option<DeadTime> {
        None
    }
    /// Pairs of own variables (local indices) that are the real and imaginary parts of a
    /// phasor in the network's synchronous frame. Off nominal frequency they turn at the
    /// frequency deviation; the solver's predictor extrapolates them in polar form
    /// (docs/solver.md, "One step").
    fn phasors(&self) -> &'static [(usize, usize)] {
        &[]
    }
}

/// A delayed signal (see [`Model::dead_time`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeadTime {
    /// Local index of the own variable whose history is kept.
    pub var: usize,
    /// Parameter that receives the delayed value.
    pub param: usize,
    /// The delay, s (at least the step: within a step the delayed value is known).
    pub delay: f64,
}

impl Device {
    /// See [`Model::kind`].
    pub fn kind(&self) -> &'static str {
        dispatch!(self, d => d.kind())
    }
    /// See [`Model::states`].
    pub fn states(&self) -> &'static [&'static str] {
        dispatch!(self, d => d.states())
    }
    /// See [`Model::algebraics`].
    pub fn algebraics(&self) -> &'static [&'static str] {
        dispatch!(self, d => d.algebraics())
    }
    /// See [`Model::inputs`].
    pub fn inputs(&self) -> &'static [&'static str] {
        dispatch!(self, d => d.inputs())
    }
    /// See [`Model::equations`].
    pub fn equations(&self) -> &'static [&'static str] {
        dispatch!(self, d => d.equations())
    }
    /// See [`Model::residual`].
    #[inline]
    pub fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        dispatch!(self, d => d.residual(v, out));
    }
    /// See [`Model::n_guards`].
    pub fn n_guards(&self) -> usize {
        dispatch!(self, d => d.n_guards())
    }
    /// See [`Model::guards`].
    pub fn guards(&self, v: &[f64], out: &mut [f64]) {
        dispatch!(self, d => d.guards(v, out));
    }
    /// See [`Model::cross`].
    pub fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        dispatch!(self, d => d.cross(k, v))
    }
    /// See [`Model::operated`].
    pub fn operated(&self, k: usize) -> bool {
        dispatch!(self, d => d.operated(k))
    }
    /// See [`Model::mode`].
    pub fn mode(&self) -> &'static str {
        dispatch!(self, d => d.mode())
    }
    /// See [`Model::set`].
    pub fn set(&mut self, param: usize, value: f64) -> bool {
        dispatch!(self, d => d.set(param, value))
    }
    /// See [`Model::get`].
    pub fn get(&self, param: usize) -> Option<f64> {
        dispatch!(self, d => d.get(param))
    }
    /// See [`Model::n_inputs`].
    pub fn n_inputs(&self) -> usize {
        dispatch!(self, d => d.n_inputs())
    }
    /// See [`Model::n_injections`].
    pub fn n_injections(&self) -> usize {
        dispatch!(self, d => d.n_injections())
    }
    /// See [`Model::dead_time`].
    pub fn dead_time(&self) -> Option<DeadTime> {
        dispatch!(self, d => d.dead_time())
    }
    /// See [`Model::phasors`].
    pub fn phasors(&self) -> &'static [(usize, usize)] {
        dispatch!(self, d => d.phasors())
    }
    /// Number of own variables (states + algebraics).
    pub fn n_own(&self) -> usize {
        self.states().len() + self.algebraics().len()
    }
    /// Length of the local vector.
    pub fn n_local(&self) -> usize {
        self.n_own() + self.n_inputs()
    }
    /// Number of outputs of the residual (own equations, then injections).
    pub fn n_out(&self) -> usize {
        self.n_own() + self.n_injections()
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Shared checks for every model: the dual-number Jacobian against central differences.

    use super::{Device, Model};
    use num_dual::Dual64;

    /// Max |J_ad − J_fd| / (1 + |J_fd|) at `v`, for any model.
    pub fn model_jacobian_mismatch<M: Model>(d: &M, v: &[f64]) -> f64 {
        let own = d.states().len() + d.algebraics().len();
        let m = own + d.n_injections();
        let n = own + d.n_inputs();
        let mut worst: f64 = 0.0;
        for k in 0..n {
            let vd: Vec<Dual64> = (0..n).map(|j| Dual64::new(v[j], if j == k { 1.0 } else { 0.0 })).collect();
            let mut outd = vec![Dual64::from(0.0); m];
            d.residual(&vd, &mut outd);
            let h = 1e-6 * (1.0 + v[k].abs());
            let (mut vp, mut vm) = (v.to_vec(), v.to_vec());
            vp[k] += h;
            vm[k] -= h;
            let (mut fp, mut fm) = (vec![0.0; m], vec![0.0; m]);
            d.residual(&vp, &mut fp);
            d.residual(&vm, &mut fm);
            for i in 0..m {
                let fd = (fp[i] - fm[i]) / (2.0 * h);
                worst = worst.max((outd[i].eps - fd).abs() / (1.0 + fd.abs()));
            }
        }
        worst
    }

    /// The own equations' residual of a model at `v` (injections left out).
    pub fn own_residual<M: Model>(d: &M, v: &[f64]) -> Vec<f64> {
        let mut out = vec![f64::NAN; d.states().len() + d.algebraics().len() + d.n_injections()];
        d.residual(v, &mut out);
        out.truncate(d.states().len() + d.algebraics().len());
        out
    }

    /// The linearised model's transfer function at a real `s`, from input `input` (local index)
    /// to own variable `output` (local index), around `v`: `s·x = f_x x + f_y y + f_u u`,
    /// `0 = g_x x + g_y y + g_u u`, solved for `(x, y)` per unit `u` (the Jacobian by dual numbers,
    /// dense elimination with partial pivoting). For checks against closed-form transfer
    /// functions.
    pub fn transfer_at<M: Model>(d: &M, v: &[f64], input: usize, output: usize, s: f64) -> f64 {
        let ns = d.states().len();
        let own = ns + d.algebraics().len();
        let m = own + d.n_injections();
        let n = own + d.n_inputs();
        let column = |k: usize| {
            let vd: Vec<Dual64> = (0..n).map(|j| Dual64::new(v[j], if j == k { 1.0 } else { 0.0 })).collect();
            let mut outd = vec![Dual64::from(0.0); m];
            d.residual(&vd, &mut outd);
            outd[..own].iter().map(|o| o.eps).collect::<Vec<f64>>()
        };
        // Rows: s·x_i − f_i(x, y) = f_u·u for states, g_i = −g_u·u for algebraics.
        let cols: Vec<Vec<f64>> = (0..own).map(column).collect();
        let b = column(input);
        let mut a: Vec<Vec<f64>> = (0..own)
            .map(|i| {
                let mut row: Vec<f64> = cols
                    .iter()
                    .enumerate()
                    .map(|(k, col)| if i < ns { f64::from(u8::from(i == k)) * s - col[i] } else { col[i] })
                    .collect();
                row.push(if i < ns { b[i] } else { -b[i] });
                row
            })
            .collect();
        for c in 0..own {
            let p = (c..own).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap_or(c);
            a.swap(c, p);
            let pivot = a[c].clone();
            for (r, row) in a.iter_mut().enumerate() {
                if r != c {
                    let f = row[c] / pivot[c];
                    row[c..].iter_mut().zip(&pivot[c..]).for_each(|(x, p)| *x -= f * p);
                }
            }
        }
        a[output][own] / a[output][output]
    }

    /// [`model_jacobian_mismatch`] for a device.
    pub fn jacobian_mismatch(d: &Device, v: &[f64]) -> f64 {
        dispatch!(d, m => model_jacobian_mismatch(m, v))
    }
}
