"""Message sequence charts (SVG) of traces of a `System`: one lifeline per module.

Each trace step is a row. A message is an arrow from the row where it was sent to the row
where it was delivered; a message that is dropped, lost on a missing link or still in flight
when a link is detached ends in a cross. Ticks are dots, environment actions orange labels,
notes (``Note`` effects) small tags beside the lifeline. A lasso's loop is a shaded band.
"""

from __future__ import annotations

from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

from protocol.automaton import Note, Send
from protocol.checker.trace import Trace
from protocol.system import CRASHED, NOT_STARTED, System

__all__ = ["render_msc", "write_msc"]

ROW, COL, LEFT, TOP = 30, 150, 300, 70


@dataclass
class _Flight:
    msg: Any
    row: int
    src: int


def _short(value: Any, width: int = 22) -> str:
    text = value if isinstance(value, str) else repr(value)
    return text if len(text) <= width else text[: width - 1] + "…"


def _text(x: int, y: int, body: str, *, anchor: str = "middle", **style: str) -> str:
    """An SVG text element; ``body`` is escaped, ``style`` keys use _ for -."""
    attrs = "".join(f' {k.replace("_", "-")}="{v}"' for k, v in style.items())
    return f'<text x="{x}" y="{y}" text-anchor="{anchor}"{attrs}>{escape(body)}</text>'


def _label(system: System, state: Any) -> str:
    """A module's state as its automaton describes it (sentinels as they are)."""
    if state is CRASHED or state is NOT_STARTED:
        return repr(state)
    return system.automaton.describe(state)


def render_msc(system: System, trace: Trace, *, title: str = "") -> str:
    """The trace as an SVG message sequence chart."""
    n, rows = system.n, len(trace.steps)
    width, height = LEFT + COL * n + 40, TOP + ROW * (rows + 2) + 40
    x = [LEFT + COL * m + COL // 2 for m in range(n)]
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        'font-family="sans-serif" font-size="11">',
        '<defs><marker id="a" markerWidth="8" markerHeight="8" refX="7" refY="4" orient="auto">'
        '<path d="M0,0 L8,4 L0,8 z" fill="#264653"/></marker></defs>',
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="10" y="20" font-size="14" font-weight="bold">{escape(title)}</text>',
    ]
    if trace.loop_start is not None:
        y0 = TOP + ROW * trace.loop_start + ROW // 2
        y1 = TOP + ROW * rows + ROW // 2
        out.append(f'<rect x="4" y="{y0}" width="{width - 8}" height="{y1 - y0}" fill="#fff3cd"/>')
        back = f"after step {len(trace.steps) - 1}, back to the state of step {trace.loop_start}"
        out.append(_text(width - 10, y0 + 14, back + ", for ever", anchor="end", fill="#9a6700"))
    for m in range(n):
        out.append(_text(x[m], TOP - 28, f"module {m}", font_weight="bold"))
        out.append(
            f'<line x1="{x[m]}" y1="{TOP - 20}" x2="{x[m]}" y2="{TOP + ROW * rows}" stroke="#999"/>'
        )
    first = system.view(trace.steps[0].key).modules
    for m in range(n):
        out.append(_text(x[m], TOP - 10, _short(_label(system, first[m])), fill="#555"))
    out += _rows(system, trace, x)
    last = system.view(trace.steps[-1].key).modules
    for m in range(n):
        y = TOP + ROW * rows + 16
        out.append(_text(x[m], y, _short(_label(system, last[m])), fill="#555"))
    out.append("</svg>")
    return "\n".join(out)


