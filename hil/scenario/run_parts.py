"""The parts a run is assembled from, each opened by one small function.

A run is one lifetime (OpenHTF's executor, Python's :class:`contextlib.ExitStack`): every
builder here takes the run's :class:`RunStack` and registers its part's close on it as the part
is made, so a run that fails half-way closes exactly what was opened, in reverse, and a new kind
of node or output is one more builder, not edits inside a long function.  The order in which
:func:`hil.scenario.runner.run_scenario` opens them is the order they close in reverse: the
recorder first (closed last: the log is flushed after the bench and every node have stopped),
then the plant, the bench and its event sinks, the nodes, and the trace (closed first).

The nodes (the TCU by kind, FMUs) are in :mod:`.run_nodes`; the stop conditions of the step
loop in :mod:`.startup`.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from hil.bench import Bench, BenchConfig
from hil.can.event_spool import EventSpool
from hil.clock import Clock
from hil.errors import ConfigError
from hil.faults import Fault
from hil.recorder import CanRecorder
from hil.recorder_mf4 import Mf4Recorder
from hil.signal_map import SignalMap

from .applicability import UDS_CHECK_TYPES, Applicability
from .checks import CheckMonitor, signals_read
from .metrics import RunMetrics
from .model import Scenario
from .options import CAN_LOG, EVENTS_SPOOL, LOG_FORMATS, TRACE_CSV, RunOptions
from .signals import SignalNames
from .timeline import TimelinePlayer
from .trace import TraceWriter
from .uds_actions import UdsSession
from .validity import MessageTiming, PeriodTracker

__all__ = [
    "TRACE_SIGNALS",
    "RunInputs",
    "RunMode",
    "RunStack",
    "Verdict",
    "fault_counter",
    "message_timings",
    "open_bench",
    "open_event_sinks",
    "open_plant_fmu",
    "open_recorder",
    "open_trace",
    "open_uds",
    "open_verdict",
    "run_mode",
]

_NS = 1_000_000_000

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


class RunStack(contextlib.ExitStack):
    """The run's one lifetime: :meth:`close_with` registers a part's close as the part is made.

    On exit every close runs, in reverse, whatever the others raise (a full disk fails the
    trace and then the log: buses are still shut down and files closed), and the *first* close
    that raised is raised, in place of what ended the run: the close errors an
    :class:`~contextlib.ExitStack` would chain, last one on top, are reported first-first, as
    the run's hand-written ``finally`` did before it.
    """

    def __init__(self) -> None:
        super().__init__()
        self._errors: list[BaseException] = []
        self.push(self._raise_first)  # pushed first: runs after every close

    def close_with(self, close: Callable[..., object], *args: object) -> None:
        """Call ``close(*args)`` when the run ends (after the parts opened later)."""
        self.callback(self._guarded, close, args)

    def _guarded(self, close: Callable[..., object], args: tuple[object, ...]) -> None:
        try:
            close(*args)
        except BaseException as exc:
            self._errors.append(exc)

    def _raise_first(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> bool:
        if self._errors:
            raise self._errors[0]
        return False


@dataclass(frozen=True)
class RunInputs:
    """What a run is built from, every one already checked (bad input fails before anything
    is opened or written)."""

    scenario: Scenario
    signal_map: SignalMap
    applicability: Applicability
    options: RunOptions
    work: Path
    """The staging folder the run writes into."""
    calibration: Any = None
    """The reference TCU's calibration (None: the TCU is not the reference one)."""


@dataclass(frozen=True)
class RunMode:
    """How the run keeps time: ``realtime`` (the wall clock paces it: real buses or an external
    TCU on them) and ``sil`` (the lock-step address of an external TCU; None: none)."""

    realtime: bool
    sil: str | None


def run_mode(scenario: Scenario, options: RunOptions) -> RunMode:
    """The run's time keeping from the TCU's kind and the options (raises
    :class:`~hil.errors.ConfigError` for a combination that cannot run)."""
    sil = options.sil if scenario.tcu.kind == "external" else None
    if options.sil is not None and sil is None:
        raise ConfigError("--sil runs an external TCU in lock-step: use it with --tcu external")
    if sil is not None and options.realtime:
        raise ConfigError("--sil runs in virtual time; --realtime is for TCUs on real buses")
    if sil is not None:
        wired = [s for s in scenario.buses if s.interface != "virtual"]
        if wired:
            raise ConfigError(
                f"--sil runs on the bench's own virtual buses; bus spec {wired[0]} cannot be "
                "used with it"
            )
    return RunMode(options.realtime or (scenario.tcu.kind == "external" and sil is None), sil)


def open_recorder(stack: RunStack, run: RunInputs, epoch_s: float) -> CanRecorder | Mf4Recorder:
    """The CAN log of the run folder (``--log-format``), closed last of all."""
    channels = list(run.signal_map.buses)
    recorder: CanRecorder | Mf4Recorder
    if run.options.log_format == "mf4":
        recorder = Mf4Recorder(run.work / LOG_FORMATS["mf4"], channels, start_epoch_s=epoch_s)
    else:
        recorder = CanRecorder(run.work / CAN_LOG, channels, start_epoch_s=epoch_s)
    stack.close_with(recorder.close)
    return recorder


