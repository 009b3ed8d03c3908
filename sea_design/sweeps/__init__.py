"""Certified alpha_max maps over j_m/b_m, omega_d and zeta_d (Fig. 6), chunked and resumable."""

from __future__ import annotations

from .engine import VARIABLES, SweepSpec, compute_chunk, sweep
from .implemented import IMPLEMENTED_VARIABLES, sweep_implemented
from .store import CheckpointMismatch, ChunkStore, assemble, write_dataset

__all__ = [
    "SweepSpec",
    "sweep",
    "compute_chunk",
    "VARIABLES",
    "ChunkStore",
    "assemble",
    "write_dataset",
    "CheckpointMismatch",
    "sweep_implemented",
    "IMPLEMENTED_VARIABLES",
]
