"""What the design report says, read off the typed design result.

Pure functions of a :class:`~sea_design.design_result.DesignResult`; each
certificate of the result has its own view function, so nothing is found by
looking keys up:

* :func:`certificate_views` — every certificate in words, the loop that runs
  first (:func:`deployed_view`), then the delay-free and delayed α_max (context);
* :func:`headline` — the numbers every surface repeats (the terminal, the
  report's first cards, the robot's index), formatted once;
  :func:`robust_headline` — the same for the certificate over a box, next to
  the nominal one;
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
from ..design_findings import plant_text
from ..design_result import (
    ROBUST_BANDWIDTH_BAND,
    DelayedAlphaMax,
    DesignResult,
    Finding,
    RobustDemand,
)
from ..passivity.deployed import ContactVerdict, DeployedCertificate
from ..passivity.deployed_robust import RobustDeployedCertificate
from ..passivity.results import AlphaMaxResult, PassivityResult
from ..passivity.robust_box import UncertaintyBox

__all__ = [
    "CertificateRecord",
    "Headline",
    "RobustHeadline",
    "Warning_",
    "certificate_views",
    "deployed_view",
    "alpha_max_view",
    "headline",
    "headline_of_certificate",
    "robust_headline",
    "robust_view",
    "box_text",
    "plant_text",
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
        Numbers, one per row of the margins table.
    short_margins : list of (short label, value text)
    notes : list of (label, prose)
        Sentences about the verdict (e.g. the contact's statement), shown with the
        model and method rather than in the table of numbers.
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
    notes: list[tuple[str, str]] = field(default_factory=list)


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


def _contact_notes(contact: ContactVerdict | None) -> list[tuple[str, str]]:
    """The contact verdict's statement as a note of its certificate (prose, not a margin)."""
    return [("contact", contact.statement)] if contact is not None and contact.statement else []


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
        notes=_contact_notes(c.contact),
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
    rv = robust_view(r)
    if rv is not None:
        out.append(rv)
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


# -- the certificate over a box ------------------------------------------------


def box_text(box: UncertaintyBox) -> str:
    """``j_m [lo, hi] kg·m², b_m [...], k [...], T_d [lo, hi] ms``."""
    return (
        f"j_m [{box.jm[0]:.6g}, {box.jm[1]:.6g}] kg·m², "
        f"b_m [{box.bm[0]:.6g}, {box.bm[1]:.6g}] N·m·s/rad, "
        f"k [{box.k[0]:.6g}, {box.k[1]:.6g}] N·m/rad, "
        f"T_d [{box.delay[0] * 1e3:.6g}, {box.delay[1] * 1e3:.6g}] ms"
    )


@dataclass(frozen=True)
class RobustHeadline:
    """The robust certificate's numbers, formatted once (see :func:`robust_headline`).

    ``b_star`` is the proven upper end, ``b_star_bracket`` (lower, upper] with
    ``witness`` the plant that proves the lower end; ``delay_margin`` the proven
    robust margin at the contact's least damping; ``contact`` the verdict for
    the whole box.
    """

    ok: bool
    error: str
    box: str
    source: str
    bandwidth_band: str
    tuned: str
    b_star: str
    b_star_bracket: str
    witness: str
    delay_margin: str
    contact_damping_text: str
    contact_family: str
    contact: str
    contact_stable: bool | None
    needs_more_than_contact: bool
    method: str


