"""The seed's study: its §3.4 comparison criteria (`compare`) and all its figures (`reproduce`).

`compare` runs the seed's treatments -- the regularized (tanh) and the switch (Karnopp) model --
and the exact event-driven one on one case and tabulates the seed's §3.4 criteria:

* physical representation: stick fraction, stick spans, zero-velocity time, creep while stuck;
* stability: the change of the results when ``rtol`` is loosened and tightened (x100, /100),
  and the spread of step sizes (the seed's Fig. 4 stiffness indicator);
* computation: wall time of the compiled solve, steps, rejections, RHS evaluations, events;
* predictive power: max |y| and |Ff| and their differences from the switch model (the seed's
  "< 10 %" claim of §5.3);
* error against Exact, which the seed could not show.

`reproduce` writes the seed's Figures 2-8, its η (§4.2) and C (§4.3) studies, and a report
(Markdown, and self-contained HTML with the figures embedded) with every table. Every output
file is documented in ``docs/study.md``.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ModelError, check_finite, check_positive
from .excitation import Harmonic
from .friction import Exact, Karnopp, Regularized
from .model.presets import seed_2dof
from .simulate import simulate

#: The seed's Fig. 2-6 case (§4.2): omega = 5 rad/s, A = 20 mm, eta = 1e-6 m/s, C = 9000 s/m.
SEED_CASE = {"amplitude": 0.02, "omega": 5.0, "t_end": 10.0, "eta": 1e-6, "C": 9000.0}
ETA_STUDY = (1e-4, 1e-5, 1e-6)
C_STUDY = (900.0, 3000.0, 9000.0, 30000.0, 90000.0)


# -- metrics ---------------------------------------------------------------------------------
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
    fr, fref = np.max(np.abs(res.Ff), axis=0), np.max(np.abs(ref.Ff), axis=0)
    return {
        "y_rel": dy / np.where(ymax > 0, ymax, 1.0),
        "vrel_abs": dv,
        "stick_fraction_pp": (res.stick_fraction() - ref.stick_fraction()) * 100.0,
        "max_Ff_rel": (fr - fref) / np.where(fref > 0, fref, 1.0),
    }


def _median_wall(system, exc, tr, kw, repeat: int, min_time_s: float = 0.0) -> float:
    """Median wall time of ``repeat`` compiled solves -- more (up to 20) while they add up to
    less than ``min_time_s`` -- recorded as in the Fig. 8 sweep (``record=False``)."""
    kw = dict(kw, record=False, raise_on_failure=False)
    walls: list[float] = []
    while len(walls) < repeat or (sum(walls) < min_time_s and len(walls) < 20):
        walls.append(simulate(system, exc, tr, **kw).stats.wall_time_s)
    return float(np.median(walls))


def exact_available() -> bool:
    """True when the `Exact` treatment is implemented in this installation."""
    from .sweep import exact_available as avail

    return avail()


def _treatment(name: str, C: float, eta: float):
    return {"tanh": lambda: Regularized(C), "karnopp": lambda: Karnopp(eta),
            "exact": Exact}[name]()


# -- compare ---------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Row:
    """One line of a comparison table: a criterion, a quantity, its unit, one value per
    treatment (float, int, str or None for "not applicable")."""

    criterion: str
    quantity: str
    unit: str
    values: tuple


@dataclass(frozen=True, eq=False)
class Comparison:
    """The seed's §3.4 criteria for several treatments on one case (see `compare`)."""

    case: dict
    treatments: tuple[str, ...]
    rows: tuple[Row, ...]
    notes: tuple[str, ...] = ()
    results: dict = field(default_factory=dict, repr=False)

    def _cells(self) -> tuple[list[str], list[list[str]]]:
        header = ["criterion", "quantity", "unit"] + [_TREATMENT_HEAD.get(t, t)
                                                       for t in self.treatments]
        body = [[r.criterion, r.quantity, r.unit] + [_fmt(v) for v in r.values]
                for r in self.rows]
        return header, body

    def title(self) -> str:
        c = self.case
        return (f"Seed §3.4 criteria: omega = {c['omega']:g} rad/s, A = {c['amplitude'] * 1e3:g} "
                f"mm, t = 0-{c['t_end']:g} s, {c['integrator'].upper()} rtol {c['rtol']:g} "
                f"atol {c['atol']:g}, C = {c['C']:g} s/m, eta = {c['eta']:g} m/s")

    def to_text(self) -> str:
        """A plain-text table (what ``stickslip compare`` prints)."""
        header, body = self._cells()
        widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
        line = lambda cells: "  ".join(  # noqa: E731
            c.ljust(w) if i < 3 else c.rjust(w) for i, (c, w) in enumerate(zip(cells, widths)))
        out = [self.title(), line(header), "  ".join("-" * w for w in widths)]
        last = None
        for r, cells in zip(self.rows, body):
            if last is not None and r.criterion != last:
                out.append("")
            out.append(line(cells if r.criterion != last else [""] + cells[1:]))
            last = r.criterion
        out += [""] + [f"note: {n}" for n in self.notes]
        return "\n".join(out)

    def to_markdown(self) -> str:
        header, body = self._cells()
        return _md_table(header, body) + "".join(f"\n\n*{n}*" for n in self.notes)

    def to_dict(self) -> dict:
        return {"case": self.case, "treatments": list(self.treatments),
                "rows": [{"criterion": r.criterion, "quantity": r.quantity, "unit": r.unit,
                          "values": dict(zip(self.treatments, [_jsonable(v) for v in r.values]))}
                         for r in self.rows],
                "notes": list(self.notes)}

    def to_dataframe(self):
        import pandas as pd

        header, _ = self._cells()
        return pd.DataFrame([[r.criterion, r.quantity, r.unit, *r.values] for r in self.rows],
                            columns=["criterion", "quantity", "unit", *self.treatments])


