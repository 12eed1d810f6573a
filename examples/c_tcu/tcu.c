/* An example dual-clutch TCU in C99, stepped in lock-step by the dct-hil bench.
 *
 *     make -C examples/c_tcu && examples/c_tcu/tcu --sil unix:/tmp/tcu.sock
 *
 * It launches in 1st on clutch 1 and upshifts 1-2-3 with the next gear preselected on the other
 * shaft: a torque phase (the on-coming clutch takes the engine torque over from the off-going
 * one), an inertia phase (engine torque limited by intervention while the on-coming clutch pulls
 * the engine down to the new gear's speed) and a lock-up (clutch clamped, torque given back).
 * That is the launch_and_shift smoke test and nothing more (no downshifts, no fault reactions).  Every id, length, cycle time, E2E data id and signal
 * scaling comes from dbc_gen.h, generated from the DBCs by gen_dbc_header.py.  Frames carry
 * the alive counter (0..14) and CRC-8 SAE J1850 over the data id and payload; received frames
 * with a bad CRC are ignored.
 *
 * Options for fault tests: --mute MESSAGE@SECONDS stops sending one message from that virtual
 * time on; --hang-at SECONDS stops answering steps (the bench's watchdog must fire);
 * --exit-at SECONDS exits without a word (a crash).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dbc_gen.h"
#include "sil_client.h"

#define TICK_NS 10000000ull
#define KISS_BAR 0.8
#define NM_PER_BAR 60.0
#define LOCK_BAR 12.0
#define UPSHIFT_RPM 2100.0
#define TORQUE_PHASE_NS 120000000ull /* on-coming clutch takes over the engine torque */
#define RAMP_NS 40000000ull          /* intervention and boost ramps */
#define INERTIA_BOOST 1.4            /* on-coming capacity over engine torque while slipping */
#define LOCK_RPM 40.0
#define RESTORE_RPM 600.0            /* slip below which the engine torque is given back */
#define LAUNCH_GAIN 0.0004           /* launch capacity in Nm per rpm^2 above 1100 rpm */
#define RAIL_ENGAGED_MM 8.0

/* ------------------------------------------------------------------ signals (Intel order) */
static uint64_t raw_get(const uint8_t *d, dbc_signal s) {
    uint64_t v = 0;
    for (unsigned i = 0; i < s.length; i++) {
        unsigned bit = s.start + i;
        if ((d[bit / 8] >> (bit % 8)) & 1u) v |= (uint64_t)1 << i;
    }
    return v;
}

static void raw_set(uint8_t *d, dbc_signal s, uint64_t v) {
    for (unsigned i = 0; i < s.length; i++) {
        unsigned bit = s.start + i;
        if ((v >> i) & 1u)
            d[bit / 8] |= (uint8_t)(1u << (bit % 8));
        else
            d[bit / 8] &= (uint8_t)~(1u << (bit % 8));
    }
}

/* Physical value of a signal; NAN for the reserved top raw values (Init, Error). */
static double sig_get(const uint8_t *d, dbc_signal s) {
    uint64_t raw = raw_get(d, s);
    uint64_t top = (s.length >= 64) ? UINT64_MAX : (((uint64_t)1 << s.length) - 1);
    if (s.is_signed) {
        int64_t v = (int64_t)raw;
        if (raw >> (s.length - 1)) v -= (int64_t)1 << s.length;
        return (double)v * s.factor + s.offset;
    }
    if (s.length >= 8 && raw >= top - 1) return NAN;
    return (double)raw * s.factor + s.offset;
}

static void sig_set(uint8_t *d, dbc_signal s, double phys) {
    double r = floor((phys - s.offset) / s.factor + 0.5);
    if (s.is_signed) {
        double lo = -ldexp(1.0, (int)s.length - 1), hi = ldexp(1.0, (int)s.length - 1) - 1;
        r = r < lo ? lo : (r > hi ? hi : r);
        int64_t v = (int64_t)r;
        raw_set(d, s, (uint64_t)v & ((((uint64_t)1) << s.length) - 1));
        return;
    }
    double hi = ldexp(1.0, (int)s.length) - 1;
    if (s.length >= 8) hi -= 2; /* never send the reserved Init/Error codes */
    r = r < 0 ? 0 : (r > hi ? hi : r);
    raw_set(d, s, (uint64_t)r);
}

