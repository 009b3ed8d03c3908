"""The discretized controller of Fig. 2: every number the generated C needs, as data.

Structure (continuous time, C_ff = 1)::

    tau_r = tau_d - alpha * dhat                      (DOB gain alpha)
    dhat  = Q H_n^{-1} tau_meas - Q tau_r_applied     (disturbance observer)
    u     = tau_r + C (tau_r - tau_meas)              (PD with filtered D, plus feedforward)
    u_cmd = clip(u, -tau_max, tau_max)                (motor torque limit)

with C(s) = K_P + K_D s / (tau_f s + 1), tau_f = 1/(2 pi f_d), Q the DOB
filter and H_n = H_c at T = 0 (eq. 4 without delays, ideal PD). Q and
Q H_n^-1 are each a *cascade of filter stages* run in transposed direct
form II; one realization, two ways to fill it:

* ``"direct"``: Q of eq. (15) (a :class:`~sea_design.model.gains.DobFilter`)
  as one second-order stage, and Q H_n^-1 as *one* third-order proper stage
  (second order if K_D = 0), not an improper inverse times a filter;
* ``"sections"``: any Q given as continuous second-order sections (e.g. a
  synthesized Q) as a cascade of second-order stages, Q H_n^-1 paired into
  sections by :func:`~sea_design.discrete.sections.pair_sections` (a Q of
  high degree expanded into one polynomial in z would lose all accuracy).

Discretization: Tustin s = c (z - 1)/(z + 1) with ONE constant c for every
block, prewarped at the bandwidth f_bw of H_n (:func:`~.bilinear.tustin_constant`).
A common c keeps the algebraic relations between the blocks (e.g. Q H_n^-1
against Q) exact in the z domain.

Algebraic loop: the Tustin Q has the direct feedthrough G0 = prod_i b0_i
(= Q(s = c)); its output is g = G0 tau_r + g_free, g_free the cascade's
output for a zero input. Hence, exactly and without an added sample of delay,
tau_r = (tau_d - alpha (f - g_free)) / (1 - alpha G0), f the output of the
Q H_n^-1 cascade; the design is refused unless 1 - alpha G0 > 0.

Anti-windup: when u is clipped, the torque reference consistent with the
applied command, tau_ra = (u_cmd - s_c + c_b0 tau_meas)/(1 + c_b0), is what
the DOB's input-side cascade Q and the PD state see, so dhat does not wind up.
The step itself is :class:`~sea_design.discrete.controller.DiscreteController`
(and, operation by operation, the generated C).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import MISSING, asdict, dataclass, fields
from typing import Any, Literal

import numpy as np

from .._types import RealSequence
from .._units import TWO_PI
from .._validate import finite, in_range, positive
from ..errors import InvalidData, InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..model.transfer import measured_bandwidth
from .bilinear import (
    check_rate_rule,
    default_d_filter_hz,
    trim_leading_zeros,
    trimmed_polynomial,
    tustin,
    tustin_constant,
    tustin_delta,
)
from .control_handoff import ControllerTransfers, controller_transfers
from .passivity_layer import PassivityLayerDesign, layer_design
from .sections import butterworth_sos, check_q_sos, pair_sections, qhinv_factors, section_pole_hz
from .stage import FilterStage

__all__ = [
    "Realization",
    "FilterStage",
    "DiscreteControllerDesign",
    "GeneralDiscreteDesign",
    "discretize",
    "discretize_general",
    "COEFFICIENT_DESCRIPTIONS",
    "SOS_COEFFICIENT_DESCRIPTIONS",
    "INPUT_LIMIT_FACTOR",
    "INPUT_LIMIT_UNLIMITED",
    "FAULT_HOLD_S",
    "default_input_limit",
    "default_fault_hold_samples",
    "ControllerTransfers",
]

Realization = Literal["direct", "sections"]

#: Default range of valid inputs (tau_desired, tau_measured): this multiple of tau_max, N m.
INPUT_LIMIT_FACTOR = 10.0
#: ... and, without a torque limit, this absolute range, N m.
INPUT_LIMIT_UNLIMITED = 1e6
#: Default longest run of invalid inputs bridged by holding the last valid one, s.
FAULT_HOLD_S = 0.005

#: What each coefficient field of a :class:`DiscreteControllerDesign` is.
COEFFICIENT_DESCRIPTIONS: dict[str, str] = {
    "pd_b": "numerator of Tustin C(z) = K_P + K_D s/(tau_f s + 1), powers of z^-1",
    "pd_a": "denominator of Tustin C(z) (a[0] = 1), powers of z^-1",
    "q_stages": "Tustin stages of Q (input: applied torque reference), each (b, a) in powers "
    "of z^-1 with a[0] = 1, run first to last",
    "qhinv_stages": "Tustin stages of Q H_n^-1 (input: measured torque), each (b, a)",
    "q_feedthrough": "G0 = product of the b[0] of the Q stages (= Q(s = c)): direct feedthrough",
    "loop_gain": "1/(1 - alpha G0): closed-form solution of the DOB algebraic loop",
    "pd_inverse": "1/(1 + pd_b[0]): torque reference consistent with a saturated command",
    "pd_delta_b": "numerator of C in the increment operator d = z - 1 (powers of d^-1): "
    "what the step runs",
    "pd_delta_a": "denominator of C in d = z - 1 (a[0] = 1)",
}
#: The same table (the section realization has no other coefficients).
SOS_COEFFICIENT_DESCRIPTIONS = COEFFICIENT_DESCRIPTIONS

Section = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class DiscreteControllerDesign:
    """The discretized controller of Fig. 2: every number the C code needs.

    Attributes
    ----------
    rate_hz : float
        Controller sample rate f_s, Hz.
    kp, kd : float
        PD gains K_P (-) and K_D (s).
    d_filter_hz : float
        Cutoff of the first-order D filter, Hz (tau_f = 1/(2 pi f_d)).
    alpha : float
        DOB gain in [0, 1] (multiplies Q).
    q_cutoff_hz, q_damping : float or None
        Q of eq. (15): omega_q/2pi (Hz) and zeta_q; None for a general Q.
    q_dc : float
        Q(0) of the continuous Q (-).
    realization : {"direct", "sections"}
        How Q and Q H_n^-1 are split into stages (see the module docstring).
    tau_max : float or None
        Motor torque limit, N m (None: no saturation).
    bandwidth_hz : float
        -3 dB bandwidth of the nominal model H_n, Hz.
    prewarp_hz : float
        Tustin prewarping frequency (= bandwidth_hz), Hz.
    tustin_c : float
        c in s = c (z - 1)/(z + 1), 1/s.
    jm, bm, k : float
        Actuator parameters of H_n (kg m^2, N m s/rad, N m/rad).
    pd_b, pd_a : tuple of float
        Tustin PD, see :data:`COEFFICIENT_DESCRIPTIONS`.
    q_stages, qhinv_stages : tuple of FilterStage
        The cascades of Q and of Q H_n^-1, run first to last.
    q_feedthrough, loop_gain, pd_inverse : float
        See :data:`COEFFICIENT_DESCRIPTIONS`.
    pd_delta_b, pd_delta_a : tuple of float
        The PD in the increment operator (what the step runs).
    input_limit : float
        Inputs beyond +-input_limit (N m), NaN and +-inf are invalid: the step
        holds the last valid value and reports a fault (docs/c_export.md).
    fault_hold_samples : int
        Longest run of samples with an invalid input that is bridged by
        holding; one more latches the fault (command 0 until reset).
    passivity_layer : PassivityLayerDesign or None
        The runtime passivity layer of ``step_pc`` (docs/passivity_layer.md).
    """

    rate_hz: float
    kp: float
    kd: float
    d_filter_hz: float
    alpha: float
    q_cutoff_hz: float | None
    q_damping: float | None
    q_dc: float
    realization: Realization
    tau_max: float | None
    bandwidth_hz: float
    prewarp_hz: float
    tustin_c: float
    jm: float
    bm: float
    k: float
    pd_b: tuple[float, ...]
    pd_a: tuple[float, ...]
    q_stages: tuple[FilterStage, ...]
    qhinv_stages: tuple[FilterStage, ...]
    q_feedthrough: float
    loop_gain: float
    pd_inverse: float
    pd_delta_b: tuple[float, ...] = ()
    pd_delta_a: tuple[float, ...] = ()
    input_limit: float = INPUT_LIMIT_UNLIMITED
    fault_hold_samples: int = 5
    passivity_layer: Any = None

    # -- derived ----------------------------------------------------------------------
    @property
    def period_s(self) -> float:
        """Sample period T = 1/f_s, s."""
        return 1.0 / self.rate_hz

    @property
    def d_filter_tau(self) -> float:
        """D-filter time constant tau_f, s."""
        return 1.0 / (TWO_PI * self.d_filter_hz)

    @property
    def descriptions(self) -> dict[str, str]:
        """What each coefficient is (:data:`COEFFICIENT_DESCRIPTIONS`)."""
        return dict(COEFFICIENT_DESCRIPTIONS)

    @property
    def q_order(self) -> int:
        """States per Q stage (the largest stage order)."""
        return max(s.order for s in self.q_stages)

    @property
    def qhinv_order(self) -> int:
        """States per Q H_n^-1 stage (the largest stage order)."""
        return max(s.order for s in self.qhinv_stages)

    def _single(self, name: str) -> FilterStage:
        stages = getattr(self, name)
        if len(stages) != 1:
            raise AttributeError(f"{name} has {len(stages)} stages: use {name}[i].b / .a")
        return stages[0]

    # the direct realization's single stages, by their 0.1 names
    @property
    def q_b(self) -> tuple[float, ...]:
        """Numerator of the single Q stage (direct realization)."""
        return self._single("q_stages").b

    @property
    def q_a(self) -> tuple[float, ...]:
        """Denominator of the single Q stage (direct realization)."""
        return self._single("q_stages").a

    @property
    def qhinv_b(self) -> tuple[float, ...]:
        """Numerator of the single Q H_n^-1 stage (direct realization)."""
        return self._single("qhinv_stages").b

    @property
    def qhinv_a(self) -> tuple[float, ...]:
        """Denominator of the single Q H_n^-1 stage (direct realization)."""
        return self._single("qhinv_stages").a

    # the section realization as rows, by their 0.1 names
    @property
    def q_sections(self) -> tuple[Section, ...]:
        """Q stages as rows (b0, b1, b2, 1, a1, a2) (stages of order <= 2)."""
        return _rows(self.q_stages)

    @property
    def qhinv_sections(self) -> tuple[Section, ...]:
        """Q H_n^-1 stages as rows (b0, b1, b2, 1, a1, a2) (stages of order <= 2)."""
        return _rows(self.qhinv_stages)

    @property
    def q_sos_continuous(self) -> tuple[Section, ...]:
        """Continuous Q sections [b0, b1, b2, a0, a1, a2] (s in rad/s)."""
        return _continuous_rows(self.q_stages)

    @property
    def qhinv_sos_continuous(self) -> tuple[Section, ...]:
        """Continuous Q H_n^-1 sections [b0, b1, b2, a0, a1, a2]."""
        return _continuous_rows(self.qhinv_stages)

    def q_response(self, omega: np.ndarray | float) -> np.ndarray:
        """Continuous Q(jω) of the stages (ω in rad/s)."""
        s = 1j * np.atleast_1d(np.asarray(omega, dtype=float))
        h = np.ones_like(s)
        for st in self.q_stages:
            h = h * np.polyval(st.num_s, s) / np.polyval(st.den_s, s)
        return h

    def to_control(self) -> ControllerTransfers:
        """The controller (below the torque limit) as python-control transfer functions in z.

        See :func:`~sea_design.discrete.control_handoff.controller_transfers`.

        Examples
        --------
        >>> import sea_design as sd
        >>> act = sd.Actuator.symbitron()
        >>> des = sd.discretize(act, sd.tune_pd(act, 30.0, 1.0), 0.6, sd.DobFilter(10.0), 1000.0)
        >>> tf = des.to_control()
        >>> tf.dt, tf.controller.ninputs, tf.controller.noutputs
        (0.001, 2, 1)
        >>> round(float(tf.reference.dcgain() + tf.measured.dcgain()), 6)  # no DC error
        1.0
        """
        return controller_transfers(self)

    def coefficients(self) -> dict[str, Any]:
        """The coefficient fields by name (see :data:`COEFFICIENT_DESCRIPTIONS`)."""
        return {name: getattr(self, name) for name in COEFFICIENT_DESCRIPTIONS}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DiscreteControllerDesign:
        """The inverse of :meth:`to_dict` (a design.json entry); other keys are ignored.

        Raises
        ------
        InvalidData
            A field is missing or malformed (named in the message and as ``key``).
        """
        kw: dict[str, Any] = {}
        for f in fields(cls):
            if f.name not in d:
                if f.default is not MISSING:
                    continue  # written by a version without it: its default
                raise InvalidData(f"controller entry lacks the field {f.name!r}", key=f.name)
            v = d[f.name]
            try:
                if f.name in ("q_stages", "qhinv_stages"):
                    v = tuple(FilterStage.from_dict(s) for s in v)
                elif f.name in ("pd_b", "pd_a", "pd_delta_b", "pd_delta_a"):
                    v = tuple(float(x) for x in v)
                elif f.name == "realization":
                    v = str(v)
                elif f.name == "fault_hold_samples":
                    v = int(v)
                elif f.name == "passivity_layer":
                    if v is not None:
                        v = PassivityLayerDesign.from_dict(v)
                elif v is not None:
                    v = float(v)
            except (TypeError, ValueError, KeyError, AttributeError):
                raise InvalidData(f"controller field {f.name!r} is malformed", key=f.name) from None
            kw[f.name] = v
        return cls(**kw)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: every field, the stages as lists, the 0.1 names where they apply."""
        d = asdict(self)
        d["pd_b"], d["pd_a"] = list(self.pd_b), list(self.pd_a)
        d["pd_delta_b"], d["pd_delta_a"] = list(self.pd_delta_b), list(self.pd_delta_a)
        d["passivity_layer"] = (
            None if self.passivity_layer is None else self.passivity_layer.to_dict()
        )
        d["q_stages"] = [s.to_dict() for s in self.q_stages]
        d["qhinv_stages"] = [s.to_dict() for s in self.qhinv_stages]
        if self.realization == "direct":
            d.update(
                q_b=list(self.q_b),
                q_a=list(self.q_a),
                qhinv_b=list(self.qhinv_b),
                qhinv_a=list(self.qhinv_a),
            )
        else:
            d.update(
                q_sections=[list(r) for r in self.q_sections],
                qhinv_sections=[list(r) for r in self.qhinv_sections],
            )
        d["descriptions"] = dict(COEFFICIENT_DESCRIPTIONS)
        return d


