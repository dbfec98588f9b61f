/* SPDX-License-Identifier: MIT */
/*
 * The mode state machine of the drive: one transition table, one action per transition.
 * Interrupt context: every mode change happens here, in the control interrupt, which owns the
 * state; the background only queues the commands (servo_link.h). An event is taken after the
 * tick's control (servo_isr: the watchdog, the commands) or before its law (the sense's faults,
 * the stall, which touch no reference): an action on the reference starts from the one the tick
 * planned, ref_next = r[k+1] (the profile's or the path's last output), with ref_k = r[k] before
 * it, and the next tick's control continues from there. States (CiA 402 in brackets):
 * DISABLED (switch on disabled), HOLD / POSITIONING / TRACKING (operation enabled, modes of
 * operation), STOPPING (fault reaction active: quick stop on a host loss), FAULT.
 */
#include <stddef.h>

#include "hal/hal_drive.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "servo/servo_config.h"

/* Interrupt context: an action checks before it changes anything; a non-OK result refuses. */
typedef servo_err_t (*servo_action_t)(servo_isr_t *z, uint16_t bits, float target_mm);

/* A cell left out of the table is zero: refused (state), the fail-safe default. */
typedef struct {
    uint16_t allowed;      /* 0: refused with SERVO_E_STATE, nothing happens */
    int16_t next;          /* state after the event, or SERVO_STAY */
    servo_action_t action; /* NULL: none */
} servo_transition_t;

#define SERVO_STAY (-1)
#define SERVO_N_STATES 6

/* Interrupt context: amplifier off, zero command. */
static void servo_mode_amp_off(void)
{
    hal_drive_set_command(0.0f);
    hal_drive_enable(false);
}

/* Velocity of the reference the tick planned, mm/s: r[k+1] - r[k] over Ts. */
static float servo_mode_ref_velocity(const servo_isr_t *z)
{
    return (z->ref_next - z->ref_k) / z->act.ts_s;
}

/* A fresh move profile from the planned reference's position and velocity (bumpless), with the
 * present limits. Used only where the reference is a sample of the tracking path, whose reach
 * from every sample servo_derive_tracking checked against the soft limits (trk_ref_stop_reach). */
static void servo_mode_profile_from_ref(servo_isr_t *z)
{
    const float v0 = servo_mode_ref_velocity(z);
    z->ref_next = move_profile_start_prepared(&z->prof, &z->prof_prep, z->ref_next, v0);
    z->prof_lim = z->act.prof;
    z->prof_lim_new = 0;
}

/* Leaving TRACKING. On the path: a fresh profile from the path's samples two ticks on
 * (SERVO_SW_LEAVE: the path runs two ticks more, the second under the SMC instance: servo_isr_switch,
 * issue 19); the caller gives the present profile the target or the stop, which the fresh one then
 * takes (servo_mode_switch_ref). During the approach the running profile already is the reference
 * (trk_ref runs the approach on z->prof) and continues, so its stopping point stays where it was:
 * the source switches now and the law's role at the end of the next tick (SERVO_SW_ROLE). No
 * event that acts on the reference sees a switch pending: servo_isr takes no command after one
 * until it completes, and the watchdog cannot trip meanwhile (the command that began it fed it,
 * timeouts are >= 1 tick and a switch completes before the watchdog looks; a quick stop that began
 * one is in STOPPING, where it does not trip again); faults, the stall and DISABLE drop it. So
 * ref_trk is TRACKING's own here. */
static void servo_mode_leave_tracking(servo_isr_t *z)
{
    if (z->ref_trk != 0) {
        if (trk_ref_on_path(&z->tref)) {
            z->sw_pending |= SERVO_SW_LEAVE;
        } else {
            z->ref_trk = 0;
            z->sw_pending |= SERVO_SW_ROLE;
        }
    }
}

static bool servo_mode_same_limits(const move_profile_limits_t *a, const move_profile_limits_t *b)
{
    return a->v_max_mm_s == b->v_max_mm_s && a->a_max_mm_s2 == b->a_max_mm_s2 && a->ma_len == b->ma_len &&
           a->ts_s == b->ts_s;
}

/* Motion limits changed while enabled apply from the next command at rest: a restart at rest is
 * exact (the output stays on its point), while a restart from a moving output with new limits
 * could brake farther than the running profile would (and past a soft limit). */
static void servo_mode_limits_at_rest(servo_isr_t *z)
{
    /* prof_lim_new: the limits differ (noted when act or prof_lim last changed), one load. */
    if (z->prof_lim_new != 0 && z->state != SERVO_STATE_TRACKING && move_profile_done(&z->prof)) {
        z->ref_next = move_profile_start_prepared(&z->prof, &z->prof_prep, z->ref_next, 0.0f);
        z->prof_lim = z->act.prof;
        z->prof_lim_new = 0;
    }
}

