"""The 19 feasible Table I conditions of Fig. 9 at 1 kHz with the measured delays (issue 12).

For each (ω_d, ζ_d) the paper's corrected gains and the implemented ones are
measured twice, independently of the tuner:

* on the virtual bench (:mod:`sea_design.bench`: exact ZOH plant by expm,
  the exported controller, stepped sines fitted by ``identify``): the −3 dB
  crossing by bisection over single stepped sines, the peak by a
  golden-section search over them;
* by the reference of these tests (``reference_models.simulate_locked_rk4``:
  RK4 on eq. 1, impulse response, DTFT).

Run ``python tests/test_implemented_bench.py --write docs/implemented_tuning.md``
to regenerate the tables of the docs (a few minutes: the bench is a
sample-by-sample simulation).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
from reference_models import impulse_metrics, simulate_locked_rk4
from tolerances import TOL

import sea_design as sd
from sea_design.bench.identify import identify_torque_transfer
from sea_design.discrete import DiscreteController, discretize
from sea_design.model.gains import DobFilter, PDGains
from sea_design.tuning import target_peak_db

TABLE_I = sd.Actuator.symbitron()  # T_i = 1 ms, T_o = 2 ms
RATE = 1000.0
Q = DobFilter(10.0)
CONDITIONS = [
    (w, z)
    for w in (20.0, 30.0, 40.0, 50.0)
    for z in (0.7, 0.9, 1.1, 1.3, 1.5)
    if (w, z) != (20.0, 1.5)
]
_LEVEL = 1.0 / math.sqrt(2.0)


def bench_metrics(design, act=TABLE_I) -> tuple[float, float]:
    """Bandwidth (Hz) and peak (dB) of a design by stepped sines on the virtual bench.

    Each sine of 0.1 N·m (small enough that the command never reaches the
    torque limit, checked: the loop's linear response, not the paper's
    amplitudes, which saturate the motor near the sharp peaks of the paper's
    gains) runs for max(20 periods, 1 s) from rest (the first period and the
    last quarter dropped by ``identify``). Coarse: 36 log-spaced frequencies
    from 2 Hz to 0.3 rate; the first −3 dB crossing (re 0 dB: T(1) = 1 with
    C_ff = 1) by 14 bisection steps of single sines; the peak by 16
    golden-section steps around the largest coarse sine.
    """
    ctl = DiscreteController(design)
    rate = design.rate_hz
    gains = PDGains(design.kp, design.kd)

    def mag(f: float) -> float:
        r = identify_torque_transfer(
            act,
            gains,
            design.alpha,
            Q,
            rate_hz=rate,
            frequencies_hz=[f],
            amplitudes=[0.1],
            periods=max(20.0, math.ceil(f)),
            controller=ctl,
        )
        assert r.meta["max_saturation_fraction"] == 0.0
        return float(abs(r.response[0]))

    f = np.geomspace(2.0, 0.3 * rate, 36)  # >= 3 samples per period for the phasor fit
    m = np.array([mag(x) for x in f])
    below = np.flatnonzero(m < _LEVEL)
    if below.size == 0 or below[0] == 0:
        bw = math.nan
    else:
        lo, hi = f[below[0] - 1], f[below[0]]
        for _ in range(14):
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if mag(mid) >= _LEVEL else (lo, mid)
        bw = math.sqrt(lo * hi)
    j = int(np.argmax(m))
    a, b = f[max(j - 1, 0)], f[min(j + 1, f.size - 1)]
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    mc, md = mag(c), mag(d)
    best = max(m[j], mc, md)
    for _ in range(16):
        if mc > md:
            b, d, md = d, c, mc
            c = b - g * (b - a)
            mc = mag(c)
        else:
            a, c, mc = c, d, md
            d = a + g * (b - a)
            md = mag(d)
        best = max(best, mc, md)
    return bw, 20.0 * math.log10(best)


def reference_metrics(design, act=TABLE_I) -> tuple[float, float]:
    """Bandwidth (Hz) and peak (dB) by the RK4 simulation of these tests (impulse, DTFT)."""
    n = int(4.0 * design.rate_hz)
    imp = np.zeros(n)
    imp[0] = 1.0
    tk, _ = simulate_locked_rk4(act, DiscreteController(design), imp, design.rate_hz, 10)
    return impulse_metrics(tk, design.rate_hz)


@dataclass
class Row:
    wd: float
    zd: float
    target_db: float
    paper: dict[str, Any] = field(default_factory=dict)
    implemented: dict[str, Any] = field(default_factory=dict)


def _measure(design, bench: bool) -> dict[str, float]:
    out = {}
    out["ref_bw"], out["ref_peak"] = reference_metrics(design)
    if bench:
        out["bench_bw"], out["bench_peak"] = bench_metrics(design)
    return out


def condition_row(wd: float, zd: float, alpha: float | str, bench: bool) -> Row:
    """Both methods at one condition; α "max": each its own certified α_max (fixed point)."""
    row = Row(wd, zd, target_peak_db(TABLE_I, wd, zd))
    paper = sd.tune_pd(TABLE_I, wd, zd)
    a_p = (
        sd.alpha_max(TABLE_I.without_delays(), paper, Q.cutoff_hz).alpha
        if alpha == "max"
        else float(alpha)
    )
    dp = discretize(TABLE_I, PDGains(paper.kp, paper.kd), a_p, Q, RATE)
    row.paper = {"kp": paper.kp, "kd": paper.kd, "alpha": a_p, **_measure(dp, bench)}
    try:
        pd = sd.tune_pd(TABLE_I, wd, zd, method="implemented", rate_hz=RATE, alpha=alpha, q=Q)
    except sd.InfeasibleDesign as exc:
        row.implemented = {
            "feasible": False,
            "constraint": exc.constraint,
            "reason": str(exc),
            **exc.details,
        }
        return row
    di = discretize(TABLE_I, pd, pd.alpha, Q, RATE)
    row.implemented = {
        "feasible": True,
        "kp": pd.kp,
        "kd": pd.kd,
        "alpha": pd.alpha,
        "model_bw": pd.bandwidth_hz_achieved,
        "model_peak": pd.peak_db_achieved,
        **_measure(di, bench),
    }
    return row


def check_row(r: Row, bench: bool) -> None:
    im = r.implemented
    if not im["feasible"]:
        assert im["constraint"] == "peak", im["reason"]
        assert "lowest peak reachable" in im["reason"]
        assert im["lowest_peak_db"] > r.target_db
        return
    assert im["ref_bw"] == pytest.approx(r.wd, rel=TOL.implemented_reference_rel)
    assert im["ref_peak"] == pytest.approx(r.target_db, abs=TOL.implemented_reference_db_abs)
    if bench:
        assert im["bench_bw"] == pytest.approx(r.wd, rel=TOL.implemented_bandwidth_rel)
        assert im["bench_peak"] == pytest.approx(r.target_db, abs=TOL.implemented_peak_db_abs)
    # the paper's gains miss: far above the demand on the loop that runs
    assert r.paper["ref_bw"] > 1.3 * r.wd


@pytest.mark.parametrize(
    "wd, zd",  # the fast tier keeps one condition
    [c if c == (30.0, 0.9) else pytest.param(*c, marks=pytest.mark.slow) for c in CONDITIONS],
)
def test_condition_on_the_reference(wd, zd):
    """All 19 conditions (design default: α = the certified fixed point) on the reference."""
    check_row(condition_row(wd, zd, "max", bench=False), bench=False)


@pytest.mark.slow
@pytest.mark.parametrize("wd, zd", [(30.0, 0.9)])
def test_condition_on_the_bench(wd, zd):
    check_row(condition_row(wd, zd, "max", bench=True), bench=True)


# -- the tables of docs/implemented_tuning.md ------------------------------------------------


def _f(x: float, fmt: str) -> str:
    return "–" if x is None or not math.isfinite(x) else format(x, fmt)


def table(rows: list[Row], alpha: float | str) -> str:
    bench = "bench_bw" in rows[0].paper
    b_p = " paper bench: bw Hz, peak dB |" if bench else ""
    b_i = " implemented bench: bw Hz, peak dB |" if bench else ""
    head = (
        f"| ω_d Hz | ζ_d | target peak dB | paper K_P / K_D / α |{b_p} paper ref: bw Hz, peak dB "
        f"| implemented K_P / K_D / α |{b_i} implemented ref: bw Hz, peak dB |\n"
        "|---:|---:|---:|---|"
        + ("---|" if bench else "")
        + "---|---|"
        + ("---|" if bench else "")
        + "---|\n"
    )
    lines = []
    for r in rows:
        p, im = r.paper, r.implemented
        cells = [
            f"{r.wd:g}",
            f"{r.zd:g}",
            f"{r.target_db:+.3f}",
            f"{p['kp']:.4g} / {p['kd']:.4g} / {p['alpha']:.3f}",
        ]
        if bench:
            cells.append(f"{_f(p['bench_bw'], '.2f')}, {_f(p['bench_peak'], '+.2f')}")
        cells.append(f"{p['ref_bw']:.2f}, {p['ref_peak']:+.2f}")
        if im["feasible"]:
            cells.append(f"{im['kp']:.4g} / {im['kd']:.4g} / {im['alpha']:.3f}")
            if bench:
                cells.append(f"{_f(im['bench_bw'], '.3f')}, {_f(im['bench_peak'], '+.3f')}")
            cells.append(f"{im['ref_bw']:.4f}, {im['ref_peak']:+.4f}")
        else:
            binding = re.search(r"binding: ([^)]*)\)", im["reason"])
            cells.append(
                f"refused (α = {im['alpha']:.3f}): lowest reachable peak "
                f"{im['lowest_peak_db']:+.3f} dB, binding {binding.group(1) if binding else '?'}"
            )
            cells += ["–"] * (2 if bench else 1)
        lines.append("| " + " | ".join(cells) + " |")
    feas = [r for r in rows if r.implemented["feasible"]]
    note = (
        f"\n{len(feas)} of {len(rows)} conditions feasible with α = "
        f"{'the certified fixed point α = α_max(gains)' if alpha == 'max' else alpha}."
    )
    if feas:
        e_rbw = max(abs(r.implemented["ref_bw"] / r.wd - 1) for r in feas)
        e_rpk = max(abs(r.implemented["ref_peak"] - r.target_db) for r in feas)
        note += (
            f" Largest deviation of the implemented gains from the demand: reference "
            f"{e_rbw:.1e} relative bandwidth, {e_rpk:.1e} dB peak"
        )
        if bench:
            e_bw = max(abs(r.implemented["bench_bw"] / r.wd - 1) for r in feas) * 100
            e_pk = max(abs(r.implemented["bench_peak"] - r.target_db) for r in feas)
            note += f"; bench {e_bw:.2f} % bandwidth, {e_pk:.3f} dB peak"
        note += "."
    return head + "\n".join(lines) + note + "\n"


def _write(path: str, key: str, text: str) -> None:
    begin, end = f"<!-- table:{key}:begin -->", f"<!-- table:{key}:end -->"
    doc = open(path, encoding="utf-8").read()
    i, j = doc.index(begin) + len(begin), doc.index(end)
    open(path, "w", encoding="utf-8").write(doc[:i] + "\n" + text + doc[j:])


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--alpha", nargs="+", default=["max", "0.7", "0"], help="tables to make")
    p.add_argument("--no-bench", action="store_true", help="reference only (fast)")
    p.add_argument("--write", default=None, help="docs file with <!-- table:KEY:... --> markers")
    a = p.parse_args(argv)
    for al in a.alpha:
        alpha: float | str = al if al == "max" else float(al)
        t0 = time.perf_counter()
        rows = [condition_row(w, z, alpha, bench=not a.no_bench) for w, z in CONDITIONS]
        text = table(rows, alpha)
        print(f"alpha = {al} ({time.perf_counter() - t0:.0f} s)\n{text}")
        if a.write:
            _write(a.write, f"alpha-{al}", text)


if __name__ == "__main__":  # pragma: no cover
    main()
