/* SPDX-License-Identifier: MIT */
/*
 * The capture recorder (recorder.h; docs/recorder.md). Contexts: recorder_isr_sample and the
 * recorder_isr_* helpers run in the control interrupt; recorder_init, recorder_arm, recorder_stop,
 * recorder_header and recorder_read_words in the background; the CRC and the two queries in
 * either. The background writes only the request (then advances req_seq); the interrupt writes
 * everything else and the buffer, and publishes a state change after a barrier.
 */
#include "servo/app/recorder.h"

#include <stddef.h>

#include "hal/hal_board.h"
#include "servo/app/servo.h"
#include "servo/app/wire.h"
#include "servo/fmath.h"

/* Largest decimation (the CAN protocol carries it in 16 bits). */
#define RECORDER_DECIMATION_MAX 65535

/* The interrupt's phase (recorder_t.phase): what a kept tick does. */
#define RECORDER_PH_OFF 0    /* not running (IDLE, DONE, STOPPED) */
#define RECORDER_PH_STATUS 1 /* ARMED, an integer trigger on the status word (STATE, FAULT) */
#define RECORDER_PH_POST 2   /* TRIGGERED */
#define RECORDER_PH_LEVEL 3  /* ARMED, a level trigger (RISE, FALL) */

/* ---- interrupt context ---- */

/* The level channel as a float (counts: exact below 2^24). arm admits only these five. */
static inline float recorder_isr_level(recorder_channel_t ch, const recorder_record_t *x)
{
    float v;
    switch (ch) {
    case RECORDER_CH_POS_COUNTS:
        v = (float)x->pos_counts;
        break;
    case RECORDER_CH_REF_MM:
        v = x->ref_mm;
        break;
    case RECORDER_CH_ERR_MM:
        v = x->err_mm;
        break;
    case RECORDER_CH_CMD_V:
        v = x->cmd_v;
        break;
    default:
        v = x->s_mm;
        break;
    }
    return v;
}

/* A state change the background may act on: the fields it reads are stored before it. */
static void recorder_isr_publish(recorder_t *r, recorder_state_t st)
{
    hal_board_barrier();
    r->state = st;
}

/* A level trigger's condition: the channel at or beyond the level, v * sgn >= level * sgn
 * (RISE: sgn = 1, v >= level; FALL: sgn = -1, v <= level; exact: a sign change; NaN: false). */
static inline bool recorder_isr_level_cond(const recorder_t *r, const recorder_record_t *x)
{
    const float v = recorder_isr_level(r->run.channel, x);
    return (v * r->lvl_sgn) >= r->lvl_s;
}

/* An integer trigger's condition on the status word: (status & c_mask) - c_lo <= c_span,
 * unsigned (STATE: state bits == S; FAULT: fault bits != 0). */
static inline bool recorder_isr_status_cond(const recorder_t *r, const recorder_record_t *x)
{
    return ((x->status & r->c_mask) - r->c_lo) <= r->c_span;
}

/* The trigger fired on the record in slot: keep min(records before it, pre) before it and post
 * from it on. Records before it: laps * length + slot (the ring has wrapped laps times). */
static void recorder_isr_trigger(recorder_t *r, int32_t slot)
{
    r->t_slot = slot;
    r->t_laps = r->laps;
    r->pre_n = ((r->laps == 0u) && (slot < r->run.pre)) ? slot : r->run.pre;
    r->triggered = 1;
    r->post_left = r->post - 1;
    if (r->post_left <= 0) {
        r->phase = RECORDER_PH_OFF;
        recorder_isr_publish(r, RECORDER_DONE);
    } else {
        r->phase = RECORDER_PH_POST;
        r->state = RECORDER_TRIGGERED;
    }
}

/* The trigger's condition holds on the record in slot: it fires on the rising edge (the
 * condition false at the previous kept tick). */
