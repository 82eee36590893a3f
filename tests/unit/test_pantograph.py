"""Lumped pantograph: statics, modal frequencies, energy, convergence order, stepping contract."""

import dataclasses

import numpy as np
import pytest
from scipy.linalg import eigh, expm

from vehicle_track_sim.core.pantograph import Pantograph
from vehicle_track_sim.core.params import PantographParams

EN50318 = PantographParams(masses=(7.2, 15.0), stiffnesses=(4200.0, 50.0), dampings=(10.0, 90.0),
                           static_uplift=120.0, aero_coefficients=(0.0, 0.0, 0.0),
                           aero_mass_index=0)
# DSA380 masses and upper springs with a stiffer roof spring, so that every mode has a period
# that a short test run resolves.
THREE_MASS = PantographParams(masses=(7.12, 6.0, 5.8), stiffnesses=(9430.0, 14100.0, 2000.0),
                              dampings=(5.0, 10.0, 70.0), static_uplift=70.0,
                              aero_coefficients=(0.00095, 0.0017, -0.2), aero_mass_index=1)
PARAMS = {"en50318": EN50318, "three_mass": THREE_MASS}


def undamped(p):
    return dataclasses.replace(p, dampings=(0.0,) * len(p.masses))


def load_vector(p, speed_kmh, fc, roof_z=0.0, roof_v=0.0):
    """Right-hand side f of M a + C v + K u = f, built from the parameters by hand."""
    f = np.zeros(len(p.masses))
    f[0] -= fc
    f[p.aero_mass_index] += p.aero_force(speed_kmh)
    f[-1] += p.static_uplift + p.stiffnesses[-1] * roof_z + p.dampings[-1] * roof_v
    return f


def simulate(pan, n_steps, force, roof=lambda t: (0.0, 0.0)):
    """Step ``n_steps`` times with contact force force(t) and roof motion roof(t) -> (z, v);
    returns times (n_steps,), displacements and velocities (n_steps, n_dof)."""
    t, u, v = np.empty(n_steps), np.empty((n_steps, pan.n_dof)), np.empty((n_steps, pan.n_dof))
    for i in range(n_steps):
        t_next = pan.t + pan.dt
        pan.trial(t_next, force(t_next), *roof(t_next))
        pan.commit()
        t[i], u[i], v[i] = pan.t, pan.u, pan.v
    return t, u, v


def test_chain_matrices():
    pan = Pantograph(THREE_MASS, dt=1e-3, speed_kmh=300.0)
    k0, k1, k2 = THREE_MASS.stiffnesses
    c0, c1, c2 = THREE_MASS.dampings
    np.testing.assert_array_equal(pan.K, [[k0, -k0, 0], [-k0, k0 + k1, -k1], [0, -k1, k1 + k2]])
    np.testing.assert_array_equal(pan.C, [[c0, -c0, 0], [-c0, c0 + c1, -c1], [0, -c1, c1 + c2]])
    np.testing.assert_array_equal(pan.M, np.diag(THREE_MASS.masses))