_TREATMENT_HEAD = {"tanh": "tanh", "karnopp": "Karnopp", "exact": "Exact"}


def compare(
    amplitude: float = SEED_CASE["amplitude"],
    omega: float = SEED_CASE["omega"],
    *,
    t_end: float = SEED_CASE["t_end"],
    treatments: Sequence[str] = ("tanh", "karnopp", "exact"),
    system=None,
    C: float = SEED_CASE["C"],
    eta: float = SEED_CASE["eta"],
    rtol: float = 1e-8,
    atol: float = 1e-6,
    integrator: str = "rk23",
    rtol_factor: float = 100.0,
    repeat: int = 5,
    v_zero: float = 1e-6,
    max_steps: int = 10_000_000,
) -> Comparison:
    """Both seed treatments (and Exact) on one case, scored by the seed's §3.4 criteria.

    Parameters
    ----------
    amplitude, omega, t_end
        The case: track ``x = A sin(omega t)`` (m, rad/s), from rest over ``0 .. t_end`` s
        (default: the seed's Fig. 2-6 case, 20 mm at 5 rad/s over 10 s).
    treatments : sequence of {"tanh", "karnopp", "exact"}
        ``"exact"`` is left out, with a note, where it is not available.
    system : System, optional
        Default `seed_2dof()`.
    C, eta
        `Regularized(C)` steepness (s/m) and `Karnopp(eta)` band (m/s).
    rtol, atol, integrator, max_steps
        Solver settings of the runs (the seed: RK23 at rtol 1e-8).
    rtol_factor : float
        Stability criterion: each treatment is rerun at ``rtol * rtol_factor`` and
        ``rtol / rtol_factor``; the table gives the change of the results.
    repeat : int
        Wall time: median of this many compiled solves.
    v_zero : float
        Threshold (m/s) of the "zero-velocity time" criterion.

    Returns
    -------
    Comparison
        ``.to_text()``, ``.to_markdown()``, ``.to_dict()``, ``.to_dataframe()``; ``.results``
        holds the `Result` of every treatment at ``rtol``.

    Examples
    --------
    >>> from stickslip.study import compare
    >>> print(compare(0.02, 5.0, t_end=2.0, treatments=["tanh", "karnopp"]).to_text())  # doctest: +SKIP
    """
    amplitude = check_finite("amplitude", amplitude, "the track amplitude A in m")
    exc = Harmonic(amplitude, omega)
    t_end = check_positive("t_end", t_end, "the end time in s")
    rtol_factor = check_positive("rtol_factor", rtol_factor, "the factor by which rtol is "
                                 "loosened and tightened")
    if rtol_factor <= 1:
        raise ModelError(f"`rtol_factor` ({rtol_factor!r}) must be > 1.")
    v_zero = check_positive("v_zero", v_zero, "the zero-velocity threshold in m/s")
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ModelError(f"`repeat` ({repeat!r}) must be a positive integer.")
    if isinstance(treatments, str):
        treatments = [t.strip() for t in treatments.split(",")]
    treatments = list(dict.fromkeys(treatments))
    for t in treatments:
        if t not in ("tanh", "karnopp", "exact"):
            raise ModelError(f"`treatments` holds {t!r}: choose from tanh, karnopp, exact.")
    notes: list[str] = []
    if "exact" in treatments and not exact_available():
        treatments.remove("exact")
        notes.append("Exact is not available in this installation: its column and the errors "
                     "against it are left out.")
    if not treatments:
        raise ModelError("`treatments` is empty.")
    system = seed_2dof() if system is None else system
    trs = {t: _treatment(t, C, eta) for t in treatments}
    kw = dict(t_span=t_end, rtol=rtol, atol=atol, integrator=integrator, max_steps=max_steps)

    res = {t: simulate(system, exc, tr, raise_on_failure=False, **kw) for t, tr in trs.items()}
    loose = {t: simulate(system, exc, tr, raise_on_failure=False,
                         **dict(kw, rtol=rtol * rtol_factor)) for t, tr in trs.items()}
    tight = {t: simulate(system, exc, tr, raise_on_failure=False,
                         **dict(kw, rtol=rtol / rtol_factor)) for t, tr in trs.items()}
    wall = {t: _median_wall(system, exc, tr, kw, repeat) for t, tr in trs.items()}
    met = {t: stick_metrics(r, v_zero) for t, r in res.items()}
    ref = res.get("exact")
    ref_ok = ref is not None and ref.stats.success
    if ref is not None and not ref_ok:
        notes.append(f"Exact stopped early ({ref.stats.status}): no errors against it.")
    for t, r in res.items():
        if not r.stats.success:
            notes.append(f"{t} stopped early: {r.stats.status} at t = {r.t[-1]:.6g} s.")

    T = list(res)
    el = system.friction_names
    dofs = system.dof_names
    rows: list[Row] = []
    add = lambda crit, q, unit, vals: rows.append(Row(crit, q, unit, tuple(vals)))  # noqa: E731

    c = "stick phases captured"
    for j, nm in enumerate(el):
        add(c, f"stick fraction, {nm}", "%", [met[t]["stick_fraction"][j] * 100 for t in T])
    for j, nm in enumerate(el):
        add(c, f"stick spans, {nm}", "1", [int(met[t]["n_stick_spans"][j]) for t in T])
    for j, nm in enumerate(el):
        add(c, f"zero-velocity time |vrel| < {v_zero:g} m/s, {nm}", "%",
            [met[t]["zero_velocity_fraction"][j] * 100 for t in T])
    for j, nm in enumerate(el):
        add(c, f"max |vrel| while stuck (creep), {nm}", "m/s",
            [met[t]["creep"][j] for t in T])

    c = "stability vs tolerance"
    for lab, other, r2 in (("looser", rtol * rtol_factor, loose), ("tighter", rtol / rtol_factor,
                                                                     tight)):
        errs = {t: trajectory_error(r2[t], res[t]) if r2[t].stats.success else None for t in T}
        for i, nm in enumerate(dofs):
            add(c, f"max |Δ{nm}| / max |{nm}|, rtol {other:g} vs {rtol:g}", "%",
                [errs[t]["y_rel"][i] * 100 if errs[t] else None for t in T])
        add(c, f"max Δ stick fraction, rtol {other:g} vs {rtol:g}", "pp",
            [float(np.max(np.abs(errs[t]["stick_fraction_pp"]))) if errs[t] else None
             for t in T])
        add(c, f"RHS evaluations at rtol {other:g}", "1",
            [r2[t].stats.nfev if r2[t].stats.success else r2[t].stats.status for t in T])
    from .plotting import slip_stick_step_ratio

    add(c, "max slip step / min stick step (seed Fig. 4: ~100 tanh, ~10 switch)", "1",
        [slip_stick_step_ratio(res[t]) if t != "exact" else None for t in T])

    c = "computation"
    add(c, f"wall time of the compiled solve (median of {repeat})", "ms",
        [wall[t] * 1e3 for t in T])
    add(c, "accepted steps", "1", [res[t].stats.n_steps for t in T])
    add(c, "rejected steps", "1", [res[t].stats.n_rejected for t in T])
    add(c, "RHS evaluations", "1", [res[t].stats.nfev for t in T])
    add(c, "events (mode switches located)", "1", [res[t].stats.n_events for t in T])
    add(c, "status", "", [res[t].stats.status for t in T])

    c = "predictive power"
    ymax = {t: np.max(np.abs(res[t].q), axis=0) for t in T}
    fmax = {t: np.max(np.abs(res[t].Ff), axis=0) for t in T}
    for i, nm in enumerate(dofs):
        add(c, f"max |{nm}|", "mm", [ymax[t][i] * 1e3 for t in T])
    for j, nm in enumerate(el):
        add(c, f"max |Ff|, {nm}", "N", [fmax[t][j] for t in T])
    if "karnopp" in T:
        for i, nm in enumerate(dofs):
            add(c, f"max |{nm}|: difference from Karnopp (seed: < 10 %)", "%",
                [(ymax[t][i] / ymax["karnopp"][i] - 1) * 100 for t in T])
        for j, nm in enumerate(el):
            add(c, f"max |Ff|, {nm}: difference from Karnopp (seed: < 10 %)", "%",
                [(fmax[t][j] / fmax["karnopp"][j] - 1) * 100 for t in T])

    if ref_ok:
        c = "error against Exact"
        errs = {t: trajectory_error(res[t], ref) for t in T}
        for i, nm in enumerate(dofs):
            add(c, f"max |{nm} - {nm}_exact| / max |{nm}_exact|", "%",
                [errs[t]["y_rel"][i] * 100 for t in T])
        for j, nm in enumerate(el):
            add(c, f"max |vrel - vrel_exact|, {nm}", "m/s", [errs[t]["vrel_abs"][j] for t in T])
        for j, nm in enumerate(el):
            add(c, f"stick fraction - exact, {nm}", "pp",
                [errs[t]["stick_fraction_pp"][j] for t in T])
        for j, nm in enumerate(el):
            add(c, f"max |Ff| vs exact, {nm}", "%", [errs[t]["max_Ff_rel"][j] * 100 for t in T])

    notes.append("Stuck means mode 0: Karnopp |vrel| < eta; tanh |Ff| < 0.99 FslipMax (the "
                 "seed's reading of its Fig. 4); Exact vrel = 0. Quantities are over the whole "
                 "run (transient included); errors are measured on the reference's rows, the "
                 "other run linearly interpolated.")
    case = {"amplitude": amplitude, "omega": float(omega), "t_end": t_end, "C": float(C),
            "eta": float(eta), "rtol": float(rtol), "atol": float(atol),
            "integrator": integrator, "rtol_factor": rtol_factor, "repeat": repeat,
            "v_zero": v_zero}
    return Comparison(case=case, treatments=tuple(T), rows=tuple(rows), notes=tuple(notes),
                      results=res)


