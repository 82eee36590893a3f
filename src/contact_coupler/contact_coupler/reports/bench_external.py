"""What an external pantograph node costs: ``seed-300`` with the built-in pantograph (in-process
and as the graph) and with the example node of the open pantograph interface
(``railcat run --graph --pantograph external``, the node's controller off, so that all three
runs compute the same numbers).

    python -m contact_coupler.reports.bench_external [--quick]

Each run is its own process (the external one two: railcat and the node, started together by
``external_check.run_external``); the three kinds alternate, one run at a time. Compared: the
stepping time per step (``ms_per_step`` of stats.json) run by run, and the wall time of the
whole command. The extra cost of the external node is its stepping time minus the built-in
graph's, pair by pair. Where it comes from is in graph.json: the exchanges per step, and the
node's own time in its calls and in publishing. Full: the whole line, 2 runs each; ``--quick``:
the first two spans, 1 run each.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

from .external_check import QUICK, SEED, run_builtin, run_external
from .sections import load_note, section_main

RUNS = {True: 1, False: 2}
KINDS = ("inprocess", "graph", "external")


def _one(kind: str, out: Path, quick: bool) -> dict:
    overrides = QUICK[SEED] if quick else []
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    if kind == "external":
        run_external(SEED, overrides, out, control=False)
    else:
        run_builtin(SEED, overrides, out, graph=kind == "graph")
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    run = json.loads((out / "stats.json").read_text())["run"]
    r = dict(wall_s=wall, ms_per_step=run["ms_per_step"], steps=run["steps"],
             cpu_s=(cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime))
    if kind != "inprocess":
        r["graph"] = json.loads((out / "graph.json").read_text())
    return r


def measure(quick: bool) -> dict:
    runs = {k: [] for k in KINDS}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="railcat-bench-external-") as tmp:
        for i in range(RUNS[quick]):
            for kind in KINDS:
                runs[kind].append(_one(kind, Path(tmp) / f"{kind}{i}", quick))
    return dict(scenario=SEED, quick=quick, runs=runs, load=[load0, os.getloadavg()[0]],
                cores=os.cpu_count())


def render(result: dict) -> list[str]:
    runs = result["runs"]

    def med(kind, key):
        return statistics.median(r[key] for r in runs[kind])

    def share(kind):
        return statistics.median(r["cpu_s"] / r["wall_s"] for r in runs[kind])

    extra = [e["ms_per_step"] - g["ms_per_step"] for e, g in zip(runs["external"],
                                                                 runs["graph"])]
    ext = runs["external"]

    def per_step(f):
        return statistics.median(f(r["graph"]) / r["graph"]["steps"] * 1e3 for r in ext)
    stretch = "its first two spans" if result["quick"] else "its whole line"
    rows = {"inprocess": "in-process, built-in pantograph",
            "graph": "graph, built-in pantograph (vehicle_track node)",
            "external": "graph, example node (`--pantograph external`, controller off)"}
    return [
        "## An external pantograph node against the built-in pantograph",
        "",
        f"`{result['scenario']}` over {stretch} ({ext[0]['steps']} steps), the three kinds "
        f"alternating, {len(ext)} run(s) each, one at a time on the {result['cores']} cores "
        f"(1-minute load average {result['load'][0]:.2f} before, {result['load'][1]:.2f} "
        f"after{load_note(result['load'])}). The three compute the same numbers (the example "
        "node without its controller is the built-in pantograph: VALIDATION.md).",
        "",
        "| | wall [s], median | CPU share | ms/step (stepping only) |",
        "|---|---:|---:|---:|",
        *(f"| {rows[k]} | {med(k, 'wall_s'):.1f} | {share(k):.2f} | "
          f"{med(k, 'ms_per_step'):.2f} |" for k in KINDS),
        "",
        f"- extra cost of the external node per step over the built-in graph (pair by pair "
        f"{', '.join(f'{x:.3f}' for x in extra)}): **{statistics.median(extra):.3f} ms**",
        f"- exchanges per step: built-in graph "
        f"{statistics.median(r['graph']['exchanges_per_step'] for r in runs['graph']):.3f}, "
        f"external {statistics.median(r['graph']['exchanges_per_step'] for r in ext):.3f} "
        "(with a vehicle the external node commits, then answers the next head response under "
        "the force just committed; the catenary's impedance trial is an exchange of its own, "
        "since its commit cannot carry a trial that needs the node's next answer)",
        f"- the node's own time per step: its calls "
        f"{per_step(lambda g: g['partner_times']['pantograph']['compute_s']):.3f} ms, "
        f"publishing {per_step(lambda g: g['partner_times']['pantograph']['publish_s']):.3f} ms; "
        f"the vehicle and track, in the coupler's process here, cost what the vehicle_track "
        "node's calls cost in the built-in graph",
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    return section_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
