"""Reference implementation of the exported C controller: one step for every realization.

:meth:`DiscreteController.step` performs exactly the arithmetic of
``PREFIX_step`` in the generated C (:mod:`sea_design.export.render`), in the
same order, so the two agree bit for bit when the C is compiled without fused
multiply-adds (``-ffp-contract=off``). Filters run in transposed direct form
II: y = b0 x + s0, then s_i = b_{i+1} x - a_{i+1} y + s_{i+1}.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .design import DiscreteControllerDesign

__all__ = ["DiscreteController", "GeneralDiscreteController", "df2t_update", "clip_with_antiwindup"]


def df2t_update(s: list[float], b: Sequence[float], a: Sequence[float], x: float, y: float) -> None:
    """Advance a transposed direct-form-II state after output y = b0 x + s0."""
    n = len(s)
    for i in range(n - 1):
        s[i] = b[i + 1] * x - a[i + 1] * y + s[i + 1]
    s[n - 1] = b[n] * x - a[n] * y


def clip_with_antiwindup(
    u: float,
    tau_r: float,
    e: float,
    v: float,
    y: float,
    tau_max: float | None,
    pd_s0: float,
    pd_b0: float,
    pd_inverse: float,
) -> tuple[float, float, float, float, bool]:
    """Clip the command at ±tau_max; when clipped, use the reference that gives exactly u.

    That reference (anti-windup) is what the DOB's input-side filter and the PD
    state then see. Returns (u, tau_r, e, v, saturated).
    """
    if tau_max is None:
        return u, tau_r, e, v, False
    if u > tau_max:
        u = tau_max
    elif u < -tau_max:
        u = -tau_max
    else:
        return u, tau_r, e, v, False
    tau_r = (u - pd_s0 + pd_b0 * y) * pd_inverse
    e = tau_r - y
    v = pd_b0 * e + pd_s0
    return u, tau_r, e, v, True


class DiscreteController:
    """The controller of a :class:`~sea_design.discrete.design.DiscreteControllerDesign`.

    Parameters
    ----------
    design : DiscreteControllerDesign

    Examples
    --------
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron()
    >>> des = sd.discretize(act, sd.tune_pd(act, 30.0, 1.0), 0.6, sd.DobFilter(10.0), 1000.0)
    >>> c = sd.DiscreteController(des)
    >>> c.step(10.0, 0.0)  # N·m desired, N·m measured -> motor command, clipped at tau_max
    225.0
    """

    def __init__(self, design: DiscreteControllerDesign) -> None:
        self.design = design
        nq, nh = design.q_order, design.qhinv_order
        self._qs = [(st.padded(nq).b, st.padded(nq).a) for st in design.q_stages]
        self._hs = [(st.padded(nh).b, st.padded(nh).a) for st in design.qhinv_stages]
        self.reset()

    def reset(self) -> None:
        """Zero all filter states (the state after ``PREFIX_init``)."""
        d = self.design
        self._q = [[0.0] * d.q_order for _ in self._qs]
        self._qh = [[0.0] * d.qhinv_order for _ in self._hs]
        self._pd = [0.0] * (len(d.pd_a) - 1)
        self._tau_r = 0.0
        self._dhat = 0.0
        self._saturated = False

    @property
    def state(self) -> dict[str, Any]:
        """A copy of the state: filter states (stages concatenated, as the C struct lays
        them out), last applied reference, dhat, saturation flag."""
        return {
            "qhinv": [v for s in self._qh for v in s],
            "q": [v for s in self._q for v in s],
            "pd": list(self._pd),
            "tau_r": self._tau_r,
            "dhat": self._dhat,
            "saturated": self._saturated,
        }

    def state_vector(self) -> np.ndarray:
        """The filter states as one vector (qhinv stages, q stages, pd: the C struct order)."""
        return np.array(
            [v for s in self._qh for v in s] + [v for s in self._q for v in s] + list(self._pd)
        )

    def set_state_vector(self, x: Sequence[float]) -> None:
        """Set the filter states from a vector in :meth:`state_vector` order."""
        x = [float(v) for v in x]
        nh, nq = self.design.qhinv_order, self.design.q_order
        if len(x) != nh * len(self._qh) + nq * len(self._q) + len(self._pd):
            raise ValueError("state vector of the wrong length")
        i = 0
        for s in self._qh:
            s[:] = x[i : i + nh]
            i += nh
        for s in self._q:
            s[:] = x[i : i + nq]
            i += nq
        self._pd[:] = x[i:]

    @property
    def dhat(self) -> float:
        """Disturbance estimate of the last step, N m."""
        return self._dhat

    @property
    def tau_r(self) -> float:
        """Torque reference applied in the last step (consistent with the command), N m."""
        return self._tau_r

    @property
    def saturated(self) -> bool:
        """Whether the last command was clipped at the torque limit."""
        return self._saturated

    def step(self, tau_desired: float, tau_measured: float) -> float:
        """One sample: desired and measured spring torque in, motor torque command out.

        Parameters
        ----------
        tau_desired : float
            tau_d, N m.
        tau_measured : float
            Measured spring torque, N m.

        Returns
        -------
        float
            Motor torque command u, N m, clipped at +-tau_max.
        """
        d = self.design
        td = float(tau_desired)
        y = float(tau_measured)
        # DOB output-side cascade Q H_n^-1 (its input is known: no loop)
        hx = []
        x = y
        for (b, _), s in zip(self._hs, self._qh):
            out = b[0] * x + s[0]
            hx.append((x, out))
            x = out
        f = x
        # the Q cascade's output for a zero input (its states through the feedthroughs)
        v = 0.0
        for (b, _), s in zip(self._qs, self._q):
            v = b[0] * v + s[0]
        # closed-form solution of tau_r = td - alpha (f - G0 tau_r - v)
        tau_r = (td - d.alpha * (f - v)) * d.loop_gain
        e = tau_r - y
        w = d.pd_b[0] * e + self._pd[0]
        u, tau_r, e, w, sat = clip_with_antiwindup(
            tau_r + w, tau_r, e, w, y, d.tau_max, self._pd[0], d.pd_b[0], d.pd_inverse
        )
        # Q cascade on the applied reference
        x = tau_r
        for (b, a), s in zip(self._qs, self._q):
            out = b[0] * x + s[0]
            df2t_update(s, b, a, x, out)
            x = out
        g = x
        for ((b, a), s), (xi, yi) in zip(zip(self._hs, self._qh), hx):
            df2t_update(s, b, a, xi, yi)
        df2t_update(self._pd, d.pd_b, d.pd_a, e, w)
        self._tau_r = tau_r
        self._dhat = f - g
        self._saturated = sat
        return u

    def run(self, tau_desired: Sequence[float], tau_measured: Sequence[float]) -> np.ndarray:
        """Open-loop: step through two equally long sequences, return the commands, N m."""
        return np.array([self.step(a, b) for a, b in zip(tau_desired, tau_measured, strict=True)])


#: The section realization runs the same step (0.1 name).
GeneralDiscreteController = DiscreteController
