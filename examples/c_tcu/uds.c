/* The example TCU's fault memory and UDS server (see uds.h). */
#include "uds.h"

#include <string.h>

/* ---------------------------------------------------------------- fault memory */
/* Rules: a failure sets testFailed, this-cycle, pending, confirmed (confirmation at the first
 * failure) and failed-since-clear, clears both not-completed bits, counts an occurrence on each
 * 0 -> 1 of testFailed and restarts aging; a pass clears testFailed (a latched DTC keeps it to
 * the end of the cycle).  Ignition off: pending cleared for a test that completed the cycle
 * without failing, and a confirmed one ages; after DTC_AGING_CYCLES such cycles it is erased.
 * Ignition on: testFailed (kept in RAM) and this-cycle bits restart.  The memory itself stands
 * for the EEPROM: it survives ignition cycles and resets, only a clear empties it. */
#define FRESH (DTC_TNCSLC | DTC_TNCTOC)

void dtc_init(dtc_memory *m, const dtc_def *defs, dtc_record *records, size_t n) {
    m->defs = defs;
    m->rec = records;
    m->n = n;
    m->clock = 0;
    memset(records, 0, n * sizeof *records);
    for (size_t i = 0; i < n; i++) records[i].status = FRESH;
}

void dtc_fail(dtc_memory *m, size_t i, const uint8_t *snapshot, size_t len) {
    dtc_record *r = &m->rec[i];
    if (!(r->status & DTC_TF)) {
        if (r->occurrences < 255) r->occurrences++;
        r->order = ++m->clock;
    }
    r->status |= DTC_TF | DTC_TFTOC | DTC_PDTC | DTC_CDTC | DTC_TFSLC;
    r->status &= (uint8_t)~FRESH;
    if (m->defs[i].lamp) r->status |= DTC_WIR;
    r->aging = 0;
    r->completed_this_cycle = r->failed_this_cycle = 1;
    if (!r->has_snapshot && snapshot && len <= SNAPSHOT_MAX) {
        memcpy(r->snapshot, snapshot, len);
        r->snapshot_len = len;
        r->has_snapshot = 1;
    }
}

void dtc_pass(dtc_memory *m, size_t i) {
    dtc_record *r = &m->rec[i];
    r->completed_this_cycle = 1;
    r->status &= (uint8_t)~FRESH;
    if (m->defs[i].latched && r->failed_this_cycle) return;
    r->status &= (uint8_t)~(DTC_TF | DTC_WIR);
}

void dtc_end_cycle(dtc_memory *m) {
    for (size_t i = 0; i < m->n; i++) {
        dtc_record *r = &m->rec[i];
        if (!r->completed_this_cycle || r->failed_this_cycle) continue;
        r->status &= (uint8_t)~DTC_PDTC;
        if (r->status & DTC_CDTC) {
            if (++r->aging >= DTC_AGING_CYCLES) { /* aged out: as after a clear */
                memset(r, 0, sizeof *r);
                r->status = FRESH;
            }
        }
    }
}

void dtc_start_cycle(dtc_memory *m) {
    for (size_t i = 0; i < m->n; i++) {
        dtc_record *r = &m->rec[i];
        r->status &= (uint8_t)~(DTC_TF | DTC_TFTOC | DTC_WIR);
        r->status |= DTC_TNCTOC;
        r->completed_this_cycle = r->failed_this_cycle = 0;
    }
}

void dtc_clear(dtc_memory *m) {
    for (size_t i = 0; i < m->n; i++) {
        memset(&m->rec[i], 0, sizeof m->rec[i]);
        m->rec[i].status = FRESH;
    }
}

int dtc_count(const dtc_memory *m) {
    int n = 0;
    for (size_t i = 0; i < m->n; i++) n += (m->rec[i].status & DTC_TFSLC) != 0;
    return n;
}

int dtc_active(const dtc_memory *m) {
    int best = -1;
    for (size_t i = 0; i < m->n; i++)
        if ((m->rec[i].status & DTC_TF) && (best < 0 || m->rec[i].order > m->rec[best].order))
            best = (int)i;
    return best;
}

/* ---------------------------------------------------------------- ISO-TP */
#define N_BS_S 1.0 /* waiting for the tester's flow control */

static void send8(uds_server *u, const uint8_t *data, size_t n) {
    uint8_t f[8];
    memset(f, UDS_PAD, sizeof f);
    memcpy(f, data, n);
    u->port.send(u->port.ctx, UDS_RESPONSE_ID, f);
}

