"""The vehicle-track section of VALIDATION.md: the acceptance checks of the vehicle, the track
and their coupling to the pantograph-catenary system (seed Sections 2.2-2.5, 4.1, 4.2).

``sections(img_dir, quick, workers)`` returns markdown lines (a level-2 heading first) and saves
its figures into ``img_dir`` (``<repo>/docs/validation``); every number in the text is computed
in the call. The heavy runs (the seed's vehicle-track check case in three discretisations, the
random profiles, the two coupled runs) go to a pool of ``workers`` processes; the statics and
the eigenvalues are computed meanwhile in the calling process.

Checks, with their acceptance:

1. At rest on smooth track: each wheel-rail force equals P0 = (Mc/8 + Mt/4 + Mw/2) g (within
   0.5 %) and the Hertz compression delta = delta0 + w(x_w) - Zw (from the rail deflection and
   the wheelset displacement) equals G P0^(2/3) (within 1 %), at t = 0 and averaged after 1 s
   at 300 km/h.
2. Free vibration with the wheelsets fixed: eigenvalues of the vehicle's M, K (wheelset rows
   and columns removed) against one-body estimates (within 3 %), k_b = 2 Ks 4 Kp / (2 Ks +
   4 Kp) the secondary and primary springs of one bogie in series:

       car-body bounce  f = sqrt(2 k_b / Mc) / (2 pi)
       car-body pitch   f = sqrt(2 k_b lc^2 / Jc) / (2 pi)
       bogie bounce     f = sqrt((2 Ks + 4 Kp) / Mt) / (2 pi)     (car body at rest)
       bogie pitch      f = sqrt(4 Kp lt^2 / Jt) / (2 pi)

3. The seed's check case (seed Section 2.5: 0.5 mm, 10 m, 300 km/h, vehicle-track alone):
   the peak wheel-rail force changes by < 1 % with twice the rail modes (at the largest stable
   sub-step) and with twice the window.
4. Random profiles (seed Table 4 as printed, classes 1 and 6): the mean over seeds of the
   sample variance equals sigma^2, the PSD integrated over the band (within 5 %); the
   seed-averaged Welch spectrum is drawn against the target.
5. The check case of 3 (its default run): car-body and first-wheel displacement histories.
6. ``seed-300-harmonic`` (10 mm, 15 m) against ``seed-300`` (smooth) through the coupled
   simulation: sigma of the contact force rises with the irregularity; the Welch spectrum
   over distance (x = v t) of the car-body displacement peaks at 1/15 m^-1 (within 5 %, seed
   Fig. 14).
7. Timing of the default run of 3.
"""

from __future__ import annotations

import dataclasses
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy import signal
from scipy.linalg import eigh

from vehicle_track_sim.core.irregularity import (COEFFICIENTS, FlatTrack, HarmonicIrregularity,
                                                 RandomIrregularity, welch_check)
from vehicle_track_sim.core.track import SEED_TRACK
from vehicle_track_sim.core.vehicle import SEED_VEHICLE, Vehicle
from vehicle_track_sim.core.vehicle_track import VehicleTrack

from ..core.stats import lowpass
from ..scenario import load_scenario
from ..simulation import run

SPEED = 300.0 / 3.6  # m/s, the seed's check speed
DT = 5.0e-4  # s, coupling step of the seed's simulations (2000 Hz)
# The seed's check case (Section 2.5). The car centre starts at X0, its front wheel 2 m
# before the first dip, so that the run starts from static equilibrium on smooth rail.
CHECK_DEPTH, CHECK_WAVELENGTH, CHECK_START, X0 = 0.5e-3, 10.0, 20.0, 7.75
# the harmonic irregularity of the coupled scenario seed-300-harmonic (seed Section 4.1)
STUDY_DEPTH, STUDY_WAVELENGTH = 10e-3, 15.0
CHECK_DISTANCE = {False: 300.0, True: 60.0}  # m run, full / quick
REST_DURATION = {False: 2.0, True: 1.5}  # s at 300 km/h on smooth track; averaged after 1 s
REST_SETTLE = 1.0  # s
# Random profiles: one generator period (20 longest wavelengths of the default band) long, so
# that the variance of one profile scatters by ~1 % about sigma^2 and the 5 % criterion is
# decided by the generator, not by the luck of a few long waves.
RANDOM_CLASSES = (1, 6)
RANDOM_SEEDS = {False: 50, True: 4}
RANDOM_LENGTH = 20 * 304.8  # m
QUICK_OVERRIDES = {"catenary.n_spans": 3, "simulation.end_position": 144.0,
                   "evaluation.first_span": 2, "evaluation.last_span": 2}
