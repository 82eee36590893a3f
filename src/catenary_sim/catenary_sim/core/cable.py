"""Elastic catenary cable element (seed Eq. 1-6), vectorised over many elements.

An element joins node I to node J; its unstrained length is ``L0`` [m], its weight per
unstrained length ``w`` [N/m] and its axial stiffness ``EA`` [N]. ``F = (F1, F2, F3)`` is the
force that node I applies to the element (z up). Equilibrium of the element gives the force at
node J (seed Eq. 2)::

    F4 = -F1,  F5 = -F2,  F6 = w L0 - F3

With ``Ti = |F1..F3|`` and ``Tj = |F4..F6|`` the exact elastic catenary gives the relative position
``l = X_J - X_I`` of the end nodes (seed Eq. 1, standard form)::

    lx = -F1 L0/EA - (F1/w) ln((Tj + F6)/(Ti - F3))
    ly = -F2 L0/EA - (F2/w) ln((Tj + F6)/(Ti - F3))
    lz = -F3 L0/EA + w L0^2/(2 EA) + (Tj - Ti)/w

For given node positions the forces are found by Newton's method on ``l(F) = l`` with the
flexibility ``G = dl/dF`` (seed Eq. 3); the element's tangent is ``K_F = G^-1`` (seed Eq. 4-6),
so that the element forces on the nodes are ``-F`` (node I) and ``(F1, F2, F3 - w L0)`` (node J)
and their stiffness is ``[[-K_F, K_F], [K_F, -K_F]]``. The weight of the cable therefore reaches
the nodes through the element forces; no separate gravity load is applied to cable nodes.

Shapes: ``n`` elements; ``l, F: (n, 3)``; ``G, K_F: (n, 3, 3)``; ``L0, w, EA: (n,)``; the
time-stepping path uses the component layout ``(3, n)`` (``solve_forces_T``, ``nodal_forces_T``).

The element formulas live once, in the scalar ``_element``; the loops over elements are
compiled with numba (each element's Newton iteration runs to its own convergence, with no
temporary arrays), which makes the internal forces of a 10^4-DOF line about ten times cheaper
than the same arithmetic as numpy array expressions.
"""

from __future__ import annotations

import numpy as np
from numba import njit

NEWTON_TOL = 1e-11  # m: largest allowed mismatch of the end-node offset
NEWTON_MAX_ITER = 50


class CableConvergenceError(RuntimeError):
    """The element forces could not be found for the given node positions."""


@njit(cache=True, inline="always", error_model="numpy")
def _element(F1, F2, F3, L0, w, EA):
    """Offsets (lx, ly, lz) and the six entries (g00, g01, g02, g11, g12, g22) of G = dl/dF."""
    c = L0 / EA
    iw = 1.0 / w
    wL = w * L0
    F6 = wL - F3
    h2 = F1 * F1 + F2 * F2
    Ti = np.sqrt(h2 + F3 * F3)
    Tj = np.sqrt(h2 + F6 * F6)
    # Round-off matters: a 0.25 m contact-wire element is nearly straight, so A/B = 1 + 1e-4,
    # and Tj - Ti is a small difference of large numbers. With the conjugate forms of
    # A = Tj + F6 and B = Ti - F3 where they would cancel (steep ends), the exact identities
    # A - B = wL (A + B)/(Ti + Tj) and Tj - Ti = wL (wL - 2 F3)/(Ti + Tj) give lam = ln(A/B)
    # as log1p((A - B)/B) to full precision.
    B = h2 / (Ti + F3) if F3 > 0.0 else Ti - F3
    A = h2 / (Tj - F6) if F6 < 0.0 else Tj + F6
    AmB = wL * (A + B) / (Ti + Tj)
    dT = wL * (wL - 2.0 * F3) / (Ti + Tj)
    lam = np.log1p(AmB / B)
    d = -c - lam * iw
    # d lam/dFk = Fk q w (k = 1, 2) and d lam/dF3 = r w, also free of cancellation
    q = -(B * dT + Tj * AmB) / (Ti * Tj * A * B) * iw
    r = dT / (Ti * Tj) * iw
    return (F1 * d, F2 * d, -F3 * c + 0.5 * wL * c + dT * iw,
            d - F1 * F1 * q, -F1 * F2 * q, -F1 * r, d - F2 * F2 * q, -F2 * r,
            -c - (F6 / Tj + F3 / Ti) * iw)


