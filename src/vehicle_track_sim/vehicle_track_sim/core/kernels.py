"""The compiled kernels of the vehicle on the track (numba): the sub-steps of a coupling step.

``substeps`` runs Zhai's explicit method (``vehicle_track``, psi = phi = 1/2) over all the
sub-steps of one coupling step in one call; ``track_accelerations`` is the track's part of the
accelerations (also behind ``track.Track.accelerations``) and ``shift_window`` the move of the
track window (behind ``track.Track.shifted``). The matrices and tables are prepared once in
Python (``Track`` and ``VehicleTrack`` constructors); the wheel positions and irregularity
heights of a coupling step's sub-steps once per coupling step (``VehicleTrack.trial``), so that
any irregularity object with a ``profile(x)`` method serves. One call per coupling step
replaces some 40 numpy calls on arrays of ~250 elements per sub-step, whose Python overhead
was most of the cost. Conventions (x along the line, z up, SI units) and the derivations are
in the module docstrings of ``vehicle``, ``track`` and ``vehicle_track``; the equations, as
computed here:

Sub-step n -> n+1 of h for the whole state X = (vehicle (10), track (n_dof)):

    X_{n+1} = X_n + h V_n + (1/2 + psi) h^2 A_n - psi h^2 A_{n-1}
    V_{n+1} = V_n + (1 + phi) h A_n - phi h A_{n-1}
    A_{n+1} = A(X_{n+1}, V_{n+1}) at the wheel positions of t_{n+1}

Wheel-rail contact (seed Eq. 19, z up), wheel j with the rail modes S_j = psi_k(x_wj) (seed
Eq. 10-12, ``track``) and the irregularity r_j at its position:

    w_j = S_j . q,   delta_j = delta0 + w_j + r_j - Zw_j,   f_j = (max(delta_j, 0) / G)^1.5

Vehicle (seed Eq. 8-9), with Dk = -M^-1 K and Dc = -M^-1 C of ``vehicle.Vehicle``:

    A_v = Dk X_v + Dc V_v + M^-1 r_roof Fr,   A_Zwj += 2 (f_j - P0) / Mw

Track (seed Eq. 12-16, ``track``), Phi the modes at the rail seats:

    f_r = Phi (Kp q + Cp q') - Kp Zs - Cp Zs'       (Eq. 13: Kp (w - Zs) + Cp (w' - Zs'),
                                                     w = Phi q; Zs = 0 on a slab)
    f_b = Kb (Zs - Zb) + Cb (Zs' - Zb')
    q''  = -omega^2 q - Phi^T f_r - sum_j f_j S_j    (Eq. 12)
    Zs'' = (f_r - f_b) / Ms                           (Eq. 14)
    Zb'' = (f_b - Kf Zb - Cf Zb' - L(Kw Zb + Cw Zb')) / Mb       (Eq. 15, 16)

with L the discrete Laplacian (2 e_i - e_{i-1} - e_{i+1}, e_0 = e_{n+1} = 0).

Round-off. The arithmetic is that of the numpy implementation it replaced, term by term,
except in three places, each of which changes results by round-off only: the sums of the
matrix-vector products are added up in another order than BLAS's; the pad forces take one
product with Phi instead of two (above); the mode shapes at the wheels come by angle addition
(``mode_shapes``) rather than one sine per mode. The vehicle-track alone, 1000 m of
seed-300-harmonic, stays within ~1e-15 (car body, roof) and ~1e-13 (wheel-rail forces) of the
numpy implementation, relative to the largest values.

Speed. The two products with Phi (n x N, 51 kB for the seed track) are most of a sub-step's
arithmetic. They are written so that the innermost loop runs along contiguous memory with no
dependence between its iterations (``add_product``: ``Phi`` row by row for ``Phi^T f_r``, its
transpose ``PhiT`` row by row for ``Phi y``), which LLVM vectorises without reassociating any
sum (no fastmath: IEEE arithmetic, a NaN still shows a divergence).
"""
import math

from numba import njit

from .vehicle import N_DOF as NV  # the vehicle's DOFs come first in the state

PSI = PHI = 0.5  # Zhai's parameters (vehicle_track module docstring)
N_WHEELS = 4
WHEEL0 = NV - N_WHEELS  # the wheelset DOFs are the vehicle's last four


