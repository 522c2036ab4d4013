#!/usr/bin/env python3
"""freqstudy against ANDES 2.0 on the same PSS/E RAW/DYR files (not run by CI).

For the `kundur` (GENROU, EXDC2, TGOV1), `npcc` (GENROU, GENCLS, IEEEX1, TGOV1), `ieee14` and
`wecc` cases (every DYR record; the last two also with the TR of ESST3A/ESDC2A/EXAC1 set to 0,
a definition difference of ANDES; with `--andes-bases` wecc also with freqstudy's copy reading
IEEEG1's valve rates and IEEEST's power input on ANDES's bases) shipped inside the ANDES package, both tools read the same RAW and DYR files, trip one generator at
1 s and integrate 20 s at 10 ms with loads as constant impedance (ANDES converts PQ loads so in
time-domain runs; the study says `loads constant impedance`) and ANDES's model conventions
(`conventions andes`, docs/models.md). The script writes:

* the power-flow differences (bus voltage magnitude and angle),
* the worst difference over time of every generator's speed,
* the wall time of each tool's time-domain run (best of `--repeat`),

to `validation/andes/results.json` and `validation/andes/results.md`.

Usage (from the repository root):

    python3 validation/andes/compare.py            # creates ../andes-venv if missing

ANDES is installed with pip into a virtual environment outside the repository
(`$ANDES_VENV`, else `../andes-venv` or `../venv-andes`, whichever exists; common.py); the script
re-runs itself inside it. Nothing of ANDES is copied into the repository: its case files are read
from the installed package. The case table, the DYR filtering, the study and the runs of both
tools are shared with bench.py (the timing suite) in common.py.
"""

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import (  # noqa: E402  (the helpers shared with bench.py and motor.py)
    ANDES_VERSION, CASES, END, HERE, STEP, TIGHT_TOL, TRIP_AT, andes_case, andes_speeds, andes_system,
    andes_rates, andes_voltages, ensure_venv, freqstudy_bin, freqstudy_flow, freqstudy_speeds, freqstudy_voltages, import_psse,
    pssse_only, set_con, speed_differences, time_andes, time_freqstudy, worst_difference, write_study,
    zero_first_con,
)

# The cases compared (both tools in full, no record left out).
COMPARED = ("kundur", "npcc", "ieee14", "wecc", "ieee14_ieeevc")

# Exciters whose ANDES form computes the voltage transducer's lag but feeds the bus voltage
# itself to the error (docs/validation.md, "Exciters against ANDES"): a definition difference.
# ieee14 and wecc are compared as written and again with those exciters' TR set to 0 in both.
RAW_VOLTAGE_IN_ANDES = ("ESST3A", "ESDC2A", "EXAC1")
WITH_TR_ZERO = ("ieee14", "wecc", "ieee14_ieeevc")

# Cases with a voltage compensator (IEEEVC): every bus voltage is compared too, and the case
# runs again with the compensators' XC set to 0 in both copies (RC is 0 there), to show what
# the compensator itself moves.
WITH_COMPENSATOR = ("ieee14_ieeevc",)


def run_freqstudy(exe, raw, dyr, work: Path, trip: str, repeat: int, voltages=False):
    module = work / "case.study"
    done, _ = import_psse(exe, raw, dyr, module)
    if done.returncode != 0:
        sys.exit(f"import of {raw} failed:\n{done.stderr}")
    study, names = write_study(work, module, trip, voltages)
    flow, slack = freqstudy_flow(exe, study, work / "flow")
    walls = [time_freqstudy(exe, study, work / "run") for _ in range(repeat)]
    t, speeds = freqstudy_speeds(work / "run", names)
    volts = freqstudy_voltages(work / "run") if voltages else {}
    return flow, slack, t, speeds, min(walls), volts