HARMONIC_WAVELENGTH = 15.0  # m, seed-300-harmonic (seed Section 4.1, Fig. 14)
# Welch segment of the car-body spectrum: 1 / 360 m^-1 bins are 4.2 % of 1/15 m^-1.
SPECTRUM_SEGMENT = 360.0  # m

STABLE_FRACTION = 0.999  # of VehicleTrack.stable_substep: just below, never above, by round-off
TOL = dict(force=0.005, hertz=0.01, frequency=0.03, discretisation=0.01, variance=0.05,
           peak=0.05)


def _verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


# --- workers (top level: they run in the pool) --------------------------------------------

def _largest_stable_substep(track) -> float:
    """Sub-step [s] just below the stability limit that VehicleTrack reports for ``track``."""
    probe = VehicleTrack(SEED_VEHICLE, track, FlatTrack(), SPEED, DT, X0, 0.0, substep=DT / 1e3)
    return STABLE_FRACTION * probe.stable_substep


def _check_case(job: dict) -> dict:
    """Worker: the seed's check case on the seed track with ``job['track']`` replaced fields;
    ``substep`` None = the largest stable one."""
    track = dataclasses.replace(SEED_TRACK, **job["track"])
    substep = job["substep"] or _largest_stable_substep(track)
    irr = HarmonicIrregularity(job.get("depth", CHECK_DEPTH),
                               job.get("wavelength", CHECK_WAVELENGTH), start=CHECK_START)
    n = round(job["distance"] / (SPEED * DT))
    F, zc, zw = np.empty((n, 4)), np.empty(n), np.empty(n)
    wall0 = time.perf_counter()
    vt = VehicleTrack(SEED_VEHICLE, track, irr, SPEED, DT, X0, 0.0, substep=substep)
    for k in range(n):
        vt.trial(vt.t + DT)
        vt.commit()
        F[k], zc[k], zw[k] = vt.wheel_rail_forces, vt.car_body_z, vt.wheel_z[0]
    wall = time.perf_counter() - wall0
    k, j = np.unravel_index(np.argmax(F), F.shape)
    x_peak = X0 + SPEED * DT * (k + 1) + SEED_VEHICLE.wheelset_offsets[j]
    out = dict(peak=float(F.max()), low=float(F.min()), n_modes=vt.track.n_modes,
               peak_wheel=int(j) + 1, peak_x=float(x_peak),
               window=vt.track.length, substep=vt.substep, limit=vt.stable_substep,
               wall=wall, sim=n * DT, steps=n)
    if job["series"]:
        out.update(t=DT * np.arange(1, n + 1), car_body_z=zc, wheel_z=zw)
    return out


def _random_profiles(job: dict) -> dict:
    """Worker: sample variances and the seed-averaged Welch spectrum of one class."""
    irrs = [RandomIrregularity(job["track_class"], length=RANDOM_LENGTH, seed=s)
            for s in job["seeds"]]
    first = irrs[0]
    dx = first.grid_spacing
    x = np.arange(math.ceil(first.ramp / dx), math.floor(first.length / dx) + 1) * dx
    variances = np.array([np.var(irr.profile(x)) for irr in irrs])
    check = welch_check(irrs)
    lo, hi = first.band
    return dict(track_class=job["track_class"], seeds=list(job["seeds"]), sigma2=first.variance(),
                variances=variances, phi=check.phi, estimate=check.estimate, target=check.target,
                band=(lo, hi), segment=4.0 * first.wavelength_range[1], ramp=first.ramp,
                coefficients=first.coefficients)


