"""The liveness filter (`protocol.checker.liveness.FILTER`, `_may_fail`): every component of the
graph found at once in numpy, the search for a fair one (Tarjan in Python) run only when one
could be fair. It must change no verdict and no counterexample: on every registered model at
its default size and every variant of it, with and without symmetry, every liveness discovery
is the same with the filter and without -- holding and violated properties alike -- and a
filter that wrongly says "nothing can fail" is caught by this very comparison."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from protocol.checker import Bounds, check, liveness
from specs import registry

SMALL = 200_000


LARGER = {
    "ac-triangle": ("ac", {"topology": "0.F-1.D 0.B-2.F 1.L-2.U"}),  # 50,696 states, holds
    "loop-5": ("loop", {"modules": 5}),  # 5,752 states, violated
}
"""Beyond the default sizes: an AC cell of the six-port pass, a longer chain closing."""


def _cases() -> Iterator[Any]:
    for name, spec in registry.models().items():
        for variant in (None, *spec.variants):
            yield pytest.param(name, variant, id=f"{name}-{variant or 'correct'}")
    for larger in LARGER:
        yield pytest.param(larger, None, id=larger)


def _liveness(name: str, variant: str | None, symmetry: bool) -> dict[str, Any]:
    name, options = LARGER.get(name, (name, {}))
    spec = registry.get(name)
    built = registry.build(spec, spec.config(variant=variant, **options))
    props = [p for p in built.properties if p.kind.liveness]
    if not props:
        pytest.skip(f"{name} has no liveness property")
    try:
        result = check(built.system, props, symmetry=symmetry, bounds=Bounds(max_states=SMALL))
    except ValueError as err:  # a model that refuses symmetry
        pytest.skip(str(err))
    if not result.complete:
        pytest.skip(f"{name} has more than {SMALL:,} states at its default size")
    return {
        d.name: (
            d.status,
            d.detail,
            None if d.trace is None else (d.trace.keys, d.trace.loop_start),
        )
        for d in result.discoveries.values()
        if d.kind.liveness
    }


def _both(name: str, variant: str | None, symmetry: bool) -> tuple[dict[str, Any], dict[str, Any]]:
    saved = liveness.FILTER
    try:
        liveness.FILTER = True
        filtered = _liveness(name, variant, symmetry)
        liveness.FILTER = False
        searched = _liveness(name, variant, symmetry)
    finally:
        liveness.FILTER = saved
    return filtered, searched


@pytest.mark.parametrize(("name", "variant"), list(_cases()))
@pytest.mark.parametrize("symmetry", [False, True], ids=["plain", "symmetry"])
def test_the_filter_changes_no_discovery(name: str, variant: str | None, symmetry: bool) -> None:
    filtered, searched = _both(name, variant, symmetry)
    assert filtered == searched


def test_the_comparison_sees_violations_and_holds(monkeypatch: pytest.MonkeyPatch) -> None:
    """Not blind: among the models, liveness properties both hold and fail, and a filter that
    never lets the search run turns a violation into "holds" (the comparison above would fail)."""
    statuses = set()
    for name, variant in (("mutex", "deferring"), ("coins", None), ("ac", None), ("loop", None)):
        for status, *_ in _both(name, variant, False)[0].values():
            statuses.add(status)
    assert {"holds", "violated"} <= statuses
    monkeypatch.setattr(liveness, "_may_fail", lambda *args: False)
    broken = _liveness("coins", None, False)
    assert {s for s, *_ in broken.values()} == {"holds"}
