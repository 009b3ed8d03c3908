"""What the design report says, read off the typed design result.

Pure functions of a :class:`~sea_design.design_result.DesignResult`; each
certificate of the result has its own view function, so nothing is found by
looking keys up:

* :func:`certificate_views` — every certificate in words, the loop that runs
  first (:func:`deployed_view`), then the delay-free and delayed α_max (context);
* :func:`headline` — the numbers every surface repeats (the terminal, the
  report's first cards, the robot's index), formatted once;
* :func:`reproduce_command`, :func:`versions` — how to get the same result.
"""

from __future__ import annotations

import math
import platform
import shlex
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from .._version import __version__
from ..design_result import DelayedAlphaMax, DesignResult, Finding
from ..passivity.deployed import DeployedCertificate
from ..passivity.results import AlphaMaxResult, PassivityResult

__all__ = [
    "CertificateRecord",
    "Headline",
    "Warning_",
    "certificate_views",
    "deployed_view",
    "alpha_max_view",
    "headline",
    "headline_of_certificate",
    "design_warnings",
    "reproduce_command",
    "versions",
    "format_value",
    "band_text",
]

#: A finding of the design (the name the report's templates use).
Warning_ = Finding


@dataclass(frozen=True)
class CertificateRecord:
    """One certificate, in words.

    Attributes
    ----------
    key : str
        Where it is in ``design.json`` (dotted path).
    title, model, method, statement, band : str
    verdict : str
    ok : bool or None
        True: a proven favourable verdict; False: proven unfavourable or
        failed; None: favourable only with a condition, or no verdict.
    certified : bool or None
    margins : list of (label, value text)
    short_margins : list of (short label, value text)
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
    short_margins: list[tuple[str, str]] = field(default_factory=list)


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


# -- certificates -------------------------------------------------------------


def _ns(x: float | None, unit: str = "", digits: int = 4) -> str:
    return "—" if x is None else f"{x:.{digits}g} {unit}".strip()


def deployed_view(c: DeployedCertificate) -> CertificateRecord:
    """The certificate of the loop that runs, in words."""
    title = "The loop that runs: the deployed controller"
    if not c.ok:
        return CertificateRecord(
            "certificates.deployed_loop", title, c.model, c.method, c.error, "—",
            "failed", False, None, [],
        )  # fmt: skip
    h = headline_of_certificate(c)
    margins = [
        ("verdict with no environment damping", h.verdict),
        ("b*: least environment damping for a passive coupling", h.b_star_bracket),
        ("b* of a single sinusoid (first harmonic)", _ns(c.b_star_first_harmonic, "N·m·s/rad")),
        ("lowest first-harmonic Re Z", format_value(c.min_re, "N·m·s/rad")),
        ("where", format_value(c.omega_worst, "rad/s")),
        (f"delay margin with b ≥ {h.contact_damping_text}", h.delay_margin),
        ("loop delay T_i + T_o", format_value(c.total_delay_s, "s")),
        (f"{h.contact_family}", h.contact),
    ]  # fmt: skip
    if c.contact is not None and c.contact.statement:
        margins.append(("contact statement", c.contact.statement))
    ok: bool | None = True if c.passive else None
    if (c.contact is not None and c.contact.verdict == "unstable") or c.needs_more_than_contact:
        ok = False
    short = [("b*", h.b_star), ("delay margin", h.delay_margin), (h.contact_family, h.contact)]
    return CertificateRecord(
        key="certificates.deployed_loop",
        title=title,
        model=c.model,
        method=c.method,
        statement=c.statement,
        band=band_text([0.0, None if c.rate_hz is None else math.pi * c.rate_hz]),
        verdict=h.verdict_line,
        ok=ok,
        certified=c.certified,
        margins=margins,
        short_margins=short,
    )


def alpha_max_view(key: str, title: str, r: AlphaMaxResult) -> CertificateRecord:
    """An α_max certificate in words."""
    cert = r.certificate
    ok: bool | None
    if cert.details.get("no_alpha_passive"):
        verdict, ok = "not passive for any α (even α = 0)", False
    elif r.alpha is None:
        verdict, ok = f"no passive α ({r.status})", False
    elif r.alpha <= 0.0:
        verdict, ok = "α_max = 0: passive at α = 0 only", False
    else:
        verdict, ok = f"α_max = {r.alpha:.6g}", bool(r.certified) or None
    margins = [
        ("α_max (certified, never above the true value)", _alpha(r.alpha)),
        ("proven upper bound of the true α_max", _alpha(r.alpha_upper)),
        ("frequency where α_max is attained", format_value(r.omega_critical, "rad/s")),
        ("gains analysed: K_P, K_D", f"{r.kp:.6g}, {r.kd:.6g} s"),
    ]
    return CertificateRecord(
        key=key,
        title=title,
        model=cert.model,
        method=cert.method,
        statement=cert.statement,
        band=band_text(list(cert.band)),
        verdict=verdict,
        ok=ok,
        certified=r.certified,
        margins=margins,
        short_margins=[("α_max", _alpha(r.alpha))],
    )


def _chosen_alpha_view(v: PassivityResult) -> CertificateRecord:
    """The delay-free verdict on the deployed α, when it is not passive."""
    cert = v.certificate
    return CertificateRecord(
        key="certificates.chosen_alpha",
        title="Context: passivity of the chosen α on the delay-free model",
        model=cert.model,
        method=cert.method,
        statement=cert.statement,
        band=band_text(list(cert.band)),
        verdict="passive" if v.passive else "not passive",
        ok=True if v.passive else False,
        certified=v.certified,
        margins=[
            ("α analysed", _alpha(v.alpha)),
            ("lowest Re Z found", format_value(v.min_re, "N·m·s/rad")),
            ("frequency of the lowest Re Z", format_value(v.omega_worst, "rad/s")),
            ("environment damping still needed", format_value(v.deficit, "N·m·s/rad")),
        ],
        short_margins=[("damping needed", format_value(v.deficit, "N·m·s/rad"))],
    )


def _alpha(a: float | None) -> str:
    return "—" if a is None else f"{a:.13g}"


def _delayed_view(d: DelayedAlphaMax) -> CertificateRecord | None:
    title = "Context: α_max with the delays and the D filter (eq. 7, continuous)"
    if d.result is not None:
        return alpha_max_view("certificates.delayed", title, d.result)
    if d.status.startswith("failed"):
        return CertificateRecord(
            "certificates.delayed", title, "eq. (7) with delays", "—", d.status, "—",
            f"failed ({d.status})", False, None, [],
        )  # fmt: skip
    return None


def certificate_views(r: DesignResult) -> list[CertificateRecord]:
    """Every certificate of the design: the loop that runs first, then the context."""
    out = [deployed_view(r.certificates.deployed_loop)]
    out.append(
        alpha_max_view(
            "certificates.delay_free",
            "Context: α_max of the deployed gains on the delay-free model (eq. 28)",
            r.certificates.delay_free,
        )
    )
    ca = r.certificates.chosen_alpha
    if not ca.passive:
        out.append(_chosen_alpha_view(ca))
    pa = r.certificates.paper_delay_free
    if pa is not None and r.deployed.method != "corrected":
        out.append(
            alpha_max_view(
                "certificates.paper_delay_free",
                "Context: α_max of the paper's corrected gains on the delay-free model",
                pa,
            )
        )
    dv = _delayed_view(r.certificates.delayed)
    if dv is not None:
        out.append(dv)
    return out


def design_warnings(r: DesignResult) -> list[Finding]:
    """The findings of the design (its ``warnings``), actions first."""
    return list(r.warnings)


# -- the headline -------------------------------------------------------------


@dataclass(frozen=True)
class Headline:
    """The numbers every surface repeats, formatted once (see :func:`headline`)."""

    verdict: str
    verdict_line: str
    witness: str
    b_star: str
    b_star_bracket: str
    delay_margin: str
    contact_damping_text: str
    contact_family: str
    contact: str
    contact_stable: bool | None
    kp: str = ""
    kd: str = ""
    alpha: str = ""
    method: str = ""
    bandwidth: str = ""
    peak: str = ""


def headline_of_certificate(c: DeployedCertificate) -> Headline:
    """The deployed certificate's part of the headline."""
    if not c.ok:
        return Headline("failed", f"failed: {c.error}", "", "—", "—", "—", "—", "contact",
                        "—", None)  # fmt: skip
    w = c.witness
    witness = "" if w is None else f"{w.kind} witness at {w.omega:.4g} rad/s"
    if c.passive:
        verdict = "passive"
    else:
        verdict = "not passive"
    proven = "" if c.certified else " (not proven)"
    b_star = _ns(c.b_star, "N·m·s/rad")
    bracket = (
        "—"
        if c.b_star is None
        else f"({c.b_star_lower:.6g}, {c.b_star:.6g}] N·m·s/rad"
        + ("" if c.b_star_certified else " (not proven)")
    )
    if c.passive:
        line = f"passive{proven}"
    else:
        line = f"not passive{proven} on its own; needs b* = {b_star} of environment damping"
    dm = c.delay_margin
    if dm is None:
        margin = "none"
    elif dm.lower is None:
        margin = "none (not passive at the smallest delay)"
    else:
        margin = f"{dm.lower * 1e3:.3g} ms" + ("" if dm.certified else " (not proven)")
    ct = c.contact
    cd = "—" if c.contact_damping is None else f"{c.contact_damping:g} N·m·s/rad"
    if ct is None:
        return Headline(verdict, line, witness, b_star, bracket, margin, cd, "contact", "—", None)
    contact = ct.verdict + ("" if ct.certified or ct.verdict != "stable" else " (not proven)")
    if ct.verdict == "unstable" and ct.spectral_radius is not None:
        contact += f" (spectral radius {ct.spectral_radius:.5g})"
    return Headline(
        verdict, line, witness, b_star, bracket, margin, cd, ct.family, contact, ct.stable
    )


