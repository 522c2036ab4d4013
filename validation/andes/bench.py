#!/usr/bin/env python3
"""freqstudy and ANDES 2.0 timed side by side on the cases shipped with ANDES (not run by CI).

For kundur, ieee14, nordic44, npcc and wecc both tools read the same RAW file and the same DYR
records, trip one generator at 1 s and integrate 20 s at 10 ms (the study of compare.py:
loads as constant impedance, `conventions andes`). Timed, interleaved (each round runs every
case once with freqstudy, ANDES at its default tolerance and ANDES at tol 1e-8, one after the
other), best and median of `--repeat` rounds:

* freqstudy: the whole `freqstudy run` process (parse, power flow, initialisation, integration,
  CSV and SVG output), on one thread (`RAYON_NUM_THREADS`, `--threads`);
* ANDES: `TDS.run()` alone (loading, setup and power flow excluded, done before each run).

The table also gives, per case, the worst difference between the two tools' generator speed
traces (any generator, any time, from the first round).

Records left out, the same on both sides: a DYR record of a model freqstudy refuses
(`freqstudy import psse --skip-unsupported` names it) or ANDES lacks (not in its
psse-dyr.yaml) is deleted from the DYR copy both tools read; freqstudy then imports that copy
without `--skip-unsupported`, which proves nothing more was left out. ANDES's own
`Line 'Toggle'` records (a hidden event) are deleted too. Where ANDES reads a PSS/E model as
another of its own (nordic44: GENSAL as GENROU), the notes under the table say so.

Usage (from the repository root):

    python3 validation/andes/bench.py --freqstudy target/release/freqstudy
    python3 validation/andes/bench.py --case kundur --repeat 1      # a quick check
    python3 validation/andes/bench.py --write-docs                   # rewrite docs/performance.md

Without `--freqstudy` the script builds the release binary with cargo. With `--write-docs` the
table replaces what stands between the markers `<!-- bench.py: begin -->` and
`<!-- bench.py: end -->` in docs/performance.md; without it the table is printed. `--json FILE`
keeps every measured time. A case that fails in one tool shows the error in the table; the
others still run.

ANDES is installed with pip into a virtual environment outside the repository (`$ANDES_VENV`,
else `../andes-venv` or `../venv-andes`, whichever exists; common.py); the script re-runs itself
inside it. Nothing of ANDES is copied into the repository.
"""

import argparse
import contextlib
import datetime
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import textwrap
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import (  # noqa: E402  (the helpers shared with compare.py)
    ANDES_VERSION, CASES, END, ROOT, STEP, TIGHT_TOL, TRIP_AT, andes_case, andes_speeds,
    andes_system, dyr_records, ensure_venv, filtered_dyr, freqstudy_bin, freqstudy_flow, freqstudy_speeds,
    import_psse, speed_differences, time_andes, time_freqstudy, write_study,
)

DOC = ROOT / "docs" / "performance.md"
BEGIN, END_MARK = "<!-- bench.py: begin -->", "<!-- bench.py: end -->"
TOLS = ("default", "tight")


@dataclass
class Run:
    """One case: what both tools read, and what was measured."""

    name: str
    raw: Path = None
    dyr: Path = None
    study: Path = None
    names: list = field(default_factory=list)
    trip_gen: int = 0
    buses: int = 0
    unknowns: int = 0
    left_out: dict = field(default_factory=dict)  # model -> records, both sides
    read_as: dict = field(default_factory=dict)  # PSS/E model -> (ANDES model, records)
    walls: dict = field(default_factory=lambda: {"freqstudy": [], "default": [], "tight": []})
    flow: dict = field(default_factory=dict)  # freqstudy's power flow: bus -> (|V|, angle deg)
    flow_dv: float = None  # worst |ΔV| pu of the two power flows
    speed: dict = field(default_factory=dict)  # "default"/"tight" -> worst |Δ speed| pu
    andes_tol: float = None
    init_residual: dict = field(default_factory=dict)  # "default"/"tight" -> tol ANDES's start exceeded
    errors: dict = field(default_factory=dict)  # "prepare"/"freqstudy"/"default"/"tight" -> message


