//! Newton–Raphson power flow in polar form: slack, PV (with reactive limits: a generator bus
//! that reaches a limit becomes PQ at the limit), PQ; loads with their PSS/E components (the
//! constant-current and constant-admittance parts vary with the voltage); running motors at
//! their dispatched P, drawing the Q of their equivalent circuit at the bus voltage
//! (`induction.rs`), so that no compensating shunt is needed. Converges on the largest
//! mismatch, 1e-8 pu by default.

use super::induction::{Circuit, OutOfReach};
use super::{Topology, islands, rows, ybus};
use crate::ir::{Control, Dispatch, Generator, Network};
use crate::linalg::SparseLu;
use num_complex::Complex64;

/// Settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowOptions {
    /// Largest mismatch accepted, pu.
    pub tol: f64,
    /// Jacobian factorisations per solve (Newton iterations; chord steps between them are
    /// not counted).
    pub max_iter: usize,
    /// PV → PQ switchings allowed.
    pub max_switches: usize,
}

impl Default for FlowOptions {
    fn default() -> Self {
        FlowOptions { tol: 1e-8, max_iter: 30, max_switches: 20 }
    }
}

/// Type of a bus in the power flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BusType {
    /// Angle reference and power balance.
    Slack,
    /// Voltage held by generators.
    Pv,
    /// Given injections.
    Pq,
    /// In an island without a generator in service, load or running motor: de-energised
    /// (`V = 0`), as an out-of-service unit's terminal bus behind its open step-up transformer.
    Dead,
}

/// A solved power flow, system base.
#[derive(Debug, Clone, PartialEq)]
pub struct Flow {
    /// Complex bus voltages.
    pub v: Vec<Complex64>,
    /// Final bus types.
    pub types: Vec<BusType>,
    /// Active power of every generator (0 for generators not in the network).
    pub gen_p: Vec<f64>,
    /// Reactive power of every generator.
    pub gen_q: Vec<f64>,
    /// Generators held at a reactive limit.
    pub at_q_limit: Vec<usize>,
    /// Factors applied to each load's P and Q components (dispatch `scale loads`, or the
    /// load's own entry), in the network's order.
    pub load_scale: Vec<(f64, f64)>,
    /// The running motors, in the dispatch's order.
    pub motors: Vec<MotorFlow>,
    /// Newton iterations in all.
    pub iterations: usize,
    /// Largest mismatch at the solution, pu.
    pub mismatch: f64,
}

/// A running motor at the solution, system base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorFlow {
    /// Index into the network's motors.
    pub motor: usize,
    /// Active power drawn.
    pub p: f64,
    /// Reactive power drawn.
    pub q: f64,
    /// Slip.
    pub slip: f64,
}

/// Why a power flow has no solution.
#[derive(Debug, Clone, PartialEq)]
pub enum FlowError {
    /// An island (its buses) has no slack generator.
    NoSlack(Vec<usize>),
    /// An island has more than one slack.
    TwoSlacks(Vec<usize>),
    /// Newton did not converge.
    Diverged {
        /// Iterations made.
        iterations: usize,
        /// Bus with the largest mismatch.
        bus: usize,
        /// Its mismatch, pu.
        mismatch: f64,
        /// True for the reactive-power equation.
        reactive: bool,
    },
    /// The Jacobian is singular.
    Singular,
    /// A motor cannot draw its dispatched power at the solved voltage.
    MotorPower {
        /// Index into the network's motors.
        motor: usize,
        /// The power dispatched, MW.
        p: f64,
        /// What it can draw there, MW: its no-load losses and its pull-out power.
        reach: OutOfReach,
        /// The bus voltage, pu.
        v: f64,
    },
}

/// Load totals at 1 pu voltage, `(p, q)`.
pub fn load_totals(net: &Network) -> (f64, f64) {
    net.loads.iter().map(crate::ir::Load::at_nominal_voltage).fold((0.0, 0.0), |(p, q), l| (p + l.0, q + l.1))
}

/// The factors a dispatch applies to each load's P and Q components: `scale loads` for all,
/// or a load's own entry for it (1 where the declared total is zero).
pub fn load_scales(net: &Network, dispatch: &Dispatch) -> Vec<(f64, f64)> {
    let ratio = |want: f64, have: f64| if have == 0.0 { 1.0 } else { want / have };
    let totals = load_totals(net);
    let all = dispatch.scale.map_or((1.0, 1.0), |(p, q)| (ratio(p, totals.0), ratio(q, totals.1)));
    let mut out = vec![all; net.loads.len()];
    for e in &dispatch.loads {
        let declared = net.loads[e.load].at_nominal_voltage();
        out[e.load] = (ratio(e.p, declared.0), ratio(e.q, declared.1));
    }
    out
}

