"""One time step of the line, compiled: residual, Newton iterations, Woodbury corrections.

The out-of-balance force (seed Eq. 7, Section 3 steps 6-3 to 6-5).

For a trial position ``x`` of step n -> n+1 (HHT-alpha with Newmark's ``beta``, ``gamma``;
``u = x - x_static``)::

    a = (u - u_n - dt v_n)/(beta dt^2) - (1/(2 beta) - 1) a_n
    v = v_n + dt ((1 - gamma) a_n + gamma a)
    r = C v - f_int(x) - f_ext,        C = alpha_R M + beta_R K0
    R = M a + (1 + alpha) r - alpha r_n          (on the free DOFs)

``f_int`` holds the exact cable element forces (``cable._update``: seed Eq. 1 solved to the
offset tolerance, by one Newton step from the element's last exact evaluation where that is
accurate enough, by Newton's iteration otherwise), the tension-only droppers
``N = EA (l - L0)/L0 if l > L0 else 0`` and the linear bending and support springs
``-K_lin u``. ``K0`` is the tangent at the static state, so the damping force ``beta_R K0 v`` is
summed element by element from the static element tangents (``K_F`` of each cable element, the
dropper's 3x3 block) and ``K_lin`` (bending stencils ``w c c^T`` and support springs): the same
matrix as the assembled ``K0``, without the sparse product. Each pantograph's contact force
``fc`` enters ``f_ext`` at the two contact-wire nodes around its contact point, shared by the
linear weights ``Na``, ``Nb``; in an impedance trial it is the contact law itself,
``fc = max(k_c (z0 - z_wire), 0)`` (seed Eq. 18 with the pantograph head's compliance folded
into ``k_c``).

``residual`` is one pass over the elements and two over the free DOFs, with no temporary
arrays. Every table is laid out by element (one row an element), which keeps an element's
numbers in one or two cache lines. Its indices are unsigned (``u64``) where they address the
arrays: numba tests a signed index for a negative value (Python's wrap-around) at every
access, which keeps the loops over the DOFs from being vectorised; without the tests a
whole-line evaluation of en50318-2002-300 costs 97 instead of 152 us.

``residual`` evaluates the whole line, or only the nodes of a range: then every element,
dropper and stencil that touches the range is evaluated, and only the range's DOFs are
written; the rest of ``R`` keeps its last values, which stay exact as long as nothing outside
the range moved.

``newton`` iterates on it (seed Section 3, steps 6-6 to 6-9): ``dx = -J^-1 R`` with
``J = J0 - (1 + alpha) [sum over slack droppers of k_d b b^T - k_c c c^T]``, ``J0`` the
effective stiffness at the static state (factorised once, ``banded.py``), the slack droppers'
lost axial stiffness and the contact's by the Woodbury identity
``J^-1 r = y + Z S^-1 U^T y`` with ``y = J0^-1 r``, ``Z = J0^-1 U`` and
``S = diag(1 / ((1 + alpha) s)) - U^T Z``. The columns ``J0^-1 b_d`` of the slack droppers are
kept in a table of slots (computed when a dropper first goes slack, one solve each).

Local iterations. After the first global correction the out-of-balance force is left, to
within the tolerance, only near the pantographs (the line's response to a force decays within
a few metres: the inertia ``M / (beta dt^2)`` dominates the wires' transverse stiffness, and
the axial one spreads a force over a few elements). When the largest residual outside the
windows of the line around the contact points (one per pantograph, merged where they come
close) is within the tolerance, the next Newton increment is solved on each window alone
(``J0``'s block on the window, factorised once per window; the Woodbury columns restricted to
it; ``dx = 0`` outside) and the residual is evaluated again on each window and the margin its
elements reach, visiting only the members that touch it. Nothing outside has moved, so the
residual there is still the exactly evaluated one, and the convergence test stays the test of
the whole line: the windows change how the iterate gets there, not what it converges to.
Otherwise, or after ``LOCAL_MAX`` local iterations without convergence, the increment is
global.

The cable forces' evaluations (``Flin``) are a trial's working copy: ``newton`` records in
``log`` every element it evaluated anew, so that the caller can take those rows into the
committed table on commit, or put them back before a fresh trial (``sync_rows``).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba import uint64 as u64

from .banded import solve_rows
from .cable import _update

LOCAL_MAX = 8  # local iterations before a global one is tried again
_NONE = np.zeros(0, np.int64)
WHOLE = (False, _NONE, _NONE, _NONE, _NONE)  # ``residual``'s sub: every member


@njit(cache=True, inline="always")
def _sym3(K, k, d0, d1, d2):
    """Row k of ``K`` as the symmetric 3x3 (k00, k01, k02, k11, k12, k22), times d."""
    return (K[k, 0] * d0 + K[k, 1] * d1 + K[k, 2] * d2,
            K[k, 1] * d0 + K[k, 3] * d1 + K[k, 4] * d2,
            K[k, 2] * d0 + K[k, 4] * d1 + K[k, 5] * d2)


@njit(cache=True, inline="always")
def _add_pair(r, a0, a1, a2, b0, b1, b2, g0, g1, g2, in_a, in_b):
    """A two-node member's force g: ``r[a] += g``, ``r[b] -= g``, for the nodes in range."""
    if in_a:
        r[a0] += g0
        r[a1] += g1
        r[a2] += g2
    if in_b:
        r[b0] -= g0
        r[b1] -= g1
        r[b2] -= g2


