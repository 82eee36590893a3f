"""The loop of a partner node (catenary or vehicle_track): build the end, say ready, answer
each request of the coupler with one call of the end, stop when told or when the coupler
has gone silent.

A role supplies ``build(scenario) -> handler`` where the handler has ``ready() -> dict``
(JSON-able state at t = 0) and ``answer(kind, payload, peers) -> payload`` (raising ``KeyError``
for a kind it does not serve); ``peers.reply_of(role, seq, kind)`` gives it the payload of
another partner's reply to the coupler for the same step (the roles of ``protocol.PEERS``),
or None when that
reply is an error, does not come within the timeout, or the coupler sends its next request
first (it has given up on this one). Requests are queued by their callback and answered in
order by the loop, so that a request arriving while the handler waits for a peer is kept for
later, not answered inside the wait. Protocol and topics: ``protocol``.
"""

from __future__ import annotations

import json
import time
from collections import deque

from . import node_common as nc  # first: it sets the BLAS threads before numpy loads

from rclpy.duration import Duration  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from .. import interrupts  # noqa: E402
from ..errors import UsageError  # noqa: E402
from ..scenario import ScenarioError  # noqa: E402
from .protocol import (ERROR, AnswerWithError, KIND_NAMES, PEERS, READY_QOS, STEP_QOS, STOP, SequenceCheck,
                       SequenceError, listeners, message, topic, unpack)

POLL_S = 0.05  # how often an idle partner looks at its watchdog
ACK_WAIT_S = 2.0  # how long the last reply may take to be acknowledged before the node exits


class _Stop(Exception):
    pass


def serve(role: str, build, argv: list[str] | None = None, parameters: dict | None = None,
          node_name: str | None = None) -> int:
    """Run the partner node of ``role``; its exit status. ``parameters``: further node
    parameters and their defaults, whose values go to ``build(scenario, values)``."""
    nc.init(argv)
    node = None
    try:
        node = nc.Node(node_name or role)
        p = nc.declare_run_parameters(node)
        try:
            if parameters is None:
                handler = build(nc.load(p))
            else:
                values = {}
                for k, v in parameters.items():
                    try:
                        values[k] = node.declare_parameter(k, v).value
                    except nc.rclpy.exceptions.InvalidParameterTypeException as e:
                        raise UsageError(f"parameter {k!r}: must be a {type(v).__name__} like "
                                         f"{v!r} ({e})") from None
                handler = build(nc.load(p), values)
        except (ScenarioError, UsageError) as e:
            nc.error(role, str(e))
            return nc.EXIT_USAGE
        return _Partner(role, node, handler, p).loop()
    except (KeyboardInterrupt, Exception) as e:
        if interrupts.from_signal(e):  # also a signal inside a compiled call's callback
            return nc.EXIT_INTERRUPTED
        raise
    finally:
        nc.shutdown(node, None)


