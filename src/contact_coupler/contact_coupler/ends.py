"""The two ends of the coupling, each around its cores, as the coupler sees them.

``CatenaryEnd`` (the line) and ``VehicleEnd`` (pantograph on the vehicle on the track) hold
every piece of state of their subsystem and answer the few questions of the coupling step
(``core.coupling``). The in-process run calls them directly (``InProcessTransport``); in the
ROS 2 graph each lives in its own node, which turns a request message into one of these calls
and the answer into a reply. Both paths therefore do the same arithmetic in the same order and
give the same numbers.

The pantograph is linear (three masses on linear springs and dampers; the aerodynamic force
depends on speed only): under a contact force fc its head stands at z0 + c fc, with z0 and c
from one trial at zero force. ``VehicleEnd.head_response`` gives those, and the coupling
iteration needs no further pantograph trial; ``commit(t, fc)`` makes the pantograph's trial
under the converged force and commits it.

The vehicle and track are advanced once per step under the pantograph's force on the roof from
the last committed step: lagged by one step, harmless as the car body is ~3000 times heavier
than the pantograph (seed Section 3). The pantograph feels the roof's motion relative to its
settled position at t = 0.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from catenary_sim.core.model import Catenary
from vehicle_track_sim.core.pantograph import Pantograph
from vehicle_track_sim.core.vehicle_track import VehicleTrack

from .observe import LineLayout, layout_of
from .scenario import Scenario, ScenarioError

VEHICLE_KEYS = ("car_body_z", "car_body_pitch", "roof_z", "wheel_rail_forces")


def static_contact_forces(s: Scenario) -> list[float]:
    """Each pantograph's static contact force at t = 0 [N] (static uplift minus weights, plus
    the aerodynamic force at the scenario's speed)."""
    return [Pantograph(m.params, s.simulation.time_step,
                       s.simulation.speed_kmh).static_contact_force() for m in s.train]


def start_positions(s: Scenario) -> list[float]:
    """Each pantograph's position at t = 0 [m]."""
    return [s.simulation.start_position - m.distance for m in s.train]


def compile_kernels(s: Scenario, catenary: bool = True, vehicle: bool = True) -> None:
    """Compile (or load from numba's cache) the compiled kernels of a step of ``s``, on
    throwaway copies: the catenary's time step on the line cut to at most three spans, a step
    of the first pantograph on its car. A graph node calls this before it says ready, inside
    the start-up timeout: on a fresh clone the first trial of the line compiles for 20 s and
    more, the vehicle's first step for about 4 s, and the first exchange would otherwise
    exceed the partner timeout (5 s) that every later one has. Kernel types depend on the
    arrays' types, not their sizes, so the short line compiles what the whole one runs. Nothing
    of the run's own ends is touched."""
    dt = s.simulation.time_step
    if catenary:
        p = s.catenary
        short = Catenary(dataclasses.replace(p, n_spans=min(p.n_spans, 3)), dt)
        x = 0.5 * short.p.line_length
        short.start(100.0, x)
        z = short.contact_wire_z(x)
        short.trial(dt, 100.0, x)  # a trial under a given force, then one with the contact law
        short.trial(dt, 0.0, x, impedance=(z, 1e-4, s.contact.stiffness))
        short.commit()
        short.support_uplift()
    if vehicle:
        end = VehicleEnd(s, 0)
        end.commit(dt, end.static_force)


class CatenaryEnd:
    """The catenary: trials of the step, commit, and what the observers see."""

    def __init__(self, s: Scenario):
        dt, x0 = s.simulation.time_step, start_positions(s)
        self.catenary = cat = Catenary(s.catenary, dt)
        cat.start(static_contact_forces(s), x0)
        self.z_wire0s = [cat.contact_wire_z(x) for x in x0]  # at each pantograph
        self.n_supports = cat.mesh.cw_supports.size
        self.trials = 0  # catenary trials so far, their Newton iterations, the local ones
        self.newton_iterations = 0
        self.local_iterations = 0

    def _count(self) -> None:
        self.trials += 1
        self.newton_iterations += self.catenary.iterations
        self.local_iterations += self.catenary.local_iterations

    def counts(self) -> tuple[int, int, int]:
        return self.trials, self.newton_iterations, self.local_iterations

    def layout(self) -> LineLayout:
        return layout_of(self.catenary)

    def trial_impedance(self, t_next, x_contact, z_head0, c_head, stiffness):
        """The trial with the contact laws in the solve (seed Eq. 18), one pantograph's head
        response (z_head0, c_head) at each of ``x_contact``: (z_wire, compliances d z_wire_i /
        d fc_j (n_c, n_c), fc), per pantograph (``Catenary.trial_contacts``)."""
        cat = self.catenary
        z, C = cat.trial_contacts(t_next, np.zeros(len(x_contact)), x_contact,
                                  impedance=(z_head0, c_head, stiffness))
        self._count()
        return z, C, cat.contact_forces.copy()

    def trial(self, t_next, contact_force, x_contact):
        """The trial under given contact forces, one per pantograph: (z_wire, compliances)."""
        out = self.catenary.trial_contacts(t_next, contact_force, x_contact)
        self._count()
        return out

    def commit(self, geometry: bool):
        """Commit the last trial; (support uplift (supports,) [m], nodes (n, 3) or None)."""
        cat = self.catenary
        cat.commit()
        return cat.support_uplift(), (cat.x.reshape(-1, 3) if geometry else None)


