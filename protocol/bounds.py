"""The parameter conditions the verification derived, in one place the program can check.

Each function states a bound from ``docs/findings.md`` (and names the test that confirms it
tight); `protocol.controller.ControllerConfig` takes its defaults from them and refuses a
configuration that breaks one. ``n`` is the number of modules (for loop detection: of the
largest configuration), ``delay`` the delivery deadline D in ticks.

Loop detection (section *Loop detection*, `tests/specs/test_loop_bounds.py`):

- `min_period`: hormones circulating a just-closed loop all die iff at most ``k`` are in
  flight on a chain, i.e. ``k * G > (n - 1) * D`` (plus AC's lag ``P + D`` in a stack: a
  sufficient choice; at ``P = 1`` the checker finds ``G > n * D`` enough, one less);
- `min_timeout`: no false loop from power-up iff ``T >= G + (n - 2) * D + 1`` (n >= 3);
- `settling_bound`: after the last topology change a module off every loop may still hold
  ``isInLoop = true`` for at most ``2G + (n - 2) * D`` ticks;
- `stabilisation_bound`: every ``isInLoop`` equals the truth, for ever, at most
  ``max((n - 1) * D + T, 2G + (n - 2) * D)`` ticks after the last topology change.

Connection sensing (sections *Loop detection* and *Faults*, `protocol.ac`):

- `ac_lag`: a new link is reported at most ``k·P + D`` ticks after it is made (the first
  probe within ``P + D``, then ``k - 1`` more, ``P`` apart); this is the lag `min_period`
  adds in a stack;
- `ac_removal_lag`: a removed link is reported at most ``W + 1`` ticks after it broke
  (`tests/specs/test_ac_loss.py` measures both on the checker);
- `min_window`: ``W >= P + D``, or a present link flaps on a lossless network;
- `loss_run`: how many probes in a row must be lost before a present link reads missing
  when every hop takes the same time (``floor(W / P)``; ``floor((W - D) / P)`` at worst
  when a hop takes any time up to D);
- `lossy_window`: the window of the lossy profile (`protocol.controller.ControllerConfig.lossy`),
  ``LOSSY_RUN`` probes lost in a row on the worst schedule: ``W = LOSSY_RUN·P + D``. With
  ``LOSSY_RUN = 12`` a link holds with under one false flip per 1,000 hours up to 20% loss
  and a break is read within ``W + 1`` ticks (14 at P = D = 1: 0.47 s at 30 Hz), section
  *Faults* of the findings.

Ring size (section *Ring size and leader election*):

- `min_quiet`: deciding the estimate after ``Q`` quiet ticks is safe from ``Q = N * D + 1``
  (checked for N = 3 and 4, `tests/specs/test_election_ringsize.py`).

Examples
--------
>>> min_period(6, 2), min_timeout(6, 2, 11), stabilisation_bound(6, 2, 11, 20)
(11, 20, 30)
>>> min_quiet(10, 1)
11
>>> ac_lag(1, 1), ac_lag(1, 1, confirm=3), ac_removal_lag(10), min_window(1, 1), loss_run(1, 9)
(2, 4, 11, 2, 9)
"""

from __future__ import annotations

__all__ = [
    "LOSSY_CONFIRM",
    "LOSSY_RUN",
    "ac_lag",
    "ac_removal_lag",
    "loss_run",
    "lossy_window",
    "min_period",
    "min_quiet",
    "min_timeout",
    "min_window",
    "settling_bound",
    "stabilisation_bound",
]


LOSSY_RUN = 12
"""Probes lost in a row before the lossy profile reads a present link missing (at worst)."""

LOSSY_CONFIRM = 2
"""The lossy profile's hysteresis: probes before a missing port reads connected again."""


def ac_lag(period: int, delay: int, *, confirm: int = 1) -> int:
    """Ticks AC may take to report a new link: the next probe, then its delivery, and with
    hysteresis ``k - 1`` probes more (``k·P + D``; ``P + D`` without)."""
    return confirm * period + delay


def ac_removal_lag(window: int) -> int:
    """Ticks AC may take to report a removed link: ``W + 1`` (silent ports read missing)."""
    return window + 1


def min_window(period: int, delay: int) -> int:
    """The smallest window ``W`` with which a present link never reads missing: ``P + D``."""
    return period + delay


def loss_run(period: int, window: int) -> int:
    """Probes lost in a row that make a present link read missing, every hop taking the same
    time: the ``floor(W / P)`` probes due in the window after the last one that arrived."""
    return window // period


def lossy_window(period: int, delay: int, *, run: int = LOSSY_RUN) -> int:
    """The window with which ``run`` probes in a row must be lost, whatever each hop takes
    up to ``D``, before a present link reads missing: ``run·P + D``.

    >>> lossy_window(1, 1), lossy_window(2, 1, run=3)
    (13, 7)
    """
    return run * period + delay


def min_period(n: int, delay: int, *, memory: int = 1, lag: int = 0) -> int:
    """The smallest hormone period ``G`` with ``memory * G > (n - 1) * D + lag``.

    >>> [min_period(n, 1) for n in (2, 3, 6)], min_period(6, 2, memory=2)
    ([2, 3, 6], 6)
    """
    return ((max(1, n) - 1) * delay + lag) // memory + 1


def min_timeout(n: int, delay: int, period: int) -> int:
    """The smallest ``T`` with no false loop from power-up: ``G + (n - 2) * D + 1`` (n >= 3).

    With two modules or fewer no module off a loop is ever FT&BK, so any ``T >= 1`` works.

    >>> min_timeout(6, 2, 11), min_timeout(2, 3, 7)
    (20, 1)
    """
    return period + (n - 2) * delay + 1 if n >= 3 else 1


def settling_bound(n: int, delay: int, period: int) -> int:
    """Ticks after the last topology change during which a false loop may still be held."""
    return 2 * period + max(0, n - 2) * delay


def stabilisation_bound(n: int, delay: int, period: int, timeout: int) -> int:
    """Ticks after the last topology change until every ``isInLoop`` is right for ever."""
    return max((n - 1) * delay + timeout, settling_bound(n, delay, period))


def min_quiet(n: int, delay: int) -> int:
    """The shortest quiet period after which deciding the ring-size estimate is safe.

    ``N * D + 1`` ticks (N = 3 for D = 0, 1, 2 and N = 4 for D = 1 in the findings; the
    pattern is assumed beyond). A robot must take it for the largest loop it may form.

    >>> min_quiet(3, 0), min_quiet(3, 2), min_quiet(6, 1)
    (1, 7, 7)
    """
    return n * delay + 1
