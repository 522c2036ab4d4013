//! Compiling a network case into the DAE (machines, exciters, governors, loads on the network).

use super::compile::Compiled;
use crate::diagnostic::Diag;
use crate::ir;

/// Compiles a network case.
pub fn compile_network(_study: &ir::Study, case: &ir::Case, _net: &ir::NetworkCase) -> Result<Compiled, Diag> {
    Err(Diag::error("freqstudy::not_implemented", "the dynamic simulation of networks is not implemented yet")
        .label(case.span, "a network case")
        .help("`freqstudy flow` solves the power flow of a network study"))
}
