"""A TCU killed mid-run: the plant reaches its safe state within the supervision timeout, the
verdict fails naming the missing messages, and a restarted TCU resumes control.

In virtual time, so every instant is exact and the test holds on a loaded machine (the
real-time version across processes, which a scheduling stall of tens of ms could break, is
``benchmarks/bench_cross_process.py``).  To the bench a killed TCU is frames that stop and a
restarted one is a fresh controller (counters from 0, state Init) on the same buses; the TCU
under test here is the reference TCU, wrapped so that it dies at 4.0 s, hears nothing while
dead, and is built anew at 5.5 s.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import can
import pytest

import hil.tcu.node
from hil.cli import main

MS = 1_000_000
KILL_NS = 4_000 * MS
RESTART_NS = 5_500 * MS

SCENARIO = """\
scenario: tcu_kill_restart
duration_s: 9
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
checks:
  - name: TCU_CLUTCH_CMD stays valid
    always: valid.TCU_CLUTCH_CMD == 1
    from_s: 0.5
  - name: TCU_RAIL_CMD stays valid
    always: valid.TCU_RAIL_CMD == 1
    from_s: 0.5
"""


class KilledAndRestartedTcu:
    """The reference TCU, dead from ``KILL_NS`` to ``RESTART_NS``, then a new one."""

    def __init__(self, buses: dict[str, can.BusABC], **kwargs: Any) -> None:
        self._buses = buses
        self._kwargs = kwargs
        self._tcu = REAL_TCU_NODE(buses, **kwargs)
        self.restarted: Any = None

    def __getattr__(self, name: str) -> Any:  # what the runner asks of a TCU (codecs, map)
        return getattr(self._tcu, name)

    def poll(self, now_ns: int) -> None:
        if KILL_NS <= now_ns < RESTART_NS:
            for bus in self._buses.values():  # a dead process reads nothing: frames are lost
                while bus.recv(0) is not None:
                    pass
            return
        if now_ns >= RESTART_NS and self.restarted is None:
            self.restarted = self._tcu = REAL_TCU_NODE(self._buses, **self._kwargs)
        if now_ns >= self._tcu.next_poll_ns:
            self._tcu.poll(now_ns)


REAL_TCU_NODE = hil.tcu.node.TcuNode


def test_killed_tcu_gives_safe_state_and_a_restart_resumes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    scenario = tmp_path / "tcu_kill_restart.yaml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "run"
    monkeypatch.setattr(hil.tcu.node, "TcuNode", KilledAndRestartedTcu)
    code = main(["run", str(scenario), "--out", str(out), "--no-plots"])
    stdout = capsys.readouterr().out

    assert code == 1, stdout  # a failed verdict, not a crash
    summary = json.loads((out / "summary.json").read_text())
    failed = {c["name"] for c in summary["checks"] if not c["passed"]}
    assert failed == {"TCU_CLUTCH_CMD stays valid", "TCU_RAIL_CMD stays valid"}
    assert "TCU_CLUTCH_CMD stays valid" in stdout

    with (out / "events.csv").open() as f:
        events = [r for r in csv.DictReader(f) if r["message"] == "TCU_CLUTCH_CMD"]
    lost = [e for e in events if e["valid"] == "0" and e["reason"] == "timeout"]
    assert lost, events
    t_lost = float(lost[0]["time_s"])
    back = [e for e in events if e["valid"] == "1" and float(e["time_s"]) > t_lost]
    assert back, "the restarted TCU's commands were never accepted again"
    t_back = float(back[0]["time_s"])
    # the restarted TCU was heard within its first cycles (its counter starts again from 0)
    assert RESTART_NS / 1e9 <= t_back <= RESTART_NS / 1e9 + 0.05

    # the timeout: 3 cycles (30 ms) after the last good frame, seen within one 1 ms step
    log = list(can.BLFReader(out / "can.blf"))
    epoch = min(m.timestamp for m in log if not m.is_rx)  # IGNITION off at t = 0
    last = max(
        m.timestamp - epoch
        for m in log
        if m.is_rx and m.arbitration_id == 0x280 and m.timestamp - epoch < t_lost
    )
    assert last < KILL_NS / 1e9 <= t_lost
    assert 0.030 <= round(t_lost - last, 6) <= 0.031, (last, t_lost)

    with (out / "trace.csv").open() as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    # safe state: no clutch pressure commanded from the timeout until the TCU is back, and the
    # actual pressures decay (10 ms dead time + 30 ms lag: < 0.1 bar within 200 ms)
    during = [r for r in rows if t_lost <= r["time_s"] < t_back]
    assert during and all(r["clutch1_pressure_cmd_bar"] == 0.0 for r in during)
    assert all(r["clutch2_pressure_cmd_bar"] == 0.0 for r in during)
    settled = [r for r in during if r["time_s"] >= t_lost + 0.2]
    assert settled
    assert all(r["clutch1_pressure_bar"] < 0.1 and r["clutch2_pressure_bar"] < 0.1 for r in settled)
    # control resumed: after the restart the TCU drives the car again
    after = [r for r in rows if r["time_s"] > t_back + 1.0]
    assert after and max(r["clutch1_pressure_bar"] + r["clutch2_pressure_bar"] for r in after) > 1
