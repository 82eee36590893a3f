"""Overhead contact line: mesh, shape finding, static solve and nonlinear dynamics.

Coordinates: x along the track, y lateral, z up [m]. Nodes ``X: (n_nodes, 3)``; the degrees of
freedom are the node coordinates, DOF ``3*i + d`` for node ``i`` and direction ``d``. With
``lateral_dofs: held`` (the default: this is a vertical model) every lateral DOF stays at the
installed plan, stagger included, and only x and z are unknowns: two thirds of them, and a
half-bandwidth of 10 instead of 15 on the EN 50318:2002 line; ``free`` solves y too
(VALIDATION.md shows it moves no statistic).

Parts (seed Section 2.1):
- messenger and contact wire: elastic catenary cable elements (``cable.py``, seed Eq. 1-6),
  plus a linear rotation-free bending stiffness ``EI`` on the lateral and vertical deviation from
  the installed shape (curvature by second differences; the installed wire carries no moment);
- droppers: straight tension-only trusses ``N = EA (l - L0)/L0`` if ``l > L0`` else 0, their
  mass lumped at the two ends (seed Section 3, step 6-4);
- supports: the messenger on a vertical spring at each support, the contact wire on the steady
  arm (lumped mass and vertical spring); both held laterally; the first end of each wire anchored,
  the last pulled by a constant balance-weight force equal to the design tension;
- lumped masses: wire and dropper masses split to the element ends, clamps, steady arms.

Shape finding: given the design heights of the contact wire (pre-sag at the droppers), the
messenger heights at the supports and the design horizontal tensions, each contact-wire segment
between breakpoints is an exact catenary through two known points, which fixes its unstrained
length and end forces; their jumps give the dropper tensions; the messenger is then found span by
span by shooting on the vertical support force until it meets the next support. The result is an
exact static equilibrium of the discrete model (checked by ``static_residual``).

Dynamics (seed Eq. 7): ``M A + C V - f_int(X) - f_ext(t) = 0`` with lumped ``M``, Rayleigh
``C = alpha M + beta K0`` (``K0`` the tangent at the static state) and the HHT-alpha scheme
(``hht_alpha = 0`` is Newmark's average-acceleration rule). Each step is solved by Newton
iterations on the exact nonlinear residual (seed Section 3, steps 6-3 to 6-9) until the largest
out-of-balance force is below ``force_tol``; the iteration matrix is the effective stiffness at
the static state, factorised once (banded Cholesky), corrected exactly by the Woodbury identity
for every slack dropper and, in an impedance trial, for each pantograph pressing on the contact
wire. Each contact point moves along the contact-wire element under its pantograph, the force
shared between the element's nodes by linear interpolation; a trial takes any number of
contacts (``trial_contacts``; ``trial`` is one pantograph's case). A trial's Newton iterations
run in one compiled call (``timestep.py``: the residual, the banded solves, the Woodbury
corrections, and iterations confined to a window around each pantograph once the rest of the
line is within tolerance); this class prepares its tables and turns its status into
exceptions.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from . import cable
from .banded import BandedCholesky, NotPositiveDefinite
from .params import CatenaryParams
from .timestep import lincomb, newton, predict, sync_rows

GRAVITY = 9.81  # m/s^2
# N: largest out-of-balance force at which a static solve has converged. Node coordinates of
# a few hundred metres carry a round-off of ~1e-13 m, which the axial stiffness EA/L0 ~ 1e8 N/m
# turns into ~1e-5 N of force noise: the tolerance stays above that floor.
STATIC_TOL = 1e-4
# N: largest out-of-balance force on any DOF at which a time step has converged. A force
# tolerance (not a displacement one) keeps the accelerations accurate at any time step: an
# accepted displacement error e is an acceleration error e / (beta dt^2). 1e-2 N is 1e-4 of the
# static contact force; VALIDATION.md shows the statistics do not move with the discretisation.
DYNAMIC_TOL = 1e-2
# m: a Newton increment this small means the iterate no longer moves (round-off floor)
INCREMENT_FLOOR = 1e-13
DYNAMIC_MAX_ITER = 25
# the force error allowed to a cable element's one-step update (cable._update), as a fraction
# of the force tolerance: the same 1e-2 that the offset tolerance below gives the stiff axis
CABLE_FORCE_FRACTION = 1e-2
# slots for the Woodbury columns of slack droppers (a few per span go slack near the
# pantograph; more than this many slack at once stops the run with a clear message)
DROPPER_SLOTS = 256
# m: half-width of the window around the contact point that Newton iterations may be confined
# to once the residual outside it is within tolerance (timestep.py); the residual beyond 20 m
# of the pantograph after the first increment is about the tolerance
LOCAL_WINDOW = 25.0
# window edges are rounded to this many nodes, so that the window's factor is reused for a while
WINDOW_QUANTUM = 64


class CatenaryDivergence(RuntimeError):
    """The nonlinear solve of the overhead line failed; the message says when and why."""


@dataclass(frozen=True)
class Mesh:
    """Node and element tables of the discretised line (all index arrays into the nodes)."""

    X: np.ndarray  # (n, 3) static (shape-found) node positions [m]
    mass: np.ndarray  # (n,) lumped mass [kg]
    cw_nodes: np.ndarray  # contact-wire nodes in order of x
    mw_nodes: np.ndarray  # messenger nodes in order of x
    cw_supports: np.ndarray  # contact-wire node at each support (steady arm)
    mw_supports: np.ndarray  # messenger node at each support
    cable_I: np.ndarray
    cable_J: np.ndarray
    cable_L0: np.ndarray  # unstrained lengths [m]
    cable_w: np.ndarray  # weight per unstrained length [N/m]
    cable_EA: np.ndarray  # [N]
    cable_F: np.ndarray  # (n_el, 3) static element forces at node I [N]
    cable_wire: np.ndarray  # 0 contact wire, 1 messenger
    drop_top: np.ndarray  # messenger node of each dropper
    drop_bot: np.ndarray  # contact-wire node of each dropper
    drop_L0: np.ndarray  # unstrained dropper lengths [m]
    drop_EA: np.ndarray  # [N]
    f_const: np.ndarray  # (n, 3) constant external forces [N]: lumped weights, preloads, end tension
    fixed: np.ndarray  # fixed DOF indices
    spring_nodes: np.ndarray  # nodes on a vertical support spring
    spring_k: np.ndarray  # their stiffness [N/m]


def _breakpoints(p: CatenaryParams) -> np.ndarray:
    """x of every support and dropper, in order."""
    span = np.concatenate(([0.0], np.asarray(p.droppers.positions), [p.span_length]))
    xs = [s * p.span_length + span[:-1] for s in range(p.n_spans)]
    return np.concatenate(xs + [[p.n_spans * p.span_length]])


def _plan(p: CatenaryParams, x: np.ndarray) -> np.ndarray:
    """Lateral position of both wires: straight between supports at +/- stagger."""
    s = np.clip(np.floor(x / p.span_length).astype(int), 0, p.n_spans - 1)
    t = x / p.span_length - s
    sign = np.where(s % 2 == 0, 1.0, -1.0)
    return p.stagger * sign * (1.0 - 2.0 * t)


def _presag(p: CatenaryParams, x: np.ndarray) -> np.ndarray:
    """Design pre-sag of the contact wire at the breakpoints (0 at supports)."""
    local = np.concatenate(([0.0], np.asarray(p.presag, dtype=float)))
    per_span = np.tile(local, p.n_spans)
    return np.concatenate((per_span, [0.0]))


def _segment_through(l: np.ndarray, H: float, w: float, EA: float):
    """Catenary segments with horizontal tension H through end offsets ``l: (m, 3)``.

    Returns the vertical force V at the start node and the unstrained length L0 (Newton on the x
    and z offsets, seed Eq. 1 and 3)."""
    lh = np.hypot(l[:, 0], l[:, 1])
    e = l[:, :2] / lh[:, None]
    L0 = np.linalg.norm(l, axis=1)
    V = 0.5 * w * L0 - H * l[:, 2] / lh
    for _ in range(100):
        F = np.column_stack((-H * e[:, 0], -H * e[:, 1], V))
        lc, G, dL0 = cable.flexibility(F, L0, np.full_like(L0, w), np.full_like(L0, EA))
        r = np.column_stack((np.hypot(lc[:, 0], lc[:, 1]) - lh, lc[:, 2] - l[:, 2]))
        if np.max(np.abs(r)) < 1e-12:
            return V, L0
        # d lh/d(.) = e . d(lx, ly)/d(.)
        a = e[:, 0] * G[:, 0, 2] + e[:, 1] * G[:, 1, 2]
        b = e[:, 0] * dL0[:, 0] + e[:, 1] * dL0[:, 1]
        c, d = G[:, 2, 2], dL0[:, 2]
        det = a * d - b * c
        V -= (d * r[:, 0] - b * r[:, 1]) / det
        L0 -= (-c * r[:, 0] + a * r[:, 1]) / det
    raise cable.CableConvergenceError("shape finding: a contact-wire segment did not converge")


def _segment_from_start(lh: np.ndarray, e: np.ndarray, V: np.ndarray, H: float, w: float,
                        EA: float):
    """Catenary segments of plan length ``lh`` leaving a node with vertical force V.

    Returns (L0, lz): the unstrained length that spans ``lh`` and the height change."""
    L0 = lh.copy()
    wv, EAv = np.full_like(lh, w), np.full_like(lh, EA)
    F = np.column_stack((-H * e[:, 0], -H * e[:, 1], V))
    for _ in range(100):
        lc, _, dL0 = cable.flexibility(F, L0, wv, EAv)
        r = np.hypot(lc[:, 0], lc[:, 1]) - lh
        if np.max(np.abs(r)) < 1e-12:
            return L0, lc[:, 2]
        L0 -= r / (e[:, 0] * dL0[:, 0] + e[:, 1] * dL0[:, 1])
    raise cable.CableConvergenceError("shape finding: a messenger segment did not converge")


def _subdivide(P0, F0, L0_seg, n_el, w, EA):
    """Split catenary segments into ``n_el`` elements of equal unstrained length.

    Returns node positions (interior and start, in order) and the elements' start forces."""
    nodes, forces, lengths = [], [], []
    for k in range(len(L0_seg)):
        s = L0_seg[k] * np.arange(n_el[k]) / n_el[k]
        F = np.repeat(F0[k][None, :], n_el[k], axis=0)
        off = cable.offsets(F, s, np.full_like(s, w), np.full_like(s, EA))
        nodes.append(P0[k] + off)
        F[:, 2] -= w * s
        forces.append(F)
        lengths.append(np.full(n_el[k], L0_seg[k] / n_el[k]))
    return np.vstack(nodes), np.vstack(forces), np.concatenate(lengths)


