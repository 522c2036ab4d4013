#!/usr/bin/env python3
"""Independent reference for the seed's Fig. 13 study (HYGOV hydro unit on an isolated load).

Written from the equations of shared/docs/models.md §1.2 (HYGOV, PSS/E) and §0.3 (limiter
semantics) plus the isolated-unit rotor equation; it does not use or mirror the Rust code.

The velocity limit (±VELM on dc/dt) and the non-windup position limit (c in [Gmin, Gmax]) are
integrated as a hybrid system: every limiter configuration is its own smooth vector field
(mode), switching surfaces are located by scipy's event detection, and integration restarts
from the located switch point in the new mode. Nothing is clipped inside a smooth RHS.

Usage:
    python hygov_reference.py                      # reference only
    python hygov_reference.py OUT [OUT ...]        # and compare with freqstudy output dirs
    python hygov_reference.py --check-solvers OUT  # also re-run with a second integrator

OUT is a freqstudy output directory (`freqstudy run ... -o OUT`); its traces are read from
OUT/fig13/<case>.csv with columns t,speed(CHRF_G1),pm(CHRF_G1),gate(CHRF_G1).
"""

import argparse
import csv
import math
import os
import sys

import numpy as np
from scipy.integrate import solve_ivp

# ------------------------------------------------------------------ data of the study ----
TM = 2 * 1.435       # s, mechanical starting time (2H)
KD = 1.0             # load damping
PL0, PL1, T_STEP = 0.7, 0.8, 1.0
T_END = 40.0

R, TF, TG, VELM = 0.05, 0.05, 0.2, 0.0333
GMAX, GMIN = 1.0, 0.07
TW, AT, DTURB, QNL = 0.89, 0.86, 2.0, 0.07

CASES = [  # simulator case name, r, Tr
    ("rt085_tr11", 0.85, 1.1),
    ("rt060_tr12", 0.60, 1.2),
    ("rt090_tr12", 0.90, 1.2),
    ("rt090_tr11", 0.90, 1.1),
    ("rt110_tr10", 1.10, 1.0),
    ("rt100_tr12", 1.00, 1.2),
]

SAMPLE_TIMES = [2.0, 5.0, 10.0, 20.0, 40.0]

# limiter modes of the gate command c
FREE, UP, DN, AT_MAX, AT_MIN = "free", "rate+", "rate-", "at_Gmax", "at_Gmin"

# state vector y = [dw, e, c, g, q]
IW, IE, IC, IG, IQ = range(5)


