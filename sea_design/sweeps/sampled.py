"""Maps of the implemented loop over j_m/b_m, ω_d and ζ_d: b* or α_max(B).

Unlike the normalized α_max of eq. (28), the sampled loop depends on the
absolute parameters: at each point the actuator is the given one with
j_m = (j_m/b_m)·b_m (b_m and k kept), the PD is tuned for (ω_d, ζ_d)
(corrected), the controller is discretized at ``rate_hz`` with the DOB gain
``alpha`` (default: the point's certified delay-free α_max) and certified
with :mod:`sea_design.passivity.sampled`. Each point takes seconds: this is
for small grids (``workers`` local processes help).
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
}


def sampled_point(args: tuple) -> dict[str, float]:
    """One grid point (a pure function of its arguments; picklable for worker processes)."""
    from ..discrete.design import discretize
    from ..passivity.certify import alpha_max as certified_alpha_max
    from ..passivity.implemented import alpha_max_sampled
    from ..passivity.sampled import env_damping_bracket
    from ..passivity.sampled_port import actuator_port
    from ..tuning.pd import tune_pd

    base, tau, wd, zd, q, rate, metric, b, alpha = args
    nan = math.nan
    out = dict.fromkeys(SAMPLED_VARIABLES, nan)
    out["certified"] = 0.0
    out["feasible"] = 0.0
    act = Actuator(tau * base.bm, base.bm, base.k, base.ti, base.to, base.tau_max)
    try:
        pd = tune_pd(act.without_delays(), wd, zd)
        if alpha is None:  # the point's certified delay-free alpha_max (0: none is passive)
            a = certified_alpha_max(act.without_delays(), pd, q.cutoff_hz, q.damping).alpha or 0.0
        else:
            a = alpha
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

    Returns
    -------
    xarray.Dataset
        Dims ``jm_bm``, ``wd_hz``, ``zd``; variables :data:`SAMPLED_VARIABLES`.
    """
    import xarray as xr

    if metric not in ("env-damping", "alpha-max"):
        raise ValueError(f"metric={metric!r}: must be 'env-damping' or 'alpha-max'")
    axes = [np.atleast_1d(np.asarray(v, dtype=float)) for v in (jm_bm, wd_hz, zd)]
    for name, ax in zip(("jm_bm", "wd_hz", "zd"), axes):
        for v in ax:
            positive(name, v)
    base = actuator or Actuator.symbitron()
    q = DobFilter(q_cutoff_hz, q_damping)
    rate = positive("rate_hz", rate_hz)
    b = nonnegative("env_damping", env_damping)
    grid = [(t, w, z) for t in axes[0] for w in axes[1] for z in axes[2]]
    args = [(base, t, w, z, q, rate, metric, b, alpha) for t, w, z in grid]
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
