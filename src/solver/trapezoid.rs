//! Implicit trapezoidal rule with Newton on the full DAE (docs/models.md §11.1), with
//!
//! * a fixed step that lands exactly on output points and scheduled event times;
//! * hybrid limits: after each step the devices' guards are checked; when one crossed zero
//!   inside the step, the crossing time is located (Illinois regula falsi on the step length,
//!   each trial a full implicit step), the step is cut there, the device switches mode, and
//!   integration restarts from the crossing (§11.2);
//! * algebraic re-initialisation after every discontinuity (an event or a mode switch), done
//!   as a Newton solve with `h = 0`, which holds the states and solves `0 = g`;
//! * a Jacobian refactorised only when needed: at a new step length, after a discontinuity, or
//!   when Newton contracts slowly (ANDES practice); the symbolic LU is done once.
//!
//! Failures are values, never panics: the time, the equation row, the residual and the last
//! good trace go back to the caller, which names the device and the source line.

use super::delay::DelayLine;
use super::pattern::{Learnt, nearby};
use super::predict;
use crate::dae::Dae;
use crate::linalg::{LinalgError, SparseLu, singular_direction};

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// End time, s.
    pub end: f64,
    /// Step (and output interval), s.
    pub step: f64,
    /// Newton tolerance on the algebraic rows, pu.
    pub tol: f64,
    /// Newton tolerance on the state rows as an error in the step's mean derivative, pu/s:
    /// a state row converges when `|F_x| ≤ deriv_tol·h`. Scaling with `h` keeps the error the
    /// iterations leave behind from accumulating as the step shrinks (an absolute tolerance
    /// would allow `tol/h` of derivative error).
    pub deriv_tol: f64,
    /// Newton iterations per solve.
    pub max_iter: usize,
    /// How many times a failed step may be halved.
    pub max_halvings: usize,
    /// Limit crossings allowed in one output step before the run is called chattering.
    pub max_crossings_per_step: usize,
    /// Accuracy of a located crossing, s.
    pub time_tol: f64,
    /// Guards more negative than this count as crossed.
    pub guard_tol: f64,
    /// Largest `|dx/dt|` accepted at the initial point.
    pub steady_tol: f64,
    /// Equal steps in a row over which a variable that alternates up and down every step
    /// without decaying to half its swing is called ringing.
    pub ringing_steps: usize,
}

impl Options {
    /// Defaults for a run of `end` seconds at step `step`.
    pub fn new(end: f64, step: f64) -> Self {
        Options {
            end,
            step,
            tol: 1e-10,
            deriv_tol: 1e-8,
            max_iter: 12,
            max_halvings: 6,
            max_crossings_per_step: 40,
            time_tol: 1e-9,
            guard_tol: 1e-10,
            steady_tol: 1e-6,
            ringing_steps: 50,
        }
    }
}

/// A change applied by an event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Set parameter `param` of device `device` to `value`.
    Set {
        /// Device index in the DAE.
        device: usize,
        /// Parameter index (the model's order).
        param: usize,
        /// New value.
        value: f64,
    },
    /// Add `delta` to parameter `param` of device `device`.
    Add {
        /// Device index in the DAE.
        device: usize,
        /// Parameter index.
        param: usize,
        /// Change.
        delta: f64,
    },
}

/// Actions at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct Scheduled {
    /// Time, s.
    pub t: f64,
    /// What happens, in order.
    pub actions: Vec<Action>,
    /// Description for the log.
    pub label: String,
}

/// Values of selected variables over time. At an event time there are two rows: before and
/// after (PSS/E practice).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Recorded variable indices.
    pub vars: Vec<usize>,
    /// Times, s.
    pub t: Vec<f64>,
    /// Row-major values, `t.len() × vars.len()`.
    pub values: Vec<f64>,
}

impl Trace {
    fn new(vars: &[usize]) -> Self {
        Trace { vars: vars.to_vec(), ..Trace::default() }
    }

    /// Room for `rows` more rows, so that recording allocates nothing inside the step loop;
    /// the bytes it takes when the system cannot give them.
    fn try_reserve(&mut self, rows: usize) -> Result<(), usize> {
        let values = rows.saturating_mul(self.vars.len());
        let bytes = rows.saturating_add(values).saturating_mul(size_of::<f64>());
        self.t.try_reserve_exact(rows).and_then(|()| self.values.try_reserve_exact(values)).map_err(|_| bytes)
    }

