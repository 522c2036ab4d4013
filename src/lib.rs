//! freqstudy: primary frequency control studies of isolated power grids.
//!
//! The pipeline runs one way (docs/architecture.md):
//! [`syntax`] (text → AST) → [`ir`] (resolved, per-unit, validated) → [`models`] + [`dae`]
//! (the hybrid DAE) → [`solver`] (implicit trapezoid) and [`linear`] (eigenvalues) →
//! [`study`] (drivers, metrics) → [`report`] (CSV, summary, SVG).

pub mod compile;
pub mod dae;
pub mod diagnostic;
pub mod import;
pub mod ir;
pub mod limits;
pub mod linalg;
pub mod linear;
pub mod models;
pub mod network;
pub mod optimize;
pub mod report;
pub mod results;
pub mod solver;
pub mod source;
pub mod study;
pub mod syntax;
