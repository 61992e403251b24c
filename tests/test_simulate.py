"""The public API: bad input gives a `ModelError` naming the argument; failures carry the
partial result; excitations are exact; the Result exports what it promises."""

import math

import numpy as np
import pytest

from stickslip import (
    Harmonic, HarmonicSum, Karnopp, ModelError, Regularized, SampledTrack, SolverError,
    simulate,
)


@pytest.mark.parametrize(
    "kwargs,argument",
    [
        (dict(t_span=0.0), "`t_span`"),
        (dict(t_span=-1.0), "`t_span`"),
        (dict(t_span=(2.0, 1.0)), "`t_span`"),
        (dict(t_span=math.inf), "`t_span`"),
        (dict(t_span="ten"), "`t_span`"),
        (dict(t_span=1.0, rtol=0.0), "`rtol`"),
        (dict(t_span=1.0, atol=-1.0), "`atol`"),
        (dict(t_span=1.0, atol=[1e-6, 1e-6]), "`atol`"),
        (dict(t_span=1.0, atol=[1e-6, 1e-6, 0.0, 1e-6]), "`atol`"),
        (dict(t_span=1.0, atol="tight"), "`atol`"),
        (dict(t_span=1.0, atol=True), "`atol`"),
        (dict(t_span=1.0, integrator="rk4"), "`integrator`"),
        (dict(t_span=1.0, max_steps=0), "`max_steps`"),
        (dict(t_span=1.0, max_step=0.0), "`max_step`"),
        (dict(t_span=1.0, first_step=-1e-3), "`first_step`"),
        (dict(t_span=1.0, q0=[0.0]), "`q0`"),
        (dict(t_span=1.0, v0=[0.0, math.nan]), "`v0`"),
    ],
)
def test_bad_simulate_arguments(seed, seed_input, kwargs, argument):
    with pytest.raises(ModelError, match=argument):
        simulate(seed, seed_input, Karnopp(), **kwargs)


@pytest.mark.parametrize(
    "build,argument",
    [
        (lambda: Karnopp(0.0), "`eta`"),
        (lambda: Karnopp(-1e-6), "`eta` \\(-1e-06\\) must be > 0"),
        (lambda: Regularized(0.0), "`C`"),
        (lambda: Regularized(-9000.0), "`C`"),
        (lambda: Regularized(9000.0, stick_level=1.5), "`stick_level`"),
        (lambda: Harmonic(math.nan, 5.0), "`amplitude`"),
        (lambda: Harmonic(math.inf, 5.0), "`amplitude`"),
        (lambda: Harmonic(0.02, 0.0), "`omega`"),
        (lambda: SampledTrack([0, 1, 2], [0, 1, 2]), "`t`"),
        (lambda: SampledTrack([0, 2, 1, 3], [0, 1, 2, 3]), "increasing"),
    ],
)
def test_bad_component_arguments(build, argument):
    with pytest.raises(ModelError, match=argument):
        build()


def test_bad_types(seed, seed_input):
    with pytest.raises(ModelError, match="`system`"):
        simulate("seed", seed_input, Karnopp(), t_span=1.0)
    with pytest.raises(ModelError, match="`excitation`"):
        simulate(seed, lambda t: 0.0, Karnopp(), t_span=1.0)
    with pytest.raises(ModelError, match="`treatment`"):
        simulate(seed, seed_input, "karnopp", t_span=1.0)


def test_max_steps_failure_keeps_partial_result(seed, seed_input):
    with pytest.raises(SolverError, match="max_steps") as info:
        simulate(seed, seed_input, Regularized(), t_span=10.0, max_steps=100)
    res = info.value.result
    assert info.value.status == "max_steps"
    assert res.stats.n_steps == 100 and res.t.size == 101 and 0 < res.t[-1] < 10.0
    same = simulate(seed, seed_input, Regularized(), t_span=10.0, max_steps=100,
                    raise_on_failure=False)
    assert same.stats.status == "max_steps" and np.array_equal(same.t, res.t)
    assert "max_steps" in same.stats.message


