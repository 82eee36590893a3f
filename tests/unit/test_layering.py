"""The application's modules import each other without a circle, and only ``railcat``'s
entry point imports ``cli``: what the run, the nodes and the sweeps share lives below it.

Every ``import`` counts, also one inside a function: moving an import into a function hides a
circle from Python, not from a reader."""

import ast
from pathlib import Path

import contact_coupler

ROOT = Path(contact_coupler.__file__).parent


def _modules() -> dict[str, Path]:
    mods = {}
    for f in ROOT.rglob("*.py"):
        parts = f.relative_to(ROOT.parent).with_suffix("").parts
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return mods


def _imports(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the project modules it imports anywhere in its text."""
    out = {}
    for name, f in mods.items():
        package = name if f.name == "__init__.py" else name.rsplit(".", 1)[0]
        found = set()
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = package
                for _ in range(max(node.level - 1, 0)):
                    base = base.rsplit(".", 1)[0]
                target = (base + ("." + node.module if node.module else "") if node.level
                          else node.module or "")
                found |= {t for t in (target, *(f"{target}.{a.name}" for a in node.names))
                          if t in mods}
            elif isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name in mods}
        out[name] = found - {name}
    return out


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_import_circle_among_the_modules():
    graph = _imports(_modules())
    assert "contact_coupler.outputs" in graph["contact_coupler.cli"]  # the scan does see
    assert _circles(graph) == []


def test_only_the_entry_point_imports_cli():
    graph = _imports(_modules())
    assert [m for m, targets in graph.items() if "contact_coupler.cli" in targets] == []


def test_a_circle_is_found():
    # the check itself: a circle through three modules, and one through a package
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _circles({"p": {"p.m"}, "p.m": {"p"}}) == [["p", "p.m"]]
