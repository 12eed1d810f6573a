"""The example TCU in C: built by make, its DBC header generated and current, and it drives
the library's drive scenarios in lock-step (launch_and_shift through 1-2-3 with valid counters
and CRCs, downshifts, kickdown, manual mode, reverse)."""

from __future__ import annotations

import importlib.util
import subprocess
from collections.abc import Callable
from pathlib import Path

import pytest

from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import C_TCU_DESCRIPTION, C_TCU_DIR, SCENARIOS

Start = Callable[[list[str]], subprocess.Popen[str]]


def test_the_committed_dbc_header_is_generated_from_the_dbcs() -> None:
    spec = importlib.util.spec_from_file_location("gen_dbc_header", C_TCU_DIR / "gen_dbc_header.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    header = (C_TCU_DIR / "dbc_gen.h").read_text(encoding="utf-8")
    assert header == module.render(), "run python examples/c_tcu/gen_dbc_header.py"
    assert "#define TCU_CLUTCH_CMD_ID 0x280u" in header
    assert "#define SIG_ENG_1_EngineSpeed DBC_SIGNAL(16u, 16u, 0, 0.25, 0.0)" in header


def test_c_tcu_drives_launch_and_shift(
    c_tcu: Path, address: str, start_process: Start, tmp_path: Path
) -> None:
    tcu = start_process([str(c_tcu), "--sil", address])
    scenario = load_scenario(
        SCENARIOS / "launch_and_shift.yaml", tcu="external", tcu_description=C_TCU_DESCRIPTION
    )
    result = run_scenario(scenario, tmp_path / "run", RunOptions(plots=False, sil=address))
    _, err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, err
    assert "the bench ended the run at t = 10.000 s in gear 3" in err
    assert result.aborted is None
    shifts = [(s["from"], s["to"]) for s in result.metrics["shifts"]]
    assert shifts == [(1, 2), (2, 3)]
    by_name = {m.name: m for m in result.checks}
    for name in (
        "one 1-2 shift",
        "one 2-3 shift",
        "in third at the end",
        "max_shift_duration_s",
        "max_shift_settle_s",
        "launch slip energy",
        "no clutch tie-up",
    ):
        assert by_name[name].passed, name
    # a shaped lock-up: the smoke test's shift-quality limits hold too (hole, surge, jerk)
    assert [m.name for m in result.failed_checks] == []
    for shift in result.metrics["shifts"]:
        assert shift["torque_hole_pct"] < 10 and shift["peak_jerk_mps3"] < 15, shift
    assert by_name["dtc none"].passed
    # every frame the C TCU sent was valid: counters, CRCs, lengths, cycle times
    assert [p.text() for p in result.invalid_periods] == []
    for bus, counts in result.frames.items():
        assert counts["rejected"] == 0, (bus, counts)
        assert counts["received"] > 0
    assert result.timing["lockstep"]["tick_ms"] == 10.0
    assert result.timing["lockstep"]["steps"] == 1000


@pytest.mark.parametrize(
    ("name", "expected_shifts"),
    [
        ("brake_to_stop", None),
        ("kickdown", None),
        ("manual_up_down", [(1, 2), (2, 3), (3, 2)]),
        ("reverse_and_park", []),
        ("tip_in_tip_out", None),
    ],
)
def test_c_tcu_passes_the_drive_scenarios(
    name: str,
    expected_shifts: list[tuple[int, int]] | None,
    c_tcu: Path,
    address: str,
    start_process: Start,
    tmp_path: Path,
) -> None:
    """Downshifts (power-off blipped, power-on), kickdown, manual mode, reverse: every check of
    the scenario passes against the C TCU in lock-step."""
    tcu = start_process([str(c_tcu), "--sil", address])
    scenario = load_scenario(
        SCENARIOS / f"{name}.yaml", tcu="external", tcu_description=C_TCU_DESCRIPTION
    )
    result = run_scenario(scenario, tmp_path / "run", RunOptions(plots=False, sil=address))
    _, err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, err
    assert result.aborted is None
    assert [m.name for m in result.failed_checks] == []
    assert [m.name for m in result.not_applicable_checks] == []  # judged, not skipped
    if expected_shifts is not None:
        assert [(s["from"], s["to"]) for s in result.metrics["shifts"]] == expected_shifts
