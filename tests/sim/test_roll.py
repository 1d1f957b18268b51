"""The roll scenario: loops of 6, 8 and 10 modules roll by the reactive gait, measured."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from kinematics.superbot import Body, Face, body_transforms, face_transform
from protocol.topology import End, Port
from sim.bridge import Bridge, TokenRelay
from sim.cli import build_parser, main
from sim.commands.sim import roll_options
from sim.connectors import face_pose, quat_from_axis_angle
from sim.layout import superbot_layout
from sim.model import ModuleParams, SuperBotModule, build_loop
from sim.scenarios.config import NetworkConfig, Rates, ScenarioConfig, ScenarioError, SensorConfig
from sim.scenarios.roll import PAPER_SPEED, RollConfig, RollOutputs, run
from sim.world import PhysicsSettings, Pose, World, rotation_matrix

pytestmark = pytest.mark.sim

MODULE_LENGTH = 12 * 0.0254  # 2k
CLOSURE_ROLLING = 0.0005
"""docs/findings.md: the gap between docked faces stays below 0.5 mm while rolling ..."""
CLOSURE_ASSEMBLED = 0.0001
"""... and below 0.1 mm at assembly."""
HEADING_DRIFT_DEG = 1.0
"""docs/findings.md: the corner gait keeps the heading within a degree."""
SLIP_SHARE = 0.1
"""docs/findings.md: the ground contacts slip at under a tenth of the loop's mean speed."""


@pytest.mark.parametrize("modules", [6, 8, 10])
def test_loops_of_6_8_and_10_modules_roll_several_module_lengths_and_stay_upright(
    modules: int,
) -> None:
    result = run(RollConfig(modules=modules, seconds=6.0))
    assert result.distance > 3 * MODULE_LENGTH
    assert result.steady_speed > PAPER_SPEED
    assert result.upright
    assert abs(result.heading_drift) < HEADING_DRIFT_DEG
    assert result.slip_speed < SLIP_SHARE * result.mean_speed
    assert result.closure_error_start < CLOSURE_ASSEMBLED
    assert result.closure_error_max < CLOSURE_ROLLING


def test_holding_the_regular_polygon_stands_still() -> None:
    result = run(RollConfig(modules=6, seconds=2.0, controller=False))
    assert result.distance < 0.01
    assert result.upright


def test_a_run_is_deterministic(tmp_path: Path) -> None:
    first, second = tmp_path / "a.csv", tmp_path / "b.csv"
    run(RollConfig(modules=6, seconds=2.0, seed=3, noise_std=0.2), RollOutputs(csv=first))
    run(RollConfig(modules=6, seconds=2.0, seed=3, noise_std=0.2), RollOutputs(csv=second))
    assert first.read_bytes() == second.read_bytes()
    assert len(first.read_text().splitlines()) == 1 + 41  # header, 20 Hz for 2 s and t = 0


def test_a_run_in_another_process_gives_the_same_trajectory(tmp_path: Path) -> None:
    here, there = tmp_path / "here.csv", tmp_path / "there.csv"
    run(RollConfig(modules=6, seconds=1.0, seed=5), RollOutputs(csv=here))
    argv = ["sim", "roll", "--seconds", "1", "--seed", "5", "--csv", str(there)]
    code = f"from sim.cli import main; main({argv!r})"
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    assert here.read_bytes() == there.read_bytes()


@pytest.mark.parametrize("modules", [6, 8, 10])
def test_the_loop_assembled_from_forward_kinematics_closes(modules: int) -> None:
    with World() as world:
        loop = build_loop(world, modules)
        assert loop.closure_error() < CLOSURE_ASSEMBLED
        world.step(240)
        assert loop.closure_error() < CLOSURE_ROLLING


@pytest.mark.parametrize(
    ("axis", "angle", "expected"),
    [
        ((1, 0, 0), 0.0, (0, 0, -9.81)),
        ((1, 0, 0), math.pi / 2, (0, -9.81, 0)),
        ((1, 0, 0), math.pi, (0, 0, 9.81)),
    ],
)
def test_a_module_at_rest_reads_gravity_in_its_own_frame(
    axis: tuple[float, float, float], angle: float, expected: tuple[float, float, float]
) -> None:
    layout = superbot_layout()
    with World() as world:
        pose = Pose((0.0, 0.0, layout.block_size / 2 + 0.01), quat_from_axis_angle(axis, angle))
        module = SuperBotModule(world, pose, layout=layout, params=ModuleParams())
        module.drive((0.0, 90.0, 0.0))
        sensor = module.sensor()
        world.step(240)
        sensor.read()
        world.step(12)
        assert sensor.read() == pytest.approx(expected, abs=0.05)


