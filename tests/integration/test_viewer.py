"""The line drawn by a Rerun viewer: a run streamed to a headless viewer, then captured.

A headless viewer (``rerun --headless``, software Vulkan) keeps its gRPC server: the short-line
run streams to it (``railcat run --rerun connect``), the test waits until the viewer holds the
whole run (its ``sim_time`` timeline reaches the run's last step), pins the time cursor there
and only then asks for one capture of each view. Nothing is retried: the capture is taken of
data known to be loaded. The test counts the pixels drawn in the contact wire's and the
messenger's colours, which the dark background and the grey supports never have, in the 3D
view and in the elevation views. ``--rerun serve`` (a viewer that connects after the run still
gets all of it) and ``--rerun spawn`` (to the viewer already listening on its port) are
checked the same way, on free ports; ``--rerun save`` in ``test_recording_values.py``.
"""

import csv
import os
import re
import signal
import socket
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

sys.path.insert(0, str(Path(__file__).parent))  # importlib mode: the shared run's module
from test_recording import SHORT_LINE, free_port, railcat  # noqa: E402

from contact_coupler.viewer import COLORS, ELEVATION_VIEWS, TIMELINE, rerun_binary

# wire pixels a view must show (a wire across a view of ~1900 x 400 pixels is ~3000; the
# elevation view's strips are thinner but span its width)
MIN_PIXELS = 1000
LOAD_TIMEOUT_S = 60.0


BACKGROUND = np.array([13.0, 13.0, 13.0])  # the viewer's dark theme


def colour_pixels(rgb: np.ndarray, colour) -> int:
    """Pixels of ``colour`` drawn over the background at an opacity of at least a half (the
    bar charts fill their bars at about 0.8): rgb = a colour + (1 - a) background."""
    d, c = rgb - BACKGROUND, np.asarray(colour, float) - BACKGROUND
    a = d @ c / (c @ c)
    off = np.linalg.norm(d - a[..., None] * c, axis=-1)
    return int(((a >= 0.5) & (a <= 1.1) & (off < 25.0)).sum())


def wire_pixels(png) -> dict[str, int]:
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(float)
    return {name: colour_pixels(rgb, COLORS[name]) for name in ("contact_wire", "messenger")}


@pytest.fixture(scope="module")
def viewer():
    from rerun.experimental import ViewerClient

    port = free_port()
    client = ViewerClient.spawn(headless=True, port=port, executable_path=rerun_binary())
    try:
        yield client, port
    finally:
        client.quit()


def sim_time_end_ns(client) -> int | None:
    state = client.get_state()
    for rec in state.recordings:
        if rec.store_id == state.active_recording:
            for tl in rec.timelines:
                if tl.name == TIMELINE:
                    return tl.end
    return None


def wait_for_the_whole_run(client, out: Path) -> int:
    """Poll the viewer until its ``sim_time`` reaches the run's last step; that time [ns]."""
    with open(out / "timeseries.csv") as f:
        want = round(float(list(csv.DictReader(f))[-1]["t_s"]) * 1e9)
    deadline = time.monotonic() + LOAD_TIMEOUT_S
    while (end := sim_time_end_ns(client)) is None or end < want:
        assert time.monotonic() < deadline, (
            f"the viewer's {TIMELINE} ends at {end} ns after {LOAD_TIMEOUT_S:g} s, the run at "
            f"{want} ns")
        time.sleep(0.2)
    assert end == want  # all of the run, and nothing beyond it
    return end


@pytest.fixture(scope="module")
def streamed(viewer, tmp_path_factory):
    """The short-line run streamed to the headless viewer, and the viewer holding all of it."""
    client, port = viewer
    out = tmp_path_factory.mktemp("streamed")
    r = railcat("run", SHORT_LINE, "--out", out, "--rerun", "connect", "--rerun-address",
                f"127.0.0.1:{port}", "--quiet")
    assert r.returncode == 0, r.stderr
    end = wait_for_the_whole_run(client, out)
    t_last = end * 1e-9
    client.set_time(TIMELINE, duration=t_last, play_state="paused")
    return client, out, t_last


