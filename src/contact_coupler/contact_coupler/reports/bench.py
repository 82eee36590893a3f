"""``railcat bench``: time the simulator on one core and write BENCHMARKS.md.

    railcat bench [--quick] [--out PATH]

Every case runs in its own child process (``sys.executable -c``), pinned to one core with
``os.sched_setaffinity`` and with ``OPENBLAS_NUM_THREADS = OMP_NUM_THREADS = MKL_NUM_THREADS = 1``
in its environment, so that numpy's BLAS starts single-threaded. The child runs the scenario
through the facade (``simulation.run``), takes the Newton iterations per catenary trial from
the run's statistics, reads its peak resident set size from ``getrusage`` (KiB on Linux) and
prints one JSON line, which the parent parses. At most two children run at a time, each on a
core of its own.

The reference: the targets of BENCHMARKS.md are set against the code before the compiled time
step (commit ``REFERENCE_COMMIT``). Its ``src/`` is taken from git (``git archive``) into a
temporary directory and the same scenarios run on it, in children of this very invocation
(its own bench child, on ``PYTHONPATH``): the ratios of the report are measured on the same
machine at the same time. Before the timed cases, each tree (this one and the reference) runs
the short untimed warm-ups of ``WARM_UPS``, which compile its numba kernels (or load them from
the cache): on a fresh clone the first cases would otherwise carry tens of seconds of
compilation and its memory. Without the commit
(a shallow clone) the report says so and shows no reference.

Every child times ``host_probe``, a fixed loop of pure Python arithmetic, before and after its
job: the host shares its cores with other machines, and the probe's time says how fast it was
(the report gives its spread, and the probe beside each run alone).

With the cases, two at a time: the line-length study (``en50318-2002-300``'s line repeated to
more spans, the same stretch simulated on each) and the cost of a second pantograph (each
double scenario and its leading pantograph alone, in turn, ``PAIR_REPEATS`` times). Then, one
run at a time on one core: the real-time targets' scenarios (``_alone_jobs``: each
``ALONE_REPEATS`` times, the reference's runs between them; the real-time verdicts are on
their medians), the vehicle and track alone, and the profile case: a stretch of
``en50318-2002-300`` plain, for the uncontended step time, under cProfile, and the compiled
parts of one step timed on a captured state (a global and a local residual evaluation, a
global and a local solve), which with the counts of the run split the step's time.

Then the sections of ``reports.sections.MODULES`` run one at a time, alone: the ROS 2 graph
against the in-process run, the cost of recording and the viewer, the sweep throughput.

Full run: the built-in scenarios over their whole line plus the rest above. ``--quick``:
``en50318-2002-250`` over the short stretch, a shorter reference and line-length study, one pair
of short double runs, one run of each tree alone, and the profile. The report goes to
``BENCHMARKS.md`` in the repository root (the nearest parent of this file holding a
``Makefile``) unless ``--out`` says otherwise.
Exit status: 0 written; 1 a case failed (a child crashed, or the report could not be
written: nothing written; a run diverged: written, with the failure stated); 2 a bad command
line.
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import os
import platform
import queue
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from datetime import datetime, timezone
from pathlib import Path

from . import REFERENCE_COMMIT, sections

TARGET_SCENARIO = "en50318-2002-300"
TARGET_RTF = 1.0  # acceptance: real time on one core with the full nonlinear model
# the vehicle-track subsystem alone: 1 km at 300 km/h on the seed's track (harmonic dips)
VT_SCENARIO, VT_DISTANCE, VT_TARGET_RTF = "seed-300-harmonic", 1000.0, 10.0
COUPLED_SCENARIO = "seed-300"  # the whole system; target real-time factor >= 1
NEWTON_TARGET = 1.5  # Newton iterations per catenary trial (mean)
MEMORY_TARGET_MIB = 300.0  # peak memory of the default run
QUICK_SCENARIO = "en50318-2002-250"
# The third and fourth 60 m spans of the EN 50318 lines, the fourth evaluated (a window needs
# a span of run-in, scenario.RUN_IN_SPANS): 1.44 s at 300 km/h, 1.73 s at 250 km/h.
SHORT_STRETCH = {"simulation.start_position": 120.0, "simulation.end_position": 240.0,
                 "evaluation.first_span": 4, "evaluation.last_span": 4}
REFERENCE_SCENARIOS = (TARGET_SCENARIO, COUPLED_SCENARIO)
# line-length study: en50318-2002-300 with this many 60 m spans, the second and third spans
# simulated (the second the run-in of the window)
SCALING_SPANS, QUICK_SCALING_SPANS = (5, 10, 20, 40), (5, 10)
# the cost of a second pantograph: each double scenario against its leading pantograph alone
# on the same line over the same stretch, PAIR_REPEATS times each (the ratio's median)
SECOND_TARGET = 1.15  # two pantographs cost at most 15 % more per step than one
SECOND_SCENARIOS = ("en50318-2002-300-double", "seed-300-double")
PAIR_REPEATS, QUICK_PAIR_REPEATS = 5, 1  # the host is noisy: pairs spread by +-15 %
# pairs whose ratios spread by more than this (largest over smallest) give no verdict: the
# host's own speed moved within them (a pair below 1 has the two pantographs faster than one)
PAIR_SPREAD_LIMIT = 1.3
# quick: 60 m apart on five spans (the leading one from 60 m, span 3 evaluated)
QUICK_DOUBLE = {"catenary.n_spans": 5, "simulation.start_position": 60.0,
                "simulation.end_position": 180.0, "evaluation.first_span": 3,
                "evaluation.last_span": 3,
                "pantographs": [{"distance": 0.0, "model": "pantograph"},
                                {"distance": 60.0, "model": "pantograph"}]}
# the reference's first run, which compiles its numba kernels: a short line, two spans
WARM_UP = {"catenary.n_spans": 3, "simulation.start_position": 0.0,
           "simulation.end_position": 120.0, "evaluation.first_span": 2,
           "evaluation.last_span": 2}
# the short runs that compile (or load from numba's cache) every kernel of a tree before its
# timed cases: the catenary's, and the vehicle and track's (COUPLED_SCENARIO's 48 m spans)
WARM_UPS = ((TARGET_SCENARIO, WARM_UP),
            (COUPLED_SCENARIO, {**WARM_UP, "simulation.end_position": 96.0}))
SCALING_STRETCH = {"simulation.start_position": 60.0, "simulation.end_position": 180.0,
                   "evaluation.first_span": 3, "evaluation.last_span": 3}
_PACKAGES = ("catenary_sim", "vehicle_track_sim", "contact_coupler")
THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
MAX_PARALLEL = 2
# the real-time targets are also measured alone, one run at a time on one core (the other
# idle of benchmark work): ALONE_REPEATS runs of this tree, interleaved with one fewer of the
# reference, the verdict on their median (the host is shared: a neighbour's burst slows a run)
ALONE_REPEATS, QUICK_ALONE_REPEATS = 3, 1
PROBE_LOOP = 200_000  # iterations of host_probe's loop: 10 to 20 ms on this machine
FULL_CORE_SHARE = 0.95  # CPU time / wall time of a child below which its core was shared
PROFILE_TOP = 12
COMPONENT_REPEATS = 30  # timings of each compiled part on the captured state
# the least cost of the whole-line parts: the fastest of LEAST_REPEATS calls in each of
# LEAST_ROUNDS rounds a second apart (a neighbour's burst on the shared caches inflates a
# round, and a floor must not be inflated)
LEAST_REPEATS, LEAST_ROUNDS = 100, 5

def host_probe(repeats=3, n=PROBE_LOOP):
    """The host's own speed: the least time [ms] of ``repeats`` runs of a fixed loop of pure
    Python arithmetic (no memory beyond the first-level cache). The host's other machines
    share its cores' execution resources: when they are busy, this loop slows as everything
    else does, and a run beside it tells how fast the host was at that moment."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        acc = 0
        for i in range(n):
            acc = (acc + i * 7) & 0xFFFF
        best = min(best, time.perf_counter() - t0)
    return 1e3 * best


