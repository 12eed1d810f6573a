/* An example dual-clutch TCU in C99, stepped in lock-step by the dct-hil bench.
 *
 *     make -C examples/c_tcu && examples/c_tcu/tcu --sil unix:/tmp/tcu.sock
 *
 * A small customer TCU: it launches on clutch 1 (or reverse), creeps, shifts 1-6 up and down
 * clutch to clutch with the next gear preselected on the other shaft (power-on upshifts with a
 * torque-phase boost and a shaped lock-up, power-off upshifts, blipped power-off downshifts,
 * power-on downshifts, kickdown, manual mode on the paddles): tcu_ctrl.c, pure logic.  This
 * file is its I/O: every id, length, cycle time, E2E data id and signal scaling comes from
 * dbc_gen.h, generated from the DBCs by gen_dbc_header.py.  Frames carry the alive counter
 * (0..14) and CRC-8 SAE J1850 over the data id and payload; received frames with a bad CRC are
 * ignored.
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
#include "tcu_ctrl.h"

#define TICK_NS 10000000ull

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

/* ------------------------------------------------------------------ the TCU's state */
typedef struct {
    ctrl_in in;
    ctrl_out out;
    tcu_ctrl ctrl;
    int inputs_seen;   /* bit per message (ENG_1, ENG_2, SELECTOR, MECH_SPEEDS, MECH_RAILS, ESP) */
} tcu_state;

/* ------------------------------------------------------------------ CAN in */
static void set_if(double *field, double value) {
    if (!isnan(value)) *field = value;
}

static void take(tcu_state *t, const sil_frame *f) {
    const uint8_t *d = f->data;
    ctrl_in *in = &t->in;
    if (f->flags & (SIL_REMOTE | SIL_ERROR_FRAME | SIL_EXTENDED)) return;
#define CHECKED(MSG) \
    (f->id == MSG##_ID && f->bus == MSG##_BUS && f->length == MSG##_DLC && \
     (!MSG##_E2E || d[0] == e2e_crc(d, MSG##_DLC, MSG##_DATA_ID)))
    if (CHECKED(ENG_1)) {
        set_if(&in->engine_rpm, sig_get(d, SIG_ENG_1_EngineSpeed));
        set_if(&in->engine_nm, sig_get(d, SIG_ENG_1_EngineTorqueActual));
        set_if(&in->pedal_pct, sig_get(d, SIG_ENG_1_AcceleratorPedal));
        t->inputs_seen |= 1;
    } else if (CHECKED(ENG_2)) {
        set_if(&in->demand_nm, sig_get(d, SIG_ENG_2_EngineTorqueDemand));
        set_if(&in->max_nm, sig_get(d, SIG_ENG_2_EngineTorqueMax));
        t->inputs_seen |= 2;
    } else if (CHECKED(SELECTOR)) {
        unsigned lever = (unsigned)raw_get(d, SIG_SELECTOR_SelectorLever);
        if (lever <= LEVER_S) in->lever = (int)lever;
        in->paddle_up = (int)raw_get(d, SIG_SELECTOR_PaddleUp);
        in->paddle_down = (int)raw_get(d, SIG_SELECTOR_PaddleDown);
        t->inputs_seen |= 4;
    } else if (CHECKED(MECH_SPEEDS)) {
        set_if(&in->shaft_rpm[0], sig_get(d, SIG_MECH_SPEEDS_Shaft1Speed));
        set_if(&in->shaft_rpm[1], sig_get(d, SIG_MECH_SPEEDS_Shaft2Speed));
        t->inputs_seen |= 8;
    } else if (CHECKED(MECH_RAILS)) {
        set_if(&in->rail_mm[0], sig_get(d, SIG_MECH_RAILS_Rail1Position));
        set_if(&in->rail_mm[1], sig_get(d, SIG_MECH_RAILS_Rail2Position));
        set_if(&in->rail_mm[2], sig_get(d, SIG_MECH_RAILS_Rail3Position));
        set_if(&in->rail_mm[3], sig_get(d, SIG_MECH_RAILS_Rail4Position));
        t->inputs_seen |= 16;
    } else if (CHECKED(ESP_BRAKE)) {
        in->brake = (int)raw_get(d, SIG_ESP_BRAKE_BrakePedalPressed);
        set_if(&in->vehicle_kmh, sig_get(d, SIG_ESP_BRAKE_VehicleSpeed));
        t->inputs_seen |= 32;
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
    const ctrl_out *o = &t->out;
    if (m->id == TCU_CLUTCH_CMD_ID) {
        sig_set(d, SIG_TCU_CLUTCH_CMD_Clutch1PressureCmd, o->clutch_bar[0]);
        sig_set(d, SIG_TCU_CLUTCH_CMD_Clutch2PressureCmd, o->clutch_bar[1]);
    } else if (m->id == TCU_RAIL_CMD_ID) {
        sig_set(d, SIG_TCU_RAIL_CMD_Rail1Target, o->rail_mm[0]);
        sig_set(d, SIG_TCU_RAIL_CMD_Rail2Target, o->rail_mm[1]);
        sig_set(d, SIG_TCU_RAIL_CMD_Rail3Target, o->rail_mm[2]);
        sig_set(d, SIG_TCU_RAIL_CMD_Rail4Target, o->rail_mm[3]);
    } else if (m->id == TCU_ENG_REQ_ID) {
        sig_set(d, SIG_TCU_ENG_REQ_InterventionType, o->intervention);
        sig_set(d, SIG_TCU_ENG_REQ_TorqueRequest, o->intervention ? o->request_nm : 0.0);
    } else if (m->id == TCU_STATUS_ID) {
        sig_set(d, SIG_TCU_STATUS_GearActual, o->gear_actual);
        sig_set(d, SIG_TCU_STATUS_GearTarget, o->gear_target);
        sig_set(d, SIG_TCU_STATUS_SelectorActual, o->selector);
        sig_set(d, SIG_TCU_STATUS_ShiftActive, o->shift_active);
        sig_set(d, SIG_TCU_STATUS_LimpHome, 0);
        sig_set(d, SIG_TCU_STATUS_TcuState, t->ctrl.mode == M_INIT ? 0 : 1);
        sig_set(d, SIG_TCU_STATUS_ActiveDtc, 0);
        sig_set(d, SIG_TCU_STATUS_DtcCount, 0);
    } else if (m->id == TCU_DISPLAY_ID) {
        sig_set(d, SIG_TCU_DISPLAY_DisplayGear, o->display_gear);
        sig_set(d, SIG_TCU_DISPLAY_DisplayMode, o->selector);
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
    t.in.lever = LEVER_UNKNOWN;
    ctrl_init(&t.ctrl);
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
        ctrl_step(&t.ctrl, &t.in, (double)TICK_NS / 1e9, &t.out);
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
    fprintf(stderr, "tcu: the bench ended the run at t = %.3f s in gear %d\n", c.now_ns / 1e9, t.out.gear_actual);
    sil_close(&c);
    return 0;
}
