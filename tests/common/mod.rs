//! Helpers shared by the integration tests.
#![allow(dead_code)]

use freqstudy::compile;
use freqstudy::dae::Dae;
use freqstudy::diagnostic::render_all;
use freqstudy::ir::{Ir, Study};
use freqstudy::solver::{self, Outcome, Trace};
use freqstudy::study;
use std::path::Path;

/// Seed Table V HYGOV data (Tw 0.89 s, qNL 0.07), r/Tr the seed's optimum.
pub const HYGOV_SEED: &str = "R 0.05  r 0.85  Tr 1.1 s  Tf 0.05 s  Tg 0.2 s  VELM 0.0333 pu/s \
     Gmax 1.0  Gmin 0.07  Tw 0.89 s  At 0.86  Dturb 2.0  qNL 0.07";

/// A one-unit study: `gov` overrides parts of the seed data (later values win, so they are
/// written as a case), `body` adds statements to the study.
pub fn unit_study(end_s: f64, step_ms: f64, body: &str) -> String {
    format!(
        "generator G {{ rating 7.1375 MVA  governor hygov {{ {HYGOV_SEED} }} }}\n\
         study s {{\n  isolated unit G {{ TM 2.87 s  KD 1  load 0.7 pu }}\n  simulate {end_s} s step {step_ms} ms\n  \
         record speed(G) pm(G) gate(G) flow(G)\n  {body}\n}}\n"
    )
}

/// Checks a study text and returns its IR, failing the test with the rendered diagnostics.
pub fn ir_of(text: &str) -> Ir {
    let c = study::check_str("test.study", text, Path::new("."));
    match c.ir {
        Some(ir) => ir,
        None => panic!("study does not check:\n{}", render_all(&c.diags, &c.sources)),
    }
}

/// `text` with `(from, to)` replacements made in order (each must occur), checked into its IR.
pub fn edited(mut text: String, edits: &[(&str, &str)]) -> Ir {
    for (from, to) in edits {
        assert!(text.contains(from), "test data lacks `{from}`");
        text = text.replacen(from, to, 1);
    }
    ir_of(&text)
}

/// The rendered diagnostics of a study text that does not check (none when it checks).
pub fn diagnostics_of(text: &str) -> Vec<String> {
    let c = study::check_str("test.study", text, Path::new("."));
    c.diags.iter().map(|d| render_all(std::slice::from_ref(d), &c.sources)).collect()
}

/// The largest `|dx/dt|` or `|g|` of the first case of `study` at its initial point.
pub fn residual_at_start(study: &Study) -> f64 {
    let c = compile::compile(study, &study.cases[0]).expect("compiles");
    let mut dae = c.dae;
    let mut f = vec![f64::NAN; dae.len()];
    dae.residual(&c.z0, &mut f);
    max_abs(&f)
}

/// The largest absolute value.
pub fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Runs case `case` of the first study, recording every DAE variable. Returns the outcome
/// and the variable names.
pub fn run_all_vars(study: &Study, case: usize) -> (Outcome, Vec<String>) {
    let c = compile::compile(study, &study.cases[case]).expect("compiles");
    let mut dae = c.dae;
    let all: Vec<usize> = (0..dae.len()).collect();
    let out = solver::simulate(&mut dae, &c.z0, &c.schedule, &all, c.options).expect("simulates");
    (out, dae.names.clone())
}

/// The column of variable `name` (`G.hygov.c`) in a trace of all variables.
pub fn var(trace: &Trace, names: &[String], name: &str) -> Vec<f64> {
    let j = names.iter().position(|n| n == name).unwrap_or_else(|| panic!("no variable {name} in {names:?}"));
    trace.column(j)
}

/// Steady state of the HYGOV isolated unit after the load has moved from `pl0` to `pl`
/// (derived in docs/validation.md): `h = 1`, `q = g = c`, `Δω = R·(c0 − c)`,
/// `At(c − qNL) − Dturb·c·Δω = PL + KD·Δω(1 + Δω)`. Returns `(Δω, c)`.
pub fn droop_steady_state(pl0: f64, pl: f64, r: f64, at: f64, qnl: f64, dturb: f64, kd: f64) -> (f64, f64) {
    let c0 = pl0 / at + qnl;
    // With c = c0 − Δω/R: a·Δω² + b·Δω + k = 0.
    let a = dturb / r - kd;
    let b = -at / r - dturb * c0 - kd;
    let k = at * (c0 - qnl) - pl;
    let dw = small_root(a, b, k);
    (dw, c0 - dw / r)
}

/// Steady state with the gate held at `gmax`: `At(Gmax − qNL) − Dturb·Gmax·Δω = PL + KD·Δω(1+Δω)`.
pub fn limited_steady_state(pl: f64, gmax: f64, at: f64, qnl: f64, dturb: f64, kd: f64) -> f64 {
    small_root(-kd, -dturb * gmax - kd, at * (gmax - qnl) - pl)
}

/// The root of `a x² + b x + k` nearest zero.
pub fn small_root(a: f64, b: f64, k: f64) -> f64 {
    if a.abs() < 1e-300 {
        return -k / b;
    }
    let disc = (b * b - 4.0 * a * k).sqrt();
    // Numerically stable form: x = 2k / (−b ∓ √disc), choosing the sign that avoids cancellation.
    let q = -0.5 * (b + b.signum() * disc);
    let (x1, x2) = (q / a, k / q);
    if x1.abs() < x2.abs() { x1 } else { x2 }
}

/// Asserts that the DAE's dual-number Jacobian at `z` matches central differences:
/// `|J_ad − J_fd| < rel·(1 + |J_fd|)` for every entry.
pub fn assert_jacobian_matches(dae: &mut Dae, z: &[f64], rel: f64) {
    let mut jac = vec![0.0; dae.pattern.len()];
    dae.jacobian(z, &mut jac);
    let n = dae.len();
    let mut dense = vec![0.0; n * n];
    for (p, &(r, col)) in dae.pattern.iter().enumerate() {
        dense[r * n + col] += jac[p];
    }
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for col in 0..n {
        let h = 1e-6 * (1.0 + z[col].abs());
        let (mut zp, mut zm) = (z.to_vec(), z.to_vec());
        zp[col] += h;
        zm[col] -= h;
        dae.residual(&zp, &mut fp);
        dae.residual(&zm, &mut fm);
        for r in 0..n {
            let fd = (fp[r] - fm[r]) / (2.0 * h);
            let ad = dense[r * n + col];
            assert!((ad - fd).abs() < rel * (1.0 + fd.abs()), "J[{r},{col}] = {ad}, finite differences {fd}");
        }
    }
}

/// Every `span` key (and so every byte offset) removed, recursively.
pub fn strip_spans(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("span");
            m.values_mut().for_each(strip_spans);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_spans),
        _ => {}
    }
}

/// The IR of `text` read as the file `name` of `dir`, spans stripped; `None` when it does
/// not check.
pub fn ir_without_spans(name: &str, text: &str, dir: &Path) -> Option<serde_json::Value> {
    let ir = study::check_str(name, text, dir).ir?;
    let mut v = serde_json::to_value(&ir).expect("IR serialises");
    strip_spans(&mut v);
    Some(v)
}

/// Runs the `freqstudy` binary in the repository root.
pub fn freqstudy(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_freqstudy"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("binary runs")
}
