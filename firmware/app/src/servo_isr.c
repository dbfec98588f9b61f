/* SPDX-License-Identifier: MIT */
/*
 * The control interrupt: configuration swap (the safe point), sense, watchdog, commands,
 * reference, law, clamp, command, record, monitors, status. Interrupt context throughout (except
 * servo_isr_init, at boot before the timer starts). It owns its state (servo_isr.h) and both laws'
 * rings; the background reaches it only through servo_link.h.
 */
#include <math.h>
#include <stdbool.h>

#include "hal/hal_board.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_timer.h"
#include "servo/app/can_codec.h"
#include "servo/app/servo_fault.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
#include "servo/app/wire.h"
#include "servo/fmath.h"
#include "servo/servo_config.h"

/* Period N up to SERVO_N_MAX and the extra samples a filtered period read needs beyond it. */
#define SERVO_TRK_FLOATS (SMRC_ARX_HIST_FLOATS(SERVO_N_MAX) + (2 * SMRC_PERIOD_EXTRA_MAX))
#define SERVO_SMC_FLOATS SMRC_ARX_HIST_FLOATS(1)
#define SERVO_STOP_SETTLE_TICKS 10 /* ticks at rest before a quick stop ends */

static void servo_isr_fault(servo_isr_t *z, uint16_t bits);

static float g_trk_store[SERVO_TRK_FLOATS];
static float g_smc_store[SERVO_SMC_FLOATS];
static servo_isr_t g_isr;
/* The capture recorder (issue 18): its state, owned by the interrupt while it runs (its store is
 * servo_isr_init's); the background reaches it through servo_isr_recorder (recorder.h's request
 * handshake). */
static recorder_t g_rec;
static const servo_isr_t k_isr_zero;

/* The form bound (pp_on) and the tick state its tracking instance keeps (trk_tick). */
static void servo_isr_set_form(servo_isr_t *z, int32_t use_pp)
{
    z->pp_on = (use_pp != 0) ? 1 : 0;
    z->trk_tick = (use_pp != 0) ? &z->trk_pp.tick : &z->trk.tick;
}

/* The form of the configuration in act (use_pp) bound to the rings: each role's ring is shared
 * by its smrc_arx and smrc_pp instance, and only one form computes and records. A form change
 * re-initialises the laws that take the rings (history cleared). The form follows model_na/nb,
 * a1..b4, law_form, sliding_pole_hz and the rate, all DISABLED_ONLY parameters (and RESTORE only
 * while disabled), so it changes only while disabled, where ENABLE clears the rings anyway; the
 * init is bounded (the period read's kernel, O(taps)). */
static void servo_isr_bind_form(servo_isr_t *z)
{
    uint16_t bad = 0u;
    if (z->act.use_pp != 0) {
        if (smrc_pp_init(&z->smc_pp, &z->act.smc_pp, g_smc_store, SERVO_SMC_FLOATS) != SERVO_OK ||
            smrc_pp_init(&z->trk_pp, &z->act.trk_pp, g_trk_store, SERVO_TRK_FLOATS) != SERVO_OK) {
            bad = SERVO_FAULT_PARAM_CRC; /* not for a configuration servo_derive made */
        }
    } else if (smrc_arx_init(&z->smc, &z->act.smc, g_smc_store, SERVO_SMC_FLOATS) != SERVO_OK ||
               smrc_arx_init(&z->trk, &z->act.trk, g_trk_store, SERVO_TRK_FLOATS) != SERVO_OK) {
        bad = SERVO_FAULT_PARAM_CRC;
    } else {
        /* law (18) bound */
    }
    servo_isr_set_form(z, z->act.use_pp);
    if (bad != 0u) {
        servo_isr_fault(z, bad);
    }
}

/* The gains of the last swap into both laws (O(1): a new N only restarts the ring's count).
 * While TRACKING, and while the tracking instance still runs for a pending leave of the path, the
 * tracking law keeps its period and its read (N, fraction, Q filter, interpolation: the
 * background never changes them then). */
static void servo_isr_apply_laws(servo_isr_t *z)
{
    int32_t deferred = 0;
    const bool trk_busy = z->state == SERVO_STATE_TRACKING || z->rec_trk != 0;
    if (z->pp_on != ((z->act.use_pp != 0) ? 1 : 0)) {
        servo_isr_bind_form(z); /* configures both laws of the new form */
    } else if (z->pp_on != 0) {
        smrc_pp_config_t trk_pp = z->act.trk_pp;
        if (trk_busy && smrc_gains_same_period(&trk_pp.gains, &z->trk_pp.cfg.gains) == 0) {
            smrc_gains_copy_period(&trk_pp.gains, &z->trk_pp.cfg.gains);
            deferred = 1;
        }
        (void)smrc_pp_configure(&z->smc_pp, &z->act.smc_pp);
        (void)smrc_pp_configure(&z->trk_pp, &trk_pp);
    } else {
        smrc_arx_config_t trk = z->act.trk;
        if (trk_busy && smrc_gains_same_period(&trk.gains, &z->trk.cfg.gains) == 0) {
            smrc_gains_copy_period(&trk.gains, &z->trk.cfg.gains);
            deferred = 1;
        }
        (void)smrc_arx_configure(&z->smc, &z->act.smc);
        (void)smrc_arx_configure(&z->trk, &trk);
    }
    z->laws_need_cfg = deferred;
}

