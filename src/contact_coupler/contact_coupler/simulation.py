"""Build the subsystems of a scenario and run the coupled pantograph-catenary simulation.

This is the in-process path: the catenary and pantograph cores are called directly through
``InProcessTransport`` (the ROS 2 graph uses the same coupling with another transport).
The pantograph travels from ``simulation.start_position`` to ``end_position`` at constant
speed; at t = 0 both subsystems are in static equilibrium on their own, the pantograph pressing
with its static force on the unloaded wire. That start-up transient is why a scenario's
evaluation window begins at least one span after the start (``scenario.RUN_IN_SPANS``; the
module docstring of scenario.py has the measurement).
"""

from __future__ import annotations

import resource
import time
from contextlib import nullcontext
from dataclasses import dataclass, field

import numpy as np

from catenary_sim.core.cable import CableConvergenceError
from catenary_sim.core.model import CatenaryDivergence

from .core.coupling import CouplingDivergence, CouplingSettings, couple_step
from . import interrupts
from .core.stats import contact_statistics
from .ends import CatenaryEnd, VehicleEnd
from .observe import LineLayout, PantographSample, Sample
from .scenario import Scenario


class PartnerLost(RuntimeError):
    """A subsystem of the graph stopped answering; the message names it and says when."""

SPEED_RATIO_WARNING = 0.7  # v/c above which the line's dynamic amplification grows sharply
RUNAWAY_FORCE_N = 1.0e4  # a contact force this large means the solution has run away


@dataclass(frozen=True)
class Initial:
    """The subsystems' state at t = 0 as the coupling loop needs it; contact_force, z_head,
    z_wire and vehicle one per pantograph, the leading one first."""

    layout: LineLayout
    n_dof: int
    n_unknowns: int  # the catenary's free DOFs (what its solver solves for)
    contact_force: np.ndarray  # static contact force [N]
    z_head: np.ndarray  # pan-head height [m]
    z_wire: np.ndarray  # contact-wire height at the contact point [m]
    vehicle: list | None  # one dict of ends.VEHICLE_KEYS per car, or None without a vehicle


def head_offset(s: Scenario, z_wire0: float, static_force: float, head_z0: float) -> float:
    """Height of the pantograph's datum: the static force gives the penalty penetration on the
    static wire at t = 0."""
    return z_wire0 + static_force / s.contact.stiffness - head_z0


class InProcessTransport:
    """The coupling's view of the subsystems, by direct calls to their ends (``ends``): the
    catenary and one ``VehicleEnd`` per pantograph (each on its own car)."""

    def __init__(self, s: Scenario):
        self.cat_end = CatenaryEnd(s)
        self.veh_ends = [VehicleEnd(s, i) for i in range(len(s.train))]
        self.head_offsets = np.array([
            head_offset(s, z, v.static_force, v.head_z0)
            for z, v in zip(self.cat_end.z_wire0s, self.veh_ends)])

    def start(self) -> Initial:
        c, vs = self.cat_end, self.veh_ends
        state = [v.vehicle_state() for v in vs]
        return Initial(c.layout(), c.catenary.ndof, c.catenary.free.size,
                       np.array([v.static_force for v in vs]),
                       self.head_offsets + np.array([v.head_z0 for v in vs]),
                       np.array(c.z_wire0s), None if state[0] is None else state)

    def head_response(self, t_next):
        z0, c = np.array([v.head_response(t_next) for v in self.veh_ends]).T
        return self.head_offsets + z0, c

    def catenary_trial(self, t_next, contact_force, x_contact):
        return self.cat_end.trial(t_next, contact_force, x_contact)

    def catenary_trial_impedance(self, t_next, x_contact, z_head0, c_head, stiffness):
        return self.cat_end.trial_impedance(t_next, x_contact, z_head0, c_head, stiffness)

    def commit(self, t_next: float, contact_force: np.ndarray, geometry: bool):
        """Commit all; (support uplift, vehicle states (one per car) or None, nodes or None)."""
        uplift, nodes = self.cat_end.commit(geometry)
        state = [v.commit(t_next, float(f)) for v, f in zip(self.veh_ends, contact_force)]
        return uplift, None if state[0] is None else state, nodes

    def newton_counts(self) -> tuple[int, int, int]:
        """(catenary trials, their Newton iterations, those on the window only) so far."""
        return self.cat_end.counts()


