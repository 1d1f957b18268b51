"""An explored model in the formats other tools read: Storm's DRN, PRISM's explicit files, DOT.

The Markov decision process of `protocol.checker.markov.Chain` -- states, each state's
choices, each choice's outcome distribution -- written with named state *labels* (the targets
of the questions asked of it) and named *reward models* (an integer per choice: rounds
started, ticks taken), so an independent engine can answer the same questions:

- `to_drn`: Storm's explicit DRN format, probabilities as exact fractions (``1/3``), every
  reward model as action rewards. Storm parses it exactly (``build_model_from_drn[Rational]``).
- `to_prism`: PRISM's explicit files (``.tra``, ``.sta``, ``.lab``, one ``.trew`` per reward
  model), probabilities in floating point, as PRISM reads them (``prism -importmodel``).
- `to_dot`: Graphviz for small graphs (refused above `DOT_LIMIT` states).
- `to_json`: everything above plus each state's text, for scripts.

Two conventions make the files mean what the chain means:

- a state without choices (a deadlock, or the channel-overflow state) stays where it is for
  ever (`markov`'s rule): it gets one choice looping to itself, paying nothing;
- an initial *distribution* (every module draws at power-up) becomes a fresh state 0 with one
  choice to it, paying nothing, so reachability and expected rewards are unchanged (a bound
  on the number of *steps* would shift by one; none is exported). With one initial state
  there is no extra state. `Exported.state_of` maps chain indices to exported ones.

Examples
--------
>>> from protocol.checker import explore
>>> from protocol.checker.markov import chain_of
>>> from specs.toys import agree, coins
>>> system, _ = coins(2)
>>> chain = chain_of(explore(system))
>>> model = export(chain, {"agree": chain.states_where(agree)}, {"ticks": lambda v, a: 1})
>>> print(to_drn(model).splitlines()[1])
@type: DTMC
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from protocol.checker.markov import Chain
from protocol.checker.rewards import Paid, Reward, rewards_of

__all__ = [
    "DOT_LIMIT",
    "ExportError",
    "Exported",
    "export",
    "to_dot",
    "to_drn",
    "to_json",
    "to_prism",
]

DOT_LIMIT = 2000
"""Most states `to_dot` draws: beyond, Graphviz output is unreadable and slow to lay out."""

_LOOP = "(no action: stays)"
"""The action name of the self-loop a state without choices gets."""


class ExportError(ValueError):
    """A model that cannot be written as asked (a bad label name, too large for DOT...)."""


@dataclass(frozen=True)
class Row:
    """One exported choice: its action's text, its rewards (one per model) and outcomes."""

    action: str
    rewards: tuple[int, ...]
    outcomes: tuple[tuple[Fraction, int], ...]


@dataclass(frozen=True)
class Exported:
    """The chain renumbered for export, with its labels and reward models."""

    rows: tuple[tuple[Row, ...], ...]
    """Every exported state's choices (state 0 is the initial one)."""
    labels: Mapping[str, frozenset[int]]
    """Label name -> exported states carrying it (``init`` is implicit: state 0)."""
    rewards: tuple[str, ...]
    """Reward model names, in the order of `Row.rewards`."""
    texts: tuple[str, ...]
    """Each exported state described in words."""
    state_of: tuple[int, ...]
    """Chain index -> exported index."""

    @property
    def states(self) -> int:
        return len(self.rows)

    @property
    def choices(self) -> int:
        return sum(len(r) for r in self.rows)

    @property
    def transitions(self) -> int:
        return sum(len(c.outcomes) for r in self.rows for c in r)

    @property
    def is_dtmc(self) -> bool:
        return all(len(r) == 1 for r in self.rows)


def _check_name(name: str, kind: str) -> None:
    if not name or not (name[0].isalpha() or name[0] == "_") or not name.replace("_", "").isalnum():
        raise ExportError(
            f"{kind} {name!r}: names are letters, digits and _, starting with a letter"
        )
    if name in ("init", "deadlock"):
        raise ExportError(f"{kind} {name!r} is reserved by PRISM and Storm")


