"""VALIDATION.md, "The ROS 2 graph against the in-process run": the same scenario run both
ways must give the same numbers.

Both runs are ``railcat run`` processes (the graph with ``--graph``: three nodes over ROS 2
topics on a domain of their own). Compared: every cell of ``timeseries.csv`` (10 significant
digits, so equal cells mean agreement to better than 1e-9 relative) and every statistic of
``stats.json``; and the graph's ``graph.json`` (the requests each partner saw against those
sent). Full: ``seed-300`` over its whole line; quick: its first two spans, the second
evaluated (a window needs a span of run-in).
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

SCENARIO = "seed-300"
QUICK = ["--set", "simulation.end_position=96.0", "--set", "evaluation.first_span=2",
         "--set", "evaluation.last_span=2"]


def _run(out: Path, quick: bool, graph: bool) -> None:
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", SCENARIO, "--out", str(out),
           "--quiet", *(QUICK if quick else []), *(["--graph"] if graph else [])]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")


def _table(path: Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def compare(quick: bool) -> dict:
    with tempfile.TemporaryDirectory(prefix="railcat-graph-check-") as tmp:
        a, b = Path(tmp) / "inprocess", Path(tmp) / "graph"
        _run(a, quick, graph=False)
        _run(b, quick, graph=True)
        (ha, ra), (hb, rb) = _table(a / "timeseries.csv"), _table(b / "timeseries.csv")
        sa = json.loads((a / "stats.json").read_text())
        sb = json.loads((b / "stats.json").read_text())
        info = json.loads((b / "graph.json").read_text())
    col = ha.index("contact_force_N")
    worst = 0.0
    for x, y in zip(ra, rb):
        fx, fy = float(x[col]), float(y[col])
        worst = max(worst, abs(fx - fy) / max(abs(fx), 1e-300))
    stat_keys = [k for k in sa if k not in ("run", "scenario")]
    return dict(scenario=SCENARIO, quick=quick, header_equal=ha == hb, rows=(len(ra), len(rb)),
                cells=len(ra) * len(ha),
                differing_cells=sum(u != v for x, y in zip(ra, rb) for u, v in zip(x, y)),
                max_rel_contact_force=worst,
                differing_stats=[k for k in stat_keys if sa[k] != sb[k]],
                n_stats=len(stat_keys), sent=info["requests_sent"],
                seen=info["requests_seen_by_partner"],
                exchanges_per_step=info["exchanges_per_step"], steps=info["steps"])


def section(quick: bool) -> list[str]:
    r = compare(quick)
    same = (r["header_equal"] and r["rows"][0] == r["rows"][1] and r["differing_cells"] == 0
            and not r["differing_stats"])
    stretch = "its first two spans" if quick else "its whole line"
    return [
        "## The ROS 2 graph against the in-process run", "",
        f"`{r['scenario']}` over {stretch} ({r['steps']} steps), run in-process and as the node "
        "graph (`railcat run --graph`: catenary, vehicle_track and coupler in three processes, "
        "over ROS 2 topics). Acceptance: the same contact-force time series to 1e-9 relative.",
        "",
        f"- timeseries.csv: {r['rows'][0]} and {r['rows'][1]} rows; {r['differing_cells']} of "
        f"{r['cells']} cells differ (10 significant digits)",
        f"- largest relative difference of the contact force: {r['max_rel_contact_force']:.1e}",
        f"- statistics: {r['n_stats'] - len(r['differing_stats'])} of {r['n_stats']} equal"
        + (f" (differ: {', '.join(r['differing_stats'])})" if r["differing_stats"] else ""),
        f"- requests sent / seen by the partner: catenary {r['sent']['catenary']} / "
        f"{r['seen']['catenary']}, vehicle_track {r['sent']['vehicle_track']} / "
        f"{r['seen']['vehicle_track']}; {r['exchanges_per_step']:.3f} exchanges per step",
        f"- verdict: {'the same numbers (met)' if same else '**NOT the same numbers**'}",
        "",
    ]