def test_harmonic_derivatives_exact():
    h = HarmonicSum((Harmonic(0.02, 5.0), Harmonic(0.005, 13.0, 0.4)))
    t = np.linspace(0, 3, 7)
    assert np.allclose(h.displacement(t), 0.02 * np.sin(5 * t) + 0.005 * np.sin(13 * t + 0.4))
    assert np.allclose(h.velocity(t), 0.1 * np.cos(5 * t) + 0.065 * np.cos(13 * t + 0.4))
    assert np.allclose(h.acceleration(t), -0.5 * np.sin(5 * t) - 0.845 * np.sin(13 * t + 0.4))


def test_sampled_track_follows_the_samples(seed):
    ts = np.linspace(0, 10, 4001)
    tr = SampledTrack(ts, 0.02 * np.sin(5 * ts))
    t = np.linspace(0.5, 9.5, 101)
    assert np.allclose(tr.displacement(t), 0.02 * np.sin(5 * t), atol=1e-9)
    assert np.allclose(tr.velocity(t), 0.1 * np.cos(5 * t), atol=1e-6)
    assert np.allclose(tr.acceleration(t), -0.5 * np.sin(5 * t), atol=1e-3)
    # at the first sample the spline already runs (a track moving at t0); before it, it holds
    assert tr.velocity(0.0)[0] == pytest.approx(0.1, rel=1e-6)
    assert tr.velocity(-1.0)[0] == 0.0 and tr.displacement(-1.0)[0] == 0.0
    a = simulate(seed, tr, Karnopp(1e-6), t_span=10.0)
    b = simulate(seed, Harmonic(0.02, 5.0), Karnopp(1e-6), t_span=10.0)
    assert abs(a.max_abs()["y2"] - b.max_abs()["y2"]) < 1e-5


def test_dataframe_and_intervals(seed, seed_input):
    res = simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0)
    df = res.to_dataframe()
    assert list(df.columns) == ["t", "x", "xdot", "y1", "y2", "v1", "v2", "vrel1", "vrel2",
                                "Fel1", "Fel2", "Ff1", "Ff2", "mode1", "mode2", "h"]
    assert len(df) == res.stats.n_steps + 1 and math.isnan(df["h"][0])
    assert np.allclose(df["Fel1"], 2.5e6 * (df["y1"] - df["x"]))
    assert np.allclose(df["Fel2"], 2.5e6 * (df["y2"] - df["y1"]))
    assert np.allclose(df["vrel1"], df["v1"] - df["xdot"])
    assert np.allclose(df["h"][1:], np.diff(df["t"]))
    ivs = res.stick_intervals("secondary")
    total = sum(b - a for a, b in ivs)
    assert np.isclose(total / 10.0, res.stick_fraction()[1])
    for a, b in ivs:
        inside = (res.t > a) & (res.t < b)
        assert np.all(res.mode[inside, 1] == 0)
    with pytest.raises(ModelError, match="`element`"):
        res.stick_intervals("tertiary")


def test_result_is_read_only(seed, seed_input):
    res = simulate(seed, seed_input, Karnopp(), t_span=0.1)
    with pytest.raises(ValueError):
        res.q[0, 0] = 1.0


def test_csv_export_round_trip(tmp_path, seed, seed_input):
    import pandas as pd

    res = simulate(seed, seed_input, Karnopp(), t_span=1.0)
    path = tmp_path / "run.csv"
    res.to_csv(path)
    back = pd.read_csv(path)
    assert np.array_equal(back["t"].to_numpy(), res.t)  # %.17g round-trips exactly
    assert np.array_equal(back["Ff2"].to_numpy(), res.Ff[:, 1])
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left


def test_record_false_keeps_counters_and_refuses_time_history(seed, seed_input):
    full = simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0)
    lean = simulate(seed, seed_input, Karnopp(1e-6), t_span=10.0, record=False)
    assert lean.t.size == 2 and lean.t[-1] == 10.0
    assert (lean.stats.n_steps, lean.stats.nfev) == (full.stats.n_steps, full.stats.nfev)
    assert np.array_equal(lean.q[-1], full.q[-1])
    for call in (lean.stick_fraction, lean.max_abs, lean.energy_balance,
                 lambda: lean.stick_intervals(0)):
        with pytest.raises(ModelError, match="record=False"):
            call()
    summ = lean.summary()
    assert summ["max_abs"] is None and summ["n_steps"] == full.stats.n_steps
