"""``sea-design design --config robot.toml``: every joint of a robot (parse, call, print).

The robot itself is :mod:`sea_design.robot`. Every bad entry of the file is
printed on its own line (``sea-design: error: robot.toml: joint 'knee': key
'wd_hz': ...``) with exit code 2, and nothing is written.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .._limits import (
    ANNOUNCE_AFTER_S,
    DESIGN_BYTES_PER_JOINT,
    DESIGN_SECONDS_PER_JOINT,
    ROBUST_SECONDS_PER_JOINT,
    check_budget,
    describe_seconds,
    implemented_seconds,
)
from . import _parser
from ._common import UsageError

__all__ = ["run_robot", "ROBOT_IGNORED_FLAGS"]

#: Flags of ``design`` that the robot file sets instead (refused with --config).
ROBOT_IGNORED_FLAGS = (
    "jm", "bm", "k", "ti", "to", "tau_max", "wd", "zd", "method", "solver", "wq", "zq",
    "alpha", "rate", "d_filter_hz", "step_amplitude", "step_filter_hz", "periods",
    "allow_nonpassive", "peak_db", "passivity_layer",
)  # fmt: skip


def _defaults() -> argparse.Namespace:
    return _parser().parse_args(["design"])


def _progress():
    t0 = time.perf_counter()

    def say(joint: str, i: int, n: int, what: str) -> None:
        print(
            f"[{joint} {i}/{n} {time.perf_counter() - t0:5.1f} s] {what}",
            file=sys.stderr,
            flush=True,
        )

    return say


def _guard_joints(a: argparse.Namespace, config) -> None:
    """Refuse a robot estimated past the limits (``--allow-large``); announce a long one.

    Every joint costs :data:`~sea_design._limits.DESIGN_SECONDS_PER_JOINT`, plus the
    implemented loop's tuning and certificate at its rate (which grow with
    (T_i + T_o) x rate_hz, :func:`~sea_design._limits.implemented_seconds`).
    """
    n = len(config.joints)
    seconds = 0.0
    for j in config.joints:
        seconds += DESIGN_SECONDS_PER_JOINT
        if j.option("method") == "implemented":
            rate, delay = float(j.option("rate_hz")), j.actuator.ti + j.actuator.to
            seconds += implemented_seconds(rate, delay, "tuning")
            seconds += implemented_seconds(rate, delay, "margins")
        if j.robust is not None:
            seconds += ROBUST_SECONDS_PER_JOINT
    check_budget(
        "config",
        str(a.config),
        what=f"designs of {n} joint{'s' if n != 1 else ''}",
        memory_bytes=n * DESIGN_BYTES_PER_JOINT,
        seconds=seconds,
    )
    if seconds > ANNOUNCE_AFTER_S and not a.quiet:
        print(
            f"[{config.name}: {n} joints, estimated ~{describe_seconds(seconds)}]",
            file=sys.stderr,
            flush=True,
        )


def run_robot(a: argparse.Namespace) -> int:
    # lazy: keeps --help free of the design stack
    from .. import report, robot

    base = _defaults()
    given = [f for f in ROBOT_IGNORED_FLAGS if getattr(a, f) != getattr(base, f)]
    if given:
        flag = "--" + given[0].replace("_", "-")
        raise UsageError(
            f"sea-design design: {flag} cannot be combined with --config (set it in the robot file)"
        )
    out = Path(a.output)
    robot.build.check_robot_dir(out, a.force)
    try:
        config = robot.load_robot(a.config)
        _guard_joints(a, config)  # the run's estimate, before any work
        # every output of the run, before any work
        robot.build.check_robot_targets(config, out, a.force)
        robot_run = robot.build_robot(config, None if a.quiet else _progress())
    except robot.RobotConfigError as exc:
        for line in exc.problems:
            print(f"sea-design: error: {line}", file=sys.stderr)
        return 2
    robot.write_robot(robot_run, out)

    rows = []
    for jr in robot_run.joints:
        h = report.content.headline(jr.run.result)
        rh = report.content.robust_headline(jr.run.result)
        over_box = (
            ""
            if rh is None
            else f"; over its box: robust certificate failed ({rh.error})"
            if not rh.ok
            else f"; over its box: robust b* {rh.b_star}, delay margin {rh.delay_margin}, "
            f"{rh.contact_family} {rh.contact}"
        )
        rows.append(
            (
                jr.spec.name,
                f"{h.method}: K_P {h.kp}, K_D {h.kd} s, alpha {h.alpha}; bench {h.bandwidth}, "
                f"peak {h.peak}; deployed loop {h.verdict}, b* {h.b_star}, delay margin "
                f"{h.delay_margin}, {h.contact_family} {h.contact}{over_box}",
                f"{jr.spec.name}/report.html",
            )
        )
    if a.quiet:
        return 0
    # one line a joint, left-aligned (the summary is prose, not a column of numbers)
    print(f"sea-design design --config {a.config} -> {out}/")
    width = max(len(name) for name, _, _ in rows)
    for name, summary, page in rows:
        print(f"  {name:<{width}}  {summary}  -> {page}")
    print(f"  C library: {out}/c (make: lib{config.name}.a); comparison: {out}/index.html")
    return 0
