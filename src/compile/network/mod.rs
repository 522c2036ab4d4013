//! Compiling a network case into the DAE (reference models.md §0.4): solve the power flow,
//! put one bus node per bus with its admittance row, initialise every machine from its
//! terminal voltage and power, then its exciter from `Efd0` and its governor from `Pm0`, add
//! the loads and the measurements, and turn the event timeline into parameter changes.

mod events;
mod relays;
mod units;

use super::{Compiled, internal};
use crate::dae::{DaeBuilder, DeviceId, VarRef};
use crate::diagnostic::Diag;
use crate::ir::{self, ChannelKind, Grid, LoadModel};
use crate::models::Device;
use crate::models::bus::BusNode;
use crate::models::bus_frequency::{self, BusFrequency};
use crate::models::inertia_centre::InertiaCentre;
use crate::models::motor::{InductionMotor, MotorData, MotorStart};
use crate::models::pickup::Timing;
use crate::models::spec::InitError;
use crate::models::zip_load::ZipLoad;
use crate::network::powerflow::{self, BusType, Flow, FlowOptions};
use crate::network::{Topology, rows, ybus};
use crate::solver::{Action, Options};
use num_complex::Complex64;
use std::collections::BTreeSet;
use units::Unit;

/// The devices of the case and their initial values, while it is being built.
struct Build<'a> {
    grid: &'a Grid,
    b: DaeBuilder,
    /// Initial values of each device's own variables.
    init: Vec<(DeviceId, Vec<f64>)>,
    /// The node of each bus.
    buses: Vec<DeviceId>,
    /// For each bus, the bus of each entry of its admittance row (the bus itself first).
    columns: Vec<Vec<usize>>,
    /// Frequency measurement of a bus, where one is needed.
    meters: Vec<Option<DeviceId>>,
    /// ω_b, rad/s.
    wb: f64,
    /// Model conventions of the study.
    conventions: ir::Conventions,
    /// What the case switches off.
    off: ir::SwitchedOff,
}

/// Where the case's devices sit, for channels and events.
struct Layout {
    units: Vec<Option<Unit>>,
    buses: Vec<DeviceId>,
    columns: Vec<Vec<usize>>,
    loads: Vec<DeviceId>,
    /// Active power of each load at its initial voltage, as dispatched, pu of the system base.
    load_p: Vec<f64>,
    meters: Vec<Option<DeviceId>>,
    coi: Option<(DeviceId, Vec<usize>)>,
    /// The device of each motor of the network that runs in the dispatch.
    motors: Vec<Option<DeviceId>>,
    /// The device of each relay in service.
    relays: Vec<Option<DeviceId>>,
}

/// The parameters the event schedule (`events.rs`) changes on the devices built here: the one
/// place that knows them.
mod switch {
    use crate::models::{bus, bus_frequency, motor, zip_load};

    /// A bus node's energised flag.
    pub const BUS_ENERGISED: usize = bus::ENERGISED;
    /// A frequency meter's energised flag.
    pub const METER_ENERGISED: usize = bus_frequency::ENERGISED;
    /// A load's scale (0 disconnects it; a step adds `ΔP/P0`).
    pub const LOAD_SCALE: usize = zip_load::SCALE;
    /// A motor's connected flag (0 trips it).
    pub const MOTOR_CONNECTED: usize = motor::CONNECTED;
    /// A load-shedding relay's blocked flag (1 once its bus is de-energised).
    pub(super) use super::relays::BLOCKED as RELAY_BLOCKED;

    /// The parameter of entry `k` (0: the bus itself) of a bus node's admittance row, real
    /// part; the imaginary part follows it.
    pub fn admittance(k: usize) -> usize {
        bus::BusNode::param(k)
    }

    /// A motor's trip setting: `VT`, `TV`, `TVB`, `FT`, `TF`, `TFB` (0 to 5).
    pub fn motor_trip(setting: usize) -> usize {
        let on = if setting < 3 { motor::Measured::Voltage } else { motor::Measured::Frequency };
        motor::trip_setting(on, setting % 3)
    }

    /// A load-shedding relay's setting (its device is built in `relays.rs`).
    pub(super) use super::relays::setting as relay_setting;
}