@njit(cache=True, error_model="numpy")
def add_product(out, A, x):
    """out[j] += sum_i A[i, j] x[i] for a C-contiguous A (m, n): out += A^T x, or A' x for
    A = A'^T. Four rows of A at a time, so that the innermost loop runs along contiguous rows
    with no dependence between its iterations (vectorised by LLVM) and ``out`` is loaded and
    stored once per four rows."""
    m, n = A.shape
    i = 0
    while i + 4 <= m:
        x0, x1, x2, x3 = x[i], x[i + 1], x[i + 2], x[i + 3]
        for j in range(n):
            out[j] += A[i, j] * x0 + A[i + 1, j] * x1 + A[i + 2, j] * x2 + A[i + 3, j] * x3
        i += 4
    while i < m:
        xi = x[i]
        for j in range(n):
            out[j] += A[i, j] * xi
        i += 1


@njit(cache=True, error_model="numpy")
def track_accelerations(u, v, out, Phi, PhiT, omega2, support, y, fr, e, sh):
    """out[:] = M^-1 (-C v - K u) of the track (track module docstring), without wheel loads.

    ``u``, ``v``, ``out``: (n_dof,) track state, (q (N), Zs (n), Zb (n)) ballasted or q (N) on
    a slab (told apart by the length); ``Phi`` (n, N) and ``PhiT`` (N, n) C-contiguous;
    ``omega2`` (N,); ``support`` = (Kp, Cp, Ms, Mb, Kb, Cb, Kf, Cf, Kw, Cw) (only Kp, Cp on a
    slab); ``y`` (N,), ``fr``, ``e``, ``sh`` (n,) scratch; on return ``fr`` holds the pad
    forces.

    The pad forces Kp (w - Zs) + Cp (w' - Zs') are taken as Phi (Kp q + Cp q') - Kp Zs -
    Cp Zs': one product with Phi instead of two (the same sum in another order). The shear
    forces are gathered first so that the loop over the seats has no branch (vectorised)."""
    n, N = Phi.shape
    kp, cp = support[0], support[1]
    for k in range(N):
        y[k] = kp * u[k] + cp * v[k]
    for i in range(n):
        fr[i] = 0.0
    add_product(fr, PhiT, y)  # Phi (Kp q + Cp q')
    if u.size > N:  # ballasted
        ms, mb, kb, cb = support[2], support[3], support[4], support[5]
        kf, cf, kw, cw = support[6], support[7], support[8], support[9]
        s, b = N, N + n  # offsets of Zs and Zb
        for i in range(n):
            e[i] = kw * u[b + i] + cw * v[b + i]
        for i in range(n):  # the shear force: the discrete Laplacian of e, e_0 = e_{n+1} = 0
            sh[i] = 2.0 * e[i]
        for i in range(1, n):
            sh[i] -= e[i - 1]
        for i in range(n - 1):
            sh[i] -= e[i + 1]
        for i in range(n):
            fr[i] -= kp * u[s + i] + cp * v[s + i]
            fb = kb * (u[s + i] - u[b + i]) + cb * (v[s + i] - v[b + i])
            out[s + i] = (fr[i] - fb) / ms
            out[b + i] = (fb - kf * u[b + i] - cf * v[b + i] - sh[i]) / mb
    for k in range(N):
        out[k] = 0.0
    add_product(out[:N], Phi, fr)  # Phi^T f_r
    for k in range(N):
        out[k] = -omega2[k] * u[k] - out[k]


@njit(cache=True, error_model="numpy")
def mode_shapes(x, kappa, norm, S):
    """S[j, k] = norm sin((k + 1) kappa x[j]) for the four wheels' window-local x (4,) [m]: the
    rail modes at the wheels (track.Track.mode_shapes), kappa = pi / L.

    By angle addition from sin and cos of the first mode, (c, s)_{k+1} = (c c_1 - s s_1,
    s c_1 + c s_1): two library calls a wheel instead of one per mode. Its rounding grows by
    about an ulp a mode, as does that of sin(k kappa x) evaluated directly, whose argument is
    rounded to ~k ulp of kappa x: against sin in extended precision both err by up to
    ~5e-14 over the seed track's 80 modes. The four wheels' recurrences run side by side (each
    step waits for the last)."""
    a0, a1, a2, a3 = kappa * x[0], kappa * x[1], kappa * x[2], kappa * x[3]
    s0, s1, s2, s3 = math.sin(a0), math.sin(a1), math.sin(a2), math.sin(a3)
    c0, c1, c2, c3 = math.cos(a0), math.cos(a1), math.cos(a2), math.cos(a3)
    t0, t1, t2, t3 = s0, s1, s2, s3  # sin and cos of mode k + 1
    d0, d1, d2, d3 = c0, c1, c2, c3
    for k in range(S.shape[1]):
        S[0, k], S[1, k], S[2, k], S[3, k] = norm * t0, norm * t1, norm * t2, norm * t3
        t0, d0 = t0 * c0 + d0 * s0, d0 * c0 - t0 * s0
        t1, d1 = t1 * c1 + d1 * s1, d1 * c1 - t1 * s1
        t2, d2 = t2 * c2 + d2 * s2, d2 * c2 - t2 * s2
        t3, d3 = t3 * c3 + d3 * s3, d3 * c3 - t3 * s3


