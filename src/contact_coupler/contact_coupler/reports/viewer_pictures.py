"""The README's pictures of the viewer: a run streamed to a headless Rerun viewer, captured.

    python -m contact_coupler.reports.viewer_pictures [--out docs/screenshots]

Runs ``seed-300`` over x = 0-144 m (``railcat run --rerun connect``) to a headless viewer
(software Vulkan, as the viewer tests), waits until the viewer holds the run's last step,
moves the time cursor to when the pantograph passes ``AT_X`` and saves the whole window
(``seed-300.png``) and the contact wire's elevation view (``elevation.png``).
"""

from __future__ import annotations

import argparse
import csv
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ..viewer import ELEVATION_VIEWS, TIMELINE, rerun_binary

SCENARIO = "seed-300"
STRETCH = ("simulation.start_position=0", "simulation.end_position=144",
           "evaluation.first_span=2", "evaluation.last_span=2")
AT_X = 110.0  # m: where the pantograph is in the pictures
LOAD_TIMEOUT_S = 120.0


def _tool(name: str) -> str:
    tool = Path(sys.executable).with_name(name)
    return str(tool) if tool.exists() else (shutil.which(name) or name)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _timeline_end(client) -> int | None:
    state = client.get_state()
    for rec in state.recordings:
        if rec.store_id == state.active_recording:
            return next((tl.end for tl in rec.timelines if tl.name == TIMELINE), None)
    return None


def main(argv: list[str] | None = None) -> int:
    from rerun.experimental import ViewerClient

    p = argparse.ArgumentParser(prog="viewer_pictures", description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("docs/screenshots"))
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    port = _free_port()
    client = ViewerClient.spawn(headless=True, port=port, executable_path=rerun_binary())
    try:
        with tempfile.TemporaryDirectory() as tmp:
            sets = [a for kv in STRETCH for a in ("--set", kv)]
            subprocess.run([_tool("railcat"), "run", SCENARIO, "--out", tmp, *sets, "--quiet",
                            "--rerun", "connect", "--rerun-address", f"127.0.0.1:{port}"],
                           check=True, stdout=subprocess.DEVNULL)
            with open(Path(tmp) / "timeseries.csv") as f:
                rows = list(csv.DictReader(f))
        want = round(float(rows[-1]["t_s"]) * 1e9)
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        while (_timeline_end(client) or -1) < want:
            if time.monotonic() > deadline:
                raise SystemExit("the viewer did not receive the whole run")
            time.sleep(0.2)
        t = next(float(r["t_s"]) for r in rows if float(r["x_m"]) >= AT_X)
        client.set_time(TIMELINE, duration=t, play_state="paused")
        client.save_screenshot(str((args.out / f"{SCENARIO}.png").resolve()))
        view = next(v for v in client.get_state().views
                    if v.name == ELEVATION_VIEWS["contact_wire"])
        client.save_screenshot(str((args.out / "elevation.png").resolve()), view_id=view.view_id)
    finally:
        client.quit()
    print(f"wrote {args.out / (SCENARIO + '.png')}, {args.out / 'elevation.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
