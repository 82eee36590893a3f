"""Rail-top irregularities: the seed Eq. 20 dip train, and the random profile's variance and
Welch spectrum against the target PSD, reproducibility, class ordering and validation."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate

from vehicle_track_sim.core import irregularity
from vehicle_track_sim.core.irregularity import (
    COEFFICIENTS, PHI1, PHI2, HarmonicIrregularity, RandomIrregularity, band_sigma, fra_sigma,
    welch_check)

N_SEEDS = 40
# The window [ramp, length] then spans ~98 % of the generator's period (6096 m for the
# default band), so one profile's sample variance scatters by only ~2 % over seeds.
LENGTH = 6000.0


@pytest.fixture(scope="module", params=sorted(COEFFICIENTS))
def profiles(request):
    return [RandomIrregularity(1, length=LENGTH, coefficients=request.param, seed=s)
            for s in range(N_SEEDS)]


def ramp_free_grid(irr):
    return np.arange(math.ceil(irr.ramp / irr.grid_spacing),
                     math.floor(irr.length / irr.grid_spacing) + 1) * irr.grid_spacing


# --- harmonic irregularity, seed Eq. 20 ---------------------------------------------------

def test_harmonic_is_seed_eq20_as_a_dip():
    a, l, v = 0.010, 15.0, 300 / 3.6
    h = HarmonicIrregularity(depth=a, wavelength=l)
    t = np.linspace(0.0, 3.0, 3001)
    w0 = 0.5 * a * (1.0 - np.cos(2.0 * np.pi * v / l * t))  # seed Eq. 20, a depression
    np.testing.assert_allclose(h.profile(v * t), -w0, rtol=0, atol=1e-15)


def test_harmonic_depth_wavelength_and_zero_outside():
    a, l, start = 0.006, 60.0, 100.0
    h = HarmonicIrregularity(depth=a, wavelength=l, start=start, length=3 * l)
    x = np.linspace(start, start + 3 * l, 30001)
    r = h.profile(x)
    assert r.max() <= 0.0
    assert r.min() == pytest.approx(-a, rel=1e-12)
    assert h.profile(start + l / 2 + l) == pytest.approx(-a, rel=1e-12)
    assert h.profile(start + l / 4) == pytest.approx(-a / 2, rel=1e-12)
    inner = x[x <= start + 2 * l]
    np.testing.assert_allclose(h.profile(inner + l), h.profile(inner), rtol=0, atol=1e-15)
    outside = np.r_[np.linspace(-50.0, start, 50, endpoint=False),
                    np.linspace(start + 3 * l, 1e4, 50)[1:]]
    assert np.all(h.profile(outside) == 0.0)


@pytest.mark.parametrize("length", [45.0, None])
def test_harmonic_value_and_slope_continuous_at_the_ends(length):
    a, l, start = 0.012, 15.0, 7.0
    h = HarmonicIrregularity(depth=a, wavelength=l, start=start, length=length)
    max_slope = np.pi * a / l
    ends = [start] if length is None else [start, start + length]
    for x_end in ends:
        for d in (1e-3, 1e-5):
            left = (h.profile(x_end) - h.profile(x_end - d)) / d
            right = (h.profile(x_end + d) - h.profile(x_end)) / d
            assert abs(h.profile(x_end - d)) < 1e-3 * a and abs(h.profile(x_end + d)) < 1e-3 * a
            # both one-sided slopes are O(d) (second-order contact), i.e. the slope is 0 there
            assert abs(left) < 10 * d * max_slope and abs(right) < 10 * d * max_slope


def test_harmonic_zero_depth_is_flat_and_scalar_input_works():
    assert np.all(HarmonicIrregularity(0.0, 20.0).profile(np.linspace(0, 100, 11)) == 0.0)
    assert float(HarmonicIrregularity(0.002, 10.0).profile(5.0)) == pytest.approx(-0.002)


@pytest.mark.parametrize("kwargs, field, valid", [
    (dict(depth=-0.001, wavelength=10.0), "depth", ">= 0"),
    (dict(depth="deep", wavelength=10.0), "depth", "finite number"),
    (dict(depth=0.001, wavelength=0.0), "wavelength", "> 0"),
    (dict(depth=0.001, wavelength=10.0, start=float("nan")), "start", "finite number"),
    (dict(depth=0.001, wavelength=15.0, length=50.0), "length", "whole number"),
    (dict(depth=0.001, wavelength=15.0, length=0.0), "length", "whole number"),
])
def test_harmonic_validation(kwargs, field, valid):
    with pytest.raises(ValueError) as err:
        HarmonicIrregularity(**kwargs)
    assert str(err.value).startswith(f"{field}:")
    assert valid in str(err.value)


# --- random irregularity: target PSD and variance -----------------------------------------

@pytest.mark.parametrize("coefficients", sorted(COEFFICIENTS))
@pytest.mark.parametrize("track_class", [1, 4, 6])
def test_variance_is_the_analytic_band_integral(coefficients, track_class):
    """Each set's variance against the closed-form integral of its own PSD: A and the
    numerator corner taken from the set's table, not from the class under test."""
    irr = RandomIrregularity(track_class, length=500.0, coefficients=coefficients)
    cs = COEFFICIENTS[coefficients]
    A, n2, p, q = cs.amplitudes[track_class - 1], cs.numerator**2, PHI1**2, PHI2**2

    def antiderivative(phi):  # of A n2 (phi^2 + phi1^2) / (phi^4 (phi^2 + phi2^2))
        c = 1.0 - p / q
        return A * n2 / q * (-c / phi - p / (3 * phi**3) - c / PHI2 * np.arctan(phi / PHI2))

    lo, hi = irr.band
    exact = antiderivative(hi) - antiderivative(lo)
    assert irr.variance() == pytest.approx(exact, rel=1e-10)
    assert band_sigma(coefficients, track_class) == pytest.approx(math.sqrt(exact), rel=1e-10)
    assert irr.amplitude == A and irr.numerator == cs.numerator