static inline void recorder_isr_cond_true(recorder_t *r, int32_t slot)
{
    if (r->prev_cond == 0) {
        r->prev_cond = 1;
        recorder_isr_trigger(r, slot);
    }
}

/* Arm: the next tick is tick 0 and its record the first; this tick's record gives the edge's
 * previous value. NOW is triggered at once (its trigger record is the first). */
static void recorder_isr_start(recorder_t *r, const recorder_record_t *x)
{
    const recorder_trigger_t trig = r->req_cfg.trigger;
    r->run = r->req_cfg;
    r->post = r->run.length - r->run.pre;
    r->w = 0;
    r->laps = 0u;
    r->dec_left = 1;
    r->post_left = r->post;
    r->t_slot = 0;
    r->t_laps = 0u;
    r->pre_n = 0;
    r->lvl_sgn = (trig == RECORDER_TRIG_FALL) ? -1.0f : 1.0f;
    r->lvl_s = r->run.level * r->lvl_sgn;
    r->c_mask = 0xFFFF0000u; /* FAULT */
    r->c_lo = 0x10000u;
    r->c_span = 0xFFFEFFFFu;
    if (trig == RECORDER_TRIG_STATE) {
        r->c_mask = 0xFFu;
        r->c_lo = (uint32_t)r->run.state;
        r->c_span = 0u;
    }
    r->triggered = 0;
    r->state = RECORDER_ARMED;
    if (trig == RECORDER_TRIG_NOW) {
        r->triggered = 1;
        r->phase = RECORDER_PH_POST;
        r->state = RECORDER_TRIGGERED;
    } else if ((trig == RECORDER_TRIG_RISE) || (trig == RECORDER_TRIG_FALL)) {
        r->prev_cond = recorder_isr_level_cond(r, x) ? 1 : 0;
        r->phase = RECORDER_PH_LEVEL;
    } else {
        r->prev_cond = recorder_isr_status_cond(r, x) ? 1 : 0;
        r->phase = RECORDER_PH_STATUS;
    }
}

/* A pending request, after this tick's record: an arm starts a new capture with the next tick;
 * a stop ends a running capture and is a no-op on one that ended first. Bounded. */
void recorder_isr_take(recorder_t *r, const recorder_record_t *x)
{
    const uint32_t seq = r->req_seq;
    hal_board_barrier(); /* read the request only after the seq that published it */
    if (r->req_stop == 0) {
        recorder_isr_start(r, x);
    } else if (r->phase != RECORDER_PH_OFF) {
        r->phase = RECORDER_PH_OFF;
        r->state = RECORDER_STOPPED;
    } else {
        /* ended (DONE) before the stop arrived: the capture stays whole */
    }
    hal_board_barrier(); /* the new state before the acknowledgement */
    r->ack_seq = seq;
}

/* A kept tick of a running capture, its record in the slot at w: advance, then count down or
 * test the trigger on it. */
void recorder_isr_kept(recorder_t *r)
{
    const int32_t slot = r->w;
    const int32_t phase = r->phase;
    int32_t next = slot + 1;
    if (next >= r->run.length) {
        next = 0;
        r->laps += 1u;
    }
    r->w = next;
    const recorder_record_t *x = &r->store[slot];
    /* The dearest phase tested first (the level test), so that it pays the least for the tests. */
    if (phase == RECORDER_PH_LEVEL) {
        if (recorder_isr_level_cond(r, x)) {
            recorder_isr_cond_true(r, slot);
        } else {
            r->prev_cond = 0;
        }
    } else if (phase == RECORDER_PH_POST) {
        r->post_left -= 1;
        if (r->post_left <= 0) {
            r->phase = RECORDER_PH_OFF;
            recorder_isr_publish(r, RECORDER_DONE);
        }
    } else if (recorder_isr_status_cond(r, x)) { /* RECORDER_PH_STATUS */
        recorder_isr_cond_true(r, slot);
    } else {
        r->prev_cond = 0;
    }
}

