"""VALIDATION.md, "External pantograph": the example node of the open pantograph interface
(``vehicle_track_sim.active_pantograph_node``) against the built-in pantograph.

Every run is a ``railcat run`` process; the external ones are ``--graph --pantograph external``
with the example node started beside them on a domain of their own (``run_external``). Two
checks:

- the example with its controller off is the built-in pantograph: ``seed-300`` (the vehicle and
  track, so the roof's motion goes out and the roof force comes back every step), in-process
  against external, every cell of timeseries.csv and every statistic; acceptance 1e-9 relative;
  and once per step (``answers: once``) on ``en50318-2002-300`` (fixed roof), whose numbers
  differ where a step would have needed the Newton fallback;
- the controller on (``ros_ws/params/active_pantograph.yaml``'s settings, not tuned) on
  ``en50318-2002-300``: its EN 50318 statistics beside the built-in pantograph's, and a figure
  (``docs/validation/active_pantograph.png``).

Full: the whole lines; quick: the first two spans of seed-300 and six spans of the EN line.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

REPO = next((p for p in Path(__file__).resolve().parents if (p / "Makefile").exists()),
            Path.cwd())
EXAMPLE_PARAMS = REPO / "ros_ws" / "params" / "active_pantograph.yaml"
SEED = "seed-300"
EN = "en50318-2002-300"
QUICK = {SEED: ["simulation.end_position=96.0", "evaluation.first_span=2",
                "evaluation.last_span=2"],
         EN: ["catenary.n_spans=6", "simulation.end_position=360.0", "evaluation.first_span=3",
              "evaluation.last_span=4"]}
STAT_KEYS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N",
             "contact_loss_pct", "uplift_at_support_mm")
LABELS = dict(mean_N="F_m [N]", std_N="σ [N]", stat_max_N="F_m + 3σ [N]",
              stat_min_N="F_m - 3σ [N]", max_N="max [N]", min_N="min [N]",
              contact_loss_pct="contact loss [%]", uplift_at_support_mm="uplift [mm]")


def example_settings() -> dict:
    """The example node's parameters as its YAML file gives them."""
    doc = yaml.safe_load(EXAMPLE_PARAMS.read_text(encoding="utf-8"))
    return dict(doc["active_pantograph"]["ros__parameters"])


def _sets(overrides) -> list[str]:
    return [w for o in overrides for w in ("--set", o)]


def _env() -> dict:
    return dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")


def run_builtin(scenario: str, overrides, out: Path, graph: bool = False
                ) -> subprocess.CompletedProcess:
    """``railcat run`` with the built-in pantograph, in-process or as the graph."""
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", scenario, *_sets(overrides),
           "--quiet", "--out", str(out), *(["--graph"] if graph else [])]
    r = subprocess.run(cmd, capture_output=True, text=True, env=_env())
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    return r


def run_external(scenario: str, overrides, out: Path, **params) -> subprocess.CompletedProcess:
    """``railcat run --graph --pantograph external`` with the example node; ``params``
    override the node's YAML settings (e.g. control=False)."""
    from ..graph.launcher import _claim_domain  # here: the launcher loads rclpy
    domain, lock = _claim_domain(None)
    lock.close()  # the run claims it again; the node must know it beforehand
    env = dict(_env(), ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    words = ["--params-file", str(EXAMPLE_PARAMS), "-p", f"scenario:={scenario}"]
    if overrides:
        words += ["-p", "overrides:=[" + ",".join(overrides) + "]"]
    for k, v in params.items():
        words += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
    node = subprocess.Popen([sys.executable, "-m", "vehicle_track_sim.active_pantograph_node",
                             "--ros-args", *words], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    cmd = [sys.executable, "-m", "contact_coupler.cli", "run", scenario, *_sets(overrides),
           "--graph", "--pantograph", "external", "--ros-domain", str(domain),
           "--ros-discovery", "LOCALHOST", "--quiet", "--out", str(out)]
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, env=env)
        node.wait(timeout=30)
    finally:
        if node.poll() is None:
            node.kill()
        _, node_err = node.communicate()
    if r.returncode != 0 or node.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}; "
                           f"the node ({node.returncode}): {node_err.strip()}")
    return r


