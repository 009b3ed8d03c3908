"""Checkpoints and output of sweeps: chunk files bound to their sweep, assembly, NetCDF/CSV.

A checkpoint folder holds a manifest ``spec.json`` (the sweep, the hash that
binds its chunks, the package version, and whether the run created the
folder) and one ``chunk_NNNNNN.chunk`` per finished chunk: a magic string,
the SHA-256 of the rest of the file, a JSON header and the raw bytes of the
chunk's arrays (no pickle, no zip). Every chunk carries its binding: the hash of the sweep (axes, Q
filter, ω_n, chunk size, output variables, sea-design version) and its chunk
index. On resume every chunk is verified; a chunk that is unreadable
(truncated, empty, any bit flipped), of another sweep, or renamed is named in
a :class:`CheckpointWarning`, discarded and recomputed. Only files the sweep
wrote are ever deleted: a folder without a manifest is used only if it is
empty, and :func:`remove_checkpoint` removes only this sweep's chunks, its
manifest and its temporary files (and the folder, if the run created it and
it is then empty).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from .. import _version
from .._outputs import atomic_write, check_file, is_temp_name, write_text
from ..errors import SeaDesignError
from .spec import SweepSpec, variables

__all__ = [
    "ChunkStore",
    "assemble",
    "write_dataset",
    "remove_checkpoint",
    "spec_hash",
    "CheckpointMismatch",
    "CheckpointWarning",
    "DATA_FORMATS",
    "MANIFEST",
]

#: Output formats of a sweep by extension.
DATA_FORMATS = {".nc": "netcdf", ".csv": "csv"}
#: The manifest of a checkpoint folder.
MANIFEST = "spec.json"
_TOOL = "sea-design sweep checkpoint"
_FORMAT = 2
_CHUNK_RE = re.compile(r"chunk_(\d{6})\.chunk")
_MAGIC = b"SEA-DESIGN-CHUNK-2\n"


class CheckpointMismatch(SeaDesignError, ValueError):
    """The checkpoint folder cannot be used for this sweep (nothing in it is touched)."""

    field = "checkpoint"


class CheckpointWarning(UserWarning):
    """A checkpoint chunk was discarded (corrupt, of another sweep, renamed) and is recomputed."""


def spec_hash(spec) -> str:
    """The hash that binds chunks to ``spec`` (and to this sea-design version)."""
    exact = {
        k: [float(x).hex() for x in v] if isinstance(v, list) else v
        for k, v in spec.to_dict().items()
    }
    exact = {k: float(v).hex() if isinstance(v, float) else v for k, v in exact.items()}
    payload = {
        "format": _FORMAT,
        "version": _version.__version__,
        "variables": sorted(variables(spec)),
        "spec": exact,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


def _pack(arrays: dict[str, np.ndarray], binding: dict[str, Any]) -> bytes:
    """The bytes of a chunk file: magic, SHA-256 of the payload, payload.

    The payload is the length of a JSON header (8 bytes, little endian), the
    header (the binding; name, dtype and shape of each array) and the raw
    bytes of the arrays in that order.
    """
    parts = [np.ascontiguousarray(a) for a in arrays.values()]
    header = {
        "binding": binding,
        "arrays": [[k, a.dtype.str, list(a.shape)] for k, a in zip(arrays, parts)],
    }
    head = json.dumps(header).encode()
    payload = b"".join([len(head).to_bytes(8, "little"), head, *(a.tobytes() for a in parts)])
    return _MAGIC + hashlib.sha256(payload).digest() + payload


def _unpack(data: bytes) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(binding, arrays) of a chunk file; :class:`_Bad` unless every byte is as written."""
    if not data:
        raise _Bad("is empty")
    if not data.startswith(_MAGIC):
        raise _Bad("is not a sea-design chunk file (unknown header)")
    digest, payload = data[len(_MAGIC) : len(_MAGIC) + 32], data[len(_MAGIC) + 32 :]
    if hashlib.sha256(payload).digest() != digest:
        raise _Bad("does not match its hash (truncated or corrupted)")
    try:
        n = int.from_bytes(payload[:8], "little")
        header = json.loads(payload[8 : 8 + n])
        out, at = {}, 8 + n
        for name, dtype, shape in header["arrays"]:
            dt = np.dtype(dtype)
            if dt.kind not in "biuf":
                raise ValueError(f"unexpected dtype {dtype}")
            size = dt.itemsize * int(np.prod(shape, dtype=int))
            out[name] = np.frombuffer(payload, dt, int(np.prod(shape, dtype=int)), at).reshape(
                shape
            )
            at += size
        if at != len(payload) or not isinstance(header["binding"], dict):
            raise ValueError("inconsistent layout")
    except (ValueError, TypeError, KeyError) as exc:
        raise _Bad(f"unreadable ({type(exc).__name__}: {' '.join(str(exc).split())})") from None
    return header["binding"], {k: v.copy() for k, v in out.items()}


