//! Outputs of a tune: `tune.csv` (start point and optimum of every case), the two responses of
//! each case as trace CSVs, and one SVG per case comparing them.

use super::csv_out::{field, trace_csv, value};
use super::text::{Align::Left, Align::Right, Table, eng};
use super::{plot, write_atomic};
use crate::ir::{Ir, Metric};
use crate::results::tune::{TunedCase, tune_metrics};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One row per case and point (`start`, `optimum`): the varied parameters, the objective and
/// constraint values, the number of evaluations of the search.
pub fn tune_csv(ir: &Ir, index: usize, results: &[TunedCase]) -> String {
    let t = &ir.tunes[index];
    let study = &ir.studies[t.study];
    let metrics = tune_metrics(t);
    let header: Vec<String> = ["case".to_string(), "point".to_string()]
        .into_iter()
        .chain(t.vars.iter().map(|v| field(&v.label)))
        .chain(metrics.iter().map(|m| field(&m.label)))
        .chain(["evaluations".to_string()])
        .collect();
    let mut out = header.join(",");
    out.push('\n');
    for r in results {
        let name = field(&study.cases[r.case].name);
        for (point, x, vals, evals) in [
            ("start", &r.start, &r.start_values, 0),
            ("optimum", &r.optimum.x, &r.optimum_values, r.optimum.evaluations),
        ] {
            let cells: Vec<String> = [name.clone(), point.to_string()]
                .into_iter()
                .chain(x.iter().chain(vals.iter()).map(|v| value(*v)))
                .chain([evals.to_string()])
                .collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
    }
    out
}

/// The tune as a printed table.
pub fn tune_table(ir: &Ir, index: usize, results: &[TunedCase]) -> String {
    let t = &ir.tunes[index];
    let study = &ir.studies[t.study];
    let mut s = String::new();
    let vars: Vec<&str> = t.vars.iter().map(|v| v.label.as_str()).collect();
    let _ = writeln!(s, "tune {} — minimize {} over {}", t.name, t.objective.label, vars.join(", "));
    for c in &t.constraints {
        let _ = writeln!(s, "  subject to {} {} {}", c.metric.label, c.relation(), c.bound);
    }
    let fmt = |x: &[f64]| x.iter().map(|v| eng(*v)).collect::<Vec<_>>().join(", ");
    let objective = t.objective.label.as_str();
    let mut table = Table::new(&[
        ("case", Left),
        ("start", Left),
        (objective, Right),
        ("optimum", Left),
        (objective, Right),
        ("evaluations", Right),
    ])
    .indented("  ");
    for r in results {
        table.row(vec![
            study.cases[r.case].name.clone(),
            format!("({})", fmt(&r.start)),
            eng(r.start_values[0]),
            if r.optimum.value.is_finite() { format!("({})", fmt(&r.optimum.x)) } else { "no feasible point".into() },
            eng(r.optimum_values[0]),
            r.optimum.evaluations.to_string(),
        ]);
    }
    s.push_str(&table.render());
    s
}

/// Writes `DIR/<tune>/tune.csv`, `<case>.start.csv`, `<case>.optimum.csv` and `<case>.svg`.
pub fn write_tune(dir: &Path, ir: &Ir, index: usize, results: &[TunedCase]) -> std::io::Result<Vec<PathBuf>> {
    let t = &ir.tunes[index];
    let study = &ir.studies[t.study];
    let base = dir.join(&t.name);
    let mut files = Vec::new();
    let csv = base.join("tune.csv");
    write_atomic(&csv, tune_csv(ir, index, results).as_bytes())?;
    files.push(csv);
    // The plotted channel: the objective's, or the first recorded one.
    let channel = match t.objective.metric {
        Metric::Trace { channel, .. } => channel,
        _ => 0,
    };
    for r in results {
        let case = &study.cases[r.case].name;
        let mut series = Vec::new();
        for (tag, outcome, x) in [("start", &r.responses.0, &r.start), ("optimum", &r.responses.1, &r.optimum.x)] {
            let Some(o) = outcome else { continue };
            let path = base.join(format!("{case}.{tag}.csv"));
            write_atomic(&path, trace_csv(study, &o.trace).as_bytes())?;
            files.push(path);
            let label =
                t.vars.iter().zip(x).map(|(v, x)| format!("{} = {x:.3}", v.label)).collect::<Vec<_>>().join(", ");
            let points = o.trace.t.iter().copied().zip(o.trace.column(channel)).collect();
            series.push((format!("{tag}: {label}"), points));
        }
        if let Some(ch) = study.channels.get(channel) {
            let title = format!("{}: {case}, start and optimum", t.name);
            let svg = plot::traces(&title, &format!("{} ({})", ch.name, ch.kind.unit()), series, (0.0, study.end));
            let path = base.join(format!("{case}.svg"));
            write_atomic(&path, svg.as_bytes())?;
            files.push(path);
        }
    }
    Ok(files)
}
