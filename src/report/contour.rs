//! Contour plots of a scalar field over two parameters: the damping-ratio loci of a tuning study
//! (the minimum damping ratio ζ over a grid of, say, dashpot reset time TR and temporary droop RT),
//! drawn as labelled constant-level lines, a thick boundary line (ζ = 0, the stability limit) and
//! the region below the boundary lightly shaded.
//!
//! The isolines come from the marching squares below rather than from the `contour` crate: that
//! crate traces closed rings around the region above a threshold on a uniformly spaced grid (the
//! rings follow the grid border), while a locus plot needs the open lines themselves, on a grid
//! whose spacing may be uneven, with points that have no value left out. Marching squares with
//! edge-keyed joining is short enough to own.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A scalar field on a rectangular grid.
#[derive(Debug, Clone, Copy)]
pub struct Grid<'a> {
    /// Grid abscissae, strictly increasing.
    pub xs: &'a [f64],
    /// Grid ordinates, strictly increasing.
    pub ys: &'a [f64],
    /// Values, row-major by y: `values[iy * xs.len() + ix]`. NaN marks a point without a value.
    pub values: &'a [f64],
}

impl Grid<'_> {
    /// Whether the shape can be contoured: at least 2×2 points, finite strictly increasing axes and
    /// one value per point. Anything else yields no lines rather than a panic on a bad index.
    fn is_valid(&self) -> bool {
        let axis = |a: &[f64]| a.len() >= 2 && a.iter().all(|v| v.is_finite()) && a.windows(2).all(|w| w[0] < w[1]);
        axis(self.xs) && axis(self.ys) && self.values.len() == self.xs.len() * self.ys.len()
    }

    fn value(&self, ix: usize, iy: usize) -> f64 {
        self.values[iy * self.xs.len() + ix]
    }

    /// The cells in row-major order (the order fixes the output order), skipping any cell with a
    /// corner that is NaN or infinite: interpolating towards an infinite value gives no usable point.
    fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        let (nx, ny) = (self.xs.len(), self.ys.len());
        (0..ny.saturating_sub(1)).flat_map(move |iy| (0..nx.saturating_sub(1)).map(move |ix| (ix, iy))).filter_map(
            |(ix, iy)| {
                let v = CORNERS.map(|(dx, dy)| self.value(ix + dx, iy + dy));
                v.iter().all(|z| z.is_finite()).then_some(Cell { ix, iy, v })
            },
        )
    }
}

/// Corner offsets of a cell, counter-clockwise from the lower left. Edge `k` joins corner `k` to
/// corner `k + 1 (mod 4)`: 0 bottom, 1 right, 2 top, 3 left.
const CORNERS: [(usize, usize); 4] = [(0, 0), (1, 0), (1, 1), (0, 1)];

/// Each edge's corners in the direction shared by both cells that touch it (from its lower-left
/// grid point), so both cells compute bit-identical crossing points.
const EDGE_ENDS: [(usize, usize); 4] = [(0, 1), (1, 2), (3, 2), (0, 3)];

/// One grid cell whose four corner values are finite.
struct Cell {
    ix: usize,
    iy: usize,
    v: [f64; 4],
}

impl Cell {
    fn corner(&self, grid: &Grid, k: usize) -> (f64, f64) {
        let (dx, dy) = CORNERS[k];
        (grid.xs[self.ix + dx], grid.ys[self.iy + dy])
    }

    /// Which corners count as "high" (at or above the level). A corner exactly at the level is
    /// high, so the crossing on an edge from it lands exactly on it (t = 0 or 1).
    fn high(&self, level: f64) -> [bool; 4] {
        self.v.map(|z| z >= level)
    }

    /// Saddle cells (diagonal corners alike) are resolved by the cell-centre average: if the centre
    /// is high, the high corners are joined through the centre and the low corners cut off.
    fn centre_high(&self, level: f64) -> bool {
        self.v.iter().sum::<f64>() / 4.0 >= level
    }

    /// Where the field crosses `level` on edge `k` (whose corners differ in class), by linear
    /// interpolation. `(1 - t)·a + t·b` is exact at t = 0 and t = 1, so a crossing at a grid point
    /// reproduces that point exactly whichever edge it was found on, and duplicates can be removed.
    fn crossing(&self, grid: &Grid, k: usize, level: f64) -> (f64, f64) {
        let (a, b) = EDGE_ENDS[k];
        let t = ((level - self.v[a]) / (self.v[b] - self.v[a])).clamp(0.0, 1.0);
        let (pa, pb) = (self.corner(grid, a), self.corner(grid, b));
        ((1.0 - t) * pa.0 + t * pb.0, (1.0 - t) * pa.1 + t * pb.1)
    }

