/* SPDX-License-Identifier: MIT */
/* Derivations from the parameters: no HAL; pure but for the design step's memo (background). */
#include "servo/app/servo_derive.h"

#include <math.h>

#include "servo/app/trk_ref.h"
#include "servo/fmath.h"
#include "servo/servo_config.h"
#include "servo/smc_bounds.h"

#define SERVO_DERIVE_N_TOL_REL 2.0e-5f /* 1/(f Ts) within 20 ppm of an integer */
#define SERVO_DERIVE_TICKS_SAT 2000000000
#define SERVO_DERIVE_BRAKE_S 0.05f /* feedback-loss stop: zero command, amplifier on */

int32_t servo_derive_rate_hz(const servo_params_t *p, int32_t nominal_hz)
{
    const int32_t rate = (p->ctrl_rate_hz > 0) ? p->ctrl_rate_hz : nominal_hz;
    return (rate > 0) ? rate : 100;
}

int32_t servo_derive_ticks(float seconds, float ts_s)
{
    const float t = seconds / ts_s + 0.5f;
    return (t >= 2.0e9f) ? SERVO_DERIVE_TICKS_SAT : (int32_t)t;
}

int32_t servo_derive_timeout_ticks(float seconds, float ts_s)
{
    if (!(seconds > 0.0f)) {
        return 0;
    }
    const int32_t t = servo_derive_ticks(seconds, ts_s);
    return (t < 1) ? 1 : t; /* a non-zero timeout never rounds to "off" */
}

float servo_derive_band(const servo_params_t *p, float big_delta_mm)
{
    const reaching_law_t law = {p->rho, p->eps_mm, p->delta_mm};
    smc_bounds_t b;
    return (smc_bounds_compute(&law, big_delta_mm, &b) == SERVO_OK) ? b.qsm : 0.0f;
}

/* Largest c with (float)c * res <= mm (smallest with >= mm when low); |mm / res| <= 2^24. */
static int32_t servo_derive_count_at(float mm, float res, int32_t low)
{
    int32_t c = (int32_t)(mm / res); /* truncation: within a count or two of the answer */
    for (int32_t i = 0; i < 8; ++i) { /* mm / res is within an ulp (<= 2 counts) of exact */
        if (low != 0) {
            if ((float)c * res < mm) {
                c += 1;
            } else if ((float)(c - 1) * res >= mm) {
                c -= 1;
            } else {
                /* c is the answer */
            }
        } else {
            if ((float)c * res > mm) {
                c -= 1;
            } else if ((float)(c + 1) * res <= mm) {
                c += 1;
            } else {
                /* c is the answer */
            }
        }
    }
    return c;
}

void servo_derive_limit_counts(const servo_params_t *p, int32_t *min_counts, int32_t *max_counts)
{
    *min_counts = servo_derive_count_at(p->pos_min_mm, p->enc_mm_per_count, 1);
    *max_counts = servo_derive_count_at(p->pos_max_mm, p->enc_mm_per_count, 0);
}

float servo_derive_limit_guard_mm(const servo_params_t *p, const servo_form_t *form)
{
    const float band = servo_derive_band(p, p->big_delta1_mm);
    const float g = (form != NULL && form->use_pp != 0)
                        ? smrc_pp_e_bound_lag1(&form->design, band, p->big_delta1_mm)
                        : band / (1.0f - fabsf(p->c1));
    return (g < p->follow_err_max_mm) ? g : p->follow_err_max_mm;
}

/* The guarded limit in counts, clamped to the counts a float holds exactly (params.h). */
static int32_t servo_derive_trip_count(float mm, float res, int32_t low)
{
    const float lim = PARAMS_COUNTS_MAX * res;
    const float c = (mm > lim) ? lim : ((mm < -lim) ? -lim : mm);
    return servo_derive_count_at(c, res, low);
}

/* The model of p in smrc_pp's convention. A zero last coefficient past order 2 lowers the order
 * (model_na = 3 with a3 = 0 is the same model as model_na = 2, and the design refuses a leading
 * zero as a shared root): an order is raised one SET_PARAM at a time (model_na, then a3), and the
 * orders 1 and 2 stay as given (ARX(2,2) keeps its meaning for law (18)). */
static void servo_derive_model(const servo_params_t *p, smrc_pp_model_t *m)
{
    m->a[0] = p->a1;
    m->a[1] = p->a2;
    m->a[2] = p->a3;
    m->a[3] = p->a4;
    m->b[0] = p->b1;
    m->b[1] = p->b2;
    m->b[2] = p->b3;
    m->b[3] = p->b4;
    int32_t na = p->model_na;
    int32_t nb = p->model_nb;
    while (na > 2 && m->a[na - 1] == 0.0f) {
        na -= 1;
    }
    while (nb > 2 && m->b[nb - 1] == 0.0f) {
        nb -= 1;
    }
    m->na = na;
    m->nb = nb;
}

