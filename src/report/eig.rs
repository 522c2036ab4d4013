//! Reports of the linear analysis: `eig.csv` and the printed table.

use super::csv_out::{field, value};
use crate::ir::Study;
use crate::linear::Mode;
use crate::results::Eig;
use std::fmt::Write;

/// Participations below this are left out of the lists.
const SHOWN_PARTICIPATION: f64 = 0.05;

/// `state p; state p; …` for the states of a mode with participation ≥ 5 %, largest first.
fn participants(mode: &Mode, states: &[String]) -> Vec<(String, f64)> {
    let mut p: Vec<(String, f64)> = states
        .iter()
        .zip(&mode.participation)
        .filter(|(_, p)| **p >= SHOWN_PARTICIPATION)
        .map(|(s, p)| (s.clone(), *p))
        .collect();
    p.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    p
}

/// Column names of `eig.csv`.
pub const EIG_HEADER: &str = "case,mode,real,imag,frequency_hz,damping,time_constant,participation";

/// One row per eigenvalue and case; `participation` lists the states with 5 % or more.
pub fn eig_csv(study: &Study, eigs: &[Eig]) -> String {
    let mut out = format!("{EIG_HEADER}\n");
    for e in eigs {
        for (k, m) in e.modes.iter().enumerate() {
            let parts: Vec<String> =
                participants(m, &e.matrix.states).iter().map(|(s, p)| format!("{s} {p:.3}")).collect();
            let cells = [
                field(&study.cases[e.case].name),
                (k + 1).to_string(),
                value(m.re),
                value(m.im),
                value(m.frequency_hz),
                value(m.damping),
                value(m.time_constant),
                field(&parts.join("; ")),
            ];
            out.push_str(&cells.join(","));
            out.push('\n');
        }
    }
    out
}

/// The modes of each case as a readable table; conjugate pairs on one line, an eigenvalue at
/// the origin as `0` with no damping ratio and an infinite time constant.
pub fn eig_table(study: &Study, eigs: &[Eig]) -> String {
    use super::text::{Align::Left, Align::Right, Table};
    let mut s = String::new();
    for e in eigs {
        let case = &study.cases[e.case];
        let _ =
            writeln!(s, "study {}, case {} — {} states; {}", study.name, case.name, e.matrix.n(), e.notes.join("; "));
        let mut t = Table::new(&[
            ("mode", Left),
            ("eigenvalue (1/s)", Left),
            ("f (Hz)", Right),
            ("ζ", Right),
            ("τ (s)", Right),
            ("participation", Left),
        ])
        .indented("  ");
        let mut k = 0;
        let mut origin = 0;
        while k < e.modes.len() {
            let m = &e.modes[k];
            let paired = m.im > 0.0 && e.modes.get(k + 1).is_some_and(|n| n.im < 0.0) && !m.at_origin();
            let label = if paired { format!("{},{}", k + 1, k + 2) } else { (k + 1).to_string() };
            let parts: Vec<String> =
                participants(m, &e.matrix.states).iter().map(|(st, p)| format!("{st} {p:.2}")).collect();
            let (ev, f, zeta, tau) = if m.at_origin() {
                origin += 1;
                ("0 (at the origin)".into(), "—".into(), "—".into(), "∞".into())
            } else {
                let ev = if paired { format!("{:.4} ± j{:.4}", m.re, m.im) } else { format!("{:.4}", m.re) };
                let f = if m.im == 0.0 { "—".into() } else { format!("{:.4}", m.frequency_hz) };
                (ev, f, format!("{:.3}", m.damping), format!("{:.3}", m.time_constant))
            };
            t.row(vec![label, ev, f, zeta, tau, parts.join(", ")]);
            k += if paired { 2 } else { 1 };
        }
        s.push_str(&t.render());
        if origin > 0 {
            let _ = writeln!(
                s,
                "  at the origin: |λ| ≤ {:e} 1/s, no dynamics (a network's angle reference, an infinite bus)",
                crate::linear::ORIGIN
            );
        }
        s.push('\n');
    }
    s
}
