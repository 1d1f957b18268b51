"""Every column of a study's results file has one meaning: no configuration field or figure
shares a name with another, nor with the columns every row carries (``key``, ``status``,
``seconds``...). The calibrate study's ``seconds`` field once did: its results file had two
``seconds`` columns, and a reader kept whichever came last."""

from __future__ import annotations

from dataclasses import replace

import pytest

from sweep import store, studies


@pytest.mark.parametrize("name", sorted(studies.STUDIES))
def test_no_two_columns_of_a_results_file_share_a_name(name: str) -> None:
    names = store.columns(studies.get(name))
    repeated = sorted({n for n in names if names.count(n) > 1})
    assert not repeated, f"{name}: {repeated} name two columns"


def test_a_repeated_column_is_seen() -> None:
    """The check is not blind: calibrate as it was, its busy time in a field named
    ``seconds``, fails it."""
    calibrate = studies.get("calibrate")
    fields = tuple(replace(f, name="seconds") if f.name == "busy" else f for f in calibrate.fields)
    names = store.columns(replace(calibrate, fields=fields))
    assert [n for n in names if names.count(n) > 1] == ["seconds", "seconds"]
