"""The compiled time step (banded.py, timestep.py, cable._update) against second paths.

Each piece is checked against an independent computation of the same quantity:
- the banded Cholesky solve and the factor of a block against scipy's sparse LU;
- ``cable._update`` against the element's closed form (the forces it returns must reproduce
  the offsets asked for), on both its paths (one step from the last evaluation, Newton);
- ``timestep.residual`` against the equation of motion assembled from ``internal_forces``, the
  sparse tangent ``K0`` and the lumped masses, on the whole line and on a local range;
- a trial's converged state against a Newton iteration written here with scipy's solver and
  the exact slack-dropper stiffness, and with local iterations or a tiny slot table against
  the plain global iteration (they change the path, not the answer);
- ``lateral_dofs``: held keeps every lateral DOF at the installed plan, free lets them move.
"""

import dataclasses

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from catenary_sim.core import cable, model, timestep
from catenary_sim.core.banded import BandedCholesky
from catenary_sim.core.model import Catenary
from contact_coupler.scenario import ScenarioError, load_scenario

DT = 5e-4


def line(name="en50318-2002-300", n_spans=3, **changes):
    return dataclasses.replace(load_scenario(name).catenary, n_spans=n_spans, **changes)


def spd_band(n, bw, seed=0):
    rng = np.random.default_rng(seed)
    offs = [rng.standard_normal(n - k) * 0.3 for k in range(1, bw + 1)]
    U = sp.diags([np.full(n, 2.0 * bw)] + offs, list(range(bw + 1)), shape=(n, n))
    return (U + sp.triu(U, 1).T).tocsr()