static void pump(uds_server *u, double now) {
    while (u->tx_len && !u->tx_wait_fc && u->tx_sent < u->tx_len && now + 1e-9 >= u->tx_next_s) {
        uint8_t f[8];
        size_t n = u->tx_len - u->tx_sent;
        if (n > 7) n = 7;
        f[0] = (uint8_t)(0x20 | (u->tx_sn & 0x0F));
        memcpy(f + 1, u->tx + u->tx_sent, n);
        send8(u, f, 1 + n);
        u->tx_sent += n;
        u->tx_sn = (u->tx_sn + 1) & 0x0F;
        if (u->tx_sent >= u->tx_len) {
            u->tx_len = 0;
            break;
        }
        if (u->tx_bs && ++u->tx_block >= u->tx_bs) {
            u->tx_wait_fc = 1;
            u->tx_fc_deadline_s = now + N_BS_S;
            break;
        }
        if (u->tx_stmin_s > 0) {
            u->tx_next_s = now + u->tx_stmin_s;
            break;
        }
    }
}

static void transmit(uds_server *u, const uint8_t *pdu, size_t len, double now) {
    if (len == 0) return;
    if (len <= 7) {
        uint8_t f[8];
        f[0] = (uint8_t)len;
        memcpy(f + 1, pdu, len);
        send8(u, f, 1 + len);
        u->tx_len = 0;
        return;
    }
    memcpy(u->tx, pdu, len);
    u->tx_len = len;
    uint8_t f[8] = {(uint8_t)(0x10 | ((len >> 8) & 0x0F)), (uint8_t)len};
    memcpy(f + 2, pdu, 6);
    send8(u, f, 8);
    u->tx_sent = 6;
    u->tx_sn = 1;
    u->tx_wait_fc = 1;
    u->tx_fc_deadline_s = now + N_BS_S;
}

/* ---------------------------------------------------------------- UDS services */
#define DEFAULT_SESSION 0x01
#define EXTENDED_SESSION 0x03
#define S3_S 5.0
#define P2_MS 50
#define P2_STAR_10MS 500
#define MAX_DIDS 8

typedef struct {
    uint8_t b[UDS_MAX_PDU];
    size_t n;
} pdu;

static int nrc(pdu *out, uint8_t sid, uint8_t code) {
    out->b[0] = 0x7F;
    out->b[1] = sid;
    out->b[2] = code;
    out->n = 3;
    return code;
}

static void put(pdu *out, uint8_t v) {
    if (out->n < sizeof out->b) out->b[out->n++] = v;
}

static void put_dtc(pdu *out, const dtc_memory *m, size_t i) {
    uint32_t d = m->defs[i].number;
    put(out, (uint8_t)(d >> 16));
    put(out, (uint8_t)(d >> 8));
    put(out, (uint8_t)d);
    put(out, (uint8_t)(m->rec[i].status & DTC_AVAILABILITY));
}

static int find_dtc(const dtc_memory *m, const uint8_t *p) {
    uint32_t d = ((uint32_t)p[0] << 16) | ((uint32_t)p[1] << 8) | p[2];
    for (size_t i = 0; i < m->n; i++)
        if (m->defs[i].number == d) return (int)i;
    return -1;
}

