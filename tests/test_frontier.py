"""Issue 24: the certified trade-off front of the loop that runs (``sea-design frontier``).

Every front design is re-derived the way a user gets it (``design_export`` with the
printed parameters), re-certified at its B by the band check (``check_sampled``, a
decision at B rather than the bisection that found b*), its worst |Z| recomputed
from an independent realization (the controller's state space and the ZOH plant),
and every front design is confirmed in time on the bench with its exported C: every
environment of a family with damping B decays, and where one tone extracts energy an
environment of damping 0.97 × (lower end of b*) tuned to the witness oscillates.
"""

from __future__ import annotations

import ctypes
import json
import math
import shlex

import numpy as np
import pytest
import xarray as xr
from c_controller import CController, probe_source
from test_sampled_passivity import _hold, _kappa_ref, _plant
from tolerances import TOL

from sea_design import Actuator
from sea_design.bench.coupling import envelope_growth_rate
from sea_design.bench.simulation import Environment, simulate
from sea_design.cli import main
from sea_design.export import design_export, render_export, write_export
from sea_design.passivity.sampled import check_sampled
from sea_design.passivity.sampled_port import actuator_port
from sea_design.sweeps.frontier import frontier

TABLE_I = Actuator.symbitron()
RATE = 1000.0
B_VALUES = (0.3, 0.5, 1.0)


@pytest.fixture(scope="module")
def front():
    # the 0.1-2 Hz band: there the DOB lowers |Z|, so the front holds designs with alpha > 0
    return frontier(
        B_VALUES, wd_hz=(20.0, 30.0, 40.0, 50.0), alpha=(0.0, 0.6, 0.9), band_hz=(0.1, 2.0)
    )


def _designs(front):
    for p in front.points:
        for d in (p.highest_bandwidth, p.lowest_impedance):
            if d is not None:
                yield p.env_damping, d


def _export(front, d):
    s = front.spec
    return design_export(
        s.actuator,
        d.wd_hz,
        d.zd,
        s.q_cutoff_hz,
        s.q_damping,
        rate_hz=s.rate_hz,
        alpha=d.alpha,
        method="implemented",
        allow_nonpassive=not d.delay_free_passive,
    )


def test_the_front_has_designs_and_is_monotone(front):
    pts = front.points
    assert [p.env_damping for p in pts] == list(B_VALUES)
    assert pts[-1].highest_bandwidth is not None  # B = 1 admits a design of this grid
    bw = [p.highest_bandwidth.wd_hz if p.highest_bandwidth else -math.inf for p in pts]
    z = [p.lowest_impedance.worst_impedance if p.lowest_impedance else math.inf for p in pts]
    # more contact damping can only admit more designs
    assert bw == sorted(bw)
    assert z == sorted(z, reverse=True)
    assert [p.candidates for p in pts] == sorted(p.candidates for p in pts)


def test_the_front_is_the_best_certified_design_of_the_grid(front):
    g, s = front.grid, front.spec
    for p in front.points:
        admitted = [
            (i, j)
            for i in range(len(s.wd_hz))
            for j in range(len(s.alpha))
            if g["feasible"][i, j]
            and g["certified"][i, j]
            and g["env_damping_needed"][i, j] <= p.env_damping
        ]
        assert p.candidates == len(admitted)
        if not admitted:
            assert p.highest_bandwidth is None and p.lowest_impedance is None
            continue
        assert p.highest_bandwidth.wd_hz == max(s.wd_hz[i] for i, _ in admitted)
        assert p.lowest_impedance.worst_impedance == min(g["worst_impedance"][c] for c in admitted)
        for d in (p.highest_bandwidth, p.lowest_impedance):
            assert d.env_damping_needed_lower < d.env_damping_needed <= p.env_damping


def test_every_front_design_exports_and_is_passive_at_its_b(front):
    for b, d in _designs(front):
        bundle = _export(front, d)
        assert bundle.pd.kp == pytest.approx(d.kp, rel=1e-12)
        assert bundle.pd.kd == pytest.approx(d.kd, rel=1e-12)
        port = actuator_port(bundle.design, TABLE_I)
        at_b = check_sampled(port, env_damping=b)
        assert at_b.passive and at_b.certified, (b, d)
        below = check_sampled(port, env_damping=d.env_damping_needed_lower)
        assert not below.passive and below.certified, (b, d)


