"""The TCU signal map: which DBC signal carries each controller input and output.

The controller knows only physical quantities (:mod:`hil.tcu.values`); this map binds them to
``MESSAGE.SIGNAL`` names per bus, so a foreign DBC needs a new map and no code.  Loading happens
in two steps because the E2E settings are needed to compile the DBCs: :func:`read_tcu_map`
parses the YAML, :func:`bind_tcu_map` checks it against the compiled DBCs (messages and signals
exist, every input and output field is placed exactly once, no message both sent and received)
and resolves frame ids.  Errors are :class:`~hil.errors.MapError` lines naming the file.

Beyond the signal pairs a TCU map may say, like the bench's map: ``extends:`` another map,
``e2e:`` on top, per bus and per message, a bus ``messages:`` section with ``cycle_ms`` and
``e2e`` per message, the long form ``MESSAGE: {cycle_ms, e2e, signals: {SIGNAL: FIELD or
{field: FIELD, values: {STATE: DBC_NAME}}}}``, and ``input_groups: {GROUP: [MESSAGE, ...]}``: which
messages a group's validity depends on (default: the messages that carry the group's fields).
Fields in :data:`~hil.tcu.values.OPTIONAL_INPUTS` / ``OPTIONAL_OUTPUTS`` may be left out.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, NoReturn

from hil.can.codec import BusDatabase, MessageCodec, MessageSettings, e2e_name_problems
from hil.can.e2e import E2EConfig, parse_e2e_block
from hil.enums import ENUMS, EnumBindingError, bind_enum, enum_kind
from hil.errors import DbcError, MapError
from hil.map_files import FD_KEYS, BusFrameSettings, parse_fd_keys, read_map_tree
from hil.tcu.dtc import Dtc
from hil.tcu.values import (
    INPUT_GROUPS,
    OPTIONAL_INPUTS,
    OPTIONAL_OUTPUTS,
    OUTPUT_FIELDS,
    TcuInputs,
)
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing, parse_addressing

#: The keys a TCU map may hold on top and per bus (``extends:`` is read by hil.map_files first);
#: the documentation site's key index is generated from them (tools/docs_site.py).
TCU_MAP_TOP_KEYS = ("version", "e2e", "buses", "input_groups", "diagnostics")
TCU_MAP_BUS_KEYS = ("receive", "send", "e2e", "messages", "dbc", *FD_KEYS)

__all__ = [
    "BUS_NAMES",
    "DEFAULT_TCU_MAP",
    "MappedMessage",
    "TcuMapSpec",
    "TcuSignalMap",
    "bind_tcu_map",
    "read_tcu_map",
]

DEFAULT_TCU_MAP = Path(__file__).resolve().parent / "default_tcu_map.yaml"
BUS_NAMES = ("vehicle", "plant")

_INPUT_FIELDS = frozenset(f.name for f in fields(TcuInputs) if not f.name.endswith("_valid"))
_GROUP_OF_FIELD = {name: group for group, names in INPUT_GROUPS.items() for name in names}


@dataclass(frozen=True)
class TcuMapSpec:
    """The parsed YAML, not yet checked against a DBC."""

    path: Path
    e2e: E2EConfig
    receive: dict[str, dict[str, dict[str, str]]]
    """bus -> message -> {signal: input field}."""
    send: dict[str, dict[str, dict[str, str]]]
    """bus -> message -> {signal: output field}."""
    bus_e2e: dict[str, E2EConfig] = field(default_factory=dict)
    settings: dict[str, dict[str, MessageSettings]] = field(default_factory=dict)
    """bus -> message -> what the map says about it (cycle_ms, e2e)."""
    values: dict[tuple[str, str, str], dict[str, str]] = field(default_factory=dict)
    """(bus, message, signal) -> the map's ``values:`` (state name -> DBC value name)."""
    input_groups: dict[str, tuple[str, ...]] = field(default_factory=dict)
    frames: dict[str, BusFrameSettings] = field(default_factory=dict)
    """bus -> the map's ``fd:`` / ``data_bitrate:`` (absent: as the database says)."""
    dbc_paths: dict[str, Path] = field(default_factory=dict)
    """bus -> the DBC the map names (``dbc:``, used by ``hil tcu`` when no ``--*-dbc`` is given;
    in a bench run the TCU reads the bench map's DBCs)."""
    diagnostics: UdsAddressing | None = DEFAULT_ADDRESSING
    """Where the TCU serves UDS (``diagnostics:`` in the map; None: it serves none)."""

    def database_settings(self, bus: str) -> dict[str, MessageSettings]:
        """Every message the map uses on ``bus`` with its settings (for BusDatabase.load)."""
        e2e = self.bus_e2e.get(bus, self.e2e)
        out = {m: MessageSettings(e2e=e2e) for m in (*self.receive[bus], *self.send[bus])}
        out.update(self.settings.get(bus, {}))
        return out


