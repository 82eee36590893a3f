"""Parts of BENCHMARKS.md from given figures: the floor of the time-stepping scheme, the split
of a step, the verdict on the second pantograph's cost."""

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


def _pair(ms_two, ms_one):
    """A double run and its single one, as bench's children report them."""
    def run(ms):
        return {"scenario": "two-pantographs", "stretch_m": [200.0, 632.0],
                "run": {"ms_per_step": ms, "wall_s": 1.0}, "cpu_s": 1.0,
                "newton_per_trial": 3.7, "local_per_trial": 1.4}
    return [run(ms_two), run(ms_one)]


def _verdict(pairs):
    from contact_coupler.reports.bench import _second_pantograph_lines

    text = "\n".join(_second_pantograph_lines([r for p in pairs for r in p]))
    row = next(line for line in text.splitlines() if line.startswith("| `two-pantographs`"))
    return row.rsplit("|", 2)[-2].strip(), text


def test_the_second_pantograph_verdict_is_the_median_of_steady_pairs():
    # ratios 1.10, 1.12, 1.14: median 1.12, within 15 %
    verdict, text = _verdict([_pair(1.10, 1.0), _pair(1.12, 1.0), _pair(1.14, 1.0)])
    assert verdict == "**met**" and "**1.120**" in text
    verdict, _ = _verdict([_pair(1.20, 1.0), _pair(1.22, 1.0), _pair(1.24, 1.0)])
    assert verdict == "**not met**"


def test_pairs_that_the_host_spread_give_no_verdict():
    # 0.95 to 1.50 (one pair has the two pantographs faster than one): the host moved
    verdict, text = _verdict([_pair(0.95, 1.0), _pair(1.13, 1.0), _pair(1.50, 1.0)])
    assert verdict == "**no verdict**"
    assert "its pairs spread by 1.58 times" in text
