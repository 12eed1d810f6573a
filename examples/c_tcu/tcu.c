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
 * (0..14) and CRC-8 SAE J1850 over the data id and payload; a received frame with a wrong
 * length, CRC or alive counter is not used.
 *
 * Diagnostics in its own numbering (uds.c: fault memory, UDS on ISO-TP at 0x7E1/0x7E9/0x7DF):
 * per received message a "missing" DTC (U15xx-87: no frame for five cycles, at least 50 ms)
 * and an "invalid" one (U15xx-81: frames, but none valid for as long); clutch pressure below
 * its command, line pressure low, clutch over temperature (P17xx).  A fault heals 200 ms after
 * it is gone; a missing or invalid input the strategy needs holds the gear.  Its DIDs are
 * 0xFD10-0xFD15, 0xFD20 (creep torque, writable in the extended session) and 0xF189; the
 * snapshot record 0x20 holds 0xFD10-0xFD13.  tcu_description.yaml says all of it in the
 * bench's vocabulary.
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
#include "uds.h"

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

/* ------------------------------------------------------------------ the DTC catalogue */
/* Its own numbering: network DTCs U15xx-87 (message missing) and U15xx-81 (invalid: CRC,
 * counter, length) per received message, component DTCs P17xx with their failure types.  The
 * 16-bit code TCU_STATUS.ActiveDtc shows is the number's low two bytes. */
enum {
    RX_ENG_1, RX_ENG_2, RX_SELECTOR, RX_ESP_WHEELS, RX_ESP_BRAKE,
    RX_MECH_SPEEDS, RX_MECH_CLUTCH, RX_MECH_RAILS, RX_MECH_TEMPS, N_RX
};
enum {
    D_CLUTCH1_PRESSURE = 2 * N_RX, D_CLUTCH2_PRESSURE, D_LINE_PRESSURE, D_CLUTCH1_TEMP,
    D_CLUTCH2_TEMP, D_OUTPUT_SPEED, D_VEHICLE_SPEED, D_SHAFT1_SPEED, D_SHAFT2_SPEED,
    D_CLUTCH1_SLIP, D_CLUTCH2_SLIP, D_SYNC_RAIL1, D_SYNC_RAIL2, D_SYNC_RAIL3, D_SYNC_RAIL4, N_DTC
};
#define NET(hi, ftb) {0xD50000u | ((hi) << 8) | (ftb), (uint16_t)(((hi) << 8) | (ftb)), 0, 0}
static const dtc_def DTCS[N_DTC] = {
    NET(0x01, 0x87), NET(0x01, 0x81), /* ENG_1 */
    NET(0x02, 0x87), NET(0x02, 0x81), /* ENG_2 */
    NET(0x03, 0x87), NET(0x03, 0x81), /* SELECTOR */
    NET(0x04, 0x87), NET(0x04, 0x81), /* ESP_WHEELS */
    NET(0x05, 0x87), NET(0x05, 0x81), /* ESP_BRAKE */
    NET(0x11, 0x87), NET(0x11, 0x81), /* MECH_SPEEDS */
    NET(0x12, 0x87), NET(0x12, 0x81), /* MECH_CLUTCH */
    NET(0x13, 0x87), NET(0x13, 0x81), /* MECH_RAILS */
    NET(0x14, 0x87), NET(0x14, 0x81), /* MECH_TEMPS */
    {0x17A192u, 0xA192u, 1, 0},       /* clutch 1 pressure below command */
    {0x17A292u, 0xA292u, 1, 0},       /* clutch 2 pressure below command */
    {0x17A392u, 0xA392u, 1, 0},       /* line pressure low */
    {0x17B198u, 0xB198u, 0, 0},       /* clutch 1 over temperature */
    {0x17B298u, 0xB298u, 0, 0},       /* clutch 2 over temperature */
    {0x17C164u, 0xC164u, 1, 1},       /* output speed outside the wheel speeds */
    {0x17C264u, 0xC264u, 0, 1},       /* ESP vehicle speed against wheels and output */
    {0x17C364u, 0xC364u, 1, 1},       /* input shaft 1 against output x engaged ratio */
    {0x17C464u, 0xC464u, 1, 1},       /* input shaft 2 against output x engaged ratio */
    {0x17A400u, 0xA400u, 1, 1},       /* clutch 1 slips although commanded locked */
    {0x17A500u, 0xA500u, 1, 1},       /* clutch 2 slips although commanded locked */
    {0x17D171u, 0xD171u, 1, 1},       /* rail 1 (gears 1/3) does not engage */
    {0x17D271u, 0xD271u, 1, 1},       /* rail 2 (gears 5/R) */
    {0x17D371u, 0xD371u, 1, 1},       /* rail 3 (gears 2/4) */
    {0x17D471u, 0xD471u, 1, 1},       /* rail 4 (gear 6) */
};

