"""Banded symmetric positive definite systems: factorised once, solved every Newton iteration.

The nodes of the line are numbered in order of x, so the effective stiffness of the time step
``J = M/(beta dt^2) + gamma/(beta dt) C + K0`` is banded (half-bandwidth ``bw``: 10 on the
EN 50318:2002 line with its lateral DOFs held). It is factorised once, ``J = L L^T`` (LAPACK
``pbtrf``), and kept as the two triangular solves need it, by rows and scaled by the
reciprocal diagonal ``d_i = 1 / L_ii``:

    forward   y_i = d_i b_i - sum_{k=1..bw} (d_i L_{i,i-k}) y_{i-k}
    backward  x_i = d_i y_i - sum_{k=1..bw} (d_i L_{i+k,i}) x_{i+k}

(``fwd[i, bw - k] = d_i L_{i,i-k}``, ``bwd[i, k - 1] = d_i L_{i+k,i}``, zero where the band
reaches past either end). Each is a recurrence on the last ``bw`` values: the solve keeps them
in registers, as a tuple whose length (the bandwidth, a constant of the compiled code) lets
the compiler unroll the dot product; with the newest value last in the sum, one row costs one
multiply-add of latency. From memory, every row would wait for the store of the row before:
three times slower (and LAPACK's ``pbtrs``, column by column, slower still).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.linalg import lapack


class NotPositiveDefinite(ValueError):
    """The matrix has no Cholesky factor (a mechanism, or a wrong sign)."""


@njit(cache=True)
def solve_rows(fac, b, x):
    """x = (L L^T)^-1 b for ``fac = (fwd, bwd, dinv, zero)`` (the module docstring; ``zero``:
    ``bw`` zeros, ``bw >= 1``); x may be b."""
    fwd, bwd, dinv, zero = fac
    n, bw = b.size, len(zero)
    last = zero  # last[j] = the value of row i - 1 - j (forward), i + 1 + j (backward)
    for i in range(n):
        s = dinv[i] * b[i]
        for k in range(bw):  # the oldest first, the newest (row i - 1) last
            s -= fwd[i, k] * last[bw - 1 - k]
        last = (s,) + last[:-1]
        x[i] = s
    last = zero
    for i in range(n - 1, -1, -1):
        s = dinv[i] * x[i]
        for k in range(bw - 1, -1, -1):
            s -= bwd[i, k] * last[k]
        last = (s,) + last[:-1]
        x[i] = s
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
        # upper storage c[bw + i - j, j] = U_ij with U = L^T: L_{i,i-k} = c[bw - k, i]
        bw, n = self.bw, self.n
        self.dinv = 1.0 / c[bw]
        fwd, bwd = np.zeros((n, bw)), np.zeros((n, bw))
        for k in range(1, min(bw, n - 1) + 1):  # rows i and i - k, both in the matrix
            fwd[k:, bw - k] = self.dinv[k:] * c[bw - k, k:]
            bwd[:n - k, k - 1] = self.dinv[:n - k] * c[bw - k, k:]
        self.fwd, self.bwd = fwd, bwd
        self.fac = (fwd, bwd, self.dinv, (0.0,) * bw)

    def block(self, p: int, q: int) -> "BandedCholesky":
        """The factor of the principal block ``A[p:q, p:q]``."""
        ab = self.ab[:, p:q].copy()
        for j in range(min(self.bw, q - p)):  # entries of rows above p
            ab[: self.bw - j, j] = 0.0
        return BandedCholesky(ab=ab)

    def solve(self, b: np.ndarray) -> np.ndarray:
        return solve_rows(self.fac, np.asarray(b, dtype=float), np.empty(self.n))
