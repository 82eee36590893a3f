"""Ctrl-C and SIGTERM stop every command that writes, leaving readable outputs up to the stop.

Each test starts a ``railcat`` command as a subprocess, waits until it has written part of its
work (a file that grows or appears: never a fixed sleep), sends one signal and checks the exit
status (130, as for Ctrl-C), that nothing is left running, and that the outputs are readable and
complete up to the stop: the recording holds exactly the steps that stats.json counts, the
sweep's table lists every point, the replayed .rrd every sample replayed.
"""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))  # importlib mode: the shared run's module
from test_recording import SHORT_LINE, recorded_run, venv_tool  # noqa: E402

from contact_coupler.recording import mcap_file  # noqa: E402

TIMEOUT_S = 180


def start(*args, env=None) -> subprocess.Popen:
    # a session of its own, as a command in a terminal: its process group can be signalled
    return subprocess.Popen([venv_tool("railcat"), *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)


def wait_until(p: subprocess.Popen, ready, what: str) -> None:
    deadline = time.monotonic() + TIMEOUT_S
    while not ready():
        assert p.poll() is None, f"the command ended before {what}: {p.communicate()[1]}"
        assert time.monotonic() < deadline, f"no {what} after {TIMEOUT_S} s"
        time.sleep(0.05)


def stop(p: subprocess.Popen, sig=signal.SIGTERM, group: bool = False) -> tuple[str, list[int]]:
    """Send ``sig`` to the command alone (``kill PID``) or to its whole process group (a
    terminal's Ctrl-C), or none (0: it was signalled already); its stderr and the pids of the
    children it had."""
    children = _children(p.pid)
    if not sig:
        pass
    elif group:
        os.killpg(p.pid, sig)
    else:
        p.send_signal(sig)
    try:
        _, err = p.communicate(timeout=TIMEOUT_S)
    finally:
        if p.poll() is None:  # hung: leave nothing of it behind
            for pid in [p.pid, *children]:
                _kill(pid)
            p.communicate()
    assert p.returncode == 130, err
    assert "Traceback" not in err, err
    return err, children


def _kill(pid: int) -> None:
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _children(pid: int) -> list[int]:
    pids = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        pids += [int(c) for c in (task / "children").read_text().split()]
    return pids


def assert_gone(pids: list[int]) -> None:
    """None of ``pids`` runs any more (a zombie not yet reaped counts as gone)."""
    deadline = time.monotonic() + 10
    alive = pids
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if _running(p)]
        time.sleep(0.05)
    assert not alive, f"left running: {alive}"


def wait_gone(p: subprocess.Popen, children: list[int]) -> None:
    """After ``p`` was killed outright: it ends (its workers hold its pipes until they exit)
    and none of ``children`` runs any more; whatever is left then is killed, so that a failure
    leaves nothing behind."""
    try:
        p.communicate(timeout=TIMEOUT_S)
        assert_gone(children)
    finally:
        for pid in children:
            if _running(pid):
                _kill(pid)


