"""The defaults the flags show in ``--help``, without importing the modules that define them.

The argument parsers import only light modules (``sea-design --help`` answers
without numpy, scipy, casadi, cvxpy, flint or matplotlib); these values are
copies of the defaults of the design stack, and ``tests/test_cli_startup.py``
checks each against its source, so they cannot drift apart.
"""

from __future__ import annotations

__all__ = ["TABLE_I", "PASSIVITY_LAYER", "SAMPLED_MARGIN"]

#: :meth:`sea_design.Actuator.symbitron`: Table I with its measured delays (SI).
TABLE_I: dict[str, float] = {
    "jm": 0.9851,
    "bm": 1.9702,
    "k": 1534.0,
    "ti": 1e-3,
    "to": 2e-3,
    "tau_max": 225.0,
}

#: The fields of :class:`sea_design.discrete.passivity_layer.PassivityLayer` (its defaults).
PASSIVITY_LAYER: dict[str, float] = {
    "energy_tolerance": 1e-4,
    "energy_capacity": 1.0,
    "max_attenuation": 1.0,
    "velocity_limit": 1e3,
}

#: :data:`sea_design.synthesis.sampled.DEFAULT_SAMPLED_MARGIN`.
SAMPLED_MARGIN = 0.02