# A child: pinned to its core, the host probe, the job (its result one JSON line), the probe
# again (a second line). The boot is this file's even when the reference's packages are on the
# path, so the reference's runs carry the probe too.
_CHILD_BOOT = (f"import json, os, sys, time\nPROBE_LOOP = {PROBE_LOOP}\n"
               + inspect.getsource(host_probe) +
               "os.sched_setaffinity(0, {int(sys.argv[1])})\nbefore = host_probe()\n"
               "from contact_coupler.reports.bench import _child\n_child(sys.argv[2])\n"
               "print(json.dumps({'probe_ms': [before, host_probe()]}), flush=True)\n")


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
        ref_cases = [_job("case", QUICK_SCENARIO, SHORT_STRETCH)]
        spans = QUICK_SCALING_SPANS
    else:
        cases = [_job("case", name, {}) for name, _ in list_scenarios()]
        ref_cases = [_job("case", name, {}) for name in REFERENCE_SCENARIOS]
        spans = SCALING_SPANS
    scaling = [_job("case", TARGET_SCENARIO, {**SCALING_STRETCH, "catenary.n_spans": n})
               for n in spans]
    pairs = _pair_jobs(args.quick)
    cpus = sorted(os.sched_getaffinity(0))
    workers = min(MAX_PARALLEL, len(cpus))
    started = datetime.now(timezone.utc)
    load = [os.getloadavg()[0]]
    try:
        out = args.out if args.out is not None else repo_root() / "BENCHMARKS.md"
        print(f"railcat bench: {len(cases)} case(s), {workers} at a time, each pinned to one "
              f"of cores {', '.join(map(str, cpus[:workers]))}; then the targets and the "
              "profile alone", flush=True)
        with tempfile.TemporaryDirectory(prefix="railcat-reference-") as tmp:
            ref_path, ref_note = _reference_tree(Path(tmp))
            # on a fresh clone the first timed cases would carry numba's compilation (tens
            # of seconds, and its memory): each tree compiles its kernels first, untimed
            warm = [_job("warm-up", name, overrides) for name, overrides in WARM_UPS]
            _run_jobs(warm, cpus[:1])
            if ref_path is not None:
                ref_cases = [dict(j, pythonpath=ref_path) for j in ref_cases]
                _run_jobs([dict(j, pythonpath=ref_path) for j in warm], cpus[:1])
            else:
                ref_cases = []
            done = _run_jobs(cases + ref_cases + scaling + pairs, cpus[:workers])
            alone_jobs = _alone_jobs(args.quick, ref_path)
            alone = [dict(r, reference="pythonpath" in j)
                     for j, r in zip(alone_jobs, _run_jobs(alone_jobs, cpus[:1]))]
        results = done[:len(cases)]
        reference = done[len(cases):len(cases) + len(ref_cases)]
        scaled = done[len(cases) + len(ref_cases):len(cases) + len(ref_cases) + len(scaling)]
        paired = done[len(cases) + len(ref_cases) + len(scaling):]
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
                      reference=(reference, ref_note), scaling=scaled, alone=alone,
                      extra_sections=extra, pairs=paired)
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
    own = results + [r for r in alone if not r["reference"]] + [prof]  # this tree's runs
    failed = [r["scenario"] for r in own if r["failure"] is not None]
    if failed:
        print(f"railcat bench: runs stopped early: {', '.join(failed)}", file=sys.stderr)
        status = 1
    if len({r["source"] for r in own}) > 1:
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


def _reference_tree(tmp: Path) -> tuple[str | None, str]:
    """``src/`` of ``REFERENCE_COMMIT`` extracted under ``tmp``: (its three package
    directories as a ``PYTHONPATH``, or None, and a note for the report)."""
    try:
        root = str(repo_root())
        archive = subprocess.run(["git", "-C", root, "archive", REFERENCE_COMMIT, "src"],
                                 capture_output=True, timeout=120, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive, check=True, timeout=120)
    except (OSError, subprocess.SubprocessError, BenchError) as e:
        return None, (f"the reference commit {REFERENCE_COMMIT} could not be taken from git "
                      f"({type(e).__name__}; a shallow clone has no history): no reference")
    return (os.pathsep.join(str(tmp / "src" / pkg) for pkg in _PACKAGES),
            f"commit {REFERENCE_COMMIT} (the code before the compiled time step), from git")


def _job(kind: str, scenario: str, overrides: dict) -> dict:
    return {"kind": kind, "scenario": scenario, "overrides": overrides}


