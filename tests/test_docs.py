"""The documentation site builds strictly (no warning: every link, every docstring the API
reference renders), its gallery scripts run and draw their figures, and the example notebooks
execute from top to bottom (their cells assert the physics they show)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_strict_site_build_with_gallery_and_api(tmp_path):
    site = tmp_path / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    p = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f",
                        str(ROOT / "mkdocs.yml"), "-d", str(site)], capture_output=True,
                       text=True, cwd=ROOT, env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "WARNING" not in p.stderr
    scripts = sorted((ROOT / "examples").glob("*.py"))
    assert len(scripts) >= 3
    for s in scripts:
        png = site / "gallery" / f"{s.stem}.png"
        assert png.stat().st_size > 10_000, s.name  # a real figure
        page = (site / "gallery" / s.stem / "index.html").read_text()
        assert f"{s.stem}.png" in page and "<code" in page
    api = (site / "api" / "model" / "index.html").read_text()
    assert "FrictionElement" in api and "fs_max" in api  # rendered from the docstrings
    assert (site / "treatments" / "index.html").exists()


@pytest.mark.parametrize("name", ["seed_study", "vehicle_on_track"])
def test_notebook_executes(name):
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(ROOT / "notebooks" / f"{name}.ipynb", as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3").execute()  # raises on any error
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not any(o.output_type == "error" for o in outputs)
    assert any("image/png" in o.get("data", {}) for o in outputs)  # it drew its figures
