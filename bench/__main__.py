"""Run the benchmarks: ``python -m bench [NAME ...]`` (default: all)."""

from __future__ import annotations

import importlib
import sys

BENCHMARKS: dict[str, str] = {
    "topologies": "bench.topologies",
    "checker": "bench.checker",
    "core": "bench.core",
    "loop": "bench.loop",
    "election": "bench.election",
    "por": "bench.por",
    "parallel": "bench.parallel",
    "controller": "bench.controller",
    "sim": "bench.sim",
    "sim-program": "bench.sim_program",
    "plans": "bench.plans",
    "storm": "bench.storm",
    "spin": "bench.spin.run",
    "sweep": "bench.sweep",
}


def main(argv: list[str]) -> int:
    names = argv or list(BENCHMARKS)
    unknown = [n for n in names if n not in BENCHMARKS]
    if unknown:
        print(
            f"bench: unknown benchmark {unknown[0]!r} (have: {', '.join(BENCHMARKS)})",
            file=sys.stderr,
        )
        return 2
    for name in names:
        print(f"== {name}")
        importlib.import_module(BENCHMARKS[name]).main()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
