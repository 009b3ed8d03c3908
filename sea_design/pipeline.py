"""The design pipeline of ``sea-design design``, shared by the CLI and the notebooks.

For an actuator (default Table I with T_i = 1 ms, T_o = 2 ms) and demands
(default ω_d = 30 Hz, ζ_d = 1, ω_q = 10 Hz, 1 kHz), :func:`build_design`

1. tunes the PD, certifies α_max on the delay-free model (exact, all
   frequencies) and discretizes the controller — once, through
   :func:`sea_design.export.design_export`, so the simulated controller *is*
   the exported one;
2. if the actuator has delays, asks the delayed certificate (eq. 7 on the
   Nyquist band, with the controller's D filter); and certifies the deployed
   loop itself (``"implemented"``: the exported coefficients on the sampled
   plant with the delays): passive or not with its witness, b*, the delay
   margin with a human contact's least damping, and the coupled stability
   with the default human-contact family;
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
from .tuning.pd import Method, Solver

__all__ = [
    "DesignRun",
    "build_design",
    "write_design",
    "check_design_dir",
    "check_design_budget",
    "MARKER",
    "Progress",
    "DESIGN_FILES",
]

#: ``design.json`` "tool" entry that marks a folder as ours (safe to overwrite).
MARKER = "sea-design design"
#: The files :func:`write_design` writes at the top of the folder (the C export goes to ``c/``).
DESIGN_FILES = (
    "step.png",
    "torque_bode.png",
    "impedance.png",
    "impedance_model.png",
    "design.json",
)
#: The reviewer's page :func:`write_design` writes last (:mod:`sea_design.report`).
REPORT_FILE = "report.html"
#: Record length of the locked-output step, s.
STEP_DURATION_S = 0.6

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
    method: Method = "implemented",
    solver: Solver = "root",
    allow_nonpassive: bool = False,
    peak_db: float | None = None,
    step_amplitude: float = 70.0,
    step_filter_hz: float = 20.0,
    periods: float = 10.0,
    progress: Progress | None = None,
    passivity_layer: Any = None,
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
    rate_hz, alpha, d_filter_hz, method, solver, allow_nonpassive, peak_db
        As :func:`sea_design.export.design_export` (default ``method="implemented"``:
        the gains tuned on the loop that runs; the paper's corrected gains are
        reported next to them in ``summary["methods"]``).
    step_amplitude, step_filter_hz : float
        The locked-output step, N·m, and its low-pass corner, Hz.
    periods : float
        Periods per identification sine.
    progress : callable, optional
        ``progress(i, n, what)`` after each finished step.
    passivity_layer : bool, PassivityLayer or dict, optional
        Export (and simulate) the runtime passivity layer: the bench then
        drives ``step_pc`` with the delayed motor velocity.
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

    check_design_budget(rate_hz, periods)
    say = progress or (lambda i, n, what: None)
    n = 7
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
        peak_db=peak_db,
        passivity_layer=passivity_layer or None,
    )
    pd, am, verdict, ddesign = bundle.pd, bundle.alpha_max, bundle.verdict, bundle.design
    chosen = ddesign.alpha
    c_files = render_export(bundle, prefix)
    methods = _methods(
        actuator, bandwidth_hz, damping, q_f, rate_hz, alpha, d_filter_hz, peak_db, pd
    )
    say(1, n, f"tuned PD for {bandwidth_hz:g} Hz, zd={damping:g} ({method})")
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
        except SeaDesignError as exc:  # reported, not fatal for the design
            delayed = {"status": f"failed: {type(exc).__name__}: {exc}"}
    say(3, n, "discretized and exported the controller; delayed certificate")
    implemented = _deployed(ddesign, actuator)
    say(4, n, "certified the deployed (sampled) loop: b*, delay margin, human contact")
    ctrl = DiscreteController(ddesign)
    step = step_response(
        actuator,
        pd,
        chosen,
        q_f,
        rate_hz=rate_hz,
        amplitude=step_amplitude,
        filter_hz=step_filter_hz,
        duration=STEP_DURATION_S,
        controller=ctrl,
    )
    say(5, n, f"simulated the {step_amplitude:g} N*m step (locked output, saturation)")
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
    say(6, n, "stepped-sine identification: torque transfer and impedance")
    fine_t = np.linspace(f_t[0], f_t[-1], 600)
    fine_z = np.geomspace(f_z[0], f_z[-1], 300)
    sampled: dict[str, Any] = dict(sample_rate_hz=rate_hz, d_filter_hz=ddesign.d_filter_hz)
    models = {
        "torque": model_response(actuator, pd, chosen, q_f, fine_t, **sampled),
        # the paper's model: delay-free, ideal PD (no D filter)
        "torque_free": model_response(
            actuator.without_delays(), PDGains(pd.kp, pd.kd), chosen, q_f, fine_t
        ),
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
            "peak_db": peak_db,
        },
        "gains": pd.to_dict(),
        "methods": methods,
        "alpha": {
            "value": chosen,
            "source": bundle.provenance["alpha"]["source"],
            "passive_delay_free": verdict.passive,
        },
        "alpha_max_delay_free": am.to_dict(),
        "alpha_max_delayed": delayed,
        "implemented_loop": implemented,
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
        "passivity_layer": bundle.provenance.get("passivity_layer"),
        "input_guard": bundle.provenance.get("input_guard"),
        "notes": [],
    }
    say(7, n, "assembled the results")
    return DesignRun(summary, step, torque, imped, ref, models, c_files, actuator, q_f, ())


def check_design_budget(rate_hz: float, periods: float, *, field: str = "rate_hz") -> None:
    """The size guard of :func:`build_design`: its simulations at ``rate_hz``, before any work.

    The step (:data:`STEP_DURATION_S`), the stepped-sine torque identification and the
    two impedance identifications (``periods`` per frequency); see :mod:`sea_design._limits`.
    """
    from ._limits import check_simulation
    from .bench.identify import impedance_frequencies, paper_torque_frequencies

    rate = float(rate_hz)
    ft, fz = paper_torque_frequencies(), impedance_frequencies()
    records = [STEP_DURATION_S, *(periods / ft), *(periods / fz), *(periods / fz)]
    check_simulation(
        field, rate_hz, record_samples=max(records) * rate, total_samples=sum(records) * rate
    )


def _check_targets(out: Path, c_names: tuple[str, ...] = ()) -> None:
    """Every file the design writes into ``out`` may be (re)written: absent or a regular file."""
    from ._outputs import check_file, check_folder

    check_folder(out, field="output")
    if not out.is_dir():
        return  # a new folder: nothing in the way
    for name in (*DESIGN_FILES, REPORT_FILE):
        check_file(out / name, field="output")
    if (out / "c").exists() or c_names:
        check_folder(out / "c", field="output")
    if (out / "c").is_dir():
        for name in c_names:
            check_file(out / "c" / name, field="output")


def _methods(actuator, bandwidth_hz, damping, q, rate_hz, alpha, d_filter_hz, peak_db, pd):
    """The paper's (corrected) and the implemented gains side by side on the implemented loop."""
    from .tuning.implemented import compare_methods

    known = {pd.method: pd} if pd.method in ("corrected", "implemented") else {}
    return compare_methods(
        actuator,
        bandwidth_hz,
        damping,
        q,
        rate_hz=rate_hz,
        alpha=alpha,
        d_filter_hz=d_filter_hz,
        peak_db=peak_db,
        known=known,
    )


