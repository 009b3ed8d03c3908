"""Shared pieces of the command-line interface: parser, actuator/design flags, output."""

from __future__ import annotations

import argparse
import contextvars
import math
import re
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, NoReturn

from .._limits import ANNOUNCE_AFTER_S, check_implemented, describe_seconds

# The parsers import only light modules: ``--help``, ``--version`` and argument
# errors answer without numpy or the design stack (tests/test_cli_startup.py).
from .._numbers import parse_float, parse_int
from .._validate import PHYSICAL_RANGES
from ..errors import SeaDesignError
from ._defaults import TABLE_I

if TYPE_CHECKING:
    from ..model.actuator import Actuator

__all__ = [
    "UsageError",
    "interrupt_on_sigterm",
    "Parser",
    "add_actuator_flags",
    "actuator_from_args",
    "actuator_line",
    "METHODS",
    "actuator_file_from_args",
    "add_design_flags",
    "tune_from_args",
    "gains_record",
    "gains_line",
    "add_dob_flags",
    "emit_json",
    "print_table",
    "number",
    "parse_float",
    "parse_int",
    "positive_number",
    "quantity",
    "count",
    "MAX_MAGNITUDE",
    "add_allow_large_flag",
    "guard_implemented",
    "verdict_exit_code",
    "json_session",
    "json_emitted",
]

#: Largest magnitude any number on the command line may have (flags with a
#: physical range, :func:`quantity`, are narrower): no input of this tool
#: needs more, and larger ones overflow intermediate results.
MAX_MAGNITUDE = 1e15


class UsageError(SeaDesignError):
    """Bad command-line input: reported as one line, exit code 2.

    ``field`` names the option (its ``dest``: ``wd``, ``tau_max``, ``output``) when known.
    """

    def __init__(self, message: str, field: str | None = None) -> None:
        super().__init__(message)
        self.field = field


def _field_of(message: str) -> str | None:
    """The option an argparse message is about (``argument -o/--output: ...`` -> ``output``)."""
    m = re.match(r"argument ([^:]+): ", message)
    if m:
        names = m.group(1).split("/")
    else:
        m = re.match(
            r"(?:the following arguments are required|unrecognized arguments|"
            r"one of the arguments) ?:? ?([^\s,]+)",
            message,
        )
        if not m:
            return None
        names = [m.group(1)]
    long = [n for n in names if n.startswith("--")]
    name = (long or names)[0].lstrip("-").replace("-", "_").lower()
    return name or None


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors become :class:`UsageError` (one line, exit 2).

    Negative numbers in exponent form (``--amplitude -1e3``) are values, not options.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(
            r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|nan|infinity)$", re.IGNORECASE
        )

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}", field=_field_of(message))


def _finite(text: str) -> float:
    try:
        x = parse_float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(x):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return x


def number(text: str) -> float:
    """A finite real number of magnitude at most :data:`MAX_MAGNITUDE`."""
    x = _finite(text)
    if abs(x) > MAX_MAGNITUDE:
        raise argparse.ArgumentTypeError(
            f"{text!r} is outside the accepted range |x| <= {MAX_MAGNITUDE:g}"
        )
    return x


def positive_number(text: str) -> float:
    x = number(text)
    if x <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return x


def quantity(kind: str) -> Callable[[str], float]:
    """An argparse type: a number inside ``PHYSICAL_RANGES[kind]`` (docs/input_ranges.md)."""
    r = PHYSICAL_RANGES[kind]

    def parse(text: str) -> float:
        x = _finite(text)
        if not r.contains(x):
            raise argparse.ArgumentTypeError(
                f"{text!r} is outside the physical range {r.text()} of a {r.what}"
            )
        return x

    parse.__name__ = kind  # argparse names the type in "invalid <name> value"
    return parse


