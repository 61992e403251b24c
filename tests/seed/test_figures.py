"""The seed's figures draw labelled, legended axes (Fig. 6 is Fig. 5 at x50; Fig. 8 from a sweep)."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from stickslip import Harmonic, Karnopp, Regularized, seed_2dof, simulate  # noqa: E402
from stickslip.seed import figures as F  # noqa: E402
from stickslip.sweep import Processes, sweep  # noqa: E402


@pytest.fixture(scope="module")
def runs():
    s = seed_2dof()
    exc = Harmonic(0.02, 5.0)
    return (simulate(s, exc, Regularized(9000.0), t_span=2.0),
            simulate(s, exc, Karnopp(1e-6), t_span=2.0))


def _labelled(ax, *, xlabel=True):
    assert ax.get_ylabel(), "no y label"
    if xlabel:
        assert ax.get_xlabel(), "no x label"
    assert "[" in ax.get_ylabel(), f"no unit in {ax.get_ylabel()!r}"


def test_seed_figures_are_labelled(runs):
    rt, rk = runs
    w = (1.0, 2.0)
    figs = [F.fig2_velocities(rk, t_window=w), F.fig3_friction_forces(rt, rk, t_window=w),
            F.fig4_step_size(rt, rk, t_window=w),
            F.fig5_relative_velocities(rt, rk, t_window=w),
            F.fig5_relative_velocities(rt, rk, t_window=w, zoom=50),
            F.fig7_friction_laws(rt.system, res_tanh=rt, res_karnopp=rk)]
    for fig in figs:
        ax = fig.axes[0]
        _labelled(ax, xlabel=len(fig.axes) == 1)
        assert ax.get_title() or fig.get_suptitle()
        assert ax.get_legend() is not None or fig.legends
    # Fig. 6 is Fig. 5 with the vertical scale x50
    lim5 = np.diff(figs[3].axes[0].get_ylim())[0]
    lim6 = np.diff(figs[4].axes[0].get_ylim())[0]
    assert lim5 / lim6 == pytest.approx(50.0)


def test_fig8_from_a_sweep():
    ds = sweep({"amplitude": [0.002, 0.02], "omega": [2.0, 20.0]}, ["tanh", "karnopp"],
               t_end=0.5, record=False, engine=Processes(1), progress=False)
    fig = F.fig8_time_ratio(ds)
    top, mid = fig.axes[:2]
    assert "ratio" in top.get_ylabel() and "RHS" in mid.get_ylabel()
    assert fig.axes[-1].get_xlabel().startswith("track angular frequency")
    assert len(top.lines) == 3  # two amplitudes and the ratio-1 line
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert labels == ["A = 2 mm", "A = 20 mm"]
