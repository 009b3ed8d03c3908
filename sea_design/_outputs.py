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
* **atomic**: :func:`atomic_write` writes to a temporary file next to the
  target and renames it over the target only when the writer succeeded; the
  temporary file is removed on any failure, a symbolic link target is
  written through (the link stays), and the mode of a replaced file is kept.

Refusals raise :class:`~sea_design.errors.OutputRefused` (an
``InvalidParameter``: exit code 2 on the CLI) naming the option.
"""

from __future__ import annotations

import os
import secrets
import stat
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

from .errors import OutputRefused

__all__ = [
    "check_file",
    "check_folder",
    "check_distinct",
    "atomic_write",
    "write_text",
    "make_parents",
    "is_temp_name",
    "TEMP_SUFFIX",
]

#: Temporary files are named ``.NAME.<8 hex>.tmp`` next to the target.
TEMP_SUFFIX = ".tmp"


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def _check_name(field: str, path: Path) -> None:
    text = str(path)
    if not text or not path.name or path.name in (".", ".."):
        raise OutputRefused(field, text, "is not a file name")
    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise OutputRefused(field, text, "contains a control character (newline, tab, ...)")


def _check_parent(field: str, path: Path) -> None:
    parent = path.parent
    try:
        st = os.stat(parent)
    except FileNotFoundError:
        raise OutputRefused(field, str(path), f"folder {str(parent)!r} does not exist") from None
    except NotADirectoryError:
        raise OutputRefused(
            field, str(path), f"{str(parent)!r} is not a folder (a file is in the way)"
        ) from None
    if not stat.S_ISDIR(st.st_mode):
        raise OutputRefused(field, str(path), f"{str(parent)!r} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputRefused(field, str(path), f"folder {str(parent)!r} is not writable")


def check_file(
    path: str | os.PathLike[str],
    *,
    field: str = "output",
    suffixes: Iterable[str] | None = None,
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
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise OutputRefused(field, str(p), "is a dangling symbolic link") from None
        st = None
    except NotADirectoryError:
        st = None  # reported by the parent check below
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise OutputRefused(
                field, str(p), f"exists and is {_kind(st.st_mode)}, not a regular file"
            )
        if not os.access(p, os.W_OK):
            raise OutputRefused(field, str(p), "exists and is read-only")
    _check_parent(field, Path(os.path.realpath(p)) if st is not None else p)
    return p


def check_folder(path: str | os.PathLike[str], *, field: str = "output") -> Path:
    """Check an output folder before computing: a folder or absent, with an existing parent."""
    p = Path(path)
    _check_name(field, p)
    try:
        st = os.stat(p)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    if st is not None:
        if not stat.S_ISDIR(st.st_mode):
            raise OutputRefused(field, str(p), f"exists and is {_kind(st.st_mode)}, not a folder")
        if not os.access(p, os.W_OK | os.X_OK):
            raise OutputRefused(field, str(p), "folder is not writable")
        return p
    _check_parent(field, p)
    return p


def _key(path: Path) -> str:
    return os.path.normcase(os.path.realpath(path))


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
    if not (name.startswith(".") and name.endswith(TEMP_SUFFIX)):
        return False
    stem = name[1 : -len(TEMP_SUFFIX)]
    base, _, token = stem.rpartition(".")
    if len(token) != 8 or any(c not in "0123456789abcdef" for c in token):
        return False
    return target is None or base == target


@contextmanager
def atomic_write(
    path: str | os.PathLike[str], *, field: str = "output", fsync: bool = True
) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it over ``path`` if the block succeeds.

    The target is re-checked (regular file or absent) just before the rename;
    on any exception the temporary file is removed and the target untouched.
    ``fsync``: flush the data to disk before the rename (off for files that
    are verified when read back, such as checkpoint chunks).
    """
    target = Path(os.path.realpath(path)) if os.path.islink(path) else Path(path)
    check_file(target, field=field)
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}{TEMP_SUFFIX}")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    os.close(fd)
    try:
        yield tmp
        if not tmp.is_file():
            raise FileNotFoundError(f"the writer did not produce {tmp}")
        if fsync:
            with open(tmp, "rb") as fh:
                os.fsync(fh.fileno())
        check_file(target, field=field)
        try:
            os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))
        except FileNotFoundError:
            pass
        os.replace(tmp, target)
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
