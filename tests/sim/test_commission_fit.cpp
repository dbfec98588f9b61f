// SPDX-License-Identifier: MIT
// The commissioning fit (host_sim/sim/src/commission_fit.c): closed-loop captures of the pmslm
// axis under a P hold loop plus the PRBS dither, split into recorder-sized segments with gaps;
// the order it recovers tracks like the offline-identified model; each refusal with its reason;
// several segments fit as one when nothing lies between them; under a stiff hold whose command
// steps drive the amplifier into its limit, the trimmed fit recovers the plant where least
// squares over every row is biased, and the bounds are the linear rows'.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include "servo/app/params.h"
#include "servo/smrc_period.h"
#include "sim/commission_fit.h"
#include "sim/ident_order.h"
#include "sim/identify.h"
#include "sim/plant_pmslm.h"
#include "sim/plants.h"
#include "sim/scenario.h"
#include "sim/sim_run.h"
}

namespace {

// The recorder's capacity in records (issue 18: about 1365 per upload).
constexpr int kRecords = 1365;

// A closed-loop capture: the HOLD loop u = -kp (y - y0) + PRBS dither (servo_sim identify's
// sequence: 1 V, 20 ms bits, seed 7), clamped at 10 V, run continuously for segs segments of
// kRecords samples with `gap` samples between them (the loop keeps running while the drive
// uploads; those samples are not captured).
struct Capture {
    std::vector<std::vector<double>> u, y;
    commission_data_t data{};
    void finish(int32_t gain_sign = 1)
    {
        std::memset(&data, 0, sizeof data);
        data.ts_s = 0.01;
        data.cmd_limit_v = 10.0;
        data.enc_mm_per_count = 0.005;
        data.gain_sign = gain_sign;
        data.nseg = (int32_t)u.size();
        for (size_t s = 0; s < u.size(); ++s) {
            data.seg[s] = {u[s].data(), y[s].data(), (int32_t)u[s].size()};
        }
    }
};

Capture capture(int segs, int gap, double kp_v_per_mm = 0.5, int len = kRecords)
{
    plant_t plant;
    EXPECT_EQ(0, sim_plant_open("pmslm", &plant));
    ident_excitation_t x;
    const int total = segs * len + (segs - 1) * gap;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 7u, total, plant.ts_s);
    Capture c;
    c.u.resize((size_t)segs);
    c.y.resize((size_t)segs);
    const double y0 = plant.ops->measure_mm(plant.self);
    for (int k = 0; k < total; ++k) {
        const double y = plant.ops->measure_mm(plant.self);
        double u = -kp_v_per_mm * (y - y0) + ident_excitation_next(&x, k);
        u = std::fmax(-10.0, std::fmin(10.0, u));
        const int s = k / (len + gap);
        const int at = k % (len + gap);
        if (at < len) {
            c.u[(size_t)s].push_back(u);
            c.y[(size_t)s].push_back(y);
        }
        plant.ops->step(plant.self, u, 0.0);
    }
    c.finish();
    return c;
}

commission_fit_opts_t cfg_default()
{
    commission_fit_opts_t c;
    commission_fit_defaults(&c);
    return c;
}

// servo_sim identify's offline model: open-loop PRBS, 30 s, order by validation and design.
sim_model_t offline_model()
{
    const int n = 3000;
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 7u, n, 0.01);
    std::vector<double> u(n), y(n);
    EXPECT_EQ(0, ident_log_plant("pmslm", &x, n, 0.0, 7u, u.data(), y.data()));
    ident_select_t s{};
    ident_order_t o{};
    char err[512];
    EXPECT_EQ(0, ident_arx_select(u.data(), y.data(), n, 4, 4, IDENT_FIT_FRACTION_DEFAULT, &s,
                                  err, sizeof err))
        << err;
    EXPECT_EQ(0, ident_order_choose(u.data(), y.data(), n, 0.01, &s, &o, err, sizeof err)) << err;
    return s.fit.model;
}

