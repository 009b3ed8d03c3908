"""The NLP of ``method="implemented"``: its parametric CasADi template, the start, the refusals.

See :mod:`sea_design.tuning.implemented` for the problem statement. One IPOPT
solver is built per *structure* (the delays' whole-sample counts, with or
without DOB, the D-filter mode, feasibility or lowest-peak problem) and cached
for the process; the actuator, rate, α, Q, demand, target peak, plant
coefficients and guard frequencies are its parameters. The start is a coarse
NumPy scan of the −3 dB contour at ω_d in the (K_P, K_D) plane, evaluated with
the same :class:`~sea_design.tuning.loop_model.LoopModel`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace
from functools import cached_property, lru_cache
from typing import Any, Literal

import numpy as np

from .._units import TWO_PI
from .._validate import positive
from ..discrete.design import discretize
from ..errors import InfeasibleDesign, InvalidParameter
from ..model.actuator import Actuator
from ..model.gains import DobFilter, PDGains
from .loop_model import LoopModel, PlantPolynomial, delay_free_peak_db, hn_bandwidth
from .paper import tune_paper as tune_pd
from .problem import GainProblem
from .stability import loop_verdict

__all__ = [
    "Demand",
    "Solution",
    "make_demand",
    "solve_demand",
    "resolve_demand",
    "check_solution",
    "implemented_gain_problem",
    "target_peak_db",
    "DFilter",
    "ALPHA_TOL",
    "N_GUARDS",
    "NLP_TOL",
]

#: Width of the α fixed point's acceptance band: 0 ≤ α_max(g(α)) − α ≤ ALPHA_TOL.
ALPHA_TOL = 1e-6
#: Guard frequencies of the peak constraint (other local maxima kept ≤ P).
N_GUARDS = 3
#: IPOPT tolerance of the implemented NLP (its constraints are in dB and in ω_d units).
NLP_TOL = 1e-10
_LOG2_DB = 10.0 * math.log10(2.0)  # a −3.0103 dB crossing means 20 log10 |T| = −_LOG2_DB
_FIXED = ("jm", "bm", "k", "period", "alpha", "q0", "q1", "fd", "wd", "peak", "kds")

DFilter = float | Literal["free"] | None
Kind = Literal["match", "lowest", "highest"]


@dataclass(frozen=True)
class _Structure:
    """What fixes the NLP's expression graph (everything else is a parameter)."""

    plant_input: tuple[int, int, int]
    plant_measured: tuple[int, int, int]
    dob: bool
    d_filter: Literal["default", "fixed", "free"]
    kind: Kind


def _slices(st: _Structure) -> dict[str, slice]:
    sizes = [(n, 1) for n in _FIXED] + [
        ("pi_core", st.plant_input[1]),
        ("pi_den", st.plant_input[2]),
        ("py_core", st.plant_measured[1]),
        ("py_den", st.plant_measured[2]),
        ("guards", N_GUARDS),
    ]
    out, i = {}, 0
    for name, n in sizes:
        out[name] = slice(i, i + n)
        i += n
    return out


