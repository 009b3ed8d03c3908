"""Identification from closed-loop records of the exported controller (issue 23).

A record t, tau_d, tau_k of the controller of a design.json running on the
actuator is fitted through that controller (``identify --controller``). The
records here are simulated by :func:`simulate_closed_loop`, written in this
file with numpy/scipy only: eq. (1) with the output locked, propagated by the
matrix exponential of the continuous model over the sub-intervals where the
held, delayed command is constant (a fractional input delay T_i) and read
``to_samples`` whole samples late (an output delay kept apart from T_i, which
the fitter lumps into T_d); the controller is
:class:`sea_design.discrete.DiscreteController` stepped on the readings, with
the coefficients of a design.json written by ``sea-design export-c``. Nothing
of the fitter's model code (``zoh_plant``, ``controller_state_space``, the
closed-loop simulation) is used. The simulator itself is checked against the
closed-form step response of eq. (1).

Measurement noise is in the reading the controller uses (fed back: the
default ``loop_noise="sensor"``) or only in the log (``loop_noise="output"``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from identification_reference import excitation
from scipy.linalg import expm
from tolerances import TOL

from sea_design.cli import main
from sea_design.discrete.controller import DiscreteController
from sea_design.errors import BoxRefused, InvalidData
from sea_design.estimation import TimeSeriesRecord, identify_actuator, load_controller_design
from sea_design.model.actuator_file import read_actuator_file

RATE = 1000.0
PLANT = ("jm", "bm", "k", "delay")
LIMIT = {
    "jm": TOL.identify_jm_k_rel,
    "k": TOL.identify_jm_k_rel,
    "bm": TOL.identify_bm_rel,
    "delay": TOL.identify_delay_abs,
}
N_SAMPLES = 4000  # 4 s at 1 kHz
AMPLITUDE = 3.0  # N*m of demand: the command reaches tau_max = 225 N*m in a few records
NOISE = 0.05  # N*m, about 2 % of the torque's RMS
# Output error of the loop simulated from tau_d determines b_m weakly (the PD's k K_D
# dwarfs it: standard errors 3-5 % on these records, against 0.1-0.5 % from the
# one-step prediction error): its limit is 3 x the open-loop study's 5 %.
OUTPUT_ERROR_LIMIT = {**LIMIT, "bm": 3 * TOL.identify_bm_rel}


def _error(name: str, est: float, true: float) -> float:
    return abs(est - true) if name == "delay" else abs(est / true - 1.0)


# ---------------------------------------------------------------------------
# the independent simulator
# ---------------------------------------------------------------------------
def _flow(jm: float, bm: float, k: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Phi, Gamma) of x = (deflection, motor velocity) over dt for a constant torque."""
    m = np.zeros((3, 3))
    m[:2, :2] = [[0.0, 1.0], [-k / jm, -bm / jm]]
    m[1, 2] = 1.0 / jm
    e = expm(m * dt)
    return e[:2, :2], e[:2, 2]


def simulate_closed_loop(
    controller,
    truth: dict,
    tau_d: np.ndarray,
    rng: np.random.Generator,
    *,
    noise_std: float = NOISE,
    noise_in_loop: bool = True,
    sensor_offset: float = 0.0,
) -> dict[str, np.ndarray]:
    """The controller on the plant of ``truth`` (jm, bm, k, ti [s], to_samples), from rest.

    At sample n the controller reads y[n] = k phi((n - to_samples) T) + offset
    (+ noise when ``noise_in_loop``) and issues u[n] = step(tau_d[n], y[n]); the
    drive holds u[n] over [nT, (n+1)T) and the motor sees it T_i later. The
    log has tau_k[n] = k phi(...) + offset + noise either way, and
    theta_m[n] = phi(...) + noise / k.
    """
    jm, bm, k = truth["jm"], truth["bm"], truth["k"]
    whole = math.floor(truth["ti"] * RATE + 1e-12)
    frac = truth["ti"] * RATE - whole
    frac = 0.0 if frac < 1e-12 else frac
    first, rest = _flow(jm, bm, k, frac / RATE), _flow(jm, bm, k, (1.0 - frac) / RATE)
    n = tau_d.size
    e = rng.normal(0.0, noise_std, n)
    e_theta = rng.normal(0.0, noise_std / k, n)
    phi = np.zeros(n)
    y_log, theta, u = np.zeros(n), np.zeros(n), np.zeros(n)
    x = np.zeros(2)
    controller.reset()
    for i in range(n):
        phi[i] = x[0]
        j = i - truth["to_samples"]
        read = phi[j] if j >= 0 else 0.0
        clean = k * read + sensor_offset
        y_log[i] = clean + e[i]
        theta[i] = read + e_theta[i]
        u[i] = controller.step(float(tau_d[i]), float(y_log[i] if noise_in_loop else clean))
        # over [iT, (i+1)T) the motor sees u[i - whole - 1] for frac T, then u[i - whole]
        before = u[i - whole - 1] if i - whole - 1 >= 0 else 0.0
        after = u[i - whole] if i - whole >= 0 else 0.0
        if frac > 0.0:
            x = first[0] @ x + first[1] * before
        x = rest[0] @ x + rest[1] * after
    return {"tau_k": y_log, "theta_m": theta, "u": u}