void recorder_isr_sample(recorder_t *r, const recorder_record_t *x)
{
    recorder_record_t *slot = recorder_isr_slot(r);
    if (slot != NULL) {
        *slot = *x;
        recorder_isr_kept(r);
    }
    if (recorder_isr_request(r)) {
        recorder_isr_take(r, x);
    }
}

/* ---- background context ---- */

servo_err_t recorder_init(recorder_t *r, recorder_record_t *store, int32_t capacity)
{
    static const recorder_t k_zero;
    if ((r == NULL) || (store == NULL)) {
        return SERVO_E_NULL;
    }
    if ((capacity < 2) || (capacity > RECORDER_CAPACITY)) {
        return SERVO_E_CAPACITY;
    }
    *r = k_zero;
    r->store = store;
    r->capacity = capacity;
    r->state = RECORDER_IDLE;
    return SERVO_OK;
}

/* A level trigger's channel (a number: not the status word) and threshold. */
static servo_err_t recorder_check_level(const recorder_config_t *cfg)
{
    servo_err_t e = SERVO_OK;
    switch (cfg->channel) {
    case RECORDER_CH_POS_COUNTS:
    case RECORDER_CH_REF_MM:
    case RECORDER_CH_ERR_MM:
    case RECORDER_CH_CMD_V:
    case RECORDER_CH_S_MM:
        break;
    case RECORDER_CH_STATUS:
        e = SERVO_E_RANGE;
        break;
    default:
        e = SERVO_E_UNKNOWN;
        break;
    }
    if ((e == SERVO_OK) && !fmath_is_finite(cfg->level)) {
        e = SERVO_E_NOT_FINITE;
    }
    return e;
}

static servo_err_t recorder_check_trigger(const recorder_config_t *cfg)
{
    servo_err_t e = SERVO_OK;
    switch (cfg->trigger) {
    case RECORDER_TRIG_NOW:
        /* no history exists before the first tick */
        e = (cfg->pre != 0) ? SERVO_E_RANGE : SERVO_OK;
        break;
    case RECORDER_TRIG_STATE:
        e = (cfg->state > (uint16_t)SERVO_STATE_FAULT) ? SERVO_E_UNKNOWN : SERVO_OK;
        break;
    case RECORDER_TRIG_FAULT:
        break;
    case RECORDER_TRIG_RISE:
    case RECORDER_TRIG_FALL:
        e = recorder_check_level(cfg);
        break;
    default:
        e = SERVO_E_UNKNOWN;
        break;
    }
    return e;
}

static servo_err_t recorder_check_sizes(const recorder_t *r, const recorder_config_t *cfg)
{
    if ((cfg->decimation < 1) || (cfg->decimation > RECORDER_DECIMATION_MAX)) {
        return SERVO_E_RANGE;
    }
    if ((cfg->length < 1) || (cfg->length > r->capacity) || (cfg->pre > r->capacity)) {
        return SERVO_E_CAPACITY;
    }
    if ((cfg->pre < 0) || (cfg->pre >= cfg->length)) {
        return SERVO_E_RANGE;
    }
    return SERVO_OK;
}

static bool recorder_running(recorder_state_t st)
{
    return (st == RECORDER_ARMED) || (st == RECORDER_TRIGGERED);
}

servo_err_t recorder_arm(recorder_t *r, const recorder_config_t *cfg)
{
    if ((r == NULL) || (cfg == NULL)) {
        return SERVO_E_NULL;
    }
    servo_err_t e = recorder_check_trigger(cfg);
    if (e == SERVO_OK) {
        e = recorder_check_sizes(r, cfg);
    }
    if (e != SERVO_OK) {
        return e;
    }
    if (r->req_seq != r->ack_seq) {
        return SERVO_E_BUSY;
    }
    hal_board_barrier(); /* the state as of the acknowledgement (or later) */
    if (recorder_running(r->state)) {
        return SERVO_E_STATE;
    }
    /* No request pending and no capture running: the interrupt reads none of this until the seq
     * moves, and cannot leave IDLE/DONE/STOPPED by itself. */
    r->req_cfg = *cfg;
    r->req_stop = 0;
    r->crc_valid = 0;
    hal_board_barrier(); /* the request whole before the seq publishes it */
    r->req_seq = r->req_seq + 1u;
    return SERVO_OK;
}

