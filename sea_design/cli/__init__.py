"""The ``sea-design`` command line: a thin layer over the API.

Exit codes: 0 ok, 1 failure, 2 bad input or infeasible demand. Every error is
one line on stderr, never a traceback.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from ..errors import SeaDesignError
from ._common import Parser, UsageError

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


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI in-process; returns the exit code."""
    try:
        parser = _parser()
        args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
        if getattr(args, "run", None) is None:
            parser.print_help(sys.stderr)
            return 2
        return int(args.run(args))
    except UsageError as exc:
        print(str(exc).splitlines()[0], file=sys.stderr)
        return 2
    except (SeaDesignError, ValueError) as exc:
        msg = " ".join(str(exc).split())
        print(f"sea-design: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sea-design: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:
        msg = " ".join(str(exc).split())
        print(f"sea-design: failure: {type(exc).__name__}: {msg}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
