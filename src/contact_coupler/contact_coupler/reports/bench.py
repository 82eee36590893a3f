"""``railcat bench``: time the simulator on one core and write BENCHMARKS.md.

    railcat bench [--quick] [--out PATH]

Every case runs in its own child process (``sys.executable -c``), pinned to one core with
``os.sched_setaffinity`` and with ``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = 1``
in its environment, so that numpy's BLAS starts single-threaded. The child runs the scenario
through the facade (``simulation.run``), counts the catenary's Newton iterations by wrapping
``Catenary.trial`` (sum of ``iterations`` over the calls), reads its peak resident set size
from ``getrusage`` (KiB on Linux) and prints one JSON line, which the parent parses. At most
two children run at a time, each on a core of its own.

After the cases, the profile case runs a short stretch of ``en50318-2002-300`` twice in one
pinned child, with no other benchmark child running: once plain, for the uncontended step time,
and once under cProfile, for where that time goes. The report's "what would close the gap"
estimate applies the profile's shares of the stepping time to the plain step time. Each child
also reports its CPU time over its wall time: below 100 % its core ran other processes too.

Then the sections of ``reports.sections.MODULES`` run one at a time, alone: the ROS 2 graph
against the in-process run, the cost of recording and the viewer, the sweep throughput.

Full run: the built-in scenarios over their whole line (about 10^4 steps each, minutes
apiece) plus the profile. ``--quick``: ``en50318-2002-250`` over the short stretch plus the
profile, well under a minute. The report goes to ``BENCHMARKS.md`` in the repository root (the
nearest parent of this file holding a ``Makefile``) unless ``--out`` says otherwise.
Exit status: 0 written; 1 a case failed (a child crashed, or the report could not be
written: nothing written; a run diverged: written, with the failure stated); 2 a bad command
line.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import queue
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

from . import sections

TARGET_SCENARIO = "en50318-2002-300"
TARGET_RTF = 1.0  # acceptance: real time on one core with the full nonlinear model
# the vehicle-track subsystem alone: 1 km at 300 km/h on the seed's track (harmonic dips)
VT_SCENARIO, VT_DISTANCE, VT_TARGET_RTF = "seed-300-harmonic", 1000.0, 2.0
COUPLED_SCENARIO = "seed-300"  # the whole system; target real-time factor >= 1
QUICK_SCENARIO = "en50318-2002-250"
# The fourth 60 m span of the EN 50318 lines: 0.72 s at 300 km/h, 0.86 s at 250 km/h.
SHORT_STRETCH = {"simulation.start_position": 180.0, "simulation.end_position": 240.0,
                 "evaluation.first_span": 4, "evaluation.last_span": 4}
_PACKAGES = ("catenary_sim", "vehicle_track_sim", "contact_coupler")
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
MAX_PARALLEL = 2
FULL_CORE_SHARE = 0.95  # CPU time / wall time of a child below which its core was shared
PROFILE_TOP = 12
# Assumed, not measured: compiled code (one fused loop per element or vector instead of a chain
# of numpy temporaries) doing the vector algebra of Catenary.trial, and the cable kernel where
# it is still numpy, in this fraction of their present time.
COMPILED_FRACTION = 0.10

_CHILD_BOOT = ("import os, sys; os.sched_setaffinity(0, {int(sys.argv[1])}); "
               "from contact_coupler.reports.bench import _child; _child(sys.argv[2])")


class BenchError(RuntimeError):
    """A benchmark child failed to produce its results."""


# --- parent ------------------------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    """Run the benchmark ``argv`` (see the module docstring); return the exit status."""
    try:
        args = _parser().parse_args(argv)
    except SystemExit as e:  # argparse has printed the usage message or --help
        return e.code if isinstance(e.code, int) else 2
    from ..scenario import list_scenarios

    if args.quick:
        cases = [_job("case", QUICK_SCENARIO, SHORT_STRETCH)]
    else:
        cases = [_job("case", name, {}) for name, _ in list_scenarios()]
    cpus = sorted(os.sched_getaffinity(0))
    workers = min(MAX_PARALLEL, len(cpus))
    started = datetime.now(timezone.utc)
    load = [os.getloadavg()[0]]
    try:
        out = args.out if args.out is not None else repo_root() / "BENCHMARKS.md"
        print(f"railcat bench: {len(cases)} case(s), {workers} at a time, each pinned to one "
              f"of cores {', '.join(map(str, cpus[:workers]))}; then the profile alone",
              flush=True)
        results = _run_jobs(cases, cpus[:workers])
        vt = _run_jobs([_job("vehicle_track", VT_SCENARIO, {})], cpus[:1])[0]
        # alone, so that its step time is also the uncontended reference
        prof = _run_jobs([_job("profile", TARGET_SCENARIO, SHORT_STRETCH)], cpus[:1])[0]
        load.append(os.getloadavg()[0])
        extra = []
        for name in sections.MODULES:  # graph, recording, sweep: one at a time, alone
            print(f"  section {name}", flush=True)
            module = sections.load(name)
            try:
                extra.append(module.render(module.measure(args.quick)))
            except (RuntimeError, OSError) as e:
                raise BenchError(f"{name}: {e}") from None
        command = "railcat bench" + (" --quick" if args.quick else "")
        text = render(results, prof, command=command, started=started, cpus=cpus,
                      workers=workers, load=load, commit=_git_commit(), vt_case=vt,
                      extra_sections=extra)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
    except BenchError as e:
        print(f"railcat bench: error: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"railcat bench: error: cannot write the report: {e}", file=sys.stderr)
        return 1
    print(f"wrote {out}", flush=True)
    status = 0
    failed = [r["scenario"] for r in results + [prof] if r["failure"] is not None]
    if failed:
        print(f"railcat bench: runs stopped early: {', '.join(failed)}", file=sys.stderr)
        status = 1
    if len({r["source"] for r in results + [prof]}) > 1:
        print("railcat bench: the runs imported different versions of the code (it changed "
              "during the benchmark); run it again on an unchanging tree", file=sys.stderr)
        status = 1
    return status


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="railcat bench", description="Time the simulator on one "
                                "core and write BENCHMARKS.md.")
    p.add_argument("--quick", action="store_true",
                   help=f"only {QUICK_SCENARIO} over a short stretch, and the profile")
    p.add_argument("--out", type=Path, metavar="PATH",
                   help="where to write the report (default: BENCHMARKS.md in the repository "
                        "root)")
    return p


def repo_root() -> Path:
    """The nearest parent of this file that holds a ``Makefile``."""
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "Makefile").is_file():
            return parent
    raise BenchError(f"no Makefile in any parent of {here}: give --out PATH")


def _git_commit() -> str:
    """``<short commit>`` of the repository, with a note if src/ has uncommitted changes."""
    try:
        root = str(repo_root())
        head = subprocess.run(["git", "-C", root, "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, timeout=30, check=True)
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain", "--", "src"],
                               capture_output=True, text=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError, BenchError):
        return "unknown (not a git checkout)"
    commit = f"commit {head.stdout.strip()}"
    return commit + (", with uncommitted changes under src/" if dirty.stdout.strip() else "")


def _job(kind: str, scenario: str, overrides: dict) -> dict:
    return {"kind": kind, "scenario": scenario, "overrides": overrides}


def _run_jobs(jobs: list[dict], cpus: list[int]) -> list[dict]:
    """Run the jobs in children, ``len(cpus)`` at a time, each child on a core of its own.

    A core is taken from the free pool when a child starts and returned when it ends, so two
    running children never share a core (a fixed job-to-core mapping could, once one job runs
    longer than its neighbour)."""
    free: queue.Queue[int] = queue.Queue()
    for cpu in cpus:
        free.put(cpu)

    def launch(job: dict) -> dict:
        cpu = free.get()
        try:
            result = _launch(job, cpu)
        finally:
            free.put(cpu)
        r = result["run"]
        print(f"  {job['kind']:<7} {_case_label(result)}: simulated {r['sim_s']:.3f} s in "
              f"{r['wall_s']:.1f} s, RTF {r['rtf']:.3f} (core {cpu})", flush=True)
        return result

    with ThreadPoolExecutor(max_workers=len(cpus)) as pool:
        return list(pool.map(launch, jobs))


def _launch(job: dict, cpu: int) -> dict:
    env = dict(os.environ, **{var: "1" for var in THREAD_VARS})
    proc = subprocess.run([sys.executable, "-c", _CHILD_BOOT, str(cpu), json.dumps(job)],
                          env=env, capture_output=True, text=True)
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        tail = "; ".join(proc.stderr.strip().splitlines()[-5:])
        raise BenchError(f"the {job['kind']} run of {job['scenario']} on core {cpu} exited with "
                         f"status {proc.returncode} and no result ({tail or 'no stderr'})")
    return json.loads(lines[-1])


# --- child -------------------------------------------------------------------------------

def _child(job_text: str) -> None:
    """Entry point of a benchmark child: run the job, print its results as one JSON line."""
    job = json.loads(job_text)
    if job["kind"] == "vehicle_track":
        result = _measure_vehicle_track(job["scenario"])
    else:
        result = _measure(job["scenario"], job["overrides"], profile=job["kind"] == "profile")
    print(json.dumps(result, default=float), flush=True)


@contextmanager
def _counting_trials():
    """Wrap ``Catenary.trial`` to count its calls and their Newton iterations."""
    from catenary_sim.core.model import Catenary

    original = Catenary.trial
    count = {"trials": 0, "newton": 0}

    def trial(self, *args, **kwargs):
        out = original(self, *args, **kwargs)
        count["trials"] += 1
        count["newton"] += self.iterations
        return out

    Catenary.trial = trial
    try:
        yield count
    finally:
        Catenary.trial = original


def _measure(name: str, overrides: dict, profile: bool) -> dict:
    import resource

    import numpy as np
    import scipy

    from ..scenario import load_scenario
    from ..simulation import run

    s = load_scenario(name, overrides)
    source = _loaded_source()
    cpu0 = time.process_time()
    with _counting_trials() as count:
        result = run(s)
    cpu_s = time.process_time() - cpu0
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = {"scenario": s.name, "overrides": overrides,
           "stretch_m": [s.simulation.start_position, s.simulation.end_position],
           "dt": s.simulation.time_step, "run": result.run, "failure": result.failure,
           "trials": count["trials"],
           "newton_per_trial": count["newton"] / count["trials"] if count["trials"] else 0.0,
           "peak_rss_mib": peak_kib / 1024.0, "cpu_s": cpu_s, "source": source,
           "cpus": sorted(os.sched_getaffinity(0)),
           "threads": {var: os.environ.get(var) for var in THREAD_VARS},
           "python": platform.python_version(), "numpy": np.__version__,
           "scipy": scipy.__version__, "blas": _blas(np, scipy)}
    if profile:
        out["profile"] = _profile(s)
    return out


def _measure_vehicle_track(name: str) -> dict:
    """The vehicle-track subsystem of scenario ``name`` alone over ``VT_DISTANCE``, stepped as
    the coupler steps it (one trial and commit per coupling step, no roof force)."""
    import resource

    from vehicle_track_sim.core.vehicle_track import VehicleTrack

    from ..scenario import load_scenario

    s = load_scenario(name)
    v, dt = s.vehicle_track, s.simulation.time_step
    wall0, cpu0 = time.perf_counter(), time.process_time()
    vt = VehicleTrack(v.vehicle, v.track, v.irregularity, s.speed, dt,
                      x0=-v.pantograph_position, pantograph_offset=v.pantograph_position,
                      substep=v.substep)
    steps = int(round(VT_DISTANCE / (s.speed * dt)))
    for k in range(1, steps + 1):
        vt.trial(k * dt)
        vt.commit()
    wall, cpu_s = time.perf_counter() - wall0, time.process_time() - cpu0
    sim_s = steps * dt
    return {"scenario": s.name, "overrides": {}, "stretch_m": [0.0, VT_DISTANCE], "dt": dt,
            "run": dict(sim_s=sim_s, wall_s=wall, rtf=sim_s / wall, steps=steps,
                        ms_per_step=1e3 * wall / steps, substep=v.substep,
                        n_dof=vt.n_dof),
            "failure": None, "cpu_s": cpu_s, "source": _loaded_source(),
            "cpus": sorted(os.sched_getaffinity(0)),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}


def _loaded_source() -> str:
    """sha256 (12 hex digits) of the railcat modules this process has imported, to tell
    whether every run measured the same code."""
    digest = hashlib.sha256()
    for name, module in sorted(sys.modules.items()):
        path = getattr(module, "__file__", None)
        if name.split(".")[0] in _PACKAGES and path:
            digest.update(name.encode())
            digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:12]


def _blas(np, scipy) -> dict:
    found = {}
    for name, module, kind in (("numpy", np, "blas"), ("scipy", scipy, "lapack")):
        try:
            dep = module.show_config(mode="dicts")["Build Dependencies"][kind]
            found[name] = f"{dep['name']} {dep['version']}"
        except (KeyError, TypeError, ValueError):
            found[name] = "unknown"
    return found


def _profile(s) -> dict:
    """cProfile of one run of ``s``: the top functions and the time of each part of a step."""
    import cProfile
    import pstats

    from catenary_sim.core import cable
    from catenary_sim.core.model import BandedCholesky, Catenary

    from .. import simulation

    trial = Catenary.trial  # the unwrapped method: its code object names its profile entry
    profiler = cProfile.Profile()
    with _counting_trials() as count:
        result = profiler.runcall(simulation.run, s)
    st = pstats.Stats(profiler)

    def entry(fn) -> tuple[int, float, float]:
        code = fn.__code__
        _, nc, tt, ct, _ = st.stats.get((code.co_filename, code.co_firstlineno, code.co_name),
                                         (0, 0, 0.0, 0.0, None))
        return nc, tt, ct

    matvec = [v for k, v in st.stats.items() if k[0] == "~" and "csr_matvec" in k[2]]
    mv_calls, mv_time = sum(v[1] for v in matvec), sum(v[2] for v in matvec)
    kernel, compiled = _module_time(st, cable)
    solve_calls, _, solve = entry(BandedCholesky.solve)
    if_calls, _, if_time = entry(Catenary.internal_forces)
    trial_calls, _, trial_time = entry(trial)
    _, _, setup = entry(simulation.build)
    total = st.total_tt
    names = _qualified_names()
    top = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:PROFILE_TOP]
    return {
        "run": result.run, "failure": result.failure, "total_s": total, "setup_s": setup,
        "trials": count["trials"],
        "newton_per_trial": count["newton"] / count["trials"] if count["trials"] else 0.0,
        "parts_s": {"kernel": kernel, "solve": solve, "matvec": mv_time,
                    "trial_rest": max(trial_time - kernel - solve - mv_time, 0.0),
                    "other": max(total - setup - trial_time, 0.0)},
        "kernel_compiled": compiled >= 0.5 * kernel,
        "calls": {"solve": solve_calls, "internal_forces": if_calls, "matvec": mv_calls,
                  "trial": trial_calls},
        "per_call_us": {"solve": _us(solve, solve_calls), "internal_forces": _us(if_time, if_calls),
                        "matvec": _us(mv_time, mv_calls), "kernel": _us(kernel, if_calls)},
        "top": [{"function": names.get(k) or _label(k), "calls": v[1], "tottime_s": v[2]}
                for k, v in top],
    }


def _module_time(st, module) -> tuple[float, float]:
    """Time spent in ``module``'s functions (and what they call) when called from outside it,
    and the part of that in functions compiled by numba (dispatchers keep ``py_func``)."""
    path = module.__file__
    inside = total = compiled = 0.0
    for (file, _, name), (_, _, tt, _, callers) in st.stats.items():
        if file != path:
            continue
        inside += tt
        total += sum(edge[3] for caller, edge in callers.items() if caller[0] != path)
        if hasattr(getattr(module, name, None), "py_func"):
            compiled += tt
    return total, min(compiled, inside)


def _qualified_names() -> dict[tuple[str, int, str], str]:
    """Profile key -> ``module.Class.function`` for the functions of the railcat packages."""
    names = {}
    for module in list(sys.modules.values()):
        mod = getattr(module, "__name__", "")
        if mod.split(".")[0] not in _PACKAGES:
            continue
        for obj in list(vars(module).values()):
            members = list(vars(obj).values()) if isinstance(obj, type) else []
            for fn in [obj] + members:
                code = getattr(fn, "__code__", None)
                if code is not None and getattr(fn, "__module__", None) == mod:
                    key = (code.co_filename, code.co_firstlineno, code.co_name)
                    names[key] = f"{mod}.{fn.__qualname__}"
    return names


def _us(seconds: float, calls: int) -> float:
    return 1e6 * seconds / calls if calls else 0.0


def _label(key: tuple[str, int, str]) -> str:
    """A profile entry as ``pkg/module.py:line name`` or, for a C function, its description."""
    path, line, name = key
    if path == "~":
        return name.strip("<>")
    p = path.replace(os.sep, "/")
    for marker in ("/site-packages/", "/src/"):
        if marker in p:
            p = p.split(marker, 1)[1]
            if marker == "/src/":  # src/<distribution>/<package>/...: drop the distribution
                p = p.split("/", 1)[-1]
            break
    else:
        p = Path(p).name
    return f"{p}:{line} {name}"


# --- report ------------------------------------------------------------------------------

def _case_label(r: dict) -> str:
    return r["scenario"] + (" (short stretch)" if r["overrides"] else "")


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _status(rtf: float) -> str:
    return "target met" if rtf >= TARGET_RTF else "below target"


def render(cases: list[dict], prof_case: dict, *, command: str, started: datetime,
           cpus: list[int], workers: int, load: list[float], commit: str,
           vt_case: dict | None = None, extra_sections: list[list[str]] = ()) -> str:
    """The text of BENCHMARKS.md from the children's results (``load``: the 1-minute load
    average before and after the runs)."""
    first = cases[0]
    sources = sorted({r["source"] for r in cases + [prof_case]})
    shared = [r for r in cases + [prof_case] if _cpu_share(r) < FULL_CORE_SHARE]
    lines = [
        "# Benchmarks",
        "",
        f"Generated by `{command}` on {started:%Y-%m-%d %H:%M} UTC; do not edit (every number "
        "below was measured by that invocation; run it again to update).",
        "",
        "## Machine",
        "",
        f"- CPU: {_cpu_model()}; {os.cpu_count()} logical cores, {len(cpus)} available to the "
        f"benchmark; 1-minute load average {load[0]:.2f} before the runs, {load[1]:.2f} after",
        f"- Python {first['python']}, numpy {first['numpy']} ({first['blas']['numpy']}), "
        f"scipy {first['scipy']} ({first['blas']['scipy']}); {platform.system()} "
        f"{platform.release()}",
        "- threads: " + ", ".join(f"{var}={first['threads'][var]}" for var in THREAD_VARS)
        + " in every child (set by the script before numpy loads); parent environment: "
        + ", ".join(f"{var}={os.environ.get(var, 'unset')}" for var in THREAD_VARS),
        f"- code: {commit}; fingerprint of the imported railcat modules (sha256) "
        + (f"{sources[0]}, the same in every run" if len(sources) == 1
           else f"differs between runs: {', '.join(sources)}"),
        "",
        "## Method",
        "",
        "Each case runs in its own Python process pinned to one core (`sched_setaffinity`). "
        + _concurrency(cases, workers) + " The profile ran afterwards, alone, on core "
        f"{prof_case['cpus'][0]}. Wall time covers building the line (mesh, shape finding, "
        "static solve, factorisation) and the time stepping; ms per step covers the stepping "
        "only. Coupling iterations are catenary trials per step; Newton iterations are counted "
        "per catenary trial. Peak memory is the child's maximum resident set size "
        "(`getrusage`), interpreter and libraries included. CPU share is the child's CPU time "
        "over its wall time: below 100 % the pinned core was also running other processes. "
        "The real-time factor on CPU time (simulated time over the child's CPU time) is what "
        "the child would reach with the core to itself, as far as the other processes did not "
        "also slow it through shared caches.",
        "",
    ]
    if len(sources) > 1:
        lines += ["**The code changed during the benchmark:** the runs imported different "
                  "versions of it, so the rows are not comparable; run it again on an "
                  "unchanging tree.", ""]
    if shared:
        lines += [f"**The machine was busy:** {len(shared)} of the {len(cases) + 1} runs had "
                  f"less than {100 * FULL_CORE_SHARE:.0f} % of its core (lowest "
                  f"{100 * min(_cpu_share(r) for r in shared):.0f} %), so their wall times, and "
                  "the real-time factors, are pessimistic.", ""]
    lines += [
        "## Time per scenario",
        "",
        "| scenario | stretch [m] | simulated [s] | wall [s] | real-time factor "
        "| RTF on CPU time | ms/step | coupling it./step | Newton it./trial | DOFs "
        "| peak RSS [MiB] | CPU share [%] |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in cases:
        run = r["run"]
        name = f"`{r['scenario']}`"
        if r["scenario"] == TARGET_SCENARIO:
            name += f" (target RTF >= {TARGET_RTF:g}: {_status(run['rtf'])})"
        lines.append(
            f"| {name} | {r['stretch_m'][0]:g}-{r['stretch_m'][1]:g} | {run['sim_s']:.3f} "
            f"| {run['wall_s']:.1f} | {run['rtf']:.3f} | {_cpu_rtf(r):.3f} "
            f"| {run['ms_per_step']:.2f} "
            f"| {run['iterations_mean']:.2f} | {r['newton_per_trial']:.2f} | {run['n_dof']} "
            f"| {r['peak_rss_mib']:.0f} | {100 * _cpu_share(r):.0f} |")
    lines.append("")
    lines += [f"- `{r['scenario']}` stopped early: {r['failure']}" for r in cases + [prof_case]
              if r["failure"] is not None]
    lines += _target_lines(cases, prof_case)
    if vt_case is not None:
        lines += _vehicle_track_lines(vt_case, cases)
    lines += _profile_lines(prof_case)
    lines += _gap_lines(prof_case)
    for section in extra_sections:
        lines += section
    return "\n".join(lines) + "\n"


def _concurrency(cases: list[dict], workers: int) -> str:
    cores = ", ".join(str(c) for c in sorted({r["cpus"][0] for r in cases}))
    if len(cases) == 1:
        return f"The case of the table ran alone, on core {cores}."
    if workers == 1:
        return f"The cases of the table ran one at a time, on core {cores}."
    return (f"The {len(cases)} cases of the table ran {workers} at a time on the {workers} "
            f"cores, each pinned to its own core (cores {cores}); concurrent cases share the "
            "memory bus and the caches.")


def _cpu_rtf(r: dict) -> float:
    return r["run"]["sim_s"] / r["cpu_s"] if r["cpu_s"] > 0 else 0.0


def _cpu_share(r: dict) -> float:
    return r["cpu_s"] / r["run"]["wall_s"] if r["run"]["wall_s"] > 0 else 0.0


def _target_lines(cases: list[dict], prof_case: dict) -> list[str]:
    target = [r for r in cases if r["scenario"] == TARGET_SCENARIO and not r["overrides"]]
    alone = prof_case["run"]
    goal = (f"Acceptance target: real-time factor >= {TARGET_RTF:g} for `{TARGET_SCENARIO}` on "
            "one core with the full nonlinear model.")
    reference = (f"its short stretch x = {prof_case['stretch_m'][0]:g}-"
                 f"{prof_case['stretch_m'][1]:g} m, run alone (the plain run of the profile "
                 f"case), took {alone['ms_per_step']:.2f} ms per step, real-time factor "
                 f"{alone['rtf']:.3f} ({_cpu_rtf(prof_case):.3f} on CPU time)")
    if target:
        run = target[0]["run"]
        return [f"{goal} Measured: {run['rtf']:.3f} ({run['ms_per_step']:.2f} ms per step of "
                f"{1e3 * target[0]['dt']:.2f} ms), **{_status(run['rtf'])}**; on CPU time "
                f"{_cpu_rtf(target[0]):.3f}, {_status(_cpu_rtf(target[0]))}. For comparison, "
                f"{reference}.", ""]
    return [f"{goal} The whole line is not run by `--quick`; {reference}: "
            f"**{_status(alone['rtf'])}** on that stretch.", ""]


def _vehicle_track_lines(vt: dict, cases: list[dict]) -> list[str]:
    r = vt["run"]
    lines = ["## The vehicle and track", "",
             f"The vehicle-track subsystem of `{vt['scenario']}` alone (10-DOF vehicle on the "
             f"moving track window, {r['n_dof']} DOFs, Zhai's explicit method in sub-steps of "
             f"{1e6 * r['substep']:.0f} µs inside coupling steps of {1e3 * vt['dt']:.1f} ms), "
             f"{VT_DISTANCE:g} m at 300 km/h, alone on core {vt['cpus'][0]}: {r['sim_s']:.2f} s "
             f"simulated in {r['wall_s']:.2f} s, {r['ms_per_step']:.3f} ms per coupling step, "
             f"real-time factor **{r['rtf']:.2f}** ({_cpu_rtf(vt):.2f} on CPU time); target "
             f">= {VT_TARGET_RTF:g}: **{'target met' if r['rtf'] >= VT_TARGET_RTF else 'below target'}**."]
    coupled = [c for c in cases if c["scenario"] == COUPLED_SCENARIO and not c["overrides"]]
    if coupled:
        c = coupled[0]["run"]
        lines += ["", f"The whole system, `{COUPLED_SCENARIO}` (table above): real-time factor "
                  f"**{c['rtf']:.3f}** ({_cpu_rtf(coupled[0]):.3f} on CPU time); target >= 1: "
                  f"**{_status(c['rtf'])}**. The catenary takes almost all of it: the "
                  "vehicle-track subsystem costs "
                  f"{100 * r['ms_per_step'] / c['ms_per_step']:.0f} % of a coupled step."]
    return lines + [""]


def _profile_lines(c: dict) -> list[str]:
    p = c["profile"]
    steps = p["run"]["steps"]
    total = p["total_s"]
    stepping = total - p["setup_s"]
    parts = p["parts_s"]
    lines = [
        f"## Profile of `{c['scenario']}`, x = {c['stretch_m'][0]:g}-{c['stretch_m'][1]:g} m",
        "",
        f"cProfile of one run of {p['run']['sim_s']:.3f} s simulated ({steps} steps) in a pinned "
        f"child: {total:.2f} s profiled, {p['setup_s']:.2f} s of it building the line. Under the "
        f"profiler a step took {1e3 * stepping / steps:.2f} ms against "
        f"{c['run']['ms_per_step']:.2f} ms in a plain run of the same stretch in the same child "
        f"(CPU share {100 * _cpu_share(c):.0f} %); "
        "the overhead falls mostly on Python-level calls, so the shares are indicative.",
        "",
        "| function | calls | tottime [s] | % of total | per call [µs] |",
        "|---|---:|---:|---:|---:|",
    ]
    for row in p["top"]:
        lines.append(f"| `{row['function']}` | {row['calls']} | {row['tottime_s']:.3f} "
                     f"| {100 * row['tottime_s'] / total:.1f} "
                     f"| {_us(row['tottime_s'], row['calls']):.1f} |")

    def share(key: str) -> str:
        return f"{100 * parts[key] / stepping:.0f} %"

    lines += [
        "",
        f"Of the {stepping:.2f} s of time stepping: the cable element kernel (everything in "
        f"`catenary_sim.core.cable` called from outside it, {_compiled(p)}) takes "
        f"{share('kernel')}; the banded Cholesky solves (`BandedCholesky.solve`, LAPACK pbtrs) "
        f"{share('solve')}; sparse matrix-vector products (`csr_matvec`) {share('matvec')}; the "
        f"rest of `Catenary.trial`, Python-level vector algebra on the {c['run']['n_dof']} DOFs "
        f"(predictor, residual, Woodbury correction, compliance), {share('trial_rest')}; and "
        f"everything outside the catenary's trial (coupling loop, pantograph, recording) "
        f"{share('other')}.",
        "",
    ]
    return lines


def _compiled(p: dict) -> str:
    return "compiled with numba" if p["kernel_compiled"] else "numpy array expressions"


def _gap_lines(c: dict) -> list[str]:
    p = c["profile"]
    steps = p["run"]["steps"]
    stepping = p["total_s"] - p["setup_s"]
    f = {k: v / stepping for k, v in p["parts_s"].items()}
    n, us = p["calls"], p["per_call_us"]
    ms = c["run"]["ms_per_step"]
    dt_ms = 1e3 * c["dt"]
    sped_up = f["trial_rest"] + (0.0 if p["kernel_compiled"] else f["kernel"])
    est = ms * (COMPILED_FRACTION * sped_up + (1.0 - sped_up))
    floor = ms * (f["solve"] + f["matvec"])
    rtf_floor = dt_ms / floor if floor > 0 else float("inf")
    if p["kernel_compiled"]:
        what = ("the cable kernel is compiled already; if the vector algebra of "
                "`Catenary.trial` were compiled too and took")
        unchanged = "the kernel, the solves, sparse products and everything else"
    else:
        what = ("if the cable kernel and the vector algebra of `Catenary.trial` were compiled "
                "and took")
        unchanged = "the solves, sparse products and everything else"
    return [
        "## What would close the gap",
        "",
        f"Measured on the profiled stretch: per step the catenary runs {n['trial'] / steps:.2f} "
        f"trials (coupling iterations) of {p['newton_per_trial']:.2f} Newton iterations each, "
        f"that is {n['solve'] / steps:.1f} banded solves at {us['solve']:.0f} µs each and "
        f"{n['internal_forces'] / steps:.1f} internal-force evaluations at "
        f"{us['internal_forces']:.0f} µs each (of which the cable kernel {us['kernel']:.0f} µs), "
        f"plus {n['matvec'] / steps:.1f} sparse products at {us['matvec']:.0f} µs each. A plain "
        f"step costs {ms:.2f} ms against a time step of {dt_ms:.2f} ms: a real-time factor of "
        f"{dt_ms / ms:.3f} for the stepping alone.",
        "",
        f"**Estimate, not a measurement:** {what} {100 * COMPILED_FRACTION:.0f} % of the "
        f"present time (an assumption), with {unchanged} unchanged, a step would cost about "
        f"{est:.2f} ms, a real-time factor of about {dt_ms / est:.2f}. The banded solves and "
        f"sparse products alone cost {floor:.2f} ms per step (real-time factor at most "
        f"{rtf_floor:.2f} if everything else were free). " + _verdict(rtf_floor, dt_ms / est),
    ]


def _verdict(rtf_floor: float, rtf_estimate: float) -> str:
    if rtf_floor < TARGET_RTF:
        return ("So compiled code alone does not reach the target on one core: it also needs "
                "fewer solves per step (fewer coupling or Newton iterations) or cheaper ones.")
    if rtf_estimate < TARGET_RTF:
        return ("The solves leave room for the target, but it needs more than compiled code "
                "at the assumed speed-up.")
    return "At the assumed speed-up, compiled code would reach the target."
