"""Locking: a slipping element grips and its two sides snap to one speed.

When the slip of the ground, the tyre or a clutch crosses zero within a step
(:meth:`~plant.driveline.Driveline.lock_crossings`), or dogs go in
(:meth:`~plant.driveline.Driveline.engage`), two groups of bodies become one.  Their angular
momentum is kept: the common speed is the inertia-weighted mean of the two sides' speeds, each
side's inertia being everything already locked to it (:func:`engine_side_inertia`,
:func:`wheel_side_inertia`), reflected through the gear where the element joins a geared shaft.
The snap is inelastic: the kinetic energy lost (small, never negative) is returned for the
ledger to book to the element.  The speeds are then set through the chain
(:func:`set_wheel_speed`, :func:`set_engine_speed`) so every locked body follows its constraint.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from plant.branch import GearboxBranch

if TYPE_CHECKING:
    from plant.driveline import Driveline

__all__ = [
    "engine_side_inertia",
    "geared_ratio",
    "set_engine_speed",
    "set_wheel_speed",
    "snap_clutch",
    "snap_ground",
    "snap_tyre",
    "wheel_side_inertia",
]


def engine_side_inertia(d: Driveline) -> float:
    """Inertia locked to the crank: engine plus free shafts whose clutch is locked."""
    j = d.je
    for b in d.branches:
        if b.locked and b.n == 0.0:
            j += b.j
    return j


def geared_ratio(d: Driveline) -> float:
    """Ratio of the engaged gear whose clutch is locked (engine rigid with wheels), or 0."""
    for b in d.branches:
        if b.locked and b.n != 0.0:
            return b.n
    return 0.0


def _wheel_node_inertia(d: Driveline) -> float:
    """Inertia at the wheel node: the node plus the shafts geared to it."""
    j = d.jw
    for b in d.branches:
        j += b.j * b.n * b.n
    return j


def wheel_side_inertia(d: Driveline, with_engine: bool = True) -> float:
    """Inertia of everything locked to the wheel node, at the wheel (inf on the ground)."""
    j = _wheel_node_inertia(d)
    ratio = geared_ratio(d)
    if with_engine and ratio != 0.0:
        j += engine_side_inertia(d) * ratio * ratio
    if d.lt:
        j = math.inf if d.lk else j + d.jb
    return j


def set_engine_speed(d: Driveline, we: float) -> None:
    """Give the engine and the free shafts locked to it the speed ``we``."""
    d.we = we
    for b in d.branches:
        if b.locked and b.n == 0.0:
            b.w = we


def set_wheel_speed(d: Driveline, ww: float) -> None:
    """Give the wheel node ``ww`` and all that is geared or locked to it (body, engine)."""
    d.ww = ww
    if d.lt:
        d.wb = ww
    for b in d.branches:
        if b.n != 0.0:
            b.w = b.n * ww
    ratio = geared_ratio(d)
    if ratio != 0.0:
        set_engine_speed(d, ratio * ww)


def snap_ground(d: Driveline) -> float:
    """The car comes to rest: body (and what rolls with it) stop; returns the energy lost."""
    before = d.kinetic_energy_j()
    d.lk = True
    d.events += 1
    d.wb = 0.0
    if d.lt:
        set_wheel_speed(d, 0.0)
    return before - d.kinetic_energy_j()


def snap_tyre(d: Driveline) -> float:
    """Tyre grips again: wheel side and body merge at their common momentum speed; returns the
    energy lost."""
    before = d.kinetic_energy_j()
    side = wheel_side_inertia(d)  # tyre still slipping here: the wheel side without the body
    if d.lk:
        common = 0.0
    else:
        common = (side * d.ww + d.jb * d.wb) / (side + d.jb)
    d.lt = True
    d.events += 1
    d.wb = common
    set_wheel_speed(d, common)
    return before - d.kinetic_energy_j()


def snap_clutch(d: Driveline, b: GearboxBranch) -> float:
    """Lock clutch ``b`` at the common momentum speed of its two sides; returns the energy
    lost."""
    before = d.kinetic_energy_j()
    n = b.n
    if n != 0.0:
        # engine side meets wheel side through the gear, in wheel coordinates
        j_engine = engine_side_inertia(d) * n * n
        j_wheel = wheel_side_inertia(d)
        if math.isinf(j_wheel):
            common = d.ww
        else:
            common = (j_engine * (d.we / n) + j_wheel * d.ww) / (j_engine + j_wheel)
        b.locked = True
        d.invalidate()
        set_wheel_speed(d, common)
    else:
        # a free shaft meets the engine side (which may be geared to the wheels)
        j_engine = engine_side_inertia(d)
        ratio = geared_ratio(d)
        if ratio != 0.0:
            j_engine += wheel_side_inertia(d, with_engine=False) / (ratio * ratio)
        if math.isinf(j_engine):
            common = d.we
        else:
            common = (b.j * b.w + j_engine * d.we) / (b.j + j_engine)
        b.locked = True
        d.invalidate()
        if ratio != 0.0:
            set_wheel_speed(d, common / ratio)
        else:
            set_engine_speed(d, common)
    return before - d.kinetic_energy_j()
