"""DBC messages compiled once into fast, pure encoders and decoders (no bus, no clock).

cantools parses the DBC and stays the reference; :class:`MessageCodec` compiles each message's
signals into (shift, mask, sign, scale, offset) tuples and encodes and decodes with integer
arithmetic on ``int.from_bytes`` / ``int.to_bytes`` of the whole payload, which is several times
faster than cantools per frame: the bench encodes or decodes every frame it handles.  Intel
(little-endian) and Motorola (big-endian) signals are both compiled; multiplexed messages and
IEEE-float signals fall back to cantools for the bit packing (the value rules stay the same).

Value rules, the same on both paths:

* physical floats in and out; a missing signal is encoded as its start value
  (``GenSigStartValue``, a raw value);
* *reserved* raw values are those the value table names with one of the *reserved names*
  (:data:`RESERVED_NAMES` by default: ``Init``, ``Error``, ``Fehler``, ``SNA``, ``Invalid``,
  ``Not available`` ...; case, ``_`` and ``-`` ignored; a map may give its own list) and that are
  among the two highest raw values of the signal or outside its [min, max] (the DBC convention
  "max = Error, max-1 = Init"; a value ``0 "Init"`` of a state enum is an ordinary state).  On
  a signed signal the two highest bit patterns (-2 and -1) count as highest too, and a value
  table entry written as the unsigned pattern (``254 "Error"`` on an 8-bit signed signal) is
  the value the bits decode to (-2).  A 1-bit signal has no reserved value (``0 "Invalid"``,
  ``1 "Valid"`` are its two states).
  Decoding a reserved value gives ``nan``; encoding ``nan`` gives the reserved value whose name
  comes first in the list (``Error`` before ``Init``), else the start value;
* out-of-range physical values saturate to the signal's [min, max] as a real sensor would, and
  saturation never lands on a reserved raw value; a value that is exactly one the value table
  names outside [min, max] (an ``SNA``) is sent as it is;
* a signal may be the bitwise inverse of another (``inverted_of`` in the map), filled in from it;
* on protected messages (:mod:`hil.can.e2e`) the alive counter and the CRC are filled in.
"""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cantools
import cantools.database
from cantools.database.can import Message as CantoolsMessage
from cantools.database.can import Signal as CantoolsSignal

from hil.can.codegen import Packer, Unpacker, bind_packer, bind_unpacker, named_or_bound
from hil.can.database_files import parse_database
from hil.can.e2e import (
    NO_PROFILE,
    CrcFunction,
    E2EConfig,
    E2EMessageSpec,
    E2EProfile,
    crc_of,
    expand_pattern,
    get_profile,
)
from hil.can.frame import FD_LENGTHS, fd_frame_length
from hil.errors import DbcError
from hil.input_files import excerpt
from plant.input_numbers import MAX_NUMBER, number_problem, number_text

__all__ = [
    "FD_LENGTHS",
    "RESERVED_NAMES",
    "BusDatabase",
    "MessageCodec",
    "MessageSettings",
    "SignalLayout",
    "contained_key",
    "database_is_fd",
    "e2e_name_problems",
    "fd_frame_length",
    "frame_key",
    "normalise_label",
    "physical_raw",
]

_NAN = math.nan
#: Value-table names that mark a raw value as "no valid value" (see the module docstring), in
#: order of preference for the value sent for NaN.
RESERVED_NAMES: tuple[str, ...] = (
    "error",
    "err",
    "fehler",
    "sna",
    "signal not available",
    "not available",
    "invalid",
    "ungueltig",
    "ungültig",
    "nicht verfuegbar",
    "nicht verfügbar",
    "fault",
    "init",
    "initial",
    "initialisierung",
    "not initialized",
)
_EXTENDED_KEY = 1 << 31
MAX_CYCLE_MS = 60_000
"""The longest cycle time a mapped message may have (a map's cycle_ms has the same bound)."""
_FLOAT32_MAX = 3.4028234663852886e38
# (name, shift, mask, offset, scale, raw_lo, raw_hi, init_raw, nan_raw, named raws outside)
_EncodeEntry = tuple[str, int, int, float, float, int, int, int, int, "frozenset[int] | None"]
_CRC_LOOKING = re.compile(r"(crc|chks|checksum|chksm|pruefsumme|prüfsumme)", re.IGNORECASE)
_COUNTER_LOOKING = re.compile(
    r"(counter|cntr|_cnt|alive|rolling|_bz$|^bz_|zaehler|zähler)", re.IGNORECASE
)


_CONTAINED_KEY = 1 << 40


def contained_key(header_id: int) -> int:
    """The key of a contained PDU in :attr:`BusDatabase.codecs`: its header ID with bit 40 set
    (no frame id has it; a receiver splits a container frame into PDUs with these ids)."""
    return header_id | _CONTAINED_KEY


def _short_header(container: CantoolsMessage, message: CantoolsMessage) -> bytes:
    """A contained PDU's AUTOSAR short header: 3-byte header ID, 1-byte length, in the
    container's header byte order (as cantools packs it)."""
    header_id = int(message.header_id or 0)
    if container.header_byte_order == "little_endian":
        return header_id.to_bytes(3, "little") + bytes([int(message.length)])
    return header_id.to_bytes(3, "big") + bytes([int(message.length)])


def frame_key(frame_id: int, is_extended: bool) -> int:
    """The key of a frame id in :attr:`BusDatabase.codecs`: the id itself for an 11-bit id, the
    id with bit 31 set for a 29-bit one (a standard and an extended frame with the same number
    are two messages)."""
    return frame_id | _EXTENDED_KEY if is_extended else frame_id


def normalise_label(label: object) -> str:
    """A value-table name compared without case, ``_``/``-`` and repeated blanks."""
    return " ".join(str(label).replace("_", " ").replace("-", " ").lower().split())


def physical_raw(sig: CantoolsSignal, value: float) -> int:
    """The raw integer of physical ``value`` on ``sig`` (no saturation)."""
    return round((float(value) - float(sig.offset)) / float(sig.scale))


@dataclass(frozen=True)
class MessageSettings:
    """What a map says about one message beyond the DBC (compiled into its codec).

    ``cycle_ms`` wins over ``GenMsgCycleTime``; ``e2e`` is the message's resolved E2E
    configuration (None: the database's default); ``start_raw`` overrides signals' start values
    (the map's ``constant:``, raw integers); ``inverted`` maps a signal to the signal it is the
    bitwise inverse of.
    """

    cycle_ms: float | None = None
    e2e: E2EConfig | None = None
    start_raw: Mapping[str, int] = field(default_factory=dict)
    inverted: Mapping[str, str] = field(default_factory=dict)


# (name, shift, mask, sign bit, scale, offset, reserved raw values or None)
_DecodeEntry = tuple[str, int, int, int, float, float, "frozenset[int] | None"]


