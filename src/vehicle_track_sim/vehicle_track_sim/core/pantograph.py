"""Lumped-mass pantograph (seed Fig. 4B; the pantograph rows of seed Eq. 8-9).

A chain of n = 2 (EN 50318:2002 reference pantograph) or n = 3 (DSA380) masses, head first:

    head m0 --k0,c0-- m1 [--k1,c1-- m2] --k_{n-1},c_{n-1}-- roof (z_r, dz_r/dt prescribed)

u, v, a: (n,) vertical displacements [m], velocities [m/s], accelerations [m/s^2], up
positive, head first; u is measured from the position in which every spring has its design
(force-free) length and the roof is at z_r = 0. Equation of motion (seed Eq. 8)

    M a + C v + K u = f,
    f = F0 e_{n-1} + F_aero(V) e_j - fc e_0 + (k_{n-1} z_r + c_{n-1} dz_r/dt) e_{n-1}  (seed Eq. 9)

with M = diag(m), K and C the chain matrices, F0 the static uplift on the lowest mass,
F_aero(V) = a V^2 + b V + c (V in km/h) on mass j = aero_mass_index, and fc >= 0 the contact
force, pushing the head DOWN. Gravity is not modelled separately: F0 is the net upward force
of the uplift device at the working height (it already balances the frames' weight there), as
in seed Eq. 9 where f0 stands alone in the pantograph rows. The lowest spring has its design
length in static equilibrium when fc = F0 + F_aero (``static_contact_force``).

Time integration: Newmark average acceleration (beta = 1/4, gamma = 1/2), unconditionally
stable, second order, energy-conserving for C = 0:

    K_eff u1 = f1 + M (4/dt^2 u + 4/dt v + a) + C (2/dt u + v),    K_eff = K + 2/dt C + 4/dt^2 M,
    a1 = 4/dt^2 (u1 - u) - 4/dt v - a,    v1 = v + dt/2 (a + a1).

The system is linear, so u1 = h - fc g_c + (k_{n-1} z_r + c_{n-1} dz_r/dt) g_r with the
constant g_c = K_eff^-1 e_0, g_r = K_eff^-1 e_{n-1} and h = K_eff^-1 (F0, F_aero terms +
history of u, v, a), refreshed at each commit by one (n, 3n) matrix product. A trial is
therefore three float operations, and the interface compliance d u0 / d fc = -(g_c)_0 < 0
is exact.
"""

import numpy as np

from .params import PantographParams


def _chain_matrix(k: np.ndarray) -> np.ndarray:
    """Stiffness (or damping) matrix of the chain; k[i] joins i to i+1, the last joins the roof."""
    n = len(k)
    A = np.diag(k)
    A[1:, 1:] += np.diag(k[:-1])
    i = np.arange(n - 1)
    A[i, i + 1] = A[i + 1, i] = -k[:-1]
    return A


