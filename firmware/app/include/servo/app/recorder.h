/* SPDX-License-Identifier: MIT */
/**
 * @file recorder.h
 * @brief The capture recorder (issue 18, part 1): a static buffer of fixed records, one per kept
 *        control tick, with decimation, a trigger (at once, on a state entry, on a fault, on a
 *        level crossed by a channel), pre-trigger history, a sample counter and a CRC-32 over
 *        the capture. Newcomer's page: docs/recorder.md.
 *
 * Two contexts, one owner per datum. The background owns the request (req_cfg, req_op, req_seq):
 * it writes it only while no request is pending, then publishes it by advancing req_seq. The
 * interrupt owns everything else while a capture runs (state, the write index, the counters, the
 * buffer) and acknowledges a request by copying req_seq into ack_seq when it takes it, at the
 * end of its next tick. The background reads the buffer out only in DONE or STOPPED with no
 * request pending: then the interrupt writes nothing but the seq check.
 *
 * Record layout (the same on every board): RECORDER_RECORD_WORDS 32-bit words, channel c at
 * word c (recorder_channel_t). All channels in every record: the record is small (24 bytes), the
 * interrupt's cost then is one fixed straight-line store of six words (no mask loop, no
 * per-channel branch), and a capture is self-describing with no layout in its header. A mask
 * would buy at most 6x the history; the decimation buys that without changing the layout.
 */