class Unit:
    def __init__(self, r, tr):
        self.r, self.tr = r, tr
        q0 = PL0 / AT + QNL
        self.y0 = np.array([0.0, 0.0, q0, q0, q0])
        self.nref = R * q0
        if not (GMIN <= q0 <= GMAX):
            raise ValueError(f"c0 = {q0} outside [Gmin, Gmax]")

    # algebraic quantities ------------------------------------------------------------
    def v(self, y):
        """Free derivative of the gate command: (e + Tr de/dt)/(r Tr)."""
        uf = self.nref - y[IW] - R * y[IC]
        dedt = (uf - y[IE]) / TF
        return (y[IE] + self.tr * dedt) / (self.r * self.tr)

    @staticmethod
    def pm(y):
        h = (y[IQ] / max(y[IG], 1e-6)) ** 2
        return AT * h * (y[IQ] - QNL) - DTURB * y[IG] * y[IW]

    # vector field of one mode -----------------------------------------------------------
    def rhs(self, t, y, mode, pl):
        dw, e, c, g, q = y
        uf = self.nref - dw - R * c
        dedt = (uf - e) / TF
        v = (e + self.tr * dedt) / (self.r * self.tr)
        if mode == FREE:
            dcdt = v
        elif mode == UP:
            dcdt = VELM
        elif mode == DN:
            dcdt = -VELM
        else:  # AT_MAX / AT_MIN
            dcdt = 0.0
        gg = max(g, 1e-6)
        h = (q / gg) ** 2
        pm = AT * h * (q - QNL) - DTURB * g * dw
        dwdt = ((pm - pl) / (1.0 + dw) - KD * dw) / TM
        dgdt = (c - g) / TG
        dqdt = (1.0 - h) / TW
        return np.array([dwdt, dedt, dcdt, dgdt, dqdt])

    def dpm_dt(self, t, y, mode, pl):
        d = self.rhs(t, y, mode, pl)
        dw, _, _, g, q = y
        h = (q / g) ** 2
        dh = 2.0 * (q / g) * (d[IQ] * g - q * d[IG]) / g ** 2
        return AT * (dh * (q - QNL) + h * d[IQ]) - DTURB * (d[IG] * dw + g * d[IW])

    # events ----------------------------------------------------------------------------
    def switch_events(self, mode):
        """Terminal events of a mode, each as (function, direction, next mode, label)."""
        ev_up = lambda t, y: self.v(y) - VELM
        ev_dn = lambda t, y: self.v(y) + VELM
        ev_v0 = lambda t, y: self.v(y)
        ev_cmax = lambda t, y: y[IC] - GMAX
        ev_cmin = lambda t, y: y[IC] - GMIN
        if mode == FREE:
            return [(ev_up, +1, UP, "v reaches +VELM"), (ev_dn, -1, DN, "v reaches -VELM"),
                    (ev_cmax, +1, AT_MAX, "c reaches Gmax"), (ev_cmin, -1, AT_MIN, "c reaches Gmin")]
        if mode == UP:
            return [(ev_up, -1, FREE, "v drops below +VELM"), (ev_cmax, +1, AT_MAX, "c reaches Gmax")]
        if mode == DN:
            return [(ev_dn, +1, FREE, "v rises above -VELM"), (ev_cmin, -1, AT_MIN, "c reaches Gmin")]
        if mode == AT_MAX:
            return [(ev_v0, -1, FREE, "v turns negative at Gmax")]
        if mode == AT_MIN:
            return [(ev_v0, +1, FREE, "v turns positive at Gmin")]
        raise ValueError(mode)

    def initial_mode(self, y):
        v, c = self.v(y), y[IC]
        if c >= GMAX and v > 0:
            return AT_MAX
        if c <= GMIN and v < 0:
            return AT_MIN
        if v > VELM:
            return UP
        if v < -VELM:
            return DN
        return FREE


class Solution:
    """Piecewise dense output of the hybrid trajectory."""

    def __init__(self):
        self.pieces = []      # (t0, t1, dense, mode)
        self.switches = []    # (t, old mode, new mode, label)
        self.nadirs = []      # local minima of dw: (t, dw)
        self.pm_peaks = []    # local maxima of pm: (t, pm)
        self.n_steps = 0

    def __call__(self, t):
        """State at time t (right-continuous at switches; states are continuous anyway)."""
        for t0, t1, dense, _ in self.pieces:
            if t0 <= t <= t1:
                return dense(t)
        raise ValueError(f"t = {t} outside the solution")


