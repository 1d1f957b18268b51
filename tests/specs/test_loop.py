"""Loop-detection models: the oracle, environments, ground truth, and the command line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from protocol.automaton import Automaton, Event, Outcomes, Send, Update, stay, uniform
from protocol.checker import check
from protocol.groundtruth import ConnectionType
from protocol.hormone import HormoneState
from protocol.topology import Link, Port, Topology
from sim.cli import main
from specs.loop import (
    LOOP_TRUTH,
    NO_FALSE_LOOP,
    OracleSystem,
    chain,
    hormone_system,
    in_flight_hormones,
    loop_environment,
    oriented_type,
    ring,
    truth_of,
)
from specs.loop_params import LoopParams, Reading, hormone

FT, BK, FT_BK = ConnectionType.FT, ConnectionType.BK, ConnectionType.FT_BK


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def kinds(view: Any) -> list[ConnectionType]:
    return [s.kind for s in view.modules if isinstance(s, HormoneState)]


def test_the_oracle_tells_every_module_its_type_at_start_and_after_each_change() -> None:
    params = LoopParams.smallest(3, delay=1)
    system = hormone_system(chain(3), hormone(Reading.FIXED, params), delay=1, changes=1)
    (_, start), *_ = system.initial()
    assert kinds(system.view(start)) == [BK, FT_BK, FT]
    attach = next(b for a, b in system.successors(start) if a.kind == "attach")
    assert kinds(system.view(attach[0][1])) == [FT_BK, FT_BK, FT_BK]


def test_oriented_types_count_only_front_back_links() -> None:
    t = Topology.parse("0.B-1.F 1.B-2.B 2.F-3.F")
    assert [str(oriented_type(t, m)) for m in range(4)] == ["BK", "FT", "none", "none"]
    assert truth_of(t).types == (BK, FT_BK, FT_BK, FT)
    assert truth_of(t).in_loop == truth_of(t).on_cycle == (False,) * 4


class _Coin(Automaton[int]):
    def initial(self) -> int:
        return 0

    def step(self, state: int, event: Event) -> Outcomes[int]:
        if isinstance(event, Update):
            return uniform([(0, ()), (1, (Send(Port.BACK, "x"),))])
        return stay(state)


def test_an_oracle_update_that_is_random_or_sends_is_refused() -> None:
    with pytest.raises(ValueError, match="one outcome and send nothing"):
        OracleSystem(chain(2), _Coin()).initial()


def test_chains_may_close_and_cycles_may_open() -> None:
    env = loop_environment(chain(4), 2)
    assert env.attach == (Link.parse("3.B-0.F"),) and env.detach == env.attach
    anywhere = loop_environment(chain(4), 2, anywhere=True)
    assert len(anywhere.detach) == 4
    assert set(loop_environment(ring(4), 1).detach) == set(ring(4).links)
    mis = loop_environment(Topology.parse("0.F-1.F 1.B-2.F"), 1)
    assert mis.attach == (Link.parse("0.B-2.B"),)
    assert loop_environment(chain(3), 0).quiet and loop_environment(chain(1), 1).quiet


def test_a_two_module_chain_closes_into_a_two_module_ring() -> None:
    params = LoopParams.smallest(2, delay=1)
    system = hormone_system(chain(2), hormone(Reading.FIXED, params), delay=1, changes=1)
    result = check(system, [])
    assert result.complete and len(system.links) == 2


def test_state_counts_are_pinned() -> None:
    counts = {}
    for reading in Reading:
        params = LoopParams.smallest(3, delay=1)
        system = hormone_system(
            chain(3),
            hormone(reading, params),
            delay=1,
            changes=2,
            oriented=reading is Reading.FIXED,
        )
        counts[reading.value] = check(system, []).states
    assert counts == {"paper": 768, "fixed": 389}


def test_hormones_in_flight_are_counted_alone_and_in_a_stack() -> None:
    params = LoopParams.smallest(3, delay=1).but(period=1)
    system = hormone_system(chain(3), hormone(Reading.FIXED, params), delay=1)
    exp = check(system, []).exploration
    assert exp is not None
    assert max(in_flight_hormones(system.view(k)) for k in exp.graph.keys) == 3


# -- the command line ------------------------------------------------------------------------------
def test_check_loop_runs_the_paper_by_default_and_prints_the_violations(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    chart = tmp_path / "loop.svg"
    code, out, _ = run(capsys, "check", "loop", "-n", "3", "--trace", str(chart))
    assert code == 1 and "paper reading" in out and "violated" in out
    assert "IN-LOOP" in out and chart.read_text().startswith("<svg")


def test_check_loop_fixed_holds_and_json_names_the_properties(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "check", "loop", "-n", "3", "--protocol", "fixed")
    assert code == 0, out
    code, out, _ = run(
        capsys,
        "check",
        "loop",
        "-n",
        "3",
        "--protocol",
        "fixed",
        "--changes",
        "0",
        "--format",
        "json",
    )
    data = json.loads(out)
    assert code == 0 and data["properties"][NO_FALSE_LOOP]["status"] == "holds"
    assert data["properties"][LOOP_TRUTH]["status"] == "holds"


def test_check_loop_variants_are_caught(capsys: pytest.CaptureFixture[str]) -> None:
    for variant in ("short-timeout", "wrong-port", "wrong-reset"):
        code, out, _ = run(
            capsys, "check", "loop", "-n", "4", "--changes", "0", "--variant", variant
        )
        assert code == 1 and f"{NO_FALSE_LOOP}" in out, variant
    code, out, _ = run(
        capsys, "check", "loop", "-n", "3", "--changes", "1", "--variant", "no-number"
    )
    assert code == 1 and "lasso" in out


def test_check_loop_with_ac_probes_and_explicit_parameters(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(
        capsys, "check", "loop", "-n", "2", "--protocol", "fixed", "--ac", "1", "--changes", "0"
    )
    assert code == 0 and "AC probes" in out and "G=4" in out
    code, out, _ = run(
        capsys,
        "check",
        "loop",
        "--topology",
        "0.B-1.F 1.B-2.F",
        "-G",
        "3",
        "-T",
        "4",
        "--protocol",
        "fixed",
        "--changes",
        "0",
    )
    assert code == 1 and "T=4" in out


@pytest.mark.parametrize(
    "argv",
    [
        ("check", "loop", "--timeout", "0"),
        ("check", "loop", "--network", "lossy"),
        ("check", "loop", "--changes", "-1"),
        ("check", "loop", "--memory", "2", "--numbers", "2", "--protocol", "fixed"),
        ("check", "ac", "--period", "0"),
        ("topologies", "-n", "3", "--ports", "F,B", "--check", "nothing"),
        ("topologies", "-n", "3", "--ports", "F,B", "--check", "loop", "--param", "timeout"),
        ("topologies", "-n", "3", "--ports", "F,B", "--check", "loop", "--param", "x=1"),
        ("topologies", "-n", "3", "--ports", "F,B", "--check", "loop", "--param", "timeout=a"),
        ("topologies", "-n", "3", "--ports", "F,B", "--check", "loop", "--param", "changes=1"),
        ("topologies", "-n", "2", "--check", "ac", "--param", "changes=1"),
        ("topologies", "-n", "2", "--check", "loop", "--param", "anywhere=maybe"),
        ("check", "loop", "--modules", "3", "--topology", "0.B-1.F"),
        ("check", "loop", "--topology", ""),
        ("check", "loop", "--ac", "0"),
        ("check", "loop", "--ac", "1", "--anywhere"),
        ("check", "loop", "--window", "2"),
        ("check", "loop", "--delay", "2", "--network", "deadline=1"),
        ("check", "loop", "--max-states", "0"),
        ("check", "loop", "--max-seconds", "-1"),
        ("check", "loop", "--trace", "/no/such/folder/x.svg"),
        ("check", "ac", "--trace", "/no/such/folder/x.svg"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...]
) -> None:
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.startswith("rolltrack: error:") and len(err.splitlines()) == 1


def test_a_chain_that_can_only_close_mis_oriented_need_not_declare_a_loop(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # Closing joins BACK to BACK: no rolling loop can form, so the fixed reading declaring
    # none is right, not vacuous; a chain that closes into a rolling loop keeps the witness.
    code, out, _ = run(
        capsys, "check", "loop", "--topology", "0.F-1.F 1.B-2.F 2.B-3.F", "--protocol", "fixed"
    )
    assert code == 0 and "declares a loop" not in out
    code, out, _ = run(capsys, "check", "loop", "-n", "3", "--protocol", "fixed")
    assert code == 0 and "a module declares a loop" in out


def test_a_run_stopped_by_a_limit_exits_3_not_0(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "check", "loop", "-n", "3", "--max-states", "100")
    assert code == 3 and "INCOMPLETE" in out and "undecided" in err


def test_check_loop_with_ac_takes_an_explicit_window(capsys: pytest.CaptureFixture[str]) -> None:
    argv = [
        "check",
        "loop",
        "-n",
        "2",
        "--protocol",
        "fixed",
        "--ac",
        "1",
        "--changes",
        "0",
        "--window",
        "1",
    ]
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "AC probes P=1 W=1" in out and "states 355 " in out
    code, out, _ = run(capsys, "check", "loop", "-n", "2", "--protocol", "fixed", "--ac", "1")
    assert "AC probes P=1 W=2" in out  # the default window is P + D


def test_check_ac_holds_with_a_window_of_p_plus_d_and_fails_below(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert run(capsys, "check", "ac", "-n", "3")[0] == 0
    code, out, _ = run(capsys, "check", "ac", "-n", "2", "--window", "1")
    assert code == 1 and "AC ports match the links" in out


def test_topologies_check_loop_streams_verdicts_and_a_summary(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, out, _ = run(capsys, "topologies", "-n", "4", "--ports", "F,B", "--check", "loop")
    lines = out.splitlines()
    assert code == 1 and len(lines) == 15
    assert lines[-1] == "configurations checked 14, verdicts correct 1, violations 13"
    code, out, _ = run(
        capsys,
        "topologies",
        "-n",
        "4",
        "--ports",
        "F,B",
        "--check",
        "loop",
        "--param",
        "protocol=fixed",
    )
    assert code == 0 and out.splitlines()[-1].endswith("verdicts correct 14, violations 0")


def test_topologies_check_as_json_and_for_ac(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(
        capsys,
        "topologies",
        "-n",
        "3",
        "--ports",
        "F,B",
        "--check",
        "loop",
        "--format",
        "json",
        "--param",
        "protocol=fixed",
        "--delay",
        "2",
    )
    data = json.loads(out)
    assert code == 0 and len(data) == 6 and all(r["check"]["correct"] for r in data)
    assert "configurations checked 6" in err
    code, out, _ = run(capsys, "topologies", "-n", "2", "--check", "ac", "--limit", "5")
    assert code == 0 and out.splitlines()[-1] == (
        "configurations checked 5, verdicts correct 5, violations 0"
    )