def _coupled(job: dict) -> dict:
    """Worker: one full scenario through the coupled simulation."""
    s = load_scenario(job["name"], job["overrides"])
    r = run(s)
    v = r.vehicle
    return dict(name=job["name"], stats=r.stats, failure=r.failure, run=r.run, x=r.x,
                car_body_z=v["car_body_z"], roof_z=v["roof_z"], speed=s.speed,
                dt=s.simulation.time_step, roof_damping=s.pantograph.dampings[-1],
                window=((s.evaluation.first_span - 1) * s.catenary.span_length,
                        s.evaluation.last_span * s.catenary.span_length),
                cutoff=s.evaluation.cutoff_hz)


# --- checks in the calling process --------------------------------------------------------

def _at_rest(quick: bool) -> list[str]:
    p = SEED_VEHICLE
    P0, hertz = p.static_wheel_load, p.hertz_constant * p.static_wheel_load ** (2.0 / 3.0)
    vt = VehicleTrack(p, SEED_TRACK, FlatTrack(), SPEED, DT, 100.0, 0.0)

    def compression():
        return vt.delta0 + vt.rail_z_under_wheels - vt.wheel_z  # smooth rail: r = 0

    F0, d0 = vt.wheel_rail_forces, compression()
    n, settle = round(REST_DURATION[quick] / DT), round(REST_SETTLE / DT)
    F, d = np.empty((n, 4)), np.empty((n, 4))
    for k in range(n):
        vt.trial(vt.t + DT)
        vt.commit()
        F[k], d[k] = vt.wheel_rail_forces, compression()
    Fm, dm = F[settle:].mean(axis=0), d[settle:].mean(axis=0)
    rows = []
    for label, f, c in (("t = 0", F0, d0),
                        (f"mean over {REST_SETTLE:g}-{REST_DURATION[quick]:g} s", Fm, dm)):
        ef, ec = np.max(np.abs(f / P0 - 1.0)), np.max(np.abs(c / hertz - 1.0))
        rows.append((label, f, c, ef, ec))
    swing = np.max(np.abs(F[settle:] / P0 - 1.0))
    L = ["### At rest on smooth track", "",
         f"Seed vehicle on the seed track, smooth rail, 300 km/h, coupling step {DT * 1e3:g} ms. "
         f"Static wheel load P0 = (Mc/8 + Mt/4 + Mw/2) g = {P0 / 1e3:.2f} kN; Hertz "
         f"compression G P0^(2/3) = {hertz * 1e6:.2f} µm (G = {p.hertz_constant:.4e} "
         f"m/N^(2/3)). The compression is read from the state, δ = δ0 + w(x_w) − Zw.", "",
         "| state | wheel-rail forces [kN] | worst relative deviation from P0 | compressions "
         "[µm] | worst relative deviation from G P0^(2/3) |", "|---|---|---|---|---|"]
    for label, f, c, ef, ec in rows:
        L.append(f"| {label} | {' / '.join(f'{v / 1e3:.3f}' for v in f)} | {ef:.1e} "
                 f"(≤ {TOL['force']:g}: {_verdict(ef <= TOL['force'])}) | "
                 f"{' / '.join(f'{v * 1e6:.2f}' for v in c)} | {ec:.1e} "
                 f"(≤ {TOL['hertz']:g}: {_verdict(ec <= TOL['hertz'])}) |")
    L += ["", f"After {REST_SETTLE:g} s the instantaneous force stays within ±{swing:.2%} of P0 "
          f"(sleeper passing at {SPEED / SEED_TRACK.sleeper_spacing:.0f} Hz).", ""]
    return L


