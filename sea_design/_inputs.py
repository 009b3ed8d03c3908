"""Safe inputs: the one reader of the files a user hands to sea-design.

Every input file (a CSV record, an actuator TOML, a robot file, a
controller's ``design.json``) is read by :func:`read_input_text`, so the
rules are the same everywhere (``docs/input_ranges.md``):

* **regular files only**: a FIFO, a device (``/dev/zero``), a socket or a
  folder is refused before it is read, without blocking (the file is opened
  non-blocking and checked on its descriptor, so a FIFO swapped in after the
  check cannot hang the run either);
* **a size cap**: :data:`MAX_DATA_BYTES` for data records,
  :data:`MAX_CONFIG_BYTES` for TOML/JSON files, checked on the size before
  reading and on the bytes read (a file that grows while it is read);
* **text**: UTF-8 (a leading byte-order mark is dropped).

A refusal is an :class:`InputRefused` (an :class:`~sea_design.errors.InvalidData`:
exit code 2 on the CLI, one line naming the file), with ``field``, the option
that named the file. :func:`loads_toml` and :func:`loads_json` turn the
errors of :mod:`tomllib` and :mod:`json`, including the ``RecursionError`` of
a deeply nested document, into :class:`~sea_design.errors.InvalidData` naming
the file.
"""

from __future__ import annotations

import json
import os
import stat
import tomllib
from typing import Any

from .errors import InvalidData

__all__ = [
    "MAX_DATA_BYTES",
    "MAX_CONFIG_BYTES",
    "InputRefused",
    "file_kind",
    "read_input_bytes",
    "read_input_text",
    "loads_toml",
    "loads_json",
]

#: Largest data record (CSV) read: 64 MiB, about 1.4 million rows of
#: ``t,u,tau_k,theta_m`` (23 minutes at 1 kHz).
MAX_DATA_BYTES = 64 * 2**20
#: Largest TOML or JSON file read (actuator, robot and controller files): 4 MiB.
MAX_CONFIG_BYTES = 4 * 2**20

_CHUNK = 1 << 20


class InputRefused(InvalidData):
    """An input file that is not read: not a regular file, too large, unreadable, not UTF-8.

    ``field`` names the option (``data``, ``actuator``, ``config``, ``controller``).
    """

    def __init__(self, field: str, path: str, requirement: str) -> None:
        super().__init__(f"{path}: {requirement}")
        self.field = field
        self.path = path
        self.requirement = requirement


def file_kind(mode: int) -> str:
    """What a file of this ``st_mode`` is, in words (``"a FIFO"``, ...)."""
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


def _mib(n: int) -> str:
    return f"{n / 2**20:.4g} MiB"


def read_input_bytes(
    path: str | os.PathLike[str], *, field: str, max_bytes: int = MAX_CONFIG_BYTES
) -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` (see the module docstring).

    Raises
    ------
    InputRefused
        Not a regular file (checked before opening and on the open
        descriptor), larger than ``max_bytes``, or unreadable.
    """
    name = str(path)
    limit = int(max_bytes)

    def too_large(size: str) -> InputRefused:
        return InputRefused(
            field, name, f"is {size}, over the limit of {_mib(limit)} for an input file"
        )

    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode):
            raise InputRefused(field, name, f"is {file_kind(st.st_mode)}, not a regular file")
        if st.st_size > limit:
            raise too_large(_mib(st.st_size))
        # non-blocking: a FIFO put in its place after the check cannot block the open
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except InputRefused:
        raise
    except OSError as exc:
        raise InputRefused(field, name, f"cannot read ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise InputRefused(field, name, f"is {file_kind(st.st_mode)}, not a regular file")
        parts: list[bytes] = []
        total = 0
        while True:
            block = os.read(fd, min(_CHUNK, limit + 1 - total))
            if not block:
                break
            parts.append(block)
            total += len(block)
            if total > limit:
                raise too_large(f"more than {_mib(limit)}")
    except OSError as exc:
        raise InputRefused(field, name, f"cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    return b"".join(parts)


def read_input_text(
    path: str | os.PathLike[str], *, field: str, max_bytes: int = MAX_CONFIG_BYTES
) -> str:
    """The UTF-8 text of the regular file ``path``, at most ``max_bytes`` bytes.

    Parameters
    ----------
    path : str or Path
    field : str
        The option that named the file (``data``, ``actuator``, ``config``), as ``field``.
    max_bytes : int
        :data:`MAX_DATA_BYTES` for records, :data:`MAX_CONFIG_BYTES` (default) for TOML/JSON.

    Raises
    ------
    InputRefused
        Not a regular file, too large, unreadable, or not UTF-8 text.
    """
    data = read_input_bytes(path, field=field, max_bytes=max_bytes)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputRefused(
            field,
            str(path),
            f"is not UTF-8 text (byte {exc.start}: {data[exc.start : exc.start + 1]!r})",
        ) from None


def loads_toml(text: str, where: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse TOML text; its errors become :class:`~sea_design.errors.InvalidData` naming ``where``.

    A document nested too deeply for the parser (``RecursionError``) is one of them.
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidData(f"{where}: not valid TOML ({exc})") from None
    except RecursionError:
        raise InvalidData(f"{where}: not valid TOML (nested too deeply)") from None


def loads_json(text: str, where: str | os.PathLike[str]) -> Any:
    """Parse JSON text; its errors become :class:`~sea_design.errors.InvalidData` naming ``where``.

    A document nested too deeply for the parser (``RecursionError``) is one of them.
    """
    try:
        return json.loads(text)
    except ValueError as exc:
        raise InvalidData(f"{where}: not JSON ({exc})") from None
    except RecursionError:
        raise InvalidData(f"{where}: not JSON (nested too deeply)") from None
