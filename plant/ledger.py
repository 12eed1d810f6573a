"""The energy ledger: every joule the engine puts in, where it went.

Each step books work and losses with the step's mid speeds ``(w_start + w_end) / 2``, which
makes the discrete balance exact for the plant's integrator:
engine work = Δ kinetic + Δ potential + all losses.  The snaps (an element locking, dogs going
in) book the kinetic energy they destroy to their element.  The driveline books each step
(:meth:`plant.driveline.Driveline.integrate`) into :class:`EnergyBooks`; the plant reports them
as an :class:`EnergyLedger`.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["EnergyBooks", "EnergyLedger"]


@dataclass(frozen=True)
class EnergyLedger:
    """Energy booked since the start (J); the balance
    ``engine_j = kinetic_j - kinetic_start_j + potential_j + halfshaft_spring_j + losses_j``
    closes to round-off.

    ``engine_j`` is the crank work (negative while the engine drags), ``potential_j`` the work
    against gravity, the other terms each loss: clutch slip (incl. open-clutch drag), gear
    mesh, synchroniser cones, free-shaft drag, tyre slip, rolling, brakes, air, the rare
    stop of an engine driven backwards, and (a compliant driveline) the half-shafts' damping;
    the half-shafts' spring stores energy like the potential does."""

    engine_j: float
    kinetic_j: float
    kinetic_start_j: float
    potential_j: float
    clutch1_j: float
    clutch2_j: float
    mesh_j: float
    synchro_j: float
    shaft_drag_j: float
    tyre_j: float
    rolling_j: float
    brake_j: float
    aero_j: float
    stop_j: float
    halfshaft_spring_j: float = 0.0
    """Energy stored in the twisted half-shafts now (a compliant driveline; 0 when rigid)."""
    halfshaft_damper_j: float = 0.0
    """Loss in the half-shafts' damping (a compliant driveline)."""

    @property
    def losses_j(self) -> float:
        return (
            self.clutch1_j
            + self.clutch2_j
            + self.mesh_j
            + self.synchro_j
            + self.shaft_drag_j
            + self.tyre_j
            + self.rolling_j
            + self.brake_j
            + self.aero_j
            + self.stop_j
            + self.halfshaft_damper_j
        )

    @property
    def residual_j(self) -> float:
        """What the balance fails to explain (should be round-off)."""
        return self.engine_j - (
            self.kinetic_j
            - self.kinetic_start_j
            + self.potential_j
            + self.halfshaft_spring_j
            + self.losses_j
        )


class EnergyBooks:
    """The running accounts (J); clutch slip is kept per clutch on the branch (``slip_j``)."""

    __slots__ = (
        "aero",
        "brake",
        "damper",
        "drag",
        "engine",
        "mesh",
        "pot",
        "roll",
        "spring",
        "stop",
        "sync",
        "tyre",
    )

    def __init__(self) -> None:
        self.engine = 0.0
        self.pot = 0.0
        self.mesh = 0.0
        self.sync = 0.0
        self.drag = 0.0
        self.tyre = 0.0
        self.roll = 0.0
        self.brake = 0.0
        self.aero = 0.0
        self.stop = 0.0
        self.spring = 0.0
        self.damper = 0.0