    /// A key for edge `k` shared with the neighbour across it: horizontal edges even, vertical odd,
    /// both numbered by their lower-left grid point. Joining by key, not by coordinates, makes the
    /// joins exact and immune to rounding.
    fn edge_key(&self, nx: usize, k: usize) -> usize {
        let (ex, ey, vertical) = match k {
            0 => (self.ix, self.iy, 0),
            1 => (self.ix + 1, self.iy, 1),
            2 => (self.ix, self.iy + 1, 0),
            _ => (self.ix, self.iy, 1),
        };
        2 * (ey * nx + ex) + vertical
    }

    /// The pairs of edges the level's line joins inside this cell (zero, one or two segments).
    fn segments(&self, level: f64) -> [Option<(usize, usize)>; 2] {
        let high = self.high(level);
        let mut mixed = (0..4).filter(|&k| high[k] != high[(k + 1) % 4]);
        // Around a 4-cycle the class changes an even number of times: 0, 2 or 4.
        match (mixed.next(), mixed.next(), mixed.next()) {
            (Some(a), Some(b), None) => [Some((a, b)), None],
            (Some(_), Some(_), Some(_)) if high[0] == self.centre_high(level) => [Some((0, 1)), Some((2, 3))],
            (Some(_), Some(_), Some(_)) => [Some((3, 0)), Some((1, 2))],
            _ => [None, None],
        }
    }

    /// The part of this cell below `level`, as polygons, consistent with [`Cell::segments`].
    fn below(&self, grid: &Grid, level: f64) -> Vec<Vec<(f64, f64)>> {
        let high = self.high(level);
        let saddle = high[0] == high[2] && high[1] == high[3] && high[0] != high[1];
        if saddle && self.centre_high(level) {
            // The two low corners are separate: one triangle each.
            return (0..4)
                .filter(|&k| !high[k])
                .map(|k| {
                    vec![self.crossing(grid, (k + 3) % 4, level), self.corner(grid, k), self.crossing(grid, k, level)]
                })
                .collect();
        }
        let mut poly = Vec::new();
        for k in 0..4 {
            if !high[k] {
                poly.push(self.corner(grid, k));
            }
            if high[k] != high[(k + 1) % 4] {
                poly.push(self.crossing(grid, k, level));
            }
        }
        vec![poly]
    }
}

/// A crossing point and the (at most two) crossing points it is joined to. Each grid edge belongs
/// to at most two cells and each cell uses an edge at most once, so the degree is at most two and
/// the graph is a set of simple paths and cycles.
struct Node {
    p: (f64, f64),
    next: [Option<usize>; 2],
}

impl Node {
    fn link(&mut self, other: usize) {
        if let Some(slot) = self.next.iter_mut().find(|s| s.is_none()) {
            *slot = Some(other);
        }
    }
}

/// The polylines where the field equals `level` (marching squares with linear interpolation
/// along cell edges; saddle cells resolved by the cell-centre average; segments joined into
/// polylines; cells touching a NaN are skipped). Deterministic: same input, same output order.
///
/// Open polylines come first (each starts at its end found first in the row-major cell scan),
/// then closed ones, whose last point repeats the first. A grid of the wrong shape, or a level
/// that is not finite, gives no lines.
pub fn isolines(grid: &Grid, level: f64) -> Vec<Vec<(f64, f64)>> {
    if !level.is_finite() || !grid.is_valid() {
        return Vec::new();
    }
    let nx = grid.xs.len();
    let mut node_of = vec![usize::MAX; 2 * nx * grid.ys.len()];
    let mut nodes: Vec<Node> = Vec::new();
    for cell in grid.cells() {
        for (a, b) in cell.segments(level).into_iter().flatten() {
            let [na, nb] = [a, b].map(|k| {
                let key = cell.edge_key(nx, k);
                if node_of[key] == usize::MAX {
                    node_of[key] = nodes.len();
                    nodes.push(Node { p: cell.crossing(grid, k, level), next: [None, None] });
                }
                node_of[key]
            });
            nodes[na].link(nb);
            nodes[nb].link(na);
        }
    }
    let mut used = vec![false; nodes.len()];
    let mut lines = Vec::new();
    // Paths first, from an end (one neighbour), so no open line is started in its middle.
    let ends: Vec<usize> = (0..nodes.len()).filter(|&i| nodes[i].next[1].is_none()).collect();
    for start in ends.into_iter().chain(0..nodes.len()) {
        if used[start] {
            continue;
        }
        let mut line = vec![nodes[start].p];
        used[start] = true;
        let (mut prev, mut cur) = (start, nodes[start].next[0]);
        while let Some(c) = cur {
            if used[c] {
                // Back at the start: a cycle; close it.
                line.push(nodes[start].p);
                break;
            }
            used[c] = true;
            line.push(nodes[c].p);
            let next = nodes[c].next.into_iter().flatten().find(|&n| n != prev);
            (prev, cur) = (c, next);
        }
        // A grid point exactly on the level is reached along several edges; keep it once.
        line.dedup();
        if line.len() >= 2 {
            lines.push(line);
        }
    }
    lines
}

