"""The figures of ``sea-design plot``: one function per kind, each drawing into ``out``.

Imported by :func:`sea_design.cli.plot.run` when a figure is drawn (the
parser in :mod:`sea_design.cli.plot` stays free of numpy and the design stack).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

import numpy as np

from .._limits import check_figure, check_simulation
from ..bench.identify import impedance_frequencies, paper_torque_frequencies
from ..model.gains import DobFilter
from ..plotting import plot_alpha_map, plot_bode, plot_gains, plot_impedance
from ..plotting.experiments import (
    coupling_figure,
    impedance_identification_figure,
    resolve_alpha,
    step_figure,
    torque_identification_figure,
)
from ..plotting.figure import FIGURE_FORMATS
from ..tuning.pd import tune_pd

__all__ = ["FIGURES", "FIGURE_FORMATS"]


def _q(a: argparse.Namespace) -> DobFilter:
    return DobFilter(a.wq, a.zq)


def _say(line: str) -> None:
    print(f"  {line}", file=sys.stderr)


def _budget(a: argparse.Namespace, records_s: list[float]) -> None:
    """The size guard for the whole figure: simulated records of ``records_s`` seconds."""
    check_simulation(
        "rate",
        a.rate,
        record_samples=max(records_s, default=0.0) * a.rate,
        total_samples=sum(records_s) * a.rate,
    )


def _lists(a: argparse.Namespace, *names: str) -> tuple[str, int]:
    """The longest value list among ``names`` (its option, for the error) and its length."""
    sizes = [(n, len(v)) for n in names if isinstance(v := getattr(a, n, None), list)]
    return max(sizes, key=lambda t: t[1], default=(names[0], 1))


def _gains(a, act, out):
    check_figure("wd", f"{len(a.wd)} values", curves=2 * len(a.wd))  # naive and corrected
    plot_gains(act, a.wd, path=out)


def _bode(a, act, out):
    check_figure("zd", f"{len(a.zd)} values", curves=2 * len(a.zd) * (2 if a.delays else 1))
    plot_bode(act, a.wd, a.zd, delays=a.delays, path=out)


def _impedance(a, act, out):
    n = len(a.alpha) if a.alpha is not None else 3
    check_figure("alpha", f"{n} values", curves=n * (2 if a.delays else 1))
    q = _q(a)
    alphas = None
    if a.alpha is not None:
        d = tune_pd(act.without_delays(), a.wd, a.zd)
        alphas = [resolve_alpha(x, act, d, q) for x in a.alpha]
    plot_impedance(act, a.wd, a.zd, q, alphas, delays=a.delays, path=out)


def _alpha_map(a, act, out):
    field, _ = _lists(a, "zd", "wd")
    if a.points > max(len(a.wd), len(a.zd)):
        field = "points"
    check_figure(
        field,
        f"{len(a.wd)} --wd x {len(a.zd)} --zd x {a.points} points",
        curves=len(a.wd) * len(a.zd),
        panels=len(a.zd),
        points=float(len(a.wd)) * len(a.zd) * a.points,
    )
    r = np.geomspace(a.jm_bm[0], a.jm_bm[1], a.points)
    plot_alpha_map(r, a.wd, a.zd, _q(a), actuator=act, path=out)


def _step(a, act, out):
    _budget(a, [a.duration] * (len(a.wd) * len(a.zd)))
    step_figure(
        act,
        a.wd,
        a.zd,
        _q(a),
        a.alpha,
        rate_hz=a.rate,
        amplitude=a.amplitude,
        filter_hz=a.filter_hz,
        duration=a.duration,
        path=out,
        report=_say,
    )


def _identification(a, act, out):
    if a.ident == "torque":
        f = paper_torque_frequencies(a.frequencies or 31)
        _budget(a, list(a.periods / f) * len(a.wd or [30.0]) * len(a.zd or [0.7, 1.1]))
        torque_identification_figure(
            act,
            a.wd or [30.0],
            a.zd or [0.7, 1.1],
            _q(a),
            (a.alpha or ["auto"])[0],
            rate_hz=a.rate,
            periods=a.periods,
            n_frequencies=a.frequencies or 31,
            path=out,
            report=_say,
        )
    else:
        f = impedance_frequencies(a.frequencies or 12)
        _budget(a, list(a.periods / f) * len(a.alpha or [0.0, 0.7, 0.9]))
        impedance_identification_figure(
            act,
            (a.wd or [30.0])[0],
            (a.zd or [0.7])[0],
            _q(a),
            a.alpha or [0.0, 0.7, 0.9],
            rate_hz=a.rate,
            periods=a.periods,
            n_frequencies=a.frequencies or 12,
            path=out,
            report=_say,
        )


def _coupling(a, act, out):
    # the longest record and a lower bound of the total (the study adds its family)
    _budget(a, [a.duration] * len(a.alpha or [0.6, 0.9]))
    coupling_figure(
        act,
        a.wd,
        a.zd,
        _q(a),
        a.alpha or [0.6, 0.9],
        rate_hz=a.rate,
        duration=a.duration,
        path=out,
        report=_say,
    )


#: kind -> the function drawing it: ``f(args, actuator, out)``.
FIGURES: dict[str, Callable] = {
    "gains": _gains,
    "bode": _bode,
    "impedance": _impedance,
    "alpha-map": _alpha_map,
    "step": _step,
    "identification": _identification,
    "coupling": _coupling,
}