class _Constant:
    """A stand-in controller that commands a constant torque (for the simulator's check)."""

    def __init__(self, value: float) -> None:
        self.value = value

    def reset(self) -> None:
        pass

    def step(self, tau_d: float, y: float) -> float:
        return self.value


def test_the_simulator_matches_the_closed_form_step_response():
    truth = {"jm": 0.9, "bm": 2.3, "k": 1400.0, "ti": 1.37e-3, "to_samples": 2}
    n = 600
    out = simulate_closed_loop(
        _Constant(1.0), truth, np.zeros(n), np.random.default_rng(0), noise_std=0.0
    )
    # tau_k(t) = 1 - e^{-z w t}(cos w_d t + z/sqrt(1-z^2) sin w_d t) for t >= 0, t from T_i
    wn = math.sqrt(truth["k"] / truth["jm"])
    z = truth["bm"] / (2.0 * math.sqrt(truth["jm"] * truth["k"]))
    wd = wn * math.sqrt(1.0 - z * z)
    t = np.arange(n) / RATE - truth["to_samples"] / RATE - truth["ti"]
    ref = np.where(
        t >= 0,
        1.0 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)),
        0.0,
    )
    assert np.max(np.abs(out["tau_k"] - ref)) <= TOL.identify_reference_rel


# ---------------------------------------------------------------------------
# the controller of a design.json written by export-c
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    """design.json of ``sea-design export-c --wd 30 --zd 1 --wq 10 --rate 1000`` (Table I)."""
    out = tmp_path_factory.mktemp("export") / "knee_c"
    code = main(
        ["export-c", "--wd", "30", "--zd", "1", "--wq", "10", "--rate", "1000"]
        + ["--name", "knee", "-o", str(out)]
    )
    assert code == 0
    return out / "design.json"


@pytest.fixture(scope="module")
def design(exported):
    return load_controller_design(exported)


def _truth(rng: np.random.Generator) -> dict:
    """A plant near the design's (Table I): j_m, b_m, k within -20..+30 %, T_i, T_o apart."""
    t = {
        "jm": float(rng.uniform(0.8, 1.25)),
        "bm": float(rng.uniform(1.4, 2.6)),
        "k": float(rng.uniform(1300.0, 1800.0)),
        "ti": float(rng.uniform(0.5e-3, 2.5e-3)),
        "to_samples": int(rng.integers(0, 3)),
    }
    t["delay"] = t["ti"] + t["to_samples"] / RATE
    return t


def _record(design, seed: int, *, noise_in_loop: bool = True, theta: bool = False, amp=AMPLITUDE):
    rng = np.random.default_rng(seed)
    truth = _truth(rng)
    kind = ("chirp", "multisine")[seed % 2]
    tau_d = amp * excitation(kind, N_SAMPLES, RATE, rng)
    sim = simulate_closed_loop(
        DiscreteController(design),
        truth,
        tau_d,
        rng,
        noise_in_loop=noise_in_loop,
        sensor_offset=float(rng.uniform(-0.3, 0.3)),
    )
    rec = TimeSeriesRecord(
        np.arange(N_SAMPLES) / RATE,
        None,
        sim["tau_k"],
        sim["theta_m"] if theta else None,
        tau_d=tau_d,
    )
    return truth, rec, sim


