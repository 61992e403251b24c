"""Track inputs: the prescribed vertical profile ``x(t)`` under the first wheelset.

Each excitation gives exact ``x, x', x''`` and packs itself into the `KernelInput` a compiled
kernel reads (`kernel_input`; evaluated by ``integrate._inputs.input_eval``). Input channel
``i`` of a `System` sees ``x(t - tau_i)`` with the system's ``input_delays``.

* `Harmonic` -- ``x = A sin(omega t + phase)``, the seed's input (its Eq. 11).
* `HarmonicSum` -- a sum of harmonics (still exactly propagated by the exact solver).
* `SampledTrack` -- a measured or synthetic profile sampled in time, interpolated by a C2 cubic
  spline (for inputs that are not sums of a few harmonics).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ModelError, check_finite, check_positive
from .integrate.contracts import HARMONIC, SPLINE, KernelInput



@dataclass(frozen=True, slots=True)
class Harmonic:
    """``x(t) = amplitude * sin(omega * t + phase)`` (m, rad/s, rad).

    Examples
    --------
    >>> Harmonic(amplitude=0.02, omega=5.0).velocity(0.0)
    0.1
    """

    amplitude: float = field(metadata={"unit": "m", "doc": "track amplitude A"})
    omega: float = field(metadata={"unit": "rad/s", "doc": "track angular frequency"})
    phase: float = field(default=0.0, metadata={"unit": "rad", "doc": "phase"})

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "amplitude",
            check_finite("amplitude", self.amplitude, "the track amplitude A in m"),
        )
        object.__setattr__(
            self, "omega",
            check_positive("omega", self.omega, "the track angular frequency in rad/s"),
        )
        object.__setattr__(self, "phase", check_finite("phase", self.phase, "the phase in rad"))

    @property
    def terms(self) -> tuple["Harmonic", ...]:
        return (self,)

    def kernel_data(self) -> tuple[int, np.ndarray]:
        return HarmonicSum((self,)).kernel_data()

    def displacement(self, t):
        return self.amplitude * np.sin(self.omega * np.asarray(t) + self.phase)

    def velocity(self, t):
        return self.amplitude * self.omega * np.cos(self.omega * np.asarray(t) + self.phase)

    def acceleration(self, t):
        return -self.amplitude * self.omega**2 * np.sin(self.omega * np.asarray(t) + self.phase)


@dataclass(frozen=True, slots=True)
class HarmonicSum:
    """A sum of `Harmonic` terms."""

    terms: tuple[Harmonic, ...]

    def __post_init__(self) -> None:
        terms = tuple(self.terms)
        if not terms or not all(isinstance(h, Harmonic) for h in terms):
            raise ModelError(f"`terms` ({self.terms!r}) must be a non-empty tuple of Harmonic.")
        object.__setattr__(self, "terms", terms)

    def kernel_data(self) -> tuple[int, np.ndarray]:
        data = np.array([[h.amplitude, h.omega, h.phase] for h in self.terms], dtype=float)
        return HARMONIC, data

    def displacement(self, t):
        return sum(h.displacement(t) for h in self.terms)

    def velocity(self, t):
        return sum(h.velocity(t) for h in self.terms)

    def acceleration(self, t):
        return sum(h.acceleration(t) for h in self.terms)


@dataclass(frozen=True, slots=True)
class SampledTrack:
    """A profile sampled at times ``t`` (s, strictly increasing) with values ``x`` (m).

    Interpolated by a not-a-knot C2 cubic spline, so ``x''`` is continuous. Before the first
    sample the profile holds ``x[0]`` and after the last ``x[-1]`` (zero velocity).
    """

    t: np.ndarray
    x: np.ndarray
    _data: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        from scipy.interpolate import CubicSpline

        t = np.asarray(self.t, dtype=float)
        x = np.asarray(self.x, dtype=float)
        if t.ndim != 1 or x.shape != t.shape or t.size < 4:
            raise ModelError(
                f"`t` and `x` must be 1-D of the same length >= 4 (got shapes {t.shape}, {x.shape})."
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
            raise ModelError("`t` and `x` of a SampledTrack must be finite (found NaN or inf).")
        if np.any(np.diff(t) <= 0):
            raise ModelError("`t` of a SampledTrack must be strictly increasing.")
        cs = CubicSpline(t, x)
        # rows: [t_k, a0, a1, a2, a3] with x = a0 + a1 d + a2 d^2 + a3 d^3, d = t - t_k
        data = np.zeros((t.size, 5))
        data[:, 0] = t
        data[:-1, 1:] = cs.c[::-1].T
        data[-1, 1] = x[-1]
        t.setflags(write=False)
        x.setflags(write=False)
        data.setflags(write=False)
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "_data", data)

    def kernel_data(self) -> tuple[int, np.ndarray]:
        return SPLINE, self._data

    def _eval(self, t, der):
        from .integrate._inputs import input_eval

        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.empty((3, t.size))
        buf, zero = np.empty(3), np.zeros(1)
        data = np.array(self._data)
        for i, ti in enumerate(t):
            input_eval(SPLINE, data, zero, ti, buf, 0)
            out[:, i] = buf
        return out[der]

    def displacement(self, t):
        return self._eval(t, 0)

    def velocity(self, t):
        return self._eval(t, 1)

    def acceleration(self, t):
        return self._eval(t, 2)


Excitation = Harmonic | HarmonicSum | SampledTrack


def is_excitation(obj) -> bool:
    return isinstance(obj, Harmonic | HarmonicSum | SampledTrack)


def kernel_input(excitation, delays) -> KernelInput:
    """The `KernelInput` of ``excitation`` seen by channels delayed by ``delays`` (s): writable,
    C-contiguous float64 copies (one compiled signature for every input)."""
    kind, data = excitation.kernel_data()
    return KernelInput(kind, np.array(data, dtype=float, order="C"),
                       np.array(delays, dtype=float))