@lru_cache(maxsize=32)
def _template(st: _Structure) -> GainProblem:
    """The parametric NLP of one structure, built once per process (IPOPT setup included)."""
    import casadi as ca

    sl = _slices(st)
    n_p = sl["guards"].stop
    p = ca.SX.sym("p", n_p)
    par = {n: p[sl[n].start] for n in _FIXED}

    def elems(name: str) -> tuple[Any, ...]:
        return tuple(p[i] for i in range(sl[name].start, sl[name].stop))

    free = st.d_filter == "free"
    n_x = 3 + int(free) + int(st.kind != "match")
    x = ca.SX.sym("x", n_x)
    kp, kd, wp = x[0], x[1] * par["kds"], x[2] * par["wd"]
    fd = x[3] / par["period"] if free else (par["fd"] if st.d_filter == "fixed" else None)
    model = LoopModel(
        par["jm"],
        par["bm"],
        par["k"],
        par["period"],
        par["alpha"],
        par["q0"],
        par["q1"],
        fd,
        PlantPolynomial(st.plant_input[0], elems("pi_core"), elems("pi_den")),
        PlantPolynomial(st.plant_measured[0], elems("py_core"), elems("py_den")),
        dob=st.dob,
    )

    def mag2(w: Any) -> Any:
        return model.response(kp, kd, w, ca).abs2()

    level = x[n_x - 1] if st.kind != "match" else par["peak"]
    m2p = mag2(wp)
    g = [
        10.0 * ca.log10(mag2(par["wd"])) + _LOG2_DB,  # -3 dB at w_d
        10.0 * ca.log10(m2p) - level,  # the peak's height
        ca.jacobian(ca.log(m2p), x[2]),  # ... at a stationary point
    ]
    g += [10.0 * ca.log10(mag2(wg)) - level for wg in elems("guards")]
    # the rate rule of discretize: f_bw(H_n) <= rate / 10
    g.append(10.0 * par["period"] * model.prewarp(kp, kd, ca) / TWO_PI - 1.0)
    n_g = len(g)
    lbg = [0.0, 0.0, 0.0] + [-math.inf] * (n_g - 3)
    ubg = [0.0] * n_g
    if st.kind != "match":  # the lowest (highest) global peak with the -3 dB crossing at w_d
        objective: Any = level if st.kind == "lowest" else -level
    elif free:
        # the controller's high-frequency (noise) gain C(s -> inf) = K_P + K_D / tau_f
        objective = (kp + kd * TWO_PI * model.d_filter(kp, kd, ca)) / (
            1.0 + par["kds"] * TWO_PI / par["period"]
        )
    else:
        objective = 0.0
    return GainProblem(
        x=x,
        g=g,
        lbg=lbg,
        ubg=ubg,
        objective=objective,
        p=p,
        options={"ipopt.max_iter": 300},
    )


@dataclass(frozen=True)
class Demand:
    """One implemented tuning problem, validated."""

    actuator: Actuator
    bandwidth_hz: float
    damping: float
    rate_hz: float
    q: DobFilter
    d_filter: DFilter
    peak_db: float
    peak_source: str
    kp_max: float
    kd_max: float

    @property
    def omega_d(self) -> float:
        return TWO_PI * self.bandwidth_hz

    @property
    def kd_scale(self) -> float:
        return self.actuator.jm * self.omega_d / self.actuator.k

    @cached_property
    def plants(self) -> tuple[PlantPolynomial, PlantPolynomial]:
        """The sampled plants (independent of the gains and α: built once a demand)."""
        return LoopModel.plants_of(self.actuator, self.rate_hz)

    def model(self, alpha: float) -> LoopModel:
        fd = self.d_filter if isinstance(self.d_filter, float) else None
        return LoopModel.of(self.actuator, self.rate_hz, alpha, self.q, fd, self.plants)

    def structure(self, model: LoopModel, kind: Kind) -> _Structure:
        mode: Literal["default", "fixed", "free"] = (
            "free"
            if self.d_filter == "free"
            else ("fixed" if isinstance(self.d_filter, float) else "default")
        )
        return _Structure(
            model.plant_input.structure, model.plant_measured.structure, model.dob, mode, kind
        )

    def where(self) -> str:
        a = self.actuator
        return f"at {self.rate_hz:g} Hz with T_i = {a.ti * 1e3:g} ms, T_o = {a.to * 1e3:g} ms"


def target_peak_db(actuator: Actuator, bandwidth_hz: float, damping: float) -> float:
    """Peak of |H_c| of the paper's delay-free corrected design for (ω_d, ζ_d), dB.

    Raises :class:`InfeasibleDesign` when the corrected tuning itself is
    infeasible (it defines what the damping means).
    """
    d = tune_pd(actuator.without_delays(), bandwidth_hz, damping)
    return delay_free_peak_db(actuator, d.kp, d.kd)


@dataclass(frozen=True)
class _Scan:
    kp: np.ndarray
    kd: np.ndarray
    peak_db: np.ndarray
    peak_hz: np.ndarray
    response_above: bool  # no contour: |T(w_d)| stays above -3 dB
    grid_hz: np.ndarray | None = None  # the frequencies of ``response_db``
    response_db: np.ndarray | None = None  # |T| of each contour point on them, dB

    def guards_hz(self, n: int) -> tuple[float, ...]:
        """The other local maxima of contour point ``n`` (the NLP's guards from it; asked
        for the few points a solve starts from, not computed for all)."""
        assert self.grid_hz is not None and self.response_db is not None
        f, h = self.grid_hz, self.response_db[n]
        return _other_maxima(f, h, float(self.peak_hz[n]), float(self.peak_db[n]) - 6.0)


