"""Where the time of one graph exchange goes: a round trip of the lockstep's own messages between
two processes, with nothing computed at either end.

    python -m contact_coupler.reports.exchange_profile [--n N] [--doubles D] [--wait block|spin]
        [--cpus A,B] [--env K=V ...]

(prints one JSON object; ``bench_graph`` renders them)

A ``ping`` process (this one) publishes ``protocol.message`` requests of D doubles on a request
topic and waits for each reply before it sends the next; an ``echo`` process (``--echo``,
started by the ping) answers each with the same payload, as a partner node answers the coupler,
through ``node_common.Inbox``. Both run on a ROS domain of their own with localhost discovery.
Measured: the round trip (median, mean and 90th percentile over N, after 200 to warm up), and in
each process the mean time of the Python side of a message: building and publishing it
(``message`` + ``publish``: serialization and the hand-over to the middleware, which with
synchronous delivery may include the reader being woken on the publisher's core), and taking
and unpacking it (``take_message`` + ``unpack``); what remains of the mean round trip is the
middleware's delivery and the wake-ups of the waiting processes. CPU time of both processes per round trip comes from
``getrusage``. ``--wait spin`` polls the wait set without blocking instead of sleeping in it;
``--cpus`` pins ping and echo to these CPUs (``os.sched_setaffinity``); ``--env`` sets the
middleware's environment (e.g. ``FASTDDS_BUILTIN_TRANSPORTS=SHM``) for both.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time

WARMUP = 200


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class _End:
    """One end: a publisher, a subscription, the Inbox, and timers of the Python side."""

    def __init__(self, name: str, send: str, receive: str, spin: bool):
        from ..graph import node_common as nc
        from ..graph.protocol import STEP_QOS
        from std_msgs.msg import Float64MultiArray
        nc.init([])
        self.node = nc.Node(name)
        self.pub = self.node.create_publisher(Float64MultiArray, send, STEP_QOS)
        self.got = []
        self.sub = self.node.create_subscription(Float64MultiArray, receive, self._on,
                                                 STEP_QOS)
        self.inbox = nc.Inbox(self.node, [self.sub])
        self.spin = spin
        self.send_s = self.take_s = 0.0
        self.taken = 0

    def _on(self, m) -> None:
        self.got.append(m)

    def send(self, seq: int, payload) -> None:
        from ..graph.protocol import message
        t0 = time.perf_counter()
        self.pub.publish(message(seq, seq, 1, payload))
        self.send_s += time.perf_counter() - t0

    def receive(self, timeout_s: float = 5.0):
        from ..graph.protocol import unpack
        t_end = time.monotonic() + timeout_s
        while not self.got:
            if time.monotonic() > t_end:
                raise TimeoutError("no reply")
            self.inbox.block(0.0 if self.spin else 0.05)
            t0 = time.perf_counter()
            if self.inbox.dispatch():
                self.take_s += time.perf_counter() - t0
        m = self.got.pop(0)
        t0 = time.perf_counter()
        out = unpack(m)
        self.take_s += time.perf_counter() - t0
        self.taken += 1
        return out


def _echo(args) -> int:
    end = _End("profile_echo", "/railcat_profile/reply", "/railcat_profile/request",
               args.wait == "spin")
    cpu0 = None
    while True:
        seq, _, kind, payload, _ = end.receive(timeout_s=60.0)
        if seq == WARMUP:
            cpu0, end.send_s, end.take_s, end.taken = _cpu_s(), 0.0, 0.0, 0
        if kind == 0:  # the last request: report
            print(json.dumps(dict(cpu_s=_cpu_s() - cpu0, send_s=end.send_s,
                                  take_s=end.take_s, n=end.taken)), flush=True)
            return 0
        end.send(seq, payload)


def measure(n: int = 2000, doubles: int = 12, wait: str = "block", cpus=None,
            env: dict | None = None) -> dict:
    """One profile (see the module docstring); times in ms per round trip. Both ends run in
    fresh processes with ``env``: the middleware reads it when it starts."""
    domain = 230 - os.getpid() % 30  # outside the range graph runs pick from
    full_env = dict(os.environ, ROS_DOMAIN_ID=str(domain),
                    ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", **(env or {}))
    cmd = [sys.executable, "-m", "contact_coupler.reports.exchange_profile", "--n", str(n),
           "--doubles", str(doubles), "--wait", wait,
           *(["--cpus", ",".join(map(str, cpus))] if cpus else [])]
    r = subprocess.run(cmd, env=full_env, capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed: {r.stderr.strip()[-2000:]}")
    return dict(json.loads(r.stdout.strip().splitlines()[-1]), env=env or {})


def _ping(n: int, doubles: int, wait: str, cpus) -> dict:
    import numpy as np
    from ..graph.protocol import message
    cmd = [sys.executable, "-m", "contact_coupler.reports.exchange_profile", "--echo",
           "--wait", wait]
    echo = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    try:
        if cpus:
            os.sched_setaffinity(0, {cpus[0]})
            os.sched_setaffinity(echo.pid, {cpus[1]})
        end = _End("profile_ping", "/railcat_profile/request", "/railcat_profile/reply",
                   wait == "spin")
        t0 = time.monotonic()
        while end.pub.get_subscription_count() == 0 or end.sub.get_publisher_count() == 0:
            if time.monotonic() - t0 > 30:
                raise TimeoutError("the echo process did not match")
            time.sleep(0.01)
        time.sleep(0.5)  # both directions matched (the echo's writer sees us too)
        payload = np.linspace(0.0, 1.0, doubles)
        rtt = []
        for seq in range(1, WARMUP + n + 1):
            if seq == WARMUP + 1:
                cpu0, end.send_s, end.take_s, end.taken = _cpu_s(), 0.0, 0.0, 0
            t = time.perf_counter()
            end.send(seq, payload)
            end.receive()
            rtt.append(time.perf_counter() - t)
        cpu = _cpu_s() - cpu0
        send_s, take_s = end.send_s, end.take_s
        end.pub.publish(message(0, 0, 0))
        out, _ = echo.communicate(timeout=30)
        peer = json.loads(out.strip().splitlines()[-1])
    finally:
        if echo.poll() is None:
            echo.kill()
            echo.communicate()
        os.sched_setaffinity(0, set(range(os.cpu_count())))
    r = np.array(rtt[WARMUP:]) * 1e3
    return dict(n=n, doubles=doubles, wait=wait, cpus=cpus,
                rtt_ms=float(statistics.median(r)), rtt_mean_ms=float(r.mean()),
                rtt_p90_ms=float(np.percentile(r, 90)),
                send_ms=1e3 * (send_s + peer["send_s"]) / (2 * n),
                take_ms=1e3 * (take_s + peer["take_s"]) / (2 * n),
                cpu_ms=1e3 * (cpu + peer["cpu_s"]) / n)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--echo", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--n", type=int, default=2000)
    p.add_argument("--doubles", type=int, default=12)
    p.add_argument("--wait", choices=("block", "spin"), default="block")
    p.add_argument("--cpus", type=lambda s: [int(c) for c in s.split(",")], default=None)
    p.add_argument("--env", action="append", default=[])
    args = p.parse_args(argv)
    if args.echo:
        return _echo(args)
    if args.env:
        env = dict(item.split("=", 1) for item in args.env)
        print(json.dumps(measure(args.n, args.doubles, args.wait, args.cpus, env)))
    else:
        print(json.dumps(_ping(args.n, args.doubles, args.wait, args.cpus)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
