//! IR case → DAE: devices, wiring, initial values, the event schedule, the recorded
//! variables. Initialisation follows models.md §0.4: the operating point fixes the mechanical
//! power, each device sets its states from it, and a state outside its limits is an error
//! that points at the values responsible.
//!
//! This is the stage between the IR and the numerics: it reads `ir`, builds devices of
//! `models` into a `dae`, solves the power flow of a network case (`network`) and hands the
//! solver its schedule; the drivers in `study` call it for every case they run.

mod network;

use crate::dae::{Dae, DaeBuilder, DeviceId};
use crate::diagnostic::Diag;
use crate::ir::{self, ChannelKind, EventAction, SetTarget, UnitParam};
use crate::models::Device;
use crate::models::fixed_power::FixedPower;
use crate::models::isolated_rotor::{self, IsolatedRotor};
use crate::models::registry;
use crate::models::spec::{Build, Conventions, GovernorStart, InitError, ModelSpec, Values};
use crate::solver::{Action, Options, Scheduled};

/// A case ready to integrate.
#[derive(Debug, Clone)]
pub struct Compiled {
    /// The system.
    pub dae: Dae,
    /// Initial values of all variables.
    pub z0: Vec<f64>,
    /// Events, by time.
    pub schedule: Vec<Scheduled>,
    /// Variable index of each study channel, in the study's order.
    pub channels: Vec<usize>,
    /// Solver settings.
    pub options: Options,
    /// What the case uses, in words (model forms), for run reports.
    pub notes: Vec<String>,
    /// What is known before the run to make the solver fail from some time on.
    pub hazards: Vec<Hazard>,
    /// What each protection device's stages act on, for the record of its operations.
    pub protected: Vec<Protected>,
    /// The first event and the generation it takes away, for the frequency-response metrics.
    pub disturbance: Disturbance,
}

/// A protection device (a load-shedding relay, a motor's trips) and what each of its stages
/// disconnects when it operates.
#[derive(Debug, Clone, PartialEq)]
pub struct Protected {
    /// The device's name (as the event log names it).
    pub device: String,
    /// Per stage (the device's guard index): each element it disconnects, with the MW it takes
    /// off (its share of the initial power).
    pub stages: Vec<Vec<(String, f64)>>,
}

/// The power balance a case's first event upsets (docs/metrics.md, "Frequency response"): the
/// results need the megawatts lost, and for a tripped generator only the power flow knows them.
#[derive(Debug, Clone, PartialEq)]
pub struct Disturbance {
    /// Time of the first event, s; `None` when the case has none.
    pub t: Option<f64>,
    /// Generation lost at that time, MW, summed over the events at it: a tripped generator's
    /// output, a load step's increase, minus a tripped load's power. `Err` says why there is
    /// none (no event, or events that change no generation or load).
    pub p_lost_mw: Result<f64, String>,
}

impl Disturbance {
    /// Sums the power of the events at the first time an event takes power away (a fault
    /// cleared by a trip loses its MW at the trip); `power[k]` is event `k`'s MW lost, `None`
    /// for an event that changes no generation or load. `t` stays the first event's time.
    pub(crate) fn of(events: &[ir::Event], power: &[Option<f64>]) -> Self {
        let Some(first) = events.first() else {
            return Disturbance { t: None, p_lost_mw: Err("the case has no event".into()) };
        };
        let lost: Vec<(f64, f64)> = events.iter().zip(power).filter_map(|(e, p)| Some((e.t, (*p)?))).collect();
        let p_lost_mw = match lost.first() {
            Some(&(t, _)) => Ok(lost.iter().filter(|(at, _)| *at == t).map(|(_, p)| p).sum()),
            None => Err(format!(
                "no event from {} s on changes generation or load (a generator trip, a load step, a load trip or a branch trip that cuts off load does)",
                first.t
            )),
        };
        Disturbance { t: Some(first.t), p_lost_mw }
    }
}

/// A condition an event creates that no solver can get through (an island without a
/// source), found while scheduling; a failure from its time on is explained by it.
#[derive(Debug, Clone, PartialEq)]
pub struct Hazard {
    /// Time of the event, s.
    pub t: f64,
    /// The event's statement.
    pub span: crate::source::Span,
    /// What the event leaves behind (`buses B7 are left without a source`).
    pub what: String,
    /// How to change the study.
    pub help: String,
}

