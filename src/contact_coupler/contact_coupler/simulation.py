"""Build the subsystems of a scenario and run the coupled pantograph-catenary simulation.

This is the in-process path: the catenary and pantograph cores are called directly through
``InProcessTransport`` (the ROS 2 graph uses the same coupling with another transport).
The pantograph travels from ``simulation.start_position`` to ``end_position`` at constant
speed; at t = 0 both subsystems are in static equilibrium on their own, the pantograph pressing
with its static force on the unloaded wire; the start-up transient dies out long before the
evaluation window of central spans.
"""

from __future__ import annotations

import resource
import time
from dataclasses import dataclass, field

import numpy as np

from catenary_sim.core.cable import CableConvergenceError
from catenary_sim.core.model import Catenary, CatenaryDivergence
from vehicle_track_sim.core.pantograph import Pantograph
from vehicle_track_sim.core.vehicle_track import VehicleTrack

from .core.coupling import CouplingDivergence, CouplingSettings, couple_step
from .core.stats import contact_statistics
from .observe import Sample, layout_of
from .scenario import Scenario, ScenarioError

SPEED_RATIO_WARNING = 0.7  # v/c above which the line's dynamic amplification grows sharply
RUNAWAY_FORCE_N = 1.0e4  # a contact force this large means the solution has run away


class InProcessTransport:
    """The coupling's view of the subsystems, by direct calls.

    With a vehicle, the pantograph's roof moves: the vehicle-track subsystem is advanced once
    per coupling step (its trial does not depend on the contact force) under the pantograph's
    force on the roof from the last committed step — lagged by one step, which is harmless as
    the car body is ~3000 times heavier than the pantograph (seed Section 3)."""

    def __init__(self, catenary: Catenary, pantograph: Pantograph, head_offset: float,
                 vehicle_track: VehicleTrack | None = None):
        self.catenary, self.pantograph, self.head_offset = catenary, pantograph, head_offset
        self.vehicle_track = vehicle_track
        # the pantograph is in static equilibrium on the roof as it stands at t = 0 (the car
        # has already settled on the elastic track): it feels the roof's motion from there
        self._roof_z0 = 0.0 if vehicle_track is None else vehicle_track.roof_z
        self._roof = (0.0, 0.0)
        self._roof_t = None
        self._roof_force = 0.0

    def catenary_trial(self, t_next, contact_force, x_contact):
        return self.catenary.trial(t_next, contact_force, x_contact)

    def catenary_trial_impedance(self, t_next, x_contact, z_head0, c_head, stiffness):
        z, c = self.catenary.trial(t_next, 0.0, x_contact,
                                   impedance=(z_head0, c_head, stiffness))
        return z, c, self.catenary.contact_force

    def pantograph_trial(self, t_next, contact_force):
        if self.vehicle_track is not None and self._roof_t != t_next:
            z, v = self.vehicle_track.trial(t_next, self._roof_force)
            self._roof, self._roof_t = (z - self._roof_z0, v), t_next
        u, c = self.pantograph.trial(t_next, contact_force, *self._roof)
        return self.head_offset + u, c

    def commit(self):
        self.catenary.commit()
        self.pantograph.commit()
        if self.vehicle_track is not None:
            self.vehicle_track.commit()
            # dynamic force of the lowest pantograph spring and damper on the roof (up +)
            p, pan = self.pantograph.params, self.pantograph
            self._roof_force = (p.stiffnesses[-1] * (pan.u[-1] - self._roof[0])
                                + p.dampings[-1] * (pan.v[-1] - self._roof[1]))


@dataclass
class RunResult:
    scenario: Scenario
    t: np.ndarray
    x: np.ndarray
    contact_force: np.ndarray
    z_head: np.ndarray
    z_wire: np.ndarray
    iterations: np.ndarray  # coupling iterations of each step
    residual: np.ndarray  # converged penetration mismatch of each step [m]
    support_uplift: np.ndarray  # (steps, supports) [m]
    support_x: np.ndarray
    vehicle: dict | None  # with a vehicle: car_body_z, car_body_pitch, roof_z, wheel_rail_forces
    stats: dict | None
    run: dict
    warnings: list[str] = field(default_factory=list)
    failure: str | None = None  # why the run stopped early, or None


