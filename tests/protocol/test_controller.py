"""The module program's configuration: defaults from the derived bounds, refusals, layers."""

from __future__ import annotations

import pytest

from protocol.bounds import LOSSY_CONFIRM, ac_lag, lossy_window, min_period, min_quiet, min_timeout
from protocol.controller import (
    LAYERS,
    ControllerConfig,
    ControllerError,
    Source,
    layer_state,
    mode_of,
    program,
)
from protocol.layers import Gated, Given
from protocol.modes import Mode
from protocol.orientation import Side
from protocol.plan import Plan
from protocol.recovery import Advance, RecoveryState


@pytest.mark.parametrize(("n", "d"), [(2, 1), (6, 1), (6, 2), (10, 1)])
def test_the_defaults_are_the_derived_bounds(n: int, d: int) -> None:
    c = ControllerConfig(modules=n, delay=d)
    lag = ac_lag(1, d)
    assert c.hormone_period == min_period(n, d, lag=lag)
    assert c.timeout == min_timeout(n, d, c.hormone_period)
    assert c.quiet == min_quiet(n, d)
    assert c.probe_window == 1 + d and c.election_ids == n
    assert c.retransmit == n * d + 1 and c.circuit == n * d
    oracle = ControllerConfig(modules=n, delay=d, types=Source.ORACLE)
    assert oracle.hormone_period == min_period(n, d)  # no AC lag without AC


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"hormone_period": 3}, "hormone_period 3 is below 8"),
        ({"timeout": 5}, "timeout 5 is below 13"),
        ({"quiet": 6}, "quiet 6 is below 7"),
        ({"numbers": 1}, "numbers must be at least 2"),
        ({"ids": 1}, "ids 1"),
        ({"probe_window": 1}, "probe_window 1 is below"),
        ({"probe_confirm": 0}, "probe_confirm 0 is below 1"),
        ({"probe_period": 0}, "probe_period 0 is below 1"),
        ({"probe_confirm": 3, "hormone_period": 9}, r"below 10, .* \(AC's lag k·P \+ D = 4\)"),
        ({"modules": 1}, "modules must be at least 2"),
        ({"delay": -1}, "delay must not be negative"),
        ({"plans": Plan.toy(modules=4, steps=2)}, "is for 4 modules, not 6"),
        ({"advance": Advance.TIMER, "retransmit": 3}, "retransmit needs advance"),
    ],
)
def test_unsafe_combinations_are_refused_naming_the_field(changes: dict, match: str) -> None:
    with pytest.raises(ControllerError, match=match):
        ControllerConfig(**{"modules": 6, "delay": 1, **changes})


@pytest.mark.parametrize(("k", "d"), [(1, 1), (2, 1), (3, 2)])
def test_the_hormone_period_allows_for_acs_lag_with_hysteresis(k: int, d: int) -> None:
    c = ControllerConfig(modules=6, delay=d, probe_confirm=k)
    assert (
        c.hormone_period
        == min_period(6, d, lag=k * 1 + d)
        == min_period(6, d, lag=ac_lag(1, d, confirm=k))
    )
    assert c.timeout == min_timeout(6, d, c.hormone_period)
    stack = program(c)
    assert stack.layers[0].confirm == k  # type: ignore[attr-defined]


def test_the_lossy_profile_widens_the_window_and_confirms_twice() -> None:
    c = ControllerConfig.lossy(modules=6, delay=1)
    assert (c.probe_window, c.probe_confirm) == (13, 2) == (lossy_window(1, 1), LOSSY_CONFIRM)
    assert c.hormone_period == min_period(6, 1, lag=3)
    assert ControllerConfig.lossy(delay=2, probe_period=2).probe_window == 12 * 2 + 2
    assert ControllerConfig.lossy(probe_window=20).probe_window == 20  # a change wins
    assert ControllerConfig() == ControllerConfig(probe_window=2, probe_confirm=1)  # unchanged


def test_the_papers_program_is_not_checked_and_reads_everything_literally() -> None:
    paper = ControllerConfig.paper(modules=6, delay=1, timeout=2)
    assert paper.timeout == 2 and paper.advance is Advance.TIMER
    assert paper.fallthrough and paper.command_overrides and paper.roll_before_size
    assert not (paper.sequence or paper.announce or paper.check_size or paper.hold)


def test_the_program_has_every_layer_in_order_and_oracles_replace_three() -> None:
    assert program(ControllerConfig()).name == "+".join(LAYERS)
    fast = program(
        ControllerConfig(types=Source.ORACLE, sizes=Source.ORACLE, leaders=Source.ORACLE)
    )
    assert [layer.name for layer in fast.layers] == list(LAYERS[1:])
    assert isinstance(fast.layers[1], Given) and isinstance(fast.layers[2], Given)
    assert isinstance(program(ControllerConfig()).layers[2], Gated)


def test_the_state_of_one_layer_and_the_mode_can_be_read_from_a_module_state() -> None:
    stack = program(ControllerConfig(modules=3, delay=1))
    state = stack.initial()
    assert mode_of(stack, state) is Mode.IDLE
    assert isinstance(layer_state(stack, state, "recovery"), RecoveryState)
    assert layer_state(stack, state, "ringsize") is None  # gated and closed
    assert mode_of(stack, "not a module state") is None


def test_a_configuration_prints_as_plain_values_and_keeps_one_plan_per_side() -> None:
    left, right = Plan.toy(modules=3, steps=2), Plan.toy(modules=3, steps=2, side=Side.RIGHT)
    c = ControllerConfig(modules=3, plans={Side.LEFT: left, Side.RIGHT: right})
    assert c.plan_set() == {Side.LEFT: left, Side.RIGHT: right}
    data = c.as_dict()
    assert data["plans"] == "toy-3x2" and data["advance"] == "settle"
    assert c.but(settle=4).settle == 4 and c.but(settle=4).timeout == c.timeout
