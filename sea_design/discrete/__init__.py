"""The discrete controller of Fig. 2: Tustin coefficients as data and the reference step.

Data flows tustin → sections → design (:func:`discretize`) → controller
(:class:`DiscreteController`, the arithmetic of the generated C; the runtime
passivity layer of ``step_pc`` in :mod:`.passivity_layer`); :mod:`.precision`
says whether single precision can run it.
"""

from __future__ import annotations

from .bilinear import (
    D_FILTER_BANDWIDTH_FACTOR,
    D_FILTER_RATE_CAP,
    D_FILTER_RATE_FRACTION,
    MIN_RATE_FACTOR,
    check_rate_rule,
    default_d_filter_hz,
    tustin,
    tustin_constant,
    tustin_delta,
)
from .controller import (
    FAULT_COUNT_MAX,
    FAULT_DESIRED,
    FAULT_LATCHED,
    FAULT_MEASURED,
    FAULT_NUMERIC,
    FAULT_VELOCITY,
    STATE_LIMIT,
    DiscreteController,
    GeneralDiscreteController,
    clip_with_antiwindup,
    delta_update,
)
from .design import (
    COEFFICIENT_DESCRIPTIONS,
    FAULT_HOLD_S,
    INPUT_LIMIT_FACTOR,
    INPUT_LIMIT_UNLIMITED,
    SOS_COEFFICIENT_DESCRIPTIONS,
    DiscreteControllerDesign,
    FilterStage,
    GeneralDiscreteDesign,
    Realization,
    default_fault_hold_samples,
    default_input_limit,
    discretize,
    discretize_general,
)
from .passivity_layer import PassivityLayer, PassivityLayerDesign, layer_design
from .precision import (
    FLOAT_MAX_ERROR,
    FLOAT_MAX_ROUNDOFF,
    FLOAT_UNIT_ROUNDOFF,
    float_coefficient_error,
    float_precision_report,
    float_roundoff_error,
)
from .sections import (
    butterworth_sos,
    check_q_sos,
    pair_sections,
    qhinv_factors,
    section_pole_hz,
    sos_response,
)

__all__ = [
    "DiscreteController",
    "GeneralDiscreteController",
    "clip_with_antiwindup",
    "delta_update",
    "FAULT_COUNT_MAX",
    "FAULT_DESIRED",
    "FAULT_LATCHED",
    "FAULT_MEASURED",
    "FAULT_NUMERIC",
    "FAULT_VELOCITY",
    "STATE_LIMIT",
    "PassivityLayer",
    "PassivityLayerDesign",
    "layer_design",
    "COEFFICIENT_DESCRIPTIONS",
    "SOS_COEFFICIENT_DESCRIPTIONS",
    "FLOAT_MAX_ERROR",
    "DiscreteControllerDesign",
    "GeneralDiscreteDesign",
    "FilterStage",
    "Realization",
    "discretize",
    "discretize_general",
    "float_coefficient_error",
    "float_roundoff_error",
    "float_precision_report",
    "FLOAT_UNIT_ROUNDOFF",
    "FLOAT_MAX_ROUNDOFF",
    "FAULT_HOLD_S",
    "INPUT_LIMIT_FACTOR",
    "INPUT_LIMIT_UNLIMITED",
    "default_fault_hold_samples",
    "default_input_limit",
    "butterworth_sos",
    "check_q_sos",
    "pair_sections",
    "qhinv_factors",
    "section_pole_hz",
    "sos_response",
    "D_FILTER_BANDWIDTH_FACTOR",
    "D_FILTER_RATE_CAP",
    "D_FILTER_RATE_FRACTION",
    "MIN_RATE_FACTOR",
    "check_rate_rule",
    "default_d_filter_hz",
    "tustin",
    "tustin_constant",
    "tustin_delta",
]
