"""``--method corrected|implemented`` on check, alpha-max and every sweep map.

The gains a command certifies under ``--method implemented`` are the ones
``tune_pd(..., method="implemented", rate_hz=...)`` gives (computed here
directly); the verdicts are compared with a dense-grid evaluation of Re Z_DOB
written from the paper's equations (tests/reference_models.py), which shares
no code with the package; every output names the gains it used.
"""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
import reference_models as ref
from tolerances import TOL

import sea_design as sd
from sea_design.cli import main
from sea_design.errors import TooLarge
from sea_design.model.gains import DobFilter, PDGains

TABLE_I = sd.Actuator.symbitron()
DELAY_FREE = TABLE_I.without_delays()
Q10 = DobFilter(10.0)
DEMAND = ["--wd", "30", "--zd", "1", "--wq", "10"]
IMPL = ["--method", "implemented", "--rate", "1000"]
#: a dense grid: the minimum of Re Z_DOB of these designs lies at 2-20 Hz
W = np.geomspace(1e-2, 1e5, 200_001)


def _json(capsys) -> dict:
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1, out
    return json.loads(out[0])


def _min_re(act, gains, alpha: float) -> float:
    """min over the grid of Re Z_DOB, delay-free: eq. (7) with Δ_H from the D filter.

    Z_DOB = (1 - αQ) Z_c / (1 + αQ Δ_H), Z_c and H_c of eqs. (4), (5) with the PD
    K_P + K_D s/(τ_f s + 1) the gains record (τ_f = 0 for the corrected ones: eq. 28),
    H_n the DOB's model (unfiltered PD, eq. 16), Q the Butterworth of eq. (15).
    """
    s = 1j * W
    tau_f = float(getattr(gains, "d_filter_tau", 0.0) or 0.0)
    c = gains.kp + gains.kd * s / (tau_f * s + 1.0)
    den = act.jm * s * s + act.bm * s + act.k * (1.0 + c)
    zc = act.k * (act.jm * s + act.bm) / den
    hc = act.k * (1.0 + c) / den
    hn = act.k * (1.0 + gains.kp + gains.kd * s)
    hn = hn / (act.jm * s * s + (act.bm + act.k * gains.kd) * s + act.k * (1.0 + gains.kp))
    aq = alpha * ref.butterworth(W)
    z = (1.0 - aq) * zc / (1.0 + aq * (hc / hn - 1.0))
    return float(z.real.min())


def _same_gains(rec: dict, d) -> None:
    assert rec["kp"] == pytest.approx(d.kp, rel=TOL.double_rel)
    assert rec["kd"] == pytest.approx(d.kd, rel=TOL.double_rel)


# --- check --------------------------------------------------------------------------------


def test_check_implemented_certifies_the_tuned_gains_and_the_verdict_changes(capsys):
    # alpha = 0.67 lies above the corrected gains' alpha_max (0.6485) and below that of the
    # gains tuned on the 1 kHz loop for alpha = 0.67 (~0.694): the verdict must flip
    argv = ["check", "--no-delays", *DEMAND, "--alpha", "0.67", "--json"]
    assert main(argv) == 1
    corrected = _json(capsys)
    assert main([*argv, *IMPL]) == 0
    implemented = _json(capsys)

    dc = sd.tune_pd(DELAY_FREE, 30.0, 1.0)
    di = sd.tune_pd(DELAY_FREE, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.67, q=Q10)
    assert corrected["gains"]["method"] == "corrected" and "rate_hz" not in corrected["gains"]
    _same_gains(corrected["gains"], dc)
    assert implemented["gains"]["method"] == "implemented"
    assert implemented["gains"]["rate_hz"] == 1000.0
    assert implemented["gains"]["alpha"] == 0.67  # tuned for the alpha that is checked
    assert implemented["gains"]["ti"] == 0.0 and implemented["gains"]["to"] == 0.0
    _same_gains(implemented["gains"], di)
    assert abs(di.kp - dc.kp) > 0.5  # the two gain sets are different designs

    # the verdicts as the reference model says
    assert corrected["passive"] is False and _min_re(DELAY_FREE, dc, 0.67) < 0.0
    assert implemented["passive"] is True and _min_re(DELAY_FREE, di, 0.67) >= 0.0