/// The load at each bus as polynomial coefficients in `V`: `(p0, p1, p2, q0, q1, q2)`.
fn bus_loads(net: &Network, scales: &[(f64, f64)]) -> Vec<[f64; 6]> {
    let mut out = vec![[0.0; 6]; net.buses.len()];
    for (l, &scale) in net.loads.iter().zip(scales) {
        let c = &mut out[l.bus];
        c[0] += scale.0 * l.power.0;
        c[1] += scale.0 * l.current.0;
        c[2] += scale.0 * l.admittance.0;
        c[3] += scale.1 * l.power.1;
        c[4] += scale.1 * l.current.1;
        c[5] += scale.1 * l.admittance.1;
    }
    out
}

/// A running motor as the power flow sees it.
struct BusMotor {
    motor: usize,
    bus: usize,
    /// Dispatched power, pu of the system base.
    p: f64,
    /// Rating over the system base.
    ratio: f64,
    circuit: Circuit,
}

impl BusMotor {
    /// `(Q, dQ/dV)` at voltage `v`, system base.
    fn q(&self, v: f64) -> (f64, f64) {
        let op = self.circuit.operate_or_continue(self.p / self.ratio, v);
        (op.q * self.ratio, op.dq_dv * self.ratio)
    }
}

fn bus_motors(net: &Network, dispatch: &Dispatch, base_mva: f64) -> Vec<BusMotor> {
    dispatch
        .motors
        .iter()
        .map(|r| {
            let m = &net.motors[r.motor];
            BusMotor {
                motor: r.motor,
                bus: m.bus,
                p: r.p,
                ratio: m.rating_mva / base_mva,
                circuit: Circuit::new(m.circuit),
            }
        })
        .collect()
}

struct Problem<'a> {
    y: Vec<Vec<(usize, Complex64)>>,
    loads: Vec<[f64; 6]>,
    motors: Vec<BusMotor>,
    /// The running motors at each bus (indices into `motors`).
    motors_at: Vec<Vec<usize>>,
    /// Specified generation at each bus, `(p, q)`; q only meaningful at PQ buses.
    generation: Vec<(f64, f64)>,
    types: Vec<BusType>,
    /// The voltage a PV bus holds, pu.
    v_set: Vec<f64>,
    /// The dispatched generators at each bus (indices into the generators), in setpoint order.
    gens_at: Vec<Vec<usize>>,
    /// Whether each generator is dispatched to hold its bus voltage.
    holds_v: Vec<bool>,
    dispatch: &'a Dispatch,
}

