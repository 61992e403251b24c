#!/usr/bin/python3
"""Siconos peer for the stickslip benchmark: the seed's 2-DOF suspension with set-valued Coulomb
friction, solved by Moreau-Jean time stepping (MoreauJeanOSI + a Relay one-step problem).

Runs under Debian's system Python (``/usr/bin/python3``), where ``apt-get install
python3-siconos`` puts Siconos; it does not import the stickslip package. See
benchmarks/SICONOS.md for the formulation, the invocation and the measured numbers.

Model (DESIGN.md §1-2), absolute coordinates y = [y1, y2], track x(t) = A sin(wt), from rest:

    m1 y1'' = -k1 (y1 - x) - Ff1 + k2 (y2 - y1) + Ff2,   Ff1 in fs1 Sign(y1' - x')
    m2 y2'' = -k2 (y2 - y1) - Ff2,                       Ff2 in fs2 Sign(y2' - y1')

Siconos form: in the track-relative coordinates q = y - x [1, 1] the relative velocities are
time-invariant linear functions of q' (primary q1', secondary q2' - q1'), so the friction
elements are LagrangianLinearTIR relations with H = w^T, and the track enters only as the
inertial force -M [1, 1] x''(t) (the k1 x term cancels: K [1, 1] = [k1, 0]):

    M q'' + K q = -M [1, 1] x''(t) + H^T lambda,   lambda_j = -Ff_j,
    -H q' in N_[-fs, fs](lambda / h)   (RelayNSL: lambda = ub => y <= 0, lambda = lb => y >= 0)

MoreauJeanOSI works at the velocity/impulse level: the Relay unknown is the impulse of the step
(about h times the force), so the RelayNSL bounds are +-h*fs. Output: y = q + x, v = q' + x'.

Exit codes: 0 ok, 2 bad input, 3 siconos not importable, 4 self-test failed, 5 Siconos failed.
On failure stdout still holds one JSON object: {"ok": false, "error": "..."}.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time

EXIT_BAD_INPUT = 2
EXIT_NO_SICONOS = 3
EXIT_SELFTEST_FAILED = 4
EXIT_SOLVER_FAILED = 5

DEFAULTS = {
    "dt": 1e-4,
    "amplitude": 0.02,
    "omega": 5.0,
    "t_end": 10.0,
    "out_grid": 1e-3,
    "repeat": 1,
    "theta": 0.5,
    "m1": 3000.0,
    "m2": 10000.0,
    "k1": 2.5e6,
    "k2": 2.5e6,
    "fs1": 5000.0,
    "fs2": 5000.0,
    "relay_solver": "default",
    "fext": "auto",
}


class BadInput(ValueError):
    pass


def _fail(code: int, message: str) -> None:
    print(json.dumps({"ok": False, "error": message}))
    print(message, file=sys.stderr)
    sys.exit(code)


def _import_siconos():
    try:
        import numpy as np  # noqa: F401  (python3-numpy is a dependency of python3-siconos)
        import siconos
        import siconos.kernel as sk
        import siconos.numerics as sn
    except ImportError as exc:
        _fail(EXIT_NO_SICONOS, "siconos not available: install with `apt-get install python3-siconos` "
                               f"and run this script with /usr/bin/python3 ({exc})")
    return siconos, sk, sn


def siconos_version(siconos) -> dict:
    """The module's own version string, and the Debian package version when dpkg knows it."""
    info = {"module": getattr(siconos, "version", None)}
    try:
        import subprocess
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-siconos"],
                             capture_output=True, text=True, timeout=10)
        if out.returncode == 0 and out.stdout:
            info["debian_package"] = out.stdout.strip()
    except (OSError, ValueError):
        pass
    return info