/// Compiles a network case.
pub fn compile_network(study: &ir::Study, case: &ir::Case, net: &ir::NetworkCase) -> Result<Compiled, Diag> {
    let grid = &*net.grid;
    // `motor M off`: the case runs as if its dispatch did not name the motor.
    let mut dispatch = grid.dispatches[net.dispatch].clone();
    dispatch.motors.retain(|r| !net.off.motors.contains(&r.motor));
    let dispatch = &dispatch;
    let top = Topology::of_dispatch(&grid.network, &dispatch.off);
    let flow =
        powerflow::solve(&grid.network, &net.generators, dispatch, &top, grid.system.base_mva, &FlowOptions::default())
            .map_err(|e| {
                crate::network::flow::flow_diag(&grid.network, dispatch, &e).label(case.span, "in this case")
            })?;
    let mut measured = recorded_buses(study, ChannelKind::Voltage, grid);
    measured.extend(recorded_buses(study, ChannelKind::BusAngle, grid));
    let mut build = Build::new(grid, &flow, &top, &measured)?;
    build.conventions = net.conventions;
    build.off = net.off.clone();
    build.add_meters(study, &flow)?;
    let relays = build.relays(&flow)?;
    let in_service: BTreeSet<usize> =
        dispatch.setpoints.iter().map(|s| s.generator).chain(dispatch.slack.iter().copied()).collect();
    let mut units: Vec<Option<Unit>> = vec![None; net.generators.len()];
    let mut notes = Vec::new();
    for &g in &in_service {
        let (unit, note) = build.unit(&net.generators[g], &flow, g, case)?;
        units[g] = Some(unit);
        notes.push(note);
    }
    let (loads, load_p) = build.loads(&flow, net.loads, &relays)?;
    let protected = relays::protected(grid, &relays, &load_p);
    let motors = build.motors(&flow)?;
    let mut protected = protected;
    protected.extend(motor_trips(grid, &flow));
    let coi = study
        .channels
        .iter()
        .any(|c| c.kind == ChannelKind::CoiFrequency)
        .then(|| build.coi(&units, &net.generators, study.span));
    let coi = coi.transpose()?;
    let Build { b, init, buses, columns, meters, .. } = build;
    let dae = b.build().map_err(|e| internal(&e.to_string()))?;
    let mut z0 = vec![0.0; dae.len()];
    for (device, values) in &init {
        for (local, v) in values.iter().enumerate() {
            let i = dae.index(VarRef { device: *device, local }).ok_or_else(|| internal("initial value"))?;
            z0[i] = *v;
        }
    }
    let layout = Layout { units, buses, columns, loads, load_p, meters, coi, motors, relays };
    let channels =
        study.channels.iter().map(|c| layout.channel(&dae, c, grid, &net.generators)).collect::<Result<_, _>>()?;
    let (schedule, replayed) = events::schedule(&case.events, &layout, grid, &top, &net.generators)?;
    super::check_settable(&dae, &case.events, &schedule)?;
    relays::fractions_set(&mut protected, &case.events, grid, &layout.load_p);
    let disturbance = events::disturbance(&case.events, &layout, &flow, grid, &replayed);
    let hazards = replayed.hazards;
    let options = Options::new(study.end, study.step);
    Ok(Compiled { dae, z0, schedule, channels, options, notes, hazards, protected, disturbance })
}

/// Each running motor's trips (under-voltage first, then under-frequency, as
/// `models/motor.rs` orders its guards), each disconnecting the motor's power-flow power.
fn motor_trips(grid: &Grid, flow: &Flow) -> Vec<crate::compile::Protected> {
    flow.motors
        .iter()
        .map(|r| {
            let m = &grid.network.motors[r.motor];
            let lost = (m.name.clone(), r.p * grid.system.base_mva);
            let trips = usize::from(m.under_voltage.is_some()) + usize::from(m.under_frequency.is_some());
            crate::compile::Protected { device: m.name.clone(), stages: vec![vec![lost]; trips] }
        })
        .collect()
}

