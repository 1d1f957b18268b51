"""A breadth-first search over several processes, the states partitioned by hash.

`explore_parallel` forks ``workers`` processes (`protocol.checker.partition.Worker`); each
owns the states whose key hashes to it (`protocol.checker.partition.owners`) in its own flat
store. The search is level-synchronous: every worker expands its frontier with the model's
``next_keys`` (the safety fast path), buckets the next keys by owner, swaps the buckets with
the others, keeps what is new and evaluates the safety properties on it; the level ends when
every worker has, and the search when every frontier is empty. Where the numpy core applies
(`protocol.checker.frontier`), a worker expands a run of its states at a time with it
(`protocol.checker.partition_numpy`). This process coordinates
(`protocol.checker.coordinator`): it numbers interned values for everyone
(`protocol.checker.partition.SharedTable`), grants room under ``max_states``, watches time
and memory (the workers' resident memory summed), and rebuilds each counterexample from its
chain of global ids (``local * workers + owner``) by replaying it on the model, as
`protocol.checker.trace.trace_to` does.

The same states, transitions, depth and verdicts as `protocol.checker.bfs.explore`: states
of depth d are stored at level d, so a safety violation found at the first level that has one
has the length of the shortest counterexample (which of several equally short ones is
reported may differ). Under symmetry each key is made canonical before it is partitioned.

Refused with one line (`ParallelError`, naming the field): liveness properties, a reduction,
kept edges, the object store, a model without bytes keys and ``next_keys``, and any
``workers`` > 1 where the fork start method is unavailable.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence

from protocol.checker.bfs import Bounds, Discovery, Result
from protocol.checker.coordinator import Coordinator, ParallelRun, WorkerError
from protocol.checker.frontier import CORES
from protocol.checker.model import Model
from protocol.checker.partition_numpy import numpy_core
from protocol.checker.properties import Kind, Property
from protocol.checker.symmetry import Symmetry
from protocol.guard import Interrupted

__all__ = [
    "MAX_WORKERS",
    "TRANSPORTS",
    "ParallelError",
    "ParallelRun",
    "WorkerError",
    "check_parallel",
    "explore_parallel",
    "refusal",
]

MAX_WORKERS = 64
"""The most worker processes a search takes (the machine's cores are the useful most)."""

TRANSPORTS = ("pipe", "shm")
"""How buckets travel between workers: one pipe per pair, or shared-memory segments."""

TRANSPORT = "pipe"
"""The default transport (`python -m bench parallel` measures both)."""


class ParallelError(ValueError):
    """A check the parallel search cannot run (the message names the field)."""


def refusal(
    model: Model,
    properties: Sequence[Property],
    *,
    workers: int,
    edges: bool | None = None,
    reduction: object = None,
    store: str | None = None,
) -> str | None:
    """Why ``workers`` processes cannot run this check (one line naming the field), or None."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        return f"`workers` must be 1..{MAX_WORKERS}, got {workers!r}"
    if workers > MAX_WORKERS:
        return f"`workers` must be 1..{MAX_WORKERS}, got {workers}"
    if workers == 1:
        return None
    if "fork" not in multiprocessing.get_all_start_methods():
        return "`workers` > 1 needs the fork start method (Linux), unavailable here"
    live = [p.name for p in properties if p.kind.liveness]
    if live:
        return (
            f"`workers` > 1 checks safety only: {live[0]!r} is a liveness property "
            "(leave it out, e.g. with `safety_only`)"
        )
    if reduction not in (None, "none"):
        return "`workers` > 1 does not take `reduction` (partial-order reduction is serial)"
    if edges:
        return "`workers` > 1 keeps no edges"
    if store not in (None, "flat"):
        return f"`workers` > 1 keeps states in flat stores, not `store` {store!r}"
    if not hasattr(type(model), "next_keys"):
        return "`workers` > 1 needs a model with next_keys (a System)"
    return None


def explore_parallel(
    model: Model,
    properties: Sequence[Property] = (),
    *,
    workers: int = 2,
    bounds: Bounds | None = None,
    symmetry: Symmetry | None = None,
    progress: Callable[[int, int], None] | None = None,
    transport: str = TRANSPORT,
    core: str | None = None,
) -> ParallelRun:
    """The breadth-first search of ``model`` by ``workers`` processes; see the module.

    ``workers`` may be 1 here (one worker process beside this one: what the machinery costs).
    ``core`` says how a worker expands its states: ``auto`` (default) the numpy core where it
    applies (`protocol.checker.frontier.refusal`), ``numpy`` (refused where it does not),
    ``python`` state by state with ``next_keys``. ``transport`` (`TRANSPORTS`) is how buckets
    travel: pipes (the default: `python -m bench parallel` measures them level with shared
    memory on large models and ahead on small ones) or shared-memory segments.
    A worker that dies or fails stops the search with a `WorkerError` (or the worker's own
    error, re-raised); Ctrl-C stops every worker and raises `protocol.guard.Interrupted`
    carrying the `ParallelRun` so far.
    """
    why = refusal(model, properties, workers=workers)
    if why is None and workers == 1:  # what one worker process refuses is what more refuse
        why = refusal(model, properties, workers=2)
    if why is None and transport not in TRANSPORTS:
        why = f"`transport` must be one of {', '.join(TRANSPORTS)}, got {transport!r}"
    if why is None and core not in (None, *CORES):
        why = f"`core` must be one of {', '.join(CORES)}, got {core!r}"
    if why is not None:
        raise ParallelError(why)
    try:
        numpy = numpy_core(model, symmetry, core or "auto")
    except ValueError as err:
        raise ParallelError(str(err)) from None
    search = Coordinator(
        model,
        tuple(properties),
        workers=workers,
        bounds=bounds or Bounds(),
        symmetry=symmetry,
        progress=progress,
        transport=transport,
        numpy=numpy,
        fallback=(core or "auto") == "auto",
    )
    return search.run()


def check_parallel(
    model: Model,
    properties: Sequence[Property],
    *,
    workers: int,
    bounds: Bounds | None = None,
    symmetry: Symmetry | None = None,
    progress: Callable[[int, int], None] | None = None,
    core: str | None = None,
) -> Result:
    """`protocol.checker.check` by ``workers`` processes: the `Result` of `explore_parallel`
    (no exploration kept), every property decided as the serial check decides it."""
    try:
        run = explore_parallel(
            model,
            properties,
            workers=workers,
            bounds=bounds,
            symmetry=symmetry,
            progress=progress,
            core=core,
        )
    except Interrupted as stop:
        raise Interrupted(_result(stop.partial, properties, symmetry)) from None
    return _result(run, properties, symmetry)


def _result(run: ParallelRun, properties: Sequence[Property], sym: Symmetry | None) -> Result:
    found = dict(run.discoveries)
    for prop in properties:
        if prop.name in found:
            continue
        if run.stopped == "interrupted":
            found[prop.name] = Discovery(prop.name, prop.kind, "unknown", detail="interrupted")
        elif not run.complete:
            detail = f"exploration stopped ({run.stopped})"
            found[prop.name] = Discovery(prop.name, prop.kind, "unknown", detail=detail)
        elif prop.kind is Kind.SOMETIMES:
            detail = "no reachable state satisfies it (vacuous)"
            found[prop.name] = Discovery(prop.name, prop.kind, "violated", detail=detail)
        else:
            found[prop.name] = Discovery(prop.name, prop.kind, "holds")
    return Result(
        states=run.states,
        transitions=run.transitions,
        depth=run.depth,
        seconds=run.seconds,
        complete=run.complete,
        stopped=run.stopped,
        peak_rss_mb=run.peak_rss_mb,
        stored_bytes=run.stored_bytes,
        symmetry_order=sym.order if sym else 1,
        discoveries=found,
    )