@dataclass(frozen=True)
class SignalLayout:
    """One signal compiled for integer packing (raw values are Python ints)."""

    name: str
    big_endian: bool
    shift: int
    """Position of the signal's LSB in the payload integer (little- or big-endian view)."""
    length: int
    signed: bool
    is_float: bool
    scale: float
    offset: float
    raw_lo: int
    raw_hi: int
    """Saturation bounds in raw units: the physical range, inside the bit range, without the
    reserved values."""
    init_raw: int
    nan_raw: int
    reserved: frozenset[int]
    """Raw values that decode to ``nan`` (Init / Error)."""
    named_outside: frozenset[int] = frozenset()
    """Raw values the value table names outside [raw_lo, raw_hi]: sent as they are."""

    @property
    def mask(self) -> int:
        return (1 << self.length) - 1

    def to_raw(self, value: float) -> int | float:
        """The raw value that encodes physical ``value`` (rules of the module docstring)."""
        if value != value:
            return self.nan_raw
        r = (value - self.offset) / self.scale
        if self.is_float:
            return r
        if r >= self.raw_hi:
            return named_or_bound(r, self.named_outside, self.raw_hi)
        if r <= self.raw_lo:
            return named_or_bound(r, self.named_outside, self.raw_lo)
        return round(r)

    def to_physical(self, raw: float) -> float:
        if raw in self.reserved:
            return _NAN
        return raw * self.scale + self.offset


