/* SPDX-License-Identifier: MIT */
#include "servo/app/servo.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>

#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_timer.h"
#include "servo/app/band_monitor.h"
#include "servo/app/can_codec.h"
#include "servo/app/dist_meter.h"
#include "servo/app/mailbox.h"
#include "servo/app/move_profile.h"
#include "servo/app/nvm_block.h"
#include "servo/app/servo_fault.h"
#include "servo/app/trk_ref.h"
#include "servo/app/wire.h"
#include "servo/fmath.h"
#include "servo/servo_config.h"
#include "servo/smc_bounds.h"
#include "servo/smrc_arx.h"

#define SERVO_TRK_FLOATS SMRC_ARX_HIST_FLOATS(SERVO_N_MAX)
#define SERVO_SMC_FLOATS SMRC_ARX_HIST_FLOATS(1)
#define SERVO_POLL_RX_MAX 16      /* frames per servo_poll: bounds the background slice */
#define SERVO_SNAP_TRIES 4        /* seqlock read attempts */
#define SERVO_N_TOL_REL 2.0e-5f   /* 1/(f Ts) within 20 ppm of an integer */
#define SERVO_TWO_PI 6.28318530717958647692f
#define SERVO_STOP_SETTLE_TICKS 10 /* ticks at rest before a stop disables */

/* Derived run-time configuration: computed by the background from the parameters, swapped
 * into the interrupt at the start of a tick (the safe point). */
typedef struct {
    smrc_arx_config_t smc;     /* N = 1, d* = d1* */
    smrc_arx_config_t trk;     /* N is the tracking law's own (changed only by the background) */
    int32_t rate_hz;
    float ts_s;
    float cmd_limit_v;
    float mm_per_count;
    float pos_min_mm, pos_max_mm;
    move_profile_limits_t prof;
    float follow_max_mm;
    int32_t follow_ticks;
    int32_t enc_jump_counts;
    int32_t host_timeout_ticks;
    float band_smc_mm, band_trk_mm;
    int32_t band_m;
    int32_t meter_window;
    int32_t trk_ready;
    float trk_amp_mm, trk_offset_mm;
    int32_t trk_n;
} servo_rt_t;

/* Tracking request as the background holds it (not a parameter: not saved). */
typedef struct {
    int32_t ready;
    float amp_mm, offset_mm, freq_hz;
    int32_t n;
} servo_trk_req_t;

/* Owned by the interrupt (the background touches the laws only while g_sh.law_busy). */
typedef struct {
    servo_rt_t act;
    servo_state_t state;
    uint16_t faults;
    uint16_t pending_faults;  /* latched when STOPPING ends */
    uint32_t tick;
    smrc_arx_t smc, trk;
    int32_t laws_need_cfg;
    move_profile_t prof;
    trk_ref_t tref;
    float ref_prev, ref_k, ref_next;
    float target_mm;
    int32_t target_valid;
    int32_t enc_prev;
    int32_t enc_prev_valid;
    float y_mm, s_mm, e_mm, u_v, band_mm;
    int32_t lag;
    uint16_t law_id;
    int32_t follow_count;
    uint32_t feed_seen;
    int32_t host_silent;
    band_monitor_t band;
    dist_meter_t meter;
    int32_t stop_settle;
    int32_t inject_nan;
} servo_isr_t;

/* Shared between the contexts: each field has one writer. */
typedef struct {
    servo_rt_t shadow;               /* background writes while !shadow_ready */
    volatile int32_t shadow_ready;   /* background sets, interrupt clears */
    volatile int32_t law_busy;       /* background: it owns the laws' storage */
    volatile uint32_t feed_seq;      /* background: valid host command seen */
    volatile int32_t estop;          /* background sets, interrupt clears */
    mailbox_t cmd;                   /* background -> interrupt */
    mailbox_t res;                   /* interrupt -> background */
    volatile uint32_t snap_seq;      /* odd while the interrupt writes snap */
    servo_status_t snap;
} servo_shared_t;

/* Owned by the background. */
typedef struct {
    servo_params_t master;
    servo_trk_req_t trk;
    servo_rt_t rt;                   /* last derived from master */
    int32_t dirty;
    int32_t in_flight;
    hal_can_frame_t deferred;
    int32_t has_deferred;
    int32_t defaults_loaded;
    int32_t bus_off_seen;
    uint16_t node;
    uint32_t last_hb_tick, last_telem_tick;
    int32_t hb_sent;
    uint16_t hb_state, hb_faults, hb_flags;
    uint32_t meter_seen;
    float meter_band_mm;
} servo_bg_t;

static float g_trk_store[SERVO_TRK_FLOATS];
static float g_smc_store[SERVO_SMC_FLOATS];
static servo_isr_t g_isr;
static servo_shared_t g_sh;
static servo_bg_t g_bg;
static const servo_isr_t k_isr_zero;
static const servo_bg_t k_bg_zero;

/* ------------------------------------------------------------------ derived configuration */

static void servo_law_cfg(const servo_params_t *p, int32_t for_trk, int32_t n, smrc_arx_config_t *c)
{
    c->a1 = p->a1;
    c->a2 = p->a2;
    c->b1 = p->b1;
    c->b2 = p->b2;
    c->c1 = p->c1;
    c->c2 = 1.0f;
    c->gains.law.rho = p->rho;
    c->gains.law.eps = p->eps_mm;
    c->gains.law.delta = p->delta_mm;
    c->gains.dstar = (for_trk != 0) ? p->dstar_mm : p->d1star_mm;
    c->gains.period_n = n;
}