def open_plant_fmu(stack: RunStack, run: RunInputs) -> Any:
    """The plant FMU in place of the built-in plant (``--plant-fmu``), or None."""
    if run.options.plant_fmu is None:
        return None
    from hil.fmi.plant import FmuPlant

    plant = FmuPlant.open(run.options.plant_fmu, run.options.plant_map, run.scenario.step_ns)
    stack.close_with(plant.close)
    return plant


def open_bench(
    stack: RunStack,
    run: RunInputs,
    config: BenchConfig,
    clock: Clock,
    recorder: CanRecorder | Mf4Recorder,
    plant: Any,
) -> Bench:
    """The bench on its buses, recording into ``recorder`` (its buses shut down at the end)."""
    bench = Bench(
        config,
        clock,
        faults=run.scenario.faults,
        recorder=recorder,
        signal_map=run.signal_map,
        plant=plant,
    )
    stack.close_with(bench.close)
    return bench


def open_event_sinks(
    stack: RunStack, run: RunInputs, bench: Bench
) -> tuple[EventSpool, PeriodTracker]:
    """Every supervision event streamed to the staging folder (the spool becomes events.csv)
    and folded into the verdict's invalid periods as it comes."""
    spool = EventSpool(run.work / EVENTS_SPOOL)
    stack.close_with(spool.close)
    bench.event_log.add_sink(spool)
    scenario = run.scenario
    periods = PeriodTracker(
        message_timings(run.signal_map, bench),
        scenario.faults,
        scenario.allow,
        startup_ns=int(scenario.tcu.startup_timeout_s * _NS),
    )
    bench.event_log.add_sink(periods)
    return spool, periods


def open_uds(run: RunInputs, bench: Bench) -> UdsSession | None:
    """The bench's UDS tester, when the scenario sends a request or checks through UDS (and
    the TCU serves UDS: without an address its UDS checks do not apply)."""
    scenario, applicability = run.scenario, run.applicability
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


@dataclass(frozen=True)
class Verdict:
    """What judges the run as it goes: the metrics and the checks' monitor (both sampled every
    step), and the UDS tester whose exchanges some checks read (None: no UDS)."""

    metrics: RunMetrics
    monitor: CheckMonitor
    uds: UdsSession | None


def open_verdict(stack: RunStack, run: RunInputs, bench: Bench, uds: UdsSession | None) -> Verdict:
    """The per-step observers, in their order: the timeline played onto the inputs, metrics and
    checks sampled, the UDS tester stepped; then the trace (:func:`open_trace`)."""
    scenario, signal_map = run.scenario, run.signal_map
    names = SignalNames(signal_map.observed_names(), signal_map.received_names())
    observed = tuple(sorted(signal_map.observed_names()))
    columns = (*TRACE_SIGNALS, *observed)
    getters = names.getters(bench, {*signals_read(run.applicability.checks), *columns})
    player = TimelinePlayer(
        scenario.changes,
        scenario.initial,
        defaults={"adhesion": bench.plant.params.body.adhesion},
    )
    player.start(bench.inputs)
    metrics = RunMetrics(scenario.step_ns / _NS)
    monitor = CheckMonitor(run.applicability.checks, getters)
    truth = bench.plant.truth
    inputs = bench.inputs
    gear_target = getters.get("tcu_gear_target") if "tcu_gear_target" in observed else None
    nan = float("nan")

    def on_step(b: Bench, t_ns: int) -> None:
        player.apply(inputs, t_ns)
        metrics.sample(truth, inputs.pedal_pct, gear_target() if gear_target else nan)
        monitor.sample(t_ns)

    bench.add_observer(scenario.step_ns, on_step)
    if uds is not None:
        session = uds
        bench.add_observer(scenario.step_ns, lambda b, t_ns: session.step(t_ns))
    open_trace(stack, run, bench, names, columns, metrics)
    return Verdict(metrics, monitor, uds)


def open_trace(
    stack: RunStack,
    run: RunInputs,
    bench: Bench,
    names: SignalNames,
    columns: Sequence[str],
    metrics: RunMetrics,
) -> None:
    """trace.csv (closed first of all): its first row at t = 0 now, then one every
    ``trace_ms`` of bench time (the columns, the faults active, the metrics' jerk since the
    previous row)."""
    trace = TraceWriter(
        run.work / TRACE_CSV,
        [c.removeprefix("sensors.") for c in columns] + ["faults_active", "jerk_mps3"],
    )
    stack.close_with(trace.close)
    read_columns = names.row_reader(bench, columns)
    faults_active = fault_counter(run.scenario.faults)
    trace_ns = run.scenario.trace_ns

    def on_trace(b: Bench, t_ns: int) -> None:
        if 0 < t_ns < trace_ns:  # the bench's first call comes after step 1; rows stay on
            return  # multiples of trace_ms
        row = read_columns()
        row.append(faults_active(t_ns))
        row.append(metrics.take_jerk())
        trace.write(t_ns, row)

    on_trace(bench, 0)
    bench.add_observer(trace_ns, on_trace)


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
