"""Track description files (`stickslip.track_files`): the profile they describe equals the one
built in Python, malformed files are refused in one line naming file and key, and `simulate`
and `ride` run on them (and on a vehicle model file, as on its preset)."""

from __future__ import annotations

import numpy as np
import pytest

from stickslip import ModelError
from stickslip.track import RandomProfile, cosine_defect, fra_psd, joint_dip, measured_profile
from stickslip.track_files import read_track

GOOD = '''
format = "stickslip-track/1"
speed = 30.0
[units]
length = "m"
speed = "m/s"
[random]
psd = "fra:4"
wavelengths = [2.0, 100.0]
harmonics = 40
seed = 7
[[defect]]
type = "cosine"
position = 50.0
length = 12.0
depth = 0.005
[[defect]]
type = "joint"
position = 120.0
depth = 0.002
[measured]
csv = "profile.csv"
spacing = 0.5
'''


def _profile_csv(path):
    s = np.linspace(0.0, 200.0, 401)
    z = 0.003 * np.sin(2 * np.pi * s / 35.0)
    path.write_text("position,elevation\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(s, z)))
    return s, z


def test_track_file_is_the_profile_built_in_python(tmp_path):
    s, z = _profile_csv(tmp_path / "profile.csv")
    (tmp_path / "t.toml").write_text(GOOD)
    tf = read_track(tmp_path / "t.toml")
    assert tf.speed == 30.0
    parts = (RandomProfile(fra_psd(4), (2.0, 100.0), 40, 7), cosine_defect(50.0, 12.0, 0.005),
             joint_dip(120.0, 0.002), measured_profile(s, z, spacing=0.5))
    x = np.linspace(-10.0, 250.0, 2001)
    want = sum(p.elevation(x) for p in parts)
    np.testing.assert_allclose(tf.profile.elevation(x), want, rtol=0, atol=1e-15)
    assert "cosine dip at 50 m" in tf.description and "measured profile.csv" in \
        tf.description


@pytest.mark.parametrize("change, key", [
    (('length = "m"', 'length = "mm"'), "units.length"),
    (('type = "joint"', 'type = "weld"'), "defect[1].type"),
    (("depth = 0.002", "depth = 0.002\nwidth = 1.0"), "defect[1].width"),
    (("harmonics = 40", "harmonics = 40\nclass = 4"), "random.class"),
    (('psd = "fra:4"', 'psd = "fra:9"'), "random.psd"),
    (("speed = 30.0", "speed = -3.0"), "speed"),
    (('csv = "profile.csv"', 'csv = "missing.csv"'), "measured"),
    (("[units]", "lead_in = 5\n[units]"), "lead_in"),
])
def test_malformed_track_files_name_file_and_key(tmp_path, change, key):
    _profile_csv(tmp_path / "profile.csv")
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(*change))
    with pytest.raises(ModelError) as e:
        read_track(path)
    msg = str(e.value)
    assert str(path) in msg and f"`{key}`" in msg and "\n" not in msg


def test_track_file_needs_a_part(tmp_path):
    (tmp_path / "e.toml").write_text('format = "stickslip-track/1"\nspeed = 10.0\n')
    with pytest.raises(ModelError, match="at least one"):
        read_track(tmp_path / "e.toml")


def test_cli_simulate_on_a_track_file(tmp_path, capsys):
    import pandas as pd

    from stickslip.cli import main

    _profile_csv(tmp_path / "profile.csv")
    (tmp_path / "t.toml").write_text(GOOD)
    out = tmp_path / "r.csv"
    main(["simulate", "--treatment", "exact", "--vehicle", "manchester", "--param",
          "secondary=friction", "--track", str(tmp_path / "t.toml"), "--t-end", "2",
          "--out", str(out)])
    assert "exact: success" in capsys.readouterr().out
    df = pd.read_csv(out)
    # the track file's profile under the leading wheelset at the file's 30 m/s
    tf = read_track(tmp_path / "t.toml")
    t = df["t"].to_numpy()
    np.testing.assert_allclose(df["x1"], tf.profile.elevation(30.0 * t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(df["x2"], tf.profile.elevation(30.0 * t - 2.56), rtol=0,
                               atol=1e-12)  # the second wheelset, 2.56 m behind
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--treatment", "exact", "--track", str(tmp_path / "t.toml"),
              "--amplitude", "0.01", "--t-end", "1", "--out", str(out)])
    assert e.value.code == 2 and "drop --amplitude" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["simulate", "--treatment", "exact", "--t-end", "1", "--out", str(out)])
    assert e.value.code == 2 and "--amplitude" in capsys.readouterr().err


def test_ride_on_a_model_file_and_a_track_file_equals_the_preset(tmp_path):
    """`ride --system FILE` (the preset written with its wheelset positions) gives the preset's
    figures; a track file runs through the same study."""
    import xarray as xr

    from stickslip.cli import main
    from stickslip.model.vehicles import vehicle_system

    vehicle_system("manchester", 30.0, {"secondary": "friction"}).to_file(
        tmp_path / "m.toml", speed=30.0)
    common = ["--track", "fra:5", "--speeds", "20,35", "--distance", "120", "--workers", "1",
              "--quiet"]
    main(["ride", "--vehicle", "manchester", "--param", "secondary=friction", *common,
          "--out", str(tmp_path / "a")])
    main(["ride", "--system", str(tmp_path / "m.toml"), *common, "--out", str(tmp_path / "b")])
    with xr.open_dataset(tmp_path / "a" / "ride.nc") as a, \
            xr.open_dataset(tmp_path / "b" / "ride.nc") as b:
        assert (b.status == "success").all()
        for v in ("wb_rms", "sperling", "stick_fraction", "dissipated"):
            np.testing.assert_allclose(b[v].values, a[v].values, rtol=1e-6, err_msg=v)
    _profile_csv(tmp_path / "profile.csv")
    (tmp_path / "t.toml").write_text(GOOD)
    main(["ride", "--system", str(tmp_path / "m.toml"), "--track", str(tmp_path / "t.toml"),
          "--speeds", "25", "--distance", "150", "--workers", "1", "--quiet", "--out",
          str(tmp_path / "c")])
    assert "cosine dip at 50 m" in (tmp_path / "c" / "report.md").read_text()