    fn push(&mut self, t: f64, z: &[f64]) {
        self.t.push(t);
        self.values.extend(self.vars.iter().map(|&i| z[i]));
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when nothing is recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Column `j` (the `j`-th recorded variable).
    pub fn column(&self, j: usize) -> Vec<f64> {
        let w = self.vars.len();
        (0..self.t.len()).map(|i| self.values[i * w + j]).collect()
    }
}

/// One entry of the run's event log.
#[derive(Debug, Clone, PartialEq)]
pub struct LogEntry {
    /// Time, s.
    pub t: f64,
    /// Device, or empty for a scheduled event.
    pub device: String,
    /// What happened.
    pub text: String,
    /// The protection stage that operated, when a relay or a trip acted ([`crate::models::Model::operated`]).
    pub operated: Option<usize>,
}

/// Counters of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps (including the partial steps to crossings and events).
    pub steps: usize,
    /// Newton iterations (one triangular solve each).
    pub iterations: usize,
    /// Residual evaluations of the whole DAE.
    pub residuals: usize,
    /// Numeric LU factorisations.
    pub factorisations: usize,
    /// Symbolic analyses of the LU after the start, each for a wider set of entries
    /// (`pattern.rs`).
    pub analyses: usize,
    /// Limit crossings handled.
    pub crossings: usize,
    /// Trial steps made to locate crossings.
    pub location_trials: usize,
    /// Steps halved after a Newton failure.
    pub halvings: usize,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The recorded trace.
    pub trace: Trace,
    /// Events and mode switches, in time order.
    pub log: Vec<LogEntry>,
    /// Counters.
    pub stats: Stats,
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum FailureKind {
    /// Newton did not converge, even on the smallest step.
    NewtonDiverged {
        /// Residual ∞-norm at the last iterate.
        residual: f64,
    },
    /// A residual became NaN or infinite.
    NotFinite,
    /// The Newton matrix is singular.
    Singular,
    /// Limit crossings kept following each other without time advancing.
    Chattering {
        /// Crossings in the step.
        crossings: usize,
    },
    /// The initial point is not a steady state.
    NotSteady {
        /// The offending derivative.
        derivative: f64,
    },
    /// The memory for the trace could not be had.
    OutOfMemory {
        /// What the trace needs.
        bytes: usize,
    },
    /// A variable alternated between two values every step without decaying: a mode far
    /// faster than the step, which the trapezoidal rule does not damp (its amplification
    /// tends to −1 as λh → −∞), so the trace is a numerical artefact.
    Ringing {
        /// Time the alternation began, s.
        since: f64,
        /// The two values it alternates between, at the last step.
        low: f64,
        high: f64,
    },
}

/// A failed run: where, why, and what was computed up to then.
#[derive(Debug, Clone)]
pub struct Failure {
    /// Time the failing step started at, s.
    pub t: f64,
    /// Step length that failed, s.
    pub h: f64,
    /// Why.
    pub kind: FailureKind,
    /// The worst equation row (a variable index), where known.
    pub row: Option<usize>,
    /// The last accepted values of all variables.
    pub last_good: Vec<f64>,
    /// The trace up to the failure.
    pub trace: Trace,
    /// The log up to the failure.
    pub log: Vec<LogEntry>,
}

/// Runs a simulation from `z0` to `opts.end`, applying `schedule` (sorted by time) and
/// recording the variables `record`.
pub fn simulate(
    dae: &mut Dae,
    z0: &[f64],
    schedule: &[Scheduled],
    record: &[usize],
    opts: Options,
) -> Result<Outcome, Box<Failure>> {
    let mut run = Run::new(dae, z0, record, opts)?;
    match run.all(schedule) {
        Ok(()) => Ok(Outcome { trace: run.trace, log: run.log, stats: run.stats }),
        Err(e) => Err(Box::new(run.failure(e))),
    }
}

/// LU factors and the step length they were built for (`None`: none usable).
struct Factors {
    lu: SparseLu,
    h: Option<f64>,
    /// [`Run::clock`] when last used.
    used: u64,
    /// The phasor pairs' values where the factors were built (`re, im` for each pair of
    /// [`Run::phasors`]): how far the grid has turned since ([`Run::solve`]).
    anchor: Vec<f64>,
}

/// The sets of factors a run keeps (`2 + OTHER_SETS`), none built yet, all sharing one
/// analysis of `pattern`; `None` when the pattern cannot be analysed.
fn factor_sets(n: usize, pattern: &[(usize, usize)], anchors: usize) -> Option<Vec<Factors>> {
    let first = SparseLu::new(n, pattern).ok()?;
    let mut lus = (1..2 + OTHER_SETS).map(|_| first.another().ok()).collect::<Option<Vec<_>>>()?;
    lus.insert(0, first);
    Some(lus.into_iter().map(|lu| Factors { lu, h: None, used: 0, anchor: vec![0.0; anchors] }).collect())
}

/// What caused a discontinuity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum After {
    /// Scheduled actions (and the start).
    Event,
    /// A device switched mode at a guard crossing.
    Switch,
}

/// A step-level error before it becomes a [`Failure`].
#[derive(Debug, Clone, PartialEq)]
struct Fault {
    t: f64,
    h: f64,
    kind: FailureKind,
    row: Option<usize>,
}

struct Run<'a> {
    dae: &'a mut Dae,
    opts: Options,
    n: usize,
    nx: usize,
    /// LU factors of the Newton matrix: one set for the output step, one for the re-solve
    /// (`h = 0`), and [`OTHER_SETS`] for other step lengths (the trials that locate a
    /// crossing, the rest of a step cut at one), the least recently used replaced. Kept
    /// apart, a step cut short or a re-solve after a mode switch leaves the output step's
    /// factors usable, and in a cascade of crossings (the stages of many relays picking up
    /// within a millisecond) the rests of the cut steps, of nearly equal lengths, share one.
    factors: Vec<Factors>,
    /// The set serving the Newton iteration under way.
    active: usize,
    /// Factorisations and solves so far, to find the least recently used set.
    clock: u64,
    /// Pattern of the Newton matrix: the DAE's, then the diagonal.
    pattern: Vec<(usize, usize)>,
    /// The entries of `pattern` the factors are analysed for.
    learnt: Learnt,
    /// Jacobian values of the DAE, in its pattern order.
    jac: Vec<f64>,
    /// Newton matrix values: the DAE pattern, then one diagonal entry per row.
    mat: Vec<f64>,
    t: f64,
    /// Accepted point and the one before it.
    zn: Vec<f64>,
    zprev: Vec<f64>,
    hprev: f64,
    /// The point before `zprev` and the step from it.
    zprev2: Vec<f64>,
    hprev2: f64,
    /// Accepted steps since the last discontinuity (the predictor's usable history).
    history: usize,
    /// The DAE's phasor pairs, extrapolated in polar form.
    phasors: Vec<(usize, usize)>,
    /// `f(zn)`.
    fn_: Vec<f64>,
    /// Guards at `zn`.
    gn: Vec<f64>,
    /// Newton iterate, its residual, `[f; g]` at it, the update.
    z: Vec<f64>,
    res: Vec<f64>,
    fz: Vec<f64>,
    dz: Vec<f64>,
    /// Scratch for crossing location.
    zfull: Vec<f64>,
    zcross: Vec<f64>,
    gtrial: Vec<f64>,
    gcross: Vec<f64>,
    /// Guards at the lower end of the location bracket.
    glow: Vec<f64>,
    trace: Trace,
    log: Vec<LogEntry>,
    stats: Stats,
    /// Dead times: the histories of the delayed signals.
    delays: Vec<DelayLine>,
    /// Whether the re-solve (`h = 0`) under way follows an event: a full Newton then, a
    /// chord Newton after a mode switch ([`Run::discontinuity`]).
    full_resolve: bool,
    /// Per variable: equal steps in a row it alternated up and down, and its swing when the
    /// alternation began ([`Run::watch_ringing`]).
    alternations: Vec<usize>,
    first_swing: Vec<f64>,
}

