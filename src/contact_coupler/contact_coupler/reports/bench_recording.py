"""What recording and the viewer cost: one scenario with ``--record --rerun save`` and without.

    python -m contact_coupler.reports.bench_recording [--quick]

Each run is its own ``railcat run`` process (``sys.executable -m contact_coupler.cli``) with one
BLAS thread; runs with and without the observers alternate, one at a time, and the section
compares the medians of their wall times (the whole process: imports, building the line, the
stepping, writing the outputs, closing the recording and the .rrd). Defaults: geometry at 50 Hz,
scalars every step. Full: ``seed-300`` over its first three spans (144 m, ~3460 steps), 3 runs
each; ``--quick``: over its first two spans (96 m, ~2300 steps), 3 runs each. Target: at most
10 % extra wall time. The window is the stretch after its first span (the run-in a window
needs).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .sections import load_note, section_main

SCENARIO = "seed-300"
TARGET_PCT = 10.0
RUNS = 3
# (end position [m], last span of the evaluation window) of the quick and the full stretch
STRETCH = {True: (96.0, 2), False: (144.0, 3)}


def _size_mb(path: Path) -> float:
    files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
    return sum(p.stat().st_size for p in files) / 2**20


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _one(out: Path, quick: bool, observed: bool) -> dict:
    end, last_span = STRETCH[quick]
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", SCENARIO, "--out", str(out),
           "--quiet", "--set", f"simulation.end_position={end:g}", "--set",
           "evaluation.first_span=2", "--set", f"evaluation.last_span={last_span}"]
    if observed:
        cmd += ["--record", "--rerun", "save"]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cpu0 = _children_cpu()
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    cpu = _children_cpu() - cpu0
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    run = json.loads((out / "stats.json").read_text())["run"]
    result = {"wall_s": wall, "cpu_s": cpu, "ms_per_step": run["ms_per_step"], "steps": run["steps"]}
    if observed:
        result["recording_mb"] = _size_mb(out / "recordings" / SCENARIO)
        result["rrd_mb"] = _size_mb(out / f"{SCENARIO}.rrd")
    return result


def measure(quick: bool) -> dict:
    """Wall time of ``SCENARIO`` with recording + Rerun save on and off (medians of RUNS)."""
    off, on = [], []
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="railcat-bench-rec-") as tmp:
        for i in range(RUNS):
            off.append(_one(Path(tmp) / f"off{i}", quick, observed=False))
            on.append(_one(Path(tmp) / f"on{i}", quick, observed=True))
    med = {name: {key: statistics.median(r[key] for r in runs) for key in runs[0]}
           for name, runs in (("off", off), ("on", on))}
    overhead = 100.0 * (med["on"]["wall_s"] / med["off"]["wall_s"] - 1.0)
    cpu_overhead = 100.0 * (med["on"]["cpu_s"] / med["off"]["cpu_s"] - 1.0)
    return {"scenario": SCENARIO, "end_position_m": STRETCH[quick][0], "quick": quick,
            "runs": RUNS,
            "steps": off[0]["steps"], "wall_off_s": [r["wall_s"] for r in off],
            "wall_on_s": [r["wall_s"] for r in on], "median_off": med["off"],
            "median_on": med["on"], "overhead_pct": overhead, "target_pct": TARGET_PCT,
            "met": overhead <= TARGET_PCT, "cpu_overhead_pct": cpu_overhead,
            "load_before": load_before, "load_after": os.getloadavg()[0]}


def render(result: dict) -> list[str]:
    """Markdown lines of the section "## Recording and viewer cost"."""
    r = result
    off, on = r["median_off"], r["median_on"]
    verdict = "met" if r["met"] else "**not met**"
    walls = (lambda xs: ", ".join(f"{x:.2f}" for x in xs))
    return [
        "## Recording and viewer cost",
        "",
        f"`railcat run {r['scenario']}` over 0-{r['end_position_m']:g} m ({r['steps']} steps"
        f"{', quick' if r['quick'] else ''}) with `--record --rerun save` (MCAP recording and "
        "`.rrd`, geometry at 50 Hz, scalars every step) against the same run without; each run "
        f"its own process, alternating, {r['runs']} of each; medians of the whole process's "
        "wall time.",
        "",
        "| | wall [s] (median) | CPU [s] (median) | ms/step (median) | wall of each run [s] |",
        "|---|---:|---:|---:|---|",
        f"| without | {off['wall_s']:.2f} | {off['cpu_s']:.2f} | {off['ms_per_step']:.2f} | "
        f"{walls(r['wall_off_s'])} |",
        f"| with recording + Rerun | {on['wall_s']:.2f} | {on['cpu_s']:.2f} | "
        f"{on['ms_per_step']:.2f} | {walls(r['wall_on_s'])} |",
        "",
        f"Extra wall time: {r['overhead_pct']:+.1f} %; target at most +{r['target_pct']:g} %: "
        f"{verdict} (extra CPU time of the process, threads included: "
        f"{r['cpu_overhead_pct']:+.1f} %). Recording {on['recording_mb']:.1f} MiB, `.rrd` "
        f"{on['rrd_mb']:.1f} MiB. 1-minute load average before / after the runs: "
        f"{r['load_before']:.2f} / {r['load_after']:.2f}"
        f"{load_note((r['load_before'], r['load_after']))}.",
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    return section_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
