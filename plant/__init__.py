"""dct-hil plant: pure physics of a car with a dual-clutch gearbox (no CAN, no clock, no I/O).

>>> from plant import Plant, load_vehicle
>>> plant = Plant(load_vehicle("paper_dsg"), dt_s=0.001)

The names below are loaded when first asked for (PEP 562 ``__getattr__``), not when the package
is imported: ``hil`` reads its input-number rule from :mod:`plant.input_numbers`, and a process
that needs only that (``hil tcu``, the reference TCU alone) should not build the whole plant and
its YAML loader to get it (issue 27: 15-35 ms of the TCU process's start).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # what the lazy names are, for type checkers and readers
    from plant.errors import PlantConfigError
    from plant.interface import RAIL_GEARS, ActuatorFaults, PlantInputs, Sensors, Truth
    from plant.loader import available_vehicles, load_vehicle
    from plant.model import EnergyLedger, Plant
    from plant.params import VehicleParams

__all__ = [
    "RAIL_GEARS",
    "ActuatorFaults",
    "EnergyLedger",
    "Plant",
    "PlantConfigError",
    "PlantInputs",
    "Sensors",
    "Truth",
    "VehicleParams",
    "available_vehicles",
    "compiled",
    "load_vehicle",
]

_LAZY = {
    "PlantConfigError": "plant.errors",
    "RAIL_GEARS": "plant.interface",
    "ActuatorFaults": "plant.interface",
    "PlantInputs": "plant.interface",
    "Sensors": "plant.interface",
    "Truth": "plant.interface",
    "available_vehicles": "plant.loader",
    "load_vehicle": "plant.loader",
    "EnergyLedger": "plant.model",
    "Plant": "plant.model",
    "VehicleParams": "plant.params",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'plant' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # once loaded, an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


def compiled() -> bool:
    """Whether this plant steps as compiled code (``tools/compile_plant.py``, on ``PYTHONPATH``)
    or as the pure-Python reference."""
    from plant import model

    return not (model.__file__ or "").endswith(".py")
