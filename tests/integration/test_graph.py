"""The ROS 2 node graph: the same numbers as in-process, lockstep without lost messages,
clean stops when a node dies or Ctrl-C comes, and runs that do not see each other.

Each graph run is ``railcat run ... --graph`` in a subprocess, on a domain it claims itself
(the launcher's lock files keep parallel runs apart) with localhost-only discovery.
"""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

REPO = Path(__file__).resolve().parents[2]
SHORT_LINE = str(REPO / "tests" / "data" / "short-line.yaml")
RAILCAT = str(Path(sys.executable).with_name("railcat"))
# two spans of seed-300 (with the vehicle and track), the second evaluated (the first is the
# run-in the scenario requires before a window): ~2300 steps
SEED_SHORT = ["seed-300", "--set", "simulation.end_position=96.0",
              "--set", "evaluation.first_span=2", "--set", "evaluation.last_span=2"]
# the runs that are interrupted or lose a node: three spans, about 3500 steps, seconds long
SEED_LONG = ["seed-300", "--set", "simulation.end_position=144.0",
             "--set", "evaluation.first_span=2", "--set", "evaluation.last_span=2"]
TIMEOUT_S = 2.0  # --partner-timeout of the failure tests
# two pantographs one span (48 m) apart, each on its own car, on six spans of the seed line:
# the leading one from 48 m, the trailing one (from 0 m) evaluated over span 3 like the first
SEED_DOUBLE = ["seed-300-double", "--set", "catenary.n_spans=6",
               "--set", "simulation.start_position=48.0", "--set", "simulation.end_position=150.0",
               "--set", "evaluation.first_span=3", "--set", "evaluation.last_span=3",
               "--set", "pantographs=[{distance: 0.0, model: pantograph}, "
                        "{distance: 48.0, model: pantograph}]"]


def _railcat(args, **kw):
    return subprocess.run([RAILCAT, "run", *args, "--quiet"], capture_output=True, text=True,
                          timeout=600, **kw)


