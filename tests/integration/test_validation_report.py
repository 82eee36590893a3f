"""The validation report's machinery, on 3-span lines (`railcat validate --quick`), and its exit
status: 1 exactly when a statistic of the EN 50318:2002 reference case is outside its range.

The 3-span numbers are not a validation and most are outside their ranges (9 of 16 today), so
this run also takes the failing path: the report must still be written, its Verdict must list
each statistic that section 2 marks OUTSIDE, and the status must say so."""

import re

from contact_coupler.reports import validation


def _block(text: str, heading: str) -> str:
    """The text from ``heading`` to the next level-2 heading."""
    start = text.index(heading)
    end = text.find("\n## ", start + len(heading))
    return text[start:] if end < 0 else text[start:end]


def test_quick_report_is_written_with_every_section_and_its_verdict(tmp_path):
    out = tmp_path / "VALIDATION.md"
    status = validation.main(["--quick", "--out", str(out), "--workers", "2"])
    text = out.read_text(encoding="utf-8")
    assert "Quick mode" in text  # never mistaken for the real validation
    for heading in ("## Verdict", "## 1. Cable element and shape finding", "## 2. EN 50318:2002",
                    "## 3. 55 m benchmark-like case", "## 4. The seed's line",
                    "## Vehicle and track"):
        assert heading in text
    assert not re.search(r"\bnan\b", text) and "{" not in text
    for png in ("en50318_2002.png", "benchmark55.png"):
        assert (tmp_path / "docs" / "validation" / png).stat().st_size > 1000

    # section 2's table against the verdict and the exit status
    en = _block(text, "## 2. EN 50318:2002")
    rows = [line for line in en.splitlines() if line.startswith("| ") and "–" in line]
    assert len(rows) == 16
    outside = [line for line in rows if line.endswith("| **OUTSIDE** |")]
    assert len(outside) + sum(line.endswith("| inside |") for line in rows) == 16
    assert f"**{16 - len(outside)} of 16 statistics inside their ranges.**" in en
    verdict = _block(text, "## Verdict")
    listed = [line for line in verdict.split("Informational")[0].splitlines()
              if line.startswith("- ")]
    # each OUTSIDE row is listed, by its statistic and its range ("| σ [N] | 26 – 31 | ...")
    cells = sorted(tuple(row.split(" | ")[:2]) for row in outside)
    named = sorted(re.fullmatch(r"- \S+: (.+) \S+, range (.+)", line).groups() for line in listed)
    assert [(f"| {label}", rng) for label, rng in named] == cells
    assert status == (validation.EXIT_OUTSIDE if outside else 0)
    assert ("**NOT met: " in verdict) == bool(outside)
