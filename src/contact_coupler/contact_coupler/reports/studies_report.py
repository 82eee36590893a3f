"""STUDIES.md: the seed's parameter studies, our numbers beside the seed's.

    python -m contact_coupler.reports.studies_report [--from DIR] [--out PATH] [--docs DIR]
    railcat study all                  (runs every study, then this)

Reads each study's output folder (``DIR/<name>``, default ``recordings/studies``, as written
by ``railcat study``), copies its per-point tables (``<label>.csv``), ``numbers.json`` and
figures to ``docs/studies/<name>/`` and writes ``STUDIES.md`` in the repository root with every
number taken from those tables: nothing in the report is typed by hand except the seed's
printed numbers (in ``studies.analysis``). A study whose outputs are missing is listed as
missing, not skipped silently.
"""

from __future__ import annotations

import argparse
import json
import shutil
from datetime import datetime, timezone
from pathlib import Path

from ..studies import DEFAULT_ROOT, load_study, names
from ..studies import analysis as A
from ..sweep import RESULTS_FILE, read_table

ROOT = next((p for p in Path(__file__).resolve().parents if (p / "Makefile").is_file()),
            Path.cwd())


def _load(out: Path, study) -> tuple[dict, dict] | None:
    tables = {}
    for label in study.sweeps:
        path = out / label / RESULTS_FILE
        if not path.is_file():
            return None
        tables[label] = read_table(path)
    numbers_path = out / A.NUMBERS_FILE
    numbers = json.loads(numbers_path.read_text()) if numbers_path.is_file() else {}
    return tables, numbers


def _key_numbers(got: dict) -> list[str]:
    """The comparison table: the seed's printed numbers and ours, from the study tables."""
    lines = ["| quantity | seed | railcat | |", "|---|---|---|---|"]

    def row(what, seed, ours, verdict):
        lines.append(f"| {what} | {seed} | {ours} | {verdict} |")

    if "wavelength" in got:
        rows = got["wavelength"][0]["wavelength"]
        for v in (300.0, 350.0):
            sub = A._sel(rows, {A.SPEED: v})
            if not sub:
                continue
            hi = max(sub, key=lambda r: r["std_N"])
            at80 = A._sel(sub, {A.WAVELENGTH: 80.0})
            row(f"largest σ over wavelength, 10 mm, {v:g} km/h",
                f"{A.SEED_SIGMA_MAX[v]:g} N at 80 m",
                f"{hi['std_N']:.2f} N at {hi[A.WAVELENGTH]:g} m"
                + (f" ({at80[0]['std_N']:.2f} N at 80 m)" if at80 else ""),
                "same place" if hi[A.WAVELENGTH] == 80.0 else "different place; ours far lower"
                if hi["std_N"] < 0.8 * A.SEED_SIGMA_MAX[v] else "different place")
        lo = min(rows, key=lambda r: r["std_N"])
        row("wavelength of the smallest σ (both speeds)", f"{A.SEED_SIGMA_MIN_WAVELENGTH:g} m",
            f"{lo[A.WAVELENGTH]:g} m ({lo[A.SPEED]:g} km/h, {lo['std_N']:.2f} N)",
            "agree" if lo[A.WAVELENGTH] == A.SEED_SIGMA_MIN_WAVELENGTH else "differ")
    if "wave-depth" in got:
        rows = got["wave-depth"][0]["depth"]
        for v in (300.0, 350.0):
            a = A._sel(rows, {A.SPEED: v, A.WAVELENGTH: 15.0, A.DEPTH: 0.0})
            b = A._sel(rows, {A.SPEED: v, A.WAVELENGTH: 15.0, A.DEPTH: 0.012})
            if a and b:
                row(f"σ from 0 to 12 mm, 15 m, {v:g} km/h", "rises sharply from 6 mm; contact "
                    f"loss; max force {A.SEED_MAX_FORCE_12MM[(v, 15.0)]:g} N",
                    f"{a[0]['std_N']:.2f} → {b[0]['std_N']:.2f} N "
                    f"({A._pct(b[0]['std_N'], a[0]['std_N'])}); max {b[0]['max_N']:.0f} N, "
                    f"contact loss {b[0]['contact_loss_pct']:.2f} %",
                    "same direction, much weaker" if b[0]["std_N"] > a[0]["std_N"]
                    else "differ")
    if "track-class" in got:
        rows = got["track-class"][0]["class"]
        for v in (300.0, 350.0):
            m1 = A._sigma(A._sel(rows, {A.SPEED: v, A.CLASS: 1}))
            m6 = A._sigma(A._sel(rows, {A.SPEED: v, A.CLASS: 6}))
            row(f"σ, class 1 → class 6, {v:g} km/h", "falls continuously",
                f"{m1:.2f} → {m6:.2f} N ({m6 - m1:+.2f} N)",
                "same direction" if m6 < m1 else "differ")
    if "slab" in got:
        rows = got["slab"][0]["slab"]
        for v in (300.0, 350.0):
            a = A._sigma(A._sel(rows, {A.SPEED: v, A.SUPPORT: "seed-300-class1"}))
            b = A._sigma(A._sel(rows, {A.SPEED: v, A.SUPPORT: "seed-300-slab"}))
            row(f"σ drop on slab track, class 1, {v:g} km/h",
                f"{A.SEED_SLAB_DROP[v]:.2f} N", f"{a - b:+.4f} N",
                "no effect to speak of (below 0.01 N)" if abs(a - b) < 0.01 else
                "same sign" if a - b > 0 else "opposite sign")
    if "lower-frame" in got:
        tables = got["lower-frame"][0]
        for label, key, name, seed in (("c3", A.C3, "C3", "lowers σ"),
                                       ("k3", A.K3, "K3", "raises σ")):
            rows = tables[label]
            vals = A._values(rows, key)
            means = [A._sigma(A._sel(rows, {key: v})) for v in vals]
            m0, m1 = means[0], means[-1]
            want = m1 < m0 if name == "C3" else m1 > m0
            shape = A._monotonic(means)
            if shape == "is not monotonic":
                low = vals[means.index(min(means))]
                shape = f"not monotonic: smallest at {name} = {low:g}"
            row(f"raising {name} ({vals[0]:g} → {vals[-1]:g})", seed,
                f"σ {m0:.2f} → {m1:.2f} N ({m1 - m0:+.2f} N); {shape}",
                "same direction end to end" if want else "differ")
    if "spectra" in got and got["spectra"][1]:
        car = got["spectra"][1].get("car body, 10 mm / 15 m")
        if car:
            row("car-body spectral peak, 10 mm / 15 m", "0.067 m⁻¹",
                f"{car['peak_per_m']:.4f} m⁻¹", "agree"
                if abs(car["peak_per_m"] - 1 / 15) < 0.05 / 15 else "differ")
    return lines