/// What to draw.
#[derive(Debug, Clone, Copy)]
pub struct ContourPlot<'a> {
    /// Caption above the plot.
    pub title: &'a str,
    /// Description of the x axis (with its unit).
    pub x_label: &'a str,
    /// Description of the y axis (with its unit).
    pub y_label: &'a str,
    /// The field; the axes span its first to last abscissa and ordinate.
    pub grid: Grid<'a>,
    /// Levels drawn as labelled lines, e.g. 0.1 … 0.9.
    pub levels: &'a [f64],
    /// Level drawn as a thick boundary with the region below it shaded (e.g. 0 for stability); None for no boundary.
    pub boundary: Option<f64>,
}

const WIDTH: u32 = 960;
const HEIGHT: u32 = 620;
/// Width of the key panel right of the chart; the key sits outside the plotting area so it never
/// hides a line.
const KEY_WIDTH: u32 = 150;
/// Font sizes as plotters takes them (its SVG backend writes size / 1.24 as the CSS font size).
const LABEL_FONT: f64 = 16.0;
const KEY_FONT: f64 = 15.0;
/// Shading of the region below the boundary: light enough for lines and grid to stay readable.
const SHADE: RGBColor = RGBColor(251, 215, 212);
/// Cells without a value: neutral grey, so a hole is not mistaken for either region.
const MISSING: RGBColor = RGBColor(226, 226, 226);

/// Renders the plot as a self-contained SVG document (never panics; on a drawing error returns a small SVG that says so).
///
/// The levels are coloured along a dark-blue-to-green ramp in increasing order (they are ordered
/// quantities, so an ordered ramp reads better than unrelated colours); each drawn level carries
/// one bold label on its line, and the key at the right lists every level, marking those the field
/// never reaches.
pub fn render(plot: &ContourPlot) -> String {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, HEIGHT)).into_drawing_area();
        if draw(&root, plot).is_err() {
            // Drawing into a String only fails on a plotters bug; the file then says so.
            drop(root);
            return format!(
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"480\" height=\"40\"><text x=\"10\" y=\"24\">contour plot {} could not be drawn</text></svg>\n",
                xml_escape(plot.title)
            );
        }
    }
    svg
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// A level as its label: rounded to 6 decimals so that computed levels (0.1 · 3) print as typed.
fn level_text(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6 + 0.0; // + 0.0 turns -0 into 0
    if r.is_finite() { format!("{r}") } else { format!("{v}") }
}

/// Colour of the `i`-th of `n` levels: viridis, stopped at 85 % because its yellow end is
/// unreadable on white.
fn level_color(i: usize, n: usize) -> RGBColor {
    const STOPS: [[f64; 3]; 5] =
        [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];
    let t = if n <= 1 { 0.0 } else { 0.85 * i as f64 / (n - 1) as f64 } * (STOPS.len() - 1) as f64;
    let k = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - k as f64;
    let c = |j: usize| ((1.0 - f) * STOPS[k][j] + f * STOPS[k + 1][j]).round().clamp(0.0, 255.0) as u8;
    RGBColor(c(0), c(1), c(2))
}

/// One level to draw.
struct Locus {
    text: String,
    color: RGBColor,
    boundary: bool,
    lines: Vec<Vec<(f64, f64)>>,
}

/// The levels in increasing order, without repeats, non-finite values or the boundary's level
/// (the boundary is drawn once, as the boundary), then the boundary itself.
fn loci(plot: &ContourPlot) -> Vec<Locus> {
    let mut levels: Vec<f64> =
        plot.levels.iter().copied().filter(|v| v.is_finite() && Some(*v) != plot.boundary).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let n = levels.len();
    let mut out: Vec<Locus> = levels
        .into_iter()
        .enumerate()
        .map(|(i, v)| Locus {
            text: level_text(v),
            color: level_color(i, n),
            boundary: false,
            lines: isolines(&plot.grid, v),
        })
        .collect();
    if let Some(b) = plot.boundary.filter(|b| b.is_finite()) {
        out.push(Locus { text: level_text(b), color: BLACK, boundary: true, lines: isolines(&plot.grid, b) });
    }
    out
}

