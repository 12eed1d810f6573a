/* dct-hil lock-step protocol v1: C99 client (see sil_client.h, docs/lockstep-protocol.md). */
#define _POSIX_C_SOURCE 200809L

#include "sil_client.h"

#include <errno.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

enum { T_HELLO = 1, T_WELCOME = 2, T_STEP = 3, T_DONE = 4, T_SHUTDOWN = 5, T_BYE = 6,
       T_ERROR = 0x7F };
enum { DONE_HEAD = 4 + 1 + 8 + 4, RECORD = 16 };

static int fail(sil_client *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->error, sizeof c->error, fmt, ap);
    va_end(ap);
    return -1;
}

/* ---------------------------------------------------------------- little-endian fields */
static void put16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static void put32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static void put64(uint8_t *p, uint64_t v) {
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static uint32_t get32(const uint8_t *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static uint64_t get64(const uint8_t *p) {
    uint64_t v = 0;
    for (int i = 7; i >= 0; i--) v = (v << 8) | p[i];
    return v;
}

/* ---------------------------------------------------------------- socket I/O */
static int write_all(sil_client *c, const uint8_t *p, size_t n) {
    while (n > 0) {
        ssize_t k = send(c->fd, p, n, MSG_NOSIGNAL);
        if (k < 0) {
            if (errno == EINTR) continue;
            return fail(c, "send to the bench failed: %s", strerror(errno));
        }
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

static int read_all(sil_client *c, uint8_t *p, size_t n) {
    while (n > 0) {
        ssize_t k = recv(c->fd, p, n, 0);
        if (k < 0) {
            if (errno == EINTR) continue;
            return fail(c, "receive from the bench failed: %s", strerror(errno));
        }
        if (k == 0) return fail(c, "the bench closed the connection");
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

/* Read one message: its type in *type, its body in c->in, body length in *len. */
static int read_message(sil_client *c, int *type, size_t *len) {
    uint8_t head[4];
    if (read_all(c, head, 4)) return -1;
    uint32_t length = get32(head);
    if (length < 1 || length > SIL_MAX_MESSAGE)
        return fail(c, "message length %u out of range: not the lock-step protocol?", length);
    if (length > c->in_cap) {
        uint8_t *grown = realloc(c->in, length);
        if (!grown) return fail(c, "out of memory");
        c->in = grown;
        c->in_cap = length;
    }
    if (read_all(c, c->in, length)) return -1;
    *type = c->in[0];
    *len = length - 1;
    return 0;
}

static int error_message(sil_client *c, const uint8_t *body, size_t len) {
    if (len < 4) return fail(c, "the bench sent a malformed ERROR");
    unsigned code = get16(body), n = get16(body + 2);
    if (n > len - 4) n = (unsigned)(len - 4);
    return fail(c, "the bench reports error %u: %.*s", code, (int)n, (const char *)body + 4);
}

static int send_error(sil_client *c, uint16_t code, const char *text) {
    uint8_t buf[4 + 1 + 4 + 255];
    size_t n = strlen(text);
    if (n > 255) n = 255;
    put32(buf, (uint32_t)(1 + 4 + n));
    buf[4] = T_ERROR;
    put16(buf + 5, code);
    put16(buf + 7, (uint16_t)n);
    memcpy(buf + 9, text, n);
    return write_all(c, buf, 9 + n);
}

/* ---------------------------------------------------------------- connecting */
static int open_socket(sil_client *c, const char *addr) {
    if (strncmp(addr, "unix:", 5) == 0) {
        struct sockaddr_un sa;
        memset(&sa, 0, sizeof sa);
        sa.sun_family = AF_UNIX;
        if (strlen(addr + 5) >= sizeof sa.sun_path) return fail(c, "%s: path too long", addr);
        strcpy(sa.sun_path, addr + 5);
        int fd = socket(AF_UNIX, SOCK_STREAM, 0);
        if (fd < 0) return fail(c, "socket: %s", strerror(errno));
        if (connect(fd, (struct sockaddr *)&sa, sizeof sa) != 0) {
            int e = errno;
            close(fd);
            errno = e;
            return -2;
        }
        return fd;
    }
    if (strncmp(addr, "tcp:", 4) == 0) {
        char host[256] = "127.0.0.1";
        const char *rest = addr + 4, *colon = strrchr(rest, ':');
        const char *port = rest;
        if (colon) {
            size_t n = (size_t)(colon - rest);
            if (n >= sizeof host) return fail(c, "%s: host too long", addr);
            if (n > 0) {
                memcpy(host, rest, n);
                host[n] = 0;
            }
            port = colon + 1;
        }
        if (host[0] == '[') { /* [::1] */
            size_t n = strlen(host);
            memmove(host, host + 1, n);
            if (n >= 2 && host[n - 2] == ']') host[n - 2] = 0;
        }
        struct addrinfo hints, *res = NULL;
        memset(&hints, 0, sizeof hints);
        hints.ai_socktype = SOCK_STREAM;
        int rc = getaddrinfo(host, port, &hints, &res);
        if (rc != 0) return fail(c, "%s: %s", addr, gai_strerror(rc));
        int fd = socket(res->ai_family, SOCK_STREAM, 0);
        if (fd < 0) {
            freeaddrinfo(res);
            return fail(c, "socket: %s", strerror(errno));
        }
        rc = connect(fd, res->ai_addr, res->ai_addrlen);
        freeaddrinfo(res);
        if (rc != 0) {
            int e = errno;
            close(fd);
            errno = e;
            return -2;
        }
        int one = 1;
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        return fd;
    }
    return fail(c, "address %s: expected unix:PATH or tcp:HOST:PORT", addr);
}

static double monotonic_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec / 1e9;
}

int sil_connect(sil_client *c, const char *addr, const char *name, uint64_t tick_ns,
                const char *const *buses, int n_buses, double timeout_s) {
    memset(c, 0, sizeof *c);
    c->fd = -1;
    if (n_buses < 1 || n_buses > SIL_MAX_BUSES) return fail(c, "1 to %d buses", SIL_MAX_BUSES);
    if (tick_ns == 0) return fail(c, "the tick must be positive");
    c->n_buses = n_buses;
    c->tick_ns = tick_ns;
    double deadline = monotonic_s() + timeout_s;
    for (;;) {
        int fd = open_socket(c, addr);
        if (fd >= 0) {
            c->fd = fd;
            break;
        }
        if (fd == -1) return -1;
        if ((errno != ENOENT && errno != ECONNREFUSED) || monotonic_s() >= deadline)
            return fail(c, "cannot connect to %s: %s", addr, strerror(errno));
        struct timespec nap = {0, 5 * 1000 * 1000}; /* the bench is not up yet: retry in 5 ms */
        nanosleep(&nap, NULL);
    }
    /* HELLO */
    uint8_t hello[4 + 1 + 4 + 2 + 8 + 256 + 1 + SIL_MAX_BUSES * 256];
    size_t n = 5;
    memcpy(hello + n, "DCTL", 4);
    n += 4;
    put16(hello + n, SIL_PROTOCOL_VERSION);
    n += 2;
    put64(hello + n, tick_ns);
    n += 8;
    size_t len = strlen(name) > 255 ? 255 : strlen(name);
    hello[n++] = (uint8_t)len;
    memcpy(hello + n, name, len);
    n += len;
    hello[n++] = (uint8_t)n_buses;
    for (int i = 0; i < n_buses; i++) {
        len = strlen(buses[i]) > 255 ? 255 : strlen(buses[i]);
        hello[n++] = (uint8_t)len;
        memcpy(hello + n, buses[i], len);
        n += len;
    }
    put32(hello, (uint32_t)(n - 4));
    hello[4] = T_HELLO;
    if (write_all(c, hello, n)) return -1;
    /* WELCOME */
    int type;
    size_t body_len;
    if (read_message(c, &type, &body_len)) return -1;
    const uint8_t *b = c->in + 1;
    if (type == T_ERROR) return error_message(c, b, body_len);
    if (type != T_WELCOME || body_len < 2 + 24 + 1)
        return fail(c, "expected WELCOME from the bench, got message type %d", type);
    if (get16(b) != SIL_PROTOCOL_VERSION)
        return fail(c, "the bench speaks protocol version %u", get16(b));
    c->tick_ns = get64(b + 2);
    c->step_ns = get64(b + 10);
    c->first_ns = get64(b + 18);
    size_t p = 26, nb = b[p++];
    for (size_t i = 0; i < nb && p < body_len; i++) p += 1 + b[p];
    if (p < body_len) {
        size_t il = b[p++];
        if (il > body_len - p) il = body_len - p;
        memcpy(c->info, b + p, il);
        c->info[il] = 0;
    }
    c->out_cap = DONE_HEAD + 1024;
    c->out = malloc(c->out_cap);
    if (!c->out) return fail(c, "out of memory");
    c->out_len = DONE_HEAD;
    return 0;
}

/* ---------------------------------------------------------------- stepping */
static int take_step(sil_client *c, const uint8_t *b, size_t len) {
    if (len < 28) return fail(c, "malformed STEP (%zu bytes)", len);
    c->index = get64(b);
    c->now_ns = get64(b + 8);
    c->until_ns = get64(b + 16);
    uint32_t count = get32(b + 24);
    if (count > (len - 28) / RECORD) return fail(c, "STEP %llu: %u frames do not fit",
                                                 (unsigned long long)c->index, count);
    if (count > c->cap_frames) {
        sil_frame *grown = realloc(c->frames, count * sizeof *grown);
        if (!grown) return fail(c, "out of memory");
        c->frames = grown;
        c->cap_frames = count;
    }
    size_t p = 28;
    for (uint32_t i = 0; i < count; i++) {
        if (len - p < RECORD) return fail(c, "STEP: frame %u cut short", i);
        sil_frame *f = &c->frames[i];
        f->bus = b[p];
        f->flags = b[p + 1];
        f->length = b[p + 2];
        f->id = get32(b + p + 4);
        f->timestamp_ns = get64(b + p + 8);
        p += RECORD;
        size_t data = (f->flags & SIL_REMOTE) ? 0 : f->length;
        if (f->length > 64 || data > len - p || f->bus >= c->n_buses)
            return fail(c, "STEP: frame %u is malformed", i);
        memcpy(f->data, b + p, data);
        p += data;
    }
    if (p != len) return fail(c, "STEP: %zu bytes beyond its frames", len - p);
    c->n_frames = count;
    memset(c->cursor, 0, sizeof c->cursor);
    c->stepping = 1;
    return 1;
}

int sil_next_step(sil_client *c) {
    if (c->fd < 0) return fail(c, "not connected");
    if (c->stepping) {
        uint8_t *h = c->out;
        put32(h, (uint32_t)(c->out_len - 4));
        h[4] = T_DONE;
        put64(h + 5, c->index);
        put32(h + 13, c->out_count);
        if (write_all(c, c->out, c->out_len)) return -1;
        c->out_len = DONE_HEAD;
        c->out_count = 0;
        c->stepping = 0;
    }
    int type;
    size_t len;
    if (read_message(c, &type, &len)) return -1;
    const uint8_t *b = c->in + 1;
    switch (type) {
    case T_STEP: {
        int r = take_step(c, b, len);
        if (r < 0) {
            send_error(c, 1, c->error);
            sil_close(c);
        }
        return r;
    }
    case T_SHUTDOWN:
        if (len >= 8) c->now_ns = get64(b);
        sil_close(c);
        return 0;
    case T_ERROR:
        error_message(c, b, len);
        sil_close(c);
        return -1;
    default:
        fail(c, "unexpected message type %d from the bench", type);
        send_error(c, 4, c->error);
        sil_close(c);
        return -1;
    }
}

uint64_t sil_now_ns(const sil_client *c) { return c->now_ns; }

int sil_recv(sil_client *c, int bus, sil_frame *out) {
    if (bus < 0 || bus >= c->n_buses) return 0;
    for (size_t i = c->cursor[bus]; i < c->n_frames; i++) {
        if (c->frames[i].bus == bus) {
            *out = c->frames[i];
            c->cursor[bus] = i + 1;
            return 1;
        }
    }
    c->cursor[bus] = c->n_frames;
    return 0;
}

int sil_send(sil_client *c, int bus, uint32_t id, unsigned flags, const uint8_t *data,
             uint8_t length) {
    if (!c->stepping) return fail(c, "send outside a step");
    if (bus < 0 || bus >= c->n_buses || length > 64 || (!(flags & SIL_FD) && length > 8))
        return fail(c, "send: bad bus %d or length %u", bus, length);
    size_t need = c->out_len + RECORD + length;
    if (need > SIL_MAX_MESSAGE) return fail(c, "send: too many frames in one step");
    if (need > c->out_cap) {
        size_t cap = c->out_cap * 2 > need ? c->out_cap * 2 : need;
        uint8_t *grown = realloc(c->out, cap);
        if (!grown) return fail(c, "out of memory");
        c->out = grown;
        c->out_cap = cap;
    }
    uint8_t *r = c->out + c->out_len;
    r[0] = (uint8_t)bus;
    r[1] = (uint8_t)(flags & (SIL_EXTENDED | SIL_FD | SIL_BRS));
    r[2] = length;
    r[3] = 0;
    put32(r + 4, id);
    put64(r + 8, c->now_ns);
    memcpy(r + RECORD, data, length);
    c->out_len = need;
    c->out_count++;
    return 0;
}

void sil_bye(sil_client *c, const char *reason) {
    if (c->fd >= 0) {
        uint8_t buf[4 + 1 + 2 + 255];
        size_t n = strlen(reason) > 255 ? 255 : strlen(reason);
        put32(buf, (uint32_t)(1 + 2 + n));
        buf[4] = T_BYE;
        put16(buf + 5, (uint16_t)n);
        memcpy(buf + 7, reason, n);
        write_all(c, buf, 7 + n);
    }
    sil_close(c);
}

void sil_close(sil_client *c) {
    if (c->fd >= 0) close(c->fd);
    c->fd = -1;
    free(c->frames);
    free(c->out);
    free(c->in);
    c->frames = NULL;
    c->out = NULL;
    c->in = NULL;
    c->cap_frames = c->out_cap = c->in_cap = 0;
    c->n_frames = 0;
    c->stepping = 0;
}

const char *sil_error(const sil_client *c) { return c->error; }