void servo_mode_limits_taken(servo_isr_t *z)
{
    z->prof_lim_new = servo_mode_same_limits(&z->prof_lim, &z->act.prof) ? 0 : 1;
}

static bool servo_mode_inside(const servo_isr_t *z, float mm)
{
    return mm >= z->act.pos_min_mm && mm <= z->act.pos_max_mm;
}

static servo_err_t act_enable(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    (void)target_mm;
    if (z->enc_prev_valid == 0 || z->counts < z->act.pos_min_counts || z->counts > z->act.pos_max_counts) {
        return SERVO_E_RANGE;
    }
    /* The plant was not driven by the recorded u while disabled: both rings start afresh
     * (O(1): reads are guarded by the sample count). */
    if (z->pp_on != 0) {
        smrc_pp_reset(&z->smc_pp); /* the bound form (the other is re-initialised when bound) */
        smrc_pp_reset(&z->trk_pp);
    } else {
        smrc_arx_reset(&z->smc);
        smrc_arx_reset(&z->trk);
    }
    z->ref_k = move_profile_start_prepared(&z->prof, &z->prof_prep, z->y_mm, 0.0f);
    z->prof_lim = z->act.prof;
    z->prof_lim_new = 0;
    z->ref_prev = z->ref_k;
    z->ref_next = z->ref_k;
    z->ref_k_on_path = 0;
    z->ref_next_on_path = 0;
    z->ref_trk = 0; /* the profile, and the SMC instance (both rings were just cleared) */
    z->rec_trk = 0;
    z->sw_pending = 0;
    z->target_valid = 0;
    z->follow_count = 0;
    z->fed_tick = z->tick; /* the watchdog's silence starts now */
    z->brake_left = 0;
    servo_isr_stall_reset(z);
    band_monitor_reset(&z->band);
    z->meter_gen += SERVO_LINK_METER_GEN_ONE; /* the meter's window restarts (servo_link.c) */
    hal_drive_set_command(0.0f);
    hal_drive_enable(true);
    return SERVO_OK;
}

static servo_err_t act_disable(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    (void)target_mm;
    z->u_v = 0.0f;
    servo_mode_amp_off();
    return SERVO_OK;
}

static servo_err_t act_clear(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    (void)target_mm;
    z->faults = 0u;
    z->pending_faults = 0u;
    return SERVO_OK;
}

/* Latch the bits (and those of an interrupted fault reaction) and disable at once. */
static servo_err_t act_fault(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)target_mm;
    z->faults = (uint16_t)(z->faults | bits | z->pending_faults);
    z->pending_faults = 0u;
    z->brake_left = 0;
    z->u_v = 0.0f;
    servo_mode_amp_off();
    return SERVO_OK;
}

static servo_err_t act_hold(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    (void)target_mm;
    servo_mode_leave_tracking(z);
    move_profile_stop(&z->prof);
    return SERVO_OK;
}

/* SET_MODE 2 resumes the last MOVE_TO target: only while it lies inside the present soft limits
 * (they may have been narrowed since it was accepted). */
static servo_err_t act_position(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    (void)target_mm;
    if (z->target_valid != 0 && !servo_mode_inside(z, z->target_mm)) {
        return SERVO_E_RANGE;
    }
    servo_mode_leave_tracking(z);
    servo_mode_limits_at_rest(z);
    if (z->target_valid != 0) {
        move_profile_set_target(&z->prof, z->target_mm);
    } else {
        move_profile_stop(&z->prof);
    }
    return SERVO_OK;
}

static servo_err_t act_move(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    if (!servo_mode_inside(z, target_mm)) {
        return SERVO_E_RANGE;
    }
    servo_mode_leave_tracking(z);
    servo_mode_limits_at_rest(z);
    z->target_mm = target_mm;
    z->target_valid = 1;
    move_profile_set_target(&z->prof, target_mm);
    return SERVO_OK;
}

/* The approach continues the running profile (trk_ref_enter_moving): no restart, so it reaches no
 * farther than that profile's stopping point or the entry point, both inside the limits. Checked
 * here; set up at the end of the next tick (SERVO_SW_ENTER, servo_mode_switch_ref: the profile
 * runs one tick more, issue 19), with this configuration (servo_isr takes none while a switch is
 * pending). */
static servo_err_t act_track(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)bits;
    (void)target_mm;
    const servo_trk_req_t *q = &z->act.trk_req;
    const float frac = (float)q->frac_q8 / (float)TRK_REF_SUB; /* exact, as servo_derive makes it */
    const smrc_gains_t *law = servo_isr_trk_gains(z); /* the bound form's tracking law */
    if (q->ready == 0 || q->n != law->period_n || frac != law->period_frac) {
        return SERVO_E_STATE;
    }
    servo_mode_limits_at_rest(z);
    z->sw_pending |= SERVO_SW_ENTER;
    return SERVO_OK;
}