class MessageCodec:
    """Encoder and decoder of one DBC message, compiled once.

    Attributes: ``name``, ``frame_id``, ``is_extended``, ``is_fd``, ``length`` (bytes),
    ``cycle_time_ms`` (``GenMsgCycleTime``, None when absent or 0), ``timeout_factor`` (the
    ``TimeoutFactor`` attribute, default 3), ``e2e`` (None when unprotected), ``signal_names``
    (DBC order), ``layouts`` and the underlying ``cantools_message``.
    """

    def __init__(
        self,
        message: CantoolsMessage,
        *,
        cycle_time_ms: float | None,
        timeout_factor: int,
        e2e: E2EMessageSpec | None,
        initial_raw: Mapping[str, int],
        reserved_names: tuple[str, ...] = RESERVED_NAMES,
        inverted: Mapping[str, str] | None = None,
        container: CantoolsMessage | None = None,
    ) -> None:
        self.cantools_message = message
        self.name: str = message.name
        self._frame(message, container)
        self.cycle_time_ms: float | None = cycle_time_ms
        self.timeout_factor: int = timeout_factor
        self.e2e: E2EMessageSpec | None = e2e
        self.signal_names: tuple[str, ...] = tuple(s.name for s in message.signals)
        inverted = dict(inverted or {})
        self.layouts: dict[str, SignalLayout] = {
            s.name: _compile_signal(
                s,
                self.length,
                initial_raw.get(s.name, 0),
                reserved_names,
                full_range=s.name in inverted,
            )
            for s in message.signals
        }
        self._inversions: tuple[tuple[str, str], ...] = tuple(inverted.items())
        self.uses_cantools: bool = bool(message.is_multiplexed()) or any(
            lay.is_float for lay in self.layouts.values()
        )
        self._initial: dict[str, float] = {
            n: lay.to_physical(lay.init_raw) for n, lay in self.layouts.items()
        }
        self._bind_e2e(e2e)
        self._compile_tables(e2e, inverted)

    def _frame(self, message: CantoolsMessage, container: CantoolsMessage | None) -> None:
        """The frame that carries the message: its id, key, container, FD and lengths."""
        carrier = container if container is not None else message
        self.frame_id: int = carrier.frame_id
        """The CAN id of its frames (a contained PDU's: its container's)."""
        self.is_extended: bool = bool(carrier.is_extended_frame)
        self.key: int = (
            contained_key(int(message.header_id or 0))
            if container is not None
            else frame_key(self.frame_id, self.is_extended)
        )
        """This message's key in :attr:`BusDatabase.codecs` (see :func:`frame_key`)."""
        self.container: CantoolsMessage | None = container
        """The container PDU that carries this one (None: a frame of its own)."""
        self.container_header: bytes = (
            _short_header(container, message) if container is not None else b""
        )
        """What goes before its payload in its container frame (its short header: the header
        ID and the length); empty for a frame of its own."""
        self.is_fd: bool = bool(carrier.is_fd)
        self.brs: bool = self.is_fd and _brs(message)
        """Whether its FD frames switch to the data bitrate (BRS; the DBC's ``CANFD_BRS``
        attribute when given, else on)."""
        self.is_container: bool = bool(message.is_container)
        """An AUTOSAR container PDU: its payload is contained PDUs, each with a header."""
        self.length: int = int(message.length)
        carried = self.length + len(self.container_header)
        self.frame_length: int = fd_frame_length(carried) if self.is_fd else carried
        """The payload length on the bus: an FD frame is padded to the next FD length."""

    def _bind_e2e(self, e2e: E2EMessageSpec | None) -> None:
        """The profile bound to this message (its CRC function; :class:`DbcError` when the
        layout does not fit it), the counter's place and the header bits the profile fixes."""
        self._profile: E2EProfile | None = (
            get_profile(e2e.profile) if e2e is not None and not e2e.counter_only else None
        )
        self._crc: CrcFunction | None = (
            self._profile.bind(e2e)
            if self._profile is not None and e2e is not None and not e2e.counter_only
            else None
        )
        if e2e is not None:
            counter = self.layouts[e2e.counter_signal]
            self._counter_big_endian = counter.big_endian
            self._counter_shift = counter.shift
            self._counter_mask = counter.mask
            self._counter_init = counter.init_raw
            self._crc_shift = 8 * e2e.crc_byte
        fixed = getattr(self._profile, "fixed_bits", None) if e2e is not None else None
        self._fixed_mask: int
        self._fixed_bits: int
        self._fixed_mask, self._fixed_bits = fixed(e2e) if fixed is not None else (0, 0)
        """Header fields the profile fixes (length, data ID), in the little-endian integer."""
        self._crc_invert = (1 << e2e.crc_bits) - 1 if e2e is not None else 0xFF

    def _compile_tables(self, e2e: E2EMessageSpec | None, inverted: Mapping[str, str]) -> None:
        """The hot path's tables: plain tuples of plain ints and floats, per byte order (the
        CRC and counter signals are filled in by the E2E step; an inverted signal last, from
        its source)."""
        special = {e2e.crc_signal, e2e.counter_signal} if e2e is not None else set()
        special |= set(inverted)  # filled in from their source signal
        enc_le: list[_EncodeEntry] = []
        enc_be: list[_EncodeEntry] = []
        dec_le: list[_DecodeEntry] = []
        dec_be: list[_DecodeEntry] = []
        for lay in self.layouts.values():
            sign = 1 << (lay.length - 1) if lay.signed else 0
            dec = (lay.name, lay.shift, lay.mask, sign, lay.scale, lay.offset, lay.reserved or None)
            (dec_be if lay.big_endian else dec_le).append(dec)
            if lay.name in special:
                continue
            enc = (
                lay.name,
                lay.shift,
                lay.mask,
                lay.offset,
                lay.scale,
                lay.raw_lo,
                lay.raw_hi,
                lay.init_raw,
                lay.nan_raw,
                lay.named_outside or None,
            )
            (enc_be if lay.big_endian else enc_le).append(enc)
        self._dec_le: tuple[_DecodeEntry, ...] = tuple(dec_le)
        self._dec_be: tuple[_DecodeEntry, ...] = tuple(dec_be)
        for dst, _src in self._inversions:
            lay = self.layouts[dst]
            entry = (dst, lay.shift, lay.mask, 0.0, 1.0, 0, lay.mask, 0, 0, None)
            (enc_be if lay.big_endian else enc_le).append(entry)
        self._enc_le: tuple[_EncodeEntry, ...] = tuple(enc_le)
        self._enc_be: tuple[_EncodeEntry, ...] = tuple(enc_be)

    def __repr__(self) -> str:
        return f"MessageCodec({self.name!r}, 0x{self.frame_id:X}, length={self.length})"

    # ------------------------------------------------------------------ helpers
    def initial_values(self) -> dict[str, float]:
        """Every signal's start value as a physical float (an ``Init`` raw value gives nan)."""
        return dict(self._initial)

    def crc_byte_index(self) -> int | None:
        """The payload byte that holds the CRC, None for an unprotected or counter-only one."""
        return self.e2e.crc_byte if self.e2e is not None and not self.e2e.counter_only else None

    @property
    def inverted(self) -> tuple[tuple[str, str], ...]:
        """(signal, the signal it is the bitwise inverse of) pairs, from the map."""
        return self._inversions

    @property
    def fixed_header(self) -> tuple[int, int, int]:
        """(mask, bits, CRC inversion mask): the header fields the E2E profile fixes, in the
        little-endian payload integer, and what ``corrupt_crc`` XORs into the CRC."""
        return self._fixed_mask, self._fixed_bits, self._crc_invert

    @property
    def crc_function(self) -> CrcFunction | None:
        """The bound CRC of the message's E2E profile (None: unprotected or counter-only)."""
        return self._crc

    def packer(self, names: Sequence[str], *, nonfinite_as_error: bool = False) -> Packer:
        """A generated encoder of ``names`` in that order (:func:`hil.can.codegen.bind_packer`):
        what :meth:`encode` gives, for a caller that sends the same signals every frame."""
        return bind_packer(self, names, nonfinite_as_error=nonfinite_as_error)

    def unpacker(self, names: Sequence[str]) -> Unpacker:
        """A generated decoder of ``names`` in that order
        (:func:`hil.can.codegen.bind_unpacker`): what :meth:`decode` gives for them."""
        return bind_unpacker(self, names)

    def next_counter(self, counter: int) -> int:
        """The alive counter that follows ``counter`` (0..modulo-1 wrapping)."""
        modulo = self.e2e.counter_modulo if self.e2e is not None else 16
        return (counter + 1) % modulo

    # ------------------------------------------------------------------ encode
    def encode(
        self,
        values: Mapping[str, float],
        counter: int | None = None,
        *,
        corrupt_crc: bool = False,
    ) -> bytes:
        """The payload (``length`` bytes) for physical ``values``.

        Missing signals take their start value.  On a protected message the counter signal
        gets ``counter`` (written as given, masked to its width, so a fault can send a stale or
        reserved value; ``None`` takes the counter signal from ``values``) and the CRC byte is
        computed last; ``corrupt_crc`` inverts it.  ``ValueError`` if a multiplexer signal
        holds a value the DBC defines no signals for.
        """
        if self.uses_cantools:
            return self._encode_cantools(values, counter, corrupt_crc)
        if self._inversions:
            values = self._with_inversions(values)
        get = values.get
        acc = 0
        for name, shift, mask, offset, scale, lo, hi, init_raw, nan_raw, named in self._enc_le:
            v = get(name)
            if v is None:
                raw = init_raw
            elif v != v:
                raw = nan_raw
            else:
                r = (v - offset) / scale
                if r >= hi:
                    raw = hi if named is None else named_or_bound(r, named, hi)
                elif r <= lo:
                    raw = lo if named is None else named_or_bound(r, named, lo)
                else:
                    raw = round(r)
            acc |= (raw & mask) << shift
        big = 0
        if self._enc_be:
            for name, shift, mask, offset, scale, lo, hi, init_raw, nan_raw, named in self._enc_be:
                v = get(name)
                if v is None:
                    raw = init_raw
                elif v != v:
                    raw = nan_raw
                else:
                    r = (v - offset) / scale
                    if r >= hi:
                        raw = hi if named is None else named_or_bound(r, named, hi)
                    elif r <= lo:
                        raw = lo if named is None else named_or_bound(r, named, lo)
                    else:
                        raw = round(r)
                big |= (raw & mask) << shift
        e2e = self.e2e
        if e2e is None:
            if big:
                acc |= int.from_bytes(big.to_bytes(self.length, "big"), "little")
            return acc.to_bytes(self.length, "little")
        if counter is None:
            c = get(e2e.counter_signal)
            counter = self._counter_init if c is None or c != c else int(c)
        if self._counter_big_endian:
            big |= (counter & self._counter_mask) << self._counter_shift
        else:
            acc |= (counter & self._counter_mask) << self._counter_shift
        if big:
            acc |= int.from_bytes(big.to_bytes(self.length, "big"), "little")
        if self._crc is None:  # counter-only
            return acc.to_bytes(self.length, "little")
        if self._fixed_mask:
            acc = (acc & ~self._fixed_mask) | self._fixed_bits
        crc = self._crc(acc.to_bytes(self.length, "little"), counter)
        if corrupt_crc:
            crc ^= self._crc_invert
        return (acc | (crc << self._crc_shift)).to_bytes(self.length, "little")

    def _with_inversions(self, values: Mapping[str, float]) -> dict[str, float]:
        """``values`` plus each inverted signal's raw value (bitwise NOT of its source's)."""
        out = dict(values)
        for dst, src in self._inversions:
            lay = self.layouts[src]
            v = values.get(src)
            raw = lay.init_raw if v is None else lay.to_raw(v)
            out[dst] = float(~int(raw) & self.layouts[dst].mask)
        return out

    def _raw_values(self, values: Mapping[str, float]) -> dict[str, int | float]:
        if self._inversions:
            values = self._with_inversions(values)
        inverted = {dst for dst, _ in self._inversions}
        raws: dict[str, int | float] = {}
        for name, lay in self.layouts.items():
            v = values.get(name)
            if name in inverted:
                raws[name] = int(values[name])
            else:
                raws[name] = lay.init_raw if v is None else lay.to_raw(v)
        return raws

    def _encode_cantools(
        self, values: Mapping[str, float], counter: int | None, corrupt_crc: bool
    ) -> bytes:
        raws = self._raw_values(values)
        e2e = self.e2e
        if e2e is not None:
            if counter is None:
                counter = int(raws[e2e.counter_signal])
            raws[e2e.counter_signal] = counter & self._counter_mask
            if e2e.crc_signal is not None:
                raws[e2e.crc_signal] = 0
        try:
            encoded = self.cantools_message.encode(raws, scaling=False, padding=False, strict=False)
        except cantools.database.EncodeError as exc:  # e.g. a multiplexer value with no signals
            raise ValueError(f"message {self.name}: {exc}") from None
        payload = bytes(encoded)
        if e2e is None or self._crc is None:
            return payload
        assert counter is not None
        acc = int.from_bytes(payload, "little")
        if self._fixed_mask:
            acc = (acc & ~self._fixed_mask) | self._fixed_bits
        crc = self._crc(acc.to_bytes(self.length, "little"), counter)
        if corrupt_crc:
            crc ^= self._crc_invert
        return (acc | (crc << self._crc_shift)).to_bytes(self.length, "little")

    # ------------------------------------------------------------------ decode
    def decode(self, data: bytes | bytearray) -> dict[str, float]:
        """Physical floats of every signal of the payload; reserved raw values give nan.

        ``data`` must hold at least ``length`` bytes (excess bytes are ignored); check the DLC
        first (the supervision does).  ``ValueError`` when the payload cannot be decoded (too
        short; a multiplexer value the DBC does not define).
        """
        out: dict[str, float] = {}
        self.decode_into(data, out)
        return out

    def decode_into(self, data: bytes | bytearray, out: dict[str, float]) -> None:
        """Like :meth:`decode`, writing into ``out`` (lets a caller reuse one dict)."""
        n = self.length
        if len(data) != n:
            if len(data) < n:
                raise ValueError(f"message {self.name}: payload of {len(data)} bytes, expected {n}")
            data = data[:n]
        if self.uses_cantools:
            self._decode_cantools(bytes(data), out)
            return
        x = int.from_bytes(data, "little")
        for name, shift, mask, sign, scale, offset, reserved in self._dec_le:
            raw = (x >> shift) & mask
            if sign and raw & sign:
                raw -= mask + 1
            if reserved is not None and raw in reserved:
                out[name] = _NAN
            else:
                out[name] = raw * scale + offset
        if self._dec_be:
            x = int.from_bytes(data, "big")
            for name, shift, mask, sign, scale, offset, reserved in self._dec_be:
                raw = (x >> shift) & mask
                if sign and raw & sign:
                    raw -= mask + 1
                if reserved is not None and raw in reserved:
                    out[name] = _NAN
                else:
                    out[name] = raw * scale + offset

    def _decode_cantools(self, data: bytes, out: dict[str, float]) -> None:
        try:
            raws = self.cantools_message.decode(data, decode_choices=False, scaling=False)
        except cantools.database.DecodeError as exc:  # e.g. an unknown multiplexer value
            raise ValueError(f"message {self.name}: {exc}") from None
        assert isinstance(raws, dict)  # a plain message decodes to {signal: raw number}
        for name, raw in raws.items():
            if isinstance(raw, (int, float)):  # always, with decode_choices=False
                out[name] = self.layouts[name].to_physical(raw)

    # ------------------------------------------------------------------ E2E
    def check_e2e(self, data: bytes | bytearray) -> tuple[bool, int | None]:
        """(CRC right, alive counter) of a received payload; (True, None) if unprotected.

        A payload shorter than the message gives (False, None).
        """
        e2e = self.e2e
        if e2e is None:
            return True, None
        if len(data) < self.length:
            return False, None
        if len(data) > self.length:
            data = data[: self.length]
        if self._counter_big_endian:
            x = int.from_bytes(data, "big")
        else:
            x = int.from_bytes(data, "little")
        counter = (x >> self._counter_shift) & self._counter_mask
        if self._crc is None:  # counter-only
            return True, counter
        if e2e.crc_bits == 8:
            return self._crc(data, counter) == data[e2e.crc_byte], counter
        if (
            self._fixed_mask
            and int.from_bytes(data, "little") & self._fixed_mask != self._fixed_bits
        ):
            return False, counter  # a wrong length or data ID field
        return self._crc(data, counter) == crc_of(e2e, data), counter


