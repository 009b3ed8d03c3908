"""Robust implemented tuning: one (K_P, K_D) for every plant of a box and every delay.

The nominal implemented tuning (:mod:`sea_design.tuning.implemented`) meets the
demand on the nominal plant only. Here the gains are chosen so that, on the
loop that runs (the exported controller, built on the *nominal* model, on the
ZOH plant of each true plant with its delays), for every plant of an
:class:`~sea_design.passivity.robust_box.UncertaintyBox` in j_m, b_m, k and
every total delay T_d of an interval (split T_i : T_o in the actuator's ratio):

* the first −3 dB crossing stays within ±``bandwidth_band`` of the demand, and
* the resonant peak stays ≤ the nominal target + ``peak_tol_db``,
* and the loop is stable (spectral radius of the closed-loop matrix < 1).

Method. With v_s(x) = max(|f_bw,s/f_d − 1|/band, (P_s − P)/tol) (≤ 1 on plant s
means "met") the gains minimize max_s v_s over a scenario set: the 16 corners
of the (j_m, b_m, k, T_d) box and its centre. Only two unknowns, so this is a
bounded derivative-free minimax (a scan of the gain box, then Nelder–Mead on
the max). The result is verified on a larger set (81 deterministic points:
corners, edge midpoints, 2- and 3-face centres, the centre; plus ``n_random``
seeded uniform plants); the worst violator is added to the scenarios and the
minimax re-solved until the verification passes, or the design is refused
(:class:`~sea_design.errors.InfeasibleDesign`, ``constraint="robust"``, naming
the binding plant and its violation). This is verified on the sampled plants,
not proven for every plant of the box; the :class:`RobustTuning` record says so.
Every measurement is :class:`~sea_design.model.sampled.SampledLoop`. The D
filter follows the default rule of ``discretize`` at the gains, as the
nominal tuning's does.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any, Literal

import numpy as np

from .._units import TWO_PI
from ..discrete.design import discretize
from ..errors import InfeasibleDesign, InvalidParameter, SeaDesignError
from ..model.actuator import Actuator
from ..model.gains import DobFilter, PDGains
from ..model.sampled import SampledLoop, controller_state_space, sampled_loop, zoh_plant
from ..passivity.certify import alpha_max
from ..passivity.robust_box import UncertaintyBox, UncertaintySpec
from .implemented_nlp import ALPHA_TOL
from .robust_proof import TuningProof, prove_tuning
from .robust_result import Binding, RobustTuning
from .stability import certify_loop_stability

__all__ = [
    "RobustTuning",
    "robust_gains",
    "robust_design",
    "box_with_delay",
    "verification_plants",
    "PEAK_TOL_DB",
    "ROBUST_OPTIONS",
]

#: The keywords of a robust tuning beyond the box (see :func:`robust_gains`).
ROBUST_OPTIONS = ("bandwidth_band", "peak_tol_db", "n_random", "seed", "max_rounds")
#: Default allowance of the peak over its target on every plant, dB.
PEAK_TOL_DB = 0.1
#: Deterministic + random verification plants (81 + this many by default).
N_RANDOM = 160
#: Violation assigned to an unstable loop or an inadmissible design (finite, for Nelder–Mead).
_BAD = 1e3
_KEYS = ("jm", "bm", "k", "delay")


def box_with_delay(
    actuator: Actuator, uncertainty: UncertaintySpec | None, delay_s: object = None
) -> UncertaintyBox:
    """The box of :class:`UncertaintyBox` with the delay interval ``delay_s`` added.

    ``delay_s`` is (lo, hi) in s, or a relative half-width, parsed as the box's
    ``"delay"`` key (which ``uncertainty`` may carry instead, not both).
    """
    if isinstance(uncertainty, UncertaintyBox):
        if delay_s is None:
            return uncertainty
        spec: dict[str, Any] = {k: getattr(uncertainty, k) for k in _KEYS}
    else:
        spec = dict(uncertainty or {})
    if delay_s is not None:
        if "delay" in spec and not isinstance(uncertainty, UncertaintyBox):
            raise InvalidParameter("delay_s", delay_s, "give the delay in delay_s or in the box")
        spec["delay"] = delay_s
    return UncertaintyBox.from_spec(actuator, spec)


def verification_plants(box: UncertaintyBox, n_random: int = N_RANDOM, seed: int = 0):
    """Deterministic points of the 4-D box (corners, edge midpoints, 2-/3-face centres,
    the centre: 81) and ``n_random`` seeded uniform ones; rows (j_m, b_m, k, T_d)."""
    lo = np.array([getattr(box, k)[0] for k in _KEYS])
    hi = np.array([getattr(box, k)[1] for k in _KEYS])
    grid = np.array(list(itertools.product((0.0, 0.5, 1.0), repeat=4)))
    rng = np.random.default_rng(seed)
    pts = np.vstack([grid, rng.random((int(n_random), 4))])
    return np.unique(lo + (hi - lo) * pts, axis=0)


def _scenarios(box: UncertaintyBox) -> np.ndarray:
    corners = np.array(list(itertools.product(*(getattr(box, k) for k in _KEYS))))
    centre = np.array([[0.5 * sum(getattr(box, k)) for k in _KEYS]])
    return np.unique(np.vstack([corners, centre]), axis=0)


class _Evaluator:
    """v, bandwidth, peak and spectral radius of gains on plants (SampledLoop, cached)."""

    def __init__(self, nominal: Actuator, rate_hz: float, alpha: float, q: DobFilter,
                 f_d: float, target: float, band: float, tol: float, ti_frac: float):  # fmt: skip
        self.nominal, self.rate, self.alpha, self.q = nominal, rate_hz, alpha, q
        self.f_d, self.target, self.band, self.tol, self.ti_frac = f_d, target, band, tol, ti_frac
        self._plants: dict[tuple[float, ...], tuple[Any, Any]] = {}

    def plant(self, p: np.ndarray) -> Actuator:
        jm, bm, k, td = (float(x) for x in p)
        return replace(self.nominal, jm=jm, bm=bm, k=k, ti=td * self.ti_frac,
                       to=td * (1.0 - self.ti_frac))  # fmt: skip

    def _zoh(self, p: np.ndarray) -> tuple[Any, Any]:
        key = tuple(float(x) for x in p)
        if key not in self._plants:
            a = self.plant(p)
            self._plants[key] = (
                zoh_plant(a, self.rate, a.ti),
                zoh_plant(a, self.rate, a.ti + a.to),
            )
        return self._plants[key]

    def metrics(
        self, kp: float, kd: float, plants: np.ndarray, fast: bool = True
    ) -> np.ndarray | None:
        """Rows (v, f_bw Hz, peak dB, spectral radius) per plant; None: not discretizable.

        ``fast``: the SampledLoop formula (the same realization and ZOH plants) with
        the crossing and the peak searched for all plants at once (bisection,
        golden section); otherwise one :class:`SampledLoop` per plant (its own search).
        """
        try:
            design = discretize(self.nominal, PDGains(kp, kd), self.alpha, self.q, self.rate)
        except SeaDesignError:
            return None
        ss = controller_state_space(design)
        loops = [SampledLoop(self.rate, *self._zoh(p), ss) for p in plants]
        rho = np.array([lp.spectral_radius() for lp in loops])
        if fast:
            bw, pk = self._search(ss, plants)
        else:
            bw = np.array([lp.bandwidth_hz() for lp in loops])
            pk = np.array([lp.peak_db() for lp in loops])
        with np.errstate(invalid="ignore"):
            v = np.maximum(np.abs(bw / self.f_d - 1.0) / self.band, (pk - self.target) / self.tol)
        v = np.where((rho < 1.0) & np.isfinite(v), v, _BAD + rho)
        return np.column_stack([v, bw, pk, rho])

    def _search(self, ss: Any, plants: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """First −3 dB crossing (Hz) and peak (dB) of every plant's loop, vectorized."""
        zs = [t for p in plants for t in self._zoh(p)]
        n = max(max(len(t.num), len(t.den)) for t in zs)
        co = [
            np.array([np.pad(getattr(t, a), (0, n - len(getattr(t, a)))) for t in zs[j::2]])
            for j in (0, 1)
            for a in ("num", "den")
        ]  # fmt: skip  (P_i num, den, P_y num, den)

        def pv(c: np.ndarray, zi: np.ndarray) -> np.ndarray:  # Horner in z^-1, per plant
            acc = np.zeros(zi.shape, dtype=complex)
            for k in range(c.shape[1] - 1, -1, -1):
                acc = acc * zi + c[:, k, None]
            return acc

        def mag(f: np.ndarray, kr: Any = None, ky: Any = None) -> np.ndarray:
            """|T| at f (Hz), shape (plants, points); kr, ky: controller at f if shared."""
            f = np.broadcast_to(np.atleast_2d(f), (len(plants), np.atleast_2d(f).shape[1]))
            if kr is None:
                h = ss.response(TWO_PI * f.ravel(), self.rate)[:, 0, :].reshape(f.shape + (2,))
                kr, ky = h[..., 0], -h[..., 1]
            zi = np.exp(-1j * TWO_PI * f / self.rate)
            p_i, p_y = pv(co[0], zi) / pv(co[1], zi), pv(co[2], zi) / pv(co[3], zi)
            return np.abs(p_i * kr / (1.0 + p_y * ky))

        grid = np.geomspace(1e-3, 0.5 * self.rate * (1 - 1e-9), 1501)
        hg = ss.response(TWO_PI * grid, self.rate)[:, 0, :]
        ref = mag(np.zeros((1, 1)))[:, 0]
        h = mag(grid[None, :], hg[None, :, 0], -hg[None, :, 1])
        level = ref / math.sqrt(2.0)
        below = h < level[:, None]
        has = below.any(axis=1)
        i = np.argmax(below, axis=1)
        lo = np.where(i > 0, grid[np.maximum(i - 1, 0)], 0.0)
        hi = grid[i]
        for _ in range(32):  # 2^-32 of a grid step (0.7 %): ~2e-12 relative
            mid = 0.5 * (lo + hi)
            above = mag(mid[:, None])[:, 0] >= level
            lo, hi = np.where(above, mid, lo), np.where(above, hi, mid)
        bw = np.where(has, 0.5 * (lo + hi), math.inf)
        j = np.argmax(h, axis=1)
        a, b = grid[np.maximum(j - 1, 0)], grid[np.minimum(j + 1, grid.size - 1)]
        g = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(30):  # 0.618^30 ~ 5e-7 of two grid steps: a flat maximum
            c, d = b - g * (b - a), a + g * (b - a)
            m = mag(np.column_stack([c, d]))
            left = m[:, 0] > m[:, 1]
            a, b = np.where(left, a, c), np.where(left, d, b)
        top = np.maximum(h[np.arange(len(plants)), j], mag(0.5 * (a + b)[:, None])[:, 0])
        return bw, 20.0 * np.log10(top / ref)

    def worst(self, kp: float, kd: float, plants: np.ndarray) -> float:
        m = self.metrics(kp, kd, plants)
        return 2.0 * _BAD if m is None else float(m[:, 0].max())