/// Where the unit's devices sit in the DAE.
struct UnitDevices {
    rotor: DeviceId,
    governor: DeviceId,
    has_governor: bool,
    /// Parameter index of the governor's reference: models number their parameters in
    /// catalogue order and put `nref` right after them.
    nref: usize,
    /// The governor's variables behind the `gate` and `flow` channels, if it has them.
    gate: Option<&'static str>,
    flow: Option<&'static str>,
}

/// Compiles one case of a study.
pub fn compile(study: &ir::Study, case: &ir::Case) -> Result<Compiled, Diag> {
    let compiled = match &case.config {
        ir::Config::Isolated(unit) => compile_isolated(study, case, unit),
        ir::Config::Network(net) => network::compile_network(study, case, net),
    }?;
    check_dead_times(&compiled.dae, study.step, case)?;
    Ok(compiled)
}

/// A dead time shorter than the step would need the signal at a time not yet solved for
/// (solver::delay): refused, with the way out.
fn check_dead_times(dae: &Dae, step: f64, case: &ir::Case) -> Result<(), Diag> {
    for slot in &dae.slots {
        let Some(d) = slot.device.dead_time() else { continue };
        if d.delay < step * (1.0 - 1e-9) {
            return Err(Diag::error(
                "freqstudy::out_of_range",
                format!("the dead time of {} ({} s) is shorter than the step ({step} s)", slot.name, d.delay),
            )
            .label(slot.span, "this model's TD")
            .label(case.span, "in this case")
            .help("shorten the step to at most the dead time, or set TD 0 s"));
        }
    }
    Ok(())
}

/// Compiles an isolated-unit case.
fn compile_isolated(study: &ir::Study, case: &ir::Case, unit: &ir::IsolatedUnit) -> Result<Compiled, Diag> {
    let pl0 = unit.load.v;
    let mut b = DaeBuilder::new();
    let name = unit.generator.name.clone();
    // At Δω = 0 the rotor is in equilibrium when Pm0 = PL0, the electrical power it delivers.
    let start = GovernorStart { pm0: pl0, pe0: pl0 };
    let gov = match &unit.generator.governor {
        Some(g) => governor(g, start, case, &name)?,
        None => Governor {
            device: constant(pl0, false),
            own: vec![pl0],
            span: unit.generator.span,
            note: format!("{name}: no governor, constant mechanical power"),
        },
    };
    // The governor's inputs are the rotor's variables of the same names (`dw`, and `Pe` for a
    // governor with power feedback, which the rotor then computes).
    let inputs = gov.device.inputs();
    let rotor = IsolatedRotor { tm: unit.tm.v, kd: unit.kd.v, pl: pl0, pe: inputs.contains(&"Pe") };
    let rotor_id = b.add(&name, unit.span, Device::IsolatedRotor(rotor));
    let (gov_device, gov_own, has_governor, gov_span) =
        (gov.device, gov.own, unit.generator.governor.is_some(), gov.span);
    let gov_id = b.add(&name, gov_span, gov_device);
    let pm = b.var(gov_id, "Pm").map_err(|e| internal(&e.to_string()))?;
    b.connect(rotor_id, 0, pm).map_err(|e| internal(&e.to_string()))?;
    for (k, input) in inputs.iter().enumerate() {
        let var = b.var(rotor_id, input).map_err(|e| internal(&e.to_string()))?;
        b.connect(gov_id, k, var).map_err(|e| internal(&e.to_string()))?;
    }
    let dae = b.build().map_err(|e| internal(&e.to_string()))?;
    let spec = unit.generator.governor.as_ref().and_then(|g| registry::by_name(g.params.model));
    let ids = UnitDevices {
        rotor: rotor_id,
        governor: gov_id,
        has_governor,
        nref: spec.map_or(0, |s| s.params.len()),
        gate: spec.and_then(|s| s.channel("gate")),
        flow: spec.and_then(|s| s.channel("flow")),
    };
    let mut z0 = vec![0.0; dae.len()];
    for (k, v) in gov_own.iter().enumerate() {
        let i = dae.index(crate::dae::VarRef { device: gov_id, local: k }).ok_or_else(|| internal("state"))?;
        z0[i] = *v;
    }
    if let Some(i) = dae.index_of(rotor_id, "Pe") {
        z0[i] = pl0;
    }
    let channels = study.channels.iter().map(|c| channel_index(&dae, &ids, c)).collect::<Result<Vec<_>, _>>()?;
    check_load_stays_positive(unit, &case.events)?;
    let schedule = case.events.iter().map(|e| schedule_entry(e, &ids)).collect::<Result<Vec<_>, _>>()?;
    check_settable(&dae, &case.events, &schedule)?;
    Ok(Compiled {
        dae,
        z0,
        schedule,
        channels,
        options: Options::new(study.end, study.step),
        notes: vec![gov.note],
        hazards: Vec::new(),
        protected: Vec::new(),
        disturbance: Disturbance::of(&case.events, &step_power(&case.events, unit.generator.rating_mva)),
    })
}