@pytest.mark.parametrize("name", PARAMS)
@pytest.mark.parametrize("fc, roof_z", [(90.0, 0.0), (150.0, 0.03), (None, -0.02)])
def test_static_equilibrium_matches_hand_formula(name, fc, roof_z):
    p = PARAMS[name]
    pan = Pantograph(p, dt=1e-3, speed_kmh=300.0)
    f_aero = p.aero_force(300.0)
    assert pan.static_contact_force() == pytest.approx(p.static_uplift + f_aero, rel=1e-14)
    fc = pan.static_contact_force() if fc is None else fc
    pan.set_static(fc, roof_z)
    # Lowest spring carries the net external force; spring i carries the external forces on
    # masses 0..i (contact force down on the head, aerodynamic force up on its mass).
    k, n, j = p.stiffnesses, len(p.masses), p.aero_mass_index
    u = np.empty(n)
    u[-1] = roof_z + (p.static_uplift + f_aero - fc) / k[-1]
    for i in range(n - 2, -1, -1):
        u[i] = u[i + 1] + (-fc + (f_aero if j <= i else 0.0)) / k[i]
    np.testing.assert_allclose(pan.u, u, rtol=1e-12, atol=1e-15)
    if fc == pan.static_contact_force():
        assert pan.u[-1] == pytest.approx(roof_z, abs=1e-14)
    # a static state stays put under the same loads
    _, u_t, v_t = simulate(pan, 50, lambda t: fc, lambda t: (roof_z, 0.0))
    np.testing.assert_allclose(u_t, np.tile(u, (50, 1)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(v_t, 0.0, atol=1e-10)


def test_set_static_needs_positive_stiffness():
    p = dataclasses.replace(THREE_MASS, stiffnesses=(9430.0, 14100.0, 0.0))
    with pytest.raises(ValueError, match="^stiffnesses:"):
        Pantograph(p, dt=1e-3, speed_kmh=300.0).set_static(70.0)


def free_vibration(p, dt, n_steps):
    """Undamped response to a 10 N step of the contact force from static equilibrium."""
    pan = Pantograph(undamped(p), dt=dt, speed_kmh=300.0)
    fc = pan.static_contact_force()
    pan.set_static(fc)
    t, u, v = simulate(pan, n_steps, lambda t: fc + 10.0)
    return pan, t, u, v, np.linalg.solve(pan.K, load_vector(pan.params, 300.0, fc + 10.0))


@pytest.mark.parametrize("name", PARAMS)
def test_free_vibration_frequencies_match_eigenvalues(name):
    dt = 5e-4
    pan, t, u, _, u_eq = free_vibration(PARAMS[name], dt, 40000)
    w2, phi = eigh(pan.K, pan.M)  # M^-1 K phi = w^2 phi, phi^T M phi = I
    w = np.sqrt(w2)
    q = (u - u_eq) @ pan.M @ phi  # modal coordinates: one sinusoid each
    for i in range(len(w)):
        s = np.sign(q[:, i])
        k = np.nonzero(s[:-1] != s[1:])[0]
        # crossing times by linear interpolation, period from a straight-line fit
        tz = t[k] - q[k, i] * (t[k + 1] - t[k]) / (q[k + 1, i] - q[k, i])
        half_period = np.polyfit(np.arange(len(tz)), tz, 1)[0]
        w_sim = np.pi / half_period
        assert len(tz) >= 5
        assert w_sim == pytest.approx(w[i], rel=2e-4)
        # the trapezoidal rule's own period elongation: w_d dt = 2 arctan(w dt / 2)
        assert w_sim == pytest.approx(2.0 / dt * np.arctan(w[i] * dt / 2.0), rel=1e-6)


def test_fft_peaks_of_head_motion():
    dt, n = 1e-3, 2**16
    pan, _, u, _, u_eq = free_vibration(THREE_MASS, dt, n)
    w2 = eigh(pan.K, pan.M, eigvals_only=True)
    z = (u[:, 0] - u_eq[0]) * np.hanning(n)
    spectrum = np.abs(np.fft.rfft(z, 4 * n))
    freqs = np.fft.rfftfreq(4 * n, dt)
    for f in np.sqrt(w2) / (2 * np.pi):
        band = np.nonzero(np.abs(freqs - f) < 0.2 * f)[0]
        peak = freqs[band[np.argmax(spectrum[band])]]
        assert peak == pytest.approx(f, abs=2.0 / (4 * n * dt))


@pytest.mark.parametrize("name", PARAMS)
def test_energy_conserved_without_damping(name):
    pan, _, u, v, u_eq = free_vibration(PARAMS[name], 2e-3, 5000)
    d = u - u_eq
    energy = 0.5 * (np.einsum("ti,ij,tj->t", v, pan.M, v) + np.einsum("ti,ij,tj->t", d, pan.K, d))
    # the first step still carries the start's (pre-step) acceleration; from then on the force
    # is constant and the average-acceleration rule conserves energy exactly
    np.testing.assert_allclose(energy, energy[0], rtol=1e-10)
    assert energy[0] > 0.0


def test_equation_of_motion_holds_at_every_step():
    pan = Pantograph(THREE_MASS, dt=1e-3, speed_kmh=250.0)
    pan.set_static(pan.static_contact_force())
    for i in range(1, 200):
        z, zv = 0.01 * np.sin(3.0 * i * pan.dt), 0.03 * np.cos(3.0 * i * pan.dt)
        fc = 70.0 + 30.0 * np.sin(40.0 * i * pan.dt)
        pan.trial(i * pan.dt, fc, z, zv)
        pan.commit()
        f = load_vector(THREE_MASS, 250.0, fc, z, zv)
        np.testing.assert_allclose(pan.M @ pan.a + pan.C @ pan.v + pan.K @ pan.u, f, atol=1e-9)


def exact_forced_response(pan, t, fc_mean, fc_amp, w_fc, roof_amp, w_roof):
    """State-space solution of M a + C v + K u = f for fc = fc_mean + fc_amp sin(w_fc t) and
    roof z = roof_amp (1 - cos(w_roof t)), starting at rest in static equilibrium."""
    M, C, K, n = pan.M, pan.C, pan.K, pan.n_dof
    k, c = pan.params.stiffnesses[-1], pan.params.dampings[-1]
    e0, e1 = np.eye(n)[0], np.eye(n)[-1]
    u_const = np.linalg.solve(K, load_vector(pan.params, pan.speed_kmh, fc_mean, roof_amp))
    # harmonic loads as Re(F e^{i w t}): -fc_amp sin -> i fc_amp; roof -k Z cos + c Z w sin
    harmonics = [(w_fc, 1j * fc_amp * e0),
                 (w_roof, -roof_amp * (k + 1j * c * w_roof) * e1)]

    def particular(t):
        u, v = np.array(u_const, dtype=complex), np.zeros(n, dtype=complex)
        for w, F in harmonics:
            U = np.linalg.solve(K - w**2 * M + 1j * w * C, F) * np.exp(1j * w * t)
            u, v = u + U, v + 1j * w * U
        return np.concatenate([u.real, v.real])

    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    x0 = np.concatenate([np.linalg.solve(K, load_vector(pan.params, pan.speed_kmh, fc_mean)),
                         np.zeros(n)])
    return particular(t) + expm(A * t) @ (x0 - particular(0.0))


@pytest.mark.parametrize("name", PARAMS)
def test_forced_response_converges_with_second_order(name):
    T, load = 0.5, dict(fc_mean=100.0, fc_amp=20.0, w_fc=2 * np.pi * 3.0, roof_amp=5e-3,
                        w_roof=2 * np.pi * 1.5)
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        pan = Pantograph(PARAMS[name], dt=dt, speed_kmh=300.0)
        pan.set_static(load["fc_mean"])
        w_fc, w_r, Z = load["w_fc"], load["w_roof"], load["roof_amp"]
        simulate(pan, round(T / dt), lambda t: load["fc_mean"] + load["fc_amp"] * np.sin(w_fc * t),
                 lambda t: (Z * (1 - np.cos(w_r * t)), Z * w_r * np.sin(w_r * t)))
        x, x0 = (exact_forced_response(pan, t, **load) for t in (T, 0.0))
        errors.append(np.max(np.abs(np.concatenate([pan.u, pan.v]) - x)) / np.max(np.abs(x - x0)))
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    np.testing.assert_allclose(order, 2.0, atol=0.1)
    assert errors[-1] < 1e-3


def test_compliance_matches_finite_difference_and_limits():
    p = THREE_MASS
    pan = Pantograph(p, dt=1e-3, speed_kmh=300.0)
    pan.set_static(80.0)
    simulate(pan, 30, lambda t: 80.0 + 50.0 * np.sin(60.0 * t), lambda t: (0.002 * t, 0.002))
    t_next, fc, dfc = pan.t + pan.dt, 95.0, 1e-3
    z1, compliance = pan.trial(t_next, fc, 0.1, 0.2)
    z2, _ = pan.trial(t_next, fc + dfc, 0.1, 0.2)
    assert compliance < 0.0
    assert (z2 - z1) / dfc == pytest.approx(compliance, rel=1e-6)
    # short steps: the head mass alone reacts, u0 ~ -fc dt^2 / (4 m0) (Newmark); long steps:
    # the static compliance of the chain, -(1/k0 + 1/k1 + 1/k2)
    _, short = Pantograph(p, dt=1e-6, speed_kmh=300.0).trial(1e-6, 0.0)
    assert short == pytest.approx(-1e-12 / (4 * p.masses[0]), rel=1e-3)
    _, long = Pantograph(p, dt=1e6, speed_kmh=300.0).trial(1e6, 0.0)
    assert long == pytest.approx(-sum(1.0 / k for k in p.stiffnesses), rel=1e-6)


def test_trial_does_not_commit_and_restore_replays():
    pan = Pantograph(THREE_MASS, dt=1e-3, speed_kmh=300.0)
    pan.set_static(70.0)
    rng = np.random.default_rng(7)
    forces = 70.0 + 20.0 * rng.standard_normal(200)
    simulate(pan, 100, lambda t: forces[round(t / pan.dt) - 1])
    state = pan.checkpoint()
    t_next = pan.t + pan.dt
    first = pan.trial(t_next, 90.0, 0.01, 0.1)
    pan.trial(t_next, 10.0)
    assert pan.trial(t_next, 90.0, 0.01, 0.1) == first
    after = pan.checkpoint()
    for key in ("u", "v", "a"):
        np.testing.assert_array_equal(after[key], state[key])
    assert after["t"] == state["t"]
    pan.commit()
    assert pan.head_z == first[0]
    assert pan.t == t_next

    pan.restore(state)
    _, u1, v1 = simulate(pan, 100, lambda t: forces[round(t / pan.dt) - 1])
    pan.restore(state)
    _, u2, v2 = simulate(pan, 100, lambda t: forces[round(t / pan.dt) - 1])
    np.testing.assert_array_equal(u1, u2)
    np.testing.assert_array_equal(v1, v2)
    assert pan.head_v == v2[-1, 0]

    state["u"][0] = 123.0  # the checkpoint is a copy
    assert pan.head_z != 123.0
    pan.u[0] = 123.0  # and so are the exposed arrays
    assert pan.head_z != 123.0


def test_stepping_contract_errors():
    pan = Pantograph(EN50318, dt=1e-3, speed_kmh=300.0)
    pan.set_static(120.0)
    with pytest.raises(RuntimeError, match="^commit:"):
        pan.commit()
    with pytest.raises(ValueError, match="^t_next:"):
        pan.trial(2e-3, 120.0)
    with pytest.raises(ValueError, match="^contact_force:"):
        pan.trial(1e-3, -1.0)
    with pytest.raises(ValueError, match="^dt:"):
        Pantograph(EN50318, dt=0.0, speed_kmh=300.0)
    pan.trial(1e-3, 120.0)
    pan.restore(pan.checkpoint())
    with pytest.raises(RuntimeError):
        pan.commit()  # restore discards the pending trial
    with pytest.raises(ValueError, match="^state:"):
        pan.restore({"t": 0.0, "u": [0.0], "v": [0.0], "a": [0.0]})


def test_roof_lift_raises_every_mass():
    lift = 0.01
    pan = Pantograph(EN50318, dt=2e-3, speed_kmh=300.0)
    pan.set_static(120.0, roof_z=lift)
    u_lifted = pan.u
    pan.set_static(120.0)
    u0 = pan.u
    np.testing.assert_allclose(u_lifted - u0, lift, rtol=1e-12)
    # the same through the dynamics: a smooth 20 s ramp, then 20 s at the new height
    ramp = 20.0

    def roof(t):
        s = min(t / ramp, 1.0)
        z = lift * (1 - np.cos(np.pi * s)) / 2
        return z, lift * np.pi / (2 * ramp) * np.sin(np.pi * s) * (t < ramp)

    simulate(pan, round(2 * ramp / pan.dt), lambda t: 120.0, roof)
    np.testing.assert_allclose(pan.u - u0, lift, rtol=1e-3)
    np.testing.assert_allclose(pan.v, 0.0, atol=1e-6)


@pytest.mark.parametrize("name", PARAMS)
@pytest.mark.parametrize("mass", [0, -1])
def test_an_applied_force_settles_as_the_static_solution(name, mass):
    """A constant extra force F on one mass (``apply_force``, an actuator's): the damped chain
    settles where K u = f + F e_mass (solved by hand here), and removing it returns it to the
    equilibrium without it."""
    p = PARAMS[name]
    pan = Pantograph(p, dt=1e-3, speed_kmh=300.0)
    pan.set_static(100.0)
    m = mass % len(p.masses)
    pan.apply_force(25.0, m)
    simulate(pan, 40000, lambda t: 100.0)
    f = load_vector(p, 300.0, 100.0)
    f[m] += 25.0
    np.testing.assert_allclose(pan.u, np.linalg.solve(pan.K, f), rtol=1e-6, atol=1e-9)
    pan.apply_force(0.0, m)
    simulate(pan, 40000, lambda t: 100.0)
    np.testing.assert_allclose(pan.u, np.linalg.solve(pan.K, load_vector(p, 300.0, 100.0)),
                               rtol=1e-6, atol=1e-9)


def test_an_applied_force_enters_the_step_like_the_uplift():
    """Steps under an applied force F on the lowest mass equal steps with the static uplift
    (which acts there) raised by F, from the same state."""
    a = Pantograph(EN50318, 1e-3, 0.0)
    b = Pantograph(dataclasses.replace(EN50318, static_uplift=150.0), 1e-3, 0.0)
    a.set_static(100.0)
    b.restore(a.checkpoint())
    a.apply_force(30.0, 1)
    for k in range(1, 50):
        za, ca = a.trial(k * 1e-3, 100.0)
        zb, cb = b.trial(k * 1e-3, 100.0)
        assert za == pytest.approx(zb, rel=1e-12, abs=1e-15) and ca == cb
        a.commit()
        b.commit()
    np.testing.assert_allclose(a.u, b.u, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="mass: must be 0 to 1"):
        a.apply_force(1.0, 2)