def _frequencies() -> list[str]:
    p, v = SEED_VEHICLE, Vehicle(SEED_VEHICLE)
    body = slice(0, 6)  # Zc, bc, Zt1, bt1, Zt2, bt2: the wheelsets held fixed
    M, K = v.M[body, body], v.K[body, body]
    w2, modes = eigh(K, M)
    f = np.sqrt(w2) / (2.0 * np.pi)
    energy = modes**2 * np.diag(M)[:, None]  # kinetic-energy share of each DOF per mode
    dominant = np.argmax(energy, axis=0)
    Ks, Kp = p.secondary_stiffness, p.primary_stiffness
    lc, lt = p.bogie_centre_distance / 2.0, p.axle_distance / 2.0
    kb = 2.0 * Ks * 4.0 * Kp / (2.0 * Ks + 4.0 * Kp)
    estimate = {0: ("car-body bounce", "√(2 k_b / Mc)", math.sqrt(2.0 * kb / p.car_body_mass)),
                1: ("car-body pitch", "√(2 k_b lc² / Jc)",
                    math.sqrt(2.0 * kb * lc**2 / p.car_body_pitch_inertia)),
                2: ("bogie bounce", "√((2 Ks + 4 Kp) / Mt)",
                    math.sqrt((2.0 * Ks + 4.0 * Kp) / p.bogie_mass)),
                3: ("bogie pitch", "√(4 Kp lt² / Jt)",
                    math.sqrt(4.0 * Kp * lt**2 / p.bogie_pitch_inertia))}
    L = ["### Vehicle free vibration (wheelsets fixed)", "",
         "Eigenvalues of the vehicle's M, K with the wheelset rows and columns removed, against "
         "one-body estimates f = ω / 2π, ω as in the table, with k_b = 2 Ks · 4 Kp / (2 Ks + "
         "4 Kp) (the secondary and primary springs of one bogie in series) and lc, lt half the "
         "bogie-centre and axle distances; the bogie-bounce estimate holds the car body at "
         "rest. Each mode is named by the DOF with the largest share of its kinetic energy; "
         "the two bogies give an in-phase and an anti-phase mode of each kind.", "",
         "| mode | dominant DOF (energy share) | eigenvalue [Hz] | estimate ω | estimate [Hz] "
         "| difference | |", "|---|---|---|---|---|---|---|"]
    names = ("Zc", "βc", "Zt1", "βt1", "Zt2", "βt2")
    worst = 0.0
    for i in np.argsort(f):
        d = int(dominant[i])
        kind = {0: 0, 1: 1, 2: 2, 4: 2, 3: 3, 5: 3}[d]
        label, formula, omega = estimate[kind]
        fe = omega / (2.0 * np.pi)
        diff = f[i] / fe - 1.0
        worst = max(worst, abs(diff))
        share = energy[d, i] / energy[:, i].sum()
        L.append(f"| {label} | {names[d]} ({share:.0%}) | {f[i]:.3f} | {formula} | {fe:.3f} | "
                 f"{diff:+.2%} | {_verdict(abs(diff) <= TOL['frequency'])} |")
    L += ["", f"Largest difference {worst:.2%} (acceptance ≤ {TOL['frequency']:.0%}: "
          f"{_verdict(worst <= TOL['frequency'])}).", ""]
    return L


# --- sections from the pool's results -----------------------------------------------------

def _discretisation(cases: dict, quick: bool, depth: float = CHECK_DEPTH,
                    wavelength: float = CHECK_WAVELENGTH, title: str = "the seed's check case",
                    what: str = "seed Section 2.5") -> list[str]:
    base = cases["default"]
    L = [f"### Rail modes and window length on {title}", "",
         f"Vehicle-track alone ({what}): harmonic dips of {depth * 1e3:g} mm "
         f"depth and {wavelength:g} m wavelength from x = {CHECK_START:g} m, "
         f"300 km/h, {CHECK_DISTANCE[quick]:g} m ({base['steps']} coupling steps of "
         f"{DT * 1e3:g} ms). Twice the modes needs a shorter sub-step: it runs just below the "
         f"stability limit VehicleTrack reports for it ({STABLE_FRACTION:g} of it). Each "
         "coupling step holds ceil(dt / sub-step) equal sub-steps.", "",
         "| case | rail modes | window [m] | sub-step bound [µs] (limit) | peak force [kN] "
         "| change | lowest force [kN] | change |", "|---|---|---|---|---|---|---|---|"]
    worst = 0.0
    for key, label in (("default", "default"), ("modes", "2x modes (modes_per_sleeper 2)"),
                       ("window", "2x window (window_sleepers 160)")):
        c = cases[key]
        dp, dl = c["peak"] / base["peak"] - 1.0, c["low"] / base["low"] - 1.0
        if key != "default":
            worst = max(worst, abs(dp))
        L.append(f"| {label} | {c['n_modes']} | {c['window']:g} | {c['substep'] * 1e6:.1f} "
                 f"({c['limit'] * 1e6:.1f}) | {c['peak'] / 1e3:.3f} | {dp:+.3%} | "
                 f"{c['low'] / 1e3:.3f} | {dl:+.3%} |")
    L += ["", f"The peak is reached by wheel {base['peak_wheel']} at x = {base['peak_x']:.1f} m, "
          f"{base['peak_x'] - CHECK_START:.1f} m into the dips (default run). "
          f"Largest change of the peak force: {worst:.3%} (acceptance < "
          f"{TOL['discretisation']:.0%}: {_verdict(worst < TOL['discretisation'])}).", ""]
    return L


