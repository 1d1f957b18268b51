"""A SuperBot module as URDF: links, joints with limits, inertia, friction, from the layout.

pybullet builds each module from this description (`sim.model.SuperBotModule`), because only
a loaded URDF gives a multibody whose joint limits pybullet both enforces and reports
(``createMultiBody`` takes none; ``changeDynamics(jointLowerLimit=...)`` is not reported back
by ``getJointInfo``), and whose inertia tensors come from the file rather than from the
collision shapes (the brackets have none, so ``createMultiBody`` gave them zero inertia).
`module_urdf` returns the text; `write_module_urdf` saves it, for viewing the module in any
URDF tool.

The bodies, in `kinematics.superbot.Body` order (the base is the FRONT block):

- **Blocks.** Each block is a "D": the outer half of its k-cube (from the connector face to the
  block's joint axis) and a half-cylinder of radius k/2 about that axis, the shape of the
  semi-cylindrical blocks of M-TRAN that SuperBot's design builds on. The paper gives only
  the envelope {2k, k, k} (Section 2); a full cube cannot bend: at the regular hexagon
  {30, 90, 30} the two cubes of one module would overlap by 44 mm. The D keeps each block on
  its own side of the roll joint's plane for every pitch and yaw within +-90 degrees, so the
  two blocks of a module collide (self-collision is on) but never need to.
  Every surface is inset by `MARGIN` of k, so docked blocks do not touch; the arc is
  `ARC_SEGMENTS` chords (pybullet's own hull of a URDF cylinder made a 6-module loop
  simulate about a quarter slower).
- **Brackets.** No collision shape (they sit inside the blocks' envelope); drawn as two side
  plates and a roll hub so that a module reads as one body, not two loose cubes.
- **Mass and inertia.** Solid-body tensors: a block as a uniform k-cube, a bracket as a
  uniform box from its inbound joint to the next (k - offset long, k wide, k high), each about
  its centre of mass. Every centre of mass sits on the link's inbound joint axis (constraint
  frames are body frames), a bracket's included (a lumped-mass guess).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Iterable
from pathlib import Path

from kinematics.superbot import Body
from sim.layout import ModuleLayout
from sim.params import ModuleParams

__all__ = [
    "ARC_SEGMENTS",
    "BRACKET_RGBA",
    "MARGIN",
    "block_inertia",
    "block_obj",
    "block_profile",
    "bracket_inertia",
    "joint_limits",
    "module_urdf",
    "urdf_file",
    "write_module_urdf",
]

MARGIN = 0.01
"""Inset of every collision surface, as a fraction of k (1.5 mm at k = 6 in)."""

BRACKET_RGBA = (0.25, 0.25, 0.28, 1.0)
"""Colour of the brackets (the blocks are coloured per module)."""

ARC_SEGMENTS = 8
"""Chords of each block's half-cylinder (a finer arc rolls the same and simulates slower)."""

_NAMES = ("front_block", "front_bracket", "back_bracket", "back_block")
_MESHES = ("front_block.obj", "back_block.obj")


def block_inertia(mass: float, k: float) -> tuple[float, float, float]:
    """Principal moments of a uniform k-cube about its centre, kg m^2: m k^2 / 6 each."""
    moment = mass * k * k / 6.0
    return (moment, moment, moment)


def bracket_inertia(mass: float, length: float, k: float) -> tuple[float, float, float]:
    """Principal moments of a uniform box ``length`` x k x k about its centre, kg m^2."""
    return (
        mass * (k * k + k * k) / 12.0,
        mass * (length * length + k * k) / 12.0,
        mass * (length * length + k * k) / 12.0,
    )


def joint_limits(layout: ModuleLayout) -> tuple[tuple[float, float], ...]:
    """Lower and upper limit of each joint in link order, radians (from the geometry)."""
    limits = layout.geometry.limits
    out = []
    for joint in layout.joints:
        lo, hi = limits.bounds(joint.joint)
        out.append((math.radians(lo - joint.zero), math.radians(hi - joint.zero)))
    return tuple(out)


def _xyz(values: Iterable[float]) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def _inertial(mass: float, moments: tuple[float, float, float]) -> str:
    ixx, iyy, izz = moments
    return (
        f'<inertial><origin xyz="0 0 0"/><mass value="{mass:.9g}"/>'
        f'<inertia ixx="{ixx:.9g}" iyy="{iyy:.9g}" izz="{izz:.9g}" ixy="0" ixz="0" iyz="0"/>'
        "</inertial>"
    )


def _box(tag: str, centre: Iterable[float], size: Iterable[float], extra: str = "") -> str:
    return (
        f'<{tag}><origin xyz="{_xyz(centre)}"/>'
        f'<geometry><box size="{_xyz(size)}"/></geometry>{extra}</{tag}>'
    )


def _cylinder(
    tag: str, centre: Iterable[float], rpy: str, size: tuple[float, float], extra: str = ""
) -> str:
    radius, length = size
    return (
        f'<{tag}><origin xyz="{_xyz(centre)}" rpy="{rpy}"/>'
        f'<geometry><cylinder radius="{radius:.9g}" length="{length:.9g}"/></geometry>'
        f"{extra}</{tag}>"
    )


