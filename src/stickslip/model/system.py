"""`System`: components assembled once into the arrays of the model (``docs/design.md``).

    M q'' + D q' + K q = -Bk u(t) - Bc u'(t) - Wf Ff

Every element e joins points P and Q. With a point's displacement ``z = a^T q + b^T u``, the
element's relative displacement is ``w_e^T q + beta_e^T u`` with ``w_e = a_P - a_Q`` and
``beta_e = b_P - b_Q``; its force F_e pushes ``-w_e F_e`` into the equations of motion. Assembly
is therefore a loop of rank-one updates (``K += k w w^T``, ``Bk += k w beta^T``, ...).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import ModelError, check_finite
from .components import (
    Body, Damper, Element, Friction, FrictionElement, LoadedFriction, Spring, TrackPoint,
)


@dataclass(frozen=True, slots=True)
class ElementArrays:
    """Geometry of one family of elements: ``W`` (n, m), ``Beta`` (m, r), coefficient (m,)."""

    W: np.ndarray
    Beta: np.ndarray
    coef: np.ndarray
    names: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class System:
    """A linear mechanical structure with friction elements, assembled once.

    Parameters
    ----------
    bodies : tuple of Body
    elements : tuple of Spring, Damper, FrictionElement
    input_delays : tuple of float, optional
        Delay ``tau_i`` (s) of each track input channel behind the first (``s_i / V`` for a
        wheelset at distance ``s_i`` behind the first at speed V). Its length sets the number of
        inputs; default: as many zeros as the highest `TrackPoint` index used needs (at least 1).

    Attributes
    ----------
    dof_names, velocity_names, input_names : tuple of str
    dof_descriptions, dof_units : tuple of str
        What each DOF is (``"bogie vertical displacement (m)"``) and its unit (m, or rad for a
        pitch angle).
    element_descriptions : mapping of element name to str
        What each element joins (``"FrictionElement between bogie and track"``).
    friction_names, spring_names, damper_names : tuple of str
    M, Minv, D, K : ndarray (n, n)
    Bk, Bc : ndarray (n, r)
    friction, springs, dampers : ElementArrays
    fs_max, f_kinetic : ndarray (m,)
        Static limit and kinetic force of each friction element (N); for a `LoadedFriction`
        their values at the static equilibrium (``mu * n0``).
    mu_static, mu_kinetic, normal_rows, normal0, loaded : ndarray
        Every friction element's limits as ``mu * max(0, N)`` with the normal force
        ``N = normal0 + normal_rows . [q, v, u, u']`` (m,), (m, 2n + 2r), (m,): for a constant
        element ``mu`` are its forces and ``N = 1``; ``loaded`` (bool, m) marks the others.
    v_stribeck, stribeck_delta, friction_viscous, learned : ndarray (m,)
        The slip laws: Stribeck velocity (m/s; 0 for Coulomb), exponent, viscous coefficient
        (N s/m), and whether the element has a learned slip law.
    G : ndarray (m, m)
        Delassus matrix ``Wf^T M^-1 Wf`` of the friction elements.

    Examples
    --------
    >>> from stickslip import seed_2dof
    >>> sys = seed_2dof()
    >>> sys.dof_names, sys.friction_names
    (('y1', 'y2'), ('primary', 'secondary'))
    """

    bodies: tuple[Body, ...]
    elements: tuple[Element, ...]
    input_delays: tuple[float, ...] | None = None

    dof_names: tuple[str, ...] = field(init=False, repr=False)
    velocity_names: tuple[str, ...] = field(init=False, repr=False)
    input_names: tuple[str, ...] = field(init=False, repr=False)
    dof_descriptions: tuple[str, ...] = field(init=False, repr=False)
    dof_units: tuple[str, ...] = field(init=False, repr=False)
    element_descriptions: Any = field(init=False, repr=False)
    M: np.ndarray = field(init=False, repr=False)
    Minv: np.ndarray = field(init=False, repr=False)
    D: np.ndarray = field(init=False, repr=False)
    K: np.ndarray = field(init=False, repr=False)
    Bk: np.ndarray = field(init=False, repr=False)
    Bc: np.ndarray = field(init=False, repr=False)
    friction: ElementArrays = field(init=False, repr=False)
    springs: ElementArrays = field(init=False, repr=False)
    dampers: ElementArrays = field(init=False, repr=False)
    fs_max: np.ndarray = field(init=False, repr=False)
    f_kinetic: np.ndarray = field(init=False, repr=False)
    mu_static: np.ndarray = field(init=False, repr=False)
    mu_kinetic: np.ndarray = field(init=False, repr=False)
    normal_rows: np.ndarray = field(init=False, repr=False)
    normal0: np.ndarray = field(init=False, repr=False)
    loaded: np.ndarray = field(init=False, repr=False)
    v_stribeck: np.ndarray = field(init=False, repr=False)
    stribeck_delta: np.ndarray = field(init=False, repr=False)
    friction_viscous: np.ndarray = field(init=False, repr=False)
    learned: np.ndarray = field(init=False, repr=False)
    G: np.ndarray = field(init=False, repr=False)
    _kernel: Any = field(init=False, repr=False, compare=False, default=None)
    _omega: Any = field(init=False, repr=False, compare=False, default=None)

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731  (frozen dataclass)
        for arg in ("bodies", "elements"):
            if isinstance(getattr(self, arg), str) or not hasattr(getattr(self, arg),
                                                                   "__iter__"):
                raise ModelError(f"`{arg}` ({getattr(self, arg)!r:.60}) must be a tuple of "
                                 f"{'Body' if arg == 'bodies' else 'element'} objects.")
        bodies = tuple(self.bodies)
        elements = tuple(self.elements)
        set_("bodies", bodies)
        set_("elements", elements)
        if not bodies:
            raise ModelError("`bodies` is empty: a System needs at least one Body.")
        for b in bodies:
            if not isinstance(b, Body):
                raise ModelError(f"`bodies` must hold Body objects, got {b!r}.")
        for e in elements:
            if not isinstance(e, Spring | Damper | FrictionElement | LoadedFriction):
                raise ModelError(
                    "`elements` must hold Spring, Damper, FrictionElement or LoadedFriction "
                    f"objects, got {e!r}."
                )
        _unique("body", [b.name for b in bodies])
        _unique("element", [e.name for e in elements])

        # DOFs: each body's vertical displacement, then its pitch angle if it has pitch inertia.
        index: dict[str, tuple[int, int | None]] = {}
        dof, vel, mass, ddesc, units = [], [], [], [], []
        for i, b in enumerate(bodies):
            iy = len(dof)
            dof.append(b.coordinate or f"y{i + 1}")
            ddesc.append(f"{b.name} vertical displacement (m)")
            units.append("m")
            vel.append("v" + dof[-1][1:] if dof[-1].startswith("y") else f"{dof[-1]}dot")
            mass.append(b.mass)
            ip = None
            if b.pitch_inertia is not None:
                ip = len(dof)
                dof.append(f"theta{i + 1}")
                ddesc.append(f"{b.name} pitch angle (rad)")
                units.append("rad")
                vel.append(f"omega{i + 1}")
                mass.append(b.pitch_inertia)
            index[b.name] = (iy, ip)
        _unique("DOF", dof)
        n = len(dof)

        used = [pt.input for e in elements for pt in (e.p, e.q) if isinstance(pt, TrackPoint)]
        if self.input_delays is None:
            delays = (0.0,) * max(1, max(used, default=0) + 1)
        else:
            delays = tuple(
                check_finite("input_delays", d, "the delay of a track input in s")
                for d in self.input_delays
            )
            if not delays:
                raise ModelError("`input_delays` is empty: give one delay (s) per track input.")
        if used and max(used) >= len(delays):
            raise ModelError(
                f"a TrackPoint uses input {max(used)} but `input_delays` has {len(delays)} entries: "
                "give one delay per track input channel."
            )
        set_("input_delays", delays)
        r = len(delays)

        def row(pt) -> tuple[np.ndarray, np.ndarray]:
            a, bvec = np.zeros(n), np.zeros(r)
            if isinstance(pt, TrackPoint):
                bvec[pt.input] = 1.0
            else:
                if pt.body not in index:
                    raise ModelError(
                        f"point on body {pt.body!r}: no such body (bodies: {sorted(index)})."
                    )
                iy, ip = index[pt.body]
                a[iy] = 1.0
                if pt.x != 0.0:
                    if ip is None:
                        raise ModelError(
                            f"point on body {pt.body!r} has lever arm x={pt.x!r} but the body has "
                            "no pitch DOF: give it a `pitch_inertia` or use x=0."
                        )
                    a[ip] = pt.x
            return a, bvec

        def family(kind, coef_attr) -> ElementArrays:
            chosen = [e for e in elements if isinstance(e, kind)]
            W, Beta = np.zeros((n, len(chosen))), np.zeros((len(chosen), r))
            for j, e in enumerate(chosen):
                (aP, bP), (aQ, bQ) = row(e.p), row(e.q)
                W[:, j], Beta[j] = aP - aQ, bP - bQ
                if not W[:, j].any():
                    raise ModelError(
                        f"element {e.name!r} joins two points that always move together; "
                        "it would carry no force."
                    )
            coef = np.array([_equilibrium_limit(e) if kind is Friction else getattr(e, coef_attr)
                             for e in chosen], dtype=float)
            return ElementArrays(W, Beta, coef, tuple(e.name for e in chosen))

        springs, dampers = family(Spring, "k"), family(Damper, "c")
        friction = family(Friction, "fs_max")
        M = np.diag(np.array(mass, dtype=float))
        Minv = np.diag(1.0 / np.array(mass, dtype=float))
        K = springs.W @ (springs.coef[:, None] * springs.W.T)
        Bk = springs.W @ (springs.coef[:, None] * springs.Beta)
        D = dampers.W @ (dampers.coef[:, None] * dampers.W.T)
        Bc = dampers.W @ (dampers.coef[:, None] * dampers.Beta)
        fr_el = [e for e in elements if isinstance(e, Friction)]
        fk = np.array([e.f_kinetic if isinstance(e, FrictionElement)
                       else e.mu_kinetic * e.n0 for e in fr_el], float)
        normal = _normal_force(fr_el, elements, row, n, r)
        slip = dict(  # the Stribeck slip laws (v_stribeck 0: Coulomb)
            v_stribeck=np.array([e.v_stribeck or 0.0 for e in fr_el], float),
            stribeck_delta=np.array([e.delta for e in fr_el], float),
            friction_viscous=np.array([e.viscous for e in fr_el], float),
            learned=np.array([e.slip_law is not None for e in fr_el], bool))

        set_("dof_names", tuple(dof))
        set_("dof_descriptions", tuple(ddesc))
        set_("dof_units", tuple(units))

        def where(pt) -> str:
            if isinstance(pt, TrackPoint):
                return "track" if r == 1 else f"track input {pt.input + 1}"
            return pt.body if pt.x == 0.0 else f"{pt.body} at x = {pt.x:g} m"

        set_("element_descriptions", MappingProxyType({
            e.name: f"{type(e).__name__} between {where(e.p)} and {where(e.q)}"
            for e in elements}))
        set_("velocity_names", tuple(vel))
        set_("input_names", ("x",) if r == 1 else tuple(f"x{i + 1}" for i in range(r)))
        for k, v in dict(M=M, Minv=Minv, D=D, K=K, Bk=Bk, Bc=Bc, friction=friction,
                         springs=springs, dampers=dampers, fs_max=friction.coef.copy(),
                         f_kinetic=fk, G=friction.W.T @ Minv @ friction.W, **normal,
                         **slip).items():
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
            set_(k, v)
        for fam in (springs, dampers, friction):
            for a in (fam.W, fam.Beta, fam.coef):
                a.setflags(write=False)

    @classmethod
    def from_file(cls, path, speed=None) -> System:
        """Read a TOML model file (`stickslip.model.files`; errors name the file and key).
        ``speed`` (m/s): for a file that places its inputs in m (``input_positions``)."""
        from .files import read_system

        return read_system(path, speed)

    def to_file(self, path, speed=None) -> None:
        """Write this structure as a TOML model file that `from_file` reads back exactly;
        with ``speed`` (m/s) its inputs as positions ``delay * speed`` in m, so that the file
        can be read at any speed."""
        from .files import write_system

        write_system(self, path, speed)

    def _repr_html_(self) -> str:
        """A summary for Jupyter: DOFs, elements, inputs and natural frequencies."""
        from .._html import html_table

        rows = [("DOFs", ", ".join(f"{n} ({d})" for n, d in zip(self.dof_names,
                                                              self.dof_descriptions))),
                ("elements", "; ".join(f"{n}: {d}" for n, d in
                                       self.element_descriptions.items())),
                ("inputs", ", ".join(f"{n} (delay {d:g} s)" for n, d in
                                     zip(self.input_names, self.input_delays)))]
        for label, locked in (("friction elements free", ()), ("all locked", "all")):
            try:
                f = self.modes(locked=locked).frequency_hz
            except Exception:  # noqa: BLE001  (a summary must not fail on a degenerate model)
                continue
            rows.append((f"natural frequencies, {label} (Hz)",
                         ", ".join(f"{x:.3g}" for x in f) or "none (no free DOF)"))
        return html_table("stickslip System", rows)

    # -- sizes ------------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        return len(self.dof_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_delays)

    @property
    def nonlinear_slip(self) -> np.ndarray:
        """Whether each friction element's slip force is other than Coulomb's constant one:
        a Stribeck, viscous or learned slip law (bool, m)."""
        return (self.v_stribeck > 0) | (self.friction_viscous > 0) | self.learned

    @property
    def n_friction(self) -> int:
        return len(self.friction.names)

    @property
    def friction_names(self) -> tuple[str, ...]:
        return self.friction.names

    @property
    def spring_names(self) -> tuple[str, ...]:
        return self.springs.names

    @property
    def paper_notation(self) -> bool:
        """Whether the seed's numbered names label this system's element columns (``vrel1``,
        ``Fel1``, ``Ff1``, ``mode1`` = primary, k1 ...): its friction elements are the seed's
        ``primary`` (and ``secondary``) and its springs ``k1`` (and ``k2``) -- `seed_2dof` and
        `base_excited_1dof`. Every other system's columns are named from its elements."""
        m, p = self.n_friction, len(self.spring_names)
        return (1 <= m <= 2 and self.friction_names == ("primary", "secondary")[:m]
                and p <= 2 and self.spring_names == ("k1", "k2")[:p])

    def element_label(self, quantity: str, kind: str, j: int) -> str:
        """The column / key of ``quantity`` of element j (``kind``: ``"friction"`` or
        ``"spring"``): ``f"{quantity}{j + 1}"`` in the seed's notation (`paper_notation`),
        else ``f"{quantity}_{name}"``."""
        if self.paper_notation:
            return f"{quantity}{j + 1}"
        names = self.friction_names if kind == "friction" else self.spring_names
        return f"{quantity}_{names[j]}"

    @property
    def damper_names(self) -> tuple[str, ...]:
        return self.dampers.names

    @property
    def omega_max(self) -> float:
        """The highest undamped natural frequency (rad/s) of the friction-free structure
        (friction elements free), computed once."""
        if self._omega is None:
            lam = np.linalg.eigvals(self.Minv @ self.K).real
            object.__setattr__(self, "_omega",
                               float(np.sqrt(max(float(lam.max(initial=0.0)), 0.0))))
        return self._omega

    def modes(self, locked="all"):
        """Natural frequencies (Hz), damping ratios and mode shapes with the friction elements
        ``locked`` locked (``"all"``, ``"none"`` or a tuple of names; the others free, i.e.
        carrying no force) and the track held still: a `stickslip.model.modes.Modes`."""
        from .modes import modes

        return modes(self, locked)

    def point_row(self, point) -> tuple[np.ndarray, np.ndarray]:
        """``(a, b)``: a point's vertical displacement is ``a . q + b . u`` (a `BodyPoint`:
        its body's bounce plus lever arm times pitch; a `TrackPoint`: its input)."""
        n, r = self.n_dof, self.n_inputs
        a, b = np.zeros(n), np.zeros(r)
        if isinstance(point, TrackPoint):
            if not 0 <= point.input < r:
                raise ModelError(f"TrackPoint({point.input}): the system has {r} track inputs.")
            b[point.input] = 1.0
            return a, b
        i = 0
        for body in self.bodies:
            if body.name == point.body:
                a[i] = 1.0
                if point.x != 0.0:
                    if body.pitch_inertia is None:
                        raise ModelError(f"point on body {body.name!r} has lever arm "
                                         f"x={point.x!r} but the body does not pitch.")
                    a[i + 1] = point.x
                return a, b
            i += 1 if body.pitch_inertia is None else 2
        raise ModelError(f"point on body {point.body!r}: no such body (bodies: "
                         f"{', '.join(b_.name for b_ in self.bodies)}).")

    def normal_force(self, y, u, du) -> np.ndarray:
        """Normal force of every friction element at the rows ``y = [q, v]`` (N, 2n), ``u``,
        ``du`` (N, r): ``max(0, normal0 + normal_rows . [q, v, u, u'])``, 1 for a constant
        element (N, m)."""
        z = np.hstack([np.atleast_2d(y), np.atleast_2d(u), np.atleast_2d(du)])
        N = np.maximum(self.normal0 + z @ self.normal_rows.T, 0.0)
        return np.where(self.loaded, N, 1.0)

    def kinetic_force(self, y, u, du) -> np.ndarray:
        """Kinetic force magnitude of every friction element at the rows (N, m), in N."""
        return self.mu_kinetic * self.normal_force(y, u, du)

    def kernel_model(self):
        """The structure as the compiled kernels read it: a `KernelModel` (see
        ``stickslip.integrate.contracts`` for the row layout of ``L``). Built on first use and
        kept (the System is immutable)."""
        if self._kernel is None:
            object.__setattr__(self, "_kernel", self._build_kernel_model())
        return self._kernel

    def _slip_table(self) -> np.ndarray:
        """The kernels' slip-law table, one column per friction element: rows ``v_stribeck``
        (0: Coulomb), ``delta``, ``viscous``, then a learned law's hidden units (0: none), input
        and output scales, output bias, displacement scale and weights
        (`stickslip.learned.LearnedLaw.table_column`)."""
        from ..learned import TABLE_HEAD

        fr_el = [e for e in self.elements if isinstance(e, Friction)]
        H = max([e.slip_law.hidden for e in fr_el if e.slip_law is not None], default=0)
        rows = TABLE_HEAD + 5 * H
        tab = np.zeros((rows, len(fr_el)))
        for j, e in enumerate(fr_el):
            if e.slip_law is not None:
                tab[:, j] = e.slip_law.table_column(rows)
        tab[:3] = self.v_stribeck, self.stribeck_delta, self.friction_viscous
        return tab

    def _build_kernel_model(self):
        from ..integrate.contracts import KernelModel

        n, r, m = self.n_dof, self.n_inputs, self.n_friction
        nz = 2 * n + 3 * r
        Q, V, U, DU, DDU = (slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + r),
                            slice(2 * n + r, 2 * n + 2 * r), slice(2 * n + 2 * r, nz))
        acc = np.zeros((n, nz))
        acc[:, Q], acc[:, V] = -self.Minv @ self.K, -self.Minv @ self.D
        acc[:, U], acc[:, DU] = -self.Minv @ self.Bk, -self.Minv @ self.Bc
        fr = self.friction
        g = np.zeros((m, nz))
        g[:, V], g[:, DU] = fr.W.T, fr.Beta
        c0 = fr.W.T @ acc
        c0[:, DDU] += fr.Beta
        vf = np.zeros((m, nz))
        vf[:, DU] = fr.Beta
        tp_f, tp_v = [], []
        for fam, on_q in ((self.springs, True), (self.dampers, False)):
            for e in range(fam.coef.size):
                if not fam.Beta[e].any():
                    continue  # not attached to the track: no input power
                f = np.zeros(nz)
                if on_q:
                    f[Q], f[U] = fam.coef[e] * fam.W[:, e], fam.coef[e] * fam.Beta[e]
                else:
                    f[V], f[DU] = fam.coef[e] * fam.W[:, e], fam.coef[e] * fam.Beta[e]
                v = np.zeros(nz)
                v[DU] = fam.Beta[e]
                tp_f.append(f)
                tp_v.append(v)
        dp = self.dampers
        gd = np.zeros((dp.coef.size, nz))
        gd[:, V], gd[:, DU] = dp.W.T, dp.Beta
        p = len(tp_f)
        L = np.vstack([acc, g, c0, vf, np.array(tp_f).reshape(p, nz),
                       np.array(tp_v).reshape(p, nz), gd])
        c = lambda a: np.array(a, dtype=float, order="C")  # noqa: E731  (one numba signature)
        Nr = np.zeros((m, nz))
        Nr[:, :2 * n + 2 * r] = self.normal_rows
        return KernelModel(L=c(L), Wm=c(self.Minv @ fr.W), G=c(self.G), fs=c(self.mu_static),
                           fk=c(self.mu_kinetic), Nr=c(Nr), n0=c(self.normal0),
                           ld=np.array(self.loaded, np.int8), cd=c(dp.coef),
                           sl=c(self._slip_table()),
                           n=n, m=m, r=r, p=p, md=int(dp.coef.size))


