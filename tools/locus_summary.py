#!/usr/bin/env python3
"""Reads a two-parameter sweep.csv (TR first, RT second, then min_damping) and prints, for a
few TR values, the RT at which the minimum damping ratio first reaches each level (linear
interpolation between grid points along RT). Used for docs/reproduction.md.

Usage: python3 tools/locus_summary.py out/fig9/sweep.csv [out/fig10/sweep.csv ...]
"""
import csv
import sys

TRS = [1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 10.0]
LEVELS = [0.0, 0.1, 0.3, 0.5, 0.7]


def crossing(rts, zs, level):
    for k in range(1, len(rts)):
        a, b = zs[k - 1], zs[k]
        if a < level <= b:
            return rts[k - 1] + (level - a) / (b - a) * (rts[k] - rts[k - 1])
    return None


for path in sys.argv[1:]:
    rows = list(csv.reader(open(path)))
    head, data = rows[0], [[float(x) for x in r] for r in rows[1:]]
    col = head.index("min_damping")
    print(path)
    print("  TR s  " + "  ".join(f"RT(ζ={l:.1f})" for l in LEVELS))
    for tr in TRS:
        pts = sorted((r[1], r[col]) for r in data if abs(r[0] - tr) < 1e-9)
        if not pts:
            continue
        rts, zs = [p[0] for p in pts], [p[1] for p in pts]
        cells = []
        for l in LEVELS:
            c = crossing(rts, zs, l)
            cells.append(f"{c:10.3f}" if c is not None else "         —")
        print(f"  {tr:4.1f}  " + "  ".join(cells))
