"""The compiled sub-steps of the vehicle on the track (kernels.py) against a second path.

The reference here is Zhai's method written anew from the module docstrings on the assembled
equation of motion: the dense M, C, K of ``Vehicle`` and ``Track.matrices`` (which the compiled
code never reads), the wheel-rail forces as generalised forces E f with the rail modes from
``Track.mode_shapes`` (one sine per mode), M^-1 by a dense inverse. It shares no code with the
kernels, so a wrong term, coefficient or index in them shows as a difference far above the
round-off (~1e-13 relative) by which the two paths differ:

- one coupling step (five sub-steps) from a disturbed state with one wheel off the rail and a
  roof force, ballasted and slab: every DOF's displacement, velocity and the two accelerations,
  and the read-outs;
- a run over the seed's dips, the track window moving ~20 times, the roof force changing;
- the window shift against the shift operator T applied with numpy;
- the mode shapes by angle addition against one sine per mode and against extended precision.
"""

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))  # importlib mode: the shared helper's module
from test_vehicle_track import dips  # noqa: E402

from vehicle_track_sim.core import kernels  # noqa: E402
from vehicle_track_sim.core.track import BALLASTLESS_TRACK, SEED_TRACK, Track  # noqa: E402
from vehicle_track_sim.core.vehicle import SEED_VEHICLE, Vehicle  # noqa: E402
from vehicle_track_sim.core.vehicle_track import VehicleTrack  # noqa: E402

DT = 5e-4
V300 = 300 / 3.6
TRACKS = {"ballasted": SEED_TRACK, "slab": BALLASTLESS_TRACK}
DIPS = dips(depth=2e-3, wavelength=5.0, start=9.0)  # deep and short: the wheel loads vary


class Reference:
    """Zhai's method (psi = phi = 1/2) on M X'' + C X' + K X = F(X) with the dense matrices
    (module docstring); follows ``vt``'s window, irregularity and parameters."""

    def __init__(self, vt: VehicleTrack):
        self.vt = vt
        vehicle, self.track = Vehicle(SEED_VEHICLE), Track(vt.track.params)
        Mt, Ct, Kt = self.track.matrices()
        n = 10 + self.track.n_dof
        M, self.C, self.K = np.zeros((3, n, n))
        M[:10, :10], self.C[:10, :10], self.K[:10, :10] = vehicle.M, vehicle.C, vehicle.K
        M[10:, 10:], self.C[10:, 10:], self.K[10:, 10:] = Mt, Ct, Kt
        self.Minv = np.linalg.inv(M)
        self.roof = np.zeros(n)
        self.roof[:10] = Vehicle.roof_vector(vt.pantograph_offset)
        self.P0 = SEED_VEHICLE.static_wheel_load
        self.G = SEED_VEHICLE.hertz_constant
        self.delta0 = self.G * self.P0 ** (2 / 3)
        self.n_sub = math.ceil(vt.dt / vt.substep - 1e-9)
        self.h = vt.dt / self.n_sub

    def forces(self, X, t, window_start):
        """Generalised wheel-rail forces (n,), the wheel forces f (4,), rail deflections (4,)."""
        N = self.track.n_modes
        xw = self.vt.x0 + self.vt.speed * t + SEED_VEHICLE.wheelset_offsets
        S = self.track.mode_shapes(xw - window_start)  # (4, N)
        w = S @ X[10:10 + N]
        delta = self.delta0 + w + self.vt.irregularity.profile(xw) - X[6:10]
        f = np.where(delta > 0, delta, 0.0) ** 1.5 / self.G ** 1.5
        F = np.zeros(X.size)
        F[10:10 + N] = -S.T @ f  # the rail is pushed down
        F[6:10] = 2 * (f - self.P0)  # two wheels a wheelset, gravity balanced at rest
        return F, f, w

    def step(self, state, t_next, roof_force):
        """One coupling step from ``state`` (a checkpoint); a new state with f and w."""
        X, V, A, Ap = (np.array(state[k]) for k in ("X", "V", "A", "Ap"))
        h, start = self.h, self.vt.track.params.sleeper_spacing * state["j0"]
        times = state["t"] + h * np.arange(1, self.n_sub + 1)
        times[-1] = t_next
        psi = phi = 0.5
        for t in times:
            X = X + h * V + (0.5 + psi) * h * h * A - psi * h * h * Ap
            V = V + (1 + phi) * h * A - phi * h * Ap
            F, f, w = self.forces(X, t, start)
            A, Ap = self.Minv @ (F + self.roof * roof_force - self.C @ V - self.K @ X), A
        return dict(state, t=t_next, X=X, V=V, A=A, Ap=Ap, f=f, w=w)


def assert_close(actual, expected, rtol=1e-10, what=""):
    """Equal to rtol of the largest |expected| (round-off of two paths: ~1e-13)."""
    expected = np.asarray(expected)
    scale = np.abs(expected).max()
    err = np.abs(np.asarray(actual) - expected).max()
    assert err <= rtol * scale, f"{what}: differs by {err:.3e}, {err / scale:.2e} of {scale:.3e}"


def disturbed(vt: VehicleTrack, rng) -> dict:
    """The committed state, every DOF disturbed, wheelset 3 lifted off the rail and rising."""
    s = vt.checkpoint()
    for key, scale in (("X", 3e-6), ("V", 2e-3), ("A", 0.5), ("Ap", 0.5)):
        s[key] = s[key] * (1 + 0.02 * rng.standard_normal(s[key].size)) \
            + scale * rng.standard_normal(s[key].size)
    s["X"][8] += 3e-4  # the Hertz compression is ~0.1 mm: off the rail by ~0.2 mm
    s["V"][8] = 0.1
    return s


