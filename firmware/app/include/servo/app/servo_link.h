/* SPDX-License-Identifier: MIT */
/**
 * @file servo_link.h
 * @brief The one handover between the two contexts of the drive. Everything the background and
 *        the control interrupt share is here, and each datum has one writer:
 *
 *   configuration  background -> interrupt   shadow set + ready flag: the background writes the
 *                                            shadow only while the flag is clear, the interrupt
 *                                            copies it at the start of a tick and clears the flag;
 *                                            the background prepares with it what the interrupt
 *                                            would otherwise derive at a mode change (the move
 *                                            profile's start constants, shadow_prof)
 *   commands       background -> interrupt   mailbox (mode changes, moves: the interrupt decides)
 *   results        interrupt -> background   mailbox (one per command: the REPLY's reason)
 *   watchdog feed  background -> interrupt   a counter the background increments
 *   ESTOP, DISABLE background -> interrupt   a flag each, the background sets and the interrupt
 *                                            clears when it takes it, after the tick's commands
 *   status         interrupt -> background   seqlock: odd while the interrupt writes (every tick)
 *   active gains   interrupt -> background   seqlock, written at a configuration swap only
 *   meter samples  interrupt -> background   a ring the interrupt appends one sample to per
 *                                            control tick (d, its lag, the law, the window and
 *                                            a restart count) and the background folds into the
 *                                            disturbance meter, which is the background's
 *                                            (issue 19: the meter's bookkeeping left the tick)
 *
 * A seqlock read that never finds a quiet moment reports it: the status read then gives the last
 * consistent copy (kept by the background), the gains read writes nothing. The background never
 * writes the interrupt's state or a law's ring; it asks. Functions say which context may call
 * them; the ones on the interrupt's path are inline.
 */
#ifndef SERVO_APP_SERVO_LINK_H
#define SERVO_APP_SERVO_LINK_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_board.h"
#include "servo/app/dist_meter.h"
#include "servo/app/mailbox.h"
#include "servo/app/servo.h"
#include "servo/app/servo_derive.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Samples the meter ring holds (a power of two): 256 control ticks, 12.8 ms at 20 kHz and 2.56 s
 *  at 100 Hz. A background that folds less often loses samples: it counts the loss and restarts
 *  the meter's window (servo_link_meter_lost), never folds a sample overwritten under it. */
#define SERVO_LINK_METER_DEPTH 256u
/** lag_gen of a meter sample: the measurement's lag in bits 0..19 (lags are at most SERVO_N_MAX
 *  <= 10^6 < 2^20), the interrupt's restart count in bits 20..31 (adding this is one restart). */
#define SERVO_LINK_METER_LAG_MASK 0xFFFFFu
#define SERVO_LINK_METER_GEN_ONE 0x100000u

/** One control tick's sample for the disturbance meter (interrupt -> background). */
typedef struct {
    float d_mm;       /**< d measured by the law that ran (smrc_tick_t d_meas; valid when the lag is not 0) */
    uint32_t lag_gen; /**< its lag (0: none this tick) | restart count (SERVO_LINK_METER_GEN_ONE units):
                           a new count restarts the window before this sample */
    uint32_t win_law; /**< the window in ticks (the configuration's meter_window) << 1 | the law
                           (0 SMC instance, 1 tracking instance) */
} servo_meter_sample_t;

