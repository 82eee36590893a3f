"""``railcat replay``: a subscriber receives every message of a recording, in order, stamps intact.

The replay runs as a subprocess on a domain of its own (``ROS_DOMAIN_ID`` from this process's
id, ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``); this test's rclpy node subscribes to every
topic (reliable, deep queues), and the replay waits for those subscriptions to match before
its first message (``--wait-subscribers 1``), as fast as it can (``--rate 0``).
"""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # importlib mode: the shared run's module
from test_recording import railcat, recorded_run, venv_tool  # noqa: E402

from contact_coupler.recording import mcap_file  # noqa: E402


def read_messages(bag):
    """(topic, message type, log time [ns], CDR bytes) of every message, by ``mcap``'s own
    reader: the expectation does not come from the replay's reader."""
    from mcap.reader import make_reader

    with open(mcap_file(bag), "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
            yield channel.topic, schema.name, message.log_time, message.data


def topics_of(bag) -> dict[str, str]:
    return {topic: msgtype for topic, msgtype, _, _ in read_messages(bag)}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    return recorded_run(tmp_path_factory)


def _stamp(msg):
    stamp = getattr(msg, "header", None)
    stamp = stamp.stamp if stamp is not None else getattr(msg, "clock", None)
    return None if stamp is None else stamp.sec * 10**9 + stamp.nanosec


# rclpy's type-description support imports lark, which imports the deprecated sre_parse and sre_constants
@pytest.mark.filterwarnings("ignore:module 'sre_.*' is deprecated:DeprecationWarning")
def test_a_subscriber_receives_every_message_in_order(run, monkeypatch):
    import importlib

    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message

    domain = str(30 + os.getpid() % 60)
    monkeypatch.setenv("ROS_DOMAIN_ID", domain)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    recorded = list(read_messages(run["bag"]))
    topics = topics_of(run["bag"])
    classes = {}
    for topic, msgtype in topics.items():
        package, _, name = msgtype.rpartition("/")
        classes[topic] = getattr(importlib.import_module(package.replace("/", ".")), name)

    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("replay_test", context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=5000,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)
    received = []
    for topic, cls in classes.items():
        node.create_subscription(cls, topic, lambda raw, topic=topic: received.append(
            (topic, raw)), qos, raw=True)
    p = subprocess.Popen([venv_tool("railcat"), "replay", str(run["bag"]), "--rate", "0",
                          "--wait-subscribers", "1"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90
        while len(received) < len(recorded) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
        node.destroy_node()
        context.try_shutdown()
    assert p.returncode == 0, err
    assert f"ROS_DOMAIN_ID={domain}" in err
    assert len(received) == len(recorded), f"{len(received)} of {len(recorded)} received"
    # per topic: the same messages in the same order (decoded: padding bytes may differ)
    for topic, cls in classes.items():
        mine = [(t, d) for tp, _, t, d in recorded if tp == topic]
        theirs = [raw for tp, raw in received if tp == topic]
        assert len(theirs) == len(mine), topic
        for (t_ns, data), raw in zip(mine, theirs):
            a, b = deserialize_message(data, cls), deserialize_message(raw, cls)
            assert a == b, topic
            assert _stamp(b) in (None, t_ns), topic
    clock = [_stamp(deserialize_message(raw, classes["/clock"]))
             for tp, raw in received if tp == "/clock"]
    assert clock == sorted(clock) and len(set(clock)) == len(clock)


def test_replay_to_a_saved_rrd(run, tmp_path):
    rrd = tmp_path / "replayed.rrd"
    r = railcat("replay", run["bag"], "--rate", "0", "--no-ros", "--rerun", "save", "--out", rrd)
    assert r.returncode == 0, r.stderr
    verify = subprocess.run([venv_tool("rerun"), "rrd", "verify", str(rrd)],
                            capture_output=True, text=True, timeout=120)
    assert verify.returncode == 0, verify.stderr
    listing = subprocess.run([venv_tool("rerun"), "rrd", "print", str(rrd)],
                             capture_output=True, text=True, timeout=120).stdout
    for entity in ("/line/contact_wire", "/line/messenger", "/plots/contact_force"):
        assert f"- {entity} -" in listing, entity


@pytest.mark.parametrize("args, message", [
    (["no/such/recording"], "no such recording"),
    (["--rate", "-1"], "--rate -1.0"),
    (["--no-ros"], "nothing to replay to"),
])
def test_bad_replay_input_gives_a_one_line_error(run, args, message):
    path = [] if args[0].startswith("no/") else [run["bag"]]
    r = railcat("replay", *path, *args)
    assert r.returncode == 2 and message in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1
