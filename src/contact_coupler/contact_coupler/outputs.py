"""A run of a scenario and its outputs: ``run_and_report`` runs it (in-process, or through the
graph's transport), prints its progress and statistics and writes to the output directory:

- ``stats.json``: the EN 50318 statistics (the keys of ``core.stats.STAT_KEYS``, null when not
  computed), ``run`` (the facade's run information: sim_s, wall_s, rtf, steps, ...),
  ``scenario`` (its name) and ``failure`` (null, or why the run stopped early); with several
  pantographs the statistics at the top level are the leading pantograph's, and
  ``pantographs`` lists every pantograph's ``distance_m``, ``model`` and statistics over its
  own passage of the window (the first entry is the leading one, the same numbers);
- ``timeseries.csv``: one row per sample (steps + 1 rows), columns ``TIMESERIES_COLUMNS`` and,
  with a vehicle, ``VEHICLE_COLUMNS``; the filtered force is the EN 50318 low-pass
  (``evaluation.cutoff_hz``) of the whole record. With several pantographs these columns are
  the leading pantograph's (and its car's), followed by the same columns but ``t_s`` for each
  pantograph behind it, suffixed with its number (``x_m_2``, ``contact_force_N_2``, ...);
- ``contact_force.png``: raw and filtered force against position, the evaluation window
  shaded, Fm and Fm +- 3 sigma drawn over it;
- ``scenario.yaml``: the scenario text as loaded, the overrides in its comment header.

A run that stops early (divergence, Ctrl-C, SIGTERM) still writes everything computed until
then. ``railcat run`` (``cli``), the graph's coupler node and each point of a sweep report
through here, so that all of them write the same files.
"""

from __future__ import annotations

import json
import math
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from . import interrupts
from .core.stats import STAT_KEYS, lowpass
from .errors import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, print_error
from .live import finish, written_paths
from .reports.validation import acceptance_ranges, in_range
from .simulation import evaluation_window, run, speed_ratio

TIMESERIES_COLUMNS = ("t_s", "x_m", "contact_force_N", "contact_force_filtered_N",
                      "pan_head_z_m", "contact_wire_z_m")
# added when the scenario has a vehicle (wheel-rail force per wheel on the modelled rail)
VEHICLE_COLUMNS = ("car_body_z_m", "car_body_pitch_rad", "roof_z_m",
                   "wheel_rail_force_1_N", "wheel_rail_force_2_N", "wheel_rail_force_3_N",
                   "wheel_rail_force_4_N")
STATS_FILE, TIMESERIES_FILE, PLOT_FILE, SCENARIO_FILE = (
    "stats.json", "timeseries.csv", "contact_force.png", "scenario.yaml")

# Table labels; the unit comes from the key's suffix (mean_N, contact_loss_pct, ..._mm).
_STAT_LABELS = {
    "mean_N": "mean Fm",
    "std_N": "standard deviation sigma",
    "std_0_5Hz_N": "sigma 0-5 Hz",
    "std_5_20Hz_N": "sigma 5-20 Hz",
    "stat_max_N": "statistical max Fm + 3 sigma",
    "stat_min_N": "statistical min Fm - 3 sigma",
    "max_N": "actual max",
    "min_N": "actual min",
    "contact_loss_pct": "contact loss",
    "uplift_at_support_mm": "max uplift at a support",
}
_UNITS = {"N": "N", "pct": "%", "mm": "mm"}
_BAR_WIDTH = 30