class Roof:
    """The roof under one pantograph: a point of the vehicle on the track, or fixed (no
    vehicle). Its motion for a step is the vehicle's trial under the pantograph's force on the
    roof from the last committed step (the lag of the module docstring); the pantograph feels
    it relative to the roof's settled position at t = 0."""

    def __init__(self, s: Scenario, which: int = 0):
        """Under the pantograph ``which`` of the scenario's train (0: the leading one)."""
        dt, x0 = s.simulation.time_step, start_positions(s)[which]
        self.vehicle_track = vt = None
        if s.vehicle_track is not None:
            v = s.vehicle_track
            try:
                vt = VehicleTrack(v.vehicle, v.track, v.irregularity, s.speed, dt,
                                  x0=x0 - v.pantograph_position,
                                  pantograph_offset=v.pantograph_position, substep=v.substep)
            except ValueError as e:  # only the explicit method's stability limit fails here
                raise ScenarioError(f"{s.source_path}: vehicle_track.{e}") from None
            self.vehicle_track = vt
        self._z0 = 0.0 if vt is None else vt.roof_z
        self._motion = (0.0, 0.0)
        self._t = None
        self.force = 0.0  # the pantograph's dynamic force on the roof [N, up +], last known

    def motion(self, t_next: float) -> tuple[float, float]:
        """(z [m] from the position at t = 0, dz/dt [m/s]) of the roof at ``t_next``."""
        if self.vehicle_track is not None and self._t != t_next:
            z, v = self.vehicle_track.trial(t_next, self.force)
            self._motion, self._t = (z - self._z0, v), t_next
        return self._motion

    def commit(self) -> dict | None:
        """Commit the vehicle's last trial; its state (or None without a vehicle)."""
        if self.vehicle_track is None:
            return None
        self.vehicle_track.commit()
        return self.state()

    def state(self) -> dict | None:
        vt = self.vehicle_track
        if vt is None:
            return None
        return dict(car_body_z=vt.car_body_z, car_body_pitch=vt.car_body_pitch,
                    roof_z=vt.roof_z, wheel_rail_forces=np.array(vt.wheel_rail_forces, float))


def roof_force(pan: Pantograph, roof_motion: tuple[float, float]) -> float:
    """Dynamic force [N, up +] of the lowest pantograph spring and damper on the roof."""
    p = pan.params
    return (p.stiffnesses[-1] * (pan.u[-1] - roof_motion[0])
            + p.dampings[-1] * (pan.v[-1] - roof_motion[1]))


class VehicleEnd:
    """The pantograph on the roof of the vehicle on the track (or on a fixed roof)."""

    def __init__(self, s: Scenario, which: int = 0):
        """The pantograph ``which`` of the scenario's train (0: the leading one) on its car."""
        dt = s.simulation.time_step
        self.pantograph = pan = Pantograph(s.train[which].params, dt, s.simulation.speed_kmh)
        self.static_force = pan.static_contact_force()
        pan.set_static(self.static_force)
        self.head_z0 = pan.head_z  # head displacement from the pantograph's own datum
        self.roof = Roof(s, which)
        self._trial_fc = None  # force of the pantograph's pending trial

    def head_response(self, t_next: float) -> tuple[float, float]:
        """(z0, c): head displacement at zero contact force and d z / d fc for the step."""
        roof = self.roof.motion(t_next)
        self._trial_fc = 0.0
        return self.pantograph.trial(t_next, 0.0, *roof)

    def commit(self, t_next: float, contact_force: float) -> dict | None:
        """Commit the step under the converged force; the vehicle's state (or None)."""
        roof = self.roof.motion(t_next)
        pan = self.pantograph
        if self._trial_fc != contact_force:
            pan.trial(t_next, contact_force, *roof)
        pan.commit()
        self._trial_fc = None
        state = self.roof.commit()
        if state is not None:
            self.roof.force = roof_force(pan, roof)
        return state

    def vehicle_state(self) -> dict | None:
        return self.roof.state()