def _deployed(ddesign, actuator: Actuator) -> dict[str, Any]:
    """The implemented-loop certificate of the exported controller (reported, not fatal)."""
    from .passivity.implemented import deployed_report

    try:
        return deployed_report(ddesign, actuator)
    except (SeaDesignError, ArithmeticError) as exc:
        return {"status": f"failed: {type(exc).__name__}: {exc}"}


def check_design_dir(out: Path, force: bool) -> None:
    """Refuse an output folder the design cannot (or may not) write, before anything is computed.

    The folder's parent must exist; files the design writes must be absent or
    regular files (also with ``force``); a non-empty folder must be a
    previous design result unless ``force``.
    """
    out = Path(out)
    _check_targets(out)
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

    Every target is checked before the first file is written; each file is
    written atomically (:mod:`sea_design._outputs`); missing parent folders
    are created. ``report``: options of :func:`sea_design.report.write_report`
    (``command``, ``joint``). Returns the paths written.
    """
    from ._outputs import make_parents, write_text
    from .plotting import plot_identification, plot_impedance, plot_step

    out = Path(out_dir)
    make_parents(out / "design.json")
    c_names = tuple(r.c_files) if r.c_files is not None else ()
    _check_targets(out, c_names)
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
    written = [out / n for n in DESIGN_FILES if n != "design.json"]
    if r.c_files is not None:
        cdir = out / "c"
        cdir.mkdir(exist_ok=True)
        for name, text in r.c_files.items():
            written.append(write_text(cdir / name, text))
    files = [str(p.relative_to(out)) for p in written] + ["design.json", REPORT_FILE]
    written.append(write_text(out / "design.json", dumps({**s, "files": files}, indent=2) + "\n"))
    # the page for a reviewer, listing every file above with its sha256
    from .report import write_report

    written.append(write_report(r, out, written, **(report or {})))
    return written
