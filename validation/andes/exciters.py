#!/usr/bin/env python3
"""The reference numbers of freqstudy's ESST3A, ST2CUT, ESDC2A, SCRX, EXAC1 and ESST4B checks against ANDES 2.0
(not run by CI; no PSS/E trace of these models is at hand).

The case: the three-bus system of the PSS/E benchmarks (`tests/reference/psse/SEXS/
ThreeBusMulti.raw`: bus 101 a stiff GENCLS, H 100 s, bus 102 the GENROU under test, bus 103 a
250 MW + 30 Mvar load, constant impedance in the run), with our own DYR files in
`tests/reference/andes/exciters/`:

* `ThreeBus_ESST3A_ST2CUT.dyr`: ESST3A with ANDES ieee14's data (TR 0: ANDES's transducer is
  the same lag, kept out so that the two start from the same measured voltage) and ST2CUT with
  ieee14 unit 2's data (speed input, K1 10, three lead–lags);
* `ThreeBus_ESDC2A.dyr`: ESDC2A with WECC unit 42's data, but TR 0 (ANDES's ESDC2A reads the
  bus voltage directly, its transducer lag is not in the loop), VRMAX 4, VRMIN −4, KE 1 (ANDES
  does not apply PSS/E's special values for zeros).
* `ThreeBus_SCRX.dyr`: SCRX with the PowerSimulationsDynamics benchmark's data
  (`psse/SCRX/ThreeBus_SCRX.dyr`: solid fed, CSWITCH 1, rc/rfd 0). ANDES reads an SCRX record
  as its SEXS (dropping CSWITCH and rc/rfd), which is SCRX exactly in this form.
* `ThreeBus_EXAC1.dyr`: EXAC1 with the PowerSimulationsDynamics benchmark's data
  (`psse/EXAC1/TVC_System.dyr`: KC 1, KD 1, KE 1, no saturation), but TR 0: ANDES's EXAC1
  computes the transducer lag but feeds the bus voltage itself to the error. That benchmark's
  own system has a GENSAL, which ANDES reads as a GENROU, so the exciter is checked on this one.
* `ThreeBus_ESST4B.dyr`: ESST4B with the PSS/E manual's example data as OpenIPSL carries it
  (KPR = KIR 2.97, KPM 1, KIM 0.2, KG 0.1, KP 6.73, KI 0.1, KC 0.1), TR 0.02 (ANDES's ESST4B
  feeds its transducer's output to the error, as PSS/E) and XL 0.05 so that the source reactance
  is in play. Both integral gains are non-zero: ANDES starts its PIs' integrators at the
  steady-state outputs and sets V_ref = vt0, which is PSS/E's initial point only with integral
  action. Neither PI reaches its limits in the run (ANDES's limits track with a gain, PSS/E's
  are non-windup); ANDES's extra VGMAX (20) is not reached.

Event: line 101–102 circuit 1 (ANDES `Line_1`) trips at 1 s; 10 s at 5 ms, fixed step, Newton
tolerance 1e-10. Output `tests/reference/andes/exciters_<case>.csv`: a header, then t, Δω pu,
Efd pu, V102 pu per step. tests/validation.rs runs `scenarios/validation/andes_*.study` (the
same case imported with `freqstudy import psse`, `conventions andes`) and compares.

Usage (from the repository root): python3 validation/andes/exciters.py
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, ensure_venv  # noqa: E402

RAW = ROOT / "tests" / "reference" / "psse" / "SEXS" / "ThreeBusMulti.raw"
DYRS = ROOT / "tests" / "reference" / "andes" / "exciters"
CASES = {
    "esst3a_st2cut": "ThreeBus_ESST3A_ST2CUT.dyr",
    "esdc2a": "ThreeBus_ESDC2A.dyr",
    "scrx": "ThreeBus_SCRX.dyr",
    "exac1": "ThreeBus_EXAC1.dyr",
    "esst4b": "ThreeBus_ESST4B.dyr",
}
END, STEP, TRIP = 10.0, 0.005, 1.0


def run(dyr: Path):
    import andes

    andes.config_logger(stream_level=50)
    ss = andes.load(str(RAW), addfile=str(dyr), setup=False, no_output=True, default_config=True)
    ss.add("Toggle", {"model": "Line", "dev": ss.Line.idx.v[0], "t": TRIP})
    ss.setup()
    if not ss.PFlow.run():
        raise RuntimeError("ANDES's power flow does not converge")
    tds = ss.TDS.config
    tds.tf, tds.tstep, tds.no_tqdm, tds.fixt, tds.shrinkt, tds.tol = END, STEP, 1, 1, 0, 1e-10
    ss.TDS.run()
    if ss.dae.t < END - 1e-6:
        raise RuntimeError(f"ANDES's TDS stopped at {ss.dae.t:g} s")
    ts, g = ss.dae.ts, ss.GENROU
    return zip(ts.t, ts.x[:, g.omega.a[0]] - 1.0, ts.y[:, g.vf.a[0]], ts.y[:, ss.Bus.v.a[1]])


def main():
    ensure_venv(__file__)
    for name, dyr in CASES.items():
        out = ROOT / "tests" / "reference" / "andes" / f"exciters_{name}.csv"
        rows = list(run(DYRS / dyr))
        with out.open("w") as f:
            f.write("t,dw,efd,v102\n")
            for row in rows:
                f.write(",".join(f"{x:.10e}" for x in row) + "\n")
        print(f"wrote {out.relative_to(ROOT)}: {len(rows)} rows")


if __name__ == "__main__":
    main()