/// Replays an isolated unit's load through its events (in time order) and refuses a
/// `load step` that takes it below 0, the range of `load` in the text and in a `set`.
fn check_load_stays_positive(unit: &ir::IsolatedUnit, events: &[ir::Event]) -> Result<(), Diag> {
    let (mut load, mut from) = (unit.load.v, (unit.load.span, "the initial load"));
    for e in events {
        match e.action {
            EventAction::LoadStep { delta, .. } => {
                let before = load;
                load += delta;
                // A step back to exactly zero may round a hair below it.
                if load < -1e-12 * before.abs().max(delta.abs()) {
                    return Err(Diag::error(
                        "freqstudy::out_of_range",
                        format!(
                            "this load step takes the load of {} to {} pu; load must be >= 0 pu",
                            unit.generator.name,
                            rounded(load)
                        ),
                    )
                    .label(e.span, format!("{delta:+} pu on a load of {} pu", rounded(before)))
                    .label(from.0, from.1)
                    .help(format!(
                        "the load is {} pu before this step, so a step can take off at most that; make the step smaller or the load larger",
                        rounded(before)
                    )));
                }
            }
            EventAction::Set { target: SetTarget::Unit { param: UnitParam::Load, .. }, value } => {
                (load, from) = (value, (e.span, "the load set here"));
            }
            _ => {}
        }
    }
    Ok(())
}

