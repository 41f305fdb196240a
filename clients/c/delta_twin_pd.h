/* delta-twin's cyclic UDP process data (`delta-twin serve --process-data-port P`):
 * the datagrams' layout (docs/commissioning.md), packed and unpacked byte by byte in
 * little-endian order, so the code is the same on any host. */
#ifndef DELTA_TWIN_PD_H
#define DELTA_TWIN_PD_H

#include <stdint.h>
#include <string.h>

#define DT_PD_IN_MAGIC 0x49505444u  /* "DTPI" */
#define DT_PD_OUT_MAGIC 0x4f505444u /* "DTPO" */
#define DT_PD_VERSION 1u
#define DT_PD_IN_SIZE 36
#define DT_PD_OUT_SIZE 128
#define DT_PD_ENABLE 1u
#define DT_PD_RESET 2u
#define DT_PD_HOLD 4u

typedef struct {
    uint16_t status;   /* bit 0 drives on, 1 error stop, 2 refused, 3 lockstep, 4 arm encoders */
    uint32_t sequence;
    uint16_t error_id;
    uint8_t group_state;
    uint64_t sample;
    double t_s;
    int64_t motor_counts[3];
    int64_t arm_counts[3];
    double current_a[3];
    double theta_rad[3];
} dt_pd_out;

static inline void dt_put(uint8_t *b, uint64_t v, int n) {
    for (int i = 0; i < n; i++) b[i] = (uint8_t)(v >> (8 * i));
}

static inline uint64_t dt_get(const uint8_t *b, int n) {
    uint64_t v = 0;
    for (int i = 0; i < n; i++) v |= (uint64_t)b[i] << (8 * i);
    return v;
}

static inline double dt_f64(const uint8_t *b) {
    uint64_t bits = dt_get(b, 8);
    double x;
    memcpy(&x, &bits, 8);
    return x;
}

/* Packs an input datagram into b (DT_PD_IN_SIZE bytes). */
static inline void dt_pd_pack(uint8_t *b, uint16_t control, uint32_t sequence, const double voltage_v[3]) {
    dt_put(b, DT_PD_IN_MAGIC, 4);
    dt_put(b + 4, DT_PD_VERSION, 2);
    dt_put(b + 6, control, 2);
    dt_put(b + 8, sequence, 4);
    for (int i = 0; i < 3; i++) {
        uint64_t bits;
        memcpy(&bits, &voltage_v[i], 8);
        dt_put(b + 12 + 8 * i, bits, 8);
    }
}

/* Unpacks an answer; returns 0 when it is one, -1 otherwise. */
static inline int dt_pd_unpack(const uint8_t *b, int n, dt_pd_out *o) {
    if (n != DT_PD_OUT_SIZE || dt_get(b, 4) != DT_PD_OUT_MAGIC || dt_get(b + 4, 2) != DT_PD_VERSION) return -1;
    o->status = (uint16_t)dt_get(b + 6, 2);
    o->sequence = (uint32_t)dt_get(b + 8, 4);
    o->error_id = (uint16_t)dt_get(b + 12, 2);
    o->group_state = b[14];
    o->sample = dt_get(b + 16, 8);
    o->t_s = dt_f64(b + 24);
    for (int i = 0; i < 3; i++) {
        o->motor_counts[i] = (int64_t)dt_get(b + 32 + 8 * i, 8);
        o->arm_counts[i] = (int64_t)dt_get(b + 56 + 8 * i, 8);
        o->current_a[i] = dt_f64(b + 80 + 8 * i);
        o->theta_rad[i] = dt_f64(b + 104 + 8 * i);
    }
    return 0;
}

#endif