def _n_chunks(manifest: dict[str, Any]) -> int:
    if isinstance(manifest.get("n_chunks"), int):
        return int(manifest["n_chunks"])
    spec_dict = manifest["spec"]
    size = len(spec_dict["jm_bm"]) * len(spec_dict["wd_hz"]) * len(spec_dict["zd"])
    return max(1, math.ceil(size / int(spec_dict["chunk_size"])))


def _read_manifest(folder: Path) -> dict[str, Any] | None:
    try:
        found = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(found, dict) or found.get("tool") != _TOOL:
        return None
    return found


class _Bad(Exception):
    """Why a chunk file is not used."""


class ChunkStore:
    """The checkpoint folder of one sweep (see the module docstring).

    Parameters
    ----------
    folder : path
        Created if missing (then removed by :func:`remove_checkpoint`); an
        existing folder must be empty or hold this sweep's checkpoint.
    spec : SweepSpec
    resume : bool
        Reuse finished chunks; without it a folder with finished chunks is refused.

    Raises
    ------
    CheckpointMismatch
        For a non-empty folder that is not a checkpoint (or whose manifest was
        deleted), a checkpoint of another sweep, or finished chunks without ``resume``.
    """

    def __init__(self, folder: str | os.PathLike, spec, *, resume: bool) -> None:
        self.folder = Path(folder)
        self.spec = spec
        self.hash = spec_hash(spec)
        self.discarded: list[tuple[str, str]] = []
        manifest = self.check(self.folder, spec, resume=resume)
        if manifest is None:
            created = not self.folder.exists()
            self.folder.mkdir(exist_ok=True)
            manifest = {
                "tool": _TOOL,
                "format": _FORMAT,
                "sea_design_version": _version_now(),
                "spec_hash": self.hash,
                "created_folder": created,
                "n_chunks": spec.n_chunks,
                "spec": spec.to_dict(),
            }
            write_text(self.folder / MANIFEST, json.dumps(manifest, indent=1), field="checkpoint")
        self.created_folder = bool(manifest.get("created_folder", False))
        for p in self.folder.iterdir():  # temporary files of a killed writer of this sweep
            if is_temp_name(p.name) and _ours(p.name[1:].rsplit(".", 2)[0]):
                p.unlink(missing_ok=True)

    @staticmethod
    def check(folder: str | os.PathLike, spec, *, resume: bool) -> dict[str, Any] | None:
        """Verify that ``folder`` may hold ``spec``'s checkpoint; touch nothing.

        Returns the manifest of an existing checkpoint of this sweep, or None
        when the folder is absent or empty (a new checkpoint).
        """
        folder = Path(folder)
        where = f"checkpoint={str(folder)!r}"
        if not folder.exists():
            if resume:
                raise CheckpointMismatch(f"{where}: no such folder: nothing to resume")
            return None
        if not folder.is_dir():
            raise CheckpointMismatch(f"{where}: exists and is not a folder")
        entries = [p.name for p in folder.iterdir()]
        manifest = _read_manifest(folder)
        if manifest is None:
            if not entries:
                return None
            if MANIFEST not in entries and any(_CHUNK_RE.fullmatch(n) for n in entries):
                raise CheckpointMismatch(
                    f"{where}: has chunk files but no {MANIFEST} (deleted?), so it cannot be "
                    "told which sweep they belong to; refusing to resume from it (nothing "
                    "was deleted): remove the folder or choose another"
                )
            raise CheckpointMismatch(
                f"{where}: is a non-empty folder that is not a sea-design checkpoint (no "
                f"valid {MANIFEST}); refusing to use it (nothing was deleted): choose a new "
                "or empty folder"
            )
        if manifest.get("spec_hash") != spec_hash(spec):
            raise CheckpointMismatch(
                f"{where}: holds a different sweep (axes, parameters or sea-design version "
                f"{manifest.get('sea_design_version')!r} differ); use another folder"
            )
        if not resume and any(_CHUNK_RE.fullmatch(n) for n in entries):
            raise CheckpointMismatch(
                f"{where}: has finished chunks; pass --resume to continue it or use another folder"
            )
        return manifest

    @staticmethod
    def chunk_name(i: int) -> str:
        """The file name of chunk ``i``."""
        return f"chunk_{i:06d}.chunk"

    def _path(self, i: int) -> Path:
        return self.folder / self.chunk_name(i)

    def save(self, i: int, chunk: dict[str, np.ndarray]) -> None:
        """Write chunk ``i`` with its binding (atomically: a reader sees it whole or not at all)."""
        arrays = {k: np.asarray(v) for k, v in chunk.items()}
        n = int(next(iter(arrays.values())).size) if arrays else 0
        binding = {"spec_hash": self.hash, "chunk": i, "points": n}
        with atomic_write(self._path(i), field="checkpoint", fsync=False) as tmp:
            tmp.write_bytes(_pack(arrays, binding))

    def _load(self, p: Path, i: int) -> dict[str, np.ndarray]:
        try:
            raw = p.read_bytes()
        except OSError as exc:
            raise _Bad(f"unreadable ({type(exc).__name__}: {exc})") from None
        binding, data = _unpack(raw)
        if binding.get("spec_hash") != self.hash:
            raise _Bad("belongs to another sweep (other axes, parameters or version)")
        if binding.get("chunk") != i:
            raise _Bad(f"holds chunk {binding.get('chunk')}, not chunk {i} (renamed or copied)")
        n = self.spec.chunk_len(i)
        names = variables(self.spec)
        if set(data) != set(names) or any(np.shape(v) != (n,) for v in data.values()):
            raise _Bad(f"does not hold the {len(names)} variables of {n} points")
        return data

    def load_finished(self) -> dict[int, dict[str, np.ndarray]]:
        """The verified finished chunks; each discarded one is warned about and listed."""
        out = {}
        for p in sorted(self.folder.iterdir()):
            m = _CHUNK_RE.fullmatch(p.name)
            if not m:
                continue
            i = int(m.group(1))
            try:
                if i >= self.spec.n_chunks:
                    raise _Bad(f"chunk index {i} is beyond this sweep's {self.spec.n_chunks}")
                chunk = self._load(p, i)
            except _Bad as why:
                self.discarded.append((p.name, str(why)))
                warnings.warn(
                    CheckpointWarning(f"checkpoint chunk {p} {why}: discarded, recomputed"),
                    stacklevel=2,
                )
                continue
            out[i] = chunk
        return out