/* ------------------------------------------------------------------ E2E */
static uint8_t crc8_j1850(const uint8_t *p, size_t n, uint8_t crc) {
    for (size_t i = 0; i < n; i++) {
        crc ^= p[i];
        for (int b = 0; b < 8; b++) crc = (crc & 0x80) ? (uint8_t)((crc << 1) ^ 0x1D) : (uint8_t)(crc << 1);
    }
    return crc;
}

static uint8_t e2e_crc(const uint8_t *payload, unsigned dlc, unsigned data_id) {
    uint8_t id[2] = {(uint8_t)(data_id & 0xFF), (uint8_t)(data_id >> 8)};
    uint8_t crc = crc8_j1850(id, 2, 0xFF);
    return (uint8_t)(crc8_j1850(payload + 1, dlc - 1, crc) ^ 0xFF);
}

static void e2e_protect(uint8_t *payload, unsigned dlc, unsigned data_id, unsigned counter) {
    payload[1] = (uint8_t)((payload[1] & 0xF0) | (counter & 0x0F));
    payload[0] = e2e_crc(payload, dlc, data_id);
}

/* ------------------------------------------------------------------ the controller */
enum phase { INIT, ENGAGE1, LAUNCH, DRIVE, TORQUE_PHASE, INERTIA_PHASE, LOCKUP, PRESELECT };

typedef struct {
    double lever, engine_rpm, demand_nm, shaft[2], rail_pos[4];
    enum phase phase;
    uint64_t phase_start_ns;
    int gear;
    double clutch[2], rail[4];
    int intervention;          /* TCU_ENG_REQ.InterventionType: 0 None, 1 Limit, 2 Raise */
    double torque_request_nm;
    double raised_nm;          /* engine torque at the end of the torque phase */
} tcu_state;

static void rail_of_gear(int gear, int *rail, double *target) {
    switch (gear) {
    case 1: *rail = 0; *target = -RAIL_ENGAGED_MM; break;
    case 3: *rail = 0; *target = RAIL_ENGAGED_MM; break;
    default: *rail = 2; *target = -RAIL_ENGAGED_MM; break; /* 2nd */
    }
}

static int engaged(const tcu_state *t, int gear) {
    int rail;
    double target;
    rail_of_gear(gear, &rail, &target);
    return fabs(t->rail_pos[rail] - target) < 2.0;
}

static void select_gear(tcu_state *t, int gear) {
    int rail;
    double target;
    rail_of_gear(gear, &rail, &target);
    t->rail[rail] = target;
}

