"""Generate the tables of the TCU interface control document from the files they repeat.

``docs/tcu-interface.md`` is written by hand except for the regions between

    <!-- BEGIN GENERATED name -->
    <!-- END GENERATED name -->

which this script fills from the DBCs, the signal map, the vehicle file, the reference TCU's
calibration and two reference runs (``scenarios/launch_and_shift.yaml`` as shipped, and the same
with one bad CRC on ``TCU_CLUTCH_CMD``).  The Scenarios how-to's smoke test
(``docs/howto/scenarios.md``) is such a region too: it is the shipped
``scenarios/launch_and_shift.yaml``, byte for byte.  ``tests/docs/`` regenerates every region
and fails on any difference, so the document cannot drift from the files.

    python tools/gen_tcu_interface.py           # rewrite the regions in place
    python tools/gen_tcu_interface.py --check   # exit 1 and name the stale regions
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import re
import sys
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import can
import yaml

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from a checkout: use this checkout's packages
    sys.path.insert(0, str(ROOT))

from hil.can.codec import BusDatabase, MessageCodec  # noqa: E402
from hil.recorder import VIRTUAL_EPOCH_S  # noqa: E402
from hil.scenario.metrics import metric_info  # noqa: E402
from hil.signal_map import ReceiveMessage, SignalMap, load_signal_map  # noqa: E402
from plant.interface import RAIL_GEARS  # noqa: E402

DOCUMENT = ROOT / "docs" / "tcu-interface.md"
SCENARIOS_PAGE = ROOT / "docs" / "howto" / "scenarios.md"  # the smoke test (was README's)
SIGNAL_MAP = ROOT / "dbc" / "default_map.yaml"
VEHICLE = ROOT / "plant" / "vehicles" / "paper_dsg.yaml"
CALIBRATION = ROOT / "hil" / "tcu" / "calibrations" / "paper_dsg.yaml"
SMOKE_TEST = ROOT / "scenarios" / "launch_and_shift.yaml"

BAD_CRC_AT_S = 4.5
"""When the one-bad-frame run corrupts one TCU_CLUTCH_CMD frame: in 2nd gear, clutch 2 locked,
30 % pedal, between the 1-2 and the 2-3 shift of launch_and_shift."""

_REGION = re.compile(
    r"(<!-- BEGIN GENERATED (?P<name>[a-z0-9-]+) -->\n)"
    r"(?P<body>.*?)"
    r"(<!-- END GENERATED (?P=name) -->)",
    re.DOTALL,
)


class GenerationError(Exception):
    """A region the script does not know, or a source file it cannot use."""


# ============================================================================ sources
@dataclass(frozen=True)
class Sources:
    """Every file the generated regions repeat (paths, so a test can point at copies)."""

    signal_map: Path = SIGNAL_MAP
    vehicle: Path = VEHICLE
    calibration: Path = CALIBRATION
    smoke_test: Path = SMOKE_TEST


class Context:
    """The loaded sources, and the reference runs (made once, on first use)."""

    def __init__(self, sources: Sources = Sources()) -> None:
        self.sources = sources

    @cached_property
    def map(self) -> SignalMap:
        return load_signal_map(self.sources.signal_map)

    @cached_property
    def vehicle(self) -> dict[str, Any]:
        data = yaml.safe_load(self.sources.vehicle.read_text(encoding="utf-8"))
        assert isinstance(data, dict)
        return data

    @cached_property
    def vehicle_comments(self) -> dict[tuple[str, str], str]:
        return yaml_comments(self.sources.vehicle.read_text(encoding="utf-8"))

    @cached_property
    def calibration(self) -> dict[str, Any]:
        data = yaml.safe_load(self.sources.calibration.read_text(encoding="utf-8"))
        assert isinstance(data, dict)
        return data

    @cached_property
    def reference_run(self) -> Run:
        """launch_and_shift as shipped, traced every millisecond."""
        return run_reference(self.sources.smoke_test.read_text(encoding="utf-8"), faults="")

    @cached_property
    def bad_crc_run(self) -> Run:
        """The same run with one TCU_CLUTCH_CMD frame's CRC corrupted at BAD_CRC_AT_S."""
        fault = (
            "faults:\n"
            f"  - {{can: bad_crc, message: TCU_CLUTCH_CMD, start_s: {BAD_CRC_AT_S}, "
            "duration_s: 0.005, label: one bad CRC}\n"
        )
        return run_reference(self.sources.smoke_test.read_text(encoding="utf-8"), faults=fault)

    def vehicle_value(self, section: str, key: str) -> Any:
        return self.vehicle[section][key]


def yaml_comments(text: str) -> dict[tuple[str, str], str]:
    """``(section, key) -> comment`` for the ``key: value  # comment`` lines of a two-level
    YAML file (the vehicle file's source tags: T1, T2, issue, assumed ...)."""
    out: dict[tuple[str, str], str] = {}
    section = ""
    for line in text.splitlines():
        top = re.match(r"^([a-z_0-9]+):", line)
        if top:
            section = top.group(1)
            continue
        m = re.match(r"^  ([a-z_0-9]+):[^#]*#\s*(.*)$", line)
        if m and section:
            out[(section, m.group(1))] = m.group(2).strip()
    return out


# ============================================================================ reference runs
@dataclass(frozen=True)
class Run:
    """A finished reference run: the trace (1 ms rows), the frames of the BLF and the events."""

    trace: dict[str, list[float]]
    frames: list[tuple[float, int, dict[str, float]]]
    """(bench time s, frame id, decoded signals) of every frame the bench logged."""
    events: list[dict[str, str]]
    summary: dict[str, Any]

    def column(self, name: str) -> list[float]:
        return self.trace[name]

    def index_at(self, t_s: float) -> int:
        times = self.trace["time_s"]
        i = round(t_s / (times[1] - times[0]))
        return max(0, min(len(times) - 1, i))

    def signal_frames(self, message_id: int) -> list[tuple[float, dict[str, float]]]:
        return [(t, values) for t, fid, values in self.frames if fid == message_id]


def run_reference(scenario_text: str, *, faults: str) -> Run:
    """Run a copy of the smoke test in virtual time with a 1 ms trace (and ``faults``)."""
    import json

    from hil.scenario.loader import load_scenario
    from hil.scenario.runner import CAN_LOG, EVENTS_CSV, SUMMARY_JSON, TRACE_CSV, RunOptions
    from hil.scenario.runner import run_scenario as run

    text = re.sub(r"^faults:.*?(?=^\S)", "", scenario_text, flags=re.DOTALL | re.MULTILINE)
    text = re.sub(r"^trace_ms:.*\n", "", text, flags=re.MULTILINE)
    text = text.replace("\ntimeline:", f"\ntrace_ms: 1\n{faults}timeline:", 1)
    with tempfile.TemporaryDirectory(prefix="gen_tcu_interface-") as tmp:
        source = Path(tmp) / "scenario.yaml"
        source.write_text(text, encoding="utf-8")
        scenario = load_scenario(source)
        out = Path(tmp) / "run"
        run(scenario, out, RunOptions(plots=False))
        with (out / TRACE_CSV).open(newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader)
            columns: list[list[float]] = [[] for _ in header]
            for row in reader:
                for col, cell in zip(columns, row, strict=True):
                    col.append(float(cell))
        trace = dict(zip(header, columns, strict=True))
        with (out / EVENTS_CSV).open(newline="") as fh:
            events = list(csv.DictReader(fh))
        summary = json.loads((out / SUMMARY_JSON).read_text())
        frames = _decode_log(out / CAN_LOG)
    return Run(trace=trace, frames=frames, events=events, summary=summary)