/* monitor timing (s): the description's debounce_ms and heal_ms say the same */
#define ENABLE_S 0.25          /* monitoring starts this long after ignition on */
#define HEAL_S 0.2             /* a fault gone this long passes the test again */
#define PRESSURE_DEBOUNCE_S 0.25
#define LINE_DEBOUNCE_S 0.5
#define TEMP_DEBOUNCE_S 0.1
#define TEMP_LIMIT_C 300.0
#define SPEED_DEBOUNCE_S 0.3
#define SPEED_TOL_KMH 6.0      /* or 10 %, the larger */
#define SHAFT_TOL_RPM 250.0    /* plus 5 % */
#define OPEN_LIMIT_RPM 3000.0  /* no clutch carries: the engine is held near this */
#define SLIP_RPM 150.0         /* a clutch commanded locked slipping more than this ... */
#define SLIP_DEBOUNCE_S 0.3    /* ... for this long */
#define SYNC_S 0.6             /* a fork commanded to a gear not there after this */

typedef struct {
    double fault_since, ok_since; /* < 0: not */
    int failed;
} monitor;

typedef struct {
    double last_any, last_good; /* virtual time of the last frame, the last valid one */
    int counter;                /* last alive counter, -1 none */
} rx_watch;

/* ------------------------------------------------------------------ the TCU's state */
typedef struct {
    ctrl_in in;
    ctrl_out out;
    tcu_ctrl ctrl;
    double now_s;
    rx_watch rx[N_RX];
    monitor mon[N_DTC];
    dtc_record records[N_DTC];
    dtc_memory dtcs;
    uds_server uds;
    int ignition, ignition_seen;
    int limp_neutral;          /* hydraulics failed: both clutches open to the cycle's end */
    int limp_shaft;            /* bit per shaft (0 odd, 1 even) that may not drive this cycle */
    double rail_cmd_since[4];  /* since when each rail is commanded to its present target */
    double rail_cmd[4];
    unsigned blocked;          /* gears whose fork failed, to the cycle's end */
    double ignition_on_s;
    double clutch_bar[2], line_bar, clutch_temp_c[2];
    double wheel_kmh[4], esp_kmh, output_rpm;
    double creep_nm;           /* calibration DID 0xFD20 */
    sil_client *client;
} tcu_state;

#define OUTPUT_RPM_PER_KMH 8.842 /* OutputSpeed per km/h: 60 / (2 pi 0.3 m 3.6) */

static const double RX_TIMEOUT_S[N_RX] = {
    /* five cycles, at least 50 ms */
    0.05, 0.1, 0.1, 0.05, 0.1, 0.05, 0.05, 0.05, 0.5,
};

/* ------------------------------------------------------------------ CAN in */
/* A frame of one of our inputs: valid when its length, CRC and alive counter (one or two on
 * from the last, 0..14) are right and (good()) no signal holds Init or Error; an invalid
 * frame's data are not used. */
