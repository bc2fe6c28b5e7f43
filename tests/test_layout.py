"""The package's layout: stages import only downwards, and no module imports itself in a cycle.

The stage order, lowest first (a module may import its own stage and any stage below it)::

    core        sunsim.core, sunsim._llvm, sunsim.backend   generic helpers, libLLVM and the variant
    config      typed TOML schemas and the programmed gimbal trajectory
    optics      lens model, glass, coatings, paraxial analysis, Mitsuba scene, tracer, renderer
    scene       sun simulator, gimbal, camera, telemetry; the Scene that joins scene, lens, sensor
    events      the IMX636 pixel model and operations on event streams
    io          HDF5, readers and exports, figures of files
    pipeline    scene → optics → events as one generator, irradiance sources by name, the writer
    benchmarks  the sun-sensing methods and their metrics
    analysis    statistics of one sequence
    validation  comparisons, the paper's targets, the report
    experiments sweeps, calibration, the v2e-style comparison (they drive the pipeline)
    cli         the command line
    api         ``sunsim/__init__.py``: the scripting API re-exports (lazily) from every stage;
                ``sunsim/__main__.py`` (``python -m sunsim``)

The lens model sits below the scene because a Scene holds its lens; the renderer receives a
Scene object and imports nothing of the scene stage. Imports inside ``if TYPE_CHECKING:`` are
annotations only and are not counted.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sunsim"

STAGES = ("core", "config", "optics", "scene", "events", "io", "pipeline", "benchmarks", "analysis", "validation",
          "experiments", "cli", "api")
SPECIAL = {"sunsim": "api", "sunsim.__main__": "api", "sunsim._llvm": "core", "sunsim.backend": "core"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def stage_of(module: str) -> str:
    """The stage of a module name (KeyError for a module no stage claims)."""
    if module in SPECIAL:
        return SPECIAL[module]
    top = module.split(".")[1]
    if top not in STAGES:
        raise KeyError(f"{module}: no stage for 'sunsim.{top}' — add it to STAGES in this test and to the README's Layout")
    return top


def _runtime_nodes(tree: ast.AST):
    """Import nodes outside ``if TYPE_CHECKING:`` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def import_graph() -> dict[str, set[str]]:
    """module → the sunsim modules it imports at run time (function-level imports included)."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
        for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    up = package.split(".")
                    up = up[: len(up) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            for t in targets:
                if not t.startswith("sunsim"):
                    continue
                while t not in mods and "." in t:
                    t = t.rsplit(".", 1)[0]
                if t != mod:
                    graph[mod].add(t)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_every_module_has_a_stage():
    for mod in _modules():
        stage_of(mod)


def test_no_upward_imports():
    rank = {s: i for i, s in enumerate(STAGES)}
    upward = [f"{a} ({stage_of(a)}) imports {b} ({stage_of(b)})"
              for a, bs in import_graph().items() for b in sorted(bs) if rank[stage_of(b)] > rank[stage_of(a)]]
    assert not upward, "lower stages import higher ones:\n" + "\n".join(upward)


def test_no_import_cycles():
    cycles = _cycles(import_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" ↔ ".join(c) for c in cycles)


def test_the_checks_can_fail():
    """The walker sees an upward import and a cycle when there is one."""
    graph = {"sunsim.core.a": {"sunsim.cli.b"}, "sunsim.cli.b": {"sunsim.core.a"}}
    assert _cycles(graph) == [["sunsim.cli.b", "sunsim.core.a"]]
    with pytest.raises(KeyError):
        stage_of("sunsim.nowhere.x")
    tree = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import sunsim.cli\nimport sunsim.core\n")
    assert [ast.unparse(n) for n in _runtime_nodes(tree) if "sunsim" in ast.unparse(n)] == ["import sunsim.core"]
