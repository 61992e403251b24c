"""Explicit Runge-Kutta pairs as data.

Conventions (Hairer, Norsett & Wanner, *Solving ODEs I*, §II.4, as in scipy's ``rk.py``):
stage ``k_s = f(t + c_s h, y + h sum_j a_sj k_j)``; the step is ``y + h sum_s b_s k_s``
(the higher-order formula: local extrapolation); the error estimate is
``h sum_s e_s k_s`` over the stages *and* the FSAL stage ``k_{s+1} = f(t + h, y_new)``
(so ``e`` has one more entry than ``b``). ``error_order`` is the order of the embedded
formula, which sets the step-size exponent ``-1 / (error_order + 1)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as Fr

import numpy as np


@dataclass(frozen=True, slots=True)
class ButcherTableau:
    """An explicit embedded RK pair; checks its own invariants on construction."""

    name: str
    c: np.ndarray
    a: np.ndarray
    b: np.ndarray
    e: np.ndarray
    order: int
    error_order: int

    def __post_init__(self) -> None:
        s = self.b.size
        assert self.a.shape == (s, s) and self.c.shape == (s,) and self.e.shape == (s + 1,)
        assert np.allclose(np.triu(self.a), 0.0), "explicit: a must be strictly lower triangular"
        assert abs(self.b.sum() - 1.0) < 1e-14, "consistency: sum(b) == 1"
        assert np.allclose(self.a.sum(axis=1), self.c, atol=1e-14), "row sums of a equal c"
        assert abs(self.e.sum()) < 1e-14, "the error weights sum to 0 (difference of two rules)"
        for arr in (self.c, self.a, self.b, self.e):
            arr.setflags(write=False)

    @property
    def n_stages(self) -> int:
        return self.b.size


def _arr(rows) -> np.ndarray:
    return np.array([[float(Fr(x)) for x in r] for r in rows]) if isinstance(rows[0], list) else \
        np.array([float(Fr(x)) for x in rows])


#: Bogacki-Shampine 3(2), MATLAB's ode23 and scipy's RK23 (Appl. Math. Lett. 2, 1989, 321).
RK23 = ButcherTableau(
    "rk23",
    c=_arr(["0", "1/2", "3/4"]),
    a=_arr([["0", "0", "0"], ["1/2", "0", "0"], ["0", "3/4", "0"]]),
    b=_arr(["2/9", "1/3", "4/9"]),
    e=_arr(["5/72", "-1/12", "-1/9", "1/8"]),
    order=3,
    error_order=2,
)

#: Dormand-Prince 5(4), MATLAB's ode45 and scipy's RK45 (J. Comp. Appl. Math. 6, 1980, 19).
RK45 = ButcherTableau(
    "rk45",
    c=_arr(["0", "1/5", "3/10", "4/5", "8/9", "1"]),
    a=_arr([
        ["0", "0", "0", "0", "0", "0"],
        ["1/5", "0", "0", "0", "0", "0"],
        ["3/40", "9/40", "0", "0", "0", "0"],
        ["44/45", "-56/15", "32/9", "0", "0", "0"],
        ["19372/6561", "-25360/2187", "64448/6561", "-212/729", "0", "0"],
        ["9017/3168", "-355/33", "46732/5247", "49/176", "-5103/18656", "0"],
    ]),
    b=_arr(["35/384", "0", "500/1113", "125/192", "-2187/6784", "11/84"]),
    e=_arr(["-71/57600", "0", "71/16695", "-71/1920", "17253/339200", "-22/525", "1/40"]),
    order=5,
    error_order=4,
)

TABLEAUS = {"rk23": RK23, "rk45": RK45}
