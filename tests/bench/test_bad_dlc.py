"""The ``bad_dlc`` fault: frames of another length than the database's, both ways."""

from __future__ import annotations

from pathlib import Path

import can

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.faults import CanFault, Window
from hil.recorder import CanRecorder
from tests.bench.fake_tcu import FakeTcu, commands

MS = 1_000_000


def test_bad_dlc_sends_short_frames_and_refuses_them_from_the_tcu(tmp_path: Path) -> None:
    faults = [
        CanFault("bad_dlc", "vehicle", Window(50 * MS, 100 * MS), message="ENG_1"),
        CanFault(
            "bad_dlc", "plant", Window(50 * MS, 100 * MS), message="TCU_CLUTCH_CMD", length=12
        ),
    ]
    log = tmp_path / "dlc.blf"
    recorder = CanRecorder(log, ["vehicle", "plant"], start_epoch_s=1_700_000_000.0)
    with Bench(
        BenchConfig(run_tag="dlc"), VirtualClock(), faults=faults, recorder=recorder
    ) as bench:
        tcu = FakeTcu(bench, commands(clutch1=2.0))
        bench.add_node(tcu)
        bench.run(200 * MS)
        tcu.close()
        recorder.close()
        eng = bench.map.buses["vehicle"].db.by_name("ENG_1")
        rejected = bench.rx_counts()["plant"]["rejected"]
    assert isinstance(rejected, dict) and rejected.get("bad_dlc", 0) == 5
    sent = [
        (round((m.timestamp - 1_700_000_000.0) * 1000), len(m.data))
        for m in can.BLFReader(log)
        if m.arbitration_id == eng.frame_id and not m.is_rx
    ]
    inside = {n for t, n in sent if 50 <= t < 100}
    outside = {n for t, n in sent if t < 50 or t >= 100}
    assert inside == {eng.length - 1} and outside == {eng.length}


def test_a_scenario_gives_bad_dlc_a_length(tmp_path: Path) -> None:
    import pytest

    from hil.errors import ConfigError
    from hil.scenario.loader import load_scenario

    head = "scenario: dlc\nduration_s: 1\ntimeline:\n  - {at_s: 0.0, selector: D}\nfaults:\n"
    good = tmp_path / "good.yaml"
    good.write_text(head + "  - {can: bad_dlc, message: ENG_1, length: 4, start_s: 0.5}\n")
    (fault,) = [f for f in load_scenario(good).faults if isinstance(f, CanFault)]
    assert fault.kind == "bad_dlc" and fault.length == 4 and fault.message == "ENG_1"
    bad = tmp_path / "bad.yaml"
    bad.write_text(head + "  - {can: bad_dlc, message: ENG_1, length: 65, start_s: 0.5}\n")
    with pytest.raises(ConfigError) as info:
        load_scenario(bad)
    assert "\n" not in str(info.value) and "length" in str(info.value)
