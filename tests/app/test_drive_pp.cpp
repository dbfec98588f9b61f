// SPDX-License-Identifier: MIT
// The drive runs the design step (smrc_pp_design) on every candidate parameter set and the law it
// selects: law (18) (smrc_arx) at the paper's operating point, smrc_pp where (18) diverges (the
// 6 kg axis' zero outside the unit circle), on the host board's plants.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "app_test_util.h"

extern "C" {
#include "board_host/host_hal.h"
#include "servo/app/params.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_derive.h"
#include "sim/plants.h"
}

using namespace apptest;

namespace {

// ARX(2,2) identified on the pmslm axis with mass_kg = 6 at 100 Hz: zero -b2/b1 = -1.06.
constexpr float kA1 = -0.825f, kA2 = -0.1744f, kB1 = 0.3832f, kB2 = 0.4059f;

class DrivePp : public ::testing::Test {
protected:
    void TearDown() override { sim_plant_pmslm_params(nullptr); } // later opens: the default axis

    void boot(const char *plant, int32_t nominal_hz = 100)
    {
        ASSERT_EQ(sim_plant_open(plant, &plant_), 0);
        host_hal_nvm_erase();
        host_hal_reset(&plant_, 0.0, 0.005, nominal_hz);
        servo_init();
        run(1);
    }

    /** Ticks as a host would run them: a KEEPALIVE every 10 ticks. */
    void run(int n)
    {
        for (int i = 0; i < n; ++i) {
            if ((host_hal_ticks() % 10) == 0) {
                const hal_can_frame_t k = simple(CAN_CMD_KEEPALIVE);
                host_hal_can_inject(&k);
            }
            servo_isr();
            trace_.push_back(status());
            host_hal_step_plant();
            servo_poll();
            hal_can_frame_t f;
            while (host_hal_can_take(&f)) {
                tx_.push_back(f);
            }
        }
    }

    int reason(const hal_can_frame_t &f)
    {
        const size_t mark = tx_.size();
        host_hal_can_inject(&f);
        run(3);
        const auto r = replies(std::vector<hal_can_frame_t>(tx_.begin() + (long)mark, tx_.end()));
        EXPECT_EQ(r.size(), 1u);
        return r.empty() ? -1 : r[0].reason;
    }

    int set_f(const char *name, float v) { return reason(set_param_f((uint16_t)param_index(name), v)); }
    int set_i(const char *name, int32_t v) { return reason(set_param_i((uint16_t)param_index(name), v)); }

    void set_model(float a1, float a2, float b1, float b2)
    {
        ASSERT_EQ(set_f("a1", a1), SERVO_OK);
        ASSERT_EQ(set_f("a2", a2), SERVO_OK);
        ASSERT_EQ(set_f("b1", b1), SERVO_OK);
        ASSERT_EQ(set_f("b2", b2), SERVO_OK);
    }

    /** The pmslm axis with a 6 kg carriage and its identified ARX(2,2) model (smrc_pp). */
    void boot_heavy_axis()
    {
        pmslm_params_t axis;
        pmslm_params_default(&axis);
        char err[256] = "";
        ASSERT_EQ(0, pmslm_params_set(&axis, "mass_kg=6", err, sizeof err)) << err;
        sim_plant_pmslm_params(&axis);
        boot("pmslm");
        set_model(kA1, kA2, kB1, kB2);
        run(2);
    }
    /** The form the interrupt runs (the configuration it took at its last swap). */
    int32_t use_pp() const { return g_servo_bg.rt.use_pp; }

    /** ENABLE, move to target_mm and wait for MOVE_DONE (at most max_ticks). */
    void move_and_settle(float target_mm, int max_ticks)
    {
        ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
        ASSERT_EQ(reason(move_to(target_mm)), SERVO_OK);
        int k = 0;
        while (k < max_ticks && (trace_.back().flags & SERVO_FLAG_MOVE_DONE) == 0u) {
            run(1);
            ++k;
        }
        ASSERT_NE(trace_.back().flags & SERVO_FLAG_MOVE_DONE, 0u) << "no MOVE_DONE in " << max_ticks << " ticks";
        EXPECT_EQ(trace_.back().faults, 0u);
        run(50);
        EXPECT_NEAR(trace_.back().pos_mm, target_mm, 0.02f);
    }

    struct TrackResult {
        float e_max, e_rms;
        int32_t lag;
        bool smrc;
    };

