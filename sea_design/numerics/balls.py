"""Vectorized complex ball arithmetic (midpoint–radius) with outward rounding.

A :class:`CBall` is a pair (mid, rad) of numpy arrays: every complex number
within ``rad`` of ``mid`` (a disk). Operations return a ball that contains
every result of the operation on members of the operand balls, *including*
the floating-point rounding of the midpoint computation (the midpoint–radius
arithmetic of Rump, BIT 39, 1999, with generous constants and no directed
rounding):

* an operation's rounding error in ``mid`` is at most a few units of
  u = 2⁻⁵³ of the magnitudes involved; it is covered by :data:`REL` = 2⁻⁵⁰
  times those magnitudes, added to the radius;
* the radius itself is computed in round-to-nearest and then inflated by a
  factor (1 + REL) plus :data:`TINY` = 2⁻¹⁰⁷⁰ (underflow), which dominates
  the rounding of the few nonnegative terms it sums.

Elementary functions: ``exp(j x)`` of a real or complex ball uses
|e^{ja} − e^{jb}| ≤ |a − b|·max|e^{jy}| on the segment; libm's ``exp``,
``cos``, ``sin`` are accurate to a few ulps (glibc), covered by REL.
A divisor ball that contains 0 gives an infinite radius (never a wrong value).
Balls are built from python-flint ``arb``/``acb`` (rigorous) or from exact
floats; intervals [lo, hi] of reals become balls by :func:`from_interval`.
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Sequence

import flint
import numpy as np

__all__ = [
    "REL",
    "TINY",
    "CBall",
    "CJet",
    "ball",
    "from_interval",
    "from_acb",
    "exp_i",
    "polyval_ball",
    "polyval_rows",
    "quiet",
]

REL = 2.0**-50
TINY = 2.0**-1070

_QUIET = threading.local()


class quiet:
    """Context manager: numpy's invalid/overflow/divide warnings off for a batch of ball
    operations (which return infinite radii there, never wrong values). Inside, each
    operation skips its own ``np.errstate`` (a few µs each); outside, every operation
    still sets it. Thread-local."""

    __slots__ = ("_es",)

    def __enter__(self) -> quiet:
        depth = getattr(_QUIET, "depth", 0)
        if depth == 0:
            self._es = np.errstate(invalid="ignore", over="ignore", divide="ignore")
            self._es.__enter__()
        _QUIET.depth = depth + 1
        return self

    def __exit__(self, *exc) -> None:
        _QUIET.depth -= 1
        if _QUIET.depth == 0:
            self._es.__exit__(*exc)


def _err():
    """The per-operation error state: a no-op inside :class:`quiet`."""
    if getattr(_QUIET, "depth", 0):
        return _NULL
    return np.errstate(invalid="ignore", over="ignore", divide="ignore")


_NULL = contextlib.nullcontext()


def _up(x: np.ndarray) -> np.ndarray:
    return x * (1.0 + REL) + TINY


def _safe(r: np.ndarray) -> np.ndarray:
    """A radius with NaN (0·∞ of an unbounded operand) replaced by ∞ (fmin returns the
    non-NaN operand: one ufunc instead of isnan + where)."""
    return np.fmin(r, np.inf)


class CBall:
    """Complex balls {z : |z − mid| ≤ rad}, elementwise over numpy arrays."""

    __slots__ = ("_abs", "mid", "rad")

    def __init__(self, mid: np.ndarray, rad: np.ndarray) -> None:
        self.mid = mid
        self.rad = rad
        self._abs = None

    @property
    def absmid(self) -> np.ndarray:
        """|mid| (cached; np.abs is correctly rounded to within an ulp, covered by REL)."""
        a = self._abs
        if a is None:
            a = self._abs = np.abs(self.mid)
        return a

    # -- construction helpers -----------------------------------------------------------
    @staticmethod
    def exact(x: complex | float | np.ndarray) -> CBall:
        """Balls of radius 0 around exactly representable values."""
        m = np.asarray(x, dtype=complex)
        return CBall(m, np.zeros(m.shape))

    @property
    def real_lo(self) -> np.ndarray:
        """Lower bound of the real part."""
        return self.mid.real - _up(self.rad)

    @property
    def real_hi(self) -> np.ndarray:
        """Upper bound of the real part."""
        return self.mid.real + _up(self.rad)

    @property
    def imag_lo(self) -> np.ndarray:
        return self.mid.imag - _up(self.rad)

    @property
    def imag_hi(self) -> np.ndarray:
        return self.mid.imag + _up(self.rad)

    def abs_hi(self) -> np.ndarray:
        """Upper bound of |z|."""
        with _err():
            return _safe(_up(self.absmid * (1.0 + REL) + self.rad))

    def abs_lo(self) -> np.ndarray:
        """Lower bound of |z| (≥ 0)."""
        return np.maximum(self.absmid * (1.0 - REL) - _up(self.rad), 0.0)

    def real(self) -> CBall:
        """The real part as a (real-centred) ball."""
        return CBall(self.mid.real.astype(complex), self.rad)

    def conj(self) -> CBall:
        out = CBall(np.conj(self.mid), self.rad)
        out._abs = self._abs
        return out

    def __getitem__(self, idx) -> CBall:
        return CBall(self.mid[idx], self.rad[idx])

    # -- arithmetic ---------------------------------------------------------------------
    def _coerce(self, other: CBall | complex | float | np.ndarray) -> CBall:
        return other if isinstance(other, CBall) else CBall.exact(other)

    def __add__(self, other):
        if isinstance(other, CJet):
            return NotImplemented
        with _err():
            if not isinstance(other, CBall):
                c = np.asarray(other)
                m = self.mid + c
                return CBall(m, _safe(_up(self.rad + REL * (self.absmid + np.abs(c)))))
            m = self.mid + other.mid
            r = self.rad + other.rad + REL * (self.absmid + other.absmid)
            return CBall(m, _safe(_up(r)))

    __radd__ = __add__

    def __neg__(self) -> CBall:
        return CBall(-self.mid, self.rad)

    def __sub__(self, other):
        if isinstance(other, CJet):
            return NotImplemented
        return self + (-self._coerce(other))

    def __rsub__(self, other):
        return self._coerce(other) + (-self)

    def __mul__(self, other):
        if isinstance(other, CJet):
            return NotImplemented
        with _err():
            if not isinstance(other, CBall):
                c = np.asarray(other)
                ac = np.abs(c)
                return CBall(self.mid * c, _safe(_up((self.rad + REL * self.absmid) * ac)))
            am, bm = self.absmid, other.absmid
            r = am * other.rad + self.rad * (bm + other.rad) + REL * (am * bm)
            return CBall(self.mid * other.mid, _safe(_up(r)))

    __rmul__ = __mul__

    def inv(self) -> CBall:
        """1/z; infinite radius where the ball contains 0."""
        am = self.absmid
        gap = (am * (1.0 - REL) - TINY) - self.rad * (1.0 + REL)
        gap = gap * (1.0 - REL) - TINY
        ok = gap > 0
        with _err():
            m = np.where(ok, 1.0 / np.where(ok, self.mid, 1.0), 0.0)
            inv_am = 1.0 / np.where(ok, am, 1.0)
            r = np.where(
                ok, _up(self.rad * inv_am / np.where(ok, gap, 1.0) + 2 * REL * inv_am), np.inf
            )
        return CBall(m.astype(complex), r)

    def __truediv__(self, other):
        if isinstance(other, CJet):
            return NotImplemented
        return self * self._coerce(other).inv()

    def __rtruediv__(self, other):
        return self._coerce(other) * self.inv()

    def sum(self, axis: int = 0) -> CBall:
        """Σ along ``axis`` (rounding of the float sum covered: n·REL·Σ|mid|)."""
        n = self.mid.shape[axis]
        m = np.sum(self.mid, axis=axis)
        r = np.sum(self.rad, axis=axis) + (n + 1) * REL * np.sum(self.absmid, axis=axis)
        return CBall(m, _up(r))

    def reshape(self, *shape: int) -> CBall:
        return CBall(self.mid.reshape(*shape), self.rad.reshape(*shape))

    def abs2(self) -> CBall:
        """|z|² as a real ball."""
        return (self * self.conj()).real()

    def sqrt_real(self) -> CBall:
        """√x of a real ball with x ≥ 0 (lower end clipped at 0), as a real ball."""
        lo = np.maximum(self.real_lo, 0.0)
        hi = np.maximum(self.real_hi, 0.0)
        slo = np.sqrt(lo) * (1.0 - REL)
        shi = _up(np.sqrt(hi))
        return from_interval(slo, shi)


def ball(mid: np.ndarray | complex | float, rad: np.ndarray | float = 0.0) -> CBall:
    """A ball from a midpoint and a radius (broadcast)."""
    m = np.asarray(mid, dtype=complex)
    r = np.broadcast_to(np.asarray(rad, dtype=float), m.shape).copy()
    return CBall(m, r)


def from_interval(lo: np.ndarray | float, hi: np.ndarray | float) -> CBall:
    """The smallest float ball containing the real interval [lo, hi]."""
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    m = 0.5 * lo + 0.5 * hi
    r = np.maximum(hi - m, m - lo)
    return CBall(m.astype(complex), _up(r + REL * np.abs(m)))


def from_acb(values: Sequence[flint.acb | flint.arb]) -> CBall:
    """Float balls containing python-flint balls (rigorous radii, rounded outward)."""
    mids: list[complex] = []
    rads: list[float] = []
    for v in values:
        a = v if isinstance(v, flint.acb) else flint.acb(v)
        re, im = a.real, a.imag
        m = complex(float(re.mid()), float(im.mid()))
        r = float(re.rad()) + float(im.rad())  # radius bounds are upper bounds already
        if not (math.isfinite(m.real) and math.isfinite(m.imag) and math.isfinite(r)):
            mids.append(0.0)
            rads.append(math.inf)
            continue
        mids.append(m)
        rads.append(r * (1.0 + REL) + REL * abs(m) + TINY)
    return CBall(np.array(mids, dtype=complex), np.array(rads, dtype=float))


class CJet:
    """A first-order Taylor model of a function of real variables x_i ∈ [c_i − r_i, c_i + r_i].

    ``v`` encloses the value at the centre c (a thin ball); ``ds[i]`` encloses
    ∂f/∂x_i over the whole box. The range over the box follows from the
    mean-value form, f(box) ⊆ f(c) + Σ_i ∂_i f(box)·[−r_i, r_i] (valid for
    complex f: the integral of f' lies in the convex ball), and is what the
    derivative rules use for the operands — so intermediate ranges stay
    first-order tight instead of accumulating the overestimation of ball
    arithmetic (which adds absolute values along every path).
    """

    __slots__ = ("_rg", "ds", "r", "v")

    def __init__(self, v: CBall, ds: tuple[CBall, ...], r: tuple[np.ndarray, ...]) -> None:
        self.v = v
        self.ds = ds
        self.r = r
        self._rg: CBall | None = None

    @staticmethod
    def variable(centre: np.ndarray, radius: np.ndarray, index: int = 0, n: int = 1) -> CJet:
        """The independent variable number ``index`` of ``n`` on [centre ± radius]."""
        c = np.asarray(centre, dtype=float)
        r = np.asarray(radius, dtype=float)
        one = CBall.exact(np.ones(c.shape))
        zero = CBall.exact(np.zeros(c.shape))
        rr = tuple(r if i == index else np.zeros(c.shape) for i in range(n))
        return CJet(CBall.exact(c), tuple(one if i == index else zero for i in range(n)), rr)

    @staticmethod
    def box(centres: list[np.ndarray], radii: list[np.ndarray]) -> list[CJet]:
        """Independent variables of a box (one per dimension, shared radii)."""
        n = len(centres)
        rr = tuple(np.asarray(r, dtype=float) for r in radii)
        out = []
        for i, c in enumerate(centres):
            c = np.asarray(c, dtype=float)
            one = CBall.exact(np.ones(c.shape))
            zero = CBall.exact(np.zeros(c.shape))
            out.append(CJet(CBall.exact(c), tuple(one if k == i else zero for k in range(n)), rr))
        return out

    def range(self) -> CBall:
        """A ball containing every value on the box (computed once: jets are immutable)."""
        rg = self._rg
        if rg is None:
            rad = self.v.rad
            with _err():
                for d, r in zip(self.ds, self.r):
                    rad = rad + d.abs_hi() * r
                rg = self._rg = CBall(self.v.mid, _safe(_up(rad)))
        return rg

    def _co(self, o) -> CJet:
        if isinstance(o, CJet):
            return o
        b = o if isinstance(o, CBall) else CBall.exact(o)
        z = CBall.exact(np.zeros(np.shape(b.mid)))
        return CJet(b, tuple(z for _ in self.ds), self.r)

    @property
    def mid(self) -> np.ndarray:
        return self.v.mid

    @property
    def rad(self) -> np.ndarray:
        return self.range().rad

    # A constant operand (a ball or a number: no dependence on the variables) takes the
    # exact rules (f + c)' = f', (c f)' = c f' — tighter than a zero-derivative jet, and
    # fewer operations.
    def _same_shape(self, o) -> bool:
        return not isinstance(o, CBall) or o.mid.shape == self.v.mid.shape

    def __add__(self, o) -> CJet:
        if not isinstance(o, CJet) and self._same_shape(o):
            return CJet(self.v + o, self.ds, self.r)
        o = self._co(o)
        return CJet(self.v + o.v, tuple(a + b for a, b in zip(self.ds, o.ds)), self.r)

    __radd__ = __add__

    def __neg__(self) -> CJet:
        return CJet(-self.v, tuple(-a for a in self.ds), self.r)

    def __sub__(self, o) -> CJet:
        return self + (-o)

    def __rsub__(self, o) -> CJet:
        return (-self) + o

    def __mul__(self, o) -> CJet:
        if not isinstance(o, CJet):
            return CJet(self.v * o, tuple(a * o for a in self.ds), self.r)
        ra, rb = self.range(), o.range()
        ds = tuple(ra * b + a * rb for a, b in zip(self.ds, o.ds))
        return CJet(self.v * o.v, ds, self.r)

    __rmul__ = __mul__

    def inv(self) -> CJet:
        rg = self.range().inv()
        m = -(rg * rg)
        return CJet(self.v.inv(), tuple(a * m for a in self.ds), self.r)

    def __truediv__(self, o) -> CJet:
        if not isinstance(o, CJet):
            return self * (o if isinstance(o, CBall) else CBall.exact(o)).inv()
        return self * o.inv()

    def __rtruediv__(self, o) -> CJet:
        return self.inv() * o

    def conj(self) -> CJet:
        return CJet(self.v.conj(), tuple(a.conj() for a in self.ds), self.r)

    def real(self) -> CJet:
        return CJet(self.v.real(), tuple(a.real() for a in self.ds), self.r)

    def abs2(self) -> CJet:
        return (self * self.conj()).real()

    def sum(self, axis: int = 0) -> CJet:
        r = tuple(np.take(x, 0, axis=axis) if x.ndim > 1 else x for x in self.r)
        return CJet(self.v.sum(axis), tuple(a.sum(axis) for a in self.ds), r)

    def reshape(self, *shape: int) -> CJet:
        r = tuple(x.reshape(*shape) for x in self.r)
        return CJet(self.v.reshape(*shape), tuple(a.reshape(*shape) for a in self.ds), r)

    def __getitem__(self, idx) -> CJet:
        return CJet(self.v[idx], tuple(a[idx] for a in self.ds), tuple(x[idx] for x in self.r))

    @property
    def real_lo(self) -> np.ndarray:
        return self.range().real_lo

    @property
    def real_hi(self) -> np.ndarray:
        return self.range().real_hi

    def abs_hi(self) -> np.ndarray:
        return self.range().abs_hi()


def exp_i(x):
    """e^{j x} for complex balls (or jets) x (for real x, |e^{jx}| = 1)."""
    if isinstance(x, CJet):
        er = exp_i(x.range())
        return CJet(exp_i(x.v), tuple(er * a * 1j for a in x.ds), x.r)
    m = np.exp(1j * x.mid)
    with _err():
        am = np.exp(-x.mid.imag)  # |e^{jx}|
        # |e^{jy} - e^{jx_m}| <= |e^{jx_m}| (e^{r} - 1) for |y - x_m| <= r
        r = am * (np.expm1(np.minimum(x.rad, 700.0)) + 4.0 * REL)
        return CBall(m, _safe(_up(r)))


def polyval_ball(coeffs: CBall, x):
    """Σ_i c_i x^i (Horner; ``coeffs`` lowest degree first along the first axis; x ball or
    jet). ``coeffs`` is 1-D, or (degree + 1, N) for x of shape (N,): a polynomial per
    element of x (designs stacked), each evaluated as its own 1-D call would."""
    n = coeffs.mid.shape[0]
    shape = x.mid.shape
    if isinstance(x, CJet):
        # value at the centre, derivative p'(range) by the chain rule (two ball Horner passes)
        val = polyval_ball(coeffs, x.v)
        if n == 1:
            return x._co(val)
        dp = polyval_ball(_derivative(coeffs), x.range())
        return CJet(val, tuple(dp * d for d in x.ds), x.r)
    # Horner, the ball product and sum rules of CBall inlined (the same radii; NaN, from
    # 0·∞, propagates through + and · and becomes ∞ at the end)
    cm, cr = coeffs.mid, coeffs.rad
    m = np.full(shape, cm[n - 1])
    r = np.full(shape, cr[n - 1])
    xm, xr = x.mid, x.rad
    with _err():
        xa = x.absmid
        xs, rx = xa + xr, REL * xa
        for i in range(n - 2, -1, -1):
            am = np.abs(m)
            r = (am * xr + r * xs + am * rx) * (1.0 + REL) + TINY
            m = m * xm
            r = (r + cr[i] + REL * (np.abs(m) + abs(cm[i]))) * (1.0 + REL) + TINY
            m = m + cm[i]
        return CBall(m, _safe(r))


def polyval_rows(polys: Sequence[CBall], x) -> list:
    """[polyval_ball(p, x) for p in polys] in one Horner pass over stacked rows.

    Row by row the same operations as :func:`polyval_ball` (each row starts at its own
    leading coefficient; the rows are sorted by degree so the active ones are a prefix):
    the same enclosures, with the numpy call overhead of one polynomial."""
    if isinstance(x, CJet):
        vals = polyval_rows(polys, x.v)
        ders = polyval_rows([_derivative(p) for p in polys if p.mid.shape[0] > 1], x.range())
        out: list = []
        k = 0
        for p, v in zip(polys, vals):
            if p.mid.shape[0] == 1:
                out.append(x._co(v))
            else:
                out.append(CJet(v, tuple(ders[k] * d for d in x.ds), x.r))
                k += 1
        return out
    if len(polys) <= 1:
        return [polyval_ball(p, x) for p in polys]
    shape = x.mid.shape
    degs = np.array([p.mid.shape[0] - 1 for p in polys])
    order = np.argsort(-degs, kind="stable")
    dmax = int(degs[order[0]])
    # per-element coefficients ((degree + 1, N), :func:`polyval_ball`) keep their last axis
    cshape = np.broadcast_shapes(*(p.mid.shape[1:] for p in polys))
    cm = np.zeros((len(polys), dmax + 1) + cshape, dtype=complex)
    cr = np.zeros((len(polys), dmax + 1) + cshape)
    for row, i in enumerate(order):
        cm[row, : degs[i] + 1], cr[row, : degs[i] + 1] = _lead(polys[i], len(cshape))
    sdeg = degs[order]
    ext = (slice(None),) + (None,) * (len(shape) - len(cshape))
    m = np.zeros((len(polys),) + shape, dtype=complex)
    r = np.zeros((len(polys),) + shape)
    xm, xr = x.mid, x.rad
    with _err():
        xa = x.absmid
        xs, rx = xa + xr, REL * xa
        for i in range(dmax, -1, -1):
            k = int(np.count_nonzero(sdeg > i))  # rows already started: a Horner step
            if k:
                c, cc = cm[:k, i][ext], cr[:k, i][ext]
                mk = m[:k]
                am = np.abs(mk)
                rk = (am * xr + r[:k] * xs + am * rx) * (1.0 + REL) + TINY
                mk = mk * xm
                r[:k] = (rk + cc + REL * (np.abs(mk) + np.abs(c))) * (1.0 + REL) + TINY
                m[:k] = mk + c
            j = np.flatnonzero(sdeg == i)  # rows that start here: their leading coefficient
            if j.size:
                m[j] = cm[j, i][ext]
                r[j] = cr[j, i][ext]
    res: list = [None] * len(polys)
    for row, i in enumerate(order):
        res[i] = CBall(m[row], _safe(r[row]))
    return res


def _lead(p: CBall, extra: int) -> tuple[np.ndarray, np.ndarray]:
    """(mid, rad) of coefficients ``p`` with axes added after the first to ``extra``
    trailing axes (a shared polynomial beside per-element ones)."""
    shape = p.mid.shape + (1,) * (1 + extra - p.mid.ndim)
    return p.mid.reshape(shape), p.rad.reshape(shape)


_DERIV: dict = {}


def _derivative(coeffs: CBall) -> CBall:
    """Ball coefficients of p' (the rounding of k·c_k covered; cached per coefficient array)."""
    key = (id(coeffs.mid), id(coeffs.rad))
    hit = _DERIV.get(key)
    if hit is not None and hit[0] is coeffs.mid and hit[1] is coeffs.rad:
        return hit[2]
    k = np.arange(1, coeffs.mid.shape[0]).reshape((-1,) + (1,) * (coeffs.mid.ndim - 1))
    dm = coeffs.mid[1:] * k
    out = CBall(dm, _up(coeffs.rad[1:] * k + REL * np.abs(dm)))
    if len(_DERIV) > 1024:
        _DERIV.clear()
    _DERIV[key] = (coeffs.mid, coeffs.rad, out)
    return out