_PLUGIN_C = r"""
#include <math.h>
/* Siconos VectorFunctionOfTime: FExt(t) = z[0:2] sin(z[2] t) = -M [1,1] x''(t) */
void track_fext(double t, unsigned int n, double *f, unsigned int nz, double *z)
{ double s = sin(z[2] * t); f[0] = z[0] * s; f[1] = z[1] * s; }
"""
_plugin_path = []


def _fext_plugin():
    """Compile the FExt plugin once per process into a temporary directory; None if no gcc."""
    if _plugin_path:
        return _plugin_path[0]
    import atexit
    import shutil
    import subprocess
    import tempfile

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        _plugin_path.append(None)
        return None
    tmp = tempfile.mkdtemp(prefix="siconos_peer_")
    atexit.register(shutil.rmtree, tmp, True)
    src, lib = f"{tmp}/trackfext.c", f"{tmp}/trackfext.so"
    with open(src, "w") as f:
        f.write(_PLUGIN_C)
    try:
        ok = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", lib, src, "-lm"],
                            capture_output=True, timeout=60).returncode == 0
    except (OSError, subprocess.SubprocessError):
        ok = False
    _plugin_path.append(lib if ok else None)
    return _plugin_path[0]


# --------------------------------------------------------------------------------------------
# The Siconos model
# --------------------------------------------------------------------------------------------

def build(p: dict, sk, sn):
    """Build the nonsmooth dynamical system and its TimeStepping simulation (not timed)."""
    import numpy as np

    m1, m2, k1, k2 = p["m1"], p["m2"], p["k1"], p["k2"]
    A, w, h, T = p["amplitude"], p["omega"], p["dt"], p["t_end"]
    M = np.diag([m1, m2])
    K = np.array([[k1 + k2, -k2], [-k2, k2]])
    inertial = np.array([m1, m2]) * (A * w * w)      # -M [1,1] x''(t) = M [1,1] A w^2 sin(wt)

    q0 = np.zeros(2)                                  # y(0) = 0 and x(0) = 0
    v0 = np.full(2, -A * w)                           # y'(0) = 0, q'(0) = -x'(0)
    plugin = _fext_plugin() if p["fext"] in ("auto", "plugin") else None
    if p["fext"] == "plugin" and plugin is None:
        raise BadInput("--fext plugin: could not compile the C plugin (is gcc installed?)")
    if plugin is not None:
        # FExt(t) = -M [1, 1] x''(t) by a compiled Siconos plugin, parameters through z
        ds = sk.LagrangianLinearTIDS(q0, v0, M, K, np.zeros((2, 2)))
        ds.setzPtr(np.array([inertial[0], inertial[1], w]))
        ds.setComputeFExtFunction(plugin, "track_fext")
        fext_kind = "c-plugin"
    else:
        class Suspension(sk.LagrangianLinearTIDS):
            """FExt(t) = -M [1, 1] x''(t), evaluated by Siconos when it needs it (director)."""

            def computeFExt(self, t):
                self.setFExtPtr(inertial * math.sin(w * t))

        ds = Suspension(q0, v0, M, K, np.zeros((2, 2)))
        fext_kind = "python-director"
    ds.computeFExt(0.0)

    nsds = sk.NonSmoothDynamicalSystem(0.0, T)
    nsds.insertDynamicalSystem(ds)
    inters = []
    for w_row, fs in (([1.0, 0.0], p["fs1"]), ([-1.0, 1.0], p["fs2"])):
        rel = sk.LagrangianLinearTIR(np.array([w_row]))
        law = sk.RelayNSL(1, -h * fs, h * fs)        # impulse bounds (velocity-level scheme)
        inter = sk.Interaction(law, rel)
        nsds.link(inter, ds)
        inters.append(inter)

    osi = sk.MoreauJeanOSI(p["theta"])
    # MoreauJeanOSI puts an interaction in the active index set only while its *position*
    # output (plus gamma*h*velocity) is <= the activation threshold (0 by default): the logic of
    # a unilateral contact. A friction element is bilateral: it must act whatever the sign of
    # its relative displacement, so keep it always active (otherwise Ff silently drops to 0
    # as soon as y1 - x or y2 - y1 becomes positive).
    osi.setConstraintActivationThreshold(math.inf)
    td = sk.TimeDiscretisation(0.0, h)
    solvers = {"default": None, "avi": sn.SICONOS_RELAY_AVI_CAOFERRIS, "lemke": sn.SICONOS_RELAY_LEMKE,
               "enum": sn.SICONOS_RELAY_ENUM, "pgs": sn.SICONOS_RELAY_PGS}
    sid = solvers[p["relay_solver"]]
    osnspb = sk.Relay() if sid is None else sk.Relay(sid)
    sim = sk.TimeStepping(nsds, td, osi, osnspb)
    return sim, ds, inters, fext_kind


