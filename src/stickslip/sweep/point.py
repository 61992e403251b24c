"""Running one sweep point: build the system, excitation and treatment, simulate, measure.

`run_point` never raises: a failure is returned as the point's ``status`` and ``message``, so
one point never stops a sweep. The metrics are those of `stickslip.metrics`; the timing rule is
`metrics.median_solve_time`.
"""

from __future__ import annotations

import json
import math

from ..errors import ModelError
from ..excitation import is_excitation
from ..metrics import max_abs, median_solve_time
from ..model.system import System
from ..treatments import make_treatment

#: what a point records (besides its per-element / per-DOF metrics)
SCALARS_F = ("wall_time_s", "t_reached_s")
SCALARS_I = ("n_steps", "n_rejected", "nfev", "n_events", "n_timed")
PER_ELEMENT = ("stick_fraction", "max_abs_Ff")
PER_DOF = ("max_abs_y",)

_CACHE: dict = {}


def _cached(kind: str, factory, params: dict, qualname: str, accept, expected: str):
    """``factory(**params)``, built once per process (Systems and excitations are immutable);
    a factory that refuses the parameters or returns the wrong type is a `ModelError`."""
    k = (kind, qualname, json.dumps(params, sort_keys=True))
    obj = _CACHE.get(k)
    if obj is None:
        try:
            obj = factory(**params)
        except ModelError:
            raise
        except TypeError as exc:
            raise ModelError(f"`{kind}` rejected the parameters {params!r}: {exc}") from None
        if not accept(obj):
            raise ModelError(f"`{kind}` returned {obj!r}, not {expected}.")
        if len(_CACHE) > 4096:
            _CACHE.clear()
        _CACHE[k] = obj
    return obj


def build_system(factory, params: dict, qualname: str) -> System:
    return _cached("system", factory, params, qualname, lambda s: isinstance(s, System),
                   "a System")


def build_excitation(factory, params: dict, qualname: str):
    return _cached("excitation", factory, params, qualname, is_excitation, "an excitation")


def empty_result(n_dof: int, n_el: int) -> dict:
    out = {"status": "error", "message": "", "wall_time_s": math.nan, "n_steps": -1,
           "n_rejected": -1, "nfev": -1, "n_events": -1, "n_timed": 0,
           "t_reached_s": math.nan}
    out.update({k: [math.nan] * n_el for k in PER_ELEMENT})
    out.update({k: [math.nan] * n_dof for k in PER_DOF})
    return out


def run_point(system_factory, excitation_factory, cfg: dict) -> dict:
    """Simulate one sweep point (``cfg`` from the plan); never raises."""
    from ..simulate import simulate

    n = m = 0
    try:
        system = build_system(system_factory, cfg["system_params"], cfg["system"])
        n, m = system.n_dof, system.n_friction
        out = empty_result(n, m)
        exc = build_excitation(excitation_factory, cfg["excitation_params"], cfg["excitation"])
        tr = make_treatment(cfg["treatment"], cfg["treatment_params"])
        sv = cfg["solver"]
        kw = dict(t_span=sv["t_end"], rtol=sv["rtol"], atol=sv["atol"],
                  integrator=sv["integrator"], max_steps=sv["max_steps"],
                  raise_on_failure=False, record=cfg["record"])
        res = simulate(system, exc, tr, **kw)
        first = [True]

        def solve() -> float:  # the first timed solve is the run above
            if first[0]:
                first[0] = False
                return res.stats.wall_time_s
            return simulate(system, exc, tr, **kw).stats.wall_time_s

        wall, n_timed = median_solve_time(solve, cfg["repeat"], cfg["min_time_s"])
        st = res.stats
        out.update(status=st.status, message="" if st.success else st.message,
                   wall_time_s=wall, n_steps=st.n_steps, n_rejected=st.n_rejected,
                   nfev=st.nfev, n_events=st.n_events, n_timed=n_timed,
                   t_reached_s=float(res.t[-1]))
        if cfg["record"]:
            y, f = max_abs(res)
            out["stick_fraction"] = [float(x) for x in res.stick_fraction()]
            out["max_abs_y"] = [float(x) for x in y]
            out["max_abs_Ff"] = [float(x) for x in f]
    except Exception as exc:  # noqa: BLE001  (a point never stops the sweep: record why)
        out = empty_result(n, m)
        out["message"] = f"{type(exc).__name__}: {exc}"
    return out


def run_batch(system_factory, excitation_factory, batch):
    """Run a batch of ``(key, config)`` points; returns ``(key, result)`` pairs."""
    return [(key, run_point(system_factory, excitation_factory, cfg)) for key, cfg in batch]
