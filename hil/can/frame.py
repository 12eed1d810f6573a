"""A python-can message that is cheap to copy.

python-can's virtual bus deep-copies every frame once per receiver (``copy.deepcopy``), which
costs ≈ 4.5 µs through the generic deepcopy machinery and was the largest single cost of a
virtual-time run.  A frame's fields are immutable in practice (``data`` is copied into a new
bytearray), so :class:`Frame` copies itself field by field (≈ 1.5 µs).  It *is* a
``can.Message``: every python-can bus, writer and reader treats it as one.
"""

from __future__ import annotations

from typing import Any

import can

__all__ = ["Frame"]


class Frame(can.Message):
    __slots__ = ()

    def __deepcopy__(self, memo: dict[int, Any] | None = None) -> can.Message:
        return can.Message(
            timestamp=self.timestamp,
            arbitration_id=self.arbitration_id,
            is_extended_id=self.is_extended_id,
            is_remote_frame=self.is_remote_frame,
            is_error_frame=self.is_error_frame,
            channel=self.channel,
            dlc=self.dlc,
            data=bytearray(self.data),
            is_fd=self.is_fd,
            is_rx=self.is_rx,
            bitrate_switch=self.bitrate_switch,
            error_state_indicator=self.error_state_indicator,
            check=False,
        )