@dataclass
class PantographRun:
    """One pantograph's part of a run (the arrays by step, as ``RunResult``'s)."""

    distance: float  # behind the leading pantograph [m]
    model: str  # ``scenario.MountedPantograph.model``
    x: np.ndarray
    contact_force: np.ndarray
    z_head: np.ndarray
    z_wire: np.ndarray
    vehicle: dict | None  # its car: car_body_z, car_body_pitch, roof_z, wheel_rail_forces
    stats: dict | None  # over its own passage of the evaluation window


@dataclass
class RunResult:
    """A run; ``x`` to ``z_wire``, ``vehicle`` and ``stats`` are the leading pantograph's,
    ``pantographs`` holds every pantograph (the first is the leading one, the same arrays)."""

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
    pantographs: list[PantographRun] = field(default_factory=list)


def speed_ratio(s: Scenario) -> float:
    """v / c with c = sqrt(T/rho) the wave speed of the contact wire."""
    return s.speed / s.catenary.wave_speed


def evaluation_window(s: Scenario) -> tuple[float, float]:
    L = s.catenary.span_length
    return (s.evaluation.first_span - 1) * L, s.evaluation.last_span * L


def step_positions(s: Scenario) -> np.ndarray:
    """The leading pantograph's position [m] at steps 0..n; step k is at t = k dt; the run
    ends when the last pantograph reaches ``end_position``. (The graph's coupler takes the next
    step's position from here to send the catenary its trial ahead.)"""
    sim = s.simulation
    dt = sim.time_step
    end = sim.end_position + s.train_length
    n = int(np.floor((end - sim.start_position) / (s.speed * dt) + 1e-9))
    return sim.start_position + s.speed * dt * np.arange(n + 1)


def pantograph_positions(s: Scenario) -> np.ndarray:
    """Every pantograph's position [m] at steps 0..n: (n + 1, pantographs)."""
    return step_positions(s)[:, None] - np.array([m.distance for m in s.train])[None, :]


def train_statistics(x, fc, support_uplift, support_x, window, fs: float, cutoff_hz: float,
                     finished: bool) -> list[dict | None]:
    """EN 50318 statistics (``core.stats.contact_statistics``) of each pantograph: columns of
    ``x`` and ``fc`` (steps, pantographs), each over its own passage of ``window``, with the
    uplift of the supports inside the window over its steps of ``uplift_steps``. None for a
    pantograph that had not passed the window when an unfinished run stopped."""
    in_win = (support_x >= window[0]) & (support_x <= window[1])
    out = []
    for i, rows in enumerate(uplift_steps(x, window)):
        # contiguous copies: numpy may sum a strided column in another order
        xi, fci = np.ascontiguousarray(x[:, i]), np.ascontiguousarray(fc[:, i])
        if not (finished or xi[-1] >= window[1]):
            out.append(None)
            continue
        out.append(contact_statistics(xi, fci, fs, window, cutoff_hz,
                                      support_uplift[rows][:, in_win] if in_win.any() else None))
    return out


def uplift_steps(x: np.ndarray, window: tuple[float, float]) -> list[slice]:
    """The steps whose support uplift each pantograph's statistics take: from the step in
    which it enters the window (the first pantograph: from the start) to the one in which the
    next enters it (the last: to the end). ``x`` (steps, pantographs)."""
    enter = [int(np.argmax(x[:, i] >= window[0])) if np.any(x[:, i] >= window[0]) else x.shape[0]
             for i in range(x.shape[1])]
    enter[0] = 0
    return [slice(enter[i], enter[i + 1] if i + 1 < len(enter) else x.shape[0])
            for i in range(len(enter))]


def build(s: Scenario) -> InProcessTransport:
    """The subsystems at t = 0 behind their in-process transport."""
    return InProcessTransport(s)