def test_each_set_is_what_its_name_says():
    """seed-table4 is seed Table 4 as printed (the seed's A_v in 1e-7 m, phi_v1^2 on top);
    fryba-phi2 and seed-a-phi2 carry the phi2^2 numerator with Fryba's and the seed's A."""
    seed_a = tuple(a * 1e-7 for a in (16.72, 9.53, 5.29, 2.96, 1.67, 0.95))
    fryba_a = tuple(a * 1e-8 for a in (15.53, 8.85, 4.92, 2.75, 1.57, 0.98))
    assert (PHI1, PHI2) == (2.33e-2, 1.31e-1)
    for name, (a, numerator) in {"seed-table4": (seed_a, PHI1), "fryba-phi2": (fryba_a, PHI2),
                                 "seed-a-phi2": (seed_a, PHI2)}.items():
        assert COEFFICIENTS[name].amplitudes == pytest.approx(a, rel=1e-12)
        assert COEFFICIENTS[name].numerator == numerator
    assert RandomIrregularity(1, length=100.0).coefficients == "seed-table4"


def test_printed_table4_gives_the_sigma_of_the_issue():
    """Acceptance of the issue: the seed's Table 4 as printed, over 1.524-304.8 m, gives
    sigma = 16.9, 12.8, 9.5, 7.1, 5.3, 4.0 mm for classes 1-6, to 1 %."""
    quoted = np.array([16.9, 12.8, 9.5, 7.1, 5.3, 4.0]) * 1e-3
    got = np.array([band_sigma("seed-table4", c) for c in range(1, 7)])
    np.testing.assert_allclose(got, quoted, rtol=0.01)


def test_docstring_sigma_table_is_the_code():
    """The sigma table of the module docstring (each set and the FRA, classes 1-6, to 0.1 mm,
    and the ratio range against the FRA) is what band_sigma and fra_sigma compute."""
    rows = {}
    for line in irregularity.__doc__.splitlines():
        words = line.split()
        if line.startswith("    ") and words and (words[0] in COEFFICIENTS or words[0] == "FRA"):
            rows[words[0]] = line
    assert set(rows) == set(COEFFICIENTS) | {"FRA"}
    fra = [fra_sigma(c) for c in range(1, 7)]
    for name, line in rows.items():
        sig = fra if name == "FRA" else [band_sigma(name, c) for c in range(1, 7)]
        cells = " ".join(f"{1e3 * s:.1f}" for s in sig)
        assert cells in " ".join(line.split()), (name, cells, line)
        if name != "FRA":
            ratio = np.array(sig) / fra
            assert f"{ratio.min():.2f} .. {ratio.max():.2f}" in line, (name, ratio)


def test_every_set_is_within_a_factor_4_of_the_fra_classes():
    """Against the FRA class spectrum (metric reading, indicative) over the same band every
    offered set is within a factor 4 in sigma; Fryba's A with the printed phi1^2, which is not
    offered, would be 5-12 x low."""
    fra = np.array([fra_sigma(c) for c in range(1, 7)])
    for name in COEFFICIENTS:
        ratio = np.array([band_sigma(name, c) for c in range(1, 7)]) / fra
        assert np.all((ratio > 0.25) & (ratio < 4.0)), (name, ratio)
    fryba_phi1 = np.array([band_sigma("fryba-phi2", c) for c in range(1, 7)]) * PHI1 / PHI2
    assert np.all(fryba_phi1 / fra < 0.21)


