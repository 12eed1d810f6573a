/* dct-hil's test Network FMU: an FMI 3.0 co-simulation FMU with one FMI-LS-BUS CAN terminal.
 *
 * Like the FMI-LS-BUS demo `can-node-triggered-output` it configures 100 kbit/s and
 * BUFFER_AND_RETRANSMIT at start-up and sends id 0x1 with the 4 bytes 01 02 03 04 every
 * PERIOD_MS (300) on a triggered output clock.  Its schedule is kept in integer nanoseconds,
 * so the frames fall on exact multiples of the period.  Variants for the tests (-D...):
 *   ECHO          also sends id 0x2 at each period: what it received so far
 *                 (u32 Transmit operations, u16 Confirms, u8 Format Errors, u8 Bus Errors)
 *   BAD_OP        its first Tx_Data also holds an operation with an undefined OP code
 *   FAIL_AT=S     fmi3DoStep returns FAIL_STATUS (default fmi3Error) once it reaches S seconds
 *   CRASH_AT=S    fmi3DoStep raises SIGSEGV once it reaches S seconds (a crashing FMU)
 *   WAKEUP        its first transmission also carries a Wakeup operation
 *   COUNT_WAKEUPS the echo's last byte counts the Wakeup operations received (not Bus Errors)
 *   BUS_OFF_AT=S  reports Status BUS_OFF from S seconds on and goes on transmitting
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <signal.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3_cs.h"
#include "lsbus_can.h"

#ifndef PERIOD_MS
#define PERIOD_MS 300
#endif
#ifndef FAIL_STATUS
#define FAIL_STATUS fmi3Error
#endif

enum { VR_TIME = 0, VR_RX_DATA = 1, VR_TX_DATA = 2, VR_RX_CLOCK = 3, VR_TX_CLOCK = 4, VR_NOTIFY = 10 };

typedef struct {
    lsbus_buffer tx;
    uint8_t rx[65536];
    size_t rx_len;
    bool rx_clock, tx_clock, notify;
    uint64_t next_ns;
    uint32_t rx_frames;
    uint16_t confirms;
    uint8_t format_errors, bus_errors, wakeups;
    int bad_op_sent, wakeup_sent, bus_off_sent;
} node;

#define APP ((node *)inst->app)

static uint64_t to_ns(double t) { return (uint64_t)llround(t * 1e9); }

void *app_new(fmu_instance *inst) {
    (void)inst;
    node *n = calloc(1, sizeof *n);
    if (!n) return NULL;
    n->next_ns = (uint64_t)PERIOD_MS * 1000000ull;
    return n;
}

void app_free(void *app) { free(app); }

fmi3Status app_enter_initialization(fmu_instance *inst, double start_time) {
    (void)start_time;
    /* the bus configuration goes out with the first Tx_Data (Event Mode after initialization) */
    lsbus_config_baudrate(&APP->tx, 100000);
    lsbus_config_arbitration(&APP->tx, LSBUS_BUFFER_AND_RETRANSMIT);
    return fmi3OK;
}

fmi3Status app_exit_initialization(fmu_instance *inst) {
    APP->tx_clock = APP->tx.len > 0;
    return fmi3OK;
}

fmi3Status app_do_step(fmu_instance *inst, double t, double h, bool *event) {
    node *n = APP;
    uint64_t end = to_ns(t + h);
#ifdef CRASH_AT
    if (end >= to_ns(CRASH_AT)) raise(SIGSEGV);
#endif
#ifdef FAIL_AT
    if (end >= to_ns(FAIL_AT)) {
        fmu_log(inst, FAIL_STATUS, "logStatusError", "failing at t = %.3f s as built (FAIL_AT)", (t + h));
        return FAIL_STATUS;
    }
#endif
    while (n->next_ns <= end) {
        static const uint8_t payload[4] = {1, 2, 3, 4};
        if (lsbus_can_transmit(&n->tx, 0x1, payload, sizeof payload)) break;
#ifdef ECHO
        uint8_t echo[8];
        lsbus_put32(echo, n->rx_frames);
        echo[4] = (uint8_t)n->confirms;
        echo[5] = (uint8_t)(n->confirms >> 8);
        echo[6] = n->format_errors;
#ifdef COUNT_WAKEUPS
        echo[7] = n->wakeups;
#else
        echo[7] = n->bus_errors;
#endif
        lsbus_can_transmit(&n->tx, 0x2, echo, sizeof echo);
#endif
#ifdef WAKEUP
        if (!n->wakeup_sent) {
            lsbus_begin(&n->tx, LSBUS_WAKEUP, 0);
            n->wakeup_sent = 1;
        }
#endif
#ifdef BUS_OFF_AT
        if (!n->bus_off_sent && n->next_ns >= to_ns(BUS_OFF_AT)) {
            lsbus_status(&n->tx, LSBUS_BUS_OFF);
            n->bus_off_sent = 1;
        }
#endif
#ifdef BAD_OP
        if (!n->bad_op_sent) {
            uint8_t *a = lsbus_begin(&n->tx, 0x99, 2);
            if (a) { a[0] = 0xAB; a[1] = 0xCD; }
            n->bad_op_sent = 1;
        }
#endif
        n->next_ns += (uint64_t)PERIOD_MS * 1000000ull;
    }
    if (n->tx.len) {
        n->tx_clock = true;
        *event = true;
    }
    return fmi3OK;
}

