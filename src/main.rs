//! The `freqstudy` command line. It only parses arguments and calls the library.

use clap::{Parser, Subcommand};
use freqstudy::diagnostic::{Diag, Severity};
use freqstudy::import::{ImportOptions, Imported, LoadConversion, MatpowerOptions};
use freqstudy::limits::{Limits, ReadError, read_file};
use freqstudy::report::transaction::{self, DirLock};
use freqstudy::report::{self, plural};
use freqstudy::results::{self, CaseError};
use freqstudy::source::{FileId, SourceMap};
use freqstudy::study::shard::{Kind, MergeError, Shard};
use freqstudy::study::{self, Selection};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "freqstudy", version, about = "Primary frequency control studies of isolated power grids")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Accept inputs beyond the resource limits: study files over 16 MiB, runs over 10⁷ steps,
    /// sweeps over 10⁶ points (raised to 4 GiB, 10⁸ and 10⁸).
    #[arg(long, global = true)]
    allow_large: bool,
    /// Let `use` include files outside the directory of the study file given (and its
    /// subdirectories).
    #[arg(long, global = true)]
    allow_outside: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and validate study files (and initialise every case); print diagnostics only.
    Check {
        /// Study files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// After a file checks, print what it declares: buses (by kV), branches, shunts, loads,
        /// generators by machine, governor and exciter model, motors, relays, dispatches.
        #[arg(long)]
        summary: bool,
    },
    /// Run a study file's studies: traces (CSV), summary, plots (SVG).
    Run {
        #[command(flatten)]
        cases: CaseArgs,
        /// Run only the I-th of N slices of each study's cases, and write what `merge` needs
        /// (docs/cluster.md).
        #[arg(long, value_name = "I/N")]
        shard: Option<Shard>,
        /// Also print what the solver did in each case: steps, Newton iterations and residuals
        /// a step, factorisations, located crossings, wall time.
        #[arg(long)]
        stats: bool,
    },
    /// Run the file's sweeps: a metric at every point of a parameter grid, CSV and plots.
    Sweep {
        /// Study file.
        file: PathBuf,
        /// Only this sweep.
        #[arg(long)]
        sweep: Option<String>,
        /// Output directory (`DIR/<sweep>/sweep.csv`, one SVG per plot).
        #[arg(short, long, default_value = "out")]
        out: PathBuf,
        /// Run only the I-th of N slices of each sweep's grid points (docs/cluster.md).
        #[arg(long, value_name = "I/N")]
        shard: Option<Shard>,
    },
    /// Run the file's tunes: the parameters that minimise an objective, for every case.
    Tune {
        /// Study file.
        file: PathBuf,
        /// Only this tune.
        #[arg(long)]
        tune: Option<String>,
        /// Output directory (`DIR/<tune>/tune.csv`, the responses of each case).
        #[arg(short, long, default_value = "out")]
        out: PathBuf,
        /// Run only the I-th of N slices of each tune's cases (docs/cluster.md).
        #[arg(long, value_name = "I/N")]
        shard: Option<Shard>,
    },
    /// Join the output directories of the shards of a run (`--shard I/N`) into the files the
    /// unsharded run writes.
    Merge {
        /// Where to write the merged outputs.
        out: PathBuf,
        /// The shards' output directories, every shard once, in any order.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Solve the power flow of the file's dispatches and print the report
    /// (`DIR/<dispatch>/flow_buses.csv`).
    Flow {
        /// Study file.
        file: PathBuf,
        /// Only this dispatch.
        #[arg(long)]
        dispatch: Option<String>,
        /// Output directory.
        #[arg(short, long, default_value = "out")]
        out: PathBuf,
    },
    /// Linearise each case at its initial operating point: eigenvalues, damping, participation
    /// (`DIR/<study>/eig.csv`).
    Eig(CaseArgs),
    /// Convert another tool's case files into a study module.
    #[command(subcommand)]
    Import(ImportFormat),
    /// Write a study's data in another tool's format.
    #[command(subcommand)]
    Export(ExportFormat),
    /// Write a synthetic study module (for scale tests and benchmarks).
    #[command(subcommand)]
    Generate(GenerateWhat),
    /// Run every study under DIR and compare each case with its golden trace (and its
    /// `expect`s); `--bless` rewrites the golden files.
    Test {
        /// Directory of scenario files (searched recursively).
        #[arg(default_value = "scenarios")]
        dir: PathBuf,
        /// Where the golden traces are kept.
        #[arg(long, default_value = "tests/golden")]
        golden: PathBuf,
        /// Write the golden files from this run instead of comparing.
        #[arg(long)]
        bless: bool,
        /// Test only the I-th of N slices of the scenario files (in sorted order).
        #[arg(long, value_name = "I/N")]
        shard: Option<Shard>,
    },
    /// Compare two versions of a study: the metrics that moved (beyond the study's tolerance
    /// marked), cases added, removed or renamed, `expect` verdicts that flipped, relay
    /// operations that appeared or vanished, and the parameters that changed. Each side is a
    /// study file (run now), an output directory of `run`, or REV:path (a study file at a git
    /// revision). Exit 0: nothing moved; 1: something did; 2: an error (docs/review.md).
    Diff {
        /// The old side.
        old: String,
        /// The new side.
        new: String,
        /// Print markdown (a CI job's summary) instead of text tables.
        #[arg(long)]
        markdown: bool,
        /// Write the overlay plots of every moved case here: `DIR/<study>/<case>.<channel>.svg`,
        /// the old trace dashed, the new solid.
        #[arg(short, long)]
        out: Option<PathBuf>,
        /// Write one self-contained HTML page of the tables and the overlay plots (a CI job's
        /// artefact).
        #[arg(long, value_name = "FILE")]
        html: Option<PathBuf>,
    },
    /// Write one self-contained HTML page per study under DIR (the outputs of `run`):
    /// summary, expectations, plots, event log, source (`DIR/<study>/report.html`).
    Report {
        /// The output directory of a `run`.
        #[arg(default_value = "out")]
        dir: PathBuf,
    },
    /// Rewrite study files in the canonical layout (docs/language.md, "Layout").
    Fmt {
        /// Study files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Change nothing: print a diff of each file not in the layout, exit 1 if there is one.
        #[arg(long)]
        check: bool,
    },
    /// Print a middle stage: the parsed files (`ast`) or the validated IR (`ir`) as JSON, or
    /// the compiled DAE of each case (`dae`) as text.
    Emit {
        /// Which stage.
        #[arg(value_enum)]
        stage: StageArg,
        /// Study file.
        file: PathBuf,
        /// Only this study (`dae` only).
        #[arg(long)]
        study: Option<String>,
        /// Only this case (`dae` only).
        #[arg(long)]
        case: Option<String>,
        /// Write to this file instead of standard output.
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
}

/// `emit` stages.
#[derive(Clone, Copy, clap::ValueEnum)]
enum StageArg {
    /// The syntax tree of every file, includes first.
    Ast,
    /// The lowered, per-unit IR, every case expanded.
    Ir,
    /// Each case's DAE: variables, equations, Jacobian pattern, events, channels.
    Dae,
}

/// Formats `import` reads.
#[derive(Subcommand)]
enum ImportFormat {
    /// PSS/E RAW (revisions 32 to 35) and DYR files.
    Psse {
        /// The RAW file (power-flow data).
        raw: PathBuf,
        /// The DYR file (dynamic data).
        dyr: Option<PathBuf>,
        /// The study module to write.
        #[arg(short, long)]
        out: PathBuf,
        /// Turn a DYR record of a model freqstudy does not have into a warning (the record is
        /// left out) instead of an error.
        #[arg(long)]
        skip_unsupported: bool,
        /// How to write loads: as PSS/E's components, or all as constant admittance (ANDES's
        /// time-domain practice) or constant current, drawing the same power at the RAW file's
        /// bus voltages (PSS/E CONL).
        #[arg(long, value_enum, default_value_t = LoadsArg::AsWritten)]
        loads: LoadsArg,
    },
    /// A MATPOWER case file (`.m`): buses, generators as classical machines, branches.
    Matpower {
        /// The case file.
        case: PathBuf,
        /// The study module to write.
        #[arg(short, long)]
        out: PathBuf,
        /// The system frequency in Hz (a MATPOWER case does not give it).
        #[arg(long, default_value_t = 60.0)]
        frequency: f64,
    },
}

/// Formats `export` writes.
#[derive(Subcommand)]
enum ExportFormat {
    /// PSS/E DYR: a record for each machine, exciter, stabiliser, governor and converter
    /// control of the network's generators, CONs in PSS/E's order (what `import psse` reads).
    Dyr {
        /// The study file (or module).
        file: PathBuf,
        /// The DYR file to write.
        #[arg(short, long)]
        out: PathBuf,
    },
}

/// What `generate` writes.
#[derive(Subcommand)]
enum GenerateWhat {
    /// A meshed grid of N buses: lines, loads, units with exciters and governors on about one
    /// bus in five, a dispatch whose power flow solves, and a study in which the largest unit
    /// but the slack trips at 1 s (20 s at 10 ms). The same seed gives the same file.
    Grid {
        /// Number of buses (5 to 100 000).
        #[arg(long)]
        buses: usize,
        /// Seed of the random layout.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The study module to write (default: standard output).
        #[arg(short, long)]
        out: Option<PathBuf>,
    },
}

/// `--loads`.
#[derive(Clone, Copy, clap::ValueEnum)]
enum LoadsArg {
    /// Constant power, current and admittance as in the RAW file.
    AsWritten,
    /// Everything as constant admittance.
    ConstantImpedance,
    /// Everything as constant current.
    ConstantCurrent,
}

/// A study file and the studies and cases of it to work on.
#[derive(clap::Args)]
struct CaseArgs {
    /// Study file.
    file: PathBuf,
    /// Only this study.
    #[arg(long)]
    study: Option<String>,
    /// Only this case.
    #[arg(long)]
    case: Option<String>,
    /// Output directory.
    #[arg(short, long, default_value = "out")]
    out: PathBuf,
}

/// Exit status for bad input.
const EXIT_INPUT: u8 = 1;
/// Exit status when a case failed to simulate.
const EXIT_RUN: u8 = 2;
/// Exit status when outputs could not be written.
const EXIT_IO: u8 = 3;
/// Exit status when an `expect` statement or a golden comparison failed (every output is
/// written).
const EXIT_EXPECT: u8 = 4;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let limits = if cli.allow_large { Limits::large() } else { Limits::default() }.within_address_space();
    let limits = Limits { allow_outside: cli.allow_outside, ..limits };
    let lim = &limits;
    match cli.command {
        Command::Check { files, summary } => check(&files, summary, lim),
        Command::Run { cases: a, shard, stats } => {
            run(&a.file, &Selection { study: a.study, case: a.case, shard }, &a.out, stats, lim)
        }
        Command::Flow { file, dispatch, out } => flow(&file, dispatch.as_deref(), &out, lim),
        Command::Eig(a) => eig(&a.file, &Selection { study: a.study, case: a.case, shard: None }, &a.out, lim),
        Command::Sweep { file, sweep: name, out, shard } => sweep(&file, name.as_deref(), &out, shard, lim),
        Command::Tune { file, tune: name, out, shard } => tune(&file, name.as_deref(), &out, shard, lim),
        Command::Merge { out, dirs } => merge(&out, &dirs, lim),
        Command::Test { dir, golden, bless, shard } => test(&dir, &golden, bless, shard),
        Command::Fmt { files, check } => fmt(&files, check, lim),
        Command::Diff { old, new, markdown, out, html } => {
            let format = if markdown { report::diff::Format::Markdown } else { report::diff::Format::Text };
            diff(&old, &new, format, (out.as_deref(), html.as_deref()), lim)
        }
        Command::Report { dir } => match report::html::write_reports(&dir) {
            Ok(pages) if !pages.is_empty() => {
                for p in &pages {
                    out(&format!("wrote {}\n", p.display()));
                }
                ExitCode::SUCCESS
            }
            Ok(_) => {
                err(&format!(
                    "error: no study outputs under {} (run `freqstudy run FILE -o {}` first)\n",
                    dir.display(),
                    dir.display()
                ));
                ExitCode::from(EXIT_INPUT)
            }
            Err(e) => {
                err(&format!("error: cannot make the reports under {}: {e}\n", dir.display()));
                ExitCode::from(EXIT_IO)
            }
        },
        Command::Emit { stage, file, study, case, out } => {
            let stage = match stage {
                StageArg::Ast => study::emit::Stage::Ast,
                StageArg::Ir => study::emit::Stage::Ir,
                StageArg::Dae => study::emit::Stage::Dae,
            };
            if stage != study::emit::Stage::Dae && (study.is_some() || case.is_some()) {
                err(
                    "error: --study and --case select the cases of `emit dae`; `emit ast` and `emit ir` print the whole file\n",
                );
                return ExitCode::from(EXIT_INPUT);
            }
            emit(&file, stage, &Selection { study, case, shard: None }, out.as_deref(), lim)
        }
        Command::Import(ImportFormat::Psse { raw, dyr, out, skip_unsupported, loads }) => {
            let loads = match loads {
                LoadsArg::AsWritten => LoadConversion::AsWritten,
                LoadsArg::ConstantImpedance => LoadConversion::ConstantImpedance,
                LoadsArg::ConstantCurrent => LoadConversion::ConstantCurrent,
            };
            import_psse(&raw, dyr.as_deref(), &out, ImportOptions { skip_unsupported, loads }, lim)
        }
        Command::Generate(GenerateWhat::Grid { buses, seed, out }) => generate_grid(buses, seed, out.as_deref()),
        Command::Export(ExportFormat::Dyr { file, out }) => export_dyr(&file, &out, lim),
        Command::Import(ImportFormat::Matpower { case, out, frequency }) => {
            import_matpower(&case, &out, MatpowerOptions { frequency }, lim)
        }
    }
}

