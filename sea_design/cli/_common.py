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
    "actuator_line",
    "METHODS",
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


def add_actuator_flags(p: argparse.ArgumentParser, *, delays_default: bool = True) -> None:
    """--jm --bm --k --ti --to --tau-max --no-delays; defaults: Table I with its measured delays.

    Every command has the same actuator defaults: the Symbitron SEA of Table I
    with T_i = 1 ms, T_o = 2 ms (:meth:`~sea_design.Actuator.symbitron`);
    ``--no-delays`` sets T_i = T_o = 0 (the earlier default of ``gains``,
    ``alpha-max`` and ``check``). ``delays_default`` is accepted for
    compatibility and ignored.
    """
    del delays_default
    t = Actuator.symbitron()
    g = p.add_argument_group("actuator (defaults: Table I with its measured delays)")
    g.add_argument(
        "--jm", type=number, default=t.jm, help=f"reflected motor inertia, kg*m^2 ({t.jm})"
    )
    g.add_argument(
        "--bm", type=number, default=t.bm, help=f"reflected motor damping, N*m*s/rad ({t.bm})"
    )
    g.add_argument("--k", type=number, default=t.k, help=f"spring stiffness, N*m/rad ({t.k})")
    g.add_argument(
        "--ti",
        type=number,
        default=None,
        help=f"delay controller->motor, s (default {t.ti:g}, Table I)",
    )
    g.add_argument(
        "--to",
        type=number,
        default=None,
        help=f"delay sensor->controller, s (default {t.to:g}, Table I)",
    )
    g.add_argument(
        "--no-delays",
        action="store_true",
        help="T_i = T_o = 0 unless --ti/--to are given (the delay-free model of the paper)",
    )
    g.add_argument(
        "--tau-max",
        type=number,
        default=t.tau_max,
        help="motor torque limit, N*m (default %(default)s)",
    )


def actuator_from_args(a: argparse.Namespace) -> Actuator:
    """Build (and so validate) the actuator; InvalidParameter propagates as exit 2."""
    t = Actuator.symbitron(delays=not getattr(a, "no_delays", False))
    ti = t.ti if a.ti is None else a.ti
    to = t.to if a.to is None else a.to
    return Actuator(jm=a.jm, bm=a.bm, k=a.k, ti=ti, to=to, tau_max=a.tau_max)


def actuator_line(act: Actuator) -> str:
    """One line naming the actuator used, delays included (printed by every command)."""
    lim = "none" if act.tau_max is None else f"{act.tau_max:g} N*m"
    return (
        f"actuator: jm={act.jm:g} kg*m^2, bm={act.bm:g} N*m*s/rad, k={act.k:g} N*m/rad, "
        f"T_i={act.ti * 1e3:g} ms, T_o={act.to * 1e3:g} ms, tau_max={lim}"
    )


#: --method choices: the paper's two equations and the tuning on the implemented loop.
METHODS = ("corrected", "naive", "implemented")


def add_design_flags(
    p: argparse.ArgumentParser,
    *,
    wd_required: bool = True,
    wd_default: float | None = None,
    zd_default: float | None = None,
    method_default: str = "corrected",
) -> None:
    """--wd HZ --zd Z --method --solver --peak-db."""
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
        choices=METHODS,
        default=method_default,
        help="tuning: corrected (eq. 13) or naive (eq. 9) on the delay-free model, or "
        "implemented: on the loop that runs (ZOH at --rate, the actuator's delays, the "
        f"exported controller; CasADi/IPOPT) (default {method_default})",
    )
    p.add_argument(
        "--solver",
        choices=("root", "casadi"),
        default="root",
        help="bracketed root or CasADi/IPOPT NLP (corrected/naive)",
    )
    p.add_argument(
        "--peak-db",
        type=number,
        default=None,
        help="implemented: resonant peak to reach, dB (default: the peak of the paper's "
        "delay-free design at --wd/--zd)",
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
