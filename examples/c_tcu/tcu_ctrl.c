/* The example TCU's drivetrain control (see tcu_ctrl.h).
 *
 * Launch: the launch clutch holds the engine at a target speed that rises with the pedal (the
 * clutch torque follows from the crank's dynamics, T_clutch = T_engine - J dw_ref/dt plus a
 * speed correction).  Near the shaft's speed the lock-up is shaped as the shifts' are: the slip
 * closes at slip / tau + a small rate, planned one actuator lag ahead, the plan changing at a
 * bounded slope.  While the clutch slips it carries T_engine - J dw_engine/dt, once locked
 * T_engine - J dw_shaft/dt: the difference, J times the closing rate, is the step at the lock,
 * so the rate (and with it the engine's inertia torque) fades with the slip and the clutch
 * locks with only the small rate left; it is handed to the locked drive once the slip is gone.
 *
 * Power-on upshift: fill; torque phase (the drive handed from the off-going to the on-coming
 * clutch while a raise intervention lifts the engine torque by the ratio step, so the wheel
 * torque does not fall); a hold of one actuator lag, so the off-going clutch is empty; inertia
 * phase (the on-coming clutch carries the driver's torque plus a small pull, a limit
 * intervention takes the rest of the engine's inertia torque away, and the slip falls at
 * slip / tau + a small rate planned one actuator lag ahead, so the deceleration fades out
 * before the lock: a shaped lock-up with no clunk); lock.  Power-off upshift: release, the
 * engine falls by its drag (helped by the on-coming clutch), lock.  Power-off downshift:
 * release, a raise intervention blips the engine to the lower gear's speed, lock.  Power-on
 * downshift: the off-going clutch slips so the engine flares to the lower gear's speed, the
 * torque phase hands over, lock.
 *
 * Limp home: the caller may take a shaft out (ctrl_in.shaft_out) or gears (ctrl_in.blocked);
 * the strategy then uses the gears left, launching in the lowest, and a shift between two
 * gears of one shaft opens the clutch under a torque cut, moves the fork while the engine is
 * steered to the new gear's speed, and closes the clutch along a smoothstep slip profile.
 */
#include "tcu_ctrl.h"

#include <math.h>
#include <string.h>

/* ---------------------------------------------------------------- the hardware */
#define J_NM_PER_RPM_S (0.15 * 0.10471975511965977) /* crank + drum: Nm per rpm/s */
#define KISS_BAR 0.8
#define PREFILL_BAR 0.6
#define NM_PER_BAR 60.0
#define MAX_BAR 18.0
#define RAIL_ENGAGED_MM 8.0
#define WHEEL_R_M 0.3

static const double RATIO[7] = {0, 3.462, 2.05, 1.3, 0.902, 0.914, 0.756};
static const double FINAL[7] = {0, 4.059, 4.059, 4.059, 4.059, 3.136, 3.136};
#define RATIO_R 3.99
#define FINAL_R 3.136

/* ---------------------------------------------------------------- the tuning */
#define DT_NOMINAL 0.01
#define LEAD_S 0.020        /* actuator lead: the clutch answers after ~10 ms + 30 ms lag */
#define CLUTCH_LAG_S 0.040  /* ... all of it: dead time + lag */
#define FILL_S 0.020
#define TORQUE_S 0.090
#define RELEASE_S 0.060
#define LOCK_S 0.060
#define SHIFT_TIMEOUT_S 1.5
#define POWER_ON_NM 25.0
#define KP_NM_PER_RPM 0.12
#define TAU_S 0.030         /* shaped lock-up: slip rate = slip / tau + END_RATE */
#define END_RATE_RPM_S 200.0
#define REDUCTION_SHARE 0.7 /* of the driver's torque an intervention may take away */
#define PULL_SHARE 0.3      /* clutch pull beyond the driver's torque */
#define PULL_SLOPE_NM_S 500.0
#define MAX_BLIP_NM 120.0
#define OVERSHOOT_RPM 40.0
#define LAUNCH_FLARE_RPM_S 6000.0 /* fastest the engine-speed reference rises to the target */
#define LAUNCH_TARGET_TAU_S 0.130 /* the reference slows over the last 130 ms to the target */
#define LAUNCH_LOCK_SLIP 250.0 /* shaft this close to the target (or to the lock-up's reach) */
#define LAUNCH_TAU_S 0.100  /* launch lock-up: slip rate = slip / tau + LAUNCH_END_RPM_S */
#define LAUNCH_END_RPM_S 150.0 /* closing rate left at the lock: J x it is the lock's step */
#define LAUNCH_SLOPE_NM_S 150.0 /* slope of the lock-up's clutch torque (of its inertia part) */
#define LAUNCH_PLAN_RPM_S2 (0.8 * LAUNCH_SLOPE_NM_S / J_NM_PER_RPM_S) /* the plan's slowing,
                                    with a fifth of the slope left for its correction */
#define LAUNCH_END_SLIP ((LAUNCH_END_RPM_S + LAUNCH_PLAN_RPM_S2 * CLUTCH_LAG_S) * CLUTCH_LAG_S) /* rpm:
                                    closed in the clutch's lag at the rate it lags the plan by */
