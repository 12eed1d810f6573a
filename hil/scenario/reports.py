"""Outputs written from a finished run: summary.json, JUnit XML, events, plots, console text.

Like OpenHTF's output callbacks these only read the plain :class:`RunResult` record; the runner
calls :func:`write_reports` inside its temporary folder, so each file is complete or absent.
``summary.json`` is sorted and rounded (see :mod:`hil.scenario.metrics`), so two virtual runs of
the same scenario and seed give the same ``metrics`` bytes; wall-clock figures live only under
``timing``.
"""

from __future__ import annotations

import csv
import heapq
import json
import math
import re
import shutil
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from hil.can.event_log import EventLog
from hil.can.event_spool import read_spool
from hil.can.supervision import SupervisionEvent
from hil.faults import CanFault
from hil.uds.tester import Exchange

from .measurements import Measurement, format_number
from .model import TcuSpec
from .runner import (
    EVENTS_CSV,
    JUNIT_XML,
    SCENARIO_COPY,
    SUMMARY_JSON,
    TRACE_CSV,
    RunResult,
)

__all__ = [
    "checks_count_text",
    "format_result",
    "html_extras",
    "summary_text",
    "supervision_lines",
    "value_text",
    "write_events_csv",
    "write_junit",
    "write_reports",
    "write_summary",
]


def write_reports(
    result: RunResult, folder: Path, *, plots: bool = True, can_log: str = "can.blf"
) -> list[str]:
    """Write every report of ``result`` into ``folder``; the file names written."""
    write_summary(result, folder / SUMMARY_JSON)
    write_junit(result, folder / JUNIT_XML)
    _write_events(result, folder / EVENTS_CSV)
    if result.scenario.source:  # the text loaded at the start, not the file as it is now
        (folder / SCENARIO_COPY).write_text(result.scenario.source, encoding="utf-8")
    else:
        shutil.copyfile(result.scenario.path, folder / SCENARIO_COPY)
    files = [SUMMARY_JSON, JUNIT_XML, EVENTS_CSV, SCENARIO_COPY, can_log, TRACE_CSV]
    if plots:
        from .plots import plot_run

        files += plot_run(folder / TRACE_CSV, folder, plot_info(result))
    return sorted(files)


def plot_info(result: RunResult) -> Any:
    """The title facts and shaded windows of ``result``'s plots."""
    from .plots import PlotInfo

    s = result.scenario
    faults = tuple(
        (
            f.window.start_ns / 1e9,
            None if f.window.end_ns is None else f.window.end_ns / 1e9,
            f.label or f.kind,
        )
        for f in s.faults
    )
    periods = tuple(
        (p.start_ns / 1e9, None if p.end_ns is None else p.end_ns / 1e9, p.message)
        for p in result.invalid_periods
    )
    failed = tuple(m.name for m in result.failed_checks)
    if not result.supervision_passed:
        failed += ("supervision",)
    return PlotInfo(
        scenario=s.name,
        tcu=tcu_label(s.tcu),
        verdict="PASSED" if result.passed else "FAILED",
        failed=failed,
        shifts=result.metrics.get("shifts", []),
        fault_windows=faults,
        invalid_periods=periods,
    )


def tcu_label(tcu: TcuSpec) -> str:
    """The TCU as a title names it: the kind, and a reference TCU's calibration by its name.

    A calibration given as a file is resolved to an absolute path; a campaign variant's lives in
    a temporary folder (``/tmp/hil-v0003-.../input/cal.yaml``) that is gone when anyone reads the
    plot, so the title keeps the file name only.
    """
    if tcu.kind != "reference":
        return tcu.kind
    calibration = tcu.calibration
    if calibration.endswith((".yaml", ".yml")) or "/" in calibration:
        calibration = Path(calibration).name
    return f"reference ({calibration})"


