"""Lock-step frame records as python-can messages: one conversion for the bench's server and
the client-side bus adapters, so both sides hand the buses exactly the same objects."""

from __future__ import annotations

import can

from hil.can.frame import Frame

from .client import CanFrame

__all__ = ["to_can_message"]

_NS = 1_000_000_000


def to_can_message(frame: CanFrame) -> can.Message:
    """The python-can message of ``frame``, stamped with its virtual time in seconds.

    A plain data frame takes the bench's cheap :meth:`Frame.data_frame` path; a remote, error,
    BRS or ESI frame is built in full (unchecked: the protocol bounds what it carries)."""
    ts = frame.timestamp_ns / _NS
    if frame.remote or frame.error or frame.brs or frame.esi:
        return can.Message(
            arbitration_id=frame.can_id,
            data=frame.data,
            is_extended_id=frame.extended,
            is_fd=frame.fd,
            bitrate_switch=frame.brs,
            error_state_indicator=frame.esi,
            is_remote_frame=frame.remote,
            is_error_frame=frame.error,
            dlc=frame.dlc if frame.remote else None,
            timestamp=ts,
            check=False,
        )
    return Frame.data_frame(
        frame.can_id, frame.data, is_extended_id=frame.extended, is_fd=frame.fd, timestamp=ts
    )
