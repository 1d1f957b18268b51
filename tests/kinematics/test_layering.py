"""The kinematics layer stands alone: no protocol, sim, specs or matplotlib on import."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

MODULES = [
    "closure",
    "commands",
    "conventions",
    "errors",
    "forward",
    "frames",
    "gait",
    "geometry",
    "gravity",
    "joint_chain",
    "joints",
    "plan_checks",
    "plan_files",
    "planner",
    "plots",
    "polygon",
    "recovery",
    "recovery_plan",
    "repair",
    "statics",
    "superbot",
    "turning",
]


def test_importing_every_kinematics_module_pulls_in_no_other_layer_and_no_matplotlib() -> None:
    imports = "; ".join(f"import kinematics.{m}" for m in MODULES)
    check = (
        f"import sys; {imports}; "
        "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
        "{'protocol', 'sim', 'specs', 'matplotlib'}); print(bad)"
    )
    out = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.slow
def test_the_demo_figures_are_written(tmp_path: Path) -> None:
    from kinematics.plots import write_all

    paths = write_all(tmp_path)
    assert [p.name for p in paths] == [
        "kinematics_polygons.png",
        "kinematics_table3.png",
        "kinematics_table3_repaired.png",
        "kinematics_eq4.png",
        "kinematics_eq1.png",
        "kinematics_turning.png",
    ]
    assert all(p.stat().st_size > 10_000 for p in paths)
