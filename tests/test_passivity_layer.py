"""The runtime passivity layer (issue 15): reference simulation, bench, free space, energy, C.

Independent references:

* a plant + environment simulation written here (RK4 with 20 substeps per
  sample, zero-order hold, whole-sample delays; the port energy integrated as
  an extra ODE state), not the bench's matrix exponential;
* the layer's energy is compared with that integral of τ_k·(−ω_l);
* "inactive means identical": step_pc against step on the same inputs;
* the C (strict, both precisions) against the Python layer in closed loop,
  bit for bit, and a stored golden vector file against both.
"""

from __future__ import annotations

import ctypes
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from c_controller import CController, probe_source
from tolerances import TOL

from sea_design import Actuator, DobFilter
from sea_design.bench.coupling import envelope_growth_rate
from sea_design.bench.layer_study import (
    free_space_change,
    human_motion,
    layer_trial,
    witness_environments,
    witness_frequency,
)
from sea_design.bench.simulation import LOCKED, Environment, simulate
from sea_design.cli import main
from sea_design.discrete import (
    DiscreteController,
    PassivityLayer,
    discretize,
)
from sea_design.errors import InvalidParameter
from sea_design.export import design_export, render_all, render_export
from sea_design.tuning.pd import tune_pd

try:
    from c_build import CompilerNotFound, compile_shared, find_cc
except ImportError:  # pragma: no cover
    pytest.skip("tests/c_build.py missing", allow_module_level=True)

ACT = Actuator.symbitron()  # T_i = 1 ms, T_o = 2 ms: 1 and 2 samples at 1 kHz
RATE = 1000.0
PD = tune_pd(ACT, 30.0, 1.0)
Q10 = DobFilter(10.0)
ALPHA = 0.6485
GOLDEN = Path(__file__).parent / "golden" / "passivity_vectors"
REGENERATE = os.environ.get("SEA_DESIGN_REGENERATE_GOLDEN") == "1"
NOFMA = ("-ffp-contract=off",)


@pytest.fixture(scope="module")
def designs():
    d0 = discretize(ACT, PD, ALPHA, Q10, RATE)
    d1 = discretize(ACT, PD, ALPHA, Q10, RATE, passivity_layer=True)
    return d0, d1


@pytest.fixture(scope="module")
def omega_w(designs):
    w, re = witness_frequency(ACT, PD, ALPHA, Q10, RATE, designs[0].d_filter_tau)
    assert re < 0.0 and 2 * math.pi * 50 < w < 2 * math.pi * 150  # the delayed loop's dip
    return w


# -- reference simulation ---------------------------------------------------------------------


def rk4_closed_loop(act, controller, tau_d, env=None, motion=None, substeps=20):
    """Closed loop with the plant + load integrated by RK4 (no matrix exponential).

    ``env``: an Environment (m w_l' = tau_k - b w_l - k_e th_l); ``motion``: a callable
    w_l(t). Returns (tau_k, w_m, w_l at the samples, commands, port energy at the samples).
    """
    jm, bm, k = act.jm, act.bm, act.k
    ni, no = round(act.ti * RATE), round(act.to * RATE)
    h = 1.0 / RATE / substeps

    def f(t, s, u):
        phi, wm, thl, wl, _ = s
        if motion is not None:
            wl_t = motion(t)
            dwl = 0.0
        else:
            wl_t = wl
            dwl = (k * phi - env.damping * wl - env.stiffness * thl) / env.mass
        return (wm - wl_t, (u - bm * wm - k * phi) / jm, wl_t, dwl, -k * phi * wl_t)

    s = [0.0, 0.0, 0.0, 0.0, 0.0]
    if env is not None:
        s[2], s[3] = env.position0, env.velocity0
    n = len(tau_d)
    tk, wm, wl, cmd, e = (np.empty(n) for _ in range(5))
    port = bool(getattr(controller, "uses_motor_velocity", False))
    controller.reset()
    t = 0.0
    for i in range(n):
        tk[i], wm[i], e[i] = k * s[0], s[1], s[4]
        wl[i] = motion(t) if motion is not None else s[3]
        y = tk[i - no] if i >= no else 0.0
        w = wm[i - no] if i >= no else 0.0
        cmd[i] = controller.step_pc(tau_d[i], y, w) if port else controller.step(tau_d[i], y)
        u = cmd[i - ni] if i >= ni else 0.0
        u = min(max(u, -act.tau_max), act.tau_max)
        for _ in range(substeps):
            k1 = f(t, s, u)
            k2 = f(t + h / 2, [a + h / 2 * b for a, b in zip(s, k1)], u)
            k3 = f(t + h / 2, [a + h / 2 * b for a, b in zip(s, k2)], u)
            k4 = f(t + h, [a + h * b for a, b in zip(s, k3)], u)
            s = [
                a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)
            ]
            t += h
    return tk, wm, wl, cmd, e


