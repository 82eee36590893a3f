"""Track: a rail on discrete supports (seed Section 2.3, Eq. 10-17) in a window that moves.

Conventions
-----------
x [m] along the line, z UP. One rail is modelled (the vehicle model carries the factor 2 of the
second rail). Sleepers (rail seats) lie on the global grid x = (j + 1/2) a, j integer,
a = ``sleeper_spacing``.

Rail (Eq. 10-12): an Euler-Bernoulli beam EI w'''' + rho w'' = loads on a window of length
L = n a (n = ``window_sleepers``), simply supported at both ends, by modal superposition
w(x, t) = sum_k psi_k(x) q_k(t), k = 1..N, with mass-normalised modes

    psi_k(x) = sqrt(2 / (rho L)) sin(k pi x / L),    omega_k^2 = (EI / rho) (k pi / L)^4,

    q_k'' + omega_k^2 q_k = - sum_i f_ri psi_k(x_i) - sum_j f_wj psi_k(x_wj)     (Eq. 12, z up)

(seed Eq. 12 has + f_w: it counts z down). f_wj >= 0 is the wheel load pushing the rail down.
Phi: (n, N), Phi[i, k] = psi_k(x_i), the modes at the n rail seats x_i = (i + 1/2) a.

Ballasted support (Eq. 13-16), per rail seat i, Zs the half sleeper, Zb the ballast block:

    f_ri = Kp (w_i - Zs_i) + Cp (w_i' - Zs_i'),     w_i = w(x_i)               (Eq. 13)
    Ms Zs_i'' = f_ri - Kb (Zs_i - Zb_i) - Cb (Zs_i' - Zb_i')                    (Eq. 14)
    Mb Zb_i'' = Kb (Zs_i - Zb_i) + Cb (Zs_i' - Zb_i') - Kf Zb_i - Cf Zb_i'
                - Kw (2 Zb_i - Zb_{i-1} - Zb_{i+1}) - Cw (2 Zb_i' - Zb_{i-1}' - Zb_{i+1}')  (Eq. 15)

with Zb_0 = Zb_{n+1} = 0 (Eq. 16). Read with z up, f_ri > 0 is pad TENSION: it pulls the rail
down and the sleeper up (seed Eq. 13-15 count z down, where the same formulas give compression).
Together: M u'' + C u' + K u = F (Eq. 17), state u = (q (N), Zs (n), Zb (n)).

Zhai's pyramid model (Zhai, Wang & Lin, JSV 270, 2004) turns Table 3 into the ballast mass and
the ballast and subgrade stiffness per rail seat: the load spreads from the half-sleeper
contact area le x lb (effective support length x sleeper width) at the stress angle alpha
through the ballast of thickness hb, area A(z) = (le + 2 z t)(lb + 2 z t), t = tan alpha. The
pyramids of neighbouring sleepers meet at depth h0 = (a - lb) / (2 t); below it (the overlap
case, hb > h0) the area is (le + 2 z t) a. Then

    Mb = rho_b integral_0^hb A dz,   1 / Kb = integral_0^hb dz / (E_b A),   Kf = K30 A(hb):

    hb <= h0:  Mb = rho_b [le lb hb + (le + lb) t hb^2 + 4/3 t^2 hb^3],
               Kb = 2 t (le - lb) E_b / ln[le (lb + 2 hb t) / (lb (le + 2 hb t))],
               Kf = K30 (le + 2 hb t)(lb + 2 hb t);
    hb > h0:   Mb = rho_b [le lb h0 + (le + lb) t h0^2 + 4/3 t^2 h0^3
                           + a (le (hb - h0) + t (hb^2 - h0^2))],
               1/Kb = ln[le (lb + 2 h0 t) / (lb (le + 2 h0 t))] / (2 t (le - lb) E_b)
                      + ln[(le + 2 hb t) / (le + 2 h0 t)] / (2 t a E_b),
               Kf = K30 (le + 2 hb t) a.

Seed Table 3 is the overlap case (h0 = 0.231 m < hb = 0.35 m): Mb = 475.8 kg, Kb = 2.192e8 N/m,
Kf = 1.898e8 N/m (shared/reference/seed_case.yaml, derived_check).

Ballastless (slab) support, ``support="slab"``: the pad sits on a rigid slab, f_ri = Kp w_i +
Cp w_i', and u = q. A concrete slab on a CA-mortar layer is one to two orders of magnitude
stiffer per rail seat than a fastening pad (CA mortar E ~ 0.1-0.3 GPa over ~0.7 m^2 per seat and
~30 mm thickness: ~2e9 N/m), so the pad is the track's elasticity (seed Section 4.3).

Runs of any length: the moving window
-------------------------------------
The window [X_w, X_w + L] (X_w = j0 a) follows the vehicle. When the car centre has moved
``recentre_bays`` = m whole bays past the window centre, the window moves m a forward
(``shifted``): sleeper and ballast states move m places back (rail seats keep their place in
the window, so Phi and all matrices stay constant), the m seats entering at the front start at
rest, and the rail state is projected onto the new modes in the mass-weighted L2 sense,

    q' = T q,    T[j, k] = rho integral over the overlap of psi_j(x - m a) psi_k(x) dx

(Gauss-Legendre, 16 points per bay, exact to round-off for the retained modes), and likewise
the velocities and accelerations. A rail as long as the run would cost O(run length^2) per
step; the window costs O(1) and nothing of substance is lost if the rail is at rest near its
ends. Default n = 80 (48 m at 0.6 m): 13.7 m of rail beyond each end axle of the 20.5 m
wheelbase, 17 decay lengths 1 / beta (0.8 m). On the seed's check case (0.5 mm, 10 m, 300 km/h;
tests/unit/test_vehicle_track.py) doubling the window changes the peak wheel-rail force by
0.06 %, moving 5 bays at a time instead of 1 by 0.005 %, while a 24 m window (40 sleepers) is
16 % off.

Number of modes N = round(``modes_per_sleeper`` n). The default 1 puts the shortest modal half
wavelength at the sleeper spacing: the highest bare-rail mode is (pi / a)^2 sqrt(EI / rho) /
(2 pi) = 1.44 kHz for the seed rail at 0.6 m, above the P2 resonance (~50-100 Hz) and ten
harmonics of sleeper passing at 300 km/h (139 Hz), and it keeps Zhai's method stable at the
default 1e-4 s sub-step (limit 1.2e-4 s; 2 modes per sleeper need <= 4.5e-5 s). Zhai's "half
the sleeper count" (0.5) reaches only 360 Hz and is 8 % too stiff statically. At the default the
static deflection under a wheel is 0.8 % (over a sleeper) to 1.7 % (mid-bay) short of the exact
discrete-support value, converging ~ N^-3 (tests/unit/test_track.py), and doubling the modes
changes the peak force of the check case by 0.3 %. Known limit: the sleeper-passing modulation
of the wheel-rail force (parametric excitation by the support stiffness varying over a bay,
~0.8 % of the static stiffness) needs about 3 modes per sleeper; at the default it is
under-resolved (±0.14 % of P0 at 300 km/h instead of ~±0.6 %). Raise ``modes_per_sleeper`` (and
lower the sub-step) to study it.
"""

