//! Time integration: implicit trapezoidal rule with Newton on the whole DAE, exact stops at
//! scheduled events, limit crossings located inside the step (docs/models.md §11).

pub mod delay;
pub mod pattern;
pub mod predict;
pub mod trapezoid;

pub use trapezoid::*;