@njit(cache=True, inline="always", error_model="numpy")
def _solve_sym3(a, b, c, d, e, f, r0, r1, r2):
    """x = G^-1 r for the symmetric G = [[a, b, c], [b, d, e], [c, e, f]] (Cramer's rule)."""
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F_ = a * f - c * c, b * c - a * e, a * d - b * b
    idet = 1.0 / (a * A + b * B + c * C)
    return ((A * r0 + B * r1 + C * r2) * idet, (B * r0 + D * r1 + E * r2) * idet,
            (C * r0 + E * r1 + F_ * r2) * idet)


@njit(cache=True, error_model="numpy")
def _kernel_loop(F, L0, w, EA, l, G):
    for k in range(F.shape[1]):
        out = _element(F[0, k], F[1, k], F[2, k], L0[k], w[k], EA[k])
        l[0, k], l[1, k], l[2, k] = out[0], out[1], out[2]
        for j in range(6):
            G[j, k] = out[3 + j]


def _kernel(F, L0, w, EA, need_G=True):
    """Offsets ``l: (3, n)`` for ``F: (3, n)`` and the six distinct entries of the symmetric
    ``G`` (g00, g01, g02, g11, g12, g22), each (n,)."""
    F = np.ascontiguousarray(F, dtype=float)
    l = np.empty_like(F)
    G = np.empty((6, F.shape[1]))
    _kernel_loop(F, np.asarray(L0, float), np.asarray(w, float), np.asarray(EA, float), l, G)
    return (l, tuple(G)) if need_G else (l, None)


def _full(G):
    a, b, c, d, e, f = G
    return np.stack((np.stack((a, b, c), -1), np.stack((b, d, e), -1),
                     np.stack((c, e, f), -1)), -2)


def offsets(F, L0, w, EA):
    """Relative end position ``l = X_J - X_I`` (n, 3) (seed Eq. 1) for element forces ``F``."""
    return _kernel(np.asarray(F, float).T, L0, w, EA, need_G=False)[0].T


def flexibility(F, L0, w, EA):
    """``l`` (n, 3), ``G = dl/dF`` (n, 3, 3) and ``dl/dL0`` (n, 3) (seed Eq. 3)."""
    FT = np.asarray(F, float).T
    l, G = _kernel(FT, L0, w, EA)
    F1, F2, F3 = FT
    F6 = w * L0 - F3
    s = 1.0 / EA + 1.0 / np.sqrt(F1 * F1 + F2 * F2 + F6 * F6)
    dL0 = np.stack((-F1 * s, -F2 * s, F6 * s), -1)
    return l.T, _full(G), dL0


def initial_forces(l, L0, w, EA):
    """A starting guess for ``F``: a straight taut element carrying half its weight per end."""
    L = np.linalg.norm(l, axis=1)
    T = np.maximum(EA * (L / L0 - 1.0), 1e-3 * w * L0)
    F = -T[:, None] * l / L[:, None]
    F[:, 2] += 0.5 * w * L0
    return F


@njit(cache=True, inline="always", error_model="numpy")
def _newton(l0, l1, l2, L0, w, EA, F, k, tol, max_iter):
    """Newton on seed Eq. 1 for element k, from and into ``F[:, k]``; False if it failed.

    Newton's error after a step is about ``|r| |dF| / H`` (the flexibility changes on the scale
    of the horizontal tension ``H``, its most sensitive term being (F1/w) ln(...)); once that is
    below ``tol / 10`` the step is accepted without
    re-evaluating the offsets, which halves the work of time stepping at no loss of accuracy.
    From a poor start (a coarse time step moves the nodes far) a full step can overshoot into a
    negative tension and diverge, so |F| changes by at most half per step."""
    F1, F2, F3 = F[0, k], F[1, k], F[2, k]
    for _ in range(max_iter):
        e = _element(F1, F2, F3, L0, w, EA)
        r0, r1, r2 = l0 - e[0], l1 - e[1], l2 - e[2]
        rmax = max(abs(r0), abs(r1), abs(r2))
        if rmax <= tol:
            F[0, k], F[1, k], F[2, k] = F1, F2, F3
            return True
        d0, d1, d2 = _solve_sym3(e[3], e[4], e[5], e[6], e[7], e[8], r0, r1, r2)
        FF = F1 * F1 + F2 * F2 + F3 * F3
        dd = d0 * d0 + d1 * d1 + d2 * d2
        s = min(1.0, 0.5 * np.sqrt(FF / dd)) if dd > 0.0 else 1.0
        F1, F2, F3 = F1 + s * d0, F2 + s * d1, F3 + s * d2
        if rmax * np.sqrt(dd / (F1 * F1 + F2 * F2)) <= 0.1 * tol:
            F[0, k], F[1, k], F[2, k] = F1, F2, F3
            return True
    F[0, k], F[1, k], F[2, k] = F1, F2, F3
    return False


