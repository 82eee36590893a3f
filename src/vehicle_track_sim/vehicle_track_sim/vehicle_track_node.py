"""ROS 2 node ``vehicle_track``: the pantograph on the vehicle on the track, one end of the
coupling.

    ros2 run vehicle_track_sim vehicle_track_node --ros-args -p scenario:=seed-300

Answers the coupler's requests (``contact_coupler.graph.protocol``) with calls of
``contact_coupler.ends.VehicleEnd``: the head response of a step, and the commit under the
converged contact force, whose reply carries the head response of the next step (one exchange
per step) and the vehicle's state. The catenary node listens to these replies too: it takes the
head response from there for its impedance trial of the next step.
"""

from __future__ import annotations

import sys

from contact_coupler.graph import partner
from contact_coupler.graph.protocol import COMMIT, HEAD


class VehicleHandler:
    def __init__(self, s):
        from contact_coupler.ends import VehicleEnd  # after node_common set the BLAS threads
        self.end = VehicleEnd(s)

    def ready(self) -> dict:
        state = self.end.vehicle_state()
        return dict(static_force=self.end.static_force, head_z0=self.end.head_z0,
                    vehicle=None if state is None else flatten(state))

    def answer(self, kind, p, peers):
        if kind == HEAD:
            return self.end.head_response(float(p[0]))
        if kind == COMMIT:
            t, fc, t_next = (float(v) for v in p)
            state = self.end.commit(t, fc)
            z0, c = self.end.head_response(t_next)
            return [z0, c] + ([] if state is None else flatten(state))
        raise KeyError(kind)


def flatten(state: dict) -> list[float]:
    return [state["car_body_z"], state["car_body_pitch"], state["roof_z"],
            *(float(f) for f in state["wheel_rail_forces"])]


def unflatten(values) -> dict:
    import numpy as np
    return dict(car_body_z=float(values[0]), car_body_pitch=float(values[1]),
                roof_z=float(values[2]), wheel_rail_forces=np.asarray(values[3:7], float))


def main(argv: list[str] | None = None) -> int:
    return partner.serve("vehicle_track", VehicleHandler, argv)


if __name__ == "__main__":
    sys.exit(main())
