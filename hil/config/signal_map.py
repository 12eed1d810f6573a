"""The bench's signal map file: its schema, and the reading of it into a :class:`SignalMapSpec`.

The schema below is the one place the map's keys are declared (the key reference of the
documentation is generated from it); :func:`read_signal_map` checks a file against it and
returns frozen dataclasses that remember where each entry was written, so that
:mod:`hil.signal_map`, which checks the entries against the DBCs, names the line too.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hil.can.e2e import E2EConfig
from hil.config.blocks import (
    CYCLE_MS,
    DIAGNOSTICS,
    E2E_BLOCK,
    E2E_DEFAULT_BLOCK,
    FD_KEYS,
    FD_RULE,
    BusFrameSettings,
    MessageSetting,
    e2e_overrides,
    frame_settings,
    merge_settings,
    read_addressing,
)
from hil.config.map_file import read_map, relative_file
from hil.config.schema import (
    Choice,
    Either,
    Key,
    Label,
    ListOf,
    MapOf,
    Number,
    Rule,
    Section,
    Table,
    Text,
    Where,
    errors_as,
)
from hil.errors import MapError
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing
from hil.yaml_source import Node

__all__ = [
    "SIGNAL_MAP",
    "MapBus",
    "MapMessage",
    "MapSignal",
    "SignalMapSpec",
    "read_signal_map",
]

VALUES = MapOf(Label("a DBC value-table name"), name="STATE")
_VALUES_DOC = (
    "the bench's state names paired with the DBC's value-table names where the "
    "DBC spells them its own way (`{S: D}`: S goes out as D)"
)
_UNIT_DOC = "the signal's unit where the DBC spells it its own way (or gives none)"
EXTENDS = Key(
    "extends",
    Text("a map file"),
    "another map to start from (a path relative to "
    "this file, or `builtin:NAME`): buses listed here replace the base's whole",
)


def _one_thing(s: Section) -> tuple[str | None, str] | None:
    if s["quantity"] is not None and (s["constant"] is not None or s["inverted_of"] is not None):
        return None, "a signal carries a quantity, a constant or an inverted copy, not two of them"
    if s["quantity"] is None and s["constant"] is None and s["inverted_of"] is None:
        return None, "must name a sensor quantity (quantity:), a constant or inverted_of"
    return None


SEND_SIGNAL = Table(
    "send signal",
    (
        Key("quantity", Text("a sensor quantity"), "the plant's sensor quantity it carries"),
        Key("unit", Text("a unit"), _UNIT_DOC),
        Key("values", VALUES, _VALUES_DOC),
        Key(
            "constant",
            Either((Number(), Text("a value-table name"))),
            "a fixed value sent in every frame (physical, or a value-table name)",
        ),
        Key(
            "inverted_of",
            Text("a signal of the message"),
            "sent as the bitwise inverse of that signal of the same message",
        ),
    ),
    "A sent signal in full (the short form `SIGNAL: quantity` says only `quantity`).",
    rules=(
        Rule(
            "A signal carries one of: a quantity, a constant (and/or) an inverted copy.", _one_thing
        ),
    ),
)
_SEND_SIGNALS = MapOf(Either((Text("a sensor quantity"), SEND_SIGNAL)), name="SIGNAL", min_items=1)
SEND_LONG = Table(
    "send message",
    (
        Key("signals", _SEND_SIGNALS, "the message's signals", required=True),
        CYCLE_MS,
        Key("e2e", E2E_BLOCK, "this message's E2E settings (over the bus's)"),
    ),
    "A sent message in the long form (the short form maps its signals directly).",
)
_LONG_KEYS = ("signals", "cycle_ms", "e2e")


def long_form(node: Node) -> int:
    """Which form a message entry is written in (the ``pick`` of its :class:`Either`): 0 the
    long form (``signals:`` beside ``cycle_ms``/``e2e``), 1 the short ``{SIGNAL: ...}``; a
    message may have a signal of any name, so the shape alone cannot tell them apart."""
    value = node.value
    return 0 if isinstance(value, dict) and any(k in value for k in _LONG_KEYS) else 1


SEND_MESSAGE = Either((SEND_LONG, _SEND_SIGNALS), pick=long_form)


def _input_or_observe(s: Section) -> tuple[str | None, str] | None:
    if (s["input"] is None) == (s["observe"] is None):
        return None, "needs exactly one of 'input' (actuate the plant) or 'observe' (record)"
    if s["observe"] is not None and s.given("safe"):
        return "safe", "an observed signal actuates nothing: a safe value belongs to an input"
    return None


RECEIVE_SIGNAL = Table(
    "receive signal",
    (
        Key("input", Text("a plant input quantity"), "the plant input it actuates"),
        Key(
            "observe",
            Text("a name", identifier=True),
            "recorded under this name for checks, not actuated",
        ),
        Key(
            "safe",
            Either((Number(), Text("a sensor quantity"))),
            "applied while the message is invalid (a number, or a sensor quantity whose "
            "present value holds)",
        ),
        Key("unit", Text("a unit"), _UNIT_DOC),
        Key("values", VALUES, _VALUES_DOC),
    ),
    rules=(Rule("Exactly one of `input` and `observe`.", _input_or_observe),),
)


def _safe_values(s: Section) -> tuple[Node | None, str] | None:
    if s["on_invalid"] != "safe":
        return None
    for name, sig in s["signals"].items():
        if sig["input"] is not None and sig["safe"] is None:
            return s["signals"].at(name), "on_invalid is 'safe' but the signal has no 'safe' value"
    return None


RECEIVE_MESSAGE = Table(
    "receive message",
    (
        Key(
            "on_invalid",
            Choice(("safe", "hold")),
            "while the message is invalid (timeout, counter, CRC, DLC): `safe` applies each "
            "signal's safe value, `hold` keeps the last valid one",
            default="hold",
        ),
        Key(
            "signals",
            MapOf(RECEIVE_SIGNAL, name="SIGNAL", min_items=1),
            "the message's signals",
            required=True,
        ),
        CYCLE_MS,
        Key("e2e", E2E_BLOCK, "this message's E2E settings (over the bus's)"),
    ),
    rules=(Rule("With `on_invalid: safe` every input signal has a `safe` value.", _safe_values),),
)
MESSAGE_SETTINGS = Table(
    "message",
    (CYCLE_MS, Key("e2e", E2E_BLOCK, "this message's E2E settings (over the bus's)")),
    "What the map says about a message beyond the DBC, sent or received or neither.",
)
BUS = Table(
    "bus",
    (
        Key(
            "dbc",
            Text("a DBC file"),
            "the bus's database (DBC, ARXML, KCD, SYM): a path "
            "relative to the map, or `builtin:NAME`",
            required=True,
        ),
        *FD_KEYS,
        Key("e2e", E2E_DEFAULT_BLOCK, "E2E settings of the bus (over the map's)", nullable=True),
        Key(
            "messages",
            MapOf(MESSAGE_SETTINGS, name="MESSAGE"),
            "settings of messages",
            nullable=True,
        ),
        Key(
            "send",
            MapOf(SEND_MESSAGE, name="MESSAGE"),
            "the messages the bench transmits: `SIGNAL: sensor_quantity` each",
            nullable=True,
        ),
        Key(
            "receive",
            MapOf(RECEIVE_MESSAGE, name="MESSAGE"),
            "the messages the bench receives from the TCU",
            nullable=True,
        ),
    ),
    rules=(FD_RULE,),
)


def _some_send(s: Section) -> tuple[str | None, str] | None:
    if not any(bus["send"] for bus in s["buses"].values()):
        return "buses", "no bus has a 'send' section: the bench would publish no sensor frames"
    return None


SIGNAL_MAP = Table(
    "signal map",
    (
        Key("version", Choice((1,)), "the format's version", default=1),
        EXTENDS,
        Key(
            "e2e",
            E2E_DEFAULT_BLOCK,
            "the default E2E settings (a database's own win)",
            nullable=True,
        ),
        Key("buses", MapOf(BUS, name="BUS", min_items=1), "the buses, by name", required=True),
        Key(
            "reserved_names",
            ListOf(Text("a value-table name")),
            "value-table names that are not states (default: Init, Error, SNA...)",
        ),
        Key(
            "diagnostics",
            DIAGNOSTICS,
            "where the TCU's UDS server is (`none`: no "
            "diagnostics); default: the contract's addressing on the vehicle bus",
        ),
    ),
    "The bench's signal map: which DBC signal carries which plant quantity, per bus.",
    rules=(Rule("At least one bus has a `send:` section.", _some_send),),
)


@dataclass(frozen=True)
class MapSignal:
    """One signal entry of a map: what it carries and where it was written."""

    name: str
    at: Where
    carries: str | None = None
    """A send signal's sensor quantity, a receive signal's plant input (a TCU map: the field)."""
    observe: str | None = None
    unit: str | None = None
    values: Mapping[str, str] | None = None
    constant: float | str | None = None
    inverted_of: str | None = None
    safe: float | str | None = None
    places: Mapping[str, Where] = field(default_factory=dict, compare=False, repr=False)
    """Where each key of the entry was written."""

    def where(self, key: str) -> Where:
        """Where this signal's ``key`` is (the signal's own line when it is not written)."""
        return self.places.get(key, self.at.below(key))


@dataclass(frozen=True)
class MapMessage:
    name: str
    at: Where
    signals: tuple[MapSignal, ...]
    on_invalid: str = "hold"


@dataclass(frozen=True)
class MapBus:
    name: str
    at: Where
    dbc: Path
    dbc_at: Where
    frames: BusFrameSettings
    e2e: E2EConfig
    settings: Mapping[str, MessageSetting]
    send: tuple[MapMessage, ...]
    receive: tuple[MapMessage, ...]


@dataclass(frozen=True)
class SignalMapSpec:
    """A signal map file, checked against its schema (not yet against the DBCs)."""

    path: Path
    e2e: E2EConfig
    buses: tuple[MapBus, ...]
    reserved_names: tuple[str, ...] | None
    diagnostics: UdsAddressing | None
    diagnostics_at: Where | None
    """Where ``diagnostics:`` was written (None: not given, the default applies)."""


def read_signal_map(path: Path) -> SignalMapSpec:
    """The signal map at ``path`` (with its ``extends:``), checked against :data:`SIGNAL_MAP`;
    one :class:`MapError` line on any problem."""
    root = read_map(path, MapError, "signal map")
    with errors_as(MapError):
        top = SIGNAL_MAP.read(root)
        e2e = E2EConfig().merged(e2e_overrides(top["e2e"])).as_default()
        buses = tuple(_bus(name, bus, e2e) for name, bus in top["buses"].items())
        diagnostics: UdsAddressing | None = DEFAULT_ADDRESSING
        if top.given("diagnostics"):
            diagnostics = read_addressing(top.at("diagnostics"))
    return SignalMapSpec(
        path=Path(path),
        e2e=e2e,
        buses=buses,
        reserved_names=top["reserved_names"],
        diagnostics=diagnostics,
        diagnostics_at=top.where("diagnostics") if top.given("diagnostics") else None,
    )


def _bus(name: str, bus: Section, top_e2e: E2EConfig) -> MapBus:
    bus_e2e = top_e2e.merged(e2e_overrides(bus["e2e"]))
    send: Section | None = bus["send"]
    receive: Section | None = bus["receive"]
    entries: list[tuple[str, Where, float | None, Any, bool]] = []
    for section in (bus["messages"], send, receive):
        if section is None:
            continue
        for message, value in section.items():
            where = section.where(message)
            if isinstance(value, Section) and "cycle_ms" in value:  # a long form
                has_e2e = value.given("e2e") and value.at("e2e").value is not None
                entries.append((message, where, value["cycle_ms"], value["e2e"], has_e2e))
            else:
                entries.append((message, where, None, None, False))
    return MapBus(
        name=name,
        at=Where.of(bus.node),
        dbc=relative_file(bus.at("dbc")),
        dbc_at=bus.where("dbc"),
        frames=frame_settings(bus),
        e2e=bus_e2e,
        settings=merge_settings(entries, bus_e2e),
        send=tuple(_message(m, send.where(m), v, "hold") for m, v in send.items())
        if send is not None
        else (),
        receive=tuple(_message(m, receive.where(m), v, v["on_invalid"]) for m, v in receive.items())
        if receive is not None
        else (),
    )


def _message(name: str, at: Where, value: Section, on_invalid: str) -> MapMessage:
    signals: Section = value["signals"] if "cycle_ms" in value else value
    return MapMessage(
        name=name,
        at=at,
        signals=tuple(_signal(s, signals.where(s), v) for s, v in signals.items()),
        on_invalid=on_invalid,
    )


def _signal(name: str, at: Where, value: Any) -> MapSignal:
    if isinstance(value, str):
        return MapSignal(name=name, at=at, carries=value)
    return MapSignal(
        name=name,
        at=at,
        carries=value.get("quantity", value.get("input")),
        observe=value.get("observe"),
        unit=value.get("unit"),
        values=dict(value["values"]) if value.get("values") is not None else None,
        constant=value.get("constant"),
        inverted_of=value.get("inverted_of"),
        safe=value.get("safe"),
        places={k: value.where(k) for k in value if value.given(k)},
    )
