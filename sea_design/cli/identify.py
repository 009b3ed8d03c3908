"""``sea-design identify``: j_m, b_m, k and the total delay from bench data, with uncertainty."""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from .._outputs import protect_inputs
from .._version import __version__
from ..errors import BoxRefused, SeaDesignError
from ._common import actuator_file_from_args, emit_json, quantity

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "identify",
        help="estimate jm, bm, k and the delay from bench data (CSV), with uncertainty",
        description="Grey-box least-squares fit of eq. (1) with the 1 kHz hold and the "
        "delay to a CSV: a time series t,u,tau_k[,theta_m] (output locked, any "
        "excitation), a closed-loop time series t,tau_d,tau_k[,u][,theta_m] of the "
        "controller of --controller, or a frequency response f_hz,mag_db,phase_deg "
        "(tau_k/u open loop, or tau_k/tau_d closed loop with --controller). Without a "
        "theta_m column only "
        "jm/k and bm/k are identifiable: give the known stiffness with --k. The box is "
        "written (-o) only when the fit passes its whiteness test, or with --accept-coloured "
        "or --widen.",
    )
    p.add_argument("data", metavar="DATA.csv", help="the measured record (header row required)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "-o",
        "--output",
        default=None,
        help="write the actuator TOML here (name, jm, bm, k, "
        "delay, tau_max, [uncertainty] = the box)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing --output file")
    p.add_argument(
        "--confidence",
        type=quantity("confidence"),
        default=0.95,
        help="level of the intervals and of the box (default %(default)s)",
    )
    p.add_argument(
        "--controller",
        metavar="design.json",
        default=None,
        help="the controller that closed the loop of a frequency response or of a "
        "t,tau_d,tau_k time series (an export's or a design folder's design.json)",
    )
    p.add_argument(
        "--loop-noise",
        choices=("sensor", "output"),
        default=None,
        help="closed-loop time series: sensor = the noise is in the torque reading the "
        "controller used (fed back; one-step prediction error, the default), output = "
        "only in the log (output error of the loop simulated from tau_d)",
    )
    p.add_argument(
        "--fit-d-filter",
        action="store_true",
        help="also fit the D-filter cutoff (closed-loop response with --controller)",
    )
    p.add_argument(
        "--k",
        type=quantity("stiffness"),
        default=None,
        help="known spring stiffness, N*m/rad (held)",
    )
    p.add_argument(
        "--rate",
        type=quantity("rate"),
        default=None,
        help="control rate, Hz (a time series: from t; open-loop response: default 1000)",
    )
    p.add_argument(
        "--max-delay",
        type=quantity("delay"),
        default=0.02,
        help="largest admissible total delay, s (default %(default)s)",
    )
    p.add_argument(
        "--actuator",
        metavar="FILE",
        default=None,
        help="actuator TOML: its name and tau_max go into --output, its values are "
        "shown next to the estimates",
    )
    p.add_argument(
        "--friction",
        choices=("none", "coulomb"),
        default="none",
        help="friction model of a time series: coulomb adds tau_c*sign(motor velocity), "
        "simulated with stick-slip (default %(default)s: the linear eq. (1))",
    )
    p.add_argument(
        "--offset",
        action="store_true",
        help="report the tau_k channel's constant as a torque offset on the motor, N*m "
        "(right when the torque sensor is zeroed)",
    )
    p.add_argument(
        "--covariance",
        choices=("auto", "gauss-newton", "newey-west"),
        default="auto",
        help="covariance of the estimate: auto = gauss-newton if the residual is white, "
        "newey-west (HAC) if not (default %(default)s)",
    )
    p.add_argument(
        "--accept-coloured",
        action="store_true",
        help="hand the box over (-o, JSON uncertainty) although the residual fails its "
        "whiteness test",
    )
    p.add_argument(
        "--widen",
        type=_widen,
        default=None,
        metavar="FACTOR",
        help="widen the box's half-widths by FACTOR >= 1 (accepts a coloured fit too)",
    )
    p.add_argument("--name", default=None, help="actuator name for --output")
    p.add_argument(
        "--tau-max", type=quantity("torque_limit"), default=None, help="torque limit, N*m"
    )
    p.set_defaults(run=run)