@njit(cache=True, error_model="numpy")
def residual(x, state, out, cab, drop, lin, coef, contact, free, F, flin, R, N, rng, sub):
    """Fill ``R`` (free DOFs), ``N`` (dropper forces) and ``out = (a, v, r, w)`` for the trial
    position ``x`` on the DOF range ``rng = (lo, hi, k_lo, k_hi)``: full DOFs [lo, hi) of whole
    nodes, free positions [k_lo, k_hi) of the free DOFs inside it. On a range, ``R`` and
    ``out`` must hold the last evaluation's values outside it (elements across the range's
    edge read ``v`` and ``w`` there). ``F`` (n_el, 3) is the cable
    forces' warm start, updated in place; ``flin = (Flin, mark, log, n_log)``: their last exact
    evaluations (n_el, 14) (``cable._update``) and the log of the rows changed (``mark`` (n_el,)
    is 1 for a logged row, ``n_log`` (1,) the log's length); ``free``: the free DOFs.

    ``state = (x_static, u_n, v_n, a_n, r_n, M, f_const)``; ``cab = (IJ, L0, w, EA, KF0)``
    with ``IJ`` (n_el, 6) the DOFs of node I then J and ``KF0`` (n_el, 6) the static element
    tangents (k00, k01, k02, k11, k12, k22); ``drop = (TB, L0, EA, Kd0)`` alike (top, bottom);
    ``lin = (stencil DOFs (k, 3), c (k, 3), w (k,), spring DOFs, spring k)``,
    ``K_lin = sum w c c^T + diag(k)``;
    ``coef = (dt, beta, gamma, alpha, rayleigh_alpha, rayleigh_beta, cable_tol, cable_ftol)``:
    the cable elements' offset tolerance [m] and force tolerance of ``cable._update`` [N];
    ``contact = (cz, cN, fc, impedance, z0, k_c)`` for the pantographs' contacts: ``cz``
    (n_c, 2) the z DOFs of the two contact-wire nodes of each, ``cN`` (n_c, 2) their weights,
    ``fc`` (n_c,) the contact forces (written here in an impedance trial), ``z0``, ``k_c``
    (n_c,). ``w`` is scratch. ``sub = (use, cables, droppers, stencils, springs)``: with
    ``use``, only the listed members (increasing indices) are visited: those that touch the
    range (a window's, ``Catenary._local_windows``), so that a range costs its own members and
    not a pass over the whole line's tables; the others add nothing to the range, so the sums
    are the same, in the same order. ``WHOLE``: visit all.

    Returns (largest |R| in the range [N], the first cable element whose forces did not
    converge or -1)."""
    xs, un, vn, an, rn, M, fconst = state
    a, v, r, wl = out
    Flin, mark, log, n_log = flin
    IJ, L0, w, EA, KF0 = cab
    TB, dL0, dEA, Kd0 = drop
    st_dof, st_c, st_w, sp_dof, sp_k = lin
    dt, beta, gamma, alpha, ray_a, ray_b, ctol, cftol = coef
    cz, cN, fc, impedance, z0, kc = contact
    lo, hi, k_lo, k_hi = rng
    ulo, uhi = u64(lo), u64(hi)
    c1 = 1.0 / (beta * dt * dt)
    c2 = 0.5 / beta - 1.0
    # every DOF of the range, free or fixed: a fixed DOF never moves (x = x_static, u_n = v_n
    # = a_n = 0), so this gives it a = v = 0, r = -f_ext; one contiguous loop, no gather
    for j in range(lo, hi):  # r = alpha_R M v - f_ext, completed below
        i = u64(j)
        ai = (x[i] - xs[i] - un[i] - dt * vn[i]) * c1 - c2 * an[i]
        vi = vn[i] + dt * ((1.0 - gamma) * an[i] + gamma * ai)
        a[i] = ai
        v[i] = vi
        r[i] = ray_a * M[i] * vi - fconst[i]
        wl[i] = x[i] - xs[i] + ray_b * vi  # what K_lin acts on
    use, sel_cab, sel_drop, sel_st, sel_sp = sub
    failed = -1
    for j in range(sel_cab.size if use else L0.size):
        k = u64(sel_cab[j]) if use else u64(j)
        p0, p1, p2 = u64(IJ[k, 0]), u64(IJ[k, 1]), u64(IJ[k, 2])
        q0, q1, q2 = u64(IJ[k, 3]), u64(IJ[k, 4]), u64(IJ[k, 5])
        inp, inq = ulo <= p0 < uhi, ulo <= q0 < uhi
        if not (inp or inq):
            continue
        code = _update(x[q0] - x[p0], x[q1] - x[p1], x[q2] - x[p2], L0[k], w[k], EA[k], F, k,
                       Flin, ctol, cftol, 50)
        if code == 1 and mark[k] == 0:
            mark[k] = 1
            log[n_log[0]] = k
            n_log[0] += 1
        elif code < 0 and failed < 0:
            failed = k
        # node I feels -F and node J F - (0, 0, w L0); the element stiffness is
        # [[-K_F, K_F], [K_F, -K_F]], so (K v)_I = K_F (v_J - v_I) = -(K v)_J
        c0, c1_, c2_ = _sym3(KF0, k, v[q0] - v[p0], v[q1] - v[p1], v[q2] - v[p2])
        _add_pair(r, p0, p1, p2, q0, q1, q2, F[k, 0] + ray_b * c0, F[k, 1] + ray_b * c1_,
                  F[k, 2] + ray_b * c2_, inp, inq)
        if inq:
            r[q2] += w[k] * L0[k]
    for j in range(sel_drop.size if use else dL0.size):
        k = u64(sel_drop[j]) if use else u64(j)
        t0, t1, t2 = u64(TB[k, 0]), u64(TB[k, 1]), u64(TB[k, 2])
        b0, b1, b2 = u64(TB[k, 3]), u64(TB[k, 4]), u64(TB[k, 5])
        inp, inq = ulo <= t0 < uhi, ulo <= b0 < uhi
        if not (inp or inq):
            continue
        e0, e1, e2 = x[b0] - x[t0], x[b1] - x[t1], x[b2] - x[t2]
        ld = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        Nk = max(dEA[k] * (ld - dL0[k]) / dL0[k], 0.0)
        N[k] = Nk
        s = Nk / ld  # the top node is pulled down towards the bottom, the bottom up
        c0, c1_, c2_ = _sym3(Kd0, k, v[t0] - v[b0], v[t1] - v[b1], v[t2] - v[b2])
        _add_pair(r, t0, t1, t2, b0, b1, b2, ray_b * c0 - s * e0, ray_b * c1_ - s * e1,
                  ray_b * c2_ - s * e2, inp, inq)
    # K_lin (u + beta_R v): the bending stencils' and support springs' force and damping
    for j in range(sel_st.size if use else st_w.size):
        k = u64(sel_st[j]) if use else u64(j)
        p0, p1, p2 = u64(st_dof[k, 0]), u64(st_dof[k, 1]), u64(st_dof[k, 2])
        in0, in1, in2 = ulo <= p0 < uhi, ulo <= p1 < uhi, ulo <= p2 < uhi
        if not (in0 or in1 or in2):
            continue
        c0, c1_, c2_ = st_c[k, 0], st_c[k, 1], st_c[k, 2]
        s = st_w[k] * (c0 * wl[p0] + c1_ * wl[p1] + c2_ * wl[p2])
        if in0:
            r[p0] += s * c0
        if in1:
            r[p1] += s * c1_
        if in2:
            r[p2] += s * c2_
    for j in range(sel_sp.size if use else sp_k.size):
        k = u64(sel_sp[j]) if use else u64(j)
        p0 = u64(sp_dof[k])
        if ulo <= p0 < uhi:
            r[p0] += sp_k[k] * wl[p0]
    for c in range(fc.size):  # each contact's force on its two contact-wire nodes
        ca, cb, Na, Nb = cz[c, 0], cz[c, 1], cN[c, 0], cN[c, 1]
        if impedance:
            fc[c] = max(kc[c] * (z0[c] - (Na * x[ca] + Nb * x[cb])), 0.0)
        if lo <= ca < hi:
            r[ca] -= fc[c] * Na
        if lo <= cb < hi:
            r[cb] -= fc[c] * Nb
    res = 0.0
    for j in range(k_lo, k_hi):
        k = u64(j)
        i = u64(free[k])
        Ri = M[i] * a[i] + (1.0 + alpha) * r[i] - alpha * rn[i]
        R[k] = Ri
        res = max(res, abs(Ri))
    return res, failed