@njit(cache=True, error_model="numpy")
def accelerations(X, V, out, S, r, roof_force, vehicle, track, contact, f, w, work):
    """out[:] = A(X, V) of vehicle and track (module docstring) with the wheels' mode shapes
    ``S`` (4, N) and irregularity heights ``r`` (4,); fills the wheel-rail forces ``f`` (4,)
    and the rail deflections under the wheels ``w`` (4,). ``vehicle`` = (Dk, Dc, roof_acc,
    wheel_acc), ``track`` = (Phi, PhiT, omega2, support), ``contact`` = (delta0, G, P0),
    ``work`` = (y (N,), fr, e, sh (n,)) scratch."""
    Dk, Dc, roof_acc, wheel_acc = vehicle
    Phi, PhiT, omega2, support = track
    delta0, G, P0 = contact
    N = omega2.size
    for j in range(N_WHEELS):
        w[j] = 0.0
    for k in range(N):  # w = S q, the four wheels side by side
        qk = X[NV + k]
        for j in range(N_WHEELS):
            w[j] += S[j, k] * qk
    for j in range(N_WHEELS):
        delta = delta0 + w[j] + r[j] - X[WHEEL0 + j]
        if delta < 0.0:  # contact loss (a NaN passes on, so a divergence shows)
            delta = 0.0
        f[j] = (delta / G) ** 1.5
    for i in range(NV):
        dk = 0.0
        dc = 0.0
        for k in range(NV):
            dk += Dk[i, k] * X[k]
            dc += Dc[i, k] * V[k]
        out[i] = dk + dc + roof_acc[i] * roof_force
    for j in range(N_WHEELS):
        out[WHEEL0 + j] += wheel_acc[j] * (f[j] - P0)
    track_accelerations(X[NV:], V[NV:], out[NV:], Phi, PhiT, omega2, support, *work)
    for k in range(N):  # the wheel loads on the rail modes: - f @ S
        out[NV + k] -= f[0] * S[0, k] + f[1] * S[1, k] + f[2] * S[2, k] + f[3] * S[3, k]


@njit(cache=True, error_model="numpy")
def substeps(X, V, A, Ap, x, r, roof_force, h, vehicle, track, contact, modes, f, w, work):
    """Advance the state (X, V, A = A_n, Ap = A_{n-1}) in place over x.shape[0] sub-steps of
    ``h`` [s] (module docstring); ``x`` (n_sub, 4) window-local wheel positions [m] and ``r``
    (n_sub, 4) irregularity heights [m] at the sub-steps' ends, ``roof_force`` [N] held over
    them; ``modes`` = (kappa, norm, S (4, N) scratch) for ``mode_shapes``, the rest as for
    ``accelerations``. On return ``f`` and ``w`` (4,) are the wheel-rail forces and rail
    deflections of the last sub-step."""
    kappa, norm, S = modes
    ca, cp = (0.5 + PSI) * h * h, PSI * h * h
    va, vp = (1.0 + PHI) * h, PHI * h
    for n in range(x.shape[0]):
        for i in range(X.size):
            X[i] += h * V[i] + ca * A[i] - cp * Ap[i]
            V[i] += va * A[i] - vp * Ap[i]
            Ap[i] = A[i]
        mode_shapes(x[n], kappa, norm, S)
        accelerations(X, V, A, S, r[n], roof_force, vehicle, track, contact, f, w, work)


@njit(cache=True, error_model="numpy")
def shift_window(u, out, TT, n_sleepers, m):
    """out[:] = the track state ``u`` (or its velocity or acceleration) in the window moved
    ``m`` bays forward (track.Track.shifted, track module docstring): q' = T q with ``TT`` =
    T^T C-contiguous, the sleeper and ballast states m seats back, the m seats entering at the
    front at rest."""
    N, n = TT.shape[0], n_sleepers
    for k in range(N):
        out[k] = 0.0
    add_product(out[:N], TT, u[:N])
    if u.size > N:  # ballasted: Zs, then Zb
        for layer in (N, N + n):
            for i in range(n - m):
                out[layer + i] = u[layer + m + i]
            for i in range(n - m, n):
                out[layer + i] = 0.0
