"""Certified passivity of the implemented (sampled-data) loop and the damping it needs.

The model is the deployed controller (its exact coefficients) on the plant
through a zero-order hold and an ideal sampler with the loop delays
(:mod:`.sampled_port`), analysed at its *continuous* port with the
frequency-response operator of :mod:`.sampled_operator`. The criterion
f(θ) ≥ 0 on [0, π/T] (with closed-loop stability) is necessary and
sufficient for passivity of the port with an environment damper B in
parallel; there is no conservatism beyond the rigour of the enclosures.

* :func:`check_sampled` decides passivity at a damping B (proof over the
  whole band [0, π/T], which covers every frequency: the aliases of θ are
  inside the operator). A "not passive" verdict comes with a witness: a
  single sinusoid (Re Ĝ_00(θ) + B < 0 proven: a load motion at θ extracts
  energy), a two-tone motion at θ and θ + K ω_s (a 2 × 2 principal minor of
  M(θ) proven negative: the aliasing argument, always available at B = 0
  for the SEA), a frequency where f < 0 is proven, or proven instability.
* :func:`env_damping_bracket` brackets b*, the least environment damping
  with which actuator + environment is passive: passive at ``upper`` (proof
  over the band) and not passive at ``lower`` (witness), typically
  upper/lower − 1 ≈ 0.4 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._validate import nonnegative
from ..errors import CertificationError
from ..numerics.balls import ball, quiet
from .sampled_band import band_edges, first_harmonic_min, first_harmonic_of, prove_band, theta_grid
from .sampled_damping import (
    DampingBracket,
    env_damping_bracket,
    env_damping_brackets,
    env_damping_brackets_or_none,
)
from .sampled_operator import SampledOperator
from .sampled_port import SampledPort

__all__ = [
    "METHOD",
    "CRITERION",
    "SampledWitness",
    "SampledCheck",
    "DampingBracket",
    "check_sampled",
    "env_damping_bracket",
    "env_damping_brackets",
    "env_damping_brackets_or_none",
    "first_harmonic_min",
    "band_edges",
    "theta_grid",
]

METHOD = (
    "sampled-data frequency-response operator (lifting) at the continuous port; "
    "2x2 reduction of Re G + B >= 0 over all aliases; closed-form harmonic sums "
    "(Arb poles/residues, 200 bits) in outward-rounded float ball arithmetic on an "
    "adaptive partition of [0, pi/T]; closed-loop stability by the Schur-Cohn test "
    "in Arb"
)
CRITERION = (
    "necessary and sufficient (Fardad & Bamieh 2009 frequency-response operators; "
    "exact 2x2 reduction): no conservatism"
)


@dataclass(frozen=True)
class SampledWitness:
    """A proof that the port is not passive (at the damping of the check).

    Attributes
    ----------
    kind : str
        ``"sinusoid"``: Re Ĝ_00(ω) + B < 0 — a load motion sin(ωt) extracts
        energy on average; ``"two-tone"``: the 2 × 2 principal minor of
        M(ω) = Ĝ + Ĝ* + 2B on the harmonics {0, K} is negative — a motion at ω
        plus one at ω + K ω_s extracts energy; ``"aliased"``: f(ω) < 0 (the
        extracting motion has all aliases); ``"unstable"``: the closed loop is.
    omega : float
        Baseband frequency ω, rad/s.
    harmonic : int
        K of the second tone (0 for a sinusoid).
    bound : float
        A rigorous upper bound (< 0) of the quantity that proves it
        (Re Ĝ_00 + B, the minor, or f).
    vector : tuple of complex
        For ``"two-tone"``: the input phasors (V_0, V_K) of the extracting motion.
    """

    kind: str
    omega: float
    harmonic: int = 0
    bound: float = math.nan
    vector: tuple[complex, ...] = ()

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "omega": self.omega,
            "harmonic": self.harmonic,
            "bound": self.bound,
            "vector": [[v.real, v.imag] for v in self.vector],
        }


@dataclass(frozen=True)
class SampledCheck:
    """Verdict on the passivity of the implemented loop with environment damping B.

    Attributes
    ----------
    passive : bool
        Proven: closed loop stable and M(θ) ⪰ 0 for every θ ∈ [0, π/T].
    certified : bool
        The verdict (passive or not) is a proof.
    env_damping : float
        B, N·m·s/rad (the environment damper in parallel with the port).
    stable : bool or None
        Closed-loop stability (port locked), proven (None: undecided).
    spectral_radius : float
        Largest |closed-loop pole| (estimate).
    min_re, omega_worst : float
        Lowest first-harmonic Re Ĝ_00(θ) of the actuator alone (what a single
        sinusoid or a stepped-sine identification sees), N·m·s/rad, and where,
        rad/s (estimate from a dense grid, the value proven to ±1e-9 relative).
    witness : SampledWitness or None
        The proof of "not passive".
    band : tuple of float
        (0, π/T), rad/s.
    statement : str
    details : dict
    """

    passive: bool
    certified: bool
    env_damping: float
    stable: bool | None
    spectral_radius: float
    min_re: float
    omega_worst: float
    witness: SampledWitness | None
    band: tuple[float, float]
    statement: str
    details: dict = field(default_factory=dict)


def _alias_witness(op: SampledOperator, damping: float, thetas) -> SampledWitness | None:
    """A two-tone witness: the minor of M(θ) on {0, K} proven negative, K = 1, 2, 4, …"""
    for th in thetas:
        for e in range(0, 14):
            k = 2**e
            m00, mkk, det = op.minor(float(th), k, damping)
            if m00 < 0:
                return SampledWitness("sinusoid", float(th), 0, m00)
            if mkk < 0:
                return SampledWitness("sinusoid", float(th + 2 * math.pi / op.t * k), 0, mkk)
            if det < 0:
                return SampledWitness("two-tone", float(th), k, det, _two_tone(op, th, k, damping))
    return None


def _two_tone(op: SampledOperator, th: float, k: int, damping: float) -> tuple[complex, ...]:
    """Unit input phasors (V_0, V_K) of the most negative direction of the 2 × 2 minor."""
    t = ball(np.array([th]), 0.0)
    kap = complex(op.kappa(t).mid[0])
    a0, b0 = (complex(x.mid[0]) for x in op.ab(t, 0))
    ak, bk = (complex(x.mid[0]) for x in op.ab(t, k))
    zp0 = complex(op.port_values(t)[0].mid[0])
    om = ball(np.array([th + 2 * math.pi / op.t * k]), 0.0)
    zpk = complex(op.port_values(om)[0].mid[0])
    g = np.array([[zp0 - kap * a0 * b0, -kap * a0 * bk], [-kap * ak * b0, zpk - kap * ak * bk]])
    m = g + g.conj().T + 2 * damping * np.eye(2)
    _, v = np.linalg.eigh(m)
    vec = v[:, 0]
    return (complex(vec[0]), complex(vec[1]))


def _gram_converges(op: SampledOperator, damping: float) -> bool:
    if damping > 0:
        return True
    try:
        op.gram_float(0.0)
        op.gram(0.0)
    except (CertificationError, ZeroDivisionError, np.linalg.LinAlgError):
        return False
    return True


def check_sampled(
    port: SampledPort,
    env_damping: float = 0.0,
    *,
    operator: SampledOperator | None = None,
    budget: int = 200_000,
) -> SampledCheck:
    """Certified passivity verdict of the implemented loop with environment damping B.

    Parameters
    ----------
    port : SampledPort
        E.g. :func:`~.sampled_port.actuator_port` of an exported design.
    env_damping : float
        B ≥ 0, N·m·s/rad: a damper in parallel with the port (the least damping
        the environment is known to have).
    operator : SampledOperator, optional
        Reuse a prepared operator of ``port``.
    budget : int
        Maximum number of ball enclosures in the band proof.

    Returns
    -------
    SampledCheck
    """
    b = nonnegative("env_damping", env_damping)
    with quiet():
        return _check_sampled(port, b, operator, budget)


def _check_sampled(
    port: SampledPort, b: float, operator: SampledOperator | None, budget: int
) -> SampledCheck:
    op = operator or SampledOperator(port)
    band = op.band
    st = op.stability()
    min_re, w_worst, up = first_harmonic_of(op)
    details: dict = {
        "criterion": CRITERION,
        "method": METHOD,
        "rate_hz": port.rate_hz,
        "total_delay_s": port.total_delay,
        "stability_degree": st.degree,
    }

    def done(passive, certified, witness, statement, **extra) -> SampledCheck:
        return SampledCheck(
            passive,
            certified,
            b,
            st.stable,
            st.spectral_radius,
            min_re,
            w_worst,
            witness,
            band,
            statement,
            {**details, **extra},
        )

    if st.stable is False:
        w = SampledWitness("unstable", math.nan, 0, st.spectral_radius - 1.0)
        return done(False, True, w, "closed loop proven unstable (Schur-Cohn): not passive")
    if up + b < 0:
        w = SampledWitness("sinusoid", w_worst, 0, up + b)
        txt = (
            f"not passive: Re G00 + B <= {up + b:.4g} N·m·s/rad at {w_worst:.6g} rad/s "
            f"(proven): a load motion at this frequency extracts energy"
        )
        return done(False, st.stable is True, w, txt)
    if not _gram_converges(op, b):
        wa = _alias_witness(op, b, [w_worst, 0.25 * band[1], 0.5 * band[1], 0.05 * band[1]])
        if wa is not None:
            txt = (
                f"not passive for any controller with kappa != 0 without environment damping "
                f"(B = 0): the port's loss Re Z_p decays faster than the sampled response, so a "
                f"load motion at {wa.omega:.6g} rad/s plus one at the alias "
                f"{wa.omega:.6g} + {wa.harmonic} x {2 * math.pi / op.t:.6g} rad/s extracts energy "
                f"(2x2 minor <= {wa.bound:.3g}, proven)"
            )
            return done(False, st.stable is True, wa, txt)
        return done(False, False, None, "B = 0: aliasing witness not found (undecided)")
    if st.stable is None:
        return done(False, False, None, "closed-loop stability undecided")
    res = prove_band(op, b, budget)
    if res.status == "proven":
        txt = (
            f"passive with environment damping B = {b:.6g} N·m·s/rad: M(theta) >= 0 proven on "
            f"[{band[0]:.6g}, {band[1]:.6g}] rad/s ({res.evaluated} ball enclosures), "
            f"closed loop stable"
        )
        return done(True, True, None, txt, evaluated=res.evaluated)
    if res.status == "counterexample":
        assert res.x_cex is not None
        w = SampledWitness("aliased", res.x_cex, 0, float(res.value_cex or math.nan))
        txt = (
            f"not passive with B = {b:.6g} N·m·s/rad: f < 0 proven at {res.x_cex:.6g} rad/s "
            f"(an input with components at every alias extracts energy)"
        )
        return done(False, True, w, txt, evaluated=res.evaluated)
    return done(False, False, None, "band proof ran out of budget (undecided)")
