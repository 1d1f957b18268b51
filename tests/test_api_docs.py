"""docs/api.md runs: every ```python block, in order, in one namespace."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parent.parent / "docs" / "api.md"


def test_every_example_of_the_api_page_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.DOTALL)
    assert len(blocks) >= 8
    namespace: dict[str, object] = {"__name__": "api_docs"}
    for number, block in enumerate(blocks, start=1):
        code = compile(block, f"{DOC.name} block {number}", "exec")
        exec(code, namespace)


def test_the_new_protocol_takes_under_fifty_lines() -> None:
    # the promise: a new user adds a toy protocol and checks it in < 50 lines
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.DOTALL)
    lines = [line for block in blocks[:2] for line in block.splitlines() if line.strip()]
    assert len(lines) < 50


def test_the_python_example_of_the_readme_runs() -> None:
    readme = DOC.parent.parent / "README.md"
    section = readme.read_text().split("## Use it from Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.DOTALL)
    assert blocks
    for number, block in enumerate(blocks, start=1):
        exec(compile(block, f"README.md Python block {number}", "exec"), {"__name__": "readme"})
