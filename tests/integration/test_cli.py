"""The ``railcat`` command line, in-process through ``cli.main`` and once as the installed script.

Runs use ``tests/data/short-line.yaml`` (three 30 m spans, coarse, about 650 steps) so that the
module stays within seconds; the physics itself is tested elsewhere.
"""

import contextlib
import io
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contact_coupler import cli
from contact_coupler.core.stats import STAT_KEYS
from contact_coupler.outputs import VEHICLE_COLUMNS
from contact_coupler.scenario import list_scenarios, load_scenario, parse_overrides

SHORT_LINE = Path(__file__).parents[1] / "data" / "short-line.yaml"
DT = load_scenario(SHORT_LINE).simulation.time_step
# the pantograph-catenary reference cases; the whole-system seed-* cases come on top
REFERENCE_CASES = {"benchmark55-275", "benchmark55-320", "en50318-2002-250",
                   "en50318-2002-300", "seed-pc-300", "seed-pc-350"}
RUN_KEYS = {"sim_s", "wall_s", "rtf", "steps", "iterations_mean"}
OUTPUTS = ("stats.json", "timeseries.csv", "contact_force.png", "scenario.yaml")
HEADER = "t_s,x_m,contact_force_N,contact_force_filtered_N,pan_head_z_m,contact_wire_z_m"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class _Terminal(io.StringIO):
    """A captured stream that says it is a terminal, to see the live progress bar."""

    def isatty(self):
        return True


def _railcat_script() -> str:
    script = shutil.which("railcat") or str(Path(sys.executable).with_name("railcat"))
    assert os.access(script, os.X_OK), f"no railcat console script next to {sys.executable}"
    return script


def _main(argv, stderr=None):
    """``cli.main(argv)`` -> (exit status, stdout, stderr)."""
    out, err = io.StringIO(), stderr if stderr is not None else io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def _read_csv(path):
    lines = path.read_text(encoding="utf-8").splitlines()
    return lines[0], np.loadtxt(lines[1:], delimiter=",", ndmin=2)


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """One complete short run at 260 km/h (an override) with stderr posing as a terminal."""
    out = tmp_path_factory.mktemp("run") / "short"
    code, stdout, stderr = _main(
        ["run", SHORT_LINE, "--out", out, "--set", "simulation.speed_kmh=260"],
        stderr=_Terminal())
    assert code == 0, stderr
    return out, stdout, stderr


def test_run_writes_every_output(short_run):
    out, _, _ = short_run
    for name in OUTPUTS:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name


def test_stats_json_holds_the_statistics_and_the_run(short_run):
    out, _, _ = short_run
    doc = json.loads((out / "stats.json").read_text(encoding="utf-8"))
    assert set(doc) == set(STAT_KEYS) | {"run", "scenario", "failure"}
    assert doc["scenario"] == "short-line"
    assert doc["failure"] is None
    assert all(isinstance(doc[k], float) and math.isfinite(doc[k]) for k in STAT_KEYS)
    assert doc["stat_max_N"] == pytest.approx(doc["mean_N"] + 3 * doc["std_N"])
    assert RUN_KEYS <= set(doc["run"])
    run = doc["run"]
    assert run["steps"] > 0 and run["wall_s"] > 0
    assert run["sim_s"] == pytest.approx(run["steps"] * DT)
    # --set gave a number: v/c at 260 km/h, c = sqrt(T / rho) of the contact wire
    assert run["speed_ratio"] == pytest.approx(260 / 3.6 / math.sqrt(20000.0 / 1.35))


def test_timeseries_has_one_row_per_sample(short_run):
    out, _, _ = short_run
    header, rows = _read_csv(out / "timeseries.csv")
    steps = json.loads((out / "stats.json").read_text(encoding="utf-8"))["run"]["steps"]
    assert header == HEADER
    assert rows.shape == (steps + 1, 6)
    t, x, fc, fc_filtered = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    assert t == pytest.approx(DT * np.arange(steps + 1))
    assert x == pytest.approx(260 / 3.6 * t)
    assert np.isfinite(fc_filtered).all()
    # the low-pass removes the step-to-step chatter of the raw force
    assert np.abs(np.diff(fc_filtered)).mean() < np.abs(np.diff(fc)).mean()


def test_plot_is_a_png(short_run):
    out, _, _ = short_run
    data = (out / "contact_force.png").read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert data[12:16] == b"IHDR"
    width, height = int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")
    assert width > height > 100


