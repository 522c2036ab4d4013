//! What a module declares, counted: the elements of its network by kind and model, its
//! dispatches, and the isolated units of its studies (`freqstudy check --summary`).

use super::{Ir, ModelBlock};
use serde::Serialize;

/// The counts of a lowered module. Lists "by model" are largest first, ties in the order the
/// model first occurs in the module.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inventory {
    /// Buses.
    pub buses: usize,
    /// Buses by nominal voltage (kV, count), highest voltage first.
    pub buses_by_kv: Vec<(f64, usize)>,
    /// π lines.
    pub lines: usize,
    /// Transformers.
    pub transformers: usize,
    /// Fixed shunts.
    pub shunts: usize,
    /// Loads.
    pub loads: usize,
    /// Generators on a bus.
    pub generators: usize,
    /// The network generators by machine model, and how many have none.
    pub machines: ByModel,
    /// … by governor model.
    pub governors: ByModel,
    /// … by exciter model.
    pub exciters: ByModel,
    /// Induction motors.
    pub motors: usize,
    /// Load-shedding relays.
    pub relays: usize,
    /// Their stages, all relays together.
    pub relay_stages: usize,
    /// Dispatch names, in declaration order.
    pub dispatches: Vec<String>,
    /// The root file's studies of an isolated unit: (study, unit, number of cases).
    pub isolated: Vec<(String, String, usize)>,
}

/// How many blocks of each model, and how many generators have none.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ByModel {
    /// (model, count), largest first.
    pub models: Vec<(&'static str, usize)>,
    /// Generators without a block of this kind.
    pub none: usize,
}

impl ByModel {
    fn count<'a>(blocks: impl Iterator<Item = Option<&'a ModelBlock>>) -> ByModel {
        let mut out = ByModel::default();
        for b in blocks {
            match b {
                None => out.none += 1,
                Some(b) => match out.models.iter_mut().find(|(m, _)| *m == b.params.model) {
                    Some((_, n)) => *n += 1,
                    None => out.models.push((b.params.model, 1)),
                },
            }
        }
        // Stable: equal counts keep the order of first occurrence.
        out.models.sort_by_key(|m| std::cmp::Reverse(m.1));
        out
    }
}

impl Inventory {
    /// Whether the module has a network.
    pub fn has_network(&self) -> bool {
        self.buses > 0
    }
}

/// Counts what `ir` declares.
pub fn inventory(ir: &Ir) -> Inventory {
    let net = &ir.network;
    let mut buses_by_kv: Vec<(f64, usize)> = Vec::new();
    for b in &net.buses {
        match buses_by_kv.iter_mut().find(|(kv, _)| *kv == b.kv) {
            Some((_, n)) => *n += 1,
            None => buses_by_kv.push((b.kv, 1)),
        }
    }
    buses_by_kv.sort_by(|a, b| b.0.total_cmp(&a.0));
    let on_bus: Vec<_> = ir.generators.iter().filter(|g| g.bus.is_some()).collect();
    let transformers = net.branches.iter().filter(|b| b.transformer).count();
    let isolated = ir
        .studies
        .iter()
        .filter(|s| s.in_root)
        .filter_map(|s| {
            let unit = s.cases.first()?.isolated()?;
            Some((s.name.clone(), unit.generator.name.clone(), s.cases.len()))
        })
        .collect();
    Inventory {
        buses: net.buses.len(),
        buses_by_kv,
        lines: net.branches.len() - transformers,
        transformers,
        shunts: net.shunts.len(),
        loads: net.loads.len(),
        generators: on_bus.len(),
        machines: ByModel::count(on_bus.iter().map(|g| g.machine.as_ref())),
        governors: ByModel::count(on_bus.iter().map(|g| g.governor.as_ref())),
        exciters: ByModel::count(on_bus.iter().map(|g| g.exciter.as_ref())),
        motors: net.motors.len(),
        relays: net.relays.len(),
        relay_stages: net.relays.iter().map(|r| r.stages.len()).sum(),
        dispatches: ir.dispatches.iter().map(|d| d.name.clone()).collect(),
        isolated,
    }
}
