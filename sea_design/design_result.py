"""The typed result of ``sea-design design``: one object every surface is rendered from.

:class:`DesignResult` holds the demands, the actuator, the paper's gains and
the deployed ones (both measured on the loop that runs), every certificate,
the virtual-bench measurements and the findings. ``design.json`` is its
:meth:`~DesignResult.to_dict` (layout version :data:`SCHEMA_VERSION`, JSON
Schema in ``sea_design/schemas/design.schema.json``); the terminal table,
``report.html`` and the robot's ``index.html`` read its fields — no renderer
looks keys up.

"Deployed" always means the controller that is exported and runs: its gains
(``deployed.method``: "implemented" by default, tuned on the loop that runs),
its α and its discrete coefficients. "Paper" is the paper's corrected tuning
(eq. 13, delay-free), measured on the same loop for comparison.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from .discrete.design import DiscreteControllerDesign
from .model.actuator import Actuator
from .passivity.deployed import DeployedCertificate
from .passivity.deployed_robust import RobustDeployedCertificate
from .passivity.results import AlphaMaxResult, PassivityResult
from .passivity.robust_box import UncertaintyBox
from .tuning.robust_result import RobustTuning

__all__ = [
    "SCHEMA_VERSION",
    "Severity",
    "Finding",
    "Demands",
    "RobustDemand",
    "GainsOnLoop",
    "Deployed",
    "DelayedAlphaMax",
    "Certificates",
    "StepSummary",
    "BenchResult",
    "DesignResult",
]

#: Version of the layout of ``design.json`` (:meth:`DesignResult.to_dict`).
SCHEMA_VERSION = 2

Severity = Literal["action", "caution"]


@dataclass(frozen=True)
class Finding:
    """A finding that needs action (``severity="action"``) or attention (``"caution"``)."""

    severity: Severity
    title: str
    text: str

    def to_dict(self) -> dict[str, str]:
        return {"severity": self.severity, "title": self.title, "text": self.text}


#: Default half-width of the bandwidth band of a robust implemented tuning (±5 %).
ROBUST_BANDWIDTH_BAND = 0.05


@dataclass(frozen=True)
class RobustDemand:
    """A design for every plant of a box and every total delay of an interval.

    Attributes
    ----------
    box : UncertaintyBox
        The true plants (j_m, b_m, k) and total loop delays T_d (s).
    bandwidth_band : float
        Half-width of the band the robust implemented tuning holds the
        bandwidth in, relative to the demand (0.05: ±5 %).
    source : str
        Where the box comes from (given on the command line, or an actuator
        file's identified box and its delay interval).
    """

    box: UncertaintyBox
    bandwidth_band: float = ROBUST_BANDWIDTH_BAND
    source: str = "given"

    def to_dict(self) -> dict[str, Any]:
        return {
            "box": self.box.to_dict(),
            "bandwidth_band": self.bandwidth_band,
            "source": self.source,
        }


@dataclass(frozen=True)
class Demands:
    """What the user asked for (the names of the robot file's joint keys).

    ``wd_hz`` bandwidth, Hz; ``zd`` damping ratio; ``wq_hz``, ``zq`` the DOB
    filter's cutoff (Hz) and damping; ``rate_hz`` the control rate, Hz;
    ``alpha`` the DOB gain (None: the certified one); ``d_filter_hz`` the
    D-filter cutoff (None: the default); ``method`` the tuning; ``peak_db``
    the demanded peak (None: the delay-free design's); the step (N·m, Hz) and
    the identification's periods per sine; ``robust`` the box the design is
    made and certified for (None: the nominal plant only; then absent from
    ``to_dict()``).
    """

    wd_hz: float
    zd: float
    wq_hz: float
    zq: float
    rate_hz: float
    alpha: float | None
    d_filter_hz: float | None
    method: str
    solver: str
    peak_db: float | None
    allow_nonpassive: bool
    step_amplitude: float
    step_filter_hz: float
    periods: float
    passivity_layer: bool
    robust: RobustDemand | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in self.__dict__.items() if k != "robust"}
        if self.robust is not None:
            out["robust"] = self.robust.to_dict()
        return out


@dataclass(frozen=True)
class GainsOnLoop:
    """A gain set and what it does on the loop that runs (sampled, delays, D filter).

    ``bandwidth_hz`` and ``peak_db`` are the exact sampled model's (−3 dB re
    0 dB, and the peak of |τ_k/τ_d|); ``stable`` is exact (Schur–Cohn).
    ``feasible=False``: the tuning refused the demand (``reason``).
    """

    method: str
    feasible: bool
    kp: float | None = None
    kd: float | None = None
    alpha: float | None = None
    bandwidth_hz: float | None = None
    peak_db: float | None = None
    stable: bool | None = None
    spectral_radius: float | None = None
    reason: str = ""

    @classmethod
    def from_comparison(cls, method: str, d: dict[str, Any]) -> GainsOnLoop:
        """From one entry of :func:`sea_design.tuning.implemented.compare_methods`."""
        if not d.get("feasible"):
            return cls(method, False, reason=str(d.get("reason", "")))
        return cls(
            method,
            True,
            float(d["kp"]),
            float(d["kd"]),
            float(d["alpha"]),
            None if d.get("bandwidth_hz") is None else float(d["bandwidth_hz"]),
            None if d.get("peak_db") is None else float(d["peak_db"]),
            bool(d["stable"]),
            None if d.get("spectral_radius") is None else float(d["spectral_radius"]),
        )

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Deployed:
    """The controller that is exported and runs.

    Attributes
    ----------
    method : str
        How its gains were tuned ("implemented": on the loop that runs).
    kp, kd : float
        K_P, K_D (s).
    alpha : float
        The DOB gain; ``alpha_source`` says where it comes from.
    rate_hz, d_filter_hz : float
        Sample rate and D-filter cutoff, Hz.
    prewarp_hz : float
        The Tustin prewarp frequency, Hz: the delay-free continuous −3 dB
        bandwidth of these gains (``delay_free_bandwidth_hz``), not the demand.
    loop : GainsOnLoop
        The same gains measured on the loop that runs (exact sampled model).
    tuning : dict
        The tuning's full record (:meth:`~sea_design.tuning.PDDesign.to_dict`).
    controller : dict
        The exported coefficients (:meth:`~sea_design.discrete.DiscreteControllerDesign.to_dict`).
    robust_tuning : RobustTuning or None
        The robust implemented tuning's record (a box was asked for), with its guarantee.
    """

    method: str
    kp: float
    kd: float
    alpha: float
    alpha_source: str
    rate_hz: float
    d_filter_hz: float
    prewarp_hz: float
    delay_free_bandwidth_hz: float
    loop: GainsOnLoop
    tuning: dict[str, Any] = field(default_factory=dict)
    controller: dict[str, Any] = field(default_factory=dict)
    robust_tuning: RobustTuning | None = None

    def to_dict(self) -> dict[str, Any]:
        # robust_tuning is in ``tuning`` (the PDDesign's record) already
        skip = ("loop", "controller", "robust_tuning")
        out = {k: v for k, v in self.__dict__.items() if k not in skip}
        out["loop"] = self.loop.to_dict()
        return out


@dataclass(frozen=True)
class DelayedAlphaMax:
    """α_max with the actuator's delays and the D filter (eq. 7, continuous; context).

    ``result`` is None when the actuator has no delays (``status``
    "no delays") or the certificate failed (``status`` "failed: ...").
    """

    status: str
    result: AlphaMaxResult | None = None

    @property
    def none_passive(self) -> bool:
        r = self.result
        return r is not None and bool(r.certificate.details.get("no_alpha_passive"))

    def to_dict(self) -> dict[str, Any]:
        return {"status": self.status, **({} if self.result is None else self.result.to_dict())}


@dataclass(frozen=True)
class Certificates:
    """Every certificate of a design, the loop that runs first.

    Attributes
    ----------
    deployed_loop : DeployedCertificate
        The exported controller on the sampled plant with its delays: verdict,
        b*, delay margin, contact stability. The one that speaks of the hardware.
    delay_free : AlphaMaxResult
        α_max of the deployed gains on the delay-free continuous model (eq. 28, exact).
    delayed : DelayedAlphaMax
        α_max with delays (eq. 7, continuous).
    chosen_alpha : PassivityResult
        The verdict on the deployed α on the delay-free model (with the damping
        still needed, ``deficit``, when it is not passive).
    paper_delay_free : AlphaMaxResult or None
        α_max of the paper's corrected gains on the delay-free model (the
        quantity the paper quotes); None when the corrected tuning refused.
    deployed_loop_robust : RobustDeployedCertificate or None
        The same controller certified for every plant and delay of the
        design's box (``demands.robust``): robust b*, delay margin, contact.
        None when no box was asked for (and then absent from ``to_dict()``).
    """

    deployed_loop: DeployedCertificate
    delay_free: AlphaMaxResult
    delayed: DelayedAlphaMax
    chosen_alpha: PassivityResult
    paper_delay_free: AlphaMaxResult | None = None
    deployed_loop_robust: RobustDeployedCertificate | None = None

    @property
    def alpha_passive_delay_free(self) -> bool:
        """The deployed α is certified passive on the delay-free model."""
        return bool(self.chosen_alpha.passive)

    def to_dict(self) -> dict[str, Any]:
        out = {
            "deployed_loop": self.deployed_loop.to_dict(),
            "delay_free": self.delay_free.to_dict(),
            "delayed": self.delayed.to_dict(),
            "alpha_passive_delay_free": self.alpha_passive_delay_free,
            "chosen_alpha": self.chosen_alpha.to_dict(),
            "paper_delay_free": None
            if self.paper_delay_free is None
            else self.paper_delay_free.to_dict(),
        }
        if self.deployed_loop_robust is not None:
            out["deployed_loop_robust"] = self.deployed_loop_robust.to_dict()
        return out


@dataclass(frozen=True)
class StepSummary:
    """The locked-output step on the virtual bench (N·m, s)."""

    amplitude_Nm: float
    filter_hz: float
    overshoot_pct: float
    peak_Nm: float
    rise_time_s: float | None
    settling_time_s: float | None
    steady_state_error_Nm: float
    saturation_fraction: float

    def to_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class BenchResult:
    """What the virtual bench measured with the exported controller.

    Attributes
    ----------
    bandwidth_hz : float or None
        −3 dB (re 0 dB) of the identified τ_k/τ_d, Hz; None: not 3 dB down by
        ``top_frequency_hz``.
    top_frequency_hz : float
        The highest identified frequency, Hz.
    peak_db : float
        Peak of the identified |τ_k/τ_d|, dB.
    model_bandwidth_hz : float or None
        The exact sampled model's −3 dB bandwidth with the deployed gains, Hz.
    delay_free_bandwidth_hz : float or None
        The same gains on the delay-free continuous model (no D filter), Hz:
        what the paper's model says of them (context, not the loop that runs).
    impedance_max_phase_deg, impedance_max_phase_deg_alpha0 : float
        Max phase of the identified impedance at α and at α = 0, degrees (> 90: not passive).
    model_impedance_max_phase_deg : float
    max_saturation_fraction : float
        Largest fraction of samples at τ_max in the identification.
    delays_samples : tuple of int
    delay_rounding_s : tuple of float
    plant : str
    periods : float
    step : StepSummary
    torque, impedance : dict
        The identified points (frequencies, magnitudes, phases, spread).
    """

    bandwidth_hz: float | None
    top_frequency_hz: float
    peak_db: float
    model_bandwidth_hz: float | None
    delay_free_bandwidth_hz: float | None
    impedance_max_phase_deg: float
    impedance_max_phase_deg_alpha0: float
    model_impedance_max_phase_deg: float
    max_saturation_fraction: float
    delays_samples: tuple[int, ...]
    delay_rounding_s: tuple[float, ...]
    plant: str
    periods: float
    step: StepSummary
    torque: dict[str, Any] = field(default_factory=dict)
    impedance: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = dict(self.__dict__)
        out["delays_samples"] = list(self.delays_samples)
        out["delay_rounding_s"] = list(self.delay_rounding_s)
        out["step"] = self.step.to_dict()
        return out


@dataclass(frozen=True)
class DesignResult:
    """Everything ``sea-design design`` concluded about one controller (see the module).

    ``files`` (the written files) is filled in by
    :func:`sea_design.pipeline.write_design`; ``provenance`` holds the export's
    records of the passivity layer and the input guard.
    """

    demands: Demands
    actuator: Actuator
    paper: GainsOnLoop
    deployed: Deployed
    certificates: Certificates
    bench: BenchResult
    warnings: tuple[Finding, ...]
    passivity_layer: dict[str, Any] | None = None
    input_guard: dict[str, Any] | None = None
    notes: tuple[str, ...] = ()
    files: tuple[str, ...] = ()

    tool: str = "sea-design design"
    schema_version: int = SCHEMA_VERSION

    @property
    def n_action(self) -> int:
        """Number of findings that need action."""
        return sum(w.severity == "action" for w in self.warnings)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the content of ``design.json``."""
        return {
            "schema_version": self.schema_version,
            "tool": self.tool,
            "actuator": self.actuator.to_dict(),
            "demands": self.demands.to_dict(),
            "deployed": self.deployed.to_dict(),
            "paper": self.paper.to_dict(),
            "certificates": self.certificates.to_dict(),
            "bench": self.bench.to_dict(),
            "warnings": [w.to_dict() for w in self.warnings],
            "controller": self.deployed.controller,
            "passivity_layer": self.passivity_layer,
            "input_guard": self.input_guard,
            "notes": list(self.notes),
            "files": list(self.files),
        }

    def to_control(self) -> Any:
        """The deployed discrete controller as python-control objects (``dt`` = 1/rate)."""
        return DiscreteControllerDesign.from_dict(self.deployed.controller).to_control()
