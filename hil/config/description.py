"""The TCU description file (``docs/tcu-description.md``): its schema.

Every key of a description is declared here once; :mod:`hil.description.loader` reads a file
against :data:`DESCRIPTION` and builds the frozen :class:`~hil.description.model.TcuDescription`
from the checked sections (merging what a PDX says: only it knows odxtools), and the
documentation's key reference is generated from the same tables.  The library's vocabularies
(fault classes, DID names, ...) live in :mod:`hil.description`, which imports this module, so
they are looked up when a file is read, not imported here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from hil.config.schema import (
    Choice,
    Either,
    Flag,
    Integer,
    Key,
    Kind,
    ListOf,
    MapOf,
    Null,
    Number,
    Rule,
    Section,
    Table,
    Text,
)
from hil.yaml_source import Node, closest

__all__ = ["DESCRIPTION", "FIELD_TYPES", "INTEGER_TYPES", "MAX_MS"]

MAX_MS = 600_000.0
INTEGER_TYPES = ("uint8", "uint16", "uint32", "int8", "int16", "int32")
"""The integer field types (hil.description.codec.INTEGER_FORMATS: the same names)."""
FIELD_TYPES = (*INTEGER_TYPES, "ascii", "bits")


def _vocabulary(name: str) -> Callable[[], Mapping[str, str]]:
    def table() -> Mapping[str, str]:
        from hil.description import vocabulary

        table: Mapping[str, str] = getattr(vocabulary, name)
        return table

    return table


def _service_names() -> tuple[str, ...]:
    from hil.description.model import SERVICE_NAMES

    return tuple(SERVICE_NAMES.values())


@dataclass(frozen=True)
class _Name(Kind):
    """A name of one of the library's vocabularies (``docs/tcu-description.md`` lists them)."""

    table: Callable[[], Mapping[str, str]]
    what: str

    def read(self, node: Node) -> str:
        names = self.table()
        value = node.value
        if isinstance(value, str) and value in names:
            return value
        hint = closest(str(value), list(names)) if isinstance(value, str) else None
        suggestion = f" (did you mean {hint!r}?)" if hint else ""
        shown = repr(value) if isinstance(value, str) else str(value)
        node.fail(f"{shown} is not {self.what}{suggestion}; see docs/tcu-description.md")

    def describe(self) -> str:
        return f"{self.what} (docs/tcu-description.md's vocabulary)"


@dataclass(frozen=True)
class _Confirmation(Kind):
    def read(self, node: Node) -> str:
        value = node.value
        if value == "immediate":
            return "immediate"
        if isinstance(value, str) and value.startswith("cycles:"):
            count = value.partition(":")[2]
            if count.isdigit() and 1 <= int(count) <= 255:
                return f"cycles:{int(count)}"
        node.fail(f"{value!r} is not 'immediate' or 'cycles:N' (N from 1 to 255)")

    def describe(self) -> str:
        return "`immediate` or `cycles:N` (N from 1 to 255)"


def _names(table: str, what: str) -> Kind:
    return ListOf(_Name(_vocabulary(table), what), min_items=0, unique=str)


_MS = Either((Null(), Number(minimum=0, maximum=MAX_MS, unit="ms")))
DTC_BEHAVIOUR = (
    Key(
        "debounce_ms",
        _MS,
        "how long the fault must be present before testFailed (null: not declared)",
    ),
    Key("confirmation", _Confirmation(), "when a pending DTC is confirmed", default="immediate"),
    Key(
        "heal_ms",
        _MS,
        "how long the fault must be gone before testFailed clears (null: not declared)",
    ),
    Key(
        "latched",
        Flag(),
        "testFailed stays set until the operation cycle ends (ignition off)",
        default=False,
    ),
    Key("warning_lamp", Flag(), "warningIndicatorRequested (bit 7) while failed", default=False),
)
BEHAVIOUR = Table("dtc behaviour", DTC_BEHAVIOUR, "The defaults of every DTC's behaviour.")


def _number_or_odx(s: Section) -> tuple[str | None, str] | None:
    if s.given("number") and s.given("odx"):
        return "odx", "give either number or odx, not both"
    if not s.given("number") and not s.given("odx"):
        return None, "missing required key 'number'"
    return None


DTC = Table(
    "dtc",
    (
        Key("number", Integer(0x000001, 0xFFFFFE), "the 3-byte DTC number"),
        Key("odx", Text("a DTC short name"), "the DTC by its short name in the PDX"),
        Key(
            "class",
            _Name(_vocabulary("FAULT_CLASSES"), "a fault class"),
            "the library's fault class the DTC stands for",
            required=True,
        ),
        Key("name", Text(), "the DTC's text"),
        Key(
            "status_code",
            Either((Null(), Integer(1, 0xFFFFFFFF))),
            "the value the `active_dtc` status field shows while this DTC is the newest active one",
        ),
        *DTC_BEHAVIOUR,
    ),
    rules=(Rule("`number` or `odx`, not both.", _number_or_odx),),
)

_FIELD_HEAD = (
    Key("name", Text(), "the field's name", required=True),
    Key("type", Choice(FIELD_TYPES), "the field's encoding", required=True),
)


def _scale_not_zero(s: Section) -> tuple[str | None, str] | None:
    if s["scale"] == 0.0:
        return "scale", "must not be 0"
    return None