def _equilibrium_limit(e) -> float:
    return e.fs_max if isinstance(e, FrictionElement) else e.mu_static * e.n0


def _normal_force(fr_el, elements, row, n, r) -> dict:
    """The normal-force arrays of the friction elements (`System` attributes ``mu_static``,
    ``mu_kinetic``, ``normal_rows``, ``normal0``, ``loaded``): each load term's force or
    deflection as a row over ``[q, v, u, u']``."""
    m = len(fr_el)
    rows, n0 = np.zeros((m, 2 * n + 2 * r)), np.ones(m)
    mus, muk, loaded = np.zeros(m), np.zeros(m), np.zeros(m, bool)
    by_name = {e.name: e for e in elements}
    for j, e in enumerate(fr_el):
        if isinstance(e, FrictionElement):
            mus[j], muk[j] = e.fs_max, e.f_kinetic
            continue
        mus[j], muk[j], n0[j], loaded[j] = e.mu_static, e.mu_kinetic, e.n0, True
        for term in e.load:
            other = by_name.get(term.element)
            if other is None:
                raise ModelError(
                    f"the load of {e.name!r} names element {term.element!r}, which is not in "
                    f"the System (elements: {', '.join(by_name)}).")
            (aP, bP), (aQ, bQ) = row(other.p), row(other.q)
            w, beta = aP - aQ, bP - bQ
            if term.of == "deflection":
                rows[j, :n] += term.coef * w
                rows[j, 2 * n:2 * n + r] += term.coef * beta
            elif isinstance(other, Spring):
                rows[j, :n] += term.coef * other.k * w
                rows[j, 2 * n:2 * n + r] += term.coef * other.k * beta
            elif isinstance(other, Damper):
                rows[j, n:2 * n] += term.coef * other.c * w
                rows[j, 2 * n + r:] += term.coef * other.c * beta
            else:
                raise ModelError(
                    f"the load of {e.name!r} takes the force of friction element "
                    f"{term.element!r}, which is not linear in the state: load a friction "
                    "element's normal force with a spring's or damper's force, or a deflection.")
    return dict(mu_static=mus, mu_kinetic=muk, normal_rows=rows, normal0=n0, loaded=loaded)


def _unique(kind: str, names: list[str]) -> None:
    seen = set()
    for nm in names:
        if nm in seen:
            raise ModelError(f"{kind} name {nm!r} is used twice: names must be unique.")
        seen.add(nm)
