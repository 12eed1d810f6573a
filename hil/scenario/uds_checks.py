"""Checks through UDS: they ask the TCU as a tester does, so they work for any TCU.

Three kinds (the YAML is in scenarios/README.md, "Diagnostics"):

* :class:`UdsDtcCheck` ``uds_dtc: CLASS`` (a fault class of the library's vocabulary, resolved
  through the TCU description to the TCU's DTCs of that class; the check passes on any of them,
  or ``number:`` names the one expected), ``uds_dtc: NUMBER`` or ``uds_dtc: any`` -- the DTC
  is (``reported: true``, the default) or is not reported with every bit of ``status`` set,
  in the window.  The bench reads DTCs by status
  mask (0x19 0x02) every ``poll_ms`` while the window is open (every read of the timeline counts
  too); with ``snapshot:`` it reads the DTC's snapshot record (0x19 0x04) once the DTC is
  reported and checks each named value against its range.
* :class:`UdsDidCheck` ``uds_did: DID`` -- a statistic (``stat``: last by default) of a DID's
  value, read with 0x22 every ``poll_ms`` in the window, against a limit.
* :class:`UdsResponseCheck` ``uds_response: LABEL`` -- the answer to a labelled timeline
  request: positive, a negative response with the expected NRC, or within P2 (first response)
  and P2* (the final one after a 0x78), P2 and P2* being what the server announced in its last
  session response (ISO 14229-2 defaults 50 ms and 5000 ms before any).

Evaluation (:class:`UdsCheckState`) listens to every exchange the tester completes; the result
of each check is a :class:`~hil.scenario.measurements.Measurement` that names the DTC and the
status seen.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from udsoncan import DidCodec, Response, services

from hil.tcu.dtc import dtc_by_number, iso_text
from hil.uds.description import did_config
from hil.uds.requests import read_dtc_snapshot, status_names
from hil.uds.tester import Exchange, nrc_name

from .measurements import Measurement, Validator, format_number
from .windows import CalibratedWindow

__all__ = [
    "DtcReport",
    "SnapshotLimit",
    "UdsCheck",
    "UdsCheckState",
    "UdsDidCheck",
    "UdsDtcCheck",
    "UdsResponseCheck",
    "decode_dtc_report",
]

_NS = 1_000_000_000
ANY_DTC = 0
"""``uds_dtc: any``: every DTC the TCU reports."""


@dataclass(frozen=True)
class SnapshotLimit:
    did: int
    """The DID number (0 until resolved through the description)."""
    field: str
    """A field of the DID's codec (the name of the description's field; empty until resolved:
    the DID's only field)."""
    low: float
    high: float
    label: str
    key: str | int = ""
    """The DID as the scenario names it: a DID name or a number."""


@dataclass(frozen=True)
class UdsDtcCheck:
    name: str
    dtc: int
    """The 3-byte DTC number (``ANY_DTC``: any; with ``fault_class``, the one expected or 0)."""
    dtc_text: str
    """How reports name it: ``P0746-92 CLUTCH1_PRESSURE_LOW``."""
    status: int
    reported: bool
    start_ns: int
    end_ns: int
    latency: bool = False
    poll_ns: int = 100_000_000
    snapshot: tuple[SnapshotLimit, ...] = ()
    fault_class: str | None = None
    """``uds_dtc: CLASS``: the library's fault class, resolved through the description."""
    numbers: tuple[int, ...] = ()
    """The TCU's DTCs of ``fault_class`` (resolved): the check passes on any of them."""
    didconfig: Mapping[int, DidCodec] | None = None
    """The described DID layouts that decode the snapshot (resolved)."""
    window: CalibratedWindow | None = None
    """A window that follows the TCU's calibration (resolved into start_ns/end_ns)."""

    @property
    def targets(self) -> tuple[int, ...] | None:
        """The DTC numbers the check looks at; None: any DTC."""
        if self.fault_class is not None:
            return (self.dtc,) if self.dtc else self.numbers
        return None if self.dtc == ANY_DTC else (self.dtc,)


@dataclass(frozen=True)
class UdsDidCheck:
    name: str
    did: int
    """The DID number (0 until a DID name is resolved through the description)."""
    field: str
    codec: DidCodec | None
    """The layout (None until resolved through the description)."""
    stat: str
    unit: str
    validator: Validator
    start_ns: int
    end_ns: int
    poll_ns: int = 100_000_000
    key: str | int = ""
    """The DID as the scenario names it (a DID name, or its number)."""


