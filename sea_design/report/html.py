"""Render ``report.html``: one self-contained page per design, from a Jinja2 template.

The page is plain HTML and CSS (no script, no external file, no network): the
stylesheet is inlined from ``templates/report.css`` and the figures are SVG
``data:`` URIs (:mod:`sea_design.report.figures`). The same Jinja2 engine as
the C export (:mod:`sea_design.export.render`) renders it, here with HTML
autoescaping on.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from .._outputs import write_text
from ..design_result import DesignResult, Finding
from .content import (
    certificate_views,
    format_value,
    headline,
    reproduce_command,
    robust_headline,
    versions,
)
from .discrepancies import applicable_discrepancies, is_table_one
from .figures import design_figures

__all__ = [
    "REPORT_NAME",
    "TEMPLATE_DIR",
    "html_environment",
    "file_entries",
    "report_context",
    "render_report",
    "write_report",
]

#: File name of the report in a design folder.
REPORT_NAME = "report.html"
#: The HTML templates and the stylesheet.
TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"


@lru_cache(maxsize=1)
def html_environment() -> Any:
    """The Jinja2 environment of the HTML templates (autoescaped, strict)."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
        undefined=jinja2.StrictUndefined,
        autoescape=jinja2.select_autoescape(["html", "j2"], default=True),
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["v"] = format_value
    env.globals["stylesheet"] = lambda: (TEMPLATE_DIR / "report.css").read_text(encoding="utf-8")
    return env


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def file_entries(out_dir: Path, paths: Sequence[Path], manifest: Mapping[str, str] | None = None):
    """Rows ``{name, bytes, sha256, manifest}`` of the written files.

    ``manifest`` ({name in ``c/``: sha256}, from ``c/design.json``) is the hash
    the export recorded; ``manifest`` in a row is ``"matches"``,
    ``"DIFFERS"`` or ``""`` (not in the manifest).
    """
    rows = []
    for p in paths:
        rel = p.relative_to(out_dir).as_posix()
        digest = _sha256(p)
        rec = (manifest or {}).get(rel[2:]) if rel.startswith("c/") else None
        state = "" if rec is None else ("matches" if rec == digest else "DIFFERS")
        rows.append({"name": rel, "bytes": p.stat().st_size, "sha256": digest, "manifest": state})
    return rows


def _export_meta(run: Any) -> dict[str, Any]:
    files = getattr(run, "c_files", None) or {}
    text = files.get("design.json")
    return json.loads(text) if text else {}


def report_context(
    run: Any,
    *,
    files: Sequence[Mapping[str, Any]] = (),
    figures: Sequence[Any] | None = None,
    command: str | None = None,
    joint: str | None = None,
) -> dict[str, Any]:
    """Everything the template shows, from a :class:`~sea_design.pipeline.DesignRun`."""
    r: DesignResult = run.result
    warnings = list(r.warnings)
    manifest_bad = [f["name"] for f in files if f.get("manifest") == "DIFFERS"]
    if manifest_bad:
        warnings.insert(
            0,
            Finding(
                "action",
                "exported files differ from their manifest",
                "The sha256 of " + ", ".join(manifest_bad) + " differs from c/design.json.",
            ),
        )
    act = r.actuator
    name = act.name or (
        "Symbitron, Table I of the paper" if is_table_one(act.to_dict()) else "custom actuator"
    )
    d = r.demands
    return {
        "r": r,
        "h": headline(r),
        "rh": robust_headline(r),
        "joint": joint,
        "title": (f"{joint}: " if joint else "")
        + f"SEA torque controller, {d.wd_hz:g} Hz, ζ_d = {d.zd:g}",
        "actuator_name": name,
        "records": certificate_views(r),
        "warnings": warnings,
        "n_action": sum(w.severity == "action" for w in warnings),
        "discrepancies": applicable_discrepancies(r),
        "figures": design_figures(run) if figures is None else list(figures),
        "files": list(files),
        "export": _export_meta(run).get("export", {}),
        "command": command or reproduce_command(r),
        "versions": versions(),
    }


def render_report(run: Any, **context: Any) -> str:
    """The HTML text of the report of ``run`` (see :func:`report_context` for the options)."""
    return str(
        html_environment().get_template("report.html.j2").render(**report_context(run, **context))
    )


def write_report(
    run: Any,
    out_dir: str | Path,
    written: Sequence[Path],
    *,
    command: str | None = None,
    joint: str | None = None,
) -> Path:
    """Write ``report.html`` into ``out_dir``, listing ``written`` with their hashes."""
    out = Path(out_dir)
    manifest = _export_meta(run).get("export", {}).get("files")
    rows = file_entries(out, [p for p in written if p.name != REPORT_NAME], manifest)
    path = out / REPORT_NAME
    command = command or reproduce_command(run.result, output=str(out_dir))
    return write_text(path, render_report(run, files=rows, command=command, joint=joint))
