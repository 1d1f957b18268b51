"""The physical parameters of a simulated SuperBot module (`ModuleParams`).

Its own module so that both the multibody (`sim.model`) and its URDF (`sim.urdf`) read it
without importing each other; `sim.model` re-exports it. What is published and what is a guess
is set out in `sim.model`'s docstring.
"""

from __future__ import annotations

from dataclasses import dataclass

from sim.connectors import DEFAULT_STRENGTH

__all__ = ["ModuleParams"]


@dataclass(frozen=True, slots=True)
class ModuleParams:
    """Physical parameters of one module; the dimensions are not here (they are geometry).

    Attributes
    ----------
    mass : float
        Module mass, kg. A guess (no published figure was found, see `sim.model`'s docstring):
        1.0 kg is a round figure for a 12 x 6 x 6 in module.
    shell_fraction : float
        Share of the mass in the two blocks (the rest is in the brackets). A guess.
    torque : float
        Joint torque limit, N m. Derived, not measured: enough for one joint to hold two
        neighbouring modules straight out ("load two neighboring modules in each degree of
        freedom", the paper, Section 2), 2 m g k (1 + 2) ~ 6 N m at 1 kg.
    speed : float
        Joint speed limit, rad/s (5 rad/s ~ 290 deg/s, a hobby-servo figure; a guess).
    position_gain : float
        pybullet's position gain of the joint motors.
    friction : float
        Lateral friction of every link (a guess for plastic on a hard floor).
    strength : float
        Connector strength: the ``maxForce`` of each docking constraint, N.
    """

    mass: float = 1.0
    shell_fraction: float = 0.7
    torque: float = 6.0
    speed: float = 5.0
    position_gain: float = 0.3
    friction: float = 0.8
    strength: float = DEFAULT_STRENGTH
