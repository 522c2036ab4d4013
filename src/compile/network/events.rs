//! The event timeline of a network case as parameter changes (reference models.md §10.2).
//!
//! Topology events (faults, clearing, branch trips) are replayed here, in time order, on a
//! copy of the topology; each one becomes the new values of the admittance entries it changes,
//! so the solver only ever sets numbers and the Jacobian pattern never changes.

use super::switch::{
    BUS_ENERGISED, LOAD_SCALE, METER_ENERGISED, MOTOR_CONNECTED, RELAY_BLOCKED, admittance, motor_trip, relay_setting,
};
use super::units::Unit;
use super::{Layout, admittance_rows};
use crate::compile::{Disturbance, Hazard, internal, rounded};
use crate::diagnostic::Diag;
use crate::ir::{self, Element, EventAction, Grid, RelaySetting, SetTarget};
use crate::network::powerflow::Flow;
use crate::network::{Topology, islands};
use crate::solver::{Action, Scheduled};
use num_complex::Complex64;

/// What scheduling a case's events found besides the schedule itself.
pub(super) struct Replayed {
    /// The hazard of an event that leaves no source.
    pub hazards: Vec<Hazard>,
    /// The buses each event de-energises (none where it leaves no source at all).
    pub cut_off: Vec<Vec<usize>>,
    /// The converters each event stops with those buses.
    pub stranded: Vec<Vec<usize>>,
}

/// The schedule of a case's events, and what replaying them found.
pub(super) fn schedule(
    events: &[ir::Event],
    layout: &Layout,
    grid: &Grid,
    top: &Topology,
    gens: &[ir::Generator],
) -> Result<(Vec<Scheduled>, Replayed), Diag> {
    let y = admittance_rows(grid, top, &layout.columns);
    let in_service: Vec<bool> = layout.units.iter().map(Option::is_some).collect();
    // Buses the dispatch leaves without a source start de-energised (compile/network/mod.rs).
    let dead = unfed_buses(grid, top, gens, &in_service);
    let loads = vec![LoadState::Scaled(1.0); grid.network.loads.len()];
    let mut replay = Replay { layout, grid, gens, top: top.clone(), y, in_service, dead, loads };
    let mut found = Replayed { hazards: Vec::new(), cut_off: Vec::new(), stranded: Vec::new() };
    let mut out = Vec::with_capacity(events.len());
    for e in events {
        let (mut actions, mut label) = replay.event(e)?;
        let now_dead = unfed_buses(grid, &replay.top, gens, &replay.in_service);
        let (mut cut, mut stranded) = (Vec::new(), Vec::new());
        if now_dead.len() == grid.network.buses.len() {
            if replay.dead.len() < now_dead.len() {
                let hazard = no_source_left(e, gens, &replay.in_service);
                label = format!("{label} ({})", hazard.what);
                found.hazards.push(hazard);
            }
        } else {
            cut = now_dead.iter().copied().filter(|b| !replay.dead.contains(b)).collect();
            stranded = stranded_converters(&cut, gens, &replay.in_service);
            for &g in &stranded {
                actions.extend(trip_generator(g, layout)?);
                replay.in_service[g] = false;
            }
            let stopped: Vec<&str> = stranded.iter().map(|&g| gens[g].name.as_str()).collect();
            if let Some(note) = de_energise(&cut, layout, grid, &stopped, &mut actions) {
                label = format!("{label} ({note})");
            }
        }
        found.cut_off.push(cut);
        found.stranded.push(stranded);
        replay.dead = now_dead;
        out.push(Scheduled { t: e.t, actions, label });
    }
    Ok((out, found))
}

/// The network's state as the events so far left it.
struct Replay<'a> {
    layout: &'a Layout,
    grid: &'a Grid,
    gens: &'a [ir::Generator],
    top: Topology,
    /// Admittance rows for `top`.
    y: Vec<Vec<Complex64>>,
    in_service: Vec<bool>,
    /// Buses without a source (de-energised).
    dead: Vec<usize>,
    /// Each load's scale (`LOAD_SCALE`), or the event that tripped it.
    loads: Vec<LoadState>,
}

