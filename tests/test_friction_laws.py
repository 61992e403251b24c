"""Friction laws against their formulas and independent integrations; identification round
trips (known parameters + noise come back within their uncertainties)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from stickslip import Exact, Harmonic, ModelError, seed_2dof, simulate
from stickslip.friction_laws import (
    DAHL_OLSSON_1998, LUGRE_CANUDAS_1995, Coulomb, Dahl, LuGre, Stribeck,
)
from stickslip.identify import fit_law, loops_from_result, read_loops, write_loops

V = np.array([-0.3, -0.02, -1e-3, -1e-5, 1e-5, 1e-3, 0.02, 0.3])


def test_slip_curves_are_their_formulas():
    st = Stribeck(f_coulomb=800.0, f_static=1200.0, v_stribeck=0.01, delta=1.5, viscous=50.0)
    want = np.sign(V) * (800.0 + 400.0 * np.exp(-(np.abs(V) / 0.01) ** 1.5)) + 50.0 * V
    np.testing.assert_allclose(st.slip_force(V), want, rtol=1e-15)
    np.testing.assert_array_equal(Coulomb(300.0).slip_force(V), 300.0 * np.sign(V))
    lg = LUGRE_CANUDAS_1995
    want = np.sign(V) * (1.0 + 0.5 * np.exp(-(V / 1e-3) ** 2)) + 0.4 * V
    np.testing.assert_allclose(lg.slip_force(V), want, rtol=1e-15)
    # limits: Fs at creeping speed, Fc (+ viscous) at speed
    assert st.slip_force(1e-12) == pytest.approx(1200.0)
    assert st.slip_force(10.0) == pytest.approx(800.0 + 500.0)


def _lugre_ode(law, xfun, vfun, t):
    """The LuGre state by scipy (an independent integration of z' = v - sigma0 |v| z / g)."""
    def f(tt, z):
        v = vfun(tt)
        g = law.f_coulomb + (law.f_static - law.f_coulomb) * math.exp(
            -abs(v / law.v_stribeck) ** law.delta)
        return [v - law.sigma0 * abs(v) * z[0] / g]

    sol = solve_ivp(f, (t[0], t[-1]), [0.0], t_eval=t, method="LSODA", rtol=1e-10,
                    atol=1e-14, max_step=1e-4)
    z = sol.y[0]
    v = vfun(t)
    g = law.g(v)
    dz = v - law.sigma0 * np.abs(v) * z / g
    return law.sigma0 * z + law.sigma1 * dz + law.sigma2 * v


def test_lugre_response_against_scipy():
    law = LUGRE_CANUDAS_1995
    t = np.arange(0.0, 2.0, 2e-5)
    xf = lambda tt: 1e-3 * np.sin(2 * np.pi * tt) + 2e-5 * np.sin(2 * np.pi * 9 * tt)  # noqa
    vf = lambda tt: 2e-3 * np.pi * np.cos(2 * np.pi * tt) + 3.6e-4 * np.pi * np.cos(  # noqa
        2 * np.pi * 9 * tt)
    ours = law.response(t, xf(t))
    ref = _lugre_ode(law, xf, vf, t)
    # the response follows the motion interpolated linearly between samples: O(dt^2)
    assert np.abs(ours - ref).max() <= 2e-3 * law.f_static


def test_lugre_steady_state_is_its_stribeck_curve():
    law = LUGRE_CANUDAS_1995
    for v in (2e-4, 1e-3, 5e-3, -3e-3):
        t = np.linspace(0.0, 2.0, 20001)
        F = law.response(t, v * t)
        assert F[-1] == pytest.approx(float(law.slip_force(v)), rel=1e-9)


def test_lugre_presliding_stiffness_is_sigma0():
    law = LUGRE_CANUDAS_1995
    t = np.linspace(0.0, 1.0, 1001)
    x = 1e-8 * t  # 10 nm (a thousandth of Fc / sigma0) at 10 nm/s: F = sigma0 x to
    # O(sigma0 x / Fc) and O(sigma1 v / x) -- 1e-3 and 2e-6 relative here
    F = law.response(t, x)
    slope = np.polyfit(x[100:], F[100:], 1)[0]
    assert slope == pytest.approx(law.sigma0, rel=1e-3)


def test_dahl_closed_form_and_rate_independence():
    law = DAHL_OLSSON_1998
    t = np.linspace(0.0, 1.0, 2001)
    x = 4e-5 * t  # monotone from rest: F = Fc (1 - exp(-sigma0 x / Fc))
    np.testing.assert_allclose(law.response(t, x), 1.0 - np.exp(-1e5 * x), atol=1e-12)
    xs = 5e-5 * np.sin(2 * np.pi * t)
    a = law.response(t, xs)
    b = law.response(2.0 * t, xs)  # the same path twice as slowly
    np.testing.assert_allclose(a, b, atol=1e-14)
    # dF/dx = sigma0 (1 - F / Fc)^alpha from rest, solved by hand: alpha 1/2 reaches Fc at
    # x = 2 Fc / sigma0 and stays; alpha 2 tends to it as 1 / (1 + sigma0 x / Fc)
    k = 1e5 * x
    np.testing.assert_allclose(Dahl(1e5, 1.0, 0.5).response(t, x),
                               1.0 - np.clip(1.0 - 0.5 * k, 0.0, None) ** 2, atol=1e-12)
    np.testing.assert_allclose(Dahl(1e5, 1.0, 2.0).response(t, x), 1.0 - 1.0 / (1.0 + k),
                               atol=1e-12)


def test_bad_law_parameters():
    with pytest.raises(ModelError, match="f_static"):
        Stribeck(f_coulomb=2.0, f_static=1.0, v_stribeck=1e-3)
    with pytest.raises(ModelError, match="v_stribeck"):
        LuGre(1e5, 300.0, 0.4, 1.0, 1.5, 0.0)
    with pytest.raises(ModelError, match="sigma1"):
        LuGre(1e5, -1.0, 0.4, 1.0, 1.5, 1e-3)
    with pytest.raises(ModelError, match="`t`"):
        Coulomb(1.0).response([0.0, 0.0, 1.0], [0.0, 1.0, 2.0])


# ------------------------------------------------------------------------------------------
# identification: known parameters + noise come back within their uncertainties
# ------------------------------------------------------------------------------------------
T = np.arange(0.0, 10.0, 1e-3)
SMALL = 1e-3 * np.sin(2 * np.pi * 0.5 * T) + 5e-6 * np.sin(2 * np.pi * 7 * T)
LARGE = 0.01 * np.sin(2 * np.pi * T)
CASES = [
    ("coulomb", Coulomb(5000.0), LARGE, 50.0),
    ("stribeck", Stribeck(1000.0, 1500.0, 0.01, 2.0, 200.0), LARGE, 10.0),
    ("dahl", DAHL_OLSSON_1998, SMALL, 0.01),
    ("lugre", LUGRE_CANUDAS_1995, SMALL, 0.01),
]


@pytest.mark.parametrize("name, law, x, noise", CASES, ids=[c[0] for c in CASES])
def test_identification_round_trip(name, law, x, noise):
    rng = np.random.default_rng(4)
    F = law.response(T, x) + rng.normal(0.0, noise, T.size)
    fit = fit_law(name, T, x, F)
    for n, v, s in zip(fit.names, fit.values, fit.stderr):
        true = getattr(law, n)
        assert 0 < s < np.inf, n
        assert abs(v - true) <= 4.0 * s, f"{n}: {v} vs {true} +- {s}"
    assert fit.rms == pytest.approx(noise, rel=0.05)  # the residual is the noise
    # held out: another motion, the fitted law predicts it to the noise level
    x2 = 0.7 * x[::-1].copy()
    F2 = law.response(T, x2) + rng.normal(0.0, noise, T.size)
    assert fit.score(T, x2, F2)["rms_N"] <= 1.1 * noise


def test_coulomb_identified_from_a_simulated_damper(tmp_path):
    res = simulate(seed_2dof(), Harmonic(0.02, 5.0), Exact(dt_out=1e-4), t_span=10.0)
    t, x, F = loops_from_result(res, "secondary")
    write_loops(tmp_path / "loops.csv", t, x, F)
    t2, x2, F2 = read_loops(tmp_path / "loops.csv")
    np.testing.assert_array_equal(F2, F)
    fit = fit_law("coulomb", t2, x2, F2)
    assert fit.values[0] == pytest.approx(5000.0, rel=1e-3)  # Table 1: FslipMax 5000 N
    assert fit.n_used < t.size  # the stuck samples left out


def test_identification_errors(tmp_path):
    with pytest.raises(ModelError, match="`law`"):
        fit_law("magic", T, LARGE, LARGE)
    with pytest.raises(ModelError, match="not a parameter"):
        fit_law("coulomb", T, LARGE, LARGE, fixed={"sigma0": 1.0})
    with pytest.raises(ModelError, match="`F`"):
        fit_law("coulomb", T, LARGE, LARGE[:-1])
    bad = tmp_path / "bad.csv"
    bad.write_text("time,disp,force\n0,0,0\n1,1,1\n2,2,2\n")
    with pytest.raises(ModelError, match="no column 't'"):
        read_loops(bad)


def test_cli_fit(tmp_path, capsys):
    import json

    from stickslip.cli import main

    law = Stribeck(1000.0, 1500.0, 0.01, 2.0, 200.0)
    F = law.response(T, LARGE) + np.random.default_rng(2).normal(0.0, 10.0, T.size)
    write_loops(tmp_path / "loops.csv", T, LARGE, F)
    main(["fit", str(tmp_path / "loops.csv"), "--law", "stribeck", "--out",
          str(tmp_path / "fit")])  # (success returns; errors exit)
    assert "stribeck: f_coulomb = " in capsys.readouterr().out
    info = json.loads((tmp_path / "fit" / "fit.json").read_text())
    p = info["parameters"]
    assert abs(p["f_static"]["value"] - 1500.0) <= 4 * p["f_static"]["stderr"]
    assert p["v_stribeck"]["units"] == "m/s" and info["fixed"] == {"delta": 2.0}
    assert (tmp_path / "fit" / "fit.png").stat().st_size > 10_000
    rows = (tmp_path / "fit" / "fit.csv").read_text().splitlines()
    assert rows[0] == "t,x,F,F_fit,residual" and len(rows) == T.size + 1
    with pytest.raises(SystemExit) as e:
        main(["fit", str(tmp_path / "loops.csv"), "--law", "dahl", "--free", "sigma9",
              "--out", str(tmp_path / "fit")])
    assert e.value.code == 2 and "sigma9" in capsys.readouterr().err


def test_seed_study_of_friction_laws():
    from stickslip.seed.laws import friction_law_study, stribeck_2dof

    sy = stribeck_2dof()
    assert list(sy.fs_max) == [5000.0, 5000.0] and list(sy.f_kinetic) == [3500.0, 3500.0]
    rows, res = friction_law_study(t_end=2.0, min_time_s=0.0)
    assert [r["law"] for r in rows] == ["Coulomb", "Stribeck", "LuGre"]
    for r in rows:
        assert r["status"] == "success" and r["wall_time_s"] > 0
    for law in ("Coulomb", "Stribeck"):  # set-valued: within the static limit, and stuck
        assert np.abs(res[law].Ff).max() <= 5000.0 * (1 + 1e-9)
        assert min(rows[["Coulomb", "Stribeck"].index(law)]["stick_fraction"].values()) > 0.1
    for law in res:
        assert abs(res[law].energy_balance()["relative"]) < 1e-3
    assert res["Coulomb"].stats.n_events > 0 and rows[2]["n_events"] == 0
