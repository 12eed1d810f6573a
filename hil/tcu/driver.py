"""What the driver asks of the reference TCU: the selector lever, the paddles, manual mode.

The lever's codes are the DBC value table ``SelectorLever`` (P R N D S); ``M`` is reported (not
read) while the paddles drive in D or S.  A paddle pull is an edge: it counts once, in the cycle
it appears.  Manual mode starts with a pull in D or S and ends when the lever moves, or in D
after ``schedule.manual_timeout_s`` without a pull (S stays manual).
"""

from __future__ import annotations

from hil.tcu.calibration import TcuCalibration
from hil.tcu.values import TcuInputs

__all__ = [
    "DRIVE_LEVERS",
    "LEVER_D",
    "LEVER_M",
    "LEVER_N",
    "LEVER_P",
    "LEVER_R",
    "LEVER_S",
    "DriverCommands",
]

LEVER_P, LEVER_R, LEVER_N, LEVER_D, LEVER_S = 0, 1, 2, 3, 4
LEVER_M = 5
"""Manual: a status code only (the selector reports it, the lever never sends it)."""
DRIVE_LEVERS = frozenset({LEVER_D, LEVER_S})
"""Lever positions asking for forward drive (the paddles shift in these)."""


class DriverCommands:
    """The lever position, this cycle's paddle pulls and the manual mode they start."""

    def __init__(self, cal: TcuCalibration) -> None:
        self._timeout_ns = int(cal.schedule.manual_timeout_s * 1e9)
        self._reverse_max_kmh = cal.schedule.reverse_max_kmh
        self.lever = LEVER_N
        self.manual = False
        self._manual_until_ns = 0
        self.manual_gear = 0
        """The gear the paddles asked for and the strategy still pursues (0 none): one step
        from the engaged gear at most, held until the shift is done or the request is dropped."""
        self._paddle_up = False
        self._paddle_down = False
        self.edge_up = False
        self.edge_down = False
        """A paddle pulled this cycle (the edge, not the level)."""

    @property
    def sport(self) -> bool:
        return self.lever == LEVER_S

    @property
    def selector(self) -> int:
        """What the selector status shows: the lever, or M while the paddles drive."""
        return LEVER_M if self.manual and self.lever in DRIVE_LEVERS else self.lever

    def read(self, inp: TcuInputs, now_ns: int) -> None:
        """This cycle's lever and paddle pulls (none while the selector's message is invalid)
        and what they do to manual mode."""
        if inp.selector_valid:
            lever = int(inp.selector_lever + 0.5)
            if lever != self.lever:
                self.manual = False
            self.lever = lever if 0 <= lever <= 4 else LEVER_N
            up = inp.paddle_up > 0.5
            down = inp.paddle_down > 0.5
            self.edge_up = up and not self._paddle_up
            self.edge_down = down and not self._paddle_down
            self._paddle_up, self._paddle_down = up, down
        else:
            self.edge_up = self.edge_down = False
        if (self.edge_up or self.edge_down) and self.lever in DRIVE_LEVERS:
            self.manual = True
            self._manual_until_ns = now_ns + self._timeout_ns
        elif self.manual and self.lever == LEVER_D and now_ns > self._manual_until_ns:
            self.manual = False
        if not self.manual:
            self.manual_gear = 0

    def request(self, speed_kmh_signed: float) -> str:
        """What the lever asks for: 'N', 'D' or 'R'; a change of direction waits until the
        vehicle's signed speed (km/h, negative backwards) is within ``reverse_max_kmh``."""
        lever = self.lever
        if lever == LEVER_R:
            return "N" if speed_kmh_signed > self._reverse_max_kmh else "R"
        if lever in DRIVE_LEVERS:
            return "N" if -speed_kmh_signed > self._reverse_max_kmh else "D"
        return "N"
