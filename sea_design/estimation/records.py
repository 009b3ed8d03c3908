"""Measured bench data for parameter estimation: the two record types and their CSV reader.

Two formats, told apart by the header row (required; names are matched
case-insensitively, extra columns are ignored and reported):

* **A, time series** ``t,u,tau_k[,theta_m]``: time t (s, strictly increasing,
  uniformly sampled at the control rate), the motor torque command u as the
  controller issued it (N·m, held by the drive for one sample), the spring
  torque τ_k as the controller read it (N·m); optional ``theta_m``, the motor
  angle re the locked output (= the spring deflection, rad, joint side), which
  sets the scale k (see :mod:`sea_design.estimation.fit`). Output locked; any
  excitation. A closed-loop record of a known controller has the torque
  demand instead of (or with) u: ``t,tau_d,tau_k[,u][,theta_m]``
  (:data:`CLOSED_LOOP_COLUMNS`; fitted with the controller that ran).
* **B, frequency response** ``f_hz,mag_db,phase_deg``: τ_k/u open loop or
  τ_k/τ_d closed loop (then the controller must be known), at the sample
  instants (a stepped-sine measurement gives the discrete transfer at
  e^{j2πf/f_s}), f strictly increasing, phase in degrees (any unwrapping).

Blank lines and lines starting with ``#`` are skipped. Every error is an
:class:`~sea_design.errors.InvalidData` naming the file, the line and the column.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._inputs import MAX_DATA_BYTES, read_input_text
from .._validate import positive
from ..errors import InvalidData

__all__ = [
    "TIME_SERIES_COLUMNS",
    "CLOSED_LOOP_COLUMNS",
    "FREQUENCY_COLUMNS",
    "MIN_SAMPLES",
    "JITTER_MAX",
    "TimeSeriesRecord",
    "FrequencyRecord",
    "read_record",
]

#: Required columns of format A (``theta_m`` is optional).
TIME_SERIES_COLUMNS = ("t", "u", "tau_k")
#: Required columns of a closed-loop time series (format A with the torque demand
#: ``tau_d`` the controller ran on; ``u`` and ``theta_m`` are optional).
CLOSED_LOOP_COLUMNS = ("t", "tau_d", "tau_k")
#: Optional columns of a time series.
OPTIONAL_COLUMNS = ("u", "tau_d", "theta_m")
#: Required columns of format B.
FREQUENCY_COLUMNS = ("f_hz", "mag_db", "phase_deg")
#: Fewest samples of a time series (a few resonance periods at least).
MIN_SAMPLES = 50
#: Largest relative deviation of a sample interval from the median interval (the
#: model holds u for one uniform sample period).
JITTER_MAX = 0.01


def _floats(name: str, x: object) -> np.ndarray:
    a = np.array(x, dtype=float).ravel()
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise InvalidData(
            f"{name}[{int(bad[0])}] = {float(a[bad[0]])!r}: every value must be finite"
        )
    return a


@dataclass(frozen=True)
class TimeSeriesRecord:
    """A locked-output record (format A), sampled uniformly at the control rate.

    Parameters
    ----------
    t : array_like
        Sample times, s (strictly increasing, uniform within :data:`JITTER_MAX`).
    u : array_like or None
        Motor torque command u[n] as issued (held for one sample), N·m. May be
        None for a closed-loop record (then ``tau_d`` is required).
    tau_k : array_like
        Spring torque as read by the controller at t[n], N·m.
    theta_m : array_like, optional
        Motor angle re the locked output (spring deflection), rad, read with τ_k.
    source : str
        Where the data came from (a path), for messages.
    tau_d : array_like, optional
        Torque demand τ_d[n] the controller ran on (a closed-loop record), N·m.

    Attributes
    ----------
    rate_hz : float
        1 / median sample interval, Hz (snapped to a whole number of Hz within 1e-9).
    """

    t: np.ndarray
    u: np.ndarray | None
    tau_k: np.ndarray
    theta_m: np.ndarray | None = None
    source: str = ""
    tau_d: np.ndarray | None = None
    rate_hz: float = field(init=False)

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else ""
        if self.u is None and self.tau_d is None:
            raise InvalidData(
                f"{where}a time series needs the command u (t,u,tau_k) or, in closed loop, "
                "the torque demand tau_d (t,tau_d,tau_k)"
            )
        cols = {"t": self.t, "tau_k": self.tau_k}
        for name in OPTIONAL_COLUMNS:
            if getattr(self, name) is not None:
                cols[name] = getattr(self, name)
        arrays = {}
        for name, x in cols.items():
            try:
                arrays[name] = _floats(name, x)
            except InvalidData as exc:
                raise InvalidData(where + str(exc)) from None
        n = arrays["t"].size
        for name, a in arrays.items():
            if a.size != n:
                raise InvalidData(f"{where}{name} has {a.size} samples, t has {n}")
        if n < MIN_SAMPLES:
            raise InvalidData(f"{where}{n} samples: a time series needs at least {MIN_SAMPLES}")
        dt = np.diff(arrays["t"])
        bad = np.flatnonzero(dt <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            raise InvalidData(
                f"{where}t is not strictly increasing at sample {i} "
                f"(t = {float(arrays['t'][i])!r} after {float(arrays['t'][i - 1])!r})"
            )
        step = float(np.median(dt))
        jitter = float(np.max(np.abs(dt - step)) / step)
        if jitter > JITTER_MAX:
            i = int(np.argmax(np.abs(dt - step))) + 1
            raise InvalidData(
                f"{where}t is not uniformly sampled: the interval before sample {i} is "
                f"{dt[i - 1]:.6g} s against the median {step:.6g} s "
                f"({100 * jitter:.3g} % > {100 * JITTER_MAX:g} %; resample to the control rate)"
            )
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        rate = 1.0 / step
        if abs(rate - round(rate)) <= 1e-9 * rate:  # logged times carry rounding noise
            rate = float(round(rate))
        object.__setattr__(self, "rate_hz", rate)

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    @property
    def closed_loop(self) -> bool:
        """Whether the record has the torque demand ``tau_d`` (a closed-loop record)."""
        return self.tau_d is not None

    @property
    def duration_s(self) -> float:
        """Record length n / rate, s."""
        return self.n_samples / self.rate_hz


@dataclass(frozen=True)
class FrequencyRecord:
    """A measured frequency response (format B).

    Parameters
    ----------
    f_hz : array_like
        Frequencies, Hz (> 0, strictly increasing).
    response : array_like of complex
        The transfer at each frequency (τ_k/u, or τ_k/τ_d closed loop), –.
    source : str
    """

    f_hz: np.ndarray
    response: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        where = f"{self.source}: " if self.source else ""
        f = np.array(self.f_hz, dtype=float).ravel()
        h = np.array(self.response, dtype=complex).ravel()
        if f.size != h.size:
            raise InvalidData(f"{where}{f.size} frequencies but {h.size} responses")
        if f.size < 3:
            raise InvalidData(f"{where}{f.size} frequencies: a response needs at least 3")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(h))):
            raise InvalidData(f"{where}every frequency and response must be finite")
        if np.any(h == 0):
            raise InvalidData(f"{where}a response of magnitude 0 (-inf dB) cannot be fitted")
        if f[0] <= 0:
            raise InvalidData(f"{where}f_hz must be > 0 (got {float(f[0])!r})")
        bad = np.flatnonzero(np.diff(f) <= 0)
        if bad.size:
            i = int(bad[0]) + 1
            raise InvalidData(
                f"{where}f_hz is not strictly increasing at point {i} ({float(f[i])!r})"
            )
        object.__setattr__(self, "f_hz", f)
        object.__setattr__(self, "response", h)

    @classmethod
    def from_bode(
        cls, f_hz: object, mag_db: object, phase_deg: object, source: str = ""
    ) -> FrequencyRecord:
        """From magnitude (dB) and phase (degrees)."""
        m = np.asarray(mag_db, dtype=float)
        p = np.asarray(phase_deg, dtype=float)
        return cls(
            np.asarray(f_hz, dtype=float), 10.0 ** (m / 20.0) * np.exp(1j * np.radians(p)), source
        )

    @property
    def omega(self) -> np.ndarray:
        """2π f, rad/s."""
        return 2.0 * math.pi * self.f_hz

    def check_below_nyquist(self, rate_hz: float) -> None:
        """Raise unless every frequency is below the Nyquist frequency of ``rate_hz``."""
        nyq = 0.5 * positive("rate_hz", rate_hz)
        if self.f_hz[-1] >= nyq:
            raise InvalidData(
                f"{self.source + ': ' if self.source else ''}f_hz = {self.f_hz[-1]:g} Hz is not "
                f"below the Nyquist frequency {nyq:g} Hz of the {rate_hz:g} Hz control rate"
            )


def _header_kind(names: list[str]) -> str | None:
    if all(c in names for c in TIME_SERIES_COLUMNS) or all(c in names for c in CLOSED_LOOP_COLUMNS):
        return "time series"
    if all(c in names for c in FREQUENCY_COLUMNS):
        return "frequency response"
    return None


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_record(
    path: str | Path, *, closed_loop: bool = False
) -> tuple[TimeSeriesRecord | FrequencyRecord, tuple[str, ...]]:
    """Read a CSV of format A (time series) or B (frequency response), chosen by its header.

    Parameters
    ----------
    path : str or Path
    closed_loop : bool
        The record is to be fitted through its controller: a ``tau_d`` column
        is read. Otherwise it is read only when there is no ``u`` (a
        t,tau_d,tau_k record, which needs its controller) and ignored next to u
        (a t,u,tau_k record is fitted open loop).

    Returns
    -------
    record : TimeSeriesRecord or FrequencyRecord
    ignored : tuple of str
        Header columns that neither format uses (reported, not read).

    Raises
    ------
    InvalidData
        One line naming the problem: not a regular file (a FIFO, a device),
        over :data:`~sea_design._inputs.MAX_DATA_BYTES`, not UTF-8, not CSV
        (a field over the csv module's limit), no or an unknown header, a row of the
        wrong length, a cell that is not a number or is NaN/inf (with its line
        and column), non-monotonic or non-uniform time, too few rows.
    """
    name = str(path)
    # a regular file of at most MAX_DATA_BYTES (a FIFO or /dev/zero is refused unread)
    text = read_input_text(path, field="data", max_bytes=MAX_DATA_BYTES)
    rows: list[tuple[int, list[str]]] = []
    reader = csv.reader(text.splitlines())
    try:
        for lineno, row in enumerate(reader, start=1):
            cells = [c.strip() for c in row]
            if not any(cells) or cells[0].startswith("#"):
                continue
            rows.append((lineno, cells))
    except csv.Error as exc:  # a field over the csv module's limit, a stray quote, ...
        raise InvalidData(f"{name} line {reader.line_num}: not a CSV row ({exc})") from None
    del text
    if not rows:
        raise InvalidData(f"{name}: no header row and no data")
    head_line, header = rows[0]
    wanted = (
        "t,u,tau_k[,theta_m] (time series), t,tau_d,tau_k[,u][,theta_m] (closed-loop time "
        "series) or f_hz,mag_db,phase_deg (frequency response)"
    )
    if all(_is_number(c) for c in header if c):
        raise InvalidData(
            f"{name} line {head_line}: {','.join(header)!r} is data, not a header: "
            f"the first row must name the columns, {wanted}"
        )
    names = [c.lower() for c in header]
    dupes = sorted({c for c in names if names.count(c) > 1})
    if dupes:
        raise InvalidData(f"{name} line {head_line}: column {dupes[0]!r} appears twice")
    kind = _header_kind(names)
    if kind is None:
        raise InvalidData(
            f"{name} line {head_line}: header {','.join(header)!r} is not a known format: "
            f"use {wanted}"
        )
    read_td = closed_loop or "u" not in names
    used = (
        ("t", "tau_k")
        + tuple(c for c in OPTIONAL_COLUMNS if c in names and (c != "tau_d" or read_td))
        if kind == "time series"
        else FREQUENCY_COLUMNS
    )
    index = {c: names.index(c) for c in used}
    ignored = tuple(header[i] for i, c in enumerate(names) if c not in used)
    data = {c: np.empty(len(rows) - 1) for c in used}
    lines = np.array([lineno for lineno, _ in rows[1:]])
    for r, (lineno, cells) in enumerate(rows[1:]):
        if len(cells) != len(header):
            raise InvalidData(
                f"{name} line {lineno}: {len(cells)} values, the header has {len(header)} columns"
            )
        for c in used:
            cell = cells[index[c]]
            try:
                x = float(cell)
            except ValueError:
                raise InvalidData(
                    f"{name} line {lineno}: column {c} = {cell!r} is not a number"
                ) from None
            if not math.isfinite(x):
                raise InvalidData(
                    f"{name} line {lineno}: column {c} is {cell} (every value must be finite; "
                    f"remove or repair the row)"
                )
            data[c][r] = x
    col = "t" if kind == "time series" else "f_hz"
    bad = np.flatnonzero(np.diff(data[col]) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InvalidData(
            f"{name} line {lines[i]}: {col} = {float(data[col][i])!r} does not increase "
            f"(previous row {col} = {float(data[col][i - 1])!r}); {col} must be strictly increasing"
        )
    if kind == "time series":
        rec: TimeSeriesRecord | FrequencyRecord = TimeSeriesRecord(
            data["t"],
            data.get("u"),
            data["tau_k"],
            data.get("theta_m"),
            source=name,
            tau_d=data.get("tau_d"),
        )
    else:
        rec = FrequencyRecord.from_bode(
            data["f_hz"], data["mag_db"], data["phase_deg"], source=name
        )
    return rec, ignored
