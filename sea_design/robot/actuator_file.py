"""A minimal actuator file reader: ``actuator.toml`` → :class:`~sea_design.Actuator`.

The file holds the parameters of eq. (1) in SI units, either at the top level
or in an ``[actuator]`` table::

    name = "hip"          # optional label
    jm = 1.6              # reflected motor inertia, kg·m²
    bm = 3.2              # reflected motor damping, N·m·s/rad
    k = 2500.0            # spring stiffness, N·m/rad
    ti = 0.001            # delay controller -> motor, s   (default 0)
    to = 0.002            # delay sensor -> controller, s  (default 0)
    tau_max = 300.0       # motor torque limit, N·m        (default: unlimited)

``uncertainty`` (written by an identification) is accepted and ignored here.

This is the one reader of the robot file (:mod:`sea_design.robot.config`);
it is kept minimal so that it can be merged with the reader of ``--actuator
FILE`` when that lands (same keys, same problems list).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..model.actuator import Actuator

__all__ = ["ACTUATOR_KEYS", "actuator_problems", "actuator_from_mapping", "read_actuator_file"]

#: The keys of an actuator table: the fields of :class:`~sea_design.Actuator`.
ACTUATOR_KEYS = ("jm", "bm", "k", "ti", "to", "tau_max", "name")
_REQUIRED = ("jm", "bm", "k")
_IGNORED = ("uncertainty",)


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def actuator_problems(table: Mapping[str, Any]) -> list[tuple[str, str]]:
    """Every problem of an actuator table, as ``(key, message)`` (empty: valid)."""
    out: list[tuple[str, str]] = []
    for key in table:
        if key not in ACTUATOR_KEYS and key not in _IGNORED:
            out.append((key, f"unknown key (expected one of {', '.join(ACTUATOR_KEYS)})"))
    for key in _REQUIRED:
        if key not in table:
            out.append((key, "missing"))
    rules = {"jm": "> 0", "k": "> 0", "bm": ">= 0", "ti": ">= 0", "to": ">= 0", "tau_max": "> 0"}
    for key, rule in rules.items():
        if key not in table:
            continue
        v = table[key]
        if not _number(v):
            out.append((key, f"must be a finite number (got {v!r})"))
        elif (rule == "> 0" and v <= 0) or (rule == ">= 0" and v < 0):
            out.append((key, f"must be {rule} (got {v!r})"))
    if "name" in table and not isinstance(table["name"], str):
        out.append(("name", f"must be a string (got {table['name']!r})"))
    return out


def actuator_from_mapping(table: Mapping[str, Any]) -> Actuator:
    """The actuator of a valid table (check :func:`actuator_problems` first)."""
    tau = table.get("tau_max")
    return Actuator(
        jm=float(table["jm"]),
        bm=float(table["bm"]),
        k=float(table["k"]),
        ti=float(table.get("ti", 0.0)),
        to=float(table.get("to", 0.0)),
        tau_max=None if tau is None else float(tau),
        name=str(table.get("name", "")),
    )


def read_actuator_file(path: str | Path) -> tuple[dict[str, Any], list[tuple[str, str]]]:
    """Read an actuator file: ``(table, problems)``; ``problems`` names each bad key."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}, [("", f"file {str(p)!r} not found")]
    except (OSError, UnicodeDecodeError) as exc:
        return {}, [("", f"cannot read {str(p)!r}: {exc}")]
    except tomllib.TOMLDecodeError as exc:
        return {}, [("", f"{p.name} is not valid TOML: {exc}")]
    table = data.get("actuator", data)
    if not isinstance(table, dict):
        return {}, [("actuator", "must be a table")]
    return table, actuator_problems(table)
