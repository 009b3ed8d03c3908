"""``sea-design export-c``: the controller of Fig. 2 as generated, tested C99."""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from .._outputs import check_folder_inputs, protect_inputs
from ._common import (
    UsageError,
    actuator_from_args,
    actuator_line,
    add_actuator_flags,
    add_allow_large_flag,
    add_design_flags,
    add_dob_flags,
    count,
    number,
    print_table,
    quantity,
)
from ._defaults import PASSIVITY_LAYER
from ._uncertainty import (
    add_bandwidth_band_flag,
    add_delay_interval_flag,
    add_uncertainty_flag,
    box_spec,
    parse_bandwidth_band,
)

if TYPE_CHECKING:  # the CLI answers --help without importing the design stack
    from ..export import ExportBundle
    from ..model.actuator import Actuator

__all__ = ["register", "run", "add_runtime_flags", "runtime_options", "check_option_literals"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export-c",
        help="write the discretized controller as C99 (+ design formulas)",
        description="Tune the PD for --wd/--zd, certify alpha (default: alpha_max on the "
        "delay-free model), discretize by Tustin at --rate (rule: rate >= 10 x wd) "
        "and write PREFIX.[ch], PREFIX_design.[ch], Makefile, example_main.c "
        "and design.json into -o DIR. See docs/c_export.md.",
    )
    add_actuator_flags(p)
    add_design_flags(p)
    add_dob_flags(p, wq_required=False)
    # --wq stays required unless --q-synth (checked in run(), same message as argparse)
    p.set_defaults(wq=None)
    p.add_argument(
        "--alpha",
        type=number,
        default=None,
        help="DOB gain in [0, 1] (default: the certified alpha_max; with "
        "--q-synth: 1, since the synthesized Q(0) = 1)",
    )
    p.add_argument(
        "--q-synth",
        action="store_true",
        help="synthesize the DOB filter Q (sea-design synthesize-q defaults: band "
        "0.1:10 Hz, robustness 0.5; uses the actuator's --ti/--to) and export "
        "it as second-order sections; --wq/--zq are then not used. See "
        "docs/q_synthesis_bench.md",
    )
    p.add_argument(
        "--model",
        choices=("continuous", "implemented"),
        default="continuous",
        help="with --q-synth: synthesize and certify Q on the delay-free continuous model "
        "(default) or on the loop that runs (the exported controller, ZOH plant, delays, "
        "aliases; gains of the deployed Butterworth design; docs/q_synthesis_implemented.md)",
    )
    p.add_argument(
        "--env-damping",
        type=quantity("environment_damping"),
        default=None,
        metavar="B",
        help="with --q-synth --model implemented: environment damping of the certificate, "
        "N*m*s/rad (default: b* of the Butterworth design at the same gains)",
    )
    p.add_argument("--rate", type=quantity("rate"), required=True, help="sample rate, Hz")
    p.add_argument(
        "--name",
        default="sea_controller",
        metavar="PREFIX",
        help="C symbol and file prefix (default %(default)s)",
    )
    prec = p.add_mutually_exclusive_group()
    prec.add_argument(
        "--double",
        dest="precision",
        action="store_const",
        const="double",
        help="double-precision controller (default)",
    )
    prec.add_argument(
        "--float",
        dest="precision",
        action="store_const",
        const="float",
        help="single-precision controller",
    )
    p.set_defaults(precision="double")
    p.add_argument(
        "--d-filter-hz",
        type=quantity("frequency"),
        default=None,
        help="D-filter cutoff, Hz (default min(max(5 wd, rate/4), 0.4 rate))",
    )
    p.add_argument(
        "--allow-nonpassive",
        action="store_true",
        help="export even if alpha is certified non-passive",
    )
    r = p.add_argument_group(
        "robust (--method implemented)",
        "gains tuned for every plant of a box and every total delay of an interval (verified "
        "on sampled plants, then proven for the box), and the exported controller certified "
        "for all of them (b*, delay "
        "margin, human contact; docs/robust_deployed.md), recorded in design.json",
    )
    add_uncertainty_flag(r)
    add_delay_interval_flag(r, "the whole delay on the output side")
    add_bandwidth_band_flag(
        r, "with a box: allowed bandwidth error over it, e.g. 5%% or 0.05 (default 5%%)"
    )
    add_runtime_flags(p)
    p.add_argument("--force", action="store_true", help="write into a non-empty folder")
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="output folder")
    add_allow_large_flag(p)
    p.set_defaults(run=run)


