"""examples/second_tcu: a second customer TCU in Python with its own DTC numbering, DIDs,
snapshot record, debounce, heal and aging.  Its description is held to its tables, and the
library's fault and diagnostics scenarios judge it through the description in lock-step: no
check fails; a check that does not apply names the declaration the description leaves out."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from examples.second_tcu import diagnostics as d
from hil.description.loader import load_description
from hil.scenario import RunOptions, load_scenario, run_scenario

from .conftest import ROOT, SCENARIOS

Start = Callable[[list[str]], subprocess.Popen[str]]

EXAMPLE = ROOT / "examples" / "second_tcu"
DESCRIPTION = EXAMPLE / "tcu_description.yaml"
NOT_APPLICABLE = (f"ages a DTC out after {d.AGING_CYCLES} operation cycles without the fault",)
"""Where the example differs from what a scenario needs, as its description says: it ages a
DTC out after 5 cycles (the aging scenario runs 3)."""


def test_the_description_is_the_example_s_own_tables() -> None:
    desc = load_description(DESCRIPTION)
    diag = desc.diagnostics
    assert diag is not None
    network = {base << 8 | ftb for base, _ in d.NETWORK_GROUPS.values()
               for ftb in (d.FTB_TIMEOUT, d.FTB_CORRUPT)}  # fmt: skip
    assert {e.number for e in diag.dtcs} == network | {c.number for c in d.COMPONENTS}
    classes = {base: cls for base, cls in d.NETWORK_GROUPS.values()}
    for e in diag.dtcs:
        if e.number in network:  # one fault class, two DTCs: timeout and corrupt
            assert e.fault_class == classes[e.number >> 8]
            assert (e.debounce_ms, e.heal_ms) == (d.NET_DEBOUNCE_S * 1000, d.NET_HEAL_S * 1000)
        assert e.status_code == d.status_code(e.number)  # TCU_STATUS.ActiveDtc
    reference = load_description("builtin:reference")
    assert reference.diagnostics is not None
    assert not {e.number for e in diag.dtcs} & {e.number for e in reference.diagnostics.dtcs}
    assert not {e.did for e in diag.dids} & {e.did for e in reference.diagnostics.dids}
    assert {"active_dtc", "dtc_count"} <= desc.status_fields
    assert diag.aging_cycles == d.AGING_CYCLES
    assert set(diag.snapshots) == {d.SNAPSHOT_RECORD}
    assert diag.snapshots[d.SNAPSHOT_RECORD] == d.SNAPSHOT_DIDS
    assert (diag.p2_ms, diag.p2_star_ms, diag.s3_ms) == (
        d.P2_MS, d.P2_STAR_MS, d.S3_MS)  # fmt: skip


TIMEOUT, CORRUPT = (d.status_code(0xC40487), d.status_code(0xC40181))
"""TCU_STATUS.ActiveDtc of the wheel-speed timeout DTC and of the engine corrupt-message DTC."""


@pytest.mark.parametrize(
    ("name", "codes"),
    [
        ("faults/wheel_speed_lost", {TIMEOUT}),  # ESP_WHEELS stops: a timeout, not corrupt
        ("faults/engine_msg_bad_crc", {CORRUPT}),  # ENG_1 frames come with a bad CRC
        ("diagnostics/clear_and_heal", None),
        ("diagnostics/session_and_nrc", None),
        ("diagnostics/aging_over_ignition_cycles", None),
    ],
)
def test_library_scenarios_judge_the_second_tcu(
    name: str, codes: set[int] | None, address: str, start_process: Start, tmp_path: Path
) -> None:
    tcu = start_process([sys.executable, str(EXAMPLE / "tcu.py"), "--sil", address])
    scenario = load_scenario(
        SCENARIOS / f"{name}.yaml", tcu="external", tcu_description=DESCRIPTION
    )
    result = run_scenario(scenario, tmp_path / "run", RunOptions(plots=False, sil=address))
    _, err = tcu.communicate(timeout=60)
    assert tcu.returncode == 0, err
    assert result.aborted is None
    failed = [c.name for c in result.checks if c.passed is False]
    assert not failed, failed
    for c in result.checks:
        if c.passed is None:
            assert any(reason in c.detail for reason in NOT_APPLICABLE), (c.name, c.detail)
    assert any(c.passed for c in result.checks)
    assert result.passed
    if codes is not None:  # which of the class's two DTCs the TCU set, as TCU_STATUS shows it
        with (tmp_path / "run" / "trace.csv").open(newline="") as f:
            values = (float(row["tcu_active_dtc"]) for row in csv.DictReader(f))
            seen = {round(v) for v in values if not math.isnan(v)}  # NaN before the first frame
        assert seen - {0} == codes