@dataclass(frozen=True)
class UdsResponseCheck:
    name: str
    label: str
    expect: str
    """``positive``, ``nrc`` or ``timing``."""
    nrc: int | None = None


UdsCheck = UdsDtcCheck | UdsDidCheck | UdsResponseCheck


@dataclass(frozen=True)
class DtcReport:
    """One 0x19 0x02 response: the mask asked for and each DTC's status."""

    time_ns: int
    mask: int
    statuses: dict[int, int]


def decode_dtc_report(exchange: Exchange) -> DtcReport | None:
    """The DTCs and statuses of a positive 0x19 0x02 exchange (udsoncan parses it)."""
    req, final = exchange.request, exchange.final
    if len(req) != 3 or req[0] != 0x19 or req[1] != 0x02 or final is None or final[0] != 0x59:
        return None
    response = Response.from_payload(final)
    services.ReadDTCInformation.interpret_response(response, 0x02)
    data = response.service_data
    assert data is not None
    statuses = {d.id: d.status.get_byte_as_int() for d in data.dtcs}  # type: ignore[attr-defined]
    return DtcReport(exchange.done_ns or 0, req[2], statuses)


def _status_text(status: int) -> str:
    names = status_names(status)
    return f"0x{status:02X} ({', '.join(names) if names else 'no bit set'})"


def dtc_label(number: int) -> str:
    """``P0746-92 (0x074692) CLUTCH1_PRESSURE_LOW`` (the name when the reference TCU has it)."""
    code = dtc_by_number(number)
    text = f"{iso_text(number)} (0x{number:06X})"
    return f"{text} {code.name}" if code is not None else text


def _window(start_ns: int, end_ns: int) -> str:
    start, end = format_number(round(start_ns / _NS, 6)), format_number(round(end_ns / _NS, 6))
    return f"[{start}, {end}] s"


def _s(t_ns: int | None) -> str:
    return "?" if t_ns is None else f"{t_ns / _NS:.3f} s"


@dataclass
class _DtcTally:
    check: UdsDtcCheck
    reads: int = 0
    first_hit_ns: int | None = None
    hit_status: int | None = None
    last_status: int | None = None
    last_status_ns: int | None = None
    snapshot_values: dict[str, float] | None = None
    snapshot_error: str = ""
    snapshot_exchange: Exchange | None = None
    """The snapshot read this check asked for: only its answer judges the snapshot (a later
    read, after a clear say, answers another question)."""
    hit_dtc: int | None = None
    """With ``uds_dtc: any``: the DTC that was reported."""


@dataclass
class _DidTally:
    check: UdsDidCheck
    values: list[float] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