/// A load as simulated: its components scaled by the dispatch, then converted at the solved
/// voltage `V` into one component drawing the same `P(V) + jQ(V)` (models.md §7.1).
fn dynamic_load(k: usize, l: &ir::Load, flow: &Flow, model: LoadModel) -> ZipLoad {
    let (sp, sq) = flow.load_scale[k];
    let scaled = |(p, q): (f64, f64)| (p * sp, q * sq);
    let (power, current, admittance) = (scaled(l.power), scaled(l.current), scaled(l.admittance));
    let v = flow.v[l.bus].norm();
    let s = (power.0 + current.0 * v + admittance.0 * v * v, power.1 + current.1 * v + admittance.1 * v * v);
    let (p, q) = match model {
        LoadModel::AsWritten => {
            return ZipLoad { power, current, admittance, kf: l.kf, scale: 1.0, shedders: 0 };
        }
        LoadModel::Power => (ir::Conversion::Power, ir::Conversion::Power),
        LoadModel::Current => (ir::Conversion::Current, ir::Conversion::Current),
        LoadModel::Impedance => (ir::Conversion::Impedance, ir::Conversion::Impedance),
        LoadModel::Split { p, q } => (p, q),
    };
    // `[power, current, admittance]` coefficients drawing `x` at `v` (nothing on a dead bus).
    let convert = |x: f64, c: ir::Conversion| match c {
        _ if v == 0.0 => [0.0; 3],
        ir::Conversion::Power => [x, 0.0, 0.0],
        ir::Conversion::Current => [0.0, x / v, 0.0],
        ir::Conversion::Impedance => [0.0, 0.0, x / (v * v)],
    };
    let (cp, cq) = (convert(s.0, p), convert(s.1, q));
    ZipLoad {
        power: (cp[0], cq[0]),
        current: (cp[1], cq[1]),
        admittance: (cp[2], cq[2]),
        kf: l.kf,
        scale: 1.0,
        shedders: 0,
    }
}

fn wiring(e: &crate::dae::BuildError) -> Diag {
    internal(&e.to_string())
}

/// Buses named by channels of `kind`.
fn recorded_buses(study: &ir::Study, kind: ChannelKind, grid: &Grid) -> BTreeSet<usize> {
    study
        .channels
        .iter()
        .filter(|c| c.kind == kind)
        .filter_map(|c| grid.network.buses.iter().position(|b| b.name == c.device))
        .collect()
}

/// Admittance rows in the bus nodes' layout: entry `k` of bus `i` is `Y[i][columns[i][k]]`.
fn admittance_rows(grid: &Grid, top: &Topology, columns: &[Vec<usize>]) -> Vec<Vec<Complex64>> {
    let merged = rows(grid.network.buses.len(), &ybus(&grid.network, top));
    columns
        .iter()
        .zip(&merged)
        .map(|(cols, row)| {
            cols.iter().map(|j| row.iter().find(|(k, _)| k == j).map_or(Complex64::new(0.0, 0.0), |e| e.1)).collect()
        })
        .collect()
}

impl<'a> Build<'a> {
    /// One node per bus, its row laid out over every branch that can connect it (so a trip only
    /// changes values, never the pattern), its voltage from the power flow.
    fn new(grid: &'a Grid, flow: &Flow, top: &Topology, measured: &BTreeSet<usize>) -> Result<Self, Diag> {
        let n = grid.network.buses.len();
        let mut neighbours: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
        for br in &grid.network.branches {
            neighbours[br.from].insert(br.to);
            neighbours[br.to].insert(br.from);
        }
        let columns: Vec<Vec<usize>> = (0..n)
            .map(|i| std::iter::once(i).chain(neighbours[i].iter().copied().filter(|&j| j != i)).collect())
            .collect();
        let y = admittance_rows(grid, top, &columns);
        let mut b = DaeBuilder::new();
        let mut init = Vec::new();
        let buses: Vec<DeviceId> = (0..n)
            .map(|i| {
                let bus = &grid.network.buses[i];
                let energised = flow.types[i] != BusType::Dead;
                let node = BusNode { y: y[i].clone(), measured: measured.contains(&i), energised };
                let id = b.add(&bus.name, bus.span, Device::Bus(node));
                let v = flow.v[i];
                init.push((
                    id,
                    if measured.contains(&i) {
                        vec![v.re, v.im, v.norm(), v.arg().to_degrees()]
                    } else {
                        vec![v.re, v.im]
                    },
                ));
                id
            })
            .collect();
        for (i, cols) in columns.iter().enumerate() {
            for (k, &j) in cols.iter().enumerate().skip(1) {
                // Inputs 2(k−1), 2(k−1)+1 are neighbour k's voltage.
                for part in 0..2 {
                    b.connect(buses[i], 2 * (k - 1) + part, VarRef { device: buses[j], local: part })
                        .map_err(|e| wiring(&e))?;
                }
            }
        }
        let wb = std::f64::consts::TAU * grid.system.f0_hz;
        let (conventions, off) = (ir::Conventions::Psse, ir::SwitchedOff::default());
        Ok(Build { grid, b, init, buses, columns, meters: vec![None; n], wb, conventions, off })
    }

