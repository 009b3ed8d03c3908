"""What the design report says, read off a design summary (the content of ``design.json``).

Pure functions of the JSON-ready summary, so a report can be re-rendered
from a ``design.json`` and so that keys other modules add appear without a
template change:

* :func:`gain_sets` — every named gain set: a top-level entry whose key
  contains ``"gains"`` holding ``kp`` and ``kd`` (``"gains"``,
  ``"gains_implemented"``, ...), or a dict of such sets (``{"paper": {...},
  "implemented": {...}}``), or a ``"gain_sets"`` list/dict;
* :func:`certificate_records` — every certificate: any dict in the summary
  (at any depth) with a ``"certificate"`` entry that is a
  :meth:`~sea_design.passivity.Certificate.to_dict` (``method``,
  ``statement``, ``model``, ``band_rad_s``), or a ``"certificates"`` list of
  such dicts; the verdict and the margins (α_max, bound, b*, delay margin,
  deficit, ...) are taken from the record's fields by name;
* :func:`design_warnings` — the findings that need action (non-passive,
  not certified, failed certificates, saturation, bandwidth or resonance
  far from the demand, an identified phase beyond 90°);
* :func:`reproduce_command`, :func:`versions` — how to get the same result.
"""

from __future__ import annotations

import math
import platform
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = [
    "GainSet",
    "CertificateRecord",
    "Warning_",
    "MARGIN_FIELDS",
    "gain_sets",
    "certificate_records",
    "design_warnings",
    "reproduce_command",
    "versions",
    "format_value",
    "band_text",
]

#: Record fields shown as margins: key -> (label, unit). Others are in "all fields".
#: α values are shown with 13 significant digits (the certified bracket is ~1e-12 wide).
MARGIN_FIELDS: dict[str, tuple[str, str]] = {
    "alpha_max": ("α_max (certified, never above the true value)", ""),
    "alpha_upper": ("proven upper bound of the true α_max", ""),
    "alpha_max_robust": ("robust α_max", ""),
    "alpha": ("α analysed", ""),
    "omega_critical": ("frequency where α_max is attained", "rad/s"),
    "min_re": ("lowest Re Z found", "N·m·s/rad"),
    "omega_worst": ("frequency of the lowest Re Z", "rad/s"),
    "deficit": ("environment damping still needed", "N·m·s/rad"),
    "env_damping_needed": ("b*: environment damping needed for coupled stability", "N·m·s/rad"),
    "b_star": ("b*: environment damping needed", "N·m·s/rad"),
    "delay_margin_s": ("delay margin", "s"),
    "delay_s": ("loop delay T_i + T_o", "s"),
    "margin": ("width of the certified bracket", ""),
    "worst_params": ("plant in the uncertainty box that limits α", ""),
}

#: Short labels of the margins (the robot's comparison table).
SHORT_LABELS = {
    "alpha_max": "α_max",
    "alpha_max_robust": "robust α_max",
    "min_re": "min Re Z",
    "deficit": "damping needed",
    "env_damping_needed": "b*",
    "b_star": "b*",
    "delay_margin_s": "delay margin",
    "worst_params": "worst plant",
}

#: Record titles by summary key (others: the key, humanized).
TITLES = {
    "alpha_max_delay_free": "α_max on the delay-free model (eq. 28)",
    "alpha_max_delayed": "α_max with the actuator's delays and the D filter (eq. 7)",
    "passivity": "passivity of the chosen α",
}

Severity = Literal["action", "caution"]


