"""The nodes a run puts on the bench besides the plant, each opened by one function that
registers its close on the run's :class:`~.run_parts.RunStack`.

:func:`open_nodes` dispatches on the TCU's kind: the reference TCU in-process on its own bus
objects, an external TCU in lock-step (:mod:`hil.sil.server`), a TCU FMU; then the scenario's
FMU nodes (``fmus:``/``--fmu``).  An external TCU without ``--sil`` is no node: it is on the
buses, in real time.  A new kind of node is one more function here and one more line there.
Each node sits behind the bench's node interface (``poll``; :class:`hil.bench.Node`), as
python-can's backends sit behind ``BusABC``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hil.bench import Bench
from hil.can.channels import open_bus
from hil.errors import ConfigError, MapError
from hil.signal_map import check_tcu_fields, cross_check

from .model import Scenario
from .run_parts import RunInputs, RunMode, RunStack

__all__ = ["Nodes", "open_fmu_nodes", "open_lockstep", "open_nodes", "open_reference_tcu"]


@dataclass(frozen=True)
class Nodes:
    """The nodes of a run, as the rest of the run needs them."""

    lockstep: Any
    """The lock-step server of an external TCU (None: none): the run polls it once at t = 0."""
    timing: tuple[tuple[str, Callable[[], Any]], ...]
    """summary.json ``timing`` entries the nodes add, in order: (key, what gives the value)."""


def open_nodes(stack: RunStack, run: RunInputs, mode: RunMode, bench: Bench) -> Nodes:
    """The TCU by kind, then the FMU nodes, each added to ``bench``."""
    timing: list[tuple[str, Callable[[], Any]]] = []
    lockstep = None
    if run.scenario.tcu.kind == "reference":
        open_reference_tcu(stack, run, bench)
    if mode.sil is not None:
        lockstep = open_lockstep(stack, run, mode.sil, bench)
        timing.append(("lockstep", _lockstep_timing(lockstep, mode.sil)))
    fmus = open_fmu_nodes(stack, run, bench, mode.realtime)
    if fmus is not None:
        timing.append(("fmu", fmus.summary))
    return Nodes(lockstep, tuple(timing))


def open_reference_tcu(stack: RunStack, run: RunInputs, bench: Bench) -> None:
    """The reference TCU in the bench's process, on bus objects of its own (as a TCU on the
    wire would be), checked against the bench's signal map before the run."""
    from hil.tcu.node import TcuNode

    signal_map = run.signal_map
    buses = {}
    for name, spec in bench.bus_specs.items():
        buses[name] = open_bus(spec, fd=signal_map.buses[name].db.is_fd)
        stack.close_with(buses[name].shutdown)
    tcu = TcuNode(
        buses,
        vehicle_dbc=signal_map.buses["vehicle"].db.path,
        plant_dbc=signal_map.buses["plant"].db.path,
        calibration=run.calibration,
        tcu_map=Path(run.scenario.tcu.tcu_map) if run.scenario.tcu.tcu_map else None,
    )
    cross_check(signal_map, tcu.used_codecs, tcu.map_spec.path)
    check_tcu_fields(*tcu.field_bindings(), tcu.map_spec)
    bench.add_node(tcu)


def open_lockstep(stack: RunStack, run: RunInputs, address: str, bench: Bench) -> Any:
    """Listen on ``address`` and wait for the external TCU (``tcu.connect_timeout_s``); at the
    end it is told the scenario ended (SHUTDOWN) and its socket closed."""
    from hil.sil.server import open_lockstep as listen

    scenario = run.scenario
    lockstep = listen(
        address,
        bench.bus_specs,
        step_ns=scenario.step_ns,
        connect_timeout_s=scenario.tcu.connect_timeout_s,
        step_timeout_s=scenario.tcu.step_timeout_s,
        info=f"dct-hil scenario {scenario.name}",
        on_listening=run.options.on_listening,
    )
    stack.close_with(lockstep.close, f"end of scenario {scenario.name}")
    bench.add_node(lockstep)
    return lockstep


