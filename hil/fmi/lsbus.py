"""FMI-LS-BUS 1.0 CAN operations: the binary layout carried by the Rx_Data/Tx_Data variables.

Written from the standard's text (FMI-LS-BUS 1.0, "Network Abstraction" and its CAN chapter):
every operation starts with a 4-byte OP code and a 4-byte total length (header included),
followed by its arguments; numbers are little-endian; a Tx/Rx binary holds any number of
operations back to back.  Booleans are one byte, 0x00 FALSE and 0x01 TRUE.

This module is pure (no FMI, no bus): :func:`parse_operations` splits a Tx binary into
operations (or :class:`MalformedOperation` for the bytes it cannot read, which the bus
simulation answers with a Format Error), :func:`encode` writes an operation back.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass
from enum import IntEnum

from hil.can.frame import FD_LENGTHS

__all__ = [
    "ArbitrationLost",
    "ArbitrationLostBehavior",
    "BusError",
    "BusErrorCode",
    "CanFdTransmit",
    "CanStatus",
    "CanTransmit",
    "CanXlTransmit",
    "ConfigParameter",
    "Configuration",
    "Confirm",
    "ErrorFlag",
    "FormatError",
    "MalformedOperation",
    "OpCode",
    "Operation",
    "Status",
    "Wakeup",
    "encode",
    "frame_problem",
    "parse_operations",
]

MIME_TYPE_PREFIX = "application/org.fmi-standard.fmi-ls-bus.can"
"""The MIME type of a CAN terminal's Rx_Data/Tx_Data (followed by ``; version="..."``)."""

HEADER = struct.Struct("<II")
"""OP code and total length (header included)."""

_FD_LENGTHS = frozenset(FD_LENGTHS)


class OpCode(IntEnum):
    """OP codes of the CAN operations (and the bus-independent Format Error)."""

    FORMAT_ERROR = 0x01
    CAN_TRANSMIT = 0x10
    CANFD_TRANSMIT = 0x11
    CANXL_TRANSMIT = 0x12
    CONFIRM = 0x20
    ARBITRATION_LOST = 0x30
    BUS_ERROR = 0x31
    CONFIGURATION = 0x40
    STATUS = 0x41
    WAKEUP = 0x42


class BusErrorCode(IntEnum):
    BIT_ERROR = 0x01
    BIT_STUFFING_ERROR = 0x02
    FORM_ERROR = 0x03
    CRC_ERROR = 0x04
    ACK_ERROR = 0x05
    BROKEN_ERROR_FRAME = 0x06


class ErrorFlag(IntEnum):
    PRIMARY_ERROR_FLAG = 0x01
    SECONDARY_ERROR_FLAG = 0x02


class ConfigParameter(IntEnum):
    CAN_BAUDRATE = 0x01
    CANFD_BAUDRATE = 0x02
    CANXL_BAUDRATE = 0x03
    ARBITRATION_LOST_BEHAVIOR = 0x04


class ArbitrationLostBehavior(IntEnum):
    BUFFER_AND_RETRANSMIT = 0x01
    DISCARD_AND_NOTIFY = 0x02


class CanStatus(IntEnum):
    ERROR_ACTIVE = 0x01
    ERROR_PASSIVE = 0x02
    BUS_OFF = 0x03


@dataclass(frozen=True)
class CanTransmit:
    """A classic CAN frame; a remote frame (``rtr``) carries no data, ``data_length`` is its
    requested DLC."""

    id: int
    ide: bool = False
    rtr: bool = False
    data: bytes = b""
    data_length: int | None = None

    @property
    def length(self) -> int:
        return len(self.data) if self.data_length is None else self.data_length


@dataclass(frozen=True)
class CanFdTransmit:
    id: int
    ide: bool = False
    brs: bool = False
    esi: bool = False
    data: bytes = b""


@dataclass(frozen=True)
class CanXlTransmit:
    id: int
    ide: bool = False
    sec: bool = False
    sdt: int = 0
    vcid: int = 0
    af: int = 0
    data: bytes = b""


@dataclass(frozen=True)
class Confirm:
    id: int


@dataclass(frozen=True)
class ArbitrationLost:
    id: int


@dataclass(frozen=True)
class BusError:
    id: int
    error_code: int
    error_flag: int
    is_sender: bool


@dataclass(frozen=True)
class Configuration:
    """One parameter per operation: a baud rate (bit/s) or the arbitration-lost behaviour."""

    parameter: int
    value: int


@dataclass(frozen=True)
class Status:
    status: int


@dataclass(frozen=True)
class Wakeup:
    pass


@dataclass(frozen=True)
class FormatError:
    """The complete bytes of the operation that could not be read."""

    data: bytes


@dataclass(frozen=True)
class MalformedOperation:
    """Bytes of a Tx binary that are not a valid operation (``raw``: the operation's bytes, or
    the rest of the buffer when its length cannot be trusted); ``reason`` says why."""

    raw: bytes
    reason: str


