"""Independent reference for the exact treatment: the seed's 2-DOF with set-valued Coulomb
friction, event to event with scipy's ``solve_ivp`` (DOP853, terminal events).

Nothing is imported from stickslip. Newton's laws are written out by hand for the bogie (y1)
and the half carbody (y2) (DESIGN.md §1)::

    m1 y1'' = -Fel1 - F1 + Fel2 + F2,   Fel1 = k1 (y1 - x),  g1 = y1' - x'
    m2 y2'' = -Fel2 - F2,               Fel2 = k2 (y2 - y1), g2 = y2' - y1'

and the stick forces of each mode are derived by hand from them:

* both stuck: y1'' = y2'' = x''  ->  F2 = -Fel2 - m2 x'',  F1 = -Fel1 - (m1 + m2) x''
* primary stuck, secondary slipping (F2 = s2 fk2): y1'' = x''  ->  F1 = -Fel1 + Fel2 + F2 - m1 x''
* secondary stuck, primary slipping (F1 = s1 fk1): the two bodies move together,
  (m1 + m2) a = -Fel1 - F1, F2 = -Fel2 - m2 a.

Mode selection at an event (the rule of DESIGN.md §2, enumerated by hand here): for the
elements at rest, the box problem with the *static* limits -- each element either stuck with
|F| <= fs, or at +-fs with its relative acceleration (with that force) in that direction; the
candidates are enumerated, most stuck first, and the first consistent one taken (the solution
is unique: G is positive definite). Elements at a limit slip, with the kinetic force fk; with
them fixed the others are decided again, until no element leaves the rest set. (With fs > fk
several modes can be consistent at once; this rule picks the one whose forces at the static
limits are consistent.) An element whose stick force has just reached its limit slips that
way (at that instant stick and slip are both consistent when fs = fk; the force is growing
past the limit). Event functions (``direction=-1``, so a function leaving zero at a restart
cannot fire): ``s_j g_j`` for a slipping element, ``fs_j -+ F_j`` for a stuck one.

A "kind" is the element's new state: "stick" (it sticks) or "slip" (it starts to slip, also
when it reverses through rest).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.integrate import solve_ivp

SEED = dict(m1=3000.0, m2=10000.0, k1=2.5e6, k2=2.5e6, fs1=5000.0, fs2=5000.0,
            fk1=5000.0, fk2=5000.0)


class TwoDof:
    """The seed's 2-DOF with track ``x = A sin(w t)``; ``p`` overrides `SEED` entries."""

    def __init__(self, A=0.02, omega=5.0, **p):
        self.p = dict(SEED, **p)
        self.A, self.w = A, omega

    def track(self, t):
        A, w = self.A, self.w
        return A * math.sin(w * t), A * w * math.cos(w * t), -A * w * w * math.sin(w * t)

    def forces(self, t, y, mode, slip_force=None):
        """``(F1, F2, a1, a2)`` in ``mode = (s1, s2)`` (0 stick, +-1 slip); a slipping element
        carries ``s fk`` (or ``s slip_force[j]``)."""
        p = self.p
        fk1, fk2 = slip_force if slip_force is not None else (p["fk1"], p["fk2"])
        y1, y2, v1, v2 = y
        x, xd, xdd = self.track(t)
        fel1 = p["k1"] * (y1 - x)
        fel2 = p["k2"] * (y2 - y1)
        s1, s2 = mode
        m1, m2 = p["m1"], p["m2"]
        if s1 == 0 and s2 == 0:
            F2 = -fel2 - m2 * xdd
            F1 = -fel1 - (m1 + m2) * xdd
        elif s1 == 0:
            F2 = s2 * fk2
            F1 = -fel1 + fel2 + F2 - m1 * xdd
        elif s2 == 0:
            F1 = s1 * fk1
            a = (-fel1 - F1) / (m1 + m2)
            F2 = -fel2 - m2 * a
        else:
            F1, F2 = s1 * fk1, s2 * fk2
        a1 = (-fel1 - F1 + fel2 + F2) / m1
        a2 = (-fel2 - F2) / m2
        return F1, F2, a1, a2

    def rhs(self, mode):
        def f(t, y):
            F1, F2, a1, a2 = self.forces(t, y, mode)
            return [y[2], y[3], a1, a2]
        return f

    def vrel(self, t, y):
        return y[2] - self.track(t)[1], y[3] - y[2]

    def rel_acc(self, t, y, mode, slip_force=None):
        F1, F2, a1, a2 = self.forces(t, y, mode, slip_force)
        return a1 - self.track(t)[2], a2 - a1

    def select(self, t, y, keep, forced):
        """Mode after an event. ``keep``: {j: s} slipping elements that go on slipping;
        ``forced``: {j: s} elements whose stick force reached the limit ``s fs``. The others
        are at rest and decided by the box problem with the static limits (see the module
        docstring); elements at a limit slip with fk, and the rest is decided again."""
        p = self.p
        fixed = {**keep, **forced}
        lim = (p["fs1"], p["fs2"])
        while True:
            rest = [j for j in (0, 1) if j not in fixed]
            if not rest:
                break
            cands = sorted(itertools.product((0, 1, -1), repeat=len(rest)),
                           key=lambda c: -sum(1 for s in c if s == 0))
            for c in cands:
                mode = [0, 0]
                force = [p["fk1"], p["fk2"]]  # the fixed ones slip with fk ...
                for j, s in fixed.items():
                    mode[j] = s
                for j, s in zip(rest, c):
                    mode[j] = s
                    force[j] = lim[j]  # ... the candidates at the static limit
                mode = tuple(mode)
                F = self.forces(t, y, mode, force)[:2]
                ga = self.rel_acc(t, y, mode, force)
                ok = all((abs(F[j]) <= lim[j] * (1 + 1e-12)) if s == 0 else (s * ga[j] >= 0.0)
                         for j, s in zip(rest, c))
                if ok:
                    break
            else:
                raise RuntimeError(f"no consistent mode at t={t}")
            at_limit = {j: s for j, s in zip(rest, c) if s != 0}
            if not at_limit:
                break
            fixed.update(at_limit)
        mode = [0, 0]
        for j, s in fixed.items():
            mode[j] = s
        return tuple(mode)

    def events(self, mode):
        p = self.p
        evs, info = [], []
        for j in (0, 1):
            s = mode[j]
            if s != 0:
                def e(t, y, j=j, s=s):
                    return s * self.vrel(t, y)[j]
                info.append((j, 0))
                evs.append(e)
            else:
                lim = p["fs1"] if j == 0 else p["fs2"]
                for sg in (1, -1):
                    def e(t, y, j=j, sg=sg, lim=lim):
                        return lim - sg * self.forces(t, y, mode)[j]
                    info.append((j, sg))
                    evs.append(e)
        for e in evs:
            e.terminal = True
            e.direction = -1
        return evs, info


