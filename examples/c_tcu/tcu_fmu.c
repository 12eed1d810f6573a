/* The C example TCU as an FMI 3.0 co-simulation FMU with two FMI-LS-BUS CAN terminals
 * (`vehicle`, `plant`): `make -C examples/c_tcu fmu` builds examples/c_tcu/tcu.fmu.
 *
 * tcu.c is compiled unchanged (its main renamed tcu_main, its stderr lines sent to the
 * importer's log): this file implements the lock-step client API of sil_client.h on FMI-LS-BUS
 * instead of a socket, and runs tcu_main as a coroutine (POSIX ucontext).  The firmware's
 * sil_next_step() hands control back to the FMU; at each 10 ms tick (the FMU's communication
 * step, in Event Mode) the FMU resumes it with the frames its Rx_Data brought as that step's
 * frames, and what it sends goes out in Tx_Data at the same instant.  So the firmware sees
 * exactly what it sees in lock-step over the socket, and the bench's log is byte-identical.
 *
 * Event Mode at a tick: the bench sets Rx and calls fmi3UpdateDiscreteStates, which runs the
 * tick and asks for another iteration (discreteStatesNeedUpdate) with the Tx clocks active;
 * the bench reads Tx_Data, and the second fmi3UpdateDiscreteStates ends the event.
 */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <ucontext.h>

#include "fmi3_cs.h"
#include "lsbus_can.h"
#include "sil_client.h"

int tcu_main(int argc, char **argv);

#define N_BUS 2 /* terminal 0 vehicle (value references 1-4), 1 plant (5-8) */
#define STACK_BYTES (1u << 20)
#define MAX_FRAMES 4096

typedef struct {
    fmu_instance *inst;
    ucontext_t fmu_ctx, tcu_ctx;
    char *stack;
    int running;  /* tcu_main entered and not returned */
    int finished; /* tcu_main returned */
    int exit_code;
    int stop;     /* the next sil_next_step returns 0: the run is over */
    sil_client *client;
    uint64_t tick_ns, next_tick_ns, now_ns;
    uint8_t rx[N_BUS][65536];
    size_t rx_len[N_BUS];
    bool rx_clock[N_BUS];
    sil_frame frames[MAX_FRAMES];
    size_t n_frames, cursor[N_BUS];
    lsbus_buffer tx[N_BUS];
    bool tx_clock[N_BUS];
    bool notify[N_BUS];
} tcu_fmu;

static tcu_fmu *current; /* the instance the coroutine belongs to (one per process) */

