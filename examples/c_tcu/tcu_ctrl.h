/* The example TCU's drivetrain control: launch, clutch-to-clutch shifts, preselection.
 *
 * Pure logic: inputs in, commands out, one call per 10 ms cycle, no I/O and no clock of its own
 * (the caller passes the virtual time), so the same code runs under the lock-step client here
 * and could run in any other host (an FMU, a unit test).
 *
 * Physics it works from (not from a calibration table): the engine's crank
 * J dw/dt = T_engine - T_clutch with J = 0.15 kg m^2; a clutch's capacity is 60 Nm per bar above
 * its 0.8 bar kiss point; the gearbox geometry (ratios, final drives, which rail and side carry
 * each gear) is the hardware's.
 */
#ifndef TCU_CTRL_H
#define TCU_CTRL_H

#include <stdint.h>

enum { LEVER_P = 0, LEVER_R = 1, LEVER_N = 2, LEVER_D = 3, LEVER_S = 4, LEVER_UNKNOWN = 14 };
#define GEAR_R (-1)

typedef struct {
    double engine_rpm, engine_nm, demand_nm, max_nm, pedal_pct;
    double shaft_rpm[2]; /* input shaft 1 (odd gears, R), shaft 2 (even gears) */
    double rail_mm[4];
    double vehicle_kmh;
    int lever;           /* LEVER_*; LEVER_UNKNOWN until the selector was received */
    int brake;
    int paddle_up, paddle_down;
    int limp;            /* a fault asks to hold the gear: no more shifts */
    int shaft_out;       /* limp home on one shaft: the shaft (0 odd, 1 even) not to drive, or -1 */
    unsigned blocked;    /* gears that failed to engage: bit g (1-6), bit 7 reverse */
} ctrl_in;

typedef struct {
    double clutch_bar[2];
    double rail_mm[4];
    int intervention;    /* 0 none, 1 limit, 2 raise */
    double request_nm;
    int gear_actual;     /* DBC code: 0 N, 1-6, 7 R */
    int gear_target;
    int selector;        /* 0 P 1 R 2 N 3 D 4 S 5 M */
    int shift_active;
    int display_gear;    /* 8 P, 0 N, ... */
} ctrl_out;

enum ctrl_mode { M_INIT, M_NEUTRAL, M_LAUNCH, M_DRIVE, M_SHIFT };

typedef struct {
    enum ctrl_mode mode;
    int phase;
    int gear;            /* gear carrying (or about to carry) the drive, 0 none, GEAR_R */
    int to_gear;
    int want[2];         /* gear wanted on each shaft (0 neutral) */
    double torque[2];    /* clutch torque capacity commanded, Nm (<= 0: open) */
    int prefill[2];      /* an open clutch held at the pre-fill pressure (not drained) */
    int intervention;
    double request_nm;
    double t_phase, t_shift;
    double off0, on0, req0;
    double e_prev;
    int have_prev;
    double base_nm, pull_nm, boost_nm, red_prev_nm;
    double shaft_prev[2], shaft_accel[2];
    int have_shaft;
    int manual;          /* paddles took over (M) */
    int kick;            /* kickdown armed */
    double pedal_prev;
    int manual_to;       /* a paddle's gear, until its shift starts */
    double manual_left_s;
    int paddle_prev[2];
    double lock_t;       /* time into the launch lock-up */
    int locking;
    double slip0;
    double lock_rate;    /* the launch lock-up's planned closing rate of the slip, rpm/s */
    double lock_e_prev;  /* the launch clutch's slip last cycle (its change: the closing rate) */
    int lock_have_prev;
    double launch_accel; /* the engine acceleration the launch asked for last cycle, rpm/s */
    double n_ref;
    int kind;
    double creep_nm;     /* creep torque (a calibration a tester may write) */
} tcu_ctrl;

void ctrl_init(tcu_ctrl *c);
/* overall ratio (gearbox x final drive) of a gear; 0 for neutral */
double ctrl_overall(int gear);
/* the gear engaged on an input shaft (0 odd, 1 even) by its fork positions, 0 none */
int ctrl_gear_on_rails(const double rail_mm[4], int shaft);
/* the shaft whose clutch is commanded locked (driving, no shift), or -1 */
int ctrl_locked_shaft(const tcu_ctrl *c);
void ctrl_step(tcu_ctrl *c, const ctrl_in *in, double dt_s, ctrl_out *out);

#endif /* TCU_CTRL_H */
