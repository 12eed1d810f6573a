/* FMI-LS-BUS 1.0 CAN operations for a Network FMU in C99 (docs/fmi.md).
 *
 * Written by dct-hil from the standard's text: each operation is a 4-byte OP code, a 4-byte
 * total length (header included) and its arguments, numbers little-endian, booleans one byte.
 * Buffers are filled and read byte by byte, so the code is independent of the host's byte
 * order and structure packing.
 */
#ifndef LSBUS_CAN_H
#define LSBUS_CAN_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

enum {
    LSBUS_FORMAT_ERROR = 0x01,
    LSBUS_CAN_TRANSMIT = 0x10,
    LSBUS_CANFD_TRANSMIT = 0x11,
    LSBUS_CANXL_TRANSMIT = 0x12,
    LSBUS_CONFIRM = 0x20,
    LSBUS_ARBITRATION_LOST = 0x30,
    LSBUS_BUS_ERROR = 0x31,
    LSBUS_CONFIGURATION = 0x40,
    LSBUS_STATUS = 0x41,
    LSBUS_WAKEUP = 0x42
};

enum { LSBUS_CFG_CAN_BAUDRATE = 0x01, LSBUS_CFG_CANFD_BAUDRATE = 0x02, LSBUS_CFG_ARBITRATION = 0x04 };
enum { LSBUS_BUFFER_AND_RETRANSMIT = 0x01, LSBUS_DISCARD_AND_NOTIFY = 0x02 };
enum { LSBUS_ERROR_ACTIVE = 0x01, LSBUS_ERROR_PASSIVE = 0x02, LSBUS_BUS_OFF = 0x03 };

#define LSBUS_HEADER 8u

/* A growing-free byte buffer for Tx_Data / Rx_Data. */
typedef struct {
    uint8_t data[4096];
    size_t len;
} lsbus_buffer;

static inline void lsbus_put32(uint8_t *p, uint32_t v) {
    p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24);
}
static inline uint32_t lsbus_get32(const uint8_t *p) {
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static inline uint16_t lsbus_get16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }

/* Start an operation of `args` argument bytes; returns where the arguments go, or NULL when
 * the buffer is full. */
static inline uint8_t *lsbus_begin(lsbus_buffer *b, uint32_t code, size_t args) {
    if (b->len + LSBUS_HEADER + args > sizeof b->data) return NULL;
    uint8_t *p = b->data + b->len;
    lsbus_put32(p, code);
    lsbus_put32(p + 4, (uint32_t)(LSBUS_HEADER + args));
    b->len += LSBUS_HEADER + args;
    return p + LSBUS_HEADER;
}

/* A classic CAN data frame (Ide, Rtr FALSE); 0 on success, -1 when full. */
static inline int lsbus_can_transmit(lsbus_buffer *b, uint32_t id, const uint8_t *data, uint16_t n) {
    uint8_t *a = lsbus_begin(b, LSBUS_CAN_TRANSMIT, 8u + n);
    if (!a) return -1;
    lsbus_put32(a, id);
    a[4] = 0; /* Ide */
    a[5] = 0; /* Rtr */
    a[6] = (uint8_t)n; a[7] = (uint8_t)(n >> 8);
    memcpy(a + 8, data, n);
    return 0;
}

static inline int lsbus_config_baudrate(lsbus_buffer *b, uint32_t baud) {
    uint8_t *a = lsbus_begin(b, LSBUS_CONFIGURATION, 5);
    if (!a) return -1;
    a[0] = LSBUS_CFG_CAN_BAUDRATE;
    lsbus_put32(a + 1, baud);
    return 0;
}

static inline int lsbus_config_arbitration(lsbus_buffer *b, uint8_t behaviour) {
    uint8_t *a = lsbus_begin(b, LSBUS_CONFIGURATION, 2);
    if (!a) return -1;
    a[0] = LSBUS_CFG_ARBITRATION;
    a[1] = behaviour;
    return 0;
}

static inline int lsbus_status(lsbus_buffer *b, uint8_t status) {
    uint8_t *a = lsbus_begin(b, LSBUS_STATUS, 1);
    if (!a) return -1;
    a[0] = status;
    return 0;
}

/* One operation read from a received buffer. */
typedef struct {
    uint32_t code, length;
    const uint8_t *args; /* length - LSBUS_HEADER bytes */
} lsbus_op;

/* The next operation at *pos of buf[0..len): 1 and *op filled, 0 at the end or on a header
 * that does not fit (the rest is dropped). */
static inline int lsbus_next(const uint8_t *buf, size_t len, size_t *pos, lsbus_op *op) {
    if (len - *pos < LSBUS_HEADER) return 0;
    op->code = lsbus_get32(buf + *pos);
    op->length = lsbus_get32(buf + *pos + 4);
    if (op->length < LSBUS_HEADER || op->length > len - *pos) return 0;
    op->args = buf + *pos + LSBUS_HEADER;
    *pos += op->length;
    return 1;
}

/* A CAN or CAN FD Transmit's frame: 1 and the fields set, 0 for any other operation. */
static inline int lsbus_frame(const lsbus_op *op, uint32_t *id, int *extended, int *fd, int *remote,
                       const uint8_t **data, uint16_t *n) {
    size_t args = op->length - LSBUS_HEADER;
    if (op->code == LSBUS_CAN_TRANSMIT && args >= 8) {
        *id = lsbus_get32(op->args);
        *extended = op->args[4];
        *remote = op->args[5];
        *fd = 0;
        *n = lsbus_get16(op->args + 6);
        *data = op->args + 8;
        if (!*remote && *n != args - 8) return 0;
        return 1;
    }
    if (op->code == LSBUS_CANFD_TRANSMIT && args >= 9) {
        *id = lsbus_get32(op->args);
        *extended = op->args[4];
        *remote = 0;
        *fd = 1;
        *n = lsbus_get16(op->args + 7);
        *data = op->args + 9;
        return *n == args - 9;
    }
    return 0;
}

#endif /* LSBUS_CAN_H */