/* ------------------------------------------------------------------ tcu.c's stderr */
int tcu_fprintf(FILE *stream, const char *fmt, ...) {
    (void)stream;
    char text[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    size_t len = strlen(text);
    if (len && text[len - 1] == '\n') text[len - 1] = 0;
    if (current) fmu_log(current->inst, fmi3OK, "logEvents", "%s", text);
    return n;
}

/* ------------------------------------------------------------------ sil_client.h on LS-BUS */
int sil_connect(sil_client *c, const char *addr, const char *name, uint64_t tick_ns,
                const char *const *buses, int n_buses, double timeout_s) {
    (void)addr; (void)name; (void)timeout_s;
    memset(c, 0, sizeof *c);
    c->fd = -1;
    if (n_buses != N_BUS || strcmp(buses[0], "vehicle") || strcmp(buses[1], "plant")) {
        snprintf(c->error, sizeof c->error, "the FMU has the terminals vehicle and plant");
        return -1;
    }
    c->n_buses = n_buses;
    c->tick_ns = tick_ns;
    snprintf(c->info, sizeof c->info, "an FMI-LS-BUS bus simulation");
    current->client = c;
    current->tick_ns = tick_ns;
    return 0;
}

int sil_next_step(sil_client *c) {
    tcu_fmu *f = current;
    c->stepping = 0;
    swapcontext(&f->tcu_ctx, &f->fmu_ctx); /* back to the FMU until the next tick */
    if (f->stop) return 0;
    c->now_ns = f->now_ns;
    c->until_ns = f->now_ns + f->tick_ns;
    c->index++;
    c->stepping = 1;
    return 1;
}

uint64_t sil_now_ns(const sil_client *c) { return c->now_ns; }

int sil_recv(sil_client *c, int bus, sil_frame *out) {
    (void)c;
    tcu_fmu *f = current;
    if (bus < 0 || bus >= N_BUS) return 0;
    while (f->cursor[bus] < f->n_frames) {
        const sil_frame *fr = &f->frames[f->cursor[bus]++];
        if (fr->bus == bus) {
            *out = *fr;
            return 1;
        }
    }
    return 0;
}

int sil_send(sil_client *c, int bus, uint32_t id, unsigned flags, const uint8_t *data, uint8_t length) {
    tcu_fmu *f = current;
    if (!c->stepping || bus < 0 || bus >= N_BUS || length > 64 || (!(flags & SIL_FD) && length > 8)) {
        snprintf(c->error, sizeof c->error, "sil_send: bad bus %d or length %u", bus, length);
        return -1;
    }
    lsbus_buffer *b = &f->tx[bus];
    if (flags & SIL_FD) {
        uint8_t *a = lsbus_begin(b, LSBUS_CANFD_TRANSMIT, 9u + length);
        if (!a) goto full;
        lsbus_put32(a, id);
        a[4] = (flags & SIL_EXTENDED) ? 1 : 0;
        a[5] = (flags & SIL_BRS) ? 1 : 0;
        a[6] = (flags & SIL_ESI) ? 1 : 0;
        a[7] = length;
        a[8] = 0;
        memcpy(a + 9, data, length);
    } else {
        uint8_t *a = lsbus_begin(b, LSBUS_CAN_TRANSMIT, 8u + length);
        if (!a) goto full;
        lsbus_put32(a, id);
        a[4] = (flags & SIL_EXTENDED) ? 1 : 0;
        a[5] = 0;
        a[6] = length;
        a[7] = 0;
        memcpy(a + 8, data, length);
    }
    f->tx_clock[bus] = true;
    return 0;
full:
    snprintf(c->error, sizeof c->error, "sil_send: Tx_Data full");
    return -1;
}

void sil_bye(sil_client *c, const char *reason) { (void)c; (void)reason; }

void sil_close(sil_client *c) { (void)c; }

const char *sil_error(const sil_client *c) { return c->error; }

/* ------------------------------------------------------------------ the coroutine */
static void run_firmware(void) {
    static char prog[] = "tcu", opt[] = "--sil", addr[] = "fmi-ls-bus";
    char *argv[] = {prog, opt, addr, NULL};
    current->running = 1;
    current->exit_code = tcu_main(3, argv);
    current->running = 0;
    current->finished = 1; /* returns to fmu_ctx through uc_link */
}

static void resume(tcu_fmu *f) {
    current = f;
    swapcontext(&f->fmu_ctx, &f->tcu_ctx);
}

/* The frames of Rx_Data (both terminals) added to the next tick's frames, in order per bus. */
static void take_rx(tcu_fmu *f) {
    for (int bus = 0; bus < N_BUS; bus++) {
        f->cursor[bus] = 0;
        if (!f->rx_clock[bus]) continue;
        size_t pos = 0;
        lsbus_op op;
        while (lsbus_next(f->rx[bus], f->rx_len[bus], &pos, &op)) {
            uint32_t id;
            int ext, fd, remote;
            const uint8_t *data;
            uint16_t n;
            if (!lsbus_frame(&op, &id, &ext, &fd, &remote, &data, &n) || f->n_frames == MAX_FRAMES || n > 64)
                continue; /* Confirms and the like: this firmware does not use them */
            sil_frame *fr = &f->frames[f->n_frames++];
            memset(fr, 0, sizeof *fr);
            fr->bus = (uint8_t)bus;
            fr->id = id;
            fr->flags = (uint8_t)((ext ? SIL_EXTENDED : 0) | (fd ? SIL_FD : 0) | (remote ? SIL_REMOTE : 0));
            fr->length = (uint8_t)n;
            fr->timestamp_ns = f->now_ns;
            if (!remote) memcpy(fr->data, data, n);
        }
        f->rx_len[bus] = 0;
        f->rx_clock[bus] = false;
    }
}

/* ------------------------------------------------------------------ FMU hooks */
enum { VR_TIME = 0, VR_NOTIFY_VEHICLE = 20, VR_NOTIFY_PLANT = 21 };
/* terminal b: Rx_Data 1 + 4b, Tx_Data 2 + 4b, Rx_Clock 3 + 4b, Tx_Clock 4 + 4b */
static int terminal(fmi3ValueReference vr, int role) {
    if (vr < 1 || vr > 4 * N_BUS) return -1;
    return ((int)(vr - 1) % 4 == role) ? (int)(vr - 1) / 4 : -1;
}

#define APP ((tcu_fmu *)inst->app)

void *app_new(fmu_instance *inst) {
    if (current) {
        fmu_log(inst, fmi3Error, "logStatusError", "the C example TCU runs once per process");
        return NULL;
    }
    tcu_fmu *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->stack = malloc(STACK_BYTES);
    if (!f->stack) { free(f); return NULL; }
    f->inst = inst;
    getcontext(&f->tcu_ctx);
    f->tcu_ctx.uc_stack.ss_sp = f->stack;
    f->tcu_ctx.uc_stack.ss_size = STACK_BYTES;
    f->tcu_ctx.uc_link = &f->fmu_ctx;
    makecontext(&f->tcu_ctx, run_firmware, 0);
    current = f;
    return f;
}

void app_free(void *app) {
    tcu_fmu *f = app;
    if (!f) return;
    if (f->running && !f->finished) { /* let the firmware end its run as after a SHUTDOWN */
        f->stop = 1;
        resume(f);
    }
    free(f->stack);
    free(f);
    current = NULL;
}

fmi3Status app_enter_initialization(fmu_instance *inst, double start_time) {
    tcu_fmu *f = APP;
    f->now_ns = (uint64_t)llround(start_time * 1e9);
    resume(f); /* the firmware starts and waits for its first step */
    if (f->finished || !f->client) {
        fmu_log(inst, fmi3Error, "logStatusError", "the firmware ended before its first step (exit %d)", f->exit_code);
        return fmi3Error;
    }
    f->next_tick_ns = f->now_ns; /* the first tick is at the start time, in the first Event Mode */
    return fmi3OK;
}

fmi3Status app_exit_initialization(fmu_instance *inst) { (void)inst; return fmi3OK; }

fmi3Status app_do_step(fmu_instance *inst, double t, double h, bool *event) {
    tcu_fmu *f = APP;
    f->now_ns = (uint64_t)llround((t + h) * 1e9);
    *event = f->now_ns >= f->next_tick_ns;
    return fmi3OK;
}

fmi3Status app_update(fmu_instance *inst, bool *more, bool *terminate) {
    tcu_fmu *f = APP;
    *terminate = false;
    *more = false;
    bool sent = false;
    for (int b = 0; b < N_BUS; b++) sent |= f->tx[b].len > 0;
    if (sent) { /* the bench has read them in this iteration */
        for (int b = 0; b < N_BUS; b++) { f->tx[b].len = 0; f->tx_clock[b] = false; }
        return fmi3OK;
    }
    if (f->now_ns < f->next_tick_ns) {
        take_rx(f); /* frames between ticks: kept for the next tick */
        return fmi3OK;
    }
    if (f->finished) {
        fmu_log(inst, fmi3Error, "logStatusError", "the firmware has ended (exit %d)", f->exit_code);
        return fmi3Error;
    }
    take_rx(f);
    resume(f); /* one tick of the firmware at now_ns */
    f->n_frames = 0;
    f->next_tick_ns = f->now_ns + f->tick_ns;
    if (f->finished && f->exit_code != 0) {
        fmu_log(inst, fmi3Error, "logStatusError", "the firmware ended with exit code %d", f->exit_code);
        return fmi3Error;
    }
    for (int b = 0; b < N_BUS; b++) *more |= f->tx[b].len > 0;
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
    if (vr == VR_NOTIFY_VEHICLE || vr == VR_NOTIFY_PLANT) { *value = APP->notify[vr - VR_NOTIFY_VEHICLE]; return fmi3OK; }
    return fmi3Error;
}

fmi3Status app_set_boolean(fmu_instance *inst, fmi3ValueReference vr, bool value) {
    if ((vr == VR_NOTIFY_VEHICLE || vr == VR_NOTIFY_PLANT) && inst->mode == MODE_INSTANTIATED) {
        APP->notify[vr - VR_NOTIFY_VEHICLE] = value; /* Confirms are read and ignored */
        return fmi3OK;
    }
    return fmi3Error;
}

fmi3Status app_get_binary(fmu_instance *inst, fmi3ValueReference vr, const fmi3Byte **value, size_t *size) {
    int b = terminal(vr, 1);
    if (b < 0) return fmi3Error;
    *value = APP->tx[b].data;
    *size = APP->tx[b].len;
    return fmi3OK;
}

fmi3Status app_set_binary(fmu_instance *inst, fmi3ValueReference vr, const fmi3Byte *value, size_t size) {
    tcu_fmu *f = APP;
    int b = terminal(vr, 0);
    if (b < 0 || !f->rx_clock[b] || size > sizeof f->rx[b] - f->rx_len[b]) return fmi3Error;
    memcpy(f->rx[b] + f->rx_len[b], value, size);
    f->rx_len[b] += size;
    return fmi3OK;
}

fmi3Status app_get_clock(fmu_instance *inst, fmi3ValueReference vr, bool *active) {
    int b = terminal(vr, 3);
    if (b < 0) return fmi3Error;
    *active = APP->tx_clock[b];
    APP->tx_clock[b] = false;
    return fmi3OK;
}

fmi3Status app_set_clock(fmu_instance *inst, fmi3ValueReference vr, bool active) {
    int b = terminal(vr, 2);
    if (b < 0) return fmi3Error;
    APP->rx_clock[b] = active;
    return fmi3OK;
}
