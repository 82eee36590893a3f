"""Vertical rail-top irregularities: a harmonic dip train (seed Eq. 20) and a random profile
with the six-class spectrum of seed Table 4 (Section 4.2).

Conventions
-----------
x [m] is the distance along the track. ``profile(x)`` takes array_like x and returns an
ndarray of the same shape: r(x) [m], the height ADDED to the design rail top, z up, so a dip
is negative. The seed writes the irregularity as a depression w0 >= 0: its wheel-rail
compression (seed Eq. 19, z up) is w_r - Z_w - w0. Here r = -w0, so that compression reads
w_r + r(x_w) - Z_w with x_w the wheel's position.

Harmonic irregularity (seed Eq. 20, written in space with x = v t)
------------------------------------------------------------------

    r(x) = -(a/2) (1 - cos(2 pi (x - x_s) / l))    for x_s <= x <= x_s + L,   0 elsewhere,

depth a >= 0, wavelength l > 0, start x_s, length L a whole number of wavelengths or infinite.
r and dr/dx then vanish at both ends, so both are continuous everywhere.

Random irregularity (seed Table 4)
----------------------------------
One-sided power spectral density of the vertical profile, phi = 1/lambda the spatial
frequency in cycles per metre [1/m]:

    S(phi) = A phi_n^2 (phi^2 + phi1^2) / (phi^4 (phi^2 + phi2^2))    [m^2/(1/m)],

phi1 = 0.0233 1/m, phi2 = 0.131 1/m, A [m] per track class, 1 (worst) .. 6 (best), and phi_n,
the corner in the numerator, phi1 or phi2 by coefficient set; kept only inside the wavelength
band [lambda_min, lambda_max] (default 1.524 .. 304.8 m = 5 .. 1000 ft):

    sigma^2 = integral of S(phi) dphi from 1/lambda_max to 1/lambda_min.

Per angular wavenumber Omega = 2 pi phi [rad/m] the same spectrum is S(Omega / 2 pi) / (2 pi)
[m^2/(rad/m)]. The numerator corner only scales the spectrum, by (phi1/phi2)^2 = 0.0316
(0.178 in sigma): the shape (A phi_n^2 / phi^2 between phi1 and phi2, ~phi^-4 beyond) is the
same in every set. Coefficient sets, named by their A values and numerator:

    'seed-table4'  seed Table 4 exactly as printed: A_v = 16.72, 9.53, 5.29, 2.96, 1.67, 0.95
                   x 1e-7 m, phi_n = phi_v1 (the seed's phi_v1^2 in the numerator)
    'fryba-phi2'   FRYBA's A (15.53, 8.85, 4.92, 2.75, 1.57, 0.98 x 1e-8 m, as collected in
                   shared/reference/seed_case.yaml) with phi_n = phi2, Fryba's form
    'seed-a-phi2'  the seed's A with phi_n = phi2: neither the seed's nor Fryba's spectrum

The seed's A are 10.76 x Fryba's for classes 1-4 (10.6 and 9.7 for 5 and 6): an ft^2 -> m^2
slip, so 'seed-table4' has 10.76 (phi1/phi2)^2 = 0.34 x the variance of 'fryba-phi2'.

sigma [mm] over the default band, classes 1..6 (``band_sigma``; a test keeps this table
equal to the code), and against FRA the ratio of sigma (range over the classes):

    set                                 1     2     3     4     5     6    / FRA
    seed-table4 (seed, as printed)    16.9  12.8   9.5   7.1   5.3   4.0   0.28 .. 0.64
    fryba-phi2                        29.0  21.9  16.3  12.2   9.2   7.3   0.49 .. 1.16
    seed-a-phi2                       95.1  71.8  53.5  40.0  30.1  22.7   1.60 .. 3.61
    FRA (comparison only)             37.6  34.5  28.2  25.0  15.6   6.3

FRA is the class spectrum k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)), k = 0.25,
Omega_c = 0.8245 rad/m, A_v = 1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339 cm^2 rad/m for
classes 1-6, as the vehicle-track literature tabulates it (ZHAI) in its metric reading,
integrated over the same band (``fra_sigma``). These A_v were quoted from memory and are not
checked against a source here (public codes that cite the same spectrum use 0.2095 cm^2
rad/m and Omega_c = 0.8242-0.8245 rad/m): treat the comparison as indicative. It places every
set within a factor 4 of the FRA in sigma; 'fryba-phi2' is the nearest (geometric mean of
the ratios 0.68, against 0.39 for 'seed-table4' and 2.2 for 'seed-a-phi2'). Fryba's A with
the printed phi1^2 numerator would give 5.2 .. 1.3 mm (0.09 .. 0.21 of the FRA), and reading
phi in rad/m another ~10 x less in sigma: those readings are not offered.

Units of first fitting. Omega_c = 0.8245 rad/ft ~ 2 pi x 0.131 cycle/ft is phi2 in feet, in
which these numbers were probably first fitted: read in feet (the seed's A in ft, phi in
cycle/ft, 5 .. 1000 ft) the phi2^2 form gives 168 127 95 71 53 40 mm against the FRA's 175
161 131 117 73 29 mm in inch-foot units (A_v in in^2 rad/ft, Omega in rad/ft), the phi1^2
form 30 23 17 13 9 7 mm. So the printed phi1^2 may be a misprint of phi2^2; but the seed
states it, the spectrum it defines in metres (16.9 .. 4.0 mm) is a plausible rail-top
roughness, and the only yardstick against it is the unverified FRA comparison above. The
seed's scenarios (seed-300-class1..6, seed-300-slab) therefore use 'seed-table4', the seed's
input as printed, which is also the default here; the other sets stay for comparison.

Generation (spectral representation, Shinozuka & Deodatis 1991). On a period P >=
max(length, 20 lambda_max) with lines phi_k = k / P,

    z(x) = sum_k sqrt(2 w_k) cos(2 pi phi_k x + theta_k),    w_k = integral of S over the
    cell [phi_k - 1/(2P), phi_k + 1/(2P)] clipped to the band (Simpson's rule),

theta_k uniform on [0, 2 pi) from numpy's default_rng(seed), summed by one inverse real FFT
on the grid x_j = j dx. So E[z^2] = sum_k w_k = sigma^2 (to 1e-6), and z is Gaussian in the limit of
many lines (about 20 lines per octave at the long-wave end, 4000 in the default band). The
profile is r(x) = h(x) z(x) with the raised-cosine ramp h = (1 - cos(pi x / ramp)) / 2 on
0 <= x <= ramp and 1 beyond, so r and dr/dx start from 0; r = 0 for x < 0, and x > length is
an error. ``profile`` interpolates the ramped grid linearly (np.interp): 2-3 us for 4 wheels.

Over a window much shorter than the period the sample variance of one profile scatters about
sigma^2, because the variance sits in the longest waves: about 33 % (one standard deviation
over seeds) for a 2 km window and 16 % for 4 km in the default band, 2 % once the window
spans the period. Profiles of different classes with the same seed differ only by the factor
sqrt(A), so class comparisons should share the seed.
"""

