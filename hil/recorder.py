"""Run recordings: every CAN frame of every channel in one BLF file.

(The signal trace of a scenario run is written by :mod:`hil.scenario.trace`.)

:class:`CanRecorder` writes through python-can's ``BLFWriter`` (read by CANoe/CANalyzer,
python-can and asammdf).  Timestamps are ``start_epoch_s`` + bench time, so with a fixed epoch
two virtual runs give byte-identical files.

Crash safety, as measured against python-can 4.6: ``BLFWriter`` keeps objects in memory until
128 KiB of them make a log container, and it writes the file header (whose start time readers
add to every timestamp) only when stopped.  A killed process would therefore lose up to 128 KiB
of frames, and what it left would carry timestamps relative to zero.  The recorder writes the
header with the real start time up front, and :meth:`CanRecorder.flush_due` forces out a
container (one ``write`` of a process-side buffer, then an OS flush) whenever the oldest
unwritten frame is ``flush_interval_ns`` (100 ms) of bench time old, rewriting the header's
counters after it.  After ``SIGKILL`` python-can reads every frame up to the last flush; the
tests check it.  (Losing power is another matter: no ``fsync`` is done.)
"""

from __future__ import annotations

import contextlib
import struct
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import TypeVar

import can
from can.io.blf import (
    CAN_MESSAGE,
    CAN_MSG_EXT,
    CAN_MSG_STRUCT,
    DIR,
    FILE_HEADER_SIZE,
    OBJ_HEADER_BASE_STRUCT,
    OBJ_HEADER_V1_STRUCT,
    REMOTE_FLAG,
    TIME_ONE_NANS,
    BLFWriter,
)

from hil.interrupts import deferred

__all__ = ["VIRTUAL_EPOCH_S", "CanRecorder", "FrameRecorder"]

#: A fixed epoch (2024-01-01T00:00:00Z) for virtual runs: logs are identical run to run.
VIRTUAL_EPOCH_S = 1_704_067_200.0

_DEFAULT_FLUSH_NS = 100_000_000
# One classic CAN frame as BLFWriter._add_object lays it out (object header, v1 header with
# nanosecond time, CAN_MESSAGE body, no padding), packed by one precompiled struct.
_CAN_OBJECT = struct.Struct(
    "<"
    + OBJ_HEADER_BASE_STRUCT.format.lstrip("<")
    + OBJ_HEADER_V1_STRUCT.format.lstrip("<")
    + CAN_MSG_STRUCT.format.lstrip("<")
)
_CAN_HEADER_SIZE = OBJ_HEADER_BASE_STRUCT.size + OBJ_HEADER_V1_STRUCT.size
_CAN_OBJECT_SIZE = _CAN_OBJECT.size
assert _CAN_OBJECT_SIZE % 4 == 0  # BLFWriter pads objects to 4 bytes: none needed here
_pack_can_object = _CAN_OBJECT.pack
_MIN_UNIX_TIME_S = 631_152_000  # BLF headers hold a calendar time only from 1990 on


_R = TypeVar("_R", bound="FrameRecorder")


class FrameRecorder:
    """What every run recording shares, whatever its file format: the channels in order (a
    frame's channel is its index), the per-channel tx/rx counts, the context manager.  A
    format adds ``log``, ``flush_due``, ``flush`` and ``close``."""

    path: Path

    def __init__(self, channels: Sequence[str]) -> None:
        if len(set(channels)) != len(channels) or not channels:
            raise ValueError("channels must be a non-empty sequence of distinct names")
        self.channels = tuple(channels)
        self._index = {name: i for i, name in enumerate(self.channels)}
        self._tx = dict.fromkeys(self.channels, 0)
        self._rx = dict.fromkeys(self.channels, 0)

    def close(self) -> None:
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({str(self.path)!r}, channels={self.channels})"

    def __enter__(self: _R) -> _R:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    @property
    def counts(self) -> dict[str, dict[str, int]]:
        """Frames logged per channel: ``{channel: {"tx": n, "rx": n, "total": n}}``."""
        return {
            name: {
                "tx": self._tx[name],
                "rx": self._rx[name],
                "total": self._tx[name] + self._rx[name],
            }
            for name in self.channels
        }


