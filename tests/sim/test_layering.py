"""The simulator's and the kinematics layer's layering: argparse only in the CLI, no import circle.

Read from the source (every ``import`` statement, at module level or inside a function), so
nothing is imported and pybullet is not needed.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("sim", "kinematics")


def _files() -> dict[str, Path]:
    files = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            files[".".join(parts)] = path
    return files


def _imported(module: str, path: Path) -> set[str]:
    """Every module that ``path`` names in an import statement (absolute, with what ``from X
    import Y`` may mean: X and X.Y)."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parents = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parents, base] if base else parents)
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)
    return names


def _is_cli(path: Path) -> bool:
    relative = path.relative_to(ROOT).as_posix()
    return (
        relative == "sim/cli.py"
        or relative.startswith("sim/commands/")
        or path.name == "commands.py"
    )


def test_only_the_cli_layer_imports_argparse() -> None:
    below = [
        path.relative_to(ROOT).as_posix()
        for module, path in _files().items()
        if not _is_cli(path) and "argparse" in {n.split(".")[0] for n in _imported(module, path)}
    ]
    assert below == []


def test_there_is_no_import_circle_in_sim_or_kinematics() -> None:
    files = _files()
    edges = {m: {n for n in _imported(m, p) if n in files and n != m} for m, p in files.items()}
    circles: list[list[str]] = []
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for module in sorted(edges):
        if module not in index:
            visit(module)
    assert circles == []
