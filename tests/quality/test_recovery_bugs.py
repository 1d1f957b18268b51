"""Known-buggy recovery variants: the checker and Hypothesis catch each, the correct one passes."""

from __future__ import annotations

import pytest

from protocol.checker import check
from protocol.checker.hypothesis import model_machine, run_machine
from protocol.checker.properties import Kind
from protocol.recovery import Advance
from specs.recovery import recovery_automaton, recovery_properties, recovery_system
from specs.recovery_variants import BUG_FAULTS, Bug, buggy_recovery

# the property each bug breaks first, and the length of its shortest trace (3 modules, D = 1)
CAUGHT = {
    Bug.OWN_HOP: ("each module runs its own row", 2),
    Bug.EARLY_TERMINATION: ("terminates after every module performed the last step", 7),
    Bug.ANY_RETURN: ("skew at most one step", 8),
    Bug.DROP_CURRENT: ("the leader terminates", 17),
    Bug.FORGETS_STEP: ("ends only after every module performed the last step", 15),
    Bug.NO_RESUME: ("the leader terminates", 15),
    Bug.RESUME_NEXT: ("skew at most one step", 3),
}


@pytest.mark.parametrize("bug", list(Bug))
def test_the_checker_catches_each_buggy_variant_with_a_short_trace(bug: Bug) -> None:
    r = buggy_recovery(bug, 3)
    result = check(
        recovery_system(3, r, delay=1, faults=BUG_FAULTS[bug]), recovery_properties(r.last)
    )
    name, length = CAUGHT[bug]
    found = result.discoveries[name]
    assert found.status == "violated" and found.trace is not None and len(found.trace) == length


@pytest.mark.parametrize("bug", [Bug.OWN_HOP, Bug.EARLY_TERMINATION, Bug.ANY_RETURN])
def test_hypothesis_catches_the_safety_bugs(bug: Bug) -> None:
    r = buggy_recovery(bug, 3)
    safety = [p for p in recovery_properties(r.last) if p.kind is Kind.ALWAYS]
    system = recovery_system(3, r, delay=1, faults=BUG_FAULTS[bug])
    with pytest.raises(AssertionError, match=CAUGHT[bug][0]):
        run_machine(model_machine(lambda: system, safety, completion=60), max_examples=200)


def test_hypothesis_passes_the_fixed_recovery_on_the_same_runs() -> None:
    r = recovery_automaton(3, reading="fixed", advance=Advance.SETTLE, settle=1, retransmit=4)
    safety = [p for p in recovery_properties(r.last) if p.kind is Kind.ALWAYS]
    for faults in ((), ("dup",), ("loss",)):
        system = recovery_system(3, r, delay=1, faults=faults)
        run_machine(model_machine(lambda s=system: s, safety, completion=60), max_examples=50)
