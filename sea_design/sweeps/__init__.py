"""Certified alpha_max maps over j_m/b_m, omega_d and zeta_d (Fig. 6), chunked and resumable;
maps of the implemented loop (the paper's gains and the implemented tuning) over rate and delay."""

from __future__ import annotations

from .engine import VARIABLES, SweepSpec, compute_chunk, sweep
from .implemented import IMPLEMENTED_VARIABLES, ImplementedMapSpec, implemented_map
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
    "implemented_map",
    "ImplementedMapSpec",
    "IMPLEMENTED_VARIABLES",
]