/* The model is ARX(2,2) (orders as servo_derive_model takes them). */
static int32_t servo_derive_arx22(const servo_params_t *p)
{
    smrc_pp_model_t m;
    servo_derive_model(p, &m);
    return (m.na == 2 && m.nb == 2) ? 1 : 0;
}

/* ARX(2,2) where the design's verdict is use_arx by its documented rule (smrc_pp_design.h: the
 * zero -b2/b1 inside SMRC_PP_ARX_RADIUS, the paper's operating point and its neighbours): taken
 * here without running the design (app.DrivePpForm checks the two agree). */
static int32_t servo_derive_arx_cancelled(const servo_params_t *p)
{
    if (servo_derive_arx22(p) == 0) {
        return 0;
    }
    return (fabsf(p->b2) < SMRC_PP_ARX_RADIUS * fabsf(p->b1)) ? 1 : 0;
}

/* The design step's last input and result (background context only: the one caller of the
 * design). A parameter set is checked (servo_derive_check) and then derived (servo_derive) with
 * the same model, rate and spec, and most parameter writes (limits, gains, the profile) leave
 * them unchanged: the memo runs the design once for all of those. The inputs compare equal
 * value by value (==: a NaN never does, so it is designed, and refused, each time); the design
 * is a function of those values, so the memo gives what the design would. */
static uint32_t g_design_runs;

/* Background: a and b equal value by value. */
static bool servo_derive_same_input(const smrc_pp_model_t *a, const smrc_pp_model_t *b)
{
    bool same = (a->na == b->na) && (a->nb == b->nb);
    for (int32_t i = 0; i < SMRC_PP_ORDER_MAX; ++i) {
        same = same && (a->a[i] == b->a[i]) && (a->b[i] == b->b[i]);
    }
    return same;
}

/* Background. */
static servo_err_t servo_derive_design(const smrc_pp_model_t *m, float ts, const smrc_pp_spec_t *spec,
                                       smrc_pp_design_t *out)
{
    static struct {
        int32_t valid;
        smrc_pp_model_t m;
        float ts;
        smrc_pp_spec_t spec;
        servo_err_t err;
        smrc_pp_design_t d;
    } memo;
    const smrc_pp_spec_t *ms = &memo.spec;
    const bool same = (memo.valid != 0) && servo_derive_same_input(&memo.m, m) &&
                      (memo.ts == ts) && (ms->pole_hz == spec->pole_hz) &&
                      (ms->cancel_radius == spec->cancel_radius) &&
                      (ms->extra_at_pole == spec->extra_at_pole) && (ms->q_filter == spec->q_filter);
    if (!same) {
        memo.m = *m;
        memo.ts = ts;
        memo.spec = *spec;
        memo.err = smrc_pp_design(m, ts, spec, &memo.d);
        memo.valid = 1;
        ++g_design_runs;
    }
    if (memo.err == SERVO_OK) {
        *out = memo.d;
    }
    return memo.err;
}

/* Background. */
uint32_t servo_derive_design_runs(void)
{
    return g_design_runs;
}

servo_err_t servo_derive_form(const servo_params_t *p, int32_t rate_hz, servo_form_t *out)
{
    const float ts = 1.0f / (float)rate_hz;
    if (!(p->sliding_pole_hz >= 0.0f) || !(p->sliding_pole_hz < 0.5f * (float)rate_hz)) {
        return SERVO_E_RANGE;
    }
    if (p->law_form == 1) {
        if (servo_derive_arx22(p) == 0) {
            return SERVO_E_RANGE;
        }
        /* (18) cancels the zero -b2/b1: on or outside the unit circle u diverges. */
        if (!(fabsf(p->b2) < fabsf(p->b1))) {
            return SERVO_E_UNSTABLE;
        }
        out->use_pp = 0;
        return SERVO_OK;
    }
    if (p->law_form == 0 && servo_derive_arx_cancelled(p) != 0) {
        /* The design's verdict for this model is use_arx whatever the pole and the Q filter:
         * law (18) as always, without the design's cost (the paper's operating point runs no
         * design, at every rate). */
        out->use_pp = 0;
        return SERVO_OK;
    }
    smrc_pp_model_t m;
    servo_derive_model(p, &m);
    smrc_pp_spec_t spec;
    smrc_pp_spec_default(&spec);
    spec.pole_hz = p->sliding_pole_hz;
    /* q_filter 0 (off: the paper's law (18)) lets the design choose for smrc_pp. */
    spec.q_filter = (p->q_filter == (int32_t)SMRC_Q_OFF) ? (int32_t)SMRC_PP_Q_AUTO : p->q_filter;
    const servo_err_t err = servo_derive_design(&m, ts, &spec, &out->design);
    if (err != SERVO_OK) {
        return err;
    }
    /* law_form 2, or 0 where the zero is not cancelled (use_arx 0 then; should the design still
     * say use_arx, its verdict is taken). */
    out->use_pp = (p->law_form == 0 && out->design.use_arx != 0) ? 0 : 1;
    return SERVO_OK;
}