static int32_t servo_ticks(float seconds, float ts_s)
{
    const float t = seconds / ts_s + 0.5f;
    return (t >= 2.0e9f) ? 2000000000 : (int32_t)t;
}

static float servo_band(const servo_params_t *p, float big_delta)
{
    const reaching_law_t law = {p->rho, p->eps_mm, p->delta_mm};
    smc_bounds_t b;
    return (smc_bounds_compute(&law, big_delta, &b) == SERVO_OK) ? b.qsm : 0.0f;
}

/* Background: everything the interrupt needs, from the parameters (bands: a few sqrtf). */
static void servo_derive(const servo_params_t *p, const servo_trk_req_t *trk, servo_rt_t *rt)
{
    rt->rate_hz = (p->ctrl_rate_hz > 0) ? p->ctrl_rate_hz : hal_timer_nominal_rate_hz();
    rt->rate_hz = (rt->rate_hz > 0) ? rt->rate_hz : 100;
    rt->ts_s = 1.0f / (float)rt->rate_hz;
    servo_law_cfg(p, 0, 1, &rt->smc);
    servo_law_cfg(p, 1, (trk->ready != 0) ? trk->n : 1, &rt->trk);
    rt->cmd_limit_v = p->cmd_limit_v;
    rt->mm_per_count = p->enc_mm_per_count;
    rt->pos_min_mm = p->pos_min_mm;
    rt->pos_max_mm = p->pos_max_mm;
    rt->prof.v_max_mm_s = p->move_v_max_mm_s;
    rt->prof.a_max_mm_s2 = p->move_a_max_mm_s2;
    rt->prof.ma_len = servo_ticks(p->move_jerk_time_s, rt->ts_s);
    rt->prof.ts_s = rt->ts_s;
    rt->follow_max_mm = p->follow_err_max_mm;
    rt->follow_ticks = servo_ticks(p->follow_err_time_s, rt->ts_s);
    /* One tick at the axis' top speed, plus a count of quantisation. */
    rt->enc_jump_counts = servo_ticks(p->enc_v_max_mm_s * rt->ts_s / p->enc_mm_per_count, 1.0f) + 1;
    rt->host_timeout_ticks = servo_ticks(p->host_timeout_s, rt->ts_s);
    rt->band_smc_mm = servo_band(p, p->big_delta1_mm);
    rt->band_trk_mm = servo_band(p, p->big_delta_mm);
    rt->band_m = p->band_m;
    rt->meter_window = (trk->ready != 0) ? trk->n : rt->rate_hz;
    rt->trk_ready = trk->ready;
    rt->trk_amp_mm = trk->amp_mm;
    rt->trk_offset_mm = trk->offset_mm;
    rt->trk_n = trk->n;
}

/* ------------------------------------------------------------------ interrupt side */

/* Any context: the amplifier is on in these states. */
static bool servo_is_enabled(servo_state_t st)
{
    return st == SERVO_STATE_HOLD || st == SERVO_STATE_POSITIONING || st == SERVO_STATE_TRACKING ||
           st == SERVO_STATE_STOPPING;
}

/* Interrupt context: amplifier off, zero command. */
static void servo_amp_off(void)
{
    hal_drive_set_command(0.0f);
    hal_drive_enable(false);
}

/* Interrupt context: latch bits and disable at once. */
static void servo_fault(servo_isr_t *z, uint16_t bits)
{
    z->faults = (uint16_t)(z->faults | bits | z->pending_faults);
    z->pending_faults = 0u;
    z->u_v = 0.0f;
    if (z->state != SERVO_STATE_FAULT) {
        servo_amp_off();
        z->state = SERVO_STATE_FAULT;
    }
}

/* Interrupt context: the gains of the last swap into both laws (O(1): N unchanged). */
static void servo_apply_laws(servo_isr_t *z)
{
    if (g_sh.law_busy != 0) {
        z->laws_need_cfg = 1;
        return;
    }
    smrc_arx_config_t trk = z->act.trk;
    trk.gains.period_n = z->trk.cfg.gains.period_n;
    (void)smrc_arx_configure(&z->smc, &z->act.smc);
    (void)smrc_arx_configure(&z->trk, &trk);
    z->laws_need_cfg = 0;
}

/* Interrupt context: the safe point. */
static void servo_swap(servo_isr_t *z)
{
    if (g_sh.shadow_ready != 0) {
        hal_board_barrier();
        z->act = g_sh.shadow;
        hal_board_barrier();
        g_sh.shadow_ready = 0;
        z->band.m = (z->act.band_m < 1) ? 1 : z->act.band_m;
        if (z->meter.window != z->act.meter_window) {
            dist_meter_init(&z->meter, z->act.meter_window);
        }
        z->laws_need_cfg = 1;
    }
    if (z->laws_need_cfg != 0) {
        servo_apply_laws(z);
    }
}

/* Interrupt context: overrun, encoder, amplifier. */
static void servo_sense(servo_isr_t *z)
{
    if (hal_timer_take_overrun()) {
        servo_fault(z, SERVO_FAULT_OVERRUN);
    }
    int32_t counts = 0;
    if (hal_encoder_read(&counts) != HAL_ENCODER_OK) {
        z->enc_prev_valid = 0;
        servo_fault(z, SERVO_FAULT_ENCODER);
    } else {
        if (z->enc_prev_valid != 0) {
            /* Unsigned difference: defined on wrap, then read as the signed step. */
            const uint32_t du = (uint32_t)counts - (uint32_t)z->enc_prev;
            const int32_t step = (du > 0x7FFFFFFFu) ? -(int32_t)(~du) - 1 : (int32_t)du;
            if (step > z->act.enc_jump_counts || step < -z->act.enc_jump_counts) {
                servo_fault(z, SERVO_FAULT_ENCODER);
            }
        }
        z->enc_prev = counts;
        z->enc_prev_valid = 1;
        z->y_mm = (float)counts * z->act.mm_per_count;
    }
    if (hal_drive_fault()) {
        servo_fault(z, SERVO_FAULT_AMPLIFIER);
    }
    if (g_sh.estop != 0) {
        g_sh.estop = 0;
        servo_fault(z, SERVO_FAULT_ESTOP);
    }
}

