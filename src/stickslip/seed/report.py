"""Rendering the seed study's report from its data: Markdown by a Jinja2 template, HTML by
Python-Markdown (tables extension) inside an HTML template, figures embedded as data URIs.

The prose lives in ``templates/report.md.j2``; this module only prepares the tables (header and
formatted cells) and the context.
"""

from __future__ import annotations

import base64
import os
import platform
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .compare import fmt

TITLE = "stickslip: reproduction of Oprea et al. 2025"


def _environment():
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("stickslip.seed", "templates"),
        autoescape=jinja2.select_autoescape(enabled_extensions=("html.j2",)),
        keep_trailing_newline=True, trim_blocks=False, lstrip_blocks=False,
        undefined=jinja2.StrictUndefined,
    )
    env.filters["mdcell"] = lambda c: str(c).replace("|", "\\|")
    return env


def _law_table(rows, system) -> dict:
    """The friction-law comparison (`seed.laws`) as a table."""
    names = system.friction_names
    header = (["law", "treatment"] + [f"stuck {n}" for n in names]
              + [f"max abs Ff {n} [N]" for n in names]
              + ["max abs y2 [mm]", "friction dissipation [J]", "steps", "events",
                 "solve [ms]"])
    body = [[r["law"], r["treatment"]] + [f"{r['stick_fraction'][n]:.1%}" for n in names]
            + [fmt(r["max_abs_Ff_N"][n]) for n in names]
            + [fmt(r["max_abs_y2_m"] * 1e3), fmt(r["dissipated_friction_J"]),
               str(r["n_steps"]), str(r["n_events"]), fmt(r["wall_time_s"] * 1e3)]
            for r in rows]
    return {"header": header, "body": body}


def _study_table(rows, pname, label, system) -> dict:
    head = (["case", label, "status", "RHS evals", "wall [ms]"]
            + [f"stick {el} [%]" for el in system.friction_names]
            + [f"max |{d}| [mm]" for d in system.dof_names]
            + ["max |Δy|/max|y| vs ref [%]", "max |Δvrel| vs ref [m/s]", "max |Δ stick| [pp]"])
    body = [[r["case"], fmt(r[pname]), r["status"], str(r["nfev"]), fmt(r["wall_time_s"] * 1e3)]
            + [fmt(r["stick_fraction"][el] * 100) for el in system.friction_names]
            + [fmt(r["max_abs_q"][d] * 1e3) for d in system.dof_names]
            + [fmt(r["error"] * 100), fmt(r["vrel_error"]), fmt(r["stick_pp"])]
            for r in rows]
    return {"header": head, "body": body}


def context_for(ctx: dict, elapsed: float) -> dict:
    """The template's variables from the study's data (see `reproduce`)."""
    import numba
    import scipy

    from .. import __version__

    cmp_ = ctx["comparison"]
    header, body = cmp_.cells()
    errs = [r for r in cmp_.rows if r.criterion == "error against Exact"]
    s8 = ctx["summary8"]
    fig8_table = {
        "header": ["A [mm]", "failed points", "time ratio min", "median", "max",
                   "nfev ratio min", "median", "max", "min nfev ratio, ω ≤ 2",
                   "max nfev ratio, ω ≥ 20"],
        "body": [[fmt(r["amplitude_m"] * 1e3), str(r["n_failed"]), fmt(r["time_ratio_min"]),
                  fmt(r["time_ratio_median"]), fmt(r["time_ratio_max"]),
                  fmt(r["nfev_ratio_min"]), fmt(r["nfev_ratio_median"]),
                  fmt(r["nfev_ratio_max"]), fmt(r["nfev_ratio_min_omega_le_2"]),
                  fmt(r["nfev_ratio_max_omega_ge_20"])] for r in s8]}
    at_body = []
    for r in s8:
        at_body.append([fmt(r["amplitude_m"] * 1e3) + " (time)"]
                       + [fmt(a["time_ratio"]) for a in r["at"]])
        at_body.append([fmt(r["amplitude_m"] * 1e3) + " (nfev)"]
                       + [fmt(a["nfev_ratio"]) for a in r["at"]])
    fig8_at = {"header": ["A [mm]"] + [f"ω = {a['omega']:.3g}" for a in s8[0]["at"]],
               "body": at_body}
    system = ctx["system"]
    return {
        "versions": {"stickslip": __version__, "numpy": np.__version__,
                     "scipy": scipy.__version__, "numba": numba.__version__,
                     "python": platform.python_version()},
        "timing_engine": ctx["timing_workers"].describe(),
        "study_engine": ctx["engine"].describe(),
        "comparison": {"header": header, "body": body, "title": cmp_.title(),
                       "notes": list(cmp_.notes)},
        "n_omega": ctx["n_omega"],
        "min_time_s": f"{ctx['ds8'].attrs.get('min_time_s', 0):g}",
        "fig8_table": fig8_table, "fig8_at": fig8_at,
        "eta_table": _study_table(ctx["eta_rows"], "eta", "η [m/s]", system),
        "c_table": _study_table(ctx["c_rows"], "C", "C [s/m]", system),
        "law_table": _law_table(ctx["law_rows"], system),
        "errors": {"header": header,
                   "body": [[r.criterion, r.quantity, r.unit] + [fmt(v) for v in r.values]
                            for r in errs]},
        "timings": [f"{k}: {v:.1f} s" for k, v in ctx["timings"].items()],
        "elapsed": elapsed,
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
    }


def render_report(ctx: dict, outdir: Path, elapsed: float) -> tuple[str, str]:
    """``(report.md, report.html)`` texts; the HTML embeds the figures found in ``outdir``."""
    import markdown
    from markupsafe import Markup

    env = _environment()
    md = env.get_template("report.md.j2").render(**context_for(ctx, elapsed))
    conv = markdown.Markdown(extensions=["tables", _EmbedImages(Path(outdir))])
    body = conv.convert(md)
    page = env.get_template("report.html.j2").render(title=TITLE, body=Markup(body))
    return md, page


def _embed_images_class():
    from markdown.extensions import Extension
    from markdown.treeprocessors import Treeprocessor

    class _Embed(Treeprocessor):
        def __init__(self, md, base: Path):
            super().__init__(md)
            self.base = base

        def run(self, root: ET.Element) -> None:
            for img in root.iter("img"):
                p = self.base / img.get("src", "")
                if p.suffix == ".png" and p.is_file():
                    data = base64.b64encode(p.read_bytes()).decode("ascii")
                    img.set("src", f"data:image/png;base64,{data}")

    class Embed(Extension):
        def __init__(self, base: Path):
            super().__init__()
            self.base = base

        def extendMarkdown(self, md):  # noqa: N802  (Python-Markdown's API)
            md.treeprocessors.register(_Embed(md, self.base), "embed_images", 0)

    return Embed


def _EmbedImages(base: Path):  # noqa: N802  (reads like the extension class it makes)
    """A Python-Markdown extension that embeds local PNG figures as data URIs."""
    return _embed_images_class()(base)