/// Reads a case file; PSS/E files are often Latin-1, so bytes that are not UTF-8 are replaced.
fn read_case_file(path: &Path, sources: &mut SourceMap, limits: &Limits) -> Result<FileId, ExitCode> {
    let bytes = read_input(path, sources, limits)?;
    let text = String::from_utf8_lossy(&bytes).into_owned();
    Ok(sources.add(path.display().to_string(), path, text))
}

/// An input file's bytes, or the reason printed and the exit status for bad input.
fn read_input(path: &Path, sources: &SourceMap, limits: &Limits) -> Result<Vec<u8>, ExitCode> {
    read_file(path, limits).map_err(|e| {
        let d = match e {
            ReadError::TooLarge(d) => *d,
            ReadError::Io(why) => unreadable(path, &why),
        };
        print_diags(&[d], sources);
        ExitCode::from(EXIT_INPUT)
    })
}

/// A file that cannot be read, as a diagnostic (it has no span: the file is the problem).
fn unreadable(path: &Path, why: &str) -> Diag {
    Diag::error("freqstudy::file_unreadable", format!("cannot read `{}`: {why}", path.display()))
        .help("check the path; study files are UTF-8 text, RAW and DYR files any text")
}

/// Refuses an output path that is one of the command's inputs (`import … -o in.raw`).
fn output_is_input(out_path: &Path, inputs: &[&Path]) -> Option<ExitCode> {
    let input = freqstudy::limits::overwritten_input(out_path, inputs)?;
    let d = Diag::error(
        "freqstudy::output_is_input",
        format!("`{}` is an input of this command and would be overwritten", out_path.display()),
    )
    .help(format!("write the module to another file than `{}` (`-o CASE.study`)", input.display()));
    print_diags(&[d], &SourceMap::new());
    Some(ExitCode::from(EXIT_INPUT))
}