from dataclasses import KW_ONLY, dataclass, field, fields
import math
import numbers
from typing import NamedTuple, Sequence

import numpy as np
from scipy import fft, integrate, signal

PHI1 = 0.0233  # 1/m, seed Table 4 and FRYBA
PHI2 = 0.131   # 1/m
DEFAULT_BAND = (1.524, 304.8)  # m, (lambda_min, lambda_max) = 5 .. 1000 ft
SEED_TABLE4_A = (16.72e-7, 9.53e-7, 5.29e-7, 2.96e-7, 1.67e-7, 0.95e-7)  # m, seed Table 4
FRYBA_A = (15.53e-8, 8.85e-8, 4.92e-8, 2.75e-8, 1.57e-8, 0.98e-8)         # m, FRYBA


class CoefficientSet(NamedTuple):
    """A [m] of track classes 1 (worst) .. 6 (best) and the corner phi_n [1/m] squared in the
    numerator of S(phi) (module docstring)."""
    amplitudes: tuple[float, ...]
    numerator: float
    source: str


COEFFICIENTS = {
    "seed-table4": CoefficientSet(SEED_TABLE4_A, PHI1, "seed Table 4 as printed (seed's A, "
                                                       "phi1^2 in the numerator)"),
    "fryba-phi2": CoefficientSet(FRYBA_A, PHI2, "Fryba's A with phi2^2 in the numerator"),
    "seed-a-phi2": CoefficientSet(SEED_TABLE4_A, PHI2, "the seed's A with phi2^2 in the "
                                                       "numerator"),
}
# The FRA class spectrum of the module docstring, a yardstick for the sets, never generated:
# k A_v Omega_c^2 / (Omega^2 (Omega^2 + Omega_c^2)) [m^2/(rad/m)] (ZHAI, quoted, unverified).
FRA_K, FRA_OMEGA_C = 0.25, 0.8245  # -, rad/m
FRA_A_V = tuple(a * 1e-4 for a in (1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339))  # m^2 rad/m
# The period holds at least this many longest waves, so that the long-wave end of the band,
# where most of the variance is, is covered by many spectral lines.
_LINES_PER_LONGEST_WAVE = 20