def test_check_verdict_equal_when_the_model_says_so(capsys):
    # alpha = 0.6: passive with both gain sets (both alpha_max are above it)
    argv = ["check", "--no-delays", *DEMAND, "--alpha", "0.6", "--json"]
    assert main(argv) == 0
    corrected = _json(capsys)
    assert main([*argv, *IMPL]) == 0
    implemented = _json(capsys)
    di = sd.tune_pd(DELAY_FREE, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.6, q=Q10)
    _same_gains(implemented["gains"], di)
    assert corrected["passive"] is implemented["passive"] is True
    assert _min_re(DELAY_FREE, sd.tune_pd(DELAY_FREE, 30.0, 1.0), 0.6) >= 0.0
    assert _min_re(DELAY_FREE, di, 0.6) >= 0.0


def test_check_terminal_names_the_gains(capsys):
    assert main(["check", "--no-delays", *DEMAND, "--alpha", "0.6", *IMPL]) == 0
    out = capsys.readouterr().out
    di = sd.tune_pd(DELAY_FREE, 30.0, 1.0, method="implemented", rate_hz=1000.0, alpha=0.6, q=Q10)
    lines = [ln.strip() for ln in out.splitlines() if ln.strip().startswith("gains:")]
    assert len(lines) == 1
    assert lines[0].startswith(f"gains: implemented, K_P={di.kp:.6g}, K_D={di.kd:.6g} s")
    assert "1000 Hz" in lines[0]
    assert main(["check", "--no-delays", *DEMAND, "--alpha", "0.6"]) == 0
    out = capsys.readouterr().out
    dc = sd.tune_pd(DELAY_FREE, 30.0, 1.0)
    assert f"gains: corrected, K_P={dc.kp:.6g}, K_D={dc.kd:.6g} s" in out


# --- alpha-max ----------------------------------------------------------------------------


def test_alpha_max_implemented_is_that_of_the_deployed_gains(capsys):
    argv = ["alpha-max", "--no-delays", *DEMAND, "--json"]
    assert main(argv) == 0
    corrected = _json(capsys)
    assert main([*argv, *IMPL]) == 0
    implemented = _json(capsys)
    # the gains design deploys: tuned for the certified fixed point alpha = alpha_max(gains)
    di = sd.tune_pd(DELAY_FREE, 30.0, 1.0, method="implemented", rate_hz=1000.0, q=Q10)
    g = implemented["gains"]
    assert g["method"] == "implemented" and g["rate_hz"] == 1000.0
    _same_gains(g, di)
    assert g["alpha"] == pytest.approx(di.alpha, rel=TOL.double_rel)
    _same_gains(corrected["gains"], sd.tune_pd(DELAY_FREE, 30.0, 1.0))
    assert corrected["gains"]["method"] == "corrected"

    a_c, a_i = corrected["alpha_max"], implemented["alpha_max"]
    # the corrected gains are certified on eq. (28); the implemented ones carry their D
    # filter (tau_f = 1/(2 pi 250 Hz)), so the certificate is the grid of eq. (7)
    assert corrected["model"] == "delay-free" and implemented["model"] == "delayed"
    assert di.d_filter_tau > 0.0
    # the reference: passive at alpha_max, not passive just above, for each gain set
    for gains, a in ((sd.tune_pd(DELAY_FREE, 30.0, 1.0), a_c), (di, a_i)):
        assert _min_re(DELAY_FREE, gains, a) >= -1e-9
        assert _min_re(DELAY_FREE, gains, a + 0.005) < 0.0
    assert a_i - a_c > 0.03  # different designs, different alpha_max (0.694 vs 0.6485)


def test_alpha_max_with_the_delays_none_passive_for_both(capsys):
    # with T_i = 1 ms, T_o = 2 ms no alpha is passive (Re Z < 0 near 100 Hz even with the DOB
    # off): the implemented gains do not change that verdict
    argv = ["alpha-max", *DEMAND, "--json"]
    assert main(argv) == 1
    corrected = _json(capsys)
    assert main([*argv, *IMPL]) == 1
    implemented = _json(capsys)
    assert corrected["alpha_max"] is None and implemented["alpha_max"] is None
    assert corrected["alpha_status"] == implemented["alpha_status"] == "none-passive"
    di = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, q=Q10)
    _same_gains(implemented["gains"], di)
    assert implemented["gains"]["ti"] == 1e-3 and implemented["gains"]["to"] == 2e-3
    assert corrected["gains"]["method"] == "corrected"


