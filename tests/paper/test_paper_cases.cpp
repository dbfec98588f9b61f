// SPDX-License-Identifier: MIT
// Section 5.1 of the paper reproduced: the five cases on the identified plant with the paper's
// xi, law (18). The bounds come from the firmware's smc_bounds; the trajectory from sim_run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "servo/smc_bounds.h"
#include "sim/disturbance.h"
#include "sim/scenario.h"
#include "sim/sim_run.h"

namespace {

struct Trace {
    std::vector<double> s;
    std::vector<int> lag;
};

// Run a scenario with its CSV trace captured, returning s[k] and the lag per tick.
Trace run_trace(const sim_run_cfg_t &cfg, sim_run_result_t *res)
{
    FILE *f = std::tmpfile();
    EXPECT_NE(f, nullptr);
    char err[256] = {0};
    EXPECT_EQ(sim_run(&cfg, f, res, err, sizeof err), 0) << err;
    std::rewind(f);
    char line[512];
    Trace t;
    EXPECT_NE(std::fgets(line, sizeof line, f), nullptr); // header
    long k;
    double ts, r, y, e, s, u, w;
    int lag;
    while (std::fgets(line, sizeof line, f) != nullptr) {
        if (std::sscanf(line, "%ld,%lf,%lf,%lf,%lf,%lf,%lf,%d,%lf", &k, &ts, &r, &y, &e, &s, &u,
                        &lag, &w) == 9) {
            t.s.push_back(s);
            t.lag.push_back(lag);
        }
    }
    std::fclose(f);
    return t;
}

smc_bounds_t bounds_of(const sim_run_cfg_t &cfg)
{
    const reaching_law_t law = {static_cast<float>(cfg.rho), static_cast<float>(cfg.eps),
                                static_cast<float>(cfg.delta)};
    smc_bounds_t b{};
    EXPECT_EQ(smc_bounds_compute(&law, static_cast<float>(cfg.big_delta), &b), SERVO_OK);
    return b;
}

// The bounds are computed in float32 and s in float32 arithmetic: a relative slack of 1e-5
// (about 80 float ulps) covers their rounding without hiding any real excursion, which the
// paper's numbers would show at the 1e-4 level.
constexpr double kRel = 1e-5;

class PaperCase : public ::testing::TestWithParam<const char *> {};

TEST_P(PaperCase, SteadyMaxAbsSStaysWithinDeltaQsmAfterTwoPeriods)
{
    const sim_scenario_t *scn = sim_scenario_find(GetParam());
    ASSERT_NE(scn, nullptr);
    sim_run_result_t res{};
    char err[256];
    ASSERT_EQ(sim_run(&scn->cfg, nullptr, &res, err, sizeof err), 0) << err;
    const smc_bounds_t b = bounds_of(scn->cfg);
    ASSERT_GE(res.windows, 4);
    for (int w = 2; w < res.windows; ++w) {
        EXPECT_LE(res.max_abs_s[w], b.qsm * (1.0 + kRel)) << "window " << w;
    }
    // The band is tight, not loose: the paper's xi drives s close to it (d = 2 x its square
    // wave reaches Delta). Half the band is a conservative floor for "the band is exercised".
    EXPECT_GE(sim_max_from(res.max_abs_s, res.windows, 2), 0.5 * b.qsm);
    sim_run_free(&res);
}

// From a 40 mm initial error (s[0] = 20, far above every bound) the whole trajectory, SMC start-up
// included (its d1 obeys the same |d - d*| <= Delta), shows the AL and MDR properties.
TEST_P(PaperCase, TrajectoryDecreasesStrictlyOutsideALAndMonotonicallyOutsideMDR)
{
    const sim_scenario_t *scn = sim_scenario_find(GetParam());
    ASSERT_NE(scn, nullptr);
    sim_run_cfg_t cfg = scn->cfg;
    cfg.y0_offset_mm = 40.0;
    sim_run_result_t res{};
    const Trace t = run_trace(cfg, &res);
    const smc_bounds_t b = bounds_of(cfg);
    ASSERT_EQ(t.s.size(), static_cast<size_t>(res.samples));
    int outside_al = 0;
    int outside_mdr = 0;
    for (size_t k = 1; k + 1 < t.s.size(); ++k) {
        const double s = t.s[k];
        const double s1 = t.s[k + 1];
        if (std::fabs(s) > b.al * (1.0 + kRel)) {
            ++outside_al;
            EXPECT_LT(std::fabs(s1), std::fabs(s)) << "k=" << k;
        }
        if (std::fabs(s) > b.mdr * (1.0 + kRel)) {
            ++outside_mdr;
            EXPECT_GT(s1 * s, 0.0) << "sign changed at k=" << k;
            EXPECT_LT(std::fabs(s1), std::fabs(s)) << "k=" << k;
        }
    }
    // The reaching phase from s = 20 takes several steps outside each bound (case 5, the
    // fastest: 20 -> 11.2 -> 5.9 -> 2.8 -> 0.9 by (2)).
    EXPECT_GE(outside_mdr, 3);
    EXPECT_GE(outside_al, outside_mdr);
    sim_run_free(&res);
}

INSTANTIATE_TEST_SUITE_P(Section51, PaperCase,
                         ::testing::Values("paper-case1", "paper-case2", "paper-case3",
                                           "paper-case4", "paper-case5"));

// The repetitive law needs u[k-1-N]: it engages at k = N + 1, once N + 1 samples are recorded;
// the start-up SMC (lag 1) runs before.
TEST(PaperStartUp, SmrcEngagesOncePeriodPlusOneSamplesAreRecorded)
{
    const sim_scenario_t *scn = sim_scenario_find("paper-case3");
    ASSERT_NE(scn, nullptr);
    sim_run_result_t res{};
    const Trace t = run_trace(scn->cfg, &res);
    const int n = scn->cfg.n_period;
    EXPECT_EQ(res.first_smrc_k, n + 1);
    for (int k = 0; k <= n; ++k) {
        ASSERT_EQ(t.lag[static_cast<size_t>(k)], 1) << "k=" << k;
    }
    for (size_t k = static_cast<size_t>(n) + 1; k < t.lag.size(); ++k) {
        ASSERT_EQ(t.lag[k], n) << "k=" << k;
    }
    sim_run_free(&res);
}

// NOTES.md: under the repetitive law the aperiodic part a[k] of xi (sign flips every period)
// enters as d[k] = xi[k] - xi[k-N] = 2 a[k], whose extremes are +-2 * 0.1 * (0.7 + 0.3) = 0.2.
TEST(PaperDisturbance, XiAcrossOnePeriodDiffersByTwiceItsAperiodicPartBoundedByDelta)
{
    const int n = 400;
    double lo = 1e9;
    double hi = -1e9;
    for (int k = n; k < 10 * n; ++k) {
        const double d = dist_paper_xi(k, n) - dist_paper_xi(k - n, n);
        lo = std::min(lo, d);
        hi = std::max(hi, d);
    }
    // float sine: the periodic parts cancel to within a few 1e-7.
    EXPECT_NEAR(hi, 0.2, 1e-6);
    EXPECT_NEAR(lo, -0.2, 1e-6);
}

TEST(PaperRun, RefusesAnUnknownPlantWithoutRunning)
{
    sim_run_cfg_t cfg;
    sim_run_defaults(&cfg);
    cfg.plant = "no-such-plant";
    sim_run_result_t res{};
    res.windows = -7;
    char err[256] = {0};
    EXPECT_EQ(sim_run(&cfg, nullptr, &res, err, sizeof err), -1);
    EXPECT_NE(std::string(err).find("no-such-plant"), std::string::npos);
    EXPECT_EQ(res.windows, -7);
}

} // namespace

