"""dct-hil plant: pure physics of a car with a dual-clutch gearbox (no CAN, no clock, no I/O).

>>> from plant import Plant, load_vehicle
>>> plant = Plant(load_vehicle("paper_dsg"), dt_s=0.001)
"""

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


def compiled() -> bool:
    """Whether this plant steps as compiled code (``tools/compile_plant.py``, on ``PYTHONPATH``)
    or as the pure-Python reference."""
    from plant import model

    return not (model.__file__ or "").endswith(".py")
