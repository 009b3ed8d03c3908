"""Figures of the paper from the model and the virtual bench (matplotlib imported lazily)."""

from __future__ import annotations

from .bench import plot_coupling, plot_identification, plot_step, plot_torque_grid
from .figure import FIGURE_FORMATS, check_path, finish, pyplot, save_figure
from .frontier import plot_frontier
from .model import alpha_map_data, plot_alpha_map, plot_bode, plot_gains, plot_impedance
from .sweep_map import plot_sweep_map

__all__ = [
    "plot_sweep_map",
    "plot_frontier",
    "FIGURE_FORMATS",
    "pyplot",
    "check_path",
    "save_figure",
    "finish",
    "plot_gains",
    "plot_bode",
    "plot_impedance",
    "plot_alpha_map",
    "alpha_map_data",
    "plot_identification",
    "plot_torque_grid",
    "plot_step",
    "plot_coupling",
]
