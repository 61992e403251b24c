"""MkDocs hook: the gallery. Every script ``examples/*.py`` is run at build time
(``python SCRIPT OUTDIR``, it writes ``OUTDIR/<name>.png``); each gets a page with its
docstring, its figure and its code, and ``gallery/index.md`` lists them. A script that fails
or writes no figure fails the build. (A new script also gets its line under ``Gallery`` in
``mkdocs.yml``'s nav, to appear in the site's navigation.)"""

from __future__ import annotations

import ast
import subprocess
import sys
import tempfile
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def _doc(path: Path) -> tuple[str, str]:
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or path.stem
    title, _, rest = doc.partition("\n")
    return title.strip().rstrip("."), rest.strip()


def on_files(files, config):
    scripts = sorted(EXAMPLES.glob("*.py"))
    rows = ["# Gallery", "",
            "Each example is a script in `examples/`, run when the site is built (and so by "
            "the tests): `python examples/NAME.py OUTDIR` writes `OUTDIR/NAME.png`.", ""]
    with tempfile.TemporaryDirectory() as tmp:
        for s in scripts:
            p = subprocess.run([sys.executable, str(s), tmp], capture_output=True, text=True,
                               cwd=ROOT)
            png = Path(tmp) / f"{s.stem}.png"
            if p.returncode != 0 or not png.exists():
                raise PluginError(f"gallery script {s.name} failed (exit {p.returncode}): "
                                  f"{p.stderr.strip().splitlines()[-1:] or 'no figure'}")
            title, body = _doc(s)
            files.append(File.generated(config, f"gallery/{s.stem}.png",
                                        content=png.read_bytes()))
            code = s.read_text(encoding="utf-8")
            page = (f"# {title}\n\n{body}\n\n![{title}]({s.stem}.png)\n\n"
                    f"`examples/{s.name}`:\n\n```python\n{code}```\n")
            files.append(File.generated(config, f"gallery/{s.stem}.md", content=page))
            rows.append(f"* [{title}]({s.stem}.md)")
    files.append(File.generated(config, "gallery/index.md", content="\n".join(rows) + "\n"))
    return files