fn import_psse(raw: &Path, dyr: Option<&Path>, out_path: &Path, opts: ImportOptions, limits: &Limits) -> ExitCode {
    let inputs: Vec<&Path> = std::iter::once(raw).chain(dyr).collect();
    if let Some(code) = output_is_input(out_path, &inputs) {
        return code;
    }
    let mut sources = SourceMap::new();
    let raw_id = match read_case_file(raw, &mut sources, limits) {
        Ok(id) => id,
        Err(code) => return code,
    };
    let dyr_id = match dyr.map(|d| read_case_file(d, &mut sources, limits)).transpose() {
        Ok(id) => id,
        Err(code) => return code,
    };
    write_imported(freqstudy::import::import_psse(&sources, raw_id, dyr_id, &opts), &sources, out_path)
}

fn export_dyr(file: &Path, out_path: &Path, limits: &Limits) -> ExitCode {
    if let Some(code) = output_is_input(out_path, &[file]) {
        return code;
    }
    let Some((ir, sources)) = load(file, limits) else {
        return ExitCode::from(EXIT_INPUT);
    };
    let exported = freqstudy::export::dyr(&ir);
    print_diags(&exported.warnings, &sources);
    if exported.records == 0 {
        let d = Diag::error(
            "freqstudy::export_dyr_empty",
            format!("`{}` has no PSS/E model to export", file.display()),
        )
        .help(
            "a DYR file holds the models of a network's generators: `generator NAME at BUS { machine genrou { … } … }`",
        );
        print_diags(&[d], &sources);
        return ExitCode::from(EXIT_INPUT);
    }
    let summary = format!(
        "{} DYR record{}, {} block{} left out",
        exported.records,
        plural(exported.records),
        exported.left_out,
        plural(exported.left_out)
    );
    write_module(out_path, &exported.text, &summary)
}

