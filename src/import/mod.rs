//! `freqstudy import psse`: PSS/E RAW (revisions 32 to 35) and DYR files to a `.study` file in
//! the network language (docs/language.md, "Networks").
//!
//! # Parser: hand-written, not `powerio`
//!
//! `powerio` 0.11.7 (`default-features = false`) was tried on this module's test files: it
//! reads the v33, v34 and v35 cases, three-winding transformers included, and its numbers for
//! the CW = 2 / CZ = 2 / CM = 2 transformer of `tests/import/v33_case.raw` agree with
//! `convert`'s (the same tap, r and x on the system base; the same magnetising admittance
//! once its own placement behind the tap is undone). It is still not used, for three reasons:
//!
//! * its network model keeps no source position per record or field, so the importer's own
//!   diagnostics (a winding ratio in kV on a bus without base voltage, a DYR record for a
//!   generator the RAW lacks, a parameter count) could not point into the [`SourceMap`];
//! * it normalises the case into a MATPOWER-like branch model (line shunts folded into the
//!   charging, magnetising admittance moved behind the tap), while this importer has to write
//!   PSS/E's data in the study language's own transformer and shunt forms, and says how;
//! * it costs about 80 crates and more than 15 minutes of cold release build on the 2-core
//!   machine, against some 2 800 lines here, and its 0.x interface moves fast.
//!
//! The hand parser is `lex` (fields with spans), `raw` (records by revision; the layouts are
//! tabulated there), `dyr` (DYR records), `convert` (transformer arithmetic), `write` (the
//! output text) and `verify` (the output checked as `check` would, refusals on their records).
//!
//! # What is converted
//!
//! Case identification (SBASE, BASFRQ: PSS/E's 60 Hz when left out), buses, loads, fixed shunts, switched shunts (fixed at
//! BINIT), generators, non-transformer branches (line shunts GI/BI, GJ/BJ become shunts at the
//! line ends), v34/v35 system switching devices (as lines of their X), two- and
//! three-winding transformers (three windings to a star bus), and the DYR records of every
//! model whose registry line (`models/mod.rs`) gives it a DYR form. Areas, zones, owners, inter-area transfers, dc lines, FACTS and GNE devices,
//! induction machines, impedance correction tables, multi-section line groupings and
//! substations are skipped with one warning per non-empty section. Revision 32 is read: its
//! layout is that of 33 without the trailing fields 33 added (bus voltage limits, INTRPT,
//! VECGRP) and without the induction machine section.

mod convert;
pub(crate) mod dyr;
mod lex;
pub mod matpower;
pub(crate) mod raw;
mod verify;
pub(crate) mod write;

#[cfg(test)]
mod tests;

pub use matpower::{MatpowerOptions, import_matpower};

use crate::diagnostic::{Diag, has_errors};
use crate::source::{FileId, SourceMap};

/// How loads are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LoadConversion {
    /// PSS/E's components as written: `p`/`q` constant power, `ip`/`iq` constant current,
    /// `yp`/`yq` constant admittance.
    #[default]
    AsWritten,
    /// Everything as constant admittance (`yp`/`yq`) drawing the same power at the RAW file's
    /// bus voltage, as ANDES does in time-domain runs.
    ConstantImpedance,
    /// Everything as constant current (`ip`/`iq`) drawing the same power at the RAW file's
    /// bus voltage (PSS/E CONL with 100 % constant current).
    ConstantCurrent,
}

/// Options of the import.
#[derive(Debug, Clone, Copy, Default)]
pub struct ImportOptions {
    /// Unsupported DYR models become comments (with a warning) instead of errors.
    pub skip_unsupported: bool,
    /// How loads are written.
    pub loads: LoadConversion,
}

/// A converted case.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The `.study` text.
    pub study: String,
    /// What the conversion changed or left out.
    pub warnings: Vec<Diag>,
    /// One line: counts of what was converted.
    pub summary: String,
}

/// `n` with the noun in the number it takes: `1 line`, `5 lines`.
pub(crate) fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

/// The last component of a path: the output must not depend on the directory it was run from.
fn file_name(path: &str) -> &str {
    std::path::Path::new(path).file_name().and_then(|n| n.to_str()).unwrap_or(path)
}

/// Converts a RAW file (and a DYR file) already in `sources`. On error, every diagnostic
/// (errors and warnings) is returned.
pub fn import_psse(
    sources: &SourceMap,
    raw: FileId,
    dyr: Option<FileId>,
    opts: &ImportOptions,
) -> Result<Imported, Vec<Diag>> {
    let mut diags = Vec::new();
    let raw_file = sources.file(raw);
    let Some(case) = raw::parse(&raw_file.text, raw, &mut diags) else {
        return Err(diags);
    };
    write::skipped_warnings(&case, &mut diags);
    let dynamics = match dyr {
        Some(id) => dyr::parse(&sources.file(id).text, id, &case, opts.skip_unsupported, &mut diags),
        None => dyr::Dynamics::default(),
    };
    let inputs = write::Inputs {
        raw: &case,
        dynamics: &dynamics,
        opts,
        origin: write::Origin::Psse {
            raw_name: file_name(&raw_file.name),
            dyr_name: dyr.map(|id| file_name(&sources.file(id).name)),
        },
    };
    let written = write::write(&inputs, &mut diags);
    finish(written, crate::source::Span::new(raw, 0, 0), diags)
}

/// The written module, unless the import or `check` refuses it (nothing is written then).
fn finish(written: write::Written, fallback: crate::source::Span, mut diags: Vec<Diag>) -> Result<Imported, Vec<Diag>> {
    if !has_errors(&diags) {
        let refusals = verify::refusals(&written.text, &written.origins, fallback);
        // A dispatch without a slack the import warned about already, on the swing bus: its
        // warnings become the errors.
        let mut promoted = false;
        if refusals.iter().any(|(code, _)| *code == "freqstudy::no_slack") {
            for d in diags.iter_mut().filter(|d| d.code == "freqstudy::import_no_slack") {
                d.severity = crate::diagnostic::Severity::Error;
                d.help = Some(format!(
                    "{}; `freqstudy check` refuses a dispatch without a slack, so nothing is written",
                    d.help.as_deref().unwrap_or("give the island a swing bus with a generator in service")
                ));
                promoted = true;
            }
        }
        let kept = refusals.into_iter().filter(|(code, _)| !(promoted && *code == "freqstudy::no_slack"));
        diags.extend(kept.map(|(_, d)| d));
    }
    if has_errors(&diags) {
        return Err(diags);
    }
    Ok(Imported { study: written.text, warnings: diags, summary: written.summary })
}
