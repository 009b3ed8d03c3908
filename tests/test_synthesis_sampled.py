"""The sampled-data design margin of the DOB filter synthesis (``sample_rate_hz``).

Problem: the default synthesized Q is certified passive for the delay-free
continuous model, but with a tiny margin near 10 Hz; the 1 kHz controller
(ZOH, Tustin, D filter) is then not passive there. ``synthesize_q(...,
sample_rate_hz=1000)`` adds Re Z_s >= mu |Z_s| for a first-harmonic model of the
sampled loop. Checked here, independently of :mod:`sea_design.synthesis.sampled`:

* frequency domain: the sampled loop's impedance rebuilt from the *discrete
  controller's own coefficients* (Tustin sections of Q and Q H_n^-1 and the PD,
  from :func:`sea_design.discrete.sections.discretize_general`) at z = e^{jwT}, with
  the exact ZOH factor, on a dense grid in complex128;
* the exact delay-free certificate and the Butterworth comparison, recomputed
  from the paper's equations (eqs. 5, 7, 15) as in ``tests/test_synthesis.py``;
* time domain, virtual bench at 1 kHz, delay-free actuator: identified Re Z
  (prescribed output motion, :func:`sea_design.bench.identify.identify_impedance`)
  and the lossless mass-spring tuned to the sampled-model minimum of Re Z.

Run as a script (``python tests/test_synthesis_sampled.py``) to print the
time-domain table of ``docs/q_synthesis.md`` (about 10 s).
"""

from __future__ import annotations

import json
import math
import os
import sys

import mpmath as mp
import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

import reference_models as ref
from tolerances import TOL

import sea_design as sd
from sea_design.bench import coupling as sc
from sea_design.bench.identify import (
    identify_impedance,
    impedance_amplitudes,
    impedance_frequencies,
)
from sea_design.bench.simulation import Environment
from sea_design.cli import main
from sea_design.cli.synthesize import KEEP_MARKER
from sea_design.discrete import GeneralDiscreteController, discretize_general
from sea_design.synthesis import PAPER_CONDITIONS, certify_q, synthesize_q

TWO_PI = 2.0 * math.pi
ACT = sd.Actuator.symbitron()
FREE = ACT.without_delays()
RATE = 1000.0
BAND = (0.1, 10.0)
MU = 0.02  # the default sampled_margin
#: The dense reference grid may find a slightly lower Re/|Z| than the library's 20 001
#: points; the synthesis imposes 1.05 mu, the library accepts 0.999 mu: 0.9 mu is safe.
MU_DENSE = 0.9 * MU
#: library model (continuous coefficients, tan warp) vs the reference from the controller's
#: discrete sections (root-factored SOS, Tustin-rounded): ~1e-7 of |Q| (docs/q_synthesis_bench.md)
SOS_REL = 1e-6
#: identified Re Z vs the first-harmonic sampled model near the band edge, N m s/rad:
#: aliasing (not modelled) and the fit's transients of the 0.05 Hz sections (measured
#: <= 0.007 for the default design at 10-12 Hz, amplitude 0.5 rad/s)
RE_ID_ABS = 0.015
#: the identified Re Z of the new design must keep this much of its margin, N m s/rad
RE_ID_MIN = 0.02


# -- independent models ------------------------------------------------------------------------
def zc_nominal(g, w):
    return ref.zc_nominal(ACT, g, w)


def delta_h(g, w):
    return ref.delta_h(ACT, g, w)


q_of, butterworth = ref.q_of, ref.butterworth


def _cascade(sections, zi):
    """Product of discrete sections (b0, b1, b2, 1, a1, a2) in z^-1 at z^-1 = zi."""
    h = np.ones_like(zi)
    for b0, b1, b2, _, a1, a2 in sections:
        h = h * (b0 + zi * (b1 + zi * b2)) / (1.0 + zi * (a1 + zi * a2))
    return h


