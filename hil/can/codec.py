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
* *reserved* raw values are those the value table names ``Init`` or ``Error`` (case-insensitive)
  and that are among the two highest raw values of the signal (the DBC convention "max = Error,
  max-1 = Init"; a value ``0 "Init"`` of a state enum is an ordinary state, not a reserved value).
  Decoding a reserved value gives ``nan``; encoding ``nan`` gives the ``Error`` raw value (else
  ``Init``, else the start value);
* out-of-range physical values saturate to the signal's [min, max] as a real sensor would, and
  saturation never lands on a reserved raw value;
* on protected messages (:mod:`hil.can.e2e`) the alive counter and the CRC are filled in.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cantools
import cantools.database
from cantools.database.can import Message as CantoolsMessage
from cantools.database.can import Signal as CantoolsSignal

from hil.can.e2e import CrcFunction, E2EConfig, E2EMessageSpec, E2EProfile, get_profile
from hil.errors import DbcError

__all__ = ["BusDatabase", "MessageCodec", "SignalLayout"]

_NAN = math.nan
_RESERVED_NAMES = ("init", "error")
# (name, shift, mask, offset, scale, raw_lo, raw_hi, init_raw, nan_raw)
_EncodeEntry = tuple[str, int, int, float, float, int, int, int, int]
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
            return self.raw_hi
        if r <= self.raw_lo:
            return self.raw_lo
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
        cycle_time_ms: int | None,
        timeout_factor: int,
        e2e: E2EMessageSpec | None,
        initial_raw: Mapping[str, int],
    ) -> None:
        self.cantools_message = message
        self.name: str = message.name
        self.frame_id: int = message.frame_id
        self.is_extended: bool = bool(message.is_extended_frame)
        self.is_fd: bool = bool(message.is_fd)
        self.length: int = int(message.length)
        self.cycle_time_ms: int | None = cycle_time_ms
        self.timeout_factor: int = timeout_factor
        self.e2e: E2EMessageSpec | None = e2e
        self.signal_names: tuple[str, ...] = tuple(s.name for s in message.signals)
        self.layouts: dict[str, SignalLayout] = {
            s.name: _compile_signal(s, self.length, initial_raw.get(s.name, 0))
            for s in message.signals
        }
        self.uses_cantools: bool = bool(message.is_multiplexed()) or any(
            lay.is_float for lay in self.layouts.values()
        )
        self._initial: dict[str, float] = {
            n: lay.to_physical(lay.init_raw) for n, lay in self.layouts.items()
        }
        self._profile: E2EProfile | None = get_profile(e2e.profile) if e2e is not None else None
        self._crc: CrcFunction | None = (
            self._profile.bind(e2e) if self._profile is not None and e2e is not None else None
        )

        # Hot-path tables: plain tuples of plain ints and floats.
        special = {e2e.crc_signal, e2e.counter_signal} if e2e is not None else set()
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
            )
            (enc_be if lay.big_endian else enc_le).append(enc)
        self._enc_le: tuple[_EncodeEntry, ...] = tuple(enc_le)
        self._enc_be: tuple[_EncodeEntry, ...] = tuple(enc_be)
        self._dec_le: tuple[_DecodeEntry, ...] = tuple(dec_le)
        self._dec_be: tuple[_DecodeEntry, ...] = tuple(dec_be)
        if e2e is not None:
            counter = self.layouts[e2e.counter_signal]
            self._counter_big_endian = counter.big_endian
            self._counter_shift = counter.shift
            self._counter_mask = counter.mask
            self._counter_init = counter.init_raw
            self._crc_shift = 8 * e2e.crc_byte

    def __repr__(self) -> str:
        return f"MessageCodec({self.name!r}, 0x{self.frame_id:X}, length={self.length})"

    # ------------------------------------------------------------------ helpers
    def initial_values(self) -> dict[str, float]:
        """Every signal's start value as a physical float (an ``Init`` raw value gives nan)."""
        return dict(self._initial)

    def crc_byte_index(self) -> int | None:
        """The payload byte that holds the CRC, None for an unprotected message."""
        return self.e2e.crc_byte if self.e2e is not None else None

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
        get = values.get
        acc = 0
        for name, shift, mask, offset, scale, lo, hi, init_raw, nan_raw in self._enc_le:
            v = get(name)
            if v is None:
                raw = init_raw
            elif v != v:
                raw = nan_raw
            else:
                r = (v - offset) / scale
                if r >= hi:
                    raw = hi
                elif r <= lo:
                    raw = lo
                else:
                    raw = round(r)
            acc |= (raw & mask) << shift
        big = 0
        if self._enc_be:
            for name, shift, mask, offset, scale, lo, hi, init_raw, nan_raw in self._enc_be:
                v = get(name)
                if v is None:
                    raw = init_raw
                elif v != v:
                    raw = nan_raw
                else:
                    r = (v - offset) / scale
                    if r >= hi:
                        raw = hi
                    elif r <= lo:
                        raw = lo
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
        assert self._crc is not None
        crc = self._crc(acc.to_bytes(self.length, "little"), counter)
        if corrupt_crc:
            crc ^= 0xFF
        return (acc | (crc << self._crc_shift)).to_bytes(self.length, "little")

    def _raw_values(self, values: Mapping[str, float]) -> dict[str, int | float]:
        raws: dict[str, int | float] = {}
        for name, lay in self.layouts.items():
            v = values.get(name)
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
            raws[e2e.crc_signal] = 0
        try:
            encoded = self.cantools_message.encode(raws, scaling=False, padding=False, strict=False)
        except cantools.database.EncodeError as exc:  # e.g. a multiplexer value with no signals
            raise ValueError(f"message {self.name}: {exc}") from None
        payload = bytes(encoded)
        if e2e is None:
            return payload
        assert self._crc is not None and counter is not None
        crc = self._crc(payload, counter)
        if corrupt_crc:
            crc ^= 0xFF
        out = bytearray(payload)
        out[e2e.crc_byte] = crc
        return bytes(out)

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
        assert self._crc is not None
        return self._crc(data, counter) == data[e2e.crc_byte], counter