@pytest.mark.parametrize("n, bw", [(500, 9), (7, 6), (40, 1)])
def test_banded_solve_matches_a_sparse_lu(n, bw):
    A = spd_band(n, bw)
    b = np.random.default_rng(1).standard_normal(n)
    x = BandedCholesky(A).solve(b)
    np.testing.assert_allclose(x, spla.spsolve(A.tocsc(), b), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("p, q", [(50, 170), (60, 64)])  # a block shorter than the band too
def test_factor_of_a_block_solves_the_block(p, q):
    A = spd_band(300, 9)
    b = np.random.default_rng(2).standard_normal(q - p)
    x = BandedCholesky(A).block(p, q).solve(b)
    np.testing.assert_allclose(x, spla.spsolve(A[p:q, p:q].tocsc(), b), rtol=1e-12, atol=1e-12)


# (L0 [m], w [N/m], EA [N]) and the force at node I [N]: 0.25 m elements of the EN 50318
# contact wire and messenger, and a short steep length of wire far from straight
ELEMENTS = {
    "contact wire": ((0.25, 13.2, 1.8e7), (-20000.0, 0.0, 0.5 * 13.2 * 0.25 + 3.0)),
    "messenger": ((0.25, 10.5, 1.2e7), (-16000.0, 0.0, 0.5 * 10.5 * 0.25 - 40.0)),
    "steep, slack": ((2.0, 10.0, 1e6), (-30.0, 0.0, -15.0)),
}
ELEMENT = tuple(np.array([v]) for v in ELEMENTS["contact wire"][0])
TOL, FTOL = 1.4e-11, 1e-4  # m, N: en50318-2002-300's offset tolerance, 1e-2 of 0.01 N


def _element_after(step_axial, step_across, kind="contact wire"):
    """An exact evaluation of an element, its ends then moved along and across."""
    L0, w, EA = (np.array([v]) for v in ELEMENTS[kind][0])
    F0 = np.array([ELEMENTS[kind][1]])
    lin = cable.linearisation(F0, L0, w, EA)
    l0 = cable.offsets(F0, L0, w, EA)[0]
    n = l0 / np.linalg.norm(l0)
    t = np.cross(n, [0.0, 1.0, 0.0])
    return F0, lin, l0 + step_axial * n + step_across * t / np.linalg.norm(t)


def _force_error(F, l, kind="contact wire"):
    """K(F) (l(F) - l): how far the element's forces are from those of the offsets l [N]."""
    L0, w, EA = (np.array([v]) for v in ELEMENTS[kind][0])
    lF, G, _ = cable.flexibility(F, L0, w, EA)
    return np.abs(np.linalg.solve(G[0], lF[0] - l))


@pytest.mark.parametrize("axial, across, path", [
    (1e-9, 1e-9, 0),  # a tiny move: the one-step update
    (1e-7, 0.0, 0),  # the tension changes by ~7 N: linear in it, still one step
    (1e-7, 1e-7, 0),  # and turns a little
    (1e-7, 1e-5, 1),  # a rotation of 4e-5 rad with it: evaluated anew
    (1e-4, 1e-4, 1)])  # a large move: Newton
def test_element_update_gives_the_forces_of_the_offsets(axial, across, path):
    """The forces returned reproduce the offsets asked for, by the closed form of seed Eq. 1,
    to within the force tolerance of the one-step update (or the Newton tolerance)."""
    L0, w, EA = ELEMENT
    F0, lin, l_new = _element_after(axial, across)
    F = F0.copy()
    code = cable._update(*l_new, L0[0], w[0], EA[0], F, 0, lin, TOL, FTOL, 50)
    assert code == path
    err = _force_error(F, l_new)
    assert np.max(err) <= (FTOL if code == 0 else EA[0] / L0[0] * TOL)
    if code == 1:  # the table now holds an exact evaluation near the answer
        np.testing.assert_allclose(lin[0, 3:6], cable.offsets(lin[:1, :3], L0, w, EA)[0],
                                   rtol=0, atol=1e-15)


@pytest.mark.parametrize("kind", list(ELEMENTS))
def test_every_accepted_one_step_update_is_within_its_force_tolerance(kind):
    """Moves of all sizes and directions: whenever the one-step update is accepted, the
    closed form says its forces are within the force tolerance (for the steep, slack length
    only the offset rule can accept, and then within the offset tolerance)."""
    L0, w, EA = (np.array([v]) for v in ELEMENTS[kind][0])
    rng = np.random.default_rng(7)
    accepted = 0
    for _ in range(400):
        F0, lin, l0 = _element_after(0.0, 0.0, kind)
        l_new = l0 + 10 ** rng.uniform(-10, -5) * rng.normal(size=3)
        F = F0.copy()
        if cable._update(*l_new, L0[0], w[0], EA[0], F, 0, lin, TOL, FTOL, 50) == 0:
            accepted += 1
            err = _force_error(F, l_new, kind)
            assert np.max(err) <= max(FTOL, EA[0] / L0[0] * TOL)
    assert 20 < accepted < 400  # both paths were taken


def _moved(c, seed=3, scale=2e-4):
    """A state of the line in motion: displaced, with velocities and accelerations."""
    rng = np.random.default_rng(seed)
    x = c.x.copy()
    dx = np.zeros(c.ndof)
    dx[c.free] = scale * rng.standard_normal(c.free.size)
    return x + dx, rng


def _reference_residual(c, x, un, vn, an, fc, za, zb, Na, Nb):
    """The out-of-balance force assembled with numpy and scipy from model.py's own pieces."""
    return _reference_residual_contacts(c, x, un, vn, an, [(fc, za, zb, Na, Nb)])


def _reference_residual_contacts(c, x, un, vn, an, contacts):
    """``_reference_residual`` with several contact forces, (fc, za, zb, Na, Nb) each."""
    b, g, dt = c.beta, c.gamma, c.dt
    u = x - c._x_static
    a = (u - un - dt * vn) / (b * dt * dt) - (0.5 / b - 1.0) * an
    v = vn + dt * ((1.0 - g) * an + g * a)
    f, _, N = c.internal_forces(x, tol=c._cable_tol)
    C = c.p.rayleigh_alpha * sp.diags(c._M) + c.p.rayleigh_beta * c.K0
    f_ext = c._f_const.copy()
    for fc, za, zb, Na, Nb in contacts:
        f_ext[za] += fc * Na
        f_ext[zb] += fc * Nb
    r = C @ v - f - f_ext
    return (c._M * a + (1.0 + c.alpha) * r - c.alpha * c._r_old)[c.free], N


def _compiled_residual(c, x, un, vn, an, fc, za, zb, Na, Nb, rng=None, R=None, F=None,
                       out=None, sub=timestep.WHOLE):
    n = c.ndof
    out = (np.zeros(n), np.zeros(n), np.empty(n), np.empty(n)) if out is None else out
    R = np.zeros(c.free.size) if R is None else R
    N = np.empty(c.mesh.drop_top.size)
    flin = (c._F_lin.copy(), np.zeros(c._F_lin.shape[0], np.int64),
            np.zeros(c._F_lin.shape[0], np.int64), np.zeros(1, np.int64))
    state = (c._x_static, un, vn, an, c._r_old, c._M, c._f_const)
    F = c._F_el.copy() if F is None else F
    timestep.residual(x, state, out, c._cab, c._drop, c._lin, c._coef,
                      (np.array([[za, zb]], np.int64), np.array([[Na, Nb]]), np.array([fc]),
                       False, np.zeros(1), np.zeros(1)), c.free, F, flin, R, N,
                      (0, n, 0, c.free.size) if rng is None else rng, sub)
    return R, N, F, out


def test_residual_matches_the_assembled_equation_of_motion():
    c = Catenary(line(), DT)
    x, rng = _moved(c)
    un = np.zeros(c.ndof)
    vn, an = np.zeros(c.ndof), np.zeros(c.ndof)
    vn[c.free] = 0.05 * rng.standard_normal(c.free.size)
    an[c.free] = 5.0 * rng.standard_normal(c.free.size)
    ca, cb, Na, Nb = c.contact_element(70.0)
    args = (x, un, vn, an, 150.0, 3 * ca + 2, 3 * cb + 2, Na, Nb)
    R_ref, N_ref = _reference_residual(c, *args)
    R, N, _, _ = _compiled_residual(c, *args)
    assert np.max(np.abs(R_ref)) > 1e3  # a state far from equilibrium: every term counts
    np.testing.assert_allclose(R, R_ref, rtol=0, atol=5e-3)  # the cable offsets' tolerance
    np.testing.assert_allclose(N, N_ref, rtol=1e-12, atol=1e-9)


def test_residual_on_a_range_equals_the_whole_line_there():
    c = Catenary(line(), DT)
    x0, rng = _moved(c)
    zeros = np.zeros(c.ndof)
    ca, cb, Na, Nb = c.contact_element(70.0)
    contact = (150.0, 3 * ca + 2, 3 * cb + 2, Na, Nb)
    R, _, F, out = _compiled_residual(c, x0, zeros, zeros, zeros, *contact)
    # move the nodes of 60-80 m only, then evaluate the range they reach
    n0, n1 = np.searchsorted(c._node_x, [60.0, 80.0])
    moved = c.free[(c.free >= 3 * n0) & (c.free < 3 * n1)]
    x1 = x0.copy()
    x1[moved] += 1e-4 * rng.standard_normal(moved.size)
    lo, hi = 3 * (n0 - c._reach), 3 * (n1 + c._reach)
    rng_ = (lo, hi, int(np.searchsorted(c.free, lo)), int(np.searchsorted(c.free, hi)))
    R_local, *_ = _compiled_residual(c, x1, zeros, zeros, zeros, *contact, rng=rng_,
                                     R=R.copy(), F=F, out=out)
    R_whole, *_ = _compiled_residual(c, x1, zeros, zeros, zeros, *contact)
    # the range's own members (those a window visits) give the same numbers, bit for bit, as
    # a pass over every member that skips the others
    *lists, off = c._members([(lo, hi)])
    own = (True, *(m[off[0, i]:off[1, i]] for i, m in enumerate(lists)))
    assert 0 < own[1].size < c._cab[1].size and own[3].size < c._lin[2].size
    R_own, *_ = _compiled_residual(c, x1, zeros, zeros, zeros, *contact, rng=rng_,
                                   R=R.copy(), F=F.copy(), out=tuple(a.copy() for a in out),
                                   sub=own)
    R_skip, *_ = _compiled_residual(c, x1, zeros, zeros, zeros, *contact, rng=rng_,
                                    R=R.copy(), F=F.copy(), out=tuple(a.copy() for a in out))
    assert np.array_equal(R_own, R_skip)
    assert np.max(np.abs(R_whole - R)) > 1.0  # the move changed the residual
    np.testing.assert_allclose(R_local, R_whole, rtol=0, atol=5e-3)


def _reference_trial(c, t_next, fc, x_contact):
    """Newton's iteration of one step with scipy's sparse solver and the exact stiffness of
    the slack droppers (the tangent of the step's iterate): an independent path to the same
    converged state. ``fc`` and ``x_contact``: one each, or a list of each."""
    b, g, dt = c.beta, c.gamma, c.dt
    a_p = 2.0 * c.a - c._a_prev
    x = c.x + dt * c.v + dt * dt * ((0.5 - b) * c.a + b * a_p)
    contacts = []
    for f, xc in zip(np.atleast_1d(fc), np.atleast_1d(x_contact)):
        ca, cb, Na, Nb = c.contact_element(float(xc))
        contacts.append((float(f), 3 * ca + 2, 3 * cb + 2, Na, Nb))
    un = c.x - c._x_static
    C = c.p.rayleigh_alpha * sp.diags(c._M) + c.p.rayleigh_beta * c.K0
    for _ in range(30):
        R, _ = _reference_residual_contacts(c, x, un, c.v, c.a, contacts)
        if np.max(np.abs(R)) <= c.force_tol:
            return x
        J = sp.diags(c._M / (b * dt * dt)) + (1 + c.alpha) * (g / (b * dt) * C + c.tangent(x))
        x[c.free] -= spla.spsolve(J.tocsc()[c.free][:, c.free], R)
    raise AssertionError("the reference Newton iteration did not converge")


def _run(c, steps, x0=40.0, v=80.0, fc=140.0):
    c.start(fc, x0)
    for k in range(1, steps + 1):
        c.trial(k * DT, fc, x0 + v * k * DT)
        c.commit()


def test_trial_converges_to_the_state_of_an_independent_newton_iteration():
    c = Catenary(line(), DT)
    _run(c, 60, fc=250.0)  # the wire is lifted and in motion: a dropper is slack
    assert np.any(c.dropper_forces == 0.0)
    t, xc = 61 * DT, 40.0 + 80.0 * 61 * DT
    x_ref = _reference_trial(c, t, 250.0, xc)
    c.trial(t, 250.0, xc)
    # both meet the force tolerance; the states then agree to its compliance, far below a um
    np.testing.assert_allclose(c._trial["x"], x_ref, rtol=0, atol=1e-8)


@pytest.mark.parametrize("change", ["no local window", "four dropper slots"])
def test_local_iterations_and_few_slots_change_the_path_not_the_answer(monkeypatch, change):
    ref = Catenary(line(n_spans=6), DT)  # the window and the slots are set on construction
    if change == "no local window":
        monkeypatch.setattr(model, "LOCAL_WINDOW", 1e4)  # the window covers the line: global
    else:
        monkeypatch.setattr(model, "DROPPER_SLOTS", 4)
    other = Catenary(line(n_spans=6), DT)
    for c in (ref, other):
        c.start(200.0, 100.0)
    local, slack = 0, set()
    for k in range(1, 1001):
        for c in (ref, other):
            c.trial(k * DT, 200.0, 100.0 + 80.0 * k * DT)
            c.commit()
        local += ref.local_iterations
        slack |= set(np.flatnonzero(ref.dropper_forces == 0.0))
    # the reference iterated locally, and more droppers went slack than four slots hold
    assert local > 0 and len(slack) > 4
    # each step is converged to the force tolerance (1e-2 N on a dynamic stiffness of
    # M / (beta dt^2) ~ 5e6 N/m, ~2e-9 m), and 1000 undamped steps carry such differences on
    np.testing.assert_allclose(other.x, ref.x, rtol=0, atol=1e-7)


@pytest.mark.parametrize("force_tol", [1e-2, 1.0])
def test_the_residual_a_trial_reports_is_the_largest_of_the_whole_line(monkeypatch, force_tol):
    """After local iterations only the windows' ranges were evaluated again; the largest
    out-of-balance force that newton reports must still be that of every free DOF (its
    ``R``), not of the ranges, and the line beyond the ranges keeps the value of its last
    evaluation, so that a trial can converge on local iterations alone."""
    seen = []

    def recording(*args):
        out = timestep.newton(*args)
        R = args[11][0]
        seen.append((out[0], out[1], out[2], out[3], float(np.max(np.abs(R)))))
        return out

    monkeypatch.setattr(model, "newton", recording)
    # with 1 N the predictor often meets the tolerance beyond the window, so that a trial
    # converges on local increments alone, the window ending below the rest of the line
    c = Catenary(line(n_spans=6), DT, force_tol=force_tol)
    c.start(200.0, 100.0)
    for k in range(1, 201):
        c.trial(k * DT, 200.0, 100.0 + 80.0 * k * DT)
        c.commit()
    assert all(status == 0 for status, *_ in seen)
    assert sum(local > 0 for _, _, local, _, _ in seen) > 100  # most trials iterated locally
    if force_tol == 1.0:  # trials with one evaluation of the line (at the predictor) and
        # local ones only: 23 of the 200 (the others' first increment is global)
        assert sum(it == local + 1 for _, it, local, _, _ in seen) >= 10
    assert [res for *_, res, _ in seen] == [whole for *_, whole in seen]


def _run_two(c, steps, x0=(140.0, 40.0), v=80.0, fc=(250.0, 180.0)):
    """Two pantographs 100 m apart under constant forces."""
    c.start(list(fc), list(x0))
    for k in range(1, steps + 1):
        c.trial_contacts(k * DT, list(fc), [x + v * k * DT for x in x0])
        c.commit()


def test_two_contacts_converge_to_the_state_of_an_independent_newton_iteration():
    c = Catenary(line(n_spans=5), DT)
    _run_two(c, 60)
    t = 61 * DT
    xc = [140.0 + 80.0 * t, 40.0 + 80.0 * t]
    x_ref = _reference_trial(c, t, [250.0, 180.0], xc)
    z, C = c.trial_contacts(t, [250.0, 180.0], xc)
    np.testing.assert_allclose(c._trial["x"], x_ref, rtol=0, atol=1e-8)
    # each contact point carries its own force: both lifted, the one under more force more
    lift = z - np.array([c.contact_wire_z(x) for x in xc])  # against the committed state
    assert np.all(np.abs(lift) < 1e-2)
    # the compliances: positive on the diagonal, the two points 100 m apart all but decoupled
    assert np.all(np.diag(C) > 0.0) and abs(C[0, 1]) < 1e-6 * C[0, 0]
    assert C[0, 1] == pytest.approx(C[1, 0], rel=1e-6, abs=1e-18)


def test_each_contact_of_two_gets_the_force_of_a_single_contact_far_from_the_other():
    """The line's response to a force decays within metres in one step: under two contacts
    100 m apart, each point moves as under its own force alone, to the Newton tolerance."""
    both, alone = Catenary(line(n_spans=5), DT), Catenary(line(n_spans=5), DT)
    both.start([250.0, 180.0], [140.0, 40.0])
    alone.start(250.0, 140.0)
    both.trial_contacts(DT, [250.0, 180.0], [140.08, 40.08])
    z_alone, _ = alone.trial(DT, 250.0, 140.08)
    lead = both._trial["x"][3 * np.arange(both.n_nodes) + 2]
    ref = alone._trial["x"][3 * np.arange(alone.n_nodes) + 2]
    near = np.abs(both.X_static[:, 0] - 140.0) < 20.0
    np.testing.assert_allclose(lead[near], ref[near], rtol=0, atol=1e-8)
    far = np.abs(both.X_static[:, 0] - 40.0) < 1.0  # and the other point has moved
    assert np.max(np.abs(lead[far] - ref[far])) > 1e-5


def test_two_windows_change_the_path_not_the_answer(monkeypatch):
    ref = Catenary(line(n_spans=6), DT)
    monkeypatch.setattr(model, "LOCAL_WINDOW", 1e4)  # the window covers the line: global
    other = Catenary(line(n_spans=6), DT)
    for c in (ref, other):
        c.start([200.0, 150.0], [200.0, 80.0])
    local = 0
    for k in range(1, 601):
        for c in (ref, other):
            c.trial_contacts(k * DT, [200.0, 150.0], [200.0 + 80.0 * k * DT, 80.0 + 80.0 * k * DT])
            c.commit()
        local += ref.local_iterations
    assert local > 0 and len(ref._window[0]) == 2  # two windows, iterated on locally
    np.testing.assert_allclose(other.x, ref.x, rtol=0, atol=1e-7)


def test_an_impedance_trial_of_two_contacts_obeys_both_contact_laws():
    """The forces of an impedance trial against a second path: a trial under those forces
    gives the same wire, and each force is its contact law on that wire."""
    c = Catenary(line(n_spans=5), DT)
    _run_two(c, 40)
    t = 41 * DT
    xc = [140.0 + 80.0 * t, 40.0 + 80.0 * t]
    z_wire = np.array([c.contact_wire_z(x) for x in xc])
    z0 = z_wire + np.array([4e-3, 2e-3])  # the heads 4 and 2 mm into the wire at zero force
    c_head, Ks = np.array([-2e-5, -1e-5]), 5e4
    z, _ = c.trial_contacts(t, [0.0, 0.0], xc, impedance=(z0, c_head, Ks))
    fc = c.contact_forces.copy()
    k_c = Ks / (1.0 - Ks * c_head)
    np.testing.assert_allclose(fc, k_c * np.maximum(z0 - z, 0.0), rtol=1e-6)
    assert fc[0] > fc[1] > 0.0
    check = Catenary(line(n_spans=5), DT)
    _run_two(check, 40)
    z_check, _ = check.trial_contacts(t, list(fc), xc)
    np.testing.assert_allclose(z_check, z, rtol=0, atol=1e-8)


@pytest.mark.parametrize("lateral", ["held", "free"])
def test_lateral_dofs(lateral):
    c = Catenary(line(lateral_dofs=lateral), DT)
    y = 3 * np.arange(c.n_nodes) + 1
    held = np.isin(y, c.mesh.fixed)
    assert held.all() if lateral == "held" else held.sum() < 0.1 * y.size
    y0 = c.x[y].copy()
    _run(c, 40)
    moved = np.max(np.abs(c.x[y] - y0))
    assert moved == 0.0 if lateral == "held" else moved > 0.0


def test_a_scenario_with_unknown_lateral_dofs_is_rejected():
    with pytest.raises(ScenarioError) as e:
        load_scenario("en50318-2002-300", {"catenary.lateral_dofs": "fixed"})
    assert "catenary.lateral_dofs" in str(e.value) and "held, free" in str(e.value)
