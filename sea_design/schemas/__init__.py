"""Published JSON Schemas of the files sea-design writes.

``design.schema.json``: ``design.json`` of ``sea-design design`` (the typed
:class:`~sea_design.design_result.DesignResult`, ``schema_version`` 2).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

__all__ = ["SCHEMA_DIR", "design_schema"]

#: The folder of the shipped schemas.
SCHEMA_DIR = Path(__file__).resolve().parent


def design_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of ``design.json``."""
    return json.loads((SCHEMA_DIR / "design.schema.json").read_text(encoding="utf-8"))