/// A value for a message: rounded to 10⁻⁶, so that sums of steps print as written.
pub(super) fn rounded(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// An isolated unit's events' MW lost: a load step, in pu of the unit's rating.
fn step_power(events: &[ir::Event], rating_mva: f64) -> Vec<Option<f64>> {
    let step = |e: &ir::Event| match e.action {
        EventAction::LoadStep { delta, .. } => Some(delta * rating_mva),
        _ => None,
    };
    events.iter().map(step).collect()
}

/// Replays the `set` events (in time order, on copies of the devices) and refuses one that
/// sets a parameter its model cannot change during a run — one that fixes the model's
/// layout or history (a time constant to or from 0, a dead time, a form switch) — rather
/// than let the solver ignore it.
pub(super) fn check_settable(dae: &Dae, events: &[ir::Event], schedule: &[Scheduled]) -> Result<(), Diag> {
    let mut devices: Vec<Device> = dae.slots.iter().map(|s| s.device.clone()).collect();
    for (e, entry) in events.iter().zip(schedule) {
        for a in &entry.actions {
            let Action::Set { device, param, value } = *a else { continue };
            if devices.get_mut(device).is_some_and(|d| !d.set(param, value)) {
                return Err(Diag::error(
                    "freqstudy::fixed_parameter",
                    format!("`{}`: the parameter cannot change during a run", entry.label),
                )
                .label(e.span, "this event")
                .help("the parameter fixes the model's layout (a time constant to or from 0, a dead time, a switch between the model's forms); set it in a case instead"));
            }
        }
    }
    Ok(())
}

/// A governor device with its initial values.
pub(super) struct Governor {
    pub device: Device,
    /// Initial values of its states, then its algebraics, in the model's order.
    pub own: Vec<f64>,
    pub span: crate::source::Span,
    /// What the run uses, in words (printed by `run` and `eig`).
    pub note: String,
}

/// Builds and initialises the governor for the operating point `at`, through its declaration.
pub(super) fn governor(g: &ir::ModelBlock, at: GovernorStart, case: &ir::Case, name: &str) -> Result<Governor, Diag> {
    let spec = declaration(g)?;
    let Build::Governor(build) = spec.build else {
        return Err(internal(&format!("{} is not a governor", spec.name)));
    };
    let started = with_values(g, |values| build(values, at)).map_err(|e| governor_init_error(e, at.pm0, case, g))?;
    let (device, own) = own_values(started.device, started.own, spec.name)?;
    let note = if started.note.is_empty() {
        format!("{name}: {}", spec.name)
    } else {
        format!("{name}: {}, {}", spec.name, started.note)
    };
    Ok(Governor { own, device, span: g.span, note })
}

/// A constant mechanical power (`field` false) or field voltage (`field` true): the device of
/// a unit without governor or exciter.
pub(super) fn constant(value: f64, field: bool) -> Device {
    Device::FixedPower(FixedPower { p0: value, field, gate_flow: None })
}

/// A governor switched off: its mechanical power held, and a hydro governor's gate and flow.
pub(super) fn held_governor(pm0: f64, gate_flow: Option<(f64, f64)>) -> Device {
    Device::FixedPower(FixedPower { p0: pm0, field: false, gate_flow })
}

/// The declaration of a block's model.
pub(super) fn declaration(g: &ir::ModelBlock) -> Result<&'static ModelSpec, Diag> {
    registry::by_name(g.params.model).ok_or_else(|| internal(&format!("no declaration for model {}", g.params.model)))
}