# -- formatting ------------------------------------------------------------------------------
def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, str):
        return v
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int | np.integer):
        return f"{int(v):d}"
    v = float(v)
    if math.isnan(v):
        return "n/a"
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e5:
        return f"{v:.4g}" if a < 1000 else f"{v:.0f}"
    return f"{v:.3g}"


def _jsonable(v):
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating | float):
        return None if math.isnan(float(v)) else float(v)
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.tolist()]
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    return v


def _md_table(header, body) -> str:
    esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    lines = ["| " + " | ".join(esc(h) for h in header) + " |",
             "|" + "|".join("---" if i < 3 else "---:" for i in range(len(header))) + "|"]
    lines += ["| " + " | ".join(esc(c) for c in row) + " |" for row in body]
    return "\n".join(lines)


# -- reproduce -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Reproduction:
    """What `reproduce` wrote: ``files`` (name -> path), the seed-case `Comparison`, the
    Fig. 8 sweep dataset, and the wall time of the whole job."""

    out: Path
    files: dict
    comparison: Comparison
    fig8: Any
    elapsed_s: float
    timings: dict

    def summary(self) -> str:
        return (f"wrote {len(self.files)} files to {self.out} in {self.elapsed_s:.1f} s "
                f"(report: {self.files['report.html'].name}, {self.files['report.md'].name})")