static int read_dtc_information(uds_server *u, const uint8_t *q, size_t n, pdu *out) {
    const dtc_memory *m = u->dtcs;
    if (n < 2) return nrc(out, 0x19, 0x13);
    uint8_t sub = q[1] & 0x7F;
    out->n = 0;
    put(out, 0x59);
    put(out, sub);
    switch (sub) {
    case 0x01:
    case 0x02: {
        if (n != 3) return nrc(out, 0x19, 0x13);
        uint8_t mask = q[2] & DTC_AVAILABILITY;
        put(out, DTC_AVAILABILITY);
        if (sub == 0x01) {
            unsigned count = 0;
            for (size_t i = 0; i < m->n; i++) count += (m->rec[i].status & mask) != 0;
            put(out, 0x01); /* ISO 14229-1 DTC format */
            put(out, (uint8_t)(count >> 8));
            put(out, (uint8_t)count);
        } else {
            for (size_t i = 0; i < m->n; i++)
                if (m->rec[i].status & mask) put_dtc(out, m, i);
        }
        return 0;
    }
    case 0x04:
    case 0x06: {
        if (n != 6) return nrc(out, 0x19, 0x13);
        int i = find_dtc(m, q + 2);
        uint8_t record = q[5];
        if (i < 0) return nrc(out, 0x19, 0x31);
        const dtc_record *r = &m->rec[i];
        if (sub == 0x04) {
            if (record != SNAPSHOT_RECORD && record != 0xFF) return nrc(out, 0x19, 0x31);
            put_dtc(out, m, (size_t)i);
            if (r->has_snapshot) {
                put(out, SNAPSHOT_RECORD);
                for (size_t k = 0; k < r->snapshot_len; k++) put(out, r->snapshot[k]);
            }
        } else {
            if (record != 0x01 && record != 0x02 && record != 0xFF) return nrc(out, 0x19, 0x31);
            put_dtc(out, m, (size_t)i);
            if (record == 0x01 || record == 0xFF) {
                put(out, 0x01);
                put(out, r->occurrences);
            }
            if (record == 0x02 || record == 0xFF) {
                put(out, 0x02);
                put(out, r->aging);
            }
        }
        return 0;
    }
    case 0x0A:
        if (n != 2) return nrc(out, 0x19, 0x13);
        put(out, DTC_AVAILABILITY);
        for (size_t i = 0; i < m->n; i++) put_dtc(out, m, i);
        return 0;
    default:
        return nrc(out, 0x19, 0x12);
    }
}

/* The response to one request PDU (out->n == 0: none); returns the NRC or 0. */
static int serve(uds_server *u, const uint8_t *q, size_t n, pdu *out) {
    uint8_t sid = q[0];
    out->n = 0;
    switch (sid) {
    case 0x10: {
        if (n != 2) return nrc(out, sid, 0x13);
        uint8_t s = q[1] & 0x7F;
        if (s != DEFAULT_SESSION && s != EXTENDED_SESSION) return nrc(out, sid, 0x12);
        u->session = s;
        if (q[1] & 0x80) return 0;
        uint8_t r[6] = {0x50, s, P2_MS >> 8, P2_MS & 0xFF, P2_STAR_10MS >> 8, P2_STAR_10MS & 0xFF};
        memcpy(out->b, r, 6);
        out->n = 6;
        return 0;
    }
    case 0x3E:
        if (n != 2) return nrc(out, sid, 0x13);
        if ((q[1] & 0x7F) != 0) return nrc(out, sid, 0x12);
        if (!(q[1] & 0x80)) {
            out->b[0] = 0x7E;
            out->b[1] = 0x00;
            out->n = 2;
        }
        return 0;
    case 0x11:
        if (n != 2) return nrc(out, sid, 0x13);
        if ((q[1] & 0x7F) != 0x01) return nrc(out, sid, 0x12);
        if (u->port.vehicle_kmh(u->port.ctx) > 2.0) return nrc(out, sid, 0x22);
        u->reset_pending = 1;
        if (!(q[1] & 0x80)) {
            out->b[0] = 0x51;
            out->b[1] = 0x01;
            out->n = 2;
        }
        return 0;
    case 0x14:
        if (n != 4) return nrc(out, sid, 0x13);
        if (q[1] != 0xFF || q[2] != 0xFF || q[3] != 0xFF) return nrc(out, sid, 0x31);
        dtc_clear(u->dtcs);
        out->b[0] = 0x54;
        out->n = 1;
        return 0;
    case 0x19:
        return read_dtc_information(u, q, n, out);
    case 0x22: {
        if (n < 3 || n % 2 != 1 || (n - 1) / 2 > MAX_DIDS) return nrc(out, sid, 0x13);
        put(out, 0x62);
        int any = 0;
        for (size_t k = 1; k + 1 < n; k += 2) {
            uint16_t did = (uint16_t)((q[k] << 8) | q[k + 1]);
            uint8_t buf[64];
            int len = u->port.read_did(u->port.ctx, did, buf, sizeof buf);
            if (len < 0) continue; /* unsupported among supported ones: left out */
            if (out->n + 2 + (size_t)len > sizeof out->b) break;
            put(out, q[k]);
            put(out, q[k + 1]);
            for (int i = 0; i < len; i++) put(out, buf[i]);
            any = 1;
        }
        if (!any) return nrc(out, sid, 0x31);
        return 0;
    }
    case 0x2E: {
        if (n < 4) return nrc(out, sid, 0x13);
        uint16_t did = (uint16_t)((q[1] << 8) | q[2]);
        if (!u->port.writable(u->port.ctx, did)) return nrc(out, sid, 0x31);
        if (u->session != EXTENDED_SESSION) return nrc(out, sid, 0x7F);
        int known = 0, r = u->port.write_did(u->port.ctx, did, q + 3, n - 3, &known);
        if (r) return nrc(out, sid, (uint8_t)r);
        out->b[0] = 0x6E;
        out->b[1] = q[1];
        out->b[2] = q[2];
        out->n = 3;
        return 0;
    }
    default:
        return nrc(out, sid, 0x11);
    }
}