@lru_cache(maxsize=16)
def _grid_hz(rate_hz: float, bandwidth_hz: float, n: int) -> np.ndarray:
    """The demand's frequency grid, Hz (read-only: one array shared by every solve)."""
    f = np.geomspace(min(0.05, bandwidth_hz / 400.0), 0.499 * rate_hz, n)
    f.flags.writeable = False
    return f


def _local_maxima(h: np.ndarray) -> np.ndarray:
    inner = np.flatnonzero((h[1:-1] > h[:-2]) & (h[1:-1] >= h[2:])) + 1
    return inner


def _other_maxima(
    f: np.ndarray, h: np.ndarray, f_peak: float, floor_db: float
) -> tuple[float, ...]:
    """Frequencies of local maxima above ``floor_db`` away from ``f_peak`` (highest first)."""
    idx = [i for i in _local_maxima(h) if h[i] > floor_db and abs(math.log(f[i] / f_peak)) > 0.1]
    idx.sort(key=lambda i: -h[i])
    return tuple(float(f[i]) for i in idx[:N_GUARDS])


def _scan(dm: Demand, model: LoopModel, kp_hint: float, kd_hint: float) -> _Scan:
    """Points of the −3 dB contour at ω_d on a (K_P, K_D) grid, with their peaks (NumPy)."""
    s_kp = max(kp_hint, 1.0)
    kp_axis = np.concatenate([[0.0], np.geomspace(1e-3 * s_kp, 3.0 * s_kp, 48)])
    kd_axis = np.linspace(0.0, 2.0 * max(kd_hint, dm.kd_scale), 301)
    kp_axis = kp_axis[kp_axis <= dm.kp_max]
    kd_axis = kd_axis[kd_axis <= dm.kd_max]
    fd = dm.d_filter if isinstance(dm.d_filter, float) else None
    with np.errstate(all="ignore"):
        r = model.magnitude_db(kp_axis[:, None], kd_axis[None, :], dm.omega_d, fd) + _LOG2_DB
    sg = np.sign(r)
    i, j = np.nonzero(sg[:, :-1] * sg[:, 1:] < 0)
    if i.size == 0:
        above = bool(np.nanmedian(r) > 0)
        return _Scan(*(np.zeros(0),) * 4, above)
    t = r[i, j] / (r[i, j] - r[i, j + 1])
    kp_c = kp_axis[i]
    kd_c = kd_axis[j] + t * (kd_axis[j + 1] - kd_axis[j])
    f = _grid_hz(dm.rate_hz, dm.bandwidth_hz, 300)
    with np.errstate(all="ignore"):
        h = model.magnitude_db(kp_c[:, None], kd_c[:, None], TWO_PI * f[None, :], fd)
    ok = np.all(np.isfinite(h), axis=1)
    ok &= ~np.any(h[:, f < dm.bandwidth_hz * 0.999] < -_LOG2_DB - 1e-9, axis=1)  # first crossing
    h, kp_c, kd_c = h[ok], kp_c[ok], kd_c[ok]
    if kp_c.size == 0:
        return _Scan(*(np.zeros(0),) * 4, False)
    ip = np.argmax(h, axis=1)
    pk = h[np.arange(h.shape[0]), ip]
    return _Scan(kp_c, kd_c, pk, f[ip], False, f, h)


@dataclass(frozen=True)
class Solution:
    kp: float
    kd: float
    d_filter_hz: float
    peak_hz: float
    level_db: float
    x: tuple[float, ...]
    iterations: int
    checked: Any = None  # (design, (stable, degree)) once stability was decided
    guards_hz: tuple[float, ...] = ()  # the guard frequencies of the last solve