impl<'a> Run<'a> {
    fn new(dae: &'a mut Dae, z0: &[f64], record: &[usize], opts: Options) -> Result<Self, Box<Failure>> {
        let n = dae.len();
        let nx = dae.n_states;
        let mut pattern = dae.pattern.clone();
        pattern.extend((0..n).map(|i| (i, i)));
        let fail = |kind| {
            Box::new(Failure {
                t: 0.0,
                h: 0.0,
                kind,
                row: None,
                last_good: z0.to_vec(),
                trace: Trace::new(record),
                log: Vec::new(),
            })
        };
        let phasors = dae.phasors();
        let np = dae.pattern.len();
        // The entries nonzero at the start and near it (pattern.rs); others join when met.
        let mut learnt = Learnt::new(&pattern, np);
        let mut jac = vec![0.0; np];
        for z in [z0.to_vec(), nearby(z0)] {
            dae.jacobian(&z, &mut jac);
            learnt.see(&jac);
        }
        let factors =
            factor_sets(n, &learnt.pattern(&pattern), 2 * phasors.len()).ok_or_else(|| fail(FailureKind::Singular))?;
        let ng = dae.n_guards;
        let delays = DelayLine::all(dae, z0);
        let mut run = Run {
            dae,
            opts,
            n,
            nx,
            factors,
            active: GRID,
            clock: 0,
            pattern,
            learnt,
            jac,
            mat: vec![0.0; np + n],
            t: 0.0,
            zn: z0.to_vec(),
            zprev: z0.to_vec(),
            hprev: 0.0,
            zprev2: z0.to_vec(),
            hprev2: 0.0,
            history: 0,
            phasors,
            fn_: vec![0.0; nx],
            gn: vec![0.0; ng],
            z: z0.to_vec(),
            res: vec![0.0; n],
            fz: vec![0.0; n],
            dz: vec![0.0; n],
            zfull: vec![0.0; n],
            zcross: vec![0.0; n],
            gtrial: vec![0.0; ng],
            gcross: vec![0.0; ng],
            glow: vec![0.0; ng],
            trace: Trace::new(record),
            log: Vec::new(),
            stats: Stats::default(),
            delays,
            full_resolve: true,
            alternations: vec![0; n],
            first_swing: vec![0.0; n],
        };
        run.check_steady().map_err(|e| Box::new(run.failure(e)))?;
        Ok(run)
    }

    fn failure(&mut self, e: Fault) -> Failure {
        // Diagnosed only now, once: a singular trial step may still succeed after halving.
        let row = match e.kind {
            FailureKind::Singular if e.row.is_none() => {
                singular_direction(self.n, &self.pattern, &self.mat).map(|v| argmax_abs(&v).0)
            }
            _ => e.row,
        };
        Failure {
            t: e.t,
            h: e.h,
            kind: e.kind,
            row,
            last_good: self.zn.clone(),
            trace: std::mem::take(&mut self.trace),
            log: std::mem::take(&mut self.log),
        }
    }

    fn fault(&self, h: f64, kind: FailureKind, row: Option<usize>) -> Fault {
        Fault { t: self.t, h, kind, row }
    }

    /// models.md §0.4 step 5: the initial point must be a steady state.
    fn check_steady(&mut self) -> Result<(), Fault> {
        self.dae.residual(&self.zn, &mut self.fz);
        let (row, worst) = argmax_abs(&self.fz);
        if !worst.is_finite() {
            return Err(self.fault(0.0, FailureKind::NotFinite, Some(row)));
        }
        let (xrow, xworst) = argmax_abs(&self.fz[..self.nx]);
        if xworst > self.opts.steady_tol {
            return Err(self.fault(0.0, FailureKind::NotSteady { derivative: self.fz[xrow] }, Some(xrow)));
        }
        Ok(())
    }

    fn all(&mut self, schedule: &[Scheduled]) -> Result<(), Fault> {
        self.settle_modes()?;
        self.discontinuity(After::Event)?;
        self.record();
        let step = self.opts.step;
        let n_steps = ((self.opts.end / step) - 1e-9).ceil().max(0.0) as usize;
        // One row a step and two at each event (before and after).
        self.trace
            .try_reserve(n_steps + 2 * schedule.len())
            .map_err(|bytes| self.fault(0.0, FailureKind::OutOfMemory { bytes }, None))?;
        let mut next = 0;
        next = self.events_at(0.0, schedule, next, true)?;
        for k in 1..=n_steps {
            let t_grid = (k as f64 * step).min(self.opts.end);
            while let Some(ev) = schedule.get(next) {
                if ev.t >= t_grid - 1e-9 * step {
                    break;
                }
                self.advance_to(ev.t)?;
                next = self.events_at(ev.t, schedule, next, false)?;
            }
            self.advance_to(t_grid)?;
            self.record();
            next = self.events_at(t_grid, schedule, next, true)?;
        }
        Ok(())
    }