@njit(cache=True, inline="always", error_model="numpy")
def _inv_sym3(a, b, c, d, e, f):
    """The six distinct entries of G^-1 for the symmetric G = [[a, b, c], [b, d, e], [c, e, f]]."""
    A, B, C = d * f - e * e, c * e - b * f, b * e - c * d
    D, E, F_ = a * f - c * c, b * c - a * e, a * d - b * b
    idet = 1.0 / (a * A + b * B + c * C)
    return A * idet, B * idet, C * idet, D * idet, E * idet, F_ * idet


LIN_COLUMNS = 14  # the columns of ``_update``'s table of last exact evaluations


@njit(cache=True, inline="always", error_model="numpy")
def _store_tension(lin, k, L0, w):
    """Columns 12 and 13 of ``lin[k]`` from its forces ``Fp`` (columns 0-2): ``1 / T^2`` and
    whether the element is taut with little sag (``w L0 <= 1e-3 T``, then 1.0, else 0.0), the
    two numbers the force rule of ``_update`` needs, kept so that a step need not divide."""
    T2 = lin[k, 0] ** 2 + lin[k, 1] ** 2 + lin[k, 2] ** 2
    lin[k, 12] = 1.0 / T2 if T2 > 0.0 else 0.0
    lin[k, 13] = 1.0 if w * L0 * w * L0 <= 1e-6 * T2 else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _update(l0, l1, l2, L0, w, EA, F, k, lin, tol, ftol, max_iter):
    """Forces of element k for the offsets (l0, l1, l2), into ``F[k]``. Returns 0 (one step
    from the last evaluation), 1 (evaluated anew: ``lin[k]`` changed) or -1 (no convergence).

    Laid out by element (``F``: (n, 3), ``lin``: (n, 14)): one element's numbers are adjacent
    in memory. ``lin[k] = (Fp (3), lp (3), Kp (6), 1 / T^2, taut)`` is the element's last
    exact evaluation: forces ``Fp``, their offsets ``lp = l(Fp)`` and ``Kp = G(Fp)^-1`` (k00,
    k01, k02, k11, k12, k22), and what the force rule below needs of ``T = |Fp|``
    (``_store_tension``). First the Newton step from that point, ``F = Fp + Kp (l - lp)``, without
    evaluating the element again. It is accepted when its error is small enough by either of
    two estimates:

    - ``_newton``'s rule on the offsets, ``|l - lp| |F - Fp| / H <= tol / 10``;
    - on the forces, for a taut element with little sag (``w L0 <= 1e-3 T``): there
      ``l(F) = -(L0/T + L0/EA) F`` up to the sag, linear in the tension, so the step's error
      comes from the rotation. With ``dF = F - Fp`` split into ``dF_a`` along ``Fp`` and
      ``dF_t`` across it, the offsets are off by about ``L0 |dF_a| |dF_t| / T^2`` across the
      element (stiffness ``T / L0``) and ``L0 |dF_t|^2 / (2 T^2)`` along it (``EA / L0``):
      force errors ``|dF_a| |dF_t| / T + EA |dF_t|^2 / (2 T^2) <= ftol``.

    In a time step most elements move so little that this holds, and an element then costs a
    3x3 product instead of the logarithm, square roots and divisions of seed Eq. 1 and 3. Both
    rules are evaluated without a branch or a division (the acceptance is their "or", the same
    decision as testing one after the other): this test is most of an element's cost.
    Otherwise ``_newton``'s iteration runs from that step (or, if the step would change the
    forces by more than half, from the warm start ``F[k]``), and its last evaluation replaces
    ``lin[k]``."""
    r0, r1, r2 = l0 - lin[k, 3], l1 - lin[k, 4], l2 - lin[k, 5]
    d0 = lin[k, 6] * r0 + lin[k, 7] * r1 + lin[k, 8] * r2
    d1 = lin[k, 7] * r0 + lin[k, 9] * r1 + lin[k, 10] * r2
    d2 = lin[k, 8] * r0 + lin[k, 10] * r1 + lin[k, 11] * r2
    F1, F2, F3 = lin[k, 0] + d0, lin[k, 1] + d1, lin[k, 2] + d2
    rmax = max(abs(r0), abs(r1), abs(r2))
    dd = d0 * d0 + d1 * d1 + d2 * d2
    # the force rule, |dF_a| |dF_t| / T + EA |dF_t|^2 / (2 T^2) <= ftol, without square roots:
    # s = |dF_t|^2 / T^2, then dF_a^2 s <= (ftol - EA s / 2)^2 (on a taut element only)
    iT2 = lin[k, 12]
    da2 = (d0 * lin[k, 0] + d1 * lin[k, 1] + d2 * lin[k, 2]) ** 2 * iT2
    s = max(dd - da2, 0.0) * iT2
    room = ftol - 0.5 * EA * s
    if (rmax * rmax * dd <= 0.01 * tol * tol * (F1 * F1 + F2 * F2)) | (
            (lin[k, 13] != 0.0) & (room >= 0.0) & (da2 * s <= room * room)):
        F[k, 0], F[k, 1], F[k, 2] = F1, F2, F3
        return 0
    # that step is still the better start for Newton (its error is of second order), unless
    # it is a large one
    if dd > 0.25 * (lin[k, 0] ** 2 + lin[k, 1] ** 2 + lin[k, 2] ** 2):
        F1, F2, F3 = F[k, 0], F[k, 1], F[k, 2]
    for _ in range(max_iter):
        e = _element(F1, F2, F3, L0, w, EA)
        K = _inv_sym3(e[3], e[4], e[5], e[6], e[7], e[8])
        lin[k, 0], lin[k, 1], lin[k, 2], lin[k, 3], lin[k, 4], lin[k, 5] = (
            F1, F2, F3, e[0], e[1], e[2])
        for j in range(6):
            lin[k, 6 + j] = K[j]
        _store_tension(lin, k, L0, w)
        r0, r1, r2 = l0 - e[0], l1 - e[1], l2 - e[2]
        rmax = max(abs(r0), abs(r1), abs(r2))
        if rmax <= tol:
            F[k, 0], F[k, 1], F[k, 2] = F1, F2, F3
            return 1
        d0 = K[0] * r0 + K[1] * r1 + K[2] * r2
        d1 = K[1] * r0 + K[3] * r1 + K[4] * r2
        d2 = K[2] * r0 + K[4] * r1 + K[5] * r2
        FF = F1 * F1 + F2 * F2 + F3 * F3
        dd = d0 * d0 + d1 * d1 + d2 * d2
        s = min(1.0, 0.5 * np.sqrt(FF / dd)) if dd > 0.0 else 1.0
        F1, F2, F3 = F1 + s * d0, F2 + s * d1, F3 + s * d2
        if rmax * np.sqrt(dd / (F1 * F1 + F2 * F2)) <= 0.1 * tol:
            F[k, 0], F[k, 1], F[k, 2] = F1, F2, F3
            return 1
    F[k, 0], F[k, 1], F[k, 2] = F1, F2, F3
    return -1