fn import_matpower(case: &Path, out_path: &Path, opts: MatpowerOptions, limits: &Limits) -> ExitCode {
    if !(opts.frequency.is_finite() && opts.frequency > 0.0) {
        err(&format!("error: --frequency {} is not a positive number of Hz\n", opts.frequency));
        return ExitCode::from(EXIT_INPUT);
    }
    if let Some(code) = output_is_input(out_path, &[case]) {
        return code;
    }
    let mut sources = SourceMap::new();
    let id = match read_case_file(case, &mut sources, limits) {
        Ok(id) => id,
        Err(code) => return code,
    };
    write_imported(freqstudy::import::import_matpower(&sources, id, &opts), &sources, out_path)
}

/// Prints an import's diagnostics and writes its module.
fn write_imported(result: Result<Imported, Vec<Diag>>, sources: &SourceMap, out_path: &Path) -> ExitCode {
    match result {
        Ok(imported) => {
            print_diags(&imported.warnings, sources);
            write_module(out_path, &imported.study, &imported.summary)
        }
        Err(diags) => {
            print_diags(&diags, sources);
            ExitCode::from(EXIT_INPUT)
        }
    }
}

fn generate_grid(buses: usize, seed: u64, to: Option<&Path>) -> ExitCode {
    let generated = match freqstudy::generate::grid(&freqstudy::generate::GridOptions { buses, seed }) {
        Ok(g) => g,
        Err(why) => {
            err(&format!("error: {why}\n"));
            return ExitCode::from(EXIT_INPUT);
        }
    };
    match to {
        None => {
            out(&generated.text);
            err(&format!("{}\n", generated.summary));
            ExitCode::SUCCESS
        }
        Some(path) => write_module(path, &generated.text, &generated.summary),
    }
}

/// Writes a module atomically and says what it holds and where it went.
fn write_module(path: &Path, text: &str, summary: &str) -> ExitCode {
    if let Err(e) = report::write_atomic(path, text.as_bytes()) {
        err(&format!("error: cannot write {}: {e}\n", path.display()));
        return ExitCode::from(EXIT_IO);
    }
    out(&format!("{summary}\nwrote {}\n", path.display()));
    ExitCode::SUCCESS
}

fn test(dir: &Path, golden: &Path, bless: bool, shard: Option<Shard>) -> ExitCode {
    let mut files = study::golden::scenario_files(dir);
    if let Some(s) = shard {
        files = files[s.range(files.len())].to_vec();
    }
    if files.is_empty() {
        err(&format!("error: no .study file under {}\n", dir.display()));
        return ExitCode::from(EXIT_INPUT);
    }
    let outcomes = study::golden::test_files(&files, |f| study::golden::golden_dir(golden, dir, f), bless);
    let mut failed = 0;
    for o in outcomes.iter().filter(|o| o.cases > 0 || !o.problems.is_empty()) {
        if o.problems.is_empty() {
            let what = if bless { format!("{} golden files written", o.blessed) } else { "ok".into() };
            out(&format!("{}: {} cases, {what}\n", o.file.display(), o.cases));
        } else {
            failed += 1;
            out(&format!("{}: FAILED\n", o.file.display()));
            for p in &o.problems {
                out(&format!("  {}\n", p.replace('\n', "\n  ")));
            }
        }
    }
    let cases: usize = outcomes.iter().map(|o| o.cases).sum();
    out(&format!("{} files, {cases} cases: {failed} failed\n", outcomes.len()));
    if failed > 0 { ExitCode::from(EXIT_EXPECT) } else { ExitCode::SUCCESS }
}

