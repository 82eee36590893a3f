"""The recorders and viewers of a run, from the command line or from ROS parameters.

``railcat run`` calls ``add_run_arguments`` on its sub-parser and ``observers_from_args``; the
graph's coupler node calls ``make_observers`` with the same values read from its parameters.
What each observer writes is described in ``recording`` (MCAP) and ``viewer`` (Rerun).

Defaults: ``--record`` without a path writes ``<out>/recordings/<scenario name>/`` (a rosbag2
directory; an earlier recording there is replaced); ``--rerun save`` writes
``<out>/<scenario name>.rrd``; geometry at 50 Hz of simulation time, scalars every step; the
viewer exaggerates the vertical deformation 20x (display only).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .offload import Offloaded
from .recording import DEFAULT_GEOMETRY_HZ, McapRecorder, ObserverError, stride
from .viewer import (DEFAULT_ADDRESS, DEFAULT_EXAGGERATION, DEFAULT_WEB_PORT, MODES, RerunView,
                     RerunViewer)

RECORDINGS_DIR = "recordings"

__all__ = ["ObserverError", "add_run_arguments", "finish", "make_observers",
           "observers_from_args", "written_paths"]


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The recording and viewer options of ``railcat run``."""
    g = parser.add_argument_group("recording and viewer")
    g.add_argument("--record", metavar="PATH", nargs="?", type=Path, const=True, default=None,
                   help="write an MCAP recording (a rosbag2 directory) to PATH (default "
                        f"<out>/{RECORDINGS_DIR}/<scenario name>)")
    add_viewer_arguments(g)
    g.add_argument("--geometry-hz", metavar="HZ", type=float, default=DEFAULT_GEOMETRY_HZ,
                   help="rate of the deformed-line geometry in the recording and the viewer, "
                        f"per second of simulation time (default {DEFAULT_GEOMETRY_HZ:g})")
    g.add_argument("--scalar-hz", metavar="HZ", type=float, default=None,
                   help="rate of the scalar topics in the recording (default: every step)")
    g.add_argument("--inline-observers", action="store_true",
                   help="write the recording and the viewer's data in the stepping process "
                        "itself, not in a process of their own (slower; for comparison)")


def add_viewer_arguments(g) -> None:
    """``--rerun``, ``--rerun-address``, ``--exaggeration`` (shared with ``railcat replay``)."""
    g.add_argument("--rerun", choices=MODES, default=None,
                   help="show the run in Rerun: spawn a viewer, serve it (gRPC on "
                        f"{DEFAULT_ADDRESS} unless --rerun-address), connect to a viewer, or "
                        "save an .rrd beside the other outputs")
    g.add_argument("--rerun-address", metavar="ADDR", default=None,
                   help="HOST:PORT (or a rerun+http://HOST:PORT/proxy URL) to serve on or "
                        f"connect to, or the port a spawned viewer listens on (default "
                        f"{DEFAULT_ADDRESS})")
    g.add_argument("--rerun-web-port", metavar="PORT", type=int, default=DEFAULT_WEB_PORT,
                   help="with --rerun serve: the port of the web viewer it hosts over HTTP "
                        f"(default {DEFAULT_WEB_PORT})")
    g.add_argument("--exaggeration", metavar="E", type=float, default=DEFAULT_EXAGGERATION,
                   help="vertical exaggeration of the deformation in the viewer, display only "
                        f"(default {DEFAULT_EXAGGERATION:g})")


def observers_from_args(args: argparse.Namespace, out_dir: Path, scenario,
                        scenario_text: str | None = None) -> list:
    """The observers that ``railcat run``'s options ask for (none by default); a recording
    holds ``scenario_text`` (``outputs.scenario_record``: the overrides noted) or else the
    scenario's own text."""
    return make_observers(out_dir, scenario, record=getattr(args, "record", None),
                          rerun=getattr(args, "rerun", None),
                          rerun_address=getattr(args, "rerun_address", None),
                          geometry_hz=getattr(args, "geometry_hz", DEFAULT_GEOMETRY_HZ),
                          scalar_hz=getattr(args, "scalar_hz", None),
                          exaggeration=getattr(args, "exaggeration", DEFAULT_EXAGGERATION),
                          web_port=getattr(args, "rerun_web_port", DEFAULT_WEB_PORT),
                          scenario_text=scenario_text,
                          offload=not getattr(args, "inline_observers", False),
                          finish_later=True)


def make_observers(out_dir: Path, scenario, *, record: Path | str | bool | None = None,
                   rerun: str | None = None, rerun_address: str | None = None,
                   geometry_hz: float | None = DEFAULT_GEOMETRY_HZ,
                   scalar_hz: float | None = None,
                   exaggeration: float = DEFAULT_EXAGGERATION,
                   web_port: int = DEFAULT_WEB_PORT,
                   scenario_text: str | None = None, offload: bool = True,
                   finish_later: bool = False) -> list:
    """Observers for a run of ``scenario`` writing under ``out_dir``.

    ``record``: None/False/"" none, True the default path, else the recording's path;
    ``rerun``: None/"" none, else one of ``viewer.MODES``. Raises ``ObserverError`` with a
    one-line message for options that cannot work. Each observer's ``path`` (where it has one)
    says where it writes. With ``offload`` (the default) they run in a process of their own
    (``offload.Offloaded``), made and checked here first; with ``finish_later`` too, their
    files are complete only after ``finish(observers)``, not already at ``end``."""
    out_dir = Path(out_dir)
    dt = scenario.simulation.time_step
    observers = []
    if record:
        path = out_dir / RECORDINGS_DIR / scenario.name if record is True else Path(record)
        observers.append(McapRecorder(path, dt, geometry_hz, scalar_hz, scenario_text))
    if rerun:
        save = out_dir / f"{scenario.name}.rrd" if rerun == "save" else None
        view = RerunView(rerun, save_path=save, address=rerun_address,
                         exaggeration=exaggeration, name=scenario.name, web_port=web_port)
        viewer = RerunViewer(view, stride(geometry_hz, dt))
        viewer.path = save
        observers.append(viewer)
    return [Offloaded(observers, finish_later)] if offload and observers else observers


def finish(observers) -> None:
    """Wait until every observer's files are complete (``make_observers``' ``finish_later``)."""
    for o in observers:
        done = getattr(o, "finish", None)
        if done is not None:
            done()


def written_paths(observers) -> list[Path]:
    """The files and directories the observers write (for the "wrote" line)."""
    inner = [i for o in observers for i in getattr(o, "observers", [o])]
    return [o.path for o in inner if getattr(o, "path", None) is not None]
