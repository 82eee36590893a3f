"""``railcat validate``: run the reference cases and write VALIDATION.md (generated, never typed).

Sections: element and shape-finding checks against exact solutions; EN 50318:2002 (16
statistics against their acceptance ranges); the 55 m benchmark-like case against the seed's
Table 1 ranges; the seed's line; mesh and time-step convergence; the sensitivity of every value
that was chosen where the sources are silent; the vehicle and track; the random-irregularity
spectra; the ROS 2 graph against the in-process run. Every number in the report is computed by
this module in the run that writes it. Runs go to a pool of worker processes (``--workers``).

Exit status: 0 when every statistic of the EN 50318:2002 reference case (the acceptance) is
inside its range, 1 (``EXIT_OUTSIDE``) when one is outside or not computed; the report is
written either way and its Verdict section lists them. The 55 m case's EN 50318:2018 ranges
are informational (the model behind them could not be confirmed, several are outside today):
listed in the Verdict, never part of the exit status. ``--quick`` applies the same rule to its
3-span numbers, which are not a validation and are mostly outside.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from . import REFERENCE_COMMIT

EXIT_OUTSIDE = 1  # a statistic of the acceptance case is outside its range

REPO = next((p for p in Path(__file__).resolve().parents if (p / "Makefile").exists()),
            Path.cwd())

# EN 50318:2002 acceptance ranges and WANG2016's published FE results (reference/en50318_2002.yaml)
EN2002_RANGES = {
    250: dict(mean_N=(110, 120), std_N=(26, 31), stat_max_N=(190, 210), stat_min_N=(20, 40),
              max_N=(175, 210), min_N=(50, 75), uplift_at_support_mm=(48, 55),
              contact_loss_pct=(0, 0)),
    300: dict(mean_N=(110, 120), std_N=(32, 40), stat_max_N=(210, 230), stat_min_N=(-5, 20),
              max_N=(190, 225), min_N=(30, 55), uplift_at_support_mm=(55, 65),
              contact_loss_pct=(0, 0)),
}
EN2002_WANG = {
    250: dict(mean_N=118.2, std_N=27.6, stat_max_N=201.1, stat_min_N=35.5, max_N=193.7,
              min_N=70.3, uplift_at_support_mm=52.2),
    300: dict(mean_N=118.7, std_N=32.8, stat_max_N=213.2, stat_min_N=19.2, max_N=195.4,
              min_N=54.7, uplift_at_support_mm=59.7),
}
# the scenarios that are the EN 50318:2002 reference case at each speed of EN2002_RANGES
EN2002_SCENARIOS = {f"en50318-2002-{v}": v for v in EN2002_RANGES}


def acceptance_ranges(scenario_name: str) -> dict | None:
    """The EN 50318:2002 acceptance ranges {statistic: (lo, hi)} of a reference scenario, or
    None for a scenario that is not one."""
    v = EN2002_SCENARIOS.get(scenario_name)
    return None if v is None else EN2002_RANGES[v]


# EN 50318:2018 ranges for pantograph 1 and the seed's own results (seed Table 1)
EN2018_RANGES = {
    275: dict(mean_N=(141.5, 146.5), std_N=(31.9, 34.8), std_0_5Hz_N=(26.4, 28.9),
              std_5_20Hz_N=(16.2, 22.4), max_N=(211.9, 244), min_N=(71, 86)),
    320: dict(mean_N=(166.5, 171.5), std_N=(49.5, 62.9), std_0_5Hz_N=(38.7, 44.4),
              std_5_20Hz_N=(29.0, 46.2), max_N=(295, 343), min_N=(55, 82)),
}
EN2018_SEED = {
    275: dict(mean_N=143.1, std_N=33.3, std_0_5Hz_N=27.2, std_5_20Hz_N=19.3, max_N=222.9,
              min_N=85.8),
    320: dict(mean_N=169.4, std_N=53.7, std_0_5Hz_N=40.1, std_5_20Hz_N=35.7, max_N=295.0,
              min_N=60.0),
}
LABELS = dict(mean_N="F_m [N]", std_N="σ [N]", std_0_5Hz_N="σ 0-5 Hz [N]",
              std_5_20Hz_N="σ 5-20 Hz [N]", stat_max_N="F_m + 3σ [N]",
              stat_min_N="F_m - 3σ [N]", max_N="actual max [N]", min_N="actual min [N]",
              uplift_at_support_mm="uplift at support [mm]", contact_loss_pct="contact loss [%]")

# Sensitivity of the chosen inputs of the EN 50318:2002 case: (label, overrides, why)
SENSITIVITY = [
    ("contact-wire and messenger EA x 0.75", {"catenary.contact_wire.EA": 1.35e7,
                                               "catenary.messenger.EA": 0.9e7},
     "EA is not given; -25 % covers smaller sections and stranding"),
    ("dropper and clamp masses as the 55 m line", {"catenary.droppers.mass_per_length": 0.117,
                                                   "catenary.droppers.clamp_mass_messenger": 0.195,
                                                   "catenary.droppers.clamp_mass_contact_wire": 0.165},
     "dropper mass not given (0 chosen)"),
    ("steady-arm mass 0 kg", {"catenary.steady_arm.mass": 0.0}, "1 kg chosen"),
    ("steady-arm mass 2 kg", {"catenary.steady_arm.mass": 2.0}, "1 kg chosen"),
    ("encumbrance 1.0 m", {"catenary.encumbrance": 1.0}, "1.2 m chosen"),
    ("encumbrance 1.6 m", {"catenary.encumbrance": 1.6}, "1.2 m chosen"),
    ("stagger 0 m", {"catenary.stagger": 0.0}, "0.2 m chosen"),
    ("stagger 0.3 m", {"catenary.stagger": 0.3}, "0.2 m chosen"),
    ("lateral DOFs free", {"catenary.lateral_dofs": "free"},
     "held chosen: the vertical model"),
    ("pre-sag 0.5 per mille of span (30 mm)", {"catenary.presag_max": 0.03}, "0 chosen"),
    ("no structural damping", {"catenary.damping.rayleigh_alpha": 0.0,
                               "catenary.damping.rayleigh_beta": 0.0}, "ζ = 0.5 % (low)"),
    ("damping x 2", {"catenary.damping.rayleigh_alpha": 0.1196,
                     "catenary.damping.rayleigh_beta": 1.516e-4}, "ζ = 0.5 % (low)"),
    ("contact stiffness 100 kN/m", {"contact.stiffness": 1.0e5}, "50 kN/m chosen"),
    ("static uplift 115 N", {"pantograph.static_uplift": 115.0}, "120 N chosen"),
    ("evaluation over spans 4-7", {"evaluation.first_span": 4, "evaluation.last_span": 7},
     "central spans 5-6 chosen"),
]

# The chosen pantograph data of the 55 m case: (label, overrides)
BENCHMARK_PANTOGRAPH = [
    ("head = the 6 kg mass (masses head first as listed)",
     {"pantograph.masses": [6.0, 9.0, 7.5]}),
    ("no damping (the source's UI default 0, 0, 0)", {"pantograph.dampings": [0.0, 0.0, 0.0]}),
]

CONVERGENCE = [
    ("base (0.25 m / 0.25 m, 2000 Hz)", {}),
    ("elements halved (0.125 m / 0.125 m)", {"catenary.contact_wire.element_length": 0.125,
                                             "catenary.messenger.element_length": 0.125}),
    ("time step halved (4000 Hz)", {"simulation.time_step": 2.5e-4}),
    ("both halved", {"catenary.contact_wire.element_length": 0.125,
                     "catenary.messenger.element_length": 0.125,
                     "simulation.time_step": 2.5e-4}),
]
# shown for information, not part of the acceptance: why the messenger needs 0.25 m too
COARSER = [("messenger 0.5 m (not converged)", {"catenary.messenger.element_length": 0.5})]

def _quick(name: str) -> dict:
    """Overrides that cut a line to three spans, evaluated on the middle one."""
    from contact_coupler.scenario import load_scenario
    L = load_scenario(name).catenary.span_length
    return {"catenary.n_spans": 3, "simulation.end_position": 3 * L, "evaluation.first_span": 2,
            "evaluation.last_span": 2}


def _case(job):
    """Worker: run one scenario with overrides; return the statistics and what the plots need."""
    name, overrides, keep_series = job
    from contact_coupler.core.stats import lowpass
    from contact_coupler.scenario import load_scenario
    from contact_coupler.simulation import run

    s = load_scenario(name, overrides)
    r = run(s)
    out = dict(name=name, overrides=overrides, stats=r.stats, run=r.run, failure=r.failure,
               warnings=r.warnings)
    L = s.catenary.span_length
    inside = (r.x >= (s.evaluation.first_span - 1) * L) & (r.x <= s.evaluation.last_span * L)
    if inside.any():
        # mean rise of the pantograph head over the window above its static height: the
        # lowest pantograph spring pulls back with k_last times it, lowering the mean force
        out["head_rise_m"] = float(r.z_head[inside].mean() - r.z_head[0])
        out["k_last"] = s.pantograph.stiffnesses[-1]
        out["static_force_N"] = (s.pantograph.static_uplift
                                 + s.pantograph.aero_force(s.simulation.speed_kmh))
    if keep_series:
        fs = 1.0 / s.simulation.time_step
        step = max(1, int(round(fs / 200.0)))  # 200 Hz is plenty for a figure
        out["x"] = r.x[::step].tolist()
        out["fc"] = lowpass(r.contact_force, fs, s.evaluation.cutoff_hz)[::step].tolist()
        out["window"] = [(s.evaluation.first_span - 1) * s.catenary.span_length,
                         s.evaluation.last_span * s.catenary.span_length]
    return out


def _element_checks() -> list[str]:
    """Cable element vs an independent integration of the elastic catenary; tangent vs finite
    differences; shape finding of every built-in line."""
    from scipy.integrate import solve_ivp

    from catenary_sim.core import cable
    from catenary_sim.core.model import Catenary
    from contact_coupler.scenario import list_scenarios, load_scenario

    lines = ["| case | L0 [m] | H [N] | max relative error of (lx, lz) |", "|---|---|---|---|"]
    worst = 0.0
    for label, L0, H, V, w, EA in (("contact-wire element", 0.25, 2.0e4, 1.65, 13.24, 1.8e7),
                                   ("whole 60 m span", 60.0, 2.0e4, 397.0, 13.24, 1.8e7),
                                   ("slack, deep sag", 30.0, 50.0, 200.0, 10.0, 1.0e6),
                                   ("steep", 10.0, 100.0, 2000.0, 10.0, 1.0e7)):
        def rhs(s, y):
            Vs = w * s - V  # vertical internal force along the cable (node I applies V upward)
            T = np.hypot(H, Vs)
            return [H / T * (1 + T / EA), Vs / T * (1 + T / EA)]
        sol = solve_ivp(rhs, (0.0, L0), [0.0, 0.0], rtol=1e-13, atol=1e-15, method="DOP853")
        exact = sol.y[:, -1]
        got = cable.offsets(np.array([[-H, 0.0, V]]), np.array([L0]), np.array([w]),
                            np.array([EA]))[0, [0, 2]]
        err = float(np.max(np.abs(got - exact) / np.max(np.abs(exact))))
        worst = max(worst, err)
        lines.append(f"| {label} | {L0:g} | {H:g} | {err:.1e} |")
    lines.append(f"\nWorst: {worst:.1e} (acceptance ≤ 1e-8: "
                 f"{'met' if worst <= 1e-8 else 'NOT met'}).\n")
    F = np.array([[-2.0e4, 150.0, 1.65]])
    args = (np.array([0.25]), np.array([13.24]), np.array([1.8e7]))
    _, G, _ = cable.flexibility(F, *args)
    fd = np.zeros((3, 3))
    for j in range(3):
        h = 1e-4 * max(1.0, abs(F[0, j]))
        e = np.zeros(3)
        e[j] = h
        fd[:, j] = (cable.offsets(F + e, *args)[0] - cable.offsets(F - e, *args)[0]) / (2 * h)
    terr = float(np.max(np.abs(G[0] - fd)) / np.max(np.abs(G[0])))
    lines.append(f"Flexibility dl/dF vs central finite differences: relative error {terr:.1e} "
                 f"(acceptance ≤ 1e-6: {'met' if terr <= 1e-6 else 'NOT met'}).\n")
    lines += ["Shape finding, then a full Newton static solve of the discrete line started from "
              "the design geometry pushed up by a smooth 5 cm wave:\n",
              "| line | contact-wire height error at droppers [mm] | max tension deviation [%] "
              "| min dropper force [N] | static residual [N] |", "|---|---|---|---|---|"]
    seen = set()
    for name, _ in list_scenarios():
        p = load_scenario(name).catenary
        key = (p.span_length, p.contact_wire.tension, p.presag)
        if key in seen:
            continue
        seen.add(key)
        c = Catenary(p, 5e-4)
        x0 = c.x.copy().reshape(-1, 3)
        x0[:, 2] += 0.05 * np.sin(np.pi * x0[:, 0] / p.line_length)
        c.static_solve(x0.ravel())
        X = c.x.reshape(-1, 3)
        m = c.mesh
        xd = X[m.drop_bot, 0]
        sag = np.interp(xd % p.span_length, p.droppers.positions, p.presag)
        zerr = np.max(np.abs(X[m.drop_bot, 2] - (p.contact_wire_height - sag))) * 1e3
        Fh = np.hypot(c._F_el[:, 0], c._F_el[:, 1])
        T = np.where(m.cable_wire == 0, p.contact_wire.tension, p.messenger.tension)
        terr = np.max(np.abs(Fh / T - 1.0)) * 100
        lines.append(f"| {name.rsplit('-', 1)[0]} | {zerr:.2e} | {terr:.2e} | "
                     f"{c.internal_forces(c.x)[2].min():.1f} | "
                     f"{c.static_residual():.1e} |")
    lines.append("\nAcceptance: height within 1 mm, tensions within 0.5 %.")
    return lines


def in_range(value, rng) -> bool:
    """``value`` within the range ``(lo, hi)``, round-off forgiven; None (not computed) is not."""
    lo, hi = rng
    return value is not None and lo - 1e-9 <= value <= hi + 1e-9


def outside_ranges(res: dict, case: str, ranges: dict) -> list[str]:
    """Every statistic of ``case`` outside its range, one line each (scenario, statistic, value,
    range); ``res[(case, speed)]`` holds a run's ``name`` and ``stats`` (None when the run
    computed none), ``ranges`` maps speed -> {statistic: (lo, hi)}."""
    out = []
    for v, rngs in ranges.items():
        r = res[(case, v)]
        stats = r["stats"] or {}
        for key, rng in rngs.items():
            value = stats.get(key)
            if not in_range(value, rng):
                shown = "not computed" if value is None else f"{value:.4g}"
                out.append(f"{r['name']}: {LABELS[key]} {shown}, range {rng[0]:g} – {rng[1]:g}")
    return out


def _verdict(failures: list[str], informational: list[str]) -> list[str]:
    """The Verdict section: what decides the exit status, and what is known and informational."""
    L = ["## Verdict", ""]
    if failures:
        L += [f"**NOT met: {len(failures)} statistics of the EN 50318:2002 reference case "
              "outside their acceptance ranges** (section 2; `railcat validate` exits with "
              f"status {EXIT_OUTSIDE}):", ""] + [f"- {f}" for f in failures]
    else:
        L += ["**Met: every statistic of the EN 50318:2002 reference case inside its acceptance "
              "range** (section 2; `railcat validate` exits with status 0)."]
    L += ["", f"Informational, not part of the exit status: {len(informational)} numbers of the "
          "55 m benchmark-like case outside the EN 50318:2018 ranges of seed Table 1 (section 3: "
          "the model behind these ranges could not be confirmed; the pantograph's damping and "
          "mass ordering are chosen).", ""]
    if informational:
        L += [f"- {f}" for f in informational] + [""]
    return L


def _row(key, rng, ours, other=None):
    lo, hi = rng
    inside = in_range(ours, rng)
    o = "—" if ours is None else f"{ours:.1f}"
    cells = [LABELS[key], f"{lo:g} – {hi:g}", o]
    if other is not None:
        cells.append("—" if other.get(key) is None else f"{other[key]:.1f}")
    cells.append("inside" if inside else "**OUTSIDE**")
    return "| " + " | ".join(cells) + " |", inside


def _range_tables(res, case, ranges, other, other_label, what) -> list[str]:
    """One table per speed of our statistics beside their acceptance ranges and another
    model's results, and the count of those inside."""
    L, n_in, n_all = [], 0, 0
    for v, rngs in ranges.items():
        r = res[(case, v)]
        L += [f"### {v} km/h", "", f"| statistic | range | railcat | {other_label} | |",
              "|---|---|---|---|---|"]
        for key, rng in rngs.items():
            row, ok = _row(key, rng, None if r["stats"] is None else r["stats"][key], other[v])
            L.append(row)
            n_in += ok
            n_all += 1
        L += ["", f"Run: {r['run']['steps']} steps, {r['run']['wall_s']:.0f} s wall, "
              f"speed ratio v/c = {r['run']['speed_ratio']:.3f}.", ""]
    return L + [f"**{n_in} of {n_all} {what} inside their ranges.**", ""]