servo_err_t recorder_stop(recorder_t *r)
{
    if (r == NULL) {
        return SERVO_E_NULL;
    }
    if (r->req_seq != r->ack_seq) {
        return SERVO_E_BUSY;
    }
    hal_board_barrier();
    if (!recorder_running(r->state)) {
        return SERVO_E_STATE;
    }
    r->req_stop = 1;
    hal_board_barrier();
    r->req_seq = r->req_seq + 1u;
    return SERVO_OK;
}

recorder_state_t recorder_state(const recorder_t *r)
{
    return r->state;
}

bool recorder_pending(const recorder_t *r)
{
    return r->req_seq != r->ack_seq;
}

/* Readable: DONE or STOPPED and no request pending (then the interrupt writes nothing). */
static servo_err_t recorder_readable(const recorder_t *r)
{
    if (r->req_seq != r->ack_seq) {
        return SERVO_E_BUSY;
    }
    hal_board_barrier(); /* the capture's fields as of the state read below, or earlier */
    const recorder_state_t st = r->state;
    if ((st != RECORDER_DONE) && (st != RECORDER_STOPPED)) {
        return SERVO_E_STATE;
    }
    hal_board_barrier();
    return SERVO_OK;
}

/* The oldest record's slot and the number of records (the ring unrolled). */
static void recorder_span(const recorder_t *r, int32_t *first, int32_t *count)
{
    int32_t start;
    if (r->triggered != 0) {
        *count = r->pre_n + (r->post - r->post_left);
        start = r->t_slot - r->pre_n;
    } else {
        *count = (r->laps == 0u) ? r->w : r->run.length;
        start = r->w - *count;
    }
    *first = (start < 0) ? (start + r->run.length) : start;
}

/* Kept ticks (records) before slot after laps wraps of the ring, mod 2^32. */
static uint32_t recorder_kept_at(const recorder_t *r, uint32_t laps, int32_t slot)
{
    return (laps * (uint32_t)r->run.length) + (uint32_t)slot;
}

/* Word k (channel k) of a record, as read out. */
static uint32_t recorder_word(const recorder_record_t *rec, int32_t k)
{
    uint32_t v;
    switch (k) {
    case 0:
        v = (uint32_t)rec->pos_counts;
        break;
    case 1:
        v = wire_f32_bits(rec->ref_mm);
        break;
    case 2:
        v = wire_f32_bits(rec->err_mm);
        break;
    case 3:
        v = wire_f32_bits(rec->cmd_v);
        break;
    case 4:
        v = wire_f32_bits(rec->s_mm);
        break;
    default:
        v = rec->status;
        break;
    }
    return v;
}

