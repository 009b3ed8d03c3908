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
import shlex
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._inputs import read_input_text
from .._json import dumps
from .._outputs import check_file, check_folder, check_folder_inputs, protect_inputs, write_text
from ..errors import InfeasibleDesign, InvalidParameter, SeaDesignError
from ..export.bundle import NonPassiveAlpha, RateTooLow, design_export
from ..export.files import OutputExists
from ..export.render import export_file_names
from ..model.gains import DobFilter
from ..pipeline import build_design, check_design_targets, write_design
from ..report import reproduce_command
from .config import JointSpec, RobotConfig, RobotConfigError
from .index import INDEX_NAME, write_index
from .library import render_library

__all__ = [
    "ROBOT_MARKER",
    "JointRun",
    "RobotRun",
    "build_robot",
    "check_robot_dir",
    "check_robot_targets",
    "library_file_names",
    "write_robot",
    "robot_command",
]

#: ``robot.json`` "tool" entry that marks a folder as ours (safe to overwrite).
ROBOT_MARKER = "sea-design design --config"
#: The robot's own record of the run, next to ``index.html``.
ROBOT_FILE = "robot.json"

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
        try:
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
                robust=j.robust,
                **_design_kwargs(j),
            )
        except SeaDesignError as exc:  # e.g. no gains meet the band on every plant of the box
            msg = " ".join(str(exc).split())
            raise RobotConfigError([f"{file}: joint '{j.name}': {msg}"]) from None
        runs.append(JointRun(j, run))
    return RobotRun(config, tuple(runs))


def check_robot_dir(out: Path, force: bool) -> None:
    """Refuse a non-empty folder that is not a previous robot result, unless ``force``."""
    if out.exists() and not out.is_dir():
        raise OutputExists(f"output {str(out)!r} exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()) or force:
        return
    try:
        ours = json.loads(read_input_text(out / "robot.json", field="output")).get("tool")
        ours = ours == ROBOT_MARKER
    except (OSError, ValueError, AttributeError, RecursionError):
        ours = False
    if not ours:
        raise OutputExists(
            f"output folder {str(out)!r} is not empty and not a previous "
            f"'sea-design design --config' result (use --force)"
        )


def library_file_names(config: RobotConfig) -> tuple[str, ...]:
    """The files of the robot's C library in ``OUT/c`` (:func:`~.library.render_library`)."""
    names: list[str] = []
    for j in config.joints:
        p = j.prefix
        names += [f"{p}.h", f"{p}.c", f"{p}_design.h", f"{p}_design.c"]
    n = config.name
    return (*names, f"{n}.h", f"{n}_example.c", "Makefile", "design.json")


def check_robot_targets(config: RobotConfig, out_dir: str | Path, force: bool) -> None:
    """Every output of the whole robot run, checked before any computation.

    The folder (ours or empty, unless ``force``), ``index.html`` and
    ``robot.json``, the library folder ``c/`` and its files, and every joint's
    folder and files (:func:`~sea_design.pipeline.check_design_targets`): each
    absent or a regular, writable file (a folder where a folder goes), no
    joint folder or ``c/`` a symbolic link, no output an input of the run (the
    robot file and the actuator files it names are registered as inputs).
    """
    out = Path(out_dir)
    inputs: dict[str, str | Path | None] = {"config": config.path}
    for j in config.joints:
        if j.actuator_source not in ("", "inline"):
            inputs[f"joint {j.name} actuator"] = config.path.parent / j.actuator_source
    protect_inputs(inputs)
    check_robot_dir(out, force)
    check_folder(out, field="output")
    lib = library_file_names(config)
    check_folder_inputs(out, (INDEX_NAME, ROBOT_FILE, *(f"c/{n}" for n in lib)), field="output")
    if not out.is_dir():
        return  # a new folder: nothing in the way
    for name in (INDEX_NAME, ROBOT_FILE):
        check_file(out / name, field="output")
    check_folder(out / "c", field="output", allow_link=False)
    if (out / "c").is_dir():
        for name in lib:
            check_file(out / "c" / name, field="output")
    for j in config.joints:
        check_design_targets(out / j.name, export_file_names(j.prefix), allow_link=False)


def robot_command(config: RobotConfig, out_dir: str | Path) -> str:
    """The command that recomputes the whole robot."""
    return shlex.join(["sea-design", "design", "--config", str(config.path), "-o", str(out_dir)])


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def write_robot(r: RobotRun, out_dir: str | Path) -> list[Path]:
    """Write the joint folders, ``c/``, ``index.html`` and ``robot.json``; return the paths."""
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
        written += write_design(
            jr.run, jdir, report={"command": command, "joint": jr.spec.name}, allow_link=False
        )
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
    check_folder(cdir, field="output", allow_link=False)
    cdir.mkdir(exist_ok=True)
    for name, text in lib.items():
        written.append(write_text(cdir / name, text))
    manifest = json.loads(lib["design.json"]).get("files")
    index = write_index(r, out, written, command=cmd, manifest=manifest)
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
                "robust": None if jr.spec.robust is None else jr.spec.robust.to_dict(),
            }
            for jr in r.joints
        },
        "files": {p.relative_to(out).as_posix(): _sha256(p) for p in written},
    }
    written.append(write_text(out / ROBOT_FILE, dumps(meta, indent=2) + "\n"))
    return written