def _decode_log(path: Path) -> list[tuple[float, int, dict[str, float]]]:
    smap = load_signal_map(SIGNAL_MAP)
    codecs = {fid: c for bus in smap.buses.values() for fid, c in bus.db.codecs.items()}
    out: list[tuple[float, int, dict[str, float]]] = []
    with can.BLFReader(str(path)) as reader:
        for msg in reader:
            codec = codecs.get(msg.arbitration_id)
            if codec is None or len(msg.data) != codec.length:
                continue
            t = round(msg.timestamp - VIRTUAL_EPOCH_S, 6)
            out.append((t, msg.arbitration_id, codec.decode(bytes(msg.data))))
    return out


# ============================================================================ formatting
def table(header: Sequence[str], rows: Iterable[Sequence[object]]) -> str:
    """A GitHub markdown table (``|`` in cells escaped)."""

    def cell(value: object) -> str:
        return str(value).replace("|", "\\|").replace("\n", " ")

    lines = [
        "| " + " | ".join(cell(h) for h in header) + " |",
        "|" + "|".join("---" for _ in header) + "|",
    ]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def num(value: float, digits: int = 3) -> str:
    """A number as short as it can be without losing ``digits`` significant digits."""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, int) or float(value).is_integer():
        return str(int(value))
    text = f"{value:.{digits}g}"
    return text if "e" not in text else f"{value:.{digits}f}"


def fixed(value: float, decimals: int) -> str:
    text = f"{value:.{decimals}f}"
    return "0" + text[2:] if text.startswith("-0") and float(text) == 0 else text


# ============================================================================ DBC regions
def _direction(bus_map_send: Iterable[str], name: str) -> str:
    return "bench → TCU" if name in bus_map_send else "TCU → bench"


def _e2e_text(codec: MessageCodec) -> str:
    e2e = codec.e2e
    if e2e is None:
        return "none"
    return (
        f"{e2e.profile}, DataID 0x{e2e.data_id:04X}, CRC byte {e2e.crc_byte}, "
        f"counter 0..{e2e.counter_modulo - 1}"
    )


def _timeout_text(codec: MessageCodec) -> str:
    if not codec.cycle_time_ms:
        return "none"
    return f"{codec.timeout_factor * codec.cycle_time_ms} ms ({codec.timeout_factor} cycles)"


def _send_type(codec: MessageCodec) -> str:
    send_type = codec.cantools_message.send_type
    return str(send_type) if send_type else "Cyclic"


def render_buses(ctx: Context) -> str:
    rows = []
    for name, bus in ctx.map.buses.items():
        rows.append(
            (
                f"`{name}`",
                f"`dbc/{bus.db.path.name}`",
                f"{bus.db.bitrate // 1000} kbit/s" if bus.db.bitrate else "not given",
                ", ".join(
                    sorted({"29-bit" if c.is_extended else "11-bit" for c in _codecs(bus.db)})
                ),
                ", ".join(sorted({_order(c) for c in _codecs(bus.db)})),
                len(bus.send),
                len(bus.receive),
            )
        )
    return table(
        ("bus", "DBC", "bitrate", "ids", "byte order", "bench sends", "bench receives"), rows
    )


def _codecs(db: BusDatabase) -> list[MessageCodec]:
    return list(db.codecs.values())


def _order(codec: MessageCodec) -> str:
    orders = {s.byte_order for s in codec.cantools_message.signals}
    return (
        "Intel"
        if orders <= {"little_endian"}
        else "Motorola"
        if orders == {"big_endian"}
        else "mixed"
    )


def render_messages(ctx: Context) -> str:
    rows = []
    for name, bus in ctx.map.buses.items():
        sends = {m.codec.name for m in bus.send}
        receives = {m.codec.name: m for m in bus.receive}
        for codec in sorted(bus.db.codecs.values(), key=lambda c: c.frame_id):
            if codec.name not in sends and codec.name not in receives:
                continue
            rm = receives.get(codec.name)
            rows.append(
                (
                    f"`{codec.name}`",
                    f"0x{codec.frame_id:03X}",
                    name,
                    _direction(sends, codec.name),
                    codec.length,
                    f"{codec.cycle_time_ms} ms" if codec.cycle_time_ms else "none",
                    _send_type(codec),
                    _e2e_text(codec),
                    _timeout_text(codec),
                    _reaction(rm) if rm is not None else "— (the TCU's own reaction)",
                )
            )
    return table(
        (
            "message",
            "id",
            "bus",
            "direction",
            "DLC",
            "cycle",
            "send type",
            "E2E",
            "timeout",
            "bench's reaction while invalid",
        ),
        rows,
    )


_PHYSICAL_EFFECT: Mapping[str, str] = {
    "clutch1_pressure_cmd_bar": "clutch 1 pressure decays to 0 through the valve's dead time "
    "and lag: the clutch opens",
    "clutch2_pressure_cmd_bar": "clutch 2 pressure decays to 0 the same way",
    "rail1_target_mm": "rail 1 fork held where it is",
    "rail2_target_mm": "rail 2 fork held where it is",
    "rail3_target_mm": "rail 3 fork held where it is",
    "rail4_target_mm": "rail 4 fork held where it is",
    "engine_intervention": "intervention released: the engine follows the driver's demand "
    "through its torque lag",
    "engine_torque_request_nm": "no torque request",
}


def _reaction(rm: ReceiveMessage) -> str:
    if all(s.input is None for s in rm.signals):
        return "nothing actuated: the last valid values stay recorded (`" + rm.on_invalid + "`)"
    parts = []
    for s in rm.signals:
        if s.input is None:
            continue
        if rm.on_invalid == "hold":
            parts.append(f"{s.input} keeps its last valid value")
        elif s.safe_quantity is not None:
            parts.append(f"{s.input} = present {s.safe_quantity}")
        else:
            parts.append(f"{s.input} = {num(s.safe_value or 0.0)}")
    return f"`{rm.on_invalid}`: " + "; ".join(parts)


def render_invalid_reactions(ctx: Context) -> str:
    rows = []
    for bus in ctx.map.buses.values():
        for rm in bus.receive:
            actuated = [s for s in rm.signals if s.input is not None]
            if not actuated:
                rows.append((f"`{rm.codec.name}`", "—", rm.on_invalid, "—", "none: observed only"))
                continue
            for s in actuated:
                if rm.on_invalid == "hold":
                    safe = "last valid value"
                elif s.safe_quantity is not None:
                    safe = f"present `{s.safe_quantity}`"
                else:
                    safe = num(s.safe_value or 0.0)
                rows.append(
                    (
                        f"`{rm.codec.name}.{s.signal}`",
                        f"`{s.input}`",
                        rm.on_invalid,
                        safe,
                        _PHYSICAL_EFFECT.get(s.input or "", "—"),
                    )
                )
    return table(
        ("signal", "plant input", "on_invalid", "value while invalid", "physical effect"), rows
    )


