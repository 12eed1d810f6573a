"""Station data for one bench (:class:`BenchConfig`) and the units its parts share."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import get_type_hints

from hil.can.channels import BusSpec
from plant.interface import PlantInputs

__all__ = ["ALL_WAITING", "NS", "WHOLE_INPUTS", "BenchConfig", "frames_per_step"]

NS = 1_000_000_000
_SHORTEST_FRAME_BITS = 47
"""A classic data frame with an 11-bit id, no data and no stuff bit, and its interframe space:
the most frames a bus can carry in a given time."""
_DEFAULT_BITRATE = 1_000_000
"""For a DBC that gives no ``Baudrate``: the fastest classic CAN bus."""
ALL_WAITING = -1
"""A drain limit no count reaches: take every frame waiting."""
#: Plant inputs declared ``int`` (codes: intervention type, lever, paddles, ignition).  A decoded
#: CAN value is a float; the bench writes these as ints, as the scenario timeline does, so the
#: plant gets the types it declares (the optional compiled plant checks them).
WHOLE_INPUTS = frozenset(name for name, t in get_type_hints(PlantInputs).items() if t is int)


def frames_per_step(bitrate: int | None, step_ns: int) -> int:
    """The most frames a bus at ``bitrate`` (None: 1 Mbit/s) can deliver within one step."""
    bits = (bitrate or _DEFAULT_BITRATE) * step_ns / 1e9
    return max(1, math.ceil(bits / _SHORTEST_FRAME_BITS))


@dataclass(frozen=True)
class BenchConfig:
    """Station data for one bench: what car, which map, which buses, how fine a step."""

    vehicle: str | Path = "paper_dsg"
    signal_map: Path | None = None
    step_ns: int = 1_000_000
    buses: Mapping[str, BusSpec] | None = None
    """Bus specs by bus name; None: a private virtual channel per bus."""
    seed: int = 0
    run_tag: str = "bench"
    """Makes default virtual channel names unique to this run."""
    tx_phase: str = "aligned"
    """When each periodic message is first sent: ``"aligned"``, every message with the first
    step (then every cycle, so messages of related cycles leave in the same step); or
    ``"spread"``, the i-th message (by cycle, bus, frame id) ``i`` steps later modulo its cycle,
    so a step sends one or two frames instead of up to all of them back to back.  In real time
    on a socket bus each send costs ≈ 20 µs, so aligned frames leave up to ≈ 150 µs after the
    step and their timing jitters with how many share the step; spread keeps every frame
    within a few µs of its schedule."""
    tx_at_tick: bool = False
    """Send the frames due at ``t`` first, encoded from the state the previous step computed,
    then compute the step (one step of latency, none of jitter: in real time a frame leaves at
    its tick instead of after the step's work); False: compute the step, then send the frames
    due at ``t`` with its state (virtual time: frames carry the state at their timestamp)."""
    rx_at_bus_pace: bool = False
    """Take from each channel per step at most the frames its bitrate can carry in one step
    (:func:`frames_per_step`); the rest wait in the interface's queue for the next steps, as a
    CAN controller would deliver them.  For real time: a transport that bunches frames (UDP
    from a process that woke late) then cannot make one step do the work of many and overrun;
    the bench still keeps up with a saturated bus.  False: every waiting frame, every step."""
