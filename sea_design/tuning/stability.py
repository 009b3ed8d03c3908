"""Closed-loop stability of the implemented loop, decided exactly on its characteristic polynomial.

The loop is the exported controller (every stage as the C runs it, padded to
the realization's state count) on the ZOH plant with the total delay
T_i + T_o. Each block is a ratio of polynomials in z with the design's float
coefficients taken as exact rationals: the PD C = N_c/D_c, the Q cascade
Q = N_q/D_q, the Q H_n⁻¹ cascade F = N_f/D_f and the plant P_y = N_p/D_p.
The loop closes through u = K_r τ_d − K_y y with
K_y = C + α (1 + C) F / (1 − α Q) (see :mod:`sea_design.model.sampled`), so the
characteristic polynomial of the interconnection (the determinant of
zI − A_cl of the closed-loop realization, up to a constant factor) is

    χ(z) = (D_q − α N_q) (D_p D_c + N_p N_c) D_f + α N_p (D_c + N_c) N_f D_q,

one product of one polynomial per block in every term, degree = the number of
states. The polynomial products are exact (python-flint rationals), so the
loss of accuracy of multiplying out clustered roots near z = 1 in floating
point does not arise; the Schur–Cohn–Jury recursion on χ is exact as well
(:func:`sea_design.numerics.exact.schur_stable`). The verdict is a proof for
the coefficients as stored (the C's constants and the float ZOH plant); the
reported spectral radius (eigenvalues of the closed-loop state matrix, floats)
says how far that is from the boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.actuator import Actuator
from ..model.sampled import ZTransfer, sampled_loop, zoh_plant
from ..numerics.exact import q, schur_stable

__all__ = [
    "LoopStability",
    "closed_loop_polynomial",
    "certify_loop_stability",
    "loop_is_stable",
    "loop_verdict",
    "METHOD",
]

#: How the verdict is reached (recorded with it).
METHOD = (
    "exact Schur-Cohn-Jury recursion (python-flint rationals) on the closed-loop "
    "characteristic polynomial of the exported controller's stages and the ZOH plant "
    "with the total delay, coefficients as stored"
)


@dataclass(frozen=True)
class LoopStability:
    """Verdict on the implemented loop (τ_d = 0, unsaturated).

    Attributes
    ----------
    stable : bool
        Proven: every root of the characteristic polynomial lies in ``|z| < 1``.
    degree : int
        Degree of the characteristic polynomial (= closed-loop states).
    spectral_radius : float
        Largest ``|eigenvalue|`` of the closed-loop state matrix (floats).
    method : str
    """

    stable: bool
    degree: int
    spectral_radius: float
    method: str = METHOD

    def to_dict(self) -> dict[str, object]:
        return {
            "stable": self.stable,
            "degree": self.degree,
            "spectral_radius": self.spectral_radius,
            "method": self.method,
        }


def _zpoly(b, n: int):
    """Σ b_i z^{-i} (i ≤ n) times z^n as an fmpq_poly (b padded to n + 1)."""
    import flint

    c = [q(float(v)) for v in b] + [flint.fmpq(0)] * (n + 1 - len(b))
    return flint.fmpq_poly(list(reversed(c)))  # fmpq_poly takes the constant term first


def _cascade(stages, order: int):
    import flint

    num, den = flint.fmpq_poly([1]), flint.fmpq_poly([1])
    for st in stages:
        p = st.padded(order)
        num *= _zpoly(p.b, order)
        den *= _zpoly(p.a, order)
    return num, den


def closed_loop_polynomial(design, plant: ZTransfer) -> list:
    """χ(z) of the module docstring, highest power first, as exact rationals.

    Parameters
    ----------
    design : DiscreteControllerDesign
    plant : ZTransfer
        u → y, the ZOH plant with the total delay (powers of z⁻¹).
    """
    import flint

    n_p = max(len(plant.num), len(plant.den)) - 1
    n_p_poly, d_p = _zpoly(plant.num, n_p), _zpoly(plant.den, n_p)
    n_c, d_c = _zpoly(design.pd_b, len(design.pd_a) - 1), _zpoly(design.pd_a, len(design.pd_a) - 1)
    n_q, d_q = _cascade(design.q_stages, design.q_order)
    n_f, d_f = _cascade(design.qhinv_stages, design.qhinv_order)
    al = q(float(design.alpha))
    chi = (d_q - al * n_q) * (d_p * d_c + n_p_poly * n_c) * d_f + al * n_p_poly * (
        d_c + n_c
    ) * n_f * d_q
    coeffs = [flint.fmpq(c) for c in chi.coeffs()]
    return list(reversed(coeffs))


def certify_loop_stability(
    design, actuator: Actuator, loop=None, verdict: tuple[bool, int] | None = None
) -> LoopStability:
    """Decide exactly whether ``design`` stabilizes ``actuator`` (its T_i + T_o) at its rate.

    Parameters
    ----------
    design : DiscreteControllerDesign
    actuator : Actuator
        The true plant (j_m, b_m, k, T_i, T_o).
    loop : SampledLoop, optional
        ``sampled_loop(design, actuator)`` if already built (for the spectral radius).
    verdict : (bool, int), optional
        :func:`loop_verdict` of the same design and actuator, if already decided.
    """
    stable, degree = verdict if verdict is not None else loop_verdict(design, actuator)
    loop = loop if loop is not None else sampled_loop(design, actuator)
    rho = float(np.max(np.abs(np.linalg.eigvals(loop.closed_loop_matrix()))))
    return LoopStability(stable, degree, rho)


def loop_verdict(design, actuator: Actuator) -> tuple[bool, int]:
    """(proven stable, degree of χ): :func:`certify_loop_stability`'s proof without the
    spectral radius (and the realization it is read off)."""
    chi = _characteristic(design, actuator)
    return bool(schur_stable(chi)), len(chi) - 1


def loop_is_stable(design, actuator: Actuator) -> bool:
    """:func:`certify_loop_stability`'s verdict alone (the same proof, no spectral radius)."""
    return loop_verdict(design, actuator)[0]


def _characteristic(design, actuator: Actuator) -> list:
    plant = zoh_plant(actuator, design.rate_hz, actuator.ti + actuator.to)
    return closed_loop_polynomial(design, plant)
