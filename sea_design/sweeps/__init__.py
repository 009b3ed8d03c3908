"""Certified alpha_max maps over j_m/b_m, omega_d and zeta_d (Fig. 6), chunked and resumable."""

from __future__ import annotations

from .engine import compute_chunk, sweep, sweep_spec
from .spec import VARIABLES, SweepSpec
from .store import (
    CheckpointMismatch,
    CheckpointWarning,
    ChunkStore,
    assemble,
    remove_checkpoint,
    write_dataset,
)

__all__ = [
    "SweepSpec",
    "sweep",
    "sweep_spec",
    "compute_chunk",
    "VARIABLES",
    "ChunkStore",
    "assemble",
    "write_dataset",
    "CheckpointMismatch",
    "CheckpointWarning",
    "remove_checkpoint",
]