/// A load as the events so far left it.
#[derive(Clone, Copy)]
enum LoadState {
    /// In service, its components scaled by this factor (1 at the start).
    Scaled(f64),
    /// Tripped by the event at this time, s, written here.
    Tripped(f64, crate::source::Span),
}

impl Replay<'_> {
    /// One event's parameter changes and its log text.
    fn event(&mut self, e: &ir::Event) -> Result<(Vec<Action>, String), Diag> {
        let (layout, net) = (self.layout, &self.grid.network);
        Ok(match &e.action {
            EventAction::Fault { bus, r, x } => {
                self.top.faults.push((*bus, Complex64::new(1.0, 0.0) / Complex64::new(*r, *x)));
                (self.network_change(), format!("fault at bus {}", net.buses[*bus].name))
            }
            EventAction::ClearFault { bus } => {
                self.top.faults.retain(|f| f.0 != *bus);
                (self.network_change(), format!("fault at bus {} cleared", net.buses[*bus].name))
            }
            EventAction::Trip(Element::Line(i) | Element::Transformer(i)) => {
                self.top.branch_in[*i] = false;
                let b = &net.branches[*i];
                let what = if b.transformer { "transformer" } else { "line" };
                (self.network_change(), format!("trip {what} {}", b.name))
            }
            EventAction::Trip(Element::Generator(g)) => {
                if let Some(on) = self.in_service.get_mut(*g) {
                    *on = false;
                }
                (trip_generator(*g, layout)?, format!("trip generator {}", self.gens[*g].name))
            }
            EventAction::Trip(Element::Load(i)) => {
                if let Some(state) = self.loads.get_mut(*i) {
                    *state = LoadState::Tripped(e.t, e.span);
                }
                let action = Action::Set { device: layout.loads[*i].0, param: LOAD_SCALE, value: 0.0 };
                (vec![action], format!("trip load {}", net.loads[*i].name))
            }
            EventAction::Trip(Element::Motor(i)) => {
                let device = self.running_motor(*i, e)?;
                let action = Action::Set { device: device.0, param: MOTOR_CONNECTED, value: 0.0 };
                (vec![action], format!("trip motor {}", net.motors[*i].name))
            }
            EventAction::LoadStep { load: Some(i), delta } => {
                self.live_load(*i, e)?;
                let actions = load_step(*i, *delta, layout, e)?;
                self.step_load(*i, *delta, e)?;
                (actions, format!("load step {} {delta:+} pu", net.loads[*i].name))
            }
            EventAction::Set { target, value } => self.set(target, *value, e)?,
            EventAction::LoadStep { load: None, .. } => {
                return Err(internal("an isolated-unit event in a network case"));
            }
        })
    }

    /// `set G.governor.PARAM` on a generator in service with its governor, `set R.SETTING` on
    /// a relay in service.
    fn set(&self, target: &SetTarget, value: f64, e: &ir::Event) -> Result<(Vec<Action>, String), Diag> {
        let (device, param, label) = match target {
            SetTarget::Governor { unit, param, name } => {
                let (device, reference) = self.governor(unit, e)?;
                let p = match param {
                    Some(p) => *p,
                    None => reference.ok_or_else(|| no_reference(unit, e))?,
                };
                (device, p, format!("set {unit}.governor.{name} = {value}"))
            }
            SetTarget::Exciter { unit, param, name } => {
                let (device, reference) = self.exciter(unit, e)?;
                let p = match param {
                    Some(p) => *p,
                    None => reference.ok_or_else(|| internal("an exciter without a reference"))?,
                };
                (device, p, format!("set {unit}.exciter.{name} = {value}"))
            }
            SetTarget::Relay { relay, setting } => {
                let name = &self.grid.network.relays[*relay].name;
                let device = self.layout.relays[*relay].ok_or_else(|| relay_off(name, e))?;
                (device.0, relay_setting(*setting), format!("set {name}.{} = {value}", setting_name(*setting)))
            }
            SetTarget::Motor { motor, setting } => {
                let device = self.running_motor(*motor, e)?;
                let name = &self.grid.network.motors[*motor].name;
                let trips = &ir::catalog::MOTOR_PARAMS[ir::catalog::MOTOR_PARAMS.len() - 6..];
                let what = trips.get(*setting).map_or("?", |s| s.name);
                (device.0, motor_trip(*setting), format!("set {name}.{what} = {value}"))
            }
            SetTarget::Unit { .. } => return Err(internal("an isolated-unit event in a network case")),
        };
        Ok((vec![Action::Set { device, param, value }], label))
    }

    /// Generator `name`'s index and unit, if it is in service at the event.
    fn running_unit(&self, name: &str, e: &ir::Event) -> Result<(usize, &Unit), Diag> {
        let g =
            self.gens.iter().position(|g| g.name == name).ok_or_else(|| internal("a set on an unknown generator"))?;
        let unit = self.layout.units[g].as_ref().filter(|_| self.in_service.get(g) == Some(&true)).ok_or_else(|| {
            Diag::error("freqstudy::not_available", format!("generator {name} is not in service at {} s", e.t))
                .label(e.span, "this event")
                .help(format!("the case's dispatch does not run {name}, or an earlier event tripped it; set a generator in service"))
        })?;
        Ok((g, unit))
    }

    /// The governor device of generator `name` and its reference's parameter, if the
    /// generator is in service at the event and its governor runs.
    fn governor(&self, name: &str, e: &ir::Event) -> Result<(usize, Option<usize>), Diag> {
        let (_, unit) = self.running_unit(name, e)?;
        if !unit.governed {
            return Err(
            Diag::error("freqstudy::not_available", format!("the governor of {name} is off in this case"))
                .label(e.span, "this event")
                .help(format!("`governor {name} off` holds the mechanical power: there is no governor to set; remove the event or the switch")));
        }
        Ok((unit.governor.0, unit.reference))
    }

    /// The exciter device of generator `name` and its reference's parameter (`V_ref`, right
    /// after the catalogue's), if the generator is in service at the event with an exciter.
    fn exciter(&self, name: &str, e: &ir::Event) -> Result<(usize, Option<usize>), Diag> {
        let (g, unit) = self.running_unit(name, e)?;
        let block = self.gens[g].exciter.as_ref().ok_or_else(|| internal("an exciter event without an exciter"))?;
        let field = unit.field.ok_or_else(|| internal("an exciter without a field device"))?;
        let spec = crate::models::registry::by_name(block.params.model);
        let reference = spec.and_then(|s| s.reference.map(|_| s.params.len()));
        Ok((field.0, reference))
    }

    fn network_change(&mut self) -> Vec<Action> {
        network_change(&mut self.y, &self.top, self.layout, self.grid)
    }

    /// The device of a motor the case's dispatch runs; tripping one it does not run is an
    /// error.
    fn running_motor(&self, i: usize, e: &ir::Event) -> Result<crate::dae::DeviceId, Diag> {
        self.layout.motors[i].ok_or_else(|| {
            let name = &self.grid.network.motors[i].name;
            Diag::error("freqstudy::not_available", format!("motor {name} does not run in this case's dispatch"))
                .label(e.span, "this event")
                .help(format!("a dispatch runs a motor with an entry `{name} {{ p … MW }}`; name a motor that runs, or use a dispatch that runs {name}"))
        })
    }

    /// A load step needs a live load: a de-energised bus has no voltage to draw from.
    fn live_load(&self, i: usize, e: &ir::Event) -> Result<(), Diag> {
        let load = &self.grid.network.loads[i];
        if !self.dead.contains(&load.bus) {
            return Ok(());
        }
        let bus = &self.grid.network.buses[load.bus].name;
        Err(Diag::error("freqstudy::out_of_range", format!("load {} is on bus {bus}, de-energised by then", load.name))
            .label(e.span, "this step")
            .help(format!(
                "an earlier event left bus {bus} without a source; step the load before that event, or another load"
            )))
    }
}

