"""VALIDATION.md's random-irregularity spectra section (reports/validation.py): the sigma of
each coefficient set per class as the code computes it, and the scenarios that use each set."""

from contact_coupler.reports.validation import irregularity_spectra
from vehicle_track_sim.core.irregularity import COEFFICIENTS, band_sigma, fra_sigma


def _rows(lines):
    return {row.split(" | ")[0].strip("| `"): row for row in lines if row.startswith("| ")}


def test_each_set_has_its_sigma_per_class_and_its_users():
    lines = irregularity_spectra()
    assert lines[0] == "## Random-irregularity spectra (seed Table 4)"
    rows = _rows(lines)
    assert set(rows) == {"set"} | set(COEFFICIENTS) | {"FRA"}
    for name in COEFFICIENTS:
        cells = " | ".join(f"{1e3 * band_sigma(name, c):.1f}" for c in range(1, 7))
        assert f"| {cells} |" in rows[name]
    assert "| " + " | ".join(f"{1e3 * fra_sigma(c):.1f}" for c in range(1, 7)) + " |" in rows["FRA"]
    users = rows["seed-table4"].split(" | ")[-1]
    for scenario in [f"seed-300-class{c}" for c in range(1, 7)] + ["seed-300-slab"]:
        assert f"`{scenario}`" in users
    assert rows["fryba-phi2"].endswith("| – |") and rows["seed-a-phi2"].endswith("| – |")
