"""The layout rules of docs/architecture.md, checked on the source tree (issue 10).

Module-level imports only: an import inside a function is a deliberate lazy edge
(optional dependencies, numba compile on first use) and does not order module loading.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
MAX_LINES = 800


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted((SRC / "sgeval").rglob("*.py")):
        parts = path.relative_to(SRC).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


MODULES = _modules()


def _top_level_imports(path: Path) -> list[ast.ImportFrom | ast.Import]:
    tree = ast.parse(path.read_text())
    found: list[ast.ImportFrom | ast.Import] = []
    for node in tree.body:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue  # typing-only imports are not executed
        body = node.body if isinstance(node, ast.If | ast.Try) else [node]
        found += [n for n in body if isinstance(n, ast.Import | ast.ImportFrom)]
    return found


def _edges(module: str) -> set[str]:
    out = set()
    for node in _top_level_imports(MODULES[module]):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name in MODULES}
        elif node.module and node.module in MODULES:
            subs = {f"{node.module}.{a.name}" for a in node.names}
            named = subs & MODULES.keys()
            # "from pkg import sub" depends on the submodule; other names on the package
            out |= named if len(named) == len(subs) else named | {node.module}
    return out - {module}


def test_no_import_cycle() -> None:
    graph = {m: _edges(m) for m in MODULES}
    state: dict[str, int] = {}  # 1: on the path, 2: done
    cycles: list[list[str]] = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append([*path[path.index(n) :], n])
            elif n not in state:
                visit(n, [*path, n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, f"import cycles: {cycles[:3]}"


def test_nothing_below_the_cli_imports_it() -> None:
    offenders = [
        m
        for m in MODULES
        if not m.startswith("sgeval.cli")
        and any(e == "sgeval.cli" or e.startswith("sgeval.cli.") for e in _edges(m))
    ]
    lazy = []
    for m, path in MODULES.items():
        if m.startswith("sgeval.cli"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sgeval.cli"):
                lazy.append(m)
    assert not offenders and not lazy, f"modules importing the CLI: {offenders + lazy}"


def test_no_private_name_imported_from_another_package() -> None:
    bad = []
    for m, path in MODULES.items():
        package = m.rsplit(".", 1)[0] if path.name != "__init__.py" else m
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom) or not (node.module or "").startswith("sgeval"):
                continue
            own = node.module == package or node.module.startswith(package + ".")
            for a in node.names:
                if a.name.startswith("_") and not a.name.startswith("__"):
                    # allowed: a package's own _-prefixed helper modules
                    if own and f"{node.module}.{a.name}" in MODULES:
                        continue
                    bad.append(f"{m}: from {node.module} import {a.name}")
            parts = node.module.split(".")
            hidden = [i for i, p in enumerate(parts) if p.startswith("_")]
            # a _-prefixed module is private to the package that holds it (sgeval's own
            # _validation and _config serve the whole library)
            if hidden and not m.startswith(".".join(parts[: hidden[0]])):
                bad.append(f"{m}: from {node.module} import ...")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_source_file_over_the_limit(module: str) -> None:
    n = len(MODULES[module].read_text().splitlines())
    assert n <= MAX_LINES, f"{MODULES[module].relative_to(SRC)} has {n} lines"