def render_signals(ctx: Context) -> str:
    parts = []
    for bus_name, bus in ctx.map.buses.items():
        sends = {m.codec.name: m for m in bus.send}
        receives = {m.codec.name: m for m in bus.receive}
        for codec in sorted(bus.db.codecs.values(), key=lambda c: c.frame_id):
            if codec.name not in sends and codec.name not in receives:
                continue
            message = codec.cantools_message
            direction = _direction(sends, codec.name)
            parts.append(
                f"#### `{codec.name}` (0x{codec.frame_id:03X}, {bus_name} bus, {direction}, "
                f"DLC {codec.length}, "
                + (f"{codec.cycle_time_ms} ms" if codec.cycle_time_ms else "no cycle")
                + ")\n\n"
                + (f"{message.comment}\n\n" if message.comment else "")
            )
            quantities: dict[str, str] = {}
            if codec.name in sends:
                quantities = {s: f"sensor `{q}`" for s, q in sends[codec.name].signals}
            elif codec.name in receives:
                for s in receives[codec.name].signals:
                    quantities[s.signal] = (
                        f"input `{s.input}`" if s.input else f"observed `{s.observe}`"
                    )
            rows = []
            e2e = codec.e2e
            for sig in message.signals:
                lay = codec.layouts[sig.name]
                if e2e is not None and sig.name == e2e.crc_signal:
                    meaning = "E2E CRC-8 (see E2E protection)"
                elif e2e is not None and sig.name == e2e.counter_signal:
                    meaning = f"E2E alive counter 0..{e2e.counter_modulo - 1}, +1 every frame"
                else:
                    meaning = sig.comment or ""
                reserved = _reserved(sig)
                rows.append(
                    (
                        f"`{sig.name}`",
                        f"{sig.start}|{sig.length}"
                        + ("" if sig.byte_order == "little_endian" else " (Motorola)"),
                        "signed" if sig.is_signed else "unsigned",
                        num(sig.scale, 6),
                        num(sig.offset, 6),
                        sig.unit or "",
                        f"{num(sig.minimum, 6)} .. {num(sig.maximum, 6)}"
                        if sig.minimum is not None and sig.maximum is not None
                        else "",
                        reserved,
                        _start_value(sig, lay),
                        _choices(sig, reserved),
                        quantities.get(sig.name, "—"),
                        meaning,
                    )
                )
            parts.append(
                table(
                    (
                        "signal",
                        "start|len",
                        "sign",
                        "factor",
                        "offset",
                        "unit",
                        "range",
                        "Init / Error raw",
                        "start value",
                        "values",
                        "map",
                        "meaning",
                    ),
                    rows,
                )
                + "\n"
            )
    return "".join(parts).rstrip("\n") + "\n"


def _reserved(sig: Any) -> str:
    choices = {str(v): int(k) for k, v in (sig.choices or {}).items()}
    if "Init" in choices and "Error" in choices:
        return f"{choices['Init']} / {choices['Error']}"
    return "—"


def _start_value(sig: Any, lay: Any) -> str:
    raw = lay.init_raw
    if sig.choices and raw in sig.choices:
        return f"{raw} ({sig.choices[raw]})"
    return str(raw)


def _choices(sig: Any, reserved: str) -> str:
    if not sig.choices:
        return ""
    named = [f"{int(k)} {v}" for k, v in sig.choices.items() if str(v) not in ("Init", "Error")]
    return ", ".join(named)


# ============================================================================ plant regions
def render_rails(ctx: Context) -> str:
    sync = ctx.vehicle["synchronisers"]
    rails_cal = ctx.calibration["rails"]
    target = float(rails_cal["engaged_mm"])
    rows = []
    for rail, (neg, pos) in enumerate(RAIL_GEARS, start=1):
        shaft = 1 if rail <= 2 else 2
        rows.append(
            (
                rail,
                f"`Rail{rail}Target` / `Rail{rail}Position`",
                f"{shaft} ({'odd' if shaft == 1 else 'even'}), clutch {shaft}",
                f"{_gear_name(neg)} at −{num(target)} mm",
                f"{_gear_name(pos)} at +{num(target)} mm" if pos else "none (do not command +)",
            )
        )
    text = table(
        ("rail", "signals", "input shaft, clutch", "negative travel", "positive travel"), rows
    )
    fork = float(sync["fork_speed_mm_per_s"])
    text += "\n" + table(
        ("travel |x|", "what the fork does", "source"),
        (
            (
                f"< {num(sync['neutral_band_mm'])} mm",
                "neutral: the other rail of the same shaft may leave neutral (interlock)",
                "synchronisers.neutral_band_mm",
            ),
            (
                f"{num(sync['neutral_band_mm'])} .. {num(sync['sync_point_mm'])} mm",
                "free travel",
                "",
            ),
            (
                f"{num(sync['sync_point_mm'])} mm",
                "blocked at the sync point until the shaft is within "
                f"{num(sync['sync_speed_threshold_rpm'])} rpm of the gear (cone torque "
                f"{num(sync['cone_torque_nm'])} Nm)",
                "synchronisers.sync_point_mm, sync_speed_threshold_rpm, cone_torque_nm",
            ),
            (
                f"≥ {num(sync['engaged_mm'])} mm",
                "engaged: the dogs transmit torque; the gear shows on the shaft",
                "synchronisers.engaged_mm",
            ),
            (
                f"{num(target)} mm",
                "the reference TCU's target (a TCU may use any target ≥ "
                f"{num(sync['engaged_mm'])} mm)",
                "calibration rails.engaged_mm; engaged_threshold_mm "
                f"{num(rails_cal['engaged_threshold_mm'])}",
            ),
            (
                f"{num(sync['end_stop_mm'])} mm",
                "mechanical end stop: a larger target stops here",
                "synchronisers.end_stop_mm",
            ),
        ),
    )
    text += (
        f"\nThe fork servo moves at {num(fork)} mm/s: neutral to engaged "
        f"({num(sync['engaged_mm'])} mm) takes at least "
        f"{num(1000 * sync['engaged_mm'] / fork)} ms, "
        f"neutral to the {num(target)} mm target {num(1000 * target / fork)} ms, plus the time "
        "the blocker holds it at the sync point. A gear whose dogs carry more than "
        f"{num(sync['dog_release_torque_nm'])} Nm cannot be pulled out "
        "(synchronisers.dog_release_torque_nm): open its clutch first.\n"
    )
    return text


def _gear_name(gear: int) -> str:
    return "reverse" if gear == -1 else f"gear {gear}" if gear else "none"


_DYNAMICS: tuple[tuple[str, str, str, str], ...] = (
    ("clutches", "dead_time_s", "s", "pressure command → clutch piston: pure delay (valve, fill)"),
    ("clutches", "lag_s", "s", "then a first-order lag to the commanded pressure"),
    (
        "clutches",
        "torque_gain_nm_per_bar",
        "Nm/bar",
        "torque capacity per bar above the kiss point",
    ),
    ("clutches", "kiss_pressure_bar", "bar", "kiss point: no torque below it"),
    ("clutches", "line_pressure_bar", "bar", "line pressure: the most either clutch gets"),
    ("clutches", "pump_full_speed_rpm", "rpm", "engine speed for full line pressure (less below)"),
    ("clutches", "drag_nm_per_rad_s", "Nm/(rad/s)", "open wet-clutch drag per slip speed"),
    (
        "engine",
        "torque_lag_s",
        "s",
        "first-order lag from torque target (demand, intervention) to crank torque",
    ),
    ("engine", "inertia_kgm2", "kg m²", "crank inertia (the inertia phase must move it)"),
    ("engine", "idle_rpm", "rpm", "idle governor set point"),
    ("engine", "idle_floor_rpm", "rpm", "below it the governor gives all the torque there is"),
    ("engine", "max_rpm", "rpm", "fuel cut (acts at once)"),
    ("engine", "fuel_cut_hysteresis_rpm", "rpm", "fuel resumes this far below max_rpm"),
    ("engine", "stall_rpm", "rpm", "below it the engine stalls and stays stalled"),
    ("engine", "drag_nm", "Nm", "drag at zero load: −(drag_nm + drag_nm_per_krpm · n / 1000)"),
    ("engine", "drag_nm_per_krpm", "Nm/krpm", "speed-dependent part of the drag"),
    ("synchronisers", "fork_speed_mm_per_s", "mm/s", "fork servo speed"),
    (
        "synchronisers",
        "sync_speed_threshold_rpm",
        "rpm",
        "blocker releases below this speed difference",
    ),
    ("synchronisers", "cone_torque_nm", "Nm", "cone torque synchronising the shaft"),
    ("gearbox", "shaft1_inertia_kgm2", "kg m²", "odd input shaft"),
    ("gearbox", "shaft2_inertia_kgm2", "kg m²", "even input shaft"),
    ("brakes", "pedal_switch_bar", "bar", "brake-light switch (BrakePedalPressed)"),
)


