//! freqstudy: primary frequency control studies of isolated power grids.
//!
//! The pipeline runs one way (docs/architecture.md):
//! [`syntax`] (text → AST) → [`ir`] (resolved, per-unit, validated) → [`compile`]
//! ([`models`] wired into a [`dae`], the hybrid DAE) → [`solver`] (implicit trapezoid) and
//! [`linear`] (eigenvalues) → [`results`] (runs, metrics) → [`report`] (CSV, summary, SVG).
//! [`study`] holds the drivers that run it; imports only go down the layers of
//! docs/architecture.md ("Layers", checked by tests/architecture.rs).

pub mod compile;
pub mod dae;
pub mod diagnostic;
pub mod export;
pub mod generate;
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