def count(lo: int, hi: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``[lo, hi]``."""

    def parse(text: str) -> int:
        try:
            n = parse_int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not lo <= n <= hi:
            raise argparse.ArgumentTypeError(f"{text!r} is outside the range [{lo}, {hi}]")
        return n

    parse.__name__ = "integer"
    return parse


def add_allow_large_flag(p: argparse.ArgumentParser) -> None:
    """``--allow-large``: lift the size guards of :mod:`sea_design._limits` (main() applies it)."""
    p.add_argument(
        "--allow-large",
        action="store_true",
        help="run even if the estimated memory or time exceeds the limit (4 GiB, 1 h)",
    )


def guard_implemented(
    command: str, a: argparse.Namespace, act: Actuator, *, certificate: str | None = None
) -> None:
    """The size guard of ``--method implemented`` / ``--model implemented`` at ``--rate``.

    Before any work: the tuning (``--method implemented``) and the certificate
    (``certificate``: ``"check"``, ``"margins"`` or ``"alpha_max"``, when
    ``--model implemented``) are estimated together from ``--rate`` and the
    actuator's delays (:func:`sea_design._limits.check_implemented`) and refused
    past the limit (``--allow-large``); a run estimated over
    :data:`~sea_design._limits.ANNOUNCE_AFTER_S` says so on stderr first.
    """
    rate = getattr(a, "rate", None)
    parts = (("tuning",) if getattr(a, "method", None) == "implemented" else ()) + (
        (certificate,) if certificate and getattr(a, "model", None) == "implemented" else ()
    )
    if rate is None or not parts:
        return
    seconds = check_implemented("rate", rate, rate_hz=rate, delay_s=act.ti + act.to, what=parts)
    if seconds > ANNOUNCE_AFTER_S:
        print(
            f"sea-design {command}: the implemented loop at {rate:g} Hz "
            f"({' + '.join(parts)}): estimated ~{describe_seconds(seconds)}; working",
            file=sys.stderr,
            flush=True,
        )


def verdict_exit_code(*, passive: bool, certified: bool) -> int:
    """The exit code of a passivity verdict: 0 proven passive, 1 otherwise.

    1 covers both "proven not passive" and "not proven either way"; bad
    input (2) never reaches a verdict. Every command that reports a verdict
    (``check``, ``check --model ...``) returns this.
    """
    return 0 if (passive and certified) else 1


def add_actuator_flags(p: argparse.ArgumentParser, *, delays_default: bool = True) -> None:
    """--actuator FILE --jm --bm --k --ti --to --tau-max --no-delays.

    Every command has the same actuator defaults: ``--actuator FILE`` if given,
    else the Symbitron SEA of Table I with T_i = 1 ms, T_o = 2 ms
    (:meth:`~sea_design.Actuator.symbitron`); a flag given explicitly overrides
    the file's value; ``--no-delays`` sets T_i = T_o = 0 unless --ti/--to are
    given (see :func:`actuator_from_args`). ``delays_default`` is accepted for
    compatibility and ignored.
    """
    del delays_default
    t = TABLE_I  # Actuator.symbitron(), without importing the model
    g = p.add_argument_group(
        "actuator (defaults: --actuator FILE, else Table I with its measured delays)"
    )
    g.add_argument(
        "--actuator",
        metavar="FILE",
        default=None,
        help="actuator TOML (name, jm, bm, k, ti/to or delay, tau_max, [uncertainty]), "
        "e.g. written by 'sea-design identify -o'",
    )
    g.add_argument(
        "--jm",
        type=quantity("inertia"),
        default=None,
        help=f"reflected motor inertia, kg*m^2 ({t['jm']})",
    )
    g.add_argument(
        "--bm",
        type=quantity("motor_damping"),
        default=None,
        help=f"reflected motor damping, N*m*s/rad ({t['bm']})",
    )
    g.add_argument(
        "--k",
        type=quantity("stiffness"),
        default=None,
        help=f"spring stiffness, N*m/rad ({t['k']})",
    )
    g.add_argument(
        "--ti",
        type=quantity("delay"),
        default=None,
        help=f"delay controller->motor, s (default {t['ti']:g}, Table I)",
    )
    g.add_argument(
        "--to",
        type=quantity("delay"),
        default=None,
        help=f"delay sensor->controller, s (default {t['to']:g}, Table I)",
    )
    g.add_argument(
        "--no-delays",
        action="store_true",
        help="T_i = T_o = 0 unless --ti/--to are given (the delay-free model of the paper)",
    )
    g.add_argument(
        "--tau-max",
        type=quantity("torque_limit"),
        default=None,
        help=f"motor torque limit, N*m (default {t['tau_max']})",
    )


def actuator_file_from_args(a: argparse.Namespace):
    """The :class:`~sea_design.model.actuator_file.ActuatorFile` of ``--actuator`` (or None)."""
    if getattr(a, "actuator", None) is None:
        return None
    return _model().actuator_file.read_actuator_file(a.actuator)


def _model():
    """:mod:`sea_design.model`, imported on first use (the model needs scipy; --help not)."""
    from .. import model

    return model


def actuator_from_args(a: argparse.Namespace) -> Actuator:
    """Build (and so validate) the actuator: explicit flags over ``--actuator FILE`` over Table I.

    Table I comes with its measured delays; ``--no-delays`` zeroes the delays
    that are not given explicitly (also a file's). InvalidParameter /
    InvalidData propagate as exit 2.
    """
    model = _model()
    f = actuator_file_from_args(a)
    base = f.actuator if f else model.Actuator.symbitron()
    kw = {n: getattr(a, n) for n in ("jm", "bm", "k", "ti", "to", "tau_max")}
    if getattr(a, "no_delays", False):
        kw = {n: (0.0 if n in ("ti", "to") and v is None else v) for n, v in kw.items()}
    kw = {n: (getattr(base, n) if v is None else v) for n, v in kw.items()}
    return model.Actuator(**kw, name=base.name if f else "")


def actuator_line(act: Actuator) -> str:
    """One line naming the actuator used, delays included (printed by every command)."""
    lim = "none" if act.tau_max is None else f"{act.tau_max:g} N·m"
    name = f"{act.name}: " if getattr(act, "name", "") else ""
    return (
        f"actuator: {name}jm={act.jm:g} kg·m², bm={act.bm:g} N·m·s/rad, k={act.k:g} N·m/rad, "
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
        type=quantity("frequency"),
        required=wd_required,
        default=wd_default,
        help="demanded bandwidth, Hz",
    )
    p.add_argument(
        "--zd",
        type=quantity("damping_ratio"),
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


def tune_from_args(
    a: argparse.Namespace,
    act: Actuator,
    command: str,
    *,
    alpha: float | str = "max",
    d_filter_hz: float | str | None = None,
    **limits: Any,
):
    """The PD gains ``--method`` names: the one tuning path of ``gains``, ``check``, ``alpha-max``.

    ``corrected``/``naive``: :func:`~sea_design.tuning.tune_pd` on the delay-free model
    (``--solver``); ``implemented``: ``tune_pd(act, ..., method="implemented",
    rate_hz=--rate, alpha=alpha, q=DobFilter(--wq, --zq), d_filter_hz, peak_db=--peak-db)``
    -- the call :func:`~sea_design.export.design_export` (``sea-design design``) makes, so
    the gains certified are the gains flashed. ``alpha`` is the DOB gain the gains
    are tuned for (``"max"``: the certified fixed point, what ``design`` deploys).

    Raises
    ------
    UsageError
        ``--method implemented`` without ``--rate``; ``--peak-db`` without it.
    InfeasibleDesign
        The demand (main() reports it, exit 2).
    """
    # lazy: keeps --help free of the design stack
    from .. import model, tuning

    if a.method != "implemented":
        if getattr(a, "peak_db", None) is not None:
            raise UsageError(
                f"sea-design {command}: --peak-db needs --method implemented", field="peak_db"
            )
        return tuning.pd.tune_pd(act, a.wd, a.zd, method=a.method, solver=a.solver)
    if getattr(a, "rate", None) is None:
        raise UsageError(
            f"sea-design {command}: --method implemented needs --rate (the rate the gains "
            "are tuned at)",
            field="rate",
        )
    return tuning.pd.tune_pd(
        act,
        a.wd,
        a.zd,
        method="implemented",
        rate_hz=a.rate,
        alpha=alpha,
        q=model.gains.DobFilter(a.wq, a.zq),
        d_filter_hz=d_filter_hz,
        peak_db=getattr(a, "peak_db", None),
        **limits,
    )


def gains_record(d: Any) -> dict[str, Any]:
    """The ``"gains"`` JSON object: which gains a result used (method, K_P, K_D, rate, ...)."""
    out: dict[str, Any] = {"method": d.method, "kp": float(d.kp), "kd": float(d.kd)}
    if d.method == "implemented":
        out.update(
            rate_hz=d.rate_hz,
            ti=d.ti,
            to=d.to,
            d_filter_hz=d.d_filter_hz,
            alpha=d.alpha,
            alpha_source=d.alpha_source,
            q_cutoff_hz=d.q_cutoff_hz,
            q_damping=d.q_damping,
            peak_db=d.peak_db,
        )
    else:
        eq = "13" if d.method == "corrected" else "9"
        out.update(solver=d.solver, model=f"delay-free (eq. {eq})")
    return out


def gains_line(d: Any) -> str:
    """One line naming the gains a result used: method, K_P, K_D and the rate tuned at."""
    head = f"gains: {d.method}, K_P={d.kp:.6g}, K_D={d.kd:.6g} s"
    if d.method != "implemented":
        eq = "13" if d.method == "corrected" else "9"
        return f"{head} (tuned on the delay-free model, eq. {eq}; not at any rate)"
    return (
        f"{head} (tuned on the loop that runs at {d.rate_hz:g} Hz, T_i={d.ti * 1e3:g} ms, "
        f"T_o={d.to * 1e3:g} ms, D filter {d.d_filter_hz:.4g} Hz, for alpha={d.alpha:.6g})"
    )


def add_dob_flags(p: argparse.ArgumentParser, *, wq_required: bool = True) -> None:
    """--wq HZ --zq Z (Q filter of eq. 15)."""
    p.add_argument(
        "--wq",
        type=quantity("frequency"),
        required=wq_required,
        default=None if wq_required else 10.0,
        help="DOB filter cutoff, Hz",
    )
    p.add_argument(
        "--zq",
        type=quantity("damping_ratio"),
        default=1.0 / math.sqrt(2.0),
        help="DOB filter damping ratio (default Butterworth 0.7071)",
    )


_EMITTED: contextvars.ContextVar[list[int] | None] = contextvars.ContextVar(
    "sea_design_cli_json_emitted", default=None
)


@contextmanager
def json_session() -> Iterator[None]:
    """Count the JSON objects emitted inside (main() runs each command in one)."""
    token = _EMITTED.set([])
    try:
        yield
    finally:
        _EMITTED.reset(token)


def json_emitted() -> int:
    """How many objects :func:`emit_json` wrote in the current :func:`json_session`."""
    log = _EMITTED.get()
    return 0 if log is None else len(log)


def emit_json(obj: dict[str, Any]) -> None:
    """One JSON object on one line of stdout (the one encoder :mod:`sea_design._json`)."""
    from .._json import dumps  # lazy: the encoder needs numpy, --help does not

    sys.stdout.write(dumps(obj) + "\n")
    log = _EMITTED.get()
    if log is not None:
        log.append(1)


def print_table(rows: list[tuple[str, str, str]], title: str = "") -> None:
    """A readable name/value/unit table on stdout."""
    if title:
        print(title)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    for name, value, unit in rows:
        print(f"  {name:<{w0}}  {value:>{w1}}  {unit}".rstrip())


def interrupt_on_sigterm(signum: int, frame: object) -> None:
    """A SIGTERM handler: stop a long run as Ctrl-C does (its finished chunks are on disk)."""
    raise KeyboardInterrupt
