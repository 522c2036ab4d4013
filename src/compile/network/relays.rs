//! The load-shedding relays of a network case as devices (models.md §8): each one reads the
//! frequency meter of its bus, and each load it covers reads the fraction it has shed.

use super::{Build, wiring};
use crate::compile::{Protected, internal};
use crate::dae::DeviceId;
use crate::diagnostic::Diag;
use crate::ir::{self, EventAction, Grid, RelaySetting, RelaySignal, SetTarget};
use crate::models::Device;
use crate::models::load_shedding::{LoadShedding, Signal, StageSettings, param};
use crate::network::powerflow::{BusType, Flow};

impl Build<'_> {
    /// A device per relay in service (none where the case switched it off), in the network's
    /// order; one on a bus the dispatch leaves de-energised starts blocked.
    pub(super) fn relays(&mut self, flow: &Flow) -> Result<Vec<Option<DeviceId>>, Diag> {
        let grid = self.grid;
        let mut ids = Vec::with_capacity(grid.network.relays.len());
        for (r, relay) in grid.network.relays.iter().enumerate() {
            if !self.off.relay_in_service(r) {
                ids.push(None);
                continue;
            }
            let mut device = device(relay);
            device.blocked = flow.types[relay.bus] == BusType::Dead;
            let own = device.initial(grid.system.f0_hz);
            let id = self.b.add(&relay.name, relay.span, Device::LoadShedding(device));
            let meter = self.meters[relay.bus].ok_or_else(|| internal("no frequency meter at a relay's bus"))?;
            let f = self.b.var(meter, "f").map_err(|e| wiring(&e))?;
            self.b.connect(id, 0, f).map_err(|e| wiring(&e))?;
            self.init.push((id, own));
            ids.push(Some(id));
        }
        Ok(ids)
    }
}

/// A relay's blocked flag (1 once its bus is de-energised).
pub(super) const BLOCKED: usize = param::BLOCKED;

fn device(relay: &ir::Relay) -> LoadShedding {
    let signal = match relay.signal {
        RelaySignal::UnderFrequency => Signal::Frequency,
        RelaySignal::Rocof { filter } => Signal::Rocof { tr: filter },
    };
    let stages = relay
        .stages
        .iter()
        .map(|s| StageSettings {
            threshold: s.threshold,
            supervision: s.supervision.unwrap_or(f64::INFINITY),
            pickup: s.pickup,
            fraction: s.fraction,
        })
        .collect();
    LoadShedding::new(signal, stages, relay.breaker)
}

/// The relays in service that cover load `i`.
pub(super) fn covering(grid: &Grid, relays: &[Option<DeviceId>], i: usize) -> Vec<DeviceId> {
    grid.network.relays.iter().zip(relays).filter(|(r, _)| r.loads.contains(&i)).filter_map(|(_, id)| *id).collect()
}

/// What each relay in service sheds per stage: its fraction of each load's initial power
/// (`load_p`, pu on the system base), in MW.
pub(super) fn protected(grid: &Grid, relays: &[Option<DeviceId>], load_p: &[f64]) -> Vec<Protected> {
    let base = grid.system.base_mva;
    let loads = &grid.network.loads;
    grid.network
        .relays
        .iter()
        .zip(relays)
        .filter(|(_, id)| id.is_some())
        .map(|(r, _)| Protected {
            device: r.name.clone(),
            stages: r
                .stages
                .iter()
                .map(|s| r.loads.iter().map(|&l| (loads[l].name.clone(), s.fraction * load_p[l] * base)).collect())
                .collect(),
        })
        .collect()
}

/// The relay device's parameter of a setting.
pub(super) fn setting(s: RelaySetting) -> usize {
    match s {
        RelaySetting::Breaker => param::BREAKER,
        RelaySetting::Threshold(k) => param::stage(k, 0),
        RelaySetting::Pickup(k) => param::stage(k, 1),
        RelaySetting::Fraction(k) => param::stage(k, 2),
    }
}

/// A `set R.stageK.fraction` event changes what the stage sheds: what the results report it
/// shed is the last fraction set (docs/language.md, "Events").
pub(super) fn fractions_set(protected: &mut [Protected], events: &[ir::Event], grid: &Grid, load_p: &[f64]) {
    let base = grid.system.base_mva;
    for e in events {
        let EventAction::Set { target: SetTarget::Relay { relay, setting: RelaySetting::Fraction(k) }, value } =
            e.action
        else {
            continue;
        };
        let r = &grid.network.relays[relay];
        let stage = protected.iter_mut().find(|p| p.device == r.name).and_then(|p| p.stages.get_mut(k));
        for ((_, mw), &l) in stage.into_iter().flatten().zip(&r.loads) {
            *mw = value * load_p[l] * base;
        }
    }
}
