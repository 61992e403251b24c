"""Figures of a `Result`: `plot_result` (what `Result.plot()` calls) and shared helpers.

matplotlib is imported only when a function here runs (never at ``import stickslip``).
`plot_result` draws with ``pyplot`` when it creates the figure (so it shows in notebooks);
`figure` builds standalone `matplotlib.figure.Figure` objects (no pyplot state, safe in worker
processes and loops) for reports; the seed paper's Figures 2-8 are in `stickslip.seed.figures`.

Colours and line styles follow the seed (Oprea et al. 2025): friction element 1 blue, element 2
orange (its Figures 3-6), the regularized (tanh) model a continuous line and the switch
(Karnopp) model dotted; Exact (not in the seed) a thin dashed line. Treatment labels come from
the registry (`stickslip.treatments`). Units: s, m/s (velocities in mm/s on axes), N, rad/s.
"""

from __future__ import annotations

import numpy as np

#: primary (stage 1) blue, secondary (stage 2) orange: the seed's Figures 3-6
STAGE_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")
TREATMENT_STYLE = {
    "tanh": dict(linestyle="-", linewidth=1.0),
    "karnopp": dict(linestyle=":", linewidth=1.6),
    "exact": dict(linestyle="--", linewidth=0.8),
}
KINDS = ("overview", "velocities", "relative_velocities", "forces", "steps", "friction_law")


def style(name: str) -> dict:
    """Line style of a treatment (by registry name)."""
    return dict(TREATMENT_STYLE.get(name, {"linestyle": "-"}))


def label(res) -> str:
    """A run's legend label: its treatment's registry label with its parameters."""
    return res.treatment.describe()


def window(res, t_window):
    if t_window is None:
        return np.ones(res.t.size, dtype=bool)
    t0, t1 = t_window
    return (res.t >= t0) & (res.t <= t1)


def shade_stick(ax, res, *, t_window=None, elements=None, colors=STAGE_COLORS, alpha=0.13,
                label=True) -> None:
    """Shade the stick spans of ``res`` on ``ax`` (one colour per friction element)."""
    names = res.system.friction_names
    idx = range(len(names)) if elements is None else elements
    for j in idx:
        first = True
        for a, b in res.stick_intervals(j):
            if t_window is not None:
                a, b = max(a, t_window[0]), min(b, t_window[1])
                if b <= a:
                    continue
            ax.axvspan(a, b, color=colors[j % len(colors)], alpha=alpha, lw=0,
                       label=f"{names[j]} stuck" if (label and first) else None)
            first = False


def plot_result(result, kind: str = "overview", *, ax=None, t_window=None,
                shade: bool = True):
    """Plot a `Result`.

    Parameters
    ----------
    result : Result
    kind : {"overview", "velocities", "relative_velocities", "forces", "steps", "friction_law"}
        ``"overview"``: displacements, relative velocities, friction forces and step sizes, four
        panels sharing the time axis; ``"velocities"``: absolute velocities of the bodies and the
        track with the stick spans shaded (the seed's Fig. 2); ``"relative_velocities"``,
        ``"forces"``, ``"steps"`` (accepted step size, log scale) against time;
        ``"friction_law"``: the recorded ``(vrel, Ff)`` pairs of every element (its Fig. 7).
    ax : matplotlib Axes or sequence of Axes, optional
        Where to draw (one Axes, or four for ``"overview"``); default: a new figure.
    t_window : (float, float), optional
        Time span to show, in s.
    shade : bool
        Shade the stick spans (default True).

    Returns
    -------
    (fig, axes)
        The figure and an array of its Axes.

    Examples
    --------
    >>> from stickslip import simulate, seed_2dof, Harmonic, Karnopp
    >>> res = simulate(seed_2dof(), Harmonic(0.02, 5.0), Karnopp(1e-6), t_span=2.0)
    >>> fig, axes = res.plot("forces")
    """
    if kind not in KINDS:
        from .errors import ModelError

        raise ModelError(f"`kind` ({kind!r}) must be one of {list(KINDS)}.")
    n_axes = 4 if kind == "overview" else 1
    if ax is None:
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(n_axes, 1, sharex=kind != "friction_law",
                                 figsize=(9, 2.3 * n_axes + 1.2 if n_axes > 1 else 4.0),
                                 squeeze=False, layout="constrained")
        axes = axes[:, 0]
    else:
        axes = np.atleast_1d(np.asarray(ax, dtype=object))
        if axes.size != n_axes:
            from .errors import ModelError

            raise ModelError(f"`ax` must hold {n_axes} Axes for kind {kind!r} "
                             f"(got {axes.size}).")
        fig = axes[0].figure
    w = window(result, t_window)
    if kind == "overview":
        plot_displacements(axes[0], result, w)
        plot_vrel(axes[1], result, w, zoom=None)
        plot_forces(axes[2], result, w)
        plot_steps(axes[3], result, w)
        for a in axes[:3]:
            a.label_outer()
    elif kind == "velocities":
        plot_velocities(axes[0], result, w)
    elif kind == "relative_velocities":
        plot_vrel(axes[0], result, w, zoom=None)
    elif kind == "forces":
        plot_forces(axes[0], result, w)
    elif kind == "steps":
        plot_steps(axes[0], result, w)
    else:
        plot_law_points(axes[0], result, w)
    if shade and kind != "friction_law":
        for a in axes:
            shade_stick(a, result, t_window=t_window, label=a is axes[0])
    if kind != "friction_law":
        axes[-1].set_xlabel("time t [s]")
    for a in axes:
        a.legend(loc="upper right", fontsize=7, ncol=2)
    axes[0].set_title(f"{label(result)}: {result.stats.status}, {result.stats.n_steps} steps",
                      fontsize=9)
    return fig, axes


