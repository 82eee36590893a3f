"""ROS 2 node ``vehicle_track``: the pantograph on the vehicle on the track, one end of the
coupling.

    ros2 run vehicle_track_sim vehicle_track_node --ros-args -p scenario:=seed-300

Answers the coupler's requests (``contact_coupler.graph.protocol``) with calls of
``contact_coupler.ends.VehicleEnd``: the head response of a step, and the commit under the
converged contact force, whose reply carries the head response of the next step (one exchange
per step) and the vehicle's state; with several pantographs, of each (one car each). The catenary node listens to these replies too: it takes the
head response from there for its impedance trial of the next step.
"""

from __future__ import annotations

import sys

from contact_coupler.graph import partner
from contact_coupler.graph.protocol import COMMIT, HEAD


class VehicleHandler:
    """Every pantograph of the scenario's train, each on its own car (``ends.VehicleEnd``)."""

    def __init__(self, s):
        # after node_common set the BLAS threads
        from contact_coupler.ends import VehicleEnd, compile_kernels
        compile_kernels(s, catenary=False)  # before ready: the first step keeps to the timeout
        self.ends = [VehicleEnd(s, i) for i in range(len(s.train))]

    def ready(self) -> dict:
        states = [e.vehicle_state() for e in self.ends]
        return dict(static_force=[e.static_force for e in self.ends],
                    head_z0=[e.head_z0 for e in self.ends],
                    vehicle=None if states[0] is None else [flatten(x) for x in states])

    def _heads(self, t: float) -> list[float]:
        z0, c = zip(*(e.head_response(t) for e in self.ends))
        return [*z0, *c]

    def answer(self, kind, p, peers):
        if kind == HEAD:
            return self._heads(float(p[0]))
        if kind == COMMIT:
            t, t_next, fc = float(p[0]), float(p[1]), p[2:]
            states = [e.commit(t, float(f)) for e, f in zip(self.ends, fc)]
            heads = self._heads(t_next)
            return heads + ([] if states[0] is None else
                            [v for state in states for v in flatten(state)])
        raise KeyError(kind)


def flatten(state: dict) -> list[float]:
    return [state["car_body_z"], state["car_body_pitch"], state["roof_z"],
            *(float(f) for f in state["wheel_rail_forces"])]


STATE_SIZE = 7  # values of one car's flattened state


def unflatten(values) -> dict:
    import numpy as np
    return dict(car_body_z=float(values[0]), car_body_pitch=float(values[1]),
                roof_z=float(values[2]), wheel_rail_forces=np.asarray(values[3:7], float))


def unflatten_cars(values) -> list[dict]:
    """Each car's state from the concatenated flat states."""
    return [unflatten(values[i:i + STATE_SIZE]) for i in range(0, len(values), STATE_SIZE)]


def main(argv: list[str] | None = None) -> int:
    return partner.serve("vehicle_track", VehicleHandler, argv)


if __name__ == "__main__":
    sys.exit(main())
