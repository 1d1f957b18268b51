"""The end-to-end demo behind ``make demo``: every step writes its outputs under one folder."""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

from protocol.enumerate import configurations, count_configurations

__all__ = ["STEPS", "run"]

Step = Callable[[Path], list[Path]]


def topology_counts(out: Path) -> list[Path]:
    """Counts of non-isomorphic connected configurations, and the 45 FRONT/BACK ones at n = 6."""
    from sim.figures import topology_grid

    rows = []
    for ports, sizes in (("F,B,L,R,U,D", range(1, 8)), ("F,B", range(1, 11))):
        for n in sizes:
            start = time.perf_counter()
            count = count_configurations(n, ports)
            loops = count_configurations(n, ports, loops_only=True) if ports == "F,B" else None
            rows.append(
                {
                    "ports": ports,
                    "modules": n,
                    "count": count,
                    "with_loop": loops,
                    "seconds": round(time.perf_counter() - start, 4),
                }
            )
    json_path = out / "topology_counts.json"
    json_path.write_text(json.dumps(rows, indent=2) + "\n")
    md = ["| ports | n | configurations | with a rolling-track loop |", "|---|---|---|---|"]
    md += [
        f"| {r['ports']} | {r['modules']} | {r['count']} | {_blank(r['with_loop'])} |" for r in rows
    ]
    md_path = out / "topology_counts.md"
    md_path.write_text("\n".join(md) + "\n")
    fb6 = list(configurations(6, "F,B"))
    list_path = out / "fb_configurations_n6.txt"
    list_path.write_text("".join(f"{t}\n" for t in fb6))
    grid = topology_grid(
        fb6,
        out / "fb_configurations_n6.png",
        title="The 45 connected FRONT/BACK configurations of 6 modules "
        "(green: BACK-FRONT link, red: FRONT-FRONT or BACK-BACK; dot = FRONT)",
    )
    return [json_path, md_path, list_path, grid]


def _blank(value: object) -> str:
    return "" if value is None else str(value)


def checker_examples(out: Path) -> list[Path]:
    """The checker on its toys: the mutex race as a chart, a fair livelock as a lasso chart."""
    from protocol.checker import check, render_text
    from protocol.checker.msc import write_msc
    from specs.toys import mutex

    written = []
    for rule, prop, name in (
        ("naive", "mutual exclusion", "race"),
        ("defer", "someone eventually enters", "livelock"),
    ):
        system, props = mutex(rule)
        found = check(system, props).discoveries[prop]
        assert found.trace is not None
        title = f"mutex ({rule}): {prop} {found.status}"
        written.append(
            write_msc(system, found.trace, out / f"checker_mutex_{name}.svg", title=title)
        )
        text = out / f"checker_mutex_{name}.txt"
        text.write_text(render_text(system, found.trace, title=title) + "\n")
        written.append(text)
    return written


def kinematics_figures(out: Path) -> list[Path]:
    """Eqs 1-4, turning and Table 3: squeezed polygons, recovery poses, gravity angles."""
    from kinematics.plots import write_all

    return write_all(out)


def loop_detection(out: Path) -> list[Path]:
    """NOTALOOP: the paper's counterexamples as charts, its verdicts on 45 configurations."""
    from sim.loop_figures import write_loop_outputs

    return write_loop_outputs(out)


def recovery_and_modes(out: Path) -> list[Path]:
    """Hop-counted recovery and Pseudocode 1: the paper's counterexamples as charts."""
    from specs.recovery_charts import write_charts

    return write_charts(out / "recovery")


def election_rounds(out: Path) -> list[Path]:
    """Expected rounds of leader election against N and K: checker, closed form, PRISM."""
    from sim.election_plot import write_rounds_plot

    return write_rounds_plot(out)


def rolling(out: Path) -> list[Path]:
    """A 6-module loop rolling by the reactive gait: GIF, position-over-time plot, CSV, JSON."""
    from sim.scenarios.roll import demo_outputs

    return demo_outputs(out)


def recovering(out: Path) -> list[Path]:
    """A 6-module loop lying flat stands itself up by the verified program: MP4, timeline."""
    from sim.scenarios.recover import demo_outputs

    return demo_outputs(out)


def snake(out: Path) -> list[Path]:
    """A 6-module snake on its side curls into a loop, which stands itself up and rolls: MP4."""
    from sim.scenarios.snake import demo_outputs

    return demo_outputs(out)


def turning(out: Path) -> list[Path]:
    """A 6-module loop rolls, gets TURN and twists its roll joints (section 5): GIF, track."""
    from sim.turn_figures import demo_outputs

    return demo_outputs(out)


STEPS: dict[str, Step] = {
    "topologies": topology_counts,
    "checker": checker_examples,
    "loop": loop_detection,
    "election": election_rounds,
    "recovery-modes": recovery_and_modes,
    "kinematics": kinematics_figures,
    "roll": rolling,
    "recover": recovering,
    "turn": turning,
    "snake": snake,
}
"""Demo steps in order; later layers add theirs."""


def run(
    out: Path, *, only: list[str] | None = None, log: Callable[[str], None] = print
) -> list[Path]:
    """Run the demo steps (all, or ``only``) writing into ``out``; return the files written."""
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, step in STEPS.items():
        if only and name not in only:
            continue
        start = time.perf_counter()
        files = step(out)
        written += files
        log(f"demo: {name}: {len(files)} files in {time.perf_counter() - start:.1f} s")
    return written