/* Interrupt context: velocity of the present reference, mm/s. */
static float servo_ref_velocity(const servo_isr_t *z)
{
    return (z->ref_k - z->ref_prev) / z->act.ts_s;
}

/* Interrupt context: a fresh profile from the measured position with the reference's velocity. */
static void servo_profile_from_axis(servo_isr_t *z)
{
    const float v0 = servo_ref_velocity(z);
    z->ref_k = move_profile_start(&z->prof, &z->act.prof, z->y_mm, v0);
}

/* Interrupt context: decelerate to rest, then latch bits (fault reaction of CiA 402). */
static void servo_quick_stop(servo_isr_t *z, uint16_t bits)
{
    if (z->state == SERVO_STATE_TRACKING) {
        servo_profile_from_axis(z);
    }
    move_profile_stop(&z->prof);
    z->pending_faults = (uint16_t)(z->pending_faults | bits);
    z->stop_settle = 0;
    z->state = SERVO_STATE_STOPPING;
}

/* Any context: inside the soft limits. */
static bool servo_in_limits(const servo_rt_t *rt, float pos_mm)
{
    return pos_mm >= rt->pos_min_mm && pos_mm <= rt->pos_max_mm;
}

/* Interrupt context: DISABLED -> HOLD at the measured position. */
static servo_err_t servo_cmd_enable(servo_isr_t *z)
{
    if (z->state != SERVO_STATE_DISABLED) {
        return servo_is_enabled(z->state) && z->state != SERVO_STATE_STOPPING ? SERVO_OK : SERVO_E_STATE;
    }
    if (g_sh.law_busy != 0) {
        return SERVO_E_BUSY;
    }
    if (!servo_in_limits(&z->act, z->y_mm)) {
        return SERVO_E_RANGE;
    }
    z->ref_k = move_profile_start(&z->prof, &z->act.prof, z->y_mm, 0.0f);
    z->ref_prev = z->ref_k;
    z->target_valid = 0;
    z->follow_count = 0;
    z->host_silent = 0;
    band_monitor_reset(&z->band);
    dist_meter_restart(&z->meter);
    hal_drive_set_command(0.0f);
    hal_drive_enable(true);
    z->state = SERVO_STATE_HOLD;
    return SERVO_OK;
}