def _columns(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


@pytest.fixture(scope="module")
def seed_pair(tmp_path_factory):
    """seed-300 (two spans) in-process and as a graph."""
    base = tmp_path_factory.mktemp("seed")
    inproc = _railcat([*SEED_SHORT, "--out", str(base / "inproc")])
    graph = _railcat([*SEED_SHORT, "--graph", "--out", str(base / "graph")])
    assert inproc.returncode == 0, inproc.stderr
    assert graph.returncode == 0, graph.stderr
    return base / "inproc", base / "graph", graph


def test_a_graph_run_on_a_fresh_clone_keeps_to_the_partner_timeout(tmp_path):
    """On a fresh clone numba has compiled nothing yet: the line's first trial compiles for 20 s
    and more, the vehicle's first step for about 4 s, and `make run` stopped at step 1 with
    "the catenary node went silent ... within 5 s". The nodes compile their kernels before
    they say ready, inside the start-up timeout. An empty numba cache of the run's own makes
    every process of this run compile, as on a fresh clone."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    r = _railcat([*SEED_SHORT, "--graph", "--out", str(tmp_path / "out")], env=env)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "numba-cache").is_dir()  # the processes did compile into it
    assert json.loads((tmp_path / "out" / "stats.json").read_text())["std_N"] is not None


def test_graph_gives_the_in_process_time_series(seed_pair):
    """Every column of timeseries.csv (10 significant digits, so agreement to better than
    1e-9 relative), every statistic and the iteration counts are the same. The counts catch
    what ten digits may not: a catenary trial repeated or made from another state (a Newton
    solve started elsewhere converges to the same ten digits in another number of
    iterations)."""
    inproc, graph, _ = seed_pair
    head_a, rows_a = _columns(inproc / "timeseries.csv")
    head_b, rows_b = _columns(graph / "timeseries.csv")
    assert head_a == head_b and "wheel_rail_force_1_N" in head_a
    assert len(rows_a) == len(rows_b) > 1000
    assert rows_a == rows_b
    a = json.loads((inproc / "stats.json").read_text())
    b = json.loads((graph / "stats.json").read_text())
    for key in a:
        if key not in ("run",):
            assert a[key] == b[key], key
    assert a["std_N"] is not None
    for key in ("steps", "iterations_mean", "newton_iterations_mean", "newton_local_mean"):
        assert a["run"][key] == b["run"][key], key


def test_every_request_was_answered_in_order(seed_pair):
    """The partners count the requests they saw (refusing any gap or reordering, see
    test_partner_refuses_a_gap); at the stop they must have seen exactly what was sent. On
    the converged path one exchange per step: the catenary's commit carries the next step's
    impedance trial, the vehicle's commit the next step's head response."""
    _, graph, _ = seed_pair
    info = json.loads((graph / "graph.json").read_text())
    run = json.loads((graph / "stats.json").read_text())["run"]
    steps = run["steps"]
    iterations = round(run["iterations_mean"] * steps)  # coupling iterations of all steps
    newton_trials = iterations - steps  # the trials of the fallback, one per extra iteration
    assert info["steps"] == steps
    assert info["requests_seen_by_partner"] == info["requests_sent"]
    # vehicle: the head response of step 1, a commit per step, the stop
    assert info["requests_sent"]["vehicle_track"] == steps + 2
    # catenary: the impedance trial of step 1, a commit per step, the fallback's trials, stop
    assert info["requests_sent"]["catenary"] == 1 + steps + newton_trials + 1
    # every later step took its impedance trial from the previous commit
    assert info["catenary_trials_ahead"] == dict(used=steps - 1, not_made=0, asked=1)
    # step 1's head response and impedance trial, a commit per step, the fallback, two stops
    assert info["exchanges"] == 2 + steps + newton_trials + 2
    assert info["exchanges_per_step"] < 1.01


def test_two_pantographs_in_the_graph_give_the_in_process_run(tmp_path):
    """Two pantographs on two cars: the catenary node solves both contacts in each trial, the
    vehicle_track node serves both cars; every column, statistic and count is the in-process
    run's, still one exchange per step."""
    inproc = _railcat([*SEED_DOUBLE, "--out", str(tmp_path / "inproc")])
    graph = _railcat([*SEED_DOUBLE, "--graph", "--out", str(tmp_path / "graph")])
    assert inproc.returncode == 0, inproc.stderr
    assert graph.returncode == 0, graph.stderr
    head_a, rows_a = _columns(tmp_path / "inproc" / "timeseries.csv")
    head_b, rows_b = _columns(tmp_path / "graph" / "timeseries.csv")
    assert head_a == head_b and "contact_force_N_2" in head_a and "wheel_rail_force_4_N_2" in head_a
    assert len(rows_a) > 3000 and rows_a == rows_b
    a = json.loads((tmp_path / "inproc" / "stats.json").read_text())
    b = json.loads((tmp_path / "graph" / "stats.json").read_text())
    assert len(a["pantographs"]) == 2 and a["pantographs"][1]["std_N"] is not None
    for key in a:
        if key != "run":
            assert a[key] == b[key], key
    for key in ("steps", "iterations_mean", "newton_iterations_mean", "newton_local_mean"):
        assert a["run"][key] == b["run"][key], key
    info = json.loads((tmp_path / "graph" / "graph.json").read_text())
    assert info["requests_seen_by_partner"] == info["requests_sent"]
    assert info["exchanges_per_step"] < 1.01


@pytest.mark.parametrize("tolerance", ["3.0e-16", "1.0e-16"])
def test_the_newton_fallback_gives_the_in_process_numbers(tmp_path, tolerance):
    """A coupling tolerance near round-off makes the impedance trial fail its check at some
    steps, so the Newton fallback runs after the trial the catenary made ahead (3e-16: some
    steps, all converge; 1e-16: the coupling diverges after ~110 steps, and the graph must stop
    where the in-process run stops, with its words)."""
    args = [SHORT_LINE, "--set", f"simulation.coupling.tolerance={tolerance}"]
    inproc = _railcat([*args, "--out", str(tmp_path / "inproc")])
    graph = _railcat([*args, "--graph", "--out", str(tmp_path / "graph")])
    assert inproc.returncode == graph.returncode, graph.stderr
    assert _columns(tmp_path / "inproc" / "timeseries.csv") == _columns(
        tmp_path / "graph" / "timeseries.csv")
    a = json.loads((tmp_path / "inproc" / "stats.json").read_text())
    b = json.loads((tmp_path / "graph" / "stats.json").read_text())
    assert a["failure"] == b["failure"]
    for key in ("steps", "iterations_mean", "newton_iterations_mean", "newton_local_mean"):
        assert a["run"][key] == b["run"][key], key
    steps = b["run"]["steps"]
    newton_trials = round(b["run"]["iterations_mean"] * steps) - steps
    assert newton_trials > 20  # the fallback did run
    info = json.loads((tmp_path / "graph" / "graph.json").read_text())
    assert info["requests_seen_by_partner"] == info["requests_sent"]
    # the catenary's requests besides step 1's impedance trial, the stop and the commits
    trials = info["requests_sent"]["catenary"] - 2 - steps
    if a["failure"] is None:
        assert trials == newton_trials
    else:  # the diverging step: its fallback's trials (all but its first iteration, the
        # impedance trial made ahead) were sent but it was never committed
        assert "did not converge in 30 iterations" in a["failure"]
        assert trials == newton_trials + 30 - 1


def test_partner_refuses_a_gap(tmp_path):
    """A catenary node that receives request 1 then 3 answers with a sequence error."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64MultiArray, String

    from contact_coupler.graph.protocol import (COMMIT, ERROR, READY_QOS, STEP_QOS, message,
                                                topic, unpack)
    env = dict(os.environ, ROS_DOMAIN_ID=str(150 + os.getpid() % 50),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    node_proc = subprocess.Popen(
        [sys.executable, "-m", "catenary_sim.catenary_node", "--ros-args",
         "-p", f"scenario:={SHORT_LINE}", "-p", "timeout_s:=10.0"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    os.environ["ROS_DOMAIN_ID"], old = env["ROS_DOMAIN_ID"], os.environ.get("ROS_DOMAIN_ID")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("probe", context=context)
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        replies, ready = [], []
        node.create_subscription(Float64MultiArray, topic("catenary", "reply"),
                                 replies.append, STEP_QOS)
        node.create_subscription(String, topic("catenary", "ready"), ready.append, READY_QOS)
        pub = node.create_publisher(Float64MultiArray, topic("catenary", "request"), STEP_QOS)
        t0 = time.monotonic()
        while not (ready and pub.get_subscription_count()) and time.monotonic() - t0 < 60:
            ex.spin_once(timeout_sec=0.1)
        assert ready, "the catenary node never became ready"
        pub.publish(message(1, 1, COMMIT, (0.0,)))  # commit without a trial: an error reply
        pub.publish(message(3, 1, COMMIT, (0.0,)))
        while len(replies) < 2 and time.monotonic() - t0 < 60:
            ex.spin_once(timeout_sec=0.1)
        seq, _, kind, _, error = unpack(replies[1])
        assert (seq, kind) == (3, ERROR)
        assert "SequenceError" in error and "message 3 arrived after 1" in error
        node_proc.wait(timeout=10)
        assert node_proc.returncode == 1
        assert "expected 2" in node_proc.stderr.read()
    finally:
        if node_proc.poll() is None:
            node_proc.kill()
        node_proc.communicate()
        rclpy.try_shutdown(context=context)
        if old is None:
            os.environ.pop("ROS_DOMAIN_ID")
        else:
            os.environ["ROS_DOMAIN_ID"] = old


def _start_graph(out, extra=()):
    from contact_coupler.graph.launcher import _claim_domain
    domain, lock = _claim_domain(None)  # a free one, named so that the test can listen in
    lock.close()
    proc = subprocess.Popen([RAILCAT, "run", *SEED_LONG, "--graph", "--quiet", "--out",
                             str(out), "--partner-timeout", str(TIMEOUT_S), "--ros-domain",
                             str(domain), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    launcher = psutil.Process(proc.pid)
    # the header is printed once the partners are ready; then the steps begin
    line = ""
    while "output" not in line:
        line = proc.stdout.readline()
        assert line or proc.poll() is None, proc.stderr.read()
    children = {}
    for c in launcher.children():
        cmd = " ".join(c.cmdline())
        for role, module in (("catenary", "catenary_node"), ("vehicle_track",
                                                               "vehicle_track_node"),
                             ("coupler", "graph.coupler")):
            if module in cmd:
                children[role] = c
    assert set(children) == {"catenary", "vehicle_track", "coupler"}
    _wait_for_clock(domain, 0.02)  # well inside the ~3500 steps of 0.5 ms
    return proc, children


def _wait_for_clock(domain: int, t_s: float, limit_s: float = 120.0) -> None:
    """Until the graph's /clock says ``t_s`` (a fixed sleep was too short on loaded cores,
    where the first steps took longer than it)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    from contact_coupler.graph.protocol import STEP_QOS
    old = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain)
    try:
        node = rclpy.create_node("clock_probe", context=context)
        now = [0.0]
        node.create_subscription(Clock, "/clock", lambda m: now.__setitem__(
            0, m.clock.sec + 1e-9 * m.clock.nanosec), STEP_QOS)
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(node)
        t0 = time.monotonic()
        while now[0] < t_s:
            assert time.monotonic() - t0 < limit_s, "the graph's clock did not advance"
            ex.spin_once(timeout_sec=0.05)
    finally:
        rclpy.try_shutdown(context=context)
        if old is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE")
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = old


