"""A plant FMU in place of the built-in plant: ``hil run S --plant-fmu PATH [--plant-map MAP]``.

:class:`FmuPlant` has the plant's interface as the bench uses it (``step(inputs)``,
``sensors()``, ``truth``, ``faults``, ``params.body.adhesion``) and steps an FMI 2.0 or 3.0
co-simulation FMU through FMPy.  A **plant FMU map** (YAML, docs/fmi.md) binds the plant
interface's names to the FMU's variables::

    inputs:  {pedal_pct: AccelPedal, clutch1_pressure_cmd_bar: K1.p_cmd}
    sensors: {engine_speed_rpm: Engine.n}
    truth:   {vehicle_speed_mps: Body.v, distance_m: Body.s}
    faults:  {clutch1_capacity_factor: K1.wear}
    adhesion: 0.8        # the road's default adhesion (the timeline's start value)
    step_ms: 1           # the FMU's communication step (default: the bench step)

Without a map the names are those ``hil export-fmu`` writes (inputs by their own name,
``faults.NAME``, ``sensors.NAME``, ``truth.NAME``): every one the FMU has is bound.  Each
entry is checked before the run (the variable exists, is an input or an output as its side
says, and is a number), one line naming the map, the entry and the problem.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from types import SimpleNamespace
from typing import Any, get_type_hints

import yaml

from plant.interface import ActuatorFaults, PlantInputs, Sensors, Truth

from .archive import FmuArchive, FmuError, open_fmu
from .scalar import INTEGER_KINDS, ScalarSlave, kind_of
from .slave import call_fmu

__all__ = ["FmuPlant", "PlantBinding", "load_plant_binding"]

_NS = 1_000_000_000
_SIDES = {
    "inputs": (PlantInputs, "input", ""),
    "faults": (ActuatorFaults, "input", "faults."),
    "sensors": (Sensors, "output", "sensors."),
    "truth": (Truth, "output", "truth."),
}


def _fault_fields() -> dict[str, Any]:
    hints = get_type_hints(ActuatorFaults)
    names = {f.name: hints[f.name] for f in fields(ActuatorFaults) if f.name != "sync_fail_rails"}
    names.update({f"sync_fail_rail{i}": bool for i in range(1, 5)})
    return names


def _interface(side: str) -> dict[str, Any]:
    if side == "faults":
        return _fault_fields()
    cls = _SIDES[side][0]
    return dict(get_type_hints(cls))


@dataclass(frozen=True)
class Bound:
    """One interface field bound to one FMU variable."""

    field: str
    variable: str
    value_reference: int
    kind: str
    """Which FMI getter/setter carries it: the FMI type of the pair (:func:`kind_of`)."""


@dataclass(frozen=True)
class PlantBinding:
    inputs: tuple[Bound, ...]
    faults: tuple[Bound, ...]
    sensors: tuple[Bound, ...]
    truth: tuple[Bound, ...]
    adhesion: float
    step_ms: float | None
    source: str


def load_plant_binding(archive: FmuArchive, map_path: Path | None) -> PlantBinding:
    """The binding from ``map_path``, or the exported plant's names when None."""
    where = str(map_path) if map_path is not None else f"{archive.path} (no --plant-map)"
    raw: dict[str, Any] = {}
    if map_path is not None:
        try:
            loaded = yaml.safe_load(Path(map_path).read_text(encoding="utf-8"))
        except OSError as exc:
            raise FmuError(
                f"{map_path}: cannot read the plant map ({exc.strerror or exc})"
            ) from None
        except yaml.YAMLError as exc:
            raise FmuError(f"{map_path}: not YAML ({' '.join(str(exc).split())})") from None
        if not isinstance(loaded, dict):
            raise FmuError(f"{map_path}: a plant map is a mapping (inputs, sensors, truth, faults)")
        unknown = sorted(set(loaded) - {*_SIDES, "adhesion", "step_ms"})
        if unknown:
            raise FmuError(
                f"{map_path}: unknown key {unknown[0]!r} (known: inputs, faults, sensors, "
                "truth, adhesion, step_ms)"
            )
        raw = loaded
    sides: dict[str, tuple[Bound, ...]] = {}
    fmi3 = archive.fmi_version.startswith("3")
    for side, (_, causality, prefix) in _SIDES.items():
        interface = _interface(side)
        if map_path is None:
            entries = {
                name: prefix + name for name in interface if prefix + name in archive.variables
            }
        else:
            entries = raw.get(side) or {}
            if not isinstance(entries, dict):
                raise FmuError(f"{map_path}: {side}: a mapping of plant names to FMU variables")
        bound: list[Bound] = []
        for name, variable in entries.items():
            entry = f"{where}: {side}.{name}"
            if name not in interface:
                raise FmuError(
                    f"{entry}: not a plant {side[:-1] if side != 'truth' else 'truth'} name"
                )
            var = archive.variables.get(str(variable))
            if var is None:
                raise FmuError(f"{entry}: the FMU has no variable {variable!r}")
            if var.causality != causality:
                raise FmuError(
                    f"{entry}: {variable!r} has causality {var.causality!r}, not {causality!r}"
                )
            kind = kind_of(fmi3, var.type)
            if kind is None:
                raise FmuError(
                    f"{entry}: {variable!r} is {var.type}, not a number the bench can bind"
                )
            bound.append(Bound(name, str(variable), var.valueReference, kind))
        sides[side] = tuple(bound)
    if map_path is None and not sides["inputs"]:
        raise FmuError(
            f"{archive.path}: none of the plant's inputs is a variable of the FMU (it is not an "
            "exported dct-hil plant): give a --plant-map"
        )
    adhesion = raw.get("adhesion")
    if adhesion is None:
        var = archive.variables.get("adhesion")
        start = getattr(var, "start", None) if var is not None else None
        adhesion = float(start) if start not in (None, "") else 0.8
    step_ms = raw.get("step_ms")
    for key, value in (("adhesion", adhesion), ("step_ms", step_ms)):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0
        ):
            raise FmuError(f"{where}: {key} must be a positive number, not {value!r}")
    return PlantBinding(
        inputs=sides["inputs"],
        faults=sides["faults"],
        sensors=sides["sensors"],
        truth=sides["truth"],
        adhesion=float(adhesion),
        step_ms=None if step_ms is None else float(step_ms),
        source=where,
    )


