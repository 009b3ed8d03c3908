"""Size guards: estimate the memory and run time of a large computation before starting it.

A sweep grid, a simulation at a very high rate or a very long record can
need more memory than a workstation has (a 10⁹-point grid: ~100 GB) or run
for days. Before allocating anything, the functions here estimate the peak
memory and the run time from per-item costs measured on the reference
machine (2 cores, see ``docs/input_ranges.md``) and raise
:class:`~sea_design.errors.TooLarge` with the estimate and the limit when
either is exceeded. Inside ``with allow_large():`` (CLI: ``--allow-large``)
the guards are lifted; the estimates are deliberately rough (factor ~2).
"""

from __future__ import annotations

import contextvars
from collections.abc import Iterator
from contextlib import contextmanager

from .errors import TooLarge

__all__ = [
    "MEMORY_LIMIT_BYTES",
    "TIME_LIMIT_S",
    "SWEEP_BYTES_PER_POINT",
    "SWEEP_POINTS_PER_S",
    "SIM_BYTES_PER_SAMPLE",
    "SIM_SECONDS_PER_SAMPLE",
    "allow_large",
    "large_allowed",
    "check_budget",
    "check_sweep",
    "check_simulation",
    "IMPLEMENTED_TUNING_COST",
    "IMPLEMENTED_VERDICT_COST",
    "IMPLEMENTED_VERDICT_RUNS",
    "IMPLEMENTED_BYTES_PER_TAP",
    "delay_taps",
    "implemented_seconds",
    "check_implemented",
    "ANNOUNCE_AFTER_S",
    "SYNTH_SECONDS_PER_CONDITION",
    "SYNTH_SAMPLED_SECONDS_PER_CONDITION",
    "SYNTH_BYTES_PER_CONDITION",
    "check_synthesis",
    "DESIGN_SECONDS_PER_JOINT",
    "ROBUST_SECONDS_PER_JOINT",
    "MAX_JITTER_MS",
    "DESIGN_BYTES_PER_JOINT",
    "FIGURE_SECONDS_PER_CURVE",
    "FIGURE_BYTES_PER_CURVE",
    "FIGURE_SECONDS_PER_PANEL",
    "FIGURE_BYTES_PER_PANEL",
    "check_figure",
    "describe_seconds",
]

#: Peak memory a single computation may take without ``allow_large``.
MEMORY_LIMIT_BYTES = 4 * 1024**3
#: Estimated run time a single computation may take without ``allow_large``, s.
TIME_LIMIT_S = 3600.0
#: Sweep: the Dataset holds 36 B/point; chunk results, their concatenation and
#: the file writer hold it ~3 times at the peak.
SWEEP_BYTES_PER_POINT = 120.0
#: Sweep: certified points per second and process (default grid, measured ~12.5k).
SWEEP_POINTS_PER_S = 10_000.0
#: Simulation: ~20 float64 per sample (states, records, input, time axis).
SIM_BYTES_PER_SAMPLE = 200.0
#: Simulation: one closed-loop sample in the Python loop (measured 40-60 µs).
SIM_SECONDS_PER_SAMPLE = 50e-6

#: The implemented loop (tuning and certificate): its z-transfer functions carry
#: one coefficient a sample of loop delay, n = (T_i + T_o)·rate + 4 "taps", and
#: the work grows like a power of n (products and frequency responses of
#: degree-n polynomials over grids that grow with n). Measured on the
#: reference machine, Table I (T_i + T_o = 3 ms), in-process:
#: tuning, ``tune_pd(method="implemented")`` with α = "max" (the fixed point):
#: 90 taps 2.5 s, 180 taps 17.3 s, 300 taps 69.5 s  ->  8.4e-6 s·n^2.8 (within 4 %);
#: a fixed α solves once instead of 2-4 times (the estimate is then high).
IMPLEMENTED_TUNING_COST = (8.4e-6, 2.8)
#: one sampled-data verdict, ``check_passivity(model="implemented")``:
#: 300 taps 1.07 s, 900 taps 16.7 s, 1800 taps 71.9 s  ->  7e-7 s·n^2.5 (a run
#: at 1 MHz, 3000 taps: ~6 min). ``margins=True`` (b* and the delay margin)
#: measured 0.9-2.2 verdicts (B = 0 and B = 1, 90 and 300 taps); ``alpha_max``
#: with B > 0 bisects, ~40 verdicts (300 taps, B = 1: 50 s); with B = 0 it
#: answers at once (no sampled controller is passive without damping).
IMPLEMENTED_VERDICT_COST = (7e-7, 2.5)
#: Verdicts of each computation (see above; rounded up).
IMPLEMENTED_VERDICT_RUNS = {"check": 1.0, "margins": 2.0, "alpha_max": 40.0}
#: Peak memory: +4 MB of peak RSS from 90 to 300 taps -> ~20 KiB a tap (rounded up).
IMPLEMENTED_BYTES_PER_TAP = 20.0 * 1024

