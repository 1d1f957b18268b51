"""Traces as structured, replayable JSON: what ``check --format json``, ``simulate --save`` and
``replay`` read and write.

A trace is written step by step: the action (its kind and integer arguments, as the model
names them, plus its text), the probability of the outcome taken, the index of that outcome
among the action's branches (of the initial distribution for step 0), and the state reached
as data -- each module's local state (dataclasses as objects, enums by value, tuples as
lists), the messages in flight and the state's text. `replay` rebuilds the trace on a model
from the actions and branch indices alone and refuses (`TraceError`) when a step does not
exist or leads elsewhere than recorded: the model has changed since the trace was written.

Examples
--------
>>> from protocol.checker import always, check
>>> from specs.toys import token_ring
>>> system, _ = token_ring(3, keep=True)
>>> result = check(system, [always("one token", lambda v: len(v.in_flight()) <= 1)])
>>> data = trace_json(system, result.discoveries["one token"].trace)
>>> [step["action"]["kind"] if step["action"] else None for step in data["steps"]]
[None, 'tick', 'tick']
>>> replay(system, data).keys == result.discoveries["one token"].trace.keys
True
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from protocol.checker.model import Action, Model
from protocol.checker.trace import Step, Trace, TraceError

__all__ = ["FORMAT", "plain", "replay", "trace_json"]

FORMAT = "rolltrack/trace"
"""The ``format`` field of a trace file (version 1)."""


def plain(value: Any) -> Any:
    """``value`` as JSON data: dataclasses and named tuples as objects, enums by value, tuples
    and sets as lists, fractions as strings; anything else by its text."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, enum.Enum):
        return plain(value.value)
    if isinstance(value, Fraction):
        return str(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple) and hasattr(value, "_asdict"):  # a NamedTuple
        return {k: plain(v) for k, v in value._asdict().items()}
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, frozenset | set):
        return sorted((plain(v) for v in value), key=repr)
    if isinstance(value, tuple | list):
        return [plain(v) for v in value]
    return str(value)


def _state(model: Model, key: Any) -> dict[str, Any]:
    view = model.view(key)
    out: dict[str, Any] = {}
    modules = getattr(view, "modules", None)
    if modules is not None:
        out["modules"] = plain(modules)
    in_flight = getattr(view, "in_flight", None)
    if callable(in_flight):
        out["in_flight"] = [
            {"from": str(src), "to": str(dst), "message": plain(msg)}
            for src, dst, msg in in_flight()
        ]
    out["text"] = model.describe_state(key)
    return out


def _branch(branches: Any, key: Any) -> int:
    for index, (_, k) in enumerate(branches):
        if k == key:
            return index
    raise TraceError("a trace step leads to no branch of its action")


def trace_json(model: Model, trace: Trace) -> dict[str, Any]:
    """The trace as JSON data (see the module docstring)."""
    steps: list[dict[str, Any]] = []
    previous: Any = None
    for step in trace.steps:
        if step.action is None:
            branch = _branch(model.initial(), step.key)
            action = None
        else:
            successors = dict(model.successors(previous))
            branch = _branch(successors[step.action], step.key)
            action = {
                "kind": step.action.kind,
                "a": step.action.a,
                "b": step.action.b,
                "text": model.describe_action(previous, step.action),
            }
        steps.append(
            {
                "action": action,
                "probability": str(step.probability),
                "branch": branch,
                "state": _state(model, step.key),
            }
        )
        previous = step.key
    return {"format": FORMAT, "version": 1, "loop_start": trace.loop_start, "steps": steps}


def replay(model: Model, data: Mapping[str, Any]) -> Trace:
    """Rebuild a trace written by `trace_json` on ``model``; `TraceError` if it does not fit."""
    if data.get("format") != FORMAT:
        raise TraceError(f"not a rolltrack trace (format {data.get('format')!r})")
    steps = data.get("steps")
    if not isinstance(steps, list) or not steps:
        raise TraceError("a trace needs at least its initial state")
    trace = Trace(loop_start=data.get("loop_start"))
    key: Any = None
    for number, step in enumerate(steps):
        try:
            if number == 0:
                branches = model.initial()
                action = None
            else:
                kind, a, b = step["action"]["kind"], step["action"]["a"], step["action"]["b"]
                action = Action(kind, a, b)
                successors = dict(model.successors(key))
                if action not in successors:
                    raise TraceError(f"step {number}: {step['action']['text']} is not enabled")
                branches = successors[action]
            probability, key = branches[int(step["branch"])]
        except (KeyError, IndexError, TypeError, ValueError) as err:
            raise TraceError(f"step {number}: malformed or out of range ({err})") from None
        text = step.get("state", {}).get("text")
        if text is not None and model.describe_state(key) != text:
            raise TraceError(f"step {number} reaches another state than recorded")
        trace.steps.append(Step(action, probability, key))
    return trace
