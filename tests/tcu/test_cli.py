"""``hil tcu``: runs alone in real time until SIGTERM/SIGINT or --duration, exit 0, buses shut
down; bad input is one ``error:`` line and exit 2."""

from __future__ import annotations

import argparse
import signal
import subprocess
import sys

import can
import pytest

from hil.clock import RealTimeClock
from hil.commands import tcu as tcu_command
from tests.scripted_time import ScriptedTime


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    tcu_command.add_subparser(sub)
    return parser.parse_args(["tcu", *argv])


def test_runs_for_a_duration_and_sends_its_frames(monkeypatch: pytest.MonkeyPatch) -> None:
    # on a scripted wall clock (tests/scripted_time.py): the count of frames in 0.25 s is exact
    # and the same on a loaded machine, where a stall of the real clock would drop cycles
    wall = ScriptedTime(overshoot_ns=80_000)
    monkeypatch.setattr(
        tcu_command,
        "RealTimeClock",
        lambda **kw: RealTimeClock(**kw, clock_ns=wall.clock_ns, sleep=wall.sleep),
    )
    listeners = {
        n: can.Bus(interface="virtual", channel=f"tcu-cli-{n}", receive_own_messages=False)
        for n in ("vehicle", "plant")
    }
    try:
        args = _parse(
            [
                "--bus",
                "vehicle=virtual:tcu-cli-vehicle",
                "--bus",
                "plant=virtual:tcu-cli-plant",
                "--duration",
                "0.25",
            ]
        )
        assert args.func(args) == 0
        ids: dict[int, int] = {}
        for bus in listeners.values():
            while (msg := bus.recv(0)) is not None:
                ids[msg.arbitration_id] = ids.get(msg.arbitration_id, 0) + 1
    finally:
        for bus in listeners.values():
            bus.shutdown()
    # TCU_ENG_REQ, TCU_CLUTCH_CMD, TCU_RAIL_CMD every 10 ms; TCU_STATUS every 20 ms
    assert set(ids) >= {0x200, 0x210, 0x280, 0x290}
    assert wall.sleeps > 200  # it waited on the scripted clock
    assert (ids[0x200], ids[0x280], ids[0x290], ids[0x210]) == (25, 25, 25, 13)


def test_sigterm_stops_cleanly() -> None:
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "hil",
            "tcu",
            "--bus",
            "vehicle=virtual:a",
            "--bus",
            "plant=virtual:b",
        ],
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stderr is not None
        first = proc.stderr.readline()
        assert "hil tcu: running" in first
        proc.send_signal(signal.SIGTERM)
        rc = proc.wait(timeout=20)
        rest = proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert rc == 0
    assert "hil tcu: stopped" in rest and "Traceback" not in rest


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--bus", "vehicle=virtual:a"], "--bus plant=INTERFACE:CHANNEL is required"),
        (["--bus", "vehicle=nosuch:a", "--bus", "plant=virtual:b"], "unknown interface"),
        (["--bus", "wheel=virtual:a"], "unknown bus 'wheel'"),
        (
            ["--bus", "vehicle=virtual:a", "--bus", "plant=virtual:b", "--calibration", "nope"],
            "nope.yaml: calibration file not found",
        ),
    ],
)
def test_bad_input_is_one_error_line(argv: list[str], message: str) -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "hil", "tcu", *argv], capture_output=True, text=True, timeout=30
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