fn fmt(files: &[PathBuf], check: bool, limits: &Limits) -> ExitCode {
    let mut status = ExitCode::SUCCESS;
    for f in files {
        let mut sources = SourceMap::new();
        let text = match read_input(f, &sources, limits).map(String::from_utf8) {
            Ok(Ok(t)) => t,
            Ok(Err(_)) => {
                print_diags(&[unreadable(f, "the file is not UTF-8 text")], &sources);
                status = ExitCode::from(EXIT_INPUT);
                continue;
            }
            Err(code) => {
                status = code;
                continue;
            }
        };
        sources.add(f.display().to_string(), f, text.clone());
        let formatted = match freqstudy::syntax::format::format(&text) {
            Ok(t) => t,
            Err(diags) => {
                print_diags(&diags, &sources);
                status = ExitCode::from(EXIT_INPUT);
                continue;
            }
        };
        if formatted == text {
            continue;
        }
        if check {
            out(&freqstudy::syntax::format::diff(&text, &formatted, &f.display().to_string()));
            status = ExitCode::from(EXIT_INPUT);
        } else if let Err(e) = report::rewrite_in_place(f, formatted.as_bytes()) {
            err(&format!("error: cannot write {}: {e}\n", f.display()));
            return ExitCode::from(EXIT_IO);
        } else {
            out(&format!("formatted {}\n", f.display()));
        }
    }
    status
}

fn emit(file: &Path, stage: study::emit::Stage, sel: &Selection, to: Option<&Path>, limits: &Limits) -> ExitCode {
    let json = match study::emit::emit(file, stage, sel, limits) {
        Ok(j) => j,
        Err((diags, sources)) => {
            print_diags(&diags, &sources);
            return ExitCode::from(EXIT_INPUT);
        }
    };
    match to {
        None => out(&json),
        Some(path) => {
            if let Err(e) = report::write_atomic(path, json.as_bytes()) {
                err(&format!("error: cannot write {}: {e}\n", path.display()));
                return ExitCode::from(EXIT_IO);
            }
        }
    }
    ExitCode::SUCCESS
}

fn print_diags(diags: &[Diag], sources: &SourceMap) {
    let color = std::io::stderr().is_terminal();
    let text = freqstudy::diagnostic::render_list(diags, sources, color);
    err(&text);
}

/// Checks a file and prints its diagnostics; the IR when it has no error.
fn load(file: &Path, limits: &Limits) -> Option<(freqstudy::ir::Ir, SourceMap)> {
    let c = study::check_within(file, limits);
    print_diags(&c.diags, &c.sources);
    c.ir.map(|ir| (ir, c.sources))
}

fn check(files: &[PathBuf], summary: bool, limits: &Limits) -> ExitCode {
    let mut failed = false;
    for f in files {
        let c = study::check_within(f, limits);
        print_diags(&c.diags, &c.sources);
        let errors = c.diags.iter().filter(|d| d.severity == Severity::Error).count();
        if let Some(ir) = &c.ir {
            let cases: usize = ir.studies.iter().map(|s| s.cases.len()).sum();
            out(&format!("{}: ok ({} studies, {cases} cases)\n", f.display(), ir.studies.len()));
            if summary {
                out(&report::inventory::inventory_text(&freqstudy::ir::inventory::inventory(ir)));
            }
        } else {
            err(&format!("{}: {errors} error{}\n", f.display(), plural(errors)));
            failed = true;
        }
    }
    if failed { ExitCode::from(EXIT_INPUT) } else { ExitCode::SUCCESS }
}

fn run(file: &Path, sel: &Selection, dir: &Path, stats: bool, limits: &Limits) -> ExitCode {
    let Some((ir, sources)) = load(file, limits) else {
        return ExitCode::from(EXIT_INPUT);
    };
    let names: Vec<&str> = match study::select(&ir, sel) {
        Ok(chosen) => chosen.iter().map(|(i, _)| ir.studies[*i].name.as_str()).collect(),
        Err(d) => {
            print_diags(&[d], &sources);
            return ExitCode::from(EXIT_INPUT);
        }
    };
    let locks = match lock_outputs(dir, &names) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let total: usize = ir.studies.iter().filter(|s| s.in_root).map(|s| s.cases.len()).sum();
    let bar = progress_bar(total);
    let runs = match study::run(&ir, sel, &|n| bar.inc(n as u64)) {
        Ok(r) => r,
        Err(d) => {
            bar.finish_and_clear();
            print_diags(&[d], &sources);
            return ExitCode::from(EXIT_INPUT);
        }
    };
    bar.finish_and_clear();
    let mut status = ExitCode::SUCCESS;
    // `study::run` returns the studies of `study::select` in its order, one run each.
    for (r, lock) in runs.iter().zip(&locks) {
        let st = &ir.studies[r.study];
        for cr in &r.cases {
            if let Err(CaseError::Solve(f, report)) = &cr.result {
                print_diags(&[study::failure_diag(st, &st.cases[cr.case], f, report)], &sources);
                status = ExitCode::from(EXIT_RUN);
            }
        }
        match lock.replace(|d| study::output::write(d, &ir, &sources, sel, r)) {
            Ok(mut o) => {
                o.written.files.iter_mut().for_each(|p| *p = lock.final_path(p));
                out(&report::summary_table(st, r));
                if stats {
                    out(&report::solver_table(st, r));
                }
                if let Some(s) = sel.shard {
                    out(&format!("shard {s}: {} of the study's cases\n", r.cases.len()));
                }
                out(&format!("wrote {} files to {}\n", o.written.files.len(), dir.join(&st.name).display()));
                if let Some(case) = &sel.case {
                    out(&format!(
                        "  (the directory holds case `{case}` alone: files of an earlier run's other cases are gone)\n"
                    ));
                }
                if !o.written.failed.is_empty() {
                    err(&format!("failed cases: {}\n", o.written.failed.join(", ")));
                }
                if let Some(checked) = &o.checked {
                    status = expect_status(st, checked, &sources, status);
                }
            }
            Err(e) => {
                err(&format!("error: cannot write outputs of study `{}` under {}: {e}\n", st.name, dir.display()));
                return ExitCode::from(EXIT_IO);
            }
        }
    }
    status
}

