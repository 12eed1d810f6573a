"""The cyclic garbage collector held back while a ``hil`` process starts (issue 27).

A process's start builds objects that live as long as it does: the modules, the maps, the
bench, the TCU.  The collector at its defaults (a young collection every 700 new container
objects, an older one every ten of those) walked them about 120 times before the first step of
``hil run`` (12-16 ms of its 0.2 s start) and found nothing to collect.  So the ``hil``
process (:func:`hil.cli.console_main`) raises the young generation's threshold while it starts
(:func:`hold`), and when the start is over (:func:`release`: the first step of a run, the TCU
process's first cycle, a replay's first frame) freezes what the start built (:func:`gc.freeze`:
the loop's collections never walk it again) and puts the thresholds back.  Held, the collector
still runs, every :data:`HELD_THRESHOLD` new objects, so a command that never releases keeps
its memory bounded.  Without :func:`hold` (a library or a test calling the runner),
:func:`release` does nothing.
"""

from __future__ import annotations

import gc

__all__ = ["HELD_THRESHOLD", "hold", "release"]

HELD_THRESHOLD = 100_000
"""The young generation's threshold while held (a ``hil run`` start builds ~80,000)."""

_thresholds: tuple[int, int, int] | None = None
"""The thresholds to put back, while held."""


def hold() -> None:
    """Raise the young generation's threshold until :func:`release` (once per process)."""
    global _thresholds
    if _thresholds is None:
        _thresholds = gc.get_threshold()
        gc.set_threshold(HELD_THRESHOLD, *_thresholds[1:])


def release() -> None:
    """The start is over: freeze what it built and put the thresholds back (if held)."""
    global _thresholds
    if _thresholds is not None:
        thresholds, _thresholds = _thresholds, None
        gc.freeze()
        gc.set_threshold(*thresholds)
