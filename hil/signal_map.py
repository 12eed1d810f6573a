"""The signal map: which DBC signal carries which plant quantity, per bus and direction.

A map is YAML (see ``dbc/default_map.yaml``; the format is in the README's "Your own DBC").
Loading it loads each bus's DBC and checks every entry against it, so a user's own DBC plus a
map works with no code change, and a mistake is one line naming the map file, the entry and the
DBC, found before anything runs.  What a production matrix lacks or says differently is said in
the map: per message ``cycle_ms`` and ``e2e``, per signal ``unit``, ``values`` (value-table names),
``constant`` and ``inverted_of``; ``extends`` and ``builtin:`` reuse shipped files.

A scenario written against the library's message names (``ENG_1``, ``TCU_CLUTCH_CMD``...) runs on
any map: a fault or a ``valid.NAME`` that names a message of the default map finds the message of
this map that carries the same quantities (:meth:`SignalMap.resolve_message`).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Literal, NoReturn

from hil.can.codec import (
    RESERVED_NAMES,
    BusDatabase,
    MessageCodec,
    MessageSettings,
    e2e_name_problems,
    message_problems,
    normalise_label,
    physical_raw,
)
from hil.can.e2e import E2EConfig, parse_e2e_block
from hil.enums import EnumBindingError, bind_enum, enum_kind, label_lookup
from hil.errors import DbcError, MapError
from hil.map_files import FD_KEYS, BusFrameSettings, parse_fd_keys, read_map_tree
from hil.quantities import quantity, units_compatible
from hil.resources import dbc_dir
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing, parse_addressing

__all__ = [
    "BusMap",
    "ReceiveMessage",
    "ReceiveSignal",
    "SendMessage",
    "SignalMap",
    "check_tcu_fields",
    "cross_check",
    "default_map_path",
    "load_signal_map",
    "message_settings_keys",
]

_MESSAGE_KEYS = ("cycle_ms", "e2e")
#: The keys a signal map may hold at each level (``extends:`` is read by hil.map_files first);
#: the documentation site's key index is generated from them (tools/docs_site.py).
MAP_TOP_KEYS = ("version", "e2e", "buses", "reserved_names", "diagnostics")
MAP_BUS_KEYS = ("dbc", "e2e", "messages", "send", "receive", *FD_KEYS)
MAP_RECEIVE_KEYS = ("on_invalid", "signals", *_MESSAGE_KEYS)
MAP_RECEIVE_SIGNAL_KEYS = ("input", "observe", "safe", "unit", "values")


def message_settings_keys() -> tuple[str, ...]:
    return _MESSAGE_KEYS


@dataclass(frozen=True)
class SendMessage:
    """A message the bench transmits: ``signals`` pairs (DBC signal, sensor quantity).

    ``enums`` holds, per enum signal, the table code -> physical value to send.  Every state
    the bench sends (:data:`hil.enums.SENT_STATES`) is bound, or the map is refused; a code no
    one sends that the DBC has no name for (the selector's M) maps to NaN, its Error value."""

    codec: MessageCodec
    signals: tuple[tuple[str, str], ...]
    enums: tuple[tuple[str, Mapping[float, float]], ...] = ()
    aliases: tuple[str, ...] = ()


@dataclass(frozen=True)
class ReceiveSignal:
    """One received signal: actuates ``input`` or is recorded as ``observe``.

    While the message is invalid, ``safe_value`` (a number) or ``safe_quantity`` (the present
    value of a sensor quantity, e.g. a fork position so the fork holds) is applied instead.
    ``enum`` maps a decoded physical value to the bench's code (None: not an enum)."""

    signal: str
    input: str | None = None
    observe: str | None = None
    safe_value: float | None = None
    safe_quantity: str | None = None
    enum: Mapping[float, float] | None = None


@dataclass(frozen=True)
class ReceiveMessage:
    codec: MessageCodec
    on_invalid: Literal["safe", "hold"]
    signals: tuple[ReceiveSignal, ...]
    aliases: tuple[str, ...] = ()


@dataclass(frozen=True)
class BusMap:
    name: str
    db: BusDatabase
    send: tuple[SendMessage, ...]
    receive: tuple[ReceiveMessage, ...]


@dataclass(frozen=True)
class SignalMap:
    path: Path
    e2e: E2EConfig
    buses: Mapping[str, BusMap]
    warnings: tuple[str, ...] = ()
    _aliases: Mapping[tuple[str, str], str] = field(default_factory=dict)
    _signal_aliases: Mapping[tuple[str, str, str], str] = field(default_factory=dict)
    _targets: Mapping[tuple[str, str, str], tuple[str, str]] = field(default_factory=dict)
    diagnostics: UdsAddressing | None = DEFAULT_ADDRESSING
    """Where the TCU's UDS server is (``diagnostics:`` in the map; by default the contract's
    addressing on the ``vehicle`` bus; None: no diagnostics)."""

    def received_names(self) -> tuple[str, ...]:
        """Names of every message the bench receives (and supervises), and the library's names
        that stand for them."""
        return tuple(
            name
            for bus in self.buses.values()
            for msg in bus.receive
            for name in (msg.codec.name, *msg.aliases)
        )

    def observed_names(self) -> tuple[str, ...]:
        """Names of every observed (recorded, not actuated) received signal."""
        return tuple(
            s.observe
            for bus in self.buses.values()
            for msg in bus.receive
            for s in msg.signals
            if s.observe is not None
        )

    def resolve_message(self, bus: str, name: str) -> str:
        """This map's message for ``name`` on ``bus``: ``name`` itself, or the message that
        carries the quantities the default map's ``name`` carries."""
        return self._aliases.get((bus, name), name)

    def resolve_signal(self, bus: str, message: str, signal: str) -> str:
        """This map's signal for the default map's ``message.signal`` (same quantity)."""
        return self._signal_aliases.get((bus, message, signal), signal)

    def resolve_target(self, bus: str, message: str, signal: str) -> tuple[str, str] | None:
        """(message, signal) of this map carrying the quantity of the default map's
        ``message.signal`` on ``bus`` (None: this map uses that name itself, or has none)."""
        return self._targets.get((bus, message, signal))


def default_map_path() -> Path:
    return dbc_dir() / "default_map.yaml"


_PRINTED: set[str] = set()


def _print_warning(text: str) -> None:
    """One ``warning:`` line on stderr, once per process (a run loads its map more than once)."""
    if text not in _PRINTED:
        _PRINTED.add(text)
        print(f"warning: {text}", file=sys.stderr)


def load_signal_map(
    path: Path | str | None = None, *, warn: Callable[[str], None] | None = None
) -> SignalMap:
    """Load and validate a signal map (the default one when ``path`` is None).

    Warnings (a broken message the map does not use, CRC-looking signals without E2E) go to
    ``warn`` (default: one ``warning: ...`` line on stderr each)."""
    map_path = Path(path) if path is not None else default_map_path()
    sink = warn if warn is not None else _print_warning
    collected: list[str] = []

    def say(text: str) -> None:
        collected.append(text)
        sink(text)

    smap = _load(map_path, say)
    smap = SignalMap(
        path=smap.path,
        e2e=smap.e2e,
        buses=smap.buses,
        warnings=tuple(collected),
        diagnostics=smap.diagnostics,
    )
    if map_path.resolve() != default_map_path().resolve():
        smap = _with_aliases(smap)
    return smap


def _load(map_path: Path, say: Callable[[str], None]) -> SignalMap:
    raw = read_map_tree(map_path, MapError, "signal map")
    ctx = _Context(map_path)
    unknown = sorted(set(raw) - set(MAP_TOP_KEYS))
    if unknown:
        ctx.fail(unknown[0], "unknown key (expected version, extends, e2e, reserved_names, buses)")
    version = raw.get("version", 1)
    if version != 1:
        ctx.fail("version", f"unsupported map version {version!r} (expected 1)")
    e2e = (  # the top level is a default: a database's own E2E (an ARXML's) wins over it
        E2EConfig()
        .merged(parse_e2e_block(raw.get("e2e", {}), "e2e", ctx.fail, message_level=False))
        .as_default()
    )
    reserved = _parse_reserved(ctx, raw.get("reserved_names"))
    buses_raw = raw.get("buses")
    if not isinstance(buses_raw, dict) or not buses_raw:
        ctx.fail("buses", "must be a mapping of bus name to its DBC, send and receive sections")
    buses: dict[str, BusMap] = {}
    for bus_name, bus_raw in buses_raw.items():
        buses[str(bus_name)] = _parse_bus(ctx, str(bus_name), bus_raw, e2e, reserved, say)
    _check_unique_targets(ctx, buses)
    if not any(bus.send for bus in buses.values()):
        ctx.fail("buses", "no bus has a 'send' section: the bench would publish no sensor frames")
    diagnostics: UdsAddressing | None = DEFAULT_ADDRESSING
    if "diagnostics" in raw:
        try:
            diagnostics = parse_addressing(raw["diagnostics"])
        except ValueError as exc:
            ctx.fail("diagnostics", str(exc))
        if diagnostics is not None and diagnostics.bus not in buses:
            ctx.fail("diagnostics", f"no bus named {diagnostics.bus!r} in the map")
    elif DEFAULT_ADDRESSING.bus not in buses:
        diagnostics = None
    return SignalMap(path=map_path, e2e=e2e, buses=buses, diagnostics=diagnostics)


# --------------------------------------------------------------------------------------------
class _Context:
    """Carries the map file name so every error names it."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, entry: str, problem: str, dbc: Path | None = None) -> NoReturn:
        where = f" (DBC {dbc.name})" if dbc is not None else ""
        raise MapError(f"{self.path}: {entry}: {problem}{where}")


def _parse_reserved(ctx: _Context, raw: Any) -> tuple[str, ...]:
    if raw is None:
        return RESERVED_NAMES
    if not isinstance(raw, list) or not all(isinstance(n, str) and n.strip() for n in raw):
        ctx.fail("reserved_names", "must be a list of value-table names (e.g. [Init, Error, SNA])")
    return tuple(normalise_label(n) for n in raw)


def _is_long_form(raw: Mapping[str, Any]) -> bool:
    return "signals" in raw or any(k in raw for k in _MESSAGE_KEYS)


def _parse_message_settings(
    ctx: _Context, entry: str, raw: Mapping[str, Any], bus_e2e: E2EConfig
) -> tuple[float | None, E2EConfig | None]:
    cycle = raw.get("cycle_ms")
    if cycle is not None and (
        isinstance(cycle, bool) or not isinstance(cycle, (int, float)) or not 0 < cycle <= 60000
    ):
        ctx.fail(f"{entry}.cycle_ms", f"must be a number of milliseconds > 0, not {cycle!r}")
    e2e = None
    if "e2e" in raw:
        e2e = bus_e2e.merged(
            parse_e2e_block(raw["e2e"], f"{entry}.e2e", ctx.fail, message_level=True)
        )
    return (float(cycle) if cycle is not None else None), e2e


def _parse_bus(
    ctx: _Context,
    name: str,
    raw: Any,
    e2e: E2EConfig,
    reserved: tuple[str, ...],
    say: Callable[[str], None],
) -> BusMap:
    entry = f"buses.{name}"
    if not isinstance(raw, dict):
        ctx.fail(entry, "must be a mapping with 'dbc', 'send' and 'receive'")
    unknown = sorted(set(raw) - set(MAP_BUS_KEYS))
    if unknown:
        ctx.fail(
            entry,
            f"unknown key {unknown[0]!r} (expected dbc, fd, data_bitrate, e2e, messages, send, "
            "receive)",
        )
    frames = parse_fd_keys(raw, entry, ctx.fail)
    dbc_name = raw.get("dbc")
    if not isinstance(dbc_name, str) or not dbc_name:
        ctx.fail(f"{entry}.dbc", "must name a DBC file (relative to the map file, or builtin:NAME)")
    dbc_path = Path(dbc_name)
    bus_e2e = e2e.merged(
        parse_e2e_block(raw.get("e2e"), f"{entry}.e2e", ctx.fail, message_level=False)
    )
    send_raw = raw.get("send") or {}
    recv_raw = raw.get("receive") or {}
    extra_raw = raw.get("messages") or {}
    for key, section in (("send", send_raw), ("receive", recv_raw), ("messages", extra_raw)):
        if not isinstance(section, dict):
            ctx.fail(f"{entry}.{key}", "must be a mapping of message name to its entry")
    # What the map says about each message, before the DBC is compiled.
    settings: dict[str, MessageSettings] = {}
    origin: dict[str, str] = {}
    for section_name, section in (
        ("messages", extra_raw),
        ("send", send_raw),
        ("receive", recv_raw),
    ):
        for message, mraw in section.items():
            mentry = f"{entry}.{section_name}.{message}"
            if not isinstance(mraw, dict):
                if section_name == "messages":
                    ctx.fail(mentry, "must be a mapping with cycle_ms and/or e2e")
                continue  # reported below with the signals
            if section_name == "messages":
                bad = sorted(set(mraw) - set(_MESSAGE_KEYS))
                if bad:
                    ctx.fail(mentry, f"unknown key {bad[0]!r} (expected cycle_ms, e2e)")
            elif section_name == "send" and not _is_long_form(mraw):
                mraw = {}
            cycle, me2e = _parse_message_settings(ctx, mentry, mraw, bus_e2e)
            previous = settings.get(str(message))
            if previous is not None:
                if me2e is not None and previous.e2e is not None:
                    ctx.fail(
                        mentry,
                        f"a second E2E setting for message {message} (the first is "
                        f"at {origin[str(message)]})",
                    )
                if cycle is not None and previous.cycle_ms is not None:
                    ctx.fail(
                        mentry,
                        f"a second cycle_ms for message {message} (the first is at "
                        f"{origin[str(message)]})",
                    )
                cycle = cycle if cycle is not None else previous.cycle_ms
                me2e = me2e if me2e is not None else previous.e2e
            if me2e is not None or str(message) not in origin:
                origin[str(message)] = mentry
            settings[str(message)] = MessageSettings(cycle_ms=cycle, e2e=me2e or bus_e2e)
    # constants and inverted copies of the sent messages
    pre_db = _load_db(
        ctx,
        entry,
        dbc_path,
        bus_e2e,
        {m: s for m, s in settings.items()},
        reserved,
        lambda text: None,
        probe=True,
    )
    for message, mraw in send_raw.items():
        if isinstance(mraw, dict) and str(message) in settings:
            start, inverted = _send_extras(
                ctx, f"{entry}.send.{message}", pre_db, str(message), mraw
            )
            old = settings[str(message)]
            settings[str(message)] = MessageSettings(
                cycle_ms=old.cycle_ms, e2e=old.e2e, start_raw=start, inverted=inverted
            )
    db = _load_db(ctx, entry, dbc_path, bus_e2e, settings, reserved, say, frames=frames)
    for message in settings:
        codec = _codec(ctx, f"{origin[message]}", db, message)
        given = settings[message].e2e
        for problem in e2e_name_problems(codec, given, bus_e2e) if given is not None else ():
            ctx.fail(f"{origin[message]}.e2e", problem, db.path)
        if not codec.cycle_time_ms:
            ctx.fail(
                origin[message],
                f"message {message} has no cycle time: the DBC gives no GenMsgCycleTime for it; "
                "set cycle_ms for it in the map",
                db.path,
            )
    send = tuple(_parse_send(ctx, f"{entry}.send.{m}", db, str(m), s) for m, s in send_raw.items())
    receive = tuple(
        _parse_receive(ctx, f"{entry}.receive.{m}", db, str(m), r) for m, r in recv_raw.items()
    )
    both = {s.codec.name for s in send} & {r.codec.name for r in receive}
    if both:
        ctx.fail(
            f"{entry}.receive.{sorted(both)[0]}",
            "the bench sends this message on this bus too; a message has one sender",
            db.path,
        )
    return BusMap(name=name, db=db, send=send, receive=receive)


def _load_db(
    ctx: _Context,
    entry: str,
    path: Path,
    e2e: E2EConfig,
    settings: Mapping[str, MessageSettings],
    reserved: tuple[str, ...],
    say: Callable[[str], None],
    *,
    probe: bool = False,
    frames: BusFrameSettings = BusFrameSettings(),  # noqa: B008
) -> BusDatabase:
    try:
        return _compile_db(path, e2e, settings, reserved, say, probe, frames)
    except DbcError as exc:
        ctx.fail(f"{entry}.dbc", str(exc))


def _compile_db(
    path: Path,
    e2e: E2EConfig,
    settings: Mapping[str, MessageSettings],
    reserved: tuple[str, ...],
    say: Callable[[str], None],
    probe: bool,
    frames: BusFrameSettings = BusFrameSettings(),  # noqa: B008
) -> BusDatabase:
    if probe:  # only the signals' layout is wanted: no E2E, nothing mapped must be sound yet
        return BusDatabase.load(path, e2e, messages={}, reserved_names=reserved)
    return BusDatabase.load(
        path,
        e2e,
        messages=settings,
        reserved_names=reserved,
        warn=say,
        fd=frames.fd,
        data_bitrate=frames.data_bitrate,
    )


def _send_extras(
    ctx: _Context, entry: str, db: BusDatabase, message: str, raw: Mapping[str, Any]
) -> tuple[dict[str, int], dict[str, str]]:
    """Start values (``constant:``) and inverted copies (``inverted_of:``) of a sent message."""
    signals = raw.get("signals", raw) if _is_long_form(raw) else raw
    if not isinstance(signals, dict):
        return {}, {}
    msg = _cantools_message(ctx, entry, db, message)
    start: dict[str, int] = {}
    inverted: dict[str, str] = {}
    for signal, spec in signals.items():
        if not isinstance(spec, dict):
            continue
        sentry = f"{entry}.{signal}"
        sig = _signal_of(ctx, sentry, db, msg, str(signal))
        if "constant" in spec:
            value = spec["constant"]
            if isinstance(value, str):
                try:
                    named_raw = label_lookup(sig.choices or {})(value)
                except EnumBindingError as exc:
                    ctx.fail(f"{sentry}.constant", f"{message}.{signal}: {exc}", db.path)
                if named_raw is None:
                    ctx.fail(
                        f"{sentry}.constant",
                        f"{message}.{signal} has no value table"
                        if not sig.choices
                        else f"the value table of {message}.{signal} has no name {value!r}",
                        db.path,
                    )
                start[str(signal)] = named_raw
            elif isinstance(value, (int, float)) and not isinstance(value, bool):
                problem = _constant_problem(sig, float(value))
                if problem:
                    ctx.fail(f"{sentry}.constant", f"{message}.{signal}: {problem}", db.path)
                start[str(signal)] = physical_raw(sig, value)
            else:
                ctx.fail(f"{sentry}.constant", "must be a number or a value-table name")
        if "inverted_of" in spec:
            source = spec["inverted_of"]
            if not isinstance(source, str) or source not in {s.name for s in msg.signals}:
                ctx.fail(
                    f"{sentry}.inverted_of", f"{source!r} is not a signal of {message}", db.path
                )
            inverted[str(signal)] = source
    return start, inverted


def _constant_problem(sig: Any, value: float) -> str:
    """Why physical ``value`` cannot be sent exactly on ``sig`` ('' if it can): outside the
    DBC's [min, max], past the signal's bits, or between two steps of its resolution (a raw
    value would be masked or rounded into another one without a word)."""
    raw = (value - float(sig.offset)) / float(sig.scale)
    bits = int(sig.length)
    lo_raw, hi_raw = (
        (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if sig.is_signed else (0, (1 << bits) - 1)
    )
    lo = sig.minimum if sig.minimum is not None else -math.inf
    hi = sig.maximum if sig.maximum is not None else math.inf
    if not lo - 1e-9 <= value <= hi + 1e-9:
        return f"constant {value:g} is outside the signal's range [{lo:g}, {hi:g}]"
    if sig.is_float:
        return ""
    if not lo_raw <= round(raw) <= hi_raw:
        return f"constant {value:g} needs raw {round(raw)}, past the signal's {bits} bits"
    if abs(raw - round(raw)) > 1e-6:
        return f"constant {value:g} is not a step of the signal's resolution {float(sig.scale):g}"
    return ""


def _cantools_message(ctx: _Context, entry: str, db: BusDatabase, message: str) -> Any:
    try:  # a contained PDU too (its codec knows it; the database lists containers only)
        return db.by_name(message).cantools_message
    except DbcError:
        pass
    try:  # in the DBC but left out of the probe's codecs: say why, not "not in the DBC"
        raw = db.cantools_db.get_message_by_name(message)
    except KeyError:
        ctx.fail(entry, f"message {message!r} is not in the DBC", db.path)
    problems = message_problems(raw)
    if problems:
        ctx.fail(entry, f"message {message}: {'; '.join(problems)}", db.path)
    return raw


def _signal_of(ctx: _Context, entry: str, db: BusDatabase, msg: Any, signal: str) -> Any:
    try:
        return msg.get_signal_by_name(signal)
    except KeyError:
        ctx.fail(entry, f"signal {signal!r} is not in message {msg.name!r}", db.path)


def _codec(ctx: _Context, entry: str, db: BusDatabase, message: str) -> MessageCodec:
    try:
        return db.by_name(message)
    except DbcError:
        ctx.fail(entry, f"message {message!r} is not in the DBC", db.path)


def _dbc_signal(ctx: _Context, entry: str, db: BusDatabase, codec: MessageCodec, signal: str):
    if signal not in codec.signal_names:
        ctx.fail(entry, f"signal {signal!r} is not in message {codec.name!r}", db.path)
    return db.cantools_signal(codec.name, signal)


def _check_holds(
    ctx: _Context,
    entry: str,
    db: BusDatabase,
    codec: MessageCodec,
    signal: str,
    name: str,
    *,
    sensor: bool,
    unit: str | None = None,
) -> None:
    q = quantity(name, sensor=sensor)
    kind = "sensor" if sensor else "plant input"
    if q is None:
        ctx.fail(entry, f"{name!r} is not a {kind} quantity of the plant")
        return
    sig = _dbc_signal(ctx, entry, db, codec, signal)
    dbc_unit = unit if unit is not None else (sig.unit or "")
    if not units_compatible(q.unit, dbc_unit):
        told = " (the map's unit:)" if unit is not None else ""
        ctx.fail(
            entry,
            f"signal {codec.name}.{signal} has unit {dbc_unit!r}{told} but {name} is in "
            f"{q.unit!r}; if the DBC spells {q.unit!r} its own way, say unit: {q.unit!r} for "
            "the signal in the map",
            db.path,
        )
    if enum_kind(name) is not None and sig.choices:
        return  # an enumeration: its range is the value table, bound by name
    lo = sig.minimum if sig.minimum is not None else -math.inf
    hi = sig.maximum if sig.maximum is not None else math.inf
    if q.minimum < lo - 1e-9 or q.maximum > hi + 1e-9:
        ctx.fail(
            entry,
            f"signal {codec.name}.{signal} range [{lo:g}, {hi:g}] cannot hold {name} "
            f"(needs [{q.minimum:g}, {q.maximum:g}] {q.unit})",
            db.path,
        )


def _enum_table(
    ctx: _Context,
    entry: str,
    db: BusDatabase,
    codec: MessageCodec,
    signal: str,
    name: str,
    values: Any,
) -> dict[int, int] | None:
    """Code -> raw of an enumeration quantity on ``signal`` (None: not an enum / no table)."""
    kind = enum_kind(name)
    if values is not None and (
        not isinstance(values, dict)
        or not all(
            isinstance(k, (str, int)) and isinstance(v, (str, int)) for k, v in values.items()
        )
    ):
        ctx.fail(f"{entry}.values", "must map the bench's state names to the DBC's value names")
    if kind is None:
        if values is not None:
            ctx.fail(
                f"{entry}.values",
                f"{name} is not an enumeration (values: is for "
                "selector, gear, intervention, direction, state)",
            )
        return None
    sig = db.cantools_signal(codec.name, signal)
    explicit = {str(k): str(v) for k, v in (values or {}).items()}
    try:
        return bind_enum(kind, dict(sig.choices or {}), explicit)
    except EnumBindingError as exc:
        ctx.fail(
            f"{entry}.values" if values is not None else entry,
            f"{codec.name}.{signal}: {exc}",
            db.path,
        )


def _physical(codec: MessageCodec, signal: str, raw: int) -> float:
    lay = codec.layouts[signal]
    return raw * lay.scale + lay.offset


_SEND_SIGNAL_KEYS = {"quantity", "unit", "values", "constant", "inverted_of"}


def _parse_send(ctx: _Context, entry: str, db: BusDatabase, message: str, raw: Any) -> SendMessage:
    codec = _codec(ctx, entry, db, message)
    if not isinstance(raw, dict) or not raw:
        ctx.fail(entry, "must map each DBC signal to a sensor quantity")
    if _is_long_form(raw):
        bad = sorted(set(raw) - {"signals", *_MESSAGE_KEYS})
        if bad:
            ctx.fail(entry, f"unknown key {bad[0]!r} (expected signals, cycle_ms, e2e)")
        raw = raw.get("signals")
        if not isinstance(raw, dict) or not raw:
            ctx.fail(f"{entry}.signals", "must map each DBC signal to a sensor quantity")
        entry = f"{entry}.signals"
    pairs: list[tuple[str, str]] = []
    enums: list[tuple[str, Mapping[float, float]]] = []
    for signal, spec in raw.items():
        sentry = f"{entry}.{signal}"
        unit = None
        values = None
        if isinstance(spec, dict):
            bad = sorted(set(spec) - _SEND_SIGNAL_KEYS)
            if bad:
                ctx.fail(
                    sentry,
                    f"unknown key {bad[0]!r} (expected one of "
                    f"{', '.join(sorted(_SEND_SIGNAL_KEYS))})",
                )
            if "constant" in spec or "inverted_of" in spec:
                if "quantity" in spec:
                    ctx.fail(
                        sentry,
                        "a signal carries a quantity, a constant or an inverted copy, "
                        "not two of them",
                    )
                _dbc_signal(ctx, sentry, db, codec, str(signal))
                continue
            name = spec.get("quantity")
            unit = spec.get("unit")
            values = spec.get("values")
            if unit is not None and not isinstance(unit, str):
                ctx.fail(f"{sentry}.unit", "must be a unit string")
        else:
            name = spec
        if not isinstance(name, str):
            ctx.fail(sentry, "must name a sensor quantity (a string)")
        _check_holds(ctx, sentry, db, codec, str(signal), name, sensor=True, unit=unit)
        table = _enum_table(ctx, sentry, db, codec, str(signal), name, values)
        if table is not None:
            from hil.enums import ENUMS, SENT_STATES

            kind = enum_kind(name)
            assert kind is not None
            unbound = [n for n in SENT_STATES.get(kind, ()) if ENUMS[kind][n] not in table]
            if unbound:  # it would go out as the signal's Error value without a word
                sig = db.cantools_signal(codec.name, str(signal))
                ctx.fail(
                    f"{sentry}.values" if values is not None else sentry,
                    f"{codec.name}.{signal}: the bench sends {kind} {', '.join(unbound)} and "
                    f"the value table ({', '.join(str(v) for v in (sig.choices or {}).values())})"
                    f" names no state for it; pair it with values: {{{unbound[0]}: DBC_NAME}} "
                    "(the nearest state the car has, if it has none)",
                    db.path,
                )
            send_table = {
                float(code): (
                    _physical(codec, str(signal), table[code]) if code in table else math.nan
                )
                for code in ENUMS[kind].values()
            }
            enums.append((str(signal), send_table))
        pairs.append((str(signal), name))
    return SendMessage(codec=codec, signals=tuple(pairs), enums=tuple(enums))


def _parse_receive(
    ctx: _Context, entry: str, db: BusDatabase, message: str, raw: Any
) -> ReceiveMessage:
    codec = _codec(ctx, entry, db, message)
    if not isinstance(raw, dict):
        ctx.fail(entry, "must be a mapping with 'on_invalid' and 'signals'")
    unknown = sorted(set(raw) - set(MAP_RECEIVE_KEYS))
    if unknown:
        ctx.fail(entry, f"unknown key {unknown[0]!r} (expected on_invalid, signals, cycle_ms, e2e)")
    on_invalid = raw.get("on_invalid", "hold")
    if on_invalid not in ("safe", "hold"):
        ctx.fail(f"{entry}.on_invalid", f"must be 'safe' or 'hold', not {on_invalid!r}")
    sigs_raw = raw.get("signals")
    if not isinstance(sigs_raw, dict) or not sigs_raw:
        ctx.fail(f"{entry}.signals", "must map each DBC signal to {input: ...} or {observe: ...}")
    signals: list[ReceiveSignal] = []
    for signal, spec in sigs_raw.items():
        sentry = f"{entry}.signals.{signal}"
        signals.append(_parse_receive_signal(ctx, sentry, db, codec, str(signal), spec))
        if on_invalid == "safe" and signals[-1].input is not None:
            s = signals[-1]
            if s.safe_value is None and s.safe_quantity is None:
                ctx.fail(sentry, "on_invalid is 'safe' but the signal has no 'safe' value")
    return ReceiveMessage(codec=codec, on_invalid=on_invalid, signals=tuple(signals))


def _receive_enum(codec: MessageCodec, signal: str, table: dict[int, int] | None):
    if table is None:
        return None
    return {_physical(codec, signal, raw): float(code) for code, raw in table.items()}


def _parse_receive_signal(
    ctx: _Context, entry: str, db: BusDatabase, codec: MessageCodec, signal: str, spec: Any
) -> ReceiveSignal:
    if not isinstance(spec, dict):
        ctx.fail(entry, "must be {input: QUANTITY[, safe: VALUE]} or {observe: NAME}")
    unknown = sorted(set(spec) - set(MAP_RECEIVE_SIGNAL_KEYS))
    if unknown:
        ctx.fail(entry, f"unknown key {unknown[0]!r} (expected input, observe, safe, unit, values)")
    target_in, target_obs = spec.get("input"), spec.get("observe")
    if (target_in is None) == (target_obs is None):
        ctx.fail(entry, "needs exactly one of 'input' (actuate the plant) or 'observe' (record)")
    unit = spec.get("unit")
    if unit is not None and not isinstance(unit, str):
        ctx.fail(f"{entry}.unit", "must be a unit string")
    if target_obs is not None:
        if not isinstance(target_obs, str) or not target_obs.isidentifier():
            ctx.fail(entry, f"observe name {target_obs!r} must be an identifier")
        _dbc_signal(ctx, entry, db, codec, signal)
        table = _enum_table(ctx, entry, db, codec, signal, target_obs, spec.get("values"))
        return ReceiveSignal(
            signal=signal, observe=target_obs, enum=_receive_enum(codec, signal, table)
        )
    if not isinstance(target_in, str):
        ctx.fail(entry, "input must name a plant input quantity")
    _check_holds(ctx, entry, db, codec, signal, target_in, sensor=False, unit=unit)
    table = _enum_table(ctx, entry, db, codec, signal, target_in, spec.get("values"))
    safe = spec.get("safe")
    safe_value: float | None = None
    safe_quantity: str | None = None
    if isinstance(safe, bool) or (safe is not None and not isinstance(safe, (int, float, str))):
        ctx.fail(f"{entry}.safe", "must be a number or the name of a sensor quantity")
    if isinstance(safe, str):
        if quantity(safe, sensor=True) is None:
            ctx.fail(f"{entry}.safe", f"{safe!r} is not a sensor quantity of the plant")
        safe_quantity = safe
    elif safe is not None:
        safe_value = float(safe)
        if not math.isfinite(safe_value):
            ctx.fail(f"{entry}.safe", f"must be a finite number, not {safe!r}")
    return ReceiveSignal(
        signal=signal,
        input=target_in,
        safe_value=safe_value,
        safe_quantity=safe_quantity,
        enum=_receive_enum(codec, signal, table),
    )


def _check_unique_targets(ctx: _Context, buses: Mapping[str, BusMap]) -> None:
    """Two received signals driving the same plant input would fight; refuse that."""
    seen: dict[str, str] = {}
    for bus in buses.values():
        for msg in bus.receive:
            for s in msg.signals:
                key = s.input or f"observe:{s.observe}"
                where = f"buses.{bus.name}.receive.{msg.codec.name}.signals.{s.signal}"
                if key in seen:
                    ctx.fail(where, f"{key!r} is already driven by {seen[key]}")
                seen[key] = where


# ------------------------------------------------------------------ bench map vs TCU map
def _e2e_text(codec: MessageCodec) -> str:
    e2e = codec.e2e
    if e2e is None:
        return "no E2E"
    if e2e.counter_only:
        return f"counter-only ({e2e.counter_signal}, 0..{e2e.counter_modulo - 1})"
    listed = " DataIDList " + bytes(e2e.data_id_list).hex(" ") if e2e.data_id_list else ""
    return (
        f"{e2e.profile} CRC {e2e.crc_signal} in byte {e2e.crc_byte}, counter "
        f"{e2e.counter_signal} 0..{e2e.counter_modulo - 1}, data id 0x{e2e.data_id:X}{listed}"
    )


def cross_check(
    smap: SignalMap, other: Mapping[str, tuple[MessageCodec, ...]], other_path: Path
) -> None:
    """Refuse to start when the bench map and another map (the TCU's) disagree on a message
    both use: its E2E protection or its cycle time.  One :class:`MapError` line naming the
    message and both maps."""
    for bus_name, codecs in other.items():
        bus = smap.buses.get(bus_name)
        if bus is None:
            continue
        mine = {m.codec.name: m.codec for m in bus.send}
        mine.update({m.codec.name: m.codec for m in bus.receive})
        for theirs in codecs:
            codec = mine.get(theirs.name)
            if codec is None:
                continue
            where = f"{smap.path} vs {other_path}: message {theirs.name} on bus {bus_name!r}"
            if codec.e2e != theirs.e2e:
                raise MapError(
                    f"{where}: the maps disagree on E2E: bench {_e2e_text(codec)}; TCU "
                    f"{_e2e_text(theirs)}"
                )
            if codec.cycle_time_ms != theirs.cycle_time_ms:
                raise MapError(
                    f"{where}: the maps disagree on the cycle time: bench "
                    f"{codec.cycle_time_ms:g} ms, TCU {theirs.cycle_time_ms or 0:g} ms"
                )


def check_tcu_fields(
    messages: Iterable[tuple[str, str, MessageCodec, Sequence[tuple[str, str]]]],
    enums: Iterable[tuple[str, str, str]],
    tcu_path: Path,
) -> None:
    """Refuse a TCU map whose physical fields sit on signals that cannot carry them, as the
    bench map's quantities are checked (their range; a TCU map has no unit: to override a DBC's
    spelling with, so units are the bench map's to check): the TCU knows no plant, so the check
    is made here, where a run binds both maps.  ``messages``: (direction, bus, codec, (signal,
    field) pairs) of the TCU map, direction ``receive`` (its inputs: the bench's sensors) or
    ``send`` (its outputs: the plant's inputs); ``enums``: (bus, message, signal) bound by
    value-table name (their range is the table)."""
    by_name = set(enums)
    for direction, bus, codec, pairs in messages:
        for signal, name in pairs:
            q = quantity(name, sensor=direction == "receive")
            if q is None or (bus, codec.name, signal) in by_name:
                continue
            sig = codec.cantools_message.get_signal_by_name(signal)
            where = f"{tcu_path}: buses.{bus}.{direction}.{codec.name}.{signal}"
            lay = codec.layouts[signal]
            ends = (lay.raw_lo * lay.scale + lay.offset, lay.raw_hi * lay.scale + lay.offset)
            lo = max(min(ends), sig.minimum if sig.minimum is not None else -math.inf)
            hi = min(max(ends), sig.maximum if sig.maximum is not None else math.inf)
            tol = abs(lay.scale) + 1e-9
            if not lay.is_float and (q.minimum < lo - tol or q.maximum > hi + tol):
                raise MapError(
                    f"{where}: signal {codec.name}.{signal} range [{lo:g}, {hi:g}] cannot hold "
                    f"{name} (needs [{q.minimum:g}, {q.maximum:g}] {q.unit})"
                )


# ------------------------------------------------------------------ the library's names
@lru_cache(maxsize=1)
def _default_map() -> SignalMap:
    return _load(default_map_path(), lambda text: None)


def _quantities(bus: BusMap) -> dict[str, tuple[str, dict[str, str]]]:
    """Message -> (direction, {quantity: signal}) of one bus of a map."""
    out: dict[str, tuple[str, dict[str, str]]] = {}
    for sm in bus.send:
        out[sm.codec.name] = ("send", {q: s for s, q in sm.signals})
    for rm in bus.receive:
        out[rm.codec.name] = (
            "receive",
            {(s.input or f"observe:{s.observe}"): s.signal for s in rm.signals},
        )
    return out


def _with_aliases(smap: SignalMap) -> SignalMap:
    """``smap`` with the default map's message and signal names resolved to its own."""
    reference = _default_map()
    aliases: dict[tuple[str, str], str] = {}
    signal_aliases: dict[tuple[str, str, str], str] = {}
    targets: dict[tuple[str, str, str], tuple[str, str]] = {}
    buses: dict[str, BusMap] = {}
    for bus_name, bus in smap.buses.items():
        mine = _quantities(bus)
        ref_bus = reference.buses.get(bus_name)
        theirs = _quantities(ref_bus) if ref_bus is not None else {}
        names: dict[str, list[str]] = {}
        for ref_name, (direction, ref_q) in theirs.items():
            if ref_name in mine:
                continue
            for q, ref_signal in ref_q.items():
                for name, (d, carried) in mine.items():
                    if d == direction and q in carried:
                        targets[(bus_name, ref_name, ref_signal)] = (name, carried[q])
                        break
            best = max(
                (
                    (len(set(ref_q) & set(q)), -len(q), name)
                    for name, (d, q) in mine.items()
                    if d == direction
                ),
                default=(0, 0, ""),
            )
            if best[0] == 0:
                continue
            target = best[2]
            aliases[(bus_name, ref_name)] = target
            names.setdefault(target, []).append(ref_name)
            for q, ref_signal in ref_q.items():
                if q in mine[target][1]:
                    signal_aliases[(bus_name, target, ref_signal)] = mine[target][1][q]
        buses[bus_name] = BusMap(
            name=bus.name,
            db=bus.db,
            send=tuple(
                SendMessage(sm.codec, sm.signals, sm.enums, tuple(names.get(sm.codec.name, ())))
                for sm in bus.send
            ),
            receive=tuple(
                ReceiveMessage(
                    rm.codec, rm.on_invalid, rm.signals, tuple(names.get(rm.codec.name, ()))
                )
                for rm in bus.receive
            ),
        )
    return SignalMap(
        path=smap.path,
        e2e=smap.e2e,
        buses=buses,
        warnings=smap.warnings,
        diagnostics=smap.diagnostics,
        _aliases=aliases,
        _signal_aliases=signal_aliases,
        _targets=targets,
    )
