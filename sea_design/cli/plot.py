"""``sea-design plot KIND ... -o FILE``: the paper's figures from the model and the virtual bench.

Kinds: ``gains`` (Fig. 3), ``bode`` (Fig. 4), ``impedance`` (Fig. 5),
``alpha-map`` (Fig. 6), ``step`` (Fig. 10), ``identification`` (Fig. 9 with
``--kind torque``, Fig. 8 with ``--kind impedance``) and ``coupling`` (the
impact demonstration). PNG or SVG by the extension of ``-o``.
"""

from __future__ import annotations

import argparse
import math
import sys

from .._outputs import check_file
from ._common import (
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    count,
    number,
    positive_number,
    quantity,
)

_FREQ = quantity("frequency")
_ZETA = quantity("damping_ratio")

__all__ = ["register", "run", "KINDS"]

KINDS = ("gains", "bode", "impedance", "alpha-map", "step", "identification", "coupling")


def _alpha(text: str) -> float | str:
    """A DOB gain in [0, 1], or ``max`` (certified α_max) / ``auto`` (min(0.7, α_max))."""
    if text in ("max", "auto"):
        return text
    x = number(text)
    if not 0.0 <= x <= 1.0:
        raise argparse.ArgumentTypeError(f"{text!r}: alpha must lie in [0, 1]")
    return x


def _common(p: argparse.ArgumentParser, *, delays: bool) -> None:
    # the actuator defaults are those of every command (Table I with its delays);
    # ``delays`` only says whether the figure uses them
    add_actuator_flags(p)
    p.add_argument("--wq", type=_FREQ, default=10.0, help="DOB filter cutoff, Hz (10)")
    p.add_argument(
        "--zq",
        type=_ZETA,
        default=1.0 / math.sqrt(2.0),
        help="DOB filter damping (Butterworth 0.7071)",
    )
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="PNG or SVG file")
    add_allow_large_flag(p)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plot",
        help="write one of the paper's figures (model or virtual bench)",
        description="Figures of the paper as PNG/SVG: gains (Fig. 3), bode "
        "(Fig. 4), impedance (Fig. 5), alpha-map (Fig. 6), step "
        "(Fig. 10), identification (Figs. 8/9), coupling. "
        "Frequencies in Hz.",
    )
    kinds = p.add_subparsers(dest="kind", metavar="KIND", parser_class=type(p))
    kinds.required = True
    g = kinds.add_parser("gains", help="Fig. 3: K_P, K_D over zeta_d, naive vs corrected")
    _common(g, delays=False)
    g.add_argument("--wd", type=_FREQ, nargs="+", default=[20.0, 30.0, 40.0, 50.0])
    b = kinds.add_parser("bode", help="Fig. 4: Bode of H_c, naive vs corrected")
    _common(b, delays=False)
    b.add_argument("--wd", type=_FREQ, default=30.0)
    b.add_argument("--zd", type=_ZETA, nargs="+", default=[0.7, 0.9, 1.1, 1.3, 1.5])
    b.add_argument("--delays", action="store_true", help="overlay the model with --ti/--to")
    z = kinds.add_parser("impedance", help="Fig. 5: Z_DOB for alpha in {0, alpha_max, 1}")
    _common(z, delays=False)
    z.add_argument("--wd", type=_FREQ, default=30.0)
    z.add_argument("--zd", type=_ZETA, default=1.0)
    z.add_argument(
        "--alpha",
        type=_alpha,
        nargs="+",
        default=None,
        help="DOB gains (numbers or 'max'; default 0 max 1)",
    )
    z.add_argument("--delays", action="store_true", help="overlay the model with --ti/--to")
    m = kinds.add_parser("alpha-map", help="Fig. 6: certified alpha_max over jm/bm, wd, zd")
    _common(m, delays=False)
    m.add_argument("--wd", type=_FREQ, nargs="+", default=[20.0, 30.0, 40.0, 50.0])
    m.add_argument("--zd", type=_ZETA, nargs="+", default=[0.7, 1.0, 1.3])
    m.add_argument(
        "--jm-bm",
        type=quantity("time_constant"),
        nargs=2,
        default=[0.02, 2.0],
        metavar=("LO", "HI"),
        help="range of jm/bm, s (0.02 2)",
    )
    m.add_argument("--points", type=count(2, 10**6), default=25, help="grid points over jm/bm (25)")
    s = kinds.add_parser("step", help="Fig. 10: simulated 70 N*m step, locked output")
    _common(s, delays=True)
    s.add_argument("--wd", type=_FREQ, nargs="+", default=[30.0, 40.0])
    s.add_argument("--zd", type=_ZETA, nargs="+", default=[0.7, 1.1])
    s.add_argument("--alpha", type=_alpha, default=0.7, help="DOB gain, 'max' or 'auto' (0.7)")
    s.add_argument("--rate", type=quantity("rate"), default=1000.0, help="control rate, Hz")
    s.add_argument(
        "--amplitude", type=quantity("step_amplitude"), default=70.0, help="step, N*m (70)"
    )
    s.add_argument("--filter-hz", type=_FREQ, default=20.0, help="step low-pass corner, Hz (20)")
    s.add_argument("--duration", type=quantity("duration"), default=0.6, help="record, s (0.6)")
    i = kinds.add_parser("identification", help="Figs. 8/9: stepped-sine identification")
    _common(i, delays=True)
    i.add_argument("--kind", dest="ident", choices=("torque", "impedance"), default="torque")
    i.add_argument(
        "--wd",
        type=_FREQ,
        nargs="+",
        default=None,
        help="bandwidths, Hz (torque: 30; impedance: 30)",
    )
    i.add_argument(
        "--zd",
        type=_ZETA,
        nargs="+",
        default=None,
        help="damping ratios (torque: 0.7 1.1; impedance: 0.7)",
    )
    i.add_argument(
        "--alpha",
        type=_alpha,
        nargs="+",
        default=None,
        help="torque: one value (default auto = min(0.7, alpha_max)); "
        "impedance: several (default 0 0.7 0.9)",
    )
    i.add_argument("--rate", type=quantity("rate"), default=1000.0, help="control rate, Hz")
    i.add_argument("--periods", type=positive_number, default=10.0, help="periods per sine (10)")
    i.add_argument(
        "--frequencies",
        type=count(1, 10**4),
        default=None,
        help="number of frequencies (torque 31 on 0.1-60 Hz; impedance 12 on 0.1-10)",
    )
    c = kinds.add_parser("coupling", help="impact/coupling: growth rates over environments")
    _common(c, delays=False)
    c.add_argument("--wd", type=_FREQ, default=30.0)
    c.add_argument("--zd", type=_ZETA, default=1.0)
    c.add_argument(
        "--alpha", type=_alpha, nargs="+", default=None, help="DOB gains (default 0.6 0.9)"
    )
    c.add_argument("--rate", type=quantity("rate"), default=5000.0, help="control rate, Hz")
    c.add_argument("--duration", type=quantity("duration"), default=4.0, help="record, s (4)")
    p.set_defaults(run=run)


def run(a: argparse.Namespace) -> int:
    from ._plot_figures import FIGURE_FORMATS, FIGURES  # lazy: keeps --help free of matplotlib

    out = check_file(a.output, field="output", suffixes=FIGURE_FORMATS)
    act = actuator_from_args(a)
    FIGURES[a.kind](a, act, out)
    if not out.is_file() or out.stat().st_size == 0:
        print(f"sea-design plot: failure: {out} was not written", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    print(f"  {actuator_line(act)}")
    return 0