def _widen(text: str) -> float:
    """argparse type of --widen: a finite factor in [1, 1000]."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(x) and 1.0 <= x <= 1000.0):
        raise argparse.ArgumentTypeError(f"{text!r} is outside [1, 1000] (a widening factor)")
    return x


def _fail(a: argparse.Namespace, exc: SeaDesignError) -> int:
    msg = " ".join(str(exc).split())
    if a.json:
        emit_json(
            {
                "identified": False,
                "error": msg,
                "not_identifiable": list(getattr(exc, "parameters", ())),
                **({"box_refused": msg} if isinstance(exc, BoxRefused) else {}),
            }
        )
    print(f"sea-design identify: error: {msg}", file=sys.stderr)
    return 2


def _provenance(a: argparse.Namespace, r: Any, ignored: tuple[str, ...]) -> dict[str, Any]:
    return {
        "tool": f"sea-design {__version__} identify",
        "source": str(a.data),
        "kind": r.kind,
        "rate_hz": r.rate_hz,
        "n_data": r.n_data,
        "fixed": list(r.fixed),
        "box": "simultaneous (Bonferroni) Wald intervals at the stated confidence",
        "covariance_method": r.covariance_method,
        "friction": r.friction,
        **{n: r.estimate[n] for n in ("tau_c", "offset") if n in r.parameters},
        **({"box_accepted": _acceptance(a)} if not r.white else {}),
        **({"widen": a.widen} if a.widen is not None else {}),
        "std_error": dict(r.std_error),
        "noise_std": dict(r.noise_std),
        **({"whiteness_p": r.whiteness_p} if r.whiteness_p is not None else {}),
        **({"ignored_columns": list(ignored)} if ignored else {}),
        **({"d_filter_hz": r.estimate["d_filter_hz"]} if "d_filter_hz" in r.parameters else {}),
        **(
            {"controller": str(a.controller), "loop_noise": r.details["loop_noise"]}
            if "loop_noise" in r.details
            else {}
        ),
    }


def _acceptance(a: argparse.Namespace) -> str:
    return (
        f"explicitly: --widen {a.widen:g}"
        if a.widen is not None
        else "explicitly: --accept-coloured (the residual is not white)"
    )


def run(a: argparse.Namespace) -> int:
    # lazy: keeps --help free of the design stack
    from .. import estimation, model

    try:
        # no output is an input of the run (--force or not), checked before any work
        protect_inputs(
            {"data": a.data, "controller": a.controller, "actuator": a.actuator},
            outputs={"output": a.output},
        )
        prior = actuator_file_from_args(a)
        record, ignored = estimation.records.read_record(
            a.data, closed_loop=a.controller is not None
        )
        controller = (
            None
            if a.controller is None
            else estimation.predict.load_controller_design(a.controller)
        )
        rate = a.rate
        if (
            rate is None
            and controller is None
            and not isinstance(record, estimation.records.TimeSeriesRecord)
        ):
            rate = 1000.0
        r = estimation.fit.identify_actuator(
            record,
            k=a.k,
            controller=controller,
            fit_d_filter=a.fit_d_filter,
            rate_hz=rate,
            confidence=a.confidence,
            max_delay_s=a.max_delay,
            friction=a.friction,
            offset=a.offset,
            covariance_method=a.covariance,
            loop_noise=a.loop_noise,
        )
        try:  # the box the robust certificate takes: refused while the residual is coloured
            unc = r.uncertainty(accept_coloured=a.accept_coloured, widen=a.widen)
        except BoxRefused:
            if a.output is not None:
                raise
            unc = None
        name = a.name if a.name is not None else (prior.actuator.name if prior else "")
        tau_max = (
            a.tau_max if a.tau_max is not None else (prior.actuator.tau_max if prior else None)
        )
        act = r.actuator(name=name or f"identified from {a.data}", tau_max=tau_max)
        written = None
        if a.output is not None:
            written = model.actuator_file.write_actuator_file(
                a.output,
                act,
                force=a.force,
                uncertainty=unc,
                confidence=r.confidence,
                total_delay=True,
                identification=_provenance(a, r, ignored),
                comment=f"sea-design identify {a.data}: estimates; [uncertainty] is the "
                f"{100 * r.confidence:g} % simultaneous box",
            )
    except SeaDesignError as exc:
        return _fail(a, exc)
    if a.json:
        emit_json(
            {
                "identified": True,
                "source": str(a.data),
                **r.to_dict(),
                "uncertainty": None if unc is None else {n: list(v) for n, v in unc.items()},
                "actuator": act.to_dict(),
                "prior": prior.actuator.to_dict() if prior else None,
                "ignored_columns": list(ignored),
                "output": None if written is None else str(written),
            }
        )
        return 0
    _print(a, r, prior, ignored, written, unc)
    return 0


def _print(
    a: argparse.Namespace, r: Any, prior: Any, ignored: tuple, written: Any, unc: Any
) -> None:
    from ..estimation.result import UNITS  # lazy (run's output): needs numpy

    pct = f"{100 * r.confidence:g}%"
    print(f"identified from {a.data} ({r.kind}, {r.n_data} residuals, rate {r.rate_hz:g} Hz)")
    head = ["parameter", "estimate", "std error", f"{pct} interval", f"{pct} box", "unit"]
    if prior:
        head.insert(1, "file")
    rows = [head]
    pv = prior.actuator.to_dict() if prior else {}
    pv["delay"] = prior.actuator.total_delay if prior else None
    for n in r.parameters:
        lo, hi = r.intervals[n]
        blo, bhi = r.box[n]
        se = "fixed" if n in r.fixed else f"{r.std_error[n]:.3g}"
        row = [n, f"{r.estimate[n]:.6g}", se, f"[{lo:.6g}, {hi:.6g}]", f"[{blo:.6g}, {bhi:.6g}]"]
        row.append(UNITS[n])
        if prior:
            row.insert(1, "-" if pv.get(n) is None else f"{pv[n]:.6g}")
        rows.append(row)
    widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
    for row in rows:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
    noise = ", ".join(f"{ch} {s:.3g}" for ch, s in r.noise_std.items())
    print(f"  noise std: {noise}")
    if r.whiteness_p is not None:
        print(f"  residual whiteness (Ljung-Box, 20 lags): p = {r.whiteness_p:.3g}")
    lag = r.details.get("newey_west_lag")
    print(f"  covariance: {r.covariance_method}" + (f" (lag {lag})" if lag else ""))
    if unc is None:
        print(
            "  box for the robust certificate: refused (residual not white); "
            "--friction coulomb, --accept-coloured or --widen FACTOR"
        )
    elif not r.white:
        print(f"  box for the robust certificate: accepted {_acceptance(a)}")
    elif a.widen is not None:
        print(f"  box for the robust certificate: the {pct} box widened x {a.widen:g}")
    if ignored:
        print(f"  ignored columns: {', '.join(ignored)}")
    for note in r.notes:
        print(f"  note: {note}")
    if written is not None:
        print(f"wrote {written}")
