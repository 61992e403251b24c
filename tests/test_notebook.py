"""Notebook-friendly results: `Result.to_xarray` with named coordinates and units, and the HTML
summaries Jupyter shows."""

from __future__ import annotations

import numpy as np

from stickslip import Exact, Harmonic, Karnopp, LuGreModel, seed_2dof, simulate
from stickslip.model.vehicles import manchester_benchmark


def test_to_xarray_names_and_units():
    res = simulate(seed_2dof(), Harmonic(0.02, 5.0), Exact(), t_span=1.0)
    ds = res.to_xarray()
    assert list(ds.dof.values) == ["y1", "y2"] and list(ds.element.values) == ["primary",
                                                                               "secondary"]
    np.testing.assert_array_equal(ds.q.sel(dof="y2").values, res.q[:, 1])
    np.testing.assert_array_equal(ds.Ff.sel(element="secondary").values, res.Ff[:, 1])
    assert ds.t.attrs["units"] == "s" and ds.Ff.attrs["units"] == "N"
    assert ds.attrs["treatment"] == "exact" and ds.attrs["n_events"] == res.stats.n_events
    assert ds.is_event.values.sum() == res.is_event.sum()
    # the works close the energy balance from the dataset alone
    de = res.energy[-1] - res.energy[0]
    w = ds.work_track[-1] - ds.work_friction[-1] - ds.work_viscous[-1]
    assert abs(float(w) - de) <= 1e-9 * abs(float(ds.work_track[-1]))


def test_to_xarray_pitch_units_and_dynamic_state(tmp_path):
    veh = manchester_benchmark(speed=20.0)
    res = simulate(veh, Harmonic(0.005, 10.0), Karnopp(1e-6), t_span=0.2)
    ds = res.to_xarray()
    assert "rad" in ds.q.attrs["units"] and "rad/s" in ds.v.attrs["units"]
    assert ds.sizes["input"] == veh.n_inputs
    lg = simulate(seed_2dof(), Harmonic(0.02, 5.0), LuGreModel(), t_span=0.5).to_xarray()
    assert lg.friction_state.attrs["units"] == "m"
    lg.to_netcdf(tmp_path / "run.nc")  # every attribute is netCDF-storable


def test_html_summaries():
    sy = seed_2dof()
    res = simulate(sy, Harmonic(0.02, 5.0), Exact(), t_span=1.0)
    html = res._repr_html_()
    assert "<table>" in html and "stuck" in html and "energy balance" in html
    s = sy._repr_html_()
    assert "y1" in s and "natural frequencies" in s and "primary" in s