#: The section realization is the same class (0.1 name).
GeneralDiscreteDesign = DiscreteControllerDesign


def _rows(stages: Sequence[FilterStage]) -> tuple[Section, ...]:
    out = []
    for s in stages:
        if s.order > 2:
            raise AttributeError(f"a stage of order {s.order} is not a second-order section")
        p = s.padded(2)
        out.append((p.b[0], p.b[1], p.b[2], 1.0, p.a[1], p.a[2]))
    return tuple(out)


def _continuous_rows(stages: Sequence[FilterStage]) -> tuple[Section, ...]:
    out: list[Section] = []
    for s in stages:
        if len(s.den_s) > 3 or len(s.num_s) > 3:
            raise AttributeError("a stage of order > 2 is not a second-order section")
        b0, b1, b2 = (0.0,) * (3 - len(s.num_s)) + s.num_s
        a0, a1, a2 = (0.0,) * (3 - len(s.den_s)) + s.den_s
        out.append((b0, b1, b2, a0, a1, a2))
    return tuple(out)


def _floats(v: Sequence[float] | np.ndarray) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


def _stage(num: RealSequence, den: RealSequence, c: float) -> FilterStage:
    num_t = trimmed_polynomial(num)
    den_t = trim_leading_zeros(den)
    b, a = tustin(num_t, den_t, c)
    db, da = tustin_delta(num_t, den_t, c)
    db[0] = b[0]  # one feedthrough (it enters G0 and the anti-windup)
    return FilterStage(
        _floats(b), _floats(a), _floats(num_t), _floats(den_t), _floats(db), _floats(da)
    )


