"""Figures of every sweep map (matplotlib imported lazily, Agg backend): Fig. 6-style α_max
panels, b* / α_max(B) panels of the implemented loop, and the implemented map over rate × delay."""

from __future__ import annotations

import numpy as np

from .figure import save_figure

__all__ = ["plot_sweep_map"]


#: what a map over j_m/b_m x omega_d draws: variable -> (colorbar label, fixed range)
_PANELS = {
    "alpha": ("alpha_max", "certified α_max  [–]", (0.0, 1.0)),
    "env-damping": ("env_damping_needed", "b*, damping for a passive coupling  [N·m·s/rad]", None),
    "alpha-max": ("alpha_max", "α_max of the implemented loop with B  [–]", (0.0, 1.0)),
}


def plot_sweep_map(ds, path, *, n_panels: int = 3) -> None:
    """The figure of any sweep map.

    Maps over (j_m/b_m, ω_d): the map's variable (α_max; b* of ``--map env-damping``;
    α_max(B) of ``alpha-implemented``) for up to ``n_panels`` ζ_d values, infeasible
    hatched. The implemented map (dims rate × delay × ω_d × ζ_d): the paper's median
    bandwidth error over the demands on rate × delay, and with the tuning the fraction of
    demands it met.
    """
    if "rate_hz" in ds.dims:
        _plot_implemented(ds, path)
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zs = ds["zd"].values
    pick = np.unique(np.linspace(0, zs.size - 1, min(n_panels, zs.size)).round().astype(int))
    fig, axes = plt.subplots(
        1, pick.size, figsize=(4.2 * pick.size + 1.0, 3.8), squeeze=False, constrained_layout=True
    )
    x, y = ds["jm_bm"].values, ds["wd_hz"].values
    metric = str(ds.attrs.get("metric", "alpha"))
    var, label, fixed = _PANELS.get(metric, _PANELS["alpha"])
    values = np.asarray(ds[var].values, dtype=float)
    finite = values[np.isfinite(values)]
    vmin, vmax = (
        fixed
        if fixed
        else ((float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0))
    )
    mesh = None
    for ax, k in zip(axes[0], pick):
        a = ds[var].isel(zd=k).values.T  # (wd, jm_bm)
        infeasible = ~ds["feasible"].isel(zd=k).values.T.astype(bool)
        if x.size > 1 and y.size > 1:
            mesh = ax.pcolormesh(
                x,
                y,
                np.ma.masked_invalid(a),
                vmin=vmin,
                vmax=vmax,
                cmap="viridis",
                shading="nearest",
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
            ax.set_ylabel(label)
        ax.set_xlabel(
            "j_m / b_m  [s]" if x.size > 1 or y.size == 1 else "desired bandwidth ω_d  [Hz]"
        )
        if x.size > 1 and y.size > 1:
            ax.set_ylabel("desired bandwidth ω_d  [Hz]")
        ax.set_title(f"ζ_d = {zs[k]:.3g}")
    if mesh is not None:
        cb = fig.colorbar(mesh, ax=axes[0].tolist())
        cb.set_label(label)
    wq = float(ds.attrs.get("q_cutoff_hz", float("nan")))
    if metric == "alpha":
        title = f"Passive DOB gain α_max (ω_q = {wq:g} Hz, hatched: infeasible, K_P ≤ 0 or K_D < 0)"
    else:
        title = (
            f"{label.split('  [')[0]}\n(implemented loop at {ds.attrs.get('rate_hz', '?')} Hz, "
            f"gains {ds.attrs.get('gains_method', '?')}, ω_q = {wq:g} Hz; hatched: infeasible)"
        )
    fig.suptitle(title, fontsize=10)

    try:
        save_figure(fig, path, dpi=120)
    finally:
        plt.close(fig)


def _plot_implemented(ds, path) -> None:
    """The implemented map: median over the demands on rate × delay."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = [("paper_bandwidth_error", "paper's gains: median bandwidth error  [%]", 100.0)]
    if "implemented_feasible" in ds:
        panels.append(("implemented_feasible", "implemented tuning: demands met  [%]", 100.0))
    fig, axes = plt.subplots(
        1,
        len(panels),
        figsize=(4.6 * len(panels) + 0.6, 3.8),
        squeeze=False,
        constrained_layout=True,
    )
    r, d = ds["rate_hz"].values, ds["delay_s"].values * 1e3
    for ax, (var, label, scale) in zip(axes[0], panels):
        v = np.asarray(ds[var].values, dtype=float)  # (rate, delay, wd, zd)
        flat = v.reshape(v.shape[0], v.shape[1], -1)
        med = np.full(flat.shape[:2], np.nan)
        for i in range(flat.shape[0]):
            for j in range(flat.shape[1]):
                cell = flat[i, j][np.isfinite(flat[i, j])]
                if cell.size:
                    med[i, j] = (np.mean if var == "implemented_feasible" else np.median)(cell)
        med = med * scale
        if r.size > 1 and d.size > 1:
            lim = (0.0, 100.0) if var == "implemented_feasible" else (None, None)
            mesh = ax.pcolormesh(
                d,
                r,
                np.ma.masked_invalid(med),
                cmap="viridis",
                shading="nearest",
                vmin=lim[0],
                vmax=lim[1],
            )
            ax.set_yscale("log")
            cb = fig.colorbar(mesh, ax=ax)
            cb.set_label(label)
            ax.set_xlabel("total delay T_i + T_o  [ms]")
            ax.set_ylabel("control rate  [Hz]")
        else:
            xs = d if d.size > 1 else r
            ax.plot(xs, med.ravel(), "o-")
            ax.set_xlabel("total delay T_i + T_o  [ms]" if d.size > 1 else "control rate  [Hz]")
            ax.set_ylabel(label)
        ax.set_title(label.split("  [")[0], fontsize=9)
    fig.suptitle(
        "The paper's gains (and the implemented tuning) on the implemented loop", fontsize=10
    )

    try:
        save_figure(fig, path, dpi=120)
    finally:
        plt.close(fig)
