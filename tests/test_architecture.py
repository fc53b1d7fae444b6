"""The house's rules, read from the sources: no import cycle anywhere in the package (imports
inside functions included), no private name of one module reached from another, numba by its
public API only."""

from __future__ import annotations

import ast
from pathlib import Path

import polishbot

ROOT = Path(polishbot.__file__).parent


def _modules() -> dict[str, Path]:
    out = {}
    for p in ROOT.rglob("*.py"):
        parts = list(p.relative_to(ROOT.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _module_of(name: str) -> str:
    """The module a dotted name lives in (its longest prefix that is one)."""
    while name and name not in MODULES:
        name = name.rsplit(".", 1)[0] if "." in name else ""
    return name


def _imports(module: str) -> list[tuple[str, str]]:
    """(imported module, the name taken from it or '') of every import of a polishbot module,
    at any depth of the module's code."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(_module_of(a.name), "") for a in node.names if a.name.startswith("polishbot")]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            if base.startswith("polishbot"):
                for a in node.names:
                    full = f"{base}.{a.name}"
                    out.append((full, "") if full in MODULES else (_module_of(base), a.name))
    return out


def test_no_import_cycle_anywhere_in_the_package() -> None:
    graph = {m: {t for t, _ in _imports(m) if t and t != m} for m in MODULES}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for m in sorted(MODULES):
        if m not in index:
            visit(m)
    assert cycles == [], cycles
    assert len(MODULES) > 100 and sum(map(len, graph.values())) > 300  # the walk saw the package


def test_no_private_name_is_taken_from_another_module() -> None:
    """``from polishbot.x import _y`` (a private module's import aside) and ``x._y`` on an
    imported polishbot module are refused outside x."""
    found = []
    for m, path in MODULES.items():
        aliases = {}
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for t, name in _imports(m):
            if name.startswith("_") and not name.startswith("__") and t != m:
                found.append(f"{m}: from {t} import {name}")
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("polishbot"):
                for a in node.names:
                    if f"{node.module}.{a.name}" in MODULES:
                        aliases[a.asname or a.name] = f"{node.module}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("polishbot") and a.asname:
                        aliases[a.asname] = a.name
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                found.append(f"{m}: {node.value.id}.{node.attr}")
    assert found == [], found


def test_numba_only_by_its_public_api() -> None:
    words = ("_nrt", "_get_wrapper_address", "_cache_file", "_load_index", "numba.experimental")
    hits = [f"{p.relative_to(ROOT)}: {w}" for p in ROOT.rglob("*.py") for w in words if w in p.read_text()]
    assert hits == []
