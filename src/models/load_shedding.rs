//! A load-shedding relay (reference models.md §8): under-frequency stages (PSS/E LDSHBL style)
//! or rate-of-change-of-frequency stages, measured at one bus through its frequency meter
//! (§10.5); each stage sheds a fraction of the initial power of the relay's loads.
//!
//! ```text
//! dτ_k/dt = 1 while stage k picks up or its breaker runs, else 0        (eq. 1, models/pickup.rs)
//! T_r·dx/dt = f − x,   0 = rocof − (f − x)/T_r                  (eq. 2: washout, df/dt relays only)
//! 0 = shed − Σ_{k operated} F_k                                        (eq. 3: fraction shed)
//! ```
//!
//! Stage `k`'s condition, as a margin positive while it does not hold (eq. 4):
//! under-frequency `f − f_k`; df/dt `max(rocof − R_k, f − f_sup,k)` with `R_k < 0` the rate
//! threshold and `f_sup,k` the optional supervising frequency (+∞ without one). Each load the
//! relay covers reads `shed` and draws `(scale − shed)` of its initial power (models.md §7.3).

use super::pickup::{Stage, Timing, Transition};
use super::{Model, Scalar, c};

pub use super::pickup::MAX_STAGES;

/// What a relay measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Signal {
    /// The bus frequency, Hz.
    Frequency,
    /// The bus frequency's rate of change through a washout with time constant `tr`, s.
    Rocof {
        /// Washout time constant, s.
        tr: f64,
    },
}

/// One stage's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageSettings {
    /// Threshold: Hz (under-frequency) or Hz/s, negative (df/dt).
    pub threshold: f64,
    /// Supervising frequency, Hz (df/dt stages; +∞ when unsupervised).
    pub supervision: f64,
    /// Pickup time, s.
    pub pickup: f64,
    /// Fraction of the relay's initial load shed, pu.
    pub fraction: f64,
}

/// A relay instance.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadShedding {
    /// What it measures.
    pub signal: Signal,
    /// Its stages, at most [`MAX_STAGES`].
    pub stages: Vec<StageSettings>,
    /// Breaker time, s (the same for every stage).
    pub breaker: f64,
    /// Where each stage is.
    pub at: Vec<Stage>,
    /// Blocked once its bus is de-energised: a relay's under-voltage supervision keeps it from
    /// reading a dead bus as an under-frequency (models.md, "Relays").
    pub blocked: bool,
}

const TIMERS: [&str; MAX_STAGES] = ["tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8"];
const WITH_WASHOUT: [&str; MAX_STAGES + 1] = ["x", "tau1", "tau2", "tau3", "tau4", "tau5", "tau6", "tau7", "tau8"];
const TIMER_EQ: &str = "dτ/dt = 1 while the stage picks up or its breaker runs (models.md §8.1)";
const SHED_EQ: &str = "0 = shed − ΣF of the stages operated";
/// Under-frequency: `n` timers then `shed`, the last `n + 1` entries.
const UF_EQS: [&str; MAX_STAGES + 1] = {
    let mut e = [TIMER_EQ; MAX_STAGES + 1];
    e[MAX_STAGES] = SHED_EQ;
    e
};
/// df/dt with `n` stages: row `n` holds the washout, `n` timers, `rocof` and `shed`.
const ROCOF_EQS: [[&str; MAX_STAGES + 3]; MAX_STAGES + 1] = {
    let mut rows = [[TIMER_EQ; MAX_STAGES + 3]; MAX_STAGES + 1];
    let mut n = 0;
    while n <= MAX_STAGES {
        rows[n][0] = "T_r·dx/dt = f − x (washout, models.md §8.2)";
        rows[n][n + 1] = "0 = rocof − (f − x)/T_r (measured df/dt, Hz/s)";
        rows[n][n + 2] = SHED_EQ;
        n += 1;
    }
    rows
};

impl LoadShedding {
    /// A relay with every stage idle. Stages beyond [`MAX_STAGES`] are refused by the lowering.
    pub fn new(signal: Signal, stages: Vec<StageSettings>, breaker: f64) -> Self {
        let at = vec![Stage::Idle; stages.len()];
        LoadShedding { signal, stages, breaker, at, blocked: false }
    }

    fn washout(&self) -> Option<f64> {
        match self.signal {
            Signal::Rocof { tr } => Some(tr),
            Signal::Frequency => None,
        }
    }

    /// Local index of stage `k`'s timer.
    fn timer(&self, k: usize) -> usize {
        k + usize::from(self.washout().is_some())
    }

    /// Local index of the input `f`.
    fn input(&self) -> usize {
        self.states().len() + self.algebraics().len()
    }

