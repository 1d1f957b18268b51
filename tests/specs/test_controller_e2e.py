"""The whole module program end to end: exhaustive where it fits, random runs beyond.

Loop detection with oracle connection types (AC is verified on its own), and ring size and
election either as oracles or as the protocols; recovery on a toy table; the world of
`specs.world` (falls, the rolling cycle, commands broadcast to every module).
"""

from __future__ import annotations

import pytest
from hypothesis import settings

from protocol.checker import Symmetry, check, explore
from protocol.checker.hypothesis import model_machine
from protocol.checker.markov import chain_of, probability
from protocol.checker.properties import Kind
from protocol.checker.simulate import simulate
from protocol.controller import ControllerConfig, Source
from protocol.enumerate import configurations
from protocol.modes import Mode, ModesState, Remote
from protocol.orientation import Orientation
from protocol.plan import Plan
from protocol.system import View
from specs.controller import controller_properties, controller_system
from specs.loop import chain
from specs.toys import ring
from specs.views import layers
from specs.world import World

ORACLES = {"types": Source.ORACLE, "sizes": Source.ORACLE, "leaders": Source.ORACLE}
FLAT = World(start=Orientation.FALLEN_LEFT)


def _config(n: int, **changes: object) -> ControllerConfig:
    options: dict[str, object] = {"modules": n, "delay": 1, "plans": Plan.toy(modules=n, steps=2)}
    return ControllerConfig(**{**options, **changes})  # type: ignore[arg-type]


def _safety() -> list:
    return [p for p in controller_properties() if p.kind is Kind.ALWAYS]


def _rolling_upright(view: View) -> bool:
    pose = view.vec[view.system.world_slot]
    upright = pose == list(Orientation).index(Orientation.UPRIGHT)
    return upright and all(m is not None and m.mode is Mode.ROLL for m in layers(view, ModesState))


def _every_configuration_holds(n: int) -> int:
    config = _config(n, **ORACLES)
    properties = [p for p in controller_properties() if p.kind is not Kind.SOMETIMES]
    states = 0
    for topology in configurations(n, "F,B"):
        system = controller_system(
            topology, config, world=World(falls=1), changes=1, fall_while_rolling=True
        )
        result = check(system, properties)
        assert result.ok, (str(topology), [d.name for d in result.violations])
        states += result.states
    return states


@pytest.mark.parametrize(("n", "states"), [(2, 831), (3, 5601), (4, 20286)])
def test_on_every_front_back_configuration_changed_once_the_program_moves_only_on_a_loop(
    n: int, states: int
) -> None:
    # a chain may close, a loop may open, a rolling loop may fall: never a gait off a loop,
    # always the right mode for the final topology, the modes of a loop agree
    assert _every_configuration_holds(n) == states


@pytest.mark.long
@pytest.mark.parametrize(("n", "states"), [(5, 68779)])
def test_on_every_configuration_of_five_modules_too(n: int, states: int) -> None:
    assert _every_configuration_holds(n) == states


def test_a_loop_that_falls_twice_is_recovered_twice() -> None:
    system = controller_system(ring(3), _config(3, **ORACLES), world=World(falls=2))
    result = check(system, controller_properties())
    assert result.ok and result.states == 863


def test_the_papers_program_never_recovers_from_a_fall() -> None:
    config = ControllerConfig.paper(
        modules=3, delay=1, plans=Plan.toy(modules=3, steps=2), **ORACLES
    )
    system = controller_system(chain(3), config, world=World(falls=1), changes=1)
    result = check(system, controller_properties())
    violated = {d.name for d in result.violations}
    assert violated == {
        "no gait on a fallen loop",
        "modes match the final topology",
        "a fall is recovered",
    }


@pytest.mark.parametrize(("n", "ids", "states", "p"), [(2, 2, 649, 1.0), (3, 2, 40863, 0.75)])
def test_a_ring_lying_flat_at_power_up_rolls_with_probability_one_minus_the_size_error(
    n: int, ids: int, states: int, p: float
) -> None:
    # every layer but AC runs: the loop is detected, sized (Itai-Rodeh, ids 1..R), elects a
    # leader, stands up and rolls, unless the size came out wrong (N = 3, R = 2: 1/4, the
    # error of the findings): the program fails exactly as often as ring size does
    config = _config(n, types=Source.ORACLE, ids=ids)
    system = controller_system(ring(n), config, world=FLAT)
    result = check(system, _safety(), symmetry=True)
    assert result.ok and result.states == states
    exp = explore(system, symmetry=Symmetry(system))
    chain = chain_of(exp)
    target = chain.states_where(_rolling_upright)
    for objective in ("min", "max"):
        assert float(probability(chain, target, objective=objective)) == pytest.approx(p)


@pytest.mark.long
def test_with_three_ids_three_modules_roll_with_probability_eight_ninths() -> None:
    config = _config(3, types=Source.ORACLE, ids=3)
    system = controller_system(ring(3), config, world=FLAT)
    chain = chain_of(explore(system, symmetry=Symmetry(system)))
    target = chain.states_where(_rolling_upright)
    assert float(probability(chain, target, objective="min")) == pytest.approx(8 / 9)


@pytest.mark.parametrize("n", [4, 6, 8, 12])
def test_random_runs_of_every_protocol_on_rings_up_to_twelve_stand_up_and_roll(n: int) -> None:
    # AC probes included; eight ids keep the size error below one percent up to ten modules
    config = _config(n, ids=8)
    system = controller_system(ring(n), config, world=FLAT)
    result = simulate(
        system, controller_properties(), runs=2, steps=400 * n, seed=n, sample_outcomes=True
    )
    assert result.ok and not result.unmet
    assert {"the loop rolls", "a fall is recovered"} <= set(result.witnessed)


@pytest.mark.parametrize("n", [4, 6, 8])
def test_random_runs_of_a_chain_that_closes_detect_size_elect_roll_fall_and_recover(n: int) -> None:
    # every protocol, AC included: the chain closes, the loop is detected, sized, elects a
    # leader, rolls, turns on a command, falls while rolling and recovers
    config = _config(n, ids=8)
    system = controller_system(
        chain(n),
        config,
        world=World(falls=1),
        changes=1,
        commands=(Remote.TURN,),
        command_budget=1,
        fall_while_rolling=True,
    )
    result = simulate(
        system,
        controller_properties(),
        runs=3,
        steps=600 * n,
        seed=n,
        environment_weight=0.2,
        sample_outcomes=True,
    )
    assert result.ok
    assert {"the loop rolls", "a fall is recovered"} <= set(result.witnessed)


TestProgramOnAChainOfFour = model_machine(
    lambda: controller_system(
        chain(4),
        _config(4, types=Source.ORACLE, ids=2),
        world=World(falls=1),
        changes=2,
        commands=(Remote.TURN, Remote.ROLL),
        command_budget=2,
    ),
    _safety(),
    completion=400,
    name="ProgramOnAChainOfFour",
).TestCase
TestProgramOnAChainOfFour.settings = settings(
    TestProgramOnAChainOfFour.settings, max_examples=15, stateful_step_count=60, deadline=None
)