#define LAUNCH_LOCK_S 0.400 /* this long into the lock-up: handed over below LAUNCH_LOCKED_RPM */
#define LAUNCH_LOCKED_RPM 40.0
#define LOCKED_RPM 1.0      /* slip below this (four steps of the speeds' 0.25 rpm): locked */
#define CREEP_BRAKE_NM 8.0
#define MANUAL_S 8.0
#define DOWN_APPROACH_RPM_S 2000.0 /* fastest a downshift's flare is taken away */
#define RELEASE_SLOPE_NM_S 1500.0 /* ~30 m/s3 in 2nd */

enum kind { UP_ON, UP_OFF, DOWN_ON, DOWN_OFF, SAME_SHAFT };
enum phase { P_FILL, P_TORQUE, P_INERTIA, P_RELEASE, P_LOCK, P_SWAP, P_ENGAGE };

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }
static double lerp(double a, double b, double y) { return y >= 1.0 ? b : a + (b - a) * y; }
static double towards(double v, double goal, double step) {
    return v < goal - step ? v + step : (v > goal + step ? v - step : goal);
}
static double smooth(double x) { return x <= 0 ? 0 : (x >= 1 ? 1 : x * x * (3 - 2 * x)); }
static double smooth_slope(double x) { return x <= 0 || x >= 1 ? 0 : 6 * x * (1 - x); }

static int shaft_of(int gear) { return gear == GEAR_R || gear % 2 == 1 ? 0 : 1; }
static double overall(int gear) {
    return gear == GEAR_R ? RATIO_R * FINAL_R : RATIO[gear] * FINAL[gear];
}
/* rail 0: 1(-) 3(+), rail 1: 5(-) R(+), rail 2: 2(-) 4(+), rail 3: 6(-) */
static void rail_of(int gear, int *rail, double *pos) {
    switch (gear) {
    case 1: *rail = 0; *pos = -RAIL_ENGAGED_MM; break;
    case 3: *rail = 0; *pos = RAIL_ENGAGED_MM; break;
    case 5: *rail = 1; *pos = -RAIL_ENGAGED_MM; break;
    case GEAR_R: *rail = 1; *pos = RAIL_ENGAGED_MM; break;
    case 2: *rail = 2; *pos = -RAIL_ENGAGED_MM; break;
    case 4: *rail = 2; *pos = RAIL_ENGAGED_MM; break;
    default: *rail = 3; *pos = -RAIL_ENGAGED_MM; break; /* 6 */
    }
}

static int engaged(const ctrl_in *in, int gear) {
    int rail;
    double pos;
    if (gear == 0) return 0;
    rail_of(gear, &rail, &pos);
    return fabs(in->rail_mm[rail] - pos) < 2.0;
}

int ctrl_locked_shaft(const tcu_ctrl *c) {
    return c->mode == M_DRIVE && c->gear != 0 ? shaft_of(c->gear) : -1;
}

double ctrl_overall(int gear) { return gear ? overall(gear) : 0.0; }

int ctrl_gear_on_rails(const double rail_mm[4], int shaft) {
    static const int gears[4][2] = {{1, 3}, {5, GEAR_R}, {2, 4}, {6, 0}}; /* (-), (+) */
    for (int r = shaft == 0 ? 0 : 2; r < (shaft == 0 ? 2 : 4); r++) {
        if (rail_mm[r] < -6.0) return gears[r][0];
        if (rail_mm[r] > 6.0) return gears[r][1];
    }
    return 0;
}

static double wheel_rpm(const ctrl_in *in) { return in->vehicle_kmh / 3.6 / WHEEL_R_M * 9.549296585513721; }
/* engine speed the car's speed would give in `gear` */
static double rpm_in(const ctrl_in *in, int gear) { return wheel_rpm(in) * overall(gear); }

/* A gear the TCU may use now: not on a shaft that is out (limp home), not one that failed to
 * engage. */
static int allowed(const ctrl_in *in, int g) {
    if (g == GEAR_R) return in->shaft_out != 0 && !(in->blocked & (1u << 7));
    if (g < 1 || g > 6) return 0;
    return shaft_of(g) != in->shaft_out && !(in->blocked & (1u << g));
}

static int first_gear(const ctrl_in *in) {
    for (int g = 1; g <= 6; g++)
        if (allowed(in, g)) return g;
    return 0;
}

static int next_up(const ctrl_in *in, int g) {
    for (int h = g + 1; h <= 6; h++)
        if (allowed(in, h)) return h;
    return 0;
}

static int next_down(const ctrl_in *in, int g) {
    for (int h = g - 1; h >= 1; h--)
        if (allowed(in, h)) return h;
    return 0;
}

/* The allowed gear on `shaft` nearest above (up) or below `g`, 0 none. */
static int on_shaft(const ctrl_in *in, int shaft, int g, int up) {
    for (int h = up ? g + 1 : g - 1; h >= 1 && h <= 6; h += up ? 1 : -1)
        if (shaft_of(h) == shaft && allowed(in, h)) return h;
    return 0;
}

static double lock_torque(const ctrl_in *in) {
    double t = fabs(in->engine_nm), d = fabs(in->demand_nm);
    return 1.3 * (d > t ? d : t) + 50.0;
}