class Pantograph:
    """Lumped pantograph stepped by Newmark average acceleration (see the module docstring).

    Stepping contract: ``trial`` advances one step of ``dt`` from the last committed state
    without committing (call it as often as the coupling iteration needs), ``commit`` accepts
    the last trial, ``checkpoint``/``restore`` copy the full state.
    """

    def __init__(self, params: PantographParams, dt: float, speed_kmh: float):
        if not dt > 0.0:
            raise ValueError(f"dt: must be > 0 s, got {dt}")
        self.params, self.dt, self.speed_kmh = params, float(dt), float(speed_kmh)
        m, k, c = (np.array(x) for x in (params.masses, params.stiffnesses, params.dampings))
        n = self.n_dof = len(m)
        self.M, self.K, self.C = np.diag(m), _chain_matrix(k), _chain_matrix(c)
        self._k_roof, self._c_roof = k[-1], c[-1]
        self._f = np.zeros(n)
        self._f[-1] += params.static_uplift
        self._f[params.aero_mass_index] += params.aero_force(self.speed_kmh)

        # n <= 3 and K_eff is constant: the explicit inverse, formed once, is the cheapest
        # factorisation for tens of thousands of solves.
        M, C = self.M, self.C
        Kinv = np.linalg.inv(self.K + 2.0 / dt * C + 4.0 / dt**2 * M)
        self._g_c, self._g_r = Kinv[:, 0].copy(), Kinv[:, -1].copy()
        self._gc0, self._gr0 = float(Kinv[0, 0]), float(Kinv[0, -1])
        self._Kinv = Kinv
        self._h_applied = None  # K_eff^-1 of an applied force (``apply_force``), or None
        self._h_f = Kinv @ self._f
        self._H = Kinv @ np.hstack([4.0 / dt**2 * M + 2.0 / dt * C, 4.0 / dt * M + C, M])

        self.t = 0.0
        self._u, self._v, self._a = np.zeros(n), np.zeros(n), np.zeros(n)
        self._pending = None
        self._refresh()

    def _refresh(self) -> None:
        """Recompute the history part h of the next step from the committed state."""
        self._h = self._h_f + self._H @ np.concatenate((self._u, self._v, self._a))
        if self._h_applied is not None:
            self._h += self._h_applied
        self._h0 = float(self._h[0])

    def apply_force(self, force: float, mass: int) -> None:
        """From the next trial on, an extra force ``force`` [N, up +] on mass ``mass`` (0: the
        head), e.g. an actuator's; it enters f1 of the Newmark step like the uplift. 0 removes
        it. Call between a commit and the next trial."""
        if not 0 <= mass < self.n_dof:
            raise ValueError(f"mass: must be 0 to {self.n_dof - 1}, got {mass!r}")
        self._h_applied = None if force == 0.0 else float(force) * self._Kinv[:, mass]
        self._pending = None
        self._refresh()

    def static_contact_force(self) -> float:
        """Contact force [N] at which the lowest spring has its design length: F0 + F_aero."""
        return self.params.static_uplift + self.params.aero_force(self.speed_kmh)

    def set_static(self, contact_force: float, roof_z: float = 0.0, t: float = 0.0) -> None:
        """Put the pantograph at rest at time ``t`` [s] in static equilibrium, K u = f."""
        if min(self.params.stiffnesses) <= 0.0:
            raise ValueError("stiffnesses: a static equilibrium needs every stiffness > 0 N/m, "
                             f"got {self.params.stiffnesses}")
        f = self._f.copy()
        f[0] -= contact_force
        f[-1] += self._k_roof * roof_z
        self._u = np.linalg.solve(self.K, f)
        self._v, self._a = np.zeros(self.n_dof), np.zeros(self.n_dof)
        self.t, self._pending = float(t), None
        self._refresh()

    def trial(self, t_next: float, contact_force: float, roof_z: float = 0.0,
              roof_v: float = 0.0) -> tuple[float, float]:
        """Advance to ``t_next`` = t + dt under contact force ``contact_force`` [N, >= 0,
        downward on the head] and roof motion (``roof_z`` [m], ``roof_v`` [m/s]) at t_next,
        without committing. Returns (head displacement [m], d head / d contact force [m/N])."""
        if abs(t_next - self.t - self.dt) > 1e-6 * self.dt:
            raise ValueError(f"t_next: must be t + dt = {self.t + self.dt!r} s, got {t_next!r}")
        if contact_force < 0.0:
            raise ValueError(f"contact_force: must be >= 0 N (it pushes the head down), "
                             f"got {contact_force!r}")
        r = self._k_roof * roof_z + self._c_roof * roof_v
        self._pending = (t_next, contact_force, r)
        return self._h0 - contact_force * self._gc0 + r * self._gr0, -self._gc0

    def commit(self) -> None:
        """Accept the last trial as the new committed state."""
        if self._pending is None:
            raise RuntimeError("commit: no trial since the last commit, set_static or restore")
        t, fc, r = self._pending
        dt, u, v, a = self.dt, self._u, self._v, self._a
        u1 = self._h - fc * self._g_c + r * self._g_r
        a1 = 4.0 / dt**2 * (u1 - u) - 4.0 / dt * v - a
        self._v = v + 0.5 * dt * (a + a1)
        self._u, self._a, self.t, self._pending = u1, a1, t, None
        self._refresh()

    def checkpoint(self) -> dict:
        """Copy of the committed state: {"t", "u", "v", "a"}."""
        return {"t": self.t, "u": self._u.copy(), "v": self._v.copy(), "a": self._a.copy()}

    def restore(self, state: dict) -> None:
        """Return to a state from ``checkpoint``; a pending trial is discarded."""
        u, v, a = (np.array(state[key], dtype=float) for key in ("u", "v", "a"))
        if not u.shape == v.shape == a.shape == (self.n_dof,):
            raise ValueError(f"state: u, v, a must have shape ({self.n_dof},), "
                             f"got {u.shape}, {v.shape}, {a.shape}")
        self.t, self._u, self._v, self._a, self._pending = float(state["t"]), u, v, a, None
        self._refresh()

    @property
    def u(self) -> np.ndarray:
        return self._u.copy()

    @property
    def v(self) -> np.ndarray:
        return self._v.copy()

    @property
    def a(self) -> np.ndarray:
        return self._a.copy()

    @property
    def head_z(self) -> float:
        return float(self._u[0])

    @property
    def head_v(self) -> float:
        return float(self._v[0])