def headline(r: DesignResult) -> Headline:
    """The headline numbers of a design, formatted once for every surface."""
    h = headline_of_certificate(r.certificates.deployed_loop)
    b = r.bench
    bw = (
        f"{b.bandwidth_hz:.4g} Hz" if b.bandwidth_hz is not None else f"> {b.top_frequency_hz:g} Hz"
    )
    return replace(
        h,
        kp=f"{r.deployed.kp:.6g}",
        kd=f"{r.deployed.kd:.6g}",
        alpha=f"{r.deployed.alpha:.6g}",
        method=r.deployed.method,
        bandwidth=bw,
        peak=f"{b.peak_db:+.2f} dB",
    )


# -- reproduce ----------------------------------------------------------------

_ACTUATOR_FLAGS = (("jm", "--jm"), ("bm", "--bm"), ("k", "--k"), ("ti", "--ti"), ("to", "--to"))


def _num(x: Any) -> str:
    return repr(float(x))


def reproduce_command(r: DesignResult, output: str = "sea-design-out") -> str:
    """The ``sea-design design`` command that recomputes this design (every flag explicit)."""
    act, d = r.actuator, r.demands
    parts = ["sea-design", "design"]
    for key, flag in _ACTUATOR_FLAGS:
        parts += [flag, _num(getattr(act, key))]
    parts += ["--tau-max", _num(act.tau_max)]
    parts += ["--wd", _num(d.wd_hz), "--zd", _num(d.zd), "--wq", _num(d.wq_hz), "--zq", _num(d.zq)]
    parts += ["--rate", _num(d.rate_hz)]
    if d.alpha is not None:
        parts += ["--alpha", _num(d.alpha)]
    if d.d_filter_hz is not None:
        parts += ["--d-filter-hz", _num(d.d_filter_hz)]
    if d.peak_db is not None:
        parts += ["--peak-db", _num(d.peak_db)]
    parts += ["--method", d.method, "--solver", d.solver]
    parts += [
        "--step-amplitude",
        _num(d.step_amplitude),
        "--step-filter-hz",
        _num(d.step_filter_hz),
    ]
    parts += ["--periods", _num(d.periods)]
    if d.allow_nonpassive:
        parts.append("--allow-nonpassive")
    if d.passivity_layer:
        parts.append("--passivity-layer")
    parts += ["-o", output]
    return shlex.join(parts)


def versions() -> list[tuple[str, str]]:
    """(name, version) of sea-design, Python and the libraries the result depends on."""
    from importlib import metadata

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