    /// The fraction shed by the stages operated so far.
    pub fn shed(&self) -> f64 {
        self.stages.iter().zip(&self.at).filter(|(_, at)| **at == Stage::Operated).map(|(s, _)| s.fraction).sum()
    }

    /// Stage `k`'s margin (eq. 4) from the local values.
    fn margin(&self, k: usize, v: &[f64]) -> f64 {
        self.stage_margin(&self.stages[k], self.measured(v))
    }

    /// The frequency and, for a df/dt relay, the measured df/dt, read once for every stage.
    fn measured(&self, v: &[f64]) -> (f64, f64) {
        let f = v[self.input()];
        match self.signal {
            Signal::Frequency => (f, 0.0),
            Signal::Rocof { .. } => (f, v[self.states().len()]),
        }
    }

    fn stage_margin(&self, s: &StageSettings, (f, rocof): (f64, f64)) -> f64 {
        if self.blocked {
            // Above every threshold: nothing picks up, a pickup under way resets.
            return 1.0;
        }
        match self.signal {
            Signal::Frequency => f - s.threshold,
            Signal::Rocof { .. } => (rocof - s.threshold).max(f - s.supervision),
        }
    }

    fn timing(&self) -> impl Fn(&StageSettings) -> Timing + '_ {
        |s| Timing { pickup: s.pickup, breaker: self.breaker }
    }

    /// The initial values of the own variables: timers 0, the washout at `f0`, no df/dt, nothing
    /// shed.
    pub fn initial(&self, f0: f64) -> Vec<f64> {
        let mut own = vec![0.0; self.states().len() + self.algebraics().len()];
        if self.washout().is_some() {
            own[0] = f0;
        }
        own
    }
}

impl Model for LoadShedding {
    fn kind(&self) -> &'static str {
        match self.signal {
            Signal::Frequency => "underfrequency relay",
            Signal::Rocof { .. } => "df/dt relay",
        }
    }

    fn states(&self) -> &'static [&'static str] {
        match self.signal {
            Signal::Frequency => &TIMERS[..self.stages.len()],
            Signal::Rocof { .. } => &WITH_WASHOUT[..=self.stages.len()],
        }
    }

    fn algebraics(&self) -> &'static [&'static str] {
        match self.signal {
            Signal::Frequency => &["shed"],
            Signal::Rocof { .. } => &["rocof", "shed"],
        }
    }

    fn inputs(&self) -> &'static [&'static str] {
        &["f"]
    }

    fn equations(&self) -> &'static [&'static str] {
        let n = self.stages.len().min(MAX_STAGES);
        match self.signal {
            Signal::Frequency => &UF_EQS[MAX_STAGES - n..],
            Signal::Rocof { .. } => &ROCOF_EQS[n][..n + 3],
        }
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        for (k, at) in self.at.iter().enumerate() {
            out[self.timer(k)] = c(at.rate());
        }
        let ns = self.states().len();
        let f = v[self.input()];
        if let Some(tr) = self.washout() {
            out[0] = (f - v[0]) / tr;
            out[ns] = v[ns] - (f - v[0]) / tr;
        }
        let shed = ns + self.algebraics().len() - 1;
        out[shed] = v[shed] - self.shed();
    }

    fn n_guards(&self) -> usize {
        self.stages.len()
    }

    fn guards(&self, v: &[f64], out: &mut [f64]) {
        let (timing, measured, timers) = (self.timing(), self.measured(v), &v[self.timer(0)..]);
        for (((s, at), &timer), o) in self.stages.iter().zip(&self.at).zip(timers).zip(out.iter_mut()) {
            *o = at.guard(self.stage_margin(s, measured), timer, timing(s));
        }
    }

    fn cross(&mut self, k: usize, v: &mut [f64]) -> String {
        let margin = self.margin(k, v);
        let timing = Timing { pickup: self.stages[k].pickup, breaker: self.breaker };
        let (to, what) = self.at[k].cross(margin, &mut v[self.timer(k)], timing);
        self.at[k] = to;
        let stage = k + 1;
        match what {
            Transition::Started => format!("stage {stage} picking up"),
            Transition::Reset => format!("stage {stage} reset (the frequency recovered before its pickup time)"),
            Transition::PickedUp => format!("stage {stage} picked up; breaker opening"),
            Transition::Operated => format!("stage {stage} operated: {:.4} of the initial load shed", self.stages[k].fraction),
        }
    }

    fn mode(&self) -> &'static str {
        if self.at.contains(&Stage::Operated) { "operated" } else { "armed" }
    }

    fn operated(&self, k: usize) -> bool {
        self.at.get(k) == Some(&Stage::Operated)
    }

    fn set(&mut self, param: usize, value: f64) -> bool {
        if param == param::BLOCKED {
            self.blocked = value != 0.0;
            return true;
        }
        let Some(field) = self.field_mut(param) else { return false };
        *field = value;
        true
    }

    fn get(&self, param: usize) -> Option<f64> {
        if param == param::BLOCKED {
            return Some(if self.blocked { 1.0 } else { 0.0 });
        }
        match param::locate(param) {
            None => Some(self.breaker),
            Some((k, offset)) => self.stages.get(k).map(|s| [s.threshold, s.pickup, s.fraction, s.supervision][offset]),
        }
    }
}