// The section 5.2 tracking experiment (pmslm-tracking-smrc, 5 periods) with model m.
sim_steady_t track(const sim_model_t &m)
{
    sim_run_cfg_t cfg = sim_scenario_find("pmslm-tracking-smrc")->cfg;
    cfg.model = m;
    cfg.model_ts_s = 0.01;
    cfg.periods = 5;
    sim_run_result_t r{};
    char err[512];
    EXPECT_EQ(0, sim_run(&cfg, nullptr, &r, err, sizeof err)) << err;
    const sim_steady_t st = sim_steady(&r, cfg.n_period, 2);
    sim_run_free(&r);
    return st;
}

void print_fit(const char *what, const commission_fit_t &f)
{
    std::printf("%s: status %s %s\n  na nb  fit NRMSE  val NRMSE  design   adm  Delta1 um  Delta um  "
                "eps um\n",
                what, commission_status_name(f.status), f.reason);
    for (int i = 0; i < f.count; ++i) {
        const commission_candidate_t &c = f.cand[i];
        std::printf("  %2d %2d  %9.4g  %9.4g  %-8s %3d  %9.3g  %8.3g  %6.3g%s\n", (int)c.na,
                    (int)c.nb, c.fit_nrmse, c.val_nrmse, ident_design_verdict_name(c.verdict),
                    (int)c.admissible, 1e3 * c.big_delta1_mm, 1e3 * c.big_delta_mm,
                    1e3 * c.eps_mm, (i == f.chosen) ? "  <- chosen" : "");
    }
}

// Commissioning on the axis (its --axis constants set by the caller): the chosen order tracks
// the section 5.2 experiment within a factor of the offline-identified model.
void commission_tracks_like_offline(const char *what)
{
    const Capture c = capture(4, 200);
    const commission_fit_opts_t cfg = cfg_default();
    static commission_fit_t f;
    char why[256];
    ASSERT_EQ(COMMISSION_FIT_OK, commission_fit(&c.data, &cfg, &f, why, sizeof why)) << why;
    EXPECT_STREQ("", why);
    print_fit(what, f);
    ASSERT_GE(f.chosen, 0);
    EXPECT_GE(f.nadmissible, 3); // several for the caller's closed-loop check
    EXPECT_EQ(f.chosen, f.order[0]);
    EXPECT_EQ(0, std::memcmp(&f.cand[f.chosen], &f.admissible[0], sizeof f.admissible[0]));
    const commission_candidate_t &ch = f.cand[f.chosen];
    EXPECT_LE(ch.val_nrmse, cfg.nrmse_max);
    EXPECT_GT(ch.gain_mm_per_v_s, 0.0);
    const sim_model_t off = offline_model();
    const sim_steady_t a = track(ch.model);
    const sim_steady_t b = track(off);
    std::printf("%s: commissioned ARX(%d,%d) max %.4g um rms %.4g um; offline ARX(%d,%d) max %.4g "
                "um rms %.4g um\n",
                what, (int)ch.model.na, (int)ch.model.nb, 1e3 * a.max_abs_e_mm,
                1e3 * a.rms_e_mm, (int)off.na, (int)off.nb, 1e3 * b.max_abs_e_mm,
                1e3 * b.rms_e_mm);
    for (int k = 0; k < f.nadmissible; ++k) {
        const commission_candidate_t &ck = f.admissible[k];
        const sim_steady_t t = track(ck.model);
        std::printf("  admissible %d: ARX(%d,%d) max %.4g um rms %.4g um\n", k, (int)ck.na,
                    (int)ck.nb, 1e3 * t.max_abs_e_mm, 1e3 * t.rms_e_mm);
    }
    // The caller verifies the first few admissible orders with a tracking run and keeps the
    // best: that one tracks as the offline model does (measured: default axis 5.5 / 6.7 um max,
    // 6 kg 6.3 / 7.7 um: within 25 % plus a count's quarter). The rule's own first choice is
    // within 2.5x (6 kg: ARX(2,2), 15.1 um, is within IDENT_ORDER_SPREAD of the best NRMSE).
    double best_max = INFINITY, best_rms = INFINITY;
    for (int k = 0; k < f.nadmissible && k < 3; ++k) {
        const sim_steady_t t = track(f.admissible[k].model);
        if (t.max_abs_e_mm < best_max) {
            best_max = t.max_abs_e_mm;
            best_rms = t.rms_e_mm;
        }
    }
    EXPECT_LE(best_max, 1.25 * b.max_abs_e_mm + 0.00125);
    EXPECT_LE(best_rms, 1.25 * b.rms_e_mm + 0.00125);
    EXPECT_LE(a.max_abs_e_mm, 2.5 * b.max_abs_e_mm);
    EXPECT_LE(a.rms_e_mm, 2.5 * b.rms_e_mm);
    // the chosen set passes the drive's own checks and names the drive's parameters
    const commission_candidate_t &ps = f.admissible[0];
    ASSERT_EQ(21, ps.nparams);
    EXPECT_STREQ("model_na", ps.params[0].name);
    EXPECT_EQ((double)ch.model.na, ps.params[0].value);
    EXPECT_STREQ("ctrl_rate_hz", ps.params[20].name);
    EXPECT_EQ(SERVO_OK, params_check(&ps.set));
    EXPECT_EQ(ch.model.na, ps.set.model_na);
    EXPECT_EQ((float)ch.model.b[0], ps.set.b1);
    EXPECT_EQ((float)ch.eps_mm, ps.set.eps_mm);
    EXPECT_EQ((float)ch.big_delta_mm, ps.set.big_delta_mm);
    EXPECT_EQ(100, ps.set.ctrl_rate_hz);
}

} // namespace

