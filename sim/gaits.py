"""The gait mappings (Eq 1) the roll scenario can run, by name, with the pose each starts from.

Each entry builds a `sim.controllers.GaitMapping` for ``n`` modules and tip angle ``theta``:
a module's own accelerometer reading (the gravity vector in its frame, `sim.accelerometer`,
the convention of `kinematics.gravity`) to its ``(pitch, roll, yaw)``. The three readings of
the paper's index rule are `kinematics.gait.IndexOrigin`; each starts from the rest pose it
recognises (on module 0's corner, or on a docked side).

- ``corner`` (default): index 0 is the module whose middle is lowest.
- ``left-on-side``: the literal reading, index 0 the left of the two modules on the ground.
- ``leading-on-side``: on a side, index 0 the module that landed last.
- ``nearest``: ``corner`` with no dead zone: every reading takes the nearest window's angles
  (the minimal change that keeps a loop from stalling on a side).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, NamedTuple

from kinematics.gait import IndexOrigin, RollingGait, is_fallen_sideways
from kinematics.gravity import gravity_angle, wrap_degrees
from kinematics.polygon import regular_tip_angle
from sim.controllers import Angles, GaitMapping

if TYPE_CHECKING:  # sim.layout loads scipy's rotations: not for every command's flags
    from sim.layout import ModuleLayout, Stance

__all__ = ["DEFAULT_GAIT", "GAITS", "SQUEEZE", "Gait", "default_theta"]

SQUEEZE = 30.0
"""Default squeeze: θ this many degrees below the regular tip angle. The paper gives no θ;
30 rolls every size from 6 to 10 (`tests/sim/test_roll.py`)."""


def default_theta(n: int) -> float:
    """The default tip angle θ of the squeezed polygon: regular minus `SQUEEZE`, degrees."""
    return regular_tip_angle(n) - SQUEEZE


class Gait(NamedTuple):
    """A named gait: how to build its mapping, and the rest pose the loop starts from."""

    build: Callable[[int, float, ModuleLayout], GaitMapping]
    stance: Stance
    summary: str


def _rolling_gait(origin: IndexOrigin) -> Callable[[int, float, ModuleLayout], GaitMapping]:
    def build(n: int, theta: float, layout: ModuleLayout) -> GaitMapping:
        gait = RollingGait(
            n, theta, geometry=layout.geometry, convention=layout.convention, origin=origin
        )

        def mapping(reading: tuple[float, float, float]) -> Angles | None:
            angles = gait(reading)
            return None if angles is None else (angles.pitch, angles.roll, angles.yaw)

        return mapping

    return build


def _nearest(n: int, theta: float, layout: ModuleLayout) -> GaitMapping:
    """Eq 1 with no dead zone: the angles of the window nearest the module's beta."""
    gait = RollingGait(n, theta, geometry=layout.geometry, convention=layout.convention)

    def mapping(reading: tuple[float, float, float]) -> Angles | None:
        if is_fallen_sideways(reading):
            return None
        beta = gravity_angle(reading)
        entry = min(gait.entries, key=lambda e: abs(wrap_degrees(beta - e.beta)))
        return (entry.angles.pitch, entry.angles.roll, entry.angles.yaw)

    return mapping


GAITS: dict[str, Gait] = {
    "corner": Gait(_rolling_gait(IndexOrigin.CORNER), "module", "index 0 on the lowest corner"),
    "left-on-side": Gait(
        _rolling_gait(IndexOrigin.LEFT_ON_SIDE), "side", "literal: index 0 left module on a side"
    ),
    "leading-on-side": Gait(
        _rolling_gait(IndexOrigin.LEADING_ON_SIDE), "side", "index 0 the last module to land"
    ),
    "nearest": Gait(_nearest, "module", "corner, every reading takes the nearest window"),
}
DEFAULT_GAIT = "corner"
