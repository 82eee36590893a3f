"""Vehicle on track: Hertz wheel-rail contact, Zhai's explicit integrator, stepping contract.

Couples ``vehicle.Vehicle`` (10 DOFs, seed Eq. 8-9) with ``track.Track`` (the rail window and
its supports, Eq. 10-17) through the wheel-rail forces (Eq. 19). x [m] along the line, z UP,
SI units; the sign conventions of the two parts are in their module docstrings.

Wheel-rail contact (seed Eq. 19, z up)
--------------------------------------
Wheel j at x_wj = x_car + s_j (s_j the wheelset offsets) has the Hertz compression

    delta_j = delta0 + w(x_wj) + r(x_wj) - Zw_j,    delta0 = G P0^(2/3),
    f_wj = (delta_j / G)^1.5 for delta_j >= 0, 0 otherwise (contact loss),

w the rail deflection, r = irregularity.profile(x) the height added to the rail top (+ up,
a dip is negative), Zw_j the wheelset displacement from its static position on a rigid
smooth track, G = 4.57 R^-0.149 1e-8 m/N^(2/3). At rest on a smooth rigid rail delta = delta0
and f = P0 = (Mc/8 + Mt/4 + Mw/2) g. The rail receives f_wj (down) and the wheelset 2 (f_wj -
P0) (two wheels; the static part cancels gravity).

Zhai's explicit two-step method (Zhai, IJNME 39, 1996), psi = phi = 1/2
-----------------------------------------------------------------------
For the whole state X = (vehicle (10), track (n_dof)) with sub-step h:

    X_{n+1} = X_n + h V_n + (1/2 + psi) h^2 A_n - psi h^2 A_{n-1}
    V_{n+1} = V_n + (1 + phi) h A_n - phi h A_{n-1}
    A_{n+1} = M^-1 (F(X_{n+1}, V_{n+1}, t_{n+1}) - C V_{n+1} - K X_{n+1})

(psi = phi = 0 on the first step: here A_{-1} = A_0 = 0 from static equilibrium). Explicit, so
the Hertz law and contact loss need no iteration. One coupling step dt holds
n_sub = ceil(dt / substep) sub-steps of h = dt / n_sub. They run in one compiled call
(``kernels.substeps``, which spells out the equations as computed); ``trial`` evaluates the
irregularity at the wheel positions of all of them beforehand. It does so for ``LOOKAHEAD``
coupling steps at once, in one call of ``profile``, when the steps' times are k dt (as the
coupler's are): the positions of a later step are those its own trial would compute, float for
float (the same operations on the same numbers), so the look-ahead changes no result; a trial
at other times computes its own. ``profile`` and the array set-up around it cost about as much
as the sub-steps themselves when done for every step.

Stability: for one mode x'' + 2 xi omega x' + omega^2 x = 0 the method is stable while
omega h <= Omega_c(xi), with Omega_c(0) = 2 (1.64 at xi = 0.1, 0.83 at 0.5: the velocity is
explicit, so damping narrows the range). The modal estimate is the minimum over the modes of
the coupled system linearised at the static state (Hertz stiffness 1.5 P0 / delta0 at each
wheel) of Omega_c(xi_i) / omega_i, xi_i = phi_i^T C phi_i / (2 omega_i) the modal damping of
the undamped modes phi_i; for it the vehicle rows are halved (M/2, C/2, K/2: half a vehicle
per rail), which makes the linearised system symmetric. The highest retained frequency (the
highest rail mode, damped by the pads) sets it. ``stable_substep`` = 0.85 x the estimate: the
pads' damping is not proportional, which lowers the exact limit of the full amplification
matrix by up to 6 % (tests/unit/test_vehicle_track.py), and the contact stiffness varies with
the wheels' position over a bay and with the load (~ P^(1/3)), by up to ~7 % more. Seed track
at the defaults: ~1.2e-4 s (1.5 kHz); slab: ~1.6e-4 s. A substep above it is refused.

Pantograph coupling: the roof at x_p (offset from the car centre, + forward) moves by
roof_z = Zc + x_p bc; the pantograph's force Fr [N, + up, deviation from its static value]
acts there, held constant over the coupling step. A coupler may pass the force of the last
committed pantograph state (a lag of one coupling step, harmless since the car body is ~3000
times heavier than the pantograph) or iterate with ``trial``.
"""

