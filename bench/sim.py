"""Simulation benchmark (issues 7 and 13): rolling speed, slip and real-time factor for 6, 8, 10.

For each loop size, in DIRECT mode at the default solver settings, on the modules of
`sim.model` (URDF, joint limits, self-collision):

- baseline: the same loop holding its regular polygon (controller disabled), best of 3 runs
  of 5 s;
- each gait: a 20 s run for its speed (mean and second-half), its slip (mean horizontal speed
  of the loop at its ground contacts), heading drift, loop closure and the closest approach of
  a module's two blocks; then the best real-time factor of that run and 2 more 5 s ones, and
  its ratio to the baseline measured in this same run (the machines are noisy and shared:
  compare the ratio, not the raw factor).

The paper's hardware rolled 0.35 m/s with 6 modules (Section 7.1).
"""

from __future__ import annotations

from dataclasses import replace

from sim.gaits import GAITS
from sim.scenarios.roll import Result, RollConfig, run

SIZES = (6, 8, 10)
SPEED_SECONDS = 20.0
TIMING_SECONDS = 5.0
REPEATS = 3


def _best_rtf(first: Result | None, config: RollConfig) -> float:
    """The best real-time factor of ``first`` and runs of ``config`` for `TIMING_SECONDS`."""
    timing = replace(config, seconds=TIMING_SECONDS)
    runs = [first] if first is not None else []
    while len(runs) < REPEATS:
        runs.append(run(timing))
    return max(r.real_time_factor for r in runs)


def main() -> None:
    print("paper hardware: 0.35 m/s with 6 modules")
    header = (
        f"{'n':>3} {'gait':<16} {'mean m/s':>9} {'steady m/s':>11} {'slip m/s':>9} "
        f"{'drift °':>8} {'upright':>8} {'closure mm':>11} {'gap mm':>7} {'RTF':>6} "
        f"{'held RTF':>9} {'ratio':>6}"
    )
    print(header)
    for n in SIZES:
        baseline = _best_rtf(None, RollConfig(modules=n, controller=False))
        print(
            f"{n:>3} {'hold':<16} {'':>9} {'':>11} {'':>9} {'':>8} {'':>8} {'':>11} "
            f"{'':>7} {baseline:>6.1f}"
        )
        for gait in GAITS:
            speed = run(RollConfig(modules=n, seconds=SPEED_SECONDS, gait=gait))
            rtf = _best_rtf(speed, RollConfig(modules=n, gait=gait))
            print(
                f"{n:>3} {gait:<16} {speed.mean_speed:>9.3f} {speed.steady_speed:>11.3f} "
                f"{speed.slip_speed:>9.3f} {speed.heading_drift:>8.2f} "
                f"{'yes' if speed.upright else 'no':>8} {speed.closure_error_max * 1000:>11.3f} "
                f"{speed.block_gap_min * 1000:>7.2f} {rtf:>6.1f} {baseline:>9.1f} "
                f"{rtf / baseline:>6.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
