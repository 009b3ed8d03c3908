"""The design pipeline of ``sea-design design``, shared by the CLI and the notebooks.

For an actuator (default Table I with T_i = 1 ms, T_o = 2 ms) and demands
(default ω_d = 30 Hz, ζ_d = 1, ω_q = 10 Hz, 1 kHz), :func:`build_design`

1. tunes the PD, certifies α_max on the delay-free model (exact, all
   frequencies) and discretizes the controller — once, through
   :func:`sea_design.export.design_export`, so the simulated controller *is*
   the exported one;
2. if the actuator has delays, asks the delayed certificate (eq. 7 on the
   Nyquist band, with the controller's D filter);
3. simulates the 70 N·m locked-output step and the stepped-sine
   identification of τ_k/τ_d and of the apparent impedance;

and :func:`write_design` writes ``design.json``, the figures, the C export
(``c/``) and ``report.html`` (:mod:`sea_design.report`) into a folder.
Nothing is written by :func:`build_design`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._aliases import renamed_keywords
from ._json import dumps
from .errors import SeaDesignError
from .export.files import OutputExists
from .model.actuator import Actuator
from .model.gains import BUTTERWORTH_DAMPING, DobFilter, PDGains

__all__ = ["DesignRun", "build_design", "write_design", "check_design_dir", "MARKER", "Progress"]

#: ``design.json`` "tool" entry that marks a folder as ours (safe to overwrite).
MARKER = "sea-design design"

#: progress(step, of, what): called after each finished step.
Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class DesignRun:
    """Everything ``sea-design design`` computed (before writing).

    Attributes
    ----------
    summary : dict
        JSON-ready content of design.json.
    step, torque, impedance, impedance_ref : objects
        StepResponse and FrequencyResponse results (for the figures).
    models : dict
        Model curves (FrequencyResponse) for the figures.
    c_files : dict or None
        {file name: text} of the C export, None when skipped.
    actuator, q : Actuator, DobFilter
    notes : tuple of str
    """

    summary: dict
    step: Any
    torque: Any
    impedance: Any
    impedance_ref: Any
    models: dict
    c_files: dict | None
    actuator: Any = None
    q: Any = None
    notes: tuple[str, ...] = field(default_factory=tuple)


def _finite(x: float | None) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


@renamed_keywords(wd_hz="bandwidth_hz", zd="damping", wq_hz="q")
def build_design(
    actuator: Actuator,
    bandwidth_hz: float = 30.0,
    damping: float = 1.0,
    q: DobFilter | float | None = None,
    zq: float = BUTTERWORTH_DAMPING,
    *,
    rate_hz: float = 1000.0,
    alpha: float | None = None,
    d_filter_hz: float | None = None,
    method: str = "corrected",
    solver: str = "root",
    allow_nonpassive: bool = False,
    step_amplitude: float = 70.0,
    step_filter_hz: float = 20.0,
    periods: float = 10.0,
    progress: Progress | None = None,
    prefix: str = "sea_controller",
) -> DesignRun:
    """Run the whole design pipeline (see the module docstring); nothing is written.

    Parameters
    ----------
    actuator : Actuator
    bandwidth_hz, damping : float
        Demanded bandwidth (Hz) and damping ratio (0.1 names ``wd_hz``, ``zd``).
    q : DobFilter or float, optional
        The DOB filter, or its cutoff in Hz with damping ``zq`` (default 10 Hz
        Butterworth; 0.1 name ``wq_hz``).
    rate_hz, alpha, d_filter_hz, method, solver, allow_nonpassive
        As :func:`sea_design.export.design_export`.
    step_amplitude, step_filter_hz : float
        The locked-output step, N·m, and its low-pass corner, Hz.
    periods : float
        Periods per identification sine.
    progress : callable, optional
        ``progress(i, n, what)`` after each finished step.
    prefix : str
        C prefix of the exported symbols and files (one per joint of a robot).

    Raises
    ------
    SeaDesignError
        (``ValueError`` subclasses) on infeasible or refused demands.
    """
    from .bench.identify import (
        identify_impedance,
        identify_torque_transfer,
        impedance_frequencies,
        model_response,
        paper_torque_frequencies,
    )
    from .bench.simulation import step_response
    from .discrete import DiscreteController, discretize
    from .export import design_export, render_export
    from .passivity.certify import alpha_max

    say = progress or (lambda i, n, what: None)
    n = 6
    q_f = q if isinstance(q, DobFilter) else DobFilter(10.0 if q is None else q, zq)
    # each step is announced once it has succeeded, so that bad input (an
    # infeasible demand, a refused alpha) ends in a single line
    bundle = design_export(
        actuator,
        bandwidth_hz,
        damping,
        q_f,
        rate_hz=rate_hz,
        alpha=alpha,
        d_filter_hz=d_filter_hz,
        method=method,
        solver=solver,
        allow_nonpassive=allow_nonpassive,
    )
    pd, am, verdict, ddesign = bundle.pd, bundle.alpha_max, bundle.verdict, bundle.design
    chosen = ddesign.alpha
    c_files = render_export(bundle, prefix)
    say(1, n, f"tuned PD for {bandwidth_hz:g} Hz, zd={damping:g}")
    say(2, n, "certified alpha_max (delay-free, exact)")
    delayed: dict[str, Any] = {"status": "actuator has no delays"}
    if actuator.has_delays:
        # the delayed certificate (eq. 7 with T_i, T_o and the exported D filter)
        t0 = time.perf_counter()
        try:
            r = alpha_max(
                actuator,
                PDGains(pd.kp, pd.kd, ddesign.d_filter_tau),
                q_f.cutoff_hz,
                q_f.damping,
                sample_rate_hz=rate_hz,
            )
            delayed = {"status": "ok", **r.to_dict(), "seconds": time.perf_counter() - t0}
        except (SeaDesignError, ArithmeticError) as exc:  # reported, not fatal for the design
            delayed = {"status": f"failed: {type(exc).__name__}: {exc}"}
    say(3, n, "discretized and exported the controller; delayed certificate")
    ctrl = DiscreteController(ddesign)
    step = step_response(
        actuator,
        pd,
        chosen,
        q_f,
        rate_hz=rate_hz,
        amplitude=step_amplitude,
        filter_hz=step_filter_hz,
        controller=ctrl,
    )
    say(4, n, f"simulated the {step_amplitude:g} N*m step (locked output, saturation)")
    f_t = paper_torque_frequencies()
    torque = identify_torque_transfer(
        actuator,
        pd,
        chosen,
        q_f,
        rate_hz=rate_hz,
        frequencies_hz=f_t,
        periods=periods,
        controller=ctrl,
    )
    f_z = impedance_frequencies()
    imped = identify_impedance(
        actuator,
        pd,
        chosen,
        q_f,
        rate_hz=rate_hz,
        frequencies_hz=f_z,
        periods=periods,
        controller=ctrl,
    )
    ref = identify_impedance(
        actuator,
        pd,
        0.0,
        q_f,
        rate_hz=rate_hz,
        frequencies_hz=f_z,
        periods=periods,
        controller=DiscreteController(
            discretize(actuator, pd, 0.0, q_f, rate_hz, ddesign.d_filter_hz)
        ),
    )
    say(5, n, "stepped-sine identification: torque transfer and impedance")
    fine_t = np.linspace(f_t[0], f_t[-1], 600)
    fine_z = np.geomspace(f_z[0], f_z[-1], 300)
    sampled: dict[str, Any] = dict(sample_rate_hz=rate_hz, d_filter_hz=ddesign.d_filter_hz)
    models = {
        "torque": model_response(actuator, pd, chosen, q_f, fine_t, **sampled),
        "torque_free": model_response(actuator.without_delays(), pd, chosen, q_f, fine_t),
        "impedance": model_response(actuator, pd, chosen, q_f, fine_z, "impedance", **sampled),
        "impedance_ref": model_response(actuator, pd, 0.0, q_f, fine_z, "impedance", **sampled),
    }
    m = step.metrics
    summary = {
        "tool": MARKER,
        "actuator": actuator.to_dict(),
        "demands": {
            "wd_hz": bandwidth_hz,
            "zd": damping,
            "wq_hz": q_f.cutoff_hz,
            "zq": q_f.damping,
            "rate_hz": rate_hz,
            "alpha": alpha,
            "d_filter_hz": d_filter_hz,
            "method": method,
        },
        "gains": pd.to_dict(),
        "alpha": {
            "value": chosen,
            "source": "alpha_max (delay-free)" if alpha is None else "user",
            "passive_delay_free": verdict.passive,
        },
        "alpha_max_delay_free": am.to_dict(),
        "alpha_max_delayed": delayed,
        "controller": ddesign.to_dict(),
        "step": {
            "amplitude_Nm": step_amplitude,
            "filter_hz": step_filter_hz,
            **m.to_dict(),
            "saturation_fraction": step.result.saturation_fraction,
        },
        "torque_identification": {
            "bandwidth_hz": _finite(torque.bandwidth_hz),
            "bandwidth_note": "-3 dB re 0 dB; null: above the highest frequency (60 Hz)",
            "model_bandwidth_hz_delay_free": _finite(models["torque_free"].bandwidth_hz),
            "model_bandwidth_hz_sampled": _finite(models["torque"].bandwidth_hz),
            "peak_db": float(np.max(torque.magnitude_db)),
            "max_saturation_fraction": torque.meta["max_saturation_fraction"],
            **{k: v for k, v in torque.to_dict().items() if k != "meta"},
        },
        "impedance_identification": {
            "max_phase_deg": imped.max_phase_deg,
            "max_phase_deg_alpha0": ref.max_phase_deg,
            "model_max_phase_deg": models["impedance"].max_phase_deg,
            **{k: v for k, v in imped.to_dict().items() if k != "meta"},
        },
        "bench": {
            "delays_samples": list(step.result.delay_samples),
            "delay_rounding_s": list(step.result.delay_rounding_s),
            "plant": "exact ZOH discretization (scipy.linalg.expm) of eq. (1)",
            "periods": periods,
        },
        "notes": [],
    }
    say(6, n, "assembled the results")
    return DesignRun(summary, step, torque, imped, ref, models, c_files, actuator, q_f, ())


def check_design_dir(out: Path, force: bool) -> None:
    """Refuse a non-empty folder that is not a previous design result, unless ``force``."""
    if out.exists() and not out.is_dir():
        raise OutputExists(f"output {str(out)!r} exists and is not a folder")
    if not out.is_dir() or not any(out.iterdir()) or force:
        return
    try:
        ours = json.loads((out / "design.json").read_text()).get("tool") == MARKER
    except (OSError, ValueError, AttributeError):
        ours = False
    if not ours:
        raise OutputExists(
            f"output folder {str(out)!r} is not empty and not a previous "
            f"'sea-design design' result (use --force)"
        )


def write_design(
    r: DesignRun, out_dir: str | Path, *, report: dict[str, Any] | None = None
) -> list[Path]:
    """Write design.json, the figures, ``c/`` and ``report.html`` into ``out_dir``.

    ``report``: options of :func:`sea_design.report.write_report` (``command``,
    ``joint``). Returns the paths written.
    """
    from .plotting import plot_identification, plot_impedance, plot_step

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = r.summary
    plot_step([r.step], path=out / "step.png")
    plot_identification([r.torque], [r.models["torque"]], path=out / "torque_bode.png")
    plot_identification(
        [r.impedance_ref, r.impedance],
        [r.models["impedance_ref"], r.models["impedance"]],
        path=out / "impedance.png",
    )
    d = s["demands"]
    plot_impedance(
        r.actuator,
        d["wd_hz"],
        d["zd"],
        r.q,
        sorted({0.0, s["alpha"]["value"], 1.0}),
        delays=r.actuator.has_delays,
        path=out / "impedance_model.png",
    )
    written = [
        out / n for n in ("step.png", "torque_bode.png", "impedance.png", "impedance_model.png")
    ]
    if r.c_files is not None:
        cdir = out / "c"
        cdir.mkdir(exist_ok=True)
        for name, text in r.c_files.items():
            (cdir / name).write_text(text, encoding="utf-8", newline="\n")
            written.append(cdir / name)
    files = [str(p.relative_to(out)) for p in written] + ["design.json", "report.html"]
    (out / "design.json").write_text(
        dumps({**s, "files": files}, indent=2) + "\n", encoding="utf-8"
    )
    written.append(out / "design.json")
    # the page for a reviewer, listing every file above with its sha256
    from .report import write_report

    written.append(write_report(r, out, written, **(report or {})))
    return written
