"""UDS across processes in real time, over udp_multicast in a network namespace: the bench reads
and clears the DTCs of ``hil tcu``, then a tester written with udsoncan's Client alone reads,
writes and clears.  Skips cleanly where no namespace can be made (not root).  Assertions hold
whatever the VM's stalls do to timing: they are about what was answered, not how fast."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import can
import pytest

from tests.netns import NetNamespace

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = Path(__file__).resolve().parent / "files" / "cross_read_clear.yaml"

pytestmark = pytest.mark.netns


def test_bench_and_udsoncan_client_read_and_clear_dtcs_of_hil_tcu(
    netns: NetNamespace, tmp_path: Path
) -> None:
    specs = netns.bus_specs(5)
    bus_args = [a for name, spec in specs.items() for a in ("--bus", f"{name}={spec}")]
    tcu = subprocess.Popen(
        netns.command([sys.executable, "-m", "hil", "tcu", "--duration", "60", *bus_args]),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert tcu.stderr is not None
    try:
        assert "running" in tcu.stderr.readline()
        # one repeat when a VM stall of the shared machine made the TCU see every message
        # missing (it then rightly sets their DTCs again right after the clear)
        for attempt in range(2):
            out = tmp_path / f"run{attempt}"
            run = [sys.executable, "-m", "hil", "run", str(SCENARIO), "--tcu", "external"]
            bench = subprocess.run(
                netns.command([*run, "--realtime", "--no-plots", "--out", str(out), *bus_args]),
                capture_output=True,
                text=True,
                timeout=120,
                cwd=ROOT,
            )
            assert bench.returncode in (0, 1), bench.stderr
            summary = json.loads((out / "summary.json").read_text())
            failed = [c["name"] for c in summary["checks"] if not c["passed"]]
            if not failed:
                break
        assert not failed, (failed, bench.stdout)
        assert summary["timing"]["mode"] == "realtime"
        names = {d["name"] for d in summary["diagnostics"]["dtcs_read"]}
        assert {"WHEEL_SPEED_MSG_LOST", "BRAKE_MSG_LOST"} <= names
        log = list(can.BLFReader(out / "can.blf"))
        assert any(m.arbitration_id == 0x7E9 and m.is_rx for m in log)
        assert summary["frames"]["vehicle"]["rejected"] == 0

        channel, port = specs["vehicle"].split(":", 1)[1].split(",port=")
        script = str(Path(__file__).parent / "udsoncan_client.py")
        client = subprocess.run(
            netns.command([sys.executable, script, channel, port]),
            capture_output=True,
            text=True,
            timeout=60,
            cwd=ROOT,
        )
        assert client.returncode == 0, client.stderr
        got = json.loads(client.stdout.strip().splitlines()[-1])
    finally:
        tcu.terminate()
        tcu.communicate(timeout=30)
    assert "0xC12987" in got["confirmed"]  # BRAKE_MSG_LOST, set after the bench's clear
    assert "0xC12187" not in got["confirmed"]  # WHEEL_SPEED_MSG_LOST, cleared by the bench
    assert got["count"] == len(got["confirmed"]) and got["dtc_count_did"] >= got["count"]
    assert got["software_version"].startswith("DCTHIL REF")
    assert got["gear"] == {"actual": 0.0, "target": 0.0}  # ignition off after the run: Init
    assert got["snapshot_dids"] == [0x0100, 0x0101, 0x0102, 0x0103]
    assert got["occurrence"] >= 1
    assert got["p2"] == pytest.approx(0.05) and got["p2_star"] == pytest.approx(5.0)
    assert got["creep_torque"] == 42.0
    assert got["programming_nrc"] == 0x12
    assert got["after_clear"] == 0
    assert got["supported"] == 26
