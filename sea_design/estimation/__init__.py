"""Parameter estimation from measured bench data: j_m, b_m, k, T_d with their uncertainty.

Distinct from :mod:`sea_design.bench.identify`, which *measures* frequency
responses on the virtual bench by running simulations: this package *fits*
the model of eq. (1) (with the hardware's hold and delay) to data measured
anywhere and returns estimates, covariance and an uncertainty box for the
design (records → predict [friction] → fit [covariance] → result).
"""

from __future__ import annotations

from .covariance import WHITENESS_THRESHOLD, ljung_box, newey_west
from .fit import (
    COVARIANCE_METHODS,
    DEFAULT_MAX_DELAY_S,
    DEFAULT_MAX_RELATIVE_SE,
    FRICTION_MODELS,
    identify_actuator,
)
from .friction import coulomb_torque_prediction
from .predict import (
    ClosedLoopModel,
    controller_command,
    free_response_basis,
    load_controller_design,
    open_loop_response,
    torque_prediction,
)
from .records import (
    CLOSED_LOOP_COLUMNS,
    FREQUENCY_COLUMNS,
    JITTER_MAX,
    MIN_SAMPLES,
    TIME_SERIES_COLUMNS,
    FrequencyRecord,
    TimeSeriesRecord,
    read_record,
)
from .result import PARAMETERS, PLANT_PARAMETERS, UNITS, Identification

__all__ = [
    "identify_actuator",
    "Identification",
    "TimeSeriesRecord",
    "FrequencyRecord",
    "read_record",
    "load_controller_design",
    "ClosedLoopModel",
    "controller_command",
    "torque_prediction",
    "free_response_basis",
    "open_loop_response",
    "coulomb_torque_prediction",
    "ljung_box",
    "newey_west",
    "WHITENESS_THRESHOLD",
    "FRICTION_MODELS",
    "COVARIANCE_METHODS",
    "PARAMETERS",
    "PLANT_PARAMETERS",
    "UNITS",
    "TIME_SERIES_COLUMNS",
    "CLOSED_LOOP_COLUMNS",
    "FREQUENCY_COLUMNS",
    "MIN_SAMPLES",
    "JITTER_MAX",
    "DEFAULT_MAX_DELAY_S",
    "DEFAULT_MAX_RELATIVE_SE",
]
