//! The power-flow report: buses, generators, branches, totals (text) and the same as CSV.

use super::csv_out::{field, value};
use crate::ir::Ir;
use crate::network::Topology;
use crate::network::flow::branch_flows;
use crate::network::powerflow::{BusType, Flow};
use std::fmt::Write;

/// The report as text, in MW, Mvar, pu and degrees.
pub fn flow_table(ir: &Ir, dispatch: usize, f: &Flow) -> String {
    let base = ir.system.base_mva;
    let net = &ir.network;
    let d = &ir.dispatches[dispatch];
    let mut s = String::new();
    let _ = writeln!(
        s,
        "power flow of dispatch {} — {} iterations, largest mismatch {:.1e} pu",
        d.name, f.iterations, f.mismatch
    );
    if let Some(&(p, q)) = f.load_scale.first().filter(|_| d.scale.is_some()) {
        let _ = writeln!(s, "  loads scaled by {p:.6} (P) and {q:.6} (Q)");
    }
    let _ = writeln!(s, "\n  {:<14} {:>8} {:>5} {:>9} {:>10}", "bus", "kV", "type", "V pu", "angle deg");
    for (i, b) in net.buses.iter().enumerate() {
        let t = type_name(f.types[i]);
        let _ = writeln!(
            s,
            "  {:<14} {:>8.2} {:>5} {:>9.5} {:>10.4}",
            b.name,
            b.kv,
            t,
            f.v[i].norm(),
            f.v[i].arg().to_degrees()
        );
    }
    let _ = writeln!(s, "\n  {:<14} {:<14} {:>10} {:>10}", "generator", "bus", "P MW", "Q Mvar");
    for sp in &d.setpoints {
        let g = &ir.generators[sp.generator];
        let bus = g.bus.map_or("-", |b| net.buses[b].name.as_str());
        let mark = if f.at_q_limit.contains(&sp.generator) { "  (at Q limit)" } else { "" };
        let _ = writeln!(
            s,
            "  {:<14} {:<14} {:>10.3} {:>10.3}{mark}",
            g.name,
            bus,
            f.gen_p[sp.generator] * base,
            f.gen_q[sp.generator] * base
        );
    }
    if !f.motors.is_empty() {
        let _ = writeln!(s, "\n  {:<14} {:<14} {:>10} {:>10} {:>8}", "motor", "bus", "P MW", "Q Mvar", "slip %");
        for m in &f.motors {
            let motor = &net.motors[m.motor];
            let _ = writeln!(
                s,
                "  {:<14} {:<14} {:>10.3} {:>10.3} {:>8.4}",
                motor.name,
                net.buses[motor.bus].name,
                m.p * base,
                m.q * base,
                100.0 * m.slip
            );
        }
    }
    let flows = branch_flows(net, &Topology::of_dispatch(net, &d.off), f);
    let _ = writeln!(
        s,
        "\n  {:<18} {:<12} {:<12} {:>10} {:>10} {:>10} {:>10}",
        "branch", "from", "to", "P MW", "Q Mvar", "loss MW", "loss Mvar"
    );
    let mut losses = num_complex::Complex64::new(0.0, 0.0);
    for bf in &flows {
        let b = &net.branches[bf.branch];
        let l = bf.losses();
        losses += l;
        let _ = writeln!(
            s,
            "  {:<18} {:<12} {:<12} {:>10.3} {:>10.3} {:>10.4} {:>10.4}",
            b.name,
            net.buses[b.from].name,
            net.buses[b.to].name,
            bf.from.re * base,
            bf.from.im * base,
            l.re * base,
            l.im * base
        );
    }
    let total: (f64, f64) =
        d.setpoints.iter().fold((0.0, 0.0), |(p, q), sp| (p + f.gen_p[sp.generator], q + f.gen_q[sp.generator]));
    let _ = writeln!(
        s,
        "\n  generation {:.3} MW {:.3} Mvar; branch losses {:.3} MW {:.3} Mvar",
        total.0 * base,
        total.1 * base,
        losses.re * base,
        losses.im * base
    );
    s
}

/// The bus table as CSV: name, kV, type, V (pu), angle (deg).
pub fn buses_csv(ir: &Ir, f: &Flow) -> String {
    let mut s = String::from("bus,kV,type,v,angle_deg\n");
    for (i, b) in ir.network.buses.iter().enumerate() {
        let t = type_name(f.types[i]);
        let _ = writeln!(
            s,
            "{},{},{t},{},{}",
            field(&b.name),
            value(b.kv),
            value(f.v[i].norm()),
            value(f.v[i].arg().to_degrees())
        );
    }
    s
}

fn type_name(t: BusType) -> &'static str {
    match t {
        BusType::Slack => "slack",
        BusType::Pv => "PV",
        BusType::Pq => "PQ",
        BusType::Dead => "off",
    }
}