def test_gains_json_records_the_gains(capsys):
    assert main(["gains", "--wd", "30", "--zd", "1", "--json"]) == 0
    out = _json(capsys)
    assert out["gains"]["method"] == "corrected"
    _same_gains(out["gains"], sd.tune_pd(TABLE_I, 30.0, 1.0))


# --- refusals -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, field",
    [
        (["check", *DEMAND, "--alpha", "0.6", "--method", "implemented"], "rate"),
        (["alpha-max", *DEMAND, "--method", "implemented"], "rate"),
        (["alpha-max", *DEMAND, "--peak-db", "1"], "peak_db"),
        (["check", *DEMAND, "--alpha", "0.6", "--peak-db", "1"], "peak_db"),
        (["sweep", "--method", "implemented", "-o", "m.nc"], "rate"),
        (["sweep", "--method", "implemented", "--rate", "500:1000:2", "-o", "m.nc"], "rate"),
        (["sweep", "--rate", "1000", "-o", "m.nc"], "rate"),
        (["sweep", *IMPL, "--omega-n", "40", "-o", "m.nc"], "omega_n"),
        (["sweep", *IMPL, "--uncertainty", "jm=10%", "-o", "m.nc"], "uncertainty"),
        (["sweep", "--map", "env-damping", "--tune", "-o", "m.nc"], "tune"),
        (["sweep", "--map", "implemented", "--tune", "--method", "corrected"], "tune"),
    ],
)
def test_a_flag_that_does_not_apply_is_refused(argv, field, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert len(cap.err.strip().splitlines()) == 1 and cap.out == ""
    assert cap.err.startswith(f"sea-design {argv[0]}: ")
    if argv[0] != "sweep":  # sweep has no --json
        assert main([*argv, "--json"]) == 2
        cap = capsys.readouterr()
        obj = json.loads(cap.out)
        assert obj["exit_code"] == 2 and obj["field"] == field and obj["error"]
    assert list(tmp_path.iterdir()) == []  # refused before anything was computed or written


def test_implemented_alpha_map_size_guard(tmp_path, monkeypatch, capsys):
    from sea_design.sweeps.engine import sweep_spec

    axes = (np.geomspace(0.1, 10, 25), np.linspace(20, 50, 31), np.linspace(0.7, 1.5, 50))
    sweep_spec(*axes, 10.0)  # corrected: 38750 points are nothing
    with pytest.raises(TooLarge, match="tuned on the implemented loop"):
        sweep_spec(*axes, 10.0, method="implemented", rate_hz=1000.0)
    if (os.cpu_count() or 1) >= 2:  # two processes halve the estimate (~1.1 h -> 32 min)
        sweep_spec(*axes, 10.0, method="implemented", rate_hz=1000.0, workers=2)
    monkeypatch.chdir(tmp_path)
    argv = ["sweep", *IMPL, "--jm-bm", "0.1:10:25", "--wd", "20:50:31", "--zd", "0.7:1.5:50"]
    assert main(argv) == 2
    assert "--allow-large" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# --- maps ---------------------------------------------------------------------------------


def _attrs(path) -> tuple[dict, dict]:
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return dict(ds.attrs), {k: ds[k].values.copy() for k in ds.data_vars}


def test_alpha_map_records_the_gains(tmp_path, capsys):
    grid = ["--jm-bm", "0.5", "--wd", "30", "--zd", "1", "--no-plot"]
    assert main(["sweep", *grid, "-o", str(tmp_path / "c.nc")]) == 0
    assert main(["sweep", *grid, *IMPL, "-o", str(tmp_path / "i.nc")]) == 0
    out = capsys.readouterr().out
    assert "gains: corrected" in out and "gains: implemented" in out and "1000 Hz" in out
    ac, vc = _attrs(tmp_path / "c.nc")
    ai, vi = _attrs(tmp_path / "i.nc")
    assert ac["gains_method"] == "corrected"
    assert ai["gains_method"] == "implemented"
    assert ai["gains_rate_hz"] == 1000.0 and ai["gains_ti"] == 1e-3 and ai["gains_to"] == 2e-3
    assert "gains_d_filter" in ai and "gains_alpha" in ai
    # jm_bm = 0.5 s is Table I: the map's gains are the ones design deploys
    di = sd.tune_pd(TABLE_I, 30.0, 1.0, method="implemented", rate_hz=1000.0, q=Q10)
    assert float(vi["kp"].ravel()[0]) == pytest.approx(di.kp, rel=TOL.double_rel)
    assert float(vi["kd"].ravel()[0]) == pytest.approx(di.kd, rel=TOL.double_rel)
    # alpha_max of the map: eq. (28) on the gains, as design_export certifies them
    a_i = float(vi["alpha_max"].ravel()[0])
    g = PDGains(di.kp, di.kd)
    assert _min_re(DELAY_FREE, g, a_i) >= -1e-9 and _min_re(DELAY_FREE, g, a_i + 0.005) < 0
    assert float(vi["alpha_tuned"].ravel()[0]) == pytest.approx(di.alpha, rel=TOL.double_rel)
    assert float(vc["alpha_max"].ravel()[0]) == pytest.approx(0.6485, abs=1e-4)
    assert a_i > float(vc["alpha_max"].ravel()[0]) + 0.05


def test_every_map_records_its_gains_method(tmp_path):
    from sea_design.sweeps import implemented_map, sampled_map, sweep, write_dataset

    maps = {
        "alpha": (sweep([0.5], [30.0], [1.0], 10.0), "corrected"),
        "robust": (sweep([0.5], [30.0], [1.0], 10.0, uncertainty=(0.1, 0.1)), "corrected"),
        "implemented": (implemented_map([1000.0], [3e-3], [30.0], [1.0]), "corrected"),
        "implemented-tuned": (
            implemented_map([1000.0], [3e-3], [30.0], [1.0], tune=True),
            "implemented",
        ),
        "alpha-implemented": (sampled_map([0.5], [30.0], [1.0], metric="alpha-max"), "corrected"),
        "alpha-implemented, implemented gains": (
            sampled_map([0.5], [30.0], [1.0], metric="alpha-max", method="implemented"),
            "implemented",
        ),
        "env-damping, implemented gains": (
            sampled_map([0.5], [30.0], [1.0], method="implemented"),
            "implemented",
        ),
    }
    for name, (ds, method) in maps.items():
        path = tmp_path / f"{name}.nc"
        write_dataset(ds, path)
        attrs, _ = _attrs(path)
        assert attrs["gains_method"] == method, name
        if method == "implemented":
            assert "gains_rate_hz" in attrs and "gains_alpha" in attrs, name
    # the tuned implemented map and the implemented sampled map hold the deployed gains
    act = sd.Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, 1e-3, 2e-3, None)
    di = sd.tune_pd(act, 30.0, 1.0, method="implemented", rate_hz=1000.0, q=Q10)
    # (the implemented map splits its 3 ms delay as 1/3: T_i within an ulp of 1 ms)
    kp = float(maps["implemented-tuned"][0]["implemented_kp"].values.ravel()[0])
    assert kp == pytest.approx(di.kp, rel=TOL.nlp_rel)
    for name in ("alpha-implemented, implemented gains", "env-damping, implemented gains"):
        kp = float(maps[name][0]["kp"].values.ravel()[0])
        assert kp == pytest.approx(di.kp, rel=TOL.double_rel), name
    kp = float(maps["alpha-implemented"][0]["kp"].values.ravel()[0])
    assert kp == pytest.approx(sd.tune_pd(DELAY_FREE, 30.0, 1.0).kp, rel=TOL.double_rel)


def test_implemented_map_method_flag_is_tune(tmp_path, capsys):
    argv = ["sweep", "--map", "implemented", "--rate", "1000", "--delay-ms", "3"]
    argv += ["--wd", "30", "--zd", "1"]
    assert main([*argv, "--method", "implemented", "-o", str(tmp_path / "m.nc")]) == 0
    out = capsys.readouterr().out
    assert "gains: implemented" in out and "gains: corrected" in out
    attrs, values = _attrs(tmp_path / "m.nc")
    assert attrs["gains_method"] == "implemented" and attrs["tuned"] == 1
    act = sd.Actuator(TABLE_I.jm, TABLE_I.bm, TABLE_I.k, 1e-3, 2e-3, None)
    di = sd.tune_pd(act, 30.0, 1.0, method="implemented", rate_hz=1000.0, q=Q10)
    assert float(values["implemented_kp"].ravel()[0]) == pytest.approx(di.kp, rel=TOL.nlp_rel)
