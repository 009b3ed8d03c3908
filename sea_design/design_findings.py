"""The findings of a design that need action or attention, read off its typed result.

:func:`design_findings` looks at the loop that runs first (its certificate,
the contact, the bench), then at the models that are context (delay-free and
delayed α_max); the most severe come first. The pipeline stores them in
:attr:`sea_design.design_result.DesignResult.warnings`, and every surface
shows those.
"""

from __future__ import annotations

from .design_result import DesignResult, Finding
from .passivity.deployed_robust import PlantPoint

__all__ = ["design_findings", "plant_text"]


def _deployed(r: DesignResult) -> list[Finding]:
    c = r.certificates.deployed_loop
    if not c.ok:
        return [
            Finding(
                "action",
                "the deployed loop could not be certified",
                f"The certificate of the exported controller failed ({c.error}); nothing is "
                "proven about the loop that runs.",
            )
        ]
    out: list[Finding] = []
    ct = c.contact
    if ct is not None and ct.verdict == "unstable":
        fix = (
            "tune on the loop that runs (--method implemented), or try a lower α or "
            "bandwidth, and certify again"
            if r.deployed.method != "implemented"
            else "these gains are already tuned on the loop that runs; try a lower α or "
            "bandwidth and certify again, or add the runtime passivity layer "
            "(--passivity-layer)"
        )
        out.append(
            Finding(
                "action",
                f"the deployed loop is unstable against a {ct.family}",
                # the statement names the unstable member and its spectral radius
                f"{ct.statement}. The exported controller oscillates against such a "
                f"contact: {fix}.",
            )
        )
    elif ct is not None and ct.verdict == "undecided":
        out.append(
            Finding(
                "caution",
                f"stability against a {ct.family} is undecided",
                ct.statement,
            )
        )
    if c.needs_more_than_contact:
        out.append(
            Finding(
                "action",
                "the deployed loop needs more damping than the contact brings",
                f"b* = {c.b_star:.4g} N·m·s/rad of environment damping is needed for a passive "
                f"coupling, more than the least damping of the stated contact "
                f"({c.contact_damping:g} N·m·s/rad). sea-design frontier --env-damping "
                f"{c.contact_damping:g} (with this actuator and rate) lists the designs "
                "certified for that contact.",
            )
        )
    elif c.passive is False and c.b_star is not None:
        w = c.witness
        where = f" (witness: a {w.kind} at {w.omega:.4g} rad/s)" if w is not None else ""
        out.append(
            Finding(
                "caution",
                "the deployed loop is passive only with environment damping",
                f"The exported controller is proven not passive on its own{where}; it is "
                f"passive coupled to any environment with at least b* = {c.b_star:.4g} "
                "N·m·s/rad of damping"
                + (
                    f", which the stated contact ({c.contact_damping:g} N·m·s/rad) brings."
                    if c.contact_damping is not None
                    else "."
                ),
            )
        )
    dm = c.delay_margin
    if dm is not None and c.total_delay_s is not None:
        if dm.lower is not None and dm.lower < c.total_delay_s:
            out.append(
                Finding(
                    "action",
                    "the delay margin is below the loop delay",
                    f"With {dm.env_damping:g} N·m·s/rad of contact damping the loop stays "
                    f"passive up to {dm.lower * 1e3:.3g} ms of total delay, less than its "
                    f"{c.total_delay_s * 1e3:.3g} ms.",
                )
            )
        elif not dm.certified:
            out.append(Finding("caution", "the delay margin is not proven", dm.note))
    if c.certified is False:
        out.append(Finding("caution", "the deployed-loop verdict is not proven", c.statement))
    return out


def plant_text(p: PlantPoint) -> str:
    """``j_m=…, b_m=…, k=…, T_d=… ms``: one plant of a box (:meth:`PlantPoint.text`)."""
    return p.text()


def _robust(r: DesignResult) -> list[Finding]:
    """The certificate over the design's box (when one was asked for)."""
    c = r.certificates.deployed_loop_robust
    if c is None:
        return []
    if not c.ok or c.b_star is None:
        return [
            Finding(
                "action",
                "the deployed loop could not be certified over the box",
                f"The robust certificate of the exported controller failed ({c.error}); "
                "nothing is proven for the plants of the box.",
            )
        ]
    out: list[Finding] = []
    br = c.b_star
    ct = c.contact
    if ct is not None and ct.verdict == "unstable":
        out.append(
            Finding(
                "action",
                f"a plant of the box is unstable against a {ct.family}",
                # the statement names the unstable member and its spectral radius
                f"{ct.statement}. The exported controller oscillates against such a "
                f"contact on the plant {plant_text(br.witness)} of the box.",
            )
        )
    if not br.certified:
        out.append(
            Finding(
                "action",
                "no robust b* is proven for the box",
                f"{br.note}; the worst plant found, {plant_text(br.witness)}, needs more than "
                f"{br.lower:.4g} N·m·s/rad of environment damping.",
            )
        )
    elif c.needs_more_than_contact:
        verdict = "" if ct is None else f" The coupling over the box is {ct.verdict}."
        out.append(
            Finding(
                "action",
                "a plant of the box needs more damping than the contact brings",
                f"Robust b* ∈ ({br.lower:.6g}, {br.upper:.6g}] N·m·s/rad: the plant "
                f"{plant_text(br.witness)} is not passive with less than {br.lower:.4g} "
                f"N·m·s/rad of environment damping, more than the least damping of the "
                f"stated contact ({c.contact_damping:g} N·m·s/rad).{verdict}",
            )
        )
    elif ct is not None and ct.verdict == "undecided":
        out.append(
            Finding("caution", f"stability against a {ct.family} over the box is undecided",
                    ct.statement)
        )  # fmt: skip
    dm = c.delay_margin
    if dm is not None and c.box is not None:
        t_hi = c.box.delay[1]
        if dm.lower is not None and dm.lower < t_hi:
            out.append(
                Finding(
                    "action",
                    "the robust delay margin is below the box's largest delay",
                    f"With {dm.env_damping:g} N·m·s/rad of contact damping every plant of the "
                    f"box stays passive up to {dm.lower * 1e3:.3g} ms of total delay, less "
                    f"than the box's {t_hi * 1e3:.3g} ms.",
                )
            )
        elif not dm.certified:
            out.append(Finding("caution", "the robust delay margin is not proven", dm.note))
    return out


