"""Solvers: the Runge-Kutta family (``rk.py`` over the kernels of ``_rk.py``) and the exact
event-driven solver (``exact.py`` over ``_exact_kernels.py``), their shared compiled pieces
(``_box.py`` stick forces, ``_inputs.py`` track input) and the data contracts between Python
and the kernels (``contracts.py``). See ``docs/design.md``, "Solver architecture".
"""

from .tableau import RK23, RK45, TABLEAUS, ButcherTableau

__all__ = ["ButcherTableau", "RK23", "RK45", "TABLEAUS"]