def render_dynamics(ctx: Context) -> str:
    rows = []
    for section, key, unit, meaning in _DYNAMICS:
        value = ctx.vehicle_value(section, key)
        rows.append(
            (
                f"`{section}.{key}`",
                num(float(value), 6),
                unit,
                meaning,
                ctx.vehicle_comments.get((section, key), ""),
            )
        )
    cl = ctx.vehicle["clutches"]
    dead, lag = float(cl["dead_time_s"]), float(cl["lag_s"])
    eng_lag = float(ctx.vehicle["engine"]["torque_lag_s"])
    text = table(
        ("vehicle file key", "value", "unit", "what it does", "source (file comment)"), rows
    )
    text += (
        "\nStep responses that follow from these values "
        "(a TCU's feed-forward must lead by them):\n\n"
        + table(
            ("path", "nothing moves for", "63 %", "95 %"),
            (
                (
                    "clutch pressure command → pressure (and capacity)",
                    f"{num(1000 * dead)} ms",
                    f"{num(1000 * (dead + lag))} ms",
                    f"{num(1000 * (dead + 3 * lag))} ms",
                ),
                (
                    "torque target (demand, intervention) → crank torque",
                    "0 ms",
                    f"{num(1000 * eng_lag)} ms",
                    f"{num(1000 * 3 * eng_lag)} ms",
                ),
            ),
        )
    )
    return text


def render_sensors(ctx: Context) -> str:
    rows = []
    for key, value in ctx.vehicle["sensors"].items():
        rows.append(
            (
                f"`sensors.{key}`",
                num(float(value), 6),
                ctx.vehicle_comments.get(("sensors", key), ""),
            )
        )
    return table(("vehicle file key", "resolution", "signals (file comment)"), rows)


def render_output_speed(ctx: Context) -> str:
    r = float(ctx.vehicle["vehicle"]["wheel_radius_m"])
    per_kmh = 60.0 / (2.0 * math.pi * r * 3.6)
    gb = ctx.vehicle["gearbox"]
    rows = []
    for i, (ratio, final) in enumerate(zip(gb["gear_ratios"], gb["final_drives"], strict=True), 1):
        rows.append(
            (
                f"gear {i}",
                num(ratio, 4),
                num(final, 4),
                fixed(ratio * final, 3),
                fixed(ratio * final * per_kmh, 2),
            )
        )
    rows.append(
        (
            "reverse",
            num(gb["reverse_ratio"], 4),
            num(gb["reverse_final_drive"], 4),
            fixed(gb["reverse_ratio"] * gb["reverse_final_drive"], 3),
            fixed(gb["reverse_ratio"] * gb["reverse_final_drive"] * per_kmh, 2),
        )
    )
    run = ctx.reference_run
    speed = run.column("speed_kmh")
    i = run.index_at(8.0)
    out_frames = run.signal_frames(0x300)
    out_at = [v["OutputSpeed"] for t, v in out_frames if t <= 8.0][-1]
    text = (
        f"`OutputSpeed` [rpm] = vehicle speed [km/h] × 60 / (2π · {num(r)} m · 3.6) = "
        f"**{fixed(per_kmh, 3)} × km/h** (`vehicle.wheel_radius_m` = {num(r)} m). "
        f"Measured in launch_and_shift at t = 8 s: {fixed(speed[i], 2)} km/h, "
        f"OutputSpeed {fixed(out_at, 2)} rpm (ratio {fixed(out_at / speed[i], 3)}).\n\n"
    )
    text += table(("gear", "ratio", "final drive", "overall", "input-shaft rpm per km/h"), rows)
    return text


# ============================================================================ measured regions
def _edges(values: Sequence[float], times: Sequence[float]) -> list[tuple[float, float, float]]:
    out = []
    for i in range(1, len(values)):
        if values[i] != values[i - 1]:
            out.append((times[i], values[i - 1], values[i]))
    return out


def _first(times: Sequence[float], cond: Callable[[int], bool], start: int, stop: int) -> int:
    for i in range(start, stop):
        if cond(i):
            return i
    raise GenerationError("a shift phase boundary was not found in the reference run")


@dataclass(frozen=True)
class ShiftPhases:
    from_gear: int
    to_gear: int
    request: int
    torque: int
    inertia: int
    locked: int
    done: int
    """Trace row indices of each boundary (see the document for the definitions)."""


def find_shift(run: Run, from_gear: int, to_gear: int) -> ShiftPhases:
    t = run.column("time_s")
    target = run.column("tcu_gear_target")
    active = run.column("tcu_shift_active")
    start = next(
        i
        for i in range(1, len(t))
        if active[i] == 1 and active[i - 1] != 1 and target[i] == to_gear
    )
    on = 1 if to_gear in (1, 3, 5) else 2
    off = 3 - on
    on_torque = run.column(f"clutch{on}_torque_nm")
    off_locked = run.column(f"clutch{off}_locked")
    on_locked = run.column(f"clutch{on}_locked")
    end = len(t)
    torque = _first(t, lambda i: on_torque[i] > 5.0, start, end)
    inertia = _first(t, lambda i: off_locked[i] == 0, torque, end)
    locked = _first(t, lambda i: on_locked[i] == 1, inertia, end)
    done = _first(t, lambda i: active[i] != 1, locked, end)
    return ShiftPhases(from_gear, to_gear, start, torque, inertia, locked, done)


_BARS = "▁▂▃▄▅▆▇█"


def _spark(values: Sequence[float], lo: float, hi: float) -> str:
    out = []
    for v in values:
        if v != v:
            out.append("?")
            continue
        x = 0.0 if hi <= lo else (v - lo) / (hi - lo)
        out.append(_BARS[max(0, min(len(_BARS) - 1, round(x * (len(_BARS) - 1))))])
    return "".join(out)


def _range(lo: float, hi: float) -> str:
    """The scale of one bar row: integers above 100, three significant digits below."""
    if max(abs(lo), abs(hi)) >= 100:
        return f"{round(lo)} .. {round(hi)}"
    return f"{num(lo)} .. {num(hi)}"


def _held(run: Run, message_id: int, signal: str, times: Sequence[float]) -> list[float]:
    """The value the last frame of ``message_id`` before each instant carried."""
    frames = run.signal_frames(message_id)
    out = []
    j = -1
    for t in times:
        while j + 1 < len(frames) and frames[j + 1][0] <= t + 1e-9:
            j += 1
        out.append(frames[j][1][signal] if j >= 0 else math.nan)
    return out


_TCU_SIGNALS: tuple[tuple[str, int, str, str], ...] = (
    # (row label, frame id, signal, kind: "digit" or "spark")
    ("TCU_STATUS.ShiftActive", 0x210, "ShiftActive", "digit"),
    ("TCU_STATUS.GearTarget", 0x210, "GearTarget", "digit"),
    ("TCU_STATUS.GearActual", 0x210, "GearActual", "digit"),
    ("TCU_ENG_REQ.InterventionType", 0x200, "InterventionType", "digit"),
    ("TCU_ENG_REQ.TorqueRequest", 0x200, "TorqueRequest", "spark"),
    ("TCU_CLUTCH_CMD.Clutch1PressureCmd", 0x280, "Clutch1PressureCmd", "spark"),
    ("TCU_CLUTCH_CMD.Clutch2PressureCmd", 0x280, "Clutch2PressureCmd", "spark"),
    ("TCU_RAIL_CMD.Rail1Target", 0x290, "Rail1Target", "spark"),
    ("TCU_RAIL_CMD.Rail3Target", 0x290, "Rail3Target", "spark"),
)

