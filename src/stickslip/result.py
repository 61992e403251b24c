"""`Result`: what a simulation returns -- time-major arrays, forces, modes, step sizes, counters.

Rows are the recorded instants: every accepted step for the Runge-Kutta treatments; the output
grid plus both sides of every event for `Exact`. Units are SI (m, m/s, N, s). Signs follow
``docs/design.md`` ("Conventions"): displacements up positive; ``vrel`` of an element is ``d/dt (z_P - z_Q)``; its
force is positive when it resists positive relative motion (``Ff = FsMax sign(vrel)`` while
slipping); ``mode`` is 0 while stuck and ``sign(vrel)`` while slipping.
"""

from __future__ import annotations

from dataclasses import InitVar, dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from .codes import EVENT_KINDS, EVENT_LIFT, STATUS_MESSAGES, status_name
from .treatments import treatment_values



@dataclass(frozen=True, slots=True)
class Stats:
    """Counters recorded by the kernel itself.

    ``wall_time_s`` is the time of the compiled solve only (no compilation, no Python set-up or
    post-processing), measured the same way for every treatment.
    """

    n_steps: int
    n_rejected: int
    nfev: int
    n_events: int
    wall_time_s: float
    status: str
    integrator: str
    events_by_kind: Mapping[str, int] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def message(self) -> str:
        return STATUS_MESSAGES.get(self.status, self.status)


