"""At start-up: the bench map and the TCU map agree on every message they share, and a run
whose TCU frames are all refused keeps a failed run folder that says why."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

from hil.scenario.loader import load_scenario, load_scenario_text
from hil.scenario.runner import run_scenario
from tests.foreign_hkmc.conftest import HKMC_MAP, HKMC_TCU_MAP

ROOT = Path(__file__).parents[2]


def test_a_cycle_time_mismatch_between_the_maps_is_one_line_exit_2_no_run_folder(
    tmp_path: Path,
) -> None:
    text = HKMC_TCU_MAP.read_text()
    assert "EMS11: {cycle_ms: 10," in text
    tcu_map = tmp_path / "tcu_map.yaml"
    tcu_map.write_text(text.replace("EMS11: {cycle_ms: 10,", "EMS11: {cycle_ms: 20,"))
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable, "-m", "hil", "run", str(ROOT / "scenarios" / "launch_and_shift.yaml"),
            "--signal-map", str(HKMC_MAP), "--tcu-map", str(tcu_map), "--out", str(out),
        ],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines()[-1] == (
        f"error: {HKMC_MAP} vs {tcu_map}: message EMS11 on bus 'vehicle': the maps disagree on "
        "the cycle time: bench 10 ms, TCU 20 ms"
    )
    assert not out.exists()


def test_an_e2e_mismatch_between_the_maps_names_the_message(tmp_path: Path) -> None:
    text = HKMC_TCU_MAP.read_text()
    tcu_map = tmp_path / "tcu_map.yaml"
    tcu_map.write_text(text.replace("TCU11: {cycle_ms: 10, e2e: {data_id: 0x111}}",
                                    "TCU11: {cycle_ms: 10, e2e: {data_id: 0x999}}"))
    scenario = load_scenario_text(
        "scenario: s\nduration_s: 1\ntcu: reference\n",
        ROOT / "scenarios" / "s.yaml",
    )
    from dataclasses import replace

    import pytest

    from hil.errors import MapError

    scenario = replace(
        scenario, signal_map=HKMC_MAP, tcu=replace(scenario.tcu, tcu_map=str(tcu_map))
    )
    with pytest.raises(MapError) as info:
        run_scenario(scenario, tmp_path / "run")
    assert "message TCU11 on bus 'vehicle': the maps disagree on E2E" in str(info.value)
    assert "data id 0x111" in str(info.value) and "data id 0x999" in str(info.value)
    assert not (tmp_path / "run").exists()


def test_tcu_frames_all_rejected_at_start_up_keep_a_failed_run_folder(tmp_path: Path) -> None:
    path = tmp_path / "rejected.yaml"
    path.write_text(
        "scenario: rejected\nduration_s: 3\ntcu: {type: reference, startup_timeout_s: 1.0}\n"
        "faults:\n  - {can: bad_crc, message: TCU_CLUTCH_CMD, start_s: 0.0, label: bad CRC}\n"
    )
    scenario = load_scenario(path)
    result = run_scenario(scenario, tmp_path / "run")
    assert not result.passed
    folder = tmp_path / "run"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["passed"] is False
    first = summary["checks"][0]
    assert (first["name"], first["passed"]) == ("TCU frames accepted at start-up", False)
    with (folder / "events.csv").open() as f:
        rows = list(csv.DictReader(f))
    stopped = [r for r in rows if r["reason"].startswith("start-up stopped")]
    assert len(stopped) == 1 and stopped[0]["message"] == "TCU_CLUTCH_CMD"
    assert "bad_crc" in stopped[0]["reason"]
    assert summary["timing"]["sim_time_s"] < 1.2  # stopped at the start-up timeout
