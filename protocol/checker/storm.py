"""Storm as an independent oracle: it reads an exported model and answers PCTL questions.

`stormpy` (the Python bindings of the Storm model checker, a registry package with Linux
wheels) is optional: ``pip install 'rolltrack[storm]'``; nothing else in the library imports
it. `solve` parses a DRN text (`protocol.checker.export.to_drn`) with exact rational numbers
and model-checks each formula from the initial state, returning exact fractions, so our
Markov engine's numbers can be compared with another tool's digit for digit.

Formulas are Storm's PCTL: ``P=? [F "elected"]`` (a DTMC), ``Pmin=? [F "wrong"]``,
``Rmax{"ticks"}=? [F "ended"]`` (an MDP), ``P=? [F{"rounds"}<=2 "elected"]`` (reward-bounded).
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

__all__ = ["StormError", "available", "solve"]


class StormError(RuntimeError):
    """stormpy is missing, or Storm refused the model or a formula."""


def available() -> bool:
    """Whether stormpy can be imported."""
    try:
        import stormpy  # noqa: F401
    except ImportError:
        return False
    return True


def _stormpy() -> Any:
    try:
        import stormpy
    except ImportError as e:
        raise StormError(
            "Storm is not installed: pip install 'rolltrack[storm]' (the stormpy wheels)"
        ) from e
    return stormpy


def _fraction(value: Any) -> Fraction | float:
    text = str(value)
    if text in ("inf", "infinity"):
        return float("inf")
    try:
        return Fraction(text)
    except ValueError as e:
        raise StormError(f"Storm returned {text!r}, not a number") from e


def solve(drn: str, formulas: Sequence[str]) -> list[Fraction | float]:
    """Each formula's value in the initial state of the DRN model, exactly (infinity as a
    float)."""
    stormpy = _stormpy()
    with tempfile.TemporaryDirectory(prefix="rolltrack-storm-") as folder:
        path = Path(folder) / "model.drn"
        path.write_text(drn)
        try:
            model = stormpy.build_model_from_drn[stormpy.Rational](str(path))
        except Exception as e:  # Storm's parser errors are RuntimeErrors of its own types
            raise StormError(f"Storm could not read the model: {e}") from e
    (initial,) = model.initial_states
    values: list[Fraction | float] = []
    for formula in formulas:
        try:
            (prop,) = stormpy.parse_properties(formula)
            result = stormpy.model_checking(model, prop, only_initial_states=True)
        except Exception as e:
            raise StormError(f"Storm could not check {formula}: {e}") from e
        values.append(_fraction(result.get_value(initial)))
    return values
