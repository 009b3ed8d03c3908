"""Render a :class:`~sea_design.discrete.DiscreteControllerDesign` as C99 text.

One renderer for every realization of the controller, driven by the Jinja2
templates in ``sea_design/export/templates`` (hand-written C with
placeholders) and the generated formula fragments in ``sea_design/_generated``
(``c_formulas_*.j2``, produced by ``python -m derivations``). The user's
prefix is substituted while rendering: every symbol of the generated code
carries it, so several controllers link into one firmware; the controller
uses no malloc, no mutable global state and no library call.

Pure functions: each returns the text of one file, nothing is written here
(see :mod:`sea_design.export.files`). The arithmetic of ``PREFIX_step`` is
that of :meth:`sea_design.discrete.DiscreteController.step`, operation by
operation (compile with ``-ffp-contract=off`` to keep the compiler from
fusing multiply-adds, which would change the last bits).
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

from ..discrete.design import DiscreteControllerDesign, FilterStage
from ..discrete.precision import float_precision_report
from ..errors import InvalidParameter

__all__ = [
    "Precision",
    "validate_prefix",
    "validate_precision",
    "check_precision",
    "template_environment",
    "render_header",
    "render_source",
    "render_design_header",
    "render_design_source",
    "render_makefile",
    "render_example",
    "render_all",
    "TEMPLATE_DIR",
    "GENERATED_DIR",
    "RESERVED_PREFIXES",
]

Precision = Literal["double", "float"]

#: Hand-written templates of the exported files.
TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"
#: Generated formula fragments (``python -m derivations``).
GENERATED_DIR = Path(__file__).resolve().parent.parent / "_generated"

_PREFIX_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,47}")
_C_KEYWORDS = frozenset(
    """auto break case char const continue default do double else enum extern
float for goto if inline int long register restrict return short signed sizeof static struct
switch typedef union unsigned void volatile while _Bool _Complex _Imaginary
alignas alignof bool constexpr false nullptr static_assert thread_local true typeof
typeof_unqual""".split()
)  # C99 keywords and those C23 adds
#: Names of files every export writes besides PREFIX*.[ch] (a prefix must not collide).
_FIXED_FILES = frozenset({"example_main"})
#: Prefixes whose files (PREFIX.h) would shadow a C99 standard header.
RESERVED_PREFIXES = frozenset(
    """assert complex ctype errno fenv float inttypes iso646 limits
locale math setjmp signal stdarg stdbool stddef stdint stdio stdlib string tgmath time wchar
wctype""".split()
)


def validate_prefix(prefix: str) -> str:
    """Return ``prefix`` if it can start every C symbol and name the files, else raise.

    A letter then letters, digits or ``_`` (at most 48 characters, the whole
    string: no trailing newline), not a C99/C23 keyword, not the name of a C
    standard header in any letter case (``PREFIX.h`` would shadow it, also on
    case-insensitive file systems), not the stem of another exported file
    (``example_main``), not ending in ``_`` (the renderer adds one).

    Raises
    ------
    InvalidParameter
        Naming the field ``name`` and the value.
    """
    if (
        not isinstance(prefix, str)
        or not _PREFIX_RE.fullmatch(prefix)
        or prefix.endswith("_")
        or prefix in _C_KEYWORDS
        or prefix.lower() in RESERVED_PREFIXES
        or prefix.lower() in _FIXED_FILES
    ):
        raise InvalidParameter(
            "name",
            prefix,
            "must be a C identifier (a letter, then letters, "
            "digits or '_', at most 48, not ending in '_'), not a C keyword, "
            "not a C standard header name and not example_main",
        )
    return prefix


def validate_precision(precision: str) -> Precision:
    """``"double"`` or ``"float"``, else :class:`InvalidParameter`."""
    if precision not in ("double", "float"):
        raise InvalidParameter("precision", precision, "must be 'double' or 'float'")
    return precision  # type: ignore[return-value]


def check_precision(design: DiscreteControllerDesign, precision: Precision) -> None:
    """Refuse ``float`` when the realization's coefficient or arithmetic error is too large
    (:func:`~sea_design.discrete.float_precision_report`)."""
    if precision == "float":
        rep = float_precision_report(design)
        if not rep["ok"]:
            raise InvalidParameter("precision", precision, f"{rep['reason']}; export with --double")


def _lit(x: float, precision: Precision = "double") -> str:
    """A C literal that round-trips ``x`` (repr is the shortest exact decimal)."""
    text = repr(float(x))
    if "." not in text and "e" not in text:
        text += ".0"
    return text + ("f" if precision == "float" else "")


@lru_cache(maxsize=2)
def template_environment(precision: Precision = "double") -> Any:
    """The Jinja2 environment of the C templates, with the literal filters for ``precision``."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader([str(TEMPLATE_DIR), str(GENERATED_DIR)]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["c_lit"] = lambda x: _lit(x, precision)
    env.filters["c_double"] = lambda x: _lit(x, "double")
    env.filters["c_array"] = lambda xs: "{" + ", ".join(_lit(v, precision) for v in xs) + "}"
    env.filters["g10"] = lambda x: f"{float(x):.10g}"
    env.filters["repr"] = lambda x: repr(float(x))
    return env


