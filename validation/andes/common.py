"""What the ANDES scripts share: the venv, the cases shipped with ANDES, the DYR filtering, the
generator-trip study, one run of each tool and the comparison of their speed traces.

Not run by CI. ANDES lives in a virtual environment outside the repository; nothing of ANDES
(code or case files) is copied into the repository: the cases are read from the installed
package (`andes.get_case`).
"""

import csv
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
ANDES_VERSION = "2.0.0"
# The venv: `$ANDES_VENV`, else the first of these (next to the repository) that exists, else
# the first one, created with `pip install andes==ANDES_VERSION`.
VENV_CANDIDATES = (ROOT.parent / "andes-venv", ROOT.parent / "venv-andes")

# The event every script runs: one generator tripped at TRIP_AT, END seconds at STEP.
END, STEP, TRIP_AT = 20.0, 0.01, 1.0
# ANDES's Newton tolerance for the second timing (freqstudy converges to 1e-10 pu on algebraic
# rows and 1e-8·h on state rows, docs/solver.md; ANDES's default is 1e-4).
TIGHT_TOL = 1e-8


@dataclass(frozen=True)
class Case:
    raw: str  # inside andes/cases
    dyr: str  # inside andes/cases
    trip: str  # the generator to trip, as freqstudy names it


CASES = {
    "kundur": Case("kundur/kundur.raw", "kundur/kundur_full.dyr", "G2_1"),
    "ieee14": Case("ieee14/ieee14.raw", "ieee14/ieee14.dyr", "G2_1"),
    # ieee14 with an IEEEVC (RC 0, XC 0.06) on the ESST3A of the unit at bus 8.
    "ieee14_ieeevc": Case("ieee14/ieee14_ieeevc.raw", "ieee14/ieee14_ieeevc.dyr", "G2_1"),
    "nordic44": Case("nordic44/N44_BC.raw", "nordic44/N44_BC.dyr", "G3359_1"),
    "npcc": Case("npcc/npcc.raw", "npcc/npcc_full.dyr", "G36_1"),
    "wecc": Case("wecc/wecc.raw", "wecc/wecc_full.dyr", "G5_1"),
}


def venv() -> Path:
    if "ANDES_VENV" in os.environ:
        return Path(os.environ["ANDES_VENV"])
    return next((v for v in VENV_CANDIDATES if (v / "bin" / "python").exists()), VENV_CANDIDATES[0])


def ensure_venv(script):
    """Re-executes `script` inside the ANDES venv, creating it first if needed (nothing to do
    when this interpreter is the venv's)."""
    env = venv()
    python = env / "bin" / "python"
    if Path(sys.prefix).resolve() == env.resolve():
        return
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(env)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", f"andes=={ANDES_VERSION}"], check=True)
    os.execv(str(python), [str(python), str(script), *sys.argv[1:]])


def freqstudy_bin():
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)
    return ROOT / "target" / "release" / "freqstudy"


def andes_case(rel) -> Path:
    import andes

    return Path(andes.get_case(rel))


@dataclass(frozen=True)
class Record:
    line: int  # 1-based, the line the record starts on
    model: str


def dyr_records(text: str) -> list[tuple[Record, list[str]]]:
    """The PSS/E records of a DYR text with their lines (a record starts with a bus number and
    ends at its `/`). Other lines (ANDES's own `Line 'Toggle' …` records) are left out."""
    records, lines, start = [], [], 0
    for n, line in enumerate(text.splitlines(), 1):
        if not lines:
            if not re.match(r"\s*\d", line):
                continue
            start = n
        lines.append(line)
        if "/" in line:
            m = re.match(r"\s*\d+\s+'?([A-Za-z0-9_]+)", lines[0])
            records.append((Record(start, m.group(1).upper() if m else "?"), lines))
            lines = []
    return records


def filtered_dyr(src: Path, out: Path, drop_lines=(), drop_models=()) -> tuple[Path, list[Record]]:
    """A copy of the DYR with only PSS/E records (no hidden ANDES event), without the records
    starting on `drop_lines` of `src` or of a model in `drop_models`; returns it and the records
    left out."""
    kept, dropped = [], []
    for rec, lines in dyr_records(src.read_text()):
        (dropped if rec.line in drop_lines or rec.model in drop_models else kept).append((rec, lines))
    out.write_text("".join("\n".join(lines) + "\n" for _, lines in kept))
    return out, [rec for rec, _ in dropped]