def simulate(r, tr, method="DOP853", rtol=1e-10, atol=1e-12, max_step=0.01):
    unit = Unit(r, tr)
    sol = Solution()
    y = unit.y0.copy()
    mode = unit.initial_mode(y)
    assert mode == FREE
    # flat start check (models.md §0.4 step 5)
    assert np.max(np.abs(unit.rhs(0.0, y, mode, PL0))) < 1e-12

    for (ta, tb, pl) in [(0.0, T_STEP, PL0), (T_STEP, T_END, PL1)]:
        t = ta
        while t < tb - 1e-14:
            sw = unit.switch_events(mode)
            events = []
            for f, direction, _, _ in sw:
                fn = (lambda f: (lambda tt, yy: f(tt, yy)))(f)
                fn.terminal, fn.direction = True, direction
                events.append(fn)
            # non-terminal: nadir of dw (dw/dt crosses 0 upwards), peak of pm
            m, p = mode, pl
            e_nadir = lambda tt, yy, m=m, p=p: unit.rhs(tt, yy, m, p)[IW]
            e_nadir.terminal, e_nadir.direction = False, +1
            e_peak = lambda tt, yy, m=m, p=p: unit.dpm_dt(tt, yy, m, p)
            e_peak.terminal, e_peak.direction = False, -1
            events += [e_nadir, e_peak]

            res = solve_ivp(lambda tt, yy: unit.rhs(tt, yy, m, p), (t, tb), y, method=method,
                            rtol=rtol, atol=atol, max_step=max_step, dense_output=True,
                            events=events)
            if res.status < 0:
                raise RuntimeError(res.message)
            sol.n_steps += len(res.t) - 1
            t_end = res.t[-1]
            sol.pieces.append((t, t_end, res.sol, mode))
            nsw = len(sw)
            for te, ye in zip(res.t_events[nsw], res.y_events[nsw]):
                sol.nadirs.append((te, ye[IW]))
            for te, ye in zip(res.t_events[nsw + 1], res.y_events[nsw + 1]):
                sol.pm_peaks.append((te, Unit.pm(ye)))
            y = res.y[:, -1].copy()
            if res.status == 1:  # a switching surface was reached
                hit = [k for k in range(nsw) if len(res.t_events[k]) and
                       abs(res.t_events[k][0] - t_end) <= 1e-12 * max(1.0, t_end)]
                k = hit[0]
                new_mode = sw[k][2]
                if new_mode == AT_MAX:
                    y[IC] = GMAX
                elif new_mode == AT_MIN:
                    y[IC] = GMIN
                sol.switches.append((t_end, mode, new_mode, sw[k][3]))
                mode = new_mode
            t = t_end
    return unit, sol


def summarise(unit, sol):
    """Nadir, final speed, Pm peak, samples."""
    nadir_t, nadir = min(sol.nadirs, key=lambda x: x[1]) if sol.nadirs else (math.nan, math.nan)
    # global max of pm: interior local maxima or the end points
    cands = list(sol.pm_peaks) + [(0.0, Unit.pm(sol(0.0))), (T_END, Unit.pm(sol(T_END)))]
    pk_t, pk = max(cands, key=lambda x: x[1])
    samples = [(ts, sol(ts)[IW], Unit.pm(sol(ts)), sol(ts)[IG]) for ts in SAMPLE_TIMES]
    return dict(nadir=nadir, nadir_t=nadir_t, dw_end=sol(T_END)[IW], pm_peak=pk, pm_peak_t=pk_t,
                samples=samples)


# ------------------------------------------------------------ simulator comparison ----
def read_trace(path):
    with open(path, newline="") as fh:
        rd = csv.reader(fh)
        header = next(rd)
        rows = [[float(x) for x in row] for row in rd if row]
    a = np.array(rows)
    return header, a


def parabolic_extremum(t, x, k):
    """Vertex of the parabola through samples k-1, k, k+1 (uniform or not)."""
    if k <= 0 or k >= len(t) - 1:
        return t[k], x[k]
    t0, t1, t2 = t[k - 1], t[k], t[k + 1]
    x0, x1, x2 = x[k - 1], x[k], x[k + 1]
    den = (t0 - t1) * (t0 - t2) * (t1 - t2)
    A = (t2 * (x1 - x0) + t1 * (x0 - x2) + t0 * (x2 - x1)) / den
    B = (t2 * t2 * (x0 - x1) + t1 * t1 * (x2 - x0) + t0 * t0 * (x1 - x2)) / den
    C = x0 - A * t0 * t0 - B * t0
    if A == 0:
        return t1, x1
    tv = -B / (2 * A)
    return tv, A * tv * tv + B * tv + C