/* Shift speeds from the engine: upshift where the next gear still pulls well, downshift where
 * this one lugs; the gaps exceed the largest ratio step (1.69), so a shift never hunts. */
static double upshift_rpm(double pedal) { return 1500.0 + 20.0 * clamp(pedal, 0, 100); }
static double downshift_rpm(double pedal) { return 1000.0 + 6.0 * clamp(pedal, 0, 100); }

void ctrl_init(tcu_ctrl *c) {
    memset(c, 0, sizeof *c);
    c->mode = M_INIT;
    c->creep_nm = 30.0;
}

/* ---------------------------------------------------------------- launch */
static double launch_target(double pedal) { return 1000.0 + 13.0 * clamp(pedal, 0, 100); }

/* The closing rate (rpm/s) the launch lock-up plans for a slip of e rpm: e / tau +
 * LAUNCH_END_RPM_S, but no faster than a rate that slows at LAUNCH_PLAN_RPM_S2 still brings
 * down to LAUNCH_END_RPM_S LAUNCH_END_SLIP before the lock (v^2 = end^2 + 2 a e): the clutch
 * follows the plan a lag late, so a fast shaft's closing rate is shed within the torque slope
 * and is gone by the lock. */
static double launch_wanted(double e) {
    if (e < 0) e = 0;
    double by_tau = e / LAUNCH_TAU_S + LAUNCH_END_RPM_S, d = e > LAUNCH_END_SLIP ? e - LAUNCH_END_SLIP : 0;
    double by_slope = sqrt(LAUNCH_END_RPM_S * LAUNCH_END_RPM_S + 2.0 * LAUNCH_PLAN_RPM_S2 * d);
    return by_tau < by_slope ? by_tau : by_slope;
}

/* The slip (rpm) from which the planned rate is no more than `closing`, the rate now (along
 * the slope: one clutch lag earlier, as the slip goes on closing that long at the rate now
 * before the clutch answers): where the lock-up takes over (at least twice the end rate), so
 * the clutch torque does not jump. */
static double launch_reach(double closing) {
    if (closing <= 2.0 * LAUNCH_END_RPM_S) return LAUNCH_END_RPM_S * LAUNCH_TAU_S;
    double by_tau = (closing - LAUNCH_END_RPM_S) * LAUNCH_TAU_S;
    double by_slope = (closing * closing - LAUNCH_END_RPM_S * LAUNCH_END_RPM_S) / (2.0 * LAUNCH_PLAN_RPM_S2) +
                      LAUNCH_END_SLIP + closing * CLUTCH_LAG_S;
    return by_tau > by_slope ? by_tau : by_slope;
}

/* The closing rate the lock-up aims at: the plan one actuator lag ahead, trimmed by half the
 * error of the closing rate now (the shifts' approach). */
static double launch_goal(double e, double closing) {
    return launch_wanted(e - closing * LEAD_S) + 0.5 * (launch_wanted(e) - closing);
}

/* Clutch torque for the slipping launch clutch on `shaft`; sets c->locking / returns lock. */
static double launch_torque(tcu_ctrl *c, const ctrl_in *in, int shaft, double dt, int *lock) {
    double ne = in->engine_rpm, ns = in->shaft_rpm[shaft], slip = ne - ns;
    double accel = c->shaft_accel[shaft];
    *lock = 0;
    if (in->pedal_pct < 2.0) { /* creep */
        c->locking = 0;
        c->n_ref = ne;
        c->launch_accel = 0.0;
        c->lock_have_prev = 0;
        return in->brake ? CREEP_BRAKE_NM : c->creep_nm;
    }
    double target = launch_target(in->pedal_pct), ref_accel;
    /* the slip closes now at the shaft's acceleration less the engine's; the shaped approach
       takes over where it asks for no more than that */
    double sign0 = slip >= 0 ? 1.0 : -1.0;
    double closing0 = sign0 * (accel - c->launch_accel), reach = launch_reach(closing0);
    if (!c->locking && ns >= 900.0 && ns + (reach > LAUNCH_LOCK_SLIP ? reach : LAUNCH_LOCK_SLIP) >= target &&
        (sign0 * slip <= reach || ns >= target)) {
        c->locking = 1;
        c->lock_t = 0.0;
        c->slip0 = slip;
        c->lock_rate = closing0 > 0 ? closing0 : 0;
    }
    if (c->locking) {
        /* the plan's closing rate moves towards the goal at a slope that keeps the clutch
           torque's change (J x the rate's) within LAUNCH_SLOPE_NM_S */
        double sign = c->slip0 >= 0 ? 1.0 : -1.0, e = sign * slip;
        double closing = c->lock_have_prev ? sign * (c->lock_e_prev - slip) / dt : c->lock_rate;
        c->lock_rate = towards(c->lock_rate, launch_goal(e, closing), LAUNCH_SLOPE_NM_S / J_NM_PER_RPM_S * dt);
        c->lock_t += dt;
        c->n_ref = ne; /* the closing rate is the control, no speed correction */
        ref_accel = accel - sign * c->lock_rate;
        /* locked once no slip is left to the sensors' resolution: the locked drive's capacity,
           raised on a slipping clutch, would snap it shut */
        if (fabs(slip) < LOCKED_RPM || slip * c->slip0 < 0 ||
            (c->lock_t >= LAUNCH_LOCK_S && fabs(slip) < LAUNCH_LOCKED_RPM))
            *lock = 1;
    } else {
        /* towards the target at up to LAUNCH_FLARE_RPM_S, the rate fading over the last
           LAUNCH_TARGET_TAU_S of the way: the engine's inertia torque, which the clutch does
           not carry while the engine flares, comes back to it gradually, not as a step */
        double gap = target - c->n_ref, far = fabs(gap);
        double rate = clamp(far / LAUNCH_TARGET_TAU_S, 0, LAUNCH_FLARE_RPM_S), move = rate * dt;
        if (move >= far) {
            c->n_ref = target;
            ref_accel = 0.0;
        } else {
            c->n_ref += gap > 0 ? move : -move;
            ref_accel = gap > 0 ? rate : -rate;
        }
    }
    c->launch_accel = ref_accel;
    c->lock_e_prev = slip;
    c->lock_have_prev = 1;
    double t = in->engine_nm - J_NM_PER_RPM_S * ref_accel + KP_NM_PER_RPM * (ne - c->n_ref);
    /* a shaft faster than the engine: the clutch drives the engine, J dw/dt = T_engine + T_clutch */
    if (c->locking && slip < 0) t = J_NM_PER_RPM_S * ref_accel - in->engine_nm;
    /* the clutch goes on pulling with the creep torque while the engine flares: no hole
       between creeping and the launch */
    if (!c->locking && t < c->creep_nm) t = c->creep_nm;
    return clamp(t, 0.0, 400.0);
}

