//! The event timeline of a network case as parameter changes (reference models.md §10.2).
//!
//! Topology events (faults, clearing, branch trips) are replayed here, in time order, on a
//! copy of the topology; each one becomes the new values of the admittance entries it changes,
//! so the solver only ever sets numbers and the Jacobian pattern never changes.

use super::{Layout, admittance_rows};
use crate::diagnostic::Diag;
use crate::ir::{self, Element, EventAction, Grid};
use crate::models::bus::BusNode;
use crate::models::zip_load;
use crate::network::{Topology, islands};
use crate::solver::{Action, Scheduled};
use crate::study::compile::{Hazard, internal};
use num_complex::Complex64;

/// The schedule of a case's events, and the islands without a source they leave.
pub(super) fn schedule(
    events: &[ir::Event],
    layout: &Layout,
    grid: &Grid,
    gens: &[ir::Generator],
) -> Result<(Vec<Scheduled>, Vec<Hazard>), Diag> {
    let mut top = Topology::intact(&grid.network);
    let mut y = admittance_rows(grid, &top, &layout.columns);
    let net = &grid.network;
    let mut in_service: Vec<bool> = layout.units.iter().map(Option::is_some).collect();
    let mut dead = Vec::new();
    let mut hazards = Vec::new();
    let mut out = Vec::with_capacity(events.len());
    for e in events {
        if let EventAction::Trip(Element::Generator(g)) = &e.action
            && let Some(on) = in_service.get_mut(*g)
        {
            *on = false;
        }
        let (actions, label) = match &e.action {
            EventAction::Fault { bus, r, x } => {
                top.faults.push((*bus, Complex64::new(1.0, 0.0) / Complex64::new(*r, *x)));
                (network_change(&mut y, &top, layout, grid), format!("fault at bus {}", net.buses[*bus].name))
            }
            EventAction::ClearFault { bus } => {
                top.faults.retain(|f| f.0 != *bus);
                (network_change(&mut y, &top, layout, grid), format!("fault at bus {} cleared", net.buses[*bus].name))
            }
            EventAction::Trip(Element::Line(i) | Element::Transformer(i)) => {
                top.branch_in[*i] = false;
                let b = &net.branches[*i];
                let what = if b.transformer { "transformer" } else { "line" };
                (network_change(&mut y, &top, layout, grid), format!("trip {what} {}", b.name))
            }
            EventAction::Trip(Element::Generator(g)) => {
                (trip_generator(*g, layout)?, format!("trip generator {}", gens[*g].name))
            }
            EventAction::Trip(Element::Load(i)) => {
                let action = Action::Set { device: layout.loads[*i].0, param: zip_load::SCALE, value: 0.0 };
                (vec![action], format!("trip load {}", net.loads[*i].name))
            }
            EventAction::LoadStep { load: Some(i), delta } => {
                (load_step(*i, *delta, layout, e)?, format!("load step {} {delta:+} pu", net.loads[*i].name))
            }
            EventAction::LoadStep { load: None, .. } | EventAction::Set { .. } => {
                return Err(internal("an isolated-unit event in a network case"));
            }
        };
        let now_dead = unfed_buses(grid, &top, gens, &in_service);
        let label = match unfed_hazard(e, grid, &now_dead, &dead) {
            Some(h) => {
                let label = format!("{label} ({})", h.what);
                hazards.push(h);
                label
            }
            None => label,
        };
        dead = now_dead;
        out.push(Scheduled { t: e.t, actions, label });
    }
    Ok((out, hazards))
}

/// Buses of the islands without a generator in service.
fn unfed_buses(grid: &Grid, top: &Topology, gens: &[ir::Generator], in_service: &[bool]) -> Vec<usize> {
    let island = islands(&grid.network, top);
    let mut fed = vec![false; island.iter().max().map_or(0, |m| m + 1)];
    for (g, unit) in gens.iter().enumerate() {
        if let (Some(bus), Some(true)) = (unit.bus, in_service.get(g)) {
            fed[island[bus]] = true;
        }
    }
    (0..island.len()).filter(|&b| !fed[island[b]]).collect()
}

/// The hazard of an event that leaves more buses without a source than before it.
fn unfed_hazard(e: &ir::Event, grid: &Grid, now: &[usize], before: &[usize]) -> Option<Hazard> {
    let net = &grid.network;
    let new: Vec<usize> = now.iter().copied().filter(|b| !before.contains(b)).collect();
    if new.is_empty() {
        return None;
    }
    if now.len() == net.buses.len() {
        return Some(Hazard {
            t: e.t,
            span: e.span,
            what: "no generator is left in service".into(),
            help: "a network needs a source: trip fewer generators".into(),
        });
    }
    let names: Vec<&str> = new.iter().map(|&b| net.buses[b].name.as_str()).collect();
    let loads: Vec<String> =
        net.loads.iter().filter(|l| new.contains(&l.bus)).map(|l| format!("`trip load {}`", l.name)).collect();
    let what = match names.as_slice() {
        [one] => format!("bus {one} is left without a source"),
        many => format!("buses {} are left without a source", many.join(", ")),
    };
    let instead =
        if loads.is_empty() { String::new() } else { format!(", or model the lost load with {}", loads.join(" and ")) };
    Some(Hazard {
        t: e.t,
        span: e.span,
        what,
        help: format!(
            "an island without a generator has no voltage to solve for, and islands are not de-energised: keep a branch to it in service{instead}"
        ),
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
                actions.push(Action::Set { device, param: BusNode::param(k), value: b.re });
                actions.push(Action::Set { device, param: BusNode::param(k) + 1, value: b.im });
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
    if let Some((coi, members)) = &layout.coi
        && let Some(k) = members.iter().position(|&m| m == g)
    {
        actions.push(Action::Set { device: coi.0, param: k, value: 0.0 });
    }
    Ok(actions)
}

/// `load step NAME ΔP`: every component of the load changes in proportion, so its active
/// power at 1 pu voltage changes by ΔP.
fn load_step(i: usize, delta: f64, layout: &Layout, e: &ir::Event) -> Result<Vec<Action>, Diag> {
    let p = layout.load_p[i];
    if p == 0.0 {
        return Err(Diag::error("freqstudy::out_of_range", "a load step on a load that takes no active power")
            .label(e.span, "this step")
            .help("a load step scales the load's components; give the load some active power, or step another load"));
    }
    Ok(vec![Action::Add { device: layout.loads[i].0, param: zip_load::SCALE, delta: delta / p }])
}
