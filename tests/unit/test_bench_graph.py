"""The graph section of BENCHMARKS.md from measured-looking numbers (the measurement itself runs
in `railcat bench`)."""

from contact_coupler.reports import bench_graph


def _run(wall, ms, graph=None):
    r = dict(wall_s=wall, ms_per_step=ms, steps=11520, sim_s=5.76)
    if graph is not None:
        r["graph"] = dict(exchanges_per_step=graph, ms_per_exchange=2.1)
    return r


def _result(graph_walls):
    return dict(scenario="seed-300", quick=False, cores=2, load=[0.3, 0.9],
                runs=dict(inprocess=[_run(40.0, 3.4), _run(42.0, 3.5), _run(41.0, 3.45)],
                          graph=[_run(w, 4.2, 2.0) for w in graph_walls]))


def test_the_section_states_the_ratio_and_the_exchange_cost():
    text = "\n".join(bench_graph.render(_result([50.0, 52.0, 51.0])))
    assert text.startswith("## The ROS 2 graph against the in-process run")
    assert "graph / in-process wall time: **1.24**" in text  # 51 / 41
    assert "target <= 1.5: met" in text
    assert "exchanges per step: 2.000" in text
    assert "0.750 ms, i.e. 0.375 ms per exchange" in text  # (4.2 - 3.45) / 2


def test_a_slow_graph_is_reported_as_not_meeting_the_target():
    text = "\n".join(bench_graph.render(_result([70.0, 72.0, 71.0])))
    assert "**1.73**" in text and "**not met**" in text
