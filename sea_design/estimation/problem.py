"""The least-squares problem of a fit: coordinates, residuals, Jacobian, the solver call.

Internal coordinates z: ln j_m, ln b_m, ln k, ln f_d (positive by
construction, relative steps), T_d in samples (bounded to [0, max delay]) and,
with Coulomb friction, τ_c and the initial state (spring torque and its rate)
in units of the record's scale (τ_c bounded below by 0). The residual of a
time series is output error with the nuisance (a constant per channel and,
for the linear model, the free response of an unknown initial state)
projected out linearly — variable projection: the nonlinear solver sees only
the physical parameters and the covariance of the projected residual is the
marginal one. With friction the free response is not linear in the initial
state (the friction sign depends on it), so the initial state is fitted
nonlinearly instead. A closed-loop time series simulated as output error
(driven by τ_d, :meth:`~sea_design.estimation.predict.ClosedLoopModel.time_response`)
projects out a constant and a sensor offset present from the first sample
(its response through the loop). The solver is ``scipy.optimize.least_squares``
(trust-region reflective, bounds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .friction import coulomb_torque_prediction
from .predict import ClosedLoopModel, free_response_basis, open_loop_response, torque_prediction
from .records import FrequencyRecord, TimeSeriesRecord

__all__ = [
    "LOG_PARAMETERS",
    "STATE_PARAMETERS",
    "ParameterSpace",
    "TimeSeriesResidual",
    "FrequencyResidual",
    "central_jacobian",
    "solve",
    "bounds",
]

#: Parameters fitted on a log scale (the others: the delay, in samples; τ_c and the
#: initial state of a friction fit, in units of :attr:`ParameterSpace.scale`).
LOG_PARAMETERS = ("jm", "bm", "k", "d_filter_hz")
#: Internal parameters of a friction fit: the initial spring torque (N·m) and its rate
#: (N·m/s), fitted with the physical parameters but not reported.
STATE_PARAMETERS = ("tau_k0", "tau_k0_rate")


@dataclass(frozen=True)
class ParameterSpace:
    """Map between the fitted coordinates z and the parameter values.

    Attributes
    ----------
    names : tuple of str
        Every parameter of the fit (fitted and fixed).
    free : tuple of str
        The fitted ones, in the order of z.
    fixed : dict
        name → value held fixed.
    rate : float
        Control rate, Hz (the delay's coordinate is T_d · rate).
    scale : dict
        name → unit of the coordinate of a linear parameter other than the
        delay (value = z · scale), e.g. τ_c in units of the command's RMS.
    """

    names: tuple[str, ...]
    free: tuple[str, ...]
    fixed: dict[str, float]
    rate: float
    scale: dict[str, float] = field(default_factory=dict)

    def _unit(self, n: str) -> float:
        return self.scale[n] if n in self.scale else 1.0 / self.rate

    def values(self, z: np.ndarray) -> dict[str, float]:
        v = dict(self.fixed)
        for n, zi in zip(self.free, z):
            v[n] = math.exp(zi) if n in LOG_PARAMETERS else float(zi) * self._unit(n)
        return v

    def coords(self, v: dict[str, float]) -> np.ndarray:
        return np.array(
            [math.log(v[n]) if n in LOG_PARAMETERS else v[n] / self._unit(n) for n in self.free]
        )

    def dvalue_dz(self, v: dict[str, float]) -> np.ndarray:
        """d value / d z of each free parameter (for the covariance in value units)."""
        return np.array([v[n] if n in LOG_PARAMETERS else self._unit(n) for n in self.free])


@dataclass
class TimeSeriesResidual:
    """Weighted output error of a time series, the nuisance projected out.

    ``n0`` leading samples are not fitted (they may see the command before
    the record started). With ``friction`` the prediction is the simulated
    Coulomb-friction model (:func:`~sea_design.estimation.friction.coulomb_torque_prediction`,
    parameters ``tau_c`` and the initial state :data:`STATE_PARAMETERS`) and
    only the constant per channel is projected out. With ``closed`` the
    prediction is the closed loop of that known controller driven by the
    record's τ_d from rest (output error), and a constant and the loop's
    response to a sensor offset are projected out per channel.
    """

    record: TimeSeriesRecord
    space: ParameterSpace
    n0: int
    weights: list[float]
    friction: bool = False
    closed: ClosedLoopModel | None = None
    channels: list[str] = field(default_factory=list)
    calls: int = 0

    def __post_init__(self) -> None:
        self.channels = ["tau_k"] + (["theta_m"] if self.record.theta_m is not None else [])

    @property
    def columns_per_channel(self) -> int:
        """Linear nuisance columns per channel: the offset (+ 2 initial-state modes; closed
        loop: + the response to a sensor offset)."""
        return 1 if self.friction else 2 if self.closed is not None else 3

    @property
    def nuisance(self) -> int:
        """Linear parameters projected out (offset [+ 2 initial-state modes] per channel)."""
        return self.columns_per_channel * len(self.channels)

    def predictions(self, z: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Model output per channel (fitted samples) and the nuisance columns."""
        self.calls += 1
        v = self.space.values(z)
        r = self.record
        m = r.n_samples - self.n0
        if self.friction:
            assert r.u is not None
            yhat = coulomb_torque_prediction(
                v["jm"],
                v["bm"],
                v["k"],
                v["tau_c"],
                v["delay"],
                r.u,
                r.rate_hz,
                v["tau_k0"],
                v["tau_k0_rate"],
                self.n0,
            )
            return [yhat if ch == "tau_k" else yhat / v["k"] for ch in self.channels], [np.ones(m)]
        if self.closed is not None:
            assert r.tau_d is not None
            out = self.closed.time_response(
                v["jm"], v["bm"], v["k"], v["delay"], r.tau_d, v.get("d_filter_hz")
            )
            if out is None:  # an unstable closed loop at this trial point: a far-off output
                scale = 1e6 * max(float(np.std(r.tau_k)), 1.0)
                yhat = scale * np.cos(np.pi * np.arange(r.n_samples))
                cols = [np.ones(m), np.linspace(0.0, 1.0, m)]
            else:
                yhat, sens = out[0], out[1]
                cols = [np.ones(m), sens[self.n0 :].copy()]
            return [
                (yhat if ch == "tau_k" else yhat / v["k"])[self.n0 :] for ch in self.channels
            ], cols
        assert r.u is not None
        yhat, den = torque_prediction(v["jm"], v["bm"], v["k"], v["delay"], r.u, r.rate_hz)
        modes = free_response_basis(den, r.n_samples)[self.n0 :]
        cols = [np.ones(m), modes[:, 0].copy(), modes[:, 1].copy()]
        return [(yhat if ch == "tau_k" else yhat / v["k"])[self.n0 :] for ch in self.channels], cols

    def _data(self, ch: str) -> np.ndarray:
        x = self.record.tau_k if ch == "tau_k" else self.record.theta_m
        assert x is not None
        return x[self.n0 :]

    def solve_linear(self, z: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
        """(model outputs, nuisance columns, coefficients: column × channel) at ``z``."""
        preds, cols = self.predictions(z)
        # normal equations of the nuisance columns by dot products: a LAPACK least
        # squares per call would cost more than the whole model evaluation
        gram = np.array([[a @ b for b in cols] for a in cols])
        errors = [self._data(ch) - p for ch, p in zip(self.channels, preds)]
        rhs = np.array([[c @ e0 for e0 in errors] for c in cols])
        try:
            beta = np.linalg.solve(gram, rhs)
        except np.linalg.LinAlgError:  # degenerate modes (e.g. a pole at 0): least squares
            beta = np.linalg.lstsq(gram, rhs, rcond=1e-13)[0]
        return preds, cols, beta

    def parts(self, z: np.ndarray) -> list[np.ndarray]:
        """Unweighted residual per channel (τ_k in N·m, θ_m in rad)."""
        preds, cols, beta = self.solve_linear(z)
        out = []
        for j, (ch, p) in enumerate(zip(self.channels, preds)):
            e = self._data(ch) - p
            for i, c in enumerate(cols):
                e = e - beta[i, j] * c
            out.append(e)
        return out

    def model(self, z: np.ndarray, beta: np.ndarray) -> np.ndarray:
        """Weighted model output of every channel, the nuisance coefficients held at ``beta``."""
        preds, cols = self.predictions(z)
        return np.concatenate(
            [
                w * (p + sum(beta[i, j] * c for i, c in enumerate(cols)))
                for j, (w, p) in enumerate(zip(self.weights, preds))
            ]
        )

    def nuisance_jacobian(self, z: np.ndarray) -> np.ndarray:
        """Weighted columns of the nuisance coefficients (block diagonal over the channels)."""
        cols = self.predictions(z)[1]
        m = cols[0].size
        nch = len(self.channels)
        out = np.zeros((m * nch, len(cols) * nch))
        for j, w in enumerate(self.weights):
            for i, c in enumerate(cols):
                out[j * m : (j + 1) * m, j * len(cols) + i] = w * c
        return out

    def __call__(self, z: np.ndarray) -> np.ndarray:
        return np.concatenate([w * p for w, p in zip(self.weights, self.parts(z))])


@dataclass
class FrequencyResidual:
    """log(H_model / H_measured) as (Re, Im) = (relative magnitude error, phase error in rad)."""

    record: FrequencyRecord
    space: ParameterSpace
    closed: ClosedLoopModel | None = None
    calls: int = 0

    @property
    def nuisance(self) -> int:
        return 0

    def model(self, v: dict[str, float]) -> np.ndarray:
        w = self.record.omega
        if self.closed is None:
            return open_loop_response(v["jm"], v["bm"], v["k"], v["delay"], w, self.space.rate)
        return self.closed.response(v["jm"], v["bm"], v["k"], v["delay"], w, v.get("d_filter_hz"))

    def __call__(self, z: np.ndarray) -> np.ndarray:
        self.calls += 1
        with np.errstate(all="ignore"):
            r = np.log(self.model(self.space.values(z)) / self.record.response)
        r = np.where(np.isfinite(r), r, 1e3)  # an unstable or degenerate trial point
        return np.concatenate([r.real, r.imag])


def central_jacobian(fun: Any, z: np.ndarray, space: ParameterSpace, lo: np.ndarray) -> np.ndarray:
    """Second-order finite differences of ``fun`` at ``z`` (for the covariance).

    Steps 1e-6 in the log coordinates, 1e-4 samples in the delay; central, or
    one-sided forward where the central stencil would leave the lower bound
    (a delay at 0).
    """
    cols = []
    f0 = None
    for i, name in enumerate(space.free):
        h = 1e-6 if name in LOG_PARAMETERS else 1e-4
        e = np.zeros_like(z)
        e[i] = h
        if z[i] - h >= lo[i]:
            cols.append((fun(z + e) - fun(z - e)) / (2.0 * h))
        else:
            f0 = fun(z) if f0 is None else f0
            cols.append((-3.0 * f0 + 4.0 * fun(z + e) - fun(z + 2.0 * e)) / (2.0 * h))
    return np.column_stack(cols)


def bounds(
    space: ParameterSpace, z0: np.ndarray, max_delay_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """Box of the solver: ±12 around the start in the log coordinates, the delay in [0, max].

    τ_c in [0, 100] and the initial state in ±10⁴ (units of :attr:`ParameterSpace.scale`).
    """
    lo, hi = z0 - 12.0, z0 + 12.0
    for i, n in enumerate(space.free):
        if n == "delay":
            lo[i], hi[i] = 0.0, max_delay_s * space.rate
        elif n == "tau_c":
            lo[i], hi[i] = 0.0, 100.0
        elif n in STATE_PARAMETERS:
            lo[i], hi[i] = -1e4, 1e4
    return lo, hi


def solve(fun: Any, z0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Any:
    """``scipy.optimize.least_squares`` (TRF, bounds, Jacobian scaling) from ``z0``."""
    from scipy.optimize import least_squares

    z0 = np.clip(z0, lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))
    return least_squares(
        fun, z0, bounds=(lo, hi), method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12
    )
