"""What "rebuilt exactly" means for a committed plan: every count, name, flag and phase the same,
every number within `ROUNDING` of the committed one.

The plans are derived by numpy and scipy, whose last bits move between releases (numpy 2.4.6
with scipy 1.17.1 gives the committed angles to within 6e-14 degrees, and a check's margin to
2e-14 k); a plan that changed would move by far more than the 1e-9 (degrees, k) its closure is
checked to (`kinematics.planner`: every step closes within 1e-9 k).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from typing import Any

ROUNDING = 1e-9
"""How far a rebuilt number may lie from the committed one (degrees, k, N m)."""


def differences(rebuilt: Any, committed: Any, where: str = "") -> list[str]:
    """Where two parsed plan files differ beyond `ROUNDING` (an empty list: the same plan)."""
    if isinstance(rebuilt, bool) or isinstance(committed, bool):
        return [] if rebuilt is committed else [f"{where}: {rebuilt!r} != {committed!r}"]
    if isinstance(rebuilt, int | float) and isinstance(committed, int | float):
        close = math.isclose(rebuilt, committed, rel_tol=0.0, abs_tol=ROUNDING)
        return [] if close else [f"{where}: {rebuilt!r} != {committed!r}"]
    if isinstance(rebuilt, dict) and isinstance(committed, dict):
        if sorted(rebuilt) != sorted(committed):
            return [f"{where}: keys {sorted(rebuilt)} != {sorted(committed)}"]
        return [d for k in rebuilt for d in differences(rebuilt[k], committed[k], f"{where}.{k}")]
    if isinstance(rebuilt, list) and isinstance(committed, list):
        if len(rebuilt) != len(committed):
            return [f"{where}: {len(rebuilt)} items != {len(committed)}"]
        pairs = zip(rebuilt, committed, strict=True)
        return [d for i, (a, b) in enumerate(pairs) for d in differences(a, b, f"{where}[{i}]")]
    return [] if rebuilt == committed else [f"{where}: {rebuilt!r} != {committed!r}"]


def same_file(rebuilt_text: str, committed_text: str) -> list[str]:
    """`differences` of two plan files' text."""
    return differences(json.loads(rebuilt_text), json.loads(committed_text))


def same_table(rebuilt: Sequence[Sequence[Sequence[float]]], committed: Any) -> list[str]:
    """`differences` of two tables of joint angles (rows of modules of angles)."""
    as_lists = [[list(q) for q in row] for row in rebuilt]
    return differences(as_lists, [[list(q) for q in row] for row in committed])
