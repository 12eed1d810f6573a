"""The checks that ask the TCU over UDS (``uds_response``, ``uds_dtc``, ``uds_did``), and the
cross-check of the timeline's request labels against them."""

from __future__ import annotations

from pathlib import Path

from udsoncan import DidCodec, Response

from hil.errors import ScenarioError
from hil.uds.description import Field, FieldCodec
from hil.uds.requests import status_mask, status_names
from hil.uds.tester import nrc_name

from ..model import Check
from ..source import Node
from ..uds_actions import UdsAction, did_key, dtc_number, dtc_text
from ..uds_checks import SnapshotLimit, UdsDidCheck, UdsDtcCheck, UdsResponseCheck
from .context import to_ns
from .limits import VALIDATOR_KEYS, read_validator
from .scope import CheckScope
from .windows import CALIBRATED_KEYS, WINDOW_KEYS, calibrated, fault_class, window

__all__ = ["check_uds_labels", "read_uds_check"]

_POLL_KEYS = ("poll_ms",)


def read_uds_check(
    kind: str, m: dict[str, Node], entry: Node, name: str | None, scope: CheckScope
) -> Check:
    """A ``uds_response``, ``uds_dtc`` or ``uds_did`` check (``kind``) of entry ``m``."""
    if kind == "uds_response":
        return _response_check(m, entry, name, scope)
    if kind == "uds_dtc":
        return _dtc_check(m, entry, name, scope)
    return _did_check(m, entry, name, scope)


def _response_check(
    m: dict[str, Node], entry: Node, name: str | None, scope: CheckScope
) -> UdsResponseCheck:
    entry.mapping(("uds_response", "name", "requires", "positive", "nrc", "timing"))
    label = m["uds_response"].string()
    labels = scope.uds_labels  # the timeline is read first
    if label not in labels:
        m["uds_response"].fail(
            f"no timeline UDS request labelled {label!r} (labels: "
            f"{', '.join(repr(x) for x in labels) or 'none'})"
        )
    expects = [k for k in ("positive", "nrc", "timing") if k in m]
    if len(expects) != 1:
        entry.fail("uds_response needs exactly one of positive: true, nrc: CODE, timing: p2")
    expect = expects[0]
    nrc = None
    if expect == "positive" and not m["positive"].boolean():
        m["positive"].fail("write 'positive: true' (or check an 'nrc:')")
    if expect == "timing":
        m["timing"].choice(("p2",))
    if expect == "nrc":
        nrc = _nrc(m["nrc"])
    default = f"{label}: {expect}" + (f" 0x{nrc:02X}" if nrc is not None else "")
    return UdsResponseCheck(name or default, label, expect, nrc)


def _dtc_check(m: dict[str, Node], entry: Node, name: str | None, scope: CheckScope) -> UdsDtcCheck:
    entry.mapping(("uds_dtc", "name", "requires", "status", "reported", "snapshot",
                   "number", *_POLL_KEYS, *WINDOW_KEYS, *CALIBRATED_KEYS))  # fmt: skip
    if "after" in m:
        m["after"].fail("UDS checks take from_s/to_s, after_fault/during_fault, not after:")
    fault_cls = fault_class(m["uds_dtc"])
    if fault_cls is not None:
        number = dtc_number(m["number"]) if "number" in m else 0
    else:
        if "number" in m:
            m["number"].fail("'number:' names which DTC of a fault class is expected")
        number = 0 if m["uds_dtc"].value == "any" else dtc_number(m["uds_dtc"])
    if number == 0 and fault_cls is None and "snapshot" in m:
        m["snapshot"].fail("a snapshot needs one DTC or fault class, not 'any'")
    status = 0x08
    if "status" in m:
        try:
            status = status_mask(m["status"].plain())
        except ValueError as exc:
            m["status"].fail(str(exc))
        if status == 0:
            m["status"].fail("a status with no bit set says nothing; name a bit")
    reported = m["reported"].boolean() if "reported" in m else True
    mode = "eventually" if reported else "never"
    cal = calibrated(scope, m, entry, mode, fault_cls)
    if cal is None:
        start, end, latency, _ = window(scope, m, entry, mode)
    else:
        start, end, latency = cal.fault_start_ns, scope.duration_ns, cal.latency
    snapshot = _snapshot_limits(m["snapshot"]) if "snapshot" in m else ()
    if snapshot and not reported:
        m["snapshot"].fail("a snapshot can only be checked on a DTC that is reported")
    text = fault_cls if fault_cls is not None and not number else dtc_text(number)
    default = f"DTC {text} {'' if reported else 'not '}{'/'.join(status_names(status))}"
    return UdsDtcCheck(
        name or default, number, text, status, reported, start, end, latency,
        _poll_ns(m), snapshot, fault_class=fault_cls, window=cal,
    )  # fmt: skip


