"""How a run is asked for: the station's choices that are not part of the scenario
(:class:`RunOptions`) and the names of the files a run folder holds (DESIGN.md's contract)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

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
]

SUMMARY_JSON = "summary.json"
CAN_LOG = "can.blf"
#: The CAN log of a run folder by ``--log-format``.
LOG_FORMATS = {"blf": CAN_LOG, "mf4": "can.mf4"}
TRACE_CSV = "trace.csv"
TRACE_MF4 = "trace.mf4"
JUNIT_XML = "junit.xml"
EVENTS_CSV = "events.csv"
EVENTS_SPOOL = ".events.spool"
"""Where the run streams its supervision events inside the staging folder (becomes events.csv;
never in a finished run folder)."""
SCENARIO_COPY = "scenario.yaml"


@dataclass(frozen=True)
class RunOptions:
    """How to run (station choices that are not part of the scenario)."""

    realtime: bool = False
    plots: bool = True
    progress: Callable[[float, float], None] | None = None
    """Called with (sim_time_s, duration_s) about twice a second of wall time."""
    sil: str | None = None
    """Lock-step address (``unix:PATH``, ``tcp:HOST:PORT``) for an external TCU in virtual
    time; None: an external TCU runs on the buses in real time."""
    on_listening: Callable[[str], None] | None = None
    """Called with the bound address once the lock-step bench listens (a TCP port 0 becomes
    the port chosen)."""
    plant_fmu: Path | None = None
    """A plant FMU in place of the built-in plant (``--plant-fmu``, docs/fmi.md)."""
    plant_map: Path | None = None
    """Its plant FMU map (``--plant-map``); None: the names ``hil export-fmu`` writes."""
    fmu_in_process: bool = False
    """Run LS-BUS FMUs in the bench's process (faster) instead of a worker process each (an
    FMU that crashes then takes the run with it)."""
    require_all_checks: bool = False
    """A check that does not apply to the TCU under test fails the run (``--require-all-checks``)
    instead of being reported as not applicable."""
    log_format: str = "blf"
    """The CAN log's format: ``blf`` (``can.blf``) or ``mf4`` (``can.mf4``, ASAM MDF 4)."""
    trace_format: str = "csv"
    """``mf4``: ``trace.mf4`` (ASAM MDF 4) beside ``trace.csv`` (:mod:`.trace_mf4`)."""

    def __post_init__(self) -> None:
        if self.log_format not in LOG_FORMATS:
            raise ValueError(f"log_format must be one of {', '.join(LOG_FORMATS)}")
        if self.trace_format not in ("csv", "mf4"):
            raise ValueError("trace_format must be csv or mf4")
