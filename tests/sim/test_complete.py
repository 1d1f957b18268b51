"""The complete run: roll, knocked flat, stand up, roll, TURN, ROLL, with nothing reloaded."""

from __future__ import annotations

from pathlib import Path

import pytest

from protocol.orientation import Orientation
from sim.controllers import ReactiveGait
from sim.gaits import GAITS, default_theta
from sim.layout import superbot_layout
from sim.orientation import SteadyFall
from sim.scenarios.complete import PUSH, CompleteConfig, CompleteResult, Outputs, push, run
from sim.scenarios.config import ScenarioConfig, SensorConfig
from sim.scenarios.engine import Engine

pytestmark = pytest.mark.sim

WRONG_SIDE_STEPS = 2
"""docs/findings.md: landing after a push, a module reads the other fallen side for at most 2
control steps in a row."""


@pytest.fixture(scope="module")
def complete(tmp_path_factory: pytest.TempPathFactory) -> tuple[CompleteResult, Path]:
    plot = tmp_path_factory.mktemp("complete") / "timeline.png"
    return run(CompleteConfig(), Outputs(plot=plot)), plot


def test_the_loop_rolls_is_knocked_flat_stands_up_and_obeys_turn_and_roll(
    complete: tuple[CompleteResult, Path],
) -> None:
    result, plot = complete
    assert result.success, result.render()
    labels = [label for _, label in result.events]
    assert labels == [
        "rolling",
        f"push {PUSH:g} N s",
        "fallen: RECOVERY",
        "stood up, rolling",
        "TURN",
        "ROLL",
        "end",
    ]
    assert list(result.modes_seen) == ["IDLE", "ROLL", "RECOVERY", "TURN"]
    for phase in ("roll again", "turn", "roll on command"):  # TURN turns by gamma 5 and rolls on
        assert result.distances[phase] > 1.0  # over a metre in 3 s
    assert result.time_to_stand is not None and result.time_to_stand < 45.0
    assert plot.stat().st_size > 0


def test_landing_reads_the_other_side_only_briefly_and_the_debounce_hides_it() -> None:
    config = ScenarioConfig(seconds=5.0, sensors=SensorConfig(kind="vector"))
    gait = GAITS["corner"].build(6, default_theta(6), superbot_layout())
    rows: list[list[Orientation]] = []
    with Engine(config, ReactiveGait(gait)) as engine:
        engine.at(1.7, lambda e: push(e, PUSH))
        engine.watch(lambda e: rows.append(list(e.orientations)))  # type: ignore[arg-type]
        engine.run()
    final = rows[-1]
    assert final[0].fallen and len(set(final)) == 1
    worst = 0
    wrong_seen = False
    for m in range(6):
        streak = 0
        steady = SteadyFall(0.25)
        for k, row in enumerate(rows):
            wrong = row[m].fallen and row[m] is not final[m]
            wrong_seen |= wrong
            streak = streak + 1 if wrong else 0
            worst = max(worst, streak)
            heard = steady(k / 30, row[m])
            assert not (heard.fallen and heard is not final[m])
    assert wrong_seen  # the raw readings do name the other side ...
    assert worst <= WRONG_SIDE_STEPS  # ... but never for long