def add_runtime_flags(p: argparse.ArgumentParser) -> None:
    """--passivity-layer and its parameters, --input-limit, --fault-hold-samples."""
    g = p.add_argument_group("runtime layer (docs/passivity_layer.md, docs/c_export.md)")
    g.add_argument(
        "--passivity-layer",
        action="store_true",
        help="add the runtime passivity layer: PREFIX_step_pc(c, tau_d, tau_meas, omega_motor)",
    )
    for flag, field, unit, kind in (
        ("--pc-energy-tolerance", "energy_tolerance", "J", "energy"),
        ("--pc-energy-capacity", "energy_capacity", "J", "energy"),
        ("--pc-max-attenuation", "max_attenuation", "(0, 1]", "attenuation"),
        ("--pc-velocity-limit", "velocity_limit", "rad/s", "velocity"),
    ):
        g.add_argument(
            flag,
            dest=f"pc_{field}",
            type=quantity(kind),
            default=PASSIVITY_LAYER[field],  # PassivityLayer()'s
            help=f"passivity layer: {field.replace('_', ' ')}, {unit} (default %(default)s)",
        )
    g.add_argument(
        "--input-limit",
        type=quantity("torque_limit"),
        default=None,
        help="valid |tau_desired|, |tau_measured| at most this, N*m (default 10 x --tau-max)",
    )
    g.add_argument(
        "--fault-hold-samples",
        type=count(0, 10**6),
        default=None,
        help="invalid samples in a row bridged by holding the last valid input "
        "(default: 5 ms of samples); one more latches the fault",
    )


def runtime_options(a: argparse.Namespace) -> dict:
    """The keyword arguments of :func:`~sea_design.export.design_export` for the runtime flags."""
    layer = None
    if getattr(a, "passivity_layer", False):
        # lazy: keeps --help free of the design stack
        from ..discrete.passivity_layer import PassivityLayer

        layer = PassivityLayer(
            a.pc_energy_tolerance,
            a.pc_energy_capacity,
            a.pc_max_attenuation,
            a.pc_velocity_limit,
        )
    hold = getattr(a, "fault_hold_samples", None)
    if hold is not None and hold < 0:
        raise UsageError("sea-design: --fault-hold-samples must be >= 0")
    return {
        "passivity_layer": layer,
        "input_limit": getattr(a, "input_limit", None),
        "fault_hold_samples": hold,
    }


def check_option_literals(
    precision: str, actuator: Actuator, rate_hz: float, alpha: float | None, runtime: dict
) -> None:
    """Refuse, before the design, an option whose number the C type cannot hold.

    ``--tau-max``, ``--input-limit``, ``--alpha`` and the passivity layer's
    options (with the reciprocals the step multiplies by) are written into
    the C as literals of ``precision``; each must be finite and 0 or of normal
    magnitude (:func:`sea_design.export.render.check_runtime_literals`; the
    whole design is checked again when it is rendered).
    """
    # lazy: keeps --help free of the design stack
    from .. import discrete, export

    spec = runtime.get("passivity_layer")
    layer = None if spec is None else discrete.passivity_layer.layer_design(spec, actuator, rate_hz)
    limit = runtime.get("input_limit")
    export.render.check_runtime_literals(
        export.render.validate_precision(precision),
        tau_max=actuator.tau_max,
        input_limit=discrete.design.default_input_limit(actuator.tau_max)
        if limit is None
        else limit,
        alpha=alpha,
        layer=layer,
    )


def design_export(*args: Any, **kwargs: Any) -> ExportBundle:
    """:func:`sea_design.export.design_export`, imported when a run reaches it.

    The one computing entry point of ``export-c`` (tests replace it to prove
    that bad input is refused before the design).
    """
    from ..export import design_export as compute  # lazy: keeps --help free of the design stack

    return compute(*args, **kwargs)