/* The S-curve's averaging window at ts must fit the profile's ring. */
static servo_err_t servo_derive_check_window(const servo_params_t *p, float ts)
{
    const int32_t m = servo_derive_ticks(p->move_jerk_time_s, ts);
    return (m <= MOVE_PROFILE_MA_MAX) ? SERVO_OK : SERVO_E_RANGE;
}

servo_err_t servo_derive_check(const servo_params_t *p, int32_t rate_hz)
{
    const servo_err_t err = servo_derive_check_window(p, 1.0f / (float)rate_hz);
    if (err != SERVO_OK) {
        return err;
    }
    servo_form_t form;
    return servo_derive_form(p, rate_hz, &form);
}

/* The law for parameters p: the SMC (for_trk 0: N = 1, d1*, no period memory) or the tracking
 * law (N + frac_q8 / 256 read by cubic interpolation, with p's Q filter; N = 1 without a path: the
 * Q filter waits for one). */
static void servo_derive_law(const servo_params_t *p, int32_t for_trk, int32_t n, int32_t frac_q8,
                             smrc_arx_config_t *c)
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
    c->gains.period_frac = (float)frac_q8 / (float)TRK_REF_SUB; /* exact: k / 2^8 */
    c->gains.q_filter = (for_trk != 0 && n > 1) ? p->q_filter : (int32_t)SMRC_Q_OFF;
    /* Cubic: with a Q filter the linear read's droop at the harmonics costs 1.6x at 0.3 Hz, the
     * cubic's 1.3x (README, Q-filter benchmark). Unused for a whole period. */
    c->gains.interp = (int32_t)SMRC_INTERP_CUBIC;
}

/* smrc_pp for parameters p and design d: the model, the design's surfaces, and the gains of
 * servo_derive_law but the design's Q filter (checked or chosen by it) on the tracking law. */
static void servo_derive_pp_law(const servo_params_t *p, const smrc_pp_design_t *d, int32_t for_trk,
                                int32_t n, int32_t frac_q8, smrc_pp_config_t *c)
{
    smrc_arx_config_t arx;
    servo_derive_law(p, for_trk, n, frac_q8, &arx);
    smrc_pp_model_t m;
    servo_derive_model(p, &m);
    smrc_pp_config_make(&m, d, &arx.gains, c);
    c->gains.q_filter = (for_trk != 0 && n > 1) ? d->q_filter : (int32_t)SMRC_Q_OFF;
}

servo_err_t servo_derive_tracking(const servo_params_t *p, int32_t rate_hz, float amp_mm, float f_hz,
                                  float offset_mm, servo_trk_req_t *out)
{
    if (!fmath_is_finite(amp_mm) || !fmath_is_finite(f_hz) || !fmath_is_finite(offset_mm)) {
        return SERVO_E_NOT_FINITE;
    }
    if (!(amp_mm >= 0.0f) || !(f_hz > 0.0f)) {
        return SERVO_E_RANGE;
    }
    const float ts = 1.0f / (float)rate_hz;
    const float nf = 1.0f / (f_hz * ts);
    if (!fmath_is_finite(nf) || nf > (float)SERVO_N_MAX + 0.5f || nf < 1.5f) {
        return SERVO_E_N_RANGE;
    }
    int32_t n = (int32_t)(nf + 0.5f);
    int32_t frac_q8 = 0;
    if (fabsf(nf - (float)n) > SERVO_DERIVE_N_TOL_REL * nf) {
        /* Not a whole number of ticks: N to 1/256 tick (256 N <= 2^22 is exact in float). */
        const float n_sub_f = (nf * (float)TRK_REF_SUB) + 0.5f;
        const int32_t n_sub = (int32_t)n_sub_f;
        n = n_sub / TRK_REF_SUB;
        frac_q8 = n_sub - (n * TRK_REF_SUB);
    }
    servo_form_t form;
    const servo_err_t ferr = servo_derive_form(p, rate_hz, &form);
    if (ferr != SERVO_OK) {
        return ferr;
    }
    servo_err_t lerr = SERVO_OK;
    if (form.use_pp != 0) {
        smrc_pp_config_t pp;
        servo_derive_pp_law(p, &form.design, 1, n, frac_q8, &pp);
        lerr = smrc_pp_validate(&pp, SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX);
    } else {
        smrc_arx_config_t law;
        servo_derive_law(p, 1, n, frac_q8, &law);
        lerr = smrc_arx_validate(&law, SERVO_N_MAX + SMRC_PERIOD_EXTRA_MAX);
    }
    if (lerr != SERVO_OK) {
        return SERVO_E_N_RANGE; /* N too short for the Q filter's window */
    }
    const trk_path_t path = {offset_mm, amp_mm, n, frac_q8};
    const servo_err_t err = trk_ref_path_fits(&path, ts, p->move_v_max_mm_s, p->move_a_max_mm_s2,
                                              p->pos_min_mm, p->pos_max_mm);
    if (err != SERVO_OK) {
        return (err == SERVO_E_N_RANGE) ? SERVO_E_N_RANGE : SERVO_E_RANGE;
    }
    /* Leaving the path (quick stop, HOLD, MOVE_TO) from any sample must come to rest inside. */
    const float reach = trk_ref_stop_reach(&path, ts, p->move_a_max_mm_s2, servo_derive_ticks(p->move_jerk_time_s, ts));
    if (!(reach >= 0.0f) || !(offset_mm - reach >= p->pos_min_mm) || !(offset_mm + reach <= p->pos_max_mm)) {
        return SERVO_E_RANGE;
    }
    out->ready = 1;
    out->amp_mm = amp_mm;
    out->offset_mm = offset_mm;
    out->freq_hz = f_hz;
    out->n = n;
    out->frac_q8 = frac_q8;
    return SERVO_OK;
}

