"""``railcat run --graph --rerun serve`` in a real browser: the served web viewer draws the wires.

The run serves its stream (``rerun --serve-web``: the gRPC proxy and the web viewer over HTTP,
on free ports of 127.0.0.1); as soon as it prints the page's address, headless Chromium
(Debian's, installed by ``make venv``; WebGL through SwiftShader) opens the page with
Playwright and the test watches it while the run goes: it passes once the page shows both
wires (the pixel count of ``test_viewer``), and fails if they have not appeared when the
deadline passes. The browser is kept off the network (ECOSYSTEM flags).
"""

import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))  # importlib mode: the shared modules
from test_recording import SHORT_LINE, free_port, venv_tool  # noqa: E402
from test_viewer import MIN_PIXELS, wire_pixels  # noqa: E402

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SERVE_TIMEOUT_S = 120.0  # until the run prints where it serves (the graph starts first)
DRAW_TIMEOUT_S = 180.0  # until the page shows the wires (the software WebGL is slow, and
# slower still with both cores busy: one capture alone took over 30 s at a load of 10)


def test_the_web_viewer_draws_the_wires_of_a_graph_run(tmp_path):
    from playwright.sync_api import sync_playwright

    grpc, web = free_port(), free_port()
    p = subprocess.Popen([venv_tool("railcat"), "run", str(SHORT_LINE), "--graph", "--out",
                          str(tmp_path / "run"), "--quiet", "--rerun", "serve",
                          "--rerun-address", f"127.0.0.1:{grpc}", "--rerun-web-port", str(web)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(p.stderr), daemon=True)
    reader.start()
    server_pid = None
    try:
        deadline = time.monotonic() + SERVE_TIMEOUT_S
        while not (found := [m for m in map(re.compile(
                r"in a browser at (\S+); server pid (\d+)").search, list(lines)) if m]):
            assert p.poll() is None and time.monotonic() < deadline, "".join(lines)[-2000:]
            time.sleep(0.1)
        url, server_pid = found[0].group(1), int(found[0].group(2))
        assert url.startswith(f"http://127.0.0.1:{web}/?url=")
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
            try:
                # the dark theme, as the native viewer: the pixel count is made for it
                page = browser.new_page(viewport={"width": 1280, "height": 800},
                                        color_scheme="dark")
                page.goto(url, timeout=1e3 * DRAW_TIMEOUT_S)
                deadline = time.monotonic() + DRAW_TIMEOUT_S
                while True:
                    png = tmp_path / "page.png"
                    page.screenshot(path=str(png), timeout=1e3 * DRAW_TIMEOUT_S)
                    counts = wire_pixels(png)
                    if min(counts.values()) >= MIN_PIXELS:
                        break
                    assert time.monotonic() < deadline, f"wire pixels on the page: {counts}"
                    time.sleep(1.0)
            finally:
                browser.close()
        assert p.wait(timeout=300) == 0, "".join(lines)[-2000:]
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        reader.join(timeout=10)
        p.stderr.close()
        if server_pid is not None:
            os.kill(server_pid, signal.SIGTERM)
