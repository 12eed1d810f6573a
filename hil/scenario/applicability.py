"""Which of a scenario's checks apply to the TCU under test, resolved through its description.

A library scenario speaks the library's vocabulary (:mod:`hil.description.vocabulary`): fault
classes, DID names, capabilities, status fields.  Before a run, :func:`resolve` binds every name
to what the TCU description declares -- a fault class to the TCU's DTC numbers (or the status
codes its ``active_dtc`` field shows), a DID name to its number and layout, a window that
follows the TCU's calibration to its debounce, heal time or aging cycles -- and every check
whose needs are not declared becomes *not applicable*: it is not run, and its result names the
missing declaration (:meth:`~hil.scenario.measurements.Measurement.not_applicable`), never
that it passed.  A scenario whose ``requires:`` the description lacks is not applicable as a
whole (all its checks).  ``scenarios/README.md`` gives the rules per check kind.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace

from hil.description.codec import LayoutCodec, raw_range
from hil.description.model import DidEntry, DtcEntry, FieldLayout, TcuDescription
from hil.errors import ScenarioError
from hil.uds import requests as rq
from hil.uds.addressing import DEFAULT_ADDRESSING, functional_too_long

from .expressions import parse_expression
from .measurements import Measurement, format_number
from .model import Check, ConditionCheck, MeasureCheck, Scenario
from .uds_actions import UdsAction
from .uds_checks import SnapshotLimit, UdsDidCheck, UdsDtcCheck, UdsResponseCheck
from .windows import CalibratedWindow

__all__ = [
    "NO_DESCRIPTION",
    "NO_DIAGNOSTICS",
    "STATUS_SIGNALS",
    "UDS_CONTRACT",
    "Applicability",
    "UdsUse",
    "resolve",
    "split_checks",
    "with_not_applicable",
]

UDS_CHECK_TYPES = (UdsDtcCheck, UdsDidCheck, UdsResponseCheck)

NO_DIAGNOSTICS = (
    "the TCU serves no UDS here (diagnostics: none in the signal map or the scenario), so "
    "checks through UDS cannot be made"
)
NO_DESCRIPTION = "no TCU description is given (--tcu-description): {what} needs one"

_CONFIRMED = 0x08
STATUS_SIGNALS: Mapping[str, str] = {
    "tcu_gear_actual": "gear_actual",
    "tcu_gear_target": "gear_target",
    "tcu_selector": "selector_actual",
    "tcu_shift_active": "shift_active",
    "tcu_limp_home": "limp_home",
    "tcu_state": "tcu_state",
    "tcu_active_dtc": "active_dtc",
    "tcu_dtc_count": "dtc_count",
    "tcu_display_gear": "display_gear",
    "tcu_display_mode": "display_mode",
}
"""Observed TCU status signals -> the status field (vocabulary) a TCU map must carry."""
_SUBFUNCTION_SERVICES = frozenset({0x10, 0x11, 0x19, 0x27, 0x28, 0x31, 0x3E, 0x85})
_NRC_SERVICE_NOT_SUPPORTED = 0x11
_NRC_SUBFUNCTION_NOT_SUPPORTED = 0x12
_NS = 1_000_000_000


@dataclass(frozen=True)
class UdsUse:
    """One UDS service (and sub-function) the library's checks and requests use."""

    service: str
    used_by: str
    reads: str
    """What of the answer a check reads (the status bits, the layout)."""
    off_when: str
    """What in a TCU description makes the checks that need it not applicable."""