def _version_now() -> str:
    return _version.__version__


def _ours(name: str) -> bool:
    """A file name the store writes: a chunk or the manifest."""
    return bool(_CHUNK_RE.fullmatch(name)) or name == MANIFEST


def remove_checkpoint(folder: str | os.PathLike) -> list[Path]:
    """Delete what a sweep wrote into its checkpoint folder; return the deleted paths.

    Only chunks bound to the manifest's sweep, the manifest and the store's
    temporary files go; the folder itself only if the sweep created it and
    it is then empty. A folder without a valid manifest is left alone.
    """
    folder = Path(folder)
    manifest = _read_manifest(folder)
    if manifest is None:
        return []
    n = _n_chunks(manifest)
    gone: list[Path] = []
    for p in sorted(folder.iterdir()):
        m = _CHUNK_RE.fullmatch(p.name)
        if m and int(m.group(1)) < n:
            try:
                binding: dict[str, Any] | None = _unpack(p.read_bytes())[0]
            except (OSError, _Bad):
                binding = None
            ok = binding is not None and binding.get("spec_hash") == manifest["spec_hash"]
            if not ok:
                continue
        elif not (is_temp_name(p.name) and _ours(p.name[1:].rsplit(".", 2)[0])):
            continue
        p.unlink(missing_ok=True)
        gone.append(p)
    (folder / MANIFEST).unlink(missing_ok=True)
    gone.append(folder / MANIFEST)
    if manifest.get("created_folder"):
        try:
            folder.rmdir()  # only if empty
            gone.append(folder)
        except OSError:
            pass
    return gone


