"""The seed paper's Figures 2-8 and its η and C studies, as standalone figures.

Built on the panels of `stickslip.plotting`; used by `stickslip.seed.reproduce`. Colours and
styles follow the seed: in its Figures 3-6 the primary stage (bogie-track) is blue and the
secondary (carbody-bogie) orange, regularized continuous, switch dotted; its Figure 2 uses orange
for the bogie / primary and blue for the carbody / secondary.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..metrics import slip_stick_step_ratio
from ..plotting import (
    figure, label, plot_forces, plot_steps, plot_velocities, plot_vrel, shade_stick, style,
    window,
)


def _case_title(res) -> str:
    ex = res.excitation
    return f"ω = {ex.omega:g} rad/s, A = {ex.amplitude * 1e3:g} mm"


def fig2_velocities(res_karnopp, *, t_window=(8.0, 10.0)):
    """Seed Fig. 2: absolute velocities v1 (bogie), v2 (carbody), track velocity x' and the
    relative velocities (dotted) of the switch model, stick spans shaded."""
    fig, (ax,) = figure(figsize=(9.0, 4.8))
    w = window(res_karnopp, t_window)
    plot_velocities(ax, res_karnopp, w)
    shade_stick(ax, res_karnopp, t_window=t_window, colors=("tab:orange", "tab:blue"))
    ax.set_xlabel("time t [s]")
    ax.set_xlim(*t_window)
    ax.legend(loc="upper right", fontsize=7, ncol=3)
    ax.set_title(f"Fig. 2 - stick-slip of the masses, {label(res_karnopp)}, "
                 f"{_case_title(res_karnopp)}\nshaded: stage stuck (|vrel| < η; grey where both "
                 "stick); the absolute velocities merge while a stage sticks", fontsize=9)
    return fig


def _pair(ax, results, panel, t_window, **kw):
    for res in results:
        w = window(res, t_window)
        panel(ax, res, w, style=style(res.treatment.name), label=res.treatment.name, **kw)


def fig3_friction_forces(res_tanh, res_karnopp, *, t_window=(8.0, 10.0)):
    """Seed Fig. 3: friction forces of both treatments (tanh continuous, Karnopp dotted)."""
    fig, (ax,) = figure()
    _pair(ax, (res_tanh, res_karnopp), plot_forces, t_window)
    ax.set_xlabel("time t [s]")
    ax.set_xlim(*t_window)
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    ax.set_title(f"Fig. 3 - friction forces, {_case_title(res_tanh)}: continuous line "
                 f"regularized (C = {res_tanh.treatment.C:g} s/m), dotted switch "
                 f"(η = {res_karnopp.treatment.eta:g} m/s)", fontsize=9)
    return fig


def fig4_step_size(res_tanh, res_karnopp=None, *, t_window=(8.0, 10.0)):
    """Seed Fig. 4: accepted step size vs time of the regularized model (black, log scale)
    with its friction forces (to read stick and slip), stick spans shaded; a second panel
    gives the switch model's steps for contrast."""
    n = 1 if res_karnopp is None else 2
    fig, axes = figure(n, 1, figsize=(9.0, 3.4 * n + 0.8), sharex=True)
    for ax, res in zip(axes, (res_tanh, res_karnopp)):
        w = window(res, t_window)
        plot_steps(ax, res, w)
        ratio = slip_stick_step_ratio(res, t_window)
        ax.text(0.01, 0.04, f"max slip step / min stick step = {ratio:.0f} in this window; "
                f"{res.stats.n_steps} steps, {res.stats.n_rejected} rejected over the run",
                transform=ax.transAxes, fontsize=8, bbox=dict(fc="white", alpha=0.8, lw=0))
        tw = ax.twinx()
        plot_forces(tw, res, w, style=dict(lw=0.8, alpha=0.8))
        shade_stick(ax, res, t_window=t_window)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = tw.get_legend_handles_labels()
        ax.set_title(f"{label(res)}, {_case_title(res)}", fontsize=9)
    fig.legend(h1 + h2, l1 + l2, loc="outside lower center", fontsize=8, ncol=5)
    axes[-1].set_xlabel("time t [s]")
    axes[-1].set_xlim(*t_window)
    fig.suptitle("Fig. 4 - integration step size (black, left axis) and friction forces "
                 "(right axis); shaded: stage stuck", fontsize=10)
    return fig