def _random(results: list[dict], img_dir: Path) -> list[str]:
    first = results[0]
    L = ["### Random irregularity", "",
         f"Profiles of {RANDOM_LENGTH:g} m (one period of the generator, 20 longest "
         f"wavelengths), coefficients '{first['coefficients']}' "
         f"({COEFFICIENTS[first['coefficients']].source}), band "
         f"{1 / first['band'][1]:.3f}-{1 / first['band'][0]:.1f} m. Sample variance (about the "
         f"sample mean) of the ramp-free part (after {first['ramp']:g} m) of each profile; "
         "σ² is the PSD integrated over the band. The two classes use disjoint seeds, so they "
         "are independent samples (profiles of one seed differ between classes only by the "
         "factor √A).", "",
         "| class | seeds | σ² [mm²] | mean sample variance [mm²] | ratio | scatter of one "
         "profile | |", "|---|---|---|---|---|---|---|"]
    ok_all = True
    for r in results:
        ratio = r["variances"].mean() / r["sigma2"]
        scatter = r["variances"].std() / r["sigma2"]
        ok = abs(ratio - 1.0) <= TOL["variance"]
        ok_all &= ok
        seeds = r["seeds"]
        L.append(f"| {r['track_class']} | {len(seeds)} ({seeds[0]}-{seeds[-1]}) | "
                 f"{r['sigma2'] * 1e6:.3f} | {r['variances'].mean() * 1e6:.3f} | {ratio:.4f} | "
                 f"{scatter:.2%} | {_verdict(ok)} |")
    L += ["", f"Acceptance: the mean within {TOL['variance']:.0%} of σ²: {_verdict(ok_all)}.", ""]
    parts = []
    for r in results:
        lo, hi = r["band"]
        inner = (r["phi"] >= 2.0 * lo) & (r["phi"] <= hi / 1.2)
        q = r["estimate"][inner] / r["target"][inner]
        parts.append(f"class {r['track_class']}: median {np.median(q):.3f}, 5-95 % "
                     f"{np.percentile(q, 5):.3f}-{np.percentile(q, 95):.3f}")
    L += [f"Welch spectra (Hann segments of {first['segment']:g} m, 50 % overlap, averaged over "
          "the seeds) against the target, ratio over the "
          f"frequencies inside [2/λmax, 1/(1.2 λmin)] (the window smears the band edges): "
          + "; ".join(parts) + ".", ""]
    _plot_random(results, img_dir / "vehicle_track_random_psd.png")
    L += ["![Random irregularity: Welch spectrum against the target]"
          "(docs/validation/vehicle_track_random_psd.png)", ""]
    return L


