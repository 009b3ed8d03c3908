"""``sea-design generate``: regenerate (or ``--check``) ``sea_design/_generated``.

The generated code comes from the sympy derivations (``python -m derivations``).
"""

from __future__ import annotations

import argparse

from .._outputs import check_folder

__all__ = ["register"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "generate", help="regenerate the code derived by sympy (python -m derivations)"
    )
    p.add_argument("--out", default=None, help="output folder (default sea_design/_generated)")
    p.add_argument("--check", action="store_true", help="exit 1 if the committed files are stale")
    p.set_defaults(run=run)


def run(a: argparse.Namespace) -> int:
    if a.out is not None:
        check_folder(a.out, field="out")  # before the (slow) derivation
    from derivations.__main__ import main as derive  # lazy: sympy, only to regenerate

    argv = (["--out", a.out] if a.out is not None else []) + (["--check"] if a.check else [])
    return derive(argv)
