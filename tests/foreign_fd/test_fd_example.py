"""The third foreign example, ``dbc/foreign_fd/``: an AUTOSAR ARXML system description of a CAN
FD vehicle bus (frames of 16-64 bytes, E2E profiles 5 and 4 with their data IDs in the ARXML, a
container PDU, value tables by name), loaded unmodified with a bench map and a TCU map.

The run's CAN log is checked independently of the bench: python-can reads the BLF, cantools
decodes it with the ARXML, autosar-e2e checks every frame's CRC and counter.
"""

from __future__ import annotations

import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import can
import cantools
import pytest
from e2e.p04 import e2e_p04_check
from e2e.p05 import e2e_p05_check

from hil.resources import dbc_dir, scenarios_dir
from hil.scenario.loader import load_scenario
from hil.scenario.runner import RunResult, run_scenario

ROOT = Path(__file__).parents[2]
FD = dbc_dir() / "foreign_fd"
ARXML = FD / "fdx_vehicle.arxml"
FD_MAP = FD / "fdx_map.yaml"
FD_TCU_MAP = FD / "fdx_tcu_map.yaml"
LIBRARY = sorted(Path(scenarios_dir()).rglob("*.yaml"))
CHECKS = {"Profile5": e2e_p05_check, "Profile4": e2e_p04_check}


def _matrix() -> cantools.database.can.Database:
    db = cantools.database.load_file(str(ARXML))
    assert isinstance(db, cantools.database.can.Database)
    return db


def test_the_arxml_is_the_generator_s_output() -> None:
    proc = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "gen_foreign_fd_arxml.py"), "--check"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout


def test_the_matrix_is_what_the_example_says() -> None:
    db = _matrix()
    assert [(b.baudrate, b.fd_baudrate) for b in db.buses] == [(500_000, 2_000_000)]
    lengths = {m.name: m.length for m in db.messages}
    assert all(m.is_fd for m in db.messages) and min(lengths.values()) == 16
    assert max(lengths.values()) == 64
    profiles = {m.autosar.e2e.category for m in db.messages if m.autosar and m.autosar.e2e}
    assert profiles == {"Profile4", "Profile5"}
    chassis = db.get_message_by_name("Chassis_Container_01")
    assert chassis.is_container
    assert [c.name for c in chassis.contained_messages or []] == ["WheelSpeeds_01", "Brake_01"]
    assert db.get_message_by_name("Comfort_Container_01").is_container
    tcu_state = db.get_message_by_name("TCU_02").get_signal_by_name("TcuState")
    assert tcu_state.choices is not None and "Initialisation" in tcu_state.choices.values()


@pytest.fixture(scope="module")
def launch(tmp_path_factory: pytest.TempPathFactory) -> tuple[RunResult, Path]:
    """launch_and_shift on the FD matrix: its result and its run folder."""
    scenario = load_scenario(
        scenarios_dir() / "launch_and_shift.yaml", signal_map=FD_MAP, tcu_map=FD_TCU_MAP
    )
    out = tmp_path_factory.mktemp("fd") / "run"
    return run_scenario(scenario, out), out


def test_launch_and_shift_passes_on_the_fd_matrix(launch: tuple[RunResult, Path]) -> None:
    result, _ = launch
    assert result.passed, [(m.name, m.value) for m in result.failed_checks]
    assert all(c["rejected"] == 0 for c in result.frames.values())


def test_the_log_decodes_with_cantools_and_every_crc_checks_with_autosar_e2e(
    launch: tuple[RunResult, Path],
) -> None:
    """Independent of the bench: every vehicle-bus frame of the BLF is an FD frame with BRS of
    its ARXML length (a container frame: its PDUs unpacked by cantools, each of its length);
    every PDU's E2E CRC is right (autosar-e2e), its counter one up from the PDU before (mod the
    profile's width), and its signals decode with cantools."""
    db = _matrix()
    seen: dict[str, int] = defaultdict(int)
    last: dict[str, int] = {}
    gears = set()
    path = launch[1] / "can.blf"
    for frame in can.BLFReader(path):
        if frame.channel != 0:  # the plant bus is the shipped classic one
            assert not frame.is_fd
            continue
        if frame.arbitration_id in (0x7E1, 0x7E9, 0x7DF):
            continue  # UDS
        carrier = db.get_message_by_frame_id(frame.arbitration_id)
        data = bytes(frame.data)
        assert frame.is_fd and frame.bitrate_switch, carrier.name
        if carrier.is_container:  # each contained PDU checked on its own
            pdus = [(m, d) for m, d in carrier.unpack_container(data) if not isinstance(m, int)]
            assert len(pdus) == 1, carrier.name  # the bench sends one PDU per container frame
        else:
            assert len(data) == carrier.length, carrier.name
            pdus = [(carrier, data)]
        for msg, payload in pdus:
            assert len(payload) == msg.length, msg.name
            props = msg.autosar.e2e if msg.autosar else None
            assert props is not None and props.category and props.data_ids, msg.name
            assert CHECKS[props.category](payload, props.data_ids[0]), (msg.name, payload.hex())
            if props.category == "Profile5":
                counter, modulo = payload[2], 256
            else:
                counter, modulo = int.from_bytes(payload[2:4], "big"), 65536
            if msg.name in last:
                assert counter == (last[msg.name] + 1) % modulo, msg.name
            last[msg.name] = counter
            decoded = msg.decode(payload, decode_choices=True)
            assert isinstance(decoded, dict)
            if msg.name == "TCU_02":
                gears.add(str(decoded["GearActual"]))
            seen[msg.name] += 1
    assert set(seen) == {
        "EngineData_01",
        "EngineData_02",
        "GearSelector_01",
        "WheelSpeeds_01",
        "Brake_01",
        "BodyControl_01",
        "TCU_01",
        "TCU_02",
    }
    assert {"Gear_1", "Gear_2", "Gear_3"} <= gears


def test_an_fd_message_on_a_classic_bus_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "classic.yaml"
    bad.write_text(
        FD_MAP.read_text().replace(
            "    dbc: fdx_vehicle.arxml\n", f"    dbc: {ARXML}\n    fd: false\n"
        )
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "hil",
            "run",
            str(scenarios_dir() / "launch_and_shift.yaml"),
            "--signal-map",
            str(bad),
            "--tcu-map",
            str(FD_TCU_MAP),
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        check=False,
        cwd=tmp_path,
    )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "classic CAN bus" in lines[0] and "EngineData_01" in lines[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.parametrize("path", LIBRARY, ids=[p.stem for p in LIBRARY])
def test_library_scenario_passes_on_the_fd_matrix(path: Path, tmp_path: Path) -> None:
    scenario = load_scenario(path, signal_map=FD_MAP, tcu_map=FD_TCU_MAP)
    result = run_scenario(scenario, tmp_path / "run")
    if scenario.xfail:
        pytest.xfail(scenario.xfail)
    failed = [(m.name, m.value, m.limit) for m in result.failed_checks]
    assert result.passed, failed
    assert all(c["rejected"] == 0 for c in result.frames.values())