def zero_first_con(dyr: Path, out: Path, models) -> tuple[Path, int]:
    """A copy of the DYR (PSS/E records only) with the first CON of every record of `models`
    set to 0 (their voltage transducer's TR); returns it and how many records changed."""
    texts, changed = [], 0
    for rec, lines in dyr_records(dyr.read_text()):
        if rec.model in models:
            body = " ".join(lines).partition("/")[0].split()
            body[3] = "0"
            lines, changed = [" ".join(body) + " /"], changed + 1
        texts.append("\n".join(lines) + "\n")
    out.write_text("".join(texts))
    return out, changed


def set_con(dyr: Path, out: Path, model: str, k: int, value: str) -> tuple[Path, int]:
    """A copy of the DYR (PSS/E records only) with CON `k` (0-based) of every record of `model`
    set to `value`; returns it and how many records changed."""
    texts, changed = [], 0
    for rec, lines in dyr_records(dyr.read_text()):
        if rec.model == model:
            body = " ".join(lines).partition("/")[0].split()
            body[3 + k] = value
            lines, changed = [" ".join(body) + " /"], changed + 1
        texts.append("\n".join(lines) + "\n")
    out.write_text("".join(texts))
    return out, changed


def pssse_only(dyr: Path, out: Path) -> Path:
    """A copy of the DYR without ANDES's own records (`Line 'Toggle' …`), so that both tools
    read exactly the PSS/E data and no hidden event."""
    return filtered_dyr(dyr, out)[0]


REFUSED = re.compile(r"DYR model (\S+) \(line (\d+)\)")
NOT_CONVERTED = re.compile(r"DYR records? not converted \(([^)]*)\)")


def import_psse(exe, raw, dyr, module: Path, skip=True) -> tuple[subprocess.CompletedProcess, list[Record]]:
    """`freqstudy import psse` (with `--skip-unsupported` unless `skip` is false); returns the
    process and the DYR records freqstudy refused (the same with or without the flag)."""
    cmd = [exe, "import", "psse", raw, dyr, "-o", module] + (["--skip-unsupported"] if skip else [])
    done = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "NO_COLOR": "1"})
    refused = {Record(int(n), m) for m, n in REFUSED.findall(done.stderr)}
    # Past the first 50 diagnostics the warnings are only counted; the summary line names
    # every model left out, so the records are found from it.
    listed = NOT_CONVERTED.search(done.stdout + done.stderr)
    if listed:
        models = {m.strip() for m in listed.group(1).split(",")}
        refused |= {rec for rec, _ in dyr_records(Path(dyr).read_text()) if rec.model in models}
    return done, sorted(refused, key=lambda r: r.line)


def write_study(work: Path, module: Path, trip: str, voltages=False) -> tuple[Path, list[str]]:
    """The comparison study (with every bus's voltage if `voltages`); returns it and the
    generators in RAW order (the importer keeps it, and ANDES numbers its static generators in
    the same order)."""
    text = module.read_text()
    names = re.findall(r"^generator\s+(\S+)\s+at\s", text, re.M)
    records = " ".join(f"speed({g})" for g in names)
    if voltages:
        records += " " + " ".join(f"voltage({b})" for b in re.findall(r"^bus\s+(B\d+)\b", text, re.M))
    study = work / "trip.study"
    study.write_text(
        f'use "{module.name}"\n\n'
        "study gen_trip {\n"
        "    loads constant impedance\n"
        "    conventions andes\n"
        f"    simulate {END:g} s step {STEP * 1000:g} ms\n"
        f"    at {TRIP_AT:g} s trip generator {trip}\n"
        f"    record {records}\n"
        "}\n"
    )
    return study, names


def freqstudy_flow(exe, study: Path, out: Path) -> tuple[dict, int]:
    """`freqstudy flow`: bus number -> (|V| pu, angle deg), and the slack bus."""
    subprocess.run([exe, "flow", study, "-o", out], check=True, capture_output=True)
    flow, slack = {}, None
    with open(next(out.glob("*/flow_buses.csv"))) as f:
        for r in csv.DictReader(f):
            flow[int(r["bus"][1:])] = (float(r["v"]), float(r["angle_deg"]))
            slack = int(r["bus"][1:]) if r["type"] == "slack" else slack
    return flow, slack


def time_freqstudy(exe, study: Path, out: Path, env=None) -> float:
    """The wall time of one whole `freqstudy run` process."""
    t0 = time.perf_counter()
    subprocess.run([exe, "run", study, "-o", out], check=True, capture_output=True, env=env)
    return time.perf_counter() - t0


