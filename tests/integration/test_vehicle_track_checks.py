"""The vehicle-track section of the validation report in quick mode, end to end: every check
is there with its numbers and is met (but for the quick mode's known exceptions,
``QUICK_NOT_MET``), no placeholder is left, and the figures it links exist.

One quick run (about a minute on one worker) is shared by the tests of this module.
"""

import re

import pytest

from contact_coupler.reports.vehicle_track_checks import sections

SUBSECTIONS = ("### At rest on smooth track", "### Vehicle free vibration (wheelsets fixed)",
               "### Rail modes and window length on the seed's check case",
               "### Rail modes and window length on the harmonic study case",
               "### Random irregularity", "### The seed's vehicle-track check",
               "### Coupled system: harmonic irregularity against smooth track", "### Timing")
FIGURES = ("vehicle_track_random_psd.png", "vehicle_track_check_case.png",
           "vehicle_track_coupled_spectrum.png")


@pytest.fixture(scope="module")
def quick_section(tmp_path_factory):
    img = tmp_path_factory.mktemp("validation")
    return img, sections(img, quick=True, workers=1)


def _block(lines: list[str], heading: str) -> str:
    """The text from ``heading`` to the next heading."""
    start = lines.index(heading)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("#")), len(lines))
    return "\n".join(lines[start:end])


def test_the_section_starts_with_a_level_2_heading_and_holds_every_check(quick_section):
    _, lines = quick_section
    assert all(isinstance(line, str) for line in lines)
    assert lines[0].startswith("## Vehicle and track")
    assert [line for line in lines if line.startswith("## ")] == [lines[0]]
    assert [line for line in lines if line.startswith("### ")] == list(SUBSECTIONS)


def test_no_placeholder_is_left(quick_section):
    _, lines = quick_section
    text = "\n".join(lines)
    for word in ("nan", "inf", "None", "TODO"):
        assert not re.search(rf"\b{word}\b", text, re.IGNORECASE), f"{word!r} in the section"
    for brace in "{}":
        assert brace not in text, f"{brace!r} left in the section"


# Verdicts NOT met in quick mode today, stated here so that they are neither hidden nor taken
# for a pass: the coupled runs are cut to 3 spans (144 m), too short for both checks of that
# subsection. sigma of the contact force falls (-4 %) instead of rising with the harmonic
# irregularity (in the full report it rises, +1.1 %), and the car-body spectrum's bins are
# 10 % of 1/15 m^-1 apart, coarser than the 5 % asked (the report says so). Any other NOT met,
# or a change of these, fails.
QUICK_NOT_MET = {"### Coupled system: harmonic irregularity against smooth track": 2}


@pytest.mark.parametrize("heading", [h for h in SUBSECTIONS if h != "### The seed's "
                                     "vehicle-track check" and h != "### Timing"])
def test_each_acceptance_is_met(quick_section, heading):
    _, lines = quick_section
    verdicts = re.findall(r"\b(NOT met|met)\b", _block(lines, heading))
    assert verdicts, "no verdict stated"
    assert verdicts.count("NOT met") == QUICK_NOT_MET.get(heading, 0), verdicts


def test_the_numbers_are_stated(quick_section):
    _, lines = quick_section
    rest = _block(lines, SUBSECTIONS[0])
    assert "P0 = (Mc/8 + Mt/4 + Mw/2) g = 78.48 kN" in rest
    assert re.search(r"\| t = 0 \| (\d+\.\d{3} / ){3}\d+\.\d{3} \|", rest)
    freq = _block(lines, SUBSECTIONS[1])
    for mode in ("car-body bounce", "car-body pitch", "bogie bounce", "bogie pitch"):
        assert re.search(rf"\| {mode} \| .* \| \d+\.\d{{3}} \| √.* \| \d+\.\d{{3}} \| [+-]\d",
                         freq)
    assert re.search(r"peak-to-peak \d+\.\d+ mm", _block(lines, SUBSECTIONS[5]))
    coupled = _block(lines, SUBSECTIONS[6])
    assert re.search(r"σ of the contact force .* changes by [+-]\d+\.\d+%", coupled)
    assert re.search(r"interpolated 0\.\d{5} m\^-1", coupled)
    assert re.search(r"real-time factor \d+\.\d\d", _block(lines, SUBSECTIONS[7]))


def test_the_figures_exist_and_are_linked(quick_section):
    img, lines = quick_section
    text = "\n".join(lines)
    for name in FIGURES:
        assert f"(docs/validation/{name})" in text
        path = img / name
        assert path.stat().st_size > 1000
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
