//! Bounded minimisation of a simulation objective over a box of parameters (e.g. the temporary
//! droop and the reset time of a hydro governor against a settling time or an ITAE).
//! Plain numerics that know nothing of studies (`study::tune` drives it; its result is part of
//! `results::tune`), so it sits at the bottom of the module layers.
//!
//! The method, in the unit box `u ∈ [0, 1]ⁿ` (`x = lower + u·(upper − lower)`):
//!
//! 1. **Coarse grid.** `m` points per dimension, end points included (so a minimum on a face
//!    or in a corner is seen), evaluated in parallel and recorded in grid order (the last
//!    dimension varies fastest). The grid is shrunk so that it takes at most half of the
//!    budget when local refinement is asked for (all of it otherwise).
//! 2. **Starts.** Feasible grid points that are no worse than their axis neighbours on the
//!    grid (discrete local minima, ties broken by grid order) come first, best first, then the
//!    remaining feasible points, best first; the first [`Settings::starts`] of them are refined.
//!    Preferring the discrete minima sends the starts to different basins instead of to three
//!    neighbours in the same one.
//! 3. **Local refinement.** Nelder–Mead (standard coefficients), sequential. The first
//!    simplex spans half a grid spacing along each axis from the start, forwards or
//!    backwards, whichever is better. Trial points are projected onto the box; an infeasible
//!    reflected point is pulled back towards the centroid until feasible (as in Box's complex
//!    method) before Nelder–Mead would contract. A run stops when the simplex is within
//!    [`Settings::x_tol`] of its best vertex or the spread of its values is below
//!    [`Settings::f_tol`]; it is then restarted from its best point with a fresh simplex of
//!    the first one's size, until a restart no longer improves the value by more than `f_tol`
//!    while moving the point by more than `x_tol`. The budget left after the grid is shared
//!    out among the starts.
//!
//!    Nelder–Mead rather than a compass (pattern) search because a compass search stalls at
//!    any point of a boundary that is not aligned with the axes — an infeasible region
//!    `x + y > c`, an overshoot limit — since every axis move from there is either infeasible
//!    or uphill, whereas a simplex with vertices on the boundary slides along it. The three
//!    additions repair what plain Nelder–Mead is known for, each measured on a test below:
//!    without the two-way first simplex, a start on the boundary of an infeasible region
//!    never leaves it (0.05 from the constrained minimum); without the pull-back the simplex
//!    flattens against that boundary and stalls short of the minimum (2e-5 away, and again
//!    0.05 from such a start); without the restarts it stalls on a non-smooth objective
//!    (1.4e-3 away for a sum of absolute values in four parameters).
//! 4. **Result.** The best of all evaluations, grid included (the first of equals).
//!
//! Infeasible points (+∞ or NaN) count as worse than every number: the simplex moves away
//! from them, and no refinement starts from one.
//!
//! The objective is never evaluated outside the bounds, and the whole procedure is
//! deterministic: only the grid is parallel and its values are collected in grid order.

use rayon::prelude::*;

/// Nelder–Mead coefficients, the standard ones: reflection, expansion, contraction, shrink.
/// (The dimension-adapted ones of Gao and Han equal these for two parameters and, for one,
/// shrink the simplex to a point.)
const REFLECT: f64 = 1.0;
const EXPAND: f64 = 2.0;
const CONTRACT: f64 = 0.5;
const SHRINK: f64 = 0.5;

/// Retreats towards the centroid from an infeasible reflected point (halving the step each
/// time, down to ⅛ of it) before contracting.
const RETREATS: usize = 3;

/// At most this many restarts per start, a bound that is never reached in practice: a
/// restart that does not both improve the value by more than `f_tol` and move the point by
/// more than `x_tol` ends them (measured: at most 2 restarts per start on the tests), and the budget
/// ends them anyway.
const MAX_RESTARTS: usize = 20;

/// Settings of [`minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Points per dimension of the coarse grid (≥ 2; smaller values count as 2). Fewer are
    /// used when the grid would take more than half of [`Settings::max_evaluations`] (all of
    /// it when `starts` is 0), down to a single point at the centre of the box.
    pub grid_points: usize,
    /// Local refinements started from the best this-many grid points (discrete local minima
    /// of the grid first, so that the starts go to different basins); 0 means the grid only.
    /// Infeasible grid points are never used as starts.
    pub starts: usize,
    /// Stop the local search when the simplex (in the unit box) is smaller than this: the
    /// largest coordinate difference between a vertex and the best vertex.
    pub x_tol: f64,
    /// ... or when the spread of its values (worst − best, absolute, in the units of the
    /// objective) is below this. Either rule ends one Nelder–Mead run; the run is then
    /// restarted from its best point until a restart no longer improves the value by more
    /// than `f_tol` while moving the point by more than `x_tol`.
    pub f_tol: f64,
    /// Total evaluation budget (grid included); never exceeded. What is left after the grid
    /// is shared out among the starts, a start's unused share passing to the next.
    pub max_evaluations: usize,
}

