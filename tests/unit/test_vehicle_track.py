"""Vehicle on track: statics, Zhai's stability limit, convergence in window and modes on the
seed's harmonic check case (seed Section 2.5), the roof coupling and the stepping contract."""

import dataclasses
import types

import numpy as np
import pytest

from vehicle_track_sim.core.track import BALLASTLESS_TRACK, SEED_TRACK, Track
from vehicle_track_sim.core.vehicle import SEED_VEHICLE, Vehicle
from vehicle_track_sim.core.vehicle_track import (PHI, PSI, STABILITY_SAFETY, VehicleTrack,
                                                  zhai_spectral_radius)

P0 = SEED_VEHICLE.static_wheel_load
G = SEED_VEHICLE.hertz_constant
DT = 5e-4
V300 = 300 / 3.6
SMOOTH = types.SimpleNamespace(profile=lambda x: np.zeros(np.shape(x)))
TRACKS = {"ballasted": SEED_TRACK, "slab": BALLASTLESS_TRACK}


def dips(depth=0.5e-3, wavelength=10.0, start=20.0):
    """Seed Eq. 20 in space (z up, a dip is negative) from ``start`` on, smooth before."""
    def profile(x):
        s = np.asarray(x, dtype=float) - start
        return np.where(s > 0, -0.5 * depth * (1 - np.cos(2 * np.pi * s / wavelength)), 0.0)
    return types.SimpleNamespace(profile=profile)


def run(vt, n_steps, roof_force=0.0):
    """Commit n_steps coupling steps; returns forces (n, 4), car-body z (n,), wheel z (n, 4)."""
    F, zc, zw = np.empty((n_steps, 4)), np.empty(n_steps), np.empty((n_steps, 4))
    for i in range(n_steps):
        vt.trial(vt.t + vt.dt, roof_force)
        vt.commit()
        F[i], zc[i], zw[i] = vt.wheel_rail_forces, vt.car_body_z, vt.wheel_z
    return F, zc, zw


@pytest.mark.parametrize("support", TRACKS)
def test_at_rest_on_smooth_track(support):
    vt = VehicleTrack(SEED_VEHICLE, TRACKS[support], SMOOTH, 0.0, DT, 100.0, 0.0)
    F, zc, _ = run(vt, 100)
    np.testing.assert_allclose(F, P0, rtol=5e-3)  # acceptance: 0.5 %
    np.testing.assert_allclose(F, P0, rtol=1e-9)  # static equilibrium, to round-off
    compression = vt.delta0 + vt.rail_z_under_wheels - vt.wheel_z
    np.testing.assert_allclose(compression, G * P0 ** (2 / 3), rtol=1e-2)  # acceptance: 1 %
    np.testing.assert_allclose(compression, 9.41e-5, rtol=1e-3)
    # The rail deflection is the track's static solution under the four wheel loads.
    track = Track(TRACKS[support])
    u = track.static_solution(vt.wheel_x - vt.window_start, F[-1])
    np.testing.assert_allclose(vt.rail_z_under_wheels,
                               track.rail_displacement(u, vt.wheel_x - vt.window_start),
                               rtol=1e-9)
    # The statically determinate suspension follows the rail without strain.
    np.testing.assert_allclose(vt.wheel_z, vt.rail_z_under_wheels, rtol=1e-9)
    assert vt.rail_z_under_wheels.mean() == pytest.approx(
        {"ballasted": -0.7257e-3, "slab": -0.8203e-3}[support], rel=1e-3)