impl Replay<'_> {
    /// Follows a load step on load `i`'s scale: a tripped load cannot be stepped (the step
    /// would put it back on its bus), and a step cannot take the load's active power past 0
    /// (every component is scaled, so a negative scale would turn the load into a source).
    fn step_load(&mut self, i: usize, delta: f64, e: &ir::Event) -> Result<(), Diag> {
        let load = &self.grid.network.loads[i];
        let base = self.grid.system.base_mva;
        let p0 = self.layout.load_p[i];
        let state = self.loads.get_mut(i).ok_or_else(|| internal("a load step on an unknown load"))?;
        match *state {
            LoadState::Tripped(t, trip) => Err(Diag::error(
                "freqstudy::event_sequence",
                format!("load {} is stepped after it was tripped at {t} s", load.name),
            )
            .label(e.span, "this step")
            .label(trip, "the trip")
            .help(format!(
                "a tripped load is off its bus; step {0} before the trip, remove the trip, or step another load",
                load.name
            ))),
            LoadState::Scaled(scale) => {
                let after = scale + delta / p0;
                // A step back to exactly zero may round a hair below it.
                if after < -1e-12 * scale.abs().max(1.0) {
                    return Err(Diag::error(
                        "freqstudy::out_of_range",
                        format!(
                            "this load step takes load {} to {} MW; a load step cannot take a load past 0",
                            load.name,
                            rounded(after * p0 * base)
                        ),
                    )
                    .label(e.span, format!("{:+} MW on {} MW", rounded(delta * base), rounded(scale * p0 * base)))
                    .help(format!(
                        "a step scales every component of the load, so it can take off at most the {} MW the load draws before it; make the step smaller, or trip the load",
                        rounded(scale * p0 * base)
                    )));
                }
                *state = LoadState::Scaled(after);
                Ok(())
            }
        }
    }
}

