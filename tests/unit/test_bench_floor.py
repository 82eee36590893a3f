"""The shares of trials behind BENCHMARKS.md's floor of the time-stepping scheme."""

import pytest

from contact_coupler.reports.bench import split_sentence, trial_shares


def test_trial_shares_by_hand():
    # (evaluations, local evaluations) of six trials, as timestep.newton returns them:
    # (3, 1) global increment then local; (2, 1) and (4, 3) local from the first increment;
    # (1, 0) converged at the predictor; (3, 0) global only; (5, 3) a global increment first
    calls = [(3, 1), (2, 1), (4, 3), (1, 0), (3, 0), (5, 3)]
    shares = trial_shares(calls)
    assert shares["trials"] == 6
    assert shares["first_local_share"] == pytest.approx(2 / 6)
    assert shares["converged_at_predictor_share"] == pytest.approx(1 / 6)


def test_the_split_names_a_rest_only_when_the_parts_leave_one():
    # 0.5 ms of parts in a 0.8 ms step: 0.3 ms are left for the Python and the rest
    assert "The rest, 0.300 ms," in split_sentence(0.5, 0.8, 475)
    # parts timed alone that add up to more than the step: no rest of 0.000 ms is claimed
    over = split_sentence(1.097, 0.824, 475)
    assert "The rest" not in over
    assert "1.097 ms, more than the plain run's 0.824 ms" in over and "475 cable" in over
