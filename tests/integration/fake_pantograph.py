"""A pantograph node written from docs/pantograph-interface.md alone, with rclpy and nothing
of railcat: a massless spring head (z = (F_static - fc) / k, the roof ignored).

    python fake_pantograph.py [--interface NAME] [--silent-after STEP] [--answers once]
                              [--bad-reply-at STEP]

``--interface`` says another interface version in the ready message; ``--silent-after`` stops
answering (the node stays alive) once a request for a later step arrives; ``--bad-reply-at``
answers that step's request with one value too few.
"""

import argparse
import json
import sys
from array import array

import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, String

K = 2.0e4  # N/m
F_STATIC = 120.0  # N
STEP = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=16,
                  reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
HEAD, COMMIT, STOP, COMMIT_NEXT = 5, 3, 4, 6


def main() -> int:
    a = argparse.ArgumentParser()
    a.add_argument("--interface", default="railcat-pantograph/1")
    a.add_argument("--silent-after", type=int, default=None)
    a.add_argument("--answers", default="iterate")
    a.add_argument("--bad-reply-at", type=int, default=None)
    args = a.parse_args()
    rclpy.init()
    node = rclpy.create_node("fake_pantograph")
    reply = node.create_publisher(Float64MultiArray, "/railcat/pantograph/reply", STEP)
    ready = node.create_publisher(String, "/railcat/pantograph/ready", LATCHED)
    seen = [0]
    done = [False]

    def head():  # z0, c of one pantograph
        return [F_STATIC / K, -1.0 / K]

    def on_request(m):
        seq, step, kind = (int(v) for v in m.data[:3])
        p = list(m.data[3:])
        if args.silent_after is not None and step > args.silent_after:
            return
        seen[0] += 1
        if kind == HEAD:
            out = head()
        elif kind in (COMMIT, COMMIT_NEXT):
            fc = p[1]
            out = [(F_STATIC - fc) / K, 0.0]
            if kind == COMMIT_NEXT:
                out += head()
        elif kind == STOP:
            out = [seen[0]]
            done[0] = True
        else:
            return
        if step == args.bad_reply_at:
            out = out[:-1]
        r = Float64MultiArray()
        r.data = array("d", [seq, step, kind, *out])
        reply.publish(r)

    node.create_subscription(Float64MultiArray, "/railcat/pantograph/request", on_request, STEP)
    # the ready message once the coupler's reply subscription is matched (the interface's rule:
    # a reply published before it would be lost)
    while rclpy.ok() and reply.get_subscription_count() == 0:
        rclpy.spin_once(node, timeout_sec=0.05)
    ready.publish(String(data=json.dumps(dict(
        interface=args.interface, name="fake_pantograph", pantographs=1,
        static_force=[F_STATIC], head_z0=[0.0], answers=args.answers))))
    try:
        while rclpy.ok() and not done[0]:
            rclpy.spin_once(node, timeout_sec=0.1)
        # the goodbye is reliable only while its publisher lives: let it be acknowledged
        reply.wait_for_all_acked(Duration(seconds=2.0))
    except KeyboardInterrupt:
        pass
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
