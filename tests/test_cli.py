"""`stickslip simulate`: the CSV/JSON contract and one-line errors with exit code 2."""

import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from stickslip.cli import main
from waiting import wait_for

COLUMNS = ["t", "x", "xdot", "y1", "y2", "v1", "v2", "vrel1", "vrel2", "Fel1", "Fel2",
           "Ff1", "Ff2", "mode1", "mode2", "h"]
BASE = ["simulate", "--amplitude", "0.02", "--omega", "5", "--t-end", "2"]


def run(argv, capsys):
    with pytest.raises(SystemExit) as info:
        main(argv)
        raise SystemExit(0)
    out = capsys.readouterr()
    return info.value.code or 0, out.out, out.err


@pytest.mark.parametrize("treatment", ["tanh", "karnopp"])
def test_simulate_writes_csv_and_summary(tmp_path, capsys, treatment):
    csv, js = tmp_path / "run.csv", tmp_path / "summary.json"
    code, out, err = run(BASE + ["--treatment", treatment, "--out", str(csv), "--summary", str(js)],
                         capsys)
    assert code == 0, err
    df = pd.read_csv(csv)
    assert list(df.columns) == COLUMNS
    summ = json.loads(js.read_text())
    for key in ("treatment", "wall_time_s", "n_steps", "n_rejected", "nfev", "stick_fraction",
                "max_abs"):
        assert key in summ
    assert summ["treatment"] == treatment and len(df) == summ["n_steps"] + 1
    assert set(summ["stick_fraction"]) == {"primary", "secondary"}
    assert set(summ["max_abs"]) == {"y1", "y2", "Ff1", "Ff2"}
    assert summ["max_abs"]["Ff1"] == pytest.approx(np.abs(df["Ff1"]).max())
    assert summ["max_abs"]["y2"] == pytest.approx(np.abs(df["y2"]).max())
    assert set(df["mode1"].unique()) <= {-1, 0, 1}
    assert math.isnan(df["h"][0]) and np.allclose(df["h"][1:], np.diff(df["t"]))
    assert "wrote" in out


