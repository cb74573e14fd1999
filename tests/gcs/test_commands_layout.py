"""The command line is thin: argparse only in gcs/commands/ (and cli.py); relay apart from benchmarks."""

from __future__ import annotations

import ast

from tests.foundation.test_import_layers import ROOT, import_graph


def _reach(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        m = todo.pop()
        for n in graph.get(m, ()):
            if n in graph and n not in seen:
                seen.add(n)
                todo.append(n)
    return seen


def test_no_argparse_below_the_command_modules():
    users = []
    for path in (ROOT / "gcs").rglob("*.py"):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith("gcs/commands/") or rel == "gcs/cli.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module] if isinstance(node, ast.ImportFrom) else [])
            if "argparse" in names:
                users.append(rel)
    assert not users, f"argparse outside gcs/commands/: {users}"


def test_relay_command_reaches_no_benchmark_and_every_command_registers_itself():
    graph = import_graph()
    assert not {m for m in _reach(graph, "gcs.commands.relay") if m.startswith("gcs.bench")}
    from gcs.cli import COMMANDS

    assert all(callable(getattr(m, "register", None)) for m in COMMANDS)