def _params(dm: Demand, model: LoopModel, level: float, guards_hz: tuple[float, ...]) -> list:
    fd = dm.d_filter if isinstance(dm.d_filter, float) else 0.0
    fixed = [
        model.jm,
        model.bm,
        model.k,
        model.period_s,
        model.alpha,
        model.q0,
        model.q1,
        fd,
        dm.omega_d,
        level,
        dm.kd_scale,
    ]
    gw = [TWO_PI * g for g in guards_hz][:N_GUARDS]
    gw += [dm.omega_d] * (N_GUARDS - len(gw))  # unused slots: |T(w_d)| = -3 dB < P
    return (
        fixed
        + list(model.plant_input.core)
        + list(model.plant_input.den)
        + list(model.plant_measured.core)
        + list(model.plant_measured.den)
        + gw
    )


def _bounds(dm: Demand, kind: Kind) -> tuple[list, list]:
    f_lo = _grid_hz(dm.rate_hz, dm.bandwidth_hz, 2)[0]
    lbx = [0.0, 0.0, f_lo / dm.bandwidth_hz]
    ubx = [dm.kp_max, dm.kd_max / dm.kd_scale, 0.499 * dm.rate_hz / dm.bandwidth_hz]
    if dm.d_filter == "free":
        # between twice the demand (or 1 % of the rate) and the cap of the default rule
        lbx.append(min(max(2.0 * dm.bandwidth_hz / dm.rate_hz, 0.01), 0.39))
        ubx.append(0.4)
    if kind != "match":
        lbx.append(-math.inf)
        ubx.append(math.inf)
    return lbx, ubx


def _solve(
    dm: Demand,
    model: LoopModel,
    kind: Kind,
    x0: list[float],
    guards_hz: tuple[float, ...],
    *,
    newton: bool = True,
    continuation: bool = False,
) -> tuple[Solution | None, dict]:
    """From ``x0``, guards added until the dense-grid maximum is the peak.

    ``newton``: when the equalities are square (``kind="match"`` without a free D
    filter: the zero objective makes any feasible point a solution), Newton's method
    on them is tried first (:meth:`GainProblem.newton_x`: accepted only inside the
    bounds with every guard and the rate rule met, as IPOPT would accept it; about a
    quarter of an IPOPT solve from a start this close); IPOPT when it is not accepted
    and for the guard re-solves. The lowest (highest) peak from a start on a gain bound
    (the scan's K_P = 0 row, where a refusal's optimum usually is): Newton's method with
    that bound active, accepted only where the bound's multiplier has the sign of an
    optimum (:meth:`GainProblem.newton_x`, ``active``), else IPOPT. ``continuation``:
    ``x0`` solves the demand at another α; when Newton does not converge from it the
    branch has moved, and the result is None (the caller's full solve decides: IPOPT from
    that start either fails, often after a long search, or finds what the full solve
    finds).
    """
    prob = _template(dm.structure(model, kind))
    lbx, ubx = _bounds(dm, kind)
    # the lowest (highest) peak from a start on a gain bound: Newton's method with that
    # bound active, accepted where the bound's multiplier says it stays active
    active = tuple(i for i in (0, 1) if x0[i] in (lbx[i], ubx[i])) if kind != "match" else ()
    guards = list(guards_hz)
    f = _grid_hz(dm.rate_hz, dm.bandwidth_hz, 3000)
    stats: dict = {}
    iters = 0
    for attempt in range(N_GUARDS + 2):
        level = x0[-1] if kind != "match" else dm.peak_db
        p_value = _params(dm, model, level, tuple(guards))
        fast = (
            prob.newton_x(x0=x0, p_value=p_value, lbx=lbx, ubx=ubx, tol=NLP_TOL, active=active)
            if newton and attempt == 0 and (kind == "match" or active)
            else None
        )
        if fast is None and continuation and attempt == 0:
            return None, {"success": False, "return_status": "continuation did not converge"}
        x, stats = fast or prob.solve_x(x0=x0, p_value=p_value, lbx=lbx, ubx=ubx, tol=NLP_TOL)
        iters += int(stats.get("iter_count", 0))
        if not stats.get("success", False):
            return None, stats
        x = [min(max(v, lo), hi) for v, lo, hi in zip(x, lbx, ubx)]  # IPOPT relaxes bounds ~1e-8
        kp, kd, fp = x[0], x[1] * dm.kd_scale, x[2] * dm.bandwidth_hz
        fd_arg = x[3] * dm.rate_hz if dm.d_filter == "free" else None
        lev = x[-1] if kind != "match" else dm.peak_db
        h = model.magnitude_db(kp, kd, TWO_PI * f, fd_arg)
        i = int(np.argmax(h))
        if h[i] <= lev + 1e-6 or abs(math.log(f[i] / fp)) < 0.02:
            fd_used = float(model.d_filter(kp, kd, np, fd_arg))
            sol = Solution(kp, kd, fd_used, fp, lev, tuple(x), iters, guards_hz=tuple(guards))
            return sol, stats
        # another maximum is higher: guard it (replace the weakest guard) and re-solve
        if len(guards) >= N_GUARDS:
            guards.pop()
        guards.insert(0, float(f[i]))
        x0 = x
    return None, {**stats, "return_status": "guards exhausted"}


