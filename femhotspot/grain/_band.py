"""Band-matrix algorithms of the compiled grain kernels (imported only with numba).

The LAPACK routines the numpy path calls, restated because a compiled kernel cannot
call scipy's LAPACK without losing numba's on-disk cache: ``dgtsv`` (tridiagonal,
:func:`gtsv`) and ``dgbsv`` (``dgbtf2`` + ``dgbtrs``: banded LU with partial pivoting,
:func:`gbsv`); the product with a banded matrix in
:meth:`femhotspot.grain.base.Banded.matvec`'s order (:func:`matvec`); and the stage
matrix M + c K diag(d) + diag(extra) of :meth:`femhotspot.grain.base.RadialModel.banded_solve`,
assembled and solved in one place for the inert and the reacting kernels
(:func:`band_solve`).
"""

from __future__ import annotations

import numpy as np

from .._jit import njit

__all__ = ["gtsv", "gbsv", "matvec", "band_solve", "stage_products", "NO_EXTRA"]

#: ``extra`` of :func:`band_solve` for a stage without the reaction's diagonal.
NO_EXTRA = np.empty(0)


@njit
def gtsv(dl, d, du, b):
    """Solve the tridiagonal system in place (LAPACK dgtsv, one right-hand side).

    ``dl`` (n-1,) sub-, ``d`` (n,) main, ``du`` (n-1,) super-diagonal; ``b`` becomes
    the solution.  Returns 0, or i + 1 if the i-th pivot is exactly zero.
    """
    n = d.size
    for i in range(n - 1):
        last = i == n - 2        # the last elimination has no second superdiagonal
        if abs(d[i]) >= abs(dl[i]):
            if d[i] == 0.0:
                return i + 1
            fact = dl[i] / d[i]
            d[i + 1] = d[i + 1] - fact * du[i]
            b[i + 1] = b[i + 1] - fact * b[i]
            if not last:
                dl[i] = 0.0
        else:
            fact = d[i] / dl[i]
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact * temp
            if not last:
                dl[i] = du[i + 1]
                du[i + 1] = -fact * dl[i]
            du[i] = temp
            temp = b[i]
            b[i] = b[i + 1]
            b[i + 1] = temp - fact * b[i + 1]
    if d[n - 1] == 0.0:
        return n
    b[n - 1] = b[n - 1] / d[n - 1]
    if n > 1:
        b[n - 2] = (b[n - 2] - du[n - 2] * b[n - 1]) / d[n - 2]
    for i in range(n - 3, -1, -1):
        b[i] = (b[i] - du[i] * b[i + 1] - dl[i] * b[i + 2]) / d[i]
    return 0


@njit
def matvec(ab, x, y):
    """y = A x for a banded A in LAPACK band storage, in Banded.matvec's order."""
    n = x.size
    bw = (ab.shape[0] - 1) // 2
    for i in range(n):
        y[i] = ab[bw, i] * x[i]
    for k in range(1, bw + 1):
        for i in range(n - k):
            y[i] = y[i] + ab[bw - k, i + k] * x[i + k]
        for i in range(k, n):
            y[i] = y[i] + ab[bw + k, i - k] * x[i - k]