def block_profile(layout: ModuleLayout, outward: float) -> list[tuple[float, float]]:
    """The D block's outline in its body's x-z plane, a convex polygon (metres).

    ``outward`` is -1 for the FRONT block (its connector face towards -x), +1 for the BACK
    block. The half-circle is `ARC_SEGMENTS` chords inscribed in radius k/2 (inset).
    """
    k, a = layout.geometry.k, layout.geometry.offset
    inset = MARGIN * k
    radius, depth = k / 2 - inset, a - inset
    outline = [(outward * depth, -radius), (outward * depth, radius)]
    for i in range(ARC_SEGMENTS + 1):
        t = math.pi / 2 - math.pi * i / ARC_SEGMENTS
        outline.append((-outward * radius * math.cos(t) + 0.0, radius * math.sin(t) + 0.0))
    return outline


def block_obj(layout: ModuleLayout, outward: float) -> str:
    """The D block as a Wavefront OBJ prism (pybullet collides with its convex hull)."""
    width = layout.geometry.k / 2 - MARGIN * layout.geometry.k
    outline = block_profile(layout, outward)
    n = len(outline)
    lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, z in outline for y in (-width, width)]
    for i in range(n):  # sides: vertex 2i+1 at -y, 2i+2 at +y (OBJ counts from 1)
        j = (i + 1) % n
        lines += [
            f"f {2 * i + 1} {2 * j + 1} {2 * j + 2}",
            f"f {2 * i + 1} {2 * j + 2} {2 * i + 2}",
        ]
    for i in range(1, n - 1):  # the two caps, as fans
        lines += [f"f 1 {2 * i + 3} {2 * i + 1}", f"f 2 {2 * i + 2} {2 * i + 4}"]
    return "\n".join(lines) + "\n"


def _block(mesh: str) -> list[str]:
    return [
        f'<{tag}><origin xyz="0 0 0"/><geometry><mesh filename="{mesh}"/></geometry>{look}</{tag}>'
        for tag, look in (("collision", ""), ("visual", '<material name="block"/>'))
    ]


def _bracket(layout: ModuleLayout, *, hub: bool) -> list[str]:
    """Two side plates from the inbound joint to the next, and (front bracket) the roll hub."""
    k, a = layout.geometry.k, layout.geometry.offset
    run, plate = k - a, 0.004
    look = '<material name="bracket"/>'
    parts = [
        _box("visual", (run / 2, side * (k / 2 + plate / 2), 0.0), (run, plate, k / 2), look)
        for side in (1.0, -1.0)
    ]
    if hub:
        parts.append(_cylinder("visual", (run, 0.0, 0.0), "0 1.5707963 0", (0.3 * k, 0.01), look))
    return parts


def module_urdf(layout: ModuleLayout, params: ModuleParams) -> str:
    """The URDF text of one module (joint order pitch, roll, yaw under the paper's convention)."""
    k, run = layout.geometry.k, layout.geometry.k - layout.geometry.offset
    shell = params.mass * params.shell_fraction / 2.0
    inner = params.mass * (1.0 - params.shell_fraction) / 2.0
    friction = f'<contact><lateral_friction value="{params.friction:.9g}"/></contact>'
    bodies = {
        Body.FRONT_BLOCK: (shell, block_inertia(shell, k), _block(_MESHES[0])),
        Body.FRONT_BRACKET: (inner, bracket_inertia(inner, run, k), _bracket(layout, hub=True)),
        Body.BACK_BRACKET: (inner, bracket_inertia(inner, run, k), _bracket(layout, hub=False)),
        Body.BACK_BLOCK: (shell, block_inertia(shell, k), _block(_MESHES[1])),
    }
    r, g, b, alpha = BRACKET_RGBA
    lines = [
        '<?xml version="1.0"?>',
        '<robot name="superbot_module">',
        '<material name="block"><color rgba="0.93 0.55 0.2 1"/></material>',
        f'<material name="bracket"><color rgba="{r} {g} {b} {alpha}"/></material>',
    ]
    for body, (mass, moments, shapes) in bodies.items():
        lines.append(
            f'<link name="{_NAMES[body]}">{friction}{_inertial(mass, moments)}{"".join(shapes)}'
            "</link>"
        )
    for i, (joint, (lo, hi)) in enumerate(zip(layout.joints, joint_limits(layout), strict=True)):
        lines.append(
            f'<joint name="{joint.joint.name.lower()}" type="revolute">'
            f'<parent link="{_NAMES[i]}"/><child link="{_NAMES[i + 1]}"/>'
            f'<origin xyz="{_xyz(joint.position)}"/><axis xyz="{_xyz(joint.axis)}"/>'
            f'<limit lower="{lo:.9g}" upper="{hi:.9g}" effort="{params.torque:.9g}" '
            f'velocity="{params.speed:.9g}"/><dynamics damping="0" friction="0"/></joint>'
        )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def write_module_urdf(path: Path, layout: ModuleLayout, params: ModuleParams) -> Path:
    """Save the module's URDF to ``path``, and its two block meshes beside it."""
    for name, outward in zip(_MESHES, (-1.0, 1.0), strict=True):
        (path.parent / name).write_text(block_obj(layout, outward))
    path.write_text(module_urdf(layout, params))
    return path


_FOLDER = tempfile.TemporaryDirectory(prefix="rolltrack-urdf-")


_FILES: dict[tuple[int, ModuleParams], tuple[ModuleLayout, str]] = {}


def urdf_file(layout: ModuleLayout, params: ModuleParams) -> str:
    """A URDF file of the module for ``loadURDF`` (one per layout and parameters, per process)."""
    key = (id(layout), params)
    if key not in _FILES:  # the layout is kept with its file, so its id is not reused
        folder = Path(_FOLDER.name) / f"module_{len(_FILES)}"
        folder.mkdir()
        path = folder / "superbot_module.urdf"
        _FILES[key] = (layout, str(write_module_urdf(path, layout, params)))
    return _FILES[key][1]
