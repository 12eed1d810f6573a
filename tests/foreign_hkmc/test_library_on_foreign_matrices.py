"""The whole scenario library on both foreign matrices, no scenario copied.

Every shipped scenario runs with the maps given as overrides (what ``--signal-map/--tcu-map``
and ``--hil-signal-map/--hil-tcu-map`` do), its faults and ``valid.NAME`` checks resolved to
the matrix's own messages; each must pass as it does on the default DBCs.  The pytest options
and the CLI are exercised end to end on launch_and_shift.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from hil.scenario.loader import load_scenario
from hil.scenario.runner import run_scenario
from tests.foreign_hkmc.conftest import LIBRARY, MATRICES

ROOT = Path(__file__).parents[2]


def _switches_ignition(path: Path) -> bool:
    import yaml

    timeline = yaml.safe_load(path.read_text()).get("timeline") or []
    return any("ignition" in entry for entry in timeline)


def _sends_ignition(signal_map: Path) -> bool:
    from hil.signal_map import load_signal_map

    smap = load_signal_map(signal_map, warn=lambda text: None)
    return any(q == "ignition" for b in smap.buses.values() for m in b.send for _, q in m.signals)


@pytest.mark.slow
@pytest.mark.parametrize("matrix", sorted(MATRICES))
@pytest.mark.parametrize("path", LIBRARY, ids=[p.stem for p in LIBRARY])
def test_library_scenario_passes_on_the_matrix(matrix: str, path: Path, tmp_path: Path) -> None:
    signal_map, tcu_map = MATRICES[matrix]
    if _switches_ignition(path) and not _sends_ignition(signal_map):
        pytest.skip("the scenario switches terminal 15, and the matrix has no ignition message")
    scenario = load_scenario(path, signal_map=signal_map, tcu_map=tcu_map)
    assert scenario.signal_map == signal_map and scenario.tcu.tcu_map == str(tcu_map)
    result = run_scenario(scenario, tmp_path / "run")
    if scenario.xfail:
        pytest.xfail(scenario.xfail)
    failed = [(m.name, m.value, m.limit) for m in result.failed_checks]
    assert result.passed, failed
    assert all(c["rejected"] == 0 for c in result.frames.values())


@pytest.mark.parametrize("matrix", sorted(MATRICES))
def test_pytest_options_run_a_scenario_on_the_matrix(matrix: str, tmp_path: Path) -> None:
    signal_map, tcu_map = MATRICES[matrix]
    out = tmp_path / "runs"
    proc = subprocess.run(
        [
            sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
            str(ROOT / "scenarios" / "launch_and_shift.yaml"),
            f"--hil-signal-map={signal_map}", f"--hil-tcu-map={tcu_map}", f"--hil-out={out}",
        ],
        capture_output=True, text=True, cwd=tmp_path, check=False,
    )
    assert proc.returncode == 0, proc.stdout[-2000:]
    summary = json.loads((out / "launch_and_shift" / "summary.json").read_text())
    assert summary["passed"]
    channels = json.loads((out / "launch_and_shift" / "summary.json").read_text())["frames"]
    assert set(channels) == {"vehicle", "plant"}


def test_hil_run_options_run_a_fault_scenario_on_the_hkmc_matrix(tmp_path: Path) -> None:
    signal_map, tcu_map = MATRICES["hkmc"]
    out = tmp_path / "run"
    proc = subprocess.run(
        [
            sys.executable, "-m", "hil", "run",
            str(ROOT / "scenarios" / "faults" / "engine_msg_bad_crc.yaml"),
            "--signal-map", str(signal_map), "--tcu-map", str(tcu_map),
            "--out", str(out), "--no-plots",
        ],
        capture_output=True, text=True, check=False,
    )
    # passing means the TCU raised ENGINE_MSG_LOST: the fault on the library's ENG_1 hit EMS11
    assert proc.returncode == 0, proc.stdout + proc.stderr
    checks = json.loads((out / "summary.json").read_text())["checks"]
    assert {c["name"]: c["passed"] for c in checks}["DTC engine message lost"]
