//! SVG plots (plotters, SVG backend only: no fonts or system libraries needed).

use super::csv_out::{read_trace_csv, time_as_written};
use crate::ir::{Plot, Study};
use crate::results::StudyRun;
use crate::solver::Trace;
use plotters::prelude::*;

/// Colours for successive lines, chosen to stay distinguishable (Tableau 10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    /// Protection operations drawn on the line (load shed, trips): frequency plots only.
    markers: Vec<(f64, f64)>,
}

/// What a plot draws of one case that ran: its trace and the times of its protection
/// operations, as the case's CSV files hold them (10 significant digits, times to the
/// nanosecond). A plot is thereby a function of the files a run writes, and `merge` redraws
/// it from the files of its shards to the same bytes.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// Index into the study's cases.
    pub case: usize,
    /// The trace as written.
    pub trace: Trace,
    /// When each protection operation's breaker opened, as written, in time order.
    pub operations: Vec<f64>,
}

/// The cases of a run that the study's plots draw, as their files hold them: read back from
/// the trace CSVs ([`super::trace_texts`], one per case of the run).
pub fn drawn(study: &Study, run: &StudyRun, traces: &[Option<String>]) -> Vec<Drawn> {
    let plotted = |c: usize| study.plots.iter().any(|p| p.cases.contains(&c));
    run.cases
        .iter()
        .zip(traces)
        .filter(|(cr, _)| plotted(cr.case) && cr.result.is_ok())
        .filter_map(|(cr, text)| {
            let trace = read_trace_csv(study, text.as_deref()?)?;
            let operations = cr.operations.iter().map(|op| time_as_written(op.t)).collect();
            Some(Drawn { case: cr.case, trace, operations })
        })
        .collect()
}

/// Renders one `plot` statement of a study as an SVG document.
pub fn render(study: &Study, plot: &Plot, drawn: &[Drawn]) -> String {
    let (t0, t1) = plot.range.unwrap_or((0.0, study.end));
    let lines = collect(study, plot, drawn, t0, t1);
    let names: Vec<String> = plot.channels.iter().map(|&c| study.channels[c].name.clone()).collect();
    let unit = plot.channels.first().map_or("pu", |&c| study.channels[c].kind.unit());
    time_plot(&plot.title, &format!("{} ({unit})", names.join(", ")), &lines, (t0, t1), plot.y_range)
}

/// Traces against time, one line each, as an SVG document.
pub fn traces(title: &str, y_label: &str, series: Vec<(String, Vec<(f64, f64)>)>, range: (f64, f64)) -> String {
    let lines: Vec<Line> =
        series.into_iter().map(|(label, points)| Line { label, points, markers: Vec::new() }).collect();
    time_plot(title, y_label, &lines, range, None)
}

/// `y`: the y axis range as written (traces clipped to it), else fitted to the traces.
fn time_plot(title: &str, y_label: &str, lines: &[Line], range: (f64, f64), y: Option<(f64, f64)>) -> String {
    let mut svg = String::new();
    let ok = {
        let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
        draw(&root, title, y_label, lines, range, y).is_ok()
    };
    if ok {
        svg
    } else {
        // Drawing into a String only fails on a plotters bug; the file then says so.
        "<svg xmlns=\"http://www.w3.org/2000/svg\"><text x=\"10\" y=\"20\">plot could not be drawn</text></svg>\n"
            .into()
    }
}

fn collect(study: &Study, plot: &Plot, drawn: &[Drawn], t0: f64, t1: f64) -> Vec<Line> {
    let mut lines = Vec::new();
    for &ci in &plot.cases {
        let Some(d) = drawn.iter().find(|d| d.case == ci) else { continue };
        for &ch in &plot.channels {
            let col = d.trace.column(ch);
            let points: Vec<(f64, f64)> =
                d.trace.t.iter().zip(col).filter(|(t, _)| **t >= t0 && **t <= t1).map(|(t, v)| (*t, v)).collect();
            let markers =
                if study.channels[ch].kind.unit() == "Hz" { operations_on(&points, &d.operations) } else { Vec::new() };
            let case = &study.cases[ci];
            let label = if plot.channels.len() == 1 {
                case.label.clone()
            } else {
                format!("{} — {}", case.label, study.channels[ch].name)
            };
            lines.push(Line { label, points, markers });
        }
    }
    lines
}

/// A point on the trace at the time of each protection operation of the case (the first
/// sample at or after it; one marker per operation time).
fn operations_on(points: &[(f64, f64)], operations: &[f64]) -> Vec<(f64, f64)> {
    let mut times = operations.to_vec();
    times.dedup();
    times.iter().filter_map(|&t| points.iter().find(|(s, _)| *s >= t).copied()).collect()
}

fn y_range(lines: &[Line]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, y) in lines.iter().flat_map(|l| &l.points) {
        lo = lo.min(*y);
        hi = hi.max(*y);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-6 * (1.0 + hi.abs()));
    (lo - pad, hi + pad)
}

/// The corner whose legend-sized box covers the fewest data points.
fn legend_corner(lines: &[Line], (t0, t1): (f64, f64), (y0, y1): (f64, f64)) -> SeriesLabelPosition {
    let w = 0.5 * (t1 - t0);
    let h = (0.06 + 0.045 * lines.len() as f64).min(0.6) * (y1 - y0);
    let corners = [
        (SeriesLabelPosition::LowerRight, t1 - w, y0),
        (SeriesLabelPosition::UpperRight, t1 - w, y1 - h),
        (SeriesLabelPosition::LowerLeft, t0, y0),
        (SeriesLabelPosition::UpperLeft, t0, y1 - h),
    ];
    let covered = |x: f64, y: f64| {
        lines.iter().flat_map(|l| &l.points).filter(|(t, v)| *t >= x && *t <= x + w && *v >= y && *v <= y + h).count()
    };
    corners
        .into_iter()
        .map(|(pos, x, y)| (covered(x, y), pos))
        .min_by_key(|(n, _)| *n)
        .map_or(SeriesLabelPosition::LowerRight, |(_, pos)| pos)
}

