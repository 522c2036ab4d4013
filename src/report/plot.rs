//! SVG plots (plotters, SVG backend only: no fonts or system libraries needed).

use super::csv_out::{read_trace_csv, time_as_written};
use crate::ir::{Plot, Study, style};
use crate::results::CaseRun;
use crate::solver::Trace;
use plotters::prelude::*;

/// Figure size, px.
const SIZE: (u32, u32) = (1000, 560);

/// Legend rows drawn beside a plot; further lines are counted in a last row.
const LEGEND_ROWS: usize = 22;

struct Line {
    label: String,
    points: Vec<(f64, f64)>,
    /// Protection operations drawn on the line (load shed, trips): frequency plots only.
    markers: Vec<(f64, f64)>,
    colour: RGBColor,
    /// Dash and gap lengths, px; solid when `None`.
    dash: Option<(u32, u32)>,
}

/// The colour of the `k`-th line of a plot without cases to follow (the default order of
/// `ir::style::COLOURS`).
fn nth_colour(k: usize) -> RGBColor {
    let [r, g, b] = style::COLOURS[k % style::DEFAULT_CYCLE].1;
    RGBColor(r, g, b)
}

/// The dash of a plot's `k`-th channel when several cases share a colour: solid, dashed, dotted.
const CHANNEL_DASH: [Option<(u32, u32)>; 3] = [None, Some((10, 5)), Some((2, 4))];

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

/// What the study's plots draw of one case, as its file holds it: read back from its trace
/// CSV ([`super::trace_text`]); `None` for a case no plot draws or that failed.
pub fn drawn_case(study: &Study, cr: &CaseRun, text: &str) -> Option<Drawn> {
    let plotted = study.plots.iter().any(|p| p.cases.contains(&cr.case));
    if !plotted || cr.result.is_err() {
        return None;
    }
    let trace = read_trace_csv(study, text)?;
    let operations = cr.operations.iter().map(|op| time_as_written(op.t)).collect();
    Some(Drawn { case: cr.case, trace, operations })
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
    let lines: Vec<Line> = series
        .into_iter()
        .enumerate()
        .map(|(k, (label, points))| Line { label, points, markers: Vec::new(), colour: nth_colour(k), dash: None })
        .collect();
    time_plot(title, y_label, &lines, range, None)
}

/// The old and the new trace of one channel on one plot (`diff -o`): the old dashed grey,
/// the new solid in the first colour.
pub fn overlay(title: &str, y_label: &str, old: Vec<(f64, f64)>, new: Vec<(f64, f64)>, range: (f64, f64)) -> String {
    let lines = [
        Line {
            label: "old".into(),
            points: old,
            markers: Vec::new(),
            colour: RGBColor(120, 120, 120),
            dash: Some((10, 5)),
        },
        Line { label: "new".into(), points: new, markers: Vec::new(), colour: nth_colour(0), dash: None },
    ];
    time_plot(title, y_label, &lines, range, None)
}

