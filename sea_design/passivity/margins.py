"""Delay margin of the continuous models (eq. 7 with a total delay T_d, on a band).

``delay_margin_s`` for the ``"delay-free"`` and ``"delayed"`` models: the
largest total delay T_d = T_i + T_o for which Z_DOB of eq. (7) (the gains,
D filter and DOB filter as given) stays passive with an environment damping B
(Re Z + B ≥ 0 and Z stable) on the certificate's band [0, ω_max]. A float scan
in T_d (geometric grid, then bisection) locates the first loss; the ends of
the bracket are proven with the certificate of :mod:`.delayed` (interval
enclosures of Re(N conj D) + B|D|², argument-principle stability); delays
below the lower end are checked on the float grid only (stated in the note).
"""

from __future__ import annotations

import numpy as np

from .._validate import nonnegative, positive
from ..model.actuator import Actuator
from ..model.gains import DobFilter, Gains
from ..numerics.exact import halfline_sign
from ..numerics.exact import q as qx
from .delayed import _cert_shift
from .delayed_model import delay_model, stability
from .implemented import DelayMargin
from .rational import _r_exact, rational_model

__all__ = ["delay_margin_continuous", "continuous_with_damping"]


def _with_delay(act: Actuator, td: float) -> Actuator:
    return Actuator(act.jm, act.bm, act.k, 0.0, td, act.tau_max, act.name)


def _float_ok(act: Actuator, gains: Gains, alpha: float, q: DobFilter, w: np.ndarray, b: float):
    m = delay_model(act, gains, q)
    z = m.z(w, alpha)
    return bool(np.all(np.isfinite(z)) and np.min(z.real) + b >= 0.0)


def _proven(act: Actuator, gains: Gains, alpha: float, q: DobFilter, w_max: float, b: float):
    """(passive proven, not passive proven) at the actuator's delay."""
    m = delay_model(act, gains, q)
    t = m.trig(qx(alpha))
    r = _cert_shift(m, t, b, w_max, 200_000)
    if r.status == "counterexample":
        return False, True
    st = stability(m, alpha)
    if st.status == "unstable":
        return False, True
    return r.status == "nonnegative" and st.status == "stable", False


def delay_margin_continuous(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    omega_max: float,
    env_damping: float = 0.0,
    *,
    t_max: float = 0.05,
    rel: float = 2e-3,
) -> DelayMargin:
    """The delay margin of eq. (7) on [0, ``omega_max``] (see the module docstring).

    Parameters
    ----------
    actuator : Actuator
        j_m, b_m, k (its delays are replaced by T_d).
    gains : Gains
        K_P, K_D, optional ``d_filter_tau``.
    alpha : float
        DOB gain.
    q : DobFilter
    omega_max : float
        Band of the certificate, rad/s.
    env_damping : float
        B ≥ 0, N·m·s/rad.
    t_max : float
        Largest delay examined, s.
    rel : float
        Relative width of the proven bracket.
    """
    b = nonnegative("env_damping", env_damping)
    w_max = positive("omega_max", omega_max)
    w = np.linspace(0.0, w_max, 4097)
    grid = np.concatenate([[0.0], np.geomspace(1e-6, t_max, 60)])

    def ok(td: float) -> bool:
        return _float_ok(_with_delay(actuator, td), gains, alpha, q, w, b)

    if not ok(0.0):
        return DelayMargin(None, 0.0, False, b, t_max, "not passive even without delay")
    lo, hi = 0.0, None
    for td in grid[1:]:
        if ok(float(td)):
            lo = float(td)
        else:
            hi = float(td)
            break
    if hi is None:
        p, _ = _proven(_with_delay(actuator, lo), gains, alpha, q, w_max, b)
        return DelayMargin(
            lo if p else None, None, p, b, t_max, f"passive on the float grid up to {t_max:g} s"
        )
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    t_lo, t_hi = lo * (1 - rel), hi * (1 + rel)
    p_lo, _ = _proven(_with_delay(actuator, t_lo), gains, alpha, q, w_max, b)
    _, n_hi = _proven(_with_delay(actuator, t_hi), gains, alpha, q, w_max, b)
    note = (
        f"eq. (7) on [0, {w_max:.6g}] rad/s with B = {b:g} N·m·s/rad: passive "
        f"{'proven' if p_lo else 'NOT proven'} at {t_lo:.6g} s, not passive "
        f"{'proven' if n_hi else 'NOT proven'} at {t_hi:.6g} s; smaller delays checked on a "
        f"float grid, not proven"
    )
    return DelayMargin(t_lo if p_lo else None, t_hi, p_lo and n_hi, b, t_max, note)


def continuous_with_damping(
    actuator: Actuator,
    gains: Gains,
    alpha: float,
    q: DobFilter,
    omega_max: float | None,
    env_damping: float,
) -> tuple[bool, bool, str]:
    """(passive, certified, statement) of Re Z + B ≥ 0 for the continuous models.

    Delay-free (``omega_max`` None): exact, k R(ω²) + B |D(jω)|² ≥ 0 on [0, ∞) by
    real-root isolation (as eq. 28's deficit). With delays: the interval
    certificate of Re(N conj D) + B |D|² on [0, ω_max] and the stability count.
    """
    b = nonnegative("env_damping", env_damping)
    if omega_max is None:
        import flint

        m = rational_model(
            actuator.jm, actuator.bm, actuator.k, gains.kp, gains.kd, q.omega_q, q.damping
        )
        if not m.stable_exact():
            return False, True, "Z_DOB is unstable"
        r_ex = _r_exact(m, qx(alpha))
        den_ex = m.den_exact()
        kq = m.exact[0]
        shifted = [flint.fmpq(0)] * (len(den_ex) - len(r_ex)) + [kq * c for c in r_ex]
        shifted = [s + qx(b) * dc for s, dc in zip(shifted, den_ex)]
        ok = halfline_sign(shifted).nonnegative
        txt = (
            f"Re Z_DOB + {b:g} >= 0 for all w >= 0 (exact)"
            if ok
            else f"proven: Re Z_DOB + {b:g} < 0 at some w (exact root isolation)"
        )
        return ok, True, txt
    w_max = positive("omega_max", omega_max)
    p, n = _proven(actuator, gains, alpha, q, w_max, b)
    if p:
        return True, True, f"Re Z_DOB + {b:g} >= 0 proven on [0, {w_max:.6g}] rad/s, Z stable"
    if n:
        return False, True, f"proven: Re Z_DOB + {b:g} < 0 on [0, {w_max:.6g}] rad/s (or unstable)"
    return False, False, "undecided within the interval budget"