static void control(tcu_state *t, uint64_t now) {
    switch (t->phase) {
    case INIT:
        if (t->lever == 3 && t->engine_rpm > 500) {
            select_gear(t, 1);
            t->phase = ENGAGE1;
        }
        break;
    case ENGAGE1:
        if (engaged(t, 1)) {
            select_gear(t, 2); /* preselect 2nd on the other shaft */
            t->gear = 1;
            t->phase = LAUNCH;
        }
        break;
    case LAUNCH: {
        double demand = t->demand_nm > 0 ? t->demand_nm : 0;
        double over = t->engine_rpm > 1100 ? t->engine_rpm - 1100 : 0;
        double capacity = LAUNCH_GAIN * over * over;
        if (capacity > demand * 1.1) capacity = demand * 1.1;
        t->clutch[0] = demand > 5 ? KISS_BAR + capacity / NM_PER_BAR : 0.0;
        if (t->engine_rpm - t->shaft[0] < LOCK_RPM && t->shaft[0] > 1000.0) {
            t->clutch[0] = LOCK_BAR;
            t->phase = DRIVE;
        }
        break;
    }
    case DRIVE:
        if ((t->gear == 1 || t->gear == 2) && t->engine_rpm > UPSHIFT_RPM && engaged(t, t->gear + 1)) {
            t->phase = TORQUE_PHASE;
            t->phase_start_ns = now;
        }
        break;
    case TORQUE_PHASE: { /* hand the engine torque from the off-going to the on-coming clutch */
        double te = t->demand_nm > 0 ? t->demand_nm : 0;
        double s = (double)(now - t->phase_start_ns) / (double)TORQUE_PHASE_NS;
        if (s > 1.0) s = 1.0;
        int off = (t->gear % 2 == 1) ? 0 : 1, on = 1 - off;
        /* raise the engine torque by the ratio step as the lower ratio takes over, so the
           wheel torque holds its level (no torque hole) */
        double step = t->shaft[on] > 100.0 ? t->shaft[off] / t->shaft[on] : 1.0;
        double raised = te * (1.0 + s * (step - 1.0));
        t->torque_request_nm = raised;
        t->intervention = 2; /* Raise */
        t->clutch[on] = KISS_BAR + s * raised * 1.1 / NM_PER_BAR;
        t->clutch[off] = KISS_BAR + (1.0 - s) * raised * 1.3 / NM_PER_BAR;
        if (s >= 1.0) {
            t->clutch[off] = 0.0;
            t->raised_nm = raised;
            t->phase = INERTIA_PHASE;
            t->phase_start_ns = now;
        }
        break;
    }
    case INERTIA_PHASE: { /* pull the engine down to the new gear's speed, torque cut */
        double te = t->demand_nm > 0 ? t->demand_nm : 0;
        double r = (double)(now - t->phase_start_ns) / (double)RAMP_NS;
        if (r > 1.0) r = 1.0;
        int on = (t->gear % 2 == 1) ? 1 : 0;
        double slip = t->engine_rpm - t->shaft[on];
        double near = 1.0 - slip / RESTORE_RPM; /* 0 far from sync .. 1 at sync */
        if (near < 0.0) near = 0.0;
        if (near > 1.0) near = 1.0;
        t->clutch[on] = KISS_BAR + te * (1.05 + (1.0 - near) * r * (INERTIA_BOOST - 1.05)) / NM_PER_BAR;
        t->intervention = 1; /* Limit: cut while far from sync, give back approaching it */
        double cut = t->raised_nm * (1.0 - r); /* down from the raised torque, not a step */
        double back = te * 1.1 * near;          /* ahead of the engine's torque lag */
        t->torque_request_nm = cut > back ? cut : back;
        if (slip < LOCK_RPM) {
            t->phase = LOCKUP;
            t->phase_start_ns = now;
        }
        break;
    }
    case LOCKUP: { /* clamp the on-coming clutch, give the torque back */
        double te = t->demand_nm > 0 ? t->demand_nm : 0;
        double r = (double)(now - t->phase_start_ns) / (double)RAMP_NS;
        if (r > 1.0) r = 1.0;
        int on = (t->gear % 2 == 1) ? 1 : 0;
        t->clutch[on] = KISS_BAR + te * 1.05 / NM_PER_BAR + r * LOCK_BAR;
        t->intervention = 1;
        t->torque_request_nm = te;
        if (r >= 1.0) {
            int rail;
            double target;
            t->clutch[on] = LOCK_BAR;
            t->intervention = 0;
            rail_of_gear(t->gear, &rail, &target);
            t->rail[rail] = 0.0; /* the released gear back to neutral */
            t->gear += 1;
            t->phase = t->gear == 2 ? PRESELECT : DRIVE;
        }
        break;
    }
    case PRESELECT:
        if (fabs(t->rail_pos[0]) < 1.0) {
            select_gear(t, 3);
            t->phase = DRIVE;
        }
        break;
    }
}

/* ------------------------------------------------------------------ CAN in */
static void set_if(double *field, double value) {
    if (!isnan(value)) *field = value;
}