def fig5_relative_velocities(res_tanh, res_karnopp, *, t_window=(8.0, 10.0), zoom: float = 1.0,
                             res_exact=None):
    """Seed Fig. 5 (``zoom=1``) and Fig. 6 (``zoom=50``: vertical scale 50x): relative
    velocities of both treatments (tanh continuous, Karnopp dotted; exact dashed if given)."""
    fig, (ax,) = figure()
    results = [r for r in (res_tanh, res_karnopp, res_exact) if r is not None]
    _pair(ax, results, plot_vrel, t_window)
    w = window(res_karnopp, t_window)
    vmax = float(np.max(np.abs(res_karnopp.vrel[w]))) * 1e3 * 1.1
    ax.set_ylim(-vmax / zoom, vmax / zoom)
    ax.set_xlim(*t_window)
    ax.set_xlabel("time t [s]")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    if zoom == 1:
        ax.set_title(f"Fig. 5 - relative velocities in the suspension stages, "
                     f"{_case_title(res_tanh)}", fontsize=9)
    else:
        ax.set_title(f"Fig. {6 if zoom == 50 else '6'} - detail of the relative velocities, "
                     f"vertical scale x{zoom:g}: the regularized model creeps where the switch "
                     "model sticks (|vrel| < η)", fontsize=9)
    return fig


def fig7_friction_laws(system, *, C: float = 9000.0, eta: float = 1e-6, res_tanh=None,
                       res_karnopp=None, element: int = 0, v_range: float = 1e-3):
    """Seed Fig. 7: the regularized law ``FslipMax tanh(C vrel)`` against the discontinuous
    (set-valued) law, optionally with the ``(vrel, Ff)`` pairs the two runs recorded."""
    fs = float(system.fs_max[element])
    fk = float(system.f_kinetic[element])
    fig, (ax,) = figure(figsize=(8.0, 4.8))
    v = np.linspace(-v_range, v_range, 2001)
    ax.plot(v * 1e3, fk * np.tanh(C * v), color="tab:blue", lw=1.6, zorder=3,
            label=f"regularized: FslipMax tanh(C vrel), C = {C:g} s/m")
    vp = v[v >= eta]
    ax.plot(vp * 1e3, np.full(vp.size, fk), color="tab:red", lw=2.0, ls="-", zorder=3,
            label=f"discontinuous: ±FsMax sign(vrel) for |vrel| ≥ η = {eta:g} m/s")
    ax.plot(-vp * 1e3, np.full(vp.size, -fk), color="tab:red", lw=2.0, zorder=3)
    ax.plot([0, 0], [-fs, fs], color="tab:red", lw=3.0, alpha=0.6, zorder=3,
            label="stick (|vrel| < η): any force in [-FsMax, FsMax]")
    ax.annotate(f"stick band |vrel| < η = {eta * 1e3:g} mm/s:\ntoo narrow to see at this scale",
                xy=(0, fs * 0.6), xytext=(v_range * 0.25e3, fs * 0.35), fontsize=8,
                arrowprops=dict(arrowstyle="->", color="0.3"))
    for res, mk, lab in ((res_tanh, "tab:cyan", "tanh run"), (res_karnopp, "k", "Karnopp run")):
        if res is not None:
            ax.plot(res.vrel[:, element] * 1e3, res.Ff[:, element], ".", ms=1.2, color=mk,
                    alpha=0.5, zorder=2, label=f"recorded (vrel, Ff), {lab}")
    ax.set_xlim(-v_range * 1e3, v_range * 1e3)
    ax.set_ylim(-1.25 * fs, 1.25 * fs)
    ax.axhline(0, color="0.6", lw=0.5)
    ax.axvline(0, color="0.6", lw=0.5)
    ax.set_xlabel("relative velocity vrel [mm/s]")
    ax.set_ylabel("friction force Ff [N]")
    ax.legend(loc="lower right", fontsize=7)
    ax.set_title(f"Fig. 7 - regularized vs discontinuous friction force "
                 f"({system.friction_names[element]} stage, FsMax = {fs:g} N)", fontsize=9)
    return fig