from dataclasses import dataclass, fields
import math
import numbers
from typing import NamedTuple

import numpy as np

from .kernels import shift_window, track_accelerations

SUPPORTS = ("ballasted", "slab")
_BALLAST_FIELDS = ("half_sleeper_mass", "half_sleeper_effective_support_length", "sleeper_width",
                   "ballast_density", "ballast_E", "ballast_damping", "ballast_shear_stiffness",
                   "ballast_shear_damping", "ballast_stress_angle_deg", "ballast_thickness",
                   "subgrade_K30", "subgrade_damping")
_GAUSS_POINTS_PER_BAY = 16


class Pyramid(NamedTuple):
    """Zhai's pyramid model, per rail seat."""
    mass: float                # kg, ballast block Mb
    stiffness: float           # N/m, ballast Kb
    subgrade_stiffness: float  # N/m, Kf
    overlap: bool              # the pyramids of neighbouring sleepers overlap (hb > h0)


def pyramid(le: float, lb: float, a: float, hb: float, angle_deg: float, rho: float, E: float,
            K30: float) -> Pyramid:
    """Zhai's pyramid model (module docstring): effective support length ``le`` [m] of the half
    sleeper, sleeper width ``lb`` [m], spacing ``a`` [m], ballast thickness ``hb`` [m], stress
    angle [deg], ballast density [kg/m^3] and modulus [Pa], subgrade K30 [Pa/m]."""
    t = math.tan(math.radians(angle_deg))
    h0 = (a - lb) / (2.0 * t)
    h = min(hb, h0)
    mass = le * lb * h + (le + lb) * t * h**2 + 4.0 / 3.0 * t**2 * h**3
    flex = math.log(le * (lb + 2.0 * h * t) / (lb * (le + 2.0 * h * t))) / (2.0 * t * (le - lb) * E)
    if hb > h0:
        mass += a * (le * (hb - h0) + t * (hb**2 - h0**2))
        flex += math.log((le + 2.0 * hb * t) / (le + 2.0 * h0 * t)) / (2.0 * t * a * E)
        area = (le + 2.0 * hb * t) * a
    else:
        area = (le + 2.0 * hb * t) * (lb + 2.0 * hb * t)
    return Pyramid(rho * mass, 1.0 / flex, K30 * area, hb > h0)


