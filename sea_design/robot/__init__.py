"""A whole robot at once: ``sea-design design --config robot.toml``.

:func:`load_robot` reads and validates the robot file (one ``[joint.NAME]``
table per joint; every bad entry reported with the joint and the key),
:func:`build_robot` designs every joint and :func:`write_robot` writes one
folder per joint, one C library with per-joint prefixes and one Makefile, and
``index.html`` comparing the joints. See ``examples/robot.toml``.
"""

from __future__ import annotations

from .build import (
    ROBOT_MARKER,
    JointRun,
    RobotRun,
    build_robot,
    check_robot_dir,
    robot_command,
    write_robot,
)
from .config import JOINT_KEYS, JointSpec, RobotConfig, RobotConfigError, load_robot
from .index import INDEX_NAME, comparison_rows, render_index, write_index
from .library import render_library

__all__ = [
    "load_robot",
    "build_robot",
    "write_robot",
    "check_robot_dir",
    "robot_command",
    "RobotConfig",
    "RobotConfigError",
    "JointSpec",
    "JointRun",
    "RobotRun",
    "JOINT_KEYS",
    "ROBOT_MARKER",
    "INDEX_NAME",
    "comparison_rows",
    "render_index",
    "write_index",
    "render_library",
]