def andes_dyr_models() -> dict:
    """The PSS/E models ANDES reads from a DYR file, each with the ANDES model it becomes."""
    import andes
    import yaml

    with open(Path(andes.__file__).parent / "io" / "psse-dyr.yaml") as f:
        return {m: spec.get("destination", m) for m, spec in yaml.safe_load(f).items()}


def prepare(run: Run, exe, work: Path, env):
    """The DYR both tools read, freqstudy's study, its size and its power flow."""
    case = CASES[run.name]
    run.raw = andes_case(case.raw)
    base = filtered_dyr(andes_case(case.dyr), work / "pssse.dyr")[0]
    probe, refused = import_psse(exe, run.raw, base, work / "probe.study")
    if probe.returncode != 0:
        raise RuntimeError(f"import failed: {probe.stderr.strip()[-600:]}")
    run.buses = int(re.search(r"(\d+) buses", probe.stdout + probe.stderr).group(1))
    andes_models = andes_dyr_models()
    records = [rec for rec, _ in dyr_records(base.read_text())]
    andes_lacks = {r.model for r in records} - set(andes_models)
    run.dyr, dropped = filtered_dyr(base, work / "case.dyr", {r.line for r in refused}, andes_lacks)
    run.left_out = dict(Counter(r.model for r in dropped))
    kept = Counter(r.model for r in records if r not in dropped)
    run.read_as = {m: (andes_models[m], n) for m, n in kept.items() if andes_models[m] != m}
    module = work / "case.study"
    strict, _ = import_psse(exe, run.raw, run.dyr, module, skip=False)
    if strict.returncode != 0:
        raise RuntimeError(f"import of the filtered DYR failed: {strict.stderr.strip()[-600:]}")
    run.study, run.names = write_study(work, module, case.trip)
    run.trip_gen = run.names.index(case.trip) + 1
    run.flow = freqstudy_flow(exe, run.study, work / "flow")[0]
    dae = subprocess.run([exe, "emit", "dae", run.study], capture_output=True, text=True, check=True, env=env)
    run.unknowns = int(re.search(r"(\d+) variables", dae.stdout).group(1))


def measure(run: Run, exe, work: Path, env, first: bool, log):
    """One round of one case: freqstudy, ANDES at its default tolerance, ANDES at TIGHT_TOL."""
    if "prepare" in run.errors:
        return
    out = work / "run"
    if "freqstudy" not in run.errors:
        try:
            run.walls["freqstudy"].append(time_freqstudy(exe, run.study, out, env))
            log(f"{run.name}: freqstudy {run.walls['freqstudy'][-1]:.3f} s")
        except subprocess.CalledProcessError as e:
            run.errors["freqstudy"] = (e.stderr or b"").decode(errors="replace").strip()[-300:] or str(e)
    for key, tol in (("default", None), ("tight", TIGHT_TOL)):
        if key in run.errors:
            continue
        try:
            with contextlib.redirect_stdout(sys.stderr):  # ANDES prints; the table is stdout
                ss = andes_system(run.raw, run.dyr, run.trip_gen, tol)
                if first and key == "default":
                    dv = [abs(run.flow[int(b)][0] - v) for b, v in zip(ss.Bus.idx.v, ss.Bus.v.v) if int(b) in run.flow]
                    run.flow_dv = max(dv, default=None)
                wall = time_andes(ss)
            run.walls[key].append(wall)
            if getattr(ss.TDS, "test_ok", None) is False:
                run.init_residual[key] = ss.TDS.config.tol
            if key == "default":
                run.andes_tol = ss.TDS.config.tol
            log(f"{run.name}: ANDES tol {ss.TDS.config.tol:g} {run.walls[key][-1]:.2f} s")
        except Exception as e:  # ANDES raises many kinds; the case is reported, the rest runs
            run.errors[key] = message(e)
            continue
        if first and "freqstudy" not in run.errors and run.walls["freqstudy"]:
            try:
                an_t, an_speed = andes_speeds(ss)
                fs_t, fs_speed = freqstudy_speeds(out, run.names)
                per_gen = speed_differences(run.names, fs_t, fs_speed, an_t, an_speed)
                run.speed[key] = max(g["worst"] for g in per_gen.values())
            except Exception as e:  # the times stand; the comparison is reported as failed
                run.errors[f"speed comparison, {key}"] = message(e)
        del ss