impl Problem<'_> {
    fn n(&self) -> usize {
        self.types.len()
    }

    fn holds_voltage(&self, generator: usize) -> bool {
        self.holds_v[generator]
    }

    /// What bus `i` draws at voltage `v`, loads and motors: `(P, Q, dP/dV, dQ/dV)`.
    fn demand(&self, i: usize, v: f64) -> (f64, f64, f64, f64) {
        let l = &self.loads[i];
        let mut d = (
            l[0] + l[1] * v + l[2] * v * v,
            l[3] + l[4] * v + l[5] * v * v,
            l[1] + 2.0 * l[2] * v,
            l[4] + 2.0 * l[5] * v,
        );
        for m in self.motors_at[i].iter().map(|&k| &self.motors[k]) {
            let (q, dq) = m.q(v);
            d.0 += m.p;
            d.1 += q;
            d.3 += dq;
        }
        d
    }

    /// Injected power `S_i = V_i·conj((Y V)_i)` at every bus.
    fn injections(&self, vm: &[f64], va: &[f64]) -> Vec<Complex64> {
        let v: Vec<Complex64> = vm.iter().zip(va).map(|(m, a)| Complex64::from_polar(*m, *a)).collect();
        (0..self.n()).map(|i| v[i] * self.y[i].iter().map(|(k, y)| y * v[*k]).sum::<Complex64>().conj()).collect()
    }

    /// Mismatches `[ΔP_i (non-slack), ΔQ_i (PQ)]` in the unknowns' order.
    fn mismatch(&self, vm: &[f64], va: &[f64], map: &Map) -> Vec<f64> {
        let s = self.injections(vm, va);
        let mut f = vec![0.0; map.len];
        for i in 0..self.n() {
            let (p, q, _, _) = self.demand(i, vm[i]);
            if let Some(k) = map.theta[i] {
                f[k] = s[i].re + p - self.generation[i].0;
            }
            if let Some(k) = map.vm[i] {
                f[k] = if self.types[i] == BusType::Pv {
                    vm[i] - self.v_set[i]
                } else {
                    s[i].im + q - self.generation[i].1
                };
            }
        }
        f
    }

    /// Jacobian triplets `(row, col, value)` of [`Self::mismatch`] (polar form).
    fn jacobian(&self, vm: &[f64], va: &[f64], map: &Map) -> Vec<(usize, usize, f64)> {
        let s = self.injections(vm, va);
        let mut t = Vec::new();
        for i in 0..self.n() {
            let (rp, rq) = (map.theta[i], map.vm[i]);
            if rp.is_none() && rq.is_none() {
                continue;
            }
            let (_, _, dl_p, dl_q) = self.demand(i, vm[i]);
            for &(k, y) in &self.y[i] {
                let (g, b) = (y.re, y.im);
                let (ct, cv) = (map.theta[k], map.vm[k]);
                let (dp_dt, dp_dv, dq_dt, dq_dv) = if k == i {
                    let (p, q, v) = (s[i].re, s[i].im, vm[i]);
                    (-q - b * v * v, p / v + g * v + dl_p, p - g * v * v, q / v - b * v + dl_q)
                } else {
                    let a = va[i] - va[k];
                    let (c, sn) = (a.cos(), a.sin());
                    let (vi, vk) = (vm[i], vm[k]);
                    (
                        vi * vk * (g * sn - b * c),
                        vi * (g * c + b * sn),
                        -vi * vk * (g * c + b * sn),
                        vi * (g * sn - b * c),
                    )
                };
                // A PV bus's second row holds its voltage; its Q entries stay in the pattern
                // (as zeros) so the pattern is the same when the bus turns PQ at a limit.
                let (dq_dt, dq_dv) = match (self.types[i], k == i) {
                    (BusType::Pv, true) => (0.0, 1.0),
                    (BusType::Pv, false) => (0.0, 0.0),
                    _ => (dq_dt, dq_dv),
                };
                for (row, col, v) in [(rp, ct, dp_dt), (rp, cv, dp_dv), (rq, ct, dq_dt), (rq, cv, dq_dv)] {
                    if let (Some(r), Some(c)) = (row, col) {
                        t.push((r, c, v));
                    }
                }
            }
        }
        t
    }
}

/// Where each bus's unknowns sit in the Newton vector: the angle and the voltage of every
/// bus that is neither slack nor de-energised, side by side (a PV bus's voltage row holds it
/// at its set-point). The pattern so stays the same through every PV → PQ switch, and the
/// pair of a bus forms one small block for the fill-reducing order.
struct Map {
    theta: Vec<Option<usize>>,
    vm: Vec<Option<usize>>,
    len: usize,
}

impl Map {
    fn new(types: &[BusType]) -> Self {
        let mut len = 0;
        let mut theta = vec![None; types.len()];
        let mut vm = vec![None; types.len()];
        for (i, t) in types.iter().enumerate() {
            if !matches!(t, BusType::Slack | BusType::Dead) {
                (theta[i], vm[i]) = (Some(len), Some(len + 1));
                len += 2;
            }
        }
        Map { theta, vm, len }
    }
}