UDS_CONTRACT: tuple[UdsUse, ...] = (
    UdsUse(
        "0x19 0x02 ReadDTCInformation, reportDTCByStatusMask",
        "`uds_dtc` (polled every `poll_ms` with the mask of the bits checked), `read_dtcs`",
        "each DTC's status byte: a check passes when every bit of its `status:` is set (default "
        "confirmedDTC 0x08); the library reads testFailed 0x01, pendingDTC 0x04, confirmedDTC "
        "0x08, testFailedSinceLastClear 0x20, warningIndicatorRequested 0x80",
        "`diagnostics: none`; 0x19 without 0x02; no DTC of the check's fault class",
    ),
    UdsUse(
        "0x19 0x04 reportDTCSnapshotRecordByDTCNumber (record 0xFF)",
        "`uds_dtc` with `snapshot:` (once the DTC is reported), `read_snapshot`",
        "the records' DIDs, decoded with the described layouts",
        "0x19 without 0x04; a snapshot DID not declared or held by no `snapshots:` record",
    ),
    UdsUse(
        "0x19 0x06 reportDTCExtDataRecordByDTCNumber",
        "`read_extended` (the aging scenario's `uds_response`)",
        "a positive answer",
        "0x19 without 0x06 (a `positive` check on it)",
    ),
    UdsUse(
        "0x19 0x01 / 0x0A",
        "`count_dtcs`, `supported_dtcs` (timeline requests)",
        "a positive answer",
        "the sub-function not declared (a `positive` check on it)",
    ),
    UdsUse(
        "0x14 ClearDiagnosticInformation (group 0xFFFFFF)",
        "`clear`; `uds_response ... timing: p2` (P2, and P2* after 0x78)",
        "the answer and its timing",
        "0x14 not declared",
    ),
    UdsUse(
        "0x22 ReadDataByIdentifier",
        "`uds_did` (polled every `poll_ms`), `read_did`",
        "the DID's field, decoded with the described layout (integers with scale and offset, "
        "bit fields; ASCII for software_version)",
        "0x22 not declared; the DID (by library name or number) or the named field not declared",
    ),
    UdsUse(
        "0x2E WriteDataByIdentifier on the `calibration` DID",
        "`write_did did: calibration` (a value, or `out_of_range`), read back with `uds_did`",
        "a positive answer in its `write_sessions`, NRC 0x31 out of range, 0x7F in another "
        "session",
        "0x2E not declared; no DID with `role: calibration` (or not writable); "
        "`out_of_range` without a `max` below what the coding holds",
    ),
    UdsUse(
        "0x10 DiagnosticSessionControl 0x01 / 0x03",
        "`session` requests; P2/P2* are read from its answer",
        "a positive answer; P2server_max and P2*server_max it announces",
        "the session not in `sessions:` (a `positive` or `timing` check on it)",
    ),
    UdsUse(
        "0x3E TesterPresent 0x00 (suppressed, functional)",
        "`tester_present` (keeps a session past S3)",
        "nothing (suppressed)",
        "0x3E not declared",
    ),
    UdsUse(
        "0x11 ECUReset 0x01",
        "`reset` (e.g. refused while driving: NRC 0x22)",
        "the answer",
        "0x11 not declared",
    ),
    UdsUse(
        "any service the description does not declare",
        "`uds_response ... nrc: serviceNotSupported` (0x11), `subFunctionNotSupported` (0x12)",
        "the NRC",
        "the service (sub-function) declared: the TCU need not refuse it",
    ),
)
"""Every UDS service the library uses, what it reads, and what in a description turns the
checks that need it off (docs/tcu-interface.md section 10 prints it)."""


class _NotApplicable(Exception):
    """A check (or request) cannot apply; the message names the missing declaration."""


@dataclass(frozen=True)
class Applicability:
    """The checks to run (resolved), in declared order, and the reason of each one left out."""

    checks: tuple[Check, ...]
    not_applicable: Mapping[str, str]
    """Check name -> the missing declaration that keeps it from applying."""
    scenario_reason: str | None = None
    """The whole scenario does not apply (a ``requires:`` the TCU does not declare)."""
    actions: tuple[UdsAction, ...] = ()
    """The timeline's UDS requests that can be sent (resolved)."""


def split_checks(scenario: Scenario) -> Applicability:
    """The checks of ``scenario`` without a TCU description to resolve them (only the TCU's
    diagnostics address decides); see :func:`resolve`."""
    reasons = {
        c.name: NO_DIAGNOSTICS
        for c in scenario.checks
        if isinstance(c, UDS_CHECK_TYPES) and scenario.diagnostics is None
    }
    kept = tuple(c for c in scenario.checks if c.name not in reasons)
    return Applicability(kept, reasons, actions=scenario.uds_actions)


