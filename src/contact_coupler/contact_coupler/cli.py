"""The ``railcat`` command: list the scenarios, run one, validate, benchmark.

    railcat scenarios
    railcat run SCENARIO [--out DIR] [--set KEY=VALUE ...] [--quiet]
    railcat validate [--quick]          (contact_coupler.reports.validation)
    railcat bench [--quick]             (contact_coupler.reports.bench)
    railcat sweep FILE [--workers N] [--backend local|dask] [--scheduler ADDR] [--out DIR]
    railcat study NAME|all [--workers N] [--backend ...] [--out DIR]   (contact_coupler.studies)

``run`` simulates SCENARIO (a built-in name or the path of a YAML file; ``--set`` overrides a
dotted key with a value read by ``yaml.safe_load``) and writes to DIR (default
``recordings/<scenario name>``):

- ``stats.json``: the EN 50318 statistics (the keys of ``core.stats.STAT_KEYS``, null when not
  computed), ``run`` (the facade's run information: sim_s, wall_s, rtf, steps, ...),
  ``scenario`` (its name) and ``failure`` (null, or why the run stopped early);
- ``timeseries.csv``: one row per sample (steps + 1 rows), columns ``TIMESERIES_COLUMNS`` and,
  with a vehicle, ``VEHICLE_COLUMNS``; the filtered force is the EN 50318 low-pass
  (``evaluation.cutoff_hz``) of the whole record;
- ``contact_force.png``: raw and filtered force against position, the evaluation window
  shaded, Fm and Fm +- 3 sigma drawn over it;
- ``scenario.yaml``: the scenario text as loaded, the overrides in its comment header.

A run that stops early (divergence, Ctrl-C, SIGTERM) still writes everything computed until then.
Every command treats SIGTERM as Ctrl-C (``interrupts``). Exit status: 0 done; 1 the run stopped
early (or its outputs could not be written); 2 a bad command line or scenario; 130 interrupted
(SIGINT or SIGTERM).
"""

from __future__ import annotations

import os

# One BLAS thread: the banded solves of a step are too small to share, and a second thread
# only competes with the other runs of a sweep (set before numpy is first imported).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import json
import math
import shlex
import sys
import time
from importlib import metadata
from pathlib import Path

import numpy as np
import yaml

from . import interrupts
from .scenario import ScenarioError, list_scenarios, load_scenario
from .live import add_run_arguments, observers_from_args, written_paths
from .replay import add_replay_arguments

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
TIMESERIES_COLUMNS = ("t_s", "x_m", "contact_force_N", "contact_force_filtered_N",
                      "pan_head_z_m", "contact_wire_z_m")
# added when the scenario has a vehicle (wheel-rail force per wheel on the modelled rail)
VEHICLE_COLUMNS = ("car_body_z_m", "car_body_pitch_rad", "roof_z_m",
                   "wheel_rail_force_1_N", "wheel_rail_force_2_N", "wheel_rail_force_3_N",
                   "wheel_rail_force_4_N")
STATS_FILE, TIMESERIES_FILE, PLOT_FILE, SCENARIO_FILE = (
    "stats.json", "timeseries.csv", "contact_force.png", "scenario.yaml")

# Table labels; the unit comes from the key's suffix (mean_N, contact_loss_pct, ..._mm).
_STAT_LABELS = {
    "mean_N": "mean Fm",
    "std_N": "standard deviation sigma",
    "std_0_5Hz_N": "sigma 0-5 Hz",
    "std_5_20Hz_N": "sigma 5-20 Hz",
    "stat_max_N": "statistical max Fm + 3 sigma",
    "stat_min_N": "statistical min Fm - 3 sigma",
    "max_N": "actual max",
    "min_N": "actual min",
    "contact_loss_pct": "contact loss",
    "uplift_at_support_mm": "max uplift at a support",
}
_UNITS = {"N": "N", "pct": "%", "mm": "mm"}
_BAR_WIDTH = 30


