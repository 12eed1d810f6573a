"""When a run stops early: the TCU never started, or its frames were all refused.

:class:`StartupWatch` watches the messages by which the TCU actuates the plant until each is
valid (``tcu.startup_timeout_s``); :func:`stopper` is the bench's ``should_stop`` that polls it,
takes a pending Ctrl-C/SIGTERM between two steps (:mod:`hil.interrupts`) and calls the progress
callback now and then.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from hil.bench import Bench
from hil.can.supervision import SupervisionEvent
from hil.interrupts import pending as interrupts_pending
from hil.interrupts import take_pending
from hil.signal_map import SignalMap

from .measurements import Measurement

__all__ = ["StartupWatch", "stopper"]

_NS = 1_000_000_000


class StartupWatch:
    """Says when every message by which the TCU actuates the plant (a received message with an
    ``input`` signal) has become valid, or that the startup timeout passed without it."""

    def __init__(self, bench: Bench, signal_map: SignalMap, timeout_ns: int) -> None:
        self.bench = bench
        self.timeout_ns = timeout_ns
        self.pending = [
            (bus, rm.codec.key, rm.codec.name)
            for bus, bus_map in signal_map.buses.items()
            for rm in bus_map.receive
            if any(sig.input is not None for sig in rm.signals)
        ]
        self.failed: str | None = None
        self.rejected: list[tuple[str, str, dict[str, int]]] | None = None
        """(bus, message, rejected frames by reason) of the messages whose frames came but were
        all refused by the timeout."""
        self._stopped_ns = 0
        self._next_ns = 0

    def poll(self, t_ns: int) -> bool:
        """True when the run must stop (the timeout passed with messages still invalid)."""
        if t_ns < self._next_ns:
            return False
        self._next_ns = t_ns + 10_000_000
        receivers = self.bench.receivers
        self.pending = [p for p in self.pending if not receivers[p[0]].is_valid(p[1])]
        if self.pending and t_ns >= self.timeout_ns:
            refused = [
                (bus, name, dict(receivers[bus].supervisor(key).rejected))
                for bus, key, name in self.pending
            ]
            if any(counts for _, _, counts in refused):
                self.rejected = [r for r in refused if r[2]]
                self._stopped_ns = t_ns
                return True
            missing = ", ".join(f"{name} on bus {bus!r}" for bus, _, name in self.pending)
            self.failed = (
                f"the TCU sent no valid {missing} within {self.timeout_ns / _NS:g} s "
                "(is it connected, running and on the right bus spec?)"
            )
            return True
        return False

    def _why(self) -> str:
        assert self.rejected is not None
        return "; ".join(
            f"{name} on bus {bus!r}: "
            + ", ".join(f"{n} {reason}" for reason, n in sorted(counts.items()))
            for bus, name, counts in self.rejected
        )

    def rejected_check(self) -> Measurement:
        """The failed start-up check of a run stopped because the TCU's frames were refused."""
        return Measurement(
            name="TCU frames accepted at start-up",
            unit="",
            value=None,
            limit=f"valid within {self.timeout_ns / _NS:g} s",
            passed=False,
            detail=f"every frame was rejected: {self._why()}",
        )

    def rejected_events(self) -> list[SupervisionEvent]:
        assert self.rejected is not None
        return [
            SupervisionEvent(
                time_ns=self._stopped_ns,
                bus=bus,
                message=name,
                valid=False,
                reason="start-up stopped: every frame rejected ("
                + ", ".join(f"{n} {reason}" for reason, n in sorted(counts.items()))
                + ")",
            )
            for bus, name, counts in self.rejected
        ]


def stopper(
    startup: StartupWatch,
    progress: Callable[[float, float], None] | None,
    duration_ns: int,
    wall0: float,
) -> Callable[[], bool]:
    """The bench's should_stop: the startup watch, and a progress call now and then."""
    state = {"steps": 0, "next_wall": wall0 + 0.5}
    bench = startup.bench

    def should_stop() -> bool:
        if interrupts_pending():  # Ctrl-C / SIGTERM, taken between two steps
            take_pending()
        state["steps"] += 1
        if state["steps"] % 10:
            return False
        t_ns = bench.now_ns
        if startup.pending and startup.poll(t_ns):
            return True
        if progress is not None and state["steps"] % 500 == 0:
            now = time.perf_counter()
            if now >= state["next_wall"]:
                state["next_wall"] = now + 0.5
                progress(t_ns / _NS, duration_ns / _NS)
        return False

    return should_stop