def _groups(bound: tuple[Bound, ...]) -> dict[str, tuple[list[int], list[str]]]:
    out: dict[str, tuple[list[int], list[str]]] = {}
    for b in bound:
        vrs, names = out.setdefault(b.kind, ([], []))
        vrs.append(b.value_reference)
        names.append(b.field)
    return out


class FmuPlant:
    """The plant interface over a co-simulation FMU (build it with :meth:`open`)."""

    def __init__(self, archive: FmuArchive, binding: PlantBinding, step_ns: int) -> None:
        self.archive = archive
        self.binding = binding
        self.step_ns = step_ns
        comm = step_ns if binding.step_ms is None else round(binding.step_ms * 1_000_000)
        own = archive.step_s
        fixed = not archive.model.coSimulation.canHandleVariableCommunicationStepSize
        if binding.step_ms is None and fixed and own is not None and round(own * _NS) > step_ns:
            comm = round(own * _NS)  # a fixed-step FMU coarser than the bench: its own step
        if comm % step_ns:
            archive.close()
            raise FmuError(
                f"{binding.source}: the plant FMU's step {comm / 1e6:g} ms is not a whole "
                f"number of bench steps ({step_ns / 1e6:g} ms)"
            )
        self.comm_ns = comm
        self.truth = Truth()
        self.faults = ActuatorFaults()
        self.params = SimpleNamespace(body=SimpleNamespace(adhesion=binding.adhesion))
        self._sensors = Sensors()
        self._tick = 0
        self._fmu_ns = 0
        self.now_ns = 0
        self._inputs = _groups(binding.inputs)
        self._fault_groups = _groups(binding.faults)
        self._outputs = {"sensors": _groups(binding.sensors), "truth": _groups(binding.truth)}
        self._int_fields = {
            name
            for cls in (Sensors, Truth)
            for name, hint in get_type_hints(cls).items()
            if hint is int
        }
        self._time_bound = any(b.field == "time_s" for b in binding.truth)
        self._fmu: Any = None
        self._slave: ScalarSlave | None = None
        self._start()

    @classmethod
    def open(cls, path: Path, map_path: Path | None, step_ns: int) -> FmuPlant:
        archive = open_fmu(path, what="plant FMU")
        try:
            binding = load_plant_binding(archive, map_path)
            return cls(archive, binding, step_ns)
        except BaseException:
            archive.close()
            raise

    # ------------------------------------------------------------------ FMI calls
    def _call(self, function: str, fn: Any, *args: Any) -> Any:
        return call_fmu(f"plant FMU {self.archive.path.name}", self.now_ns, fn, *args)

    def _start(self) -> None:
        slave = self._slave = ScalarSlave(self.archive, "plant", "plant FMU")
        self._fmu = slave.fmu
        # the FMU's typed get and set functions, looked up once (not every step)
        self._get = slave.get
        self._set = slave.set
        slave.initialize(self._call, 0)
        self._read()

    def _read(self) -> None:
        get = self._get
        ints = self._int_fields
        for side, target in (("sensors", self._sensors), ("truth", self.truth)):
            for kind, (vrs, names) in self._outputs[side].items():
                values = self._call("get", get[kind], vrs)
                for name, value in zip(names, values, strict=True):
                    setattr(target, name, int(value) if name in ints else float(value))

    def _write(self, inputs: PlantInputs) -> None:
        setters = self._set
        for kind, (vrs, names) in self._inputs.items():
            values = [getattr(inputs, n) for n in names]
            if "adhesion" in names:
                i = names.index("adhesion")
                if values[i] is None:
                    values[i] = self.params.body.adhesion
            self._call("set", setters[kind], vrs, [_as(kind, v) for v in values])
        faults = self.faults
        for kind, (vrs, names) in self._fault_groups.items():
            values = [
                int(n[-1]) in faults.sync_fail_rails
                if n.startswith("sync_fail_rail")
                else getattr(faults, n)
                for n in names
            ]
            self._call("set", setters[kind], vrs, [_as(kind, v) for v in values])

    # ------------------------------------------------------------------ the plant interface
    def step(self, inputs: PlantInputs) -> None:
        self._tick += 1
        self.now_ns = self._tick * self.step_ns
        if self.now_ns - self._fmu_ns < self.comm_ns:
            return  # between two communication points the FMU's outputs hold
        self._write(inputs)
        fmu = self._fmu
        start = self._fmu_ns
        self._call("doStep", fmu.doStep, start / _NS, self.now_ns / _NS - start / _NS)
        self._fmu_ns = self.now_ns
        self._read()
        if not self._time_bound:
            self.truth.time_s = self.now_ns / _NS

    def sensors(self) -> Sensors:
        return self._sensors

    @property
    def time_s(self) -> float:
        return self.now_ns / _NS

    @property
    def steps(self) -> int:
        return self._tick

    def summary(self) -> dict[str, Any]:
        return {
            "fmu": str(self.archive.path),
            "fmi_version": self.archive.fmi_version,
            "model": self.archive.model.modelName,
            "map": self.binding.source,
            "communication_step_ms": self.comm_ns / 1e6,
            "bound": {
                side: len(getattr(self.binding, side))
                for side in ("inputs", "faults", "sensors", "truth")
            },
        }

    def close(self) -> None:
        slave = self._slave
        self._fmu = None
        if slave is not None:
            slave.free()
        self.archive.close()


def _as(kind: str, value: Any) -> Any:
    if kind == "Boolean":
        return bool(value)
    if kind in INTEGER_KINDS:
        return int(value)
    return float(value)