def build_mesh(p: CatenaryParams) -> Mesh:
    """Discretise the line and find its installed shape (see the module docstring)."""
    g = GRAVITY
    cw, mw, dr = p.contact_wire, p.messenger, p.droppers
    xb = _breakpoints(p)
    nb = xb.size
    n_d = len(dr.positions)
    is_support = np.zeros(nb, bool)
    is_support[:: n_d + 1] = True
    yb = _plan(p, xb)
    zc = p.contact_wire_height - _presag(p, xb)
    wc, wm = cw.mass_per_length * g, mw.mass_per_length * g

    # contact wire: exact catenary segments between the design points
    Pc = np.column_stack((xb, yb, zc))
    lc = np.diff(Pc, axis=0)
    Vc, L0c = _segment_through(lc, cw.tension, wc, cw.EA)
    lh = np.hypot(lc[:, 0], lc[:, 1])
    e = lc[:, :2] / lh[:, None]
    Fc = np.column_stack((-cw.tension * e[:, 0], -cw.tension * e[:, 1], Vc))

    # vertical force the segments leave unbalanced at each breakpoint (positive = net up)
    def unbalanced(V, L0, w):
        up = np.zeros(nb)
        up[1:] += V - w * L0  # segment ending here pulls the node with F3 - w L0
        up[:-1] -= V  # segment starting here pulls it with -F3
        return up

    # dropper length and lumped masses depend on the messenger height; iterate the split of the
    # dropper's own weight between its ends (a few passes converge to round-off)
    clamp_c = dr.clamp_mass_contact_wire
    clamp_m = dr.clamp_mass_messenger
    zm_guess = np.full(nb, p.contact_wire_height + p.encumbrance)
    for _ in range(20):
        ld = zm_guess - zc  # droppers are vertical (both wires share the plan)
        m_drop = dr.mass_per_length * np.where(is_support, 0.0, ld)
        N = (0.5 * m_drop + clamp_c) * g - unbalanced(Vc, L0c, wc)  # dropper tension at bottom
        N[is_support] = 0.0
        load = np.where(is_support, 0.0, N + (0.5 * m_drop + clamp_m) * g)
        zm, Vm, L0m = _messenger(p, xb, yb, load, wm)
        if np.max(np.abs(zm - zm_guess)) < 1e-13:
            break
        zm_guess = zm
    if np.any(N[~is_support] <= 0.0):
        k = int(np.flatnonzero((N <= 0.0) & ~is_support)[0])
        raise ValueError(
            f"shape finding: dropper at x = {xb[k]:.3f} m would be in compression "
            f"({N[k]:.1f} N); the design pre-sag cannot be held by tension-only droppers")
    ld = zm - zc
    if np.any(ld[~is_support] <= 0.0):
        raise ValueError("shape finding: the messenger sags below the contact wire; "
                         "increase the encumbrance")
    Pm = np.column_stack((xb, yb, zm))
    lm = np.diff(Pm, axis=0)
    em = lm[:, :2] / np.hypot(lm[:, 0], lm[:, 1])[:, None]
    Fm = np.column_stack((-mw.tension * em[:, 0], -mw.tension * em[:, 1], Vm))

    # subdivide segments into elements
    seg_len = np.diff(xb)
    n_c = np.maximum(1, np.ceil(seg_len / cw.element_length - 1e-9).astype(int))
    n_m = np.maximum(1, np.ceil(seg_len / mw.element_length - 1e-9).astype(int))
    Xc, FcE, L0cE = _subdivide(Pc[:-1], Fc, L0c, n_c, wc, cw.EA)
    Xm, FmE, L0mE = _subdivide(Pm[:-1], Fm, L0m, n_m, wm, mw.EA)
    Xc = np.vstack((Xc, Pc[-1]))
    Xm = np.vstack((Xm, Pm[-1]))
    bc = np.concatenate(([0], np.cumsum(n_c)))  # breakpoint -> local contact-wire node
    bm = np.concatenate(([0], np.cumsum(n_m)))

    # global numbering in order of x keeps the matrices banded
    Xall = np.vstack((Xc, Xm))
    wire = np.concatenate((np.zeros(len(Xc), int), np.ones(len(Xm), int)))
    order = np.lexsort((wire, Xall[:, 0]))
    new = np.empty_like(order)
    new[order] = np.arange(order.size)
    cwn = new[: len(Xc)]
    mwn = new[len(Xc):]
    X = Xall[order]
    n = X.shape[0]

    I = np.concatenate((cwn[:-1], mwn[:-1]))
    J = np.concatenate((cwn[1:], mwn[1:]))
    L0 = np.concatenate((L0cE, L0mE))
    wv = np.concatenate((np.full(L0cE.size, wc), np.full(L0mE.size, wm)))
    EA = np.concatenate((np.full(L0cE.size, cw.EA), np.full(L0mE.size, mw.EA)))
    Fel = np.vstack((FcE, FmE))
    cable_wire = np.concatenate((np.zeros(L0cE.size, int), np.ones(L0mE.size, int)))

    mass = np.zeros(n)
    rho = wv / g
    np.add.at(mass, I, 0.5 * rho * L0)
    np.add.at(mass, J, 0.5 * rho * L0)

    drop_b = np.flatnonzero(~is_support)
    top, bot = mwn[bm[drop_b]], cwn[bc[drop_b]]
    Nd, ldd = N[drop_b], ld[drop_b]
    if dr.stiffness is not None:
        L0d = ldd - Nd / dr.stiffness
        EAd = dr.stiffness * L0d
    else:
        EAd = np.full(drop_b.size, dr.EA)
        L0d = EAd * ldd / (EAd + Nd)
    md = dr.mass_per_length * ldd  # as in the shape finding: mass of the installed length
    np.add.at(mass, top, 0.5 * md + clamp_m)
    np.add.at(mass, bot, 0.5 * md + clamp_c)
    cws, mws = cwn[bc[is_support]], mwn[bm[is_support]]
    mass[cws] += p.steady_arm_mass

    # constant forces: weight of lumped (non-cable) masses, support preloads, end tension
    f = np.zeros((n, 3))
    f[:, 2] -= (mass - _cable_mass(n, I, J, rho, L0)) * g
    up_c = unbalanced(Vc, L0c, wc)
    up_m = unbalanced(Vm, L0m, wm)
    f[cws[1:-1], 2] += p.steady_arm_mass * g - up_c[is_support][1:-1]
    f[mws[1:-1], 2] += -up_m[is_support][1:-1]
    for nodes, F_last in ((cwn, Fc[-1]), (mwn, Fm[-1])):
        f[nodes[-1], 0] -= F_last[0]  # the balance weight holds the design tension
    fixed = []
    for nodes, sup in ((cwn, cws), (mwn, mws)):
        fixed += [3 * nodes[0], 3 * nodes[0] + 1, 3 * nodes[0] + 2]
        fixed += [3 * nodes[-1] + 1, 3 * nodes[-1] + 2]
        fixed += list(3 * sup[1:-1] + 1)  # lateral restraint at the supports
    if p.lateral_dofs == "held":
        fixed += list(3 * np.arange(X.shape[0]) + 1)
    spring_nodes = np.concatenate((cws[1:-1], mws[1:-1]))
    spring_k = np.concatenate((np.full(cws.size - 2, p.steady_arm_stiffness),
                               np.full(mws.size - 2, p.messenger_support_stiffness)))
    return Mesh(X=X, mass=mass, cw_nodes=cwn, mw_nodes=mwn, cw_supports=cws, mw_supports=mws,
                cable_I=I, cable_J=J, cable_L0=L0, cable_w=wv, cable_EA=EA, cable_F=Fel,
                cable_wire=cable_wire, drop_top=top, drop_bot=bot, drop_L0=L0d, drop_EA=EAd,
                f_const=f, fixed=np.unique(fixed), spring_nodes=spring_nodes,
                spring_k=spring_k)


