"""Lumped thermal model: one heat capacity per clutch pack and one for the oil sump.

Slip energy heats its clutch; cooling oil carries heat from each pack to the sump
(``cooling_w_per_k``); the oil cooler pulls the sump toward ``oil_cooler_reference_c``.  Explicit
Euler is ample: the fastest time constant (pack to oil, ~13 s) is thousands of steps.
"""

from __future__ import annotations

from plant.params import ClutchParams, ThermalParams

__all__ = ["ClutchThermal"]


class ClutchThermal:
    __slots__ = (
        "_c_clutch",
        "_c_oil",
        "_h_clutch",
        "_h_cooler",
        "_t_ref",
        "clutch1_c",
        "clutch2_c",
        "oil_c",
    )

    def __init__(self, clutches: ClutchParams, thermal: ThermalParams) -> None:
        self._c_clutch = clutches.heat_capacity_j_per_k
        self._h_clutch = clutches.cooling_w_per_k
        self._c_oil = thermal.oil_heat_capacity_j_per_k
        self._h_cooler = thermal.oil_cooler_w_per_k
        self._t_ref = thermal.oil_cooler_reference_c
        self.oil_c = thermal.initial_oil_temp_c
        self.clutch1_c = self.oil_c
        self.clutch2_c = self.oil_c

    def update(self, heat1_j: float, heat2_j: float, dt_s: float) -> None:
        """Add this step's heat (J) to each clutch and let the heat flow for ``dt_s``."""
        oil = self.oil_c
        h = self._h_clutch
        q1 = h * (self.clutch1_c - oil) * dt_s
        q2 = h * (self.clutch2_c - oil) * dt_s
        self.clutch1_c += (heat1_j - q1) / self._c_clutch
        self.clutch2_c += (heat2_j - q2) / self._c_clutch
        self.oil_c = oil + (q1 + q2 - self._h_cooler * (oil - self._t_ref) * dt_s) / self._c_oil