def run_and_report(s, out: Path, overrides: list[str], quiet: bool = False, link=None,
                   observers=(), banner: str = "") -> int:
    """Run scenario ``s`` (in-process, or through ``link``), print its progress and statistics,
    write the outputs to ``out``; the exit status. Shared by ``railcat run`` and the graph's
    coupler node, so that both report alike."""
    print(f"railcat run {s.name}: {s.description}")
    print(f"  scenario file    {s.source_path}")
    if overrides:
        print(f"  overrides        {' '.join(overrides)}")
    print(f"  speed            {s.simulation.speed_kmh:g} km/h ({s.speed:.2f} m/s)")
    print(f"  speed ratio v/c  {speed_ratio(s):.3f} (contact-wire wave speed "
          f"{s.catenary.wave_speed:.1f} m/s)")
    if banner:
        print(banner)
    print(f"  output           {out}", flush=True)

    sim = s.simulation
    progress = _Progress(sys.stderr, (sim.end_position - sim.start_position) / s.speed,
                         enabled=not quiet)
    progress(0.0)
    result = run(s, progress=progress, observers=observers, link=link)
    progress.finish(result.run)

    try:
        try:
            written = write_outputs(out, result, overrides)
        finally:
            # the observers' process closes the recording meanwhile (``observers_from_args``)
            with interrupts.held():
                finish(observers)
    except OSError as e:
        print_error(f"cannot write the outputs to {out}: {e}")
        return EXIT_FAILED
    _print_statistics(result, bool(overrides))
    print("wrote " + ", ".join(str(p) for p in [*written, *written_paths(observers)]),
          flush=True)
    for line in _open_commands(observers):
        print(line)
    for warning in result.warnings:
        print(f"railcat: WARNING: {warning}", file=sys.stderr)
    if result.failure is None:
        return EXIT_OK
    print(f"railcat: run failed: {result.failure} (outputs hold the {result.run['sim_s']:.4f} s "
          "computed)", file=sys.stderr)
    # The facade reports a Ctrl-C as a failure worded "interrupted ..." rather than raising.
    return EXIT_INTERRUPTED if result.failure.startswith("interrupted") else EXIT_FAILED


class _Progress:
    """Progress of a run on ``stream``: a ``\\r``-updated bar on a terminal, else nothing; and
    a final summary line either way (unless disabled)."""

    def __init__(self, stream, planned_sim_s: float, enabled: bool) -> None:
        self.stream, self.planned_sim_s, self.enabled = stream, planned_sim_s, enabled
        self.live = enabled and stream.isatty()
        self.wall0 = time.perf_counter()
        self.shown = 0  # length of the line on screen

    def __call__(self, fraction: float) -> None:
        if not self.live:
            return
        elapsed = time.perf_counter() - self.wall0
        eta = _clock(elapsed * (1.0 - fraction) / fraction) if fraction > 0 else "--:--"
        filled = round(_BAR_WIDTH * fraction)
        line = (f"[{'#' * filled}{'.' * (_BAR_WIDTH - filled)}] {100 * fraction:3.0f}%  "
                f"t = {fraction * self.planned_sim_s:.3f} / {self.planned_sim_s:.3f} s  "
                f"ETA {eta}")
        self.stream.write("\r" + line.ljust(self.shown))
        self.stream.flush()
        self.shown = len(line)

    def finish(self, run_info: dict) -> None:
        if not self.enabled:
            return
        if self.live:
            self.stream.write("\r" + " " * self.shown + "\r")
        r = run_info
        self.stream.write(
            f"simulated {r['sim_s']:.3f} s in {r['wall_s']:.1f} s: {r['steps']} steps, "
            f"{r['ms_per_step']:.2f} ms/step, real-time factor {r['rtf']:.3f}, "
            f"{r['iterations_mean']:.2f} coupling iterations/step\n")
        if "pantograph_answers" in r:  # an external pantograph node: what was accepted
            self.stream.write(
                f"pantograph node {r['pantograph_name'] or '(unnamed)'} (answers "
                f"{r['pantograph_answers']}): coupling mismatch accepted largest "
                f"{r['coupling_residual_max_m']:.2e} m, mean {r['coupling_residual_mean_m']:.2e}"
                f" m; head against z0 + c fc largest {r['pantograph_head_mismatch_max_m']:.2e} "
                f"m, mean {r['pantograph_head_mismatch_mean_m']:.2e} m\n")
        self.stream.flush()


def _clock(seconds: float) -> str:
    minutes, sec = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}:{minutes:02d}:{sec:02d}" if hours else f"{minutes:02d}:{sec:02d}"