/// Prints the expect table of a study; the status becomes [`EXIT_EXPECT`] when one failed and
/// nothing worse happened.
fn expect_status(
    st: &freqstudy::ir::Study,
    checked: &[results::expect::Checked],
    sources: &SourceMap,
    status: ExitCode,
) -> ExitCode {
    let (table, failed) = report::expect::table(st, checked, sources);
    out(&table);
    if failed == 0 {
        return status;
    }
    err(&format!("{failed} expect statement{} of study `{}` failed\n", plural(failed), st.name));
    if status == ExitCode::SUCCESS { ExitCode::from(EXIT_EXPECT) } else { status }
}

fn merge(dir: &Path, dirs: &[PathBuf], limits: &Limits) -> ExitCode {
    let merged = match study::shard::merge(dir, dirs, limits) {
        Ok(m) => m,
        Err(MergeError::Input(diags)) => {
            print_diags(&diags, &SourceMap::new());
            return ExitCode::from(EXIT_INPUT);
        }
        Err(MergeError::Io(why)) => {
            err(&format!("error: {why}\n"));
            return ExitCode::from(EXIT_IO);
        }
    };
    let mut status = ExitCode::SUCCESS;
    for p in &merged.parts {
        let name = match p.kind {
            Kind::Study => &merged.ir.studies[p.index].name,
            Kind::Sweep => &merged.ir.sweeps[p.index].name,
            Kind::Tune => &merged.ir.tunes[p.index].name,
        };
        out(&format!(
            "merged {} shards of `{name}`: wrote {} files to {}\n",
            p.shards,
            p.written.files.len(),
            dir.join(name).display()
        ));
        if !p.written.failed.is_empty() {
            err(&format!("failed cases: {}\n", p.written.failed.join(", ")));
            status = ExitCode::from(EXIT_RUN);
        }
        if let (n @ 1.., Some(why)) = &p.failed_points {
            err(&format!("warning: {n} points could not be evaluated (first: {why}); their metrics are NaN\n"));
        }
        if let Some(checked) = &p.checked {
            status = expect_status(&merged.ir.studies[p.index], checked, &merged.sources, status);
        }
    }
    status
}

fn eig(file: &Path, sel: &Selection, dir: &Path, limits: &Limits) -> ExitCode {
    let Some((ir, sources)) = load(file, limits) else {
        return ExitCode::from(EXIT_INPUT);
    };
    let selected = match study::select(&ir, sel) {
        Ok(s) => s,
        Err(d) => {
            print_diags(&[d], &sources);
            return ExitCode::from(EXIT_INPUT);
        }
    };
    // Analyse everything first: a failure writes nothing.
    let mut results = Vec::new();
    for (i, cases) in selected {
        let st = &ir.studies[i];
        match cases.iter().map(|&k| study::eig_case(st, k)).collect::<Result<Vec<_>, _>>() {
            Ok(eigs) => results.push((st, eigs)),
            Err(d) => {
                print_diags(&[d], &sources);
                return ExitCode::from(EXIT_RUN);
            }
        }
    }
    let names: Vec<&str> = results.iter().map(|(st, _)| st.name.as_str()).collect();
    let _locks = match lock_outputs(dir, &names) {
        Ok(l) => l,
        Err(code) => return code,
    };
    for (st, eigs) in &results {
        out(&report::eig::eig_table(st, eigs));
        let path = dir.join(&st.name).join("eig.csv");
        if let Err(e) = report::write_atomic(&path, report::eig::eig_csv(st, eigs).as_bytes()) {
            err(&format!("error: cannot write {}: {e}\n", path.display()));
            return ExitCode::from(EXIT_IO);
        }
        out(&format!("wrote {}\n", path.display()));
    }
    ExitCode::SUCCESS
}

