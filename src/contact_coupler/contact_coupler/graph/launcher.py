"""``railcat run SCENARIO --graph``: the three nodes as three processes, watched to the end.

The nodes run on a ROS_DOMAIN_ID of their own (a free one unless ``--ros-domain`` says which;
a lock file under the system's temporary directory keeps two runs on one machine apart) with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` unless ``--ros-discovery`` says otherwise, and a
random run token that the coupler checks in the partners' ready messages. Their parameters go
in one ``ros__parameters`` file, as ``ros_ws/params/railcat.yaml``. With ``--pantograph
external`` the vehicle_track node is not started: the coupler waits for a pantograph node of the
open interface started by the user, so the domain and the discovery range are the
environment's (unless ``--ros-domain`` / ``--ros-discovery`` say otherwise), where that node
can find them.

The coupler reports like the in-process run. When it has finished the partners exit on its stop
message; a partner that dies makes the coupler stop within ``--partner-timeout`` naming it
(twice that if the vehicle_track node dies as it answers a commit: see ``RosTransport.commit``); a
coupler that dies makes the partners stop within the same time. SIGINT (Ctrl-C) goes to the
coupler first, which writes its outputs and says goodbye; a second one goes to every node.
Whatever happens, no node outlives this command: leftovers get SIGTERM, then SIGKILL, and each
node asks the kernel for SIGTERM should this process die first.
"""

from __future__ import annotations

import argparse
import copy
import ctypes
import fcntl
import os
import random
import secrets
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

from .. import live
from ..errors import UsageError
from . import node_common as nc

MODULES = {"catenary": "catenary_sim.catenary_node",
           "vehicle_track": "vehicle_track_sim.vehicle_track_node",
           "coupler": "contact_coupler.graph.coupler"}
DOMAIN_IDS = range(1, 102)  # 0 is everyone's default; above 101 the DDS ports may collide
# a partner gone while the coupler has not seen it (e.g. still starting): the coupler gets its
# own timeout plus this long to notice, write its outputs and exit, then it is stopped
STARTUP_MARGIN_S = 20.0
GRACE_S = 3.0  # after the coupler has finished, how long the partners get to exit on their own
_PR_SET_PDEATHSIG = 1


def run_graph(args, s, out: Path) -> int:
    external = getattr(args, "pantograph", "built-in") == "external"
    requested, discovery = args.ros_domain, args.ros_discovery
    if external:  # a node started elsewhere must find the run: the environment's settings
        if requested is None:
            requested = _environment_domain()
        discovery = discovery or os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    domain, lock = _claim_domain(requested)
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = discovery or ("SUBNET" if external else "LOCALHOST")
    common = dict(scenario=str(Path(s.source_path).resolve()), overrides=list(args.overrides),
                  run_token=secrets.token_hex(8), timeout_s=float(args.partner_timeout),
                  startup_timeout_s=float(getattr(args, "startup_timeout",
                                                  nc.DEFAULT_STARTUP_TIMEOUT_S)))
    names = [n for n in MODULES if not (external and n == "vehicle_track")]
    params = {name: {"ros__parameters": copy.deepcopy(common)} for name in names}
    params["coupler"]["ros__parameters"].update(
        out=str(out.resolve()), quiet=bool(args.quiet), run_args=_observer_argv(args),
        pantograph="external" if external else "built-in")
    for doc in params.values():  # an empty list has no ROS type: leave the parameter unset
        doc["ros__parameters"] = {k: v for k, v in doc["ros__parameters"].items() if v != []}
    with tempfile.TemporaryDirectory(prefix="railcat-graph-") as tmp:
        path = Path(tmp) / "params.yaml"
        path.write_text(yaml.safe_dump(params, sort_keys=False), encoding="utf-8")
        try:
            return _Graph(env, path, args.partner_timeout, domain, names).run()
        finally:
            lock.close()


def _environment_domain() -> int:
    text = os.environ.get("ROS_DOMAIN_ID", "").strip() or "0"
    try:
        return int(text)
    except ValueError:
        raise UsageError(f"ROS_DOMAIN_ID={text!r} in the environment: not a number; set it "
                         "or pass --ros-domain") from None