def html_extras(result: RunResult) -> list[dict[str, Any]]:
    """pytest-html extras of a run: a verdict and checks table, then each plot (inline PNG)."""
    import base64
    import html

    from pytest_html import extras

    s = result.scenario
    verdict = "PASSED" if result.passed else "FAILED"
    colour = "#1a7f37" if result.passed else "#cf222e"
    rows = "".join(
        f"<tr><td>{_MARKS[m.status] if m.passed is not False else '<b>FAIL</b>'}</td>"
        f"<td>{html.escape(m.name)}</td>"
        f"<td>{html.escape(value_text(m))}</td><td>{html.escape(m.limit)}</td>"
        f"<td>{html.escape(m.detail)}</td></tr>"
        for m in result.checks
    )
    periods = "".join(
        f"<li>{'expected' if p.expected else '<b>NOT DECLARED</b>'}: {html.escape(p.text())}"
        + (f" ({html.escape(p.expected_by)})" if p.expected else "")
        + "</li>"
        for p in result.invalid_periods
    )
    tcu = tcu_label(s.tcu)
    text = (
        f"<div><h3 style='color:{colour}'>scenario {html.escape(s.name)}: {verdict}</h3>"
        f"<p>TCU {html.escape(tcu)}, seed {s.seed}, {result.timing.get('sim_time_s')} s "
        f"{result.timing.get('mode')}; run folder {html.escape(str(result.folder))}</p>"
        "<table border='1' cellpadding='3' style='border-collapse:collapse'>"
        "<tr><th></th><th>check</th><th>value</th><th>limit</th><th>detail</th></tr>"
        f"{rows}</table>"
        f"<p>supervision: {'passed' if result.supervision_passed else '<b>FAILED</b>'}"
        f"{'<ul>' + periods + '</ul>' if periods else ' (no invalid period)'}</p></div>"
    )
    out: list[dict[str, Any]] = [extras.html(text)]
    folder = result.folder
    if folder is not None:
        for name in sorted(result.files):
            if name.endswith(".png"):
                data = base64.b64encode((folder / name).read_bytes()).decode("ascii")
                out.append(extras.png(data, name=f"{s.name}: {name}"))
    return out


def summary_text(result: RunResult) -> str:
    """summary.json's text: sorted keys, no NaN, a final newline."""
    return json.dumps(_clean(result.summary()), indent=2, sort_keys=True, allow_nan=False) + "\n"


def write_summary(result: RunResult, path: Path) -> None:
    path.write_text(summary_text(result), encoding="utf-8")