@njit(cache=True)
def predict(x_n, v_n, a_n, a_prev, dt, beta, x):
    """The predictor ``x`` of the next step: Newmark's displacement with the acceleration
    extrapolated linearly from the last two steps, ``a = 2 a_n - a_prev``."""
    for i in range(x.size):
        x[i] = x_n[i] + dt * v_n[i] + dt * dt * ((0.5 - beta) * a_n[i]
                                                 + beta * (2.0 * a_n[i] - a_prev[i]))
    return x


@njit(cache=True)
def lincomb(a, x, b, y, out):
    """``out = a x + b y``."""
    for i in range(x.size):
        out[i] = a * x[i] + b * y[i]
    return out


@njit(cache=True)
def sync_rows(dst, src, mark, log, n_log):
    """Copy the logged rows of ``src`` into ``dst`` and clear the log."""
    for j in range(n_log[0]):
        k = log[j]
        for c in range(dst.shape[1]):
            dst[k, c] = src[k, c]
        mark[k] = 0
    n_log[0] = 0


@njit(cache=True)
def _new_column(wood, d, fac):
    """A slot for the column ``J0^-1 b_d`` of slack dropper d (which has none), computed."""
    slot_of, slots, owner, next_slot, bpos, bwgt = wood[:6]
    S = slots.shape[0]
    # round robin over the slots, passing over those of droppers slack now (marked -2 - slot)
    for _ in range(S):
        s = next_slot[0] % S
        next_slot[0] += 1
        if owner[s] < 0 or slot_of[owner[s]] != -2 - s:
            break
    if owner[s] >= 0:
        slot_of[owner[s]] = -1
    col = slots[s]
    col[:] = 0.0
    for j in range(2):
        if bpos[d, j] >= 0:
            col[bpos[d, j]] = bwgt[d, j]
    solve_rows(fac, col, col)
    owner[s] = d
    return s


