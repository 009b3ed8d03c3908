"""One C library for a whole robot: every joint's controller, prefixed per joint, one Makefile.

The joint sources are the texts the C export rendered for each joint's prefix
(:func:`sea_design.export.render_export`, so they are the files of the joint's
own ``c/`` folder, byte for byte); this module adds ``NAME.h`` (includes every
joint's headers), ``NAME_example.c`` (every joint in one program), the
``Makefile`` (``libNAME.a`` and the example) and ``design.json`` (the
manifest: per joint its prefix and provenance, and the sha256 of every file).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from .._json import dumps
from ..export.render import _lit

__all__ = ["LIBRARY_TEMPLATES", "joint_sources", "render_library"]

#: The templates of the robot library.
LIBRARY_TEMPLATES = Path(__file__).resolve().parent / "templates"


@lru_cache(maxsize=1)
def _environment() -> Any:
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(LIBRARY_TEMPLATES)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["c_double"] = lambda x: _lit(x, "double")
    return env


def joint_sources(c_files: Mapping[str, str], prefix: str) -> dict[str, str]:
    """The four sources of one joint (``PREFIX.h/.c``, ``PREFIX_design.h/.c``) of its export."""
    names = (f"{prefix}.h", f"{prefix}.c", f"{prefix}_design.h", f"{prefix}_design.c")
    return {n: c_files[n] for n in names}


def render_library(
    name: str, joints: Sequence[Mapping[str, Any]], *, config: str = "robot.toml"
) -> dict[str, str]:
    """Every file of the robot library, ``{file name: text}``.

    ``joints``: per joint ``name``, ``prefix``, ``c_files`` (its export) and
    ``actuator`` (:meth:`~sea_design.Actuator.to_dict`).
    """
    files: dict[str, str] = {}
    ctx_joints = []
    per_joint: dict[str, Any] = {}
    for j in joints:
        p = j["prefix"]
        src = joint_sources(j["c_files"], p)
        files.update(src)
        act = j["actuator"]
        tau = act.get("tau_max")
        ctx_joints.append(
            {
                "name": j["name"],
                "p": p,
                "P": p.upper(),
                "jm": act["jm"],
                "bm": act["bm"],
                "k": act["k"],
                "step": 0.1 * (tau if tau is not None else 100.0),
            }
        )
        meta = json.loads(j["c_files"]["design.json"])
        per_joint[j["name"]] = {
            "prefix": p,
            "files": sorted(src),
            "export": meta.get("export", {}),
            "demands": meta.get("demands", {}),
            "alpha": meta.get("alpha", {}),
        }
    env = _environment()
    ctx = {"name": name, "NAME": name.upper(), "joints": ctx_joints, "config": config}
    files[f"{name}.h"] = env.get_template("robot.h.j2").render(**ctx)
    files[f"{name}_example.c"] = env.get_template("example.c.j2").render(**ctx)
    files["Makefile"] = env.get_template("Makefile.j2").render(**ctx)
    manifest = {
        "tool": "sea-design design --config",
        "library": name,
        "config": config,
        "joints": per_joint,
        "files": {n: hashlib.sha256(t.encode()).hexdigest() for n, t in files.items()},
    }
    files["design.json"] = dumps(manifest, indent=2) + "\n"
    return files
