"""The box a robust design is made for: from a specification or an identified actuator file.

``sea-design design --uncertainty ... --delay-ms ...`` and ``--actuator FILE --robust``
(the file's identified confidence box, its delay interval widened by the
computation jitter) both end in a :class:`~sea_design.design_result.RobustDemand`,
which :func:`sea_design.pipeline.build_design` tunes and certifies for.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ._validate import physical
from .design_result import ROBUST_BANDWIDTH_BAND, RobustDemand
from .errors import BoxRefused, InvalidData, InvalidParameter
from .estimation.covariance import WHITENESS_LAGS, WHITENESS_THRESHOLD
from .model.actuator import Actuator
from .model.actuator_file import ActuatorFile, actuator_from_table, read_actuator_table
from .passivity.robust_box import UncertaintyBox

__all__ = [
    "as_robust_demand",
    "robust_from_spec",
    "robust_from_actuator_file",
    "robust_from_actuator_table",
    "identified_box_refusal",
]


def as_robust_demand(robust: UncertaintyBox | RobustDemand | None) -> RobustDemand | None:
    if robust is None or isinstance(robust, RobustDemand):
        return robust
    if not isinstance(robust, UncertaintyBox):
        raise InvalidParameter(
            "robust", robust, "must be an UncertaintyBox (UncertaintyBox.from_spec) or None"
        )
    return RobustDemand(robust)


def robust_from_spec(
    actuator: Actuator,
    spec: Any,
    *,
    bandwidth_band: float = ROBUST_BANDWIDTH_BAND,
    source: str = "given",
) -> RobustDemand:
    """The :class:`RobustDemand` of a box specification around ``actuator``
    (:meth:`~sea_design.passivity.robust_box.UncertaintyBox.from_spec`: relative
    half-widths or absolute (lo, hi), ``delay`` the total loop delay in s)."""
    band = physical("bandwidth_band", bandwidth_band, "fraction")
    if not 0.0 < band < 1.0:
        raise InvalidParameter("bandwidth_band", bandwidth_band, "must lie in (0, 1)")
    return RobustDemand(UncertaintyBox.from_spec(actuator, spec), band, source)


def identified_box_refusal(path: str | Path) -> str | None:
    """Why the identified box of an actuator file must not be used (None: it may).

    ``sea-design identify -o`` records its fit in the file's ``[identification]``
    table: a residual that failed the Ljung-Box whiteness test (``whiteness_p``
    below :data:`~sea_design.estimation.covariance.WHITENESS_THRESHOLD`) without
    an explicit acceptance (``box_accepted``, ``widen``: identify's
    ``--accept-coloured`` / ``--widen``) refuses the box, as
    :meth:`sea_design.estimation.Identification.uncertainty` does.
    """
    return _refusal(read_actuator_table(path), str(path))


def _refusal(doc: Mapping[str, Any], where: str) -> str | None:
    """:func:`identified_box_refusal` of a parsed actuator table (``where``: its name)."""
    ident = doc.get("identification")
    if not isinstance(ident, dict):
        return None
    p = ident.get("whiteness_p")
    if isinstance(p, bool) or not isinstance(p, (int, float)) or p >= WHITENESS_THRESHOLD:
        return None
    if "box_accepted" in ident or "widen" in ident:
        return None
    return (
        f"the identified box of {where} is not handed to the robust certificate: the fit's "
        f"tau_k residual fails the Ljung-Box whiteness test ({WHITENESS_LAGS} lags, p = "
        f"{float(p):.3g} < {WHITENESS_THRESHOLD:g}), so the box may miss the true plant; "
        "identify again modelling the friction (--friction coulomb), or accept the box "
        "explicitly (identify --accept-coloured or --widen FACTOR)"
    )


def robust_from_actuator_file(
    path: str | Path,
    actuator: Actuator,
    *,
    jitter_s: float = 0.0,
    bandwidth_band: float = ROBUST_BANDWIDTH_BAND,
) -> RobustDemand:
    """The identified confidence box of an actuator file as a :class:`RobustDemand`.

    The file's ``[uncertainty]`` table (absolute or relative, as
    :func:`~sea_design.model.actuator_file.read_actuator_file` reads it) around
    ``actuator`` (the file's plant, possibly with flags overriding it); the
    delay interval is the table's ``delay`` (the fit's, else the actuator's
    total delay) widened by ±``jitter_s`` of computation jitter (the low end
    kept ≥ 0).

    Raises
    ------
    BoxRefused
        The file records a fit whose residual failed its whiteness test
        (:func:`identified_box_refusal`).
    InvalidData
        The file has no ``[uncertainty]`` box, or is not a valid actuator file.
    """
    return robust_from_actuator_table(  # the file read and parsed once
        read_actuator_table(path), actuator, str(path), jitter_s=jitter_s,
        bandwidth_band=bandwidth_band,
    )  # fmt: skip


def robust_from_actuator_table(
    table: Mapping[str, Any],
    actuator: Actuator,
    where: str,
    *,
    jitter_s: float = 0.0,
    bandwidth_band: float = ROBUST_BANDWIDTH_BAND,
) -> RobustDemand:
    """:func:`robust_from_actuator_file` of a parsed actuator table (e.g. a robot file's
    inline ``actuator = { ..., uncertainty = { ... } }``); ``where`` names it."""
    refusal = _refusal(table, where)
    if refusal is not None:
        raise BoxRefused(refusal, "Ljung-Box", threshold=WHITENESS_THRESHOLD)
    f = actuator_from_table(table, where)
    return _identified(f, actuator, where, jitter_s=jitter_s, bandwidth_band=bandwidth_band)


def _identified(
    f: ActuatorFile, actuator: Actuator, where: str, *, jitter_s: float, bandwidth_band: float
) -> RobustDemand:
    """The [uncertainty] box of an actuator file or table, the delay widened by the jitter."""
    jitter = physical("jitter_s", jitter_s, "delay")
    if not f.uncertainty:
        raise InvalidData(
            f"{where}: no [uncertainty] box to design for (write one with 'sea-design identify "
            "-o', or give the box explicitly)",
            key="uncertainty",
        )
    spec: dict[str, Any] = dict(f.uncertainty)
    lo, hi = spec.get("delay", (actuator.total_delay, actuator.total_delay))
    spec["delay"] = (max(0.0, lo - jitter), hi + jitter)
    conf = "" if f.confidence is None else f" ({100 * f.confidence:g} % confidence)"
    delay_from = "its delay interval" if "delay" in f.uncertainty else "its total delay"
    source = f"the [uncertainty] box of {where}{conf}, {delay_from}" + (
        f" widened by ±{jitter * 1e3:g} ms of jitter" if jitter > 0 else ""
    )
    return robust_from_spec(actuator, spec, bandwidth_band=bandwidth_band, source=source)