def freqstudy_voltages(out: Path) -> dict:
    """Bus number -> voltage magnitude trace of a `run` of `write_study(…, voltages=True)`."""
    with open(out / "gen_trip" / "base.csv") as f:
        rows = list(csv.DictReader(f))
    cols = [c for c in rows[0] if c.startswith("voltage(B")]
    return {int(c[len("voltage(B"):-1]): [float(r[c]) for r in rows] for c in cols}


def andes_voltages(ss) -> dict:
    """Bus number -> ANDES's voltage magnitude trace."""
    return {int(b): list(ss.dae.ts.y[:, a]) for b, a in zip(ss.Bus.idx.v, ss.Bus.v.a)}


def worst_difference(fs_t, fs_y, an_t, an_y) -> tuple[float, float]:
    """The worst difference over ANDES's time points between two traces (freqstudy's
    interpolated) and where. At an event time freqstudy has a row before and one after the
    event; the closer one is taken (a jump is compared on either side, not across it)."""
    at_event = {}
    for t, y in zip(fs_t, fs_y):
        at_event.setdefault(t, []).append(y)
    worst, at = 0.0, 0.0
    for t, y in zip(an_t, an_y):
        same = at_event.get(t)
        e = min(abs(v - y) for v in same) if same and len(same) > 1 else abs(interp(fs_t, fs_y, t) - y)
        if e > worst:
            worst, at = e, t
    return worst, at


def freqstudy_speeds(out: Path, names) -> tuple[list[float], dict]:
    """The time column and every generator's speed of a `run` of `write_study`'s study."""
    with open(out / "gen_trip" / "base.csv") as f:
        rows = list(csv.DictReader(f))
    return [float(r["t"]) for r in rows], {g: [float(r[f"speed({g})"]) for r in rows] for g in names}


MACHINES = ("GENROU", "GENCLS")


def andes_system(raw, dyr, trip_gen: int, tol=None):
    """An ANDES system ready for `TDS.run()`: loaded, the generator at 1-based RAW position
    `trip_gen` tripped at TRIP_AT by a Toggle, power flow solved, END s at STEP. Its power flow
    turns a PV generator at its reactive limit into PQ (`PV.pv2pq`, off by default in ANDES),
    as freqstudy's and PSS/E's do; without it the ieee14 flows differ by 3e-2 pu."""
    import andes

    andes.config_logger(stream_level=50)  # failures are raised below, not logged
    ss = andes.load(
        str(raw), addfile=str(dyr), setup=False, no_output=True, default_config=True,
        config_option=["PV.pv2pq=1"],
    )
    machines = [(m, i, g) for m in MACHINES for i, g in zip(getattr(ss, m).idx.v, getattr(ss, m).gen.v)]
    dev = next(((m, i) for m, i, g in machines if int(g) == trip_gen), None)
    if dev is None:
        raise RuntimeError(f"ANDES has no machine on static generator {trip_gen}")
    ss.add("Toggle", {"model": dev[0], "dev": dev[1], "t": TRIP_AT})
    ss.setup()
    if not ss.PFlow.run():
        raise RuntimeError("ANDES's power flow does not converge")
    ss.TDS.config.tf, ss.TDS.config.tstep, ss.TDS.config.no_tqdm = END, STEP, 1
    ss.TDS.config.criteria = 0  # the tripped machine's frozen angle is not a loss of synchronism
    if tol is not None:
        ss.TDS.config.tol = tol
    return ss


def compensated_start(ss):
    """ANDES 2.0 initialises an exciter with an IEEEVC from the bus voltage: its voltage input
    `v`, transducer `LG_y` and `vref0` ignore the compensator's `vcomp`, so at t = 0 the
    exciter's `v` equation is off by `vcomp` (6.1e-3 pu in ieee14_ieeevc) and the unit drifts
    before any event with a `V_ref` that does not absorb the compensation. This puts the
    exciter where its own equations say it starts (docs/validation.md): `v = LG_y = VC0`,
    `vref0 = vref` raised by `vcomp`, the voltage error unchanged. A no-op without IEEEVC."""
    if not hasattr(ss, "IEEEVC") or ss.IEEEVC.n == 0:
        return
    m = ss.IEEEVC
    for k, avr in enumerate(m.avr.v):
        group = ss.groups["Exciter"]
        model = group.idx2model(avr)
        j = model.idx2uid(avr)
        vc, d = float(m.vct.v[k]), float(m.vcomp.v[k])
        model.v.v[j] = vc
        ss.dae.y[model.v.a[j]] = vc
        model.LG_y.v[j] = vc
        ss.dae.x[model.LG_y.a[j]] = vc
        model.vref0.v[j] += d
        model.vref.v[j] += d
        ss.dae.y[model.vref.a[j]] += d