def z_sampled(pd, res, w, rate=RATE, alpha=1.0):
    """Sampled loop's apparent impedance from the discrete controller's coefficients.

    ``res``: a synthesis result; its sections ``res.q_sos()`` are discretized by
    :func:`~sea_design.discrete.sections.discretize_general`, as on the bench.

    u = (1 + C) tau_r - C tau_k, tau_r = -a F tau_k / (1 - a Q) (DOB gain a, tau_d = 0),
    motor torque = ZOH(u); F, Q, C: the controller's Tustin filters at z = e^{jwT}.
    Z = k (j_m s + b_m) / (j_m s^2 + b_m s + k (1 + G C + G (1 + C) a F / (1 - a Q))).
    """
    w = np.asarray(w, float)
    t = 1.0 / rate
    zi = np.exp(-1j * w * t)
    d = discretize_general(ACT, pd, alpha, res.q_sos(), rate)
    q = _cascade(d.q_sections, zi)
    f = _cascade(d.qhinv_sections, zi)
    nb, na = np.asarray(d.pd_b), np.asarray(d.pd_a)
    powers = zi[:, None] ** np.arange(nb.size)[None, :]
    c = (powers @ nb) / (powers @ na)
    s = 1j * w
    g = (1.0 - np.exp(-s * t)) / (s * t)
    return (
        ACT.k
        * (ACT.jm * s + ACT.bm)
        / (
            ACT.jm * s * s
            + ACT.bm * s
            + ACT.k * (1.0 + g * c + g * (1.0 + c) * alpha * f / (1.0 - alpha * q))
        )
    )


# -- fixtures ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def pd():
    return sd.tune_pd(ACT, 30.0, 1.0)


@pytest.fixture(scope="module")
def gains(pd):
    return sd.PDGains(pd.kp, pd.kd)


@pytest.fixture(scope="module")
def old(gains):
    return synthesize_q(ACT, gains, BAND, 0.5)


@pytest.fixture(scope="module")
def new(gains):
    return synthesize_q(ACT, gains, BAND, 0.5, sample_rate_hz=RATE)


# -- frequency domain ---------------------------------------------------------------------------
def test_option_changes_the_design_and_fixes_the_sampled_dip(pd, old, new):
    """Reference (discrete coefficients): the default Q dips to Re Z_s < -0.1 near 10.8 Hz,
    the new one has Re Z_s >= 0 on a dense grid and >= 0.9 mu |Z_s| above the band's edge."""
    assert new.num != old.num and new.sampled is not None and old.sampled is None
    m = new.sampled.model
    w = np.geomspace(1e-3, TWO_PI * m.max_hz, 200_001)
    z_old = z_sampled(pd, old, w)
    z_new = z_sampled(pd, new, w)
    i = int(np.argmin(z_old.real))
    assert z_old.real[i] < -0.1 and 10.0 < w[i] / TWO_PI < 12.0
    assert np.all(z_new.real >= -TOL.double_rel * np.abs(z_new))
    above = w >= TWO_PI * BAND[0]
    ratio = z_new.real[above] / np.abs(z_new[above])
    assert ratio.min() >= MU_DENSE
    # the library's check agrees with the reference built from the discrete coefficients
    assert new.sampled.ok and new.sampled.margin_ok
    band = (w >= TWO_PI * BAND[0]) & (w <= TWO_PI * m.max_hz)
    assert new.sampled.min_re == pytest.approx(z_new.real[band].min(), rel=1e-3)
    lib = m.impedance_of(new.num, new.den, w[::50])
    assert np.all(np.abs(lib - z_new[::50]) <= SOS_REL * np.abs(z_new[::50]))


def test_pure_port_delay_is_not_the_sampled_model(old, pd, gains):
    """Re(e^{-jwT/2} Z) is *higher* than Re Z at the dip (Im Z > 0 there): a port delay
    cannot reveal, let alone remove, the sampled loop's deficit (half a sample in the loop)."""
    w = np.array([TWO_PI * 10.8])
    z = zc_nominal(gains, w) * (1.0 - q_of(old.num, old.den, w))
    port = np.exp(-1j * w / (2.0 * RATE)) * z
    assert z.imag[0] > 0 and port.real[0] > z.real[0] >= 0.0
    assert z_sampled(pd, old, w).real[0] < -0.1


