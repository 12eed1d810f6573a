"""The Hyundai/Kia-style example: its DBC loads unmodified, the maps say what it lacks.

Checked on the compiled maps themselves: the broken and the extended message it carries load
with a warning; checksums in the last byte under several names; counter-only messages count
through the counter's whole range; cycle times come from the maps; the selector's other codes
(D = 5, N = 6, R = 7) and the TCU state's other codes are bound by value-table name both ways;
a signal with no start value sends the map's constant; the TCU map leaves optional fields out
and declares the brake input group over two messages."""

from __future__ import annotations

import math

import pytest

from hil.can.codec import frame_key
from hil.signal_map import SignalMap, load_signal_map
from hil.tcu.signals import bind_tcu_map, load_tcu_databases, read_tcu_map
from hil.tcu.values import OPTIONAL_INPUTS, OPTIONAL_OUTPUTS
from tests.foreign_hkmc.conftest import HKMC_MAP, HKMC_TCU_MAP


@pytest.fixture(scope="module")
def said() -> list[str]:
    return []


@pytest.fixture(scope="module")
def hkmc(said: list[str]) -> SignalMap:
    return load_signal_map(HKMC_MAP, warn=said.append)


def _send(smap: SignalMap, name: str):
    return next(s for s in smap.buses["vehicle"].send if s.codec.name == name)


def test_the_dbc_loads_unmodified_with_one_warning(hkmc: SignalMap, said: list[str]) -> None:
    db = hkmc.buses["vehicle"].db
    assert said == [
        f"{db.path}: message BCM_STATUS is not in the map and is ignored: signals CF_Bcm_Light "
        "and CF_Bcm_Wiper overlap; signal CF_Bcm_Horn ends past the message's 4 bytes"
    ]
    # EMS11 and the diagnostic frame with its number as a 29-bit id are two messages
    assert db.codecs[frame_key(0x316, False)].name == "EMS11"
    assert db.codecs[frame_key(0x316, True)].name == "DIAG_EMS11_EXT"


def test_e2e_checksum_in_the_last_byte_and_counter_only_messages(hkmc: SignalMap) -> None:
    ems11 = _send(hkmc, "EMS11").codec
    assert ems11.e2e is not None
    assert (ems11.e2e.crc_signal, ems11.e2e.crc_byte, ems11.e2e.data_id) == ("CHECKSUM", 7, 0x316)
    tcs13 = _send(hkmc, "TCS13").codec
    assert tcs13.e2e is not None and tcs13.e2e.crc_signal == "CheckSum_TCS13"
    for name in ("EMS12", "LVR12", "CLU11"):
        e2e = _send(hkmc, name).codec.e2e
        assert e2e is not None and e2e.counter_only and e2e.counter_modulo == 16, name
    payload = ems11.encode({"N": 800.0}, 3)
    assert ems11.check_e2e(payload) == (True, 3)
    assert ems11.decode(payload)["COUNTER"] == 3


def test_cycle_times_come_from_the_map(hkmc: SignalMap) -> None:
    assert {s.codec.name: s.codec.cycle_time_ms for s in hkmc.buses["vehicle"].send} == {
        "EMS11": 10, "EMS12": 10, "LVR12": 20, "WHL_SPD11": 20, "TCS13": 20, "CLU11": 20,
    }


def test_the_selector_is_bound_by_value_table_name(hkmc: SignalMap) -> None:
    lever = _send(hkmc, "LVR12")
    (signal, table), = lever.enums
    assert signal == "CF_Lvr_Gear"
    # the bench's P R N D S (0..4) go out as the DBC's P R N D Sport (0, 7, 6, 5, 8)
    assert [table[float(c)] for c in range(5)] == [0.0, 7.0, 6.0, 5.0, 8.0]
    assert math.isnan(table[5.0])  # M: the lever has none, sends SNA
    codec = lever.codec
    assert codec.decode(codec.encode({"CF_Lvr_Gear": table[3.0]}, 0))["CF_Lvr_Gear"] == 5.0


