"""One named test per past bug."""

from contact_coupler.scenario import load_scenario
from contact_coupler.simulation import run


def test_regression_coarse_time_step_does_not_break_the_cable_newton():
    # With a 3.5 ms step the predictor moved the nodes so far that the full Newton step of a
    # cable element overshot into a negative tension and diverged ("cable element forces did
    # not converge" at x = 19 m); the step is now limited to half the force per iteration.
    # Two spans, the second evaluated: a window needs a span of run-in before it.
    s = load_scenario("en50318-2002-250", {
        "simulation.time_step": 3.5e-3, "catenary.n_spans": 3, "simulation.end_position": 120.0,
        "evaluation.first_span": 2, "evaluation.last_span": 2})
    r = run(s)
    assert r.failure is None
    assert r.stats is not None
