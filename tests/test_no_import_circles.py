"""No import circle in any package: protocol/, specs/, sim/, sweep/, kinematics/ (issue 16).

Every import of a file counts as an arrow, wherever it stands: at the top, inside a function,
or under ``if TYPE_CHECKING:`` (a circle of annotations is still two modules that cannot be
understood apart). ``from a.b import c`` points at ``a/b/c.py`` when that is a module, else at
``a/b``; ``import a.b`` at ``a/b``; a package is its ``__init__.py``. A parent package is not
an arrow of its submodules' importers (as ``farm-studio look`` draws them).
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("protocol", "specs", "sim", "sweep", "kinematics")


def _module_file(dotted: str) -> str | None:
    base = ROOT.joinpath(*dotted.split("."))
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py").relative_to(ROOT).as_posix()
    if (base / "__init__.py").is_file():
        return (base / "__init__.py").relative_to(ROOT).as_posix()
    return None


def _package_of(path: str) -> str:
    parts = path.removesuffix(".py").split("/")
    return ".".join(parts[:-1])


def imports_of(path: str) -> set[str]:
    """The files of this tree that the file at ``path`` (relative) imports."""
    tree = ast.parse((ROOT / path).read_text(encoding="utf-8"))
    found: set[str] = set()
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = _package_of(path).split(".")
                up = package[: len(package) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                targets.append(sub if _module_file(sub) else base)
        for dotted in targets:
            file = _module_file(dotted)
            if file is not None and file != path:
                found.add(file)
    return found


def import_graph() -> nx.DiGraph[str]:
    graph: nx.DiGraph[str] = nx.DiGraph()
    for top in PACKAGES:
        for p in sorted((ROOT / top).rglob("*.py")):
            if "__pycache__" in p.parts:
                continue
            path = p.relative_to(ROOT).as_posix()
            graph.add_node(path)
            for target in imports_of(path):
                graph.add_edge(path, target)
    return graph


def test_the_graph_sees_every_kind_of_import() -> None:
    # A top-level import, one under TYPE_CHECKING and one inside a function.
    assert "protocol/topology.py" in imports_of("protocol/wiring.py")
    assert "protocol/system.py" in imports_of("protocol/checker/symmetry.py")
    assert "protocol/checker/reduce.py" in imports_of("protocol/checker/por.py")
    assert "protocol/checker/model.py" in imports_of("specs/world.py")


def circles_of(graph: nx.DiGraph[str]) -> list[list[str]]:
    """Every circle of the graph, as the sorted files of its strongly connected component."""
    return sorted(sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1)


def test_no_circle_in_any_package() -> None:
    graph = import_graph()
    assert graph.number_of_nodes() > 150
    assert {f.split("/")[0] for f in graph} == set(PACKAGES)
    assert circles_of(graph) == []


def test_a_function_local_import_back_up_is_a_circle() -> None:
    """The check is not blind: one import back up, hidden in a function, closes a circle
    (as ``specs.loop_sweeps`` importing ``sweep.runner`` inside ``main`` once did)."""
    graph = import_graph()
    graph.add_edge("specs/loop_sweeps.py", "sweep/runner.py")
    assert "sweep/runner.py" in nx.descendants(graph, "specs/loop_sweeps.py")
    assert any("specs/loop_sweeps.py" in c for c in circles_of(graph))