static int valid(tcu_state *t, int k, const sil_frame *f, unsigned dlc, unsigned data_id, int e2e) {
    rx_watch *w = &t->rx[k];
    const uint8_t *d = f->data;
    int fresh = t->now_s - w->last_any > RX_TIMEOUT_S[k]; /* after a gap any counter goes */
    w->last_any = t->now_s;
    if (f->length != dlc) return 0;
    if (e2e) {
        if (d[0] != e2e_crc(d, dlc, data_id)) return 0;
        int counter = d[1] & 0x0F, ok = 1;
        if (w->counter >= 0 && !fresh) {
            int delta = (counter - w->counter + 15) % 15;
            ok = delta == 1 || delta == 2;
        }
        w->counter = counter;
        if (!ok || counter > 14) return 0;
    }
    return 1;
}

/* The frame's signals are believed only when none holds its Init or Error code. */
static int good(tcu_state *t, int k, const double *v, int n) {
    for (int i = 0; i < n; i++)
        if (isnan(v[i])) return 0;
    t->rx[k].last_good = t->now_s;
    return 1;
}

static void take(tcu_state *t, const sil_frame *f) {
    const uint8_t *d = f->data;
    ctrl_in *in = &t->in;
    if (f->flags & (SIL_REMOTE | SIL_ERROR_FRAME | SIL_EXTENDED)) return;
#define IS(MSG) (f->id == MSG##_ID && f->bus == MSG##_BUS)
#define OK(K, MSG) valid(t, K, f, MSG##_DLC, MSG##_DATA_ID, MSG##_E2E)
#define GOOD(K, ...) good(t, K, (const double[]){__VA_ARGS__}, \
                          (int)(sizeof((const double[]){__VA_ARGS__}) / sizeof(double)))
    if (f->bus == DBC_BUS_VEHICLE && (f->id == UDS_REQUEST_ID || f->id == UDS_FUNCTIONAL_ID)) {
        uds_frame(&t->uds, f->id, d, f->length, t->now_s);
    } else if (IS(IGNITION)) {
        if (f->length == IGNITION_DLC && d[0] == e2e_crc(d, IGNITION_DLC, IGNITION_DATA_ID)) {
            int on = (int)raw_get(d, SIG_IGNITION_Terminal15);
            if (t->ignition_seen && on != t->ignition) {
                if (on) {
                    dtc_start_cycle(&t->dtcs);
                    t->ignition_on_s = t->now_s;
                    t->limp_neutral = t->limp_shaft = 0;
                    t->blocked = 0;
                } else {
                    dtc_end_cycle(&t->dtcs);
                }
            } else if (!t->ignition_seen && on) {
                t->ignition_on_s = t->now_s;
            }
            t->ignition = on;
            t->ignition_seen = 1;
        }
    } else if (IS(ENG_1)) {
        if (!OK(RX_ENG_1, ENG_1)) return;
        double rpm = sig_get(d, SIG_ENG_1_EngineSpeed), nm = sig_get(d, SIG_ENG_1_EngineTorqueActual);
        double pedal = sig_get(d, SIG_ENG_1_AcceleratorPedal);
        if (!GOOD(RX_ENG_1, rpm, nm, pedal)) return;
        in->engine_rpm = rpm;
        in->engine_nm = nm;
        in->pedal_pct = pedal;
    } else if (IS(ENG_2)) {
        if (!OK(RX_ENG_2, ENG_2)) return;
        double demand = sig_get(d, SIG_ENG_2_EngineTorqueDemand), max = sig_get(d, SIG_ENG_2_EngineTorqueMax);
        if (!GOOD(RX_ENG_2, demand, max)) return;
        in->demand_nm = demand;
        in->max_nm = max;
    } else if (IS(SELECTOR)) {
        if (!OK(RX_SELECTOR, SELECTOR)) return;
        unsigned lever = (unsigned)raw_get(d, SIG_SELECTOR_SelectorLever);
        if (!GOOD(RX_SELECTOR, lever <= LEVER_S ? 0.0 : NAN)) return;
        in->lever = (int)lever;
        in->paddle_up = (int)raw_get(d, SIG_SELECTOR_PaddleUp);
        in->paddle_down = (int)raw_get(d, SIG_SELECTOR_PaddleDown);
    } else if (IS(ESP_WHEELS)) {
        if (!OK(RX_ESP_WHEELS, ESP_WHEELS)) return;
        double w[4] = {sig_get(d, SIG_ESP_WHEELS_WheelSpeedFL), sig_get(d, SIG_ESP_WHEELS_WheelSpeedFR),
                       sig_get(d, SIG_ESP_WHEELS_WheelSpeedRL), sig_get(d, SIG_ESP_WHEELS_WheelSpeedRR)};
        if (!GOOD(RX_ESP_WHEELS, w[0], w[1], w[2], w[3])) return;
        memcpy(t->wheel_kmh, w, sizeof w);
    } else if (IS(ESP_BRAKE)) {
        if (!OK(RX_ESP_BRAKE, ESP_BRAKE)) return;
        double v = sig_get(d, SIG_ESP_BRAKE_VehicleSpeed);
        if (!GOOD(RX_ESP_BRAKE, v)) return;
        in->brake = (int)raw_get(d, SIG_ESP_BRAKE_BrakePedalPressed);
        t->esp_kmh = v;
    } else if (IS(MECH_SPEEDS)) {
        if (!OK(RX_MECH_SPEEDS, MECH_SPEEDS)) return;
        double s1 = sig_get(d, SIG_MECH_SPEEDS_Shaft1Speed), s2 = sig_get(d, SIG_MECH_SPEEDS_Shaft2Speed);
        double out = sig_get(d, SIG_MECH_SPEEDS_OutputSpeed);
        if (!GOOD(RX_MECH_SPEEDS, s1, s2, out)) return;
        in->shaft_rpm[0] = s1;
        in->shaft_rpm[1] = s2;
        t->output_rpm = out;
        /* the controller's vehicle speed: the driven wheels' (the speed its gears see) */
        in->vehicle_kmh = fabs(out) / OUTPUT_RPM_PER_KMH;
    } else if (IS(MECH_CLUTCH)) {
        if (!OK(RX_MECH_CLUTCH, MECH_CLUTCH)) return;
        double p1 = sig_get(d, SIG_MECH_CLUTCH_Clutch1Pressure), p2 = sig_get(d, SIG_MECH_CLUTCH_Clutch2Pressure);
        double line = sig_get(d, SIG_MECH_CLUTCH_LinePressure);
        if (!GOOD(RX_MECH_CLUTCH, p1, p2, line)) return;
        t->clutch_bar[0] = p1;
        t->clutch_bar[1] = p2;
        t->line_bar = line;
    } else if (IS(MECH_RAILS)) {
        if (!OK(RX_MECH_RAILS, MECH_RAILS)) return;
        double r[4] = {sig_get(d, SIG_MECH_RAILS_Rail1Position), sig_get(d, SIG_MECH_RAILS_Rail2Position),
                       sig_get(d, SIG_MECH_RAILS_Rail3Position), sig_get(d, SIG_MECH_RAILS_Rail4Position)};
        if (!GOOD(RX_MECH_RAILS, r[0], r[1], r[2], r[3])) return;
        memcpy(in->rail_mm, r, sizeof r);
    } else if (IS(MECH_TEMPS)) {
        if (!OK(RX_MECH_TEMPS, MECH_TEMPS)) return;
        double c1 = sig_get(d, SIG_MECH_TEMPS_Clutch1Temp), c2 = sig_get(d, SIG_MECH_TEMPS_Clutch2Temp);
        if (!GOOD(RX_MECH_TEMPS, c1, c2)) return;
        t->clutch_temp_c[0] = c1;
        t->clutch_temp_c[1] = c2;
    }
    /* anything else (other ids, our own matrix's other messages): not ours */
