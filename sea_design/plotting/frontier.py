"""The figure of the certified trade-off front (:mod:`sea_design.sweeps.frontier`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .figure import finish, pyplot

__all__ = ["plot_frontier"]


def plot_frontier(result: Any, path: str | Path | None = None) -> Any:
    """Three panels from a :class:`~sea_design.sweeps.frontier.FrontierResult`.

    Left: the highest bandwidth of the loop that runs with b* ≤ B proven, against B;
    middle: the lowest worst impedance over the band, against B (a B with no certified
    design has no marker); right: the proven b* (upper end) over the grid
    ω_d × α, infeasible cells blank.
    """
    plt = pyplot()
    spec = result.spec
    pts = result.points
    b = np.array([p.env_damping for p in pts])
    bw = np.array(
        [np.nan if p.highest_bandwidth is None else p.highest_bandwidth.wd_hz for p in pts]
    )
    z = np.array(
        [np.nan if p.lowest_impedance is None else p.lowest_impedance.worst_impedance for p in pts]
    )
    fig, ax = plt.subplots(1, 3, figsize=(13.5, 4.0), constrained_layout=True)
    ax[0].plot(b, bw, "o-", color="C0")
    ax[0].set_xlabel("contact damping B, N m s/rad")
    ax[0].set_ylabel("highest bandwidth, Hz")
    ax[0].set_title("highest bandwidth with b* <= B proven")
    ax[1].plot(b, z, "s-", color="C1")
    ax[1].set_xlabel("contact damping B, N m s/rad")
    ax[1].set_ylabel("worst |Z|, N m s/rad")
    lo, hi = spec.band_hz
    ax[1].set_title(f"lowest worst |Z| over {lo:g}-{hi:g} Hz (estimate)")
    none = b[np.isnan(bw)]
    for a in ax[:2]:
        a.grid(True, alpha=0.3)
        if none.size:  # a B that no design of the grid is certified for
            a.plot(
                none,
                np.zeros(none.size),
                "x",
                color="C3",
                transform=a.get_xaxis_transform(),
                clip_on=False,
                label="no design with b* <= B proven",
            )
            a.legend(loc="best", fontsize=8)
        if b.size > 1 and b.min() > 0 and b.max() / b.min() > 20:
            a.set_xscale("log")
    g = result.grid
    ok = (g["feasible"] > 0) & (g["certified"] > 0)
    bstar = np.where(ok, g["env_damping_needed"], np.nan)
    wd, al = np.asarray(spec.wd_hz), np.asarray(spec.alpha)
    mesh = ax[2].pcolormesh(al, wd, bstar, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax[2], label="b* (proven upper end), N m s/rad")
    ax[2].set_xlabel("DOB gain alpha")
    ax[2].set_ylabel("demanded bandwidth, Hz")
    act = spec.actuator
    ax[2].set_title(
        f"{spec.rate_hz:g} Hz, T_i + T_o = {(act.ti + act.to) * 1e3:g} ms, zeta_d = {spec.zd:g}"
    )
    return finish(fig, path)
