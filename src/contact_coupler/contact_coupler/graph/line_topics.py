"""The deformed line on ROS 2 topics while a graph run goes, so that RViz and Foxglove draw the
wires live.

The coupler publishes the geometry topics of the recording (``recording``, which lists them):
``/catenary/{messenger,contact_wire,droppers}/points`` (``sensor_msgs/PointCloud2``) and
``/catenary/{messenger,contact_wire,droppers}/markers`` (``visualization_msgs/Marker``), frame
``line``, stamped with simulation time, every ``geometry_stride`` steps (``--geometry-hz``,
default 50 per second of simulation time); and ``/catenary/supports/points`` once, latched
(transient local), so that a viewer started late still gets the supports. ``/clock`` comes from
the coupler's transport. The messages are the recording's: the same templates serialize them
(CDR bytes, published as they are), so the live topics and the recording cannot differ.

Geometry is asked of the catenary, and published, only at the steps where a geometry topic has
a subscriber: the node table is the bulky part of a reply, and a run that nobody watches pays
nothing for it. QoS: reliable, volatile, keep-last 10, as the recording offers (a reliable
publisher serves reliable and best-effort subscribers alike; keep-last never blocks the run on
a slow viewer).
"""

from __future__ import annotations

import importlib

from rclpy.qos import QoSProfile

from ..recording import (DEFAULT_GEOMETRY_HZ, GEOMETRY_TOPICS, POINTS, SUPPORT_TOPIC,
                         _typestore, geometry_channels, stride, support_cloud)
from .protocol import LATCHED_QOS

LIVE_QOS = QoSProfile(depth=10)  # reliable, volatile, keep-last


def _message_class(msgtype: str):
    package, _, name = msgtype.partition("/msg/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


class LineTopics:
    """Observer (``observe.Observer``) of the coupler that publishes the line on ROS 2."""

    def __init__(self, node, dt: float, geometry_hz: float | None = DEFAULT_GEOMETRY_HZ):
        # the publishers from the start, so that viewers are matched while the partners start
        # (made at step 0, they matched an outside subscriber only after a run of 1.3 s had
        # ended in 2 of 5 tries)
        self.publishers = [node.create_publisher(_message_class(msgtype), topic, LIVE_QOS)
                           for topic, msgtype in GEOMETRY_TOPICS]
        self.supports = node.create_publisher(_message_class(POINTS), SUPPORT_TOPIC,
                                              LATCHED_QOS)
        self.geometry_stride = stride(geometry_hz, dt)
        self.channels = []

    def wants_geometry(self, k: int) -> bool:
        return (k % self.geometry_stride == 0
                and any(pub.get_subscription_count() for pub in self.publishers))

    def begin(self, scenario, line) -> None:
        ts = _typestore()
        self.channels = [(pub, template, idx, dtype) for pub, (_, _, template, idx, dtype)
                         in zip(self.publishers, geometry_channels(ts, line))]
        self.supports.publish(support_cloud(ts, line))

    def step(self, sample, nodes) -> None:
        if nodes is not None and sample.k % self.geometry_stride == 0:
            self._publish(round(sample.t * 1e9), nodes)

    def _publish(self, t_ns: int, nodes) -> None:
        for pub, template, idx, dtype in self.channels:
            if pub.get_subscription_count():
                pub.publish(template.make(t_ns, nodes[idx].astype(dtype)))

    def end(self, result) -> None:
        pass
