"""The documentation site builds with warnings as errors and covers the public surface.

``python -m sphinx -W -b html docs OUT`` runs in a subprocess into a temporary
folder. The built pages are then searched for every name of
``sea_design.__all__`` (an anchor ``id="sea_design.NAME"`` on the API page), every
command of the CLI (walked independently from ``sea_design.cli._parser()`` here,
not by the docs extension), every theory page of ``docs/*.md``, the paper
errata and every notebook, each notebook page with its figures (the build
executes the notebooks by default).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import sea_design as sd
from sea_design.cli import _parser

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"


def _have_sphinx() -> bool:
    try:
        import furo  # noqa: F401
        import myst_nb  # noqa: F401
        import numpydoc  # noqa: F401
        import sphinx  # noqa: F401
    except ImportError:
        return False
    return True


def _seed_executed_notebooks(request) -> None:
    """Put this session's executed notebooks (conftest.py) where the build looks for them.

    Each copy carries the build's cache key taken before it ran, so the build renders it
    instead of executing the notebook a second time; a notebook that failed, or whose key
    no longer holds (a source changed meanwhile), is left to the build to execute.
    """
    if os.environ.get("SEA_DESIGN_SMALL", "1") != "1":
        return  # the build executes the full-size notebooks itself
    try:
        executed = request.getfixturevalue("executed_notebooks")
    except pytest.skip.Exception:
        return
    executed.write_docs_copies(DOCS / "site" / "notebooks")


@pytest.fixture(scope="module")
def site(tmp_path_factory, request):
    if not _have_sphinx():
        if os.environ.get("CI"):
            pytest.fail("the docs extra is not installed (.ci/run installs .[docs])")
        pytest.skip("the docs extra is not installed: pip install -e '.[docs]'")
    _seed_executed_notebooks(request)
    out = tmp_path_factory.mktemp("docs") / "html"
    # the default build: notebooks executed (SEA_DOCS_EXECUTE unset), so their pages have figures
    env = {k: v for k, v in os.environ.items() if k != "SEA_DOCS_EXECUTE"}
    env["PYTHONPATH"] = str(REPO)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            "-d",
            str(out.parent / "doctrees"),
            str(DOCS),
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert proc.returncode == 0, f"sphinx -W failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
    return out


def _commands(parser: argparse.ArgumentParser) -> list[str]:
    found = []
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found.append(sub.prog)
                found += _commands(sub)
    return found


@pytest.mark.slow
def test_every_public_name_is_documented(site):
    html = (site / "site" / "api.html").read_text(encoding="utf-8")
    missing = [n for n in sd.__all__ if f'id="sea_design.{n}"' not in html]
    assert not missing, f"not in the API reference: {missing}"
    # each documented with its docstring, not only listed
    assert "Reflected motor inertia j_m" in html and "Tune K_P, K_D" in html


@pytest.mark.slow
def test_every_cli_command_is_documented(site):
    html = (site / "site" / "cli.html").read_text(encoding="utf-8")
    commands = _commands(_parser())
    assert len(commands) >= 8
    text = re.sub(r"<[^>]+>", "", html)
    missing = [c for c in commands if c not in text]
    assert not missing, f"not in the CLI reference: {missing}"
    # every long option of every command, e.g. design's --allow-nonpassive
    for action in _parser()._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                for a in sub._actions:
                    for opt in a.option_strings:
                        if opt.startswith("--"):
                            assert opt in text, (sub.prog, opt)


@pytest.mark.slow
def test_theory_pages_notebooks_and_errata_are_built(site):
    for md in sorted(DOCS.glob("*.md")):
        if md.stem == "index":
            continue
        page = site / f"{md.stem}.html"
        assert page.is_file(), md.name
    index = (site / "index.html").read_text(encoding="utf-8")
    for md in sorted(DOCS.glob("*.md")):
        if md.stem != "index":
            assert f'href="{md.stem}.html"' in index, f"{md.name} is not in the toctree"
    errata = (site / "site" / "derivations.html").read_text(encoding="utf-8")
    assert "0.6485" in errata and "0.702" in errata  # the alpha_max finding
    for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
        assert (site / "site" / "notebooks" / f"{nb.stem}.html").is_file(), nb.name


@pytest.mark.slow
def test_every_notebook_page_shows_its_figures(site):
    # an <img> of a PNG that was written (myst-nb copies the outputs into _images/)
    for nb in sorted((REPO / "notebooks").glob("*.ipynb")):
        page = site / "site" / "notebooks" / f"{nb.stem}.html"
        html = page.read_text(encoding="utf-8")
        srcs = re.findall(r'<img\b[^>]*\bsrc="([^"]+)"', html)
        assert srcs, f"{page.name}: the notebook page has no image (were the notebooks executed?)"
        for src in srcs:
            image = (page.parent / src).resolve()
            assert image.is_file(), (page.name, src)
            head = image.read_bytes()[:8]
            assert head == b"\x89PNG\r\n\x1a\n" or src.endswith(".svg"), (page.name, src)


#: Internal tracker references ("(issue 12)", "(issue 4, general model)") do not belong in the docs.
ISSUE_TAG = re.compile(r"\(\s*issues?\s+#?\d+[^)]*\)", re.IGNORECASE)


@pytest.mark.parametrize(
    "path",
    [REPO / "README.md", *sorted(DOCS.glob("*.md")), *sorted((DOCS / "site").glob("*.md"))],
    ids=lambda p: str(p.relative_to(REPO)),
)
def test_no_internal_issue_tags(path):
    text = path.read_text(encoding="utf-8")
    tags = [m.group(0) for m in ISSUE_TAG.finditer(text)]
    assert not tags, f"{path.name}: {tags}"