def _same_answers(res) -> list[str]:
    """Section 2's statistics beside those of the code before the compiled time step (the
    ``results.json`` that ``railcat validate`` wrote at ``REFERENCE_COMMIT``, from git)."""
    try:
        old = json.loads(subprocess.run(
            ["git", "-C", str(REPO), "show", f"{REFERENCE_COMMIT}:docs/validation/results.json"],
            capture_output=True, text=True, timeout=60, check=True).stdout)
    except (OSError, subprocess.SubprocessError, ValueError) as e:
        return [f"The results of commit {REFERENCE_COMMIT} could not be read from git "
                f"({type(e).__name__}): no comparison with the code before the compiled time "
                "step.", ""]
    L = ["### The same answers as before the compiled time step", "",
         f"Section 2's statistics against those that `railcat validate` computed at commit "
         f"`{REFERENCE_COMMIT}` (the code before the compiled time step, with the lateral "
         "DOFs solved), read from that commit's `docs/validation/results.json`. Allowed: 0.5 % "
         "or 0.3 N (0.3 mm for the uplift), whichever is larger.", "",
         "| case | statistic | before | now | difference | within |", "|---|---|---|---|---|---|"]
    worst = 0
    for v in (250, 300):
        before, now = old[f"en:{v}"]["stats"], res[("en", v)]["stats"]
        for k in EN2002_RANGES[v]:
            d = now[k] - before[k]
            ok = abs(d) <= max(0.005 * abs(before[k]), 0.3)
            worst += not ok
            L.append(f"| {v} km/h | {LABELS[k]} | {before[k]:.2f} | {now[k]:.2f} | {d:+.3f} "
                     f"| {'yes' if ok else '**no**'} |")
    L += ["", f"**{'Every statistic within its tolerance' if worst == 0 else f'{worst} outside'}"
          ".**", ""]
    return L


