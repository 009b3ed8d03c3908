"""The grey-box model the fit compares with measured data: the hardware's hold and delay.

The plant is eq. (1) with locked output, H(s) = k/(j_m s² + b_m s + k) from
motor torque to spring torque. On hardware the drive holds the command for a
sample (zero-order hold) and the spring torque the controller reads lags the
command by the total delay T_d = T_i + T_o. Both are in the one exact
discretization of the project, :func:`sea_design.model.sampled.zoh_plant`
(modified z-transform: whole samples plus a fractional remainder), so the
prediction is continuous and piecewise smooth in T_d — the delay is a
continuous fit parameter, not rounded to samples.

* time series (format A): τ̂_k[n] = P(z) u[n] from rest, plus a free response
  of P's modes (unknown initial state) and a constant (sensor offset), the
  last two solved linearly inside the fit;
* frequency response (format B): P(e^{jωT_s}) open loop, or the measured
  closed loop P K_r/(1 + P K_y) with the controller of a design.json read off
  the realization the C runs (:func:`sea_design.model.sampled.controller_state_space`);
* closed-loop time series (t, τ_d, τ_k): the same closed loop in the time
  domain (:meth:`ClosedLoopModel.time_response`: plant and controller in one
  exact discrete state space, driven by τ_d from rest — the output-error
  simulation), or its one-step predictor P(z) u with u the command the
  controller computed from τ_d and the measured τ_k (:func:`controller_command`,
  the exported controller stepped sample by sample).

Only T_d is observable in these data, not its split into T_i and T_o.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.signal import lfilter

from ..discrete.controller import DiscreteController
from ..discrete.design import DiscreteControllerDesign, discretize
from ..errors import InvalidData
from ..model.actuator import Actuator
from ..model.gains import DobFilter, PDGains
from ..model.sampled import (
    SampledLoop,
    StateSpace,
    _plant_state_space,
    controller_state_space,
    zoh_plant,
)

__all__ = [
    "torque_prediction",
    "free_response_basis",
    "open_loop_response",
    "ClosedLoopModel",
    "controller_command",
    "markov_parameters",
    "load_controller_design",
]


def _plant(jm: float, bm: float, k: float, delay: float, rate_hz: float):
    return zoh_plant(Actuator(jm, bm, k), rate_hz, delay)


def torque_prediction(
    jm: float, bm: float, k: float, delay: float, u: np.ndarray, rate_hz: float
) -> tuple[np.ndarray, np.ndarray]:
    """Spring torque read at the samples for the held command ``u``, from rest.

    Parameters
    ----------
    jm, bm, k : float
        kg·m², N·m·s/rad, N·m/rad.
    delay : float
        Total delay T_d from command to reading, s.
    u : ndarray
        Command u[n], N·m.
    rate_hz : float

    Returns
    -------
    tau_hat : ndarray
        τ̂_k[n], N·m.
    den : ndarray
        Denominator of P in powers of z⁻¹ (its modes span the free response).
    """
    p = _plant(jm, bm, k, delay, rate_hz)
    return lfilter(p.num, p.den, u), np.asarray(p.den)


def free_response_basis(den: np.ndarray, n: int) -> np.ndarray:
    """(n, 2) basis of the homogeneous solutions of ``den`` (an unknown initial state)."""
    imp = np.zeros((2, n))
    imp[0, 0] = imp[1, 1] = 1.0
    return lfilter([1.0], den, imp, axis=1).T


def open_loop_response(
    jm: float, bm: float, k: float, delay: float, omega: np.ndarray, rate_hz: float
) -> np.ndarray:
    """P(e^{jωT_s}) = τ_k read / u, the ZOH plant with the total delay (ω in rad/s)."""
    return _plant(jm, bm, k, delay, rate_hz).response(omega, rate_hz)


def controller_command(design: Any, tau_d: np.ndarray, tau_k: np.ndarray) -> np.ndarray:
    """The command u[n] the controller of ``design`` computes from τ_d[n] and the measured τ_k[n].

    :class:`~sea_design.discrete.DiscreteController` (the step of the generated C,
    clip at ``tau_max``, anti-windup and input guards included) from its reset
    state, stepped through the record: with a known controller the command that
    drove the plant follows from the two logged signals exactly.
    """
    return DiscreteController(design).run(np.asarray(tau_d).tolist(), np.asarray(tau_k).tolist())


def markov_parameters(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray, n: int):
    """h[0] = d, h[m] = c a^{m-1} b for m < n: shape (n, outputs, inputs).

    Blocks of √n: the columns a^j b (j < √n) and the rows c (a^√n)^i, one
    product per block — the impulse response of x⁺ = a x + b v, out = c x + d v
    without a Python loop over the samples.
    """
    nx, q, p = a.shape[0], b.shape[1], c.shape[0]
    out = np.empty((n, p, q))
    out[0] = d
    if n == 1:
        return out
    blk = max(8, math.isqrt(n - 1) + 1)
    cols = np.empty((blk, nx, q))
    x = b
    for j in range(blk):
        cols[j] = x
        x = a @ x
    apow = np.linalg.matrix_power(a, blk)
    nb = -(-(n - 1) // blk)
    rows = np.empty((nb, p, nx))
    r = c
    for i in range(nb):
        rows[i] = r
        r = r @ apow
    prod = rows.reshape(nb * p, nx) @ cols.transpose(1, 0, 2).reshape(nx, blk * q)
    h = prod.reshape(nb, p, blk, q).transpose(0, 2, 1, 3).reshape(nb * blk, p, q)
    out[1:] = h[: n - 1]
    return out


@dataclass
class ClosedLoopModel:
    """τ_k/τ_d measured in closed loop with a known discrete controller.

    The measured spring torque is the one the controller reads, so both the
    output and the feedback see the plant with the total delay:
    T = P K_r/(1 + P K_y) (u = K_r τ_d − K_y y, the realization of the C). With
    ``d_filter_hz`` the controller is re-discretized (:func:`sea_design.discretize`)
    with that D-filter cutoff, everything else as designed.

    Parameters
    ----------
    design : DiscreteControllerDesign
    """

    design: Any
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def rate_hz(self) -> float:
        return float(self.design.rate_hz)

    def _controller(self, d_filter_hz: float | None) -> StateSpace:
        key = None if d_filter_hz is None else float(d_filter_hz)
        if key not in self._cache:
            if len(self._cache) > 16:  # keep the nominal controller, drop refits
                self._cache = {None: self._cache[None]} if None in self._cache else {}
            design = self.design if key is None else _rediscretize(self.design, key)
            self._cache[key] = controller_state_space(design)
        return self._cache[key]

    def response(
        self,
        jm: float,
        bm: float,
        k: float,
        delay: float,
        omega: np.ndarray,
        d_filter_hz: float | None = None,
    ) -> np.ndarray:
        """T(e^{jωT_s}) for the true plant (jm, bm, k, delay) (ω in rad/s)."""
        p = _plant(jm, bm, k, delay, self.rate_hz)
        loop = SampledLoop(self.rate_hz, p, p, self._controller(d_filter_hz))
        return loop.torque_response(omega)

    def time_response(
        self,
        jm: float,
        bm: float,
        k: float,
        delay: float,
        tau_d: np.ndarray,
        d_filter_hz: float | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The closed loop in the time domain, from rest, driven by ``tau_d``.

        Plant (the ZOH plant with the total delay, :func:`~sea_design.model.sampled.zoh_plant`,
        in its transposed-direct-form realization) and controller (the realization the C
        runs, unsaturated) in one discrete state space,

            x_p⁺ = A_p x_p + B_p u,  y = C_p x_p + c (the reading the controller sees),
            x_c⁺ = A_k x_c + B_k (τ_d, y),  u = C_k x_c + D_k (τ_d, y),

        simulated exactly: its impulse response (:func:`markov_parameters`)
        convolved with the inputs (FFT). ``c`` is a sensor offset present from the
        first sample.

        Returns
        -------
        (tau_k, offset_response, u) : tuple of ndarray, or None
            The reading τ_k[n] for τ_d from rest; the reading for a unit sensor
            offset from n = 0 (τ_d = 0: the step response of the sensitivity);
            the controller's command for τ_d. None if the closed loop is unstable
            (spectral radius ≥ 1) at these parameters.
        """
        from scipy.signal import fftconvolve

        n = int(np.asarray(tau_d).size)
        p = _plant_state_space(_plant(jm, bm, k, delay, self.rate_hz))
        ctl = self._controller(d_filter_hz)
        bk0, bk1 = ctl.b[:, 0:1], ctl.b[:, 1:2]
        dk0, dk1 = ctl.d[:, 0:1], ctl.d[:, 1:2]
        a = np.block([[p.a + p.b @ dk1 @ p.c, p.b @ ctl.c], [bk1 @ p.c, ctl.a]])
        if not np.all(np.isfinite(a)) or np.max(np.abs(np.linalg.eigvals(a))) >= 1.0:
            return None
        b = np.block([[p.b @ dk0, p.b @ dk1], [bk0, bk1]])  # inputs (τ_d, sensor offset)
        c = np.block([[p.c, np.zeros((1, ctl.a.shape[0]))], [dk1 @ p.c, ctl.c]])  # (y, u)
        d = np.array([[0.0, 1.0], [dk0[0, 0], dk1[0, 0]]])
        h = markov_parameters(a, b, c, d, n)
        td = np.asarray(tau_d, dtype=float)
        y = fftconvolve(h[:, 0, 0], td)[:n]
        u = fftconvolve(h[:, 1, 0], td)[:n]
        return y, np.cumsum(h[:, 0, 1]), u

    def plant_from(self, t_meas: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Invert T = P K_r/(1 + P K_y) for P at the nominal controller (an initial guess)."""
        p = _plant(self.design.jm, self.design.bm, self.design.k, 0.0, self.rate_hz)
        kr, ky = SampledLoop(self.rate_hz, p, p, self._controller(None)).controller_response(omega)
        return t_meas / (kr - t_meas * ky)


def _rediscretize(design: Any, d_filter_hz: float):
    act = Actuator(design.jm, design.bm, design.k, tau_max=design.tau_max)
    if design.q_cutoff_hz is not None and design.realization == "direct":
        q: Any = DobFilter(design.q_cutoff_hz, design.q_damping)
    else:
        q = np.asarray(design.q_sos_continuous, dtype=float)
    return discretize(
        act,
        PDGains(design.kp, design.kd),
        design.alpha,
        q,
        design.rate_hz,
        d_filter_hz,
        realization=design.realization,
    )


def load_controller_design(path: str | Path):
    """The :class:`~sea_design.discrete.DiscreteControllerDesign` stored in a design.json.

    Reads the ``"discretization"`` entry of an export's design.json
    (``sea-design export``) or the ``"controller"`` entry of a
    ``sea-design design`` folder's design.json; a folder is searched for
    ``design.json`` and ``c/design.json``.

    Raises
    ------
    InvalidData
        Unreadable file, no controller entry, or a missing/ill-typed field (named).
    """
    p = Path(path)
    if p.is_dir():
        cands = [p / "design.json", p / "c" / "design.json"]
        p = next((c for c in cands if c.is_file()), cands[0])
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InvalidData(f"{path}: cannot read ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise InvalidData(f"{path}: not JSON ({exc})") from None
    entry = None
    if isinstance(doc, dict):
        entry = doc.get("discretization") or doc.get("controller")
    if not isinstance(entry, dict):
        raise InvalidData(
            f"{p}: no controller coefficients (a 'discretization' or 'controller' entry)"
        )
    try:
        design = DiscreteControllerDesign.from_dict(entry)
    except InvalidData as exc:
        raise InvalidData(f"{p}: {exc}", key=exc.key) from None
    if not (design.rate_hz > 0 and math.isfinite(design.rate_hz)):
        raise InvalidData(f"{p}: controller field 'rate_hz' = {design.rate_hz!r} must be > 0")
    return design
