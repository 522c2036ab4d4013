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
use crate::network::Topology;
use crate::solver::{Action, Scheduled};
use crate::study::compile::internal;
use num_complex::Complex64;

/// The schedule of a case's events.
pub(super) fn schedule(
    events: &[ir::Event],
    layout: &Layout,
    grid: &Grid,
    gens: &[ir::Generator],
) -> Result<Vec<Scheduled>, Diag> {
    let mut top = Topology::intact(&grid.network);
    let mut y = admittance_rows(grid, &top, &layout.columns);
    let net = &grid.network;
    let mut out = Vec::with_capacity(events.len());
    for e in events {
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
        out.push(Scheduled { t: e.t, actions, label });
    }
    Ok(out)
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
