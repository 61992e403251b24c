"""Damper identification: fit a friction law to measured force-displacement loops.

``fit_law(law, t, x, F)`` finds the parameters of a `friction_laws` law (Coulomb, Stribeck,
Dahl, LuGre) whose ``response(t, x)`` best matches the measured force ``F`` in the least-squares
sense (``scipy.optimize.least_squares``, trust region reflective), and reports

* the parameters with their standard errors, from the Jacobian at the optimum
  (``cov = s^2 (J^T J)^-1``, ``s^2`` = residual sum of squares / (samples - parameters)):
  the usual asymptotic uncertainty of nonlinear least squares, valid when the law is right
  and the noise independent;
* the residuals, their rms (N) and R^2.

Positive parameters are fitted in their logarithm (they span decades: a bristle stiffness of
1e5 N/m beside a Stribeck velocity of 1e-3 m/s) and their uncertainties mapped back.
For Coulomb and Stribeck, samples where the damper sticks (``|v| <= stick_velocity``) carry
no information on the slip law (the force is then anything within the static limit) and are
left out of the fit.

Loops come from CSV (`read_loops`) with columns ``t`` (s), ``x`` (m, relative displacement
``z_P - z_Q`` of the element) and ``F`` (N, its friction force, positive with the relative
velocity in slip), or from a simulation (`loops_from_result`).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ModelError
from .friction_laws import LAWS, Coulomb, Dahl, LuGre, Stribeck, forces, motion

#: the parameters fitted by default (the others fixed at their defaults or given values)
FREE = {
    "coulomb": ("f_kinetic",),
    "stribeck": ("f_coulomb", "f_static", "v_stribeck", "viscous"),
    "dahl": ("sigma0", "f_coulomb"),
    "lugre": ("sigma0", "sigma1", "sigma2", "f_coulomb", "f_static", "v_stribeck"),
}
#: parameters that may be 0 (fitted as they are, bounded below by 0); the others in log
NONNEGATIVE = {"viscous", "sigma1", "sigma2"}


@dataclass(frozen=True, slots=True)
class Fit:
    """A fitted law and how well it fits.

    Attributes
    ----------
    law : Coulomb, Stribeck, Dahl or LuGre
        The law with the fitted parameters.
    names : tuple of str
        The fitted parameters.
    values, stderr : ndarray
        Their values and standard errors (units: ``law.PARAMETERS``).
    residuals : ndarray
        Measured minus fitted force at every sample (N); NaN where left out (stuck samples).
    rms : float
        Root mean square of the residuals used (N).
    r2 : float
        Coefficient of determination over the samples used.
    n_used : int
        Samples used.
    """

    law: object
    names: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    residuals: np.ndarray
    rms: float
    r2: float
    n_used: int

    def to_dict(self) -> dict:
        units = type(self.law).PARAMETERS
        return {
            "law": type(self.law).__name__.lower(),
            "parameters": {n: {"value": float(v), "stderr": float(s), "units": units[n]}
                           for n, v, s in zip(self.names, self.values, self.stderr)},
            "fixed": {k: v for k, v in self.law.to_dict().items()
                      if k not in self.names and k != "law"},
            "rms_N": self.rms, "r2": self.r2, "n_used": self.n_used,
        }

    def score(self, t, x, F) -> dict:
        """The fit on other loops (held out): rms error (N) and R^2 of the fitted law's
        response against ``F``."""
        t, x = motion(t, x)
        return scores(forces(F, t.size), self.law.response(t, x))

    def plot(self, t, x, F):
        """Measured against fitted loops: force over displacement and over velocity, and the
        residual over time. Returns ``(fig, axes)``."""
        import matplotlib.pyplot as plt

        t, x = motion(t, x)
        F = forces(F, t.size)
        Ff = self.law.response(t, x)
        v = np.gradient(x, t)
        fig, ax = plt.subplots(1, 3, figsize=(13, 4), constrained_layout=True)
        for a, (xs, lab) in zip(ax[:2], ((x * 1e3, "relative displacement x (mm)"),
                                          (v * 1e3, "relative velocity v (mm/s)"))):
            a.plot(xs, F, ".", ms=2, color="0.6", label="measured")
            a.plot(xs, Ff, "-", lw=1, color="C3", label=f"fitted {type(self.law).__name__}")
            a.set_xlabel(lab)
            a.set_ylabel("friction force F (N)")
            a.grid(alpha=0.3)
        ax[0].legend(loc="best")
        ax[2].plot(t, self.residuals, lw=0.6, color="C0")
        ax[2].set_xlabel("t (s)")
        ax[2].set_ylabel("residual F - F_fit (N)")
        ax[2].set_title(f"rms {self.rms:.3g} N, R² {self.r2:.5f}")
        ax[2].grid(alpha=0.3)
        return fig, ax


def scores(F, G) -> dict:
    """How well forces ``G`` match ``F`` (N): rms error (N) and R^2."""
    r = F - G
    return {"rms_N": float(np.sqrt(np.mean(r ** 2))),
            "r2": float(1.0 - np.sum(r ** 2) / max(np.sum((F - F.mean()) ** 2), 1e-300))}


def fit_law(law, t, x, F, *, free=None, fixed=None, initial=None,
            stick_velocity=None) -> Fit:
    """Fit the friction law ``law`` to the loops ``(t, x, F)`` (module docstring).

    Parameters
    ----------
    law : {"coulomb", "stribeck", "dahl", "lugre"}
        The law to fit.
    t, x, F : array_like (N,)
        Sample times (s, increasing), relative displacement (m), friction force (N).
    free : sequence of str, optional
        The parameters to fit (default `FREE`); the others are fixed.
    fixed : mapping, optional
        Values of parameters not fitted (e.g. ``{"delta": 2.0}``).
    initial : mapping, optional
        Starting values of fitted parameters (default: guessed from the loops).
    stick_velocity : float, optional
        Coulomb and Stribeck: samples with ``|v|`` at or below it (m/s) are left out
        (default: 1e-3 of the largest ``|v|``).
    """
    from scipy.optimize import least_squares

    if law not in LAWS:
        raise ModelError(f"`law` ({law!r}) must be one of {sorted(LAWS)}.")
    t, x = motion(t, x)
    F = forces(F, t.size)
    cls = LAWS[law]
    names = tuple(FREE[law] if free is None else free)
    known = set(cls.PARAMETERS)
    for n in names + tuple(fixed or {}) + tuple(initial or {}):
        if n not in known:
            raise ModelError(f"`{n}` is not a parameter of {cls.__name__} "
                             f"({', '.join(cls.PARAMETERS)}).")
    v = np.gradient(x, t)  # (for the stuck samples and the starting values)
    if law in ("coulomb", "stribeck"):
        vmin = 1e-3 * np.abs(v).max() if stick_velocity is None else float(stick_velocity)
        use = np.abs(v) > vmin
    else:
        use = np.ones(t.size, bool)
    if use.sum() <= len(names):
        raise ModelError(f"the loops have {int(use.sum())} usable samples for {len(names)} "
                         "parameters: give longer loops (with motion, not only rest).")
    guess = {**_guess(law, v[use], F[use], t, x, F), **dict(initial or {})}
    base = {**_defaults(law, guess), **dict(fixed or {})}
    # internal coordinates: the log of a positive parameter, a nonnegative one as it is, and
    # f_static as the log of its excess over f_coulomb (so that every trial is a valid law)
    kinds = ["excess" if n == "f_static" else "plain" if n in NONNEGATIVE else "log"
             for n in names]

    def params(q) -> dict:
        p = dict(base)
        for n, qi, k in zip(names, q, kinds):
            if k != "excess":
                p[n] = math.exp(qi) if k == "log" else qi
        for n, qi, k in zip(names, q, kinds):
            if k == "excess":
                p[n] = p["f_coulomb"] + math.exp(qi)
        return p

    fc0 = guess.get("f_coulomb", 0.0)
    q0 = np.array([math.log(max(guess[n] - fc0, 1e-3 * fc0, 1e-300)) if k == "excess" else
                   math.log(guess[n]) if k == "log" else guess[n]
                   for n, k in zip(names, kinds)])
    # (logs within e^+-30 of their start: a trial step to e^800 would overflow)
    lower = np.array([0.0 if k == "plain" else q0i - 30.0 for k, q0i in zip(kinds, q0)])
    upper = np.array([np.inf if k == "plain" else q0i + 30.0 for k, q0i in zip(kinds, q0)])

    def residual(q):  # (every trial is a valid law: the coordinates see to it)
        return (F - cls(**params(q)).response(t, x))[use]

    sol = least_squares(residual, np.maximum(q0, lower), bounds=(lower, upper),
                        x_scale="jac", method="trf", ftol=1e-12, xtol=1e-12,
                        gtol=1e-12)
    q = sol.x
    values = np.array([params(q)[n] for n in names])
    r = sol.fun
    s2 = float(r @ r) / max(r.size - q.size, 1)
    J = sol.jac
    try:
        cov_q = np.linalg.inv(J.T @ J) * s2
        # the delta method: cov = T cov_q T^T, T = d values / d q (central differences)
        T = np.empty((q.size, q.size))
        for i in range(q.size):
            d = 1e-6 * max(abs(q[i]), 1.0)
            hi, lo = q.copy(), q.copy()
            hi[i] += d
            lo[i] -= d
            T[:, i] = (np.array([params(hi)[n] for n in names]) -
                       np.array([params(lo)[n] for n in names])) / (2 * d)
        se = np.sqrt(np.clip(np.diag(T @ cov_q @ T.T), 0.0, None))
    except np.linalg.LinAlgError:
        se = np.full(q.size, np.inf)  # not identifiable from these loops
    try:
        fitted = cls(**params(q))
    except ModelError as exc:
        raise ModelError(f"the best {cls.__name__} fit is not a valid law ({exc}); the loops "
                         "may not show what it models.") from None
    res = np.full(t.size, np.nan)
    res[use] = r
    sc = scores(F[use], F[use] - r)
    return Fit(fitted, names, values, se, res, sc["rms_N"], sc["r2"], int(use.sum()))


def _guess(law, vu, Fu, t, x, F) -> dict:
    """Starting values from the loops: forces from the slip samples' quantiles, a Stribeck
    velocity at a tenth of the largest speed, a stiffness from the force's rise after
    reversals."""
    aF = np.abs(Fu)
    fast = np.abs(vu) >= 0.5 * np.abs(vu).max()  # well into slip: the Coulomb level
    fc = float(np.median(aF[fast])) or 1.0
    fs = float(np.quantile(aF, 0.99))
    vs = 0.1 * float(np.abs(vu).max()) or 1e-3
    g = {"f_kinetic": fc, "f_coulomb": fc, "f_static": max(fs, 1.01 * fc), "v_stribeck": vs,
         "viscous": 0.0, "sigma2": 0.0, "delta": 2.0, "alpha": 1.0}
    dx = np.diff(x)
    dF = np.diff(F)
    rev = np.flatnonzero(np.sign(dx[1:]) != np.sign(dx[:-1])) + 1
    slopes = [abs(dF[k] / dx[k]) for k in rev if k < dx.size and dx[k] != 0]
    s0 = float(np.median(slopes)) if slopes else fc / max(np.ptp(x) * 1e-3, 1e-12)
    g["sigma0"] = s0 if s0 > 0 else 1.0
    g["sigma1"] = 0.01 * g["sigma0"] * float(np.median(np.diff(t)))
    return g


def _defaults(law, guess) -> dict:
    cls = LAWS[law]
    base = {n: guess[n] for n in cls.PARAMETERS if n in guess}
    if law == "coulomb":
        base.pop("f_static", None)
    return base


def read_loops(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, x, F)`` from a CSV file with a header naming the columns ``t`` (s), ``x`` (m) and
    ``F`` (N) (also accepted: ``t_s``, ``x_m``, ``F_N``); other columns are ignored."""
    p = Path(path)
    try:
        with open(p, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except OSError as exc:
        raise ModelError(f"cannot read the loops file {str(p)!r}: {exc.strerror}.") from None
    if len(rows) < 4:
        raise ModelError(f"{str(p)!r} must have a header row (t, x, F) and at least 3 samples.")
    head = [h.strip() for h in rows[0]]
    cols = []
    for want in (("t", "t_s"), ("x", "x_m"), ("F", "F_N")):
        hit = [i for i, h in enumerate(head) if h in want]
        if not hit:
            raise ModelError(f"{str(p)!r} has no column {want[0]!r} (header: {head}); name the "
                             "columns t (s), x (m) and F (N).")
        cols.append(hit[0])
    try:
        data = np.array([[float(r[i]) for i in cols] for r in rows[1:] if r], dtype=float)
    except (ValueError, IndexError):
        raise ModelError(f"{str(p)!r}: every row must hold numbers in the t, x and F columns."
                         ) from None
    return data[:, 0], data[:, 1], data[:, 2]


def write_loops(path, t, x, F) -> None:
    """Write loops as `read_loops` reads them (atomically)."""
    from .io import atomic_write

    t, x = motion(t, x)
    F = forces(F, t.size)
    with atomic_write(path) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "x", "F"])
        for row in zip(t, x, F):
            w.writerow([repr(float(a)) for a in row])


