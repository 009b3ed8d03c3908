"""Certified passivity of the apparent impedance: exact (eq. 28), delayed (eq. 7), vectorized,
robust over a box of true plants, and of the implemented (sampled, delayed) loop."""

from __future__ import annotations

from .certify import alpha_max, check_passivity, default_band
from .delayed import (
    ALPHA_TOL,
    DelayAlphaMax,
    DelayCheck,
    DelayModel,
    alpha_max_delay,
    check_delay,
    delay_model,
)
from .deployed_robust import (
    PlantPoint,
    RobustDampingBracket,
    RobustDelayMargin,
    RobustDeployedCertificate,
    certify_deployed_robust,
    robust_delay_margin,
    robust_env_damping,
)
from .environments import (
    HUMAN_CONTACT,
    CoupledStability,
    EnvironmentFamily,
    coupled_stability,
    parse_environment_family,
)
from .implemented import (
    DelayMargin,
    ImplementedVerdict,
    SampledAlphaMax,
    alpha_max_sampled,
    check_design,
    delay_margin_sampled,
)
from .margins import delay_margin_continuous
from .rational import (
    RationalAlphaMax,
    RationalCheck,
    RationalModel,
    alpha_max_rational,
    check_rational,
    normalized_model,
    rational_model,
)
from .results import ALPHA_STATUSES, AlphaMaxResult, AlphaStatus, Certificate, PassivityResult
from .robust import (
    RobustAlphaMaxResult,
    RobustPassivityResult,
    robust_alpha_max,
    robust_alpha_max_normalized,
    robust_check,
)
from .robust_box import UncertaintyBox
from .sampled import (
    DampingBracket,
    SampledCheck,
    SampledWitness,
    check_sampled,
    env_damping_bracket,
)
from .sampled_port import SampledPort, actuator_port, virtual_wall_port
from .vectorized import EPS_BRACKET, NOT_COMPUTED, alpha_max_arrays

__all__ = [
    "ALPHA_STATUSES",
    "AlphaStatus",
    "Certificate",
    "AlphaMaxResult",
    "PassivityResult",
    "alpha_max",
    "check_passivity",
    "default_band",
    "RationalModel",
    "rational_model",
    "normalized_model",
    "alpha_max_rational",
    "check_rational",
    "RationalAlphaMax",
    "RationalCheck",
    "DelayCheck",
    "DelayAlphaMax",
    "check_delay",
    "alpha_max_delay",
    "DelayModel",
    "delay_model",
    "ALPHA_TOL",
    "alpha_max_arrays",
    "EPS_BRACKET",
    "UncertaintyBox",
    "RobustAlphaMaxResult",
    "RobustPassivityResult",
    "robust_alpha_max",
    "robust_check",
    "robust_alpha_max_normalized",
    "NOT_COMPUTED",
    "SampledPort",
    "actuator_port",
    "virtual_wall_port",
    "SampledCheck",
    "SampledWitness",
    "DampingBracket",
    "check_sampled",
    "env_damping_bracket",
    "DelayMargin",
    "ImplementedVerdict",
    "SampledAlphaMax",
    "check_design",
    "delay_margin_sampled",
    "alpha_max_sampled",
    "delay_margin_continuous",
    "EnvironmentFamily",
    "HUMAN_CONTACT",
    "CoupledStability",
    "coupled_stability",
    "parse_environment_family",
    "PlantPoint",
    "RobustDampingBracket",
    "RobustDelayMargin",
    "RobustDeployedCertificate",
    "certify_deployed_robust",
    "robust_env_damping",
    "robust_delay_margin",
]
