"""The lockstep protocol of the railcat ROS 2 graph: topics, QoS, message layouts.

Three nodes: ``coupler`` (contact_coupler) runs the coupling loop; ``catenary``
(catenary_sim) and ``vehicle_track`` (vehicle_track_sim, the pantograph on the vehicle on the
track) each hold one end of the coupling (``contact_coupler.ends``). For each partner ROLE:

- ``/railcat/ROLE/ready``   std_msgs/String, JSON, reliable + transient local (latched): sent
  once when the partner has built its subsystem; its state at t = 0 and the run token;
- ``/railcat/ROLE/request`` std_msgs/Float64MultiArray, coupler -> partner, reliable;
- ``/railcat/ROLE/reply``   std_msgs/Float64MultiArray, partner -> coupler, reliable;
- ``/clock``                rosgraph_msgs/Clock, the coupler's simulation time after each step.

A request's data is ``[seq, step, kind, *payload]`` and its reply ``[seq, step, kind,
*payload]`` with the same seq, step and kind. ``seq`` counts the requests to that partner from
1 without gaps: a partner refuses a request whose seq is not the next one, the coupler a reply
that does not answer its request, so a lost or reordered message stops the run with a message
saying which. An error in a partner (a diverging catenary, say) comes back as kind ``ERROR``
with the exception's class and text in ``layout.dim[0].label``.

Per step on the converged path there is one exchange with each partner, both in flight at
once. The coupler sends the vehicle ``COMMIT`` (step n under the converged force; the reply
carries the pantograph's head response for step n + 1) and the catenary ``COMMIT_NEXT``: commit
step n, then make the impedance trial of step n + 1. That trial needs the head response of
step n + 1, which only the vehicle's commit reply holds, so the catenary also listens to the
vehicle's replies (``PEERS``) and takes from there the one whose seq the coupler named in its
request; meanwhile it commits, in parallel with the vehicle's step. Its reply carries the commit
(support uplift, Newton counts, nodes when asked) and the trial's result with the inputs it used
(time, position, head response, stiffness); the coupler uses that trial for step n + 1 only if
those inputs are exactly the ones its coupling step then asks for, so the graph does the
in-process run's arithmetic in its order: commit n, trial n + 1. If the vehicle's reply is an
error or does not come within the timeout, or the coupler sends something else meanwhile, the
catenary commits without the trial (status ``NO_TRIAL``) and the coupler asks for it in an
``IMPEDANCE`` exchange; a trial that raises comes back as ``TRIAL_FAILED`` with the exception in
the label, raised when the coupling step asks for that trial (where the in-process run raises
it). Extra exchanges: the head response and the impedance trial of step 1, and the ``TRIAL``s
of the Newton fallback when the impedance trial does not close a step; the last step's commit
is a plain ``COMMIT`` (no step follows). A trial's reply carries the catenary's Newton counts.

``STOP`` ends a run: its reply carries the number of requests the partner saw (the coupler
checks it against what it sent) and the wall time it spent in its subsystem's calls, of that
waiting for a peer's reply, and publishing (``graph.json``).

Message data are ``array.array('d')``: assigning a numpy array to ``Float64MultiArray.data``
costs about 1 ms, an array.array about 10 microseconds.
"""

from __future__ import annotations

from array import array

import numpy as np
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..observe import LineLayout

ROLES = ("catenary", "vehicle_track")

# request kinds (catenary: IMPEDANCE, TRIAL, COMMIT, COMMIT_NEXT, STOP; vehicle_track: HEAD,
# COMMIT, STOP)
IMPEDANCE, TRIAL, COMMIT, STOP, HEAD, COMMIT_NEXT, ERROR = 1, 2, 3, 4, 5, 6, 9
KIND_NAMES = {IMPEDANCE: "impedance trial", TRIAL: "trial", COMMIT: "commit", STOP: "stop",
              HEAD: "head response", COMMIT_NEXT: "commit and next impedance trial",
              ERROR: "error"}
