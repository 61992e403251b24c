"""Independent reference for the exact treatment on any structure: scipy's ``solve_ivp``
(DOP853, terminal events) between events, and the friction modes at each event decided by
brute-force enumeration.

Nothing is imported from stickslip: the structure comes in as its assembled matrices (``M``,
``D``, ``K``, ``Bk``, ``Bc``, the friction geometry ``W`` (n, m), ``Beta`` (m, r) and limits) --
which `System` computes and its own tests check -- and the track as plain callables. Here::

    M q'' + D q' + K q = -Bk u - Bc u' - W F,     vrel = W^T q' + Beta u'

and in a mode (each element stuck 0 or slipping +-1) the slipping elements carry ``s fk`` and
the stuck ones the forces that keep their relative acceleration ``a = c - G F`` at zero
(``c`` the friction-free relative accelerations, ``G = W^T M^-1 W``).

Mode selection at an event, written out by enumeration (not the library's block-pivoting box
solver): elements that keep slipping keep their force; an element whose stick force reached a
limit slips that way; the others ("at rest") take the solution of the box problem with the
static limits found by trying every assignment {stuck, +fs, -fs} (the consistent one:
stuck |F| <= fs with a = 0, at +-fs with the acceleration pointing out or zero). If some sit at
a limit with the acceleration pointing out, the one accelerating fastest slips with its kinetic
force and the rest is decided again. Event functions (``direction=-1``): ``s_j vrel_j`` for a
slipping element, ``fs_j -+ F_j`` for a stuck one; a function at zero when a mode starts is
deflated (``g(t) / (t - t0)``), so the restart's own root is not found again.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.integrate import solve_ivp


class Reference:
    """The structure ``(M, D, K, Bk, Bc, W, Beta, fs, fk)`` under a track given by
    ``track(t) -> (u, du, ddu)`` (arrays of the r channels)."""

    def __init__(self, M, D, K, Bk, Bc, W, Beta, fs, fk, track):
        self.M, self.D, self.K = (np.asarray(a, float) for a in (M, D, K))
        self.Bk, self.Bc = np.asarray(Bk, float), np.asarray(Bc, float)
        self.W, self.Beta = np.asarray(W, float), np.asarray(Beta, float)
        self.fs, self.fk = np.asarray(fs, float), np.asarray(fk, float)
        self.track = track
        self.n, self.m = self.W.shape
        self.Minv = np.linalg.inv(self.M)
        self.G = self.W.T @ self.Minv @ self.W
        self._maps = {}

    @classmethod
    def of(cls, system, track):
        f = system.friction
        return cls(system.M, system.D, system.K, system.Bk, system.Bc, f.W, f.Beta,
                   system.fs_max, system.f_kinetic, track)

    # -- the dynamics of a mode ---------------------------------------------------------------
    def free(self, t, y):
        """Friction-free accelerations and relative accelerations ``c``, relative velocities."""
        n = self.n
        q, v = y[:n], y[n:]
        u, du, ddu = self.track(t)
        a0 = self.Minv @ (-self.D @ v - self.K @ q - self.Bk @ u - self.Bc @ du)
        return a0, self.W.T @ a0 + self.Beta @ ddu, self.W.T @ v + self.Beta @ du

    def forces(self, t, y, mode):
        a0, c, vrel = self.free(t, y)
        F = np.where(np.asarray(mode) != 0, np.asarray(mode) * self.fk, 0.0)
        S = [j for j in range(self.m) if mode[j] == 0]
        if S:
            N = [j for j in range(self.m) if mode[j] != 0]
            rhs = c[S] - self.G[np.ix_(S, N)] @ F[N]
            F[S] = np.linalg.solve(self.G[np.ix_(S, S)], rhs)
        return F, a0, c, vrel

    def _affine(self, what, mode, fn):
        """``fn(y, [u; du; ddu])`` -- exact and affine in a mode -- as the map it is,
        ``A y + B [u; du; ddu] + b``, built column by column from ``fn`` itself and stored as
        ``([A B], b)``, so that the integrator's many calls cost one product."""
        key = (what, tuple(mode))
        if key not in self._maps:
            n2, r = 2 * self.n, self.Beta.shape[1]
            base = self.track

            def at(y, w):
                self.track = lambda t: (w[:r], w[r:2 * r], w[2 * r:])
                try:
                    return fn(y)
                finally:
                    self.track = base

            y0, w0 = np.zeros(n2), np.zeros(3 * r)
            b = at(y0, w0)
            A = np.column_stack([at(e, w0) - b for e in np.eye(n2)])
            B = np.column_stack([at(y0, e) - b for e in np.eye(3 * r)]) if r else \
                np.zeros((len(b), 0))
            self._maps[key] = (np.hstack([A, B]), b)
        return self._maps[key]

    def _apply(self, what, mode, fn, t, y):
        AB, b = self._affine(what, mode, fn)
        u, du, ddu = self.track(t)
        return AB @ np.concatenate((y, u, du, ddu)) + b

    def rhs(self, t, y, mode):
        """``y'`` in ``mode``."""
        def f(yy):
            F, a0, _, _ = self.forces(0.0, yy, mode)
            return np.concatenate([yy[self.n:], a0 - self.Minv @ (self.W @ F)])
        return self._apply("rhs", mode, f, t, y)

    def events(self, t, y, mode):
        """The event functions of ``mode`` (`event_values` without the scales)."""
        return self._apply("events", mode, lambda yy: self.event_values(0.0, yy, mode)[0],
                            t, y)

    def event_values(self, t, y, mode):
        """The event functions of ``mode`` at (t, y) and the scale of each (the velocities'
        size for a slipping element, its limit for a stuck one)."""
        F, _, _, vrel = self.forces(t, y, mode)
        vscale = np.abs(self.W.T) @ np.abs(y[self.n:]) + np.abs(vrel) + 1e-300
        g, sc = [], []
        for j in range(self.m):
            if mode[j] != 0:
                g.append(mode[j] * vrel[j])
                sc.append(vscale[j])
            else:
                g.extend([self.fs[j] - F[j], self.fs[j] + F[j]])
                sc.extend([self.fs[j], self.fs[j]])
        return np.array(g), np.array(sc)

    # -- mode selection ---------------------------------------------------------------------
    def _box(self, rest, c, Ffix, tol):
        """The box problem over ``rest`` (static limits) by enumeration: each element stuck
        (|F| <= fs, a = 0) or at +-fs with its acceleration pointing out (or zero)."""
        best = None
        for assign in itertools.product((0, 1, -1), repeat=len(rest)):
            F = Ffix.copy()
            S = [j for j, s in zip(rest, assign) if s == 0]
            for j, s in zip(rest, assign):
                if s:
                    F[j] = s * self.fs[j]
            if S:
                O = [j for j in range(self.m) if j not in S]
                F[S] = np.linalg.solve(self.G[np.ix_(S, S)], c[S] - self.G[np.ix_(S, O)] @ F[O])
            a = c - self.G @ F
            ok = all(abs(F[j]) <= self.fs[j] * (1 + 1e-9) for j in S) and all(
                s * a[j] >= -tol for j, s in zip(rest, assign) if s)
            if ok and (best is None or sum(s == 0 for s in assign) > best[0]):
                best = (sum(s == 0 for s in assign), F, a)
        if best is None:
            raise RuntimeError("box problem without a consistent solution")
        return best[1], best[2]

    def select(self, t, y, mode_old, fired):
        """The modes after an event (``fired``: {element: "zero" | "up" | "down"}; ``mode_old``
        None at the start)."""
        _, c, vrel = self.free(t, y)
        scale = np.abs(self.W.T) @ np.abs(y[self.n:]) + np.abs(vrel) + 1e-300
        new = [0] * self.m
        rest = []
        for j in range(self.m):
            if mode_old is None:
                if abs(vrel[j]) > 1e-9 * scale[j]:
                    new[j] = 1 if vrel[j] > 0 else -1
                else:
                    rest.append(j)
            elif fired.get(j) == "up":
                new[j] = 1
            elif fired.get(j) == "down":
                new[j] = -1
            elif mode_old[j] != 0 and j not in fired:
                new[j] = mode_old[j]
            else:
                rest.append(j)
        tol = 1e-9 * (np.abs(c).max() + np.abs(self.G).max() * self.fs.max())
        while rest:
            Ffix = np.array([new[j] * self.fk[j] if j not in rest else 0.0
                             for j in range(self.m)])
            F, a = self._box(rest, c, Ffix, tol)
            out = [(s_ * a[j], j) for j in rest
                   for s_ in (1 if F[j] > 0 else -1,)
                   if abs(F[j]) >= self.fs[j] * (1 - 1e-12) and s_ * a[j] > tol]
            if not out:
                break
            _, j = max(out)
            new[j] = 1 if F[j] > 0 else -1
            rest.remove(j)
        return tuple(new)

    # -- event to event -----------------------------------------------------------------------
    def solve(self, y0, t_end, grid, rtol=1e-12, atol=1e-14, max_step=np.inf, max_events=5000,
              max_idle=200):
        """States on ``grid`` (times in [0, t_end]) and the events ``[(t, element, kind)]``.

        Raises ``RuntimeError`` after ``max_idle`` restarts in a row that changed no mode: an
        element whose velocity only touches zero again and again (a stick force at its limit
        to rounding, where this enumeration cannot decide and restarts without end)."""
        t, y = 0.0, np.asarray(y0, float).copy()
        mode = self.select(t, y, None, {})
        events = [(t, j, "stick" if mode[j] == 0 else "slip") for j in range(self.m)
                  if mode[j] == 0]
        out = np.full((len(grid), 2 * self.n), np.nan)
        grid = np.asarray(grid, float)
        idle = 0
        while t < t_end:
            g0, sc0 = self.event_values(t, y, mode)
            zero = np.abs(g0) <= 1e-10 * sc0
            t0 = t

            memo = {}

            def values(tt, yy, mode=mode, memo=memo):
                # scipy calls each event function separately at the same (t, y): one solve
                key = (tt, yy.tobytes())
                if key not in memo:
                    memo.clear()
                    memo[key] = self.events(tt, yy, mode)
                return memo[key]

            def make(e, t0=t0, defl=zero):
                def ev(tt, yy):
                    v = values(tt, yy)[e]
                    if defl[e]:
                        return 1e-300 if tt <= t0 else v / (tt - t0)
                    return v
                ev.terminal = True
                ev.direction = -1
                return ev

            evs = [make(e) for e in range(len(g0))]
            sol = solve_ivp(lambda tt, yy: self.rhs(tt, yy, mode), (t, t_end), y,
                            method="DOP853", rtol=rtol, atol=atol, events=evs,
                            dense_output=True, max_step=max_step)
            t1 = sol.t[-1]
            sel = (grid >= t) & (grid <= t1)
            if sel.any():
                out[sel] = sol.sol(grid[sel]).T
            if sol.status != 1:
                break
            # the elements firing at t1 (every function within rounding of zero there)
            y = sol.y[:, -1]
            g1, sc1 = self.event_values(t1, y, mode)
            hit = [e for e in range(len(g1)) if sol.t_events[e].size or (
                not zero[e] and abs(g1[e]) <= 1e-10 * sc1[e])]
            fired, e = {}, 0
            for j in range(self.m):
                if mode[j] != 0:
                    if e in hit:
                        fired[j] = "zero"
                    e += 1
                else:
                    if e in hit:
                        fired[j] = "up"
                    elif e + 1 in hit:
                        fired[j] = "down"
                    e += 2
            new = self.select(t1, y, mode, fired)
            idle = idle + 1 if tuple(new) == tuple(mode) else 0
            if idle > max_idle:
                raise RuntimeError(f"reference: {idle} restarts without a mode change by "
                                   f"t = {t1:.9g} s (an element at its limit to rounding)")
            for j in range(self.m):
                if new[j] != mode[j]:
                    events.append((t1, j, "stick" if new[j] == 0 else "slip"))
            # onto the stick constraints of the new mode (rounding-level change)
            S = [j for j in range(self.m) if new[j] == 0]
            if S:
                _, _, vrel = self.free(t1, y)
                WS = self.W[:, S]
                lam = np.linalg.solve(self.G[np.ix_(S, S)], vrel[S])
                y = y.copy()
                y[self.n:] -= self.Minv @ WS @ lam
            mode, t = new, t1
            if len(events) > max_events:
                raise RuntimeError("too many events")
        return out, events
