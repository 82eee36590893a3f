"""What the ROS 2 graph costs: one scenario as a graph (``railcat run --graph``) and in-process.

    python -m contact_coupler.reports.bench_graph [--quick]

Each run is its own ``railcat run`` process (``sys.executable -m contact_coupler.cli``, one BLAS
thread per process); in-process and graph runs alternate, one at a time, and the section
compares the medians of their wall times (whole command: imports, building the line, starting
and discovering the nodes, stepping, writing the outputs) and their CPU times (``getrusage`` of
the finished children: the three nodes and the launcher). The overhead per step is the
difference of the two runs' stepping times (``ms_per_step`` of stats.json), pair by pair;
target: at most ``TARGET_OVERHEAD_MS``. Where a graph step's time goes comes from the graph's
``graph.json``: the wall time the coupler spent publishing its requests and waiting for replies,
and what each partner spent in its subsystem's calls (the catenary's less its wait for the
vehicle's reply) and in publishing; the remainder is the delivery of the messages and the
wake-ups of the waiting processes. One exchange alone, without the simulation, comes from
``exchange_profile`` (round trips of the lockstep's messages between two processes) in
variants of the wait, the transport, the placement on the cores and the message size, each
measured in this invocation. Full: ``seed-300`` over its whole line, 3 runs each; ``--quick``:
over its first two spans, 2 runs each. Targets: graph / in-process wall time <= 1.5, overhead
<= 0.3 ms per step.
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
TARGET_RATIO = 1.5
TARGET_OVERHEAD_MS = 0.3
# (label, exchange_profile.measure keywords): the variants of one exchange measured
PROFILES = (("default: blocking wait set, Fast DDS default transports, 12 doubles", {}),
            ("polling the wait set instead of sleeping in it", dict(wait="spin")),
            ("shared memory only (FASTDDS_BUILTIN_TRANSPORTS=SHM)",
             dict(env=dict(FASTDDS_BUILTIN_TRANSPORTS="SHM"))),
            ("UDP only (FASTDDS_BUILTIN_TRANSPORTS=UDPv4)",
             dict(env=dict(FASTDDS_BUILTIN_TRANSPORTS="UDPv4"))),
            ("asynchronous publication (RMW_FASTRTPS_PUBLICATION_MODE=ASYNCHRONOUS)",
             dict(env=dict(RMW_FASTRTPS_PUBLICATION_MODE="ASYNCHRONOUS"))),
            ("both processes pinned to one core", dict(cpus=(0, 0))),
            ("pinned to two cores", dict(cpus=(0, 1))),
            ("a node table's size (11 600 doubles)", dict(doubles=11600)))
PROFILE_N = {True: 500, False: 2000}
PROFILE_REPEATS = {True: 1, False: 3}
RUNS = {True: 2, False: 3}
# --quick: the first two spans, the second evaluated (a window needs a span of run-in)
QUICK_STRETCH = ["--set", "simulation.end_position=96.0", "--set", "evaluation.first_span=2",
                 "--set", "evaluation.last_span=2"]


def _one(out: Path, quick: bool, graph: bool) -> dict:
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", SCENARIO, "--out", str(out),
           "--quiet", *(QUICK_STRETCH if quick else []), *(["--graph"] if graph else [])]
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    run = json.loads((out / "stats.json").read_text())["run"]
    result = dict(wall_s=wall, ms_per_step=run["ms_per_step"], steps=run["steps"],
                  sim_s=run["sim_s"], cpu_s=(cpu1.ru_utime + cpu1.ru_stime)
                  - (cpu0.ru_utime + cpu0.ru_stime))
    if graph:
        result["graph"] = json.loads((out / "graph.json").read_text())
    return result


def measure(quick: bool) -> dict:
    from .exchange_profile import measure as profile
    runs = {"inprocess": [], "graph": []}
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="railcat-bench-graph-") as tmp:
        for i in range(RUNS[quick]):
            for kind in ("inprocess", "graph"):
                runs[kind].append(_one(Path(tmp) / f"{kind}{i}", quick, kind == "graph"))
    # the variants round-robin, PROFILE_REPEATS times: a burst of other work on the cores then
    # falls on all of them alike, and each variant's numbers are medians over its repeats
    reps = [[profile(PROFILE_N[quick], **kw) for _, kw in PROFILES]
            for _ in range(PROFILE_REPEATS[quick])]
    profiles = []
    for i, (label, _) in enumerate(PROFILES):
        mine = [rep[i] for rep in reps]
        profiles.append(dict(mine[0], label=label, repeats=len(mine),
                             **{k: statistics.median(m[k] for m in mine)
                                for k in ("rtt_ms", "rtt_mean_ms", "rtt_p90_ms", "send_ms",
                                          "take_ms", "cpu_ms")}))
    return dict(scenario=SCENARIO, quick=quick, runs=runs, profiles=profiles,
                load=[load0, os.getloadavg()[0]], cores=os.cpu_count())


def _where(graph_runs: list[dict], ms_graph: float) -> list[tuple[str, float]]:
    """(what, ms per step) of a graph step, medians over the runs (see the module docstring)."""
    def per_step(f):
        return statistics.median(f(r["graph"]) / r["graph"]["steps"] * 1e3 for r in graph_runs)

    def partner(role, key):
        return lambda g: g["partner_times"][role][key]
    rows = [("the vehicle_track node's calls (commit, next head response)",
             per_step(partner("vehicle_track", "compute_s"))),
            ("the catenary node's calls (commit, next impedance trial; its wait for the "
             "vehicle's reply taken out)",
             per_step(lambda g: g["partner_times"]["catenary"]["compute_s"]
                      - g["partner_times"]["catenary"]["peer_wait_s"])),
            ("the coupler building and publishing its two requests",
             per_step(lambda g: g["coupler_publish_s"])),
            ("the vehicle_track node publishing its reply",
             per_step(partner("vehicle_track", "publish_s"))),
            ("the catenary node publishing its reply", per_step(partner("catenary", "publish_s"))),
            ("the coupler outside publishing and waiting (coupling step, run loop, observers)",
             ms_graph - per_step(lambda g: g["coupler_publish_s"] + g["exchange_wall_s"]))]
    rows.append(("the rest: delivery of the messages, wake-ups of the waiting processes, "
                 "waiting for a free core", ms_graph - sum(ms for _, ms in rows)))
    return rows


def render(result: dict) -> list[str]:
    inproc, graph = result["runs"]["inprocess"], result["runs"]["graph"]

    def med(rows, key):
        return statistics.median(r[key] for r in rows)

    ratio = med(graph, "wall_s") / med(inproc, "wall_s")
    ratios = [g["wall_s"] / i["wall_s"] for g, i in zip(graph, inproc)]
    per_step = statistics.median(r["graph"]["exchanges_per_step"] for r in graph)
    in_exchange = statistics.median(r["graph"]["ms_per_exchange"] for r in graph)
    overheads = [g["ms_per_step"] - i["ms_per_step"] for g, i in zip(graph, inproc)]
    overhead = statistics.median(overheads)
    stretch = "its first two spans" if result["quick"] else "its whole line"
    verdict = "met" if ratio <= TARGET_RATIO else "**not met**"
    verdict_overhead = "met" if overhead <= TARGET_OVERHEAD_MS else "**not met**"
    if max(result["load"]) > result["cores"]:
        # more runnable work than cores: the in-process run loses its core to the others as
        # much as the graph does, and the comparison measures the sharing (measured at a load
        # of 13 on 2 cores: in-process 10 ms/step, graph 4 ms)
        verdict = verdict_overhead = (f"**not judged**: load above the {result['cores']} "
                                      "cores, run again on a quiet machine")

    def share(rows):
        return statistics.median(r["cpu_s"] / r["wall_s"] for r in rows)
    lines = [
        "## The ROS 2 graph against the in-process run",
        "",
        f"`{result['scenario']}` over {stretch} ({graph[0]['steps']} steps, "
        f"{graph[0]['sim_s']:.2f} s simulated), as `railcat run --graph` (three processes: "
        "catenary, vehicle_track, coupler, over ROS 2 topics on a domain of their own) and "
        f"in-process, alternating, {len(graph)} runs each, one run at a time on the "
        f"{result['cores']} cores (1-minute load average {result['load'][0]:.2f} before, "
        f"{result['load'][1]:.2f} after{load_note(result['load'])}). Wall time of "
        "the whole command; CPU time of all its processes over that wall time (the CPU share, "
        f"at most {result['cores']}).",
        "",
        "| | wall [s], median (min-max) | CPU share | ms/step (stepping only) |",
        "|---|---:|---:|---:|",
        f"| in-process | {med(inproc, 'wall_s'):.1f} ({min(r['wall_s'] for r in inproc):.1f}-"
        f"{max(r['wall_s'] for r in inproc):.1f}) | {share(inproc):.2f} | "
        f"{med(inproc, 'ms_per_step'):.2f} |",
        f"| graph | {med(graph, 'wall_s'):.1f} ({min(r['wall_s'] for r in graph):.1f}-"
        f"{max(r['wall_s'] for r in graph):.1f}) | {share(graph):.2f} | "
        f"{med(graph, 'ms_per_step'):.2f} |",
        "",
        f"- overhead of the graph per step (graph minus in-process stepping time, pair by "
        f"pair {', '.join(f'{x:.3f}' for x in overheads)}): **{overhead:.3f} ms**; target "
        f"<= {TARGET_OVERHEAD_MS:g} ms: {verdict_overhead}",
        f"- graph / in-process wall time: **{ratio:.2f}** (pair by pair "
        f"{', '.join(f'{x:.2f}' for x in ratios)}); target <= {TARGET_RATIO:g}: {verdict}",
        f"- exchanges per step: {per_step:.3f} (one with each partner at once: the vehicle's "
        "commit reply carries the next step's head response, the catenary's commit reply the "
        "next step's impedance trial made with it)",
        f"- wall time per exchange seen by the coupler, the partners' computation included: "
        f"{in_exchange:.3f} ms",
        "",
        f"Where a graph step's {med(graph, 'ms_per_step'):.3f} ms go (medians over the graph "
        "runs, from graph.json; the partners' calls are the in-process run's work, "
        f"{med(inproc, 'ms_per_step'):.3f} ms a step there with the coupling loop; the "
        "catenary's commit runs while the vehicle computes, so the rows overlap by that much):",
        "",
        "| | ms/step |",
        "|---|---:|",
        *(f"| {what} | {ms:.3f} |" for what, ms in _where(graph, med(graph, "ms_per_step"))),
        "",
    ]
    profiles = result.get("profiles") or []
    if profiles:
        base = profiles[0]
        lines += [
            f"One exchange alone (`python -m contact_coupler.reports.exchange_profile`: "
            f"{base['n']} round trips of the lockstep's own messages between two processes, "
            "nothing computed at either end; publish and take are the Python side of one "
            "message: building and publishing it, taking and unpacking it; CPU of both "
            f"processes per round trip; each variant {base.get('repeats', 1)} times, the "
            "variants in turn, medians):",
            "",
            "| variant | round trip [ms], median | 90 % | publish [ms] | take [ms] | CPU [ms] |",
            "|---|---:|---:|---:|---:|---:|",
            *(f"| {p['label']} | {p['rtt_ms']:.3f} | {p['rtt_p90_ms']:.3f} | "
              f"{p['send_ms']:.3f} | {p['take_ms']:.3f} | {p['cpu_ms']:.3f} |"
              for p in profiles),
            "",
            f"- default variant: the Python side of a round trip (two publishes, two takes) "
            f"{2 * (base['send_ms'] + base['take_ms']):.3f} ms of its mean "
            f"{base['rtt_mean_ms']:.3f} ms; the rest, "
            f"{base['rtt_mean_ms'] - 2 * (base['send_ms'] + base['take_ms']):.3f} ms, is "
            "delivery and wake-ups (a publish is timed until the middleware returns, which "
            "with synchronous delivery may include the reader being woken on its core)",
            f"- the fastest median round trip in this invocation: "
            f"{min(profiles, key=lambda p: p['rtt_ms'])['label']}; against the default: "
            + ", ".join(f"{p['label'].split(' (')[0]} {p['rtt_ms'] / base['rtt_ms']:.2f}x"
                        for p in profiles[1:])
            + " (the graph runs with the default)",
            "- a step's critical path holds three such hops (coupler -> vehicle_track -> "
            "catenary -> coupler) plus the two requests the coupler publishes one after the "
            "other",
            "",
        ]
    return lines


def main(argv: list[str] | None = None) -> int:
    return section_main(sys.modules[__name__], argv)


if __name__ == "__main__":
    sys.exit(main())