    /// Applies the events scheduled at `t` (within a tolerance of the step). `recorded` says
    /// whether the pre-event row is already in the trace.
    fn events_at(&mut self, t: f64, schedule: &[Scheduled], mut next: usize, recorded: bool) -> Result<usize, Fault> {
        let tol = 1e-9 * self.opts.step;
        let first = next;
        while let Some(ev) = schedule.get(next) {
            if (ev.t - t).abs() > tol {
                break;
            }
            if next == first && !recorded {
                self.record();
            }
            for a in &ev.actions {
                self.apply(*a);
            }
            self.log.push(LogEntry { t, device: String::new(), text: ev.label.clone(), operated: None });
            next += 1;
        }
        if next > first {
            self.settle_modes()?;
            self.discontinuity(After::Event)?;
            self.record();
        }
        Ok(next)
    }

    fn apply(&mut self, a: Action) {
        let (device, param, value) = match a {
            Action::Set { device, param, value } => (device, param, value),
            Action::Add { device, param, delta } => {
                let old = self.dae.slots.get(device).and_then(|s| s.device.get(param)).unwrap_or(0.0);
                (device, param, old + delta)
            }
        };
        if let Some(slot) = self.dae.slots.get_mut(device) {
            slot.device.set(param, value);
        }
    }

    fn record(&mut self) {
        self.trace.push(self.t, &self.zn);
    }

    /// After a discontinuity: re-solve the algebraic variables with the states held, refresh
    /// `f(zn)` and the guards, and forget the predictor history. After an event the step's
    /// factors are dropped (a fault changes the network); after a mode switch they are kept,
    /// as a Jacobian a few steps old is (a limit or a relay stage changes a row or none), and
    /// the next step refreshes them if its iterations contract slowly.
    fn discontinuity(&mut self, after: After) -> Result<(), Fault> {
        if after == After::Event {
            self.drop_factors();
        }
        self.full_resolve = after == After::Event;
        self.z.copy_from_slice(&self.zn);
        self.newton(0.0)?;
        self.zn.copy_from_slice(&self.z);
        // The converged re-solve left `[f; g](zn)` in `fz`.
        self.fn_.copy_from_slice(&self.fz[..self.nx]);
        self.dae.guards(&self.zn, &mut self.gn);
        self.history = 0;
        self.remember();
        Ok(())
    }

    /// Adds the accepted point to the histories of the delayed signals.
    fn remember(&mut self) {
        for line in &mut self.delays {
            line.remember(self.t, &self.zn);
        }
    }

    /// Switches every device whose guard is already negative at `zn` (cascades are bounded).
    fn settle_modes(&mut self) -> Result<(), Fault> {
        for _ in 0..self.opts.max_crossings_per_step {
            self.dae.guards(&self.zn, &mut self.gn);
            let Some(k) = self.gn.iter().position(|g| *g < -self.opts.guard_tol) else {
                return Ok(());
            };
            self.cross(k);
        }
        let crossings = self.opts.max_crossings_per_step;
        Err(self.fault(0.0, FailureKind::Chattering { crossings }, None))
    }

    fn cross(&mut self, k: usize) {
        if let Some(c) = self.dae.cross(k, &mut self.zn) {
            self.log.push(LogEntry { t: self.t, device: c.device, text: c.text, operated: c.operated });
        }
        self.stats.crossings += 1;
    }

    /// Integrates from `self.t` to `target`, handling crossings and step halving.
    fn advance_to(&mut self, target: f64) -> Result<(), Fault> {
        let mut halvings = 0;
        let mut crossings = 0;
        let tiny = 1e-12 * self.opts.step.max(1.0);
        while target - self.t > tiny {
            let h_max = self.opts.step / f64::powi(2.0, halvings as i32);
            let remaining = target - self.t;
            // Do not leave a sliver shorter than a thousandth of a step behind.
            let h = if remaining <= h_max * 1.001 { remaining } else { h_max };
            self.predict(h);
            if let Err(f) = self.newton(h) {
                if halvings >= self.opts.max_halvings || f.kind == FailureKind::NotFinite && halvings >= 2 {
                    return Err(f);
                }
                halvings += 1;
                self.stats.halvings += 1;
                self.drop_factors();
                continue;
            }
            self.zfull.copy_from_slice(&self.z);
            self.dae.guards(&self.zfull, &mut self.gtrial);
            let crossed = self.gtrial.iter().zip(&self.gn).any(|(g1, _)| *g1 < -self.opts.guard_tol);
            if !crossed {
                self.accept(h);
                self.watch_ringing(h)?;
                continue;
            }
            crossings += 1;
            if crossings > self.opts.max_crossings_per_step {
                return Err(self.fault(h, FailureKind::Chattering { crossings }, None));
            }
            self.locate_and_switch(h)?;
        }
        self.t = target;
        Ok(())
    }

    /// Initial Newton iterate: extrapolation of the last three points (two just after a
    /// discontinuity, phasors in polar form: `predict.rs`), or an explicit Euler step for the
    /// states right after one.
    fn predict(&mut self, h: f64) {
        if self.history == 0 || self.hprev <= 0.0 {
            self.z.copy_from_slice(&self.zn);
            for i in 0..self.nx {
                self.z[i] += h * self.fn_[i];
            }
            return;
        }
        let h2 = (self.history >= 2 && self.hprev2 > 0.0).then_some(self.hprev2);
        let w = predict::weights(h, self.hprev, h2);
        predict::extrapolate(&mut self.z, [&self.zn, &self.zprev, &self.zprev2], w, &self.phasors);
    }

    /// Takes the Newton iterate `z` (converged for step `h`) as the new accepted point.
    fn accept(&mut self, h: f64) {
        std::mem::swap(&mut self.zprev2, &mut self.zprev);
        std::mem::swap(&mut self.zprev, &mut self.zn);
        self.hprev2 = self.hprev;
        self.zn.copy_from_slice(&self.z);
        self.fn_.copy_from_slice(&self.fz[..self.nx]);
        std::mem::swap(&mut self.gn, &mut self.gtrial);
        self.hprev = h;
        self.history += 1;
        self.t += h;
        self.stats.steps += 1;
        self.remember();
    }

