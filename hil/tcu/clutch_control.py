"""The reference TCU's two clutches: this cycle's torque targets, pressure commands, open times.

The mode handlers say what each clutch should carry (:meth:`ClutchControl.carry` one clutch
locked or slipping and the other open, :meth:`ClutchControl.hand_over` both during a shift,
:meth:`ClutchControl.open_both`); the pressure command follows from the clutch characteristic
(:class:`~hil.tcu.clutch.ClutchModel`), pre-filled unless the shaft's synchroniser works.  How
long each clutch has been open gates the synchronisers: a shaft's forks move only while its
clutch is open and carries nothing (:meth:`ClutchControl.preselect`).
"""

from __future__ import annotations

from hil.tcu.clutch import ClutchModel
from hil.tcu.rails import ShaftRails

__all__ = ["OPEN_BEFORE_MOVING_S", "ClutchControl"]

OPEN_BEFORE_MOVING_S = 0.03
"""How long a clutch must have been open before its shaft's forks may move (its pressure has
decayed below the kiss point)."""


class ClutchControl:
    """Torque targets and pre-fill of clutch 1 and 2 (index 0 unused), and their open times."""

    def __init__(self, clutch: ClutchModel, rails: dict[int, ShaftRails]) -> None:
        self.clutch = clutch
        self._rails = rails
        self.torque = [0.0, 0.0, 0.0]
        self.prefill = [False, False, False]
        self.open_s = [0.0, 1.0, 1.0]
        """Seconds each clutch has been commanded open (both open at power-up)."""

    def open_both(self) -> None:
        """Neither clutch carries torque, neither is pre-filled."""
        self.torque[1] = self.torque[2] = 0.0
        self.prefill[1] = self.prefill[2] = False

    def carry(self, shaft: int, torque_nm: float) -> None:
        """``shaft``'s clutch carries ``torque_nm`` (pre-filled); the other is open, empty."""
        other = 3 - shaft
        self.torque[shaft] = torque_nm
        self.torque[other] = 0.0
        self.prefill[shaft] = True
        self.prefill[other] = False

    def hand_over(self, off_shaft: int, t_off: float, on_shaft: int, t_on: float) -> None:
        """A clutch-to-clutch shift: the off-going and the on-coming clutch's torques."""
        self.torque[off_shaft] = t_off
        self.torque[on_shaft] = t_on
        self.prefill[off_shaft] = True
        self.prefill[on_shaft] = True

    @property
    def closed_on_any(self) -> bool:
        """Whether either clutch is commanded to carry torque."""
        return self.torque[1] > 0.0 or self.torque[2] > 0.0

    def open_on(self, shaft: int) -> bool:
        """Whether ``shaft``'s clutch has been open long enough for its forks to move."""
        return self.open_s[shaft] >= OPEN_BEFORE_MOVING_S

    def open_for(self, seconds: float) -> bool:
        """Whether both clutches have been open for ``seconds``."""
        return self.open_s[1] >= seconds and self.open_s[2] >= seconds

    def preselect(
        self, shaft: int, gear: int, positions: list[float], now_ns: int, hold: bool
    ) -> None:
        """Ask ``shaft``'s synchroniser for ``gear``; its forks move only while its clutch is
        open and carries nothing, and not at all while ``hold`` (safe state, gear held)."""
        may_move = self.open_on(shaft) and self.torque[shaft] <= 0.0 and not hold
        self._rails[shaft].update(gear, positions, now_ns, may_move)

    def command(self, shaft: int, dt: float, safe: bool) -> float:
        """The pressure command of ``shaft``'s clutch for this cycle's torque (pre-filled unless
        its synchroniser works or the TCU is ``safe``); counts how long the clutch has been
        open."""
        torque = self.torque[shaft]
        moving = self._rails[shaft].busy() or safe
        pressure = self.clutch.pressure_for(torque, self.prefill[shaft] and not moving)
        if torque <= 0.0:
            self.open_s[shaft] += dt
        else:
            self.open_s[shaft] = 0.0
        return pressure