@dataclass(frozen=True)
class GainSet:
    """A named set of PD gains (``fields``: every scalar of the set)."""

    name: str
    kp: float
    kd: float
    fields: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class CertificateRecord:
    """One certificate, in words.

    Attributes
    ----------
    key : str
        Where it is in the summary (dotted path).
    title, model, method, statement, band : str
    verdict : str
        ``"passive"``, ``"not passive"``, ``"not passive for any α"``,
        ``"α_max = ..."``, ``"failed"``, ``"not certified"``.
    ok : bool or None
        True: a proven favourable verdict; False: proven unfavourable or
        failed; None: no verdict.
    certified : bool or None
    margins : list of (label, value text)
    short_margins : list of (short label, value text)
        The same margins with short labels (α_max, b*, delay margin, ...).
    fields : list of (name, value text)
        Every scalar of the record and its certificate.
    """

    key: str
    title: str
    model: str
    method: str
    statement: str
    band: str
    verdict: str
    ok: bool | None
    certified: bool | None
    margins: list[tuple[str, str]]
    fields: list[tuple[str, str]]
    short_margins: list[tuple[str, str]] = field(default_factory=list)


@dataclass(frozen=True)
class Warning_:
    """A finding that needs action (``severity="action"``) or attention (``"caution"``)."""

    severity: Severity
    title: str
    text: str


# -- formatting ---------------------------------------------------------------