/* ---------------------------------------------------------------- shifts */
static void enter(tcu_ctrl *c, int phase) {
    int off = shaft_of(c->gear), on = shaft_of(c->to_gear);
    c->phase = phase;
    c->t_phase = 0.0;
    c->off0 = c->torque[off];
    c->on0 = c->torque[on];
    c->req0 = c->request_nm;
    c->have_prev = 0;
}

static void start_shift(tcu_ctrl *c, const ctrl_in *in, int to) {
    int up = to > c->gear;
    int on_power = (in->engine_nm > in->demand_nm ? in->engine_nm : in->demand_nm) > POWER_ON_NM;
    c->to_gear = to;
    c->mode = M_SHIFT;
    c->t_shift = 0.0;
    c->boost_nm = 0.0;
    c->kind = up ? (on_power ? UP_ON : UP_OFF) : (on_power ? DOWN_ON : DOWN_OFF);
    c->torque[shaft_of(c->gear)] = lock_torque(in);
    if (shaft_of(to) == shaft_of(c->gear)) { /* both gears on one shaft: a shift with interruption */
        c->kind = SAME_SHAFT;
        enter(c, P_RELEASE);
        return;
    }
    enter(c, c->kind == UP_ON ? P_FILL : (c->kind == UP_OFF ? P_RELEASE : P_INERTIA));
}

/* The clutch torque beyond the engine's that makes the slip e (rpm, falling at -rate) fall at
 * e / tau + END_RATE one actuator lag ahead (at most rate_max), trimmed by half the slip-rate
 * error now. */
static double approach(double e, double rate, double shaft_accel, double rate_max) {
    double e_lead = e + rate * LEAD_S;
    double w_lead = clamp((e_lead > 0 ? e_lead : 0) / TAU_S + END_RATE_RPM_S, 0, rate_max);
    double w_now = clamp((e > 0 ? e : 0) / TAU_S + END_RATE_RPM_S, 0, rate_max);
    return J_NM_PER_RPM_S * (w_lead - shaft_accel) + 0.5 * J_NM_PER_RPM_S * (rate + w_now);
}

static void inertia_up_on(tcu_ctrl *c, const ctrl_in *in, double dt, double e, double rate,
                          double on_accel) {
    double demand = in->demand_nm > 0 ? in->demand_nm : 0;
    double red_max = demand * REDUCTION_SHARE, pull_cap = demand * PULL_SHARE;
    double rate_max = (red_max + pull_cap) / J_NM_PER_RPM_S + on_accel;
    if (rate_max < END_RATE_RPM_S) rate_max = END_RATE_RPM_S;
    double decel = approach(e, rate, on_accel, rate_max);
    double reduction = clamp(decel, 0, red_max);
    double step = PULL_SLOPE_NM_S * dt;
    c->pull_nm = towards(c->pull_nm, clamp(decel - reduction, -1e9, pull_cap), step);
    /* the driver's torque as the engine delivers it: what the clutch carries once locked */
    double delivered = in->engine_nm + c->red_prev_nm;
    c->red_prev_nm = reduction;
    c->base_nm = towards(c->base_nm, demand < delivered ? demand : delivered, step);
    int on = shaft_of(c->to_gear), off = shaft_of(c->gear);
    c->torque[off] = 0.0;
    c->torque[on] = c->base_nm + c->pull_nm;
    /* the engine lags the clutch: its share is planned two actuator lags ahead */
    double e_far = e + 2.0 * rate * LEAD_S;
    double w_far = clamp((e_far > 0 ? e_far : 0) / TAU_S + END_RATE_RPM_S, 0, rate_max);
    double w_now = clamp((e > 0 ? e : 0) / TAU_S + END_RATE_RPM_S, 0, rate_max);
    double d_far = J_NM_PER_RPM_S * (w_far - on_accel) + 0.5 * J_NM_PER_RPM_S * (rate + w_now);
    if (d_far > decel) d_far = decel;
    double plan = c->torque[on] - (d_far > 0 ? d_far : 0);
    double ramp = c->t_phase / (3.0 * LEAD_S); /* from the torque phase's request, no step */
    if (ramp < 1.0) {
        double from = c->req0 > 0 ? c->req0 : c->torque[on];
        plan = from + (plan - from) * ramp;
    }
    if (plan < demand - red_max) plan = demand - red_max;
    c->intervention = plan > demand ? 2 : 1;
    c->request_nm = plan > 0 ? plan : 0;
}

