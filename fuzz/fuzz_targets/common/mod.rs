//! What the `run`, `sweep` and `tune` targets share: the front end on arbitrary text, the
//! work budget that makes a study tiny enough to simulate, and the properties of a result.

#![allow(dead_code)] // each target uses a part of it

use freqstudy::diagnostic::{Diag, render_list};
use freqstudy::ir::{Case, Config, Ir, Study};
use freqstudy::solver::Trace;
use freqstudy::source::SourceMap;
use freqstudy::study::{self, Checked};

/// Most work one input may ask for, in steps × devices summed over every run ([`work`]): at
/// most some tens of milliseconds of simulation in the instrumented build, so that the
/// targets run fast and a hang or a blow-up of the work is a timeout.
pub const MAX_WORK: f64 = 2_000.0;

/// Checks arbitrary text as `check` does (includes resolve in an empty directory: a `use` is
/// a diagnostic, never a read of the machine's files). `None` for text that is not UTF-8 or
/// a study with errors, after asserting that a refusal has a diagnostic.
pub fn checked(data: &[u8]) -> Option<(Ir, SourceMap)> {
    rayon_one_thread();
    let text = std::str::from_utf8(data).ok()?;
    let dir = std::env::temp_dir().join("freqstudy-fuzz-empty");
    let _ = std::fs::create_dir_all(&dir);
    let Checked { sources, ir, diags } = study::check_str("fuzz.study", text, &dir);
    assert!(ir.is_some() || !diags.is_empty(), "refused without a diagnostic");
    ir.map(|ir| (ir, sources))
}

/// The steps of one run of a study (the recorded points: `end / step`, rounded up, plus the
/// initial point).
pub fn steps(study: &Study) -> f64 {
    (study.end / study.step).ceil() + 1.0
}

/// The work of one run of `case`: its steps × its devices (1 for an isolated unit; buses,
/// generators, loads and motors for a network, whose solution costs about that per step).
pub fn work(study: &Study, case: &Case) -> f64 {
    let devices = match &case.config {
        Config::Isolated(_) => 1,
        Config::Network(n) => {
            let net = &n.grid.network;
            net.buses.len() + n.generators.len() + net.loads.len() + net.motors.len()
        }
    };
    steps(study) * devices.max(1) as f64
}

/// The work of one run of every case of `study`.
pub fn study_work(study: &Study) -> f64 {
    study.cases.iter().map(|c| work(study, c)).sum()
}

/// The cases run in the process's thread, one after the other: one fuzzer per core, and a
/// timeout measures this input's work alone.
fn rayon_one_thread() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    });
}

/// A failure as the user sees it: a diagnostic with a message and a help line, rendered.
pub fn assert_diagnostic(d: &Diag, sources: &SourceMap) {
    assert!(!d.message.is_empty() && d.code.starts_with("freqstudy::"), "a failure without a diagnostic: {d:?}");
    assert!(d.help.as_deref().is_some_and(|h| !h.is_empty()), "a failure without a help line: {d:?}");
    let _ = render_list(std::slice::from_ref(d), sources, false);
}

/// A successful run's trace: every time and value finite, the shape of the channels.
pub fn assert_finite_trace(trace: &Trace, what: &str) {
    assert_eq!(trace.values.len(), trace.t.len() * trace.vars.len(), "{what}: a ragged trace");
    assert!(trace.t.iter().all(|t| t.is_finite()), "{what}: a non-finite time in the trace");
    assert!(trace.t.windows(2).all(|w| w[0] <= w[1]), "{what}: the trace's times go back");
    if let Some(i) = trace.values.iter().position(|v| !v.is_finite()) {
        let w = trace.vars.len().max(1);
        panic!("{what}: {} at t = {} in the trace of a successful run", trace.values[i], trace.t[i / w]);
    }
}