import math
import numbers

import numpy as np
from scipy.linalg import eigh

from .kernels import PHI, PSI, substeps
from .track import Track, TrackParams
from .vehicle import N_DOF as NV, Vehicle, VehicleParams

STABILITY_SAFETY = 0.85  # stable_substep / modal estimate (module docstring)
LOOKAHEAD = 256  # coupling steps whose wheel positions and rail heights are computed at once
_WHEELSETS = slice(6, 10)


def zhai_spectral_radius(Omega, xi) -> np.ndarray:
    """Spectral radius of one step of Zhai's method (psi = phi = 1/2) for x'' + 2 xi omega x' +
    omega^2 x = 0 at Omega = omega h, state (x_n, h v_n, h^2 a_{n-1}); broadcasts."""
    Omega, xi = np.broadcast_arrays(np.asarray(Omega, dtype=float), np.asarray(xi, dtype=float))
    a = np.stack([-Omega**2, -2.0 * xi * Omega, np.zeros_like(Omega)], axis=-1)  # h^2 a_n
    T = np.empty(Omega.shape + (3, 3))
    T[..., 0, :] = np.array([1.0, 1.0, -PSI]) + (0.5 + PSI) * a
    T[..., 1, :] = np.array([0.0, 1.0, -PHI]) + (1.0 + PHI) * a
    T[..., 2, :] = a
    return np.abs(np.linalg.eigvals(T)).max(axis=-1)


def zhai_stable_step(omega: np.ndarray, xi: np.ndarray, rtol: float = 1e-6) -> float:
    """Largest h [s] for which every mode (omega [rad/s], xi) is stable (bisection)."""
    def stable(h):
        return bool(np.all(zhai_spectral_radius(omega * h, xi) <= 1.0 + 1e-9))
    lo, hi = 0.0, 2.0 / float(np.max(omega))  # undamped limit omega h = 2
    if stable(hi):
        return hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def _number(name: str, value, low: float | None = None, inclusive: bool = True) -> float:
    # a finite float (numpy's included) passes without the slower check against numbers.Real
    if not (isinstance(value, float) and math.isfinite(value)) and (
            isinstance(value, bool) or not isinstance(value, numbers.Real)
            or not math.isfinite(value)):
        raise ValueError(f"{name}: must be a finite number, got {value!r}")
    if low is not None and (value < low or (value == low and not inclusive)):
        raise ValueError(f"{name}: must be {'>=' if inclusive else '>'} {low:g}, got {value!r}")
    return float(value)