namespace {

double steady_max_e(const char *scenario, const char *dist)
{
    const sim_scenario_t *scn = sim_scenario_find(scenario);
    EXPECT_NE(scn, nullptr);
    sim_run_cfg_t cfg = scn->cfg;
    cfg.dist_spec = dist;
    sim_run_result_t res{};
    char err[256];
    EXPECT_EQ(sim_run(&cfg, nullptr, &res, err, sizeof err), 0) << err;
    const double m = sim_max_from(res.max_abs_e_mm, res.windows, 2);
    sim_run_free(&res);
    return m;
}

// Section 5.2's gains on the identified plant. A disturbance that repeats every period (the
// paper's xi with its square wave made periodic) is removed by SMRC down to float32 rounding of
// |y| <= 50 mm (ulp 3.8e-6 mm; 1e-4 mm allows ~25 ulps), while the SMC keeps an error of the
// size of the square wave's 0.14 step (above 0.1 mm).
TEST(PaperTracking, SmrcRemovesARepeatingDisturbanceThatSmcKeeps)
{
    EXPECT_LT(steady_max_e("paper-tracking-smrc", "paper-repeat"), 1e-4);
    EXPECT_GT(steady_max_e("paper-tracking-smc", "paper-repeat"), 0.1);
}

// The finding of NOTES.md: the paper's own xi flips its square wave every period, which the
// repetitive law doubles (d = 2 x the alternating part), so on it SMRC does worse than SMC.
TEST(PaperTracking, SmrcDoublesTheAlternatingPartOfThePapersXi)
{
    EXPECT_GT(steady_max_e("paper-tracking-smrc", "paper"),
              1.5 * steady_max_e("paper-tracking-smc", "paper"));
}

} // namespace

namespace {

double steady_max_s_without_disturbance(const char *scenario)
{
    const sim_scenario_t *scn = sim_scenario_find(scenario);
    EXPECT_NE(scn, nullptr);
    sim_run_cfg_t cfg = scn->cfg;
    cfg.dist_spec = "none";
    sim_run_result_t res{};
    char err[256];
    EXPECT_EQ(sim_run(&cfg, nullptr, &res, err, sizeof err), 0) << err;
    const double m = sim_max_from(res.max_abs_s, res.windows, 2);
    sim_run_free(&res);
    return m;
}

// With d = 0 the dynamics are s[k+1] = f(s[k]), f(s) = (1-rho) s - eps s/(|s|+delta). Near 0 the
// slope is 1 - rho - eps/delta; below -1 (eps/delta > 2 - rho) the origin repels and s settles on
// the 2-cycle f(s) = -s, i.e. |s| = eps/(2-rho) - delta. Case 3: 0.18/1.6 - 0.1 = 0.0125; case 5:
// 0.85/1.6 - 0.5 = 0.03125. Case 2 (eps/delta = 1 < 1.6) converges to 0, down to the float32
// rounding of y at 20 mm (ulp 1.9e-6; 1e-5 allows a few ulps). 1e-5 on the cycle amplitude is
// the same rounding.
TEST(PaperReachingLaw, LargeEpsOverDeltaSettlesOnThePeriodTwoCycleEvenWithoutDisturbance)
{
    EXPECT_NEAR(steady_max_s_without_disturbance("paper-case3"), 0.18 / 1.6 - 0.1, 1e-5);
    EXPECT_NEAR(steady_max_s_without_disturbance("paper-case5"), 0.85 / 1.6 - 0.5, 1e-5);
    EXPECT_LT(steady_max_s_without_disturbance("paper-case2"), 1e-5);
}

} // namespace
