"""Actuator faults: what a fault does to the plant's clutches, line pressure and synchronisers.

They act inside the plant (:class:`plant.interface.ActuatorFaults`), so the bench only sets
the plant's fault record at the instants a fault starts or ends.
"""

from __future__ import annotations

from collections.abc import Iterable

from hil.faults import ActuatorFault, Fault
from plant.interface import ActuatorFaults

__all__ = ["apply_actuator_faults"]


def apply_actuator_faults(pf: ActuatorFaults, active: Iterable[Fault]) -> None:
    """Set ``pf`` to what the active actuator faults among ``active`` say (healthy otherwise)."""
    pf.clutch1_stuck = pf.clutch2_stuck = False
    pf.clutch1_capacity_factor = pf.clutch2_capacity_factor = 1.0
    pf.line_pressure_factor = 1.0
    pf.clutch1_heat_w = pf.clutch2_heat_w = 0.0
    rails: set[int] = set()
    for f in active:
        if not isinstance(f, ActuatorFault):
            continue
        if f.kind == "clutch_stuck":
            setattr(pf, f"clutch{f.clutch}_stuck", True)
        elif f.kind == "clutch_weak":
            setattr(pf, f"clutch{f.clutch}_capacity_factor", f.factor)
        elif f.kind == "line_pressure_loss":
            pf.line_pressure_factor = f.factor
        elif f.kind == "clutch_overheat":
            setattr(pf, f"clutch{f.clutch}_heat_w", f.heat_w)
        elif f.kind == "sync_fail":
            rails.add(f.rail)
    pf.sync_fail_rails = frozenset(rails)