/// The pieces of a polyline inside `lo ≤ y ≤ hi`, each segment cut where it crosses a bound
/// (the SVG backend draws outside the chart otherwise).
fn clip(points: &[(f64, f64)], (lo, hi): (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let inside = |y: f64| (lo..=hi).contains(&y);
    let mut pieces: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut open = false;
    if let Some(&p) = points.first().filter(|p| inside(p.1)) {
        pieces.push(vec![p]);
        open = true;
    }
    for w in points.windows(2) {
        let ((ta, ya), (tb, yb)) = (w[0], w[1]);
        let at = |s: f64| (ta + s * (tb - ta), ya + s * (yb - ya));
        // The part of the segment inside the band, as fractions of its length.
        let (s0, s1) = if ya == yb {
            if inside(ya) { (0.0, 1.0) } else { continue }
        } else {
            let (a, b) = ((lo - ya) / (yb - ya), (hi - ya) / (yb - ya));
            (a.min(b).max(0.0), a.max(b).min(1.0))
        };
        if s0 > s1 {
            open = false;
            continue;
        }
        if !(open && s0 == 0.0) {
            pieces.push(vec![at(s0)]);
        }
        if let Some(piece) = pieces.last_mut() {
            piece.push(at(s1));
        }
        open = s1 == 1.0;
    }
    pieces
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    y_label: &str,
    lines: &[Line],
    (t0, t1): (f64, f64),
    y: Option<(f64, f64)>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (y0, y1) = y.unwrap_or_else(|| y_range(lines));
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    chart.configure_mesh().x_desc("time (s)").y_desc(y_label).light_line_style(RGBColor(235, 235, 235)).draw()?;
    let band = (y0, y1);
    for (i, l) in lines.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        let pieces = if y.is_some() { clip(&l.points, band) } else { vec![l.points.clone()] };
        // The first piece (or none, for a line wholly outside) carries the legend entry.
        let mut pieces = pieces.into_iter();
        chart
            .draw_series(LineSeries::new(pieces.next().unwrap_or_default(), color.stroke_width(2)))?
            .label(l.label.clone())
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2)));
        for piece in pieces {
            chart.draw_series(LineSeries::new(piece, color.stroke_width(2)))?;
        }
        let shown = l.markers.iter().filter(|p| (y0..=y1).contains(&p.1));
        chart.draw_series(shown.map(|&p| TriangleMarker::new(p, 6, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(legend_corner(lines, (t0, t1), (y0, y1)))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;
    root.present()?;
    Ok(())
}

/// A single curve `y(x)` (a one-parameter sweep).
pub fn curve(title: &str, x_label: &str, y_label: &str, points: &[(f64, f64)]) -> String {
    let mut svg = String::new();
    let ok = {
        let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
        draw_curve(&root, title, x_label, y_label, points).is_ok()
    };
    if ok {
        svg
    } else {
        "<svg xmlns=\"http://www.w3.org/2000/svg\"><text x=\"10\" y=\"20\">plot could not be drawn</text></svg>\n"
            .into()
    }
}

fn draw_curve<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let line = Line { label: y_label.to_string(), points: points.to_vec(), markers: Vec::new() };
    let (y0, y1) = y_range(std::slice::from_ref(&line));
    let (x0, x1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (x0, x1) = if x0 < x1 { (x0, x1) } else { (x0 - 1.0, x0 + 1.0) };
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(16)
        .x_label_area_size(42)
        .y_label_area_size(78)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart.configure_mesh().x_desc(x_label).y_desc(y_label).light_line_style(RGBColor(235, 235, 235)).draw()?;
    chart.draw_series(LineSeries::new(points.iter().copied(), PALETTE[0].stroke_width(2)))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::clip;

    #[test]
    fn a_trace_is_cut_where_it_leaves_the_band_and_resumes_where_it_comes_back() {
        // Up through 1 at t = 1.5, back down through 1 at t = 3.5, down through -1 at t = 5.5.
        let points = [(0.0, 0.0), (1.0, 0.5), (2.0, 1.5), (3.0, 1.5), (4.0, 0.5), (5.0, -0.5), (6.0, -1.5)];
        let pieces = clip(&points, (-1.0, 1.0));
        assert_eq!(
            pieces,
            vec![vec![(0.0, 0.0), (1.0, 0.5), (1.5, 1.0)], vec![(3.5, 1.0), (4.0, 0.5), (5.0, -0.5), (5.5, -1.0)]]
        );
        // A segment that crosses the whole band in one step keeps its inside part only.
        assert_eq!(clip(&[(0.0, -3.0), (4.0, 5.0)], (-1.0, 1.0)), vec![vec![(1.0, -1.0), (2.0, 1.0)]]);
        // Wholly outside: nothing; wholly inside: the trace itself.
        assert!(clip(&[(0.0, 2.0), (1.0, 3.0)], (-1.0, 1.0)).is_empty());
        assert_eq!(clip(&points[..2], (-1.0, 1.0)), vec![points[..2].to_vec()]);
    }
}
