"""The seed's study: the §3.4 comparison table and `reproduce` end to end on a reduced grid."""

from __future__ import annotations

import json
import struct

import pytest

from stickslip.cli import main
from stickslip.errors import ModelError
from stickslip.seed import compare, reproduce


@pytest.fixture(scope="module")
def cmp_():
    return compare(0.02, 5.0, t_end=3.0, repeat=2)


def _row(c, quantity):
    for r in c.rows:
        if r.quantity == quantity:
            return dict(zip(c.treatments, r.values))
    raise KeyError(quantity)


def test_compare_has_every_criterion(cmp_):
    crit = {r.criterion for r in cmp_.rows}
    expected = {"stick phases captured", "stability vs tolerance", "computation",
                "predictive power", "error against Exact"}
    assert crit == expected
    assert cmp_.treatments == ("tanh", "karnopp", "exact")
    text = cmp_.to_text()
    for c in expected:
        assert c in text


def test_compare_physics(cmp_):
    """The seed's findings, as invariants: the switch model has true zero-velocity spans
    (|vrel| < eta), the regularized one creeps; maxima agree to < 10 %."""
    zero = _row(cmp_, "zero-velocity time |vrel| < 1e-06 m/s, primary")
    assert zero["karnopp"] > 10 and zero["tanh"] < 1
    creep = _row(cmp_, "max |vrel| while stuck (creep), primary")
    assert creep["karnopp"] < 1e-6 < 1e-4 < creep["tanh"]
    for q in ("max |y1|: difference from Karnopp (seed: < 10 %)",
              "max |Ff|, primary: difference from Karnopp (seed: < 10 %)"):
        assert abs(_row(cmp_, q)["tanh"]) < 10
    nfev = _row(cmp_, "RHS evaluations")
    assert nfev["tanh"] > nfev["karnopp"]
    assert _row(cmp_, "max |vrel| while stuck (creep), primary")["exact"] == 0
    err = _row(cmp_, "max |y1 - y1_exact| / max |y1_exact|")
    assert err["exact"] == 0 and 0 < err["karnopp"] < err["tanh"] < 5


def test_compare_formats(cmp_):
    md = cmp_.to_markdown()
    assert md.startswith("| criterion |") and "|---|" in md
    d = cmp_.to_dict()
    json.dumps(d)
    assert d["case"]["omega"] == 5.0 and len(d["rows"]) == len(cmp_.rows)
    df = cmp_.to_dataframe()
    assert list(df.columns[:3]) == ["criterion", "quantity", "unit"]


def test_compare_bad_input():
    with pytest.raises(ModelError, match="treatments"):
        compare(treatments=["coulomb"])
    with pytest.raises(ModelError, match="rtol_factor"):
        compare(rtol_factor=0.5)


def test_cli_compare(capsys):
    main(["compare", "--t-end", "1", "--treatments", "tanh,karnopp", "--repeat", "1"])
    out = capsys.readouterr().out
    assert "stick phases captured" in out and "Karnopp" in out
    with pytest.raises(SystemExit) as exc:
        main(["compare", "--omega", "-5"])
    assert exc.value.code == 2


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


FIGURES = ["fig2_velocities.png", "fig3_friction_forces.png", "fig4_step_size.png",
           "fig5_relative_velocities.png", "fig6_relative_velocities_x50.png",
           "fig7_friction_laws.png", "fig8_time_ratio.png", "fig_eta_study.png",
           "fig_C_study.png", "fig_friction_laws.png"]


def test_reproduce_reduced_grid(tmp_path):
    rep = reproduce(tmp_path / "repro", n_omega=6, n_omega_study=4, progress=False)
    out = tmp_path / "repro"
    for name in FIGURES:
        p = out / name
        assert p.is_file(), name
        w, h = _png_size(p)
        assert w >= 600 and h >= 400 and p.stat().st_size > 20_000, (name, w, h)
    for name in ("report.md", "report.html", "study.json", "fig8_sweep.nc", "eta_study.nc"):
        assert (out / name).is_file(), name
    md = (out / "report.md").read_text()
    html = (out / "report.html").read_text()
    for name in FIGURES:
        assert name in md and name in html
    for k in range(2, 9):
        assert f"Fig. {k}" in md
    assert "η study" in md and "C study" in md
    assert md.count("|---") >= 5  # comparison, Fig. 8 (2), eta, C tables
    assert "stick phases captured" in md and "predictive power" in md
    assert html.count("data:image/png;base64,") == len(FIGURES)
    assert "<table>" in html
    assert "error against Exact" in md
    # the report is rendered from Markdown: the paper's title in italics, no literal asterisks
    assert "<em>Comparative Study of Continuous" in html and "*Comparative" not in html
    study = json.loads((out / "study.json").read_text())
    assert {"comparison", "fig8_summary", "eta_study", "C_study"} <= set(study)
    assert rep.fig8.sizes["omega"] == 6
    # the sweeps are journaled, so a rerun resumes (tests/test_sweep.py tests resuming)
    assert (out / "fig8_sweep.nc.journal.jsonl").is_file()
    assert rep.fig8.attrs["n_computed"] == 6 * 2 * 2


def test_cli_reproduce_bad_input(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--out", str(tmp_path / "r"), "--n-omega", "0"])
    assert exc.value.code == 2
    assert "--n-omega" in capsys.readouterr().err
