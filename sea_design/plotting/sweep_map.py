"""Fig. 6-style maps of a sweep Dataset (matplotlib imported lazily, Agg backend)."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_sweep_map"]


def plot_sweep_map(ds, path, *, n_panels: int = 3) -> None:
    """α_max over (j_m/b_m, ω_d) for up to ``n_panels`` ζ_d values, infeasible hatched."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zs = ds["zd"].values
    pick = np.unique(np.linspace(0, zs.size - 1, min(n_panels, zs.size)).round().astype(int))
    fig, axes = plt.subplots(
        1, pick.size, figsize=(4.2 * pick.size + 1.0, 3.8), squeeze=False, constrained_layout=True
    )
    x, y = ds["jm_bm"].values, ds["wd_hz"].values
    mesh = None
    for ax, k in zip(axes[0], pick):
        a = ds["alpha_max"].isel(zd=k).values.T  # (wd, jm_bm)
        infeasible = ~ds["feasible"].isel(zd=k).values.T.astype(bool)
        if x.size > 1 and y.size > 1:
            mesh = ax.pcolormesh(
                x, y, np.ma.masked_invalid(a), vmin=0.0, vmax=1.0, cmap="viridis", shading="nearest"
            )
            if infeasible.any():
                ax.contourf(
                    x,
                    y,
                    infeasible.astype(float),
                    levels=[0.5, 1.5],
                    colors="none",
                    hatches=["///"],
                )
                ax.contour(x, y, infeasible.astype(float), levels=[0.5], colors="w", linewidths=0.8)
            ax.set_xscale("log")
        else:
            ax.plot(x if x.size > 1 else y, a.ravel(), "o-")
        ax.set_xlabel("j_m / b_m  [s]")
        ax.set_ylabel("desired bandwidth ω_d  [Hz]")
        ax.set_title(f"ζ_d = {zs[k]:.3g}")
    if mesh is not None:
        cb = fig.colorbar(mesh, ax=axes[0].tolist())
        cb.set_label("certified α_max  [–]")
    fig.suptitle(
        f"Passive DOB gain α_max (ω_q = {ds.attrs.get('q_cutoff_hz', float('nan')):g} Hz, "
        "hatched: infeasible, K_P ≤ 0 or K_D < 0)",
        fontsize=10,
    )
    from .figure import save_figure

    try:
        save_figure(fig, path, dpi=120)
    finally:
        plt.close(fig)