def _clean(value: Any) -> Any:
    """NaN and infinities become null (JSON has neither)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


def write_junit(result: RunResult, path: Path) -> None:
    """One ``<testsuite>`` per scenario, one ``<testcase>`` per check (failures named)."""
    s = result.scenario
    summary = result.summary()
    failures = len(result.failed_checks) + (0 if result.supervision_passed else 1)
    skipped = len(result.not_applicable_checks)
    suites = ET.Element("testsuites")
    suite = ET.SubElement(
        suites,
        "testsuite",
        name=f"dct-hil.{s.name}",
        tests=str(len(result.checks) + 1),
        failures=str(failures),
        errors="0",
        skipped=str(skipped),
        time=str(result.timing.get("wall_time_s", 0)),
    )
    props = ET.SubElement(suite, "properties")
    for key, value in (
        ("scenario_file", str(s.path)),
        ("scenario_sha256", str(summary.get("scenario_sha256"))),
        ("seed", str(s.seed)),
        ("tcu", s.tcu.kind),
        ("tcu_name", str(summary["tcu"].get("name"))),
        ("tcu_version", str(summary["tcu"].get("version"))),
        ("dct_hil_version", str(summary.get("dct_hil_version"))),
        ("mode", str(result.timing.get("mode"))),
        ("sim_time_s", str(result.timing.get("sim_time_s"))),
    ):
        ET.SubElement(props, "property", name=key, value=value)
    for m in result.checks:
        case = ET.SubElement(
            suite, "testcase", classname=f"scenario.{s.name}", name=m.name, time="0"
        )
        if m.passed is None:  # not applicable: a skip naming the missing declaration
            ET.SubElement(case, "skipped", message=f"not applicable: {m.detail}")
        elif not m.passed:
            failure = ET.SubElement(case, "failure", message=_check_line(m), type="CheckFailed")
            failure.text = m.detail or _check_line(m)
    _junit_supervision(suite, result)
    for element in suites.iter():  # well-formed whatever the check names hold
        element.attrib = {k: _xml_text(v) for k, v in element.attrib.items()}
        if element.text:
            element.text = _xml_text(element.text)
    ET.indent(suites)
    ET.ElementTree(suites).write(path, encoding="utf-8", xml_declaration=True)


def _junit_supervision(suite: ET.Element, result: RunResult) -> None:
    """The ``supervision`` test case: fails on an undeclared invalid period; lists them all."""
    case = ET.SubElement(
        suite, "testcase", classname=f"scenario.{result.scenario.name}", name="supervision"
    )
    unexpected = result.unexpected_periods
    if unexpected:
        more = result.unexpected_count - len(unexpected)
        more_text = f" (+{more} more, not listed)" if more else ""
        failure = ET.SubElement(
            case,
            "failure",
            message="TCU messages invalid at the bench, not declared: "
            + "; ".join(p.text() for p in unexpected)
            + more_text,
            type="SupervisionFailed",
        )
        failure.text = "\n".join(p.text() for p in unexpected) + more_text
    if result.invalid_periods:
        out = ET.SubElement(case, "system-out")
        out.text = "\n".join(
            p.text() + (f" expected: {p.expected_by}" if p.expected else " NOT DECLARED")
            for p in result.invalid_periods
        )
        if result.periods_not_listed:
            out.text += f"\n(+{result.periods_not_listed} more invalid periods, not listed)"


def supervision_lines(result: RunResult, *, max_periods: int = 5) -> list[str]:
    """Console lines naming the invalid periods (undeclared ones first)."""
    periods = result.invalid_periods
    if not periods:
        return []
    unexpected = result.unexpected_periods
    expected = [p for p in periods if p.expected]
    n_unexpected = result.unexpected_count
    n_expected = len(periods) + result.periods_not_listed - n_unexpected
    lines = []
    if unexpected:
        shown = ", ".join(p.text() for p in unexpected[:max_periods])
        more = f" (+{n_unexpected - max_periods} more)" if n_unexpected > max_periods else ""
        lines.append(f"  FAIL  supervision: TCU messages invalid, not declared: {shown}{more}")
    if expected:
        shown = ", ".join(f"{p.text()} [{p.expected_by}]" for p in expected[:max_periods])
        more = f" (+{n_expected - max_periods} more)" if n_expected > max_periods else ""
        lines.append(f"  supervision: expected invalid periods: {shown}{more}")
    return lines


# Characters XML 1.0 cannot hold at all, not even as &#...; references: C0 controls other than
# tab/newline/return, lone surrogates, U+FFFE and U+FFFF.
_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]")


def _xml_text(text: str) -> str:
    """``text`` with every character XML cannot hold written as a ``\\uXXXX`` escape."""
    return _NOT_XML.sub(lambda m: f"\\u{ord(m.group()):04x}", text)


EVENTS_COLUMNS = (
    "time_s",
    "bus",
    "message",
    "valid",
    "reason",
    "request",
    "response",
    "latency_ms",
    "final_latency_ms",
)


def _write_events(result: RunResult, path: Path) -> None:
    """events.csv of ``result``: from the run's spool (every event, streamed), or from
    ``result.events`` for a result without one."""
    bus = result.scenario.diagnostics.bus if result.scenario.diagnostics else ""
    faults = can_faults(result.scenario.faults)
    if result.events_spool is not None:
        log = result.event_log
        write_events_csv(
            path,
            read_spool(result.events_spool),
            result.uds_exchanges,
            bus,
            ordered=log.ordered if log is not None else False,
            faults=faults,
        )
    else:
        write_events_csv(
            path, result.events, result.uds_exchanges, bus, ordered=False, faults=faults
        )


def can_faults(faults: Iterable[object]) -> tuple[CanFault, ...]:
    """The scenario's CAN faults (the ones that name a message or a bus), in scenario order."""
    return tuple(f for f in faults if isinstance(f, CanFault))