def resolve(scenario: Scenario, description: TcuDescription | None) -> Applicability:
    """Bind ``scenario``'s vocabulary to ``description`` (None: no description, the TCU is
    judged only on what the bench observes).  Raises :class:`~hil.errors.ScenarioError` for a
    request the description shows to be bad input (a write the DID cannot carry)."""
    reason = _scenario_reason(scenario, description)
    if reason is not None:
        return Applicability((), {c.name: reason for c in scenario.checks}, reason)
    actions: list[UdsAction] = []
    action_reasons: dict[str, str] = {}
    for action in scenario.uds_actions:
        try:
            actions.append(_action(action, description))
        except _NotApplicable as exc:
            if action.label:
                action_reasons[action.label] = str(exc)
    reasons: dict[str, str] = {}
    kept: list[Check] = []
    check_requires = dict(scenario.check_requires)
    unobserved = dict(scenario.unobserved)
    for check in scenario.checks:
        try:
            if check.name in unobserved:
                signals = unobserved[check.name]
                fields = ", ".join(STATUS_SIGNALS[s] for s in signals)
                raise _NotApplicable(
                    f"the signal map observes no {', '.join(signals)} (its TCU map carries no "
                    f"{fields})"
                )
            _needs(_requires_reason(check_requires.get(check.name, ()), description, "check"))
            kept.append(_check(check, scenario, description, action_reasons, actions))
        except _NotApplicable as exc:
            reasons[check.name] = str(exc)
    return Applicability(tuple(kept), reasons, actions=tuple(actions))


def _scenario_reason(scenario: Scenario, description: TcuDescription | None) -> str | None:
    return _requires_reason(scenario.requires, description, "scenario")


def _requires_reason(
    requires: Sequence[str], description: TcuDescription | None, what: str
) -> str | None:
    """Why a scenario (or check) that ``requires`` these capabilities does not apply."""
    if not requires:
        return None
    if description is None:
        return NO_DESCRIPTION.format(what=f"a {what} that requires {', '.join(requires)}")
    for capability in requires:
        if capability.startswith("limp_home="):
            kinds = capability.partition("=")[2].split("|")
            lacks = description.lacks_capability("limp_home")
            if lacks is None and description.limp_home not in kinds:
                declared = description.limp_home or "no kind"
                lacks = (
                    f"the TCU description {description.name!r} declares limp_home: {declared}"
                )
            if lacks is not None:
                return f"the {what} requires a limp home that is {' or '.join(kinds)}: {lacks}"
            continue
        lacks = description.lacks_capability(capability)
        if lacks is not None:
            return f"the {what} requires {capability}: {lacks}"
    return None


def with_not_applicable(
    declared: Sequence[Check], measured: Iterable[Measurement], reasons: Mapping[str, str]
) -> list[Measurement]:
    """Every declared check's result in the declared order: the measured ones, and a
    not-applicable result for each check in ``reasons``."""
    by_name = {m.name: m for m in measured}
    return [
        Measurement.not_applicable(c.name, reasons[c.name])
        if c.name in reasons
        else by_name[c.name]
        for c in declared
    ]


# ------------------------------------------------------------------ checks
def _check(
    check: Check,
    scenario: Scenario,
    description: TcuDescription | None,
    action_reasons: Mapping[str, str],
    actions: Sequence[UdsAction],
) -> Check:
    if isinstance(check, UDS_CHECK_TYPES):
        if scenario.diagnostics is None:
            raise _NotApplicable(NO_DIAGNOSTICS)
        if description is None:
            raise _NotApplicable(NO_DESCRIPTION.format(what="a check through UDS"))
        _needs(_lacks_diagnostics(description))
        if isinstance(check, UdsDtcCheck):
            return _dtc_check(check, description)
        if isinstance(check, UdsDidCheck):
            return _did_check(check, description)
        return _response_check(check, description, action_reasons, actions)
    if isinstance(check, (ConditionCheck, MeasureCheck)):
        _status_fields(check, description)
        if isinstance(check, ConditionCheck):
            return _condition(check, description)
    return check


