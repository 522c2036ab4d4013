#!/usr/bin/env python3
"""Table VI readings: runs the tunes and sweeps of validation/table6/*.study and prints the
tables of docs/reproduction.md ("IV.B Table VI"). Python 3 standard library only.

    python3 validation/table6/run.py             # run everything (10–15 min on two cores), print
    python3 validation/table6/run.py --no-run    # print from the outputs of an earlier run

Outputs go to out/table6/<variant>/ (FREQSTUDY, default ./target/release/freqstudy).
"""

import csv
import math
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(ROOT, "out", "table6")
EXE = os.environ.get("FREQSTUDY", os.path.join(ROOT, "target", "release", "freqstudy"))
VARIANTS = ["base", "kd0", "qnl0", "kd0_qnl0", "novelm"]

# (case, Tw s, TM s, seed r, seed Tr s): the seed's Table VI, HYGOV columns.
UNITS = [
    ("tw089_tm200", 0.89, 2, 1.00, 0.9),
    ("tw089_tm287", 0.89, 2.87, 0.85, 1.1),
    ("tw089_tm400", 0.89, 4, 0.52, 1.5),
    ("tw089_tm600", 0.89, 6, 0.34, 2.0),
    ("tw089_tm800", 0.89, 8, 0.24, 2.4),
    ("tw089_tm1000", 0.89, 10, 0.16, 2.5),
    ("tw089_tm1200", 0.89, 12, 0.12, 2.5),
    ("tw100_tm287", 1, 2.87, 0.78, 1.2),
    ("tw200_tm287", 2, 2.87, 1.07, 1.5),
    ("tw300_tm287", 3, 2.87, 1.24, 1.8),
    ("tw400_tm287", 4, 2.87, 1.26, 2.2),
]

ST2 = "settling_time(speed(CHRF_G1))"
ST5 = "settling_time(speed(CHRF_G1), 5 %)"
OS = "relative_overshoot(speed(CHRF_G1))"
OSPM = "relative_overshoot(pm(CHRF_G1))"
ITAE = "itae(speed(CHRF_G1))"


def run_all():
    for v in VARIANTS:
        study = os.path.join(HERE, v + ".study")
        out = os.path.join(OUT, v)
        for cmd in ("tune", "sweep"):
            print(f"freqstudy {cmd} validation/table6/{v}.study -o out/table6/{v}", file=sys.stderr)
            subprocess.run([EXE, cmd, "--allow-outside", study, "-o", out], check=True, stdout=subprocess.DEVNULL)


def num(s):
    return float(s) if s not in ("", "NaN") else math.nan


def read_tune(v, tune):
    rows = {}
    with open(os.path.join(OUT, v, tune, "tune.csv"), newline="") as f:
        for r in csv.DictReader(f):
            rows[(r["case"], r["point"])] = r
    return rows


def read_grid(v, case):
    with open(os.path.join(OUT, v, "grid_" + case, "sweep.csv"), newline="") as f:
        return [{k: num(x) for k, x in r.items()} for r in csv.DictReader(f)]


def at(grid, r, tr):
    """The grid point at (r, Tr) (the grid holds every seed point)."""
    for p in grid:
        if abs(p["governor.r"] - r) < 1e-6 and abs(p["governor.Tr"] - tr) < 1e-6:
            return p
    raise KeyError((r, tr))


def best(grid, obj, cons, r_step=None):
    """The grid point that minimises `obj` subject to `cons` (a list of (metric, bound)), on
    the whole grid or on its sub-grid of r multiples of `r_step`; ties go to the first."""
    found = None
    for p in grid:
        if r_step and abs(p["governor.r"] / r_step - round(p["governor.r"] / r_step)) > 1e-6:
            continue
        if math.isnan(p[obj]) or any(not (p[m] <= b) for m, b in cons):
            continue
        if found is None or p[obj] < found[obj]:
            found = p
    return found


def f(x, d=2):
    return "n/s" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{d}f}"


def pct(a, b):
    return f"{100 * (a - b) / b:+.0f} %"


def unit_label(tw, tm):
    return f"| {tw:g} | {tm:g} "