TEST(CommissionFit, DefaultAxisRecoversAnOrderThatTracksLikeTheOfflineModel)
{
    commission_tracks_like_offline("pmslm default axis");
}

TEST(CommissionFit, HeavierCarriageRecoversAnOrderThatTracksLikeTheOfflineModel)
{
    pmslm_params_t p;
    pmslm_params_default(&p);
    char err[512];
    ASSERT_EQ(0, pmslm_params_set(&p, "mass_kg=6", err, sizeof err)) << err;
    sim_plant_pmslm_params(&p);
    commission_tracks_like_offline("pmslm mass_kg=6");
    sim_plant_pmslm_params(nullptr);
}

namespace {

const commission_fit_t &fit_of(const Capture &c, const commission_fit_opts_t &cfg)
{
    static commission_fit_t f;
    char why[256];
    const int rc = commission_fit(&c.data, &cfg, &f, why, sizeof why);
    EXPECT_EQ(rc, f.status);
    EXPECT_STREQ(f.reason, why);
    return f;
}

bool has(const commission_fit_t &f, const char *text)
{
    return std::string(f.reason).find(text) != std::string::npos;
}

} // namespace

// The capture with the command negated is what a reversed encoder (or motor phase order) gives.
TEST(CommissionFit, NegatedCommandIsRefusedAsAReversedDirection)
{
    Capture c = capture(4, 200);
    for (auto &u : c.u) {
        for (double &v : u) {
            v = -v;
        }
    }
    c.finish();
    const commission_fit_t &f = fit_of(c, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_DIRECTION, f.status);
    EXPECT_TRUE(has(f, "encoder or motor direction reversed")) << f.reason;
    EXPECT_EQ(-1, f.chosen);
    EXPECT_EQ(0, f.nadmissible);
    // the same capture is right for a drive whose parameters say the reverse (its set is then
    // refused by the drive's b1 > 0 range: a design error, not a direction error)
    c.finish(-1);
    const commission_fit_t &g = fit_of(c, cfg_default());
    EXPECT_NE(COMMISSION_FIT_E_DIRECTION, g.status) << g.reason;
}

