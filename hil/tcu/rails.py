"""Synchroniser control of one input shaft: engage a gear (or neutral) through its two rails.

The fork of the requested gear is driven to its engaged position once the shaft's other rail is
in neutral (the interlock allows one rail per shaft out of neutral).  The synchroniser blocks the
fork at the sync point until the shaft turns at the gear's speed, then the dogs engage; the gear
counts as engaged beyond the engaged threshold.  If it has not engaged within the sync timeout the
fork is withdrawn to neutral and tried again; after the calibrated number of retries the gear is
reported failed (the diagnostics raise a DTC and the strategy stops asking for it).

The caller moves a shaft's rails only while that shaft's clutch is open (``may_move``).
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.gearbox import RAILS_OF_SHAFT, gear_of_rail, rail_of_gear

__all__ = ["ShaftRails"]


class ShaftRails:
    """Fork targets for one shaft's two rails, from a requested gear and the fork positions."""

    def __init__(self, shaft: int, cal: TcuCalibration) -> None:
        rails = cal.rails
        self.shaft = shaft
        self.rail_ids: tuple[int, int] = RAILS_OF_SHAFT[shaft]
        self._rail_gears = tuple(
            (rail, gear_of_rail(rail, -1), gear_of_rail(rail, 1)) for rail in self.rail_ids
        )
        """(rail, gear at negative travel, gear at positive travel, 0 none) of each rail."""
        self._engaged_mm = rails.engaged_mm
        self._threshold = rails.engaged_threshold_mm
        self._band = rails.neutral_band_mm
        self._sync_ns = int(cal.timeouts.sync_ms * 1e6)
        self._neutral_ns = int(cal.timeouts.neutral_ms * 1e6)
        self._max_retries = cal.timeouts.sync_retries
        self.targets: list[float] = [0.0, 0.0]
        """Fork targets (mm) of this shaft's rails, in rail_ids order."""
        self.engaged_gear = 0
        """Gear engaged per fork position (0 none)."""
        self.request = 0
        self.retries = 0
        self.failed_gears: set[int] = set()
        self.failed_rail: int | None = None
        """Rail (0-3) of the most recent failure, for the diagnostics (cleared by the reader)."""
        self._attempt_ns: int | None = None
        self._withdraw_ns: int | None = None

    def read_engaged(self, positions: list[float]) -> int:
        """Update and return the engaged gear from the fork positions."""
        thr = self._threshold
        gear = 0
        for rail, negative_gear, positive_gear in self._rail_gears:
            pos = positions[rail]
            if pos <= -thr:
                gear = negative_gear
            elif pos >= thr:
                gear = positive_gear or gear
        self.engaged_gear = gear
        return gear

    def update(self, request: int, positions: list[float], now_ns: int, may_move: bool) -> None:
        """Advance one cycle towards ``request`` (0 = neutral)."""
        self.read_engaged(positions)
        if request in self.failed_gears:
            request = 0
        if request != self.request:
            self.request = request
            self.retries = 0
            self._attempt_ns = None
            self._withdraw_ns = None
        if not may_move:
            self._attempt_ns = None
            return
        targets = self.targets
        a, b = self.rail_ids
        if request == 0:
            targets[0] = 0.0
            targets[1] = 0.0
            return
        rail, side = rail_of_gear(request)
        mine = 0 if rail == a else 1
        other_rail = b if mine == 0 else a
        if self.engaged_gear == request:
            targets[mine] = side * self._engaged_mm
            targets[1 - mine] = 0.0
            self._attempt_ns = None
            self.retries = 0
            return
        if self._withdraw_ns is not None:
            targets[mine] = 0.0
            if abs(positions[rail]) < self._band or now_ns - self._withdraw_ns > self._neutral_ns:
                self._withdraw_ns = None
                self._attempt_ns = None
            return
        if abs(positions[other_rail]) >= self._band:
            targets[1 - mine] = 0.0
            targets[mine] = 0.0
            return
        targets[mine] = side * self._engaged_mm
        if self._attempt_ns is None:
            self._attempt_ns = now_ns
        elif now_ns - self._attempt_ns > self._sync_ns:
            self.retries += 1
            if self.retries > self._max_retries:
                self.failed_gears.add(request)
                self.failed_rail = rail
                targets[mine] = 0.0
            else:
                self._withdraw_ns = now_ns
                targets[mine] = 0.0

    def busy(self) -> bool:
        """True while a requested gear is not (yet) engaged."""
        return self.request != 0 and self.engaged_gear != self.request