def write_events_csv(
    path: Path,
    events: Iterable[SupervisionEvent],
    exchanges: Sequence[Exchange],
    diagnostics_bus: str,
    *,
    ordered: bool,
    faults: Sequence[CanFault] = (),
) -> None:
    """Supervision events, every UDS exchange (``message`` UDS, ``valid`` 1 for a positive
    or suppressed response, ``reason`` the outcome, then the request, the responses and the
    latencies), and the start and end of every CAN fault (``message`` ``FAULT LABEL``, ``valid``
    empty, ``reason`` ``start drop; scenario ENG_1, matrix Motor_20``: where a library name
    landed), in time order (faults, then events, then exchanges at the same time, each kind in
    its own order).

    ``ordered``: the events come in non-decreasing time (the bench's do), so they are streamed
    through in constant memory; otherwise they are read into memory and sorted."""
    uds = sorted(
        (_exchange_row(x, diagnostics_bus, i) for i, x in enumerate(exchanges)),
        key=lambda r: (r[0], r[1]),
    )
    supervision: Iterable[tuple[int, int, tuple[str, ...]]] = _event_rows(events)
    if not ordered:
        supervision = sorted(supervision, key=lambda r: (r[0], r[1]))
    fault_rows = sorted(_fault_rows(faults), key=lambda r: (r[0], r[1]))
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(EVENTS_COLUMNS)
        for _, _, row in heapq.merge(fault_rows, supervision, uds, key=lambda r: (r[0], r[1])):
            writer.writerow(row)


def _fault_rows(faults: Sequence[CanFault]) -> Iterator[tuple[int, int, tuple[str, ...]]]:
    """(time, sort index, row) of each CAN fault's start and end (before events at a time):
    ``message`` ``FAULT`` and its label (the rows of a message stay its supervision's), the
    matrix's message and signal in ``reason``."""
    for i, fault in enumerate(faults):
        named, landed = fault.named or fault.message, fault.message
        if fault.signal is not None:
            named = f"{named}.{fault.named_signal or fault.signal}"
            landed = f"{landed}.{fault.signal}"
        where = f"; scenario {named}, matrix {landed}" if landed is not None else ""
        message = "FAULT" + (f" {fault.label}" if fault.label else "")
        start = (f"{fault.window.start_ns / 1e9:.6f}", fault.bus, message, "")
        yield (
            fault.window.start_ns,
            -(1 << 63) + 2 * i,
            (*start, f"start {fault.kind}{where}", "", "", "", ""),
        )
        if fault.window.end_ns is not None:
            end = (f"{fault.window.end_ns / 1e9:.6f}", fault.bus, message, "")
            yield (
                fault.window.end_ns,
                -(1 << 63) + 2 * i + 1,
                (*end, f"end {fault.kind}{where}", "", "", "", ""),
            )


def _event_rows(events: Iterable[SupervisionEvent]) -> Iterator[tuple[int, int, tuple[str, ...]]]:
    """(time, sort index, row) of each event; the index keeps events before exchanges."""
    for i, e in enumerate(events):
        reason = getattr(e.reason, "value", e.reason)
        row = (f"{e.time_ns / 1e9:.6f}", e.bus, e.message, str(int(e.valid)), str(reason))
        yield e.time_ns, -(1 << 62) + i, (*row, "", "", "", "")


def _exchange_row(x: Exchange, bus: str, i: int) -> tuple[int, int, tuple[str, ...]]:
    t = x.sent_ns if x.sent_ns is not None else x.queued_ns
    ok = x.outcome in ("positive", "suppressed")
    responses = " | ".join(p.hex(" ").upper() for _, p in x.responses)
    row: tuple[str, ...] = (
        f"{t / 1e9:.6f}",
        bus,
        "UDS" + (f" {x.label}" if x.label else ""),
        str(int(ok)),
        x.describe(),
        x.request.hex(" ").upper(),
        responses,
        "" if x.latency_ms is None else f"{x.latency_ms:.3f}",
        "" if x.final_latency_ms is None else f"{x.final_latency_ms:.3f}",
    )
    return t, i, row


def _event_log(result: RunResult) -> EventLog:
    """The run's event counts (counted from ``result.events`` for a result without a log)."""
    if result.event_log is not None:
        return result.event_log
    log = EventLog(window=0)
    log.extend(result.events)
    return log