class UdsCheckState:
    """Feeds the UDS checks from completed exchanges; :meth:`results` after the run."""

    def __init__(self, checks: tuple[UdsCheck, ...]) -> None:
        self.checks = checks
        self._dtc = [_DtcTally(c) for c in checks if isinstance(c, UdsDtcCheck)]
        self._did = [_DidTally(c) for c in checks if isinstance(c, UdsDidCheck)]
        self._labelled: dict[str, Exchange] = {}
        self.reports: list[DtcReport] = []

    # ------------------------------------------------------------------ what the driver asks
    def open_dtc_checks(self, t_ns: int) -> list[UdsDtcCheck]:
        """DTC checks whose window is open at ``t_ns`` and not decided yet."""
        return [
            t.check
            for t in self._dtc
            if t.check.start_ns <= t_ns <= t.check.end_ns
            and not (t.check.reported and t.first_hit_ns is not None)
        ]

    def open_did_checks(self, t_ns: int) -> list[UdsDidCheck]:
        return [t.check for t in self._did if t.check.start_ns <= t_ns <= t.check.end_ns]

    def ask_snapshots(self, submit: Callable[[bytes], Exchange]) -> None:
        """Submit the snapshot read (0x19 0x04, every record) of each check that has seen its
        DTC and still needs the snapshot; each check asks once and keeps its exchange."""
        for t in self._dtc:
            if t.check.snapshot and t.first_hit_ns is not None and t.snapshot_exchange is None:
                number = t.hit_dtc if t.hit_dtc is not None else t.check.dtc
                assert number is not None
                t.snapshot_exchange = submit(read_dtc_snapshot(number, 0xFF))

    # ------------------------------------------------------------------ exchanges
    def on_exchange(self, exchange: Exchange) -> None:
        if exchange.label:
            self._labelled.setdefault(exchange.label, exchange)
        report = decode_dtc_report(exchange) if exchange.outcome == "positive" else None
        if report is not None:
            self.reports.append(report)
            self._dtc_report(report)
        self._snapshot(exchange)
        self._did_value(exchange)

    def _dtc_report(self, report: DtcReport) -> None:
        t = report.time_ns
        for tally in self._dtc:
            c = tally.check
            if not c.start_ns <= t <= c.end_ns:
                continue
            # a "not reported" check learns only from reads whose mask covers its bits
            if not c.reported and c.status & report.mask != c.status:
                continue
            tally.reads += 1
            targets = c.targets
            # the first DTC (of those looked at) with every bit asked, else any reported one
            seen = [(n, s) for n, s in report.statuses.items() if targets is None or n in targets]
            hits = [(n, s) for n, s in seen if s & c.status == c.status]
            if hits and tally.first_hit_ns is None:
                tally.hit_dtc = hits[0][0]
            status = hits[0][1] if hits else (seen[0][1] if seen else None)
            if status is None:
                continue
            tally.last_status, tally.last_status_ns = status, t
            if status & c.status == c.status and tally.first_hit_ns is None:
                tally.first_hit_ns, tally.hit_status = t, status

    def _snapshot(self, exchange: Exchange) -> None:
        tallies = [t for t in self._dtc if t.snapshot_exchange is exchange]
        if not tallies:
            return
        values: dict[str, float] = {}
        error = ""
        if exchange.outcome != "positive" or exchange.final is None:
            error = f"snapshot read failed: {exchange.describe()}"
        else:
            described = tallies[0].check.didconfig
            config = dict(described) if described is not None else dict(did_config())
            try:
                response = Response.from_payload(exchange.final)
                services.ReadDTCInformation.interpret_response(
                    response,
                    0x04,
                    didconfig=config,  # type: ignore[arg-type]
                )
                data = response.service_data
                assert data is not None
                for dtc in data.dtcs:  # type: ignore[attr-defined]
                    for snap in dtc.snapshots:
                        decoded = snap.data
                        if isinstance(decoded, dict):
                            for key, value in decoded.items():
                                values[f"{snap.did}.{key}"] = float(value)
            except Exception as exc:  # a server answering nonsense: the check says so
                error = f"snapshot undecodable: {exc}"
            if not values and not error:
                error = "the TCU returned no snapshot record"
        for tally in tallies:
            tally.snapshot_values = values
            tally.snapshot_error = error

    def _did_value(self, exchange: Exchange) -> None:
        req = exchange.request
        if len(req) != 3 or req[0] != 0x22:
            return
        did = int.from_bytes(req[1:3], "big")
        for tally in self._did:
            c = tally.check
            if c.did != did or not c.start_ns <= (exchange.done_ns or 0) <= c.end_ns:
                continue
            final = exchange.final
            if exchange.outcome != "positive" or final is None:
                tally.errors.append(exchange.describe())
                continue
            assert c.codec is not None  # resolved before the run
            try:
                payload = final[3 : 3 + len(c.codec)]
                decoded = c.codec.decode(payload)
                value = decoded[c.field] if isinstance(decoded, dict) else decoded
                if isinstance(value, (tuple, list)):
                    value = value[0]
                tally.values.append(float(value))
            except Exception as exc:
                tally.errors.append(f"undecodable: {exc}")

    # ------------------------------------------------------------------ results
    def results(self) -> dict[str, Measurement]:
        out: dict[str, Measurement] = {}
        for tally in self._dtc:
            out[tally.check.name] = self._dtc_result(tally)
        for did_tally in self._did:
            out[did_tally.check.name] = self._did_result(did_tally)
        for c in self.checks:
            if isinstance(c, UdsResponseCheck):
                out[c.name] = self._response_result(c)
        return out

    def _dtc_result(self, t: _DtcTally) -> Measurement:
        c = t.check
        window = _window(c.start_ns, c.end_ns)
        wanted = _status_text(c.status)
        seen = (
            f"last status seen {_status_text(t.last_status)} at {_s(t.last_status_ns)}"
            if t.last_status is not None
            else "not reported at all"
        )
        if t.reads == 0:
            limit = f"{c.dtc_text} {'' if c.reported else 'not '}reported with {wanted} in {window}"
            return Measurement(c.name, "", None, limit, False, "no DTC read in the window")
        if not c.reported:
            passed = t.first_hit_ns is None
            limit = f"{c.dtc_text} not reported with {wanted} in {window}"
            which = c.dtc_text
            if t.hit_dtc is not None and c.targets != (t.hit_dtc,):
                which = dtc_label(t.hit_dtc)
            detail = (
                f"{t.reads} reads"
                if passed
                else f"{which} reported with status {_status_text(t.hit_status or 0)} "
                f"at {_s(t.first_hit_ns)}"
            )
            return Measurement(c.name, "", 0.0 if passed else 1.0, limit, passed, detail)
        limit = f"{c.dtc_text} reported with {wanted}"
        if c.latency:
            within = (c.end_ns - c.start_ns) / 1e6
            limit += f" within {format_number(round(within, 3))} ms"
        else:
            limit += f" in {window}"
        if t.first_hit_ns is None:
            detail = f"{c.dtc_text} never reported with {wanted} ({t.reads} reads; {seen})"
            return Measurement(c.name, "ms" if c.latency else "s", None, limit, False, detail)
        value = (t.first_hit_ns - c.start_ns) / 1e6 if c.latency else t.first_hit_ns / _NS
        unit = "ms" if c.latency else "s"
        detail = f"status {_status_text(t.hit_status or 0)} at {_s(t.first_hit_ns)}"
        if t.hit_dtc is not None and c.targets != (t.hit_dtc,):
            detail = f"{dtc_label(t.hit_dtc)} " + detail
        passed = True
        if c.snapshot:
            limit += "; snapshot " + ", ".join(
                f"{s.label} in [{format_number(s.low)}, {format_number(s.high)}]"
                for s in c.snapshot
            )
            if t.snapshot_values is None:
                passed, detail = False, detail + "; the snapshot was never read"
            elif t.snapshot_error:
                passed, detail = False, detail + "; " + t.snapshot_error
            else:
                shown = []
                for s in c.snapshot:
                    v = t.snapshot_values.get(f"{s.did}.{s.field}")
                    ok = v is not None and s.low <= v <= s.high
                    passed = passed and ok
                    shown.append(
                        f"{s.label} {'missing' if v is None else format_number(round(v, 3))}"
                    )
                detail += "; snapshot " + ", ".join(shown)
        return Measurement(c.name, unit, value, limit, passed, detail)

    def _did_result(self, t: _DidTally) -> Measurement:
        c = t.check
        limit = c.validator.describe(c.unit)
        if not t.values:
            why = "; ".join(t.errors[:3]) if t.errors else "no read of the DID in the window"
            return Measurement(c.name, c.unit, None, limit, False, f"0x{c.did:04X}: {why}")
        v = t.values
        value = {
            "last": v[-1],
            "first": v[0],
            "min": min(v),
            "max": max(v),
            "mean": sum(v) / len(v),
        }[c.stat]
        detail = f"{c.stat} of DID 0x{c.did:04X} {c.field} over {len(v)} reads"
        return Measurement(c.name, c.unit, value, limit, c.validator.check(value), detail)

    def _response_result(self, c: UdsResponseCheck) -> Measurement:
        exchange = self._labelled.get(c.label)
        if exchange is None:
            limit = {"positive": "positive response", "nrc": f"NRC 0x{c.nrc or 0:02X}"}.get(
                c.expect, "within P2/P2*"
            )
            return Measurement(c.name, "", None, limit, False, f"request {c.label!r} never sent")
        seen = exchange.describe()
        if c.expect == "positive":
            passed = exchange.outcome in ("positive", "suppressed")
            return Measurement(c.name, "", None, "positive response", passed, seen)
        if c.expect == "nrc":
            assert c.nrc is not None
            limit = f"NRC 0x{c.nrc:02X} {nrc_name(c.nrc)}"
            nrc = exchange.nrc
            passed = nrc == c.nrc
            return Measurement(c.name, "", None if nrc is None else float(nrc), limit, passed, seen)
        first, final = exchange.latency_ms, exchange.final_latency_ms
        limit = (
            f"first response within P2 {format_number(exchange.p2_ms)} ms, final within P2* "
            f"{format_number(exchange.p2_star_ms)} ms after a 0x78"
        )
        if first is None or final is None:
            return Measurement(c.name, "ms", first, limit, False, f"no final response ({seen})")
        passed = first <= exchange.p2_ms and (
            final <= exchange.p2_star_ms if exchange.pending_count else final <= exchange.p2_ms
        )
        detail = (
            f"first {format_number(round(first, 3))} ms, final {format_number(round(final, 3))} ms"
            f" after {exchange.pending_count} x 0x78 ({seen})"
        )
        return Measurement(c.name, "ms", first, limit, passed, detail)