def time_andes(ss) -> float:
    """The wall time of `TDS.run()` (its initialisation included, and with a compensator
    `compensated_start`); an error if the run stops before END."""
    t0 = time.perf_counter()
    if hasattr(ss, "IEEEVC") and ss.IEEEVC.n > 0:
        ss.TDS.init()
        compensated_start(ss)
    ss.TDS.run()
    wall = time.perf_counter() - t0
    if ss.dae.t < END - 1e-6:
        raise RuntimeError(f"ANDES's TDS stopped at {ss.dae.t:g} s")
    return wall


def andes_speeds(ss) -> tuple[list[float], dict]:
    """ANDES's time points and, per static generator (1-based RAW position), its machine
    model, bus and speed deviation trace."""
    speeds = {}
    for m in MACHINES:
        model = getattr(ss, m)
        for i, gen in enumerate(model.gen.v):
            speeds[int(gen)] = (m, int(model.bus.v[i]), [x - 1.0 for x in ss.dae.ts.x[:, model.omega.a[i]]])
    return list(ss.dae.ts.t), speeds


def interp(ts, ys, t):
    lo, hi = 0, len(ts) - 1
    if t <= ts[0]:
        return ys[0]
    if t >= ts[-1]:
        return ys[-1]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    if ts[hi] - ts[lo] < 1e-12:
        return ys[hi]
    return ys[lo] + (t - ts[lo]) / (ts[hi] - ts[lo]) * (ys[hi] - ys[lo])


def speed_differences(names, fs_t, fs_speed, an_t, an_speed) -> dict:
    """Per generator, the worst difference over ANDES's time points between the two speed
    traces (freqstudy's interpolated), and where; machines matched by RAW position, the bus in
    freqstudy's name checked."""
    per_gen = {}
    for gen, (model, bus, ys) in an_speed.items():
        ours = names[gen - 1]
        if not ours.startswith(f"G{bus}_"):
            raise RuntimeError(f"ANDES machine of generator {gen} at bus {bus} is not {ours}")
        worst, at = 0.0, 0.0
        for t, y in zip(an_t, ys):
            e = abs(interp(fs_t, fs_speed[ours], t) - y)
            if e > worst:
                worst, at = e, t
        per_gen[ours] = {"model": model, "worst": worst, "at_s": at}
    return per_gen


def raw_bases(raw: Path) -> tuple[float, dict]:
    """The system base and every generator's MBASE (by bus; wecc has one unit a bus)."""
    lines = raw.read_text().splitlines()
    sbase = float(lines[0].split(",")[1])
    start = next(i for i, l in enumerate(lines) if "Begin Generator data" in l)
    mbase = {}
    for line in lines[start + 1:]:
        if line.strip().startswith("0 /") or line.strip() == "0":
            break
        f = line.split(",")
        mbase[int(f[0])] = float(f[8])
    return sbase, mbase


def andes_rates(dyr: Path, out: Path, raw: Path, pss_base=False) -> Path:
    """A copy of the DYR for freqstudy that reads IEEEG1's valve rates `UO`, `UC` as ANDES 2.0
    does: ANDES converts IEEEG1's K, PMAX, PMIN from the unit's rating to the system base
    (`power=True`) but not UO, UC, so its rates are pu/s of the system base, UO·SBASE/MBASE of
    the unit's; with `pss_base` also IEEEST's `ICS 3` power input on the unit's rating (ANDES's
    `te/SnSb`) by KS·SBASE/MBASE. docs/validation.md, "Bisection of the wecc gap"."""
    sbase, mbase = raw_bases(raw)
    texts = []
    for rec, lines in dyr_records(dyr.read_text()):
        if rec.model == "IEEEG1":
            body = " ".join(lines).partition("/")[0].split()
            scale = sbase / mbase[int(body[0])]
            body[3 + 2 + 4] = repr(float(body[3 + 2 + 4]) * scale)
            body[3 + 2 + 5] = repr(float(body[3 + 2 + 5]) * scale)
            lines = [" ".join(body) + " /"]
        if rec.model == "IEEEST" and pss_base:
            # ICS 3: ANDES feeds te on the unit's rating (te/SnSb), freqstudy PSS/E's PELEC on
            # the system base; KS (CON 12, after the two ICONs) scaled by SBASE/MBASE in
            # freqstudy's copy gives ANDES's loop gain.
            body = " ".join(lines).partition("/")[0].split()
            body[3 + 2 + 12] = repr(float(body[3 + 2 + 12]) * sbase / mbase[int(body[0])])
            lines = [" ".join(body) + " /"]
        texts.append("\n".join(lines) + "\n")
    out.write_text("".join(texts))
    return out