@pytest.mark.parametrize("support", TRACKS)
def test_moving_on_smooth_track_keeps_the_static_load(support):
    """At 300 km/h only sleeper passing (139 Hz, or 128 Hz on the slab) modulates the load."""
    vt = VehicleTrack(SEED_VEHICLE, TRACKS[support], SMOOTH, V300, DT, 100.0, 0.0)
    F, _, _ = run(vt, 600)
    np.testing.assert_allclose(F[200:].mean(axis=0), P0, rtol=5e-3)
    assert np.all(np.abs(F[200:] / P0 - 1) < 0.01)
    print(f"\n  {support}: 300 km/h smooth, force / P0 - 1 in "
          f"[{F[200:].min() / P0 - 1:+.2e}, {F[200:].max() / P0 - 1:+.2e}]")


@pytest.mark.parametrize("support", TRACKS)
def test_substep_above_the_stability_limit_raises(support):
    vt = VehicleTrack(SEED_VEHICLE, TRACKS[support], SMOOTH, V300, DT, 0.0, 0.0)
    limit = vt.stable_substep
    assert 1e-4 < limit < 2.5e-4
    assert 1000 < vt.highest_frequency < 2000
    with pytest.raises(ValueError, match=rf"^substep: 0.0003 s is above the stability limit "
                                         rf"{limit:.3g} s"):
        VehicleTrack(SEED_VEHICLE, TRACKS[support], SMOOTH, V300, DT, 0.0, 0.0, substep=3e-4)
    more_modes = dataclasses.replace(TRACKS[support], modes_per_sleeper=2.0)
    with pytest.raises(ValueError, match=r"^substep: 0.0001 s is above the stability limit"):
        VehicleTrack(SEED_VEHICLE, more_modes, SMOOTH, V300, DT, 0.0, 0.0)


def test_scalar_stability_boundary():
    """Undamped, Zhai's psi = phi = 1/2 is neutrally stable up to omega h = 2."""
    assert np.all(np.abs(zhai_spectral_radius(np.linspace(0.01, 1.99, 50), 0.0) - 1) < 1e-9)
    assert zhai_spectral_radius(2.01, 0.0) > 1.1
    assert zhai_spectral_radius(1.9, 0.05) > 1.0 > zhai_spectral_radius(1.7, 0.05)


def amplification_limit(vt: VehicleTrack) -> float:
    """Exact stability limit of the coupled system linearised at the static state: bisection on
    the spectral radius of the full one-step matrix of Zhai's method, built from the public
    matrices (independent of the modal estimate)."""
    vehicle, track = Vehicle(SEED_VEHICLE), Track(vt.track.params)
    Mt, Ct, Kt = track.matrices()
    nv, n = 10, 10 + track.n_dof
    M, C, K = np.zeros((3, n, n))
    M[:nv, :nv], C[:nv, :nv], K[:nv, :nv] = vehicle.M, vehicle.C, vehicle.K
    M[nv:, nv:], C[nv:, nv:], K[nv:, nv:] = Mt, Ct, Kt
    S = track.mode_shapes(vt.wheel_x - vt.window_start)  # (4, N)
    E, c = np.zeros((n, 4)), np.zeros((4, n))
    E[nv:nv + track.n_modes], c[:, nv:nv + track.n_modes] = -S.T, S
    E[6:10], c[:, 6:10] = 2 * np.eye(4), -np.eye(4)
    k_hertz = 1.5 * vt.wheel_rail_forces / vt.delta0
    D = -np.linalg.solve(M, K - E @ (k_hertz[:, None] * c))
    Dc = -np.linalg.solve(M, C)
    eye = np.eye(n)

    def radius(h):
        T = np.block([[eye + (0.5 + PSI) * h * h * D, h * eye + (0.5 + PSI) * h * h * Dc,
                       -PSI * h * h * eye],
                      [(1 + PHI) * h * D, eye + (1 + PHI) * h * Dc, -PHI * h * eye],
                      [D, Dc, 0 * eye]])
        return np.abs(np.linalg.eigvals(T)).max()
    lo, hi = 0.0, 2 * vt.stable_substep / STABILITY_SAFETY
    while hi - lo > 2e-3 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radius(mid) <= 1 + 1e-9 else (lo, mid)
    return lo