class CanRecorder(FrameRecorder):
    """Every frame of every channel, both directions, in one BLF file.

    ``channels`` become BLF channels 1..n in that order.  :meth:`log` takes the frame, its
    channel name, its direction and the bench time; the frame itself is not modified.
    """

    def __init__(
        self,
        path: Path,
        channels: Sequence[str],
        *,
        start_epoch_s: float,
        flush_interval_ns: int = _DEFAULT_FLUSH_NS,
        compression_level: int = 1,
    ) -> None:
        super().__init__(channels)
        if start_epoch_s != 0 and start_epoch_s < _MIN_UNIX_TIME_S:
            raise ValueError("start_epoch_s must be 0 or a Unix time after 1990")
        self.path = Path(path)
        self.flush_interval_ns = flush_interval_ns
        # BLF stores the start time in milliseconds; the writer truncates the same way.
        self.start_epoch_s = int(start_epoch_s * 1000) / 1000
        self._oldest_unflushed_ns: int | None = None
        # One process-side buffer larger than any container: a flush is a single write().
        self._file = open(self.path, "wb", buffering=1 << 20)  # noqa: SIM115 - closed in close()
        try:
            self._writer = BLFWriter(self._file, compression_level=compression_level)
            self._writer.start_timestamp = self.start_epoch_s
            self._writer.stop_timestamp = self.start_epoch_s
            self._rewrite_header()
        except BaseException:
            self._file.close()
            raise
        self._closed = False

    def log(self, msg: can.Message, channel: str, is_rx: bool, time_ns: int) -> None:
        """Record ``msg`` seen on ``channel`` at bench time ``time_ns`` (``is_rx``: received)."""
        index = self._index[channel]
        timestamp = self.start_epoch_s + time_ns / 1e9
        if msg.is_fd or msg.is_error_frame:
            self._log_via_message(msg, index, is_rx, timestamp)
        else:
            # Classic frames, the hot path: the bytes BLFWriter._add_object would buffer for
            # on_message_received's CAN_MESSAGE object (same float arithmetic for the time, so
            # the file is byte-identical), as one packed object and without a Message copy.
            arbitration_id = msg.arbitration_id
            dlc = msg.dlc
            data = bytes(msg.data)
            if len(data) > 8 or not 0 <= dlc <= 15 or not 0 <= arbitration_id <= 0x1FFFFFFF:
                # what an unchecked Message (a virtual bus passes anything) may hold, and no
                # CAN frame can: refused before anything is buffered, the caller counts it
                raise ValueError(f"not a CAN frame: {_frame_text(msg)}")
            if msg.is_extended_id:
                arbitration_id |= CAN_MSG_EXT
            flags = REMOTE_FLAG if msg.is_remote_frame else 0
            if not is_rx:
                flags |= DIR
            writer = self._writer
            writer.stop_timestamp = timestamp
            offset_ns = int((timestamp - self.start_epoch_s) * 1e9)
            writer._buffer.append(
                _pack_can_object(
                    b"LOBJ",
                    _CAN_HEADER_SIZE,
                    1,
                    _CAN_OBJECT_SIZE,
                    CAN_MESSAGE,
                    TIME_ONE_NANS,
                    0,
                    0,
                    offset_ns if offset_ns > 0 else 0,
                    index + 1,
                    flags,
                    dlc,
                    arbitration_id,
                    data,
                )
            )
            writer.object_count += 1
            writer._buffer_size += _CAN_OBJECT_SIZE
            if writer._buffer_size >= writer.max_container_size:
                with deferred():  # a signal mid-container would drop the container's frames
                    writer._flush()
        if is_rx:
            self._rx[channel] += 1
        else:
            self._tx[channel] += 1
        if self._oldest_unflushed_ns is None:
            self._oldest_unflushed_ns = time_ns

    def _log_via_message(self, msg: can.Message, index: int, is_rx: bool, timestamp: float) -> None:
        if (
            len(msg.data) > 64
            or not 0 <= msg.dlc <= 64
            or not 0 <= msg.arbitration_id <= 0x1FFFFFFF
        ):
            raise ValueError(f"not a CAN frame: {_frame_text(msg)}")
        self._writer.on_message_received(
            can.Message(
                timestamp=timestamp,
                arbitration_id=msg.arbitration_id,
                is_extended_id=msg.is_extended_id,
                is_remote_frame=msg.is_remote_frame,
                is_error_frame=msg.is_error_frame,
                is_fd=msg.is_fd,
                bitrate_switch=msg.bitrate_switch,
                error_state_indicator=msg.error_state_indicator,
                dlc=msg.dlc,
                data=msg.data,
                channel=index,
                is_rx=is_rx,
                check=False,
            )
        )

    def flush_due(self, time_ns: int) -> None:
        """Write buffered frames out if the oldest is ``flush_interval_ns`` old at ``time_ns``:
        call it every step and at most that much bench time is ever only in memory."""
        oldest = self._oldest_unflushed_ns
        if oldest is not None and time_ns - oldest >= self.flush_interval_ns:
            self.flush()

    def flush(self) -> None:
        """Write every buffered frame to the file now (one BLF log container)."""
        if self._closed:
            return
        # BLFWriter has no public flush; _flush() writes its buffer as one container.  A signal
        # in between would drop the container or leave the header's counts and size wrong.
        with deferred():
            self._writer._flush()
            self._rewrite_header()
            self._file.flush()
        self._oldest_unflushed_ns = None

    def _rewrite_header(self) -> None:
        """Header with the start time and the counts so far: a killed run leaves a sound file."""
        end = self._file.tell()
        self._file.seek(0)
        self._writer._write_header(max(end, FILE_HEADER_SIZE))
        self._file.seek(max(end, FILE_HEADER_SIZE))

    def close(self) -> None:
        """Flush and finish the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        with deferred():
            try:
                self._writer.stop()  # the last container and the final header; closes the file
            finally:
                if not self._file.closed:  # stop() failed (a full disk): never leak the file
                    with contextlib.suppress(OSError):
                        self._file.close()



def _frame_text(msg: can.Message) -> str:
    return f"id {msg.arbitration_id}, dlc {msg.dlc}, {len(msg.data)} data bytes"