def test_exact_certificate_still_holds(new, gains):
    """The proof is unchanged: exact certificate again, and 50 digits at the closest approach."""
    assert new.certified and new.certificate.passive and new.robust.ok and new.scale == 1.0
    again = certify_q(ACT, gains, new.num, new.den)
    assert again.passive and again.re_nonnegative and again.stable
    assert new.num[-1] == new.den[-1]  # Q(0) = 1
    w = np.geomspace(1e-2, 2e3, 20_001)
    z = zc_nominal(gains, w) * (1.0 - q_of(new.num, new.den, w))
    w0 = w[int(np.argmin(z.real / np.abs(z)))]
    mp.mp.dps = 50
    n = [mp.mpf(float(c)) for c in new.num]
    d = [mp.mpf(float(c)) for c in new.den]
    J, B, K, KP, KD = (mp.mpf(v) for v in (ACT.jm, ACT.bm, ACT.k, gains.kp, gains.kd))
    worst = mp.inf
    for wi in np.geomspace(w0 / 1.05, w0 * 1.05, 300):
        s = mp.mpc(0, float(wi))
        zc = K * (J * s + B) / (J * s * s + (B + K * KD) * s + K * (1 + KP))
        worst = min(worst, mp.re(zc * (1 - mp.polyval(n, s) / mp.polyval(d, s))))
    assert worst >= TOL.exact


def test_target_and_cost_independent(new, old, gains):
    """>= 3x lower worst |Z| than Butterworth at alpha_max, |Q dH| <= 0.5; the cost is small."""
    w = np.geomspace(TWO_PI * BAND[0], TWO_PI * BAND[1], 100_001)
    alpha = sd.alpha_max(FREE, gains, 10.0).alpha
    zc = zc_nominal(gains, w)
    worst_b = np.abs(zc * (1.0 - alpha * butterworth(w))).max()
    worst_new = np.abs(zc * (1.0 - q_of(new.num, new.den, w))).max()
    worst_old = np.abs(zc * (1.0 - q_of(old.num, old.den, w))).max()
    assert worst_b / worst_new >= 3.0
    assert new.improvement == pytest.approx(worst_b / worst_new, rel=1e-4)
    assert 1.0 < worst_new / worst_old < 1.05  # measured +2.5 %
    w1 = np.array([TWO_PI])
    z1 = abs(zc_nominal(gains, w1) * (1.0 - q_of(new.num, new.den, w1)))[0]
    assert new.comparison[2].abs_z_1hz == pytest.approx(z1, rel=TOL.double_rel)
    wg = np.geomspace(1e-3, 1e6, 200_001)
    qdh = np.abs(q_of(new.num, new.den, wg) * delta_h(gains, wg))
    assert qdh.max() <= 0.5 * (1.0 + TOL.double_rel)


@pytest.mark.parametrize("wd,zd", [c for c in PAPER_CONDITIONS if c != (30.0, 1.0)])
def test_paper_conditions(wd, zd):
    """Every condition of the table: certified, >= 3x, |Q dH| <= 0.5, sampled Re >= 0."""
    p = sd.tune_pd(ACT, wd, zd)
    g = sd.PDGains(p.kp, p.kd)
    r = synthesize_q(ACT, g, BAND, 0.5, sample_rate_hz=RATE)
    assert r.certified and r.sampled.ok and r.sampled.margin_ok
    assert r.improvement >= 3.0 and r.comparison[2].max_q_dh <= 0.5
    w = np.geomspace(TWO_PI * BAND[0], TWO_PI * r.sampled.model.max_hz, 20_001)
    z = z_sampled(p, r, w)
    assert (z.real / np.abs(z)).min() >= MU_DENSE


# -- time domain: the virtual bench at 1 kHz, delay-free actuator --------------------------------
def _controller(pd, res):
    return GeneralDiscreteController(discretize_general(ACT, pd, 1.0, res.q_sos(), RATE))


def _identify(pd, res, f, amplitudes=None):
    return identify_impedance(
        ACT,
        pd,
        1.0,
        sd.DobFilter(10.0),
        frequencies_hz=f,
        amplitudes=amplitudes,
        delays=False,
        rate_hz=RATE,
        controller=_controller(pd, res),
    )


def _tuned(pd, res, mass):
    """Lossless mass-spring resonating where the sampled Re Z is lowest (0.5-30 Hz):
    k_e = w (m w + Im Z) cancels Im(Z + Z_e), so Re Z alone damps (or drives) the mode."""
    f = np.linspace(0.5, 30.0, 2951)
    z = z_sampled(pd, res, TWO_PI * f)
    i = int(np.argmin(z.real))
    w = TWO_PI * f[i]
    ke = w * (mass * w + z[i].imag)
    return (
        Environment(mass, 0.0, ke, 0.1, name=f"tuned m={mass:g}, k={ke:.4g} ({f[i]:.3g} Hz)"),
        float(f[i]),
        complex(z[i]),
    )


