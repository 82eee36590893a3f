"""The ``railcat`` command: list the scenarios, run one, validate, benchmark.

    railcat scenarios
    railcat run SCENARIO [--out DIR] [--set KEY=VALUE ...] [--quiet]
    railcat validate [--quick]          (contact_coupler.reports.validation)
    railcat bench [--quick]             (contact_coupler.reports.bench)
    railcat sweep FILE [--workers N] [--backend local|dask] [--scheduler ADDR] [--out DIR]
    railcat study NAME|all [--workers N] [--backend ...] [--out DIR]   (contact_coupler.studies)

``run`` simulates SCENARIO (a built-in name or the path of a YAML file; ``--set`` overrides a
dotted key with a value read by ``yaml.safe_load``) and writes its outputs (``outputs``) to DIR
(default ``recordings/<scenario name>``). This module is the command line only: its parsing,
and the handlers that call the modules doing the work.

Every command treats SIGTERM as Ctrl-C (``interrupts``). Exit status (``errors``): 0 done; 1
the run stopped early (or its outputs could not be written); 2 a bad command line or scenario;
130 interrupted (SIGINT or SIGTERM).
"""

from __future__ import annotations

import os

# One BLAS thread: the banded solves of a step are too small to share, and a second thread
# only competes with the other runs of a sweep (set before numpy is first imported).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import importlib
import sys
from importlib import metadata
from pathlib import Path

from . import interrupts, studies, sweep
from .errors import EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, UsageError, print_error
from .live import add_run_arguments, observers_from_args
from .outputs import run_and_report, scenario_record
from .replay import add_replay_arguments
from .reports import studies_report
from .scenario import ScenarioError, list_scenarios, load_scenario, parse_overrides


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
        print_error(str(e))
        return EXIT_USAGE
    except (KeyboardInterrupt, Exception) as e:
        if not interrupts.from_signal(e):  # also a signal inside a compiled call's callback
            raise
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
                        "parallel runs never meet; with --pantograph external, the "
                        "environment's, so that a node started elsewhere finds the run)")
    p.add_argument("--ros-discovery", metavar="RANGE",
                   choices=("LOCALHOST", "SUBNET", "SYSTEM_DEFAULT"),
                   help="with --graph: ROS_AUTOMATIC_DISCOVERY_RANGE (default LOCALHOST: no "
                        "packet leaves the machine; with --pantograph external, the "
                        "environment's)")
    p.add_argument("--pantograph", choices=("built-in", "external"), default="built-in",
                   help="with --graph: 'external' starts no pantograph and waits for a node on "
                        "the open pantograph interface (docs/pantograph-interface.md)")
    p.add_argument("--startup-timeout", metavar="SECONDS", type=float, default=120.0,
                   help="with --graph: how long to wait for the nodes to become ready "
                        "(default 120)")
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

    for name, helptext, what, arg, arghelp, handler in (
            ("sweep", "run a parameter sweep (contact_coupler.sweep)",
             "Run every point of a sweep file and gather their statistics in one table.",
             "file", "a sweep file (see contact_coupler.sweep)", _cmd_sweep),
            ("study", "run one of the seed's parameter studies (contact_coupler.studies)",
             "Run a study (or all, then write STUDIES.md); write its figures and summary.md.",
             "name", "a study name, or all", _cmd_study)):
        p = commands.add_parser(name, help=helptext, description=what)
        p.add_argument(arg, metavar="STUDY.yaml" if arg == "file" else "NAME", help=arghelp)
        sweep.add_arguments(p)
        p.set_defaults(handler=handler)
        if name == "study":
            p.add_argument("--no-report", dest="report", action="store_false",
                           help="with all: do not rewrite STUDIES.md and docs/studies/")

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
        # imported by name when asked for: a report module may need what a run does not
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

def _cmd_run(args: argparse.Namespace, extra: list[str]) -> int:
    if args.pantograph == "external" and not args.graph:
        raise UsageError("--pantograph external: an external pantograph node talks to the "
                         "ROS 2 graph; add --graph")
    if not args.startup_timeout > 0.0:
        raise UsageError(f"--startup-timeout {args.startup_timeout:g}: must be > 0 seconds")
    s = load_scenario(args.scenario, parse_overrides(args.overrides))
    out = args.out if args.out is not None else Path("recordings") / s.name
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise UsageError(f"--out {str(out)!r}: cannot create the output directory: "
                         f"{e.strerror or e}") from None
    if args.graph:
        # imported only for --graph: rclpy takes a while and an in-process run needs none of it
        from .graph.launcher import run_graph
        return run_graph(args, s, out)
    return run_and_report(s, out, args.overrides, quiet=args.quiet,
                          observers=observers_from_args(
                              args, out, s, scenario_record(s, out, args.overrides)))


# --- railcat sweep / study ---------------------------------------------------------------

def _cmd_sweep(args: argparse.Namespace, extra: list[str]) -> int:
    return sweep.cli(args)


def _cmd_study(args: argparse.Namespace, extra: list[str]) -> int:
    status = studies.cli(args)
    if args.name == "all" and args.report:
        studies_report.main(["--from", str(args.out if args.out is not None
                                           else studies.DEFAULT_ROOT)])
    return status


if __name__ == "__main__":
    sys.exit(main())
