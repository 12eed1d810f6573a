/* The example TCU's diagnostics: a fault memory (ISO 14229-1 DTC status bits over operation
 * cycles) and a UDS server on ISO-TP (ISO 15765-2, normal 11-bit addressing, frames padded to
 * 8 bytes).  Pure logic like tcu_ctrl.c: frames in, frames out through a callback, the time
 * passed in by the caller.
 *
 * Services (NRC in brackets): 0x10 sessions 0x01/0x03 [0x12]; 0x3E 0x00 [0x12]; 0x11 0x01 hard
 * reset [0x12; 0x22 above 2 km/h]; 0x19 0x01, 0x02, 0x04 (snapshot record 0x20), 0x06
 * (extended data 0x01 occurrence counter, 0x02 aging counter, 0xFF both), 0x0A [0x12; 0x31];
 * 0x14 group 0xFFFFFF [0x31]; 0x22 up to 8 DIDs [0x31]; 0x2E on the calibration DID in the
 * extended session [0x7F default session, 0x31 other DID or out of range]; anything else
 * [0x11]; wrong length [0x13].  Functional requests (0x7DF) get no NRC 0x11/0x12/0x31/0x7E/0x7F;
 * the suppress-positive-response bit is honoured on 0x10, 0x11, 0x3E.
 */
#ifndef UDS_H
#define UDS_H

#include <stddef.h>
#include <stdint.h>

#define UDS_REQUEST_ID 0x7E1u
#define UDS_RESPONSE_ID 0x7E9u
#define UDS_FUNCTIONAL_ID 0x7DFu
#define UDS_PAD 0xCCu
#define UDS_MAX_PDU 512

/* ---------------------------------------------------------------- fault memory */
#define DTC_TF 0x01u    /* testFailed */
#define DTC_TFTOC 0x02u /* testFailedThisOperationCycle */
#define DTC_PDTC 0x04u  /* pendingDTC */
#define DTC_CDTC 0x08u  /* confirmedDTC */
#define DTC_TNCSLC 0x10u
#define DTC_TFSLC 0x20u
#define DTC_TNCTOC 0x40u
#define DTC_WIR 0x80u
#define DTC_AVAILABILITY 0xFFu
#define DTC_AGING_CYCLES 3
#define SNAPSHOT_RECORD 0x20u
#define SNAPSHOT_MAX 32

typedef struct {
    uint32_t number;
    uint16_t status_code; /* what TCU_STATUS.ActiveDtc shows */
    int lamp;
    int latched;
} dtc_def;

typedef struct {
    uint8_t status;
    uint8_t occurrences, aging;
    int completed_this_cycle, failed_this_cycle;
    uint8_t snapshot[SNAPSHOT_MAX];
    size_t snapshot_len;
    int has_snapshot;
    uint64_t order;       /* when it last failed, for the newest active */
} dtc_record;

typedef struct {
    const dtc_def *defs;
    size_t n;
    dtc_record *rec;
    uint64_t clock;
} dtc_memory;

void dtc_init(dtc_memory *m, const dtc_def *defs, dtc_record *records, size_t n);
/* a monitor's result; snapshot (len bytes) is taken at the first failure since the last clear */
void dtc_fail(dtc_memory *m, size_t i, const uint8_t *snapshot, size_t len);
void dtc_pass(dtc_memory *m, size_t i);
void dtc_end_cycle(dtc_memory *m);   /* ignition off */
void dtc_start_cycle(dtc_memory *m); /* ignition on */
void dtc_clear(dtc_memory *m);
int dtc_count(const dtc_memory *m);  /* stored: failed since the last clear */
int dtc_active(const dtc_memory *m); /* index of the newest testFailed, or -1 */

/* ---------------------------------------------------------------- UDS on ISO-TP */
typedef struct uds_server uds_server;

typedef struct {
    void *ctx;
    /* the DID's value into buf (at most cap bytes): its length, or -1 when not supported */
    int (*read_did)(void *ctx, uint16_t did, uint8_t *buf, size_t cap);
    /* 0 written, else the NRC (0x31 out of range, 0x13 bad length) */
    int (*write_did)(void *ctx, uint16_t did, const uint8_t *data, size_t len, int *known);
    int (*writable)(void *ctx, uint16_t did);
    double (*vehicle_kmh)(void *ctx);
    void (*reset)(void *ctx); /* 0x11 0x01 answered: restart the strategy */
    void (*send)(void *ctx, uint32_t id, const uint8_t *data8);
} uds_port;

struct uds_server {
    uds_port port;
    dtc_memory *dtcs;
    int session;
    double last_request_s;
    /* ISO-TP receive */
    uint8_t rx[UDS_MAX_PDU];
    size_t rx_len, rx_got;
    int rx_sn, rx_active;
    /* ISO-TP transmit */
    uint8_t tx[UDS_MAX_PDU];
    size_t tx_len, tx_sent;
    int tx_sn, tx_wait_fc, tx_block, tx_bs;
    double tx_stmin_s, tx_next_s, tx_fc_deadline_s;
    int reset_pending;
};

void uds_init(uds_server *u, const uds_port *port, dtc_memory *dtcs);
/* a frame received on the vehicle bus (ids other than the UDS ones are ignored) */
void uds_frame(uds_server *u, uint32_t id, const uint8_t *data, unsigned len, double now_s);
/* once per cycle: S3, consecutive frames due */
void uds_poll(uds_server *u, double now_s);

#endif /* UDS_H */