def _cable_mass(n, I, J, rho, L0):
    m = np.zeros(n)
    np.add.at(m, I, 0.5 * rho * L0)
    np.add.at(m, J, 0.5 * rho * L0)
    return m


def _messenger(p: CatenaryParams, xb, yb, load, wm):
    """Messenger heights at the breakpoints by shooting, span by span, on the support force."""
    mw = p.messenger
    n_d = len(p.droppers.positions)
    nseg = n_d + 1
    z_top = p.contact_wire_height + p.encumbrance
    lx = np.diff(xb).reshape(p.n_spans, nseg)
    ly = np.diff(yb).reshape(p.n_spans, nseg)
    lh = np.hypot(lx, ly)
    e = np.stack((lx / lh, ly / lh), axis=-1)
    P = load[:-1].reshape(p.n_spans, nseg)  # load at each segment's start node

    def walk(V0):
        V = V0.copy()
        z = np.zeros(p.n_spans)
        Vs, L0s, zs = [], [], [z.copy()]
        for k in range(nseg):
            V = V - P[:, k] if k else V
            L0, dz = _segment_from_start(lh[:, k], e[:, k], V, mw.tension, wm, mw.EA)
            Vs.append(V.copy())
            L0s.append(L0)
            z = z + dz
            zs.append(z.copy())
            V = V - wm * L0
        return z, np.array(Vs).T, np.array(L0s).T, np.array(zs).T

    V0 = 0.5 * (wm * p.span_length + P.sum(axis=1))
    for _ in range(50):
        zend, Vs, L0s, zs = walk(V0)
        h = 1e-3 * np.maximum(np.abs(V0), 1.0)
        zend2 = walk(V0 + h)[0]
        dV = -zend / ((zend2 - zend) / h)
        V0 = V0 + dV
        if np.max(np.abs(dV)) < 1e-9:
            break
    zend, Vs, L0s, zs = walk(V0)
    zm = np.concatenate((z_top + zs[:, :-1].ravel(), [z_top]))
    return zm, Vs.ravel(), L0s.ravel()


