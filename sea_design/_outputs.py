"""Safe outputs: the one place where sea-design checks and writes output paths.

Every command that writes goes through these functions, so the rules are the
same everywhere (``docs/outputs.md``):

* **checked before computing**: :func:`check_file` / :func:`check_folder` run
  before any work and refuse a target whose folder is missing or is not a
  folder, a target that exists and is not a regular file (a folder, a
  device, a FIFO, a socket), a read-only file, a wrong extension, and a name
  with control characters;
* **distinct**: :func:`check_distinct` refuses two outputs of one run that
  name the same file (after resolving ``..`` and symbolic links);
* **never an input**: :func:`protect_inputs` registers the input files of
  the run (inside :func:`inputs_of_run`, which the CLI opens around every
  command); :func:`check_file`, :func:`check_folder_inputs` and
  :func:`atomic_write` then refuse an output that is one of them (same
  resolved path, or the same file through a hard link), ``--force`` or not;
* **atomic**: :func:`atomic_write` writes to a temporary file next to the
  target and renames it over the target only when the writer succeeded; the
  temporary file is removed on any failure, and the mode of a replaced file
  is kept;
* **links are replaced, never written through**: a symbolic link at the
  target is replaced by the new file (the rename replaces the link itself);
  the file it pointed to is untouched. A link to a folder, a device or a
  FIFO is refused like the thing it points to;
* **no stale temporary files**: before it writes, :func:`atomic_write`
  removes the temporary files of the same target left by a writer that no
  longer runs (a SIGKILLed run), recognised by their name
  (:func:`is_temp_name`, with the writer's process id) and nothing else.

Refusals raise :class:`~sea_design.errors.OutputRefused` (an
``InvalidParameter``: exit code 2 on the CLI) naming the option.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import stat
import tempfile
import time
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ._inputs import file_kind
from .errors import OutputRefused

__all__ = [
    "check_file",
    "check_folder",
    "check_distinct",
    "inputs_of_run",
    "protect_inputs",
    "check_not_input",
    "check_folder_inputs",
    "atomic_write",
    "write_text",
    "write_bytes",
    "make_parents",
    "is_temp_name",
    "temp_name",
    "TEMP_SUFFIX",
    "STALE_UNKNOWN_WRITER_S",
]

#: Temporary files are named ``.NAME.p<pid>-<8 hex>.tmp`` next to the target
#: (``pid``: the writing process; earlier versions wrote ``.NAME.<8 hex>.tmp``).
TEMP_SUFFIX = ".tmp"
#: A temporary file of the earlier pattern (no process id) is stale after this long, s.
STALE_UNKNOWN_WRITER_S = 86400.0

_TOKEN = re.compile(r"(?:[0-9a-f]{8}|p([1-9][0-9]{0,9})-[0-9a-f]{8})")


def _check_name(field: str, path: Path) -> None:
    text = str(path)
    if not text or not path.name or path.name in (".", ".."):
        raise OutputRefused(field, text, "is not a file name")
    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise OutputRefused(field, text, "contains a control character (newline, tab, ...)")


def _check_parent(field: str, path: Path, probe: bool = True) -> None:
    parent = path.parent
    try:
        st = os.stat(parent)
    except FileNotFoundError:
        raise OutputRefused(field, str(path), f"folder {str(parent)!r} does not exist") from None
    except NotADirectoryError:
        raise OutputRefused(
            field, str(path), f"{str(parent)!r} is not a folder (a file is in the way)"
        ) from None
    except OSError as exc:  # a name too long, a loop of links, no permission to look
        raise OutputRefused(
            field, str(path), f"folder cannot be used ({exc.strerror or exc})"
        ) from None
    if not stat.S_ISDIR(st.st_mode):
        raise OutputRefused(field, str(path), f"{str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputRefused(field, str(path), f"folder {str(parent)!r} is not writable")
    if probe:
        _probe(field, str(path), parent)


def _probe(field: str, target: str, folder: Path) -> None:
    """Create and remove a file in ``folder``: the permission bits do not tell.

    ``os.access`` says yes for root in ``/proc`` or ``/sys`` (pseudo file
    systems that refuse new files), on read-only mounts and where a security
    module says no; the write would fail after the work (``OSError``, exit 1).
    """
    try:
        fd, name = tempfile.mkstemp(prefix=".sea-design-probe.", suffix=TEMP_SUFFIX, dir=folder)
    except OSError as exc:
        raise OutputRefused(
            field,
            target,
            f"folder {str(folder)!r} does not accept new files "
            f"({exc.strerror or type(exc).__name__})",
        ) from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


# ---------------------------------------------------------------------------
# the inputs of the run
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class _Input:
    field: str
    path: str
    key: str
    ident: tuple[int, int] | None


#: The input files of the current run (see :func:`inputs_of_run`).
_PROTECTED: list[_Input] = []

#: Files read from a folder given as an input (``identify --controller DIR``).
FOLDER_INPUT_FILES = ("design.json", "c/design.json")


def _ident(path: str | os.PathLike[str]) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return None
    return (st.st_dev, st.st_ino)


@contextmanager
def inputs_of_run() -> Iterator[None]:
    """The scope of one run: inputs registered inside are protected until it ends.

    The CLI's ``main`` opens one around every command; from Python, open one
    around the calls whose inputs :func:`protect_inputs` should protect.
    """
    saved = list(_PROTECTED)
    try:
        yield
    finally:
        _PROTECTED[:] = saved


def protect_inputs(
    inputs: Mapping[str, str | os.PathLike[str] | None],
    *,
    outputs: Mapping[str, str | os.PathLike[str] | None] | None = None,
) -> None:
    """Register the input files of this run ({option: path}, None: not given); check ``outputs``.

    Until the enclosing :func:`inputs_of_run` ends, every output check
    (:func:`check_file`, :func:`check_folder_inputs`) and every write
    (:func:`atomic_write`) refuses a target that is one of these files: the
    same path after resolving ``..`` and symbolic links, or the same file
    (device and inode: a hard link). A folder given as an input protects the
    files read from it (:data:`FOLDER_INPUT_FILES`). ``outputs``
    ({option: path}) are checked against the inputs at once, before any work.

    Raises
    ------
    OutputRefused
        An output in ``outputs`` is one of the inputs.
    """
    for field, value in inputs.items():
        if value is None:
            continue
        p = Path(value)
        try:
            is_dir = stat.S_ISDIR(os.stat(p).st_mode)
        except (OSError, ValueError):
            is_dir = False
        paths = [p / name for name in FOLDER_INPUT_FILES] if is_dir else [p]
        for q in paths:
            key = _safe_key(q)
            if key is not None:
                _PROTECTED.append(_Input(field, str(q), key, _ident(q)))
    for field, value in (outputs or {}).items():
        if value is not None:
            check_not_input(value, field=field)


def check_not_input(path: str | os.PathLike[str], *, field: str = "output") -> None:
    """Refuse ``path`` if it is an input of this run (see :func:`protect_inputs`)."""
    if not _PROTECTED:
        return
    p = Path(path)
    key, ident = _safe_key(p), _ident(p)
    for inp in _PROTECTED:
        if (key is not None and key == inp.key) or (ident is not None and ident == inp.ident):
            raise OutputRefused(
                field,
                str(p),
                f"is the input {inp.field} of this run ({inp.path!r}); an output never "
                f"replaces an input (choose another path)",
            )


def check_folder_inputs(
    folder: str | os.PathLike[str], names: Iterable[str], *, field: str = "output"
) -> None:
    """Refuse, before computing, an output folder whose files ``names`` include an input of the run.

    For commands that write a known set of files into a folder (``export-c
    -o DIR``, ``design -o DIR``): each ``folder/name`` is checked with
    :func:`check_not_input`. An input in the folder under another name is fine.
    """
    base = Path(folder)
    for name in names:
        check_not_input(base / name, field=field)


# ---------------------------------------------------------------------------
# checks
# ---------------------------------------------------------------------------
def check_file(
    path: str | os.PathLike[str],
    *,
    field: str = "output",
    suffixes: Iterable[str] | None = None,
    probe: bool = True,
) -> Path:
    """Check an output file before computing; return it as a :class:`Path`.

    Parameters
    ----------
    path
        The target. Its folder must exist; the file may exist if it is a
        regular, writable file (it will be replaced).
    field : str
        The option named in the error (``output``, ``plot``, ...).
    suffixes : iterable of str, optional
        Accepted extensions (case-insensitive, e.g. ``(".nc", ".csv")``).
    probe : bool
        Create and remove a file in the folder (:func:`_probe`). ``False`` for a
        writer that creates its own file there next (:func:`atomic_write`): a probe at
        every write would be left behind by a writer killed between its two steps.

    Raises
    ------
    OutputRefused
    """
    p = Path(path)
    _check_name(field, p)
    if suffixes is not None:
        allowed = tuple(s.lower() for s in suffixes)
        if p.suffix.lower() not in allowed:
            raise OutputRefused(field, str(p), f"extension must be one of {', '.join(allowed)}")
    check_not_input(p, field=field)
    try:
        is_link = stat.S_ISLNK(os.lstat(p).st_mode)
    except (FileNotFoundError, NotADirectoryError):
        is_link = False
    except OSError as exc:  # a name too long, a loop of links, ...
        raise OutputRefused(field, str(p), f"cannot be used ({exc.strerror or exc})") from None
    try:
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        st = None  # absent, or a dangling link (replaced); a missing folder: the parent check
    except OSError as exc:
        if not is_link:
            raise OutputRefused(field, str(p), f"cannot be used ({exc.strerror or exc})") from None
        st = None  # a loop of links: the link itself is replaced
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            what = "a symbolic link to " if is_link else ""
            raise OutputRefused(
                field, str(p), f"exists and is {what}{file_kind(st.st_mode)}, not a regular file"
            )
        if not is_link and not os.access(p, os.W_OK):
            raise OutputRefused(field, str(p), "exists and is read-only")
    _check_parent(field, p, probe)
    return p


def check_folder(
    path: str | os.PathLike[str], *, field: str = "output", allow_link: bool = True
) -> Path:
    """Check an output folder before computing: a folder or absent, with an existing parent.

    ``allow_link=False`` (a subfolder a command creates inside the folder the
    user named, such as a design's ``c/``): a symbolic link there is refused,
    so no write follows it out of the named folder.
    """
    p = Path(path)
    _check_name(field, p)
    if not allow_link and os.path.islink(p):
        raise OutputRefused(
            field,
            str(p),
            "is a symbolic link; files are written into the named folder only, not through links",
        )
    try:
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    except OSError as exc:  # a name too long, a loop of links, ...
        raise OutputRefused(field, str(p), f"cannot be used ({exc.strerror or exc})") from None
    if st is not None:
        if not stat.S_ISDIR(st.st_mode):
            raise OutputRefused(
                field, str(p), f"exists and is {file_kind(st.st_mode)}, not a folder"
            )
        if not os.access(p, os.W_OK | os.X_OK):
            raise OutputRefused(field, str(p), "folder is not writable")
        _probe(field, str(p), p)
        return p
    _check_parent(field, p)
    return p


def _key(path: Path) -> str:
    return os.path.normcase(os.path.realpath(path))


def _safe_key(path: Path) -> str | None:
    try:
        return _key(path)
    except (OSError, ValueError):  # a NUL byte, a name too long: no file to compare
        return None


def check_distinct(outputs: Mapping[str, str | os.PathLike[str] | None]) -> None:
    """Refuse two outputs ({option: path}, None: unused) that name the same file."""
    seen: dict[str, str] = {}
    items = [(k, Path(v)) for k, v in outputs.items() if v is not None]
    for field, p in items:
        key = _key(p)
        if key in seen:
            raise OutputRefused(
                field, str(p), f"is the same file as {seen[key]}; each output needs its own path"
            )
        seen[key] = field
    for i, (fa, a) in enumerate(items):  # hard links and other aliases
        for fb, b in items[i + 1 :]:
            try:
                same = os.path.samefile(a, b)
            except OSError:
                same = False
            if same:
                raise OutputRefused(fb, str(b), f"is the same file as {fa}")


def is_temp_name(name: str, target: str | None = None) -> bool:
    """Whether ``name`` is one of :func:`atomic_write`'s temporary names (for ``target``)."""
    return _temp_token(name, target) is not None


def _temp_token(name: str, target: str | None) -> re.Match[str] | None:
    if not (name.startswith(".") and name.endswith(TEMP_SUFFIX)):
        return None
    stem = name[1 : -len(TEMP_SUFFIX)]
    base, _, token = stem.rpartition(".")
    m = _TOKEN.fullmatch(token)
    if m is None or not base or (target is not None and base != target):
        return None
    return m


def temp_name(target: str, pid: int | None = None) -> str:
    """A fresh temporary name for the file ``target`` (a name), written by process ``pid``."""
    return (
        f".{target}.p{os.getpid() if pid is None else int(pid)}-{secrets.token_hex(4)}{TEMP_SUFFIX}"
    )


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # another user's process, or not decidable: keep its file
    return True


def _remove_stale(target: Path) -> None:
    """Remove the temporary files of ``target`` whose writer no longer runs (and nothing else)."""
    prefix = f".{target.name}."
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return
    now = time.time()
    for entry in entries:
        name = entry.name
        if not name.startswith(prefix):
            continue
        m = _temp_token(name, target.name)
        if m is None:
            continue
        try:
            st = entry.stat(follow_symlinks=False)
        except OSError:
            continue
        if not stat.S_ISREG(st.st_mode):
            continue
        if m.group(1) is not None:
            stale = not _alive(int(m.group(1)))
        else:  # an earlier version's name: no writer to ask, only age tells
            stale = now - st.st_mtime > STALE_UNKNOWN_WRITER_S
        if stale:
            try:
                os.unlink(entry.path)
            except OSError:
                pass


@contextmanager
def atomic_write(
    path: str | os.PathLike[str],
    *,
    field: str = "output",
    fsync: bool = True,
    clean_stale: bool | None = None,
) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it over ``path`` if the block succeeds.

    The target is re-checked (regular file, a link, or absent; not an input
    of the run) just before the rename; on any exception the temporary file
    is removed and the target untouched. A symbolic link at ``path`` is
    replaced by the new file, never written through. ``fsync``: flush the
    data to disk before the rename (off for files that are verified when
    read back, such as checkpoint chunks). ``clean_stale`` (default: as
    ``fsync``): first remove the temporary files of the same target left by
    writers that no longer run (checkpoint chunks are cleaned by their store).
    """
    target = Path(path)
    check_file(target, field=field, probe=False)  # the temporary file below is the probe
    if fsync if clean_stale is None else clean_stale:
        _remove_stale(target)
    tmp = target.with_name(temp_name(target.name))
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    os.close(fd)
    try:
        yield tmp
        if not tmp.is_file():
            raise FileNotFoundError(f"the writer did not produce {tmp}")
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        check_file(target, field=field, probe=False)
        try:
            old = os.lstat(target)
        except FileNotFoundError:
            old = None
        if old is not None and stat.S_ISREG(old.st_mode):
            os.chmod(tmp, stat.S_IMODE(old.st_mode))
        os.replace(tmp, target)  # replaces a symbolic link itself, not the file it names
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def make_parents(path: str | os.PathLike[str], *, field: str = "output") -> Path:
    """Create the missing folders above ``path`` (API use); refuse if a file is in the way."""
    p = Path(path)
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise OutputRefused(field, str(p), "a file is in the way of its folder") from None
    return p


def write_text(path: str | os.PathLike[str], text: str, *, field: str = "output") -> Path:
    """Write ``text`` (UTF-8, ``\\n`` line ends) to ``path`` atomically."""
    with atomic_write(path, field=field) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes, *, field: str = "output") -> Path:
    """Write ``data`` to ``path`` atomically."""
    with atomic_write(path, field=field) as tmp:
        tmp.write_bytes(data)
    return Path(path)
