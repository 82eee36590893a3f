"""The extra sections of BENCHMARKS.md: each module has ``measure(quick) -> dict`` and
``render(result) -> list[str]`` (markdown lines); ``railcat bench`` runs them after its own
cases, one at a time, and each also runs alone with ``python -m <module> [--quick]``."""

from __future__ import annotations

import argparse
import importlib

MODULES = ("bench_graph", "bench_external", "bench_recording", "bench_sweep")


def load(name: str):
    return importlib.import_module(f"contact_coupler.reports.{name}")


def load_note(load) -> str:
    """What the 1-minute load averages before and after say of a section that runs one
    command at a time (that command counts 1)."""
    return (": above 1, other work shared the cores" if max(load) > 1.0 else
            ": the cores were otherwise idle")


def section_main(module, argv: list[str] | None = None) -> int:
    """The ``main`` of a section module: measure, print the section."""
    spec = getattr(module, "__spec__", None)  # run with -m, __name__ is "__main__"
    name = (spec.name if spec is not None else module.__name__).rsplit(".", 1)[-1]
    parser = argparse.ArgumentParser(prog=f"python -m contact_coupler.reports.{name}",
                                     description=module.__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a shorter, coarser version")
    args = parser.parse_args(argv)
    print("\n".join(module.render(module.measure(args.quick))))
    return 0
