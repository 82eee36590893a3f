"""Banded symmetric positive definite systems: factorised once, solved every Newton iteration.

The nodes of the line are numbered in order of x, so the effective stiffness of the time step
``J = M/(beta dt^2) + gamma/(beta dt) C + K0`` is banded (half-bandwidth ``bw``: 15 with the
lateral DOFs, 9 without). It is factorised once, ``J = L L^T`` (LAPACK ``pbtrf``), and the
factor is kept by rows: ``L[i, k] = L_{i, i - bw + k}``, the diagonal in column ``bw``, with its
reciprocals apart. Forward substitution is then a short dot product over a contiguous row and
back substitution an update of a contiguous row, both compiled: about 1.3 times faster than
LAPACK ``pbtrs`` on these sizes (which calls the level-2 band kernel column by column).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.linalg import lapack


class NotPositiveDefinite(ValueError):
    """The matrix has no Cholesky factor (a mechanism, or a wrong sign)."""


@njit(cache=True, fastmath=True)
def _solve_rows(L, dinv, b, x):
    """x = (L L^T)^-1 b, L by rows as in the module docstring; x may be b."""
    n, w = L.shape
    bw = w - 1
    head = min(bw, n)
    for i in range(head):
        s = b[i]
        for j in range(i):
            s -= L[i, bw - i + j] * x[j]
        x[i] = s * dinv[i]
    for i in range(head, n):
        s = b[i]
        for k in range(bw):
            s -= L[i, k] * x[i - bw + k]
        x[i] = s * dinv[i]
    for i in range(n - 1, head - 1, -1):
        xi = x[i] * dinv[i]
        x[i] = xi
        for k in range(bw):
            x[i - bw + k] -= L[i, k] * xi
    for i in range(head - 1, -1, -1):
        xi = x[i] * dinv[i]
        x[i] = xi
        for j in range(i):
            x[j] -= L[i, bw - i + j] * xi
    return x


class BandedCholesky:
    """Cholesky factor of a symmetric positive definite banded matrix (see the module
    docstring); ``solve(b)`` returns ``A^-1 b`` as a new array."""

    def __init__(self, A: sp.spmatrix | None = None, ab: np.ndarray | None = None):
        if ab is None:
            A = sp.triu(0.5 * (A + A.T)).tocoo()  # symmetric to round-off; keep the upper band
            bw = int(np.max(A.col - A.row))
            ab = np.zeros((bw + 1, A.shape[0]))
            ab[bw + A.row - A.col, A.col] = A.data
        self.ab = ab  # LAPACK's upper band storage: ab[bw + i - j, j] = A_ij
        self.bw, self.n = ab.shape[0] - 1, ab.shape[1]
        c, info = lapack.dpbtrf(ab)
        if info != 0:
            raise NotPositiveDefinite(f"the matrix is not positive definite (pbtrf {info})")
        # upper storage c[bw + i - j, j] = U_ij, and L = U^T: row j of L is column j of c
        self.L = np.ascontiguousarray(c.T)
        self.dinv = 1.0 / self.L[:, self.bw]

    def block(self, p: int, q: int) -> "BandedCholesky":
        """The factor of the principal block ``A[p:q, p:q]``."""
        ab = self.ab[:, p:q].copy()
        for j in range(min(self.bw, q - p)):  # entries of rows above p
            ab[: self.bw - j, j] = 0.0
        return BandedCholesky(ab=ab)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return _solve_rows(self.L, self.dinv, np.asarray(b, dtype=float), np.empty(self.n))