def _lacks_diagnostics(description: TcuDescription) -> str | None:
    if description.diagnostics is None:
        return (
            f"the TCU description {description.name!r} declares no diagnostics (diagnostics: none)"
        )
    return None


def _needs(reason: str | None) -> None:
    if reason is not None:
        raise _NotApplicable(reason)


def _status_fields(
    check: ConditionCheck | MeasureCheck, description: TcuDescription | None
) -> None:
    """A check reading a TCU status signal needs the TCU map to carry that field."""
    names = set(check.expression.names)
    if check.trigger is not None:
        names |= set(check.trigger.expression.names)
    for signal in sorted(names):
        status_field = STATUS_SIGNALS.get(signal)
        if status_field is None:
            continue
        if description is None:
            raise _NotApplicable(NO_DESCRIPTION.format(what=f"a check on {signal}"))
        _needs(description.lacks_status_field(status_field))


def _condition(check: ConditionCheck, description: TcuDescription | None) -> ConditionCheck:
    if description is None:
        if check.dtc_classes or check.window is not None:
            raise _NotApplicable(NO_DESCRIPTION.format(what=f"check {check.name!r}"))
        return check
    if check.dtc_classes:
        reasons = [description.lacks_status_code(c) for c in check.dtc_classes]
        if all(r is not None for r in reasons):
            _needs(reasons[0])  # one class of several is enough
        entries = [d for c in check.dtc_classes for d in description.dtcs_for(c) if d.status_code]
        if check.latched:
            entries = [d for d in entries if d.latched]
            if not entries:
                raise _NotApplicable(
                    f"the TCU description {description.name!r} declares no DTC of class "
                    f"{'/'.join(check.dtc_classes)} latched (the check expects its code to stay)"
                )
        codes = sorted({d.status_code for d in entries if d.status_code})
        text = " or ".join(f"tcu_active_dtc == 0x{c:04X}" for c in codes)
        check = replace(check, expression=parse_expression(text, lambda name: True))
    if check.window is not None:
        start, end = _window(check.window, description)
        check = replace(check, start_ns=start, end_ns=end)
    return check


def _dtc_check(check: UdsDtcCheck, description: TcuDescription) -> UdsDtcCheck:
    _needs(description.lacks_service(0x19, 0x02))
    if check.fault_class is not None:
        _needs(description.lacks_dtc(check.fault_class))
        entries = description.dtcs_for(check.fault_class)
        if check.dtc:
            if check.dtc not in {d.number for d in entries}:
                raise _NotApplicable(
                    f"the TCU description {description.name!r} declares no DTC 0x{check.dtc:06X} "
                    f"of class {check.fault_class}"
                )
            entries = tuple(d for d in entries if d.number == check.dtc)
        if check.reported and check.status & _CONFIRMED and check.window is not None:
            # confirmedDTC in the cycle of the fault: only DTCs confirmed at the first failure
            entries = _confirmed_at_once(entries, description)
        numbers = tuple(d.number for d in entries)
        text = _class_text(check.fault_class, entries)
        check = replace(check, numbers=numbers, dtc_text=text)
    if check.snapshot:
        _needs(description.lacks_service(0x19, 0x04))
        check = replace(
            check,
            snapshot=tuple(_snapshot_limit(s, description) for s in check.snapshot),
            didconfig=description.did_config(),
        )
    if check.window is not None:
        start, end = _window(check.window, description)
        check = replace(check, start_ns=start, end_ns=end)
    return check