def message(e: Exception) -> str:
    return (str(e) if isinstance(e, RuntimeError) else f"{type(e).__name__}: {e}")[:300]


def warm_up(log):
    """An untimed short ANDES run, so that no timed run pays for first-call costs."""
    case = CASES["kundur"]
    try:
        with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(sys.stderr):
            dyr = filtered_dyr(andes_case(case.dyr), Path(tmp) / "w.dyr")[0]
            ss = andes_system(andes_case(case.raw), dyr, 2)
            ss.TDS.config.tf = 2.0
            ss.TDS.run()
    except Exception as e:  # only a warm-up: the timed runs report their own failures
        log(f"warm-up: {message(e)}")


def sci(x, digits=0):
    """1e-04 -> 1e-4, 2.93e-03 -> 2.9e-3."""
    mant, exp = f"{x:.{digits}e}".split("e")
    return f"{mant}e{int(exp)}"


def seconds(ws, digits):
    if not ws:
        return "—"
    return f"{min(ws):.{digits}f} / {statistics.median(ws):.{digits}f}"


def ratio(andes, ours):
    if not andes or not ours:
        return "—"
    return f"{min(andes) / min(ours):.0f}× ({statistics.median(andes) / statistics.median(ours):.0f}×)"


def table(runs, meta) -> str:
    tol = next((r.andes_tol for r in runs if r.andes_tol is not None), 1e-4)
    rounds = f"{meta['rounds']} interleaved round{'s' if meta['rounds'] > 1 else ''}"
    intro = (
        f"Measured {meta['date']} by `validation/andes/bench.py` ({rounds}; "
        f"{meta['cpu']}, {meta['cpus']} cores; load average {meta['load_before']} before, "
        f"{meta['load_after']} after; {meta['freqstudy']}, ANDES {meta['andes']}, Python {meta['python']}). "
        f"Generator trip at {TRIP_AT:g} s, {END:g} s at {STEP * 1000:g} ms. Times in seconds, best / median; "
        "freqstudy: the whole `freqstudy run` process on one thread; ANDES: `TDS.run()` alone. "
        "Ratios: best over best (median over median). ΔV: the worst difference of the two power "
        "flows' bus voltages; speed Δ: the worst difference between the two tools' generator "
        "speeds, any generator, any time."
    )
    lines = [
        textwrap.fill(intro, 100, break_on_hyphens=False),
        "",
        f"| case | buses | freqstudy unknowns | freqstudy | ANDES tol {sci(tol)} (default) | ratio "
        f"| ANDES tol {sci(TIGHT_TOL)} | ratio | ΔV pu | speed Δ pu, tol {sci(tol)} / {sci(TIGHT_TOL)} "
        "| DYR records left out (both tools) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    what = {"prepare": "preparation", "freqstudy": "freqstudy", "default": f"ANDES at tol {sci(tol)}",
            "tight": f"ANDES at tol {sci(TIGHT_TOL)}"}
    notes, init = [], {}
    for r in runs:
        fs, de, ti = r.walls["freqstudy"], r.walls["default"], r.walls["tight"]
        speed = " / ".join(sci(r.speed[k], 1) if k in r.speed else "—" for k in TOLS)
        dv = sci(r.flow_dv, 1) if r.flow_dv is not None else "—"
        left = ", ".join(f"{m} ×{n}" for m, n in sorted(r.left_out.items(), key=lambda kv: -kv[1]))
        lines.append(
            f"| {r.name} | {r.buses or '—'} | {r.unknowns or '—'} | {seconds(fs, 3)} | {seconds(de, 2)} "
            f"| {ratio(de, fs)} | {seconds(ti, 2)} | {ratio(ti, fs)} | {dv} | {speed} | {left or 'none'} |"
        )
        for m, (dest, n) in sorted(r.read_as.items()):
            notes.append(f"{r.name}: ANDES reads {m} as {dest} ({n} records); freqstudy has {m}.")
        errors = dict(r.errors)
        if errors.get("default") is not None and errors.get("default") == errors.get("tight"):
            errors["ANDES"] = errors.pop("default")
            del errors["tight"]
        for k, e in errors.items():
            notes.append(f"{r.name}, {what.get(k, k)}: {' '.join(e.split())}")
        for k, t in r.init_residual.items():
            init.setdefault(t, []).append(r.name)
    for t, names in init.items():
        notes.append(
            f"ANDES at tol {sci(t)} reports its initialisation as failed (its start's residual is above "
            f"the tolerance) and runs on: {', '.join(names)}."
        )
    if notes:
        lines.append("")
        for n in notes:
            lines.append(textwrap.fill(n, 100, initial_indent="* ", subsequent_indent="  ", break_on_hyphens=False))
    return "\n".join(lines) + "\n"