def _print_statistics(result, overridden: bool = False) -> None:
    """The statistics; for an EN 50318:2002 reference scenario each beside its acceptance
    range, inside or outside (as VALIDATION.md shows them)."""
    s = result.scenario
    x0, x1 = evaluation_window(s)
    ranges = acceptance_ranges(s.name)
    print(f"contact force statistics, {_spans(s)} ({x0:g}-{x1:g} m), low-pass "
          f"{s.evaluation.cutoff_hz:g} Hz" + (
              ", beside the EN 50318:2002 acceptance ranges" + (
                  " (of the reference case: this run has overrides)" if overridden else "")
              if ranges else "") + ":")
    if len(result.pantographs) > 1:
        _print_train_statistics(result)
        return
    if result.stats is None:
        print(f"  no statistics: the run stopped at x = {result.x[-1]:.2f} m, before the end "
              f"of the evaluation window; {STATS_FILE} holds null")
        return
    width = max(len(_STAT_LABELS.get(k, k)) for k in STAT_KEYS)
    n_inside = 0
    for key in STAT_KEYS:
        value, unit = result.stats[key], _UNITS.get(key.rsplit("_", 1)[-1], "")
        shown = "n/a" if value is None else f"{value:10.2f} {unit}"
        line = f"  {_STAT_LABELS.get(key, key):<{width}}  {shown}"
        if ranges and key in ranges:
            lo, hi = ranges[key]
            ok = in_range(value, ranges[key])
            n_inside += ok
            line = f"{line:<{width + 20}}  range {lo:g} - {hi:g}  {'inside' if ok else 'OUTSIDE'}"
        print(line)
    if ranges:
        print(f"  {n_inside} of {len(ranges)} statistics inside their EN 50318:2002 ranges")


def _print_train_statistics(result) -> None:
    """The statistics of several pantographs side by side, each over its own passage."""
    pans = result.pantographs
    labels = {k: f"{_STAT_LABELS.get(k, k)} [{_UNITS.get(k.rsplit('_', 1)[-1], '')}]"
              for k in STAT_KEYS}
    width = max(len(label) for label in labels.values())
    print(f"  {'pantograph':<{width}}  " + "".join(
        f"{f'{i + 1} at {p.distance:g} m':>14}" for i, p in enumerate(pans)))
    for key in STAT_KEYS:
        cells = []
        for p in pans:
            value = None if p.stats is None else p.stats[key]
            cells.append(f"{'n/a' if value is None else f'{value:.2f}':>14}")
        print(f"  {labels[key]:<{width}}  " + "".join(cells))
    missing = [str(i + 1) for i, p in enumerate(pans) if p.stats is None]
    if missing:
        print(f"  n/a: the run stopped before pantograph {', '.join(missing)} had passed the "
              "window")


def _open_commands(observers) -> list[str]:
    """The commands that open what the observers wrote: the recording and the .rrd."""
    lines = []
    for path in written_paths(observers):
        if path.suffix == ".rrd":
            lines.append(f"open the 3D view:  rerun {path}")
        elif path.is_dir() or path.suffix == ".mcap":
            lines.append(f"replay the recording on ROS 2 (and in Rerun):  "
                         f"railcat replay {path} --rerun spawn")
    return lines


def _spans(s) -> str:
    first, last = s.evaluation.first_span, s.evaluation.last_span
    return f"span {first}" if first == last else f"spans {first}-{last}"


def _filtered(result, contact_force) -> np.ndarray:
    s = result.scenario
    try:
        return lowpass(contact_force, 1.0 / s.simulation.time_step, s.evaluation.cutoff_hz)
    except ValueError:
        # The zero-phase filter needs a record longer than its edge padding (a few dozen
        # samples); only a run that stopped in its first steps is that short. The cut-off
        # itself is valid: the scenario checks give at least ten samples per period.
        return np.full(contact_force.shape, np.nan)


def _stats_doc(stats) -> dict:
    stats = stats or {}
    return {key: _json_number(stats.get(key)) for key in STAT_KEYS}