def run_once(p: dict, sk, sn, energy: bool = False) -> dict:
    """One simulation; the wall time covers the stepping loop only."""
    import numpy as np

    h, T, grid = p["dt"], p["t_end"], p["out_grid"]
    n_steps = int(round(T / h))
    if abs(n_steps * h - T) > 1e-9 * T:
        raise BadInput(f"t_end = {T} is not a whole number of steps dt = {h}")
    stride = int(round(grid / h))
    sample_on_steps = stride >= 1 and abs(stride * h - grid) <= 1e-9 * grid
    n_out = int(math.floor(T / grid + 1e-9)) + 1
    if sample_on_steps:
        n_rec = n_steps // stride + 1
    else:                                            # record every step, interpolate afterwards
        stride = 1
        n_rec = n_steps + 1

    sim, ds, inters, fext_kind = build(p, sk, sn)
    q, v = ds.q(), ds.velocity()                     # numpy views on the Siconos vectors
    lam1, lam2 = inters[0].lambda_(1), inters[1].lambda_(1)
    rec = np.empty((n_rec, 7))                       # t, q1, q2, v1, v2, Ff1, Ff2 (relative frame)
    rec[0] = (0.0, q[0], q[1], v[0], v[1], math.nan, math.nan)

    if energy:                                       # untimed diagnostic pass, step-level sums
        return _energy_pass(p, sim, ds, inters, n_steps)

    j = 1
    t0 = time.perf_counter()
    for k in range(1, n_steps + 1):
        sim.computeOneStep()
        if k % stride == 0:
            q, v = ds.q(), ds.velocity()
            rec[j] = (k * h, q[0], q[1], v[0], v[1], -lam1[0] / h, -lam2[0] / h)
            j += 1
        sim.nextStep()
    wall = time.perf_counter() - t0
    t_last = sim.startingTime()                      # after nextStep: the time reached
    if abs(t_last - T) > 1e-6 * max(h, 1e-12) * n_steps:
        raise RuntimeError(f"Siconos ended at t = {t_last}, expected {T}")

    t_rec = rec[:j, 0]
    t_out = np.arange(n_out) * grid
    if sample_on_steps:
        cols = rec[:j]
    else:
        cols = np.column_stack([t_out] + [np.interp(t_out, t_rec, rec[:j, c]) for c in range(1, 7)])
    A, w = p["amplitude"], p["omega"]
    x, xd = A * np.sin(w * t_out), A * w * np.cos(w * t_out)
    return {
        "wall_time_s": wall,
        "fext": fext_kind,
        "n_steps": n_steps,
        "t": t_out,
        "y1": cols[:, 1] + x, "y2": cols[:, 2] + x,
        "v1": cols[:, 3] + xd, "v2": cols[:, 4] + xd,
        "Ff1": cols[:, 5], "Ff2": cols[:, 6],
    }


