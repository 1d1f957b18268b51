"""The physical parameters of a simulation: the modules, their connectors, the solver.

`ModuleParams` (a module), `DockTolerance` (when two faces dock), `Stiffness` and
`COMPLIANCES` (connector springs, `sim.compliance`), `PhysicsSettings` (the solver of a
`sim.world.World`). Their own module, without pybullet, so that both the multibody
(`sim.model`) and its URDF (`sim.urdf`) read them without importing each other, and the typed
configurations of the scenarios (`sim.scenarios.configs`) load before the physics engine does;
`sim.model`, `sim.connectors`, `sim.compliance` and `sim.world` re-export them. What is
published and what is a guess is set out in `sim.model`'s docstring and `sim.compliance`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

__all__ = [
    "COMPLIANCES",
    "DEFAULT_STRENGTH",
    "SOFT",
    "SOFTER",
    "DockTolerance",
    "ModuleParams",
    "PhysicsSettings",
    "Stiffness",
]

DEFAULT_STRENGTH = 500.0
"""Default connector strength: the ``maxForce`` (N) of the fixed constraint (notes: 500)."""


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


@dataclass(frozen=True, slots=True)
class DockTolerance:
    """How close two faces must be to dock: centre distance (m), normal and twist (degrees)."""

    distance: float = 0.01
    axis_deg: float = 5.0
    rotation_deg: float = 5.0


@dataclass(frozen=True, slots=True)
class PhysicsSettings:
    """Physics engine parameters of one world; the defaults are the measured good ones.

    Attributes
    ----------
    time_step : float
        Fixed physics step in seconds (1/240 s: loop closure error about 1 mm).
    solver_iterations : int
        Iterations of the default (multibody-safe) solver; LCP_DANTZIG and LCP_PGS tear
        closed loops of multibodies apart, so they are not offered.
    erp : float
        Global error reduction parameter, a cheap gain in closure accuracy.
    sub_steps : int
        ``numSubSteps`` (0: none). 4 is ten times more accurate and four times slower.
    gravity : float
        Magnitude of gravity along -z, m/s^2.
    ground_friction : float
        Lateral friction of the ground plane (a guess for a hard floor: 0.8).
    """

    time_step: float = 1.0 / 240.0
    solver_iterations: int = 50
    erp: float = 0.8
    sub_steps: int = 0
    gravity: float = 9.81
    ground_friction: float = 0.8


class Stiffness(NamedTuple):
    """A connector spring: linear (N/m), angular (N m/rad) stiffness and their damping."""

    linear: float
    angular: float
    linear_damping: float
    angular_damping: float

    def describe(self) -> str:
        """One line, with the deflections a 10 N load and a 1 N m torque give."""
        return (
            f"{self.linear:g} N/m and {self.angular:g} N m/rad (10 N opens "
            f"{10 / self.linear * 1000:.1f} mm, 1 N m twists "
            f"{math.degrees(1 / self.angular):.1f} deg)"
        )


SOFT = Stiffness(5000.0, 50.0, 20.0, 0.2)
SOFTER = Stiffness(1250.0, 12.5, 10.0, 0.1)
COMPLIANCES: dict[str, Stiffness | None] = {"rigid": None, "soft": SOFT, "softer": SOFTER}
"""The connector models `rolltrack sim turn --connectors` takes (``rigid``: the fixed
constraint of `sim.connectors`)."""