/// Solves the power flow of `dispatch`; `base_mva` is the system base (a motor's circuit is on
/// its rating).
pub fn solve(
    net: &Network,
    gens: &[Generator],
    dispatch: &Dispatch,
    top: &Topology,
    base_mva: f64,
    opts: &FlowOptions,
) -> Result<Flow, FlowError> {
    let n = net.buses.len();
    let scale = load_scales(net, dispatch);
    let mut types = vec![BusType::Pq; n];
    let mut vm = vec![1.0; n];
    let mut generation = vec![(0.0, 0.0); n];
    for sp in &dispatch.setpoints {
        let Some(bus) = gens[sp.generator].bus else { continue };
        let slack = dispatch.slack.contains(&sp.generator);
        if !slack {
            generation[bus].0 += sp.p;
        }
        match sp.control {
            Control::Voltage(v) => {
                if types[bus] == BusType::Pq {
                    vm[bus] = v;
                }
                types[bus] = if slack || types[bus] == BusType::Slack { BusType::Slack } else { BusType::Pv };
            }
            Control::Reactive(q) => generation[bus].1 += q,
        }
        if slack {
            types[bus] = BusType::Slack;
        }
    }
    let loads = bus_loads(net, &scale);
    for b in idle_buses(net, top, gens, &loads, dispatch) {
        types[b] = BusType::Dead;
        vm[b] = 0.0;
    }
    check_slacks(net, top, &types)?;
    let motors = bus_motors(net, dispatch, base_mva);
    let mut motors_at = vec![Vec::new(); n];
    for (k, m) in motors.iter().enumerate() {
        motors_at[m.bus].push(k);
    }
    let mut gens_at = vec![Vec::new(); n];
    let mut holds_v = vec![false; gens.len()];
    for sp in &dispatch.setpoints {
        if let Some(bus) = gens[sp.generator].bus {
            gens_at[bus].push(sp.generator);
        }
        holds_v[sp.generator] = matches!(sp.control, Control::Voltage(_));
    }
    let mut problem = Problem {
        y: rows(n, &ybus(net, top)),
        loads,
        motors,
        motors_at,
        generation,
        v_set: vm.clone(),
        types,
        gens_at,
        holds_v,
        dispatch,
    };
    let mut va = vec![0.0; n];
    let mut iterations = 0;
    let mut at_limit = vec![false; gens.len()];
    let map = Map::new(&problem.types);
    let mut lu = jacobian_lu(&problem, &vm, &va, &map)?;
    for _ in 0..=opts.max_switches {
        iterations += newton(&problem, &map, lu.as_mut(), &mut vm, &mut va, opts)?;
        let switched = enforce_q_limits(&mut problem, gens, &vm, &va, &mut at_limit);
        if !switched {
            break;
        }
    }
    let at_limit: Vec<usize> = (0..gens.len()).filter(|&g| at_limit[g]).collect();
    let mismatch = problem.mismatch(&vm, &va, &map).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (gen_p, gen_q) = generator_outputs(&problem, gens, &vm, &va);
    let motors = motor_flows(&problem.motors, &vm, base_mva)?;
    let v = vm.iter().zip(&va).map(|(m, a)| Complex64::from_polar(*m, *a)).collect();
    Ok(Flow {
        v,
        types: problem.types,
        gen_p,
        gen_q,
        at_q_limit: at_limit,
        load_scale: scale,
        motors,
        iterations,
        mismatch,
    })
}

/// Each running motor at the solved voltage; one whose power is out of its reach there is an
/// error (the iterations continued it past its pull-out point).
fn motor_flows(motors: &[BusMotor], vm: &[f64], base_mva: f64) -> Result<Vec<MotorFlow>, FlowError> {
    motors
        .iter()
        .map(|m| {
            let v = vm[m.bus];
            let mva = m.ratio * base_mva;
            let op = m.circuit.operate(m.p / m.ratio, v).map_err(|r| FlowError::MotorPower {
                motor: m.motor,
                p: m.p * base_mva,
                reach: OutOfReach { p_min: r.p_min * mva, p_max: r.p_max * mva },
                v,
            })?;
            Ok(MotorFlow { motor: m.motor, p: m.p, q: op.q * m.ratio, slip: op.slip })
        })
        .collect()
}

/// Buses of the islands with no generator in service, no load and no running motor: they
/// are simply not energised (an island that has load but no source is refused instead).
fn idle_buses(net: &Network, top: &Topology, gens: &[Generator], loads: &[[f64; 6]], d: &Dispatch) -> Vec<usize> {
    let isl = islands(net, top);
    let mut busy = vec![false; isl.iter().max().map_or(0, |m| m + 1)];
    for (b, l) in loads.iter().enumerate() {
        if l.iter().any(|c| *c != 0.0) {
            busy[isl[b]] = true;
        }
    }
    let generators = d.setpoints.iter().filter_map(|sp| gens[sp.generator].bus);
    let motors = d.motors.iter().map(|r| net.motors[r.motor].bus);
    for b in generators.chain(motors) {
        busy[isl[b]] = true;
    }
    (0..isl.len()).filter(|&b| !busy[isl[b]]).collect()
}

/// Every island needs exactly one slack bus (a de-energised one none).
fn check_slacks(net: &Network, top: &Topology, types: &[BusType]) -> Result<(), FlowError> {
    let isl = islands(net, top);
    let count = isl.iter().copied().max().map_or(0, |m| m + 1);
    for k in 0..count {
        let buses: Vec<usize> = (0..isl.len()).filter(|&i| isl[i] == k).collect();
        if buses.iter().all(|&i| types[i] == BusType::Dead) {
            continue;
        }
        let slacks = buses.iter().filter(|&&i| types[i] == BusType::Slack).count();
        if slacks == 0 {
            return Err(FlowError::NoSlack(buses));
        }
        if slacks > 1 {
            return Err(FlowError::TwoSlacks(buses));
        }
    }
    Ok(())
}

