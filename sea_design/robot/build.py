"""Design every joint of a robot file, then write the joints, one C library and ``index.html``.

:func:`build_robot` first checks every joint's demand (tuning, certified α,
rate rule: :func:`sea_design.export.design_export`, fast) and reports every
refusal at once, naming the joint and the key; only then does it run the whole
pipeline (:func:`sea_design.pipeline.build_design`) per joint. Nothing is
written by it. :func:`write_robot` writes::

    OUT/robot.json        the robot: file, joints, and the sha256 of every file
    OUT/index.html        the joints compared (sea_design.robot.index)
    OUT/c/                one library: every joint's sources, NAME.h, Makefile
    OUT/JOINT/            each joint's sea-design design folder (report.html, c/, ...)
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._json import dumps
from .._outputs import write_text
from ..errors import InfeasibleDesign, InvalidParameter, SeaDesignError
from ..export.files import OutputExists
from ..model.gains import DobFilter
from .config import JointSpec, RobotConfig, RobotConfigError

__all__ = [
    "ROBOT_MARKER",
    "JointRun",
    "RobotRun",
    "build_robot",
    "check_robot_dir",
    "write_robot",
    "robot_command",
]

#: ``robot.json`` "tool" entry that marks a folder as ours (safe to overwrite).
ROBOT_MARKER = "sea-design design --config"

#: progress(joint, step, of, what)
RobotProgress = Callable[[str, int, int, str], None]


@dataclass(frozen=True)
class JointRun:
    """A joint and its design (a :class:`~sea_design.pipeline.DesignRun`)."""

    spec: JointSpec
    run: Any


@dataclass(frozen=True)
class RobotRun:
    """Every joint of a robot file, designed."""

    config: RobotConfig
    joints: tuple[JointRun, ...]


_FIELD_KEYS = {"bandwidth_hz": "wd_hz", "damping": "zd", "q": "wq_hz", "name": "prefix"}


def _key_of(exc: Exception) -> str:
    from ..export.bundle import NonPassiveAlpha, RateTooLow

    if isinstance(exc, RateTooLow):
        return "rate_hz"
    if isinstance(exc, NonPassiveAlpha):
        return "alpha"
    if isinstance(exc, InfeasibleDesign):
        return "wd_hz"
    if isinstance(exc, InvalidParameter):
        return _FIELD_KEYS.get(exc.field, exc.field)
    return ""


def _design_kwargs(j: JointSpec) -> dict[str, Any]:
    return {
        "rate_hz": float(j.option("rate_hz")),
        "alpha": None if j.option("alpha") is None else float(j.option("alpha")),
        "d_filter_hz": None if j.option("d_filter_hz") is None else float(j.option("d_filter_hz")),
        "method": j.option("method"),
        "solver": j.option("solver"),
        "allow_nonpassive": bool(j.option("allow_nonpassive")),
        "peak_db": None if j.option("peak_db") is None else float(j.option("peak_db")),
        "passivity_layer": True if j.option("passivity_layer") else None,
    }


def _q(j: JointSpec) -> DobFilter:
    return DobFilter(float(j.option("wq_hz")), float(j.option("zq")))


def build_robot(config: RobotConfig, progress: RobotProgress | None = None) -> RobotRun:
    """Design every joint; raise :class:`RobotConfigError` naming each joint that is refused."""
    from ..export.bundle import design_export
    from ..pipeline import build_design

    file = config.path.name
    problems = []
    for j in config.joints:  # fast: every refusal happens here, before any simulation
        try:
            design_export(
                j.actuator,
                float(j.option("wd_hz")),
                float(j.option("zd")),
                _q(j),
                **_design_kwargs(j),
            )
        except (SeaDesignError, ValueError) as exc:
            key = _key_of(exc)
            msg = " ".join(str(exc).split())
            problems.append(f"{file}: joint '{j.name}': " + (f"key '{key}': " if key else "") + msg)
    if problems:
        raise RobotConfigError(problems)
    runs = []
    for j in config.joints:
        say = None
        if progress is not None:
            say = lambda i, n, what, _j=j.name: progress(_j, i, n, what)
        run = build_design(
            j.actuator,
            float(j.option("wd_hz")),
            float(j.option("zd")),
            _q(j),
            step_amplitude=float(j.option("step_amplitude")),
            step_filter_hz=float(j.option("step_filter_hz")),
            periods=float(j.option("periods")),
            progress=say,
            prefix=j.prefix,
            **_design_kwargs(j),
        )
        runs.append(JointRun(j, run))
    return RobotRun(config, tuple(runs))


def check_robot_dir(out: Path, force: bool) -> None:
    """Refuse a non-empty folder that is not a previous robot result, unless ``force``."""
    if out.exists() and not out.is_dir():
        raise OutputExists(f"output {str(out)!r} exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()) or force:
        return
    try:
        ours = json.loads((out / "robot.json").read_text()).get("tool") == ROBOT_MARKER
    except (OSError, ValueError, AttributeError):
        ours = False
    if not ours:
        raise OutputExists(
            f"output folder {str(out)!r} is not empty and not a previous "
            f"'sea-design design --config' result (use --force)"
        )


def robot_command(config: RobotConfig, out_dir: str | Path) -> str:
    """The command that recomputes the whole robot."""
    return f"sea-design design --config {config.path} -o {out_dir}"


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_robot(r: RobotRun, out_dir: str | Path) -> list[Path]:
    """Write the joint folders, ``c/``, ``index.html`` and ``robot.json``; return the paths."""
    from ..pipeline import write_design
    from ..report import reproduce_command
    from .index import write_index
    from .library import render_library

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    cmd = robot_command(r.config, out_dir)
    for jr in r.joints:
        jdir = out / jr.spec.name
        alone = reproduce_command(jr.run.result, output=str(jdir))
        command = (
            f"{cmd}\n\n# this joint alone (its C prefix {jr.spec.prefix!r} is set by the robot "
            f"file; alone it exports as sea_controller):\n{alone}"
        )
        written += write_design(jr.run, jdir, report={"command": command, "joint": jr.spec.name})
    lib = render_library(
        r.config.name,
        [
            {
                "name": jr.spec.name,
                "prefix": jr.spec.prefix,
                "c_files": jr.run.c_files,
                "actuator": jr.spec.actuator.to_dict(),
            }
            for jr in r.joints
        ],
        config=r.config.path.name,
    )
    cdir = out / "c"
    cdir.mkdir(exist_ok=True)
    for name, text in lib.items():
        written.append(write_text(cdir / name, text))
    index = write_index(r, out, written, command=cmd)
    written.append(index)
    meta = {
        "tool": ROBOT_MARKER,
        "robot": r.config.name,
        "config": {
            "path": str(r.config.path),
            "sha256": hashlib.sha256(r.config.text.encode()).hexdigest(),
        },
        "joints": {
            jr.spec.name: {
                "prefix": jr.spec.prefix,
                "folder": jr.spec.name,
                "actuator": jr.spec.actuator.to_dict(),
                "actuator_source": jr.spec.actuator_source,
                "options": jr.spec.options,
            }
            for jr in r.joints
        },
        "files": {p.relative_to(out).as_posix(): _sha256(p) for p in written},
    }
    written.append(write_text(out / "robot.json", dumps(meta, indent=2) + "\n"))
    return written