def _start(dm: Demand, sc: _Scan, n: int, kind: Kind, model: LoopModel) -> list[float]:
    x0 = [float(sc.kp[n]), float(sc.kd[n]) / dm.kd_scale, float(sc.peak_hz[n]) / dm.bandwidth_hz]
    if dm.d_filter == "free":
        x0.append(float(model.d_filter(sc.kp[n], sc.kd[n])) / dm.rate_hz)
    if kind != "match":
        x0.append(float(sc.peak_db[n]))
    return x0


def _binding(dm: Demand, sol: Solution) -> str:
    a = dm.actuator
    if sol.kp <= 1e-6 * max(1.0, dm.kp_max if math.isfinite(dm.kp_max) else 1.0):
        return "kp >= 0"
    if sol.kd <= 1e-6 * dm.kd_scale:
        return "kd >= 0"
    if math.isfinite(dm.kp_max) and sol.kp >= dm.kp_max * (1 - 1e-6):
        return "kp <= kp_max"
    if math.isfinite(dm.kd_max) and sol.kd >= dm.kd_max * (1 - 1e-6):
        return "kd <= kd_max"

    f_bw = hn_bandwidth(a.jm, a.bm, a.k, sol.kp, sol.kd) / TWO_PI
    if f_bw >= 0.1 * dm.rate_hz * (1 - 1e-6):
        return "rate >= 10 f_bw"
    return "loop dynamics (no gain bound active)"


def _exported(dm: Demand, model: LoopModel, kp: float, kd: float, fd: float):
    """These gains discretized as exported (D filter at ``fd`` Hz, the model's α)."""
    gains = PDGains(kp, kd, 1.0 / (TWO_PI * fd))
    return discretize(dm.actuator, gains, float(model.alpha), dm.q, dm.rate_hz)


def _check(dm: Demand, model: LoopModel, kp: float, kd: float, fd: float) -> tuple:
    """(design as exported, its exact verdict (stable, degree): :func:`loop_verdict`) for
    these gains (the realization and spectral radius only where a PDDesign reports them)."""
    design = _exported(dm, model, kp, kd, fd)
    return design, loop_verdict(design, dm.actuator)


def _stable(dm: Demand, model: LoopModel, kp: float, kd: float, fd: float) -> bool:
    """Exact closed-loop stability of these gains as exported (:func:`_check`'s verdict)."""
    return bool(_check(dm, model, kp, kd, fd)[1][0])