#undef IS
#undef OK
#undef GOOD
}

/* ------------------------------------------------------------------ DIDs */
#define DID_VEHICLE_SPEED 0xFD10u /* uint16, 0.01 km/h: the ESP's vehicle speed */
#define DID_ENGINE_SPEED 0xFD11u  /* uint16, 1 rpm */
#define DID_GEAR 0xFD12u          /* bits: actual (4), target (4); 0 N, 1-6, 7 R */
#define DID_CLUTCH_TEMPS 0xFD13u  /* int16 clutch 1, int16 clutch 2, 0.1 degC */
#define DID_KISS_POINTS 0xFD14u   /* uint8 clutch 1, uint8 clutch 2, 0.01 bar */
#define DID_DTC_COUNT 0xFD15u     /* uint8 */
#define DID_CREEP 0xFD20u         /* uint8, Nm, 0-80: calibration, writable (extended session) */
#define DID_SW_VERSION 0xF189u    /* ascii, 10 */
#define SW_VERSION "CTCU 1.1.0"

static unsigned clampu(double v, double hi) { return v <= 0 ? 0u : (v >= hi ? (unsigned)hi : (unsigned)llround(v)); }

static int read_did(void *ctx, uint16_t did, uint8_t *b, size_t cap) {
    tcu_state *t = ctx;
    if (cap < 16) return -1;
    switch (did) {
    case DID_VEHICLE_SPEED: {
        unsigned v = clampu(t->esp_kmh * 100.0, 65535); /* the ESP's, as received */
        b[0] = (uint8_t)(v >> 8);
        b[1] = (uint8_t)v;
        return 2;
    }
    case DID_ENGINE_SPEED: {
        unsigned v = clampu(t->in.engine_rpm, 65535);
        b[0] = (uint8_t)(v >> 8);
        b[1] = (uint8_t)v;
        return 2;
    }
    case DID_GEAR:
        b[0] = (uint8_t)(((t->out.gear_actual & 0x0F) << 4) | (t->out.gear_target & 0x0F));
        return 1;
    case DID_CLUTCH_TEMPS:
        for (int i = 0; i < 2; i++) {
            int v = (int)lround(t->clutch_temp_c[i] * 10.0);
            b[2 * i] = (uint8_t)((unsigned)v >> 8);
            b[2 * i + 1] = (uint8_t)v;
        }
        return 4;
    case DID_KISS_POINTS:
        b[0] = b[1] = 80; /* 0.80 bar */
        return 2;
    case DID_DTC_COUNT:
        b[0] = (uint8_t)dtc_count(&t->dtcs);
        return 1;
    case DID_CREEP:
        b[0] = (uint8_t)clampu(t->creep_nm, 255);
        return 1;
    case DID_SW_VERSION:
        memcpy(b, SW_VERSION, 10);
        return 10;
    default:
        return -1;
    }
}