def _sigma(tk, t0, t1):
    t = np.arange(tk.size) / RATE
    return envelope_growth_rate(t, tk, t0, t1).rate


@pytest.mark.slow
def test_witness_environments_grow_without_and_decay_with_the_layer(designs, omega_w):
    """On the independent RK4 loop: light masses on stiff springs at the witness frequency
    with a little damping grow into a saturated limit cycle without the layer and decay with
    it; the bench (expm) agrees with the reference on the layer's runs."""
    d0, d1 = designs
    n = 3000
    for env in witness_environments(ACT.k, omega_w, damping_ratios=(0.01,)):
        tk0, *_ = rk4_closed_loop(ACT, DiscreteController(d0), np.zeros(n), env)
        tk1, *_ = rk4_closed_loop(ACT, DiscreteController(d1), np.zeros(n), env)
        assert _sigma(tk0, 0.02, 0.1) > 3.0 and np.max(np.abs(tk0)) > 10.0  # grows
        assert _sigma(tk1, 0.3, 3.0) < -0.5  # decays
        assert np.max(np.abs(tk1[-300:])) < 0.05 * np.max(np.abs(tk1))
        bench = simulate(ACT, DiscreteController(d1), np.zeros(n), RATE, env)
        assert np.max(np.abs(bench.tau_spring - tk1)) <= TOL.layer_sim_abs