def test_psd_is_band_limited_and_has_the_form_of_its_set():
    for name, cs in COEFFICIENTS.items():
        irr = RandomIrregularity(2, length=500.0, coefficients=name)
        lo, hi = irr.band
        assert (lo, hi) == (1 / 304.8, 1 / 1.524)
        assert np.all(irr.psd([0.0, 0.5 * lo, 1.01 * hi, 10.0]) == 0.0)
        A = irr.amplitude
        phi = np.sqrt(PHI1 * PHI2)  # between the corners S is close to A phi_n^2 / (phi2 phi)^2
        assert irr.psd(phi) == pytest.approx(
            A * cs.numerator**2 * (phi**2 + PHI1**2) / (phi**4 * (phi**2 + PHI2**2)), rel=1e-12)
        assert irr.psd(phi) * phi**2 * PHI2**2 / (A * cs.numerator**2) == pytest.approx(
            1.0, abs=0.25)


@pytest.mark.parametrize("coefficients", sorted(COEFFICIENTS))
def test_class_ordering(coefficients):
    """Variance falls from class 1 (worst) to 6 (best), analytically and in the samples."""
    irrs = [RandomIrregularity(c, length=2000.0, coefficients=coefficients, seed=3)
            for c in range(1, 7)]
    assert np.all(np.diff([irr.variance() for irr in irrs]) < 0.0)
    x = ramp_free_grid(irrs[0])
    assert np.all(np.diff([np.mean(irr.profile(x) ** 2) for irr in irrs]) < 0.0)


# --- random irregularity: the sample -------------------------------------------------------

def test_mean_sample_variance_matches_variance(profiles):
    """Acceptance of the issue: over 40 seeds the mean sample variance of the ramp-free part
    is within 5 % of variance(). The profile has zero mean, so the sample variance is the
    mean square."""
    x = ramp_free_grid(profiles[0])
    samples = np.array([np.mean(irr.profile(x) ** 2) for irr in profiles])
    assert samples.mean() / profiles[0].variance() == pytest.approx(1.0, abs=0.05)


def test_short_windows_are_unbiased_within_their_scatter():
    """Over 2 km the long waves make one profile's variance scatter by ~33 %; the mean over 40
    seeds still agrees within 3 standard errors."""
    irrs = [RandomIrregularity(2, length=2000.0, seed=s) for s in range(N_SEEDS)]
    x = ramp_free_grid(irrs[0])
    ratio = np.array([np.mean(irr.profile(x) ** 2) for irr in irrs]) / irrs[0].variance()
    assert abs(ratio.mean() - 1.0) < 3 * ratio.std(ddof=1) / np.sqrt(N_SEEDS)


def test_welch_spectrum_follows_the_target(profiles):
    """Welch (Hann segments T = 4 lambda_max = 1219 m, 50 % overlap) averaged over 40 seeds of
    6 km: K = 40 x 8 = 320 periodograms per bin, so for a Gaussian profile the relative standard
    error of a bin is sqrt(1.06 / K) = 5.8 % (1.06: Hann, 50 % overlap). The window's bias is
    S''/S x (1 / (3 T^2)) / 2 = 10 / (3 (phi T)^2) where S ~ phi^-4, <= 2.3 % for phi >= 3 /
    lambda_max; near 1 / lambda_min the bias is the cut-off's leakage, kept out by staying 4
    bins inside. Tolerances: 2.3 % + 4 x 5.8 % = 25 % per bin, and 2.3 % + 4 x 5.8 % /
    sqrt(12 / 1.5) < 11 % for octave-band powers (>= 12 bins, neighbours correlated).
    """
    check = welch_check(profiles)
    lo, hi = profiles[0].band
    T = 4 * profiles[0].wavelength_range[1]
    interior = (check.phi >= 3 * lo) & (check.phi <= hi - 4 / T)
    ratio = check.estimate[interior] / check.target[interior]
    assert np.all(np.abs(ratio - 1.0) < 0.25), (ratio.min(), ratio.max())
    edges = 3 * lo * 2.0 ** np.arange(8)
    for a, b in zip(edges[:-1], edges[1:]):
        band = interior & (check.phi >= a) & (check.phi < b)
        assert band.sum() >= 12
        band_power_ratio = check.estimate[band].sum() / check.target[band].sum()
        assert band_power_ratio == pytest.approx(1.0, abs=0.11)
    np.testing.assert_array_equal(check.target, profiles[0].psd(check.phi))


