//! The printed counts of `check --summary`: one line per element kind, its breakdown after.

use super::plural;
use crate::ir::inventory::{ByModel, Inventory};
use std::fmt::Write;

/// `genrou 3, gensal 1` (and `none N` when some generator has no such block).
fn by_model(b: &ByModel) -> String {
    let mut parts: Vec<String> = b.models.iter().map(|(m, n)| format!("{m} {n}")).collect();
    if b.none > 0 {
        parts.push(format!("none {}", b.none));
    }
    parts.join(", ")
}

/// A row: the kind, its count, and a breakdown when there is one.
fn row(s: &mut String, what: &str, n: usize, detail: &str) {
    let line = format!("  {what:<14} {n:>5}   {detail}");
    let _ = writeln!(s, "{}", line.trim_end());
}

/// The counts as aligned text; a module without a network says so.
pub fn inventory_text(inv: &Inventory) -> String {
    let mut s = String::new();
    if inv.has_network() {
        let kv: Vec<String> = inv.buses_by_kv.iter().map(|(kv, n)| format!("{kv} kV {n}")).collect();
        row(&mut s, "buses", inv.buses, &kv.join(", "));
        row(&mut s, "lines", inv.lines, "");
        row(&mut s, "transformers", inv.transformers, "");
        row(&mut s, "shunts", inv.shunts, "");
        row(&mut s, "loads", inv.loads, "");
        if inv.generators == 0 {
            row(&mut s, "generators", 0, "");
        } else {
            row(&mut s, "generators", inv.generators, &format!("machines: {}", by_model(&inv.machines)));
            let pad = " ".repeat(25);
            let _ = writeln!(s, "{pad}governors: {}", by_model(&inv.governors));
            let _ = writeln!(s, "{pad}exciters: {}", by_model(&inv.exciters));
        }
        row(&mut s, "motors", inv.motors, "");
        row(&mut s, "relays", inv.relays, &format!("{} stage{}", inv.relay_stages, plural(inv.relay_stages)));
        row(&mut s, "dispatches", inv.dispatches.len(), &inv.dispatches.join(", "));
    } else {
        let _ = writeln!(s, "  no network");
    }
    for (study, unit, cases) in &inv.isolated {
        let _ = writeln!(s, "  study {study}: isolated unit {unit}, {cases} case{}", plural(*cases));
    }
    s
}