def test_a_token_relayed_out_of_back_goes_round_a_docked_superbot_loop() -> None:
    with World() as world:
        loop = build_loop(world, 6)
        bridge = Bridge(TokenRelay(), 6, neighbour=loop.neighbour, latency=0.02)
        bridge.start(0.0)
        bridge.command(4, "inject", 0.0)
        for _ in range(7):
            world.step(5)
            bridge.control_step(world.time)
        assert [(m, note.data) for _, m, note in bridge.notes][:6] == [
            (5, 1),
            (0, 2),
            (1, 3),
            (2, 4),
            (3, 5),
            (4, 6),
        ]
        assert loop.neighbour(End(5, Port.BACK)) == End(0, Port.FRONT)


def test_sim_roll_writes_a_trajectory_a_summary_a_timeline_and_an_mp4(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    table, video, timeline = tmp_path / "r.csv", tmp_path / "r.mp4", tmp_path / "r.png"
    argv = ["sim", "roll", "--seconds", "0.5", "--csv", str(table), "--record", str(video)]
    assert main([*argv, "--plot", str(timeline)]) == 0
    assert "1 tick = 1 control period = 33.3 ms" in capsys.readouterr().out
    summary = json.loads(table.with_suffix(".json").read_text())
    assert summary["roll"]["modules"] == 6 and summary["ticks"]["deadline"] == 1
    assert RollConfig.from_mapping(summary["config"]) == RollConfig(seconds=0.5)
    header = table.read_text().splitlines()[0].split(",")
    assert {"m5_yaw_target", "m5_yaw_torque", "m5_mode", "m5_step", "messages"} <= set(header)
    assert video.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    assert timeline.stat().st_size > 0


@pytest.mark.skipif(sys.platform != "linux", reason="a display is assumed on macOS and Windows")
@pytest.mark.parametrize("display", [None, ":99"])
def test_gui_without_a_display_is_one_line_exit_code_2_and_no_pybullet_noise(
    display: str | None,
) -> None:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    if display is not None:
        env["DISPLAY"] = display  # named, but no X server answers there
    code = "from sim.cli import main; raise SystemExit(main(['sim', 'roll', '--gui']))"
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False
    )
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.count("\n") == 1 and "display" in done.stderr


