"""A learned slip law (the seed's §5.4): fitted to loops a known law generates, held-out error
bounded, evaluated in the compiled kernels exactly as in Python, and a simulation with it beside
the law that generated the data."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import (
    Body, BodyPoint, Exact, FrictionElement, Harmonic, Karnopp, ModelError, Regularized, Spring,
    System, TrackPoint, simulate,
)
from stickslip.friction_laws import Stribeck
from stickslip.learned import LearnedLaw, fit_learned

TRUE = Stribeck(f_coulomb=600.0, f_static=900.0, v_stribeck=0.02, delta=1.5, viscous=300.0)
T = np.arange(0.0, 20.0, 1e-3)
# strokes of growing speed: the loops cover |v| up to ~0.19 m/s
X = (0.01 + 0.02 * T / T[-1]) * np.sin(2 * np.pi * 1.0 * T)


@pytest.fixture(scope="module")
def fitted():
    rng = np.random.default_rng(3)
    F = TRUE.response(T, X) + rng.normal(0.0, 5.0, T.size)
    return fit_learned(T, X, F, hidden=16, holdout=0.25, seed=0)


def test_learned_law_fits_and_generalizes(fitted):
    # the noise is 5 N: fitted and held-out errors at the noise level
    assert fitted.train["rms_N"] < 1.1 * 5.0 and fitted.held_out["rms_N"] < 1.15 * 5.0
    assert fitted.held_out["r2"] > 0.999
    # the curve, not only the samples: within 0.5 % of Fs over the fitted speeds
    v = np.linspace(0.001, 0.15, 75)
    for s in (1.0, -1.0):
        err = np.abs(fitted.law.slip_force(s * v) - TRUE.slip_force(s * v))
        assert err.max() < 0.005 * TRUE.f_static


def _system(law=None):
    kw = dict(slip_law=law) if law is not None else dict(v_stribeck=0.02, delta=1.5,
                                                         viscous=300.0)
    return System(bodies=(Body("m", 500.0),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), 2e5),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), 900.0, 600.0, **kw)))


def test_kernel_evaluates_the_network_as_python(fitted):
    res = simulate(_system(fitted.law), Harmonic(0.01, 12.0), Karnopp(1e-4), t_span=1.0)
    slip = res.mode[:, 0] != 0
    assert slip.any() and (~slip).any()
    np.testing.assert_allclose(res.Ff[slip, 0], fitted.law.slip_force(res.vrel[slip, 0]),
                               rtol=1e-12, atol=1e-9)
    assert np.all(np.abs(res.Ff[~slip, 0]) <= 900.0 * (1 + 1e-12))  # set-valued stick


def test_simulation_with_the_learned_law_beside_the_true_one(fitted):
    exc = Harmonic(0.01, 12.0)
    ref = simulate(_system(), exc, Karnopp(1e-4), t_span=2.0, rtol=1e-10)
    lrn = simulate(_system(fitted.law), exc, Karnopp(1e-4), t_span=2.0, rtol=1e-10)
    x_ref = np.interp(lrn.t, ref.t, ref.q[:, 0])
    err = np.abs(lrn.q[:, 0] - x_ref).max()
    assert err < 0.02 * np.abs(ref.q[:, 0]).max()
    tz = simulate(_system(fitted.law), exc, Regularized(3e3), t_span=0.5)
    assert np.all(np.isfinite(tz.q))


def test_learned_law_round_trip_and_errors(tmp_path, fitted):
    fitted.law.to_file(tmp_path / "law.json")
    back = LearnedLaw.from_file(tmp_path / "law.json")
    v = np.linspace(-0.1, 0.1, 11)
    np.testing.assert_array_equal(back.slip_force(v), fitted.law.slip_force(v))
    with pytest.raises(ModelError, match="slip_law"):
        FrictionElement("f", BodyPoint("m"), TrackPoint(), 900.0, slip_law="stribeck")
    with pytest.raises(ModelError, match="replaces the Stribeck law"):
        FrictionElement("f", BodyPoint("m"), TrackPoint(), 900.0, v_stribeck=0.01,
                        slip_law=fitted.law)
    with pytest.raises(ModelError, match="learned slip law"):
        simulate(_system(fitted.law), Harmonic(0.01, 12.0), Exact("expm"), t_span=0.1)
    with pytest.raises(ModelError, match="hidden"):
        fit_learned(T, X, X, hidden=0)
    (tmp_path / "bad.json").write_text("{")
    with pytest.raises(ModelError, match="not JSON"):
        LearnedLaw.from_file(tmp_path / "bad.json")


def test_cli_fit_learned(tmp_path, capsys):
    import json

    from stickslip.cli import main
    from stickslip.identify import write_loops

    F = TRUE.response(T, X) + np.random.default_rng(5).normal(0.0, 5.0, T.size)
    write_loops(tmp_path / "loops.csv", T, X, F)
    main(["fit", str(tmp_path / "loops.csv"), "--law", "learned", "--hidden", "12",
          "--out", str(tmp_path / "out")])
    assert "held out rms" in capsys.readouterr().out
    info = json.loads((tmp_path / "out" / "fit.json").read_text())
    assert info["hidden"] == 12 and info["held_out"]["rms_N"] < 1.15 * 5.0
    law = LearnedLaw.from_file(tmp_path / "out" / "learned.json")
    assert law.hidden == 12 and (tmp_path / "out" / "fit.png").stat().st_size > 10_000
    with pytest.raises(SystemExit) as e:
        main(["fit", str(tmp_path / "loops.csv"), "--law", "learned", "--fix", "delta=2",
              "--out", str(tmp_path / "out")])
    assert e.value.code == 2


def _stroke_friction(v, x):
    """A friction that grows along the stroke: ``sign(v) (600 + 4e5 x^2)`` N (+360 N at 30 mm)."""
    return np.sign(v) * (600.0 + 4e5 * x ** 2)


def test_learned_law_with_the_displacement_as_input():
    v = np.gradient(X, T)
    F = _stroke_friction(v, X) + np.random.default_rng(7).normal(0.0, 5.0, T.size)
    with_x = fit_learned(T, X, F, hidden=12, holdout=0.25, seed=0, displacement=True)
    without = fit_learned(T, X, F, hidden=12, holdout=0.25, seed=0)
    assert with_x.law.displacement and not without.law.displacement
    assert with_x.held_out["rms_N"] < 1.2 * 5.0  # the noise: the stroke dependence learned
    assert without.held_out["rms_N"] > 10 * 5.0  # a law of v alone cannot follow it
    x = np.linspace(-0.025, 0.025, 11)
    for s in (1.0, -1.0):
        err = np.abs(with_x.law.slip_force(s * 0.05 + 0 * x, x) - _stroke_friction(s, x))
        assert err.max() < 10.0
    with pytest.raises(ModelError, match="give `x`"):
        with_x.law.slip_force(np.array([0.1]))
    back = LearnedLaw.from_dict(with_x.law.to_dict())
    np.testing.assert_array_equal(back.slip_force(v, X), with_x.law.slip_force(v, X))


def test_kernels_evaluate_a_displacement_law_as_python():
    """Karnopp and Exact read the relative displacement inside the kernels: their slip forces
    equal the Python law at each slipping row's (vrel, deflection)."""
    from stickslip.ride import damper

    law = LearnedLaw(v_scale=0.05, f_scale=100.0, wv=[-1.0, 2.0], ws=[0.2, 0.0],
                     b1=[0.5, 0.0], w2=[3.0, 1.0], b2=6.0, wx=[0.0, -0.8], x_scale=0.01)
    sy = System(bodies=(Body("m", 500.0),), elements=(
        Spring("k", BodyPoint("m"), TrackPoint(), 2e5),
        FrictionElement("f", BodyPoint("m"), TrackPoint(), 1200.0, 600.0, slip_law=law)))
    for tr, kw in ((Karnopp(1e-5), {}), (Exact(), dict(rtol=1e-12, atol=1e-15))):
        res = simulate(sy, Harmonic(0.02, 12.0), tr, t_span=1.0, **kw)
        d = damper(res, "f")
        slip = (res.mode[:, 0] != 0) & ~res.is_event
        assert slip.sum() > 100 and (np.ptp(d.deflection[slip]) > 0.005)
        np.testing.assert_allclose(res.Ff[slip, 0],
                                   law.slip_force(res.vrel[slip, 0], d.deflection[slip]),
                                   rtol=1e-9, atol=1e-8)
        assert np.all(np.abs(res.Ff[:, 0]) <= 1200.0 * (1 + 1e-9))


def test_cli_displacement_only_for_learned(tmp_path, capsys):
    from stickslip.cli import main

    with pytest.raises(SystemExit) as e:
        main(["fit", str(tmp_path / "none.csv"), "--law", "stribeck", "--displacement",
              "--out", str(tmp_path / "x")])
    assert e.value.code == 2 and "--displacement" in capsys.readouterr().err