def test_the_export_command_rebuilds_the_design(front, tmp_path):
    p = front.points[-1]
    d = p.highest_bandwidth
    argv = shlex.split(d.export_command(front.spec, str(tmp_path / "c")))
    assert argv[:2] == ["sea-design", "export-c"]
    assert main(argv[1:]) == 0
    meta = json.loads((tmp_path / "c" / "design.json").read_text())
    assert meta["gains"]["method"] == "implemented"
    assert meta["gains"]["kp"] == pytest.approx(d.kp, rel=1e-12)
    assert meta["gains"]["kd"] == pytest.approx(d.kd, rel=1e-12)


def test_worst_impedance_matches_an_independent_realization(front):
    s = front.spec
    lo, hi = s.band_hz
    w = 2 * math.pi * np.geomspace(lo, hi, 400)
    for _, d in _designs(front):
        design = _export(front, d).design
        zp, p = _plant(TABLE_I, w)
        kap = _kappa_ref(design, TABLE_I, w)
        g00 = (
            zp - kap * p * _hold(w, 1.0 / RATE) * zp * np.exp(-1j * w * TABLE_I.total_delay) * RATE
        )
        assert d.worst_impedance == pytest.approx(
            float(np.max(np.abs(g00))), rel=TOL.frontier_impedance_rel
        )


@pytest.fixture(scope="module")
def cc():
    from c_build import CompilerNotFound, find_cc

    try:
        return find_cc()
    except CompilerNotFound as exc:  # the C bench needs a compiler; the CI image has one
        pytest.fail(f"no C compiler: {exc}")


def _growth(ctl, env, seconds):
    n = int(seconds * RATE)
    res = simulate(TABLE_I, ctl, np.zeros(n), RATE, env)
    return envelope_growth_rate(res.t, res.tau_spring, 0.2, None).rate, res


def _distinct_designs(front):
    """(B, design) for every distinct design on the front (the smallest B it serves)."""
    seen, out = set(), []
    for b, d in _designs(front):
        key = (d.wd_hz, d.alpha)
        if key not in seen:
            seen.add(key)
            out.append((b, d))
    return out


@pytest.mark.slow
def test_the_bench_confirms_every_front_design(front, cc, tmp_path):
    """Each design on the front, compiled from its exported C: every environment of the
    family with damping B decays; where the witness of b*'s lower end is a sinusoid, the
    environment tuned to it with 0.97 x (lower end) oscillates with growing amplitude
    (energy extracted); an aliased witness (the extracting motion needs the aliases) is
    re-proven and shown beyond any single-tone contact."""
    from c_build import compile_shared

    designs = _distinct_designs(front)
    benched = aliased = 0
    for n, (b, d) in enumerate(designs):
        bundle = _export(front, d)
        out = tmp_path / f"c{n}"
        prefix = f"front{n}"
        write_export(out, render_export(bundle, prefix, "double"), force=True)
        lib = compile_shared(
            [out / f"{prefix}.c", out / f"{prefix}_design.c", probe_source(out, [prefix])],
            tmp_path / f"lib{n}",
            ("-ffp-contract=off",),
            include_dirs=[out],
            cc=cc,
        )
        ctl = CController(ctypes.CDLL(str(lib)), prefix, bundle.design)
        for mass in (0.005, 0.02, 0.1):
            for stiff in (0.0, 1e3, 1e4):
                env = Environment(mass, b, stiff, velocity0=0.05)
                sigma, res = _growth(ctl, env, 2.0)
                assert not res.diverged and sigma < 0, (d, mass, stiff, sigma)
        # the witness of the lower end, re-proven; for a single-tone witness the bench shows it
        below_b = d.env_damping_needed_lower
        chk = check_sampled(actuator_port(bundle.design, TABLE_I), env_damping=below_b)
        assert not chk.passive and chk.certified, d
        theta = d.omega_witness  # where the bracket proved the lower end
        th = np.array([theta])
        zp, pl = _plant(TABLE_I, th)
        kap = _kappa_ref(bundle.design, TABLE_I, th)[0]
        hold = _hold(th, 1 / RATE)[0]
        g00 = zp[0] - kap * pl[0] * hold * zp[0] * np.exp(-1j * theta * TABLE_I.total_delay) * RATE
        if g00.real + 0.97 * below_b >= 0:
            # one tone is damped there: the extracting motion needs the aliases (f < 0 is
            # proven); no mass-spring contact shows it at one tone, the proof stands alone
            aliased += 1
            continue
        # tuned to the witness: Z_e(jθ) = b + j(m θ − k/θ) cancels Im Ĝ_00(θ)
        mass = 0.02
        stiff = (mass * theta + g00.imag) * theta
        assert stiff > 0
        grow, _ = _growth(ctl, Environment(mass, 0.97 * below_b, stiff, velocity0=0.01), 4.0)
        keep, _ = _growth(ctl, Environment(mass, b, stiff, velocity0=0.01), 4.0)
        assert grow > 0.05, (d, grow)  # oscillates: energy extracted from the environment
        assert keep < 0, (d, keep)
        benched += 1
    assert benched >= 3 and benched + aliased == len(designs), (benched, aliased)


