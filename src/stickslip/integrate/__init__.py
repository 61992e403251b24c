"""Compiled integrators: Runge-Kutta tableaus, step control, event-driven exact solver."""

from .tableau import RK23, RK45, TABLEAUS, ButcherTableau

__all__ = ["ButcherTableau", "RK23", "RK45", "TABLEAUS"]
