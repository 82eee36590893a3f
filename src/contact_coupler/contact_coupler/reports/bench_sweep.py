"""Sweep throughput: the same small grid of equal-length runs on 1 and on 2 local workers.

    python -m contact_coupler.reports.bench_sweep [--quick]

:func:`measure` runs a grid of ``en50318-2002-250`` runs over the same stretch (only the
static uplift differs between the points, which leaves the cost of a step unchanged) through
``sweep.run_sweep`` with the local process pool, first with 1 worker and then with 2, each
into a fresh temporary folder (so nothing is resumed). Throughput is points per minute of
wall time of the whole sweep, worker start-up included, as a user sees it. It also records the
CPU model, the core count and the load average before and after, since the speed-up only means
something on an otherwise quiet machine. :func:`render` turns the result into the markdown
section "## Sweep throughput" (numbers as measured); :func:`main` prints it.
"""

from __future__ import annotations

import io
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from .sections import section_main

TARGET_SPEEDUP = 1.6  # 2 workers against 1 on a 2-core machine
SCENARIO = "en50318-2002-250"
# 240 m at 250 km/h: 3.46 s simulated per point; --quick: 120 m, 1.73 s
STRETCH = {"simulation.start_position": 0.0, "simulation.end_position": 240.0,
           "evaluation.first_span": 2, "evaluation.last_span": 4}
QUICK_STRETCH = {"simulation.start_position": 0.0, "simulation.end_position": 120.0,
                 "evaluation.first_span": 2, "evaluation.last_span": 2}
UPLIFTS = (110.0, 115.0, 120.0, 125.0, 130.0, 135.0, 140.0, 145.0)  # N
WORKERS = (1, 2)


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _load() -> list[float]:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def measure(quick: bool) -> dict:
    """Time the grid on 1 and 2 workers; return the numbers ``render`` needs."""
    from ..sweep import POINT_FILE, POINTS_DIR, load_sweep, run_sweep

    n = 4 if quick else len(UPLIFTS)
    spec = {"name": "bench-sweep", "base": SCENARIO,
            "set": dict(QUICK_STRETCH if quick else STRETCH),
            "grid": {"pantograph.static_uplift": list(UPLIFTS[:n])}}
    sweep = load_sweep(Path("bench_sweep.yaml"), spec)
    result = {"quick": quick, "scenario": SCENARIO, "points": n,
              "stretch_m": spec["set"]["simulation.end_position"]
              - spec["set"]["simulation.start_position"],
              "cpu": _cpu_model(), "cores": os.cpu_count(), "load_before": _load(),
              "runs": []}
    tables = []
    for workers in WORKERS:
        with tempfile.TemporaryDirectory(prefix="railcat-bench-sweep-") as tmp:
            t0 = time.perf_counter()
            rows = run_sweep(sweep, tmp, workers=workers, stream=io.StringIO())
            wall = time.perf_counter() - t0
            # each run's CPU time over its wall time: below ~95 % it shared its core
            shares = [json.loads((Path(tmp) / POINTS_DIR / p.folder / POINT_FILE).read_text())
                      for p in sweep.points]
            share = sum(r["cpu_s"] for r in shares) / sum(r["wall_s"] for r in shares)
        ok = sum(r["status"] == "ok" for r in rows)
        tables.append([{k: v for k, v in r.items() if k != "wall_s"} for r in rows])
        result["runs"].append({"workers": workers, "wall_s": wall, "ok": ok,
                               "runs_per_min": 60.0 * n / wall,
                               "mean_point_wall_s": sum(r["wall_s"] for r in rows) / n,
                               "cpu_share": share, "load_after": _load()})
    result["load_after"] = _load()
    result["tables_identical"] = tables[0] == tables[1]
    one, two = result["runs"][0], result["runs"][-1]
    result["speedup"] = two["runs_per_min"] / one["runs_per_min"]
    return result


def render(result: dict) -> list[str]:
    """The markdown section "## Sweep throughput" for ``result`` (from :func:`measure`)."""
    r = result
    met = r["speedup"] >= TARGET_SPEEDUP
    lines = ["## Sweep throughput", "",
             f"`railcat sweep` with the local process pool: {r['points']} equal-length runs of "
             f"`{r['scenario']}` ({r['stretch_m']:g} m each, only the static uplift differs), "
             f"on 1 and on {r['runs'][-1]['workers']} workers{' (--quick)' if r['quick'] else ''}"
             f". CPU: {r['cpu']}, {r['cores']} cores; load average (1, 5, 15 min) "
             f"{', '.join(f'{x:g}' for x in r['load_before'])} before and "
             f"{', '.join(f'{x:g}' for x in r['load_after'])} after.", "",
             "| workers | sweep wall [s] | runs per minute | mean wall per run [s] | CPU / wall "
             "of the runs | load after | runs ok |", "|---|---|---|---|---|---|---|"]
    for run in r["runs"]:
        lines.append(f"| {run['workers']} | {run['wall_s']:.1f} | {run['runs_per_min']:.2f} | "
                     f"{run['mean_point_wall_s']:.1f} | {100 * run['cpu_share']:.0f} % | "
                     f"{run['load_after'][0]:g} | {run['ok']}/{r['points']} |")
    lines += ["", f"Speed-up {r['speedup']:.2f} (target ≥ {TARGET_SPEEDUP:g}: "
              f"{'met' if met else 'not met'}). The two tables are "
              f"{'identical' if r['tables_identical'] else 'NOT identical'} "
              "(wall time excluded). The sweep wall time includes starting the workers; a "
              "CPU / wall share well below 100 % means the runs shared their cores with other "
              "processes, and the speed-up is then not the machine's."]
    return lines


def main(argv: list[str] | None = None) -> int:
    return section_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    raise SystemExit(main())