_PLANT_ROWS: tuple[tuple[str, str], ...] = (
    ("clutch 1 pressure [bar]", "clutch1_pressure_bar"),
    ("clutch 2 pressure [bar]", "clutch2_pressure_bar"),
    ("clutch 1 torque [Nm]", "clutch1_torque_nm"),
    ("clutch 2 torque [Nm]", "clutch2_torque_nm"),
    ("engine speed [rpm]", "engine_speed_rpm"),
    ("shaft 1 speed [rpm]", "shaft1_speed_rpm"),
    ("shaft 2 speed [rpm]", "shaft2_speed_rpm"),
    ("engine torque [Nm]", "engine_torque_nm"),
    ("acceleration [m/s²]", "vehicle_accel_mps2"),
)

BIN_MS = 10


def render_shift_diagram(ctx: Context) -> str:
    run = ctx.reference_run
    ph = find_shift(run, 1, 2)
    t = run.column("time_s")
    t0 = t[ph.request]
    first = ph.request - 50
    last = ph.done + 100
    idx = list(range(first, last + 1, BIN_MS))
    times = [t[i] for i in idx]
    label_w = 34
    lines = []
    marks = []
    for i in idx:
        if i < ph.request:
            marks.append(" ")
        elif i < ph.torque:
            marks.append("F")
        elif i < ph.inertia:
            marks.append("T")
        elif i < ph.locked:
            marks.append("I")
        elif i < ph.done:
            marks.append("L")
        else:
            marks.append(" ")
    axis = "".join("|" if (i - ph.request) % 100 == 0 else "." for i in idx)
    lines.append(f"{'t - request [0.1 s per |]':<{label_w}} {axis}")
    lines.append(f"{'phase':<{label_w}} {''.join(marks)}")
    for label, fid, sig, kind in _TCU_SIGNALS:
        values = _held(run, fid, sig, times)
        if kind == "digit":
            row = "".join(str(int(v)) if v == v else "?" for v in values)
            lines.append(f"{label:<{label_w}} {row}")
        else:
            lo, hi = min(values), max(values)
            lines.append(f"{label:<{label_w}} {_spark(values, lo, hi)}  {_range(lo, hi)}")
    speed_cols = ("engine_speed_rpm", "shaft1_speed_rpm", "shaft2_speed_rpm")
    speed_lo = min(min(run.column(c)[i] for i in idx) for c in speed_cols)
    speed_hi = max(max(run.column(c)[i] for i in idx) for c in speed_cols)
    for label, col in _PLANT_ROWS:
        values = [run.column(col)[i] for i in idx]
        if col in speed_cols:
            lo, hi = speed_lo, speed_hi
        else:
            lo, hi = min(values), max(values)
        lines.append(f"{'plant ' + label:<{label_w}} {_spark(values, lo, hi)}  {_range(lo, hi)}")
    header = (
        f"The 1-2 shift of `launch_and_shift` (reference TCU), from "
        f"{fixed(t[first] - t0, 2)} s to +{fixed(t[last] - t0, 2)} s around the request "
        f"(t = {fixed(t0, 3)} s), one column per {BIN_MS} ms. TCU rows are the last frame the "
        "TCU sent before each column; plant rows are the bench's 1 ms trace. Each bar row is "
        "scaled to the range printed after it (the three speed rows share one scale).\n\n"
    )
    legend = (
        "\nphase: F fill, T torque phase, I inertia phase, L lock (definitions below); "
        "digits are the signal's raw value.\n"
    )
    return header + "```text\n" + "\n".join(lines) + "\n```\n" + legend


def render_shift_phases(ctx: Context) -> str:
    run = ctx.reference_run
    ph = find_shift(run, 1, 2)
    t = run.column("time_s")
    t0 = t[ph.request]
    bounds = (
        ("fill", ph.request, ph.torque),
        ("torque", ph.torque, ph.inertia),
        ("inertia", ph.inertia, ph.locked),
        ("lock", ph.locked, ph.done),
    )
    rows = []
    for name, a, b in bounds:
        span = [t[i] for i in range(a, b + 1)]
        cmd1 = _held(run, 0x280, "Clutch1PressureCmd", span)
        cmd2 = _held(run, 0x280, "Clutch2PressureCmd", span)
        itype = _held(run, 0x200, "InterventionType", span)
        req = _held(run, 0x200, "TorqueRequest", span)
        types = sorted({int(v) for v in itype})
        req_active = [r for r, k in zip(req, itype, strict=True) if k]
        n_e = run.column("engine_speed_rpm")
        te = run.column("engine_torque_nm")
        rows.append(
            (
                name,
                f"{round(1000 * (t[a] - t0))} .. {round(1000 * (t[b] - t0))}",
                round(1000 * (t[b] - t[a])),
                f"{fixed(cmd1[0], 2)} → {fixed(cmd1[-1], 2)}",
                f"{fixed(cmd2[0], 2)} → {fixed(cmd2[-1], 2)}",
                "/".join(str(k) for k in types),
                f"{round(min(req_active))} .. {round(max(req_active))}" if req_active else "—",
                f"{round(n_e[a])} → {round(n_e[b])}",
                f"{round(te[a])} → {round(te[b])}",
            )
        )
    text = table(
        (
            "phase",
            "from .. to [ms after request]",
            "length [ms]",
            "Clutch1PressureCmd [bar]",
            "Clutch2PressureCmd [bar]",
            "InterventionType",
            "TorqueRequest [Nm]",
            "engine speed [rpm]",
            "engine torque [Nm]",
        ),
        rows,
    )
    eng = run.column("engine_speed_rpm")
    slope = max(
        abs(eng[i] - eng[i - 1]) / ((t[i] - t[i - 1]) * 1000.0)
        for i in range(ph.inertia + 1, ph.locked)
    )
    text += (
        f"\nRequest at t = {fixed(t0, 3)} s; on-coming clutch 2 locked at "
        f"{fixed(t[ph.locked], 3)} s (+{round(1000 * (t[ph.locked] - t0))} ms); ShiftActive falls "
        f"and GearActual becomes {ph.to_gear} at {fixed(t[ph.done], 3)} s "
        f"(+{round(1000 * (t[ph.done] - t0))} ms). Steepest engine-speed slope in the inertia "
        f"phase: {fixed(slope, 1)} rpm/ms.\n"
    )
    shift = next(
        s
        for s in run.summary["metrics"]["shifts"]
        if s["from"] == ph.from_gear and s["to"] == ph.to_gear
    )
    if shift.get("settle_s") is not None:
        text += (
            f"\nThe shift metrics of this shift (`summary.json` `metrics.shifts`, definitions in "
            f"`scenarios/README.md`): duration (request to lock) {fixed(shift['duration_s'], 3)} "
            f"s, settled (end of the lock-up transient) {fixed(shift['settle_s'], 3)} s after the "
            f"request, peak jerk {fixed(shift['peak_jerk_mps3'], 1)} m/s³, torque hole "
            f"{fixed(shift['torque_hole_pct'], 1)} %, surge {fixed(shift['torque_surge_pct'], 1)} "
            f"%, slip energy {fixed(shift['clutch2_slip_energy_kj'], 2)} kJ on clutch 2.\n"
        )
    return text