def _claim_domain(requested: int | None):
    lock_dir = Path(tempfile.gettempdir()) / "railcat-ros-domains"
    lock_dir.mkdir(exist_ok=True)
    if requested is not None:
        if requested not in range(0, 233):
            raise UsageError(f"--ros-domain {requested}: a ROS_DOMAIN_ID is 0-232 "
                             "(0-101 is safe on Linux)")
        candidates = [requested]
    else:
        candidates = random.sample(list(DOMAIN_IDS), len(DOMAIN_IDS))
    for d in candidates:
        f = open(lock_dir / f"{d}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return d, f
        except OSError:
            f.close()
    raise UsageError("no free ROS_DOMAIN_ID: " + (f"domain {requested} is used by another "
                     "railcat graph run" if requested is not None else
                     f"all of {DOMAIN_IDS.start}-{DOMAIN_IDS.stop - 1} are in use"))


def _observer_argv(args) -> list[str]:
    """The recording and viewer options of ``args`` as command-line words for the coupler."""
    p = argparse.ArgumentParser(add_help=False)
    live.add_run_arguments(p)
    words = []
    for a in p._actions:
        value = getattr(args, a.dest, a.default)
        if value == a.default or not a.option_strings:
            continue
        flag = a.option_strings[-1]
        if a.nargs == 0 or (a.nargs == "?" and value == a.const):
            words.append(flag)
        else:
            words += [flag, str(value)]
    return words


def _die_with_parent() -> None:
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


class _Graph:
    def __init__(self, env, params: Path, timeout: float, domain: int,
                 names=tuple(MODULES)):
        self.env, self.params, self.timeout, self.domain = env, params, timeout, domain
        self.names = [n for n in ("catenary", "vehicle_track", "coupler") if n in names]
        self.procs = {}
        self.interrupts = 0
        self.stopped_coupler = False  # stopped by us: a partner had died

    def _start(self, name: str) -> None:
        cmd = [sys.executable, "-m", MODULES[name], "--ros-args", "--params-file",
               str(self.params)]
        # a session of its own: a terminal's Ctrl-C reaches this process only, which passes it
        # on in order (coupler first)
        self.procs[name] = subprocess.Popen(cmd, env=self.env, start_new_session=True,
                                            preexec_fn=_die_with_parent)

    def _on_sigint(self, signum, frame) -> None:
        self.interrupts += 1
        targets = ["coupler"] if self.interrupts == 1 else list(self.procs)
        for name in targets:
            p = self.procs.get(name)
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)

    def run(self) -> int:
        previous = {sig: signal.signal(sig, self._on_sigint)
                    for sig in (signal.SIGINT, signal.SIGTERM)}
        try:
            for name in self.names:
                self._start(name)
            coupler = self.procs["coupler"]
            partner_gone = None
            while coupler.poll() is None:
                time.sleep(0.05)
                if partner_gone is None:
                    partner_gone = next((time.monotonic() for name, p in self.procs.items()
                                         if name != "coupler" and p.poll() is not None), None)
                elif time.monotonic() - partner_gone > self.timeout + STARTUP_MARGIN_S:
                    # a partner died before the coupler could notice (e.g. while starting)
                    self._report_partners()
                    coupler.send_signal(signal.SIGTERM)
                    self.stopped_coupler = True
                    partner_gone = float("inf")
            deadline = time.monotonic() + max(GRACE_S, self.timeout + 1.0)
            while time.monotonic() < deadline and any(
                    p.poll() is None for p in self.procs.values()):
                time.sleep(0.05)
            return self._verdict(coupler.returncode)
        finally:
            self._reap()
            for sig, handler in previous.items():
                signal.signal(sig, handler)

    def _report_partners(self) -> None:
        for name, p in self.procs.items():
            if name != "coupler" and p.poll() is not None:
                how = (f"signal {signal.Signals(-p.returncode).name}" if p.returncode < 0
                       else f"exit status {p.returncode}")
                nc.error("graph", f"the {name} node ended ({how}) before the run did")

    def _verdict(self, code: int) -> int:
        if code < 0:
            nc.error("graph", f"the coupler node died ({signal.Signals(-code).name}); the "
                              "partners were stopped; outputs were not written")
            return nc.EXIT_FAILED
        if self.stopped_coupler:
            return nc.EXIT_FAILED
        if self.interrupts and code == 0:
            return nc.EXIT_INTERRUPTED
        return code

    def _reap(self) -> None:
        alive = [p for p in self.procs.values() if p.poll() is None]
        for sig, wait in ((signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            for p in alive:
                p.send_signal(sig)
            deadline = time.monotonic() + wait
            while time.monotonic() < deadline and any(p.poll() is None for p in alive):
                time.sleep(0.05)
            alive = [p for p in alive if p.poll() is None]
            if not alive:
                return