class VehicleTrack:
    """The vehicle on the moving track window (module docstring).

    Stepping contract: ``trial(t_next, roof_force)`` advances one coupling step ``dt`` from the
    committed state without committing (repeatable), ``commit`` accepts the last trial,
    ``checkpoint``/``restore`` copy the full state. The read-outs (``car_body_z``, ``roof_z``,
    ``wheel_rail_forces``, ...) show the last trial, or the committed state after ``commit`` /
    ``restore``. Time starts at t = 0 with the car centre at ``x0`` in static equilibrium;
    ``t`` is the committed time, ``time`` the time of the state the read-outs show.
    """

    def __init__(self, vehicle: VehicleParams, track: TrackParams, irregularity, speed: float,
                 dt: float, x0: float, pantograph_offset: float, substep: float = 1e-4):
        self.speed = _number("speed", speed, 0.0)
        self.dt = _number("dt", dt, 0.0, inclusive=False)
        self.x0 = _number("x0", x0)
        self.pantograph_offset = _number("pantograph_offset", pantograph_offset)
        self.substep = _number("substep", substep, 0.0, inclusive=False)
        if not callable(getattr(irregularity, "profile", None)):
            raise ValueError(f"irregularity: must have a method profile(x) -> rail-top height "
                             f"[m] for arrays of x, got {irregularity!r}")
        self.irregularity = irregularity
        self.vehicle, self.track = Vehicle(vehicle), Track(track)
        self._n_sub = max(1, math.ceil(self.dt / self.substep * (1.0 - 1e-9)))
        self._h = self.dt / self._n_sub
        self._sub_t = self._h * np.arange(1, self._n_sub + 1)  # sub-step ends from t

        p = vehicle
        self.P0, self.G = p.static_wheel_load, p.hertz_constant
        self.delta0 = self.G * self.P0 ** (2.0 / 3.0)
        self._offsets = p.wheelset_offsets
        minv = 1.0 / np.diag(self.vehicle.M)
        self._Dk = -minv[:, None] * self.vehicle.K
        self._Dc = -minv[:, None] * self.vehicle.C
        self._roof = Vehicle.roof_vector(self.pantograph_offset)
        self._roof_acc = minv * self._roof
        self._wheel_acc = 2.0 * minv[_WHEELSETS]
        self._q = slice(NV, NV + self.track.n_modes)
        self.n_dof = NV + self.track.n_dof
        # what the compiled sub-steps read (kernels.substeps), prepared once
        tr = self.track
        self._kernel = ((self._Dk, self._Dc, self._roof_acc, self._wheel_acc),
                        tr.kernel_tables, (self.delta0, self.G, self.P0),
                        (tr.wavenumbers[0], tr.mode_norm, np.empty((4, tr.n_modes))),
                        (np.empty(tr.n_modes), *np.empty((3, tr.n_sleepers))))

        # Window start j0 a: the car centre within half a bay of the window centre.
        self._j0 = round((self.x0 - 0.5 * self.track.length) / track.sleeper_spacing)
        X = self._static_state()
        zero = np.zeros(self.n_dof)
        self._state = dict(t=0.0, j0=self._j0, X=X, V=zero, A=zero.copy(), Ap=zero.copy())
        self._state.update(self._contact(self._state))
        self._view, self._pending = self._state, None
        self._ahead = None  # wheel positions and rail heights of the steps ahead (_wheels)

        omega, xi = self._linearised_modes()
        self.highest_frequency = float(omega.max() / (2.0 * np.pi))  # Hz
        self.stable_substep = STABILITY_SAFETY * zhai_stable_step(omega, xi)
        if self.substep > self.stable_substep:
            raise ValueError(
                f"substep: {self.substep:g} s is above the stability limit "
                f"{self.stable_substep:.3g} s of Zhai's explicit method for these parameters "
                f"(highest retained frequency {self.highest_frequency:.0f} Hz); use substep <= "
                f"{self.stable_substep:.3g} s or fewer rail modes (track modes_per_sleeper)")

    # -- set-up ----------------------------------------------------------------------------

    def _window_start(self, j0: int) -> float:
        return j0 * self.track.params.sleeper_spacing

    def _wheel_x(self, t) -> np.ndarray:
        """(..., 4) wheel positions [m] at times t."""
        return self.x0 + self.speed * np.asarray(t, dtype=float)[..., None] + self._offsets

    def _coupling(self, xw_local) -> tuple[np.ndarray, np.ndarray]:
        """E: (n_dof, 4) generalised force per unit wheel load; c: (4, n_dof) gradient of the
        Hertz compressions."""
        S = self.track.mode_shapes(xw_local)
        E, c = np.zeros((self.n_dof, 4)), np.zeros((4, self.n_dof))
        E[self._q], c[:, self._q] = -S.T, S
        E[_WHEELSETS], c[:, _WHEELSETS] = 2.0 * np.eye(4), -np.eye(4)
        return E, c

    def _static_state(self) -> np.ndarray:
        """Newton's method on K X = F(X) (Hertz contact, irregularity at x0)."""
        xw = self._wheel_x(0.0)
        E, c = self._coupling(xw - self._window_start(self._j0))
        r = np.asarray(self.irregularity.profile(xw), dtype=float)
        K = self._matrices()[2]
        X = np.zeros(self.n_dof)
        X[_WHEELSETS] = r  # the wheels on the rail profile: delta = delta0 to start with
        for _ in range(50):
            delta = self.delta0 + r + c @ X
            if np.any(delta <= 0.0):
                raise RuntimeError("static equilibrium: a Newton iterate lost wheel-rail "
                                   f"contact (compressions {delta} m)")
            f = (delta / self.G) ** 1.5
            F = E @ f
            F[_WHEELSETS] -= 2.0 * self.P0
            R = K @ X - F
            J = K - E @ ((1.5 * f / delta)[:, None] * c)
            dX = np.linalg.solve(J, R)
            X -= dX
            if np.max(np.abs(dX)) < 1e-15 + 1e-12 * np.max(np.abs(X)):
                return X
        raise RuntimeError("static equilibrium: Newton's method did not converge in 50 "
                           "iterations")

    def _matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dense M, C, K of vehicle and track (block diagonal, no contact)."""
        Mt, Ct, Kt = self.track.matrices()
        out = []
        for Av, At in ((self.vehicle.M, Mt), (self.vehicle.C, Ct), (self.vehicle.K, Kt)):
            A = np.zeros((self.n_dof, self.n_dof))
            A[:NV, :NV], A[NV:, NV:] = Av, At
            out.append(A)
        return tuple(out)

    def _linearised_modes(self) -> tuple[np.ndarray, np.ndarray]:
        """omega [rad/s], xi of the coupled system linearised at the static state, vehicle
        rows halved (module docstring)."""
        M, C, K = self._matrices()
        for A in (M, C, K):
            A[:NV, :NV] *= 0.5
        _, c = self._coupling(self._wheel_x(0.0) - self._window_start(self._j0))
        K += c.T @ (1.5 * self.P0 / self.delta0 * c)
        w2, modes = eigh(K, M)
        omega = np.sqrt(w2)
        xi = np.einsum("ij,ik,kj->j", modes, C, modes) / (2.0 * omega)
        return omega, xi

    # -- dynamics --------------------------------------------------------------------------

    def _contact(self, s: dict) -> dict:
        """Wheel-rail forces f, rail deflections w and wheel positions xw of state s."""
        xw = self._wheel_x(s["t"])
        S = self.track.mode_shapes(xw - self._window_start(s["j0"]))
        r = np.asarray(self.irregularity.profile(xw), dtype=float)
        w = S @ s["X"][self._q]
        delta = self.delta0 + w + r - s["X"][_WHEELSETS]
        return dict(f=(np.maximum(delta, 0.0) / self.G) ** 1.5, w=w, xw=xw)

    def trial(self, t_next: float, roof_force: float = 0.0) -> tuple[float, float]:
        """Advance to ``t_next`` = t + dt under the pantograph's roof force ``roof_force``
        [N, + up, dynamic part] without committing. Returns (roof_z [m], roof_v [m/s])."""
        s0 = self._state
        if abs(t_next - s0["t"] - self.dt) > 1e-6 * self.dt:
            raise ValueError(f"t_next: must be t + dt = {s0['t'] + self.dt!r} s, "
                             f"got {t_next!r}")
        roof_force = _number("roof_force", roof_force)
        xw, r = self._wheels(s0["t"], t_next)
        X, V, A, Ap = s0["X"].copy(), s0["V"].copy(), s0["A"].copy(), s0["Ap"].copy()
        f, w = np.empty(4), np.empty(4)
        vehicle, track, contact, modes, work = self._kernel
        substeps(X, V, A, Ap, xw - self._window_start(s0["j0"]), r, roof_force, self._h,
                 vehicle, track, contact, modes, f, w, work)
        self._pending = dict(t=float(t_next), j0=s0["j0"], X=X, V=V, A=A, Ap=Ap, f=f, w=w,
                             xw=xw[-1])
        self._view = self._pending
        return self.roof_z, self.roof_v

    def _wheels(self, t0: float, t_next: float) -> tuple[np.ndarray, np.ndarray]:
        """(n_sub, 4) wheel positions [m] and irregularity heights [m] at the ends of the
        sub-steps of the step t0 -> t_next: from the look-ahead if it holds this step (a
        repeated trial included), else computed, with the next ``LOOKAHEAD`` steps if t_next
        is k dt (module docstring): fewer if the profile refuses positions that far."""
        ahead = self._ahead
        if ahead is not None:
            j = ahead["next"]
            for i in (j, j - 1):
                if 0 <= i < ahead["t1"].size and ahead["t0"][i] == t0 \
                        and ahead["t1"][i] == t_next:
                    ahead["next"] = i + 1
                    return ahead["xw"][i], ahead["r"][i]
        k = round(t_next / self.dt)
        n = LOOKAHEAD if k * self.dt == t_next else 1
        while n > 1:
            try:
                return self._look_ahead(t0, (k + np.arange(n)) * self.dt)
            except ValueError:  # e.g. a random profile ends before the steps ahead: fewer
                n //= 2
        return self._look_ahead(t0, np.array([t_next]))

    def _look_ahead(self, t0: float, t1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``_wheels`` of the steps from t0 to t1[0], t1[0] to t1[1], ..., kept for the
        next trials; returns the first's."""
        t0s = np.concatenate(([t0], t1[:-1]))
        t = t0s[:, None] + self._sub_t
        t[:, -1] = t1
        xw = self._wheel_x(t)
        r = np.ascontiguousarray(self.irregularity.profile(xw), dtype=float)
        if r.shape != xw.shape:
            raise ValueError(f"irregularity: profile(x) returned shape {r.shape} for x of "
                             f"shape {xw.shape}; it must return one height per position")
        self._ahead = dict(t0=t0s, t1=t1, xw=xw, r=r, next=1)
        return xw[0], r[0]

    def commit(self) -> None:
        """Accept the last trial; move the track window if the car has passed its trigger."""
        if self._pending is None:
            raise RuntimeError("commit: no trial since the last commit or restore")
        s, self._pending = self._pending, None
        a, m = self.track.params.sleeper_spacing, self.track.params.recentre_bays
        while (self.x0 + self.speed * s["t"]
               - self._window_start(s["j0"]) - 0.5 * self.track.length) >= 0.5 * m * a:
            for key in ("X", "V", "A", "Ap"):
                moved = s[key].copy()
                self.track.shifted(s[key][NV:], out=moved[NV:])
                s[key] = moved
            s["j0"] += m
        self._state = self._view = s

    def checkpoint(self) -> dict:
        """Copy of the committed state."""
        return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in self._state.items()}

    def restore(self, state: dict) -> None:
        """Return to a state from ``checkpoint``; a pending trial is discarded."""
        s = {k: (np.array(v, dtype=float) if isinstance(v, np.ndarray) else v)
             for k, v in state.items()}
        for key in ("X", "V", "A", "Ap"):
            if s[key].shape != (self.n_dof,):
                raise ValueError(f"state: {key} must have shape ({self.n_dof},), "
                                 f"got {s[key].shape}")
        self._state = self._view = s
        self._pending = None

    # -- read-outs (last trial, or the committed state after commit/restore) ---------------

    @property
    def t(self) -> float:
        """Time [s] of the committed state (the next trial goes to t + dt)."""
        return self._state["t"]

    @property
    def time(self) -> float:
        """Time [s] of the state shown by the read-outs (last trial, or committed)."""
        return self._view["t"]

    @property
    def window_start(self) -> float:
        """Position [m] along the line of the track window's start (its x = 0)."""
        return self._window_start(self._view["j0"])

    @property
    def x_car(self) -> float:
        """Car-centre position [m] along the line."""
        return self.x0 + self.speed * self._view["t"]

    @property
    def car_body_z(self) -> float:
        return float(self._view["X"][0])

    @property
    def car_body_pitch(self) -> float:
        """[rad], + nose up."""
        return float(self._view["X"][1])

    @property
    def roof_z(self) -> float:
        """[m] Zc + x_p bc."""
        X = self._view["X"]
        return float(X[0] + self.pantograph_offset * X[1])

    @property
    def roof_v(self) -> float:
        """[m/s] Zc' + x_p bc'."""
        V = self._view["V"]
        return float(V[0] + self.pantograph_offset * V[1])

    @property
    def wheel_rail_forces(self) -> np.ndarray:
        """(4,) [N] per wheel, static part included, front wheelset first."""
        return self._view["f"].copy()

    @property
    def wheel_z(self) -> np.ndarray:
        """(4,) [m] wheelset displacements from the static position on a rigid smooth rail."""
        return self._view["X"][_WHEELSETS].copy()

    @property
    def rail_z_under_wheels(self) -> np.ndarray:
        """(4,) [m] rail deflection w(x_w) under the wheels (without the irregularity)."""
        return self._view["w"].copy()

    @property
    def wheel_x(self) -> np.ndarray:
        """(4,) [m] wheel positions along the line."""
        return self._view["xw"].copy()