def _figure(results, path: Path, title: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 1, figsize=(10, 3.0 * len(results)), squeeze=False)
    for ax, (label, r) in zip(axes[:, 0], results):
        ax.plot(r["x"], r["fc"], lw=0.8)
        ax.axvspan(*r["window"], color="0.9", zorder=0, label="evaluation window")
        ax.set_title(label)
        ax.set_ylabel("contact force (20 Hz) [N]")
        ax.legend(loc="upper right")
    axes[-1, 0].set_xlabel("position x [m]")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def irregularity_spectra() -> list[str]:
    """The section "Random-irregularity spectra": sigma of every coefficient set per track class
    beside the FRA class spectrum, and which built-in scenarios use which set (computed here)."""
    from vehicle_track_sim.core.irregularity import (COEFFICIENTS, DEFAULT_BAND, FRA_K,
                                                     FRA_OMEGA_C, PHI1, band_sigma, fra_sigma)
    from ..scenario import list_scenarios, load_scenario

    users = {name: [] for name in COEFFICIENTS}
    for scenario, _ in list_scenarios():
        vt = load_scenario(scenario).vehicle_track
        base = getattr(vt.irregularity, "base", None) if vt is not None else None
        if base is not None and hasattr(base, "coefficients"):
            users[base.coefficients].append(f"`{scenario}`")
    classes = range(1, 7)
    fra = [fra_sigma(c, DEFAULT_BAND) for c in classes]
    L = ["## Random-irregularity spectra (seed Table 4)", "",
         "σ [mm] of the rail-top profile, the square root of each coefficient set's PSD "
         "S(φ) = A φ_n² (φ² + φ1²) / (φ⁴ (φ² + φ2²)) integrated over "
         f"{DEFAULT_BAND[0]:g}-{DEFAULT_BAND[1]:g} m, for track classes 1 (worst) to 6 (best); "
         "the FRA row is the class spectrum k A_v Ω_c² / (Ω² (Ω² + Ω_c²)) in its metric reading, "
         "whose A_v are quoted, not checked against a source (indicative only). The sets differ "
         "only in level: the numerator corner scales the spectrum, its shape is the same "
         "(module docstring of `vehicle_track_sim/core/irregularity.py`).", "",
         "| set | what | A [m], class 1 .. 6 | φ_n | "
         + " | ".join(f"class {c}" for c in classes) + " | σ / σ_FRA | used by |",
         "|---|---|---|---|" + "---|" * 6 + "---|---|"]
    for name, cs in COEFFICIENTS.items():
        sig = [band_sigma(name, c, DEFAULT_BAND) for c in classes]
        ratio = [s / f for s, f in zip(sig, fra)]
        L.append(f"| `{name}` | {cs.source} | {cs.amplitudes[0]:.4g} .. "
                 f"{cs.amplitudes[-1]:.3g} | {'φ1' if cs.numerator == PHI1 else 'φ2'} | "
                 + " | ".join(f"{1e3 * s:.1f}" for s in sig)
                 + f" | {min(ratio):.2f} – {max(ratio):.2f} | {', '.join(users[name]) or '–'} |")
    L += [f"| FRA | comparison only: k = {FRA_K:g}, Ω_c = {FRA_OMEGA_C:g} rad/m | – | – | "
          + " | ".join(f"{1e3 * f:.1f}" for f in fra) + " | 1 | – |", ""]
    return L


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                              capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="railcat validate", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "VALIDATION.md")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--quick", action="store_true",
                    help="3-span lines and no studies: checks the report machinery only")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()

    jobs = {}
    for key, name, series in ((("en", 250), "en50318-2002-250", True),
                              (("en", 300), "en50318-2002-300", True),
                              (("bm", 275), "benchmark55-275", True),
                              (("bm", 320), "benchmark55-320", True),
                              (("seed", 300), "seed-pc-300", False),
                              (("seed", 350), "seed-pc-350", False)):
        jobs[key] = (name, _quick(name) if a.quick else {}, series)
    if not a.quick:
        for v in (275, 320):
            for label, ov in BENCHMARK_PANTOGRAPH:
                jobs[("bmpan", v, label)] = (f"benchmark55-{v}", ov, False)
        for label, ov in CONVERGENCE[1:] + COARSER:
            jobs[("conv", label)] = ("en50318-2002-300", ov, False)
        for label, ov, _ in SENSITIVITY:
            jobs[("sens", label)] = ("en50318-2002-300", ov, False)
    print(f"railcat validate: {len(jobs)} runs on {a.workers} worker(s)", file=sys.stderr)
    pool = ProcessPoolExecutor(max_workers=a.workers)
    futures, res = {}, {}
    try:
        futures = {k: pool.submit(_case, j) for k, j in jobs.items()}
        for k, f in futures.items():
            res[k] = f.result()
            print(f"  done: {' '.join(map(str, k))} ({time.perf_counter() - t0:.0f} s)",
                  file=sys.stderr)
    except BaseException:
        # Ctrl-C, SIGTERM or a failed case: stop now, not after every queued case (minutes);
        # the report is written at the end only, so the one on disk stays whole
        for f in futures.values():
            f.cancel()
        for process in list((pool._processes or {}).values()):  # no public accessor
            process.kill()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)

    img = a.out.parent / "docs" / "validation"
    L = [f"# Validation", "",
         f"Generated by `railcat validate{' --quick' if a.quick else ''}` on "
         f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC from commit "
         f"`{_git_commit()}` ({platform.python_version()}, numpy {np.__version__}); "
         f"{len(jobs)} runs in {time.perf_counter() - t0:.0f} s. Do not edit: re-run "
         "`make validate`.", ""]
    if a.quick:
        L += ["**Quick mode**: 3-span lines, no convergence or sensitivity study. These numbers "
              "are NOT a validation.", ""]
    failures = outside_ranges(res, "en", EN2002_RANGES)
    L += _verdict(failures, outside_ranges(res, "bm", EN2018_RANGES))
    L += ["## 1. Cable element and shape finding", ""] + _element_checks() + [""]

    L += ["## 2. EN 50318:2002 reference case", "",
          "Scenarios `en50318-2002-250` and `en50318-2002-300` (values and their sources in the "
          "scenario files). Statistics of the 20 Hz low-passed contact force over the two "
          "central spans; uplift is the largest steady-arm uplift in that window. "
          "WANG2016 is a published FE result for comparison.", ""]
    L += _range_tables(res, "en", EN2002_RANGES, EN2002_WANG, "WANG2016", "statistics")
    _figure([(f"en50318-2002-{v}", res[("en", v)]) for v in (250, 300)],
            img / "en50318_2002.png", "EN 50318:2002 reference case")
    L += [f"![EN 50318:2002 contact force](docs/validation/en50318_2002.png)", ""]
    if not a.quick:
        L += _same_answers(res)

    L += ["## 3. 55 m benchmark-like case, pantograph 1 (EN 50318:2018 ranges of seed Table 1)",
          "", "The model behind these ranges could not be confirmed (reference marked low); the "
          "pantograph's damping and the ordering of its masses are chosen (see the scenario "
          "files).", ""]
    L += _range_tables(res, "bm", EN2018_RANGES, EN2018_SEED, "seed's model", "numbers")
    L += ["Where the mean force falls short: the pantograph's lowest spring (to the roof) pulls "
          "back with k·Δ, Δ being the mean rise of the head over the window above its static "
          "height, so the mean force is the static force minus k·Δ:", "",
          "| case | static + aerodynamic force [N] | k [N/m] | Δ [mm] | predicted F_m [N] | "
          "F_m [N] |", "|---|---|---|---|---|---|"]
    for key, name in ((("en", 250), "en50318-2002-250"), (("en", 300), "en50318-2002-300"),
                      (("bm", 275), "benchmark55-275"), (("bm", 320), "benchmark55-320")):
        r = res[key]
        if "head_rise_m" in r and r["stats"]:
            L.append(f"| {name} | {r['static_force_N']:.1f} | {r['k_last']:g} | "
                     f"{1e3 * r['head_rise_m']:.1f} | "
                     f"{r['static_force_N'] - r['k_last'] * r['head_rise_m']:.1f} | "
                     f"{r['stats']['mean_N']:.1f} |")
    if not a.quick:
        keys = ("mean_N", "std_N", "std_0_5Hz_N", "std_5_20Hz_N", "max_N", "min_N")
        L += ["", "How much the chosen pantograph data move the result (numbers inside their "
              "ranges in brackets):", "",
              "| pantograph | speed | " + " | ".join(LABELS[k] for k in keys) + " |",
              "|---|---|" + "---|" * len(keys)]
        for label, ov in [("as in the scenario", None)] + BENCHMARK_PANTOGRAPH:
            for v in (275, 320):
                st = (res[("bm", v)] if ov is None else res[("bmpan", v, label)])["stats"]
                rng = EN2018_RANGES[v]
                cells = [f"[{st[k]:.1f}]" if rng[k][0] <= st[k] <= rng[k][1] else f"{st[k]:.1f}"
                         for k in keys]
                L.append(f"| {label} | {v} | " + " | ".join(cells) + " |")
    L += ["", "The EN 50318:2018 ranges centre on the EN 50367 target F_m = 0.00097 v² + 70 N, "
          "which the scenario applies as the static force at the design height; a reference model "
          "that applies it at the mean working height would not lose k·Δ. The spread (σ and its "
          "bands) depends on the pantograph's damping and mass ordering, both chosen (see the "
          "scenario files), and on a line whose attribution is unverified.", ""]
    _figure([(f"benchmark55-{v}", res[("bm", v)]) for v in (275, 320)],
            img / "benchmark55.png", "55 m benchmark-like case, pantograph 1")
    L += ["![55 m case contact force](docs/validation/benchmark55.png)", ""]

    L += ["## 4. The seed's line with the DSA380 on a fixed roof", "",
          "No acceptance range exists for this case; the numbers are for the studies that "
          "follow.", "", "| speed | " + " | ".join(LABELS[k] for k in
                                                   ("mean_N", "std_N", "max_N", "min_N",
                                                    "contact_loss_pct")) + " |",
          "|---|---|---|---|---|---|"]
    for v in (300, 350):
        st = res[("seed", v)]["stats"] or {}
        L.append(f"| {v} km/h | " + " | ".join(
            f"{st.get(k, float('nan')):.1f}" for k in ("mean_N", "std_N", "max_N", "min_N",
                                                       "contact_loss_pct")) + " |")
    L.append("")

    if not a.quick:
        base = res[("en", 300)]["stats"]
        L += ["## 5. Convergence (en50318-2002-300)", "",
              "| discretisation | σ [N] | change of σ | F_m [N] | actual max [N] | "
              "uplift [mm] | ms/step |", "|---|---|---|---|---|---|---|"]
        worst = 0.0
        for label, ov in CONVERGENCE:
            r = res[("conv", label)] if ov else res[("en", 300)]
            st = r["stats"]
            d = (st["std_N"] / base["std_N"] - 1.0) * 100
            worst = max(worst, abs(d))
            L.append(f"| {label} | {st['std_N']:.2f} | {d:+.2f} % | {st['mean_N']:.2f} | "
                     f"{st['max_N']:.1f} | {st['uplift_at_support_mm']:.1f} | "
                     f"{r['run']['ms_per_step']:.1f} |")
        for label, _ in COARSER:
            st = res[("conv", label)]["stats"]
            d = (st["std_N"] / base["std_N"] - 1.0) * 100
            L.append(f"| *{label}* | {st['std_N']:.2f} | {d:+.2f} % | {st['mean_N']:.2f} | "
                     f"{st['max_N']:.1f} | {st['uplift_at_support_mm']:.1f} | "
                     f"{res[('conv', label)]['run']['ms_per_step']:.1f} |")
        L += ["", f"Largest change of σ on halving: {worst:.2f} % (acceptance < 1 %: "
              f"{'met' if worst < 1 else 'NOT met'}). The messenger needs the contact wire's "
              "0.25 m: at 0.5 m (last row) σ is off by the amount shown, so every scenario uses "
              "0.25 m for both wires.", ""]
        L += ["## 6. Sensitivity to the chosen inputs (en50318-2002-300)", "",
              "Each row changes one value that the sources do not give; the columns are the "
              "changes against the base run; the last column says whether all eight "
              "statistics stay inside the EN 50318:2002 ranges.", "",
              "| change | why | ΔF_m | Δσ | Δ(F_m+3σ) | Δ(F_m-3σ) | Δmax | Δmin | Δuplift [mm] "
              "| all inside |", "|---|---|---|---|---|---|---|---|---|---|"]
        for label, _, why in SENSITIVITY:
            st = res[("sens", label)]["stats"]
            ds = [st[k] - base[k] for k in ("mean_N", "std_N", "stat_max_N", "stat_min_N",
                                             "max_N", "min_N", "uplift_at_support_mm")]
            inside = all(in_range(st[k], rng) for k, rng in EN2002_RANGES[300].items())
            L.append(f"| {label} | {why} | " + " | ".join(f"{d:+.1f}" for d in ds) +
                     f" | {'yes' if inside else 'no'} |")
        L.append("")
    from .vehicle_track_checks import sections
    L += sections(img, quick=a.quick, workers=a.workers)
    L += irregularity_spectra()
    from .graph_check import section as graph_section
    L += graph_section(quick=a.quick)
    from .double_check import section as double_section
    L += double_section(quick=a.quick, workers=a.workers)
    from .external_check import section as external_section
    L += external_section(quick=a.quick, img=img)
    a.out.write_text("\n".join(L) + "\n")
    raw = {":".join(map(str, k)): {kk: vv for kk, vv in r.items() if kk not in ("x", "fc")}
           for k, r in res.items()}
    (img / "results.json").write_text(json.dumps(raw, indent=1))
    print(f"wrote {a.out}", file=sys.stderr)
    if failures:
        print(f"railcat validate: {len(failures)} statistics of the EN 50318:2002 reference case "
              "outside their acceptance ranges:", file=sys.stderr)
        for f in failures:
            print(f"  {f}", file=sys.stderr)
        return EXIT_OUTSIDE
    return 0
