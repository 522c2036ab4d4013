//! Outputs of a sweep: the long-format CSV and its plots (contour lines for two parameters,
//! a curve for one).

use super::contour::{self, ContourPlot, Grid};
use super::csv_out::{field, value, value_as_written};
use super::write_atomic;
use crate::ir::{Ir, Metric, Sweep, SweepPlot};
use crate::results::sweep::SweepResult;
use std::path::{Path, PathBuf};

/// One row per point: the varied parameters as written, then the metrics.
pub fn sweep_csv(s: &Sweep, r: &SweepResult) -> String {
    let header: Vec<String> =
        s.vars.iter().map(|v| field(&v.label)).chain(s.metrics.iter().map(|m| field(&m.label))).collect();
    let mut out = header.join(",");
    out.push('\n');
    for (p, v) in r.points.iter().zip(&r.values) {
        let cells: Vec<String> = p.iter().chain(v).map(|x| value(*x)).collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// Writes `DIR/<sweep>/sweep.csv` and one SVG per plot. The plots are drawn from the metric
/// values as `sweep.csv` holds them, so the file redraws them (`merge` does).
pub fn write_sweep(dir: &Path, ir: &Ir, r: &SweepResult) -> std::io::Result<Vec<PathBuf>> {
    write_sweep_part(dir, ir, r, true)
}

/// [`write_sweep`], with the plots or without (a shard's part of the grid has none).
pub fn write_sweep_part(dir: &Path, ir: &Ir, r: &SweepResult, plots: bool) -> std::io::Result<Vec<PathBuf>> {
    let s = &ir.sweeps[r.sweep];
    let base = dir.join(&s.name);
    let csv = base.join("sweep.csv");
    write_atomic(&csv, sweep_csv(s, r).as_bytes())?;
    let mut files = vec![csv];
    let written = SweepResult {
        values: r.values.iter().map(|v| v.iter().map(|&x| value_as_written(x)).collect()).collect(),
        ..r.clone()
    };
    for p in s.plots.iter().filter(|_| plots) {
        let path = base.join(format!("{}.svg", p.name));
        write_atomic(&path, render(s, p, &written).as_bytes())?;
        files.push(path);
    }
    Ok(files)
}

/// The rows of a `sweep.csv` [`sweep_csv`] wrote: each point's parameter values, then its
/// metric values, as the file holds them; `None` for a file of another sweep or a row that
/// is not one of numbers.
pub fn read_sweep_csv(s: &Sweep, text: &str) -> Option<Vec<(Vec<f64>, Vec<f64>)>> {
    let mut lines = text.lines();
    let header = sweep_csv(s, &SweepResult { sweep: 0, points: Vec::new(), values: Vec::new(), failed: (0, None) });
    if lines.next()? != header.trim_end() {
        return None;
    }
    lines
        .map(|l| {
            let cells: Vec<f64> = l.split(',').map(str::parse).collect::<Result<_, _>>().ok()?;
            (cells.len() == s.vars.len() + s.metrics.len()).then(|| {
                let (p, v) = cells.split_at(s.vars.len());
                (p.to_vec(), v.to_vec())
            })
        })
        .collect()
}

fn axis(label: &str, unit: &str) -> String {
    if unit == "pu" { format!("{label} (pu)") } else { format!("{label} ({unit})") }
}

/// The plot of one metric: constant-value lines over a two-parameter grid (for a damping
/// ratio: ζ = 0.1 … 0.9 and the stability boundary ζ = 0), or the metric against one parameter.
pub fn render(s: &Sweep, p: &SweepPlot, r: &SweepResult) -> String {
    let m = &s.metrics[p.metric];
    let values: Vec<f64> = r.values.iter().map(|v| v[p.metric]).collect();
    match s.vars.as_slice() {
        [x, y] => {
            // Points are x-major (x outermost); the contour grid wants rows of constant y.
            let (nx, ny) = (x.values.len(), y.values.len());
            let grid_values: Vec<f64> =
                (0..ny).flat_map(|iy| (0..nx).map(move |ix| (ix, iy))).map(|(ix, iy)| values[ix * ny + iy]).collect();
            let (levels, boundary) = if m.metric == Metric::MinDamping {
                ((1..=9).map(|k| f64::from(k) / 10.0).collect::<Vec<_>>(), Some(0.0))
            } else {
                (even_levels(&values, 8), None)
            };
            // An all-NaN field is drawn on its axes; the title says why it has no line.
            let title = if values.iter().any(|v| v.is_finite()) {
                p.title.clone()
            } else {
                format!("{} (no finite points)", p.title)
            };
            contour::render(&ContourPlot {
                title: &title,
                x_label: &axis(&x.label, x.unit),
                y_label: &axis(&y.label, y.unit),
                grid: Grid { xs: &x.values, ys: &y.values, values: &grid_values },
                levels: &levels,
                boundary,
            })
        }
        [x] => {
            let points: Vec<(f64, f64)> = x.values.iter().copied().zip(values).filter(|(_, v)| v.is_finite()).collect();
            super::plot::curve(&p.title, &axis(&x.label, x.unit), &m.label, &points)
        }
        _ => String::new(),
    }
}

/// `n` levels evenly inside the finite range of `values`.
fn even_levels(values: &[f64], n: usize) -> Vec<f64> {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
        return Vec::new();
    }
    (1..=n).map(|k| lo + (hi - lo) * k as f64 / (n + 1) as f64).collect()
}
