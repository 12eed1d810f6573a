"""Run recordings as ASAM MDF 4 (``--log-format mf4``): every CAN frame in one ``can.mf4``.

:class:`Mf4Recorder` has :class:`~hil.recorder.CanRecorder`'s interface and writes through
python-can's ``MF4Writer`` (asammdf underneath), the bus logging format of the ASAM standard
that asammdf, CANape and CANoe read: ``CAN_DataFrame`` / ``CAN_ErrorFrame`` /
``CAN_RemoteFrame`` groups with ID, IDE, DLC, data, direction, and for CAN FD frames EDL, BRS
and ESI.  Channels are written as the numbers python-can reports for a BLF log of the same run
(0 for the first bus), so ``hil replay`` maps an MF4 log's channels as it maps a BLF's.

Two differences from the BLF recorder, both python-can's and asammdf's: the file is written
when the recording is closed (asammdf keeps the frames in a temporary file until then), so a
killed run leaves no MF4; and :meth:`flush` does nothing.  The start time is the recorder's
``start_epoch_s`` (the writer would take the wall clock), and so is the time of the file
history block asammdf adds when it saves (:func:`stamp_history`), so two virtual runs give
byte-identical files.
"""

from __future__ import annotations

import contextlib
import struct
from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path

import can

from hil.interrupts import deferred
from hil.python_can_import import python_can_mf4
from hil.recorder import FrameRecorder

__all__ = ["Mf4Recorder", "stamp_history"]


class Mf4Recorder(FrameRecorder):
    """Every frame of every channel, both directions, in one MF4 file (see the module)."""

    def __init__(
        self,
        path: Path,
        channels: Sequence[str],
        *,
        start_epoch_s: float,
        compression_level: int = 1,
    ) -> None:
        super().__init__(channels)
        self.path = Path(path)
        self.start_epoch_s = float(start_epoch_s)
        # the hil command imports python-can with asammdf hidden: bring MF4 back first
        self._writer = python_can_mf4().MF4Writer(self.path, compression_level=compression_level)
        # python-can stamps the file with the wall clock; a run's epoch makes reruns identical
        start = datetime.fromtimestamp(self.start_epoch_s, tz=timezone.utc)
        self._writer._mdf.header.start_time = start
        self._writer._start_time = self._writer.last_timestamp = self.start_epoch_s
        self._closed = False

    def log(self, msg: can.Message, channel: str, is_rx: bool, time_ns: int) -> None:
        """Record ``msg`` seen on ``channel`` at bench time ``time_ns`` (``is_rx``: received)."""
        index = self._index[channel]
        data = bytes(msg.data)
        limit = 64 if msg.is_fd else 8
        if len(data) > limit or not 0 <= msg.arbitration_id <= 0x1FFFFFFF:
            raise ValueError(f"not a CAN frame: id {msg.arbitration_id}, {len(data)} data bytes")
        self._writer.on_message_received(
            can.Message(
                timestamp=self.start_epoch_s + time_ns / 1e9,
                arbitration_id=msg.arbitration_id,
                is_extended_id=msg.is_extended_id,
                is_remote_frame=msg.is_remote_frame,
                is_error_frame=msg.is_error_frame,
                is_fd=msg.is_fd,
                bitrate_switch=msg.bitrate_switch,
                error_state_indicator=msg.error_state_indicator,
                dlc=len(data) if msg.is_fd else msg.dlc,
                data=data,
                channel=index,
                is_rx=is_rx,
                check=False,
            )
        )
        if is_rx:
            self._rx[channel] += 1
        else:
            self._tx[channel] += 1

    def flush_due(self, time_ns: int) -> None:
        """Nothing to do: the MF4 file is written when the recording closes."""

    def flush(self) -> None:
        """Nothing to do: the MF4 file is written when the recording closes."""

    def close(self) -> None:
        """Write and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        with deferred(), contextlib.suppress(ValueError):  # a file already closed
            self._writer.stop()
            stamp_history(self.path, round(self.start_epoch_s * 1e9))


_HD_AT = 64  # the header block follows the 64-byte identification block
_LINKS_AT = 24  # a block's links follow its 24-byte header (id, reserved, length, link count)


def stamp_history(path: Path, abs_time_ns: int) -> None:
    """Set every file history block's time to ``abs_time_ns`` (UTC, no DST offset): asammdf
    writes the wall clock there when it saves.  The blocks are found by their links (the
    header's second link, then each block's first), as MDF 4 lays them out."""
    with open(path, "r+b") as f:
        f.seek(_HD_AT)
        if f.read(4) != b"##HD":
            return
        f.seek(_HD_AT + _LINKS_AT + 8)  # hd_dg_first, then hd_fh_first
        (address,) = struct.unpack("<Q", f.read(8))
        seen: set[int] = set()
        while address and address not in seen:
            seen.add(address)
            f.seek(address)
            head = f.read(_LINKS_AT)
            if head[:4] != b"##FH":
                return
            (links,) = struct.unpack_from("<Q", head, 16)
            (next_address,) = struct.unpack("<Q", f.read(8))
            f.seek(address + _LINKS_AT + 8 * links)
            f.write(struct.pack("<qhh", abs_time_ns, 0, 0))  # abs time, tz and DST offsets
            address = next_address
