"""The one tolerance table of the test suite.

Every numeric comparison in ``tests/`` takes its tolerance from here, so a
reader can see at a glance how tight each kind of check is and why.
"""

from __future__ import annotations

__all__ = ["TOL"]


class _Tolerances:
    # Exact rational arithmetic / symbolic identities: no error at all.
    exact = 0.0
    # Two float64 implementations of the same closed-form quantity
    # (e.g. generated Python vs. generated C double, root vs. CasADi).
    double_rel = 1e-12
    # Generated C compiled for float (single precision).
    float_rel = 1e-5
    # Float C (increment-form realization) in closed loop against the double
    # reference, relative to the step: measured <= 4e-5 up to 1 MHz.
    float_loop_rel = 1e-3
    # Tuning solved by two different solvers (bracketed root vs. IPOPT).
    solver_rel = 1e-9
    # A -3 dB crossing located numerically on |H_c| against the demand.
    bandwidth_rel = 1e-6
    # NLP (IPOPT) constraint satisfaction.
    nlp_rel = 1e-8
    # Certified alpha_max against the true value: never above, within this.
    alpha_abs = 1e-9
    # Discrete controller: C double vs. Python, sample by sample.
    c_double_abs = 1e-9
    # Dense frequency-grid references: relative error of a sampled minimum.
    grid_rel = 1e-6
    # Virtual bench (sampled at the control rate) -- see docs/virtual_bench.md:
    # delay-free bench bandwidth vs the demand (D filter, ZOH, Tustin shift it)
    bench_bandwidth_demand_rel = 0.05
    # sampled bench vs the continuous model with T/2 delay and the D filter
    bench_bandwidth_model_rel = 0.03
    # envelope growth-rate fit vs the model's unstable root
    bench_growth_rel = 0.05
    # identified impedance vs the model: magnitude (dB) and phase (deg)
    impedance_db_abs = 0.1
    impedance_deg_abs = 1.0
    # Runtime passivity layer (tests/test_passivity_layer.py):
    # bench (expm) vs the RK4 reference loop, spring torque with the layer on, N m
    layer_sim_abs = 1e-6
    # the layer's observed energy vs the RK4 integral of tau_k (-w_l) over 10 s (issue 15)
    layer_energy_rel = 0.01
    # RMS change of tau_k in free space / locked tracking with the layer on (issue 15)
    layer_free_space_rel = 0.05
    # The implemented-loop model (sea_design.model.sampled):
    # modified z-transform of the ZOH plant vs the closed-form step response;
    # at 4 kHz the modes e^{pT} ~ 1 cancel in (1 - z^-1), losing ~4 digits
    zoh_rel = 1e-10
    # model torque transfer vs a settled stepped sine on the bench (same arithmetic, LTI)
    loop_phasor_rel = 1e-6


TOL = _Tolerances()