/* A shift between two gears of one shaft (limp home on one shaft, a gear that failed): the
 * clutch opens under a torque cut, the fork changes gear while the engine is steered to the
 * new gear's speed, and the clutch closes again along a smoothstep slip profile. */
static void same_shaft_step(tcu_ctrl *c, const ctrl_in *in, double dt) {
    int s = shaft_of(c->gear);
    double demand = in->demand_nm > 0 ? in->demand_nm : 0;
    double ne = in->engine_rpm, ns = in->shaft_rpm[s], e = ne - ns;
    c->t_phase += dt;
    c->t_shift += dt;
    double t = c->t_phase;
    c->torque[1 - s] = 0.0;
    switch (c->phase) {
    case P_RELEASE: {
        double y = clamp(t / RELEASE_S, 0, 1);
        c->torque[s] = lerp(c->off0, 0.0, y);
        c->intervention = 1;
        c->request_nm = demand * (1.0 - y);
        if (y >= 1.0) {
            c->want[s] = c->to_gear;
            enter(c, P_SWAP);
        }
        break;
    }
    case P_SWAP: {
        c->torque[s] = 0.0;
        double target = rpm_in(in, c->to_gear); /* what the engine will have to turn */
        if (target > ne + 50.0) {
            c->intervention = 2;
            c->request_nm = clamp(demand + KP_NM_PER_RPM * (target - ne), 0, demand + MAX_BLIP_NM);
        } else {
            c->intervention = 1;
            c->request_nm = 0.0;
        }
        if (engaged(in, c->to_gear)) {
            c->slip0 = e;
            enter(c, P_ENGAGE);
        } else if (c->t_shift > 2.0) {
            c->mode = M_NEUTRAL; /* the gear did not come: start again from what is allowed */
            c->intervention = 0;
        }
        break;
    }
    case P_ENGAGE: {
        double span = c->slip0, T = clamp(fabs(span) * 0.4 / 1000.0, 0.15, 0.5), x = t / T;
        double n_ref = ns + span * (1.0 - smooth(x));
        double a_ref = c->shaft_accel[s] - span * smooth_slope(x) / T;
        double tq = span >= 0 ? in->engine_nm - J_NM_PER_RPM_S * a_ref + KP_NM_PER_RPM * (ne - n_ref)
                              : J_NM_PER_RPM_S * a_ref - in->engine_nm + KP_NM_PER_RPM * (n_ref - ne);
        c->torque[s] = clamp(tq, 0, lock_torque(in));
        c->intervention = 1;
        c->request_nm = demand * clamp(x, 0, 1);
        if ((x >= 1.0 && fabs(e) < 40.0) || x > 2.5) {
            c->req0 = c->request_nm;
            enter(c, P_LOCK);
        }
        break;
    }
    default: { /* P_LOCK */
        double y = t / LOCK_S;
        c->torque[s] = lerp(c->on0, lock_torque(in), y);
        c->request_nm = lerp(c->req0, demand, y);
        if (y >= 1.0) {
            c->intervention = 0;
            c->request_nm = 0.0;
            c->gear = c->to_gear;
            c->mode = M_DRIVE;
        }
        break;
    }
    }
}