def write_outputs(out: Path, result, overrides: list[str]) -> list[Path]:
    """Write the four recording files of ``result`` to ``out``; return their paths."""
    s = result.scenario
    pans = result.pantographs
    filtered = [_filtered(result, p.contact_force) for p in pans]
    doc = {"scenario": s.name, "failure": result.failure, **_stats_doc(result.stats),
           "run": {key: _json_number(value) for key, value in result.run.items()}}
    if len(pans) > 1:
        doc["pantographs"] = [{"distance_m": p.distance, "model": p.model,
                               **_stats_doc(p.stats)} for p in pans]
    paths = [out / name for name in (STATS_FILE, TIMESERIES_FILE, PLOT_FILE, SCENARIO_FILE)]
    paths[0].write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")

    columns, names = [result.t], [TIMESERIES_COLUMNS[0]]
    for i, (p, f) in enumerate(zip(pans, filtered)):
        suffix = f"_{i + 1}" if i else ""
        columns += [p.x, p.contact_force, f, p.z_head, p.z_wire]
        names += [c + suffix for c in TIMESERIES_COLUMNS[1:]]
        if p.vehicle is not None:
            v = p.vehicle
            columns += [v["car_body_z"], v["car_body_pitch"], v["roof_z"],
                        v["wheel_rail_forces"]]
            names += [c + suffix for c in VEHICLE_COLUMNS]
    np.savetxt(paths[1], np.column_stack(columns), fmt="%.10g", delimiter=",",
               header=",".join(names), comments="")

    _plot(paths[2], result, filtered)
    paths[3].write_text(scenario_record(s, out, overrides), encoding="utf-8")
    return paths


def _json_number(value):
    """A JSON-safe number: numpy scalars as Python numbers, NaN and infinities as null."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _plot(path: Path, result, filtered) -> None:
    # Figure without pyplot: the Agg canvas, no GUI backend and no global figure state.
    # (Imported here: matplotlib takes a while, and only writing the outputs needs it.)
    from matplotlib.figure import Figure

    s = result.scenario
    x0, x1 = evaluation_window(s)
    fig = Figure(figsize=(10.0, 4.5), layout="constrained")
    ax = fig.subplots()
    ax.axvspan(x0, x1, color="0.92", label=f"evaluation window ({_spans(s)})")
    several = len(result.pantographs) > 1
    for i, (p, f) in enumerate(zip(result.pantographs, filtered)):
        which = ("" if not several else " (leading)" if not i else
                 f", pantograph {i + 1} ({p.distance:g} m behind)")
        ax.plot(p.x, p.contact_force, color="0.6" if not i else "0.8", lw=0.6,
                label="raw" + which)
        ax.plot(p.x, f, color=f"C{0 if not i else i + 3}", lw=1.2,
                label=f"low-pass {s.evaluation.cutoff_hz:g} Hz" + which)
    for i, p in enumerate(result.pantographs):  # each one's over its own passage
        st = p.stats
        if st is None:
            continue
        which = "" if not several else f" ({i + 1})"
        ax.hlines(st["mean_N"], x0, x1, colors="C1" if not i else f"C{i + 3}",
                  label=f"Fm{which} = {st['mean_N']:.1f} N")
        ax.hlines((st["stat_min_N"], st["stat_max_N"]), x0, x1,
                  colors="C3" if not i else f"C{i + 3}", linestyles="--" if not i else ":",
                  label=f"Fm ± 3σ{which} = {st['stat_min_N']:.1f} / {st['stat_max_N']:.1f} N")
    title = f"{s.name}: contact force at {s.simulation.speed_kmh:g} km/h"
    if result.failure is not None:
        title += f" (run stopped early at x = {result.x[-1]:.2f} m)"
    ax.set(title=title, xlabel="pantograph position x [m]", ylabel="contact force [N]",
           xlim=(s.simulation.start_position - s.train_length,
                 s.simulation.end_position + (s.train_length if several else 0.0)))
    # the run-in onto the anchored end of the line can spike far above the rest; scale to
    # the bulk of the record so the evaluation window stays readable (the CSV has it all)
    finite = result.contact_force[np.isfinite(result.contact_force)]
    if finite.size:
        lo, hi = np.percentile(finite, [0.2, 99.8])
        pad = 0.15 * (hi - lo) + 1.0
        ax.set_ylim(min(0.0, lo - pad), hi + pad)
    ax.legend(loc="upper right", fontsize="small")
    fig.savefig(path, dpi=120)


def scenario_record(s, out: Path, overrides: list[str]) -> str:
    command = ["railcat", "run", str(out / SCENARIO_FILE)]
    for item in overrides:
        command += ["--set", item]
    lines = [f"# railcat run of scenario {s.name!r}: the scenario text as loaded from",
             f"#   {s.source_path}"]
    if overrides:
        lines.append("# with these overrides applied on top of it (not written into the text):")
        lines += [f"#   --set {item}" for item in overrides]
    else:
        lines.append("# with no overrides.")
    lines += [f"# Reproduce: {shlex.join(command)}", ""]
    return "\n".join(lines) + s.text
