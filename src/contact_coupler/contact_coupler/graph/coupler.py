"""ROS 2 node ``coupler``: runs the coupling loop of ``simulation.run`` over topics.

    ros2 run contact_coupler coupler_node --ros-args --params-file ros_ws/params/railcat.yaml

``RosTransport`` is the loop's link to the ``catenary`` and ``vehicle_track`` nodes: each call
of the coupling step becomes a request and waits for the reply with the same sequence number,
step and kind (``protocol``), except where a reply has answered it ahead: the head response of
step n + 1 comes with the vehicle's commit of step n, and the catenary's impedance trial of
step n + 1 with its commit of step n (``COMMIT_NEXT``), used only when the coupling step asks
for exactly that trial, so that the converged path costs one exchange per step. Before step 0
it waits for both partners' ready messages (which carry their state at t = 0 and must carry
this run's token) and for their request subscriptions to match, so no message is published
before discovery. A partner that does not
answer within ``timeout_s`` is reported by name and the run stops with its outputs written.

With the parameter ``pantograph: external`` the coupler talks to a pantograph node of the open
interface instead of the vehicle_track node (``ExternalTransport``, ``pantograph_interface``).

Parameters: those of ``node_common`` and
- ``pantograph`` (string): ``built-in`` (default) or ``external``;
- ``out`` (string): output directory (default ``recordings/<scenario name>``);
- ``quiet`` (bool): no progress display;
- ``run_args`` (string array): further ``railcat run`` options for the recording and viewer,
  parsed as on the command line.

The deformed line goes out live on the recording's geometry topics (``line_topics``).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from . import node_common as nc  # first: it sets the BLAS threads before numpy loads

import numpy as np  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Float64MultiArray, String  # noqa: E402

from catenary_sim.core.cable import CableConvergenceError  # noqa: E402
from catenary_sim.core.model import CatenaryDivergence  # noqa: E402
from vehicle_track_sim.vehicle_track_node import unflatten, unflatten_cars  # noqa: E402

from .. import interrupts, live  # noqa: E402
from ..core.coupling import CouplingDivergence  # noqa: E402
from ..errors import UsageError  # noqa: E402
from ..outputs import run_and_report, scenario_record  # noqa: E402
from ..scenario import ScenarioError  # noqa: E402
from ..ends import Roof, compile_kernels  # noqa: E402
from ..simulation import Initial, PartnerLost, head_offset, pantograph_positions  # noqa: E402
from . import pantograph_interface as pi  # noqa: E402
from .line_topics import LineTopics  # noqa: E402
from .protocol import (COMMIT, COMMIT_NEXT, ERROR, HEAD, IMPEDANCE, KIND_NAMES,  # noqa: E402
                       READY_QOS, ROLES, STEP_QOS, STOP, TRIAL, TRIAL_FAILED, TRIAL_MADE,
                       head_response_of, layout_from_json, message, next_trial_size,
                       topic, trial_inputs_size, unpack)

STOP_WAIT_S = 2.0  # how long to wait for the partners' goodbye at the end


class RosTransport:
    """The coupling's view of the subsystems, over topics (see ``core.coupling.Transport``)."""

    roles = ROLES  # the partners

    def __init__(self, node, executor, s, timeout_s: float, startup_timeout_s: float,
                 run_token: str = ""):
        self.node, self.executor, self.s = node, executor, s
        roles = self.roles
        self.dt = s.simulation.time_step
        self.x = pantograph_positions(s)  # where the catenary's trial ahead is made
        self.n = len(s.train)  # pantographs
        self.timeout = timeout_s
        self.token = run_token
        self.req = {r: node.create_publisher(Float64MultiArray, topic(r, "request"), STEP_QOS)
                    for r in roles}
        self.seq = dict.fromkeys(roles, 0)
        self.replies = dict.fromkeys(roles)
        self.label = dict.fromkeys(roles)
        self.ready = dict.fromkeys(roles)
        self.refused = None  # why a partner's ready message was refused
        self.inbox = nc.Inbox(node, [
            node.create_subscription(Float64MultiArray, topic(r, "reply"),
                                     lambda m, r=r: self._on_reply(r, m), STEP_QOS)
            for r in roles])
        for r in roles:
            node.create_subscription(String, topic(r, "ready"),
                                     lambda m, r=r: self._on_ready(r, m), READY_QOS)
        self.clock = node.create_publisher(Clock, "/clock", STEP_QOS)
        self.commits = 0  # committed steps
        self.exchanges = 0  # round trips (parallel requests count once)
        self.exchange_s = 0.0  # wall time spent in them
        self.publish_s = 0.0  # wall time building and publishing the requests
        # each partner's compute_s, peer_wait_s and publish_s, from its goodbye
        self.partner_times = dict.fromkeys(roles)
        self._next_head = None
        self._next_trial = None  # (status, inputs, outputs, error) of the trial ahead
        self.trials_ahead = dict.fromkeys(("used", "not_made", "asked"), 0)
        self._newton = (0, 0, 0)  # the catenary's trials, Newton iterations, local ones
        self.lost = set()  # partners that went silent
        self.saw = None  # what the partners saw, once stopped
        self._wait_ready(startup_timeout_s)

    # --- protocol ------------------------------------------------------------------------

    def _on_ready(self, role, m) -> None:
        doc = json.loads(m.data)
        if self.token and doc.get("run_token") != self.token:
            return  # a node of another run on the same domain: not ours
        self.ready[role] = doc

    def _on_reply(self, role, m) -> None:
        self.replies[role] = m

    def _wait_ready(self, limit: float) -> None:
        t0 = time.monotonic()
        while True:
            if self.refused is not None:
                raise PartnerLost(self.refused)
            missing = [r for r in self.roles
                       if self.ready[r] is None or self.req[r].get_subscription_count() == 0]
            if not missing:
                return
            if time.monotonic() - t0 > limit:
                raise PartnerLost(
                    f"the {' and '.join(missing)} node{'s' if len(missing) > 1 else ''} did "
                    f"not become ready within {limit:g} s (not started, wrong ROS_DOMAIN_ID, "
                    "or a bad scenario: see its own message)")
            with interrupts.held():  # see interrupts: rclpy's take calls back into Python
                self.executor.spin_once(timeout_sec=0.05)

    def _send(self, role, step, kind, payload=()) -> None:
        # a request is counted and published, or neither: a Ctrl-C between the two left the
        # partner a number short, and it refused the goodbye as a gap in the sequence
        with interrupts.held():
            self.seq[role] += 1
            self.replies[role] = None
            t0 = time.perf_counter()
            self.req[role].publish(message(self.seq[role], step, kind, payload))
            self.publish_s += time.perf_counter() - t0

    def _receive(self, roles, step, kind, limit=None, skip_older=False, count=True) -> dict:
        """The payloads of the replies of ``roles`` to their pending requests; the error text
        a reply may carry beside its payload goes to ``self.label``. ``count``: this ends an
        exchange (a reply awaited as part of a larger one does not)."""
        limit = self.timeout if limit is None else limit
        t0 = time.monotonic()
        out = {}
        while len(out) < len(roles):
            for r in roles:
                m = self.replies[r]
                if r in out or m is None:
                    continue
                self.replies[r] = None
                seq, rstep, rkind, payload, error = unpack(m)
                if skip_older and seq < self.seq[r]:
                    continue  # the answer to a request abandoned by Ctrl-C
                if seq != self.seq[r]:
                    raise PartnerLost(
                        f"the {r} node answered request {seq} while request {self.seq[r]} "
                        "was pending: a message was lost or reordered")
                if rkind == ERROR:
                    self._raise_partner_error(r, error)
                if (rstep, rkind) != (step, kind):
                    raise PartnerLost(
                        f"the {r} node answered {self._kind_name(r, rkind)} of step "
                        f"{rstep} to {self._kind_name(r, kind)} of step {step}")
                out[r], self.label[r] = payload, error
            if len(out) == len(roles):
                break
            waited = time.monotonic() - t0
            if waited > limit:
                silent = [r for r in roles if r not in out]
                self.lost.update(silent)
                raise PartnerLost(
                    f"the {' and '.join(silent)} node went silent: no answer to "
                    f"{self._kind_name(silent[0], kind)} of step {step} (t = {step * self.dt:.4f} s) within "
                    f"{limit:g} s")
            self.inbox.wait(min(0.05, max(limit - waited, 0.0)))
        if count:
            self.exchanges += 1
        self.exchange_s += time.monotonic() - t0
        return out

    def _kind_name(self, role: str, kind: int) -> str:
        return KIND_NAMES.get(kind, str(kind))

    def _raise_partner_error(self, role, error: str):
        name, _, text = (error or "").partition(": ")
        kinds = {"CatenaryDivergence": CatenaryDivergence,
                 "CableConvergenceError": CableConvergenceError,
                 "CouplingDivergence": CouplingDivergence}
        if name in kinds:  # the same failure as in-process, with the same words
            raise kinds[name](text)
        raise PartnerLost(f"the {role} node failed: {error}")

    def _exchange(self, role, step, kind, payload=()) -> np.ndarray:
        self._send(role, step, kind, payload)
        return self._receive((role,), step, kind)[role]

    def _step(self, t: float) -> int:
        return int(round(t / self.dt))

    # --- the coupling's transport ---------------------------------------------------------

    def start(self):
        v = self.ready["vehicle_track"]
        return self._initial(v, None if v["vehicle"] is None else
                             [unflatten(x) for x in v["vehicle"]])

    def _initial(self, pantographs: dict, vehicle) -> Initial:
        """The state at t = 0 from the catenary's ready message and the pantographs' side
        (``static_force`` and ``head_z0`` per pantograph)."""
        c = self.ready["catenary"]
        self.n_supports = len(c["layout"]["support_x"])
        self.head_offsets = np.array([
            head_offset(self.s, z, f, h)
            for z, f, h in zip(c["z_wire0"], pantographs["static_force"],
                               pantographs["head_z0"])])
        return Initial(layout_from_json(c["layout"]), c["n_dof"], c["n_unknowns"],
                       np.array(pantographs["static_force"], float),
                       self.head_offsets + np.array(pantographs["head_z0"], float),
                       np.array(c["z_wire0"]), vehicle)

    def head_response(self, t_next):
        n = self.n
        if self._next_head is not None and self._next_head[0] == t_next:
            z0, c = self._next_head[1:]
        else:  # step 1 (or after anything unusual): ask
            z0, c = head_response_of(
                self._exchange("vehicle_track", self._step(t_next), HEAD, (t_next,)), n)
        self._next_head = None
        return self.head_offsets + z0, c

    def catenary_trial(self, t_next, contact_force, x_contact):
        n = self.n
        out = self._exchange("catenary", self._step(t_next), TRIAL,
                             (t_next, *contact_force, *x_contact))
        self._newton = tuple(int(v) for v in out[n + n * n:])
        return out[:n].copy(), out[n:n + n * n].reshape(n, n).copy()

    def catenary_trial_impedance(self, t_next, x_contact, z_head0, c_head, stiffness):
        n = self.n
        inputs = (t_next, stiffness, *(float(v) for a in (x_contact, z_head0, c_head)
                                       for v in a))
        ahead, self._next_trial = self._next_trial, None
        if ahead is not None:
            status, made_with, out, error = ahead
            if status == TRIAL_FAILED:
                self._raise_partner_error("catenary", error)
            if status == TRIAL_MADE:
                if made_with != inputs:  # the catenary's state now differs from in-process
                    raise PartnerLost(
                        f"the catenary node made the trial of step {self._step(t_next)} with "
                        f"{made_with}, the coupling asks for {inputs}: a message was lost "
                        "or reordered")
                self.trials_ahead["used"] += 1
                return self._impedance_result(out)
            self.trials_ahead["not_made"] += 1
        self.trials_ahead["asked"] += 1
        out = self._exchange("catenary", self._step(t_next), IMPEDANCE, inputs)
        self._newton = tuple(int(v) for v in out[2 * n + n * n:])
        return self._impedance_result(out)

    def _impedance_result(self, out):
        """(z_wire, C, fc) from the values [z_wire[n], C (n * n), fc[n], ...]."""
        n = self.n
        return (np.array(out[:n]), np.array(out[n:n + n * n]).reshape(n, n),
                np.array(out[n + n * n:2 * n + n * n]))

    def commit(self, t_next: float, contact_force: np.ndarray, geometry: bool):
        k = self._step(t_next)
        self.commits += 1
        n = self.n
        t_after = (k + 1) * self.dt  # exactly as the loop computes the next step's time
        self._send("vehicle_track", k, COMMIT, (t_next, t_after, *contact_force))
        m = self.n_supports
        if k + 1 < self.x.shape[0]:  # the catenary makes the next step's trial right away
            self._send("catenary", k, COMMIT_NEXT,
                       (1.0 if geometry else 0.0, t_after, self.s.contact.stiffness,
                        self.seq["vehicle_track"], *self.head_offsets, *self.x[k + 1]))
            # the vehicle first: the catenary's reply waits for it, so a silent vehicle is
            # named alone. The catenary may wait up to its own timeout for the vehicle's
            # reply (a reply the coupler got but the catenary did not, from a vehicle killed
            # as it sent it) and then answers without the trial: allow for that wait too,
            # or the catenary would be named for the vehicle's silence
            veh = self._receive(("vehicle_track",), k, COMMIT, count=False)["vehicle_track"]
            cat = self._receive(("catenary",), k, COMMIT_NEXT,
                                limit=2 * self.timeout)["catenary"]
            error = self.label["catenary"]
            trial = cat[m + 3:m + 3 + next_trial_size(n)]
            k_in = 1 + trial_inputs_size(n)
            self._next_trial = (int(trial[0]), tuple(float(v) for v in trial[1:k_in]),
                                tuple(float(v) for v in trial[k_in:]), error)
            nodes_at = m + 3 + next_trial_size(n)
        else:
            self._send("catenary", k, COMMIT, (1.0 if geometry else 0.0,))
            out = self._receive(self.roles, k, COMMIT)
            cat, veh = out["catenary"], out["vehicle_track"]
            nodes_at = m + 3
        uplift = cat[:m].copy()
        self._newton = (int(cat[m]), int(cat[m + 1]), int(cat[m + 2]))
        nodes = cat[nodes_at:].reshape(-1, 3).copy() if geometry else None
        self._next_head = (t_after, *head_response_of(veh, n))
        if self.clock.get_subscription_count():  # a publish costs ~0.2 ms: only if heard
            self.clock.publish(_clock(t_next))
        return uplift, (unflatten_cars(veh[2 * n:]) if veh.size > 2 * n else None), nodes

    def newton_counts(self) -> tuple[int, int, int]:
        """(catenary trials, their Newton iterations, those on the window) as of the last
        reply: a trial made ahead is counted from the commit after it, as the in-process run
        counts it only once the coupling step has asked for it."""
        return self._newton

    def stop(self) -> dict:
        """Tell both partners the run is over; what they saw (None where they did not answer
        within ``STOP_WAIT_S``). Raises nothing: the run's own outcome matters more. Once
        only: later calls give the first one's answer."""
        if self.saw is not None:
            return self.saw
        self.saw = saw = dict.fromkeys(self.roles)
        for r in self.roles:
            if r in self.lost:
                continue
            try:
                self._send(r, 0, STOP)
                seen, *times = self._receive((r,), 0, STOP, limit=STOP_WAIT_S,
                                             skip_older=True)[r]
                saw[r] = int(seen)
                self.partner_times[r] = dict(zip(("compute_s", "peer_wait_s", "publish_s"),
                                                 times))
            except PartnerLost:
                saw[r] = None
        return saw


