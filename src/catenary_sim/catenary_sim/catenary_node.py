"""ROS 2 node ``catenary``: the overhead line as one end of the coupling.

    ros2 run catenary_sim catenary_node --ros-args -p scenario:=seed-300

Answers the coupler's requests (``contact_coupler.graph.protocol``) with calls of
``contact_coupler.ends.CatenaryEnd``: the impedance trial, a trial under a given force, and the
commit, whose reply carries the support uplift, the trials and Newton iterations (all, and on
the window) so far and, when asked, the deformed node table; so do the trials' replies. On the converged path the commit
of step n comes as ``COMMIT_NEXT``: commit, then the impedance trial of step n + 1 with the head
response from the vehicle_track node's commit reply, all in one reply (``protocol``).
"""

from __future__ import annotations

import math
import sys

from contact_coupler.graph import partner  # first: it sets the BLAS threads before numpy loads

import numpy as np  # noqa: E402
from contact_coupler.graph.protocol import (COMMIT, COMMIT_NEXT, IMPEDANCE, NEXT_TRIAL_FIELDS,
                                            NO_TRIAL, TRIAL, TRIAL_FAILED, TRIAL_MADE,
                                            AnswerWithError, head_response_of,
                                            layout_to_json)

# the trial fields of a COMMIT_NEXT reply without a trial (NaN: never mistaken for a result)
_NO_TRIAL = [math.nan] * (len(NEXT_TRIAL_FIELDS) - 1)


class CatenaryHandler:
    def __init__(self, s):
        from contact_coupler.ends import CatenaryEnd  # after node_common set the BLAS threads
        self.end = CatenaryEnd(s)

    def ready(self) -> dict:
        cat = self.end.catenary
        return dict(n_dof=cat.ndof, n_unknowns=int(cat.free.size), z_wire0=self.end.z_wire0,
                    layout=layout_to_json(self.end.layout()))

    def answer(self, kind, p, peers):
        # a trial's reply carries the Newton counts with it, so that the coupler's counts
        # are always those of the in-process run so far (a run may stop before a commit)
        if kind == IMPEDANCE:
            t, x, z0, c, Ks = (float(v) for v in p)
            return [*self.end.trial_impedance(t, x, z0, c, Ks), *self.end.counts()]
        if kind == TRIAL:
            t, fc, x = (float(v) for v in p)
            return [*self.end.trial(t, fc, x), *self.end.counts()]
        if kind == COMMIT:
            uplift, nodes = self.end.commit(bool(p[0]))
            return self._commit_reply(uplift, nodes)
        if kind == COMMIT_NEXT:
            return self._commit_next(p, peers)
        raise KeyError(kind)

    def _commit_reply(self, uplift, nodes, trial=()):
        counts = self.end.counts()  # up to this commit: the next step's trial not yet made
        head = np.array([*uplift, *counts, *trial])
        return head if nodes is None else np.concatenate((head, nodes.ravel()))

    def _commit_next(self, p, peers):
        geometry, t, x, offset, Ks, vehicle_seq = (float(v) for v in p)
        uplift, nodes = self.end.commit(bool(geometry))
        veh = peers.reply_of("vehicle_track", int(vehicle_seq), COMMIT)
        if veh is None:
            return self._commit_reply(uplift, nodes, [NO_TRIAL, *_NO_TRIAL])
        z0, c = head_response_of(veh)
        z_head0 = offset + z0  # as the coupler's head_response computes it
        echo = [t, x, z_head0, c, Ks]
        try:
            z, cw, fc = self.end.trial_impedance(t, x, z_head0, c, Ks)
        except Exception as e:  # raised by the coupler where the in-process run raises it
            raise AnswerWithError(self._commit_reply(uplift, nodes,
                                                     [TRIAL_FAILED, *_NO_TRIAL]),
                                  f"{type(e).__name__}: {e}") from None
        return self._commit_reply(uplift, nodes, [TRIAL_MADE, *echo, z, cw, fc])


def main(argv: list[str] | None = None) -> int:
    return partner.serve("catenary", CatenaryHandler, argv)


if __name__ == "__main__":
    sys.exit(main())