def _check_histories(c: dict, img_dir: Path) -> list[str]:
    t, zc, zw = c["t"], c["car_body_z"], c["wheel_z"]
    half = t >= 0.5 * t[-1]
    L = ["### The seed's vehicle-track check", "",
         f"Seed Section 2.5: 300 km/h, wavelength {CHECK_WAVELENGTH:g} m, depth "
         f"{CHECK_DEPTH * 1e3:g} mm; the default run of the table above ({t[-1]:.2f} s). The "
         "seed shows these histories only as a figure (Fig. 3), against Zhai's model; it gives "
         "no numbers, so there is no acceptance here.", "",
         f"- car-body displacement: peak-to-peak {np.ptp(zc) * 1e3:.4f} mm over the run, "
         f"{np.ptp(zc[half]) * 1e3:.4f} mm over its second half;",
         f"- first wheel's displacement: peak-to-peak {np.ptp(zw) * 1e3:.4f} mm over the run, "
         f"{np.ptp(zw[half]) * 1e3:.4f} mm over its second half.", "",
         "Both are displacements from the static position on a rigid smooth rail (the wheel's "
         f"includes the static rail deflection). Over the second half the car body sits "
         f"{(zc[0] - zc[half].mean()) * 1e3:.3f} mm below its start (the dips' mean is half "
         f"their depth, {CHECK_DEPTH / 2 * 1e3:g} mm); {CHECK_WAVELENGTH:g} m at 300 km/h is "
         f"{SPEED / CHECK_WAVELENGTH:.1f} Hz, far above the car body's bounce.", ""]
    _plot_histories(c, img_dir / "vehicle_track_check_case.png")
    L += ["![Seed check case: car-body and wheel displacement]"
          "(docs/validation/vehicle_track_check_case.png)", ""]
    return L


def _spectrum(r: dict, segment: float):
    """Welch spectrum over distance of the car-body displacement; (phi, P, segment used)."""
    dx = r["speed"] * r["dt"]
    n = min(round(segment / dx), r["car_body_z"].size)
    phi, P = signal.welch(r["car_body_z"], fs=1.0 / dx, nperseg=n)
    return phi, P, n * dx


def _peak(phi: np.ndarray, P: np.ndarray) -> tuple[float, float]:
    """Largest bin above phi = 0 and its Gaussian interpolation (a parabola through the log of
    the three bins around it, which locates a lone line to a small fraction of a bin under a
    Hann window)."""
    i = int(np.argmax(P[1:])) + 1
    if i + 1 >= P.size or np.any(P[i - 1:i + 2] <= 0.0):
        return phi[i], phi[i]
    a, b, c = np.log(P[i - 1:i + 2])
    return phi[i], phi[i] + 0.5 * (a - c) / (a - 2.0 * b + c) * (phi[1] - phi[0])


def _coupled_section(runs: dict, quick: bool, img_dir: Path) -> list[str]:
    smooth, harm = runs["seed-300"], runs["seed-300-harmonic"]
    L = ["### Coupled system: harmonic irregularity against smooth track", "",
         "Full runs of `seed-300` (smooth) and `seed-300-harmonic` (10 mm, 15 m; seed "
         "Section 4.1) through `contact_coupler.simulation.run`"
         + (", shortened by overrides to 3 spans of which the second is evaluated" if quick
            else "") + "."]
    for r in (smooth, harm):
        if r["failure"] is not None:
            L.append(f"`{r['name']}` stopped early: {r['failure']}.")
    L.append("")
    if smooth["stats"] is None or harm["stats"] is None:
        return L + ["No statistics: the σ check is NOT met (not computed).", ""]
    s0, s1 = smooth["stats"], harm["stats"]
    rise = s1["std_N"] / s0["std_N"] - 1.0
    L += ["| scenario | σ [N] | σ 0-5 Hz [N] | σ 5-20 Hz [N] | F_m [N] | steps | wall [s] |",
          "|---|---|---|---|---|---|---|"]
    for r in (smooth, harm):
        st = r["stats"]
        L.append(f"| `{r['name']}` | {st['std_N']:.2f} | {st['std_0_5Hz_N']:.2f} | "
                 f"{st['std_5_20Hz_N']:.2f} | {st['mean_N']:.2f} | {r['run']['steps']} | "
                 f"{r['run']['wall_s']:.0f} |")
    excitation = _roof_damper_force(harm)
    L += ["", f"σ of the contact force (20 Hz low-pass, evaluation window) changes by "
          f"{rise:+.2%} with the irregularity (acceptance: it rises: "
          f"{_verdict(s1['std_N'] > s0['std_N'])}). The pantograph feels the roof through its "
          f"lowest stage (C3 = {harm['roof_damping']:g} N s/m, K3 ≈ 0): C3 times σ of the "
          f"roof velocity in the window is {excitation:.2f} N, against σ = "
          f"{s0['std_N']:.2f} N of the smooth run.", ""]
    phi, P, seg = _spectrum(harm, SPECTRUM_SEGMENT)
    target = 1.0 / HARMONIC_WAVELENGTH
    bin_phi, fine = _peak(phi, P)
    res = (phi[1] - phi[0]) / target
    err = fine / target - 1.0
    waves = seg / HARMONIC_WAVELENGTH
    L += [f"Car-body displacement of `seed-300-harmonic` against distance x = v t "
          f"(Δx = {harm['speed'] * harm['dt'] * 1e3:.1f} mm, the whole record of "
          f"{harm['x'][-1] - harm['x'][0]:g} m): Welch, Hann segments of {seg:.1f} m "
          f"({SPECTRUM_SEGMENT:g} m asked), mean removed, so the bins are "
          f"{phi[1] - phi[0]:.5f} m^-1 apart, {res:.1%} of 1/15 m^-1 "
          + ("(finer than the 5 % asked)" if res < TOL["peak"] else
             "(coarser than the 5 % asked: the peak's position is NOT resolved to 5 %)")
          + f"; the segment holds {waves:.2f} wavelengths, so 1/15 m^-1 falls "
          + ("on a bin." if abs(waves - round(waves)) < 1e-6 else "between bins.")]
    L += [f"Peak: bin {bin_phi:.5f} m^-1, interpolated {fine:.5f} m^-1, against 1/15 = "
          f"{target:.5f} m^-1 (seed Fig. 14: 0.067 m^-1): {err:+.2%} (acceptance within "
          f"{TOL['peak']:.0%}: {_verdict(abs(err) <= TOL['peak'] and res < TOL['peak'])}).", ""]
    _plot_coupled(smooth, harm, img_dir / "vehicle_track_coupled_spectrum.png")
    L += ["![Coupled runs: car-body displacement and its spectrum over distance]"
          "(docs/validation/vehicle_track_coupled_spectrum.png)", ""]
    return L


