"""Certified alpha_max maps over j_m/b_m, omega_d and zeta_d (Fig. 6), chunked and resumable;
maps of the implemented loop (the paper's gains and the implemented tuning) over rate and delay,
and of its sampled-data certificate (b*, alpha_max(B)); every map runs on one engine
(:func:`run_map`: chunks, bound checkpoints, resume, local processes or Dask, size guard,
progress)."""

from __future__ import annotations

from .engine import compute_chunk, run_map, sweep, sweep_spec
from .frontier import FrontierSpec, frontier_spec
from .frontier_result import FrontDesign, FrontierResult, FrontPoint
from .implemented import (
    IMPLEMENTED_VARIABLES,
    ImplementedMapSpec,
    implemented_map,
    implemented_spec,
)
from .sampled import SAMPLED_VARIABLES, SampledMapSpec, sampled_map, sampled_spec
from .spec import VARIABLES, SweepSpec
from .store import (
    CheckpointMismatch,
    CheckpointWarning,
    ChunkStore,
    assemble,
    remove_checkpoint,
    write_dataset,
)

# not the function frontier: it would shadow its module (sea_design.frontier is the function)
__all__ = [
    "frontier_spec",
    "FrontierSpec",
    "FrontierResult",
    "FrontPoint",
    "FrontDesign",
    "SweepSpec",
    "sweep",
    "sweep_spec",
    "compute_chunk",
    "run_map",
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
    "sampled_spec",
    "SampledMapSpec",
    "implemented_spec",
    "SAMPLED_VARIABLES",
    "IMPLEMENTED_VARIABLES",
]
