//! The `flow` driver: the power flow of a dispatch of the IR, or the diagnostic at the
//! dispatch when it fails. Branch flows and the diagnostic itself are in `network::flow`.

use crate::diagnostic::Diag;
use crate::ir::Ir;
use crate::network::Topology;
use crate::network::flow::flow_diag;
use crate::network::powerflow::{self, Flow, FlowOptions};

/// Solves dispatch `index` of `ir` with the elements it leaves in service.
pub fn solve_dispatch(ir: &Ir, index: usize) -> Result<Flow, Diag> {
    let d = &ir.dispatches[index];
    let top = Topology::of_dispatch(&ir.network, &d.off);
    powerflow::solve(&ir.network, &ir.generators, d, &top, ir.system.base_mva, &FlowOptions::default())
        .map_err(|e| flow_diag(&ir.network, d, &e))
}
