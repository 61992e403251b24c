"""Ride and damper figures (`stickslip.ride`) against the standards' tables, closed forms and
an independent frequency-domain calculation of the whole chain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stickslip import BodyPoint, Exact, Harmonic, simulate
from stickslip.model.vehicles import MANCHESTER, manchester_benchmark
from stickslip.ride import (
    comfort_vertical, damper, point_acceleration, sperling, uniform, weighted_rms, weighting,
)
from stickslip.track import RandomProfile, at_speed, fra_psd, static_start

# ISO 2631-1:1997 Table 3 (as reproduced in public code tables), factors
WK = {0.5: 0.418, 1.0: 0.482, 2.0: 0.531, 4.0: 0.967, 5.0: 1.039, 8.0: 1.036, 10.0: 0.988,
      16.0: 0.768, 31.5: 0.405}
WD = {1.0: 1.011, 2.0: 0.890, 4.0: 0.512, 10.0: 0.201, 12.5: 0.160}


@pytest.mark.parametrize("name,table", [("Wk", WK), ("Wd", WD)])
def test_weightings_match_the_tabulated_gains(name, table):
    H = weighting(name)
    for f, g in table.items():
        assert abs(H(f)) == pytest.approx(g, abs=2e-3), f


def test_wb_limits():
    """Wb: the step's low-frequency gain K (f5/f6)^2 = 0.4, about 1 in 5-8 Hz, a 16 Hz corner."""
    H = weighting("Wb")
    assert abs(H(1.0)) == pytest.approx(0.4, rel=0.05)
    assert 0.97 < abs(H(6.3)) < 1.06
    assert abs(H(63.0)) < 0.3


def test_weighted_rms_and_comfort_of_a_sine():
    f, a, dt = 4.0, 0.3, 1e-3
    t = np.arange(0.0, 60.0, dt)
    x = a * np.sin(2 * np.pi * f * t)
    g = abs(weighting("Wb")(f))
    assert weighted_rms(x, dt, "Wb") == pytest.approx(g * a / math.sqrt(2), rel=2e-3)
    assert comfort_vertical(x, dt) == pytest.approx(6 * g * a / math.sqrt(2), rel=5e-3)


def test_sperling_of_a_sine_against_the_single_frequency_formula():
    """Wz = 0.896 (a^3 / f F(f))^(1/10), a the amplitude in cm/s^2, F = 0.325 f^2 (0.5-5.9 Hz)
    or 400 / f^2 (5.9-20 Hz): the spectral form agrees within a few percent."""
    dt = 2e-3
    t = np.arange(0.0, 120.0, dt)
    for f, a in ((2.0, 0.5), (4.0, 0.3), (8.0, 0.4)):
        x = a * np.sin(2 * np.pi * f * t)
        F = 0.325 * f ** 2 if f < 5.9 else 400 / f ** 2
        ref = 0.896 * ((a * 100) ** 3 / f * F) ** 0.1
        assert sperling(x, dt) == pytest.approx(ref, rel=0.05), f


def test_viscous_vehicle_rms_against_the_frequency_domain():
    """The carbody centre's rms acceleration on a random track (a sum of harmonics) equals
    sqrt(sum |H(w_k)|^2 a_k^2 / 2) with the vehicle's transfer function from the leading
    wheelset's input, the wheelbase filtering (delays) included -- once the start transient
    has decayed."""
    V = 30.0
    veh = manchester_benchmark(speed=V)
    prof = RandomProfile(fra_psd(4), (3.0, 60.0), 80, seed=5)
    sig = at_speed(prof, V)
    q0, v0 = static_start(veh, sig)
    T = 60.0
    res = simulate(veh, sig, Exact(dt_out=5e-3), t_span=T, q0=q0, v0=v0)
    t, acc = uniform(res, point_acceleration(res, BodyPoint("carbody")))
    tail = t > 20.0
    rms_time = np.sqrt(np.mean(acc[tail] ** 2))
    tau = np.asarray(veh.input_delays)
    a_row, _ = veh.point_row(BodyPoint("carbody"))
    total = 0.0
    for amp, om in zip(prof.amplitudes, prof.wavenumbers):
        w = om * V
        Z = -w * w * veh.M + 1j * w * veh.D + veh.K
        u = np.exp(-1j * w * tau)  # each wheelset's input phasor
        q = np.linalg.solve(Z, -(veh.Bk + 1j * w * veh.Bc) @ u)
        total += abs(-w * w * (a_row @ q)) ** 2 * amp ** 2 / 2
    assert rms_time == pytest.approx(math.sqrt(total), rel=0.03)


def test_damper_figures():
    sy = manchester_benchmark(primary="friction", secondary="friction", speed=30.0)
    res = simulate(sy, Harmonic(0.004, 2 * math.pi * 3.0), Exact(dt_out=2e-4), t_span=3.0)
    figs = [damper(res, name) for name in sy.friction_names]
    total = sum(d.dissipated_J for d in figs)
    assert total == pytest.approx(res.work[-1, 1], rel=1e-3)
    for d, fs in zip(figs, sy.fs_max):
        assert np.abs(d.force).max() <= fs * (1 + 1e-12)
        assert 0.0 <= d.stick_fraction <= 1.0 and d.stick_slip_cycles >= 0
    assert any(d.stick_slip_cycles > 0 for d in figs)
    assert MANCHESTER["carbody_mass"] == 32000.0


