"""The nodes a run puts on the bench besides the plant: FMUs (``fmus:``/``--fmu``, a TCU of kind
``fmu``), each behind the bench's node interface (``poll``/``close``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hil.bench import Bench
from hil.can.channels import open_bus
from hil.errors import ConfigError, MapError
from hil.signal_map import check_tcu_fields, cross_check

from .model import Scenario

__all__ = ["fmu_nodes", "tcu_fmu"]


def fmu_nodes(scenario: Scenario, bench: Bench, realtime: bool, in_process: bool) -> Any:
    """The run's FMU nodes (``fmus:``/``--fmu`` and a TCU of kind fmu) on the bench, or None."""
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
        isolate=not in_process,
    )
    try:
        if scenario.tcu.kind == "fmu":
            assert scenario.tcu.fmu is not None
            bench.add_node(tcu_fmu(scenario, bench, nodes))
        for spec in scenario.fmus:
            bench.add_node(nodes.add_node(spec))
    except BaseException:
        nodes.close()
        raise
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
        check_tcu_fields(*node.field_bindings(), node.map_spec.path)
    except BaseException:
        node.close()
        raise
    nodes.add_other(node)
    return node