def _class_text(fault_class: str, entries: Sequence[DtcEntry]) -> str:
    """``U0121-87 (0xC12187) WHEEL_SPEED_MSG_LOST``, or the class and its numbers."""
    if len(entries) == 1:
        d = entries[0]
        return f"{d.name + ' ' if d.name else ''}(0x{d.number:06X}) {fault_class}"
    return f"{fault_class} (" + ", ".join(f"0x{d.number:06X}" for d in entries) + ")"


def _confirmed_at_once(
    entries: tuple[DtcEntry, ...], description: TcuDescription
) -> tuple[DtcEntry, ...]:
    at_once = tuple(d for d in entries if d.confirm_cycles == 1)
    if not at_once:
        d = entries[0]
        raise _NotApplicable(
            f"the TCU description {description.name!r} confirms DTC 0x{d.number:06X} after "
            f"{d.confirm_cycles} operation cycles (confirmation: {d.confirmation}); the check "
            "expects confirmedDTC in the cycle of the fault"
        )
    return at_once


def _snapshot_limit(limit: SnapshotLimit, description: TcuDescription) -> SnapshotLimit:
    key = limit.key if limit.key != "" else limit.did
    _needs(description.lacks_did(key))
    entry = description.did(key)
    assert entry is not None and description.diagnostics is not None
    if not any(entry.did in dids for dids in description.diagnostics.snapshots.values()):
        raise _NotApplicable(
            f"the TCU description {description.name!r} declares no snapshot record holding "
            f"DID {entry.name} (0x{entry.did:04X})"
        )
    layout = _numeric_field(entry, limit.field, description)
    return replace(limit, did=entry.did, field=layout.name)


def _numeric_field(entry: DidEntry, name: str, description: TcuDescription) -> FieldLayout:
    """The field ``name`` of ``entry`` (empty: its only numeric field)."""
    numeric = [f for f in entry.fields if f.numeric]
    if name:
        found = entry.field_named(name)
        if found is None:
            raise _NotApplicable(
                f"DID {entry.name} (0x{entry.did:04X}) of the TCU description "
                f"{description.name!r} has no field {name!r} (it has "
                f"{', '.join(f.name for f in entry.fields)})"
            )
        if not found.numeric:
            raise _NotApplicable(f"field {name!r} of DID {entry.name} is text, not a number")
        return found
    if len(numeric) != 1:
        raise _NotApplicable(
            f"DID {entry.name} (0x{entry.did:04X}) of the TCU description {description.name!r} "
            f"has {len(numeric)} numeric fields; the check names none"
        )
    return numeric[0]


def _did_check(check: UdsDidCheck, description: TcuDescription) -> UdsDidCheck:
    _needs(description.lacks_service(0x22))
    if check.codec is not None:  # a number with its own 'format:'
        return check
    _needs(description.lacks_did(check.key))
    entry = description.did(check.key)
    assert entry is not None
    layout = _numeric_field(entry, check.field, description)
    return replace(
        check,
        did=entry.did,
        field=layout.name,
        codec=entry.codec(),
        unit=check.unit or (layout.unit or ""),
    )


def _response_check(
    check: UdsResponseCheck,
    description: TcuDescription,
    action_reasons: Mapping[str, str],
    actions: Sequence[UdsAction],
) -> UdsResponseCheck:
    """A labelled request's answer: what the TCU must answer follows from what it declares."""
    if check.label in action_reasons:
        raise _NotApplicable(
            f"request {check.label!r} cannot be sent: {action_reasons[check.label]}"
        )
    action = next(a for a in actions if a.label == check.label)
    request = action.request
    if not request:  # tester present on/off: no request of its own to answer
        return check
    sid = request[0]
    sub = request[1] & 0x7F if sid in _SUBFUNCTION_SERVICES and len(request) > 1 else None
    served = description.serves(sid)
    if check.expect == "nrc" and check.nrc == _NRC_SERVICE_NOT_SUPPORTED:
        if served:
            raise _NotApplicable(
                f"the TCU description {description.name!r} declares service 0x{sid:02X}: "
                "it need not refuse it"
            )
        return check
    _needs(description.lacks_service(sid))
    if check.expect == "nrc" and check.nrc == _NRC_SUBFUNCTION_NOT_SUPPORTED:
        if sub is not None and description.serves(sid, sub):
            raise _NotApplicable(
                f"the TCU description {description.name!r} declares sub-function 0x{sub:02X} "
                f"of service 0x{sid:02X}: it need not refuse it"
            )
        return check
    if check.expect in ("positive", "timing") and sub is not None:
        _needs(description.lacks_service(sid, sub))
    if check.expect in ("positive", "timing") and sid == 0x10 and sub is not None:
        _needs(description.lacks_session(sub))
    return check