def fig8_time_ratio(ds, *, stick=None):
    """Seed Fig. 8: time ratio (tanh wall time / Karnopp wall time) vs omega for each
    amplitude, and the machine-independent ratio of right-hand-side evaluations.

    ``ds``: a `sweep` dataset with treatments ``tanh`` and ``karnopp``. ``stick``: optionally a
    sweep dataset with Karnopp stick fractions (a third panel explains the ratio).
    """
    n = 2 if stick is None else 3
    fig, axes = figure(n, 1, figsize=(9.0, 2.9 * n + 0.9), sharex=True)
    t_ = ds.sel(treatment="tanh")
    k_ = ds.sel(treatment="karnopp")
    tr = t_.wall_time_s / k_.wall_time_s
    nr = t_.nfev.astype(float) / k_.nfev.astype(float)
    colors = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    om = ds.omega.values
    for i, A in enumerate(ds.amplitude.values):
        c = colors[i % len(colors)]
        ok = (t_.status.sel(amplitude=A) == "success") & (k_.status.sel(amplitude=A) == "success")
        axes[0].loglog(om, np.where(ok, tr.sel(amplitude=A), np.nan), color=c, lw=1.0,
                       label=f"A = {A * 1e3:g} mm")
        axes[1].loglog(om, np.where(ok, nr.sel(amplitude=A), np.nan), color=c, lw=1.0,
                       label=f"A = {A * 1e3:g} mm")
    for ax in axes[:2]:
        ax.axhline(1.0, color="0.4", lw=0.8, ls="--")
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("time ratio\ntanh / Karnopp [-]")
    axes[1].set_ylabel("RHS-evaluation ratio\ntanh / Karnopp [-]")
    rt = float(ds.attrs.get("rtol", np.nan))
    fig.suptitle(
        "Fig. 8 - cost of the continuous (tanh) over the discontinuous (Karnopp) model\n"
        f"{om.size} log-spaced ω, {ds.attrs.get('integrator', 'rk23').upper()} at rtol {rt:g}, "
        f"t = 0-{ds.attrs.get('t_end', 10):g} s; above the dashed line the regularized model "
        "costs more", fontsize=9)
    axes[0].set_title("wall time of the compiled solve (this machine, median of repeated "
                      "solves)", fontsize=8)
    axes[1].set_title("right-hand-side evaluations (machine-independent)", fontsize=8)
    if stick is not None:
        sk = stick
        if "eta" in sk.dims:
            sk = sk.sel(eta=_eta(ds), method="nearest")
        for i, A in enumerate(sk.amplitude.values):
            c = colors[i % len(colors)]
            for j, el in enumerate(sk.element.values):
                axes[2].semilogx(sk.omega, sk.stick_fraction.sel(treatment="karnopp",
                                 amplitude=A, element=el) * 100, color=c,
                                 ls=("-", "--", ":")[j % 3], lw=1.0,
                                 label=f"A = {A * 1e3:g} mm, {el}")
        axes[2].set_ylabel("stick time, Karnopp\n[% of run]")
        axes[2].set_title(f"stick time of each stage (Karnopp, η = "
                          f"{_eta(ds):g} m/s, {sk.omega.size} ω): long "
                          "stick makes the regularized model expensive", fontsize=8)
        axes[2].set_ylim(-3, 103)
        axes[2].grid(True, which="both", lw=0.3, alpha=0.5)
        axes[2].legend(loc="upper right", fontsize=7, ncol=2)
    axes[-1].set_xlabel("track angular frequency ω [rad/s]")
    return fig