#: Q synthesis (``synthesize-q``), one --wd x --zd condition (PD tuning, the SOCP
#: rounds, the exact certificate and the comparison designs), measured on the
#: reference machine with the CLI: 12 conditions (20-50 Hz x 0.7-1.1) 0.31 s
#: each, 0.48 s with --rate 1000 (its sampled-data margin); rounded up for
#: conditions needing more refinement rounds. ``--markdown`` with ``--rate``
#: solves each condition twice (with and without the margin).
SYNTH_SECONDS_PER_CONDITION = 0.5
SYNTH_SAMPLED_SECONDS_PER_CONDITION = 0.8
#: Peak memory per condition: 35 conditions and 1 have the same peak RSS (130 MB),
#: a result holds a few kB; bounded at 64 KiB.
SYNTH_BYTES_PER_CONDITION = 64.0 * 1024
#: ``design --config``: one joint (implemented tuning, certificates, bench
#: simulations, figures, report) ~30 s on the reference machine
#: (``examples/robot.toml``, 3 joints: ~90 s).
DESIGN_SECONDS_PER_JOINT = 30.0
#: ... plus, for a joint designed for a box, the robust tuning and certificate
#: (measured ~20 s for an identified-size box at 1 kHz with 3 ms of delay; twice that
#: allowed, as for the joint itself).
ROBUST_SECONDS_PER_JOINT = 40.0
#: Largest computation jitter a robust design widens its delay interval by
#: (``design --jitter-ms``, a robot joint's ``jitter_ms``), ms.
MAX_JITTER_MS = 100.0
#: Peak memory of a robot run does not grow with the joints (one joint at a
#: time; each keeps its small result): ~1 MiB a joint, bounded.
DESIGN_BYTES_PER_JOINT = 1024.0**2

#: ``plot`` figures drawn from the model (gains, bode, impedance, alpha-map), per
#: curve (one --wd, --zd or --alpha value; a map's line per --wd and panel),
#: measured with the CLI, 200 values against 1 (Agg backend, PNG):
#: gains 36 ms and 100 kB, bode 39 ms and 0.28 MB, impedance 17 ms and 0.2 MB,
#: alpha-map lines 30 ms. Rounded up.
FIGURE_SECONDS_PER_CURVE = 0.05
FIGURE_BYTES_PER_CURVE = 0.5 * 1024**2
#: Per panel (alpha-map: one a --zd value): 0.55 s and 2.6 MB measured
#: (200 panels: 112 s, 655 MB peak RSS). Rounded up.
FIGURE_SECONDS_PER_PANEL = 0.6
FIGURE_BYTES_PER_PANEL = 3.0 * 1024**2

_ALLOW: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "sea_design_allow_large", default=False
)


@contextmanager
def allow_large(enabled: bool = True) -> Iterator[None]:
    """Lift (``enabled=True``) or keep the size guards inside the ``with`` block."""
    token = _ALLOW.set(bool(enabled))
    try:
        yield
    finally:
        _ALLOW.reset(token)


def large_allowed() -> bool:
    """True inside ``with allow_large():``."""
    return _ALLOW.get()


def _bytes(n: float) -> str:
    for unit, size in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n / 1024:.3g} KiB"


def _seconds(t: float) -> str:
    if t >= 86400:
        return f"{t / 86400:.3g} days"
    if t >= 3600:
        return f"{t / 3600:.3g} h"
    if t >= 60:
        return f"{t / 60:.3g} min"
    return f"{t:.3g} s"


def check_budget(
    field: str,
    value: object,
    *,
    what: str,
    memory_bytes: float,
    seconds: float | None = None,
    check_time: bool = True,
) -> None:
    """Raise :class:`TooLarge` if the estimated memory (or run time) exceeds the limit.

    Parameters
    ----------
    field, value
        The parameter the user can change (reported in the error).
    what : str
        What needs the resources, e.g. ``"1e+09 points"``.
    memory_bytes, seconds : float
        The estimates.
    check_time : bool
        Refuse on the run time too (sweeps report it only: they may run on a cluster).
    """
    if large_allowed():
        return
    over_memory = memory_bytes > MEMORY_LIMIT_BYTES
    over_time = check_time and seconds is not None and seconds > TIME_LIMIT_S
    if not (over_memory or over_time):
        return
    est = f"~{_bytes(memory_bytes)}"
    if seconds is not None:
        est += f" and ~{_seconds(seconds)}"
    limit = f"{_bytes(MEMORY_LIMIT_BYTES)}" + (f", {_seconds(TIME_LIMIT_S)}" if check_time else "")
    raise TooLarge(
        field,
        value,
        f"{what} need {est} (estimate), over the limit of {limit}; "
        "pass --allow-large (API: with sea_design.allow_large():) if you mean it",
    )


