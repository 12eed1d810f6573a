"""launch_and_shift with the reference TCU on the foreign example, checked exactly as on the
default DBCs: the shipped scenario's own text, with only the two maps swapped in through the
scenario keys ``signal_map:`` and ``tcu: {tcu_map: ...}``."""

from __future__ import annotations

from pathlib import Path

from hil.scenario.loader import load_scenario_text
from hil.scenario.runner import run_scenario
from tests.foreign.conftest import FOREIGN_MAP, FOREIGN_TCU_MAP

SCENARIO = Path(__file__).parents[2] / "scenarios" / "launch_and_shift.yaml"


def test_launch_and_shift_passes_on_the_foreign_dbcs(tmp_path: Path) -> None:
    text = SCENARIO.read_text(encoding="utf-8")
    assert "\ntcu: reference\n" in text
    text = text.replace(
        "\ntcu: reference\n", f"\ntcu: {{type: reference, tcu_map: '{FOREIGN_TCU_MAP}'}}\n"
    ) + f"\nsignal_map: '{FOREIGN_MAP}'\n"
    scenario = load_scenario_text(text, SCENARIO)
    assert scenario.signal_map == FOREIGN_MAP
    assert scenario.tcu.tcu_map == str(FOREIGN_TCU_MAP)
    result = run_scenario(scenario, tmp_path / "run")
    summary = result.summary()
    failed = [c for c in summary["checks"] if not c["passed"]]
    assert not failed
    assert summary["passed"]
    assert [(s["from"], s["to"]) for s in summary["metrics"]["shifts"]] == [(1, 2), (2, 3)]
    frames = summary["frames"]
    assert all(c["rejected"] == 0 for c in frames.values())
    assert (tmp_path / "run").is_dir()
