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

__all__ = ["DESCRIPTION", "FIELD_TYPES", "INTEGER_TYPES", "MAX_MS", "read_name"]

MAX_MS = 600_000.0
INTEGER_TYPES = ("uint8", "uint16", "uint32", "int8", "int16", "int32")
"""The integer field types (hil.description.codec.INTEGER_FORMATS: the same names)."""
FIELD_TYPES = (*INTEGER_TYPES, "ascii", "bits")


def read_name(node: Node, names: Mapping[str, str], what: str) -> str:
    """``node``'s string value if it is one of ``names``, else the error naming ``what`` (with
    the closest name as a hint): the schema's vocabulary keys and the loader's DID names."""
    value = node.value
    if isinstance(value, str) and value in names:
        return value
    hint = closest(str(value), list(names)) if isinstance(value, str) else None
    suggestion = f" (did you mean {hint!r}?)" if hint else ""
    shown = repr(value) if isinstance(value, str) else str(value)
    node.fail(f"{shown} is not {what}{suggestion}; see docs/tcu-description.md")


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
        return read_name(node, self.table(), self.what)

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
    Key(
        "confirmation",
        _Confirmation(),
        "when confirmedDTC is set: at the first failure, or after failing in N operation cycles",
        default="immediate",
    ),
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
        Key(
            "number",
            Integer(0x000001, 0xFFFFFE),
            "the 3-byte UDS DTC number (DTC format 0x01); each number once",
        ),
        Key(
            "odx",
            Text("a DTC short name"),
            "with `diagnostics.odx`: the DTC's ODX short name (number and name come from the PDX)",
        ),
        Key(
            "class",
            _Name(_vocabulary("FAULT_CLASSES"), "a fault class"),
            "the library's fault class it reports; several DTCs may share one",
            required=True,
        ),
        Key("name", Text(), "the TCU's own name or SAE text (reports only)"),
        Key(
            "status_code",
            Either((Null(), Integer(1, 0xFFFFFFFF))),
            "the value the `active_dtc` status field shows while this DTC is the newest active "
            "one; each code once",
        ),
        *DTC_BEHAVIOUR,
    ),
    rules=(Rule("`number` or `odx`, not both.", _number_or_odx),),
)

_FIELD_HEAD = (
    Key(
        "name",
        Text(),
        "the field's name (`uds_did: gear`, `field: actual`; snapshot keys `gear.actual`)",
        required=True,
    ),
    Key("type", Choice(FIELD_TYPES), "the coding (integers big-endian)", required=True),
)


def _scale_not_zero(s: Section) -> tuple[str | None, str] | None:
    if s["scale"] == 0.0:
        return "scale", "must not be 0"
    return None


_NUMERIC = (
    Key("scale", Number(), "physical = raw * scale + offset", default=1.0),
    Key("offset", Number(), "physical = raw * scale + offset", default=0.0),
    Key("unit", Text(), "the physical unit (reports)"),
    Key(
        "min",
        Number(),
        "the smallest physical value the TCU accepts (writes) or reports; within what the coding "
        "holds",
    ),
    Key(
        "max",
        Number(),
        "the largest physical value the TCU accepts (writes) or reports; within what the coding "
        "holds",
    ),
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
        Key("bits", Integer(1, 32), "bits of an unsigned bit field", required=True),
        *_NUMERIC,
    ),
    rules=(Rule("`scale` is not 0.", _scale_not_zero),),
)
FIELD_ASCII = Table(
    "did field (ascii)",
    (*_FIELD_HEAD, Key("length", Integer(1, 255), "characters", required=True)),
)


def _field_kind(node: Node) -> int:
    kind = node.value.get("type") if isinstance(node.value, dict) else None
    value = kind.value if kind is not None else None
    return 2 if value == "ascii" else 1 if value == "bits" else 0