def run(a: argparse.Namespace) -> int:
    # lazy: keeps --help free of the design stack
    from .. import export, model, passivity, pipeline

    if a.wq is None and not getattr(a, "q_synth", False):
        raise UsageError("sea-design export-c: the following arguments are required: --wq")
    prefix = export.validate_prefix(a.name)  # InvalidParameter naming "name": exit 2
    _protect_inputs(a, prefix)
    # cheap checks before the (slower) design
    export.check_output_dir(a.output, a.force)
    act = actuator_from_args(a)
    q_synth = getattr(a, "q_synth", False)
    implemented_q = getattr(a, "model", "continuous") == "implemented"
    if implemented_q and not q_synth:
        raise UsageError("sea-design export-c: --model implemented needs --q-synth")
    if getattr(a, "env_damping", None) is not None and not implemented_q:
        raise UsageError("sea-design export-c: --env-damping needs --q-synth --model implemented")
    if q_synth and a.method == "implemented" and not implemented_q:
        # the continuous synthesis poses eq. (5) without the D filter the implemented
        # tuning chose; --model implemented synthesizes for those gains
        raise UsageError(
            "sea-design export-c: --method implemented does not model --q-synth "
            "(use --q-synth --model implemented)"
        )
    runtime = runtime_options(a)
    check_option_literals(a.precision, act, a.rate, a.alpha, runtime)
    if implemented_q and a.alpha is not None:
        raise UsageError(
            "sea-design export-c: --alpha is not used with --q-synth --model implemented"
        )
    extra = {"q_model": "implemented", "env_damping": a.env_damping} if implemented_q else {}
    rob = _robust_demand(a, act, pipeline)
    if rob is not None:
        extra["robust"] = {"uncertainty": rob.box, "bandwidth_band": rob.bandwidth_band}
    bundle = design_export(
        act,
        a.wd,
        a.zd,
        export.SYNTHESIZE if q_synth else model.gains.DobFilter(a.wq, a.zq),
        rate_hz=a.rate,
        alpha=a.alpha,
        d_filter_hz=a.d_filter_hz,
        method="implemented" if implemented_q else a.method,
        solver=a.solver,
        allow_nonpassive=a.allow_nonpassive,
        peak_db=a.peak_db,
        **runtime,
        **extra,
    )
    robust_rows: list[tuple[str, str, str]] = []
    if rob is not None:
        robust_cert = passivity.certify_deployed_robust(
            bundle.design, rob.box, precision=a.precision
        )
        bundle, robust_rows = _with_robust(bundle, robust_cert)
    files = export.render_export(bundle, prefix, a.precision)
    written = export.write_export(a.output, files, force=a.force)
    d, prov = bundle.design, bundle.provenance
    al = prov["alpha"]
    rows = [("K_P", f"{d.kp:.6g}", "-"), ("K_D", f"{d.kd:.6g}", "s")]
    if q_synth:
        cert = prov["q_synthesis"]["certified"]
        if implemented_q:
            b_env = prov["q_synthesis"]["implemented"]["env_damping"]
            cert = f"{cert} (the loop that runs, B = {b_env:.6g})"
        rows += [
            (
                "Q",
                f"{len(d.q_stages)} sections",
                f"synthesized, Q(0) = {d.q_dc:.6g}, certified: {cert}",
            ),
            ("alpha", f"{d.alpha:.6g}", al["source"]),
        ]
    else:
        rows.append(
            ("alpha", f"{d.alpha:.6g}", f"{al['source']}; passive (delay-free): {al['passive']}")
        )
    rows += [
        ("rate", f"{d.rate_hz:.6g}", "Hz"),
        ("D filter", f"{d.d_filter_hz:.6g}", "Hz"),
        ("prewarp", f"{d.prewarp_hz:.6g}", "Hz"),
        ("precision", a.precision, ""),
        *_implemented_rows(bundle.pd),
        *robust_rows,
        _layer_row(d),
    ]
    what = " (synthesized Q)" if q_synth else ""
    print_table(
        rows, title=f"exported {prefix}{what} to {a.output}: " + ", ".join(p.name for p in written)
    )
    print(f"  {actuator_line(act)}")
    for note in prov["passivity"].get("notes", []):
        print(f"  note: {note}")
    return 0