class ExternalTransport(RosTransport):
    """The coupling's view with a pantograph node outside railcat (``pantograph_interface``):
    the catenary node as in ``RosTransport``, the pantograph over the open interface, and the
    vehicle and track (one car per pantograph) in this process, each a ``ends.Roof``.

    The catenary's trials are plain exchanges here (``IMPEDANCE``, ``TRIAL``, ``COMMIT``):
    its ``COMMIT_NEXT`` would need the next head response, which the pantograph node gives
    only after the commit. The catenary's commit is in flight while the pantograph commits and
    answers the next head response."""

    roles = ("catenary", pi.ROLE)

    def __init__(self, node, executor, s, timeout_s: float, startup_timeout_s: float,
                 run_token: str = ""):
        self.roofs = [Roof(s, i) for i in range(len(s.train))]
        self.fixed_roof = s.vehicle_track is None
        if not self.fixed_roof:  # the vehicle steps here: compiled before the first exchange
            compile_kernels(s, catenary=False)
        self._predicted = None  # (z0, c) of the step being coupled, in the node's datum
        self._head_pending = None  # t of a HEAD request in flight
        self._z_wire = None
        # |z_head reached - (z0 + c fc)| [m], the largest of a step: the largest, the sum, steps
        self.head_mismatch_max = self.head_mismatch_sum = 0.0
        self.head_mismatch_n = 0
        super().__init__(node, executor, s, timeout_s, startup_timeout_s, run_token)
        self.answers = self.ready[pi.ROLE].get("answers", "iterate")
        self.iterate = self.answers == "iterate"

    def _on_ready(self, role, m) -> None:
        if role != pi.ROLE:
            return super()._on_ready(role, m)
        try:  # a node of another maker: no run token, and its message is checked here
            doc = json.loads(m.data)
            error = pi.ready_error(doc, self.n) if isinstance(doc, dict) else "not an object"
        except ValueError as e:
            doc, error = None, f"not JSON ({e})"
        if error is not None:
            self.refused = f"the pantograph node's ready message was refused: {error}"
        else:
            self.ready[role] = doc

    def _kind_name(self, role: str, kind: int) -> str:
        if role == pi.ROLE:  # the interface's own names (docs/pantograph-interface.md)
            return pi.KIND_NAMES.get(kind, str(kind))
        return super()._kind_name(role, kind)

    def _checked(self, payload, step: int, kind: int):
        """A reply's payload with the interface's number of values, finite, or PartnerLost."""
        want = pi.reply_size(kind, self.n)
        if payload.size != want or not np.all(np.isfinite(payload)):
            raise PartnerLost(
                f"the pantograph node's reply to {pi.KIND_NAMES[kind]} of step {step} has "
                f"{payload.size} values{'' if payload.size != want else ', not all finite'}; "
                f"{pi.INTERFACE} wants {want} finite values (docs/pantograph-interface.md)")
        return payload

    def start(self):
        states = [r.state() for r in self.roofs]
        return self._initial(self.ready[pi.ROLE], None if states[0] is None else states)

    def _roof_motion(self, t_next) -> list[float]:
        z, v = zip(*(r.motion(t_next) for r in self.roofs))
        return [*z, *v]

    def head_response(self, t_next):
        n, k = self.n, self._step(t_next)
        if self._next_head is not None and self._next_head[0] == t_next:
            z0, c = self._next_head[1:]
        else:
            if self._head_pending != t_next:  # step 1 (or after anything unusual): ask
                self._send(pi.ROLE, k, HEAD, (t_next, *self.x[k], *self._roof_motion(t_next)))
            out = self._checked(self._receive((pi.ROLE,), k, HEAD)[pi.ROLE], k, HEAD)
            z0, c = out[:n].copy(), out[n:2 * n].copy()
        self._next_head = self._head_pending = None
        self._predicted = (z0, c)
        return self.head_offsets + z0, c

    def catenary_trial_impedance(self, t_next, x_contact, z_head0, c_head, stiffness):
        z_wire, C, fc = super().catenary_trial_impedance(t_next, x_contact, z_head0, c_head,
                                                         stiffness)
        self._z_wire = z_wire
        return z_wire, C, fc

    def catenary_trial(self, t_next, contact_force, x_contact):
        z_wire, C = super().catenary_trial(t_next, contact_force, x_contact)
        self._z_wire = z_wire
        return z_wire, C

    def commit(self, t_next: float, contact_force: np.ndarray, geometry: bool):
        k = self._step(t_next)
        self.commits += 1
        n = self.n
        t_after = (k + 1) * self.dt  # exactly as the loop computes the next step's time
        more = k + 1 < self.x.shape[0]
        self._send("catenary", k, COMMIT, (1.0 if geometry else 0.0,))
        fc = [float(f) for f in contact_force]
        states = [r.commit() for r in self.roofs]
        # one exchange when the roof's next motion is known before the commit's answer: a
        # fixed roof, or a node that answers once (which then lets the vehicle lag a step more)
        ahead = more and (self.fixed_roof or not self.iterate)
        if ahead:
            self._send(pi.ROLE, k, COMMIT_NEXT, (t_next, *fc, *self._z_wire, t_after,
                                                 *self.x[k + 1], *self._roof_motion(t_after)))
            pan = self._checked(self._receive((pi.ROLE,), k, COMMIT_NEXT, count=False)[pi.ROLE],
                                k, COMMIT_NEXT)
        else:
            self._send(pi.ROLE, k, COMMIT, (t_next, *fc, *self._z_wire))
            pan = self._checked(self._receive((pi.ROLE,), k, COMMIT, count=False)[pi.ROLE],
                                k, COMMIT)
        z_head, forces = pan[:n], pan[n:2 * n]
        z0, c = self._predicted
        miss = float(np.max(np.abs(z_head - (z0 + c * contact_force))))
        self.head_mismatch_max = max(self.head_mismatch_max, miss)
        self.head_mismatch_sum += miss
        self.head_mismatch_n += 1
        for r, f in zip(self.roofs, forces):
            r.force = float(f)
        if ahead:
            self._next_head = (t_after, pan[2 * n:3 * n].copy(), pan[3 * n:4 * n].copy())
        elif more:  # the next head response, under the force just committed, in flight
            self._send(pi.ROLE, k + 1, HEAD, (t_after, *self.x[k + 1],
                                              *self._roof_motion(t_after)))
            self._head_pending = t_after
        cat = self._receive(("catenary",), k, COMMIT)["catenary"]
        m = self.n_supports
        uplift = cat[:m].copy()
        self._newton = (int(cat[m]), int(cat[m + 1]), int(cat[m + 2]))
        nodes = cat[m + 3:].reshape(-1, 3).copy() if geometry else None
        if self.clock.get_subscription_count():
            self.clock.publish(_clock(t_next))
        return uplift, None if states[0] is None else states, nodes

    def interface_report(self) -> dict:
        """What the run accepted from the pantograph node (graph.json, stats.json)."""
        p = self.ready[pi.ROLE] or {}
        return dict(interface=pi.INTERFACE, name=p.get("name", ""), answers=self.answers,
                    head_mismatch_max_m=self.head_mismatch_max,
                    head_mismatch_mean_m=self.head_mismatch_sum / max(self.head_mismatch_n, 1))