    /** SET_TRACKING, TRACKING for ticks; the error over the last n_last ticks. */
    TrackResult track(float amp_mm, float f_hz, int ticks, int n_last)
    {
        TrackResult r{0.0f, 0.0f, 0, false};
        EXPECT_EQ(reason(set_tracking(amp_mm, f_hz)), SERVO_OK);
        EXPECT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
        run(ticks);
        double sum = 0.0;
        for (size_t k = trace_.size() - (size_t)n_last; k < trace_.size(); ++k) {
            r.e_max = std::max(r.e_max, std::fabs(trace_[k].err_mm));
            sum += (double)trace_[k].err_mm * trace_[k].err_mm;
        }
        r.e_rms = (float)std::sqrt(sum / n_last);
        r.lag = trace_.back().lag;
        r.smrc = (trace_.back().flags & SERVO_FLAG_SMRC) != 0u;
        EXPECT_EQ(trace_.back().state, SERVO_STATE_TRACKING);
        EXPECT_EQ(trace_.back().faults, 0u);
        return r;
    }

    plant_t plant_{};
    std::vector<servo_status_t> trace_;
    std::vector<hal_can_frame_t> tx_;
};

// Defaults: the design runs and says use_arx (the paper's zero -0.383 is cancelled): law (18),
// smrc_arx, configured exactly as before (servo_derive_law). That the (18) traces are unchanged bit
// for bit is what tests/paper (paper.*), the PIL trace comparisons (pil.*) and
// app.drive_replay's session check; here the form and the law's own instance are checked.
TEST_F(DrivePp, DefaultsKeepLaw18)
{
    boot("paper");
    servo_params_t p;
    params_defaults(&p);
    EXPECT_EQ(p.model_na, 2);
    EXPECT_EQ(p.model_nb, 2);
    EXPECT_EQ(p.law_form, 0);
    servo_form_t form{};
    ASSERT_EQ(servo_derive_form(&p, 100, &form), SERVO_OK);
    EXPECT_EQ(form.use_pp, 0);
    EXPECT_EQ(use_pp(), 0);
    // What the design itself says for the paper's model (the drive applies its rule directly).
    smrc_pp_model_t m{2, 2, {p.a1, p.a2, 0.0f, 0.0f}, {p.b1, p.b2, 0.0f, 0.0f}};
    smrc_pp_spec_t spec;
    smrc_pp_spec_default(&spec);
    smrc_pp_design_t d{};
    ASSERT_EQ(smrc_pp_design(&m, 0.01f, &spec, &d), SERVO_OK);
    EXPECT_EQ(d.use_arx, 1);
    EXPECT_EQ(servo_derive_limit_guard_mm(&p, &form), servo_derive_limit_guard_mm(&p, nullptr));
    move_and_settle(20.0f, 500);
    const TrackResult r = track(20.0f, 0.25f, 400 * 3 + 100, 400);
    std::printf("law (18), paper plant, 20 mm at 0.25 Hz: |e| max %.4f mm, RMS %.4f mm, lag %d\n",
                (double)r.e_max, (double)r.e_rms, (int)r.lag);
    EXPECT_TRUE(r.smrc);
    EXPECT_EQ(r.lag, 400);
    EXPECT_EQ(use_pp(), 0);
}

// law_form 0 decides use_arx from the design's documented rule (|b2/b1| < SMRC_PP_ARX_RADIUS)
// without running the design: the two agree over zeros -b2/b1 from -1.5 to 1.5 at 100 Hz and
// 10 kHz.
TEST(DrivePpForm, Law18VerdictAgreesWithTheDesign)
{
    // Zeros either side of the radius, both signs; a refused design costs up to 0.5 s on the
    // host (the auto pole's search), so the grid stays short.
    const float zeros[] = {-1.2f, -1.06f, -0.7f, -0.5001f, -0.4999f, -0.383f, -0.2f, 0.0f,
                           0.2f, 0.4999f, 0.5001f, 0.7f, 1.06f};
    for (const int32_t rate : {100, 10000}) {
        int n_arx = 0;
        int n_pp = 0;
        int n_refused = 0;
        for (const float z : zeros) {
            if (rate != 100 && std::fabs(std::fabs(z) - 0.5f) > 0.01f) {
                continue; // at 10 kHz the boundary only
            }
            servo_params_t p;
            params_defaults(&p);
            p.b2 = -z * p.b1;
            servo_form_t form{};
            const servo_err_t err = servo_derive_form(&p, rate, &form);
            smrc_pp_model_t m{2, 2, {p.a1, p.a2, 0.0f, 0.0f}, {p.b1, p.b2, 0.0f, 0.0f}};
            smrc_pp_spec_t spec;
            smrc_pp_spec_default(&spec);
            smrc_pp_design_t d{};
            const servo_err_t derr = smrc_pp_design(&m, 1.0f / (float)rate, &spec, &d);
            if (derr == SERVO_OK && d.use_arx != 0) {
                EXPECT_EQ(err, SERVO_OK) << z;
                EXPECT_EQ(form.use_pp, 0) << "zero " << z << " at " << rate << " Hz";
                ++n_arx;
            } else if (derr == SERVO_OK) {
                EXPECT_EQ(err, SERVO_OK) << z;
                EXPECT_EQ(form.use_pp, 1) << "zero " << z << " at " << rate << " Hz";
                ++n_pp;
            } else if (std::fabs(p.b2) < SMRC_PP_ARX_RADIUS * std::fabs(p.b1)) {
                // (18)'s domain, but the design refuses smrc_pp: law (18) runs as it always did.
                EXPECT_EQ(err, SERVO_OK) << z;
                EXPECT_EQ(form.use_pp, 0) << z;
                ++n_refused;
            } else {
                EXPECT_EQ(err, derr) << "zero " << z << ": the design's reason";
                ++n_refused;
            }
        }
        std::printf("%ld Hz: %d law (18), %d smrc_pp, %d design refused\n", (long)rate, n_arx, n_pp,
                    n_refused);
        EXPECT_GE(n_arx, 2) << rate;
        EXPECT_GE(n_pp, 2) << rate;
    }
}

// The 6 kg axis: ARX(2,2) with its zero outside the unit circle. Derive picks smrc_pp; a move and a
// tracking run on the pmslm plant with that mass complete with the SMRC engaged and no fault.
TEST_F(DrivePp, HeavyAxisRunsSmrcPp)
{
    boot_heavy_axis();
    EXPECT_EQ(use_pp(), 1);
    servo_form_t form{};
    ASSERT_EQ(servo_derive_form(servo_get_params(), 100, &form), SERVO_OK);
    std::printf("6 kg axis design: pole %.2f Hz, Q filter %d, max|QH| %.3f, ||QH||_1 %.3f, guard %.4f mm\n",
                (double)form.design.pole_hz, (int)form.design.q_filter, (double)form.design.learn,
                (double)form.design.h1, (double)servo_derive_limit_guard_mm(servo_get_params(), &form));
    EXPECT_EQ(form.use_pp, 1);
    EXPECT_EQ(form.design.use_arx, 0);
    move_and_settle(20.0f, 800);
    const TrackResult r = track(10.0f, 0.5f, 200 * 6, 200);
    std::printf("smrc_pp, pmslm 6 kg, 10 mm at 0.5 Hz: |e| max %.4f mm, RMS %.4f mm (last period), lag %d\n",
                (double)r.e_max, (double)r.e_rms, (int)r.lag);
    EXPECT_TRUE(r.smrc);
    EXPECT_EQ(r.lag, 200);
    EXPECT_LT(r.e_max, 0.5f);
    EXPECT_EQ(trace_.back().trk_n, 200);
}

// Issue 19: smrc_pp's two instances, as law (18)'s, record only while they run; the tracking
// instance is seeded when TRACKING begins again (two samples and its short history), marked, and
// engages lag N after a full period on the path and its history, tracking as well as the first
// time. The 6 kg axis (smrc_pp, the design's Q filter), 10 mm at 0.5 Hz (N = 200).
TEST_F(DrivePp, TheTrackingInstanceRecordsOnlyWhileItRunsAndIsSeededWhenItRunsAgain)
{
    boot_heavy_axis();
    ASSERT_EQ(use_pp(), 1);
    move_and_settle(20.0f, 800);
    const TrackResult first = track(10.0f, 0.5f, 200 * 6, 200);
    ASSERT_TRUE(first.smrc);
    servo_form_t form{};
    ASSERT_EQ(servo_derive_form(servo_get_params(), 100, &form), SERVO_OK);
    int32_t min_n = 0;
    int32_t extra = 0;
    ASSERT_EQ(smrc_period_check(form.design.q_filter, 0.0f, SMRC_INTERP_CUBIC, &min_n, &extra), SERVO_OK);
    ASSERT_EQ(trace_.back().trk_history, 200 + 1 + extra) << "the ring full (N + 1 + the Q filter's reach)";
    const int32_t full = trace_.back().trk_history;
    ASSERT_EQ(reason(move_to(20.0f)), SERVO_OK);
    run(100);
    ASSERT_EQ(trace_.back().state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(trace_.back().trk_history, full) << "not recorded while it does not run, nor cleared";
    const hal_can_frame_t f = set_mode(SERVO_STATE_TRACKING);
    host_hal_can_inject(&f);
    const size_t mark = trace_.size();
    run(5);
    // Tick mark runs before the poll that posts the command; tick mark + 1 takes it (TRACKING,
    // the switch pending), mark + 2 completes it with the seed, mark + 3 is the instance's first
    // step (issue 19's two-tick TRACK).
    const size_t j = mark + 1;
    EXPECT_EQ(trace_[j - 1].state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(trace_[j].state, SERVO_STATE_TRACKING);
    EXPECT_EQ(trace_[j].trk_history, full) << "not yet: the switch is pending";
    EXPECT_EQ(trace_[j + 1].trk_history, 2) << "two seeded samples";
    EXPECT_EQ(trace_[j + 2].trk_history, 3) << "and the first tracking tick's own";
    run(200 * 6);
    double sum = 0.0;
    float e_max = 0.0f;
    for (size_t k = trace_.size() - 200; k < trace_.size(); ++k) {
        e_max = std::max(e_max, std::fabs(trace_[k].err_mm));
        sum += (double)trace_[k].err_mm * trace_[k].err_mm;
    }
    const float e_rms = (float)std::sqrt(sum / 200.0);
    std::printf("smrc_pp, 6 kg, tracking again: |e| max %.4f mm, RMS %.4f mm (first time %.4f, %.4f)\n",
                (double)e_max, (double)e_rms, (double)first.e_max, (double)first.e_rms);
    EXPECT_NE(trace_.back().flags & SERVO_FLAG_SMRC, 0u);
    EXPECT_EQ(trace_.back().lag, 200);
    EXPECT_EQ(trace_.back().faults, 0u);
    // As well as the first time: within 10 % (+ one count) of its last period's error, which the
    // same ring length and the same period memory rebuilt from the path give.
    EXPECT_LT(e_max, 1.1f * first.e_max + 0.005f);
    EXPECT_LT(e_rms, 1.1f * first.e_rms + 0.005f);
}

// law_form 1 forces (18): refused for the zero outside the unit circle (u would diverge), and
// nothing changes. law_form 2 runs smrc_pp on the paper's model.
TEST_F(DrivePp, LawFormOneRefusesAnOutsideZeroAndTwoForcesSmrcPp)
{
    boot("paper");
    set_model(kA1, kA2, kB1, kB2);
    const servo_params_t before = *servo_get_params();
    EXPECT_EQ(set_i("law_form", 1), SERVO_E_UNSTABLE);
    EXPECT_EQ(std::memcmp(&before, servo_get_params(), sizeof before), 0);
    EXPECT_EQ(use_pp(), 1);
    // The paper's model again: law_form 1 accepted ((18)), law_form 2 runs smrc_pp.
    set_model(-0.8699f, -0.1301f, 0.5099f, 0.1952f);
    run(2);
    EXPECT_EQ(use_pp(), 0);
    ASSERT_EQ(set_i("law_form", 1), SERVO_OK);
    run(2);
    EXPECT_EQ(use_pp(), 0);
    ASSERT_EQ(set_i("law_form", 2), SERVO_OK);
    run(2);
    EXPECT_EQ(use_pp(), 1);
    move_and_settle(20.0f, 500);
    const TrackResult r = track(20.0f, 0.25f, 400 * 3 + 100, 400);
    std::printf("smrc_pp forced, paper plant, 20 mm at 0.25 Hz: |e| max %.4f mm, RMS %.4f mm, lag %d\n",
                (double)r.e_max, (double)r.e_rms, (int)r.lag);
    EXPECT_TRUE(r.smrc);
    EXPECT_EQ(r.lag, 400);
    EXPECT_LT(r.e_max, 0.05f);
    // Not while enabled: the form follows DISABLED_ONLY parameters.
    EXPECT_EQ(set_i("law_form", 0), SERVO_E_STATE);
}

// Refusals change nothing; an ARX(3,2) model is accepted and runs smrc_pp.
TEST_F(DrivePp, RefusedModelsChangeNothing)
{
    boot("paper");
    const servo_params_t before = *servo_get_params();
    const auto unchanged = [&](const char *what) {
        EXPECT_EQ(std::memcmp(&before, servo_get_params(), sizeof before), 0) << what;
        EXPECT_EQ(use_pp(), 0) << what;
    };
    // b2 = -b1: B = b1 (1 - q^-1) shares the root 1 with A (1 - q^-1).
    EXPECT_EQ(set_f("b2", -0.5099f), SERVO_E_UNCONTROLLABLE);
    unchanged("uncontrollable");
    EXPECT_EQ(set_f("a3", 0.01f), SERVO_E_RANGE) << "a3 beyond model_na = 2";
    unchanged("a3");
    EXPECT_EQ(set_f("b3", 0.01f), SERVO_E_RANGE) << "b3 beyond model_nb = 2";
    unchanged("b3");
    EXPECT_EQ(set_i("model_na", 1), SERVO_E_RANGE) << "a2 != 0 beyond model_na = 1";
    unchanged("na 1");
    EXPECT_EQ(set_i("model_na", 5), SERVO_E_RANGE);
    unchanged("na 5");
    EXPECT_EQ(set_f("sliding_pole_hz", 50.0f), SERVO_E_RANGE) << "half the 100 Hz rate";
    unchanged("pole at Nyquist");
    EXPECT_EQ(set_f("sliding_pole_hz", 75.0f), SERVO_E_RANGE);
    unchanged("pole above Nyquist");
    EXPECT_EQ(set_i("law_form", 3), SERVO_E_RANGE);
    unchanged("law_form 3");
    // ARX(3,2): accepted, smrc_pp (use_arx needs ARX(2,2)).
    ASSERT_EQ(set_i("model_na", 3), SERVO_OK);
    ASSERT_EQ(set_f("a3", 0.01f), SERVO_OK);
    run(2);
    EXPECT_EQ(use_pp(), 1);
    EXPECT_EQ(servo_get_params()->a3, 0.01f);
    EXPECT_EQ(g_servo_bg.rt.smc_pp.na, 3);
    EXPECT_EQ(g_servo_bg.rt.smc_pp.a[2], 0.01f);
    // A requested pole below Nyquist is taken.
    ASSERT_EQ(set_f("sliding_pole_hz", 20.0f), SERVO_OK);
    move_and_settle(10.0f, 500);
}

// Every rate: the longest path, N = SERVO_N_MAX (1 kHz: 0.1 Hz; 10 kHz: 1 Hz), is accepted for
// smrc_pp and engages lag N after one period on the path (plus the law's engagement margin:
// the filtered read's extra samples and SMRC_PP_HIST). About 11000 ticks per rate.
TEST_F(DrivePp, LongestPathEngagesAtEveryRate)
{
    for (const int32_t rate : {1000, 10000}) {
        trace_.clear();
        boot("paper");
        ASSERT_EQ(set_i("law_form", 2), SERVO_OK);
        ASSERT_EQ(set_i("ctrl_rate_hz", rate), SERVO_OK) << rate;
        run(2);
        ASSERT_EQ(host_hal_rate_hz(), rate);
        ASSERT_EQ(use_pp(), 1);
        const float f = (float)rate / (float)SERVO_N_MAX;
        ASSERT_EQ(reason(set_tracking(2.0f, f)), SERVO_OK) << rate;
        ASSERT_EQ(reason(simple(CAN_CMD_ENABLE)), SERVO_OK);
        ASSERT_EQ(reason(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
        const size_t k_track = trace_.size();
        // The approach (at most a few thousand ticks at 10 kHz: the S-curve's window is 500
        // ticks), one period on the path, the engagement margin, then 200 ticks of lag N.
        for (int i = 0; i < SERVO_N_MAX + 5000 && trace_.back().lag != SERVO_N_MAX; ++i) {
            run(1);
        }
        run(200);
        size_t k_on = k_track;
        while (k_on < trace_.size() && trace_[k_on].on_path == 0u) {
            ++k_on;
        }
        ASSERT_LT(k_on, trace_.size()) << rate << " Hz: never on the path";
        size_t k_lag = k_on;
        while (k_lag < trace_.size() && trace_[k_lag].lag != SERVO_N_MAX) {
            ++k_lag;
        }
        ASSERT_LT(k_lag, trace_.size()) << rate << " Hz: lag N never engaged";
        float e_max = 0.0f;
        for (size_t k = k_lag; k < trace_.size(); ++k) {
            e_max = std::max(e_max, std::fabs(trace_[k].err_mm));
        }
        std::printf("%ld Hz, N = %d: on the path %zu ticks after TRACKING, lag N %zu ticks later, |e| max after %.4f mm\n",
                    (long)rate, (int)SERVO_N_MAX, k_on - k_track, k_lag - k_on, (double)e_max);
        EXPECT_NE(trace_.back().flags & SERVO_FLAG_SMRC, 0u);
        EXPECT_EQ(trace_.back().faults, 0u);
        EXPECT_EQ(trace_.back().trk_n, SERVO_N_MAX);
        EXPECT_LE(k_lag - k_on, (size_t)SERVO_N_MAX + 40u);
        EXPECT_LT(e_max, 0.05f);
    }
}

} // namespace

// The design step's memo (servo_derive.c): checking and then deriving one parameter set runs the
// design once, a parameter the design does not read runs it not at all, a new model coefficient,
// pole or rate runs it again, and the result is the design's own either way.
TEST(DrivePpForm, DesignRunsOnlyWhenItsInputChanges)
{
    servo_params_t p;
    params_defaults(&p);
    p.b2 = 1.06f * p.b1; // the 6 kg axis's outside zero: smrc_pp, the design runs
    servo_form_t first{};
    const uint32_t r0 = servo_derive_design_runs();
    ASSERT_EQ(SERVO_OK, servo_derive_check(&p, 100));
    ASSERT_EQ(SERVO_OK, servo_derive_form(&p, 100, &first));
    ASSERT_EQ(1, first.use_pp);
    EXPECT_EQ(r0 + 1u, servo_derive_design_runs()) << "check then form: one design";
    servo_trk_req_t trk{};
    servo_rt_t rt{};
    servo_derive(&p, &trk, 100, &rt);
    EXPECT_EQ(r0 + 1u, servo_derive_design_runs()) << "derive reuses it";
    servo_params_t q = p;
    q.eps_mm *= 2.0f; // the reaching law: not the design's input
    q.pos_max_mm -= 1.0f;
    servo_form_t again{};
    ASSERT_EQ(SERVO_OK, servo_derive_form(&q, 100, &again));
    EXPECT_EQ(r0 + 1u, servo_derive_design_runs());
    EXPECT_EQ(0, std::memcmp(&first.design, &again.design, sizeof first.design));
    const std::pair<const char *, void (*)(servo_params_t *)> edits[] = {
        {"a1", [](servo_params_t *x) { x->a1 = std::nextafter(x->a1, 0.0f); }},
        {"b2", [](servo_params_t *x) { x->b2 *= 1.01f; }},
        {"pole", [](servo_params_t *x) { x->sliding_pole_hz = 15.0f; }},
    };
    uint32_t runs = servo_derive_design_runs();
    for (const auto &e : edits) {
        servo_params_t r = p;
        e.second(&r);
        servo_form_t f{};
        ASSERT_EQ(SERVO_OK, servo_derive_form(&r, 100, &f)) << e.first;
        EXPECT_EQ(++runs, servo_derive_design_runs()) << e.first;
        // the memo's answer is the design's: the same input designed directly
        smrc_pp_model_t m{2, 2, {r.a1, r.a2, 0.0f, 0.0f}, {r.b1, r.b2, 0.0f, 0.0f}};
        smrc_pp_spec_t spec;
        smrc_pp_spec_default(&spec);
        spec.pole_hz = r.sliding_pole_hz;
        smrc_pp_design_t d{};
        ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &spec, &d)) << e.first;
        EXPECT_EQ(0, std::memcmp(&d, &f.design, sizeof d)) << e.first;
    }
    servo_form_t fast{};
    ASSERT_EQ(SERVO_OK, servo_derive_form(&p, 1000, &fast)); // another rate
    EXPECT_EQ(++runs, servo_derive_design_runs());
    ASSERT_EQ(SERVO_OK, servo_derive_form(&p, 100, &again)); // and back: designed again
    EXPECT_EQ(++runs, servo_derive_design_runs());
    EXPECT_EQ(0, std::memcmp(&first.design, &again.design, sizeof first.design));
}