@njit(cache=True)
def _woodbury(y, p, q, slack, ns, active, na, wood, fac, alpha):
    """Correct ``y = J0^-1 r`` on the free positions [p, q) (``y`` holds them from index 0)
    into ``J^-1 r`` for the slack droppers and the ``na`` contacts listed in ``active``;
    terms with no DOF in [p, q) are left out. Returns False if there are more slack droppers
    than slots."""
    slot_of, slots, owner, next_slot, bpos, bwgt, kd, cpos, cwgt, cZ, c_s = wood
    m = ns + na
    if m == 0:
        return True
    if ns > slots.shape[0]:
        return False
    cols = np.empty(m, dtype=np.int64)
    for j in range(ns):  # mark the slots in use now: they must not be evicted
        if slot_of[slack[j]] >= 0:
            slot_of[slack[j]] = -2 - slot_of[slack[j]]
    for j in range(ns):
        d = slack[j]
        cols[j] = -2 - slot_of[d] if slot_of[d] <= -2 else _new_column(wood, d, fac)
        slot_of[d] = -2 - cols[j]
    for j in range(ns):
        slot_of[slack[j]] = cols[j]
    for j in range(na):  # a contact's column is its row of cZ
        cols[ns + j] = active[j]
    S = np.zeros((m, m))
    Uy = np.zeros(m)
    for i in range(m):
        if i < ns:
            pos, wgt = bpos[slack[i]], bwgt[slack[i]]
            S[i, i] = 1.0 / ((1.0 + alpha) * kd[slack[i]])
        else:
            pos, wgt = cpos[cols[i]], cwgt[cols[i]]
            S[i, i] = 1.0 / ((1.0 + alpha) * c_s[cols[i]])
        inside = False
        for e in range(pos.size):
            g = pos[e]
            if p <= g < q:
                inside = True
                Uy[i] += wgt[e] * y[g - p]
                for j in range(m):
                    Zj = slots[cols[j]] if j < ns else cZ[cols[j]]
                    S[i, j] -= wgt[e] * Zj[g]
        if not inside:  # no DOF in the range: the term is the identity
            S[i, :] = 0.0
            S[i, i] = 1.0
    gam = np.linalg.solve(S, Uy)
    for j in range(m):
        Zj = slots[cols[j]] if j < ns else cZ[cols[j]]
        gj = gam[j]
        for k in range(p, q):
            y[k - p] += gj * Zj[k]
    return True