/// Parameter indices for [`Model::set`]: the breaker time, then per stage its threshold,
/// pickup time, fraction and supervising frequency.
pub mod param {
    /// Breaker time.
    pub const BREAKER: usize = 0;
    /// Parameters per stage.
    pub const PER_STAGE: usize = 4;
    /// The blocked flag (1 blocks), past the last stage's parameters.
    pub const BLOCKED: usize = 1 + PER_STAGE * super::MAX_STAGES;
    /// Stage `k`'s parameter `offset` (0 threshold, 1 pickup, 2 fraction, 3 supervision).
    pub fn stage(k: usize, offset: usize) -> usize {
        1 + PER_STAGE * k + offset
    }

    /// The stage and offset of a parameter index; `None` for the breaker time.
    pub fn locate(param: usize) -> Option<(usize, usize)> {
        let i = param.checked_sub(1)?;
        Some((i / PER_STAGE, i % PER_STAGE))
    }
}

impl LoadShedding {
    fn field_mut(&mut self, param: usize) -> Option<&mut f64> {
        let Some((k, offset)) = param::locate(param) else { return Some(&mut self.breaker) };
        let s = self.stages.get_mut(k)?;
        Some(match offset {
            0 => &mut s.threshold,
            1 => &mut s.pickup,
            2 => &mut s.fraction,
            _ => &mut s.supervision,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::testing::model_jacobian_mismatch;

    fn stage(threshold: f64) -> StageSettings {
        StageSettings { threshold, supervision: 49.8, pickup: 0.1, fraction: 0.15 }
    }

    #[test]
    fn starts_at_rest_and_its_jacobian_is_exact() {
        for relay in [
            LoadShedding::new(Signal::Frequency, vec![stage(49.0), stage(48.5)], 0.08),
            LoadShedding::new(Signal::Rocof { tr: 0.1 }, vec![stage(-0.5)], 0.08),
        ] {
            let mut v = relay.initial(50.0);
            v.push(50.0);
            let mut out = vec![f64::NAN; relay.states().len() + relay.algebraics().len()];
            relay.residual(&v, &mut out);
            assert!(out.iter().all(|x| *x == 0.0), "{}: {out:?}", relay.kind());
            assert_eq!(relay.equations().len(), out.len());
            v[0] = 49.9;
            assert!(model_jacobian_mismatch(&relay, &v) < 1e-8);
        }
    }

    #[test]
    fn the_washout_measures_the_rate_of_change() {
        // f falling at 0.6 Hz/s for long against T_r = 0.1 s: x lags f by 0.06 Hz.
        let relay = LoadShedding::new(Signal::Rocof { tr: 0.1 }, vec![stage(-0.5)], 0.08);
        let (f, x) = (49.0, 49.06);
        let v = [x, 0.0, -0.6, 0.0, f];
        let mut out = [f64::NAN; 4];
        relay.residual(&v, &mut out);
        assert!((out[0] + 0.6).abs() < 1e-12, "x follows f at its rate");
        assert!(out[2].abs() < 1e-12, "rocof = (f − x)/T_r");
        let mut g = [0.0];
        relay.guards(&v, &mut g);
        // −0.6 ≤ −0.5 and 49 ≤ 49.8: the condition holds, so an idle stage's guard is negative.
        assert!((g[0] + 0.1).abs() < 1e-12, "{g:?}");
    }

    #[test]
    fn an_operated_stage_adds_its_fraction_to_shed() {
        let mut relay = LoadShedding::new(Signal::Frequency, vec![stage(49.0), stage(48.5)], 0.0);
        let mut v = vec![0.0, 0.0, 0.0, 48.9];
        relay.cross(0, &mut v);
        assert!(!relay.operated(0));
        v[0] = 0.1;
        let text = relay.cross(0, &mut v);
        assert!(relay.operated(0) && !relay.operated(1), "{text}");
        assert!((relay.shed() - 0.15).abs() < 1e-15);
        assert_eq!(relay.get(param::stage(1, 2)), Some(0.15));
        assert!(relay.set(param::BREAKER, 0.1) && relay.breaker == 0.1);
    }
}