TEST(CommissionFit, FrozenEncoderOrConstantCommandIsRefusedAsNotMoved)
{
    Capture frozen = capture(2, 0);
    for (auto &y : frozen.y) {
        for (double &v : y) {
            v = 12.345; // the count never changes
        }
    }
    frozen.finish();
    commission_fit_t f = fit_of(frozen, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_NO_MOTION, f.status);
    EXPECT_TRUE(has(f, "the axis did not move: amplifier off or encoder frozen")) << f.reason;
    // 3 counts of travel is quantisation flicker, not motion (COMMISSION_MOVE_COUNTS_MIN = 4)
    for (size_t s = 0; s < frozen.y.size(); ++s) {
        for (size_t k = 0; k < frozen.y[s].size(); ++k) {
            frozen.y[s][k] = 0.005 * (double)(k % 4);
        }
    }
    frozen.finish();
    f = fit_of(frozen, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_NO_MOTION, f.status);
    EXPECT_NEAR(3.0, f.range_counts, 1e-6);

    Capture off = capture(2, 0);
    for (auto &u : off.u) {
        for (double &v : u) {
            v = 0.25; // the command never changed
        }
    }
    off.finish();
    f = fit_of(off, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_NO_MOTION, f.status);
    EXPECT_TRUE(has(f, "command constant")) << f.reason;
}

TEST(CommissionFit, TooShortCaptureIsRefused)
{
    const Capture one = capture(1, 0, 0.5, COMMISSION_SAMPLES_MIN - 1);
    commission_fit_t f = fit_of(one, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_SHORT, f.status);
    EXPECT_TRUE(has(f, "capture too short: 199 samples")) << f.reason;
    // enough in all, but the held-out last segment too short to validate on
    Capture c = capture(2, 10);
    c.u[1].resize(COMMISSION_VALIDATE_MIN - 1);
    c.y[1].resize(COMMISSION_VALIDATE_MIN - 1);
    c.finish();
    f = fit_of(c, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_SHORT, f.status);
    EXPECT_TRUE(has(f, "49 of them held out")) << f.reason;
    // the shortest accepted single capture: 200 samples, 50 held out
    const Capture ok = capture(1, 0, 0.5, COMMISSION_SAMPLES_MIN);
    f = fit_of(ok, cfg_default());
    EXPECT_NE(COMMISSION_FIT_E_SHORT, f.status) << f.reason;
    EXPECT_EQ(150, f.fit_samples);
    EXPECT_EQ(50, f.val_samples);
}

// Position noise unrelated to the command (an encoder read off a vibrating frame, a loose
// coupling): the fit finds little and the held-out data show it (NRMSE about 1, above 0.3).
TEST(CommissionFit, NoiseOnlyDataFailsValidation)
{
    Capture c = capture(3, 0);
    uint64_t rng = 12345u;
    for (auto &y : c.y) {
        for (double &v : y) {
            rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
            const double w = (double)(rng >> 11) * (1.0 / 9007199254740992.0) - 0.5;
            v = 0.005 * std::round(40.0 * w); // +-20 counts, quantised
        }
    }
    c.finish();
    const commission_fit_t &f = fit_of(c, cfg_default());
    print_fit("noise only", f);
    EXPECT_EQ(COMMISSION_FIT_E_VALIDATION, f.status);
    EXPECT_TRUE(has(f, "model fails validation (NRMSE")) << f.reason;
    double best = INFINITY;
    for (int i = 0; i < f.count; ++i) {
        best = std::fmin(best, f.cand[i].val_nrmse);
    }
    EXPECT_GT(best, 0.7);
}

// nb = 1 models have no sampling zero (ident_order.h): with only those the design has nothing.
TEST(CommissionFit, NoCandidateTheDesignAcceptsIsRefusedWithItsReason)
{
    commission_fit_opts_t cfg = cfg_default();
    cfg.nb_max = 1;
    const commission_fit_t &f = fit_of(capture(4, 200), cfg);
    EXPECT_EQ(COMMISSION_FIT_E_DESIGN, f.status);
    EXPECT_TRUE(has(f, "no candidate the design accepts")) << f.reason;
    EXPECT_TRUE(has(f, "no sampling zero")) << f.reason;
    EXPECT_EQ(3, f.count);
}

