"""A friction element's slip law learned from measured loops (the seed's §5.4, "ML-assisted"
friction): a small neural network, evaluated inside the compiled kernels.

`fit_learned(t, x, F)` fits scikit-learn's ``MLPRegressor`` (one hidden layer of ``hidden``
tanh units, L-BFGS) to the slip samples of the loops (``|v| > stick_velocity``; where the
damper sticks the force says nothing about the slip law), mapping the relative velocity to the
slip force (per unit normal force for a `LoadedFriction`) as ``F = sign(v) net(|v|, sign(v))``
-- or, with ``displacement=True``, ``sign(v) net(|v|, sign(v), x)`` for a damper whose friction
changes along its stroke: the law's jump at v = 0 is the sign's, so the network fits a smooth
magnitude (a network fitted to F(v) directly spent its units on the jump and converged
poorly: 6-67 N held-out rms on 5 N of noise, measured), and the sign input lets a damper pull
differently from how it pushes. The normal force is not an input: a `LoadedFriction` scales
the law by it (friction proportional to load, as Coulomb's). The network is exported
to a `LearnedLaw`: plain arrays, which a `FrictionElement(..., slip_law=law)` hands to the
kernels (one column of the slip-law table ``KernelModel.sl``; no Python call per step).

The hybrid: the learned law while slipping, set-valued stick at the element's static limit
``fs_max`` -- under `Exact` (exact stick and events; the nonlinear slip modes by the compiled
DOP853; the law's magnitude capped at the static limit), `Karnopp` (its band and consistent
stick forces) and `Regularized` (``F = law(v) tanh(C |v|)``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ModelError
from .friction_laws import forces, motion

#: the most hidden units a kernel table holds
MAX_HIDDEN = 64
#: rows of the kernel's slip-law table before the network's weights: v_stribeck, delta,
#: viscous, hidden units (0: no network), v_scale, f_scale, output bias, x_scale (0: no
#: displacement input); then wv, ws, b1, w2, wx (`stickslip.integrate._laws`)
TABLE_HEAD = 8


@dataclass(frozen=True, slots=True, eq=False)
class LearnedLaw:
    """A learned slip law
    ``F(v, x) = s f_scale (w2 . tanh(wv |v| / v_scale + ws s + wx x / x_scale + b1) + b2)``,
    ``s = sign(v)``, x the relative displacement (N, or N per N of normal force), with its
    provenance.

    Attributes
    ----------
    v_scale, f_scale : float
        Input (m/s) and output (N) scales.
    wv, ws, b1, w2 : ndarray (H,)
        Hidden weights of |v| and of the sign, hidden biases, output weights.
    b2 : float
        Output bias.
    v_range : tuple of float
        The range of |v| (m/s) the law was fitted on (outside it, it extrapolates).
    wx : ndarray (H,), optional
        Hidden weights of the relative displacement (None: the law does not depend on it).
    x_scale : float
        Its scale (m).
    """

    v_scale: float
    f_scale: float
    wv: np.ndarray
    ws: np.ndarray
    b1: np.ndarray
    w2: np.ndarray
    b2: float
    v_range: tuple[float, float] = (0.0, np.inf)
    wx: np.ndarray | None = None
    x_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.wx is None:
            object.__setattr__(self, "wx", np.zeros(np.asarray(self.wv).size))
        arrs = [np.asarray(a, dtype=float).ravel() for a in (self.wv, self.ws, self.b1,
                                                             self.w2, self.wx)]
        if len({a.size for a in arrs}) != 1 or not 0 < arrs[0].size <= MAX_HIDDEN:
            raise ModelError(f"a LearnedLaw needs wv, ws, b1, w2 of one size in "
                             f"1..{MAX_HIDDEN} (got {[a.size for a in arrs]}).")
        vals = arrs + [np.array([self.v_scale, self.f_scale, self.b2, self.x_scale], float)]
        if not all(np.all(np.isfinite(a)) for a in vals) or self.v_scale <= 0 or \
                self.f_scale <= 0 or self.x_scale <= 0:
            raise ModelError("a LearnedLaw needs finite weights and scales > 0.")
        for name, a in zip(("wv", "ws", "b1", "w2", "wx"), arrs):
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        for name in ("v_scale", "f_scale", "b2", "x_scale"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def hidden(self) -> int:
        return int(self.wv.size)

    @property
    def displacement(self) -> bool:
        """Whether the law depends on the relative displacement."""
        return bool(np.any(self.wx != 0.0))

    def slip_force(self, v, x=None):
        """The learned slip force at relative velocities ``v`` (m/s; 0 at v = 0) and relative
        displacements ``x`` (m; needed when the law depends on them)."""
        v = np.asarray(v, dtype=float)
        if x is None:
            if self.displacement:
                raise ModelError("this learned law depends on the relative displacement: "
                                 "give `x` (m) with `v`.")
            x = np.zeros_like(v)
        x = np.broadcast_to(np.asarray(x, dtype=float), v.shape)
        sg = np.sign(v)
        h = np.tanh(np.multiply.outer(np.abs(v) / self.v_scale, self.wv)
                    + np.multiply.outer(sg, self.ws)
                    + np.multiply.outer(x / self.x_scale, self.wx) + self.b1)
        return sg * self.f_scale * (h @ self.w2 + self.b2)

    def table_column(self, rows: int) -> np.ndarray:
        """Its column of the kernels' slip-law table (``rows`` long; see `TABLE_HEAD`)."""
        c = np.zeros(rows)
        H = self.hidden
        c[3:TABLE_HEAD] = (H, self.v_scale, self.f_scale, self.b2,
                           self.x_scale if self.displacement else 0.0)
        for k, a in enumerate((self.wv, self.ws, self.b1, self.w2, self.wx)):
            c[TABLE_HEAD + k * H:TABLE_HEAD + (k + 1) * H] = a
        return c

    def to_dict(self) -> dict:
        return {"law": "learned",
                "model": "F = sign(v) f_scale (w2 . tanh(wv |v| / v_scale + ws sign(v) + "
                         "wx x / x_scale + b1) + b2)",
                "v_scale": self.v_scale, "f_scale": self.f_scale, "wv": self.wv.tolist(),
                "ws": self.ws.tolist(), "b1": self.b1.tolist(), "w2": self.w2.tolist(),
                "b2": self.b2, "v_range": list(self.v_range), "wx": self.wx.tolist(),
                "x_scale": self.x_scale}

    @classmethod
    def from_dict(cls, d) -> LearnedLaw:
        try:
            return cls(d["v_scale"], d["f_scale"], d["wv"], d["ws"], d["b1"], d["w2"], d["b2"],
                       tuple(d.get("v_range", (0.0, np.inf))), d.get("wx"),
                       d.get("x_scale", 1.0))
        except (KeyError, TypeError) as exc:
            raise ModelError(f"not a learned law: missing or bad entry {exc}.") from None

    def to_file(self, path) -> None:
        from .io import write_json

        write_json(path, self.to_dict())

    @classmethod
    def from_file(cls, path) -> LearnedLaw:
        try:
            d = json.loads(Path(path).read_text(encoding="utf-8"))
        except OSError as exc:
            raise ModelError(f"cannot read the learned law {str(path)!r}: {exc.strerror}."
                             ) from None
        except json.JSONDecodeError as exc:
            raise ModelError(f"{str(path)!r} is not JSON ({exc.msg}, line {exc.lineno}).") \
                from None
        return cls.from_dict(d)