@pytest.mark.parametrize("support", TRACKS)
@pytest.mark.parametrize("x0", [0.0, 0.3])
def test_stable_substep_is_below_the_exact_limit(support, x0):
    params = dataclasses.replace(TRACKS[support], window_sleepers=40)
    vt = VehicleTrack(SEED_VEHICLE, params, SMOOTH, V300, DT, x0, 0.0)
    exact = amplification_limit(vt)
    estimate = vt.stable_substep / STABILITY_SAFETY
    print(f"\n  {support} x0={x0}: stable_substep {vt.stable_substep:.4e} s, modal estimate "
          f"{estimate:.4e} s, exact {exact:.4e} s")
    assert vt.stable_substep < exact < 1.1 * estimate


@pytest.mark.parametrize("support", TRACKS)
def test_run_near_the_stability_limit_stays_bounded(support):
    """The seed's check case (0.5 mm, 10 m, 300 km/h) for 1 s at 0.99 of stable_substep."""
    probe = VehicleTrack(SEED_VEHICLE, TRACKS[support], SMOOTH, V300, DT, 7.75, 0.0)
    vt = VehicleTrack(SEED_VEHICLE, TRACKS[support], dips(), V300, DT, 7.75, 0.0,
                      substep=0.99 * probe.stable_substep)
    F, zc, zw = run(vt, 2000)
    assert np.all(np.isfinite(F)) and np.all(np.abs(F / P0 - 1) < 0.1)
    assert np.max(np.abs(zc)) < 2e-3
    # The wheels follow the 0.5 mm dips on top of the static rail deflection.
    depth = zw[400:].max(axis=0) - zw[400:].min(axis=0)
    np.testing.assert_allclose(depth, 0.5e-3, rtol=0.15)
    # The velocity stays small: no growing high-frequency mode.
    assert np.all(np.abs(vt.checkpoint()["V"]) < 1.0)


def peak_force(track, substep=1e-4, distance=60.0):
    vt = VehicleTrack(SEED_VEHICLE, track, dips(), V300, DT, 7.75, 0.0, substep=substep)
    F, _, _ = run(vt, round(distance / (V300 * DT)))
    return F.max(), F.min()


def test_window_and_modes_do_not_change_the_peak_wheel_rail_force():
    """Acceptance: doubling the rail modes or the window length changes the peak wheel-rail
    force of the seed's check case (0.5 mm, 10 m, 300 km/h) by < 1 %; so does moving the
    window 5 bays at a time instead of 1."""
    base = peak_force(SEED_TRACK)
    cases = {"modes x2": peak_force(dataclasses.replace(SEED_TRACK, modes_per_sleeper=2.0),
                                    substep=2.5e-5),
             "window x2": peak_force(dataclasses.replace(SEED_TRACK, window_sleepers=160)),
             "recentre 5 bays": peak_force(dataclasses.replace(SEED_TRACK, recentre_bays=5))}
    print(f"\n  peak / min wheel-rail force, default {base[0]:.1f} / {base[1]:.1f} N")
    for name, (peak, low) in cases.items():
        print(f"  {name}: {peak:.1f} / {low:.1f} N, peak changes by {peak / base[0] - 1:+.3%}")
        assert abs(peak / base[0] - 1) < 0.01
        assert abs(low / base[1] - 1) < 0.01


def test_a_window_too_short_is_seen():
    """The check has teeth: a window 4 m longer than the vehicle fails it."""
    short = peak_force(dataclasses.replace(SEED_TRACK, window_sleepers=40), distance=30.0)
    base = peak_force(SEED_TRACK, distance=30.0)
    assert abs(short[0] / base[0] - 1) > 0.05


