"""Reference implementation of the exported C controller: one step for every realization.

:meth:`DiscreteController.step` performs exactly the arithmetic of
``PREFIX_step`` in the generated C (:mod:`sea_design.export.render`), in the
same order, so the two agree bit for bit when the C is compiled without fused
multiply-adds (``-ffp-contract=off``) — in double precision, and with
``precision="float"`` (IEEE single arithmetic through ``numpy.float32``) also
for the float export. Filters run in the transposed direct form II of the
increment operator d = z − 1: y = b0 x + s0, then
s_i ← s_i + (b_{i+1} x − a_{i+1} y + s_{i+1}) (:func:`delta_update`).

Inputs are guarded (docs/c_export.md): a NaN, ±inf or a value beyond
±``input_limit`` is replaced by the last valid value of that input and
reported in :attr:`~DiscreteController.fault`; more than
``fault_hold_samples`` invalid samples in a row latch the fault, after which
the command is 0 and the state is frozen until :meth:`~DiscreteController.reset`.
A state that leaves the finite range (|sum| > :data:`STATE_LIMIT`) is zeroed
and latched the same way. :meth:`~DiscreteController.step_pc` adds the runtime
passivity layer (:mod:`sea_design.discrete.passivity_layer`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np

from ..errors import InvalidParameter
from .design import DiscreteControllerDesign
from .passivity_layer import LayerState

__all__ = [
    "DiscreteController",
    "GeneralDiscreteController",
    "delta_update",
    "clip_with_antiwindup",
    "FAULT_DESIRED",
    "FAULT_MEASURED",
    "FAULT_VELOCITY",
    "FAULT_LATCHED",
    "FAULT_NUMERIC",
    "FAULT_COUNT_MAX",
    "STATE_LIMIT",
]

#: fault bit: tau_desired of the last step was invalid (the held value was used)
FAULT_DESIRED = 1
#: fault bit: tau_measured of the last step was invalid
FAULT_MEASURED = 2
#: fault bit: omega_motor of the last ``step_pc`` was invalid
FAULT_VELOCITY = 4
#: fault bit (latched): more than fault_hold_samples invalid samples in a row
FAULT_LATCHED = 8
#: fault bit (latched): the state left the finite range and was zeroed
FAULT_NUMERIC = 16
#: the invalid-sample counter saturates here
FAULT_COUNT_MAX = 2**31 - 1
#: sum of |state| above which the state counts as numerically broken
STATE_LIMIT = 1e30

_STICKY = FAULT_LATCHED | FAULT_NUMERIC


def delta_update(s: list[Any], b: Sequence[Any], a: Sequence[Any], x: Any, y: Any) -> None:
    """Advance an increment-form transposed-direct-form-II state after y = b0 x + s0."""
    n = len(s)
    for i in range(n - 1):
        s[i] = s[i] + (b[i + 1] * x - a[i + 1] * y + s[i + 1])
    s[n - 1] = s[n - 1] + (b[n] * x - a[n] * y)


def clip_with_antiwindup(
    u: Any,
    tau_r: Any,
    e: Any,
    v: Any,
    y: Any,
    tau_max: Any,
    pd_s0: Any,
    pd_b0: Any,
    pd_inverse: Any,
    force: bool = False,
) -> tuple[Any, Any, Any, Any, bool]:
    """Clip the command at ±tau_max; when it was clipped (or ``force``: the passivity layer
    changed it), use the reference that gives exactly u.

    That reference (anti-windup) is what the DOB's input-side filter and the PD
    state then see. Returns (u, tau_r, e, v, saturated).
    """
    sat = False
    if tau_max is not None:
        if u > tau_max:
            u, sat = tau_max, True
        elif u < -tau_max:
            u, sat = -tau_max, True
    if sat or force:
        tau_r = (u - pd_s0 + pd_b0 * y) * pd_inverse
        e = tau_r - y
        v = pd_b0 * e + pd_s0
    return u, tau_r, e, v, sat


class DiscreteController:
    """The controller of a :class:`~sea_design.discrete.design.DiscreteControllerDesign`.

    Parameters
    ----------
    design : DiscreteControllerDesign
    precision : {"double", "float"}
        Scalar type of the arithmetic: Python floats, or ``numpy.float32`` (the
        float export, bit for bit).

    Examples
    --------
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron()
    >>> des = sd.discretize(act, sd.tune_pd(act, 30.0, 1.0), 0.6, sd.DobFilter(10.0), 1000.0)
    >>> c = sd.DiscreteController(des)
    >>> c.step(10.0, 0.0)  # N·m desired, N·m measured -> motor command, clipped at tau_max
    225.0
    """

    def __init__(
        self, design: DiscreteControllerDesign, precision: Literal["double", "float"] = "double"
    ) -> None:
        if precision not in ("double", "float"):
            raise ValueError("precision must be 'double' or 'float'")
        if not design.pd_delta_b or not all(st.delta_b for st in design.q_stages):
            raise ValueError("the design has no increment-form coefficients: use discretize()")
        self.design = design
        self.precision = precision
        r: Any = float if precision == "double" else np.float32
        self._r = r

        def conv(seq: Sequence[float]) -> tuple[Any, ...]:
            return tuple(r(v) for v in seq)

        nq, nh = design.q_order, design.qhinv_order
        self._qs = [
            (conv(st.padded(nq).delta_b), conv(st.padded(nq).delta_a)) for st in design.q_stages
        ]
        self._hs = [
            (conv(st.padded(nh).delta_b), conv(st.padded(nh).delta_a)) for st in design.qhinv_stages
        ]
        self._pdb, self._pda = conv(design.pd_delta_b), conv(design.pd_delta_a)
        self._alpha, self._loop_gain = r(design.alpha), r(design.loop_gain)
        self._pd_inverse = r(design.pd_inverse)
        self._tau_max = None if design.tau_max is None else r(design.tau_max)
        self._lim = r(design.input_limit)
        self._zero, self._one = r(0.0), r(1.0)
        lay = design.passivity_layer
        self._layer = None if lay is None else LayerState(lay, r)
        self._vlim = None if lay is None else r(lay.velocity_limit)
        self.reset()

    def reset(self) -> None:
        """Zero all states and clear every fault (the state after ``PREFIX_init``)."""
        d, z = self.design, self._zero
        self._q = [[z] * d.q_order for _ in self._qs]
        self._qh = [[z] * d.qhinv_order for _ in self._hs]
        self._pd = [z] * (len(d.pd_a) - 1)
        self._tau_r = self._dhat = z
        self._saturated = False
        self._td_held = self._y_held = self._w_held = z
        self._fault = 0
        self._fault_count = 0
        self._hold_count = 0
        if self._layer is not None:
            self._layer.reset()

    # -- state ------------------------------------------------------------------------
    @property
    def state(self) -> dict[str, Any]:
        """A copy of the state: filter states (stages concatenated, as the C struct lays
        them out), last applied reference, dhat, saturation flag, fault record and,
        with a passivity layer, its energies and estimate."""
        out: dict[str, Any] = {
            "qhinv": [float(v) for s in self._qh for v in s],
            "q": [float(v) for s in self._q for v in s],
            "pd": [float(v) for v in self._pd],
            "tau_r": float(self._tau_r),
            "dhat": float(self._dhat),
            "saturated": self._saturated,
            "fault": self._fault,
            "fault_count": self._fault_count,
            "tau_desired_held": float(self._td_held),
            "tau_measured_held": float(self._y_held),
        }
        if self._layer is not None:
            lay = self._layer
            out.update(
                energy=float(lay.energy),
                tank=float(lay.tank),
                attenuation=float(lay.attenuation),
                omega_load=float(lay.omega_load),
                omega_motor_held=float(self._w_held),
            )
        return out

    def state_vector(self) -> np.ndarray:
        """The filter states as one vector (qhinv stages, q stages, pd: the C struct order)."""
        return np.array(
            [float(v) for s in self._qh for v in s]
            + [float(v) for s in self._q for v in s]
            + [float(v) for v in self._pd]
        )

    def set_state_vector(self, x: Sequence[float]) -> None:
        """Set the filter states from a vector in :meth:`state_vector` order."""
        r = self._r
        vals = [r(float(v)) for v in x]
        nh, nq = self.design.qhinv_order, self.design.q_order
        if len(vals) != nh * len(self._qh) + nq * len(self._q) + len(self._pd):
            raise InvalidParameter("x", len(vals), "state vector of the wrong length")
        i = 0
        for s in self._qh:
            s[:] = vals[i : i + nh]
            i += nh
        for s in self._q:
            s[:] = vals[i : i + nq]
            i += nq
        self._pd[:] = vals[i:]

    @property
    def dhat(self) -> float:
        """Disturbance estimate of the last step, N m."""
        return float(self._dhat)

    @property
    def tau_r(self) -> float:
        """Torque reference applied in the last step (consistent with the command), N m."""
        return float(self._tau_r)

    @property
    def saturated(self) -> bool:
        """Whether the last command was clipped at the torque limit."""
        return self._saturated

    @property
    def fault(self) -> int:
        """Fault bits (``FAULT_*``): the last step's invalid inputs, plus the latched bits."""
        return self._fault

    @property
    def fault_count(self) -> int:
        """Samples with an invalid input since the last reset (saturating)."""
        return self._fault_count

    @property
    def latched(self) -> bool:
        """A latched fault: the command is 0 until :meth:`reset`."""
        return bool(self._fault & _STICKY)

    @property
    def passivity_layer(self) -> LayerState | None:
        """The layer's state (energy, tank, attenuation, omega_load), None without a layer."""
        return self._layer

    @property
    def uses_motor_velocity(self) -> bool:
        """Whether the bench should call :meth:`step_pc` (a passivity layer is configured)."""
        return self._layer is not None

    # -- step -------------------------------------------------------------------------
    def _input(self, x: Any) -> Any:
        if self._r is float:
            return float(x)
        with np.errstate(over="ignore", invalid="ignore"):
            return self._r(float(x))

    def _guard(self, td: Any, y: Any, w: Any = None) -> tuple[Any, Any, Any, bool]:
        lim, flags = self._lim, 0
        if not (td >= -lim and td <= lim):
            td, flags = self._td_held, flags | FAULT_DESIRED
        else:
            self._td_held = td
        if not (y >= -lim and y <= lim):
            y, flags = self._y_held, flags | FAULT_MEASURED
        else:
            self._y_held = y
        if w is not None and self._vlim is not None:
            vlim = self._vlim
            if not (w >= -vlim and w <= vlim):
                w, flags = self._w_held, flags | FAULT_VELOCITY
            else:
                self._w_held = w
        fault = self._fault & _STICKY
        if flags:
            if self._fault_count < FAULT_COUNT_MAX:
                self._fault_count += 1
            self._hold_count += 1
            if self._hold_count > self.design.fault_hold_samples:
                fault |= FAULT_LATCHED
        else:
            self._hold_count = 0
        self._fault = fault | flags
        return td, y, w, bool(fault)

    def _core(self, td: Any, y: Any, g: Any) -> Any:
        # DOB output-side cascade Q H_n^-1 (its input is known: no loop)
        hx = []
        x = y
        for (b, _), s in zip(self._hs, self._qh):
            out = b[0] * x + s[0]
            hx.append((x, out))
            x = out
        f = x
        # the Q cascade's output for a zero input (its states through the feedthroughs)
        v = self._zero
        for (b, _), s in zip(self._qs, self._q):
            v = b[0] * v + s[0]
        # closed-form solution of tau_r = td - alpha (f - G0 tau_r - v)
        tau_r = (td - self._alpha * (f - v)) * self._loop_gain
        e = tau_r - y
        w = self._pdb[0] * e + self._pd[0]
        u = tau_r + w
        modified = g > self._zero
        if modified:  # the passivity layer fades the command toward td
            u = td + (self._one - g) * (u - td)
        u, tau_r, e, w, sat = clip_with_antiwindup(
            u, tau_r, e, w, y, self._tau_max, self._pd[0], self._pdb[0], self._pd_inverse, modified
        )
        # Q cascade on the applied reference
        x = tau_r
        for (b, a), s in zip(self._qs, self._q):
            out = b[0] * x + s[0]
            delta_update(s, b, a, x, out)
            x = out
        g_out = x
        for ((b, a), s), (xi, yi) in zip(zip(self._hs, self._qh), hx):
            delta_update(s, b, a, xi, yi)
        delta_update(self._pd, self._pdb, self._pda, e, w)
        self._tau_r = tau_r
        self._dhat = f - g_out
        self._saturated = sat
        # finiteness: NaN and inf make the sum fail the comparison
        acc = self._zero
        for s in self._qh:
            for val in s:
                acc = acc + abs(val)
        for s in self._q:
            for val in s:
                acc = acc + abs(val)
        for val in self._pd:
            acc = acc + abs(val)
        acc = acc + abs(u) + abs(tau_r) + abs(self._dhat)
        if self._layer is not None:
            for val in self._layer.values():
                acc = acc + abs(val)
        if not (acc <= STATE_LIMIT):
            self._numeric_fault()
            return self._zero
        return u

    def _numeric_fault(self) -> None:
        z = self._zero
        for s in self._qh + self._q:
            s[:] = [z] * len(s)
        self._pd[:] = [z] * len(self._pd)
        self._tau_r = self._dhat = z
        self._saturated = False
        if self._layer is not None:
            self._layer.reset()
        self._fault |= FAULT_NUMERIC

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
            Motor torque command u, N m, clipped at +-tau_max (0 while a fault is latched).
        """
        td, y, _, latched = self._guard(self._input(tau_desired), self._input(tau_measured))
        if latched:
            return 0.0
        return float(self._core(td, y, self._zero))

    def step_pc(self, tau_desired: float, tau_measured: float, omega_motor: float) -> float:
        """One sample with the passivity layer: also the measured motor velocity, rad/s.

        ``omega_motor`` is seen with the same delay as ``tau_measured``. While
        the layer is inactive (its tank is not negative) the command equals
        :meth:`step`'s exactly.

        Raises
        ------
        ValueError
            The design has no passivity layer.
        """
        if self._layer is None:
            raise ValueError(
                "this design has no passivity layer (discretize(..., passivity_layer=))"
            )
        td, y, w, latched = self._guard(
            self._input(tau_desired), self._input(tau_measured), self._input(omega_motor)
        )
        if latched:
            return 0.0
        g = self._layer.observe(td, y, w)
        return float(self._core(td, y, g))

    def run(self, tau_desired: Sequence[float], tau_measured: Sequence[float]) -> np.ndarray:
        """Open-loop: step through two equally long sequences, return the commands, N m."""
        return np.array([self.step(a, b) for a, b in zip(tau_desired, tau_measured, strict=True)])


#: The section realization runs the same step (0.1 name).
GeneralDiscreteController = DiscreteController