def views(client) -> dict[str, object]:
    return {v.name: v for v in client.get_state().views}


def test_the_streamed_run_has_every_view_and_no_view_reports_a_failure(streamed):
    client = streamed[0]
    vs = views(client)
    assert {"line", *ELEVATION_VIEWS.values(), "contact force [N]",
            "uplift [mm]"} <= set(vs), sorted(vs)
    assert all(not v.reports for v in vs.values()), {n: v.reports for n, v in vs.items()}


def capture(client, view, png) -> dict[str, int]:
    client.save_screenshot(str(png), view_id=views(client)[view].view_id)
    return wire_pixels(png)


def test_the_3d_view_draws_both_wires(streamed, tmp_path):
    counts = capture(streamed[0], "line", tmp_path / "line.png")
    assert min(counts.values()) >= MIN_PIXELS, f"wire pixels {counts}"


@pytest.mark.parametrize("wire", sorted(ELEVATION_VIEWS))
def test_each_elevation_view_draws_its_wire_and_the_pantograph(streamed, wire, tmp_path):
    png = tmp_path / f"{wire}.png"
    counts = capture(streamed[0], ELEVATION_VIEWS[wire], png)
    other = "messenger" if wire == "contact_wire" else "contact_wire"
    assert counts[wire] >= MIN_PIXELS and counts[other] == 0, f"wire pixels {counts}"
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(float)
    assert colour_pixels(rgb, COLORS["pantograph"]) > 0, "no pantograph bar"


def test_the_pixel_count_sees_a_blank_view(tmp_path):
    # the check itself: an image of the viewer's background has no wire pixels
    png = tmp_path / "blank.png"
    Image.new("RGB", (64, 64), (13, 13, 13)).save(png)
    assert max(wire_pixels(png).values()) == 0
    # and a pixel of the contact wire's colour at 80 % over it is counted as that wire only
    Image.new("RGB", (8, 8), tuple(int(0.8 * c + 0.2 * 13) for c in COLORS["contact_wire"])
              ).save(png)
    assert wire_pixels(png) == {"contact_wire": 64, "messenger": 0}


def test_serve_keeps_the_run_for_a_viewer_that_connects_afterwards(tmp_path):
    from rerun.experimental import ViewerClient

    port = free_port()
    r = railcat("run", SHORT_LINE, "--out", tmp_path, "--rerun", "serve", "--rerun-address",
                f"127.0.0.1:{port}", "--rerun-web-port", free_port(), "--quiet")
    assert r.returncode == 0, r.stderr
    pid = int(re.search(r"server pid (\d+)", r.stderr).group(1))
    try:
        client = ViewerClient.spawn(headless=True, port=free_port(),
                                    executable_path=rerun_binary())
        try:
            client.open(f"rerun+http://127.0.0.1:{port}/proxy")
            wait_for_the_whole_run(client, tmp_path)
        finally:
            client.quit()
    finally:
        os.kill(pid, signal.SIGTERM)
    # the pid printed is the server's own: killing it frees the port
    deadline = time.monotonic() + 30.0
    while True:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) != 0:
                break
        assert time.monotonic() < deadline, f"port {port} still served after `kill {pid}`"
        time.sleep(0.2)


def test_spawn_streams_to_the_viewer_already_listening_on_its_port(tmp_path):
    # a viewer already listening on the port asked for is reused, not started again (a free
    # port: a developer's own viewer on the default one stays out of the test)
    from rerun.experimental import ViewerClient

    port = free_port()
    client = ViewerClient.spawn(headless=True, port=port, executable_path=rerun_binary())
    try:
        r = railcat("run", SHORT_LINE, "--out", tmp_path, "--rerun", "spawn",
                    "--rerun-address", f"127.0.0.1:{port}", "--quiet")
        assert r.returncode == 0, r.stderr
        wait_for_the_whole_run(client, tmp_path)
    finally:
        client.quit()