# what became of the trial of a COMMIT_NEXT
TRIAL_MADE, NO_TRIAL, TRIAL_FAILED = 1, 0, 2
# Every quantity of a pantograph comes once per pantograph (n of them, the scenario's train,
# the leading one first), as consecutive blocks of n values; C (the contact points'
# compliances, d z_wire_i / d fc_j) as n * n values by rows. Payloads:
#   catenary IMPEDANCE   (t, stiffness, x[n], z_head0[n], c_head[n]) -> (z_wire[n], C, fc[n],
#                        the three Newton counts)
#   catenary TRIAL       (t, fc[n], x[n]) -> (z_wire[n], C, the three Newton counts)
#   catenary COMMIT      (geometry 0/1) -> (support uplift, the three Newton counts, nodes)
#   catenary COMMIT_NEXT (geometry 0/1, t, stiffness, seq of the vehicle's commit request,
#                        head offset[n], x[n]) -> (support uplift, the three Newton counts, the
#                        trial: next_trial_size(n) values, nodes when asked)
#   vehicle  HEAD        (t,) -> (z0[n], c[n])
#   vehicle  COMMIT      (t, t_next, fc[n]) -> (z0[n], c[n] of t_next, each car's state)
# The trial of a COMMIT_NEXT: status, then the inputs it was made with (t, stiffness, x[n],
# z_head0[n], c_head[n]), then its result (z_wire[n], C, fc[n]).


def trial_inputs_size(n: int) -> int:
    return 2 + 3 * n


def next_trial_size(n: int) -> int:
    """Values of the trial in a COMMIT_NEXT reply for n pantographs."""
    return 1 + trial_inputs_size(n) + 2 * n + n * n
# whose replies each role listens to besides its requests (see above)
PEERS = {"catenary": ("vehicle_track",), "vehicle_track": (), "pantograph": ()}


def listeners(role: str) -> int:
    """How many subscriptions the replies of ``role`` must have matched before it is ready:
    the coupler and the partners that listen to it."""
    return 1 + sum(role in peers for peers in PEERS.values())

# Only one message is ever in flight per topic (lockstep); the depth is a margin.
STEP_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=16,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
# The last message kept for late joiners ("latched").
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
# A partner is ready long before the coupler may have subscribed.
READY_QOS = LATCHED_QOS


def head_response_of(vehicle_commit_reply, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(z0[n], c[n]) of the next step from a vehicle_track commit reply [z0[n], c[n], ...]."""
    r = np.asarray(vehicle_commit_reply, dtype=float)
    return r[:n].copy(), r[n:2 * n].copy()


class AnswerWithError(Exception):
    """Raised by a partner's handler: reply with this payload and this error text (the commit
    of a COMMIT_NEXT went through, its trial raised)."""

    def __init__(self, payload, error: str):
        super().__init__(error)
        self.payload = payload


def topic(role: str, what: str) -> str:
    return f"/railcat/{role}/{what}"


def message(seq: int, step: int, kind: int, payload=(), error: str | None = None
            ) -> Float64MultiArray:
    m = Float64MultiArray()
    head = array("d", (seq, step, kind))
    if isinstance(payload, np.ndarray):
        head.frombytes(np.ascontiguousarray(payload, dtype=float).tobytes())
    else:
        head.extend(payload)
    m.data = head
    if error is not None:
        m.layout.dim = [MultiArrayDimension(label=error, size=0, stride=0)]
    return m


def unpack(m: Float64MultiArray) -> tuple[int, int, int, np.ndarray, str | None]:
    """(seq, step, kind, payload, error text or None) of a request or reply."""
    d = np.frombuffer(m.data, dtype=float) if len(m.data) else np.zeros(3)
    error = m.layout.dim[0].label if m.layout.dim else None
    return int(d[0]), int(d[1]), int(d[2]), d[3:], error


class SequenceError(RuntimeError):
    """A message was lost, repeated or reordered."""


class SequenceCheck:
    """Counts the messages of one direction and refuses any but the next."""

    def __init__(self, what: str):
        self.what, self.last = what, 0

    def check(self, seq: int) -> None:
        if seq != self.last + 1:
            raise SequenceError(f"{self.what}: message {seq} arrived after {self.last}; "
                                f"expected {self.last + 1} (lost, repeated or reordered)")
        self.last = seq


# --- the line's layout in the catenary's ready message (JSON: floats round-trip exactly) ---

_LAYOUT_INDEX = ("mw_nodes", "cw_nodes", "drop_top", "drop_bot", "cw_supports", "mw_supports")


def layout_to_json(layout) -> dict:
    doc = {name: getattr(layout, name).tolist() for name in _LAYOUT_INDEX}
    doc["nodes0"] = layout.nodes0.ravel().tolist()
    doc["support_x"] = layout.support_x.tolist()
    return doc


def layout_from_json(doc: dict):
    index = {name: np.asarray(doc[name], dtype=int) for name in _LAYOUT_INDEX}
    return LineLayout(nodes0=np.asarray(doc["nodes0"], dtype=float).reshape(-1, 3),
                      support_x=np.asarray(doc["support_x"], dtype=float), **index)