def robust_headline(r: DesignResult) -> RobustHeadline | None:
    """The robust certificate's part of the summary (None: no box was asked for)."""
    rd: RobustDemand | None = r.demands.robust
    c: RobustDeployedCertificate | None = r.certificates.deployed_loop_robust
    if rd is None or c is None:
        return None
    rt = r.deployed.robust_tuning
    how = (
        "proven for every plant and delay of the box"
        if rt is not None and rt.proof is not None and rt.proof.proven
        else "verified on sampled plants, not proven for every plant"
    )
    tuned = (
        f"robust implemented tuning, bandwidth within ±{100 * rd.bandwidth_band:.4g} % "
        f"and peak within its target on every plant ({how})"
        if r.deployed.method == "implemented"
        else f"{r.deployed.method} (nominal plant)"
    )
    common = dict(
        box=box_text(rd.box),
        source=rd.source,
        bandwidth_band=f"±{100 * rd.bandwidth_band:.4g} %",
        tuned=tuned,
        method=c.method,
    )
    if not c.ok or c.b_star is None:
        return RobustHeadline(
            ok=False, error=c.error, b_star="—", b_star_bracket="—", witness="—",
            delay_margin="—", contact_damping_text="—", contact_family="contact",
            contact="—", contact_stable=None, needs_more_than_contact=False, **common,
        )  # fmt: skip
    br = c.b_star
    proven = "" if br.certified else " (not proven)"
    b_star = "∞ (no robust upper bound)" if math.isinf(br.upper) else f"{br.upper:.4g} N·m·s/rad"
    up = "∞" if math.isinf(br.upper) else f"{br.upper:.6g}"
    bracket = f"({br.lower:.6g}, {up}] N·m·s/rad{proven}"
    dm = c.delay_margin
    if dm is None:
        margin = "not computed" if br.certified else "none (no robust b*)"
    elif dm.lower is None:
        margin = "none" + (
            " (not passive at the smallest delay)" if dm.upper_plant is None else " (not proven)"
        )
    else:
        margin = f"{dm.lower * 1e3:.3g} ms" + ("" if dm.certified else " (not proven)")
    cd = "—" if c.contact_damping is None else f"{c.contact_damping:g} N·m·s/rad"
    ct = c.contact
    if ct is None:
        family, contact, stable = "contact", "—", None
    else:
        family, contact, stable = ct.family, ct.verdict, ct.stable
        if ct.verdict == "unstable" and ct.spectral_radius is not None:
            contact += f" (spectral radius {ct.spectral_radius:.5g})"
    return RobustHeadline(
        ok=True, error="", b_star=b_star, b_star_bracket=bracket,
        witness=plant_text(br.witness), delay_margin=margin, contact_damping_text=cd,
        contact_family=family, contact=contact, contact_stable=stable,
        needs_more_than_contact=c.needs_more_than_contact, **common,
    )  # fmt: skip


def robust_view(r: DesignResult) -> CertificateRecord | None:
    """The certificate of the loop that runs over the design's box, in words."""
    h = robust_headline(r)
    c = r.certificates.deployed_loop_robust
    if h is None or c is None:
        return None
    key = "certificates.deployed_loop_robust"
    title = "The loop that runs, for every plant and delay of the box"
    model = f"{MODEL_TEXT_ROBUST}; box {h.box} ({h.source})"
    if not h.ok:
        return CertificateRecord(
            key, title, model, h.method, c.error, "—", "failed", False, None,
            [("box", h.box), ("box from", h.source)],
        )  # fmt: skip
    br = c.b_star
    assert br is not None
    margins = [
        ("box", h.box),
        ("box from", h.source),
        ("deployed gains", h.tuned),
        ("robust b*: least damping for every plant and delay", h.b_star_bracket),
        ("worst plant found (proves the lower end)", h.witness),
        ("plants certified one by one", str(br.candidates)),
        (f"robust delay margin with b ≥ {h.contact_damping_text}", h.delay_margin),
        (f"{h.contact_family}, whole box", h.contact),
    ]
    dm = c.delay_margin
    if dm is not None and dm.upper is not None and dm.upper_plant is not None:
        margins.append(
            (
                "a plant not passive at",
                f"{dm.upper * 1e3:.4g} ms ({plant_text(dm.upper_plant)})",
            )
        )
    ok: bool | None = None
    if (c.contact is not None and c.contact.verdict == "unstable") or c.needs_more_than_contact:
        ok = False
    elif br.certified and h.contact_stable:
        ok = True
    return CertificateRecord(
        key=key,
        title=title,
        model=model,
        method=h.method,
        statement=br.note,
        band=band_text([0.0, None if c.rate_hz is None else math.pi * c.rate_hz]),
        verdict=f"robust b* ∈ {h.b_star_bracket}",
        ok=ok,
        certified=br.certified,
        margins=margins,
        short_margins=[
            ("robust b*", h.b_star),
            ("robust delay margin", h.delay_margin),
            (h.contact_family, h.contact),
        ],
        notes=_contact_notes(c.contact),
    )


#: What the robust certificate is about, in words.
MODEL_TEXT_ROBUST = (
    "the exported coefficients (built on the nominal model) on the ZOH plant of every "
    "plant of the box with every total delay of its interval, continuous port"
)


# -- reproduce ----------------------------------------------------------------

_BOX = ("jm", "bm", "k")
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
    if d.robust is not None:
        b = d.robust.box
        parts += [
            "--uncertainty",
            ",".join(f"{n}={_num(getattr(b, n)[0])}:{_num(getattr(b, n)[1])}" for n in _BOX),
            "--delay-ms",
            f"{_num(b.delay[0] * 1e3)}:{_num(b.delay[1] * 1e3)}",
        ]
        if d.robust.bandwidth_band != ROBUST_BANDWIDTH_BAND:
            parts += ["--bandwidth-band", _num(d.robust.bandwidth_band)]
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
