/* dct-hil lock-step protocol v1, C99 client on POSIX sockets (docs/lockstep-protocol.md).
 *
 * A firmware loop:
 *
 *     sil_client c;
 *     const char *buses[] = {"vehicle", "plant"};
 *     if (sil_connect(&c, "unix:/tmp/tcu.sock", "my_tcu", 10000000u, buses, 2, 60.0) != 0)
 *         fail(sil_error(&c));
 *     while ((r = sil_next_step(&c)) == 1) {     // DONE for the last step, wait for a grant
 *         sil_frame f;
 *         while (sil_recv(&c, 0, &f))             // frames that reached bus 0 since then
 *             ...;
 *         sil_send(&c, 1, 0x280, 0, payload, 8);  // stamped sil_now_ns(&c)
 *     }
 *     // r == 0: the bench ended the run; r < 0: sil_error(&c) says why
 *     sil_close(&c);
 *
 * The bench owns time: sil_now_ns() is the granted step's virtual time, and only
 * sil_next_step() moves it.  Nothing here allocates per frame; buffers grow as needed.
 */
#ifndef SIL_CLIENT_H
#define SIL_CLIENT_H

#include <stddef.h>
#include <stdint.h>

#define SIL_PROTOCOL_VERSION 1
#define SIL_MAX_MESSAGE (1u << 20)
#define SIL_MAX_BUSES 16

/* frame flags (record byte 1) */
#define SIL_EXTENDED 0x01u
#define SIL_FD 0x02u
#define SIL_BRS 0x04u
#define SIL_ESI 0x08u
#define SIL_REMOTE 0x10u
#define SIL_ERROR_FRAME 0x20u

typedef struct {
    uint8_t bus;
    uint8_t flags;
    uint8_t length;        /* data bytes (for a remote frame: the requested DLC) */
    uint32_t id;
    uint64_t timestamp_ns; /* virtual time */
    uint8_t data[64];
} sil_frame;

typedef struct {
    int fd;
    uint64_t tick_ns, step_ns, first_ns;
    uint64_t now_ns, until_ns, index;
    int stepping;           /* a STEP was granted and not yet answered */
    int n_buses;
    /* frames of the current step */
    sil_frame *frames;
    size_t n_frames, cap_frames;
    size_t cursor[SIL_MAX_BUSES];
    /* records queued for the DONE (after a 17-byte DONE head) */
    uint8_t *out;
    size_t out_len, out_cap;
    uint32_t out_count;
    uint8_t *in;            /* receive buffer */
    size_t in_cap;
    char info[256];
    char error[512];
} sil_client;

/* Connect to ADDR (unix:PATH, tcp:HOST:PORT, tcp:PORT), retrying every 5 ms while nobody
 * listens (for at most timeout_s), and shake hands.  0 on success, -1 with sil_error(). */
int sil_connect(sil_client *c, const char *addr, const char *name, uint64_t tick_ns,
                const char *const *buses, int n_buses, double timeout_s);

/* Answer the current step (DONE with the frames sent) and wait for the next.
 * 1 a step was granted, 0 the bench ended the run (SHUTDOWN), -1 an error (sil_error()). */
int sil_next_step(sil_client *c);

uint64_t sil_now_ns(const sil_client *c);

/* The next frame received on `bus` in this step: 1 and *out filled, or 0 when none is left. */
int sil_recv(sil_client *c, int bus, sil_frame *out);

/* Queue a data frame for this step, stamped now.  0, or -1 (bad bus/length, no step). */
int sil_send(sil_client *c, int bus, uint32_t id, unsigned flags, const uint8_t *data,
             uint8_t length);

/* Leave the run (BYE instead of the next DONE) and close. */
void sil_bye(sil_client *c, const char *reason);

void sil_close(sil_client *c);

const char *sil_error(const sil_client *c);

#endif /* SIL_CLIENT_H */
