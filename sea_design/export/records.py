"""The records of an export's ``design.json`` that do not depend on how it was designed:
the tool, the discretization, the input guard and the runtime passivity layer."""

from __future__ import annotations

from typing import Any

from .._version import __version__
from ..discrete.bilinear import MIN_RATE_FACTOR
from ..discrete.design import DiscreteControllerDesign

__all__ = [
    "input_guard_record",
    "passivity_layer_record",
    "runtime_records",
    "tool_record",
    "discretization_record",
]


def input_guard_record(design: DiscreteControllerDesign) -> dict[str, Any]:
    """What the step does with invalid inputs (for design.json)."""
    return {
        "input_limit_Nm": design.input_limit,
        "fault_hold_samples": design.fault_hold_samples,
        "invalid": "NaN, +-inf or |x| > input_limit (tau_desired, tau_measured; omega_motor "
        "beyond the layer's velocity_limit)",
        "on_invalid": "the last valid value of that input is used and the fault bit is set",
        "latch": "more than fault_hold_samples invalid samples in a row: FAULT_LATCHED, "
        "command 0, state frozen until reset",
        "numeric": "a state whose sum of magnitudes exceeds 1e30 (or is NaN): zeroed, "
        "FAULT_NUMERIC latched, command 0",
        "fault_bits": {"desired": 1, "measured": 2, "velocity": 4, "latched": 8, "numeric": 16},
        "doc": "docs/c_export.md",
    }


def passivity_layer_record(design: DiscreteControllerDesign) -> dict[str, Any] | None:
    """The passivity layer's parameters, coefficients, guarantees and assumptions (design.json)."""
    lay = design.passivity_layer
    if lay is None:
        return None
    return {
        "step": "PREFIX_step_pc(c, tau_desired, tau_measured, omega_motor)",
        **lay.to_dict(),
        "observer": "E = sum (tau_bar - tau_d_bar)(dtau/k - T omega_m_bar) = integral of "
        "(tau_k - tau_d)(-omega_l) dt with omega_l = omega_m - dtau_k/dt / k (midpoint rule, "
        "delayed measurements)",
        "controller": "account W = E - (tau - tau_d)^2/2k (increments -T (tau_bar - "
        "tau_d_bar) omega_m_bar), capped at energy_capacity, never forgiven (repaid by "
        "dissipation, cleared by reset); W < 0: u -> tau_d + (1 - gamma)(u - tau_d), "
        "gamma = min(max_attenuation, -W/energy_tolerance), then the torque limit",
        "guarantees": [
            "while the tank is not negative the command equals PREFIX_step's exactly",
            "while the tank is below -energy_tolerance (and max_attenuation = 1) the motor "
            "torque is the demanded torque tau_d (clipped): the controller does no feedback "
            "work, and the SEA's port is passive about that torque (eq. 3)",
            "the command stays within +-tau_max; the states see the reference consistent "
            "with it (no DOB windup)",
        ],
        "not_guaranteed": [
            "passivity of the true port: the observer integrates the port energy as seen "
            "through the sensors, T_o late and at their resolution",
            "the energy generated during the reaction time (about T_o + T_i + one sample) "
            "before the faded command reaches the motor",
            "decay of an oscillation the environment does not damp: the layer stops the "
            "actuator from feeding it (it cannot dissipate at the loop's witness frequency "
            "through the motor, docs/passivity_layer.md)",
            "torque tracking while the layer is active (the command is faded toward tau_d)",
            "passivity when tau_d varies fast (its work is not counted)",
        ],
        "assumptions": [
            "omega_motor and tau_measured are sampled at the same instant (same delay)",
            "the spring stiffness k of the design is the true one (velocity estimate)",
            "the random walk of the sensors' energy noise stays below energy_tolerance "
            "(else the layer acts spuriously, benignly: the command fades to tau_d)",
        ],
        "doc": "docs/passivity_layer.md",
    }


def runtime_records(design: DiscreteControllerDesign) -> dict[str, Any]:
    return {
        "input_guard": input_guard_record(design),
        "passivity_layer": passivity_layer_record(design),
    }


def tool_record() -> dict[str, str]:
    return {"name": "sea-design", "version": __version__, "renderer": "sea_design.export.render"}


def discretization_record(design: DiscreteControllerDesign, method: str) -> dict[str, Any]:
    return {
        "method": method,
        "prewarp_hz": design.prewarp_hz,
        "rule_rate": f"rate_hz >= {MIN_RATE_FACTOR:g} x wd_hz",
        "algebraic_loop": "closed form through the product of the Q stages' "
        "feedthroughs, no added delay",
        "anti_windup": "DOB input cascade Q and PD state see the torque reference "
        "consistent with the saturated command",
        **design.to_dict(),
    }
