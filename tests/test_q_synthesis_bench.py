"""Time-domain confirmation of the synthesized DOB filter on the virtual test bench.

Designs (Symbitron of Table I, PD tuned for 30 Hz, zeta_d = 1):

* ``butter``: Butterworth Q of eq. (15), 10 Hz, at its certified alpha_max
  (delay-free), run through the SOS controller as one section;
* ``synth``: :func:`sea_design.synthesis.synthesize_q` with its defaults
  (band 0.1-10 Hz, robustness 0.5, Q(0) = 1, alpha = 1), 10 sections.

Both are certified passive for the *delay-free continuous* model only. The
bench runs the exported discrete controller (1 kHz unless said otherwise)
on the exact ZOH plant, with or without the actuator's 1 ms / 2 ms delays.

References, computed independently of the controller code:
|Z_c (1 - alpha Q)| from :mod:`sea_design.model.transfer` and the synthesis's
polynomial coefficients; eq. (7) with delays; the "sampled" model (eq. 7 plus
the ZOH's half-sample delay and the controller's D filter, as
:func:`sea_design.bench.identify.model_response` does for the Butterworth Q); and a
state-space root of the coupled delay-free system (checked against
:func:`sea_design.bench.coupling.predicted_coupling`).

Run as a script (``python tests/test_q_synthesis_bench.py``) to regenerate
the tables of ``docs/q_synthesis_bench.md``.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import replace

import numpy as np
import pytest
from scipy.signal import tf2ss

sys.path.insert(0, os.path.dirname(__file__))

from sea_design import (
    Actuator,
    DobFilter,
    PDGains,
    alpha_max,
    check_passivity,
    tune_pd,
)
from sea_design.bench import coupling as sc
from sea_design.bench.identify import identify_impedance
from sea_design.bench.simulation import Environment
from sea_design.discrete import (
    GeneralDiscreteController,
    butterworth_sos,
    discretize_general,
)
from sea_design.model.transfer import controlled_impedance, model_error
from sea_design.synthesis import synthesize_q

ACT = Actuator.symbitron()
FREE = ACT.without_delays()
RATE = 1000.0
Q10 = DobFilter(10.0)
#: identified |Z| vs the continuous delay-free model |Z_c (1 - Q)|: the D filter
#: (250 Hz at 1 kHz), the ZOH half-sample delay and Tustin lift the 10 Hz value by
#: ~3 %, the slow (0.05 Hz) sections leave ~0.5 % of transient in the fit.
Z_MODEL_REL = 0.05
#: ... vs the sampled model (T/2 + D filter): what remains is Tustin and transients.
Z_SAMPLED_REL = 0.015
BAND_F = np.array([0.2, 1.0, 3.0, 6.0, 10.0])


# -- designs ----------------------------------------------------------------------------------


def designs() -> dict:
    """PD gains, Butterworth alpha_max, the synthesized Q: everything the bench needs."""
    pd = tune_pd(ACT, 30.0, 1.0)
    g = PDGains(pd.kp, pd.kd)
    syn = synthesize_q(ACT, g, compare=False)
    am = alpha_max(FREE, g, Q10.cutoff_hz).alpha
    return {
        "pd": pd,
        "gains": g,
        "syn": syn,
        "alpha_max": am,
        "butter": (am, butterworth_sos(Q10)),
        "synth": (1.0, syn.q_sos()),
    }


def controller(dz: dict, which: str, rate: float = RATE) -> GeneralDiscreteController:
    alpha, sos = dz[which] if which != "pd" else (0.0, butterworth_sos(Q10))
    return GeneralDiscreteController(discretize_general(ACT, dz["pd"], alpha, sos, rate))


def q_of(dz: dict, which: str):
    """omega (rad/s) -> alpha Q(j omega), from the polynomials (not the controller's sections)."""
    if which == "synth":
        return dz["syn"].response
    if which == "pd":
        return lambda w: np.zeros(np.shape(w), complex)
    am = dz["alpha_max"]
    return lambda w: am * Q10.q0 / ((1j * w) ** 2 + Q10.q1 * 1j * w + Q10.q0)


def z_model(
    dz: dict, which: str, f_hz, *, delays: bool = False, sampled_rate: float | None = None
) -> np.ndarray:
    """Z = Z_c (1 - alpha Q)/(1 + alpha Q dH), N m s/rad (eq. 7; eq. 5 x (1 - Q) delay-free).

    ``sampled_rate``: add the ZOH's half sample to T_i and the controller's
    default D filter (the plant loop's PD; the DOB's model keeps the ideal PD).
    """
    w = 2 * math.pi * np.atleast_1d(np.asarray(f_hz, float))
    act, g = (ACT if delays else FREE), dz["gains"]
    if sampled_rate is not None:
        d = discretize_general(ACT, dz["pd"], 0.0, butterworth_sos(Q10), sampled_rate)
        act = replace(act, ti=act.ti + 0.5 / sampled_rate)
        g = PDGains(g.kp, g.kd, 1.0 / (2 * math.pi * d.d_filter_hz))
    qv = q_of(dz, which)(w)
    dl = act.has_delays
    zc = controlled_impedance(act, g, w, delays=dl)
    return zc * (1.0 - qv) / (1.0 + qv * model_error(act, g, w, delays=dl))


def identify(dz: dict, which: str, f_hz, *, delays: bool, periods: float = 10.0, amplitudes=None):
    alpha = dz[which][0] if which != "pd" else 0.0
    return identify_impedance(
        ACT,
        dz["pd"],
        alpha,
        Q10,
        frequencies_hz=f_hz,
        delays=delays,
        periods=periods,
        amplitudes=amplitudes,
        controller=controller(dz, which),
    )


# -- coupled stability: delay-free prediction for a general Q -----------------------------------


def _series(blocks):
    a, b, c, d = blocks[0]
    for a2, b2, c2, d2 in blocks[1:]:
        n1, n2 = a.shape[0], a2.shape[0]
        a = np.block([[a, np.zeros((n1, n2))], [b2 @ c, a2]])
        b = np.vstack([b, b2 @ d])
        c = np.hstack([d2 @ c, c2])
        d = d2 @ d
    return a, b, c, d


def impedance_ss(dz: dict, which: str):
    """State space of Z = Z_c (1 - alpha Q), delay-free, ideal PD (input: -omega_l)."""
    jm, bm, k = ACT.jm, ACT.bm, ACT.k
    g = dz["gains"]
    alpha, sos = dz[which] if which != "pd" else (0.0, butterworth_sos(Q10))
    trim = lambda p: np.trim_zeros(np.asarray(p, float), "f")
    qs = _series([tf2ss(trim(r[:3]), trim(r[3:])) for r in np.asarray(sos)])
    one_minus_q = (qs[0], qs[1], -alpha * qs[2], np.eye(1) - alpha * qs[3])
    zc = tf2ss([k * jm, k * bm], [jm, bm + k * g.kd, k * (1 + g.kp)])
    return _series([one_minus_q, zc])


def predicted_growth(zss, env: Environment) -> tuple[float, float]:
    """Rightmost root of SEA (Z) + environment: (sigma 1/s, frequency Hz)."""
    a, b, c, d = zss
    n = a.shape[0]
    m, be, ke = env.mass, env.damping, env.stiffness
    acl = np.zeros((n + 2, n + 2))
    acl[:n, :n] = a
    acl[:n, n + 1] = -b[:, 0]
    acl[n, n + 1] = 1.0
    acl[n + 1, :n] = c[0] / m
    acl[n + 1, n] = -ke / m
    acl[n + 1, n + 1] = (-d[0, 0] - be) / m
    ev = np.linalg.eigvals(acl)
    r = ev[np.argmax(ev.real)]
    return float(r.real), float(abs(r.imag) / (2 * math.pi))


def worst_lossless(zss, velocity0: float = 0.1) -> tuple[Environment, float]:
    """The lossless mass-spring of the test bench's grid with the largest predicted sigma."""
    best = (-math.inf, 1.0, 1.0)
    for m in np.geomspace(1e-3, 10.0, 17):
        for ke in np.geomspace(1.0, 1e5, 41):
            s, _ = predicted_growth(zss, Environment(m, 0.0, ke))
            best = max(best, (s, m, ke))
    s, m, ke = best
    return Environment(m, 0.0, ke, velocity0, name=f"worst spring m={m:.3g}, k={ke:.3g}"), s


def tuned_environment(
    dz: dict, which: str, mass: float, rate: float = RATE, delays: bool = False
) -> tuple[Environment, float, complex]:
    """Lossless mass-spring resonating with the SEA where the sampled model's Re Z is lowest.

    k_e = w (m w + Im Z(jw)) makes Im(Z + Z_e) = 0 at that w: the coupled
    mode then sits there, damped by Re Z alone (negative: it grows).
    Returns the environment, the frequency (Hz) and Z there.
    """
    f = np.linspace(0.5, 30.0, 2951)
    z = z_model(dz, which, f, delays=delays, sampled_rate=rate)
    i = int(np.argmin(z.real))
    w = 2 * math.pi * f[i]
    ke = w * (mass * w + z[i].imag)
    return (
        Environment(mass, 0.0, ke, 0.1, name=f"tuned m={mass:g}, k={ke:.4g} ({f[i]:.3g} Hz)"),
        float(f[i]),
        complex(z[i]),
    )


def run_trials(dz, which, envs, *, delays, rate, duration=4.0):
    ctl = controller(dz, which, rate)
    alpha = dz[which][0] if which != "pd" else 0.0
    return [
        sc.coupled_trial(
            ACT,
            dz["pd"],
            alpha,
            Q10,
            e,
            rate_hz=rate,
            duration=duration,
            delays=delays,
            predict=False,
            controller=ctl,
        )
        for e in envs
    ]


# -- tests -------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def dz():
    return designs()


@pytest.fixture(scope="module")
def ident(dz):
    return {
        (w, dl): identify(dz, w, BAND_F, delays=dl)
        for w in ("synth", "butter")
        for dl in (False, True)
    }


@pytest.mark.slow
def test_identified_impedance_of_the_synthesized_q_matches_the_model(dz, ident):
    r = ident[("synth", False)]
    assert r.meta["max_saturation_fraction"] == 0.0
    model = np.abs(z_model(dz, "synth", BAND_F))
    sampled = np.abs(z_model(dz, "synth", BAND_F, sampled_rate=RATE))
    ratio = np.abs(r.response) / model
    np.testing.assert_allclose(ratio, 1.0, atol=Z_MODEL_REL)
    np.testing.assert_allclose(np.abs(r.response) / sampled, 1.0, atol=Z_SAMPLED_REL)
    assert np.all(r.spread < 0.02)
    assert np.max(np.abs(r.response)) < 1.4  # the certified |Z| level ~1.3 N m s/rad
    # the same Q on a bench whose DOB knew nothing of it would differ grossly:
    assert np.max(np.abs(model - np.abs(z_model(dz, "pd", BAND_F)))) > 5.0


@pytest.mark.slow
def test_synthesized_q_has_the_lower_worst_case_impedance(dz, ident):
    zs, zb = (np.abs(ident[(w, False)].response) for w in ("synth", "butter"))
    ms, mb = (np.abs(z_model(dz, w, BAND_F)) for w in ("synth", "butter"))
    np.testing.assert_allclose(zb / mb, 1.0, atol=Z_MODEL_REL)
    assert zb.max() / zs.max() > 5.0  # model: 10.71 / 1.29 = 8.3
    # frequency by frequency the identified ordering is the model's: the Butterworth
    # design is lower at 0.2 and 1 Hz, the synthesized one from 3 Hz on
    np.testing.assert_array_equal(zs < zb, ms < mb)
    assert list(zs < zb) == [False, False, True, True, True]


@pytest.mark.slow
def test_delays_barely_change_the_band_impedance(dz, ident):
    for w in ("synth", "butter"):
        r = ident[(w, True)]
        ratio = np.abs(r.response) / np.abs(z_model(dz, w, BAND_F))
        np.testing.assert_allclose(ratio, 1.0, atol=Z_MODEL_REL)
        delayed = np.abs(z_model(dz, w, BAND_F, delays=True, sampled_rate=RATE))
        np.testing.assert_allclose(np.abs(r.response) / delayed, 1.0, atol=Z_SAMPLED_REL)


def test_sampling_and_delays_break_passivity_at_the_band_edge(dz):
    """Re Z at 11 Hz: >= 0 in the certified model, < 0 on both benches (as the sampled model)."""
    f = np.array([11.0])
    assert z_model(dz, "synth", f).real[0] > 0.0
    for delays in (False, True):
        r = identify(dz, "synth", f, delays=delays, amplitudes=[0.5])
        pred = z_model(dz, "synth", f, delays=delays, sampled_rate=RATE)
        assert r.response.real[0] < 0.0 and pred.real[0] < 0.0
        assert r.response.real[0] == pytest.approx(pred.real[0], abs=0.05)


def test_coupled_prediction_matches_the_bench_helper(dz):
    """The general-Q state-space root equals predicted_coupling for the Butterworth Q."""
    g = dz["gains"]
    for alpha in (0.6, 0.9):
        zss = impedance_ss({**dz, "butter": (alpha, butterworth_sos(Q10))}, "butter")
        for env in (Environment(0.01, 0.0, 1e3), Environment(1.0, 0.0, 300.0)):
            s, f = predicted_growth(zss, env)
            s_ref, f_ref = sc.predicted_coupling(ACT, g, alpha, Q10, env)
            assert s == pytest.approx(s_ref, abs=1e-6 * (1 + abs(s_ref)))
            assert f == pytest.approx(f_ref, rel=1e-6, abs=1e-9)


FAMILY_SUBSET = (
    "spring 30 N*m/rad",
    "spring 1000 N*m/rad",
    "spring 100000 N*m/rad",
    "mass 0.01 kg*m^2",
    "mass-spring 1 kg*m^2, 300 N*m/rad",
)


@pytest.mark.slow
def test_coupled_runs_agree_with_the_delay_free_certificates(dz):
    """Both certified passive: stable with every environment on the delay-free bench (5 kHz).

    A non-passive alpha (0.9) on the same SOS controller grows on its worst spring,
    at the predicted rate: the bench can tell.
    """
    fam = [e for e in sc.environment_family() if e.name in FAMILY_SUBSET]
    assert dz["syn"].certificate.passive and dz["syn"].certified
    for which in ("butter", "synth"):
        worst, s_pred = worst_lossless(impedance_ss(dz, which))
        assert s_pred <= 1e-6
        trials = run_trials(dz, which, fam + [worst], delays=False, rate=5000.0, duration=3.0)
        assert all(tr.stable for tr in trials), [
            (tr.environment.label, tr.growth_rate) for tr in trials if not tr.stable
        ]
    bad = {**dz, "butter": (0.9, butterworth_sos(Q10))}
    worst, s_pred = worst_lossless(impedance_ss(bad, "butter"))
    assert s_pred > 1.0
    tr = run_trials(bad, "butter", [worst], delays=False, rate=5000.0, duration=3.0)[0]
    assert not tr.stable and tr.growth_rate == pytest.approx(s_pred, rel=0.1)


def test_sampled_bench_is_not_passive_near_10_hz_for_the_synthesized_q(dz):
    """Outside the certificate: at 1 kHz a lossless mass-spring tuned to 10.8 Hz grows."""
    env, f, z = tuned_environment(dz, "synth", 0.1)
    assert 9.5 < f < 12.0 and z.real < -0.05
    tr = run_trials(dz, "synth", [env], delays=False, rate=RATE, duration=8.0)[0]
    assert not tr.stable and tr.growth_rate > 5 * sc.GROWTH_TOL
    assert tr.oscillation_hz == pytest.approx(f, rel=0.05)


def test_with_the_delays_no_design_is_passive_and_light_contacts_oscillate(dz):
    """Delayed model: PD alone is already not passive (certificate); all three oscillate."""
    for alpha in (0.0, dz["alpha_max"]):
        assert not check_passivity(ACT, dz["pd"], alpha, 10.0, sample_rate_hz=RATE).passive
    w = 2 * math.pi * np.geomspace(1.0, 500.0, 4000)
    assert min(z_model(dz, "synth", w / (2 * math.pi), delays=True).real) < -1.0
    light = [e for e in sc.environment_family() if e.name == "mass 0.01 kg*m^2"]
    growth = {}
    for which in ("pd", "butter", "synth"):
        tr = run_trials(dz, which, light, delays=True, rate=RATE, duration=2.0)[0]
        assert not tr.stable
        growth[which] = tr.growth_rate
    assert growth["synth"] > growth["butter"] > 5.0


# -- the report (docs/q_synthesis_bench.md) --------------------------------------------------


def _fmt(x: float, n: int = 4) -> str:
    return f"{x:.{n}g}"


def report() -> str:  # pragma: no cover - run by hand
    from sea_design.bench.identify import impedance_frequencies

    dz = designs()
    f = impedance_frequencies(12)
    out = ["## Impedance identification (prescribed output motion, tau_d = 0)", ""]
    for delays in (False, True):
        out += [
            f"### {'With' if delays else 'Without'} the delays (T_i = 1 ms, T_o = 2 ms)"
            if delays
            else "### Without the delays",
            "",
            "| f (Hz) | Butterworth id. | model | ratio | synthesized id. | model "
            "\\|Z_c(1-Q)\\| | ratio | sampled model | eq. 7 delayed | Re Z id. |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        rb, rs = (identify(dz, w, f, delays=delays) for w in ("butter", "synth"))
        mb, ms = (np.abs(z_model(dz, w, f)) for w in ("butter", "synth"))
        ss = np.abs(z_model(dz, "synth", f, delays=delays, sampled_rate=RATE))
        sd = np.abs(z_model(dz, "synth", f, delays=True))
        for i, fi in enumerate(f):
            zb, zs = abs(rb.response[i]), abs(rs.response[i])
            out.append(
                f"| {fi:.3g} | {_fmt(zb)} | {_fmt(mb[i])} | {zb / mb[i]:.4f} | "
                f"{_fmt(zs)} | {_fmt(ms[i])} | {zs / ms[i]:.4f} | {_fmt(ss[i])} | "
                f"{_fmt(sd[i])} | {rs.response[i].real:.3g} |"
            )
        out += [
            "",
            f"Worst identified |Z| over these frequencies: Butterworth "
            f"{np.abs(rb.response).max():.4g}, synthesized {np.abs(rs.response).max():.4g} "
            f"N·m·s/rad (ratio {np.abs(rb.response).max() / np.abs(rs.response).max():.2f}x); "
            f"max saturated fraction {rb.meta['max_saturation_fraction']:.3g} / "
            f"{rs.meta['max_saturation_fraction']:.3g}; max per-period spread "
            f"{rb.spread.max():.2g} / {rs.spread.max():.2g}.",
            "",
        ]
    fe = np.array([2.0, 2.87, 4.0, 8.0, 10.0, 11.0, 12.0, 14.0])
    out += [
        "### Re Z near the passivity boundary (amplitude 0.5 rad/s)",
        "",
        "| f (Hz) | design | bench | Re Z identified | Re Z sampled model | "
        "Re Z certified model (delay-free, continuous) |",
        "|---|---|---|---|---|---|",
    ]
    for which in ("butter", "synth"):
        for delays in (False, True):
            r = identify(dz, which, fe, delays=delays, amplitudes=np.full(fe.size, 0.5))
            zm = z_model(dz, which, fe, delays=delays, sampled_rate=RATE)
            z0 = z_model(dz, which, fe)
            for i, fi in enumerate(fe):
                out.append(
                    f"| {fi:g} | {which} | {'delays' if delays else 'no delays'} | "
                    f"{r.response.real[i]:.3g} | {zm.real[i]:.3g} | {z0.real[i]:.3g} |"
                )
    out += ["", "## Coupled stability (tau_d = 0, impact 0.1 rad/s, 4 s)", ""]
    fam = list(sc.environment_family())
    for delays, rate in ((False, 5000.0), (False, 1000.0), (True, 1000.0)):
        whichs = ("pd", "butter", "synth")
        cols = {}
        extra = {}
        for which in whichs:
            envs = list(fam)
            if not delays:
                worst, s_pred = worst_lossless(impedance_ss(dz, which))
                envs.append(worst)
                extra[which] = (worst.label, s_pred)
            if not delays and rate == RATE and which != "pd":
                envs.append(tuned_environment(dz, which, 0.1, rate)[0])
            cols[which] = run_trials(dz, which, envs, delays=delays, rate=rate)
        out += [
            f"### {'With' if delays else 'Without'} the delays, {rate:g} Hz",
            "",
            "| environment | PD only | Butterworth alpha_max | synthesized Q |",
            "|---|---|---|---|",
        ]
        n = max(len(v) for v in cols.values())
        for i in range(n):
            cells = []
            label = ""
            for which in whichs:
                if i < len(cols[which]):
                    tr = cols[which][i]
                    label = label or (tr.environment.label if i < len(fam) else "")
                    txt = f"{tr.verdict} (σ = {tr.growth_rate:.3g}/s"
                    txt += (
                        f", {tr.oscillation_hz:.3g} Hz)"
                        if math.isfinite(tr.oscillation_hz)
                        else ")"
                    )
                    if i >= len(fam):
                        txt = f"{tr.environment.label}: " + txt
                    cells.append(txt)
                else:
                    cells.append("")
            out.append(
                f"| {label or ('model worst spring' if i == len(fam) else 'tuned')} | "
                + " | ".join(cells)
                + " |"
            )
        if extra:
            out += [
                "",
                "Predicted (delay-free continuous) σ of the worst lossless spring: "
                + ", ".join(f"{w}: {s:.3g}/s" for w, (_, s) in extra.items())
                + ".",
            ]
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    print(report())
