"""The robot file of ``sea-design design --config robot.toml``: one table per joint.

::

    [robot]                      # optional
    name = "leg"                 # the C library: libleg.a, leg.h (default "robot")
    rate_hz = 1000.0             # any joint key here is a default for every joint

    [joint.hip]                  # the joint's name: its folder and default C prefix
    actuator = "hip.toml"        # an actuator file, relative to this file ...
    wd_hz = 25.0
    zd = 1.0

    [joint.knee]
    prefix = "knee"
    actuator = { jm = 0.9851, bm = 1.9702, k = 1534.0, ti = 0.001, to = 0.002, tau_max = 225.0 }
    wd_hz = 30.0                 # ... or an inline table

Joint keys (the names of ``design.json``'s "demands", Hz where the name says
so): ``actuator`` (required), ``prefix``, ``wd_hz``, ``zd``, ``wq_hz``, ``zq``,
``rate_hz``, ``alpha``, ``d_filter_hz``, ``method`` (``"implemented"``, the
default: tuned on the loop that runs; ``"corrected"``: the paper's eq. 13;
``"naive"``), ``solver``, ``peak_db``, ``allow_nonpassive``, ``passivity_layer``,
``step_amplitude``, ``step_filter_hz``, ``periods``; defaults as ``sea-design design``.

A joint designed for a box of true plants, as ``sea-design design --actuator FILE
--robust`` (its gains tuned and its deployed loop certified for every plant and
delay of the box): ``robust = true`` takes the ``[uncertainty]`` box of the
joint's actuator (a file written by ``sea-design identify -o``, or an inline
table with an ``uncertainty`` table in the actuator file's format), its delay
interval widened by ``jitter_ms`` of computation jitter; ``bandwidth_band``
(default 0.05: the robust tuning holds the bandwidth within ±5 %).

:func:`load_robot` checks everything before anything is computed and raises
one :class:`RobotConfigError` listing every bad entry, one line each, naming
the joint and the key.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._inputs import read_input_text
from .._limits import MAX_JITTER_MS
from .._validate import PHYSICAL_RANGES
from ..design_result import RobustDemand
from ..errors import InvalidData, SeaDesignError
from ..export.render import RESERVED_PREFIXES, validate_prefix
from ..model.actuator import Actuator
from ..model.actuator_file import actuator_from_table, read_actuator_file
from ..model.gains import BUTTERWORTH_DAMPING
from ..robust_demand import robust_from_actuator_file, robust_from_actuator_table

__all__ = [
    "JOINT_KEYS",
    "RESERVED_JOINT_NAMES",
    "JointSpec",
    "RobotConfig",
    "RobotConfigError",
    "load_robot",
]

#: Joint keys and their defaults (those of ``sea-design design``).
JOINT_KEYS: dict[str, Any] = {
    "actuator": None,
    "prefix": None,
    "wd_hz": 30.0,
    "zd": 1.0,
    "wq_hz": 10.0,
    "zq": BUTTERWORTH_DAMPING,
    "rate_hz": 1000.0,
    "alpha": None,
    "d_filter_hz": None,
    "method": "implemented",
    "solver": "root",
    "allow_nonpassive": False,
    "peak_db": None,
    "passivity_layer": False,
    "step_amplitude": 70.0,
    "step_filter_hz": 20.0,
    "periods": 10.0,
    "robust": False,
    "jitter_ms": None,
    "bandwidth_band": None,
}
#: The physical range (sea_design._validate.PHYSICAL_RANGES, docs/input_ranges.md) of
#: every numeric joint key: the same table as the CLI flags and the API arguments.
_KINDS = {
    "wd_hz": "frequency",
    "zd": "damping_ratio",
    "wq_hz": "frequency",
    "zq": "damping_ratio",
    "rate_hz": "rate",
    "d_filter_hz": "frequency",
    "step_filter_hz": "frequency",
    "step_amplitude": "step_amplitude",
    "periods": "periods",
    "alpha": "fraction",
}
_CHOICES = {"method": ("implemented", "corrected", "naive"), "solver": ("root", "casadi")}
_BOOLEAN = ("allow_nonpassive", "passivity_layer", "robust")
_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,47}")
#: Joint names that would be the robot's own entries in OUT (compared case-insensitively:
#: some file systems are); the robot's files (index.html, robot.json) have a dot, joints none.
RESERVED_JOINT_NAMES = ("c",)


class RobotConfigError(SeaDesignError, ValueError):
    """An invalid robot file; ``problems`` holds one line per bad entry."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = tuple(problems)
        super().__init__("\n".join(problems))


@dataclass(frozen=True)
class JointSpec:
    """One joint: its name, C prefix, actuator and the design keys (``options``).

    ``robust``: the box the joint is designed for
    (:class:`~sea_design.design_result.RobustDemand`), None for the nominal plant.
    """

    name: str
    prefix: str
    actuator: Actuator
    actuator_source: str
    options: dict[str, Any] = field(default_factory=dict)
    robust: RobustDemand | None = None

    def option(self, key: str) -> Any:
        return self.options.get(key, JOINT_KEYS[key])