def export(
    chain: Chain,
    labels: Mapping[str, Iterable[int]],
    rewards: Mapping[str, Reward | Paid] | None = None,
) -> Exported:
    """Renumber ``chain`` for export with ``labels`` (name -> chain states) and ``rewards``
    (name -> a reward function or rewards already computed by `rewards_of`)."""
    rewards = dict(rewards or {})
    for name in labels:
        _check_name(name, "label")
    for name in rewards:
        _check_name(name, "reward model")
    paid = [rewards_of(chain, r) for r in rewards.values()]
    fresh = not (len(chain.initial) == 1 and chain.initial[0][0] == 1)
    offset = 1 if fresh else 0
    state_of = tuple(i + offset for i in range(chain.states))
    rows: list[tuple[Row, ...]] = []
    texts: list[str] = []
    if fresh:
        start = Row("start", (0,) * len(paid), tuple((p, state_of[i]) for p, i in chain.initial))
        rows.append((start,))
        texts.append("before power-up: the initial distribution")
    model = chain.model
    for i, choices in enumerate(chain.choices):
        key = chain.keys[i]
        if not choices:
            rows.append((Row(_LOOP, (0,) * len(paid), ((Fraction(1), state_of[i]),)),))
        else:
            rows.append(
                tuple(
                    Row(
                        model.describe_action(key, c.action),
                        tuple(p[i][j] for p in paid),
                        tuple((q, state_of[t]) for q, t in c.outcomes),
                    )
                    for j, c in enumerate(choices)
                )
            )
        texts.append(model.describe_state(key))
    if not fresh and chain.initial[0][1] != 0:
        raise ExportError("a single initial state must be state 0 (the explorer numbers it first)")
    return Exported(
        tuple(rows),
        {name: frozenset(state_of[i] for i in states) for name, states in labels.items()},
        tuple(rewards),
        tuple(texts),
        state_of,
    )


def _stays(row: tuple[Row, ...]) -> bool:
    """A state that had no choice (a deadlock), given its self-loop by `export`."""
    return len(row) == 1 and row[0].action == _LOOP


def _state_labels(model: Exported) -> list[list[str]]:
    out: list[list[str]] = [[] for _ in range(model.states)]
    for name, states in model.labels.items():
        for s in states:
            out[s].append(name)
    return out


# -- DRN (Storm) ---------------------------------------------------------------------------------
def to_drn(model: Exported, comment: str = "exported by rolltrack") -> str:
    """Storm's explicit DRN text: exact fractions, every reward model as action rewards."""
    kind = "DTMC" if model.is_dtmc else "MDP"
    lines = [f"// {line}" for line in comment.splitlines()] or ["//"]
    lines += [f"@type: {kind}", "@parameters", ""]
    if model.rewards:
        lines += ["@reward_models", " ".join(model.rewards)]
    lines += ["@nr_states", str(model.states), "@nr_choices", str(model.choices), "@model"]
    state_labels = _state_labels(model)
    for s, row in enumerate(model.rows):
        names = (["init"] if s == 0 else []) + state_labels[s]
        lines.append(f"state {s}" + "".join(f" {n}" for n in names))
        for j, choice in enumerate(row):
            reward = f" [{', '.join(map(str, choice.rewards))}]" if model.rewards else ""
            lines.append(f"\taction {j if kind == 'MDP' else 0}{reward}")
            lines += [f"\t\t{t} : {p}" for p, t in choice.outcomes]
    return "\n".join(lines) + "\n"