/// The LU of the Jacobian's pattern, analysed once per solve (`None` without unknowns).
fn jacobian_lu(p: &Problem, vm: &[f64], va: &[f64], map: &Map) -> Result<Option<SparseLu>, FlowError> {
    if map.len == 0 {
        return Ok(None);
    }
    let pattern: Vec<(usize, usize)> = p.jacobian(vm, va, map).iter().map(|&(r, c, _)| (r, c)).collect();
    SparseLu::new(map.len, &pattern).map(Some).map_err(|_| FlowError::Singular)
}

/// The fall of the largest mismatch a step must reach for the next step to keep its factors:
/// Newton's own steps fall far below it once quadratic, and a chord step near the solution
/// falls by the Jacobian's relative change since the factors were built.
const CHORD_CONTRACTION: f64 = 0.1;

fn newton(
    p: &Problem,
    map: &Map,
    lu: Option<&mut SparseLu>,
    vm: &mut [f64],
    va: &mut [f64],
    opts: &FlowOptions,
) -> Result<usize, FlowError> {
    let Some(lu) = lu else { return Ok(0) };
    // Each call starts with fresh factors: the bus types may have changed since the last.
    let (mut factored, mut chord, mut last) = (false, false, f64::INFINITY);
    let (mut it, mut factorisations) = (0, 0);
    loop {
        let f = p.mismatch(vm, va, map);
        let (worst, m) =
            f.iter().enumerate().fold((0, 0.0f64), |(wi, w), (i, x)| if x.abs() > w { (i, x.abs()) } else { (wi, w) });
        if !m.is_finite() {
            return Err(diverged(p, map, it, worst, m));
        }
        // Near the solution an earlier point's factors still contract the mismatch (a chord
        // step); they are rebuilt as soon as a step falls short of CHORD_CONTRACTION. A chord
        // step that still contracts is followed by another even inside the tolerance, so the
        // solution ends near round-off, where Newton's last step would have left it.
        let contracting = m < CHORD_CONTRACTION * last;
        if m <= opts.tol && !(chord && contracting) {
            return Ok(it);
        }
        if !factored || !contracting {
            if factorisations == opts.max_iter {
                return Err(diverged(p, map, it, worst, m));
            }
            let jac = p.jacobian(vm, va, map);
            let values: Vec<f64> = jac.iter().map(|t| t.2).collect();
            lu.factor(&values).map_err(|_| FlowError::Singular)?;
            (factored, chord) = (true, false);
            factorisations += 1;
        } else {
            chord = true;
        }
        last = m;
        let mut dx = f;
        lu.solve(&mut dx).map_err(|_| FlowError::Singular)?;
        for i in 0..p.n() {
            if let Some(k) = map.theta[i] {
                va[i] -= dx[k];
            }
            if let Some(k) = map.vm[i] {
                vm[i] -= dx[k];
            }
        }
        it += 1;
    }
}

fn diverged(p: &Problem, map: &Map, iterations: usize, row: usize, mismatch: f64) -> FlowError {
    let bus = (0..p.n()).find(|&i| map.theta[i] == Some(row) || map.vm[i] == Some(row)).unwrap_or(0);
    FlowError::Diverged { iterations, bus, mismatch, reactive: map.vm[bus] == Some(row) && p.types[bus] == BusType::Pq }
}

/// Generators at each bus that hold its voltage (not already at a limit).
fn regulating(p: &Problem, bus: usize, at_limit: &[bool]) -> Vec<usize> {
    p.gens_at[bus].iter().copied().filter(|&g| p.holds_voltage(g) && !at_limit[g]).collect()
}

/// The reactive power generators must supply at a bus: injection plus demand.
fn q_needed(p: &Problem, s: Complex64, bus: usize, vm: f64) -> f64 {
    s.im + p.demand(bus, vm).1
}