def _minimax(ev: _Evaluator, plants: np.ndarray, x0: tuple[float, float],
             bounds: tuple[tuple[float, float], tuple[float, float]], scan: bool):  # fmt: skip
    """argmin over (K_P, K_D) in ``bounds`` of the worst v over ``plants``."""
    from scipy.optimize import minimize

    sc = np.array([max(b[1], 1e-12) for b in bounds])

    def f(u: np.ndarray) -> float:
        return ev.worst(float(u[0] * sc[0]), float(u[1] * sc[1]), plants)

    starts = [np.asarray(x0) / sc]
    if scan:  # a coarse scan of the gain box, for a start away from the nominal one
        grid = [
            np.array(u) for u in itertools.product(np.linspace(0, 1, 7), np.linspace(0.1, 1, 10))
        ]
        vals = [f(u) for u in grid]
        starts.append(grid[int(np.argmin(vals))])
    best: tuple[float, np.ndarray] | None = None
    for u0 in starts:
        h = np.where(u0 > 0.9, -0.03, 0.03)  # the initial simplex inside the unit box
        r = minimize(f, u0, method="Nelder-Mead", bounds=[(0.0, 1.0), (0.0, 1.0)],
                     options={"xatol": 1e-5, "fatol": 1e-5, "maxfev": 400,
                              "initial_simplex": [u0, u0 + [h[0], 0], u0 + [0, h[1]]]})  # fmt: skip
        if best is None or r.fun < best[0]:
            best = (float(r.fun), np.asarray(r.x))
    assert best is not None
    return float(best[1][0] * sc[0]), float(best[1][1] * sc[1]), best[0]