def _bending_stencils(X: np.ndarray, nodes: np.ndarray, EI: float):
    """Rotation-free bending stiffness of one wire on its y and z DOFs, as stencils.

    Curvature at an interior node from second differences on the (uneven) x spacing,
    kappa_i = 2 ((u_{i+1}-u_i)/h2 - (u_i-u_{i-1})/h1)/(h1+h2); energy (EI/2) sum kappa_i^2 (h1+h2)/2,
    so each stencil adds ``w c c^T`` on its three DOFs. Returns (DOFs (3, k), c (3, k), w (k,)),
    the y stencils first."""
    if EI == 0.0 or nodes.size < 3:
        return np.zeros((3, 0), np.int64), np.zeros((3, 0)), np.zeros(0)
    x = X[nodes, 0]
    h1, h2 = x[1:-1] - x[:-2], x[2:] - x[1:-1]
    s = h1 + h2
    c = np.vstack((2 / (h1 * s), -2 / (h1 * h2), 2 / (h2 * s)))  # stencil of kappa_i
    trip = np.vstack((nodes[:-2], nodes[1:-1], nodes[2:]))
    dofs = np.hstack([3 * trip + d for d in (1, 2)]).astype(np.int64)
    return dofs, np.hstack((c, c)), np.tile(EI * s / 2.0, 2)


def _stencil_matrix(dofs, c, w, ndof: int) -> sp.csr_matrix:
    rows = np.concatenate([dofs[a] for a in range(3) for b in range(3)])
    cols = np.concatenate([dofs[b] for a in range(3) for b in range(3)])
    vals = np.concatenate([w * c[a] * c[b] for a in range(3) for b in range(3)])
    return sp.csr_matrix((vals, (rows, cols)), shape=(ndof, ndof))