static void request(uds_server *u, const uint8_t *q, size_t n, int functional, double now) {
    if (n == 0) return;
    u->last_request_s = now;
    u->tx_len = 0; /* a new request ends an unfinished response */
    pdu out;
    int code = serve(u, q, n, &out);
    if (functional && (code == 0x11 || code == 0x12 || code == 0x31 || code == 0x7E || code == 0x7F))
        return;
    transmit(u, out.b, out.n, now);
    if (u->reset_pending) {
        u->reset_pending = 0;
        u->session = DEFAULT_SESSION;
        u->port.reset(u->port.ctx);
    }
}

void uds_init(uds_server *u, const uds_port *port, dtc_memory *dtcs) {
    memset(u, 0, sizeof *u);
    u->port = *port;
    u->dtcs = dtcs;
    u->session = DEFAULT_SESSION;
}

void uds_frame(uds_server *u, uint32_t id, const uint8_t *d, unsigned len, double now) {
    if ((id != UDS_REQUEST_ID && id != UDS_FUNCTIONAL_ID) || len < 1) return;
    int functional = id == UDS_FUNCTIONAL_ID;
    switch (d[0] >> 4) {
    case 0: { /* single frame */
        size_t n = d[0] & 0x0F;
        if (n == 0 || n > len - 1u) return;
        u->rx_active = 0;
        request(u, d + 1, n, functional, now);
        break;
    }
    case 1: { /* first frame: physical only */
        if (functional || len < 8) return;
        size_t n = ((size_t)(d[0] & 0x0F) << 8) | d[1];
        if (n < 8) return;
        if (n > UDS_MAX_PDU) {
            uint8_t fc[3] = {0x32, 0, 0}; /* overflow */
            send8(u, fc, 3);
            return;
        }
        memcpy(u->rx, d + 2, 6);
        u->rx_len = n;
        u->rx_got = 6;
        u->rx_sn = 1;
        u->rx_active = 1;
        uint8_t fc[3] = {0x30, 0, 0}; /* continue, no block limit, no separation time */
        send8(u, fc, 3);
        break;
    }
    case 2: { /* consecutive frame */
        if (!u->rx_active || functional || (d[0] & 0x0F) != u->rx_sn) {
            u->rx_active = 0;
            return;
        }
        size_t k = u->rx_len - u->rx_got;
        if (k > len - 1u) k = len - 1u;
        memcpy(u->rx + u->rx_got, d + 1, k);
        u->rx_got += k;
        u->rx_sn = (u->rx_sn + 1) & 0x0F;
        if (u->rx_got >= u->rx_len) {
            u->rx_active = 0;
            request(u, u->rx, u->rx_len, 0, now);
        }
        break;
    }
    case 3: /* flow control for our response */
        if (functional || !u->tx_len || !u->tx_wait_fc || len < 3) return;
        if ((d[0] & 0x0F) == 0) {
            uint8_t st = d[2];
            u->tx_bs = d[1];
            u->tx_block = 0;
            u->tx_stmin_s = st <= 0x7F ? st / 1000.0 : (st >= 0xF1 && st <= 0xF9 ? (st - 0xF0) / 10000.0 : 0.127);
            u->tx_wait_fc = 0;
            u->tx_next_s = now;
            pump(u, now);
        } else if ((d[0] & 0x0F) == 1) {
            u->tx_fc_deadline_s = now + N_BS_S; /* wait */
        } else {
            u->tx_len = 0; /* overflow: abort */
        }
        break;
    default:
        break;
    }
}

void uds_poll(uds_server *u, double now) {
    if (u->session != DEFAULT_SESSION && now - u->last_request_s > S3_S) u->session = DEFAULT_SESSION;
    if (u->tx_len && u->tx_wait_fc && now > u->tx_fc_deadline_s) u->tx_len = 0;
    pump(u, now);
}
