"""Certified alpha_max maps over j_m/b_m, omega_d and zeta_d (Fig. 6), chunked and resumable;
maps of the implemented loop (the paper's gains and the implemented tuning) over rate and delay."""

from __future__ import annotations

from .engine import compute_chunk, sweep, sweep_spec
from .implemented import IMPLEMENTED_VARIABLES, ImplementedMapSpec, implemented_map
from .sampled import SAMPLED_VARIABLES, sampled_map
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
    "implemented_map",
    "ImplementedMapSpec",
    "sampled_map",
    "SAMPLED_VARIABLES",
    "IMPLEMENTED_VARIABLES",
]
