"""Run one scenario on the bench and write its run folder.

:func:`run_scenario` is the whole job behind ``hil run`` and the pytest plugin: build the bench
(signal map, buses, faults, recorder), the TCU (the reference one on its own bus objects, or none
for external firmware), play the timeline, sample metrics and checks online, write the trace as
it goes, then evaluate and write the outputs.  Everything is written into a hidden temporary
folder beside the target and renamed into place at the end, so a run that fails to start or
crashes never leaves a half-written run folder; bad input fails before anything is opened.

The run is assembled from parts (:mod:`.run_parts`: recorder, plant, bench and its event sinks,
UDS tester, metrics and checks, trace; :mod:`.run_nodes`: the TCU by kind and the FMU nodes),
each opened by one function that registers its close on one :class:`~.run_parts.RunStack`
(an :class:`contextlib.ExitStack`): closing, signal handling and the result are each written
once, in :func:`_run_in`, :func:`_drive` and :func:`_result`.

Time: scenario time 0 is bench time 0 ("ignition on").  Every message by which the TCU
actuates the plant (clutch and rail commands, torque intervention) must be valid by
``tcu.startup_timeout_s``, else the run stops with a :class:`~hil.errors.TcuError` (for
external firmware: not connected or not running).  An
external TCU on the buses runs in its own process, so ``tcu: external`` runs in real time;
with ``RunOptions.sil`` it runs in lock-step instead (:mod:`hil.sil.server`: the bench listens
on that address and owns the virtual time).  A lock-step TCU that fails mid-run (watchdog,
disconnect, garbage) ends the run there: the folder is kept, ``timing.aborted`` says why and
:attr:`RunResult.aborted` carries the one line the CLI prints.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import can

from hil.bench import Bench, BenchConfig
from hil.can.event_log import EventLog
from hil.can.event_spool import EventSpool
from hil.can.supervision import SupervisionEvent
from hil.clock import Clock, RealTimeClock, VirtualClock
from hil.errors import ConfigError, MapError, TcuError
from hil.faults import CanFault
from hil.interrupts import deferred, discard_pending, starting_up, take_pending
from hil.recorder import VIRTUAL_EPOCH_S, CanRecorder
from hil.recorder_mf4 import Mf4Recorder
from hil.resources import package_version
from hil.signal_map import SignalMap, load_signal_map
from hil.startup_gc import release as release_startup_gc
from hil.uds.tester import Exchange
from plant import compiled as plant_compiled

from .applicability import resolve, with_not_applicable
from .measurements import Measurement
from .model import Scenario
from .options import (
    CAN_LOG,
    EVENTS_CSV,
    EVENTS_SPOOL,
    JUNIT_XML,
    LOG_FORMATS,
    SCENARIO_COPY,
    SUMMARY_JSON,
    TRACE_CSV,
    TRACE_MF4,
    RunOptions,
)
from .run_nodes import open_nodes
from .run_parts import (
    RunInputs,
    RunMode,
    RunStack,
    Verdict,
    open_bench,
    open_event_sinks,
    open_plant_fmu,
    open_recorder,
    open_uds,
    open_verdict,
    run_mode,
)
from .startup import StartupWatch, stopper
from .validity import InvalidPeriod, PeriodTracker

__all__ = [
    "CAN_LOG",
    "EVENTS_CSV",
    "EVENTS_SPOOL",
    "JUNIT_XML",
    "LOG_FORMATS",
    "SCENARIO_COPY",
    "SUMMARY_JSON",
    "TRACE_CSV",
    "TRACE_MF4",
    "RunOptions",
    "RunResult",
    "run_scenario",
]

_NS = 1_000_000_000
_RUN_COUNTER = itertools.count(1)


@dataclass
class RunResult:
    """The finished run as plain data (what the reports are written from)."""

    scenario: Scenario
    passed: bool
    metrics: dict[str, Any]
    checks: list[Measurement]
    timing: dict[str, Any]
    frames: dict[str, Any]
    events: list[SupervisionEvent] = field(default_factory=list)
    """Supervision events: from a run, the most recent ones (at most
    :data:`~hil.can.event_log.EVENT_WINDOW`; the full list is in the run folder's events.csv);
    a result built by hand may list them all here (with no ``events_spool``)."""
    event_log: EventLog | None = None
    """Every event counted by (bus, message, valid, reason); None: count ``events``."""
    events_spool: Path | None = None
    """The file holding every event, in order, while the run folder is written
    (:mod:`hil.can.event_spool`): events.csv is written from it, then it is removed and this
    is None.  None from the start: ``events`` is the full list."""
    invalid_periods: list[InvalidPeriod] = field(default_factory=list)
    """The invalid periods of messages received from the TCU (an undeclared one fails): all of
    them, or the earliest of each kind when ``invalid_period_count`` says there were more."""
    invalid_period_count: int | None = None
    """How many invalid periods the run had (None: as many as listed)."""
    unexpected_period_count: int | None = None
    """How many of them no declaration covers (None: as many as listed)."""
    buses: dict[str, str] = field(default_factory=dict)
    """The bus specs the run used, by bus name (``NAME=INTERFACE:CHANNEL[,k=v]``)."""
    folder: Path | None = None
    files: list[str] = field(default_factory=list)
    interrupted: bool = False
    """Stopped by SIGINT/SIGTERM before its end: the folder holds what was recorded up to then
    (``timing.interrupted_at_s``) and the verdict is a fail."""
    aborted: str | None = None
    """The external lock-step TCU failed mid-run (this line says how and when): the folder
    holds the run up to then, ``timing.aborted`` repeats the line, the verdict is a fail."""
    uds_exchanges: list[Exchange] = field(default_factory=list)
    """Every UDS request of the bench's tester and its responses (events.csv)."""
    diagnostics: dict[str, Any] | None = None
    """summary.json's ``diagnostics`` (exchanges, the DTCs read with their status), when the
    scenario used UDS."""
    not_applicable: str | None = None
    """The whole scenario does not apply to the TCU under test (its ``requires:``): why."""
    start_epoch_s: float = 0.0
    """The Unix time the run's bench time 0 stands for in its logs (fixed in virtual time)."""

    def summary(self) -> dict[str, Any]:
        """The run folder's ``summary.json`` (contract: DESIGN.md's keys; keys are added, never
        removed or renamed)."""
        return {
            "scenario": self.scenario.name,
            "passed": self.passed,
            "status": self.status,
            **({"not_applicable": self.not_applicable} if self.not_applicable else {}),
            "metrics": self.metrics,
            "checks": [m.as_record() for m in self.checks],
            "timing": self.timing,
            "frames": self.frames,
            "supervision": {
                "passed": self.supervision_passed,
                "invalid_periods": [p.as_record() for p in self.invalid_periods],
                **(
                    {"invalid_periods_not_listed": self.periods_not_listed}
                    if self.periods_not_listed
                    else {}
                ),
            },
            "seed": self.scenario.seed,
            "tcu": tcu_record(self.scenario, lockstep=self.timing.get("lockstep")),
            "scenario_path": str(self.scenario.path),
            "scenario_sha256": _sha256(self.scenario.path),
            "dct_hil_version": dct_hil_version(),
            "buses": dict(self.buses),
            "faults": [f.landing() for f in self.scenario.faults if isinstance(f, CanFault)],
            **({"diagnostics": self.diagnostics} if self.diagnostics is not None else {}),
        }

    @property
    def status(self) -> str:
        """``passed``, ``failed``, or ``not_applicable``: nothing failed and no check applied
        (the TCU does not declare what the scenario needs)."""
        if not self.passed:
            return "failed"
        if self.checks and all(m.passed is None for m in self.checks):
            return "not_applicable"
        return "passed"

    @property
    def supervision_passed(self) -> bool:
        """No undeclared invalid period (the earliest undeclared ones are always listed)."""
        return self.unexpected_count == 0

    @property
    def unexpected_periods(self) -> list[InvalidPeriod]:
        """The undeclared periods listed (``unexpected_count`` counts them all)."""
        return [p for p in self.invalid_periods if not p.expected]

    @property
    def unexpected_count(self) -> int:
        """How many invalid periods no declaration covers, listed or not."""
        if self.unexpected_period_count is not None:
            return self.unexpected_period_count
        return sum(1 for p in self.invalid_periods if not p.expected)

    @property
    def periods_not_listed(self) -> int:
        """How many invalid periods ``invalid_periods`` leaves out (0: it lists them all)."""
        if self.invalid_period_count is None:
            return 0
        return self.invalid_period_count - len(self.invalid_periods)

    @property
    def failed_checks(self) -> list[Measurement]:
        """The checks that count against the verdict (not the not-applicable ones)."""
        return [m for m in self.checks if m.failed]

    @property
    def not_applicable_checks(self) -> list[Measurement]:
        return [m for m in self.checks if m.passed is None]


def dct_hil_version() -> str:
    """The installed dct-hil's version ("unknown" when run from a bare checkout)."""
    return package_version() or "unknown"


def tcu_record(scenario: Scenario, lockstep: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """What the bench knows of the TCU it ran against: type, name, version (None: unknown,
    an external TCU's identity is read over UDS where a scenario asks for it; a lock-step TCU
    is named by its HELLO, ``lockstep`` being summary.json's ``timing.lockstep``), and the TCU
    description the verdict resolved names through (its file or ``builtin:NAME``; None: none)."""
    tcu = scenario.tcu
    description = tcu.description.source if tcu.description is not None else None
    if tcu.kind == "reference":
        return {
            "type": "reference",
            "name": "dct-hil reference TCU",
            "version": dct_hil_version(),
            "calibration": tcu.calibration,
            "tcu_map": tcu.tcu_map,
            "description": description,
        }
    if tcu.kind == "fmu":
        return {
            "type": "fmu",
            "name": None,
            "version": None,
            "fmu": Path(tcu.fmu or "").name,
            "description": description,
        }
    name = lockstep.get("tcu") if lockstep is not None else None
    return {"type": tcu.kind, "name": name, "version": None, "description": description}


def _sha256(path: Path) -> str | None:
    import hashlib

    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def default_out_dir(scenario: Scenario, root: Path = Path("runs")) -> Path:
    """``runs/<scenario>-<UTC timestamp>`` (seconds; a suffix keeps it unique)."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    candidate = root / f"{scenario.name}-{stamp}"
    n = 2
    while candidate.exists():
        candidate = root / f"{scenario.name}-{stamp}-{n}"
        n += 1
    return candidate


def run_scenario(scenario: Scenario, out_dir: Path, options: RunOptions | None = None) -> RunResult:
    """Run ``scenario`` and write its run folder at ``out_dir`` (which must not exist).

    Raises a :class:`~hil.errors.HilError` for anything the user can fix (signal map, bus spec,
    calibration, an external TCU that never answers); then no folder is left behind.
    """
    options = options if options is not None else RunOptions()
    out_dir = Path(out_dir)
    _check_out_dir(out_dir)
    # the scenario's vocabulary bound to the TCU's description: bad input fails here, before
    # anything is opened or written
    applicability = resolve(scenario, scenario.tcu.description)
    signal_map = load_signal_map(scenario.signal_map)
    calibration = None
    if scenario.tcu.kind == "reference":
        from hil.tcu.calibration import load_calibration

        missing = [b for b in ("vehicle", "plant") if b not in signal_map.buses]
        if missing:
            raise MapError(
                f"{signal_map.path}: the reference TCU needs the buses 'vehicle' and 'plant'; "
                f"the signal map has no {' and no '.join(repr(b) for b in missing)}"
            )
        calibration = load_calibration(scenario.tcu.calibration)
    created = [d for d in (out_dir.parent, *out_dir.parent.parents) if not d.exists()]
    # A Ctrl-C or SIGTERM while the lock and the staging folder are being made is held until
    # both exist and are known here (a signal between creating one and holding its name left
    # ``.NAME.lock`` or ``.NAME.tmp-*`` behind), then taken: both are removed, nothing kept.
    with deferred():
        return _stage_and_run(
            scenario, out_dir, created, signal_map, calibration, options, applicability
        )


def _stage_and_run(
    scenario: Scenario,
    out_dir: Path,
    created: list[Path],
    signal_map: SignalMap,
    calibration: Any,
    options: RunOptions,
    applicability: Any,
) -> RunResult:
    """Lock ``out_dir``, make its staging folder, run into it and rename it into place (signals
    held by the caller's :func:`deferred` until the staging exists)."""
    lock: int | None = None
    work: Path | None = None
    try:
        out_dir.parent.mkdir(parents=True, exist_ok=True)
        lock = _lock_out_dir(out_dir)
        _check_out_dir(out_dir)  # again, now that no other run can take it
        work = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    except OSError as exc:
        _unlock(out_dir, lock)
        raise ConfigError(
            f"{out_dir}: cannot create the run folder ({exc.strerror or exc})"
        ) from None
    except BaseException:
        _unlock(out_dir, lock)
        if work is not None:
            _remove_partial(work, created)
        raise
    assert work is not None
    try:
        take_pending()  # a signal while the folder was being made: stop before the run
        # From here a Ctrl-C or SIGTERM stops the run between two steps (never inside one)
        # and is then absorbed: the folder of what was run is written and renamed into place
        # in full, whether the run ended or was interrupted.
        with deferred():
            result = _run_in(
                RunInputs(scenario, signal_map, applicability, options, work, calibration)
            )
            if result.timing.get("mode") == "realtime":
                # achieved cycle times and bus load: exact by construction in virtual time
                _add_bus_timing(result, signal_map, work / LOG_FORMATS[options.log_format])
            if options.trace_format == "mf4":
                from .trace_mf4 import write_trace_mf4

                write_trace_mf4(
                    work / TRACE_CSV, work / TRACE_MF4, start_epoch_s=result.start_epoch_s
                )
            from .reports import write_reports

            result.files = write_reports(
                result, work, plots=options.plots, can_log=LOG_FORMATS[options.log_format]
            )
            if options.trace_format == "mf4":
                result.files = sorted([*result.files, TRACE_MF4])
            (work / EVENTS_SPOOL).unlink(missing_ok=True)  # now in events.csv
            result.events_spool = None
            os.replace(work, out_dir)
            result.folder = out_dir
            discard_pending()
        return result
    except OSError as exc:  # a full disk, a folder removed under the run: nothing half-kept
        # (signals are held here: a start-up that failed left starting_up() on its way out)
        _unlock(out_dir, lock)
        lock = None
        _remove_partial(work, created)
        raise ConfigError(
            f"{out_dir}: cannot write the run folder ({exc.strerror or exc}); nothing was kept"
        ) from None
    except BaseException:
        _unlock(out_dir, lock)
        lock = None
        _remove_partial(work, created)
        raise
    finally:
        _unlock(out_dir, lock)


def _check_out_dir(out_dir: Path) -> None:
    try:
        link, exists = out_dir.is_symlink(), out_dir.exists()
    except OSError as exc:  # a name too long for the OS
        raise ConfigError(
            f"{out_dir}: cannot create the run folder ({exc.strerror or exc})"
        ) from None
    if link and not exists:
        raise ConfigError(
            f"{out_dir}: is a symbolic link to nothing; the run folder must be a new path"
        )
    if exists or link:
        raise ConfigError(f"{out_dir}: the output folder already exists; choose another --out")


def _lock_path(out_dir: Path) -> Path:
    return out_dir.parent / f".{out_dir.name}.lock"


def _lock_out_dir(out_dir: Path) -> int:
    """Take ``.<name>.lock`` beside the run folder (``flock``: released by the kernel if the
    process dies, so a killed run never blocks the next); a second run into the same ``--out``
    is refused at its start instead of losing its work at the end."""
    path = _lock_path(out_dir)
    fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    try:
        import fcntl

        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ConfigError(
            f"{out_dir}: another run is writing this folder now (lock {path.name}); "
            "choose another --out"
        ) from None
    except ImportError:  # no flock (Windows): the check for an existing folder remains
        pass
    return fd


def _unlock(out_dir: Path, fd: int | None) -> None:
    if fd is None:
        return
    with contextlib.suppress(OSError):
        _lock_path(out_dir).unlink()
    os.close(fd)


def _remove_partial(work: Path, created: list[Path]) -> None:
    shutil.rmtree(work, ignore_errors=True)
    for folder in created:  # innermost first: parents this run made, if still empty
        try:
            folder.rmdir()
        except OSError:
            break


def _run_in(run: RunInputs) -> RunResult:
    """Assemble the run from its parts in one lifetime, drive it, and say how it went.

    Each part is opened by one function (:mod:`.run_parts`, :mod:`.run_nodes`) that registers
    its close on the :class:`~.run_parts.RunStack`; leaving the ``with`` closes every part
    opened, in reverse, whatever the run raised.  Signals: until the first step a Ctrl-C or
    SIGTERM stops the start-up at once (nothing to keep yet); from the first step on it is taken
    between two steps (:func:`_drive`); closing is never cut short.
    """
    scenario = run.scenario
    mode = run_mode(scenario, run.options)
    clock = RealTimeClock() if mode.realtime else VirtualClock()
    epoch = time.time() if mode.realtime else VIRTUAL_EPOCH_S
    config = _bench_config(scenario, mode.realtime)
    with RunStack() as stack:
        recorder = open_recorder(stack, run, epoch)
        with starting_up():
            parts = _open_parts(stack, run, mode, config, clock, recorder)
        outcome = _drive(parts, run, mode)
        return _result(parts, outcome, run, mode, epoch)


def _bench_config(scenario: Scenario, realtime: bool) -> BenchConfig:
    """The bench's station data for this run (a unique tag names its virtual channels)."""
    return BenchConfig(
        vehicle=scenario.vehicle,
        signal_map=scenario.signal_map,
        step_ns=scenario.step_ns,
        buses={spec.name: spec for spec in scenario.buses},
        seed=scenario.seed,
        run_tag=f"{scenario.name}-{os.getpid()}-{next(_RUN_COUNTER)}",
        # In real time, staggering the messages' first sends keeps each step to a frame or two,
        # so every frame leaves on time (benchmarks/bench_realtime.py measures it); in virtual
        # time the aligned schedule is kept (the golden logs depend on it).
        tx_phase="spread" if realtime else "aligned",
        # in real time, frames leave at their tick from the previous step's state, before the
        # step's work (benchmarks/bench_realtime.py weighs it); virtual time keeps them after
        tx_at_tick=realtime,
        # in real time a step takes no more frames than the bus could have carried in it
        # (bursts from a late sender are spread over the next steps instead of one overrun)
        rx_at_bus_pace=realtime,
    )


@dataclass(frozen=True)
class RunParts:
    """The opened parts of a run, as driving it and judging it need them."""

    bench: Bench
    spool: EventSpool
    periods: PeriodTracker
    verdict: Verdict
    timing: tuple[tuple[str, Callable[[], Any]], ...]
    """summary.json ``timing`` entries the parts add: (key, what gives the value)."""


def _open_parts(
    stack: RunStack,
    run: RunInputs,
    mode: RunMode,
    config: BenchConfig,
    clock: Clock,
    recorder: CanRecorder | Mf4Recorder,
) -> RunParts:
    """Every part after the recorder, in the order they are opened (and closed in reverse)."""
    plant_fmu = open_plant_fmu(stack, run)
    bench = open_bench(stack, run, config, clock, recorder, plant_fmu)
    spool, periods = open_event_sinks(stack, run, bench)
    nodes = open_nodes(stack, run, mode, bench)
    # start-up like a car: terminal 15 off before scenario time 0, on from t = 0 (the
    # timeline's ignition, on unless it says otherwise), off again after the run
    bench.send_now("ignition", 0.0)
    if nodes.lockstep is not None:
        # the external TCU gets that frame stamped t = 0, as the log has it (its first poll
        # is at the first plant step, which would stamp it with the first "on" frame)
        nodes.lockstep.poll(bench.now_ns)
    verdict = open_verdict(stack, run, bench, open_uds(run, bench))
    timing = nodes.timing
    if plant_fmu is not None:
        timing += (("plant_fmu", plant_fmu.summary),)
    return RunParts(bench, spool, periods, verdict, timing)


@dataclass(frozen=True)
class _Outcome:
    """How the step loop ended."""

    startup: StartupWatch
    wall_s: float
    interrupted: bool = False
    """Stopped by Ctrl-C or SIGTERM between two steps."""
    aborted: str | None = None
    """The lock-step TCU or an FMU failed mid-run: how and when."""


def _drive(parts: RunParts, run: RunInputs, mode: RunMode) -> _Outcome:
    """Run the steps to the scenario's end, or until the start-up watch, a signal or a failing
    node stops them; the ignition goes off after the last step whatever stopped them."""
    bench, scenario = parts.bench, run.scenario
    if mode.realtime:
        # t = 0 now, not when the bench was built (loading DBCs and the TCU takes ~0.1 s,
        # which would start the run that late and count every early step as an overrun)
        bench.clock = RealTimeClock()
    startup = StartupWatch(bench, run.signal_map, int(scenario.tcu.startup_timeout_s * _NS))
    release_startup_gc()  # the start is over (hil.startup_gc; nothing in a library's process)
    wall0 = time.perf_counter()
    stop = stopper(startup, run.options.progress, scenario.duration_ns, wall0)
    interrupted = False
    aborted: str | None = None
    try:
        bench.run(scenario.duration_ns, should_stop=stop)  # stop() takes a pending signal
    except KeyboardInterrupt:
        # Ctrl-C or SIGTERM (the CLI turns it into KeyboardInterrupt): keep what was
        # recorded, closed cleanly, and say so, rather than throw a long real-time run away.
        interrupted = True
    except TcuError as exc:
        from hil.fmi.slave import FmuAbort
        from hil.sil.server import LockstepAbort

        if not isinstance(exc, (LockstepAbort, FmuAbort)):
            raise
        aborted = str(exc)  # the run up to the failure is kept, marked as aborted
    bench.send_now("ignition", 0.0)
    wall = time.perf_counter() - wall0
    if startup.failed is not None:
        raise TcuError(startup.failed)
    return _Outcome(startup, wall, interrupted, aborted)


def _result(
    parts: RunParts, outcome: _Outcome, run: RunInputs, mode: RunMode, epoch: float
) -> RunResult:
    """The finished run as plain data (before its parts are closed)."""
    bench, verdict = parts.bench, parts.verdict
    measurements = _measurements(verdict, outcome, run)
    if outcome.startup.rejected is not None:
        bench.event_log.extend(outcome.startup.rejected_events())
    supervision = parts.periods.finish(bench.now_ns)
    return RunResult(
        scenario=run.scenario,
        passed=not outcome.interrupted
        and outcome.aborted is None
        and not any(m.failed for m in measurements)
        and supervision.unexpected == 0,
        invalid_periods=supervision.periods,
        invalid_period_count=supervision.total,
        unexpected_period_count=supervision.unexpected,
        interrupted=outcome.interrupted,
        aborted=outcome.aborted,
        metrics=verdict.metrics.results(),
        checks=measurements,
        timing=_timing(parts, outcome, run, mode),
        frames=bench.frame_counts(),
        events=bench.events,
        event_log=bench.event_log,
        events_spool=parts.spool.path,
        buses={name: str(spec) for name, spec in bench.bus_specs.items()},
        uds_exchanges=verdict.uds.exchanges if verdict.uds is not None else [],
        diagnostics=verdict.uds.summary() if verdict.uds is not None else None,
        not_applicable=run.applicability.scenario_reason,
        start_epoch_s=epoch,
    )


def _measurements(verdict: Verdict, outcome: _Outcome, run: RunInputs) -> list[Measurement]:
    """The checks' results in the scenario's order, not-applicable ones in place (failed with
    ``--require-all-checks``), after a failed start-up check when the TCU's frames were refused."""
    verdict.metrics.finish()
    uds = verdict.uds
    measurements = verdict.monitor.results(
        verdict.metrics, uds.results() if uds is not None else None
    )
    measurements = with_not_applicable(
        run.scenario.checks, measurements, run.applicability.not_applicable
    )
    if run.options.require_all_checks:
        measurements = [m.required() for m in measurements]
    if outcome.startup.rejected is not None:
        # frames came but were refused (bad CRC, wrong counter): a failed run to look at,
        # not a TCU that is not there
        measurements.insert(0, outcome.startup.rejected_check())
    return measurements


def _timing(parts: RunParts, outcome: _Outcome, run: RunInputs, mode: RunMode) -> dict[str, Any]:
    """summary.json's ``timing``: the bench's, then how the run ended, then each part's."""
    bench, realtime = parts.bench, mode.realtime
    sim_s = bench.now_ns / _NS
    wall = outcome.wall_s
    timing: dict[str, Any] = {
        "mode": "realtime" if realtime else "virtual",
        "sim_time_s": round(sim_s, 6),
        "wall_time_s": round(wall, 3),
        "realtime_factor": round(sim_s / wall, 2) if wall > 0 else None,
        "steps": bench.steps,
        "plant": "fmu"
        if run.options.plant_fmu is not None
        else "compiled"
        if plant_compiled()
        else "python",
    }
    if realtime:
        timing.update(bench.timing.as_dict())
    if outcome.interrupted:
        timing["interrupted_at_s"] = round(sim_s, 6)
    if outcome.aborted is not None:
        timing["aborted"] = outcome.aborted
        timing["aborted_at_s"] = round(sim_s, 6)
    for key, value in parts.timing:
        timing[key] = value()
    return timing


def _mf4_reader(log: Path) -> Any:
    from hil.python_can_import import python_can_mf4

    return python_can_mf4().MF4Reader(log)


def _add_bus_timing(result: RunResult, signal_map: SignalMap, log: Path) -> None:
    """Per channel: bus load and each message's achieved cycle time, from the closed log."""
    from hil.can.busload import bus_load

    channels = list(signal_map.buses)
    bitrates = {name: signal_map.buses[name].db.bitrate or 500_000 for name in channels}
    names = {
        name: {c.frame_id: c.name for c in signal_map.buses[name].db.codecs.values()}
        for name in channels
    }
    frames = (
        (channels[m.channel], m)
        for m in (_mf4_reader(log) if log.suffix == ".mf4" else can.BLFReader(log))
        if isinstance(m.channel, int) and 0 <= m.channel < len(channels)
    )
    data_bitrates = {name: signal_map.buses[name].db.data_bitrate for name in channels}
    loads = bus_load(frames, bitrates, float(result.timing.get("sim_time_s") or 0.0), data_bitrates)
    for name, load in loads.items():
        result.frames.setdefault(name, {})["bus"] = load.as_dict(names[name])