@dataclass(frozen=True)
class TrackParams:
    rail_E: float                  # Pa
    rail_I: float                  # m^4
    rail_mass_per_length: float    # kg/m
    pad_stiffness: float           # N/m per rail seat, Kp
    pad_damping: float             # N s/m per rail seat, Cp
    sleeper_spacing: float         # m, a (fastener spacing on a slab)
    support: str = "ballasted"     # "ballasted" or "slab" (pad on a rigid slab)
    # Ballasted only (must be None for a slab); seed Table 3:
    half_sleeper_mass: float | None = None                      # kg, Ms
    half_sleeper_effective_support_length: float | None = None  # m, le
    sleeper_width: float | None = None                          # m, lb
    ballast_density: float | None = None                        # kg/m^3
    ballast_E: float | None = None                              # Pa
    ballast_damping: float | None = None                        # N s/m, Cb
    ballast_shear_stiffness: float | None = None                # N/m, Kw
    ballast_shear_damping: float | None = None                  # N s/m, Cw
    ballast_stress_angle_deg: float | None = None               # deg, alpha
    ballast_thickness: float | None = None                      # m, hb
    subgrade_K30: float | None = None                           # Pa/m
    subgrade_damping: float | None = None                       # N s/m, Cf
    # Discretisation (module docstring):
    window_sleepers: int = 80       # n, window length L = n a (48 m for the seed track)
    modes_per_sleeper: float = 1.0  # N = round(modes_per_sleeper n)
    recentre_bays: int = 1          # m, bays the window moves at a time

    def __post_init__(self):
        if self.support not in SUPPORTS:
            raise ValueError(f"support: must be one of {SUPPORTS}, got {self.support!r}")
        ints = ("window_sleepers", "recentre_bays")
        for f in fields(self):
            name, value = f.name, getattr(self, f.name)
            if name == "support":
                continue
            if name in _BALLAST_FIELDS and self.support == "slab":
                if value is not None:
                    raise ValueError(f"{name}: must be None for support='slab' (the pad sits on "
                                     f"a rigid slab), got {value!r}")
                continue
            if name in ints:
                if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
                        or value < 1:
                    raise ValueError(f"{name}: must be an integer >= 1, got {value!r}")
                object.__setattr__(self, name, int(value))
                continue
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"{name}: must be a number"
                                 + (" for support='ballasted'" if name in _BALLAST_FIELDS else "")
                                 + f", got {value!r}")
            value = float(value)
            may_vanish = name.endswith("_damping") or name == "ballast_shear_stiffness"
            if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not may_vanish):
                raise ValueError(f"{name}: must be finite and {'>= 0' if may_vanish else '> 0'}"
                                 f", got {value!r}")
            object.__setattr__(self, name, value)  # the dataclass is frozen
        if self.support == "ballasted":
            if not 0.0 < self.ballast_stress_angle_deg < 90.0:
                raise ValueError(f"ballast_stress_angle_deg: must be in (0, 90) deg, "
                                 f"got {self.ballast_stress_angle_deg}")
            if not self.sleeper_width < self.sleeper_spacing:
                raise ValueError(f"sleeper_width: must be < sleeper_spacing "
                                 f"({self.sleeper_spacing} m), got {self.sleeper_width}")
            if not self.sleeper_width < self.half_sleeper_effective_support_length:
                raise ValueError(f"half_sleeper_effective_support_length: must be > "
                                 f"sleeper_width ({self.sleeper_width} m), "
                                 f"got {self.half_sleeper_effective_support_length}")
        if self.recentre_bays >= self.window_sleepers // 2:
            raise ValueError(f"recentre_bays: must be < window_sleepers / 2 "
                             f"({self.window_sleepers / 2:g}), got {self.recentre_bays}")
        if round(self.modes_per_sleeper * self.window_sleepers) < 1:
            raise ValueError(f"modes_per_sleeper: must give at least one mode "
                             f"(modes_per_sleeper * window_sleepers >= 0.5), "
                             f"got {self.modes_per_sleeper}")

    @property
    def pyramid(self) -> Pyramid:
        """Ballast mass and ballast/subgrade stiffness per rail seat (ballasted only)."""
        if self.support != "ballasted":
            raise ValueError(f"support: the pyramid model needs support='ballasted', "
                             f"got {self.support!r}")
        return pyramid(self.half_sleeper_effective_support_length, self.sleeper_width,
                       self.sleeper_spacing, self.ballast_thickness,
                       self.ballast_stress_angle_deg, self.ballast_density, self.ballast_E,
                       self.subgrade_K30)

    @property
    def n_modes(self) -> int:
        return round(self.modes_per_sleeper * self.window_sleepers)


