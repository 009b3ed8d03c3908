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
   with the default human-contact family; with a box (``robust=``), the same
   controller for every plant and delay of the box
   (:func:`sea_design.passivity.deployed_robust.certify_deployed_robust`), its
   gains then tuned for the whole box (the robust implemented tuning);
3. simulates the 70 N·m locked-output step and the stepped-sine
   identification of τ_k/τ_d and of the apparent impedance;

and :func:`write_design` writes ``design.json``, the figures, the C export
(``c/``) and ``report.html`` (:mod:`sea_design.report`) into a folder.
Nothing is written by :func:`build_design`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ._aliases import renamed_keywords
from ._inputs import MAX_CONFIG_BYTES, read_input_text
from ._json import dumps
from ._limits import check_simulation
from ._outputs import check_file, check_folder, check_folder_inputs, make_parents, write_text
from ._validate import physical
from .bench.identify import (
    identify_impedance,
    identify_torque_transfer,
    impedance_frequencies,
    model_response,
    paper_torque_frequencies,
)
from .bench.simulation import step_response
from .design_findings import design_findings
from .design_result import (
    BenchResult,
    Certificates,
    DelayedAlphaMax,
    Demands,
    Deployed,
    DesignResult,
    GainsOnLoop,
    RobustDemand,
    StepSummary,
)
from .discrete import DiscreteController, discretize
from .errors import SeaDesignError
from .export import design_export, render_export
from .export.files import OutputExists
from .export.render import export_file_names
from .model.actuator import Actuator
from .model.gains import BUTTERWORTH_DAMPING, DobFilter, PDGains
from .passivity.certify import alpha_max
from .passivity.deployed import certify_deployed
from .passivity.deployed_robust import certify_deployed_robust
from .passivity.robust_box import UncertaintyBox
from .plotting import plot_identification, plot_impedance, plot_step
from .report import write_report
from .robust_demand import (
    as_robust_demand,
    identified_box_refusal,
    robust_from_actuator_file,
    robust_from_spec,
)
from .tuning.implemented import compare_methods, paper_on_implemented_loop
from .tuning.pd import Method, Solver

