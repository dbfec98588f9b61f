/* SPDX-License-Identifier: MIT */
/**
 * @file servo_isr.h
 * @brief The control interrupt's own state and the functions its files share (servo_isr.c:
 *        sense, configuration swap, control, monitors, status; servo_mode.c: the mode state
 *        machine). Owned by the interrupt: nothing outside these two files writes it, and the
 *        background reaches it only through servo_link.h. Internal to the drive application.
 */
#ifndef SERVO_APP_SERVO_ISR_H
#define SERVO_APP_SERVO_ISR_H

#include <stdint.h>

#include "servo/app/band_monitor.h"
#include "servo/app/excite.h"
#include "servo/app/mailbox.h"
#include "servo/app/move_profile.h"
#include "servo/app/recorder.h"
#include "servo/app/servo.h"
#include "servo/app/servo_derive.h"
#include "servo/app/trk_ref.h"
#include "servo/smrc_arx.h"
#include "servo/smrc_pp.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The interrupt's state. The scalars the tick reads come first, the configuration next and the
 *  laws and the move profile (its 16 KiB window) last: on the Cortex-M4F a field within 1020 bytes
 *  of the start is one load or store (a float's VLDR/VSTR reaches no farther), one beyond it needs
 *  an address computed first (issue 19). */
typedef struct {
    servo_state_t state;
    uint16_t faults;         /**< latched */
    uint16_t pending_faults; /**< latched when the fault reaction (STOPPING) ends */
    uint32_t tick;
    int32_t pp_on;           /**< the form bound to the rings: 1 smrc_pp, 0 law (18) */
    int32_t laws_need_cfg;   /**< the swap's gains are not yet in the laws */
    int32_t rec_trk;         /**< the law's role (1 the tracking instance, 0 the SMC one), the
                                  instance the control runs and, for law (18), the one whose ring
                                  it records; it follows ref_trk at the end of a tick with a
                                  switch pending (servo_isr_switch: law (18)'s other instance is
                                  seeded then, smrc_arx_seed) */
    int32_t ref_trk;         /**< the reference's source: 1 trk_ref (TRACKING's approach and path),
                                  0 the move profile. Outside a pending switch ref_trk == rec_trk ==
                                  (state == TRACKING) */
    int32_t sw_pending;      /**< SERVO_SW_* bits: a switch of the reference or the role that a
                                  mode event accepted, completed at the end of the next tick
                                  (servo_mode_switch_ref, servo_isr_switch); 0 almost always */
    int32_t band_key;        /**< 2 lag + law_id band_mm was chosen for; -1: to be chosen again
                                  (a swap; boot): servo_isr_monitors */
    float stall_thr_mm;      /**< act.stall_travel_mm, +Inf when it is off (not > 0) */
    uint32_t flags_cfg;      /**< the heartbeat flags the configuration alone sets: TRK_READY */
    uint32_t flags_cfg_on;   /**< ... and those it sets while enabled: WATCHDOG */
    int32_t prof_lim_new;    /**< act.prof differs from prof_lim (servo_mode_limits_taken) */
    float ref_prev, ref_k, ref_next; /**< r[k-1], r[k], r[k+1] (mm) */
    int32_t ref_k_on_path;   /**< r[k] is a sample of the tracking path */
    int32_t ref_next_on_path;
    float target_mm;         /**< last MOVE_TO target */
    int32_t target_valid;
    int32_t counts;          /**< y[k] in encoder counts */
    int32_t enc_prev_valid;
    float y_mm, s_mm, e_mm, u_v, band_mm;
    int32_t lag;
    uint16_t law_id;         /**< 0 = SMC instance, 1 = tracking instance */
    int32_t follow_count;
    uint32_t feed_seen;
    uint32_t post_seen;      /**< servo_link_post_seq at the last tick's look at the hand-overs */
    uint32_t fed_tick;       /**< tick of the last feed of the host watchdog (a host frame, an
                                  accepted command, ENABLE): silence is tick - fed_tick */
    excite_t ex;             /**< the identification excitation (HOLD only); ex.state is the one
                                  word the tick reads when none runs */
    int32_t ex_sat;          /**< the last excited tick's command was clamped (excite_step's input) */
    band_monitor_t band;
    uint32_t meter_gen;      /**< the meter's restart count, in SERVO_LINK_METER_GEN_ONE units (the
                                  meter is the background's: servo_link_meter_push) */
    uint32_t meter_win;      /**< act.meter_window << 1 (a meter sample's win_law without the law) */
    int32_t stop_settle;
    int32_t inject_nan;
    move_profile_limits_t prof_lim; /**< the limits prof was last started with */
    move_profile_prep_t prof_prep;  /**< act.prof prepared by the background (servo_link_config_take;
                                         at boot servo_isr_init): what a start uses */
    int32_t brake_left;      /**< > 0: the feedback-loss stop runs (zero command), ticks left */
    int32_t stall_counts;    /**< the count when it last changed */
    float stall_ref_mm;      /**< r[k] when the count last changed */
    trk_ref_t tref;          /**< TRACKING reference: approach, then the path */
    servo_rt_t act;          /**< configuration in use (from the last swap) */
    smrc_arx_t smc, trk;     /**< the SMC (N = 1) and the tracking law; the running one records every
                                  enabled tick, the other is seeded with its last two samples when
                                  its role starts (servo_isr_switch, smrc_arx_seed) */
    smrc_pp_t smc_pp, trk_pp;/**< the same two roles in the smrc_pp form; each shares its ring
                                  with the smrc_arx instance of its role: only the form of pp_on
                                  computes and records */
    move_profile_t prof;     /**< HOLD, POSITIONING, STOPPING reference; runs TRACKING's approach */
    const smrc_tick_t *trk_tick; /**< the tick state of the tracking instance of the form bound
                                      (&trk_pp.tick or &trk.tick, set with pp_on); last, so that
                                      no field the tick reads moves out of a load's reach */
} servo_isr_t;

/** servo_isr_t.sw_pending (issue 19: the two heavy switches take two ticks). SERVO_SW_ENTER:
 *  TRACK was accepted; the approach (or the path) starts at the end of the next tick, the profile
 *  running meanwhile. SERVO_SW_LEAVE: the tracking path was left on it; the move profile starts
 *  from the path's last two samples at the end of the next tick, the path running meanwhile.
 *  SERVO_SW_ROLE: the state changed; the law's role follows the reference's source then. */
#define SERVO_SW_ENTER 1
#define SERVO_SW_LEAVE 2
#define SERVO_SW_ROLE 4

/** Events of the mode state machine (servo_mode.c). */
typedef enum {
    SERVO_EV_ENABLE = 0,
    SERVO_EV_DISABLE,
    SERVO_EV_CLEAR_FAULTS,
    SERVO_EV_HOLD,       /**< SET_MODE 1 */
    SERVO_EV_POSITION,   /**< SET_MODE 2 */
    SERVO_EV_TRACK,      /**< SET_MODE 3 */
    SERVO_EV_MOVE,       /**< MOVE_TO target */
    SERVO_EV_FAULT,      /**< fault bits detected: disable now */
    SERVO_EV_HOST_LOST,  /**< the watchdog expired: the fault reaction (quick stop) */
    SERVO_EV_STOPPED,    /**< the quick stop has come to rest (or the feedback-loss stop ended) */
    SERVO_EV_STALL,      /**< the stall monitor: feedback lost, the zero-command stop */
    SERVO_EV_COUNT
} servo_event_t;

/**
 * The state machine: take event ev (with its fault bits or target) in the present state, by the
 * one transition table. SERVO_OK: the transition and its action were taken; otherwise the reason
 * it was refused, and nothing changed. Interrupt context (boot: before the timer starts).
 */
servo_err_t servo_mode_event(servo_isr_t *z, servo_event_t ev, uint16_t fault_bits, float target_mm);

/** The state the table leads to from st on ev, when ev is not refused (for tests). Any context. */
servo_state_t servo_mode_next(servo_state_t st, servo_event_t ev);

/** True in the states where the amplifier is on (HOLD, POSITIONING, TRACKING, STOPPING). Any
 *  context (inline: the interrupt asks twice a tick). */
static inline bool servo_mode_enabled(servo_state_t st)
{
    return ((uint32_t)st - (uint32_t)SERVO_STATE_HOLD) <= ((uint32_t)SERVO_STATE_STOPPING - (uint32_t)SERVO_STATE_HOLD);
}

/** The gains of the tracking law of the form bound to the rings (TRACKING's law). Interrupt
 *  context (inline: the mode transitions and the status). */
static inline const smrc_gains_t *servo_isr_trk_gains(const servo_isr_t *z)
{
    return (z->pp_on != 0) ? &z->trk_pp.cfg.gains : &z->trk.cfg.gains;
}

/** A configuration has been taken into act (the swap; boot): notes whether its motion limits
 *  differ from those the profile was started with, so that a mode command compares them only
 *  then (servo_mode.c). Interrupt context (boot: before the timer starts). */
void servo_mode_limits_taken(servo_isr_t *z);

/**
 * The reference's part of a pending switch (sw_pending's ENTER and LEAVE bits, cleared): the
 * approach set up from the profile's last output, or the profile started from the path's last two
 * samples with the target or stop the accepted event gave it. Called by servo_isr_switch when it
 * completes the switch (ENTER: at the end of the tick after the one whose event set the bit;
 * LEAVE: at the end of the tick after that, once the SMC instance has the law), in an enabled
 * state without the feedback-loss stop (the caller's check). Interrupt context, O(1).
 */
void servo_mode_switch_ref(servo_isr_t *z);

/** Restart the stall monitor's history at the present reading (ENABLE). Interrupt context. */
void servo_isr_stall_reset(servo_isr_t *z);

/**
 * The status as of the interrupt's last completed tick, computed from its state (the interrupt
 * itself writes no status: issue 19). True when no tick ran during the copy (then *out is
 * consistent); false: *out may mix two ticks, try again. Background context (or the interrupt's
 * own context between ticks); servo_link_status_read is the one caller.
 */
bool servo_isr_status_copy(servo_status_t *out);

/** The capture recorder the interrupt feeds every tick (docs/recorder.md). The background arms,
 *  stops and reads it with recorder.h's background functions only (the request handshake: the
 *  interrupt owns the rest). Any context (the pointer). */
recorder_t *servo_isr_recorder(void);


/** The interrupt's tick count (servo_status_t.tick of its last completed tick). Any context. */
uint32_t servo_isr_tick(void);

/**
 * Boot: bind the laws to their rings, configure everything from rt (the first status read computes
 * the first status);
 * latch boot_faults (FAULT). Background context before the control timer starts.
 */
void servo_isr_init(const servo_rt_t *rt, uint16_t boot_faults);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_APP_SERVO_ISR_H */
