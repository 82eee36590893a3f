"""Two pantographs on one line: each feels the other only through the line, and only once a
wave can have crossed the spacing (``reports/double_check.py`` has the reasoning and the bound);
and one pantograph gives the numbers of the code before several, bit for bit.

The runs are cut short by an observer after twice the time the contact wire's longitudinal
wave takes to cross the spacing: enough to see both the independence and the interaction.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contact_coupler.reports.double_check import BOUND_N, PAST_N, check
from contact_coupler.scenario import alone, load_scenario
from contact_coupler.simulation import run

NAME = "en50318-2002-300-double"


class StopAt:
    """Observer that stops the run (as Ctrl-C does) after step ``k``."""

    def __init__(self, k):
        self.k = k

    def wants_geometry(self, k):
        return False

    def begin(self, scenario, line):
        pass

    def step(self, sample, nodes):
        if sample.k >= self.k:
            raise KeyboardInterrupt

    def end(self, result):
        pass


def _short(overrides, steps):
    r = run(load_scenario(NAME, overrides), observers=[StopAt(steps)])
    assert r.failure.startswith("interrupted") and r.run["steps"] == steps
    return dict(t=r.t, pantographs=[dict(fc=p.contact_force) for p in r.pantographs])


@pytest.fixture(scope="module")
def three_runs():
    s = load_scenario(NAME)
    wire = s.catenary.contact_wire
    c_long = float(np.sqrt(wire.EA / wire.mass_per_length))
    d = s.train_length
    steps = int(np.ceil(2.0 * d / c_long / s.simulation.time_step)) + 5
    runs = (_short({}, steps), _short(alone(s, 0), steps), _short(alone(s, 1), steps))
    return runs, d, c_long


def test_each_pantograph_is_alone_until_the_longitudinal_wave_arrives(three_runs):
    (double, lead, trail), d, c_long = three_runs
    r = check(double, lead, trail, d, c_long)
    for row in r["rows"]:
        assert row["before"] <= BOUND_N, row  # alone: the other is out of reach
        assert row["within"] > PAST_N, row  # and then the line couples them
        assert row["first"] >= r["t_long"], row


REFERENCE = Path(__file__).resolve().parents[1] / "data" / "one-pantograph-81cfdd1"
# numpy picks its ufunc kernels by the CPU at import: with the AVX-512 ones (X86_V4) np.sin,
# np.cos and their kin may round differently in the last bit from the AVX2 ones (X86_V3) that
# the reference files were made with. On an AVX-512 machine the vehicle case then differed in
# 107 of its 8437 cells in the last printed digit (contact force by 1e-7 N of 635 N, car-body
# pitch by 1e-17 rad): the CPU's arithmetic, not the code's. The reference runs therefore use
# numpy's AVX2 kernels at most, the arithmetic of the files, on any x86-64 CPU; names unknown
# to numpy (another architecture) are ignored by it.
REFERENCE_KERNELS = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}


@pytest.mark.parametrize("name", ["short-line", "short-line-vehicle"])
def test_one_pantograph_gives_the_numbers_of_the_code_before_several(tmp_path, name):
    """The short test lines (without and with the vehicle) against timeseries.csv and
    stats.json written by commit 81cfdd1, the code before several pantographs (its "run"
    block, wall times, left out): the same text, cell for cell, from ``railcat run`` with the
    reference's numpy kernels (``REFERENCE_KERNELS``). Regenerate only with a change that is
    meant to move the numbers, and say so in its commit."""
    scenario = Path(__file__).resolve().parents[1] / "data" / f"{name}.yaml"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", **REFERENCE_KERNELS)
    r = subprocess.run([sys.executable, "-m", "contact_coupler.cli", "run", str(scenario),
                        "--out", str(tmp_path), "--quiet"], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "timeseries.csv").read_text() == (REFERENCE / f"{name}.csv").read_text()
    stats = json.loads((tmp_path / "stats.json").read_text())
    stats.pop("run")
    assert stats == json.loads((REFERENCE / f"{name}.json").read_text())
