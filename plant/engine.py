"""The engine's torque: map demand, TCU intervention, idle governor, response lag, fuel cut, stall.

Why each piece:
* demand = map(speed, pedal/100) — the paper's engine model (Table 2, bilinear, clamped).
* intervention (from the TCU over CAN): type 1 limits (min(demand, request), not below drag),
  type 2 raises (max(demand, request), not above full load) — what a TCU uses in shifts.
* idle governor: a PI controller on speed toward ``idle_rpm`` that can only add torque (the
  target is the larger of driver demand and governor), with all the torque there is below
  ``idle_floor_rpm``; it holds idle under clutch load instead of clamping the speed.
* the target reaches the crank through a first-order lag (``torque_lag_s``, air path and
  combustion); fuel cut at ``max_rpm`` acts at once (injection stops), resuming below
  ``max_rpm - fuel_cut_hysteresis_rpm``.
* below ``stall_rpm`` the engine stalls and stays stalled: only drag, fading out over the last
  100 rpm so it comes to rest.

:meth:`Engine.update` runs once per plant step on plain floats; the outputs the sensors and the
truth need are kept as attributes.
"""

from __future__ import annotations

import math
from bisect import bisect_right

from plant.engine_map import TorqueMap
from plant.params import EngineParams

__all__ = ["Engine"]

#: A stalled engine's drag fades to zero over the last 100 rpm, so it comes to rest without
#: its friction torque flipping sign at zero speed.
_INV_STOP_FADE_RPM = 1.0 / 100.0


class Engine:
    """Torque side of the engine (its speed is a driveline state, owned by the plant)."""

    __slots__ = (
        "_a_lag",
        "_cell_base",
        "_cell_hi",
        "_cell_inv",
        "_cell_lo",
        "_cut_rpm",
        "_floor_rpm",
        "_idle_rpm",
        "_integral",
        "_inv_ds",
        "_ki_dt",
        "_kp",
        "_last_i",
        "_load_j",
        "_load_u",
        "_pedal",
        "_resume_rpm",
        "_rise",
        "_rises",
        "_row",
        "_rows",
        "_speeds",
        "_stall_rpm",
        "demand_nm",
        "drag_nm",
        "fuel_cut",
        "full_nm",
        "intervention_active",
        "lagged_nm",
        "map",
        "running",
        "torque_nm",
    )

    def __init__(self, params: EngineParams, dt_s: float) -> None:
        self.map = TorqueMap(params)
        self._speeds = self.map.speeds
        self._rows = self.map.rows
        self._rises = self.map.rises
        self._cell_lo = self._cell_hi = self._cell_base = self._cell_inv = math.nan
        """The speed cell of the last lookup (bounds NaN: none kept): bounds, the speed its
        fraction counts from, the inverse of its width; its row and rises."""
        self._row = self._rows[0]
        self._rise = self._rises[0]
        self._inv_ds = self.map.inv_dspeed
        self._last_i = self.map.last_speed
        lag = params.torque_lag_s
        self._a_lag = 1.0 - math.exp(-dt_s / lag) if lag > 0.0 else 1.0
        self._kp = params.governor_kp_nm_per_rpm
        self._ki_dt = params.governor_ki_nm_per_rpm_s * dt_s
        self._idle_rpm = params.idle_rpm
        self._floor_rpm = params.idle_floor_rpm
        self._cut_rpm = params.max_rpm
        self._resume_rpm = params.max_rpm - params.fuel_cut_hysteresis_rpm
        self._stall_rpm = params.stall_rpm
        self._pedal = math.nan
        self._load_j = 0
        self._load_u = 0.0
        self._integral = 0.0
        self.lagged_nm = 0.0
        self.torque_nm = 0.0
        self.demand_nm = 0.0
        self.full_nm = 0.0
        self.drag_nm = 0.0
        self.fuel_cut = False
        self.running = True
        self.intervention_active = 0

    def update(self, n_rpm: float, pedal_pct: float, intervention: int, request_nm: float) -> float:
        """Advance one step at engine speed ``n_rpm``; return the crank torque for this step."""
        if pedal_pct != self._pedal:
            self._pedal = pedal_pct
            self._load_j, self._load_u = self.map.load_cell(pedal_pct * 0.01)
        if self._cell_lo <= n_rpm < self._cell_hi:
            t = (n_rpm - self._cell_base) * self._cell_inv  # still in the last step's speed cell
        else:
            t = self._enter_cell(n_rpm)
        r0 = self._row
        rise = self._rise
        j = self._load_j
        a = r0[j] + t * rise[j]
        b = r0[j + 1] + t * rise[j + 1]
        demand = a + self._load_u * (b - a)
        drag = r0[0] + t * rise[0]
        full = r0[-1] + t * rise[-1]
        self.demand_nm = demand
        self.drag_nm = drag
        self.full_nm = full

        if not self.running:
            self.intervention_active = 0
            fade = n_rpm * _INV_STOP_FADE_RPM
            torque = drag * (fade if fade < 1.0 else 1.0) if n_rpm > 0.0 else 0.0
            self.lagged_nm = torque
            self.torque_nm = torque
            return torque

        target = demand
        active = 0
        if intervention == 1:
            if request_nm < demand:
                target = request_nm if request_nm > drag else drag
                active = 1
        elif intervention == 2 and request_nm > demand:
            target = request_nm if request_nm < full else full
            active = 1
        self.intervention_active = active

        err = self._idle_rpm - n_rpm
        integral = self._integral
        governor = full if n_rpm < self._floor_rpm else self._kp * err + integral
        if governor > full:
            governor = full
        if governor > target:
            target = governor
            integral += self._ki_dt * err
        elif err < 0.0:
            integral += self._ki_dt * err
        if integral < 0.0:
            integral = 0.0
        elif integral > full:
            integral = full
        self._integral = integral

        lagged = self.lagged_nm + self._a_lag * (target - self.lagged_nm)
        self.lagged_nm = lagged
        if self.fuel_cut:
            if n_rpm < self._resume_rpm:
                self.fuel_cut = False
        elif n_rpm >= self._cut_rpm:
            self.fuel_cut = True
        torque = drag if self.fuel_cut else lagged
        if n_rpm < self._stall_rpm:
            self.running = False
        self.torque_nm = torque
        return torque

    def _enter_cell(self, n_rpm: float) -> float:
        """Find the map's speed cell for ``n_rpm`` (clamped at the table's edges); return the
        fraction across it.  The cell is kept for the next steps (the speed moves little per
        step): an inner one, or the low edge, where the fraction stays 0 (``(n - 0) · 0``); above
        the table it is looked up every step."""
        i = bisect_right(self._speeds, n_rpm) - 1
        if i < 0:
            i = 0
            t = 0.0
            self._cell_lo = -math.inf
            self._cell_hi = self._speeds[0]
            self._cell_base = 0.0
            self._cell_inv = 0.0
        elif i > self._last_i:
            i = self._last_i
            t = 1.0
            self._cell_lo = self._cell_hi = math.nan
        else:
            lo = self._speeds[i]
            inv = self._inv_ds[i]
            t = (n_rpm - lo) * inv
            self._cell_lo = self._cell_base = lo
            self._cell_hi = self._speeds[i + 1]
            self._cell_inv = inv
        self._row = self._rows[i]
        self._rise = self._rises[i]
        return t