def _assert_all_gone(children, within):
    gone, alive = psutil.wait_procs(list(children.values()), timeout=within)
    assert not alive, f"orphans: {alive}"


@pytest.mark.parametrize("victim", ["catenary", "vehicle_track"])
def test_a_killed_partner_stops_the_run_naming_it(tmp_path, victim):
    proc, children = _start_graph(tmp_path, ["--record"])
    children[victim].send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1, err
    assert time.monotonic() - killed_at < TIMEOUT_S + 8.0
    assert f"the {victim} node went silent" in err
    _assert_all_gone(children, within=1.0)
    doc = json.loads((tmp_path / "stats.json").read_text())
    assert doc["failure"].startswith(f"partner lost: the {victim} node went silent")
    assert doc["run"]["steps"] > 0
    header, rows = _columns(tmp_path / "timeseries.csv")
    assert len(rows) == doc["run"]["steps"] + 1
    # the coupler's recording is closed and readable: a force sample per step computed
    from rosbags.rosbag2 import Reader
    with Reader(tmp_path / "recordings" / "seed-300") as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
    assert counts["/contact/force"] == doc["run"]["steps"] + 1
    assert counts["/railcat/statistics"] == 1


def test_a_killed_coupler_stops_the_partners(tmp_path):
    proc, children = _start_graph(tmp_path)
    children["coupler"].send_signal(signal.SIGKILL)
    killed_at = time.monotonic()
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert "the coupler node died (SIGKILL)" in err
    # the partners notice within their own timeout (the launcher would stop them anyway)
    assert "the coupler went silent" in err
    assert time.monotonic() - killed_at < TIMEOUT_S + 8.0
    _assert_all_gone(children, within=1.0)


