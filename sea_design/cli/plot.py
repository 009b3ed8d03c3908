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
from collections.abc import Callable

import numpy as np

from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    number,
    positive_number,
)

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
    p.add_argument("--wq", type=positive_number, default=10.0, help="DOB filter cutoff, Hz (10)")
    p.add_argument(
        "--zq",
        type=positive_number,
        default=1.0 / math.sqrt(2.0),
        help="DOB filter damping (Butterworth 0.7071)",
    )
    p.add_argument("-o", "--output", required=True, metavar="FILE", help="PNG or SVG file")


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
    g.add_argument("--wd", type=positive_number, nargs="+", default=[20.0, 30.0, 40.0, 50.0])
    b = kinds.add_parser("bode", help="Fig. 4: Bode of H_c, naive vs corrected")
    _common(b, delays=False)
    b.add_argument("--wd", type=positive_number, default=30.0)
    b.add_argument("--zd", type=positive_number, nargs="+", default=[0.7, 0.9, 1.1, 1.3, 1.5])
    b.add_argument("--delays", action="store_true", help="overlay the model with --ti/--to")
    z = kinds.add_parser("impedance", help="Fig. 5: Z_DOB for alpha in {0, alpha_max, 1}")
    _common(z, delays=False)
    z.add_argument("--wd", type=positive_number, default=30.0)
    z.add_argument("--zd", type=positive_number, default=1.0)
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
    m.add_argument("--wd", type=positive_number, nargs="+", default=[20.0, 30.0, 40.0, 50.0])
    m.add_argument("--zd", type=positive_number, nargs="+", default=[0.7, 1.0, 1.3])
    m.add_argument(
        "--jm-bm",
        type=positive_number,
        nargs=2,
        default=[0.02, 2.0],
        metavar=("LO", "HI"),
        help="range of jm/bm, s (0.02 2)",
    )
    m.add_argument("--points", type=int, default=25, help="grid points over jm/bm (25)")
    s = kinds.add_parser("step", help="Fig. 10: simulated 70 N*m step, locked output")
    _common(s, delays=True)
    s.add_argument("--wd", type=positive_number, nargs="+", default=[30.0, 40.0])
    s.add_argument("--zd", type=positive_number, nargs="+", default=[0.7, 1.1])
    s.add_argument("--alpha", type=_alpha, default=0.7, help="DOB gain, 'max' or 'auto' (0.7)")
    s.add_argument("--rate", type=positive_number, default=1000.0, help="control rate, Hz")
    s.add_argument("--amplitude", type=number, default=70.0, help="step, N*m (70)")
    s.add_argument(
        "--filter-hz", type=positive_number, default=20.0, help="step low-pass corner, Hz (20)"
    )
    s.add_argument("--duration", type=positive_number, default=0.6, help="record, s (0.6)")
    i = kinds.add_parser("identification", help="Figs. 8/9: stepped-sine identification")
    _common(i, delays=True)
    i.add_argument("--kind", dest="ident", choices=("torque", "impedance"), default="torque")
    i.add_argument(
        "--wd",
        type=positive_number,
        nargs="+",
        default=None,
        help="bandwidths, Hz (torque: 30; impedance: 30)",
    )
    i.add_argument(
        "--zd",
        type=positive_number,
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
    i.add_argument("--rate", type=positive_number, default=1000.0, help="control rate, Hz")
    i.add_argument("--periods", type=positive_number, default=10.0, help="periods per sine (10)")
    i.add_argument(
        "--frequencies",
        type=int,
        default=None,
        help="number of frequencies (torque 31 on 0.1-60 Hz; impedance 12 on 0.1-10)",
    )
    c = kinds.add_parser("coupling", help="impact/coupling: growth rates over environments")
    _common(c, delays=False)
    c.add_argument("--wd", type=positive_number, default=30.0)
    c.add_argument("--zd", type=positive_number, default=1.0)
    c.add_argument(
        "--alpha", type=_alpha, nargs="+", default=None, help="DOB gains (default 0.6 0.9)"
    )
    c.add_argument("--rate", type=positive_number, default=5000.0, help="control rate, Hz")
    c.add_argument("--duration", type=positive_number, default=4.0, help="record, s (4)")
    p.set_defaults(run=run)


def _q(a: argparse.Namespace):
    from ..model.gains import DobFilter

    return DobFilter(a.wq, a.zq)


def _resolve_alpha(value: float | str, act, design, q) -> float:
    if isinstance(value, float):
        return value
    from ..passivity.certify import alpha_max

    am = alpha_max(act.without_delays(), design, q.cutoff_hz, q.damping).alpha
    return am if value == "max" else min(0.7, am)


def _tune(act, wd: float, zd: float):
    from ..tuning.pd import tune_pd

    return tune_pd(act.without_delays(), wd, zd)


def _tune_or_skip(act, wd: float, zd: float):
    """The design, or None (with a note on stderr) when the demand is infeasible."""
    from ..errors import InfeasibleDesign

    try:
        return _tune(act, wd, zd)
    except InfeasibleDesign as exc:
        print(f"  skipped wd={wd:g} Hz zd={zd:g}: {exc}", file=sys.stderr)
        return None


def _gains(a, act, out):
    from ..plotting import plot_gains

    plot_gains(act, a.wd, path=out)


def _bode(a, act, out):
    from ..plotting import plot_bode

    plot_bode(act, a.wd, a.zd, delays=a.delays, path=out)


def _impedance(a, act, out):
    from ..plotting import plot_impedance

    q = _q(a)
    alphas = None
    if a.alpha is not None:
        d = _tune(act, a.wd, a.zd)
        alphas = [_resolve_alpha(x, act, d, q) for x in a.alpha]
    plot_impedance(act, a.wd, a.zd, q, alphas, delays=a.delays, path=out)


def _alpha_map(a, act, out):
    from ..plotting import plot_alpha_map

    if a.points < 2:
        raise UsageError("sea-design plot alpha-map: --points must be >= 2")
    r = np.geomspace(a.jm_bm[0], a.jm_bm[1], a.points)
    plot_alpha_map(r, a.wd, a.zd, _q(a), actuator=act, path=out)


def _step(a, act, out):
    from ..bench.simulation import step_response
    from ..plotting import plot_step

    q = _q(a)
    steps = []
    for wd in a.wd:
        for zd in a.zd:
            d = _tune_or_skip(act, wd, zd)
            if d is None:
                continue
            al = _resolve_alpha(a.alpha, act, d, q)
            steps.append(
                step_response(
                    act,
                    d,
                    al,
                    q,
                    rate_hz=a.rate,
                    amplitude=a.amplitude,
                    filter_hz=a.filter_hz,
                    duration=a.duration,
                )
            )
            m = steps[-1].metrics
            print(
                f"  wd={wd:g} Hz zd={zd:g} alpha={al:.4g}: overshoot {m.overshoot_pct:.2f} %, "
                f"2 % settling {m.settling_time_s * 1e3:.1f} ms",
                file=sys.stderr,
            )
    if not steps:
        raise UsageError("sea-design plot step: no feasible (wd, zd) condition")
    plot_step(steps, path=out)


def _identification(a, act, out):
    from ..bench.identify import (
        identify_impedance,
        identify_torque_transfer,
        impedance_frequencies,
        model_response,
        paper_torque_frequencies,
    )
    from ..discrete import default_d_filter_hz
    from ..plotting import plot_identification, plot_torque_grid

    q = _q(a)
    if a.ident == "torque":
        f = paper_torque_frequencies(a.frequencies or 31)
        fine = np.linspace(f[0], f[-1], 400)
        alpha = (a.alpha or ["auto"])[0]
        sims, models = [], []
        for wd in a.wd or [30.0]:
            for zd in a.zd or [0.7, 1.1]:
                d = _tune_or_skip(act, wd, zd)
                if d is None:
                    continue
                al = _resolve_alpha(alpha, act, d, q)
                r = identify_torque_transfer(
                    act, d, al, q, rate_hz=a.rate, frequencies_hz=f, periods=a.periods
                )
                sims.append(r)
                models.append(
                    model_response(
                        act,
                        d,
                        al,
                        q,
                        fine,
                        sample_rate_hz=a.rate,
                        d_filter_hz=default_d_filter_hz(d.bandwidth_hz_achieved, a.rate),
                    )
                )
                print(
                    f"  wd={wd:g} Hz zd={zd:g} alpha={al:.4g}: identified -3 dB at "
                    f"{r.bandwidth_hz:.4g} Hz",
                    file=sys.stderr,
                )
        if not sims:
            raise UsageError("sea-design plot identification: no feasible (wd, zd) condition")
        plot_torque_grid(sims, models, path=out)
        return
    f = impedance_frequencies(a.frequencies or 12)
    fine = np.geomspace(f[0], f[-1], 300)
    wd, zd = (a.wd or [30.0])[0], (a.zd or [0.7])[0]
    d = _tune(act, wd, zd)
    sims, models = [], []
    for x in a.alpha or [0.0, 0.7, 0.9]:
        al = _resolve_alpha(x, act, d, q)
        sims.append(
            identify_impedance(act, d, al, q, rate_hz=a.rate, frequencies_hz=f, periods=a.periods)
        )
        models.append(model_response(act, d, al, q, fine, "impedance"))
        print(f"  alpha={al:.4g}: max phase {sims[-1].max_phase_deg:.1f} deg", file=sys.stderr)
    plot_identification(sims, models, path=out)


def _coupling(a, act, out):
    from ..bench.coupling import coupled_trial, coupling_study
    from ..plotting import plot_coupling

    q = _q(a)
    d = _tune(act, a.wd, a.zd)
    alphas = [_resolve_alpha(x, act, d, q) for x in (a.alpha or [0.6, 0.9])]
    st = coupling_study(
        act, d, alphas, q, rate_hz=a.rate, duration=a.duration, delays=act.has_delays
    )
    traces = {
        al: coupled_trial(
            act,
            d,
            al,
            q,
            st.worst(al).environment,
            rate_hz=a.rate,
            duration=a.duration,
            delays=act.has_delays,
            keep=True,
        )
        for al in alphas
    }
    for al in alphas:
        w = st.worst(al)
        print(
            f"  alpha={al:.4g}: worst member: {w.environment.label}: "
            f"growth {w.growth_rate:.3g} 1/s "
            f"({w.verdict})",
            file=sys.stderr,
        )
    plot_coupling(st, traces, path=out)


_RUN: dict[str, Callable] = {
    "gains": _gains,
    "bode": _bode,
    "impedance": _impedance,
    "alpha-map": _alpha_map,
    "step": _step,
    "identification": _identification,
    "coupling": _coupling,
}


def run(a: argparse.Namespace) -> int:
    from ..plotting import check_path

    try:
        out = check_path(a.output)
    except ValueError as exc:
        raise UsageError(f"sea-design plot {a.kind}: {exc}") from None
    act = actuator_from_args(a)
    _RUN[a.kind](a, act, out)
    if not out.is_file() or out.stat().st_size == 0:
        print(f"sea-design plot: failure: {out} was not written", file=sys.stderr)
        return 1
    print(f"wrote {out}")
    print(f"  {actuator_line(act)}")
    return 0