    /// After an accepted step of length `h`: counts, per variable, the equal steps in a row
    /// in which it moved opposite to the step before by more than noise, and refuses a run
    /// in which one kept alternating for `ringing_steps` steps with its swing shrunk by less
    /// than half. A physical oscillation is resolved by several steps per period; one of two
    /// steps that does not decay is the trapezoidal rule's undamped response to a mode far
    /// faster than the step (docs/solver.md, "Ringing"). Steps cut at an event or a crossing
    /// restart the count (`history`).
    fn watch_ringing(&mut self, h: f64) -> Result<(), Fault> {
        let steady = self.history >= 2 && close_step(self.hprev2, h);
        if !steady {
            self.alternations.fill(0);
            return Ok(());
        }
        let ringing_steps = self.opts.ringing_steps;
        let mut ringing = None;
        let points = self.zn.iter().zip(&self.zprev).zip(&self.zprev2);
        let counts = self.alternations.iter_mut().zip(self.first_swing.iter_mut());
        for (i, (((&zn, &zprev), &zprev2), (count, first))) in points.zip(counts).enumerate() {
            let (now, before) = (zn - zprev, zprev - zprev2);
            let swing = now.abs();
            // Well above Newton's tolerances, so that converged noise never counts.
            let noise = 1e-6 * (1.0 + zn.abs());
            if now * before >= 0.0 || swing <= noise {
                *count = 0;
                continue;
            }
            if *count == 0 {
                *first = swing;
            }
            *count += 1;
            if *count < ringing_steps {
                continue;
            }
            if swing >= 0.5 * *first {
                ringing = Some(i);
                break;
            }
            // Decaying: a stiff mode being damped, slowly; watch the next stretch afresh.
            *count = 0;
        }
        let Some(i) = ringing else { return Ok(()) };
        let since = self.t - ringing_steps as f64 * h;
        let (low, high) = (self.zn[i].min(self.zprev[i]), self.zn[i].max(self.zprev[i]));
        Err(self.fault(h, FailureKind::Ringing { since, low, high }, Some(i)))
    }

    /// A guard crossed zero inside a step of length `h` (`zfull`, `gtrial` hold the end
    /// point). Finds the earliest crossing, takes the step to it, switches the device(s).
    fn locate_and_switch(&mut self, h: f64) -> Result<(), Fault> {
        let tol = self.opts.guard_tol;
        // Target: the guard whose linear estimate crosses first.
        let estimate = |g0: f64, g1: f64| if g0 <= 0.0 { 0.0 } else { g0 / (g0 - g1) };
        let first = |g0: &[f64], g1: &[f64]| {
            (0..g1.len())
                .filter(|&k| g1[k] < -tol)
                .min_by(|&a, &b| estimate(g0[a], g1[a]).total_cmp(&estimate(g0[b], g1[b])))
        };
        let Some(mut k) = first(&self.gn, &self.gtrial) else { return Ok(()) };
        if self.gn[k] <= tol {
            // The guard was already at zero when the step began: the switch happens now.
            self.cross(k);
            self.settle_modes()?;
            return self.discontinuity(After::Switch);
        }
        let (mut a, mut ga) = (0.0, self.gn[k]);
        let (mut b, mut gb) = (h, self.gtrial[k]);
        self.zcross.copy_from_slice(&self.zfull);
        self.gcross.copy_from_slice(&self.gtrial);
        self.glow.copy_from_slice(&self.gn);
        let mut side = 0i8;
        // Consecutive trials that landed on the guard's zero from above (see below).
        let mut nudges = 0;
        while b - a > self.opts.time_tol {
            let mut s = if nudges > 0 {
                a + self.opts.time_tol * f64::powi(2.0, nudges - 1)
            } else {
                b - gb * (b - a) / (gb - ga)
            };
            if !(s > a && s < b) {
                s = 0.5 * (a + b);
            }
            self.stats.location_trials += 1;
            for i in 0..self.n {
                self.z[i] = self.zn[i] + (self.zfull[i] - self.zn[i]) * (s / h);
            }
            self.newton(s)?;
            self.dae.guards(&self.z, &mut self.gtrial);
            // Another guard may cross even earlier: switch the target to it.
            if let Some(j) = first(&self.glow, &self.gtrial).filter(|&j| j != k) {
                k = j;
                ga = self.glow[k].max(0.0);
                side = 0;
            }
            let gs = self.gtrial[k];
            if gs < 0.0 {
                (b, gb) = (s, gs);
                self.zcross.copy_from_slice(&self.z);
                self.gcross.copy_from_slice(&self.gtrial);
                if gs >= -tol {
                    // Just past the zero, within the guard's tolerance: this is the crossing.
                    // (The point must be past it: a device reads the side it switched from.)
                    break;
                }
                if side == -1 {
                    ga *= 0.5; // Illinois: halve the stale end's weight
                }
                side = -1;
                nudges = 0;
            } else {
                (a, ga) = (s, gs);
                self.glow.copy_from_slice(&self.gtrial);
                if side == 1 {
                    gb *= 0.5;
                }
                side = 1;
                // On the zero but not past it (a guard that is exactly 0 here leaves the
                // secant nothing to work with): step just past it, doubling the nudge.
                nudges = if gs <= tol { nudges + 1 } else { 0 };
            }
        }
        // Accept the point just past the crossing and switch every guard negative there.
        self.newton_point_accepted(b);
        for j in 0..self.gcross.len() {
            if self.gcross[j] < -tol || j == k {
                self.cross(j);
            }
        }
        self.settle_modes()?;
        self.discontinuity(After::Switch)
    }