def _robust_demand(a: argparse.Namespace, act: Actuator, pipeline: Any):
    """The box of --uncertainty/--delay-ms (None without them); needs --method implemented."""
    prog = "sea-design export-c"
    if a.uncertainty is None and a.delay_ms is None:
        if a.bandwidth_band is not None:
            raise UsageError(
                f"{prog}: --bandwidth-band needs --uncertainty or --delay-ms",
                field="bandwidth_band",
            )
        return None
    flag = "--uncertainty" if a.uncertainty is not None else "--delay-ms"
    if a.method != "implemented" or getattr(a, "q_synth", False):
        raise UsageError(
            f"{prog}: {flag} needs --method implemented (the gains and the certificate of the "
            "loop that runs), without --q-synth",
            field="uncertainty" if a.uncertainty is not None else "delay_ms",
        )
    spec = box_spec(a.uncertainty, a.delay_ms, prog)
    band = {}
    if a.bandwidth_band is not None:
        band["bandwidth_band"] = parse_bandwidth_band(a.bandwidth_band, prog)
    return pipeline.robust_from_spec(act, spec, source="--uncertainty/--delay-ms", **band)


def _with_robust(bundle: ExportBundle, c: Any) -> tuple[ExportBundle, list]:
    """The robust certificate ``c`` of the exported controller in the provenance
    (design.json), and as table rows."""
    prov = {**bundle.provenance, "deployed_loop_robust": c.to_dict()}
    if not c.ok or c.b_star is None:
        return replace(bundle, provenance=prov), [("robust b*", "-", f"failed: {c.error}")]
    br, mg = c.b_star, c.delay_margin
    w = br.witness
    rows = [
        (
            "robust b*",
            f"{br.upper:.6g}",
            f"N*m*s/rad, every plant and delay of the box (> {br.lower:.6g} at {w.text()})",
        ),
        (
            "robust delay margin",
            "-" if mg is None or mg.lower is None else f"{mg.lower * 1e3:.4g}",
            f"ms at B = {c.contact_damping:g}" if mg is not None else "not computed",
        ),
        ("robust contact", "-" if c.contact is None else c.contact.verdict, "human contact"),
    ]
    return replace(bundle, provenance=prov), rows


def _protect_inputs(a: argparse.Namespace, prefix: str) -> None:
    """No file of the export replaces an input of the run (--actuator), --force or not."""
    protect_inputs({"actuator": getattr(a, "actuator", None)})
    names = (f"{prefix}.c", f"{prefix}.h", f"{prefix}_design.c", f"{prefix}_design.h")
    check_folder_inputs(a.output, (*names, "Makefile", "example_main.c", "design.json"))


def _implemented_rows(pd) -> list[tuple[str, str, str]]:
    if pd.method != "implemented":
        return [
            ("tuning", pd.method, "delay-free model (--method implemented: the loop that runs)")
        ]
    return [
        ("tuning", "implemented", f"at {pd.rate_hz:g} Hz, T_i={pd.ti:g} s, T_o={pd.to:g} s"),
        ("bandwidth", f"{pd.bandwidth_hz_achieved:.6g}", "Hz (implemented loop)"),
        ("peak", f"{pd.peak_db_achieved:+.4f}", f"dB (target {pd.peak_db:+.4f})"),
    ]


def _layer_row(d) -> tuple[str, str, str]:
    if d.passivity_layer is None:
        return ("passivity layer", "off", "use --passivity-layer for PREFIX_step_pc")
    par = d.passivity_layer.parameters
    return (
        "passivity layer",
        "on",
        f"PREFIX_step_pc; tolerance {par.energy_tolerance:g} J, capacity "
        f"{par.energy_capacity:g} J, max attenuation {par.max_attenuation:g}",
    )
