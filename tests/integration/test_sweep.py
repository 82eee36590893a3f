"""A small sweep of the short line: the same table on 1 and 2 local workers and on Dask,
resumed without rerunning, a diverging point reported and not fatal."""

import json
from pathlib import Path

from contact_coupler import cli
from contact_coupler.errors import EXIT_FAILED
from contact_coupler.sweep import comparable, read_table

SHORT_LINE = Path(__file__).resolve().parents[1] / "data" / "short-line.yaml"


def test_table_is_the_same_whatever_the_backend(tmp_path, capsys):
    study = tmp_path / "sweep.yaml"
    # the second zipped point asks for an impossible tolerance in one iteration: it diverges
    study.write_text(f"name: small\nbase: {SHORT_LINE}\n"
                     "set: {simulation.coupling.max_iterations: 1}\n"
                     "grid:\n  simulation.speed_kmh: [200.0, 250.0]\n"
                     "zip:\n  pantograph.dampings[1]: [90.0, 45.0]\n"
                     "  simulation.coupling.tolerance: [1.0e-8, 1.0e-30]\n", encoding="utf-8")
    tables = {}
    for name, extra in (("one", ["--workers", "1"]), ("two", ["--workers", "2"]),
                        ("dask", ["--workers", "2", "--backend", "dask"])):
        out = tmp_path / name
        assert cli.main(["sweep", str(study), "--out", str(out), *extra]) == EXIT_FAILED
        tables[name] = read_table(out / "results.csv")
        record = json.loads((out / "points" / "000" / "point.json").read_text())
        assert set(record["blas_threads"].values()) == {"1"}  # one BLAS thread per worker
        summary = capsys.readouterr().err
        assert "sweep: 4 points, 4 run, 0 already done, 2 not ok" in summary
        assert "point 1: failed: diverged" in summary
    one = tables["one"]
    assert comparable(one) == comparable(tables["two"]) == comparable(tables["dask"])
    assert [r["point"] for r in one] == [0, 1, 2, 3]
    assert [r["status"] for r in one] == ["ok", "failed", "ok", "failed"]
    assert one[0]["std_N"] > 0 and one[1]["std_N"] is None
    assert one[2]["pantograph.dampings[1]"] == 90.0 and one[2]["simulation.speed_kmh"] == 250.0
    point = tmp_path / "one" / "points" / "002"
    assert {"stats.json", "timeseries.csv", "point.json", "scenario.yaml"} <= {
        p.name for p in point.iterdir()}
    assert json.loads((point / "stats.json").read_text())["std_N"] == one[2]["std_N"]

    # resumed: nothing runs again, the table is unchanged
    assert cli.main(["sweep", str(study), "--out", str(tmp_path / "one")]) == EXIT_FAILED
    assert "4 points, 0 run, 4 already done" in capsys.readouterr().err
    assert comparable(read_table(tmp_path / "one" / "results.csv")) == comparable(one)
