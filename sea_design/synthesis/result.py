"""The result of the DOB filter synthesis, :class:`QSynthesis` (see :mod:`.synthesize`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from ..model.actuator import Actuator
from .basis import (
    DesignMetrics,
    QCertificate,
    RobustnessCheck,
    SectionBasis,
    polyval_jw,
    sos_factor,
)
from .implemented import ImplementedCheck, SynthesisModel
from .sampled import SampledCheck

__all__ = ["Objective", "QSynthesis"]

Objective = Literal["worst", "integral"]


@dataclass(frozen=True)
class QSynthesis:
    """A synthesised, exactly certified DOB filter Q(s) = N(s)/D(s).

    Attributes
    ----------
    actuator : Actuator
        As given (its delays define Δ_H).
    kp, kd : float
        The PD gains, K_P (–) and K_D (s).
    band_hz : (float, float)
        Band of the objective, Hz.
    robustness : float
        The bound r on ``|Q Δ_H|``.
    objective : str
        ``"worst"`` or ``"integral"``.
    num, den : tuple of float
        Q's numerator / denominator, continuous time, highest power first,
        s in rad/s (also as arrays: :attr:`numerator`, :attr:`denominator`).
        The certificate is about exactly these floats.
    basis : SectionBasis
    theta : tuple of float
        Basis weights of the optimiser's solution (before any scaling).
    scale : float
        1.0, or the factor c < 1 of the fallback Q → cQ.
    q_dc : float
        Q(0) of the certified filter (plays the role of the DOB gain α).
    dc_gain : float or None
        The requested Q(0) (None: free in [0, 1]).
    certificate : QCertificate
        Exact passivity certificate of Z = Z_c (1 − Q), delay-free.
    robust : RobustnessCheck
        Dense-grid check of ``|Q Δ_H|`` ≤ robustness.
    certified : bool
        ``certificate.passive and robust.ok``.
    rounds : int
        Optimisation rounds (grid refinements + 1).
    objective_value : float
        The optimiser's objective (N·m·s/rad); not used for the comparison.
    solver : str
        The cvxpy solver used.
    solve_time_s : float
        Wall time of optimisation and certification, s.
    representation_error : float
        max ``|Qcoefficients(jω) − Q_basis(jω)|`` / max ``|Q|`` on a log grid: how
        well the exported coefficients represent the optimiser's θ.
    comparison : tuple of DesignMetrics
        PD only, Butterworth at α_max, synthesised (independent evaluation),
        empty when ``compare=False``.
    butterworth_alpha : float or None
        Certified α_max of the Butterworth Q (ω_q = 10 Hz), delay-free.
    notes : tuple of str
        What happened (refinements, scaling, limits).
    sampled : SampledCheck or None
        With ``sample_rate_hz``: the dense-grid float check of the sampled-data
        design margin (:func:`~sea_design.synthesis.sampled.sampled_check`, not a
        proof); None otherwise. Not part of :attr:`certified`.
    model : {"continuous", "implemented"}
        What :attr:`certified` is about: the delay-free continuous model
        (``certificate`` and ``robust``), or the loop that runs (``implemented``).
    implemented : ImplementedCheck or None
        With ``model="implemented"``: the sampled-data certificate of the
        exported controller with environment damping B, its witness when it
        fails, and the designs measured on the loop that runs. ``certified`` is
        then ``implemented.certified``; ``certificate`` and ``robust`` are reported
        for information only.
    """

    actuator: Actuator
    kp: float
    kd: float
    band_hz: tuple[float, float]
    robustness: float
    objective: Objective
    num: tuple[float, ...]
    den: tuple[float, ...]
    basis: SectionBasis
    theta: tuple[float, ...]
    scale: float
    q_dc: float
    dc_gain: float | None
    certificate: QCertificate
    robust: RobustnessCheck
    certified: bool
    rounds: int
    objective_value: float
    solver: str
    solve_time_s: float
    representation_error: float
    comparison: tuple[DesignMetrics, ...] = ()
    butterworth_alpha: float | None = None
    notes: tuple[str, ...] = field(default=())
    sampled: SampledCheck | None = None
    model: SynthesisModel = "continuous"
    implemented: ImplementedCheck | None = None

    @property
    def method(self) -> str:
        """How :attr:`certified` was decided."""
        if self.implemented is not None:
            return self.implemented.method
        return self.certificate.method

    @property
    def numerator(self) -> np.ndarray:
        """N(s) coefficients, highest power first (a copy)."""
        return np.array(self.num)

    @property
    def denominator(self) -> np.ndarray:
        """D(s) coefficients, highest power first (a copy)."""
        return np.array(self.den)

    def response(self, omega: np.ndarray | float) -> np.ndarray:
        """Q(jω) from the coefficient arrays, ω in rad/s."""
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        return polyval_jw(self.num, w) / polyval_jw(self.den, w)

    def as_control(self):
        """Q as a ``control.TransferFunction`` (continuous time, s in rad/s)."""
        import control

        return control.tf(list(self.num), list(self.den))

    def q_sos(self) -> np.ndarray:
        """Q as cascaded second-order sections, rows ``[b0, b1, b2, a0, a1, a2]``.

        See :func:`~sea_design.synthesis.basis.sos_factor`; the product of the
        sections equals Q up to the root-finding error of the numerator.
        """
        return sos_factor(self.basis, self.num)

    @property
    def improvement(self) -> float | None:
        """Butterworth worst ``|Z|`` / synthesised worst ``|Z|`` (independent evaluation;
        with ``model="implemented"`` both on the loop that runs)."""
        if self.implemented is not None:
            return self.implemented.improvement
        if len(self.comparison) < 3:
            return None
        return self.comparison[1].worst_abs_z / self.comparison[2].worst_abs_z

    def to_dict(self) -> dict:
        out = self._base_dict()
        if self.sampled is not None:
            out["sampled"] = self.sampled.to_dict()
        out["model"] = self.model
        out["method"] = self.method
        if self.implemented is not None:
            out["implemented"] = self.implemented.to_dict()
        return out

    def _base_dict(self) -> dict:
        return {
            "kp": self.kp,
            "kd": self.kd,
            "band_hz": list(self.band_hz),
            "robustness": self.robustness,
            "objective": self.objective,
            "num": list(self.num),
            "den": list(self.den),
            "basis_poles_rad_s": list(self.basis.poles),
            "basis_damping": self.basis.damping,
            "theta": list(self.theta),
            "scale": self.scale,
            "q_dc": self.q_dc,
            "dc_gain": self.dc_gain,
            "certified": self.certified,
            "certificate": self.certificate.to_dict(),
            "robust": self.robust.to_dict(),
            "rounds": self.rounds,
            "objective_value": self.objective_value,
            "solver": self.solver,
            "solve_time_s": self.solve_time_s,
            "representation_error": self.representation_error,
            "butterworth_alpha": self.butterworth_alpha,
            "improvement": self.improvement,
            "comparison": [m.to_dict() for m in self.comparison],
            "notes": list(self.notes),
            "sos": self.q_sos().tolist(),
        }