_MARKS = {"passed": "PASS", "failed": "FAIL", "not_applicable": "N/A"}
_VERDICTS = {"passed": "PASSED", "failed": "FAILED", "not_applicable": "NOT APPLICABLE"}


def value_text(m: Measurement) -> str:
    """A measurement's value for people: 4 decimals and the unit, or 'none'."""
    if m.value is None or (isinstance(m.value, float) and math.isnan(m.value)):
        return "none"
    text = format_number(round(m.value, 4))
    return f"{text} {m.unit}" if m.unit else text


def _check_line(m: Measurement) -> str:
    return f"{m.name}: value {value_text(m)}, limit {m.limit}"


def checks_count_text(result: RunResult) -> str:
    """``checks (5/6 passed, 2 not applicable)``: passed out of the applicable ones."""
    na = len(result.not_applicable_checks)
    applicable = len(result.checks) - na
    passed = sum(1 for c in result.checks if c.passed)
    return f"checks ({passed}/{applicable} passed" + (f", {na} not applicable)" if na else ")")


def format_result(result: RunResult, *, max_events: int = 5) -> str:
    """The one-screen result printed at the end of ``hil run``."""
    s = result.scenario
    t = result.timing
    verdict = _VERDICTS[result.status]
    lines = [
        f"scenario {s.name}: {verdict}  ({t.get('sim_time_s')} s {t.get('mode')} in "
        f"{t.get('wall_time_s')} s, x{t.get('realtime_factor')} real time, seed {s.seed}, "
        f"TCU {s.tcu.kind})"
    ]
    if result.not_applicable:
        lines.append(f"  not applicable: {result.not_applicable}")
    m = result.metrics
    parts = []
    for key, label, unit in (
        ("t_0_100_kmh_s", "0-100 km/h", "s"),
        ("t_0_400_m_s", "0-400 m", "s"),
        ("t_0_1000_m_s", "0-1000 m", "s"),
        ("vmax_kmh", "vmax", "km/h"),
        ("peak_accel_mps2", "peak accel", "m/s2"),
        ("distance_m", "distance", "m"),
    ):
        value = m.get(key)
        if value is not None:
            parts.append(f"{label} {value:.2f} {unit}")
    if parts:
        lines.append("  " + " | ".join(parts))
    shifts = m.get("shifts", [])
    if shifts:
        text = [
            f"{sh['from']}-{sh['to']}@{sh['speed_kmh']:.0f}km/h "
            + (f"{sh['duration_s']:.2f}s" if sh["duration_s"] is not None else "open")
            for sh in shifts[:10]
        ]
        more = f" (+{len(shifts) - 10} more)" if len(shifts) > 10 else ""
        lines.append(f"  shifts ({len(shifts)}): " + ", ".join(text) + more)
    loads = [
        f"{name} {bus['load_pct']:.1f} %"
        for name, counts in result.frames.items()
        if isinstance(bus := counts.get("bus"), dict) and bus.get("load_pct") is not None
    ]
    if loads:
        lines.append("  bus load: " + ", ".join(loads))
    lines += supervision_lines(result, max_periods=max_events)
    refused, first = _event_log(result).failed_sends()
    if first is not None:
        (_, _, _, reason), count = first
        lines.append(
            f"  frames the channel refused: {refused} (first at "
            f"{count.first_ns / 1e9:.3f} s: {reason})"
        )
    lines.append("  " + checks_count_text(result) + ":")
    width = max((len(c.name) for c in result.checks), default=10)
    width = min(width, 48)
    for c in result.checks:
        mark = _MARKS[c.status]
        if c.passed is None:
            lines.append(f"    {mark}   {c.name:<{width}}  not applicable: {c.detail}")
            continue
        line = f"    {mark}  {c.name:<{width}}  {value_text(c):>14}   {c.limit}"
        if not c.passed and c.detail:
            line += f"   ({c.detail})"
        lines.append(line)
    if result.folder is not None:
        lines.append(f"  run folder: {result.folder}")
    return "\n".join(lines)
