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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from plant.engine import Engine
from plant.errors import PlantConfigError
from plant.hydraulics import PressureActuator
from plant.interface import RAIL_GEARS, ActuatorFaults, PlantInputs, Sensors, Truth
from plant.params import VehicleParams
from plant.sensing import fill_sensors
from plant.synchro import advance_fork, cone_pressing
from plant.thermal import ClutchThermal

__all__ = ["RAD_S_PER_RPM", "RPM_PER_RAD_S", "EnergyLedger", "Plant"]

RPM_PER_RAD_S = 30.0 / math.pi
RAD_S_PER_RPM = math.pi / 30.0
_BIG = 1e30


@dataclass(frozen=True)
class EnergyLedger:
    """Energy booked since the start (J); the balance
    ``engine_j = kinetic_j - kinetic_start_j + potential_j + losses_j`` closes to round-off.

    ``engine_j`` is the crank work (negative while the engine drags), ``potential_j`` the work
    against gravity, the other terms each loss: clutch slip (incl. open-clutch drag), gear
    mesh, synchroniser cones, free-shaft drag, tyre slip, rolling, brakes, air, and the rare
    stop of an engine driven backwards."""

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
        )

    @property
    def residual_j(self) -> float:
        """What the balance fails to explain (should be round-off)."""
        return self.engine_j - (
            self.kinetic_j - self.kinetic_start_j + self.potential_j + self.losses_j
        )