/* The tracking gains of configuration act's form (published for servo_get_active_gains). */
static const smrc_gains_t *servo_isr_act_trk_gains(const servo_rt_t *act)
{
    return (act->use_pp != 0) ? &act->trk_pp.gains : &act->trk.gains;
}

/* What the tick derives from a configuration, derived once when one is taken (the swap; boot)
 * instead of every tick: the motion limits' change (servo_mode_limits_taken), the band (chosen
 * again at the next control tick: band_key), the stall threshold (off: +Inf, which no travel
 * exceeds, as no travel trips a stall_travel_mm that is not > 0) and the heartbeat flags it
 * decides alone (servo_isr_flags). */
static void servo_isr_config_taken(servo_isr_t *z)
{
    servo_mode_limits_taken(z);
    z->band_key = -1;
    z->meter_win = (uint32_t)z->act.meter_window << 1; /* >= 1 (servo_derive), < 2^31 */
    z->stall_thr_mm = (z->act.stall_travel_mm > 0.0f) ? z->act.stall_travel_mm : INFINITY;
    z->flags_cfg = (z->act.trk_req.ready != 0) ? (uint32_t)SERVO_FLAG_TRK_READY : 0u;
    z->flags_cfg_on = (z->act.host_timeout_ticks > 0) ? (uint32_t)SERVO_FLAG_WATCHDOG : 0u;
}

/* The safe point: a new configuration is taken whole at the start of a tick; its gains are
 * published then (only then: a tick without a swap writes nothing). */
static void servo_isr_swap(servo_isr_t *z, bool handover)
{
    if (handover && servo_link_config_take(&z->act, &z->prof_prep)) {
        servo_link_gains_publish(servo_isr_act_trk_gains(&z->act));
        servo_isr_config_taken(z);
        z->band.m = (z->act.band_m < 1) ? 1 : z->act.band_m;
        z->laws_need_cfg = 1; /* a new meter window travels with the samples (meter_win) */
    }
    if (z->laws_need_cfg != 0) {
        servo_isr_apply_laws(z);
    }
}

static void servo_isr_fault(servo_isr_t *z, uint16_t bits)
{
    (void)servo_mode_event(z, SERVO_EV_FAULT, bits, 0.0f);
}

/* Overrun, encoder (status and credible step), amplifier (the emergency stop: servo_isr_commands). */
static void servo_isr_sense(servo_isr_t *z)
{
    if (hal_timer_take_overrun()) {
        servo_isr_fault(z, SERVO_FAULT_OVERRUN);
    }
    int32_t counts = 0;
    if (hal_encoder_read(&counts) != HAL_ENCODER_OK) {
        z->enc_prev_valid = 0;
        servo_isr_fault(z, SERVO_FAULT_ENCODER);
    } else {
        if (z->enc_prev_valid != 0) {
            /* Unsigned difference: defined on wrap, then read as the signed step. */
            const uint32_t du = (uint32_t)counts - (uint32_t)z->counts;
            const int32_t step = (du > 0x7FFFFFFFu) ? -(int32_t)(~du) - 1 : (int32_t)du;
            if (step > z->act.enc_jump_counts || step < -z->act.enc_jump_counts) {
                servo_isr_fault(z, SERVO_FAULT_ENCODER);
            }
        } else {
            z->enc_prev_valid = 1; /* (written only when it changes: the usual tick stores none) */
        }
        z->counts = counts;
        /* Exact to one count: params keep |counts| inside the limits below 2^24. */
        z->y_mm = (float)counts * z->act.mm_per_count;
    }
    if (hal_drive_fault()) {
        servo_isr_fault(z, SERVO_FAULT_AMPLIFIER);
    }
}

/* Host silence while enabled starts the fault reaction (the table ignores it elsewhere). The
 * silence is the ticks since the last feed, tick - fed_tick in unsigned arithmetic (exact below
 * 2^32 ticks; host_timeout_ticks < 2^31 trips long before, and a timeout switched on later comes
 * with a parameter write, a host frame that feeds). */
static void servo_isr_watchdog(servo_isr_t *z)
{
    const uint32_t feed = servo_link_feed_seq();
    if (feed != z->feed_seen) {
        z->feed_seen = feed;
        z->fed_tick = z->tick;
    }
    const int32_t timeout = z->act.host_timeout_ticks;
    if (timeout > 0 && (z->tick - z->fed_tick) > (uint32_t)timeout && z->state != SERVO_STATE_STOPPING) {
        (void)servo_mode_event(z, SERVO_EV_HOST_LOST, SERVO_FAULT_HOST_LOST, 0.0f);
    }
}