/** The shared data (defined in servo_link.c; touch it only through the functions below). */
typedef struct {
    servo_rt_t shadow;             /**< background writes while !shadow_ready */
    move_profile_prep_t shadow_prof; /**< background: shadow.prof prepared (move_profile_prepare),
                                        written with shadow, taken with it */
    volatile int32_t shadow_ready; /**< background sets, interrupt clears */
    volatile uint32_t feed_seq;    /**< background increments: a valid host command was seen */
    volatile uint32_t post_seq;    /**< background increments after each hand-over below it
                                        (configuration, command, ESTOP, DISABLE): a tick whose
                                        count is unchanged has none to take (one look, not four) */
    volatile int32_t estop;        /**< background sets, interrupt clears */
    volatile int32_t disable;      /**< background sets, interrupt clears */
    mailbox_t cmd;                 /**< background -> interrupt, answered in place */
    volatile uint32_t snap_seq;    /**< odd while snap is written */
    servo_status_t snap;           /**< the status: the background computes it from the
                                        interrupt's state when a tick has run since (the
                                        interrupt writes no status, issue 19) */
    uint32_t snap_src;             /**< background: the interrupt's tick snap was computed at */
    int32_t snap_valid;            /**< background: snap holds a computed status (0 after boot) */
    servo_status_t snap_last;      /**< background: the last consistent copy it read */
    volatile uint32_t gains_seq;   /**< interrupt: odd while it writes gains */
    smrc_gains_t gains;            /**< interrupt writes at a configuration swap: the gains in use */
    uint32_t meter_tail;           /**< background: samples folded (or skipped as lost) */
    uint32_t meter_gen;            /**< background: the restart count of the last sample folded */
    uint32_t meter_lost;           /**< background: folds that found samples overwritten */
    dist_meter_t meter;            /**< background: the disturbance meter */
    uint16_t meter_law;            /**< background: the law of its last result */
    volatile uint32_t meter_results; /**< background writes after a fold: meter.seq (the
                                        interrupt's METER flag for the recorder reads it) */
} servo_link_t;

extern servo_link_t g_servo_link;

/** The meter samples' ring: the interrupt writes a slot, then the head (samples appended since
 *  boot, wrapping; slot head mod SERVO_LINK_METER_DEPTH is the next); the background reads. */
extern servo_meter_sample_t g_servo_meter_q[SERVO_LINK_METER_DEPTH];
extern volatile uint32_t g_servo_meter_head;

/** Empty everything. Boot only: neither context running. */
void servo_link_init(void);

/* ---- background side ---- */

/** True while a posted configuration has not yet reached the interrupt. Background context. */
bool servo_link_config_pending(void);

/** Hand rt to the interrupt's next safe point; false (nothing written) while one is pending. */
bool servo_link_config_post(const servo_rt_t *rt);

/** Hand rt over while the control timer is stopped (replaces a pending one). Background context. */
void servo_link_config_post_stopped(const servo_rt_t *rt);

/** Queue a command for the interrupt; false when the mailbox is full. Background context. */
bool servo_link_cmd_post(const mailbox_msg_t *m);

/** Take the next command result; false when none. Background context. */
bool servo_link_result_take(mailbox_msg_t *m);

/** A valid host command was seen: feed the watchdog. Background context. */
void servo_link_feed(void);

/** Request the emergency stop: the interrupt latches ESTOP at its next tick, after that tick's
 *  commands (so none of them can undo it). Background context. */
void servo_link_estop(void);

/** Request DISABLE, taken as the emergency stop is. Background context. */
void servo_link_disable(void);

/** True while a requested emergency stop has not yet been taken. Background context. */
bool servo_link_estop_pending(void);

/** True while a requested DISABLE has not yet been taken. Background context. */
bool servo_link_disable_pending(void);

/**
 * A consistent copy of the interrupt's latest status: true. False when every try overlapped a
 * write (not on one core, where the interrupt never nests, unless something preempts the reader for
 * ticks): *out is then the last consistent copy read, which may be stale. When a tick has run since
 * snap was last computed, it is first recomputed from the interrupt's state (servo_isr_status_copy,
 * retried while a tick overlaps the copy), so a consistent copy is the status as of the last
 * completed tick: never older (issue 19: the interrupt writes no status). Background context, or
 * the interrupt's own context between its ticks (the PIL board's tick handler).
 */
bool servo_link_status_read(servo_status_t *out);

/**
 * A consistent copy of the gains the interrupt took at its last configuration swap: true. False,
 * *out untouched, when every try overlapped a write: not from the background, whose read overlaps
 * at most one swap (only the background hands configurations over). Background context, or the
 * interrupt itself; never a context that can preempt the interrupt.
 */