impl Default for Settings {
    /// Defaults for 1–4 parameters of an objective costing about a millisecond:
    ///
    /// * `grid_points = 9`: 9, 81 and 729 grid points for 1–3 parameters; for 4 the grid
    ///   shrinks to 5 per dimension (625 points) to stay within half of the budget. Nine
    ///   points include the centre and put a point within 1/16 of the box of any point.
    /// * `starts = 3`: a settling-time objective can have several basins, since the settling
    ///   time jumps where a ripple enters or leaves the band. A start costs a few hundred
    ///   evaluations for two parameters (up to 580 on the tests), so the budget covers three;
    ///   for three or four parameters it may run out during the third.
    /// * `x_tol = 1e-8` of the box width: far below any meaningful governor tuning
    ///   resolution, yet only some 25 simplex halvings below the grid spacing.
    /// * `f_tol = 1e-14`: an absolute spread of a few rounding errors of a value of order
    ///   1–10 (a settling time in seconds), i.e. "the values are equal": the `x_tol` rule is
    ///   the one that ends a run on a smooth objective, and this one ends it on a flat stretch
    ///   of a piecewise-constant one. (At `1e-12` the spread rule would already stop a run
    ///   within about `1e-6` of the minimum of a quadratic of unit curvature.)
    /// * `max_evaluations = 2000`: about 2 s of simulation at 1 ms each.
    fn default() -> Self {
        Settings { grid_points: 9, starts: 3, x_tol: 1e-8, f_tol: 1e-14, max_evaluations: 2000 }
    }
}

/// One evaluated point.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// The parameters, within the bounds.
    pub x: Vec<f64>,
    /// The objective as returned (+∞ or NaN when infeasible).
    pub value: f64,
}

/// The result.
#[derive(Debug, Clone, PartialEq)]
pub struct Optimum {
    /// Best point found (within the bounds): the first evaluation with the lowest value.
    /// Empty when the input was invalid (see [`minimize`]).
    pub x: Vec<f64>,
    /// Its objective value (finite unless nothing feasible was found): +∞ when every
    /// evaluation was infeasible (a NaN of the objective is reported as +∞ here; the history
    /// keeps the NaN); NaN when nothing was evaluated (invalid input or a zero budget).
    pub value: f64,
    /// Number of objective evaluations made.
    pub evaluations: usize,
    /// Every evaluation in the order made (grid first), for reports.
    pub history: Vec<Evaluation>,
}

/// Minimises `f` over the box `bounds` (lower, upper per dimension; lower < upper).
/// `f` returns +∞ or NaN for infeasible points (treated as worse than any finite value).
/// The grid is evaluated in parallel (rayon) but results are collected in grid order, and the
/// local search is sequential, so the result is identical for any thread count (provided
/// `f` itself returns the same value for the same point).
///
/// Invalid input is not an error but an empty result, `f` never being called: when `bounds`
/// is empty, or a bound is not finite, or `lower ≥ upper` somewhere, or the width
/// `upper − lower` overflows, the result has an empty `x`, value NaN and no evaluations.
/// With a zero budget the result is the centre of the box with value NaN and no evaluations.
///
/// When `f` is infeasible everywhere it was evaluated, the result is the first grid point,
/// the lower corner of the box (the centre if the budget allows only one point), with value
/// +∞, and no local refinement is made (there is no feasible point to start one from).
pub fn minimize<F>(f: F, bounds: &[(f64, f64)], settings: &Settings) -> Optimum
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    let valid = |&(lo, hi): &(f64, f64)| lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite();
    if bounds.is_empty() || !bounds.iter().all(valid) {
        return Optimum { x: Vec::new(), value: f64::NAN, evaluations: 0, history: Vec::new() };
    }
    let mut run = Run::new(&f, bounds, settings);
    let side = grid_side(bounds.len(), settings);
    if side == 0 {
        let x = run.to_x(&vec![0.5; bounds.len()]);
        return Optimum { x, value: f64::NAN, evaluations: 0, history: Vec::new() };
    }
    let grid = run.grid(side);
    // Half a grid spacing: the grid places the minimum within one spacing of its best
    // point, and Nelder–Mead expands the simplex when that is too little.
    let step = if side > 1 { 0.5 / (side - 1) as f64 } else { 0.25 };
    let starts = pick_starts(&grid, side, bounds.len(), settings.starts);
    for (k, &g) in starts.iter().enumerate() {
        let remaining = settings.max_evaluations - run.history.len();
        run.limit = run.history.len() + remaining / (starts.len() - k);
        run.refine(&grid[g].0, grid[g].1, step);
    }
    run.finish()
}