static int writable(void *ctx, uint16_t did) { (void)ctx; return did == DID_CREEP; }

static int write_did(void *ctx, uint16_t did, const uint8_t *data, size_t len, int *known) {
    tcu_state *t = ctx;
    *known = did == DID_CREEP;
    if (!*known) return 0x31;
    if (len != 1) return 0x13;
    if (data[0] > 80) return 0x31;
    t->creep_nm = data[0];
    t->ctrl.creep_nm = data[0];
    return 0;
}

static double vehicle_kmh(void *ctx) { return ((tcu_state *)ctx)->in.vehicle_kmh; }

static void reset(void *ctx) { /* a hard reset: the strategy restarts, the fault memory stays */
    tcu_state *t = ctx;
    ctrl_init(&t->ctrl);
    t->ctrl.creep_nm = t->creep_nm;
}

static void uds_send(void *ctx, uint32_t id, const uint8_t *data8) {
    tcu_state *t = ctx;
    sil_send(t->client, DBC_BUS_VEHICLE, id, 0, data8, 8);
}

/* The snapshot record 0x20: vehicle speed, engine speed, gear, clutch temperatures. */
static size_t snapshot(tcu_state *t, uint8_t *s) {
    static const uint16_t dids[] = {DID_VEHICLE_SPEED, DID_ENGINE_SPEED, DID_GEAR, DID_CLUTCH_TEMPS};
    size_t n = 0;
    s[n++] = 4;
    for (int i = 0; i < 4; i++) {
        s[n++] = (uint8_t)(dids[i] >> 8);
        s[n++] = (uint8_t)dids[i];
        n += (size_t)read_did(t, dids[i], s + n, 16);
    }
    return n;
}