void servo_derive(const servo_params_t *p, const servo_trk_req_t *trk, int32_t rate_hz, servo_rt_t *rt)
{
    rt->rate_hz = rate_hz;
    rt->ts_s = 1.0f / (float)rate_hz;
    servo_derive_law(p, 0, 1, 0, &rt->smc);
    servo_derive_law(p, 1, (trk->ready != 0) ? trk->n : 1, (trk->ready != 0) ? trk->frac_q8 : 0,
                     &rt->trk);
    static const smrc_pp_config_t k_pp_none;
    servo_form_t form;
    if (servo_derive_form(p, rate_hz, &form) != SERVO_OK) {
        form.use_pp = 0; /* not for parameters that passed servo_derive_check */
    }
    rt->use_pp = form.use_pp;
    rt->smc_pp = k_pp_none;
    rt->trk_pp = k_pp_none;
    if (form.use_pp != 0) {
        servo_derive_pp_law(p, &form.design, 0, 1, 0, &rt->smc_pp);
        servo_derive_pp_law(p, &form.design, 1, (trk->ready != 0) ? trk->n : 1,
                            (trk->ready != 0) ? trk->frac_q8 : 0, &rt->trk_pp);
    }
    rt->cmd_limit_v = p->cmd_limit_v;
    rt->mm_per_count = p->enc_mm_per_count;
    servo_derive_limit_counts(p, &rt->pos_min_counts, &rt->pos_max_counts);
    const float guard = servo_derive_limit_guard_mm(p, &form);
    rt->trip_min_counts = servo_derive_trip_count(p->pos_min_mm - guard, p->enc_mm_per_count, 1);
    rt->trip_max_counts = servo_derive_trip_count(p->pos_max_mm + guard, p->enc_mm_per_count, 0);
    rt->pos_min_mm = p->pos_min_mm;
    rt->pos_max_mm = p->pos_max_mm;
    rt->prof.v_max_mm_s = p->move_v_max_mm_s;
    rt->prof.a_max_mm_s2 = p->move_a_max_mm_s2;
    rt->prof.ma_len = servo_derive_ticks(p->move_jerk_time_s, rt->ts_s);
    rt->prof.ts_s = rt->ts_s;
    rt->follow_max_mm = p->follow_err_max_mm;
    rt->follow_ticks = servo_derive_ticks(p->follow_err_time_s, rt->ts_s);
    /* One tick at the axis' top speed, plus a count of quantisation. */
    rt->enc_jump_counts = servo_derive_ticks(p->enc_v_max_mm_s * rt->ts_s / p->enc_mm_per_count, 1.0f) + 1;
    rt->host_timeout_ticks = servo_derive_timeout_ticks(p->host_timeout_s, rt->ts_s);
    rt->band_smc_mm = servo_derive_band(p, p->big_delta1_mm);
    rt->band_trk_mm = servo_derive_band(p, p->big_delta_mm);
    rt->band_m = p->band_m;
    rt->meter_window = (trk->ready != 0) ? trk->n : rate_hz;
    rt->trk_req = *trk;
    rt->stall_travel_mm = p->stall_travel_mm;
    rt->brake_ticks = servo_derive_timeout_ticks(SERVO_DERIVE_BRAKE_S, rt->ts_s);
    excite_cfg_default(&rt->excite, rate_hz); /* the background then puts EXCITE_CFG's in */
    if (trk->ready == 0) {
        rt->trk_req.n = 1;
    }
}