/// Calls `f` with a block's values in declaration order (`None` for an optional parameter not
/// written), on the stack: sweeps compile a case thousands of times.
pub(super) fn with_values<R>(g: &ir::ModelBlock, f: impl FnOnce(Values<'_>) -> R) -> R {
    const ON_STACK: usize = 32;
    let values = &g.params.values;
    if values.len() > ON_STACK {
        let owned: Vec<Option<f64>> = values.iter().map(|v| v.map(|v| v.v)).collect();
        return f(&owned);
    }
    let mut buf = [None; ON_STACK];
    for (slot, v) in buf.iter_mut().zip(values) {
        *slot = v.map(|v| v.v);
    }
    f(&buf[..values.len()])
}

/// A device with one initial value per own variable, or an internal error.
pub(super) fn own_values(device: Device, own: Vec<f64>, model: &str) -> Result<(Device, Vec<f64>), Diag> {
    if own.len() == device.n_own() { Ok((device, own)) } else { Err(internal(&format!("{model} initial values"))) }
}

/// The models' conventions of a study's (models.md, "Conventions").
pub(super) fn conventions(c: ir::Conventions) -> Conventions {
    match c {
        ir::Conventions::Psse => Conventions::Psse,
        ir::Conventions::Andes => Conventions::Andes,
    }
}

/// A governor that cannot start at `Pm0`, as a diagnostic pointing at the values responsible.
fn governor_init_error(e: InitError, pm0: f64, case: &ir::Case, g: &ir::ModelBlock) -> Diag {
    match e {
        InitError::GateOutsideLimits { c0 } => init_error(c0, case, g),
        InitError::OutsideLimits { param, reason } => thermal_init_error(&reason, param, pm0, g),
        other => parameter_error(other, g),
    }
}

/// Values a model cannot run with, or an internal error.
pub(super) fn parameter_error(e: InitError, block: &ir::ModelBlock) -> Diag {
    match e {
        InitError::Parameters { param, message, help } => {
            let span = block.params.get(param).map_or(block.span, |v| v.span);
            Diag::error("freqstudy::out_of_range", format!("{}: {message}", block.params.model))
                .label(span, "here")
                .help(help)
        }
        InitError::OutsideLimits { reason, .. } | InitError::Internal(reason) => internal(&reason),
        InitError::GateOutsideLimits { c0 } => internal(&format!("gate c0 = {c0}")),
    }
}

/// A thermal governor that cannot start at `Pm0`: the limit it violates.
fn thermal_init_error(e: &dyn std::fmt::Display, param: &str, pm0: f64, g: &ir::ModelBlock) -> Diag {
    let mut d = Diag::error(
        "freqstudy::init_outside_limits",
        format!("the initial operating point is outside the {} limits", g.params.model.to_uppercase()),
    )
    .label(g.span, format!("the machine's initial mechanical power is Pm0 = {pm0:.4} pu: {e}"));
    if let Some(v) = g.params.get(param) {
        d = d.label(v.span, format!("{param} here"));
    }
    d.help("change the dispatch of this generator or the governor's limits (PSS/E refuses the same initial point)")
}

fn channel_index(dae: &Dae, ids: &UnitDevices, c: &ir::Channel) -> Result<usize, Diag> {
    let (device, var) = match c.kind {
        ChannelKind::Speed => (ids.rotor, "dw"),
        ChannelKind::Pm => (ids.governor, "Pm"),
        ChannelKind::Gate => (ids.governor, ids.gate.unwrap_or("")),
        ChannelKind::Flow => (ids.governor, ids.flow.unwrap_or("")),
        _ => return Err(internal("a network channel in an isolated-unit study")),
    };
    dae.index_of(device, var).ok_or_else(|| {
        Diag::error("freqstudy::not_available", format!("`{}` is not available for this unit", c.name))
            .help("gate and flow exist only for a unit with a hydro governor")
    })
}

fn schedule_entry(e: &ir::Event, ids: &UnitDevices) -> Result<Scheduled, Diag> {
    let rotor = ids.rotor.0;
    let (action, label) = match &e.action {
        EventAction::LoadStep { delta, .. } => (
            Action::Add { device: rotor, param: isolated_rotor::param::PL, delta: *delta },
            format!("load step {delta:+} pu"),
        ),
        EventAction::Set { target: SetTarget::Unit { unit, param }, value } => {
            let p = match param {
                UnitParam::Tm => isolated_rotor::param::TM,
                UnitParam::Kd => isolated_rotor::param::KD,
                UnitParam::Load => isolated_rotor::param::PL,
            };
            (Action::Set { device: rotor, param: p, value: *value }, format!("set {unit}.unit.{param:?} = {value}"))
        }
        EventAction::Set { target: SetTarget::Governor { unit, param, name }, value } => {
            if !ids.has_governor {
                return Err(internal("governor event without governor"));
            }
            let p = param.unwrap_or(ids.nref);
            (
                Action::Set { device: ids.governor.0, param: p, value: *value },
                format!("set {unit}.governor.{name} = {value}"),
            )
        }
        _ => return Err(internal("a network event in an isolated-unit study")),
    };
    Ok(Scheduled { t: e.t, actions: vec![action], label })
}

fn init_error(c0: f64, case: &ir::Case, gov: &ir::ModelBlock) -> Diag {
    let at = |n: &str| gov.params.get(n);
    let (gmin, gmax) = (at("Gmin"), at("Gmax"));
    let (lo, hi) = (gmin.map_or(f64::NAN, |v| v.v), gmax.map_or(f64::NAN, |v| v.v));
    let limit = if c0 > hi { gmax } else { gmin };
    let in_case = if case.name == crate::ir::BASE_CASE { String::new() } else { format!(" (case `{}`)", case.name) };
    let mut d = Diag::error(
        "freqstudy::init_outside_limits",
        format!("the initial operating point puts the HYGOV gate outside its limits{in_case}"),
    )
    .label(case.isolated().map_or(case.span, |u| u.load.span), format!("this load needs c0 = load/At + qNL = {c0:.4}"));
    if let Some(l) = limit {
        d = d.label(l.span, format!("outside [Gmin, Gmax] = [{lo}, {hi}]"));
    }
    d.help("lower the initial load, or change At, qNL or the gate limits (models.md §1.2, initialisation)")
}

pub(super) fn internal(what: &str) -> Diag {
    Diag::error("freqstudy::internal", format!("internal error while compiling the study: {what}"))
        .help("this is a bug in freqstudy; please report it with the study file")
}
