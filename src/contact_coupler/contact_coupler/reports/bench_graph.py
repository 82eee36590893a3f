"""What the ROS 2 graph costs: one scenario as a graph (``railcat run --graph``) and in-process.

    python -m contact_coupler.reports.bench_graph [--quick]

Each run is its own ``railcat run`` process (``sys.executable -m contact_coupler.cli``, one BLAS
thread per process); in-process and graph runs alternate, one at a time, and the section
compares the medians of their wall times (whole command: imports, building the line, starting
and discovering the nodes, stepping, writing the outputs). The graph's coupler writes
``graph.json`` (exchanges per step, the wall time spent in them); the overhead per step is the
difference of the two runs' stepping times (``ms_per_step`` of stats.json), and the cost of one
exchange that overhead over the exchanges per step. Full: ``seed-300`` over its whole line,
3 runs each; ``--quick``: over its first two spans, 2 runs each. Target: graph / in-process <= 1.5.
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .sections import section_main

SCENARIO = "seed-300"
TARGET_RATIO = 1.5
RUNS = {True: 2, False: 3}
# --quick: the first two spans, the second evaluated (a window needs a span of run-in)
QUICK_STRETCH = ["--set", "simulation.end_position=96.0", "--set", "evaluation.first_span=2",
                 "--set", "evaluation.last_span=2"]


def _one(out: Path, quick: bool, graph: bool) -> dict:
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", SCENARIO, "--out", str(out),
           "--quiet", *(QUICK_STRETCH if quick else []), *(["--graph"] if graph else [])]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    run = json.loads((out / "stats.json").read_text())["run"]
    result = dict(wall_s=wall, ms_per_step=run["ms_per_step"], steps=run["steps"],
                  sim_s=run["sim_s"])
    if graph:
        result["graph"] = json.loads((out / "graph.json").read_text())
    return result


def measure(quick: bool) -> dict:
    runs = {"inprocess": [], "graph": []}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="railcat-bench-graph-") as tmp:
        for i in range(RUNS[quick]):
            for kind in ("inprocess", "graph"):
                runs[kind].append(_one(Path(tmp) / f"{kind}{i}", quick, kind == "graph"))
    return dict(scenario=SCENARIO, quick=quick, runs=runs,
                load=[load0, os.getloadavg()[0]], cores=os.cpu_count())


def render(result: dict) -> list[str]:
    inproc, graph = result["runs"]["inprocess"], result["runs"]["graph"]

    def med(rows, key):
        return statistics.median(r[key] for r in rows)

    ratio = med(graph, "wall_s") / med(inproc, "wall_s")
    ratios = [g["wall_s"] / i["wall_s"] for g, i in zip(graph, inproc)]
    per_step = statistics.median(r["graph"]["exchanges_per_step"] for r in graph)
    in_exchange = statistics.median(r["graph"]["ms_per_exchange"] for r in graph)
    overhead = med(graph, "ms_per_step") - med(inproc, "ms_per_step")
    stretch = "its first two spans" if result["quick"] else "its whole line"
    verdict = "met" if ratio <= TARGET_RATIO else "**not met**"
    return [
        "## The ROS 2 graph against the in-process run",
        "",
        f"`{result['scenario']}` over {stretch} ({graph[0]['steps']} steps, "
        f"{graph[0]['sim_s']:.2f} s simulated), as `railcat run --graph` (three processes: "
        "catenary, vehicle_track, coupler, over ROS 2 topics on a domain of their own) and "
        f"in-process, alternating, {len(graph)} runs each, one run at a time on the "
        f"{result['cores']} cores (1-minute load average {result['load'][0]:.2f} before, "
        f"{result['load'][1]:.2f} after). Wall time of the whole command.",
        "",
        "| | wall [s], median (min-max) | ms/step (stepping only) |",
        "|---|---:|---:|",
        f"| in-process | {med(inproc, 'wall_s'):.1f} ({min(r['wall_s'] for r in inproc):.1f}-"
        f"{max(r['wall_s'] for r in inproc):.1f}) | {med(inproc, 'ms_per_step'):.2f} |",
        f"| graph | {med(graph, 'wall_s'):.1f} ({min(r['wall_s'] for r in graph):.1f}-"
        f"{max(r['wall_s'] for r in graph):.1f}) | {med(graph, 'ms_per_step'):.2f} |",
        "",
        f"- graph / in-process wall time: **{ratio:.2f}** (pair by pair "
        f"{', '.join(f'{x:.2f}' for x in ratios)}); target <= {TARGET_RATIO:g}: {verdict}",
        f"- exchanges per step: {per_step:.3f} (one with each partner at once: the vehicle's "
        "commit reply carries the next step's head response, the catenary's commit reply the "
        "next step's impedance trial made with it)",
        f"- wall time per exchange seen by the coupler, the partner's computation included: "
        f"{in_exchange:.3f} ms",
        f"- overhead of the graph per step (difference of the stepping times): "
        f"{overhead:.3f} ms, i.e. {overhead / per_step:.3f} ms per exchange (messages, "
        "serialisation, wake-ups)",
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    return section_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