__all__ = [
    "DesignRun",
    "build_design",
    "write_design",
    "check_design_dir",
    "check_design_targets",
    "check_design_budget",
    "MARKER",
    "Progress",
    "DESIGN_FILES",
    "robust_from_spec",
    "robust_from_actuator_file",
    "identified_box_refusal",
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
    result : DesignResult
        The typed result every surface is rendered from (``design.json`` is
        its ``to_dict()``).
    step, torque, impedance, impedance_ref : objects
        StepResponse and FrequencyResponse results (for the figures).
    models : dict
        Model curves (FrequencyResponse) for the figures: ``torque`` and
        ``impedance`` (the exact sampled model with the deployed controller),
        ``impedance_ref`` (α = 0) and ``torque_free`` (the deployed gains on
        the delay-free continuous model, no D filter).
    c_files : dict or None
        {file name: text} of the C export, None when skipped.
    actuator, q, gains : Actuator, DobFilter, PDGains
        Read off ``result`` (the plant, the DOB filter and the deployed K_P, K_D
        that the figures draw).
    """

    result: DesignResult
    step: Any
    torque: Any
    impedance: Any
    impedance_ref: Any
    models: dict
    c_files: dict | None

    @property
    def actuator(self) -> Actuator:
        return self.result.actuator

    @property
    def q(self) -> DobFilter:
        d = self.result.demands
        return DobFilter(d.wq_hz, d.zq)

    @property
    def gains(self) -> PDGains:
        dep = self.result.deployed
        return PDGains(dep.kp, dep.kd)

    @property
    def notes(self) -> tuple[str, ...]:
        return self.result.notes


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
    robust: UncertaintyBox | RobustDemand | None = None,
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
        measured next to them, ``result.paper``).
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
    robust : UncertaintyBox or RobustDemand, optional
        A box of true plants and total delays
        (:meth:`~sea_design.passivity.robust_box.UncertaintyBox.from_spec`; a
        :class:`~sea_design.design_result.RobustDemand` also names its source
        and the bandwidth band, default ±5 %). The result then carries
        ``certificates.deployed_loop_robust``, and with ``method="implemented"``
        the deployed gains are the robust implemented tuning for the box (a
        refusal of it fails the design, as other refusals do).

    Raises
    ------
    SeaDesignError
        (``ValueError`` subclasses) on infeasible or refused demands.
    """
    # the boundary: the same ranges as the CLI flags and the robot file's keys
    step_amplitude = physical("step_amplitude", step_amplitude, "step_amplitude")
    step_filter_hz = physical("step_filter_hz", step_filter_hz, "frequency")
    periods = physical("periods", periods, "periods")
    check_design_budget(rate_hz, periods)
    say = progress or (lambda i, n, what: None)
    rob = as_robust_demand(robust)
    n = 6 if rob is None else 7
    q_f = q if isinstance(q, DobFilter) else DobFilter(10.0 if q is None else q, zq)
    demands = Demands(
        wd_hz=float(bandwidth_hz),
        zd=float(damping),
        wq_hz=q_f.cutoff_hz,
        zq=q_f.damping,
        rate_hz=float(rate_hz),
        alpha=None if alpha is None else float(alpha),
        d_filter_hz=None if d_filter_hz is None else float(d_filter_hz),
        method=str(method),
        solver=str(solver),
        peak_db=None if peak_db is None else float(peak_db),
        allow_nonpassive=bool(allow_nonpassive),
        step_amplitude=float(step_amplitude),
        step_filter_hz=float(step_filter_hz),
        periods=float(periods),
        passivity_layer=bool(passivity_layer),
        robust=rob,
    )
    # each step is announced once it has succeeded, so that bad input (an
    # infeasible demand, a refused alpha) ends in a single line
    bundle = _export(actuator, demands, q_f, passivity_layer)
    c_files = render_export(bundle, prefix)
    robust_tuned = " for the box" if rob is not None and method == "implemented" else ""
    say(
        1,
        n,
        f"tuned PD for {bandwidth_hz:g} Hz, zd={damping:g} ({method}{robust_tuned}); "
        "exported the C",
    )
    paper, loop = _gains_on_loop(actuator, demands, q_f, bundle.pd, bundle.design.alpha)
    deployed = _deployed(bundle, loop)
    say(2, n, "measured the paper's and the deployed gains on the loop that runs")
    delayed = _delayed_alpha_max(actuator, bundle, q_f)
    say(3, n, "certified alpha_max (delay-free, exact; with delays, eq. 7)")
    deployed_loop = certify_deployed(bundle.design, actuator)
    say(4, n, "certified the deployed (sampled) loop: b*, delay margin, human contact")
    robust_loop = None
    if rob is not None:
        robust_loop = certify_deployed_robust(bundle.design, rob.box)
        say(5, n, "certified the deployed loop for every plant and delay of the box")
    sims = _simulate(actuator, demands, q_f, bundle, say, n)
    certs = Certificates(
        deployed_loop,
        bundle.alpha_max,
        delayed,
        bundle.verdict,
        _paper_alpha_max(actuator, paper, q_f),
        robust_loop,
    )
    draft = DesignResult(
        demands=demands,
        actuator=actuator,
        paper=paper,
        deployed=deployed,
        certificates=certs,
        bench=_bench_result(demands, sims),
        warnings=(),
        passivity_layer=bundle.provenance.get("passivity_layer"),
        input_guard=bundle.provenance.get("input_guard"),
    )
    result = replace(draft, warnings=design_findings(draft))
    return DesignRun(
        result,
        sims["step"],
        sims["torque"],
        sims["impedance"],
        sims["impedance_ref"],
        sims["models"],
        c_files,
    )


def _export(actuator: Actuator, d: Demands, q: DobFilter, passivity_layer: Any) -> Any:
    """Tune, certify α on the delay-free model and discretize: once, as the C export does.

    With a box and the implemented tuning, the gains are the robust implemented
    tuning for the box (its delay interval included) and the demanded band.
    """
    rob = d.robust
    robust = (
        {"uncertainty": rob.box, "bandwidth_band": rob.bandwidth_band}
        if rob is not None and d.method == "implemented"
        else None
    )
    return design_export(
        actuator,
        d.wd_hz,
        d.zd,
        q,
        rate_hz=d.rate_hz,
        alpha=d.alpha,
        d_filter_hz=d.d_filter_hz,
        method=d.method,  # type: ignore[arg-type]
        solver=d.solver,  # type: ignore[arg-type]
        allow_nonpassive=d.allow_nonpassive,
        peak_db=d.peak_db,
        passivity_layer=passivity_layer or None,
        robust=robust,
    )


def _gains_on_loop(
    actuator: Actuator, d: Demands, q: DobFilter, pd: Any, alpha: float
) -> tuple[GainsOnLoop, GainsOnLoop]:
    """(the paper's corrected gains, the deployed gains), both measured on the loop that runs."""
    known = {pd.method: pd} if pd.method in ("corrected", "implemented") else {}
    cmp = compare_methods(
        actuator,
        d.wd_hz,
        d.zd,
        q,
        rate_hz=d.rate_hz,
        alpha=d.alpha,
        d_filter_hz=d.d_filter_hz,
        peak_db=d.peak_db,
        known=known,
    )
    paper = GainsOnLoop.from_comparison("corrected", cmp["corrected"])
    if pd.method in cmp and cmp[pd.method].get("feasible"):
        return paper, GainsOnLoop.from_comparison(pd.method, cmp[pd.method])
    # e.g. the naive rule: measure the deployed gains on the same loop
    m = paper_on_implemented_loop(
        actuator, PDGains(pd.kp, pd.kd), alpha, q, d.rate_hz, d.d_filter_hz
    )
    return paper, GainsOnLoop.from_comparison(pd.method, {"feasible": True, **m})


def _paper_alpha_max(actuator: Actuator, paper: GainsOnLoop, q: DobFilter) -> Any:
    """The certified delay-free α_max of the paper's gains (what the paper quotes)."""
    if not paper.feasible or paper.kp is None or paper.kd is None:
        return None
    return alpha_max(actuator.without_delays(), PDGains(paper.kp, paper.kd), q.cutoff_hz, q.damping)


def _deployed(bundle: Any, loop: GainsOnLoop) -> Deployed:
    dd = bundle.design
    return Deployed(
        method=str(bundle.pd.method),
        kp=float(bundle.pd.kp),
        kd=float(bundle.pd.kd),
        alpha=float(dd.alpha),
        alpha_source=str(bundle.provenance["alpha"]["source"]),
        rate_hz=float(dd.rate_hz),
        d_filter_hz=float(dd.d_filter_hz),
        prewarp_hz=float(dd.prewarp_hz),
        delay_free_bandwidth_hz=float(dd.bandwidth_hz),
        loop=replace(loop, alpha=float(dd.alpha)),
        tuning=bundle.pd.to_dict(),
        controller=dd.to_dict(),
        robust_tuning=bundle.pd.robust,
    )


def _delayed_alpha_max(actuator: Actuator, bundle: Any, q: DobFilter) -> DelayedAlphaMax:
    """eq. (7) with T_i, T_o and the exported D filter (reported, not fatal)."""
    if not actuator.has_delays:
        return DelayedAlphaMax("no delays")
    try:
        r = alpha_max(
            actuator,
            PDGains(bundle.pd.kp, bundle.pd.kd, bundle.design.d_filter_tau),
            q.cutoff_hz,
            q.damping,
            sample_rate_hz=bundle.design.rate_hz,
        )
    except SeaDesignError as exc:
        return DelayedAlphaMax(f"failed: {type(exc).__name__}: {exc}")
    return DelayedAlphaMax("ok", r)


def _simulate(
    actuator: Actuator, d: Demands, q: DobFilter, bundle: Any, say: Progress, n: int
) -> dict[str, Any]:
    """The locked-output step, the stepped-sine identifications and the model curves."""
    pd, dd = bundle.pd, bundle.design
    chosen = dd.alpha
    ctrl = DiscreteController(dd)
    common: dict[str, Any] = dict(rate_hz=d.rate_hz, periods=d.periods, controller=ctrl)
    step = step_response(
        actuator,
        pd,
        chosen,
        q,
        rate_hz=d.rate_hz,
        amplitude=d.step_amplitude,
        filter_hz=d.step_filter_hz,
        duration=STEP_DURATION_S,
        controller=ctrl,
    )
    say(n - 1, n, f"simulated the {d.step_amplitude:g} N·m step (locked output, saturation)")
    f_t, f_z = paper_torque_frequencies(), impedance_frequencies()
    torque = identify_torque_transfer(actuator, pd, chosen, q, frequencies_hz=f_t, **common)
    imped = identify_impedance(actuator, pd, chosen, q, frequencies_hz=f_z, **common)
    ref_ctrl = DiscreteController(discretize(actuator, pd, 0.0, q, d.rate_hz, dd.d_filter_hz))
    ref = identify_impedance(
        actuator, pd, 0.0, q, frequencies_hz=f_z, **{**common, "controller": ref_ctrl}
    )
    say(n, n, "stepped-sine identification: torque transfer and impedance")
    fine_t = np.linspace(f_t[0], f_t[-1], 600)
    fine_z = np.geomspace(f_z[0], f_z[-1], 300)
    sampled: dict[str, Any] = dict(sample_rate_hz=d.rate_hz, d_filter_hz=dd.d_filter_hz)
    models = {
        "torque": model_response(actuator, pd, chosen, q, fine_t, **sampled),
        # the deployed gains on the paper's model: delay-free, ideal PD (no D filter)
        "torque_free": model_response(
            actuator.without_delays(), PDGains(pd.kp, pd.kd), chosen, q, fine_t
        ),
        "impedance": model_response(actuator, pd, chosen, q, fine_z, "impedance", **sampled),
        "impedance_ref": model_response(actuator, pd, 0.0, q, fine_z, "impedance", **sampled),
    }
    return {
        "step": step,
        "torque": torque,
        "impedance": imped,
        "impedance_ref": ref,
        "models": models,
    }


def _bench_result(d: Demands, sims: dict[str, Any]) -> BenchResult:
    step, torque, imped, ref = (
        sims["step"],
        sims["torque"],
        sims["impedance"],
        sims["impedance_ref"],
    )
    models = sims["models"]
    m = step.metrics
    ts = m.settling_time_s
    return BenchResult(
        bandwidth_hz=_finite(torque.bandwidth_hz),
        top_frequency_hz=float(np.max(torque.frequencies_hz)),
        peak_db=float(np.max(torque.magnitude_db)),
        model_bandwidth_hz=_finite(models["torque"].bandwidth_hz),
        delay_free_bandwidth_hz=_finite(models["torque_free"].bandwidth_hz),
        impedance_max_phase_deg=float(imped.max_phase_deg),
        impedance_max_phase_deg_alpha0=float(ref.max_phase_deg),
        model_impedance_max_phase_deg=float(models["impedance"].max_phase_deg),
        max_saturation_fraction=float(torque.meta["max_saturation_fraction"]),
        delays_samples=tuple(int(x) for x in step.result.delay_samples),
        delay_rounding_s=tuple(float(x) for x in step.result.delay_rounding_s),
        plant="exact ZOH discretization (scipy.linalg.expm) of eq. (1)",
        periods=d.periods,
        step=StepSummary(
            amplitude_Nm=d.step_amplitude,
            filter_hz=d.step_filter_hz,
            overshoot_pct=float(m.overshoot_pct),
            peak_Nm=float(m.peak),
            rise_time_s=_finite(m.rise_time_s),
            settling_time_s=_finite(ts),
            steady_state_error_Nm=float(m.steady_state_error),
            saturation_fraction=float(step.result.saturation_fraction),
        ),
        torque={k: v for k, v in torque.to_dict().items() if k != "meta"},
        impedance={k: v for k, v in imped.to_dict().items() if k != "meta"},
    )


def check_design_budget(rate_hz: float, periods: float, *, field: str = "rate_hz") -> None:
    """The size guard of :func:`build_design`: its simulations at ``rate_hz``, before any work.

    The step (:data:`STEP_DURATION_S`), the stepped-sine torque identification and the
    two impedance identifications (``periods`` per frequency); see :mod:`sea_design._limits`.
    """
    rate = float(rate_hz)
    ft, fz = paper_torque_frequencies(), impedance_frequencies()
    records = [STEP_DURATION_S, *(periods / ft), *(periods / fz), *(periods / fz)]
    check_simulation(
        field, rate_hz, record_samples=max(records) * rate, total_samples=sum(records) * rate
    )


def check_design_targets(
    out: Path,
    c_names: Iterable[str] = (),
    *,
    allow_link: bool = True,
    field: str = "output",
) -> None:
    """Every file the design writes into ``out`` may be (re)written: absent or a regular file.

    ``c_names``: the C export's files (in ``c/``, never through a link);
    ``allow_link=False``: ``out`` itself must not be a link (a joint folder
    the robot creates inside the folder the user named). No target may be an
    input of the run (:func:`sea_design._outputs.protect_inputs`).
    """
    out = Path(out)
    c_names = tuple(c_names)
    names = (*DESIGN_FILES, REPORT_FILE)
    check_folder(out, field=field, allow_link=allow_link)
    check_folder_inputs(out, (*names, *(f"c/{n}" for n in c_names)), field=field)
    if not out.is_dir():
        return  # a new folder: nothing in the way
    for name in names:
        check_file(out / name, field=field)
    if (out / "c").exists() or os.path.islink(out / "c") or c_names:
        check_folder(out / "c", field=field, allow_link=False)
    if (out / "c").is_dir():
        for name in c_names:
            check_file(out / "c" / name, field=field)


def check_design_dir(out: Path, force: bool, prefix: str = "sea_controller") -> None:
    """Refuse an output folder the design cannot (or may not) write, before anything is computed.

    The folder's parent must exist; files the design writes (``prefix``: of
    its C export) must be absent or regular files (also with ``force``), none
    an input of the run; a non-empty folder must be a previous design result
    unless ``force``.
    """
    out = Path(out)
    check_design_targets(out, export_file_names(prefix))
    if not out.is_dir() or not any(out.iterdir()) or force:
        return
    try:
        text = read_input_text(out / "design.json", field="output", max_bytes=MAX_CONFIG_BYTES)
        ours = json.loads(text).get("tool") == MARKER
    except (OSError, ValueError, AttributeError, RecursionError):
        ours = False
    if not ours:
        raise OutputExists(
            f"output folder {str(out)!r} is not empty and not a previous "
            f"'sea-design design' result (use --force)"
        )


def write_design(
    r: DesignRun,
    out_dir: str | Path,
    *,
    report: dict[str, Any] | None = None,
    allow_link: bool = True,
) -> list[Path]:
    """Write design.json, the figures, ``c/`` and ``report.html`` into ``out_dir``.

    Every target is checked before the first file is written; each file is
    written atomically (:mod:`sea_design._outputs`); missing parent folders
    are created. ``report``: options of :func:`sea_design.report.write_report`
    (``command``, ``joint``); ``allow_link=False``: ``out_dir`` must not be a
    symbolic link (a robot's joint folder). Returns the paths written.
    """
    out = Path(out_dir)
    make_parents(out / "design.json")
    c_names = tuple(r.c_files) if r.c_files is not None else ()
    check_design_targets(out, c_names, allow_link=allow_link)
    res = r.result
    plot_step([r.step], path=out / "step.png")
    plot_identification([r.torque], [r.models["torque"]], path=out / "torque_bode.png")
    plot_identification(
        [r.impedance_ref, r.impedance],
        [r.models["impedance_ref"], r.models["impedance"]],
        path=out / "impedance.png",
    )
    plot_impedance(
        r.actuator,
        res.demands.wd_hz,
        res.demands.zd,
        r.q,
        sorted({0.0, res.deployed.alpha, 1.0}),
        delays=r.actuator.has_delays,
        gains=r.gains,
        path=out / "impedance_model.png",
    )
    written = [out / n for n in DESIGN_FILES if n != "design.json"]
    if r.c_files is not None:
        cdir = out / "c"
        cdir.mkdir(exist_ok=True)
        for name, text in r.c_files.items():
            written.append(write_text(cdir / name, text))
    files = tuple(str(p.relative_to(out)) for p in written) + ("design.json", REPORT_FILE)
    final = replace(r, result=replace(res, files=files))
    written.append(write_text(out / "design.json", dumps(final.result.to_dict(), indent=2) + "\n"))
    # the page for a reviewer, listing every file above with its sha256
    written.append(write_report(final, out, written, **(report or {})))
    return written