def test_a_signal_as_the_coupler_publishes_a_request_leaves_it_counted_and_sent():
    # the request numbering the partners check: a signal that arrives while a request is being
    # published is raised once it is out, so that the number counted is the number sent (the
    # goodbye after a Ctrl-C was refused as a gap once, and the partner's count lost)
    from contact_coupler import interrupts
    from contact_coupler.graph.coupler import RosTransport

    sent = []

    class Publisher:
        def publish(self, msg):
            os.kill(os.getpid(), signal.SIGINT)  # the signal arrives as the message goes
            sent.append(msg)

    link = object.__new__(RosTransport)
    link.seq, link.replies, link.req, link.publish_s = {"catenary": 0}, {}, {}, 0.0
    link.req["catenary"] = Publisher()
    with interrupts.stop_on_signals():
        with pytest.raises(KeyboardInterrupt):
            link._send("catenary", 1, 0)
    assert link.seq["catenary"] == len(sent) == 1


def test_sigint_shuts_the_graph_down_cleanly(tmp_path):
    proc, children = _start_graph(tmp_path)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    _assert_all_gone(children, within=1.0)
    for role in ("catenary", "vehicle_track"):
        assert children[role].is_running() is False
    doc = json.loads((tmp_path / "stats.json").read_text())
    assert doc["failure"].startswith("interrupted")
    info = json.loads((tmp_path / "graph.json").read_text())
    assert info["requests_seen_by_partner"] == info["requests_sent"]  # a clean goodbye