# -- panels ----------------------------------------------------------------------------------
def plot_displacements(ax, res, w) -> None:
    for i, nm in enumerate(res.system.dof_names):
        ax.plot(res.t[w], res.q[w, i] * 1e3, label=nm, lw=1.0)
    for i, nm in enumerate(res.system.input_names):
        ax.plot(res.t[w], res.u[w, i] * 1e3, color="k", lw=0.8, label=f"track {nm}")
    ax.set_ylabel("displacement [mm]")


def _element_label(sy, quantity, j) -> str:
    """A friction element's curve label: its CSV column (``vrel1 (primary)`` in the seed's
    notation, ``vrel_<name>`` otherwise)."""
    lab = sy.element_label(quantity, "friction", j)
    return f"{lab} ({sy.friction_names[j]})" if sy.paper_notation else lab


def plot_velocities(ax, res, w) -> None:
    # seed Fig. 2: bogie orange, carbody blue, track black; relative velocities dotted
    col = ("tab:orange", "tab:blue") + STAGE_COLORS[2:]
    for i, nm in enumerate(res.system.velocity_names):
        ax.plot(res.t[w], res.v[w, i] * 1e3, color=col[i % len(col)], lw=1.2,
                label=f"{nm} ({res.system.bodies[i].name})" if i < len(res.system.bodies)
                else nm)
    for i, nm in enumerate(res.system.input_names):
        ax.plot(res.t[w], res.du[w, i] * 1e3, color="k", lw=1.0, label=f"track velocity {nm}'")
    for j in range(res.system.n_friction):
        ax.plot(res.t[w], res.vrel[w, j] * 1e3, color=col[j % len(col)], ls=":", lw=1.4,
                label=_element_label(res.system, "vrel", j))
    ax.set_ylabel("velocity [mm/s]")


def plot_vrel(ax, res, w, zoom=None, style=None, label=None) -> None:
    st = style or {}
    for j in range(res.system.n_friction):
        ax.plot(res.t[w], res.vrel[w, j] * 1e3, color=STAGE_COLORS[j % 6],
                label=_element_label(res.system, "vrel", j) + (f", {label}" if label else ""),
                **st)
    ax.set_ylabel("relative velocity [mm/s]")
    ax.axhline(0.0, color="0.5", lw=0.5)


def plot_forces(ax, res, w, style=None, label=None) -> None:
    st = style or {}
    for j in range(res.system.n_friction):
        ax.plot(res.t[w], res.Ff[w, j], color=STAGE_COLORS[j % 6],
                label=_element_label(res.system, "Ff", j) + (f", {label}" if label else ""),
                **st)
    ax.set_ylabel("friction force Ff [N]")


def plot_steps(ax, res, w, color="k", label=None) -> None:
    h = res.h[w]
    ok = np.isfinite(h)
    ax.semilogy(res.t[w][ok], h[ok], color=color, lw=0.8,
                label=label or "accepted step size h")
    ax.set_ylabel("step size h [s]")


def plot_law_points(ax, res, w) -> None:
    for j, nm in enumerate(res.system.friction_names):
        ax.plot(res.vrel[w, j] * 1e3, res.Ff[w, j], ".", ms=1.5, color=STAGE_COLORS[j % 6],
                label=f"{nm}: recorded (vrel, Ff)")
    ax.set_xlabel("relative velocity vrel [mm/s]")
    ax.set_ylabel("friction force Ff [N]")


def figure(nrows=1, ncols=1, *, figsize=(9.0, 4.6), sharex=False):
    """A standalone figure (no pyplot state) and its Axes, flattened."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    return fig, axes.ravel()


def save_png(fig, path, dpi: int = 110) -> None:
    """Save a standalone figure as PNG (Agg; no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=dpi, format="png")