def linearisation(F, L0, w, EA):
    """The ``lin`` table of ``_update`` (n, 14) for the element forces ``F`` (n, 3)."""
    FT = np.ascontiguousarray(np.asarray(F, dtype=float).T)
    l, G = _kernel(FT, L0, w, EA)
    K = np.linalg.inv(_full(G))
    lin = np.zeros((FT.shape[1], LIN_COLUMNS))
    lin[:, :12] = np.vstack((FT, l, K[:, 0, 0], K[:, 0, 1], K[:, 0, 2], K[:, 1, 1], K[:, 1, 2],
                             K[:, 2, 2])).T
    _store_tensions(lin, np.asarray(L0, float), np.asarray(w, float))
    return lin


@njit(cache=True, error_model="numpy")
def _store_tensions(lin, L0, w):
    for k in range(lin.shape[0]):
        _store_tension(lin, k, L0[k], w[k])


@njit(cache=True, error_model="numpy")
def _solve_loop(l, L0, w, EA, F, tol, max_iter):
    for k in range(F.shape[1]):
        if not _newton(l[0, k], l[1, k], l[2, k], L0[k], w[k], EA[k], F, k, tol, max_iter):
            return k
    return -1


@njit(cache=True, error_model="numpy")
def _nodal_loop(x, iI, iJ, L0, w, EA, F, tol, max_iter, f):
    """Solve every element's forces for the flat positions ``x`` and add the forces they apply
    to their nodes into ``f`` (node I: -F, node J: F - (0, 0, w L0)). Returns -1 or the first
    element that did not converge."""
    for k in range(F.shape[1]):
        a0, a1, a2, b0, b1, b2 = iI[0, k], iI[1, k], iI[2, k], iJ[0, k], iJ[1, k], iJ[2, k]
        if not _newton(x[b0] - x[a0], x[b1] - x[a1], x[b2] - x[a2], L0[k], w[k], EA[k], F, k,
                       tol, max_iter):
            return k
        f[a0] -= F[0, k]
        f[a1] -= F[1, k]
        f[a2] -= F[2, k]
        f[b0] += F[0, k]
        f[b1] += F[1, k]
        f[b2] += F[2, k] - w[k] * L0[k]
    return -1