/* Interrupt context: mode switch among the enabled states, new reference from the axis. */
static servo_err_t servo_cmd_mode(servo_isr_t *z, uint16_t mode)
{
    const servo_state_t st = z->state;
    if (st != SERVO_STATE_HOLD && st != SERVO_STATE_POSITIONING && st != SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    if (mode == (uint16_t)st) {
        return SERVO_OK;
    }
    if (mode == (uint16_t)SERVO_STATE_TRACKING) {
        if (g_sh.law_busy != 0) {
            return SERVO_E_BUSY;
        }
        if (z->act.trk_ready == 0 || z->act.trk_n != z->trk.cfg.gains.period_n) {
            return SERVO_E_STATE;
        }
        const float v0_tick = z->ref_k - z->ref_prev;
        z->ref_k = trk_ref_start(&z->tref, z->act.trk_offset_mm, z->act.trk_amp_mm, z->act.trk_n,
                                 z->y_mm, v0_tick, z->act.trk_n);
        z->state = SERVO_STATE_TRACKING;
        return SERVO_OK;
    }
    if (st == SERVO_STATE_TRACKING) {
        servo_profile_from_axis(z);
    }
    if (mode == (uint16_t)SERVO_STATE_POSITIONING && z->target_valid != 0) {
        move_profile_set_target(&z->prof, z->target_mm);
    } else {
        move_profile_stop(&z->prof);
    }
    z->state = (servo_state_t)mode;
    return SERVO_OK;
}

/* Interrupt context: retarget the profile (no restart unless leaving TRACKING). */
static servo_err_t servo_cmd_move(servo_isr_t *z, float target_mm)
{
    const servo_state_t st = z->state;
    if (st != SERVO_STATE_HOLD && st != SERVO_STATE_POSITIONING && st != SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    if (!servo_in_limits(&z->act, target_mm)) {
        return SERVO_E_RANGE;
    }
    if (st == SERVO_STATE_TRACKING) {
        servo_profile_from_axis(z);
    }
    z->target_mm = target_mm;
    z->target_valid = 1;
    move_profile_set_target(&z->prof, target_mm);
    z->state = SERVO_STATE_POSITIONING;
    return SERVO_OK;
}

/* Interrupt context: one mailbox command; the state is re-checked here (it is authoritative). */
static servo_err_t servo_apply_cmd(servo_isr_t *z, const mailbox_msg_t *m)
{
    switch (m->op) {
    case CAN_CMD_ENABLE:
        return servo_cmd_enable(z);
    case CAN_CMD_DISABLE:
        if (z->state != SERVO_STATE_FAULT && z->state != SERVO_STATE_DISABLED) {
            servo_amp_off();
            z->state = SERVO_STATE_DISABLED;
        }
        return SERVO_OK;
    case CAN_CMD_CLEAR_FAULTS:
        if (z->state == SERVO_STATE_FAULT) {
            z->faults = 0u;
            z->pending_faults = 0u;
            z->state = SERVO_STATE_DISABLED;
        }
        return SERVO_OK;
    case CAN_CMD_SET_MODE:
        return servo_cmd_mode(z, m->arg);
    case CAN_CMD_MOVE_TO:
        return servo_cmd_move(z, m->value);
    default:
        return SERVO_E_UNKNOWN;
    }
}

/* Interrupt context: at most MAILBOX_DEPTH commands per tick, each answered. */
static void servo_commands(servo_isr_t *z)
{
    mailbox_msg_t m;
    for (int32_t i = 0; i < MAILBOX_DEPTH && mailbox_take(&g_sh.cmd, &m); ++i) {
        m.result = servo_apply_cmd(z, &m);
        (void)mailbox_post(&g_sh.res, &m); /* room: the background limits commands in flight */
    }
}

/* Interrupt context: host silence while enabled starts a quick stop. */
static void servo_watchdog(servo_isr_t *z)
{
    const uint32_t feed = g_sh.feed_seq;
    if (feed != z->feed_seen) {
        z->feed_seen = feed;
        z->host_silent = 0;
    } else if (z->host_silent < 2000000000) {
        z->host_silent += 1;
    }
    const servo_state_t st = z->state;
    if (z->act.host_timeout_ticks > 0 && z->host_silent > z->act.host_timeout_ticks &&
        (st == SERVO_STATE_HOLD || st == SERVO_STATE_POSITIONING || st == SERVO_STATE_TRACKING)) {
        servo_quick_stop(z, SERVO_FAULT_HOST_LOST);
    }
}

/* Interrupt context: reference, law, clamp, command, record, monitors. */
static void servo_control(servo_isr_t *z)
{
    if (!servo_in_limits(&z->act, z->y_mm)) {
        servo_fault(z, SERVO_FAULT_SOFT_LIMIT);
        return;
    }
    const int32_t tracking = (z->state == SERVO_STATE_TRACKING) ? 1 : 0;
    z->ref_next = (tracking != 0) ? trk_ref_step(&z->tref) : move_profile_step(&z->prof);
    smrc_arx_t *law = (tracking != 0) ? &z->trk : &z->smc;
    float y = z->y_mm;
    if (z->inject_nan != 0) {
        z->inject_nan = 0;
        y = wire_bits_f32(0x7FC00000u); /* quiet NaN */
    }
    float u_req = 0.0f;
    if (smrc_arx_compute(law, y, z->ref_k, z->ref_next, &u_req) != SERVO_OK) {
        servo_fault(z, SERVO_FAULT_NOT_FINITE);
        return;
    }
    const float u = fmath_clamp(u_req, -z->act.cmd_limit_v, z->act.cmd_limit_v);
    hal_drive_set_command(u);
    z->u_v = u;
    smrc_arx_record(&z->smc, z->y_mm, z->ref_k, u);
    if (g_sh.law_busy == 0) {
        smrc_arx_record(&z->trk, z->y_mm, z->ref_k, u);
    }
    z->e_mm = z->y_mm - z->ref_k;
    z->s_mm = law->tick.s;
    const uint16_t law_id = (uint16_t)tracking;
    if (law_id != z->law_id || law->tick.lag != z->lag) {
        band_monitor_reset(&z->band);
        dist_meter_restart(&z->meter);
    }
    z->law_id = law_id;
    z->lag = law->tick.lag;
    z->band_mm = (tracking != 0 && law->tick.lag > 1) ? z->act.band_trk_mm : z->act.band_smc_mm;
    (void)band_monitor_update(&z->band, fabsf(z->s_mm), z->band_mm);
    (void)dist_meter_update(&z->meter, law->tick.d_meas, law->tick.d_meas_lag);
    if (fabsf(z->e_mm) > z->act.follow_max_mm) {
        z->follow_count += 1;
        if (z->follow_count > z->act.follow_ticks) {
            servo_fault(z, SERVO_FAULT_FOLLOWING);
            return;
        }
    } else {
        z->follow_count = 0;
    }
    if (z->state == SERVO_STATE_STOPPING && move_profile_done(&z->prof)) {
        /* Reference at rest: hold a moment for the axis to settle, then disable. */
        z->stop_settle += 1;
        if (z->stop_settle > SERVO_STOP_SETTLE_TICKS) {
            servo_fault(z, 0u);
        }
    }
}

/* Interrupt context: heartbeat flags the interrupt knows. */
static uint16_t servo_flags(const servo_isr_t *z)
{
    uint32_t f = 0u;
    const bool on = servo_is_enabled(z->state);
    if (on && z->band.flag) {
        f |= SERVO_FLAG_BAND;
    }
    if (z->state == SERVO_STATE_TRACKING && z->trk.tick.lag > 1) {
        f |= SERVO_FLAG_SMRC;
    }
    if ((z->state == SERVO_STATE_HOLD || z->state == SERVO_STATE_POSITIONING) && move_profile_done(&z->prof)) {
        f |= SERVO_FLAG_MOVE_DONE;
    }
    if (z->act.trk_ready != 0) {
        f |= SERVO_FLAG_TRK_READY;
    }
    if (on && z->act.host_timeout_ticks > 0) {
        f |= SERVO_FLAG_WATCHDOG;
    }
    if (z->meter.seq > 0u) {
        f |= SERVO_FLAG_METER;
    }
    return (uint16_t)f;
}

/* Interrupt context: seqlock write of the status. */
static void servo_publish(const servo_isr_t *z)
{
    g_sh.snap_seq = g_sh.snap_seq + 1u;
    hal_board_barrier();
    servo_status_t *s = &g_sh.snap;
    s->tick = z->tick;
    s->state = (uint16_t)z->state;
    s->faults = z->faults;
    s->flags = servo_flags(z);
    s->pos_mm = z->y_mm;
    s->ref_mm = z->ref_k;
    s->err_mm = z->e_mm;
    s->s_mm = z->s_mm;
    s->cmd_v = z->u_v;
    s->band_mm = z->band_mm;
    s->lag = z->lag;
    s->law = z->law_id;
    s->trk_history = smrc_arx_history(&z->trk);
    s->trk_n = z->trk.cfg.gains.period_n;
    s->meter_delta_mm = z->meter.delta_mm;
    s->meter_mid_mm = z->meter.mid_mm;
    s->meter_lag = z->meter.result_lag;
    s->meter_law = z->law_id;
    s->meter_seq = z->meter.seq;
    s->band_events = z->band.events;
    hal_board_barrier();
    g_sh.snap_seq = g_sh.snap_seq + 1u;
}

void servo_isr(void)
{
    servo_isr_t *z = &g_isr;
    z->tick += 1u;
    servo_swap(z);
    servo_sense(z);
    if (servo_is_enabled(z->state)) {
        z->ref_prev = z->ref_k; /* r[k] is what the last tick planned as r[k+1] */
        z->ref_k = z->ref_next;
    }
    servo_watchdog(z);
    servo_commands(z);
    if (servo_is_enabled(z->state)) {
        servo_control(z);
    } else {
        z->u_v = 0.0f;
        hal_drive_set_command(0.0f);
    }
    servo_publish(z);
}

/* ------------------------------------------------------------------ background side */

void servo_get_status(servo_status_t *out)
{
    for (int32_t i = 0; i < SERVO_SNAP_TRIES; ++i) {
        const uint32_t s1 = g_sh.snap_seq;
        hal_board_barrier();
        *out = g_sh.snap;
        hal_board_barrier();
        if ((s1 & 1u) == 0u && s1 == g_sh.snap_seq) {
            return;
        }
    }
    /* Torn every time (cannot happen on one core: the interrupt never nests): keep the last copy. */
}

const servo_params_t *servo_get_params(void)
{
    return &g_bg.master;
}

void servo_get_active_gains(smrc_gains_t *out)
{
    *out = g_isr.act.trk.gains;
}

#ifdef SERVO_APP_FAULT_INJECTION
/* Test builds only (servo_app_inject). */
void servo_inject_nan_once(void)
{
    g_isr.inject_nan = 1;
}
#endif

/* Background: take or give the laws' storage (the interrupt skips them meanwhile). */
static void servo_laws_take(void)
{
    const uint32_t saved = hal_board_critical_enter();
    g_sh.law_busy = 1;
    hal_board_critical_exit(saved);
}

static void servo_laws_give(void)
{
    hal_board_barrier();
    g_sh.law_busy = 0;
}

static void servo_send(const hal_can_frame_t *f)
{
    (void)hal_can_send(f); /* a full queue drops the frame: the next heartbeat repeats the state */
}

static void servo_reply(uint16_t cmd, servo_err_t reason, uint16_t detail)
{
    servo_status_t st;
    servo_get_status(&st);
    const can_reply_t r = {cmd, (uint16_t)reason, detail, st.state};
    hal_can_frame_t f;
    can_codec_encode_reply(g_bg.node, &r, &f);
    servo_send(&f);
}

static uint16_t servo_bg_flags(const servo_status_t *st)
{
    uint32_t f = st->flags;
    if (g_bg.defaults_loaded != 0) {
        f |= SERVO_FLAG_DEFAULTS;
    }
    if (g_bg.bus_off_seen != 0) {
        f |= SERVO_FLAG_BUS_OFF;
    }
    return (uint16_t)f;
}

static void servo_send_heartbeat(const servo_status_t *st)
{
    const can_heartbeat_t hb = {st->state, servo_bg_flags(st), st->faults, st->tick};
    hal_can_frame_t f;
    can_codec_encode_heartbeat(g_bg.node, &hb, &f);
    servo_send(&f);
    g_bg.last_hb_tick = st->tick;
    g_bg.hb_sent = 1;
    g_bg.hb_state = hb.state;
    g_bg.hb_faults = hb.faults;
    g_bg.hb_flags = hb.flags;
}

static void servo_feed(void)
{
    g_sh.feed_seq = g_sh.feed_seq + 1u;
}

/* Background: results of interrupt commands become REPLY frames. */
static void servo_bg_results(void)
{
    mailbox_msg_t m;
    for (int32_t i = 0; i < MAILBOX_DEPTH && mailbox_take(&g_sh.res, &m); ++i) {
        g_bg.in_flight -= 1;
        servo_reply(m.op, m.result, 0u);
    }
}

/* Background: new parameters to the interrupt through the shadow. */
static void servo_bg_publish(void)
{
    if (g_bg.dirty == 0 || g_sh.shadow_ready != 0) {
        return;
    }
    servo_derive(&g_bg.master, &g_bg.trk, &g_bg.rt);
    g_sh.shadow = g_bg.rt;
    hal_board_barrier();
    g_sh.shadow_ready = 1;
    g_bg.dirty = 0;
}

/* Background: apply parameter side effects that live outside the interrupt. */
static void servo_bg_apply_board(int32_t old_rate_hz)
{
    servo_derive(&g_bg.master, &g_bg.trk, &g_bg.rt);
    if (g_bg.rt.rate_hz != old_rate_hz) {
        hal_timer_set_rate_hz(g_bg.rt.rate_hz);
        g_bg.trk.ready = 0; /* N = 1/(f Ts) changed with Ts */
        servo_derive(&g_bg.master, &g_bg.trk, &g_bg.rt);
    }
    g_bg.node = (uint16_t)g_bg.master.node_id;
    hal_can_set_filter((uint32_t)g_bg.node << CAN_CODEC_CMD_BITS, CAN_CODEC_NODE_MASK);
    g_bg.dirty = 1;
}

static servo_err_t servo_bg_tracking(const can_cmd_t *c, const servo_status_t *st)
{
    if (st->state == (uint16_t)SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    const float amp = c->f0;
    const float f_hz = c->f1;
    if (!(amp >= 0.0f) || !(f_hz > 0.0f)) {
        return SERVO_E_RANGE;
    }
    const float nf = 1.0f / (f_hz * g_bg.rt.ts_s);
    if (!fmath_is_finite(nf) || nf > (float)SERVO_N_MAX + 0.5f || nf < 1.5f) {
        return SERVO_E_N_RANGE;
    }
    const int32_t n = (int32_t)(nf + 0.5f);
    if (fabsf(nf - (float)n) > SERVO_N_TOL_REL * nf) {
        return SERVO_E_NOT_INTEGER_N;
    }
    const float w = SERVO_TWO_PI * f_hz;
    if (amp * w > g_bg.master.move_v_max_mm_s || amp * w * w > g_bg.master.move_a_max_mm_s2) {
        return SERVO_E_RANGE;
    }
    const float off = g_bg.trk.offset_mm;
    if (!(off - amp >= g_bg.master.pos_min_mm) || !(off + amp <= g_bg.master.pos_max_mm)) {
        return SERVO_E_RANGE;
    }
    if (n != g_isr.trk.cfg.gains.period_n) {
        servo_laws_take();
        smrc_arx_config_t cfg;
        servo_law_cfg(&g_bg.master, 1, n, &cfg);
        const servo_err_t err = smrc_arx_configure(&g_isr.trk, &cfg); /* O(N): clears the ring */
        servo_laws_give();
        if (err != SERVO_OK) {
            return err;
        }
    }
    g_bg.trk.ready = 1;
    g_bg.trk.amp_mm = amp;
    g_bg.trk.freq_hz = f_hz;
    g_bg.trk.n = n;
    g_bg.dirty = 1;
    return SERVO_OK;
}

static servo_err_t servo_bg_offset(const can_cmd_t *c, const servo_status_t *st)
{
    if (st->state == (uint16_t)SERVO_STATE_TRACKING) {
        return SERVO_E_STATE;
    }
    const float amp = (g_bg.trk.ready != 0) ? g_bg.trk.amp_mm : 0.0f;
    if (!(c->f0 - amp >= g_bg.master.pos_min_mm) || !(c->f0 + amp <= g_bg.master.pos_max_mm)) {
        return SERVO_E_RANGE;
    }
    g_bg.trk.offset_mm = c->f0;
    g_bg.dirty = 1;
    return SERVO_OK;
}

static servo_err_t servo_bg_gains(const can_cmd_t *c)
{
    servo_params_t cand = g_bg.master;
    cand.rho = c->rho;
    cand.eps_mm = c->eps_mm;
    cand.delta_mm = c->delta_mm;
    const servo_err_t err = params_check(&cand);
    if (err != SERVO_OK) {
        return err;
    }
    g_bg.master = cand;
    g_bg.dirty = 1;
    return SERVO_OK;
}

static servo_err_t servo_bg_set_param(const can_cmd_t *c, bool enabled)
{
    const params_desc_t *d = params_desc((int32_t)c->index);
    if (d == NULL) {
        return SERVO_E_UNKNOWN;
    }
    if ((d->flags & PARAMS_DISABLED_ONLY) != 0u && enabled) {
        return SERVO_E_STATE;
    }
    const servo_err_t err = params_set(&g_bg.master, (int32_t)c->index, &c->value);
    if (err == SERVO_OK) {
        g_bg.dirty = 1;
    }
    return err;
}

static servo_err_t servo_bg_restore(const can_cmd_t *c)
{
    servo_params_t loaded;
    if (c->source == 1u) {
        params_defaults(&loaded);
    } else {
        servo_err_t reason = SERVO_OK;
        const nvm_block_status_t st = nvm_block_load(&loaded, &reason);
        if (st == NVM_BLOCK_BLANK) {
            return SERVO_E_NVM;
        }
        if (st != NVM_BLOCK_LOADED) {
            return reason;
        }
    }
    g_bg.master = loaded;
    g_bg.defaults_loaded = (c->source == 1u) ? 1 : 0;
    return SERVO_OK;
}

typedef enum { SERVO_FRAME_DONE = 0, SERVO_FRAME_DEFER = 1 } servo_frame_t;

/* Background: commands for the interrupt go through the mailbox, after every earlier
 * parameter change has reached it (ordering), and with room for their results. */
static servo_frame_t servo_bg_to_isr(const can_cmd_t *c, const servo_status_t *st)
{
    if (g_bg.dirty != 0 || g_sh.shadow_ready != 0 || g_bg.in_flight >= MAILBOX_DEPTH - 1) {
        return SERVO_FRAME_DEFER;
    }
    servo_err_t err = SERVO_OK;
    if (c->cmd == CAN_CMD_ENABLE && st->state == (uint16_t)SERVO_STATE_DISABLED) {
        if (!servo_in_limits(&g_bg.rt, st->pos_mm)) {
            err = SERVO_E_RANGE;
        } else {
            /* The plant was not driven by the recorded u while disabled: clear both rings. */
            servo_laws_take();
            smrc_arx_reset(&g_isr.smc);
            smrc_arx_reset(&g_isr.trk);
            servo_laws_give();
        }
    } else if (c->cmd == CAN_CMD_ENABLE && st->state == (uint16_t)SERVO_STATE_FAULT) {
        err = SERVO_E_STATE;
    } else if (c->cmd == CAN_CMD_MOVE_TO && !servo_in_limits(&g_bg.rt, c->f0)) {
        err = SERVO_E_RANGE;
    } else if (c->cmd == CAN_CMD_SET_MODE && c->mode == (uint16_t)SERVO_STATE_TRACKING && g_bg.trk.ready == 0) {
        err = SERVO_E_STATE;
    }
    if (err != SERVO_OK) {
        servo_reply(c->cmd, err, 0u);
        return SERVO_FRAME_DONE;
    }
    const mailbox_msg_t m = {c->cmd, c->mode, c->f0, SERVO_OK};
    if (!mailbox_post(&g_sh.cmd, &m)) {
        return SERVO_FRAME_DEFER;
    }
    g_bg.in_flight += 1;
    servo_feed();
    return SERVO_FRAME_DONE;
}

/* Background: commands handled here; they wait until the interrupt has applied every
 * earlier command, so the state they check is settled. */
static servo_frame_t servo_bg_local(const can_cmd_t *c, const servo_status_t *st)
{
    if (g_bg.in_flight > 0) {
        return SERVO_FRAME_DEFER;
    }
    const bool enabled = servo_is_enabled((servo_state_t)st->state);
    const int32_t old_rate = g_bg.rt.rate_hz;
    servo_err_t err = SERVO_OK;
    uint16_t detail = 0u;
    switch (c->cmd) {
    case CAN_CMD_SET_TRACKING:
        err = servo_bg_tracking(c, st);
        break;
    case CAN_CMD_SET_TRACKING_OFFSET:
        err = servo_bg_offset(c, st);
        break;
    case CAN_CMD_SET_GAINS:
        err = servo_bg_gains(c);
        break;
    case CAN_CMD_SET_PARAM:
        detail = c->index;
        err = servo_bg_set_param(c, enabled);
        break;
    case CAN_CMD_SAVE:
        err = enabled ? SERVO_E_STATE : nvm_block_save(&g_bg.master);
        break;
    case CAN_CMD_RESTORE:
        err = enabled ? SERVO_E_STATE : servo_bg_restore(c);
        break;
    default:
        err = SERVO_E_UNKNOWN;
        break;
    }
    if (err == SERVO_OK) {
        servo_feed();
    }
    servo_reply(c->cmd, err, detail); /* from the old node ID: the host is waiting there */
    if (err == SERVO_OK && (c->cmd == CAN_CMD_SET_PARAM || c->cmd == CAN_CMD_RESTORE)) {
        servo_bg_apply_board(old_rate);
    }
    return SERVO_FRAME_DONE;
}

static servo_frame_t servo_bg_frame(const hal_can_frame_t *f)
{
    if (f->id > 0x7FFu || (f->id >> CAN_CODEC_CMD_BITS) != (uint32_t)g_bg.node) {
        return SERVO_FRAME_DONE; /* not ours (the filter should have dropped it) */
    }
    const can_codec_msg_t *m = can_codec_find(f->id & CAN_CODEC_CMD_MASK);
    if (m != NULL && m->dir == CAN_DIR_TO_HOST) {
        return SERVO_FRAME_DONE; /* a drive message (ours echoed, or a duplicate node): never answer */
    }
    can_cmd_t c;
    const servo_err_t err = can_codec_decode(f, &c);
    if (err != SERVO_OK) {
        servo_reply(c.cmd, err, 0u);
        return SERVO_FRAME_DONE;
    }
    servo_status_t st;
    servo_get_status(&st);
    switch (c.cmd) {
    case CAN_CMD_KEEPALIVE:
        servo_feed();
        return SERVO_FRAME_DONE;
    case CAN_CMD_GET_STATUS:
        servo_send_heartbeat(&st); /* a read: does not feed the watchdog */
        return SERVO_FRAME_DONE;
    case CAN_CMD_GET_PARAM: {
        params_value_t v;
        if (params_get(&g_bg.master, (int32_t)c.index, &v) != SERVO_OK) {
            servo_reply(c.cmd, SERVO_E_UNKNOWN, c.index);
        } else {
            hal_can_frame_t out;
            can_codec_encode_param_value(g_bg.node, c.index, &v, &out);
            servo_send(&out);
        }
        return SERVO_FRAME_DONE;
    }
    case CAN_CMD_ESTOP:
        g_sh.estop = 1; /* never queued behind anything */
        servo_reply(c.cmd, SERVO_OK, 0u);
        return SERVO_FRAME_DONE;
    case CAN_CMD_ENABLE:
    case CAN_CMD_DISABLE:
    case CAN_CMD_CLEAR_FAULTS:
    case CAN_CMD_SET_MODE:
    case CAN_CMD_MOVE_TO:
        return servo_bg_to_isr(&c, &st);
    default:
        return servo_bg_local(&c, &st);
    }
}

static void servo_bg_rx(void)
{
    for (int32_t i = 0; i < SERVO_POLL_RX_MAX; ++i) {
        hal_can_frame_t f;
        if (g_bg.has_deferred != 0) {
            f = g_bg.deferred;
        } else if (!hal_can_receive(&f)) {
            return;
        }
        if (servo_bg_frame(&f) == SERVO_FRAME_DEFER) {
            g_bg.deferred = f;
            g_bg.has_deferred = 1;
            return;
        }
        g_bg.has_deferred = 0;
    }
}

/* Background: a new meter result: the band it implies, and the optional re-centring of d*. */
static void servo_bg_meter(const servo_status_t *st)
{
    if (st->meter_seq == g_bg.meter_seen) {
        return;
    }
    g_bg.meter_seen = st->meter_seq;
    g_bg.meter_band_mm = servo_band(&g_bg.master, st->meter_delta_mm);
    if (g_bg.master.meter_recentre == 0 || !fmath_is_finite(st->meter_mid_mm)) {
        return;
    }
    const bool repetitive = (st->meter_law == 1u && st->meter_lag > 1);
    const bool smc = (st->meter_law == 0u && st->meter_lag == 1);
    if (!repetitive && !smc) {
        return;
    }
    const int32_t index = repetitive ? 6 : 7; /* dstar_mm, d1star_mm */
    params_value_t v;
    (void)params_get(&g_bg.master, index, &v);
    v.f = st->meter_mid_mm; /* d_meas is d itself (the law subtracts d*): its midpoint is the d* */
    if (params_set(&g_bg.master, index, &v) == SERVO_OK) {
        g_bg.dirty = 1;
    }
}

static void servo_bg_periodic(const servo_status_t *st)
{
    if (hal_can_bus_off()) {
        g_bg.bus_off_seen = 1;
    }
    const uint16_t flags = servo_bg_flags(st);
    const int32_t hb_ticks = servo_ticks(g_bg.master.hb_period_s, g_bg.rt.ts_s);
    const bool changed = st->state != g_bg.hb_state || st->faults != g_bg.hb_faults ||
                         ((flags ^ g_bg.hb_flags) & (SERVO_FLAG_BAND | SERVO_FLAG_SMRC | SERVO_FLAG_MOVE_DONE)) != 0u;
    if (g_bg.hb_sent == 0 || changed || (int32_t)(st->tick - g_bg.last_hb_tick) >= hb_ticks) {
        servo_send_heartbeat(st);
    }
    const int32_t tl_ticks = servo_ticks(g_bg.master.telem_period_s, g_bg.rt.ts_s);
    if (g_bg.master.telem_period_s > 0.0f && (int32_t)(st->tick - g_bg.last_telem_tick) >= tl_ticks) {
        g_bg.last_telem_tick = st->tick;
        hal_can_frame_t f;
        const uint16_t node = g_bg.node;
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_POS, st->pos_mm, st->err_mm, &f);
        servo_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_CTRL, st->s_mm, st->cmd_v, &f);
        servo_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_BAND, st->band_mm, g_bg.meter_band_mm, &f);
        servo_send(&f);
        can_codec_encode_f32_pair(node, CAN_CMD_TELEM_METER, st->meter_delta_mm, st->meter_mid_mm, &f);
        servo_send(&f);
    }
}

