#!/usr/bin/env python3
"""The reference numbers of freqstudy's induction-motor test against ANDES 2.0 (not run by CI).

A two-bus 50 Hz case: bus B1 held at 1 pu by a slack (no machine: an infinite bus), a line
r 0.01 + j0.1 pu (100 MVA) to bus B2, and at B2 a 10 MVA single-cage motor, ANDES's Motor3
with the São Miguel pump circuit (Ra 0.006, Xa 0.09, Xm 3.5, R1 0.010, X1 0.09 pu, H 0.5 s) and
the load torque 0.035·(ω + ω²) pu of 100 MVA. A fault of x 0.05 pu at B2 from 1 s to 1.15 s
dips the voltage to 0.33 pu; 3 s at 2 ms, fixed step, Newton tolerance 1e-10.

ANDES's Motor3 writes its load torque as `c1 + c2·ω + c3·ω²` expanded in the slip with the
quadratic coefficient `c2` where `c3` belongs; with `c2 = c3` the two agree, which is why both
are 0.035 here. Its power flow solves the motor with the network (its slip starts at 1 and
goes to the small-slip root for this torque).

The script writes `tests/reference/andes/motor_dip.csv`: a first comment line with the power
flow (slip, P and Q in MW and Mvar, the bus voltage), then one row per step: t, slip, V(B2) pu,
P MW, Q Mvar. freqstudy's test (tests/network.rs, the motor tests) runs the same case with the
motor's P from that first line and compares.

Usage (from the repository root):

    python3 validation/andes/motor.py      # creates ../andes-venv if missing

ANDES is installed with pip into a virtual environment outside the repository
(`$ANDES_VENV`, else `../andes-venv` or `../venv-andes`, whichever exists; common.py); the script
re-runs itself inside it. Nothing of ANDES is copied into the repository, only the numbers it
computes.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, ensure_venv  # noqa: E402  (the venv and its re-execution are shared)

OUT = ROOT / "tests" / "reference" / "andes" / "motor_dip.csv"
END, STEP, FAULT, CLEAR = 3.0, 0.002, 1.0, 1.15
BASE, RATING = 100.0, 10.0


def case():
    import andes

    andes.config_logger(stream_level=40)
    ss = andes.System()
    ss.add("Bus", {"idx": 1, "name": "B1", "Vn": 60.0, "v0": 1.0})
    ss.add("Bus", {"idx": 2, "name": "B2", "Vn": 60.0, "v0": 1.0})
    ss.add("Line", {"idx": "L12", "bus1": 1, "bus2": 2, "r": 0.01, "x": 0.1, "b": 0.0, "Vn1": 60.0, "Vn2": 60.0})
    ss.add("Slack", {"idx": "S1", "bus": 1, "v0": 1.0, "a0": 0.0, "Vn": 60.0, "Sn": BASE})
    ss.add("Motor3", {
        "idx": "M1", "bus": 2, "Sn": RATING, "Vn": 60.0, "fn": 50.0,
        "rs": 0.006, "xs": 0.09, "rr1": 0.010, "xr1": 0.09, "xm": 3.5, "Hm": 0.5,
        "c1": 0.0, "c2": 0.035, "c3": 0.035,
    })
    ss.add("Fault", {"idx": "F1", "bus": 2, "tf": FAULT, "tc": CLEAR, "xf": 0.05, "rf": 0.0})
    ss.setup()
    # KLU's cached symbolic factorisation crashed on this small case; refactorise each solve.
    ss.PFlow.config.linsolve = 1
    ss.TDS.config.linsolve = 1
    ss.PFlow.config.tol = 1e-12
    return ss


def main():
    ensure_venv(__file__)
    import numpy as np

    ss = case()
    assert ss.PFlow.run(), "power flow"
    m = ss.Motor3
    flow = (m.slip.v[0], m.p.v[0] * BASE, m.q.v[0] * BASE, ss.Bus.v.v[1])
    ss.TDS.config.tf, ss.TDS.config.tstep, ss.TDS.config.fixt, ss.TDS.config.shrinkt = END, STEP, 1, 0
    ss.TDS.config.tol, ss.TDS.config.no_tqdm = 1e-10, 1
    ss.TDS.run()
    ts = ss.dae.ts
    cols = [
        ts.t,
        ts.x[:, m.slip.a[0]],
        ts.y[:, ss.Bus.v.a[1]],
        ts.y[:, m.p.a[0]] * BASE,
        ts.y[:, m.q.a[0]] * BASE,
    ]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with OUT.open("w") as f:
        f.write("# power flow: slip {:.12e} p_mw {:.12e} q_mvar {:.12e} v {:.12e}\n".format(*flow))
        f.write("t,slip,v,p_mw,q_mvar\n")
        for row in np.column_stack(cols):
            f.write(",".join(f"{x:.10e}" for x in row) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)}: {len(ts.t)} rows; power flow slip {flow[0]:.6f}, "
          f"P {flow[1]:.6f} MW, Q {flow[2]:.6f} Mvar at {flow[3]:.6f} pu")


if __name__ == "__main__":
    main()
