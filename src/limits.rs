//! Up-front bounds on what an input may ask for: a study that would read a huge file, take
//! more steps or sweep more points than a machine can hold is refused before any work starts
//! (`freqstudy::too_large`), unless the user allows large inputs (`--allow-large`). Every
//! input file — a study, an included file, a RAW or DYR file, a file to format — is read
//! through [`read_file`].

use crate::diagnostic::Diag;
use std::path::Path;

/// The bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest study file read, bytes.
    pub file_bytes: u64,
    /// Most integration steps in one run (every step is recorded).
    pub steps: f64,
    /// Most points of one sweep.
    pub sweep_points: usize,
    /// Whether these are the raised bounds of `--allow-large` (for the help text).
    pub raised: bool,
}

impl Default for Limits {
    /// What a study needs: the seed's longest run is 4·10⁴ steps, its largest sweep 3·10⁴
    /// points, its largest file 30 kB.
    fn default() -> Self {
        Limits { file_bytes: 16 << 20, steps: 1e7, sweep_points: 1_000_000, raised: false }
    }
}

impl Limits {
    /// `--allow-large`: a hundred times the defaults and more, still below what would exhaust
    /// memory outright (10⁸ recorded steps are 0.8 GB per channel).
    pub fn large() -> Self {
        Limits { file_bytes: 4 << 30, steps: 1e8, sweep_points: 100_000_000, raised: true }
    }

    /// The end of a `too_large` help line: how to go further.
    pub fn way_out(&self) -> &'static str {
        if self.raised { "" } else { ", or pass `--allow-large`" }
    }
}

/// Why an input file was not read.
#[derive(Debug)]
pub enum ReadError {
    /// Larger than the limit: a `too_large` diagnostic (without a span: the whole file).
    TooLarge(Box<Diag>),
    /// Missing, a directory, unreadable: the system's words.
    Io(String),
}

/// Reads a whole input file, refusing it before reading when it is larger than `limits` allow.
pub fn read_file(path: &Path, limits: &Limits) -> Result<Vec<u8>, ReadError> {
    let io = |e: std::io::Error| ReadError::Io(e.to_string());
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(ReadError::Io("is a directory".into()));
    }
    if meta.len() > limits.file_bytes {
        let d =
            Diag::error("freqstudy::too_large", format!("`{}` is {} bytes", path.display(), meta.len())).help(format!(
                "input files are limited to {} bytes; is it the right file{}?",
                limits.file_bytes,
                limits.way_out()
            ));
        return Err(ReadError::TooLarge(Box::new(d)));
    }
    std::fs::read(path).map_err(io)
}
