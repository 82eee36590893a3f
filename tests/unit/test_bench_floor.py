"""The shares of trials behind BENCHMARKS.md's floor of the time-stepping scheme."""

import pytest

from contact_coupler.reports.bench import trial_shares


def test_trial_shares_by_hand():
    # (evaluations, local evaluations) of six trials, as timestep.newton returns them:
    # (3, 1) global increment then local; (2, 1) and (4, 3) local from the first increment;
    # (1, 0) converged at the predictor; (3, 0) global only; (5, 3) a global increment first
    calls = [(3, 1), (2, 1), (4, 3), (1, 0), (3, 0), (5, 3)]
    shares = trial_shares(calls)
    assert shares["trials"] == 6
    assert shares["first_local_share"] == pytest.approx(2 / 6)
    assert shares["converged_at_predictor_share"] == pytest.approx(1 / 6)