def check_sweep(field: str, value: object, n_points: float) -> None:
    """The size guard of a sweep of ``n_points`` grid points (memory only)."""
    check_budget(
        field,
        value,
        what=f"{n_points:.3g} points",
        memory_bytes=n_points * SWEEP_BYTES_PER_POINT,
        seconds=n_points / SWEEP_POINTS_PER_S,
        check_time=False,
    )


def check_simulation(
    field: str, value: object, *, record_samples: float, total_samples: float | None = None
) -> None:
    """The size guard of simulations: the longest record (memory) and all samples (time)."""
    total = record_samples if total_samples is None else total_samples
    check_budget(
        field,
        value,
        what=f"simulations of {total:.3g} samples (longest record {record_samples:.3g})",
        memory_bytes=record_samples * SIM_BYTES_PER_SAMPLE,
        seconds=total * SIM_SECONDS_PER_SAMPLE,
    )


def delay_taps(rate_hz: float, delay_s: float) -> float:
    """Coefficients of the implemented loop's transfer functions: delay samples + the plant's."""
    return max(float(delay_s), 0.0) * float(rate_hz) + 4.0


def implemented_seconds(rate_hz: float, delay_s: float, what: str = "tuning") -> float:
    """Estimated run time of the implemented loop's ``what``, s.

    ``what``: ``"tuning"`` (the gain NLP with its α fixed point), or a
    certificate: ``"check"`` (one verdict), ``"margins"`` (verdict, b* and
    delay margin), ``"alpha_max"`` (the bisection).
    """
    n = delay_taps(rate_hz, delay_s)
    if what == "tuning":
        c, p = IMPLEMENTED_TUNING_COST
        return c * n**p
    c, p = IMPLEMENTED_VERDICT_COST
    return IMPLEMENTED_VERDICT_RUNS[what] * c * n**p


def check_implemented(
    field: str,
    value: object,
    *,
    rate_hz: float,
    delay_s: float,
    what: str | tuple[str, ...] = "tuning",
) -> float:
    """The size guard of the implemented loop at ``rate_hz`` with ``delay_s`` of loop delay.

    ``what``: one computation of :func:`implemented_seconds` or several run
    one after the other (their times add up). Returns the estimated run time, s.
    """
    parts = (what,) if isinstance(what, str) else tuple(what)
    n = delay_taps(rate_hz, delay_s)
    seconds = sum(implemented_seconds(rate_hz, delay_s, w) for w in parts)
    label = " + ".join(w.replace("_", " ") for w in parts)
    check_budget(
        field,
        value,
        what=f"the polynomials of the implemented loop at {float(rate_hz):.3g} Hz "
        f"({n:.3g} coefficients: samples of loop delay and plant; {label})",
        memory_bytes=n * IMPLEMENTED_BYTES_PER_TAP,
        seconds=seconds,
    )
    return seconds


#: Commands announce their estimate on stderr before a run estimated longer than this, s.
ANNOUNCE_AFTER_S = 10.0


def describe_seconds(t: float) -> str:
    """A run time as the guards print it (``~22.6 h``)."""
    return _seconds(t)


def check_synthesis(
    field: str, value: object, *, conditions: int, sampled: bool = False, solves: int = 1
) -> float:
    """The size guard of ``synthesize-q`` over ``conditions`` (--wd x --zd) designs.

    ``sampled``: with the sampled-data margin (--rate); ``solves``: syntheses
    per condition (2 for --markdown with --rate). Returns the estimated run time, s.
    """
    per = SYNTH_SAMPLED_SECONDS_PER_CONDITION if sampled else SYNTH_SECONDS_PER_CONDITION
    seconds = conditions * solves * per
    check_budget(
        field,
        value,
        what=f"{conditions} Q syntheses",
        memory_bytes=conditions * SYNTH_BYTES_PER_CONDITION,
        seconds=seconds,
    )
    return seconds


def check_figure(
    field: str, value: object, *, curves: int, panels: int = 1, points: float = 0.0
) -> float:
    """The size guard of a model figure: ``curves`` lines on ``panels`` panels.

    ``points``: certified α_max evaluations behind the lines (an alpha-map's
    grid), at the sweep's rate. Returns the estimated run time, s.
    """
    seconds = (
        curves * FIGURE_SECONDS_PER_CURVE
        + panels * FIGURE_SECONDS_PER_PANEL
        + points / SWEEP_POINTS_PER_S
    )
    check_budget(
        field,
        value,
        what=f"the {curves} curves on {panels} panel{'s' if panels != 1 else ''} of the figure"
        + (f" ({points:.3g} certified points)" if points else ""),
        memory_bytes=curves * FIGURE_BYTES_PER_CURVE
        + panels * FIGURE_BYTES_PER_PANEL
        + points * SWEEP_BYTES_PER_POINT,
        seconds=seconds,
    )
    return seconds
