"""MCAP recordings and saved .rrd files of ``railcat run --record --rerun save``.

One run of ``tests/data/short-line.yaml`` (about 650 steps of 2 ms, geometry every 10 steps at
the default 50 Hz) is shared by this module and the viewer and replay tests (``recorded_run``).
"""

import json
import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from contact_coupler.recording import mcap_file

SHORT_LINE = Path(__file__).parents[1] / "data" / "short-line.yaml"
GEOMETRY_TOPICS = [f"/catenary/{n}/{kind}" for n in ("messenger", "contact_wire", "droppers")
                   for kind in ("points", "markers")]
SCALAR_TOPICS = ["/contact/force", "/contact/wire_z", "/pantograph/head_z", "/pantograph/x",
                 "/catenary/support_uplift", "/clock"]
ONCE_TOPICS = ["/railcat/scenario", "/railcat/statistics", "/catenary/supports/points"]
_RUNS = {}


def venv_tool(name: str) -> str:
    tool = Path(sys.executable).with_name(name)
    return str(tool) if tool.exists() else shutil.which(name)


def free_port() -> int:
    """A TCP port of 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def railcat(*args, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([venv_tool("railcat"), *map(str, args)], capture_output=True,
                          text=True, timeout=300, **kwargs)


def recorded_run(tmp_path_factory) -> dict:
    """The short-line run with ``--record --rerun save``, made once per test session."""
    if not _RUNS:
        out = tmp_path_factory.mktemp("recorded")
        r = railcat("run", SHORT_LINE, "--out", out, "--record", "--rerun", "save", "--quiet")
        assert r.returncode == 0, r.stderr
        stats = json.loads((out / "stats.json").read_text())
        _RUNS.update(out=out, stdout=r.stdout, bag=out / "recordings" / "short-line",
                     rrd=out / "short-line.rrd", steps=stats["run"]["steps"], dt=2.0e-3)
    return _RUNS


def expected_counts(steps: int, geometry_stride: int, vehicle: bool = False) -> dict:
    counts = {t: steps // geometry_stride + 1 for t in GEOMETRY_TOPICS}
    counts.update({t: steps + 1 for t in SCALAR_TOPICS})
    counts.update({t: 1 for t in ONCE_TOPICS})
    assert not vehicle
    return counts


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return recorded_run(tmp_path_factory)


def test_the_wrote_line_names_the_recording_and_the_rrd(run):
    wrote = [line for line in run["stdout"].splitlines() if line.startswith("wrote ")]
    assert wrote and str(run["bag"]) in wrote[0] and str(run["rrd"]) in wrote[0]
    assert (run["bag"] / "metadata.yaml").is_file()


def test_rosbags_reads_every_message_at_the_rates_asked(run):
    from rosbags.highlevel import AnyReader

    counts, last = {}, {}
    with AnyReader([run["bag"]]) as reader:
        for con, t_ns, raw in reader.messages():
            counts[con.topic] = counts.get(con.topic, 0) + 1
            assert t_ns > last.get(con.topic, -1), f"{con.topic}: stamps do not increase"
            last[con.topic] = t_ns
            if con.topic == "/railcat/statistics":
                doc = json.loads(reader.deserialize(raw, con.msgtype).data)
    assert counts == expected_counts(run["steps"], 10)
    assert last["/clock"] == round(run["steps"] * run["dt"] * 1e9)
    assert doc["failure"] is None and doc["stats"]["mean_N"] > 0


def test_mcap_ros2_support_decodes_it_with_header_stamps_at_log_time(run):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    counts, previous = {}, {}
    with open(mcap_file(run["bag"]), "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages():
            topic = channel.topic
            counts[topic] = counts.get(topic, 0) + 1
            assert message.log_time > previous.get(topic, -1)
            previous[topic] = message.log_time
            header = getattr(msg, "header", None)
            if header is not None:
                assert header.stamp.sec * 10**9 + header.stamp.nanosec == message.log_time
                assert header.frame_id == "line"
            if topic == "/catenary/contact_wire/points":
                assert msg.width == msg.row_step // 12 > 100
    assert counts == expected_counts(run["steps"], 10)


def test_rerun_converts_the_mcap_with_the_wire_point_clouds(run, tmp_path):
    rrd = tmp_path / "converted.rrd"
    rerun = venv_tool("rerun")
    r = subprocess.run([rerun, "mcap", "convert", str(mcap_file(run["bag"])), "-o", str(rrd)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    listing = subprocess.run([rerun, "rrd", "print", str(rrd)], capture_output=True, text=True,
                             timeout=120).stdout
    for wire in ("messenger", "contact_wire"):
        rows = [int(n) for n in re.findall(
            rf"with (\d+) rows .* - /catenary/{wire}/points - data columns: "
            r"\[Points3D:positions", listing)]
        assert sum(rows) == run["steps"] // 10 + 1, wire


def test_rerun_verifies_the_saved_rrd(run):
    r = subprocess.run([venv_tool("rerun"), "rrd", "verify", str(run["rrd"])],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr + r.stdout


@pytest.mark.parametrize("args, message", [
    (["--rerun", "bogus"], "invalid choice"),
    (["--geometry-hz", "-5", "--record"], "expected a positive number"),
    (["--rerun", "save", "--exaggeration", "0"], "--exaggeration 0.0"),
])
def test_bad_options_give_a_one_line_error(tmp_path, args, message):
    r = railcat("run", SHORT_LINE, "--out", tmp_path, "--quiet", *args)
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr


def test_recording_over_a_foreign_directory_is_refused(tmp_path):
    target = tmp_path / "precious"
    target.mkdir()
    (target / "notes.txt").write_text("keep me")
    r = railcat("run", SHORT_LINE, "--out", tmp_path, "--quiet", "--record", target)
    assert r.returncode == 2 and "not a railcat recording" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and (target / "notes.txt").exists()
    assert os.listdir(target) == ["notes.txt"]