def run_andes(raw, dyr, trip_gen: int, repeat: int, tol=None):
    """ANDES's run; `trip_gen` is the 1-based RAW position of the generator to trip."""
    walls = []
    for _ in range(repeat):
        ss = andes_system(raw, dyr, trip_gen, tol)
        walls.append(time_andes(ss))
    flow = {int(b): (v, math.degrees(a)) for b, v, a in zip(ss.Bus.idx.v, ss.dae.ts.y[0, ss.Bus.v.a], ss.dae.ts.y[0, ss.Bus.a.a])}
    t, speeds = andes_speeds(ss)
    return flow, t, speeds, min(walls), ss


def compare(name, exe, repeat, tr_zero=False, xc_zero=False, andes_bases=False):
    case = CASES[name]
    raw = andes_case(case.raw)
    voltages = name in WITH_COMPENSATOR
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        dyr = pssse_only(andes_case(case.dyr), work / Path(case.dyr).name)
        changed, uncompensated = 0, 0
        if tr_zero:
            dyr, changed = zero_first_con(dyr, work / ("tr0_" + Path(case.dyr).name), RAW_VOLTAGE_IN_ANDES)
        if xc_zero:
            dyr, uncompensated = set_con(dyr, work / ("xc0_" + Path(case.dyr).name), "IEEEVC", 1, "0")
        # `--andes-bases`: freqstudy's copy alone reads IEEEG1's UO, UC and IEEEST's ICS 3 input
        # on the bases ANDES 2.0 reads them on (common.andes_rates; docs/validation.md).
        ours = andes_rates(dyr, work / ("bases_" + Path(case.dyr).name), raw, pss_base=True) if andes_bases else dyr
        fs_flow, slack, fs_t, fs_speed, fs_wall, fs_volts = run_freqstudy(
            exe, raw, ours, work, case.trip, repeat, voltages
        )
        names = list(fs_speed)
        an_flow, an_t, an_speed, an_wall, ss = run_andes(raw, dyr, names.index(case.trip) + 1, repeat)
        andes_tol = ss.TDS.config.tol
        try:
            tight = run_andes(raw, dyr, names.index(case.trip) + 1, 1, tol=TIGHT_TOL)[3]
        except RuntimeError as e:
            # ANDES's own failure at the tight tolerance, reported rather than hidden.
            print(f"{name}: ANDES at tol {TIGHT_TOL:g}: {e}", file=sys.stderr)
            tight = math.nan
    dv = max(abs(fs_flow[b][0] - an_flow[b][0]) for b in an_flow)
    # Angles relative to the slack bus: freqstudy puts the slack at 0, ANDES (as PSS/E) at the
    # RAW file's angle.
    da = max(abs((fs_flow[b][1] - fs_flow[slack][1]) - (an_flow[b][1] - an_flow[slack][1])) for b in an_flow)
    try:
        per_gen = speed_differences(names, fs_t, fs_speed, an_t, an_speed)
    except RuntimeError as e:
        sys.exit(f"{name}: {e}")
    voltage = {}
    if voltages:
        an_volts = andes_voltages(ss)
        for bus, ys in an_volts.items():
            worst, at = worst_difference(fs_t, fs_volts[bus], an_t, ys)
            voltage[f"B{bus}"] = {"worst": worst, "at_s": at}
    label = name
    if tr_zero:
        label += f" (TR 0 in {changed} {'/'.join(RAW_VOLTAGE_IN_ANDES)})"
    if xc_zero:
        label += f" (XC 0 in {uncompensated} IEEEVC)"
    if andes_bases:
        label += " (IEEEG1 UO/UC, IEEEST ICS 3 on ANDES's bases in freqstudy's copy)"
    return {
        "case": label,
        "raw": case.raw,
        "dyr": case.dyr,
        "trip": case.trip,
        "buses": len(an_flow),
        "generators": len(per_gen),
        "flow_worst_dv_pu": dv,
        "flow_worst_dangle_deg": da,
        "speed_worst_pu": max(g["worst"] for g in per_gen.values()),
        "speed_per_generator": per_gen,
        "voltage_worst_pu": max((v["worst"] for v in voltage.values()), default=None),
        "voltage_per_bus": voltage,
        "andes_tds_wall_s": an_wall,
        "andes_tol": andes_tol,
        "andes_tds_wall_tight_s": tight,
        "freqstudy_run_wall_s": fs_wall,
        "speed_ratio": an_wall / fs_wall,
        "andes_steps": len(an_t),
        "freqstudy_rows": len(fs_t),
    }