fmi3Status app_update(fmu_instance *inst, bool *more, bool *terminate) {
    node *n = APP;
    *more = false;
    *terminate = false;
    if (n->rx_clock) {
        size_t pos = 0;
        lsbus_op op;
        while (lsbus_next(n->rx, n->rx_len, &pos, &op)) {
            if (op.code == LSBUS_CAN_TRANSMIT || op.code == LSBUS_CANFD_TRANSMIT) n->rx_frames++;
            else if (op.code == LSBUS_CONFIRM) n->confirms++;
            else if (op.code == LSBUS_FORMAT_ERROR) n->format_errors++;
            else if (op.code == LSBUS_BUS_ERROR) n->bus_errors++;
            else if (op.code == LSBUS_WAKEUP) n->wakeups++;
        }
    }
    n->rx_clock = false;
    n->rx_len = 0;
    n->tx_clock = false; /* read by the importer in this Event Mode */
    n->tx.len = 0;
    return fmi3OK;
}

fmi3Status app_get_float64(fmu_instance *inst, fmi3ValueReference vr, double *value) {
    if (vr == VR_TIME) { *value = inst->time; return fmi3OK; }
    return fmi3Error;
}

fmi3Status app_set_float64(fmu_instance *inst, fmi3ValueReference vr, double value) {
    (void)inst; (void)vr; (void)value;
    return fmi3Error;
}

fmi3Status app_get_boolean(fmu_instance *inst, fmi3ValueReference vr, bool *value) {
    if (vr == VR_NOTIFY) { *value = APP->notify; return fmi3OK; }
    return fmi3Error;
}

fmi3Status app_set_boolean(fmu_instance *inst, fmi3ValueReference vr, bool value) {
    if (vr == VR_NOTIFY && inst->mode == MODE_INSTANTIATED) { APP->notify = value; return fmi3OK; }
    return fmi3Error;
}

fmi3Status app_get_binary(fmu_instance *inst, fmi3ValueReference vr, const fmi3Byte **value, size_t *size) {
    if (vr != VR_TX_DATA) return fmi3Error;
    if (inst->mode == MODE_EVENT && !APP->tx_clock) {
        /* as strict as the LS-BUS demo nodes: Tx_Data only while its clock is active */
        fmu_log(inst, fmi3Error, "logStatusError", "Tx_Data read while Tx_Clock is not active");
        return fmi3Error;
    }
    *value = APP->tx.data;
    *size = APP->tx.len;
    return fmi3OK;
}

fmi3Status app_set_binary(fmu_instance *inst, fmi3ValueReference vr, const fmi3Byte *value, size_t size) {
    node *n = APP;
    if (vr != VR_RX_DATA || !n->rx_clock) {
        fmu_log(inst, fmi3Error, "logStatusError", "Rx_Data set without its clock");
        return fmi3Error;
    }
    if (size > sizeof n->rx - n->rx_len) return fmi3Error;
    memcpy(n->rx + n->rx_len, value, size);
    n->rx_len += size;
    return fmi3OK;
}

fmi3Status app_get_clock(fmu_instance *inst, fmi3ValueReference vr, bool *active) {
    if (vr != VR_TX_CLOCK) return fmi3Error;
    *active = APP->tx_clock;
    APP->tx_clock = false; /* a clock reads active once per activation */
    return fmi3OK;
}

fmi3Status app_set_clock(fmu_instance *inst, fmi3ValueReference vr, bool active) {
    if (vr != VR_RX_CLOCK) return fmi3Error;
    APP->rx_clock = active;
    return fmi3OK;
}
