"""The observers' process (``contact_coupler.offload``): what it records is what the stepping
process would have recorded, a failure there stops the run with its message, and a run killed
outright still leaves a readable recording."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from failing_observer import FailsAtStep, FailsToBegin, SlowToClose  # noqa: E402
from test_recording import SHORT_LINE  # noqa: E402
from test_signals import (_children, _kill, _running, file_size, mcap_counts,  # noqa: E402
                          rrd_rows, start, steps_of, wait_until)

from contact_coupler import live, offload  # noqa: E402
from contact_coupler.outputs import run_and_report  # noqa: E402
from contact_coupler.observe import Sample  # noqa: E402
from contact_coupler.recording import ObserverError  # noqa: E402
from contact_coupler.scenario import load_scenario  # noqa: E402
from contact_coupler.simulation import run  # noqa: E402

HERE = Path(__file__).parent


def _samples(n: int, vehicle: bool, rng) -> list:
    out = []
    for k in range(n):
        v = rng.standard_normal(7)
        veh = None if not vehicle else dict(car_body_z=np.float64(v[0]),
                                            car_body_pitch=np.float64(v[1]),
                                            roof_z=np.float64(v[2]),
                                            wheel_rail_forces=rng.standard_normal(4))
        out.append((Sample(k + 40, float(v[3]), float(v[4]), float(v[5]), float(v[6]),
                           float(rng.standard_normal()), int(k % 3 + 1),
                           rng.standard_normal(5), veh),
                    rng.standard_normal((11, 3)) if k % 4 == 0 else None))
    return out


@pytest.mark.parametrize("vehicle", [False, True], ids=["catenary", "vehicle"])
def test_a_packed_batch_gives_back_the_same_samples(vehicle):
    batch = _samples(9, vehicle, np.random.default_rng(1))
    back = offload.unpack(offload.pack(batch))
    assert len(back) == len(batch)
    for (s, nodes), (b, b_nodes) in zip(batch, back):
        for name in ("k", "t", "x", "contact_force", "z_head", "z_wire", "iterations"):
            assert getattr(b, name) == getattr(s, name), name
            assert type(getattr(b, name)) is type(getattr(s, name)), name
        np.testing.assert_array_equal(b.support_uplift, s.support_uplift)
        if vehicle:
            assert b.vehicle.keys() == s.vehicle.keys()
            for key in s.vehicle:
                np.testing.assert_array_equal(b.vehicle[key], s.vehicle[key])
        else:
            assert b.vehicle is None
        if nodes is None:
            assert b_nodes is None
        else:
            np.testing.assert_array_equal(b_nodes, nodes)


def _messages(bag: Path) -> list:
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        return [(con.topic, t, bytes(raw)) for con, t, raw in reader.messages()]


def test_the_observers_process_records_what_the_stepping_process_would(tmp_path):
    # the same run recorded by observers in their own process and in the stepping process:
    # every message the same, byte for byte (the statistics hold the wall time: not compared)
    s = load_scenario(SHORT_LINE)
    bags = {}
    for offloaded in (True, False):
        bags[offloaded] = tmp_path / f"bag-{offloaded}"
        observers = live.make_observers(tmp_path, s, record=bags[offloaded],
                                        offload=offloaded)
        assert isinstance(observers[0], offload.Offloaded) == offloaded
        run(s, observers=observers)
    away, here = (_messages(bags[o]) for o in (True, False))
    assert len(away) == len(here) > 1000
    stats = [i for i, m in enumerate(here) if m[0] == "/railcat/statistics"]
    assert len(stats) == 1 and [m[0] for m in away] == [m[0] for m in here]
    assert [m for i, m in enumerate(away) if i not in stats] == \
        [m for i, m in enumerate(here) if i not in stats]


def test_railcat_run_returns_once_its_observers_have_closed(tmp_path,
                                                            child_can_import_helpers):
    # railcat run's observers finish later: the outputs are written while the observers'
    # process closes its files, and the command returns only once both are done (here an
    # observer that takes 3 s to close, longer than the outputs take)
    s = load_scenario(SHORT_LINE)
    marker = tmp_path / "closed"
    observers = [offload.Offloaded([SlowToClose(marker, 3.0)], finish_later=True)]
    assert run_and_report(s, tmp_path, [], quiet=True, observers=observers) == 0
    assert marker.read_text() == str(steps_of(tmp_path))
    assert observers[0].proc.poll() is not None  # the child has exited


@pytest.fixture
def child_can_import_helpers(monkeypatch):
    path = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", str(HERE) + (os.pathsep + path if path else ""))


def test_an_observer_failing_in_its_process_stops_the_run(child_can_import_helpers):
    s = load_scenario(SHORT_LINE)
    with pytest.raises(offload.ObserverProcessError, match="observer bug at step 5"):
        run(s, observers=[offload.Offloaded([FailsAtStep(5)])])


def test_an_observer_that_cannot_begin_is_reported_with_its_message(child_can_import_helpers):
    s = load_scenario(SHORT_LINE)
    with pytest.raises(ObserverError, match="no viewer here"):
        run(s, observers=[offload.Offloaded([FailsToBegin()])])


def test_a_run_killed_outright_leaves_a_readable_recording(tmp_path):
    # SIGKILL: the stepping process cannot close anything; the observers' process sees its
    # input end and closes the recording and the .rrd, which then hold whole steps (no
    # statistics)
    bag = tmp_path / "bag"
    dt = 1.0e-4
    p = start("run", SHORT_LINE, "--out", tmp_path, "--set", f"simulation.time_step={dt}",
              "--record", bag, "--rerun", "save", "--quiet")
    try:
        wait_until(p, lambda: sum(file_size(f) for f in bag.glob("*.mcap")) > 2**21,
                   "2 MB of recording")
        children = _children(p.pid)
        assert len(children) == 1
        p.kill()
        p.communicate(timeout=60)
        deadline = time.monotonic() + 60
        while _running(children[0]):
            assert time.monotonic() < deadline, "the observers' process did not end"
            time.sleep(0.05)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
        for pid in _children(p.pid) if p.poll() is None else []:
            _kill(pid)
    counts, doc = mcap_counts(bag)
    assert doc is None
    n = counts["/contact/force"]
    assert n > 100
    for topic in ("/pantograph/head_z", "/catenary/support_uplift", "/clock"):
        assert counts[topic] == n, topic
    stride = round(1.0 / (50.0 * dt))
    for topic in ("/catenary/contact_wire/points", "/catenary/droppers/markers"):
        assert counts[topic] == (n - 1) // stride + 1, topic
    # the .rrd as well: whole, with the same steps
    rows = rrd_rows(tmp_path / "short-line.rrd")
    assert rows["/plots/contact_force"] == n
    assert rows["/line/contact_wire"] == (n - 1) // stride + 1