def _alone_jobs(quick: bool, ref_path: str | None) -> list[dict]:
    """The real-time targets' scenarios (``--quick``: its short stretch), each run
    ``ALONE_REPEATS`` times by this tree with the reference's runs between them:
    [now, reference, now, reference, now] (without a reference, the runs of this tree)."""
    jobs = []
    for name in (QUICK_SCENARIO,) if quick else REFERENCE_SCENARIOS:
        overrides = SHORT_STRETCH if quick else {}
        repeats = QUICK_ALONE_REPEATS if quick else ALONE_REPEATS
        for i in range(repeats):
            jobs.append(_job("alone", name, overrides))
            if ref_path is not None and (i < repeats - 1 or repeats == 1):
                jobs.append(dict(_job("alone", name, overrides), pythonpath=ref_path))
    return jobs


def _pair_jobs(quick: bool) -> list[dict]:
    """Each double scenario and its leading pantograph alone (the same line, start and end of
    the leading one), in turn, ``PAIR_REPEATS`` times: [double, single, double, single, ...]."""
    from ..scenario import alone, load_scenario

    jobs = []
    for name in SECOND_SCENARIOS[:1] if quick else SECOND_SCENARIOS:
        double = QUICK_DOUBLE if quick else {}
        single = {**double, **alone(load_scenario(name, double), 0)}
        for _ in range(QUICK_PAIR_REPEATS if quick else PAIR_REPEATS):
            jobs += [_job("case", name, double), _job("case", name, single)]
    return jobs


def _run_jobs(jobs: list[dict], cpus: list[int]) -> list[dict]:
    """Run the jobs in children, ``len(cpus)`` at a time, each child on a core of its own.

    A core is taken from the free pool when a child starts and returned when it ends, so two
    running children never share a core (a fixed job-to-core mapping could, once one job runs
    longer than its neighbour)."""
    free: queue.Queue[int] = queue.Queue()
    for cpu in cpus:
        free.put(cpu)
    children = _Children()

    def launch(job: dict) -> dict:
        cpu = free.get()
        try:
            result = _launch(job, cpu, children)
        finally:
            free.put(cpu)
        r = result["run"]
        print(f"  {job['kind']:<7} {_case_label(result)}: simulated {r['sim_s']:.3f} s in "
              f"{r['wall_s']:.1f} s, RTF {r['rtf']:.3f} (core {cpu})", flush=True)
        return result

    with ThreadPoolExecutor(max_workers=len(cpus)) as pool:
        futures = [pool.submit(launch, job) for job in jobs]
        try:
            return [f.result() for f in futures]
        except BaseException:
            # Ctrl-C, SIGTERM (the main thread's) or a failed case: stop now, not after every
            # queued case; the report is written at the end only
            for f in futures:
                f.cancel()
            children.stop()
            raise


class _Children:
    """The running benchmark children, and a stop that kills them and starts no more."""

    def __init__(self):
        self.lock, self.running, self.stopped = threading.Lock(), set(), False

    def start(self, cmd, **kw) -> subprocess.Popen | None:
        with self.lock:
            if self.stopped:
                return None
            proc = subprocess.Popen(cmd, **kw)
            self.running.add(proc)
            return proc

    def done(self, proc) -> None:
        with self.lock:
            self.running.discard(proc)

    def stop(self) -> None:
        with self.lock:
            self.stopped = True
            for proc in self.running:
                proc.kill()