static void take(tcu_state *t, const sil_frame *f) {
    const uint8_t *d = f->data;
    if (f->flags & (SIL_REMOTE | SIL_ERROR_FRAME | SIL_EXTENDED)) return;
#define CHECKED(MSG) \
    (f->id == MSG##_ID && f->bus == MSG##_BUS && f->length == MSG##_DLC && \
     (!MSG##_E2E || d[0] == e2e_crc(d, MSG##_DLC, MSG##_DATA_ID)))
    if (CHECKED(ENG_1)) {
        set_if(&t->engine_rpm, sig_get(d, SIG_ENG_1_EngineSpeed));
    } else if (CHECKED(ENG_2)) {
        set_if(&t->demand_nm, sig_get(d, SIG_ENG_2_EngineTorqueDemand));
    } else if (CHECKED(SELECTOR)) {
        t->lever = (double)raw_get(d, SIG_SELECTOR_SelectorLever);
    } else if (CHECKED(MECH_SPEEDS)) {
        set_if(&t->shaft[0], sig_get(d, SIG_MECH_SPEEDS_Shaft1Speed));
        set_if(&t->shaft[1], sig_get(d, SIG_MECH_SPEEDS_Shaft2Speed));
    } else if (CHECKED(MECH_RAILS)) {
        set_if(&t->rail_pos[0], sig_get(d, SIG_MECH_RAILS_Rail1Position));
        set_if(&t->rail_pos[1], sig_get(d, SIG_MECH_RAILS_Rail2Position));
        set_if(&t->rail_pos[2], sig_get(d, SIG_MECH_RAILS_Rail3Position));
        set_if(&t->rail_pos[3], sig_get(d, SIG_MECH_RAILS_Rail4Position));
    }
    /* anything else (other ids, diagnostics, our own matrix's other messages): not ours */
#undef CHECKED
}

/* ------------------------------------------------------------------ CAN out */
typedef struct {
    const char *name;
    unsigned id, bus, dlc, cycle_ms, data_id, e2e;
    unsigned counter;
    uint64_t due_ns;
    uint64_t mute_from_ns;
} tx_message;

#define TX(MSG) {#MSG, MSG##_ID, MSG##_BUS, MSG##_DLC, MSG##_CYCLE_MS, MSG##_DATA_ID, MSG##_E2E, 0, 0, UINT64_MAX}

static void fill(const tcu_state *t, const tx_message *m, uint8_t *d) {
    if (m->id == TCU_CLUTCH_CMD_ID) {
        sig_set(d, SIG_TCU_CLUTCH_CMD_Clutch1PressureCmd, t->clutch[0]);
        sig_set(d, SIG_TCU_CLUTCH_CMD_Clutch2PressureCmd, t->clutch[1]);
    } else if (m->id == TCU_RAIL_CMD_ID) {
        sig_set(d, SIG_TCU_RAIL_CMD_Rail1Target, t->rail[0]);
        sig_set(d, SIG_TCU_RAIL_CMD_Rail2Target, t->rail[1]);
        sig_set(d, SIG_TCU_RAIL_CMD_Rail3Target, t->rail[2]);
        sig_set(d, SIG_TCU_RAIL_CMD_Rail4Target, t->rail[3]);
    } else if (m->id == TCU_ENG_REQ_ID) {
        sig_set(d, SIG_TCU_ENG_REQ_InterventionType, t->intervention);
        sig_set(d, SIG_TCU_ENG_REQ_TorqueRequest, t->intervention ? t->torque_request_nm : 0.0);
    } else if (m->id == TCU_STATUS_ID) {
        int shifting = t->phase == TORQUE_PHASE || t->phase == INERTIA_PHASE || t->phase == LOCKUP;
        sig_set(d, SIG_TCU_STATUS_GearActual, t->gear);
        sig_set(d, SIG_TCU_STATUS_GearTarget, shifting ? t->gear + 1 : t->gear);
        sig_set(d, SIG_TCU_STATUS_SelectorActual, t->lever == 3 ? 3 : 2);
        sig_set(d, SIG_TCU_STATUS_ShiftActive, shifting);
        sig_set(d, SIG_TCU_STATUS_LimpHome, 0);
        sig_set(d, SIG_TCU_STATUS_TcuState, t->phase == INIT ? 0 : 1);
        sig_set(d, SIG_TCU_STATUS_ActiveDtc, 0);
        sig_set(d, SIG_TCU_STATUS_DtcCount, 0);
    } else if (m->id == TCU_DISPLAY_ID) {
        sig_set(d, SIG_TCU_DISPLAY_DisplayGear, t->gear);
        sig_set(d, SIG_TCU_DISPLAY_DisplayMode, 3);
    }
}

static int send_due(sil_client *c, const tcu_state *t, tx_message *tx, size_t n, uint64_t now) {
    for (size_t i = 0; i < n; i++) {
        tx_message *m = &tx[i];
        if (now < m->due_ns) continue;
        m->due_ns = now + (uint64_t)m->cycle_ms * 1000000ull;
        if (now >= m->mute_from_ns) continue;
        uint8_t d[8] = {0};
        fill(t, m, d);
        if (m->e2e) {
            e2e_protect(d, m->dlc, m->data_id, m->counter);
            m->counter = (m->counter + 1) % 15;
        }
        if (sil_send(c, (int)m->bus, m->id, 0, d, (uint8_t)m->dlc)) return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ main */
static uint64_t seconds_ns(const char *text) { return (uint64_t)llround(atof(text) * 1e9); }

static void usage(void) {
    fprintf(stderr, "usage: tcu --sil ADDR [--mute MESSAGE@SECONDS] [--hang-at SECONDS] "
                    "[--exit-at SECONDS]\n");
}

int main(int argc, char **argv) {
    const char *addr = NULL, *mute = NULL;
    uint64_t mute_at = UINT64_MAX, hang_at = UINT64_MAX, exit_at = UINT64_MAX;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--sil") && i + 1 < argc) {
            addr = argv[++i];
        } else if (!strcmp(argv[i], "--mute") && i + 1 < argc) {
            char *at = strchr(argv[++i], '@');
            if (!at) { usage(); return 2; }
            *at = 0;
            mute = argv[i];
            mute_at = seconds_ns(at + 1);
        } else if (!strcmp(argv[i], "--hang-at") && i + 1 < argc) {
            hang_at = seconds_ns(argv[++i]);
        } else if (!strcmp(argv[i], "--exit-at") && i + 1 < argc) {
            exit_at = seconds_ns(argv[++i]);
        } else {
            usage();
            return 2;
        }
    }
    if (!addr) { usage(); return 2; }
    tx_message tx[] = {TX(TCU_ENG_REQ), TX(TCU_STATUS), TX(TCU_DISPLAY), TX(TCU_CLUTCH_CMD),
                       TX(TCU_RAIL_CMD)};
    size_t n_tx = sizeof tx / sizeof tx[0];
    if (mute) {
        size_t i = 0;
        while (i < n_tx && strcmp(tx[i].name, mute)) i++;
        if (i == n_tx) { fprintf(stderr, "tcu: --mute %s: not a message this TCU sends\n", mute); return 2; }
        tx[i].mute_from_ns = mute_at;
    }
    static const char *const buses[] = {"vehicle", "plant"}; /* indices DBC_BUS_VEHICLE, _PLANT */
    sil_client c;
    if (sil_connect(&c, addr, "c_tcu example", TICK_NS, buses, 2, 60.0) != 0) {
        fprintf(stderr, "tcu: %s\n", sil_error(&c));
        sil_close(&c);
        return 2;
    }
    fprintf(stderr, "tcu: lock-step with %s on %s\n", c.info[0] ? c.info : "a bench", addr);
    tcu_state t;
    memset(&t, 0, sizeof t);
    t.lever = 14;
    int r;
    while ((r = sil_next_step(&c)) == 1) {
        uint64_t now = sil_now_ns(&c);
        if (now >= exit_at) _exit(3); /* a crash: no goodbye */
        if (now >= hang_at) {
            fprintf(stderr, "tcu: hanging at t = %.3f s as told\n", now / 1e9);
            for (;;) pause();
        }
        sil_frame f;
        for (int bus = 0; bus < 2; bus++)
            while (sil_recv(&c, bus, &f)) take(&t, &f);
        control(&t, now);
        if (send_due(&c, &t, tx, n_tx, now)) {
            fprintf(stderr, "tcu: %s\n", sil_error(&c));
            break;
        }
    }
    if (r < 0) {
        fprintf(stderr, "tcu: %s\n", sil_error(&c));
        sil_close(&c);
        return 2;
    }
    fprintf(stderr, "tcu: the bench ended the run at t = %.3f s in gear %d\n", c.now_ns / 1e9, t.gear);
    sil_close(&c);
    return 0;
}
