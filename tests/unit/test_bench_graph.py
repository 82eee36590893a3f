"""The graph section of BENCHMARKS.md from measured-looking numbers (the measurement itself runs
in `railcat bench`)."""

from contact_coupler.reports import bench_graph


def _run(wall, ms, graph=None):
    r = dict(wall_s=wall, ms_per_step=ms, steps=11520, sim_s=5.76, cpu_s=wall * 1.5)
    if graph is not None:
        r["graph"] = dict(exchanges_per_step=graph, ms_per_exchange=2.1, steps=11520,
                          exchange_wall_s=11.52 * 2.0, coupler_publish_s=11.52 * 0.5,
                          partner_times=dict(
                              catenary=dict(compute_s=11.52 * 1.5, peer_wait_s=11.52 * 0.5,
                                            publish_s=11.52 * 0.1),
                              vehicle_track=dict(compute_s=11.52 * 0.2, peer_wait_s=0.0,
                                                 publish_s=11.52 * 0.1)))
    return r


def _profile(label, rtt):
    return dict(label=label, n=2000, rtt_ms=rtt, rtt_mean_ms=rtt + 0.01, rtt_p90_ms=rtt * 2,
                send_ms=0.04, take_ms=0.02, cpu_ms=0.2)


def _result(graph_walls, graph_ms=4.2):
    return dict(scenario="seed-300", quick=False, cores=2, load=[0.3, 0.9],
                runs=dict(inprocess=[_run(40.0, 3.4), _run(42.0, 3.5), _run(41.0, 3.45)],
                          graph=[_run(w, graph_ms, 1.0) for w in graph_walls]),
                profiles=[_profile("default", 0.2), _profile("spin", 0.15)])


def test_the_section_states_the_ratio_the_overhead_and_where_it_goes():
    text = "\n".join(bench_graph.render(_result([50.0, 52.0, 51.0])))
    assert text.startswith("## The ROS 2 graph against the in-process run")
    assert "graph / in-process wall time: **1.24**" in text  # 51 / 41
    assert "target <= 1.5: met" in text
    assert "exchanges per step: 1.000" in text
    # 4.2 - 3.4, 4.2 - 3.5, 4.2 - 3.45: median 0.75
    assert "pair 0.800, 0.700, 0.750): **0.750 ms**; target <= 0.3 ms: **not met**" in text
    assert "| in-process | 41.0 (40.0-42.0) | 1.50 | 3.45 |" in text
    # the catenary's calls less its wait; the rest is 4.2 - (0.2 + 1.0 + 0.5 + 0.1 + 0.1 +
    # (4.2 - 0.5 - 2.0))
    assert "taken out) | 1.000 |" in text
    assert "waiting for a free core | 0.600 |" in text
    assert "| spin | 0.150 | 0.300 | 0.040 | 0.020 | 0.200 |" in text
    assert "the fastest median round trip in this invocation: spin" in text
    assert "0.90 after: the cores were otherwise idle)" in text  # a load of 0.3, 0.9


def test_a_slow_graph_is_reported_as_not_meeting_the_targets():
    text = "\n".join(bench_graph.render(_result([70.0, 72.0, 71.0])))
    assert "**1.73**" in text and "**not met**" in text


def test_a_small_overhead_meets_its_target():
    text = "\n".join(bench_graph.render(_result([50.0, 52.0, 51.0], graph_ms=3.7)))
    assert "**0.250 ms**; target <= 0.3 ms: met" in text


def test_no_verdict_when_other_work_shared_the_cores():
    result = _result([50.0, 52.0, 51.0], graph_ms=3.7)
    result["load"] = [12.8, 10.6]
    text = "\n".join(bench_graph.render(result))
    assert "met" not in text.replace("not judged", "")
    assert text.count("**not judged**: load above the 2 cores") == 2