_NUMERIC = (
    Key("scale", Number(), "physical = raw * scale + offset", default=1.0),
    Key("offset", Number(), "physical = raw * scale + offset", default=0.0),
    Key("unit", Text(), "the physical unit"),
    Key("min", Number(), "the smallest physical value (within the type's range)"),
    Key("max", Number(), "the largest physical value (within the type's range)"),
)
FIELD_NUMERIC = Table(
    "did field (integer)",
    (*_FIELD_HEAD, *_NUMERIC),
    rules=(Rule("`scale` is not 0.", _scale_not_zero),),
)
FIELD_BITS = Table(
    "did field (bits)",
    (
        *_FIELD_HEAD,
        Key("bits", Integer(1, 32), "the field's width in bits", required=True),
        *_NUMERIC,
    ),
    rules=(Rule("`scale` is not 0.", _scale_not_zero),),
)
FIELD_ASCII = Table(
    "did field (ascii)",
    (*_FIELD_HEAD, Key("length", Integer(1, 255), "the text's length in bytes", required=True)),
)


def _field_kind(node: Node) -> int:
    kind = node.value.get("type") if isinstance(node.value, dict) else None
    value = kind.value if kind is not None else None
    return 2 if value == "ascii" else 1 if value == "bits" else 0


FIELD = Either((FIELD_NUMERIC, FIELD_BITS, FIELD_ASCII), pick=_field_kind)
DID = Table(
    "did",
    (
        Key("name", Text(), "a DID name of the library (or, with `role`, any name)", required=True),
        Key("role", _Name(_vocabulary("DID_ROLES"), "a DID role"), "what the DID is for"),
        Key("did", Integer(0, 0xFFFF), "the 2-byte DID number"),
        Key("odx", Text("a DID short name"), "the DID by its short name in the PDX"),
        Key("writable", Flag(), "WriteDataByIdentifier writes it"),
        Key(
            "write_sessions",
            ListOf(Integer(1, 0x7F), min_items=0),
            "the sessions it may be written in",
        ),
        Key("fields", ListOf(FIELD), "the DID's layout, field by field"),
    ),
)
SNAPSHOT = Table(
    "snapshot record",
    (
        Key("record", Integer(0x01, 0xFE), "the snapshot record number", required=True),
        Key(
            "dids",
            ListOf(Either((Text("a DID name"), Integer(0, 0xFFFF))), min_items=0),
            "the DIDs the record holds (by name or number)",
            required=True,
        ),
    ),
)
TIMING = Table(
    "timing",
    (
        Key("p2_ms", Number(1.0, 10_000.0, unit="ms"), "P2 server", default=50.0),
        Key("p2_star_ms", Number(1.0, 100_000.0, unit="ms"), "P2* server", default=5000.0),
        Key(
            "s3_ms",
            Either((Null(), Number(1.0, 100_000.0, unit="ms"))),
            "S3 server (null: no timeout)",
            default=5000.0,
        ),
    ),
)
ODX = Table(
    "odx",
    (
        Key("pdx", Text("a PDX file"), "the PDX (relative to the description)", required=True),
        Key("variant", Text("a variant"), "the ECU variant's short name", required=True),
    ),
)
_SUBFUNCTIONS = Either(
    (Null(), ListOf(Integer(0, 0x7F), min_items=0, unique=lambda v: f"sub-function 0x{v:02X}"))
)
DIAGNOSTICS = Table(
    "diagnostics",
    (
        Key("odx", ODX, "read DTCs, DIDs, services and sessions from a PDX (odxtools)"),
        Key("sessions", ListOf(Integer(1, 0x7F), min_items=0), "the sessions served"),
        Key(
            "services",
            MapOf(_SUBFUNCTIONS, name="SERVICE", names=_service_names),
            "the services served, each with its sub-functions (required without `odx`)",
        ),
        Key("timing", TIMING, "the server's timing"),
        Key(
            "aging_cycles",
            Integer(1, 255),
            "operation cycles without failure that erase a confirmed DTC",
            nullable=True,
        ),
        Key(
            "status_availability_mask",
            Integer(0, 0xFF),
            "the status bits the server supports (0x19 answers)",
            default=0xFF,
        ),
        Key("dtc_defaults", BEHAVIOUR, "defaults of every DTC's behaviour"),
        Key("dtcs", ListOf(DTC, min_items=0), "the DTCs", nullable=True),
        Key("dids", ListOf(DID, min_items=0), "the DIDs", nullable=True),
        Key("snapshots", ListOf(SNAPSHOT, min_items=0), "the snapshot records", nullable=True),
    ),
)
DESCRIPTION = Table(
    "TCU description",
    (
        Key("tcu_description", Choice((1,)), "the format's version", required=True),
        Key("name", Text(), "the TCU's name", required=True),
        Key(
            "capabilities",
            _names("CAPABILITIES", "a capability"),
            "what the TCU does",
            nullable=True,
        ),
        Key(
            "limp_home",
            _Name(_vocabulary("LIMP_HOME_KINDS"), "a limp-home kind"),
            "what its limp home is",
            nullable=True,
        ),
        Key(
            "status_fields",
            _names("STATUS_FIELDS", "a status field"),
            "the status the TCU sends",
            nullable=True,
        ),
        Key(
            "diagnostics",
            Either((Choice(("none",)), DIAGNOSTICS)),
            "its UDS server (`none`: none)",
            required=True,
        ),
    ),
    "What the verdict trusts about a TCU (docs/tcu-description.md).",
)