def _study(design, seeds, *, loop_noise: str, noise_in_loop: bool, amp: float = AMPLITUDE):
    """Fit each record; return the per-parameter max error and interval/box coverage counts.

    Output error (the linear loop simulated from tau_d) leaves out the records whose
    command reached the limit (the fit refuses them: test_a_saturating_record); the
    prediction error fits them with the clipped command.
    """
    worst = dict.fromkeys(PLANT, 0.0)
    rel_se: dict[str, list[float]] = {p: [] for p in PLANT}
    covered = dict.fromkeys(PLANT, 0)
    box_all = 0
    whites = 0
    for s in seeds:
        theta = s % 2 == 1  # half the records carry theta_m (k fitted), half give k
        truth, rec, sim = _record(design, s, noise_in_loop=noise_in_loop, theta=theta, amp=amp)
        if loop_noise == "output" and np.max(np.abs(sim["u"])) >= design.tau_max:
            continue
        fit = identify_actuator(
            rec, k=None if theta else truth["k"], controller=design, loop_noise=loop_noise
        )
        assert fit.kind == "closed-loop time series"
        whites += fit.white
        inside = True
        for p in PLANT:
            worst[p] = max(worst[p], _error(p, fit.estimate[p], truth[p]))
            if p not in fit.fixed:
                rel_se[p].append(fit.std_error[p] / (1.0 if p == "delay" else truth[p]))
            lo, hi = fit.intervals[p]
            covered[p] += lo <= truth[p] <= hi
            blo, bhi = fit.box[p]
            inside &= blo <= truth[p] <= bhi
        box_all += inside
    print(
        f"{loop_noise}, {len(rel_se['jm'])} records: max error {worst}, intervals covering "
        f"{covered}, box {box_all}, white {whites}, median (relative) std error "
        f"{ {p: float(np.median(v)) for p, v in rel_se.items()} }"
    )
    return worst, covered, box_all, whites, len(rel_se["jm"])  # j_m is always fitted


# ---------------------------------------------------------------------------
# exact data: the fitter's closed loop is the simulator's; the fit reproduces the truth
# ---------------------------------------------------------------------------
def test_the_closed_loop_prediction_matches_the_simulator(design):
    from sea_design.estimation import ClosedLoopModel, controller_command

    rng = np.random.default_rng(4)
    truth = _truth(rng)
    tau_d = AMPLITUDE * excitation("multisine", 3000, RATE, rng)
    sim = simulate_closed_loop(DiscreteController(design), truth, tau_d, rng, noise_std=0.0)
    assert np.max(np.abs(sim["u"])) < design.tau_max  # linear: the output-error model holds
    y, _, u = ClosedLoopModel(design).time_response(
        truth["jm"], truth["bm"], truth["k"], truth["delay"], tau_d
    )
    peak = np.max(np.abs(sim["tau_k"]))
    assert np.max(np.abs(y - sim["tau_k"])) <= TOL.identify_reference_rel * peak
    assert np.max(np.abs(u - sim["u"])) <= TOL.identify_reference_rel * np.max(np.abs(u))
    assert np.array_equal(controller_command(design, tau_d, sim["tau_k"]), sim["u"])


# ---------------------------------------------------------------------------
# exact data: the fit reproduces the truth
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("loop_noise", ["sensor", "output"])
def test_noise_free_records_give_the_truth(design, loop_noise):
    rng = np.random.default_rng(3)
    truth = _truth(rng)
    tau_d = AMPLITUDE * excitation("chirp", 2000, RATE, rng)
    sim = simulate_closed_loop(DiscreteController(design), truth, tau_d, rng, noise_std=0.0)
    rec = TimeSeriesRecord(np.arange(2000) / RATE, None, sim["tau_k"], tau_d=tau_d)
    fit = identify_actuator(rec, k=truth["k"], controller=design, loop_noise=loop_noise)
    for p in ("jm", "bm"):
        assert fit.estimate[p] == pytest.approx(truth[p], rel=TOL.identify_reference_rel), p
    assert fit.estimate["delay"] == pytest.approx(truth["delay"], abs=1e-9 / RATE)


