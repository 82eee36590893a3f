"""The recorder's message templates, rates and paths; the benchmark section's rendering."""

import numpy as np
import pytest

from contact_coupler.recording import (ARRAY, MARKER, POINTS, RecordingError, _prepare_target,
                                       _typestore, array_template, stride, templates)
from contact_coupler.reports.bench_recording import VARIANTS, render, summarise

TS = _typestore()


def test_point_cloud_and_marker_templates_decode_to_the_patched_points():
    xyz = np.random.default_rng(1).normal(size=(7, 3))
    cloud, marker = templates(TS, 7, "contact_wire", line_list=False)
    t_ns = 3_250_000_001
    pc = TS.deserialize_cdr(cloud.make(t_ns, xyz.astype(np.float32)), POINTS)
    assert (pc.header.stamp.sec, pc.header.stamp.nanosec) == (3, 250_000_001)
    assert pc.width == 7 and pc.row_step == 84 and [f.name for f in pc.fields] == list("xyz")
    np.testing.assert_array_equal(np.frombuffer(pc.data.tobytes(), np.float32).reshape(7, 3),
                                  xyz.astype(np.float32))
    m = TS.deserialize_cdr(marker.make(t_ns, xyz), MARKER)
    assert m.type == 4 and m.header.frame_id == "line" and m.header.stamp.nanosec == 250_000_001
    np.testing.assert_array_equal([(p.x, p.y, p.z) for p in m.points], xyz)
    _, dropper_marker = templates(TS, 4, "droppers", line_list=True)
    assert TS.deserialize_cdr(dropper_marker.make(0, xyz[:4]), MARKER).type == 5


def test_array_template_round_trips_the_values_and_keeps_its_label():
    t = array_template(TS, 4, "wheel_rail_force_N")
    msg = TS.deserialize_cdr(t.make(10, np.array([1.0, -2.0, 3.5, 4e5])), ARRAY)
    assert list(msg.data) == [1.0, -2.0, 3.5, 4e5]
    assert msg.layout.dim[0].label == "wheel_rail_force_N" and msg.layout.dim[0].size == 4


@pytest.mark.parametrize("hz, dt, expected", [(50.0, 2e-3, 10), (50.0, 5e-4, 40), (None, 1e-3, 1),
                                              (0, 1e-3, 1), (1e6, 1e-3, 1), (30.0, 2e-3, 17)])
def test_stride_rounds_the_rate_to_whole_steps(hz, dt, expected):
    assert stride(hz, dt) == expected


@pytest.mark.parametrize("hz", [-1.0, float("nan"), float("inf")])
def test_stride_refuses_a_bad_rate(hz):
    with pytest.raises(RecordingError, match="positive"):
        stride(hz, 1e-3)


def test_an_earlier_recording_is_replaced_anything_else_refused(tmp_path):
    old = tmp_path / "old"
    old.mkdir()
    (old / "metadata.yaml").write_text("x")
    (old / "old.mcap").write_text("x")
    _prepare_target(old)
    assert not old.exists()
    (tmp_path / "file").write_text("x")
    with pytest.raises(RecordingError, match="not a railcat recording"):
        _prepare_target(tmp_path / "file")


def _runs(walls: dict) -> dict:
    """Fake runs of each variant: variant index -> walls [s] (CPU = 0.9 wall)."""
    out = {}
    for i, ws in walls.items():
        observed = VARIANTS[i][2]
        out[i] = [{"wall_s": w, "cpu_s": 0.9 * w, "ms_per_step": 3.0, "steps": 100,
                   **({"recording_mb": 5.5, "rrd_mb": 1.25} if observed else {})} for w in ws]
    return out


# plain in-process, observed, observed inline, plain graph, observed graph
GOOD = {0: [10.0, 10.4, 9.6], 1: [10.8, 11.0, 10.5], 2: [13.0, 13.5, 12.9],
        3: [20.0, 21.0, 19.0], 4: [21.0, 22.0, 21.5]}


def test_the_summary_takes_each_observed_run_against_the_plain_run_of_its_kind():
    r = summarise(_runs(GOOD), True, (0.5, 1.5))
    rows = {(row["name"], row["observed"]): row for row in r["rows"]}
    assert rows[("in-process", True)]["overhead_pct"] == pytest.approx(8.0)  # 10.8 / 10.0
    assert rows[("in-process, observers inline", True)]["overhead_pct"] == pytest.approx(30.0)
    assert rows[("graph", True)]["overhead_pct"] == pytest.approx(7.5)  # 21.5 / 20.0
    assert rows[("graph", True)]["cpu_overhead_pct"] == pytest.approx(7.5)
    # the inline comparison is over the target, and does not count for the verdict
    assert r["met"] and not rows[("in-process, observers inline", True)]["met"]
    late_graph = summarise(_runs({**GOOD, 4: [23.0, 22.5, 22.1]}), True, (0.5, 1.5))
    assert not late_graph["met"]  # 22.5 / 20.0: +12.5 %


def test_render_writes_the_section_with_the_numbers_and_the_verdict():
    r = summarise(_runs(GOOD), True, (0.5, 1.5))
    lines = render(r)
    text = "\n".join(lines)
    assert lines[0] == "## Recording and viewer cost"
    assert "at most +10 % wall time, in-process and graph: met" in text
    assert "| in-process | 10.00 | 9.00 | 3.00 |  |  | 10.00, 10.40, 9.60 |" in text
    assert "| graph + recording + Rerun | 21.50 | 19.35 | 3.00 | +7.5 % | +7.5 % |" in text
    assert "| in-process, observers inline + recording + Rerun | 13.00 |" in text
    assert "+30.0 %" in text and "5.5 MiB" in text
    bad = summarise(_runs({**GOOD, 1: [12.0, 12.0, 12.0]}), True, (0.5, 1.5))
    assert "**not met**" in "\n".join(render(bad))
    assert "0.50 / 1.50: above 1, other work shared the cores." in text
