"""Scenario files into validated data; the shipped library is valid and covers the faults."""

from __future__ import annotations

from pathlib import Path

import pytest

from hil.can.channels import parse_bus_spec
from hil.errors import BusSpecError, ScenarioError
from hil.faults import ActuatorFault, CanFault, SensorFault, Window
from hil.resources import scenarios_dir
from hil.scenario import is_scenario_file, load_scenario, load_scenario_text
from hil.scenario.measurements import InRange, WithinTolerance
from hil.scenario.model import ConditionCheck, MeasureCheck, MetricCheck

FULL = """\
scenario: full
description: every section once
duration_s: 10
seed: 5
tcu: {type: reference, calibration: paper_dsg, startup_timeout_s: 1.5}
buses: {vehicle: "virtual:veh-x"}
road: {grade_pct: 4, adhesion: 0.6}
timeline:
  - {at_s: 0.0, selector: D}
  - {at_s: 1.0, pedal_pct: 50, ramp_s: 0.5}
faults:
  - {can: drop, message: ENG_2, probability: 0.25, start_s: 1.0, duration_s: 2.0, label: d}
  - {can: override_signal, message: SELECTOR, signal: SelectorLever, value: 1, start_s: 2}
  - {can: flood, bus: plant, frame_id: 0x10, rate_hz: 1000, start_s: 3}
  - {sensor: offset, quantity: shaft1_speed_rpm, offset: -300, start_s: 4, duration_s: 1}
  - {actuator: sync_fail, gear: R, start_s: 0}
  - {actuator: clutch_weak, clutch: 2, factor: 0.5, start_s: 5}
checks:
  - {metric: vmax_kmh, in_range: [10, 300]}
  - name: shifts ok
    metric: max_shift_duration_s
    shifts: up
    within: {target: 0.3, tolerance: 0.3}
  - {always: gear >= 0, during_fault: d, skip_ms: 100}
  - {eventually: tcu_limp_home == 1, after_fault: d, within_ms: 250}
  - {measure: vehicle_accel_mps2, stat: max, unit: m/s2, from_s: 1, to_s: 2, at_most: 9}
  - {dtc: 0x0102, after: pedal_pct > 40}
"""


def test_every_section_becomes_typed_data() -> None:
    s = load_scenario_text(FULL)
    assert (s.name, s.duration_ns, s.seed, s.step_ns) == ("full", 10_000_000_000, 5, 1_000_000)
    assert s.tcu.startup_timeout_s == 1.5
    assert [str(b) for b in s.buses] == ["vehicle=virtual:veh-x"]
    assert dict(s.initial) == {"selector": 0.0, "grade_pct": 4.0, "adhesion": 0.6}
    assert [(c.channel, c.at_ns, c.value, c.ramp_ns) for c in s.changes] == [
        ("selector", 0, 3.0, 0),
        ("pedal_pct", 1_000_000_000, 50.0, 500_000_000),
    ]
    drop, override, flood, offset, sync, weak = s.faults
    assert drop == CanFault(
        "drop", "vehicle", Window(10**9, 3 * 10**9), message="ENG_2", probability=0.25, label="d"
    )
    assert isinstance(override, CanFault) and override.signal == "SelectorLever"
    assert isinstance(flood, CanFault) and (flood.bus, flood.frame_id, flood.message) == (
        "plant",
        0x10,
        None,
    )
    assert offset == SensorFault(
        "offset", "shaft1_speed_rpm", Window(4 * 10**9, 5 * 10**9), offset=-300.0
    )
    assert isinstance(sync, ActuatorFault) and sync.rail == 2  # reverse is on rail 2
    assert isinstance(weak, ActuatorFault) and (weak.clutch, weak.factor) == (2, 0.5)
    metric, per_shift, always, latency, measure, dtc = s.checks
    assert isinstance(metric, MetricCheck) and metric.validator == InRange(10, 300)
    assert isinstance(per_shift, MetricCheck) and per_shift.shifts == "up"
    assert per_shift.validator == WithinTolerance(0.3, 0.3) and per_shift.name == "shifts ok"
    assert isinstance(always, ConditionCheck)
    assert (always.start_ns, always.end_ns) == (1_100_000_000, 3_000_000_000)
    assert isinstance(latency, ConditionCheck) and latency.latency
    assert (latency.start_ns, latency.end_ns) == (1_000_000_000, 1_250_000_000)
    assert isinstance(measure, MeasureCheck) and measure.stat == "max"
    assert isinstance(dtc, ConditionCheck) and dtc.trigger is not None
    assert dtc.expression.text == "tcu_active_dtc == 0x0102"


def test_command_line_overrides_win() -> None:
    path = Path(scenarios_dir()) / "launch_and_shift.yaml"
    s = load_scenario(path, tcu="external", buses=[parse_bus_spec("plant=virtual:p9")], seed=9)
    assert s.tcu.kind == "external" and s.seed == 9
    assert [str(b) for b in s.buses] == ["plant=virtual:p9"]
    with pytest.raises(BusSpecError, match="no bus named 'chassis'"):
        load_scenario(path, buses=[parse_bus_spec("chassis=virtual:c")])


def test_names_must_be_unique_and_labels_known() -> None:
    text = "scenario: t\nduration_s: 5\nchecks:\n  - {never: gear == 1}\n  - {never: gear == 1}\n"
    with pytest.raises(
        ScenarioError, match=r"line 5: .*check name 'never gear == 1' is used twice"
    ):
        load_scenario_text(text)


def test_a_bus_is_needed_where_the_message_does_not_say() -> None:
    text = "scenario: t\nduration_s: 5\nfaults:\n  - {can: silence, start_s: 1}\n"
    with pytest.raises(ScenarioError, match="missing required key 'bus'"):
        load_scenario_text(text)
    text = (
        "scenario: t\nduration_s: 5\nfaults:\n"
        "  - {can: stop, bus: plant, message: ENG_1, start_s: 1}\n"
    )
    with pytest.raises(ScenarioError, match="bus 'plant' has no message 'ENG_1'"):
        load_scenario_text(text)


def test_collection_rule(tmp_path: Path) -> None:
    (tmp_path / "a.yaml").write_text("# x\nscenario: a\n")
    (tmp_path / "b.yaml").write_text("version: 1\nbuses: {}\n")
    (tmp_path / "c.yml").write_text("scenario: [broken\n")
    (tmp_path / "d.txt").write_text("scenario: d\n")
    assert [p.name for p in sorted(tmp_path.iterdir()) if is_scenario_file(p)] == [
        "a.yaml",
        "c.yml",
    ]


LIBRARY = sorted(Path(scenarios_dir()).rglob("*.yaml"))


def test_the_library_is_complete() -> None:
    names = {p.stem for p in LIBRARY}
    assert {
        "paper_table3",
        "launch_and_shift",
        "launch_grade10",
        "tip_in_tip_out",
        "kickdown",
        "manual_up_down",
        "brake_to_stop",
        "coast_down",
        "reverse_and_park",
    } <= names
    kinds = set()
    for path in (Path(scenarios_dir()) / "faults").glob("*.yaml"):
        s = load_scenario(path)
        assert s.faults, f"{path.name} injects nothing"
        assert s.checks, f"{path.name} checks nothing"
        kinds |= {(type(f).__name__, f.kind) for f in s.faults}
    assert len(kinds) >= 12, sorted(kinds)


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: p.stem)
def test_every_library_scenario_loads_and_is_named_after_its_file(path: Path) -> None:
    assert is_scenario_file(path)
    s = load_scenario(path)
    assert s.name == path.stem
    assert s.description
    assert s.checks