/// Rectangles covering runs of consecutive cells (along a row) that satisfy `pred`: one polygon
/// per run instead of per cell keeps the SVG small.
fn cell_runs(grid: &Grid, pred: impl Fn(usize, usize) -> bool) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for iy in 0..grid.ys.len() - 1 {
        let mut ix = 0;
        while ix < grid.xs.len() - 1 {
            if !pred(ix, iy) {
                ix += 1;
                continue;
            }
            let start = ix;
            while ix < grid.xs.len() - 1 && pred(ix, iy) {
                ix += 1;
            }
            let (x0, x1, y0, y1) = (grid.xs[start], grid.xs[ix], grid.ys[iy], grid.ys[iy + 1]);
            out.push(vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)]);
        }
    }
    out
}

/// Cells touching a point without a (finite) value. Requires a valid grid.
fn missing_cells(grid: &Grid) -> Vec<Vec<(f64, f64)>> {
    cell_runs(grid, |ix, iy| CORNERS.iter().any(|&(dx, dy)| !grid.value(ix + dx, iy + dy).is_finite()))
}

/// The region below `level` as polygons, consistent with [`isolines`]. Requires a valid grid.
fn region_below(grid: &Grid, level: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out = cell_runs(grid, |ix, iy| CORNERS.iter().all(|&(dx, dy)| grid.value(ix + dx, iy + dy) < level));
    for cell in grid.cells() {
        let high = cell.high(level);
        if high.iter().any(|&h| h) && !high.iter().all(|&h| h) {
            out.extend(cell.below(grid, level));
        }
    }
    out
}

/// A rectangle in pixels (y down).
#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
}

impl Rect {
    fn centred((cx, cy): (f64, f64), w: f64, h: f64) -> Rect {
        Rect { x0: cx - w / 2.0, y0: cy - h / 2.0, x1: cx + w / 2.0, y1: cy + h / 2.0 }
    }

    fn grown(self, d: f64) -> Rect {
        Rect { x0: self.x0 - d, y0: self.y0 - d, x1: self.x1 + d, y1: self.y1 + d }
    }

    fn contains(&self, r: &Rect) -> bool {
        r.x0 >= self.x0 && r.x1 <= self.x1 && r.y0 >= self.y0 && r.y1 <= self.y1
    }

    fn overlaps(&self, r: &Rect) -> bool {
        r.x0 < self.x1 && self.x0 < r.x1 && r.y0 < self.y1 && self.y0 < r.y1
    }

    /// Whether the segment a–b passes through the rectangle (Liang–Barsky clipping).
    fn hit_by(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
        for (p, q) in [(-dx, a.0 - self.x0), (dx, self.x1 - a.0), (-dy, a.1 - self.y0), (dy, self.y1 - a.1)] {
            if p == 0.0 {
                if q < 0.0 {
                    return false;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
            if t0 > t1 {
                return false;
            }
        }
        true
    }
}

/// Estimated size in pixels of a label's box: the SVG backend cannot measure text, so this uses
/// the width of bold sans-serif digits (about 0.62 em) plus padding.
fn label_box(text: &str) -> (f64, f64) {
    let px = LABEL_FONT / 1.24;
    (0.62 * px * text.chars().count() as f64 + 8.0, px + 5.0)
}

fn length(line: &[(f64, f64)]) -> f64 {
    line.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum()
}

/// The point at arc length `s` along a polyline.
fn point_at(line: &[(f64, f64)], mut s: f64) -> (f64, f64) {
    for w in line.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        if s <= d && d > 0.0 {
            let t = s / d;
            return (w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1));
        }
        s -= d;
    }
    line.last().copied().unwrap_or((0.0, 0.0))
}

/// A label candidate's score, compared lexicographically (smaller is better): outside the area,
/// clashing with a placed label, line too short, other loci crossed, line rank, position rank.
type Score = (bool, bool, bool, usize, usize, usize);

