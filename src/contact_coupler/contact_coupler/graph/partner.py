"""The loop of a partner node (catenary or vehicle_track): build the end, say ready, answer
each request of the coupler with one call of the end, stop when told or when the coupler
has gone silent.

A role supplies ``build(scenario) -> handler`` where the handler has ``ready() -> dict``
(JSON-able state at t = 0) and ``answer(kind, payload) -> payload`` (raising ``KeyError`` for
a kind it does not serve). Protocol and topics: ``protocol``.
"""

from __future__ import annotations

import json
import time

from . import node_common as nc  # first: it sets the BLAS threads before numpy loads

from rclpy.duration import Duration  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from .protocol import (ERROR, KIND_NAMES, READY_QOS, STEP_QOS, STOP, SequenceCheck,
                       SequenceError, message, topic, unpack)

POLL_S = 0.05  # how often an idle partner looks at its watchdog
ACK_WAIT_S = 2.0  # how long the last reply may take to be acknowledged before the node exits


class _Stop(Exception):
    pass


def serve(role: str, build, argv: list[str] | None = None) -> int:
    """Run the partner node of ``role``; its exit status."""
    from ..cli import UsageError
    from ..scenario import ScenarioError
    nc.init(argv)
    node = None
    try:
        node = nc.Node(role)
        p = nc.declare_run_parameters(node)
        try:
            handler = build(nc.load(p))
        except (ScenarioError, UsageError) as e:
            nc.error(role, str(e))
            return nc.EXIT_USAGE
        return _Partner(role, node, handler, p).loop()
    except KeyboardInterrupt:
        return nc.EXIT_INTERRUPTED
    finally:
        nc.shutdown(node, None)


class _Partner:
    def __init__(self, role, node, handler, p):
        self.role, self.node, self.handler = role, node, handler
        self.timeout, self.startup_timeout = p["timeout_s"], p["startup_timeout_s"]
        self.reply = node.create_publisher(Float64MultiArray, topic(role, "reply"), STEP_QOS)
        self.ready = node.create_publisher(String, topic(role, "ready"), READY_QOS)
        self.inbox = nc.Inbox(node, [node.create_subscription(
            Float64MultiArray, topic(role, "request"), self._on_request, STEP_QOS)])
        self.seq = SequenceCheck(f"{role}: request from the coupler")
        self.token = p["run_token"]
        self.last_request = None
        self.failure = None
        self.stopped = False

    def loop(self) -> int:
        t0 = time.monotonic()
        # the ready message is latched; the replies need the coupler's subscription first
        while self.reply.get_subscription_count() == 0:
            if time.monotonic() - t0 > self.startup_timeout:
                nc.error(self.role, f"no coupler subscribed to {topic(self.role, 'reply')} "
                                    f"within {self.startup_timeout:g} s")
                return nc.EXIT_FAILED
            time.sleep(POLL_S)  # discovery runs in the middleware's threads
        doc = dict(self.handler.ready(), role=self.role, run_token=self.token)
        self.ready.publish(String(data=json.dumps(doc)))
        while not self.stopped:
            self.inbox.wait(POLL_S)
            if self.failure is not None:
                nc.error(self.role, self.failure)
                return nc.EXIT_FAILED
            since = self.last_request if self.last_request is not None else t0
            limit = self.timeout if self.last_request is not None else self.startup_timeout
            if time.monotonic() - since > limit:
                nc.error(self.role, f"the coupler went silent: no request for {limit:g} s"
                                    + ("" if self.last_request is None else
                                       f" after request {self.seq.last}"))
                return nc.EXIT_FAILED
        # the goodbye is reliable only while this publisher lives: let it be acknowledged
        self.reply.wait_for_all_acked(Duration(seconds=ACK_WAIT_S))
        return nc.EXIT_OK

    def _on_request(self, msg) -> None:
        self.last_request = time.monotonic()
        seq, step, kind, payload, _ = unpack(msg)
        try:
            self.seq.check(seq)
        except SequenceError as e:
            self.failure = str(e)
            self.reply.publish(message(seq, step, ERROR, error=f"SequenceError: {e}"))
            return
        if kind == STOP:
            # the coupler checks that we saw exactly the requests it sent
            self.reply.publish(message(seq, step, STOP, (self.seq.last,)))
            self.stopped = True
            return
        try:
            out = self.handler.answer(kind, payload)
        except KeyError:
            self.reply.publish(message(seq, step, ERROR, error=(
                f"ValueError: the {self.role} node does not serve a "
                f"{KIND_NAMES.get(kind, kind)!r} request")))
            return
        except Exception as e:  # a diverging subsystem: the coupler reports it and stops
            self.reply.publish(message(seq, step, ERROR, error=f"{type(e).__name__}: {e}"))
            return
        self.reply.publish(message(seq, step, kind, out))
