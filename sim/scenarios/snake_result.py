"""What one run of `sim.scenarios.snake` measured, for people (`render`) and JSON (`to_json`)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from sim.scenarios.hosted import summary_numbers
from sim.scenarios.phases import PHASES

__all__ = ["SnakeResult"]


@dataclass(frozen=True, slots=True)
class SnakeResult:
    """What one snake run measured (times in simulated seconds from power-up)."""

    modules: int
    side: str
    bend: float
    seed: int
    table: str
    torque: float
    curl_into: int
    curl_seconds: float
    capture: str
    success: bool
    closed: bool
    closest_gap: float | None
    """The gap between the free end faces when they latched (the smallest seen, if they
    never did), m."""
    latch_axis_deg: float | None
    """At the latch: the normals' angle from opposite, degrees ..."""
    latch_twist_deg: float | None
    """... and the twist from the nearest quarter turn, degrees."""
    events: dict[str, float | None]
    """When each phase ended (`sim.scenarios.phases.PHASES`)."""
    phases: dict[str, float | None]
    """Each phase's seconds."""
    time_to_roll: float | None
    leader: int | None
    sizes: tuple[int | None, ...]
    recovery_started: float | None
    terminated: float | None
    bound: float
    seconds: float
    final_tilt: float
    final_modes: tuple[str, ...]
    idle_relapses: int
    mismatches: int
    docks: int
    """Connectors latched by the ends (1: the closing one)."""
    real_time_factor: float
    program_share: float
    ticks: str
    schedule: str

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        out = summary_numbers(asdict(self))
        for key in ("events", "phases"):
            out[key] = {k: None if v is None else round(v, 3) for k, v in out[key].items()}
        return out

    def render(self) -> str:
        """A short table for people."""

        def at(t: float | None) -> str:
            return "never" if t is None else f"{t:.2f} s"

        bent = f", joints bent up to {self.bend:g}°" if self.bend else ", straight"
        rows = [
            ("snake", f"{self.modules} modules on its {self.side.upper()} faces{bent}"),
            ("command", f"Curl({self.curl_into}) at power-up, ramp {self.curl_seconds:g} s"),
            ("capture", self.capture),
            ("ends", self._ends()),
        ]
        for name in PHASES:
            spent = self.phases[name]
            shown = "-" if spent is None else f"{spent:.2f} s  (done at {at(self.events[name])})"
            rows.append((f"  {name}", shown))
        who = "none elected" if self.leader is None else f"module {self.leader}"
        rows += [
            ("power-up to rolling", at(self.time_to_roll)),
            ("sizes learned", ", ".join("-" if s is None else str(s) for s in self.sizes)),
            ("leader", who),
            ("table", f"{self.table}, joints {self.torque:g} N m"),
            ("schedule", self.schedule),
            ("bound", f"{self.bound:.1f} s"),
            ("result", "closed, stood and rolling" if self.success else "FAILED"),
            ("final tilt", f"{self.final_tilt:.1f}° (axle from horizontal)"),
            ("real-time factor", f"{self.real_time_factor:.1f}x, program {self.program_share:.0%}"),
            ("ticks", self.ticks),
        ]
        width = max(len(k) for k, _ in rows)
        return "\n".join(f"{k.ljust(width)}  {v}" for k, v in rows)

    def _ends(self) -> str:
        gap = "-" if self.closest_gap is None else f"{self.closest_gap * 1e3:.1f} mm"
        if self.latch_axis_deg is None or self.latch_twist_deg is None:
            return f"never latched (closest {gap})"
        return (
            f"latched {gap} apart, normals {self.latch_axis_deg:.1f}° and twist "
            f"{self.latch_twist_deg:.1f}° off"
        )

    def failure(self) -> str:
        """Why the run failed, in one line ('' if it succeeded)."""
        if self.success:
            return ""
        if not self.closed:
            return f"the snake's ends never came within the capture range ({self._ends()})"
        if self.events["recover"] is None:
            return "the loop closed but did not stand up within the bound"
        if self.events["roll"] is None:
            return "the loop stood but did not roll a module length within the bound"
        return "the loop rolled away but was not rolling at the end (fell again?)"