def test_ride_command_writes_dataset_figures_and_report(tmp_path):
    import xarray as xr

    from stickslip.cli import main

    out = tmp_path / "ride"
    main(["ride", "--vehicle", "manchester", "--param", "primary=friction", "--param",
          "secondary=friction", "--track", "fra:5", "--speeds", "15,30", "--distance", "150",
          "--viscous", "--workers", "1", "--quiet", "--out", str(out)])
    with xr.open_dataset(out / "ride.nc") as ds:
        assert list(ds.damping.values) == ["friction", "viscous"]
        assert ds.sizes["speed"] == 2 and (ds.status == "success").all()
        assert np.all(ds.wb_rms.values > 0) and np.all(ds.sperling.values > 0)
        sf = ds.stick_fraction.sel(damping="friction").values
        assert np.all((sf >= 0) & (sf <= 1)) and np.isnan(
            ds.stick_fraction.sel(damping="viscous").values).all()
        assert ds.attrs["track"] == "fra:5"
    assert (out / "ride.png").stat().st_size > 0
    assert "| friction | 15 |" in (out / "report.md").read_text()


def test_ride_command_bad_input(tmp_path, capsys):
    from stickslip.cli import main

    for argv, match in ((["--track", "fra:9"], "FRA track class"),
                        (["--speeds", "1:x:2"], "LO:HI:N"),
                        (["--distance", "-5"], "--distance"),
                        (["--vehicle", "manchester", "--param", "primary=viscous", "--track",
                          "fra:4", "--speeds", "10"],
                         "manchester with primary=viscous has no friction elements")):
        with pytest.raises(SystemExit) as e:
            main(["ride", "--vehicle", "y25", "--out", str(tmp_path / "r")] + argv)
        err = capsys.readouterr().err
        assert e.value.code == 2 and match in err and len(err.strip().splitlines()) == 1


RIDE_KW = dict(params={"primary": "friction", "secondary": "friction"}, track="fra:5",
               distance=100.0, progress=False)


def test_ride_resumes_from_its_journal_and_runs_on_dask(tmp_path):
    """Every finished run is journaled: a stopped study recomputes only what it lost, a
    changed case nothing of the old one; a Dask cluster gives the same numbers."""
    from stickslip.ride_study import ride
    from stickslip.sweep import Dask, Processes

    out = tmp_path / "r"
    a = ride("manchester", speeds=(15.0, 30.0), engine=Processes(1), out=out, **RIDE_KW)
    assert (a.attrs["n_computed"], a.attrs["n_reused"]) == (2, 0)
    journal = out / "ride.journal.jsonl"
    lines = journal.read_text().splitlines()
    assert len(lines) == 3  # the header and one line per run
    journal.write_text("\n".join(lines[:2]) + "\n")  # a study stopped after its first run
    b = ride("manchester", speeds=(15.0, 30.0), engine=Processes(1), out=out, **RIDE_KW)
    assert (b.attrs["n_computed"], b.attrs["n_reused"]) == (1, 1)
    for v in ("wb_rms", "sperling", "stick_fraction", "dissipated", "n_events"):
        np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
    c = ride("manchester", speeds=(15.0,), engine=Processes(1), out=out,
             **{**RIDE_KW, "distance": 120.0})
    assert c.attrs["n_reused"] == 0  # another distance: another case
    d = ride("manchester", speeds=(15.0, 30.0), engine=Dask(n_workers=1), **RIDE_KW)
    assert d.attrs["engine"].startswith("Dask")
    np.testing.assert_array_equal(a.wb_rms.values, d.wb_rms.values)
    np.testing.assert_array_equal(a.stick_fraction.values, d.stick_fraction.values)


def test_sigterm_stops_a_ride_cleanly_and_it_resumes(tmp_path):
    import re
    import signal
    import subprocess
    import sys

    from waiting import wait_for

    out = tmp_path / "r"
    journal = out / "ride.journal.jsonl"
    argv = [sys.executable, "-m", "stickslip", "ride", "--vehicle", "manchester", "--param",
            "primary=friction", "--param", "secondary=friction", "--track", "fra:5",
            "--speeds", "10:30:5", "--distance", "120", "--workers", "2", "--quiet",
            "--out", str(out)]
    p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: journal.exists() and journal.read_text().count("\n") >= 2)
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 143, err
    assert "terminated" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (out / "ride.nc").exists()
    n = journal.read_text().count("\n") - 1
    assert 1 <= n < 5
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert int(re.search(r"(\d+) from the journal", done.stdout).group(1)) == n
    assert journal.read_text().count("\n") - 1 == 5  # each run once