def _compile_signal(
    sig: CantoolsSignal,
    length: int,
    init_raw: int,
    reserved_names: tuple[str, ...] = RESERVED_NAMES,
    *,
    full_range: bool = False,
) -> SignalLayout:
    big_endian = sig.byte_order == "big_endian"
    if big_endian:
        msb = 8 * (sig.start // 8) + (7 - sig.start % 8)  # network (MSB-first) bit index
        shift = 8 * length - msb - sig.length
    else:
        shift = sig.start
    bits = sig.length
    sig_mask = (1 << bits) - 1
    if sig.is_signed:
        bit_lo, bit_hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    else:
        bit_lo, bit_hi = 0, (1 << bits) - 1
    if sig.is_signed and init_raw > bit_hi:
        init_raw -= 1 << bits  # a start value written as the unsigned bit pattern
    scale = float(sig.scale)
    offset = float(sig.offset)
    lo, hi = bit_lo, bit_hi
    if sig.minimum is not None and sig.maximum is not None and not sig.is_float and not full_range:
        a = round((float(sig.minimum) - offset) / scale)
        b = round((float(sig.maximum) - offset) / scale)
        lo, hi = max(bit_lo, min(a, b)), min(bit_hi, max(a, b))
    # a signed signal's value table may name the unsigned bit pattern (254 for the -2 the
    # bits decode to): each entry is taken as the value the bits decode to
    choices = {
        _as_bits_read(int(raw), bits, sig.is_signed): label
        for raw, label in (sig.choices or {}).items()
    }
    dbc_lo, dbc_hi = lo, hi
    named_outside = frozenset(
        r for r in choices if not dbc_lo <= r <= dbc_hi and bit_lo <= r <= bit_hi
    ) | frozenset(  # the pattern as the table writes it is sent as that pattern too
        int(raw) for raw in sig.choices or {} if sig.is_signed and bit_hi < int(raw) <= sig_mask
    )
    rank = {name: i for i, name in enumerate(reserved_names)}
    reserved_rank: dict[int, int] = {}
    for r, label in choices.items():
        name = normalise_label(label)
        # a 1-bit signal has no spare value: both are states (0 "Invalid", 1 "Valid")
        top = r >= bit_hi - 1 or (r & sig_mask) >= sig_mask - 1  # signed: also -2 and -1
        if name in rank and bits > 1 and (top or r > hi or r < lo):
            reserved_rank[r] = rank[name]
    reserved = frozenset(reserved_rank)
    while hi in reserved and hi > lo:
        hi -= 1
    while lo in reserved and lo < hi:
        lo += 1
    if reserved_rank:
        nan_raw = min(reserved_rank, key=lambda r: (reserved_rank[r], -r))
    else:
        nan_raw = init_raw
    return SignalLayout(
        name=sig.name,
        big_endian=big_endian,
        shift=shift,
        length=bits,
        signed=bool(sig.is_signed),
        is_float=bool(sig.is_float),
        scale=scale,
        offset=offset,
        raw_lo=lo,
        raw_hi=hi,
        init_raw=init_raw,
        nan_raw=nan_raw,
        reserved=reserved,
        named_outside=named_outside,
    )


def _as_bits_read(raw: int, bits: int, signed: bool) -> int:
    """A value-table raw value as a signal of ``bits`` bits reads it back: the unsigned
    pattern of a negative value (0xFE on an 8-bit signed signal) is that value (-2)."""
    if signed and (1 << (bits - 1)) <= raw < (1 << bits):
        return raw - (1 << bits)
    return raw


def _occupied_bits(sig: CantoolsSignal, length: int) -> tuple[int, int] | None:
    """(first, last) absolute bit of ``sig`` as little-endian indices, None if it leaves the
    payload (a Motorola signal's bits are contiguous in the big-endian view)."""
    if sig.byte_order == "big_endian":
        msb = 8 * (sig.start // 8) + (7 - sig.start % 8)
        shift = 8 * length - msb - sig.length
        if shift < 0 or msb < 0:
            return None
        return shift, shift + sig.length - 1  # in the big-endian view, compared among themselves
    if sig.start < 0 or sig.start + sig.length > 8 * length:
        return None
    return sig.start, sig.start + sig.length - 1


def _bit_set(sig: CantoolsSignal, length: int) -> set[int] | None:
    """The absolute payload bits (byte * 8 + bit) of ``sig``; None if any leaves the payload."""
    span = _occupied_bits(sig, length)
    if span is None:
        return None
    first, last = span
    if sig.byte_order != "big_endian":
        return set(range(first, last + 1))
    out = set()
    for p in range(first, last + 1):  # big-endian integer bit p: byte length-1-p//8, bit p%8
        byte = length - 1 - p // 8
        if byte < 0:
            return None
        out.add(8 * byte + p % 8)
    return out


def _number_problems(sig: CantoolsSignal) -> list[str]:
    """The input files' number rule (:mod:`plant.input_numbers`) on a signal's scale, offset,
    minimum and maximum, where the codec compiles them into raw integers (a scale of 1e-320
    makes every raw bound infinite; a range of 1e300, or of 400 digits, no float holds).  The
    range may reach as far as the signal's bits do (a 64-bit signal's maximum 2**64 - 1, an
    IEEE single's 3.4e38)."""
    out = []
    for what in ("scale", "offset"):
        problem = number_problem(getattr(sig, what))
        if problem is not None:
            out.append(f"signal {sig.name}: {what}: {problem}")
    if out:
        return out
    if sig.is_float:  # IEEE single or double: as far as the format goes
        top = _FLOAT32_MAX if sig.length == 32 else sys.float_info.max
    else:
        top = float(2**sig.length)
    reach = min(top * abs(float(sig.scale)) + abs(float(sig.offset)), sys.float_info.max)
    for what in ("minimum", "maximum"):
        problem = number_problem(getattr(sig, what), limit=max(MAX_NUMBER, reach))
        if problem is not None:
            out.append(f"signal {sig.name}: {what}: {problem}")
    return out


def message_problems(msg: CantoolsMessage) -> list[str]:
    """What a DBC message gets wrong for the bench: overlapping signals, a signal past the
    message's length, a scale of 0, numbers out of the input files' range (cantools accepts
    them with ``strict=False``)."""
    problems: list[str] = []
    length = int(msg.length)
    seen: list[tuple[CantoolsSignal, set[int]]] = []
    for sig in msg.signals:
        if not sig.scale:
            problems.append(f"signal {sig.name} has scale 0")
        problems += _number_problems(sig)
        bits = _bit_set(sig, length)
        if bits is None:
            problems.append(f"signal {sig.name} ends past the message's {length} bytes")
            continue
        pages = set(sig.multiplexer_ids or ())
        for other, other_bits in seen:
            other_pages = set(other.multiplexer_ids or ())
            if pages and other_pages and not pages & other_pages:
                continue  # on different multiplexer pages
            if bits & other_bits:
                problems.append(f"signals {other.name} and {sig.name} overlap")
        seen.append((sig, bits))
    return problems


class BusDatabase:
    """Every message of one DBC, compiled; the E2E protection resolved per message.

    Attributes: ``path``, ``bitrate`` (the ``Baudrate`` attribute, None when absent),
    ``codecs`` (frame id -> :class:`MessageCodec`, DBC order) and ``cantools_db``.
    """

    def __init__(
        self,
        path: Path,
        cantools_db: cantools.database.can.Database,
        codecs: dict[int, MessageCodec],
        bitrate: int | None,
    ) -> None:
        self.path = path
        self.cantools_db = cantools_db
        self.codecs = codecs
        self.bitrate = bitrate
        self._by_name = {c.name: c for c in codecs.values()}
        self.format: str = "dbc"
        """The file's format as cantools names it (``dbc``, ``arxml``, ``kcd``, ``sym``)."""
        self.data_bitrate: int | None = None
        """The CAN FD data-phase bitrate (the map's, else the database's; None: none given)."""
        self.is_fd: bool = False
        """Whether the bus is a CAN FD bus (the map says, else the database)."""

    def __repr__(self) -> str:
        return f"BusDatabase({str(self.path)!r}, {len(self.codecs)} messages)"

    @classmethod
    def load(
        cls,
        path: Path,
        e2e: E2EConfig = E2EConfig(),  # noqa: B008
        *,
        messages: Mapping[str, MessageSettings] | None = None,
        reserved_names: tuple[str, ...] = RESERVED_NAMES,
        warn: Callable[[str], None] | None = None,
        fd: bool | None = None,
        data_bitrate: int | None = None,
    ) -> BusDatabase:
        """Parse and compile the database at ``path``; :class:`DbcError` ``"<file>: <problem>"``.

        ``fd`` says whether the bus is a CAN FD bus (None: as the database says, see
        :func:`database_is_fd`); on a classic bus a mapped message must be a classic frame of
        at most 8 bytes, on an FD bus at most 64 bytes (an error naming the message).
        ``data_bitrate`` is the FD data phase's (None: the database's).

        The DBC is read as cantools reads it with ``strict=False``.  ``messages`` names the
        messages a map uses, with what the map says about each: only those must be sound
        (overlapping signals, a signal past the message's length: an error naming file, message
        and signals) and only for those are the E2E protection and the cycle time resolved.  A
        broken message no map uses is left out with one ``warn`` line.  ``messages=None``
        treats every message as used (a DBC of the bench's own).
        """
        path = Path(path)
        say = warn if warn is not None else (lambda text: None)
        try:
            get_profile(e2e.profile) if e2e.profile != NO_PROFILE else None
        except KeyError as exc:
            raise DbcError(f"{path}: {exc.args[0]}") from None
        db, fmt = parse_database(path)
        bus_fd = database_is_fd(db) if fd is None else fd

        codecs: dict[int, MessageCodec] = {}
        for msg, parent in _with_contained(db.messages):
            mapped = messages is None or msg.name in messages
            key = (
                contained_key(int(msg.header_id or 0))
                if parent is not None
                else frame_key(msg.frame_id, bool(msg.is_extended_frame))
            )
            if key in codecs:
                _shared_id(path, codecs[key], msg, mapped, messages, say)
                continue
            if not _sound(path, msg, parent, bus_fd, mapped, messages, say):
                continue
            if not mapped:
                codecs[key] = MessageCodec(
                    msg,
                    cycle_time_ms=int(msg.cycle_time) if msg.cycle_time else None,
                    timeout_factor=3,
                    e2e=None,
                    initial_raw=_initial_raws(db, msg),
                    reserved_names=reserved_names,
                    container=parent,
                )
                continue
            settings = (messages or {}).get(msg.name) or MessageSettings()
            codecs[key] = _mapped_codec(
                path, db, msg, parent, settings, e2e, reserved_names, messages is not None, say
            )
        out = cls(path, db, codecs, _bitrate(db))
        out.format = fmt
        out.data_bitrate = data_bitrate if data_bitrate is not None else _data_bitrate(db)
        out.is_fd = bus_fd
        return out

    def by_key(self, frame_id: int, is_extended: bool) -> MessageCodec | None:
        """The codec of a frame id of the given kind, None if the DBC has none."""
        return self.codecs.get(frame_key(frame_id, is_extended))

    def by_name(self, name: str) -> MessageCodec:
        """The codec of message ``name``; :class:`DbcError` if the DBC has none."""
        try:
            return self._by_name[name]
        except KeyError:
            raise DbcError(f"{self.path}: no message named {name!r}") from None

    def cantools_signal(self, message: str, signal: str) -> CantoolsSignal:
        """The cantools signal (unit, range, choices) of ``message.signal``."""
        codec = self.by_name(message)
        try:
            return codec.cantools_message.get_signal_by_name(signal)
        except KeyError:
            raise DbcError(f"{self.path}: message {message} has no signal {signal!r}") from None


def _attribute(db: Any, attributes: Mapping[str, Any], name: str) -> Any:
    """An attribute's value, else its definition's default, else None."""
    if name in attributes:
        return attributes[name].value
    definitions = db.dbc.attribute_definitions if db.dbc is not None else {}
    if name in definitions:
        return definitions[name].default_value
    return None


def _bitrate(db: Any) -> int | None:
    """The bus's nominal bitrate: the DBC's ``Baudrate`` attribute, else the database's first
    bus's (an ARXML's); None when neither gives one."""
    bitrate = _attribute(db, db.dbc.attributes if db.dbc else {}, "Baudrate")
    if not bitrate and db.buses:
        bitrate = db.buses[0].baudrate
    return int(bitrate) if bitrate else None


def _shared_id(
    path: Path,
    other: MessageCodec,
    msg: CantoolsMessage,
    mapped: bool,
    messages: Mapping[str, MessageSettings] | None,
    say: Callable[[str], None],
) -> None:
    """``msg`` has the frame id of ``other``, compiled before it: an error when the map uses
    either (or there is no map), else ``msg`` is ignored with one line."""
    text = (
        f"messages {other.name} and {msg.name} share "
        f"{'extended' if msg.is_extended_frame else 'standard'} frame id "
        f"0x{msg.frame_id:X}"
    )
    if mapped or messages is None or (messages is not None and other.name in messages):
        raise DbcError(f"{path}: {text}")
    say(f"{path}: {text}; {msg.name} is not in the map and is ignored")


def _sound(
    path: Path,
    msg: CantoolsMessage,
    parent: CantoolsMessage | None,
    bus_fd: bool,
    mapped: bool,
    messages: Mapping[str, MessageSettings] | None,
    say: Callable[[str], None],
) -> bool:
    """Whether ``msg`` can be compiled: a message the map uses must be (an error naming what
    is wrong); one it does not use is left out with one line (False)."""
    where = f"{path}: message {msg.name}"
    problems = message_problems(msg)
    refusal = _unsupported(msg)
    if refusal is not None and messages is not None and mapped:
        raise DbcError(f"{where}: {refusal}")
    frame_problem = _frame_problem(parent or msg, bus_fd)
    if frame_problem is not None:
        if messages is not None and mapped:
            raise DbcError(f"{where}: {frame_problem}")
        say(f"{where}: {frame_problem}")
    if problems:
        if mapped:
            raise DbcError(f"{where}: {'; '.join(problems)}")
        say(f"{where} is not in the map and is ignored: {'; '.join(problems)}")
        return False
    return True


def _mapped_codec(
    path: Path,
    db: Any,
    msg: CantoolsMessage,
    parent: CantoolsMessage | None,
    settings: MessageSettings,
    e2e: E2EConfig,
    reserved_names: tuple[str, ...],
    has_map: bool,
    say: Callable[[str], None],
) -> MessageCodec:
    """The codec of a message the map uses (every message without a map): its E2E protection
    resolved, its cycle time checked, the map's constants and inverted signals applied."""
    where = f"{path}: message {msg.name}"
    config = settings.e2e if settings.e2e is not None else e2e
    spec = _message_e2e(path, db, msg, config, has_map, say)
    cycle = settings.cycle_ms if settings.cycle_ms is not None else msg.cycle_time
    if settings.cycle_ms is None and cycle and not 0 < cycle <= MAX_CYCLE_MS:
        shown = number_text(cycle) if isinstance(cycle, (int, float)) else repr(cycle)
        raise DbcError(
            f"{where}: GenMsgCycleTime {shown} is not a cycle time (1 to "
            f"{MAX_CYCLE_MS} ms); set cycle_ms for the message in the map"
        )
    initial = _initial_raws(db, msg)
    initial.update(settings.start_raw)
    for dst, src in settings.inverted.items():
        for name in (dst, src):
            if name not in {s.name for s in msg.signals}:
                raise DbcError(f"{where}: no signal {name!r} (inverted_of)")
    try:
        return MessageCodec(
            msg,
            cycle_time_ms=cycle if cycle else None,
            timeout_factor=_timeout_factor(path, db, msg),
            e2e=spec,
            initial_raw=initial,
            reserved_names=reserved_names,
            inverted=settings.inverted,
            container=parent,
        )
    except DbcError as exc:  # a profile refusing the message's layout
        raise DbcError(f"{where}: {exc}") from None


def _message_e2e(
    path: Path,
    db: Any,
    msg: CantoolsMessage,
    config: E2EConfig,
    has_map: bool,
    say: Callable[[str], None],
) -> E2EMessageSpec | None:
    """The E2E protection of a used message, accepted by its profile; and a refusal when
    signals that look like a CRC or a counter would go unchecked (said once, without a map)."""
    where = f"{path}: message {msg.name}"
    try:
        spec = _checked(where, _resolve_e2e(path, db, msg, config))
    except DbcError as exc:
        if has_map or database_e2e(msg) is None:
            raise
        # the bench's own database, no map: an ARXML protection the bench cannot
        # apply to this layout leaves the message unprotected, said once
        say(f"{exc}; the message is sent and received unprotected")
        spec = None
    if config.profile != NO_PROFILE and database_e2e(msg) is None:
        looking = _unprotected(msg, spec)
        text = (
            f"{where}: signal(s) {', '.join(looking)} look like a CRC or an alive "
            f"counter but the map's E2E setting does not use them (crc_signal "
            f"{_patterns(config.crc_patterns)}, counter_signal "
            f"{_patterns(config.counter_patterns)}): the bench would send them as "
            "constants and never check them; name them in the message's e2e, or "
            "say e2e: none for the message to leave it unchecked"
        )
        if looking and has_map:  # supervision silently off: refused
            raise DbcError(text)
        if looking:  # a database of the bench's own, no map to say it: said once
            say(text)
    return spec


def database_is_fd(db: Any) -> bool:
    """Whether a database describes a CAN FD bus: an ARXML cluster with an FD data bitrate, a
    DBC whose ``BusType`` is ``CAN FD``, or any message that is an FD frame."""
    if db.buses and db.buses[0].fd_baudrate:
        return True
    bus_type = _attribute(db, db.dbc.attributes if db.dbc else {}, "BusType")
    if isinstance(bus_type, str) and bus_type.replace(" ", "").upper() == "CANFD":
        return True
    return any(msg.is_fd for msg in db.messages)


def _with_contained(
    messages: Iterable[CantoolsMessage],
) -> Iterator[tuple[CantoolsMessage, CantoolsMessage | None]]:
    """Every message, each followed by the PDUs it contains (with it as their container)."""
    for msg in messages:
        yield msg, None
        if msg.is_container:
            for contained in msg.contained_messages or ():
                yield contained, msg


def _unsupported(msg: CantoolsMessage) -> str | None:
    """Why a map may not use ``msg`` (None: it may): a SecOC-secured PDU needs an
    authenticator computed with a key the bench does not have, and sending it with a wrong
    one would only teach the receiver to drop it; a container PDU carries other PDUs, which a
    map names instead."""
    secoc = msg.autosar.secoc if msg.autosar is not None else None
    if secoc is not None:
        return (
            f"is SecOC-protected (authenticator {secoc.auth_algorithm_name or '?'}, "
            f"{secoc.auth_tx_bit_length} bits; freshness {secoc.freshness_algorithm_name or '?'}): "
            "the bench has no key to compute its authenticator and never sends a wrong one; "
            "leave it out of the map"
        )
    if msg.is_container:
        contained = ", ".join(c.name for c in msg.contained_messages or ())
        return (
            f"is a container PDU: map the PDUs it contains ({contained or 'none'}) instead; "
            "each is sent in its own container frame and supervised on its own"
        )
    return None


def _frame_problem(msg: CantoolsMessage, bus_fd: bool) -> str | None:
    """Why ``msg`` cannot be a frame on a classic (``bus_fd`` False) or FD bus, None if it can."""
    length = int(msg.length)
    if msg.is_fd and not bus_fd:
        return "is a CAN FD frame, and the bus is a classic CAN bus (say fd: true for the bus)"
    if not msg.is_fd and length > 8:
        return f"is {length} bytes long, and a classic CAN frame holds at most 8"
    if length > 64:
        return f"is {length} bytes long, and a CAN FD frame holds at most 64"
    return None


def _data_bitrate(db: Any) -> int | None:
    """The FD data-phase bitrate: an ARXML cluster's, or a DBC's ``Baudrate_CANFD`` /
    ``BaudrateFD`` attribute (None when the database gives none)."""
    if db.buses and db.buses[0].fd_baudrate:
        return int(db.buses[0].fd_baudrate)
    attributes = db.dbc.attributes if db.dbc else {}
    for name in ("Baudrate_CANFD", "BaudrateFD", "BaudRateFD"):
        value = _attribute(db, attributes, name)
        if value:
            try:
                return int(value)
            except (TypeError, ValueError):
                return None
    return None


def _brs(msg: CantoolsMessage) -> bool:
    attributes = msg.dbc.attributes if msg.dbc is not None else {}
    value = attributes["CANFD_BRS"].value if "CANFD_BRS" in attributes else None
    return str(value).strip() not in ("0", "False", "false") if value is not None else True


def _message_attributes(msg: CantoolsMessage) -> Mapping[str, Any]:
    return msg.dbc.attributes if msg.dbc is not None else {}


def _timeout_factor(path: Path, db: Any, msg: CantoolsMessage) -> int:
    value = _attribute(db, _message_attributes(msg), "TimeoutFactor")
    if value is None:
        return 3
    try:
        factor = int(value)
    except (TypeError, ValueError):
        factor = 0
    if factor < 1:
        raise DbcError(
            f"{path}: message {msg.name}: TimeoutFactor {value!r} is not a positive integer"
        )
    return factor


def _initial_raws(db: Any, msg: CantoolsMessage) -> dict[str, int]:
    definitions = db.dbc.attribute_definitions if db.dbc is not None else {}
    default = definitions.get("GenSigStartValue")
    default_raw = int(default.default_value) if default is not None and default.default_value else 0
    out = {}
    for sig in msg.signals:
        raw = sig.raw_initial
        out[sig.name] = int(raw) if raw is not None else default_raw
    return out


def _find_signal(msg: CantoolsMessage, patterns: Iterable[str]) -> str | None:
    names = {sig.name for sig in msg.signals}
    for pattern in patterns:
        name = expand_pattern(pattern, msg.name)
        if name in names:
            return name
    return None


#: An ARXML E2E category (as cantools reads it: ``Profile5``, ``PROFILE_05``, ``P05``) -> the
#: bench's profile of that number.
_ARXML_PROFILES = {
    1: "autosar_p01",
    2: "autosar_p02",
    4: "autosar_p04",
    5: "autosar_p05",
    6: "autosar_p06",
    7: "autosar_p07",
    11: "autosar_p11",
}


def database_e2e(msg: CantoolsMessage) -> tuple[str, tuple[int, ...]] | None:
    """(category, data IDs) of the E2E protection the database (an ARXML) gives ``msg``, None
    when it gives none."""
    props = msg.autosar.e2e if msg.autosar is not None else None
    if props is None or not props.category:
        return None
    return str(props.category), tuple(int(i) for i in (props.data_ids or ()))


def _database_profile(where: str, category: str) -> str:
    number = re.search(r"(\d+)\s*$", category)
    name = _ARXML_PROFILES.get(int(number.group(1))) if number else None
    if name is None:
        raise DbcError(
            f"{where}: E2E category {excerpt(category)!r} of the database is not supported "
            f"(supported: profiles {', '.join(str(n) for n in _ARXML_PROFILES)}; set e2e for "
            "the message in the map)"
        )
    return name


def _looking(msg: CantoolsMessage, pattern: re.Pattern[str]) -> str | None:
    for sig in msg.signals:
        if pattern.search(sig.name) and not sig.multiplexer_ids:
            return sig.name
    return None


def _unprotected(msg: CantoolsMessage, spec: E2EMessageSpec | None) -> list[str]:
    """Signals of ``msg`` that look like a CRC (an alive counter) the E2E ``spec`` resolved
    for it does not use as its CRC (counter): a pattern that misses them would leave the
    message unsupervised without a word."""
    crc = spec.crc_signal if spec is not None else None
    counter = spec.counter_signal if spec is not None else None
    missed_crc = [s.name for s in msg.signals if crc is None and _CRC_LOOKING.search(s.name)]
    missed_counter = [
        s.name for s in msg.signals if counter is None and _COUNTER_LOOKING.search(s.name)
    ]
    return [n for n in dict.fromkeys(missed_crc + missed_counter) if n not in (crc, counter)]


def e2e_name_problems(codec: MessageCodec, given: E2EConfig, inherited: E2EConfig) -> list[str]:
    """What a map's own E2E signal names for one message (``given``: the message's merged
    setting) fail to name, beside what it inherits (``inherited``: its bus's): a crc_signal or
    counter_signal the message does not have would leave it counter-only or unprotected."""
    if given.profile == NO_PROFILE:
        return []
    spec = codec.e2e
    out = []
    for key, patterns, found in (
        ("crc_signal", given.crc_patterns, spec.crc_signal if spec is not None else None),
        ("counter_signal", given.counter_patterns, spec.counter_signal if spec else None),
    ):
        own = patterns != (
            inherited.crc_patterns if key == "crc_signal" else inherited.counter_patterns
        )
        if own and found is None:
            names = ", ".join(codec.signal_names)
            out.append(
                f"{key}: {_patterns(patterns)} names no signal of message {codec.name} "
                f"(it has {names})"
            )
    return out


def _patterns(patterns: tuple[str, ...]) -> str:
    return ", ".join(repr(p) for p in patterns)


def _takes_data_id_list(profile: E2EProfile) -> bool:
    """Profiles whose CRC mixes in a per-counter DataIDList entry (VW's, AUTOSAR P02)."""
    return profile.name == "autosar_p02" or hasattr(profile, "data_id_lists")


def _checked(where: str, spec: E2EMessageSpec | None) -> E2EMessageSpec | None:
    """``spec`` once its profile has accepted the message's layout (bound it)."""
    if spec is None or spec.counter_only:
        return spec
    profile = get_profile(spec.profile)
    try:
        profile.bind(spec)
    except DbcError as exc:
        raise DbcError(f"{where}: {exc}") from None
    return spec


def _resolve_e2e(
    path: Path, db: Any, msg: CantoolsMessage, config: E2EConfig
) -> E2EMessageSpec | None:
    """The protection of one mapped message: None when the map switches it off or the message
    has no counter signal; counter-only when it has a counter and no CRC signal.

    Where the database gives the message an E2E protection (an ARXML's profile and data IDs)
    and the map does not set a profile, the database's profile and data IDs are used, and the
    CRC and counter signals are the map's patterns if it sets them, else the message's
    signals that look like a CRC and a counter (their position is then checked by the
    profile)."""
    if config.profile == NO_PROFILE:
        return None
    where = f"{path}: message {msg.name}"
    from_database = database_e2e(msg)
    profile_name = config.profile
    data_ids: tuple[int, ...] = ()
    if from_database is not None and not config.is_set("profile"):
        profile_name = _database_profile(where, from_database[0])
        data_ids = from_database[1]
    crc_name, counter_name = _e2e_signals(path, msg, config, profile_name, from_database)
    if counter_name is None:
        return None
    try:
        profile = get_profile(profile_name)
    except KeyError as exc:
        raise DbcError(f"{where}: {exc.args[0]}") from None
    counter = msg.get_signal_by_name(counter_name)
    if counter.is_signed or counter.is_float:
        raise DbcError(f"{where}: signal {counter_name}: an alive counter must be unsigned")
    span = _bit_set(counter, int(msg.length))
    counter_bit = min(span) if span else 0
    if crc_name is None:
        return E2EMessageSpec(
            crc_signal=None,
            counter_signal=counter_name,
            data_id=0,
            counter_modulo=1 << counter.length,
            crc_byte=0,
            profile="counter",
            counter_bit=counter_bit,
            counter_bits=counter.length,
        )
    crc = msg.get_signal_by_name(crc_name)
    _check_crc_and_counter(where, msg, profile, crc, counter)
    data_id_list = _data_id_list(where, db, msg, config, profile, data_ids)
    data_id = _data_id(where, db, msg, config, profile, data_ids, data_id_list, crc_name)
    modulo = profile.counter_modulo
    if getattr(profile, "counter_from_signal", False) and counter.length != profile.counter_bits:
        modulo = (1 << counter.length) - 1
    return E2EMessageSpec(
        crc_signal=crc_name,
        counter_signal=counter_name,
        data_id=data_id,
        counter_modulo=modulo,
        crc_byte=crc.start // 8,
        profile=profile.name,
        data_id_list=data_id_list,
        counter_bit=counter_bit,
        counter_bits=counter.length,
        crc_bits=crc.length,
        crc_big_endian=crc.byte_order == "big_endian",
        counter_big_endian=counter.byte_order == "big_endian",
        length=int(msg.length),
    )


def _e2e_signals(
    path: Path,
    msg: CantoolsMessage,
    config: E2EConfig,
    profile_name: str,
    from_database: tuple[str, tuple[int, ...]] | None,
) -> tuple[str | None, str | None]:
    """(CRC signal, counter signal) of ``msg``: the map's patterns, else, under the database's
    profile (``profile_name`` is not the map's), the signals that look like them."""
    try:
        crc_name = _find_signal(msg, config.crc_patterns)
        counter_name = _find_signal(msg, config.counter_patterns)
    except (KeyError, IndexError, ValueError) as exc:
        raise DbcError(
            f"{path}: E2E signal name patterns {config.crc_signal!r} / {config.counter_signal!r} "
            f"are not valid (use the field {{message}}): {exc}"
        ) from None
    if profile_name != config.profile:  # the database's profile
        if crc_name is None and not config.is_set("crc_signal"):
            crc_name = _looking(msg, _CRC_LOOKING)
        if counter_name is None and not config.is_set("counter_signal"):
            counter_name = _looking(msg, _COUNTER_LOOKING)
        if crc_name is None or counter_name is None:
            raise DbcError(
                f"{path}: message {msg.name}: the database protects it with "
                f"{from_database[0] if from_database else ''} but no CRC and counter signal "
                "were found (set e2e.crc_signal and "
                "e2e.counter_signal for the message in the map)"
            )
    return crc_name, counter_name


def _check_crc_and_counter(
    where: str,
    msg: CantoolsMessage,
    profile: E2EProfile,
    crc: CantoolsSignal,
    counter: CantoolsSignal,
) -> None:
    """The CRC signal is as wide as the profile's CRC, unsigned and byte-aligned; the counter
    is wide enough; neither is multiplexed."""
    if crc.byte_order == "big_endian":
        aligned = crc.start % 8 == 7
    else:
        aligned = crc.start % 8 == 0
    crc_bits = int(getattr(profile, "crc_bits", 8))
    if crc.length != crc_bits or not aligned or crc.is_signed or crc.is_float:
        raise DbcError(
            f"{where}: signal {crc.name}: a CRC signal must be an unsigned {crc_bits}-bit signal "
            f"on a byte boundary (it is {crc.length} bits at start bit {crc.start}"
            + f"; E2E profile {profile.name} has a {crc_bits}-bit CRC)"
        )
    if counter.length < profile.counter_bits:
        raise DbcError(
            f"{where}: signal {counter.name}: profile {profile.name} needs an alive counter of "
            f"at least {profile.counter_bits} bits (it is {counter.length} bits)"
        )
    if msg.is_multiplexed() and (crc.multiplexer_ids or counter.multiplexer_ids):
        raise DbcError(
            f"{where}: signals {crc.name}, {counter.name}: CRC and counter must not be multiplexed"
        )


def _data_id_list(
    where: str,
    db: Any,
    msg: CantoolsMessage,
    config: E2EConfig,
    profile: E2EProfile,
    data_ids: tuple[int, ...],
) -> tuple[int, ...]:
    """The 16 per-counter DataIDList bytes: the map's, else the database's (AUTOSAR P02's 16
    data IDs), else the DBC attribute's; empty when none is given."""
    data_id_list: tuple[int, ...] = config.data_id_list
    if not data_id_list and profile.name == "autosar_p02" and len(data_ids) == 16:
        data_id_list = data_ids
    if not data_id_list:
        listed = _attribute(db, _message_attributes(msg), config.data_id_list_attribute)
        if listed not in (None, ""):
            try:
                data_id_list = tuple(bytes.fromhex(str(listed).replace(",", " ")))
            except ValueError:
                data_id_list = ()
            if len(data_id_list) != 16:
                raise DbcError(
                    f"{where}: {config.data_id_list_attribute} must be 16 hex bytes, one per "
                    f"alive counter value (it is {listed!r})"
                )
    if any(not 0 <= b <= 0xFF for b in data_id_list):
        raise DbcError(f"{where}: the DataIDList must be 16 bytes 0..255")
    return data_id_list


def _data_id(
    where: str,
    db: Any,
    msg: CantoolsMessage,
    config: E2EConfig,
    profile: E2EProfile,
    data_ids: tuple[int, ...],
    data_id_list: tuple[int, ...],
    crc_name: str,
) -> int:
    """The data ID the CRC covers: the map's, else the database's first, else the DBC
    attribute's; 0 for a profile that has the DataIDList instead; an error naming what to set
    when there is none, or when it does not fit the profile's data ID width."""
    data_id: Any = config.data_id
    if data_id is None and data_ids and profile.name != "autosar_p02":
        data_id = data_ids[0]
    if data_id is None:
        data_id = _attribute(db, _message_attributes(msg), config.data_id_attribute)
    if data_id is None:
        if not data_id_list:
            if _takes_data_id_list(profile):  # the 16 bytes are what it needs, not an ID
                raise DbcError(
                    f"{where}: signal {crc_name}: profile {profile.name} needs the message's "
                    f"DataIDList (16 bytes, one per counter value) for its CRC: give "
                    f"e2e.data_id_list for the message in the map, or a "
                    f"{config.data_id_list_attribute} attribute in the DBC"
                    + (
                        f" (or a data ID its table knows: e2e.data_id, a "
                        f"{config.data_id_attribute} attribute)"
                        if getattr(profile, "data_id_lists", None)
                        else ""
                    )
                )
            raise DbcError(
                f"{where}: signal {crc_name}: no data ID for its CRC (no "
                f"{config.data_id_attribute} attribute; give e2e.data_id for the message in "
                "the map)"
            )
        data_id = 0
    try:
        data_id = int(data_id)
    except (TypeError, ValueError):
        data_id = -1
    id_bits = int(getattr(profile, "data_id_bits", 16))
    if not 0 <= data_id < 1 << id_bits:
        raise DbcError(
            f"{where}: the data ID ({config.data_id_attribute}) must be an integer "
            f"0..{(1 << id_bits) - 1}"
        )
    return data_id
