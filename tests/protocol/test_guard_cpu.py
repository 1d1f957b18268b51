"""The guard's CPU-time budget: the work's own CPU seconds, not the wall clock's."""

from __future__ import annotations

import time

import pytest

from protocol.guard import BudgetError, Guard, checkpoint, guarded, poll


def test_a_busy_loop_over_its_cpu_budget_is_stopped_naming_it() -> None:
    start = time.process_time()
    with guarded(Guard(max_cpu_seconds=0.05)) as guard:
        spins, reason = 0, None
        while reason is None and spins < 10**9:
            spins += 1
            if spins % 1000 == 0:
                reason = poll(spins, unit="spins")
        assert reason == "max_cpu_seconds"
        assert time.process_time() - start >= 0.05
        assert guard.describe(reason) == "stopped after 0.05 CPU s (the CPU time budget)"
        with pytest.raises(BudgetError, match="the CPU time budget") as stopped:
            checkpoint(spins)
        assert stopped.value.reason == "max_cpu_seconds"


def test_waiting_costs_no_cpu_budget() -> None:
    """A loaded machine stretches wall time, not CPU time: a wall-clock wait four times the
    CPU budget does not use it up."""
    with guarded(Guard(max_cpu_seconds=0.05)):
        time.sleep(0.2)
        assert poll(1) is None
