"""The implemented loop as a sampled-data port, in exact rational arithmetic.

A *sampled port* is a continuous plant with a port (velocity v in, effort F
out) that a discrete controller drives through a zero-order hold and reads
through an ideal sampler::

    F(s) = Z_p(s) v(s) + P(s) u_h(s)          Z_p = n_z/d,  P = n_p/d
    y(s) = M(s) v(s) + P_y(s) u_h(s)          M = n_m/d_y,  P_y = n_py/d_y
    u_h(t) = u[n]  on [nT + T_i, (n+1)T + T_i)   (hold, input delay T_i)
    y[n] = y(nT − T_o)                          (sampler, output delay T_o)
    u[n] = −K_y(z) y[n]                         (the controller, τ_d = 0)

For the SEA of eq. (1) (:func:`actuator_port`) the port is the load side:
v = −ω_l, F = τ_k, Z_p = k(j_m s + b_m)/(j_m s² + b_m s + k) (eq. 3),
P = k/(j_m s² + b_m s + k) (eq. 2), and the controller samples the spring
torque itself, M = Z_p, P_y = P. For Colgate's haptic virtual wall
(:func:`virtual_wall_port`) v is the hand velocity, F the hand force, the
device a mass m with damping b, the sampler reads the position: Z_p = m s + b,
P = −1, M = 1/s, P_y = 0, and K_y = K + B (1 − z⁻¹)/T.

All coefficients are exact rationals (python-flint ``fmpq``): the floats of
the actuator and of the controller *are* rational numbers, so every proof is
about the coefficients the generated C holds. :func:`controller_polynomials`
builds K_y(z) = N_K(w)/D_K(w) (w = z⁻¹) from the stored coefficients of a
:class:`~sea_design.discrete.DiscreteControllerDesign` exactly as the step of
:class:`~sea_design.discrete.DiscreteController` combines them (Tustin PD,
the Q and Q H_n⁻¹ cascades, the algebraic-loop gain ``loop_gain`` as the
float it is), optionally rounded to single precision (``precision="float"``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Literal

import flint
import numpy as np

from .._validate import nonnegative, positive
from ..errors import InvalidParameter
from ..model.actuator import Actuator
from ..numerics.balls import CBall, from_acb, from_interval, polyval_ball, polyval_rows
from ..numerics.exact import q as qx
from ..numerics.interval import enclose_q
from .harmonic_poly import PREC
from .harmonic_stack import Columns

__all__ = [
    "Precision",
    "RationalKy",
    "DobKy",
    "StackedKy",
    "SampledPort",
    "controller_structure",
    "dob_response",
    "stack_controllers",
    "actuator_port",
    "virtual_wall_port",
    "controller_polynomials",
    "dob_controller",
]

Precision = Literal["double", "float"]
Poly = flint.fmpq_poly


def _cpoly(g: tuple[Poly, Poly]) -> CBall:
    """Ball coefficients (lowest first) of a Gaussian polynomial."""
    re, im = g[0].coeffs(), g[1].coeffs()
    n = max(len(re), len(im), 1)
    old = flint.ctx.prec
    flint.ctx.prec = PREC
    try:
        vals = [
            flint.acb(re[i] if i < len(re) else 0, im[i] if i < len(im) else 0) for i in range(n)
        ]
        return from_acb(vals)
    finally:
        flint.ctx.prec = old


def poly_ball(p: Poly) -> CBall:
    """Ball coefficients (lowest first) of an exact real polynomial."""
    return _cpoly((p, Poly([])))


@dataclass(frozen=True, eq=False)
class RationalKy:
    """K_y(w) = num(w)/den(w) with exact rational coefficients (w = z⁻¹)."""

    num: Poly
    den: Poly

    def polynomials(self) -> tuple[Poly, Poly]:
        return self.num, self.den

    def evaluate_float(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(numerator, denominator) in float64 at complex w (estimates)."""
        n = np.array([float(c) for c in self.num.coeffs()])[::-1]
        d = np.array([float(c) for c in self.den.coeffs()])[::-1]
        return np.polyval(n, w), np.polyval(d, w)

    def evaluate(self, w: CBall, beta: CBall | None = None) -> tuple[CBall, CBall]:
        """(numerator, denominator) balls of K_y at the w-balls."""
        return polyval_ball(poly_ball(self.num), w), polyval_ball(poly_ball(self.den), w)


