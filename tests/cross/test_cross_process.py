"""Bench and TCU in separate processes, in real time, over udp_multicast in a network namespace.

The TCU is either the reference TCU started with ``hil tcu`` or ``examples/minimal_tcu.py``,
written with python-can and cantools only, which proves that nothing private couples the two
sides.  Real-time runs on a shared 2-core VM see stalls of tens of ms, so these tests assert on
what must hold regardless (the car launches and reaches 3rd through 1→2→3, no frame is lost or
corrupted between the processes, the log holds every frame) and not on timing figures.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import can
import pytest

from tests.netns import NetNamespace

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "launch_and_shift.yaml"

pytestmark = pytest.mark.netns


def _bus_args(specs: dict[str, str]) -> list[str]:
    return [a for name, spec in specs.items() for a in ("--bus", f"{name}={spec}")]


def run_bench_against(
    wrap: Callable[[list[str]], list[str]], specs: dict[str, str], tcu_argv: list[str], out: Path
) -> tuple[dict, str]:
    """Start a TCU process, then a real-time ``hil run --tcu external`` against it; both
    commands pass through ``wrap`` (e.g. into a network namespace).  The summary and the TCU's
    stderr."""
    tcu = subprocess.Popen(
        wrap([*tcu_argv, *_bus_args(specs)]),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
    )
    assert tcu.stderr is not None
    first = tcu.stderr.readline()  # the TCU says it is running once its buses are open
    assert "running" in first, first
    run = [sys.executable, "-m", "hil", "run", str(SCENARIO), "--tcu", "external", "--realtime"]
    try:
        bench = subprocess.run(
            wrap([*run, "--out", str(out), *_bus_args(specs)]),
            capture_output=True,
            text=True,
            timeout=120,
            cwd=ROOT,
        )
    finally:
        _tcu_out, tcu_err = tcu.communicate(timeout=60)
    assert bench.returncode in (0, 1), bench.stderr
    assert tcu.returncode == 0, tcu_err
    return json.loads((out / "summary.json").read_text()), first + tcu_err


def _run_against(
    netns: NetNamespace, tcu_argv: list[str], out: Path, index: int
) -> tuple[dict, str]:
    """One run, repeated once if the drive did not happen: a VM stall of more than 30 ms in
    either process times a TCU message out, and a TCU that sees its inputs vanish rightly holds
    its gear.  Frame accounting is checked on every attempt (it never depends on timing)."""
    attempts: list[list[tuple[int, int]]] = []
    for attempt in range(2):
        folder = out if attempt == 0 else out.with_name(out.name + "-again")
        summary, tcu_err = run_bench_against(
            netns.command, netns.bus_specs(index), tcu_argv, folder
        )
        check_frames(summary, folder)
        shifts = [(s["from"], s["to"]) for s in summary["metrics"]["shifts"]]
        attempts.append(shifts)
        if drove_1_2_3(summary):
            return summary, tcu_err
    raise AssertionError(f"no 1-2-3 in two real-time attempts: shifts {attempts}")


def drove_1_2_3(summary: dict) -> bool:
    shifts = [(s["from"], s["to"]) for s in summary["metrics"]["shifts"]]
    return shifts[:2] == [(1, 2), (2, 3)] and summary["metrics"]["vmax_kmh"] > 30.0


def check_run(summary: dict, out: Path) -> None:
    assert drove_1_2_3(summary), summary["metrics"]["shifts"]
    check_frames(summary, out)


def check_frames(summary: dict, out: Path) -> None:
    """Nothing lost or corrupted between the processes, and the log holds every frame."""
    assert summary["timing"]["mode"] == "realtime"
    frames = summary["frames"]
    logged = list(can.BLFReader(out / "can.blf"))
    assert len(logged) == sum(c["logged"] for c in frames.values())
    for channel, counts in frames.items():
        assert counts["rejected"] == 0, (channel, counts)  # nothing corrupted in transit
        assert counts["received"] > 0 and counts["sent"] > 0
        assert counts["logged"] == counts["sent"] + counts["received"]


def test_reference_tcu_in_its_own_process(netns: NetNamespace, tmp_path: Path) -> None:
    out = tmp_path / "run"
    summary, tcu_err = _run_against(
        netns, [sys.executable, "-m", "hil", "tcu", "--duration", "16"], out, index=0
    )
    assert drove_1_2_3(summary)  # frames were checked in _run_against
    # the TCU heard every frame the bench sent; the rest of what it received are ids it does not
    # take: its own frames, looped back by udp_multicast
    found = re.findall(r"(\w+) sent \d+ received (\d+) \(unknown ids (\d+)\)", tcu_err)
    assert {bus for bus, _, _ in found} == {"vehicle", "plant"}, tcu_err
    for bus, received, unknown in found:
        assert int(received) - int(unknown) == summary["frames"][bus]["sent"], tcu_err


def test_minimal_independent_tcu(netns: NetNamespace, tmp_path: Path) -> None:
    out = tmp_path / "run"
    summary, tcu_err = _run_against(
        netns,
        [
            sys.executable,
            str(ROOT / "examples" / "minimal_tcu.py"),
            "--duration",
            "16",
            "--dbc-dir",
            str(ROOT / "dbc"),
        ],
        out,
        index=1,
    )
    assert drove_1_2_3(summary)  # frames were checked in _run_against
    sent, received = map(int, re.search(r"sent (\d+) received (\d+)", tcu_err).groups())  # type: ignore[union-attr]
    assert sent > 0
    assert received == sum(c["sent"] for c in summary["frames"].values()), tcu_err
