"""The recorder's message templates, rates and paths; the benchmark section's rendering."""

import numpy as np
import pytest

from contact_coupler.recording import (ARRAY, MARKER, POINTS, RecordingError, _prepare_target,
                                       _typestore, array_template, stride, templates)
from contact_coupler.reports.bench_recording import render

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


def _fake(overhead, met):
    med = {"wall_s": 10.0, "cpu_s": 9.5, "ms_per_step": 3.0, "steps": 100}
    return {"scenario": "seed-300", "end_position_m": 48.0, "quick": True, "runs": 3,
            "steps": 100, "wall_off_s": [10.0, 10.1, 9.9], "wall_on_s": [11.0, 11.2, 10.9],
            "median_off": med, "median_on": {**med, "wall_s": 11.0, "recording_mb": 5.5,
                                             "rrd_mb": 1.25},
            "overhead_pct": overhead, "target_pct": 20.0, "met": met, "cpu_overhead_pct": 4.0,
            "load_before": 0.5, "load_after": 1.5}


def test_render_writes_the_section_with_the_numbers_and_the_verdict():
    lines = render(_fake(10.0, True))
    text = "\n".join(lines)
    assert lines[0] == "## Recording and viewer cost"
    assert "+10.0 %" in text and "at most +20 %: met" in text
    assert "| without | 10.00 | 9.50 | 3.00 |" in text and "+4.0 %" in text and "11.20" in text and "5.5 MiB" in text
    assert "**not met**" in "\n".join(render(_fake(25.0, False)))
    assert "0.50 / 1.50: above 1, other work shared the cores." in text
