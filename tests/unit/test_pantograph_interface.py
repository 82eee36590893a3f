"""The open pantograph interface's checks of a ready message, and the example node's
controller (vehicle_track_sim/core/control.py) against its equations by hand."""

import math

import pytest

from contact_coupler.graph.pantograph_interface import INTERFACE, ready_error
from vehicle_track_sim.core.control import ForceController

GOOD = dict(interface=INTERFACE, name="rig", pantographs=2, static_force=[120.0, 120.0],
            head_z0=[0.0, 0.01], answers="once")


def test_a_good_ready_message_is_accepted():
    assert ready_error(GOOD, 2) is None
    assert ready_error({k: v for k, v in GOOD.items() if k != "answers"}, 2) is None


@pytest.mark.parametrize("change, words", [
    (dict(interface="railcat-pantograph/2"),
     "rig speaks interface 'railcat-pantograph/2'; this railcat speaks 'railcat-pantograph/1'"),
    (dict(interface=None), "speaks interface None"),
    (dict(pantographs=1), "rig serves 1 pantograph(s); the scenario's train has 2"),
    (dict(answers="twice"), "'answers' is 'twice'; valid: iterate, once"),
    (dict(static_force=[120.0]), "'static_force' must be a list of 2 numbers"),
    (dict(head_z0="0"), "'head_z0' must be a list of 2 numbers"),
])
def test_a_bad_ready_message_is_refused_saying_why(change, words):
    assert words in ready_error(dict(GOOD, **change), 2)


def test_the_controller_follows_its_equations():
    dt, fc_hz = 5e-4, 20.0
    c = ForceController(reference_N=120.0, gain=0.5, limit_N=40.0, filter_hz=fc_hz, dt=dt)
    a = 1.0 - math.exp(-2.0 * math.pi * fc_hz * dt)
    # a step of the measured force from the reference to 100 N: the filter's exponential
    for k in range(1, 200):
        y = 120.0 + (100.0 - 120.0) * (1.0 - (1.0 - a) ** k)
        assert c.update(100.0) == pytest.approx(0.5 * (120.0 - y), rel=1e-12)
    # far below the reference: the bound
    for _ in range(2000):
        c.update(0.0)
    assert c.force == 40.0
    for _ in range(2000):
        c.update(500.0)
    assert c.force == -40.0


def test_the_controller_refuses_bad_settings():
    with pytest.raises(ValueError, match="filter_hz: must be a finite number > 0"):
        ForceController(120.0, 0.5, 40.0, 0.0, 5e-4)
    with pytest.raises(ValueError, match="gain: must be a finite number >= 0"):
        ForceController(120.0, -1.0, 40.0, 20.0, 5e-4)