def _refuse_peak(dm: Demand, model: LoopModel, sc: _Scan, alpha: float) -> None:
    """The peak demand is not reachable: find the nearest reachable (stable) peak and raise."""
    high = bool(np.all(sc.peak_db < dm.peak_db))
    word, cmp = ("highest", "<=") if high else ("lowest", ">=")
    sign = -1.0 if high else 1.0
    n = int(np.argmin(sign * sc.peak_db))
    kind: Kind = word  # type: ignore[assignment]
    sol, _ = _solve(dm, model, kind, _start(dm, sc, n, kind, model), sc.guards_hz(n))
    fd = dm.d_filter if isinstance(dm.d_filter, float) else None

    def candidates() -> Iterator[tuple[float, float, float, float, str]]:
        """The optimum, then the scan's points (grid peaks), built as they are tried."""
        if sol is not None:
            yield (sol.level_db, sol.kp, sol.kd, sol.d_filter_hz, _binding(dm, sol))
        for m in np.argsort(sign * sc.peak_db):
            kp, kd = float(sc.kp[m]), float(sc.kd[m])
            yield (float(sc.peak_db[m]), kp, kd, float(model.d_filter(kp, kd, np, fd)),
                   "scan estimate")  # fmt: skip

    stable = next((c for c in candidates() if _stable(dm, model, c[1], c[2], c[3])), None)
    if stable is None:
        raise InfeasibleDesign(
            f"{dm.where()} (alpha = {alpha:.4g}), no gains with the -3 dB crossing at "
            f"{dm.bandwidth_hz:g} Hz stabilize the loop",
            constraint="stability",
            bandwidth_hz=dm.bandwidth_hz,
            alpha=alpha,
        )
    best, kp, kd, _, binding = stable
    nearest = (math.floor if high else math.ceil)(best * 1e3) / 1e3
    raise InfeasibleDesign(
        f"{dm.where()} (alpha = {alpha:.4g}), the {word} peak reachable with a "
        f"{dm.bandwidth_hz:g} Hz bandwidth and a stable loop is {best:+.4f} dB (binding: "
        f"{binding}); the demand asks for {dm.peak_db:+.4f} dB ({dm.peak_source}); demand "
        f"peak_db {cmp} {nearest:.3f} dB, or change the damping or the bandwidth",
        constraint="peak",
        **{
            f"{word}_peak_db": best,
            "target_peak_db": dm.peak_db,
            "bandwidth_hz": dm.bandwidth_hz,
            "alpha": alpha,
            "kp": kp,
            "kd": kd,
        },
    )


def solve_demand(
    dm: Demand, alpha: float, kp_hint: float, kd_hint: float, *, check: bool = True
) -> Solution:
    """The demand at DOB gain ``alpha``: the start scan, then the NLP from the contour
    points nearest the target; the first stable solution (``check=False``: the first
    solution, unchecked, ``checked`` None, for a caller that checks the gains it accepts)."""
    model = dm.model(alpha)
    sc = _scan(dm, model, kp_hint, kd_hint)
    if sc.kp.size == 0:
        side = "above" if sc.response_above else "below"
        raise InfeasibleDesign(
            f"{dm.where()} (alpha = {alpha:.4g}), no K_P in [0, {dm.kp_max:g}], K_D in "
            f"[0, {dm.kd_max:g}] near the paper's gains puts the first -3 dB crossing at "
            f"{dm.bandwidth_hz:g} Hz (|tau_k/tau_d| stays {side} -3 dB there); "
            f"demand a {'higher' if sc.response_above else 'lower'} bandwidth",
            constraint="bandwidth",
            bandwidth_hz=dm.bandwidth_hz,
            alpha=alpha,
        )
    diff = sc.peak_db - dm.peak_db
    if np.all(diff > 0) or np.all(diff < 0):
        _refuse_peak(dm, model, sc, alpha)
    # start from the contour point nearest the target, preferring the paper's side
    order = np.argsort(np.abs(diff) + 1e-3 * np.abs(np.log1p(sc.kp) - math.log1p(kp_hint)))
    last: dict = {}
    unstable = False
    for n in order[:3]:
        x0 = _start(dm, sc, int(n), "match", model)
        sol, last = _solve(dm, model, "match", x0, sc.guards_hz(n))
        if sol is not None and not check:
            return sol
        if sol is not None:
            checked = _check(dm, model, sol.kp, sol.kd, sol.d_filter_hz)
            if checked[1][0]:
                return replace(sol, checked=checked)
            unstable = True
    if unstable:  # the demand is met only by unstable loops: the nearest stable peak
        _refuse_peak(dm, model, sc, alpha)
    raise InfeasibleDesign(
        f"{dm.where()} (alpha = {alpha:.4g}), IPOPT found no gains for {dm.bandwidth_hz:g} Hz "
        f"with a {dm.peak_db:+.3f} dB peak ({last.get('return_status')})",
        constraint="nlp",
        alpha=alpha,
    )


