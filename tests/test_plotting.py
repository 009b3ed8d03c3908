"""Figures are written, non-empty, in the format of the extension; the plot CLI works."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))

import sea_design as sd
from sea_design import plotting as P
from sea_design.bench import coupling as sc
from sea_design.bench import identify as idf
from sea_design.bench import simulation as sim
from sea_design.cli import main
from sea_design.model.gains import DobFilter

PNG = b"\x89PNG\r\n\x1a\n"
ACT = sd.Actuator.symbitron()
FREE = ACT.without_delays()
Q = DobFilter(10.0)
MIN_BYTES = 10_000  # an empty 1-axes figure is a few kB; real content is more


def _check(path, kind="png"):
    data = path.read_bytes()
    assert len(data) > MIN_BYTES, path
    if kind == "png":
        assert data.startswith(PNG)
    else:
        assert b"<svg" in data[:2000]


def test_matplotlib_is_not_imported_by_the_package():
    import subprocess

    code = (
        "import sys, sea_design, sea_design.plotting, sea_design.bench.simulation, "
        "sea_design.bench.identify; print('matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_bad_extension_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"png or \.svg"):
        P.check_path(tmp_path / "x.pdf")
    assert main(["plot", "gains", "-o", str(tmp_path / "x.jpg")]) == 2
    assert not (tmp_path / "x.jpg").exists()


@pytest.mark.parametrize("ext", ["png", "svg"])
def test_model_figures(tmp_path, ext):
    P.plot_gains(FREE, (20.0, 30.0), np.linspace(0.5, 1.5, 5), path=tmp_path / f"g.{ext}")
    P.plot_bode(ACT, 30.0, (0.7, 1.1), delays=True, path=tmp_path / f"b.{ext}")
    P.plot_impedance(ACT, 30.0, 1.0, Q, delays=True, path=tmp_path / f"z.{ext}")
    P.plot_alpha_map(np.geomspace(0.05, 1.0, 4), (30.0,), (1.0,), Q, path=tmp_path / f"a.{ext}")
    for name in "gbza":
        _check(tmp_path / f"{name}.{ext}", ext)


@pytest.mark.slow
def test_bench_figures(tmp_path):
    d = sd.tune_pd(FREE, 30.0, 0.7)
    steps = [
        sim.step_response(ACT, sd.tune_pd(FREE, 30.0, z), 0.7, Q, duration=0.3) for z in (0.7, 1.1)
    ]
    P.plot_step(steps, path=tmp_path / "s.png")
    f = idf.paper_torque_frequencies(6)
    fr = idf.identify_torque_transfer(ACT, d, 0.5, Q, frequencies_hz=f, periods=3)
    m = idf.model_response(ACT, d, 0.5, Q, np.linspace(0.1, 60, 100))
    P.plot_torque_grid([fr], [m], path=tmp_path / "t.png")
    fz = idf.impedance_frequencies(3, 1.0, 10.0)
    zr = idf.identify_impedance(ACT, d, 0.5, Q, frequencies_hz=fz, periods=3)
    P.plot_identification(
        [zr], [idf.model_response(ACT, d, 0.5, Q, fz, "impedance")], path=tmp_path / "i.svg"
    )
    env = [sim.Environment(0.01, 0.0, 30.0, 0.1, name="spring")]
    st = sc.coupling_study(
        FREE,
        d,
        [0.3],
        Q,
        family=env,
        rate_hz=2000.0,
        duration=1.0,
        delays=False,
        include_worst=False,
    )
    tr = {
        0.3: sc.coupled_trial(
            FREE, d, 0.3, Q, env[0], rate_hz=2000.0, duration=1.0, delays=False, keep=True
        )
    }
    P.plot_coupling(st, tr, path=tmp_path / "c.png")
    for name in ("s.png", "t.png", "c.png"):
        _check(tmp_path / name)
    _check(tmp_path / "i.svg", "svg")


@pytest.mark.parametrize(
    "args",
    [
        ["gains", "--wd", "30"],
        ["bode", "--zd", "0.7", "1.1", "--delays"],
        ["impedance", "--alpha", "0", "max", "1"],
        ["alpha-map", "--points", "3", "--wd", "30", "--zd", "1"],
        ["step", "--wd", "30", "--zd", "0.7", "1.1", "--duration", "0.3"],
        ["identification", "--frequencies", "5", "--periods", "3", "--zd", "0.7"],
        [
            "identification",
            "--kind",
            "impedance",
            "--frequencies",
            "3",
            "--periods",
            "3",
            "--alpha",
            "0",
            "0.9",
        ],
        ["coupling", "--rate", "2000", "--duration", "1", "--alpha", "0.6"],
    ],
    ids=lambda a: "-".join(a[:3]),
)
def test_plot_cli(tmp_path, capsys, args):
    out = tmp_path / "fig.png"
    assert main(["plot", *args, "-o", str(out)]) == 0
    _check(out)
    assert f"wrote {out}" in capsys.readouterr().out


def test_plot_cli_errors_are_one_line(tmp_path, capsys):
    assert main(["plot", "step", "--alpha", "1.5", "-o", str(tmp_path / "s.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "alpha" in err[0]
    assert (
        main(["plot", "bode", "--wd", "20", "--zd", "1.5", "-o", str(tmp_path / "b.png")]) == 0
    )  # infeasible zd is left out, not fatal
    assert (
        main(["plot", "impedance", "--wd", "20", "--zd", "1.5", "-o", str(tmp_path / "z.png")]) == 2
    )
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