def _compile_signal(sig: CantoolsSignal, length: int, init_raw: int) -> SignalLayout:
    big_endian = sig.byte_order == "big_endian"
    if big_endian:
        msb = 8 * (sig.start // 8) + (7 - sig.start % 8)  # network (MSB-first) bit index
        shift = 8 * length - msb - sig.length
    else:
        shift = sig.start
    bits = sig.length
    if sig.is_signed:
        bit_lo, bit_hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    else:
        bit_lo, bit_hi = 0, (1 << bits) - 1
    if sig.is_signed and init_raw > bit_hi:
        init_raw -= 1 << bits  # a start value written as the unsigned bit pattern
    scale = float(sig.scale)
    offset = float(sig.offset)
    choices: Mapping[Any, Any] = sig.choices or {}
    named = {str(label).strip().lower(): int(raw) for raw, label in choices.items()}
    reserved = frozenset(
        raw
        for raw, label in choices.items()
        if str(label).strip().lower() in _RESERVED_NAMES and int(raw) >= bit_hi - 1
    )
    lo, hi = bit_lo, bit_hi
    if sig.minimum is not None and sig.maximum is not None and not sig.is_float:
        a = round((float(sig.minimum) - offset) / scale)
        b = round((float(sig.maximum) - offset) / scale)
        lo, hi = max(bit_lo, min(a, b)), min(bit_hi, max(a, b))
    while hi in reserved and hi > lo:
        hi -= 1
    while lo in reserved and lo < hi:
        lo += 1
    if "error" in named and named["error"] in reserved:
        nan_raw = named["error"]
    elif "init" in named and named["init"] in reserved:
        nan_raw = named["init"]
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
    )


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

    def __repr__(self) -> str:
        return f"BusDatabase({str(self.path)!r}, {len(self.codecs)} messages)"

    @classmethod
    def load(cls, path: Path, e2e: E2EConfig = E2EConfig()) -> BusDatabase:  # noqa: B008
        """Parse and compile the DBC at ``path``; :class:`DbcError` ``"<file>: <problem>"``."""
        path = Path(path)
        try:
            profile = get_profile(e2e.profile)
        except KeyError as exc:
            raise DbcError(f"{path}: {exc.args[0]}") from None
        try:
            db = cantools.database.load_file(str(path), database_format="dbc", strict=True)
        except FileNotFoundError:
            raise DbcError(f"{path}: file not found") from None
        except OSError as exc:
            raise DbcError(f"{path}: cannot read the file ({exc.strerror or exc})") from None
        except Exception as exc:  # cantools raises several types; condense them to one line
            raise DbcError(f"{path}: {_condense(exc)}") from None
        if not isinstance(db, cantools.database.can.Database):
            raise DbcError(f"{path}: not a CAN database")

        codecs: dict[int, MessageCodec] = {}
        for msg in db.messages:
            if msg.frame_id in codecs:
                raise DbcError(
                    f"{path}: messages {codecs[msg.frame_id].name} and {msg.name} share frame "
                    f"id 0x{msg.frame_id:X}"
                )
            for sig in msg.signals:
                if not sig.scale:
                    raise DbcError(f"{path}: message {msg.name}: signal {sig.name} has scale 0")
            spec = _resolve_e2e(path, db, msg, e2e, profile)
            cycle = msg.cycle_time
            codecs[msg.frame_id] = MessageCodec(
                msg,
                cycle_time_ms=int(cycle) if cycle else None,
                timeout_factor=_timeout_factor(path, db, msg),
                e2e=spec,
                initial_raw=_initial_raws(db, msg),
            )
        bitrate = _attribute(db, db.dbc.attributes if db.dbc else {}, "Baudrate")
        return cls(path, db, codecs, int(bitrate) if bitrate else None)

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