class _Goodbye:
    """Observer, first of the run's: stops the partners as soon as the loop has ended, before
    the outputs are written (a partner hears nothing meanwhile, and writing the outputs of a
    run interrupted early took longer than a short --partner-timeout on loaded cores: the
    partners took the coupler for gone and left without a goodbye)."""

    def __init__(self, link: RosTransport):
        self.link = link

    def wants_geometry(self, k: int) -> bool:
        return False

    def begin(self, scenario, line) -> None:
        pass

    def step(self, sample, nodes) -> None:
        pass

    def end(self, result) -> None:
        self.link.stop()


def _banner(link) -> str:
    if isinstance(link, ExternalTransport):
        name = link.ready[pi.ROLE].get("name") or "an external node"
        return (f"  graph            catenary and coupler nodes, the pantograph {name} "
                f"({pi.INTERFACE}, answers {link.answers})")
    return "  graph            catenary, vehicle_track and coupler nodes over ROS 2 topics"


def _clock(t: float) -> Clock:
    m = Clock()
    ns = int(round(t * 1e9))
    m.clock.sec, m.clock.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return m


def main(argv: list[str] | None = None) -> int:
    nc.init(argv)
    node = executor = link = None
    try:
        node = nc.Node("coupler")
        p = nc.declare_run_parameters(node)
        node.declare_parameter("out", "")
        node.declare_parameter("quiet", False)
        node.declare_parameter("run_args", nc.Parameter.Type.STRING_ARRAY)
        node.declare_parameter("pantograph", "built-in")
        try:
            run_args = list(node.get_parameter("run_args").value)
        except nc.rclpy.exceptions.ParameterUninitializedException:
            run_args = []
        executor = nc.executor_for(node)
        try:
            s = nc.load(p)
            out_param = node.get_parameter("out").value
            out = Path(out_param) if out_param else Path("recordings") / s.name
            out.mkdir(parents=True, exist_ok=True)
            observers = _observers(node, run_args, out, s, p["overrides"])
        except (ScenarioError, UsageError) as e:
            nc.error("coupler", str(e))
            return nc.EXIT_USAGE
        except OSError as e:
            nc.error("coupler", f"cannot create the output directory: {e}")
            return nc.EXIT_USAGE
        external = node.get_parameter("pantograph").value == "external"
        if external and not node.get_parameter("quiet").value:
            print(f"railcat: waiting up to {p['startup_timeout_s']:g} s for a pantograph node "
                  f"on {topic(pi.ROLE, 'ready')} (interface {pi.INTERFACE}, ROS_DOMAIN_ID "
                  f"{os.environ.get('ROS_DOMAIN_ID', '0')})", file=sys.stderr, flush=True)
        try:
            link = (ExternalTransport if external else RosTransport)(
                node, executor, s, p["timeout_s"], p["startup_timeout_s"], p["run_token"])
        except PartnerLost as e:
            nc.error("coupler", str(e))
            return nc.EXIT_FAILED
        try:
            status = run_and_report(s, out, p["overrides"],
                                    quiet=node.get_parameter("quiet").value, link=link,
                                    observers=[_Goodbye(link), *observers],
                                    banner=_banner(link))
        except (ScenarioError, UsageError) as e:  # e.g. a recording that cannot be opened
            link.stop()
            nc.error("coupler", str(e))
            return nc.EXIT_USAGE
        saw = link.stop()
        _write_graph_info(out, link, saw)
        lost = [r for r in link.roles if saw[r] is not None and saw[r] != link.seq[r]]
        if lost:
            nc.error("coupler", "; ".join(
                f"the {r} node saw {saw[r]} requests, {link.seq[r]} were sent"
                for r in lost))
            return nc.EXIT_FAILED
        return status
    except (KeyboardInterrupt, Exception) as e:  # before or after the run: the run itself
        if not interrupts.from_signal(e):  # reports its own
            raise
        return nc.EXIT_INTERRUPTED
    finally:
        nc.shutdown(node, executor)


