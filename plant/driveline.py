"""The coupled driveline: bodies, friction elements, and the solve of one step.

Bodies (rad/s): engine ``we`` (inertia ``je``), the two input shafts (one per
:class:`~plant.branch.GearboxBranch`), the driven-wheel node ``ww`` (``jw``) and the car body
``wb = v / r`` (``jb = δ·m·r²``).  Friction elements, each locked or slipping: the two clutches,
the tyre (capacity: the adhesion limit) and the ground (brakes + rolling resistance).  The paper's
"knots" (section 2.2.3) are the engine node, which divides the engine's torque between the
clutches, and the wheel node, which adds up what the branches deliver.

With locked elements merged the bodies form a chain ``road - body - wheel - engine - free
shafts``.  :meth:`Driveline.solve` goes up the chain (the inertias of the locked subtrees,
recomputed only when the structure changes: :meth:`_structure`; their torques: :meth:`_pass`)
and back down (accelerations and the torque each locked element must carry, the rest of
:meth:`_pass`).  A locked element that would need more than its capacity unlocks, the worst
first (:meth:`_settle`), and the chain is solved again; so is it when the power through a mesh
turns round (``η`` <-> ``1/η``, at most twice).

:meth:`integrate` then advances the speeds (semi-implicit Euler; locked bodies follow their
constraint exactly), and :meth:`lock_crossings` locks each slipping element whose slip crossed
zero within the step, merging its two sides at their common-momentum speed (an inelastic snap
whose small, always dissipative energy is booked to the element: :mod:`plant.snap`);
:meth:`engage` does the same when dogs go in.
"""

from __future__ import annotations

from plant.branch import GearboxBranch
from plant.ledger import EnergyBooks
from plant.road import Road
from plant.snap import set_engine_speed, snap_clutch, snap_ground, snap_tyre

__all__ = ["Driveline"]

#: Passes of the solve: each may unlock one element or turn one mesh efficiency round.
_MAX_PASSES = 12


