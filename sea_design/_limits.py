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