/// Points per dimension of the grid: the requested number (at least 2), reduced until the
/// grid takes at most half of the budget (all of it without refinement), but at least one
/// point when there is any budget at all; 0 for a zero budget.
fn grid_side(dims: usize, settings: &Settings) -> usize {
    let budget = settings.max_evaluations;
    if budget == 0 {
        return 0;
    }
    let cap = if settings.starts > 0 { budget / 2 } else { budget }.max(1);
    // Start from (just above) the `dims`-th root of the cap rather than counting down from
    // the request, which may be huge; the float root is off by far less than one.
    let root = (cap as f64).powf(1.0 / dims as f64) as usize;
    let mut side = settings.grid_points.max(2).min(root.saturating_add(1));
    while side > 1 && !fits(side, dims, cap) {
        side -= 1;
    }
    side
}

/// Whether `side^dims ≤ cap`, without overflow.
fn fits(side: usize, dims: usize, cap: usize) -> bool {
    let mut count: usize = 1;
    for _ in 0..dims {
        match count.checked_mul(side) {
            Some(c) if c <= cap => count = c,
            _ => return false,
        }
    }
    true
}

/// The value used in comparisons: NaN (infeasible) counts as +∞, worse than any number.
fn rank(v: f64) -> f64 {
    if v.is_nan() { f64::INFINITY } else { v }
}

/// Unit-box coordinates of grid point `index` (last dimension fastest).
fn grid_point(mut index: usize, side: usize, dims: usize) -> Vec<f64> {
    let mut u = vec![0.5; dims];
    if side > 1 {
        for uj in u.iter_mut().rev() {
            *uj = (index % side) as f64 / (side - 1) as f64;
            index /= side;
        }
    }
    u
}

/// Grid indices to refine from: discrete local minima (no worse than any axis neighbour,
/// ties going to the earlier point), best first, then the other feasible points, best
/// first; at most `starts` of them.
fn pick_starts(grid: &[(Vec<f64>, f64)], side: usize, dims: usize, starts: usize) -> Vec<usize> {
    let key = |i: usize| (grid[i].1, i);
    let before = |a: (f64, usize), b: (f64, usize)| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
    let is_local_min = |i: usize| {
        let mut stride = 1;
        for _ in 0..dims {
            let digit = (i / stride) % side;
            if digit > 0 && before(key(i - stride), key(i)) {
                return false;
            }
            if digit + 1 < side && before(key(i + stride), key(i)) {
                return false;
            }
            stride *= side;
        }
        true
    };
    let mut order: Vec<(bool, f64, usize)> =
        (0..grid.len()).filter(|&i| grid[i].1 < f64::INFINITY).map(|i| (!is_local_min(i), grid[i].1, i)).collect();
    order.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
    order.into_iter().take(starts).map(|(_, _, i)| i).collect()
}

/// A simplex vertex: unit-box coordinates and the ranked value.
type Vertex = (Vec<f64>, f64);

/// The state of one minimisation: the scaling, the budget and everything evaluated.
struct Run<'a, F> {
    f: &'a F,
    bounds: &'a [(f64, f64)],
    settings: &'a Settings,
    history: Vec<Evaluation>,
    /// No evaluation beyond this many in the history (the current start's share).
    limit: usize,
}

