"""Figures of the turning sweep (matplotlib): heading rate against gamma, tracks from above.

`plot_heading_rates` draws one panel per loop size: the mean heading rate (deg/m) of the runs
that did not fall against gamma, with its spread over seeds, one line per connector model and
counter-balance setting, and the runs that fell as crosses on the axis. `plot_tracks` draws
the loop centre seen from above, every run of a few cells, starting at the origin heading
along +x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

__all__ = ["plot_heading_rates", "plot_tracks"]

_STYLE = {
    ("rigid", True): ("#264653", "-"),
    ("rigid", False): ("#264653", "--"),
    ("soft", True): ("#e76f51", "-"),
    ("soft", False): ("#e76f51", "--"),
}


def plot_heading_rates(summary: Sequence[dict[str, Any]], out: Path) -> Path:
    """Heading rate (deg/m) against gamma, a panel per size (module docstring)."""
    sizes = sorted({row["modules"] for row in summary})
    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 3.6), sharey=True)
    axes_list = list(axes) if len(sizes) > 1 else [axes]
    for ax, n in zip(axes_list, sizes, strict=True):
        for (connectors, cb), (colour, dash) in _STYLE.items():
            rows = sorted(
                (
                    r
                    for r in summary
                    if r["modules"] == n
                    and r["connectors"] == connectors
                    and r["counter_balance"] == cb
                    and not r["weak_motors"]
                ),
                key=lambda r: r["gamma"],
            )
            kept = [r for r in rows if r["deg_per_m_mean"] is not None]
            label = f"{connectors}, counter-balance {'on' if cb else 'off'}"
            ax.errorbar(
                [r["gamma"] for r in kept],
                [r["deg_per_m_mean"] for r in kept],
                yerr=[r["deg_per_s_std"] / max(r["speed_mean"] or 1.0, 1e-3) for r in kept],
                color=colour,
                linestyle=dash,
                marker="o",
                capsize=3,
                label=label,
            )
            for r in rows:
                if r["falls"]:
                    ax.annotate(
                        f"{r['falls']}/{r['runs']}",
                        (r["gamma"], 0.0),
                        color=colour,
                        fontsize=7,
                        xytext=(2, -10 if cb else 4),
                        textcoords="offset points",
                    )
                    ax.plot([r["gamma"]], [0.0], marker="x", color=colour)
        ax.axhline(0.0, color="#999999", linewidth=0.6)
        ax.set_title(f"{n} modules")
        ax.set_xlabel("gamma (deg)")
        ax.grid(alpha=0.3)
    axes_list[0].set_ylabel("heading rate (deg/m), runs that stayed up")
    axes_list[0].legend(fontsize=7, loc="best")
    fig.suptitle("Turning while rolling: heading rate vs gamma (x: falls out of runs)", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _aligned(track: Sequence[Sequence[float]]) -> list[tuple[float, float]]:
    """The track moved to start at the origin and turned so that its first metre runs along
    +x (the loop's start heading)."""
    if len(track) < 2:
        return [(0.0, 0.0)]
    x0, y0 = track[0]
    far = next((p for p in track if math.hypot(p[0] - x0, p[1] - y0) > 0.3), track[-1])
    angle = math.atan2(far[1] - y0, far[0] - x0)
    c, s = math.cos(-angle), math.sin(-angle)
    return [(c * (x - x0) - s * (y - y0), s * (x - x0) + c * (y - y0)) for x, y in track]


def plot_tracks(rows: Sequence[dict[str, Any]], out: Path, *, title: str) -> Path:
    """The loop centre seen from above for every row (each a run with its ``track``)."""
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    labels = sorted({_label(r) for r in rows})
    for r in rows:
        points = _aligned(r["track"])
        colour = colours[labels.index(_label(r)) % len(colours)]
        ax.plot([p[0] for p in points], [p[1] for p in points], color=colour, linewidth=1.2)
        end = points[-1]
        ax.plot([end[0]], [end[1]], marker="x" if r["fell"] else "o", color=colour)
    for label in labels:
        ax.plot([], [], color=colours[labels.index(label) % len(colours)], label=label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m), along the start heading")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def _label(row: dict[str, Any]) -> str:
    return f"{row['modules']} modules, gamma {row['gamma']:g}, {row['connectors']}"


DEMO_GAMMA = 5.0
DEMO_SECONDS = 3.0


def demo_outputs(out: Path, *, fps: float = 8.0) -> list[Path]:
    """The demo step: a 6-module loop rolls, gets TURN and turns with gamma `DEMO_GAMMA` for
    `DEMO_SECONDS` (GIF), its track seen from above (PNG) and the JSON summary."""
    from sim.scenarios.turn import Outputs, TurnConfig, run

    video, track, summary = out / "turn_6.gif", out / "turn_6_track.png", out / "turn_6.json"
    result = run(
        TurnConfig(modules=6, gamma=DEMO_GAMMA, seconds=DEMO_SECONDS),
        Outputs(record=video, summary=summary, fps=fps),
    )
    row = result.to_json() | {"track": [list(p) for p in result.track]}
    plot_tracks([row], track, title=f"6 modules, TURN with gamma {DEMO_GAMMA:g} deg")
    return [video, track, summary]


def figures_from_sweep(sweep: Path, out: Path) -> list[Path]:
    """The committed figures of ``docs/turning`` from the sweep's JSON: heading rate against
    gamma, and the tracks of six modules at gamma 5 and 10 (rigid and soft, no counter-
    balance, every seed)."""
    import json

    data = json.loads(sweep.read_text())
    rates = plot_heading_rates(data["summary"], out / "heading-rate.png")
    chosen = [
        r
        for r in data["rows"]
        if r["modules"] == 6
        and r["gamma"] in (0.0, 5.0, 10.0)
        and not r["counter_balance"]
        and not r["weak_motors"]
    ]
    tracks = plot_tracks(
        chosen,
        out / "tracks.png",
        title="6 modules without the counter-balance, from power-up (x: the run fell)",
    )
    return [rates, tracks]