def _worst_record(ev: _Evaluator, m: np.ndarray, plants: np.ndarray) -> dict[str, Any]:
    i = int(np.argmax(m[:, 0]))
    bw_err = np.abs(m[:, 1] / ev.f_d - 1.0)
    j = int(np.argmax(bw_err))
    v, bw, pk, rho = m[i]
    if rho >= 1.0:
        binding: Binding = "stability"
    else:
        binding = (
            "bandwidth" if abs(bw / ev.f_d - 1.0) / ev.band >= (pk - ev.target) / ev.tol else "peak"
        )
    return {
        "index": i,
        "violation": float(v),
        "binding": binding,
        "plant": {k: float(x) for k, x in zip(_KEYS, plants[i], strict=True)},
        "bandwidth_hz": float(bw),
        "peak_db": float(pk),
        "worst_bandwidth_error": float(bw_err[j]),
        "worst_bandwidth_hz": float(m[j, 1]),
        "worst_peak_db": float(m[:, 2].max()),
        "worst_spectral_radius": float(m[:, 3].max()),
    }


def _refuse(ev: _Evaluator, kp: float, kd: float, w: dict[str, Any], why: str) -> InfeasibleDesign:
    p = w["plant"]
    return InfeasibleDesign(
        f"no gains keep the bandwidth within +-{100 * ev.band:g} % of {ev.f_d:g} Hz and the peak "
        f"<= {ev.target:+.3f} dB + {ev.tol:g} dB on every plant ({why}); binding plant "
        f"jm={p['jm']:.6g} bm={p['bm']:.6g} k={p['k']:.6g} T_d={1e3 * p['delay']:.4g} ms: "
        f"{w['binding']} (bandwidth {w['bandwidth_hz']:.4g} Hz, peak {w['peak_db']:+.3f} dB, "
        f"normalized violation {w['violation']:.3g} > 1) with the best gains K_P={kp:.6g}, "
        f"K_D={kd:.6g}, whose worst bandwidth error is "
        f"{100 * w['worst_bandwidth_error']:.3g} % and worst peak {w['worst_peak_db']:+.3f} dB; "
        "widen bandwidth_band or narrow the box",
        constraint="robust",
        **{"kp": kp, "kd": kd, "violation": w["violation"], "jm": p["jm"], "bm": p["bm"],
           "k": p["k"], "delay_s": p["delay"], "worst_bandwidth_error": w["worst_bandwidth_error"],
           "worst_peak_db": w["worst_peak_db"]},
    )  # fmt: skip


