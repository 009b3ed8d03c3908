"""Shared pieces of the command-line interface: parser, actuator/design flags, output."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, NoReturn

from ..model.actuator import Actuator

__all__ = [
    "UsageError",
    "Parser",
    "add_actuator_flags",
    "actuator_from_args",
    "actuator_file_from_args",
    "add_design_flags",
    "add_dob_flags",
    "emit_json",
    "print_table",
    "number",
    "positive_number",
]


class UsageError(Exception):
    """Bad command-line input: reported as one line, exit code 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors become :class:`UsageError` (one line, exit 2)."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def number(text: str) -> float:
    """A finite real number."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return x


def positive_number(text: str) -> float:
    x = number(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return x


def add_actuator_flags(p: argparse.ArgumentParser, *, delays_default: bool = False) -> None:
    """--actuator FILE --jm --bm --k --ti --to --tau-max; defaults: the file, else Table I.

    A flag given explicitly overrides the file's value (see :func:`actuator_from_args`).
    """
    t = Actuator.symbitron()
    g = p.add_argument_group("actuator (defaults: --actuator FILE, else Table I)")
    g.add_argument(
        "--actuator",
        metavar="FILE",
        default=None,
        help="actuator TOML (name, jm, bm, k, ti/to or delay, tau_max, [uncertainty]), "
        "e.g. written by 'sea-design identify -o'",
    )
    g.add_argument(
        "--jm", type=number, default=None, help=f"reflected motor inertia, kg*m^2 ({t.jm})"
    )
    g.add_argument(
        "--bm", type=number, default=None, help=f"reflected motor damping, N*m*s/rad ({t.bm})"
    )
    g.add_argument("--k", type=number, default=None, help=f"spring stiffness, N*m/rad ({t.k})")
    g.add_argument(
        "--ti",
        type=number,
        default=None,
        help=f"delay controller->motor, s (default {t.ti if delays_default else 0.0})",
    )
    g.add_argument(
        "--to",
        type=number,
        default=None,
        help=f"delay sensor->controller, s (default {t.to if delays_default else 0.0})",
    )
    g.add_argument(
        "--tau-max",
        type=number,
        default=None,
        help=f"motor torque limit, N*m (default {t.tau_max})",
    )
    p.set_defaults(actuator_delays_default=delays_default)


def actuator_file_from_args(a: argparse.Namespace):
    """The :class:`~sea_design.model.actuator_file.ActuatorFile` of ``--actuator`` (or None)."""
    if getattr(a, "actuator", None) is None:
        return None
    from ..model.actuator_file import read_actuator_file

    return read_actuator_file(a.actuator)


def actuator_from_args(a: argparse.Namespace) -> Actuator:
    """Build (and so validate) the actuator: explicit flags over ``--actuator FILE`` over Table I.

    InvalidParameter / InvalidData propagate as exit 2.
    """
    f = actuator_file_from_args(a)
    base = (
        f.actuator if f else Actuator.symbitron(delays=getattr(a, "actuator_delays_default", False))
    )
    kw = {n: getattr(a, n) for n in ("jm", "bm", "k", "ti", "to", "tau_max")}
    kw = {n: (getattr(base, n) if v is None else v) for n, v in kw.items()}
    return Actuator(**kw, name=base.name if f else "")


def add_design_flags(
    p: argparse.ArgumentParser,
    *,
    wd_required: bool = True,
    wd_default: float | None = None,
    zd_default: float | None = None,
) -> None:
    """--wd HZ --zd Z --method --solver."""
    p.add_argument(
        "--wd",
        type=positive_number,
        required=wd_required,
        default=wd_default,
        help="demanded bandwidth, Hz",
    )
    p.add_argument(
        "--zd",
        type=positive_number,
        required=wd_required,
        default=zd_default,
        help="demanded damping ratio",
    )
    p.add_argument(
        "--method",
        choices=("corrected", "naive"),
        default="corrected",
        help="bandwidth equation: corrected (13) or naive (9)",
    )
    p.add_argument(
        "--solver",
        choices=("root", "casadi"),
        default="root",
        help="bracketed root or CasADi/IPOPT NLP",
    )


def add_dob_flags(p: argparse.ArgumentParser, *, wq_required: bool = True) -> None:
    """--wq HZ --zq Z (Q filter of eq. 15)."""
    p.add_argument(
        "--wq",
        type=positive_number,
        required=wq_required,
        default=None if wq_required else 10.0,
        help="DOB filter cutoff, Hz",
    )
    p.add_argument(
        "--zq",
        type=positive_number,
        default=1.0 / math.sqrt(2.0),
        help="DOB filter damping ratio (default Butterworth 0.7071)",
    )


def _clean(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def emit_json(obj: dict[str, Any]) -> None:
    """One JSON object on stdout (non-finite floats as null)."""
    sys.stdout.write(json.dumps(_clean(obj), sort_keys=False) + "\n")


def print_table(rows: list[tuple[str, str, str]], title: str = "") -> None:
    """A readable name/value/unit table on stdout."""
    if title:
        print(title)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    for name, value, unit in rows:
        print(f"  {name:<{w0}}  {value:>{w1}}  {unit}".rstrip())