@dataclass(frozen=True, slots=True)
class LearnedFit:
    """A learned law and how well it fits: rms error (N) and R^2 on the slip samples it was
    fitted on and on held-out loops (the last ``holdout`` fraction of the samples)."""

    law: LearnedLaw
    train: dict
    held_out: dict
    n_train: int
    n_held_out: int

    def to_dict(self) -> dict:
        return {"law": self.law.to_dict(), "train": self.train, "held_out": self.held_out,
                "n_train": self.n_train, "n_held_out": self.n_held_out}


def fit_learned(t, x, F, *, hidden: int = 16, holdout: float = 0.25, stick_velocity=None,
                seed: int = 0, displacement: bool = False) -> LearnedFit:
    """Fit a `LearnedLaw` to loops ``(t, x, F)`` (module docstring). The last ``holdout``
    fraction of the samples (in time) is held out and scored, not fitted. ``displacement``:
    the relative displacement x is an input of the network too."""
    from sklearn.neural_network import MLPRegressor

    from .identify import scores

    t, x = motion(t, x)
    F = forces(F, t.size)
    if isinstance(hidden, bool) or not isinstance(hidden, int | np.integer) or \
            not 1 <= hidden <= MAX_HIDDEN:
        raise ModelError(f"`hidden` ({hidden!r}) must be an integer in 1..{MAX_HIDDEN}.")
    if not 0.0 <= holdout < 0.9:
        raise ModelError(f"`holdout` ({holdout!r}) must be in [0, 0.9): the fraction of the "
                         "samples held out to score the fit.")
    v = np.gradient(x, t)
    vmin = 1e-3 * np.abs(v).max() if stick_velocity is None else float(stick_velocity)
    slip = np.abs(v) > vmin
    cut = int(round((1.0 - holdout) * t.size))
    tr, te = slip.copy(), slip.copy()
    tr[cut:] = False
    te[:cut] = False
    if tr.sum() < 10 * hidden:
        raise ModelError(f"the loops have {int(tr.sum())} slip samples to fit {hidden} hidden "
                         "units: give longer loops, or fewer units (`hidden`).")
    vs = float(np.std(v[tr])) or 1.0
    sg = np.sign(v[tr])
    fsc = float(np.std(F[tr] * sg)) or float(np.abs(F[tr]).mean()) or 1.0
    net = MLPRegressor(hidden_layer_sizes=(int(hidden),), activation="tanh", solver="lbfgs",
                       alpha=1e-6, max_iter=5000, tol=1e-10, random_state=seed)
    xs = (float(np.std(x[tr])) or 1.0) if displacement else 1.0
    cols = [np.abs(v[tr]) / vs, sg] + ([x[tr] / xs] if displacement else [])
    net.fit(np.column_stack(cols), F[tr] * sg / fsc)
    W = net.coefs_[0]
    law = LearnedLaw(vs, fsc, W[0], W[1], net.intercepts_[0], net.coefs_[1][:, 0],
                     float(net.intercepts_[1][0]),
                     (float(np.abs(v[tr]).min()), float(np.abs(v[tr]).max())),
                     W[2] if displacement else None, xs)
    train = scores(F[tr], law.slip_force(v[tr], x[tr]))
    held = scores(F[te], law.slip_force(v[te], x[te])) if te.any() else {}
    return LearnedFit(law, train, held, int(tr.sum()), int(te.sum()))


