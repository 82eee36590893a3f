"""ROS 2 node ``catenary``: the overhead line as one end of the coupling.

    ros2 run catenary_sim catenary_node --ros-args -p scenario:=seed-300

Answers the coupler's requests (``contact_coupler.graph.protocol``) with calls of
``contact_coupler.ends.CatenaryEnd``: the impedance trial, a trial under a given force, and the
commit, whose reply carries the support uplift, the trials and Newton iterations (all, and on
the window) so far and, when asked, the deformed node table.
"""

from __future__ import annotations

import sys

from contact_coupler.graph import partner
from contact_coupler.graph.protocol import COMMIT, IMPEDANCE, TRIAL, layout_to_json


class CatenaryHandler:
    def __init__(self, s):
        from contact_coupler.ends import CatenaryEnd  # after node_common set the BLAS threads
        self.end = CatenaryEnd(s)

    def ready(self) -> dict:
        cat = self.end.catenary
        return dict(n_dof=cat.ndof, n_unknowns=int(cat.free.size), z_wire0=self.end.z_wire0,
                    layout=layout_to_json(self.end.layout()))

    def answer(self, kind, p):
        if kind == IMPEDANCE:
            t, x, z0, c, Ks = (float(v) for v in p)
            return self.end.trial_impedance(t, x, z0, c, Ks)
        if kind == TRIAL:
            t, fc, x = (float(v) for v in p)
            return self.end.trial(t, fc, x)
        if kind == COMMIT:
            uplift, nodes = self.end.commit(bool(p[0]))
            counts = self.end.counts()
            return [*uplift, *counts] if nodes is None else [*uplift, *counts, *nodes.ravel()]
        raise KeyError(kind)


def main(argv: list[str] | None = None) -> int:
    return partner.serve("catenary", CatenaryHandler, argv)


if __name__ == "__main__":
    sys.exit(main())
