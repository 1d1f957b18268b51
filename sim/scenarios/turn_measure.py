"""What a turning run is measured by: heading rate, radius, the twist reached, from samples.

The loop's *heading* is its axle turned into the rolling direction (`sim.trajectory`); within
a rolling cycle it wobbles by several degrees (the twisted modules tilt the axle), so the
rate is the slope of a least-squares line through the unwrapped heading over a window of
whole seconds, not a difference of two samples. Degrees per metre divide it by the speed of
the loop's centre along its path (the path of samples 0.25 s apart, which smooths the
in-cycle sway); the turning radius is ``180 / (pi * deg_per_m)``.

Examples
--------
>>> import numpy as np
>>> t = np.arange(0.0, 10.0, 0.05)
>>> fit = heading_fit(t, 3.0 * t, np.c_[np.cos(t / 10), np.sin(t / 10)])
>>> round(fit.deg_per_s, 6), round(fit.speed, 2)
(3.0, 0.1)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

__all__ = ["HeadingFit", "heading_fit", "twist_reached"]

PATH_STRIDE = 0.25
"""Seconds between the samples the path length is measured on."""

FloatArray = npt.NDArray[np.float64]


class HeadingFit(NamedTuple):
    """Heading rate (deg/s, + anticlockwise seen from above), speed along the path (m/s)."""

    deg_per_s: float
    speed: float
    seconds: float
    distance: float

    @property
    def deg_per_m(self) -> float:
        """Degrees of heading per metre rolled (0 if it did not move)."""
        return self.deg_per_s / self.speed if self.speed > 0 else 0.0

    @property
    def radius(self) -> float:
        """Turning radius, m (infinite when it does not turn)."""
        rate = abs(self.deg_per_m)
        return 180.0 / (math.pi * rate) if rate > 1e-9 else math.inf


def heading_fit(times: FloatArray, headings_deg: FloatArray, xy: FloatArray) -> HeadingFit:
    """The heading line and the speed over the samples given (time-ordered)."""
    t = np.asarray(times, dtype=float)
    if len(t) < 3 or t[-1] - t[0] <= 0:
        return HeadingFit(0.0, 0.0, 0.0, 0.0)
    heading = np.degrees(np.unwrap(np.radians(np.asarray(headings_deg, dtype=float))))
    slope = float(np.polyfit(t - t[0], heading, 1)[0])
    dt = float(np.median(np.diff(t)))
    stride = max(1, round(PATH_STRIDE / dt)) if dt > 0 else 1
    path = np.asarray(xy, dtype=float)[::stride]
    distance = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    span = float(t[::stride][-1] - t[0])
    return HeadingFit(slope, distance / span if span > 0 else 0.0, float(t[-1] - t[0]), distance)


def twist_reached(
    columns: Sequence[str], rows: Sequence[Sequence[object]], modules: int, gamma: float
) -> float:
    """How much of the commanded twist the roll joints reached: the mean of
    ``(roll - 90) / (target - 90)`` over every sample and module whose roll target is twisted
    (0 when none is)."""
    if gamma == 0:
        return 0.0
    index = {c: i for i, c in enumerate(columns)}
    shares = []
    for row in rows:
        for m in range(modules):
            target, angle = row[index[f"m{m}_roll_target"]], row[index[f"m{m}_roll_angle"]]
            if not (isinstance(target, float) and isinstance(angle, float)):
                continue
            if abs(target - 90.0) >= abs(gamma) / 2:
                shares.append((angle - 90.0) / (target - 90.0))
    return float(np.mean(shares)) if shares else 0.0
