"""Expected rounds of leader election against ring size N and id range K (``make demo``).

Two panels. Left: the Itai–Rodeh election the paper uses (a round succeeds when the highest
id is unique; the tied modules go on), from the checker's exact Markov analysis (markers,
N <= 5) and the closed form (lines, up to 16). Right: the PRISM synchronous case study (a
round succeeds when some id is unique), from our automata (markers), the closed form (lines)
and the published values (rings). JSON of every number plotted goes next to the PNG.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

__all__ = ["CHECKED", "IDS", "rounds_table", "write_rounds_plot"]

IDS: tuple[int | None, ...] = (2, 3, 4, 6, None)
"""The id ranges K drawn as one line each (None: K = N, the algorithm's default)."""

CHECKED = range(2, 6)
"""Ring sizes for which the checker's value is computed (the closed form goes further)."""


def rounds_table() -> dict[str, list[dict[str, object]]]:
    """Every value plotted: checker, closed form and published, per protocol, N and K."""
    from specs.election_analysis import analyse_election, rounds_closed_form
    from specs.prism_sle import PUBLISHED, analyse_sync, expected_rounds_closed_form

    ir, sync = [], []
    for ids in IDS:
        for n in range(2, 17):
            k = n if ids is None else ids
            row: dict[str, object] = {"modules": n, "ids": k, "line": _label(ids)}
            ir.append({**row, "closed_form": str(rounds_closed_form(n, k))})
            sync.append({**row, "closed_form": str(expected_rounds_closed_form(n, k))})
            if n in CHECKED:
                ir[-1]["checker"] = str(analyse_election(n, k).expected_rounds[0])
                if k <= 4 and n * k <= 16:
                    sync[-1]["checker"] = str(analyse_sync(n, k).expected_rounds)
            if (n, k) in PUBLISHED:
                sync[-1]["published"] = str(PUBLISHED[(n, k)])
    return {"itai_rodeh": ir, "prism_synchronous": sync}


def _label(ids: int | None) -> str:
    return "K = N" if ids is None else f"K = {ids}"


def write_rounds_plot(out: Path) -> list[Path]:
    """Write ``election_rounds.png`` and ``election_rounds.json`` into ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = rounds_table()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=False)
    titles = {
        "itai_rodeh": "Itai-Rodeh (highest id unique), FIFO ring",
        "prism_synchronous": "PRISM synchronous (some id unique)",
    }
    for ax, (name, rows) in zip(axes, table.items(), strict=True):
        for ids in IDS:
            mine = [r for r in rows if r["line"] == _label(ids)]
            ns = [int(str(r["modules"])) for r in mine]
            style = "--" if ids is None else "-"
            values = [float(Fraction(str(r["closed_form"]))) for r in mine]
            line = ax.plot(ns, values, style, lw=1.2)
            colour = line[0].get_color()
            checked = [r for r in mine if "checker" in r]
            ax.plot(
                [r["modules"] for r in checked],
                [float(Fraction(str(r["checker"]))) for r in checked],
                "o",
                color=colour,
                label=_label(ids),
            )
            published = [r for r in mine if "published" in r]
            ax.plot(
                [r["modules"] for r in published],
                [float(Fraction(str(r["published"]))) for r in published],
                "o",
                ms=11,
                mfc="none",
                color=colour,
            )
        ax.set_title(titles[name], fontsize=10)
        ax.set_xlabel("ring size N (modules)")
        ax.grid(alpha=0.3)
    axes[1].set_yscale("log")
    axes[0].set_ylabel("expected rounds")
    axes[0].legend(fontsize=8, title="dots: checker; lines: closed form", title_fontsize=7)
    axes[1].legend(fontsize=8, title="rings: published (Storm exact)", title_fontsize=7)
    fig.tight_layout()
    png, data = out / "election_rounds.png", out / "election_rounds.json"
    fig.savefig(png, dpi=130)
    plt.close(fig)
    data.write_text(json.dumps(table, indent=1) + "\n")
    return [png, data]
