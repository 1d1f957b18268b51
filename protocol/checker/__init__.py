"""The exhaustive checker: BFS with symmetry, liveness under weak fairness, traces, Markov.

Examples
--------
>>> from protocol.checker import always, check
>>> from protocol.checker.model import Action
>>> from fractions import Fraction
>>> class Counter:  # a 3-state cycle written directly against the Model protocol
...     def initial(self): return [(Fraction(1), 0)]
...     def successors(self, k): return [(Action("inc"), [(Fraction(1), (k + 1) % 3)])]
...     def fairness(self, k, a): return "inc"
...     def environmental(self, a): return False
...     def view(self, k): return k
...     def describe_action(self, k, a): return "inc"
...     def describe_state(self, k): return str(k)
>>> result = check(Counter(), [always("small", lambda v: v < 2)])
>>> result.discoveries["small"].status, len(result.discoveries["small"].trace)
('violated', 2)
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from protocol.checker.bfs import Bounds, Discovery, Exploration, Result, explore, peak_rss_mb
from protocol.checker.frontier import CoreError
from protocol.checker.liveness import check_liveness
from protocol.checker.model import OVERFLOW, Action, Model
from protocol.checker.por import PartialOrder, ReductionError
from protocol.checker.properties import (
    Kind,
    Property,
    always,
    deadlock,
    eventually,
    sometimes,
    stabilises,
)
from protocol.checker.symmetry import Symmetry, SymmetryError
from protocol.checker.trace import Trace, render_text, trace_to
from protocol.guard import Interrupted
from protocol.guard import interrupted as guard_interrupted

__all__ = [
    "Action",
    "Bounds",
    "Discovery",
    "Exploration",
    "Kind",
    "Model",
    "PartialOrder",
    "Property",
    "ReductionError",
    "Result",
    "Symmetry",
    "SymmetryError",
    "Trace",
    "always",
    "check",
    "deadlock",
    "eventually",
    "explore",
    "render_text",
    "sometimes",
    "stabilises",
]


def check(
    model: Model,
    properties: Sequence[Property],
    *,
    bounds: Bounds | None = None,
    symmetry: bool | Symmetry = False,
    edges: bool | None = None,
    progress: Callable[[int, int], None] | None = None,
    reduction: str | PartialOrder | None = None,
    store: str | None = None,
    workers: int = 1,
    core: str | None = None,
) -> Result:
    """Explore ``model`` and decide every property; see `Result` for what comes back.

    Ctrl-C (during the search or the liveness phase) raises `protocol.guard.Interrupted`
    carrying the partial `Result`: what was decided, the rest ``unknown``.

    ``symmetry=True`` reduces by the automorphism group computed for a
    `protocol.system.System`; a `Symmetry` may be passed instead. Properties are tested for
    symmetry on the states visited, and a `SymmetryError` is raised if one breaks it.

    ``reduction="por"`` explores through ample sets (`protocol.checker.por`): safety only
    (a `ReductionError` for a liveness property), every verdict kept, traces real but
    possibly longer than the shortest; a `PartialOrder` may be passed instead.

    ``store`` names where visited states are kept (`protocol.checker.store.STORES`; default
    `protocol.checker.bfs.STORE`): both give the same states, verdicts and traces, the flat
    one in about a third of the memory.

    ``workers`` > 1 runs the breadth-first search in that many processes, the states
    partitioned by hash (`protocol.checker.parallel`): safety properties only, the same
    states, transitions, depth and verdicts, shortest counterexamples of the same length, no
    exploration kept in the result; what it cannot run is refused with a
    `protocol.checker.parallel.ParallelError` naming the field.

    ``core`` says how states are expanded in one process (`protocol.checker.frontier.CORES`;
    default `protocol.checker.bfs.CORE`): ``numpy`` (whole runs of a level as arrays, for
    plain `protocol.system.System` models on the safety fast path; anything else refused with
    a `protocol.checker.frontier.CoreError` naming the field), ``python``, or ``auto`` (numpy
    where it applies): the same states, verdicts and trace lengths (without symmetry the
    same traces; under it the cores may keep other members of the same orbits).
    """
    if workers != 1 and core == "numpy":
        raise CoreError("`core` numpy runs in one process: `workers` must be 1")
    if workers != 1:
        return _check_parallel(
            model,
            properties,
            workers=workers,
            bounds=bounds,
            symmetry=symmetry,
            progress=progress,
            refused={"edges": edges, "reduction": reduction, "store": store},
            core=core,
        )
    por: PartialOrder | None
    if reduction is None or reduction == "none":
        por = None
    elif isinstance(reduction, PartialOrder):
        por = reduction
    elif reduction == "por":
        por = PartialOrder(model, properties)
    else:
        raise ReductionError(f"unknown reduction {reduction!r} (none, por)")
    sym: Symmetry | None
    if isinstance(symmetry, Symmetry):
        sym = symmetry
    elif symmetry:
        from protocol.system import System

        if not isinstance(model, System):
            raise SymmetryError("symmetry=True needs a System model (or pass a Symmetry)")
        sym = Symmetry(model)
    else:
        sym = None
    try:
        exp = explore(
            model,
            properties,
            bounds=bounds or Bounds(),
            symmetry=sym,
            edges=edges,
            progress=progress,
            reduction=por,
            store=store,
            core=core,
        )
    except Interrupted as stop:
        partial = stop.partial
    else:
        return _result(exp, properties, sym)
    _result(partial, properties, sym, interrupted=True)  # raises Interrupted with the result
    raise AssertionError("unreachable")


def _check_parallel(
    model: Model,
    properties: Sequence[Property],
    *,
    workers: int,
    bounds: Bounds | None,
    symmetry: bool | Symmetry,
    progress: Callable[[int, int], None] | None,
    refused: dict[str, Any],
    core: str | None,
) -> Result:
    """`check` by ``workers`` processes (``refused``: the options it refuses when set;
    ``core``: how the workers expand, auto taking the numpy core where it applies)."""
    from protocol.checker.parallel import ParallelError, check_parallel, refusal

    why = refusal(model, properties, workers=workers, **refused)
    if why is not None:
        raise ParallelError(why)
    sym: Symmetry | None = symmetry if isinstance(symmetry, Symmetry) else None
    if symmetry is True:
        from protocol.system import System

        if not isinstance(model, System):
            raise SymmetryError("symmetry=True needs a System model (or pass a Symmetry)")
        sym = Symmetry(model)
    return check_parallel(
        model,
        properties,
        workers=workers,
        bounds=bounds,
        symmetry=sym,
        progress=progress,
        core=core,
    )


def _result(
    exp: Exploration,
    properties: Sequence[Property],
    sym: Symmetry | None,
    *,
    interrupted: bool = False,
) -> Result:
    found = dict(exp.discoveries)
    for prop in properties:
        if prop.name in found:
            continue
        if interrupted:
            found[prop.name] = Discovery(prop.name, prop.kind, "unknown", detail="interrupted")
            continue
        try:
            found[prop.name] = _decide(exp, prop)
        except KeyboardInterrupt:  # in the liveness phase: keep what is decided
            guard_interrupted()
            exp.complete, exp.stopped, interrupted = False, "interrupted", True
            found[prop.name] = Discovery(prop.name, prop.kind, "unknown", detail="interrupted")
    result = Result(
        states=len(exp.graph),
        transitions=exp.transitions,
        depth=exp.depth,
        seconds=exp.seconds,
        complete=exp.complete,
        stopped=exp.stopped,
        peak_rss_mb=peak_rss_mb(),
        stored_bytes=exp.graph.stored_bytes(),
        symmetry_order=sym.order if sym else 1,
        discoveries=found,
        exploration=exp,
    )
    if interrupted:
        raise Interrupted(result)
    return result


def _decide(exp: Exploration, prop: Property) -> Discovery:
    unknown = Discovery(
        prop.name, prop.kind, "unknown", detail=f"exploration stopped ({exp.stopped})"
    )
    if prop.kind is Kind.ALWAYS:
        return Discovery(prop.name, prop.kind, "holds") if exp.complete else unknown
    if prop.kind is Kind.SOMETIMES:
        if not exp.complete:
            return unknown
        return Discovery(
            prop.name, prop.kind, "violated", detail="no reachable state satisfies it (vacuous)"
        )
    if prop.kind is Kind.DEADLOCK:
        for i in exp.terminal:
            key = exp.graph.keys[i]
            if key != OVERFLOW and not prop(exp.model.view(key)):
                trace = trace_to(exp.model, exp.graph, i, exp.symmetry)
                return Discovery(
                    prop.name, prop.kind, "violated", trace, "a reachable state has no successor"
                )
        return Discovery(prop.name, prop.kind, "holds") if exp.complete else unknown
    return check_liveness(exp, prop)