def run(s: Scenario, progress=None, observers=(), link=None) -> RunResult:
    """Run the scenario; ``progress(fraction)`` is called now and then; each of ``observers``
    (see ``observe.Observer``) sees the line, every committed step and the result. ``link``
    reaches the subsystems (default: in-process; the graph's coupler passes its own).

    A divergence, a lost partner, Ctrl-C or SIGTERM (``interrupts``) does not raise: the result
    holds everything computed until then and ``failure`` says when and why the run stopped."""
    with interrupts.stop_on_signals():
        return _run(s, progress, observers, link)


def _run(s: Scenario, progress, observers, link) -> RunResult:
    warnings = []
    ratio = speed_ratio(s)
    if ratio > SPEED_RATIO_WARNING:
        warnings.append(f"speed ratio v/c = {ratio:.3f} exceeds {SPEED_RATIO_WARNING}: the "
                        "contact wire's wave speed is close; expect strong amplification")
    sim = s.simulation
    dt = sim.time_step
    x = pantograph_positions(s)  # (steps, pantographs)
    n, n_pan = x.shape[0] - 1, x.shape[1]
    wall0 = time.perf_counter()
    link = build(s) if link is None else link
    init = link.start()
    # a pantograph node that answers once per step: each step closes with the impedance trial
    settings = CouplingSettings(s.contact.stiffness, sim.coupling_tolerance,
                                sim.coupling_max_iterations, getattr(link, "iterate", True))
    t = np.zeros(n + 1)
    fc = np.zeros((n + 1, n_pan))
    zh = np.zeros((n + 1, n_pan))
    zw = np.zeros((n + 1, n_pan))
    it = np.zeros(n + 1, dtype=int)
    res = np.zeros(n + 1)
    sup = np.zeros((n + 1, init.layout.support_x.size))
    cars = None if init.vehicle is None else [
        dict(car_body_z=np.zeros(n + 1), car_body_pitch=np.zeros(n + 1),
             roof_z=np.zeros(n + 1), wheel_rail_forces=np.zeros((n + 1, 4)))
        for _ in range(n_pan)]
    if cars is not None:
        for car, state in zip(cars, init.vehicle):
            for name, a in car.items():
                a[0] = state[name]
    fc[0], zh[0], zw[0] = init.contact_force, init.z_head, init.z_wire
    failure = unexpected = None
    done = 0
    observers = list(observers)
    with interrupts.held():  # no observer is left with half a message written
        for o in observers:
            o.begin(s, init.layout)
        if observers:
            _notify(observers, 0, t, x, fc, zh, zw, it, sup, cars, init.layout.nodes0)
    step0 = time.perf_counter()
    try:
        for k in range(1, n + 1):
            r = couple_step(link, settings, k * dt, x[k], fc[k - 1])
            geometry = any(o.wants_geometry(k) for o in observers)
            sup[k], vehicle, nodes = link.commit(r.t, r.contact_force, geometry)
            t[k], fc[k], zh[k], zw[k], it[k], res[k] = (r.t, r.contact_force, r.z_head,
                                                         r.z_wire, r.iterations, r.residual_m)
            if cars is not None:
                for car, state in zip(cars, vehicle):
                    for name, a in car.items():
                        a[k] = state[name]
                    if not np.all(np.isfinite(car["wheel_rail_forces"][k])):
                        raise CouplingDivergence(
                            f"t = {r.t:.4f} s, x = {r.x[0]:.2f} m: the vehicle-track solution "
                            "is no longer finite (wheel-rail forces)")
            runaway = ~(r.contact_force <= RUNAWAY_FORCE_N)  # NaN compares false: runaway too
            if runaway.any():
                worst = int(np.argmax(runaway))
                which = f" (pantograph {worst + 1})" if n_pan > 1 else ""
                raise CouplingDivergence(
                    f"t = {r.t:.4f} s, x = {r.x[worst]:.2f} m: contact force "
                    f"{r.contact_force[worst]:.3g} N{which} exceeds {RUNAWAY_FORCE_N:g} N; the "
                    "solution has run away")
            # a step counts as done once every observer has it: an interrupt is held back
            # meanwhile, so that no observer misses a step that the outputs contain
            with interrupts.held() if observers else nullcontext():
                done = k
                if observers:
                    _notify(observers, k, t, x, fc, zh, zw, it, sup, cars, nodes)
            if progress is not None and k % 200 == 0:
                progress(k / n)
    except (CatenaryDivergence, CouplingDivergence, CableConvergenceError) as e:
        failure = f"diverged: {e}"
    except PartnerLost as e:
        failure = f"partner lost: {e}"
    except (KeyboardInterrupt, Exception) as e:
        if interrupts.from_signal(e):  # also a signal inside a compiled call's callback
            failure = f"interrupted by the user at t = {done * dt:.4f} s"
        else:  # a bug: still close the observers' files, then let it surface
            failure, unexpected = f"internal error: {type(e).__name__}: {e}", e
    wall = time.perf_counter() - wall0
    step_wall = time.perf_counter() - step0
    if progress is not None and failure is None:
        progress(1.0)
    m = done + 1
    window = evaluation_window(s)
    support_x = init.layout.support_x
    stats = train_statistics(x[:m], fc[:m], sup[:m], support_x, window, 1.0 / dt,
                             s.evaluation.cutoff_hz, failure is None)
    pans = []
    for i, mounted in enumerate(s.train):
        xi = x[:m, i]
        if stats[i] is None and ((xi >= window[0]) & (xi <= window[1])).any():
            warnings.append("the run stopped inside the evaluation window: no statistics"
                            if n_pan == 1 else f"the run stopped while pantograph {i + 1} was "
                            "inside the evaluation window: no statistics for it")
        pans.append(PantographRun(mounted.distance, mounted.model, np.ascontiguousarray(xi),
                                  np.ascontiguousarray(fc[:m, i]),
                                  np.ascontiguousarray(zh[:m, i]),
                                  np.ascontiguousarray(zw[:m, i]),
                                  None if cars is None else {k: a[:m] for k, a in cars[i].items()},
                                  stats[i]))
    sim_s = done * dt
    trials, newton_its, local_its = link.newton_counts()
    run_info = dict(sim_s=sim_s, wall_s=wall, rtf=sim_s / wall if wall > 0 else 0.0,
                    steps=done, iterations_mean=float(it[1:m].mean()) if done else 0.0,
                    newton_iterations_mean=newton_its / trials if trials else 0.0,
                    newton_local_mean=local_its / trials if trials else 0.0,
                    ms_per_step=1e3 * step_wall / done if done else 0.0,
                    peak_memory_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                    # the penetration mismatch the coupling accepted, [m]
                    coupling_residual_max_m=float(res[1:m].max()) if done else 0.0,
                    coupling_residual_mean_m=float(res[1:m].mean()) if done else 0.0,
                    speed_ratio=ratio,
                    n_dof=init.n_dof, n_unknowns=init.n_unknowns)
    if hasattr(link, "interface_report"):  # an external pantograph node (graph.coupler)
        run_info.update(("pantograph_" + k, v) for k, v in link.interface_report().items())
    lead = pans[0]
    result = RunResult(s, t[:m], lead.x, lead.contact_force, lead.z_head, lead.z_wire, it[:m],
                       res[:m], sup[:m], support_x, lead.vehicle, lead.stats, run_info,
                       warnings, failure, pans)
    # the observers close their files whole; an interrupt meanwhile is raised once they have
    with interrupts.held():
        for o in observers:
            o.end(result)
    if unexpected is not None:
        raise unexpected
    return result


def _notify(observers, k, t, x, fc, zh, zw, it, sup, cars, nodes) -> None:
    sample = Sample(k, float(t[k]), float(x[k, 0]), float(fc[k, 0]), float(zh[k, 0]),
                    float(zw[k, 0]), int(it[k]), sup[k],
                    None if cars is None else {name: a[k] for name, a in cars[0].items()},
                    tuple(PantographSample(float(x[k, i]), float(fc[k, i]), float(zh[k, i]),
                                           float(zw[k, i]),
                                           None if cars is None else
                                           {name: a[k] for name, a in cars[i].items()})
                          for i in range(1, x.shape[1])))
    for o in observers:
        o.step(sample, nodes)
