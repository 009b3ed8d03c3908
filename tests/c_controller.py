"""ctypes wrapper of one exported controller (any realization) in a loaded library.

The struct layout is built from the design's stage counts (and, with a
passivity layer, its fields) and checked against ``sizeof(PREFIX_t)``
reported by a probe compiled with the header, so a header change that the
wrapper does not know about fails loudly.
"""

from __future__ import annotations

import ctypes
from pathlib import Path

__all__ = ["CController", "probe_source"]


def probe_source(dir_: Path, prefixes: list[str]) -> Path:
    """A C file that includes every header together and reports sizeof(PREFIX_t)."""
    lines = [f'#include "{p}.h"' for p in prefixes]
    lines += [f'#include "{p}_design.h"' for p in prefixes if (dir_ / f"{p}_design.h").exists()]
    lines += ["#include <stddef.h>"]
    lines += [f"size_t probe_sizeof_{p}(void) {{ return sizeof({p}_t); }}" for p in prefixes]
    path = dir_ / ("probe_" + "_".join(prefixes) + ".c")
    path.write_text("\n".join(lines) + "\n")
    return path


def _state_struct(d, real):
    nh, oh = len(d.qhinv_stages), d.qhinv_order
    nq, oq = len(d.q_stages), d.q_order
    fields = [
        ("qhinv", (real * oh) * nh),
        ("q", (real * oq) * nq),
        ("pd", real * (len(d.pd_a) - 1)),
        ("tau_r", real),
        ("dhat", real),
        ("saturated", ctypes.c_int),
        ("tau_desired_held", real),
        ("tau_measured_held", real),
        ("fault", ctypes.c_int),
        ("fault_count", ctypes.c_long),
        ("hold_count", ctypes.c_long),
    ]
    if d.passivity_layer is not None:
        fields += [
            (name, real)
            for name in (
                "omega_motor_held",
                "energy",
                "tank",
                "pc_tau",
                "pc_tau_desired",
                "pc_omega",
                "attenuation",
                "omega_load",
            )
        ] + [("pc_started", ctypes.c_int)]

    class State(ctypes.Structure):
        _fields_ = fields

    return State


class CController:
    """The exported ``PREFIX_step`` (and ``PREFIX_step_pc``) with the bench's controller
    interface (reset/step/step_pc)."""

    def __init__(self, lib: ctypes.CDLL, prefix: str, design, precision: str = "double") -> None:
        real = ctypes.c_double if precision == "double" else ctypes.c_float
        self.design = design
        self.State = _state_struct(design, real)
        size = getattr(lib, f"probe_sizeof_{prefix}")
        size.restype = ctypes.c_size_t
        assert size() == ctypes.sizeof(self.State), "struct layout differs from the header"
        self.c = self.State()
        self._step = getattr(lib, f"{prefix}_step")
        self._step.restype = real
        self._step.argtypes = [ctypes.POINTER(self.State), real, real]
        self._step_pc = None
        if design.passivity_layer is not None:
            self._step_pc = getattr(lib, f"{prefix}_step_pc")
            self._step_pc.restype = real
            self._step_pc.argtypes = [ctypes.POINTER(self.State), real, real, real]
        getattr(lib, f"{prefix}_init")(ctypes.byref(self.c))
        self._reset = getattr(lib, f"{prefix}_reset")

    @property
    def uses_motor_velocity(self) -> bool:
        return self._step_pc is not None

    def reset(self) -> None:
        self._reset(ctypes.byref(self.c))

    def step(self, td: float, y: float) -> float:
        return float(self._step(ctypes.byref(self.c), td, y))

    def step_pc(self, td: float, y: float, w: float) -> float:
        assert self._step_pc is not None, "export without --passivity-layer"
        return float(self._step_pc(ctypes.byref(self.c), td, y, w))

    def states(self) -> dict[str, list[float]]:
        """The filter states flattened in struct order (as ``DiscreteController.state``)."""
        flat = lambda a: [float(v) for row in a for v in row]
        return {"qhinv": flat(self.c.qhinv), "q": flat(self.c.q), "pd": list(self.c.pd)}
