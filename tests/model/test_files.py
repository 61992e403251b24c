"""Model files: every preset through a TOML file and back (bit-identical matrices and results),
and each kind of malformed file refused in one line naming the file and the key."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import Exact, Harmonic, Karnopp, ModelError, System, seed_2dof, simulate
from stickslip.model.vehicles import vehicle_system
from stickslip.seed.laws import stribeck_2dof

PRESETS = {
    "seed_2dof": seed_2dof,
    "stribeck_2dof": stribeck_2dof,
    "manchester": lambda: vehicle_system("manchester", 30.0),
    "manchester friction, contact": lambda: vehicle_system(
        "manchester", 30.0, {"primary": "both", "secondary": "friction",
                             "wheelsets": "contact"}),
    "three-piece": lambda: vehicle_system("three-piece"),
    "three-piece constant": lambda: vehicle_system("three-piece", None,
                                                   {"damping": "constant"}),
    "y25": lambda: vehicle_system("y25"),
}
ARRAYS = ("M", "D", "K", "Bk", "Bc", "fs_max", "f_kinetic", "mu_static", "mu_kinetic",
          "normal_rows", "normal0", "loaded", "v_stribeck", "friction_viscous", "G")


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_round_trips_exactly(tmp_path, name):
    sy = PRESETS[name]()
    path = tmp_path / "model.toml"
    sy.to_file(path)
    back = System.from_file(path)
    assert back.dof_names == sy.dof_names and back.friction_names == sy.friction_names
    assert back.input_delays == sy.input_delays
    for a in ARRAYS:
        np.testing.assert_array_equal(getattr(back, a), getattr(sy, a), err_msg=a)
    for fam in ("friction", "springs", "dampers"):
        for part in ("W", "Beta", "coef"):
            np.testing.assert_array_equal(getattr(getattr(back, fam), part),
                                          getattr(getattr(sy, fam), part))
    tr = Karnopp(1e-6) if (sy.v_stribeck > 0).any() else Exact()
    exc = Harmonic(0.003, 9.0)
    a = simulate(sy, exc, tr, t_span=0.3)
    b = simulate(back, exc, tr, t_span=0.3)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.Ff, b.Ff)


GOOD = '''format = "stickslip-system/1"
[units]
mass = "kg"
length = "m"
force = "N"
time = "s"
[[body]]
name = "m"
mass = 100.0
[[element]]
type = "spring"
name = "k"
p = { body = "m" }
q = { input = 0 }
k = 1e5
[[element]]
type = "friction"
name = "f"
p = { body = "m" }
q = { input = 0 }
fs_max = 300.0
'''


@pytest.mark.parametrize("change, key", [
    (("k = 1e5\n", ""), "element[0].k"),                                   # missing key
    (('length = "m"', 'length = "mm"'), "units.length"),                   # wrong unit
    (('type = "friction"', 'type = "coulomb"'), "element[1].type"),        # unknown type
    (('p = { body = "m" }\nq = { input = 0 }\nfs_max',
      'p = { body = "carbody" }\nq = { input = 0 }\nfs_max'), "element[1].p.body"),  # dangling
    (("mass = 100.0", "mass = -1.0"), "body[0]"),                          # a bad value
    (("fs_max = 300.0", "fs_max = 300.0\nfriction = 1"), "element[1].friction"),  # unknown key
])
def test_malformed_files_name_file_and_key(tmp_path, change, key):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*change))
    with pytest.raises(ModelError) as e:
        System.from_file(path)
    msg = str(e.value)
    assert str(path) in msg and f"`{key}`" in msg and "\n" not in msg


def test_good_file_and_unreadable_ones(tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(GOOD)
    sy = System.from_file(path)
    assert sy.friction_names == ("f",) and list(sy.fs_max) == [300.0]
    (tmp_path / "broken.toml").write_text("[[body]\nname=")
    with pytest.raises(ModelError, match="not valid TOML"):
        System.from_file(tmp_path / "broken.toml")
    with pytest.raises(ModelError, match="cannot read"):
        System.from_file(tmp_path / "missing.toml")


def test_cli_simulate_with_a_model_file(tmp_path, capsys):
    from stickslip.cli import main

    seed_2dof(m2=12e3).to_file(tmp_path / "m.toml")
    main(["simulate", "--treatment", "exact", "--amplitude", "0.02", "--omega", "5",
          "--t-end", "0.5", "--system", str(tmp_path / "m.toml"), "--out",
          str(tmp_path / "r.csv")])
    assert "exact: success" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--treatment", "exact", "--amplitude", "0.02", "--omega", "5",
              "--t-end", "0.5", "--system", str(tmp_path / "m.toml"), "--m1", "1000",
              "--out", str(tmp_path / "r.csv")])
    assert e.value.code == 2 and "--m1" in capsys.readouterr().err


def test_input_positions_read_at_any_speed(tmp_path):
    sy = vehicle_system("manchester", 30.0)
    path = tmp_path / "m.toml"
    sy.to_file(path, speed=30.0)
    text = path.read_text()
    assert "input_positions" in text and "input_delays" not in text
    # the preset's wheelset spacing: 2 x 1.28 m and 2 x 9.5 m
    for V in (30.0, 12.5):
        back = System.from_file(path, speed=V)
        np.testing.assert_allclose(back.input_delays, np.array([0.0, 2.56, 19.0, 21.56]) / V,
                                   rtol=1e-15)
        np.testing.assert_array_equal(back.K, sy.K)
    np.testing.assert_allclose(System.from_file(path, speed=12.5).input_delays,
                               vehicle_system("manchester", 12.5).input_delays, rtol=1e-15)
    for call, key in ((lambda: System.from_file(path), "input_positions"),
                      (lambda: System.from_file(tmp_path / "d.toml", speed=3.0),
                       "input_delays"),
                      (lambda: System.from_file(tmp_path / "both.toml", speed=3.0),
                       "input_positions")):
        sy.to_file(tmp_path / "d.toml")
        (tmp_path / "both.toml").write_text(text.replace(
            "input_positions", "input_delays = [0.0]\ninput_positions"))
        with pytest.raises(ModelError) as e:
            call()
        assert f"`{key}`" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ModelError, match="speed"):
        System.from_file(path, speed=-1.0)


def test_cli_sweep_with_a_model_file(tmp_path, capsys):
    """`sweep --system FILE` equals the same sweep of the preset; the file's content keys its
    points (an edited file is not resumed from the old journal)."""
    import xarray as xr

    from stickslip.cli import main

    seed_2dof().to_file(tmp_path / "seed.toml")
    common = ["--amplitudes", "0.02", "--omega-min", "2", "--omega-max", "20", "--n-omega",
              "3", "--treatments", "karnopp,exact", "--t-end", "1", "--workers", "1",
              "--quiet"]
    main(["sweep", *common, "--out", str(tmp_path / "a.nc")])
    main(["sweep", *common, "--system", str(tmp_path / "seed.toml"), "--out",
          str(tmp_path / "b.nc")])
    with xr.open_dataset(tmp_path / "a.nc") as a, xr.open_dataset(tmp_path / "b.nc") as b:
        for v in ("n_steps", "n_events", "stick_fraction", "max_abs_y"):
            np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)
        assert "seed.toml" in b.attrs["system"] and "sha256" in b.attrs["system"]
    seed_2dof(m2=12e3).to_file(tmp_path / "seed.toml")
    main(["sweep", *common, "--system", str(tmp_path / "seed.toml"), "--out",
          str(tmp_path / "b.nc")])
    assert "(6 computed, 0 from the journal)" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        main(["sweep", *common, "--system", str(tmp_path / "seed.toml"), "--vehicle", "y25",
              "--out", str(tmp_path / "c.nc")])
    assert e.value.code == 2 and "--system" in capsys.readouterr().err