TEST(CommissionFit, RefusesBadConfigurationAndSegments)
{
    Capture c = capture(2, 0);
    c.data.ts_s = 0.0;
    EXPECT_EQ(COMMISSION_FIT_E_ARGS, fit_of(c, cfg_default()).status);
    c.finish();
    commission_fit_opts_t cfg = cfg_default();
    cfg.na_max = 1; // na = 1 is the bare integrator: not a candidate
    EXPECT_EQ(COMMISSION_FIT_E_ARGS, fit_of(c, cfg).status);
    Capture bad = capture(2, 0);
    bad.y[1][7] = NAN;
    bad.finish();
    const commission_fit_t &f = fit_of(bad, cfg_default());
    EXPECT_EQ(COMMISSION_FIT_E_ARGS, f.status);
    EXPECT_TRUE(has(f, "segment 1 sample 7 is not finite")) << f.reason;
    c.data.nseg = 0;
    EXPECT_EQ(COMMISSION_FIT_E_ARGS, fit_of(c, cfg_default()).status);
    static commission_fit_t g;
    EXPECT_EQ(COMMISSION_FIT_E_ARGS, commission_fit(nullptr, &cfg, &g, nullptr, 0));
}

// Several segments are one least-squares problem whose rows stay inside their segment. Split
// with an overlap of max(na - 1, nb) + 1 samples (one regressor plus the increment), the
// segments hold exactly the single run's rows in the same order: the fit is bit for bit the
// same. Split with no gap and no overlap, max(na - 1, nb) + 1 rows are lost at each of the 3
// joins (at most 15 of 5457): least squares moves by about sqrt(15 / 5457) = 0.05 standard errors,
// so 0.25 standard errors is 5x that and a broken join (rows across it: a jump of the
// integrated position into a regressor) fails it by far.
TEST(CommissionFit, ContiguousSegmentsFitAsTheSingleRun)
{
    const Capture whole = capture(1, 0, 0.5, 4 * kRecords);
    const std::vector<double> &u = whole.u[0];
    const std::vector<double> &y = whole.y[0];
    const int n = (int)u.size();
    char err[256];
    for (int na = 2; na <= 4; ++na) {
        for (int nb = 1; nb <= 4; ++nb) {
            ident_result_t one{}, joined{}, split{};
            ASSERT_EQ(0, ident_arx_integrating(u.data(), y.data(), n, na, nb, &one, err, sizeof err))
                << err;
            const int ov = std::max(na - 1, nb) + 1;
            std::vector<ident_segment_t> seg_ov, seg_0;
            for (int s = 0; s < 4; ++s) {
                const int from = s * kRecords;
                const int to = (s == 3) ? n : (s + 1) * kRecords + ov;
                seg_ov.push_back({u.data() + from, y.data() + from, to - from, nullptr});
                seg_0.push_back({u.data() + from, y.data() + from, kRecords, nullptr});
            }
            ASSERT_EQ(0, ident_arx_integrating_segments(seg_ov.data(), 4, na, nb, &joined, err,
                                                        sizeof err))
                << err;
            EXPECT_EQ(0, std::memcmp(&one.model, &joined.model, sizeof one.model))
                << "ARX(" << na << "," << nb << ")";
            EXPECT_EQ(one.rows, joined.rows);
            ASSERT_EQ(0, ident_arx_integrating_segments(seg_0.data(), 4, na, nb, &split, err,
                                                        sizeof err))
                << err;
            EXPECT_EQ(one.rows - 3 * (std::max(na - 1, nb) + 1), split.rows);
            for (int j = 0; j < na - 1; ++j) { // a'_j: in the std_err's a slots
                double ap1 = 1.0, ap2 = 1.0;
                for (int i = 0; i <= j; ++i) {
                    ap1 += one.model.a[i];
                    ap2 += split.model.a[i];
                }
                EXPECT_NEAR(ap1, ap2, 0.25 * one.std_err[j]) << "a'" << j + 1;
            }
            for (int j = 0; j < nb; ++j) {
                EXPECT_NEAR(one.model.b[j], split.model.b[j], 0.25 * one.std_err[na + j])
                    << "b" << j + 1;
            }
        }
    }
    // one segment is ident_arx_integrating itself
    ident_result_t a{}, b{};
    const ident_segment_t s1 = {u.data(), y.data(), n, nullptr};
    ASSERT_EQ(0, ident_arx_integrating(u.data(), y.data(), n, 3, 2, &a, err, sizeof err));
    ASSERT_EQ(0, ident_arx_integrating_segments(&s1, 1, 3, 2, &b, err, sizeof err));
    EXPECT_EQ(0, std::memcmp(&a, &b, sizeof a));
}