def render_gear_status(ctx: Context) -> str:
    """When the status signals change in launch_and_shift, beside what the plant does."""
    run = ctx.reference_run
    t = run.column("time_s")
    actual = run.column("tcu_gear_actual")
    target = run.column("tcu_gear_target")
    truth_gear = run.column("gear")
    shaft2 = run.column("shaft2_gear")
    first_actual = next(i for i in range(len(t)) if actual[i] == 1)
    first_drive = next(i for i in range(len(t)) if truth_gear[i] == 1)
    preselected = next(i for i in range(len(t)) if shaft2[i] == 2)
    brake = run.column("brake_pressure_bar")
    rows = [
        (
            f"{fixed(t[preselected], 3)} s",
            "gear 2 engaged on shaft 2 (preselected, clutch 2 open)",
            f"GearTarget {int(target[preselected])}, GearActual {int(actual[preselected])}",
        ),
        (
            f"{fixed(t[first_actual], 3)} s",
            f"clutch 1 starts to engage gear 1 (brake {num(brake[first_actual])} bar held)",
            "GearActual 0 → 1",
        ),
        (
            f"{fixed(t[first_drive], 3)} s",
            "the plant's drive gear (`gear`) becomes 1: clutch 1 carries the creep torque",
            "",
        ),
    ]
    for a, b in ((1, 2), (2, 3)):
        ph = find_shift(run, a, b)
        t0 = t[ph.request]
        rows += [
            (
                f"{fixed(t0, 3)} s",
                f"{a}-{b} shift requested",
                f"GearTarget {a} → {b}, ShiftActive 0 → 1",
            ),
            (
                f"{fixed(t[ph.locked], 3)} s (+{round(1000 * (t[ph.locked] - t0))} ms)",
                f"on-coming clutch locked in gear {b}",
                f"GearActual still {a}",
            ),
            (
                f"{fixed(t[ph.done], 3)} s (+{round(1000 * (t[ph.done] - t0))} ms)",
                "lock phase over",
                f"GearActual {a} → {b}, ShiftActive 1 → 0",
            ),
        ]
    return table(("t", "plant", "TCU_STATUS"), rows)


def render_engine_timing(ctx: Context) -> str:
    run = ctx.reference_run
    t = run.column("time_s")
    eng = run.column("engine_speed_rpm")
    rows = []
    for a, b in ((1, 2), (2, 3)):
        ph = find_shift(run, a, b)
        slope = max(
            abs(eng[i] - eng[i - 1]) / ((t[i] - t[i - 1]) * 1000.0)
            for i in range(ph.inertia + 1, ph.locked)
        )
        frames = [
            (ft, v["EngineSpeed"])
            for ft, v in run.signal_frames(0x100)
            if t[ph.inertia] <= ft <= t[ph.locked]
        ]
        step = max(abs(frames[k][1] - frames[k - 1][1]) for k in range(1, len(frames)))
        mech = [
            (ft, v["Shaft1Speed"], v["Shaft2Speed"])
            for ft, v in run.signal_frames(0x300)
            if t[ph.inertia] <= ft <= t[ph.locked]
        ]
        gaps = sorted(
            {round(1000 * (frames[k][0] - frames[k - 1][0])) for k in range(1, len(frames))}
        )
        mgaps = sorted({round(1000 * (mech[k][0] - mech[k - 1][0])) for k in range(1, len(mech))})
        rows.append(
            (
                f"{a}-{b}",
                round(1000 * (t[ph.locked] - t[ph.inertia])),
                fixed(slope, 1),
                "/".join(str(g) for g in gaps),
                round(step),
                "/".join(str(g) for g in mgaps),
            )
        )
    return table(
        (
            "shift",
            "inertia phase [ms]",
            "steepest engine slope [rpm/ms]",
            "ENG_1 spacing [ms]",
            "largest EngineSpeed change between two ENG_1 frames [rpm]",
            "MECH_SPEEDS spacing [ms]",
        ),
        rows,
    )


def render_bad_frame(ctx: Context) -> str:
    base = ctx.reference_run
    bad = ctx.bad_crc_run
    t = bad.column("time_s")
    off = [e for e in bad.events if e["message"] == "TCU_CLUTCH_CMD" and e["valid"] == "0"]
    on = [e for e in bad.events if e["message"] == "TCU_CLUTCH_CMD" and e["valid"] == "1"]
    if not off:
        raise GenerationError("the one-bad-CRC run shows no invalid TCU_CLUTCH_CMD")
    t_bad = float(off[0]["time_s"])
    t_ok = min(float(e["time_s"]) for e in on if float(e["time_s"]) > t_bad)
    i0 = bad.index_at(t_bad)
    held = [c for c in (1, 2) if bad.column(f"clutch{c}_locked")[i0 - 1] == 1]
    if len(held) != 1:
        raise GenerationError(
            f"BAD_CRC_AT_S = {BAD_CRC_AT_S} s: one clutch must be locked then (locked: {held})"
        )
    locked = held[0]
    p_cmd = bad.column(f"clutch{locked}_pressure_cmd_bar")
    p = bad.column(f"clutch{locked}_pressure_bar")
    cap = bad.column(f"clutch{locked}_capacity_nm")
    torque = bad.column(f"clutch{locked}_torque_nm")
    slip = bad.column(f"clutch{locked}_slip_rpm")
    window = range(i0 - 5, i0 + 150)
    zero = [i for i in window if p_cmd[i] == 0.0]
    p_before = p[i0 - 1]
    # the first millisecond the pressure is clearly below its value before the bad frame (more
    # than 0.05 bar: the sensor's quantisation makes a held pressure flicker by 0.01 bar)
    moved = next(i for i in window if i >= i0 and p[i] < p_before - 0.05)
    p_min_i = min(window, key=lambda i: p[i])
    cap_min_i = min(window, key=lambda i: cap[i])
    accel_b = base.column("vehicle_accel_mps2")
    accel = bad.column("vehicle_accel_mps2")
    flare = max(
        bad.column("engine_speed_rpm")[i] - base.column("engine_speed_rpm")[i] for i in window
    )
    a_min = min(accel[i] for i in window)
    a_max = max(accel[i] for i in window)
    recovered = next(
        i
        for i in range(p_min_i, len(t))
        if abs(p[i] - base.column(f"clutch{locked}_pressure_bar")[i]) < 0.05
    )
    gear = int(bad.column("gear")[i0])
    rejected = bad.summary["frames"]["plant"]["rejected"]
    rows = (
        (
            "bad frame rejected (bad_crc), TCU_CLUTCH_CMD invalid",
            f"{fixed(t_bad, 3)} s",
            f"{rejected} frame rejected on the plant bus",
        ),
        (
            "two good frames later: valid again",
            f"{fixed(t_ok, 3)} s",
            f"invalid for {round(1000 * (t_ok - t_bad))} ms",
        ),
        (
            f"Clutch{locked}PressureCmd applied as 0 bar (safe value)",
            f"{fixed(t[zero[0]], 3)} .. {fixed(t[zero[-1]], 3)} s",
            f"{len(zero)} ms at 0 instead of {fixed(p_cmd[i0 - 1], 2)} bar",
        ),
        (
            f"clutch {locked} pressure 0.05 bar below its value (dead time, then the lag)",
            f"{fixed(t[moved], 3)} s",
            f"{round(1000 * (t[moved] - t[zero[0]]))} ms after the command fell",
        ),
        (
            f"lowest clutch {locked} pressure",
            f"{fixed(t[p_min_i], 3)} s",
            f"{fixed(p_before, 2)} → {fixed(p[p_min_i], 2)} bar",
        ),
        (
            "lowest capacity against the torque carried",
            f"{fixed(t[cap_min_i], 3)} s",
            f"{round(cap[i0 - 1])} → {round(cap[cap_min_i])} Nm, "
            f"carrying {round(torque[i0 - 1])} Nm",
        ),
        (
            f"clutch {locked} slips",
            "",
            f"up to {fixed(max(slip[i] for i in window), 1)} rpm; "
            f"engine flare {fixed(flare, 1)} rpm above the undisturbed run",
        ),
        (
            "vehicle acceleration",
            "",
            f"{fixed(accel_b[i0], 2)} → {fixed(a_min, 2)} → {fixed(a_max, 2)} m/s² "
            f"(undisturbed {fixed(accel_b[i0], 2)})",
        ),
        (
            f"clutch {locked} pressure back within 0.05 bar of the undisturbed run",
            f"{fixed(t[recovered], 3)} s",
            f"{round(1000 * (t[recovered] - t_bad))} ms after the bad frame",
        ),
    )
    head = (
        f"Measured: `launch_and_shift` with one TCU_CLUTCH_CMD frame's CRC corrupted at "
        f"t = {num(BAD_CRC_AT_S)} s (gear {gear}, clutch {locked} locked, 30 % pedal), against "
        "the same run without the fault.\n\n"
    )
    return head + table(("what", "when", "how much"), rows)


