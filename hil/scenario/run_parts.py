"""The parts a run is assembled from (bench wiring, UDS tester, trace columns), built by small
functions so that :func:`hil.scenario.runner.run_scenario` reads as the sequence of its parts."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from hil.bench import Bench
from hil.faults import Fault
from hil.signal_map import SignalMap

from .applicability import UDS_CHECK_TYPES, Applicability
from .model import Scenario
from .uds_actions import UdsSession
from .validity import MessageTiming

__all__ = ["TRACE_SIGNALS", "close_all", "fault_counter", "message_timings", "uds_session"]

# Trace columns (names in the scenario namespace); the observed TCU signals follow them.
TRACE_SIGNALS: tuple[str, ...] = (
    "speed_kmh",
    "vehicle_accel_mps2",
    "distance_m",
    "engine_speed_rpm",
    "engine_torque_nm",
    "fuel_cut",
    "shaft1_speed_rpm",
    "shaft2_speed_rpm",
    "gear",
    "shaft1_gear",
    "shaft2_gear",
    "clutch1_torque_nm",
    "clutch2_torque_nm",
    "clutch1_capacity_nm",
    "clutch2_capacity_nm",
    "clutch1_locked",
    "clutch2_locked",
    "clutch1_slip_rpm",
    "clutch2_slip_rpm",
    "clutch1_pressure_cmd_bar",
    "clutch2_pressure_cmd_bar",
    "sensors.clutch1_pressure_bar",
    "sensors.clutch2_pressure_bar",
    "sensors.line_pressure_bar",
    "wheel_torque_nm",
    "synchro_torque_nm",
    "clutch1_temp_c",
    "clutch2_temp_c",
    "clutch1_energy_j",
    "clutch2_energy_j",
    "rail1_position_mm",
    "rail2_position_mm",
    "rail3_position_mm",
    "rail4_position_mm",
    "rail1_target_mm",
    "rail2_target_mm",
    "rail3_target_mm",
    "rail4_target_mm",
    "engine_torque_request_nm",
    "engine_intervention",
    "pedal_pct",
    "brake_pressure_bar",
    "selector",
    "paddle_up",
    "paddle_down",
    "grade_pct",
)


def close_all(closers: list[Callable[[], object]]) -> None:
    first: BaseException | None = None
    for close in closers:
        try:
            close()
        except BaseException as exc:
            first = first or exc
    if first is not None:
        raise first


def fault_counter(faults: Sequence[Fault]) -> Callable[[int], int]:
    """The trace's ``faults_active``: how many of ``faults`` are active at a time (with no
    faults, always 0: nothing to look at per row)."""
    windows = tuple(f.window for f in faults)
    if not windows:
        return lambda t_ns: 0
    return lambda t_ns: sum(1 for w in windows if w.active(t_ns))


def _declared_p2(scenario: Scenario) -> tuple[float, float] | None:
    """(P2, P2*) in ms as the TCU description declares them (None: the tester's defaults, 50
    and 5000 ms, until a session response gives the TCU's own)."""
    description = scenario.tcu.description
    if description is None or description.diagnostics is None:
        return None
    return description.diagnostics.p2_ms, description.diagnostics.p2_star_ms


def _fault_classes(scenario: Scenario) -> dict[int, str]:
    """DTC number -> fault class, as the TCU description declares them (empty: none)."""
    description = scenario.tcu.description
    if description is None or description.diagnostics is None:
        return {}
    return {d.number: d.fault_class for d in description.diagnostics.dtcs}


def uds_session(
    scenario: Scenario, bench: Bench, applicability: Applicability
) -> UdsSession | None:
    """The bench's UDS tester, when the scenario sends a request or checks through UDS (and
    the TCU serves UDS: without an address its UDS checks do not apply)."""
    uds_checks = tuple(c for c in applicability.checks if isinstance(c, UDS_CHECK_TYPES))
    addressing = scenario.diagnostics
    if addressing is None or (not applicability.actions and not uds_checks):
        return None
    session = UdsSession(
        addressing,
        applicability.actions,
        uds_checks,
        lambda msg: bench.send_frame(addressing.bus, msg),
        lambda: bench.now_ns,
        _fault_classes(scenario),
        _declared_p2(scenario),
    )
    bench.attach_tester(session.on_frame, addressing)
    return session


def message_timings(signal_map: SignalMap, bench: Bench) -> list[MessageTiming]:
    """What the verdict needs of each message the bench receives."""
    return [
        MessageTiming(
            bus,
            rm.codec.name,
            bench.receivers[bus].supervisor(rm.codec.frame_id).timeout_ns,
            round(rm.codec.cycle_time_ms * 1_000_000) if rm.codec.cycle_time_ms else None,
        )
        for bus, bus_map in signal_map.buses.items()
        for rm in bus_map.receive
    ]
