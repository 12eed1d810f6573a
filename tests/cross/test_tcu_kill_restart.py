"""An external TCU killed mid-run: the plant reaches its safe state within the supervision
timeout, the verdict fails naming the missing messages, and a restarted TCU resumes control.

Real time across processes (udp_multicast in a network namespace).  The kill happens at a wall
time, so where in the drive it lands varies a little; what is asserted holds wherever it lands.
"""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import can
import pytest

from tests.netns import NetNamespace

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.netns

SCENARIO = """\
scenario: tcu_kill_restart
duration_s: 12
tcu: {type: external, startup_timeout_s: 5}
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


def _tcu(netns: NetNamespace, specs: dict[str, str]) -> subprocess.Popen[str]:
    bus_args = [a for n, s in specs.items() for a in ("--bus", f"{n}={s}")]
    proc = subprocess.Popen(
        netns.command([sys.executable, "-m", "hil", "tcu", *bus_args]),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert proc.stderr is not None
    assert "running" in proc.stderr.readline()
    return proc


def test_killed_tcu_gives_safe_state_and_a_restart_resumes(
    netns: NetNamespace, tmp_path: Path
) -> None:
    specs = netns.bus_specs(index=3)
    scenario = tmp_path / "tcu_kill_restart.yaml"
    scenario.write_text(SCENARIO)
    out = tmp_path / "run"
    tcu = _tcu(netns, specs)
    bus_args = [a for n, s in specs.items() for a in ("--bus", f"{n}={s}")]
    bench = subprocess.Popen(
        netns.command(
            [
                sys.executable,
                "-m",
                "hil",
                "run",
                str(scenario),
                "--tcu",
                "external",
                "--realtime",
                "--out",
                str(out),
                *bus_args,
            ]
        ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    time.sleep(4.0)  # a wall-clock moment of the real-time run, not a wait for a condition
    tcu.send_signal(signal.SIGKILL)
    tcu.wait(timeout=10)
    time.sleep(1.5)
    restarted = _tcu(netns, specs)
    stdout, stderr = bench.communicate(timeout=60)
    restarted.send_signal(signal.SIGTERM)
    restarted.communicate(timeout=20)

    assert bench.returncode == 1, stderr  # a failed verdict, not a crash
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

    # the timeout came no earlier than 3 cycles (30 ms) after the last good frame; how much later
    # depends on the wall clock here (a stalled bench step sees it late), so the exact 30-31 ms
    # is asserted in virtual time (tests/bench/test_bench.py), not here
    log = list(can.BLFReader(out / "can.blf"))
    epoch = min(m.timestamp for m in log if not m.is_rx)  # IGNITION off at t = 0
    last = max(
        m.timestamp - epoch
        for m in log
        if m.is_rx and m.arbitration_id == 0x280 and m.timestamp - epoch < t_lost
    )
    assert t_lost - last >= 0.030, (last, t_lost)

    with (out / "trace.csv").open() as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    # safe state: no clutch pressure commanded from the timeout until the TCU is back, and the
    # actual pressures decay (10 ms dead time + 30 ms lag: < 0.1 bar within 200 ms)
    during = [r for r in rows if t_lost <= r["time_s"] < t_back]
    assert during and all(r["clutch1_pressure_cmd_bar"] == 0.0 for r in during)
    assert all(r["clutch2_pressure_cmd_bar"] == 0.0 for r in during)
    settled = [r for r in during if r["time_s"] >= t_lost + 0.2]
    assert all(r["clutch1_pressure_bar"] < 0.1 and r["clutch2_pressure_bar"] < 0.1 for r in settled)
    # control resumed: after the restart the TCU drives the car again
    after = [r for r in rows if r["time_s"] > t_back + 1.0]
    assert after and max(r["clutch1_pressure_bar"] + r["clutch2_pressure_bar"] for r in after) > 1
