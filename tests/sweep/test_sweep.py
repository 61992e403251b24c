"""Sweeps: the dataset equals single `simulate` calls; Fig. 8's shape; resume; Dask; failures."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from stickslip import Exact, Harmonic, Karnopp, ModelError, Regularized, seed_2dof, simulate
from stickslip.cli import main
from stickslip.sweep import Dask, Processes, omega_grid, open_sweep, read_journal, sweep

TREATMENTS = ["tanh", "karnopp", "exact"]
COUNTERS = ("n_steps", "n_rejected", "nfev", "n_events")


def _treatment(name, C=9000.0, eta=1e-6):
    return {"tanh": Regularized(C), "karnopp": Karnopp(eta), "exact": Exact()}[name]


def seed_sweep(omega, amplitude, treatments, params=None, **kw):
    """The seed's sweep: the seed preset under a Harmonic, axes amplitude x omega (x params)."""
    return sweep({"amplitude": amplitude, "omega": omega, **(params or {})}, treatments, **kw)


@pytest.fixture(scope="module")
def small():
    om = omega_grid(2.0, 40.0, 3)
    ds = seed_sweep(om, [0.002, 0.02], TREATMENTS, t_end=1.5, engine=Processes(1), progress=False)
    return om, ds


def test_dataset_dims_coords_units(small):
    om, ds = small
    assert ds.nfev.dims == ("treatment", "amplitude", "omega")
    assert ds.stick_fraction.dims == ("treatment", "amplitude", "omega", "element")
    assert ds.max_abs_Ff.dims == ("treatment", "amplitude", "omega", "element")
    assert ds.max_abs_y.dims == ("treatment", "amplitude", "omega", "dof")
    assert list(ds.treatment.values) == TREATMENTS
    np.testing.assert_array_equal(ds.omega.values, om)
    np.testing.assert_array_equal(ds.amplitude.values, [0.002, 0.02])
    assert list(ds.element.values) == ["primary", "secondary"]
    assert list(ds.dof.values) == ["y1", "y2"]
    units = {"omega": "rad/s", "amplitude": "m", "wall_time_s": "s", "max_abs_y": "m",
             "max_abs_Ff": "N", "stick_fraction": "1", "nfev": "1"}
    for name, unit in units.items():
        assert ds[name].attrs["units"] == unit, name
    for name in ("wall_time_s", "n_steps", "n_rejected", "nfev", "n_events", "stick_fraction",
                 "max_abs_y", "max_abs_Ff", "status"):
        assert name in ds
    assert ds.attrs["t_end"] == 1.5 and ds.attrs["rtol"] == 1e-8
    assert (ds.status == "success").all()
    assert (ds.wall_time_s > 0).all()


def test_values_equal_single_simulate_calls(small):
    """Every counter exactly, every metric exactly (the same deterministic computation)."""
    om, ds = small
    system = seed_2dof()
    for tname in TREATMENTS:
        for A in (0.002, 0.02):
            for w in om:
                res = simulate(system, Harmonic(A, w), _treatment(tname), t_span=1.5)
                p = ds.sel(treatment=tname, amplitude=A, omega=w)
                for c in COUNTERS:
                    assert int(p[c]) == getattr(res.stats, c), (tname, A, w, c)
                np.testing.assert_array_equal(p.stick_fraction.values, res.stick_fraction())
                ma = res.max_abs()
                np.testing.assert_array_equal(p.max_abs_y.values, [ma["y1"], ma["y2"]])
                np.testing.assert_array_equal(p.max_abs_Ff.values, [ma["Ff1"], ma["Ff2"]])
                assert str(p.status.values) == res.stats.status


def test_params_add_dimensions_and_are_computed_once():
    om = [3.0, 30.0]
    ds = seed_sweep(om, [0.02], ["tanh", "karnopp"], params={"eta": [1e-4, 1e-6], "m2": [8e3, 1.2e4]},
               t_end=1.0, record=False, engine=Processes(1), progress=False)
    assert ds.nfev.dims == ("treatment", "amplitude", "omega", "eta", "m2")
    assert ds.eta.attrs["units"] == "m/s" and ds.m2.attrs["units"] == "kg"
    # tanh does not depend on eta: computed once per (omega, m2), repeated along eta
    assert ds.attrs["n_computed"] == 2 * 2 + 2 * 2 * 2
    t = ds.nfev.sel(treatment="tanh")
    np.testing.assert_array_equal(t.sel(eta=1e-4).values, t.sel(eta=1e-6).values)
    # a model parameter reaches the model
    res = simulate(seed_2dof(m2=8e3), Harmonic(0.02, 30.0), Karnopp(1e-4), t_span=1.0)
    p = ds.sel(treatment="karnopp", amplitude=0.02, omega=30.0, eta=1e-4, m2=8e3)
    assert int(p.nfev) == res.stats.nfev and int(p.n_steps) == res.stats.n_steps
    # record=False: the metrics that need the step history are NaN, not wrong
    assert np.isnan(ds.stick_fraction).all() and np.isnan(ds.max_abs_y).all()


