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
import sys
from collections.abc import Sequence

from ..errors import InfeasibleDesign, SeaDesignError
from ._common import Parser, UsageError, emit_json, json_emitted, json_session

__all__ = ["main"]

# One module per command, each with ``register(subparsers)``; kept in this
# order on ``--help``.
_COMMANDS = (
    "gains",
    "passivity",
    "sweep",
    "export",
    "plot",
    "design",
    "synthesize",
    "generate",
    "identify",
)


def _parser() -> Parser:
    from .._version import __version__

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
    with json_session():
        code, message, field, extra = _run(args_list, want_json)
        if message:
            print(message, file=sys.stderr)
            if want_json and not json_emitted():
                emit_json({"error": message, "field": field, "exit_code": code, **extra})
    return code


def _run(args_list: list[str], want_json: bool) -> tuple[int, str, str | None, dict]:
    """(exit code, error line or "", field, extra JSON keys) of one CLI run."""
    from .._limits import allow_large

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