def _did_check(m: dict[str, Node], entry: Node, name: str | None, scope: CheckScope) -> UdsDidCheck:
    entry.mapping(("uds_did", "name", "requires", "field", "format", "scale", "offset",
                   "stat", "unit", *_POLL_KEYS, *VALIDATOR_KEYS, *WINDOW_KEYS))  # fmt: skip
    if "after" in m:
        m["after"].fail("UDS checks take from_s/to_s, after_fault/during_fault, not after:")
    key = did_key(m["uds_did"])
    codec: DidCodec | None = None
    did = key if isinstance(key, int) else 0
    unit = str(m["unit"].value) if "unit" in m else ""
    if "format" in m:
        if not isinstance(key, int):
            m["format"].fail(f"DID {key} is read with the layout its description gives; "
                             "'format:' is for a DID given by number")  # fmt: skip
        fmt = m["format"].string().lstrip("<>!=")
        if fmt not in ("B", "b", "H", "h", "I", "i"):
            m["format"].fail(f"format {fmt!r}: expected one of B, b, H, h, I, i (big-endian)")
        if "field" in m:
            m["field"].fail("a DID read with 'format:' has one field, 'value'")
        scale = m["scale"].number() if "scale" in m else 1.0
        offset = m["offset"].number() if "offset" in m else 0.0
        codec = FieldCodec((Field("value", fmt, scale, offset, unit),))
        field_name = "value"
    else:
        for k in ("scale", "offset"):
            if k in m:
                m[k].fail(f"'{k}:' goes with 'format:'; without it the DID is read with "
                          "its described layout")  # fmt: skip
        field_name = m["field"].string() if "field" in m else ""
    stat = m["stat"].choice(("last", "first", "min", "max", "mean")) if "stat" in m else "last"
    validator = read_validator(m, entry)
    start, end, _, _ = window(scope, m, entry, "measure")
    what = f"0x{key:04X}" if isinstance(key, int) else key
    default = f"DID {what}{' ' + field_name if field_name else ''} {stat}"
    return UdsDidCheck(
        name or default, did, field_name, codec, stat, unit, validator, start, end,
        _poll_ns(m), key=key,
    )  # fmt: skip


def _poll_ns(m: dict[str, Node]) -> int:
    if "poll_ms" not in m:
        return 100_000_000
    return to_ns(m["poll_ms"].number(minimum=10.0, maximum=10_000.0) / 1000.0)


def _nrc(node: Node) -> int:
    value = node.value
    if isinstance(value, str) and not value.lower().startswith("0x"):
        codes = {nrc_name(c): c for c in range(0x10, 0x100) if Response.Code.get_name(c)}
        if value not in codes:
            node.fail(f"{value!r} is not an NRC name (e.g. requestOutOfRange) nor a number")
        return codes[value]
    if isinstance(value, str):
        try:
            value = int(value, 16)
        except ValueError:
            node.fail(f"{value!r} is not hex")
    if isinstance(value, bool) or not isinstance(value, int) or not 0x10 <= value <= 0xFF:
        node.fail(f"an NRC is a byte 0x10-0xFF, got {value!r}")
    return value


def _snapshot_limits(node: Node) -> tuple[SnapshotLimit, ...]:
    """``snapshot: {vehicle_speed: [MIN, MAX], gear.actual: [1, 6], 0x2010.speed: ...}``:
    DIDs by library name or number, resolved (with their layouts) through the TCU
    description before the run."""
    from hil.description.vocabulary import DID_NAMES

    limits = []
    for key, value in node.mapping().items():
        did_text, _, field_name = key.partition(".")
        did_key: str | int = did_text
        if did_text not in DID_NAMES:
            try:
                did_key = int(did_text, 16)
            except ValueError:
                value.fail(f"{key!r}: {did_text!r} is not a DID name of the library (known: "
                           f"{', '.join(DID_NAMES)}) nor a hex DID number")  # fmt: skip
            if not 0 <= did_key <= 0xFFFF:
                value.fail(f"{key!r}: a DID has 2 bytes (0x0000-0xFFFF)")
        pair = value.sequence()
        if len(pair) != 2:
            value.fail("expected [MIN, MAX]")
        low, high = pair[0].number(), pair[1].number()
        if low > high:
            value.fail(f"minimum {low:g} is above maximum {high:g}")
        did = did_key if isinstance(did_key, int) else 0
        limits.append(SnapshotLimit(did, field_name, low, high, key, did_key))
    return tuple(limits)


def check_uds_labels(path: Path, actions: tuple[UdsAction, ...], checks: tuple[Check, ...]) -> None:
    """Each UDS request label once, and each ``uds_response`` check names one of them."""
    labels = [a.label for a in actions if a.label]
    for label in labels:
        if labels.count(label) > 1:
            raise ScenarioError(f"{path}: timeline: UDS label {label!r} is used twice")
    # without a diagnostics address (diagnostics: none) the scenario still loads: its UDS
    # checks are not applicable (hil.scenario.applicability), its UDS requests not sent
    for c in checks:
        if isinstance(c, UdsResponseCheck) and c.label not in labels:
            raise ScenarioError(
                f"{path}: check {c.name!r}: no timeline UDS request labelled "
                f"{c.label!r} (labels: {', '.join(labels) or 'none'})"
            )
