"""The SEA model: actuator (eqs. 1-3) and its TOML file, gains, DOB filter, responses (2-7)."""

from __future__ import annotations

from .actuator import Actuator
from .actuator_file import ActuatorFile, actuator_file_text, read_actuator_file, write_actuator_file
from .gains import BUTTERWORTH_DAMPING, DobFilter, Gains, PDGains
from .transfer import (
    as_control,
    as_scipy,
    controlled_impedance,
    controlled_plant,
    dob_filter_response,
    dob_impedance,
    dob_torque_transfer,
    model_error,
    nominal_plant,
    normalized_parameters,
    pd_response,
)

__all__ = [
    "Actuator",
    "ActuatorFile",
    "read_actuator_file",
    "write_actuator_file",
    "actuator_file_text",
    "Gains",
    "PDGains",
    "DobFilter",
    "BUTTERWORTH_DAMPING",
    "pd_response",
    "controlled_plant",
    "controlled_impedance",
    "nominal_plant",
    "dob_filter_response",
    "dob_impedance",
    "dob_torque_transfer",
    "model_error",
    "normalized_parameters",
    "as_control",
    "as_scipy",
]
