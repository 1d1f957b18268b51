"""The fault-tolerant module program (membership epochs, kept recovery progress) under the
checker: `ControllerConfig.resilient`, `rolltrack check controller --resilient --faults ...`.

A ring lying flat at power-up, loop detection with oracle connection types (AC is verified on
its own), ring size and election running; a toy table of two steps; D = 1.
"""

from __future__ import annotations

import pytest

from protocol.checker import check, explore
from protocol.checker.markov import chain_of, probability
from protocol.checker.properties import Kind
from protocol.controller import ControllerConfig, Source
from protocol.modes import Mode, ModesState
from protocol.orientation import Orientation
from protocol.plan import Plan
from protocol.system import View
from specs.controller import (
    ProgramConfig,
    controller_properties,
    controller_system,
    resilience_properties,
)
from specs.registry import build
from specs.toys import ring
from specs.views import layers
from specs.world import World


def _system(n: int, *, resilient: bool, reboot: tuple[int, ...] = ()):
    make = ControllerConfig.resilient if resilient else ControllerConfig
    config = make(
        modules=n, delay=1, plans=Plan.toy(modules=n, steps=2), types=Source.ORACLE, ids=2
    )
    world = World(start=Orientation.FALLEN_LEFT, reboot=reboot, reboots=1 if reboot else 0)
    return controller_system(ring(n), config, world=world)


def _safety() -> list:
    every = controller_properties() + resilience_properties()
    return [p for p in every if p.kind is Kind.ALWAYS]


def _rolling_upright(view: View) -> bool:
    pose = view.vec[view.system.world_slot]
    upright = pose == list(Orientation).index(Orientation.UPRIGHT)
    return upright and all(m is not None and m.mode is Mode.ROLL for m in layers(view, ModesState))


def _p_rolls(system) -> dict[str, float]:
    chain = chain_of(explore(system))
    target = chain.states_where(_rolling_upright)
    return {o: float(probability(chain, target, objective=o)) for o in ("min", "max")}


def test_with_no_fault_the_resilient_program_stands_and_rolls_surely() -> None:
    system = _system(2, resilient=True)
    result = check(system, _safety())
    assert result.ok and result.states == 1_543
    assert _p_rolls(system) == {"min": 1.0, "max": 1.0}


def test_the_fixed_program_may_never_roll_after_one_reboot() -> None:
    # Without epochs a module rebooted at the wrong moment sizes and elects on its own: some
    # scheduler (the moment of the reboot) leaves the loop flat for ever (min P = 0). Safety
    # still holds on two modules.
    system = _system(2, resilient=False, reboot=(1,))
    assert check(system, _safety()).ok
    assert _p_rolls(system) == {"min": 0.0, "max": 1.0}


def test_check_controller_takes_the_resilient_program_and_the_faults() -> None:
    config = ProgramConfig(
        modules=2,
        start="ring",
        flat=True,
        resilient=True,
        sources="size,leader",
        faults="loss,dup",
        falls=0,
    )
    built = build("controller", config)
    names = {p.name for p in built.properties}
    assert {"never two leaders in one epoch", "never steps from both sides"} <= names
    assert "resilient" in built.description


@pytest.mark.long
def test_any_single_reboot_keeps_every_safety_property_but_rolls_only_with_p_one_half() -> None:
    # Every module may reboot once, at any moment (so the elected leader too): every safety
    # property holds over 425,640 states; but some moment of the reboot leaves the loop
    # rolling with probability only 1/2 (the fixed program: 0). An open finding.
    system = _system(2, resilient=True, reboot=(0, 1))
    result = check(system, _safety())
    assert result.ok and result.states == 425_640
    assert _p_rolls(system) == {"min": 0.5, "max": 1.0}