def default_input_limit(tau_max: float | None) -> float:
    """:data:`INPUT_LIMIT_FACTOR` x tau_max, or :data:`INPUT_LIMIT_UNLIMITED` without one (N m)."""
    return INPUT_LIMIT_UNLIMITED if tau_max is None else INPUT_LIMIT_FACTOR * float(tau_max)


def default_fault_hold_samples(rate_hz: float) -> int:
    """Samples in :data:`FAULT_HOLD_S` (at least 1)."""
    return max(1, math.ceil(FAULT_HOLD_S * rate_hz - 1e-9))


def _stages(rows: np.ndarray, c: float, order: int) -> tuple[FilterStage, ...]:
    """Tustin of each continuous section row, padded to ``order`` states."""
    return tuple(_stage(r[:3], r[3:], c).padded(order) for r in rows)


def _bandwidth_hz(actuator: Actuator, gains: Gains) -> float:
    """-3 dB bandwidth of H_n (eq. 4, T = 0, ideal PD), Hz."""
    return measured_bandwidth(actuator, gains.kp, gains.kd) / TWO_PI


def discretize(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter | Sequence[Sequence[float]] | np.ndarray,
    rate_hz: float,
    d_filter_hz: float | None = None,
    *,
    realization: Realization | None = None,
    input_limit: float | None = None,
    fault_hold_samples: int | None = None,
    passivity_layer: Any = None,
) -> DiscreteControllerDesign:
    """Discretize the controller of Fig. 2 by Tustin at ``rate_hz``.

    Parameters
    ----------
    actuator : Actuator
        Supplies j_m, b_m, k of H_n and the torque limit (delays are not part of
        the controller).
    gains : Gains
        K_P, K_D (e.g. a :class:`~sea_design.tuning.PDDesign`).
    alpha : float
        DOB gain in [0, 1]; the DOB uses alpha Q.
    q : DobFilter or array_like, shape (n, 6)
        Q of eq. (15), or Q as continuous sections [b0, b1, b2, a0, a1, a2]
        (s in rad/s), e.g. :meth:`sea_design.synthesis.QSynthesis.q_sos`;
        relative degree >= 2, stable sections.
    rate_hz : float
        Sample rate, Hz; must be >= 10 f_bw (f_bw: bandwidth of H_n).
    d_filter_hz : float, optional
        D-filter cutoff, Hz, in (0, rate/2). Default: ``gains.d_filter_tau``
        if set, else :func:`~.bilinear.default_d_filter_hz`.
    realization : {"direct", "sections"}, optional
        Default ``"direct"`` for a :class:`DobFilter`, ``"sections"`` for
        sections (which cannot be realized directly).
    input_limit : float, optional
        Valid inputs lie in [-input_limit, input_limit], N m (default
        :func:`default_input_limit`).
    fault_hold_samples : int, optional
        Invalid samples bridged by holding (default :func:`default_fault_hold_samples`).
    passivity_layer : PassivityLayer or PassivityLayerDesign, optional
        Parameters of the runtime passivity layer (``step_pc``); None: no layer.

    Returns
    -------
    DiscreteControllerDesign

    Raises
    ------
    InvalidParameter
        Bad alpha, gains, sections, a rate below the rule, a filter cutoff or a
        pole of Q at or above Nyquist, or 1 - alpha G0 <= 0.

    Examples
    --------
    >>> import sea_design as sd
    >>> act = sd.Actuator.symbitron()
    >>> d = sd.tune_pd(act, 30.0, 1.0)
    >>> des = sd.discretize(act, d, 0.6, sd.DobFilter(10.0), 1000.0)
    >>> des.rate_hz, des.d_filter_hz, des.alpha
    (1000.0, 250.0, 0.6)
    """
    alpha = in_range("alpha", alpha, 0.0, 1.0)
    rate_hz = positive("rate_hz", rate_hz)
    kp, kd = finite("kp", gains.kp), finite("kd", gains.kd)
    if kp <= -1.0 or kd < 0.0:
        raise InvalidParameter("gains", (kp, kd), "need K_P > -1 and K_D >= 0")
    q_cutoff: float | None = None
    q_damping: float | None = None
    if isinstance(q, DobFilter):
        sos = butterworth_sos(q)
        q_cutoff, q_damping = q.cutoff_hz, q.damping
        realization = realization or "direct"
    else:
        sos = check_q_sos(np.asarray(q, dtype=float))
        realization = realization or "sections"
    if realization not in ("direct", "sections"):
        raise InvalidParameter("realization", realization, "must be 'direct' or 'sections'")
    if realization == "direct" and sos.shape[0] != 1:
        raise InvalidParameter(
            "realization",
            realization,
            f"a Q of {sos.shape[0]} sections needs realization='sections'",
        )
    f_bw = _bandwidth_hz(actuator, gains)
    check_rate_rule(rate_hz, f_bw)
    nyquist = 0.5 * rate_hz
    if d_filter_hz is None:
        tau_f = float(gains.d_filter_tau)
        d_filter_hz = 1.0 / (TWO_PI * tau_f) if tau_f > 0 else default_d_filter_hz(f_bw, rate_hz)
    d_filter_hz = positive("d_filter_hz", d_filter_hz)
    if d_filter_hz >= nyquist:
        raise InvalidParameter("d_filter_hz", d_filter_hz, f"must be below Nyquist {nyquist:g} Hz")
    for row in sos:
        f_pole = section_pole_hz(row)
        if f_pole >= nyquist:
            what = "q_cutoff_hz" if q_cutoff is not None else "q_sos"
            raise InvalidParameter(
                what,
                q_cutoff if q_cutoff is not None else f_pole,
                f"a pole of Q at {f_pole:.6g} Hz is not below Nyquist "
                f"{nyquist:g} Hz (raise the rate)",
            )

    c = tustin_constant(f_bw, rate_hz)
    tau_f = 1.0 / (TWO_PI * d_filter_hz)
    # C(s) = (K_P (tau_f s + 1) + K_D s) / (tau_f s + 1)
    pd_b, pd_a = tustin([kp * tau_f + kd, kp], [tau_f, 1.0], c)
    hn_num, hn_den = qhinv_factors(actuator, gains)
    if realization == "direct":
        ((b0, b1, b2, a0, a1, a2),) = sos
        q_stages: tuple[FilterStage, ...] = (_stage([b0, b1, b2], [a0, a1, a2], c),)
        # Q H_n^-1 = q0 (jm s^2 + (bm + k Kd) s + k(1+Kp)) / ((s^2 + q1 s + q0)(k Kd s + k(1+Kp))),
        # divided through by k so that the coefficients stay O(1)
        qhinv_stages: tuple[FilterStage, ...] = (
            _stage(np.polymul([b0, b1, b2], hn_num), np.polymul([a0, a1, a2], hn_den), c),
        )
    else:
        q_cont = pair_sections([r[:3] for r in sos], [r[3:] for r in sos])
        qh_cont = pair_sections([r[:3] for r in sos] + [hn_num], [r[3:] for r in sos] + [hn_den])
        q_stages, qhinv_stages = _stages(q_cont, c, 2), _stages(qh_cont, c, 2)
    g0 = 1.0
    for st in q_stages:
        g0 *= st.b[0]
    if not 1.0 - alpha * g0 > 1e-9:
        raise InvalidParameter(
            "alpha",
            alpha,
            f"1 - alpha G0 = {1.0 - alpha * g0:.3g} <= 0: "
            f"the DOB algebraic loop is ill-posed (G0 = Q(c) = {g0:.6g})",
        )
    q_dc = float(np.prod([r[2] / r[5] for r in sos]))
    pd_db, pd_da = tustin_delta([kp * tau_f + kd, kp], [tau_f, 1.0], c)
    pd_db[0] = pd_b[0]
    lim = default_input_limit(actuator.tau_max) if input_limit is None else input_limit
    lim = positive("input_limit", lim)
    if actuator.tau_max is not None and lim < actuator.tau_max:
        raise InvalidParameter("input_limit", lim, f"must be >= tau_max = {actuator.tau_max:g}")
    hold = default_fault_hold_samples(rate_hz) if fault_hold_samples is None else fault_hold_samples
    if isinstance(hold, bool) or not isinstance(hold, (int, np.integer)) or not 0 <= hold <= 2**30:
        raise InvalidParameter("fault_hold_samples", hold, "must be an integer in [0, 2^30]")
    layer = None
    if passivity_layer is not None:
        layer = layer_design(passivity_layer, actuator, rate_hz)
    return DiscreteControllerDesign(
        rate_hz=rate_hz,
        kp=kp,
        kd=kd,
        d_filter_hz=float(d_filter_hz),
        alpha=alpha,
        q_cutoff_hz=q_cutoff,
        q_damping=q_damping,
        q_dc=q_dc,
        realization=realization,
        tau_max=actuator.tau_max,
        bandwidth_hz=f_bw,
        prewarp_hz=f_bw,
        tustin_c=c,
        jm=actuator.jm,
        bm=actuator.bm,
        k=actuator.k,
        pd_b=_floats(pd_b),
        pd_a=_floats(pd_a),
        q_stages=q_stages,
        qhinv_stages=qhinv_stages,
        q_feedthrough=g0,
        loop_gain=1.0 / (1.0 - alpha * g0),
        pd_inverse=1.0 / (1.0 + float(pd_b[0])),
        pd_delta_b=_floats(pd_db),
        pd_delta_a=_floats(pd_da),
        input_limit=lim,
        fault_hold_samples=int(hold),
        passivity_layer=layer,
    )


def discretize_general(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q_sos: np.ndarray,
    rate_hz: float,
    d_filter_hz: float | None = None,
) -> DiscreteControllerDesign:
    """:func:`discretize` with Q as sections (``realization="sections"``), the 0.1 name."""
    return discretize(actuator, gains, alpha, q_sos, rate_hz, d_filter_hz, realization="sections")