def _trial(pd, res, env, duration=8.0):
    return sc.coupled_trial(
        ACT,
        pd,
        1.0,
        sd.DobFilter(10.0),
        env,
        rate_hz=RATE,
        duration=duration,
        delays=False,
        predict=False,
        controller=_controller(pd, res),
    )


EDGE_F = np.array([9.0, 10.0, 10.5, 11.0, 11.5, 12.0])


@pytest.mark.slow
def test_bench_identified_re_z_is_nonnegative(pd, new, old):
    """Identified Re Z of the new design >= 0 over the band (default excitation) and at the
    band edge; there it matches the sampled model, which also predicts the old dip."""
    band = _identify(pd, new, impedance_frequencies(12))
    assert band.meta["max_saturation_fraction"] == 0.0
    assert np.all(band.response.real >= RE_ID_MIN), band.response.real
    amps = np.full(EDGE_F.size, 0.5)
    edge_new = _identify(pd, new, EDGE_F, amps)
    edge_old = _identify(pd, old, EDGE_F, amps)
    assert np.all(edge_new.response.real >= RE_ID_MIN), edge_new.response.real
    assert edge_old.response.real.min() < -0.1  # the problem the option fixes
    for res, ident in ((new, edge_new), (old, edge_old)):
        model = z_sampled(pd, res, TWO_PI * EDGE_F)
        np.testing.assert_allclose(ident.response.real, model.real, atol=RE_ID_ABS, rtol=0)


@pytest.mark.slow
def test_bench_tuned_mass_spring_is_stable(pd, new, old):
    """The worst environment of the sampled loop near the band edge: grows with the old Q,
    decays with the new one (several contact masses)."""
    env, f, z = _tuned(pd, old, 0.1)
    assert 10.0 < f < 12.0 and z.real < -0.1
    tr = _trial(pd, old, env)
    assert not tr.stable and tr.growth_rate > 5 * sc.GROWTH_TOL
    for mass in (0.01, 0.1, 1.0):
        env, f, z = _tuned(pd, new, mass)
        assert z.real > 0.0
        tr = _trial(pd, new, env)
        assert tr.stable and tr.growth_rate < 0.0, (env.label, tr.growth_rate)
        assert tr.oscillation_hz == pytest.approx(f, rel=0.05)


# -- API and CLI ------------------------------------------------------------------------------
def test_default_behaviour_unchanged(old, gains):
    assert old.sampled is None and "sampled" not in old.to_dict()
    with pytest.raises(ValueError):
        synthesize_q(ACT, gains, d_filter_hz=200.0, compare=False)
    with pytest.raises(ValueError):
        synthesize_q(ACT, gains, sampled_max_hz=50.0, compare=False)


@pytest.mark.parametrize(
    "kw",
    [
        dict(sample_rate_hz=100.0),  # < 10 x bandwidth
        dict(sample_rate_hz=1000.0, d_filter_hz=600.0),  # > Nyquist
        dict(sample_rate_hz=1000.0, sampled_margin=0.7),
        dict(sample_rate_hz=1000.0, sampled_max_hz=300.0),
        dict(sample_rate_hz=350.0),
    ],
)  # basis pole > Nyquist
def test_bad_sampled_arguments(gains, kw):
    with pytest.raises(ValueError):
        synthesize_q(ACT, gains, compare=False, **kw)


def test_to_dict_and_d_filter(new, gains):
    d = new.to_dict()
    json.dumps(d)
    assert d["sampled"]["ok"] and d["sampled"]["model"]["rate_hz"] == RATE
    assert d["sampled"]["model"]["d_filter_hz"] == 250.0
    assert "not proven" in d["sampled"]["statement"]
    r = synthesize_q(ACT, gains, compare=False, sample_rate_hz=RATE, d_filter_hz=200.0)
    assert r.sampled.model.d_filter_hz == 200.0 and r.certified and r.sampled.margin_ok