// The report: one JSON object with every candidate and the chosen set in the drive's names.
TEST(CommissionFit, JsonReportHoldsEveryCandidateAndTheParameterSet)
{
    const commission_fit_opts_t cfg = cfg_default();
    const commission_fit_t &f = fit_of(capture(4, 200), cfg);
    ASSERT_EQ(COMMISSION_FIT_OK, f.status) << f.reason;
    char *buf = nullptr;
    size_t len = 0;
    FILE *m = open_memstream(&buf, &len);
    commission_fit_json(m, &f);
    fclose(m);
    const std::string j(buf, len);
    free(buf);
    EXPECT_EQ('{', j.front());
    EXPECT_EQ('}', j.back());
    EXPECT_NE(std::string::npos, j.find("\"status\": \"ok\""));
    EXPECT_NE(std::string::npos, j.find("{\"na\": 2, \"nb\": 1, \"fit_nrmse\": "));
    EXPECT_NE(std::string::npos, j.find("{\"na\": 4, \"nb\": 4, "));
    EXPECT_NE(std::string::npos, j.find("\"chosen\": [2, 2]"));
    EXPECT_NE(std::string::npos, j.find("\"params\": {\"model_na\": 2, \"model_nb\": 2, \"a1\": "));
    EXPECT_NE(std::string::npos, j.find("\"ctrl_rate_hz\": 100}"));
    const commission_fit_t &r = fit_of(capture(1, 0, 0.5, 100), cfg);
    m = open_memstream(&buf, &len);
    commission_fit_json(m, &r);
    fclose(m);
    const std::string k(buf, len);
    free(buf);
    EXPECT_NE(std::string::npos, k.find("\"status\": \"short\", \"reason\": \"capture too short"));
    EXPECT_NE(std::string::npos, k.find("\"chosen\": null"));
}

namespace {

// A velocity-mode axis whose amplifier limits the velocity change per tick (its current limit):
// dv = 0.5 (0.6 u - v) per tick, clamped to +-lim_mm, y += v, the encoder quantising y to 5 um.
// Below the limit it is exactly the integrating ARX(2,1) y[k+1] - 1.5 y[k] + 0.5 y[k-1] =
// 0.3 u[k] (A' = 1 - 0.5 q^-1, b1 = 0.3 mm/V); held by u = -kp y + the PRBS dither (1 V, 2-tick
// bits, seed 7), clamped at 10 V.
struct LimitedAxis {
    std::vector<double> u, y;
    int32_t saturated = 0;
};

LimitedAxis limited_axis_capture(int n, double kp_v_per_mm, double lim_mm)
{
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 7u, n, 0.01);
    LimitedAxis c;
    double pos = 0.0, v = 0.0;
    for (int k = 0; k < n; ++k) {
        const double y = 0.005 * std::round(pos / 0.005);
        double u = -kp_v_per_mm * y + ident_excitation_next(&x, k);
        u = std::fmax(-10.0, std::fmin(10.0, u));
        c.u.push_back(u);
        c.y.push_back(y);
        const double dv = 0.5 * (0.6 * u - v);
        const double dvl = std::fmax(-lim_mm, std::fmin(lim_mm, dv));
        c.saturated += (dvl != dv) ? 1 : 0;
        v += dvl;
        pos += v;
    }
    return c;
}

} // namespace

