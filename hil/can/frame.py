"""A python-can message that is cheap to build and to copy.

python-can's virtual bus deep-copies every frame once per receiver (``copy.deepcopy``), which
costs ≈ 4.5 µs through the generic deepcopy machinery and was the largest single cost of a
virtual-time run.  A frame's fields are immutable in practice (``data`` is copied into a new
bytearray), so :class:`Frame` copies itself slot by slot without going through
``can.Message.__init__`` (≈ 0.3 µs, ≈ 0.9 µs with ``copy.deepcopy``'s own dispatch), and
:meth:`Frame.data_frame` builds the frames the bench and the TCU send the same way (≈ 0.5 µs
instead of ≈ 1.5 µs for ``can.Message(...)``).  It *is* a ``can.Message``: every python-can bus,
writer and reader treats it as one.
"""

from __future__ import annotations

from typing import Any

import can

__all__ = ["FD_LENGTHS", "Frame", "fd_frame_length"]

_new = object.__new__

#: The payload lengths a CAN FD frame can have (DLC 0..15).
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
_FD_LENGTHS = frozenset(FD_LENGTHS)


def fd_frame_length(length: int) -> int:
    """The shortest CAN FD payload length that holds ``length`` bytes (the frame is padded)."""
    for n in FD_LENGTHS:
        if n >= length:
            return n
    return length  # longer than any FD frame: refused when the database is loaded


class Frame(can.Message):
    __slots__ = ()

    @classmethod
    def data_frame(
        cls,
        arbitration_id: int,
        data: bytes | bytearray,
        *,
        is_extended_id: bool = False,
        is_fd: bool = False,
        bitrate_switch: bool = False,
        timestamp: float = 0.0,
    ) -> Frame:
        """A data frame as ``can.Message(..., check=False)`` would build it, without the
        generic constructor (the per-frame hot path of the bench and the TCU).  An FD payload
        whose length no DLC gives (9 bytes, 33 bytes ...) is padded with zeros to the next
        length one does (12, 48 ...), as a CAN FD controller sends it."""
        if is_fd and len(data) > 8 and len(data) not in _FD_LENGTHS:
            data = bytes(data) + bytes(fd_frame_length(len(data)) - len(data))
        frame = _new(cls)
        frame.timestamp = timestamp
        frame.arbitration_id = arbitration_id
        frame.is_extended_id = is_extended_id
        frame.is_remote_frame = False
        frame.is_error_frame = False
        frame.channel = None
        frame.data = bytearray(data)
        frame.dlc = len(data)
        frame.is_fd = is_fd
        frame.is_rx = True
        frame.bitrate_switch = bitrate_switch
        frame.error_state_indicator = False
        return frame

    def __deepcopy__(self, memo: dict[int, Any] | None = None) -> Frame:
        clone = _new(Frame)
        clone.timestamp = self.timestamp
        clone.arbitration_id = self.arbitration_id
        clone.is_extended_id = self.is_extended_id
        clone.is_remote_frame = self.is_remote_frame
        clone.is_error_frame = self.is_error_frame
        clone.channel = self.channel
        clone.dlc = self.dlc
        clone.data = bytearray(self.data)
        clone.is_fd = self.is_fd
        clone.is_rx = self.is_rx
        clone.bitrate_switch = self.bitrate_switch
        clone.error_state_indicator = self.error_state_indicator
        return clone