def resolve_demand(dm: Demand, alpha: float, prev: Solution) -> Solution | None:
    """The demand at a nearby DOB gain, from ``prev`` (a solution at another α) with its
    guards: the continuation of that solution, or None when Newton's method does not
    converge from it (see :func:`_solve`).

    No start scan and no stability check (``checked`` is None): the α fixed point uses it
    for its intermediate steps and checks the accepted gains (:func:`check_solution`).
    """
    sol, _ = _solve(dm, dm.model(alpha), "match", list(prev.x), prev.guards_hz, continuation=True)
    return sol


def check_solution(dm: Demand, alpha: float, sol: Solution) -> Solution | None:
    """``sol`` with its exact stability check (:func:`solve_demand`'s), or None if unstable."""
    checked = _check(dm, dm.model(alpha), sol.kp, sol.kd, sol.d_filter_hz)
    return replace(sol, checked=checked) if checked[1][0] else None


def implemented_gain_problem(
    actuator: Actuator,
    omega_d: float,
    zeta_d: float,
    *,
    rate_hz: float,
    alpha: float = 0.0,
    q: DobFilter | None = None,
    d_filter_hz: DFilter = None,
    peak_db: float | None = None,
) -> GainProblem:
    """The implemented NLP for one demand as a :class:`GainProblem` with its numbers and a start.

    ``solve_x()`` then solves it as :func:`tune_implemented` does for a fixed
    ``alpha`` (without the guard refinement and the re-measurement).
    """
    dm = make_demand(
        actuator, omega_d / TWO_PI, zeta_d, rate_hz, q, d_filter_hz, peak_db, None, None
    )
    model = dm.model(alpha)

    paper = tune_pd(actuator.without_delays(), dm.bandwidth_hz, zeta_d)
    sc = _scan(dm, model, paper.kp, paper.kd)
    if sc.kp.size == 0:
        raise InfeasibleDesign("no start on the bandwidth contour", constraint="bandwidth")
    n = int(np.argmin(np.abs(sc.peak_db - dm.peak_db)))
    tpl = _template(dm.structure(model, "match"))
    lbx, ubx = _bounds(dm, "match")
    return replace(
        tpl,
        x0=_start(dm, sc, n, "match", model),
        p_value=_params(dm, model, dm.peak_db, sc.guards_hz(n)),
        lbx=lbx,
        ubx=ubx,
        kd_scale=dm.kd_scale,
        _solvers=tpl._solvers,  # share the built solver
    )


def make_demand(
    actuator: Actuator,
    bandwidth_hz: float,
    damping: float,
    rate_hz: float,
    q: DobFilter | None,
    d_filter_hz: DFilter,
    peak_db: float | None,
    kp_max: float | None,
    kd_max: float | None,
) -> Demand:
    bandwidth_hz = positive("bandwidth_hz", bandwidth_hz)
    damping = positive("damping", damping)
    rate_hz = positive("rate_hz", rate_hz)
    if rate_hz < 10.0 * bandwidth_hz:
        raise InvalidParameter(
            "rate_hz", rate_hz, f"must be >= 10 x the demanded bandwidth ({10 * bandwidth_hz:g} Hz)"
        )
    if d_filter_hz is not None and d_filter_hz != "free":
        d_filter_hz = positive("d_filter_hz", d_filter_hz)
        if d_filter_hz >= 0.5 * rate_hz:
            raise InvalidParameter("d_filter_hz", d_filter_hz, "must be below Nyquist")
    elif d_filter_hz is not None and not isinstance(d_filter_hz, str):
        raise InvalidParameter("d_filter_hz", d_filter_hz, "a cutoff in Hz, None or 'free'")
    if peak_db is None:
        peak, source = (
            target_peak_db(actuator, bandwidth_hz, damping),
            (f"the delay-free corrected design's peak at damping {damping:g}"),
        )
    else:
        peak, source = float(peak_db), "peak_db given"
        if not math.isfinite(peak) or peak < 0.0:
            raise InvalidParameter("peak_db", peak_db, "must be finite and >= 0 dB")
    kp_hi = math.inf if kp_max is None else positive("kp_max", kp_max)
    kd_hi = math.inf if kd_max is None else positive("kd_max", kd_max)
    return Demand(
        actuator, bandwidth_hz, damping, rate_hz, q or DobFilter(), d_filter_hz, peak, source,
        kp_hi, kd_hi,
    )  # fmt: skip
