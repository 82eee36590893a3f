"""ROS 2 node ``active_pantograph``: an actively controlled pantograph on the open pantograph
interface, the example for controller nodes and test rigs (``docs/pantograph-interface.md``).

    railcat run en50318-2002-300 --graph --pantograph external      # one shell
    ros2 run vehicle_track_sim active_pantograph_node --ros-args \\
        --params-file ros_ws/params/active_pantograph.yaml            # another

It is the scenario's lumped pantograph (``core.pantograph``, each of the train's) plus a bounded
actuator force on one of its masses, commanded by ``core.control.ForceController`` from the
contact force measured in the step before. With ``control`` false it is the built-in pantograph
and gives its numbers. Parameters (besides ``scenario``, ``overrides``, ``timeout_s`` and
``startup_timeout_s`` of every railcat node):

- ``control`` (bool, true): the controller on;
- ``gain`` (float): N of actuator force per N of (reference - filtered contact force);
- ``limit_N`` (float): bound of the actuator force;
- ``filter_hz`` (float): cut-off of the first-order low-pass on the measured force;
- ``reference_N`` (float): the force aimed at; 0 takes each pantograph's static contact force;
- ``actuator_mass`` (int): the mass the actuator pushes (0 the head, the last the frame);
- ``answers`` (string): ``iterate`` or ``once`` (the interface's two ways of answering).
"""

from __future__ import annotations

import sys

from contact_coupler.graph import partner
from contact_coupler.graph import pantograph_interface as pi
from contact_coupler.graph.protocol import COMMIT, COMMIT_NEXT, HEAD

PARAMETERS = dict(control=True, gain=0.5, limit_N=40.0, filter_hz=20.0, reference_N=0.0,
                  actuator_mass=0, answers="iterate")


class ActivePantographs:
    """Every pantograph of the scenario's train, each with its controller."""

    def __init__(self, s, p: dict):
        # after node_common set the BLAS threads
        from contact_coupler.ends import roof_force
        from contact_coupler.errors import UsageError
        from vehicle_track_sim.core.control import ForceController
        from vehicle_track_sim.core.pantograph import Pantograph
        if p["answers"] not in pi.ANSWERS:
            raise UsageError(f"parameter 'answers': {p['answers']!r}; valid: "
                             + ", ".join(pi.ANSWERS))
        dt, self.n = s.simulation.time_step, len(s.train)
        self.answers, self.control, self.mass = p["answers"], p["control"], p["actuator_mass"]
        self.roof_force = roof_force
        self.pans, self.controllers = [], []
        for m in s.train:
            pan = Pantograph(m.params, dt, s.simulation.speed_kmh)
            pan.set_static(pan.static_contact_force())
            if not 0 <= self.mass < pan.n_dof:
                raise UsageError(f"parameter 'actuator_mass': {self.mass}; this pantograph "
                                 f"has masses 0 to {pan.n_dof - 1}")
            ref = p["reference_N"] or pan.static_contact_force()
            try:
                ctl = ForceController(ref, p["gain"], p["limit_N"], p["filter_hz"], dt)
            except ValueError as e:
                raise UsageError(f"parameter {e}") from None
            self.pans.append(pan)
            self.controllers.append(ctl)
        self.roofs = [(0.0, 0.0)] * self.n  # each roof's motion at the step being made
        self.trial_fc = [None] * self.n

    def ready(self) -> dict:
        return dict(interface=pi.INTERFACE, name="active_pantograph", pantographs=self.n,
                    static_force=[p.static_contact_force() for p in self.pans],
                    head_z0=[p.head_z for p in self.pans], answers=self.answers)

    def _head(self, t: float, roof_z, roof_v) -> list[float]:
        out = []
        for i, pan in enumerate(self.pans):
            self.roofs[i] = (float(roof_z[i]), float(roof_v[i]))
            self.trial_fc[i] = 0.0
            out.append(pan.trial(t, 0.0, *self.roofs[i]))
        z0, c = zip(*out)
        return [*z0, *c]

    def _commit(self, t: float, fc) -> list[float]:
        z, forces = [], []
        for i, (pan, ctl) in enumerate(zip(self.pans, self.controllers)):
            if self.trial_fc[i] != fc[i]:
                pan.trial(t, float(fc[i]), *self.roofs[i])
            pan.commit()
            self.trial_fc[i] = None
            z.append(pan.head_z)
            forces.append(self.roof_force(pan, self.roofs[i]))
            if self.control:  # the force measured in this step sets the next one's actuator
                command = ctl.update(float(fc[i]))
                pan.apply_force(command, self.mass)
        return [*z, *forces]

    def answer(self, kind, p, peers):
        n = self.n
        if kind == HEAD:
            return self._head(float(p[0]), p[1 + n:1 + 2 * n], p[1 + 2 * n:1 + 3 * n])
        if kind in (COMMIT, COMMIT_NEXT):
            out = self._commit(float(p[0]), p[1:1 + n])
            if kind == COMMIT_NEXT:
                q = p[1 + 2 * n:]  # t_next, x[n], roof_z[n], roof_v[n]
                out += self._head(float(q[0]), q[1 + n:1 + 2 * n], q[1 + 2 * n:1 + 3 * n])
            return out
        raise KeyError(kind)


def main(argv: list[str] | None = None) -> int:
    return partner.serve(pi.ROLE, ActivePantographs, argv, parameters=PARAMETERS,
                         node_name="active_pantograph")


if __name__ == "__main__":
    sys.exit(main())