def loops_from_result(res, element) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(t, x, F)`` of a friction element in a simulation `Result`: its relative displacement
    ``W^T q + beta u`` and friction force over the rows (event rows, which repeat an instant,
    dropped)."""
    from .ride import damper

    d = damper(res, element)
    t = res.t
    keep = np.concatenate([np.diff(t) > 0, [True]])
    return t[keep], d.deflection[keep], d.force[keep]


def fit_file(loops, law, out, *, free=None, fixed=None) -> Fit:
    """Fit ``law`` to the loops in the CSV ``loops`` and write into the directory ``out``:
    ``fit.json`` (parameters with standard errors and units, fixed values, rms, R^2),
    ``fit.png`` (measured against fitted loops, residuals) and ``fit.csv`` (per sample:
    ``t`` s, ``x`` m, ``F`` N measured, ``F_fit`` N, ``residual`` N, empty where left out)."""
    from .io import atomic_write, output_dir, write_json
    from .plotting import save_png

    t, x, F = read_loops(loops)
    fit = fit_law(law, t, x, F, free=free, fixed=fixed)
    outdir = output_dir(out)
    write_json(outdir / "fit.json", {**fit.to_dict(), "loops": str(loops),
                                     "n_samples": int(t.size)})
    Ff = fit.law.response(t, x)
    with atomic_write(outdir / "fit.csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["t", "x", "F", "F_fit", "residual"])
        for row in zip(t, x, F, Ff, fit.residuals):
            w.writerow([repr(float(a)) for a in row[:4]] +
                       ["" if np.isnan(row[4]) else repr(float(row[4]))])
    fig, _ = fit.plot(t, x, F)
    save_png(fig, outdir / "fit.png")
    return fit


__all__ = ["Coulomb", "Dahl", "Fit", "LuGre", "Stribeck", "fit_file", "fit_law", "loops_from_result",
           "read_loops", "write_loops"]