def _why(got: dict) -> list[str]:
    lines = ["## Why our σ rises far less than the seed's", ""]
    spectra = got.get("spectra", (None, {}))[1] if "spectra" in got else {}
    roof = spectra.get("roof, 10 mm / 15 m") if spectra else None
    from ..scenario import load_scenario

    pan = load_scenario("seed-300").pantograph
    text = (f"Our DSA380 joins its lower frame to the roof with K3 = {pan.stiffnesses[-1]:g} "
            f"N/m (≈ 0) and C3 = {pan.dampings[-1]:g} N s/m (the seed-300 scenarios, from the "
            "reference data). With K3 ≈ 0 the "
            "roof's motion reaches the head only through C3 times the roof velocity")
    if roof:
        text += (f": in the 10 mm / 15 m case at 300 km/h the roof velocity has σ = "
                 f"{roof['velocity_std_m_s'] * 1e3:.1f} mm/s in the evaluation window, so the "
                 f"lower stage passes a force of σ ≈ {roof['c3_force_std_N']:.2f} N, against "
                 f"σ = {roof['sigma_smooth_N']:.2f} N of the contact force on smooth track")
    text += ". So irregularity changes the contact force far less in our model than in the seed's"
    if "wave-depth" in got:
        rows = got["wave-depth"][0]["depth"]
        changes = []
        for r in A._sel(rows, {A.DEPTH: 0.012}):
            base = A._sel(rows, {A.SPEED: r[A.SPEED], A.WAVELENGTH: r[A.WAVELENGTH],
                                 A.DEPTH: 0.0})[0]
            changes.append(100.0 * (r["std_N"] - base["std_N"]) / base["std_N"])
        text += (f": 12 mm of harmonic irregularity changes σ by {min(changes):+.1f} % to "
                 f"{max(changes):+.1f} % (wave-depth study)")
        if "wavelength" in got:
            parts = []
            for v in (300.0, 350.0):
                smooth = A._sel(rows, {A.SPEED: v, A.DEPTH: 0.0})
                sub = A._sel(got["wavelength"][0]["wavelength"], {A.SPEED: v})
                if smooth and sub:
                    s0 = smooth[0]["std_N"]
                    lo, hi = (f(r["std_N"] for r in sub) for f in (min, max))
                    parts.append(f"{100 * (lo - s0) / s0:+.1f} % to {100 * (hi - s0) / s0:+.1f} "
                                 f"% at {v:g} km/h")
            text += (", and 10 mm at wavelengths of 10-100 m puts σ at " + ", ".join(parts)
                     + " of the smooth track's (wavelength study)")
    text += (". The seed's σ (up to 55.6 N at 350 km/h) and its sharp rise with wave depth "
             "imply a much stiffer path from the roof to the head than our parameters give; "
             "we did not tune parameters to match.")
    if "lower-frame" in got:
        rows = got["lower-frame"][0]["k3"]
        vals = A._values(rows, A.K3)
        m0 = A._sigma(A._sel(rows, {A.K3: vals[0]}))
        m1 = A._sigma(A._sel(rows, {A.K3: vals[-1]}))
        text += (f" The lower-frame study tests the mechanism directly: K3 from {vals[0]:g} to "
                 f"{vals[-1]:g} N/m changes σ from {m0:.2f} to {m1:.2f} N "
                 f"({A._pct(m1, m0)}; the seed's largest σ at 300 km/h is "
                 f"{A.SEED_SIGMA_MAX[300.0]:g} N).")
    return lines + [text, ""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="studies_report", description=__doc__.splitlines()[0])
    parser.add_argument("--from", dest="source", type=Path, default=DEFAULT_ROOT,
                        help="the studies' output root (default recordings/studies)")
    parser.add_argument("--out", type=Path, default=ROOT / "STUDIES.md")
    parser.add_argument("--docs", type=Path, default=ROOT / "docs" / "studies")
    args = parser.parse_args(argv)
    got, missing, sections = {}, [], []
    for name in names():
        study = load_study(name)
        out = args.source / name
        loaded = _load(out, study)
        if loaded is None:
            missing.append(name)
            sections += [f"## {study.title} ({study.figures_of_seed})", "",
                         f"**Missing**: no results under `{out}`; run `railcat study {name}`.",
                         ""]
            continue
        got[name] = loaded
        tables, numbers = loaded
        docs = args.docs / name
        docs.mkdir(parents=True, exist_ok=True)
        for label in study.sweeps:
            shutil.copyfile(out / label / RESULTS_FILE, docs / f"{label}.csv")
        figures = sorted(out.glob("*.png"))
        for fig in figures:
            shutil.copyfile(fig, docs / fig.name)
        (docs / A.NUMBERS_FILE).write_text(json.dumps(numbers, indent=2) + "\n")
        rel = docs.relative_to(args.out.parent) if docs.is_relative_to(args.out.parent) else docs
        points = sum(len(rows) for rows in tables.values())
        sections += [f"## {study.title} ({study.figures_of_seed})", "", study.description, "",
                     f"`railcat study {name}`: {points} runs; tables: "
                     + ", ".join(f"[{label}.csv]({rel}/{label}.csv)" for label in study.sweeps)
                     + ".", "", f"Shortened stretch: {study.shortening}", "",
                     *A.findings(study, tables, numbers), "",
                     *[f"![{fig.stem}]({rel}/{fig.name})" for fig in figures], ""]
    head = ["# Parameter studies of the seed paper", "",
            f"Generated by `python -m contact_coupler.reports.studies_report` (run by `railcat "
            f"study all`) on {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC from the sweep "
            "tables; do not edit by hand. σ is the standard deviation of the contact force, "
            "low-pass 20 Hz, over the evaluation window (spans 5-6 of the 480 m seed line, "
            "192-288 m); σ values are means over random profiles where a study has several.",
            ""]
    if missing:
        head += [f"**Missing studies**: {', '.join(missing)} (no outputs found when this "
                 "report was generated).", ""]
    head += ["## Key numbers: the seed's against ours", "", *_key_numbers(got), ""]
    head += _why(got)
    args.out.write_text("\n".join(head + sections).rstrip() + "\n", encoding="utf-8")
    print(f"wrote {args.out} and {args.docs}/ ({len(got)} studies, {len(missing)} missing)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
