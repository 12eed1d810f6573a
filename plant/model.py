"""The plant: engine, two wet clutches, a two-shaft gearbox, tyres and car, stepped at fixed dt.

Bodies (speeds in rad/s): engine ``we``; input shafts ``w1`` (odd, clutch 1) and ``w2`` (even,
clutch 2); the driven-wheel node ``ww`` (differential, half-shafts); the car body ``wb = v / r``
with the equivalent inertia ``δ·m·r²`` (the paper's rotating-mass factor on the vehicle mass).

Friction elements, each *locked* (a constraint whose torque is whatever keeps it locked) or
*slipping* (kinetic torque, sign of the slip):

* clutch k: engine <-> shaft k, capacity ``k·(p - p_kiss)``;
* tyre: wheel node <-> body, capacity ``μ·m·g·cos(θ)·coef·r`` (the adhesion limit);
* ground: body <-> road, capacity brake + static rolling resistance (standstill holds, no
  creep; a grade steeper than that rolls back).

An engaged gear makes its shaft rigid with the wheel node (ratio ``n = i_gear·i_final``, mesh
efficiency ``η`` when power flows to the wheels and ``1/η`` when it flows back, so the mesh
always dissipates).  With locked elements merged, the bodies form a chain
``road - body - wheel - engine - free shafts``; each step solves it from the road up
(inertia and torque of each locked subtree) and back down (accelerations, and the torque each
locked element must carry).  A locked element whose needed torque exceeds its capacity unlocks
(the worst first) and the chain is solved again.  A slipping element whose slip crosses zero
within the step locks: its two sides merge at their common-momentum speed (an inelastic snap
whose small, always dissipative energy is booked to the element).  Two locked clutches on two
engaged gears are kinematically impossible: the second clutch never locks, its kinetic torque
then overloads the first, which slips — a tie-up, as in the hardware.

Energy is booked with the step's mid speeds, which makes the discrete balance exact:
engine work = Δ kinetic + Δ potential + all losses (see :class:`EnergyLedger`).

One step, in the order :meth:`Plant.step` runs it, each piece in its own module:

1. hydraulics (:mod:`plant.hydraulics`): line pressure from the pump, each clutch's pressure
   through dead time and lag, its torque capacity;
2. engine (:mod:`plant.engine`): the paper's torque map (Table 2), intervention, idle governor;
3. road (:mod:`plant.road`): grade, adhesion, brakes, rolling and air resistance (paper 2.3);
4. shift rails and synchronisers (:mod:`plant.rails`, :mod:`plant.synchro`), gears in and out;
5. explicit shaft torques: bearing drag and cones (:mod:`plant.branch`);
6. the coupled solve and the integration (:mod:`plant.driveline`);
7. the energy ledger (:mod:`plant.ledger`), then the locks whose slip crossed zero;
8. clutch temperatures (:mod:`plant.thermal`) and the truth record.
"""

from __future__ import annotations

import math

from plant.branch import GearboxBranch
from plant.driveline import Driveline
from plant.engine import Engine
from plant.errors import PlantConfigError
from plant.hydraulics import Hydraulics, PressureActuator
from plant.interface import RAIL_GEARS, ActuatorFaults, PlantInputs, Sensors, Truth
from plant.ledger import EnergyBooks, EnergyLedger
from plant.params import VehicleParams
from plant.rails import ShiftRails
from plant.road import Road
from plant.sensing import fill_sensors
from plant.thermal import ClutchThermal

__all__ = ["RAD_S_PER_RPM", "RPM_PER_RAD_S", "EnergyLedger", "Plant"]

RPM_PER_RAD_S = 30.0 / math.pi
RAD_S_PER_RPM = math.pi / 30.0
_GEARS = (1, 2, 3, 4, 5, 6, -1)


