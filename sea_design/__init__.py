"""sea-design: force-controller design for series elastic actuators.

The public API is re-exported here and loaded lazily, so ``import sea_design``
stays fast and the heavy libraries (casadi, sympy, cvxpy, dask, matplotlib)
are imported only by the functions that need them.
"""

from __future__ import annotations

import importlib
from typing import Any

from ._aliases import install as _install_aliases
from ._version import __version__

_install_aliases()

# public name -> defining module (the user API; internals stay importable from
# their modules, see the README's layout section)
_EXPORTS: dict[str, str] = {
    # model
    "Actuator": "model.actuator",
    "ActuatorFile": "model.actuator_file",
    "PDGains": "model.gains",
    "DobFilter": "model.gains",
    "BUTTERWORTH_DAMPING": "model.gains",
    "controlled_plant": "model.transfer",
    "controlled_impedance": "model.transfer",
    "dob_impedance": "model.transfer",
    "dob_torque_transfer": "model.transfer",
    "as_control": "model.transfer",
    "as_scipy": "model.transfer",
    "sampled_loop_control": "model.control_interop",
    # errors
    "SeaDesignError": "errors",
    "InvalidParameter": "errors",
    "InfeasibleDesign": "errors",
    "CertificationError": "errors",
    "allow_large": "_limits",
    "InvalidData": "errors",
    "NotIdentifiable": "errors",
    # tuning
    "PDDesign": "tuning.pd",
    "tune_pd": "tuning.pd",
    "tune_implemented": "tuning.implemented",
    "implemented_map": "sweeps.implemented",
    "compare_methods": "tuning.implemented",
    "LoopStability": "tuning.stability",
    "certify_loop_stability": "tuning.stability",
    "measured_bandwidth": "tuning.pd",
    "lowest_bandwidth": "tuning.pd",
    "tune_pd_arrays": "tuning.vectorized",
    "PDDesignArrays": "tuning.vectorized",
    # passivity
    "alpha_max": "passivity.certify",
    "check_passivity": "passivity.certify",
    "AlphaMaxResult": "passivity.results",
    "PassivityResult": "passivity.results",
    "Certificate": "passivity.results",
    "ALPHA_STATUSES": "passivity.results",
    "UncertaintyBox": "passivity.robust_box",
    "RobustAlphaMaxResult": "passivity.robust",
    "RobustPassivityResult": "passivity.robust",
    "check_design": "passivity.implemented",
    "coupled_stability": "passivity.environments",
    "EnvironmentFamily": "passivity.environments",
    # sweeps
    "sweep": "sweeps.engine",
    "frontier": "sweeps.frontier",
    "FrontierResult": "sweeps.frontier_result",
    # discrete controller and C export
    "discretize": "discrete.design",
    "DiscreteController": "discrete.controller",
    "DiscreteControllerDesign": "discrete.design",
    "design_export": "export.bundle",
    "render_export": "export.bundle",
    "write_export": "export.files",
    "build_design": "pipeline",
    "write_design": "pipeline",
    "DesignResult": "design_result",
    "DeployedCertificate": "passivity.deployed",
    "certify_deployed": "passivity.deployed",
    # design report and robot file
    "render_report": "report.html",
    "write_report": "report.html",
    "load_robot": "robot.config",
    "build_robot": "robot.build",
    "write_robot": "robot.build",
    # synthesis
    "synthesize_q": "synthesis.synthesize",
    "QSynthesis": "synthesis.synthesize",
    "certify_q": "synthesis.basis",
    # virtual bench
    "step_response": "bench.simulation",
    "simulate": "bench.simulation",
    "Environment": "bench.simulation",
    "PrescribedMotion": "bench.simulation",
    "coupling_study": "bench.coupling",
    "identify_torque_transfer": "bench.identify",
    "identify_impedance": "bench.identify",
    # parameter estimation from measured data, actuator files
    "identify_actuator": "estimation.fit",
    "Identification": "estimation.result",
    "read_record": "estimation.records",
    "read_actuator_file": "model.actuator_file",
    "write_actuator_file": "model.actuator_file",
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