/* ------------------------------------------------------------------ monitors */
static void judge(tcu_state *t, int i, int fault, double debounce_s) {
    monitor *m = &t->mon[i];
    double now = t->now_s;
    if (fault) {
        m->ok_since = -1;
        if (m->fault_since < 0) m->fault_since = now;
        if (!m->failed && now - m->fault_since + 1e-9 >= debounce_s) {
            uint8_t s[SNAPSHOT_MAX];
            size_t n = snapshot(t, s);
            m->failed = 1;
            dtc_fail(&t->dtcs, (size_t)i, s, n);
        } else if (m->failed) {
            dtc_fail(&t->dtcs, (size_t)i, NULL, 0);
        }
    } else {
        m->fault_since = -1;
        if (m->ok_since < 0) m->ok_since = now;
        if (now - m->ok_since + 1e-9 >= (m->failed ? HEAL_S : 0.0)) {
            m->failed = 0;
            dtc_pass(&t->dtcs, (size_t)i);
        }
    }
}

static int believed(const tcu_state *t, int k) {
    return !t->mon[2 * k].failed && !t->mon[2 * k + 1].failed && t->mon[2 * k].fault_since < 0 &&
           t->mon[2 * k + 1].fault_since < 0;
}

static int active(const tcu_state *t, int i) { return (t->dtcs.rec[i].status & DTC_TF) != 0; }

/* The speeds against each other: the output speed within the band of the four wheel speeds;
 * the ESP's vehicle speed implausible only when it disagrees with every reference there is
 * (so a wrong wheel or output speed is not blamed on it); each input shaft against the output
 * speed x the ratio of the gear engaged on it, while the output speed is believed. */
static void speed_monitors(tcu_state *t) {
    int wheels = believed(t, RX_ESP_WHEELS), shafts = believed(t, RX_MECH_SPEEDS);
    double lo = t->wheel_kmh[0], hi = t->wheel_kmh[0];
    for (int i = 1; i < 4; i++) {
        if (t->wheel_kmh[i] < lo) lo = t->wheel_kmh[i];
        if (t->wheel_kmh[i] > hi) hi = t->wheel_kmh[i];
    }
    double tol = hi * 0.1 > SPEED_TOL_KMH ? hi * 0.1 : SPEED_TOL_KMH;
    double v_out = fabs(t->output_rpm) / OUTPUT_RPM_PER_KMH;
    int out_bad = wheels && shafts && (v_out > hi + tol || v_out < lo - tol);
    judge(t, D_OUTPUT_SPEED, out_bad, SPEED_DEBOUNCE_S);
    if (believed(t, RX_ESP_BRAKE) && (wheels || shafts)) {
        double v = t->esp_kmh, out_tol = v_out * 0.1 > SPEED_TOL_KMH ? v_out * 0.1 : SPEED_TOL_KMH;
        int off_wheels = !wheels || v > hi + tol || v < lo - tol;
        int off_output = !shafts || fabs(v - v_out) > out_tol;
        judge(t, D_VEHICLE_SPEED, off_wheels && off_output, SPEED_DEBOUNCE_S);
    }
    int output_believed = shafts && !out_bad && !active(t, D_OUTPUT_SPEED);
    for (int s = 0; s < 2; s++) {
        int gear = ctrl_gear_on_rails(t->in.rail_mm, s);
        int bad = 0;
        if (output_believed && believed(t, RX_MECH_RAILS) && gear) {
            double expected = fabs(t->output_rpm) * ctrl_overall(gear);
            bad = fabs(t->in.shaft_rpm[s] - expected) > SHAFT_TOL_RPM + 0.05 * expected;
        }
        judge(t, D_SHAFT1_SPEED + s, bad, SPEED_DEBOUNCE_S);
    }
}