def test_scenario_copy_reproduces_the_run(short_run):
    out, _, _ = short_run
    text = (out / "scenario.yaml").read_text(encoding="utf-8")
    assert text.endswith(SHORT_LINE.read_text(encoding="utf-8"))
    assert "#   --set simulation.speed_kmh=260" in text
    s = load_scenario(out / "scenario.yaml", parse_overrides(["simulation.speed_kmh=260"]))
    assert s.simulation.speed_kmh == 260.0
    assert s.name == "short-line"


def test_run_prints_header_and_statistics_table(short_run):
    _, stdout, _ = short_run
    assert "short-line" in stdout
    assert "260 km/h" in stdout
    assert "speed ratio v/c  0.593" in stdout
    table = [line for line in stdout.splitlines()
             if line.rstrip().endswith((" N", " %", " mm"))]
    assert len(table) == len(STAT_KEYS)


def test_progress_bar_on_a_terminal(short_run):
    _, _, stderr = short_run
    assert "\r[" in stderr
    assert "%  t = " in stderr and "ETA" in stderr
    final = stderr.rsplit("\r", 1)[-1]
    assert final.startswith("simulated ") and final.endswith("\n")


def test_scenarios_lists_the_builtins(capsys):
    assert cli.main(["scenarios"]) == 0
    stdout = capsys.readouterr().out
    assert REFERENCE_CASES <= {n for n, _ in list_scenarios()}
    for name, description in list_scenarios():
        assert any(line.split(None, 1) == [name, description] for line in stdout.splitlines())


def test_version(capsys):
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"railcat {cli._version()}"


@pytest.mark.parametrize("argv, expected", [
    (["run", "tests/data/no-such-file.yaml"], ["no-such-file.yaml", "cannot read"]),
    (["run", "no-such-scenario"], ["no-such-scenario", "built-in scenarios"]),
    (["run", SHORT_LINE, "--set", "simulation.speed_kmh=-5"],
     ["simulation.speed_kmh", "-5", "> 0 km/h"]),
    (["run", SHORT_LINE, "--set", "simulation.sped_kmh=280"],
     ["simulation.sped_kmh", "280", "unknown key", "speed_kmh"]),
    (["run", SHORT_LINE, "--set", "simulation.speed_kmh=1e5"],
     ["simulation.speed_kmh", "'1e5'", "1.0e+5"]),
    (["run", SHORT_LINE, "--set", "simulation.speed_kmh"], ["--set", "KEY=VALUE"]),
    (["run", SHORT_LINE, "--set", "simulation.speed_kmh=[1"], ["simulation.speed_kmh", "[1"]),
], ids=["missing-file", "unknown-name", "bad-value", "unknown-key", "yaml-text", "no-equals",
        "bad-yaml"])
def test_bad_scenario_is_a_one_line_error(argv, expected, tmp_path):
    code, stdout, stderr = _main(argv + ["--out", tmp_path / "out"])
    assert code == 2
    assert stderr.startswith("railcat: error: ") and stderr.count("\n") == 1, stderr
    for part in expected:
        assert part in stderr
    assert not (tmp_path / "out").exists()