/* EXCITE (issue 18): a dither on the HOLD loop, started only in HOLD with the move profile at
 * rest (the reference the run's window is centred on stays put) and an amplitude the clamp lets
 * through. The message carries amp_v (value), bits (arg) and bit_ticks (arg2); window_mm,
 * fe_max_mm and sat_ticks_max are the configuration's (act.excite: EXCITE_CFG's values, handed
 * over before this command: servo_bg_to_isr waits for them). Not a mode event: HOLD stays. A run
 * already running refuses it (SERVO_E_STATE, excite_start). Interrupt context. */
static servo_err_t servo_isr_excite_start(servo_isr_t *z, const mailbox_msg_t *m)
{
    if (z->state != SERVO_STATE_HOLD || !move_profile_done(&z->prof) || z->ref_k != z->ref_next) {
        return SERVO_E_STATE;
    }
    if (!(m->value > 0.0f && m->value <= z->act.cmd_limit_v)) {
        return SERVO_E_RANGE;
    }
    excite_cfg_t cfg = z->act.excite;
    cfg.amp_v = m->value;
    cfg.bits = (int32_t)m->arg;
    cfg.bit_ticks = (int32_t)m->arg2;
    const servo_err_t err = excite_start(&z->ex, &cfg, z->ref_k); /* excite_check's bounds */
    if (err == SERVO_OK) {
        z->ex_sat = 0;
    }
    return err;
}

/* One queued command through the state machine (the interrupt's state is authoritative). */
static servo_err_t servo_isr_command(servo_isr_t *z, const mailbox_msg_t *m)
{
    switch (m->op) {
    case CAN_CMD_ENABLE:
        return servo_mode_event(z, SERVO_EV_ENABLE, 0u, 0.0f);
    case CAN_CMD_DISABLE:
        return servo_mode_event(z, SERVO_EV_DISABLE, 0u, 0.0f);
    case CAN_CMD_CLEAR_FAULTS:
        return servo_mode_event(z, SERVO_EV_CLEAR_FAULTS, 0u, 0.0f);
    case CAN_CMD_SET_MODE:
        if (m->arg == (uint16_t)SERVO_STATE_HOLD) {
            return servo_mode_event(z, SERVO_EV_HOLD, 0u, 0.0f);
        }
        if (m->arg == (uint16_t)SERVO_STATE_POSITIONING) {
            return servo_mode_event(z, SERVO_EV_POSITION, 0u, 0.0f);
        }
        return (m->arg == (uint16_t)SERVO_STATE_TRACKING) ? servo_mode_event(z, SERVO_EV_TRACK, 0u, 0.0f)
                                                          : SERVO_E_RANGE;
    case CAN_CMD_MOVE_TO:
        return servo_mode_event(z, SERVO_EV_MOVE, 0u, m->value);
    case CAN_CMD_EXCITE:
        return servo_isr_excite_start(z, m);
    default:
        return SERVO_E_UNKNOWN;
    }
}

/* The commands waiting at this point (fewer than MAILBOX_DEPTH), each read in its slot and
 * answered there (the background reads the answers back), none after one that leaves a switch
 * pending (TRACK; leaving the path: the next one waits for the next tick, after the switch
 * completes, so no event sees one pending); then the DISABLE and ESTOP requests, last, so that no
 * command handed over before them undoes them in this tick (the background refuses the ones it
 * still holds and hands none over until these are taken). */
static void servo_isr_commands(servo_isr_t *z)
{
    const int32_t n = servo_link_cmd_count(); /* < MAILBOX_DEPTH (none is posted during a tick) */
    for (int32_t i = 0; i < n && z->sw_pending == 0; ++i) {
        mailbox_msg_t *m = servo_link_cmd_oldest(); /* read in its slot, answered there */
        const servo_err_t result = servo_isr_command(z, m);
        if (result == SERVO_OK) {
            z->fed_tick = z->tick; /* an accepted command feeds the watchdog; a refused one does not */
        }
        servo_link_cmd_answer(m, result);
    }
    if (servo_link_disable_take()) {
        if (servo_mode_event(z, SERVO_EV_DISABLE, 0u, 0.0f) == SERVO_OK) {
            z->fed_tick = z->tick; /* accepted, as the DISABLE command was */
        }
    }
    if (servo_link_estop_take()) {
        servo_isr_fault(z, SERVO_FAULT_ESTOP);
    }
    if (z->sw_pending != 0 && servo_link_cmd_waiting()) {
        z->post_seen -= 1u; /* commands held back: the next tick looks again (!= any count) */
    }
}

