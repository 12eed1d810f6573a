"""The built-in plant as an FMI 2.0 co-simulation slave (pythonfmu): the script ``hil export-fmu``
packs into the FMU, with the ``plant`` package and the vehicle file as resources.

It imports nothing of ``hil`` (the FMU carries only ``plant``, ``pythonfmu`` and this file).
Variables (docs/fmi.md): every :class:`~plant.interface.PlantInputs` field as an input under
its own name, every :class:`~plant.interface.ActuatorFaults` field as ``faults.NAME`` (the
rail set as ``faults.sync_fail_railN`` booleans), every :class:`~plant.interface.Sensors` field
as an output ``sensors.NAME`` and every :class:`~plant.interface.Truth` field as
``truth.NAME``; the parameter ``dt_s`` is the plant's own step: a communication step runs
``round(step / dt_s)`` plant steps (it must be a whole number of them).
"""

from __future__ import annotations

import math
import sys
from dataclasses import fields
from pathlib import Path
from typing import Any, get_type_hints

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.variables import Boolean

VEHICLE_FILE = "vehicle.yaml"
"""The vehicle the FMU was exported with, in its resources."""
DESCRIPTION = "dct-hil built-in dual-clutch vehicle plant"


def _plant_modules(resources: str | None) -> None:
    """Make the ``plant`` package shipped in the resources importable (a process that has one
    already, the bench's, keeps its own: the same code)."""
    if resources and resources not in sys.path:
        sys.path.append(resources)


class DctPlant(Fmi2Slave):
    author = "dct-hil"
    description = DESCRIPTION
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.001)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _plant_modules(self.resources)
        from plant.interface import ActuatorFaults, PlantInputs, Sensors, Truth
        from plant.loader import load_vehicle

        vehicle = Path(self.resources or ".") / VEHICLE_FILE
        self._params = load_vehicle(vehicle if vehicle.is_file() else "paper_dsg")
        self.dt_s = 0.001
        self.inputs = PlantInputs()
        self.inputs.adhesion = self._params.body.adhesion
        self.faults = ActuatorFaults()
        self._rails = [False, False, False, False]
        self._plant: Any = None
        self._sensors = Sensors()
        self._truth = Truth()
        self.register_variable(
            Real(
                "dt_s",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description="the plant's integration step [s]",
            )
        )
        for name, kind in get_type_hints(PlantInputs).items():
            self._register(name, kind, Fmi2Causality.input, self._setter(self.inputs, name))
        for f in fields(ActuatorFaults):
            if f.name == "sync_fail_rails":
                for rail in range(4):
                    self._register(
                        f"faults.sync_fail_rail{rail + 1}",
                        bool,
                        Fmi2Causality.input,
                        self._rail_setter(rail),
                        getter=self._rail_getter(rail),
                    )
                continue
            kind = get_type_hints(ActuatorFaults)[f.name]
            self._register(
                f"faults.{f.name}",
                kind,
                Fmi2Causality.input,
                self._setter(self.faults, f.name),
                getter=self._getter(self.faults, f.name),
            )
        for name, kind in get_type_hints(Sensors).items():
            self._register(
                f"sensors.{name}", kind, Fmi2Causality.output, None, getter=self._sensor(name)
            )
        for name, kind in get_type_hints(Truth).items():
            self._register(
                f"truth.{name}", kind, Fmi2Causality.output, None, getter=self._true(name)
            )

    # ------------------------------------------------------------------ variables
    def _register(
        self, name: str, kind: Any, causality: Any, setter: Any, getter: Any = None
    ) -> None:
        text = str(kind)
        if "bool" in text:
            cls: Any = Boolean
        elif "int" in text and "float" not in text:
            cls = Integer
        else:
            cls = Real
        var = cls(
            name,
            causality=causality,
            variability=Fmi2Variability.continuous if cls is Real else Fmi2Variability.discrete,
            getter=getter if getter is not None else self._getter(self.inputs, name),
            setter=setter,
        )
        self.register_variable(var, nested=False)

    @staticmethod
    def _getter(owner: Any, name: str) -> Any:
        return lambda: getattr(owner, name)

    @staticmethod
    def _setter(owner: Any, name: str) -> Any:
        return lambda value: setattr(owner, name, value)

    def _rail_getter(self, rail: int) -> Any:
        return lambda: self._rails[rail]

    def _rail_setter(self, rail: int) -> Any:
        def set_rail(value: bool) -> None:
            self._rails[rail] = bool(value)
            self.faults.sync_fail_rails = frozenset(i + 1 for i, on in enumerate(self._rails) if on)

        return set_rail

    def _sensor(self, name: str) -> Any:
        return lambda: getattr(self._sensors, name)

    def _true(self, name: str) -> Any:
        return lambda: getattr(self._truth, name)

    # ------------------------------------------------------------------ simulation
    def exit_initialization_mode(self) -> None:
        from plant.model import Plant

        self._plant = Plant(self._params, dt_s=float(self.dt_s))
        self._plant.faults = self.faults
        self._sensors = self._plant.sensors()
        self._truth = self._plant.truth

    def do_step(self, current_time: float, step_size: float) -> bool:
        plant = self._plant
        steps = step_size / float(self.dt_s)
        n = round(steps)
        if n < 1 or not math.isclose(steps, n, rel_tol=0.0, abs_tol=1e-6):
            self.log(
                f"communication step {step_size:g} s is not a whole number of plant steps "
                f"(dt_s = {self.dt_s:g} s)"
            )
            return False
        inputs = self.inputs
        for _ in range(n):
            plant.step(inputs)
        self._sensors = plant.sensors()
        return True
