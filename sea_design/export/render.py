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

import math
import re
import textwrap
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal

from ..discrete.controller import STATE_LIMIT
from ..discrete.design import DiscreteControllerDesign, FilterStage
from ..discrete.passivity_layer import layer_numbers
from ..discrete.precision import c_literal_problem, float_precision_report
from ..errors import InvalidParameter

__all__ = [
    "Precision",
    "validate_prefix",
    "validate_precision",
    "check_precision",
    "check_literals",
    "check_runtime_literals",
    "gains_record",
    "model_damping",
    "template_environment",
    "render_header",
    "render_source",
    "render_design_header",
    "export_file_names",
    "render_design_source",
    "render_makefile",
    "render_example",
    "render_all",
    "TEMPLATE_DIR",
    "GENERATED_DIR",
    "RESERVED_PREFIXES",
]

Precision = Literal["double", "float"]

#: Width of the wrapped comment lines of the summary.
_WRAP = 88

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
#: Stems of the export's other files; and make's makefile names (``make`` would rebuild
#: ``Makefile`` from ``Makefile.c`` by its implicit rule).
_FIXED_FILES = frozenset({"example_main", "makefile", "gnumakefile"})
#: Prefixes whose files (PREFIX.h) would shadow a C99 standard header.
RESERVED_PREFIXES = frozenset(
    """assert complex ctype errno fenv float inttypes iso646 limits
locale math setjmp signal stdarg stdbool stddef stdint stdio stdlib string tgmath time wchar
wctype stdalign stdatomic stdnoreturn threads uchar stdckdint stdbit
unistd pthread fcntl sched semaphore dirent termios poll strings""".split()
)  # C99/C11/C23 standard headers and the POSIX headers firmware commonly includes


