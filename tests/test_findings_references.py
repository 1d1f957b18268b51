"""Every test that docs/findings.md names exists: a finding cites the test that re-derives it."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _defined() -> tuple[set[str], set[str]]:
    names: set[str] = set()
    files: set[str] = set()
    for path in (ROOT / "tests").rglob("test_*.py"):
        files.add(path.relative_to(ROOT).as_posix())
        source = path.read_text()
        names |= set(re.findall(r"^(?:def|class) (\w+)", source, flags=re.MULTILINE))
        names |= set(re.findall(r"^(\w+) = model_machine", source, flags=re.MULTILINE))
    return names, files


def test_every_test_the_findings_cite_exists() -> None:
    text = (ROOT / "docs" / "findings.md").read_text()
    cited = re.findall(r"`([\w/]*test_\w+\.py)?(?:::(\w+))?`", text)
    names, files = _defined()
    missing_names = sorted({n for _, n in cited if n and n not in names})
    missing_files = sorted(
        {f for f, _ in cited if f and not any(g == f or g.endswith("/" + f) for g in files)}
    )
    assert len([n for _, n in cited if n]) > 200  # the findings do cite their tests
    assert missing_names == [] and missing_files == []