class _Doc:
    """A report as blocks, rendered to Markdown and to self-contained HTML."""

    def __init__(self):
        self.blocks: list[tuple] = []

    def h(self, level, text):
        self.blocks.append(("h", level, text))

    def p(self, text):
        self.blocks.append(("p", text))

    def ul(self, items):
        self.blocks.append(("ul", list(items)))

    def table(self, header, body, caption=None):
        self.blocks.append(("table", header, body, caption))

    def fig(self, path: Path, caption):
        self.blocks.append(("fig", path, caption))

    def markdown(self) -> str:
        out = []
        for b in self.blocks:
            if b[0] == "h":
                out.append("#" * b[1] + " " + b[2])
            elif b[0] == "p":
                out.append(b[1])
            elif b[0] == "ul":
                out.append("\n".join(f"- {x}" for x in b[1]))
            elif b[0] == "table":
                if b[3]:
                    out.append(f"**{b[3]}**")
                out.append(_md_table(b[1], b[2]))
            else:
                out.append(f"![{b[2]}]({b[1].name})\n\n*{b[2]}*")
        return "\n\n".join(out) + "\n"

    def html(self, title: str, base: Path) -> str:
        e = html.escape
        out = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{e(title)}"
               "</title><style>body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em "
               "auto;padding:0 1em;line-height:1.45}table{border-collapse:collapse;margin:1em 0;"
               "font-size:0.86em}td,th{border:1px solid #bbb;padding:3px 7px}td.n{text-align:"
               "right;font-variant-numeric:tabular-nums}th{background:#eee}figure{margin:1.5em 0}"
               "img{max-width:100%}figcaption{font-style:italic;font-size:0.92em}code{background:"
               "#f3f3f3;padding:0 3px}</style></head><body>"]
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"<h{b[1]}>{_inline(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                out.append(f"<p>{_inline(b[1])}</p>")
            elif b[0] == "ul":
                out.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in b[1]) + "</ul>")
            elif b[0] == "table":
                cap = f"<caption><b>{_inline(b[3])}</b></caption>" if b[3] else ""
                head = "".join(f"<th>{e(str(h))}</th>" for h in b[1])
                rows = "".join(
                    "<tr>" + "".join(
                        f"<td class='n'>{e(str(c))}</td>" if i >= 3 or _numeric(c)
                        else f"<td>{e(str(c))}</td>" for i, c in enumerate(r)) + "</tr>"
                    for r in b[2])
                out.append(f"<table>{cap}<tr>{head}</tr>{rows}</table>")
            else:
                data = base64.b64encode((Path(base) / b[1]).read_bytes()).decode("ascii")
                out.append(f"<figure><img alt='{e(b[2])}' src='data:image/png;base64,{data}'>"
                           f"<figcaption>{_inline(b[2])} (<code>{e(b[1].name)}</code>)"
                           "</figcaption></figure>")
        out.append("</body></html>")
        return "\n".join(out)


def _numeric(c) -> bool:
    try:
        float(str(c).replace("%", ""))
        return True
    except ValueError:
        return False


def _inline(text: str) -> str:
    """Escape, then render the Markdown subset used in the report (`code`, **bold**)."""
    import re

    s = html.escape(text)
    s = re.sub(r"`([^`]+)`", r"<code>\1</code>", s)
    return re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", s)