# ------------------------------------------------------------------ timeline requests
def _action(action: UdsAction, description: TcuDescription | None) -> UdsAction:
    if action.resolved:
        return action
    if description is None:
        raise _NotApplicable(NO_DESCRIPTION.format(what=f"uds: {action.kind} by name"))
    _needs(_lacks_diagnostics(description))
    if action.fault_class is not None:
        _needs(description.lacks_dtc(action.fault_class))
        number = description.dtcs_for(action.fault_class)[0].number
        build = rq.read_dtc_snapshot if action.kind == "read_snapshot" else rq.read_dtc_extended
        return replace(action, request=build(number, action.record))
    entries = []
    for key in action.dids:
        _needs(description.lacks_did(key))
        entry = description.did(key)
        assert entry is not None
        entries.append(entry)
    if action.kind == "read_did":
        request = bytes((0x22,)) + b"".join(e.did.to_bytes(2, "big") for e in entries)
        if action.functional and len(request) > DEFAULT_ADDRESSING.single_frame_max:
            raise ScenarioError(f"{action.functional_where}: {functional_too_long(len(request))}")
        return replace(action, request=request)
    (entry,) = entries
    return replace(action, request=_write_request(action, entry, description))


def _write_request(action: UdsAction, entry: DidEntry, description: TcuDescription) -> bytes:
    """0x2E with the value coded by the described layout.  A value the DID cannot carry
    exactly (outside its range, off its resolution) is bad input: the codec would saturate or
    round it without a word."""
    where = action.value_where
    if entry.fields and not any(f.numeric for f in entry.fields):
        raise ScenarioError(
            f"{where}: write_did needs a numeric DID of the description; DID 0x{entry.did:04X} "
            f"{entry.name} is text (use 'uds: raw' for it)"
        )
    if len(entry.fields) != 1:
        raise ScenarioError(
            f"{where}: write_did writes one number; DID 0x{entry.did:04X} {entry.name} has "
            f"{len(entry.fields)} fields (use 'uds: raw' for it)"
        )
    if not entry.writable:
        raise _NotApplicable(
            f"the TCU description {description.name!r} declares DID {entry.name} "
            f"(0x{entry.did:04X}) not writable"
        )
    f = entry.fields[0]
    unit = f" {f.unit}" if f.unit else ""
    lo_raw, hi_raw = raw_range(f)
    lo = max(lo_raw * f.scale + f.offset, -math.inf if f.minimum is None else f.minimum)
    hi = min(hi_raw * f.scale + f.offset, math.inf if f.maximum is None else f.maximum)
    if action.out_of_range:
        above = (f.maximum if f.maximum is not None else hi) + abs(f.scale)
        if f.maximum is None or above > hi_raw * f.scale + f.offset:
            raise _NotApplicable(
                f"DID {entry.name} (0x{entry.did:04X}) of the TCU description "
                f"{description.name!r} has no maximum below what its coding holds, so no value "
                "is out of its range"
            )
        value = above
    else:
        assert action.value is not None
        value = action.value
        if not math.isfinite(value) or not lo <= value <= hi:
            raise ScenarioError(
                f"{where}: {value:g}{unit} is outside DID 0x{entry.did:04X} {entry.name}'s range "
                f"[{lo:g}, {hi:g}]{unit} (TCU description {description.name!r})"
            )
        raw = (value - f.offset) / f.scale
        if abs(raw - round(raw)) > 1e-9 * max(1.0, abs(raw)):
            raise ScenarioError(
                f"{where}: {value:g}{unit} is not a step of DID 0x{entry.did:04X} {entry.name}'s "
                f"resolution {f.scale:g}{unit} (TCU description {description.name!r})"
            )
    return rq.write_did(entry.did, value, LayoutCodec(entry.fields))


