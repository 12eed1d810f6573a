"""A signal-level TCU FMU for the tests: the reference TCU's controller behind FMI 2.0 scalars.

pythonfmu packs this script into an FMU (tests/fmi/test_signal_tcu_fmu.py builds it); its
variables carry the TCU's field names (hil/tcu/values.py): an input per TcuInputs field, an
output per TcuOutputs field.  It imports ``hil`` from the process that loads it (the tests'),
so it is a test fixture, not a deliverable.  One controller step per communication step, at
the step's start time, as the reference TCU steps it at each 10 ms cycle.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from pythonfmu import DefaultExperiment, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.variables import Boolean


class SignalTcu(Fmi2Slave):
    author = "dct-hil tests"
    description = "the reference TCU's controller as a signal-level FMU"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        from hil.tcu.calibration import load_calibration
        from hil.tcu.controller import TcuController
        from hil.tcu.values import TcuInputs, TcuOutputs

        self.tcu_inputs = TcuInputs()
        self.controller = TcuController(load_calibration("paper_dsg"))
        for f in fields(TcuInputs):
            cls: Any = Boolean if f.type in (bool, "bool") else Real
            self.register_variable(
                cls(
                    f.name,
                    causality=Fmi2Causality.input,
                    variability=Fmi2Variability.discrete
                    if cls is Boolean
                    else Fmi2Variability.continuous,
                    getter=self._getter(self.tcu_inputs, f.name),
                    setter=self._setter(self.tcu_inputs, f.name),
                ),
                nested=False,
            )
        for f in fields(TcuOutputs):
            cls = Integer if f.type in (int, "int") else Real
            self.register_variable(
                cls(
                    f.name,
                    causality=Fmi2Causality.output,
                    variability=Fmi2Variability.discrete
                    if cls is Integer
                    else Fmi2Variability.continuous,
                    getter=self._output(f.name),
                ),
                nested=False,
            )

    @staticmethod
    def _getter(owner: Any, name: str) -> Any:
        return lambda: getattr(owner, name)

    @staticmethod
    def _setter(owner: Any, name: str) -> Any:
        return lambda value: setattr(owner, name, value)

    def _output(self, name: str) -> Any:
        return lambda: getattr(self.controller.out, name)

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.controller.step(self.tcu_inputs, round(current_time * 1e9))
        return True
