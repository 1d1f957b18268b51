"""Loop detection in ``make demo``: the paper's counterexamples as charts, and its verdicts.

Two outputs. The four counterexamples of ``docs/findings.md`` (section *Loop detection*) as
message sequence charts and numbered text (`specs.loop_sweeps.write_charts`). And, for every
FRONT/BACK configuration of ``n`` modules, whether ``isInLoop`` settles to the truth under the
paper's reading and with the fixes added one at a time (`specs.loop_sweeps.verdicts`), as a
grid of readings against kinds of configuration, with the numbers in JSON and markdown.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

__all__ = ["verdict_grid", "write_loop_outputs"]

MODULES = 6
DELAY = 1
"""All 45 FRONT/BACK configurations of 6 modules, delivery within 1 tick: about 20 s."""


def write_loop_outputs(out: Path) -> list[Path]:
    """Charts of the findings under ``out/loop/``, the verdict grid and its numbers."""
    from specs.loop_sweeps import verdicts, write_charts

    written = write_charts(out / "loop")
    found = verdicts(MODULES, DELAY)
    data = {name: dict(sorted(counts.items())) for name, counts in found.items()}
    json_path = out / f"loop_verdicts_n{MODULES}.json"
    json_path.write_text(json.dumps({"modules": MODULES, "delay": DELAY, **data}, indent=2) + "\n")
    md_path = out / f"loop_verdicts_n{MODULES}.md"
    md_path.write_text(_markdown(found))
    png = verdict_grid(found, out / f"loop_verdicts_n{MODULES}.png")
    return [*written, json_path, md_path, png]


def _markdown(found: dict[str, Counter[str]]) -> str:
    total = found["configurations"]
    kinds = sorted(total)
    rows = [
        "| reading | " + " | ".join(kinds) + " | all |",
        "|---|" + "---|" * (len(kinds) + 1),
    ]
    for name, counts in found.items():
        if name == "configurations":
            continue
        cells = [f"{counts[k]}/{total[k]}" for k in kinds]
        rows.append(
            f"| {name} | " + " | ".join(cells) + f" | {sum(counts.values())}/{total.total()} |"
        )
    return "\n".join(rows) + "\n"


def verdict_grid(found: dict[str, Counter[str]], path: Path) -> Path:
    """Readings (rows) against kinds of configuration (columns): right verdicts of all."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    total = found["configurations"]
    kinds = sorted(total)
    readings = [name for name in found if name != "configurations"]
    share = [[found[r][k] / total[k] for k in kinds] for r in readings]
    fig, ax = plt.subplots(figsize=(11, 3.6))
    ax.imshow(share, cmap="RdYlGn", vmin=-0.6, vmax=1.6, aspect="auto")  # pale ends: legible
    for i, r in enumerate(readings):
        for j, k in enumerate(kinds):
            ax.text(j, i, f"{found[r][k]}/{total[k]}", ha="center", va="center", fontsize=10)
    ax.set_xticks(range(len(kinds)), [k.replace(", ", ",\n") for k in kinds], fontsize=9)
    ax.set_yticks(
        range(len(readings)),
        [f"{r}  ({sum(found[r].values())}/{total.total()})" for r in readings],
        fontsize=9,
    )
    ax.set_title(
        f"NOTALOOP on every FRONT/BACK configuration of {MODULES} modules (delivery within "
        f"{DELAY} tick)\nconfigurations whose isInLoop settles to the truth, by reading",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