def test_fig8_shape_on_rhs_evaluation_ratios():
    """Seed Fig. 8, machine-independent: long stick (A = 2 mm, omega <= 2) makes the
    regularized model >= 10x as costly; mostly slip (A = 20 mm, omega >= 20) <= 1.5x."""
    low = seed_sweep([1.0, 1.4, 2.0], [0.002], ["tanh", "karnopp"], t_end=10.0, record=False,
                engine=Processes(1), progress=False)
    r = low.nfev.sel(treatment="tanh") / low.nfev.sel(treatment="karnopp")
    assert (r >= 10).all(), r.values
    high = seed_sweep([20.0, 45.0, 100.0], [0.02], ["tanh", "karnopp"], t_end=10.0, record=False,
                 engine=Processes(1), progress=False)
    r = high.nfev.sel(treatment="tanh") / high.nfev.sel(treatment="karnopp")
    assert (r <= 1.5).all(), r.values


def test_failing_point_is_recorded_not_fatal():
    ds = seed_sweep([5.0, 50.0], [0.02], ["tanh", "karnopp"], params={"max_steps": [40, 10_000_000]},
               t_end=1.0, engine=Processes(1), progress=False)
    bad = ds.sel(max_steps=40)
    assert (bad.status == "max_steps").all()
    assert (bad.n_steps == 40).all()
    assert all("max_steps" in str(m) for m in bad.message.values.ravel())
    assert (bad.t_reached_s < 1.0).all()
    good = ds.sel(max_steps=10_000_000)
    assert (good.status == "success").all() and (good.message == "").all()


def test_dask_local_cluster_equals_local():
    om = omega_grid(2.0, 50.0, 4)
    kw = dict(t_end=1.0, record=True, progress=False)
    local = seed_sweep(om, [0.02], ["tanh", "karnopp"], engine=Processes(1), **kw)
    dask = seed_sweep(om, [0.02], ["tanh", "karnopp"],
                 engine=Dask(n_workers=2, processes=False), batch_size=2, **kw)
    assert dask.attrs["engine"].startswith("Dask LocalCluster")
    for v in COUNTERS + ("stick_fraction", "max_abs_y", "max_abs_Ff", "status"):
        np.testing.assert_array_equal(dask[v].values, local[v].values, err_msg=v)


def test_a_dask_sweep_beside_another_cluster_stays_quiet():
    """With port 8787 taken (another Dask cluster on the machine, e.g. a second sweep), the
    sweep's LocalCluster neither fails nor warns (distributed's "Port 8787 is already in use"
    reached the CLI's stderr beside its one-line messages)."""
    import socket
    import warnings

    holder = socket.socket()
    try:
        holder.bind(("", 8787))
        holder.listen(1)
    except OSError:  # already taken by someone else: the condition holds anyway
        pass
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = seed_sweep(omega_grid(2.0, 5.0, 2), [0.02], ["karnopp"], t_end=0.5,
                            progress=False, engine=Dask(n_workers=1, processes=False))
    finally:
        holder.close()
    assert (ds.status == "success").all()
    assert not [w for w in caught if "already in use" in str(w.message)], \
        [str(w.message) for w in caught]


def test_local_processes_equal_in_process():
    om = omega_grid(2.0, 50.0, 4)
    a = seed_sweep(om, [0.02], ["karnopp"], t_end=1.0, engine=Processes(1), progress=False)
    b = seed_sweep(om, [0.02], ["karnopp"], t_end=1.0, engine=Processes(2), batch_size=1,
              progress=False)
    for v in COUNTERS + ("stick_fraction", "max_abs_y"):
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


_KILLED_SWEEP = textwrap.dedent("""
    import sys
    from stickslip.sweep import Processes, omega_grid, sweep
    sweep({"amplitude": [0.002, 0.02], "omega": omega_grid(1.0, 100.0, 40)},
          ["tanh", "karnopp"], t_end=4.0, record=False, out=sys.argv[1], engine=Processes(2),
          batch_size=2, progress=False)
""")


