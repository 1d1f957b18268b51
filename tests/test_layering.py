"""Layering (issue 16): argparse only in the command-line layer, and models built from typed
configurations, the same from Python as from the command line (import circles:
`tests.test_no_import_circles`, over every package).

The command-line layer is ``sim/cli.py``, every ``commands`` package (``protocol/commands/``,
``specs/commands/``, ``sim/commands/``) and every ``commands.py`` module (``kinematics/``,
``sweep/``): each layer's adapter beside the layer it adapts. The imports are read from the
source (every ``import`` statement, at module level or inside a function), so nothing is
imported and pybullet is not needed.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("protocol", "specs", "sim", "sweep", "kinematics")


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
    return relative == "sim/cli.py" or "commands" in path.relative_to(ROOT).with_suffix("").parts


def test_only_the_cli_layer_imports_argparse() -> None:
    below = [
        path.relative_to(ROOT).as_posix()
        for module, path in _files().items()
        if not _is_cli(path) and "argparse" in {n.split(".")[0] for n in _imported(module, path)}
    ]
    assert below == []


def test_the_layering_rule_sees_an_argparse_import() -> None:
    """The scan is not blind: the command modules it exempts do import argparse."""
    cli = [p for m, p in _files().items() if _is_cli(p) and "argparse" in _imported(m, p)]
    assert {p.relative_to(ROOT).as_posix() for p in cli} >= {
        "sim/cli.py",
        "specs/commands/check.py",
        "protocol/commands/topologies.py",
    }


def test_every_model_is_built_from_its_typed_configuration() -> None:
    """Each registered model names a `ModelConfig` subclass whose defaults build it, with no
    command line at all (`specs.registry.build`)."""
    from specs.config import ModelConfig
    from specs.registry import build, models

    for name, spec in models().items():
        assert issubclass(spec.config, ModelConfig), name
        built = build(name, spec.config(modules=spec.min_modules))
        assert built.system.n == spec.min_modules and built.properties, name


def test_python_and_the_command_line_check_the_same_properties() -> None:
    """The issue's example: from Python "no false loop" was an always violated in 9 steps, from
    the CLI a stabilises with a lasso. Now one property set per model, on both paths."""
    import argparse

    from specs.commands import check
    from specs.commands.models import build_model
    from specs.loop_models import LoopConfig
    from specs.registry import build, models

    parser = argparse.ArgumentParser()
    check.register(parser.add_subparsers(dest="command"))
    for name in models():
        args = parser.parse_args(["check", name])
        cli = [(p.name, p.kind) for p in build_model(args).properties]
        python = [(p.name, p.kind) for p in build(name).properties]
        assert cli == python, name
    loop = build("loop", LoopConfig(modules=3))
    assert [p.kind.value for p in loop.properties][:1] == ["stabilises"]