// The stiff hold (kp 1.2 V/mm: closed-loop poles at |z| = 0.93, a lightly damped loop that
// amplifies the dither as the drive's own HOLD does) drives the limit on 981 of the 5460 rows
// (18 %, as the trimmed share of the 6 kg pmslm capture). Least squares over every row fits the
// limited steps as if they were the plant's: measured a'1 -0.570, b1 0.266 mm/V (11 % low), 44
// and 57 standard errors away. The trimmed fit keeps the rows the linear model explains and finds
// the plant: measured a'1 -0.5003, b1 0.2997. Its only error on those rows is the 5 um
// quantisation in the regressors (standard errors 1e-4) plus the mildly limited rows within
// 2.5 sigma; 0.005 and 0.003 mm/V (1 % of b1) are 10x what was measured, and the direct fit
// misses by 14x and 11x those.
TEST(CommissionFit, TrimmedFitRecoversTheModelUnderAStiffLoopWhereTheDirectFitIsBiased)
{
    const int n = 4 * kRecords;
    const LimitedAxis c = limited_axis_capture(n, 1.2, 0.6);
    const ident_segment_t seg = {c.u.data(), c.y.data(), n, nullptr};
    ident_result_t direct{}, trimmed{};
    char err[256];
    ASSERT_EQ(0, ident_arx_integrating_segments(&seg, 1, 2, 1, &direct, err, sizeof err))
        << err;
    std::vector<double> keep((size_t)n);
    double sigma = 0.0;
    ASSERT_EQ(0, ident_arx_integrating_trimmed(&seg, 1, 2, 1, IDENT_TRIM_CUT_DEFAULT, nullptr,
                                               keep.data(), &sigma, &trimmed, err, sizeof err))
        << err;
    const double ap1_true = -0.5, b1_true = 0.3;
    EXPECT_GT(c.saturated, n / 8);
    EXPECT_LT(c.saturated, n / 4);
    EXPECT_NEAR(ap1_true, 1.0 + trimmed.model.a[0], 0.005);
    EXPECT_NEAR(b1_true, trimmed.model.b[0], 0.003);
    EXPECT_GT(std::fabs(1.0 + direct.model.a[0] - ap1_true), 10 * 0.005);
    EXPECT_GT(std::fabs(direct.model.b[0] - b1_true), 10 * 0.003);
    // the rows left out are about the limited ones (measured 902 of 981), and the integrator
    // stays imposed (A(1) = 0)
    int left_out = 0;
    for (double w : keep) {
        left_out += (w > 0.0) ? 0 : 1;
    }
    EXPECT_GT(left_out, 0.8 * c.saturated);
    EXPECT_LT(left_out, 1.2 * c.saturated);
    EXPECT_NEAR(0.0, 1.0 + trimmed.model.a[0] + trimmed.model.a[1], 1e-12);
    // sigma: the quantisation's (uniform over one count in y, so about 2 to 4 um on a row)
    EXPECT_GT(sigma, 0.001);
    EXPECT_LT(sigma, 0.006);
    // the kept rows as weights refit the same model, bit for bit
    const ident_segment_t again = {c.u.data(), c.y.data(), n, keep.data()};
    ident_result_t refit{};
    ASSERT_EQ(0, ident_arx_integrating_segments(&again, 1, 2, 1, &refit, err, sizeof err)) << err;
    EXPECT_EQ(0, std::memcmp(&refit.model, &trimmed.model, sizeof refit.model));
    // no limit: nothing is an outlier (the quantisation's residual is bounded well inside
    // 2.5 sigma) and the trimmed fit is the plain one, bit for bit
    const LimitedAxis lin = limited_axis_capture(n, 1.2, 1e9);
    EXPECT_EQ(0, lin.saturated);
    const ident_segment_t ls = {lin.u.data(), lin.y.data(), n, nullptr};
    ident_result_t p{}, t{};
    ASSERT_EQ(0, ident_arx_integrating_segments(&ls, 1, 2, 1, &p, err, sizeof err)) << err;
    ASSERT_EQ(0, ident_arx_integrating_trimmed(&ls, 1, 2, 1, IDENT_TRIM_CUT_DEFAULT, nullptr,
                                               keep.data(), nullptr, &t, err, sizeof err))
        << err;
    EXPECT_EQ(0, std::memcmp(&p, &t, sizeof p));
    EXPECT_EQ((size_t)n, (size_t)std::count(keep.begin(), keep.end(), 1.0));
    // a cut below 1 would leave the typical row out: refused
    EXPECT_EQ(-1, ident_arx_integrating_trimmed(&ls, 1, 2, 1, 0.5, nullptr, nullptr, nullptr, &t,
                                                err, sizeof err));
}