def _poly_text(p: tuple[float, ...]) -> str:
    n = len(p) - 1
    terms = []
    for i, c in enumerate(p):
        k = n - i
        terms.append(f"{c:.6g}" + ("" if k == 0 else " s" if k == 1 else f" s^{k}"))
    return " + ".join(terms)


def _stage_row(st: FilterStage, order: int) -> tuple[list[float], str]:
    p = st.padded(order)
    row = list(p.delta_b) + list(p.delta_a[1:])
    comment = f"({_poly_text(st.num_s)}) / ({_poly_text(st.den_s)}), poles at {st.pole_hz:.4g} Hz"
    return row, comment


def _context(design: DiscreteControllerDesign, prefix: str, precision: str) -> dict[str, Any]:
    from ..discrete.controller import STATE_LIMIT

    p = validate_prefix(prefix)
    t = validate_precision(precision)
    d = design
    limited, layer = d.tau_max is not None, d.passivity_layer
    fix = (["sat"] if limited else []) + (["faded"] if layer is not None else [])
    return {
        "d": d,
        "p": p,
        "P": p.upper(),
        "t": t,
        "limited": limited,
        "layer": layer,
        "reference_fix": bool(fix),
        "fix_conditions": fix,
        "state_limit": STATE_LIMIT,
        "pd_order": len(d.pd_a) - 1,
        "pd_row": list(d.pd_delta_b) + list(d.pd_delta_a[1:]),
        "q_rows": [_stage_row(s, d.q_order) for s in d.q_stages],
        "qhinv_rows": [_stage_row(s, d.qhinv_order) for s in d.qhinv_stages],
        "step": 0.1 * (d.tau_max if d.tau_max is not None else 100.0),
    }


def _render(
    name: str, design: DiscreteControllerDesign | None, prefix: str, precision: Precision
) -> str:
    env = template_environment(validate_precision(precision))
    if design is None:
        p = validate_prefix(prefix)
        ctx: dict[str, Any] = {"p": p, "P": p.upper(), "prefix": p}
    else:
        ctx = _context(design, prefix, precision)
        ctx["prefix"] = ctx["p"]
    return str(env.get_template(name).render(**ctx))


def render_header(
    design: DiscreteControllerDesign, prefix: str, precision: Precision = "double"
) -> str:
    """Text of ``PREFIX.h``: stage counts, state struct, init/reset/step prototypes.

    Raises :class:`InvalidParameter` for ``precision="float"`` when
    :func:`~sea_design.discrete.float_coefficient_error` exceeds
    :data:`~sea_design.discrete.FLOAT_MAX_ERROR`.
    """
    check_precision(design, precision)
    return _render("controller.h.j2", design, prefix, precision)


def render_source(
    design: DiscreteControllerDesign, prefix: str, precision: Precision = "double"
) -> str:
    """Text of ``PREFIX.c``: the stage coefficients as ``static const`` and the step."""
    check_precision(design, precision)
    return _render("controller.c.j2", design, prefix, precision)


def render_design_header(prefix: str) -> str:
    """Text of ``PREFIX_design.h``: the generated formulas' prototypes plus ``PREFIX_tune``."""
    return _render("design.h.j2", None, prefix, "double")


def render_design_source(prefix: str) -> str:
    """Text of ``PREFIX_design.c``: the generated formulas plus the solver ``PREFIX_tune``."""
    return _render("design.c.j2", None, prefix, "double")


def render_makefile(prefix: str) -> str:
    """Text of the ``Makefile``: static library, example program, clean."""
    return _render("Makefile.j2", None, prefix, "double")


def render_example(
    design: DiscreteControllerDesign, prefix: str, precision: Precision = "double"
) -> str:
    """Text of ``example_main.c``: a 50 ms locked-output step response and a retune."""
    return _render("example_main.c.j2", design, prefix, precision)


def render_all(
    design: DiscreteControllerDesign,
    prefix: str = "sea_controller",
    precision: Precision = "double",
) -> dict[str, str]:
    """Every C/Make file of an export, as {file name: text} (design.json is separate)."""
    p = validate_prefix(prefix)
    return {
        f"{p}.h": render_header(design, p, precision),
        f"{p}.c": render_source(design, p, precision),
        f"{p}_design.h": render_design_header(p),
        f"{p}_design.c": render_design_source(p),
        "Makefile": render_makefile(p),
        "example_main.c": render_example(design, p, precision),
    }
