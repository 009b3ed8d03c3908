"""What every map run needs besides its kernel: worker lifetime, progress, the Dask client.

Used by :func:`sea_design.sweeps.engine.run_map` for every map.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time

from ..errors import InvalidParameter

__all__ = [
    "PROGRESS_INTERVAL_S",
    "RESUME_CHECK_FRACTION",
    "SCHEDULER_TIMEOUT_S",
    "connect",
    "estimate_procs",
]


def _watch_parent(parent_pid: int, interval: float = 0.5) -> None:
    while True:
        time.sleep(interval)
        if os.getppid() != parent_pid:
            os._exit(1)


def _die_with_parent(parent_pid: int) -> None:
    """Worker initializer: end the worker when the sweep's process dies, even by SIGKILL.

    On Linux the kernel delivers SIGKILL to the worker when its parent exits
    (``prctl(PR_SET_PDEATHSIG)`` through ctypes); everywhere a daemon thread
    checks every 0.5 s that the parent is still the process that started the
    worker (after the parent's death the worker is re-parented).
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent_pid,), daemon=True, name="sea-design-parent-watch"
    ).start()


#: Seconds between two progress lines when stderr is not a terminal.
PROGRESS_INTERVAL_S = 10.0
#: Fraction of the reused chunks recomputed on resume (at least one; see :func:`run_map`).
RESUME_CHECK_FRACTION = 0.03


def _duration(t: float) -> str:
    if not math.isfinite(t):
        return "?"
    t = max(0.0, t)
    if t >= 3600:
        return f"{int(t // 3600)} h {int(t % 3600 // 60):02d} min"
    if t >= 60:
        return f"{int(t // 60)} min {int(t % 60):02d} s"
    return f"{t:.0f} s"


class _Progress:
    """Progress of a map on stderr: a bar with ETA on a terminal, else a line every
    :data:`PROGRESS_INTERVAL_S` seconds; nothing when disabled."""

    def __init__(self, total: int, points: int, enabled: bool, label: str = "sweep") -> None:
        self.total, self.points, self.label = total, points, label
        self.done = self.done_points = self.reused_points = 0
        self.enabled = enabled
        self.tty = enabled and sys.stderr.isatty()
        self.t0 = self.last = time.monotonic()

    def reuse(self, chunks: int, points: int) -> None:
        self.done += chunks
        self.done_points += points
        self.reused_points += points

    def update(self, points: int) -> None:
        self.done += 1
        self.done_points += points
        if not self.enabled:
            return
        now = time.monotonic()
        computed = self.done_points - self.reused_points
        rate = computed / (now - self.t0) if now > self.t0 and computed else math.nan
        left = self.points - self.done_points
        eta = left / rate if rate > 0 else math.nan
        pct = 100.0 * self.done / self.total
        text = (
            f"{self.label}: {self.done}/{self.total} chunks ({pct:5.1f}%), "
            f"{rate:.3g} points/s, ETA {_duration(eta)}"
        )
        if self.tty:
            bar = "#" * int(pct // 5)
            sys.stderr.write(f"\r{self.label} [{bar:<20}] {text[len(self.label) + 2 :]}  ")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        elif now - self.last >= PROGRESS_INTERVAL_S and self.done < self.total:
            self.last = now
            print(text, file=sys.stderr, flush=True)


def estimate_procs(workers) -> int:
    """The processes a run-time estimate may count on (``workers``, at most the cores)."""
    try:
        return 1 if not workers else max(1, min(int(workers), os.cpu_count() or 1))
    except (TypeError, ValueError):
        return 1


def connect(scheduler):
    """A ``dask.distributed.Client`` for ``scheduler`` (an address or a Client).

    Raises :class:`InvalidParameter` (field ``scheduler``) for a malformed or unreachable
    address, before anything of the sweep is written.
    """
    try:
        from dask.distributed import Client
    except ImportError as exc:  # optional dependency
        raise InvalidParameter("scheduler", scheduler, f"needs dask.distributed ({exc})") from None
    if isinstance(scheduler, Client):
        return scheduler
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise InvalidParameter("scheduler", scheduler, "must be a scheduler address or a Client")
    try:
        from distributed.comm.addressing import parse_address, parse_host_port

        scheme, loc = parse_address(scheduler.strip())
        if scheme in ("tcp", "tls", "ucx", "ws", "wss"):
            parse_host_port(loc)
    except (ValueError, TypeError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise InvalidParameter("scheduler", scheduler, f"not a scheduler address: {msg}") from None
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT_S)
    except Exception as exc:  # whatever fails here, the scheduler is unusable
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise InvalidParameter("scheduler", scheduler, f"cannot connect: {msg}") from None


#: Seconds to wait for a Dask scheduler before refusing it.
SCHEDULER_TIMEOUT_S = 3