def test_bad_override_through_the_script_has_no_traceback(tmp_path):
    p = subprocess.run([_railcat_script(), "run", str(SHORT_LINE), "--out", str(tmp_path),
                        "--set", "simulation.speed_kmh=-5"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert p.stderr.startswith("railcat: error: ") and "simulation.speed_kmh: -5" in p.stderr


def test_diverging_run_writes_outputs_and_exits_1(tmp_path):
    """A coupling tolerance below round-off cannot be met in one iteration: the first step
    fails the way a diverging one does."""
    p = subprocess.run([_railcat_script(), "run", str(SHORT_LINE), "--out", str(tmp_path),
                        "--set", "simulation.coupling.max_iterations=1",
                        "--set", "simulation.coupling.tolerance=1.0e-30"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 1, p.stderr
    assert "Traceback" not in p.stderr
    failure_line = [line for line in p.stderr.splitlines() if "run failed" in line]
    assert len(failure_line) == 1
    assert "t = " in failure_line[0] and "coupling did not converge" in failure_line[0]
    assert "\r" not in p.stderr  # not a terminal: no live bar, only the final line
    assert "simulated " in p.stderr
    assert "no statistics" in p.stdout
    for name in OUTPUTS:
        assert (tmp_path / name).is_file(), name
    doc = json.loads((tmp_path / "stats.json").read_text(encoding="utf-8"))
    assert "coupling did not converge" in doc["failure"]
    assert all(doc[k] is None for k in STAT_KEYS)
    header, rows = _read_csv(tmp_path / "timeseries.csv")
    assert header == HEADER and rows.shape == (doc["run"]["steps"] + 1, 6)
    assert (tmp_path / "contact_force.png").read_bytes()[:8] == PNG_SIGNATURE


def test_interrupted_run_writes_outputs_and_exits_130(tmp_path, monkeypatch):
    """Ctrl-C during the fifth step; the facade turns it into a failure, not an exception."""
    from contact_coupler import simulation
    real_step, calls = simulation.couple_step, []

    def step(*args):
        calls.append(1)
        if len(calls) == 5:
            raise KeyboardInterrupt
        return real_step(*args)

    monkeypatch.setattr(simulation, "couple_step", step)
    code, _, stderr = _main(["run", SHORT_LINE, "--out", tmp_path, "--quiet"])
    assert code == 130
    assert "interrupted" in stderr and "t = " in stderr
    assert "simulated " not in stderr  # --quiet
    header, rows = _read_csv(tmp_path / "timeseries.csv")
    assert rows.shape == (5, 6)
    assert json.loads((tmp_path / "stats.json").read_text())["failure"].startswith("interrupted")


@pytest.mark.parametrize("command", ["validate", "bench"])
def test_report_commands_dispatch_to_their_module(command, monkeypatch):
    name = {"validate": "validation", "bench": "bench"}[command]
    received = []
    fake = type(sys)(f"contact_coupler.reports.{name}")
    fake.main = lambda argv: received.append(argv) or 3
    monkeypatch.setitem(sys.modules, fake.__name__, fake)
    assert _main([command, "--quick"])[0] == 3
    assert received == [["--quick"]]


@pytest.mark.parametrize("command", ["validate", "bench"])
def test_report_command_without_its_module_is_an_error(command, monkeypatch):
    name = {"validate": "validation", "bench": "bench"}[command]
    monkeypatch.setitem(sys.modules, f"contact_coupler.reports.{name}", None)  # import fails
    code, _, stderr = _main([command])
    assert code == 2
    assert stderr.startswith(f"railcat: error: railcat {command} is not available")


def test_built_in_scenario_shrunk_by_overrides_loads():
    """Regression: overriding catenary.n_spans used to drop presag_max (exit 2 for a good run)."""
    s = load_scenario("en50318-2002-250", parse_overrides(
        ["catenary.n_spans=3", "simulation.end_position=180", "evaluation.first_span=2",
         "evaluation.last_span=2"]))
    assert s.catenary.n_spans == 3 and isinstance(s.catenary.n_spans, int)
    assert s.simulation.end_position == 180.0


def test_run_with_a_vehicle_adds_its_columns(tmp_path):
    # the whole system, shortened to three spans: the vehicle's channels join the time series
    out = tmp_path / "vehicle"
    code, _, stderr = _main(["run", "seed-300-harmonic", "--out", out, "--quiet",
                             "--set", "catenary.n_spans=3", "--set", "simulation.end_position=96",
                             "--set", "evaluation.first_span=2", "--set", "evaluation.last_span=2"])
    assert code == 0, stderr
    header, rows = _read_csv(out / "timeseries.csv")
    assert header == HEADER + "," + ",".join(VEHICLE_COLUMNS)
    wheel = rows[:, -4:]
    # at rest each wheel carries its static load (Mc/8 + Mt/4 + Mw/2) g
    assert wheel[0] == pytest.approx([78480.0] * 4, rel=1e-6)
    assert np.all(wheel > 0.0)


@pytest.mark.parametrize("wrapped", [False, True])
def test_a_signal_outside_the_run_loop_ends_a_command_as_interrupted(monkeypatch, capsys,
                                                                     wrapped):
    """A stop before or after a run's steps (building the line, writing outputs), also one
    that a compiled call's callback into Python turned into another exception, exits 130 with
    one line, and a real bug still surfaces."""
    def interrupted(args, extra):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            if wrapped:
                raise SystemError("CPUDispatcher(...) returned a result with an exception "
                                  "set") from e
            raise

    monkeypatch.setattr(cli, "_cmd_scenarios", interrupted)
    assert cli.main(["scenarios"]) == 130
    assert capsys.readouterr().err.strip() == "railcat: interrupted"

    def bug(args, extra):
        raise SystemError("a bug")

    monkeypatch.setattr(cli, "_cmd_scenarios", bug)
    with pytest.raises(SystemError, match="a bug"):
        cli.main(["scenarios"])