impl<'a, F> Run<'a, F>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    fn new(f: &'a F, bounds: &'a [(f64, f64)], settings: &'a Settings) -> Self {
        Run { f, bounds, settings, history: Vec::new(), limit: settings.max_evaluations }
    }

    /// Parameters of a unit-box point. The clamp keeps rounding of `lo + u·(hi − lo)` from
    /// stepping past a bound by an ulp: the bounds are hard.
    fn to_x(&self, u: &[f64]) -> Vec<f64> {
        u.iter().zip(self.bounds).map(|(&u, &(lo, hi))| (lo + u.clamp(0.0, 1.0) * (hi - lo)).clamp(lo, hi)).collect()
    }

    /// Evaluates the `side^n` grid in parallel; returns unit points and ranked values in grid
    /// order, as recorded in the history.
    fn grid(&mut self, side: usize) -> Vec<Vertex> {
        let dims = self.bounds.len();
        let count = side.pow(u32::try_from(dims).unwrap_or(u32::MAX));
        let f = self.f;
        let points: Vec<(Vec<f64>, Vec<f64>, f64)> = (0..count)
            .into_par_iter()
            .map(|i| {
                let u = grid_point(i, side, dims);
                let x = self.to_x(&u);
                let value = f(&x);
                (u, x, value)
            })
            .collect();
        points
            .into_iter()
            .map(|(u, x, value)| {
                self.history.push(Evaluation { x, value });
                (u, rank(value))
            })
            .collect()
    }

    /// Evaluates a unit-box point, or `None` when the current share of the budget is spent.
    fn eval(&mut self, u: Vec<f64>) -> Option<Vertex> {
        if self.history.len() >= self.limit.min(self.settings.max_evaluations) {
            return None;
        }
        let x = self.to_x(&u);
        let value = (self.f)(&x);
        self.history.push(Evaluation { x, value });
        Some((u, rank(value)))
    }

    /// Nelder–Mead from `u0` (value `f0`), restarted from the best point with a fresh simplex
    /// of the first one's size while a restart both improves the value by more than `f_tol`
    /// and moves the point by more than `x_tol`: a restart that finds nothing better nearby
    /// confirms the point. The restart simplex is as large as the first so that a simplex
    /// that collapsed early (onto a face of the box, against an infeasible region, at a
    /// kink) is replaced by one that sees the neighbourhood at the scale of the grid again.
    fn refine(&mut self, u0: &[f64], f0: f64, step: f64) {
        let mut best = (u0.to_vec(), f0);
        for _ in 0..=MAX_RESTARTS {
            let Some(found) = self.nelder_mead(&best, step) else { return };
            let moved = distance(&found.0, &best.0) > self.settings.x_tol;
            let gain = best.1 - found.1;
            if found.1 < best.1 {
                best = found;
            }
            // `!(gain > f_tol)` rather than `gain <= f_tol` so that a NaN gain (−∞ values)
            // stops too.
            if !(gain > self.settings.f_tol && moved) {
                return;
            }
        }
    }

    /// One Nelder–Mead run from a simplex of size `step` at `start`, trial points projected
    /// onto the unit box. Returns the best vertex, or `None` when the budget ran out (the
    /// history keeps whatever was found).
    fn nelder_mead(&mut self, start: &Vertex, step: f64) -> Option<Vertex> {
        let n = start.0.len();
        let mut simplex: Vec<Vertex> = vec![start.clone()];
        for j in 0..n {
            simplex.push(self.edge(start, j, step)?);
        }
        loop {
            // Stable sort: among equal values the older vertex stays ahead, deterministically.
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let size = simplex.iter().map(|v| distance(&v.0, &simplex[0].0)).fold(0.0, f64::max);
            let spread = simplex[n].1 - simplex[0].1;
            if size <= self.settings.x_tol || spread <= self.settings.f_tol {
                return simplex.into_iter().next();
            }
            let centroid: Vec<f64> =
                (0..n).map(|j| simplex[..n].iter().map(|v| v.0[j]).sum::<f64>() / n as f64).collect();
            let worst = simplex[n].clone();
            let along = |t: f64| -> Vec<f64> {
                centroid.iter().zip(&worst.0).map(|(&c, &w)| (c + t * (c - w)).clamp(0.0, 1.0)).collect()
            };
            let (best_f, second_worst_f) = (simplex[0].1, simplex[n - 1].1);
            let reflected = self.eval(along(REFLECT))?;
            let replacement = if reflected.1 == f64::INFINITY {
                // Infeasible: retreat towards the centroid until feasible, as Box's complex
                // method does with implicit constraints. Contracting instead, as plain
                // Nelder–Mead does, flattens the simplex against the boundary of the
                // infeasible region and stalls it there short of a constrained minimum;
                // retreating puts vertices on that boundary, and the simplex then slides
                // along it.
                let mut t = REFLECT;
                let mut retreat = None;
                for _ in 0..RETREATS {
                    t *= 0.5;
                    let point = self.eval(along(t))?;
                    if point.1 < f64::INFINITY {
                        retreat = Some(point);
                        break;
                    }
                }
                match retreat {
                    Some(point) if point.1 < worst.1 => Some(point),
                    _ => self.contract_inside(&along, worst.1)?,
                }
            } else if reflected.1 < best_f {
                let point = along(REFLECT * EXPAND);
                // Projection can fold the expansion onto the reflection: don't pay twice.
                if point == reflected.0 {
                    Some(reflected)
                } else {
                    let expanded = self.eval(point)?;
                    Some(if expanded.1 < reflected.1 { expanded } else { reflected })
                }
            } else if reflected.1 < second_worst_f {
                Some(reflected)
            } else if reflected.1 < worst.1 {
                let outside = self.eval(along(REFLECT * CONTRACT))?;
                if outside.1 <= reflected.1 { Some(outside) } else { None }
            } else {
                self.contract_inside(&along, worst.1)?
            };
            if let Some(v) = replacement {
                simplex[n] = v;
            } else {
                let anchor = simplex[0].0.clone();
                for vertex in simplex.iter_mut().skip(1) {
                    let u = anchor.iter().zip(&vertex.0).map(|(&a, &v)| a + SHRINK * (v - a)).collect();
                    *vertex = self.eval(u)?;
                }
            }
        }
    }

    /// Nelder–Mead's inside contraction: the point halfway between the centroid and the worst
    /// vertex if it beats the worst value (`Some(Some(point))`), else `Some(None)` (shrink);
    /// `None` when the budget is spent.
    // The outer `Option` is the budget, propagated with `?` as `eval`'s is; the inner one the
    // step's replacement vertex (`None`: shrink), as in `nelder_mead`.
    #[allow(clippy::option_option)]
    fn contract_inside(&mut self, along: &impl Fn(f64) -> Vec<f64>, worst: f64) -> Option<Option<Vertex>> {
        let inside = self.eval(along(-CONTRACT))?;
        Some(if inside.1 < worst { Some(inside) } else { None })
    }

    /// The simplex vertex along axis `j` from `start`: `step` forwards, or backwards when
    /// forwards leaves the box (`step ≤ ½`, so one way fits) or is no better than `start`
    /// and backwards is better than forwards. Trying both ways orients the simplex away from
    /// an infeasible region or a face that `start` lies against: a simplex with its vertices
    /// on the infeasible side only contracts back onto `start`, which is how a run started or
    /// restarted on a constraint boundary would otherwise stall there.
    fn edge(&mut self, start: &Vertex, j: usize, step: f64) -> Option<Vertex> {
        let along = |s: f64| {
            let mut u = start.0.clone();
            u[j] += s;
            u
        };
        let forward_fits = start.0[j] + step <= 1.0;
        if !forward_fits {
            return self.eval(along(-step));
        }
        let forward = self.eval(along(step))?;
        if forward.1 < start.1 || start.0[j] - step < 0.0 {
            return Some(forward);
        }
        let backward = self.eval(along(-step))?;
        Some(if backward.1 < forward.1 { backward } else { forward })
    }

    /// The best evaluation: the first with the lowest ranked value.
    fn finish(self) -> Optimum {
        let mut best: Option<(usize, f64)> = None;
        for (i, e) in self.history.iter().enumerate() {
            let v = rank(e.value);
            if best.is_none_or(|(_, b)| v < b) {
                best = Some((i, v));
            }
        }
        let (x, value) = match best {
            Some((i, v)) => (self.history[i].x.clone(), v),
            None => (Vec::new(), f64::NAN),
        };
        Optimum { x, value, evaluations: self.history.len(), history: self.history }
    }
}