def reproduce(
    out,
    *,
    n_omega: int = 500,
    n_omega_study: int = 40,
    engine=None,
    timing_workers: int = 1,
    progress: bool = True,
    min_time_s: float = 0.01,
    resume: bool = True,
) -> Reproduction:
    """Reproduce the seed's study: Figures 2-8, the η and C studies, and a report.

    Parameters
    ----------
    out : path
        Output directory (created if missing). See ``docs/study.md`` for every file.
    n_omega : int
        Frequencies of the Fig. 8 sweep, log-spaced in 1-100 rad/s (the seed: 500).
    n_omega_study : int
        Frequencies of the η-study sweep (``min(n_omega, n_omega_study)``).
    engine : Processes or Dask, optional
        Where the η-study sweep runs (default: local processes, all cores).
    timing_workers : int
        Local processes of the Fig. 8 timing sweep (default 1). One process gives the most
        faithful wall times: on this project's 2-vCPU machine, two concurrent workers made the
        95th percentile of the time per RHS evaluation 2.2x (tanh) to 2.6x (Karnopp) its
        median, against 1.1x in one process, for a 1.5x faster sweep.
    progress : bool
        Progress bars on stderr.
    min_time_s : float
        Fig. 8 timing: each point is solved again (up to 20 times) until its timed solves add
        up to this (s); its wall time is their median. Keeps the ratio of cheap points honest.
    resume : bool
        Reuse sweep points already journaled in ``out`` (default).

    Returns
    -------
    Reproduction
    """
    from . import plotting as P
    from .sweep import Processes, omega_grid, sweep

    tic = time.perf_counter()
    outdir = Path(out)
    if outdir.exists() and not outdir.is_dir():
        raise ModelError(f"`out` ({str(out)!r}) is a file: give a directory.")
    outdir.mkdir(parents=True, exist_ok=True)
    if not os.access(outdir, os.W_OK):
        raise ModelError(f"`out` ({str(out)!r}) is not writable: choose another directory.")
    if isinstance(n_omega, bool) or not isinstance(n_omega, int) or n_omega < 2:
        raise ModelError(f"`n_omega` ({n_omega!r}) must be an integer >= 2.")
    if isinstance(timing_workers, bool) or not isinstance(timing_workers, int) \
            or timing_workers < 1:
        raise ModelError(f"`timing_workers` ({timing_workers!r}) must be a positive integer.")
    if isinstance(n_omega_study, bool) or not isinstance(n_omega_study, int) or n_omega_study < 2:
        raise ModelError(f"`n_omega_study` ({n_omega_study!r}) must be an integer >= 2.")
    engine = Processes() if engine is None else engine
    has_exact = exact_available()
    files: dict[str, Path] = {}
    timings: dict[str, float] = {}

    def save(fig, name):
        p = outdir / name
        P.save_png(fig, p)
        files[name] = p

    def lap(name, t0):
        timings[name] = time.perf_counter() - t0
        return time.perf_counter()

    t0 = time.perf_counter()
    system = seed_2dof()
    sc = SEED_CASE
    cmp_ = compare(sc["amplitude"], sc["omega"], t_end=sc["t_end"], C=sc["C"], eta=sc["eta"],
                   system=system)
    rt, rk = cmp_.results["tanh"], cmp_.results["karnopp"]
    rx = cmp_.results.get("exact")
    t0 = lap("seed case: compare (3 treatments x 3 tolerances)", t0)

    win = (8.0, 10.0)
    save(P.fig2_velocities(rk, t_window=win), "fig2_velocities.png")
    save(P.fig3_friction_forces(rt, rk, t_window=win), "fig3_friction_forces.png")
    save(P.fig4_step_size(rt, rk, t_window=win), "fig4_step_size.png")
    save(P.fig5_relative_velocities(rt, rk, t_window=win), "fig5_relative_velocities.png")
    save(P.fig5_relative_velocities(rt, rk, t_window=win, zoom=50.0, res_exact=rx),
         "fig6_relative_velocities_x50.png")
    save(P.fig7_friction_laws(system, C=sc["C"], eta=sc["eta"], res_tanh=rt, res_karnopp=rk),
         "fig7_friction_laws.png")
    t0 = lap("figures 2-7", t0)

    # Fig. 8: both treatments, the same compiled RK23 at the same tolerances, timed the same
    # way (Stats.wall_time_s, record=False, median of repeated solves for the cheap points)
    om = omega_grid(1.0, 100.0, n_omega)
    ds8 = sweep(om, (0.002, 0.02), ("tanh", "karnopp"), t_end=sc["t_end"], C=sc["C"],
                eta=sc["eta"], record=False, min_time_s=min_time_s,
                engine=Processes(timing_workers), out=outdir / "fig8_sweep.nc", resume=resume,
                progress=progress)
    files["fig8_sweep.nc"] = outdir / "fig8_sweep.nc"
    t0 = lap(f"Fig. 8 sweep ({ds8.attrs['n_points']} points, "
             f"{ds8.attrs['n_computed']} computed)", t0)

    # η study (§4.2): Karnopp over a coarser grid for each η, with every metric
    om_s = omega_grid(1.0, 100.0, min(n_omega, n_omega_study))
    dse = sweep(om_s, (0.002, 0.02), ("karnopp",), params={"eta": list(ETA_STUDY)},
                t_end=sc["t_end"], record=True, engine=engine, out=outdir / "eta_study.nc",
                resume=resume, progress=progress)
    files["eta_study.nc"] = outdir / "eta_study.nc"
    t0 = lap(f"η-study sweep ({dse.attrs['n_points']} points)", t0)
    save(P.fig8_time_ratio(ds8, stick=dse), "fig8_time_ratio.png")
    save(P.fig_eta_study(dse), "fig_eta_study.png")
    t0 = lap("figures 8 and η", t0)

    # the η and C studies at single cases, with errors against the reference
    cases = {"seed case: A = 20 mm, ω = 5 rad/s": (0.02, 5.0),
             "long stick: A = 2 mm, ω = 2 rad/s": (0.002, 2.0)}
    refs, ref_label = {}, ""
    for name, (A, w) in cases.items():
        if has_exact:
            refs[name] = simulate(system, Harmonic(A, w), Exact(), t_span=sc["t_end"],
                                  raise_on_failure=False)
            ref_label = "Exact"
        else:
            refs[name] = simulate(system, Harmonic(A, w), Karnopp(1e-6), t_span=sc["t_end"],
                                  rtol=1e-10, raise_on_failure=False)
            ref_label = "Karnopp η = 1e-6 m/s at rtol 1e-10 (Exact not available)"
    eta_rows, c_rows = [], []
    for name, (A, w) in cases.items():
        exc = Harmonic(A, w)
        ref = refs[name]
        for eta in ETA_STUDY:
            r = simulate(system, exc, Karnopp(eta), t_span=sc["t_end"], raise_on_failure=False)
            e = trajectory_error(r, ref) if ref.stats.success else None
            eta_rows.append(_study_row(name, "eta", eta, r, e, system, exc, Karnopp(eta)))
        for C in C_STUDY:
            r = simulate(system, exc, Regularized(C), t_span=sc["t_end"], raise_on_failure=False)
            e = trajectory_error(r, ref) if ref.stats.success else None
            c_rows.append(_study_row(name, "C", C, r, e, system, exc, Regularized(C)))
    save(P.fig_C_study(c_rows, ref_label), "fig_C_study.png")
    t0 = lap("η and C studies at two cases", t0)

    # the report
    summary8 = _fig8_summary(ds8)
    doc = _report(cmp_, ds8, dse, summary8, eta_rows, c_rows, ref_label, has_exact, timings,
                  engine, n_omega, timing_workers)
    elapsed = time.perf_counter() - tic
    doc.p(f"The whole job took {elapsed:.1f} s of wall time on this machine "
          f"({platform.processor() or platform.machine()}, {os.cpu_count()} CPUs).")
    from .io import atomic_write

    with atomic_write(outdir / "report.md") as tmp:
        Path(tmp).write_text(doc.markdown(), encoding="utf-8")
    files["report.md"] = outdir / "report.md"
    with atomic_write(outdir / "report.html") as tmp:
        Path(tmp).write_text(doc.html("stickslip: reproduction of Oprea et al. 2025", outdir),
                             encoding="utf-8")
    files["report.html"] = outdir / "report.html"
    study = {"comparison": cmp_.to_dict(), "fig8_summary": summary8, "eta_study": eta_rows,
             "C_study": c_rows, "reference": ref_label, "timings_s": timings,
             "elapsed_s": elapsed}
    with atomic_write(outdir / "study.json") as tmp:
        Path(tmp).write_text(json.dumps(_jsonable(study), indent=2), encoding="utf-8")
    files["study.json"] = outdir / "study.json"
    return Reproduction(out=outdir, files=files, comparison=cmp_, fig8=ds8,
                        elapsed_s=time.perf_counter() - tic, timings=timings)