def _table(path: Path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _compare(a: Path, b: Path) -> dict:
    (ha, ra), (hb, rb) = _table(a / "timeseries.csv"), _table(b / "timeseries.csv")
    sa = json.loads((a / "stats.json").read_text())
    sb = json.loads((b / "stats.json").read_text())
    same_shape = ha == hb and ra.shape == rb.shape
    rel = (float(np.max(np.abs(ra - rb) / np.maximum(np.abs(ra), 1e-300)))
           if same_shape else float("inf"))
    return dict(header_equal=ha == hb, rows=(len(ra), len(rb)), cells=ra.size,
                differing_cells=int(np.count_nonzero(ra != rb)) if same_shape else ra.size,
                max_rel=rel,
                differing_stats=[k for k in STAT_KEYS if sa[k] != sb[k]],
                stats=(sa, sb))


def measure(quick: bool) -> dict:
    seed = QUICK[SEED] if quick else []
    en = QUICK[EN] if quick else []
    with tempfile.TemporaryDirectory(prefix="railcat-external-check-") as tmp:
        t = Path(tmp)
        run_builtin(SEED, seed, t / "seed-in")
        run_external(SEED, seed, t / "seed-off", control=False)
        run_builtin(EN, en, t / "en-in")
        run_external(EN, en, t / "en-once", control=False, answers="once")
        run_external(EN, en, t / "en-on")
        off = _compare(t / "seed-in", t / "seed-off")
        once = _compare(t / "en-in", t / "en-once")
        on = _compare(t / "en-in", t / "en-on")
        _, a = _table(t / "en-in" / "timeseries.csv")
        h, b = _table(t / "en-on" / "timeseries.csv")
        col = h.index("contact_force_filtered_N")
        curves = dict(x=a[:, 1], built_in=a[:, col], controlled=b[:, col])
        runs = {k: json.loads((t / k / "stats.json").read_text())["run"]
                for k in ("en-once", "en-on")}
    return dict(quick=quick, off=off, once=once, on=on, curves=curves, runs=runs,
                settings=example_settings())


def _figure(curves: dict, path: Path, window) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 3.2))
    ax.plot(curves["x"], curves["built_in"], lw=0.8, label="built-in pantograph")
    ax.plot(curves["x"], curves["controlled"], lw=0.8, label="example node, controller on")
    ax.axvspan(*window, color="0.9", zorder=0, label="evaluation window")
    ax.set_xlabel("position of the pantograph [m]")
    ax.set_ylabel("contact force, 20 Hz [N]")
    ax.set_title(f"{EN}: built-in and actively controlled pantograph")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def section(quick: bool, img: Path | None = None) -> list[str]:
    r = measure(quick)
    if img is not None:
        from ..scenario import load_scenario, parse_overrides
        from ..simulation import evaluation_window
        s = load_scenario(EN, parse_overrides(QUICK[EN] if quick else []))
        _figure(r["curves"], img / "active_pantograph.png", evaluation_window(s))
    off, once, on = r["off"], r["once"], r["on"]
    same = (off["header_equal"] and off["rows"][0] == off["rows"][1]
            and off["max_rel"] <= 1e-9 and not off["differing_stats"])
    p = r["settings"]
    sa, sb = on["stats"]
    stretch = "(quick: shortened lines)" if quick else "over their whole lines"
    L = ["## External pantograph (the open pantograph interface)", "",
         "The example node `vehicle_track_sim/active_pantograph_node.py` "
         "(docs/pantograph-interface.md) in `railcat run --graph --pantograph external`, "
         f"against the built-in pantograph in-process, {stretch}.", "",
         f"Controller off, `{SEED}` (vehicle and track: the roof's motion goes out to the node "
         "and its roof force comes back every step). Acceptance: the built-in run's time "
         "series to 1e-9 relative.", "",
         f"- timeseries.csv: {off['rows'][0]} and {off['rows'][1]} rows; "
         f"{off['differing_cells']} of {off['cells']} cells differ; largest relative "
         f"difference {off['max_rel']:.1e}",
         f"- statistics: {len(STAT_KEYS) - len(off['differing_stats'])} of {len(STAT_KEYS)} "
         "equal",
         f"- verdict: {'the built-in numbers (met)' if same else '**NOT the built-in numbers**'}",
         "",
         f"Controller off, answering once per step (`answers: once`), `{EN}` (fixed roof): "
         f"{once['differing_cells']} of {once['cells']} cells differ from the built-in run "
         f"(largest relative difference {once['max_rel']:.1e}); accepted coupling mismatch "
         f"largest {r['runs']['en-once']['coupling_residual_max_m']:.1e} m, mean "
         f"{r['runs']['en-once']['coupling_residual_mean_m']:.1e} m ("
         + ("the same numbers: every step of this case closes in its impedance trial, which "
            "is all that once per step allows" if once["differing_cells"] == 0 else
            "the steps that the built-in run closed with the Newton fallback differ")
         + ").", "",
         f"Controller on, `{EN}`: gain {p['gain']:g}, bound ±{p['limit_N']:g} N, low-pass "
         f"{p['filter_hz']:g} Hz, on mass {p['actuator_mass']} "
         f"({'the head' if p['actuator_mass'] == 0 else 'a frame mass'}), aiming at "
         + ("the static contact force" if not p["reference_N"] else f"{p['reference_N']:g} N")
         + " (ros_ws/params/active_pantograph.yaml; a first choice, not tuned to this table):",
         "",
         "| statistic | built-in | controlled | change |", "|---|---:|---:|---:|"]
    for k in STAT_KEYS:
        L.append(f"| {LABELS[k]} | {sa[k]:.2f} | {sb[k]:.2f} | {sb[k] - sa[k]:+.2f} |")
    L += ["", f"σ changes by {(sb['std_N'] / sa['std_N'] - 1) * 100:+.1f} %.",
          "", "![contact force, built-in and controlled](docs/validation/active_pantograph.png)",
          ""]
    return L


def main(argv: list[str] | None = None) -> int:
    import argparse
    a = argparse.ArgumentParser(prog="python -m contact_coupler.reports.external_check")
    a.add_argument("--quick", action="store_true")
    args = a.parse_args(argv)
    print("\n".join(section(args.quick)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
