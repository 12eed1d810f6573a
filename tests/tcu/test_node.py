"""TcuNode on CAN: safe values before valid inputs, E2E on what it sends, supervision of what
it receives (a stopped or corrupted message is a fault it reacts to), frame counts."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import can
import pytest

from hil.bench import Bench, BenchConfig
from hil.can.codec import BusDatabase
from hil.can.supervision import BusReceiver
from hil.clock import VirtualClock
from hil.errors import MapError, TcuError
from hil.faults import CanFault, Window
from hil.resources import dbc_dir
from hil.tcu.calibration import TcuCalibration
from hil.tcu.dtc import Dtc
from hil.tcu.node import TcuNode
from hil.tcu.values import TcuState

VEHICLE = dbc_dir() / "vehicle.dbc"
PLANT = dbc_dir() / "plant_io.dbc"


def _channel(request: pytest.FixtureRequest, name: str) -> str:
    return f"tcu-node-{request.node.name}-{name}"


@pytest.fixture()
def buses(request: pytest.FixtureRequest) -> Iterator[dict[str, can.BusABC]]:
    opened = {
        name: can.Bus(
            interface="virtual", channel=_channel(request, name), receive_own_messages=False
        )
        for name in ("vehicle", "plant")
    }
    yield opened
    for bus in opened.values():
        bus.shutdown()


def _node(
    buses: dict[str, can.BusABC], cal: TcuCalibration, tcu_map: Path | None = None
) -> TcuNode:
    return TcuNode(buses, vehicle_dbc=VEHICLE, plant_dbc=PLANT, calibration=cal, tcu_map=tcu_map)


def test_sends_safe_values_and_init_before_any_input(buses, cal, request) -> None:  # type: ignore[no-untyped-def]
    node = _node(buses, cal)
    listeners = {
        name: can.Bus(
            interface="virtual", channel=_channel(request, name), receive_own_messages=False
        )
        for name in ("vehicle", "plant")
    }
    try:
        dbs = {"vehicle": BusDatabase.load(VEHICLE), "plant": BusDatabase.load(PLANT)}
        rx = {
            name: BusReceiver(
                name, db, [c.frame_id for c in db.codecs.values() if c.name.startswith("TCU")]
            )
            for name, db in dbs.items()
        }
        seen: dict[str, list[dict[str, float]]] = {}
        counters: dict[str, list[int]] = {}
        for ms in range(0, 200):
            node.poll(ms * 1_000_000)
            for name, bus in listeners.items():
                while (msg := bus.recv(0)) is not None:
                    accepted = rx[name].accept(msg, ms * 1_000_000)
                    assert accepted is not None, (name, msg)
                    codec, values = accepted
                    seen.setdefault(codec.name, []).append(values)
                    ok, counter = codec.check_e2e(msg.data)
                    assert ok
                    if counter is not None:
                        counters.setdefault(codec.name, []).append(counter)
        # every TCU message at its DBC cycle time: 200 ms of 10/20/100 ms messages
        assert {k: len(v) for k, v in seen.items()} == {
            "TCU_ENG_REQ": 20,
            "TCU_STATUS": 10,
            "TCU_DISPLAY": 2,
            "TCU_CLUTCH_CMD": 20,
            "TCU_RAIL_CMD": 20,
        }
        assert counters["TCU_ENG_REQ"][:16] == [*range(15), 0]
        assert all(
            v["Clutch1PressureCmd"] == 0.0 == v["Clutch2PressureCmd"]
            for v in seen["TCU_CLUTCH_CMD"]
        )
        assert all(v["InterventionType"] == 0 for v in seen["TCU_ENG_REQ"])
        assert all(v["TcuState"] == TcuState.INIT for v in seen["TCU_STATUS"][:5])
        # no inputs at all, not even the ignition: the TCU is off, so it monitors nothing
        # (before ignition frames existed it raised NO_INPUTS_AT_START here)
        assert seen["TCU_STATUS"][-1]["TcuState"] == TcuState.INIT
        for ms in range(200, 1300):
            node.poll(ms * 1_000_000)
        assert node.outputs.tcu_state == TcuState.INIT
        assert node.outputs.active_dtc == 0 and node.memory.count == 0
        assert not node.ignition_on
        assert node.frame_counts["vehicle"]["received"] == 0
    finally:
        for bus in listeners.values():
            bus.shutdown()


def test_without_an_ignition_input_the_cycle_starts_at_power_up(buses, cal, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A TCU map without the optional ignition input: on from the first poll, and with no
    inputs at all the start-up timeout gives the safe state."""
    text = (Path(__file__).resolve().parents[2] / "hil/tcu/default_tcu_map.yaml").read_text()
    lines = [ln for ln in text.splitlines() if "IGNITION" not in ln and "Terminal15" not in ln]
    tcu_map = tmp_path / "no_ignition.yaml"
    tcu_map.write_text("\n".join(lines) + "\n")
    node = _node(buses, cal, tcu_map)
    for ms in range(0, 1300):
        node.poll(ms * 1_000_000)
    assert node.ignition_on
    assert node.outputs.tcu_state == TcuState.SAFE_STATE
    assert node.memory.is_active(Dtc.NO_INPUTS_AT_START)