    /// The voltage of bus `i`, as the two variables a device reads.
    fn voltage(&self, i: usize) -> [VarRef; 2] {
        [VarRef { device: self.buses[i], local: 0 }, VarRef { device: self.buses[i], local: 1 }]
    }

    /// Connects `Vr`, `Vi` of `id` (inputs 0, 1) to bus `i` and its two injections to the
    /// bus's balance.
    fn attach(&mut self, id: DeviceId, i: usize) -> Result<(), Diag> {
        let [vr, vi] = self.voltage(i);
        self.b.connect(id, 0, vr).map_err(|e| wiring(&e))?;
        self.b.connect(id, 1, vi).map_err(|e| wiring(&e))?;
        self.b.inject(id, 0, vr).map_err(|e| wiring(&e))?;
        self.b.inject(id, 1, vi).map_err(|e| wiring(&e))
    }

    /// A frequency measurement at every bus whose frequency is recorded or read by a load, a
    /// relay or a running motor's under-frequency trip (a converter's frequency response adds
    /// the meter of its bus when it is built, `units.rs`).
    fn add_meters(&mut self, study: &ir::Study, flow: &Flow) -> Result<(), Diag> {
        let mut at = recorded_buses(study, ChannelKind::Frequency, self.grid);
        for l in &self.grid.network.loads {
            if l.kf != (0.0, 0.0) {
                at.insert(l.bus);
            }
        }
        let relays = self.grid.network.relays.iter().enumerate();
        at.extend(relays.filter(|(r, _)| self.off.relay_in_service(*r)).map(|(_, relay)| relay.bus));
        let motors = &self.grid.network.motors;
        at.extend(flow.motors.iter().map(|r| &motors[r.motor]).filter(|m| m.under_frequency.is_some()).map(|m| m.bus));
        for i in at {
            self.meter(i, flow)?;
        }
        Ok(())
    }

    /// The frequency meter of bus `i`, added if it has none yet.
    fn meter(&mut self, i: usize, flow: &Flow) -> Result<DeviceId, Diag> {
        if let Some(id) = self.meters[i] {
            return Ok(id);
        }
        let bus = &self.grid.network.buses[i];
        let meter = BusFrequency {
            tf: bus_frequency::TF,
            theta0: flow.v[i].arg(),
            wb: self.wb,
            f0: self.grid.system.f0_hz,
            energised: flow.types[i] != BusType::Dead,
        };
        // A de-energised bus's meter reads 0 Hz (models/bus_frequency.rs).
        let start = if meter.energised { vec![0.0, 0.0, meter.f0] } else { vec![0.0, -1.0, 0.0] };
        let id = self.b.add(&bus.name, bus.span, Device::BusFrequency(meter));
        let [vr, vi] = self.voltage(i);
        self.b.connect(id, 0, vr).map_err(|e| wiring(&e))?;
        self.b.connect(id, 1, vi).map_err(|e| wiring(&e))?;
        self.init.push((id, start));
        self.meters[i] = Some(id);
        Ok(id)
    }

    /// The loads, scaled as the dispatch scaled them and converted as the study asks; with
    /// each one's active power at its initial voltage (what a load step is a fraction of).
    /// `relays` are the load-shedding relays in service (models.md §7.3).
    fn loads(
        &mut self,
        flow: &Flow,
        model: LoadModel,
        relays: &[Option<DeviceId>],
    ) -> Result<(Vec<DeviceId>, Vec<f64>), Diag> {
        let (mut ids, mut p) = (Vec::new(), Vec::new());
        for (i, l) in self.grid.network.loads.iter().enumerate() {
            let shed_by = relays::covering(self.grid, relays, i);
            let mut load = dynamic_load(i, l, flow, model);
            load.shedders = shed_by.len();
            let dependent = load.frequency_dependent();
            let v = flow.v[l.bus].norm();
            p.push(load.power.0 + load.current.0 * v + load.admittance.0 * v * v);
            let id = self.b.add(&l.name, l.span, Device::Load(load));
            self.attach(id, l.bus)?;
            if dependent {
                let meter = self.meters[l.bus].ok_or_else(|| internal("no frequency meter at a load's bus"))?;
                let df = self.b.var(meter, "df").map_err(|e| internal(&e.to_string()))?;
                self.b.connect(id, 2, df).map_err(|e| internal(&e.to_string()))?;
            }
            for (k, relay) in shed_by.into_iter().enumerate() {
                let shed = self.b.var(relay, "shed").map_err(|e| wiring(&e))?;
                self.b.connect(id, 2 + usize::from(dependent) + k, shed).map_err(|e| wiring(&e))?;
            }
            self.init.push((id, Vec::new()));
            ids.push(id);
        }
        Ok((ids, p))
    }