def _launch(job: dict, cpu: int, children: _Children) -> dict:
    env = dict(os.environ, **{var: "1" for var in THREAD_VARS})
    job = dict(job)
    if "pythonpath" in job:  # the reference's packages come first on the path
        env["PYTHONPATH"] = job.pop("pythonpath")
    proc = children.start([sys.executable, "-c", _CHILD_BOOT, str(cpu), json.dumps(job)],
                          env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if proc is None:
        raise BenchError("stopped")
    try:
        stdout, stderr = proc.communicate()
    finally:
        children.done(proc)
    lines = stdout.strip().splitlines()
    if proc.returncode != 0 or len(lines) < 2:
        tail = "; ".join(stderr.strip().splitlines()[-5:])
        raise BenchError(f"the {job['kind']} run of {job['scenario']} on core {cpu} exited with "
                         f"status {proc.returncode} and no result ({tail or 'no stderr'})")
    result = json.loads(lines[-2])
    result.update(json.loads(lines[-1]))  # the probe's line after the job's
    return result


# --- child -------------------------------------------------------------------------------

def _child(job_text: str) -> None:
    """Entry point of a benchmark child: run the job, print its results as one JSON line."""
    job = json.loads(job_text)
    if job["kind"] == "vehicle_track":
        result = _measure_vehicle_track(job["scenario"])
    else:
        result = _measure(job["scenario"], job["overrides"], profile=job["kind"] == "profile")
    print(json.dumps(result, default=float), flush=True)


def _measure(name: str, overrides: dict, profile: bool) -> dict:
    import resource

    import numpy as np
    import scipy

    from ..scenario import load_scenario
    from ..simulation import run

    s = load_scenario(name, overrides)
    source = _loaded_source()
    cpu0 = time.process_time()
    result = run(s)
    cpu_s = time.process_time() - cpu0
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    out = {"scenario": s.name, "overrides": overrides,
           "stretch_m": [s.simulation.start_position, s.simulation.end_position],
           "dt": s.simulation.time_step, "run": result.run, "failure": result.failure,
           "newton_per_trial": result.run["newton_iterations_mean"],
           "local_per_trial": result.run["newton_local_mean"],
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
    the coupler steps it (one trial and commit per coupling step, no roof force). The start-up
    (construction and the first step, whose compiled call also initialises numba's compiler
    target for the process, ~0.3 s, paid once per process however long the run) is timed
    apart from the stepping of the other steps: the target is a cost per coupling step."""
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
    vt.trial(dt)
    vt.commit()
    wall1, cpu1 = time.perf_counter(), time.process_time()
    for k in range(2, steps + 1):
        vt.trial(k * dt)
        vt.commit()
    wall2, cpu2 = time.perf_counter(), time.process_time()
    stepped_s, stepping_s = (steps - 1) * dt, wall2 - wall1
    return {"scenario": s.name, "overrides": {}, "stretch_m": [0.0, VT_DISTANCE], "dt": dt,
            "run": dict(sim_s=steps * dt, wall_s=wall2 - wall0, steps=steps,
                        startup_s=wall1 - wall0, stepping_s=stepping_s,
                        rtf=stepped_s / stepping_s, cpu_rtf=stepped_s / (cpu2 - cpu1),
                        rtf_with_startup=steps * dt / (wall2 - wall0),
                        ms_per_step=1e3 * stepping_s / (steps - 1), substep=v.substep,
                        n_dof=vt.n_dof),
            "failure": None, "cpu_s": cpu2 - cpu0, "source": _loaded_source(),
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
    """cProfile of one run of ``s`` (the top functions), and the compiled parts of a step
    timed on a state captured mid-run (``_components``)."""
    import cProfile
    import pstats

    from .. import simulation

    profiler = cProfile.Profile()
    result = profiler.runcall(simulation.run, s)
    st = pstats.Stats(profiler)
    setup = st.stats.get(_key(simulation.build), (0, 0, 0.0, 0.0, None))[3]
    names = _qualified_names()
    top = sorted(st.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:PROFILE_TOP]
    return {
        "run": result.run, "failure": result.failure, "total_s": st.total_tt, "setup_s": setup,
        "components_us": _components(s),
        "top": [{"function": names.get(k) or _label(k), "calls": v[1], "tottime_s": v[2]}
                for k, v in top],
    }


def _key(fn) -> tuple[str, int, str]:
    code = fn.__code__
    return code.co_filename, code.co_firstlineno, code.co_name


def _components(s) -> dict:
    """The compiled parts of one Newton iteration, each timed ``COMPONENT_REPEATS`` times on
    the arguments of a trial captured 400 steps into a run of ``s`` (on copies, so that every
    repeat does the same work): the residual of the whole line at the predictor, of the window
    around the pantograph, and the global and the window's banded solves [µs, medians]; the
    least cost of the whole-line evaluation and solve (``*_least``) and the shares of the run's
    trials that need them (``trial_shares``), for the floor of the scheme."""
    import numpy as np

    from catenary_sim.core import model, timestep

    from .. import simulation

    captured = {}
    original = model.newton

    def capture(*args):
        if "args" not in captured and len(captured.setdefault("calls", [])) >= 400:
            captured["args"] = tuple(a.copy() if isinstance(a, np.ndarray) else
                                     tuple(b.copy() if isinstance(b, np.ndarray) else b
                                           for b in a) if isinstance(a, tuple) else a
                                     for a in args)
        out = original(*args)
        captured["calls"].append((out[1], out[2]))  # evaluations, local ones
        return out

    model.newton = capture
    try:
        simulation.run(s)
    finally:
        model.newton = original
    (x, state, out, cab, drop, lin, coef, contact, free, F, flin, work, wood, fac, windows,
     ctl) = captured["args"]
    R, N = work[0], work[1]
    # the window around the (one) pantograph: its row of the windows' table and its factor
    p, q, lo, hi, k_lo, k_hi, row = (int(v) for v in windows[3][0])
    window = tuple(a[row:row + q - p] for a in windows[:3]) + (fac[3],)
    *members, off = windows[4]
    own = (True, *(m[off[0, i]:off[1, i]] for i, m in enumerate(members)))  # its members
    nf = free.size

    def residual(rng, sub=timestep.WHOLE):
        return lambda: timestep.residual(x.copy(), state, out, cab, drop, lin, coef, contact,
                                         free, F.copy(), tuple(a.copy() for a in flin), R, N,
                                         rng, sub)

    def copies():
        return x.copy(), F.copy(), tuple(a.copy() for a in flin)

    y = np.random.default_rng(0).standard_normal(nf)
    yw = y[p:q].copy()
    parts = {"residual_global": residual((0, x.size, 0, nf)),
             "residual_window": residual((lo, hi, k_lo, k_hi), own),
             "solve_global": lambda: timestep.solve_rows(fac, y, y.copy()),
             "solve_window": lambda: timestep.solve_rows(window, yw, yw.copy()),
             "copies": copies}
    times = {}
    for name, fn in parts.items():
        fn()
        samples = []
        for _ in range(COMPONENT_REPEATS):
            t0 = time.perf_counter()
            fn()
            samples.append(time.perf_counter() - t0)
        times[name] = 1e6 * float(np.median(samples))
    for name in ("residual_global", "residual_window"):  # each repeat copies its inputs
        times[name] = max(times[name] - times["copies"], 0.0)
    times.pop("copies")
    times["unknowns"] = nf
    times["window_unknowns"] = q - p
    # what the predictor leaves: the largest out-of-balance force outside the window, and how
    # many cable elements had to be evaluated anew rather than updated in one step
    fl = tuple(a.copy() for a in flin)
    timestep.residual(x.copy(), state, out, cab, drop, lin, coef, contact, free, F.copy(), fl,
                      R, N, (0, x.size, 0, nf), timestep.WHOLE)
    outside = np.ones(nf, bool)
    outside[p:q] = False
    times["far_residual_N"] = float(np.max(np.abs(R[outside])))
    times["evaluated_anew"] = int(fl[3][0])
    times["elements"] = int(F.shape[0])
    times["force_tol_N"] = float(ctl[0])
    # the least a whole-line evaluation and solve cost: the evaluation repeated at one
    # position (after the first, every cable element takes its one-step update, the cheapest
    # path), the solve into an array of its own, no copies between repeats; the fastest repeat
    xf, Ff, flf = copies()
    timestep.residual(xf, state, out, cab, drop, lin, coef, contact, free, Ff, flf, R, N,
                      (0, x.size, 0, nf), timestep.WHOLE)
    into = np.empty(nf)
    least = {"residual_global_least": lambda: timestep.residual(
                 xf, state, out, cab, drop, lin, coef, contact, free, Ff, flf, R, N,
                 (0, x.size, 0, nf), timestep.WHOLE),
             "solve_global_least": lambda: timestep.solve_rows(fac, y, into)}
    best = dict.fromkeys(least, float("inf"))
    for round_ in range(LEAST_ROUNDS):
        if round_:
            time.sleep(1.0)
        for name, fn in least.items():
            for _ in range(LEAST_REPEATS):
                t0 = time.perf_counter()
                fn()
                best[name] = min(best[name], time.perf_counter() - t0)
    times.update({name: 1e6 * b for name, b in best.items()})
    times.update(trial_shares(captured["calls"]))
    return times


def trial_shares(calls) -> dict:
    """Of the trials ``calls`` = [(evaluations, local evaluations), ...] of a run (what
    ``timestep.newton`` returns): how many, the share whose first increment was local (the
    predictor within the tolerance outside the window: every increment local) and the share
    that converged at the predictor (one evaluation, no increment)."""
    import numpy as np

    c = np.array(calls, dtype=float).reshape(-1, 2)
    return {"trials": int(c.shape[0]),
            "first_local_share": float(np.mean((c[:, 0] > 1) & (c[:, 1] == c[:, 0] - 1))),
            "converged_at_predictor_share": float(np.mean(c[:, 0] == 1))}


def split_sentence(compiled_ms: float, step_ms: float, anew: int) -> str:
    """What the parts timed alone (``compiled_ms`` a step) leave of the plain run's step. Alone,
    each part runs on fresh copies of the captured trial's inputs, and every global evaluation
    is timed as the one at the predictor (``anew`` cable elements evaluated anew): when that
    adds up to more than the step, the parts cost less inside the run, and no rest is left to
    name."""
    if compiled_ms <= step_ms:
        return (f"Together {compiled_ms:.3f} ms of the plain run's {step_ms:.3f} ms per step. "
                f"The rest, {step_ms - compiled_ms:.3f} ms, is the Woodbury corrections, the "
                "Python around the solve (predictor, coupling step, pantograph, loop) and what "
                "the parts cost more inside the run than alone (caches shared with everything "
                "else).")
    return (f"Together {compiled_ms:.3f} ms, more than the plain run's {step_ms:.3f} ms per "
            "step: alone, each part runs on fresh copies of the captured trial's inputs, and "
            "every global evaluation is timed as the one at the predictor, where "
            f"{anew} cable elements are evaluated anew; inside the run the parts cost less "
            "than that. The table gives their proportions; the Python around the solve is in "
            "the cProfile table above.")


def _floor_lines(us: dict, dt: float, plain_ms: float) -> list[str]:
    """What the scheme cannot go below on one core: the least cost of the whole-line parts
    (``_components``) times how often a trial needs them at least; beside the plain run's
    step (``plain_ms``), which must cost more than that floor."""
    if "first_local_share" not in us:  # a report from before these were measured
        return []
    share = us["first_local_share"]  # these trials need one whole-line evaluation at least
    res, solve = us["residual_global_least"], us["solve_global_least"]
    floor = ((1.0 - share) * (2.0 * res + solve) + share * res) / 1e3
    budget = 1e3 * dt
    return [
        f"A trial whose predictor leaves more than the tolerance outside the window needs at "
        f"least two evaluations of the whole line's residual (at the predictor, and after the "
        f"global solve has moved the line) and one global solve. In the profile run that was "
        f"{100 * (1.0 - us['first_local_share']):.1f} % of its {us['trials']} trials (in "
        f"{100 * us['first_local_share']:.1f} % the first increment was local, and in "
        f"{100 * us['converged_at_predictor_share']:.1f} % the predictor itself was within the "
        f"tolerance). Those parts at their least cost (an evaluation of the whole line with "
        f"every cable element on its one-step update {res:.0f} µs, a global solve "
        f"{solve:.0f} µs: the fastest of {LEAST_ROUNDS} x {LEAST_REPEATS} calls on the "
        f"captured trial, nothing copied between them), 2 x {res:.0f} + {solve:.0f} µs, and one "
        f"evaluation for the others, take **{floor:.3f} ms of the {budget:.3f} ms** that a "
        f"step may take in real time, on the mean over the trials (the whole step of the plain "
        f"run of this stretch took {plain_ms:.3f} ms in the same child): on one "
        f"core this scheme cannot go above a real-time factor of {budget / floor:.2f} on this "
        f"line, before the window's iterations, the Woodbury corrections, the pantograph and "
        f"the Python around them. The same share bounds the Newton iterations: a mean of 1.5 "
        f"per trial would need the predictor itself to converge in at least half of the "
        f"trials.",
        "",
    ]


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
           vt_case: dict | None = None, reference: tuple[list[dict], str] = ([], ""),
           scaling: list[dict] = (), extra_sections: list[list[str]] = (),
           pairs: list[dict] = (), alone: list[dict] = ()) -> str:
    """The text of BENCHMARKS.md from the children's results (``load``: the 1-minute load
    average before and after the runs)."""
    first = cases[0]
    own = cases + [r for r in alone if not r["reference"]] + [prof_case]  # this tree's runs
    sources = sorted({r["source"] for r in own})
    shared = [r for r in own if _cpu_share(r) < FULL_CORE_SHARE]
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
        _probe_line(own + [r for r in alone if r["reference"]] + list(reference[0])
                    + ([vt_case] if vt_case is not None else [])),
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
        "only. Coupling iterations are catenary trials per step; Newton iterations (residual "
        "evaluations) are counted per catenary trial; unknowns are the catenary's free DOFs. "
        "Peak memory is the child's maximum resident set size "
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
        lines += [f"**The machine was busy:** {len(shared)} of the {len(own)} runs had "
                  f"less than {100 * FULL_CORE_SHARE:.0f} % of its core (lowest "
                  f"{100 * min(_cpu_share(r) for r in shared):.0f} %), so their wall times, and "
                  "the real-time factors, are pessimistic.", ""]
    lines += [
        "## Time per scenario",
        "",
        "| scenario | stretch [m] | simulated [s] | wall [s] | real-time factor "
        "| RTF on CPU time | ms/step | coupling it./step | Newton it./trial | unknowns "
        "| peak RSS [MiB] | CPU share [%] |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in cases:
        run = r["run"]
        name = f"`{r['scenario']}`"
        lines.append(
            f"| {name} | {r['stretch_m'][0]:g}-{r['stretch_m'][1]:g} | {run['sim_s']:.3f} "
            f"| {run['wall_s']:.1f} | {run['rtf']:.3f} | {_cpu_rtf(r):.3f} "
            f"| {run['ms_per_step']:.2f} "
            f"| {run['iterations_mean']:.2f} | {r['newton_per_trial']:.2f} "
            f"| {run['n_unknowns']} "
            f"| {r['peak_rss_mib']:.0f} | {100 * _cpu_share(r):.0f} |")
    lines.append("")
    lines += [f"- `{r['scenario']}` stopped early: {r['failure']}" for r in own
              if r["failure"] is not None]
    medians = _alone_medians(alone)
    lines += _target_lines(cases, prof_case, medians)
    lines += _alone_lines(alone, medians)
    lines += _reference_lines(cases, reference, vt_case, medians)
    if vt_case is not None:
        lines += _vehicle_track_lines(vt_case, cases, medians)
    lines += _scaling_lines(scaling)
    lines += _second_pantograph_lines(pairs)
    lines += _profile_lines(prof_case)
    for section in extra_sections:
        lines += section
    return "\n".join(lines) + "\n"


def _probe_line(runs: list[dict]) -> str:
    """The spread of the host's speed over the benchmark (``host_probe`` in every run)."""
    probes = [p for r in runs for p in r["probe_ms"]]
    return (f"- host speed: a fixed loop of pure Python arithmetic ({PROBE_LOOP} iterations, "
            "`bench.host_probe`), timed in each run's process before and after the run, took "
            f"{min(probes):.1f} to {max(probes):.1f} ms ({max(probes) / min(probes):.2f} times "
            "the least) over the benchmark's runs: the host's other machines share its cores, "
            "and every figure below moved with its speed")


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


def _alone_medians(alone: list[dict]) -> dict:
    """{(scenario, reference): (median real-time factor, median ms per step, runs)} of the runs
    alone (``_alone_jobs``)."""
    import numpy as np

    groups: dict = {}
    for r in alone:
        groups.setdefault((r["scenario"], r["reference"]), []).append(r)
    return {key: (float(np.median([r["run"]["rtf"] for r in runs])),
                  float(np.median([r["run"]["ms_per_step"] for r in runs])), runs)
            for key, runs in groups.items()}


def _alone_lines(alone: list[dict], medians: dict) -> list[str]:
    """The real-time targets measured alone: each run, the median, the reference's."""
    if not alone:
        return []
    n = len(medians[(alone[0]["scenario"], False)][2])
    lines = ["## Real time, alone on one core", "",
             "The scenarios of the real-time targets, each run "
             f"{'once' if n == 1 else f'{n} times'} by itself on core "
             f"{alone[0]['cpus'][0]} after the cases above, with nothing else of the benchmark "
             "running (the other core idle of it), and the reference code's runs between this "
             "tree's. The host is shared with other machines, whose load slows a run now and "
             "then: the verdict is on the median.", "",
             "| scenario | stretch [m] | real-time factor, each run | median | ms/step, median "
             "| reference: each run | reference: median | now / reference | CPU share [%], "
             "lowest | host probe [ms], each run | real-time factor >= 1 |",
             "|---|---|---|---:|---:|---|---:|---:|---:|---|---|"]
    for (name, is_ref), (rtf, ms, runs) in medians.items():
        if is_ref:
            continue
        ref = medians.get((name, True))
        share = min(_cpu_share(r) for r in runs + (ref[2] if ref else []))
        each = ", ".join(f"{r['run']['rtf']:.3f}" for r in runs)
        probes = ", ".join(f"{sum(r['probe_ms']) / 2:.1f}" for r in runs)
        ref_each = ", ".join(f"{r['run']['rtf']:.3f}" for r in ref[2]) if ref else "-"
        lines.append(
            f"| `{name}` | {runs[0]['stretch_m'][0]:g}-{runs[0]['stretch_m'][1]:g} | {each} "
            f"| **{rtf:.3f}** | {ms:.3f} | {ref_each} | {f'{ref[0]:.3f}' if ref else '-'} "
            f"| {f'{rtf / ref[0]:.2f}' if ref else '-'} | {100 * share:.0f} | {probes} "
            f"| {_met(rtf >= TARGET_RTF)} |")
    return lines + ["", "The host probe is the mean of `bench.host_probe` before and after each "
                    "of this tree's runs (Machine, above): a slower probe, a slower host.", ""]


def _target_lines(cases: list[dict], prof_case: dict, medians: dict) -> list[str]:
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
        by_itself = medians.get((TARGET_SCENARIO, False))
        verdict = "" if by_itself is None else (
            f"Measured alone on one core (the median of {len(by_itself[2])} runs, next "
            f"section): **{by_itself[0]:.3f}** ({by_itself[1]:.2f} ms per step of "
            f"{1e3 * target[0]['dt']:.2f} ms), **{_status(by_itself[0])}**. ")
        return [f"{goal} {verdict}In the table above, beside another case on the other "
                f"core: {run['rtf']:.3f} ({run['ms_per_step']:.2f} ms per step), "
                f"{_status(run['rtf'])}; on CPU time {_cpu_rtf(target[0]):.3f}. For "
                f"comparison, {reference}.", ""]
    return [f"{goal} The whole line is not run by `--quick`; {reference}: "
            f"**{_status(alone['rtf'])}** on that stretch.", ""]


def _vehicle_track_lines(vt: dict, cases: list[dict], medians: dict) -> list[str]:
    r = vt["run"]
    lines = ["## The vehicle and track", "",
             f"The vehicle-track subsystem of `{vt['scenario']}` alone (10-DOF vehicle on the "
             f"moving track window, {r['n_dof']} DOFs, Zhai's explicit method in sub-steps of "
             f"{1e6 * r['substep']:.0f} µs inside coupling steps of {1e3 * vt['dt']:.1f} ms), "
             f"{VT_DISTANCE:g} m at 300 km/h, alone on core {vt['cpus'][0]}: the start-up "
             f"(construction, and the first step, whose compiled call initialises numba for "
             f"the process) {r['startup_s']:.2f} s, then {r['steps'] - 1} steps in "
             f"{r['stepping_s']:.2f} s: {r['ms_per_step']:.3f} ms per coupling step, real-time "
             f"factor **{r['rtf']:.2f}** ({r['cpu_rtf']:.2f} on CPU time); target "
             f">= {VT_TARGET_RTF:g} on the cost per coupling step: "
             f"**{'target met' if r['rtf'] >= VT_TARGET_RTF else 'below target'}**. With the "
             f"start-up, {r['sim_s']:.2f} s simulated in {r['wall_s']:.2f} s (real-time factor "
             f"{r['rtf_with_startup']:.2f}): the start-up is paid once per process, in a "
             f"coupled run together with the catenary's."]
    coupled = [c for c in cases if c["scenario"] == COUPLED_SCENARIO and not c["overrides"]]
    if coupled:
        c = coupled[0]["run"]
        by_itself = medians.get((COUPLED_SCENARIO, False))
        rtf, ms, where = (c["rtf"], c["ms_per_step"], "table above") if by_itself is None else (
            by_itself[0], by_itself[1], f"alone on one core, the median of {len(by_itself[2])} "
            f"runs; {c['rtf']:.3f} in the table above, beside another case")
        lines += ["", f"The whole system, `{COUPLED_SCENARIO}` ({where}): real-time factor "
                  f"**{rtf:.3f}**; target >= 1: **{_status(rtf)}**. The catenary takes almost "
                  "all of it: the vehicle-track subsystem costs "
                  f"{100 * r['ms_per_step'] / ms:.0f} % of a coupled step."]
    return lines + [""]


def _met(ok: bool) -> str:
    return "**met**" if ok else "**not met**"


def _reference_lines(cases: list[dict], reference: tuple[list[dict], str],
                     vt: dict | None, medians: dict) -> list[str]:
    """The targets beside the reference code's figures, measured by this invocation."""
    refs, note = reference
    now = {r["scenario"]: r for r in cases}
    was = {r["scenario"]: r for r in refs}
    short = " (short stretch)" if any(r["overrides"] for r in cases) else ""
    lines = ["## Targets against the reference", "",
             f"Reference: {note}. Its runs are children of this invocation, pinned and "
             "scheduled as the cases above (two at a time; for the real-time factor and the ms "
             "per step, alone, between this tree's runs: the medians of the section above), on "
             "the same scenarios and stretches"
             + (" with its own scenario files (without `catenary.lateral_dofs`: it solves the "
                "lateral DOFs)" if refs else "") + ".", "",
             "| target | reference | now | now / reference | met |",
             "|---|---:|---:|---:|---|"]

    def line(label, v_ref, v_now, fmt, ok):
        ratio = f"{v_now / v_ref:.2f}" if v_ref else "-"
        lines.append(f"| {label} | {fmt(v_ref) if v_ref is not None else '-'} | {fmt(v_now)} "
                     f"| {ratio} | {_met(ok(v_now))} |")

    def row(label, key, fmt, ok, scenario):
        n, r = now.get(scenario), was.get(scenario)
        if n is not None:
            line(label, key(r) if r is not None else None, key(n), fmt, ok)

    # the scenarios that the reference ran (without one, those it would have run)
    scenarios = [r["scenario"] for r in refs] or [s for s in REFERENCE_SCENARIOS if s in now]
    main_case = scenarios[0] if scenarios else TARGET_SCENARIO
    # the real-time rows: (label, key of a run and index of _alone_medians' tuple, format, met)
    timing = ((f"real-time factor on one core >= {TARGET_RTF:g}", "rtf",
               lambda v: f"{v:.3f}", lambda v: v >= TARGET_RTF),
              ("ms per step (the time step is 0.5 ms)", "ms_per_step",
               lambda v: f"{v:.2f}", lambda v: v <= 0.5))
    for scenario in scenarios:
        alone_now, alone_ref = medians.get((scenario, False)), medians.get((scenario, True))
        for i, (label, key, fmt, ok) in enumerate(timing):
            label = f"`{scenario}`{short}: {label}"
            if alone_now is not None:  # the medians alone, not the runs beside another case
                line(label, alone_ref[i] if alone_ref is not None else None, alone_now[i],
                     fmt, ok)
            else:
                row(label, lambda r, key=key: r["run"][key], fmt, ok, scenario)
    row(f"`{main_case}`{short}: Newton iterations per trial <= {NEWTON_TARGET:g}",
        lambda r: r["newton_per_trial"], lambda v: f"{v:.2f}", lambda v: v <= NEWTON_TARGET,
        main_case)
    row(f"`{main_case}`{short}: coupling iterations per step stay 1.00",
        lambda r: r["run"]["iterations_mean"], lambda v: f"{v:.2f}",
        lambda v: round(v, 2) == 1.0, main_case)
    row(f"`{main_case}`{short}: peak memory < {MEMORY_TARGET_MIB:g} MiB",
        lambda r: r["peak_rss_mib"], lambda v: f"{v:.0f}", lambda v: v < MEMORY_TARGET_MIB,
        main_case)
    if vt is not None:
        lines.append(f"| vehicle-track alone (`{vt['scenario']}`): real-time factor >= "
                     f"{VT_TARGET_RTF:g} (stepping) | - | {vt['run']['rtf']:.2f} | - "
                     f"| {_met(vt['run']['rtf'] >= VT_TARGET_RTF)} |")
    lines += ["| with the second core: real-time factor >= 2 (stretch) | - | no two-core mode "
              "| - | **not met** |", ""]
    if not refs:
        lines += ["No reference ran, so its column is empty.", ""]
    return lines


def _second_pantograph_lines(pairs: list[dict]) -> list[str]:
    """The cost per step of the second pantograph: each double run against the single one
    that ran after it (``_pair_jobs``), ratio by ratio."""
    if not pairs:
        return []
    import numpy as np

    lines = ["## The cost of a second pantograph", "",
             "Each scenario with two pantographs 200 m apart against its leading pantograph "
             "alone on the same line, from the same start to the same end (the stretch of the "
             "leading one); the two in turn, each its own pinned process, run with the cases "
             "above; the ratio of ms per step is taken pair by pair, the table gives medians. "
             "Target: at most "
             f"{100 * (SECOND_TARGET - 1):.0f} % more per step with two pantographs.", "",
             "| scenario | stretch [m] | ms/step, one | ms/step, two | two / one (each pair) "
             "| Newton it./trial, one / two | local it./trial, one / two | CPU share [%] "
             "| met |", "|---|---|---:|---:|---|---|---|---|---|"]
    unsure = []
    for name in dict.fromkeys(r["scenario"] for r in pairs):
        rows = [r for r in pairs if r["scenario"] == name]
        two, one = rows[0::2], rows[1::2]
        ratios = [a["run"]["ms_per_step"] / b["run"]["ms_per_step"] for a, b in zip(two, one)]
        ratio = float(np.median(ratios))
        spread = max(ratios) / min(ratios)
        verdict = _met(ratio <= SECOND_TARGET)
        if spread > PAIR_SPREAD_LIMIT:
            verdict = "**no verdict**"
            unsure.append(f"- `{name}`: its pairs spread by {spread:.2f} times (largest ratio "
                          f"over smallest), more than {PAIR_SPREAD_LIMIT:g}: the host's speed "
                          "moved within the pairs, and their median is no verdict.")
        ms = [float(np.median([r["run"]["ms_per_step"] for r in g])) for g in (one, two)]
        share = min(_cpu_share(r) for r in rows)
        lines.append(
            f"| `{name}` | {one[0]['stretch_m'][0]:g}-{one[0]['stretch_m'][1]:g} "
            f"| {ms[0]:.3f} | {ms[1]:.3f} | **{ratio:.3f}** "
            f"({', '.join(f'{q:.3f}' for q in ratios)}) "
            f"| {one[0]['newton_per_trial']:.2f} / {two[0]['newton_per_trial']:.2f} "
            f"| {one[0]['local_per_trial']:.2f} / {two[0]['local_per_trial']:.2f} "
            f"| {100 * share:.0f} | {verdict} |")
    lines += [""] + (unsure + [""] if unsure else [])
    lines += ["What the second pantograph adds to a step: its Newton window (a local "
              "iteration solves and evaluates each window), the iterations that the far field "
              "of either contact calls for, the column J0^-1 c of each contact node it reaches, "
              "and its pantograph (and car) model.", ""]
    return lines


def _scaling_lines(scaled: list[dict]) -> list[str]:
    """How the step's cost and the memory grow with the line's length."""
    if not scaled:
        return []
    import numpy as np

    rows = sorted(scaled, key=lambda r: r["run"]["n_unknowns"])
    lines = ["## How the cost grows with the line", "",
             f"`{TARGET_SCENARIO}` with its line repeated to more 60 m spans "
             "(`catenary.n_spans`) and the same stretch, x = "
             f"{SCALING_STRETCH['simulation.start_position']:g}-"
             f"{SCALING_STRETCH['simulation.end_position']:g} m, simulated on each; run with "
             "the cases above.", "",
             "| spans | line [m] | unknowns | ms/step | µs/step per 1000 unknowns "
             "| peak RSS [MiB] | Newton it./trial | CPU share [%] |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        n, u = r["overrides"]["catenary.n_spans"], r["run"]["n_unknowns"]
        lines.append(f"| {n} | {60 * n} | {u} | {r['run']['ms_per_step']:.3f} "
                     f"| {1e6 * r['run']['ms_per_step'] / u:.1f} | {r['peak_rss_mib']:.0f} "
                     f"| {r['newton_per_trial']:.2f} | {100 * _cpu_share(r):.0f} |")
    lines.append("")
    if len(rows) >= 2:
        u = np.array([r["run"]["n_unknowns"] for r in rows], float)
        ms = np.array([r["run"]["ms_per_step"] for r in rows])
        rss = np.array([r["peak_rss_mib"] for r in rows])
        (a, b), (c, d) = np.polyfit(u, ms, 1), np.polyfit(u, rss, 1)
        worst = float(np.max(np.abs(a * u + b - ms) / ms))
        lines += [f"Least-squares lines: ms/step = {1e3 * a:.4f} per 1000 unknowns "
                  f"{'+' if b >= 0 else '-'} {abs(b):.3f} "
                  f"(the largest deviation of a row from it: {100 * worst:.0f} %); peak RSS = "
                  f"{1e3 * c:.2f} MiB per 1000 unknowns + {d:.0f} MiB (the interpreter and "
                  "its libraries).", ""]
    return lines


def _profile_lines(c: dict) -> list[str]:
    p = c["profile"]
    steps = p["run"]["steps"]
    total = p["total_s"]
    stepping = total - p["setup_s"]
    us = p["components_us"]
    ev, loc = p["run"]["newton_iterations_mean"], p["run"]["newton_local_mean"]
    # an increment follows every evaluation but a trial's last; the local ones are as many
    # as the local evaluations
    per_trial = {"global residual evaluations": (ev - loc, us["residual_global"]),
                 "residual evaluations on the window": (loc, us["residual_window"]),
                 "global banded solves": (max(ev - 1.0 - loc, 0.0), us["solve_global"]),
                 "banded solves on the window": (loc, us["solve_window"])}
    tps = p["run"]["iterations_mean"]  # catenary trials per step
    compiled = sum(n * t for n, t in per_trial.values()) * tps / 1e3
    ms = c["run"]["ms_per_step"]
    lines = [
        f"## Profile of `{c['scenario']}`, x = {c['stretch_m'][0]:g}-{c['stretch_m'][1]:g} m",
        "",
        f"cProfile of one run of {p['run']['sim_s']:.3f} s simulated ({steps} steps) in a pinned "
        f"child: {total:.2f} s profiled, {p['setup_s']:.2f} s of it building the line. Under the "
        f"profiler a step took {1e3 * stepping / steps:.2f} ms against {ms:.2f} ms in a plain "
        f"run of the same stretch in the same child (CPU share {100 * _cpu_share(c):.0f} %). "
        "The catenary's Newton solve of a trial is one compiled call (`timestep.newton`), "
        "which cProfile sees whole; the second table splits it.",
        "",
        "| function | calls | tottime [s] | % of total | per call [µs] |",
        "|---|---:|---:|---:|---:|",
    ]
    for row in p["top"]:
        lines.append(f"| `{row['function']}` | {row['calls']} | {row['tottime_s']:.3f} "
                     f"| {100 * row['tottime_s'] / total:.1f} "
                     f"| {_us(row['tottime_s'], row['calls']):.1f} |")
    lines += [
        "",
        "Inside the Newton solve: each compiled part timed alone on the arguments of a trial "
        f"400 steps into the same stretch (medians of {COMPONENT_REPEATS}; {us['unknowns']} "
        f"unknowns, {us['window_unknowns']} of them in the window around the pantograph), "
        f"times how often the run did it ({tps:.2f} trials per step):",
        "",
        "| part | per trial | µs each | ms per step |",
        "|---|---:|---:|---:|",
    ]
    for name, (n, t_us) in per_trial.items():
        lines.append(f"| {name} | {n:.2f} | {t_us:.0f} | {n * t_us * tps / 1e3:.3f} |")
    lines += [
        "",
        split_sentence(compiled, ms, us["evaluated_anew"]),
        "",
        "## What is left between this and real time",
        "",
        *_floor_lines(us, c["dt"], ms),
        f"On the captured state the predictor leaves {us['far_residual_N']:.3f} N of "
        f"out-of-balance force outside the window, against the tolerance of "
        f"{us['force_tol_N']:g} N, and {us['evaluated_anew']} of the {us['elements']} cable "
        "elements had to be evaluated anew there (the rest took the one-step update). So "
        "every step needs a residual evaluation of the whole line at the predictor and a "
        "global solve; the line moved everywhere by that solve, so the next evaluation is "
        "also of the whole line, and only after it can the iterations stay in the window. "
        "Both global parts are linear in the line's length (the table above). What would "
        "close the gap: the second core (the two wires' elements in two threads, the "
        "vehicle-track in parallel with the catenary), a far-field correction cheaper than a "
        "banded solve of the whole line, and fewer passes over the arrays in the residual.",
        "",
    ]
    return lines