def _fail(k, l, L0, max_iter):
    return CableConvergenceError(
        f"cable element forces did not converge in {max_iter} Newton iterations "
        f"(element {k}: offset {l} m, unstrained length {L0[k]} m)")


def solve_forces_T(l, L0, w, EA, F, tol=NEWTON_TOL, max_iter=NEWTON_MAX_ITER):
    """``solve_forces`` in component layout (l, F: (3, n), C-contiguous); ``F`` is the warm
    start and is updated in place and returned."""
    k = _solve_loop(l, L0, w, EA, F, tol, max_iter)
    if k >= 0:
        raise _fail(k, l[:, k], L0, max_iter)
    return F


def nodal_forces_T(x, iI, iJ, L0, w, EA, F, f, tol=NEWTON_TOL, max_iter=NEWTON_MAX_ITER):
    """Element forces ``F`` (3, n; warm start, updated in place) for the flat node positions
    ``x`` (seed Section 3, step 6-3), with the forces on the nodes added into the flat ``f``;
    ``iI``, ``iJ`` (3, n) are the flat DOF indices of the element ends."""
    k = _nodal_loop(x, iI, iJ, L0, w, EA, F, tol, max_iter, f)
    if k >= 0:
        raise _fail(k, x[iJ[:, k]] - x[iI[:, k]], L0, max_iter)
    return F


def solve_forces(l, L0, w, EA, F0=None, tol=NEWTON_TOL, max_iter=NEWTON_MAX_ITER):
    """Element forces ``F`` (n, 3) for end offsets ``l`` (n, 3): Newton on seed Eq. 1
    (seed Section 3, step 6-3), from the warm start ``F0`` or from a straight taut guess."""
    l = np.asarray(l, float)
    F = initial_forces(l, L0, w, EA) if F0 is None else np.array(F0, dtype=float)
    return solve_forces_T(np.ascontiguousarray(l.T), np.asarray(L0, float),
                          np.asarray(w, float), np.asarray(EA, float),
                          np.ascontiguousarray(F.T), tol, max_iter).T.copy()


def tangent(F, L0, w, EA):
    """The element tangent ``K_F = G^-1`` (n, 3, 3) at forces ``F`` (seed Eq. 4-5)."""
    return np.linalg.inv(flexibility(F, L0, w, EA)[1])


def element_stiffness(K_F):
    """Element stiffness in global DOFs (n, 6, 6) from ``K_F`` (seed Eq. 5)."""
    n = K_F.shape[0]
    Ke = np.empty((n, 6, 6))
    Ke[:, :3, :3] = -K_F
    Ke[:, :3, 3:] = K_F
    Ke[:, 3:, :3] = K_F
    Ke[:, 3:, 3:] = -K_F
    return Ke


def nodal_forces(F, L0, w):
    """Forces the elements apply to their nodes: (f_I, f_J), each (n, 3)."""
    fJ = F.copy()
    fJ[:, 2] -= w * L0
    return -F, fJ