def _observers(node, run_args: list[str], out: Path, s, overrides: list[str]) -> list:
    """The recording and viewer observers from ``railcat run`` options, if any, and the live
    line topics (at the options' geometry rate)."""
    parser = argparse.ArgumentParser(prog="coupler run_args", add_help=False)
    live.add_run_arguments(parser)
    try:
        args = parser.parse_args(run_args)
    except SystemExit:
        raise UsageError(f"parameter 'run_args': {run_args!r}: not valid railcat run "
                         "recording/viewer options") from None
    return [*live.observers_from_args(args, out, s, scenario_record(s, out, overrides)),
            LineTopics(node, s.simulation.time_step, args.geometry_hz)]


def _write_graph_info(out: Path, link: RosTransport, saw: dict) -> None:
    """graph.json beside stats.json: the exchanges, their cost and the partners' counts."""
    doc = dict(steps=link.commits, exchanges=link.exchanges,
               catenary_trials_ahead=link.trials_ahead,
               exchanges_per_step=link.exchanges / max(link.commits, 1),
               exchange_wall_s=link.exchange_s,
               ms_per_exchange=1e3 * link.exchange_s / max(link.exchanges, 1),
               coupler_publish_s=link.publish_s,
               # wall time each partner spent answering (its subsystem's calls; of it, waiting
               # for a peer's reply) and publishing
               partner_times=link.partner_times,
               requests_sent={r: link.seq[r] for r in link.roles},
               requests_seen_by_partner=saw)
    if isinstance(link, ExternalTransport):
        doc["pantograph_interface"] = link.interface_report()
    (out / "graph.json").write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    sys.exit(main())
