"""The simulation facade: a run that goes wrong stops, says when and why, and keeps its data."""

import numpy as np
import pytest

from contact_coupler.scenario import load_scenario
from contact_coupler.simulation import run
from vehicle_track_sim.core.vehicle_track import VehicleTrack

SHORT = {"catenary.n_spans": 3, "simulation.end_position": 96.0,
         "evaluation.first_span": 2, "evaluation.last_span": 2}


def test_a_non_finite_vehicle_track_state_stops_the_run(monkeypatch):
    real = VehicleTrack.wheel_rail_forces

    def forces(self):
        f = real.fget(self)
        return f * np.nan if self.time > 0.01 else f

    monkeypatch.setattr(VehicleTrack, "wheel_rail_forces", property(forces))
    r = run(load_scenario("seed-300", SHORT))
    assert r.failure is not None and r.failure.startswith("diverged: t = 0.0105 s")
    assert "vehicle-track solution is no longer finite" in r.failure
    assert r.run["steps"] == 20 and r.stats is None  # the 20 good steps are kept
    assert np.all(np.isfinite(r.contact_force))


class _Watcher:
    """An observer that asks for geometry every 10 steps and breaks at step ``fail_at``."""

    def __init__(self, fail_at=None):
        self.fail_at, self.steps, self.geometry, self.ended = fail_at, 0, 0, None

    def wants_geometry(self, k):
        return k % 10 == 0

    def begin(self, scenario, line):
        self.n_nodes = line.nodes0.shape[0]

    def step(self, sample, nodes):
        if sample.k == self.fail_at:
            raise RuntimeError("observer bug")
        self.steps += 1
        if nodes is not None:
            assert nodes.shape == (self.n_nodes, 3)
            self.geometry += 1

    def end(self, result):
        self.ended = result


def test_observers_see_every_step_and_geometry_when_asked():
    w = _Watcher()
    r = run(load_scenario("tests/data/short-line.yaml"), observers=[w])
    assert w.steps == r.run["steps"] + 1  # the initial state and every committed step
    assert w.geometry == r.run["steps"] // 10 + 1
    assert w.ended is r


def test_an_observer_bug_still_closes_every_observer():
    broken, other = _Watcher(fail_at=5), _Watcher()
    with pytest.raises(RuntimeError, match="observer bug"):
        run(load_scenario("tests/data/short-line.yaml"), observers=[other, broken])
    assert other.ended is not None and broken.ended is not None
    assert other.ended.failure == "internal error: RuntimeError: observer bug"
    assert other.ended.run["steps"] == 5  # step 5 was computed before its observer broke


def test_a_signal_inside_a_compiled_calls_callback_stops_the_run_as_an_interrupt(monkeypatch):
    """A SIGINT or SIGTERM whose KeyboardInterrupt is raised inside a callback of a C extension
    into Python comes out as another exception caused by it (numba: ``SystemError: ...
    returned a result with an exception set``, seen on an interrupted run); the run must stop
    as interrupted, keep its steps and raise nothing."""
    from catenary_sim.core import model

    real = model.Catenary.trial_contacts

    def trial(self, t_next, *args, **kwargs):
        if t_next > 0.0101:
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as e:
                raise SystemError("CPUDispatcher(<function lincomb>) returned a result with an "
                                  "exception set") from e
        return real(self, t_next, *args, **kwargs)

    monkeypatch.setattr(model.Catenary, "trial_contacts", trial)
    r = run(load_scenario("seed-300", SHORT))
    assert r.failure.startswith("interrupted by the user at t = 0.0100 s"), r.failure
    assert r.run["steps"] == 20 and np.all(np.isfinite(r.contact_force))