/// `y`: the y axis range as written (traces clipped to it), else fitted to the traces.
fn time_plot(title: &str, y_label: &str, lines: &[Line], range: (f64, f64), y: Option<(f64, f64)>) -> String {
    let mut svg = String::new();
    let ok = {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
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

/// The lines of a plot: each case's colour follows it through the study (its `colour`, or its
/// place in the study's case order), its channels told apart by dash; a plot of one case colours
/// its channels instead.
fn collect(study: &Study, plot: &Plot, drawn: &[Drawn], t0: f64, t1: f64) -> Vec<Line> {
    let mut lines = Vec::new();
    let one_case = plot.cases.len() == 1;
    for &ci in &plot.cases {
        let Some(d) = drawn.iter().find(|d| d.case == ci) else { continue };
        let case = &study.cases[ci];
        for (k, &ch) in plot.channels.iter().enumerate() {
            let col = d.trace.column(ch);
            let points: Vec<(f64, f64)> =
                d.trace.t.iter().zip(col).filter(|(t, _)| **t >= t0 && **t <= t1).map(|(t, v)| (*t, v)).collect();
            let markers =
                if study.channels[ch].kind.unit() == "Hz" { operations_on(&points, &d.operations) } else { Vec::new() };
            let label = if plot.channels.len() == 1 {
                case.label.clone()
            } else {
                format!("{} — {}", case.label, study.channels[ch].name)
            };
            let [r, g, b] = case.style.rgb(ci);
            let (colour, channel_dash) = if one_case && plot.channels.len() > 1 {
                (nth_colour(k), None)
            } else {
                (RGBColor(r, g, b), CHANNEL_DASH[k % CHANNEL_DASH.len()])
            };
            let dash = if case.style.dashed { Some((10, 5)) } else { channel_dash };
            lines.push(Line { label, points, markers, colour, dash });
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
    let body = root.titled(title, ("sans-serif", 26))?;
    let (plot_area, legend_area) = body.split_horizontally(SIZE.0 - legend_width(lines));
    let (y0, y1) = y.unwrap_or_else(|| y_range(lines));
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(14)
        .x_label_area_size(52)
        .y_label_area_size(92)
        .build_cartesian_2d(t0..t1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time (s)")
        .y_desc(y_label)
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let band = (y0, y1);
    for l in lines {
        let pieces = if y.is_some() { clip(&l.points, band) } else { vec![l.points.clone()] };
        let style = l.colour.stroke_width(2);
        for piece in pieces {
            match l.dash {
                None => chart.draw_series(LineSeries::new(piece, style))?,
                Some((dash, gap)) => chart.draw_series(DashedLineSeries::new(piece, dash, gap, style))?,
            };
        }
        let shown = l.markers.iter().filter(|p| (y0..=y1).contains(&p.1));
        chart.draw_series(shown.map(|&p| TriangleMarker::new(p, 6, l.colour.filled())))?;
    }
    draw_legend(&legend_area, lines)?;
    root.present()?;
    Ok(())
}

/// Width of the legend column beside the plot, px: the longest label's, within bounds.
fn legend_width(lines: &[Line]) -> u32 {
    let longest = lines.iter().take(LEGEND_ROWS).map(|l| l.label.chars().count()).max().unwrap_or(0);
    (longest as u32 * 8 + 50).clamp(120, 400)
}

/// The legend, outside the data: one row per line (a sample of its stroke and its label), the
/// lines past [`LEGEND_ROWS`] counted in a last row.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    lines: &[Line],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 16).into_font();
    let row = |k: usize| 24 + 22 * k as i32;
    for (k, l) in lines.iter().take(LEGEND_ROWS).enumerate() {
        let y = row(k);
        let style = l.colour.stroke_width(2);
        match l.dash {
            None => area.draw(&PathElement::new([(4, y), (32, y)], style))?,
            Some((dash, gap)) => {
                let mut x = 4;
                while x < 32 {
                    area.draw(&PathElement::new([(x, y), ((x + dash as i32).min(32), y)], style))?;
                    x += (dash + gap) as i32;
                }
            }
        }
        area.draw(&Text::new(l.label.clone(), (40, y - 7), font.clone()))?;
    }
    if lines.len() > LEGEND_ROWS {
        let more = format!("… and {} more", lines.len() - LEGEND_ROWS);
        area.draw(&Text::new(more, (40, row(LEGEND_ROWS) - 7), font.clone()))?;
    }
    Ok(())
}

/// A single curve `y(x)` (a one-parameter sweep). Points that are not finite are left out; a
/// plot without any finite point is drawn empty, on unit axes, and its title says so.
pub fn curve(title: &str, x_label: &str, y_label: &str, points: &[(f64, f64)]) -> String {
    let points: Vec<(f64, f64)> = points.iter().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
    let title = if points.is_empty() { format!("{title} (no finite points)") } else { title.to_string() };
    let mut svg = String::new();
    let ok = {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        draw_curve(&root, &title, x_label, y_label, &points).is_ok()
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
    let line = Line {
        label: y_label.to_string(),
        points: points.to_vec(),
        markers: Vec::new(),
        colour: nth_colour(0),
        dash: None,
    };
    let (y0, y1) = y_range(std::slice::from_ref(&line));
    let (x0, x1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (x0, x1) = if x0 < x1 {
        (x0, x1)
    } else if x0.is_finite() {
        (x0 - 1.0, x0 + 1.0)
    } else {
        (0.0, 1.0) // no point: the axes alone
    };
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 26))
        .margin(14)
        .x_label_area_size(52)
        .y_label_area_size(92)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .axis_desc_style(("sans-serif", 20))
        .label_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    chart.draw_series(LineSeries::new(points.iter().copied(), line.colour.stroke_width(2)))?;
    root.present()?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::{clip, curve};

    /// Runs `f` on another thread and fails if it has not finished within `secs` seconds.
    pub(crate) fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(std::time::Duration::from_secs(secs))
            .unwrap_or_else(|e| panic!("did not finish within {secs} s ({e})"))
    }

    #[test]
    fn a_curve_of_nan_points_only_is_drawn_empty_and_says_so() {
        let nan = vec![(0.1, f64::NAN), (0.2, f64::NAN), (f64::NAN, 1.0)];
        let svg = within(20, move || curve("r sweep", "r (pu)", "nadir", &nan));
        assert!(svg.contains("r sweep (no finite points)"), "{svg}");
        assert!(!svg.contains("could not be drawn"));
        // NaN points among finite ones are dropped, the rest drawn.
        let some = vec![(0.1, 1.0), (0.2, f64::NAN), (0.3, 2.0)];
        let svg = within(20, move || curve("r sweep", "r (pu)", "nadir", &some));
        assert!(svg.contains("<polyline") && !svg.contains("no finite points") && !svg.contains("NaN"), "{svg}");
    }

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
