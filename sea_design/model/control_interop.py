"""The loop that runs, as python-control objects (issue 21).

:func:`sampled_loop_control` hands the implemented torque loop of
:mod:`sea_design.model.sampled` — the exported controller on the exact ZOH
plant with the actuator's delays — to python-control, as discrete-time
systems with ``dt`` = 1/rate_hz:

* the plant seen by the controller, u[n] → τ_k(nT_s) (input delay T_i) and
  u[n] → y[n] = τ_k(nT_s − T_o) (T_i + T_o), each the exact ZOH transfer
  function of :func:`~sea_design.model.sampled.zoh_plant`: a whole-sample
  delay is z^-N, a fractional remainder is the modified z-transform (exact at
  the sample instants, not an approximation);
* the controller as the state space its step runs
  (:func:`~sea_design.model.sampled.controller_state_space`, read off the
  reference step, the realization of the generated C), inputs (τ_d, y), output u;
* the closed loop from τ_d to (τ_k, y, u), connected by ``control.interconnect``.

The closed loop is a ``control.StateSpace`` and stays one: it is not minimal
(the two plant realizations each carry the plant's modes; those of u → τ_k
are uncontrollable from τ_d and cancel in τ_k/τ_d), and multiplied out into
a transfer function (``control.ss2tf``) its clustered poles near z = 1 cost
accuracy at low frequency (the reason :class:`~sea_design.model.sampled.SampledLoop`
evaluates it pointwise). Its frequency response is exact to rounding.

Not here: the apparent impedance of the sampled loop. Its port is the
continuous load motion, and a single-rate discrete transfer function from a
sampled load velocity misses the aliasing that decides passivity
(docs/sampled_passivity.md); that is what the lifted certificate of
:mod:`sea_design.passivity.implemented` is for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .actuator import Actuator
from .sampled import ZTransfer, controller_state_space, sampled_loop

if TYPE_CHECKING:  # pragma: no cover
    from ..discrete.design import DiscreteControllerDesign

__all__ = ["SampledLoopControl", "sampled_loop_control", "ztransfer_to_control"]


def ztransfer_to_control(p: ZTransfer, dt: float, **kwargs: Any) -> Any:
    """A :class:`~sea_design.model.sampled.ZTransfer` (powers of z^-1) as a
    ``control.TransferFunction`` in z with sample time ``dt``.

    ``num`` and ``den`` are padded to one length, so that the same arrays are
    the coefficients in descending powers of z; extra keyword arguments (e.g.
    ``inputs``, ``outputs``, ``name``) go to ``control.tf``.
    """
    import control

    num, den = np.asarray(p.num, dtype=float), np.asarray(p.den, dtype=float)
    n = max(num.size, den.size)
    return control.tf(np.pad(num, (0, n - num.size)), np.pad(den, (0, n - den.size)), dt, **kwargs)


@dataclass(frozen=True)
class SampledLoopControl:
    """The implemented loop as python-control systems (all with ``dt`` = 1/rate_hz).

    Attributes
    ----------
    dt : float
        Sample period, s.
    plant_input : control.TransferFunction
        u → τ_k(nT_s), the true spring torque at the sample instants (input delay T_i).
    plant_measured : control.TransferFunction
        u → y, the torque the controller reads (T_i + T_o).
    controller : control.StateSpace
        Inputs (``tau_d``, ``tau_meas``), output ``u``: the unsaturated step.
    closed_loop : control.StateSpace
        Input ``tau_d``; outputs (``tau_k``, ``tau_meas``, ``u``).
    """

    dt: float
    plant_input: Any
    plant_measured: Any
    controller: Any
    closed_loop: Any

    @property
    def rate_hz(self) -> float:
        """Sample rate, Hz."""
        return 1.0 / self.dt

    @property
    def torque(self) -> Any:
        """τ_k/τ_d (the implemented torque transfer) as a SISO ``control.StateSpace``."""
        return self.closed_loop[0, 0]

    @property
    def measured(self) -> Any:
        """y/τ_d (what the controller reads) as a SISO ``control.StateSpace``."""
        return self.closed_loop[1, 0]

    @property
    def command(self) -> Any:
        """u/τ_d (the motor torque command) as a SISO ``control.StateSpace``."""
        return self.closed_loop[2, 0]


def sampled_loop_control(
    design: DiscreteControllerDesign, actuator: Actuator
) -> SampledLoopControl:
    """The implemented torque loop of ``design`` on ``actuator`` as python-control systems.

    The same loop as :func:`~sea_design.model.sampled.sampled_loop` (whose
    :meth:`~sea_design.model.sampled.SampledLoop.torque_response` it matches),
    below the torque limit.

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller (its rate is the loop's).
    actuator : Actuator
        The true plant: j_m, b_m, k and the delays T_i, T_o.

    Returns
    -------
    SampledLoopControl

    Examples
    --------
    >>> import control
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron()
    >>> des = sd.discretize(act, sd.tune_pd(act, 30.0, 1.0), 0.6, sd.DobFilter(10.0), 1000.0)
    >>> loop = sd.sampled_loop_control(des, act)
    >>> loop.dt, loop.closed_loop.output_labels
    (0.001, ['tau_k', 'tau_meas', 'u'])
    >>> round(float(loop.torque.dcgain()), 9), bool(max(abs(loop.closed_loop.poles())) < 1)
    (1.0, True)
    """
    import control

    loop = sampled_loop(design, actuator)
    dt = 1.0 / loop.rate_hz
    p_i = ztransfer_to_control(loop.plant_input, dt)
    p_y = ztransfer_to_control(loop.plant_measured, dt)
    k = controller_state_space(design)
    ctl = control.ss(
        k.a,
        k.b,
        k.c,
        k.d,
        dt,
        inputs=["tau_d", "tau_meas"],
        outputs=["u"],
        name="controller",
    )
    plant_i = control.tf2ss(p_i, inputs=["u"], outputs=["tau_k"], name="plant_input")
    plant_y = control.tf2ss(p_y, inputs=["u"], outputs=["tau_meas"], name="plant_measured")
    closed = control.interconnect(
        [ctl, plant_i, plant_y],
        inputs=["tau_d"],
        outputs=["tau_k", "tau_meas", "u"],
        name="sampled_loop",
    )
    return SampledLoopControl(
        dt=dt,
        plant_input=control.tf(p_i, inputs=["u"], outputs=["tau_k"], name="plant_input"),
        plant_measured=control.tf(p_y, inputs=["u"], outputs=["tau_meas"], name="plant_measured"),
        controller=ctl,
        closed_loop=closed,
    )
