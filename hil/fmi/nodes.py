"""Building the LS-BUS nodes of a run: ``--fmu BUS=PATH`` nodes and the TCU as an FMU.

:class:`FmuNodes` is the run's set of FMU nodes (the runner adds each to the bench, asks it for
the summary and closes it at the end); it also answers a node's Wakeup with the other ports on
the same bus.  Every check happens here, before the first step: a problem is an
:class:`~hil.fmi.archive.FmuError` of one line and no run folder is written.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import can

from hil.can.channels import BusSpec, open_bus

from .archive import BusTerminal, FmuArchive, FmuError, bus_terminals, open_fmu
from .driver import LsBusDriver
from .node import LsBusNode, Port, communication_step_ns, open_ports
from .slave import Slave
from .spec import FmuNodeSpec, parse_fmu_option
from .worker import RemoteDriver

__all__ = ["FmuNodeSpec", "FmuNodes", "parse_fmu_option"]


def _lsbus_archive(path: Path, what: str) -> tuple[FmuArchive, list[BusTerminal]]:
    archive = open_fmu(path, what=what)
    try:
        if not archive.fmi_version.startswith("3"):
            raise archive.fail(
                f"FMI {archive.fmi_version}: an FMI-LS-BUS node needs FMI 3.0 (clocks and binaries)"
            )
        if not archive.model.coSimulation.hasEventMode:
            raise archive.fail(
                "its co-simulation has no Event Mode (hasEventMode); FMI-LS-BUS needs it"
            )
        terminals = bus_terminals(archive)
        if not terminals:
            raise archive.fail(
                "no FMI-LS-BUS Bus Terminal (terminalsAndIcons.xml has no "
                "org.fmi-ls-bus.network-terminal)"
            )
    except BaseException:
        archive.close()
        raise
    return archive, terminals


class FmuNodes:
    """The FMU nodes of one run (each a bench node), in the order they were added."""

    def __init__(
        self,
        bus_specs: Mapping[str, BusSpec],
        *,
        step_ns: int,
        silenced: Callable[[str, int], bool] | None = None,
        isolate: bool = True,
    ) -> None:
        self.bus_specs = dict(bus_specs)
        self.isolate = isolate
        """Each LS-BUS FMU in a worker process of its own (:mod:`hil.fmi.worker`): one that
        crashes ends the run with its folder kept instead of taking the bench with it."""
        self.step_ns = step_ns
        self.silenced = silenced
        self.nodes: list[LsBusNode] = []
        self.others: list[Any] = []

    def peers(self, bus: str) -> list[Port]:
        return [p for n in self.nodes for p in n.ports if p.bus_name == bus]

    def _open_bus(self, name: str) -> can.BusABC:
        return open_bus(self.bus_specs[name])

    def _build(
        self,
        archive: FmuArchive,
        wiring: Mapping[str, BusTerminal],
        *,
        role: str,
        step_ms: float | None,
    ) -> LsBusNode:
        comm = communication_step_ns(archive, self.step_ns, step_ms)
        ports = open_ports(wiring, self._open_bus)
        name = f"{role}-{len(self.nodes)}"
        terminals = [p.terminal for p in ports]
        try:
            driver: Any
            if self.isolate:
                driver = RemoteDriver(archive, name, terminals)
            else:
                driver = LsBusDriver(Slave(archive, name), terminals)
        except BaseException:
            for p in ports:
                p.bus.shutdown()
            raise
        node = LsBusNode(
            archive,
            driver,
            ports,
            step_ns=self.step_ns,
            comm_ns=comm,
            role=role,
            silenced=self.silenced,
            peers=self.peers,
        )
        self.nodes.append(node)
        return node

    def add_node(self, spec: FmuNodeSpec) -> LsBusNode:
        """An LS-BUS node on ``spec.bus`` (its one CAN terminal, or the one named)."""
        if spec.bus not in self.bus_specs:
            raise FmuError(
                f"--fmu {spec.bus}={spec.path}: no bus named {spec.bus!r} (the run has "
                f"{', '.join(sorted(self.bus_specs))})"
            )
        archive, terminals = _lsbus_archive(spec.path, "FMU")
        try:
            wanted = spec.terminal
            if wanted is None and len(terminals) > 1:
                wanted = spec.bus
            if wanted is None:
                terminal = terminals[0]
            else:
                match = [t for t in terminals if t.name == wanted]
                if not match:
                    raise archive.fail(
                        f"no Bus Terminal named {wanted!r} (it has "
                        f"{', '.join(t.name for t in terminals)})"
                    )
                terminal = match[0]
            return self._build(archive, {spec.bus: terminal}, role="node", step_ms=spec.step_ms)
        except BaseException:
            archive.close()
            raise

    def add_tcu(self, path: Path, opened: FmuArchive | None = None) -> LsBusNode:
        """The TCU under test as a bus-level FMU: each CAN terminal on the bus of its name."""
        if opened is not None:
            archive, terminals = opened, bus_terminals(opened)
        else:
            archive, terminals = _lsbus_archive(path, "TCU FMU")
        try:
            if (
                not archive.fmi_version.startswith("3")
                or not archive.model.coSimulation.hasEventMode
            ):
                raise archive.fail("an FMI-LS-BUS TCU needs FMI 3.0 with Event Mode")
            wiring: dict[str, BusTerminal] = {}
            for terminal in terminals:
                if terminal.name not in self.bus_specs:
                    raise archive.fail(
                        f"Bus Terminal {terminal.name!r} matches no bus of the run (it has "
                        f"{', '.join(sorted(self.bus_specs))}); name each terminal after its bus"
                    )
                wiring[terminal.name] = terminal
            return self._build(archive, wiring, role="tcu", step_ms=None)
        except BaseException:
            archive.close()
            raise

    def add_other(self, node: Any) -> None:
        """Another FMU node of the run (a signal-level TCU): summarised and closed with these."""
        self.others.append(node)

    def summary(self) -> list[dict[str, Any]]:
        return [n.summary() for n in (*self.others, *self.nodes)]

    def close(self) -> None:
        for node in (*self.others, *self.nodes):
            node.close()
        self.nodes = []
        self.others = []