# Seed Table 3 (CHN60 rail, type III sleepers, ballast on a K30 = 190 MPa/m subgrade).
SEED_TRACK = TrackParams(
    rail_E=2.059e11, rail_I=3.217e-5, rail_mass_per_length=60.64, pad_stiffness=6.0e7,
    pad_damping=7.5e4, sleeper_spacing=0.6, support="ballasted", half_sleeper_mass=170.0,
    half_sleeper_effective_support_length=1.175, sleeper_width=0.277, ballast_density=1900.0,
    ballast_E=1.2e8, ballast_damping=6.0e4, ballast_shear_stiffness=7.84e7,
    ballast_shear_damping=8.0e4, ballast_stress_angle_deg=35.0, ballast_thickness=0.35,
    subgrade_K30=1.9e8, subgrade_damping=1.0e5)

# Ballastless (slab) track: no parameter set in the seed (shared/reference/seed_case.yaml).
# Chosen: the seed's CHN60 rail; fastener spacing 0.65 m (CRTS II slab track); pad 3.5e7 N/m,
# the dynamic stiffness of a high-elasticity slab fastening (static ~22.5 kN/mm, dynamic-to-
# static ratio ~1.5; the usual range is 2.5e7-6e7 N/m), which gives a support modulus Kp / a =
# 5.4e7 N/m^2 close to the seed's ballasted track (6.3e7 N/m^2 from Kp, Kb, Kf in series), the
# aim of such fastenings; pad damping 5e4 N s/m (typical 4e4-7.5e4). Support rigid (module
# docstring).
BALLASTLESS_TRACK = TrackParams(
    rail_E=2.059e11, rail_I=3.217e-5, rail_mass_per_length=60.64, pad_stiffness=3.5e7,
    pad_damping=5.0e4, sleeper_spacing=0.65, support="slab")


