//! Up-front bounds on what an input may ask for: a study that would read a huge file, take
//! more steps or sweep more points than a machine can hold is refused before any work starts
//! (`freqstudy::too_large`), unless the user allows large inputs (`--allow-large`). Every
//! input file — a study, an included file, a RAW or DYR file, a file to format — is read
//! through [`read_file`].

use crate::diagnostic::Diag;
use std::io::Read;
use std::path::Path;

/// The bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest study file read, bytes.
    pub file_bytes: u64,
    /// Most integration steps in one run (every step is recorded).
    pub steps: f64,
    /// Most memory the traces of one study's run may take, bytes (every case's trace is
    /// held until the outputs are written).
    pub trace_bytes: f64,
    /// Most points of one sweep.
    pub sweep_points: usize,
    /// Whether these are the raised bounds of `--allow-large` (for the help text).
    pub raised: bool,
    /// The process's address-space limit (`ulimit -v`), bytes, when it lowered `trace_bytes`.
    pub address_space: Option<f64>,
    /// Whether a `use` may name a file outside the directory of the file on the command line
    /// (`--allow-outside`; docs/language.md, "Files: `use`").
    pub allow_outside: bool,
}

impl Default for Limits {
    /// What a study needs: the seed's longest run is 4·10⁴ steps, its largest sweep 3·10⁴
    /// points, its largest file 30 kB; 4 GB of traces is a sixth of the 24 GB machine of
    /// docs/performance.md.
    fn default() -> Self {
        Limits {
            file_bytes: 16 << 20,
            steps: 1e7,
            trace_bytes: 4e9,
            sweep_points: 1_000_000,
            raised: false,
            address_space: None,
            allow_outside: false,
        }
    }
}

impl Limits {
    /// `--allow-large`: a hundred times the defaults and more, still below what would exhaust
    /// memory outright (10⁸ recorded steps are 0.8 GB per channel).
    pub fn large() -> Self {
        Limits {
            file_bytes: 4 << 30,
            steps: 1e8,
            trace_bytes: 64e9,
            sweep_points: 100_000_000,
            raised: true,
            address_space: None,
            allow_outside: false,
        }
    }

    /// These limits with `use` of files anywhere allowed.
    #[must_use]
    pub fn anywhere(self) -> Self {
        Limits { allow_outside: true, ..self }
    }

    /// The end of a `too_large` help line: how to go further.
    pub fn way_out(&self) -> &'static str {
        if self.raised { "" } else { ", or pass `--allow-large`" }
    }

    /// These limits with the trace memory bounded by what the process may map: under an
    /// address-space limit (`ulimit -v`) a run that needs more would abort when an allocation
    /// fails, so the traces may take at most half of it (the rest is the program, its threads'
    /// stacks and allocator arenas, and the text of the outputs).
    #[must_use]
    pub fn within_address_space(self) -> Self {
        address_space_limit().map_or(self, |cap| self.with_address_space(cap))
    }

    fn with_address_space(mut self, cap: f64) -> Self {
        if cap / 2.0 < self.trace_bytes {
            self.trace_bytes = cap / 2.0;
            self.address_space = Some(cap);
        }
        self
    }

    /// The end of a `too_large` help line on trace memory: how to go further.
    pub fn trace_way_out(&self) -> String {
        match self.address_space {
            Some(cap) => format!(", or raise the address-space limit of {:.2} GB (`ulimit -v`)", cap / 1e9),
            None => self.way_out().to_string(),
        }
    }
}

#[cfg(unix)]
fn address_space_limit() -> Option<f64> {
    rustix::process::getrlimit(rustix::process::Resource::As).current.map(|b| b as f64)
}

#[cfg(not(unix))]
fn address_space_limit() -> Option<f64> {
    None
}

/// Why an input file was not read.
#[derive(Debug)]
pub enum ReadError {
    /// Larger than the limit: a `too_large` diagnostic (without a span: the whole file).
    TooLarge(Box<Diag>),
    /// Missing, a directory, unreadable: the system's words.
    Io(String),
}

/// Reads a whole input file, refusing it before reading when it is larger than `limits` allow
/// or not a regular file (a directory, a FIFO, a device: a FIFO would block the read, a device
/// such as `/dev/zero` never ends), and reading at most one byte past the limit, so the limit
/// holds while reading too (a file that grows after it was measured).
pub fn read_file(path: &Path, limits: &Limits) -> Result<Vec<u8>, ReadError> {
    let io = |e: std::io::Error| ReadError::Io(e.to_string());
    // The kind is looked at before opening: opening a FIFO for reading blocks until a writer comes.
    let meta = std::fs::metadata(path).map_err(io)?;
    regular(&meta)?;
    let too_large = |size: String| {
        let d = Diag::error("freqstudy::too_large", format!("`{}` is {size} bytes", path.display())).help(format!(
            "input files are limited to {} bytes; is it the right file{}?",
            limits.file_bytes,
            limits.way_out()
        ));
        ReadError::TooLarge(Box::new(d))
    };
    if meta.len() > limits.file_bytes {
        return Err(too_large(meta.len().to_string()));
    }
    let file = std::fs::File::open(path).map_err(io)?;
    // The file opened may not be the one measured (replaced in between): measured again.
    regular(&file.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    file.take(limits.file_bytes.saturating_add(1)).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > limits.file_bytes {
        return Err(too_large(format!("more than {}", limits.file_bytes)));
    }
    Ok(bytes)
}

/// Refuses anything but a regular file, saying what it is.
fn regular(meta: &std::fs::Metadata) -> Result<(), ReadError> {
    let kind = meta.file_type();
    if kind.is_file() {
        return Ok(());
    }
    let what = if kind.is_dir() { "a directory" } else { special_kind(kind) };
    Err(ReadError::Io(format!("is not a regular file ({what})")))
}

#[cfg(unix)]
fn special_kind(kind: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_fifo() {
        "a FIFO"
    } else if kind.is_char_device() || kind.is_block_device() {
        "a device"
    } else if kind.is_socket() {
        "a socket"
    } else {
        "not a file"
    }
}

#[cfg(not(unix))]
fn special_kind(_: std::fs::FileType) -> &'static str {
    "not a file"
}

/// The input among `inputs` that `output` would overwrite: the same file by path, through a
/// link, or as a hard link. `None` when `output` does not exist yet.
pub fn overwritten_input<'a>(output: &Path, inputs: &[&'a Path]) -> Option<&'a Path> {
    let out = std::fs::canonicalize(output).ok()?;
    let out_meta = std::fs::metadata(&out).ok();
    inputs.iter().copied().find(|input| {
        let Ok(p) = std::fs::canonicalize(input) else { return false };
        p == out || same_inode(out_meta.as_ref(), std::fs::metadata(&p).ok().as_ref())
    })
}

#[cfg(unix)]
fn same_inode(a: Option<&std::fs::Metadata>, b: Option<&std::fs::Metadata>) -> bool {
    use std::os::unix::fs::MetadataExt;
    matches!((a, b), (Some(a), Some(b)) if a.dev() == b.dev() && a.ino() == b.ino())
}

#[cfg(not(unix))]
fn same_inode(_: Option<&std::fs::Metadata>, _: Option<&std::fs::Metadata>) -> bool {
    false
}