class Plant:
    """The whole car, stepped at a fixed ``dt_s``; see the module docstring for the model."""

    __slots__ = (
        "_accel",
        "_act1",
        "_act2",
        "_band_mm",
        "_brake_gain",
        "_cap1",
        "_cap2",
        "_cap_t",
        "_cd",
        "_cone1",
        "_cone2",
        "_cone_max",
        "_cone_rail",
        "_cos",
        "_cs",
        "_d1",
        "_d2",
        "_dk",
        "_dt_dir",
        "_e1",
        "_e2",
        "_e_aero",
        "_e_brake",
        "_e_c1",
        "_e_c2",
        "_e_drag",
        "_e_engine",
        "_e_mesh",
        "_e_pot",
        "_e_roll",
        "_e_stop",
        "_e_sync",
        "_e_tyre",
        "_end_mm",
        "_engaged_mm",
        "_engine",
        "_eta1",
        "_eta2",
        "_ew",
        "_f0",
        "_f1",
        "_f2",
        "_fork_step",
        "_gear1",
        "_gear2",
        "_gear_eta",
        "_gear_ratio",
        "_grade",
        "_grav_t",
        "_inputs",
        "_j1",
        "_j2",
        "_jb",
        "_je",
        "_jw",
        "_k_air",
        "_k_gain",
        "_kin_start",
        "_kiss",
        "_l1",
        "_l2",
        "_line",
        "_line_nom",
        "_lk",
        "_lt",
        "_m1",
        "_m2",
        "_mass_g",
        "_mu_coef",
        "_mu_default",
        "_n1",
        "_n2",
        "_normal",
        "_pump_inv",
        "_r",
        "_rail_pos",
        "_release_nm",
        "_sensor_tick",
        "_sensors",
        "_sin",
        "_sync_fail_none",
        "_sync_mm",
        "_sync_thr",
        "_t1",
        "_t2",
        "_thermal",
        "_tick",
        "_w1",
        "_w2",
        "_wb",
        "_we",
        "_ww",
        "dt_s",
        "faults",
        "params",
        "truth",
    )

    def __init__(self, params: VehicleParams, dt_s: float = 0.001) -> None:
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) or not 0.0 < dt_s <= 0.01:
            raise PlantConfigError(f"{params.source}: dt_s: must be in (0, 0.01] s, got {dt_s!r}")
        self.params = params
        self.dt_s = float(dt_s)
        self._tick = 0
        body = params.body
        self._r = body.wheel_radius_m
        self._mass_g = body.mass_kg * body.gravity_mps2
        self._jb = body.rotating_mass_factor * body.mass_kg * self._r**2
        self._jw = body.driven_wheel_inertia_kgm2
        self._je = params.engine.inertia_kgm2
        self._j1 = params.gearbox.shaft1_inertia_kgm2
        self._j2 = params.gearbox.shaft2_inertia_kgm2
        self._k_air = 0.5 * body.air_density_kg_m3 * body.drag_coefficient * body.frontal_area_m2
        self._f0 = body.rolling_f0
        self._f1 = body.rolling_f1_h_per_km
        self._f2 = body.rolling_f2_h2_per_km2
        self._mu_coef = body.drive_axle_load_coef
        self._mu_default = body.adhesion
        self._grade = math.nan
        self._sin = 0.0
        self._cos = 1.0
        self._normal = self._mass_g
        self._grav_t = 0.0

        self._engine = Engine(params.engine, self.dt_s)
        cl = params.clutches
        self._act1 = PressureActuator(cl.dead_time_s, cl.lag_s, self.dt_s)
        self._act2 = PressureActuator(cl.dead_time_s, cl.lag_s, self.dt_s)
        self._k_gain = cl.torque_gain_nm_per_bar
        self._kiss = cl.kiss_pressure_bar
        self._cd = cl.drag_nm_per_rad_s
        self._line_nom = cl.line_pressure_bar
        self._pump_inv = 1.0 / (cl.pump_full_speed_rpm * RAD_S_PER_RPM)
        self._cs = params.gearbox.shaft_drag_nm_per_rad_s
        self._gear_ratio = {g: params.overall_ratio(g) for g in (1, 2, 3, 4, 5, 6, -1)}
        self._gear_eta = {g: params.gear_efficiency(g) for g in (1, 2, 3, 4, 5, 6, -1)}

        sy = params.synchronisers
        self._fork_step = sy.fork_speed_mm_per_s * self.dt_s
        self._band_mm = sy.neutral_band_mm
        self._sync_mm = sy.sync_point_mm
        self._engaged_mm = sy.engaged_mm
        self._end_mm = sy.end_stop_mm
        self._sync_thr = sy.sync_speed_threshold_rpm * RAD_S_PER_RPM
        self._cone_max = sy.cone_torque_nm
        self._release_nm = sy.dog_release_torque_nm
        self._sync_fail_none: frozenset[int] = frozenset()
        self._rail_pos = [0.0, 0.0, 0.0, 0.0]
        self._cone_rail = [False, False, False, False]
        self._cone1 = 0.0
        self._cone2 = 0.0
        self._brake_gain = params.brakes.force_per_bar_n
        self._thermal = ClutchThermal(cl, params.thermal)

        # state: idling engine, standstill, neutral, clutches open; free shafts at the speed
        # where open-clutch drag balances bearing drag
        self._we = params.engine.idle_rpm * RAD_S_PER_RPM
        shaft = self._we * self._cd / (self._cd + self._cs) if self._cd > 0.0 else 0.0
        self._w1 = shaft
        self._w2 = shaft
        self._ww = 0.0
        self._wb = 0.0
        self._l1 = False
        self._l2 = False
        self._lt = True
        self._lk = True
        self._d1 = 1.0
        self._d2 = 1.0
        self._dt_dir = 1.0
        self._dk = 1.0
        self._n1 = 0.0
        self._n2 = 0.0
        self._gear1 = 0
        self._gear2 = 0
        self._eta1 = 1.0
        self._eta2 = 1.0
        self._e1 = 1.0
        self._e2 = 1.0
        self._ew = 0
        self._m1 = 0.0
        self._m2 = 0.0
        self._t1 = 0.0
        self._t2 = 0.0
        self._accel = 0.0
        self._cap1 = 0.0
        self._cap2 = 0.0
        self._cap_t = 0.0
        self._line = self._line_nom
        self._reset_ledger()
        self._kin_start = self.kinetic_energy_j()
        self.faults = ActuatorFaults()
        self.truth = Truth()
        self._sensors = Sensors()
        self._sensor_tick = -1
        self._inputs = PlantInputs()
        self._update_truth(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)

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
        wb = speed_kmh / 3.6 / self._r
        self._wb = wb
        self._ww = wb
        self._lt = True
        self._lk = wb == 0.0
        self._dk = 1.0 if wb >= 0.0 else -1.0
        if gear:
            if gear not in self._gear_ratio:
                raise ValueError(f"no such gear: {gear}")
            for rail, (neg, pos) in enumerate(RAIL_GEARS):
                if gear in (neg, pos):
                    self._rail_pos[rail] = fork_mm if gear == pos else -fork_mm
                    break
            shaft = 1 if gear in (1, 3, 5, -1) else 2
            act = self._act1 if shaft == 1 else self._act2
            act.pressure_bar = clutch_pressure_bar
            act._buf[:] = [clutch_pressure_bar] * len(act._buf)
            self._engage(shaft, gear)
            ratio = self._gear_ratio[gear]
            self._we = ratio * wb
            if shaft == 1:
                self._l1 = True
                self._w1 = self._we
            else:
                self._l2 = True
                self._w2 = self._we
        self._reset_ledger()
        self._kin_start = self.kinetic_energy_j()
        self._update_truth(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, wb * self._r)

    def kinetic_energy_j(self) -> float:
        """Kinetic energy of all bodies (J)."""
        return 0.5 * (
            self._je * self._we**2
            + self._j1 * self._w1**2
            + self._j2 * self._w2**2
            + self._jw * self._ww**2
            + self._jb * self._wb**2
        )

    def energy_ledger(self) -> EnergyLedger:
        """Energy booked so far, for balance checks and metrics."""
        return EnergyLedger(
            engine_j=self._e_engine,
            kinetic_j=self.kinetic_energy_j(),
            kinetic_start_j=self._kin_start,
            potential_j=self._e_pot,
            clutch1_j=self._e_c1,
            clutch2_j=self._e_c2,
            mesh_j=self._e_mesh,
            synchro_j=self._e_sync,
            shaft_drag_j=self._e_drag,
            tyre_j=self._e_tyre,
            rolling_j=self._e_roll,
            brake_j=self._e_brake,
            aero_j=self._e_aero,
            stop_j=self._e_stop,
        )

    # ------------------------------------------------------------------ one step
    def step(self, inputs: PlantInputs) -> None:
        """Advance the plant by one ``dt_s`` under ``inputs``."""
        dt = self.dt_s
        faults = self.faults
        self._inputs = inputs
        we = self._we
        w1 = self._w1
        w2 = self._w2
        ww = self._ww
        wb = self._wb
        r = self._r

        # --- hydraulics: dead time, lag, line pressure (engine-driven pump) ---
        pump = we * self._pump_inv
        if pump > 1.0:
            pump = 1.0
        elif pump < 0.0:
            pump = 0.0
        line = self._line_nom * faults.line_pressure_factor * pump
        self._line = line
        p1 = self._act1.update(inputs.clutch1_pressure_cmd_bar, line, faults.clutch1_stuck)
        p2 = self._act2.update(inputs.clutch2_pressure_cmd_bar, line, faults.clutch2_stuck)
        kiss = self._kiss
        cap1 = (p1 - kiss) * self._k_gain * faults.clutch1_capacity_factor if p1 > kiss else 0.0
        cap2 = (p2 - kiss) * self._k_gain * faults.clutch2_capacity_factor if p2 > kiss else 0.0
        if cap1 < 0.0:
            cap1 = 0.0
        if cap2 < 0.0:
            cap2 = 0.0
        self._cap1 = cap1
        self._cap2 = cap2

        # --- engine torque at the crank ---
        te = self._engine.update(
            we * RPM_PER_RAD_S,
            inputs.pedal_pct,
            inputs.engine_intervention,
            inputs.engine_torque_request_nm,
        )

        # --- road: grade, adhesion, brake, resistances (as torques at the wheel) ---
        if inputs.grade_pct != self._grade:
            self._set_grade(inputs.grade_pct)
        normal = self._normal
        adhesion = inputs.adhesion
        mu = self._mu_default if adhesion is None else adhesion
        cap_t = mu * self._mu_coef * normal * r
        self._cap_t = cap_t
        brake_f = self._brake_gain * inputs.brake_pressure_bar
        grip_f = mu * normal
        if brake_f > grip_f:  # ABS: the brakes cannot decelerate beyond the tyres' grip
            brake_f = grip_f
        elif brake_f < 0.0:
            brake_f = 0.0
        v = wb * r
        speed_kmh = (v if v >= 0.0 else -v) * 3.6
        roll_f = (self._f0 + (self._f1 + self._f2 * speed_kmh) * speed_kmh) * normal
        kin_k = (roll_f + brake_f) * r
        cap_k = (self._f0 * normal + brake_f) * r
        aero_t = self._k_air * v * (v if v >= 0.0 else -v) * r
        tau_b = -self._grav_t - aero_t

        # --- shift rails (only those moving or synchronising) ---
        pos = self._rail_pos
        cone_rail = self._cone_rail
        if (
            inputs.rail1_target_mm != pos[0]
            or inputs.rail2_target_mm != pos[1]
            or inputs.rail3_target_mm != pos[2]
            or inputs.rail4_target_mm != pos[3]
            or cone_rail[0]
            or cone_rail[1]
            or cone_rail[2]
            or cone_rail[3]
        ):
            self._step_rails(inputs)
            w1 = self._w1
            w2 = self._w2

        # --- explicit torques on the free shafts and the wheel node ---
        n1 = self._n1
        n2 = self._n2
        j1 = self._j1
        j2 = self._j2
        cs = self._cs
        tau1 = -cs * w1 if n1 == 0.0 else 0.0
        tau2 = -cs * w2 if n2 == 0.0 else 0.0
        tau_w0 = 0.0
        tc1 = 0.0
        tc2 = 0.0
        nc1 = self._cone1
        if nc1 != 0.0:
            dw = w1 - nc1 * ww
            tc1 = (dw if dw >= 0.0 else -dw) * j1 / dt
            if tc1 > self._cone_max:
                tc1 = self._cone_max
            if dw > 0.0:
                tc1 = -tc1
            tau1 += tc1
            tau_w0 -= nc1 * tc1
        nc2 = self._cone2
        if nc2 != 0.0:
            dw = w2 - nc2 * ww
            tc2 = (dw if dw >= 0.0 else -dw) * j2 / dt
            if tc2 > self._cone_max:
                tc2 = self._cone_max
            if dw > 0.0:
                tc2 = -tc2
            tau2 += tc2
            tau_w0 -= nc2 * tc2

        # --- solve the chain (see module docstring) ---
        je = self._je
        jw = self._jw
        jb = self._jb
        cd = self._cd
        l1 = self._l1
        l2 = self._l2
        lt = self._lt
        lk = self._lk
        e1 = self._e1
        e2 = self._e2
        flips = 0
        t1 = t2 = ft = tk = tt = a_e = a_w = a_b = a1 = a2 = m1 = m2 = 0.0
        t1s = t2s = fk = 0.0
        ew = 0
        for _ in range(12):
            jE = je
            tE = te
            jW = jw
            tW = tau_w0
            if n1 != 0.0:
                jW += e1 * n1 * n1 * j1
            if l1:
                if n1 == 0.0:
                    jE += j1
                    tE += tau1
            else:
                s = we - (n1 * ww if n1 != 0.0 else w1)
                t1 = (cap1 if s > 0.0 else -cap1 if s < 0.0 else self._d1 * cap1) + cd * s
                tE -= t1
                if n1 != 0.0:
                    tW += e1 * n1 * t1
                else:
                    t1s = tau1 + t1
            if n2 != 0.0:
                jW += e2 * n2 * n2 * j2
            if l2:
                if n2 == 0.0:
                    jE += j2
                    tE += tau2
            else:
                s = we - (n2 * ww if n2 != 0.0 else w2)
                t2 = (cap2 if s > 0.0 else -cap2 if s < 0.0 else self._d2 * cap2) + cd * s
                tE -= t2
                if n2 != 0.0:
                    tW += e2 * n2 * t2
                else:
                    t2s = tau2 + t2
            if l1 and n1 != 0.0:
                ew = 1
                jW += e1 * n1 * n1 * jE
                tW += e1 * n1 * tE
            elif l2 and n2 != 0.0:
                ew = 2
                jW += e2 * n2 * n2 * jE
                tW += e2 * n2 * tE
            else:
                ew = 0
            if lt:
                jB = jb + jW
                tB = tau_b + tW
            else:
                s = ww - wb
                ft = cap_t if s > 0.0 else -cap_t if s < 0.0 else self._dt_dir * cap_t
                tW -= ft
                tB = tau_b + ft
                jB = jb
            if lk:
                a_b = 0.0
                tk = tB
            else:
                fk = kin_k if wb > 0.0 else -kin_k if wb < 0.0 else self._dk * kin_k
                a_b = (tB - fk) / jB
            if lt:
                a_w = a_b
                tt = tW - jW * a_w
            else:
                a_w = tW / jW
            if ew == 1:
                a_e = n1 * a_w
                t1 = tE - jE * a_e
            elif ew == 2:
                a_e = n2 * a_w
                t2 = tE - jE * a_e
            else:
                a_e = tE / jE
            if n1 != 0.0:
                a1 = n1 * a_w
            elif l1:
                a1 = a_e
                t1 = j1 * a_e - tau1
            else:
                a1 = t1s / j1
            if n2 != 0.0:
                a2 = n2 * a_w
            elif l2:
                a2 = a_e
                t2 = j2 * a_e - tau2
            else:
                a2 = t2s / j2

            # locked elements that cannot carry what they must: unlock the worst
            worst = 1.0
            which = 0
            if l1:
                x = (t1 if t1 >= 0.0 else -t1) / (cap1 + 1e-9)
                if x > worst:
                    worst = x
                    which = 1
            if l2:
                x = (t2 if t2 >= 0.0 else -t2) / (cap2 + 1e-9)
                if x > worst:
                    worst = x
                    which = 2
            if lt:
                x = (tt if tt >= 0.0 else -tt) / (cap_t + 1e-9)
                if x > worst:
                    worst = x
                    which = 3
            if lk:
                x = (tk if tk >= 0.0 else -tk) / (cap_k + 1e-9)
                if x > worst:
                    worst = x
                    which = 4
            if which:
                if which == 1:
                    l1 = False
                    self._d1 = 1.0 if t1 > 0.0 else -1.0
                elif which == 2:
                    l2 = False
                    self._d2 = 1.0 if t2 > 0.0 else -1.0
                elif which == 3:
                    lt = False
                    self._dt_dir = 1.0 if tt > 0.0 else -1.0
                else:
                    lk = False
                    self._dk = 1.0 if tk > 0.0 else -1.0
                continue

            # mesh efficiency by the direction of the power through each engaged gear
            if n1 != 0.0:
                m1 = t1 - j1 * a1
                pw = m1 * (w1 if w1 != 0.0 else a1)
                want = self._eta1 if pw >= 0.0 else 1.0 / self._eta1
                if want != e1 and flips < 2:
                    e1 = want
                    flips += 1
                    continue
            else:
                m1 = 0.0
            if n2 != 0.0:
                m2 = t2 - j2 * a2
                pw = m2 * (w2 if w2 != 0.0 else a2)
                want = self._eta2 if pw >= 0.0 else 1.0 / self._eta2
                if want != e2 and flips < 2:
                    e2 = want
                    flips += 1
                    continue
            else:
                m2 = 0.0
            break

        # --- integrate (semi-implicit Euler; locked bodies follow their constraint exactly) ---
        wb_new = wb + a_b * dt if not lk else 0.0
        ww_new = wb_new if lt else ww + a_w * dt
        if ew == 1:
            we_new = n1 * ww_new
        elif ew == 2:
            we_new = n2 * ww_new
        else:
            we_new = we + a_e * dt
        stop = 0.0
        if we_new < 0.0 and ew == 0:  # an engine cannot turn backwards
            stop = 0.5 * je * we_new * we_new
            we_new = 0.0
        if n1 != 0.0:
            w1_new = n1 * ww_new
        elif l1:
            w1_new = we_new
        else:
            w1_new = w1 + a1 * dt
        if n2 != 0.0:
            w2_new = n2 * ww_new
        elif l2:
            w2_new = we_new
        else:
            w2_new = w2 + a2 * dt

        # --- energy, with mid-step speeds (exact for this integrator) ---
        wem = 0.5 * (we + we_new)
        w1m = 0.5 * (w1 + w1_new)
        w2m = 0.5 * (w2 + w2_new)
        wwm = 0.5 * (ww + ww_new)
        wbm = 0.5 * (wb + wb_new)
        self._e_engine += te * wem * dt
        q1 = 0.0 if l1 else t1 * (wem - (n1 * wwm if n1 != 0.0 else w1m)) * dt
        q2 = 0.0 if l2 else t2 * (wem - (n2 * wwm if n2 != 0.0 else w2m)) * dt
        self._e_mesh += ((1.0 - e1) * m1 * w1m + (1.0 - e2) * m2 * w2m) * dt
        if nc1 != 0.0 or nc2 != 0.0:
            self._e_sync -= (tc1 * (w1m - nc1 * wwm) + tc2 * (w2m - nc2 * wwm)) * dt
        self._e_drag += (
            cs * ((w1 * w1m if n1 == 0.0 else 0.0) + (w2 * w2m if n2 == 0.0 else 0.0)) * dt
        )
        if not lt:
            self._e_tyre += ft * (wwm - wbm) * dt
        if not lk:
            self._e_roll += fk * wbm * dt * (roll_f * r / kin_k if kin_k > 0.0 else 1.0)
            self._e_brake += fk * wbm * dt * (brake_f * r / kin_k if kin_k > 0.0 else 0.0)
        self._e_aero += aero_t * wbm * dt
        self._e_pot += self._grav_t * wbm * dt
        self._e_stop += stop

        self._we = we_new
        self._w1 = w1_new
        self._w2 = w2_new
        self._ww = ww_new
        self._wb = wb_new
        self._e1 = e1
        self._e2 = e2
        self._ew = ew
        self._m1 = m1
        self._m2 = m2
        self._t1 = t1
        self._t2 = t2
        self._accel = a_b * r

        # --- slipping elements whose slip crossed zero: lock (momentum-conserving merge) ---
        self._l1 = l1
        self._l2 = l2
        self._lt = lt
        self._lk = lk
        if not lk and (wb if wb != 0.0 else self._dk) * wb_new <= 0.0:
            self._lock_ground(brake_f > 0.0)
        if not lt:
            s_old = ww - wb
            if (s_old if s_old != 0.0 else self._dt_dir) * (self._ww - self._wb) <= 0.0:
                self._lock_tyre()
        if not l1 and cap1 > 0.0 and not (n1 != 0.0 and self._l2 and n2 != 0.0):
            s_old = we - (n1 * ww if n1 != 0.0 else w1)
            s_new = self._we - (n1 * self._ww if n1 != 0.0 else self._w1)
            if (s_old if s_old != 0.0 else self._d1) * s_new <= 0.0:
                q1 += self._lock_clutch(1)
        if not l2 and cap2 > 0.0 and not (n2 != 0.0 and self._l1 and n1 != 0.0):
            s_old = we - (n2 * ww if n2 != 0.0 else w2)
            s_new = self._we - (n2 * self._ww if n2 != 0.0 else self._w2)
            if (s_old if s_old != 0.0 else self._d2) * s_new <= 0.0:
                q2 += self._lock_clutch(2)
        self._e_c1 += q1
        self._e_c2 += q2

        self._thermal.update(q1 + faults.clutch1_heat_w * dt, q2 + faults.clutch2_heat_w * dt, dt)
        self._tick += 1
        self._update_truth(te, q1 / dt, q2 / dt, tt if lt else ft, tk, roll_f, aero_t, brake_f, v)

    # ------------------------------------------------------------------ helpers
    def _reset_ledger(self) -> None:
        self._e_engine = 0.0
        self._e_pot = 0.0
        self._e_c1 = 0.0
        self._e_c2 = 0.0
        self._e_mesh = 0.0
        self._e_sync = 0.0
        self._e_drag = 0.0
        self._e_tyre = 0.0
        self._e_roll = 0.0
        self._e_brake = 0.0
        self._e_aero = 0.0
        self._e_stop = 0.0

    def _set_grade(self, grade_pct: float) -> None:
        self._grade = grade_pct
        theta = math.atan(grade_pct * 0.01)
        self._sin = math.sin(theta)
        self._cos = math.cos(theta)
        self._normal = self._mass_g * self._cos
        self._grav_t = self._mass_g * self._sin * self._r

    def _engine_core(self) -> float:
        """Inertia locked to the crank: engine plus free shafts whose clutch is locked."""
        j = self._je
        if self._l1 and self._n1 == 0.0:
            j += self._j1
        if self._l2 and self._n2 == 0.0:
            j += self._j2
        return j

    def _geared_ratio(self) -> float:
        """Ratio of the engaged gear whose clutch is locked (engine rigid with wheels), or 0."""
        if self._l1 and self._n1 != 0.0:
            return self._n1
        if self._l2 and self._n2 != 0.0:
            return self._n2
        return 0.0

    def _wheel_core(self) -> float:
        """Inertia at the wheel node: the node plus the shafts geared to it."""
        return self._jw + self._j1 * self._n1 * self._n1 + self._j2 * self._n2 * self._n2

    def _set_engine_speed(self, we: float) -> None:
        """Give the engine and the free shafts locked to it the speed ``we``."""
        self._we = we
        if self._l1 and self._n1 == 0.0:
            self._w1 = we
        if self._l2 and self._n2 == 0.0:
            self._w2 = we

    def _set_wheel_speed(self, ww: float) -> None:
        """Give the wheel node ``ww`` and all that is geared or locked to it (body, engine)."""
        self._ww = ww
        if self._lt:
            self._wb = ww
        if self._n1 != 0.0:
            self._w1 = self._n1 * ww
        if self._n2 != 0.0:
            self._w2 = self._n2 * ww
        ratio = self._geared_ratio()
        if ratio != 0.0:
            self._set_engine_speed(ratio * ww)

    def _wheel_side(self) -> float:
        """Inertia of everything locked to the wheel node, at the wheel (inf if on the ground)."""
        j = self._wheel_core()
        ratio = self._geared_ratio()
        if ratio != 0.0:
            j += self._engine_core() * ratio * ratio
        if self._lt:
            j = math.inf if self._lk else j + self._jb
        return j

    def _lock_ground(self, braking: bool) -> None:
        before = self.kinetic_energy_j()
        self._lk = True
        self._wb = 0.0
        if self._lt:
            self._set_wheel_speed(0.0)
        lost = before - self.kinetic_energy_j()
        if braking:
            self._e_brake += lost
        else:
            self._e_roll += lost

    def _lock_tyre(self) -> None:
        """Tyre grips again: wheel side and body merge at their common momentum speed."""
        before = self.kinetic_energy_j()
        side = self._wheel_side()  # tyre still slipping here: the wheel side without the body
        if self._lk:
            common = 0.0
        else:
            common = (side * self._ww + self._jb * self._wb) / (side + self._jb)
        self._lt = True
        self._wb = common
        self._set_wheel_speed(common)
        self._e_tyre += before - self.kinetic_energy_j()

    def _lock_clutch(self, k: int) -> float:
        """Lock clutch ``k`` at the common momentum speed; return the (dissipated) snap energy."""
        before = self.kinetic_energy_j()
        n = self._n1 if k == 1 else self._n2
        if n != 0.0:
            # engine side meets wheel side through the gear, in wheel coordinates
            j_engine = self._engine_core() * n * n
            j_wheel = self._wheel_side()
            w_engine = self._we / n
            if math.isinf(j_wheel):
                common = self._ww
            else:
                common = (j_engine * w_engine + j_wheel * self._ww) / (j_engine + j_wheel)
            if k == 1:
                self._l1 = True
            else:
                self._l2 = True
            self._set_wheel_speed(common)
        else:
            # a free shaft meets the engine side (which may be geared to the wheels)
            j_shaft = self._j1 if k == 1 else self._j2
            w_shaft = self._w1 if k == 1 else self._w2
            j_engine = self._engine_core()
            ratio = self._geared_ratio()
            if ratio != 0.0:
                j_engine += self._wheel_side_without_engine() / (ratio * ratio)
            if math.isinf(j_engine):
                common = self._we
            else:
                common = (j_shaft * w_shaft + j_engine * self._we) / (j_shaft + j_engine)
            if k == 1:
                self._l1 = True
            else:
                self._l2 = True
            if ratio != 0.0:
                self._set_wheel_speed(common / ratio)
            else:
                self._set_engine_speed(common)
        return before - self.kinetic_energy_j()

    def _wheel_side_without_engine(self) -> float:
        j = self._wheel_core()
        if self._lt:
            j = math.inf if self._lk else j + self._jb
        return j

    def _step_rails(self, inputs: PlantInputs) -> None:
        """Move the forks, run the synchronisers, and (dis)engage gears."""
        pos = self._rail_pos
        targets = (
            inputs.rail1_target_mm,
            inputs.rail2_target_mm,
            inputs.rail3_target_mm,
            inputs.rail4_target_mm,
        )
        failing = self.faults.sync_fail_rails or self._sync_fail_none
        sync_mm = self._sync_mm
        engaged_mm = self._engaged_mm
        ww = self._ww
        cones = [0.0, 0.0]
        for rail in range(4):
            target = targets[rail]
            here = pos[rail]
            if target == here and not self._cone_rail[rail]:
                continue
            shaft_speed = self._w1 if rail < 2 else self._w2
            neg_gear, pos_gear = RAIL_GEARS[rail]
            gear_t = pos_gear if target > 0.0 else neg_gear if target < 0.0 else 0
            blocked = False
            if gear_t != 0:
                if (rail + 1) in failing:
                    blocked = True
                else:
                    dw = shaft_speed - self._gear_ratio[gear_t] * ww
                    blocked = (dw if dw >= 0.0 else -dw) > self._sync_thr
            gear_here = pos_gear if here > 0.0 else neg_gear
            held = False
            if gear_here != 0 and (here >= engaged_mm or here <= -engaged_mm):
                mesh = self._m1 if rail < 2 else self._m2
                held = (mesh if mesh >= 0.0 else -mesh) > self._release_nm
            other = pos[rail ^ 1]
            limit = self._band_mm if (other > self._band_mm or other < -self._band_mm) else _BIG
            new = advance_fork(
                here,
                target,
                self._fork_step,
                sync_mm=sync_mm,
                engaged_mm=engaged_mm,
                end_mm=self._end_mm,
                limit_mm=limit,
                blocked=blocked,
                held_in=held,
            )
            pos[rail] = new
            pressing = gear_t != 0 and cone_pressing(new, target, sync_mm, engaged_mm)
            self._cone_rail[rail] = pressing
            if pressing:
                cones[0 if rail < 2 else 1] = self._gear_ratio[gear_t]
        self._cone1 = cones[0]
        self._cone2 = cones[1]
        self._engage(1, self._engaged_gear(0, 1))
        self._engage(2, self._engaged_gear(2, 3))

    def _engaged_gear(self, rail_a: int, rail_b: int) -> int:
        engaged_mm = self._engaged_mm
        for rail in (rail_a, rail_b):
            x = self._rail_pos[rail]
            if x >= engaged_mm:
                return RAIL_GEARS[rail][1]
            if x <= -engaged_mm:
                return RAIL_GEARS[rail][0]
        return 0

    def _engage(self, shaft: int, gear: int) -> None:
        current = self._gear1 if shaft == 1 else self._gear2
        if gear == current:
            return
        ratio = self._gear_ratio[gear] if gear else 0.0
        eta = self._gear_eta[gear] if gear else 1.0
        if shaft == 1:
            self._gear1 = gear
            self._n1 = ratio
            self._eta1 = eta
            self._e1 = eta
        else:
            self._gear2 = gear
            self._n2 = ratio
            self._eta2 = eta
            self._e2 = eta
        if gear == 0:
            return
        # dogs in: the (nearly synchronised) shaft takes the gear's speed; a shaft whose clutch
        # is locked drags the engine along, which the next solve sorts out through capacities
        before = self.kinetic_energy_j()
        locked = self._l1 if shaft == 1 else self._l2
        other_geared_lock = (
            (self._l2 and self._n2 != 0.0) if shaft == 1 else (self._l1 and self._n1 != 0.0)
        )
        if locked and other_geared_lock:
            # a second locked clutch on a second gear is impossible: that clutch slips now
            if shaft == 1:
                self._l1 = False
            else:
                self._l2 = False
            locked = False
        if shaft == 1:
            self._w1 = ratio * self._ww
        else:
            self._w2 = ratio * self._ww
        if locked:
            self._set_engine_speed(ratio * self._ww)
        self._e_sync += before - self.kinetic_energy_j()

    def _update_truth(
        self,
        te: float,
        slip_power1: float,
        slip_power2: float,
        tyre_t: float,
        ground_t: float,
        roll_f: float,
        aero_t: float,
        brake_f: float,
        v_start: float,
    ) -> None:
        tr = self.truth
        r = self._r
        we = self._we
        ww = self._ww
        tr.time_s = self._tick * self.dt_s
        v = self._wb * r
        tr.vehicle_speed_mps = v
        tr.vehicle_accel_mps2 = self._accel
        tr.distance_m += 0.5 * (v + v_start) * self.dt_s
        tr.engine_speed_rpm = we * RPM_PER_RAD_S
        tr.engine_torque_nm = te
        tr.shaft1_speed_rpm = self._w1 * RPM_PER_RAD_S
        tr.shaft2_speed_rpm = self._w2 * RPM_PER_RAD_S
        g1 = self._gear1
        g2 = self._gear2
        tr.shaft1_gear = g1
        tr.shaft2_gear = g2
        t1 = self._t1
        t2 = self._t2
        # a clutch "transmits" while it is locked or has capacity; of two, the one carrying more
        closed1 = g1 != 0 and (self._l1 or self._cap1 > 1.0)
        closed2 = g2 != 0 and (self._l2 or self._cap2 > 1.0)
        if closed1 and closed2:
            tr.gear = g1 if abs(t1) >= abs(t2) else g2
        elif closed1:
            tr.gear = g1
        elif closed2:
            tr.gear = g2
        else:
            tr.gear = 0
        tr.clutch1_torque_nm = t1
        tr.clutch2_torque_nm = t2
        tr.clutch1_capacity_nm = self._cap1
        tr.clutch2_capacity_nm = self._cap2
        tr.clutch1_locked = 1 if self._l1 else 0
        tr.clutch2_locked = 1 if self._l2 else 0
        tr.clutch1_slip_rpm = (
            we - (self._n1 * ww if self._n1 != 0.0 else self._w1)
        ) * RPM_PER_RAD_S
        tr.clutch2_slip_rpm = (
            we - (self._n2 * ww if self._n2 != 0.0 else self._w2)
        ) * RPM_PER_RAD_S
        tr.clutch1_slip_power_w = slip_power1
        tr.clutch2_slip_power_w = slip_power2
        tr.clutch1_energy_j = self._e_c1
        tr.clutch2_energy_j = self._e_c2
        th = self._thermal
        tr.clutch1_temp_c = th.clutch1_c
        tr.clutch2_temp_c = th.clutch2_c
        tr.wheel_torque_nm = self._e1 * self._n1 * self._m1 + self._e2 * self._n2 * self._m2
        tr.tractive_force_n = tyre_t / r
        vs = self._wb
        sign = 1.0 if vs > 0.0 else -1.0 if vs < 0.0 else 0.0
        tr.resistance_force_n = sign * roll_f + (aero_t + self._grav_t) / r
        if self._lk:
            # standstill: the road holds what the car pushes, rolling resistance first
            held = ground_t / r
            brake = abs(held) - self._f0 * self._normal
            tr.brake_force_n = math.copysign(min(max(brake, 0.0), brake_f), held)
        else:
            tr.brake_force_n = sign * brake_f
        tr.wheel_slip_limited = 0 if self._lt else 1
        pos = self._rail_pos
        tr.rail1_position_mm = pos[0]
        tr.rail2_position_mm = pos[1]
        tr.rail3_position_mm = pos[2]
        tr.rail4_position_mm = pos[3]
        tr.fuel_cut = 1 if self._engine.fuel_cut else 0
        tr.engine_energy_j = self._e_engine
