"""Benchmark (issue 14): identification of a 10 s, 1 kHz record, against the 5 s budget.

The records come from the virtual bench's exact ZOH plant (scipy.linalg.expm,
:func:`sea_design.bench.simulation.discretize_plant`) with a 3-sample delay and
white noise — not from the fitter's own model — so the table also shows the
estimation error; "evals" counts every model evaluation (start values, the
solver, the covariance Jacobian). Each case is timed ``--repeat`` times (median, wall clock,
data generation and CSV reading excluded), side by side with the budget.

Run: ``python benchmarks/bench_identify.py [--seconds 10] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from sea_design.bench.simulation import discretize_plant
from sea_design.estimation import FrequencyRecord, TimeSeriesRecord, identify_actuator
from sea_design.model.actuator import Actuator

BUDGET_S = 5.0
RATE = 1000.0
DELAY_SAMPLES = 3


def bench_record(act: Actuator, seconds: float, seed: int = 0):
    """t, u, tau_k, theta_m of a locked-output chirp + steps record on the exact ZOH plant."""
    rng = np.random.default_rng(seed)
    n = int(seconds * RATE)
    t = np.arange(n) / RATE
    chirp = np.sin(2 * np.pi * (0.3 * t + (40.0 - 0.3) / (2 * t[-1]) * t**2))
    steps = np.repeat(rng.choice([-1.0, 1.0], size=n // 50 + 1), 50)[:n]
    u = 20.0 * chirp + 5.0 * steps
    plant = discretize_plant(act, RATE)
    x = plant.x0.copy()
    phi = np.zeros(n)
    for i in range(n):  # state (deflection, motor velocity) at t_i, input held over the sample
        phi[i] = x[0]
        x = plant.ad @ x + plant.bd * u[i]
    tau = act.k * phi
    # the controller reads the torque DELAY_SAMPLES later than the command it issues
    tau_read = np.concatenate([np.zeros(DELAY_SAMPLES), tau[:-DELAY_SAMPLES]])
    theta = tau_read / act.k
    noise = 0.01 * np.std(tau)
    tau_read = tau_read + noise * rng.standard_normal(n)
    theta = theta + noise / act.k * rng.standard_normal(n)
    return t, u, tau_read, theta


def timed(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--repeat", type=int, default=3)
    a = p.parse_args()
    act = Actuator.symbitron(delays=False)
    truth = {"jm": act.jm, "bm": act.bm, "k": act.k, "delay": DELAY_SAMPLES / RATE}
    t, u, tau, theta = bench_record(act, a.seconds)
    freq = np.geomspace(0.5, 150.0, 40)
    from sea_design.estimation import open_loop_response

    h = open_loop_response(act.jm, act.bm, act.k, truth["delay"], 2 * np.pi * freq, RATE)
    rng = np.random.default_rng(1)
    h = h * np.exp(0.01 * (rng.standard_normal(freq.size) + 1j * rng.standard_normal(freq.size)))
    cases = {
        f"time series {a.seconds:g} s, tau_k + theta_m (4 parameters)": lambda: identify_actuator(
            TimeSeriesRecord(t, u, tau, theta)
        ),
        f"time series {a.seconds:g} s, tau_k, known k (3 parameters)": lambda: identify_actuator(
            TimeSeriesRecord(t, u, tau), k=act.k
        ),
        "frequency response, 40 points (1 % noise), known k": lambda: identify_actuator(
            FrequencyRecord(freq, h), k=act.k, rate_hz=RATE
        ),
    }
    print(
        f"identification benchmark: {int(a.seconds * RATE)} samples at {RATE:g} Hz, "
        f"median of {a.repeat}; baseline = issue 14 budget {BUDGET_S:g} s"
    )
    head = f"{'case':<56} {'time s':>8} {'budget s':>9} {'x budget':>9} {'evals':>6}  errors"
    print(head)
    print("-" * len(head))
    for name, fn in cases.items():
        dt, r = timed(fn, a.repeat)
        errs = []
        for q in ("jm", "bm", "k", "delay"):
            if q in r.fixed:
                continue
            e = r.estimate[q] - truth[q]
            errs.append(
                f"{q} {1e3 * e:+.2g} ms" if q == "delay" else f"{q} {100 * e / truth[q]:+.2g}%"
            )
        print(
            f"{name:<56} {dt:>8.3f} {BUDGET_S:>9.1f} {dt / BUDGET_S:>9.3f} "
            f"{r.details['model_evaluations']:>6}  {', '.join(errs)}"
        )


if __name__ == "__main__":
    main()
