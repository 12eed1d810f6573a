"""CAN faults: what a fault does to one frame of a message, sent or received.

The transmit path asks :func:`tx_effects` only for a message with an active fault, the receive
path asks :class:`RxFaults` only while some received message has one, so a run without CAN
faults never enters this module per frame.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import can

from hil.bench.timing_faults import DelayLine
from hil.can.codec import FD_LENGTHS, MessageCodec, frame_key
from hil.faults import CanFault, Fault
from hil.signal_map import ReceiveMessage

__all__ = ["RxFaults", "TxEffects", "bus_wide", "tx_effects", "wrong_length"]


@dataclass
class TxEffects:
    """What the active faults of a transmitted message do to its next frame."""

    cycle_ns: int
    drop: bool = False
    corrupt: bool = False
    counter_step: int = 1
    frozen: bool = False
    """Send the last payload again (counter not advanced)."""
    wrong_length: int | None = None
    delay_ns: int = 0


def tx_effects(
    faults: Iterable[CanFault],
    codec: MessageCodec,
    cycle_ns: int,
    values: list[float | None],
    positions: Mapping[str, int],
    rng: random.Random,
) -> TxEffects:
    """The effects of ``faults`` on a frame of ``codec``; an ``override_signal`` is written
    into ``values`` (the packer's values, by ``positions``) here."""
    fx = TxEffects(cycle_ns)
    for f in faults:
        kind = f.kind
        if kind == "stop":
            fx.drop = True
        elif kind == "drop":
            fx.drop = fx.drop or rng.random() < f.probability
        elif kind == "cycle_time":
            fx.cycle_ns = int(f.cycle_ms * 1_000_000)
        elif kind == "override_signal" and f.signal is not None and f.signal in positions:
            values[positions[f.signal]] = f.value
        elif kind == "bad_crc":
            fx.corrupt = True
        elif kind == "freeze_counter":
            fx.counter_step = 0
        elif kind == "skip_counter":
            fx.counter_step = f.step
        elif kind == "freeze_payload":
            fx.frozen = True
        elif kind == "bad_dlc":
            fx.wrong_length = wrong_length(codec, f.length)
        elif kind == "delay":
            fx.delay_ns = int(f.delay_ms * 1_000_000)
    return fx


class RxFaults:
    """The faults on received messages: ``by_key`` (changed in place, so the receive path can
    hold it and skip this class while it is empty) maps (bus, frame key) to the active ones."""

    def __init__(
        self,
        rx_maps: Mapping[tuple[str, int], ReceiveMessage],
        delays: DelayLine,
        rng: random.Random,
    ) -> None:
        self._rx_maps = rx_maps
        self._delays = delays
        self._rng = rng
        self.by_key: dict[tuple[str, int], list[CanFault]] = {}

    def set_active(self, active: Iterable[Fault]) -> None:
        """The faults now active (those on a received message act)."""
        active = tuple(active)
        self.by_key.clear()
        for (bus, key), rm in self._rx_maps.items():
            fl = [
                f
                for f in active
                if isinstance(f, CanFault) and f.bus == bus and f.message == rm.codec.name
            ]
            if fl:
                self.by_key[(bus, key)] = fl

    def apply(self, bus: str, msg: can.Message, t_ns: int) -> can.Message | None:
        """``msg`` (a frame, or a contained PDU split out of its container frame) as the
        faults leave it; None when dropped or held by a delay (then the delay line delivers it
        later)."""
        delays = self._delays
        key = frame_key(msg.arbitration_id, msg.is_extended_id)
        faults = self.by_key.get((bus, key))
        if not faults:
            if delays.queues and delays.held_back(bus, msg, rx=True):
                delays.hold_received(t_ns, bus, msg, bytes(msg.data))  # behind the delayed
                return None
            return msg
        data = bytearray(msg.data)
        rm = self._rx_maps[(bus, key)]
        for f in faults:
            kind = f.kind
            if kind == "stop" or (kind == "drop" and self._rng.random() < f.probability):
                return None
            crc_byte = rm.codec.crc_byte_index()
            if kind == "bad_crc" and crc_byte is not None and crc_byte < len(data):
                data[crc_byte] ^= 0xA5
            elif kind == "bad_dlc":
                length = wrong_length(rm.codec, f.length, pdu=True)
                data = bytearray(bytes(data[:length]).ljust(length, b"\0"))
            elif kind == "delay":
                due_ns = t_ns + int(f.delay_ms * 1_000_000)
                delays.hold_received(due_ns, bus, msg, bytes(data))
                return None
        if delays.queues and delays.held_back(bus, msg, rx=True):
            delays.hold_received(t_ns, bus, msg, bytes(data))  # behind the ones still delayed
            return None
        return can.Message(
            arbitration_id=msg.arbitration_id,
            data=bytes(data),
            is_extended_id=msg.is_extended_id,
            is_fd=msg.is_fd,
            bitrate_switch=msg.bitrate_switch,
            timestamp=msg.timestamp,
        )


def bus_wide(active: Iterable[Fault]) -> dict[str, list[CanFault]]:
    """The active faults on a whole bus (``flood``, ``silence``), by bus."""
    by_bus: dict[str, list[CanFault]] = {}
    for f in active:
        if isinstance(f, CanFault) and f.message is None:
            by_bus.setdefault(f.bus, []).append(f)
    return by_bus


def wrong_length(codec: MessageCodec, length: int | None, *, pdu: bool = False) -> int:
    """The payload length a ``bad_dlc`` fault sends: ``length`` when given, else one byte short
    (an FD frame: the next shorter length a DLC gives).  ``pdu``: the length of a contained
    PDU on its own (split out of its container frame), one byte short of the PDU's."""
    if length is not None:
        return length
    if codec.is_fd and codec.frame_length > 8 and not (pdu and codec.container is not None):
        shorter = [n for n in FD_LENGTHS if n < codec.frame_length]
        return shorter[-1]
    return max(codec.length - 1, 0)
