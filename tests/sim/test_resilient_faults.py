"""The fault-tolerant program (membership epochs, kept recovery progress) in pybullet: the
runs docs/findings.md, *Faults*, reports (6 modules, the leader elected, seed 0). Each is a
minute or two of physics, so `make test-long` re-derives them; `make test` does not.
"""

from __future__ import annotations

import json
from typing import Any

import pytest

from sim.cli import main

pytestmark = [pytest.mark.sim, pytest.mark.long]

RESILIENT = ["--program", "epochs=true"]
LOSSY_AC = ["--program", "probe_window=13", "--program", "probe_confirm=2"]


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, dict[str, Any]]:
    code = main(["sim", "faults", *argv, "--format", "json"])
    return code, dict(json.loads(capsys.readouterr().out))


def test_the_leader_rebooted_mid_recovery_is_replaced_and_the_loop_still_stands(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, data = _run(capsys, "restart-leader", "--at", "12", *RESILIENT)
    assert code == 0 and data["stood"] and data["success"]
    assert data["fired"] == pytest.approx(12.0, abs=0.05)
    assert data["led_before"] == 1 and data["leaders_after"] == [4]
    assert data["stood_at"] == pytest.approx(76.4, abs=1.0)  # findings: 76.4 s
    assert data["relapses"] == 1


def test_five_percent_loss_of_every_layer_stands_with_the_lossy_window(
    capsys: pytest.CaptureFixture[str],
) -> None:
    code, data = _run(capsys, "loss", "--loss", "0.05", *RESILIENT, *LOSSY_AC)
    assert code == 0 and data["stood"]
    assert data["stood_at"] == pytest.approx(42.2, abs=1.0)  # findings: 42.2 s
    assert data["relapses"] == 0


def test_at_ten_percent_loss_no_leader_is_ever_elected(
    capsys: pytest.CaptureFixture[str],
) -> None:
    # a ring-size or election message lost within a run is not repaired (findings, Faults)
    code, data = _run(capsys, "loss", "--loss", "0.10", *RESILIENT, *LOSSY_AC)
    assert code == 1 and not data["stood"]
    assert data["leaders_after"] == [] and data["relapses"] == 0
