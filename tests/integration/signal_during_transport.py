"""Signals while a node moves messages: each must come out as ``KeyboardInterrupt``.

    python signal_during_transport.py TRIALS

A node publishes to itself and takes its messages with
``node_common.Inbox`` (the lockstep's transport) while a SIGINT arrives at a random moment,
TRIALS times; it prints a JSON count of what each signal came out as. rclpy's take builds
every message with Python code: a ``KeyboardInterrupt`` raised inside that comes out of the
extension as a ``RuntimeError`` naming no signal (the coupler once exited 1, with a traceback,
on Ctrl-C).
"""

import json
import os
import random
import signal
import sys

from contact_coupler.graph import node_common as nc
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray


def main(trials: int) -> dict:
    nc.init(None)
    node = nc.Node("signal_during_transport")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     history=HistoryPolicy.KEEP_LAST)
    pub = node.create_publisher(Float64MultiArray, "signal_during_transport", qos)
    taken = []
    inbox = nc.Inbox(node, [node.create_subscription(
        Float64MultiArray, "signal_during_transport", taken.append, qos)])
    msg = Float64MultiArray(data=[1.0] * 300)
    signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), signal.SIGINT))
    seen = {"KeyboardInterrupt": 0, "other": 0, "errors": [], "taken": 0}
    rng = random.Random(1)
    for _ in range(trials):
        try:
            signal.setitimer(signal.ITIMER_REAL, rng.uniform(0.0005, 0.02))
            while True:
                for _ in range(20):
                    pub.publish(msg)
                inbox.wait(0.01)
        except KeyboardInterrupt:
            seen["KeyboardInterrupt"] += 1
        except Exception as e:
            seen["other"] += 1
            seen["errors"].append(f"{type(e).__name__}: {e}"[:200])
    seen["taken"] = len(taken)
    nc.shutdown(node, None)
    return seen


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]))))