# Import acceptance (issue "Networks"): case -> whether `--skip-unsupported` is needed
IMPORTS = {"kundur": False, "npcc": False, "ieee14": False, "ieee14_ieeevc": False, "nordic44": False, "wecc": False}


def check_import(name, exe):
    """Imports one ANDES case (first without `--skip-unsupported`, to list what is missing),
    then runs a 20 s generator trip of the imported study."""
    case, skip = CASES[name], IMPORTS[name]
    raw, dyr = andes_case(case.raw), andes_case(case.dyr)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        module = work / "case.study"
        strict, refused = import_psse(exe, raw, dyr, module, skip=False)
        missing = sorted({r.model for r in refused})
        if skip:
            done, _ = import_psse(exe, raw, dyr, module)
            if done.returncode != 0:
                sys.exit(f"{name}: import failed:\n{done.stderr}")
        elif strict.returncode != 0:
            sys.exit(f"{name}: import failed:\n{strict.stderr}")
        study, names = write_study(work, module, case.trip)
        t0 = time.perf_counter()
        run = subprocess.run([exe, "run", study, "-o", work / "run"], capture_output=True, text=True)
        wall = time.perf_counter() - t0
    return {
        "case": name,
        "generators": len(names),
        "strict_import_ok": strict.returncode == 0,
        "missing_models": missing,
        "run_ok": run.returncode == 0,
        "run_wall_s": wall,
        "run_error": "" if run.returncode == 0 else run.stderr[-2000:],
    }


def tight_text(v, fmt, unit=""):
    """A figure of the tight-tolerance run, or why there is none."""
    return "ANDES stops" if math.isnan(v) else f"{v:{fmt}}{unit}"


