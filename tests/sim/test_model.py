"""The module as pybullet sees it: friction, inertia and joint limits read back, blocks apart."""

from __future__ import annotations

import math
from pathlib import Path

import pybullet as pb
import pytest

from kinematics.superbot import JointLimits
from sim.layout import pose_of, superbot_layout
from sim.model import ModuleParams, SuperBotModule, build_loop
from sim.scenarios.roll import RollConfig, run
from sim.urdf import block_inertia, block_profile, bracket_inertia, write_module_urdf
from sim.world import Pose, World

pytestmark = pytest.mark.sim

LINKS = (-1, 0, 1, 2)
BLOCK_GAP_MM = 0.5
"""docs/findings.md: the two blocks of a module stay at least 0.5 mm apart while rolling."""


def _module(world: World, params: ModuleParams | None = None) -> SuperBotModule:
    return SuperBotModule(
        world,
        Pose((0, 0, 1), (0, 0, 0, 1)),
        layout=superbot_layout(),
        params=params or ModuleParams(),
    )


@pytest.mark.parametrize("friction", [0.8, 0.3])
def test_every_link_has_the_friction_asked_for(friction: float) -> None:
    with World() as world:
        module = _module(world, ModuleParams(friction=friction))
        for link in LINKS:
            info = pb.getDynamicsInfo(module.body, link, physicsClientId=world.client)
            assert info[1] == pytest.approx(friction), f"link {link}"


def test_every_link_has_the_mass_and_the_solid_body_inertia_of_its_shape() -> None:
    params, layout = ModuleParams(), superbot_layout()
    k, run_ = layout.geometry.k, layout.geometry.k - layout.geometry.offset
    shell = params.mass * params.shell_fraction / 2
    inner = params.mass * (1 - params.shell_fraction) / 2
    expected = {
        -1: (shell, block_inertia(shell, k)),
        0: (inner, bracket_inertia(inner, run_, k)),
        1: (inner, bracket_inertia(inner, run_, k)),
        2: (shell, block_inertia(shell, k)),
    }
    with World() as world:
        module = _module(world)
        for link, (mass, inertia) in expected.items():
            info = pb.getDynamicsInfo(module.body, link, physicsClientId=world.client)
            assert info[0] == pytest.approx(mass)
            assert info[2] == pytest.approx(inertia)
            assert min(info[2]) > 0.0
        total = sum(
            pb.getDynamicsInfo(module.body, link, physicsClientId=world.client)[0] for link in LINKS
        )
        assert total == pytest.approx(params.mass)


def test_pybullet_reports_superbots_joint_limits_and_stops_each_joint_there() -> None:
    limits = JointLimits()
    layout = superbot_layout()
    with World() as world:
        module = _module(world)
        for index, joint in zip(module.joint_indices, layout.joints, strict=True):
            info = pb.getJointInfo(module.body, index, physicsClientId=world.client)
            lo, hi = limits.bounds(joint.joint)
            assert (info[8], info[9]) == pytest.approx(
                (math.radians(lo - joint.zero), math.radians(hi - joint.zero))
            )
            assert (info[10], info[11]) == pytest.approx(
                (module.params.torque, module.params.speed)
            )
        # A free module asked for pitch 120 and roll 200 stops at 90 and 180.
        pb.resetBasePositionAndOrientation(
            module.body, (0, 0, 2), (0, 0, 0, 1), physicsClientId=world.client
        )
        pb.setGravity(0, 0, 0, physicsClientId=world.client)
        module.drive((120.0, 200.0, -120.0))
        world.step(480)
        pitch, roll, yaw = module.joint_angles()
        assert pitch == pytest.approx(90.0, abs=2.0)
        assert roll == pytest.approx(180.0, abs=2.0)
        assert yaw == pytest.approx(-90.0, abs=2.0)


def test_the_d_shaped_block_fits_the_k_cube_and_keeps_behind_its_joint_plane() -> None:
    layout = superbot_layout()
    k, a = layout.geometry.k, layout.geometry.offset
    for outward in (-1.0, 1.0):
        outline = block_profile(layout, outward)
        xs = [x for x, _ in outline]
        zs = [z for _, z in outline]
        assert max(abs(z) for z in zs) <= k / 2
        assert max(abs(x) for x in xs) <= max(a, k - a)
        # Rotated by any angle up to 90 degrees, no point crosses the plane of the roll joint.
        for degrees in range(-90, 91, 5):
            t = math.radians(degrees)
            inward = [-outward * (x * math.cos(t) - z * math.sin(t)) for x, z in outline]
            assert max(inward) <= k - a + 1e-9


def test_two_cubes_in_place_of_the_blocks_would_overlap_by_44_mm_at_the_hexagon() -> None:
    layout = superbot_layout()
    half = 0.98 * layout.block_size / 2  # the cubes of the model before issue 13
    with World() as world:
        boxes = []
        for frame in layout.block_frames((30.0, 90.0, 30.0)):
            pose = pose_of(frame)
            boxes.append(
                world.add_box(
                    half_extents=(half,) * 3,
                    mass=1.0,
                    position=pose.position,
                    orientation=pose.orientation,
                )
            )
        points = pb.getClosestPoints(boxes[0], boxes[1], 0.1, physicsClientId=world.client)
        assert min(p[8] for p in points) == pytest.approx(-0.044, abs=0.001)


@pytest.mark.parametrize("modules", [6, 8, 10])
def test_the_two_blocks_of_a_module_never_overlap_while_rolling(modules: int) -> None:
    with World() as world:
        loop = build_loop(world, modules)
        assert min(m.block_gap() for m in loop.modules) > BLOCK_GAP_MM / 1000
    rolled = run(RollConfig(modules=modules, seconds=6.0))
    assert rolled.distance > 1.0
    assert rolled.block_gap_min > BLOCK_GAP_MM / 1000


def test_the_blocks_of_one_module_collide_with_each_other() -> None:
    with World() as world:
        module = _module(world)
        pb.setGravity(0, 0, 0, physicsClientId=world.client)
        world.step(1)

        def depths() -> list[float]:
            points = pb.getContactPoints(module.body, module.body, physicsClientId=world.client)
            return [float(p[8]) for p in points]

        assert min(depths()) > 0.0  # straight: contacts considered, at a positive distance
        # Only beyond the limits can the blocks meet: put them there and they press.
        module.reset_joints((150.0, 90.0, 150.0))
        world.step(1)
        assert min(depths()) < 0.0


def test_the_module_urdf_loads_on_its_own(tmp_path: Path) -> None:
    path = write_module_urdf(tmp_path / "superbot.urdf", superbot_layout(), ModuleParams())
    with World() as world:
        body = pb.loadURDF(str(path), physicsClientId=world.client)
        assert pb.getNumJoints(body, physicsClientId=world.client) == 3
        assert (tmp_path / "front_block.obj").exists()