def validate_prefix(prefix: str) -> str:
    """Return ``prefix`` if it can start every C symbol and name the files, else raise.

    A letter then letters, digits or ``_`` (at most 48 characters, the whole
    string: no trailing newline), not a C99/C23 keyword, not the name of a C
    standard or common POSIX header in any letter case (``PREFIX.h`` would shadow it,
    also on case-insensitive file systems), not the stem of another exported file
    (``example_main``) nor a makefile name (``Makefile``: make would rebuild it from
    ``Makefile.c``), not ending in ``_`` (the renderer adds one).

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
            "not a C standard or POSIX header name and not example_main or Makefile",
        )
    return prefix


def validate_precision(precision: str) -> Precision:
    """``"double"`` or ``"float"``, else :class:`InvalidParameter`."""
    if precision not in ("double", "float"):
        raise InvalidParameter("precision", precision, "must be 'double' or 'float'")
    return precision  # type: ignore[return-value]


def _refuse_literal(
    field: str, value: object, what: str, number: float, ctype: str, precision: str
) -> None:
    problem = c_literal_problem(number, ctype)
    if problem is None:
        return
    if what == field and number == value:
        req = f"cannot be written into the C as a {ctype}: {problem}"
    else:
        req = f"{what} = {number:.6g} cannot be written into the C as a {ctype}: {problem}"
    if ctype == "float":
        req += "; export with --double"
    elif precision == "float":
        req += " (a double of the float export)"
    raise InvalidParameter(field, value, req)


def check_runtime_literals(
    precision: Precision,
    *,
    tau_max: float | None = None,
    input_limit: float | None = None,
    alpha: float | None = None,
    layer: Any = None,
) -> None:
    """Refuse an option whose number (or a number derived from it) the C type cannot hold.

    Every number is written into the C as a literal of the controller's type
    (``precision``) and some also as a ``double`` macro; each must be finite
    and 0 or of normal magnitude (:func:`~sea_design.discrete.precision.c_literal_problem`).
    ``layer`` is a :class:`~sea_design.discrete.passivity_layer.PassivityLayerDesign`.
    Cheap: called by the CLI before the design, and by :func:`check_literals`.

    Raises
    ------
    InvalidParameter
        Naming the option (``tau_max``, ``input_limit``, ``alpha``,
        ``energy_tolerance``, ...) and its value.
    """
    t = validate_precision(precision)
    rows: list[tuple[str, Any, str, float, str]] = []
    if tau_max is not None:
        rows += [("tau_max", tau_max, "tau_max", tau_max, t)]
        rows += [("tau_max", tau_max, "the example's step 0.1 tau_max", 0.1 * tau_max, "double")]
    if input_limit is not None:
        rows += [("input_limit", input_limit, "input_limit", input_limit, c) for c in (t, "double")]
    if alpha is not None:
        rows += [("alpha", alpha, "alpha", alpha, t)]
    if layer is not None:
        for field, value, what, number in layer_numbers(layer):
            rows.append((field, value, what, number, t))
        v = layer.velocity_limit
        rows.append(("velocity_limit", v, "velocity_limit", v, "double"))
    for field, value, what, number, ctype in rows:
        _refuse_literal(field, value, what, float(number), ctype, t)


def check_literals(design: DiscreteControllerDesign, precision: Precision) -> None:
    """Refuse a design any of whose numbers the C cannot hold in ``precision``.

    The runtime options first (:func:`check_runtime_literals`), then the
    actuator, the gains and the rate (``double`` macros of the header and the
    example) and every coefficient of the realization (the controller's type).

    Raises
    ------
    InvalidParameter
        Naming the option the number comes from (``precision`` for a
        coefficient of the realization).
    """
    t = validate_precision(precision)
    d = design
    check_runtime_literals(
        t,
        tau_max=d.tau_max,
        input_limit=d.input_limit,
        alpha=d.alpha,
        layer=d.passivity_layer,
    )
    rows: list[tuple[str, Any, str, float, str]] = [
        ("rate_hz", d.rate_hz, "rate_hz", d.rate_hz, "double"),
        ("rate_hz", d.rate_hz, "the sample time 1/rate_hz", d.period_s, "double"),
        ("jm", d.jm, "jm", d.jm, "double"),
        ("bm", d.bm, "bm", d.bm, "double"),
        ("k", d.k, "k", d.k, "double"),
        ("kp", d.kp, "kp", d.kp, "double"),
        ("kd", d.kd, "kd", d.kd, "double"),
        ("gains", (d.kp, d.kd), "the bandwidth of H_n", d.prewarp_hz, "double"),
        ("gains", (d.kp, d.kd), "the damping of H_n", model_damping(d), "double"),
    ]
    coeffs: list[tuple[str, float]] = [("pd_stage", v) for v in _pd_row(d)]
    for name, stages, order in (
        ("q_stages", d.q_stages, d.q_order),
        ("qhinv_stages", d.qhinv_stages, d.qhinv_order),
    ):
        for i, st in enumerate(stages):
            coeffs += [(f"{name}[{i}]", v) for v in _stage_row(st, order)[0]]
    coeffs += [("loop_gain", d.loop_gain), ("pd_inverse", d.pd_inverse)]
    rows += [("precision", t, f"the coefficient {n}", v, t) for n, v in coeffs]
    for field, value, what, number, ctype in rows:
        _refuse_literal(field, value, what, float(number), ctype, t)


def check_precision(design: DiscreteControllerDesign, precision: Precision) -> None:
    """Refuse a number the C type cannot hold (:func:`check_literals`), and ``float`` when
    the realization's coefficient or arithmetic error is too large
    (:func:`~sea_design.discrete.float_precision_report`)."""
    check_literals(design, precision)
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


def _pd_row(d: DiscreteControllerDesign) -> list[float]:
    return list(d.pd_delta_b) + list(d.pd_delta_a[1:])


def model_damping(design: DiscreteControllerDesign) -> float:
    """Damping ratio of H_n with the design's gains: (b_m + k K_D)/(2 sqrt(j_m k (1 + K_P))).

    With the bandwidth of H_n (``design.bandwidth_hz``) it is the delay-free
    demand for which the corrected tuning (eq. 13, ``PREFIX_tune``) returns the
    design's gains: K_P = ω_c² j_m/k − 1 and K_D = (2 ζ ω_c j_m − b_m)/k.
    """
    d = design
    return (d.bm + d.k * d.kd) / (2.0 * math.sqrt(d.jm * d.k * (1.0 + d.kp)))


#: What each tuning method is tuned on (the summary of the exported files).
_METHOD_TEXT = {
    "corrected": "the corrected bandwidth equation (13) on the delay-free continuous model "
    "(no sample rate)",
    "naive": "the naive equations (9)-(11) on the delay-free continuous model (no sample rate)",
}


def gains_record(gains: Any) -> dict[str, Any] | None:
    """How the gains were tuned, for the summary of the files (None: not recorded).

    ``gains``: a :class:`~sea_design.tuning.PDDesign` or its ``to_dict()``
    (``design.json``'s ``gains``); a plain :class:`~sea_design.model.gains.PDGains`
    or None records nothing. Returns ``method``, ``rate_hz`` (the rate the
    gains were tuned at, None for the continuous methods), the demand
    ``bandwidth_hz``, ``damping`` and ``bandwidth_hz_achieved``, ``ti``, ``to``.
    """
    if gains is None:
        return None
    if not isinstance(gains, Mapping):
        to_dict = getattr(gains, "to_dict", None)
        if to_dict is None or getattr(gains, "method", None) is None:
            return None
        gains = to_dict()
    method = gains.get("method")
    if method is None:
        return None
    keys = ("rate_hz", "bandwidth_hz", "damping", "bandwidth_hz_achieved", "ti", "to")
    rec = {"method": str(method), **{k: gains.get(k) for k in keys}}
    if rec["method"] != "implemented":
        rec["rate_hz"] = None
    return rec


def _wrap(text: str) -> list[str]:
    keep = "-3 dB"  # never split across lines
    lines = textwrap.wrap(text.replace(keep, "-3\u00a0dB"), _WRAP, break_on_hyphens=False)
    return [ln.replace("\u00a0", " ") for ln in lines]


def _summary_lines(d: DiscreteControllerDesign, rec: dict[str, Any] | None) -> dict[str, Any]:
    """The summary's sentences on the gains and on the prewarping frequency, wrapped."""
    if rec is None:
        gains = "gains: given to discretize() (tuning method and rate not recorded),"
        reach = ""
    else:
        m = rec["method"]
        demand = ""
        if rec["bandwidth_hz"] is not None and rec["damping"] is not None:
            demand = f" for {rec['bandwidth_hz']:g} Hz, zeta_d = {rec['damping']:g}"
        if m == "implemented":
            delays = ""
            if rec["ti"] is not None and rec["to"] is not None:
                delays = f" with T_i = {1e3 * rec['ti']:g} ms, T_o = {1e3 * rec['to']:g} ms"
            how = (
                f"tuned at {rec['rate_hz']:g} Hz on the loop that runs (the ZOH plant{delays} "
                "and this controller)"
            )
        else:
            how = _METHOD_TEXT.get(m, f"method {m}")
        gains = f'gains: method "{m}", {how}{demand},'
        ach = rec["bandwidth_hz_achieved"]
        reach = ""
        if m == "implemented" and ach is not None:
            reach = f"; the loop that runs reaches {ach:.4g} Hz"
    prewarp = (
        f"torque limit {'none' if d.tau_max is None else f'{d.tau_max:.10g} N*m'}, "
        f"Tustin prewarped at {d.prewarp_hz:.10g} Hz, the delay-free continuous -3 dB "
        f"bandwidth of H_n with these gains (T = 0, ideal PD, no D filter){reach}"
    )
    return {"gains_lines": _wrap(gains), "prewarp_lines": _wrap(prewarp)}


def _context(
    design: DiscreteControllerDesign, prefix: str, precision: str, gains: Any = None
) -> dict[str, Any]:
    p = validate_prefix(prefix)
    t = validate_precision(precision)
    d = design
    rec = gains_record(gains)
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
        "pd_row": _pd_row(d),
        "model_damping": model_damping(d),
        "gains": rec,
        **_summary_lines(d, rec),
        "q_rows": [_stage_row(s, d.q_order) for s in d.q_stages],
        "qhinv_rows": [_stage_row(s, d.qhinv_order) for s in d.qhinv_stages],
        "step": 0.1 * (d.tau_max if d.tau_max is not None else 100.0),
    }


def _render(
    name: str,
    design: DiscreteControllerDesign | None,
    prefix: str,
    precision: Precision,
    gains: Any = None,
) -> str:
    env = template_environment(validate_precision(precision))
    if design is None:
        p = validate_prefix(prefix)
        ctx: dict[str, Any] = {"p": p, "P": p.upper(), "prefix": p}
    else:
        ctx = _context(design, prefix, precision, gains)
        ctx["prefix"] = ctx["p"]
    return str(env.get_template(name).render(**ctx))


def render_header(
    design: DiscreteControllerDesign,
    prefix: str,
    precision: Precision = "double",
    gains: Any = None,
) -> str:
    """Text of ``PREFIX.h``: stage counts, state struct, init/reset/step prototypes.

    Raises :class:`InvalidParameter` for ``precision="float"`` when
    :func:`~sea_design.discrete.float_coefficient_error` exceeds
    :data:`~sea_design.discrete.FLOAT_MAX_ERROR`.
    """
    check_precision(design, precision)
    return _render("controller.h.j2", design, prefix, precision, gains)


def render_source(
    design: DiscreteControllerDesign,
    prefix: str,
    precision: Precision = "double",
    gains: Any = None,
) -> str:
    """Text of ``PREFIX.c``: the stage coefficients as ``static const`` and the step."""
    check_precision(design, precision)
    return _render("controller.c.j2", design, prefix, precision, gains)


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
    design: DiscreteControllerDesign,
    prefix: str,
    precision: Precision = "double",
    gains: Any = None,
) -> str:
    """Text of ``example_main.c``: a 50 ms locked-output step response, then the exported
    gains and ``PREFIX_tune`` at their delay-free equivalent demand (which returns them)."""
    return _render("example_main.c.j2", design, prefix, precision, gains)


def export_file_names(prefix: str = "sea_controller") -> tuple[str, ...]:
    """The files of an export with ``prefix`` (those of :func:`render_all`, then design.json)."""
    p = validate_prefix(prefix)
    return (f"{p}.h", f"{p}.c", f"{p}_design.h", f"{p}_design.c", "Makefile", "example_main.c",
            "design.json")  # fmt: skip


def render_all(
    design: DiscreteControllerDesign,
    prefix: str = "sea_controller",
    precision: Precision = "double",
    gains: Any = None,
) -> dict[str, str]:
    """Every C/Make file of an export, as {file name: text} (design.json is separate).

    ``gains``: how the gains were tuned (:func:`gains_record`: a ``PDDesign`` or
    design.json's ``gains``), named in the summary of the files; None: not recorded.
    """
    p = validate_prefix(prefix)
    texts = (
        render_header(design, p, precision, gains),
        render_source(design, p, precision, gains),
        render_design_header(p),
        render_design_source(p),
        render_makefile(p),
        render_example(design, p, precision, gains),
    )
    return dict(zip(export_file_names(p), texts, strict=False))