@pytest.mark.parametrize(
    "extra,flag",
    [
        (["--treatment", "karnopp", "--m1", "-3000"], "--m1"),
        (["--treatment", "karnopp", "--eta", "0"], "--eta"),
        (["--treatment", "karnopp", "--eta", "-1e-6"], "--eta"),
        (["--treatment", "tanh", "--C", "0"], "--C"),
        (["--treatment", "tanh", "--C", "-5"], "--C"),
        (["--treatment", "tanh", "--amplitude", "nan"], "--amplitude"),
        (["--treatment", "tanh", "--amplitude", "inf"], "--amplitude"),
        (["--treatment", "tanh", "--t-end", "0"], "--t-end"),
        (["--treatment", "tanh", "--t-end", "-1"], "--t-end"),
        (["--treatment", "stribeck"], "--treatment"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, capsys, extra, flag):
    csv = tmp_path / "run.csv"
    argv = BASE + ["--out", str(csv)] + extra
    code, out, err = run(argv, capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and "Traceback" not in err
    assert lines[0].startswith("stickslip: error:")
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_missing_choice_lists_the_choices_on_one_line(tmp_path, capsys):
    code, out, err = run(BASE + ["--out", str(tmp_path / "r.csv")], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "--treatment" in err and "tanh, karnopp, exact" in err and "\t" not in err


@pytest.mark.parametrize("where", ["missing_dir", "read_only_dir", "is_dir"])
def test_unwritable_output(tmp_path, capsys, where):
    if where == "missing_dir":
        out = tmp_path / "nope" / "run.csv"
    elif where == "read_only_dir":
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        out = ro / "run.csv"
        if __import__("os").access(ro, __import__("os").W_OK):  # root ignores permissions
            out = tmp_path / "nope2" / "run.csv"
    else:
        out = tmp_path
    code, _, err = run(BASE + ["--treatment", "karnopp", "--out", str(out)], capsys)
    assert code == 2 and "--out" in err and len(err.strip().splitlines()) == 1


def test_unwritable_summary_writes_nothing(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    code, _, err = run(BASE + ["--treatment", "karnopp", "--out", str(csv), "--summary",
                               str(tmp_path / "no" / "s.json")], capsys)
    assert code == 2 and "--summary" in err and not csv.exists()


def test_solver_failure_keeps_partial_results(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    code, _, err = run(BASE + ["--treatment", "tanh", "--max-steps", "50", "--out", str(csv)],
                       capsys)
    assert code == 3 and "maximum number of solver steps" in err.lower()
    assert len(pd.read_csv(csv)) == 51


def test_module_entry_point(tmp_path):
    """`python -m stickslip` in a fresh process, as a user runs it."""
    csv = tmp_path / "r.csv"
    ok = subprocess.run([sys.executable, "-m", "stickslip", *BASE, "--treatment", "karnopp",
                         "--out", str(csv)], capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run([sys.executable, "-m", "stickslip", *BASE, "--treatment", "karnopp",
                          "--eta", "-1", "--out", str(csv)], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "Traceback" not in bad.stderr


# ------------------------------------------------------------------------------------------
# --vehicle
# ------------------------------------------------------------------------------------------
def test_simulate_a_vehicle_preset(tmp_path, capsys):
    csv = tmp_path / "wagon.csv"
    code, out, err = run(["simulate", "--treatment", "exact", "--amplitude", "0.003", "--omega",
                          "20", "--t-end", "0.5", "--vehicle", "three-piece", "--speed", "25",
                          "--param", "damping=constant", "--param", "load=empty", "--out",
                          str(csv)], capsys)
    assert code == 0, err
    df = pd.read_csv(csv)
    from stickslip.model.vehicles import three_piece_wagon

    sy = three_piece_wagon(speed=25.0, damping="constant", load="empty")
    assert all(name in df.columns for name in sy.dof_names)
    assert "wedge_front_lefta" in out
    # element columns named from the elements, each the quantity of that element
    assert not sy.paper_notation
    for j, nm in enumerate(sy.friction_names):
        for q in ("vrel", "Ff", "mode"):
            assert f"{q}_{nm}" in df.columns
    assert [c for c in df.columns if c.startswith("Fel_")] == [f"Fel_{k}" for k in
                                                                sy.spring_names]
    from stickslip import Exact, Harmonic, simulate

    res = simulate(sy, Harmonic(0.003, 20.0), Exact(), t_span=0.5)
    j = sy.friction_names.index("wedge_front_lefta")
    np.testing.assert_array_equal(df["Ff_wedge_front_lefta"], res.Ff[:, j])
    np.testing.assert_array_equal(df["vrel_wedge_front_lefta"], res.vrel[:, j])
    k = len(sy.spring_names) - 1
    np.testing.assert_array_equal(df[f"Fel_{sy.spring_names[k]}"], res.Fel[:, k])
    summ = res.summary()["max_abs"]
    assert summ["Ff_wedge_front_lefta"] == np.abs(res.Ff[:, j]).max()


@pytest.mark.parametrize("extra,match", [
    (["--vehicle", "y25", "--param", "lod=empty"], "no parameter 'lod'"),
    (["--vehicle", "y25", "--param", "load=full"], "'laden' or 'empty'"),
    (["--vehicle", "y25", "--m1", "5"], "--m1"),
    (["--speed", "20"], "--vehicle"),
    (["--vehicle", "y25", "--speed", "-3"], "speed"),
    (["--vehicle", "y25", "--param", "mu"], "NAME=VALUE"),
])
def test_vehicle_bad_input_one_line_exit_2(tmp_path, capsys, extra, match):
    code, out, err = run(BASE + ["--treatment", "exact", "--out", str(tmp_path / "r.csv")]
                         + extra, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and match in err
    assert list(tmp_path.iterdir()) == []


def test_sweep_and_compare_a_vehicle(tmp_path, capsys):
    import xarray as xr

    out = tmp_path / "s.nc"
    code, _, err = run(["sweep", "--vehicle", "y25", "--amplitudes", "0.003", "--omega-min", "5",
                        "--omega-max", "30", "--n-omega", "2", "--treatments", "exact",
                        "--param", "speed=10,30", "--preset-param", "load=empty", "--t-end",
                        "0.5", "--workers", "1", "--quiet", "--out", str(out)], capsys)
    assert code == 0, err
    with xr.open_dataset(out) as ds:
        assert list(ds.element.values) == ["lenoir1", "lenoir2", "lenoir3", "lenoir4"]
        assert ds.sizes["speed"] == 2 and (ds.status == "success").all()
    code, text, err = run(["compare", "--vehicle", "y25", "--amplitude", "0.003", "--omega", "20",
                           "--t-end", "0.5", "--repeat", "1", "--format", "json"], capsys)
    assert code == 0, err
    assert "lenoir1" in text


@pytest.mark.parametrize("extra,match", [
    (["--treatment", "karnopp", "--max-steps", str(2 ** 64)], "--max-steps"),
    (["--treatment", "tanh", "--eta", "1e-5"], "--eta"),
    (["--treatment", "karnopp", "--C", "1e4"], "--C"),
    (["--treatment", "karnopp", "--dt-out", "1e-4"], "--dt-out"),
])
def test_huge_counts_and_ignored_options_are_one_line_errors(tmp_path, capsys, extra, match):
    code, out, err = run(BASE + ["--out", str(tmp_path / "r.csv")] + extra, capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and match in err
    assert "Traceback" not in err and list(tmp_path.iterdir()) == []


def test_sweep_refuses_fractional_max_steps(tmp_path, capsys):
    code, out, err = run(["sweep", "--param", "max_steps=1.5", "--n-omega", "2", "--out",
                          str(tmp_path / "s.nc"), "--workers", "1", "--quiet"], capsys)
    assert code == 2 and "whole numbers" in err


# ------------------------------------------------------------------------------------------
# output files: links, devices, directories, one file for two outputs
# ------------------------------------------------------------------------------------------
def test_output_through_a_symlink_writes_its_target(tmp_path, capsys):
    import os

    target = tmp_path / "target.csv"
    target.write_text("")
    link = tmp_path / "link.csv"
    os.symlink(target, link)
    code, _, err = run(BASE + ["--treatment", "karnopp", "--out", str(link)], capsys)
    assert code == 0, err
    assert link.is_symlink() and target.stat().st_size > 0


def test_a_device_is_written_in_place_never_replaced():
    from stickslip.io import atomic_write, check_writable

    assert check_writable("/dev/null", "--out").is_char_device()
    with atomic_write("/dev/null") as tmp:
        assert tmp == "/dev/null"  # no temporary file is renamed over the device


@pytest.mark.parametrize("argv,match", [
    (["--out", "{d}/same.csv", "--summary", "{d}/same.csv"], "name the same file"),
    (["--out", "{d}/newdir/"], "ends with a path separator"),
])
def test_output_paths_that_would_lose_results(tmp_path, capsys, argv, match):
    argv = [a.format(d=tmp_path) for a in argv]
    code, _, err = run(BASE + ["--treatment", "karnopp"] + argv, capsys)
    assert code == 2 and match in err and list(tmp_path.iterdir()) == []


def test_to_csv_into_a_missing_directory_names_it(tmp_path):
    from stickslip import Harmonic, Karnopp, seed_2dof, simulate

    res = simulate(seed_2dof(), Harmonic(0.02, 5.0), Karnopp(), t_span=0.05)
    with pytest.raises(FileNotFoundError, match="missing"):
        res.to_csv(tmp_path / "missing" / "x.csv")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------------------
# signals: SIGTERM stops cleanly (one line, exit 143, no partial file, journal consistent)
# ------------------------------------------------------------------------------------------


def test_sigterm_while_writing_leaves_no_partial_file(tmp_path):
    import signal

    out = tmp_path / "big.csv"
    p = subprocess.Popen([sys.executable, "-m", "stickslip", "simulate", "--treatment", "exact",
                          "--amplitude", "0.02", "--omega", "5", "--t-end", "100", "--dt-out",
                          "1e-4", "--out", str(out)], stderr=subprocess.PIPE, text=True)
    assert wait_for(lambda: any(f.name.endswith(".part") for f in tmp_path.iterdir()))
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143
    assert len(err.strip().splitlines()) == 1 and "terminated" in err
    assert list(tmp_path.iterdir()) == []


def test_sigterm_to_a_sweep_keeps_a_consistent_journal(tmp_path):
    import signal

    out = tmp_path / "s.nc"
    journal = tmp_path / "s.nc.journal.jsonl"
    argv = [sys.executable, "-m", "stickslip", "sweep", "--n-omega", "120", "--treatments",
            "karnopp", "--out", str(out), "--workers", "2", "--quiet", "--batch-size", "4"]
    p = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True)
    assert wait_for(lambda: journal.exists() and journal.read_text().count("\n") >= 3)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 143 and "terminated" in err and "Traceback" not in err
    lines = journal.read_text().splitlines()
    for line in lines:
        json.loads(line)  # every line whole
    assert not out.exists() and not any(f.name.endswith(".part") for f in tmp_path.iterdir())
    done = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    import re

    assert done.returncode == 0
    assert int(re.search(r"(\d+) from the journal", done.stdout).group(1)) > 0