def _rows(system: System, trace: Trace, x: list[int]) -> list[str]:
    out: list[str] = []
    # messages already in flight in the initial state (sent at power-up) leave from row 0
    start = system.view(trace.steps[0].key)
    flights: list[list[_Flight]] = [
        [_Flight(msg, 0, system.channel_ends(ch)[0].module) for msg in start.channel(ch)]
        for ch in range(system.channels)
    ]
    for row in range(1, len(trace.steps)):
        prev, step = trace.steps[row - 1], trace.steps[row]
        y = TOP + ROW * row
        assert step.action is not None
        kind, a, b = step.action
        label = system.describe_action(prev.key, step.action)
        if step.probability != 1:
            label += f"  p={step.probability}"
        colour = "#d62828" if system.environmental(step.action) else "#222"
        out.append(
            f'<text x="10" y="{y + 4}" fill="{colour}">{row}. {escape(_short(label, 52))}</text>'
        )
        if kind in ("deliver", "drop"):
            flight = flights[a].pop(b)
            dst = system.channel_ends(a)[1].module
            y0 = TOP + ROW * flight.row
            if kind == "deliver":
                out.append(_arrow(x[flight.src], y0, x[dst], y, flight.msg))
            else:
                out.append(_lost(x[flight.src], y0, (x[flight.src] + x[dst]) // 2, y, flight.msg))
        elif kind == "tick":
            for m in [a] if a >= 0 else range(system.n):
                out.append(f'<circle cx="{x[m]}" cy="{y}" r="3" fill="#2a9d8f"/>')
        elif kind == "detach":
            for ch in (2 * a, 2 * a + 1):
                src, dst = (e.module for e in system.channel_ends(ch))
                for flight in flights[ch]:
                    out.append(
                        _lost(
                            x[flight.src],
                            TOP + ROW * flight.row,
                            (x[src] + x[dst]) // 2,
                            y,
                            flight.msg,
                        )
                    )
                flights[ch] = []
        out += _effects(system, trace, row, x, flights)
    return out


def _effects(
    system: System, trace: Trace, row: int, x: list[int], flights: list[list[_Flight]]
) -> list[str]:
    prev, step = trace.steps[row - 1], trace.steps[row]
    assert step.action is not None
    out: list[str] = []
    y = TOP + ROW * row
    after = system.view(step.key)
    for m, effect in system.explain(prev.key, step.action, step.key):
        if isinstance(effect, Note):
            tag = effect.kind if effect.data is None else f"{effect.kind}={_short(effect.data, 12)}"
            out.append(f'<text x="{x[m] + 6}" y="{y - 6}" fill="#6a4c93">{escape(tag)}</text>')
        elif isinstance(effect, Send) and not system.linked(step.key, m, effect.port):
            out.append(_lost(x[m], y, x[m] + 30, y + 8, effect.msg))
    # Align in-flight instances with the channels' new contents: unmatched entries are new.
    for ch in range(system.channels):
        content = list(after.channel(ch))
        old = flights[ch]
        kept: list[_Flight] = []
        for msg in content:
            match = next((f for f in old if f.msg == msg), None)
            if match is not None:
                old.remove(match)
                kept.append(match)
            else:
                kept.append(_Flight(msg, row, system.channel_ends(ch)[0].module))
        flights[ch] = kept
    return out


def _arrow(x0: int, y0: int, x1: int, y1: int, msg: Any) -> str:
    label = _short(msg, 18)
    return (
        f'<line x1="{x0}" y1="{y0}" x2="{x1}" y2="{y1}" stroke="#264653" marker-end="url(#a)"/>'
        + _text((x0 + x1) // 2, (y0 + y1) // 2 - 3, label, fill="#264653")
    )


def _lost(x0: int, y0: int, x1: int, y1: int, msg: Any) -> str:
    return (
        f'<line x1="{x0}" y1="{y0}" x2="{x1}" y2="{y1}" stroke="#d62828" stroke-dasharray="3,2"/>'
        + _text(x1, y1 + 4, "✕ " + _short(msg, 14), fill="#d62828")
    )


def write_msc(system: System, trace: Trace, path: Path | str, *, title: str = "") -> Path:
    """Write the chart to ``path`` and return it."""
    target = Path(path)
    target.write_text(render_msc(system, trace, title=title), encoding="utf-8")
    return target