@dataclass(frozen=True, slots=True, eq=False)
class Result:
    """The outcome of `simulate`.

    Attributes
    ----------
    system, excitation, treatment
        What was simulated.
    t : ndarray (N,)
        Recorded instants (s). Event instants appear twice (before and after the switch).
    q, v, a : ndarray (N, n)
        Generalized displacements (m, rad), velocities and accelerations.
    u, du : ndarray (N, r)
        Track input displacement (m) and velocity (m/s) of each channel.
    vrel, Ff : ndarray (N, m)
        Relative velocity (m/s) and force (N) of each friction element.
    mode : ndarray (N, m) of int8
        0 stick, +1/-1 slip in the positive/negative direction.
    h : ndarray (N,)
        Accepted step size ending at each row (s); NaN where the row is not a step end.
    work : ndarray (N, 3)
        Cumulative work (J) of the track on the structure, dissipated by friction
        (``∫ Ff vrel dt``) and by viscous dampers, from the start to each row. Computed on
        first access (the constructor takes the array or a function returning it).
    is_event : ndarray (N,) of bool
        True on rows recorded at an event (Exact only).
    friction_state : ndarray (N, m) or None
        The dynamic models' internal state of each friction element: LuGre's bristle
        deflection (m), Dahl's force (N); None for the other treatments.
    events : ndarray (E,) structured, fields ``t``, ``element``, ``kind``
        Every mode switch (Exact only); ``kind`` is ``"stick"`` (slip -> stick), ``"slip"``
        or ``"lift"`` (a `LoadedFriction`'s normal force reached zero).
    stats : Stats
    """

    system: Any
    excitation: Any
    treatment: Any
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    u: np.ndarray
    du: np.ndarray
    vrel: np.ndarray
    Ff: np.ndarray
    mode: np.ndarray
    h: np.ndarray
    stats: Stats
    is_event: np.ndarray | None = None
    events: np.ndarray | None = None
    settings: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    friction_state: np.ndarray | None = None
    work: InitVar[Any] = None
    _work: Any = field(init=False, repr=False, default=None)

    def __post_init__(self, work) -> None:
        if work is None:
            raise TypeError("Result needs `work`: an (N, 3) array or a function returning it")
        object.__setattr__(self, "_work", work)
        if self.is_event is None:
            object.__setattr__(self, "is_event", np.zeros(self.t.size, dtype=bool))
        if self.events is None:
            object.__setattr__(self, "events", np.zeros(0, dtype=EVENT_DTYPE))
        for name in ("t", "q", "v", "a", "u", "du", "vrel", "Ff", "mode", "h",
                     "is_event", "events"):
            getattr(self, name).setflags(write=False)

    # -- derived signals -------------------------------------------------------------------
    @property
    def Fel(self) -> np.ndarray:
        """Spring forces (N, ms) in N: ``k (z_P - z_Q)``, positive when resisting positive
        relative displacement (the seed's ``Fel1 = k1 (y1 - x)``, ``Fel2 = k2 (y2 - y1)``)."""
        sp = self.system.springs
        z = self.q @ sp.W + self.u @ sp.Beta.T
        return z * sp.coef

    @property
    def energy(self) -> np.ndarray:
        """Mechanical energy (N,) in J: kinetic + spring (gravity omitted: displacements are
        from static equilibrium), plus what the dynamic friction models' bristles hold."""
        sp = self.system.springs
        z = self.q @ sp.W + self.u @ sp.Beta.T
        kin = 0.5 * np.einsum("ij,jk,ik->i", self.v, self.system.M, self.v)
        e = kin + 0.5 * (z**2 * sp.coef).sum(axis=1)
        if self.friction_state is not None:  # held by the bristles (LuGre, Dahl)
            e = e + self.treatment.stored_energy(self.friction_state).sum(axis=1)
        return e

    @property
    def recorded(self) -> bool:
        """False for a run made with ``record=False``: only its first and last rows are kept,
        so time-history quantities (stick fractions, maxima, works) are not available."""
        return bool(self.settings.get("record", True))

    def _require_record(self, what: str) -> None:
        if not self.recorded:
            from .errors import ModelError

            raise ModelError(f"{what} needs the whole time history, but this run was made with "
                             "`record=False` (first and last rows only): rerun with record=True.")

    def energy_balance(self) -> dict[str, float]:
        """Energy budget over the run (J): ``E(end) - E(0) = W_track - W_friction - W_viscous``.

        Returns the terms, the ``residual`` and ``relative`` (residual over the largest term).
        Under the dynamic models (LuGre, Dahl) the energy includes what the bristles hold, and
        ``dissipated_friction`` is the friction work less its change.
        """
        self._require_record("energy_balance()")
        e = self.energy
        w_in, w_fr, w_vi = self.work[-1]
        if self.friction_state is not None:  # of the work on the bristles, what they keep
            st = self.treatment.stored_energy(self.friction_state[[0, -1]]).sum(axis=1)
            w_fr -= st[1] - st[0]
        de = e[-1] - e[0]
        residual = de - (w_in - w_fr - w_vi)
        scale = max(abs(w_in), abs(w_fr), abs(w_vi), float(np.max(np.abs(e))), 1e-300)
        return {"delta_energy": float(de), "work_track": float(w_in),
                "dissipated_friction": float(w_fr), "dissipated_viscous": float(w_vi),
                "residual": float(residual), "relative": float(abs(residual) / scale)}

    # -- stick / slip ----------------------------------------------------------------------
    def _element_index(self, element: int | str) -> int:
        names = self.system.friction_names
        if isinstance(element, str):
            if element not in names:
                from .errors import ModelError

                raise ModelError(f"`element` ({element!r}) is not a friction element: {names}.")
            return names.index(element)
        if not 0 <= int(element) < len(names):
            from .errors import ModelError

            raise ModelError(f"`element` ({element!r}) must be in 0..{len(names) - 1}.")
        return int(element)

    def stick_intervals(self, element: int | str) -> list[tuple[float, float]]:
        """Maximal time spans (s) during which ``element`` is stuck (mode 0 at both ends of
        every recorded interval inside the span)."""
        self._require_record("stick_intervals()")
        j = self._element_index(element)
        stuck = self.mode[:, j] == 0
        both = stuck[:-1] & stuck[1:]
        out: list[tuple[float, float]] = []
        start = None
        for i, b in enumerate(both):
            if b and start is None:
                start = self.t[i]
            elif not b and start is not None:
                out.append((float(start), float(self.t[i])))
                start = None
        if start is not None:
            out.append((float(start), float(self.t[-1])))
        return [iv for iv in out if iv[1] > iv[0]]

    def stick_fraction(self) -> np.ndarray:
        """Fraction of the time span (m,) each friction element spends stuck."""
        self._require_record("stick_fraction()")
        dt = np.diff(self.t)
        span = self.t[-1] - self.t[0]
        stuck = (self.mode[:-1] == 0) & (self.mode[1:] == 0)
        if span <= 0:
            return np.zeros(self.mode.shape[1])
        return (dt[:, None] * stuck).sum(axis=0) / span

    # -- export ----------------------------------------------------------------------------
    def columns(self) -> dict[str, np.ndarray]:
        """The CSV columns in order (see the README's output reference)."""
        s = self.system
        cols: dict[str, np.ndarray] = {"t": self.t}
        for i, nm in enumerate(s.input_names):
            cols[nm] = self.u[:, i]
        for i, nm in enumerate(s.input_names):
            cols[nm + "dot"] = self.du[:, i]
        for i, nm in enumerate(s.dof_names):
            cols[nm] = self.q[:, i]
        for i, nm in enumerate(s.velocity_names):
            cols[nm] = self.v[:, i]
        # element columns: the seed's numbers (vrel1 ...), else the elements' names
        lab = s.element_label
        for j in range(s.n_friction):
            cols[lab("vrel", "friction", j)] = self.vrel[:, j]
        fel = self.Fel
        for j in range(fel.shape[1]):
            cols[lab("Fel", "spring", j)] = fel[:, j]
        for j in range(s.n_friction):
            cols[lab("Ff", "friction", j)] = self.Ff[:, j]
        for j in range(s.n_friction):
            cols[lab("mode", "friction", j)] = self.mode[:, j]
        if self.friction_state is not None:  # LuGre: bristle deflection (m); Dahl: force (N)
            for j in range(s.n_friction):
                cols[lab("zf", "friction", j)] = self.friction_state[:, j]
        cols["h"] = self.h
        return cols

    def to_dataframe(self):
        """A `pandas.DataFrame` with the CSV columns."""
        import pandas as pd

        return pd.DataFrame(self.columns())

    def to_csv(self, path) -> None:
        """Write the CSV atomically (a temporary file renamed into place; nothing partial)."""
        from .io import atomic_write

        df = self.to_dataframe()
        with atomic_write(path) as tmp:
            df.to_csv(tmp, index=False, float_format="%.17g", na_rep="")

    def to_xarray(self):
        """The run as an `xarray.Dataset`: dimension ``t`` (s) with named coordinates ``dof``
        (the system's DOF names), ``element`` (friction elements) and ``input`` (track
        channels); variables ``q``, ``v``, ``a`` (units per DOF in ``attrs["units"]``: m and
        rad for pitch), ``u``, ``du``, ``vrel``, ``Ff``, ``mode``, ``h``, ``is_event``, the
        works ``work_track``/``work_friction``/``work_viscous`` (J, recorded runs) and
        ``friction_state`` (dynamic models); the treatment, its parameters, the solver's
        counters and settings in the dataset's attributes."""
        import json

        import xarray as xr

        sy = self.system
        per_dof = ", ".join(f"{n}: {u}" for n, u in zip(sy.dof_names, sy.dof_units))
        units = {"q": per_dof, "v": per_dof.replace(": m", ": m/s").replace(": rad", ": rad/s"),
                 "a": per_dof.replace(": m", ": m/s^2").replace(": rad", ": rad/s^2")}

        def var(dims, data, unit, long_name):
            return xr.Variable(dims, np.asarray(data), {"units": unit, "long_name": long_name})

        data = {
            "q": var(("t", "dof"), self.q, units["q"], "generalized displacement"),
            "v": var(("t", "dof"), self.v, units["v"], "generalized velocity"),
            "a": var(("t", "dof"), self.a, units["a"], "generalized acceleration"),
            "u": var(("t", "input"), self.u, "m", "track input displacement"),
            "du": var(("t", "input"), self.du, "m/s", "track input velocity"),
            "vrel": var(("t", "element"), self.vrel, "m/s", "relative velocity of the element"),
            "Ff": var(("t", "element"), self.Ff, "N", "friction force (sign of vrel in slip)"),
            "mode": var(("t", "element"), self.mode, "1", "0 stick, +1/-1 slip"),
            "h": var(("t",), self.h, "s", "step ending at the row (NaN: not a step)"),
            "is_event": var(("t",), self.is_event, "1", "row recorded at an event (Exact)"),
        }
        if self.recorded:
            w = self.work
            for k, nm in enumerate(("track", "friction", "viscous")):
                data[f"work_{nm}"] = var(("t",), w[:, k], "J", f"cumulative {nm} work")
        if self.friction_state is not None:
            unit = "m" if self.treatment.name == "lugre" else "N"
            data["friction_state"] = var(("t", "element"), self.friction_state, unit,
                                         "dynamic model's internal state")
        attrs = {"treatment": self.treatment.name,
                 "treatment_parameters": json.dumps(treatment_values(self.treatment)),
                 "status": self.stats.status, "integrator": self.stats.integrator,
                 "n_steps": self.stats.n_steps, "n_rejected": self.stats.n_rejected,
                 "nfev": self.stats.nfev, "n_events": self.stats.n_events,
                 "wall_time_s": self.stats.wall_time_s,
                 "settings": json.dumps({k: v for k, v in self.settings.items()},
                                        default=str)}
        coords = {"t": ("t", self.t, {"units": "s"}), "dof": list(sy.dof_names),
                  "element": list(sy.friction_names), "input": list(sy.input_names),
                  "dof_description": ("dof", list(sy.dof_descriptions))}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def _repr_html_(self) -> str:
        """A summary for Jupyter: status and cost, stick fractions, largest values, the
        energy balance."""
        from ._html import html_table

        st = self.stats
        sy = self.system
        rows = [("treatment", self.treatment.describe()), ("status", st.status),
                ("time span", f"{self.t[0]:g} – {self.t[-1]:g} s, {self.t.size} rows"),
                ("cost", f"{st.wall_time_s * 1e3:.3g} ms compiled solve; {st.n_steps} steps, "
                         f"{st.nfev} RHS evaluations, {st.n_events} events")]
        if self.recorded:
            from .metrics import max_abs

            sf = self.stick_fraction()
            y, f = max_abs(self)
            rows.append(("stuck", ", ".join(f"{n} {s:.1%}" for n, s in
                                            zip(sy.friction_names, sf))))
            rows.append(("max |q|", ", ".join(f"{n} {v:.4g}" for n, v in zip(sy.dof_names, y))))
            rows.append(("max |Ff| (N)", ", ".join(f"{n} {v:.4g}" for n, v in
                                                   zip(sy.friction_names, f))))
            eb = self.energy_balance()
            rows.append(("energy balance", f"relative residual {eb['relative']:.1e}"))
        return html_table("stickslip Result", rows)

    def max_abs(self) -> dict[str, float]:
        """Largest ``|y_i|`` per DOF and ``|Ff_j|`` per friction element
        (`stickslip.metrics.max_abs` as a dict keyed by DOF names and the CSV's friction-force
        columns: ``Ff1, Ff2`` for the seed, ``Ff_<element>`` otherwise)."""
        from .metrics import max_abs

        y, f = max_abs(self)
        sy = self.system
        out = {nm: float(y[i]) for i, nm in enumerate(sy.dof_names)}
        out.update({sy.element_label("Ff", "friction", j): float(f[j]) for j in range(f.size)})
        return out

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary (see the README's output reference). Time-history entries
        (``stick_fraction``, ``max_abs``, ``energy_balance``) are None for ``record=False``."""
        st = self.stats
        full = self.recorded
        sf = self.stick_fraction() if full else None
        out = {
            "treatment": self.treatment.name,
            "treatment_parameters": treatment_values(self.treatment),
            "integrator": st.integrator,
            "status": st.status,
            "t_start": float(self.t[0]),
            "t_end": float(self.t[-1]),
            "wall_time_s": st.wall_time_s,
            "n_steps": st.n_steps,
            "n_rejected": st.n_rejected,
            "nfev": st.nfev,
            "n_events": st.n_events,
            "events_by_kind": dict(st.events_by_kind),
            "stick_fraction": ({nm: float(sf[j]) for j, nm in enumerate(self.system.friction_names)}
                               if full else None),
            "max_abs": self.max_abs() if full else None,
            "energy_balance": self.energy_balance() if full else None,
        }
        out.update({k: v for k, v in self.settings.items()})
        if self.events.size:
            names = self.system.friction_names
            out["events"] = [
                {"t": float(e["t"]), "element": names[int(e["element"])], "kind": str(e["kind"])}
                for e in self.events
            ]
        return out

    def plot(self, kind: str = "overview", **kwargs):
        """Plot the result (see `stickslip.plotting.plot_result`); returns ``(fig, axes)``."""
        from .plotting import plot_result

        return plot_result(self, kind=kind, **kwargs)


def _work(self) -> np.ndarray:
    w = self._work
    if callable(w):
        w = np.asarray(w())
        w.setflags(write=False)
        object.__setattr__(self, "_work", w)
    return w


# a property added after the dataclass is made, so that `work` stays an init argument
Result.work = property(_work, doc="Cumulative work (N, 3) in J: track, friction, viscous.")

EVENT_DTYPE = np.dtype([("t", "f8"), ("element", "i8"), ("kind", "U5")])




@dataclass(frozen=True, slots=True, eq=False)
class RunOutput:
    """What a solver driver (``integrate/rk.py``, ``integrate/exact.py``) hands to `build_result`.

    ``status`` is a kernel status code (``stickslip.codes``); ``events`` holds the event times,
    elements and kind codes; ``detail`` is appended to the failure message; ``t_stop`` is the
    time the run reached.
    """

    t: np.ndarray
    y: np.ndarray
    a: np.ndarray
    u: np.ndarray
    du: np.ndarray
    vrel: np.ndarray
    Ff: np.ndarray
    mode: np.ndarray
    h: np.ndarray
    work: Any
    n_steps: int
    n_rejected: int
    nfev: int
    wall_time_s: float
    status: int
    integrator: str
    settings: Mapping[str, Any]
    t_stop: float
    is_event: np.ndarray | None = None
    event_t: np.ndarray | None = None
    event_element: np.ndarray | None = None
    event_kind: np.ndarray | None = None
    detail: str = ""


def build_result(system, excitation, treatment, run: RunOutput) -> Result:
    """The one place a `Result` is made from a solver's output."""
    n = system.n_dof
    ne = 0 if run.event_t is None else run.event_t.size
    events = np.zeros(ne, dtype=EVENT_DTYPE)
    by_kind: dict[str, int] = {}
    if ne:
        events["t"] = run.event_t
        events["element"] = run.event_element
        events["kind"] = [EVENT_KINDS[int(k)] for k in run.event_kind]
    if run.event_t is not None:
        # "lift" only where an element can lift off (a load-dependent normal force)
        by_kind = {name: int(np.count_nonzero(run.event_kind == code))
                   for code, name in EVENT_KINDS.items()
                   if code != EVENT_LIFT or system.loaded.any()}
    stats = Stats(n_steps=int(run.n_steps), n_rejected=int(run.n_rejected), nfev=int(run.nfev),
                  n_events=ne, wall_time_s=float(run.wall_time_s),
                  status=status_name(run.status), integrator=run.integrator,
                  events_by_kind=MappingProxyType(by_kind))
    return Result(
        system=system, excitation=excitation, treatment=treatment,
        t=run.t, q=np.ascontiguousarray(run.y[:, :n]), v=np.ascontiguousarray(run.y[:, n:2 * n]),
        a=run.a, u=run.u, du=run.du, vrel=run.vrel, Ff=run.Ff,
        mode=np.ascontiguousarray(run.mode, dtype=np.int8), h=run.h, stats=stats,
        is_event=None if run.is_event is None else np.array(run.is_event, dtype=bool),
        events=events, settings=MappingProxyType(dict(run.settings)), work=run.work,
        friction_state=np.ascontiguousarray(run.y[:, 2 * n:]) if run.y.shape[1] > 2 * n
        else None,
    )
