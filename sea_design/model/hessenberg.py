"""Frequency responses C (zI − A)⁻¹ B + D at many z through an upper Hessenberg A.

Laub's method (IEEE TAC 26(2), 1981; SLICOT's TB05AD): A in upper Hessenberg form H
(as it is, or its transpose through the dual system, or by an orthogonal reduction
A = Q H Qᵀ once), then at each z the system (zI − H) X = B is solved by Gaussian
elimination with partial pivoting between adjacent rows (H has one subdiagonal: n − 1
eliminations, no fill below it) and back substitution, all z at once as arrays over the
frequencies. Backward stable as LU with partial pivoting of zI − A is, and about n²/2
array operations in all instead of one small LAPACK solve per frequency: about a quarter
of the time of ``np.linalg.solve`` on a (frequencies, n, n) stack for the controllers
here (n = 6, 1,501 frequencies). For fewer frequencies the stacked solve is cheaper (its
fixed cost is lower than n² array operations): :data:`MIN_FREQUENCIES`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["MIN_FREQUENCIES", "HessenbergForm"]

#: Fewer frequencies than this are solved by ``np.linalg.solve`` (the cheaper there: the
#: two break even at about 250 for n = 6 on this project's machine).
MIN_FREQUENCIES = 256


def _is_hessenberg(a: np.ndarray) -> bool:
    return not np.any(np.tril(a, -2))


def _swap_rows(rows: np.ndarray, k: int, swap: np.ndarray) -> None:
    """Rows k and k + 1 of ``rows`` (a view; frequencies last) exchanged where ``swap``."""
    top, bottom = rows[k], rows[k + 1]
    rows[k], rows[k + 1] = np.where(swap, bottom, top), np.where(swap, top, bottom)


@dataclass(frozen=True)
class HessenbergForm:
    """A real state-space system with its state matrix in upper Hessenberg form.

    Attributes
    ----------
    h : ndarray
        (n, n) upper Hessenberg.
    b, c, d : ndarray
        The input (n, m), output (p, n) and feedthrough (p, m) matrices in the same basis.
    transposed : bool
        The form is the dual system's (Aᵀ, Cᵀ, Bᵀ, Dᵀ): :meth:`response` transposes back.
    """

    h: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    transposed: bool = False

    @classmethod
    def of(cls, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> HessenbergForm:
        """The form of x⁺ = A x + B v, out = C x + D v (finite matrices: the reduction
        raises ValueError on a non-finite entry).

        A or Aᵀ already upper Hessenberg (the realizations read off the controller's step
        and the plants' observable forms are: their states chain through one subdiagonal)
        is taken as it is: the elimination then makes LAPACK's pivot choices on zI − A, and
        an entry of A exactly 1 keeps z − 1 exact near DC (an orthogonal reduction would mix
        it with the others: 1e-12 instead of 1e-15 relative for the DOB loop near z = 1).
        Else A is balanced and reduced (A = T Q H Qᵀ T⁻¹, T a diagonal of powers of 2).
        """
        a, b, c, d = (np.asarray(v, dtype=float) for v in (a, b, c, d))
        if _is_hessenberg(a):
            return cls(a, b, c, d)
        if _is_hessenberg(a.T):
            return cls(a.T.copy(), c.T.copy(), b.T.copy(), d.T.copy(), transposed=True)
        from scipy.linalg import hessenberg, matrix_balance

        # balanced first (exact): the orthogonal reduction then does not mix states of very
        # different scales, which would cost the small ones their relative accuracy
        a_bal, (scale, _) = matrix_balance(a, permute=False, separate=True)
        h, q = hessenberg(a_bal, calc_q=True)
        h = np.triu(h, -1)  # exact zeros below the subdiagonal (rounding residue dropped)
        return cls(h, q.T @ (b / scale[:, None]), (c * scale[None, :]) @ q, d)

    def response(self, z: np.ndarray) -> np.ndarray:
        """C (zI − A)⁻¹ B + D at the complex points ``z`` (1-D): shape (len(z), p, m)."""
        z = np.asarray(z, dtype=complex).ravel()
        n, f = self.h.shape[0], z.size
        if n == 0:
            d = self.d.T if self.transposed else self.d
            return np.broadcast_to(d.astype(complex), (f,) + d.shape).copy()
        # frequencies last: every entry of zI − H (and of the right-hand side) is one
        # contiguous array over the frequencies
        m = np.broadcast_to(-self.h[:, :, None], (n, n, f)).astype(complex)
        m[np.arange(n), np.arange(n)] += z
        x = np.broadcast_to(self.b[:, :, None], self.b.shape + (f,)).astype(complex)
        with np.errstate(divide="ignore", invalid="ignore"):  # z an eigenvalue: inf/nan
            for k in range(n - 1):
                # pivot: the larger of the diagonal and the subdiagonal entry of column k
                swap = np.abs(m[k + 1, k]) > np.abs(m[k, k])
                if swap.any():
                    _swap_rows(m[:, k:], k, swap)
                    _swap_rows(x, k, swap)
                low = m[k + 1, k] / m[k, k]
                m[k + 1, k + 1 :] -= low * m[k, k + 1 :]
                x[k + 1] -= low * x[k]
            for k in range(n - 1, -1, -1):
                if k < n - 1:
                    x[k] -= np.sum(m[k, k + 1 :, None] * x[k + 1 :], axis=0)
                x[k] /= m[k, k]
        if self.transposed:  # the dual's (F, m, p) response: back to (F, p, m)
            return np.einsum("mn,npf->fpm", self.c, x) + self.d.T
        return np.einsum("pn,nmf->fpm", self.c, x) + self.d