def _number(name: str, value) -> float:
    """``value`` as a finite float, or ValueError naming the field."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ValueError(f"{name}: must be a finite number, got {value!r}")
    return float(value)


def _spectrum(phi, amplitude: float, numerator: float):
    """S(phi) [m^2/(1/m)] of the module docstring, not band-limited; phi > 0 [1/m], A [m],
    ``numerator`` the corner phi_n [1/m]."""
    phi2 = phi * phi
    return amplitude * numerator**2 * (phi2 + PHI1**2) / (phi2 * phi2 * (phi2 + PHI2**2))


def _band_variance(amplitude: float, numerator: float, band: tuple[float, float]) -> float:
    """The integral of S over ``band`` = (phi_lo, phi_hi) [1/m] (scipy.integrate.quad)."""
    value, _ = integrate.quad(_spectrum, *band, args=(amplitude, numerator), limit=200)
    return value


def band_sigma(coefficients: str, track_class: int,
               wavelength_range: tuple[float, float] = DEFAULT_BAND) -> float:
    """sigma [m] of ``track_class`` in the coefficient set ``coefficients`` over
    ``wavelength_range`` (lambda_min, lambda_max) [m]: the square root of the PSD integral."""
    cs = COEFFICIENTS[coefficients]
    lam_min, lam_max = wavelength_range
    return math.sqrt(_band_variance(cs.amplitudes[track_class - 1], cs.numerator,
                                    (1.0 / lam_max, 1.0 / lam_min)))


def fra_sigma(track_class: int, wavelength_range: tuple[float, float] = DEFAULT_BAND) -> float:
    """sigma [m] of the FRA class spectrum (metric reading, module docstring) over the band."""
    a_v, w_c = FRA_A_V[track_class - 1], FRA_OMEGA_C
    lam_min, lam_max = wavelength_range
    value, _ = integrate.quad(lambda w: FRA_K * a_v * w_c**2 / (w**2 * (w**2 + w_c**2)),
                              2.0 * math.pi / lam_max, 2.0 * math.pi / lam_min, limit=200)
    return math.sqrt(value)


@dataclass(frozen=True)
class HarmonicIrregularity:
    """Seed Eq. 20 in space: a train of cosine dips of ``depth`` a [m] and ``wavelength`` l [m]
    from ``start`` [m] over ``length`` [m] (a whole number of wavelengths; None = no end)."""

    depth: float
    wavelength: float
    start: float = 0.0
    length: float | None = None

    def __post_init__(self):
        a = _number("depth", self.depth)
        if a < 0.0:
            raise ValueError(f"depth: must be >= 0 m, got {a}")
        lam = _number("wavelength", self.wavelength)
        if lam <= 0.0:
            raise ValueError(f"wavelength: must be > 0 m, got {lam}")
        start = _number("start", self.start)
        length = self.length
        if length is not None:
            length = _number("length", length)
            n = round(length / lam)
            if n < 1 or abs(length - n * lam) > 1e-9 * length:
                raise ValueError(
                    f"length: must be None or a whole number (>= 1) of wavelengths "
                    f"({lam} m) so that the profile and its slope are continuous at the end, "
                    f"got {length}")
        for name, value in dict(depth=a, wavelength=lam, start=start, length=length).items():
            object.__setattr__(self, name, value)  # the dataclass is frozen

    def profile(self, x) -> np.ndarray:
        """r(x) [m], height added to the rail top (<= 0), for array_like x [m]."""
        s = np.asarray(x, dtype=float) - self.start
        inside = s >= 0.0
        if self.length is not None:
            inside &= s <= self.length
        dip = -0.5 * self.depth * (1.0 - np.cos(2.0 * np.pi / self.wavelength * s))
        return np.where(inside, dip, 0.0)


@dataclass(frozen=True)
class RandomIrregularity:
    """Random profile of FRA-type ``track_class`` 1 (worst) .. 6 (best) on 0 <= x <= ``length``
    [m] (module docstring). ``coefficients`` names the set of ``COEFFICIENTS`` (A values and
    numerator; default 'seed-table4', seed Table 4 as printed),
    ``wavelength_range`` (min, max) [m] the band, ``seed`` the phases, ``ramp`` [m] the ramp-in,
    ``grid_spacing`` [m] the interpolation grid (at most a tenth of the shortest wavelength).

    Same fields, same profile. The profile is precomputed at construction (one FFT of about
    P / grid_spacing points, P = max(length, 20 wavelength_range[1])).
    """

    track_class: int
    _: KW_ONLY
    length: float
    coefficients: str = "seed-table4"
    wavelength_range: tuple[float, float] = DEFAULT_BAND
    seed: int = 0
    ramp: float = 20.0
    grid_spacing: float = 0.025
    _x: np.ndarray = field(init=False, repr=False, compare=False)
    _z: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        c = self.track_class
        if isinstance(c, bool) or not isinstance(c, numbers.Integral) or not 1 <= c <= 6:
            raise ValueError(f"track_class: must be an integer 1 (worst) .. 6 (best), got {c!r}")
        if self.coefficients not in COEFFICIENTS:
            raise ValueError(f"coefficients: must be one of {', '.join(map(repr, COEFFICIENTS))}, "
                             f"got {self.coefficients!r}")
        try:
            lam_min, lam_max = self.wavelength_range
        except (TypeError, ValueError):
            raise ValueError(f"wavelength_range: must be a pair (min, max) in m, "
                             f"got {self.wavelength_range!r}") from None
        lam_min = _number("wavelength_range", lam_min)
        lam_max = _number("wavelength_range", lam_max)
        if not 0.0 < lam_min < lam_max:
            raise ValueError(f"wavelength_range: must satisfy 0 < min < max (m), "
                             f"got {self.wavelength_range!r}")
        length = _number("length", self.length)
        if length <= 0.0:
            raise ValueError(f"length: must be > 0 m, got {length}")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, numbers.Integral) or s < 0:
            raise ValueError(f"seed: must be an integer >= 0, got {s!r}")
        ramp = _number("ramp", self.ramp)
        if not 0.0 <= ramp < length:
            raise ValueError(f"ramp: must satisfy 0 <= ramp < length = {length} m, got {ramp}")
        dx = _number("grid_spacing", self.grid_spacing)
        if not 0.0 < dx <= lam_min / 10.0:
            raise ValueError(f"grid_spacing: must satisfy 0 < grid_spacing <= "
                             f"wavelength_range[0] / 10 = {lam_min / 10.0} m, got {dx}")
        normalised = dict(track_class=int(c), wavelength_range=(lam_min, lam_max), length=length,
                          seed=int(s), ramp=ramp, grid_spacing=dx)
        for name, value in normalised.items():
            object.__setattr__(self, name, value)  # the dataclass is frozen
        z = self._generate()
        object.__setattr__(self, "_x", np.arange(z.size) * dx)
        object.__setattr__(self, "_z", z)

    @property
    def amplitude(self) -> float:
        """A [m] of the track class in the chosen coefficient set."""
        return COEFFICIENTS[self.coefficients].amplitudes[self.track_class - 1]

    @property
    def numerator(self) -> float:
        """phi_n [1/m], the corner squared in the numerator of the chosen set's S(phi)."""
        return COEFFICIENTS[self.coefficients].numerator

    @property
    def band(self) -> tuple[float, float]:
        """(1 / lambda_max, 1 / lambda_min) [1/m]."""
        lam_min, lam_max = self.wavelength_range
        return 1.0 / lam_max, 1.0 / lam_min

    def psd(self, phi) -> np.ndarray:
        """Target one-sided S(phi) [m^2/(1/m)] for array_like phi [1/m]; 0 outside the band."""
        phi = np.asarray(phi, dtype=float)
        lo, hi = self.band
        inside = (phi >= lo) & (phi <= hi)
        out = np.zeros_like(phi)
        out[inside] = _spectrum(phi[inside], self.amplitude, self.numerator)
        return out

    def variance(self) -> float:
        """sigma^2 [m^2]: the integral of ``psd`` over the band (scipy.integrate.quad)."""
        return _band_variance(self.amplitude, self.numerator, self.band)

    def profile(self, x) -> np.ndarray:
        """r(x) [m], height added to the rail top, for array_like x [m] <= length."""
        x = np.asarray(x, dtype=float)
        if x.size and x.max() > self.length:
            raise ValueError(f"x: must be <= length = {self.length} m, got {x.max()}")
        return np.interp(x, self._x, self._z, left=0.0)

    def _generate(self) -> np.ndarray:
        """Ramped samples of r on x_j = j dx, 0 <= x_j <= length + dx (module docstring)."""
        dx = self.grid_spacing
        lo, hi = self.band
        m = math.floor(self.length / dx) + 2
        n = fft.next_fast_len(max(m, math.ceil(
            _LINES_PER_LONGEST_WAVE * self.wavelength_range[1] / dx)), real=True)
        period = n * dx
        k = np.arange(math.ceil(lo * period - 0.5), math.floor(hi * period + 0.5) + 1)
        a = np.maximum((k - 0.5) / period, lo)
        b = np.minimum((k + 0.5) / period, hi)
        keep = b > a
        k, a, b = k[keep], a[keep], b[keep]
        w = (b - a) / 6.0 * (self.psd(a) + 4.0 * self.psd(0.5 * (a + b)) + self.psd(b))
        theta = np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, k.size)
        X = np.zeros(n // 2 + 1, dtype=complex)
        X[k] = 0.5 * n * np.sqrt(2.0 * w) * np.exp(1j * theta)
        z = fft.irfft(X, n)[:m]
        x = np.arange(m) * dx
        if self.ramp > 0.0:
            z *= np.where(x < self.ramp, 0.5 * (1.0 - np.cos(np.pi / self.ramp * x)), 1.0)
        return z


class SpectrumCheck(NamedTuple):
    """Welch estimate next to the target, both one-sided [m^2/(1/m)], at phi [1/m]."""
    phi: np.ndarray
    estimate: np.ndarray
    target: np.ndarray


def welch_check(irregularities: Sequence[RandomIrregularity],
                segment_length: float | None = None) -> SpectrumCheck:
    """Welch PSD of the ramp-free part of each profile (sampled at its grid spacing, Hann
    segments of ``segment_length`` [m], default 4 lambda_max, 50 % overlap), averaged over the
    profiles, and the target ``psd`` at the same frequencies. The profiles must differ only in
    ``seed``. Smearing by the window (about +-2 / segment_length) makes the estimate deviate
    near the band edges; compare inside them."""
    if not irregularities:
        raise ValueError("irregularities: must hold at least one RandomIrregularity, got none")
    first = irregularities[0]

    def key(irr):
        return tuple(getattr(irr, f.name) for f in fields(irr) if f.compare and f.name != "seed")

    if any(key(irr) != key(first) for irr in irregularities):
        raise ValueError("irregularities: must differ only in seed")
    dx = first.grid_spacing
    seg = 4.0 * first.wavelength_range[1] if segment_length is None else segment_length
    seg = _number("segment_length", seg)
    x = np.arange(math.ceil(first.ramp / dx), math.floor(first.length / dx) + 1) * dx
    nperseg = round(seg / dx)
    if not 8 <= nperseg <= x.size:
        raise ValueError(f"segment_length: must be between {8 * dx} m and the ramp-free length "
                         f"{x.size * dx} m, got {seg}")
    estimates = [signal.welch(irr.profile(x), fs=1.0 / dx, nperseg=nperseg, detrend=False)
                 for irr in irregularities]
    phi = estimates[0][0]
    estimate = np.mean([s for _, s in estimates], axis=0)
    return SpectrumCheck(phi[1:], estimate[1:], first.psd(phi[1:]))


@dataclass(frozen=True)
class FlatTrack:
    """No irregularity: the rail top is where the design puts it."""

    def profile(self, x) -> np.ndarray:
        return np.zeros(np.shape(x))


@dataclass(frozen=True)
class StartingAt:
    """``base`` moved along the track to begin at x = ``start`` [m]; flat before it (so that a
    vehicle standing at rest behind ``start`` starts from its static equilibrium)."""

    base: object
    start: float

    def profile(self, x) -> np.ndarray:
        return self.base.profile(np.asarray(x, dtype=float) - self.start)