def _roof_damper_force(r: dict) -> float:
    """C3 sigma(roof velocity) [N] in the evaluation window: the scale of the force the roof's
    motion puts through the pantograph's lowest stage."""
    fs = 1.0 / r["dt"]
    v = lowpass(np.gradient(r["roof_z"], r["dt"]), fs, r["cutoff"])
    inside = (r["x"] >= r["window"][0]) & (r["x"] <= r["window"][1])
    return r["roof_damping"] * float(v[inside].std())


# --- figures --------------------------------------------------------------------------------

def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plot_random(results: list[dict], path: Path) -> None:
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(results), figsize=(11, 4.2), squeeze=False)
    for ax, r in zip(axes[0], results):
        keep = (r["estimate"] > 0.0) & (r["target"] > 0.0)
        ax.loglog(r["phi"][keep], r["estimate"][keep], lw=0.8,
                  label=f"Welch, mean of {len(r['seeds'])} seeds")
        ax.loglog(r["phi"][keep], r["target"][keep], "k--", lw=1.0, label="target S(φ)")
        ax.set_title(f"class {r['track_class']} (Frýba)")
        ax.set_xlabel("spatial frequency φ [1/m]")
        ax.set_ylabel("PSD [m²/(1/m)]")
        ax.legend()
    _save(fig, path)


def _plot_histories(c: dict, path: Path) -> None:
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    axes[0].plot(c["t"], c["car_body_z"] * 1e3, lw=0.9)
    axes[0].set_ylabel("car-body Zc [mm]")
    axes[1].plot(c["t"], c["wheel_z"] * 1e3, lw=0.9)
    axes[1].set_ylabel("first wheel Zw1 [mm]")
    axes[1].set_xlabel("time t [s]")
    fig.suptitle(f"Seed check case: {CHECK_DEPTH * 1e3:g} mm, {CHECK_WAVELENGTH:g} m, 300 km/h")
    _save(fig, path)