class UsageError(Exception):
    """A command-line mistake other than a scenario's; the message says what would be valid."""


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit status."""
    parser = _parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if extra and args.command not in ("validate", "bench"):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as e:  # argparse has printed the usage message or --help / --version
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    try:
        with interrupts.stop_on_signals():
            return args.handler(args, extra)
    except (ScenarioError, UsageError) as e:
        _error(str(e))
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("\nrailcat: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railcat", description="Railway pantograph-catenary interaction simulator.")
    parser.add_argument("--version", action="version", version=f"railcat {_version()}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = commands.add_parser("scenarios", help="list the built-in scenarios",
                            description="List the built-in scenarios.")
    p.set_defaults(handler=_cmd_scenarios)

    p = commands.add_parser(
        "run", help="simulate a scenario and write its recording",
        description="Simulate a scenario; write stats.json, timeseries.csv, contact_force.png "
                    "and scenario.yaml to the output directory.")
    p.add_argument("scenario", metavar="SCENARIO",
                   help="a built-in scenario name (see `railcat scenarios`) or a YAML file")
    p.add_argument("--out", metavar="DIR", type=Path,
                   help="output directory (default: recordings/<scenario name>)")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
                   help="override a dotted scenario key, e.g. simulation.speed_kmh=280 (VALUE "
                        "is read as YAML); repeatable")
    p.add_argument("--quiet", action="store_true", help="no progress display on stderr")
    p.add_argument("--graph", action="store_true",
                   help="run as the ROS 2 node graph: the catenary, vehicle_track and coupler "
                        "nodes in three processes, in lockstep over topics")
    p.add_argument("--ros-domain", metavar="ID", type=int,
                   help="with --graph: the ROS_DOMAIN_ID to use (default: a free one, so that "
                        "parallel runs never meet)")
    p.add_argument("--ros-discovery", metavar="RANGE", default="LOCALHOST",
                   choices=("LOCALHOST", "SUBNET", "SYSTEM_DEFAULT"),
                   help="with --graph: ROS_AUTOMATIC_DISCOVERY_RANGE (default LOCALHOST: no "
                        "packet leaves the machine)")
    p.add_argument("--partner-timeout", metavar="SECONDS", type=float, default=5.0,
                   help="with --graph: a node silent this long is taken as lost and the run "
                        "stops (default 5)")
    add_run_arguments(p)
    p.set_defaults(handler=_cmd_run)

    p = commands.add_parser(
        "replay", help="republish a recording on ROS 2 topics and/or stream it to Rerun",
        description="Republish an MCAP recording on its ROS 2 topics with its timing, and/or "
                    "stream it to Rerun.")
    add_replay_arguments(p)

    from .sweep import add_commands  # railcat sweep / study (contact_coupler.sweep, .studies)
    add_commands(commands)

    for name, module, what in (("validate", "validation", "run the EN 50318 validation cases"),
                               ("bench", "bench", "time the simulator")):
        p = commands.add_parser(name, help=what, description=f"{what[0].upper()}{what[1:]}.")
        p.add_argument("--quick", action="store_true", help="a shorter, coarser version")
        p.set_defaults(handler=_report_command(module))
    return parser


def _version() -> str:
    try:
        return metadata.version("contact_coupler")
    except metadata.PackageNotFoundError:  # running from a source tree that is not installed
        return "0.1.0"


def _error(message: str) -> None:
    # One line, so that the message reads well in logs and under a progress display.
    one_line = "; ".join(part.strip() for part in message.splitlines() if part.strip())
    print(f"railcat: error: {one_line}", file=sys.stderr)


# --- railcat scenarios -------------------------------------------------------------------

def _cmd_scenarios(args: argparse.Namespace, extra: list[str]) -> int:
    rows = list_scenarios()
    width = max(len("NAME"), *(len(name) for name, _ in rows))
    print(f"{'NAME':<{width}}  DESCRIPTION")
    for name, description in rows:
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


# --- railcat validate / bench ------------------------------------------------------------

def _report_command(module: str):
    def handler(args: argparse.Namespace, extra: list[str]) -> int:
        import importlib
        name = f"contact_coupler.reports.{module}"
        try:
            report = importlib.import_module(name)
        except ImportError as e:
            raise UsageError(f"railcat {args.command} is not available: cannot import {name} "
                             f"({e})") from None
        status = report.main((["--quick"] if args.quick else []) + extra)
        return EXIT_OK if status is None else int(status)
    return handler


# --- railcat run -------------------------------------------------------------------------

def parse_overrides(items: list[str]) -> dict[str, object]:
    """``["a.b=VALUE", ...]`` -> ``{"a.b": yaml.safe_load("VALUE"), ...}`` (later wins)."""
    overrides = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"--set {item!r}: expected KEY=VALUE with a dotted scenario key, "
                             "e.g. --set simulation.speed_kmh=280")
        try:
            overrides[key] = yaml.safe_load(text)
        except yaml.YAMLError as e:
            problem = getattr(e, "problem", None) or str(e)
            raise UsageError(f"--set {key}: {text!r}: not a YAML value ({problem}); quote "
                             "text, e.g. --set 'description=\"my run\"'") from None
    return overrides


def _cmd_run(args: argparse.Namespace, extra: list[str]) -> int:
    s = load_scenario(args.scenario, parse_overrides(args.overrides))
    out = args.out if args.out is not None else Path("recordings") / s.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out {str(out)!r}: cannot create the output directory: "
                         f"{e.strerror or e}") from None
    if args.graph:
        from .graph.launcher import run_graph
        return run_graph(args, s, out)
    return run_and_report(s, out, args.overrides, quiet=args.quiet,
                          observers=observers_from_args(args, out, s))


def run_and_report(s, out: Path, overrides: list[str], quiet: bool = False, link=None,
                   observers=(), banner: str = "") -> int:
    """Run scenario ``s`` (in-process, or through ``link``), print its progress and statistics,
    write the outputs to ``out``; the exit status. Shared by ``railcat run`` and the graph's
    coupler node, so that both report alike."""
    # Imported here: the physics takes a second to import, which a mistyped scenario, `railcat
    # scenarios` and `--version` need not wait for.
    from .simulation import run, speed_ratio

    print(f"railcat run {s.name}: {s.description}")
    print(f"  scenario file    {s.source_path}")
    if overrides:
        print(f"  overrides        {' '.join(overrides)}")
    print(f"  speed            {s.simulation.speed_kmh:g} km/h ({s.speed:.2f} m/s)")
    print(f"  speed ratio v/c  {speed_ratio(s):.3f} (contact-wire wave speed "
          f"{s.catenary.wave_speed:.1f} m/s)")
    if banner:
        print(banner)
    print(f"  output           {out}", flush=True)

    sim = s.simulation
    progress = _Progress(sys.stderr, (sim.end_position - sim.start_position) / s.speed,
                         enabled=not quiet)
    progress(0.0)
    result = run(s, progress=progress, observers=observers, link=link)
    progress.finish(result.run)

    try:
        written = _write_outputs(out, result, overrides)
    except OSError as e:
        _error(f"cannot write the outputs to {out}: {e}")
        return EXIT_FAILED
    _print_statistics(result, bool(overrides))
    print("wrote " + ", ".join(str(p) for p in [*written, *written_paths(observers)]),
          flush=True)
    for line in _open_commands(observers):
        print(line)
    for warning in result.warnings:
        print(f"railcat: WARNING: {warning}", file=sys.stderr)
    if result.failure is None:
        return EXIT_OK
    print(f"railcat: run failed: {result.failure} (outputs hold the {result.run['sim_s']:.4f} s "
          "computed)", file=sys.stderr)
    # The facade reports a Ctrl-C as a failure worded "interrupted ..." rather than raising.
    return EXIT_INTERRUPTED if result.failure.startswith("interrupted") else EXIT_FAILED


class _Progress:
    """Progress of a run on ``stream``: a ``\\r``-updated bar on a terminal, else nothing; and
    a final summary line either way (unless disabled)."""

    def __init__(self, stream, planned_sim_s: float, enabled: bool) -> None:
        self.stream, self.planned_sim_s, self.enabled = stream, planned_sim_s, enabled
        self.live = enabled and stream.isatty()
        self.wall0 = time.perf_counter()
        self.shown = 0  # length of the line on screen

    def __call__(self, fraction: float) -> None:
        if not self.live:
            return
        elapsed = time.perf_counter() - self.wall0
        eta = _clock(elapsed * (1.0 - fraction) / fraction) if fraction > 0 else "--:--"
        filled = round(_BAR_WIDTH * fraction)
        line = (f"[{'#' * filled}{'.' * (_BAR_WIDTH - filled)}] {100 * fraction:3.0f}%  "
                f"t = {fraction * self.planned_sim_s:.3f} / {self.planned_sim_s:.3f} s  "
                f"ETA {eta}")
        self.stream.write("\r" + line.ljust(self.shown))
        self.stream.flush()
        self.shown = len(line)

    def finish(self, run_info: dict) -> None:
        if not self.enabled:
            return
        if self.live:
            self.stream.write("\r" + " " * self.shown + "\r")
        r = run_info
        self.stream.write(
            f"simulated {r['sim_s']:.3f} s in {r['wall_s']:.1f} s: {r['steps']} steps, "
            f"{r['ms_per_step']:.2f} ms/step, real-time factor {r['rtf']:.3f}, "
            f"{r['iterations_mean']:.2f} coupling iterations/step\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    minutes, sec = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{sec:02d}" if hours else f"{minutes:02d}:{sec:02d}"


def _print_statistics(result, overridden: bool = False) -> None:
    """The statistics; for an EN 50318:2002 reference scenario each beside its acceptance
    range, inside or outside (as VALIDATION.md shows them)."""
    from .core.stats import STAT_KEYS
    from .reports.validation import acceptance_ranges, in_range
    from .simulation import evaluation_window

    s = result.scenario
    x0, x1 = evaluation_window(s)
    ranges = acceptance_ranges(s.name)
    print(f"contact force statistics, {_spans(s)} ({x0:g}-{x1:g} m), low-pass "
          f"{s.evaluation.cutoff_hz:g} Hz" + (
              ", beside the EN 50318:2002 acceptance ranges" + (
                  " (of the reference case: this run has overrides)" if overridden else "")
              if ranges else "") + ":")
    if result.stats is None:
        print(f"  no statistics: the run stopped at x = {result.x[-1]:.2f} m, before the end "
              f"of the evaluation window; {STATS_FILE} holds null")
        return
    width = max(len(_STAT_LABELS.get(k, k)) for k in STAT_KEYS)
    n_inside = 0
    for key in STAT_KEYS:
        value, unit = result.stats[key], _UNITS.get(key.rsplit("_", 1)[-1], "")
        shown = "n/a" if value is None else f"{value:10.2f} {unit}"
        line = f"  {_STAT_LABELS.get(key, key):<{width}}  {shown}"
        if ranges and key in ranges:
            lo, hi = ranges[key]
            ok = in_range(value, ranges[key])
            n_inside += ok
            line = f"{line:<{width + 20}}  range {lo:g} - {hi:g}  {'inside' if ok else 'OUTSIDE'}"
        print(line)
    if ranges:
        print(f"  {n_inside} of {len(ranges)} statistics inside their EN 50318:2002 ranges")


def _open_commands(observers) -> list[str]:
    """The commands that open what the observers wrote: the recording and the .rrd."""
    lines = []
    for path in written_paths(observers):
        if path.suffix == ".rrd":
            lines.append(f"open the 3D view:  rerun {path}")
        elif path.is_dir() or path.suffix == ".mcap":
            lines.append(f"replay the recording on ROS 2 (and in Rerun):  "
                         f"railcat replay {path} --rerun spawn")
    return lines


def _spans(s) -> str:
    first, last = s.evaluation.first_span, s.evaluation.last_span
    return f"span {first}" if first == last else f"spans {first}-{last}"


def _write_outputs(out: Path, result, overrides: list[str]) -> list[Path]:
    """Write the four recording files of ``result`` to ``out``; return their paths."""
    from .core.stats import STAT_KEYS, lowpass

    s = result.scenario
    try:
        filtered = lowpass(result.contact_force, 1.0 / s.simulation.time_step,
                           s.evaluation.cutoff_hz)
    except ValueError:
        # The zero-phase filter needs a record longer than its edge padding (a few dozen
        # samples); only a run that stopped in its first steps is that short. The cut-off
        # itself is valid: the scenario checks give at least ten samples per period.
        filtered = np.full(result.contact_force.shape, np.nan)

    stats = result.stats or {}
    doc = {"scenario": s.name, "failure": result.failure,
           **{key: _json_number(stats.get(key)) for key in STAT_KEYS},
           "run": {key: _json_number(value) for key, value in result.run.items()}}
    paths = [out / name for name in (STATS_FILE, TIMESERIES_FILE, PLOT_FILE, SCENARIO_FILE)]
    paths[0].write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")

    columns = [result.t, result.x, result.contact_force, filtered, result.z_head, result.z_wire]
    names = list(TIMESERIES_COLUMNS)
    if result.vehicle is not None:
        v = result.vehicle
        columns += [v["car_body_z"], v["car_body_pitch"], v["roof_z"], v["wheel_rail_forces"]]
        names += VEHICLE_COLUMNS
    np.savetxt(paths[1], np.column_stack(columns), fmt="%.10g", delimiter=",",
               header=",".join(names), comments="")

    _plot(paths[2], result, filtered)
    paths[3].write_text(_scenario_record(s, out, overrides), encoding="utf-8")
    return paths


def _json_number(value):
    """A JSON-safe number: numpy scalars as Python numbers, NaN and infinities as null."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _plot(path: Path, result, filtered) -> None:
    # Figure without pyplot: the Agg canvas, no GUI backend and no global figure state.
    from matplotlib.figure import Figure

    from .simulation import evaluation_window

    s = result.scenario
    x0, x1 = evaluation_window(s)
    fig = Figure(figsize=(10.0, 4.5), layout="constrained")
    ax = fig.subplots()
    ax.axvspan(x0, x1, color="0.92", label=f"evaluation window ({_spans(s)})")
    ax.plot(result.x, result.contact_force, color="0.6", lw=0.6, label="raw")
    ax.plot(result.x, filtered, color="C0", lw=1.2,
            label=f"low-pass {s.evaluation.cutoff_hz:g} Hz")
    if result.stats is not None:
        st = result.stats
        ax.hlines(st["mean_N"], x0, x1, colors="C1", label=f"Fm = {st['mean_N']:.1f} N")
        ax.hlines((st["stat_min_N"], st["stat_max_N"]), x0, x1, colors="C3", linestyles="--",
                  label=f"Fm ± 3σ = {st['stat_min_N']:.1f} / {st['stat_max_N']:.1f} N")
    title = f"{s.name}: contact force at {s.simulation.speed_kmh:g} km/h"
    if result.failure is not None:
        title += f" (run stopped early at x = {result.x[-1]:.2f} m)"
    ax.set(title=title, xlabel="pantograph position x [m]", ylabel="contact force [N]",
           xlim=(s.simulation.start_position, s.simulation.end_position))
    # the run-in onto the anchored end of the line can spike far above the rest; scale to
    # the bulk of the record so the evaluation window stays readable (the CSV has it all)
    finite = result.contact_force[np.isfinite(result.contact_force)]
    if finite.size:
        lo, hi = np.percentile(finite, [0.2, 99.8])
        pad = 0.15 * (hi - lo) + 1.0
        ax.set_ylim(min(0.0, lo - pad), hi + pad)
    ax.legend(loc="upper right", fontsize="small")
    fig.savefig(path, dpi=120)


def _scenario_record(s, out: Path, overrides: list[str]) -> str:
    command = ["railcat", "run", str(out / SCENARIO_FILE)]
    for item in overrides:
        command += ["--set", item]
    lines = [f"# railcat run of scenario {s.name!r}: the scenario text as loaded from",
             f"#   {s.source_path}"]
    if overrides:
        lines.append("# with these overrides applied on top of it (not written into the text):")
        lines += [f"#   --set {item}" for item in overrides]
    else:
        lines.append("# with no overrides.")
    lines += [f"# Reproduce: {shlex.join(command)}", ""]
    return "\n".join(lines) + s.text


if __name__ == "__main__":
    sys.exit(main())