def _study_row(case, pname, pval, r, err, system, exc, tr) -> dict:
    met = stick_metrics(r)
    return {
        "case": case, pname: pval, "status": r.stats.status, "nfev": r.stats.nfev,
        "n_steps": r.stats.n_steps,
        "wall_time_s": _median_wall(system, exc, tr, dict(t_span=r.t[-1] - r.t[0]), 1,
                                    min_time_s=0.01),
        "stick_fraction": float(met["stick_fraction"][0]),
        "stick_fraction_secondary": float(met["stick_fraction"][-1]),
        "creep": float(np.nanmax(met["creep"])) if np.any(np.isfinite(met["creep"])) else 0.0,
        "max_abs_y2": float(np.max(np.abs(r.q[:, -1]))),
        "max_abs_Ff1": float(np.max(np.abs(r.Ff[:, 0]))),
        "error": float(np.max(err["y_rel"])) if err is not None else math.nan,
        "vrel_error": float(np.max(err["vrel_abs"])) if err is not None else math.nan,
        "stick_pp": float(np.max(np.abs(err["stick_fraction_pp"]))) if err is not None
        else math.nan,
    }


def _fig8_summary(ds) -> list[dict]:
    out = []
    t_, k_ = ds.sel(treatment="tanh"), ds.sel(treatment="karnopp")
    for A in ds.amplitude.values:
        tr = (t_.wall_time_s / k_.wall_time_s).sel(amplitude=A).values
        nr = (t_.nfev / k_.nfev).sel(amplitude=A).values.astype(float)
        ok = ((t_.status == "success") & (k_.status == "success")).sel(amplitude=A).values
        om = ds.omega.values
        row = {"amplitude_m": float(A), "n_failed": int((~ok).sum()),
               "time_ratio_min": float(np.nanmin(tr[ok])), "time_ratio_median":
               float(np.nanmedian(tr[ok])), "time_ratio_max": float(np.nanmax(tr[ok])),
               "nfev_ratio_min": float(np.nanmin(nr[ok])), "nfev_ratio_median":
               float(np.nanmedian(nr[ok])), "nfev_ratio_max": float(np.nanmax(nr[ok])),
               "at": []}
        for w in (1, 2, 5, 10, 20, 50, 100):
            i = int(np.argmin(np.abs(np.log(om / w))))
            row["at"].append({"omega": float(om[i]), "time_ratio": float(tr[i]),
                              "nfev_ratio": float(nr[i])})
        lo, hi = om <= 2, om >= 20
        row["nfev_ratio_min_omega_le_2"] = float(np.nanmin(nr[lo])) if lo.any() else math.nan
        row["nfev_ratio_max_omega_ge_20"] = float(np.nanmax(nr[hi])) if hi.any() else math.nan
        out.append(row)
    return out