def _prove(ev: _Evaluator, kp: float, kd: float, box: UncertaintyBox, prove: bool):
    """The box proof of gains that passed the sampled verification (None: not asked, or a
    box of one plant and one delay, which the verification already decides)."""
    point = all(lo == hi for lo, hi in (box.jm, box.bm, box.k, box.delay))
    if not prove or point:
        return None
    design = discretize(ev.nominal, PDGains(kp, kd), ev.alpha, ev.q, ev.rate)
    return prove_tuning(design, box, ev.ti_frac, ev.f_d, ev.band, ev.target + ev.tol)


def _guarantee(n_verify: int, n_random: int, seed: int, proof: TuningProof | None) -> str:
    sampled = (
        f"verified on {n_verify} sampled plants of the box (its corners, edge midpoints, face "
        f"centres and centre, and {n_random} uniform ones with seed {seed})"
    )
    if proof is not None and proof.proven:
        return (
            f"{sampled}, and proven for every plant and delay of the box: band, peak and "
            f"stability by a branch-and-bound cover ({proof.cells} cells)"
        )
    why = "not attempted" if proof is None else f"{proof.failed}: {proof.status}"
    return (
        f"{sampled}, not proven for every plant (box proof {why}); stability by float "
        "eigenvalues per plant (exact proof on the nominal plant only)"
    )


