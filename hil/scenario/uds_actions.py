"""UDS in a scenario: timeline requests, the parsing of UDS entries, and the run-time session.

A timeline entry with ``uds:`` sends a request at its ``at_s`` (see scenarios/README.md,
"Diagnostics"): ``raw`` (``hex: "19 02 FF"``), ``read_dtcs`` (``mask``), ``count_dtcs``,
``supported_dtcs``, ``read_snapshot`` / ``read_extended`` (``dtc``, ``record``), ``clear``
(``group``), ``read_did`` / ``write_did`` (``did``, ``value``), ``session`` (``session:
default|extended|programming``), ``reset``, ``tester_present`` (``enabled: true|false``); any of
them with ``functional: true`` (sent to the functional id) and a ``label`` for
``uds_response`` checks.

:class:`UdsSession` runs on the bench: it owns the :class:`~hil.uds.tester.UdsTester`, takes the
diagnostics frames the bench receives, sends through the bench (so every request is logged in
the BLF and counted), fires the timeline's requests, and polls for the UDS checks
(:mod:`hil.scenario.uds_checks`) while their windows are open.  Everything runs on the bench's
step and the bench's time, in virtual and in real time alike.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from hil.description.vocabulary import CALIBRATION_ROLE, DID_NAMES, FAULT_CLASSES
from hil.tcu.dtc import UDS_NUMBERS, Dtc, dtc_by_number, iso_text
from hil.uds import requests as rq
from hil.uds.addressing import DEFAULT_ADDRESSING, UdsAddressing, functional_too_long
from hil.uds.tester import Exchange, UdsTester

from .measurements import Measurement
from .source import Node
from .uds_checks import ANY_DTC, UdsCheck, UdsCheckState, dtc_label

__all__ = [
    "UDS_ACTION_KEYS",
    "UDS_KINDS",
    "UdsAction",
    "UdsSession",
    "dtc_number",
    "dtc_text",
    "parse_did",
    "parse_uds_action",
]

UDS_KINDS = (
    "raw",
    "read_dtcs",
    "count_dtcs",
    "supported_dtcs",
    "read_snapshot",
    "read_extended",
    "clear",
    "read_did",
    "write_did",
    "session",
    "reset",
    "tester_present",
)
UDS_ACTION_KEYS = (
    "at_s",
    "uds",
    "note",
    "label",
    "functional",
    "hex",
    "mask",
    "dtc",
    "record",
    "group",
    "did",
    "value",
    "session",
    "enabled",
    "suppress",
)
_PARAMS: dict[str, tuple[str, ...]] = {
    "raw": ("hex",),
    "read_dtcs": ("mask",),
    "count_dtcs": ("mask",),
    "supported_dtcs": (),
    "read_snapshot": ("dtc", "record"),
    "read_extended": ("dtc", "record"),
    "clear": ("group",),
    "read_did": ("did",),
    "write_did": ("did", "value"),
    "session": ("session", "suppress"),
    "reset": ("suppress",),
    "tester_present": ("enabled",),
}
DEFAULT_MASK = 0x2F
"""testFailed | testFailedThisOperationCycle | pendingDTC | confirmedDTC |
testFailedSinceLastClear: every DTC that failed, none that merely was not tested."""
_NS = 1_000_000_000


@dataclass(frozen=True)
class UdsAction:
    """One timeline request (``request`` empty for tester present on/off, and until a request
    that names the library's vocabulary is resolved through the TCU description)."""

    at_ns: int
    kind: str
    request: bytes
    label: str
    functional: bool = False
    tester_present: bool | None = None
    fault_class: str | None = None
    """read_snapshot / read_extended of a fault class: its (first) DTC in the description."""
    record: int = 0xFF
    dids: tuple[str | int, ...] = ()
    """read_did / write_did by DID name or role: the description's numbers and layout."""
    value: float | None = None
    """write_did's value (None with ``out_of_range``: just above the described maximum)."""
    out_of_range: bool = False
    value_where: str = ""
    """``FILE: line N: timeline[i].value``: where a value the described DID cannot take is
    reported (bad input, found when the description resolves the request)."""
    functional_where: str = ""
    """Where a functional request too long for a single frame is reported."""

    @property
    def resolved(self) -> bool:
        return bool(self.request) or self.tester_present is not None


# ------------------------------------------------------------------ parsing helpers
def dtc_number(node: Node) -> int:
    """A DTC: a reference-TCU name (``CLUTCH1_PRESSURE_LOW``) or a 3-byte number."""
    value = node.value
    if isinstance(value, str):
        if value in Dtc.__members__:
            return UDS_NUMBERS[Dtc[value]]
        try:
            number = int(value, 16) if not value.lower().startswith("0x") else int(value, 0)
        except ValueError:
            node.fail(
                f"{value!r} is not a DTC name of the reference TCU nor a 3-byte DTC number "
                "(e.g. 0x074692)"
            )
    else:
        number = node.integer(minimum=0)
    if not 0 < number <= 0xFFFFFF:
        node.fail(f"a DTC number has 3 bytes (0x000001-0xFFFFFF), got 0x{number:X}")
    return number


def dtc_text(number: int) -> str:
    """How reports name a DTC (``any`` for every DTC)."""
    return "any DTC" if number == ANY_DTC else dtc_label(number)


def did_key(node: Node) -> str | int:
    """A DID as a scenario names it: a DID name of the library's vocabulary, the role
    ``calibration``, or a 2-byte number."""
    value = node.value
    if isinstance(value, str) and (value in DID_NAMES or value == CALIBRATION_ROLE):
        return value
    return parse_did(node)


def parse_did(node: Node) -> int:
    """A DID number (``0x0102``, ``"F195"``)."""
    value = node.value
    if isinstance(value, bool):
        node.fail(f"expected a DID (a name or a 2-byte hex number), got {value!r}")
    if isinstance(value, int):
        number = value
    elif isinstance(value, str):
        text = value.lower().removeprefix("0x")
        try:
            number = int(text, 16)
        except ValueError:
            names = ", ".join((*DID_NAMES, CALIBRATION_ROLE))
            node.fail(
                f"DID {value!r} is not hex and not a DID name of the library (known: {names})"
            )
    else:
        node.fail(f"expected a DID (a name or a 2-byte hex number), got {value!r}")
    if not 0 <= number <= 0xFFFF:
        node.fail(f"a DID has 2 bytes (0x0000-0xFFFF), got 0x{number:X}")
    return number


def _mask(node: Node) -> int:
    try:
        return rq.status_mask(node.plain())
    except ValueError as exc:
        node.fail(str(exc))


def _byte(node: Node, what: str) -> int:
    value = node.value
    if isinstance(value, str):
        try:
            value = int(value, 0)
        except ValueError:
            node.fail(f"{what}: expected a byte such as 0x01, got {value!r}")
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 0xFF:
        node.fail(f"{what}: expected a byte (0-255), got {value!r}")
    return value


def parse_uds_action(m: dict[str, Node], entry: Node, at_ns: int) -> UdsAction:
    """One ``uds:`` timeline entry (its mapping ``m``) sent at ``at_ns``."""
    kind = m["uds"].choice(UDS_KINDS, "UDS request name")
    allowed = set(_PARAMS[kind]) | {"at_s", "uds", "note", "label", "functional"}
    for key, child in m.items():
        if key not in allowed:
            child.fail_key(key, sorted(allowed))
    functional = m["functional"].boolean() if "functional" in m else False
    suppress = m["suppress"].boolean() if "suppress" in m else False

    def need(key: str) -> Node:
        if key not in m:
            entry.fail(f"uds: {kind} needs '{key}:'")
        return m[key]

    request = b""
    tester_present: bool | None = None
    fault_class: str | None = None
    record = 0xFF
    dids: tuple[str | int, ...] = ()
    value: float | None = None
    out_of_range = False
    if kind == "raw":
        try:
            request = rq.parse_hex(need("hex").string())
        except ValueError as exc:
            m["hex"].fail(str(exc))
    elif kind in ("read_dtcs", "count_dtcs"):
        mask = _mask(m["mask"]) if "mask" in m else DEFAULT_MASK
        request = rq.read_dtcs(mask) if kind == "read_dtcs" else rq.read_dtc_count(mask)
    elif kind == "supported_dtcs":
        request = rq.read_supported_dtcs()
    elif kind in ("read_snapshot", "read_extended"):
        record = _byte(m["record"], "record") if "record" in m else 0xFF
        dtc_node = need("dtc")
        if isinstance(dtc_node.value, str) and dtc_node.value in FAULT_CLASSES:
            fault_class = dtc_node.value
        else:
            number = dtc_number(dtc_node)
            build = rq.read_dtc_snapshot if kind == "read_snapshot" else rq.read_dtc_extended
            request = build(number, record)
    elif kind == "clear":
        group = 0xFFFFFF
        if "group" in m:
            group = m["group"].integer(minimum=0, maximum=0xFFFFFF)
        request = rq.clear_dtcs(group)
    elif kind == "read_did":
        node = need("did")
        nodes = node.sequence() if isinstance(node.value, list) else [node]
        keys = [did_key(n) for n in nodes]
        if not 1 <= len(keys) <= 8:
            node.fail("read_did takes 1 to 8 DIDs")
        if all(isinstance(k, int) for k in keys):
            request = bytes((0x22,)) + b"".join(int(k).to_bytes(2, "big") for k in keys)
        else:
            dids = tuple(keys)
    elif kind == "write_did":
        write_key = did_key(need("did"))
        value_node = need("value")
        if isinstance(write_key, int):
            m["did"].fail(
                f"write_did writes a DID the TCU description lays out (a DID name or "
                f"'calibration'), not 0x{write_key:04X}; use 'uds: raw' for others"
            )
        dids = (write_key,)
        if value_node.value == "out_of_range":
            out_of_range = True
        else:
            value = value_node.number()
    elif kind == "session":
        session_node = need("session")
        if isinstance(session_node.value, int) and not isinstance(session_node.value, bool):
            session = _byte(session_node, "session")
        else:
            session = rq.SESSIONS[session_node.choice(tuple(rq.SESSIONS))]
        request = rq.session_control(session, suppress=suppress)
    elif kind == "reset":
        request = rq.ecu_reset(0x01, suppress=suppress)
    elif kind == "tester_present":
        tester_present = need("enabled").boolean()
    value_where = _where(m["value"]) if "value" in m else ""
    functional_where = _where(m["functional"]) if functional else ""
    if functional and len(request) > DEFAULT_ADDRESSING.single_frame_max:
        # the diagnostics' frame length is not a scenario's to change: the default's holds
        (m["functional"]).fail(functional_too_long(len(request)))
    label = m["label"].string() if "label" in m else ""
    return UdsAction(
        at_ns, kind, request, label, functional, tester_present, fault_class, record, dids,
        value, out_of_range, value_where, functional_where,
    )  # fmt: skip


def _where(node: Node) -> str:
    return f"{node.file}: line {node.line}: {node.path}"


# ------------------------------------------------------------------ the run
class UdsSession:
    """The bench's tester for one run: timeline requests, check polls, records."""

    def __init__(
        self,
        addressing: UdsAddressing,
        actions: tuple[UdsAction, ...],
        checks: tuple[UdsCheck, ...],
        send: Callable[[Any], None],
        now_ns: Callable[[], int],
        fault_classes: Mapping[int, str] | None = None,
        p2_ms: tuple[float, float] | None = None,
    ) -> None:
        self.addressing = addressing
        self.fault_classes = dict(fault_classes or {})
        """DTC number -> the fault class the TCU description gives it (summary.json)."""
        self.tester = UdsTester(addressing, send, now_ns)
        if p2_ms is not None:
            # the TCU's declared P2/P2* hold until a session response says otherwise (0x10)
            self.tester.p2_ms, self.tester.p2_star_ms = p2_ms
        self.state = UdsCheckState(checks)
        self.tester.listeners.append(self.state.on_exchange)
        self._actions = sorted(actions, key=lambda a: a.at_ns)
        self._next = 0
        self._dtc_poll_ns = 0
        self._did_poll_ns: dict[str, int] = {}

    def on_frame(self, msg: Any, t_ns: int) -> None:
        self.tester.on_frame(msg, t_ns)

    def step(self, t_ns: int) -> None:
        actions = self._actions
        while self._next < len(actions) and actions[self._next].at_ns <= t_ns:
            action = actions[self._next]
            self._next += 1
            if action.tester_present is not None:
                self.tester.set_tester_present(action.tester_present)
            else:
                self.tester.submit(action.request, label=action.label, functional=action.functional)
        self._poll(t_ns)
        self.tester.step()

    def _poll(self, t_ns: int) -> None:
        state = self.state
        tester = self.tester
        dtc_checks = state.open_dtc_checks(t_ns)
        if dtc_checks and t_ns >= self._dtc_poll_ns and tester.idle:
            mask = 0
            for dtc_check in dtc_checks:
                mask |= dtc_check.status
            self._dtc_poll_ns = t_ns + min(c.poll_ns for c in dtc_checks)
            tester.submit(rq.read_dtcs(mask))
        state.ask_snapshots(tester.submit)
        for did_check in state.open_did_checks(t_ns):
            if t_ns >= self._did_poll_ns.get(did_check.name, 0) and tester.idle:
                self._did_poll_ns[did_check.name] = t_ns + did_check.poll_ns
                tester.submit(bytes((0x22,)) + did_check.did.to_bytes(2, "big"))

    # ------------------------------------------------------------------ results
    @property
    def exchanges(self) -> list[Exchange]:
        return list(self.tester.exchanges)

    def results(self) -> dict[str, Measurement]:
        return self.state.results()

    def dtcs_read(self) -> list[dict[str, Any]]:
        """Every DTC any 0x19 0x02 read reported, with its first and last status (summary)."""
        seen: dict[int, dict[str, Any]] = {}
        for report in self.state.reports:
            for number, status in report.statuses.items():
                entry = seen.setdefault(
                    number,
                    {
                        "dtc": f"0x{number:06X}",
                        "code": iso_text(number),
                        "name": (code.name if (code := dtc_by_number(number)) else None),
                        "fault_class": self.fault_classes.get(number),
                        "first_read_s": round(report.time_ns / _NS, 6),
                        "first_status": f"0x{status:02X}",
                    },
                )
                entry["last_read_s"] = round(report.time_ns / _NS, 6)
                entry["last_status"] = f"0x{status:02X}"
                entry["last_status_bits"] = rq.status_names(status)
        return [seen[n] for n in sorted(seen)]

    def summary(self) -> dict[str, Any]:
        exchanges = self.tester.exchanges
        return {
            "addressing": self.addressing.describe(),
            "exchanges": len(exchanges),
            "negative": sum(1 for e in exchanges if e.outcome == "negative"),
            "timeouts": sum(1 for e in exchanges if e.outcome in ("timeout", "error")),
            "dtcs_read": self.dtcs_read(),
        }
