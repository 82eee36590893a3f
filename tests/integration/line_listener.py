"""An outside ROS 2 node that listens to a graph run's live line topics (test_graph.py).

    python line_listener.py OUT.json

Subscribes to the geometry topics of ``contact_coupler.recording`` (and the latched supports)
on the environment's ROS_DOMAIN_ID, prints ``listening`` once its subscriptions exist, and on
SIGINT writes what it received to OUT.json: per topic, each message's stamp [ns], frame, point
coordinates and the wall time it arrived.
"""

import json
import signal
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import PointCloud2
from visualization_msgs.msg import Marker

from contact_coupler.recording import GEOMETRY, SUPPORT_TOPIC


def _points(msg) -> list:
    if isinstance(msg, PointCloud2):
        xyz = np.frombuffer(bytes(msg.data), np.float32).reshape(-1, 3)
        return dict(width=msg.width, xyz=xyz.astype(float).tolist())
    return dict(type=msg.type, ns=msg.ns,
                xyz=[[p.x, p.y, p.z] for p in msg.points])


def main(out: str) -> int:
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("line_listener")
    got = {}

    def keep(topic):
        def callback(msg):
            got.setdefault(topic, []).append(dict(
                stamp_ns=msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec,
                frame=msg.header.frame_id, wall=time.time(), **_points(msg)))
        return callback

    # what RViz subscribes with (reliable, volatile); the supports are latched
    volatile = QoSProfile(depth=100)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    for name in GEOMETRY:
        for what, cls in (("points", PointCloud2), ("markers", Marker)):
            topic = f"/catenary/{name}/{what}"
            node.create_subscription(cls, topic, keep(topic), volatile)
    node.create_subscription(PointCloud2, SUPPORT_TOPIC, keep(SUPPORT_TOPIC), latched)
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    print("listening", flush=True)
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.05)
    with open(out, "w") as f:
        json.dump(got, f)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