@njit(cache=True, error_model="numpy")
def newton(x, state, out, cab, drop, lin, coef, contact, free, F, flin, work, wood, fac,
           windows, ctl):
    """Newton iterations of one trial from ``x`` (updated in place) until the largest
    out-of-balance force is at most ``ctl = (force_tol, max_iter, increment_floor)``.

    ``work = (R, N, slack, y)``; ``wood = (slot_of, slots, owner, next_slot, bpos, bwgt, k_d,
    cpos, cwgt, cZ, c_s)``: the slot table of the dropper columns, each dropper's two z DOF
    positions (-1: none) and weights and axial stiffness, and for each contact (rows) its two
    positions (-1: none), weights, column ``J0^-1 c`` and ``-k_c`` (``c_s = 0``: no contact
    term); ``fac``: ``J0``'s factor (``banded.solve_rows``); ``windows = (fwd, bwd, dinv,
    table, members)``: the windows around the contacts, one row of ``table`` each,
    ``(p, q, lo, hi, k_lo, k_hi, row)``: the factor of ``J0``'s block on the free positions
    [p, q), which is rows [row, row + q - p) of ``fwd``, ``bwd`` and ``dinv``, and the range
    that the residual is evaluated on after a local increment (``residual``'s ``rng``);
    ``members = (cables, droppers, stencils, springs, offsets)``: the members that touch each
    window's range (``residual``'s ``sub``), window w's at
    [offsets[w, i], offsets[w + 1, i]) of the i-th list. The windows are disjoint and far
    enough apart that the residual on one range reads nothing that a local increment of
    another moves (``Catenary``); so a local iteration leaves alone a window whose residual
    is already within the tolerance (with one window that is convergence itself).

    The contact forces are in ``contact[2]`` (written in an impedance trial). Returns (status,
    iterations, local iterations, largest |R|, slack droppers, element): status 0 converged,
    1 a non-finite increment, 2 no convergence, 3 a cable element failed (``element``), 4
    more slack droppers than slots."""
    R, N, slack, y = work
    force_tol, max_iter, floor = ctl
    alpha = coef[3]
    nf = free.size
    fw, bw, dw, wins, members = windows
    m_cab, m_drop, m_st, m_sp, m_off = members
    nw = wins.shape[0]
    fc, c_s = contact[2], wood[10]
    active = np.empty(fc.size, np.int64)
    outside = np.ones(nf, np.bool_)  # free positions in no window
    ranged = np.zeros(nf, np.bool_)  # free positions that a local evaluation writes
    for w in range(nw):
        outside[wins[w, 0]:wins[w, 1]] = False
        ranged[wins[w, 4]:wins[w, 5]] = True
    local = False  # the last increment was on the windows only
    moved = np.ones(nw, np.bool_)  # the windows it moved: their residual is due
    whole = (False, m_cab[:0], m_drop[:0], m_st[:0], m_sp[:0])  # residual's sub: every member
    res, res_far, ns, n_local, run = 0.0, 0.0, 0, 0, 0
    for it in range(max_iter):
        if local:
            for w in range(nw):
                if not moved[w]:
                    continue
                sub = (True, m_cab[m_off[w, 0]:m_off[w + 1, 0]],
                       m_drop[m_off[w, 1]:m_off[w + 1, 1]], m_st[m_off[w, 2]:m_off[w + 1, 2]],
                       m_sp[m_off[w, 3]:m_off[w + 1, 3]])
                failed = residual(x, state, out, cab, drop, lin, coef, contact, free, F, flin,
                                  R, N, (wins[w, 2], wins[w, 3], wins[w, 4], wins[w, 5]),
                                  sub)[1]
                if failed >= 0:
                    break
        else:
            failed = residual(x, state, out, cab, drop, lin, coef, contact, free, F, flin,
                              R, N, (0, x.size, 0, nf), whole)[1]
        if failed >= 0:
            return 3, it + 1, n_local, res, ns, failed
        if local:  # R changed on the ranges only: beyond them it is as at the last global one
            res, res_out = res_far, res_far
            for w in range(nw):
                for k in range(wins[w, 4], wins[w, 5]):
                    ak = abs(R[k])
                    res = max(res, ak)
                    if outside[k]:
                        res_out = max(res_out, ak)
        else:
            res, res_out, res_far = 0.0, 0.0, 0.0
            for k in range(nf):
                ak = abs(R[k])
                res = max(res, ak)
                if outside[k]:
                    res_out = max(res_out, ak)
                if not ranged[k]:
                    res_far = max(res_far, ak)
        ns = 0
        for d in range(N.size):
            if N[d] <= 0.0:
                slack[ns] = d
                ns += 1
        if res <= force_tol:
            return 0, it + 1, n_local, res, ns, -1
        na = 0
        for c in range(fc.size):
            if c_s[c] != 0.0 and fc[c] > 0.0:
                active[na] = c
                na += 1
        local = nw > 0 and res_out <= force_tol and run < LOCAL_MAX
        if local:
            n_local += 1
            run += 1
        else:
            run = 0
        big_all = 0.0
        for w in range(nw if local else 1):
            lo_k, hi_k = (wins[w, 0], wins[w, 1]) if local else (0, nf)
            if local:
                worst = 0.0
                for k in range(lo_k, hi_k):
                    worst = max(worst, abs(R[k]))
                moved[w] = worst > force_tol
                if not moved[w]:  # within the tolerance: nothing to do here
                    continue
            yv = y[lo_k:hi_k]
            for k in range(lo_k, hi_k):
                yv[k - lo_k] = -R[k]
            if local:
                rows = slice(wins[w, 6], wins[w, 6] + hi_k - lo_k)
                solve_rows((fw[rows], bw[rows], dw[rows], fac[3]), yv, yv)
            else:
                solve_rows(fac, yv, yv)
            if not _woodbury(yv, lo_k, hi_k, slack, ns, active, na, wood, fac, alpha):
                return 4, it + 1, n_local, res, ns, -1
            big = 0.0
            for k in range(hi_k - lo_k):
                big = max(big, abs(yv[k]))
            if not np.isfinite(big):
                return 1, it + 1, n_local, res, ns, -1
            for k in range(lo_k, hi_k):
                x[free[k]] += yv[k - lo_k]
            big_all = max(big_all, big)
        if big_all < floor:
            # the iterate no longer moves: its accelerations and velocities, as accepted
            xs, un, vn, an = state[0], state[1], state[2], state[3]
            a, v = out[0], out[1]
            dt, beta, gamma = coef[0], coef[1], coef[2]
            for w in range(nw if local else 1):
                if local and not moved[w]:
                    continue
                lo_k, hi_k = (wins[w, 0], wins[w, 1]) if local else (0, nf)
                for k in range(lo_k, hi_k):
                    i = free[k]
                    a[i] = (x[i] - xs[i] - un[i] - dt * vn[i]) / (beta * dt * dt) \
                        - (0.5 / beta - 1.0) * an[i]
                    v[i] = vn[i] + dt * ((1.0 - gamma) * an[i] + gamma * a[i])
            return 0, it + 1, n_local, res, ns, -1
    return 2, max_iter, n_local, res, ns, -1
