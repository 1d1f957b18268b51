"""A snake: an open chain of modules lying on its side, and the connectors that close it.

`build_chain` lays ``n`` modules on the floor on their LEFT or RIGHT faces, docked BACK of
module i to FRONT of module i + 1 for i < n - 1 only: module 0's FRONT and module n - 1's BACK
are free. Its joints start at ``angles`` (default straight, ``{0, 90, 0}``: a snake of length
2kn). The result is a `sim.model.Loop` whose wiring lacks the closing connector, so the bridge
loses messages sent out of a free end (nothing is docked there) until it is docked.

`EndSeeker` is the connectors' latch: after every control step it docks any two free FRONT or
BACK faces of different modules that are within the `CAPTURE` range (`sim.connectors.
dock_if_aligned`). It knows no module ids -- every free end face seeks -- and it never docks a
LEFT, RIGHT, UP or DOWN face: only the ends of a chain seek, so faces that meet while the
closed loop folds up to stand are not latched.

Examples
--------
>>> from sim.world import World
>>> with World() as world:
...     snake = build_chain(world, 6)
...     len(snake.connectors()), snake.neighbour(End(0, Port.FRONT))
(5, None)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

from protocol.topology import End, Port
from sim.connectors import Alignment, DockTolerance, Face, Wiring, alignment, dock, dock_if_aligned
from sim.layout import ModuleLayout, superbot_layout
from sim.model import Loop, ModuleParams, SuperBotModule
from sim.world import World

__all__ = ["CAPTURE", "STRAIGHT", "EndSeeker", "Side", "build_chain", "free_ends"]

Side = Literal["left", "right"]
"""The faces a snake lies on."""

STRAIGHT = (0.0, 90.0, 0.0)
"""A straight module, the paper's default joints."""

CAPTURE = DockTolerance(distance=0.01, axis_deg=5.0, rotation_deg=5.0)
"""The capture range of a connector: faces 10 mm apart or closer, normals within 5° of
opposite, twist within 5° of a quarter turn. A stated choice (no published figure for
SuperBot's genderless connector was found), the sim's default `DockTolerance`; the curl
brings the ends to about 1 mm and 0.1° (``docs/findings.md``)."""

ENDS = (Port.FRONT, Port.BACK)
"""The faces that seek a mate: a chain's ends."""


def build_chain(
    world: World,
    n: int,
    *,
    angles: Sequence[tuple[float, float, float]] | None = None,
    params: ModuleParams | None = None,
    layout: ModuleLayout | None = None,
    side: Side = "left",
) -> Loop:
    """Lay a chain of ``n`` modules on its ``side`` (``left``/``right``) at ``angles``."""
    layout = layout or superbot_layout()
    params = params or ModuleParams()
    joints = list(angles or [STRAIGHT] * n)
    poses = layout.standing_loop_poses(joints, on=side)
    modules = []
    for i, pose in enumerate(poses):
        colour = ((0.93, 0.55, 0.20, 1.0), (0.16, 0.45, 0.70, 1.0))[i % 2]
        module = SuperBotModule(world, pose, layout=layout, params=params, colour=colour)
        module.reset_joints(joints[i])
        module.drive(joints[i])
        modules.append(module)
    wiring = Wiring()
    for i in range(n - 1):
        back, front = modules[i].faces[Port.BACK], modules[i + 1].faces[Port.FRONT]
        connector = dock(world, back, front, strength=params.strength, tolerance=None)
        wiring.add(End(i, Port.BACK), End(i + 1, Port.FRONT), connector)
    return Loop(world, modules, wiring)


def free_ends(loop: Loop) -> list[End]:
    """Every FRONT or BACK face with nothing docked to it."""
    return [End(i, p) for i in range(len(loop)) for p in ENDS if loop.neighbour(End(i, p)) is None]


def _face(loop: Loop, end: End) -> Face:
    return loop.modules[end.module].faces[end.port]


@dataclass
class EndSeeker:
    """Docks free end faces that come within ``tolerance`` (module docstring)."""

    tolerance: DockTolerance = CAPTURE
    docked: list[tuple[float, End, End]] = field(default_factory=list)
    """Connectors made: (time, the two ends)."""
    closest: float | None = None
    """The smallest gap between two free end faces seen up to their latch, m (the gap at the
    latch, as the ends close in)."""
    latch: Alignment | None = None
    """How far from mating the first pair was when it latched."""

    def seek(self, loop: Loop, now: float) -> list[tuple[End, End]]:
        """Dock every pair of free end faces aligned within the tolerance now."""
        made = []
        ends = free_ends(loop)
        for x, a in enumerate(ends):
            for b in ends[x + 1 :]:
                if a.module == b.module or loop.neighbour(a) or loop.neighbour(b):
                    continue
                fa, fb = _face(loop, a), _face(loop, b)
                found = alignment(loop.world, fa, fb)
                gap = found.distance
                self.closest = gap if self.closest is None else min(self.closest, gap)
                strength = loop.modules[0].params.strength
                connector = dock_if_aligned(
                    loop.world, fa, fb, strength=strength, tolerance=self.tolerance
                )
                if connector is not None:
                    loop.wiring.add(a, b, connector)
                    self.docked.append((now, a, b))
                    self.latch = self.latch or found
                    made.append((a, b))
        return made