static void shift_step(tcu_ctrl *c, const ctrl_in *in, double dt) {
    if (c->kind == SAME_SHAFT) {
        same_shaft_step(c, in, dt);
        return;
    }
    int off = shaft_of(c->gear), on = shaft_of(c->to_gear);
    double te = in->engine_nm > 0 ? in->engine_nm : 0;
    double demand = in->demand_nm;
    double ne = in->engine_rpm, ns_on = in->shaft_rpm[on];
    double on_accel = c->shaft_accel[on];
    double e = ne - ns_on;
    double rate = c->have_prev ? (e - c->e_prev) / dt : 0.0;
    c->e_prev = e;
    c->have_prev = 1;
    c->t_phase += dt;
    c->t_shift += dt;
    double t = c->t_phase;
    if (c->t_shift > SHIFT_TIMEOUT_S && c->phase != P_LOCK) {
        enter(c, P_LOCK);
        t = 0.0;
    }
    switch (c->phase) {
    case P_FILL:
        c->torque[on] = 2.0;
        c->torque[off] = lerp(c->off0, te * 1.15 + 25.0, t / FILL_S);
        if (t >= FILL_S) enter(c, P_TORQUE);
        break;
    case P_TORQUE:
        if (c->kind == UP_ON) {
            double f = clamp(t / TORQUE_S, 0, 1);
            c->torque[on] = f * te;
            c->torque[off] = (1.0 - f) * (te * 1.15 + 25.0);
            /* the wheel torque would fall by the ratio step: lift the engine by it */
            double full = demand * (overall(c->gear) / overall(c->to_gear) - 1.0);
            if (full > in->max_nm - demand) full = in->max_nm - demand;
            if (full > MAX_BLIP_NM) full = MAX_BLIP_NM;
            double boost = full * clamp((t + LEAD_S) / TORQUE_S, 0, 1);
            if (boost > 5.0) {
                c->intervention = 2;
                c->request_nm = demand + boost;
            }
            if (t >= TORQUE_S + LEAD_S) {
                c->base_nm = c->torque[on];
                c->pull_nm = 0.0;
                c->red_prev_nm = 0.0;
                enter(c, P_INERTIA);
            }
        } else { /* power-on downshift: hand the drive over at the new gear's speed */
            double y = t / (0.8 * TORQUE_S);
            if (y < 1.0) {
                double n_ref = ns_on + OVERSHOOT_RPM * (1.0 - y);
                double corr = KP_NM_PER_RPM * (ne - n_ref);
                /* a flare beyond the overshoot is taken away along the shaped approach (a
                   harder pull just before the lock would clunk) */
                double shaped = approach(e, rate, on_accel, DOWN_APPROACH_RPM_S);
                if (e > OVERSHOOT_RPM && shaped < corr) corr = shaped;
                c->torque[on] = y * te + corr;
                c->torque[off] = (1.0 - y) * te;
                break;
            }
            /* handed over: the slip left goes along the shaped approach, then the lock */
            c->torque[off] = 0.0;
            if (e < 8.0 || t > 0.8 * TORQUE_S + 0.3) {
                enter(c, P_LOCK);
                break;
            }
            double goal = te + approach(e, rate, on_accel, DOWN_APPROACH_RPM_S);
            c->torque[on] = towards(c->torque[on], goal, PULL_SLOPE_NM_S * dt);
        }
        break;
    case P_RELEASE:
        c->torque[off] = lerp(c->off0, 0.0, t / RELEASE_S);
        c->torque[on] = 0.0;
        if (t >= RELEASE_S) enter(c, P_INERTIA);
        break;
    case P_INERTIA:
        if (c->kind == UP_ON) {
            inertia_up_on(c, in, dt, e, rate, on_accel);
            if ((e < 8.0 && t > 0.05) || t > 0.8) enter(c, P_LOCK);
        } else if (c->kind == UP_OFF) {
            /* the engine's drag pulls it down; the on-coming clutch helps along a smoothstep */
            if (t <= dt) c->slip0 = e;
            double span = c->slip0 > 0 ? c->slip0 : 0;
            double t_ip = clamp(span * 0.15 / 1000.0, 0.12, 0.4);
            double x = t / t_ip;
            double n_ref = ns_on + span * (1.0 - smooth(x));
            double a_ref = on_accel - span * smooth_slope(x) / t_ip;
            c->torque[off] = 0.0;
            c->torque[on] = in->engine_nm - J_NM_PER_RPM_S * a_ref + KP_NM_PER_RPM * (ne - n_ref);
            if ((e < 30.0 && x > 0.3) || x > 1.5) enter(c, P_LOCK);
        } else { /* downshifts: the engine up to the lower gear's (faster) shaft */
            if (t <= dt) c->slip0 = e; /* negative */
            double span = OVERSHOOT_RPM - c->slip0;
            /* long enough that the flare (smoothstep peak: 1.5 x the mean) stays within the
               torque the engine has for it: the driver's, or a blip's */
            double avail = (demand > 0 ? demand : 0) * 0.8 + (c->kind == DOWN_ON ? 0.8 * MAX_BLIP_NM : 0);
            if (avail < 60.0) avail = 60.0;
            double t_ip = clamp(1.5 * J_NM_PER_RPM_S * span / avail, 0.12, 0.4);
            double x = t / t_ip;
            double n_ref = ns_on + c->slip0 + span * smooth(x);
            double a_ref = on_accel + span * smooth_slope(x) / t_ip;
            double err = KP_NM_PER_RPM * (ne - n_ref);
            c->torque[on] = 0.0;
            if (c->kind == DOWN_ON) {
                /* the off-going clutch holds the engine back as it flares on the driver's torque */
                double hold = in->engine_nm - J_NM_PER_RPM_S * a_ref + err;
                /* released along a slope: an open step is a jolt at the wheels */
                c->torque[off] = towards(c->torque[off] < lock_torque(in) ? c->torque[off] : lock_torque(in),
                                         clamp(hold, 0, lock_torque(in)), RELEASE_SLOPE_NM_S * dt);
                double need = J_NM_PER_RPM_S * a_ref + 20.0 - err;
                if (need > demand) {
                    c->intervention = 2;
                    c->request_nm = need < demand + MAX_BLIP_NM ? need : demand + MAX_BLIP_NM;
                } else {
                    c->intervention = 0;
                }
                if (e >= 0.5 * OVERSHOOT_RPM || x > 1.5) {
                    c->intervention = 0;
                    c->request_nm = 0.0;
                    enter(c, P_TORQUE);
                }
            } else {
                double y = t / RELEASE_S;
                c->torque[off] = lerp(c->off0, 0.0, y);
                double blip = J_NM_PER_RPM_S * a_ref + c->torque[off] - err;
                c->intervention = 2;
                c->request_nm = clamp(blip, 0, MAX_BLIP_NM);
                if ((e >= 0.5 * OVERSHOOT_RPM && y >= 1.0) || x > 1.5) enter(c, P_LOCK);
            }
        }
        break;
    case P_LOCK: {
        double y = t / LOCK_S;
        c->torque[off] = 0.0;
        c->torque[on] = lerp(c->on0, lock_torque(in), y);
        if (c->intervention)
            c->request_nm = lerp(c->req0, c->intervention == 1 ? demand : 0.0, y);
        if (y >= 1.0 && (fabs(e) < 60.0 || t > 0.3)) {
            c->intervention = 0;
            c->request_nm = 0.0;
            c->gear = c->to_gear;
            c->mode = M_DRIVE;
        }
        break;
    }
    }
}

