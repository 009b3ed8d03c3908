"""Maps of the implemented loop over j_m/b_m, ω_d and ζ_d: b* or α_max(B).

Unlike the normalized α_max of eq. (28), the sampled loop depends on the
absolute parameters: at each point the actuator is the given one with
j_m = (j_m/b_m)·b_m (b_m and k kept), the PD is tuned for (ω_d, ζ_d)
(``method="corrected"``: the paper's eq. 13 on the delay-free model;
``"implemented"``: on the loop that runs at ``rate_hz`` with the delays, for
the DOB gain it is deployed with, as ``sea-design design`` tunes), the
controller is discretized at ``rate_hz`` with the DOB gain ``alpha`` (default:
the point's certified delay-free α_max; implemented: the fixed point
α = α_max(gains(α)) the gains were tuned for) and certified with
:mod:`sea_design.passivity.sampled`. Each point takes up to seconds (measured on
Table I at 1 kHz, b*: 0.57 s a point with the corrected gains, 0.27 s with the
implemented ones, tuning included; the implemented method is not slower here):
this is for small grids (``workers`` local processes help).
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor
from typing import Literal

import numpy as np

from .._validate import nonnegative, positive
from ..errors import SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import BUTTERWORTH_DAMPING, DobFilter

__all__ = ["SAMPLED_VARIABLES", "sampled_map", "sampled_point"]

Metric = Literal["env-damping", "alpha-max"]

#: output variables: name -> (long name, units)
SAMPLED_VARIABLES = {
    "env_damping_needed": (
        "b*: proven upper bound of the damping for a passive coupling",
        "N m s/rad",
    ),
    "env_damping_needed_lower": ("proven lower bound of b*", "N m s/rad"),
    "env_damping_first_harmonic": ("damping a single sinusoid needs, -min Re G00", "N m s/rad"),
    "alpha_max": ("alpha_max of the implemented loop with the environment damping", "1"),
    "alpha_upper": ("alpha proven not passive with the environment damping", "1"),
    "alpha": ("DOB gain of the deployed controller (b* maps)", "1"),
    "certified": ("both ends of the reported bracket are proven", "1"),
    "feasible": ("the PD demand is feasible (K_P > 0, K_D >= 0) and discretizable", "1"),
    "kp": ("K_P of the certified controller", "1"),
    "kd": ("K_D of the certified controller", "s"),
}


def sampled_point(args: tuple) -> dict[str, float]:
    """One grid point (a pure function of its arguments; picklable for worker processes)."""
    from ..discrete.design import discretize
    from ..passivity.certify import alpha_max as certified_alpha_max
    from ..passivity.implemented import alpha_max_sampled
    from ..passivity.sampled import env_damping_bracket
    from ..passivity.sampled_port import actuator_port
    from ..tuning.pd import tune_pd

    base, tau, wd, zd, q, rate, metric, b, alpha, method = args
    nan = math.nan
    out = dict.fromkeys(SAMPLED_VARIABLES, nan)
    out["certified"] = 0.0
    out["feasible"] = 0.0
    act = Actuator(tau * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
    try:
        if method == "implemented":  # as design_export(method="implemented") tunes
            pd = tune_pd(
                act,
                wd,
                zd,
                method="implemented",
                rate_hz=rate,
                alpha="max" if alpha is None else alpha,
                q=q,
            )
            tuned_for = pd.alpha if alpha is None else alpha
            assert tuned_for is not None  # the implemented tuning records its alpha
            a = float(tuned_for)
        else:
            pd = tune_pd(act.without_delays(), wd, zd)
            if alpha is None:  # the point's certified delay-free alpha_max (0: none passive)
                a = (
                    certified_alpha_max(act.without_delays(), pd, q.cutoff_hz, q.damping).alpha
                    or 0.0
                )
            else:
                a = alpha
        out.update(kp=pd.kp, kd=pd.kd)
        if metric == "env-damping":
            design = discretize(act, pd, a, q, rate)
            br = env_damping_bracket(actuator_port(design, act))
            out.update(
                env_damping_needed=br.upper,
                env_damping_needed_lower=br.lower,
                env_damping_first_harmonic=br.first_harmonic,
                alpha=a,
                certified=float(br.certified),
                feasible=1.0,
            )
        else:
            r = alpha_max_sampled(act, pd, q, rate, b)
            out.update(
                alpha_max=r.alpha,
                alpha_upper=nan if r.alpha_upper is None else r.alpha_upper,
                certified=float(r.certified),
                feasible=1.0,
            )
    except SeaDesignError:
        pass
    return out


def sampled_map(
    jm_bm,
    wd_hz,
    zd,
    q_cutoff_hz: float = 10.0,
    q_damping: float = BUTTERWORTH_DAMPING,
    *,
    rate_hz: float = 1000.0,
    actuator: Actuator | None = None,
    metric: Metric = "env-damping",
    env_damping: float = 0.0,
    alpha: float | None = None,
    workers: int | None = None,
    method: str = "corrected",
):
    """b* (``metric="env-damping"``) or α_max(B) (``"alpha-max"``) of the implemented loop.

    Parameters
    ----------
    jm_bm, wd_hz, zd : array
        Axes: j_m/b_m (s), bandwidth (Hz), damping ratio.
    q_cutoff_hz, q_damping : float
        The DOB filter.
    rate_hz : float
        Controller sample rate, Hz.
    actuator : Actuator, optional
        b_m, k and the delays (default Table I with its delays).
    metric : {"env-damping", "alpha-max"}
    env_damping : float
        B for ``"alpha-max"``, N·m·s/rad.
    alpha : float, optional
        DOB gain for ``"env-damping"`` (default: each point's delay-free α_max).
    workers : int, optional
        Local processes.
    method : {"corrected", "implemented"}
        The gains certified: the paper's corrected ones (default) or those tuned on
        the implemented loop at ``rate_hz`` with the actuator's delays (the ones
        ``sea-design design`` deploys; tuned for ``alpha``, default the fixed point).

    Returns
    -------
    xarray.Dataset
        Dims ``jm_bm``, ``wd_hz``, ``zd``; variables :data:`SAMPLED_VARIABLES`.
    """
    import xarray as xr

    if metric not in ("env-damping", "alpha-max"):
        raise ValueError(f"metric={metric!r}: must be 'env-damping' or 'alpha-max'")
    if method not in ("corrected", "implemented"):
        raise ValueError(f"method={method!r}: must be 'corrected' or 'implemented'")
    axes = [np.atleast_1d(np.asarray(v, dtype=float)) for v in (jm_bm, wd_hz, zd)]
    for name, ax in zip(("jm_bm", "wd_hz", "zd"), axes):
        for v in ax:
            positive(name, v)
    base = actuator or Actuator.symbitron()
    q = DobFilter(q_cutoff_hz, q_damping)
    rate = positive("rate_hz", rate_hz)
    b = nonnegative("env_damping", env_damping)
    grid = [(t, w, z) for t in axes[0] for w in axes[1] for z in axes[2]]
    args = [(base, t, w, z, q, rate, metric, b, alpha, method) for t, w, z in grid]
    if workers and workers > 1 and len(args) > 1:
        with ProcessPoolExecutor(max_workers=int(workers)) as pool:
            rows = list(pool.map(sampled_point, args))
    else:
        rows = [sampled_point(x) for x in args]
    shape = tuple(ax.size for ax in axes)
    data = {
        k: (("jm_bm", "wd_hz", "zd"), np.array([r[k] for r in rows]).reshape(shape))
        for k in SAMPLED_VARIABLES
    }
    ds = xr.Dataset(data, coords={"jm_bm": axes[0], "wd_hz": axes[1], "zd": axes[2]})
    for k, (long, units) in SAMPLED_VARIABLES.items():
        ds[k].attrs.update(long_name=long, units=units)
    ds.attrs.update(
        metric=metric,
        gains_method=method,
        gains=(
            "tuned on the implemented loop at rate_hz with the delays ti, to "
            "(tune_pd method='implemented'), for alpha"
            if method == "implemented"
            else "the paper's corrected tuning (eq. 13) on the delay-free model"
        ),
        gains_rate_hz=rate if method == "implemented" else "none (delay-free tuning)",
        gains_ti=base.ti if method == "implemented" else 0.0,
        gains_to=base.to if method == "implemented" else 0.0,
        gains_alpha=(
            ("max: the fixed point alpha = alpha_max(gains(alpha))" if alpha is None else alpha)
            if method == "implemented"
            else "none (the tuning has no DOB)"
        ),
        gains_d_filter="default rule of sea_design.discrete (at the gains found)",
        alpha_used=(
            "each point's delay-free alpha_max"
            if alpha is None and method == "corrected"
            else "the fixed point the gains were tuned for"
            if alpha is None
            else alpha
        )
        if metric == "env-damping"
        else "the variable (alpha_max)",
        rate_hz=rate,
        env_damping=b,
        q_cutoff_hz=q.cutoff_hz,
        q_damping=q.damping,
        bm=base.bm,
        k=base.k,
        ti=base.ti,
        to=base.to,
        model="implemented: exported coefficients, ZOH plant with the delays (sampled-data)",
    )
    return ds