class Plant:
    """The whole car, stepped at a fixed ``dt_s``; see the module docstring for the model."""

    __slots__ = (
        "_accel",
        "_books",
        "_branches",
        "_driveline",
        "_engine",
        "_gear_eta",
        "_gear_ratio",
        "_hydraulics",
        "_inputs",
        "_kin_start",
        "_r",
        "_rails",
        "_road",
        "_sensor_tick",
        "_sensors",
        "_thermal",
        "_tick",
        "_truth_events",
        "dt_s",
        "faults",
        "params",
        "truth",
    )

    def __init__(self, params: VehicleParams, dt_s: object = 0.001) -> None:
        # dt_s is checked here, not by its annotation: a wrong type is a PlantConfigError in the
        # pure and the compiled plant alike (mypyc would refuse a non-float before this line)
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) or not 0.0 < dt_s <= 0.01:
            raise PlantConfigError(f"{params.source}: dt_s: must be in (0, 0.01] s, got {dt_s!r}")
        self.params = params
        self.dt_s = float(dt_s)
        self._tick = 0
        body = params.body
        cl = params.clutches
        gb = params.gearbox
        sy = params.synchronisers
        self._r = body.wheel_radius_m
        self._engine = Engine(params.engine, self.dt_s)
        self._road = Road(body, params.brakes)

        def branch(shaft: int, inertia_kgm2: float) -> GearboxBranch:
            """One clutch and its shaft: both built the same way from the vehicle's numbers."""
            actuator = PressureActuator(
                cl.dead_time_s,
                cl.lag_s,
                self.dt_s,
                cl.kiss_pressure_bar,
                cl.torque_gain_nm_per_bar,
            )
            return GearboxBranch(
                shaft,
                actuator,
                inertia_kgm2,
                cl.drag_nm_per_rad_s,
                gb.shaft_drag_nm_per_rad_s,
                sy.cone_torque_nm,
                self.dt_s,
                sy.cone_rise_nm_per_s or 0.0,
                sy.cone_release_nm_per_s or 0.0,
            )

        self._branches = (branch(1, gb.shaft1_inertia_kgm2), branch(2, gb.shaft2_inertia_kgm2))
        self._hydraulics = Hydraulics(cl, self._branches)
        jb = body.rotating_mass_factor * body.mass_kg * self._r**2
        self._driveline = Driveline(
            params.engine.inertia_kgm2,
            body.driven_wheel_inertia_kgm2,
            jb,
            self._branches,
            gb.shaft_drag_nm_per_rad_s,
            body.halfshaft_stiffness_nm_per_rad or 0.0,
            body.halfshaft_damping_nm_s_per_rad or 0.0,
            self.dt_s,
        )
        self._gear_ratio = {g: params.overall_ratio(g) for g in _GEARS}
        self._gear_eta = {g: params.gear_efficiency(g) for g in _GEARS}
        self._rails = ShiftRails(params.synchronisers, self._gear_ratio, self.dt_s)
        self._thermal = ClutchThermal(cl, params.thermal)

        # state: idling engine, standstill, neutral, clutches open; free shafts at the speed
        # where open-clutch drag balances bearing drag
        dl = self._driveline
        dl.we = params.engine.idle_rpm * RAD_S_PER_RPM
        cd = cl.drag_nm_per_rad_s
        cs = gb.shaft_drag_nm_per_rad_s
        shaft = dl.we * cd / (cd + cs) if cd > 0.0 else 0.0
        for b in self._branches:
            b.w = shaft
        self._accel = 0.0
        self._books = EnergyBooks()
        self._kin_start = dl.kinetic_energy_j()
        self.faults = ActuatorFaults()
        self.truth = Truth()
        self._sensors = Sensors()
        self._sensor_tick = -1
        self._inputs = PlantInputs()
        self._truth_events = -1
        self._update_truth(0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ public API
    @property
    def time_s(self) -> float:
        """Simulated time: integer steps times dt (no float drift)."""
        return self._tick * self.dt_s

    @property
    def steps(self) -> int:
        return self._tick

    def sensors(self) -> Sensors:
        """Quantised sensor readings now (one reused object, computed at most once per step)."""
        if self._sensor_tick != self._tick:
            self._sensor_tick = self._tick
            fill_sensors(self, self._sensors)
        return self._sensors

    def set_initial_speed(
        self,
        speed_kmh: float,
        gear: int = 0,
        *,
        clutch_pressure_bar: float = 12.0,
        fork_mm: float = 8.0,
    ) -> None:
        """Start the car rolling at ``speed_kmh`` (negative: backwards), before the first step.

        With ``gear`` (1-6, -1) that gear is engaged (its fork at ``fork_mm``), its clutch is
        locked at ``clutch_pressure_bar`` and the engine turns with it; otherwise the gearbox is
        in neutral with both clutches open.  Keep commanding the same fork target and pressure,
        or the plant will act on the change like the hardware would.
        """
        if self._tick:
            raise ValueError("set_initial_speed() must come before the first step")
        dl = self._driveline
        wb = speed_kmh / 3.6 / self._r
        dl.wb = wb
        dl.ww = wb
        dl.lt = dl.kc == 0.0  # (a compliant driveline starts untwisted)
        dl.lk = wb == 0.0
        dl.dk = 1.0 if wb >= 0.0 else -1.0
        if gear:
            if gear not in self._gear_ratio:
                raise ValueError(f"no such gear: {gear}")
            for rail, (neg, pos) in enumerate(RAIL_GEARS):
                if gear in (neg, pos):
                    self._rails.pos[rail] = fork_mm if gear == pos else -fork_mm
                    break
            b = self._branches[0 if gear in (1, 3, 5, -1) else 1]
            b.actuator.hold(clutch_pressure_bar)
            dl.engage(b, gear, self._gear_ratio[gear], self._gear_eta[gear])
            dl.we = self._gear_ratio[gear] * wb
            b.locked = True
            b.w = dl.we
            dl.invalidate()
        self._books = EnergyBooks()
        self._kin_start = dl.kinetic_energy_j()
        self._update_truth(0.0, 0.0, wb * self._r)

    def kinetic_energy_j(self) -> float:
        """Kinetic energy of all bodies (J)."""
        return self._driveline.kinetic_energy_j()

    def energy_ledger(self) -> EnergyLedger:
        """Energy booked so far, for balance checks and metrics."""
        bk = self._books
        b1, b2 = self._branches
        return EnergyLedger(
            engine_j=bk.engine,
            kinetic_j=self.kinetic_energy_j(),
            kinetic_start_j=self._kin_start,
            potential_j=bk.pot,
            clutch1_j=b1.slip_j,
            clutch2_j=b2.slip_j,
            mesh_j=bk.mesh,
            synchro_j=bk.sync,
            shaft_drag_j=bk.drag,
            tyre_j=bk.tyre,
            rolling_j=bk.roll,
            brake_j=bk.brake,
            aero_j=bk.aero,
            stop_j=bk.stop,
            halfshaft_spring_j=bk.spring,
            halfshaft_damper_j=bk.damper,
        )

    # ------------------------------------------------------------------ one step
    def step(self, inputs: PlantInputs) -> None:
        """Advance the plant by one ``dt_s`` under ``inputs`` (the order: module docstring)."""
        dl = self._driveline
        road = self._road
        faults = self.faults
        self._inputs = inputs
        self._hydraulics.update(dl.we, inputs, faults)
        te = self._engine.update(
            dl.we * RPM_PER_RAD_S,
            inputs.pedal_pct,
            inputs.engine_intervention,
            inputs.engine_torque_request_nm,
        )
        v_start = dl.wb * self._r
        road.update(inputs, dl.wb, self._accel)
        if self._rails.busy(inputs):
            self._shift(inputs)
        dl.solve(te, road)
        books = self._books
        dt = self.dt_s
        tyre_t = dl.tt if dl.lt else dl.ft  # the tyre's torque in this step's solve
        if dl.integrate(dt, te, road, books):
            dl.lock_crossings(books, road.brake_f > 0.0)
        b1, b2 = self._branches
        b1.slip_j += b1.q
        b2.slip_j += b2.q
        heat1 = b1.q + faults.clutch1_heat_w * dt
        self._thermal.update(heat1, b2.q + faults.clutch2_heat_w * dt, dt)
        self._tick += 1
        self._update_truth(te, tyre_t, v_start)

    # ------------------------------------------------------------------ helpers
    def _shift(self, inputs: PlantInputs) -> None:
        """Move the forks and (dis)engage the gears they reach or leave."""
        b1, b2 = self._branches
        rails = self._rails
        rails.step(
            inputs,
            (b1.w, b2.w),
            (b1.m, b2.m),
            self._driveline.ww,
            self.faults.sync_fail_rails,
        )
        dl = self._driveline
        for b, cone, gear in zip(self._branches, rails.cone_ratio, rails.gears, strict=True):
            if cone != b.nc:
                b.nc = cone
                b.cone_c = 0.0  # a cone pressed anew builds from nothing
                dl.invalidate()  # a cone pressed or released: explicit torques change
            if gear != b.gear:  # dogs in or out: the structure changes (engage invalidates)
                ratio = self._gear_ratio[gear] if gear else 0.0
                eta = self._gear_eta[gear] if gear else 1.0
                self._books.sync += dl.engage(b, gear, ratio, eta)
        self._update_state_truth()  # the forks moved

    def _update_state_truth(self) -> None:
        """The truth of the discrete state (locks, gears, forks), written when it changed."""
        tr = self.truth
        dl = self._driveline
        self._truth_events = dl.events
        b1, b2 = self._branches
        tr.clutch1_locked = 1 if b1.locked else 0
        tr.clutch2_locked = 1 if b2.locked else 0
        tr.wheel_slip_limited = 0 if dl.lt or (dl.kc != 0.0 and not dl.tsat) else 1
        tr.shaft1_gear = b1.gear
        tr.shaft2_gear = b2.gear
        pos = self._rails.pos
        tr.rail1_position_mm = pos[0]
        tr.rail2_position_mm = pos[1]
        tr.rail3_position_mm = pos[2]
        tr.rail4_position_mm = pos[3]

    def _update_truth(self, te: float, tyre_t: float, v_start: float) -> None:
        """The truth record after a step: engine torque ``te``, tyre torque ``tyre_t``, speed at
        the step's start ``v_start``; the rest is read from the components."""
        dl = self._driveline
        if dl.events != self._truth_events:
            self._update_state_truth()
        tr = self.truth
        b1, b2 = self._branches
        r = self._r
        we = dl.we
        ww = dl.ww
        wb = dl.wb
        dt = self.dt_s
        tr.time_s = self._tick * dt
        v = wb * r
        tr.vehicle_speed_mps = v
        accel = self._accel = dl.a_b * r
        tr.vehicle_accel_mps2 = accel
        tr.distance_m += 0.5 * (v + v_start) * dt
        tr.engine_speed_rpm = we * RPM_PER_RAD_S
        tr.engine_torque_nm = te
        tr.shaft1_speed_rpm = b1.w * RPM_PER_RAD_S
        tr.shaft2_speed_rpm = b2.w * RPM_PER_RAD_S
        # the gear carrying the drive: a clutch "transmits" while it is locked or has
        # capacity; of two, the one carrying more torque
        g1 = b1.gear
        g2 = b2.gear
        t1 = b1.t
        t2 = b2.t
        cap1 = b1.cap
        cap2 = b2.cap
        gear = 0
        if g1 != 0 and (b1.locked or cap1 > 1.0):
            gear = g1
            if g2 != 0 and (b2.locked or cap2 > 1.0) and not abs(t1) >= abs(t2):
                gear = g2
        elif g2 != 0 and (b2.locked or cap2 > 1.0):
            gear = g2
        tr.gear = gear
        tr.clutch1_torque_nm = t1
        tr.clutch2_torque_nm = t2
        tr.clutch1_capacity_nm = cap1
        tr.clutch2_capacity_nm = cap2
        n1 = b1.n
        n2 = b2.n
        tr.clutch1_slip_rpm = (we - (n1 * ww if n1 != 0.0 else b1.w)) * RPM_PER_RAD_S
        tr.clutch2_slip_rpm = (we - (n2 * ww if n2 != 0.0 else b2.w)) * RPM_PER_RAD_S
        tr.clutch1_slip_power_w = b1.q / dt
        tr.clutch2_slip_power_w = b2.q / dt
        tr.clutch1_energy_j = b1.slip_j
        tr.clutch2_energy_j = b2.slip_j
        th = self._thermal
        tr.clutch1_temp_c = th.clutch1_c
        tr.clutch2_temp_c = th.clutch2_c
        cones = dl.tau_cones
        tr.synchro_torque_nm = cones
        if dl.kc != 0.0:  # compliant: what the half-shafts pass on to the wheels
            tr.wheel_torque_nm = dl.ft
            tr.halfshaft_twist_rad = dl.th
        else:
            tr.wheel_torque_nm = b1.e * n1 * b1.m + b2.e * n2 * b2.m + cones
        tr.tractive_force_n = tyre_t / r
        sign = 1.0 if wb > 0.0 else -1.0 if wb < 0.0 else 0.0
        road = self._road
        brake_f = road.brake_f
        tr.resistance_force_n = sign * road.roll_f + (road.aero_t + road.grav_t) / r
        if dl.lk:
            # standstill: the road holds what the car pushes, rolling resistance first
            held = dl.tk / r
            brake = abs(held) - road.static_roll_n
            tr.brake_force_n = math.copysign(min(max(brake, 0.0), brake_f), held)
        else:
            tr.brake_force_n = sign * brake_f
        tr.fuel_cut = 1 if self._engine.fuel_cut else 0
        tr.engine_energy_j = self._books.engine