Operation = (
    CanTransmit
    | CanFdTransmit
    | CanXlTransmit
    | Confirm
    | ArbitrationLost
    | BusError
    | Configuration
    | Status
    | Wakeup
    | FormatError
)

_U32 = struct.Struct("<I")
_ID_FLAGS = struct.Struct("<IBB")  # id, then two booleans
_TRANSMIT = struct.Struct("<IBBH")  # id, ide, rtr, data length
_FD_TRANSMIT = struct.Struct("<IBBBH")  # id, ide, brs, esi, data length
_XL_TRANSMIT = struct.Struct("<IBBBBIH")  # id, ide, sec, sdt, vcid, af, data length
_BUS_ERROR = struct.Struct("<IBBB")
_DATA_LENGTH = struct.Struct("<H")


def _bool(value: int, what: str) -> bool:
    if value not in (0, 1):
        raise ValueError(f"{what} is {value}, not a boolean (0x00 or 0x01)")
    return bool(value)


def _decode(code: int, body: bytes) -> Operation:
    """The operation of OP code ``code`` from its argument bytes (header stripped)."""
    n = len(body)
    if code == OpCode.CAN_TRANSMIT:
        if n < _TRANSMIT.size:
            raise ValueError(f"CAN Transmit needs {_TRANSMIT.size} argument bytes, has {n}")
        can_id, ide, rtr, dlen = _TRANSMIT.unpack_from(body)
        data = body[_TRANSMIT.size :]
        if _bool(rtr, "Rtr"):
            if data:
                raise ValueError("a remote CAN Transmit carries no data")
            return CanTransmit(can_id, _bool(ide, "Ide"), True, b"", dlen)
        if dlen != len(data):
            raise ValueError(f"Data Length {dlen} but {len(data)} data bytes")
        return CanTransmit(can_id, _bool(ide, "Ide"), False, data)
    if code == OpCode.CANFD_TRANSMIT:
        if n < _FD_TRANSMIT.size:
            raise ValueError(f"CAN FD Transmit needs {_FD_TRANSMIT.size} argument bytes, has {n}")
        can_id, ide, brs, esi, dlen = _FD_TRANSMIT.unpack_from(body)
        data = body[_FD_TRANSMIT.size :]
        if dlen != len(data):
            raise ValueError(f"Data Length {dlen} but {len(data)} data bytes")
        return CanFdTransmit(can_id, _bool(ide, "Ide"), _bool(brs, "Brs"), _bool(esi, "Esi"), data)
    if code == OpCode.CANXL_TRANSMIT:
        if n < _XL_TRANSMIT.size:
            raise ValueError(f"CAN XL Transmit needs {_XL_TRANSMIT.size} argument bytes, has {n}")
        can_id, ide, sec, sdt, vcid, af, dlen = _XL_TRANSMIT.unpack_from(body)
        data = body[_XL_TRANSMIT.size :]
        if dlen != len(data):
            raise ValueError(f"Data Length {dlen} but {len(data)} data bytes")
        return CanXlTransmit(can_id, _bool(ide, "Ide"), _bool(sec, "Sec"), sdt, vcid, af, data)
    if code in (OpCode.CONFIRM, OpCode.ARBITRATION_LOST):
        if n != 4:
            raise ValueError(f"{OpCode(code).name} has 4 argument bytes, not {n}")
        (can_id,) = _U32.unpack(body)
        return Confirm(can_id) if code == OpCode.CONFIRM else ArbitrationLost(can_id)
    if code == OpCode.BUS_ERROR:
        if n != _BUS_ERROR.size:
            raise ValueError(f"Bus Error has {_BUS_ERROR.size} argument bytes, not {n}")
        can_id, error_code, flag, sender = _BUS_ERROR.unpack(body)
        return BusError(can_id, error_code, flag, _bool(sender, "Is Sender"))
    if code == OpCode.CONFIGURATION:
        if n < 1:
            raise ValueError("Configuration has no Parameter Type")
        parameter = body[0]
        if parameter in (
            ConfigParameter.CAN_BAUDRATE,
            ConfigParameter.CANFD_BAUDRATE,
            ConfigParameter.CANXL_BAUDRATE,
        ):
            if n != 5:
                raise ValueError(f"a baud rate Configuration has 5 argument bytes, not {n}")
            return Configuration(parameter, _U32.unpack_from(body, 1)[0])
        if parameter == ConfigParameter.ARBITRATION_LOST_BEHAVIOR:
            if n != 2:
                raise ValueError(f"an arbitration Configuration has 2 argument bytes, not {n}")
            if body[1] not in (1, 2):
                raise ValueError(f"Arbitration Lost Behavior {body[1]} is neither 1 nor 2")
            return Configuration(parameter, body[1])
        raise ValueError(f"Configuration Parameter Type 0x{parameter:02X} is not defined")
    if code == OpCode.STATUS:
        if n != 1:
            raise ValueError(f"Status has 1 argument byte, not {n}")
        if body[0] not in (1, 2, 3):
            raise ValueError(f"Status {body[0]} is not ERROR_ACTIVE, ERROR_PASSIVE or BUS_OFF")
        return Status(body[0])
    if code == OpCode.WAKEUP:
        if n:
            raise ValueError(f"Wakeup has no arguments, not {n} bytes")
        return Wakeup()
    if code == OpCode.FORMAT_ERROR:
        if n < 2:
            raise ValueError("Format Error has no Data Length")
        (dlen,) = _DATA_LENGTH.unpack_from(body)
        if dlen != n - 2:
            raise ValueError(f"Data Length {dlen} but {n - 2} data bytes")
        return FormatError(body[2:])
    raise ValueError(f"OP code 0x{code:X} is not a CAN operation")