def write_results(results, imports):
    meta = {
        "andes": ANDES_VERSION,
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "end_s": END,
        "step_s": STEP,
        "trip_at_s": TRIP_AT,
    }
    doc = {"meta": meta, "cases": results, "imports": imports}
    (HERE / "results.json").write_text(json.dumps(doc, indent=2) + "\n")
    lines = [
        "# freqstudy against ANDES 2.0 (written by validation/andes/compare.py)",
        "",
        f"Generator trip at {TRIP_AT:g} s, {END:g} s at {STEP * 1000:g} ms, loads as constant impedance,",
        "`conventions andes`. Wall time: freqstudy's whole `run` process (parse, power flow,",
        "initialisation, integration, CSV and SVG output); ANDES's `TDS.run()` alone. Best of the runs.",
        "",
        "| case | buses | gens | PF max ΔV pu | PF max Δθ deg (to slack) | speed max Δ pu | voltage max Δ pu | ANDES TDS s (tol 1e-4) | ANDES TDS s (tol 1e-8) | freqstudy s | ratio | ratio at 1e-8 |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        dv = r.get("voltage_worst_pu")
        lines.append(
            f"| {r['case']} | {r['buses']} | {r['generators']} | {r['flow_worst_dv_pu']:.2e} | "
            f"{r['flow_worst_dangle_deg']:.2e} | {r['speed_worst_pu']:.2e} | {'—' if dv is None else f'{dv:.2e}'} | "
            f"{r['andes_tds_wall_s']:.3f} | "
            f"{tight_text(r['andes_tds_wall_tight_s'], '.3f')} | {r['freqstudy_run_wall_s']:.3f} | {r['speed_ratio']:.0f}× | "
            f"{tight_text(r['andes_tds_wall_tight_s'] / r['freqstudy_run_wall_s'], '.0f', '×')} |"
        )
    for r in results:
        lines += ["", f"## {r['case']}: worst speed difference per generator", "", "| generator | model | worst pu | at s |", "|---|---|---|---|"]
        for g, v in sorted(r["speed_per_generator"].items(), key=lambda kv: -kv[1]["worst"]):
            lines.append(f"| {g} | {v['model']} | {v['worst']:.2e} | {v['at_s']:.2f} |")
        if r.get("voltage_per_bus"):
            lines += ["", f"## {r['case']}: worst voltage difference per bus (of five)", "", "| bus | worst pu | at s |", "|---|---|---|"]
            for b, v in sorted(r["voltage_per_bus"].items(), key=lambda kv: -kv[1]["worst"])[:5]:
                lines.append(f"| {b} | {v['worst']:.2e} | {v['at_s']:.2f} |")
    lines += [
        "",
        "## Imports of the ANDES cases (`freqstudy import psse`, then a 20 s generator trip)",
        "",
        "| case | generators | strict import | models not converted | run | wall s |",
        "|---|---|---|---|---|---|",
    ]
    for r in imports:
        lines.append(
            f"| {r['case']} | {r['generators']} | {'ok' if r['strict_import_ok'] else 'refused'} | "
            f"{', '.join(r['missing_models']) or '—'} | {'ok' if r['run_ok'] else 'failed'} | {r['run_wall_s']:.2f} |"
        )
    (HERE / "results.md").write_text("\n".join(lines) + "\n")


def merged(results, imports):
    """The results of the runs just made with those of results.json for the other cases, in
    the order COMPARED and IMPORTS give."""
    old = json.loads((HERE / "results.json").read_text()) if (HERE / "results.json").exists() else {}
    base = lambda r: r["case"].split(" (")[0]  # noqa: E731
    rerun = {base(r) for r in results}
    order = {c: i for i, c in enumerate(COMPARED)}
    both = [r for r in old.get("cases", []) if base(r) not in rerun] + results
    variant = lambda r: (" (TR 0" in r["case"]) + 2 * (" (XC 0" in r["case"]) + 4 * ("ANDES's bases" in r["case"])  # noqa: E731
    both.sort(key=lambda r: (variant(r), order.get(base(r), len(order))))
    done = {r["case"] for r in imports}
    kept = [r for r in old.get("imports", []) if r["case"] not in done] + imports
    kept.sort(key=lambda r: list(IMPORTS).index(r["case"]) if r["case"] in IMPORTS else len(IMPORTS))
    return both, kept


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=sorted(COMPARED), action="append")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--andes-bases", action="store_true",
                    help="also run wecc with freqstudy's copy reading IEEEG1 UO/UC and IEEEST ICS 3 as ANDES does")
    args = ap.parse_args()
    ensure_venv(__file__)
    exe = freqstudy_bin()
    chosen = args.case or COMPARED
    results = [compare(c, exe, args.repeat) for c in chosen]
    results += [compare(c, exe, args.repeat, tr_zero=True) for c in chosen if c in WITH_TR_ZERO]
    results += [compare(c, exe, args.repeat, xc_zero=True) for c in chosen if c in WITH_COMPENSATOR]
    results += [compare(c, exe, args.repeat, tr_zero=True, xc_zero=True) for c in chosen if c in WITH_COMPENSATOR]
    if args.andes_bases:
        results += [compare(c, exe, args.repeat, andes_bases=True) for c in chosen if c == "wecc"]
    imports = [check_import(c, exe) for c in (args.case or IMPORTS) if c in IMPORTS]
    if args.case:
        # Only the cases asked for are run again: the others keep their figures.
        results, imports = merged(results, imports)
    write_results(results, imports)
    print((HERE / "results.md").read_text())


if __name__ == "__main__":
    main()
