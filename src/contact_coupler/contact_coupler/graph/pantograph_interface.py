"""The open pantograph interface: how a node outside railcat takes the pantograph's place.

``railcat run SCENARIO --graph --pantograph external`` starts the catenary and the coupler but
no pantograph; the coupler waits for a node that speaks this interface (``docs/
pantograph-interface.md`` is the user's page; this module is the one place of its constants).
railcat keeps running the vehicle and track when the scenario has them (in the coupler's
process, one car per pantograph) and passes each pantograph the motion of its roof.

Topics, framing and QoS are the graph's (``protocol``): ``/railcat/pantograph/ready`` (latched
JSON), ``/railcat/pantograph/request`` and ``/railcat/pantograph/reply``
(``std_msgs/Float64MultiArray``, ``[seq, step, kind, *payload]``, replies with the request's
seq, step and kind; an error reply has kind ``ERROR`` and its text in ``layout.dim[0].label``).
Every per-pantograph quantity comes as a block of n values (n pantographs, the leading one
first). Units SI; z up; every height and the roof's motion from the node's own datum / the
roof's position at t = 0 (the coupler finds the datum's height from ``static_force`` and
``head_z0``: at t = 0 the static force presses the head onto the static wire).

Requests (``step`` k is the step to t_k = k dt; step 0 is the static state):

=============  ===============================================  ===============================
kind           payload                                          reply payload
=============  ===============================================  ===============================
HEAD (5)       t_k, x[n], roof_z[n], roof_v[n]                  z0[n], c[n]
COMMIT (3)     t_k, fc[n], z_wire[n]                            z_head[n], roof_force[n]
COMMIT_NEXT    t_k, fc[n], z_wire[n], t_k+1, x[n], roof_z[n],   z_head[n], roof_force[n],
(6)            roof_v[n]                                        z0[n], c[n] (of step k + 1)
STOP (4)       (none)                                           requests seen, then anything
=============  ===============================================  ===============================

- HEAD: the head's displacement z0 [m] at zero contact force and its compliance c = dz/dfc
  [m/N] (<= 0: the force pushes the head down) for the step to t_k, the contact points at x [m]
  and the roof at (roof_z [m], roof_v [m/s]) at t_k. The node commits nothing: within one step
  its head must stand at z0 + c fc under any contact force fc (true of every linear lumped
  pantograph, and of a controller that acts on what it measured up to the step before).
- COMMIT: the step's converged contact force fc [N, >= 0, pushing the head down] and the
  wire's height at the contact point z_wire [m, the line's frame]; the node commits the step
  and answers the head displacement it reached and the dynamic force its base puts on the roof
  [N, up +, its deviation from the static value], which the vehicle feels in the next step.
- COMMIT_NEXT: COMMIT then HEAD of the next step in one exchange.
- STOP: the run is over; the first value of the reply is the number of requests the node saw
  (the coupler checks it against what it sent).

The ready message: ``{"interface": INTERFACE, "pantographs": n, "static_force": [N...],
"head_z0": [m...], "answers": "iterate" | "once", "name": "..."}``. The coupler refuses a
node whose interface or count differs, naming both.

``answers``:
- ``iterate``: the coupler converges each step (seed Section 3; the catenary's Newton fallback
  when the impedance trial does not close it) and uses COMMIT then HEAD, so that with a vehicle
  the roof moves under the force of the step just committed, exactly as the built-in pantograph.
  Without a vehicle the roof is fixed and COMMIT_NEXT makes it one exchange per step.
- ``once`` (a rig, a hard-real-time controller): one request per step (COMMIT_NEXT), and the
  coupler closes each step with the catenary's impedance trial alone, accepting its mismatch
  (reported, largest and mean); with a vehicle the roof moves under the force of the step
  before the last (a lag of two steps instead of one).
"""

from __future__ import annotations

from .protocol import COMMIT, COMMIT_NEXT, HEAD, STOP

INTERFACE = "railcat-pantograph/1"
ROLE = "pantograph"
ANSWERS = ("iterate", "once")
KIND_NAMES = {HEAD: "HEAD", COMMIT: "COMMIT", COMMIT_NEXT: "COMMIT_NEXT", STOP: "STOP"}


def reply_size(kind: int, n: int) -> int:
    """Values in the payload of a reply to ``kind`` for n pantographs (the table above)."""
    return {HEAD: 2 * n, COMMIT: 2 * n, COMMIT_NEXT: 4 * n}[kind]


def ready_error(doc: dict, n: int) -> str | None:
    """Why a ready message ``doc`` cannot serve a train of n pantographs, or None."""
    name = doc.get("name") or "the pantograph node"
    got = doc.get("interface")
    if got != INTERFACE:
        return (f"{name} speaks interface {got!r}; this railcat speaks {INTERFACE!r} "
                "(docs/pantograph-interface.md)")
    if doc.get("answers", "iterate") not in ANSWERS:
        return (f"{name}: ready 'answers' is {doc.get('answers')!r}; valid: "
                + ", ".join(ANSWERS))
    if doc.get("pantographs") != n:
        return (f"{name} serves {doc.get('pantographs')!r} pantograph(s); the scenario's train "
                f"has {n}")
    for key in ("static_force", "head_z0"):
        v = doc.get(key)
        if not (isinstance(v, list) and len(v) == n
                and all(isinstance(a, (int, float)) for a in v)):
            return f"{name}: ready {key!r} must be a list of {n} numbers, got {v!r}"
    return None
