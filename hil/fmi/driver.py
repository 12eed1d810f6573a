"""The FMI call sequence of one LS-BUS Network FMU at its communication points.

:class:`LsBusDriver` is the FMU side of :class:`~hil.fmi.node.LsBusNode`: given the Rx_Data
of each terminal for a point, it makes the calls docs/fmi.md lists (``fmi3DoStep``, Event
Mode, clocks, ``fmi3UpdateDiscreteStates`` iterations) and returns the Tx_Data each terminal
produced.  It knows nothing of buses; the node does the bus simulation.  The same interface
runs in the bench's process or in a worker process of its own (:mod:`hil.fmi.worker`), where
an FMU that crashes cannot take the bench with it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .archive import BusTerminal
from .slave import FmuAbort, Slave

__all__ = ["LsBusDriver", "PointResult"]

_NS = 1_000_000_000
_MAX_EVENT_ITERATIONS = 100


@dataclass(frozen=True)
class PointResult:
    """What one communication point gave: per terminal the Tx_Data of each ticked Tx clock."""

    tx: tuple[tuple[bytes, ...], ...]
    finished: bool = False
    """The FMU asked to terminate the simulation (terminateSimulation)."""
    event: bool = False
    """The point had an Event Mode."""


def step_size(t0: float, t1: float) -> float:
    """The communication step from ``t0`` to ``t1``: an ``h`` with ``t0 + h`` the smallest float
    sum at or above ``t1``, which is ``t1`` itself whenever a sum can land on it exactly.

    ``t1 - t0`` alone can land a rounding below the bench's time, and a node comparing its
    schedule with the target would then send a step late; never landing below ``t1`` prevents
    that.  Some pairs have no exact sum (``t0`` finer-grained than ``t1``: the exact sum falls
    on a tie and rounds past ``t1``); there the target is the next float above ``t1``, and the
    next step starts from the bench's own time again, so nothing accumulates.
    """
    h = t1 - t0
    for _ in range(64):  # a few ulps at most
        if t0 + h >= t1:
            break
        h = math.nextafter(h, math.inf)
    for _ in range(64):
        lower = math.nextafter(h, -math.inf)
        if t0 + h == t1 or t0 + lower < t1:
            break
        h = lower
    return h


class LsBusDriver:
    """Drives one FMI 3.0 instance (a :class:`Slave`) with the given Bus Terminals."""

    def __init__(self, slave: Slave, terminals: Sequence[BusTerminal]) -> None:
        self.slave = slave
        self.terminals = tuple(terminals)
        self._time_based = [i for i, t in enumerate(self.terminals) if not t.tx_clock_triggered]
        self._triggered = [i for i, t in enumerate(self.terminals) if t.tx_clock_triggered]
        self._fmu_ns = 0

    def start(self, now_ns: int, rx: Sequence[bytes]) -> PointResult:
        """Configure, initialise at ``now_ns`` and handle the Event Mode initialisation ends in."""
        slave = self.slave
        slave.now_ns = now_ns
        fmu = slave.fmu
        terminals = self.terminals
        structural = [t.notification for t in terminals if t.notification_structural]
        if structural:
            slave.call("fmi3EnterConfigurationMode", fmu.enterConfigurationMode)
            slave.call("fmi3SetBoolean", fmu.setBoolean, structural, [True] * len(structural))
            slave.call("fmi3ExitConfigurationMode", fmu.exitConfigurationMode)
        plain = [
            t.notification
            for t in terminals
            if t.notification is not None and not t.notification_structural
        ]
        if plain:
            slave.call("fmi3SetBoolean", fmu.setBoolean, plain, [True] * len(plain))
        slave.call("fmi3EnterInitializationMode", fmu.enterInitializationMode, None, now_ns / _NS)
        slave.call("fmi3ExitInitializationMode", fmu.exitInitializationMode)
        self._fmu_ns = now_ns
        # exitInitializationMode enters Event Mode (eventModeUsed): the configuration
        # operations a node makes at start-up are read here
        tx, finished = self._event(now_ns, rx, expect_tx=True)
        if not finished:
            slave.call("fmi3EnterStepMode", fmu.enterStepMode)
        return PointResult(tx, finished, True)

    def point(self, now_ns: int, rx: Sequence[bytes]) -> PointResult:
        """Step from the last point to ``now_ns``; Event Mode when needed."""
        slave = self.slave
        slave.now_ns = now_ns
        fmu = slave.fmu
        start = self._fmu_ns
        t0 = start / _NS
        needed, terminate, _, _ = slave.call(
            "fmi3DoStep", fmu.doStep, t0, step_size(t0, now_ns / _NS)
        )
        self._fmu_ns = now_ns
        empty: tuple[tuple[bytes, ...], ...] = tuple(() for _ in self.terminals)
        if terminate:
            return PointResult(empty, True)
        if not (needed or self._time_based or any(rx)):
            return PointResult(empty)
        slave.call("fmi3EnterEventMode", fmu.enterEventMode)
        tx, finished = self._event(now_ns, rx, expect_tx=needed)
        if not finished:
            slave.call("fmi3EnterStepMode", fmu.enterStepMode)
        return PointResult(tx, finished, True)

    # ------------------------------------------------------------------ Event Mode
    def _event(
        self, now_ns: int, rx: Sequence[bytes], expect_tx: bool
    ) -> tuple[tuple[tuple[bytes, ...], ...], bool]:
        slave = self.slave
        fmu = slave.fmu
        terminals = self.terminals
        tx: list[list[bytes]] = [[] for _ in terminals]
        ready = [i for i, blob in enumerate(rx) if blob]
        if ready:
            slave.call(
                "fmi3SetClock",
                fmu.setClock,
                [terminals[i].rx_clock for i in ready],
                [True] * len(ready),
            )
            slave.call(
                "fmi3SetBinary",
                fmu.setBinary,
                [terminals[i].rx_data for i in ready],
                [rx[i] for i in ready],
            )
        finished = False
        for iteration in range(_MAX_EVENT_ITERATIONS):
            if iteration == 0 and self._time_based:
                clocks = [terminals[i].tx_clock for i in self._time_based]
                slave.call("fmi3SetClock", fmu.setClock, clocks, [True] * len(clocks))
                self._read(self._time_based, tx)
            if self._triggered:
                self._triggered_tx(tx, expect_tx and iteration == 0)
            more, terminate, *_ = slave.call("fmi3UpdateDiscreteStates", fmu.updateDiscreteStates)
            if terminate:
                finished = True
                break
            if not more:
                break
        else:
            raise FmuAbort(
                f"FMU {slave.archive.path.name}: its discrete states still needed an update "
                f"after {_MAX_EVENT_ITERATIONS} iterations at t = {now_ns / _NS:.3f} s",
                now_ns,
            )
        return tuple(tuple(blobs) for blobs in tx), finished

    def _read(self, indices: Sequence[int], tx: list[list[bytes]]) -> None:
        slave = self.slave
        data = slave.call(
            "fmi3GetBinary", slave.fmu.getBinary, [self.terminals[i].tx_data for i in indices]
        )
        for i, blob in zip(indices, data, strict=True):
            if blob:
                tx[i].append(bytes(blob))

    def _triggered_tx(self, tx: list[list[bytes]], pending: bool) -> None:
        """The triggered Tx clocks and their Tx_Data.

        When the FMU announced pending operations (the standard: "pending Tx data shall be
        signaled by returning from fmi3DoStep with eventHandlingNeeded"), its Tx clock is
        active: Tx_Data is read first, then the clock (which a triggered output clock reports
        active once per activation; some FMUs, the LS-BUS demo nodes among them, refuse the
        data once the clock has been read).  Otherwise the clock is read first and the data
        only when it ticked.  Operations count only from a clock that ticked.
        """
        slave = self.slave
        fmu = slave.fmu
        indices = self._triggered
        clocks = [self.terminals[i].tx_clock for i in indices]
        if pending:
            data = slave.call(
                "fmi3GetBinary", fmu.getBinary, [self.terminals[i].tx_data for i in indices]
            )
            ticks = slave.call("fmi3GetClock", fmu.getClock, clocks)
            for i, tick, blob in zip(indices, ticks, data, strict=True):
                if tick and blob:
                    tx[i].append(bytes(blob))
            return
        ticks = slave.call("fmi3GetClock", fmu.getClock, clocks)
        active = [i for i, tick in zip(indices, ticks, strict=True) if tick]
        if active:
            self._read(active, tx)

    def free(self) -> None:
        self.slave.free()