    /// The motors the dispatch runs, each started at its power-flow slip (models.md §6.1);
    /// the device of each motor of the network, `None` for those stopped.
    fn motors(&mut self, flow: &Flow) -> Result<Vec<Option<DeviceId>>, Diag> {
        let mut ids = vec![None; self.grid.network.motors.len()];
        for r in &flow.motors {
            let m = &self.grid.network.motors[r.motor];
            let ratio = m.rating_mva / self.grid.system.base_mva;
            let timing = |t: &ir::MotorTrip| (t.threshold, Timing { pickup: t.pickup, breaker: t.breaker });
            let c = m.circuit;
            let data = MotorData {
                circuit: [c.ra, c.xa, c.xm, c.r1, c.x1],
                h: m.h,
                torque: m.torque,
                under_voltage: m.under_voltage.as_ref().map(timing),
                under_frequency: m.under_frequency.as_ref().map(timing),
            };
            let at = MotorStart {
                v0: flow.v[m.bus],
                s0: Complex64::new(r.p, r.q) / ratio,
                slip: r.slip,
                wb: self.wb,
                mva: m.rating_mva,
                ratio,
            };
            let (motor, own) = InductionMotor::start(&data, at).map_err(|e| motor_init_error(&e, m))?;
            let id = self.b.add(&m.name, m.span, Device::Motor(motor));
            self.attach(id, m.bus)?;
            if m.under_frequency.is_some() {
                let meter = self.meters[m.bus].ok_or_else(|| internal("no frequency meter at a motor's bus"))?;
                let f = self.b.var(meter, "f").map_err(|e| wiring(&e))?;
                self.b.connect(id, 2, f).map_err(|e| wiring(&e))?;
            }
            self.init.push((id, own));
            ids[r.motor] = Some(id);
        }
        Ok(ids)
    }

    /// The centre-of-inertia frequency over the machines with inertia; returns the device and
    /// the generator of each of its inputs.
    fn coi(
        &mut self,
        units: &[Option<Unit>],
        gens: &[ir::Generator],
        span: crate::source::Span,
    ) -> Result<(DeviceId, Vec<usize>), Diag> {
        let members: Vec<(usize, f64, DeviceId)> = units
            .iter()
            .enumerate()
            .filter_map(|(g, u)| u.as_ref().map(|u| (g, u.inertia * gens[g].rating_mva, u.machine)))
            .filter(|(_, w, _)| *w > 0.0)
            .collect();
        let centre = InertiaCentre { weights: members.iter().map(|m| m.1).collect(), f0: self.grid.system.f0_hz };
        let id = self.b.add(ir::COI, span, Device::InertiaCentre(centre));
        for (k, (_, _, machine)) in members.iter().enumerate() {
            let dw = self.b.var(*machine, "dw").map_err(|e| wiring(&e))?;
            self.b.connect(id, k, dw).map_err(|e| wiring(&e))?;
        }
        self.init.push((id, vec![self.grid.system.f0_hz]));
        Ok((id, members.iter().map(|m| m.0).collect()))
    }
}

impl Layout {
    /// Generator `g` leaves the centre-of-inertia frequency, if one is measured: its weight
    /// becomes 0 (the device's parameter `k` is member `k`'s weight).
    fn leave_inertia_centre(&self, g: usize) -> Option<Action> {
        let (device, members) = self.coi.as_ref()?;
        let k = members.iter().position(|&m| m == g)?;
        Some(Action::Set { device: device.0, param: k, value: 0.0 })
    }

