//! The network: bus admittance matrix and power flow (reference models.md §10.1).
//!
//! Everything here is on the system base, in per unit. Lines are π sections; a transformer is
//! an ideal `t:1` transformer at its from side (`t = tap·e^{j·shift}`) in series with its
//! impedance, its magnetising admittance at the from side; shunts at 1 pu voltage. Faults add
//! a shunt admittance at their bus.

pub mod flow;
pub mod induction;
pub mod powerflow;

use crate::ir::{Branch, Network, OutOfService};
use num_complex::Complex64;

/// What is in service.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// One flag per branch.
    pub branch_in: Vec<bool>,
    /// One flag per shunt.
    pub shunt_in: Vec<bool>,
    /// Fault admittances at buses, pu.
    pub faults: Vec<(usize, Complex64)>,
}

impl Topology {
    /// Everything in service, no fault.
    pub fn intact(net: &Network) -> Self {
        Topology {
            branch_in: vec![true; net.branches.len()],
            shunt_in: vec![true; net.shunts.len()],
            faults: Vec::new(),
        }
    }

    /// As a dispatch leaves it: its `… off` branches and shunts out of service, no fault.
    pub fn of_dispatch(net: &Network, off: &OutOfService) -> Self {
        let mut top = Self::intact(net);
        for &b in &off.branches {
            top.branch_in[b] = false;
        }
        for &s in &off.shunts {
            top.shunt_in[s] = false;
        }
        top
    }
}

/// The four admittance stamps of a branch: `(y_ff, y_ft, y_tf, y_tt)`.
pub fn branch_stamps(b: &Branch) -> (Complex64, Complex64, Complex64, Complex64) {
    let y = Complex64::new(1.0, 0.0) / Complex64::new(b.r, b.x);
    if b.transformer {
        let t = Complex64::from_polar(b.tap, b.shift);
        let ym = Complex64::new(b.magnetising.0, b.magnetising.1);
        (y / (b.tap * b.tap) + ym, -y / t.conj(), -y / t, y)
    } else {
        let half = Complex64::new(0.0, b.b / 2.0);
        (y + half, -y, -y, y + half)
    }
}

/// Bus admittance matrix as triplets `(row, col, y)`, duplicates to be summed. Shunts and
/// faults included; loads are not (they are injections).
pub fn ybus(net: &Network, top: &Topology) -> Vec<(usize, usize, Complex64)> {
    let mut t = Vec::with_capacity(4 * net.branches.len() + net.buses.len());
    for (b, &on) in net.branches.iter().zip(&top.branch_in) {
        if !on {
            continue;
        }
        let (ff, ft, tf, tt) = branch_stamps(b);
        t.extend([(b.from, b.from, ff), (b.from, b.to, ft), (b.to, b.from, tf), (b.to, b.to, tt)]);
    }
    for (s, _) in net.shunts.iter().zip(&top.shunt_in).filter(|(_, on)| **on) {
        // g absorbs, b > 0 injects reactive power: Y = g − j·(−b) = g + j·b.
        t.push((s.bus, s.bus, Complex64::new(s.g, s.b)));
    }
    for &(bus, y) in &top.faults {
        t.push((bus, bus, y));
    }
    t
}

/// Dense-per-row form of the admittance matrix: for each bus, its `(neighbour, y)` entries
/// with duplicates merged, neighbours in increasing order.
pub fn rows(n: usize, triplets: &[(usize, usize, Complex64)]) -> Vec<Vec<(usize, Complex64)>> {
    let mut rows: Vec<Vec<(usize, Complex64)>> = vec![Vec::new(); n];
    for &(i, j, y) in triplets {
        match rows[i].iter_mut().find(|(k, _)| *k == j) {
            Some(e) => e.1 += y,
            None => rows[i].push((j, y)),
        }
    }
    for r in &mut rows {
        r.sort_by_key(|(k, _)| *k);
    }
    rows
}

/// Islands: connected components of the buses through in-service branches, as a component
/// index per bus (numbered in order of their lowest bus).
pub fn islands(net: &Network, top: &Topology) -> Vec<usize> {
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let n = net.buses.len();
    let mut parent: Vec<usize> = (0..n).collect();
    for (b, &on) in net.branches.iter().zip(&top.branch_in) {
        if on {
            let (a, c) = (root(&mut parent, b.from), root(&mut parent, b.to));
            if a != c {
                parent[a.max(c)] = a.min(c);
            }
        }
    }
    let mut label = vec![usize::MAX; n];
    let mut next = 0;
    (0..n)
        .map(|i| {
            let r = root(&mut parent, i);
            if label[r] == usize::MAX {
                label[r] = next;
                next += 1;
            }
            label[r]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::Branch;
    use crate::source::{FileId, Span};

    fn branch(transformer: bool, tap: f64, shift: f64) -> Branch {
        Branch {
            name: "B".into(),
            transformer,
            from: 0,
            to: 1,
            r: 0.01,
            x: 0.1,
            b: 0.02,
            tap,
            shift,
            magnetising: (0.0, 0.0),
            span: Span::new(FileId(0), 0, 0),
        }
    }

    #[test]
    fn transformer_with_nominal_tap_is_a_series_impedance() {
        let (ff, ft, tf, tt) = branch_stamps(&branch(true, 1.0, 0.0));
        let y = Complex64::new(1.0, 0.0) / Complex64::new(0.01, 0.1);
        for (a, b) in [(ff, y), (ft, -y), (tf, -y), (tt, y)] {
            assert!((a - b).norm() < 1e-12);
        }
    }

    #[test]
    fn off_nominal_tap_stamps_follow_the_ideal_transformer() {
        // Currents from the stamps equal those of an ideal t:1 transformer with y behind it:
        // with V_f, V_t given, the series current is y·(V_f/t − V_t), I_t = −that, I_f = I/t*.
        let (tap, shift) = (1.05, 0.1);
        let (ff, ft, tf, tt) = branch_stamps(&branch(true, tap, shift));
        let t = Complex64::from_polar(tap, shift);
        let y = Complex64::new(1.0, 0.0) / Complex64::new(0.01, 0.1);
        let (vf, vt) = (Complex64::from_polar(1.02, 0.05), Complex64::from_polar(0.98, -0.1));
        let i_series = y * (vf / t - vt);
        let (i_from, i_to) = (i_series / t.conj(), -i_series);
        assert!((ff * vf + ft * vt - i_from).norm() < 1e-12);
        assert!((tf * vf + tt * vt - i_to).norm() < 1e-12);
    }

    #[test]
    fn line_charging_is_split_between_the_ends() {
        let (ff, ft, _, tt) = branch_stamps(&branch(false, 1.0, 0.0));
        assert!(((ff + ft).im - 0.01).abs() < 1e-12 && ((tt + ft).im - 0.01).abs() < 1e-12);
    }
}