    /// Accepts the crossing point stored in `zcross` after a step of length `b`.
    fn newton_point_accepted(&mut self, b: f64) {
        std::mem::swap(&mut self.zprev, &mut self.zn);
        self.zn.copy_from_slice(&self.zcross);
        self.t += b;
        self.stats.steps += 1;
        self.remember();
    }

    /// Solves the trapezoidal step of length `h` from `zn` for `z` (starting at the current
    /// `z`). `h = 0` re-solves the algebraic variables with the states held.
    fn newton(&mut self, h: f64) -> Result<(), Fault> {
        for line in &self.delays {
            line.apply(self.dae, self.t + h);
        }
        // Factors are built when the first update needs them, not before: a re-solve after a
        // switch that moved no algebraic variable (a relay timer starting) converges at once.
        let found = self.usable_factors(h);
        let mut missing = found.is_none();
        self.active = found.unwrap_or(GRID);
        let mut fresh = false;
        let mut prev = f64::INFINITY;
        let mut last_residual = f64::NAN;
        for _ in 0..self.opts.max_iter {
            let norm = self.step_residual(h);
            if !norm.is_finite() && h == 0.0 && last_residual.is_finite() {
                // The full Newton of the re-solve ran off from a finite start: no solution
                // near, as when every source is gone (not an overflow of the model itself).
                let row = argmax_abs(&self.res).0;
                self.drop_factors();
                return Err(self.fault(h, FailureKind::NewtonDiverged { residual: last_residual }, Some(row)));
            }
            if !norm.is_finite() {
                // A non-finite residual, or a finite one beyond f64 once divided by its tolerance.
                let row = self.res.iter().position(|r| !r.is_finite()).unwrap_or(argmax_abs(&self.res).0);
                return Err(self.fault(h, FailureKind::NotFinite, Some(row)));
            }
            if norm <= 1.0 {
                return Ok(());
            }
            if missing {
                self.factor(h)?;
                (missing, fresh) = (false, true);
            } else if (norm > 0.1 * prev || h == 0.0 && self.full_resolve) && !fresh {
                // Slow contraction: the Jacobian is stale. The re-solve after an event (h = 0)
                // may start far from its solution (a fault moves every voltage): it is a full
                // Newton, the Jacobian refreshed at every iterate (docs/solver.md).
                if let Err(e) = self.factor(h) {
                    // Driven to where a derivative does not exist (every voltage to 0 when no
                    // source is left): the re-solve has no solution, not a model overflow.
                    return Err(match e.kind {
                        FailureKind::NotFinite if h == 0.0 && last_residual.is_finite() => {
                            Fault { kind: FailureKind::NewtonDiverged { residual: last_residual }, ..e }
                        }
                        _ => e,
                    });
                }
                fresh = true;
            }
            prev = norm;
            if h == 0.0 {
                last_residual = argmax_abs(&self.res).1;
            }
            self.solve(h)?;
            for (z, d) in self.z.iter_mut().zip(&self.dz) {
                *z -= d;
            }
            self.stats.iterations += 1;
            if h == 0.0 {
                fresh &= !self.full_resolve;
                // States are held exactly: the factors' round-off must not move them (near a
                // faulted bus the algebraic block is badly scaled and would, by 1e-13).
                self.z[..self.nx].copy_from_slice(&self.zn[..self.nx]);
            }
        }
        self.step_residual(h);
        let (row, residual) = argmax_abs(&self.res);
        self.drop_factors();
        Err(self.fault(h, FailureKind::NewtonDiverged { residual }, Some(row)))
    }

    /// Residual of the trapezoidal step at `z`; returns its ∞-norm in units of the tolerance
    /// (converged at ≤ 1). Leaves `[f; g](z)` in `fz`.
    fn step_residual(&mut self, h: f64) -> f64 {
        self.dae.residual(&self.z, &mut self.fz);
        self.stats.residuals += 1;
        let half = 0.5 * h;
        let state_tol = self.opts.deriv_tol * h;
        let nx = self.nx;
        let (res_x, res_y) = self.res.split_at_mut(nx);
        let (fx, fy) = self.fz.split_at(nx);
        let mut norm: f64 = 0.0;
        let mut nan = false;
        // Rows within `state_tol` are within the tolerance whatever the round-off floor: the
        // floor is computed only for the others.
        let inverse_state_tol = if state_tol > 0.0 { 1.0 / state_tol } else { f64::INFINITY };
        for ((((r, &z), &zn), &f), &f_n) in res_x.iter_mut().zip(&self.z).zip(&self.zn).zip(fx).zip(&self.fn_) {
            *r = z - zn - half * (f + f_n);
            nan |= r.is_nan();
            let size = r.abs();
            if size <= state_tol {
                // Not `f64::max`: its NaN handling costs more than the row (NaN is caught above).
                let q = size * inverse_state_tol;
                if q > norm {
                    norm = q;
                }
                continue;
            }
            // Never below what round-off allows in `x − x_n − h/2·(f + f_n)` (and with h = 0
            // the row is x = x_n, met exactly after one update).
            let floor = 1e-14 * (1.0 + z.abs() + half * (f.abs() + f_n.abs()));
            norm = norm.max(size / state_tol.max(floor));
        }
        let inverse_tol = 1.0 / self.opts.tol;
        for (r, &g) in res_y.iter_mut().zip(fy) {
            *r = g;
            nan |= g.is_nan();
            let q = g.abs() * inverse_tol;
            if q > norm {
                norm = q;
            }
        }
        if nan { f64::NAN } else { norm }
    }