def _energy_pass(p, sim, ds, inters, n_steps) -> dict:
    """Physical energy balance in absolute coordinates, accumulated step by step.

    E = 1/2 m1 v1^2 + 1/2 m2 v2^2 + 1/2 k1 (y1-x)^2 + 1/2 k2 (y2-y1)^2,
    dE/dt = -(Fel1 + Ff1) x'  (work done by the track)  -  (Ff1 vrel1 + Ff2 vrel2)  (friction),
    with step midpoint values (Ff from the step impulse, velocities averaged over the step).
    """
    h, A, w = p["dt"], p["amplitude"], p["omega"]
    m1, m2, k1, k2 = p["m1"], p["m2"], p["k1"], p["k2"]
    lam1, lam2 = inters[0].lambda_(1), inters[1].lambda_(1)

    def state(t):
        q, v = ds.q(), ds.velocity()
        x, xd = A * math.sin(w * t), A * w * math.cos(w * t)
        return (q[0] + x, q[1] + x, v[0] + xd, v[1] + xd, x, xd)

    def energy(s):
        y1, y2, v1, v2, x, _ = s
        return 0.5 * m1 * v1 ** 2 + 0.5 * m2 * v2 ** 2 + 0.5 * k1 * (y1 - x) ** 2 + 0.5 * k2 * (y2 - y1) ** 2

    s0 = state(0.0)
    e0 = energy(s0)
    work_in = dissipated = 0.0
    neg_diss_steps = 0
    for k in range(1, n_steps + 1):
        sim.computeOneStep()
        s1 = state(k * h)
        ff1, ff2 = -lam1[0] / h, -lam2[0] / h
        y1m, v1m, v2m = 0.5 * (s0[0] + s1[0]), 0.5 * (s0[2] + s1[2]), 0.5 * (s0[3] + s1[3])
        xm, xdm = 0.5 * (s0[4] + s1[4]), 0.5 * (s0[5] + s1[5])
        work_in -= h * (k1 * (y1m - xm) + ff1) * xdm
        d = h * (ff1 * (v1m - xdm) + ff2 * (v2m - v1m))
        dissipated += d
        # with the end-of-step velocity (the one the Relay law constrains) it must be >= 0
        d_end = ff1 * (s1[2] - s1[5]) + ff2 * (s1[3] - s1[2])
        if d_end < -1e-9 * (abs(ff1) + abs(ff2) + 1.0):
            neg_diss_steps += 1
        s0 = s1
        sim.nextStep()
    e1 = energy(s0)
    residual = (e1 - e0) - (work_in - dissipated)
    return {"E0": e0, "E_end": e1, "work_in": work_in, "dissipated": dissipated,
            "residual": residual, "relative_residual": residual / max(abs(work_in), 1e-300),
            "steps_with_negative_dissipation": neg_diss_steps}


# --------------------------------------------------------------------------------------------
# Independent reference for the self-test (scipy, if python3-scipy is installed)
# --------------------------------------------------------------------------------------------

