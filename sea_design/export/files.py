"""Write an export: ``design.json`` (provenance plus file hashes) and the files into a folder."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from .._json import dumps
from .._outputs import check_file, check_folder, make_parents, write_text
from ..errors import SeaDesignError

__all__ = ["OutputExists", "check_output_dir", "with_provenance", "write_export"]


class OutputExists(SeaDesignError, ValueError):
    """The output folder exists and is not empty (override: ``force``)."""

    field = "output"


def check_output_dir(out_dir: str | Path, force: bool) -> Path:
    """Refuse an unusable output folder before anything is computed; return the path.

    Refused: a folder whose parent is missing or not a folder, a path that
    exists and is not a folder (:func:`sea_design._outputs.check_folder`), and
    a non-empty folder unless ``force``.
    """
    out = check_folder(out_dir, field="output")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise OutputExists(
            f"output folder {str(out)!r} exists and is not empty (use --force to overwrite)"
        )
    return out


def with_provenance(
    provenance: dict[str, Any], files: dict[str, str], prefix: str, precision: str
) -> dict[str, str]:
    """Add ``design.json``: the provenance plus the sha256 of every file (the manifest)."""
    meta = dict(provenance)
    meta["export"] = {
        "prefix": prefix,
        "precision": precision,
        "files": {name: hashlib.sha256(text.encode()).hexdigest() for name, text in files.items()},
    }
    files["design.json"] = dumps(meta, indent=2) + "\n"
    return files


def write_export(out_dir: str | Path, files: dict[str, str], *, force: bool = False) -> list[Path]:
    """Write ``files`` ({name: text}) into ``out_dir`` (created if needed, with its parents).

    Every target is checked before the first file is written (an existing
    one must be a regular file, also with ``force``); each file is written
    atomically.

    Raises
    ------
    OutputExists
        ``out_dir`` exists and is not empty and ``force`` is false.
    sea_design.errors.OutputRefused
        A target exists and is not a regular file, or a name is not a plain file name.
    """
    out = Path(out_dir)
    make_parents(out)
    out = check_output_dir(out, force)
    for name in files:
        if Path(name).name != name:
            raise OutputExists(f"export file name {name!r} is not a plain file name")
        if out.is_dir():
            check_file(out / name, field="output")
    out.mkdir(exist_ok=True)
    return [write_text(out / name, text) for name, text in files.items()]
