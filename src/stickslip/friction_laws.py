"""Friction laws of a dry-friction damper, and the force each gives under a prescribed motion.

A damper on a test rig is driven through a relative displacement ``x(t)`` (m) and its force
``F(t)`` (N) is measured. Each law here is a small immutable object with

* ``slip_force(v)``: its steady force at a constant relative velocity ``v`` (m/s) -- the law's
  curve (for Dahl and LuGre the steady state of their internal state);
* ``response(t, x)``: the force along the prescribed motion ``x`` sampled at times ``t``;
* ``PARAMETERS``: the names of its parameters with their units.

Sign convention (the library's, ``docs/design.md``): ``F`` is the friction force ``Ff`` of the
element, of the sign of the relative velocity while slipping (``Ff vrel >= 0`` is dissipation).

Laws with an internal state (Dahl, LuGre) start with it at zero and advance it exactly between
samples for the motion interpolated linearly between them (a constant velocity over each
interval: the LuGre state then obeys a linear equation, and the Dahl force a separable one).
Velocities at the samples are ``numpy.gradient(x, t)`` for every law.

The laws (``docs/friction.md`` for sources and meaning):

* `Coulomb`: ``F = f_kinetic sign(v)`` (static limit ``f_static`` while stuck).
* `Stribeck`: ``F = sign(v) (Fc + (Fs - Fc) exp(-|v / vs|^delta)) + sigma2 v``.
* `Dahl` (1968): ``dF/dx = sigma0 (1 - F sign(v) / Fc)^alpha`` -- rate independent.
* `LuGre` (Canudas de Wit et al. 1995): bristle deflection ``z``,
  ``z' = v - sigma0 |v| z / g(v)``, ``g(v) = Fc + (Fs - Fc) exp(-|v / vs|^delta)``,
  ``F = sigma0 z + sigma1 z' + sigma2 v``; its steady state is the Stribeck curve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .errors import ModelError, check_finite, check_positive


def motion(t, x) -> tuple[np.ndarray, np.ndarray]:
    """Checked float arrays of a prescribed motion: times strictly increasing, finite values."""
    try:
        t = np.asarray(t, dtype=float).ravel()
        x = np.asarray(x, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ModelError("`t` and `x` must be arrays of numbers (s and m).") from None
    if t.size != x.size or t.size < 3:
        raise ModelError(f"`t` ({t.size} values) and `x` ({x.size} values) must have the same "
                         "length, at least 3 samples.")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ModelError("`t` and `x` must be finite (no NaN or inf).")
    if not np.all(np.diff(t) > 0):
        raise ModelError("`t` must increase strictly (sample times in s).")
    return t, x


def forces(F, n) -> np.ndarray:
    """Checked measured forces: ``n`` finite numbers (N)."""
    try:
        F = np.asarray(F, dtype=float).ravel()
    except (TypeError, ValueError):
        raise ModelError("`F` must be an array of numbers (the measured force in N).") from None
    if F.size != n or not np.all(np.isfinite(F)):
        raise ModelError(f"`F` must hold {n} finite values (one per sample, N); got {F.size}.")
    return F


def _stribeck_g(v, fc, fs, vs, delta):
    """``Fc + (Fs - Fc) exp(-|v / vs|^delta)`` (N)."""
    return fc + (fs - fc) * np.exp(-np.abs(np.asarray(v, dtype=float) / vs) ** delta)


class _Law:
    """What the laws share: their parameters as a dict."""

    __slots__ = ()

    def to_dict(self) -> dict:
        return {"law": type(self).__name__.lower(),
                **{f.name: getattr(self, f.name) for f in fields(self)}}


@dataclass(frozen=True, slots=True)
class Coulomb(_Law):
    """Coulomb friction: ``F = f_kinetic sign(v)`` while slipping, ``|F| <= f_static`` stuck
    (``f_static`` None: equal to ``f_kinetic``)."""

    f_kinetic: float
    f_static: float | None = None

    PARAMETERS = {"f_kinetic": "N"}

    def __post_init__(self) -> None:
        fk = check_positive("f_kinetic", self.f_kinetic, "the kinetic friction force in N")
        object.__setattr__(self, "f_kinetic", fk)
        fs = fk if self.f_static is None else check_positive(
            "f_static", self.f_static, "the static friction limit in N")
        if fs < fk:
            raise ModelError(f"`f_static` ({fs!r}) must be >= `f_kinetic` ({fk!r}).")
        object.__setattr__(self, "f_static", fs)

    def slip_force(self, v):
        return self.f_kinetic * np.sign(np.asarray(v, dtype=float))

    def response(self, t, x):
        t, x = motion(t, x)
        return self.slip_force(np.gradient(x, t))


@dataclass(frozen=True, slots=True)
class Stribeck(_Law):
    """Stribeck friction with a viscous term:
    ``F = sign(v) (f_coulomb + (f_static - f_coulomb) exp(-|v / v_stribeck|^delta))
    + viscous v``; ``|F| <= f_static`` while stuck."""

    f_coulomb: float
    f_static: float
    v_stribeck: float
    delta: float = 2.0
    viscous: float = 0.0

    PARAMETERS = {"f_coulomb": "N", "f_static": "N", "v_stribeck": "m/s", "delta": "1",
                  "viscous": "N s/m"}

    def __post_init__(self) -> None:
        _check_stribeck(self)
        v = check_finite("viscous", self.viscous, "the viscous coefficient sigma2 in N s/m")
        if v < 0:
            raise ModelError(f"`viscous` ({v!r}) must be >= 0: it is sigma2 in N s/m.")
        object.__setattr__(self, "viscous", v)

    def slip_force(self, v):
        v = np.asarray(v, dtype=float)
        return np.sign(v) * _stribeck_g(v, self.f_coulomb, self.f_static, self.v_stribeck,
                                        self.delta) + self.viscous * v

    def response(self, t, x):
        t, x = motion(t, x)
        return self.slip_force(np.gradient(x, t))


@dataclass(frozen=True, slots=True)
class Dahl(_Law):
    """Dahl's model (1968): ``dF/dx = sigma0 (1 - F sign(v) / f_coulomb)^alpha`` -- a force
    that follows the displacement with stiffness ``sigma0`` after each reversal and tends to
    ``f_coulomb sign(v)`` (no static peak, no rate dependence)."""

    sigma0: float
    f_coulomb: float
    alpha: float = 1.0

    PARAMETERS = {"sigma0": "N/m", "f_coulomb": "N", "alpha": "1"}

    def __post_init__(self) -> None:
        for name, meaning in (("sigma0", "the stiffness at a reversal in N/m"),
                              ("f_coulomb", "the Coulomb force in N"),
                              ("alpha", "the shape exponent")):
            object.__setattr__(self, name, check_positive(name, getattr(self, name), meaning))

    def slip_force(self, v):
        return self.f_coulomb * np.sign(np.asarray(v, dtype=float))

    def response(self, t, x):
        t, x = motion(t, x)
        F = np.zeros(x.size)
        s0, fc, a = self.sigma0, self.f_coulomb, self.alpha
        f = 0.0
        for k in range(1, x.size):
            dx = x[k] - x[k - 1]
            if dx != 0.0:
                s = 1.0 if dx > 0 else -1.0
                u = max(1.0 - f * s / fc, 0.0)  # u = 1 - F sign(v) / Fc, du/d|x| = -k u^a
                kd = s0 * abs(dx) / fc
                if a == 1.0:
                    u *= math.exp(-kd)
                elif a < 1.0:
                    u = max(u ** (1.0 - a) - (1.0 - a) * kd, 0.0) ** (1.0 / (1.0 - a))
                else:
                    u = (u ** (1.0 - a) + (a - 1.0) * kd) ** (1.0 / (1.0 - a)) if u > 0 else 0.0
                f = s * fc * (1.0 - u)
            F[k] = f
        return F


@dataclass(frozen=True, slots=True)
class LuGre(_Law):
    """The LuGre model (Canudas de Wit, Olsson, Astrom, Lischinsky 1995): bristles of stiffness
    ``sigma0`` and damping ``sigma1``, viscous friction ``sigma2``, and a Stribeck curve
    ``g(v)`` that their steady deflection follows. Pre-sliding: at small displacements from
    rest the force grows as ``sigma0 x``."""

    sigma0: float
    sigma1: float
    sigma2: float
    f_coulomb: float
    f_static: float
    v_stribeck: float
    delta: float = 2.0

    PARAMETERS = {"sigma0": "N/m", "sigma1": "N s/m", "sigma2": "N s/m", "f_coulomb": "N",
                  "f_static": "N", "v_stribeck": "m/s", "delta": "1"}

    def __post_init__(self) -> None:
        _check_stribeck(self)
        object.__setattr__(self, "sigma0", check_positive(
            "sigma0", self.sigma0, "the bristle stiffness in N/m"))
        for name, meaning in (("sigma1", "the bristle damping in N s/m"),
                              ("sigma2", "the viscous coefficient in N s/m")):
            v = check_finite(name, getattr(self, name), meaning)
            if v < 0:
                raise ModelError(f"`{name}` ({v!r}) must be >= 0: it is {meaning}.")
            object.__setattr__(self, name, v)

    def g(self, v):
        """The Stribeck curve ``Fc + (Fs - Fc) exp(-|v / vs|^delta)`` (N)."""
        return _stribeck_g(v, self.f_coulomb, self.f_static, self.v_stribeck, self.delta)

    def slip_force(self, v):
        v = np.asarray(v, dtype=float)
        return np.sign(v) * self.g(v) + self.sigma2 * v  # z' = 0: z = g sign(v) / sigma0

    def states(self, t, x) -> np.ndarray:
        """The bristle deflection z (m) at the samples, from z = 0."""
        t, x = motion(t, x)
        dt = np.diff(t)
        vi = np.diff(x) / dt  # the interval velocities
        gi = self.g(vi)
        z = np.zeros(x.size)
        zk = 0.0
        for k in range(dt.size):
            a = self.sigma0 * abs(vi[k]) / gi[k]  # z' = v - a z on the interval
            if a > 0.0:
                zs = vi[k] / a
                zk = zs + (zk - zs) * math.exp(-a * dt[k])
            z[k + 1] = zk
        return z

    def response(self, t, x):
        t, x = motion(t, x)
        z = self.states(t, x)
        v = np.gradient(x, t)
        dz = v - self.sigma0 * np.abs(v) * z / self.g(v)
        return self.sigma0 * z + self.sigma1 * dz + self.sigma2 * v


def _check_stribeck(law) -> None:
    fc = check_positive("f_coulomb", law.f_coulomb, "the Coulomb (kinetic) force in N")
    fs = check_positive("f_static", law.f_static, "the static (breakaway) force in N")
    if fs < fc:
        raise ModelError(f"`f_static` ({fs!r}) must be >= `f_coulomb` ({fc!r}): the "
                         "breakaway force is the peak of the Stribeck curve.")
    for name, value in (("f_coulomb", fc), ("f_static", fs),
                        ("v_stribeck", check_positive("v_stribeck", law.v_stribeck,
                                                      "the Stribeck velocity in m/s")),
                        ("delta", check_positive("delta", law.delta,
                                                 "the Stribeck exponent"))):
        object.__setattr__(law, name, value)


#: the law classes by name (for files and the command line)
LAWS = {"coulomb": Coulomb, "stribeck": Stribeck, "dahl": Dahl, "lugre": LuGre}

#: LuGre's published parameter set (Canudas de Wit et al. 1995, Table I: a servo with a unit
#: mass): sigma0 1e5 N/m, sigma1 sqrt(1e5) N s/m, sigma2 0.4 N s/m, Fc 1 N, Fs 1.5 N,
#: vs 1 mm/s
LUGRE_CANUDAS_1995 = LuGre(sigma0=1e5, sigma1=math.sqrt(1e5), sigma2=0.4, f_coulomb=1.0,
                           f_static=1.5, v_stribeck=1e-3)
#: Dahl's model with the same stiffness and Coulomb force (the comparison of Olsson et al. 1998)
DAHL_OLSSON_1998 = Dahl(sigma0=1e5, f_coulomb=1.0, alpha=1.0)
