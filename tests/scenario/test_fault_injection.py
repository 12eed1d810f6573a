"""Faults parsed from a scenario really reach the bus: read the CAN log and events back."""

from __future__ import annotations

import csv
from pathlib import Path

import can
import pytest

from hil.cli import main
from hil.recorder import VIRTUAL_EPOCH_S
from hil.signal_map import load_signal_map

from .conftest import DRIVE

SCENARIO = (
    "scenario: injected\nduration_s: 3\n"
    + DRIVE
    + """\
faults:
  - {can: stop, message: ESP_WHEELS, start_s: 0.5, duration_s: 0.5}
  - {can: bad_crc, message: ENG_1, start_s: 1.0, duration_s: 0.5}
  - {can: flood, bus: plant, frame_id: 0x001, rate_hz: 1000, start_s: 1.5, duration_s: 0.5}
  - {can: cycle_time, message: SELECTOR, cycle_ms: 100, start_s: 2.0, duration_s: 1.0}
  - {can: override_signal, message: SELECTOR, signal: SelectorLever, value: 2, start_s: 2.0}
  - {can: stop, message: TCU_CLUTCH_CMD, start_s: 2.5}
checks:
  - {name: pressure commands released, always: clutch1_pressure_cmd_bar == 0, from_s: 2.55}
"""
)


Frame = tuple[float, object, int, bytes, bool]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("inject")
    path = folder / "injected.yaml"
    path.write_text(SCENARIO, encoding="utf-8")
    assert main(["run", str(path), "--out", str(folder / "run"), "--no-plots"]) == 0
    return folder / "run"


@pytest.fixture(scope="module")
def frames(run_folder: Path) -> list[Frame]:
    """(bench time s, channel, id, data, is_rx) of every logged frame."""
    with can.BLFReader(str(run_folder / "can.blf")) as reader:
        return [
            (
                round(m.timestamp - VIRTUAL_EPOCH_S, 6),
                m.channel,
                m.arbitration_id,
                bytes(m.data),
                m.is_rx,
            )
            for m in reader
        ]


def sent(frames: list[Frame], frame_id: int, lo: float, hi: float) -> list[Frame]:
    return [f for f in frames if f[2] == frame_id and not f[4] and lo <= f[0] < hi]


def test_a_stopped_message_is_absent_from_the_log(frames: list[Frame]) -> None:
    assert len(sent(frames, 0x1A0, 0.0, 0.5)) == 50
    assert sent(frames, 0x1A0, 0.5, 1.0) == []
    assert len(sent(frames, 0x1A0, 1.0, 1.5)) == 50


def test_bad_crc_frames_carry_a_wrong_crc(frames: list[Frame]) -> None:
    codec = load_signal_map().buses["vehicle"].db.by_name("ENG_1")
    inside = sent(frames, codec.frame_id, 1.0, 1.5)
    outside = sent(frames, codec.frame_id, 0.5, 1.0)
    assert inside and outside
    assert not any(codec.check_e2e(f[3])[0] for f in inside)
    assert all(codec.check_e2e(f[3])[0] for f in outside)


def test_the_flood_is_on_the_plant_channel(frames: list[Frame]) -> None:
    flood = sent(frames, 0x001, 0.0, 3.0)
    assert 490 <= len(flood) <= 510
    assert {f[1] for f in flood} == {1}  # channel order: vehicle, plant
    assert min(f[0] for f in flood) >= 1.5 and max(f[0] for f in flood) < 2.0
    # at its own rate (1 kHz: one frame every 1 ms step), not in bursts when other frames go out
    per_step: dict[int, int] = {}
    for f in flood:
        step = round(f[0] * 1000)
        per_step[step] = per_step.get(step, 0) + 1
    assert set(per_step.values()) == {1}


def test_cycle_time_and_override_change_the_selector_frames(frames: list[Frame]) -> None:
    codec = load_signal_map().buses["vehicle"].db.by_name("SELECTOR")
    before = sent(frames, codec.frame_id, 1.0, 2.0)
    during = sent(frames, codec.frame_id, 2.0, 3.0)
    assert len(before) == 50 and len(during) == 10
    assert {codec.decode(f[3])["SelectorLever"] for f in before} == {3.0}  # D
    assert {codec.decode(f[3])["SelectorLever"] for f in during} == {2.0}  # N, overridden


def test_a_lost_tcu_message_shows_in_events_and_brings_the_safe_state(run_folder: Path) -> None:
    with (run_folder / "events.csv").open() as f:
        events = [r for r in csv.DictReader(f) if r["message"] == "TCU_CLUTCH_CMD"]
    lost = [e for e in events if e["valid"] == "0"]
    assert lost and lost[0]["reason"] == "timeout"
    assert 2.5 < float(lost[0]["time_s"]) <= 2.55
    with (run_folder / "trace.csv").open() as f:
        rows = [r for r in csv.DictReader(f) if float(r["time_s"]) >= 2.56]
    assert rows and all(float(r["clutch1_pressure_cmd_bar"]) == 0.0 for r in rows)
    assert all(int(r["faults_active"]) >= 1 for r in rows)


def test_the_check_sees_the_safe_state(run_folder: Path) -> None:
    import json

    checks = json.loads((run_folder / "summary.json").read_text())["checks"]
    assert checks == [
        {
            "name": "pressure commands released",
            "passed": True,
            "value": 1.0,
            "limit": "always clutch1_pressure_cmd_bar == 0 in [2.55, 3] s",
            "status": "passed",
            "reason": None,
        }
    ]


def test_fault_scenarios_of_the_library_each_inject() -> None:
    """Static guard: each library fault file names a fault window inside its run."""
    from hil.resources import scenarios_dir
    from hil.scenario import load_scenario

    for path in sorted((Path(scenarios_dir()) / "faults").glob("*.yaml")):
        s = load_scenario(path)
        assert all(f.window.start_ns < s.duration_ns for f in s.faults), path.name