def solve(model: TwoDof, t_end=10.0, y0=(0.0, 0.0, 0.0, 0.0), dt_out=1e-3, rtol=1e-12,
          atol=1e-14, max_events=10_000):
    """Event-driven reference run. Returns ``(t_grid, Y_grid (N, 4), modes_grid (N, 2),
    events [(t, element, kind)])``; a grid point that coincides with an event gets the state
    at the event (the state is continuous there)."""
    y = np.array(y0, float)
    t = 0.0
    g = model.vrel(t, y)
    tolv = 1e-12 * max(1e-3, abs(model.A * model.w), np.max(np.abs(y[2:])))
    keep = {j: (1 if g[j] > 0 else -1) for j in (0, 1) if abs(g[j]) > tolv}
    mode = model.select(t, y, keep, {})
    y = _project(model, t, y, mode)
    grid = np.arange(0.0, t_end + 0.5 * dt_out, dt_out)
    grid[-1] = min(grid[-1], t_end)
    Y = np.full((grid.size, 4), np.nan)
    M = np.zeros((grid.size, 2), int)
    events = []
    while t < t_end:
        evs, info = model.events(mode)
        sol = solve_ivp(model.rhs(mode), (t, t_end), y, method="DOP853", rtol=rtol,
                        atol=atol, events=evs, dense_output=True)
        t_new = sol.t[-1]
        sel = (grid >= t) & (grid <= t_new)
        if sel.any():
            Y[sel] = sol.sol(grid[sel]).T
            M[sel] = mode
        if sol.status != 1:
            break
        t = t_new
        y = sol.y[:, -1].copy()
        # every event function at (or within rounding of) zero fires together
        keep, forced, rest_ = {}, {}, []
        F = model.forces(t, y, mode)[:2]
        g = model.vrel(t, y)
        for (j, sg) in info:
            if sg == 0:
                if mode[j] * g[j] > 1e3 * tolv:
                    keep[j] = mode[j]
                else:
                    rest_.append(j)
            else:
                lim = model.p["fs1"] if j == 0 else model.p["fs2"]
                if lim - sg * F[j] <= 1e-9 * lim:
                    forced[j] = sg
        new = model.select(t, y, keep, forced)
        for j in (0, 1):
            if new[j] != mode[j]:
                events.append((t, j, "stick" if new[j] == 0 else "slip"))
        mode = new
        y = _project(model, t, y, mode)
        if len(events) > max_events:
            raise RuntimeError("too many events")
    return grid, Y, M, events


def _project(model, t, y, mode):
    """Stuck elements: set the velocities exactly on the constraint (primary: y1' = x',
    secondary: y2' = y1')."""
    y = y.copy()
    if mode[0] == 0:
        y[2] = model.track(t)[1]
    if mode[1] == 0:
        y[3] = y[2]
    return y