def tanh_reference(p: dict, C: float, t_out):
    """The same model with Ff = fs tanh(C vrel), integrated by scipy's Radau at tight tolerance.

    As C grows it converges to set-valued Coulomb friction (its stick creeps at ~1/C m/s)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    m1, m2, k1, k2, fs1, fs2 = (p[k] for k in ("m1", "m2", "k1", "k2", "fs1", "fs2"))
    A, w = p["amplitude"], p["omega"]

    def rhs(t, z):
        y1, y2, v1, v2 = z
        x, xd = A * math.sin(w * t), A * w * math.cos(w * t)
        f1 = fs1 * math.tanh(C * (v1 - xd))
        f2 = fs2 * math.tanh(C * (v2 - v1))
        return [v1, v2, (-k1 * (y1 - x) - f1 + k2 * (y2 - y1) + f2) / m1, (-k2 * (y2 - y1) - f2) / m2]

    def jac(t, z):
        y1, y2, v1, v2 = z
        xd = A * w * math.cos(w * t)
        g1 = fs1 * C * (1.0 - math.tanh(C * (v1 - xd)) ** 2)
        g2 = fs2 * C * (1.0 - math.tanh(C * (v2 - v1)) ** 2)
        return [[0, 0, 1, 0], [0, 0, 0, 1],
                [-(k1 + k2) / m1, k2 / m1, -(g1 + g2) / m1, g2 / m1],
                [k2 / m2, -k2 / m2, g2 / m2, -g2 / m2]]

    sol = solve_ivp(rhs, (0.0, p["t_end"]), [0.0, 0.0, 0.0, 0.0], method="Radau", jac=jac,
                    rtol=1e-10, atol=1e-12, t_eval=t_out)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol.y


def compare(r: dict, path: str) -> dict:
    """Max abs differences against a caller's trajectory (Siconos interpolated on its times)."""
    import numpy as np

    try:
        with open(path) as f:
            ref = json.load(f)
        t = np.asarray(ref["t"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise BadInput(f"cannot read --reference {path}: {exc}")
    inside = (t >= r["t"][0]) & (t <= r["t"][-1])
    out = {"n_points": int(inside.sum())}
    for key in ("y1", "y2", "v1", "v2"):
        if key in ref:
            mine = np.interp(t[inside], r["t"], r[key])
            out[f"max_abs_d{key}"] = float(np.abs(np.asarray(ref[key], dtype=float)[inside] - mine).max())
    return out


def self_test(base: dict, sk, sn) -> dict:
    import numpy as np

    checks = {}
    ok = True

    # (a) fully stuck case: A = 2 mm, w = 5 rad/s => (m1+m2) A w^2 = 650 N < fs1, m2 A w^2 < fs2.
    p = dict(base, amplitude=0.002, omega=5.0, t_end=10.0, dt=1e-4, out_grid=1e-3)
    r = run_once(p, sk, sn)
    t = r["t"]
    x, xd = p["amplitude"] * np.sin(p["omega"] * t), p["amplitude"] * p["omega"] * np.cos(p["omega"] * t)
    late = t >= 0.5
    vrel1 = np.abs(r["v1"] - xd)[late].max()
    vrel2 = np.abs(r["v2"] - r["v1"])[late].max()
    d1 = (r["y1"] - x)[late]
    d2 = (r["y2"] - r["y1"])[late]
    stick_start = float(t[np.argmax((np.abs(r["v1"] - xd) < 1e-9) & (np.abs(r["v2"] - r["v1"]) < 1e-9))])
    rigid_ok = vrel1 < 1e-9 and vrel2 < 1e-9 and np.ptp(d1) < 1e-9 and np.ptp(d2) < 1e-9
    checks["rigid_track_A2mm"] = {
        "ok": bool(rigid_ok), "first_full_stick_t": stick_start,
        "max_abs_vrel1_after_0.5s": float(vrel1), "max_abs_vrel2_after_0.5s": float(vrel2),
        "spread_y1_minus_x_after_0.5s": float(np.ptp(d1)), "spread_y2_minus_y1_after_0.5s": float(np.ptp(d2)),
        "offset_y1_minus_x": float(d1.mean()), "offset_y2_minus_y1": float(d2.mean()),
    }
    ok &= rigid_ok

    # (b) energy balance (default case) and |Ff| <= fs.
    p = dict(base, dt=1e-4)
    e = run_once(p, sk, sn, energy=True)
    r = run_once(p, sk, sn)
    fmax1 = float(np.nanmax(np.abs(r["Ff1"])))
    fmax2 = float(np.nanmax(np.abs(r["Ff2"])))
    e_ok = abs(e["relative_residual"]) < 1e-3 and e["steps_with_negative_dissipation"] == 0 \
        and fmax1 <= base["fs1"] * (1 + 1e-9) and fmax2 <= base["fs2"] * (1 + 1e-9)
    checks["energy_default_case_dt1e-4"] = dict(e, ok=bool(e_ok), max_abs_Ff1=fmax1, max_abs_Ff2=fmax2)
    ok &= e_ok

    # (c) scipy reference: tanh law with large C (-> Coulomb as C grows), vs Siconos at dt = 1e-4.
    try:
        import scipy  # noqa: F401
        have_scipy = True
    except ImportError:
        have_scipy = False
    if have_scipy:
        p = dict(base, dt=1e-4)
        r = run_once(p, sk, sn)
        ref = {}
        for C in (1e5, 1e6):
            t0 = time.perf_counter()
            z = tanh_reference(p, C, r["t"])
            ref[f"C={C:g}"] = {
                "max_abs_dy1": float(np.abs(z[0] - r["y1"]).max()),
                "max_abs_dy2": float(np.abs(z[1] - r["y2"]).max()),
                "max_abs_dv1": float(np.abs(z[2] - r["v1"]).max()),
                "max_abs_dv2": float(np.abs(z[3] - r["v2"]).max()),
                "max_abs_y1": float(np.abs(z[0]).max()), "max_abs_y2": float(np.abs(z[1]).max()),
                "radau_wall_s": time.perf_counter() - t0,
            }
        lo, hi = ref["C=100000"], ref["C=1e+06"]
        gap_lo = max(lo["max_abs_dy1"], lo["max_abs_dy2"])
        gap_hi = max(hi["max_abs_dy1"], hi["max_abs_dy2"])
        # the gap must shrink as C grows, and be tiny against the response (~25 mm here)
        ref_ok = gap_hi < gap_lo and gap_hi < 1e-3 * max(hi["max_abs_y1"], hi["max_abs_y2"])
        checks["scipy_tanh_reference_dt1e-4"] = dict(ref, ok=bool(ref_ok))
        ok &= ref_ok
    else:
        checks["scipy_tanh_reference_dt1e-4"] = {"ok": None, "skipped": "scipy not importable "
                                                 "(apt-get install python3-scipy)"}
    return {"ok": bool(ok), "checks": checks}


# --------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------

def parse(argv) -> tuple[dict, argparse.Namespace]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json-in", help="JSON file of parameters (keys as the flags, with _ for -); "
                                      "flags given on the command line override it")
    ap.add_argument("--dt", type=float, help=f"time step in s (default {DEFAULTS['dt']})")
    ap.add_argument("--amplitude", type=float, help="track amplitude A in m (default 0.02)")
    ap.add_argument("--omega", type=float, help="track angular frequency in rad/s (default 5)")
    ap.add_argument("--t-end", type=float, help="end time in s (default 10)")
    ap.add_argument("--out-grid", type=float, help="output sampling interval in s (default 1e-3)")
    ap.add_argument("--repeat", type=int, help="run N times, report the median loop wall time")
    ap.add_argument("--theta", type=float, help="MoreauJeanOSI theta (default 0.5)")
    for name in ("m1", "m2", "k1", "k2", "fs1", "fs2"):
        ap.add_argument(f"--{name}", type=float, help=f"default {DEFAULTS[name]:g}")
    ap.add_argument("--relay-solver", choices=["default", "avi", "lemke", "enum", "pgs"],
                    help="Siconos Relay solver (default: Siconos's default, AVI Cao-Ferris)")
    ap.add_argument("--fext", choices=["auto", "plugin", "python"],
                    help="how Siconos evaluates the track force: a C plugin compiled with gcc at "
                         "start-up (auto: if gcc exists), or a Python director callback")
    ap.add_argument("--no-series", action="store_true", help="omit the t/y/v arrays from the JSON")
    ap.add_argument("--forces", action="store_true", help="also output Ff1, Ff2 (N) on the grid")
    ap.add_argument("--energy", action="store_true",
                    help="add an (untimed) step-level energy balance from a separate run")
    ap.add_argument("--reference", help="JSON file with arrays t, y1, y2 (and optionally v1, v2): "
                                        "report the max abs difference, interpolated on its t")
    ap.add_argument("--self-test", action="store_true",
                    help="run the physical checks (rigid track, energy, scipy tanh reference)")
    a = ap.parse_args(argv)

    p = dict(DEFAULTS)
    if a.json_in:
        try:
            with open(a.json_in) as f:
                given = json.load(f)
        except (OSError, ValueError) as exc:
            raise BadInput(f"cannot read --json-in {a.json_in}: {exc}")
        if not isinstance(given, dict):
            raise BadInput("--json-in must hold a JSON object")
        for key, val in given.items():
            key = key.replace("-", "_")
            if key not in DEFAULTS:
                raise BadInput(f"unknown parameter in --json-in: {key}")
            p[key] = val
    for key in DEFAULTS:
        val = getattr(a, key, None)
        if val is not None:
            p[key] = val
    for key in DEFAULTS:
        if key in ("relay_solver", "fext"):
            continue
        try:
            p[key] = int(p[key]) if key == "repeat" else float(p[key])
        except (TypeError, ValueError):
            raise BadInput(f"{key} must be a number, got {p[key]!r}")
        if not math.isfinite(p[key]):
            raise BadInput(f"{key} must be finite")
    for key in ("dt", "t_end", "out_grid", "m1", "m2", "repeat", "omega"):
        if p[key] <= 0:
            raise BadInput(f"{key} must be > 0")
    for key in ("k1", "k2", "fs1", "fs2", "amplitude"):
        if p[key] < 0:
            raise BadInput(f"{key} must be >= 0")
    if not 0.0 <= p["theta"] <= 1.0:
        raise BadInput("theta must be in [0, 1]")
    if p["fext"] not in ("auto", "plugin", "python"):
        raise BadInput(f"unknown fext {p['fext']!r}")
    if p["relay_solver"] not in ("default", "avi", "lemke", "enum", "pgs"):
        raise BadInput(f"unknown relay_solver {p['relay_solver']!r}")
    return p, a


def main(argv=None) -> int:
    try:
        p, a = parse(sys.argv[1:] if argv is None else argv)
    except BadInput as exc:
        _fail(EXIT_BAD_INPUT, str(exc))
    siconos, sk, sn = _import_siconos()
    version = siconos_version(siconos)

    if a.self_test:
        res = self_test(p, sk, sn)
        print(json.dumps({"ok": res["ok"], "siconos_version": version, "self_test": res["checks"]}))
        return 0 if res["ok"] else EXIT_SELFTEST_FAILED

    try:
        runs = [run_once(p, sk, sn) for _ in range(p["repeat"])]
        energy = run_once(p, sk, sn, energy=True) if a.energy else None
        ref_err = compare(runs[-1], a.reference) if a.reference else None
    except BadInput as exc:
        _fail(EXIT_BAD_INPUT, str(exc))
    except Exception as exc:  # noqa: BLE001  (a Siconos failure: report it as JSON, not a traceback)
        _fail(EXIT_SOLVER_FAILED, f"siconos run failed: {type(exc).__name__}: {exc}")
    walls = [r["wall_time_s"] for r in runs]
    r = runs[-1]
    out = {
        "ok": True,
        "siconos_version": version,
        "solver": "siconos TimeStepping, MoreauJeanOSI(theta) + Relay, LagrangianLinearTIDS + 2 LagrangianLinearTIR/RelayNSL",
        "params": p,
        "dt": p["dt"],
        "n_steps": r["n_steps"],
        "fext": r["fext"],
        "wall_time_s": statistics.median(walls),
        "wall_times_s": walls,
    }
    if not a.no_series:
        keys = ["t", "y1", "y2", "v1", "v2"] + (["Ff1", "Ff2"] if a.forces else [])
        for key in keys:
            out[key] = [None if math.isnan(val) else val for val in r[key].tolist()]
    if energy is not None:
        out["energy"] = energy
    if ref_err is not None:
        out["reference_error"] = ref_err
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