def flatness():
    print("\n## Flatness: the objective at freqstudy's optimum and at the seed's (r, Tr)")
    print("settling = 2 % band settling time s; os = speed overshoot, % of the peak deviation;")
    print("optimum = tune settling_os1 (base.study); grid = best point of the 0.01 x 0.1 s grid\n")
    tune = read_tune("base", "settling_os1")
    strict = read_tune("base", "settling_os0")
    itae = read_tune("base", "itae_os1")
    print("| Tw s | TM s | optimum r, Tr s | settling s | os % | seed r, Tr s | settling s | os % "
          "| increase | grid best r, Tr s (settling s) | best Tr at the seed's r (settling s) "
          "| ITAE optimum | ITAE at seed | increase | os <= 0.01 % optimum r, Tr s (settling s) | increase |")
    print("|" + "---|" * 16)
    for case, tw, tm, r, tr in UNITS:
        o = tune[(case, "optimum")]
        so, oo = num(o[ST2]), 100 * num(o[OS])
        g = read_grid("base", case)
        s = at(g, r, tr)
        ss, os_ = s[ST2], 100 * s[OS]
        gb = best(g, ST2, [(OS, 0.01)])
        same_r = best([p for p in g if abs(p["governor.r"] - r) < 1e-6], ST2, [(OS, 0.01)])
        io, iseed = num(itae[(case, "optimum")][ITAE]), num(itae[(case, "start")][ITAE])
        b = strict[(case, "optimum")]
        sb = num(b[ST2])
        print(unit_label(tw, tm)
              + f"| {num(o['governor.r']):.3f}, {num(o['governor.Tr']):.2f} | {f(so)} | {f(oo)} "
              + f"| {r:.2f}, {tr:g} | {f(ss)} | {f(os_)} | {f(ss - so)} s ({pct(ss, so)}) "
              + f"| {gb['governor.r']:.2f}, {gb['governor.Tr']:.1f} ({f(gb[ST2])}) "
              + f"| {same_r['governor.Tr']:.1f} ({f(same_r[ST2])}) "
              + f"| {io:.4f} | {iseed:.4f} | {pct(iseed, io)} "
              + f"| {num(b['governor.r']):.3f}, {num(b['governor.Tr']):.2f} ({f(sb)}) | {pct(ss, sb)} |")


def near(grid, obj, cons, frac):
    """The r and Tr ranges of the feasible grid points within `frac` of the grid optimum."""
    b = best(grid, obj, cons)
    pts = [p for p in grid if not math.isnan(p[obj]) and all(p[m] <= c for m, c in cons)
           and p[obj] <= b[obj] * (1 + frac)]
    rs = [p["governor.r"] for p in pts]
    trs = [p["governor.Tr"] for p in pts]
    return min(rs), max(rs), min(trs), max(trs), len(pts)


def valley():
    print("\n## Where the objective is flat: feasible grid points within 10 % / 25 % of the grid optimum")
    print("(settling 2 %, speed overshoot <= 1 %, base.study; r range, Tr range, number of points)\n")
    print("| Tw s | TM s | seed r, Tr s | within 10 %: r / Tr s (points) | within 25 %: r / Tr s (points) |")
    print("|---|---|---|---|---|")
    for case, tw, tm, r, tr in UNITS:
        g = read_grid("base", case)
        a = near(g, ST2, [(OS, 0.01)], 0.10)
        b = near(g, ST2, [(OS, 0.01)], 0.25)
        print(unit_label(tw, tm) + f"| {r:.2f}, {tr:g} "
              + f"| {a[0]:.2f}–{a[1]:.2f} / {a[2]:.1f}–{a[3]:.1f} ({a[4]}) "
              + f"| {b[0]:.2f}–{b[1]:.2f} / {b[2]:.1f}–{b[3]:.1f} ({b[4]}) |")