# ---------------------------------------------------------------------------
# noisy records: estimates and intervals
# ---------------------------------------------------------------------------
def test_records_with_the_noise_fed_back(design):
    """8 records (sensor noise, fed back): the limits of the 100-record study and coverage."""
    seeds = range(8)
    worst, covered, box_all, whites, fitted = _study(
        design, seeds, loop_noise="sensor", noise_in_loop=True
    )
    assert fitted == len(seeds)
    for p in PLANT:
        assert worst[p] <= LIMIT[p], (p, worst[p])
        assert covered[p] >= 6, (p, covered[p])  # of 8 (expected 7.6)
    assert box_all >= 7  # simultaneous box: >= 95 % each, expected >= 7.6 of 8
    assert whites >= 7  # the prediction error is white (1 % test: expected 7.9 of 8)


@pytest.mark.slow
def test_forty_records_with_the_noise_fed_back(design):
    """40 records: 95 % intervals cover the truth in >= 85 % (34 of 40) per parameter."""
    seeds = range(100, 140)
    worst, covered, box_all, whites, fitted = _study(
        design, seeds, loop_noise="sensor", noise_in_loop=True
    )
    assert fitted == len(seeds)
    for p in PLANT:
        assert worst[p] <= LIMIT[p], (p, worst[p])
        assert covered[p] >= 34, (p, covered[p])
    assert box_all >= 34
    assert whites >= 37


def test_records_with_the_noise_in_the_log_only(design):
    """4 records (noise not fed back) fitted as output error of the loop simulated from tau_d."""
    worst, covered, box_all, whites, fitted = _study(
        design, range(20, 24), loop_noise="output", noise_in_loop=False, amp=2.0
    )
    assert fitted == 4
    for p in PLANT:
        assert worst[p] <= OUTPUT_ERROR_LIMIT[p], (p, worst[p])
        assert covered[p] >= 3, (p, covered[p])  # of 4
    assert box_all >= 3
    assert whites >= 3


@pytest.mark.slow
def test_twenty_records_with_the_noise_in_the_log_only(design):
    """20 records at 2 N*m of demand, noise in the log only; the 2 whose command reached the
    limit are left out: 95 % intervals cover the truth in >= 15 of the 18."""
    worst, covered, box_all, whites, fitted = _study(
        design, range(200, 220), loop_noise="output", noise_in_loop=False, amp=2.0
    )
    assert fitted == 18
    for p in PLANT:
        assert worst[p] <= OUTPUT_ERROR_LIMIT[p], (p, worst[p])
        assert covered[p] >= 15, (p, covered[p])
    assert box_all >= 15
    assert whites >= 16


def test_fed_back_noise_colours_the_output_error_and_its_box_is_refused(design):
    """The loop filters fed-back noise by its sensitivity: output error is coloured, the
    one-step prediction error is not."""
    truth, rec, _ = _record(design, 5, noise_in_loop=True)
    oe = identify_actuator(rec, k=truth["k"], controller=design, loop_noise="output")
    print("fed-back noise fitted as output error: Ljung-Box p =", oe.whiteness_p)
    assert oe.whiteness_p < oe.whiteness_threshold
    assert oe.covariance_method == "newey-west"
    with pytest.raises(BoxRefused):
        oe.uncertainty()
    pe = identify_actuator(rec, k=truth["k"], controller=design)
    assert pe.details["loop_noise"] == "sensor"
    assert pe.white
    box = pe.uncertainty()
    assert all(box[p][0] <= truth[p] <= box[p][1] for p in PLANT)


def test_a_saturating_record(design):
    """The command at the limit: exact with the clipped command; refused as output error."""
    truth, rec, sim = _record(design, 6, amp=12.0)
    n_sat = int(np.count_nonzero(np.abs(sim["u"]) >= design.tau_max))
    assert n_sat > 20  # the record saturates
    fit = identify_actuator(rec, k=truth["k"], controller=design)
    assert fit.details["command_saturated_samples"] == n_sat
    assert any("torque limit" in note for note in fit.notes)
    for p in PLANT:
        assert _error(p, fit.estimate[p], truth[p]) <= LIMIT[p], p
    with pytest.raises(InvalidData, match="tau_max"):
        identify_actuator(rec, k=truth["k"], controller=design, loop_noise="output")


