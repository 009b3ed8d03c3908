"""Figures of the paper, from the model and from the virtual bench.

matplotlib is imported lazily; when nothing has chosen a backend yet (no
``matplotlib.pyplot`` imported, e.g. the CLI) the non-interactive Agg backend
is selected, so figures are written without a display. In a notebook with an
inline backend the returned :class:`~matplotlib.figure.Figure` displays as
usual.

Model figures (:mod:`sea_design.plotting.model`): :func:`plot_gains` (Fig. 3),
:func:`plot_bode` (Fig. 4), :func:`plot_impedance` (Fig. 5),
:func:`plot_alpha_map` (Fig. 6). Bench figures (:mod:`sea_design.plotting.bench`):
:func:`plot_identification` (Figs. 8/9 for one condition set),
:func:`plot_torque_grid` (Fig. 9), :func:`plot_step` (Fig. 10),
:func:`plot_coupling` (the impact demonstration). Every function returns the
figure and, given ``path`` (``.png`` or ``.svg``), writes it and closes it.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from .._outputs import atomic_write, check_file, make_parents
from ..errors import OutputRefused

__all__ = [
    "FIGURE_FORMATS",
    "pyplot",
    "check_path",
    "save_figure",
    "finish",
]

#: Output formats by file extension.
FIGURE_FORMATS = {".png": "png", ".svg": "svg"}


def pyplot() -> Any:
    """``matplotlib.pyplot``, selecting Agg first if no backend was chosen yet."""
    if "matplotlib.pyplot" not in sys.modules:
        import matplotlib

        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def check_path(path: str | Path, *, field: str = "output") -> Path:
    """Validate a figure's file name: ``.png`` or ``.svg``; raise ``OutputRefused`` otherwise.

    Only the name: the target itself is checked by :func:`save_figure` (and
    by the CLI before computing, :func:`sea_design._outputs.check_file`).
    """
    p = Path(path)
    if p.suffix.lower() not in FIGURE_FORMATS:
        raise OutputRefused(field, str(p), "extension must be .png or .svg")
    return p


def save_figure(fig: Any, path: str | Path, *, dpi: int = 130) -> Path:
    """Write ``fig`` as PNG or SVG by the extension of ``path``, atomically.

    Missing parent folders are created; a target that exists and is not a
    regular file (a folder, a device) is refused (:mod:`sea_design._outputs`).
    """
    p = check_path(path)
    make_parents(p)
    check_file(p, suffixes=FIGURE_FORMATS)
    with atomic_write(p) as tmp:
        fig.savefig(tmp, format=FIGURE_FORMATS[p.suffix.lower()], dpi=dpi)
    return p


def finish(fig: Any, path: str | Path | None) -> Any:
    """Save and close ``fig`` when ``path`` is given; return the figure."""
    if path is not None:
        save_figure(fig, path)
        pyplot().close(fig)
    return fig