def _plot_coupled(smooth: dict, harm: dict, path: Path) -> None:
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    for r in (smooth, harm):
        axes[0].plot(r["x"], r["car_body_z"] * 1e3, lw=0.9, label=r["name"])
        phi, P, _ = _spectrum(r, SPECTRUM_SEGMENT)
        keep = (phi > 0.0) & (P > 0.0)
        axes[1].semilogy(phi[keep], P[keep], lw=0.9, label=r["name"])
    axes[0].set_xlabel("pantograph position x = v t [m]")
    axes[0].set_ylabel("car-body Zc [mm]")
    axes[0].legend(ncol=2, loc="lower left", bbox_to_anchor=(0.0, 1.0), frameon=False)
    axes[1].axvline(1.0 / HARMONIC_WAVELENGTH, color="k", ls="--", lw=0.8,
                    label=rf"$1/{HARMONIC_WAVELENGTH:g}\ \mathrm{{m^{{-1}}}}$")
    axes[1].set_xlim(0.0, 0.3)
    axes[1].set_ylim(bottom=1e-12 * _spectrum(harm, SPECTRUM_SEGMENT)[1].max())
    axes[1].set_xlabel("spatial frequency [1/m]")
    axes[1].set_ylabel("PSD of Zc [m²/(1/m)]")
    axes[1].legend()
    _save(fig, path)


# --- entry point ----------------------------------------------------------------------------

def sections(img_dir: Path, quick: bool = False, workers: int = 2) -> list[str]:
    """Markdown lines of the vehicle-track checks; figures go to ``img_dir`` (module docstring)."""
    img_dir = Path(img_dir)
    t0 = time.perf_counter()
    distance = CHECK_DISTANCE[quick]
    overrides = QUICK_OVERRIDES if quick else {}
    n_seeds = RANDOM_SEEDS[quick]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        # the longest runs first, so that the pool's workers finish together
        coupled = {name: pool.submit(_coupled, dict(name=name, overrides=overrides))
                   for name in ("seed-300-harmonic", "seed-300")}
        check = {key: pool.submit(_check_case, dict(track=track, substep=substep,
                                                    distance=distance,
                                                    series=key == "default"))
                 for key, track, substep in (("modes", {"modes_per_sleeper": 2.0}, None),
                                             ("default", {}, 1e-4),
                                             ("window", {"window_sleepers": 160}, 1e-4))}
        study = {key: pool.submit(_check_case, dict(track=track, substep=substep,
                                                    distance=distance, series=False,
                                                    depth=STUDY_DEPTH,
                                                    wavelength=STUDY_WAVELENGTH))
                 for key, track, substep in (("modes", {"modes_per_sleeper": 2.0}, None),
                                             ("default", {}, 1e-4),
                                             ("window", {"window_sleepers": 160}, 1e-4))}
        random = [pool.submit(_random_profiles,
                              dict(track_class=c, seeds=range(i * n_seeds, (i + 1) * n_seeds)))
                  for i, c in enumerate(RANDOM_CLASSES)]
        rest, freq = _at_rest(quick), _frequencies()
        check = {k: f.result() for k, f in check.items()}
        study = {k: f.result() for k, f in study.items()}
        random = [f.result() for f in random]
        coupled = {k: f.result() for k, f in coupled.items()}

    base = check["default"]
    L = ["## Vehicle and track", "",
         f"Seed vehicle (Table 2) on the seed's ballasted track (Table 3); "
         f"{len(check) + len(study)} "
         f"vehicle-track runs, {len(RANDOM_CLASSES) * n_seeds} random profiles and "
         f"{len(coupled)} coupled runs on {workers} worker(s), "
         f"{time.perf_counter() - t0:.0f} s in all"
         + (" (quick mode: short runs, few seeds)." if quick else "."), ""]
    L += rest + freq + _discretisation(check, quick)
    L += _discretisation(study, quick, STUDY_DEPTH, STUDY_WAVELENGTH,
                         "the harmonic study case", "the irregularity of seed-300-harmonic")
    L += _random(random, img_dir)
    L += _check_histories(base, img_dir) + _coupled_section(coupled, quick, img_dir)
    wall, sim = base["wall"], base["sim"]
    L += ["### Timing", "",
          f"The default vehicle-track run of the check case ({sim:.2f} s simulated, "
          f"{base['steps']} coupling steps, sub-step ≤ {base['substep'] * 1e6:.0f} µs, "
          f"construction included) took {wall:.2f} s wall: {wall / sim:.3f} s per simulated "
          f"second, real-time factor {sim / wall:.2f} (one pool worker, up to {workers} "
          "running at once).", ""]
    return L