def render_e2e_example(ctx: Context) -> str:
    """One TCU_CLUTCH_CMD frame encoded by the bench's codec, and its CRC worked by hand."""
    from hil.can.e2e import crc8_sae_j1850

    codec = ctx.map.buses["plant"].db.by_name("TCU_CLUTCH_CMD")
    e2e = codec.e2e
    if e2e is None:
        raise GenerationError("TCU_CLUTCH_CMD has no E2E protection in the DBC")
    values = {"Clutch1PressureCmd": 3.29, "Clutch2PressureCmd": 0.6}
    counter = 5
    data = codec.encode(values, counter)
    crc_input = bytes([e2e.data_id & 0xFF, e2e.data_id >> 8]) + bytes(
        b for i, b in enumerate(data) if i != e2e.crc_byte
    )
    crc = crc8_sae_j1850(crc_input)
    if crc != data[e2e.crc_byte]:
        raise GenerationError("the codec's CRC and the worked CRC differ")
    hexed = " ".join(f"{b:02X}" for b in data)
    return (
        f"`TCU_CLUTCH_CMD` with Clutch1PressureCmd = 3.29 bar, Clutch2PressureCmd = 0.60 bar "
        f"and alive counter {counter}:\n\n"
        "```text\n"
        f"{'payload (DLC ' + str(codec.length) + ')':<17}{hexed}\n"
        f"{'CRC input':<17}{' '.join(f'{b:02X}' for b in crc_input)}"
        f"   (DataID 0x{e2e.data_id:04X} low byte, high byte, then bytes 1..{codec.length - 1})\n"
        f"{'CRC-8 SAE J1850':<17}0x{crc:02X} = byte {e2e.crc_byte}\n"
        f"{'alive counter':<17}{data[1] & 0x0F} = low nibble of byte 1\n"
        "```\n"
    )


def render_e2e_profiles(ctx: Context) -> str:
    """Every E2E profile a map (or an ARXML) can name, from the registry and its layouts."""
    from hil.can.e2e import get_profile, known_profiles
    from hil.can.profiles_autosar_header import AutosarHeaderProfile

    rows = []
    for name in known_profiles():
        profile = get_profile(name)
        crc_bits = int(getattr(profile, "crc_bits", 8))
        top = profile.counter_modulo - 1
        counter = f"{profile.counter_bits} bits, 0..{top}"
        if getattr(profile, "counter_from_signal", False):
            counter += " (a wider signal: 0..2^width-2)"
        id_bits = int(getattr(profile, "data_id_bits", 16))
        if isinstance(profile, AutosarHeaderProfile):
            lay = profile.layout
            order = {True: " BE", False: " LE"}
            fields = [
                (
                    lay.crc_at,
                    f"CRC-{crc_bits}" + ("" if crc_bits == 8 else order[lay.crc_big_endian]),
                ),
                (
                    lay.counter_at,
                    "counter" + (" BE" if lay.counter_big_endian and lay.counter_bits > 8 else ""),
                ),
            ]
            for first, count, label in lay.fixed:
                fields.append((first, f"{label} ({8 * count} bits BE)"))
            layout = ", ".join(f"+{at} {text}" for at, text in sorted(fields))
            layout = f"header of {lay.header_bytes} bytes at the CRC signal's offset: {layout}"
        elif name == "autosar_p02" or name == "vw_crc8_h2f":
            layout = (
                "CRC in its signal's byte, counter in the low nibble of the next byte; "
                "DataIDList of 16 bytes"
            )
        elif name.startswith("autosar_p01"):
            layout = "CRC in its signal's byte, counter in the low nibble of the next byte"
        else:
            layout = "CRC in its signal's byte, counter wherever its signal is"
        rows.append((f"`{name}`", f"{crc_bits}", counter, f"{id_bits}", layout))
    return table(("profile", "CRC bits", "alive counter", "data ID bits", "layout"), rows)


def _member_docs(path: Path, class_name: str) -> dict[str, str]:
    """The attribute docstrings (a string right after ``NAME = value``) of a class in ``path``."""
    import ast

    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and node.name == class_name:
            body = node.body
            for here, after in itertools.pairwise(body):
                if (
                    isinstance(here, ast.Assign)
                    and isinstance(here.targets[0], ast.Name)
                    and isinstance(after, ast.Expr)
                    and isinstance(after.value, ast.Constant)
                    and isinstance(after.value.value, str)
                ):
                    out[here.targets[0].id] = " ".join(after.value.value.split())
    return out


def render_dtc_table(ctx: Context) -> str:
    from hil.tcu import dtc as dtc_module
    from hil.tcu.diagnostics import REACTIONS

    docs = _member_docs(Path(dtc_module.__file__), "Dtc")
    rows = []
    for code in dtc_module.Dtc:
        number = dtc_module.UDS_NUMBERS[code]
        rows.append(
            (
                f"0x{number:06X}",
                dtc_module.iso_text(number),
                f"0x{int(code):04X}",
                f"`{code.name}`",
                docs.get(code.name, ""),
                ", ".join(REACTIONS.get(code, ())) or "—",
                "latched" if code in dtc_module.LATCHED else "heals",
                "yes" if code in dtc_module.WARNING_LAMP else "",
            )
        )
    return table(
        (
            "UDS DTC",
            "SAE",
            "ActiveDtc",
            "name",
            "meaning",
            "reaction",
            "within the cycle",
            "warning lamp",
        ),
        rows,
    )


def render_uds_addressing(ctx: Context) -> str:
    from hil.uds.addressing import DEFAULT_ADDRESSING

    a = ctx.map.diagnostics or DEFAULT_ADDRESSING
    width = 8 if a.extended_id else 3
    return table(
        ("bus", "ids", "physical request", "response", "functional request", "padding", "DLC"),
        (
            (
                f"`{a.bus}`",
                "29-bit" if a.extended_id else "11-bit",
                f"0x{a.request_id:0{width}X}",
                f"0x{a.response_id:0{width}X}",
                f"0x{a.functional_id:0{width}X}",
                f"0x{a.padding:02X}" if a.padding is not None else "none",
                a.dlc,
            ),
        ),
    )


