"""The seed's §3.4 comparison criteria on one case: `compare`.

`compare` runs the seed's treatments -- the regularized (tanh) and the switch (Karnopp) model --
and the exact event-driven one on one case and tabulates the seed's §3.4 criteria:

* physical representation: stick fraction, stick spans, zero-velocity time, creep while stuck;
* stability: the change of the results when ``rtol`` is loosened and tightened (x100, /100),
  and the spread of step sizes (the seed's Fig. 4 stiffness indicator);
* computation: wall time of the compiled solve, steps, rejections, RHS evaluations, events;
* predictive power: max |y| and |Ff| and their differences from the switch model (the seed's
  "< 10 %" claim of §5.3);
* error against Exact, which the seed could not show.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError, check_finite, check_positive
from ..excitation import Harmonic
from ..metrics import max_abs, median_solve_time, slip_stick_step_ratio, stick_metrics
from ..metrics import trajectory_error
from ..model.presets import seed_2dof
from ..simulate import simulate
from ..treatments import make_treatment, treatment_class

#: The seed's Fig. 2-6 case (§4.2): omega = 5 rad/s, A = 20 mm, eta = 1e-6 m/s, C = 9000 s/m.
SEED_CASE = {"amplitude": 0.02, "omega": 5.0, "t_end": 10.0, "eta": 1e-6, "C": 9000.0}
#: the seed's published solver settings (MATLAB ode23, RelTol 1e-8, the default AbsTol 1e-6),
#: kept throughout its study (the library's default atol scales with the motion instead)
SEED_TOLERANCES = {"rtol": 1e-8, "atol": 1e-6}
ETA_STUDY = (1e-4, 1e-5, 1e-6)
C_STUDY = (900.0, 3000.0, 9000.0, 30000.0, 90000.0)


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

    def cells(self) -> tuple[list[str], list[list[str]]]:
        header = ["criterion", "quantity", "unit"] + [treatment_class(t).short
                                                       for t in self.treatments]
        body = [[r.criterion, r.quantity, r.unit] + [fmt(v) for v in r.values]
                for r in self.rows]
        return header, body

    def title(self) -> str:
        c = self.case
        return (f"Seed §3.4 criteria: omega = {c['omega']:g} rad/s, A = {c['amplitude'] * 1e3:g} "
                f"mm, t = 0-{c['t_end']:g} s, {c['integrator'].upper()} rtol {c['rtol']:g} "
                f"atol {c['atol']:g}, C = {c['C']:g} s/m, eta = {c['eta']:g} m/s")

    def to_text(self) -> str:
        """A plain-text table (what ``stickslip compare`` prints)."""
        header, body = self.cells()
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
        header, body = self.cells()
        return md_table(header, body) + "".join(f"\n\n*{n}*" for n in self.notes)

    def to_dict(self) -> dict:
        return {"case": self.case, "treatments": list(self.treatments),
                "rows": [{"criterion": r.criterion, "quantity": r.quantity, "unit": r.unit,
                          "values": dict(zip(self.treatments, [jsonable(v) for v in r.values]))}
                         for r in self.rows],
                "notes": list(self.notes)}

    def to_dataframe(self):
        import pandas as pd

        header, _ = self.cells()
        return pd.DataFrame([[r.criterion, r.quantity, r.unit, *r.values] for r in self.rows],
                            columns=["criterion", "quantity", "unit", *self.treatments])


def compare(
    amplitude: float = SEED_CASE["amplitude"],
    omega: float = SEED_CASE["omega"],
    *,
    t_end: float = SEED_CASE["t_end"],
    treatments: Sequence[str] = ("tanh", "karnopp", "exact"),
    system=None,
    C: float = SEED_CASE["C"],
    eta: float = SEED_CASE["eta"],
    rtol: float = SEED_TOLERANCES["rtol"],
    atol: float = SEED_TOLERANCES["atol"],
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
    >>> from stickslip.seed import compare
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
    treatments = [treatment_class(t, "treatments").name for t in treatments]
    notes: list[str] = []
    if not treatments:
        raise ModelError("`treatments` is empty.")
    system = seed_2dof() if system is None else system
    trs = {t: make_treatment(t, {"C": C, "eta": eta}) for t in treatments}
    kw = dict(t_span=t_end, rtol=rtol, atol=atol, integrator=integrator, max_steps=max_steps)

    res = {t: simulate(system, exc, tr, raise_on_failure=False, **kw) for t, tr in trs.items()}
    loose = {t: simulate(system, exc, tr, raise_on_failure=False,
                         **dict(kw, rtol=rtol * rtol_factor)) for t, tr in trs.items()}
    tight = {t: simulate(system, exc, tr, raise_on_failure=False,
                         **dict(kw, rtol=rtol / rtol_factor)) for t, tr in trs.items()}
    wall = {t: median_solve_time(lambda tr=tr: simulate(
        system, exc, tr, record=False, raise_on_failure=False, **kw).stats.wall_time_s,
        repeat)[0] for t, tr in trs.items()}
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
    ymax = {t: max_abs(res[t])[0] for t in T}
    fmax = {t: max_abs(res[t])[1] for t in T}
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
def fmt(v) -> str:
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


def jsonable(v):
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.floating | float):
        return None if math.isnan(float(v)) else float(v)
    if isinstance(v, np.ndarray):
        return [jsonable(x) for x in v.tolist()]
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [jsonable(x) for x in v]
    return v


def md_table(header, body) -> str:
    esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    lines = ["| " + " | ".join(esc(h) for h in header) + " |",
             "|" + "|".join("---" if i < 3 else "---:" for i in range(len(header))) + "|"]
    lines += ["| " + " | ".join(esc(c) for c in row) + " |" for row in body]
    return "\n".join(lines)