def test_same_seed_same_profile_other_seed_other_profile():
    x = np.linspace(-5.0, 800.0, 4001)
    first, again = (RandomIrregularity(3, length=800.0, seed=7) for _ in range(2))
    r = first.profile(x)
    np.testing.assert_array_equal(r, again.profile(x))
    assert first == again
    other = RandomIrregularity(3, length=800.0, seed=8).profile(x)
    sigma = math.sqrt(RandomIrregularity(3, length=800.0).variance())
    assert np.sqrt(np.mean((r - other) ** 2)) > 0.5 * sigma


def test_ramp_in_is_a_raised_cosine_and_leaves_the_rest():
    ramped = RandomIrregularity(1, length=1000.0, seed=5, ramp=20.0)
    bare = RandomIrregularity(1, length=1000.0, seed=5, ramp=0.0)
    x = np.linspace(0.0, 1000.0, 40001)
    after = x >= 20.0
    np.testing.assert_allclose(ramped.profile(x[after]), bare.profile(x[after]), rtol=1e-12,
                               atol=1e-18)
    xg = np.arange(0.0, 20.0, ramped.grid_spacing)  # grid points: no interpolation
    window = 0.5 * (1.0 - np.cos(np.pi * xg / 20.0))
    np.testing.assert_allclose(ramped.profile(xg), window * bare.profile(xg), rtol=1e-12,
                               atol=1e-18)
    assert ramped.profile(0.0) == 0.0
    assert np.all(ramped.profile([-30.0, -1.0, -1e-9]) == 0.0)
    sigma = math.sqrt(ramped.variance())
    assert abs(ramped.profile(0.1)) < 1e-3 * sigma  # value and slope start from 0


def test_profile_beyond_length_is_an_error():
    irr = RandomIrregularity(4, length=300.0)
    assert irr.profile(np.array([])).shape == (0,)
    assert np.isfinite(irr.profile([0.0, 150.0, 300.0])).all()
    with pytest.raises(ValueError, match=r"^x: must be <= length = 300.0 m"):
        irr.profile([10.0, 300.5])


def test_frozen_and_normalised():
    irr = RandomIrregularity(np.int64(2), length=400, wavelength_range=[2, 100], seed=np.int32(1))
    assert irr.track_class == 2 and type(irr.track_class) is int
    assert irr.wavelength_range == (2.0, 100.0) and irr.length == 400.0 and type(irr.seed) is int
    with pytest.raises(dataclasses.FrozenInstanceError):
        irr.seed = 3


@pytest.mark.parametrize("change, field, valid", [
    (dict(track_class=0), "track_class", "1 (worst) .. 6 (best)"),
    (dict(track_class=7), "track_class", "1 (worst) .. 6 (best)"),
    (dict(track_class=2.0), "track_class", "integer"),
    (dict(track_class=True), "track_class", "integer"),
    (dict(coefficients="zhai"), "coefficients", "'seed-table4', 'fryba-phi2', 'seed-a-phi2'"),
    (dict(coefficients="fryba"), "coefficients", "'seed-table4', 'fryba-phi2', 'seed-a-phi2'"),
    (dict(wavelength_range=(304.8, 1.524)), "wavelength_range", "0 < min < max"),
    (dict(wavelength_range=(0.0, 100.0)), "wavelength_range", "0 < min < max"),
    (dict(wavelength_range=(1.0,)), "wavelength_range", "pair"),
    (dict(wavelength_range=(1.0, "long")), "wavelength_range", "finite number"),
    (dict(length=0.0), "length", "> 0"),
    (dict(length=float("inf")), "length", "finite number"),
    (dict(seed=-1), "seed", ">= 0"),
    (dict(seed=1.5), "seed", "integer"),
    (dict(ramp=-1.0), "ramp", "0 <= ramp < length"),
    (dict(ramp=500.0), "ramp", "0 <= ramp < length"),
    (dict(grid_spacing=0.2), "grid_spacing", "wavelength_range[0] / 10"),
    (dict(grid_spacing=0.0), "grid_spacing", "0 < grid_spacing"),
])
def test_random_validation(change, field, valid):
    kwargs = dict(track_class=1, length=500.0) | change
    with pytest.raises(ValueError) as err:
        RandomIrregularity(**kwargs)
    assert str(err.value).startswith(f"{field}:")
    assert valid in str(err.value)
    assert "got" in str(err.value)


def test_welch_check_validation():
    a = RandomIrregularity(1, length=1500.0)
    with pytest.raises(ValueError, match="^irregularities: must differ only in seed"):
        welch_check([a, RandomIrregularity(2, length=1500.0)])
    with pytest.raises(ValueError, match="^irregularities: must hold at least one"):
        welch_check([])
    with pytest.raises(ValueError, match="^segment_length: must be between"):
        welch_check([a], segment_length=2000.0)