/* One byte into the reflected CRC-32 register, a nibble at a time (a 64-byte table). */
static uint32_t recorder_crc_byte(uint32_t reg, uint32_t byte)
{
    static const uint32_t k_nibble[16] = {
        0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
        0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
        0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
    uint32_t c = reg ^ (byte & 0xFFu);
    c = (c >> 4u) ^ k_nibble[c & 0xFu];
    c = (c >> 4u) ^ k_nibble[c & 0xFu];
    return c;
}

static uint32_t recorder_crc_word(uint32_t reg, uint32_t w)
{
    uint32_t c = recorder_crc_byte(reg, w);
    c = recorder_crc_byte(c, w >> 8u);
    c = recorder_crc_byte(c, w >> 16u);
    return recorder_crc_byte(c, w >> 24u);
}

/* CRC-32 of the capture's words in read-out order. */
static uint32_t recorder_crc_capture(const recorder_t *r, int32_t first, int32_t count)
{
    uint32_t reg = 0xFFFFFFFFu;
    int32_t slot = first;
    for (int32_t i = 0; i < count; ++i) {
        for (int32_t k = 0; k < RECORDER_RECORD_WORDS; ++k) {
            reg = recorder_crc_word(reg, recorder_word(&r->store[slot], k));
        }
        slot = ((slot + 1) >= r->run.length) ? 0 : (slot + 1);
    }
    return reg ^ 0xFFFFFFFFu;
}

servo_err_t recorder_header(recorder_t *r, recorder_header_t *out)
{
    if ((r == NULL) || (out == NULL)) {
        return SERVO_E_NULL;
    }
    const servo_err_t e = recorder_readable(r);
    if (e != SERVO_OK) {
        return e;
    }
    int32_t first = 0;
    int32_t count = 0;
    recorder_span(r, &first, &count);
    const uint32_t dec = (uint32_t)r->run.decimation;
    out->state = r->state;
    out->trigger = r->run.trigger;
    out->triggered = r->triggered;
    out->records = count;
    out->trigger_index = (r->triggered != 0) ? r->pre_n : 0;
    out->decimation = r->run.decimation;
    const uint32_t t_kept = recorder_kept_at(r, r->t_laps, r->t_slot);
    out->trigger_tick = t_kept * dec;
    if (r->triggered != 0) {
        out->first_tick = (t_kept - (uint32_t)r->pre_n) * dec;
    } else {
        /* stopped while armed: the newest record is the one before slot w */
        out->first_tick = (recorder_kept_at(r, r->laps, r->w) - (uint32_t)count) * dec;
    }
    out->words = count * RECORDER_RECORD_WORDS;
    if (r->crc_valid == 0) {
        r->crc = recorder_crc_capture(r, first, count);
        r->crc_valid = 1;
    }
    out->crc = r->crc;
    return SERVO_OK;
}

servo_err_t recorder_read_words(const recorder_t *r, int32_t offset, uint32_t *dst, int32_t n)
{
    if ((r == NULL) || ((dst == NULL) && (n != 0))) {
        return SERVO_E_NULL;
    }
    const servo_err_t e = recorder_readable(r);
    if (e != SERVO_OK) {
        return e;
    }
    int32_t first = 0;
    int32_t count = 0;
    recorder_span(r, &first, &count);
    const int32_t words = count * RECORDER_RECORD_WORDS;
    if ((offset < 0) || (n < 0) || (n > (words - offset))) {
        return SERVO_E_RANGE;
    }
    const int32_t rec = offset / RECORDER_RECORD_WORDS;
    int32_t k = offset - (rec * RECORDER_RECORD_WORDS);
    int32_t slot = first + rec;
    if (slot >= r->run.length) {
        slot -= r->run.length;
    }
    for (int32_t i = 0; i < n; ++i) {
        dst[i] = recorder_word(&r->store[slot], k);
        k += 1;
        if (k == RECORDER_RECORD_WORDS) {
            k = 0;
            slot = ((slot + 1) >= r->run.length) ? 0 : (slot + 1);
        }
    }
    return SERVO_OK;
}

/* ---- any context ---- */

uint32_t recorder_crc32_bytes(uint32_t crc, const uint16_t *bytes, int32_t n)
{
    uint32_t reg = crc ^ 0xFFFFFFFFu;
    if (bytes != NULL) {
        for (int32_t i = 0; i < n; ++i) {
            reg = recorder_crc_byte(reg, (uint32_t)bytes[i]);
        }
    }
    return reg ^ 0xFFFFFFFFu;
}

uint32_t recorder_crc32_words(uint32_t crc, const uint32_t *words, int32_t n)
{
    uint32_t reg = crc ^ 0xFFFFFFFFu;
    if (words != NULL) {
        for (int32_t i = 0; i < n; ++i) {
            reg = recorder_crc_word(reg, words[i]);
        }
    }
    return reg ^ 0xFFFFFFFFu;
}
