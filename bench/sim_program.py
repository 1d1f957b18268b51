"""Simulation benchmark (issue 13): the module program in the loop, for 6, 8 and 10 modules.

For each loop size, in DIRECT mode at the default solver settings:

- baselines: the loop holding its regular polygon with no program, standing on a module
  (``held``, as `bench.sim`) and lying flat on its LEFT side (``held flat``, where a recovery
  starts: a flat loop has many more ground contacts), best of 3 runs of 5 s each;
- ``recover``: the loop flat on its LEFT side stands up by the verified module program
  (`sim.scenarios.recover`, the default table and torque of each size), one full run;
- ``complete``: roll, knocked flat, recover, roll, TURN, ROLL (`sim.scenarios.complete`).

Each prints its simulated seconds, real-time factor (physics, program and host; no rendering),
the ratio to the held loop measured in this same run (standing for ``complete``, flat for
``recover``), and the program's share of the wall
time (the bridge stepping every module's `protocol.controller.program` plus the host). The
aims (issue 13): 10x real time for 6 modules with the program, recovery in under 10 simulated
seconds.
"""

from __future__ import annotations

from sim.controllers import Hold
from sim.layout import Stance, superbot_layout
from sim.scenarios import complete, recover
from sim.scenarios.config import ScenarioConfig, SensorConfig
from sim.scenarios.engine import Engine

SIZES = (6, 8, 10)
BASELINE_SECONDS = 5.0
REPEATS = 3


def _baseline(n: int, stance: Stance) -> float:
    hold = Hold(superbot_layout().regular_angles(n))
    config = ScenarioConfig(
        modules=n, seconds=BASELINE_SECONDS, stance=stance, sensors=SensorConfig(kind="none")
    )
    best = 0.0
    for _ in range(REPEATS):
        with Engine(config, hold) as engine:
            best = max(best, engine.run().real_time_factor)
    return best


def main() -> None:
    print(
        f"{'n':>3} {'scenario':<9} {'ok':>4} {'stood s':>8} {'sim s':>7} {'RTF':>6} "
        f"{'held RTF':>9} {'ratio':>6} {'program':>8}"
    )
    for n in SIZES:
        held, flat = _baseline(n, "module"), _baseline(n, "left")
        print(f"{n:>3} {'held':<9} {'':>4} {'':>8} {BASELINE_SECONDS:>7.1f} {held:>6.1f}")
        print(f"{n:>3} {'held flat':<9} {'':>4} {'':>8} {BASELINE_SECONDS:>7.1f} {flat:>6.1f}")
        r = recover.run(recover.RecoverConfig(modules=n))
        stood = "-" if r.time_to_stand is None else f"{r.time_to_stand:.1f}"
        print(
            f"{n:>3} {'recover':<9} {'yes' if r.success else 'no':>4} {stood:>8} "
            f"{r.seconds:>7.1f} {r.real_time_factor:>6.1f} {flat:>9.1f} "
            f"{r.real_time_factor / flat:>6.2f} {r.program_share:>8.0%}",
            flush=True,
        )
        c = complete.run(complete.CompleteConfig(modules=n))
        stand = "-" if c.time_to_stand is None else f"{c.time_to_stand:.1f}"
        print(
            f"{n:>3} {'complete':<9} {'yes' if c.success else 'no':>4} {stand:>8} "
            f"{c.seconds:>7.1f} {c.real_time_factor:>6.1f} {held:>9.1f} "
            f"{c.real_time_factor / held:>6.2f} {c.program_share:>8.0%}",
            flush=True,
        )


if __name__ == "__main__":
    main()