    /// The variable a channel records.
    fn channel(
        &self,
        dae: &crate::dae::Dae,
        c: &ir::Channel,
        grid: &Grid,
        gens: &[ir::Generator],
    ) -> Result<usize, Diag> {
        let unavailable = |why: &str| {
            Diag::error("freqstudy::not_available", format!("`{}` is not available: {why}", c.name)).help(
                "record it for a generator in service that has the model it measures, or a motor the dispatch runs",
            )
        };
        let bus = || grid.network.buses.iter().position(|b| b.name == c.device);
        let unit = || gens.iter().position(|g| g.name == c.device).and_then(|g| self.units[g].as_ref());
        let motor = || grid.network.motors.iter().position(|m| m.name == c.device).and_then(|m| self.motors[m]);
        if let Some(var) = motor_variable(c.kind) {
            let device = motor().ok_or_else(|| unavailable("the motor does not run in this case's dispatch"))?;
            return dae.index_of(device, var).ok_or_else(|| unavailable("the motor has no such variable"));
        }
        let (device, var) = match c.kind {
            ChannelKind::Voltage => (bus().map(|i| self.buses[i]), "V"),
            ChannelKind::BusAngle => (bus().map(|i| self.buses[i]), "angle"),
            ChannelKind::Frequency => (bus().and_then(|i| self.meters[i]), "f"),
            ChannelKind::CoiFrequency => (self.coi.as_ref().map(|c| c.0), "f"),
            ChannelKind::Speed => (unit().map(|u| u.machine), "dw"),
            ChannelKind::Angle => (unit().map(|u| u.machine), "angle"),
            ChannelKind::Pe => (unit().map(|u| u.machine), "Pe"),
            ChannelKind::Qe => (unit().map(|u| u.machine), "Qe"),
            ChannelKind::Pm => (unit().map(|u| u.governor), "Pm"),
            ChannelKind::Gate => (unit().map(|u| u.governor), "g"),
            ChannelKind::Flow => (unit().map(|u| u.governor), "q"),
            ChannelKind::Efd => (unit().and_then(|u| u.field), "Efd"),
            ChannelKind::Slip | ChannelKind::MotorP | ChannelKind::MotorQ | ChannelKind::Torque => {
                return Err(internal("a motor channel without its variable"));
            }
        };
        let device = device.ok_or_else(|| unavailable("the generator is not in service in this case's dispatch"))?;
        dae.index_of(device, var).ok_or_else(|| unavailable("its model has no such variable"))
    }
}

/// The motor's variable a motor channel records.
fn motor_variable(kind: ChannelKind) -> Option<&'static str> {
    match kind {
        ChannelKind::Slip => Some("s"),
        ChannelKind::MotorP => Some("P"),
        ChannelKind::MotorQ => Some("Q"),
        ChannelKind::Torque => Some("Te"),
        _ => None,
    }
}

/// A motor that cannot start where the power flow puts it.
fn motor_init_error(e: &InitError, m: &ir::Motor) -> Diag {
    match e {
        InitError::Parameters { message, help, .. } => {
            Diag::error("freqstudy::init_outside_limits", format!("motor `{}` cannot start: {message}", m.name))
                .label(m.span, "this motor")
                .help(*help)
        }
        other => internal(&format!("motor `{}`: {other:?}", m.name)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::{FileId, Span};

    #[test]
    fn a_split_conversion_turns_p_into_current_and_q_into_admittance_at_the_solved_voltage() {
        let v = 0.98;
        let load = ir::Load {
            name: "LD".into(),
            bus: 0,
            power: (0.5, 0.2),
            current: (0.0, 0.0),
            admittance: (0.0, 0.0),
            kf: (1.0, 0.0),
            span: Span::new(FileId(0), 0, 0),
        };
        let flow = Flow {
            v: vec![Complex64::new(v, 0.0)],
            types: vec![BusType::Pq],
            gen_p: vec![],
            gen_q: vec![],
            at_q_limit: vec![],
            load_scale: vec![(2.0, 1.0)],
            motors: vec![],
            iterations: 0,
            mismatch: 0.0,
        };
        let split = LoadModel::Split { p: ir::Conversion::Current, q: ir::Conversion::Impedance };
        let z = dynamic_load(0, &load, &flow, split);
        // The dispatch doubled P: 1.0 pu at V, so 1.0/V of current; Q 0.2 pu at V, 0.2/V² of admittance.
        assert_eq!((z.power, z.current.1, z.admittance.0), ((0.0, 0.0), 0.0, 0.0));
        assert!((z.current.0 - 1.0 / v).abs() < 1e-15 && (z.admittance.1 - 0.2 / (v * v)).abs() < 1e-15);
        assert_eq!(z.kf, (1.0, 0.0));
    }
}