def test_cli_frontier_writes_json_netcdf_and_figure(tmp_path, capsys):
    nc, png = tmp_path / "front.nc", tmp_path / "front.png"
    argv = ["frontier", "--wd", "30:50:2", "--alpha", "0:0.6:2", "--env-damping", "0.5,1"]
    rc = main([*argv, "--json", "-o", str(nc), "--plot", str(png)])
    assert rc == 0
    obj = json.loads(capsys.readouterr().out)
    assert obj["attributes"]["gains_method"] == "implemented"
    assert [p["env_damping"] for p in obj["front"]] == [0.5, 1.0]
    top = obj["front"][-1]["highest_bandwidth"]
    assert top["env_damping_needed"] <= 1.0 and "export-c" in top["export_command"]
    ds = xr.load_dataset(nc)
    assert ds.attrs["gains_method"] == "implemented" and ds.attrs["ti"] == TABLE_I.ti
    assert dict(ds.sizes) == {"wd_hz": 2, "alpha": 2, "env_damping": 2}
    assert float(ds["highest_bandwidth_env_damping_needed"][-1]) == top["env_damping_needed"]
    assert png.stat().st_size > 10_000
    assert not (tmp_path / "front.nc.chunks").exists()  # the checkpoint of a finished run


def test_cli_frontier_terminal_names_the_front(capsys):
    rc = main(["frontier", "--wd", "40", "--alpha", "0", "--env-damping", "0.3,1", "-q"])
    assert rc == 0 and capsys.readouterr().out == ""
    rc = main(["frontier", "--wd", "40", "--alpha", "0", "--env-damping", "0.3,1"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "no design of the grid has b* <= B proven" in out  # B = 0.3 < b* of 40 Hz
    assert "sea-design export-c --method implemented" in out


@pytest.mark.parametrize(
    "extra, field",
    [
        (["--env-damping", "0.5,abc"], "env_damping"),
        (["--env-damping", "0.1:1,2"], "env_damping"),  # a range inside a list: refused
        (["--band", "10:1"], "band"),
        (["--delay-ms", "3", "--ti", "0.001"], "delay_ms"),
        (["--delay-ms=-1"], "delay_ms"),
        (["--delay-ms", "1e9"], "delay_ms"),
        (["--alpha", "0:0.99:3", "--wd", "1e9"], "wd"),
        (["--alpha", "0:1:3"], "alpha"),
        (["--resume"], "resume"),
    ],
)
def test_cli_frontier_bad_input_is_one_line(extra, field, capsys):
    rc = main(["frontier", "--wd", "40", *extra, "--json"])
    cap = capsys.readouterr()
    assert rc == 2
    assert len(cap.err.strip().splitlines()) == 1 and "Traceback" not in cap.err
    assert json.loads(cap.out)["field"] == field


def test_resume_of_a_finished_checkpoint_gives_the_same_front(tmp_path):
    kw = dict(wd_hz=(40.0,), alpha=(0.0, 0.6), chunk_size=1, checkpoint=str(tmp_path / "ck"))
    first = frontier((0.5, 1.0), **kw)
    again = frontier((0.5, 1.0), **kw, resume=True)
    for k in first.grid:
        np.testing.assert_array_equal(first.grid[k], again.grid[k])