// The same axis commissioned, the capture in four recorder-sized segments. The rows a linear
// model explains are classified once (every order's trimmed fit, from every row and from the best
// rows so far: from every row alone the nb >= 2 orders settle on a spurious fixed point, measured
// b = 0.2676 + 0.0325 q^-1, gain 55.7 mm/s per V on 4168 rows, against the plant's 4558 rows at
// a smaller scale), then every candidate is fitted, validated and bounded on them. Measured:
// every order's velocity gain 59.95..59.99 (the plant's 0.3 / (1 - 0.5) / 0.01 s = 60 mm/s per
// V), Delta 16.6..16.8 um (the quantisation of three samples, +-7.5 um, plus the mildly limited
// rows inside 2.5 sigma = 9 um), where the direct fit's residual alone has an RMS of 49 um.
TEST(CommissionFit, CommissioningFitsAndBoundsTheRowsALinearModelExplains)
{
    const int n = 4 * kRecords;
    const LimitedAxis c = limited_axis_capture(n, 1.2, 0.6);
    Capture cap;
    for (int s = 0; s < 4; ++s) {
        cap.u.emplace_back(c.u.begin() + s * kRecords, c.u.begin() + (s + 1) * kRecords);
        cap.y.emplace_back(c.y.begin() + s * kRecords, c.y.begin() + (s + 1) * kRecords);
    }
    cap.finish();
    const commission_fit_t &f = fit_of(cap, cfg_default());
    print_fit("limited axis, stiff hold", f);
    ASSERT_EQ(COMMISSION_FIT_OK, f.status) << f.reason;
    ASSERT_EQ(2, f.cand[0].na);
    ASSERT_EQ(1, f.cand[0].nb);
    // the true model within the identify-level tolerances (the test above), the direct fit not
    const commission_candidate_t &c21 = f.cand[0];
    std::vector<ident_segment_t> sg;
    for (int s = 0; s < 4; ++s) {
        sg.push_back({cap.u[(size_t)s].data(), cap.y[(size_t)s].data(), kRecords, nullptr});
    }
    ident_result_t direct{};
    char err[256];
    ASSERT_EQ(0, ident_arx_integrating_segments(sg.data(), 4, 2, 1, &direct, err, sizeof err))
        << err;
    EXPECT_NEAR(-0.5, 1.0 + c21.model.a[0], 0.005);
    EXPECT_NEAR(0.3, c21.model.b[0], 0.003);
    EXPECT_GT(std::fabs(direct.model.b[0] - 0.3), 10 * 0.003);
    // the rows kept: about those below the limit (18 % of them limited)
    EXPECT_GT(f.linear_samples, n - 1.2 * c.saturated);
    EXPECT_LT(f.linear_samples, n - 0.8 * c.saturated);
    EXPECT_GT(f.trim_sigma_mm, 0.001);
    EXPECT_LT(f.trim_sigma_mm, 0.006);
    // every order finds the plant's gain (within 0.5 %: 6x the largest measured deviation) and
    // the linear rows' disturbance (below 25 um: the 18 um the quantisation and the cut allow,
    // with a margin), not the limited steps' (the direct fit's residual RMS alone is above 30 um)
    EXPECT_GT(direct.residual_rms_mm, 0.03);
    for (int i = 0; i < f.count; ++i) {
        const commission_candidate_t &ci = f.cand[i];
        ASSERT_EQ(1, ci.ok) << "ARX(" << ci.na << "," << ci.nb << ")";
        EXPECT_NEAR(60.0, ci.gain_mm_per_v_s, 0.3) << "ARX(" << ci.na << "," << ci.nb << ")";
        EXPECT_LT(ci.big_delta_mm, 0.025) << "ARX(" << ci.na << "," << ci.nb << ")";
    }
    // the chosen one tells the drive that bound (its eps from it, not from the 49 um steps)
    ASSERT_GE(f.chosen, 0);
    EXPECT_LT(f.cand[f.chosen].eps_mm, 0.01);
}