# Readings: (label, variant, tune or None, grid objective, grid constraints, grid r step)
READINGS = [
    ("A. settling 2 %, speed os <= 1 % (freqstudy's)", "base", "settling_os1", ST2, [(OS, 0.01)], None),
    ("B. settling 2 %, speed os <= 0.01 %", "base", "settling_os0", ST2, [(OS, 1e-4)], None),
    ("C. settling 5 %, speed os <= 1 %", "base", "settling5_os1", ST5, [(OS, 0.01)], None),
    ("D. settling 5 %, speed os <= 0.01 %", "base", "settling5_os0", ST5, [(OS, 1e-4)], None),
    ("E. settling 2 %, power os <= 1 %", "base", "settling_pmos1", ST2, [(OSPM, 0.01)], None),
    ("F. ITAE, speed os <= 1 %", "base", "itae_os1", ITAE, [(OS, 0.01)], None),
    ("G. KD 0, settling 2 %, speed os <= 1 %", "kd0", "settling_os1", ST2, [(OS, 0.01)], None),
    ("H. KD 0, settling 2 %, speed os <= 0.01 %", "kd0", "settling_os0", ST2, [(OS, 1e-4)], None),
    ("I. qNL 0, settling 2 %, speed os <= 1 %", "qnl0", "settling_os1", ST2, [(OS, 0.01)], None),
    ("J. qNL 0, settling 2 %, speed os <= 0.01 %", "qnl0", "settling_os0", ST2, [(OS, 1e-4)], None),
    ("K. KD 0 and qNL 0, settling 2 %, speed os <= 1 %", "kd0_qnl0", "settling_os1", ST2, [(OS, 0.01)], None),
    ("L. KD 0 and qNL 0, settling 2 %, speed os <= 0.01 %", "kd0_qnl0", "settling_os0", ST2, [(OS, 1e-4)], None),
    ("M. VELM never reached, settling 2 %, speed os <= 1 %", "novelm", "settling_os1", ST2, [(OS, 0.01)], None),
    ("N. grid 0.05 x 0.1 s, settling 2 %, speed os <= 0.01 %", "base", None, ST2, [(OS, 1e-4)], 0.05),
    ("O. grid 0.05 x 0.1 s, settling 5 %, speed os <= 0.01 %", "base", None, ST5, [(OS, 1e-4)], 0.05),
    ("P. grid 0.05 x 0.1 s, KD 0, settling 2 %, speed os <= 0.01 %", "kd0", None, ST2, [(OS, 1e-4)], 0.05),
]


def readings():
    print("\n## Readings of the seed's method: r, Tr s at each optimum; last columns: r and Tr")
    print("against the seed's, mean over the eleven units (and the worst)\n")
    head = " | ".join(c for c, *_ in UNITS)
    print(f"| reading | {head} | r vs seed | Tr vs seed | seed's point meets the constraint "
          "| objective at the seed's point vs the optimum |")
    print("|" + "---|" * (len(UNITS) + 5))
    print("| seed | " + " | ".join(f"{r:.2f}, {tr:g}" for _, _, _, r, tr in UNITS) + " | | | | |")
    for label, v, tune, obj, cons, step in READINGS:
        cells, dr, dt, feasible, cost = [], [], [], 0, []
        for case, _, _, r, tr in UNITS:
            grid = read_grid(v, case)
            s = at(grid, r, tr)
            ok = all(s[m] <= c for m, c in cons)
            feasible += ok
            if tune:
                opt = num(read_tune(v, tune)[(case, "optimum")][obj])
            else:
                opt = best(grid, obj, cons, step)[obj]
            if ok and not math.isnan(s[obj]):
                cost.append((s[obj] - opt) / opt)
            if tune:
                o = read_tune(v, tune)[(case, "optimum")]
                x, y = num(o["governor.r"]), num(o["governor.Tr"])
                cells.append(f"{x:.2f}, {y:.2f}")
            else:
                b = best(grid, obj, cons, step)
                if b is None:
                    cells.append("none")
                    continue
                x, y = b["governor.r"], b["governor.Tr"]
                cells.append(f"{x:.2f}, {y:.1f}")
            dr.append((x - r) / r)
            dt.append((y - tr) / tr)

        def summary(d):
            worst = max(d, key=abs)
            return f"{100 * sum(d) / len(d):+.0f} % ({100 * worst:+.0f} %)"

        c = summary(cost) if cost else "—"
        print(f"| {label} | " + " | ".join(cells) + f" | {summary(dr)} | {summary(dt)} | {feasible} of 11 | {c} |")


def seed_points():
    print("\n## The seed's points under each model variant: settling 2 % s / 5 % s, speed os %, power os %\n")
    print("| variant | " + " | ".join(c for c, *_ in UNITS) + " |")
    print("|" + "---|" * (len(UNITS) + 1))
    for v in VARIANTS:
        cells = []
        for case, _, _, r, tr in UNITS:
            p = at(read_grid(v, case), r, tr)
            cells.append(f"{f(p[ST2])} / {f(p[ST5])}, {f(100 * p[OS])}, {f(100 * p[OSPM], 1)}")
        print(f"| {v} | " + " | ".join(cells) + " |")


def main():
    if "--no-run" not in sys.argv:
        run_all()
    flatness()
    valley()
    readings()
    seed_points()


if __name__ == "__main__":
    main()
