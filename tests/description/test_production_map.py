"""Production matrices: a TCU map without ``tcu_state`` and ``active_dtc`` (a car whose status
message has no such signals) runs, and the run folder says which message and signal of the
matrix each fault's library name (``ENG_1``, ``ENG_1.EngineSpeed``) landed on."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from hil.cli import main
from hil.resources import dbc_dir
from hil.tcu.values import OPTIONAL_OUTPUTS

FOREIGN = dbc_dir() / "foreign"

SCENARIO = """\
scenario: mqb_faults
description: library fault names on the MQB example matrix
duration_s: 2
signal_map: '{bench_map}'
tcu: {{type: reference, tcu_map: '{tcu_map}'}}
timeline:
  - {{at_s: 0.0, selector: D, brake_pressure_bar: 30}}
  - {{at_s: 0.5, brake_pressure_bar: 0, pedal_pct: 20}}
faults:
  - {{can: drop, message: ENG_1, start_s: 1.0, duration_s: 0.02, label: engine gap}}
  - {{can: override_signal, message: ENG_1, signal: EngineSpeed, value: 1500, start_s: 1.5,
     duration_s: 0.1, label: engine speed held}}
allow:
  - {{message: Getriebe_11, from_s: 0, to_s: 2, reason: the status may follow the faults}}
checks:
  - {{metric: vmax_kmh, at_least: 0}}
"""


def test_status_fields_are_optional_and_fault_names_are_logged(tmp_path: Path) -> None:
    assert {"tcu_state", "active_dtc"} <= OPTIONAL_OUTPUTS
    tcu_map = tmp_path / "tcu_map.yaml"
    text = (FOREIGN / "mqb_tcu_map.yaml").read_text(encoding="utf-8")
    for line in ("        GE_Zustand: tcu_state\n", "        GE_Fehlercode: active_dtc\n"):
        assert line in text
        text = text.replace(line, "")
    tcu_map.write_text(text, encoding="utf-8")
    scenario = tmp_path / "mqb_faults.yaml"
    scenario.write_text(
        SCENARIO.format(bench_map=FOREIGN / "mqb_map.yaml", tcu_map=tcu_map), encoding="utf-8"
    )
    out = tmp_path / "run"
    assert main(["run", str(scenario), "--out", str(out), "--no-plots"]) == 0
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["faults"] == [
        {"label": "engine gap", "kind": "drop", "bus": "vehicle", "named": "ENG_1",
         "message": "Motor_20", "named_signal": None, "signal": None},
        {"label": "engine speed held", "kind": "override_signal", "bus": "vehicle",
         "named": "ENG_1", "message": "Motor_20", "named_signal": "EngineSpeed",
         "signal": "MO_Drehzahl"},
    ]  # fmt: skip
    with (out / "events.csv").open(encoding="utf-8") as f:
        rows = [r for r in csv.DictReader(f) if r["message"].startswith("FAULT")]
    assert [(r["time_s"], r["bus"], r["message"], r["valid"], r["reason"]) for r in rows] == [
        ("1.000000", "vehicle", "FAULT engine gap", "",
         "start drop; scenario ENG_1, matrix Motor_20"),
        ("1.020000", "vehicle", "FAULT engine gap", "",
         "end drop; scenario ENG_1, matrix Motor_20"),
        ("1.500000", "vehicle", "FAULT engine speed held", "",
         "start override_signal; scenario ENG_1.EngineSpeed, matrix Motor_20.MO_Drehzahl"),
        ("1.600000", "vehicle", "FAULT engine speed held", "",
         "end override_signal; scenario ENG_1.EngineSpeed, matrix Motor_20.MO_Drehzahl"),
    ]  # fmt: skip