fn sweep(file: &Path, only: Option<&str>, dir: &Path, shard: Option<Shard>, limits: &Limits) -> ExitCode {
    let Some((ir, sources)) = load(file, limits) else {
        return ExitCode::from(EXIT_INPUT);
    };
    let chosen: Vec<usize> =
        (0..ir.sweeps.len()).filter(|&i| ir.sweeps[i].in_root && only.is_none_or(|n| n == ir.sweeps[i].name)).collect();
    if chosen.is_empty() {
        let names: Vec<&str> = ir.sweeps.iter().filter(|s| s.in_root).map(|s| s.name.as_str()).collect();
        err(&format!(
            "error: no sweep to run{}; sweeps in this file: {}\n",
            only.map(|n| format!(" named `{n}`")).unwrap_or_default(),
            if names.is_empty() { "none".to_string() } else { names.join(", ") }
        ));
        return ExitCode::from(EXIT_INPUT);
    }
    let names: Vec<&str> = chosen.iter().map(|&i| ir.sweeps[i].name.as_str()).collect();
    let locks = match lock_outputs(dir, &names) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let mut status = ExitCode::SUCCESS;
    for (i, lock) in chosen.into_iter().zip(&locks) {
        let s = &ir.sweeps[i];
        let all: usize = s.vars.iter().map(|v| v.values.len()).product();
        let total = shard.map_or(all, |sh| sh.range(all).len());
        let bar = progress_bar(total);
        let started = std::time::Instant::now();
        let r = study::sweep::run_sweep_part(&ir, i, shard, &|n| bar.inc(n as u64));
        bar.finish_and_clear();
        let elapsed = started.elapsed().as_secs_f64();
        let part = shard.map(|sh| format!(" (shard {sh} of {all})")).unwrap_or_default();
        out(&format!("sweep {}: {total} points{part} in {elapsed:.2} s\n", s.name));
        if let (n @ 1.., Some(why)) = &r.failed {
            err(&format!(
                "warning: {n} of {total} points could not be evaluated (first: {why}); their metrics are NaN\n"
            ));
        }
        let written = lock.replace_files(|d| match shard {
            Some(sh) => study::shard::write_sweep_shard(d, &ir, &sources, sh, &r),
            None => report::sweep::write_sweep(d, &ir, &r),
        });
        match written {
            Ok(files) => out(&format!("wrote {} files to {}\n", files.len(), dir.join(&s.name).display())),
            Err(e) => {
                err(&format!("error: cannot write the outputs of sweep `{}`: {e}\n", s.name));
                status = ExitCode::from(EXIT_IO);
            }
        }
    }
    status
}

fn tune(file: &Path, only: Option<&str>, dir: &Path, shard: Option<Shard>, limits: &Limits) -> ExitCode {
    let Some((ir, sources)) = load(file, limits) else {
        return ExitCode::from(EXIT_INPUT);
    };
    let chosen: Vec<usize> =
        (0..ir.tunes.len()).filter(|&i| ir.tunes[i].in_root && only.is_none_or(|n| n == ir.tunes[i].name)).collect();
    if chosen.is_empty() {
        let names: Vec<&str> = ir.tunes.iter().filter(|t| t.in_root).map(|t| t.name.as_str()).collect();
        let list = if names.is_empty() { "none".to_string() } else { names.join(", ") };
        let which = only.map(|n| format!(" named `{n}`")).unwrap_or_default();
        err(&format!("error: no tune to run{which}; tunes in this file: {list}\n"));
        return ExitCode::from(EXIT_INPUT);
    }
    let names: Vec<&str> = chosen.iter().map(|&i| ir.tunes[i].name.as_str()).collect();
    let locks = match lock_outputs(dir, &names) {
        Ok(l) => l,
        Err(code) => return code,
    };
    let settings = study::tune::settings();
    let mut status = ExitCode::SUCCESS;
    for (i, lock) in chosen.into_iter().zip(&locks) {
        let t = &ir.tunes[i];
        let cases = shard.map_or(t.cases.len(), |sh| sh.range(t.cases.len()).len());
        let bar = progress_bar(cases * settings.max_evaluations);
        let started = std::time::Instant::now();
        let results = study::tune::run_tune_part(&ir, i, &settings, shard, &|n| bar.inc(n as u64));
        bar.finish_and_clear();
        out(&report::tune::tune_table(&ir, i, &results));
        let evaluations: usize = results.iter().map(|r| r.optimum.evaluations).sum();
        out(&format!("{evaluations} evaluations in {:.2} s\n", started.elapsed().as_secs_f64()));
        let written = lock.replace_files(|d| match shard {
            Some(sh) => study::shard::write_tune_shard(d, &ir, &sources, i, sh, &results),
            None => report::tune::write_tune(d, &ir, i, &results),
        });
        match written {
            Ok(files) => out(&format!("wrote {} files to {}\n", files.len(), dir.join(&t.name).display())),
            Err(e) => {
                err(&format!("error: cannot write the outputs of tune `{}`: {e}\n", t.name));
                return ExitCode::from(EXIT_IO);
            }
        }
        for r in &results {
            if let Some(why) = freqstudy::results::tune::no_optimum(t, r) {
                let case = &ir.studies[t.study].cases[r.case].name;
                err(&format!("error: tune `{}`, case `{case}` has no optimum: {why}\n", t.name));
                status = ExitCode::from(EXIT_RUN);
            }
        }
    }
    status
}