/* ---------------------------------------------------------------- the cycle */
static void rails(const tcu_ctrl *c, const ctrl_in *in, ctrl_out *out) {
    for (int s = 0; s < 2; s++) {
        int ra = s == 0 ? 0 : 2, rb = ra + 1;
        int rail = -1;
        double pos = 0.0;
        if (c->want[s]) rail_of(c->want[s], &rail, &pos);
        for (int r = ra; r <= rb; r++) {
            int other = r == ra ? rb : ra;
            if (r == rail && fabs(in->rail_mm[other]) < 1.0)
                out->rail_mm[r] = pos;
            else if (r != rail)
                out->rail_mm[r] = 0.0;
            else
                out->rail_mm[r] = 0.0; /* interlock: the shaft's other rail first to neutral */
        }
    }
}

static int drive_lever(int lever) { return lever == LEVER_D || lever == LEVER_S; }

void ctrl_step(tcu_ctrl *c, const ctrl_in *in, double dt, ctrl_out *out) {
    if (dt <= 0) dt = DT_NOMINAL;
    for (int s = 0; s < 2; s++) {
        if (c->have_shaft) {
            double a = (in->shaft_rpm[s] - c->shaft_prev[s]) / dt;
            c->shaft_accel[s] += 0.4 * (a - c->shaft_accel[s]);
        }
        c->shaft_prev[s] = in->shaft_rpm[s];
    }
    c->have_shaft = 1;
    int up_edge = in->paddle_up && !c->paddle_prev[0];
    int down_edge = in->paddle_down && !c->paddle_prev[1];
    c->paddle_prev[0] = in->paddle_up;
    c->paddle_prev[1] = in->paddle_down;
    if ((up_edge || down_edge) && drive_lever(in->lever)) {
        c->manual = 1;
        c->manual_left_s = MANUAL_S;
    } else if (c->manual) {
        c->manual_left_s -= dt;
        if (c->manual_left_s <= 0 || !drive_lever(in->lever)) c->manual = c->manual_to = 0;
    }
    /* kickdown: armed when the pedal goes through 95 %, spent by the shift it asks for */
    if (in->pedal_pct >= 95.0 && c->pedal_prev < 95.0) c->kick = 1;
    if (in->pedal_pct < 90.0) c->kick = 0;
    c->pedal_prev = in->pedal_pct;
    int launch_gear = in->lever == LEVER_R ? (allowed(in, GEAR_R) ? GEAR_R : 0)
                                           : (drive_lever(in->lever) ? first_gear(in) : 0);
    int pending = 0; /* a shift waits for its preselection */

    switch (c->mode) {
    case M_INIT:
        c->torque[0] = c->torque[1] = 0.0;
        if (in->lever != LEVER_UNKNOWN && in->engine_rpm > 500.0) c->mode = M_NEUTRAL;
        break;
    case M_NEUTRAL:
        c->torque[0] = c->torque[1] = 0.0;
        c->gear = 0;
        if (in->shaft_out == 0 || in->shaft_out == 1) c->want[in->shaft_out] = 0;
        if (launch_gear && fabs(in->vehicle_kmh) < 4.0) {
            c->want[shaft_of(launch_gear)] = launch_gear;
            if (launch_gear == 1 && allowed(in, 2)) c->want[1] = 2;
            if (engaged(in, launch_gear)) {
                c->gear = launch_gear;
                c->mode = M_LAUNCH;
                c->locking = 0;
                c->lock_have_prev = 0;
                c->launch_accel = 0.0;
                c->n_ref = in->engine_rpm;
            }
        }
        break;
    case M_LAUNCH: {
        int s = shaft_of(c->gear), lock;
        if (!launch_gear || (launch_gear == GEAR_R) != (c->gear == GEAR_R) || !allowed(in, c->gear)) {
            c->mode = M_NEUTRAL;
            c->torque[0] = c->torque[1] = 0.0;
            break;
        }
        c->torque[s] = launch_torque(c, in, s, dt, &lock);
        c->torque[1 - s] = 0.0;
        if (lock) c->mode = M_DRIVE;
        break;
    }
    case M_DRIVE: {
        int s = shaft_of(c->gear);
        if (!launch_gear || (launch_gear == GEAR_R) != (c->gear == GEAR_R)) {
            c->mode = M_NEUTRAL;
            c->torque[0] = c->torque[1] = 0.0;
            break;
        }
        /* towards the locked capacity without a step */
        c->torque[s] = towards(c->torque[s], lock_torque(in), 4000.0 * dt);
        c->torque[1 - s] = 0.0;
        int lowest = c->gear == GEAR_R || c->gear == first_gear(in) || !next_down(in, c->gear);
        if (in->engine_rpm < (lowest ? 900.0 : 800.0)) {
            c->mode = M_LAUNCH; /* down to idle: slip again (creep) */
            c->locking = 0;
            c->lock_have_prev = 0;
            c->launch_accel = 0.0;
            c->n_ref = in->engine_rpm;
            break;
        }
        if (c->gear == GEAR_R) break;
        double ne = in->engine_rpm, pedal = in->pedal_pct;
        int to = 0;
        if (c->manual) {
            if (up_edge && c->gear < 6 && rpm_in(in, c->gear + 1) > 1100.0) c->manual_to = c->gear + 1;
            if (down_edge && c->gear > 1 && rpm_in(in, c->gear - 1) < 4800.0) c->manual_to = c->gear - 1;
            to = c->manual_to;
            if (ne > 4800.0 && c->gear < 6) to = c->gear + 1;
            if (ne < 1000.0 && c->gear > 1) to = c->gear - 1;
        } else if (!allowed(in, c->gear)) {
            /* limp home: over to the nearest allowed gear on the other shaft */
            int up = on_shaft(in, 1 - s, c->gear, 1), down = on_shaft(in, 1 - s, c->gear, 0);
            to = (down && rpm_in(in, down) < 4500.0) ? down : up;
            if (!to) {
                c->mode = M_NEUTRAL;
                c->torque[0] = c->torque[1] = 0.0;
                break;
            }
        } else if (!in->limp) {
            int up = next_up(in, c->gear), down = next_down(in, c->gear);
            /* a step over a missing gear lands lower: only when the engine stays above the
               downshift point there, and back down only when it stays below the upshift one */
            if (up && ne > upshift_rpm(pedal) && rpm_in(in, up) > downshift_rpm(pedal)) to = up;
            else if (down && ne < downshift_rpm(pedal) && rpm_in(in, down) < upshift_rpm(pedal)) to = down;
            else if (c->kick && down && rpm_in(in, down) < 0.9 * upshift_rpm(pedal))
                to = down; /* kickdown: below the gear's own upshift point, so no hunting */
        }
        int other = 1 - s;
        if (to && shaft_of(to) == s) {
            start_shift(c, in, to); /* same shaft: the fork moves once the clutch is open */
            c->manual_to = 0;
            c->kick = 0;
        } else if (to) {
            c->want[other] = to;
            if (engaged(in, to)) {
                start_shift(c, in, to);
                c->manual_to = 0;
                c->kick = 0;
            }
            else pending = to;
        } else {
            /* preselect the gear the next shift will want */
            double mid = c->manual ? (pedal > 30.0 ? 0.0 : 3000.0) : 0.5 * (upshift_rpm(pedal) + downshift_rpm(pedal));
            int up = c->gear < 6 && (ne > mid || c->gear == first_gear(in));
            int g = on_shaft(in, other, c->gear, up);
            if (!g) g = on_shaft(in, other, c->gear, !up);
            if (!g || rpm_in(in, g) < 5200.0) c->want[other] = g;
        }
        break;
    }
    case M_SHIFT:
        shift_step(c, in, dt);
        break;
    }

    /* clutch pressures: an open clutch pre-filled, or drained while its shaft's rails move */
    for (int s = 0; s < 2; s++) {
        double tq = c->torque[s];
        if (tq > 0.0) {
            out->clutch_bar[s] = clamp(KISS_BAR + tq / NM_PER_BAR, 0, MAX_BAR);
        } else {
            int moving = 0;
            int ra = s == 0 ? 0 : 2;
            int rail = -1;
            double pos = 0;
            if (c->want[s]) rail_of(c->want[s], &rail, &pos);
            for (int r = ra; r <= ra + 1; r++) {
                double goal = r == rail ? pos : 0.0;
                if (fabs(in->rail_mm[r] - goal) > 1.0) moving = 1;
            }
            out->clutch_bar[s] = (moving || c->mode == M_NEUTRAL || c->mode == M_INIT) ? 0.0 : PREFILL_BAR;
        }
    }
    rails(c, in, out);
    out->intervention = c->intervention;
    out->request_nm = c->intervention ? c->request_nm : 0.0;
    int shifting = c->mode == M_SHIFT;
    int actual = (c->mode == M_LAUNCH || c->mode == M_DRIVE || shifting) ? c->gear : 0;
    int target = shifting ? c->to_gear : (pending ? pending : actual);
    if (c->mode == M_NEUTRAL) target = launch_gear;
    out->gear_actual = actual == GEAR_R ? 7 : actual;
    out->gear_target = target == GEAR_R ? 7 : target;
    out->shift_active = shifting;
    out->selector = c->manual ? 5 : (in->lever == LEVER_UNKNOWN ? 2 : in->lever);
    if (in->lever == LEVER_P) out->display_gear = 8;
    else out->display_gear = out->gear_target;
}