def assemble(spec, results: dict[int, dict[str, np.ndarray]]):
    """The xarray.Dataset of a finished sweep (of any map: its own ``assemble``)."""
    import xarray as xr

    if not isinstance(spec, SweepSpec):
        return spec.assemble(results)
    data = {}
    for name, (long_name, units) in variables(spec).items():
        flat = np.concatenate([results[i][name] for i in range(spec.n_chunks)])
        data[name] = (
            ("jm_bm", "wd_hz", "zd"),
            flat.reshape(spec.shape),
            {"long_name": long_name, "units": units},
        )
    coords = {
        "jm_bm": (
            "jm_bm",
            np.asarray(spec.jm_bm),
            {"long_name": "motor inertia / damping j_m/b_m", "units": "s"},
        ),
        "wd_hz": (
            "wd_hz",
            np.asarray(spec.wd_hz),
            {"long_name": "demanded bandwidth", "units": "Hz"},
        ),
        "zd": ("zd", np.asarray(spec.zd), {"long_name": "demanded damping ratio", "units": "1"}),
    }
    attrs = {
        "title": "certified alpha_max map (sea-design)",
        "q_cutoff_hz": spec.q_cutoff_hz,
        "q_damping": spec.q_damping,
        "omega_n_rad_s": spec.omega_n,
        "model": "eq. (28) delay-free"
        if spec.uncertainty is None
        else "delay-free, true plant in a box (relative jm, bm half-widths "
        f"{list(spec.uncertainty)}), DOB model nominal: robust alpha_max",
        "sea_design_version": _version_now(),
        "certificate": "rigorous floating-point error bounds (running error analysis) "
        "on a Taylor-shift positivity proof, exact rational fallback"
        if spec.uncertainty is None
        else "exact: reduction to the extreme b/j corners, exact alpha scan "
        "(see sea_design.passivity.robust)",
    }
    attrs.update(gains_attrs(spec))
    if spec.gains is not None:
        del attrs["omega_n_rad_s"]  # feasibility is the tuning's, not K_P > 0 at omega_n
        attrs["model"] = (
            "eq. (28) delay-free: the certified alpha_max of the gains tuned on the "
            "implemented loop (as design_export certifies them)"
        )
        attrs["certificate"] = "exact (sea_design.passivity.certify.alpha_max), per point"
    return xr.Dataset(data, coords=coords, attrs=attrs)


def gains_attrs(spec) -> dict[str, Any]:
    """The NetCDF attributes naming the gains of an alpha map (``gains_method`` and, for
    the implemented tuning, its rate, delays, plant and controller options)."""
    g = spec.gains
    if g is None:
        return {
            "gains_method": "corrected",
            "gains": "the paper's corrected tuning (eq. 13) on the delay-free model",
        }
    return {
        "gains_method": "implemented",
        "gains": "tuned on the implemented loop at each point (tune_pd method='implemented')",
        "gains_rate_hz": g.rate_hz,
        "gains_ti": g.ti,
        "gains_to": g.to,
        "gains_bm": g.bm,
        "gains_k": g.k,
        "gains_jm": "jm_bm * gains_bm",
        "gains_alpha": "max: the fixed point alpha = alpha_max(gains(alpha))",
        "gains_d_filter": "default rule of sea_design.discrete (at the gains found)",
        "gains_peak_db": "that of the paper's delay-free design at (wd_hz, zd)",
    }


def write_dataset(ds, path: str | os.PathLike, *, field: str = "output") -> None:
    """NetCDF (``.nc``, h5netcdf engine) or CSV (``.csv``) by extension, atomically.

    Raises
    ------
    sea_design.errors.OutputRefused
        Another extension, or a target that exists and is not a regular file.
    """
    path = check_file(path, field=field, suffixes=DATA_FORMATS)
    fmt = DATA_FORMATS[path.suffix.lower()]
    with atomic_write(path, field=field) as tmp:
        if fmt == "csv":
            ds.to_dataframe().to_csv(tmp)
        else:
            enc = {name: {"dtype": "uint8"} for name in ds.data_vars if ds[name].dtype == bool}
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=enc)