def test_roof_force_lifts_and_pitches_the_car_body():
    """A constant roof force Fr (up) at x_p: quasi-static bounce Fr / k_eff and pitch
    Fr x_p / (k_eff lc^2) (k_eff: secondary and primary in series, two bogies; the unloaded
    track adds ~0.6 % of lift), and the wheels unload by Fr / 2 in total (each wheelset carries
    two wheels, one on the modelled rail)."""
    Fr, xp = 10e3, 6.0
    track = dataclasses.replace(SEED_TRACK, window_sleepers=50)
    vt = VehicleTrack(SEED_VEHICLE, track, SMOOTH, 0.0, DT, 50.0, xp)
    z_static, pitch_static = vt.car_body_z, vt.car_body_pitch  # on the deflected track
    F, _, _ = run(vt, 4000, roof_force=Fr)
    ks, kp = SEED_VEHICLE.secondary_stiffness, SEED_VEHICLE.primary_stiffness
    k_eff = 2 * (2 * ks * 4 * kp) / (2 * ks + 4 * kp)
    lc = SEED_VEHICLE.bogie_centre_distance / 2
    assert vt.car_body_z - z_static == pytest.approx(Fr / k_eff, rel=0.02)
    assert vt.car_body_pitch - pitch_static == pytest.approx(Fr * xp / (k_eff * lc**2), rel=0.02)
    assert vt.car_body_pitch > 0  # nose up under an upward force ahead of the centre
    assert vt.roof_z == pytest.approx(vt.car_body_z + xp * vt.car_body_pitch, rel=1e-12)
    assert F[-1].sum() == pytest.approx(4 * P0 - Fr / 2, rel=1e-5)
    assert F[-1, 0] < F[-1, 3]  # the front bogie unloads more


def test_trial_does_not_commit_and_restore_reproduces_trials_exactly():
    vt = VehicleTrack(SEED_VEHICLE, SEED_TRACK, dips(start=15.0), V300, DT, 7.75, 2.0)
    run(vt, 40)
    before = vt.checkpoint()
    t_next = vt.t + vt.dt
    first = vt.trial(t_next, 50.0)
    forces = vt.wheel_rail_forces
    assert vt.time == t_next and vt.t == before["t"]
    assert vt.x_car == pytest.approx(7.75 + V300 * t_next)
    second = vt.trial(t_next, 50.0)
    assert first == second
    np.testing.assert_array_equal(vt.wheel_rail_forces, forces)
    other = vt.trial(t_next, -500.0)
    assert other != first
    after = vt.checkpoint()
    assert after.keys() == before.keys()
    for key in before:
        np.testing.assert_array_equal(after[key], before[key])

    # Record 30 committed steps (the window moves several times), then replay them.
    replay_from = vt.checkpoint()
    record = []
    for i in range(30):
        record.append((vt.trial(vt.t + vt.dt, 10.0 * i), vt.wheel_rail_forces,
                       vt.rail_z_under_wheels, vt.window_start))
        vt.commit()
    assert record[-1][3] > record[0][3]  # the window has moved
    end = vt.checkpoint()
    vt.restore(replay_from)
    assert vt.t == vt.time == replay_from["t"]
    for i, (roof, f, w, start) in enumerate(record):
        assert vt.trial(vt.t + vt.dt, 10.0 * i) == roof
        np.testing.assert_array_equal(vt.wheel_rail_forces, f)
        np.testing.assert_array_equal(vt.rail_z_under_wheels, w)
        assert vt.window_start == start
        vt.commit()
    for key in end:
        np.testing.assert_array_equal(vt.checkpoint()[key], end[key])


class CountingProfile:
    """The dips of ``dips``, counting the calls of ``profile`` and, like a random profile,
    refusing positions beyond ``end``."""

    def __init__(self, end):
        self.base, self.end, self.calls = dips(start=15.0), end, 0

    def profile(self, x):
        self.calls += 1
        if np.max(x) > self.end:
            raise ValueError(f"x: must be <= {self.end} m")
        return self.base.profile(x)