def speed_ratio(s: Scenario) -> float:
    """v / c with c = sqrt(T/rho) the wave speed of the contact wire."""
    return s.speed / s.catenary.wave_speed


def evaluation_window(s: Scenario) -> tuple[float, float]:
    L = s.catenary.span_length
    return (s.evaluation.first_span - 1) * L, s.evaluation.last_span * L


def build(s: Scenario) -> tuple[Catenary, Pantograph, InProcessTransport]:
    """The subsystems at t = 0 and their in-process transport."""
    dt, x0 = s.simulation.time_step, s.simulation.start_position
    cat = Catenary(s.catenary, dt)
    pan = Pantograph(s.pantograph, dt, s.simulation.speed_kmh)
    fc0 = pan.static_contact_force()
    pan.set_static(fc0)
    cat.start(fc0, x0)
    vt = None
    if s.vehicle_track is not None:
        v = s.vehicle_track
        try:
            vt = VehicleTrack(v.vehicle, v.track, v.irregularity, s.speed, dt,
                              x0=x0 - v.pantograph_position,
                              pantograph_offset=v.pantograph_position, substep=v.substep)
        except ValueError as e:  # only the explicit method's stability limit can fail here
            raise ScenarioError(f"{s.source_path}: vehicle_track.{e}") from None
    # head height such that the static force gives the penalty penetration on the static wire
    offset = cat.contact_wire_z(x0) + fc0 / s.contact.stiffness - pan.head_z
    return cat, pan, InProcessTransport(cat, pan, offset, vt)