# ------------------------------------------------------------------ calibrated windows
def _window(window: CalibratedWindow, description: TcuDescription) -> tuple[int, int]:
    """(start_ns, end_ns) of a window that follows the TCU's calibration."""
    if window.kind in ("aging", "before_aging"):
        return _aging_window(window, description)
    _needs(description.lacks_dtc(window.fault_class))
    entries = description.dtcs_for(window.fault_class)
    attribute = "heal_ms" if window.kind == "heal" else "debounce_ms"
    times = []
    for d in entries:
        value = getattr(d, attribute)
        if value is None:
            raise _NotApplicable(
                f"the TCU description {description.name!r} declares no {attribute} for DTC "
                f"0x{d.number:06X} ({window.fault_class})"
            )
        times.append(round(float(value) * 1e6))
    longest = max(times)
    if window.kind == "below_debounce":
        assert window.fault_end_ns is not None
        lasted = window.fault_end_ns - window.fault_start_ns
        if lasted + window.budget_ns >= min(times):
            raise _NotApplicable(
                f"fault {window.fault!r} lasts {format_number(lasted / 1e6)} ms (+ "
                f"{format_number(window.budget_ns / 1e6)} ms): not shorter than the debounce_ms "
                f"({format_number(min(times) / 1e6)} ms) the TCU description "
                f"{description.name!r} declares for {window.fault_class}"
            )
        end = window.end_ns if window.end_ns is not None else window.run_end_ns
        return window.fault_start_ns, end
    if window.kind == "debounce":
        start = window.fault_start_ns
        end = min(start + longest + window.budget_ns, window.run_end_ns)
        return start, end
    assert window.fault_end_ns is not None
    start = window.fault_end_ns + longest + window.budget_ns
    end = window.end_ns if window.end_ns is not None else window.run_end_ns
    if start >= end:
        raise _NotApplicable(
            f"the window opens after the fault's end + the TCU's {attribute} "
            f"({format_number(longest / 1e6)} ms) + {format_number(window.budget_ns / 1e6)} ms "
            f"= {start / _NS:g} s, past its end ({end / _NS:g} s)"
        )
    return start, end


def _aging_window(window: CalibratedWindow, description: TcuDescription) -> tuple[int, int]:
    _needs(description.lacks_aging())
    assert description.diagnostics is not None and window.fault_end_ns is not None
    cycles = description.diagnostics.aging_cycles
    assert cycles is not None
    # the cycle with the fault ends at the first ignition off after it; `cycles` more
    # cycles without it age the DTC out at the end of the last one
    offs = [t for t in window.ignition_offs if t >= window.fault_end_ns]
    aged_ns = offs[cycles] if len(offs) > cycles else None
    if window.kind == "before_aging":
        assert window.start_ns is not None
        end = window.run_end_ns if aged_ns is None else aged_ns - window.budget_ns
        if end <= window.start_ns:
            raise _NotApplicable(
                f"the TCU description {description.name!r} ages a DTC out after {cycles} "
                f"operation cycles, before the window's start ({window.start_ns / _NS:g} s)"
            )
        return window.start_ns, end
    if aged_ns is None:
        raise _NotApplicable(
            f"the TCU description {description.name!r} ages a DTC out after {cycles} operation "
            f"cycles without the fault; the scenario's timeline ends {max(len(offs) - 1, 0)} "
            "cycles after it"
        )
    start = aged_ns + window.budget_ns
    end = window.end_ns if window.end_ns is not None else window.run_end_ns
    if start >= end:
        raise _NotApplicable(
            f"the DTC ages out at {aged_ns / _NS:g} s (aging_cycles {cycles}); the window "
            f"ends at {end / _NS:g} s"
        )
    return start, end