def robust_gains(
    nominal: Any,
    actuator: Actuator,
    box: UncertaintyBox,
    *,
    q: DobFilter,
    bandwidth_band: float = 0.05,
    peak_tol_db: float = PEAK_TOL_DB,
    kp_max: float | None = None,
    kd_max: float | None = None,
    n_random: int = N_RANDOM,
    seed: int = 0,
    max_rounds: int = 6,
    prove: bool = True,
) -> tuple[float, float, RobustTuning]:
    """Gains meeting the band and the peak on every scenario and verification plant.

    Parameters
    ----------
    nominal : PDDesign
        The nominal implemented design (its α, rate, target peak, and the start).
    actuator : Actuator
        The nominal plant (the controller's model) with its delays (their ratio
        splits every T_d).
    box : UncertaintyBox
        True plants (j_m, b_m, k) and total delays (s).
    q : DobFilter
    bandwidth_band : float
        Allowed relative bandwidth error, in (0, 1).
    peak_tol_db : float
        Allowance of the peak over the nominal target, dB (> 0).
    kp_max, kd_max : float, optional
        Upper gain limits (–, s); default 3·max(K_P⁰, 1) and 2·max(K_D⁰, j_m ω_d/k).
    n_random, seed : int
        Random verification plants and their seed.
    max_rounds : int
        Minimax solves before a refusal.
    prove : bool
        After the sampled verification, prove the band, the peak and stability for
        every plant and delay of the box (:func:`.robust_proof.prove_tuning`); a
        refuted plant joins the scenarios and the minimax is solved again.

    Returns
    -------
    (kp, kd, RobustTuning)

    Raises
    ------
    InfeasibleDesign
        ``constraint="robust"``: the minimax's worst violation exceeds 1, or the
        verification still fails after ``max_rounds``; names the binding plant.
    """
    band = float(bandwidth_band)
    if not (math.isfinite(band) and 0.0 < band < 1.0):
        raise InvalidParameter("bandwidth_band", bandwidth_band, "must lie in (0, 1)")
    tol = float(peak_tol_db)
    if not (math.isfinite(tol) and tol > 0.0):
        raise InvalidParameter("peak_tol_db", peak_tol_db, "must be finite and > 0 (dB)")
    for name, val, low in (
        ("n_random", n_random, 0),
        ("seed", seed, 0),
        ("max_rounds", max_rounds, 1),
    ):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < low:
            raise InvalidParameter(name, val, f"must be an integer >= {low}")
    total = actuator.total_delay
    if box.delay[1] > 0.0 and total <= 0.0:
        raise InvalidParameter(
            "delay_s", box.delay, "the actuator has no delays: its T_i/T_o ratio splits T_d"
        )
    frac = actuator.ti / total if total > 0.0 else 0.5
    f_d = float(nominal.bandwidth_hz)
    ev = _Evaluator(actuator, float(nominal.rate_hz), float(nominal.alpha), q, f_d,
                    float(nominal.peak_db), band, tol, frac)  # fmt: skip
    scale_kd = actuator.jm * TWO_PI * f_d / actuator.k
    bounds = (
        (0.0, float(kp_max) if kp_max is not None else 3.0 * max(nominal.kp, 1.0)),
        (0.0, float(kd_max) if kd_max is not None else 2.0 * max(nominal.kd, scale_kd)),
    )
    scen = _scenarios(box)
    verify = verification_plants(box, n_random, seed)
    kp, kd = float(nominal.kp), float(nominal.kd)
    proof: TuningProof | None = None
    for rnd in range(1, int(max_rounds) + 1):
        kp, kd, j = _minimax(ev, scen, (kp, kd), bounds, scan=rnd == 1)
        if j > 1.0:
            m = ev.metrics(kp, kd, scen)
            assert m is not None
            raise _refuse(
                ev, kp, kd, _worst_record(ev, m, scen), f"minimax over {len(scen)} scenarios"
            )
        m = ev.metrics(kp, kd, verify, fast=False)
        assert m is not None
        w = _worst_record(ev, m, verify)
        if w["violation"] > 1.0:
            scen = np.vstack([scen, verify[w["index"]]])
            continue
        proof = _prove(ev, kp, kd, box, prove)
        if proof is None or proof.status != "refuted" or proof.counterexample is None:
            break
        c = proof.counterexample  # a plant of the box the cover refuted: one more scenario
        scen = np.vstack([scen, [c.jm, c.bm, c.k, c.delay_s]])
    else:
        why = f"verification on {len(verify)} plants after {max_rounds} rounds"
        if w["violation"] <= 1.0 and proof is not None and proof.counterexample is not None:
            c = proof.counterexample
            why = (
                f"box proof ({proof.failed}) refuted after {max_rounds} rounds, last at "
                f"jm={c.jm:.6g} bm={c.bm:.6g} k={c.k:.6g} T_d={c.delay_s * 1e3:.4g} ms"
            )
        raise _refuse(ev, kp, kd, w, why)
    record = RobustTuning(
        method=f"minimax of max(|f_bw/f_d - 1|/band, (peak - target)/tol) over {len(scen)} "
        "scenarios (box corners x delay ends, centre, worst verification plants) by a gain "
        "scan and bounded Nelder-Mead (scipy), verified on SampledLoop",
        box=box,
        ti_fraction=frac,
        bandwidth_band=band,
        peak_target_db=ev.target,
        peak_tol_db=tol,
        scenario_count=len(scen),
        verified_plants=len(verify),
        rounds=rnd,
        seed=int(seed),
        worst_bandwidth_error=w["worst_bandwidth_error"],
        worst_bandwidth_hz=w["worst_bandwidth_hz"],
        worst_peak_db=w["worst_peak_db"],
        worst_spectral_radius=w["worst_spectral_radius"],
        worst_violation=w["violation"],
        binding_plant=w["plant"],
        binding=w["binding"],
        guarantee=_guarantee(len(verify), int(n_random), int(seed), proof),
        proof=proof,
    )
    return kp, kd, record


