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
    # A Tustin image (expanded coefficients) against the substitution s = c(z - 1)/(z + 1)
    # evaluated directly, random transfer functions up to order 5 with coefficients over
    # four decades: the expansion's rounding grows with c^n and the cancellation.
    tustin_rel = 1e-9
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
    # Robust alpha_max (uncertainty box): a float evaluation of Re Z of eq. (7) decides
    # the sign only beyond its rounding error, so "no violation" means Re Z >= -this*|Z|
    # (at the certified alpha the worst corner touches 0: ~1e-16 |Z| is rounding)
    re_z_sign_rel = 1e-12
    # eq. (7) with Delta_H vs the linear solve of Fig. 2's signal equations (same model)
    loop_solve_rel = 1e-12
    # Implemented tuning (sea_design.tuning.implemented), see docs/implemented_tuning.md:
    # the acceptance target of issue 12 (bandwidth within 3 %, peak within 0.5 dB), used
    # where the measurement itself is coarse (stepped sines at the paper's 2 Hz spacing,
    # linear interpolation of the crossing)
    implemented_bandwidth_rel = 0.03
    implemented_peak_db_abs = 0.5
    # the tuned loop measured by an independent simulation (impulse response of the
    # closed loop, DTFT): agreement with the demand (IPOPT 1e-10 dB, DTFT truncation)
    implemented_reference_rel = 1e-6
    implemented_reference_db_abs = 1e-5
    # NLP loop formula (Tustin blocks at s = j c tan(wT/2)) vs the realization read off
    # the controller's step (SampledLoop): two computations of the same response
    loop_formula_rel = 1e-9
    # the alpha fixed point warm-started from the previous step's gains vs the full solve at
    # every step: the same NLP solution (IPOPT 1e-10; measured <= 2e-10 on 204 demands)
    warm_start_gains_rel = 1e-8
    # Sampled-data passivity (sea_design.passivity.sampled):
    # K_y / kappa from the exact coefficients vs the realization read off the float
    # controller step (its unit-state steps round; the DOB loop near z = 1 amplifies it)
    sampled_kappa_rel = 1e-9
    # Colgate & Schenkel's boundary K T/2 + |B| vs the certified bracket of b*
    # (the requirement: within 1 %)
    sampled_colgate_rel = 0.01
    # The frontier's worst |G00| (product form from the exact coefficients) vs the
    # direct form from the realization read off the controller's step: kappa's 1e-9
    frontier_impedance_rel = 1e-8
    # The box kernel (sea_design.passivity.sampled_box: Taylor models, truncated alias sums
    # and tail bounds) on a thin cell vs the per-plant closed form (SampledOperator.criterion),
    # relative to max(|phi|, B) (phi crosses 0 near b*): the requirement
    box_kernel_rel = 1e-3
    # ... on a wide cell (j_m ±1 %, b_m ±3 %, k ±1 %, T_d ±20 us, theta ±0.5 rad/s): its lower
    # bound below the least closed-form value sampled inside, relative to max(|phi|, B)
    # (measured <= 7 %: the first-order range of the cell)
    box_cell_rel = 0.1
    # ... on a theta cell of +-0.05 rad/s (the plant a point): below the least closed-form
    # value at its ends and centre (measured <= 0.8 %, at 10-25 rad/s where phi bends most)
    box_theta_cell_rel = 0.02
    # The box kernel's |T|^2/|T(0)|^2 on a thin cell vs SampledLoop's state-space torque
    # response (relative to max(ratio, 1e-2); measured ~1e-6: the alias tails and rounding)
    box_transfer_rel = 1e-4
    # Identification from bench data (sea_design.estimation), issue 14:
    # the fitter's ZOH + fractional-delay prediction vs solve_ivp of eq. (1) with the
    # held, shifted input (DOP853 at rtol 1e-11; relative to the record's peak)
    identify_reference_rel = 1e-9
    # ... and vs the aliasing sum of H(jw) (3000 terms each side)
    identify_aliasing_rel = 1e-8
    # estimates from 100 noisy simulated records: the acceptance limits
    identify_jm_k_rel = 0.01
    identify_bm_rel = 0.05
    identify_delay_abs = 1e-4  # s
    # least fraction of records whose 95 % intervals (and box) cover the truth
    identify_coverage_min = 0.90
    # alpha_max re-designed from the estimates vs from the truth (relative)
    identify_alpha_rel = 0.01
    # noise-free data: the fit reproduces the truth to the optimizer's tolerance
    identify_exact_rel = 1e-6
    # Designs stacked into one criterion pass (sea_design.passivity.sampled_stack) vs each
    # design's own criterion_box, relative to max(|f|, B): the same operations, except that
    # a per-design constant added to a Taylor model takes the exact sum rule in the stack
    # (it is an array there): lower bounds tighter by rounding (measured <= 1.5e-13), centre
    # bounds equal (measured bit for bit); numpy does not promise bit-equal ufunc results
    # across array lengths, so both are compared to rounding
    stacked_enclosure_rel = 1e-11
    # The b* search's split float criterion (explicit aliases, rescaled closed-form
    # remainder) against a direct alias sum, relative to the larger of |f| and the
    # |κ|² g_aa g_bb it cancels, θ by θ; and against the float closed forms, whose
    # partial fractions lose digits at small B (measured 1.4e-7)
    alias_split_rel = 1e-8
    alias_closed_rel = 1e-6
    # A small SOCP through the synthesis solver fallbacks (SCS's bounded settings included:
    # a first-order method, it stops at ~1e-4 relative)
    solver_fallback_rel = 1e-3


TOL = _Tolerances()