void servo_mode_switch_ref(servo_isr_t *z)
{
    const int32_t p = z->sw_pending;
    z->sw_pending = 0;
    if ((p & SERVO_SW_LEAVE) != 0) {
        /* The event gave the present profile its target or its stop (act_move, act_position,
         * act_hold, act_quick_stop); the fresh one from the path takes the same. */
        const float target = z->prof.target_mm;
        const bool stopping = z->prof.stopping;
        servo_mode_profile_from_ref(z);
        if (stopping) {
            move_profile_stop(&z->prof);
        } else {
            move_profile_set_target(&z->prof, target);
        }
        z->ref_trk = 0;
    }
    if ((p & SERVO_SW_ENTER) != 0) {
        const servo_trk_req_t *q = &z->act.trk_req; /* act_track's, checked */
        const trk_path_t path = {q->offset_mm, q->amp_mm, q->n, q->frac_q8};
        z->ref_next = trk_ref_enter_moving(&z->tref, &z->prof, &path);
        z->ref_next_on_path = trk_ref_on_path(&z->tref) ? 1 : 0; /* at rest on the entry point: at once */
        if (z->pp_on != 0) {
            smrc_pp_mark(&z->trk_pp);
        } else {
            smrc_arx_mark(&z->trk); /* lag N only on a period recorded on the path (servo_isr_control) */
        }
        z->ref_trk = 1;
    }
}

/* The fault reaction of CiA 402: decelerate to rest, then FAULT with the bits. */
static servo_err_t act_quick_stop(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)target_mm;
    servo_mode_leave_tracking(z);
    move_profile_stop(&z->prof);
    z->pending_faults = (uint16_t)(z->pending_faults | bits);
    z->stop_settle = 0;
    return SERVO_OK;
}

/* Feedback lost (the stall monitor): the position can no longer be controlled, so no law runs;
 * zero command with the amplifier on for brake_ticks (a velocity-mode amplifier brakes on its own
 * velocity loop; in current mode zero is a coast, as off is), then FAULT with the bits. */
static servo_err_t act_brake(servo_isr_t *z, uint16_t bits, float target_mm)
{
    (void)target_mm;
    z->pending_faults = (uint16_t)(z->pending_faults | bits);
    z->brake_left = (z->act.brake_ticks < 1) ? 1 : z->act.brake_ticks;
    z->u_v = 0.0f;
    hal_drive_set_command(0.0f);
    return SERVO_OK;
}

#define T_(next, action) {1u, (int16_t)(next), (action)}
#define STAY_ {1u, SERVO_STAY, NULL}
#define NO_ {0u, SERVO_STAY, NULL}

