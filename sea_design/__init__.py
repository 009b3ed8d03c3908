"""sea-design: force-controller design for series elastic actuators.

The public API is re-exported here and loaded lazily, so ``import sea_design``
stays fast and the heavy libraries (casadi, sympy, cvxpy, dask, matplotlib)
are imported only by the functions that need them.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# public name -> defining submodule
_EXPORTS: dict[str, str] = {
    "Actuator": "actuator",
    "PDGains": "gains",
    "DobFilter": "gains",
    "BUTTERWORTH_DAMPING": "gains",
    "SeaDesignError": "errors",
    "InvalidParameter": "errors",
    "InfeasibleDesign": "errors",
    "CertificationError": "errors",
    "PDDesign": "tuning",
    "tune_pd": "tuning",
    "measured_bandwidth": "tuning",
    "lowest_bandwidth": "tuning",
    "tune_pd_arrays": "tuning_vec",
    "PDDesignArrays": "tuning_vec",
    "controlled_plant": "transfer",
    "controlled_impedance": "transfer",
    "dob_impedance": "transfer",
    "dob_torque_transfer": "transfer",
    "as_control": "transfer",
    "as_scipy": "transfer",
    "alpha_max": "passivity",
    "check_passivity": "passivity",
    "AlphaMaxResult": "passivity",
    "PassivityResult": "passivity",
    "Certificate": "passivity",
    "sweep": "sweep_engine",
    "discretize": "discrete",
    "DiscreteController": "discrete",
    "DiscreteControllerDesign": "discrete",
    "design_export": "export_files",
    "write_export": "export_files",
    "synthesize_q": "synthesis",
    "QSynthesis": "synthesis",
    "certify_q": "synthesis",
    "step_response": "simulate",
    "Environment": "simulate",
    "PrescribedMotion": "simulate",
    "coupling_study": "simulate_coupling",
    "identify_torque_transfer": "identify",
    "identify_impedance": "identify",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str) -> Any:
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'sea_design' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