/* fmath_clamp's result (NaN -> lo), inline: the command's clamp, every tick. Interrupt context. */
static inline float servo_isr_clamp(float x, float lo, float hi)
{
    if (!(x >= lo)) {
        return lo;
    }
    return (x > hi) ? hi : x;
}

/* A tick of a running excitation (HOLD's law ran: tracking is off while one runs, since every
 * accepted mode event aborts it): the dither added to the law's request before the clamp, the
 * following error the HOLD loop's e = y - r, and the saturation whether the previous excited
 * tick's command was clamped. An end (window, following, saturation, done) gives 0 from this tick
 * on and leaves the drive in HOLD: none is a fault. Kept out of line: the idle tick only tests
 * ex.state (servo_isr_cmd). Interrupt context. */
static float servo_isr_excite_tick(servo_isr_t *z, float u_req)
{
    const float lim = z->act.cmd_limit_v;
    const float want = u_req + excite_step(&z->ex, z->y_mm, z->y_mm - z->ref_k, z->ex_sat);
    const float u = servo_isr_clamp(want, -lim, lim);
    z->ex_sat = (u != want) ? 1 : 0;
    return u;
}

/* The command of this tick from the law's request: clamped, and excited while a run runs (one
 * predictable branch when none does). Interrupt context. */
static inline float servo_isr_cmd(servo_isr_t *z, float u_req)
{
    if (z->ex.state != (int32_t)EXCITE_RUNNING) {
        return servo_isr_clamp(u_req, -z->act.cmd_limit_v, z->act.cmd_limit_v);
    }
    return servo_isr_excite_tick(z, u_req);
}

/* Band monitor, disturbance meter and following error of the law that ran (its tick): its s and
 * the following error e = y - r of this tick (as stored in s_mm and e_mm). */
static void servo_isr_monitors(servo_isr_t *z, const smrc_tick_t *tick, uint16_t law_id, float s,
                               float e)
{
    /* The band follows the law, its lag and the configuration: chosen only when one of them
     * changed (band_key: lag and law in one word, -1 after a swap or at boot), the same value as
     * choosing it every tick. Lags are 1 to SERVO_N_MAX: the key is exact and never -1. */
    const int32_t key = (tick->lag * 2) + (int32_t)law_id;
    if (key != z->band_key) {
        if (law_id != z->law_id || tick->lag != z->lag) {
            band_monitor_reset(&z->band);
            z->meter_gen += SERVO_LINK_METER_GEN_ONE; /* the meter's window restarts */
        }
        z->law_id = law_id;
        z->lag = tick->lag;
        z->band_mm = (law_id != 0u && tick->lag > 1) ? z->act.band_trk_mm : z->act.band_smc_mm;
        z->band_key = key;
    }
    if (fabsf(s) <= z->band_mm) {
        z->band.over = 0; /* band_monitor_update's inside case, inline (the usual one) */
        z->band.flag = false;
    } else {
        (void)band_monitor_update(&z->band, fabsf(s), z->band_mm);
    }
    /* The meter's sample: its bookkeeping is the background's (servo_link.c folds the samples
     * before it computes a status, so the status's meter fields are as of the last tick). */
    servo_link_meter_push(tick->d_meas, (uint32_t)tick->d_meas_lag | z->meter_gen, z->meter_win | law_id);
    if (fabsf(e) > z->act.follow_max_mm) {
        z->follow_count += 1;
        if (z->follow_count > z->act.follow_ticks) {
            servo_isr_fault(z, SERVO_FAULT_FOLLOWING);
        }
    } else {
        z->follow_count = 0;
    }
}

void servo_isr_stall_reset(servo_isr_t *z)
{
    z->stall_counts = z->counts;
    z->stall_ref_mm = z->ref_k;
}

/* Stall monitor (feedback lost with the encoder's status OK). A healthy axis follows its
 * reference, so while the reference moves its count changes: between two changes the reference
 * can move about a count plus the change of the following error. When the reference has moved more
 * than stall_travel_mm (>= 4 counts; default 0.5 mm, half a tick at 100 mm/s and 100 Hz) since the
 * count last changed, the count is frozen (or the axis blocked): the motion the law demands is not
 * seen. At the default, a freeze at top speed trips in its first tick. A reference at rest never trips it (a hold against static
 * friction), nor a slow move (its count changes every count of travel). Returns true when tripped
 * (the zero-command stop has started: SERVO_EV_STALL). */
static bool servo_isr_stall(servo_isr_t *z)
{
    if (z->counts != z->stall_counts) {
        z->stall_counts = z->counts;
        z->stall_ref_mm = z->ref_k;
        return false;
    }
    if (fabsf(z->ref_k - z->stall_ref_mm) > z->stall_thr_mm) { /* stall_travel_mm, +Inf when off */
        (void)servo_mode_event(z, SERVO_EV_STALL, SERVO_FAULT_STALL, 0.0f);
        return true;
    }
    return false;
}

