"""Closed-loop stability of a sampled port (port locked): the Schur–Cohn test in Arb.

The characteristic polynomial χ(w) = D_Pd D_K + N_Pd N_K of the loop of a
:class:`~.sampled_operator.SampledOperator` (P_d the sampled plant with the
total delay, in the rational form of :mod:`.harmonic`, K_y = N_K/D_K the
controller's exact polynomials) is built in Arb; its roots are outside the
unit disk iff the loop is stable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import flint
import numpy as np

from ..errors import CertificationError
from .harmonic import PREC, at_jw, partial_fractions

__all__ = ["Stability", "schur_cohn", "operator_stability", "spectral_radius_of"]

_S = flint.fmpq_poly([0, 1])


def schur_cohn(coeffs: list) -> bool | None:
    """Are all roots of Σ a_i z^i (real arb coefficients, a_n ≠ 0) in |z| < 1?

    The Schur–Cohn recursion: ρ = a_0/a_n, a ← (a − ρ·reverse(a))/z; stable iff
    every |ρ| < 1. True/False are proofs (ball arithmetic); None: undecided.
    """
    a = list(coeffs)
    while len(a) > 1:
        lead = a[-1]
        if lead.contains(0):
            return None
        rho = a[0] / lead
        m = abs(rho)
        if m > 1 or m == 1:
            return False
        if not m < 1:
            return None
        k = len(a) - 1
        a = [a[i + 1] - rho * a[k - 1 - i] for i in range(k)]
    return True


@dataclass(frozen=True)
class Stability:
    """Closed-loop stability (environment: locked port, v = 0).

    Attributes
    ----------
    stable : bool or None
        Proven by the Schur–Cohn test of the characteristic polynomial
        χ(w) = D_Pd D_K + N_Pd N_K in Arb (None: undecided).
    spectral_radius : float
        Largest |closed-loop pole| (float estimate).
    degree : int
    """

    stable: bool | None
    spectral_radius: float
    degree: int


def operator_stability(op: Any, radius: bool = True) -> Stability:
    """Schur–Cohn test of χ(w) = D_Pd D_K + N_Pd N_K (roots |w| > 1 ⇔ stable).

    χ is built in Arb at 200 bits and, while the test is undecided (high
    degree, roots near the unit circle), again at 400, 800 and 1600 bits.
    The spectral radius is from the roots of χ (Arb root isolation at the
    deciding precision; a float estimate when that fails); ``radius=False``: not
    computed (NaN; :func:`spectral_radius_of` computes it later from ``op``).
    """
    if op.variable_delay is not None:
        raise ValueError("stability is decided for a fixed delay")
    old = flint.ctx.prec
    verdict: bool | None = None
    rho = math.nan
    degree = 0
    try:
        for prec in (PREC, 400, 800, 1600):
            flint.ctx.prec = prec
            chi = _chi(op)
            coeffs = [c.real for c in chi.coeffs()]
            while coeffs and coeffs[-1].is_zero():
                coeffs.pop()
            degree = max(len(coeffs) - 1, 0)
            # roots in w outside the unit disk <=> roots of z^n chi(1/z) inside
            rev = coeffs[::-1]
            verdict = schur_cohn(rev) if rev and not rev[-1].contains(0) else None
            if verdict is not None:
                break
        op.__dict__["_chi_coeffs"] = (coeffs, flint.ctx.prec)
        if radius:
            rho = _spectral_radius(coeffs)
    finally:
        flint.ctx.prec = old
    return Stability(verdict, rho, degree)


def spectral_radius_of(op: Any) -> float:
    """The spectral radius from the χ of the last :func:`operator_stability` of ``op``."""
    coeffs, prec = op.__dict__["_chi_coeffs"]
    old = flint.ctx.prec
    flint.ctx.prec = prec
    try:
        return _spectral_radius(coeffs)
    finally:
        flint.ctx.prec = old


def _chi(op: Any) -> flint.acb_poly:
    p = op.port
    num_k, den_k = p.controller.polynomials()
    nk = flint.acb_poly([flint.acb(c) for c in num_k.coeffs()])
    dk = flint.acb_poly([flint.acb(c) for c in den_k.coeffs()])
    if p.n_py.degree() < 0:
        return dk
    n_pd, d_pd = _pd_rational(op)
    chi = d_pd * dk + n_pd * nk
    for c in chi.coeffs():
        if not c.imag.contains(0):
            raise CertificationError("complex characteristic polynomial")
    return chi


def _pd_rational(op: Any) -> tuple[flint.acb_poly, flint.acb_poly]:
    """N_Pd(w), D_Pd(w): P_d = w^{−M} j [c1 + (1 − w) Σ r_p E_p/(1 − w e_p)] (Arb)."""
    p = op.port
    pf = partial_fractions(at_jw(p.n_py), [("s", _S, 1), ("s", p.d_y, 1)])
    if pf.order0 != 1:
        raise CertificationError("the sampled plant needs a simple pole of F at 0")
    assert op.td is not None
    x = -op.td / op.T
    m = int(x.floor())
    phi = flint.arb(x - m)
    t = flint.arb(op.T)
    j = flint.acb(0, 1)
    one = flint.acb_poly([1])
    w = flint.acb_poly([0, 1])
    den = one
    facs = []
    for pole in pf.poles:
        f = one - w * (j * pole * t).exp()
        facs.append(f)
        den = den * f
    num = den * pf.c1
    for i, (pole, r) in enumerate(zip(pf.poles, pf.residues)):
        part = (one - w) * (r * (j * pole * phi * t).exp())
        for k, f in enumerate(facs):
            if k != i:
                part = part * f
        num = num + part
    num = num * j
    if m > 0:
        raise CertificationError("negative loop delay")
    num = num * flint.acb_poly([0] * (-m) + [1])
    return num, den


def _spectral_radius(coeffs: list) -> float:
    """max 1/|w| over the roots of Σ c_i w^i (Arb isolation; float fallback)."""
    if len(coeffs) <= 1:
        return 0.0
    try:
        roots = flint.arb_poly(coeffs).complex_roots()
        return float(max(1.0 / abs(complex(r.mid())) for r in roots))
    except (ValueError, ZeroDivisionError, ArithmeticError):
        fl = np.array([float(c.mid()) for c in coeffs])
        r = np.roots(fl[::-1])
        return float(np.max(1.0 / np.abs(r))) if r.size else 0.0
