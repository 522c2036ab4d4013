//! `freqstudy emit ast|ir`: the middle stages as JSON, for reviews and tests. The output is
//! deterministic (declaration order everywhere, no maps), so two runs on the same input give
//! identical bytes and a diff of two emits shows what a change to a study did to its IR.

use crate::diagnostic::Diag;
use crate::limits::Limits;
use crate::source::SourceMap;
use crate::study;
use crate::syntax::{self, ast};
use serde::Serialize;
use std::path::Path;

/// Which stage to emit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The parsed files, includes first (spans are byte ranges in the file of that index).
    Ast,
    /// The lowered, per-unit, validated IR, every case expanded.
    Ir,
}

/// One parsed file of the AST emit.
#[derive(Serialize)]
struct EmittedFile<'a> {
    /// Its index, the `file` of every span in it.
    file: u32,
    /// The name as the command line or the `use` statement wrote it.
    name: &'a str,
    ast: &'a ast::File,
}

/// The JSON of `stage` for the study file at `path`, or the diagnostics that stopped it (with
/// the sources to render them).
pub fn emit(path: &Path, stage: Stage, limits: &Limits) -> Result<String, (Vec<Diag>, SourceMap)> {
    match stage {
        Stage::Ast => {
            let mut sources = SourceMap::new();
            let module = syntax::load_within(path, &mut sources, limits).map_err(|d| (d, sources.clone()))?;
            let files: Vec<EmittedFile> = module
                .files
                .iter()
                .map(|(id, ast)| EmittedFile { file: id.0, name: &sources.file(*id).name, ast })
                .collect();
            to_json(&files).map_err(|d| (vec![d], sources.clone()))
        }
        Stage::Ir => {
            let c = study::check_within(path, limits);
            let Some(ir) = &c.ir else { return Err((c.diags, c.sources)) };
            to_json(ir).map_err(|d| (vec![d], c.sources.clone()))
        }
    }
}

fn to_json<T: Serialize>(value: &T) -> Result<String, Diag> {
    serde_json::to_string_pretty(value)
        .map(|mut s| {
            s.push('\n');
            s
        })
        .map_err(|e| {
            Diag::error("freqstudy::internal", format!("cannot write the JSON: {e}"))
                .help("this is a bug in freqstudy; please report it with the study file")
        })
}