static void monitors(tcu_state *t, const ctrl_out *o) {
    double now = t->now_s;
    if (!t->ignition || now - t->ignition_on_s < ENABLE_S) {
        for (int i = 0; i < N_DTC; i++) t->mon[i].fault_since = t->mon[i].ok_since = -1;
        for (int k = 0; k < N_RX; k++) t->rx[k].last_any = t->rx[k].last_good = now;
        return;
    }
    for (int k = 0; k < N_RX; k++) {
        double T = RX_TIMEOUT_S[k];
        int lost = now - t->rx[k].last_any > T + 1e-9;
        int bad = !lost && now - t->rx[k].last_good > T + 1e-9;
        judge(t, 2 * k, lost, 0.0);
        judge(t, 2 * k + 1, bad, 0.0);
    }
    int clutch_data = !t->mon[2 * RX_MECH_CLUTCH].failed && !t->mon[2 * RX_MECH_CLUTCH + 1].failed;
    for (int c = 0; c < 2; c++) {
        double cmd = o->clutch_bar[c];
        judge(t, D_CLUTCH1_PRESSURE + c, clutch_data && cmd >= 2.0 && t->clutch_bar[c] < cmd - 1.5,
              PRESSURE_DEBOUNCE_S);
        int temps = !t->mon[2 * RX_MECH_TEMPS].failed && !t->mon[2 * RX_MECH_TEMPS + 1].failed;
        judge(t, D_CLUTCH1_TEMP + c, temps && t->clutch_temp_c[c] > TEMP_LIMIT_C, TEMP_DEBOUNCE_S);
    }
    judge(t, D_LINE_PRESSURE, clutch_data && t->in.engine_rpm > 500 && t->line_bar < 8.0,
          LINE_DEBOUNCE_S);
    speed_monitors(t);
    int locked = ctrl_locked_shaft(&t->ctrl);
    for (int c = 0; c < 2; c++) {
        int slipping = locked == c && believed(t, RX_ENG_1) && believed(t, RX_MECH_SPEEDS) &&
                       fabs(t->in.engine_rpm - t->in.shaft_rpm[c]) > SLIP_RPM;
        judge(t, D_CLUTCH1_SLIP + c, slipping, SLIP_DEBOUNCE_S);
    }
    /* a fork commanded to a gear and not there within SYNC_S: that gear is not to be used */
    static const int gear_of[4][2] = {{1, 3}, {5, 7}, {2, 4}, {6, 0}}; /* (-), (+); 7: R */
    for (int r = 0; r < 4; r++) {
        double cmd = o->rail_mm[r];
        if (cmd != t->rail_cmd[r]) {
            t->rail_cmd[r] = cmd;
            t->rail_cmd_since[r] = now;
        }
        int stuck = believed(t, RX_MECH_RAILS) && cmd != 0.0 &&
                    fabs(t->in.rail_mm[r] - cmd) > 2.0 && now - t->rail_cmd_since[r] > SYNC_S;
        if (stuck) t->blocked |= 1u << gear_of[r][cmd > 0];
        judge(t, D_SYNC_RAIL1 + r, stuck, 0.0);
    }
}

/* How many received messages are missing or invalid now. */
static int inputs_lost(const tcu_state *t) {
    int n = 0;
    for (int k = 0; k < N_RX; k++) n += t->mon[2 * k].failed || t->mon[2 * k + 1].failed;
    return n;
}

/* An input the strategy needs is invalid, or a speed it shifts on implausible: hold the gear
 * (no shift on stale or wrong data). */
