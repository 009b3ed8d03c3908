"""The ``sea-design`` command line: a thin layer over the API.

Exit codes: 0 ok, 1 failure (not passive, not certified, an unexpected
error), 2 bad input or infeasible demand, 130 interrupted. Every error is one
line on stderr, never a traceback; with ``--json`` every run prints exactly
one JSON object on stdout, errors included.
"""

from __future__ import annotations

import contextlib
import importlib
import io
import os
import sys
import typing
from collections.abc import Iterator, Sequence

from .._limits import allow_large
from .._outputs import inputs_of_run, protect_inputs
from .._version import __version__
from ..errors import InfeasibleDesign, SeaDesignError
from ._common import Parser, UsageError, emit_json, json_emitted, json_session

__all__ = ["main"]

# One module per command, each with ``register(subparsers)``; kept in this
# order on ``--help``.
_COMMANDS = (
    "gains",
    "passivity",
    "sweep",
    "frontier",
    "export",
    "plot",
    "design",
    "synthesize",
    "generate",
    "identify",
)


def _parser() -> Parser:
    p = Parser(
        prog="sea-design",
        description="Design SEA torque controllers: decoupled PD "
        "tuning, certified passive DOB, sweeps and C export. Frequencies in Hz.",
    )
    p.add_argument("--version", action="version", version=f"sea-design {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in _COMMANDS:
        importlib.import_module(f".{name}", __name__).register(sub)
    return p


#: Options that name input files: no output of the run may replace one (docs/outputs.md).
INPUT_OPTIONS = ("data", "actuator", "controller", "config")


def _protect_inputs(args: object) -> None:
    """Register the run's input files with :mod:`sea_design._outputs`: no output may be one."""
    given = {name: getattr(args, name, None) for name in INPUT_OPTIONS}
    protect_inputs({k: v for k, v in given.items() if isinstance(v, (str, os.PathLike))})


def _wants_json(argv: list[str]) -> bool:
    """Whether ``--json`` (or an abbreviation argparse would accept) is among the options."""
    for tok in argv:
        if tok == "--":
            return False
        if len(tok) >= 3 and "--json".startswith(tok):
            return True
    return False


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI in-process; returns the exit code.

    Errors are one line on stderr (never a traceback); with ``--json`` the
    run also prints exactly one JSON object on stdout, errors included:
    ``{"error": message, "field": option or null, "exit_code": code, ...}``.
    """
    args_list = list(sys.argv[1:] if argv is None else argv)
    want_json = _wants_json(args_list)
    with json_session(), inputs_of_run(), _json_stdout(want_json):
        code, message, field, extra = _run(args_list, want_json)
        if message:
            print(message, file=sys.stderr)
            if want_json and not json_emitted():
                emit_json({"error": message, "field": field, "exit_code": code, **extra})
    return code


def _flush_c_stdio() -> None:
    """Flush the C library's stdio buffers (text a library printf'd but did not flush)."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no libc to ask (not POSIX): nothing buffered
        pass


class _JsonRouter(io.TextIOBase):
    """``sys.stdout`` of a ``--json`` run: :func:`emit_json` reaches stdout, all else stderr."""

    def __init__(self, json_out: typing.TextIO, other: typing.TextIO) -> None:
        super().__init__()
        self._json, self._other = json_out, other

    def _target(self) -> typing.TextIO:
        caller = sys._getframe(2).f_code
        return self._json if caller is _EMIT_CODE else self._other

    def write(self, text: str) -> int:
        return self._target().write(text)

    def flush(self) -> None:
        self._json.flush()
        self._other.flush()

    def writable(self) -> bool:
        return True

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return getattr(self._json, "encoding", None) or "utf-8"

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:  # a library writing to "stdout" by descriptor reaches stderr
        return self._other.fileno()


_EMIT_CODE = emit_json.__code__


@contextlib.contextmanager
def _json_stdout(want_json: bool) -> Iterator[None]:
    """With ``--json``: stdout carries the one JSON object and nothing else.

    Whatever else is printed while the command runs goes to stderr: Python
    prints through ``sys.stdout`` (a router that passes only
    :func:`~sea_design.cli._common.emit_json` through), and writes of compiled
    libraries to the process's file descriptor 1 (LAPACK's ``** On entry to
    DLASCL``), which is pointed at stderr (``os.dup2``) for the run; the JSON
    goes to the saved real stdout. C stdio buffers are flushed before fd 1 is
    restored, so buffered library text lands on stderr too.
    """
    if not want_json:
        yield
        return
    real = sys.stdout
    try:
        real.flush()
        sys.stderr.flush()
        saved = os.dup(1)
    except (OSError, ValueError, AttributeError):  # no fd 1 (closed): Python level only
        saved = None
    own: typing.TextIO | None = None
    try:
        try:
            on_fd1 = saved is not None and real.fileno() == 1
        except (OSError, ValueError, AttributeError, io.UnsupportedOperation):
            on_fd1 = False  # a capture object (pytest) or a redirected stream
        if on_fd1:
            assert saved is not None
            own = open(
                saved,
                "w",
                encoding=getattr(real, "encoding", None) or "utf-8",
                errors=getattr(real, "errors", None) or "strict",
                closefd=False,
            )
        json_out = own if own is not None else real
        if saved is not None:
            os.dup2(2, 1)
        sys.stdout = _JsonRouter(json_out, sys.stderr)
        try:
            yield
        finally:
            sys.stdout = real
            _flush_c_stdio()
            if own is not None:
                own.flush()
    finally:
        if saved is not None:
            try:
                sys.stderr.flush()
            finally:
                os.dup2(saved, 1)
                os.close(saved)
        if own is not None:
            own.close()


def _run(args_list: list[str], want_json: bool) -> tuple[int, str, str | None, dict]:
    """(exit code, error line or "", field, extra JSON keys) of one CLI run."""
    prog = "sea-design"
    try:
        parser = _parser()
        if want_json:  # --help/--version text would not be JSON: keep it for the object
            buf = io.StringIO()
            try:
                with contextlib.redirect_stdout(buf):
                    args = parser.parse_args(args_list)
            except SystemExit as exc:
                emit_json({"help": buf.getvalue(), "exit_code": exc.code or 0})
                return int(exc.code or 0), "", None, {}
        else:
            args = parser.parse_args(args_list)
        if getattr(args, "run", None) is None:
            raise UsageError(
                "sea-design: no command given (sea-design --help lists them)", field="command"
            )
        prog = f"sea-design {args.command}"
        _protect_inputs(args)
        if getattr(args, "kind", None) and args.command == "plot":
            prog += f" {args.kind}"
        with allow_large(bool(getattr(args, "allow_large", False))):
            return int(args.run(args)), "", None, {}
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0), "", None, {}
    except UsageError as exc:
        return 2, _one_line(str(exc).splitlines()[0]), exc.field, {}
    except InfeasibleDesign as exc:
        msg = _one_line(exc)
        extra = {"feasible": False, "reason": msg, "constraint": exc.constraint, **exc.details}
        return 2, f"{prog}: infeasible: {msg}", None, extra
    except (SeaDesignError, ValueError) as exc:
        return 2, f"{prog}: error: {_one_line(exc)}", getattr(exc, "field", None), {}
    except KeyboardInterrupt:
        return 130, f"{prog}: interrupted", None, {}
    except Exception as exc:
        return 1, f"{prog}: failure: {type(exc).__name__}: {_one_line(exc)}", None, {}


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