def fit_learned_file(loops, out, *, hidden: int = 16, holdout: float = 0.25,
                     seed: int = 0, displacement: bool = False) -> LearnedFit:
    """Fit a learned law to the loops in the CSV ``loops`` (`identify.read_loops`) and write
    into the directory ``out``: ``learned.json`` (the law: `LearnedLaw.from_file` reads it),
    ``fit.json`` (it, with the fit's rms (N) and R^2 on the fitted and the held-out samples)
    and ``fit.png`` (measured and learned force against relative velocity, held-out samples
    apart)."""
    from .identify import read_loops
    from .io import output_dir, write_json
    from .plotting import save_png

    t, x, F = read_loops(loops)
    fit = fit_learned(t, x, F, hidden=hidden, holdout=holdout, seed=seed,
                      displacement=displacement)
    outdir = output_dir(out)
    fit.law.to_file(outdir / "learned.json")
    write_json(outdir / "fit.json", {**fit.to_dict(), "loops": str(loops), "hidden": hidden,
                                     "holdout": holdout, "displacement": displacement})
    save_png(_figure(fit, t, x, F, holdout), outdir / "fit.png")
    return fit


def _figure(fit, t, x, F, holdout):
    import matplotlib.pyplot as plt

    v = np.gradient(x, t)
    cut = int(round((1.0 - holdout) * t.size))
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    ax[0].plot(v[:cut] * 1e3, F[:cut], ".", ms=2, color="0.65", label="measured (fitted)")
    ax[0].plot(v[cut:] * 1e3, F[cut:], ".", ms=2, color="C1", label="measured (held out)")
    if fit.law.displacement:  # the law along the measured motion
        ax[0].plot(v * 1e3, fit.law.slip_force(v, x), ".", ms=1, color="C3",
                   label="learned law (at the measured x)")
    else:
        vv = np.linspace(v.min(), v.max(), 801)
        ax[0].plot(vv * 1e3, fit.law.slip_force(vv), "-", color="C3", lw=1.2,
                   label="learned law")
    ax[0].set_xlabel("relative velocity v (mm/s)")
    ax[0].set_ylabel("friction force F (N)")
    ax[0].legend(loc="best")
    r = F - fit.law.slip_force(v, x)
    r[np.abs(v) <= 1e-3 * np.abs(v).max()] = np.nan  # stuck: not a slip-law sample
    ax[1].plot(t, r, lw=0.5, color="C0")
    ax[1].axvline(t[min(cut, t.size - 1)], color="C1", lw=1, ls="--")
    ax[1].set_xlabel("t (s)")
    ax[1].set_ylabel("F - learned (N), slip samples")
    ax[1].set_title(f"held out (right of the line): rms {fit.held_out.get('rms_N', np.nan):.3g}"
                    f" N; fitted: {fit.train['rms_N']:.3g} N")
    for a in ax:
        a.grid(alpha=0.3)
    return fig


__all__ = ["LearnedFit", "LearnedLaw", "fit_learned", "fit_learned_file"]
