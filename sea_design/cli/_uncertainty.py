"""The ``--uncertainty`` option: a box of true plants around the nominal actuator."""

from __future__ import annotations

import argparse
import math

from ._common import UsageError, parse_float

__all__ = [
    "add_uncertainty_flag",
    "add_delay_interval_flag",
    "parse_uncertainty",
    "parse_delay_ms",
    "parse_bandwidth_band",
    "format_params",
]

_KEYS = ("jm", "bm", "k", "delay")


def parse_uncertainty(
    text: str, prog: str = "sea-design"
) -> dict[str, float | tuple[float, float]]:
    """``jm=10%,bm=30%,k=5%`` (relative half-widths) or ``jm=0.9:1.1`` (absolute, SI).

    Raises
    ------
    UsageError
        On an unknown key, a bare number (ambiguous: write 10% or LO:HI), a
        negative or non-finite value, or a repeated key.
    """
    out: dict[str, float | tuple[float, float]] = {}
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip(), value.strip()
        where = f"{prog}: --uncertainty {item!r}"
        if not sep or not value:
            raise UsageError(f"{where}: expected KEY=VALUE, e.g. jm=10%")
        if key not in _KEYS:
            raise UsageError(f"{where}: unknown parameter {key!r}; use {', '.join(_KEYS)}")
        if key in out:
            raise UsageError(f"{where}: {key} given twice")
        try:
            if value.endswith("%"):
                r = parse_float(value[:-1]) / 100.0
                if not math.isfinite(r) or r < 0:
                    raise ValueError
                out[key] = r
            elif ":" in value:
                lo_s, hi_s = value.split(":", 1)
                lo, hi = parse_float(lo_s), parse_float(hi_s)
                if not (math.isfinite(lo) and math.isfinite(hi)):
                    raise ValueError
                out[key] = (lo, hi)
            else:
                raise UsageError(
                    f"{where}: write a relative half-width with % (jm=10%) "
                    "or an absolute interval LO:HI in SI units (jm=0.9:1.1)"
                )
        except ValueError:
            raise UsageError(
                f"{where}: not a finite non-negative percentage or a LO:HI interval"
            ) from None
    if not out:
        raise UsageError(f"{prog}: --uncertainty {text!r}: no parameter given")
    return out


def add_uncertainty_flag(p: argparse.ArgumentParser) -> None:
    """--uncertainty KEY=VALUE[,...]."""
    p.add_argument(
        "--uncertainty",
        default=None,
        metavar="SPEC",
        help="box of true plants around the nominal model, e.g. jm=10%%,bm=30%%,k=5%% "
        "(relative) or jm=0.9:1.1 (absolute, SI); the DOB keeps the nominal model",
    )


def format_params(p: dict | None) -> str:
    """``jm=1.08361 bm=1.37914 k=1534`` (or ``-``)."""
    if not p:
        return "-"
    return " ".join(f"{k}={v:.6g}" for k, v in p.items())


def parse_delay_ms(text: str, prog: str = "sea-design") -> tuple[float, float]:
    """``--delay-ms LO:HI`` (ms) as (lo, hi) in s; UsageError naming the flag otherwise."""
    where = f"{prog}: --delay-ms {text!r}"
    lo_s, sep, hi_s = text.partition(":")
    try:
        if not sep:
            raise ValueError
        lo, hi = parse_float(lo_s.strip()), parse_float(hi_s.strip())
    except ValueError:
        raise UsageError(f"{where}: expected LO:HI in ms, e.g. 2.8:3.2", field="delay_ms") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0.0 or lo > hi:
        raise UsageError(f"{where}: need finite 0 <= LO <= HI (ms)", field="delay_ms")
    return lo * 1e-3, hi * 1e-3


def add_delay_interval_flag(p, how: str = "the whole delay on the output side") -> None:
    """--delay-ms LO:HI: an interval of the total loop delay."""
    p.add_argument(
        "--delay-ms",
        default=None,
        metavar="LO:HI",
        help=f"interval of the total delay T_i + T_o, ms ({how})",
    )


def parse_bandwidth_band(text: str, prog: str = "sea-design") -> float:
    """``--bandwidth-band 5%`` or ``0.05``: a relative half-width in (0, 1)."""
    try:
        x = parse_float(text[:-1]) / 100.0 if text.endswith("%") else parse_float(text)
    except ValueError:
        x = math.nan
    if not 0.0 < x < 1.0:
        raise UsageError(
            f"{prog}: --bandwidth-band {text!r}: a fraction in (0, 1) or a percentage such as 5%",
            field="bandwidth_band",
        )
    return x


def add_bandwidth_band_flag(p, help: str) -> None:
    """--bandwidth-band BAND (:func:`parse_bandwidth_band`)."""
    p.add_argument("--bandwidth-band", default=None, metavar="BAND", help=help)


def box_spec(uncertainty: str | None, delay_ms: str | None, prog: str) -> dict:
    """The box specification of ``--uncertainty`` and ``--delay-ms`` (the delay once)."""
    spec: dict = {} if uncertainty is None else dict(parse_uncertainty(uncertainty, prog))
    if delay_ms is not None:
        if "delay" in spec:
            raise UsageError(
                f"{prog}: the delay interval is given twice (--uncertainty delay=... and "
                "--delay-ms); give it once",
                field="delay_ms",
            )
        spec["delay"] = parse_delay_ms(delay_ms, prog)
    return spec
