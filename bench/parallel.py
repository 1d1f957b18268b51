"""Parallel BFS benchmark (issue 15, "scale beyond one core"): one core against two.

On each model, `ROUNDS` interleaved rounds time, one after the other, the serial search
(``check``'s default path; its Python core too, when the explorer has a choice of cores), the
parallel search of `protocol.checker.parallel` with one worker process (what the machinery
costs by itself) and with two workers over each transport (pipes, shared memory); the
workers expand with the numpy core where it applies, as the serial default does. Each round
gives a ratio against the serial run of the same round; printed are the states per wall
second and per CPU second (the workers' and the coordinator's CPU time, summed), and the
ratios' median, min and max. Then where the two workers' wall time went (summed over both:
expanding, bucketing, swapping, merging, waiting for the grant, labelling).

Models: the reference model of `bench.checker` (a ring of 5 bit flippers, 248,832 states),
Itai-Rodeh election N = 5 with ids 1..3 (86,895 states; its safety properties) and, to show
where it stops paying, election N = 3 (765 states), where forking and the level barriers
cost more than the search.
"""

from __future__ import annotations

import argparse
import inspect
import time
from collections.abc import Callable
from dataclasses import dataclass
from statistics import median

from bench.checker import _property, _system
from protocol.checker import Property, explore
from protocol.checker.parallel import TRANSPORTS, explore_parallel
from protocol.system import System
from specs.commands import check as check_command
from specs.commands.models import build_model

__all__ = ["main"]

ROUNDS = 3
"""Interleaved rounds: every setting is timed once a round, the ratio taken within it."""


@dataclass
class Timing:
    states: int
    transitions: int
    wall: float
    cpu: float
    phases: dict[str, float] | None = None
    levels: int = 0
    cpu_phases: dict[str, float] | None = None
    asked: int = 0
    core: str = ""


def _safety(argv: str) -> Callable[[], tuple[System, list[Property]]]:
    def make() -> tuple[System, list[Property]]:
        parser = argparse.ArgumentParser()
        check_command.register(parser.add_subparsers(dest="command"))
        built = build_model(parser.parse_args(["check", *argv.split()]))
        return built.system, [p for p in built.properties if not p.kind.liveness]

    return make


def _reference() -> tuple[System, list[Property]]:
    return _system(), [_property()]


MODELS: list[tuple[str, Callable[[], tuple[System, list[Property]]]]] = [
    ("reference model (ring of 5 bit flippers)", _reference),
    ("election -n 5 --ids 3 (safety properties)", _safety("election -n 5 --ids 3")),
    ("election -n 3 (safety properties): small", _safety("election -n 3")),
]


def _serial(make: Callable[[], tuple[System, list[Property]]], core: str | None) -> Timing:
    system, props = make()
    options = {} if core is None else {"core": core}
    wall, cpu = time.perf_counter(), time.process_time()
    exp = explore(system, props, **options)  # type: ignore[arg-type]
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return Timing(len(exp.graph), exp.transitions, wall, cpu, levels=exp.depth + 1)


def _parallel(
    make: Callable[[], tuple[System, list[Property]]], workers: int, transport: str
) -> Timing:
    system, props = make()
    wall = time.perf_counter()
    run = explore_parallel(system, props, workers=workers, transport=transport)
    wall = time.perf_counter() - wall  # fork and shutdown included
    return Timing(
        run.states,
        run.transitions,
        wall,
        run.cpu_seconds,
        run.phases,
        run.depth + 1,
        run.phases_cpu,
        run.asked,
        run.core,
    )


def _spread(values: list[float]) -> str:
    return f"{median(values):.2f}x ({min(values):.2f}-{max(values):.2f} over {len(values)} rounds)"


Make = Callable[[], tuple[System, list[Property]]]


def _settings() -> list[tuple[str, Callable[[Make], Timing]]]:
    def serial(core: str | None) -> Callable[[Make], Timing]:
        return lambda make: _serial(make, core)

    def parallel(workers: int, transport: str) -> Callable[[Make], Timing]:
        return lambda make: _parallel(make, workers, transport)

    out = [("serial (default path)", serial(None))]
    if "core" in inspect.signature(explore).parameters:  # the explorer has a choice of cores
        out.append(("serial, python core", serial("python")))
    out.append(("1 worker process, pipe", parallel(1, "pipe")))
    out += [(f"2 workers, {transport}", parallel(2, transport)) for transport in TRANSPORTS]
    return out


def _burn(n: int = 5_000_000) -> None:
    total = 0
    for i in range(n):
        total += i


def _cores() -> float:
    """How many times the work of one CPU-bound process two get done in the same time now
    (2.0 on two free cores): the most two workers can gain on this machine at this moment."""
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    times = []
    for k in (1, 2, 1, 2):
        start = time.perf_counter()
        procs = [ctx.Process(target=_burn) for _ in range(k)]
        for p in procs:
            p.start()
        for p in procs:
            p.join()
        times.append(time.perf_counter() - start)
    return 2 * (times[0] + times[2]) / (times[1] + times[3])


def _model(name: str, make: Callable[[], tuple[System, list[Property]]]) -> None:
    settings = _settings()
    runs: dict[str, list[Timing]] = {label: [] for label, _ in settings}
    for _ in range(ROUNDS):
        for label, timed in settings:
            runs[label].append(timed(make))
    first = runs[settings[0][0]][0]
    for timings in runs.values():
        assert all((t.states, t.transitions) == (first.states, first.transitions) for t in timings)
    print(f"{name}: {first.states:,} states, {first.transitions:,} transitions")
    for label, timings in runs.items():
        wall = median(t.states / t.wall for t in timings)
        cpu = median(t.states / t.cpu for t in timings)
        seconds = median(t.wall for t in timings)
        print(
            f"  {label:24} {wall:>9,.0f} states/s wall, {cpu:>9,.0f} per CPU s "
            f"(median {seconds:.2f} s)"
        )
    serials = [label for label, _ in settings if label.startswith("serial")]
    for base in serials:
        for label, timings in runs.items():
            if label.startswith("serial"):
                continue
            pairs = list(zip(timings, runs[base], strict=True))
            print(
                f"  {label} / {base}: wall {_spread([b.wall / p.wall for p, b in pairs])}, "
                f"per CPU s {_spread([b.cpu / p.cpu for p, b in pairs])}"
            )
    for label in ("1 worker process, pipe", "2 workers, pipe"):
        last = runs[label][-1]
        if last.phases and last.cpu_phases:
            walls = ", ".join(f"{k} {v:.2f}" for k, v in last.phases.items())
            cpus = ", ".join(f"{k} {v:.2f}" for k, v in last.cpu_phases.items())
            print(f"  {label}, last round, workers' wall s summed: {walls}")
            print(f"  {label}, last round, workers' CPU s summed: {cpus}")
            print(
                f"    workers' core {last.core}; "
                f"{last.asked} values numbered for the workers (round trips), "
                f"{last.levels} levels, {last.wall / last.levels * 1000:.1f} ms a level"
            )


def main() -> None:
    print(f"two CPU-bound processes do {_cores():.2f}x the work of one (2.00: two free cores)")
    for name, make in MODELS:
        _model(name, make)
    print(f"two CPU-bound processes do {_cores():.2f}x the work of one, afterwards")


if __name__ == "__main__":
    main()