    /// The Newton update `dz = M⁻¹·res` with the factors of step `h`, built at an earlier
    /// iterate `z0`. Off nominal frequency every network phasor turns, and the Newton matrix
    /// turns with it: the DAE is unchanged when every phasor pair is turned by φ and every
    /// angle shifted by φ, so `M(z) ≈ R_φ·M(z0)·R_φ⁻¹`, with `R_φ` the rotation of the phasor
    /// pairs (rows and columns alike: row `i` is variable `i`'s equation) and φ the angle
    /// the grid has turned since `z0`. The solve is turned back and forth by φ so that factors
    /// a few steps old still fit a grid that runs 1 Hz low (docs/solver.md, "Chord Newton
    /// in a turning grid").
    fn solve(&mut self, h: f64) -> Result<(), Fault> {
        let slot = self.active;
        self.clock += 1;
        self.factors[slot].used = self.clock;
        let anchor = &self.factors[slot].anchor;
        // e^{jφ} = Σ V·conj(V0) / |Σ V·conj(V0)|: the turn of the phasors, weighted by size.
        let (mut re, mut im) = (0.0, 0.0);
        for (k, &(r, i)) in self.phasors.iter().enumerate() {
            let (r0, i0) = (anchor[2 * k], anchor[2 * k + 1]);
            re += self.z[r] * r0 + self.z[i] * i0;
            im += self.z[i] * r0 - self.z[r] * i0;
        }
        let size = re.hypot(im);
        let turn = (size > 0.0 && size.is_finite()).then(|| (re / size, im / size));
        self.dz.copy_from_slice(&self.res);
        if let Some((cos, sin)) = turn {
            rotate(&mut self.dz, &self.phasors, cos, -sin);
        }
        self.factors[slot].lu.solve(&mut self.dz).map_err(|_| self.fault(h, FailureKind::Singular, None))?;
        if let Some((cos, sin)) = turn {
            rotate(&mut self.dz, &self.phasors, cos, sin);
        }
        Ok(())
    }

    /// The set of factors that may serve a step `h`: the one built for the nearest step
    /// length among those that [`serves`] allows.
    fn usable_factors(&self, h: f64) -> Option<usize> {
        let step = self.opts.step;
        (0..self.factors.len())
            .filter_map(|k| Some((k, self.factors[k].h?)))
            .filter(|&(_, fh)| serves(fh, h, step))
            .min_by(|a, b| (a.1 - h).abs().total_cmp(&(b.1 - h).abs()))
            .map(|(k, _)| k)
    }

    /// The set a factorisation for step `h` goes into.
    fn slot_for(&self, h: f64) -> usize {
        match h {
            0.0 => RESOLVE,
            _ if close_step(self.opts.step, h) => GRID,
            _ => (2..self.factors.len()).min_by_key(|&k| self.factors[k].used).unwrap_or(GRID),
        }
    }

    /// Forgets every set of factors (after an event or a failed solve).
    fn drop_factors(&mut self) {
        for f in &mut self.factors {
            f.h = None;
        }
    }

    /// Analyses every set of factors again, for the entries `learnt` holds now (a Jacobian
    /// entry never seen nonzero before has become so, as when a limit releases).
    fn analyse(&mut self, h: f64) -> Result<(), Fault> {
        let pattern = self.learnt.pattern(&self.pattern);
        let Some(sets) = factor_sets(self.n, &pattern, 2 * self.phasors.len()) else {
            return Err(self.fault(h, FailureKind::Singular, None));
        };
        for (f, new) in self.factors.iter_mut().zip(sets) {
            *f = Factors { used: f.used, ..new };
        }
        self.stats.analyses += 1;
        Ok(())
    }

    /// Builds and factors the Newton matrix `[I − h/2 f_z ; g_z]` at `z`.
    fn factor(&mut self, h: f64) -> Result<(), Fault> {
        self.dae.jacobian(&self.z, &mut self.jac);
        if let Some(p) = self.jac.iter().position(|v| !v.is_finite()) {
            // A derivative that does not exist (|V| at V = 0, say): name its equation.
            self.drop_factors();
            return Err(self.fault(h, FailureKind::NotFinite, Some(self.dae.pattern[p].0)));
        }
        let half = 0.5 * h;
        let np = self.jac.len();
        for (p, &(row, _)) in self.dae.pattern.iter().enumerate() {
            self.mat[p] = if row < self.nx { -half * self.jac[p] } else { self.jac[p] };
        }
        for i in 0..self.n {
            self.mat[np + i] = if i < self.nx { 1.0 } else { 0.0 };
        }
        if self.learnt.see(&self.jac) {
            self.analyse(h)?;
        }
        self.stats.factorisations += 1;
        let slot = self.slot_for(h);
        self.active = slot;
        self.clock += 1;
        self.factors[slot].used = self.clock;
        match self.factors[slot].lu.factor(self.learnt.gather(&self.mat)) {
            Ok(()) => {
                // The re-solve's are refreshed at every iterate (full Newton): never reused.
                self.factors[slot].h = (h > 0.0 || !self.full_resolve).then_some(h);
                let anchor = &mut self.factors[slot].anchor;
                for (k, &(r, i)) in self.phasors.iter().enumerate() {
                    (anchor[2 * k], anchor[2 * k + 1]) = (self.z[r], self.z[i]);
                }
                Ok(())
            }
            Err(LinalgError::Singular | LinalgError::Pattern(_)) => {
                self.drop_factors();
                Err(self.fault(h, FailureKind::Singular, None))
            }
        }
    }
}

/// Turns each phasor pair `(re, im)` of `v` by the angle whose cosine and sine are given.
fn rotate(v: &mut [f64], pairs: &[(usize, usize)], cos: f64, sin: f64) {
    for &(r, i) in pairs {
        let (a, b) = (v[r], v[i]);
        v[r] = a * cos - b * sin;
        v[i] = a * sin + b * cos;
    }
}

/// The set of factors of the output step, and of the re-solve (`h = 0`).
const GRID: usize = 0;
const RESOLVE: usize = 1;
/// Sets of factors kept for other step lengths.
const OTHER_SETS: usize = 3;