/// Places one label per locus that has lines, in pixel space: candidates at fractions of each
/// line's length (longest line first, middle first), scored lexicographically by: box inside the
/// plotting area, no overlap with a label already placed, the line long enough to carry it, the
/// fewest other loci crossing the box (the box's white background would hide them), then
/// preference order. The boundary is placed first because it matters most.
fn place_labels(loci: &[Locus], pixel_lines: &[Vec<Vec<(f64, f64)>>], area: Rect) -> Vec<Option<Rect>> {
    const FRACTIONS: [f64; 11] = [0.5, 0.42, 0.58, 0.34, 0.66, 0.26, 0.74, 0.18, 0.82, 0.1, 0.9];
    let mut placed: Vec<Option<Rect>> = vec![None; loci.len()];
    let order = (0..loci.len()).filter(|&i| loci[i].boundary).chain((0..loci.len()).filter(|&i| !loci[i].boundary));
    for i in order {
        let (w, h) = label_box(&loci[i].text);
        let mut by_length: Vec<(f64, usize)> = pixel_lines[i].iter().enumerate().map(|(j, l)| (length(l), j)).collect();
        by_length.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        let mut best: Option<(Score, Rect)> = None;
        for (rank, &(len, j)) in by_length.iter().enumerate() {
            for (fi, f) in FRACTIONS.iter().enumerate() {
                let r = Rect::centred(point_at(&pixel_lines[i][j], f * len), w, h);
                let outside = !area.grown(-2.0).contains(&r);
                let clash = placed.iter().flatten().any(|p| p.grown(3.0).overlaps(&r));
                let short = len < 2.5 * w;
                let crossed = (0..loci.len())
                    .filter(|&k| k != i)
                    .flat_map(|k| &pixel_lines[k])
                    .filter(|l| l.windows(2).any(|s| r.hit_by(s[0], s[1])))
                    .count();
                let key = (outside, clash, short, crossed, rank, fi);
                if best.as_ref().is_none_or(|(b, _)| key < *b) {
                    best = Some((key, r));
                }
            }
        }
        placed[i] = best.map(|(_, r)| r);
    }
    placed
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    plot: &ContourPlot,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (chart_area, key_area) = root.split_horizontally(WIDTH - KEY_WIDTH);
    let grid = &plot.grid;
    let valid = grid.is_valid();
    let (x0, x1, y0, y1) = match (valid, grid.xs.first(), grid.xs.last(), grid.ys.first(), grid.ys.last()) {
        (true, Some(&x0), Some(&x1), Some(&y0), Some(&y1)) => (x0, x1, y0, y1),
        _ => (0.0, 1.0, 0.0, 1.0),
    };
    let mut chart = ChartBuilder::on(&chart_area)
        .caption(plot.title, ("sans-serif", 22))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let loci = if valid { loci(plot) } else { Vec::new() };
    let missing = if valid { missing_cells(grid) } else { Vec::new() };
    // Fills first, so the grid lines and the loci are drawn over them.
    if let (true, Some(b)) = (valid, plot.boundary.filter(|b| b.is_finite())) {
        chart.draw_series(region_below(grid, b).into_iter().map(|p| Polygon::new(p, SHADE.filled())))?;
    }
    chart.draw_series(missing.iter().map(|p| Polygon::new(p.clone(), MISSING.filled())))?;
    chart
        .configure_mesh()
        .x_desc(plot.x_label)
        .y_desc(plot.y_label)
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(243, 243, 243))
        .bold_line_style(RGBColor(200, 200, 200).mix(0.8))
        .draw()?;
    // The boundary last among the lines, so it stays on top where lines meet it.
    for l in loci.iter().filter(|l| !l.boundary).chain(loci.iter().filter(|l| l.boundary)) {
        let style = l.color.stroke_width(if l.boundary { 3 } else { 2 });
        for line in &l.lines {
            chart.draw_series(LineSeries::new(line.iter().copied(), style))?;
        }
    }
    if !valid {
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let (bx, by) = chart_area.get_base_pixel();
        let style = ("sans-serif", 18).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Center));
        let at = (i32::midpoint(xr.start, xr.end) - bx, i32::midpoint(yr.start, yr.end) - by);
        chart_area.draw(&Text::new("no data: the grid's shape is invalid", at, style))?;
    }

    // Labels, in pixels relative to the chart area.
    let (bx, by) = chart_area.get_base_pixel();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let area = Rect { x0: f64::from(xr.start), y0: f64::from(yr.start), x1: f64::from(xr.end), y1: f64::from(yr.end) };
    let pixel_lines: Vec<Vec<Vec<(f64, f64)>>> = loci
        .iter()
        .map(|l| {
            l.lines
                .iter()
                .map(|line| {
                    line.iter()
                        .map(|p| {
                            let (px, py) = chart.backend_coord(p);
                            (f64::from(px), f64::from(py))
                        })
                        .collect()
                })
                .collect()
        })
        .collect();
    for (l, r) in loci.iter().zip(place_labels(&loci, &pixel_lines, area)) {
        let Some(r) = r else { continue };
        let shift = |x: f64, base: i32| x.round() as i32 - base;
        let (cx, cy) = (f64::midpoint(r.x0, r.x1), f64::midpoint(r.y0, r.y1));
        chart_area.draw(&Rectangle::new(
            [(shift(r.x0, bx), shift(r.y0, by)), (shift(r.x1, bx), shift(r.y1, by))],
            WHITE.mix(0.9).filled(),
        ))?;
        let style = ("sans-serif", LABEL_FONT)
            .into_font()
            .style(FontStyle::Bold)
            .color(&l.color)
            .pos(Pos::new(HPos::Center, VPos::Center));
        chart_area.draw(&Text::new(l.text.clone(), (shift(cx, bx), shift(cy, by)), style))?;
    }

    draw_key(&key_area, plot, &loci, !missing.is_empty(), yr.start - root.get_base_pixel().1)
}