def _bench(r: DesignResult) -> list[Finding]:
    b, d = r.bench, r.demands
    out: list[Finding] = []
    st = b.step
    if st.saturation_fraction > 0:
        out.append(
            Finding(
                "caution",
                "the step saturates the motor",
                f"The {st.amplitude_Nm:g} N·m step holds the motor at its limit τ_max = "
                f"{r.actuator.tau_max:g} N·m for {100 * st.saturation_fraction:.1f} % of the "
                "simulated samples; the linear analysis (bandwidth, passivity) does not cover "
                "those samples. Smaller or slower steps stay linear.",
            )
        )
    if b.max_saturation_fraction > 0:
        out.append(
            Finding(
                "caution",
                "the identification saturated",
                f"The stepped sines hit τ_max in up to {100 * b.max_saturation_fraction:.1f} % "
                "of the samples; the identified points there are not linear responses.",
            )
        )
    gap = (
        "the paper's tuning model leaves out delays, sampling and the D filter "
        "(--method implemented tunes on the loop that runs)"
        if r.deployed.method != "implemented"
        else "see the tuning's record in design.json"
    )
    if b.bandwidth_hz is not None:
        dev = b.bandwidth_hz / d.wd_hz - 1.0
        if abs(dev) > 0.2:
            out.append(
                Finding(
                    "action",
                    "the loop that runs does not have the demanded bandwidth",
                    f"The bench (exported controller, delays, D filter) reaches "
                    f"{b.bandwidth_hz:.4g} Hz against the demanded {d.wd_hz:g} Hz "
                    f"({100 * dev:+.0f} %): {gap}.",
                )
            )
    else:
        severe = b.top_frequency_hz > 1.2 * d.wd_hz
        out.append(
            Finding(
                "action" if severe else "caution",
                "the loop that runs does not have the demanded bandwidth"
                if severe
                else "bandwidth beyond the identified range",
                f"The bench is not 3 dB down by {b.top_frequency_hz:.4g} Hz, the highest "
                f"identified frequency, against the demanded {d.wd_hz:g} Hz: {gap}.",
            )
        )
    if b.peak_db > 3.0:
        out.append(
            Finding(
                "caution",
                "resonant peak",
                f"|τ_k/τ_d| peaks at {b.peak_db:+.2f} dB on the bench (the delay-free design "
                "has no such peak at ζ_d ≥ 0.7).",
            )
        )
    if b.impedance_max_phase_deg > 90.0:
        out.append(
            Finding(
                "caution" if r.certificates.deployed_loop.passive is False else "action",
                "the identified impedance has a phase beyond 90°",
                f"The apparent impedance identified on the bench has a phase of up to "
                f"{b.impedance_max_phase_deg:.1f}°: the port generates energy there (as the "
                "deployed-loop certificate says when it is not passive); the environment's "
                "damping must make up for it.",
            )
        )
    if any(abs(x) > 1e-12 for x in b.delay_rounding_s):
        out.append(
            Finding(
                "caution",
                "the bench rounded the delays to whole samples",
                f"The virtual bench delays by whole samples {list(b.delays_samples)} "
                f"(rounding {list(b.delay_rounding_s)} s); the certificates use the exact "
                "delays, so bench and model differ at high frequency.",
            )
        )
    return out


def _context(r: DesignResult) -> list[Finding]:
    c = r.certificates
    out: list[Finding] = []
    if not c.alpha_passive_delay_free:
        am = c.delay_free.alpha
        out.append(
            Finding(
                "action",
                "the chosen DOB gain is not passive on the delay-free model",
                f"α = {r.deployed.alpha:.6g} is certified NOT passive on the delay-free model "
                f"(certified α_max = {'none' if am is None else f'{am:.6g}'}); the design was "
                "accepted with --allow-nonpassive.",
            )
        )
    if not c.delay_free.certified:
        out.append(
            Finding(
                "caution", "α_max (delay-free) is not certified", c.delay_free.certificate.statement
            )
        )
    dl = c.delayed
    if dl.status.startswith("failed"):
        out.append(Finding("caution", "α_max with delays (eq. 7) failed", dl.status))
    elif dl.none_passive:
        out.append(
            Finding(
                "caution",
                "the continuous model with delays (eq. 7) is not passive for any α",
                "Context: eq. (7) is the continuous model with the loop delays; the certificate "
                "of the loop that runs (above) is the one that speaks of the exported "
                "controller and the environment damping it needs.",
            )
        )
    return out


def design_findings(r: DesignResult) -> tuple[Finding, ...]:
    """The findings of ``r`` (its ``warnings`` are ignored), actions first."""
    found = _deployed(r) + _robust(r) + _bench(r) + _context(r)
    found += [Finding("caution", "note", n) for n in r.notes]
    order = {"action": 0, "caution": 1}
    return tuple(sorted(found, key=lambda f: order[f.severity]))