def format_value(v: Any, unit: str = "") -> str:
    """A readable text of a summary value (floats to 6 significant digits, rad/s with Hz)."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isinf(v):
            return "∞"
        text = f"{v:.6g}"
        if unit == "rad/s" and math.isfinite(v):
            return f"{text} rad/s ({v / (2 * math.pi):.4g} Hz)"
        return f"{text} {unit}".strip()
    if isinstance(v, int):
        return f"{v} {unit}".strip()
    if isinstance(v, Mapping):
        return ", ".join(f"{k} = {format_value(x)}" for k, x in v.items())
    if isinstance(v, (list, tuple)):
        if len(v) > 8:
            return f"[{len(v)} values]"
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    return f"{v} {unit}".strip()


def band_text(band: Any) -> str:
    """``[lo, hi]`` in rad/s (hi None = ∞) as words."""
    if not isinstance(band, (list, tuple)) or len(band) != 2:
        return "—"
    lo, hi = band
    lo = 0.0 if lo is None else float(lo)
    if hi is None or (isinstance(hi, float) and math.isinf(hi)):
        return f"every frequency ω ≥ {lo:g} rad/s (0 to ∞)"
    hi = float(hi)
    return f"{lo:g} to {hi:.6g} rad/s ({lo / (2 * math.pi):.3g} to {hi / (2 * math.pi):.4g} Hz)"


def _humanize(key: str) -> str:
    return key.replace("_", " ").replace("alpha", "α").strip().capitalize()


def _scalars(d: Mapping[str, Any], prefix: str = "") -> Iterable[tuple[str, Any]]:
    for k, v in d.items():
        if isinstance(v, Mapping):
            yield from _scalars(v, f"{prefix}{k}.")
        elif not isinstance(v, (list, tuple)) or len(v) <= 8:
            yield f"{prefix}{k}", v


# -- gain sets ----------------------------------------------------------------


def _is_gains(d: Any) -> bool:
    return isinstance(d, Mapping) and "kp" in d and "kd" in d and "certificate" not in d


def _gain_set(name: str, d: Mapping[str, Any]) -> GainSet:
    scal = {k: v for k, v in d.items() if not isinstance(v, (Mapping, list, tuple))}
    return GainSet(name, float(d["kp"]), float(d["kd"]), scal)


def gain_sets(summary: Mapping[str, Any]) -> list[GainSet]:
    """Every named gain set of the summary, in the order of the summary."""
    out: list[GainSet] = []
    for key, value in summary.items():
        if key == "gain_sets":
            items = value.items() if isinstance(value, Mapping) else enumerate(value or [])
            for name, d in items:
                if _is_gains(d):
                    out.append(_gain_set(str(d.get("name", name)), d))
        elif key == "methods" and isinstance(value, Mapping):
            # the paper's and the implemented gains measured on the loop that runs
            for name, d in value.items():
                if _is_gains(d):
                    out.append(_gain_set(f"{name} (measured on the implemented loop)", d))
        elif "gains" in key and isinstance(value, Mapping):
            if _is_gains(value):
                label = value.get("method") or key
                out.append(_gain_set(key if key != "gains" else f"tuned ({label})", value))
            else:
                for name, d in value.items():
                    if _is_gains(d):
                        out.append(_gain_set(f"{name}", d))
    return out


# -- certificates -------------------------------------------------------------


def _is_certificate(d: Any) -> bool:
    return isinstance(d, Mapping) and "statement" in d and "method" in d


def _verdict(rec: Mapping[str, Any], cert: Mapping[str, Any]) -> tuple[str, bool | None]:
    status = rec.get("status")
    if isinstance(status, str) and status != "ok":
        return f"failed ({status})", False
    if rec.get("no_alpha_passive") or cert.get("no_alpha_passive"):
        return "not passive for any α (even α = 0)", False
    if "passive" in rec and isinstance(rec["passive"], bool):
        certified = rec.get("certified", True)
        if rec["passive"]:
            return ("passive" if certified else "passive (not proven)"), bool(certified) or None
        return ("not passive" if certified else "not passive (not proven)"), False
    if "alpha_max" in rec and isinstance(rec["alpha_max"], (int, float)):
        a = float(rec["alpha_max"])
        if a <= 0.0:
            return "α_max = 0: passive at α = 0 only", False
        return f"α_max = {a:.6g}", bool(rec.get("certified", True))
    if rec.get("certified") is False:
        return "not certified", None
    return "—", None


def _record(key: str, rec: Mapping[str, Any], cert: Mapping[str, Any]) -> CertificateRecord:
    verdict, ok = _verdict(rec, cert)
    margins, short = [], []
    for name, (label, unit) in MARGIN_FIELDS.items():
        for src in (rec, cert):
            if name in src and src[name] is not None:
                if name == "alpha" and "alpha_max" in rec:
                    continue
                val = src[name]
                if name.startswith("alpha") and isinstance(val, float):
                    margins.append((label, f"{val:.13g}"))
                else:
                    margins.append((label, format_value(val, unit)))
                if name in SHORT_LABELS:
                    short.append((SHORT_LABELS[name], format_value(val, unit)))
                break
    fields = [(k, format_value(v)) for k, v in _scalars(rec) if not k.startswith("certificate.")]
    fields += [(f"certificate.{k}", format_value(v)) for k, v in _scalars(cert)]
    certified = rec.get("certified")
    leaf = key.split(".")[-1]
    return CertificateRecord(
        key=key,
        title=str(rec.get("title") or TITLES.get(leaf) or _humanize(leaf)),
        model=str(cert.get("model", rec.get("model", "—"))),
        method=str(cert.get("method", "—")),
        statement=str(cert.get("statement", "")),
        band=band_text(cert.get("band_rad_s", rec.get("band_rad_s"))),
        verdict=verdict,
        ok=ok,
        certified=certified if isinstance(certified, bool) else None,
        margins=margins,
        fields=fields,
        short_margins=short,
    )


def certificate_records(summary: Mapping[str, Any]) -> list[CertificateRecord]:
    """Every certificate of the summary (depth-first, in the order of the summary).

    A failed certificate (``{"status": "failed: ..."}`` without a
    certificate) under a key starting with ``alpha_max`` or containing
    ``certificate`` is listed too, with the failure as its verdict.
    """
    out: list[CertificateRecord] = []

    def visit(key: str, d: Any) -> None:
        if isinstance(d, (list, tuple)):
            for i, x in enumerate(d):
                if isinstance(x, Mapping):
                    visit(f"{key}[{i}]", x)
            return
        if not isinstance(d, Mapping):
            return
        cert = d.get("certificate")
        if isinstance(cert, Mapping) and _is_certificate(cert):
            out.append(_record(key, d, cert))
            return
        leaf = key.split(".")[-1]
        status = d.get("status")
        if (
            isinstance(status, str)
            and status != "ok"
            and (leaf.startswith("alpha_max") or "certif" in leaf)
        ):
            out.append(_record(key, d, {}))
            return
        for k, v in d.items():
            visit(f"{key}.{k}" if key else str(k), v)

    visit("", summary)
    return out


# -- warnings -----------------------------------------------------------------


def design_warnings(summary: Mapping[str, Any]) -> list[Warning_]:
    """The findings of the summary that need action, most severe first."""
    w: list[Warning_] = []
    a = summary.get("alpha", {})
    am = summary.get("alpha_max_delay_free", {})
    if a.get("passive_delay_free") is False or a.get("passive") is False:
        w.append(
            Warning_(
                "action",
                "the chosen DOB gain is not passive",
                f"α = {format_value(a.get('value'))} is certified NOT passive on the delay-free "
                f"model (certified α_max = {format_value(am.get('alpha_max'))}); the design was "
                "accepted with --allow-nonpassive. Lower α to at most α_max, or make sure every "
                "environment brings the damping the certificate below asks for.",
            )
        )
    for rec in certificate_records(summary):
        if rec.ok is False:
            w.append(
                Warning_(
                    "action",
                    f"{rec.title}: {rec.verdict}",
                    rec.statement or "The certificate could not be computed; see its fields below.",
                )
            )
        elif rec.certified is False:
            w.append(Warning_("caution", f"{rec.title}: not certified", rec.statement))
    st = summary.get("step", {})
    sat = st.get("saturation_fraction")
    if isinstance(sat, (int, float)) and sat > 0:
        tau_max = summary.get("actuator", {}).get("tau_max")
        w.append(
            Warning_(
                "caution",
                "the step saturates the motor",
                f"The {format_value(st.get('amplitude_Nm'), 'N·m')} step holds the motor at its "
                f"limit τ_max = {format_value(tau_max, 'N·m')} for {100 * sat:.1f} % of the "
                "simulated samples; the linear analysis (bandwidth, passivity) does not cover "
                "those samples. Smaller or slower steps stay linear.",
            )
        )
    ti = summary.get("torque_identification", {})
    msat = ti.get("max_saturation_fraction")
    if isinstance(msat, (int, float)) and msat > 0:
        w.append(
            Warning_(
                "caution",
                "the identification saturated",
                f"The stepped sines hit τ_max in up to {100 * msat:.1f} % of the samples; the "
                "identified points there are not linear responses.",
            )
        )
    demanded = summary.get("demands", {}).get("wd_hz")
    bw = ti.get("bandwidth_hz")
    if isinstance(demanded, (int, float)) and isinstance(bw, (int, float)) and demanded > 0:
        dev = bw / demanded - 1.0
        if abs(dev) > 0.2:
            w.append(
                Warning_(
                    "action",
                    "the loop that runs does not have the demanded bandwidth",
                    f"The simulated loop (sampled controller, delays, D filter) reaches "
                    f"{bw:.4g} Hz against the demanded {demanded:g} Hz ({100 * dev:+.0f} %). "
                    "The tuning model leaves out delays, sampling and the D filter.",
                )
            )
    elif isinstance(demanded, (int, float)) and bw is None and ti.get("frequencies_hz"):
        top = max(ti["frequencies_hz"])
        severe = top > 1.2 * demanded
        w.append(
            Warning_(
                "action" if severe else "caution",
                "the loop that runs does not have the demanded bandwidth"
                if severe
                else "bandwidth beyond the identified range",
                f"The simulated loop is not 3 dB down by {top:.4g} Hz, the highest identified "
                f"frequency, against the demanded {demanded:g} Hz. The tuning model leaves out "
                "delays, sampling and the D filter.",
            )
        )
    peak = ti.get("peak_db")
    if isinstance(peak, (int, float)) and peak > 3.0:
        w.append(
            Warning_(
                "caution",
                "resonant peak",
                f"|τ_k/τ_d| peaks at {peak:+.2f} dB on the bench (the delay-free design "
                "has no such peak at ζ_d ≥ 0.7).",
            )
        )
    zi = summary.get("impedance_identification", {})
    ph = zi.get("max_phase_deg")
    if isinstance(ph, (int, float)) and ph > 90.0:
        w.append(
            Warning_(
                "action",
                "the identified impedance is not passive",
                f"The apparent impedance identified on the virtual bench has a phase of up to "
                f"{ph:.1f}° (> 90°): the port generates energy there, and light, stiff contacts "
                "can oscillate.",
            )
        )
    rounding = summary.get("bench", {}).get("delay_rounding_s") or []
    if any(isinstance(x, (int, float)) and abs(x) > 1e-12 for x in rounding):
        w.append(
            Warning_(
                "caution",
                "the bench rounded the delays to whole samples",
                "The virtual bench delays by whole samples "
                f"{summary['bench'].get('delays_samples')} (rounding "
                f"{format_value(list(rounding))} s); the sampled model uses the exact "
                "delays, so bench and model differ at high frequency.",
            )
        )
    for note in summary.get("notes", []) or []:
        w.append(Warning_("caution", "note", str(note)))
    order = {"action": 0, "caution": 1}
    return sorted(w, key=lambda x: order[x.severity])


# -- reproduce ----------------------------------------------------------------

_ACTUATOR_FLAGS = (("jm", "--jm"), ("bm", "--bm"), ("k", "--k"), ("ti", "--ti"), ("to", "--to"))


def _num(x: Any) -> str:
    return repr(float(x))


def reproduce_command(summary: Mapping[str, Any], output: str = "sea-design-out") -> str:
    """The ``sea-design design`` command that recomputes this design (every flag explicit)."""
    act = summary.get("actuator", {})
    dem = summary.get("demands", {})
    step = summary.get("step", {})
    gains = summary.get("gains", {})
    parts = ["sea-design", "design"]
    for key, flag in _ACTUATOR_FLAGS:
        if act.get(key) is not None:
            parts += [flag, _num(act[key])]
    if act.get("tau_max") is not None:
        parts += ["--tau-max", _num(act["tau_max"])]
    for key, flag in (("wd_hz", "--wd"), ("zd", "--zd"), ("wq_hz", "--wq"), ("zq", "--zq")):
        if dem.get(key) is not None:
            parts += [flag, _num(dem[key])]
    parts += ["--rate", _num(dem.get("rate_hz", 1000.0))]
    if dem.get("alpha") is not None:
        parts += ["--alpha", _num(dem["alpha"])]
    if dem.get("d_filter_hz") is not None:
        parts += ["--d-filter-hz", _num(dem["d_filter_hz"])]
    if dem.get("method") is not None:
        parts += ["--method", str(dem["method"])]
    solver = dem.get("solver", gains.get("solver"))
    if solver is not None:
        parts += ["--solver", str(solver)]
    if step.get("amplitude_Nm") is not None:
        parts += ["--step-amplitude", _num(step["amplitude_Nm"])]
    if step.get("filter_hz") is not None:
        parts += ["--step-filter-hz", _num(step["filter_hz"])]
    periods = summary.get("bench", {}).get("periods")
    if periods is not None:
        parts += ["--periods", _num(periods)]
    a = summary.get("alpha", {})
    if dem.get("allow_nonpassive") or a.get("passive_delay_free") is False:
        parts.append("--allow-nonpassive")
    parts += ["-o", output]
    return " ".join(parts)


def versions() -> list[tuple[str, str]]:
    """(name, version) of sea-design, Python and the libraries the result depends on."""
    from importlib import metadata

    from .._version import __version__

    out = [("sea-design", __version__), ("Python", sys.version.split()[0])]
    for dist in (
        "numpy",
        "scipy",
        "sympy",
        "python-flint",
        "casadi",
        "cvxpy",
        "matplotlib",
        "jinja2",
    ):
        try:
            out.append((dist, metadata.version(dist)))
        except metadata.PackageNotFoundError:
            out.append((dist, "not installed"))
    out.append(("platform", platform.platform()))
    return out