/* The feedback-loss stop: zero command, no law, until it ends in FAULT. */
static void servo_isr_brake(servo_isr_t *z)
{
    z->u_v = 0.0f;
    hal_drive_set_command(0.0f);
    z->brake_left -= 1;
    if (z->brake_left <= 0) {
        (void)servo_mode_event(z, SERVO_EV_STOPPED, 0u, 0.0f);
    }
}

/*
 * Reference, law, clamp, command, record, monitors (servo_isr_control, below).
 *
 * The two instances of the form bound (law (18)'s, or smrc_pp's) share the work of recording
 * (issue 19): only the one that runs records its ring, and the other, before it runs next (at the
 * end of the tick that completes the switch of the role: servo_isr_switch), is seeded from the
 * ring of the one that ran with all its step can read of the history then, as if it had recorded
 * every tick: the samples of delays 1 and 2 and r[k-1] (smrc_pp: its last sample and the short
 * history of e, d_1 y, d_1 u). The first step of an instance after the hand-over is at lag 1: the
 * SMC instance has N = 1, and the tracking instance is marked by the seed (its seeded samples
 * come from another regime: lag N engages only on a full ring recorded after it, as act_track's
 * mark gave before). Its tick state starts clear (no d measured on the first step), as the ticks
 * it only recorded left it. Both rings are cleared at ENABLE and recorded the same samples since,
 * so the source holds two samples exactly when the seeded ring would have (a tracking ring
 * restarted by a new N just before TRACK now gets the real samples instead of the
 * rest-before-start rule). smrc_arx_seed and smrc_pp_seed do it (O(1)). Interrupt context.
 */
static void servo_isr_control(servo_isr_t *z)
{
    if (z->brake_left > 0) {
        servo_isr_brake(z);
        return;
    }
    if (z->counts < z->act.trip_min_counts || z->counts > z->act.trip_max_counts) {
        servo_isr_fault(z, SERVO_FAULT_SOFT_LIMIT);
        return;
    }
    if (servo_isr_stall(z)) {
        servo_isr_brake(z);
        return;
    }
    const int32_t tracking = z->rec_trk; /* the law's role (servo_isr_switch) */
    if (z->ref_trk != 0) {
        z->ref_next = trk_ref_step(&z->tref);
        z->ref_next_on_path = trk_ref_on_path(&z->tref) ? 1 : 0;
    } else {
        z->ref_next = move_profile_step(&z->prof);
        z->ref_next_on_path = 0;
    }
    float y = z->y_mm;
#ifdef SERVO_APP_FAULT_INJECTION
    if (z->inject_nan != 0) { /* set only by servo_inject_nan_once (test builds) */
        z->inject_nan = 0;
        y = wire_bits_f32(0x7FC00000u); /* quiet NaN */
    }
#endif
    /* The form bound to the rings (pp_on, set only at a configuration swap) decides once which
     * law computes, records and marks; the role (tracking) which instance of it computes. */
    float u_req = 0.0f;
    const smrc_tick_t *tick = NULL; /* the tick of the law that runs */
    if (z->pp_on != 0) {
        smrc_pp_t *law = (tracking != 0) ? &z->trk_pp : &z->smc_pp;
        if (smrc_pp_compute(law, y, z->ref_k, z->ref_next, &u_req) != SERVO_OK) {
            servo_isr_fault(z, SERVO_FAULT_NOT_FINITE);
            return;
        }
        tick = &law->tick;
        const float u = servo_isr_cmd(z, u_req);
        hal_drive_set_command(u);
        z->u_v = u;
        /* The applied (clamped) u: no wind-up of the period memory. The running instance only,
         * as law (18)'s: the other is seeded when its role begins (servo_isr_switch). */
        smrc_pp_record(law, z->y_mm, z->ref_k, u);
        if (tracking != 0 && z->ref_k_on_path == 0) {
            smrc_pp_mark(&z->trk_pp); /* the repetitive law engages only on a full period on the path */
        }
    } else {
        smrc_arx_t *law = (tracking != 0) ? &z->trk : &z->smc; /* seeded when its role began */
        if (smrc_arx_compute(law, y, z->ref_k, z->ref_next, &u_req) != SERVO_OK) {
            servo_isr_fault(z, SERVO_FAULT_NOT_FINITE);
            return;
        }
        tick = &law->tick;
        const float u = servo_isr_cmd(z, u_req);
        hal_drive_set_command(u);
        z->u_v = u;
        /* The applied (clamped) u: no wind-up of the period memory. The running instance only:
         * the other is seeded when its role begins (servo_isr_switch). */
        smrc_arx_record_inline(law, z->y_mm, z->ref_k, u); /* no call: every tick */
        if (tracking != 0 && z->ref_k_on_path == 0) {
            /* The repetitive law engages only on a full period recorded on the path. */
            smrc_arx_mark(&z->trk);
        }
    }
    const float e = z->y_mm - z->ref_k;
    const float s = tick->s;
    z->e_mm = e;
    z->s_mm = s;
    servo_isr_monitors(z, tick, (uint16_t)tracking, s, e);
    if (z->state == SERVO_STATE_STOPPING && z->ref_trk == 0 && move_profile_done(&z->prof)) {
        /* Reference at rest: hold a moment for the axis to settle, then end the reaction. */
        z->stop_settle += 1;
        if (z->stop_settle > SERVO_STOP_SETTLE_TICKS) {
            (void)servo_mode_event(z, SERVO_EV_STOPPED, 0u, 0.0f);
        }
    }
}

