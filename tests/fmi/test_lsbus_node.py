"""An FMI-LS-BUS CAN node FMU on the vehicle bus beside the reference TCU, in virtual time.

The test node mirrors the FMI-LS-BUS demo ``can-node-triggered-output`` (id 0x1, 4 bytes,
every 300 ms on a triggered output clock, 100 kbit/s and BUFFER_AND_RETRANSMIT configured).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import can
import pytest

from hil.cli import main

ROOT = Path(__file__).resolve().parents[2]
LAUNCH = str(ROOT / "scenarios" / "launch_and_shift.yaml")
EPOCH = 1704067200.0  # the virtual-time log's epoch (hil.recorder.VIRTUAL_EPOCH_S)


def _frames(run: Path, can_id: int) -> list[can.Message]:
    return [m for m in can.BLFReader(str(run / "can.blf")) if m.arbitration_id == can_id]


def _run(out: Path, *args: str, scenario: str = LAUNCH) -> int:
    return main(["run", scenario, "--out", str(out), "--no-plots", *args])


def test_node_frames_every_300_ms_for_the_whole_run_and_reruns_are_identical(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu()
    a, b = tmp_path / "a", tmp_path / "b"
    assert _run(a, "--fmu", f"vehicle={fmu}") == 0
    assert _run(b, "--fmu", f"vehicle={fmu}") == 0
    capsys.readouterr()
    frames = _frames(a, 0x1)
    # sent at each 300 ms communication point, taken by the bench one step (1 ms) later
    stamps = [round((m.timestamp - EPOCH) * 1000) for m in frames]
    assert stamps == [300 * k + 1 for k in range(1, 34)]
    assert {bytes(m.data) for m in frames} == {b"\x01\x02\x03\x04"}
    assert all(not m.is_extended_id and m.channel == 0 for m in frames)  # the vehicle bus
    assert (a / "can.blf").read_bytes() == (b / "can.blf").read_bytes()
    summary = json.loads((a / "summary.json").read_text())
    (node,) = summary["timing"]["fmu"]
    (port,) = node["terminals"]
    assert port["bus"] == "vehicle" and port["baudrate"] == 100_000
    assert port["arbitration_lost_behavior"] == "BUFFER_AND_RETRANSMIT"
    assert port["frames_from_fmu"] == 33 and port["confirms"] == 33
    assert port["frames_to_fmu"] > 1000  # the bench's and the TCU's vehicle frames


def test_the_node_hears_the_bus_and_gets_confirms_and_format_errors(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu("echo", defines=["ECHO", "BAD_OP"])
    assert _run(tmp_path / "r", "--fmu", f"vehicle={fmu}") == 0
    capsys.readouterr()
    echoes = [bytes(m.data) for m in _frames(tmp_path / "r", 0x2)]
    assert len(echoes) == 33
    rx = [int.from_bytes(e[:4], "little") for e in echoes]
    confirms = [int.from_bytes(e[4:6], "little") for e in echoes]
    assert rx == sorted(rx) and rx[0] > 100  # every vehicle frame reached it, in order
    # the first echo is built before any of its frames went out; then two per period
    assert confirms == [2 * k for k in range(33)]
    assert {e[6] for e in echoes[1:]} == {1}  # one Format Error: its undefined OP code
    port = json.loads((tmp_path / "r" / "summary.json").read_text())["timing"]["fmu"][0][
        "terminals"
    ][0]
    assert port["format_errors_to_fmu"] == 1


def test_a_configured_baud_rate_paces_the_nodes_frames(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # at 100 kbit/s a 1 ms point carries 100 bits: the 4-byte frame (79 bits) goes, the 8-byte
    # echo (111 bits) is buffered to the next point (BUFFER_AND_RETRANSMIT)
    fmu = node_fmu("echo", defines=["ECHO"])
    assert _run(tmp_path / "r", "--fmu", f"vehicle={fmu}") == 0
    capsys.readouterr()
    first = [round((m.timestamp - EPOCH) * 1000) for m in _frames(tmp_path / "r", 0x1)]
    second = [round((m.timestamp - EPOCH) * 1000) for m in _frames(tmp_path / "r", 0x2)]
    assert second == [t + 1 for t in first]


def test_a_coarser_step_is_the_nodes_own(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu("coarse", step="0.007")
    assert _run(tmp_path / "r", "--fmu", f"vehicle={fmu}") == 0
    capsys.readouterr()
    stamps = [round((m.timestamp - EPOCH) * 1000) for m in _frames(tmp_path / "r", 0x1)]
    # a frame due at 300 k ms leaves at the end of the 7 ms step it falls due in; the node
    # starts at the bench's first step (1 ms), so its points are 1 + 7 n ms
    points = [1 + 7 * -(-(300 * k - 1) // 7) for k in range(1, 34)]
    assert stamps == [p + 1 for p in points if p + 1 <= 10_000]
    node = json.loads((tmp_path / "r" / "summary.json").read_text())["timing"]["fmu"][0]
    assert node["communication_step_ms"] == 7.0


def test_a_source_code_fmu_is_compiled_for_this_platform(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu("sources", source_only=True)
    assert _run(tmp_path / "r", "--fmu", f"vehicle={fmu}") == 0
    capsys.readouterr()
    assert len(_frames(tmp_path / "r", 0x1)) == 33


def test_the_scenario_names_its_fmus(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu()
    text = Path(LAUNCH).read_text().replace("signal_map:", "signal_map:", 1)
    scenario = tmp_path / "with_node.yaml"
    scenario.write_text(text + f"\nfmus:\n  - bus: vehicle\n    fmu: {fmu}\n")
    assert _run(tmp_path / "r", scenario=str(scenario)) == 0
    capsys.readouterr()
    assert len(_frames(tmp_path / "r", 0x1)) == 33


def test_a_silenced_bus_answers_bus_errors(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the shipped fault: the vehicle bus is silent from 5 s for 1 s; nobody acknowledges the
    # node's frames then, so each gets a Bus Error (ACK_ERROR, Is Sender) instead of a Confirm
    fmu = node_fmu("echo", defines=["ECHO"])
    scenario = str(ROOT / "scenarios" / "faults" / "vehicle_bus_silence.yaml")
    assert _run(tmp_path / "r", "--fmu", f"vehicle={fmu}", scenario=scenario) == 0
    capsys.readouterr()
    stamps = [round((m.timestamp - EPOCH) * 1000) for m in _frames(tmp_path / "r", 0x1)]
    assert stamps == [300 * k + 1 for k in range(1, 34) if not 5000 <= 300 * k < 6000]
    port = json.loads((tmp_path / "r" / "summary.json").read_text())["timing"]["fmu"][0][
        "terminals"
    ][0]
    assert port["bus_errors"] == 2 * 3  # 5.1, 5.4, 5.7 s: the frame and its echo
    bus_errors = [bytes(m.data)[7] for m in _frames(tmp_path / "r", 0x2)]
    assert bus_errors[-1] == 6 and bus_errors[0] == 0


def test_rx_data_never_exceeds_its_max_size(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 48 bytes hold two 8-byte frames' Transmit operations (24 bytes each): the rest of a busy
    # millisecond waits for the next point, in order, and nothing is lost (the demo nodes
    # declare maxSize 2048 and drop what does not fit)
    small = node_fmu("small", defines=["ECHO"], rx_max_size=48)
    big = node_fmu("big", defines=["ECHO"])
    assert _run(tmp_path / "s", "--fmu", f"vehicle={small}") == 0
    assert _run(tmp_path / "b", "--fmu", f"vehicle={big}") == 0
    capsys.readouterr()
    port = json.loads((tmp_path / "s" / "summary.json").read_text())["timing"]["fmu"][0][
        "terminals"
    ][0]
    assert port["rx_deferred"] > 0 and port["dropped_rx_max_size"] == 0
    late = [int.from_bytes(bytes(m.data)[:4], "little") for m in _frames(tmp_path / "s", 0x2)]
    full = [int.from_bytes(bytes(m.data)[:4], "little") for m in _frames(tmp_path / "b", 0x2)]
    assert late == full  # deferred by a point or two, caught up long before each period


def test_two_nodes_hear_each_other_and_a_wakeup_reaches_the_other(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    waker = node_fmu("waker", defines=["WAKEUP"])
    listener = node_fmu("listener", defines=["ECHO", "COUNT_WAKEUPS", "PERIOD_MS=250"])
    out = tmp_path / "r"
    assert _run(out, "--fmu", f"vehicle={waker}", "--fmu", f"vehicle={listener}") == 0
    capsys.readouterr()
    waker_port, listener_port = (
        n["terminals"][0] for n in json.loads((out / "summary.json").read_text())["timing"]["fmu"]
    )
    assert waker_port["wakeups"] == 1 and listener_port["wakeups"] == 0
    echoes = [bytes(m.data) for m in _frames(out, 0x2)]
    assert echoes[0][7] == 0 and {e[7] for e in echoes[1:]} == {1}  # the waker's, at 300 ms
    # each hears the bus and the other node: the same bus traffic, plus the other's frames.
    # The listener's echo waits a point behind its frame (100 kbit/s): at 10 s, the run's last
    # point, its frame goes and reaches no one, its echo never goes
    assert listener_port["frames_from_fmu"] == 79 and waker_port["frames_from_fmu"] == 33
    heard = waker_port["frames_to_fmu"] - listener_port["frames_to_fmu"]
    assert heard == (79 - 1) - 33


def test_a_bus_off_node_sends_nothing_more(
    node_fmu: Callable[..., Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    fmu = node_fmu("bus_off", defines=["BUS_OFF_AT=3.0"])
    assert _run(tmp_path / "r", "--fmu", f"vehicle={fmu}") == 0
    capsys.readouterr()
    stamps = [round((m.timestamp - EPOCH) * 1000) for m in _frames(tmp_path / "r", 0x1)]
    # the Status comes after the 3.0 s frame in the same Tx_Data: that frame still goes
    assert stamps == [300 * k + 1 for k in range(1, 11)]
    port = json.loads((tmp_path / "r" / "summary.json").read_text())["timing"]["fmu"][0][
        "terminals"
    ][0]
    assert port["status"] == "BUS_OFF" and port["dropped_bus_off"] == 33 - 10