/// The key beside the chart: every level (those never reached marked "none"), the boundary, the
/// shaded region and, if any, the cells without a value.
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    plot: &ContourPlot,
    loci: &[Locus],
    missing: bool,
    top: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text = |s: &str, at: (i32, i32)| {
        Text::new(
            s.to_string(),
            at,
            ("sans-serif", KEY_FONT).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center)),
        )
    };
    let mut y = top + 8;
    area.draw(&text("levels", (10, y)))?;
    y += 22;
    for l in loci.iter().filter(|l| !l.boundary).chain(loci.iter().filter(|l| l.boundary)) {
        area.draw(&PathElement::new([(10, y), (38, y)], l.color.stroke_width(if l.boundary { 3 } else { 2 })))?;
        let what = match (l.boundary, l.lines.is_empty()) {
            (true, false) => format!("{} boundary", l.text),
            (true, true) => format!("{} boundary (none)", l.text),
            (false, true) => format!("{} (none)", l.text),
            (false, false) => l.text.clone(),
        };
        area.draw(&text(&what, (46, y)))?;
        y += 20;
    }
    if let Some(b) = plot.boundary.filter(|b| b.is_finite()) {
        y += 6;
        area.draw(&Rectangle::new([(10, y - 7), (38, y + 7)], SHADE.filled()))?;
        area.draw(&text(&format!("below {}", level_text(b)), (46, y)))?;
        y += 22;
    }
    if missing {
        area.draw(&Rectangle::new([(10, y - 7), (38, y + 7)], MISSING.filled()))?;
        area.draw(&text("no value", (46, y)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| a + (b - a) * i as f64 / (n - 1) as f64).collect()
    }

    fn sample(xs: &[f64], ys: &[f64], f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        ys.iter().flat_map(|&y| xs.iter().map(move |&x| (x, y))).map(|(x, y)| f(x, y)).collect()
    }

    /// A field shaped like a minimum-damping-ratio map over (TR, RT): unstable (ζ < 0) for a fast
    /// reset with little droop, an optimum near TR ≈ 5 s, RT ≈ 0.7, below 0.8 everywhere.
    fn zeta(tr: f64, rt: f64) -> f64 {
        let bowl = ((tr / 5.0).ln() / 1.6).powi(2) + ((rt - 0.7) / 0.75).powi(2);
        0.72 - 0.45 * bowl - 0.9 * (-2.2 * rt * tr).exp()
    }

    /// Texts of the on-line labels: the only bold text the plot writes.
    fn bold_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|chunk| {
                let (tag, rest) = chunk.split_once('>')?;
                tag.contains("font-weight=\"bold\"")
                    .then(|| rest.split("</text>").next().unwrap_or("").trim().to_string())
            })
            .collect()
    }

    #[test]
    fn linear_field_gives_one_exact_line_from_edge_to_edge() {
        let (xs, ys) = (linspace(0.0, 1.0, 21), linspace(0.0, 1.0, 21));
        let values = sample(&xs, &ys, |x, y| x + y);
        let grid = Grid { xs: &xs, ys: &ys, values: &values };
        let lines = isolines(&grid, 0.7);
        assert_eq!(lines.len(), 1, "{lines:?}");
        let line = &lines[0];
        // Linear interpolation is exact for a linear field: every vertex is on x + y = 0.7.
        for &(x, y) in line {
            assert!((x + y - 0.7).abs() <= 1e-12, "vertex ({x}, {y}) off the line");
        }
        // Correctly joined, the vertices advance monotonically along the line (no zigzag, no repeats).
        let dx: Vec<f64> = line.windows(2).map(|w| w[1].0 - w[0].0).collect();
        assert!(dx.iter().all(|&d| d > 0.0) || dx.iter().all(|&d| d < 0.0), "{line:?}");
        assert!(line.len() >= 15, "one vertex per crossed column at least: {}", line.len());
        // One end on the x = 0 edge at y = 0.7, the other on the y = 0 edge at x = 0.7.
        let on_left = |p: (f64, f64)| p.0.abs() <= 1e-12 && (p.1 - 0.7).abs() <= 1e-12;
        let on_bottom = |p: (f64, f64)| p.1.abs() <= 1e-12 && (p.0 - 0.7).abs() <= 1e-12;
        let (a, b) = (line[0], line[line.len() - 1]);
        assert!((on_left(a) && on_bottom(b)) || (on_bottom(a) && on_left(b)), "ends {a:?} {b:?}");
    }

    #[test]
    fn circle_is_one_closed_line_within_interpolation_error() {
        let n = 41;
        let (xs, ys) = (linspace(-1.0, 1.0, n), linspace(-1.0, 1.0, n));
        let h = 2.0 / (n - 1) as f64;
        let values = sample(&xs, &ys, |x, y| x * x + y * y);
        let grid = Grid { xs: &xs, ys: &ys, values: &values };
        let lines = isolines(&grid, 0.25);
        assert_eq!(lines.len(), 1, "{} lines", lines.len());
        let line = &lines[0];
        assert_eq!(line.first(), line.last(), "closed means first == last");
        // The circle passes exactly through four grid points; each must appear once, not repeated.
        assert!(line.windows(2).all(|w| w[0] != w[1]), "repeated vertex");
        // Along a cell edge z is a parabola with z'' = 2, so the chord through the edge's ends
        // overestimates z by (s)(h - s) ≤ h²/4. At a vertex the chord equals 0.25, so the true
        // r² lies in [0.25 - h²/4, 0.25], i.e. 0 ≤ 0.5 - r = (0.25 - r²)/(0.5 + r) ≤ bound below.
        // (Placing crossings at edge midpoints instead would be off by up to h/2 = 0.025.)
        let bound = (h * h / 4.0) / (0.5 + (0.25 - h * h / 4.0).sqrt());
        for &(x, y) in line {
            let r = x.hypot(y);
            assert!(r <= 0.5 + 1e-12 && r >= 0.5 - bound - 1e-12, "vertex ({x}, {y}) at radius {r}, bound {bound}");
        }
        // It goes once around the origin.
        let turn: f64 =
            line.windows(2).map(|w| (w[0].0 * w[1].1 - w[0].1 * w[1].0).atan2(w[0].0 * w[1].0 + w[0].1 * w[1].1)).sum();
        assert!((turn.abs() - std::f64::consts::TAU).abs() < 1e-9, "winding {turn}");
        assert!(line.len() > 40);
    }

    #[test]
    fn nan_holes_are_skipped() {
        let (xs, ys) = (linspace(0.0, 1.0, 21), linspace(0.0, 1.0, 21));
        let mut values = sample(&xs, &ys, |x, y| x + y);
        // Holes on the line x + y = 0.7 (one inside, one on the left border), one off it, and a corner.
        let holes = [(7, 7), (0, 14), (3, 10), (15, 15), (16, 15), (0, 0), (20, 20)];
        for &(ix, iy) in &holes {
            values[iy * xs.len() + ix] = f64::NAN;
        }
        let grid = Grid { xs: &xs, ys: &ys, values: &values };
        let lines = isolines(&grid, 0.7);
        // The hole at (7, 7) cuts the line in two; the one at (3, 10) cuts it again.
        assert!(lines.len() >= 2, "{lines:?}");
        for &(x, y) in lines.iter().flatten() {
            assert!((x + y - 0.7).abs() <= 1e-12);
            // The four cells touching a NaN point cover the open square of half-side one step
            // around it; no vertex may lie strictly inside.
            for &(ix, iy) in &holes {
                let (lo_x, hi_x) = (xs[ix.saturating_sub(1)], xs[(ix + 1).min(20)]);
                let (lo_y, hi_y) = (ys[iy.saturating_sub(1)], ys[(iy + 1).min(20)]);
                let inside = x > lo_x && x < hi_x && y > lo_y && y < hi_y;
                assert!(!inside, "vertex ({x}, {y}) inside a cell touching NaN at ({ix}, {iy})");
            }
        }
        // Nothing to contour at all: no panic, no lines, and the plot still renders.
        let all_nan = vec![f64::NAN; values.len()];
        let empty = Grid { xs: &xs, ys: &ys, values: &all_nan };
        assert!(isolines(&empty, 0.7).is_empty());
        for g in [grid, empty] {
            let plot = ContourPlot {
                title: "holes",
                x_label: "x",
                y_label: "y",
                grid: g,
                levels: &[0.3, 0.7],
                boundary: Some(1.0),
            };
            assert!(render(&plot).starts_with("<svg"));
        }
    }

    #[test]
    fn level_outside_range_gives_no_lines() {
        let (xs, ys) = (linspace(0.0, 1.0, 11), linspace(0.0, 1.0, 11));
        let values = sample(&xs, &ys, |x, y| x + y);
        let grid = Grid { xs: &xs, ys: &ys, values: &values };
        for level in [2.5, -0.5, 2.000_001, f64::NAN, f64::INFINITY] {
            assert!(isolines(&grid, level).is_empty(), "level {level}");
        }
        // Sanity: inside the range there is a line, so emptiness above is not vacuous.
        assert_eq!(isolines(&grid, 1.0).len(), 1);
        // A malformed grid (wrong number of values) gives nothing rather than a panic.
        let short = Grid { xs: &xs, ys: &ys, values: &values[..50] };
        assert!(isolines(&short, 1.0).is_empty());
        let plot =
            ContourPlot { title: "bad", x_label: "x", y_label: "y", grid: short, levels: &[1.0], boundary: Some(0.5) };
        let svg = render(&plot);
        assert!(svg.starts_with("<svg") && svg.contains("no data"));
    }

    #[test]
    fn saddle_is_resolved_by_the_centre_average() {
        // Corners (0,0)=1, (1,0)=0, (0,1)=0, (1,1)=1; centre average 0.5.
        let (xs, ys, values) = ([0.0, 1.0], [0.0, 1.0], [1.0, 0.0, 0.0, 1.0]);
        let grid = Grid { xs: &xs, ys: &ys, values: &values };
        let ends = |level: f64| {
            let mut e: Vec<[(f64, f64); 2]> = isolines(&grid, level)
                .into_iter()
                .map(|l| {
                    assert_eq!(l.len(), 2);
                    let mut p = [l[0], l[1]];
                    p.sort_by(|a, b| a.partial_cmp(b).unwrap());
                    p
                })
                .collect();
            e.sort_by(|a, b| a.partial_cmp(b).unwrap());
            e
        };
        let close = |a: &[[(f64, f64); 2]], b: &[[(f64, f64); 2]]| {
            a.len() == b.len()
                && a.iter()
                    .flatten()
                    .zip(b.iter().flatten())
                    .all(|(p, q)| (p.0 - q.0).abs() < 1e-12 && (p.1 - q.1).abs() < 1e-12)
        };
        // Level 0.4 < centre: the high corners connect through the centre, the low ones are cut off.
        let expect = [[(0.0, 0.6), (0.4, 1.0)], [(0.6, 0.0), (1.0, 0.4)]];
        assert!(close(&ends(0.4), &expect), "{:?}", ends(0.4));
        // Level 0.6 > centre: the low corners connect, the high ones are cut off.
        let expect = [[(0.0, 0.4), (0.4, 0.0)], [(0.6, 1.0), (1.0, 0.6)]];
        assert!(close(&ends(0.6), &expect), "{:?}", ends(0.6));
    }

    fn example_axes() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (xs, ys) = (linspace(0.2, 10.0, 50), linspace(0.05, 1.5, 30));
        let values = sample(&xs, &ys, zeta);
        (xs, ys, values)
    }

    const LEVELS: [f64; 9] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];

    #[test]
    fn render_labels_each_drawn_level_once_and_is_deterministic() {
        let (xs, ys, values) = example_axes();
        let grid = Grid { xs: &xs, ys: &ys, values: &values };
        let plot = ContourPlot {
            title: "Minimum damping ratio loci",
            x_label: "dashpot reset time TR (s)",
            y_label: "temporary droop RT (pu)",
            grid,
            levels: &LEVELS,
            boundary: Some(0.0),
        };
        let svg = render(&plot);
        assert!(svg.starts_with("<svg"));
        assert!(svg.contains("Minimum damping ratio loci"));
        // Like the real use, the field crosses the boundary and the middle levels but not 0.8.
        assert!(!isolines(&grid, 0.0).is_empty() && !isolines(&grid, 0.5).is_empty());
        assert!(isolines(&grid, 0.8).is_empty() && isolines(&grid, 0.9).is_empty());
        let mut expected: Vec<String> =
            LEVELS.iter().chain(&[0.0]).filter(|&&v| !isolines(&grid, v).is_empty()).map(|&v| level_text(v)).collect();
        let mut labels = bold_texts(&svg);
        expected.sort();
        labels.sort();
        assert_eq!(labels, expected, "one label per drawn level, none for levels never reached");
        assert!(labels.contains(&"0".to_string()) && labels.contains(&"0.5".to_string()));
        assert_eq!(render(&plot), svg, "byte-identical on a second call");
    }

    #[test]
    fn an_all_nan_field_is_drawn_on_its_axes_in_bounded_time() {
        let (xs, ys, values) = example_axes();
        let nan = vec![f64::NAN; values.len()];
        let svg = crate::report::plot::tests::within(20, move || {
            let grid = Grid { xs: &xs, ys: &ys, values: &nan };
            let plot = ContourPlot {
                title: "no finite points",
                x_label: "x",
                y_label: "y",
                grid,
                levels: &LEVELS,
                boundary: Some(0.0),
            };
            render(&plot)
        });
        assert!(svg.starts_with("<svg") && !svg.contains("could not be drawn"));
        assert!(bold_texts(&svg).is_empty(), "no level is drawn");
    }

    #[test]
    fn level_text_prints_levels_as_typed() {
        assert_eq!(level_text(0.1 * 3.0), "0.3");
        assert_eq!(level_text(-0.0), "0");
        assert_eq!(level_text(1.5), "1.5");
    }
}