/// A relay switched off in the case has no settings to change.
fn relay_off(name: &str, e: &ir::Event) -> Diag {
    Diag::error("freqstudy::not_available", format!("relay {name} is off in this case"))
        .label(e.span, "this event")
        .help(format!("`shedding off` or `relay {name} off` removes the relay; remove the event or the switch"))
}

fn no_reference(unit: &str, e: &ir::Event) -> Diag {
    Diag::error("freqstudy::not_available", format!("the governor of {unit} has no reference to set"))
        .label(e.span, "this event")
        .help("set one of the governor's parameters instead (docs/models.md lists them)")
}

/// A relay setting as the language writes it (stages from 1).
fn setting_name(s: RelaySetting) -> String {
    match s {
        RelaySetting::Breaker => "breaker".into(),
        RelaySetting::Threshold(k) => format!("stage{}.threshold", k + 1),
        RelaySetting::Pickup(k) => format!("stage{}.pickup", k + 1),
        RelaySetting::Fraction(k) => format!("stage{}.fraction", k + 1),
    }
}

/// The generation the events take away (docs/metrics.md, "Frequency response"): a tripped
/// generator's output in the power flow, a load step as written, a tripped load's power before
/// the event, and the loads, running motors and converters a branch trip cuts off with their
/// buses, as `schedule` found them (one list per event; negative: generation is left over).
pub(super) fn disturbance(
    events: &[ir::Event],
    layout: &Layout,
    flow: &Flow,
    grid: &Grid,
    replayed: &Replayed,
) -> Disturbance {
    let base = grid.system.base_mva;
    let net = &grid.network;
    let lost: Vec<Option<f64>> = events
        .iter()
        .zip(replayed.cut_off.iter().zip(&replayed.stranded))
        .map(|(e, (cut, stranded))| match e.action {
            EventAction::Trip(Element::Generator(g)) => flow.gen_p.get(g).map(|p| p * base),
            EventAction::Trip(Element::Load(i)) => layout.load_p.get(i).map(|p| -p * base),
            EventAction::LoadStep { load: Some(_), delta } => Some(delta * base),
            EventAction::Trip(Element::Line(_) | Element::Transformer(_)) => {
                let loads = net.loads.iter().zip(&layout.load_p).filter(|(l, _)| cut.contains(&l.bus)).map(|(_, p)| *p);
                let motors = flow.motors.iter().filter(|m| cut.contains(&net.motors[m.motor].bus)).map(|m| m.p);
                // The converters stopped with the buses take their power with them.
                let converters: f64 = stranded.iter().filter_map(|&g| flow.gen_p.get(g)).sum();
                let lost: f64 = loads.chain(motors).sum();
                (lost != 0.0 || converters != 0.0).then_some((converters - lost) * base)
            }
            _ => None,
        })
        .collect();
    Disturbance::of(events, &lost)
}