/* Heartbeat flags the interrupt knows (the status's, and each kept record's while a capture runs:
 * the enabled states' flags under one test, the profile's rest flag before the full test of its
 * rest, which it implies). */
static SERVO_ALWAYS_INLINE uint16_t servo_isr_flags(const servo_isr_t *z)
{
    uint32_t f = z->flags_cfg; /* TRK_READY: the configuration's (servo_isr_config_taken) */
    const servo_state_t st = z->state;
    if (servo_mode_enabled(st)) {
        f |= z->flags_cfg_on; /* WATCHDOG: a host timeout is configured */
        if (z->band.flag) {
            f |= SERVO_FLAG_BAND;
        }
        if (st == SERVO_STATE_TRACKING) {
            /* The tracking instance's lag as of its last step: only while it runs (not while a
             * TRACK's switch is pending, when its tick state is the last tracking's). */
            if (z->rec_trk != 0 && z->trk_tick->lag > 1) {
                f |= SERVO_FLAG_SMRC;
            }
        } else if ((st == SERVO_STATE_HOLD || st == SERVO_STATE_POSITIONING) && z->ref_trk == 0 &&
                   z->ref_k == z->ref_next && (z->prof.rest || move_profile_done(&z->prof))) {
            /* Done when the published r[k] rests on the target too, not only the planned r[k+1]. */
            f |= SERVO_FLAG_MOVE_DONE;
        } else {
            /* STOPPING, or moving */
        }
    }
    if (servo_link_meter_has_result()) { /* the status's own: servo_link_meter_status */
        f |= SERVO_FLAG_METER;
    }
    return (uint16_t)f;
}

/* This tick's record for the capture recorder, into *x (its slot, or a record a request takes). */
static SERVO_ALWAYS_INLINE void servo_isr_record(const servo_isr_t *z, recorder_record_t *x)
{
    x->pos_counts = z->counts;
    x->ref_mm = z->ref_k;
    x->err_mm = z->e_mm;
    x->cmd_v = z->u_v;
    x->s_mm = z->s_mm;
    x->status = recorder_status((uint16_t)z->state, servo_isr_flags(z),
                                (uint16_t)(z->faults | z->pending_faults));
}

/* A request of the background (rare: an arm or a stop), taken with a record of its own. Out of
 * line: the tick's own record (inline, every kept tick) keeps the interrupt's registers. */
static SERVO_NOINLINE void servo_isr_record_take(const servo_isr_t *z)
{
    recorder_record_t x;
    servo_isr_record(z, &x);
    recorder_isr_take(&g_rec, &x);
}

/*
 * The status, computed from the interrupt's state (issue 19: not every tick in the interrupt, which
 * no longer writes it at all). The background asks for it (servo_link_status_read ->
 * servo_isr_status_copy) and gets the state as it stands after the interrupt's last completed
 * tick: what the interrupt used to publish at the end of that tick, field for field, so no reader
 * sees a value older than the last tick (staleness 0 ticks). A fault, a state change, ref_rest and
 * on_path are therefore seen by the first read after the tick they happen in, exactly as before;
 * servo_cfg's admission of a limit change decides on ref_rest / on_path as of the last tick (as
 * before: the configuration it posts is taken at the start of a later tick, before that tick's
 * commands can move the reference).
 */
static void servo_isr_status_fill(const servo_isr_t *z, servo_status_t *s)
{
    s->tick = z->tick;
    s->state = (uint16_t)z->state;
    s->faults = z->faults;
    s->flags = servo_isr_flags(z);
    s->pos_mm = z->y_mm;
    s->ref_mm = z->ref_k;
    s->err_mm = z->e_mm;
    s->s_mm = z->s_mm;
    s->cmd_v = z->u_v;
    s->band_mm = z->band_mm;
    s->lag = z->lag;
    s->law = z->law_id;
    s->trk_history = (z->pp_on != 0) ? smrc_pp_history(&z->trk_pp) : smrc_arx_history(&z->trk);
    s->trk_n = servo_isr_trk_gains(z)->period_n;
    /* meter_*: the background's meter (servo_link_meter_status, after this copy) */
    s->band_events = z->band.events;
    const bool profile_state = z->state == SERVO_STATE_HOLD || z->state == SERVO_STATE_POSITIONING ||
                               z->state == SERVO_STATE_STOPPING;
    /* A pending switch (one tick, two for a leave of the path) shows neither: the reference is
     * still the other source's. */
    const bool rest = profile_state && z->ref_trk == 0 && z->brake_left == 0 && move_profile_done(&z->prof) &&
                      z->ref_k == z->ref_next;
    const bool on_path = z->state == SERVO_STATE_TRACKING && z->ref_trk != 0 && trk_ref_on_path(&z->tref);
    s->ref_rest = rest ? 1u : 0u;
    s->on_path = on_path ? 1u : 0u;
    s->excite_state = (uint16_t)z->ex.state;
}