@dataclass(frozen=True, eq=False)
class DobKy:
    """K_y of the DOB controller from its stage coefficients (exact floats).

    K_y = C + (1 + C) β F / X',  X' = 1 − β (Q − G0), C = pd_b/pd_a,
    Q = Π q_b/q_a, F = Π f_b/f_a, β = α·loop_gain (see :func:`controller_polynomials`);
    :meth:`evaluate` returns (C X' + (1 + C) β F, X'), evaluated stage by stage
    (the expanded polynomials lose digits near z = 1).
    """

    pd_b: tuple[float, ...]
    pd_a: tuple[float, ...]
    q_b: tuple[tuple[float, ...], ...]
    q_a: tuple[tuple[float, ...], ...]
    f_b: tuple[tuple[float, ...], ...]
    f_a: tuple[tuple[float, ...], ...]
    alpha: float
    loop_gain: float

    @property
    def g0(self) -> flint.fmpq:
        """G0 = Π of the Q stages' b0 (exact)."""
        g = flint.fmpq(1)
        for b in self.q_b:
            g *= qx(b[0])
        return g

    @property
    def beta(self) -> flint.fmpq:
        """β = α · loop_gain (exact)."""
        return qx(self.alpha) * qx(self.loop_gain)

    def polynomials(self) -> tuple[Poly, Poly]:
        """(N_K, D_K), exact (:func:`controller_polynomials`)."""
        pa, pb = Poly([qx(x) for x in self.pd_a]), Poly([qx(x) for x in self.pd_b])
        qa, qb, fa, fb = Poly([1]), Poly([1]), Poly([1]), Poly([1])
        for a, b in zip(self.q_a, self.q_b):
            qa *= Poly([qx(x) for x in a])
            qb *= Poly([qx(x) for x in b])
        for a, b in zip(self.f_a, self.f_b):
            fa *= Poly([qx(x) for x in a])
            fb *= Poly([qx(x) for x in b])
        beta = self.beta
        x = qa - beta * (qb - self.g0 * qa)
        return pb * fa * x + (pa + pb) * beta * fb * qa, pa * fa * x

    def evaluate_float(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(C X' + (1 + C) β F, X') in float64 at complex w (estimates)."""

        def pv(c, x):
            return np.polyval(np.asarray(c, dtype=float)[::-1], x)

        c = pv(self.pd_b, w) / pv(self.pd_a, w)
        qv = np.ones_like(w)
        fv = np.ones_like(w)
        for b, a in zip(self.q_b, self.q_a):
            qv = qv * pv(b, w) / pv(a, w)
        for b, a in zip(self.f_b, self.f_a):
            fv = fv * pv(b, w) / pv(a, w)
        beta, g0 = self._floats
        x = 1.0 - beta * (qv - g0)
        return c * x + (1.0 + c) * beta * fv, x

    @functools.cached_property
    def _floats(self) -> tuple[float, float]:
        """float(β), float(G0) (computed once)."""
        return float(self.beta), float(self.g0)

    @functools.cached_property
    def _balls(self) -> tuple[CBall, CBall]:
        """Enclosures of G0 and β (computed once)."""
        return from_interval(*enclose_q(self.g0)), from_interval(*enclose_q(self.beta))

    def stage_balls(self) -> list[CBall]:
        """Exact ball coefficients of the stages: pd_b, pd_a, then (b, a) of each Q and
        each F stage (the order :func:`dob_response` reads them)."""
        stages = [self.pd_b, self.pd_a]
        for bs, as_ in ((self.q_b, self.q_a), (self.f_b, self.f_a)):
            for b, a in zip(bs, as_):
                stages += [b, a]
        return [_coef_ball(tuple(x)) for x in stages]

    def evaluate(self, w: CBall, beta: CBall | None = None) -> tuple[CBall, CBall]:
        """(C X' + (1 + C) β F, X') at the w-balls; ``beta`` overrides β (a ball)."""
        g0, beta0 = self._balls
        return dob_response(
            self.stage_balls(), len(self.q_b), len(self.f_b), g0, beta0 if beta is None else beta, w
        )

    def reference(self, w):
        """(1 + C) L at the w-balls: K_r · X' (K_r = (1 + C) L / X' the reference path,
        u = K_r τ_d − K_y y; X' the denominator :meth:`evaluate` returns)."""
        b, a = polyval_rows([_coef_ball(tuple(self.pd_b)), _coef_ball(tuple(self.pd_a))], w)
        return (1.0 + b / a) * float(self.loop_gain)


def dob_response(
    stages: list[CBall], n_q: int, n_f: int, g0: CBall, beta: CBall, w
) -> tuple[CBall, CBall]:
    """(C X' + (1 + C) β F, X') of :class:`DobKy` at the w-balls from its stage coefficient
    balls (:meth:`DobKy.stage_balls`; 1-D, or (degree + 1, N) with (N,) ``g0`` and
    ``beta`` for designs stacked along w, :class:`StackedKy`)."""
    # every stage polynomial in one Horner pass (polyval_rows: the same enclosures)
    vals = iter(polyval_rows(stages, w))

    def ratio(n: int) -> CBall:
        out = None
        for _ in range(n):
            r = next(vals) / next(vals)
            out = r if out is None else out * r
        return out if out is not None else CBall.exact(np.ones(w.mid.shape))

    c = ratio(1)
    qv, fv = ratio(n_q), ratio(n_f)
    x = 1.0 - beta * (qv - g0)
    return c * x + (1.0 + c) * beta * fv, x


@dataclass(frozen=True, eq=False)
class StackedKy:
    """The K_y of several :class:`DobKy` of one structure, one per element of w.

    ``stages`` are (degree + 1, N) coefficient balls, ``g0`` and ``beta`` (N,) balls
    (:func:`stack_controllers`); :meth:`evaluate` is :meth:`DobKy.evaluate` elementwise.
    """

    stages: tuple[CBall, ...]
    n_q: int
    n_f: int
    g0: CBall
    beta: CBall

    def evaluate(self, w, beta: CBall | None = None) -> tuple[CBall, CBall]:
        """(C X' + (1 + C) β F, X') at the w-balls (element i with design i's K_y)."""
        if beta is not None:
            raise ValueError("a stacked K_y has its designs' beta")
        return dob_response(list(self.stages), self.n_q, self.n_f, self.g0, self.beta, w)


def controller_structure(k: RationalKy | DobKy) -> tuple | None:
    """What must agree for :func:`stack_controllers` (None: not stackable)."""
    if not isinstance(k, DobKy):
        return None
    return (
        len(k.q_b),
        len(k.f_b),
        tuple(len(x) for x in (k.pd_b, k.pd_a, *k.q_b, *k.q_a, *k.f_b, *k.f_a)),
    )


def stack_controllers(ks: list[DobKy], cols: Columns) -> StackedKy:
    """The :class:`StackedKy` whose element i is ``ks[idx[i]]`` (one structure)."""
    per = [k.stage_balls() for k in ks]
    stages = tuple(
        CBall(
            cols(np.stack([p[j].mid for p in per], axis=1)),
            cols(np.stack([p[j].rad for p in per], axis=1)),
        )
        for j in range(len(per[0]))
    )
    g0s, betas = zip(*(k._balls for k in ks))

    def gather(bs) -> CBall:  # scalar balls (one per design) -> (N,)
        mid = np.concatenate([np.ravel(b.mid) for b in bs])
        return CBall(cols(mid), cols(np.concatenate([np.ravel(b.rad) for b in bs])))

    k0 = ks[0]
    return StackedKy(stages, len(k0.q_b), len(k0.f_b), gather(g0s), gather(betas))


@functools.lru_cache(maxsize=1024)
def _coef_ball(c: tuple[float, ...]) -> CBall:
    """Exact ball coefficients of a stage (cached: one array per stage)."""
    return CBall.exact(np.array(c, dtype=complex))


def _pv(c: tuple[float, ...], w: CBall) -> CBall:
    return polyval_ball(_coef_ball(tuple(c)), w)


@dataclass(frozen=True, eq=False)
class SampledPort:
    """A sampled-data port with a discrete controller (see the module docstring).

    Attributes
    ----------
    rate_hz : float
        Sample (and hold) rate, Hz.
    n_z, d, n_p : fmpq_poly
        Z_p = n_z/d and P = n_p/d, polynomials in s (lowest degree first).
    n_m, d_y, n_py : fmpq_poly
        M = n_m/d_y and P_y = n_py/d_y.
    delay_in, delay_out : float
        T_i and T_o, s.
    controller : RationalKy or DobKy
        K_y(z), w = z⁻¹ (u = −K_y y).
    description : str
    """

    rate_hz: float
    n_z: Poly
    d: Poly
    n_p: Poly
    n_m: Poly
    d_y: Poly
    n_py: Poly
    delay_in: float
    delay_out: float
    controller: RationalKy | DobKy
    description: str = ""

    @property
    def period(self) -> flint.fmpq:
        """T = 1/rate as the exact rational of the float 1/rate_hz, s."""
        return qx(1.0 / self.rate_hz)

    @property
    def total_delay(self) -> float:
        """T_d = T_i + T_o, s (only the total matters, see :mod:`.sampled_operator`)."""
        return self.delay_in + self.delay_out

    def with_delay(self, total_delay_s: float) -> SampledPort:
        """The same port with the total loop delay ``total_delay_s`` (all on the output side)."""
        return SampledPort(
            self.rate_hz,
            self.n_z,
            self.d,
            self.n_p,
            self.n_m,
            self.d_y,
            self.n_py,
            0.0,
            nonnegative("total_delay_s", total_delay_s),
            self.controller,
            self.description,
        )

    def with_controller(self, controller: RationalKy | DobKy) -> SampledPort:
        """The same plant with another controller."""
        return SampledPort(
            self.rate_hz,
            self.n_z,
            self.d,
            self.n_p,
            self.n_m,
            self.d_y,
            self.n_py,
            self.delay_in,
            self.delay_out,
            controller,
            self.description,
        )


def dob_controller(design, precision: Precision = "double") -> DobKy:
    """The :class:`DobKy` of a discrete design (coefficients rounded to ``precision``)."""
    if precision not in ("double", "float"):
        raise InvalidParameter("precision", precision, "must be 'double' or 'float'")

    def r(c) -> tuple[float, ...]:
        return tuple(float(np.float32(x)) if precision == "float" else float(x) for x in c)

    return DobKy(
        r(design.pd_b),
        r(design.pd_a),
        tuple(r(st.b) for st in design.q_stages),
        tuple(r(st.a) for st in design.q_stages),
        tuple(r(st.b) for st in design.qhinv_stages),
        tuple(r(st.a) for st in design.qhinv_stages),
        r([design.alpha])[0],
        r([design.loop_gain])[0],
    )


def controller_polynomials(design, precision: Precision = "double") -> tuple[Poly, Poly]:
    """K_y(w) = N_K/D_K of a discrete design, exact (w = z⁻¹; u = K_r τ_d − K_y y).

    The step of :class:`~sea_design.discrete.DiscreteController` is, in exact
    arithmetic on its coefficients, τ_r = L(τ_d − α F y + α (Q − G0) τ_r),
    u = (1 + C) τ_r − C y, with C = pd_b/pd_a, Q and F = Q H_n⁻¹ the stage
    cascades, G0 the product of the Q stages' b0 and L = ``loop_gain``. So with
    β = α L and X = Π qa − β (Π qb − G0 Π qa):

        D_K = pd_a · Π fa · X,   N_K = pd_b · Π fa · X + (pd_a + pd_b) β Π fb Π qa.

    Parameters
    ----------
    design : DiscreteControllerDesign
    precision : {"double", "float"}
        ``"float"`` rounds every coefficient to single precision first (the
        literals of a ``float`` C export).
    """
    return dob_controller(design, precision).polynomials()


def actuator_port(design, actuator: Actuator, precision: Precision = "double") -> SampledPort:
    """The deployed torque loop of ``design`` on ``actuator`` as a sampled port (τ_d = 0).

    Parameters
    ----------
    design : DiscreteControllerDesign
        The exported controller (its rate is the sample rate).
    actuator : Actuator
        The true plant: j_m, b_m, k and the delays T_i, T_o (s).
    precision : {"double", "float"}
        Coefficients as the C ``double`` or ``float`` literals.
    """
    jm, bm, k = qx(actuator.jm), qx(actuator.bm), qx(actuator.k)
    d = Poly([k, bm, jm])
    n_z = Poly([k * bm, k * jm])
    n_p = Poly([k])
    return SampledPort(
        float(design.rate_hz),
        n_z,
        d,
        n_p,
        n_z,
        d,
        n_p,
        float(actuator.ti),
        float(actuator.to),
        dob_controller(design, precision),
        f"SEA of eq. (1) (jm={actuator.jm:g}, bm={actuator.bm:g}, k={actuator.k:g}, "
        f"Ti={actuator.ti:g} s, To={actuator.to:g} s), exported controller at "
        f"{design.rate_hz:g} Hz ({precision} coefficients)",
    )


def virtual_wall_port(
    stiffness: float, damping: float, rate_hz: float, *, mass: float = 1.0, device_damping=0.0
) -> SampledPort:
    """Colgate & Schenkel's haptic display rendering a ZOH virtual wall.

    Device m ẍ = F_h + F_a − b ẋ with F_a the held force u[n] = −H(z) x[n],
    H(z) = K + B (1 − z⁻¹)/T (stiffness K with backward-difference damping B).

    Parameters
    ----------
    stiffness : float
        K, N/m (≥ 0).
    damping : float
        B, N·s/m (any sign).
    rate_hz : float
        1/T, Hz.
    mass : float
        m, kg (> 0; the result does not depend on it).
    device_damping : float
        b, N·s/m (≥ 0): the device's own damping (the environment damping the
        certificate reports is what b must exceed).
    """
    t = qx(1.0 / positive("rate_hz", rate_hz))
    kk, bb = qx(nonnegative("stiffness", stiffness)), qx(float(damping))
    m, b = qx(positive("mass", mass)), qx(nonnegative("device_damping", device_damping))
    num = Poly([kk + bb / t, -bb / t])
    return SampledPort(
        float(rate_hz),
        Poly([b, m]),
        Poly([1]),
        Poly([-1]),
        Poly([1]),
        Poly([0, 1]),
        Poly([]),
        0.0,
        0.0,
        RationalKy(num, Poly([1])),
        f"haptic virtual wall K={stiffness:g}, B={damping:g}, T={1.0 / rate_hz:g} s, "
        f"device m={mass:g}, b={device_damping:g}",
    )