#ifndef SERVO_APP_RECORDER_H
#define SERVO_APP_RECORDER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "servo/servo_config.h"
#include "servo/servo_err.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Capture buffer size in 32-bit words: a board constant (its CMake passes -D for servo_app,
 *  PUBLIC, so the board sees the same value). 8192 words = 32 kB by default (host, QEMU); the
 *  STM32G474 and the F28379D build with 4096 (16 kB: what fits beside the law's history). */
#ifndef SERVO_RECORDER_WORDS
#define SERVO_RECORDER_WORDS 8192
#endif

/** 32-bit words per record: one per channel. */
#define RECORDER_RECORD_WORDS 6

/** Records the board's buffer holds (SERVO_RECORDER_WORDS / RECORDER_RECORD_WORDS); the drive
 *  declares its store as recorder_record_t[RECORDER_CAPACITY]. */
#define RECORDER_CAPACITY (SERVO_RECORDER_WORDS / RECORDER_RECORD_WORDS)

#if (RECORDER_CAPACITY < 2) || (SERVO_RECORDER_WORDS > 1048576L)
#error "SERVO_RECORDER_WORDS: 12 to 1048576 words (two records at least; indices fit int32_t)"
#endif

/** The channels, in record order (word index). The same list on every board. */
typedef enum {
    RECORDER_CH_POS_COUNTS = 0, /**< y[k] in encoder counts (int32, two's complement) */
    RECORDER_CH_REF_MM = 1,     /**< r[k] (float bits) */
    RECORDER_CH_ERR_MM = 2,     /**< e[k] = y[k] - r[k] (float bits) */
    RECORDER_CH_CMD_V = 3,      /**< the applied (clamped) command (float bits) */
    RECORDER_CH_S_MM = 4,       /**< s[k] of the active law (float bits) */
    RECORDER_CH_STATUS = 5,     /**< bits 0..7 servo_state_t, 8..15 SERVO_FLAG_*, 16..31 SERVO_FAULT_* */
    RECORDER_CH_COUNT = 6
} recorder_channel_t;

/** Trigger kinds. Edges compare a kept tick with the previous kept tick (the decimated signal). */
typedef enum {
    RECORDER_TRIG_NOW = 0,   /**< the first kept tick (pre must be 0) */
    RECORDER_TRIG_STATE = 1, /**< entry into cfg.state */
    RECORDER_TRIG_FAULT = 2, /**< a fault bit set that was clear at the previous kept tick */
    RECORDER_TRIG_RISE = 3,  /**< cfg.channel from below cfg.level to >= cfg.level */
    RECORDER_TRIG_FALL = 4,  /**< cfg.channel from above cfg.level to <= cfg.level */
    RECORDER_TRIG_COUNT = 5
} recorder_trigger_t;

/** Recorder state (written by the interrupt only, after boot). */
typedef enum {
    RECORDER_IDLE = 0,      /**< never armed since init */
    RECORDER_ARMED = 1,     /**< recording into the ring, waiting for the trigger */
    RECORDER_TRIGGERED = 2, /**< the trigger fired: recording the post-trigger records */
    RECORDER_DONE = 3,      /**< capture complete: readable */
    RECORDER_STOPPED = 4    /**< stopped by the background before the end: what was recorded is readable */
} recorder_state_t;

/** One record: what the interrupt passes each tick (the values it applied) and what is stored,
 *  the same struct (the store is one struct copy). Six 32-bit members: no padding on any target,
 *  C28x included. */
typedef struct {
    int32_t pos_counts; /**< y[k], counts */
    float ref_mm;       /**< r[k] */
    float err_mm;       /**< e[k] = y[k] - r[k] */
    float cmd_v;        /**< command applied this tick */
    float s_mm;         /**< s[k] of the active law */
    uint32_t status;    /**< recorder_status(state, flags, faults) */
} recorder_record_t;

/** The status word of a record: servo_state_t in bits 0..7, SERVO_FLAG_* in 8..15, SERVO_FAULT_*
 *  (latched and pending) in 16..31. Any context. */
static inline uint32_t recorder_status(uint16_t state, uint16_t flags, uint16_t faults)
{
    return ((uint32_t)state & 0xFFu) | (((uint32_t)flags & 0xFFu) << 8u) | ((uint32_t)faults << 16u);
}

/** A capture's configuration (what the background arms). */
typedef struct {
    recorder_trigger_t trigger;
    recorder_channel_t channel; /**< level triggers: any channel but RECORDER_CH_STATUS */
    uint16_t state;             /**< RECORDER_TRIG_STATE: the servo_state_t whose entry triggers */
    float level;                /**< level triggers: threshold in the channel's unit (counts as a
                                     float: exact below 2^24, which the parameters guarantee) */
    int32_t decimation;         /**< keep one tick in decimation, 1..65535 */
    int32_t length;             /**< records in the capture, 1..capacity */
    int32_t pre;                /**< of them before the trigger record, 0..length - 1 (0 for NOW) */
} recorder_config_t;

/** The read-out header of a DONE or STOPPED capture. */
typedef struct {
    recorder_state_t state;
    recorder_trigger_t trigger;
    int32_t triggered;     /**< 1: the trigger fired (trigger_index and trigger_tick valid) */
    int32_t records;       /**< records in the capture, oldest first */
    int32_t trigger_index; /**< chronological index of the trigger record (= pre-trigger records kept) */
    int32_t decimation;
    uint32_t trigger_tick; /**< tick of the trigger record (tick 0: the one after the tick that
                                took the arm; mod 2^32) */
    uint32_t first_tick;   /**< the same at record 0; record i is at first_tick + i * decimation */
    int32_t words;         /**< records * RECORDER_RECORD_WORDS */
    uint32_t crc;          /**< CRC-32 (zlib's) of the words as little-endian bytes, in read-out order */
} recorder_header_t;

/** The recorder. Fields are grouped by owner; nothing outside recorder.c touches them. */
typedef struct {
    recorder_record_t *store; /**< capacity records (init) */
    int32_t capacity;
    /* Background-owned: the request, written only while req_seq == ack_seq. */
    recorder_config_t req_cfg;
    int32_t req_stop;         /**< 1: the request is a stop, 0: an arm */
    volatile uint32_t req_seq;
    uint32_t crc;             /**< read-out cache */
    int32_t crc_valid;
    /* Interrupt-owned. */
    volatile uint32_t ack_seq;
    volatile recorder_state_t state;
    recorder_config_t run;    /**< the configuration taken with the arm */
    int32_t phase;            /**< 0 not running, 1 ARMED, 2 TRIGGERED (state, for the interrupt) */
    int32_t post;             /**< run.length - run.pre: records from the trigger on */
    int32_t w;                /**< next slot */
    uint32_t laps;            /**< wraps of the ring: laps * length + w records so far (mod 2^32) */
    int32_t dec_left;         /**< ticks to the next kept one */
    int32_t post_left;        /**< post-trigger records still to write */
    int32_t t_slot;           /**< slot of the trigger record */
    uint32_t t_laps;          /**< laps at the trigger */
    int32_t pre_n;            /**< pre-trigger records kept */
    int32_t triggered;
    float lvl_sgn, lvl_s;     /**< level trigger: v * lvl_sgn >= lvl_s (RISE 1, FALL -1; level * sgn) */
    uint32_t c_mask, c_lo, c_span; /**< integer trigger: (status & c_mask) - c_lo <= c_span */
    int32_t prev_cond;        /**< the trigger's condition at the previous kept tick */
} recorder_t;

/** Bind the store (capacity records, 2..RECORDER_CAPACITY) and clear: IDLE. SERVO_E_NULL,
 *  SERVO_E_CAPACITY: refused, nothing changed. Background context before the interrupt samples it
 *  (boot), or with the interrupt not calling recorder_isr_sample. */
servo_err_t recorder_init(recorder_t *r, recorder_record_t *store, int32_t capacity);

/**
 * Arm a capture: checks cfg, then posts it for the interrupt, which takes it at the end of its
 * next recorder_isr_sample; the tick after that one is tick 0 and gives the first record (the
 * taking tick gives the edge triggers their previous value). Refused, nothing changed:
 * SERVO_E_NULL; SERVO_E_UNKNOWN (trigger, channel or state not in its list); SERVO_E_RANGE
 * (decimation outside 1..65535, pre < 0 or >= length, pre > 0 with NOW, a level trigger on the
 * status channel); SERVO_E_CAPACITY (length outside 1..capacity, pre > capacity);
 * SERVO_E_NOT_FINITE (level of a level trigger); SERVO_E_BUSY (a request not yet taken);
 * SERVO_E_STATE (a capture running: ARMED or TRIGGERED). Background context.
 */
servo_err_t recorder_arm(recorder_t *r, const recorder_config_t *cfg);

/** Stop the running capture at the interrupt's next tick (what was recorded stays readable:
 *  STOPPED; a capture that completes first stays DONE). SERVO_E_BUSY: a request not yet taken;
 *  SERVO_E_STATE: no capture running. Background context. */
servo_err_t recorder_stop(recorder_t *r);

/** The state as of the interrupt's last tick. Any context. */
recorder_state_t recorder_state(const recorder_t *r);

/** True while a request of the background waits for the interrupt. Any context. */
bool recorder_pending(const recorder_t *r);

/**
 * One control tick. While ARMED or TRIGGERED, counts the decimation down and on a kept tick
 * stores x (one struct copy), then tests the trigger (ARMED) or counts down the post-trigger
 * records (TRIGGERED; DONE at the last). Then takes a pending request. Bounded: no loop, no
 * division. Interrupt context (once per tick, after the command is applied). The same as
 * recorder_isr_slot, filling the slot, recorder_isr_kept, then recorder_isr_take if
 * recorder_isr_request (the drive's interrupt uses those to write its record in place).
 */
void recorder_isr_sample(recorder_t *r, const recorder_record_t *x);

/**
 * This tick's slot: counts the decimation down and returns the slot of a kept tick, which the
 * caller fills whole and then passes to recorder_isr_kept in the same tick; NULL when nothing is
 * kept (not running, or decimated out). Interrupt context, O(1), inline (an idle recorder costs a
 * load and a branch).
 */
static inline recorder_record_t *recorder_isr_slot(recorder_t *r)
{
    if (r->phase == 0) {
        return NULL;
    }
    const int32_t left = r->dec_left - 1;
    if (left != 0) {
        r->dec_left = left;
        return NULL;
    }
    r->dec_left = r->run.decimation;
    return &r->store[r->w];
}

/** The slot recorder_isr_slot gave, filled: advance, then count down (TRIGGERED) or test the
 *  trigger on it (ARMED). Interrupt context, O(1). */
void recorder_isr_kept(recorder_t *r);

/** Whether a request of the background waits (recorder_isr_take's work). Interrupt context. */
static inline bool recorder_isr_request(const recorder_t *r)
{
    return r->req_seq != r->ack_seq;
}

/** Take the pending request after this tick's record (x: this tick's record, the edge triggers'
 *  previous value): an arm starts a capture with the next tick, a stop ends a running one.
 *  Interrupt context, O(1); only when recorder_isr_request. */
void recorder_isr_take(recorder_t *r, const recorder_record_t *x);

/** The header of a DONE or STOPPED capture (computes the CRC once per capture: O(words)).
 *  SERVO_E_BUSY: a request pending; SERVO_E_STATE: IDLE or a capture running. Background context. */
servo_err_t recorder_header(recorder_t *r, recorder_header_t *out);

/** n words of the capture from word offset, oldest record first (the ring unrolled), each word as
 *  the record layout says. SERVO_E_RANGE: offset < 0, n < 0 or offset + n > words; SERVO_E_BUSY,
 *  SERVO_E_STATE as recorder_header. Background context. */
servo_err_t recorder_read_words(const recorder_t *r, int32_t offset, uint32_t *dst, int32_t n);

/** CRC-32 (IEEE 802.3, reflected 0xEDB88320, init and final xor 0xFFFFFFFF: zlib's crc32) of n
 *  bytes held one per uint16_t (low 8 bits), continuing crc (0 to start): crc32(crc32(0, a), b) =
 *  crc32(0, a b). Any context. */
uint32_t recorder_crc32_bytes(uint32_t crc, const uint16_t *bytes, int32_t n);

/** The same over n 32-bit words, each as 4 little-endian bytes. Any context. */
uint32_t recorder_crc32_words(uint32_t crc, const uint32_t *words, int32_t n);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_RECORDER_H */