/// Buses of the islands without a synchronous machine in service: a converter alone cannot
/// hold an island's voltage up ([`ir::Generator::forms_grid`]).
fn unfed_buses(grid: &Grid, top: &Topology, gens: &[ir::Generator], in_service: &[bool]) -> Vec<usize> {
    let island = islands(&grid.network, top);
    let mut fed = vec![false; island.iter().max().map_or(0, |m| m + 1)];
    for (g, unit) in gens.iter().enumerate() {
        if let (Some(bus), Some(true), true) = (unit.bus, in_service.get(g), unit.forms_grid()) {
            fed[island[bus]] = true;
        }
    }
    (0..island.len()).filter(|&b| !fed[island[b]]).collect()
}

/// The converters in service on buses an event has just de-energised: with no voltage to
/// follow they stop (a converter's loss-of-grid protection, IEEE 1547-2018 §8.1; PSS/E's
/// REGCA1 has no island to solve either), and leave with their power.
fn stranded_converters(cut: &[usize], gens: &[ir::Generator], in_service: &[bool]) -> Vec<usize> {
    let on = |g: usize| in_service.get(g).copied().unwrap_or(false);
    gens.iter().enumerate().filter(|(g, u)| on(*g) && u.bus.is_some_and(|b| cut.contains(&b))).map(|(g, _)| g).collect()
}

/// The hazard of an event after which no synchronous machine is in service: nothing is left to
/// solve (converters alone cannot hold the grid up, [`ir::Generator::forms_grid`]).
fn no_source_left(e: &ir::Event, gens: &[ir::Generator], in_service: &[bool]) -> Hazard {
    let on = |g: usize| in_service.get(g).copied().unwrap_or(false);
    let converters: Vec<&str> = gens.iter().enumerate().filter(|(g, _)| on(*g)).map(|(_, u)| u.name.as_str()).collect();
    let what = match converters.as_slice() {
        [] => "no generator is left in service".to_string(),
        names => {
            format!("no synchronous machine is left in service ({} cannot hold the grid up alone)", names.join(", "))
        }
    };
    Hazard { t: e.t, span: e.span, what, help: "a network needs a synchronous source: trip fewer generators".into() }
}

