"""The TCU map file: its schema, and the reading of it into a :class:`TcuMapSpec`.

A TCU map binds the reference controller's inputs and outputs (:mod:`hil.tcu.values`) to DBC
signals on the two buses (``hil/tcu/default_tcu_map.yaml``).  Its keys are declared once below
(the documentation's key reference is generated from them); :func:`read_tcu_map` checks a file
against them and returns a frozen :class:`TcuMapSpec` that remembers where each entry was
written, so :func:`hil.tcu.signals.bind_tcu_map` names the line when an entry does not fit the
DBC.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hil.can.codec import MessageSettings
from hil.can.e2e import E2EConfig
from hil.config.blocks import (
    CYCLE_MS,
    DIAGNOSTICS,
    E2E_BLOCK,
    E2E_DEFAULT_BLOCK,
    FD_KEYS,
    FD_RULE,
    BusFrameSettings,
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
    ListOf,
    MapOf,
    Rule,
    Section,
    Table,
    Text,
    Where,
    errors_as,
)
from hil.config.signal_map import EXTENDS, VALUES, long_form
from hil.errors import MapError
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing

__all__ = ["BUS_NAMES", "DEFAULT_TCU_MAP", "TCU_MAP", "TcuMapSpec", "read_tcu_map"]

DEFAULT_TCU_MAP = Path(__file__).resolve().parents[1] / "tcu" / "default_tcu_map.yaml"
BUS_NAMES = ("vehicle", "plant")


def _input_groups() -> tuple[str, ...]:
    """The controller's input groups (hil.tcu.values, read when a map is: hil.tcu imports
    this module, so it is not imported here)."""
    from hil.tcu.values import INPUT_GROUPS

    return tuple(INPUT_GROUPS)


TCU_SIGNAL = Table(
    "tcu map signal",
    (
        Key("field", Text("a controller field"), "the controller input or output", required=True),
        Key("values", VALUES, "the controller's state names paired with the DBC's value names"),
    ),
    "A signal in full (the short form `SIGNAL: field` says only `field`).",
)
_SIGNALS = MapOf(Either((Text("a controller field"), TCU_SIGNAL)), name="SIGNAL")
TCU_LONG = Table(
    "tcu map message",
    (
        Key("signals", _SIGNALS, "the message's signals", required=True),
        CYCLE_MS,
        Key("e2e", E2E_BLOCK, "this message's E2E settings (over the bus's)"),
    ),
    "A message in the long form (the short form maps its signals directly).",
)
_MESSAGE = Either((TCU_LONG, _SIGNALS), pick=long_form)
TCU_MESSAGE_SETTINGS = Table(
    "tcu map message settings",
    (CYCLE_MS, Key("e2e", E2E_BLOCK, "this message's E2E settings (over the bus's)")),
)
TCU_BUS = Table(
    "tcu map bus",
    (
        Key(
            "receive",
            MapOf(_MESSAGE, name="MESSAGE"),
            "frames the TCU reads: `SIGNAL: input_field` (supervised: timeout, counter, CRC)",
            nullable=True,
        ),
        Key(
            "send",
            MapOf(_MESSAGE, name="MESSAGE"),
            "frames the TCU sends at their cycle time: `SIGNAL: output_field`",
            nullable=True,
        ),
        Key("e2e", E2E_DEFAULT_BLOCK, "E2E settings of the bus (over the map's)", nullable=True),
        Key(
            "messages",
            MapOf(TCU_MESSAGE_SETTINGS, name="MESSAGE"),
            "settings of messages",
            nullable=True,
        ),
        Key(
            "dbc",
            Text("a DBC file"),
            "the bus's database, for `hil tcu` without `--*-dbc` (a bench run gives the TCU "
            "the bench map's): a path relative to the map, or `builtin:NAME`",
        ),
        *FD_KEYS,
    ),
    rules=(FD_RULE,),
)


def _both_buses(s: Section) -> tuple[str | None, str] | None:
    for bus in BUS_NAMES:
        if bus not in s["buses"]:
            return "buses", f"bus {bus!r} missing (the TCU needs {', '.join(BUS_NAMES)})"
    return None


TCU_MAP = Table(
    "TCU map",
    (
        Key("version", Choice((1,)), "the format's version", default=1),
        EXTENDS,
        Key(
            "e2e",
            E2E_DEFAULT_BLOCK,
            "how protected messages are recognised (as in the bench's map)",
            nullable=True,
        ),
        Key(
            "buses",
            MapOf(TCU_BUS, name="BUS", names=BUS_NAMES),
            "the two buses, `vehicle` and `plant`",
            required=True,
        ),
        Key(
            "input_groups",
            MapOf(ListOf(Text("a received message")), name="GROUP", names=_input_groups),
            "which received messages a group's validity depends on (default: the messages "
            "that carry the group's fields)",
            nullable=True,
        ),
        Key(
            "diagnostics",
            DIAGNOSTICS,
            "where the TCU serves UDS (`none`: no UDS); default: bus vehicle, request 0x7E1, "
            "response 0x7E9, functional 0x7DF, frames padded to 8 bytes",
        ),
    ),
    "The reference TCU's signal map: which DBC signal carries each controller input and output.",
    rules=(Rule("Both buses, `vehicle` and `plant`, are given.", _both_buses),),
)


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
    places: Mapping[tuple[str, ...], Where] = field(default_factory=dict, compare=False)
    """Where entries were written: (bus,), (bus, kind, message), (bus, kind, message, signal),
    ``("buses",)``; what :meth:`where` looks up for an error."""

    def database_settings(self, bus: str) -> dict[str, MessageSettings]:
        """Every message the map uses on ``bus`` with its settings (for BusDatabase.load)."""
        e2e = self.bus_e2e.get(bus, self.e2e)
        out = {m: MessageSettings(e2e=e2e) for m in (*self.receive[bus], *self.send[bus])}
        out.update(self.settings.get(bus, {}))
        return out

    def where(self, *key: str) -> Where:
        """Where the entry ``key`` was written (the map's first line if it was not)."""
        found = self.places.get(key)
        if found is not None:
            return found
        path = ".".join(("buses", *key)) if key and key != ("buses",) else "buses"
        return Where(str(self.path), 1, path)


def read_tcu_map(path: Path | str | None = None) -> TcuMapSpec:
    """Parse a TCU map (the shipped default when ``path`` is None), checked against
    :data:`TCU_MAP`; one :class:`MapError` line on any problem."""
    path = Path(path) if path is not None else DEFAULT_TCU_MAP
    root = read_map(path, MapError, "TCU map")
    with errors_as(MapError):
        top = TCU_MAP.read(root)
        return _spec(path, top)


def _spec(path: Path, top: Section) -> TcuMapSpec:
    diagnostics: UdsAddressing | None = DEFAULT_ADDRESSING
    if top.given("diagnostics"):
        diagnostics = read_addressing(top.at("diagnostics"))
        if diagnostics is not None and diagnostics.bus not in BUS_NAMES:
            top.where("diagnostics").fail(
                f"bus {diagnostics.bus!r} is not one of {', '.join(BUS_NAMES)}"
            )
    e2e = E2EConfig().merged(e2e_overrides(top["e2e"])).as_default()
    places: dict[tuple[str, ...], Where] = {("buses",): top.where("buses")}
    out: dict[str, Any] = {
        "receive": {},
        "send": {},
        "bus_e2e": {},
        "settings": {},
        "values": {},
        "dbc_paths": {},
        "frames": {},
    }
    buses: Section = top["buses"]
    for bus, section in buses.items():
        places[(bus,)] = buses.where(bus)
        _bus(bus, section, e2e, out, places)
    groups: dict[str, tuple[str, ...]] = {}
    if top["input_groups"] is not None:
        table: Section = top["input_groups"]
        for group, names in table.items():
            for i, name in enumerate(names):
                if not any(name in out["receive"][b] for b in out["receive"]):
                    table.at(group).value[i].fail(  # type: ignore[index]
                        f"{name!r} is not a message the TCU map receives"
                    )
            groups[group] = tuple(names)
    return TcuMapSpec(
        path=path, e2e=e2e, input_groups=groups, diagnostics=diagnostics, places=places, **out
    )


def _bus(
    bus: str,
    section: Section,
    top_e2e: E2EConfig,
    out: dict[str, Any],
    places: dict[tuple[str, ...], Where],
) -> None:
    this_e2e = top_e2e.merged(e2e_overrides(section["e2e"]))
    out["bus_e2e"][bus] = this_e2e
    out["frames"][bus] = frame_settings(section)
    if section["dbc"] is not None:
        out["dbc_paths"][bus] = relative_file(section.at("dbc"))
    entries: list[tuple[str, Where, float | None, Any, bool]] = []
    for message, value in (section["messages"] or {}).items():
        entries.append(_entry(message, section["messages"].where(message), value))
    for kind in ("receive", "send"):
        table: dict[str, dict[str, str]] = {}
        out[kind][bus] = table
        messages: Section | None = section[kind]
        for message, value in (messages or {}).items():
            assert messages is not None
            places[(bus, kind, message)] = messages.where(message)
            if "cycle_ms" in value:  # the long form
                entries.append(_entry(message, messages.where(message), value))
                value = value["signals"]
            signals: dict[str, str] = {}
            for signal, spec in value.items():
                places[(bus, kind, message, signal)] = value.where(signal)
                if isinstance(spec, Section):
                    if spec["values"] is not None:
                        out["values"][(bus, message, signal)] = dict(spec["values"])
                    spec = spec["field"]
                signals[signal] = spec
            table[message] = signals
    settings = merge_settings(entries, this_e2e)
    out["settings"][bus] = {
        m: MessageSettings(cycle_ms=s.cycle_ms, e2e=s.e2e) for m, s in settings.items()
    }
    for message, setting in settings.items():
        places.setdefault((bus, "settings", message), setting.at)


def _entry(message: str, where: Where, value: Section) -> tuple[str, Where, Any, Any, bool]:
    has_e2e = value.given("e2e") and value.at("e2e").value is not None
    return (message, where, value["cycle_ms"], value["e2e"], has_e2e)
