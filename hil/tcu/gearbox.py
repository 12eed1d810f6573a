"""Gearbox geometry as the TCU knows it: which shaft, rail and fork side carries each gear.

Odd gears and reverse sit on input shaft 1 behind clutch 1, even gears on shaft 2 behind clutch 2.
Rails are numbered 0-3 here (1-4 on CAN): rail 0 = 1(-)/3(+), rail 1 = 5(-)/R(+), rail 2 =
2(-)/4(+), rail 3 = 6(-).  This mirrors the hardware, not the plant's code (the TCU never imports
the plant).
"""

from __future__ import annotations

__all__ = [
    "RAILS_OF_SHAFT",
    "REVERSE",
    "SHAFT_GEARS",
    "gear_of_rail",
    "rail_of_gear",
    "shaft_of_gear",
    "status_gear_code",
]

REVERSE = -1

#: (gear at negative travel, gear at positive travel) for rails 0-3; 0 = no gear.
_RAIL_GEARS: tuple[tuple[int, int], ...] = ((1, 3), (5, REVERSE), (2, 4), (6, 0))

#: Shaft (1 odd, 2 even) -> its rails.
RAILS_OF_SHAFT: dict[int, tuple[int, int]] = {1: (0, 1), 2: (2, 3)}

#: Shaft -> forward gears it carries, in rising order (reverse is on shaft 1).
SHAFT_GEARS: dict[int, tuple[int, ...]] = {1: (1, 3, 5), 2: (2, 4, 6)}

_RAIL_OF_GEAR: dict[int, tuple[int, int]] = {}
for _rail, (_neg, _pos) in enumerate(_RAIL_GEARS):
    _RAIL_OF_GEAR[_neg] = (_rail, -1)
    if _pos:
        _RAIL_OF_GEAR[_pos] = (_rail, 1)


def shaft_of_gear(gear: int) -> int:
    """1 for odd gears and reverse, 2 for even gears, 0 for neutral."""
    if gear == 0:
        return 0
    return 1 if gear == REVERSE or gear % 2 == 1 else 2


def rail_of_gear(gear: int) -> tuple[int, int]:
    """(rail index 0-3, side -1/+1) of a gear."""
    return _RAIL_OF_GEAR[gear]


def gear_of_rail(rail: int, side: int) -> int:
    """Gear at one side of a rail (0 if that side carries none)."""
    neg, pos = _RAIL_GEARS[rail]
    return neg if side < 0 else pos


def status_gear_code(gear: int) -> int:
    """The DBC's GearActual code: 0 N, 1-6, 7 R."""
    return 7 if gear == REVERSE else gear