def robust_design(
    retune: Callable[[float | Literal["max"]], Any],
    actuator: Actuator,
    box: UncertaintyBox,
    alpha: float | Literal["max"],
    q: DobFilter,
    **options: Any,
) -> Any:
    """The robust PDDesign: :func:`robust_gains` from the nominal design ``retune(alpha)``.

    The returned design is the nominal one with the robust gains, re-measured on
    the nominal plant (``bandwidth_hz_achieved``, ``peak_db_achieved``, exact
    stability) and ``robust`` set. With ``alpha="max"`` the DOB gain is the
    nominal fixed point's, lowered (and everything re-tuned) while the robust
    gains' certified delay-free α_max is below it, so that α ≤ α_max(gains).
    """
    nominal = retune(alpha)
    for _ in range(6):
        kp, kd, rec = robust_gains(nominal, actuator, box, q=q, **options)
        a_max = alpha_max(actuator.without_delays(), PDGains(kp, kd), q.cutoff_hz, q.damping).alpha
        if alpha != "max":
            break
        if a_max is None:
            raise InfeasibleDesign(
                f"alpha='max': no DOB gain is passive with the robust K_P={kp:.6g}, K_D={kd:.6g}",
                constraint="passivity",
            )
        if a_max >= nominal.alpha:
            break
        nominal = retune(float(a_max) - 0.5 * ALPHA_TOL)
    else:
        raise InfeasibleDesign(
            "alpha='max': the robust gains' alpha_max stayed below the alpha they were tuned "
            "for; give alpha explicitly",
            constraint="alpha",
        )
    design = discretize(actuator, PDGains(kp, kd), nominal.alpha, q, nominal.rate_hz)
    loop = sampled_loop(design, actuator)
    stab = certify_loop_stability(design, actuator, loop)
    if not stab.stable:
        raise InfeasibleDesign(
            f"the robust gains K_P={kp:.6g}, K_D={kd:.6g} do not stabilize the nominal loop "
            f"(spectral radius {stab.spectral_radius:.6f})",
            constraint="robust",
        )
    source = nominal.alpha_source if alpha != "max" else (
        "nominal alpha_max fixed point, kept <= the certified alpha_max of the robust gains"
    )  # fmt: skip
    return replace(
        nominal,
        kp=kp,
        kd=kd,
        omega_c=math.sqrt(actuator.k * (1.0 + kp) / actuator.jm),
        bandwidth_hz_achieved=float(loop.bandwidth_hz()),
        peak_db_achieved=float(loop.peak_db()),
        peak_hz=float(loop.peak_hz()),
        d_filter_hz=design.d_filter_hz,
        d_filter_tau=design.d_filter_tau,
        alpha_source=source,
        alpha_max=None if a_max is None else float(a_max),
        stability=stab,
        robust=rec,
    )