class Track:
    """The rail window and its supports (module docstring): matrices, modes, the linear
    accelerations, static solutions and the window shift.

    State u, v, a: (n_dof,) = (q (N), Zs (n), Zb (n)) ballasted, q (N) on a slab; window-local
    positions x in [0, L] [m].
    """

    def __init__(self, params: TrackParams):
        self.params = p = params
        n, a = p.window_sleepers, p.sleeper_spacing
        self.n_sleepers, self.n_modes, self.length = n, p.n_modes, n * a
        self.x_sleepers = (np.arange(n) + 0.5) * a
        self.wavenumbers = np.arange(1, self.n_modes + 1) * np.pi / self.length
        self.omega2 = p.rail_E * p.rail_I / p.rail_mass_per_length * self.wavenumbers**4
        self.mode_norm = math.sqrt(2.0 / (p.rail_mass_per_length * self.length))
        self.Phi = self.mode_shapes(self.x_sleepers)
        self.ballasted = p.support == "ballasted"
        self.n_dof = self.n_modes + (2 * n if self.ballasted else 0)
        if self.ballasted:
            pyr = p.pyramid
            self._ms, self._mb = p.half_sleeper_mass, pyr.mass
            self._kb, self._kf = pyr.stiffness, pyr.subgrade_stiffness
            self._cb, self._cf = p.ballast_damping, p.subgrade_damping
            self._kw, self._cw = p.ballast_shear_stiffness, p.ballast_shear_damping
        self._T = self._shift_operator(p.recentre_bays)
        self._TT = np.ascontiguousarray(self._T.T)  # for kernels.shift_window
        # The tables of the compiled accelerations (kernels.track_accelerations): Phi and its
        # transpose both C-contiguous, so that both products run along rows.
        support = [p.pad_stiffness, p.pad_damping]
        if self.ballasted:
            support += [self._ms, self._mb, self._kb, self._cb, self._kf, self._cf, self._kw,
                        self._cw]
        self.kernel_tables = (self.Phi, np.ascontiguousarray(self.Phi.T), self.omega2,
                              np.array(support))

    def mode_shapes(self, x) -> np.ndarray:
        """psi_k(x): (*x.shape, N) for window-local x [m]."""
        return self.mode_norm * np.sin(np.multiply.outer(np.asarray(x, dtype=float),
                                                         self.wavenumbers))

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Dense M, C, K: (n_dof, n_dof) of Eq. 17 (for statics and eigen-analysis)."""
        p, N, n, Phi = self.params, self.n_modes, self.n_sleepers, self.Phi
        M, C, K = np.zeros((3, self.n_dof, self.n_dof))
        gram = Phi.T @ Phi
        gram = 0.5 * (gram + gram.T)  # exactly symmetric (BLAS rounds the two halves apart)
        M[:N, :N] = np.eye(N)
        K[:N, :N] = np.diag(self.omega2) + p.pad_stiffness * gram
        C[:N, :N] = p.pad_damping * gram
        if self.ballasted:
            s, b = slice(N, N + n), slice(N + n, N + 2 * n)
            eye, shear = np.eye(n), 2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
            M[s, s], M[b, b] = self._ms * eye, self._mb * eye
            for A, pad, bal, sub, sh in ((K, p.pad_stiffness, self._kb, self._kf, self._kw),
                                         (C, p.pad_damping, self._cb, self._cf, self._cw)):
                A[:N, s] = -pad * Phi.T
                A[s, :N] = -pad * Phi
                A[s, s] = (pad + bal) * eye
                A[s, b] = A[b, s] = -bal * eye
                A[b, b] = (bal + sub) * eye + sh * shear
        return M, C, K

    def accelerations(self, u: np.ndarray, v: np.ndarray, out: np.ndarray) -> None:
        """out[:] = M^-1 (-C v - K u): the accelerations without the wheel loads (compiled:
        ``kernels.track_accelerations``, the code the vehicle-track sub-steps run)."""
        a = np.empty(self.n_dof)
        track_accelerations(np.ascontiguousarray(u, dtype=float),
                            np.ascontiguousarray(v, dtype=float), a, *self.kernel_tables,
                            np.empty(self.n_modes), *np.empty((3, self.n_sleepers)))
        out[:] = a

    def load_vector(self, x, forces) -> np.ndarray:
        """(n_dof,) generalised force of point loads ``forces`` [N, + DOWN] at window-local
        ``x`` [m]."""
        F = np.zeros(self.n_dof)
        F[:self.n_modes] = -np.asarray(forces, dtype=float) @ self.mode_shapes(x)
        return F

    def static_solution(self, x, forces) -> np.ndarray:
        """u: (n_dof,) static state under point loads ``forces`` [N, + down] at window-local
        ``x`` [m]."""
        return np.linalg.solve(self.matrices()[2], self.load_vector(x, forces))

    def rail_displacement(self, u: np.ndarray, x) -> np.ndarray:
        """w(x) [m, + up] of state u at window-local ``x`` [m]."""
        return self.mode_shapes(x) @ u[:self.n_modes]

    def _shift_operator(self, m: int) -> np.ndarray:
        """T: (N, N), rail modes of the window moved m bays forward from those of this one."""
        a, s = self.params.sleeper_spacing, m * self.params.sleeper_spacing
        xg, wg = np.polynomial.legendre.leggauss(_GAUSS_POINTS_PER_BAY)
        left = s + a * np.arange(self.n_sleepers - m)
        x = (left[:, None] + 0.5 * a * (xg + 1.0)).ravel()
        w = np.tile(0.5 * a * wg, self.n_sleepers - m) * self.params.rail_mass_per_length
        return (self.mode_shapes(x - s) * w[:, None]).T @ self.mode_shapes(x)

    def shifted(self, u: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """State u (or v, a) of this window expressed in the window moved ``recentre_bays``
        bays forward; the seats entering at the front start at rest. Into ``out`` if given
        (not ``u`` itself)."""
        if out is None:
            out = np.empty(self.n_dof)
        shift_window(np.ascontiguousarray(u, dtype=float), out, self._TT, self.n_sleepers,
                     self.params.recentre_bays)
        return out