class Catenary:
    """The overhead line: static state, tangent, and the stepping contract of DESIGN.md.

    ``trial(t_next, contact_force, x_contact)`` returns the contact-wire height at the contact
    point and its compliance; ``commit()`` accepts it; ``checkpoint()``/``restore()`` copy state.
    """

    def __init__(self, params: CatenaryParams, dt: float, hht_alpha: float = 0.0,
                 force_tol: float = DYNAMIC_TOL):
        if not -1.0 / 3.0 <= hht_alpha <= 0.0:
            raise ValueError(f"hht_alpha: must be in [-1/3, 0], got {hht_alpha}")
        self.p = params
        self.dt = dt
        self.mesh = m = build_mesh(params)
        self.n_nodes = m.X.shape[0]
        self.ndof = 3 * self.n_nodes
        free = np.ones(self.ndof, bool)
        free[m.fixed] = False
        self.free = np.flatnonzero(free)
        self.X_static = m.X.copy()
        self._x_static = self.X_static.ravel().copy()
        # flat DOF indices (3, n) of the element ends, in the component layout of cable.py
        d3 = np.arange(3)[:, None]
        self._iI = np.ascontiguousarray(3 * m.cable_I[None, :] + d3)
        self._iJ = np.ascontiguousarray(3 * m.cable_J[None, :] + d3)
        n_d = m.drop_top.size
        self._dT, self._dB = 3 * m.drop_top[None, :] + d3, 3 * m.drop_bot[None, :] + d3
        cols = np.arange(3 * n_d)
        self._Dd = sp.csr_matrix(
            (np.concatenate((np.ones(3 * n_d), -np.ones(3 * n_d))),
             (np.concatenate((self._dT.ravel(), self._dB.ravel())), np.tile(cols, 2))),
            shape=(self.ndof, 3 * n_d))
        st = [_bending_stencils(m.X, nodes, wire.EI) for nodes, wire in
              ((m.cw_nodes, params.contact_wire), (m.mw_nodes, params.messenger))]
        st = tuple(np.ascontiguousarray(np.concatenate([s[i] for s in st], axis=-1).T)
                   for i in range(3))
        spring_dof = (3 * m.spring_nodes + 2).astype(np.int64)
        # bending and support springs act linearly on the displacement from the static state
        self._lin = st + (spring_dof, np.asarray(m.spring_k, float))
        self._K_lin = (_stencil_matrix(*(s.T for s in st), self.ndof)
                       + sp.coo_matrix((m.spring_k, (spring_dof, spring_dof)),
                                          shape=(self.ndof, self.ndof))).tocsr()
        self._f_const = m.f_const.ravel().copy()
        self._M = np.repeat(m.mass, 3)
        # static equilibrium of the discrete model (exact by construction; polished by Newton)
        self._F_el = np.ascontiguousarray(m.cable_F)  # (n_el, 3) element forces at node I
        self.x = self._x_static.copy()
        self.static_solve()
        self._x_static = self.x.copy()
        self.X_static = self.x.reshape(-1, 3).copy()
        K0 = self.tangent(self.x)
        self.K0 = K0
        a = params.rayleigh_alpha
        C = (a * sp.diags(self._M) + params.rayleigh_beta * K0).tocsr()
        self.alpha = hht_alpha
        self.beta = (1.0 - hht_alpha) ** 2 / 4.0
        self.gamma = 0.5 - hht_alpha
        b, gm = self.beta, self.gamma
        J = (sp.diags(self._M / (b * dt * dt)) + (1.0 + hht_alpha) * (gm / (b * dt) * C + K0))
        try:
            self._lu = BandedCholesky(J.tocsr()[self.free][:, self.free])
        except NotPositiveDefinite as e:
            raise CatenaryDivergence(f"effective stiffness: {e}") from None
        # The cable forces must be ten times more accurate than the force tolerance: an offset
        # error e makes a force error (EA/L0) e along the stiff axial direction.
        self._cable_tol = min(cable.NEWTON_TOL,
                              0.1 * force_tol / float(np.max(m.cable_EA / m.cable_L0)))
        self.force_tol = force_tol
        self._dof_pos = np.full(self.ndof, -1)
        self._dof_pos[self.free] = np.arange(self.free.size)
        self._compliance_cache = {}
        # what the compiled time step needs (timestep.py): the static element tangents for the
        # stiffness-proportional damping, the linear springs, the coefficients of the scheme
        self._F_lin = cable.linearisation(self._F_el, m.cable_L0, m.cable_w, m.cable_EA)
        self._flin = (self._F_lin.copy(), np.zeros(self._F_lin.shape[0], np.int64),
                      np.zeros(self._F_lin.shape[0], np.int64), np.zeros(1, np.int64))
        KF0, Kd0 = self._element_tangents(self.x)
        sym = ([0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2])
        self._cab = (np.ascontiguousarray(np.vstack((self._iI, self._iJ)).T), m.cable_L0,
                     m.cable_w, m.cable_EA, np.ascontiguousarray(KF0[:, sym[0], sym[1]]))
        self._drop = (np.ascontiguousarray(np.vstack((self._dT, self._dB)).T), m.drop_L0,
                      m.drop_EA, np.ascontiguousarray(Kd0[:, sym[0], sym[1]]))
        moving = ~np.all(np.isin(self._lin[0], m.fixed), axis=1)  # stencils on held DOFs do nothing
        self._lin = (np.ascontiguousarray(self._lin[0][moving]),
                     np.ascontiguousarray(self._lin[1][moving]), self._lin[2][moving],
                     self._lin[3], self._lin[4])
        self._coef = (float(dt), float(b), float(gm), float(hht_alpha), float(a),
                      float(params.rayleigh_beta), float(self._cable_tol),
                      CABLE_FORCE_FRACTION * force_tol)
        self._ctl = (float(force_tol), DYNAMIC_MAX_ITER, INCREMENT_FLOOR)
        self._fac = self._lu.fac
        nd = m.drop_top.size
        bpos = np.stack([self._dof_pos[3 * m.drop_top + 2], self._dof_pos[3 * m.drop_bot + 2]], 1)
        n_slots = min(nd, DROPPER_SLOTS)
        # the columns J0^-1 b_d of slack droppers, kept in slots (timestep.newton)
        self._wood = (np.full(nd, -1, np.int64), np.zeros((n_slots, self.free.size)),
                      np.full(n_slots, -1, np.int64), np.zeros(1, np.int64),
                      np.ascontiguousarray(bpos.astype(np.int64)),
                      np.where(bpos >= 0, np.array([1.0, -1.0]), 0.0),
                      m.drop_EA / m.drop_L0)
        self._scratch = (np.empty(self.free.size), np.empty(nd, np.int64),
                         np.empty(self.free.size), np.empty(self.ndof))
        # how far (in node numbers) an element, dropper or stencil reaches: the margin of the
        # residual's range around a local increment
        st_nodes = self._lin[0] // 3
        self._reach = int(max(np.max(np.abs(m.cable_J - m.cable_I)),
                              np.max(np.abs(m.drop_bot - m.drop_top), initial=0),
                              np.max(st_nodes.max(1) - st_nodes.min(1), initial=0)))
        self._node_x = self.X_static[:, 0].tolist()  # sorted: bisect, twice a step
        self._window_half = LOCAL_WINDOW
        self._window = None
        # committed dynamic state (displacement u = x - x_static)
        self.t = 0.0
        self.v = np.zeros(self.ndof)
        self.a = np.zeros(self.ndof)
        self._a_prev = self.a
        self._r_old = np.zeros(self.ndof)  # C v - f_int - f_ext at the committed state
        self._cw_x_list = self.X_static[m.cw_nodes, 0].tolist()
        self._cw_nodes_list = [int(k) for k in m.cw_nodes]
        self._trial = None
        self.iterations = 0
        self.local_iterations = 0  # of them, confined to the window around the pantograph
        self.dropper_forces = self.internal_forces(self.x)[2]

    # ----------------------------------------------------------------- forces and tangent
    def internal_forces(self, x: np.ndarray, F0=None, tol=cable.NEWTON_TOL):
        """Forces of cables (with their weight), droppers, bending and support springs on the
        nodes, flat (ndof,) [N]. ``F0`` (n_el, 3) warm-starts the cable forces; ``tol`` is the
        accuracy of the cable end offsets [m]. Returns (f, F_el (n_el, 3), dropper forces)."""
        m = self.mesh
        f = np.zeros(self.ndof)
        F = cable.nodal_forces_T(x, self._iI, self._iJ, m.cable_L0, m.cable_w, m.cable_EA,
                                 np.ascontiguousarray((self._F_el if F0 is None else F0).T),
                                 f, tol=tol)
        F = np.ascontiguousarray(F.T)
        d = x[self._dB] - x[self._dT]
        ld = np.sqrt(np.sum(d * d, axis=0))
        N = np.maximum(m.drop_EA * (ld - m.drop_L0) / m.drop_L0, 0.0)
        f += self._Dd @ ((N / ld) * d).ravel()  # pulls the messenger down, the wire up
        f -= self._K_lin @ (x - self._x_static)
        return f, F, N

    def _element_tangents(self, x: np.ndarray):
        """The element tangents at ``x``: ``K_F`` of every cable element (n_el, 3, 3) and the
        3x3 block ``Kd`` of every dropper (n_d, 3, 3), whose stiffness is [[Kd, -Kd], [-Kd, Kd]]
        on (top, bottom)."""
        m = self.mesh
        X = x.reshape(-1, 3)
        l = X[m.cable_J] - X[m.cable_I]
        F = cable.solve_forces(l, m.cable_L0, m.cable_w, m.cable_EA, self._F_el)
        KF = cable.tangent(F, m.cable_L0, m.cable_w, m.cable_EA)
        d = X[m.drop_bot] - X[m.drop_top]
        ld = np.linalg.norm(d, axis=1)
        nvec = d / ld[:, None]
        taut = ld > m.drop_L0
        N = np.where(taut, m.drop_EA * (ld - m.drop_L0) / m.drop_L0, 0.0)
        k_ax = np.where(taut, m.drop_EA / m.drop_L0, 0.0)
        Kd = (k_ax - N / ld)[:, None, None] * nvec[:, :, None] * nvec[:, None, :] \
            + (N / ld)[:, None, None] * np.eye(3)
        return KF, Kd

    def tangent(self, x: np.ndarray) -> sp.csr_matrix:
        """Tangent stiffness ``K = -d f_int / dX`` (sparse, all DOFs)."""
        m = self.mesh
        KF, Kd = self._element_tangents(x)
        Ke = cable.element_stiffness(KF)
        dofs = np.hstack([3 * m.cable_I[:, None] + np.arange(3), 3 * m.cable_J[:, None] + np.arange(3)])
        rows = np.repeat(dofs, 6, axis=1).ravel()
        cols = np.tile(dofs, (1, 6)).ravel()
        K = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(self.ndof, self.ndof))
        Kd6 = np.concatenate((np.concatenate((Kd, -Kd), axis=2),
                              np.concatenate((-Kd, Kd), axis=2)), axis=1)
        ddofs = np.hstack([3 * m.drop_top[:, None] + np.arange(3), 3 * m.drop_bot[:, None] + np.arange(3)])
        rows = np.repeat(ddofs, 6, axis=1).ravel()
        cols = np.tile(ddofs, (1, 6)).ravel()
        K = K + sp.coo_matrix((Kd6.ravel(), (rows, cols)), shape=(self.ndof, self.ndof))
        return (K + self._K_lin).tocsr()

    def static_residual(self, x=None) -> float:
        """Largest out-of-balance force on a free DOF [N] (0 at static equilibrium)."""
        x = self.x if x is None else x
        f, _, _ = self.internal_forces(x)
        return float(np.max(np.abs((f + self._f_const)[self.free])))

    def static_solve(self, x0=None, max_iter=50) -> int:
        """Full Newton solve of the static equilibrium from ``x0`` (its fixed DOFs are kept);
        returns the iterations. On failure the state is left as it was."""
        x = self.x.copy() if x0 is None else np.asarray(x0, float).ravel().copy()
        F_saved = self._F_el.copy()
        # cable offsets accurate enough that their force error, (EA/L0) tol, is far below
        # the out-of-balance tolerance
        tol = 0.1 * STATIC_TOL / float(np.max(self.mesh.cable_EA / self.mesh.cable_L0))
        for it in range(max_iter):
            f, F, _ = self.internal_forces(x, tol=tol)
            self._F_el = F
            r = (f + self._f_const)[self.free]
            if np.max(np.abs(r)) <= STATIC_TOL:
                self.x = x
                return it
            K = self.tangent(x).tocsc()[self.free][:, self.free]
            dx = spla.spsolve(K.tocsc(), r)
            x[self.free] += dx
        self._F_el = F_saved
        raise CatenaryDivergence(f"static solve did not converge in {max_iter} iterations "
                                 f"(out-of-balance {np.max(np.abs(r)):.3e} N)")

    # ----------------------------------------------------------------- contact point
    def contact_element(self, x_contact: float):
        """Contact-wire nodes (a, b) around ``x_contact`` and the linear weights (Na, Nb)."""
        cw_x = self._cw_x_list  # bisect on a list: this runs twice a step
        k = min(max(bisect.bisect_right(cw_x, x_contact) - 1, 0), len(cw_x) - 2)
        xa, xb = cw_x[k], cw_x[k + 1]
        s = (x_contact - xa) / (xb - xa)
        return self._cw_nodes_list[k], self._cw_nodes_list[k + 1], 1.0 - s, s

    def _window_nodes(self, x_contact: float) -> tuple[int, int]:
        """Nodes [n0, n1) of the window around ``x_contact``, rounded to ``WINDOW_QUANTUM``."""
        q_n, h = WINDOW_QUANTUM, self._window_half
        n0 = bisect.bisect_left(self._node_x, x_contact - h) // q_n * q_n
        n1 = min(-(-bisect.bisect_left(self._node_x, x_contact + h) // q_n) * q_n, self.n_nodes)
        return n0, n1

    def _local_windows(self, x_contacts):
        """The windows of local Newton iterations around the contact points (``timestep.newton``'s
        ``windows``): their factors, free positions [p, q) and the residual's ranges. Windows
        that overlap or come closer than four reaches of an element are merged, so that the
        residual on one never reads what an increment on another moves; none if the windows
        would cover most of the line."""
        spans = sorted(self._window_nodes(x) for x in x_contacts)
        merged = [list(spans[0])]
        for n0, n1 in spans[1:]:
            if n0 < merged[-1][1] + 4 * self._reach:
                merged[-1][1] = max(merged[-1][1], n1)
            else:
                merged.append([n0, n1])
        key = tuple(tuple(m) for m in merged)
        if self._window is not None and self._window[0] == key:
            return self._window[1]
        free, width = self.free, self._fac[0].shape[1]
        rows, fws, bws, ds, row = [], [], [], [], 0
        for n0, n1 in key:
            p, q = int(np.searchsorted(free, 3 * n0)), int(np.searchsorted(free, 3 * n1))
            lo, hi = 3 * max(0, n0 - self._reach), 3 * min(self.n_nodes, n1 + self._reach)
            rows.append((p, q, lo, hi, int(np.searchsorted(free, lo)),
                         int(np.searchsorted(free, hi)), row))
            f = self._lu.block(p, q)
            fws.append(f.fwd)
            bws.append(f.bwd)
            ds.append(f.dinv)
            row += q - p
        if row > free.size // 2:  # a short line: the windows would be most of it
            rows, fws, bws, ds = [], [np.zeros((0, width))], [np.zeros((0, width))], [np.zeros(0)]
        self._window = (key, tuple(np.ascontiguousarray(np.concatenate(a)) for a in (fws, bws, ds))
                        + (np.array(rows, np.int64).reshape(-1, 7),
                           self._members([(r[2], r[3]) for r in rows])))
        return self._window[1]

    def _members(self, ranges):
        """The cable elements, droppers, bending stencils and support springs that touch each
        DOF range [lo, hi) (``timestep.newton``'s ``members``): what a residual on the range
        must visit, in the order of the tables."""
        IJ, TB, st, sp = self._cab[0], self._drop[0], self._lin[0], self._lin[3]
        lists = [[], [], [], []]
        for lo, hi in ranges:
            def inside(d):
                return (d >= lo) & (d < hi)
            for i, hit in enumerate((inside(IJ[:, 0]) | inside(IJ[:, 3]),
                                     inside(TB[:, 0]) | inside(TB[:, 3]),
                                     inside(st).any(axis=1), inside(sp))):
                lists[i].append(np.flatnonzero(hit).astype(np.int64))
        offsets = np.zeros((len(ranges) + 1, 4), np.int64)
        for i, parts in enumerate(lists):
            offsets[1:, i] = np.cumsum([p.size for p in parts])
        return tuple(np.concatenate(parts) if parts else np.zeros(0, np.int64)
                     for parts in lists) + (offsets,)

    def _unit_responses(self, nodes):
        """J0^-1 e_z at each of ``nodes`` (reduced DOFs), kept for the nodes of the current
        contact elements: when a pantograph moves on to the next element, the node they share
        keeps its column (one banded solve instead of two)."""
        cols = self._compliance_cache  # {node: column} of the current elements' nodes
        if any(node not in cols for node in nodes):
            fresh = {}
            for node in nodes:
                if node in cols:
                    fresh[node] = cols[node]
                    continue
                e = np.zeros(self.free.size)
                pos = self._dof_pos[3 * node + 2]
                if pos >= 0:
                    e[pos] = 1.0
                fresh[node] = self._lu.solve(e) if pos >= 0 else e
            self._compliance_cache = cols = fresh
        return [cols[node] for node in nodes]

    def _contact_columns(self, elements):
        """``J0^-1 c`` of each contact (rows), c its weights on its two contact-wire nodes."""
        nodes = [n for a, b, _, _ in elements for n in (a, b)]
        units = self._unit_responses(nodes)
        cZ = np.empty((len(elements), self.free.size))
        for i, (_, _, Na, Nb) in enumerate(elements):
            lincomb(Na, units[2 * i], Nb, units[2 * i + 1], cZ[i])
        return cZ

    def _compliances(self, elements, cZ) -> np.ndarray:
        """d z_wire_i / d fc_j of the contact points for one step [m/N] (n_c, n_c)."""
        C = np.zeros((len(elements), len(elements)))
        for i, (a, b, Na, Nb) in enumerate(elements):
            for j in range(len(elements)):
                for node, weight in ((a, Na), (b, Nb)):
                    pos = self._dof_pos[3 * node + 2]
                    if pos >= 0:
                        C[i, j] += weight * cZ[j, pos]
        return C

    def compliance(self, x_contact: float) -> float:
        """d(contact-wire height)/d(contact force) at ``x_contact`` for one step [m/N]."""
        element = [self.contact_element(x_contact)]
        return float(self._compliances(element, self._contact_columns(element))[0, 0])

    # ----------------------------------------------------------------- stepping contract
    def trial(self, t_next: float, contact_force: float, x_contact: float, impedance=None):
        """Advance one step from the committed state under a contact force [N] at
        ``x_contact`` [m], without committing. Returns (z_contact [m], compliance [m/N]).

        ``impedance = (z0, c, Ks)`` instead makes the contact force part of the solve: the
        pantograph head stands at z0 + c fc (its trial height at zero force and its
        compliance) and presses with fc = Ks max(z0 + c fc - z_wire, 0) (seed Eq. 18), so one
        trial returns a contact force consistent with both subsystems; it is then in
        ``self.contact_force`` (``contact_force`` is ignored). One pantograph's case of
        ``trial_contacts``."""
        if impedance is not None:
            z0, c_head, Ks = impedance
            impedance = ([z0], [c_head], Ks)
        z, C = self.trial_contacts(t_next, [contact_force], [x_contact], impedance)
        return float(z[0]), float(C[0, 0])

    def trial_contacts(self, t_next: float, contact_forces, x_contacts, impedance=None):
        """``trial`` with several pantographs: contact forces [N] at ``x_contacts`` [m] (one
        each). Returns (z_contact (n_c,) [m], compliances (n_c, n_c) [m/N], d z_i / d fc_j).

        ``impedance = (z0 (n_c,), c (n_c,), Ks)``: each pantograph's head response, as in
        ``trial``; the forces are then in ``self.contact_forces``.

        Newton iterations on the exact residual (``timestep.residual``) with the static
        effective stiffness, corrected by Woodbury for the slack droppers and the contacts."""
        dt, b = self.dt, self.beta
        a_n, v_n = self.a, self.v
        elements = [self.contact_element(xc) for xc in x_contacts]
        nc = len(elements)
        cz = np.array([(3 * ca + 2, 3 * cb + 2) for ca, cb, _, _ in elements], np.int64)
        cN = np.array([(Na, Nb) for _, _, Na, Nb in elements])
        cpos = self._dof_pos[cz]
        cwgt = np.where(cpos >= 0, cN, 0.0)
        cZ = self._contact_columns(elements)
        fc = np.array(contact_forces, float)
        z0, k_c = np.zeros(nc), np.zeros(nc)
        if impedance is not None:
            z0s, c_heads, Ks = impedance
            for i in range(nc):
                z0[i] = z0s[i]
                k_c[i] = Ks / (1.0 - Ks * c_heads[i])  # contact and head springs in series
        u_n = self.x - self._x_static
        if self._trial is not None and self._trial["t"] == t_next:
            # a repeated trial of this step (coupling iteration): start from the last trial
            # moved by the linear response to the change of contact force
            x = self._trial["x"].copy()
            if impedance is None:
                for i in range(nc):
                    x[self.free] += (fc[i] - self._trial["fc"][i]) * cZ[i]
            F = self._trial["F"].copy()
        else:
            # predictor: the acceleration extrapolated linearly from the last two steps
            x = np.empty(self.ndof)
            predict(self.x, v_n, a_n, self._a_prev, dt, b, x)
            F = self._F_el.copy()
            sync_rows(self._flin[0], self._F_lin, *self._flin[1:])  # undo an uncommitted trial
        n = self.ndof
        # every entry is written by newton's first evaluation, which is of the whole line
        a, v, r = np.empty(n), np.empty(n), np.empty(n)
        R, slack, y, wl = self._scratch
        N = np.empty(self.mesh.drop_top.size)
        state = (self._x_static, u_n, v_n, a_n, self._r_old, self._M, self._f_const)
        status, it, local, res, ns, element = newton(
            x, state, (a, v, r, wl), self._cab, self._drop, self._lin, self._coef,
            (cz, cN, fc, impedance is not None, z0, k_c),
            self.free, F, self._flin, (R, N, slack, y),
            self._wood + (cpos, cwgt, cZ, -k_c), self._fac, self._local_windows(x_contacts),
            self._ctl)
        if status == 3:
            raise cable.CableConvergenceError(
                f"t = {t_next:.4f} s: the forces of cable element {element} did not converge")
        if status == 1:
            raise CatenaryDivergence(f"t = {t_next:.4f} s: non-finite Newton increment")
        if status == 2:
            raise CatenaryDivergence(
                f"t = {t_next:.4f} s: Newton did not converge in {DYNAMIC_MAX_ITER} iterations "
                f"(out-of-balance {res:.3e} N, {ns} slack droppers)")
        if status == 4:
            raise CatenaryDivergence(
                f"t = {t_next:.4f} s: {ns} droppers slack at once, more than the "
                f"{DROPPER_SLOTS} the solver keeps columns for")
        self.contact_forces = fc
        self._trial = dict(t=t_next, x=x, v=v, a=a, F=F, N=N, r=r, fc=fc)
        self.iterations = it
        self.local_iterations = local
        z = np.array([Na * x[3 * ca + 2] + Nb * x[3 * cb + 2] for ca, cb, Na, Nb in elements])
        return z, self._compliances(elements, cZ)

    @property
    def contact_force(self) -> float:
        """The first contact's force of the last impedance trial [N] (``trial``'s)."""
        return float(self.contact_forces[0])

    def commit(self) -> None:
        tr = self._trial
        self._a_prev = self.a
        self.t, self.x, self.v, self.a = tr["t"], tr["x"], tr["v"], tr["a"]
        self._F_el, self._r_old = tr["F"], tr["r"]
        self.dropper_forces = tr["N"]
        sync_rows(self._F_lin, self._flin[0], *self._flin[1:])  # the trial's evaluations
        self._trial = None

    def checkpoint(self) -> dict:
        return dict(t=self.t, x=self.x.copy(), v=self.v.copy(), a=self.a.copy(),
                    a_prev=self._a_prev.copy(), F=self._F_el.copy(), r=self._r_old.copy(),
                    F_lin=self._F_lin.copy())

    def restore(self, state: dict) -> None:
        self.t, self.x, self.v, self.a = state["t"], state["x"].copy(), state["v"].copy(), \
            state["a"].copy()
        self._F_el, self._r_old = state["F"].copy(), state["r"].copy()
        self._F_lin = state["F_lin"].copy()
        self._flin[0][:] = self._F_lin
        self._flin[1][:] = 0
        self._flin[3][0] = 0
        self._a_prev = state["a_prev"].copy()
        self._trial = None

    def start(self, contact_force, x_contact) -> None:
        """Initial state: static, at rest, with the consistent acceleration under the contact
        force applied at t = 0 (a force and its position, or one of each per pantograph)."""
        f, _, _ = self.internal_forces(self.x)
        f_ext = self._f_const.copy()
        for fc, xc in zip(np.atleast_1d(contact_force), np.atleast_1d(x_contact)):
            ca, cb, Na, Nb = self.contact_element(float(xc))
            f_ext[3 * ca + 2] += float(fc) * Na
            f_ext[3 * cb + 2] += float(fc) * Nb
        self.v[:] = 0.0
        self._r_old = -f - f_ext
        self.a = np.zeros(self.ndof)
        self.a[self.free] = -self._r_old[self.free] / self._M[self.free]
        self._a_prev = self.a

    # ----------------------------------------------------------------- outputs
    def contact_wire_z(self, x_contact: float) -> float:
        ca, cb, Na, Nb = self.contact_element(x_contact)
        return Na * self.x[3 * ca + 2] + Nb * self.x[3 * cb + 2]

    def support_uplift(self) -> np.ndarray:
        """Vertical displacement of the contact wire at every support [m] (committed)."""
        dofs = 3 * self.mesh.cw_supports + 2
        return self.x[dofs] - self._x_static[dofs]

    def geometry(self) -> dict:
        """Deformed geometry: contact wire, messenger (n, 3) and dropper end pairs (m, 2, 3)."""
        X = self.x.reshape(-1, 3)
        m = self.mesh
        return dict(contact_wire=X[m.cw_nodes], messenger=X[m.mw_nodes],
                    droppers=np.stack((X[m.drop_top], X[m.drop_bot]), axis=1))