def parse_operations(buffer: bytes) -> Iterator[Operation | MalformedOperation]:
    """The operations of a Tx_Data (or Rx_Data) binary, in order.

    An operation with a readable header but bad arguments is a :class:`MalformedOperation` of
    its own bytes, and parsing goes on after it; a header that cannot be read (too short, a
    length below 8 or past the end) ends the buffer with one MalformedOperation of the rest.
    """
    view = memoryview(buffer)
    pos = 0
    end = len(buffer)
    while pos < end:
        if end - pos < HEADER.size:
            yield MalformedOperation(bytes(view[pos:]), f"{end - pos} bytes left, no header")
            return
        code, length = HEADER.unpack_from(buffer, pos)
        if length < HEADER.size or pos + length > end:
            yield MalformedOperation(
                bytes(view[pos:]), f"length {length} does not fit the {end - pos} bytes left"
            )
            return
        raw = bytes(view[pos : pos + length])
        try:
            yield _decode(code, raw[HEADER.size :])
        except ValueError as exc:
            yield MalformedOperation(raw, str(exc))
        pos += length


def _op(code: OpCode, body: bytes) -> bytes:
    return HEADER.pack(code, HEADER.size + len(body)) + body


def encode(op: Operation) -> bytes:
    """The bytes of ``op`` as the standard lays them out (header included)."""
    if isinstance(op, CanTransmit):
        if op.rtr:
            return _op(OpCode.CAN_TRANSMIT, _TRANSMIT.pack(op.id, op.ide, 1, op.length))
        return _op(OpCode.CAN_TRANSMIT, _TRANSMIT.pack(op.id, op.ide, 0, len(op.data)) + op.data)
    if isinstance(op, CanFdTransmit):
        body = _FD_TRANSMIT.pack(op.id, op.ide, op.brs, op.esi, len(op.data)) + op.data
        return _op(OpCode.CANFD_TRANSMIT, body)
    if isinstance(op, CanXlTransmit):
        head = _XL_TRANSMIT.pack(op.id, op.ide, op.sec, op.sdt, op.vcid, op.af, len(op.data))
        return _op(OpCode.CANXL_TRANSMIT, head + op.data)
    if isinstance(op, Confirm):
        return _op(OpCode.CONFIRM, _U32.pack(op.id))
    if isinstance(op, ArbitrationLost):
        return _op(OpCode.ARBITRATION_LOST, _U32.pack(op.id))
    if isinstance(op, BusError):
        body = _BUS_ERROR.pack(op.id, op.error_code, op.error_flag, op.is_sender)
        return _op(OpCode.BUS_ERROR, body)
    if isinstance(op, Configuration):
        if op.parameter == ConfigParameter.ARBITRATION_LOST_BEHAVIOR:
            return _op(OpCode.CONFIGURATION, bytes((op.parameter, op.value)))
        return _op(OpCode.CONFIGURATION, bytes((op.parameter,)) + _U32.pack(op.value))
    if isinstance(op, Status):
        return _op(OpCode.STATUS, bytes((op.status,)))
    if isinstance(op, Wakeup):
        return _op(OpCode.WAKEUP, b"")
    if isinstance(op, FormatError):
        return _op(OpCode.FORMAT_ERROR, _DATA_LENGTH.pack(len(op.data)) + op.data)
    raise TypeError(f"not an LS-BUS CAN operation: {op!r}")


def frame_problem(op: CanTransmit | CanFdTransmit) -> str | None:
    """Why a Transmit cannot be a frame on a CAN bus (an id or length out of range), or None."""
    limit = 0x1FFFFFFF if op.ide else 0x7FF
    if op.id > limit:
        return f"id 0x{op.id:X} is beyond the {'29' if op.ide else '11'}-bit range"
    if isinstance(op, CanTransmit):
        if op.length > 8:
            return f"a classic CAN frame carries at most 8 bytes, not {op.length}"
    elif len(op.data) not in _FD_LENGTHS:
        return f"{len(op.data)} bytes is not a CAN FD frame length"
    return None