# -- PRISM explicit files --------------------------------------------------------------------------
def to_prism(model: Exported) -> dict[str, str]:
    """PRISM's explicit model: file suffix (``.tra``, ``.sta``, ``.lab``, ``.<reward>.trew``)
    -> text. Probabilities are written as floating point (17 significant digits)."""
    mdp = not model.is_dtmc
    tra = [
        f"{model.states} {model.choices} {model.transitions}"
        if mdp
        else f"{model.states} {model.transitions}"
    ]
    for s, row in enumerate(model.rows):
        for j, c in enumerate(row):
            for p, t in c.outcomes:
                prefix = f"{s} {j}" if mdp else f"{s}"
                tra.append(f"{prefix} {t} {float(p):.17g}")
    sta = ["(s)"] + [f"{s}:({s})" for s in range(model.states)]
    names = ["init", "deadlock", *model.labels]
    lab = [" ".join(f'{i}="{n}"' for i, n in enumerate(names))]
    index = {n: i for i, n in enumerate(names)}
    state_labels = _state_labels(model)
    for s in range(model.states):
        here = ([index["init"]] if s == 0 else []) + [index[n] for n in state_labels[s]]
        if _stays(model.rows[s]):
            here.append(index["deadlock"])
        if here:
            lab.append(f"{s}: " + " ".join(map(str, sorted(here))))
    files = {".tra": "\n".join(tra) + "\n", ".sta": "\n".join(sta) + "\n"}
    files[".lab"] = "\n".join(lab) + "\n"
    for r, name in enumerate(model.rewards):
        paying = [
            (s, j, t, c.rewards[r])
            for s, row in enumerate(model.rows)
            for j, c in enumerate(row)
            if c.rewards[r]
            for _, t in c.outcomes
        ]
        header = (
            f"{model.states} {model.choices} {len(paying)}"
            if mdp
            else f"{model.states} {len(paying)}"
        )
        body = [f"{s} {j} {t} {v}" if mdp else f"{s} {t} {v}" for s, j, t, v in paying]
        files[f".{name}.trew"] = "\n".join([header, *body]) + "\n"
    return files


# -- DOT and JSON ----------------------------------------------------------------------------------
def _dot_text(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def to_dot(model: Exported) -> str:
    """Graphviz: a node per state (its labels), an edge per outcome (action, probability)."""
    if model.states > DOT_LIMIT:
        raise ExportError(
            f"DOT draws at most {DOT_LIMIT:,} states (this model has {model.states:,}): "
            "use --format drn, prism or json"
        )
    state_labels = _state_labels(model)
    lines = ["digraph model {", "  node [shape=box, fontname=monospace, fontsize=9];"]
    for s in range(model.states):
        names = ",".join(state_labels[s])
        style = ", style=bold" if s == 0 else ""
        lines.append(f'  s{s} [label="{s}{" " + names if names else ""}"{style}];')
    for s, row in enumerate(model.rows):
        for c in row:
            for p, t in c.outcomes:
                tag = c.action if p == 1 else f"{c.action} {p}"
                lines.append(f'  s{s} -> s{t} [label="{_dot_text(tag)}"];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def to_json(model: Exported) -> str:
    """Every state with its text and labels, every choice with its action, rewards and
    outcomes (probabilities as exact fraction strings)."""
    state_labels = _state_labels(model)
    data: dict[str, Any] = {
        "format": "rolltrack/model",
        "version": 1,
        "type": "dtmc" if model.is_dtmc else "mdp",
        "initial": 0,
        "rewards": list(model.rewards),
        "labels": {name: sorted(states) for name, states in model.labels.items()},
        "states": [
            {
                "id": s,
                "text": model.texts[s],
                "labels": state_labels[s],
                "choices": [
                    {
                        "action": c.action,
                        "rewards": dict(zip(model.rewards, c.rewards, strict=True)),
                        "outcomes": [{"to": t, "probability": str(p)} for p, t in c.outcomes],
                    }
                    for c in row
                ],
            }
            for s, row in enumerate(model.rows)
        ],
    }
    return json.dumps(data, indent=1) + "\n"
