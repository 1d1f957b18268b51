"""The exported files say what the chain says: counts, distributions, labels, conventions."""

from __future__ import annotations

import json
from fractions import Fraction

import pytest

from protocol.checker import explore
from protocol.checker.export import (
    Exported,
    ExportError,
    export,
    to_dot,
    to_drn,
    to_json,
    to_prism,
)
from protocol.checker.markov import Chain, chain_of
from specs.toys import agree, coins


def _coins(n: int = 2) -> Chain:
    system, _ = coins(n)
    return chain_of(explore(system))


def _drn_rows(text: str) -> dict[int, list[list[tuple[int, Fraction]]]]:
    """Parse our own DRN back: state -> choices -> (target, probability)."""
    rows: dict[int, list[list[tuple[int, Fraction]]]] = {}
    state = -1
    for line in text.splitlines():
        if line.startswith("state "):
            state = int(line.split()[1])
            rows[state] = []
        elif line.startswith("\taction"):
            rows[state].append([])
        elif line.startswith("\t\t"):
            target, p = line.strip().split(" : ")
            rows[state][-1].append((int(target), Fraction(p)))
    return rows


def test_an_initial_distribution_becomes_a_fresh_state_paying_nothing() -> None:
    chain = _coins()
    assert len(chain.initial) == 4  # two coins flipped at power-up
    model = export(chain, {"agree": chain.states_where(agree)}, {"ticks": lambda v, a: 1})
    assert model.states == chain.states + 1
    (start,) = model.rows[0]
    assert start.rewards == (0,)
    assert sorted(t for _, t in start.outcomes) == sorted(
        model.state_of[i] for _, i in chain.initial
    )
    assert sum(p for p, _ in start.outcomes) == 1
    assert model.labels["agree"] == frozenset(model.state_of[i] for i in chain.states_where(agree))


def test_every_choice_of_the_drn_is_a_distribution_and_the_counts_match() -> None:
    chain = _coins(3)
    model = export(chain, {"agree": chain.states_where(agree)}, {"ticks": lambda v, a: 1})
    text = to_drn(model, "two lines\nof comment")
    assert text.startswith("// two lines\n// of comment\n@type: DTMC\n")
    lines = text.splitlines()
    assert lines[lines.index("@nr_states") + 1] == str(model.states)
    assert lines[lines.index("@nr_choices") + 1] == str(model.choices)
    rows = _drn_rows(text)
    assert sorted(rows) == list(range(model.states))
    assert all(sum(p for _, p in choice) == 1 for row in rows.values() for choice in row)
    assert "state 0 init" in lines
    assert sum(line.endswith(" agree") for line in lines) == len(model.labels["agree"]) == 2


def test_a_state_without_choices_stays_for_ever_and_prism_calls_it_a_deadlock() -> None:
    from specs.loop import chain as chain_topology
    from specs.loop import hormone_system
    from specs.loop_params import LoopParams, Reading, hormone

    params = LoopParams.smallest(3, delay=1)
    system = hormone_system(chain_topology(3), hormone(Reading.PAPER, params), delay=1)
    mdp = chain_of(explore(system, edges=False))
    dead = [i for i, row in enumerate(mdp.choices) if not row]
    model = export(mdp, {})
    files = to_prism(model)
    tra = files[".tra"].splitlines()
    assert tra[0] == f"{model.states} {model.choices} {model.transitions}"
    assert len(tra) == model.transitions + 1
    sums: dict[tuple[str, str], float] = {}
    for line in tra[1:]:
        s, c, _, p = line.split()
        sums[s, c] = sums.get((s, c), 0.0) + float(p)
    assert all(abs(v - 1) < 1e-12 for v in sums.values())
    lab = files[".lab"].splitlines()
    assert lab[0] == '0="init" 1="deadlock"'
    deadlocks = {int(line.split(":")[0]) for line in lab[1:] if line.endswith(" 1")}
    assert deadlocks == {model.state_of[i] for i in dead}
    for i in dead:
        (loop,) = model.rows[model.state_of[i]]
        assert loop.outcomes == ((Fraction(1), model.state_of[i]),)


def test_transition_rewards_are_written_per_reward_model() -> None:
    chain = _coins()
    model = export(chain, {}, {"ticks": lambda v, a: 1, "none": lambda v, a: 0})
    files = to_prism(model)
    assert set(files) == {".tra", ".sta", ".lab", ".ticks.trew", ".none.trew"}
    assert files[".none.trew"].splitlines() == [f"{model.states} 0"]
    # every transition but the fresh initial state's pays one tick
    ticks = files[".ticks.trew"].splitlines()
    assert len(ticks) - 1 == model.transitions - len(model.rows[0][0].outcomes)


@pytest.mark.parametrize("name", ["", "init", "deadlock", "9lives", "has space", 'q"uote'])
def test_a_name_prism_or_storm_cannot_read_is_refused(name: str) -> None:
    with pytest.raises(ExportError):
        export(_coins(), {name: frozenset()})
    with pytest.raises(ExportError):
        export(_coins(), {}, {name: lambda v, a: 0})


def test_json_holds_every_state_choice_and_exact_probability() -> None:
    chain = _coins()
    model = export(chain, {"agree": chain.states_where(agree)})
    data = json.loads(to_json(model))
    assert (data["format"], data["type"], data["initial"]) == ("rolltrack/model", "dtmc", 0)
    assert len(data["states"]) == model.states
    for state in data["states"]:
        for choice in state["choices"]:
            assert sum(Fraction(o["probability"]) for o in choice["outcomes"]) == 1
    assert data["labels"]["agree"] == sorted(model.labels["agree"])


def test_dot_draws_small_graphs_and_refuses_large_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    model: Exported = export(_coins(), {"agree": frozenset()})
    dot = to_dot(model)
    assert dot.startswith("digraph model {") and dot.count("->") == model.transitions
    monkeypatch.setattr("protocol.checker.export.DOT_LIMIT", model.states - 1)
    with pytest.raises(ExportError, match="DOT draws at most"):
        to_dot(model)