bool servo_link_gains_read(smrc_gains_t *out);

/** Folds since boot that found meter samples overwritten before they were read (each restarted
 *  the meter's window). Background context. */
uint32_t servo_link_meter_lost(void);

/* ---- interrupt side (inline: the control path) ---- */

/** Copy a pending configuration into *act, its prepared profile constants into *prof, and release
 *  the shadow; false when none. Interrupt context. */
static inline bool servo_link_config_take(servo_rt_t *act, move_profile_prep_t *prof)
{
    if (g_servo_link.shadow_ready == 0) {
        return false;
    }
    hal_board_barrier();
    *act = g_servo_link.shadow;
    *prof = g_servo_link.shadow_prof;
    hal_board_barrier();
    g_servo_link.shadow_ready = 0;
    return true;
}

/** The hand-over counter (post_seq). Interrupt context. */
static inline uint32_t servo_link_post_seq(void)
{
    return g_servo_link.post_seq;
}

/** The watchdog counter. Interrupt context. */
static inline uint32_t servo_link_feed_seq(void)
{
    return g_servo_link.feed_seq;
}

/** True once per emergency-stop request. Interrupt context. */
static inline bool servo_link_estop_take(void)
{
    if (g_servo_link.estop == 0) {
        return false;
    }
    g_servo_link.estop = 0;
    return true;
}

/** True once per DISABLE request. Interrupt context. */
static inline bool servo_link_disable_take(void)
{
    if (g_servo_link.disable == 0) {
        return false;
    }
    g_servo_link.disable = 0;
    return true;
}

/** Commands waiting (posted, not answered): what the tick may take. Interrupt context. */
static inline int32_t servo_link_cmd_count(void)
{
    return mailbox_count(&g_servo_link.cmd);
}

/** The oldest command waiting, in its slot, until servo_link_cmd_answer; only when
 *  servo_link_cmd_count said one waits. Interrupt context. */
static inline mailbox_msg_t *servo_link_cmd_oldest(void)
{
    return mailbox_oldest(&g_servo_link.cmd);
}

/** A command waits in the ring (posted, not answered yet). Interrupt context (inline). */
static inline bool servo_link_cmd_waiting(void)
{
    return g_servo_link.cmd.tail != g_servo_link.cmd.head;
}

/** Answer m, the command servo_link_cmd_oldest gave, in its slot (the background reads it back:
 *  servo_link_result_take). Interrupt context. */
static inline void servo_link_cmd_answer(mailbox_msg_t *m, servo_err_t result)
{
    mailbox_answer(&g_servo_link.cmd, m, result);
}

/** Append this control tick's meter sample (lag_gen, win_law: servo_meter_sample_t). No barrier:
 *  on one core the background never sees the interrupt half way, and it reads the head before
 *  the slots (servo_link.c). Interrupt context, every control tick (inline). */
static inline void servo_link_meter_push(float d_mm, uint32_t lag_gen, uint32_t win_law)
{
    const uint32_t h = g_servo_meter_head;
    servo_meter_sample_t *e = &g_servo_meter_q[h & (SERVO_LINK_METER_DEPTH - 1u)];
    e->d_mm = d_mm;
    e->lag_gen = lag_gen;
    e->win_law = win_law;
    g_servo_meter_head = h + 1u;
}

/** Whether the meter has published a result (as of the background's last fold: at most one
 *  background pass behind the tick). Interrupt context (the recorder's METER flag). */
static inline bool servo_link_meter_has_result(void)
{
    return g_servo_link.meter_results > 0u;
}

/** Publish the gains a configuration swap put in use (a swap only: nothing per tick). Interrupt
 *  context (or boot). */
static inline void servo_link_gains_publish(const smrc_gains_t *g)
{
    g_servo_link.gains_seq = g_servo_link.gains_seq + 1u;
    hal_board_barrier();
    g_servo_link.gains = *g;
    hal_board_barrier();
    g_servo_link.gains_seq = g_servo_link.gains_seq + 1u;
}

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_LINK_H */