def rate_limit_intervals_from_gate(t, g, span=0.01, tol=1e-4):
    """Estimate when |dc/dt| = VELM from the gate trace only (c itself is not recorded).

    c = g + Tg dg/dt, so dc/dt = g' + Tg g''; both derivatives by central differences over
    +-span on the uniform part of the grid (duplicate event rows removed). Returns the
    intervals (sign, t_enter, t_leave) where |dc/dt| >= VELM - tol, entry/exit times by
    linear interpolation of the crossing of that level. This estimator smooths the corner of
    the rate-limited signal, so it is biased by O(span); apply it to the reference sampled on
    the same grid to see the bias.
    """
    keep = np.concatenate([[True], np.diff(t) > 1e-12])
    t, g = t[keep], g[keep]
    dt = np.median(np.diff(t))
    n = max(1, int(round(span / dt)))
    H = n * dt
    tc = t[n:-n]
    g1 = (g[2 * n:] - g[:-2 * n]) / (2 * H)
    g2 = (g[2 * n:] - 2 * g[n:-n] + g[:-2 * n]) / (H * H)
    dc = g1 + TG * g2
    out = []
    for sign in (+1, -1):
        s = sign * dc - (VELM - tol)
        inside = s >= 0
        k = 0
        while k < len(s):
            if inside[k]:
                k0 = k
                while k < len(s) and inside[k]:
                    k += 1
                k1 = k  # first index outside (or len)
                te = tc[k0] if k0 == 0 else tc[k0 - 1] + (tc[k0] - tc[k0 - 1]) * (-s[k0 - 1]) / (s[k0] - s[k0 - 1])
                tl = tc[-1] if k1 >= len(s) else tc[k1 - 1] + (tc[k1] - tc[k1 - 1]) * s[k1 - 1] / (s[k1 - 1] - s[k1])
                out.append((sign, te, tl))
            k += 1
    return sorted(out, key=lambda x: x[1])


def fmt_intervals(iv):
    if not iv:
        return "none"
    return ", ".join(f"{'+' if s > 0 else '-'}VELM {a:.4f}..{b:.4f}" for s, a, b in iv)


def ref_intervals(sol):
    """Exact rate-limit intervals of the reference from its switch list."""
    out, cur = [], None
    for (ts, old, new, _) in sol.switches:
        if new in (UP, DN):
            cur = (+1 if new == UP else -1, ts)
        elif old in (UP, DN) and cur is not None:
            out.append((cur[0], cur[1], ts))
            cur = None
    if cur is not None:
        out.append((cur[0], cur[1], T_END))
    return out


