"""A snake on its side curls into a loop; the unchanged module program stands it up; it rolls."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path
from typing import Any

import pytest

from sim.chain import CAPTURE, Side
from sim.cli import main
from sim.scenarios.phases import PHASES, durations
from sim.scenarios.snake import MAX_BEND, SnakeConfig, run
from sim.scenarios.snake_sweep import grid, snake_sweep, summarise

pytestmark = pytest.mark.sim

CURL_DONE = (2.0, 2.5)
"""docs/findings.md: the ends latch 2.07 s after power-up (the end of the 2 s curl) ..."""
STARTUP = 2.5
"""... dock, detect, size and elect take under 2 s after the latch ..."""
RECOVER_REPAIRED = (35.5, 38.0)
"""... the repaired table's 45 steps take 37.5 s on the program's schedule: stood 36.2 s after
the election ..."""
RECOVER_PRINTED = (12.0, 14.0)
"""... Table 3 as printed (with its mirror), 9 steps, 13.2 s: stood 13.1 s after it. CI runs
the printed table (17.7 s simulated, against 41 s); the sweep, the repaired one."""


@pytest.fixture(scope="module")
def six() -> tuple[int, dict[str, Any]]:
    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        code = main(["sim", "snake", "--modules", "6", "--table", "printed", "--format", "json"])
    return code, json.loads(buffer.getvalue())


def test_a_six_module_snake_curls_closes_is_detected_sized_elected_stands_and_rolls(
    six: tuple[int, dict[str, Any]],
) -> None:
    code, r = six
    assert code == 0 and r["success"] is True and r["closed"] is True
    assert r["docks"] == 1  # only the closing connector: no side face latched in the fold-up
    assert r["sizes"] == [6] * 6 and r["leader"] is not None and r["mismatches"] == 0
    assert r["idle_relapses"] == 0
    events = [r["events"][p] for p in PHASES]
    assert all(e is not None for e in events) and events == sorted(events)
    assert CURL_DONE[0] <= r["events"]["curl"] <= CURL_DONE[1]
    assert r["events"]["elect"] - r["events"]["curl"] < STARTUP
    assert r["table"] == "printed"
    assert RECOVER_PRINTED[0] <= r["phases"]["recover"] <= RECOVER_PRINTED[1]
    assert r["phases"]["roll"] < 2.0
    assert set(r["final_modes"]) == {"ROLL"} and r["final_tilt"] <= 20.0


def test_the_curl_brings_the_ends_well_inside_the_capture_range(
    six: tuple[int, dict[str, Any]],
) -> None:
    _, r = six
    assert r["closest_gap"] < CAPTURE.distance / 3  # 1.1 mm measured, 10 mm captured


def test_told_the_wrong_size_the_snake_curls_into_an_arc_that_never_closes_and_stays_idle() -> None:
    r = run(SnakeConfig(curl_into=8, seconds=5.0))
    assert not r.closed and not r.success and r.docks == 0
    assert set(r.final_modes) == {"IDLE"} and r.sizes == (None,) * 6
    assert r.closest_gap is not None and r.closest_gap > 0.2


def test_with_five_newton_metre_joints_floor_friction_stops_the_middle_joints_short() -> None:
    r = run(SnakeConfig(torque=5.0, seconds=5.0))
    assert not r.closed and set(r.final_modes) == {"IDLE"}
    assert r.closest_gap is not None and r.closest_gap > CAPTURE.distance


def test_phase_durations_chain_the_events_and_stop_at_the_first_missing_one() -> None:
    got = durations([2.0, 2.1, 2.6, 3.5, 3.4, 40.0, 41.0])
    assert got["curl"] == 2.0 and got["elect"] == 0.0
    assert got["recover"] == pytest.approx(36.5) and got["roll"] == pytest.approx(1.0)
    missing = durations([2.0, None, 2.6, 3.5, 3.7, 40.0, 41.0])
    assert missing["curl"] == 2.0 and all(missing[p] is None for p in PHASES[1:])


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--bend", "31"], "--bend must be in [0, 30]"),
        (["--bend", "nan"], "--bend must be in"),
        (["--curl-seconds", "0"], "--curl-seconds must be in (0, 60]"),
        (["--curl-seconds", "inf"], "--curl-seconds must be in"),
        (["-n", "7"], "--modules must be even"),
        (["--seconds", "-1"], "--seconds must be positive"),
        (["--table", "printed", "-n", "8"], "Table 3 is for 6 modules"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    argv: list[str], needle: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["sim", "snake", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1


def test_the_command_refuses_the_bend_the_scenario_refuses() -> None:
    # one bound, the configuration's: the command's --bend is generated from it
    assert SnakeConfig.fields()["bend"][2].high == MAX_BEND
    SnakeConfig(bend=MAX_BEND)
    with pytest.raises(ValueError, match=r"bend must be in \[0, 30\] degrees"):
        SnakeConfig(bend=MAX_BEND + 0.1)


def test_the_curl_is_the_idle_behaviour_of_a_commanded_module_and_needs_no_ids() -> None:
    from protocol.modes import Mode, Remote
    from sim.bridge import Bridge
    from sim.chain import STRAIGHT
    from sim.curl import Curl, CurlHost
    from sim.scenarios.program import program_setup

    stack = program_setup(6).stack
    bridge: Bridge[Any] = Bridge(stack, 6, neighbour=lambda end: None)
    bridge.start(0.0)
    host = CurlHost(stack, [STRAIGHT] * 6, gait=None, duration=0.5, seconds=2.0)
    vectors = [(0.0, 9.81, 0.0)] * 6
    host.control(0.0, bridge, vectors)
    assert all(host.command(i, Curl(6), 0.0) for i in range(6))
    assert not host.command(0, Remote.TURN, 0.0)  # a program command is not the host's
    halfway = host.control(1.0, bridge, vectors)
    assert halfway == [(15.0, 90.0, 15.0)] * 6  # every module the same: no ids
    done = host.control(2.5, bridge, vectors)
    assert done == [(30.0, 90.0, 30.0)] * 6 and all(t == 2.5 for t in host.curled)
    host.modes[0] = Mode.RECOVERY  # in a loop the program has the joints: no curl
    assert not host.command(0, Curl(6), 3.0)


@pytest.mark.long
def test_six_module_snakes_close_stand_and_roll_from_either_side_straight_or_bent() -> None:
    rows = snake_sweep(grid(6, sides=("left", "right"), bends=(0.0, 15.0), seeds=(0, 1, 2)))
    found = summarise(rows)
    assert found["successes"] == found["runs"] == 12
    assert all(r["docks"] == 1 and list(r["sizes"]) == [6] * 6 for r in rows)
    curl, recover = found["phases"]["curl"], found["phases"]["recover"]
    assert curl is not None and CURL_DONE[0] <= curl[1] and curl[2] <= CURL_DONE[1]
    assert recover is not None and RECOVER_REPAIRED[0] <= recover[1]
    assert recover[2] <= RECOVER_REPAIRED[1]
    assert all(r["events"]["elect"] - r["events"]["curl"] < STARTUP for r in rows)


@pytest.mark.long
@pytest.mark.parametrize(("modules", "torque"), [(8, 8.2), (10, 12.2)])
def test_at_their_plan_s_torque_eight_and_ten_module_snakes_stall_before_their_ends_meet(
    modules: int, torque: float
) -> None:
    r = run(SnakeConfig(modules=modules, seconds=5.0))
    assert r.torque == torque and not r.closed
    assert set(r.final_modes) == {"IDLE"}


@pytest.mark.long
def test_with_16_n_m_joints_ten_module_snakes_close_stand_and_roll_from_either_side() -> None:
    rows = snake_sweep(grid(10, sides=("left", "right"), seeds=(0, 1), torque=16.0))
    assert summarise(rows)["successes"] == 4
    assert all(r["docks"] == 1 and list(r["sizes"]) == [10] * 10 for r in rows)
    assert all(r["events"]["elect"] - r["events"]["curl"] < 4.0 for r in rows)


@pytest.mark.long
def test_with_10_n_m_joints_an_eight_module_snake_closes_but_its_plan_does_not_stand_it() -> None:
    r = run(SnakeConfig(modules=8, torque=10.0))
    assert r.closed and r.sizes == (8,) * 8 and r.leader is not None
    assert not r.success and r.events["recover"] is None and r.final_tilt > 70.0


FRICTION_TORQUE = {6: 5.4, 8: 9.6, 10: 15.0}
"""docs/findings.md: the middle joints swing half the snake, mu m g k (N/2)^2 / 2 N m."""


@pytest.mark.long
@pytest.mark.parametrize(
    ("modules", "weak", "strong"), [(6, 5.0, 5.25), (8, 9.5, 10.0), (10, 15.0, 16.0)]
)
def test_the_curl_closes_only_with_about_the_torque_that_drags_half_the_snake_over_the_floor(
    modules: int, weak: float, strong: float
) -> None:
    assert weak <= FRICTION_TORQUE[modules] * 1.05 and strong >= FRICTION_TORQUE[modules] * 0.95
    assert not run(SnakeConfig(modules=modules, torque=weak, seconds=5.0)).closed
    assert run(SnakeConfig(modules=modules, torque=strong, seconds=5.0)).closed


@pytest.mark.long
def test_the_curl_leaves_the_ends_about_a_millimetre_apart_so_a_half_millimetre_latch_misses() -> (
    None
):
    from sim.connectors import DockTolerance

    assert run(SnakeConfig(capture=DockTolerance(distance=0.001), seconds=5.0)).closed
    missed = run(SnakeConfig(capture=DockTolerance(distance=0.0005), seconds=5.0))
    assert not missed.closed and missed.closest_gap is not None and missed.closest_gap > 0.0005


@pytest.mark.long
def test_a_quarter_second_curl_also_closes_stands_and_rolls() -> None:
    r = run(SnakeConfig(curl_seconds=0.25))
    assert r.success and r.docks == 1
    assert r.events["curl"] is not None and r.events["curl"] < 1.0


@pytest.mark.long
def test_the_demo_step_films_a_snake_that_closes_stands_with_the_printed_table_and_rolls(
    tmp_path: Path,
) -> None:
    from sim.scenarios.snake import demo_outputs

    video, summary = demo_outputs(tmp_path)
    assert video.stat().st_size > 0
    r = json.loads(summary.read_text())["snake"]
    assert r["success"] and r["table"] == "printed" and r["time_to_roll"] < 20.0


@pytest.mark.long
@pytest.mark.parametrize("side", ["left", "right"])
def test_snakes_bent_by_up_to_the_largest_bend_all_latch_at_the_end_of_the_curl(side: Side) -> None:
    for seed in range(6):
        r = run(SnakeConfig(bend=MAX_BEND, side=side, seed=seed, seconds=4.0))
        assert r.closed and r.docks == 1
        assert r.closest_gap is not None and r.closest_gap < CAPTURE.distance / 3
        assert r.events["curl"] is not None and CURL_DONE[0] <= r.events["curl"] <= CURL_DONE[1]
