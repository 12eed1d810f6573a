"""The bench on the foreign example in virtual time, driven by the scripted TCU: the map binds
what the default map binds, commands actuate the plant, a stopped command brings the safe state,
and every sensor frame decodes to the default DBC's value at the same instant within the two
signals' resolutions."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from hil.bench import Bench, BenchConfig
from hil.clock import VirtualClock
from hil.signal_map import SignalMap, load_signal_map
from tests.bench.fake_tcu import FakeTcu, commands
from tests.foreign.conftest import FOREIGN_MAP, FOREIGN_TCU_MAP

MS = 1_000_000


def foreign_commands(
    clutch1: float = 0.0,
    clutch2: float = 0.0,
    rails: tuple[float, float, float, float] = (0, 0, 0, 0),
) -> dict[str, dict[str, float]]:
    """tests.bench.fake_tcu.commands() in the foreign DBC's names."""
    return {
        "Mech_Kupplung_Soll_01": {"MX_p_K1_Soll": clutch1, "MX_p_K2_Soll": clutch2},
        "Mech_Schaltstangen_Soll_01": {f"MX_s_Stange{i + 1}_Soll": r for i, r in enumerate(rails)},
        "Getriebe_13": {"GE_Eingriff_Art": 0, "GE_Moment_Anf": 0.0},
        "Getriebe_11": {
            "GE_Gang_Ist": 0,
            "GE_Gang_Ziel": 0,
            "GE_WH_Status": 2,
            "GE_Schaltung_aktiv": 0,
            "GE_Notlauf": 0,
            "GE_Zustand": 1,
            "GE_Fehlercode": 0,
            "GE_Fehleranzahl": 0,
        },
    }


def _bench(tag: str, signal_map: Path | None) -> Bench:
    return Bench(BenchConfig(signal_map=signal_map, run_tag=tag), VirtualClock())


@pytest.fixture
def bench(request: pytest.FixtureRequest) -> Iterator[Bench]:
    with _bench("foreign-" + request.node.name, FOREIGN_MAP) as b:
        yield b


#: Quantities the default matrix has and the foreign example leaves out: terminal 15 (the
#: IGNITION message); a TCU map without it runs its operation cycle from power-up.
OPTIONAL = {"ignition"}


def _bindings(m: SignalMap) -> tuple[set[str], set[str], set[str]]:
    sent = {q for bus in m.buses.values() for msg in bus.send for _, q in msg.signals} - OPTIONAL
    inputs = {s.input for b in m.buses.values() for r in b.receive for s in r.signals if s.input}
    return sent, inputs, set(m.observed_names())


def test_foreign_map_binds_everything_the_default_map_binds(foreign_map: SignalMap) -> None:
    assert _bindings(foreign_map) == _bindings(load_signal_map())
    assert foreign_map.e2e.profile == "vw_crc8_h2f"
    big_endian = [
        lay.big_endian
        for bus in foreign_map.buses.values()
        for codec in bus.db.codecs.values()
        for lay in codec.layouts.values()
    ]
    assert all(big_endian)


def test_commands_actuate_the_plant(bench: Bench) -> None:
    tcu = FakeTcu(bench, foreign_commands(clutch2=6.0, rails=(-8.0, 0.0, 0.0, 0.0)))
    bench.add_node(tcu)
    bench.run(400 * MS)
    tcu.close()
    assert bench.inputs.clutch2_pressure_cmd_bar == pytest.approx(6.0, abs=0.01)
    assert bench.inputs.rail1_target_mm == pytest.approx(-8.0, abs=0.005)
    sensors = bench.sensors
    assert sensors.clutch2_pressure_bar == pytest.approx(6.0, abs=0.1)
    assert sensors.shaft2_speed_rpm == pytest.approx(sensors.engine_speed_rpm, abs=1.0)
    assert bench.plant.truth.shaft1_gear == 1
    assert bench.observed["tcu_state"] == 1
    assert bench.observed["tcu_selector"] == 2
    assert all(e.valid for e in bench.events)
    assert all(r.counts["rejected"] == {} for r in bench.receivers.values())
    assert bench.receivers["plant"].counts["accepted"] >= 70  # both commands, 10 ms cycle