fn flow(file: &Path, only: Option<&str>, dir: &Path, limits: &Limits) -> ExitCode {
    let c = study::lower_within(file, limits);
    print_diags(&c.diags, &c.sources);
    let Some((ir, sources)) = c.ir.map(|ir| (ir, c.sources)) else {
        return ExitCode::from(EXIT_INPUT);
    };
    let chosen: Vec<usize> =
        (0..ir.dispatches.len()).filter(|&i| only.is_none_or(|n| n == ir.dispatches[i].name)).collect();
    if chosen.is_empty() {
        let names: Vec<&str> = ir.dispatches.iter().map(|d| d.name.as_str()).collect();
        let list = if names.is_empty() { "none".to_string() } else { names.join(", ") };
        err(&format!("error: no dispatch to solve; dispatches in this file: {list}\n"));
        return ExitCode::from(EXIT_INPUT);
    }
    let mut status = ExitCode::SUCCESS;
    for i in chosen {
        match study::flow::solve_dispatch(&ir, i) {
            Ok(f) => {
                out(&report::flow::flow_table(&ir, i, &f));
                let path = dir.join(&ir.dispatches[i].name).join("flow_buses.csv");
                if let Err(e) = report::write_atomic(&path, report::flow::buses_csv(&ir, &f).as_bytes()) {
                    err(&format!("error: cannot write {}: {e}\n", path.display()));
                    return ExitCode::from(EXIT_IO);
                }
            }
            Err(d) => {
                print_diags(&[d], &sources);
                status = ExitCode::from(EXIT_RUN);
            }
        }
    }
    status
}

/// Exit status of `diff` when a side could not be loaded.
const EXIT_DIFF_ERROR: u8 = 2;

fn diff(
    old: &str,
    new: &str,
    format: report::diff::Format,
    to: (Option<&Path>, Option<&Path>),
    limits: &Limits,
) -> ExitCode {
    use freqstudy::study::diff::{self, SideError, SideSpec};
    let mut sides = Vec::new();
    for spec in [SideSpec::parse(old), SideSpec::parse(new)] {
        let bar = progress_bar(0);
        let loaded = diff::load(&spec, limits, &|n| bar.inc(n as u64));
        bar.finish_and_clear();
        match loaded {
            Ok(side) => sides.push(side),
            Err(SideError::Input(diags, sources)) => {
                err(&format!("error: `{spec}` cannot be run:\n"));
                print_diags(&diags, &sources);
                return ExitCode::from(EXIT_DIFF_ERROR);
            }
            Err(SideError::Other(d)) => {
                print_diags(&[d], &SourceMap::new());
                return ExitCode::from(EXIT_DIFF_ERROR);
            }
        }
    }
    let (a, b) = (&sides[0], &sides[1]);
    let c = diff::compare(a, b);
    let found =
        report::diff::Found { old: &a.label, new: &b.label, studies: &c.studies, lone: &c.lone, params: &c.params };
    out(&report::diff::render(&found, format));
    let (plots, page) = to;
    let mut overlays = Vec::new();
    for d in &c.studies {
        let sides = (a.studies.iter().find(|s| s.study == d.study), b.studies.iter().find(|s| s.study == d.study));
        if let (Some(old), Some(new)) = sides {
            overlays.extend(report::diff::overlays(old, new, d).into_iter().map(|(f, svg)| (d.study.clone(), f, svg)));
        }
    }
    let mut files: Vec<(PathBuf, String)> = plots
        .map_or_else(Vec::new, |dir| overlays.iter().map(|(st, f, svg)| (dir.join(st).join(f), svg.clone())).collect());
    if let Some(p) = page {
        files.push((p.to_path_buf(), report::diff::page(&found, &overlays)));
    }
    for (path, text) in files {
        if let Err(e) = report::write_atomic(&path, text.as_bytes()) {
            err(&format!("error: cannot write {}: {e}\n", path.display()));
            return ExitCode::from(EXIT_DIFF_ERROR);
        }
        out(&format!("wrote {}\n", path.display()));
    }
    if found.moved() { ExitCode::from(1) } else { ExitCode::SUCCESS }
}

/// The locks of the output directories `dir/NAME` a command is about to write, taken before
/// it computes anything; a directory another process writes is refused.
fn lock_outputs(dir: &Path, names: &[&str]) -> Result<Vec<DirLock>, ExitCode> {
    let mut locks = Vec::new();
    for name in names {
        match transaction::lock(dir, name) {
            Ok(l) => locks.push(l),
            Err(e @ transaction::LockError::Busy(_)) => {
                let d = Diag::error("freqstudy::output_locked", e.to_string())
                    .help("wait for the other command to finish, or write to another directory with `-o DIR`");
                print_diags(&[d], &SourceMap::new());
                return Err(ExitCode::from(EXIT_IO));
            }
            Err(transaction::LockError::Io(e)) => {
                err(&format!("error: cannot lock the outputs of `{name}` under {}: {e}\n", dir.display()));
                return Err(ExitCode::from(EXIT_IO));
            }
        }
    }
    Ok(locks)
}

fn progress_bar(total: usize) -> indicatif::ProgressBar {
    if total < 2 || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(total as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template("{spinner} cases {pos}/{len} {wide_bar} {elapsed}") {
        bar.set_style(style);
    }
    bar
}

/// Prints to stderr, ignoring a closed stream.
fn err(text: &str) {
    use std::io::Write;
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// Prints to stdout; a closed pipe (`| head`) ends the output quietly instead of panicking.
fn out(text: &str) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_all(text.as_bytes()).and_then(|()| stdout.flush())
        && e.kind() != std::io::ErrorKind::BrokenPipe
    {
        err(&format!("error: cannot write to stdout: {e}\n"));
    }
}