uint32_t servo_isr_tick(void)
{
    const volatile uint32_t *t = &g_isr.tick;
    return *t;
}

/* The interrupt can preempt the copy: it increments tick first thing, so an unchanged tick
 * around the copy means no tick ran in between (one core; the interrupt runs to completion). */
bool servo_isr_status_copy(servo_status_t *out)
{
    const uint32_t t0 = servo_isr_tick();
    hal_board_barrier();
    servo_isr_status_fill(&g_isr, out);
    hal_board_barrier();
    return servo_isr_tick() == t0;
}


/*
 * The end of a pending switch (issue 19): the reference's part (servo_mode_switch_ref), then the
 * law's role follows the reference's source; a leave of the path in two ticks, the law first (the
 * SMC instance takes the path's next tick, the leave stays pending), then the profile's start
 * (the path's samples of that tick). The instance of the new role (either form) is seeded from
 * the ring the other recorded this tick (see servo_isr_control): its delays 1 and 2 are what its
 * first step reads next tick, as a seed at the start of that step would give. The band and the
 * meter's window are chosen for that step here, as servo_isr_monitors would choose them then: a
 * seeded or marked instance's first step is at lag 1, so its key is 2 + role (a wrong guess would
 * only be chosen again there). After a fault, DISABLE or the feedback-loss stop no law runs until
 * ENABLE, which starts both rings, the profile and the SMC role afresh: the switch is dropped.
 * Interrupt context, O(1); on the tick after a TRACK or a leave of the approach, and the two after
 * a leave of the path.
 */
static void servo_isr_switch(servo_isr_t *z)
{
    if (!servo_mode_enabled(z->state) || z->brake_left > 0) {
        z->sw_pending = 0;
        return;
    }
    int32_t role = 0;
    if ((z->sw_pending & SERVO_SW_LEAVE) == 0 || z->rec_trk == 0) {
        servo_mode_switch_ref(z);
        role = z->ref_trk;
    }
    if (role != z->rec_trk) {
        if (z->pp_on != 0) {
            if (role != 0) {
                smrc_pp_seed(&z->trk_pp, &z->smc_pp);
            } else {
                smrc_pp_seed(&z->smc_pp, &z->trk_pp);
            }
        } else if (role != 0) {
            smrc_arx_seed(&z->trk, &z->smc);
        } else {
            smrc_arx_seed(&z->smc, &z->trk);
        }
        z->rec_trk = role;
        band_monitor_reset(&z->band);
        z->meter_gen += SERVO_LINK_METER_GEN_ONE; /* the meter's window restarts */
        z->law_id = (uint16_t)role;
        z->lag = 1;
        z->band_mm = z->act.band_smc_mm;
        z->band_key = 2 + role;
    }
}

/* Out of line (SERVO_NOINLINE): the entry the instruction counts and the call-graph checks start
 * from, whatever the board's interrupt handler and the link inline. */
SERVO_NOINLINE void servo_isr(void)
{
    servo_isr_t *z = &g_isr;
    z->tick += 1u;
    /* Any hand-over since the last tick (configuration, command, ESTOP, DISABLE)? Only then do the
     * swap and the commands look at them. One core: the background does not run during the tick,
     * so the count read here holds for the whole tick, and each tick takes all it finds. */
    const uint32_t posted = servo_link_post_seq();
    const bool handover = posted != z->post_seen;
    /* A switch completes this tick: no configuration is taken before it (the next tick looks
     * again; the commands are taken after it, at this tick's end). */
    const bool take = handover && z->sw_pending == 0;
    if (take) {
        z->post_seen = posted;
    }
    servo_isr_swap(z, take);
    servo_isr_sense(z);
    const bool on = servo_mode_enabled(z->state);
    if (on) {
        z->ref_prev = z->ref_k; /* r[k] is what the last tick planned as r[k+1] */
        z->ref_k = z->ref_next;
        z->ref_k_on_path = z->ref_next_on_path;
    }
    /* The law runs in a tick that began enabled (the sense's faults end it first); its command
     * goes out before anything else of the tick. Then the watchdog and the commands (issue 19):
     * a mode change, and any action on the reference, takes effect from the next tick's control
     * on (servo_mode.c: the actions start from the reference this tick planned, ref_next), so the
     * tick that takes a command does not also carry the new mode's first step. ENABLE (from a
     * disabled tick: zero command) switches the amplifier on with a zero command; DISABLE and
     * ESTOP, taken last, switch it off before the tick ends. */
    if (on) {
        servo_isr_control(z);
    } else {
        z->u_v = 0.0f;
        hal_drive_set_command(0.0f);
    }
    if (z->sw_pending != 0) {
        servo_isr_switch(z); /* the last tick's TRACK or leave: before any event of this tick */
    }
    servo_isr_watchdog(z); /* HOST_LOST leads from an enabled state to STOPPING, enabled */
    if (handover) {
        servo_isr_commands(z);
    }
    /* The recorder's record of this tick, in every state (a fault's last records stay readable),
     * written in place on a kept tick; a request (rare) is taken with a record of its own. */
    recorder_record_t *slot = recorder_isr_slot(&g_rec);
    if (slot != NULL) {
        servo_isr_record(z, slot);
        recorder_isr_kept(&g_rec);
    }
    if (recorder_isr_request(&g_rec)) {
        servo_isr_record_take(z);
    }
    /* No status write: the background computes it from this state (servo_isr_status_copy). */
}