def test_received_enums_map_back_to_the_bench_codes(hkmc: SignalMap) -> None:
    tcu12 = next(r for r in hkmc.buses["vehicle"].receive if r.codec.name == "TCU12")
    by_name = {s.signal: s.enum for s in tcu12.signals}
    assert by_name["CUR_GR"] is not None and by_name["CUR_GR"][14.0] == 7.0  # R
    assert by_name["TCU_STAT"] == {7.0: 0.0, 0.0: 1.0, 1.0: 2.0, 2.0: 3.0, 3.0: 4.0}
    tcu11 = next(r for r in hkmc.buses["vehicle"].receive if r.codec.name == "TCU11")
    kind = next(s for s in tcu11.signals if s.signal == "TQ_INTV_TYPE")
    assert kind.enum == {0.0: 0.0, 2.0: 1.0, 1.0: 2.0}  # Reduction = limit, Increase = raise


def test_a_constant_replaces_a_missing_start_value(hkmc: SignalMap) -> None:
    ems12 = _send(hkmc, "EMS12").codec
    assert ems12.decode(ems12.encode({}, 0))["TQ_FRIC"] == 0.0  # not raw 0 = -100 Nm


def test_library_names_resolve_to_this_matrix(hkmc: SignalMap) -> None:
    assert hkmc.resolve_message("vehicle", "ENG_1") == "EMS11"
    assert hkmc.resolve_message("vehicle", "TCU_STATUS") == "TCU12"
    assert hkmc.resolve_target("vehicle", "ESP_BRAKE", "VehicleSpeed") == ("CLU11", "CF_Clu_Vanz")
    assert hkmc.resolve_message("plant", "TCU_CLUTCH_CMD") == "TCU_CLUTCH_CMD"  # inherited bus


def test_the_tcu_map_leaves_optional_fields_out_and_groups_brake_over_two_messages(
    hkmc: SignalMap,
) -> None:
    spec = read_tcu_map(HKMC_TCU_MAP)
    dbs = load_tcu_databases(spec, {n: b.db.path for n, b in hkmc.buses.items()})
    bound = bind_tcu_map(spec, dbs)
    placed = {f for m in (*bound.receive, *bound.send) for _, f in m.signals}
    left_out = (OPTIONAL_INPUTS | OPTIONAL_OUTPUTS) - placed
    assert left_out == {
        "engine_torque_drag_nm", "driving_direction", "display_gear", "display_mode",
        "shift_active", "selector_actual", "ignition",  # no terminal 15: cycle from power-up
    }
    assert bound.group_sources["brake"] == (("vehicle", 0x394), ("vehicle", 0x4F1))


def test_hil_tcu_runs_on_the_dbc_its_map_names(tmp_path) -> None:  # type: ignore[no-untyped-def]
    import subprocess
    import sys

    proc = subprocess.run(
        [
            sys.executable, "-m", "hil", "tcu", "--tcu-map", str(HKMC_TCU_MAP),
            "--bus", "vehicle=virtual:hkmc-veh", "--bus", "plant=virtual:hkmc-plant",
            "--duration", "0.05",
        ],
        capture_output=True, text=True, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert "hil tcu: stopped; vehicle sent" in proc.stderr


def test_a_scenario_may_send_a_named_value_such_as_sna(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from hil.scenario.loader import load_scenario

    path = tmp_path / "sna.yaml"
    path.write_text(
        "scenario: sna\nduration_s: 1\n"
        "faults:\n  - {can: override_signal, message: ESP_BRAKE, signal: VehicleSpeed,"
        " value: SNA, start_s: 0.5}\n"
    )
    scenario = load_scenario(path, signal_map=HKMC_MAP, tcu_map=HKMC_TCU_MAP)
    (fault,) = scenario.faults
    assert (fault.message, fault.signal) == ("CLU11", "CF_Clu_Vanz")
    assert math.isnan(fault.value)  # a reserved name: the encoder sends it (raw 511 "SNA")
    smap = load_signal_map(HKMC_MAP, warn=lambda text: None)
    clu11 = _send(smap, "CLU11").codec
    assert clu11.encode({"CF_Clu_Vanz": fault.value}, 0)[:2] == bytes([0xFF, 0x01])