def test_sim_roll_prints_json_and_rejects_bad_options(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sim", "roll", "--modules", "6", "--seconds", "0.5", "--format", "json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["modules"] == 6 and out["upright"] is True
    assert RollConfig.from_mapping(out["config"]) == RollConfig(seconds=0.5)  # what ran
    assert main(["sim", "roll", "--modules", "7"]) == 2
    assert "even" in capsys.readouterr().err
    assert main(["sim", "roll", "--record", "out.png", "--seconds", "1"]) == 2
    assert main(["sim", "roll", "--theta", "200"]) == 2
    assert "theta" in capsys.readouterr().err
    assert main(["sim", "roll", "--noise", "-1"]) == 2
    assert main(["sim", "roll", "--plot", "out.txt", "--seconds", "1"]) == 2
    assert "plot" in capsys.readouterr().err


@pytest.mark.parametrize("angles", [(0, 90, 0), (30, 90, 30), (-40, 150, 70), (90, 0, -90)])
def test_the_multibody_puts_every_face_where_the_kinematics_says(
    angles: tuple[float, float, float],
) -> None:
    layout = superbot_layout()
    with World() as world:
        module = SuperBotModule(
            world, Pose((0, 0, 1), (0, 0, 0, 1)), layout=layout, params=ModuleParams()
        )
        module.reset_joints(angles)
        assert module.joint_angles() == pytest.approx(angles, abs=1e-9)
        base = world.pose(module.body)
        to_base = np.linalg.inv(body_transforms(angles, geometry=layout.geometry)[Body.FRONT_BLOCK])
        for port, face in module.faces.items():
            expected = to_base @ face_transform(Face(int(port)), angles, geometry=layout.geometry)
            got = face_pose(world, face)
            position, orientation = pb.multiplyTransforms(
                *pb.invertTransform(base.position, base.orientation), got.position, got.orientation
            )
            assert position == pytest.approx(expected[:3, 3], abs=1e-6)
            assert rotation_matrix(orientation) == pytest.approx(expected[:3, :3], abs=1e-6)


def test_rolltrack_topologies_never_imports_pybullet() -> None:
    code = (
        "import sys; from sim.cli import main; main(['topologies', '-n', '2', '--count']); "
        "sys.exit('pybullet' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True)
    assert done.returncode == 0, done.stderr


def test_a_rolling_loop_shrugs_off_a_small_sideways_push_and_falls_flat_after_a_hard_one() -> None:
    nudged = run(RollConfig(modules=6, seconds=4.0, push=2.0))
    assert nudged.upright and nudged.max_tilt > 1.0
    shoved = run(RollConfig(modules=6, seconds=4.0, push=5.0))
    assert not shoved.upright and shoved.max_tilt > 80.0


def test_the_roll_configuration_takes_its_defaults_from_the_parts_it_feeds() -> None:
    config, scenario = RollConfig(), ScenarioConfig()
    assert (config.modules, config.seconds, config.seed) == (6, 20.0, 0)
    assert (config.modules, config.seconds, config.seed) == (
        scenario.modules,
        scenario.seconds,
        scenario.seed,
    )
    assert config.scenario().rates == Rates()
    assert config.scenario().sensors == SensorConfig()
    assert config.scenario().network == NetworkConfig()
    assert config.scenario().physics == PhysicsSettings()
    assert config.tip_angle == 90.0 and config.gait == "corner" and config.label == "corner"
    assert RollConfig(controller=False).label == "hold"
    custom = RollConfig(modules=8, theta=100.0, params=ModuleParams(torque=4.0), loss=0.1)
    assert RollConfig.from_mapping(json.loads(json.dumps(custom.to_mapping()))) == custom


@pytest.mark.parametrize(
    ("options", "says"),
    [
        ({"gait": "sideways"}, "gait takes corner, left-on-side, .* got 'sideways'"),
        ({"push": math.nan}, "push must be finite"),
        ({"modules": 7}, "modules must be even"),
        ({"seconds": 0.0}, "seconds must be positive"),
        ({"seed": -1}, "seed must be at least 0"),
        ({"control_hz": 500.0}, "control_hz must be at most the physics rate"),
        ({"noise_std": -1.0}, "noise_std must be at least 0"),
        ({"filter_tau": -1.0}, "filter_tau must be at least 0"),
        ({"latency": -1.0}, "latency must be at least 0"),
        ({"loss": 2.0}, "loss must be at most 1"),
        ({"theta": 200.0}, "theta 200: .*θ = 200°"),
        ({"modules": 16}, "modules 16: .*at most 14 at the default θ"),
        ({"params": {"torque": 4.0, "tork": 1.0}}, "params: unknown field 'tork'"),
    ],
)
def test_a_bad_roll_configuration_is_one_error_naming_the_field(
    options: dict[str, object], says: str
) -> None:
    with pytest.raises(ScenarioError, match=says):
        RollConfig(**options)  # type: ignore[arg-type]


def test_bad_roll_outputs_are_refused_before_a_run(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"use a \.gif or \.mp4"):
        RollOutputs(record=tmp_path / "out.png")
    with pytest.raises(ScenarioError, match="both write"):
        RollOutputs(csv=tmp_path / "x.csv", summary=tmp_path / "x.csv")
    with pytest.raises(ScenarioError, match="unknown field 'speed'"):
        RollConfig.from_mapping({"speed": 1.0})


def test_sim_roll_declares_no_defaults_of_its_own() -> None:
    # its flags are generated from RollConfig: what is not typed is the field's default
    parser, _ = build_parser()
    args = parser.parse_args(["sim", "roll"])
    assert roll_options(args) == (RollConfig(), RollOutputs())
    argv = ["sim", "roll", "-n", "8", "--noise", "0.2", "--gait", "nearest", "--csv", "r.csv"]
    config, outputs = roll_options(parser.parse_args(argv))
    assert config == RollConfig(modules=8, noise_std=0.2, gait="nearest")
    assert outputs == RollOutputs(csv=Path("r.csv"), summary=Path("r.json"))