recorder_t *servo_isr_recorder(void)
{
    return &g_rec;
}

void servo_isr_init(const servo_rt_t *rt, uint16_t boot_faults)
{
    servo_isr_t *z = &g_isr;
    *z = k_isr_zero;
    z->act = *rt;
    static recorder_record_t rec_store[RECORDER_CAPACITY];
    (void)recorder_init(&g_rec, rec_store, RECORDER_CAPACITY); /* capacity is the store's: OK */
    z->post_seen = servo_link_post_seq() - 1u; /* the first tick looks whatever the count */
    move_profile_prepare(&z->prof_prep, &z->act.prof);
    servo_isr_config_taken(z);
    servo_link_gains_publish(servo_isr_act_trk_gains(&z->act));
    uint16_t faults = boot_faults;
    /* The storage is static, sized for both forms (2 floats per sample, N + 1 + extra); the
     * form of rt is bound to it (the other binds at the first swap that selects it). */
    if (rt->use_pp != 0) {
        if (smrc_pp_init(&z->smc_pp, &z->act.smc_pp, g_smc_store, SERVO_SMC_FLOATS) != SERVO_OK ||
            smrc_pp_init(&z->trk_pp, &z->act.trk_pp, g_trk_store, SERVO_TRK_FLOATS) != SERVO_OK) {
            faults = (uint16_t)(faults | SERVO_FAULT_PARAM_CRC);
        }
    } else if (smrc_arx_init(&z->smc, &z->act.smc, g_smc_store, SERVO_SMC_FLOATS) != SERVO_OK ||
               smrc_arx_init(&z->trk, &z->act.trk, g_trk_store, SERVO_TRK_FLOATS) != SERVO_OK) {
        faults = (uint16_t)(faults | SERVO_FAULT_PARAM_CRC); /* defaults are always admissible */
    } else {
        /* law (18) bound */
    }
    servo_isr_set_form(z, rt->use_pp);
    band_monitor_init(&z->band, z->act.band_m);
    z->lag = 1;
    z->state = SERVO_STATE_DISABLED;
    if (faults != 0u) {
        servo_isr_fault(z, faults);
    }
}

bool servo_get_active_gains(smrc_gains_t *out)
{
    return servo_link_gains_read(out); /* the copy published at the last swap, not g_isr itself */
}

#ifdef SERVO_APP_FAULT_INJECTION
/* Test builds only (servo_app_inject). */
void servo_inject_nan_once(void)
{
    g_isr.inject_nan = 1;
}

/* FNV-1a over the n chars of p (char: the type that may alias any object; 16 bits on C28x). */
static uint32_t servo_test_fnv(uint32_t h, const void *p, size_t n)
{
    const char *b = (const char *)p;
    for (size_t i = 0; i < n; ++i) {
        h = (h ^ ((uint32_t)(int32_t)b[i] & 0xFFFFu)) * 16777619u;
    }
    return h;
}

/* FNV-1a over the bit patterns of n floats, a word at a time (the rings are large). */
static uint32_t servo_test_fnv_f32(uint32_t h, const float *v, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        union {
            float f;
            uint32_t u;
        } w;
        w.f = v[i];
        h = (h ^ w.u) * 16777619u;
    }
    return h;
}

uint32_t servo_test_state_hash(void)
{
    uint32_t h = 2166136261u;
    h = servo_test_fnv(h, &g_isr, sizeof g_isr);
    h = servo_test_fnv_f32(h, g_smc_store, (size_t)SERVO_SMC_FLOATS);
    h = servo_test_fnv_f32(h, g_trk_store, (size_t)SERVO_TRK_FLOATS);
    return h;
}
#endif