class _Rig:
    def __init__(self, tag: str, cal: TcuCalibration, faults: list[CanFault]) -> None:
        self.bench = Bench(BenchConfig(run_tag=tag), VirtualClock(), faults=faults)
        self.buses = {
            name: can.Bus(
                interface="virtual",
                channel=self.bench.bus_specs[name].channel,
                receive_own_messages=False,
            )
            for name in ("vehicle", "plant")
        }
        self.node = _node(self.buses, cal)
        self.bench.add_node(self.node)
        self.status: list[tuple[float, float, float, float]] = []
        self.bench.add_observer(10_000_000, self._observe)

    def _observe(self, bench: Bench, now_ns: int) -> None:
        o = bench.observed
        self.status.append(
            (now_ns / 1e9, o["tcu_state"], o["tcu_active_dtc"], o["tcu_gear_actual"])
        )

    def close(self) -> None:
        for bus in self.buses.values():
            bus.shutdown()
        self.bench.close()


def _window(a: float, b: float | None) -> Window:
    return Window(int(a * 1e9), None if b is None else int(b * 1e9))


def test_stopped_engine_message_is_reported_in_tcu_status(cal) -> None:  # type: ignore[no-untyped-def]
    rig = _Rig("tcu-node-stop", cal, [CanFault("stop", "vehicle", _window(4.0, 6.0), "ENG_1")])
    try:
        rig.bench.inputs.selector = 3
        rig.bench.inputs.pedal_pct = 100.0
        rig.bench.run(8_000_000_000)
    finally:
        rig.close()
    during = [s for s in rig.status if 4.1 <= s[0] < 6.0]
    assert all(s[1] == TcuState.LIMP_HOME and s[2] == Dtc.ENGINE_MSG_LOST for s in during)
    assert len({s[3] for s in during}) == 1, "the gear changed while the engine was unknown"
    assert rig.status[-1][1] == TcuState.NORMAL and rig.status[-1][2] == 0
    sup = rig.node.receivers["vehicle"].counts["messages"]["ENG_1"]
    assert sup["accepted"] > 0


def test_corrupted_crc_on_rail_positions_holds_the_gear(cal) -> None:  # type: ignore[no-untyped-def]
    rig = _Rig(
        "tcu-node-crc", cal, [CanFault("bad_crc", "plant", _window(3.0, None), "MECH_RAILS")]
    )
    try:
        rig.bench.inputs.selector = 3
        rig.bench.inputs.pedal_pct = 100.0
        rig.bench.run(6_000_000_000)
    finally:
        rig.close()
    assert rig.node.frame_counts["plant"]["rejected"].get("bad_crc", 0) > 200
    late = [s for s in rig.status if s[0] > 3.1]
    assert all(s[1] == TcuState.LIMP_HOME and s[2] == Dtc.RAIL_POSITION_MSG_LOST for s in late)
    assert len({s[3] for s in late}) == 1


def test_needs_both_buses(cal, buses) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(TcuError, match="plant"):
        TcuNode(
            {"vehicle": buses["vehicle"]}, vehicle_dbc=VEHICLE, plant_dbc=PLANT, calibration=cal
        )


def test_map_is_checked_against_the_dbc(tmp_path: Path, cal, buses) -> None:  # type: ignore[no-untyped-def]
    text = (Path(__file__).parents[2] / "hil/tcu/default_tcu_map.yaml").read_text()
    bad = tmp_path / "map.yaml"
    bad.write_text(text.replace("EngineSpeed: engine_speed_rpm", "EngineSpd: engine_speed_rpm"))
    with pytest.raises(MapError, match=r"map\.yaml: .*ENG_1.*no signal 'EngineSpd'"):
        _node(buses, cal, bad)
