"""Bus load and achieved cycle times, computed from frames after a run.

A real-time run reports how regular the traffic on each channel actually was: per message the
number of frames, the mean and the largest interval between them, and per channel the share of
the bitrate the frames occupied.  Frame lengths are exact for classic CAN frames, stuff bits
included (a stuff bit follows five equal bits from the start of frame to the end of the CRC, and
the CRC-15 is computed to know those bits).  CAN FD frames are exact too, and need no CRC: their
dynamic stuffing ends with the data field, and the stuff count and the CRC-17/21 that follow
carry fixed stuff bits (one before the stuff count, one after every four bits).  A frame with
the bit-rate switch (BRS) sends from its ESI bit to the CRC delimiter at the data bitrate, the
rest at the nominal one, so a channel's load is the time its frames occupy the bus at both
rates (:func:`fd_frame_bits`, :func:`frame_time_s`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import can

__all__ = [
    "ChannelLoad",
    "MessageTiming",
    "bus_load",
    "fd_frame_bits",
    "frame_bits",
    "frame_time_s",
]

_CRC15_POLY = 0x4599
_TAIL_BITS = 1 + 1 + 1 + 7 + 3  # CRC delimiter, ACK slot, ACK delimiter, end of frame, IFS


def _crc15(bits: list[int]) -> int:
    crc = 0
    for bit in bits:
        top = ((crc >> 14) & 1) ^ bit
        crc = (crc << 1) & 0x7FFF
        if top:
            crc ^= _CRC15_POLY
    return crc


def _stuffed_length(bits: list[int]) -> int:
    """Length of ``bits`` after bit stuffing (a complement bit after five equal bits)."""
    count, run, last = 0, 0, -1
    for bit in bits:
        count += 1
        if bit == last:
            run += 1
        else:
            run, last = 1, bit
        if run == 5:
            count += 1  # the stuff bit, itself the start of a new run
            last, run = 1 - bit, 1
    return count


def _int_bits(value: int, width: int) -> list[int]:
    return [(value >> (width - 1 - i)) & 1 for i in range(width)]


def frame_bits(msg: can.Message) -> int:
    """Bits the frame occupies on the bus, including stuff bits and interframe space."""
    if msg.is_error_frame:
        return 14 + 8  # error flag + delimiter, then the interframe space
    data = b"" if msg.is_remote_frame else bytes(msg.data)
    if msg.is_fd:
        nominal, fast = fd_frame_bits(msg)
        return nominal + fast
    rtr = 1 if msg.is_remote_frame else 0
    dlc = min(msg.dlc, 8)
    if msg.is_extended_id:
        frame_id = msg.arbitration_id
        head = [
            0,
            *_int_bits(frame_id >> 18, 11),
            1,
            1,
            *_int_bits(frame_id & 0x3FFFF, 18),
            rtr,
            0,
            0,
        ]
    else:
        head = [0, *_int_bits(msg.arbitration_id, 11), rtr, 0, 0]
    bits = [*head, *_int_bits(dlc, 4)]
    for byte in data[:dlc]:
        bits.extend(_int_bits(byte, 8))
    bits.extend(_int_bits(_crc15(bits), 15))
    return _stuffed_length(bits) + _TAIL_BITS


def _stuffed_split(bits: list[int], split: int) -> tuple[int, int]:
    """Stuffed lengths of ``bits[:split]`` and of the rest, stuffing running across both (a
    stuff bit after the split's fifth equal bit belongs to the second part)."""
    count, run, last, first = 0, 0, -1, 0
    for i, bit in enumerate(bits):
        if i == split:
            first = count
        count += 1
        if bit == last:
            run += 1
        else:
            run, last = 1, bit
        if run == 5:
            count += 1
            last, run = 1 - bit, 1
    if split >= len(bits):
        first = count
    return first, count - first


def fd_frame_bits(msg: can.Message) -> tuple[int, int]:
    """(bits at the nominal bitrate, bits at the data bitrate) of a CAN FD frame, stuff bits and
    interframe space included; without BRS every bit is nominal (the second number is 0)."""
    data = bytes(msg.data)
    brs = 1 if msg.bitrate_switch else 0
    if msg.is_extended_id:
        frame_id = msg.arbitration_id
        # SOF, base id, SRR, IDE, extended id, RRS, FDF, res, BRS
        head = [0, *_int_bits(frame_id >> 18, 11), 1, 1, *_int_bits(frame_id & 0x3FFFF, 18)]
        head += [0, 1, 0, brs]
    else:
        head = [
            0,
            *_int_bits(msg.arbitration_id, 11),
            0,
            0,
            1,
            0,
            brs,
        ]  # SOF id RRS IDE FDF res BRS
    dlc = can.util.len2dlc(len(data))
    body = [0, *_int_bits(dlc, 4)]  # ESI, DLC
    for byte in data[: can.util.dlc2len(dlc)]:
        body.extend(_int_bits(byte, 8))
    arbitration, data_phase = _stuffed_split(head + body, len(head))
    crc = 17 if len(data) <= 16 else 21
    data_phase += 4 + crc + (6 if crc == 17 else 7)  # stuff count, CRC, fixed stuff bits
    tail = _TAIL_BITS  # CRC delimiter (the switch back), ACK, EOF, interframe space
    if not brs:
        return arbitration + data_phase + tail, 0
    return arbitration + tail, data_phase


def frame_time_s(msg: can.Message, bitrate: int, data_bitrate: int | None = None) -> float:
    """Seconds ``msg`` occupies a bus of ``bitrate`` (FD data phase at ``data_bitrate``, the
    nominal one when None)."""
    if msg.is_fd and not msg.is_error_frame:
        nominal, fast = fd_frame_bits(msg)
        return nominal / bitrate + fast / (data_bitrate or bitrate)
    return frame_bits(msg) / bitrate


@dataclass
class MessageTiming:
    """Achieved timing of one frame id on one channel."""

    frame_id: int
    count: int = 0
    first_s: float = 0.0
    last_s: float = 0.0
    max_gap_s: float = 0.0
    bits: int = 0
    busy_s: float = 0.0
    """Time its frames occupied the bus (both bitrates of FD frames)."""

    def as_dict(self, names: Mapping[int, str]) -> dict[str, object]:
        mean = (self.last_s - self.first_s) / (self.count - 1) if self.count > 1 else None
        return {
            "id": f"0x{self.frame_id:X}",
            "name": names.get(self.frame_id, ""),
            "count": self.count,
            "cycle_ms_mean": None if mean is None else round(mean * 1e3, 3),
            "cycle_ms_max": round(self.max_gap_s * 1e3, 3) if self.count > 1 else None,
        }


@dataclass
class ChannelLoad:
    """Load of one channel over a time span, and each message's achieved timing."""

    bitrate: int
    duration_s: float
    messages: dict[int, MessageTiming] = field(default_factory=dict)
    data_bitrate: int | None = None
    """The FD data phase's bitrate (None: FD frames are counted at the nominal bitrate)."""

    @property
    def bits(self) -> int:
        return sum(m.bits for m in self.messages.values())

    @property
    def load(self) -> float | None:
        if self.duration_s <= 0 or self.bitrate <= 0:
            return None
        return sum(m.busy_s for m in self.messages.values()) / self.duration_s

    def as_dict(self, names: Mapping[int, str]) -> dict[str, object]:
        load = self.load
        out: dict[str, object] = {"bitrate": self.bitrate}
        if self.data_bitrate is not None:
            out["data_bitrate"] = self.data_bitrate
        return {
            **out,
            "load_pct": None if load is None else round(100 * load, 3),
            "messages": [self.messages[i].as_dict(names) for i in sorted(self.messages)],
        }


def bus_load(
    frames: Iterable[tuple[str, can.Message]],
    bitrates: Mapping[str, int],
    duration_s: float,
    data_bitrates: Mapping[str, int | None] | None = None,
) -> dict[str, ChannelLoad]:
    """Per channel: load over ``duration_s`` and achieved cycle times, from (channel, frame)
    pairs in time order (frame timestamps in seconds); ``data_bitrates`` gives the FD data
    phase's bitrate per channel."""
    fast = data_bitrates or {}
    out = {
        name: ChannelLoad(bitrate=rate, duration_s=duration_s, data_bitrate=fast.get(name))
        for name, rate in bitrates.items()
    }
    for channel, msg in frames:
        load = out.get(channel)
        if load is None:
            continue
        timing = load.messages.get(msg.arbitration_id)
        if timing is None:
            timing = load.messages[msg.arbitration_id] = MessageTiming(
                msg.arbitration_id, first_s=msg.timestamp, last_s=msg.timestamp
            )
        else:
            gap = msg.timestamp - timing.last_s
            if gap > timing.max_gap_s:
                timing.max_gap_s = gap
            timing.last_s = msg.timestamp
        timing.count += 1
        if msg.is_fd and not msg.is_error_frame:
            nominal, fast_bits = fd_frame_bits(msg)
            timing.bits += nominal + fast_bits
            timing.busy_s += nominal / load.bitrate + fast_bits / (
                load.data_bitrate or load.bitrate
            )
        else:
            bits = frame_bits(msg)
            timing.bits += bits
            timing.busy_s += bits / load.bitrate
    return out
