"""When each phase of a snake closing into a loop ended, read off the program's own states.

`Phases` is watched after every control step of `sim.scenarios.snake` and notes the first
time of each event, from power-up (t = 0):

==========  ===========================================================================
curl        the free end faces came within the capture range and latched (`sim.chain`)
dock        AC on both modules of the new connector reports its port connected
detect      every module's NOTALOOP layer says ``isInLoop``
size        every module's ring-size layer has decided a size
elect       a module noted ``leader`` (Itai-Rodeh election on the learned size)
recover     the loop stood (`sim.scenarios.hosted.Watch`: every module moving, the axle
            within 20° of horizontal)
roll        it rolled a module length (2k) from where it stood
==========  ===========================================================================

A phase's duration is its event's time minus the previous event's (events that came in
another order are clipped so that durations are never negative).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from protocol.ac import ACReport
from protocol.automaton import Note, Stack
from protocol.controller import layer_state
from protocol.topology import End

__all__ = ["PHASES", "Phases", "durations"]

PHASES = ("curl", "dock", "detect", "size", "elect", "recover", "roll")


def durations(events: Sequence[float | None]) -> dict[str, float | None]:
    """Each phase's seconds from the event times (None from the first missing event on)."""
    out: dict[str, float | None] = {}
    previous: float | None = 0.0
    for name, when in zip(PHASES, events, strict=True):
        if previous is None or when is None:
            out[name], previous = None, None
            continue
        end = max(when, previous)
        out[name], previous = end - previous, end
    return out


@dataclass
class Phases:
    """The first time of each event (module docstring), watched after every control step."""

    stack: Stack
    docked: float | None = None
    ends: tuple[End, End] | None = None
    seen: float | None = None
    in_loop: float | None = None
    sized: float | None = None
    sizes: tuple[int | None, ...] = ()
    elected: float | None = None
    _notes: int = field(default=0, repr=False)

    def dock(self, when: float, a: End, b: End) -> None:
        """The connector between ``a`` and ``b`` latched at ``when``."""
        if self.docked is None:
            self.docked, self.ends = when, (a, b)

    def __call__(self, now: float, states: Sequence[Any], notes: Sequence[Any]) -> None:
        if self.ends is not None and self.seen is None and self._ac_sees(states):
            self.seen = now
        stack = self.stack
        if self.docked is not None and self.in_loop is None:
            flags = [getattr(layer_state(stack, s, "hormone"), "is_in_loop", False) for s in states]
            if all(flags):
                self.in_loop = now
        decided = tuple(getattr(layer_state(stack, s, "ringsize"), "decided", None) for s in states)
        self.sizes = decided
        if self.in_loop is not None and self.sized is None and all(d is not None for d in decided):
            self.sized = now
        for when, _, note in notes[self._notes :]:
            leader = isinstance(note, Note) and note.kind == "leader"
            if leader and self.elected is None and self.docked is not None:
                self.elected = when
        self._notes = len(notes)

    def _ac_sees(self, states: Sequence[Any]) -> bool:
        assert self.ends is not None
        layer = next((x for x in self.stack.layers if x.name == "ac"), None)
        if layer is None:  # connection types from the checker's oracle: nothing to see
            return True
        for end in self.ends:
            report = layer.publish(layer_state(self.stack, states[end.module], "ac"))
            if not isinstance(report, ACReport) or end.port not in report.ports:
                return False
        return True

    def events(self, stood: float | None, rolled: float | None) -> list[float | None]:
        """The event times in `PHASES` order."""
        return [self.docked, self.seen, self.in_loop, self.sized, self.elected, stood, rolled]