def _running(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except FileNotFoundError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def steps_of(out: Path) -> int:
    return json.loads((out / "stats.json").read_text())["run"]["steps"]


def assert_timeseries_has(out: Path, steps: int) -> None:
    rows = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    assert rows.shape[0] == steps + 1


def mcap_counts(bag: Path) -> tuple[dict, dict]:
    """Messages per topic by the ``mcap`` reader (which reads the whole file, index and
    summary, and fails on a broken record) and the statistics message."""
    from mcap.reader import make_reader

    counts, doc = {}, None
    with open(mcap_file(bag), "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, "no summary: the file was not closed"
        for _, channel, message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/railcat/statistics":
                doc = json.loads(_string(message.data))
    assert counts == {summary.channels[c].topic: n
                      for c, n in summary.statistics.channel_message_counts.items() if n}
    return counts, doc


def _string(data: bytes) -> str:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(data, "std_msgs/msg/String").data


def rosbags_counts(bag: Path) -> dict:
    from rosbags.highlevel import AnyReader

    counts = {}
    with AnyReader([bag]) as reader:
        for con, _, _ in reader.messages():
            counts[con.topic] = counts.get(con.topic, 0) + 1
    return counts


def rrd_rows(rrd: Path) -> dict:
    """Rows per entity of a .rrd, after ``rerun rrd verify`` accepted it."""
    rerun = venv_tool("rerun")
    verify = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True,
                            timeout=120)
    assert verify.returncode == 0, verify.stderr + verify.stdout
    listing = subprocess.run([rerun, "rrd", "print", str(rrd)], capture_output=True, text=True,
                             timeout=120).stdout
    rows = {}
    for n, entity in re.findall(r"with (\d+) rows .* - (/\S+) - data columns", listing):
        rows[entity] = rows.get(entity, 0) + int(n)
    return rows


def file_size(path: Path) -> int:
    try:
        return path.stat().st_size
    except FileNotFoundError:
        return 0


# --- railcat run -------------------------------------------------------------------------

@pytest.mark.parametrize("sig, everyone", [(signal.SIGINT, False), (signal.SIGTERM, False),
                                           (signal.SIGTERM, True)],
                         ids=["SIGINT", "SIGTERM", "SIGTERM-every-process"])
def test_an_interrupted_run_writes_everything_up_to_the_stop(tmp_path, sig, everyone):
    # everyone: the signal also reaches the observers' process at once, as when systemd stops
    # a service (every process of its control group) or a user kills them all
    bag = tmp_path / "bag"
    # a finer time step: ~13000 steps, several seconds, so that the signal comes mid-run
    dt = 1.0e-4
    total = int(np.floor(90.0 / (250.0 / 3.6 * dt) + 1e-9))  # the short line's 90 m
    p = start("run", SHORT_LINE, "--out", tmp_path, "--set", f"simulation.time_step={dt}",
              "--record", bag, "--rerun", "save", "--quiet")
    # the full recording is ~10 MB: 2 MB on disk means steps were written, and more to come
    wait_until(p, lambda: sum(file_size(f) for f in bag.glob("*.mcap")) > 2**21,
               "2 MB of recording")
    if everyone:
        children = _children(p.pid)
        assert children, "no observers' process"
        for pid in children:
            os.kill(pid, sig)
    err, children = stop(p, sig)
    assert_gone(children)
    assert "interrupted by the user" in err
    steps = steps_of(tmp_path)
    assert 0 < steps < total
    assert json.loads((tmp_path / "stats.json").read_text())["failure"].startswith(
        "interrupted")
    assert_timeseries_has(tmp_path, steps)
    assert (tmp_path / "contact_force.png").stat().st_size > 0
    assert (bag / "metadata.yaml").is_file()
    counts, doc = mcap_counts(bag)
    assert doc["failure"].startswith("interrupted") and doc["run"]["steps"] == steps
    stride = round(1.0 / (50.0 * dt))  # geometry at 50 Hz
    for topic in ("/contact/force", "/pantograph/head_z", "/catenary/support_uplift", "/clock"):
        assert counts[topic] == steps + 1, topic
    for topic in ("/catenary/contact_wire/points", "/catenary/droppers/markers"):
        assert counts[topic] == steps // stride + 1, topic
    assert rosbags_counts(bag) == counts
    rows = rrd_rows(tmp_path / "short-line.rrd")
    assert rows["/plots/contact_force"] == steps + 1
    assert rows["/line/contact_wire"] == steps // stride + 1


# --- railcat sweep and railcat study ------------------------------------------------------

# Point 0 is short (dt 0.5 ms, ~2600 steps); the others are long (dt 25 us, ~52000 steps). On
# two workers point 0 ends while point 1 is well into its run: the signal comes then, so point 1
# is interrupted mid-run, point 2 has just started and point 3 has not. Both margins matter
# under load: at dt 1 ms point 0 took ~0.8 s and point 1's setup (~0.3 s) could outlast it (the
# stop came before point 1 ran a step); with point 1 at dt 0.1 ms, point 0's outputs (its plot)
# could outlast the rest of point 1's run (point 1 was done). The long points never finish.
LONG_DT = 2.5e-5
LONG_STEPS = int(np.floor(90.0 / (250.0 / 3.6 * LONG_DT) + 1e-9))  # the short line's 90 m
SWEEP = (f"base: {SHORT_LINE}\n"
         f"grid:\n  simulation.time_step: [5.0e-4, {LONG_DT}, {LONG_DT}, {LONG_DT}]\n")


def run_interrupted_sweep(command: list, out: Path, sweep, sig=signal.SIGTERM,
                          group: bool = False) -> str:
    """Start ``railcat`` with ``command``, signal it (see ``stop``) once point 0 of ``sweep``
    (written to ``out``) is done; check the table and the points; its stderr."""
    from contact_coupler.sweep import POINTS_DIR, _done, read_table

    p = start(*command)
    wait_until(p, lambda: (out / POINTS_DIR / "000" / "point.json").is_file(), "point 0")
    err, children = stop(p, sig, group)
    assert children, "no worker processes were seen"
    assert_gone(children)
    assert "sweep: interrupted; run it again to resume" in err
    rows = {r["point"]: r for r in read_table(out / "results.csv")}
    assert sorted(rows) == [0, 1, 2, 3]
    assert rows[0]["status"] == "ok" and rows[0]["std_N"] > 0
    assert rows[1]["status"] == "interrupted"
    assert rows[1]["message"].startswith("interrupted by the user")
    assert rows[2]["status"] in ("interrupted", "missing")
    assert rows[3]["status"] == "missing"
    folder = out / POINTS_DIR / "001"
    steps = steps_of(folder)
    assert 0 < steps < LONG_STEPS and rows[1]["steps"] == steps
    assert_timeseries_has(folder, steps)
    assert json.loads((folder / "point.json").read_text())["status"] == "interrupted"
    # a rerun resumes: the finished point is done, the interrupted one is not
    assert _done(sweep.points[0], out / POINTS_DIR / "000")
    assert not _done(sweep.points[1], folder)
    return err


# SIGTERM to the parent alone (kill PID), or SIGINT to the whole group, workers included, as a
# terminal's Ctrl-C: either way each running point is interrupted once and writes its outputs
@pytest.mark.parametrize("sig, group", [(signal.SIGTERM, False), (signal.SIGINT, True)],
                         ids=["SIGTERM", "SIGINT-to-group"])
def test_an_interrupted_sweep_keeps_its_points_and_its_table(tmp_path, sig, group):
    from contact_coupler.sweep import load_sweep

    file = tmp_path / "sweep.yaml"
    file.write_text("name: signals\n" + SWEEP, encoding="utf-8")
    out = tmp_path / "out"
    run_interrupted_sweep(["sweep", file, "--out", out, "--workers", "2"], out,
                          load_sweep(file), sig, group)


def start_sweep(tmp_path: Path, env=None) -> tuple[subprocess.Popen, Path, Path]:
    """``railcat sweep`` of SWEEP on two workers, once point 0 is done; it, its file and out."""
    from contact_coupler.sweep import POINTS_DIR

    file = tmp_path / "sweep.yaml"
    file.write_text("name: signals\n" + SWEEP, encoding="utf-8")
    out = tmp_path / "out"
    p = start("sweep", file, "--out", out, "--workers", "2", env=env)
    wait_until(p, lambda: (out / POINTS_DIR / "000" / "point.json").is_file(), "point 0")
    return p, file, out


def test_the_workers_of_a_sweep_killed_outright_write_their_point_and_exit(tmp_path):
    from contact_coupler.sweep import POINTS_DIR

    p, file, out = start_sweep(tmp_path)
    children = _children(p.pid)
    p.kill()  # SIGKILL: the sweep cannot tell its workers anything
    wait_gone(p, children)
    folder = out / POINTS_DIR / "001"
    record = json.loads((folder / "point.json").read_text())
    assert record["status"] == "interrupted" and record["wall_s"] > 0
    assert_timeseries_has(folder, steps_of(folder))


def _workers(pid: int) -> list[int]:
    return [c for c in _children(pid)
            if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes()]


# Workers that never answer (stopped: SIGSTOP): the sweep kills them after a second signal or
# after its grace period, marks their points interrupted (resumable) and ends.
@pytest.mark.parametrize("second", [True, False], ids=["second-signal", "grace-period"])
def test_a_sweep_whose_workers_never_answer_still_ends(tmp_path, second):
    from contact_coupler.sweep import POINTS_DIR, _done, load_sweep, read_table

    p, file, out = start_sweep(
        tmp_path, dict(os.environ, RAILCAT_SWEEP_STOP_GRACE_S="600" if second else "3"))
    # both points started (run_point makes the folder first): neither worker is between points
    wait_until(p, lambda: all((out / POINTS_DIR / f).is_dir() for f in ("001", "002")),
               "points 1 and 2 started")
    workers = _workers(p.pid)
    assert len(workers) == 2
    for w in workers:
        os.kill(w, signal.SIGSTOP)
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    if second:
        time.sleep(1.0)
    err, children = stop(p, signal.SIGTERM if second else 0)
    assert time.monotonic() - t0 < 30
    assert_gone(children)
    rows = {r["point"]: r for r in read_table(out / "results.csv")}
    assert sorted(rows) == [0, 1, 2, 3]
    assert rows[0]["status"] == "ok"
    why = "a second interrupt" if second else "no answer within 3 s"
    for i in (1, 2):
        assert rows[i]["status"] == "interrupted"
        assert rows[i]["message"] == f"interrupted: its worker was killed after {why}"
    assert rows[3]["status"] == "missing"
    sweep = load_sweep(file)
    assert not any(_done(sweep.points[i], out / POINTS_DIR / f"00{i}") for i in (1, 2, 3))


def test_the_workers_of_a_sweep_killed_while_it_stops_exit(tmp_path):
    # one worker never answers, so the sweep is still stopping when it is killed; the other
    # has stopped its point and waits: both must notice that the sweep is gone
    from contact_coupler.sweep import POINTS_DIR

    p, file, out = start_sweep(tmp_path)
    children = _children(p.pid)
    stuck, free = _workers(p.pid)
    os.kill(stuck, signal.SIGSTOP)
    p.send_signal(signal.SIGTERM)
    # the free worker's point is interrupted and written
    wait_until(p, lambda: sum(json.loads(f.read_text())["status"] == "interrupted"
                              for f in out.glob(f"{POINTS_DIR}/*/point.json")) >= 1,
               "an interrupted point")
    time.sleep(0.5)
    p.kill()
    os.kill(stuck, signal.SIGCONT)
    wait_gone(p, children)


# Loaded by every process of the sweep (PYTHONPATH): in its workers, the first lock of
# multiprocessing that the main thread takes once STOP_MARKER exists is followed at once by a
# SIGTERM to the worker, so that the interrupt lands as the lock is taken, and point 2 starts
# only then. That is when the stop once hung a sweep for ever: a worker's interrupt came as it
# took the lock of the sweep's shared stop event to check it, and left the lock taken.
STOP_AS_A_LOCK_IS_TAKEN = """
import os, signal, sys, threading, time
from multiprocessing import synchronize

_worker = "--multiprocessing-fork" in sys.orig_argv
_marker = os.environ["STOP_MARKER"]
_enter = synchronize.SemLock.__enter__
_fired = False

def _enter_then_signal(self):
    global _fired
    taken = _enter(self)
    if (_worker and not _fired and threading.current_thread() is threading.main_thread()
            and os.path.exists(_marker)):
        _fired = True
        signal.raise_signal(signal.SIGTERM)
    return taken

synchronize.SemLock.__enter__ = _enter_then_signal

if _worker:
    from contact_coupler import sweep as _sweep

    _run_task = _sweep._run_task

    def _late_point_2(task):
        while task[0].id == 2 and not os.path.exists(_marker):
            time.sleep(0.01)
        return _run_task(task)

    _sweep._run_task = _late_point_2
"""


def test_a_sweep_stopped_as_a_worker_takes_a_lock_still_ends(tmp_path):
    hooks = tmp_path / "hooks"
    hooks.mkdir()
    (hooks / "sitecustomize.py").write_text(STOP_AS_A_LOCK_IS_TAKEN, encoding="utf-8")
    marker = tmp_path / "stopping"
    env = dict(os.environ, STOP_MARKER=str(marker),
               PYTHONPATH=os.pathsep.join([str(hooks), os.environ.get("PYTHONPATH", "")]))
    from contact_coupler.sweep import POINTS_DIR, _done, load_sweep, read_table

    p, file, out = start_sweep(tmp_path, env)
    marker.touch()
    time.sleep(0.5)  # point 2 starts, its worker interrupted as it takes a lock
    t0 = time.monotonic()
    err, children = stop(p, signal.SIGTERM)
    assert time.monotonic() - t0 < 60
    assert_gone(children)
    assert "sweep: interrupted; run it again to resume" in err
    rows = {r["point"]: r for r in read_table(out / "results.csv")}
    assert sorted(rows) == [0, 1, 2, 3]
    assert rows[0]["status"] == "ok"
    assert rows[1]["status"] == "interrupted"
    assert rows[2]["status"] in ("interrupted", "missing")
    assert rows[3]["status"] == "missing"
    sweep = load_sweep(file)
    assert _done(sweep.points[0], out / POINTS_DIR / "000")
    assert not any(_done(sweep.points[i], out / POINTS_DIR / f"00{i}") for i in (1, 2, 3))


def test_an_interrupted_study_keeps_the_sweep_it_was_in(tmp_path):
    study = tmp_path / "signals.yaml"
    indented = "".join(f"    {line}\n" for line in SWEEP.splitlines())
    study.write_text("name: signals\ntitle: t\nfigures_of_seed: none\ndescription: d\n"
                     "shortening: none\nsweeps:\n"
                     f"  first:\n    name: first\n{indented}"
                     f"  second:\n    name: second\n{indented}", encoding="utf-8")
    from contact_coupler.studies import load_study

    out = tmp_path / "out"
    err = run_interrupted_sweep(["study", study, "--out", out, "--workers", "2"], out / "first",
                                load_study(study).sweeps["first"])
    assert not (out / "second").exists()  # the study stopped with its first sweep
    assert not (out / "summary.md").exists()
    assert "railcat: interrupted" in err


# --- railcat validate --------------------------------------------------------------------

def test_an_interrupted_validation_stops_at_once_and_leaves_the_report_as_it_was(tmp_path):
    # the full validation queues 29 runs; stopped as its first ones start, it used to run
    # every queued one first (285 s here) and only then exit
    report = tmp_path / "VALIDATION.md"
    report.write_text("the earlier report\n", encoding="utf-8")
    p = start("validate", "--out", report, "--workers", "2")
    wait_until(p, lambda: len(_children(p.pid)) >= 2, "validation workers")
    t0 = time.monotonic()
    err, children = stop(p)
    assert time.monotonic() - t0 < 30.0, err
    assert "railcat: interrupted" in err
    assert_gone(children)
    assert report.read_text(encoding="utf-8") == "the earlier report\n"
    assert not (tmp_path / "docs").exists()


def test_an_interrupted_benchmark_stops_at_once_and_writes_no_report(tmp_path):
    # its cases run in children started from threads: a stop reached the main thread only,
    # and every queued case still ran (and printed its line) before the command exited
    report = tmp_path / "BENCHMARKS.md"
    p = start("bench", "--quick", "--out", report)
    # two at a time: the cases, after the warm-up children (one at a time)
    wait_until(p, lambda: len(_children(p.pid)) >= 2, "two benchmark children")
    children = _children(p.pid)
    p.send_signal(signal.SIGTERM)
    try:
        out, err = p.communicate(timeout=TIMEOUT_S)
    finally:
        if p.poll() is None:
            for pid in [p.pid, *children]:
                _kill(pid)
            p.communicate()
    assert p.returncode == 130, err
    assert "Traceback" not in err and "railcat: interrupted" in err, err
    # the cases' lines (after the warm-ups' of bench.WARM_UPS): at most the first case's (the
    # second had just started when the stop came); before, the cases still queued ran too and
    # printed theirs
    assert len(re.findall(r"^  case +.*: simulated .* RTF ", out, re.M)) <= 1, out
    assert_gone(children)
    assert not report.exists()


# --- railcat replay ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    return recorded_run(tmp_path_factory)


def test_an_interrupted_replay_leaves_a_readable_rrd_of_what_it_sent(recorded, tmp_path):
    from contact_coupler.replay import read_messages

    rrd = tmp_path / "replayed.rrd"
    env = dict(os.environ, ROS_DOMAIN_ID=str(30 + os.getpid() % 60),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    # 1.3 s of simulation time at a quarter of its speed: ~5 s of replay, on ROS 2 and to Rerun
    p = start("replay", recorded["bag"], "--rate", "0.25", "--rerun", "save", "--out", rrd,
              env=env)
    # the static scene and the first frames reach the file first; steps follow
    wait_until(p, lambda: file_size(rrd) > 2**16, "64 KiB of .rrd")
    err, children = stop(p)
    assert_gone(children)
    m = re.search(r"replay: interrupted after (\d+) of the messages, at t = ([\d.]+) s", err)
    assert m, err
    n = int(m.group(1))
    messages = list(read_messages(recorded["bag"]))
    assert 0 < n < len(messages)
    sent = messages[:n]
    assert float(m.group(2)) == pytest.approx(sent[-1][2] * 1e-9, abs=1e-4)
    # every sample closed by its /clock message was shown, and every frame of wires so closed
    # (a step's wires come before its scalars and its clock)
    clocks = [i for i, (topic, *_) in enumerate(sent) if topic == "/clock"]
    frames = sum(any(topic == "/catenary/droppers/points" for topic, *_ in sent[a + 1:b])
                 for a, b in zip([-1, *clocks], clocks))
    rows = rrd_rows(rrd)
    assert rows["/plots/contact_force"] == len(clocks)
    assert rows["/line/contact_wire"] == frames


def test_a_signal_while_a_node_moves_messages_is_a_keyboard_interrupt():
    # a signal inside rclpy's take once came out as a RuntimeError: the coupler
    # exited 1 with a traceback on Ctrl-C, at random (about a third of these trials did)
    from contact_coupler.graph.launcher import _claim_domain
    domain, lock = _claim_domain(None)
    lock.close()
    trials = 150
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    p = subprocess.run([sys.executable, str(Path(__file__).with_name(
        "signal_during_transport.py")), str(trials)], capture_output=True, text=True, env=env,
        timeout=TIMEOUT_S)
    assert p.returncode == 0, p.stderr
    seen = json.loads(p.stdout.strip().splitlines()[-1])
    assert seen["taken"] > trials  # messages did move: the signals came while they did
    assert seen["errors"] == []
    assert seen["KeyboardInterrupt"] == trials
