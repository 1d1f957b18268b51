"""The one error type of a sweep file or an output folder that cannot be used (exit code 2)."""

from __future__ import annotations

__all__ = ["SweepError"]


class SweepError(ValueError):
    """A malformed sweep file, a bad grid value, an output folder of another sweep: one line
    naming the file and the field."""
