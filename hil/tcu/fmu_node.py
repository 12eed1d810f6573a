"""A signal-level TCU FMU on the bench: the reference TCU's network layer around an FMU.

``hil run S --tcu fmu:PATH`` with an FMU that has no FMI-LS-BUS terminal: the FMU (FMI 2.0 or
3.0 co-simulation) exchanges scalars, and the bench is its network layer, as a vECU's
generated communication stack would be.  :class:`FmuTcuNode` is a :class:`TcuNode` whose
controller is the FMU: the TCU map (``--tcu-map``, default hil/tcu/default_tcu_map.yaml) says
which frames and signals carry each :class:`~hil.tcu.values.TcuInputs` and
:class:`~hil.tcu.values.TcuOutputs` field; frames are received, checked (length, CRC, alive
counter, timeout) and decoded into the inputs, the group validity flags set (``engine_valid``
...), and the TCU's messages packed from the outputs with their alive counters and CRCs at the
DBC's cycle times (docs/fmi.md).

The FMU's variables carry the fields' names: an input variable per ``TcuInputs`` field it
wants (the validity flags included), an output variable for every ``TcuOutputs`` field the
map sends.  Each is checked before the run: an output the map sends that the FMU lacks, a
variable of the wrong causality or not a number is one line naming the FMU and the variable.

Timing: the FMU's communication step is the TCU cycle (10 ms) unless its DefaultExperiment
says a coarser whole number of cycles.  At each cycle ``T`` the node receives, sets the inputs,
``doStep(T, step)`` and sends the outputs the step computed at ``T`` (a discrete controller's
sample at the start of its step: the same instant the reference TCU acts on the same frames).
The bench's UDS tester gets no answer from such a TCU (its diagnostics are its own).
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import can

from hil.fmi.archive import FmuArchive
from hil.fmi.scalar import INTEGER_KINDS, ScalarSlave, kind_of
from hil.fmi.slave import call_fmu
from hil.tcu.calibration import TcuCalibration
from hil.tcu.controller import CYCLE_NS
from hil.tcu.node import TcuNode
from hil.tcu.values import TcuInputs, TcuOutputs

__all__ = ["FmuController", "FmuTcuNode", "open_signal_fmu"]

_NS = 1_000_000_000


class FmuController:
    """The controller interface :class:`TcuNode` drives (``step``, ``out``), over an FMU."""

    def __init__(
        self,
        archive: FmuArchive,
        inputs: Mapping[str, tuple[int, str]],
        outputs: Mapping[str, tuple[int, str]],
        comm_ns: int,
    ) -> None:
        self.archive = archive
        self.out = TcuOutputs()
        self.ignition_on = True
        self.comm_ns = comm_ns
        self.steps = 0
        self._in = _groups(inputs)
        self._out = _groups(outputs)
        self._int_out = {f.name for f in fields(TcuOutputs) if f.type in (int, "int")}
        self._slave: ScalarSlave | None = None
        self._fmu: Any = None
        self._t_ns: int | None = None
        self._next_ns = 0
        self.now_ns = 0

    def _call(self, function: str, fn: Any, *args: Any) -> Any:
        return call_fmu(f"TCU FMU {self.archive.path.name}", self.now_ns, fn, *args)

    def start(self, now_ns: int) -> None:
        slave = self._slave = ScalarSlave(self.archive, "tcu", "TCU FMU")
        self._fmu = slave.fmu
        # the FMU's typed set and get functions, looked up once (not every cycle)
        self._setters = slave.set
        self._getters = slave.get
        slave.initialize(self._call, now_ns)
        self._t_ns = now_ns
        self._next_ns = now_ns

    def step(self, inputs: TcuInputs, now_ns: int) -> None:
        """One TCU cycle at ``now_ns``: inputs in, one FMU step, outputs for this cycle."""
        self.now_ns = now_ns
        if self._t_ns is None:
            self.start(now_ns)
        if now_ns < self._next_ns:
            return  # a coarser FMU step: its outputs hold
        fmu = self._fmu
        setters = self._setters
        for kind, (vrs, names) in self._in.items():
            values = [_as(kind, getattr(inputs, n)) for n in names]
            self._call("set", setters[kind], vrs, values)
        self._call("doStep", fmu.doStep, now_ns / _NS, self.comm_ns / _NS)
        self._t_ns = now_ns + self.comm_ns
        self._next_ns = now_ns + self.comm_ns
        self.steps += 1
        getters = self._getters
        out = self.out
        ints = self._int_out
        for kind, (vrs, names) in self._out.items():
            values = self._call("get", getters[kind], vrs)
            for name, value in zip(names, values, strict=True):
                setattr(out, name, int(value) if name in ints else float(value))

    def close(self) -> None:
        slave = self._slave
        self._fmu = None
        if slave is not None:
            slave.free()
        self.archive.close()


def _groups(bound: Mapping[str, tuple[int, str]]) -> dict[str, tuple[list[int], list[str]]]:
    out: dict[str, tuple[list[int], list[str]]] = {}
    for name, (vr, kind) in bound.items():
        vrs, names = out.setdefault(kind, ([], []))
        vrs.append(vr)
        names.append(name)
    return out


def _as(kind: str, value: Any) -> Any:
    if kind == "Boolean":
        return bool(value)
    if kind in INTEGER_KINDS:
        return round(value)
    return float(value)


class FmuTcuNode(TcuNode):
    """The TCU map's network layer with an FMU as the controller (build with
    :func:`open_signal_fmu`)."""

    def __init__(
        self,
        buses: Mapping[str, can.BusABC],
        *,
        archive: FmuArchive,
        vehicle_dbc: Path,
        plant_dbc: Path,
        calibration: TcuCalibration,
        tcu_map: Path | None,
        step_ns: int,
    ) -> None:
        super().__init__(
            buses,
            vehicle_dbc=vehicle_dbc,
            plant_dbc=plant_dbc,
            calibration=calibration,
            tcu_map=tcu_map,
        )
        self.uds = None  # the FMU's diagnostics are its own: the bench serves none for it
        self._uds_bus = None
        sent = {field for m in self.signal_map.send for _, field in m.signals}
        inputs, outputs = _bind(archive, sent)
        own = archive.step_s
        comm = CYCLE_NS
        if own is not None and round(own * _NS) > CYCLE_NS:
            comm = round(own * _NS)
            if comm % CYCLE_NS:
                raise archive.fail(
                    f"its DefaultExperiment stepSize {own:g} s is not a whole number of TCU "
                    f"cycles ({CYCLE_NS / 1e6:g} ms)"
                )
        del step_ns
        self.fmu = FmuController(archive, inputs, outputs, comm)
        self.controller = self.fmu  # type: ignore[assignment]
        self.closers: list[Any] = []
        """Run when the node closes (the runner's buses for it)."""

    def _new_controller(self) -> None:
        """Ignition on: the FMU keeps its own state (it sees ``ignition`` as an input)."""
        self.controller.ignition_on = self.ignition_on

    def summary(self) -> dict[str, Any]:
        ctrl = self.fmu
        return {
            "fmu": str(ctrl.archive.path),
            "role": "tcu",
            "level": "signal",
            "fmi_version": ctrl.archive.fmi_version,
            "communication_step_ms": ctrl.comm_ns / 1e6,
            "steps": ctrl.steps,
            "sent": dict(self.sent),
        }

    def close(self) -> None:
        self.fmu.close()
        for close in self.closers:
            with contextlib.suppress(Exception):
                close()
        self.closers = []


def _bind(
    archive: FmuArchive, sent: set[str]
) -> tuple[dict[str, tuple[int, str]], dict[str, tuple[int, str]]]:
    """The FMU's variables for the TcuInputs fields it has and every TcuOutputs field sent."""
    inputs: dict[str, tuple[int, str]] = {}
    for f in fields(TcuInputs):
        var = archive.variables.get(f.name)
        if var is None:
            continue
        inputs[f.name] = (var.valueReference, _kind(archive, var, "input"))
    if not inputs:
        raise archive.fail(
            "no FMI-LS-BUS terminal and no input named after a TCU input (engine_speed_rpm, "
            "shaft1_speed_rpm, ...): neither a bus-level nor a signal-level TCU FMU"
        )
    outputs: dict[str, tuple[int, str]] = {}
    for name in sorted(sent):
        var = archive.variables.get(name)
        if var is None:
            raise archive.fail(f"the TCU map sends {name!r}, which the FMU has no variable for")
        outputs[name] = (var.valueReference, _kind(archive, var, "output"))
    return inputs, outputs


def _kind(archive: FmuArchive, var: Any, causality: str) -> str:
    if var.causality != causality:
        raise archive.fail(
            f"variable {var.name!r} has causality {var.causality!r}, not {causality!r}"
        )
    kind = kind_of(archive.fmi_version.startswith("3"), var.type)
    if kind is None:
        raise archive.fail(f"variable {var.name!r} is {var.type}, not a number the bench can bind")
    return kind


def open_signal_fmu(
    archive: FmuArchive,
    buses: Mapping[str, can.BusABC],
    *,
    vehicle_dbc: Path,
    plant_dbc: Path,
    calibration: TcuCalibration,
    tcu_map: Path | None,
    step_ns: int,
) -> FmuTcuNode:
    """The node for ``archive`` (closed again when it cannot be used)."""
    try:
        return FmuTcuNode(
            buses,
            archive=archive,
            vehicle_dbc=vehicle_dbc,
            plant_dbc=plant_dbc,
            calibration=calibration,
            tcu_map=tcu_map,
            step_ns=step_ns,
        )
    except BaseException:
        archive.close()
        raise