FIELD = Either((FIELD_NUMERIC, FIELD_BITS, FIELD_ASCII), pick=_field_kind)
DID = Table(
    "did",
    (
        Key(
            "name",
            Text(),
            "the library's name for it; with `role`, the TCU's own name",
            required=True,
        ),
        Key(
            "role",
            _Name(_vocabulary("DID_ROLES"), "a DID role"),
            "`calibration`: a writable numeric calibration DID the library writes and reads back",
        ),
        Key("did", Integer(0, 0xFFFF), "the data identifier; each once"),
        Key(
            "odx",
            Text("a DID short name"),
            "with `diagnostics.odx`: the short name of its ReadDataByIdentifier service in the "
            "PDX (DID and layout from there)",
        ),
        Key(
            "writable",
            Flag(),
            "0x2E may write it (default: with `role: calibration`, or as the PDX says)",
        ),
        Key(
            "write_sessions",
            ListOf(Integer(1, 0x7F), min_items=0),
            "sessions a write is accepted in (default: every declared session)",
        ),
        Key("fields", ListOf(FIELD), "the layout, in order (required unless the PDX gives it)"),
    ),
)
SNAPSHOT = Table(
    "snapshot record",
    (
        Key("record", Integer(0x01, 0xFE), "the DTCSnapshotRecordNumber", required=True),
        Key(
            "dids",
            ListOf(Either((Text("a DID name"), Integer(0, 0xFFFF))), min_items=0),
            "the DIDs the record holds, in order; each a DID of `dids` (its layout decodes the "
            "record)",
            required=True,
        ),
    ),
)
TIMING = Table(
    "timing",
    (
        Key(
            "p2_ms",
            Number(1.0, 10_000.0, unit="ms"),
            "P2server_max: the server answers (or sends 0x78) within this",
            default=50.0,
        ),
        Key(
            "p2_star_ms",
            Number(1.0, 100_000.0, unit="ms"),
            "P2*server_max: the final answer after a 0x78 comes within this",
            default=5000.0,
        ),
        Key(
            "s3_ms",
            Either((Null(), Number(1.0, 100_000.0, unit="ms"))),
            "S3server: a non-default session without a request ends after this (`null`: never)",
            default=5000.0,
        ),
    ),
)
ODX = Table(
    "odx",
    (
        Key(
            "pdx",
            Text("a PDX file"),
            "the PDX (an ODX 2.2 container), relative to the description",
            required=True,
        ),
        Key(
            "variant",
            Text("a variant"),
            "the diagnostic layer (an ECU variant, or any layer) to read",
            required=True,
        ),
    ),
)
_SUBFUNCTIONS = Either(
    (Null(), ListOf(Integer(0, 0x7F), min_items=0, unique=lambda v: f"sub-function 0x{v:02X}"))
)
DIAGNOSTICS = Table(
    "diagnostics",
    (
        Key(
            "odx",
            ODX,
            "read DTCs, DIDs, snapshots, sessions and services from an ODX/PDX file (odxtools)",
        ),
        Key(
            "sessions",
            ListOf(Integer(1, 0x7F), min_items=0),
            "sessions 0x10 switches to; 0x01 (default session) is always one; each session "
            "control sub-function must be one",
        ),
        Key(
            "services",
            MapOf(_SUBFUNCTIONS, name="SERVICE", names=_service_names),
            "what the server serves, each with its sub-functions (`[]` for a service without); "
            "required unless `odx` gives them",
        ),
        Key("timing", TIMING, "P2, P2* and S3"),
        Key(
            "aging_cycles",
            Integer(1, 255),
            "operation cycles without failure that erase a confirmed DTC (aging checks need it)",
            nullable=True,
        ),
        Key(
            "status_availability_mask",
            Integer(0, 0xFF),
            "the status bits the server supports (0x19 answers)",
            default=0xFF,
        ),
        Key(
            "dtc_defaults",
            BEHAVIOUR,
            "`debounce_ms`, `confirmation`, `heal_ms`, `latched`, `warning_lamp` for every DTC "
            "that does not give its own",
        ),
        Key("dtcs", ListOf(DTC, min_items=0), "the DTC catalogue", nullable=True),
        Key(
            "dids", ListOf(DID, min_items=0), "the DIDs the library reads or writes", nullable=True
        ),
        Key(
            "snapshots",
            ListOf(SNAPSHOT, min_items=0),
            "snapshot records (0x19 0x04) and the DIDs each holds, in order",
            nullable=True,
        ),
    ),
)
DESCRIPTION = Table(
    "TCU description",
    (
        Key("tcu_description", Choice((1,)), "format version; `1`", required=True),
        Key("name", Text(), "the TCU's name in reports and not-applicable reasons", required=True),
        Key(
            "capabilities",
            _names("CAPABILITIES", "a capability"),
            "behaviours the TCU has; a scenario's `requires:` needs each",
            nullable=True,
        ),
        Key(
            "limp_home",
            _Name(_vocabulary("LIMP_HOME_KINDS"), "a limp-home kind"),
            "what the TCU's limp home does",
            nullable=True,
        ),
        Key(
            "status_fields",
            _names("STATUS_FIELDS", "a status field"),
            "fields of the TCU's status its TCU map carries",
            nullable=True,
        ),
        Key(
            "diagnostics",
            Either((Choice(("none",)), DIAGNOSTICS)),
            "its UDS server; `none`: it serves no UDS, every UDS check is not applicable",
            required=True,
        ),
    ),
    "What the verdict trusts about a TCU (docs/tcu-description.md).",
)