def test_a_stopped_command_brings_the_safe_state(bench: Bench) -> None:
    tcu = FakeTcu(bench, foreign_commands(clutch1=6.0, clutch2=4.0, rails=(0, 0, -8.0, 0)))
    bench.add_node(tcu)
    bench.run(300 * MS)
    assert bench.sensors.clutch1_pressure_bar > 5.5
    stop_at = bench.now_ns
    tcu.messages["Mech_Kupplung_Soll_01"].stopped = True
    tcu.messages["Mech_Schaltstangen_Soll_01"].stopped = True
    rail_before = bench.sensors.rail3_position_mm
    bench.run(300 * MS)
    tcu.close()
    invalid = [e for e in bench.events if not e.valid]
    assert {e.message for e in invalid} == {"Mech_Kupplung_Soll_01", "Mech_Schaltstangen_Soll_01"}
    assert min(e.time_ns for e in invalid) - stop_at <= 31 * MS
    assert bench.inputs.clutch1_pressure_cmd_bar == 0.0
    assert bench.sensors.clutch1_pressure_bar < 0.2
    assert bench.sensors.rail3_position_mm == pytest.approx(rail_before, abs=0.05)


def test_a_corrupted_crc_is_rejected(bench: Bench) -> None:
    tcu = FakeTcu(bench, foreign_commands(clutch1=6.0))
    bench.add_node(tcu)
    bench.run(100 * MS)
    tcu.messages["Mech_Kupplung_Soll_01"].corrupt_crc = True
    bench.run(100 * MS)
    tcu.close()
    rejected = bench.receivers["plant"].counts["rejected"]
    assert isinstance(rejected, dict)
    assert rejected.get("bad_crc", 0) >= 5
    assert bench.inputs.clutch1_pressure_cmd_bar == 0.0


def _decoded_by_quantity(bench: Bench, tcu: FakeTcu) -> dict[tuple[str, int], tuple[float, float]]:
    """(quantity, time) -> (decoded value, resolution) of every frame the TCU received."""
    out: dict[tuple[str, int], tuple[float, float]] = {}
    for bus_name, bus in bench.map.buses.items():
        by_id = {m.codec.frame_id: m for m in bus.send}
        for t, name, frame_id, data in tcu.received:
            if name != bus_name:
                continue
            msg = by_id[frame_id]
            values = msg.codec.decode(data)
            for signal, q in msg.signals:
                if signal in values:  # a multiplexed page carries only its own signals
                    out[(q, t)] = (values[signal], msg.codec.layouts[signal].scale)
    return out


def test_sensor_frames_decode_as_the_default_dbc_does() -> None:
    decoded = {}
    for tag, path, cmds in (
        ("same-default", None, commands(clutch1=5.0, rails=(-8.0, 0, 0, 0))),
        ("same-foreign", FOREIGN_MAP, foreign_commands(clutch1=5.0, rails=(-8.0, 0, 0, 0))),
    ):
        with _bench(tag, path) as b:
            b.inputs.pedal_pct = 30.0
            b.inputs.brake_pressure_bar = 12.0
            b.inputs.selector = 3
            tcu = FakeTcu(b, cmds)
            b.add_node(tcu)
            b.run(600 * MS)
            tcu.close()
            decoded[tag] = _decoded_by_quantity(b, tcu)
    default, foreign = decoded["same-default"], decoded["same-foreign"]
    common = set(default) & set(foreign)
    quantities = {q for q, _ in common}
    assert quantities == {q for q, _ in default} - OPTIONAL  # every quantity compared
    assert len(common) > 1000
    moving = set()
    for key in sorted(common):
        (a, res_a), (b, res_b) = default[key], foreign[key]
        if a != a or b != b:
            assert a != a and b != b, key  # both Init/Error, or neither
            continue
        assert abs(a - b) <= (res_a + res_b) / 2 + 1e-9, (key, a, b)
        if a != 0.0:
            moving.add(key[0])
    assert {"engine_speed_rpm", "clutch1_pressure_bar", "rail1_position_mm"} <= moving


def test_foreign_tcu_map_binds_every_controller_field(foreign_map: SignalMap) -> None:
    from hil.tcu import signals

    spec = signals.read_tcu_map(FOREIGN_TCU_MAP)
    assert spec.e2e == foreign_map.e2e  # bench and TCU agree on the protection
    dbs = {name: bus.db for name, bus in foreign_map.buses.items()}
    bound = signals.bind_tcu_map(spec, dbs)
    default = signals.read_tcu_map(None)

    def fields(tables: dict[str, dict[str, dict[str, str]]]) -> set[str]:
        return {f for msgs in tables.values() for sigs in msgs.values() for f in sigs.values()}

    assert fields(spec.receive) == fields(default.receive) - OPTIONAL
    assert fields(spec.send) == fields(default.send)
    assert all(v for g, v in bound.group_sources.items() if g not in OPTIONAL)