/// Largest coordinate difference (∞-norm distance).
fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Largest coordinate error of the result.
    fn error(o: &Optimum, want: &[f64]) -> f64 {
        assert_eq!(o.x.len(), want.len());
        distance(&o.x, want)
    }

    /// Every evaluation lies within the bounds, the count matches the history and the budget,
    /// and the reported point is the best of the history.
    fn check_consistent(o: &Optimum, bounds: &[(f64, f64)], settings: &Settings) {
        assert_eq!(o.evaluations, o.history.len());
        assert!(o.evaluations <= settings.max_evaluations);
        for e in &o.history {
            assert_eq!(e.x.len(), bounds.len());
            for (&x, &(lo, hi)) in e.x.iter().zip(bounds) {
                assert!((lo..=hi).contains(&x), "{x} outside [{lo}, {hi}]");
            }
            assert!(rank(e.value) >= o.value, "{} in the history beats the result {}", e.value, o.value);
        }
        assert!(o.history.iter().any(|e| e.x == o.x && rank(e.value) == o.value));
    }

    #[test]
    fn quadratic_with_an_interior_minimum() {
        let bounds = [(0.0, 1.0), (0.0, 3.0)];
        let s = Settings::default();
        let o = minimize(|x| (x[0] - 0.3).powi(2) + 10.0 * (x[1] - 1.7).powi(2), &bounds, &s);
        check_consistent(&o, &bounds, &s);
        // Measured: 1.5e-8 with 662 evaluations (81 of them the grid, which has no point
        // within 0.025 of the minimum).
        assert!(error(&o, &[0.3, 1.7]) < 1e-6, "{:?}", o.x);
        assert!(o.value < 1e-12);
    }

    #[test]
    fn minimum_on_the_boundary() {
        // Unconstrained minimum at (−1, 0.53), outside; on the box, at x = lower bound.
        let bounds = [(0.0, 1.0), (0.0, 1.0)];
        let s = Settings::default();
        let o = minimize(|x| (x[0] + 1.0).powi(2) + (x[1] - 0.53).powi(2), &bounds, &s);
        check_consistent(&o, &bounds, &s);
        // Projection onto the box puts the point exactly on the face. Measured: y to 3e-8
        // with 415 evaluations.
        assert_eq!(o.x[0], 0.0);
        assert!((o.x[1] - 0.53).abs() < 1e-6, "{:?}", o.x);
        // And in a corner (upper bound of y), with bounds that are not the unit box.
        let bounds = [(-3.0, -1.5), (2.0, 7.0)];
        let o = minimize(|x| (x[0] + 4.0).powi(2) + (x[1] - 9.0).powi(2), &bounds, &s);
        check_consistent(&o, &bounds, &s);
        assert_eq!(o.x, [-3.0, 7.0]);
    }

    #[test]
    fn rosenbrock() {
        let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
        // Eight points per dimension: the default nine would put a grid point on (1, 1).
        let s = Settings { grid_points: 8, ..Settings::default() };
        let rosenbrock = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let o = minimize(rosenbrock, &bounds, &s);
        check_consistent(&o, &bounds, &s);
        // Measured: 3e-8 with 733 evaluations.
        assert!(error(&o, &[1.0, 1.0]) < 1e-4, "{:?}", o.x);
        // A tighter budget still gets there. Measured: 6e-8 with all 300 evaluations.
        let s = Settings { grid_points: 8, starts: 1, max_evaluations: 300, ..Settings::default() };
        let o = minimize(rosenbrock, &bounds, &s);
        check_consistent(&o, &bounds, &s);
        assert!(error(&o, &[1.0, 1.0]) < 1e-4, "{:?}", o.x);
    }

    /// A kink at the minimum, a staircase around it (a ripple entering and leaving a band) and
    /// a step next to it.
    fn non_smooth(x: &[f64]) -> f64 {
        let (dx, dy) = ((x[0] - 0.4).abs(), (x[1] - 0.6).abs());
        let stairs = 0.05 * (10.0 * dx.max(dy)).floor();
        let step = if x[0] > 0.43 { 0.5 } else { 0.0 };
        dx + dy + stairs + step
    }

    #[test]
    fn non_smooth_objective() {
        let bounds = [(0.0, 1.0), (0.0, 1.0)];
        let s = Settings::default();
        let o = minimize(non_smooth, &bounds, &s);
        check_consistent(&o, &bounds, &s);
        // Measured: 3e-9 with 729 evaluations.
        assert!(error(&o, &[0.4, 0.6]) < 1e-6, "{:?}", o.x);
    }

    #[test]
    fn infeasible_region() {
        // Minimum of (x − 1)² + (y − 1)² where feasible, on the boundary of the infeasible
        // region: at (0.6, 0.6) for x + y ≤ 1.2; at (0.4, 0.7) for 2x + y ≤ 1.5, whose boundary
        // passes through grid points, (0.375, 0.75) the best of them, where no axis move is
        // both feasible and downhill.
        type Case = (fn(&[f64]) -> bool, [f64; 2]);
        let bounds = [(0.0, 1.0), (0.0, 1.0)];
        let cases: [Case; 2] = [(|x| x[0] + x[1] <= 1.2, [0.6, 0.6]), (|x| 2.0 * x[0] + x[1] <= 1.5, [0.4, 0.7])];
        // One start as well as the default three, so that every start has to get there.
        for s in [Settings::default(), Settings { starts: 1, ..Settings::default() }] {
            for (feasible, want) in cases {
                for infeasible in [f64::INFINITY, f64::NAN] {
                    let f =
                        |x: &[f64]| if feasible(x) { (x[0] - 1.0).powi(2) + (x[1] - 1.0).powi(2) } else { infeasible };
                    let o = minimize(f, &bounds, &s);
                    check_consistent(&o, &bounds, &s);
                    assert!(feasible(&o.x) && o.value.is_finite());
                    // Measured: 4e-9 to 4e-8 with 417 to 1424 evaluations.
                    assert!(error(&o, &want) < 1e-6, "{:?}, want {want:?}", o.x);
                }
            }
        }
    }

    /// Bitwise equality, NaN included (`PartialEq` says NaN ≠ NaN).
    fn same(a: &Optimum, b: &Optimum) -> bool {
        let bits = |o: &Optimum| -> Vec<u64> {
            let mut v: Vec<u64> = o.x.iter().map(|x| x.to_bits()).collect();
            v.push(o.value.to_bits());
            for e in &o.history {
                v.extend(e.x.iter().map(|x| x.to_bits()));
                v.push(e.value.to_bits());
            }
            v
        };
        a.evaluations == b.evaluations && a.history.len() == b.history.len() && bits(a) == bits(b)
    }

    /// ITAE of the speed after a 0.1 pu load step on a hydro unit (water column, servo, PI
    /// governor with temporary droop `r` and reset time `Tr`), +∞ when the overshoot exceeds
    /// 20 % of the dip, NaN when the loop diverges: a miniature of the real objective, costly
    /// enough (3000 explicit Euler steps) for the grid to be shared among threads.
    fn hydro_itae(p: &[f64]) -> f64 {
        let (r, tr) = (p[0], p[1]);
        let (two_h, d, tw, tg, load, dt) = (8.0, 1.0, 1.5, 0.2, 0.1, 0.01);
        let (mut w, mut z, mut g, mut q) = (0.0_f64, 0.0, 0.0, 0.0);
        let (mut itae, mut nadir, mut peak) = (0.0, 0.0_f64, 0.0_f64);
        for k in 0..3000 {
            let t = f64::from(k) * dt;
            let command = -(w + z / tr) / r;
            let pm = -2.0 * g + 3.0 * q;
            let (dw, dz, dg, dq) = ((pm - load - d * w) / two_h, w, (command - g) / tg, (g - q) / (0.5 * tw));
            w += dt * dw;
            z += dt * dz;
            g += dt * dg;
            q += dt * dq;
            if w.is_nan() || w.abs() >= 1.0 {
                return f64::NAN;
            }
            itae += t * w.abs() * dt;
            nadir = nadir.min(w);
            peak = peak.max(w);
        }
        if peak > 0.2 * -nadir { f64::INFINITY } else { itae }
    }

    #[test]
    fn identical_on_any_number_of_threads() {
        let bounds = [(0.1, 1.5), (0.5, 5.0)];
        let s = Settings::default();
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            pool.install(|| minimize(hydro_itae, &bounds, &s))
        };
        let one = on(1);
        check_consistent(&one, &bounds, &s);
        // The objective has all three kinds of values, so all paths of the search are taken.
        assert!(one.value.is_finite());
        assert!(one.history.iter().any(|e| e.value.is_nan()));
        assert!(one.history.iter().any(|e| e.value == f64::INFINITY));
        for threads in [2, 3, 4] {
            assert!(same(&one, &on(threads)), "differs on {threads} threads");
        }
    }

    #[test]
    fn budget_is_respected() {
        let rough = |x: &[f64]| x.iter().map(|v| (v - 0.3).abs() + 0.01 * (1e4 * v).sin()).sum::<f64>();
        // Negative tolerances never stop a run: only the budget ends the local search, so it
        // must run out exactly, whatever step of Nelder–Mead it runs out in.
        let endless = Settings { x_tol: -1.0, f_tol: -1.0, ..Settings::default() };
        for dims in 1..=4 {
            let bounds = vec![(0.0, 1.0); dims];
            for budget in [0, 1, 2, 3, 5, 17, 100, 1000] {
                for starts in [0, 1, 3] {
                    for tolerances in [&Settings::default(), &endless] {
                        let calls = AtomicUsize::new(0);
                        let f = |x: &[f64]| {
                            calls.fetch_add(1, Ordering::Relaxed);
                            rough(x)
                        };
                        let s = Settings { starts, max_evaluations: budget, ..tolerances.clone() };
                        let o = minimize(f, &bounds, &s);
                        assert_eq!(calls.load(Ordering::Relaxed), o.evaluations);
                        assert!(o.evaluations <= budget, "{} > {budget}", o.evaluations);
                        if budget == 0 {
                            assert_eq!(o.x, vec![0.5; dims]);
                            assert!(o.value.is_nan());
                        } else {
                            check_consistent(&o, &bounds, &s);
                            assert!(o.value.is_finite());
                        }
                        if starts > 0 && budget >= 2 && tolerances == &endless {
                            assert_eq!(o.evaluations, budget, "dims {dims}, starts {starts}");
                        }
                    }
                }
            }
        }
        // A grid that would overflow `usize` shrinks to fit.
        let s = Settings { grid_points: usize::MAX, max_evaluations: 50, ..Settings::default() };
        let o = minimize(rough, &[(0.0, 1.0); 3], &s);
        assert!(o.evaluations <= 50);
        // Grid only: the whole budget goes to the grid, 9² points here.
        let s = Settings { starts: 0, ..Settings::default() };
        assert_eq!(minimize(rough, &[(0.0, 1.0); 2], &s).evaluations, 81);
    }

    #[test]
    fn invalid_bounds_give_an_empty_result_without_calling_f() {
        let calls = AtomicUsize::new(0);
        let f = |x: &[f64]| {
            calls.fetch_add(1, Ordering::Relaxed);
            x.iter().sum()
        };
        let s = Settings::default();
        let cases: [&[(f64, f64)]; 6] = [
            &[],
            &[(0.0, 1.0), (2.0, 2.0)],
            &[(1.0, 0.0)],
            &[(f64::NAN, 1.0)],
            &[(0.0, f64::INFINITY)],
            &[(-1e308, 1e308)],
        ];
        for bounds in cases {
            let o = minimize(f, bounds, &s);
            assert!(o.x.is_empty() && o.value.is_nan() && o.evaluations == 0 && o.history.is_empty(), "{bounds:?}");
        }
        assert_eq!(calls.load(Ordering::Relaxed), 0);
    }

    #[test]
    fn infeasible_everywhere_gives_the_first_grid_point() {
        let bounds = [(0.1, 1.5), (0.5, 5.0)];
        let s = Settings::default();
        for infeasible in [f64::INFINITY, f64::NAN] {
            let o = minimize(|_| infeasible, &bounds, &s);
            check_consistent(&o, &bounds, &s);
            assert_eq!(o.x, [0.1, 0.5]);
            assert_eq!(o.value, f64::INFINITY);
            // The grid only: there is no feasible point to refine from.
            assert_eq!(o.evaluations, 81);
        }
    }

    #[test]
    fn restarts_rescue_a_stalled_simplex() {
        // Sums of absolute values in four parameters, one axis-aligned and one not: without
        // the restarts, Nelder–Mead from the best grid point stalls 2e-4 and 1.4e-3 from the
        // minimum (measured), with most of the budget unused; the restarts get there.
        let a = [0.31, 0.62, 0.47, 0.73];
        let axis = |x: &[f64]| x.iter().zip(&a).map(|(x, a)| (x - a).abs()).sum::<f64>();
        let skew = |x: &[f64]| {
            let d: Vec<f64> = x.iter().zip(&a).map(|(x, a)| x - a).collect();
            (0..4).map(|i| (1.0 + i as f64) * d[i..].iter().sum::<f64>().abs()).sum::<f64>()
        };
        let bounds = [(0.0, 1.0); 4];
        // The default grid for four parameters (5⁴ points), with a budget that does not run
        // out first: the stall is not a matter of budget.
        let s = Settings { grid_points: 5, starts: 1, max_evaluations: 5000, ..Settings::default() };
        for f in [&axis as &(dyn Fn(&[f64]) -> f64 + Sync), &skew] {
            let o = minimize(f, &bounds, &s);
            check_consistent(&o, &bounds, &s);
            // Measured: 5e-9 and 2e-9 with 1528 and 1680 evaluations.
            assert!(error(&o, &a) < 1e-6, "{:?}", o.x);
        }
    }

    #[test]
    fn starts_go_to_different_basins() {
        // A wide shallow basin at 0.2 (value 0) and a narrow deep one at 0.809 (value −0.83).
        // On the nine-point grid the shallow basin holds the five best points (0.25, 0.125,
        // 0.375, 0, 0.5), so the best three grid points all lead there; the deep basin shows
        // only as a discrete local minimum at 0.75 (value ≈ 0.10), the sixth best.
        let f = |x: &[f64]| (x[0] - 0.2).powi(2) - 1.2 * (-((x[0] - 0.81) / 0.045).powi(2)).exp();
        let bounds = [(0.0, 1.0)];
        let s = Settings::default();
        let o = minimize(f, &bounds, &s);
        check_consistent(&o, &bounds, &s);
        assert!(o.value < -0.8 && (o.x[0] - 0.81).abs() < 0.01, "{:?} {}", o.x, o.value);
    }
}
