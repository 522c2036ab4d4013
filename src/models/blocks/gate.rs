//! A gate behind a rate limit and a non-windup position limit (models.md §0.3), as a hybrid
//! mode: the five modes, the gate's rate in each, the guards that end each and the mode a
//! crossing leads to. The governors' own files keep their equations and their modes' names.

use crate::models::{Scalar, c};

/// Where the gate is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GateMode {
    /// `dg/dt = w`, the free velocity.
    Free,
    /// `dg/dt` at the opening rate limit.
    RateUp,
    /// `dg/dt` at the closing rate limit.
    RateDown,
    /// `g` on its upper limit, `dg/dt = 0`.
    AtMax,
    /// `g` on its lower limit, `dg/dt = 0`.
    AtMin,
}

/// The limits: opening and closing rates (`down` negative) and positions.
#[derive(Debug, Clone, Copy)]
pub struct GateLimits {
    pub up: f64,
    pub down: f64,
    pub gmax: f64,
    pub gmin: f64,
}

impl GateMode {
    /// `dg/dt` in this mode, `free` the velocity the gate would take unlimited.
    pub fn rate<T: Scalar>(self, free: impl FnOnce() -> T, l: &GateLimits) -> T {
        match self {
            GateMode::Free => free(),
            GateMode::RateUp => c(l.up),
            GateMode::RateDown => c(l.down),
            GateMode::AtMax | GateMode::AtMin => c(0.0),
        }
    }

    /// The four guards, positive while the mode holds, with `w` the free velocity and `g` the
    /// gate: Free: `up − w`, `w − down`, `gmax − g`, `g − gmin`; RateUp: `w − up`, `gmax − g`;
    /// RateDown: `down − w`, `g − gmin`; AtMax: `w`; AtMin: `−w`.
    pub fn guards(self, w: f64, g: f64, l: &GateLimits) -> [f64; 4] {
        let inf = f64::INFINITY;
        match self {
            GateMode::Free => [l.up - w, w - l.down, l.gmax - g, g - l.gmin],
            GateMode::RateUp => [w - l.up, l.gmax - g, inf, inf],
            GateMode::RateDown => [l.down - w, g - l.gmin, inf, inf],
            GateMode::AtMax => [w, inf, inf, inf],
            GateMode::AtMin => [-w, inf, inf, inf],
        }
    }

    /// The mode after guard `k` of [`GateMode::guards`] crossed; on a position limit the gate is
    /// put exactly on it (`g`; the crossing is located to the solver's time tolerance).
    #[must_use]
    pub fn cross(self, k: usize, g: &mut f64, l: &GateLimits) -> GateMode {
        use GateMode::{AtMax, AtMin, Free, RateDown, RateUp};
        let to = match (self, k) {
            (Free, 0) => RateUp,
            (Free, 1) => RateDown,
            (Free, 2) | (RateUp, 1) => AtMax,
            (Free, 3) | (RateDown, 1) => AtMin,
            _ => Free,
        };
        match to {
            AtMax => *g = l.gmax,
            AtMin => *g = l.gmin,
            _ => {}
        }
        to
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_guard_leads_where_its_sign_says_and_a_limit_puts_the_gate_on_it() {
        let l = GateLimits { up: 0.1, down: -0.2, gmax: 1.0, gmin: 0.0 };
        let mut g = 0.99;
        assert_eq!(GateMode::Free.cross(0, &mut g, &l), GateMode::RateUp);
        assert_eq!(GateMode::Free.cross(1, &mut g, &l), GateMode::RateDown);
        assert_eq!((GateMode::RateUp.cross(1, &mut g, &l), g), (GateMode::AtMax, 1.0));
        assert_eq!((GateMode::RateDown.cross(1, &mut g, &l), g), (GateMode::AtMin, 0.0));
        assert_eq!(GateMode::AtMax.cross(0, &mut g, &l), GateMode::Free);
        // Free at w above the opening rate: guard 0 is the one negative.
        let at = GateMode::Free.guards(0.15, 0.5, &l);
        assert!(at[0] < 0.0 && at[1..].iter().all(|x| *x > 0.0), "{at:?}");
        assert_eq!(GateMode::RateDown.rate(|| 7.0, &l), -0.2);
        assert_eq!(GateMode::Free.rate(|| 7.0, &l), 7.0);
    }
}