def _eta(ds) -> float:
    """The Karnopp band of a sweep: a fixed value (``eta`` or the treatment's ``karnopp.eta``
    attribute), else the seed's 1e-6 m/s."""
    return float(ds.attrs.get("eta", ds.attrs.get("karnopp.eta", 1e-6)))


def fig_eta_study(ds):
    """The seed's η study (§4.2): Karnopp cost and results vs omega for each η."""
    fig, axes = figure(3, 1, figsize=(9.0, 9.0), sharex=True)
    k = ds.sel(treatment="karnopp")
    colors = ("tab:red", "tab:blue")
    styles = ("-", "--", ":", "-.")
    for i, A in enumerate(k.amplitude.values):
        for j, eta in enumerate(k.eta.values):
            kw = dict(color=colors[i % 2], ls=styles[j % 4], lw=1.0,
                      label=f"A = {A * 1e3:g} mm, η = {eta:g} m/s")
            p = k.sel(amplitude=A, eta=eta)
            axes[0].loglog(k.omega, p.nfev, **kw)
            axes[1].semilogx(k.omega, p.stick_fraction.sel(element=k.element.values[0]) * 100,
                             **kw)
            axes[2].loglog(k.omega, p.max_abs_y.sel(dof=k.dof.values[-1]) * 1e3, **kw)
    axes[0].set_ylabel("RHS evaluations [-]")
    axes[1].set_ylabel(f"stick time, {k.element.values[0]}\n[% of run]")
    axes[2].set_ylabel(f"max |{k.dof.values[-1]}| [mm]")
    axes[2].set_xlabel("track angular frequency ω [rad/s]")
    for ax in axes:
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    axes[0].legend(fontsize=7, ncol=2)
    axes[0].set_title("η study (seed §4.2, which finds results and cost 'nearly independent "
                      "of η'): switch model for each stick band η", fontsize=9)
    return fig


def fig_C_study(rows: Sequence[dict], reference: str = "Exact"):
    """The seed's C study (§4.3): the regularized model's cost, creep and error vs C.

    ``rows``: dicts with keys ``case``, ``C``, ``nfev``, ``stick_fraction`` (primary),
    ``creep`` (max |vrel| while read as stuck, m/s) and ``error`` (relative error of y against
    the reference, or NaN).
    """
    fig, axes = figure(3, 1, figsize=(9.0, 8.6), sharex=True)
    cases = list(dict.fromkeys(r["case"] for r in rows))
    for i, case in enumerate(cases):
        rr = [r for r in rows if r["case"] == case]
        Cs = np.array([r["C"] for r in rr])
        c = ("tab:red", "tab:blue", "tab:green")[i % 3]
        axes[0].loglog(Cs, [r["nfev"] for r in rr], "o-", color=c, label=case)
        axes[1].loglog(Cs, [max(r["creep"], 1e-12) for r in rr], "o-", color=c, label=case)
        err = np.array([r["error"] for r in rr], dtype=float)
        if np.any(np.isfinite(err)):
            axes[2].loglog(Cs, err * 100, "o-", color=c, label=case)
    Cs = np.array(sorted({r["C"] for r in rows}))
    ref = rows[0]
    axes[0].loglog(Cs, ref["nfev"] * Cs / ref["C"], color="0.5", ls="--", lw=0.8,
                   label="∝ C")
    axes[1].loglog(Cs, np.arctanh(0.99) / Cs, color="0.5", ls="--", lw=0.8,
                   label="atanh(0.99)/C: the band read as stick")
    axes[0].set_ylabel("RHS evaluations [-]")
    axes[1].set_ylabel("max |vrel| while 'stuck'\n(creep) [m/s]")
    axes[2].set_ylabel("max |y - y_ref| / max |y_ref|\n[%]")
    axes[2].set_title(f"error against the reference: {reference}", fontsize=8)
    axes[2].set_xlabel("tanh steepness C [s/m]")
    for ax in axes:
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(fontsize=7)
    axes[0].set_title("C study (seed §4.3): a steeper tanh creeps less but costs ∝ C",
                      fontsize=9)
    return fig