@dataclass(frozen=True)
class RobotConfig:
    """A validated robot file."""

    name: str
    path: Path
    joints: tuple[JointSpec, ...]
    text: str = ""


def _number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _option_problems(opts: Mapping[str, Any]) -> list[tuple[str, str]]:
    out = []
    for key, v in opts.items():
        if key in ("actuator", "prefix"):
            continue
        if key == "bandwidth_band" and not (_number(v) and 0.0 < v < 1.0):
            out.append((key, f"must be a fraction in (0, 1), e.g. 0.05 for +-5 % (got {v!r})"))
        elif key == "jitter_ms" and not (_number(v) and 0.0 <= v <= MAX_JITTER_MS):
            out.append((key, f"must be a jitter in [0, {MAX_JITTER_MS:g}] ms (got {v!r})"))
        elif key in ("bandwidth_band", "jitter_ms"):
            continue
        elif key not in JOINT_KEYS:
            out.append((key, f"unknown key (expected one of {', '.join(JOINT_KEYS)})"))
        elif key in _CHOICES:
            if v not in _CHOICES[key]:
                out.append((key, f"must be one of {', '.join(_CHOICES[key])} (got {v!r})"))
        elif key in _BOOLEAN:
            if not isinstance(v, bool):
                out.append((key, f"must be true or false (got {v!r})"))
        elif not _number(v):
            out.append((key, f"must be a finite number (got {v!r})"))
        elif key in _KINDS and not PHYSICAL_RANGES[_KINDS[key]].contains(float(v)):
            r = PHYSICAL_RANGES[_KINDS[key]]
            out.append((key, f"outside the physical range {r.text()} of a {r.what} (got {v!r})"))
    return out


def _robust(
    opts: Mapping[str, Any], act_value: Any, act: Actuator, base: Path
) -> tuple[RobustDemand | None, list[tuple[str, str]]]:
    """The joint's box (None: nominal), or the problems of its robust keys."""
    robust = opts.get("robust", False) is True
    for key in ("jitter_ms", "bandwidth_band"):
        if opts.get(key) is not None and not robust:
            return None, [(key, "needs robust = true")]
    if not robust:
        return None, []
    kw: dict[str, float] = {"jitter_s": float(opts.get("jitter_ms") or 0.0) * 1e-3}
    if opts.get("bandwidth_band") is not None:
        kw["bandwidth_band"] = float(opts["bandwidth_band"])
    try:
        if isinstance(act_value, str):
            return robust_from_actuator_file(base / act_value, act, **kw), []
        return robust_from_actuator_table(act_value, act, "the inline actuator", **kw), []
    except SeaDesignError as exc:
        return None, [("robust", " ".join(str(exc).split()))]


