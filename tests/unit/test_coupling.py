"""The coupling step against fakes of both subsystems with a known exact answer."""

import pytest

from contact_coupler.core.contact import penalty_force
from contact_coupler.core.coupling import CouplingDivergence, CouplingSettings, couple_step


class LinearPair:
    """Wire and head whose heights are linear in the contact force: z = z0 + c fc."""

    def __init__(self, z_wire0, c_wire, z_head0, c_head, impedance=True):
        self.zw0, self.cw, self.zh0, self.ch = z_wire0, c_wire, z_head0, c_head
        if not impedance:  # a transport without the optional method
            self.catenary_trial_impedance = None
            del self.catenary_trial_impedance

    def catenary_trial(self, t, fc, x):
        return self.zw0 + self.cw * fc, self.cw

    def catenary_trial_impedance(self, t, x, z0, c, Ks):
        # solve fc = Ks max(z0 + c fc - (zw0 + cw fc), 0) exactly, as the catenary does
        fc = max(Ks * (z0 - self.zw0) / (1.0 + Ks * (self.cw - c)), 0.0)
        return self.zw0 + self.cw * fc, self.cw, fc

    def head_response(self, t):
        return self.zh0, self.ch


SETTINGS = CouplingSettings(stiffness=5.0e4, tolerance=1e-10, max_iterations=30)


@pytest.mark.parametrize("impedance", [True, False])
def test_converges_to_the_exact_contact_force(impedance):
    Ks = SETTINGS.stiffness
    pair = LinearPair(5.30, 2e-4, 5.303, -1e-5, impedance)
    exact = Ks * (5.303 - 5.30) / (1.0 + Ks * (2e-4 + 1e-5))
    r = couple_step(pair, SETTINGS, 5e-4, 10.0, fc_guess=120.0)
    assert r.contact_force == pytest.approx(exact, rel=1e-9)
    assert r.contact_force == pytest.approx(penalty_force(r.z_head, r.z_wire, Ks), abs=1e-5)
    assert r.iterations == (1 if impedance else r.iterations)
    assert r.iterations <= 3


@pytest.mark.parametrize("impedance", [True, False])
def test_contact_loss_gives_zero_force(impedance):
    pair = LinearPair(5.31, 2e-4, 5.30, -1e-5, impedance)  # head 1 cm below the wire
    r = couple_step(pair, SETTINGS, 5e-4, 10.0, fc_guess=120.0)
    assert r.contact_force == 0.0 and r.z_head < r.z_wire


def test_an_unreachable_tolerance_is_reported_with_time_and_position():
    pair = LinearPair(5.30, 2e-4, 5.303, -1e-5, impedance=False)
    s = CouplingSettings(stiffness=5.0e4, tolerance=1e-30, max_iterations=3)
    with pytest.raises(CouplingDivergence, match=r"t = 0\.0005 s, x = 10\.00 m"):
        couple_step(pair, s, 5e-4, 10.0, fc_guess=120.0)
