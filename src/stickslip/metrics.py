"""Metrics of a `Result`, each defined once (used by `Result`, the sweep, the study, the plots).

* `stick_metrics` -- per friction element: stick fraction, stick spans, zero-velocity time and
  creep (the seed's §3.4 "physical representation" criterion).
* `max_abs` -- largest ``|q|`` per DOF and ``|Ff|`` per friction element.
* `trajectory_error` -- errors of one run against a reference run.
* `slip_stick_step_ratio` -- the seed's Fig. 4 stiffness indicator.
* `median_solve_time` -- the timing rule of the study and the sweeps: the median of repeated
  compiled solves.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np


def max_abs(res) -> tuple[np.ndarray, np.ndarray]:
    """``(max |q| per DOF (n,), max |Ff| per friction element (m,))`` over the recorded rows."""
    res._require_record("max_abs()")
    if not res.t.size:
        return np.zeros(res.system.n_dof), np.zeros(res.system.n_friction)
    return np.max(np.abs(res.q), axis=0), np.max(np.abs(res.Ff), axis=0)


def stick_metrics(res, v_zero: float = 1e-6) -> dict[str, np.ndarray]:
    """Per friction element: ``stick_fraction``, ``n_stick_spans``, ``zero_velocity_fraction``
    (time with ``|vrel| < v_zero``, m/s) and ``creep`` (max ``|vrel|`` while stuck, m/s)."""
    m = res.system.n_friction
    dt = np.diff(res.t)
    span = res.t[-1] - res.t[0]
    zero = np.abs(res.vrel) < v_zero
    both = zero[:-1] & zero[1:]
    zf = (dt[:, None] * both).sum(axis=0) / span if span > 0 else np.zeros(m)
    creep = np.zeros(m)
    for j in range(m):
        stuck = res.mode[:, j] == 0
        creep[j] = float(np.max(np.abs(res.vrel[stuck, j]))) if stuck.any() else math.nan
    return {
        "stick_fraction": res.stick_fraction(),
        "n_stick_spans": np.array([len(res.stick_intervals(j)) for j in range(m)]),
        "zero_velocity_fraction": zf,
        "creep": creep,
    }


def trajectory_error(res, ref) -> dict[str, np.ndarray]:
    """Errors of ``res`` against ``ref`` on ``ref``'s rows (``res`` linearly interpolated).

    ``y_rel`` (n,): ``max |y - y_ref| / max |y_ref|`` per DOF; ``vrel_abs`` (m,): max
    ``|vrel - vrel_ref|`` in m/s; ``stick_fraction_pp`` (m,): difference of stick fractions in
    percentage points; ``max_Ff_rel`` (m,): relative difference of max ``|Ff|``.
    """
    t = ref.t
    n, m = res.system.n_dof, res.system.n_friction
    dy = np.array([np.max(np.abs(np.interp(t, res.t, res.q[:, i]) - ref.q[:, i]))
                   for i in range(n)])
    ymax = np.max(np.abs(ref.q), axis=0)
    dv = np.array([np.max(np.abs(np.interp(t, res.t, res.vrel[:, j]) - ref.vrel[:, j]))
                   for j in range(m)])
    fr, fref = max_abs(res)[1], max_abs(ref)[1]
    return {
        "y_rel": dy / np.where(ymax > 0, ymax, 1.0),
        "vrel_abs": dv,
        "stick_fraction_pp": (res.stick_fraction() - ref.stick_fraction()) * 100.0,
        "max_Ff_rel": (fr - fref) / np.where(fref > 0, fref, 1.0),
    }


def slip_stick_step_ratio(res, t_window=None) -> float:
    """Largest accepted step while every element slips over the smallest while any element
    is (apparently) stuck -- the seed's Fig. 4 stiffness indicator (~100 tanh, ~10 switch).
    NaN where either set is empty (e.g. Exact, whose rows are not steps)."""
    h = res.h
    w = np.ones(res.t.size, bool) if t_window is None else \
        (res.t >= t_window[0]) & (res.t <= t_window[1])
    ok = w & np.isfinite(h)
    slip = ok & np.all(res.mode != 0, axis=1)
    stick = ok & np.any(res.mode == 0, axis=1)
    if not slip.any() or not stick.any():
        return math.nan
    return float(h[slip].max() / h[stick].min())


def median_solve_time(solve: Callable[[], float], repeat: int = 1, min_time_s: float = 0.0,
                      max_runs: int = 20) -> tuple[float, int]:
    """Median of repeated timed solves: ``repeat`` runs, then more (up to ``max_runs``) while
    they add up to less than ``min_time_s``. ``solve()`` runs once and returns its wall time
    (``Stats.wall_time_s``). Returns ``(median, runs)``."""
    walls: list[float] = []
    while len(walls) < repeat or (sum(walls) < min_time_s and len(walls) < max_runs):
        walls.append(float(solve()))
    return float(np.median(walls)), len(walls)
