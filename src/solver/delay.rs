//! Dead times (models.md §3.1, a diesel engine's): the history of each delayed signal at the
//! accepted points, and its value at an earlier time by linear interpolation. The delay is at
//! least the step, so the value a step needs is always in the past: it is a known parameter of
//! the step, and the residual and its Jacobian stay free of memory.

use crate::dae::Dae;
use std::collections::VecDeque;

/// One delayed signal.
#[derive(Debug, Clone)]
pub struct DelayLine {
    /// Device (slot index) that reads the delayed value.
    slot: usize,
    /// Global index of the delayed variable.
    var: usize,
    /// The device parameter that receives the delayed value.
    param: usize,
    /// The delay, s.
    delay: f64,
    /// Accepted points `(t, value)`, oldest first.
    history: VecDeque<(f64, f64)>,
}

impl DelayLine {
    /// The dead times of `dae`'s devices, each with the initial value as its history (the
    /// signal was at rest before `t = 0`).
    pub fn all(dae: &Dae, z0: &[f64]) -> Vec<DelayLine> {
        dae.slots
            .iter()
            .enumerate()
            .filter_map(|(slot, s)| {
                let d = s.device.dead_time()?;
                let var = *s.vars.get(d.var)?;
                let history = VecDeque::from([(0.0, *z0.get(var)?)]);
                Some(DelayLine { slot, var, param: d.param, delay: d.delay, history })
            })
            .collect()
    }

    /// Adds the accepted point `z` at `t` (replacing one at the same time), and forgets what no
    /// later step can reach.
    pub fn remember(&mut self, t: f64, z: &[f64]) {
        let value = z[self.var];
        match self.history.back_mut() {
            Some(last) if last.0 >= t => *last = (t, value),
            _ => self.history.push_back((t, value)),
        }
        let oldest_needed = t - self.delay;
        while self.history.len() > 2 && self.history[1].0 <= oldest_needed {
            self.history.pop_front();
        }
    }

    /// The signal at `t`: interpolated between the accepted points around it; before the
    /// first, the first; after the last (a delay shorter than the step), the last.
    pub fn at(&self, t: f64) -> f64 {
        let i = self.history.partition_point(|&(ti, _)| ti <= t);
        match i {
            0 => self.history.front().map_or(0.0, |p| p.1),
            i if i >= self.history.len() => self.history.back().map_or(0.0, |p| p.1),
            i => {
                let ((t0, v0), (t1, v1)) = (self.history[i - 1], self.history[i]);
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            }
        }
    }

    /// Sets the reading device's parameter for a solve at time `t`.
    pub fn apply(&self, dae: &mut Dae, t: f64) {
        let value = self.at(t - self.delay);
        if let Some(slot) = dae.slots.get_mut(self.slot) {
            slot.device.set(self.param, value);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(delay: f64) -> DelayLine {
        DelayLine { slot: 0, var: 0, param: 0, delay, history: VecDeque::from([(0.0, 1.0)]) }
    }

    #[test]
    fn interpolates_between_accepted_points_and_holds_before_the_first() {
        let mut l = line(0.5);
        for k in 1..=10 {
            let t = 0.1 * f64::from(k);
            l.remember(t, &[1.0 + t * t]);
        }
        assert_eq!(l.at(-0.3), l.history[0].1);
        // Between 0.7 and 0.8 the interpolation is linear in t.
        let expected = (1.0 + 0.49) + (0.64 - 0.49) * 0.5;
        assert!((l.at(0.75) - expected).abs() < 1e-12, "{}", l.at(0.75));
        assert_eq!(l.at(5.0), 1.0 + 1.0, "after the last point, the last");
    }

    #[test]
    fn forgets_only_what_no_step_can_reach() {
        let mut l = line(0.25);
        for k in 1..=100 {
            l.remember(0.01 * f64::from(k), &[f64::from(k)]);
        }
        // At t = 1 the oldest needed time is 0.75: the point at or just before it is kept.
        assert!(l.history[0].0 <= 0.75 + 1e-12 && l.history[1].0 > 0.75 - 1e-12, "{:?}", &l.history.range(..3));
        assert!((l.at(0.755) - 75.5).abs() < 1e-9);
        // A point at the same time replaces the last (the re-solve after an event).
        l.remember(1.0, &[7.0]);
        assert_eq!(l.history.back(), Some(&(1.0, 7.0)));
    }
}