def run(s: Scenario, progress=None, observers=()) -> RunResult:
    """Run the scenario; ``progress(fraction)`` is called now and then; each of ``observers``
    (see ``observe.Observer``) sees the line, every committed step and the result.

    A divergence or Ctrl-C does not raise: the result holds everything computed until then and
    ``failure`` says when and why the run stopped."""
    warnings = []
    ratio = speed_ratio(s)
    if ratio > SPEED_RATIO_WARNING:
        warnings.append(f"speed ratio v/c = {ratio:.3f} exceeds {SPEED_RATIO_WARNING}: the "
                        "contact wire's wave speed is close; expect strong amplification")
    sim = s.simulation
    dt = sim.time_step
    n = int(np.floor((sim.end_position - sim.start_position) / (s.speed * dt) + 1e-9))
    wall0 = time.perf_counter()
    cat, pan, link = build(s)
    settings = CouplingSettings(s.contact.stiffness, sim.coupling_tolerance,
                                sim.coupling_max_iterations)
    t = np.zeros(n + 1)
    x = sim.start_position + s.speed * dt * np.arange(n + 1)
    fc = np.zeros(n + 1)
    zh = np.zeros(n + 1)
    zw = np.zeros(n + 1)
    it = np.zeros(n + 1, dtype=int)
    res = np.zeros(n + 1)
    sup = np.zeros((n + 1, cat.mesh.cw_supports.size))
    vt = link.vehicle_track
    veh = None if vt is None else dict(car_body_z=np.zeros(n + 1),
                                       car_body_pitch=np.zeros(n + 1),
                                       roof_z=np.zeros(n + 1),
                                       wheel_rail_forces=np.zeros((n + 1, 4)))
    if veh is not None:
        veh["car_body_z"][0], veh["car_body_pitch"][0] = vt.car_body_z, vt.car_body_pitch
        veh["roof_z"][0], veh["wheel_rail_forces"][0] = vt.roof_z, vt.wheel_rail_forces
    fc[0] = pan.static_contact_force()
    zh[0], zw[0] = link.head_offset + pan.head_z, cat.contact_wire_z(x[0])
    failure = None
    done = 0
    observers = list(observers)
    if observers:
        for o in observers:
            o.begin(s, layout_of(cat))
        _notify(observers, cat, 0, t, x, fc, zh, zw, it, sup, veh)
    step0 = time.perf_counter()
    try:
        for k in range(1, n + 1):
            r = couple_step(link, settings, k * dt, x[k], fc[k - 1])
            t[k], fc[k], zh[k], zw[k], it[k], res[k] = (r.t, r.contact_force, r.z_head,
                                                         r.z_wire, r.iterations, r.residual_m)
            sup[k] = cat.support_uplift()
            if veh is not None:
                veh["car_body_z"][k], veh["car_body_pitch"][k] = vt.car_body_z, vt.car_body_pitch
                veh["roof_z"][k], veh["wheel_rail_forces"][k] = vt.roof_z, vt.wheel_rail_forces
                if not np.all(np.isfinite(veh["wheel_rail_forces"][k])):
                    raise CouplingDivergence(
                        f"t = {r.t:.4f} s, x = {r.x:.2f} m: the vehicle-track solution is no "
                        "longer finite (wheel-rail forces)")
            if not np.isfinite(r.contact_force) or r.contact_force > RUNAWAY_FORCE_N:
                raise CouplingDivergence(
                    f"t = {r.t:.4f} s, x = {r.x:.2f} m: contact force {r.contact_force:.3g} N "
                    f"exceeds {RUNAWAY_FORCE_N:g} N; the solution has run away")
            done = k
            if observers:
                _notify(observers, cat, k, t, x, fc, zh, zw, it, sup, veh)
            if progress is not None and k % 200 == 0:
                progress(k / n)
    except (CatenaryDivergence, CouplingDivergence, CableConvergenceError) as e:
        failure = f"diverged: {e}"
    except KeyboardInterrupt:
        failure = f"interrupted by the user at t = {done * dt:.4f} s"
    wall = time.perf_counter() - wall0
    step_wall = time.perf_counter() - step0
    if progress is not None and failure is None:
        progress(1.0)
    m = done + 1
    window = evaluation_window(s)
    stats = None
    inside = (x[:m] >= window[0]) & (x[:m] <= window[1])
    if failure is None or x[done] >= window[1]:
        sx = cat.X_static[cat.mesh.cw_supports, 0]
        in_win = (sx >= window[0]) & (sx <= window[1])
        stats = contact_statistics(x[:m], fc[:m], 1.0 / dt, window, s.evaluation.cutoff_hz,
                                   sup[:m][:, in_win] if in_win.any() else None)
    elif inside.any():
        warnings.append("the run stopped inside the evaluation window: no statistics")
    sim_s = done * dt
    run_info = dict(sim_s=sim_s, wall_s=wall, rtf=sim_s / wall if wall > 0 else 0.0,
                    steps=done, iterations_mean=float(it[1:m].mean()) if done else 0.0,
                    ms_per_step=1e3 * step_wall / done if done else 0.0,
                    peak_memory_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                    speed_ratio=ratio,
                    n_dof=cat.ndof)
    result = RunResult(s, t[:m], x[:m], fc[:m], zh[:m], zw[:m], it[:m], res[:m], sup[:m],
                       cat.X_static[cat.mesh.cw_supports, 0],
                       None if veh is None else {k: a[:m] for k, a in veh.items()},
                       stats, run_info, warnings, failure)
    for o in observers:
        o.end(result)
    return result


def _notify(observers, cat, k, t, x, fc, zh, zw, it, sup, veh) -> None:
    sample = Sample(k, float(t[k]), float(x[k]), float(fc[k]), float(zh[k]), float(zw[k]),
                    int(it[k]), sup[k],
                    None if veh is None else {name: a[k] for name, a in veh.items()})
    nodes = cat.x.reshape(-1, 3) if any(o.wants_geometry(k) for o in observers) else None
    for o in observers:
        o.step(sample, nodes)