/// Whether factors built for step `fh` may serve a step `h`, for an output step `step`: step
/// lengths within a factor of two, or both shorter than a tenth of the output step (the
/// re-solve, `h = 0`, among them: its matrix is a short step's but for `h/2·f_z`, small then
/// against the identity of the state rows). On the stiffest rows the chord iteration then
/// contracts by about `|h − fh|/max(h, fh)`, at worst ½; when it contracts by less than
/// tenfold the factors are rebuilt ([`Run::newton`]), so a mismatch costs at most one
/// iteration — about a tenth of a factorisation on the grids measured (docs/solver.md,
/// "Which factors serve a step"). A crossing's trials, the rest of its step and the
/// re-solve between them then share factors instead of building one set each.
fn serves(fh: f64, h: f64, step: f64) -> bool {
    let longer = fh.max(h);
    (fh - h).abs() <= 0.5 * longer || longer <= 0.1 * step
}

/// Whether two step lengths count as the same: within 2 % (the output step's set of factors,
/// and the ringing watch's run of equal steps).
fn close_step(fh: f64, h: f64) -> bool {
    if h == 0.0 || fh == 0.0 {
        return h == fh;
    }
    (fh - h).abs() <= 0.02 * h
}

fn argmax_abs(v: &[f64]) -> (usize, f64) {
    let mut best = (0, 0.0f64);
    for (i, x) in v.iter().enumerate() {
        if x.is_nan() {
            return (i, f64::NAN);
        }
        if x.abs() > best.1 {
            best = (i, x.abs());
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dae::DaeBuilder;
    use crate::models::Device;
    use crate::models::probe::{Fault as ProbeFault, Probe};
    use crate::source::{FileId, Span};

    /// One probe, started at `x = 0` with a consistent `y0`, run for 1 s at 10 ms.
    fn run_probe(fault: ProbeFault, t_fault: f64, y0: f64, schedule: &[Scheduled]) -> (Dae, Box<Failure>) {
        let mut b = DaeBuilder::new();
        b.add("P", Span::new(FileId(0), 0, 0), Device::Probe(Probe { fault, t_fault, k: 1.0, on: false }));
        let mut dae = b.build().expect("no inputs");
        // The clock is no steady state: skip that check.
        let opts = Options { steady_tol: f64::INFINITY, ..Options::new(1.0, 0.01) };
        let r = simulate(&mut dae, &[0.0, y0], schedule, &[0, 1], opts);
        let f = r.expect_err("the probe fails");
        (dae, f)
    }

    #[test]
    fn a_residual_that_turns_nan_is_named_with_its_time_and_last_values() {
        let (dae, f) = run_probe(ProbeFault::Root, 0.5, 0.5f64.sqrt(), &[]);
        assert_eq!(f.kind, FailureKind::NotFinite);
        assert_eq!(f.row, Some(1), "the equation of y");
        assert!((0.48..=0.5).contains(&f.t), "t = {}", f.t);
        assert!((f.last_good[0] - f.t).abs() < 1e-9, "the clock at the last good step: {:?}", f.last_good);
        assert_eq!(f.trace.t.last().copied(), Some(f.t), "the trace runs up to the failure");
        // The row names its device and equation (results::FailureReport puts them in words).
        let (slot, equation) = dae.describe_row(1);
        assert_eq!((slot.name.as_str(), equation), ("P", "0 = y − output (probe output)"));
        assert_eq!(dae.names[slot.vars[0]], "P.probe.x");
    }

    #[test]
    fn a_trace_the_system_cannot_hold_fails_the_run_at_its_start_with_the_bytes_it_needs() {
        let mut b = DaeBuilder::new();
        let probe = Probe { fault: ProbeFault::Root, t_fault: 1e300, k: 1.0, on: false };
        b.add("P", Span::new(FileId(0), 0, 0), Device::Probe(probe));
        let mut dae = b.build().expect("no inputs");
        let opts = Options { steady_tol: f64::INFINITY, ..Options::new(1e17, 0.01) };
        let f = simulate(&mut dae, &[0.0, 1.0], &[], &[0, 1], opts).expect_err("no memory for 10¹⁹ rows");
        let FailureKind::OutOfMemory { bytes } = f.kind else { panic!("{:?}", f.kind) };
        assert!(bytes as f64 > 1e18, "{bytes}");
        assert_eq!(f.t, 0.0);
        assert_eq!(f.trace.len(), 1, "the initial row only");
    }

    #[test]
    fn a_singular_equation_is_named_by_the_variable_it_leaves_free() {
        let vanish =
            Scheduled { t: 0.3, actions: vec![Action::Set { device: 0, param: 0, value: 0.0 }], label: "k = 0".into() };
        let (_, f) = run_probe(ProbeFault::Vanishing, 0.0, 1.0, &[vanish]);
        assert_eq!(f.kind, FailureKind::Singular);
        assert_eq!(f.row, Some(1));
        assert!((f.t - 0.3).abs() < 1e-12, "at the event: t = {}", f.t);
    }

    #[test]
    fn a_limit_cycle_of_events_is_cut_off_and_reported() {
        let (_, f) = run_probe(ProbeFault::Relay, 0.255, 0.0, &[]);
        let cap = Options::new(1.0, 0.01).max_crossings_per_step;
        assert_eq!(f.kind, FailureKind::Chattering { crossings: cap });
        assert!((f.t - 0.255).abs() < 1e-6, "at the first switch: t = {}", f.t);
        // The located switch, then `cap` more at the same instant, each logged.
        assert_eq!(f.log.len(), cap + 1, "{:?}", f.log.first());
        assert!(f.log.iter().all(|e| (e.t - f.t).abs() < 1e-12));
        assert_eq!(f.log[0].device, "P");
    }
}