def test_resume_after_kill_loses_nothing_and_recomputes_nothing(tmp_path):
    out = tmp_path / "sweep.nc"
    journal = tmp_path / "sweep.nc.journal.jsonl"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_SWEEP, str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if journal.exists() and len(read_journal(journal)) >= 8:
                break
            time.sleep(0.005)
        assert proc.poll() is None, "the sweep finished before it could be killed"
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert not out.exists()  # killed before the end: no (partial) dataset
    saved = read_journal(journal)
    n_total = 40 * 2 * 2
    assert 8 <= len(saved) < n_total

    resumed = seed_sweep(omega_grid(1.0, 100.0, 40), [0.002, 0.02], ["tanh", "karnopp"], t_end=4.0,
                    record=False, out=out, engine=Processes(1), progress=False)
    assert resumed.attrs["n_reused"] == len(saved)
    assert resumed.attrs["n_computed"] == n_total - len(saved)
    # the journal now holds each point exactly once: nothing was computed twice
    lines = [json.loads(x) for x in journal.read_text().splitlines()[1:]]
    assert len(lines) == n_total == len(read_journal(journal))

    fresh = seed_sweep(omega_grid(1.0, 100.0, 40), [0.002, 0.02], ["tanh", "karnopp"], t_end=4.0,
                  record=False, engine=Processes(1), progress=False)
    for v in COUNTERS + ("status", "t_reached_s"):
        np.testing.assert_array_equal(resumed[v].values, fresh[v].values, err_msg=v)
    on_disk = open_sweep(out)
    for v in COUNTERS + ("status",):
        np.testing.assert_array_equal(on_disk[v].values, fresh[v].values, err_msg=v)
    # a second rerun computes nothing
    again = seed_sweep(omega_grid(1.0, 100.0, 40), [0.002, 0.02], ["tanh", "karnopp"], t_end=4.0,
                  record=False, out=out, engine=Processes(1), progress=False)
    assert again.attrs["n_computed"] == 0


