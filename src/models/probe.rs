//! A test-only device that misbehaves on purpose, so the solver's fault paths can be driven
//! where no real model goes: a clock `x` (`dx/dt = 1`) and an output `y` that goes wrong once
//! the clock passes `t_fault`.

use super::{Model, Scalar, c};

/// How the probe goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// `0 = y − √(t_fault − x)`: the root of a negative number past `t_fault`.
    Root,
    /// `0 = k·y − 1`, and an event sets `k = 0`: a singular equation with no solution.
    Vanishing,
    /// A mode logic that re-arms itself: in either mode the guard is `t_fault − x`, so every
    /// switch past `t_fault` asks for another at the same instant (a limit cycle of events).
    Relay,
}

/// The probe.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    /// What goes wrong.
    pub fault: Fault,
    /// When, s.
    pub t_fault: f64,
    /// The gain of [`Fault::Vanishing`] (parameter 0).
    pub k: f64,
    /// Relay position.
    pub on: bool,
}

impl Model for Probe {
    fn kind(&self) -> &'static str {
        "probe"
    }

    fn states(&self) -> &'static [&'static str] {
        &["x"]
    }

    fn algebraics(&self) -> &'static [&'static str] {
        &["y"]
    }

    fn inputs(&self) -> &'static [&'static str] {
        &[]
    }

    fn equations(&self) -> &'static [&'static str] {
        &["dx/dt = 1 (clock)", "0 = y − output (probe output)"]
    }

    fn residual<T: Scalar>(&self, v: &[T], out: &mut [T]) {
        let (x, y) = (v[0], v[1]);
        out[0] = c(1.0);
        out[1] = match self.fault {
            Fault::Root => y - (c::<T>(self.t_fault) - x).sqrt(),
            Fault::Vanishing => y * self.k - c::<T>(1.0),
            Fault::Relay => y - c::<T>(if self.on { 1.0 } else { 0.0 }),
        };
    }

    fn n_guards(&self) -> usize {
        usize::from(self.fault == Fault::Relay)
    }

    fn guards(&self, v: &[f64], out: &mut [f64]) {
        if let Some(g) = out.first_mut() {
            *g = self.t_fault - v[0];
        }
    }

    fn cross(&mut self, _k: usize, _v: &mut [f64]) -> String {
        self.on = !self.on;
        format!("relay {}", if self.on { "on" } else { "off" })
    }

    fn mode(&self) -> &'static str {
        if self.on { "on" } else { "off" }
    }

    fn set(&mut self, p: usize, value: f64) -> bool {
        if p == 0 {
            self.k = value;
        }
        p == 0
    }

    fn get(&self, p: usize) -> Option<f64> {
        (p == 0).then_some(self.k)
    }
}
