"""The open pantograph interface (docs/pantograph-interface.md): ``railcat run --graph
--pantograph external`` with the example node, with a node written from the documentation
alone (fake_pantograph.py), a wrong version, a node that goes silent and one that never comes.

Each run claims a free ROS_DOMAIN_ID (the launcher's lock files), and the node is started on
it with localhost-only discovery, as a user would in a second shell.
"""

import csv
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
RAILCAT = str(Path(sys.executable).with_name("railcat"))
SHORT_LINE = str(REPO / "tests" / "data" / "short-line.yaml")
FAKE = str(Path(__file__).with_name("fake_pantograph.py"))
# two spans of seed-300 with the vehicle and track (the roof moves), ~2300 steps
SEED = ["simulation.end_position=96.0", "evaluation.first_span=2", "evaluation.last_span=2"]
TIMEOUT_S = 5.0  # --partner-timeout of the silent node: its detection, not a loaded core


def _domain() -> int:
    from contact_coupler.graph.launcher import _claim_domain
    domain, lock = _claim_domain(None)
    lock.close()
    return domain


def _env(domain: int) -> dict:
    return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")


def _sets(overrides):
    return [w for o in overrides for w in ("--set", o)]


def _example(domain, scenario, overrides=(), params=()):
    """The example node, as ``ros2 run vehicle_track_sim active_pantograph_node`` starts it."""
    words = ["-p", f"scenario:={scenario}", "-p", "timeout_s:=10.0"]
    if overrides:
        words += ["-p", "overrides:=[" + ",".join(overrides) + "]"]
    for p in params:
        words += ["-p", p]
    return subprocess.Popen([sys.executable, "-m", "vehicle_track_sim.active_pantograph_node",
                             "--ros-args", *words], env=_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _run_external(domain, scenario, overrides, out, extra=(), quiet=True):
    return subprocess.run([RAILCAT, "run", scenario, *_sets(overrides), "--graph",
                           "--pantograph", "external", "--ros-domain", str(domain),
                           "--ros-discovery", "LOCALHOST", *(["--quiet"] if quiet else []),
                           "--out", str(out), *extra], capture_output=True, text=True,
                          timeout=600)


def _series(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _finish(node):
    try:
        node.wait(timeout=30)
    finally:
        if node.poll() is None:
            node.kill()
        out, err = node.communicate()
    return node.returncode, err


@pytest.fixture(scope="module")
def seed_in_process(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed-in-process")
    r = subprocess.run([RAILCAT, "run", "seed-300", *_sets(SEED), "--quiet", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out


def test_the_example_without_control_is_the_built_in_pantograph(tmp_path, seed_in_process):
    """Controller off, on the seed's vehicle and track (the roof's motion goes out and the
    roof force comes back every step): the in-process run's time series to 1e-9 relative
    (the arithmetic is the same, so it is in fact equal), and the same statistics."""
    domain = _domain()
    node = _example(domain, "seed-300", SEED, ["control:=false"])
    r = _run_external(domain, "seed-300", SEED, tmp_path)
    code, err = _finish(node)
    assert r.returncode == 0, r.stderr
    assert code == 0, err
    head_a, a = _series(seed_in_process / "timeseries.csv")
    head_b, b = _series(tmp_path / "timeseries.csv")
    assert head_a == head_b and a.shape == b.shape
    assert "roof_z_m" in head_a  # the vehicle runs in the coupler, its roof moves
    np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12)
    sa = json.loads((seed_in_process / "stats.json").read_text())
    sb = json.loads((tmp_path / "stats.json").read_text())
    for key in ("mean_N", "std_N", "max_N", "min_N", "uplift_at_support_mm"):
        assert sb[key] == pytest.approx(sa[key], rel=1e-9), key
    run = sb["run"]
    assert run["pantograph_interface"] == "railcat-pantograph/1"
    assert run["pantograph_name"] == "active_pantograph"
    assert run["pantograph_head_mismatch_max_m"] < 1e-12  # a linear pantograph is exact
    info = json.loads((tmp_path / "graph.json").read_text())
    assert info["requests_sent"]["pantograph"] == info["requests_seen_by_partner"]["pantograph"]


def test_the_controller_acts_and_its_run_is_reported(tmp_path):
    """Controller on (the YAML's settings) on the short line: the run completes, its sigma is
    in stats.json and differs from the uncontrolled run's, and the mean contact force moves
    towards the reference (the static force), without passing it, as a proportional law on
    the force must: the uncontrolled mean is off the reference, so the actuator pushes the
    other way on average and takes back part of the offset."""
    domain = _domain()
    results = {}
    for control in ("false", "true"):
        out = tmp_path / control
        node = _example(domain, SHORT_LINE, params=[f"control:={control}", "gain:=0.5",
                                                    "limit_N:=40.0", "filter_hz:=20.0"])
        r = _run_external(domain, SHORT_LINE, [], out)
        code, err = _finish(node)
        assert r.returncode == 0, r.stderr
        assert code == 0, err
        results[control] = json.loads((out / "stats.json").read_text())
    off, on = results["false"], results["true"]
    assert np.isfinite(on["std_N"]) and on["std_N"] != off["std_N"]
    from contact_coupler.ends import static_contact_forces
    from contact_coupler.scenario import load_scenario
    static = static_contact_forces(load_scenario(SHORT_LINE))[0]
    assert abs(on["mean_N"] - static) < abs(off["mean_N"] - static)
    assert (on["mean_N"] - static) * (off["mean_N"] - static) >= 0.0  # not past it


def test_a_node_that_answers_once_closes_each_step_with_the_impedance_trial(tmp_path):
    """fake_pantograph.py knows nothing of railcat but the documented interface. Answering
    once per step on a fixed roof: one pantograph request per step (COMMIT_NEXT), plus the
    first head response and the goodbye. With a coupling tolerance below round-off the
    impedance trial fails its check now and then: the in-process run (which iterates) then
    diverges after about 110 steps (test_graph's Newton fallback case), the once-per-step run
    completes, one coupling iteration a step, reports the mismatch it accepted and records
    as the built-in pantograph's run does."""
    domain = _domain()
    node = subprocess.Popen([sys.executable, FAKE, "--answers", "once"], env=_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    tight = ["simulation.coupling.tolerance=1.0e-16"]
    r = _run_external(domain, SHORT_LINE, tight, tmp_path, ["--record"], quiet=False)
    code, err = _finish(node)
    assert r.returncode == 0, r.stderr
    assert code == 0, err
    info = json.loads((tmp_path / "graph.json").read_text())
    steps = info["steps"]
    assert info["requests_sent"]["pantograph"] == steps + 2
    assert info["requests_seen_by_partner"]["pantograph"] == steps + 2
    run = json.loads((tmp_path / "stats.json").read_text())["run"]
    assert run["steps"] == steps and run["iterations_mean"] == 1.0
    assert run["coupling_residual_max_m"] > 1.0e-16  # accepted above the tolerance
    assert 0.0 < run["coupling_residual_mean_m"] <= run["coupling_residual_max_m"]
    assert run["pantograph_answers"] == "once"
    # its head is a spring of 2e4 N/m: z_head = (120 - fc) / k exactly, so the head agrees
    assert run["pantograph_head_mismatch_max_m"] < 1e-12
    assert ("pantograph node fake_pantograph (answers once): coupling mismatch accepted "
            "largest") in r.stderr
    # the recording as with the built-in pantograph: a sample of each per step and at t = 0
    from rosbags.rosbag2 import Reader
    with Reader(tmp_path / "recordings" / "short-line") as bag:
        counts = {c.topic: c.msgcount for c in bag.connections}
    for name in ("/contact/force", "/pantograph/head_z", "/contact/wire_z"):
        assert counts[name] == steps + 1, name
    inproc = subprocess.run([RAILCAT, "run", SHORT_LINE, *_sets(tight), "--quiet", "--out",
                             str(tmp_path / "inproc")], capture_output=True, text=True,
                            timeout=600)
    assert inproc.returncode != 0 and "did not converge" in inproc.stderr


def test_a_node_of_another_interface_version_is_refused(tmp_path):
    domain = _domain()
    node = subprocess.Popen([sys.executable, FAKE, "--interface", "railcat-pantograph/0"],
                            env=_env(domain), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    t0 = time.monotonic()
    try:
        r = _run_external(domain, SHORT_LINE, [], tmp_path, ["--startup-timeout", "60"])
    finally:
        node.kill()
        node.communicate()
    assert r.returncode == 1
    assert time.monotonic() - t0 < 50, "refused at once, not after the startup timeout"
    assert ("fake_pantograph speaks interface 'railcat-pantograph/0'; this railcat speaks "
            "'railcat-pantograph/1'") in r.stderr
    assert "Traceback" not in r.stderr


def test_a_node_that_stops_answering_is_named_and_the_outputs_written(tmp_path):
    domain = _domain()
    node = subprocess.Popen([sys.executable, FAKE, "--silent-after", "300"], env=_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        r = _run_external(domain, SHORT_LINE, [], tmp_path,
                          ["--partner-timeout", str(TIMEOUT_S)])
    finally:
        node.kill()
        node.communicate()
    assert r.returncode == 1, r.stderr
    assert "the pantograph node went silent" in r.stderr
    assert "no answer to COMMIT_NEXT of step 301" in r.stderr
    doc = json.loads((tmp_path / "stats.json").read_text())
    assert doc["failure"].startswith("partner lost: the pantograph node went silent")
    assert doc["run"]["steps"] == 300
    _, rows = _series(tmp_path / "timeseries.csv")
    assert len(rows) == 301


def test_a_malformed_reply_stops_the_run_saying_what_was_wrong(tmp_path):
    domain = _domain()
    node = subprocess.Popen([sys.executable, FAKE, "--bad-reply-at", "50"], env=_env(domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        r = _run_external(domain, SHORT_LINE, [], tmp_path)
    finally:
        node.kill()
        node.communicate()
    assert r.returncode == 1, r.stderr
    assert ("the pantograph node's reply to COMMIT_NEXT of step 50 has 3 values; "
            "railcat-pantograph/1 wants 4 finite values") in r.stderr
    assert "Traceback" not in r.stderr
    doc = json.loads((tmp_path / "stats.json").read_text())
    assert doc["run"]["steps"] == 49


def test_no_node_stops_the_run_after_the_startup_timeout(tmp_path):
    """The pantograph node is named; so is the catenary node should it not have started
    within the timeout either (on loaded cores its start took more than 3 s)."""
    t0 = time.monotonic()
    r = _run_external(_domain(), SHORT_LINE, [], tmp_path, ["--startup-timeout", "15"])
    assert r.returncode == 1
    assert time.monotonic() - t0 >= 15.0
    assert re.search(r"the (catenary and )?pantograph nodes? did not become ready within 15 s",
                     r.stderr), r.stderr
    assert "Traceback" not in r.stderr


def test_external_needs_the_graph(tmp_path):
    r = subprocess.run([RAILCAT, "run", SHORT_LINE, "--pantograph", "external", "--out",
                        str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr.strip().splitlines()[-1].endswith("add --graph")
