"""The saved Rerun recording renders with the wires visible (headless viewer, software Vulkan).

``rerun --headless --screenshot-to`` draws the .rrd of the shared short-line run
(``test_recording.recorded_run``) with its blueprint; the test counts the pixels drawn in the
contact wire's and the messenger's colours, which the dark background and the grey supports
never have. A cold viewer may capture before its data is loaded: up to three captures.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

sys.path.insert(0, str(Path(__file__).parent))  # importlib mode: the shared run's module
from test_recording import recorded_run, venv_tool  # noqa: E402

from contact_coupler.viewer import COLORS

MIN_PIXELS = 2000  # of 1280x800 logical points at 2x: a wire across the view is ~5000


def wire_pixels(png) -> dict[str, int]:
    rgb = np.asarray(Image.open(png).convert("RGB")).astype(int)
    return {name: int((np.abs(rgb - np.array(COLORS[name])).max(axis=2) < 40).sum())
            for name in ("contact_wire", "messenger")}


def screenshot(rrd, png) -> None:
    r = subprocess.run([venv_tool("rerun"), "--headless", "--bind", "127.0.0.1",
                        "--screenshot-to", str(png), "--window-size", "1280x800", str(rrd)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and png.is_file(), r.stderr[-2000:]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return recorded_run(tmp_path_factory)


def test_headless_screenshot_shows_the_wires(run, tmp_path):
    counts = []
    for attempt in range(3):
        png = tmp_path / f"view{attempt}.png"
        screenshot(run["rrd"], png)
        counts.append(wire_pixels(png))
        if min(counts[-1].values()) >= MIN_PIXELS:
            break
    assert min(counts[-1].values()) >= MIN_PIXELS, f"wire pixels per capture: {counts}"


def test_the_pixel_count_sees_a_blank_view(tmp_path):
    # the check itself: an image of the viewer's background has no wire pixels
    png = tmp_path / "blank.png"
    Image.new("RGB", (64, 64), (13, 13, 13)).save(png)
    assert max(wire_pixels(png).values()) == 0