def test_journal_repairs_torn_last_line(tmp_path, capsys):
    out = tmp_path / "s.nc"
    seed_sweep([5.0, 9.0], [0.02], ["karnopp"], t_end=0.5, out=out, engine=Processes(1),
          progress=False)
    j = tmp_path / "s.nc.journal.jsonl"
    text = j.read_text().splitlines(keepends=True)
    j.write_text("".join(text[:-1]) + text[-1][: len(text[-1]) // 2])  # torn by a kill
    assert len(read_journal(j)) == 1
    ds = seed_sweep([5.0, 9.0], [0.02], ["karnopp"], t_end=0.5, out=out, engine=Processes(1),
                    progress=False)
    assert ds.attrs["n_computed"] == 1 and ds.attrs["n_reused"] == 1
    # the torn tail was cut off once (nothing appended onto it): every line is whole JSON
    lines = j.read_text().splitlines()
    assert len(lines) == 3 and all(json.loads(x) for x in lines)
    assert "torn line" in capsys.readouterr().err


def test_netcdf_round_trip(tmp_path, small):
    _, ds = small
    out = tmp_path / "rt.nc"
    ds2 = seed_sweep(ds.omega.values, ds.amplitude.values, list(ds.treatment.values), t_end=1.5,
                out=out, engine=Processes(1), progress=False)
    back = open_sweep(out)
    assert list(back.treatment.values) == list(ds2.treatment.values)
    for v in COUNTERS + ("status", "stick_fraction", "max_abs_y"):
        np.testing.assert_array_equal(back[v].values, ds2[v].values, err_msg=v)
    assert back.max_abs_Ff.attrs["units"] == "N" and back.omega.attrs["units"] == "rad/s"


def test_exact_points_count_events():
    ds = seed_sweep([5.0], [0.02], ["exact"], t_end=2.0, engine=Processes(1), progress=False)
    assert int(ds.n_events.squeeze()) > 0
    assert str(ds.status.squeeze().values) == "success"


@pytest.mark.parametrize("kwargs, match", [
    (dict(treatments=["coulomb"]), "treatments"),
    (dict(params={"foo": [1.0]}), "not a parameter"),
    (dict(params={"treatment": [1.0]}), "built-in dimension"),
    (dict(params={"eta": [1e-4, 1e-4]}), "repeated"),
    (dict(params={"eta": [-1.0]}), "eta"),
    (dict(omega=[1.0, 1.0]), "repeated"),
    (dict(omega=[0.0, 1.0]), "omega"),
    (dict(t_end=-1.0), "t_end"),
    (dict(repeat=0), "repeat"),
    (dict(out="x.csv"), "must end in"),
    (dict(engine="dask"), "engine"),
])
def test_bad_input_raises_model_error(kwargs, match):
    args = dict(omega=[5.0], amplitude=[0.02], treatments=["karnopp"], t_end=1.0,
                progress=False)
    args.update(kwargs)
    with pytest.raises(ModelError, match=match):
        seed_sweep(**args)


def test_omega_grid():
    np.testing.assert_allclose(omega_grid(1, 100, 3), [1, 10, 100])
    np.testing.assert_allclose(omega_grid(1, 3, 3, "linear"), [1, 2, 3])
    with pytest.raises(ModelError, match="grid"):
        omega_grid(1, 3, 3, "cubic")
    with pytest.raises(ModelError, match="omega_max"):
        omega_grid(3, 1, 3)


def test_cli_sweep(tmp_path, capsys):
    out = tmp_path / "cli.nc"
    main(["sweep", "--amplitudes", "0.002,0.02", "--omega-min", "2", "--omega-max", "20",
          "--n-omega", "3", "--treatments", "tanh,karnopp", "--t-end", "0.5", "--param",
          "eta=1e-4,1e-6", "--workers", "1", "--quiet", "--out", str(out)])
    line = capsys.readouterr().out
    assert "wrote" in line and "all succeeded" in line
    ds = open_sweep(out)
    assert ds.nfev.dims == ("treatment", "amplitude", "omega", "eta")


@pytest.mark.parametrize("argv, match", [
    (["--amplitudes", "0.02,abc"], "--amplitudes"),
    (["--omega-min", "-1"], "--omega-min"),
    (["--param", "eta"], "NAME=v1"),
    (["--param", "bogus=1"], "not a parameter"),
    (["--scheduler", "tcp://x:1", "--dask-workers", "2"], "exclude"),
])
def test_cli_sweep_bad_input_exits_2(tmp_path, capsys, argv, match):
    with pytest.raises(SystemExit) as exc:
        main(["sweep", "--n-omega", "2", "--out", str(tmp_path / "x.nc")] + argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err


def pitching_frame(k_front: float = 2e5):
    """Not the seed: one pitching frame on two delayed track inputs, a spring and a friction
    element at each end."""
    from stickslip import Body, BodyPoint, FrictionElement, Spring, System, TrackPoint

    f, r = BodyPoint("frame", 1.0), BodyPoint("frame", -1.0)
    return System((Body("frame", 800.0, pitch_inertia=300.0),),
                  (Spring("kf", f, TrackPoint(0), k_front), Spring("kr", r, TrackPoint(1), 2e5),
                   FrictionElement("front", f, TrackPoint(0), 400.0),
                   FrictionElement("rear", r, TrackPoint(1), 300.0)),
                  input_delays=(0.0, 0.1))


def sampled_bump(depth: float = 0.01):
    """Not a harmonic: a sampled Gaussian bump of the given depth (m)."""
    from stickslip import SampledTrack

    t = np.linspace(0.0, 2.0, 401)
    return SampledTrack(t, depth * np.exp(-(((t - 0.3) / 0.05) ** 2)))


def test_any_system_under_any_excitation():
    axes = {"depth": [0.005, 0.01], "k_front": [1e5, 2e5]}
    ds = sweep(axes, ["karnopp", "exact"], system=pitching_frame, excitation=sampled_bump,
               t_end=0.8, engine=Processes(1), progress=False)
    assert ds.nfev.dims == ("treatment", "depth", "k_front")
    # names and descriptions come from the structure, not from the seed
    assert list(ds.element.values) == ["front", "rear"]
    assert list(ds.dof.values) == ["y1", "theta1"]
    assert "frame" in str(ds.element_description.values[0])
    assert "pitch" in str(ds.dof_description.values[1])
    assert ds.depth.attrs["consumer"] == "excitation" and ds.k_front.attrs["consumer"] == "system"
    assert ds.attrs["excitation"].endswith("sampled_bump")
    for d in axes["depth"]:
        for k in axes["k_front"]:
            for tname, tr in (("karnopp", Karnopp(1e-6)), ("exact", Exact())):
                res = simulate(pitching_frame(k), sampled_bump(d), tr, t_span=0.8)
                p = ds.sel(treatment=tname, depth=d, k_front=k)
                assert int(p.nfev) == res.stats.nfev and int(p.n_events) == res.stats.n_events
                np.testing.assert_array_equal(p.stick_fraction.values, res.stick_fraction())
    assert (ds.status == "success").all()


def test_a_run_that_fails_before_any_point_leaves_no_journal(tmp_path):
    """(A dead Dask scheduler fails inside the engine, before the first batch.)"""
    from stickslip.sweep.journal import Journal

    path = tmp_path / "s.nc.journal.jsonl"
    with pytest.raises(RuntimeError):
        with Journal(path):
            raise RuntimeError("cannot connect")
    assert not path.exists()