@dataclass(frozen=True)
class MappedMessage:
    bus: str
    name: str
    frame_id: int
    signals: tuple[tuple[str, str], ...]
    """(DBC signal, controller field) pairs."""
    enums: tuple[tuple[str, Mapping[float, float]], ...] = ()
    """Enum signals: receive: DBC physical value -> controller code; send: code -> value."""


@dataclass(frozen=True)
class TcuSignalMap:
    path: Path
    receive: tuple[MappedMessage, ...]
    send: tuple[MappedMessage, ...]
    group_sources: dict[str, tuple[tuple[str, int], ...]]
    """Input group -> the (bus, frame key) pairs whose validity it depends on."""


def _fail(path: Path, problem: str) -> MapError:
    return MapError(f"{path}: {problem}")


def _mapping(value: Any, path: Path, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise _fail(path, f"{where}: expected a mapping, got {type(value).__name__}")
    return value


def read_tcu_map(path: Path | None = None) -> TcuMapSpec:
    """Parse a TCU map (the shipped default when ``path`` is None)."""
    path = Path(path) if path is not None else DEFAULT_TCU_MAP

    def fail(entry: str, problem: str) -> NoReturn:
        raise _fail(path, f"{entry}: {problem}")

    top = _mapping(read_map_tree(path, MapError, "TCU map"), path, "top level")
    unknown = sorted(set(top) - set(TCU_MAP_TOP_KEYS))
    if unknown:
        raise _fail(
            path,
            f"unknown key {unknown[0]!r} (expected version, extends, e2e, input_groups, buses, "
            "diagnostics)",
        )
    try:
        diagnostics = (
            parse_addressing(top["diagnostics"]) if "diagnostics" in top else DEFAULT_ADDRESSING
        )
    except ValueError as exc:
        raise _fail(path, f"diagnostics: {exc}") from None
    if diagnostics is not None and diagnostics.bus not in BUS_NAMES:
        raise _fail(
            path, f"diagnostics: bus {diagnostics.bus!r} is not one of {', '.join(BUS_NAMES)}"
        )
    if top.get("version", 1) != 1:
        raise _fail(path, f"version {top.get('version')!r} is not supported (expected 1)")
    e2e = (  # the top level is a default: a database's own E2E (an ARXML's) wins over it
        E2EConfig()
        .merged(parse_e2e_block(top.get("e2e", {}), "e2e", fail, message_level=False))
        .as_default()
    )
    buses = _mapping(top.get("buses"), path, "buses")
    receive: dict[str, dict[str, dict[str, str]]] = {}
    send: dict[str, dict[str, dict[str, str]]] = {}
    bus_e2e: dict[str, E2EConfig] = {}
    settings: dict[str, dict[str, MessageSettings]] = {}
    values: dict[tuple[str, str, str], dict[str, str]] = {}
    dbc_paths: dict[str, Path] = {}
    frames: dict[str, BusFrameSettings] = {}
    for bus in BUS_NAMES:
        if bus not in buses:
            raise _fail(path, f"buses: bus {bus!r} missing (the TCU needs {', '.join(BUS_NAMES)})")
    for bus, section in buses.items():
        if bus not in BUS_NAMES:
            raise _fail(path, f"buses: unknown bus {bus!r} (expected {', '.join(BUS_NAMES)})")
        section = _mapping(section, path, f"buses.{bus}")
        bad = sorted(set(section) - set(TCU_MAP_BUS_KEYS))
        if bad:
            raise _fail(
                path,
                f"buses.{bus}: unknown key {bad[0]!r} (expected dbc, fd, data_bitrate, receive, "
                "send, e2e, messages)",
            )
        frames[bus] = parse_fd_keys(section, f"buses.{bus}", fail)
        this_e2e = e2e.merged(
            parse_e2e_block(section.get("e2e"), f"buses.{bus}.e2e", fail, message_level=False)
        )
        bus_e2e[bus] = this_e2e
        if "dbc" in section:
            if not isinstance(section["dbc"], str) or not section["dbc"]:
                raise _fail(path, f"buses.{bus}.dbc: must name a DBC file (or builtin:NAME)")
            dbc_paths[bus] = Path(section["dbc"])  # made absolute by read_map_tree
        bus_settings: dict[str, MessageSettings] = {}
        origin: dict[str, str] = {}
        settings[bus] = bus_settings
        for message, mraw in _mapping(
            section.get("messages", {}), path, f"buses.{bus}.messages"
        ).items():
            where = f"buses.{bus}.messages.{message}"
            mraw = _mapping(mraw, path, where)
            bad = sorted(set(mraw) - {"cycle_ms", "e2e"})
            if bad:
                raise _fail(path, f"{where}: unknown key {bad[0]!r} (expected cycle_ms, e2e)")
            _add_settings(bus_settings, origin, str(message), where, mraw, this_e2e, fail)
        for kind, target in (("receive", receive), ("send", send)):
            messages = _mapping(section.get(kind, {}), path, f"buses.{bus}.{kind}")
            target[bus] = {}
            for message, signals in messages.items():
                where = f"buses.{bus}.{kind}.{message}"
                sigs = _mapping(signals, path, where)
                if "signals" in sigs or "cycle_ms" in sigs or "e2e" in sigs:
                    bad = sorted(set(sigs) - {"signals", "cycle_ms", "e2e"})
                    if bad:
                        raise _fail(
                            path,
                            f"{where}: unknown key {bad[0]!r} (expected signals, cycle_ms, e2e)",
                        )
                    _add_settings(bus_settings, origin, str(message), where, sigs, this_e2e, fail)
                    sigs = _mapping(sigs.get("signals"), path, f"{where}.signals")
                entry: dict[str, str] = {}
                for signal, spec in sigs.items():
                    if isinstance(spec, Mapping):
                        bad = sorted(set(spec) - {"field", "values"})
                        if bad:
                            raise _fail(
                                path,
                                f"{where}.{signal}: unknown key {bad[0]!r} "
                                "(expected field, values)",
                            )
                        named = spec.get("values")
                        if named is not None:
                            named = _mapping(named, path, f"{where}.{signal}.values")
                            values[(bus, str(message), str(signal))] = {
                                str(k): str(v) for k, v in named.items()
                            }
                        spec = spec.get("field")
                    if not isinstance(spec, str):
                        raise _fail(path, f"{where}.{signal}: expected a field name, got {spec!r}")
                    entry[str(signal)] = spec
                target[bus][str(message)] = entry
    groups: dict[str, tuple[str, ...]] = {}
    for group, names in _mapping(top.get("input_groups", {}), path, "input_groups").items():
        if group not in INPUT_GROUPS:
            raise _fail(
                path,
                f"input_groups.{group}: not an input group (groups: {', '.join(INPUT_GROUPS)})",
            )
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise _fail(path, f"input_groups.{group}: must be a list of received message names")
        for name in names:
            if not any(name in receive[b] for b in receive):
                raise _fail(
                    path, f"input_groups.{group}: {name!r} is not a message the TCU map receives"
                )
        groups[str(group)] = tuple(names)
    return TcuMapSpec(
        path=path,
        e2e=e2e,
        receive=receive,
        send=send,
        bus_e2e=bus_e2e,
        settings=settings,
        values=values,
        input_groups=groups,
        dbc_paths=dbc_paths,
        frames=frames,
        diagnostics=diagnostics,
    )


def _add_settings(
    target: dict[str, MessageSettings],
    origin: dict[str, str],
    message: str,
    where: str,
    raw: Mapping[str, Any],
    bus_e2e: E2EConfig,
    fail: Any,
) -> None:
    cycle = raw.get("cycle_ms")
    if cycle is not None and (
        isinstance(cycle, bool) or not isinstance(cycle, (int, float)) or not 0 < cycle <= 60000
    ):
        fail(f"{where}.cycle_ms", f"must be a number of milliseconds > 0, not {cycle!r}")
    e2e = (
        bus_e2e.merged(parse_e2e_block(raw["e2e"], f"{where}.e2e", fail, message_level=True))
        if "e2e" in raw
        else None
    )
    previous = target.get(message)
    if previous is not None:
        if e2e is not None and previous.e2e is not None:
            fail(
                where,
                f"a second E2E setting for message {message} (the first is at {origin[message]})",
            )
        if cycle is not None and previous.cycle_ms is not None:
            fail(
                where,
                f"a second cycle_ms for message {message} (the first is at {origin[message]})",
            )
        cycle = cycle if cycle is not None else previous.cycle_ms
        e2e = e2e if e2e is not None else previous.e2e
    origin.setdefault(message, where)
    target[message] = MessageSettings(
        cycle_ms=float(cycle) if cycle is not None else None, e2e=e2e or bus_e2e
    )


def load_tcu_databases(spec: TcuMapSpec, dbc_paths: Mapping[str, Path]) -> dict[str, BusDatabase]:
    """The TCU's DBCs compiled with what its map says about the messages it uses."""
    out: dict[str, BusDatabase] = {}
    for bus in BUS_NAMES:
        try:
            out[bus] = BusDatabase.load(
                Path(dbc_paths[bus]),
                e2e=spec.bus_e2e.get(bus, spec.e2e),
                messages=spec.database_settings(bus),
                fd=spec.frames.get(bus, BusFrameSettings()).fd,
                data_bitrate=spec.frames.get(bus, BusFrameSettings()).data_bitrate,
            )
        except DbcError as exc:
            raise _fail(spec.path, f"buses.{bus}: {exc}") from None
    return out


def _enum(
    spec: TcuMapSpec,
    path: Path,
    where: str,
    bus: str,
    codec: MessageCodec,
    signal: str,
    name: str,
    kind_of: str,
    db: BusDatabase,
) -> tuple[str, Mapping[float, float]] | None:
    kind = enum_kind(name)
    explicit = spec.values.get((bus, codec.name, signal))
    if kind is None:
        if explicit is not None:
            raise _fail(path, f"{where}.values: {name} is not an enumeration")
        return None
    sig = db.cantools_signal(codec.name, signal)
    try:
        table = bind_enum(kind, dict(sig.choices or {}), explicit)
    except EnumBindingError as exc:
        raise _fail(path, f"{where}: {db.path.name} {codec.name}.{signal}: {exc}") from None
    if table is None:
        return None
    lay = codec.layouts[signal]
    if kind_of == "receive":
        return signal, {raw * lay.scale + lay.offset: float(code) for code, raw in table.items()}
    return signal, {
        float(code): (table[code] * lay.scale + lay.offset if code in table else math.nan)
        for code in ENUMS[kind].values()
    }


def bind_tcu_map(spec: TcuMapSpec, dbs: Mapping[str, BusDatabase]) -> TcuSignalMap:
    """Check ``spec`` against the compiled DBCs (per bus) and resolve frame ids."""
    path = spec.path
    placed: dict[str, str] = {}
    receive: list[MappedMessage] = []
    send: list[MappedMessage] = []
    sources: dict[str, list[tuple[str, int]]] = {g: [] for g in INPUT_GROUPS}
    keys: dict[str, tuple[str, int]] = {}
    for kind, table, allowed, out in (
        ("receive", spec.receive, _INPUT_FIELDS, receive),
        ("send", spec.send, frozenset(OUTPUT_FIELDS), send),
    ):
        for bus, messages in table.items():
            db = dbs[bus]
            for message, signals in messages.items():
                where = f"buses.{bus}.{kind}.{message}"
                codec = _codec(db, message, path, where)
                given = spec.settings.get(bus, {}).get(message)
                inherited = spec.bus_e2e.get(bus, spec.e2e)
                if given is not None and given.e2e is not None:
                    for problem in e2e_name_problems(codec, given.e2e, inherited):
                        raise _fail(path, f"{where}.e2e: {db.path.name}: {problem}")
                if not codec.cycle_time_ms:
                    raise _fail(
                        path,
                        f"{where}: {db.path.name} gives no cycle time (GenMsgCycleTime) for "
                        f"message {message}; set cycle_ms for it in the map",
                    )
                pairs = []
                enums = []
                for signal, fld in signals.items():
                    if signal not in codec.signal_names:
                        raise _fail(
                            path,
                            f"{where}: {db.path.name} message {message} has no signal {signal!r}",
                        )
                    if fld not in allowed:
                        what = "controller input" if kind == "receive" else "controller output"
                        raise _fail(path, f"{where}.{signal}: {fld!r} is not a {what}")
                    if fld in placed:
                        raise _fail(
                            path,
                            f"{where}.{signal}: {fld!r} is already mapped at {placed[fld]}",
                        )
                    placed[fld] = f"{where}.{signal}"
                    pairs.append((signal, fld))
                    bound = _enum(
                        spec, path, f"{where}.{signal}", bus, codec, signal, fld, kind, db
                    )
                    if bound is not None:
                        enums.append(bound)
                    else:
                        _check_range(path, f"{where}.{signal}", db, codec, signal, fld)
                    if kind == "receive":
                        group_sources = sources[_GROUP_OF_FIELD[fld]]
                        if (bus, codec.key) not in group_sources:
                            group_sources.append((bus, codec.key))
                if kind == "receive":
                    keys[message] = (bus, codec.key)
                out.append(MappedMessage(bus, message, codec.key, tuple(pairs), tuple(enums)))
    for bus in BUS_NAMES:
        both = set(spec.receive.get(bus, {})) & set(spec.send.get(bus, {}))
        if both:
            raise _fail(path, f"buses.{bus}: message {sorted(both)[0]} is both received and sent")
    required = (_INPUT_FIELDS - OPTIONAL_INPUTS) | (set(OUTPUT_FIELDS) - OPTIONAL_OUTPUTS)
    missing = sorted(required - set(placed))
    if missing:
        raise _fail(path, f"controller field {missing[0]!r} is not mapped to any signal")
    for group, names in spec.input_groups.items():
        sources[group] = [keys[name] for name in names]
    return TcuSignalMap(
        path=path,
        receive=tuple(receive),
        send=tuple(send),
        group_sources={g: tuple(v) for g, v in sources.items()},
    )


def field_range(name: str) -> tuple[float, float] | None:
    """The values a controller status field takes, for the range check at bind time: an
    enumeration's codes (on a signal without a value table), a flag's 0/1, a DTC code's span
    and count.  None for a physical quantity: its range is the plant's, which the TCU does
    not know (the bench's map checks those signals against the plant's quantities)."""
    enum = enum_kind(name)
    if enum is not None:
        return 0.0, float(max(ENUMS[enum].values()))
    if name == "active_dtc":
        return 0.0, float(max(Dtc))
    if name == "dtc_count":
        return 0.0, float(len(Dtc))
    if name in ("shift_active", "limp_home"):
        return 0.0, 1.0
    return None


def _check_range(
    path: Path, where: str, db: BusDatabase, codec: MessageCodec, signal: str, name: str
) -> None:
    """A status field onto a signal too small for it is refused (a 16-bit DTC code on a 1-bit
    signal would saturate on every frame)."""
    span = field_range(name)
    if span is None:
        return
    lo, hi = span
    lay = codec.layouts[signal]
    ends = (lay.raw_lo * lay.scale + lay.offset, lay.raw_hi * lay.scale + lay.offset)
    if lay.is_float:
        return
    held_lo, held_hi = min(ends), max(ends)
    tol = abs(lay.scale) / 2 + 1e-9
    if lo < held_lo - tol or hi > held_hi + tol:
        raise _fail(
            path,
            f"{where}: {db.path.name} {codec.name}.{signal} holds [{held_lo:g}, {held_hi:g}] "
            f"({lay.length} bits), which cannot carry {name} (it takes [{lo:g}, {hi:g}])",
        )


def _codec(db: BusDatabase, message: str, path: Path, where: str) -> MessageCodec:
    for codec in db.codecs.values():
        if codec.name == message:
            return codec
    raise _fail(path, f"{where}: {db.path.name} has no message {message!r}")