def _condense(exc: Exception) -> str:
    """cantools' messages look like 'DBC: "Invalid syntax at line 3, ..."': keep the inside."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if text.startswith('DBC: "') and text.endswith('"'):
        text = text[len('DBC: "') : -1]
    if text.endswith('>>!<<"'):
        text += " (unexpected end of file)"
    return text


def _attribute(db: Any, attributes: Mapping[str, Any], name: str) -> Any:
    """An attribute's value, else its definition's default, else None."""
    if name in attributes:
        return attributes[name].value
    definitions = db.dbc.attribute_definitions if db.dbc is not None else {}
    if name in definitions:
        return definitions[name].default_value
    return None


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


def _resolve_e2e(
    path: Path, db: Any, msg: CantoolsMessage, config: E2EConfig, profile: E2EProfile
) -> E2EMessageSpec | None:
    try:
        crc_name = config.crc_signal.format(message=msg.name)
        counter_name = config.counter_signal.format(message=msg.name)
    except (KeyError, IndexError, ValueError) as exc:
        raise DbcError(
            f"{path}: E2E signal name patterns {config.crc_signal!r} / {config.counter_signal!r} "
            f"are not valid (use the field {{message}}): {exc}"
        ) from None
    names = {s.name for s in msg.signals}
    if crc_name not in names or counter_name not in names:
        return None
    where = f"{path}: message {msg.name}"
    crc = msg.get_signal_by_name(crc_name)
    if crc.byte_order == "big_endian":
        aligned = crc.start % 8 == 7
    else:
        aligned = crc.start % 8 == 0
    if crc.length != 8 or not aligned or crc.is_signed or crc.is_float:
        raise DbcError(
            f"{where}: CRC signal {crc_name} must be an unsigned 8-bit signal on a byte boundary "
            f"(it is {crc.length} bits at start bit {crc.start})"
        )
    counter = msg.get_signal_by_name(counter_name)
    if counter.length < profile.counter_bits or counter.is_signed or counter.is_float:
        raise DbcError(
            f"{where}: counter signal {counter_name} must be an unsigned signal of at least "
            f"{profile.counter_bits} bits (it is {counter.length} bits)"
        )
    if msg.is_multiplexed() and (crc.multiplexer_ids or counter.multiplexer_ids):
        raise DbcError(f"{where}: CRC and counter signals must not be multiplexed")
    data_id = _attribute(db, _message_attributes(msg), config.data_id_attribute)
    if data_id is None:
        raise DbcError(
            f"{where}: has E2E signals but no {config.data_id_attribute} attribute "
            "(the data ID of its CRC)"
        )
    try:
        data_id = int(data_id)
    except (TypeError, ValueError):
        data_id = -1
    if not 0 <= data_id <= 0xFFFF:
        raise DbcError(f"{where}: {config.data_id_attribute} must be an integer 0..65535")
    data_id_list: tuple[int, ...] = ()
    listed = _attribute(db, _message_attributes(msg), config.data_id_list_attribute)
    if listed not in (None, ""):
        try:
            data_id_list = tuple(bytes.fromhex(str(listed).replace(",", " ")))
        except ValueError:
            data_id_list = ()
        if len(data_id_list) != 16:
            raise DbcError(
                f"{where}: {config.data_id_list_attribute} must be 16 hex bytes, one per alive "
                f"counter value (it is {listed!r})"
            )
    return E2EMessageSpec(
        crc_signal=crc_name,
        counter_signal=counter_name,
        data_id=data_id,
        counter_modulo=profile.counter_modulo,
        crc_byte=crc.start // 8,
        profile=profile.name,
        data_id_list=data_id_list,
    )
