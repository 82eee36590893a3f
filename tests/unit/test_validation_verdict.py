"""The acceptance verdict of `railcat validate` (reports/validation.py): which statistics count
as outside their EN 50318 ranges, on made-up results with values deliberately put in and out."""

import pytest

from contact_coupler.reports.validation import EN2002_RANGES, EN2018_RANGES, outside_ranges


def _results(case, ranges, value=lambda lo, hi: 0.5 * (lo + hi)):
    """Made-up results of ``case``: each statistic at ``value(lo, hi)`` of its range."""
    return {(case, v): dict(name=f"{case}-{v}",
                            stats={k: value(lo, hi) for k, (lo, hi) in rngs.items()})
            for v, rngs in ranges.items()}


@pytest.mark.parametrize("case, ranges", [("en", EN2002_RANGES), ("bm", EN2018_RANGES)])
def test_values_inside_or_on_the_bounds_are_accepted(case, ranges):
    for value in (lambda lo, hi: 0.5 * (lo + hi), lambda lo, hi: lo, lambda lo, hi: hi):
        assert outside_ranges(_results(case, ranges, value), case, ranges) == []


def test_a_value_outside_its_range_is_named_with_its_range():
    res = _results("en", EN2002_RANGES)
    res[("en", 300)]["stats"]["mean_N"] = 125.0  # range 110 - 120 N
    res[("en", 250)]["stats"]["uplift_at_support_mm"] = 47.9  # range 48 - 55 mm, just below
    assert outside_ranges(res, "en", EN2002_RANGES) == [
        "en-250: uplift at support [mm] 47.9, range 48 – 55",
        "en-300: F_m [N] 125, range 110 – 120"]


def test_contact_loss_counts_when_the_range_is_zero():
    res = _results("en", EN2002_RANGES)
    res[("en", 250)]["stats"]["contact_loss_pct"] = 0.01
    assert outside_ranges(res, "en", EN2002_RANGES) == [
        "en-250: contact loss [%] 0.01, range 0 – 0"]


def test_a_run_without_statistics_fails_every_range():
    res = _results("en", EN2002_RANGES)
    res[("en", 300)]["stats"] = None  # e.g. the run diverged before the evaluation window
    out = outside_ranges(res, "en", EN2002_RANGES)
    assert len(out) == len(EN2002_RANGES[300])
    assert all(line.startswith("en-300: ") and " not computed, " in line for line in out)