/* [state][event], every cell named (README "Modes"; test_servo_derive.cpp checks it cell by cell). */
static const servo_transition_t k_table[SERVO_N_STATES][SERVO_EV_COUNT] = {
    [SERVO_STATE_DISABLED] = {
        [SERVO_EV_ENABLE] = T_(SERVO_STATE_HOLD, act_enable),
        [SERVO_EV_DISABLE] = STAY_,
        [SERVO_EV_CLEAR_FAULTS] = STAY_,
        [SERVO_EV_HOLD] = NO_,
        [SERVO_EV_POSITION] = NO_,
        [SERVO_EV_TRACK] = NO_,
        [SERVO_EV_MOVE] = NO_,
        [SERVO_EV_FAULT] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_HOST_LOST] = STAY_,
        [SERVO_EV_STOPPED] = STAY_,
        [SERVO_EV_STALL] = STAY_,
    },
    [SERVO_STATE_HOLD] = {
        [SERVO_EV_ENABLE] = STAY_,
        [SERVO_EV_DISABLE] = T_(SERVO_STATE_DISABLED, act_disable),
        [SERVO_EV_CLEAR_FAULTS] = STAY_,
        [SERVO_EV_HOLD] = STAY_,
        [SERVO_EV_POSITION] = T_(SERVO_STATE_POSITIONING, act_position),
        [SERVO_EV_TRACK] = T_(SERVO_STATE_TRACKING, act_track),
        [SERVO_EV_MOVE] = T_(SERVO_STATE_POSITIONING, act_move),
        [SERVO_EV_FAULT] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_HOST_LOST] = T_(SERVO_STATE_STOPPING, act_quick_stop),
        [SERVO_EV_STOPPED] = STAY_,
        [SERVO_EV_STALL] = T_(SERVO_STATE_STOPPING, act_brake),
    },
    [SERVO_STATE_POSITIONING] = {
        [SERVO_EV_ENABLE] = STAY_,
        [SERVO_EV_DISABLE] = T_(SERVO_STATE_DISABLED, act_disable),
        [SERVO_EV_CLEAR_FAULTS] = STAY_,
        [SERVO_EV_HOLD] = T_(SERVO_STATE_HOLD, act_hold),
        [SERVO_EV_POSITION] = STAY_,
        [SERVO_EV_TRACK] = T_(SERVO_STATE_TRACKING, act_track),
        [SERVO_EV_MOVE] = T_(SERVO_STATE_POSITIONING, act_move),
        [SERVO_EV_FAULT] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_HOST_LOST] = T_(SERVO_STATE_STOPPING, act_quick_stop),
        [SERVO_EV_STOPPED] = STAY_,
        [SERVO_EV_STALL] = T_(SERVO_STATE_STOPPING, act_brake),
    },
    [SERVO_STATE_TRACKING] = {
        [SERVO_EV_ENABLE] = STAY_,
        [SERVO_EV_DISABLE] = T_(SERVO_STATE_DISABLED, act_disable),
        [SERVO_EV_CLEAR_FAULTS] = STAY_,
        [SERVO_EV_HOLD] = T_(SERVO_STATE_HOLD, act_hold),
        [SERVO_EV_POSITION] = T_(SERVO_STATE_POSITIONING, act_position),
        [SERVO_EV_TRACK] = STAY_,
        [SERVO_EV_MOVE] = T_(SERVO_STATE_POSITIONING, act_move),
        [SERVO_EV_FAULT] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_HOST_LOST] = T_(SERVO_STATE_STOPPING, act_quick_stop),
        [SERVO_EV_STOPPED] = STAY_,
        [SERVO_EV_STALL] = T_(SERVO_STATE_STOPPING, act_brake),
    },
    /* STOPPING: the reaction ends in FAULT whatever the host sends; DISABLE only ends it sooner */
    [SERVO_STATE_STOPPING] = {
        [SERVO_EV_ENABLE] = NO_,
        [SERVO_EV_DISABLE] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_CLEAR_FAULTS] = NO_,
        [SERVO_EV_HOLD] = NO_,
        [SERVO_EV_POSITION] = NO_,
        [SERVO_EV_TRACK] = NO_,
        [SERVO_EV_MOVE] = NO_,
        [SERVO_EV_FAULT] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_HOST_LOST] = STAY_,
        [SERVO_EV_STOPPED] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_STALL] = T_(SERVO_STATE_STOPPING, act_brake),
    },
    [SERVO_STATE_FAULT] = {
        [SERVO_EV_ENABLE] = NO_,
        [SERVO_EV_DISABLE] = STAY_,
        [SERVO_EV_CLEAR_FAULTS] = T_(SERVO_STATE_DISABLED, act_clear),
        [SERVO_EV_HOLD] = NO_,
        [SERVO_EV_POSITION] = NO_,
        [SERVO_EV_TRACK] = NO_,
        [SERVO_EV_MOVE] = NO_,
        [SERVO_EV_FAULT] = T_(SERVO_STATE_FAULT, act_fault),
        [SERVO_EV_HOST_LOST] = STAY_,
        [SERVO_EV_STOPPED] = STAY_,
        [SERVO_EV_STALL] = STAY_,
    },
};

servo_state_t servo_mode_next(servo_state_t st, servo_event_t ev)
{
    if ((uint32_t)st >= (uint32_t)SERVO_N_STATES || (uint32_t)ev >= (uint32_t)SERVO_EV_COUNT) {
        return st;
    }
    const servo_transition_t *t = &k_table[st][ev];
    return (t->allowed == 0u || t->next == SERVO_STAY) ? st : (servo_state_t)t->next;
}

/* Out of line: the table's action is the indirect call the call-graph checks resolve by this
 * name (SERVO_NOINLINE). */
SERVO_NOINLINE servo_err_t servo_mode_event(servo_isr_t *z, servo_event_t ev, uint16_t fault_bits,
                                            float target_mm)
{
    if ((uint32_t)ev >= (uint32_t)SERVO_EV_COUNT) {
        return SERVO_E_UNKNOWN;
    }
    const servo_transition_t *t = &k_table[z->state][ev];
    if (t->allowed == 0u) {
        return SERVO_E_STATE;
    }
    const int16_t next = t->next; /* read before the action: one look at the entry */
    if (t->action != NULL) {
        const servo_err_t err = t->action(z, fault_bits, target_mm);
        if (err != SERVO_OK) {
            return err;
        }
    }
    /* Every accepted event ends a running excitation (a mode command, DISABLE, ESTOP, a fault, the
     * host lost, a stall): it runs only on an undisturbed HOLD. A refused one changes nothing. */
    if (z->ex.state == (int32_t)EXCITE_RUNNING) {
        excite_abort(&z->ex); /* its own test, inline: the call only when one runs */
    }
    if (next != SERVO_STAY) {
        z->state = (servo_state_t)next;
    }
    return SERVO_OK;
}
