"""The package layering, read from the source: who may import whom, and no import circles.

Every import counts, at module level or inside a function: an import moved
into a function to dodge a circle is still a circle.

* ``protocol`` (shared by both processes) imports none of the other packages;
* ``gcs`` never imports ``autopilot`` or ``sitl`` (the ground station talks to
  the vehicle only over MAVLink);
* ``autopilot`` never imports ``sitl`` or ``gcs`` (it would run on the drone);
* ``sitl`` reaches the autopilot only through its entry point
  (``autopilot.vehicle``) and the typed messages (``autopilot.messages``);
* no module imports itself through others.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("protocol", "gcs", "autopilot", "sitl", "missions")
SITL_MAY_IMPORT = {"autopilot.vehicle", "autopilot.messages"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The project modules a file imports (``from a.b import c`` is ``a.b.c`` when that is a module)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                     for a in node.names]
        else:
            continue
        out |= {n for n in names if n.split(".")[0] in PACKAGES}
    return out


def import_graph() -> dict[str, set[str]]:
    files = [p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py")]
    modules = {_module_name(p) for p in files}
    return {_module_name(p): _imports(p, modules) for p in files}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle, or None (depth-first search with colours)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            if n not in graph:
                continue
            if state.get(n) == 1:
                return stack[stack.index(n):] + [n]
            if n not in state and (found := visit(n)):
                return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


def _violations(graph, importer_pkg: str, allowed) -> list[str]:
    return sorted(f"{m} imports {n}" for m, deps in graph.items() if m.split(".")[0] == importer_pkg
                  for n in deps if not allowed(n))


def test_protocol_imports_only_itself():
    graph = import_graph()
    assert _violations(graph, "protocol", lambda n: n.split(".")[0] == "protocol") == []


def test_gcs_never_imports_the_vehicle():
    graph = import_graph()
    assert _violations(graph, "gcs", lambda n: n.split(".")[0] not in ("autopilot", "sitl")) == []


def test_autopilot_never_imports_the_simulator_or_the_ground_station():
    graph = import_graph()
    assert _violations(graph, "autopilot", lambda n: n.split(".")[0] not in ("sitl", "gcs")) == []


def test_sitl_reaches_the_autopilot_only_through_its_entry_point_and_messages():
    graph = import_graph()
    assert _violations(graph, "sitl", lambda n: n.split(".")[0] != "autopilot" or n in SITL_MAY_IMPORT) == []


def test_no_import_circles():
    assert _cycle(import_graph()) is None


def test_the_checks_see_a_circle_and_a_forbidden_import():
    """The graph walk itself: a planted circle and a planted edge are found."""
    graph = import_graph()
    assert graph["sitl.process"] >= {"autopilot.vehicle"}
    planted = {**graph, "protocol.geodesy": graph["protocol.geodesy"] | {"protocol.scenario"}}
    assert _cycle(planted) is not None
    planted = {**graph, "sitl.world": graph["sitl.world"] | {"autopilot.estimator"}}
    assert _violations(planted, "sitl", lambda n: n.split(".")[0] != "autopilot" or n in SITL_MAY_IMPORT) == [
        "sitl.world imports autopilot.estimator"]