def render_uds_services(ctx: Context) -> str:
    """The service list of the reference TCU's UDS server, from its module docstring."""
    from hil.tcu import uds_server

    doc = uds_server.__doc__ or ""
    marker = "Services (NRC in brackets where a request is refused):"
    if marker not in doc:
        raise GenerationError("hil/tcu/uds_server.py: its docstring has no service list")
    body = doc.split(marker, 1)[1].strip()
    items = []
    for chunk in re.split(r"\n\* ", "\n" + body):
        text = " ".join(chunk.split())
        if text:
            items.append("- " + text.removeprefix("* ").replace("``", "`"))
    return "\n".join(items) + "\n"


def render_uds_dids(ctx: Context) -> str:
    from hil.uds.description import DIDS, SNAPSHOT_DIDS

    rows = []
    for d in DIDS:
        if d.text_length:
            layout = f"{d.text_length} ASCII characters"
        else:
            layout = ", ".join(
                f"{f.name} {f.fmt}"
                + (f" × {num(f.scale, 6)}" if f.scale != 1.0 else "")
                + (f" + {num(f.offset, 6)}" if f.offset else "")
                + (f" {f.unit}" if f.unit else "")
                for f in d.fields
            )
        access = "0x22" + (", 0x2E in the extended session" if d.writable else "")
        if d.writable and d.minimum is not None and d.maximum is not None:
            access += f" ({num(d.minimum)} .. {num(d.maximum)})"
        rows.append(
            (
                f"0x{d.did:04X}",
                f"`{d.name}`",
                layout,
                access,
                "yes" if d.did in SNAPSHOT_DIDS else "",
                d.description,
            )
        )
    return table(("DID", "name", "layout (big-endian)", "services", "in snapshot", "meaning"), rows)


def render_uds_contract(ctx: Context) -> str:
    """What the library's checks ask of a TCU's UDS server (hil.scenario.applicability)."""
    from hil.scenario.applicability import UDS_CONTRACT

    return table(
        ("service", "used by", "what the check reads", "not applicable when the description"),
        ((u.service, u.used_by, u.reads, u.off_when) for u in UDS_CONTRACT),
    )


_DIAG_KEYS: tuple[tuple[str, str], ...] = (
    ("enable_delay_ms", "monitoring starts this long after ignition on"),
    ("comm_fault_ms", "a message must be invalid this long to set its DTC"),
    ("heal_ms", "a communication DTC heals after its message has been valid this long"),
    ("confirm_cycles", "operation cycles with a failure until confirmedDTC"),
    ("aging_cycles", "ignition cycles without a failure that erase a confirmed DTC"),
    ("p2_ms", "P2server_max"),
    ("p2_star_ms", "P2*server_max (after 0x78 responsePending)"),
    ("s3_ms", "the extended session ends without a request for this long"),
    ("nv_write_ms", "EEPROM write of 0x14 and 0x2E: answered with 0x78 first"),
)


def render_uds_timing(ctx: Context) -> str:
    diag = ctx.calibration["diagnostics"]
    rows = [(f"`diagnostics.{key}`", num(float(diag[key])), meaning) for key, meaning in _DIAG_KEYS]
    return table(("calibration key", "value", "meaning"), rows)


def render_smoke_test(ctx: Context) -> str:
    return "```yaml\n" + ctx.sources.smoke_test.read_text(encoding="utf-8") + "```\n"


_LIMITS = (("equals", "="), ("at_most", "≤"), ("at_least", "≥"))


def _smoke_condition(check: Mapping[str, Any]) -> str:
    """What one check of the smoke test asks, in words, from its YAML keys."""
    window = ""
    if "from_s" in check or "to_s" in check:
        window = f" from {num(check.get('from_s', 0))} s" if "from_s" in check else ""
        window += f" to {num(check['to_s'])} s" if "to_s" in check else ""
    if "metric" in check:
        info = metric_info(check["metric"])
        unit = f" {info.unit}" if info is not None and info.unit else ""
        what = f"`{check['metric']}`" + (
            f" of the {check['shifts']} shifts" if "shifts" in check else ""
        )
        limits = [f"{sign} {num(check[key])}{unit}" for key, sign in _LIMITS if key in check]
        return f"{what} {' and '.join(limits)}{window}"
    if "always" in check:
        return f"always `{check['always']}`{window}"
    if "never" in check:
        return f"never `{check['never']}`{window}"
    if "dtc" in check:
        return f"`dtc: {check['dtc']}`: no DTC becomes active{window}"
    raise GenerationError(f"{SMOKE_TEST}: a check the ICD cannot put in words: {dict(check)}")


def render_smoke_checks(ctx: Context) -> str:
    """The smoke test's checks as the shipped file has them (limits included), one per row."""
    data = yaml.safe_load(ctx.sources.smoke_test.read_text(encoding="utf-8"))
    rows = []
    for check in data["checks"]:
        name = check.get("name") or check.get("metric") or f"dtc {check.get('dtc')}"
        rows.append((name, _smoke_condition(check)))
    return table(("check", "passes when"), rows)


RENDERERS: Mapping[str, Callable[[Context], str]] = {
    "buses": render_buses,
    "messages": render_messages,
    "invalid-reactions": render_invalid_reactions,
    "signals": render_signals,
    "rails": render_rails,
    "output-speed": render_output_speed,
    "dynamics": render_dynamics,
    "sensors": render_sensors,
    "gear-status": render_gear_status,
    "engine-timing": render_engine_timing,
    "bad-frame": render_bad_frame,
    "shift-diagram": render_shift_diagram,
    "shift-phases": render_shift_phases,
    "e2e-example": render_e2e_example,
    "e2e-profiles": render_e2e_profiles,
    "dtc-table": render_dtc_table,
    "uds-addressing": render_uds_addressing,
    "uds-contract": render_uds_contract,
    "uds-services": render_uds_services,
    "uds-dids": render_uds_dids,
    "uds-timing": render_uds_timing,
    "smoke-test": render_smoke_test,
    "smoke-checks": render_smoke_checks,
}


# ============================================================================ documents
def regions(text: str) -> dict[str, str]:
    """The generated regions of ``text``: name -> body."""
    return {m.group("name"): m.group("body") for m in _REGION.finditer(text)}


def regenerate(text: str, ctx: Context, *, where: str = "<text>") -> str:
    """``text`` with every generated region rendered afresh."""

    def replace(m: re.Match[str]) -> str:
        name = m.group("name")
        renderer = RENDERERS.get(name)
        if renderer is None:
            raise GenerationError(f"{where}: unknown generated region {name!r}")
        return m.group(1) + renderer(ctx) + m.group(4)

    return _REGION.sub(replace, text)


def stale_regions(path: Path, ctx: Context) -> list[str]:
    """Names of the regions of ``path`` whose text differs from what the sources give."""
    text = path.read_text(encoding="utf-8")
    fresh = regions(regenerate(text, ctx, where=str(path)))
    return [name for name, body in regions(text).items() if fresh[name] != body]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only report stale regions")
    args = parser.parse_args(argv)
    ctx = Context()
    stale_any = False
    for path in (DOCUMENT, SCENARIOS_PAGE):
        text = path.read_text(encoding="utf-8")
        fresh = regenerate(text, ctx, where=str(path))
        if fresh == text:
            continue
        stale_any = True
        if args.check:
            names = stale_regions(path, ctx)
            print(f"{path.relative_to(ROOT)}: stale generated regions: {', '.join(names)}")
        else:
            path.write_text(fresh, encoding="utf-8")
            print(f"{path.relative_to(ROOT)}: regenerated")
    return 1 if stale_any and args.check else 0


if __name__ == "__main__":
    sys.exit(main())
