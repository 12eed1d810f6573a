"""A toy FMI 3.0 plant for the tests (pythonfmu3): other names than the plant interface's, so a
plant FMU map binds it.  The car accelerates at 0.1 m/s2 per % of pedal, the engine turns at
800 rpm + 40 rpm per % of pedal; values change once per communication step."""

from __future__ import annotations

from typing import Any

from pythonfmu3.fmi3slave import Float64, Fmi3Causality, Fmi3Slave, Fmi3Variability, Int32


class ToyPlant(Fmi3Slave):
    author = "dct-hil tests"
    description = "a toy plant with foreign variable names"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.time = 0.0
        self.Pedal = 0.0
        self.n = 800.0
        self.v = 0.0
        self.s = 0.0
        self.gear = 1
        self.register_variable(
            Float64(
                "time", causality=Fmi3Causality.independent, variability=Fmi3Variability.continuous
            )
        )
        self.register_variable(Float64("Driver.Pedal", causality=Fmi3Causality.input), nested=False)
        for name in ("Engine.n", "Body.v", "Body.s"):
            self.register_variable(Float64(name, causality=Fmi3Causality.output), nested=False)
        self.register_variable(
            Int32("Gbx.gear", causality=Fmi3Causality.output, variability=Fmi3Variability.discrete),
            nested=False,
        )

    def do_step(self, current_time: float, step_size: float) -> bool:
        self.n = 800.0 + 40.0 * self.Pedal
        self.v += 0.1 * self.Pedal * step_size
        self.s += self.v * step_size
        self.time = current_time + step_size
        return True