def test_parallel_graph_runs_do_not_see_each_other(tmp_path):
    """Two graphs at once, at different speeds; each matches its own in-process run."""
    runs = {}
    for speed in (230, 250):
        args = [SHORT_LINE, "--set", f"simulation.speed_kmh={speed}"]
        runs[speed] = (args, subprocess.Popen(
            [RAILCAT, "run", *args, "--graph", "--quiet", "--out", str(tmp_path / f"g{speed}")],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    for speed, (args, proc) in runs.items():
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        ref = _railcat([*args, "--out", str(tmp_path / f"i{speed}")])
        assert ref.returncode == 0, ref.stderr
        assert (_columns(tmp_path / f"g{speed}" / "timeseries.csv")
                == _columns(tmp_path / f"i{speed}" / "timeseries.csv"))
    assert (_columns(tmp_path / "g230" / "timeseries.csv")
            != _columns(tmp_path / "g250" / "timeseries.csv"))


def test_a_bad_scenario_is_refused_before_any_node_starts(tmp_path):
    r = _railcat([SHORT_LINE, "--graph", "--set", "simulation.speed_kmh=-3",
                  "--out", str(tmp_path)])
    assert r.returncode == 2
    assert "speed_kmh" in r.stderr and "Traceback" not in r.stderr


def test_the_line_is_live_on_ros_topics(tmp_path):
    """An outside node on the graph's domain receives the deformed line while the run goes:
    every geometry topic of the recording, at the geometry rate without a gap, each message
    the recording's own (same stamp, same points), as many points as the line has nodes,
    frame ``line``, the contact wire near its height; the supports once. (A viewer joins when
    discovery has matched it, which took up to 2.6 s here: the run is seconds long, and the
    test asks for ten frames, not all.)"""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    from contact_coupler.scenario import parse_overrides
    from contact_coupler.ends import CatenaryEnd
    from contact_coupler.recording import GEOMETRY, SUPPORT_TOPIC, stride
    from contact_coupler.scenario import load_scenario

    domain = 200 + os.getpid() % 30  # outside the range the launcher picks from
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    listener = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("line_listener.py")),
         str(tmp_path / "heard.json")], env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert listener.stdout.readline().strip() == "listening"
        graph = _railcat([*SEED_SHORT, "--graph", "--ros-domain", str(domain), "--record",
                          "--out", str(tmp_path / "graph")])
        ended = time.time()
        assert graph.returncode == 0, graph.stderr
    finally:
        listener.send_signal(signal.SIGINT)
        listener.communicate(timeout=30)
    heard = json.loads((tmp_path / "heard.json").read_text())

    s = load_scenario(SEED_SHORT[0], parse_overrides(SEED_SHORT[2::2]))
    line = CatenaryEnd(s).layout()
    dt = s.simulation.time_step
    step_ns = stride(50.0, dt) * round(dt * 1e9)  # the default geometry rate
    sizes = dict(messenger=line.mw_nodes.size, contact_wire=line.cw_nodes.size,
                 droppers=2 * line.drop_top.size)
    ts = get_typestore(Stores.ROS2_JAZZY)
    with Reader(tmp_path / "graph" / "recordings" / s.name) as bag:
        recorded = {}
        for c, t_ns, raw in bag.messages():
            if c.topic.endswith(("/points", "/markers")):
                recorded.setdefault(c.topic, {})[t_ns] = ts.deserialize_cdr(raw, c.msgtype)
    run = json.loads((tmp_path / "graph" / "stats.json").read_text())["run"]
    z_cw = line.nodes0[line.cw_nodes, 2]
    for name in GEOMETRY:
        for what in ("points", "markers"):
            topic = f"/catenary/{name}/{what}"
            msgs = heard.get(topic, [])
            assert len(msgs) >= 10, (topic, len(msgs))
            stamps = [m["stamp_ns"] for m in msgs]
            assert np.all(np.diff(stamps) == step_ns), topic  # none lost, none repeated
            # published while the run went: the arrivals spread like the steps did
            spread = msgs[-1]["wall"] - msgs[0]["wall"]
            assert spread > 0.3 * (len(msgs) - 1) * step_ns / (dt * 1e9) * run["ms_per_step"] / 1e3
            assert msgs[0]["wall"] < ended
            for m in msgs:
                assert m["frame"] == "line"
                xyz = np.array(m["xyz"])
                assert xyz.shape == (sizes[name], 3), topic
                ref = recorded[topic][m["stamp_ns"]]
                ref_xyz = (np.frombuffer(bytes(ref.data), np.float32).reshape(-1, 3)
                           if what == "points" else
                           np.array([[p.x, p.y, p.z] for p in ref.points]))
                assert np.array_equal(xyz, ref_xyz), (topic, m["stamp_ns"])
                if name == "contact_wire":
                    assert np.all(np.abs(xyz[:, 2] - z_cw) < 0.3), topic
    supports = heard[SUPPORT_TOPIC]
    assert len(supports) == 1 and supports[0]["width"] == 2 * line.cw_supports.size


def test_a_partner_whose_answer_outlasts_its_timeout_still_hears_the_next_request():
    # the catenary's answer to a commit waits up to the timeout for the vehicle's reply; its
    # watchdog then took the coupler's next request, sent at once, for silence
    from contact_coupler.graph.launcher import _claim_domain
    domain, lock = _claim_domain(None)
    lock.close()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    p = subprocess.run([sys.executable, str(Path(__file__).with_name("slow_partner.py")),
                        str(TIMEOUT_S)], capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout.strip().splitlines()[-1])
    assert "went silent" not in p.stderr, p.stderr
    assert [r[0] for r in doc["replies"]] == [1.0, 2.0], p.stderr
    assert doc["status"] == 0
