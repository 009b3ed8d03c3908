"""Actuator files: an :class:`~sea_design.model.actuator.Actuator` and its uncertainty in TOML.

Every command that takes an actuator reads one with ``--actuator FILE``
(flags such as ``--jm`` override single values); ``sea-design identify -o``
writes one. The format::

    name = "bench SEA"
    jm = 0.9851          # kg*m^2
    bm = 1.9702          # N*m*s/rad
    k = 1534.0           # N*m/rad
    ti = 0.001           # s, controller -> motor   } or the total
    to = 0.002           # s, sensor -> controller  }   delay = 0.003
    tau_max = 225.0      # N*m (omit: no limit)

    [uncertainty]        # optional
    confidence = 0.95    # optional: the level the intervals were estimated at
    jm = [0.97, 1.00]    # absolute interval (lo, hi) ...
    bm = 0.3             # ... or a relative half-width (0.3 = "30%")
    k = "5%"
    delay = [0.0028, 0.0032]

    [identification]     # optional provenance (written by identify, not interpreted)

``delay`` is the total T_i + T_o; given alone it is read as T_i = delay,
T_o = 0 (the split is not observable from u → τ_k data, and passivity with
delays depends on the total only); with ``ti`` or ``to`` the other is the
remainder. The uncertainty is returned as absolute intervals keyed ``"jm"``,
``"bm"``, ``"k"``, ``"delay"``, the form the robust α_max's ``uncertainty=`` takes.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._inputs import loads_toml, read_input_text
from .._outputs import write_text
from ..errors import InvalidData, InvalidParameter, OutputRefused
from .actuator import Actuator

__all__ = [
    "ActuatorFile",
    "UNCERTAINTY_KEYS",
    "read_actuator_file",
    "read_actuator_table",
    "actuator_from_table",
    "actuator_file_text",
    "write_actuator_file",
]

#: Keys of the ``[uncertainty]`` table (besides ``confidence``).
UNCERTAINTY_KEYS = ("jm", "bm", "k", "delay")
_TOP_KEYS = (
    "name",
    "jm",
    "bm",
    "k",
    "ti",
    "to",
    "delay",
    "tau_max",
    "uncertainty",
    "identification",
)
_UNITS = {
    "jm": "kg*m^2",
    "bm": "N*m*s/rad",
    "k": "N*m/rad",
    "ti": "s, controller -> motor",
    "to": "s, sensor -> controller",
    "delay": "s, total T_i + T_o (identified; read as ti = delay, to = 0)",
    "tau_max": "N*m",
}


@dataclass(frozen=True)
class ActuatorFile:
    """What an actuator file holds.

    Attributes
    ----------
    actuator : Actuator
    uncertainty : dict
        name ("jm", "bm", "k", "delay") → absolute (lo, hi); empty when absent.
    confidence : float or None
        The level the intervals were stated at, if given.
    path : str
    """

    actuator: Actuator
    uncertainty: dict[str, tuple[float, float]] = field(default_factory=dict)
    confidence: float | None = None
    path: str = ""


def _number(where: str, key: str, v: object) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InvalidData(f"{where}: key {key!r} must be a number, got {v!r}", key=key)
    x = float(v)
    if not math.isfinite(x):
        raise InvalidData(f"{where}: key {key!r} must be finite, got {v!r}", key=key)
    return x


def _interval(where: str, key: str, v: object, nominal: float) -> tuple[float, float]:
    k = f"uncertainty.{key}"
    if isinstance(v, str):
        text = v.strip()
        if not text.endswith("%"):
            raise InvalidData(
                f"{where}: key {k!r} = {v!r}: a string must be a percentage like '10%'", key=k
            )
        try:
            rel = float(text[:-1]) / 100.0
        except ValueError:
            raise InvalidData(f"{where}: key {k!r} = {v!r} is not a percentage", key=k) from None
        v = rel
    if isinstance(v, list):
        if len(v) != 2:
            raise InvalidData(f"{where}: key {k!r} must be [lo, hi], got {len(v)} values", key=k)
        lo, hi = (_number(where, k, x) for x in v)
    else:
        rel = _number(where, k, v)
        if rel < 0:
            raise InvalidData(
                f"{where}: key {k!r} = {v!r}: a relative half-width must be >= 0", key=k
            )
        lo, hi = nominal * (1.0 - rel), nominal * (1.0 + rel)
    if not lo <= hi:
        raise InvalidData(f"{where}: key {k!r} = [{lo!r}, {hi!r}] needs lo <= hi", key=k)
    floor_ok = lo > 0 if key in ("jm", "k") else lo >= 0
    if not floor_ok:
        need = "> 0" if key in ("jm", "k") else ">= 0"
        raise InvalidData(
            f"{where}: key {k!r} = [{lo!r}, {hi!r}]: its lower end must be {need}", key=k
        )
    return (lo, hi)


def _delays(where: str, doc: Mapping[str, Any]) -> tuple[float, float]:
    ti = _number(where, "ti", doc["ti"]) if "ti" in doc else None
    to = _number(where, "to", doc["to"]) if "to" in doc else None
    if "delay" not in doc:
        return (ti or 0.0, to or 0.0)
    total = _number(where, "delay", doc["delay"])
    if ti is None and to is None:
        return total, 0.0
    if ti is not None and to is not None:
        if abs(ti + to - total) > 1e-12 * max(1.0, total):
            raise InvalidData(
                f"{where}: key 'delay' = {total!r} is not ti + to = {ti + to!r}", key="delay"
            )
        return ti, to
    if ti is not None:
        return ti, total - ti
    assert to is not None
    return total - to, to


def read_actuator_file(path: str | Path) -> ActuatorFile:
    """Read an actuator TOML (see the module docstring).

    Raises
    ------
    InvalidData
        Not a regular file (a FIFO, a device), over
        :data:`~sea_design._inputs.MAX_CONFIG_BYTES`, unreadable or invalid
        TOML (also nested too deeply), a missing/unknown/ill-typed key, or a
        value outside its domain; the message names the file and the key.
    """
    return actuator_from_table(read_actuator_table(path), str(path), default_name=Path(path).stem)


def read_actuator_table(path: str | Path) -> Mapping[str, Any]:
    """The parsed table of an actuator TOML, not yet checked (:func:`actuator_from_table`
    checks it): the top level, or its ``[actuator]`` table (robot files).

    Raises
    ------
    InvalidData
        Not a regular file, over :data:`~sea_design._inputs.MAX_CONFIG_BYTES`,
        unreadable or invalid TOML (also nested too deeply).
    """
    # a regular file of at most MAX_CONFIG_BYTES; a deeply nested document is InvalidData
    doc = loads_toml(read_input_text(path, field="actuator"), str(path))
    if set(doc) == {"actuator"} and isinstance(doc["actuator"], dict):
        doc = doc["actuator"]  # the parameters in an [actuator] table (robot files)
    return doc


def actuator_from_table(
    doc: Mapping[str, Any], where: str = "actuator", *, default_name: str = ""
) -> ActuatorFile:
    """The :class:`ActuatorFile` of a parsed table (a file's top level, or an inline table).

    Raises
    ------
    InvalidData
        A missing/unknown/ill-typed key or a value outside its domain; the
        message names ``where`` and the key (also as ``key``).
    """
    unknown = [key for key in doc if key not in _TOP_KEYS]
    if unknown:
        raise InvalidData(
            f"{where}: unknown key {unknown[0]!r} (known: {', '.join(_TOP_KEYS)})", key=unknown[0]
        )
    for key in ("jm", "bm", "k"):
        if key not in doc:
            raise InvalidData(f"{where}: missing key {key!r}", key=key)
    name = doc.get("name", default_name)
    if not isinstance(name, str):
        raise InvalidData(f"{where}: key 'name' must be a string, got {name!r}", key="name")
    jm, bm, k = (_number(where, key, doc[key]) for key in ("jm", "bm", "k"))
    ti, to = _delays(where, doc)
    tau_max = _number(where, "tau_max", doc["tau_max"]) if "tau_max" in doc else None
    try:
        act = Actuator(jm, bm, k, ti, to, tau_max, name)
    except InvalidParameter as exc:
        raise InvalidData(
            f"{where}: key {exc.field!r} = {exc.value!r}: {exc.requirement}", key=exc.field
        ) from None
    unc: dict[str, tuple[float, float]] = {}
    conf = None
    table = doc.get("uncertainty", {})
    if not isinstance(table, dict):
        raise InvalidData(f"{where}: 'uncertainty' must be a table")
    nominal = {"jm": act.jm, "bm": act.bm, "k": act.k, "delay": act.total_delay}
    for key, v in table.items():
        if key == "confidence":
            conf = _number(where, "uncertainty.confidence", v)
            if not 0 < conf < 1:
                raise InvalidData(
                    f"{where}: key 'uncertainty.confidence' = {v!r} must lie in (0, 1)",
                    key="uncertainty.confidence",
                )
        elif key in UNCERTAINTY_KEYS:
            unc[key] = _interval(where, key, v, nominal[key])
        else:
            raise InvalidData(
                f"{where}: unknown key 'uncertainty.{key}' (known: confidence, "
                f"{', '.join(UNCERTAINTY_KEYS)})",
                key=f"uncertainty.{key}",
            )
    if "identification" in doc and not isinstance(doc["identification"], dict):
        raise InvalidData(f"{where}: 'identification' must be a table")
    return ActuatorFile(act, unc, conf, where)


# ---------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else _string(k)


def _string(s: str) -> str:
    # JSON escapes are TOML basic-string escapes; DEL must be escaped in TOML too
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"a non-finite number {v!r} cannot be written")
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if hasattr(v, "item"):  # numpy scalar
        return _value(v.item())
    raise ValueError(f"cannot write {type(v).__name__} {v!r} to TOML")


def _table(name: str, d: dict[str, Any], out: list[str]) -> None:
    scalars = {k: v for k, v in d.items() if not isinstance(v, dict) and v is not None}
    tables = {k: v for k, v in d.items() if isinstance(v, dict)}
    out.append("")
    out.append(f"[{name}]")
    out.extend(f"{_key(k)} = {_value(v)}" for k, v in scalars.items())
    for k, v in tables.items():
        _table(f"{name}.{_key(k)}", v, out)


def actuator_file_text(
    actuator: Actuator,
    *,
    uncertainty: dict[str, tuple[float, float]] | None = None,
    confidence: float | None = None,
    total_delay: bool = False,
    identification: dict[str, Any] | None = None,
    comment: str = "",
) -> str:
    """The TOML text of an actuator file (read back by :func:`read_actuator_file`).

    Parameters
    ----------
    actuator : Actuator
    uncertainty : dict, optional
        name → absolute (lo, hi), keys among :data:`UNCERTAINTY_KEYS`.
    confidence : float, optional
        Level of the intervals.
    total_delay : bool
        Write ``delay = T_i + T_o`` instead of ``ti``/``to`` (an identified delay).
    identification : dict, optional
        Provenance written as the ``[identification]`` table (scalars, lists, sub-tables).
    comment : str
        Lines written as ``#`` comments at the top.
    """
    lines = [f"# {c}".rstrip() for c in comment.splitlines()] if comment else []
    lines.append(f"name = {_string(actuator.name)}")
    vals: list[tuple[str, float]] = [("jm", actuator.jm), ("bm", actuator.bm), ("k", actuator.k)]
    if total_delay:
        vals.append(("delay", actuator.total_delay))
    else:
        vals += [("ti", actuator.ti), ("to", actuator.to)]
    if actuator.tau_max is not None:
        vals.append(("tau_max", actuator.tau_max))
    lines.extend(f"{k} = {_value(float(v))}  # {_UNITS[k]}" for k, v in vals)
    if uncertainty:
        bad = [k for k in uncertainty if k not in UNCERTAINTY_KEYS]
        if bad:
            raise InvalidParameter("uncertainty", bad[0], f"keys must be among {UNCERTAINTY_KEYS}")
        table: dict[str, Any] = {}
        if confidence is not None:
            table["confidence"] = float(confidence)
        table.update({k: [float(lo), float(hi)] for k, (lo, hi) in uncertainty.items()})
        _table("uncertainty", table, lines)
    if identification:
        _table("identification", identification, lines)
    text = "\n".join(lines) + "\n"
    tomllib.loads(text)  # what we write is valid TOML
    return text


def write_actuator_file(
    path: str | Path,
    actuator: Actuator,
    *,
    force: bool = False,
    **kwargs: Any,
) -> Path:
    """Write :func:`actuator_file_text` to ``path`` atomically; never overwrite unless ``force``.

    The one safe writer of the package (:func:`sea_design._outputs.write_text`):
    a temporary file in the same folder, renamed into place, so a reader never
    sees a partial file.

    Raises
    ------
    OutputRefused
        ``path`` exists and ``force`` is false, or it cannot be written.
    """
    target = Path(path)
    text = actuator_file_text(actuator, **kwargs)
    if (target.exists() or target.is_symlink()) and not force:
        raise OutputRefused(
            "output", str(target), "exists (pass --force / force=True to overwrite)"
        )
    return write_text(target, text)