class _Partner:
    def __init__(self, role, node, handler, p):
        self.role, self.node, self.handler = role, node, handler
        self.timeout, self.startup_timeout = p["timeout_s"], p["startup_timeout_s"]
        self.reply = node.create_publisher(Float64MultiArray, topic(role, "reply"), STEP_QOS)
        self.ready = node.create_publisher(String, topic(role, "ready"), READY_QOS)
        requests = node.create_subscription(Float64MultiArray, topic(role, "request"),
                                            self._on_request, STEP_QOS)
        self.inbox = nc.Inbox(node, [requests])
        self.pending = deque()  # requests not yet answered
        self.peer_replies = {r: deque() for r in PEERS[role]}
        # while waiting for a peer, a request from the coupler must end the wait too
        self.peer_inbox = nc.Inbox(node, [requests, *(
            node.create_subscription(Float64MultiArray, topic(r, "reply"),
                                     lambda m, r=r: self.peer_replies[r].append(m), STEP_QOS)
            for r in PEERS[role])])
        self.seq = SequenceCheck(f"{role}: request from the coupler")
        self.token = p["run_token"]
        self.last_heard = None  # a request's arrival, or the end of our answer to one
        self.step = None  # of the request being answered
        # wall time in the handler (of it, waiting for a peer's reply) and in publish
        self.compute_s = self.peer_wait_s = self.publish_s = 0.0
        self.failure = None
        self.stopped = False

    def loop(self) -> int:
        t0 = time.monotonic()
        # the ready message is latched; the replies need their subscribers (the coupler and
        # the partners listening to this one) matched first, or the first ones would be lost
        need = listeners(self.role)
        while self.reply.get_subscription_count() < need:
            if time.monotonic() - t0 > self.startup_timeout:
                nc.error(self.role, f"{topic(self.role, 'reply')} has "
                                    f"{self.reply.get_subscription_count()} of its {need} "
                                    f"subscribers after {self.startup_timeout:g} s")
                return nc.EXIT_FAILED
            time.sleep(POLL_S)  # discovery runs in the middleware's threads
        doc = dict(self.handler.ready(), role=self.role, run_token=self.token)
        self.ready.publish(String(data=json.dumps(doc)))
        while not self.stopped:
            if not self.pending:
                self.inbox.wait(POLL_S)
            while self.pending and not self.stopped and self.failure is None:
                self._answer(self.pending.popleft())
                # the coupler owes the next request from our answer on, not from its
                # request: an answer that waited for a peer (up to the same timeout) must
                # not use up the coupler's time
                self.last_heard = time.monotonic()
            if self.failure is not None:
                nc.error(self.role, self.failure)
                self._flush()  # the error reply that says why
                return nc.EXIT_FAILED
            since = self.last_heard if self.last_heard is not None else t0
            limit = self.timeout if self.last_heard is not None else self.startup_timeout
            if time.monotonic() - since > limit:
                nc.error(self.role, f"the coupler went silent: no request for {limit:g} s"
                                    + ("" if self.last_heard is None else
                                       f" after the answer to request {self.seq.last}"))
                return nc.EXIT_FAILED
        self._flush()  # the goodbye
        return nc.EXIT_OK

    def _flush(self) -> None:
        # a last reply is reliable only while this publisher lives: let it be acknowledged
        # (a node that exited at once lost the error reply naming its failure, now and then)
        self.reply.wait_for_all_acked(Duration(seconds=ACK_WAIT_S))

    def _on_request(self, msg) -> None:
        self.last_heard = time.monotonic()
        self.pending.append(msg)

    def reply_of(self, role, seq, kind):
        """The payload of ``role``'s reply ``seq`` to the coupler (see the module docstring)."""
        got = self.peer_replies[role]
        t0 = time.monotonic()
        try:
            return self._reply_of(role, seq, kind, got, t0)
        finally:
            self.peer_wait_s += time.monotonic() - t0

    def _reply_of(self, role, seq, kind, got, t0):
        while True:
            while got:
                rseq, rstep, rkind, payload, _ = unpack(got[0])
                if rseq < seq:  # a reply meant for the coupler alone (a head response, ...)
                    got.popleft()
                    continue
                if rseq > seq:
                    raise SequenceError(f"{self.role}: the {role} node's reply {seq} never "
                                        f"arrived (reply {rseq} did)")
                got.popleft()
                if rkind == ERROR:
                    return None
                if (rstep, rkind) != (self.step, kind):
                    raise SequenceError(
                        f"{self.role}: the {role} node's reply {seq} answers "
                        f"{KIND_NAMES.get(rkind, rkind)} of step {rstep}, not "
                        f"{KIND_NAMES.get(kind, kind)} of step {self.step}")
                return payload
            waited = time.monotonic() - t0
            if self.pending or waited > self.timeout:
                return None
            self.peer_inbox.wait(min(POLL_S, self.timeout - waited))

    def _answer(self, msg) -> None:
        seq, step, kind, payload, _ = unpack(msg)
        try:
            self.seq.check(seq)
        except SequenceError as e:
            self.failure = str(e)
            self.reply.publish(message(seq, step, ERROR, error=f"SequenceError: {e}"))
            return
        if kind == STOP:
            # the coupler checks that we saw exactly the requests it sent; the times say where
            # a graph step's time went (graph.json)
            self.reply.publish(message(seq, step, STOP,
                                       (self.seq.last, self.compute_s, self.peer_wait_s,
                                        self.publish_s)))
            self.stopped = True
            return
        self.step = step
        t0 = time.perf_counter()
        try:
            out = self.handler.answer(kind, payload, self)
        except AnswerWithError as e:
            self.reply.publish(message(seq, step, kind, e.payload, error=str(e)))
            return
        except SequenceError as e:
            self.failure = str(e)
            self.reply.publish(message(seq, step, ERROR, error=f"SequenceError: {e}"))
            return
        except KeyError:
            self.reply.publish(message(seq, step, ERROR, error=(
                f"ValueError: the {self.role} node does not serve a "
                f"{KIND_NAMES.get(kind, kind)!r} request")))
            return
        except Exception as e:  # a diverging subsystem: the coupler reports it and stops
            self.reply.publish(message(seq, step, ERROR, error=f"{type(e).__name__}: {e}"))
            return
        t1 = time.perf_counter()
        self.reply.publish(message(seq, step, kind, out))
        self.compute_s += t1 - t0
        self.publish_s += time.perf_counter() - t1