class Driveline:
    """Speeds, lock states and the per-step torques and accelerations of the whole chain."""

    __slots__ = (
        "_coned",
        "_dragged",
        "_idle_gear",
        "_locked",
        "_meshed",
        "_pairs",
        "_pushing",
        "_stale",
        "a_b",
        "a_e",
        "a_w",
        "branches",
        "cc",
        "cs",
        "dk",
        "dt_dir",
        "events",
        "fk",
        "ft",
        "geared",
        "j_e",
        "j_w",
        "jb",
        "je",
        "jw",
        "kc",
        "kd",
        "kdd",
        "lk",
        "lt",
        "tau_cones",
        "th",
        "tk",
        "tsat",
        "tt",
        "wb",
        "wb0",
        "we",
        "we0",
        "ww",
        "ww0",
    )

    def __init__(
        self,
        je: float,
        jw: float,
        jb: float,
        branches: tuple[GearboxBranch, GearboxBranch],
        shaft_drag_nm_per_rad_s: float,
        halfshaft_k: float = 0.0,
        halfshaft_c: float = 0.0,
        dt: float = 0.0,
    ) -> None:
        self.je = je
        self.cs = shaft_drag_nm_per_rad_s
        """Bearing drag of a free input shaft (the gearbox's, the same for both)."""
        self.jw = jw
        self.jb = jb
        self.branches = branches
        self._pairs = ((branches[0], branches[1]), (branches[1], branches[0]))
        self.we = self.ww = self.wb = 0.0
        self.we0 = self.ww0 = self.wb0 = 0.0
        self.kc = halfshaft_k
        """Half-shaft stiffness (N·m/rad at the wheel); 0: the rigid driveline."""
        self.cc = halfshaft_c
        """Half-shaft damping (N·m·s/rad)."""
        self.kd = 0.5 * halfshaft_k * dt + halfshaft_c
        self.kdd = 0.5 * self.kd * dt
        """The implicit midpoint's gains: torque ``kc·θ + kd·s + kdd·Δa`` (see
        :meth:`_shaft_torque`)."""
        self.th = 0.0
        """Half-shaft twist (rad, wheel node ahead of the body)."""
        self.tsat = False
        """The half-shafts' torque is capped by adhesion (the tyres slip)."""
        self.lt = halfshaft_k == 0.0
        """Tyre locked (rolling without slip): the wheel node and the body are one body.
        Always False on a compliant driveline, where the half-shafts couple the two."""
        self.lk = True
        """Ground locked (standstill)."""
        self.dt_dir = 1.0
        self.dk = 1.0
        self.a_e = self.a_w = self.a_b = 0.0
        self.ft = self.tt = self.fk = self.tk = 0.0
        self.tau_cones = 0.0
        """The synchroniser cones' reaction on the wheel node in the last solve (N·m)."""
        self.geared: GearboxBranch | None = None
        """The branch whose clutch is locked on an engaged gear (engine rigid with the wheels)."""
        self.j_e = self.j_w = 0.0
        self.events = 0
        """Count of discrete changes (locks, gears, cones, mesh directions), for observers."""
        self._idle_gear: GearboxBranch | None = None
        self._dragged: tuple[GearboxBranch, ...] = ()
        """Free shafts without a cone: their explicit torque is the bearing drag alone."""
        self._coned: tuple[GearboxBranch, ...] = ()
        """Shafts whose synchroniser cone is pressed."""
        self._pushing: tuple[GearboxBranch, ...] = ()
        """Branches that put a torque on a node of their own (all but a clutch locked on an
        engaged gear, which is part of the wheel node's subtree)."""
        self._locked: tuple[GearboxBranch, ...] = ()
        """Branches whose clutch is locked."""
        self._meshed: tuple[GearboxBranch, ...] = ()
        """Branches with a gear engaged."""
        self._stale = True
        self.events += 1

    # ------------------------------------------------------------------ the solve
    def solve(self, te: float, road: Road) -> None:
        """Torques and accelerations for this step under engine torque ``te``."""
        if self._stale:
            self._structure()
        cs = self.cs
        for b in self._dragged:
            b.tau = -cs * b.w  # a free shaft's bearing drag (GearboxBranch.explicit_torque)
        tau_w0 = 0.0
        ww = self.ww
        for b in self._coned:
            tau_w0 += b.explicit_torque(ww)
        self.tau_cones = tau_w0
        if self._idle_gear is not None:
            self._idle_gear.t = 0.0
        if not self.lk:
            self.tk = 0.0
        flips = 0
        passes = _MAX_PASSES
        while passes:
            if self._stale:
                self._structure()
            self._pass(te, tau_w0, road)
            changed = self._settle(road, flips)
            if changed == 0:
                break
            flips += changed - 1  # 1: an element unlocked, 2: a mesh turned round
            passes -= 1

    def invalidate(self) -> None:
        """A lock, a gear, a cone or a mesh direction changed: the chain's structure (which
        shafts feel explicit torques, the inertias of the locked subtrees) needs computing."""
        self._stale = True
        self.events += 1

    def _structure(self) -> None:
        """What changes only with locks, gears, cones and mesh directions: the shafts that feel
        explicit torques (a free shaft's bearing drag, a pressed cone; an engaged shaft without
        a cone feels none), and the inertias of the locked subtrees: the engine node (engine +
        free shafts locked to it) and the wheel node (wheel + geared shafts + the engine subtree
        if a clutch locks it to a gear)."""
        j_e = self.je
        j_w = self.jw
        geared = idle_gear = None
        dragged = []
        coned = []
        for b in self.branches:
            n = b.n
            if b.nc != 0.0:
                coned.append(b)
            elif n == 0.0:
                dragged.append(b)
                b.tc = 0.0
            else:
                b.tau = b.tc = 0.0
            if n == 0.0:
                b.m = 0.0  # no gear, no mesh torque
            if n != 0.0:
                j_w += b.e * n * n * b.j
                if b.locked:
                    if geared is None:
                        geared = b
                    else:
                        idle_gear = b  # a second clutch locked on a second gear carries 0
            elif b.locked:
                j_e += b.j
        if geared is not None:
            n = geared.n
            j_w += geared.e * n * n * j_e
        self.j_e = j_e
        self.j_w = j_w
        self.geared = geared
        self._idle_gear = idle_gear
        self._dragged = tuple(dragged)
        self._coned = tuple(coned)
        branches = self.branches
        self._pushing = tuple(b for b in branches if not (b.locked and b.n != 0.0))
        self._locked = tuple(b for b in branches if b.locked)
        self._meshed = tuple(b for b in branches if b.n != 0.0)
        self._stale = False

    def _pass(self, te: float, tau_w0: float, road: Road) -> None:
        """One solve of the chain as it is locked now.

        Up the chain: the torque on the engine node and on the wheel node, the torque of each
        slipping clutch (capacity in the direction of the slip plus viscous drag) and the net
        torque of a slipping free shaft (``b.ts``).  Down the chain: body, wheel, engine and
        shaft accelerations, and the torques that the locked elements carry."""
        t_e = te
        t_w = tau_w0
        we = self.we
        ww = self.ww
        for b in self._pushing:
            n = b.n
            if b.locked:  # a free shaft locked to the engine: its torque acts on the crank
                t_e += b.tau
                continue
            s = we - (n * ww if n != 0.0 else b.w)
            cap = b.cap
            t = (cap if s > 0.0 else -cap if s < 0.0 else b.d * cap) + b.drag * s
            b.t = t
            t_e -= t
            if n != 0.0:
                t_w += b.e * n * t
            else:
                b.ts = b.tau + t
        geared = self.geared
        if geared is not None:
            t_w += geared.e * geared.n * t_e
        # down: the body against the road, the wheel against the body (tyre), the engine
        wb = self.wb
        j_w = self.j_w
        lt = self.lt
        if lt:
            j_b = self.jb + j_w
            t_b = road.tau_b + t_w
        else:
            s = ww - wb
            cap_t = road.cap_t
            if self.kc != 0.0:
                ft = self._shaft_torque(s, t_w, road)
            else:
                ft = cap_t if s > 0.0 else -cap_t if s < 0.0 else self.dt_dir * cap_t
            self.ft = ft
            t_w -= ft
            t_b = road.tau_b + ft
            j_b = self.jb
        if self.lk:
            a_b = 0.0
            self.tk = t_b
        else:
            kin_k = road.kin_k
            fk = kin_k if wb > 0.0 else -kin_k if wb < 0.0 else self.dk * kin_k
            self.fk = fk
            a_b = (t_b - fk) / j_b
        self.a_b = a_b
        if lt:
            a_w = a_b
            self.tt = t_w - j_w * a_w
        else:
            a_w = t_w / j_w
        self.a_w = a_w
        if geared is not None:
            a_e = geared.n * a_w
            geared.t = t_e - self.j_e * a_e
        else:
            a_e = t_e / self.j_e
        self.a_e = a_e
        for b in self.branches:
            n = b.n
            if n != 0.0:
                b.a = n * a_w
            elif b.locked:
                b.a = a_e
                b.t = b.j * a_e - b.tau
            else:
                b.a = b.ts / b.j

    def _shaft_torque(self, s: float, t_w: float, road: Road) -> float:
        """The half-shafts' torque over this step (wheel node -> body), capped by adhesion.

        Implicit midpoint: ``T = kc·θm + cc·sm`` with the mid slip ``sm = s + Δa·dt/2`` and the
        mid twist ``θm = θ + sm·dt/2``, where ``Δa = a_w - a_b`` follows from ``T`` itself
        (``a_w = (t_w - T)/j_w``, ``a_b = (τ_b + T - f_k)/j_b``, 0 on the locked ground): one
        linear equation.  The scheme is A-stable (a stiff shaft on the light wheel node at any
        dt) and conserves the spring's energy, so the ledger books ``½·kc·θ²`` and
        ``cc·sm²·dt`` exactly (:meth:`_book_shaft`)."""
        kdd = self.kdd
        t0 = self.kc * self.th + self.kd * s
        j_w = self.j_w
        if self.lk:
            t = (t0 + kdd * t_w / j_w) / (1.0 + kdd / j_w)
        else:
            wb = self.wb
            kin_k = road.kin_k
            fk = kin_k if wb > 0.0 else -kin_k if wb < 0.0 else self.dk * kin_k
            jb = self.jb
            t = (t0 + kdd * (t_w / j_w - (road.tau_b - fk) / jb)) / (1.0 + kdd / j_w + kdd / jb)
        cap_t = road.cap_t
        sat = t > cap_t or t < -cap_t
        if sat:
            t = cap_t if t > 0.0 else -cap_t
        if sat != self.tsat:
            self.tsat = sat
            self.events += 1
        return t

    def _book_shaft(self, sm: float, dt: float, books: EnergyBooks) -> None:
        """Advance the twist by the step's mid slip ``sm`` and book the spring's energy and
        the damper's loss.  While adhesion caps the torque ``T`` the wheel hub (massless)
        slips on the road: the spring and damper then carry ``T`` between them,
        ``kc·θm + cc·θ' = T`` (midpoint, so ``T·Δθ`` is the spring's energy plus the damper's
        loss exactly), and the tyres' slip takes ``T·(sm·dt − Δθ)``; without damping the twist
        follows the slip up to the cap's ``T/kc``, and what the cap takes is the tyres'."""
        kc = self.kc
        cc = self.cc
        th = self.th
        t = self.ft
        if self.tsat:
            if cc > 0.0:
                th_new = (th + dt * (t - 0.5 * kc * th) / cc) / (1.0 + 0.5 * kc * dt / cc)
                rate = (th_new - th) / dt
                books.damper += cc * rate * rate * dt
            else:
                th_new = th + sm * dt
                over = kc * th_new > t if t > 0.0 else kc * th_new < t
                if over:
                    th_new = t / kc
        else:
            th_new = th + sm * dt
            books.damper += cc * sm * sm * dt
        stored = 0.5 * kc * (th_new * th_new - th * th)
        books.spring += stored
        if self.tsat:
            if cc > 0.0:
                books.tyre += t * (sm * dt - (th_new - th))
            else:
                books.tyre += t * sm * dt - stored
        self.th = th_new

    def _settle(self, road: Road, flips: int) -> int:
        """Check the solution: unlock the locked element most over its capacity (return 1), or
        turn round the first mesh whose power flow reversed (2; only after fewer than two
        ``flips`` in this step), or accept it (0).  Sets each engaged gear's mesh torque
        ``b.m``."""
        worst = 1.0
        which: GearboxBranch | str | None = None
        for b in self._locked:
            t = b.t
            x = (t if t >= 0.0 else -t) / (b.cap + 1e-9)
            if x > worst:
                worst = x
                which = b
        if self.lt:
            t = self.tt
            x = (t if t >= 0.0 else -t) / (road.cap_t + 1e-9)
            if x > worst:
                worst = x
                which = "tyre"
        if self.lk:
            t = self.tk
            if (t if t >= 0.0 else -t) / (road.cap_k + 1e-9) > worst:
                which = "ground"
        if which is not None:
            self._unlock(which)
            return 1
        for b in self._meshed:  # (a free shaft's mesh torque is 0: see _structure)
            m = b.m = b.t - b.j * b.a
            w = b.w
            # η while the shaft drives the wheels (power m·w >= 0), 1/η while driven back
            want = b.eta if m * (w if w != 0.0 else b.a) >= 0.0 else 1.0 / b.eta
            if want != b.e and flips < 2:
                b.e = want
                self._stale = True
                self.events += 1
                return 2
        return 0

    def _unlock(self, element: GearboxBranch | str) -> None:
        """Let an overloaded element slip, in the direction of the torque it could not hold."""
        if element == "tyre":
            self.lt = False
            self.events += 1
            self.dt_dir = 1.0 if self.tt > 0.0 else -1.0
        elif element == "ground":
            self.lk = False
            self.events += 1
            self.dk = 1.0 if self.tk > 0.0 else -1.0
        else:
            assert isinstance(element, GearboxBranch)
            element.locked = False
            element.d = 1.0 if element.t > 0.0 else -1.0
            self._stale = True
            self.events += 1

    # ------------------------------------------------------------------ integration
    def integrate(self, dt: float, te: float, road: Road, books: EnergyBooks) -> bool:
        """Advance all speeds by ``dt`` (semi-implicit Euler; locked bodies follow their
        constraint) and book the step's energy with the mid speeds, exact for this integrator.
        Sets each branch's slip heat ``q`` for the step.  Returns whether the slip of a
        slipping element (ground, tyre, a clutch with capacity) crossed zero: only then has
        :meth:`lock_crossings` anything to lock."""
        we = self.we
        ww = self.ww
        wb = self.wb
        lk = self.lk
        lt = self.lt
        wb_new = wb + self.a_b * dt if not lk else 0.0
        ww_new = wb_new if lt else ww + self.a_w * dt
        geared = self.geared
        if geared is not None:
            we_new = geared.n * ww_new
        else:
            we_new = we + self.a_e * dt
            if we_new < 0.0:  # an engine cannot turn backwards: it stops, the energy is lost
                books.stop += 0.5 * self.je * we_new * we_new
                we_new = 0.0
        self.we = we_new
        self.ww = ww_new
        self.wb = wb_new
        crossed = False  # (set in conditions, which the interpreter specialises)
        if not lk and (wb if wb != 0.0 else self.dk) * wb_new <= 0.0:
            crossed = True
        elif not lt and self.kc == 0.0:  # (a compliant driveline's tyre never snaps)
            s = ww - wb
            if (s if s != 0.0 else self.dt_dir) * (ww_new - wb_new) <= 0.0:
                crossed = True
        wem = 0.5 * (we + we_new)
        wwm = 0.5 * (ww + ww_new)
        wbm = 0.5 * (wb + wb_new)
        books.engine += te * wem * dt
        mesh = cones = drag = 0.0
        pressing = False
        for b in self.branches:
            w0 = b.w
            n = b.n
            if n != 0.0:
                w = b.w = n * ww_new
                wm = 0.5 * (w0 + w)
                mesh += (1.0 - b.e) * b.m * wm
            else:
                w = b.w = we_new if b.locked else w0 + b.a * dt
                wm = 0.5 * (w0 + w)
                drag += w0 * wm
            if b.locked:
                b.q = 0.0
            else:
                b.q = b.t * (wem - (n * wwm if n != 0.0 else wm)) * dt
                b.w0 = w0
                if b.cap > 0.0 and not crossed:
                    s = we - (n * ww if n != 0.0 else w0)
                    if (s if s != 0.0 else b.d) * (we_new - (n * ww_new if n != 0.0 else w)) <= 0.0:
                        crossed = True
            if b.nc != 0.0:
                pressing = True
                cones += b.tc * (wm - b.nc * wwm)
        if crossed:  # lock_crossings will need the step's start
            self.we0, self.ww0, self.wb0 = we, ww, wb
        books.mesh += mesh * dt
        if pressing:
            books.sync -= cones * dt
        books.drag += self.cs * drag * dt
        # the road's share: tyre slip, then the ground's torque split into rolling and brakes
        if not self.lt:
            if self.kc != 0.0:
                self._book_shaft(wwm - wbm, dt, books)
            else:
                books.tyre += self.ft * (wwm - wbm) * dt
        if not self.lk:
            work = self.fk * wbm * dt
            kin_k = road.kin_k
            r = road.r
            books.roll += work * (road.roll_f * r / kin_k if kin_k > 0.0 else 1.0)
            books.brake += work * (road.brake_f * r / kin_k if kin_k > 0.0 else 0.0)
        books.aero += road.aero_t * wbm * dt
        books.pot += road.grav_t * wbm * dt
        return crossed

    def kinetic_energy_j(self) -> float:
        """Kinetic energy of all bodies (J)."""
        b1, b2 = self.branches
        return 0.5 * (
            self.je * self.we**2
            + b1.j * b1.w**2
            + b2.j * b2.w**2
            + self.jw * self.ww**2
            + self.jb * self.wb**2
        )

    # ------------------------------------------------------------------ locking
    def lock_crossings(self, books: EnergyBooks, braking: bool) -> None:
        """Lock each slipping element whose slip crossed zero within the step just integrated
        (ground, tyre, then the clutches), booking the snap's energy to it.  Called when
        :meth:`integrate` says a slip crossed zero (it keeps the step's start speeds then)."""
        if not self.lk and (self.wb0 if self.wb0 != 0.0 else self.dk) * self.wb <= 0.0:
            lost = snap_ground(self)
            if braking:
                books.brake += lost
            else:
                books.roll += lost
        if not self.lt and self.kc == 0.0:
            s_old = self.ww0 - self.wb0
            if (s_old if s_old != 0.0 else self.dt_dir) * (self.ww - self.wb) <= 0.0:
                books.tyre += snap_tyre(self)
        for b, other in self._pairs:
            if b.locked or not b.cap > 0.0 or (b.n != 0.0 and other.locked and other.n != 0.0):
                continue  # a second clutch cannot lock on a second gear: that is a tie-up
            n = b.n
            s_old = self.we0 - (n * self.ww0 if n != 0.0 else b.w0)
            if (s_old if s_old != 0.0 else b.d) * b.slip(self.we, self.ww) <= 0.0:
                b.q += snap_clutch(self, b)

    def engage(self, b: GearboxBranch, gear: int, ratio: float, eta: float) -> float:
        """Put ``gear`` (0: neutral) on branch ``b``; return the energy the dogs' snap destroys.

        Dogs in: the (nearly synchronised) shaft takes the gear's speed; a shaft whose clutch is
        locked drags the engine along, which the next solve sorts out through capacities.
        """
        if gear == b.gear:
            return 0.0
        self._stale = True
        self.events += 1
        b.gear = gear
        b.n = ratio
        b.eta = eta
        b.e = eta
        if gear == 0:
            return 0.0
        before = self.kinetic_energy_j()
        other = self.branches[1] if b is self.branches[0] else self.branches[0]
        if b.locked and other.locked and other.n != 0.0:
            b.locked = False  # a second locked clutch on a second gear is impossible: it slips
        b.w = ratio * self.ww
        if b.locked:
            set_engine_speed(self, ratio * self.ww)
        return before - self.kinetic_energy_j()