def _rate_problem(opts: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The rate rule of the C export (rate >= 10 x bandwidth) for one joint."""
    rate, wd = opts.get("rate_hz", JOINT_KEYS["rate_hz"]), opts.get("wd_hz", JOINT_KEYS["wd_hz"])
    if _number(rate) and _number(wd) and rate > 0 < wd and rate < 10.0 * wd:
        return [("rate_hz", f"must be >= 10 x wd_hz = {10.0 * wd:g} Hz (got {rate!r})")]
    return []


def _problem(exc: InvalidData, where: str) -> tuple[str, str]:
    """(key, message) of a refused actuator table: the key named, the file prefix dropped."""
    msg = str(exc)
    msg = msg[len(where) + 2 :] if msg.startswith(where + ": ") else msg
    if exc.key is not None:
        for head in (f"key {exc.key!r} ", f"key {exc.key!r}: ", f"missing key {exc.key!r}"):
            if msg.startswith(head):
                msg = msg[len(head) :].lstrip(": ") or "missing"
                break
    return exc.key or "", msg


def _actuator(value: Any, base: Path) -> tuple[Actuator | None, str, list[tuple[str, str]]]:
    """The joint's actuator: a file name (relative to the robot file) or an inline table.

    Both are read by the one actuator reader,
    :func:`sea_design.model.actuator_file.actuator_from_table`.
    """
    if value is None:
        return (
            None,
            "",
            [("actuator", "missing (a table of jm, bm, k, ti, to, tau_max, or a file)")],
        )
    if isinstance(value, str):
        where = f"actuator ({value})"
        try:
            return read_actuator_file(base / value).actuator, value, []
        except InvalidData as exc:
            k, m = _problem(exc, str(base / value))
            return None, value, [(where + (f": key '{k}'" if k else ""), m)]
    if isinstance(value, dict):
        try:
            return actuator_from_table(value, "actuator").actuator, "inline", []
        except InvalidData as exc:
            k, m = _problem(exc, "actuator")
            return None, "inline", [(f"actuator.{k}" if k else "actuator", m)]
    return None, "", [("actuator", f"must be a table or a file name (got {value!r})")]


def _line(file: str, joint: str | None, key: str, msg: str) -> str:
    where = f"{file}: " + (f"joint '{joint}': " if joint else "")
    if key.startswith("actuator ("):  # a problem inside an actuator file
        return f"{where}key {key}: {msg}"
    return f"{where}key '{key}': {msg}" if key else f"{where}{msg}"


def load_robot(path: str | Path) -> RobotConfig:
    """Read and validate a robot file; raise :class:`RobotConfigError` listing every problem."""
    p = Path(path)
    file = p.name
    if not p.exists():
        raise RobotConfigError([f"{p!s}: robot file not found"])
    try:
        text = read_input_text(p, field="config")  # regular files only, size-capped
    except InvalidData as exc:
        raise RobotConfigError([str(exc)]) from None
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise RobotConfigError([f"{file}: not valid TOML: {exc or 'nested too deeply'}"]) from None
    problems: list[str] = []
    for key in data:
        if key not in ("robot", "joint"):
            problems.append(
                _line(file, None, key, "unknown key (expected [robot] and [joint.NAME])")
            )
    robot = data.get("robot", {})
    if not isinstance(robot, dict):
        problems.append(_line(file, None, "robot", "must be a table"))
        robot = {}
    name = robot.get("name", "robot")
    try:
        validate_prefix(name) if isinstance(name, str) else validate_prefix("")
    except SeaDesignError:
        problems.append(_line(file, None, "robot.name", f"must be a C identifier (got {name!r})"))
    defaults = {k: v for k, v in robot.items() if k != "name"}
    if "prefix" in defaults:
        problems.append(_line(file, None, "robot.prefix", "a prefix is per joint"))
    for key, msg in _option_problems({k: v for k, v in defaults.items() if k != "prefix"}):
        if msg.startswith("unknown key"):
            msg = msg.replace("expected one of", "expected name, or a joint key as a default:")
        problems.append(_line(file, None, f"robot.{key}", msg))
    joints_raw = data.get("joint")
    if not isinstance(joints_raw, dict) or not joints_raw:
        problems.append(
            _line(file, None, "joint", "no joint: add one table [joint.NAME] per joint")
        )
        joints_raw = {}
    joints: list[JointSpec] = []
    seen: dict[str, str] = {}
    for jname, table in joints_raw.items():
        if not isinstance(table, dict):
            problems.append(_line(file, jname, "", "must be a table [joint.NAME]"))
            continue
        if not _NAME_RE.fullmatch(jname):
            problems.append(
                _line(file, jname, "", "the joint name must be a letter, then letters, digits or _")
            )
        elif jname.lower() in RESERVED_JOINT_NAMES:
            problems.append(
                _line(
                    file,
                    jname,
                    "",
                    f"the name {jname!r} is the robot's C library folder (OUT/c); "
                    "name the joint otherwise",
                )
            )
        opts = {**defaults, **table}
        bad = _option_problems(table) + _rate_problem(opts)
        prefix = table.get("prefix", jname)
        try:
            prefix = validate_prefix(prefix)
        except SeaDesignError:
            bad.append(
                ("prefix", f"must be a C identifier, not a C keyword or header (got {prefix!r})")
            )
        else:
            clash = _prefix_clash(prefix, seen, name)
            if clash:
                bad.append(("prefix", clash))
            seen.setdefault(prefix, jname)
        act, source, act_probs = _actuator(opts.get("actuator"), p.parent)
        bad += act_probs
        box = None
        if not bad and act is not None:
            box, box_probs = _robust(opts, opts.get("actuator"), act, p.parent)
            bad += box_probs
        problems += [_line(file, jname, k, m) for k, m in bad]
        if not bad and act is not None:
            options = {k: v for k, v in opts.items() if k not in ("actuator", "prefix")}
            joints.append(JointSpec(jname, prefix, act, source, options, box))
    if problems:
        raise RobotConfigError(problems)
    return RobotConfig(str(name), p, tuple(joints), text)


def _prefix_clash(prefix: str, seen: Mapping[str, str], robot: str) -> str:
    """Why ``prefix`` cannot share one library with the ``seen`` ones, or ``""``."""
    lib = robot if isinstance(robot, str) else ""
    for other, joint in [*seen.items(), (lib, "(the robot library name)")]:
        if not other:
            continue
        who = f"joint '{joint}'" if not joint.startswith("(") else "the robot name"
        if prefix.upper() == other.upper():
            return f"{prefix!r} is already used by {who} (prefixes must differ, also in case)"
        for a, b in ((prefix, other), (other, prefix)):
            if a.upper().startswith(b.upper() + "_"):
                return (
                    f"{prefix!r} and {other!r} ({who}): one starts with the other plus '_', "
                    "so their symbols and files could collide"
                )
    if prefix in RESERVED_PREFIXES:  # pragma: no cover - validate_prefix refuses these
        return f"{prefix!r} is a C standard header name"
    return ""