def write_docs(text: str):
    doc = DOC.read_text()
    if BEGIN not in doc or END_MARK not in doc:
        sys.exit(f"{DOC}: the markers {BEGIN} and {END_MARK} are missing; add them where the table goes")
    head, rest = doc.split(BEGIN, 1)
    _, tail = rest.split(END_MARK, 1)
    new = f"{head}{BEGIN}\n{text}{END_MARK}{tail}"
    tmp = DOC.with_suffix(".md.tmp")
    tmp.write_text(new)
    os.replace(tmp, DOC)


def cpu_name():
    try:
        return next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--freqstudy", type=Path, help="the binary (default: cargo build --release)")
    ap.add_argument("--case", choices=list(CASES), action="append", help="only this case (repeatable)")
    ap.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    ap.add_argument("--threads", type=int, default=1, help="RAYON_NUM_THREADS for freqstudy (default 1)")
    ap.add_argument("--write-docs", action="store_true", help="rewrite the marked section of docs/performance.md")
    ap.add_argument("--json", type=Path, help="also write every measured time to this file")
    args = ap.parse_args()
    ensure_venv(__file__)
    if args.repeat < 1:
        sys.exit("--repeat must be at least 1")
    exe = str(args.freqstudy.resolve()) if args.freqstudy else str(freqstudy_bin())
    if not Path(exe).is_file():
        sys.exit(f"{exe}: no such freqstudy binary")
    env = {**os.environ, "RAYON_NUM_THREADS": str(args.threads)}

    def log(msg):
        print(msg, file=sys.stderr, flush=True)

    runs = [Run(c) for c in (args.case or list(CASES))]
    load_before = " ".join(f"{x:.1f}" for x in os.getloadavg())
    with tempfile.TemporaryDirectory() as tmp:
        works = {}
        for run in runs:
            works[run.name] = Path(tmp) / run.name
            works[run.name].mkdir()
            try:
                prepare(run, exe, works[run.name], env)
            except (RuntimeError, subprocess.CalledProcessError, ValueError, AttributeError) as e:
                run.errors["prepare"] = str(e)
        warm_up(log)
        for i in range(args.repeat):
            log(f"round {i + 1} of {args.repeat}")
            for run in runs:
                measure(run, exe, works[run.name], env, i == 0, log)
    version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.strip() or "freqstudy"
    tree = Path(exe).resolve().parents[2]  # …/target/release/freqstudy
    head = subprocess.run(["git", "-C", tree, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    if head.returncode == 0 and (tree / "target").is_dir():
        version += f" from a tree at {head.stdout.strip()}"
    meta = {
        "date": datetime.date.today().isoformat(),
        "rounds": args.repeat,
        "cpu": cpu_name(),
        "cpus": os.cpu_count(),
        "load_before": load_before,
        "load_after": " ".join(f"{x:.1f}" for x in os.getloadavg()),
        "freqstudy": version,
        "andes": ANDES_VERSION,
        "python": platform.python_version(),
    }
    text = table(runs, meta)
    if args.json:
        skip = ("raw", "dyr", "study", "names", "flow")
        doc = {"meta": meta, "cases": [{k: v for k, v in vars(r).items() if k not in skip} for r in runs]}
        args.json.write_text(json.dumps(doc, indent=2) + "\n")
    if args.write_docs:
        write_docs(text)
        log(f"wrote the table into {DOC.relative_to(ROOT)}")
    print(text, end="")


if __name__ == "__main__":
    main()
