"""What recording and the viewer cost: runs with ``--record --rerun save`` and without.

    python -m contact_coupler.reports.bench_recording [--quick]

Each run is its own ``railcat run`` process (``sys.executable -m contact_coupler.cli``) with one
BLAS thread; the kinds of ``VARIANTS`` (in-process and ``--graph``, each without and with the
observers; and in-process with ``--inline-observers``, the observers in the stepping process as
before ``offload``, for comparison) run in turn, one at a time, and the section compares the
medians of their wall times (the whole command: imports, building the line, the stepping,
writing the outputs, closing the recording and the .rrd) and of the CPU time of all their
processes. Defaults: geometry at 50 Hz, scalars every step. Full: ``seed-300`` over its first
three spans (144 m, ~3460 steps), 5 runs each; ``--quick``: over its first two spans (96 m,
~2300 steps), 3 runs each. Target: at most 10 % extra wall time, in-process and graph. The
window is the stretch after its first span (the run-in a window needs).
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
RUNS = {True: 3, False: 5}  # runs of each kind, quick and full: the machine is shared
# (end position [m], last span of the evaluation window) of the quick and the full stretch
STRETCH = {True: (96.0, 2), False: (144.0, 3)}


def _size_mb(path: Path) -> float:
    files = [path] if path.is_file() else [p for p in path.rglob("*") if p.is_file()]
    return sum(p.stat().st_size for p in files) / 2**20


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


# (name, options of railcat run, observed): alternating in this order, RUNS times
VARIANTS = (("in-process", [], False), ("in-process", [], True),
            ("in-process, observers inline", ["--inline-observers"], True),
            ("graph", ["--graph"], False), ("graph", ["--graph"], True))


def _one(out: Path, quick: bool, options: list[str], observed: bool) -> dict:
    end, last_span = STRETCH[quick]
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", SCENARIO, "--out", str(out),
           "--quiet", "--set", f"simulation.end_position={end:g}", "--set",
           "evaluation.first_span=2", "--set", f"evaluation.last_span={last_span}", *options]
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
    """Wall time of ``SCENARIO`` in each of ``VARIANTS`` (medians of ``RUNS``, in turn); the
    extra time of recording + Rerun save against the plain run of the same kind."""
    runs = {i: [] for i in range(len(VARIANTS))}
    load_before = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="railcat-bench-rec-") as tmp:
        for k in range(RUNS[quick]):
            for i, (_, options, observed) in enumerate(VARIANTS):
                runs[i].append(_one(Path(tmp) / f"v{i}-{k}", quick, options, observed))
    return summarise(runs, quick, (load_before, os.getloadavg()[0]))


def summarise(runs: dict, quick: bool, loads: tuple[float, float]) -> dict:
    """The medians of ``runs`` (variant index -> that variant's runs, as ``_one`` gives them),
    each observed variant's extra wall and CPU time against the plain run of its kind, and the
    verdict (the observers' own process, in-process and graph, within ``TARGET_PCT``)."""
    rows = []
    for i, (name, options, observed) in enumerate(VARIANTS):
        med = {key: statistics.median(r[key] for r in runs[i]) for key in runs[i][0]}
        row = {"name": name, "observed": observed, "inline": "--inline-observers" in options,
               "median": med, "walls": [r["wall_s"] for r in runs[i]]}
        if observed:  # against the plain run of the same kind: its options less the inline one
            plain = [o for o in options if o != "--inline-observers"]
            base = next(rows[j]["median"] for j, (_, opts, obs) in enumerate(VARIANTS[:i])
                        if not obs and opts == plain)
            row["overhead_pct"] = 100.0 * (med["wall_s"] / base["wall_s"] - 1.0)
            row["cpu_overhead_pct"] = 100.0 * (med["cpu_s"] / base["cpu_s"] - 1.0)
            row["met"] = row["overhead_pct"] <= TARGET_PCT
        rows.append(row)
    return {"scenario": SCENARIO, "end_position_m": STRETCH[quick][0], "quick": quick,
            "runs": len(runs[0]), "steps": runs[0][0]["steps"], "rows": rows,
            "target_pct": TARGET_PCT,
            "met": all(r["met"] for r in rows if r["observed"] and not r["inline"]),
            "load_before": loads[0], "load_after": loads[1]}


def render(result: dict) -> list[str]:
    """Markdown lines of the section "## Recording and viewer cost"."""
    r = result
    walls = (lambda xs: ", ".join(f"{x:.2f}" for x in xs))
    lines = [
        "## Recording and viewer cost",
        "",
        f"`railcat run {r['scenario']}` over 0-{r['end_position_m']:g} m ({r['steps']} steps"
        f"{', quick' if r['quick'] else ''}) with `--record --rerun save` (MCAP recording and "
        "`.rrd`, geometry at 50 Hz, scalars every step) against the same run without, "
        "in-process and as the ROS 2 graph (`--graph`); each run its own process, the five "
        f"kinds in turn, {r['runs']} of each; medians of the whole command's wall time and of "
        "the CPU time of all its processes. The recorder and the viewer's stream run in a "
        "process of their own (`contact_coupler.offload`); `--inline-observers` runs them in "
        "the stepping process, as before, for comparison.",
        "",
        "| run | wall [s] (median) | CPU [s] (median) | ms/step (median) | extra wall | "
        "extra CPU | wall of each run [s] |",
        "|---|---:|---:|---:|---:|---:|---|",
    ]
    for row in r["rows"]:
        m = row["median"]
        name = row["name"] + (" + recording + Rerun" if row["observed"] else "")
        extra = (f"{row['overhead_pct']:+.1f} %", f"{row['cpu_overhead_pct']:+.1f} %") \
            if row["observed"] else ("", "")
        lines.append(f"| {name} | {m['wall_s']:.2f} | {m['cpu_s']:.2f} | "
                     f"{m['ms_per_step']:.2f} | {extra[0]} | {extra[1]} | {walls(row['walls'])} |")
    on = next(row for row in r["rows"] if row["observed"])["median"]
    verdict = "met" if r["met"] else "**not met**"
    lines += [
        "",
        f"Target: at most +{r['target_pct']:g} % wall time, in-process and graph: {verdict}. "
        f"Recording {on['recording_mb']:.1f} MiB, `.rrd` {on['rrd_mb']:.1f} MiB. 1-minute "
        f"load average before / after the runs: {r['load_before']:.2f} / "
        f"{r['load_after']:.2f}{load_note((r['load_before'], r['load_after']))}.",
        "",
    ]
    return lines


def main(argv: list[str] | None = None) -> int:
    return section_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