@pytest.mark.slow
def test_lossless_and_impact_environments_stay_bounded(designs, omega_w):
    d0, d1 = designs
    n = 3000
    lossless = witness_environments(ACT.k, omega_w, stiffnesses=(1e3,), damping_ratios=(0.0,))[0]
    impact = Environment(lossless.mass, 0.0, 1e3, 1.0, name="impact 1 rad/s")
    for env in (lossless, impact):
        tk0, *_ = rk4_closed_loop(ACT, DiscreteController(d0), np.zeros(n), env)
        tk1, *_ = rk4_closed_loop(ACT, DiscreteController(d1), np.zeros(n), env)
        assert np.max(np.abs(tk0[-300:])) > 20.0 * np.max(np.abs(tk1[-300:]))
        # with the layer the actuator stops feeding the ring: it does not grow
        assert np.max(np.abs(tk1[-300:])) <= 1.05 * np.max(np.abs(tk1[: n // 3]))


@pytest.mark.slow
def test_observer_energy_matches_the_port_energy_integral(designs):
    """10 s of slow output motion with tau_d = 0: the layer's energy (delayed sensors,
    midpoint rule) against the RK4 integral of tau_k (-w_l) up to the last sample it saw."""
    _, d1 = designs
    mot = human_motion()
    n = 10_000
    ctl = DiscreteController(d1)
    _, _, _, _, e = rk4_closed_loop(
        ACT, ctl, np.zeros(n), motion=lambda t: float(mot.velocity(np.array(t))), substeps=10
    )
    seen = e[n - 1 - round(ACT.to * RATE)]
    assert seen > 0.1  # the actuator absorbed energy (the test has something to compare)
    assert ctl.state["energy"] == pytest.approx(seen, rel=TOL.layer_energy_rel)
    assert ctl.state["attenuation"] == 0.0


def test_free_space_changes_less_than_five_percent(designs):
    d0, d1 = designs
    n = round(10 * RATE)
    t = np.arange(n) / RATE
    free, _ = free_space_change(ACT, d0, d1, human_motion(), np.zeros(n))
    track = 20.0 * np.sin(2 * np.pi * 0.8 * t) + 10.0 * np.sin(2 * np.pi * 2.3 * t + 1.0)
    locked, _ = free_space_change(ACT, d0, d1, LOCKED, track)
    assert free < TOL.layer_free_space_rel and locked < TOL.layer_free_space_rel


def test_inactive_layer_returns_exactly_the_step(designs):
    d0, d1 = designs
    r = simulate(ACT, DiscreteController(d1), np.zeros(3000), RATE, human_motion())
    plain, layered = DiscreteController(d0), DiscreteController(d1)
    for y, w in zip(r.tau_measured, r.omega_measured):
        assert layered.step_pc(0.0, y, w) == plain.step(0.0, y)
        assert layered.state["tank"] >= 0.0


def test_bench_layer_trial_reports_growth_and_decay(designs, omega_w):
    d0, d1 = designs
    env = witness_environments(ACT.k, omega_w, stiffnesses=(1e3,), damping_ratios=(0.01,))[0]
    tr = layer_trial(ACT, d0, d1, env, duration=3.0)
    assert tr.saturated_off and tr.sigma_off > 3.0 and tr.sigma_on < -0.5
    assert tr.final_on < 0.05 * tr.peak_on and tr.peak_on < 0.1 * tr.peak_off
    # the layer reaches the decay of the uncontrolled (passive) SEA on this environment
    assert tr.sigma_on == pytest.approx(tr.sigma_passive, rel=0.5)


def test_reset_clears_the_energy_and_parameters_are_validated(designs):
    _, d1 = designs
    c = DiscreteController(d1)
    for i in range(50):
        c.step_pc(0.0, math.sin(i / 3), math.cos(i / 5))
    assert c.state["energy"] != 0.0
    c.reset()
    assert c.state["energy"] == 0.0 and c.state["tank"] == 0.0
    for bad in ({"max_attenuation": 0.0}, {"max_attenuation": 1.5}, {"energy_tolerance": -1}):
        with pytest.raises(InvalidParameter):
            PassivityLayer(**bad)
    with pytest.raises(ValueError, match="no passivity layer"):
        DiscreteController(designs[0]).step_pc(0.0, 0.0, 0.0)


# -- C ----------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cc() -> str:
    try:
        return find_cc()
    except CompilerNotFound as exc:
        pytest.skip(f"no C compiler: {exc}")


def _c(cc, tmp, design, precision):
    out = tmp / f"pc_{precision}"
    out.mkdir(parents=True, exist_ok=True)
    for name, text in render_all(design, "pc", precision).items():
        (out / name).write_text(text)
    assert f"{precision} pc_step_pc(pc_t *c, {precision} tau_desired" in (out / "pc.h").read_text()
    lib = compile_shared(  # strict C99, -Werror
        [out / "pc.c", probe_source(out, ["pc"])], out, NOFMA, name=f"libpc{precision}", cc=cc
    )
    return CController(ctypes.CDLL(str(lib)), "pc", design, precision)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_layer_is_bit_identical_in_closed_loop(cc, tmp_path, designs, omega_w, precision):
    _, d1 = designs
    env = witness_environments(ACT.k, omega_w, stiffnesses=(1e3,), damping_ratios=(0.01,))[0]
    c_ctl = _c(cc, tmp_path, d1, precision)
    n = 1500
    py = DiscreteController(d1, precision)
    r_c = simulate(ACT, c_ctl, np.zeros(n), RATE, env)
    r_p = simulate(ACT, py, np.zeros(n), RATE, env)
    assert np.array_equal(r_c.tau_command, r_p.tau_command)
    assert c_ctl.c.attenuation > 0.0  # the layer acted in this run
    assert float(c_ctl.c.energy) == py.state["energy"] and float(c_ctl.c.tank) == py.state["tank"]


def _vectors(design, precision, env):
    """Inputs (from a closed-loop bench run) and the layer's outputs, one row per sample."""
    ctl = DiscreteController(design, precision)
    r = simulate(ACT, ctl, np.zeros(1200), RATE, env)
    ref = DiscreteController(design, precision)
    rows = []
    for y, w in zip(r.tau_measured, r.omega_measured):
        u = ref.step_pc(0.0, y, w)
        st = ref.state
        rows.append((0.0, float(y), float(w), u, st["energy"], st["tank"], st["attenuation"]))
    return rows


@pytest.mark.parametrize("precision", ["double", "float"])
def test_golden_vectors_against_python_and_c(cc, tmp_path, designs, omega_w, precision):
    _, d1 = designs
    path = GOLDEN / f"witness_{precision}.txt"
    if REGENERATE:
        env = witness_environments(ACT.k, omega_w, stiffnesses=(1e3,), damping_ratios=(0.01,))[0]
        GOLDEN.mkdir(parents=True, exist_ok=True)
        head = "# tau_d tau_meas omega_motor | u energy tank attenuation (repr, one sample a row)"
        body = "\n".join(
            " ".join(repr(float(v)) for v in row) for row in _vectors(d1, precision, env)
        )
        path.write_text(head + "\n" + body + "\n")
    rows = [[float(v) for v in ln.split()] for ln in path.read_text().splitlines() if ln[:1] != "#"]
    assert len(rows) == 1200 and any(r[6] > 0.0 for r in rows)  # the layer acts in the file
    py = DiscreteController(d1, precision)
    c_ctl = _c(cc, tmp_path, d1, precision)
    for td, y, w, u, e, tank, g in rows:
        assert py.step_pc(td, y, w) == u and c_ctl.step_pc(td, y, w) == u
        st = py.state
        assert (st["energy"], st["tank"], st["attenuation"]) == (e, tank, g)
        assert (float(c_ctl.c.energy), float(c_ctl.c.tank)) == (e, tank)


# -- API and CLI ------------------------------------------------------------------------------


def test_export_records_the_layer_and_its_limits(tmp_path):
    b = design_export(ACT, 30.0, 1.0, 10.0, rate_hz=RATE, passivity_layer=PassivityLayer(2e-4))
    assert b.design.passivity_layer.parameters.energy_tolerance == 2e-4
    meta = json.loads(render_export(b, "knee")["design.json"])
    rec = meta["passivity_layer"]
    assert rec["guarantees"] and rec["not_guaranteed"] and rec["assumptions"]
    assert rec["parameters"]["energy_tolerance"] == 2e-4 and "step_pc" in rec["step"]
    assert meta["input_guard"]["fault_bits"]["latched"] == 8
    out = tmp_path / "ex"
    args = ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]
    assert main(args + ["--passivity-layer", "--pc-max-attenuation", "0.8", "-o", str(out)]) == 0
    assert "double sea_controller_step_pc(" in (out / "sea_controller.h").read_text()
    m = json.loads((out / "design.json").read_text())
    assert m["passivity_layer"]["parameters"]["max_attenuation"] == 0.8
    bad = main(args + ["--passivity-layer", "--pc-max-attenuation", "2", "-o", str(out / "b")])
    assert bad == 2


def test_damper_paths_measured_on_the_bench(designs):
    """The actuation-path table: stepped sines on the bench against the layer's reasoning.
    Re Z_DOB < 0 around the witness frequency; a damper on the torque reference makes it
    worse there (the delayed torque loop lags by more than 90 deg), one on the motor torque
    changes it by less than 1 % of what would be needed per unit damping; below the band
    both paths help (the DOB's low-frequency lead)."""
    from sea_design.bench.layer_study import DAMPER_PATHS, damper_paths

    d0, _ = designs
    f = [3.0, 20.0, 80.0]
    r = damper_paths(ACT, d0, f)
    ref, mot = r["d_re"][DAMPER_PATHS["reference"]], r["d_re"][DAMPER_PATHS["motor_wl"]]
    assert r["re_z"][2] < -0.5 and r["re_z"][1] > 1.0
    assert ref[2] < 0.0 and ref[0] > 0.5 and mot[0] > 0.05
    assert abs(mot[2]) < 0.01 * abs(r["re_z"][2])


@pytest.mark.slow
def test_design_pipeline_runs_the_layer(tmp_path, capsys):
    out = tmp_path / "d"
    # not -q: the summary table (on stdout) is what this checks
    assert main(["design", "--passivity-layer", "--periods", "2.25", "-o", str(out)]) == 0
    meta = json.loads((out / "design.json").read_text())
    assert meta["passivity_layer"]["parameters"]["energy_tolerance"] == 1e-4
    assert meta["controller"]["passivity_layer"] is not None
    assert "step_pc" in (out / "c" / "sea_controller.c").read_text()
    assert "passivity layer" in capsys.readouterr().out


def test_layer_export_has_no_malloc_no_globals_no_library_calls(cc, tmp_path, designs):
    import re
    import shutil
    import subprocess

    nm = shutil.which("nm")
    if nm is None:
        pytest.skip("no nm to list symbols")
    _, d1 = designs
    for precision in ("double", "float"):
        out = tmp_path / precision
        out.mkdir()
        for name, text in render_all(d1, "pc", precision).items():
            (out / name).write_text(text)
        src = (out / "pc.c").read_text()
        assert set(re.findall(r"#include\s*(\S+)", src)) == {'"pc.h"'}
        obj = tmp_path / f"pc_{precision}.o"
        subprocess.run([cc, "-std=c99", "-O0", "-c", str(out / "pc.c"), "-o", str(obj)], check=True)
        for line in subprocess.run(
            [nm, str(obj)], capture_output=True, text=True
        ).stdout.splitlines():
            kind, name = line.split()[-2:]
            assert kind not in "DdBbU", f"{kind} {name}"  # no mutable data, no external call
            if kind in "TR":
                assert name.startswith("pc_"), name
