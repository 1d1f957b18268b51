"""No module outside `System`'s own reads a private attribute of a `System` (issue 16).

`System` is put together in `protocol/system.py` from `protocol/transitions.py`,
`protocol/stepwise.py` and `protocol/interning.py`; what anything else needs is public
(``wiring``, ``layout``, ``steps``, ``plain_actions``...). The test collects every private
name a `System` has (class attributes along its MRO and instance attributes of a built one,
plus the names retired by the split, which must not come back), then reads every Python file
of the repository and fails on any ``x._name`` of those names, or ``getattr(x, "_name")``,
outside the defining modules. A class may of course use ``self._name`` for a ``_name`` it
defines itself (its own method or attribute); a subclass of `System` using one of System's
private names is an offence, like any other module: it should use the public hooks.
"""

from __future__ import annotations

import ast
from pathlib import Path

from protocol.automaton import Automaton, Event, Outcomes, stay
from protocol.interning import LocalSteps
from protocol.system import System
from protocol.topology import Topology

ROOT = Path(__file__).resolve().parent.parent
DEFINING = {
    "protocol/system.py",
    "protocol/transitions.py",
    "protocol/stepwise.py",
    "protocol/interning.py",
}
"""The modules `System` is made of: the only ones that may read its private names."""
RETIRED = {
    "_src",
    "_mask",
    "_set_mask",
    "_budget_slot",
    "_mask_slot",
    "_mask_words",
    "_word",
    "_typecode",
    "_attachable",
    "_detachable",
    "_plain",
    "_plain_actions",
    "_plain_next",
    "_keys_by_action",
    "_represent_all",
    "_age_memo",
}
"""Private names of `System` before it had a public wiring (issue 16)."""
SCANNED = ("protocol", "specs", "sim", "sweep", "kinematics", "bench", "tests")


class _Idle(Automaton[int]):
    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        return stay(state)


def system_private_names() -> set[str]:
    """Every single-underscore name a `System` has, on its classes or on an instance."""
    names: set[str] = set()
    for cls in (*System.__mro__, LocalSteps):
        names |= set(vars(cls))
    system = System(Topology.parse("0.B-1.F"), _Idle())
    names |= set(vars(system)) | set(vars(system.steps))
    return {n for n in names if n.startswith("_") and not n.startswith("__")} | RETIRED


def _own_names(cls: ast.ClassDef) -> set[str]:
    """Names a class defines itself: its methods and class attributes, ``self.x = ...``."""
    own: set[str] = set()
    for node in ast.walk(cls):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            own.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
                own.add(node.attr)
        elif isinstance(node, ast.AnnAssign | ast.Assign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            own |= {t.id for t in targets if isinstance(t, ast.Name)}
    return own


def offences(source: str, private: set[str], where: str = "<source>") -> list[str]:
    """Every read of a name in ``private`` on another object than a class's own."""
    tree = ast.parse(source)
    found: list[str] = []

    def visit(node: ast.AST, own: frozenset[str]) -> None:
        if isinstance(node, ast.ClassDef):
            own = own | _own_names(node)
        if isinstance(node, ast.Attribute) and node.attr in private:
            mine = isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")
            if not (mine and node.attr in own):
                found.append(f"{where}:{node.lineno}: .{node.attr}")
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in ("getattr", "setattr", "hasattr")
            and len(node.args) >= 2
            and isinstance(node.args[1], ast.Constant)
            and node.args[1].value in private
        ):
            found.append(f"{where}:{node.lineno}: {node.func.id}(..., {node.args[1].value!r})")
        for child in ast.iter_child_nodes(node):
            visit(child, own)

    visit(tree, frozenset())
    return found


def _files() -> list[Path]:
    return sorted(
        p
        for top in SCANNED
        for p in (ROOT / top).rglob("*.py")
        if ".venv" not in p.parts and "__pycache__" not in p.parts
    )


def test_the_private_names_are_known() -> None:
    private = system_private_names()
    # The hot-path aliases and the pieces of successors stay private to System's modules.
    assert {"_dst", "_out", "_route", "_step_memo", "_apply", "_certain", "_deliver"} <= private
    assert private >= RETIRED
    assert not {n for n in private if not n.startswith("_")}


def test_the_scanner_catches_what_it_should() -> None:
    private = system_private_names()
    assert offences("def f(system):\n    return system._dst[0]\n", private) == ["<source>:2: ._dst"]
    assert offences("def f(s):\n    return getattr(s, '_mask')\n", private) == [
        "<source>:2: getattr(..., '_mask')"
    ]
    subclass = "class W(System):\n    def g(self, v):\n        return self._apply(1, v, 0, 0, 0)\n"
    assert len(offences(subclass, private)) == 1
    own = (
        "class Bridge:\n    def _step(self):\n        return 1\n"
        "    def go(self):\n        return self._step()\n"
    )
    assert offences(own, private) == []
    attribute = (
        "class A:\n    def __init__(self):\n        self._sensor = 1\n"
        "    def g(self):\n        return self._sensor\n"
    )
    assert offences(attribute, private) == []


def test_no_module_outside_system_reads_its_private_names() -> None:
    private = system_private_names()
    files = _files()
    rel = {p.relative_to(ROOT).as_posix() for p in files}
    # Scanned for real: the readers of System's states are among the files.
    assert len(files) > 200
    assert {"protocol/narration.py", "protocol/view.py", "specs/world.py"} <= rel
    assert rel >= DEFINING
    found: list[str] = []
    for path in files:
        name = path.relative_to(ROOT).as_posix()
        if name in DEFINING or name == "tests/test_no_private_access.py":
            continue
        found += offences(path.read_text(encoding="utf-8"), private, name)
    assert found == []