@njit
def gbsv(ab, kl, ku, b):
    """Solve the banded system in place (LAPACK dgbsv = dgbtf2 + dgbtrs, one right-hand
    side, for the small bandwidths where dgbtrf runs its unblocked dgbtf2).

    ``ab`` (2 kl + ku + 1, n) holds the matrix in rows kl.. (A[i, j] at
    ab[kl + ku + i - j, j]) and is overwritten by the factors; ``b`` becomes the
    solution.  Returns 0, or j + 1 if the j-th pivot is exactly zero.
    """
    n = ab.shape[1]
    kv = ku + kl
    ipiv = np.empty(n, np.int64)
    for j in range(ku + 1, min(kv, n)):
        for i in range(kv - j, kl):
            ab[i, j] = 0.0
    ju = 0
    for j in range(n):
        if j + kv < n:
            for i in range(kl):
                ab[i, j + kv] = 0.0
        km = min(kl, n - 1 - j)
        jp = 0
        best = abs(ab[kv, j])
        for i in range(1, km + 1):
            if abs(ab[kv + i, j]) > best:
                best = abs(ab[kv + i, j])
                jp = i
        ipiv[j] = jp + j
        if ab[kv + jp, j] == 0.0:
            return j + 1
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(ju - j + 1):
                t = ab[kv + jp - c, j + c]
                ab[kv + jp - c, j + c] = ab[kv - c, j + c]
                ab[kv - c, j + c] = t
        if km > 0:
            r = 1.0 / ab[kv, j]
            for i in range(1, km + 1):
                ab[kv + i, j] = ab[kv + i, j] * r
            for c in range(1, ju - j + 1):
                y = ab[kv - c, j + c]
                if y != 0.0:
                    t = -y
                    for i in range(1, km + 1):
                        ab[kv + i - c, j + c] = ab[kv + i - c, j + c] + ab[kv + i, j] * t
    # dgbtrs: L (row interchanges and multipliers), then U by back substitution
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        piv = ipiv[j]
        if piv != j:
            t = b[piv]
            b[piv] = b[j]
            b[j] = t
        if b[j] != 0.0:
            t = -b[j]
            for i in range(1, lm + 1):
                b[j + i] = b[j + i] + ab[kv + i, j] * t
    for j in range(n - 1, -1, -1):
        if b[j] != 0.0:
            b[j] = b[j] / ab[kv, j]
            t = b[j]
            for i in range(j - 1, max(0, j - kv) - 1, -1):
                b[i] = b[i] - t * ab[kv + i - j, j]
    return 0


@njit
def band_solve(Mab, Kab, c, d, extra, rhs, x):
    """x = (M + c K diag(d) + diag(extra))^-1 rhs, as RadialModel.banded_solve (``extra``
    of size 0: no diagonal term); returns LAPACK's info (0, or the singular pivot + 1).

    ``Mab``, ``Kab`` (2 bw + 1, n) in band storage; column j of K diag(d) is d_j times
    column j of K, so entry (r, j) of the stage matrix is Mab[r, j] + Kab[r, j] c d[j]
    (then + extra[j] on the diagonal), the numpy path's operations in its order.
    """
    n = rhs.size
    bw = (Mab.shape[0] - 1) // 2
    add = extra.size > 0
    if bw == 1:
        dl = np.empty(n - 1)
        dd = np.empty(n)
        du = np.empty(n - 1)
        for j in range(n):
            v = Mab[1, j] + Kab[1, j] * c * d[j]
            dd[j] = v + extra[j] if add else v
            if j > 0:
                du[j - 1] = Mab[0, j] + Kab[0, j] * c * d[j]
            if j < n - 1:
                dl[j] = Mab[2, j] + Kab[2, j] * c * d[j]
            x[j] = rhs[j]
        return gtsv(dl, dd, du, x)
    work = np.zeros((3 * bw + 1, n))
    for r in range(2 * bw + 1):
        for j in range(n):
            work[bw + r, j] = Mab[r, j] + Kab[r, j] * c * d[j]
    for j in range(n):
        if add:
            work[2 * bw, j] = work[2 * bw, j] + extra[j]
        x[j] = rhs[j]
    return gbsv(work, bw, bw, x)


@njit
def stage_products(Mab, Kab, aMab, aKab, theta, T):
    """(M theta, K T, |M| |theta|, |K| |T|): the four products of a stage residual and
    of its round-off scale (:meth:`femhotspot.grain.base.RadialModel.stage_residual`, the
    reacting stage's residual), for the inert and the reacting kernels alike;
    ``aMab``, ``aKab`` hold |M|, |K| in band storage."""
    n = theta.size
    Mu = np.empty(n)
    KT = np.empty(n)
    bM = np.empty(n)
    bK = np.empty(n)
    matvec(Mab, theta, Mu)
    matvec(Kab, T, KT)
    matvec(aMab, np.abs(theta), bM)
    matvec(aKab, np.abs(T), bK)
    return Mu, KT, bM, bK