def compare(name, unit, sol, outdir):
    path = os.path.join(outdir, "fig13", f"{name}.csv")
    header, a = read_trace(path)
    assert header[:4] == ["t", "speed(CHRF_G1)", "pm(CHRF_G1)", "gate(CHRF_G1)"], header
    t, sp, pm, gt = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    ys = np.array([sol(tt) for tt in t])
    ref_sp, ref_pm, ref_g = ys[:, IW], np.array([Unit.pm(y) for y in ys]), ys[:, IG]
    res = {}
    early = t <= 10.0
    for key, x, xr in [("speed", sp, ref_sp), ("pm", pm, ref_pm), ("gate", gt, ref_g)]:
        d = np.abs(x - xr)
        k = int(np.argmax(d))
        res[key] = (d[k], t[k], d[early].max(), d[~early].max())
    k = int(np.argmin(sp))
    res["nadir_grid"] = (t[k], sp[k])
    res["nadir_parab"] = parabolic_extremum(t, sp, k)
    k = int(np.argmax(pm))
    res["pm_peak_grid"] = (t[k], pm[k])
    res["pm_peak_parab"] = parabolic_extremum(t, pm, k)
    res["rate_sim"] = rate_limit_intervals_from_gate(t, gt)
    res["rate_ref_est"] = rate_limit_intervals_from_gate(t, ref_g)
    res["samples"] = []
    for ts in SAMPLE_TIMES:
        kk = int(np.argmin(np.abs(t - ts)))
        res["samples"].append((t[kk], sp[kk], pm[kk]))
    res["n_rows"] = len(t)
    res["dt"] = float(np.median(np.diff(t)))
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdirs", nargs="*", help="freqstudy output directories to compare with")
    ap.add_argument("--method", default="DOP853", help="solve_ivp method (default DOP853)")
    ap.add_argument("--check-solvers", action="store_true",
                    help="also integrate with Radau and print the difference between the two")
    args = ap.parse_args()

    print(f"reference: solve_ivp {args.method}, rtol 1e-10, atol 1e-12, max_step 0.01 s, "
          f"hybrid limiter modes with event location")
    for name, r, tr in CASES:
        unit, sol = simulate(r, tr, method=args.method)
        s = summarise(unit, sol)
        print(f"\n=== {name}  r = {r:.2f}, Tr = {tr:.1f} s   ({len(sol.pieces)} segments, {sol.n_steps} steps)")
        print(f"  nadir dw = {s['nadir']:.9f} at t = {s['nadir_t']:.6f} s;  dw(40 s) = {s['dw_end']:.9f}")
        print(f"  peak Pm  = {s['pm_peak']:.9f} at t = {s['pm_peak_t']:.6f} s")
        for (ts, old, new, label) in sol.switches:
            print(f"  switch t = {ts:.6f} s  {old:>7} -> {new:<7}  ({label})")
        if not sol.switches:
            print("  no limiter switch")
        print("  samples   t      dw              Pm             gate")
        for (ts, w, p, g) in s["samples"]:
            print(f"          {ts:5.1f}  {w: .9e}  {p:.9e}  {g:.9e}")
        if args.check_solvers:
            _, sol2 = simulate(r, tr, method="Radau")
            tt = np.linspace(0, T_END, 4001)
            y1 = np.array([sol(x) for x in tt])
            y2 = np.array([sol2(x) for x in tt])
            dpm = max(abs(Unit.pm(a) - Unit.pm(b)) for a, b in zip(y1, y2))
            dsw = max([abs(a[0] - b[0]) for a, b in zip(sol.switches, sol2.switches)] or [0.0])
            same = [x[1:3] for x in sol.switches] == [x[1:3] for x in sol2.switches]
            print(f"  {args.method} vs Radau: max|d dw| = {np.max(np.abs(y1[:, IW] - y2[:, IW])):.2e}, "
                  f"max|d Pm| = {dpm:.2e}, max|d gate| = {np.max(np.abs(y1[:, IG] - y2[:, IG])):.2e}, "
                  f"switch times within {dsw:.2e} s, same switch sequence: {same}")
        for od in args.outdirs:
            c = compare(name, unit, sol, od)
            print(f"  -- vs freqstudy {od}  ({c['n_rows']} rows, output step {c['dt'] * 1e3:.3g} ms)")
            for key in ("speed", "pm", "gate"):
                d, tk, d_early, d_late = c[key]
                print(f"     max|d {key:5}| = {d:.3e}  (at t = {tk:.3f} s);  "
                      f"over t <= 10 s {d_early:.3e}, over t > 10 s {d_late:.3e}")
            tg, xg = c["nadir_grid"]
            tp, xp = c["nadir_parab"]
            print(f"     nadir: grid {xg:.9f} at {tg:.3f} s; parabolic {xp:.9f} at {tp:.4f} s;  "
                  f"d nadir = {xp - s['nadir']:+.3e} pu, d t = {(tp - s['nadir_t']) * 1e3:+.2f} ms")
            tg, xg = c["pm_peak_grid"]
            tp, xp = c["pm_peak_parab"]
            print(f"     Pm peak: grid {xg:.9f} at {tg:.3f} s; parabolic {xp:.9f} at {tp:.4f} s;  "
                  f"d peak = {xp - s['pm_peak']:+.3e} pu, d t = {(tp - s['pm_peak_t']) * 1e3:+.2f} ms")
            print(f"     rate limit, reference exact      : {fmt_intervals(ref_intervals(sol))}")
            print(f"     rate limit, reference est. (gate): {fmt_intervals(c['rate_ref_est'])}")
            print(f"     rate limit, freqstudy est. (gate): {fmt_intervals(c['rate_sim'])}")
            if len(c["rate_sim"]) == len(c["rate_ref_est"]):
                dd = [(a[1] - b[1], a[2] - b[2]) for a, b in zip(c["rate_sim"], c["rate_ref_est"])]
                txt = ", ".join(f"enter {x * 1e3:+.2f} ms, leave {y * 1e3:+.2f} ms" for x, y in dd) or "-"
                print(f"     rate limit, freqstudy est. - reference est.: {txt}")
            else:
                print("     rate limit: DIFFERENT NUMBER OF RATE-LIMIT INTERVALS in freqstudy and reference")
            for (ts, w, p), (_, wr, pr, _) in zip(c["samples"], s["samples"]):
                print(f"     t = {ts:5.1f}: dw {w: .9e} (d {w - wr:+.2e})  Pm {p:.9e} (d {p - pr:+.2e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