/// Switches off the buses newly left without a source, as PowerFactory does with an island
/// that has no generator (models.md §10.2): the buses hold zero voltage, their loads are lost,
/// their frequency meters read 0 Hz. Returns what happened, for the log.
fn de_energise(
    new: &[usize],
    layout: &Layout,
    grid: &Grid,
    converters: &[&str],
    actions: &mut Vec<Action>,
) -> Option<String> {
    let net = &grid.network;
    if new.is_empty() {
        return None;
    }
    let mut lost = Vec::new();
    for &b in new {
        actions.push(Action::Set { device: layout.buses[b].0, param: BUS_ENERGISED, value: 0.0 });
        if let Some(meter) = layout.meters[b] {
            actions.push(Action::Set { device: meter.0, param: METER_ENERGISED, value: 0.0 });
        }
    }
    for (_, device) in net.relays.iter().zip(&layout.relays).filter(|(r, _)| new.contains(&r.bus)) {
        if let Some(device) = device {
            actions.push(Action::Set { device: device.0, param: RELAY_BLOCKED, value: 1.0 });
        }
    }
    for (i, l) in net.loads.iter().enumerate().filter(|(_, l)| new.contains(&l.bus)) {
        actions.push(Action::Set { device: layout.loads[i].0, param: LOAD_SCALE, value: 0.0 });
        lost.push(l.name.as_str());
    }
    let mut stopped = Vec::new();
    for (m, device) in net.motors.iter().zip(&layout.motors).filter(|(m, _)| new.contains(&m.bus)) {
        if let Some(device) = device {
            actions.push(Action::Set { device: device.0, param: MOTOR_CONNECTED, value: 0.0 });
            stopped.push(m.name.as_str());
        }
    }
    let names: Vec<&str> = new.iter().map(|&b| net.buses[b].name.as_str()).collect();
    let buses = match names.as_slice() {
        [one] => format!("bus {one} de-energised"),
        many => format!("buses {} de-energised", many.join(", ")),
    };
    let buses = match lost.as_slice() {
        [] => buses,
        [one] => format!("{buses}: load {one} lost"),
        many => format!("{buses}: loads {} lost", many.join(", ")),
    };
    let buses = match stopped.as_slice() {
        [] => buses,
        [one] => format!("{buses}; motor {one} stopped"),
        many => format!("{buses}; motors {} stopped", many.join(", ")),
    };
    Some(match converters {
        [] => buses,
        [one] => format!("{buses}; converter {one} stopped"),
        many => format!("{buses}; converters {} stopped", many.join(", ")),
    })
}

/// New values of the admittance entries that `top` changes.
fn network_change(y: &mut [Vec<Complex64>], top: &Topology, layout: &Layout, grid: &Grid) -> Vec<Action> {
    let new = admittance_rows(grid, top, &layout.columns);
    let mut actions = Vec::new();
    for (i, (old, new)) in y.iter().zip(&new).enumerate() {
        for (k, (a, b)) in old.iter().zip(new).enumerate() {
            if a != b {
                let device = layout.buses[i].0;
                actions.push(Action::Set { device, param: admittance(k), value: b.re });
                actions.push(Action::Set { device, param: admittance(k) + 1, value: b.im });
            }
        }
    }
    y.clone_from_slice(&new);
    actions
}

/// The machine's breaker opens; it leaves the centre of inertia.
fn trip_generator(g: usize, layout: &Layout) -> Result<Vec<Action>, Diag> {
    let unit = layout.units[g].as_ref().ok_or_else(|| internal("trip of a generator out of service"))?;
    let mut actions = vec![Action::Set { device: unit.machine.0, param: unit.connected, value: 0.0 }];
    actions.extend(layout.leave_inertia_centre(g));
    Ok(actions)
}

/// `load step NAME ΔP`: every component of the load changes in proportion, so its active
/// power at its initial voltage changes by ΔP.
fn load_step(i: usize, delta: f64, layout: &Layout, e: &ir::Event) -> Result<Vec<Action>, Diag> {
    let p = layout.load_p[i];
    if p == 0.0 {
        return Err(Diag::error("freqstudy::out_of_range", "a load step on a load that takes no active power")
            .label(e.span, "this step")
            .help("a load step scales the load's components; give the load some active power, or step another load"));
    }
    Ok(vec![Action::Add { device: layout.loads[i].0, param: LOAD_SCALE, delta: delta / p }])
}