/// Turns PV buses whose generators exceed their reactive limits into PQ buses at the limit.
/// Returns whether anything changed.
fn enforce_q_limits(p: &mut Problem, gens: &[Generator], vm: &[f64], va: &[f64], at_limit: &mut [bool]) -> bool {
    let s = p.injections(vm, va);
    let mut changed = false;
    for bus in 0..p.n() {
        if p.types[bus] != BusType::Pv {
            continue;
        }
        let reg = regulating(p, bus, at_limit);
        let (qmin, qmax) = reg.iter().fold((0.0, 0.0), |(a, b), &g| (a + gens[g].q_limits.0, b + gens[g].q_limits.1));
        // Reactive power of PQ-controlled and limited generators at this bus is fixed already.
        let fixed = p.generation[bus].1;
        let need = q_needed(p, s[bus], bus, vm[bus]) - fixed;
        let limit = if need > qmax + 1e-9 {
            Some(qmax)
        } else if need < qmin - 1e-9 {
            Some(qmin)
        } else {
            None
        };
        if let Some(q) = limit {
            p.types[bus] = BusType::Pq;
            p.generation[bus].1 = fixed + q;
            for g in reg {
                at_limit[g] = true;
            }
            changed = true;
        }
    }
    changed
}

/// P and Q of each generator: dispatched values, with the slack taking the active balance and
/// voltage-controlling generators sharing a bus's reactive need in proportion to their ranges
/// (equally when unlimited).
fn generator_outputs(p: &Problem, gens: &[Generator], vm: &[f64], va: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = p.injections(vm, va);
    let mut gp = vec![0.0; gens.len()];
    let mut gq = vec![0.0; gens.len()];
    for sp in &p.dispatch.setpoints {
        gp[sp.generator] = sp.p;
        if let Control::Reactive(q) = sp.control {
            gq[sp.generator] = q;
        }
    }
    for bus in 0..p.n() {
        let at_bus = &p.gens_at[bus];
        if p.types[bus] == BusType::Slack {
            let p_need = s[bus].re + p.demand(bus, vm[bus]).0;
            let others: f64 = at_bus.iter().filter(|g| !p.dispatch.slack.contains(g)).map(|&g| gp[g]).sum();
            let slacks: Vec<usize> = at_bus.iter().copied().filter(|g| p.dispatch.slack.contains(g)).collect();
            for &g in &slacks {
                gp[g] = (p_need - others) / slacks.len() as f64;
            }
        }
        // Reactive need of voltage-controlling generators (including limited ones at their limit).
        let controllers: Vec<usize> = at_bus.iter().copied().filter(|&g| p.holds_voltage(g)).collect();
        if controllers.is_empty() {
            continue;
        }
        let fixed: f64 = at_bus.iter().filter(|g| !controllers.contains(g)).map(|&g| gq[g]).sum();
        let need = q_needed(p, s[bus], bus, vm[bus]) - fixed;
        let shares: Vec<f64> = controllers
            .iter()
            .map(|&g| {
                let (lo, hi) = gens[g].q_limits;
                if (hi - lo).is_finite() && hi > lo { hi - lo } else { 1.0 }
            })
            .collect();
        let total: f64 = shares.iter().sum();
        for (k, &g) in controllers.iter().enumerate() {
            gq[g] = need * shares[k] / total;
        }
    }
    (gp, gq)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::{Branch, Bus, Generator, Load, Motor, MotorCircuit, MotorRun, Setpoint};
    use crate::source::{FileId, Span};

    fn span() -> Span {
        Span::new(FileId(0), 0, 0)
    }

    fn generator(name: &str, bus: usize, q: (f64, f64)) -> Generator {
        Generator {
            name: name.into(),
            rating_mva: 100.0,
            bus: Some(bus),
            source: (0.0, 0.0),
            q_limits: q,
            machine: None,
            exciter: None,
            governor: None,
            stabiliser: None,
            electrical: None,
            plant: None,
            compensator: None,
            span: span(),
        }
    }

    /// Two buses joined by x = 0.1 pu; slack at 1.0 pu feeding a PQ load p + jq at bus 2.
    fn two_bus(p: f64, q: f64) -> (Network, Vec<Generator>, Dispatch) {
        let bus = |n: &str| Bus { name: n.into(), kv: 100.0, span: span() };
        let net = Network {
            buses: vec![bus("A"), bus("B")],
            branches: vec![Branch {
                name: "L".into(),
                transformer: false,
                from: 0,
                to: 1,
                r: 0.0,
                x: 0.1,
                b: 0.0,
                tap: 1.0,
                shift: 0.0,
                magnetising: (0.0, 0.0),
                span: span(),
            }],
            shunts: vec![],
            loads: vec![Load {
                name: "LD".into(),
                bus: 1,
                power: (p, q),
                current: (0.0, 0.0),
                admittance: (0.0, 0.0),
                kf: (0.0, 0.0),
                span: span(),
            }],
            relays: Vec::new(),
            motors: vec![],
        };
        let gens = vec![generator("G", 0, (f64::NEG_INFINITY, f64::INFINITY))];
        let d = Dispatch {
            name: "d".into(),
            slack: vec![0],
            setpoints: vec![Setpoint { generator: 0, p: 0.0, control: Control::Voltage(1.0) }],
            scale: None,
            loads: vec![],
            off: crate::ir::OutOfService::default(),
            motors: vec![],
            span: span(),
        };
        (net, gens, d)
    }

    #[test]
    fn two_bus_matches_the_closed_form() {
        // Lossless line, load P at unity power factor: P = V1 V2 sin δ / X and, with Q = 0,
        // V2² − V1 V2 cos δ = 0 ⇒ V2 = V1 cos δ, P = V1² sin 2δ / (2X).
        let (net, gens, d) = two_bus(2.0, 0.0);
        let f = solve(&net, &gens, &d, &Topology::intact(&net), 100.0, &FlowOptions::default()).expect("converges");
        let delta = -f.v[1].arg();
        assert!((2.0 - (2.0 * delta).sin() / (2.0 * 0.1)).abs() < 1e-9, "δ = {delta}");
        assert!((f.v[1].norm() - delta.cos()).abs() < 1e-9);
        assert!(f.mismatch <= 1e-8);
        // The slack supplies the load exactly (no losses) and the line's reactive losses.
        assert!((f.gen_p[0] - 2.0).abs() < 1e-8);
        let i = (f.v[0] - f.v[1]) / Complex64::new(0.0, 0.1);
        assert!((f.gen_q[0] - 0.1 * i.norm_sqr()).abs() < 1e-8);
    }

    /// A 10 MVA pump motor on bus B of [`two_bus`], drawing `p` (system base).
    fn with_motor(net: &mut Network, d: &mut Dispatch, p: f64) {
        net.motors.push(Motor {
            name: "M".into(),
            bus: 1,
            rating_mva: 10.0,
            circuit: MotorCircuit { ra: 0.006, xa: 0.09, xm: 3.5, r1: 0.010, x1: 0.09 },
            h: 0.5,
            torque: [1.0, 0.0, 0.0, 0.0, 0.0],
            under_voltage: None,
            under_frequency: None,
            span: span(),
        });
        d.motors.push(MotorRun { motor: 0, p });
    }

    #[test]
    fn a_motor_draws_its_power_and_the_q_of_its_circuit_at_the_solved_voltage() {
        let (mut net, gens, mut d) = two_bus(0.2, 0.05);
        with_motor(&mut net, &mut d, 0.08);
        let f = solve(&net, &gens, &d, &Topology::intact(&net), 100.0, &FlowOptions::default()).expect("converges");
        let m = f.motors[0];
        // The motor's Q is its circuit's at the bus voltage and the slip found (10 MVA base).
        let v = f.v[1].norm();
        let z = super::super::induction::Circuit::new(net.motors[0].circuit).impedance(m.slip);
        let s = v * v / z.conj() * 0.1;
        assert!((s.re - 0.08).abs() < 1e-12 && (s.im - m.q).abs() < 1e-12, "{s} vs {}", m.q);
        // What the line delivers to bus B is the load's and the motor's power.
        let i = (f.v[0] - f.v[1]) / Complex64::new(0.0, 0.1);
        let delivered = f.v[1] * i.conj();
        assert!((delivered - Complex64::new(0.28, 0.05 + m.q)).norm() < 1e-8, "{delivered}");
    }

    #[test]
    fn a_motor_beyond_its_pull_out_power_is_refused() {
        let (mut net, gens, mut d) = two_bus(0.0, 0.0);
        with_motor(&mut net, &mut d, 0.5);
        let e = solve(&net, &gens, &d, &Topology::intact(&net), 100.0, &FlowOptions::default());
        let Err(FlowError::MotorPower { motor: 0, reach, .. }) = e else { panic!("{e:?}") };
        assert!(reach.p_max < 50.0 && reach.p_max > 20.0, "{reach:?} MW");
    }

    #[test]
    fn jacobian_matches_finite_differences() {
        let (mut net, gens, mut d) = two_bus(1.2, 0.4);
        net.loads[0].current = (0.3, 0.1);
        net.loads[0].admittance = (0.2, -0.05);
        net.branches[0].r = 0.02;
        net.branches[0].b = 0.05;
        with_motor(&mut net, &mut d, 0.07);
        let top = Topology::intact(&net);
        let n = net.buses.len();
        let p = Problem {
            y: rows(n, &ybus(&net, &top)),
            loads: bus_loads(&net, &[(1.0, 1.0)]),
            motors: bus_motors(&net, &d, 100.0),
            motors_at: vec![vec![], vec![0]],
            generation: vec![(0.0, 0.0); n],
            types: vec![BusType::Slack, BusType::Pq],
            v_set: vec![1.0; n],
            gens_at: vec![vec![0], vec![]],
            holds_v: vec![true; gens.len()],
            dispatch: &d,
        };
        let _ = gens;
        let map = Map::new(&p.types);
        let (vm, va) = (vec![1.02, 0.97], vec![0.0, -0.12]);
        let jac = p.jacobian(&vm, &va, &map);
        let mut dense = vec![0.0; map.len * map.len];
        for (r, c, v) in jac {
            dense[r * map.len + c] += v;
        }
        let h = 1e-7;
        for (col, (bus, is_v)) in [(1usize, false), (1, true)].iter().enumerate() {
            let (mut vmp, mut vap) = (vm.clone(), va.clone());
            if *is_v {
                vmp[*bus] += h;
            } else {
                vap[*bus] += h;
            }
            let (mut vmm, mut vam) = (vm.clone(), va.clone());
            if *is_v {
                vmm[*bus] -= h;
            } else {
                vam[*bus] -= h;
            }
            let (fp, fm) = (p.mismatch(&vmp, &vap, &map), p.mismatch(&vmm, &vam, &map));
            for row in 0..map.len {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                assert!(
                    (dense[row * map.len + col] - fd).abs() < 1e-6,
                    "J[{row},{col}] {} vs {fd}",
                    dense[row * map.len + col]
                );
            }
        }
    }

    #[test]
    fn a_pv_bus_at_its_reactive_limit_becomes_pq() {
        // A PV generator at bus B holding 1.0 pu against a reactive load it cannot supply.
        let (net, mut gens, mut d) = two_bus(0.5, 0.8);
        gens.push(generator("G2", 1, (-0.2, 0.3)));
        d.setpoints.push(Setpoint { generator: 1, p: 0.5, control: Control::Voltage(1.0) });
        let f = solve(&net, &gens, &d, &Topology::intact(&net), 100.0, &FlowOptions::default()).expect("converges");
        assert_eq!(f.types[1], BusType::Pq);
        assert_eq!(f.at_q_limit, vec![1]);
        assert!((f.gen_q[1] - 0.3).abs() < 1e-9);
        assert!(f.v[1].norm() < 1.0, "the voltage sags once the limit holds");
    }

    #[test]
    fn an_island_without_slack_is_reported() {
        let (net, gens, d) = two_bus(0.5, 0.0);
        let mut top = Topology::intact(&net);
        top.branch_in[0] = false;
        assert_eq!(solve(&net, &gens, &d, &top, 100.0, &FlowOptions::default()), Err(FlowError::NoSlack(vec![1])));
    }

    #[test]
    fn an_island_with_nothing_in_it_is_de_energised() {
        // The load's bus cut off with no load left on it: not an error, just not energised.
        let (mut net, gens, mut d) = two_bus(0.5, 0.2);
        d.off.branches.push(0);
        let top = Topology::of_dispatch(&net, &d.off);
        net.loads[0].power = (0.0, 0.0);
        let f = solve(&net, &gens, &d, &top, 100.0, &FlowOptions::default()).expect("solves");
        assert_eq!(f.types, vec![BusType::Slack, BusType::Dead]);
        assert_eq!(f.v[1].norm(), 0.0);
    }

    #[test]
    fn a_dispatch_sets_a_load_s_power_in_the_proportions_declared() {
        let (mut net, gens, mut d) = two_bus(0.5, 0.2);
        net.loads[0].current = (0.5, 0.0);
        d.loads.push(crate::ir::LoadPower { load: 0, p: 0.25, q: 0.3 });
        let s = load_scales(&net, &d)[0];
        assert!((s.0 - 0.25).abs() < 1e-15 && (s.1 - 1.5).abs() < 1e-15, "{s:?}");
        let f = solve(&net, &gens, &d, &Topology::of_dispatch(&net, &d.off), 100.0, &FlowOptions::default())
            .expect("solves");
        let v = f.v[1].norm();
        assert!((f.gen_p[0] - (0.125 + 0.125 * v)).abs() < 1e-9, "P = 0.25·(0.5 + 0.5·V)");
    }
}
