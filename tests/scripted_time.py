"""A scripted wall clock for real-time code: time moves only when it is read or slept.

Real-time runs in the suite used to read the machine's clock, so a scheduling stall of tens of
ms on a loaded runner changed what they saw (a TCU message timed out, a frame count fell short).
On this clock the same code runs the same way every time: each reading costs ``read_cost_ns``,
each sleep lasts what was asked plus ``overshoot_ns``, and whatever else "runs in the
meantime" (another process: an external TCU) is called while the sleeper sleeps, at its own
deadlines.  Pass ``clock_ns`` and ``sleep`` to :class:`hil.clock.RealTimeClock`.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["ScriptedTime"]


class ScriptedTime:
    """``clock_ns``/``sleep`` for :class:`hil.clock.RealTimeClock`, deterministic."""

    def __init__(
        self,
        *,
        read_cost_ns: int = 200,
        overshoot_ns: int = 0,
        meanwhile: tuple[Callable[[], int], Callable[[int], None]] | None = None,
    ) -> None:
        self.now = 1_000_000_000
        self.read_cost_ns = read_cost_ns
        self.overshoot_ns = overshoot_ns
        self.sleeps = 0
        self._meanwhile = meanwhile
        """(when it next wants to run, run it at that time): another party on the same clock,
        run while the sleeper sleeps (a process of its own on a machine with a core for it)."""

    def clock_ns(self) -> int:
        self.now += self.read_cost_ns
        return self.now

    def sleep(self, seconds: float) -> None:
        if seconds <= 0:
            return
        self.sleeps += 1
        wake = self.now + round(seconds * 1e9) + self.overshoot_ns
        if self._meanwhile is not None:
            due, run = self._meanwhile
            while (at := due()) <= wake:
                self.now = max(self.now, at)
                run(self.now)
        self.now = wake