def _lockstep_timing(lockstep: Any, address: str) -> Callable[[], dict[str, Any]]:
    """summary.json's ``timing.lockstep``: who the TCU said it was and what it was sent."""

    def timing() -> dict[str, Any]:
        return {
            "address": address,
            "tcu": lockstep.name,
            "tick_ms": lockstep.tick_ns / 1e6,
            "steps": lockstep.index,
            "frames_to_tcu": lockstep.frames_to_tcu,
            "frames_from_tcu": lockstep.frames_from_tcu,
            "tcu_wall_time_s": round(lockstep.wall_wait_s, 3),
        }

    return timing


def open_fmu_nodes(stack: RunStack, run: RunInputs, bench: Bench, realtime: bool) -> Any:
    """The run's FMU nodes (``fmus:``/``--fmu`` and a TCU of kind fmu) on the bench, or None;
    one container closing them all."""
    scenario = run.scenario
    if not scenario.fmus and scenario.tcu.kind != "fmu":
        return None
    from hil.faults import CanFault
    from hil.fmi.nodes import FmuNodes

    if realtime:
        raise ConfigError("FMUs run in virtual time: --fmu and --tcu fmu: cannot use --realtime")
    wired = [s for s in bench.bus_specs.values() if s.interface != "virtual"]
    if wired:
        raise ConfigError(
            f"FMUs run on the bench's own virtual buses; bus spec {wired[0]} cannot be used "
            "with them"
        )
    silences = [f for f in scenario.faults if isinstance(f, CanFault) and f.kind == "silence"]

    def silenced(bus: str, t_ns: int) -> bool:
        return any(f.bus == bus and f.window.active(t_ns) for f in silences)

    nodes = FmuNodes(
        bench.bus_specs,
        step_ns=scenario.step_ns,
        silenced=silenced,
        isolate=not run.options.fmu_in_process,
    )
    stack.close_with(nodes.close)
    if scenario.tcu.kind == "fmu":
        assert scenario.tcu.fmu is not None
        bench.add_node(tcu_fmu(scenario, bench, nodes))
    for spec in scenario.fmus:
        bench.add_node(nodes.add_node(spec))
    return nodes


def tcu_fmu(scenario: Scenario, bench: Bench, nodes: Any) -> Any:
    """The TCU FMU as a node: bus level when it has FMI-LS-BUS terminals, else signal level
    (the TCU map's frames packed and unpacked by the bench, :mod:`hil.tcu.fmu_node`)."""
    from hil.fmi.archive import bus_terminals, open_fmu

    assert scenario.tcu.fmu is not None
    archive = open_fmu(Path(scenario.tcu.fmu), what="TCU FMU")
    try:
        terminals = bus_terminals(archive)
    except BaseException:
        archive.close()
        raise
    if terminals:
        return nodes.add_tcu(archive.path, archive)
    from hil.tcu.calibration import load_calibration
    from hil.tcu.fmu_node import open_signal_fmu

    signal_map = bench.map
    missing = [b for b in ("vehicle", "plant") if b not in signal_map.buses]
    if missing:
        archive.close()
        raise MapError(
            f"{signal_map.path}: a signal-level TCU FMU needs the buses 'vehicle' and 'plant'"
        )
    buses = {
        name: open_bus(spec, fd=signal_map.buses[name].db.is_fd)
        for name, spec in bench.bus_specs.items()
    }
    try:
        node = open_signal_fmu(
            archive,
            buses,
            vehicle_dbc=signal_map.buses["vehicle"].db.path,
            plant_dbc=signal_map.buses["plant"].db.path,
            calibration=load_calibration(scenario.tcu.calibration),
            tcu_map=Path(scenario.tcu.tcu_map) if scenario.tcu.tcu_map else None,
            step_ns=scenario.step_ns,
        )
    except BaseException:
        for bus in buses.values():
            bus.shutdown()
        raise
    node.closers = [bus.shutdown for bus in buses.values()]
    try:  # the binding checks of the in-process reference TCU: its frames are the TCU map's
        cross_check(signal_map, node.used_codecs, node.map_spec.path)
        check_tcu_fields(*node.field_bindings(), node.map_spec)
    except BaseException:
        node.close()
        raise
    nodes.add_other(node)
    return node
