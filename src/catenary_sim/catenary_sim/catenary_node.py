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
from contact_coupler.graph.protocol import (COMMIT, COMMIT_NEXT, IMPEDANCE, NO_TRIAL,  # noqa: E402
                                            TRIAL, TRIAL_FAILED, TRIAL_MADE, AnswerWithError,
                                            head_response_of, layout_to_json,
                                            next_trial_size)


class CatenaryHandler:
    def __init__(self, s):
        # after node_common set the BLAS threads
        from contact_coupler.ends import CatenaryEnd, compile_kernels
        compile_kernels(s, vehicle=False)  # before ready: the first trial keeps to the timeout
        self.end = CatenaryEnd(s)
        self.n = n = len(s.train)  # pantographs: each request's blocks are n long
        # the trial fields of a COMMIT_NEXT reply without a trial (NaN: never mistaken for
        # a result)
        self._no_trial = [math.nan] * (next_trial_size(n) - 1)

    def ready(self) -> dict:
        cat = self.end.catenary
        return dict(n_dof=cat.ndof, n_unknowns=int(cat.free.size), z_wire0=self.end.z_wire0s,
                    layout=layout_to_json(self.end.layout()))

    def answer(self, kind, p, peers):
        # a trial's reply carries the Newton counts with it, so that the coupler's counts
        # are always those of the in-process run so far (a run may stop before a commit)
        n = self.n
        if kind == IMPEDANCE:
            t, Ks, x, z0, c = float(p[0]), float(p[1]), p[2:2 + n], p[2 + n:2 + 2 * n], \
                p[2 + 2 * n:2 + 3 * n]
            z, C, fc = self.end.trial_impedance(t, x, z0, c, Ks)
            return [*z, *C.ravel(), *fc, *self.end.counts()]
        if kind == TRIAL:
            t, fc, x = float(p[0]), p[1:1 + n], p[1 + n:1 + 2 * n]
            z, C = self.end.trial(t, fc, x)
            return [*z, *C.ravel(), *self.end.counts()]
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
        n = self.n
        geometry, t, Ks, vehicle_seq = (float(v) for v in p[:4])
        offset, x = p[4:4 + n], p[4 + n:4 + 2 * n]
        uplift, nodes = self.end.commit(bool(geometry))
        veh = peers.reply_of("vehicle_track", int(vehicle_seq), COMMIT)
        if veh is None:
            return self._commit_reply(uplift, nodes, [NO_TRIAL, *self._no_trial])
        z0, c = head_response_of(veh, n)
        z_head0 = offset + z0  # as the coupler's head_response computes it
        echo = [t, Ks, *x, *z_head0, *c]
        try:
            z, C, fc = self.end.trial_impedance(t, x, z_head0, c, Ks)
        except Exception as e:  # raised by the coupler where the in-process run raises it
            raise AnswerWithError(self._commit_reply(uplift, nodes,
                                                     [TRIAL_FAILED, *self._no_trial]),
                                  f"{type(e).__name__}: {e}") from None
        return self._commit_reply(uplift, nodes, [TRIAL_MADE, *echo, *z, *C.ravel(), *fc])


def main(argv: list[str] | None = None) -> int:
    return partner.serve("catenary", CatenaryHandler, argv)


if __name__ == "__main__":
    sys.exit(main())