static int inputs_degraded(const tcu_state *t) {
    static const int holds[] = {D_OUTPUT_SPEED, D_SHAFT1_SPEED, D_SHAFT2_SPEED};
    for (size_t i = 0; i < sizeof holds / sizeof holds[0]; i++)
        if (active(t, holds[i])) return 1;
    static const int needed[] = {RX_ENG_1, RX_ENG_2, RX_SELECTOR, RX_ESP_BRAKE, RX_MECH_SPEEDS,
                                 RX_MECH_RAILS};
    for (size_t i = 0; i < sizeof needed / sizeof needed[0]; i++) {
        int k = needed[i];
        if (t->mon[2 * k].failed || t->mon[2 * k + 1].failed) return 1;
        if (t->mon[2 * k].fault_since >= 0 || t->mon[2 * k + 1].fault_since >= 0) return 1;
    }
    return 0;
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
        int active = dtc_active(&t->dtcs);
        /* limp home: on one shaft, in neutral, or holding the gear while two or more inputs
           are missing at once; any other active DTC is Degraded */
        int limp = t->limp_neutral || t->limp_shaft || inputs_lost(t) >= 2;
        sig_set(d, SIG_TCU_STATUS_LimpHome, limp);
        sig_set(d, SIG_TCU_STATUS_TcuState,
                t->ctrl.mode == M_INIT ? 0 : (limp ? 3 : (active >= 0 ? 2 : 1)));
        sig_set(d, SIG_TCU_STATUS_ActiveDtc, active >= 0 ? DTCS[active].status_code : 0);
        sig_set(d, SIG_TCU_STATUS_DtcCount, dtc_count(&t->dtcs));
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
    static tcu_state t;
    memset(&t, 0, sizeof t);
    t.in.lever = LEVER_UNKNOWN;
    t.in.shaft_out = -1;
    t.client = &c;
    t.creep_nm = 30.0;
    ctrl_init(&t.ctrl);
    t.ctrl.creep_nm = t.creep_nm;
    for (int k = 0; k < N_RX; k++) t.rx[k].counter = -1;
    for (int i = 0; i < N_DTC; i++) t.mon[i].fault_since = t.mon[i].ok_since = -1;
    dtc_init(&t.dtcs, DTCS, t.records, N_DTC);
    uds_port port = {&t, read_did, write_did, writable, vehicle_kmh, reset, uds_send};
    uds_init(&t.uds, &port, &t.dtcs);
    int r;
    while ((r = sil_next_step(&c)) == 1) {
        uint64_t now = sil_now_ns(&c);
        if (now >= exit_at) _exit(3); /* a crash: no goodbye */
        if (now >= hang_at) {
            fprintf(stderr, "tcu: hanging at t = %.3f s as told\n", now / 1e9);
            for (;;) pause();
        }
        t.now_s = (double)now / 1e9;
        sil_frame f;
        for (int bus = 0; bus < 2; bus++)
            while (sil_recv(&c, bus, &f)) take(&t, &f);
        t.in.limp = inputs_degraded(&t);
        for (int c = 0; c < 2; c++)
            if (active(&t, D_CLUTCH1_PRESSURE + c) || active(&t, D_CLUTCH1_SLIP + c) ||
                active(&t, D_SHAFT1_SPEED + c))
                t.limp_shaft |= 1 << c; /* limp home on the other shaft, to the cycle's end */
        if (t.limp_shaft == 3 || active(&t, D_LINE_PRESSURE)) t.limp_neutral = 1;
        t.in.shaft_out = t.limp_shaft == 1 ? 0 : (t.limp_shaft == 2 ? 1 : -1);
        t.in.blocked = t.blocked;
        ctrl_step(&t.ctrl, &t.in, (double)TICK_NS / 1e9, &t.out);
        if (t.limp_neutral) { /* no clutch or no line pressure to trust: no drive this cycle */
            t.out.clutch_bar[0] = t.out.clutch_bar[1] = 0.0;
            t.out.gear_actual = t.out.gear_target = t.out.shift_active = 0;
            t.out.intervention = 0;
        }
        if (t.clutch_bar[0] < 1.0 && t.clutch_bar[1] < 1.0 && t.in.engine_rpm > OPEN_LIMIT_RPM) {
            /* no clutch carries: hold the engine near OPEN_LIMIT_RPM instead of its limiter */
            double limit = t.in.demand_nm - 0.2 * (t.in.engine_rpm - OPEN_LIMIT_RPM);
            t.out.intervention = 1;
            t.out.request_nm = limit > 0 ? limit : 0.0;
        }
        if (t.mon[2 * RX_ENG_1].failed || t.mon[2 * RX_ENG_1 + 1].failed)
            t.out.intervention = 0; /* the engine cannot be trusted with a request */
        monitors(&t, &t.out);
        uds_poll(&t.uds, t.now_s);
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
