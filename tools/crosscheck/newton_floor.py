#!/usr/bin/env python3
"""Diagnostic for the 1 ms tail differences (README, "Findings").

Integrates the tail t = 10..40 s of one Fig. 13 case (no limiter is active there) with the
implicit trapezoidal rule as docs/solver.md describes it - linear-extrapolation predictor,
chord Newton, step accepted once the residual max-norm is below TOL - starting from the
reference state at 10 s, and prints the max difference to the reference trajectory.
With TOL = 1e-10 (freqstudy's convergence test) the 1 ms step gives tail errors of order
1e-7, far above the trapezoid's O(h^2) truncation error, which TOL = 1e-14 shows.

Usage: python newton_floor.py CASE STEP_S TOL      e.g.  rt060_tr12 0.001 1e-10
"""
import sys, numpy as np
import os
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hygov_reference as H
name, h, tol, t0 = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), 10.0
r, tr = {c[0]: c[1:] for c in H.CASES}[name]
unit, sol = H.simulate(r, tr)
f = lambda y: unit.rhs(0, y, H.FREE, H.PL1)
def jac(y, eps=1e-7):
    J = np.zeros((5,5)); f0 = f(y)
    for j in range(5):
        yy = y.copy(); yy[j] += eps; J[:, j] = (f(yy)-f0)/eps
    return J
y = sol(t0); yprev = sol(t0-h); t = t0
J = None; worst = np.zeros(3); worst_t = np.zeros(3)
iters = 0; nsteps = 0
while t < 40 - 1e-9:
    fn = f(y)
    z = 2*y - yprev                      # linear-extrapolation predictor
    if J is None:
        J = np.eye(5) - h/2*jac(y); Jinv = np.linalg.inv(J)
    F = z - y - h/2*(f(z)+fn)
    while np.max(np.abs(F)) > tol:
        z = z - Jinv @ F; iters += 1
        Fn = z - y - h/2*(f(z)+fn)
        if np.max(np.abs(Fn)) > 0.1*np.max(np.abs(F)):
            J = np.eye(5) - h/2*jac(z); Jinv = np.linalg.inv(J)
        F = Fn
    yprev, y, t = y, z, t + h; nsteps += 1
    if nsteps % max(1, int(round(0.01/h))) == 0:
        yr = sol(min(t, 40.0))
        d = np.abs([y[0]-yr[0], H.Unit.pm(y)-H.Unit.pm(yr), y[3]-yr[3]])
        for i in range(3):
            if d[i] > worst[i]: worst[i], worst_t[i] = d[i], t
print(f"{name} h={h} tol={tol:g}: t in [10,40], max|d speed| {worst[0]:.2e} (t={worst_t[0]:.2f}), "
      f"max|d pm| {worst[1]:.2e} (t={worst_t[1]:.2f}), max|d gate| {worst[2]:.2e} (t={worst_t[2]:.2f}); "
      f"{iters} Newton iterations in {nsteps} steps")