def test_cli_rate_json(capsys):
    assert main(["synthesize-q", "--wd", "30", "--zd", "1", "--rate", "1000", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)["designs"][0]
    assert d["certified"] and d["sampled"]["ok"] and d["sampled"]["margin_ok"]
    assert d["improvement"] >= 3.0


@pytest.mark.parametrize(
    "argv",
    [
        ["--d-filter", "200"],
        ["--rate", "100"],
        ["--rate", "1000", "--d-filter", "600"],
        ["--sampled-margin", "0.05"],
    ],
)
def test_cli_rate_bad_exit_2(argv):
    assert main(["synthesize-q", "--wd", "30", "--zd", "1", *argv]) == 2


@pytest.mark.slow
def test_cli_markdown_section_and_kept_notes(tmp_path, capsys):
    md = tmp_path / "q.md"
    md.write_text("old text\n" + KEEP_MARKER + "\nhand-written notes\n")
    assert (
        main(["synthesize-q", "--wd", "30", "--zd", "1", "--rate", "1000", "--markdown", str(md)])
        == 0
    )
    out = capsys.readouterr().out
    assert "sampled: designed and float-checked" in out
    text = md.read_text()
    assert "old text" not in text and text.endswith(KEEP_MARKER + "\nhand-written notes\n")
    assert "## Sampled-data design margin (1000 Hz" in text and "--rate 1000" in text
    assert "| 30 | 1 | synthesized Q |" in text  # the main table: the design without it


# -- the doc's time-domain table ----------------------------------------------------------------
def report() -> str:  # pragma: no cover - run by hand
    p = sd.tune_pd(ACT, 30.0, 1.0)
    g = sd.PDGains(p.kp, p.kd)
    res = {
        "without": synthesize_q(ACT, g, BAND, 0.5),
        "with --rate 1000": synthesize_q(ACT, g, BAND, 0.5, sample_rate_hz=RATE),
    }
    f = np.concatenate([impedance_frequencies(12), EDGE_F[2:]])
    out = [
        "| f (Hz) | amplitude (rad/s) | "
        + " | ".join(f"Re Z id. {k} | Re Z_s model {k}" for k in res)
        + " |",
        "|---|---|" + "---|---|" * 2,
    ]
    amps = np.concatenate(
        [impedance_amplitudes(impedance_frequencies(12)), np.full(EDGE_F.size - 2, 0.5)]
    )
    ids = {k: _identify(p, r, f, amps) for k, r in res.items()}
    mods = {k: z_sampled(p, r, TWO_PI * f) for k, r in res.items()}
    for i, fi in enumerate(f):
        cells = " | ".join(f"{ids[k].response.real[i]:.3g} | {mods[k].real[i]:.3g}" for k in res)
        out.append(f"| {fi:.3g} | {amps[i]:.3g} | {cells} |")
    out += ["", "| environment | " + " | ".join(res) + " |", "|---|---|---|"]
    for mass in (0.01, 0.1, 1.0):
        cells, label = [], []
        for r in res.values():
            env, _, _ = _tuned(p, r, mass)
            tr = _trial(p, r, env)
            label.append(env.label)
            cells.append(f"{tr.verdict} (σ = {tr.growth_rate:.3g}/s, {tr.oscillation_hz:.3g} Hz)")
        out.append(
            f"| tuned lossless m = {mass:g} kg·m² ({' / '.join(label)}) | "
            + " | ".join(cells)
            + " |"
        )
    # outside the constrained range: the sampled PD loop's own deficit near the D filter
    fh = np.linspace(150.0, 400.0, 2501)
    out += [
        "",
        "| 150-400 Hz (not constrained) | PD alone | " + " | ".join(res) + " |",
        "|---|---|---|---|",
    ]
    pd_only = res["without"]  # its sections with alpha = 0: PD alone
    for mass in (0.001, 0.01):
        cells = []
        for r, alpha in ((pd_only, 0.0), *((r, 1.0) for r in res.values())):
            z = z_sampled(p, r, TWO_PI * fh, alpha=alpha)
            i = int(np.argmin(z.real))
            w = TWO_PI * fh[i]
            env = Environment(mass, 0.0, w * (mass * w + z[i].imag), 0.1)
            ctl = GeneralDiscreteController(discretize_general(ACT, p, alpha, r.q_sos(), RATE))
            tr = sc.coupled_trial(
                ACT,
                p,
                alpha,
                sd.DobFilter(10.0),
                env,
                rate_hz=RATE,
                duration=4.0,
                delays=False,
                predict=False,
                controller=ctl,
            )
            cells.append(
                f"min Re Z_s {z.real[i]:.3g} at {fh[i]:.4g} Hz: {tr.verdict} "
                f"(σ = {tr.growth_rate:.3g}/s)"
            )
        out.append(f"| tuned lossless m = {mass:g} kg·m² | " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":  # pragma: no cover
    print(report())