@pytest.mark.parametrize("support", TRACKS)
def test_one_coupling_step_matches_the_assembled_equations(support):
    rng = np.random.default_rng(3)
    vt = VehicleTrack(SEED_VEHICLE, TRACKS[support], DIPS, V300, DT, 7.75, 6.0)
    for _ in range(30):
        vt.trial(vt.t + DT, 100.0)
        vt.commit()
    state = disturbed(vt, rng)
    vt.restore(state)
    roof_z, roof_v = vt.trial(vt.t + DT, 800.0)
    ref = Reference(vt).step(state, state["t"] + DT, 800.0)
    assert ref["f"][2] == 0.0 and vt.wheel_rail_forces[2] == 0.0  # contact lost
    assert np.all(ref["f"][[0, 1, 3]] > 0.2 * vt.P0)  # the others on it
    assert_close(vt.wheel_rail_forces, ref["f"], what="wheel-rail forces")
    assert_close(vt.rail_z_under_wheels, ref["w"], what="rail under the wheels")
    assert_close(vt.wheel_z, ref["X"][6:10], what="wheelsets")
    assert roof_z == pytest.approx(ref["X"][0] + 6.0 * ref["X"][1], rel=1e-12)
    assert roof_v == pytest.approx(ref["V"][0] + 6.0 * ref["V"][1], rel=1e-12)
    start = vt.window_start
    vt.commit()
    assert vt.window_start == start  # the state below is in the same window
    after = vt.checkpoint()
    n = 10 + vt.track.n_modes
    for key in ("X", "V", "A", "Ap"):
        assert_close(after[key][:10], ref[key][:10], what=f"{key}, vehicle")
        assert_close(after[key][10:n], ref[key][10:n], what=f"{key}, rail modes")
        if support == "ballasted":
            assert_close(after[key][n:], ref[key][n:], what=f"{key}, sleepers and ballast")


def test_a_run_matches_the_assembled_equations():
    """300 coupling steps (25 m) over 2 mm dips with a changing roof force; the window moves
    every ~14 steps (both sides move by Track.shifted, checked below)."""
    vt = VehicleTrack(SEED_VEHICLE, SEED_TRACK, DIPS, V300, DT, 7.75, 6.0)
    reference = Reference(vt)
    state = vt.checkpoint()
    moves, F, Fref = 0, [], []
    for k in range(300):
        roof_force = 500.0 * math.sin(0.05 * k)
        vt.trial(vt.t + DT, roof_force)
        state = reference.step(state, vt.time, roof_force)
        F.append(vt.wheel_rail_forces)
        Fref.append(state["f"])
        j0 = vt.checkpoint()["j0"]
        vt.commit()
        if vt.checkpoint()["j0"] != j0:
            moves += 1
            for key in ("X", "V", "A", "Ap"):
                state[key] = np.concatenate((state[key][:10],
                                             reference.track.shifted(state[key][10:])))
            state["j0"] = vt.checkpoint()["j0"]
    assert moves >= 20
    F, Fref = np.array(F), np.array(Fref)
    assert F.max() - F.min() > 0.1 * vt.P0  # the dips load the wheels
    assert_close(F, Fref, what="wheel-rail forces")
    after = vt.checkpoint()
    for key in ("X", "V", "A"):
        assert_close(after[key][:10], state[key][:10], what=f"{key}, vehicle")
        assert_close(after[key][10:], state[key][10:], what=f"{key}, track")


@pytest.mark.parametrize("support", TRACKS)
@pytest.mark.parametrize("m", [1, 3])
def test_window_shift_is_the_shift_operator(support, m):
    track = Track(dataclasses.replace(TRACKS[support], recentre_bays=m))
    u = np.random.default_rng(5).standard_normal(track.n_dof)
    N, n = track.n_modes, track.n_sleepers
    moved = track.shifted(u)
    assert_close(moved[:N], track._shift_operator(m) @ u[:N], rtol=1e-13, what="rail modes")
    for layer in (slice(N, N + n), slice(N + n, None)) if support == "ballasted" else ():
        np.testing.assert_array_equal(moved[layer][:n - m], u[layer][m:])
        np.testing.assert_array_equal(moved[layer][n - m:], 0.0)


def test_mode_shapes_by_angle_addition():
    """As accurate as one sine per mode: both within ~5e-14 of sin in extended precision."""
    track = Track(SEED_TRACK)
    N, L, norm = track.n_modes, track.length, track.mode_norm
    rng = np.random.default_rng(11)
    xs = np.vstack([[0.0, L / 2, L, 1e-3], rng.uniform(0.0, L, (300, 4))])
    S = np.empty((4, N))
    extended = np.finfo(np.longdouble).eps < 1e-18
    k = np.arange(1, N + 1, dtype=np.longdouble)
    pi = np.longdouble("3.14159265358979323846264338327950288")
    worst_kernel = worst_direct = 0.0
    for x in xs:
        kernels.mode_shapes(x, track.wavenumbers[0], norm, S)
        direct = track.mode_shapes(x)
        assert np.abs(S - direct).max() < 2e-13 * norm
        if extended:
            exact = norm * np.sin(np.multiply.outer(x.astype(np.longdouble), k * pi / L))
            worst_kernel = max(worst_kernel, float(np.abs(S - exact).max()))
            worst_direct = max(worst_direct, float(np.abs(direct - exact).max()))
    if extended:
        print(f"\n  largest error / norm: angle addition {worst_kernel / norm:.2e}, "
              f"one sine per mode {worst_direct / norm:.2e}")
        assert worst_kernel < 2 * worst_direct + 1e-15 * norm