def _report(cmp_, ds8, dse, summary8, eta_rows, c_rows, ref_label, has_exact, timings,
            engine, n_omega, timing_workers) -> _Doc:
    from .sweep import Processes

    import numba
    import scipy

    d = _Doc()
    d.h(1, "stickslip: reproduction of Oprea et al. (2025)")
    d.p("Oprea, Tudorache, Spiroiu, Arsene, Craciun, *Comparative Study of Continuous Versus "
        "Discontinuous Numerical Models for Railway Vehicles Suspensions with Dry Friction*, "
        "Appl. Sci. 2025, 15, 11769. The seed's 2-DOF bogie + half-carbody model (Table 1: "
        "m1 = 3000 kg, m2 = 10 000 kg, k1 = k2 = 2.5 kN/mm, FsMax = 5000 N) on a track "
        "x = A sin(ωt), from rest, integrated by stickslip's compiled RK23 "
        "(Bogacki-Shampine, as MATLAB's ode23) at rtol 1e-8, atol 1e-6, under the seed's "
        "regularized model (tanh, C = 9000 s/m), its switch model (Karnopp, η = 1e-6 m/s, "
        "with the consistent stick forces) and, where available, the exact event-driven "
        "Coulomb model the seed could not afford.")
    d.p(f"Software: stickslip {_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"numba {numba.__version__}, Python {platform.python_version()}; Fig. 8 timing sweep "
        f"on {Processes(timing_workers).describe()}, η-study sweep on {engine.describe()}.")

    d.h(2, "1. The seed's comparison criteria (§3.4) at its Fig. 2-6 case")
    header, body = cmp_._cells()
    d.table(header, body, cmp_.title())
    d.ul(cmp_.notes)

    d.h(2, "2. Time histories (seed Figs. 2-6), ω = 5 rad/s, A = 20 mm, t = 8-10 s")
    d.fig(Path("fig2_velocities.png"), "Fig. 2 - absolute velocities v1 (bogie), v2 "
          "(carbody), track velocity x' (black) and relative velocities (dotted) of the switch "
          "model; shaded spans: a stage is stuck")
    d.fig(Path("fig3_friction_forces.png"), "Fig. 3 - friction forces, regularized "
          "(continuous) and switch model (dotted)")
    d.fig(Path("fig4_step_size.png"), "Fig. 4 - accepted step size vs time with the friction "
          "forces, regularized (top) and switch model (bottom)")
    d.fig(Path("fig5_relative_velocities.png"), "Fig. 5 - relative velocities of both "
          "treatments")
    d.fig(Path("fig6_relative_velocities_x50.png"), "Fig. 6 - the same, vertical scale x50 "
          "(exact solution dashed where available)")
    d.fig(Path("fig7_friction_laws.png"), "Fig. 7 - the two friction laws Ff(vrel), with the "
          "(vrel, Ff) pairs of the two runs")

    d.h(2, f"3. Cost over frequency (seed Fig. 8), {n_omega} log-spaced ω in 1-100 rad/s")
    d.fig(Path("fig8_time_ratio.png"), "Fig. 8 - time ratio (tanh / Karnopp wall time of the "
          "compiled solve), RHS-evaluation ratio, and the Karnopp stick time that explains them")
    d.p("Timing: each point's ratio is the wall time of the regularized run over that of the "
        "switch run, both the same compiled RK23 at the same tolerances, measured the same way "
        f"(`Stats.wall_time_s`: the compiled solve only), each the median of repeated solves "
        f"until {ds8.attrs.get('min_time_s', 0):g} s of timed solve had accumulated "
        f"(n_timed in fig8_sweep.nc), runs recorded without step history (record=False), the two "
        "treatments of one (A, ω) back to back, in "
        f"{Processes(timing_workers).describe()} (concurrent workers on shared cores inflate "
        "the tails of the timings). Wall times depend on the machine and its load; the "
        "RHS-evaluation ratio does not.")
    head = ["A [mm]", "failed points", "time ratio min", "median", "max", "nfev ratio min",
            "median", "max", "min nfev ratio, ω ≤ 2", "max nfev ratio, ω ≥ 20"]
    body = [[_fmt(r["amplitude_m"] * 1e3), str(r["n_failed"]), _fmt(r["time_ratio_min"]),
             _fmt(r["time_ratio_median"]), _fmt(r["time_ratio_max"]),
             _fmt(r["nfev_ratio_min"]), _fmt(r["nfev_ratio_median"]),
             _fmt(r["nfev_ratio_max"]), _fmt(r["nfev_ratio_min_omega_le_2"]),
             _fmt(r["nfev_ratio_max_omega_ge_20"])] for r in summary8]
    d.table(head, body, "Fig. 8 in numbers (ratios tanh / Karnopp)")
    head = ["A [mm]"] + [f"ω = {a['omega']:.3g}" for a in summary8[0]["at"]]
    body = []
    for r in summary8:
        body.append([_fmt(r["amplitude_m"] * 1e3) + " (time)"]
                    + [_fmt(a["time_ratio"]) for a in r["at"]])
        body.append([_fmt(r["amplitude_m"] * 1e3) + " (nfev)"]
                    + [_fmt(a["nfev_ratio"]) for a in r["at"]])
    d.table(head, body, "Ratios at selected frequencies (nearest grid point, rad/s)")

    d.h(2, "4. The η study (seed §4.2)")
    d.fig(Path("fig_eta_study.png"), "η study - Karnopp RHS evaluations, stick time and "
          "max |y2| vs ω for η = 1e-4, 1e-5, 1e-6 m/s")
    d.table(_study_head("η [m/s]"), [_row_cells(r, "eta") for r in eta_rows],
            f"Karnopp for each η (reference: {ref_label})")

    d.h(2, "5. The C study (seed §4.3)")
    d.fig(Path("fig_C_study.png"), "C study - tanh RHS evaluations, creep while 'stuck' and "
          f"error against the reference ({ref_label}) vs C")
    d.table(_study_head("C [s/m]"), [_row_cells(r, "C") for r in c_rows],
            f"tanh for each C (reference: {ref_label})")

    d.h(2, "6. What the seed could not show: errors against the exact solution")
    if has_exact:
        d.p("The exact model (set-valued Coulomb friction, event-driven, matrix-exponential "
            "propagation between events) is the reference; the error rows of the table in "
            "section 1 and the last columns of the η and C tables are measured against it.")
        er = [r for r in cmp_.rows if r.criterion == "error against Exact"]
        d.table(["criterion", "quantity", "unit"] + [_TREATMENT_HEAD.get(t, t)
                                                      for t in cmp_.treatments],
                [[r.criterion, r.quantity, r.unit] + [_fmt(v) for v in r.values] for r in er],
                "Seed case: each treatment against Exact")
    else:
        d.p("Exact is not available in this installation; the η and C tables measure against "
            f"{ref_label} instead.")

    d.h(2, "7. Notes and deviations from the seed")
    d.ul([
        "Stick forces of the switch model are the consistent ones (the box problem over all "
        "stuck stages, DESIGN.md §2); the seed's printed Eq. (8)-(10) differ where a stage "
        "sticks while the other slips (see `stickslip.friction`).",
        "The seed ran MATLAB ode23; stickslip runs its own compiled Bogacki-Shampine pair with "
        "scipy's step control, so absolute times differ from the seed's; the ratios are "
        "comparable in kind, and the RHS-evaluation ratio is machine-independent.",
        "A regularized element counts as stuck while |Ff| < 0.99 FslipMax (it never truly "
        "sticks: see its creep velocity).",
        "Without viscous damping, Coulomb friction cannot bound the response at the "
        "resonances once the stages slip: near 10.6 rad/s at A = 20 mm, max |y2| grows to "
        "tens of centimetres within the 10 s (see the η-study figure); the seed's 10 s runs "
        "include this growth.",
        "Timings of this run: " + "; ".join(f"{k}: {v:.1f} s" for k, v in timings.items()),
    ])
    return d


def _study_head(parameter: str) -> list[str]:
    """Column headers of the η and C study tables (``_row_cells`` fills the rows)."""
    return ["case", parameter, "status", "RHS evals", "wall [ms]", "stick primary [%]",
            "stick secondary [%]", "max |y2| [mm]", "max |Δy|/max|y| vs ref [%]",
            "max |Δvrel| vs ref [m/s]", "max |Δ stick| [pp]"]


def _row_cells(r, pname) -> list[str]:
    return [r["case"], _fmt(r[pname]), r["status"], str(r["nfev"]),
            _fmt(r["wall_time_s"] * 1e3), _fmt(r["stick_fraction"] * 100),
            _fmt(r["stick_fraction_secondary"] * 100), _fmt(r["max_abs_y2"] * 1e3),
            _fmt(r["error"] * 100), _fmt(r["vrel_error"]), _fmt(r["stick_pp"])]


def _version() -> str:
    from . import __version__

    return __version__