def test_a_recorded_u_checks_the_controller(design, tmp_path):
    """With u in the record: the command of design.json's controller matches it; the record of
    another controller (alpha 0.3, not design.json's) is noted."""
    from dataclasses import replace

    truth, rec, sim = _record(design, 7)
    with_u = replace(rec, u=sim["u"])
    fit = identify_actuator(with_u, k=truth["k"], controller=design)
    assert fit.details["command_mismatch"] <= 1e-12
    assert not any("differs" in note for note in fit.notes)
    other = design.__class__.from_dict({**design.to_dict(), "alpha": 0.3})
    rng = np.random.default_rng(8)
    sim2 = simulate_closed_loop(DiscreteController(other), truth, rec.tau_d, rng)
    rec2 = TimeSeriesRecord(rec.t, sim2["u"], sim2["tau_k"], tau_d=rec.tau_d)
    fit2 = identify_actuator(rec2, k=truth["k"], controller=design)
    assert fit2.details["command_mismatch"] > 0.01
    assert any("differs" in note for note in fit2.notes)


# ---------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------
def _csv(path: Path, header: str, columns) -> Path:
    rows = np.column_stack(columns)
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(x)) for x in r) for r in rows))
    return path


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_writes_the_actuator_file_of_a_closed_loop_record(design, exported, tmp_path, capsys):
    truth, rec, _ = _record(design, 9, theta=True)
    path = _csv(
        tmp_path / "cl.csv", "t,tau_d,tau_k,theta_m", [rec.t, rec.tau_d, rec.tau_k, rec.theta_m]
    )
    toml = tmp_path / "act.toml"
    code, out, err = _run(
        capsys, "identify", str(path), "--controller", str(exported), "-o", str(toml), "--json"
    )
    assert code == 0, err
    obj = json.loads(out)
    assert obj["kind"] == "closed-loop time series"
    assert obj["details"]["loop_noise"] == "sensor"
    api = identify_actuator(rec, controller=design)
    for p in PLANT:
        assert obj["estimate"][p] == pytest.approx(api.estimate[p], rel=1e-9)
    f = read_actuator_file(toml)
    assert f.uncertainty is not None
    for p in PLANT:
        lo, hi = f.uncertainty[p]
        assert lo <= truth[p] <= hi, p
    code, out, err = _run(capsys, "identify", str(path), "--controller", str(exported))
    assert code == 0, err
    assert "closed-loop time series" in out


def _one_line_exit_2(capsys, *args: str) -> str:
    code, _, err = _run(capsys, "identify", *args)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("sea-design identify: error:")
    return err


def test_cli_bad_closed_loop_inputs(design, exported, tmp_path, capsys):
    _, rec, sim = _record(design, 10)
    ok = _csv(tmp_path / "ok.csv", "t,tau_d,tau_k", [rec.t, rec.tau_d, rec.tau_k])
    # no tau_d (and no u): not a known format
    no_td = _csv(tmp_path / "no_td.csv", "t,tau_k", [rec.t, rec.tau_k])
    err = _one_line_exit_2(capsys, str(no_td), "--controller", str(exported), "--k", "1500")
    assert "tau_d" in err
    # a tau_d record without the controller that ran
    err = _one_line_exit_2(capsys, str(ok), "--k", "1500")
    assert "--controller" in err
    # the controller runs at 1000 Hz, the record is logged at 500 Hz
    slow = _csv(tmp_path / "slow.csv", "t,tau_d,tau_k", [2 * rec.t, rec.tau_d, rec.tau_k])
    err = _one_line_exit_2(capsys, str(slow), "--controller", str(exported), "--k", "1500")
    assert "1000 Hz" in err and "500 Hz" in err
    # an open-loop record with a controller: it needs tau_d
    ol = _csv(tmp_path / "ol.csv", "t,u,tau_k", [rec.t, sim["u"], rec.tau_k])
    err = _one_line_exit_2(capsys, str(ol), "--controller", str(exported), "--k", "1500")
    assert "tau_d" in err
    # --loop-noise applies to a closed-loop record only
    err = _one_line_exit_2(capsys, str(ol), "--k", "1500", "--loop-noise", "output")
    assert "loop_noise" in err
    # friction is an open-loop model
    err = _one_line_exit_2(
        capsys, str(ok), "--controller", str(exported), "--k", "1500", "--friction", "coulomb"
    )
    assert "friction" in err