void servo_poll(void)
{
    servo_bg_results();
    servo_bg_publish();
    servo_bg_rx();
    servo_status_t st;
    servo_get_status(&st);
    servo_bg_meter(&st);
    servo_bg_periodic(&st);
}

void servo_init(void)
{
    hal_board_init();
    servo_amp_off();
    g_isr = k_isr_zero;
    g_bg = k_bg_zero;
    g_sh.shadow_ready = 0;
    g_sh.law_busy = 0;
    g_sh.feed_seq = 0u;
    g_sh.estop = 0;
    g_sh.snap_seq = 0u;
    mailbox_init(&g_sh.cmd);
    mailbox_init(&g_sh.res);

    uint16_t boot_faults = 0u;
    params_defaults(&g_bg.master);
    servo_params_t loaded;
    servo_err_t reason = SERVO_OK;
    const nvm_block_status_t nvm = nvm_block_load(&loaded, &reason);
    if (nvm == NVM_BLOCK_LOADED) {
        g_bg.master = loaded;
    } else {
        g_bg.defaults_loaded = 1;
        boot_faults = (nvm == NVM_BLOCK_BAD) ? SERVO_FAULT_PARAM_CRC : 0u;
    }
    servo_derive(&g_bg.master, &g_bg.trk, &g_bg.rt);
    g_bg.node = (uint16_t)g_bg.master.node_id;
    hal_timer_set_rate_hz(g_bg.rt.rate_hz);
    hal_can_set_filter((uint32_t)g_bg.node << CAN_CODEC_CMD_BITS, CAN_CODEC_NODE_MASK);

    servo_isr_t *z = &g_isr;
    z->act = g_bg.rt;
    g_sh.shadow = g_bg.rt;
    if (smrc_arx_init(&z->smc, &z->act.smc, g_smc_store, SERVO_SMC_FLOATS) != SERVO_OK ||
        smrc_arx_init(&z->trk, &z->act.trk, g_trk_store, SERVO_TRK_FLOATS) != SERVO_OK) {
        boot_faults = (uint16_t)(boot_faults | SERVO_FAULT_PARAM_CRC); /* defaults are always admissible */
    }
    band_monitor_init(&z->band, z->act.band_m);
    dist_meter_init(&z->meter, z->act.meter_window);
    z->lag = 1;
    z->state = SERVO_STATE_DISABLED;
    if (boot_faults != 0u) {
        servo_fault(z, boot_faults);
    }
    servo_publish(z);
}