def test_look_ahead_of_the_wheel_positions_changes_nothing(monkeypatch):
    """The rail heights of the steps ahead (``LOOKAHEAD``) give the numbers of a trial that
    computes its own, float for float: with times k dt, repeated trials, a restore to an
    earlier step, and a profile that ends before the look-ahead does (the last steps then
    ask for their own)."""
    from vehicle_track_sim.core import vehicle_track

    def history(lookahead):
        monkeypatch.setattr(vehicle_track, "LOOKAHEAD", lookahead)
        irregularity = CountingProfile(
            end=7.75 + max(SEED_VEHICLE.wheelset_offsets) + V300 * 700 * DT + 1e-9)
        vt = VehicleTrack(SEED_VEHICLE, SEED_TRACK, irregularity, V300, DT, 7.75, 2.0)
        rows, saved = [], None
        k = 1
        while k <= 700:
            vt.trial(k * DT, 5.0 * np.sin(0.05 * k))
            if k % 7 == 0:  # a coupling iteration: the same step again, another force
                vt.trial(k * DT, 5.0 * np.sin(0.05 * k) + 2.0)
            vt.commit()
            rows.append(np.concatenate((vt.wheel_rail_forces, vt.wheel_x,
                                        vt.rail_z_under_wheels, vt.checkpoint()["X"])))
            if k == 300 and saved is None:
                saved = (vt.checkpoint(), len(rows))
            elif k == 420 and saved is not None and len(rows) == 420:
                vt.restore(saved[0])  # back to step 300: the next trials are of steps seen
                k = 300
            k += 1
        return np.array(rows), irregularity.calls

    ahead, calls_ahead = history(vehicle_track.LOOKAHEAD)
    alone, calls_alone = history(1)
    np.testing.assert_array_equal(ahead, alone)
    assert calls_alone > 800  # one call a step (the dips are read at each trial's time)
    assert calls_ahead < calls_alone / 4  # the look-ahead served most steps


def test_readouts_after_restore_show_the_committed_state():
    vt = VehicleTrack(SEED_VEHICLE, SEED_TRACK, dips(start=12.0), V300, DT, 7.75, 0.0)
    run(vt, 10)
    state = vt.checkpoint()
    z = vt.car_body_z
    vt.trial(vt.t + vt.dt)
    assert vt.time == pytest.approx(state["t"] + DT) and vt.car_body_z != z
    vt.restore(state)
    assert vt.time == state["t"] and vt.car_body_z == z
    with pytest.raises(RuntimeError, match="^commit: no trial"):
        vt.commit()


def test_stepping_errors():
    vt = VehicleTrack(SEED_VEHICLE, SEED_TRACK, SMOOTH, V300, DT, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"^t_next: must be t \+ dt"):
        vt.trial(2 * DT)
    with pytest.raises(ValueError, match=r"^roof_force: must be a finite number"):
        vt.trial(DT, float("nan"))
    with pytest.raises(RuntimeError, match="^commit: no trial"):
        vt.commit()
    with pytest.raises(ValueError, match=r"^state: X must have shape"):
        vt.restore({**vt.checkpoint(), "X": np.zeros(3)})


@pytest.mark.parametrize("kwargs, message", [
    (dict(speed=-1.0), r"^speed: must be >= 0"),
    (dict(dt=0.0), r"^dt: must be > 0"),
    (dict(substep=True), r"^substep: must be a finite number"),
    (dict(x0=float("inf")), r"^x0: must be a finite number"),
    (dict(pantograph_offset="front"), r"^pantograph_offset: must be a finite number"),
    (dict(irregularity=lambda x: 0 * x), r"^irregularity: must have a method profile"),
])
def test_constructor_validation(kwargs, message):
    args = dict(vehicle=SEED_VEHICLE, track=SEED_TRACK, irregularity=SMOOTH, speed=V300, dt=DT,
                x0=0.0, pantograph_offset=0.0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        VehicleTrack(**args)
