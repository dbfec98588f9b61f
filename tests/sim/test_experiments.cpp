// SPDX-License-Identifier: MIT
// Section 5.2's experiments on the pmslm axis: the targets, measured on the runs the
// README table reports. The plant's friction and cogging are the disturbance; the controllers
// run with the paper's gains and the paper's identified model, untouched.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

extern "C" {
#include "sim/scenario.h"
#include "sim/sim_run.h"
}

namespace {

constexpr double kCountMm = 0.005;
constexpr int32_t kSteadyFrom = 2; // windows: the start-up SMC period and one to settle

struct ExpRun {
    sim_run_cfg_t cfg{};
    sim_run_result_t res{};
    sim_steady_t st{};
};

class Experiments : public ::testing::Test {
protected:
    static std::map<std::string, ExpRun> *runs;

    static void SetUpTestSuite() { runs = new std::map<std::string, ExpRun>(); }

    static void TearDownTestSuite()
    {
        for (auto &kv : *runs) {
            sim_run_free(&kv.second.res);
        }
        delete runs;
        runs = nullptr;
    }

    static void add(const std::string &key, const char *scenario, const char *controller)
    {
        ExpRun r;
        const sim_scenario_t *s = sim_scenario_find(scenario);
        ASSERT_NE(nullptr, s) << scenario;
        r.cfg = s->cfg;
        ASSERT_EQ(0, sim_controller_apply(controller, &r.cfg)) << controller;
        char err[256];
        ASSERT_EQ(0, sim_run(&r.cfg, nullptr, &r.res, err, sizeof err)) << err;
        r.st = sim_steady(&r.res, r.cfg.n_period, kSteadyFrom);
        (*runs)[key] = r;
    }

    // Runs on first use only: ctest starts one process per test, so each pays for its own.
    static const ExpRun &get(const std::string &key)
    {
        if (runs->count(key) == 0) {
            const bool pos = (key.rfind("pos-", 0) == 0);
            add(key, pos ? "pmslm-positioning" : "pmslm-tracking-smc",
                key.substr(key.find('-') + 1).c_str());
        }
        return runs->at(key);
    }
};

std::map<std::string, ExpRun> *Experiments::runs = nullptr;

TEST_F(Experiments, TrackingScenariosRunThePapersGainsOnThePmslmAxis)
{
    const sim_scenario_t *s = sim_scenario_find("pmslm-tracking-smrc");
    ASSERT_NE(nullptr, s);
    EXPECT_STREQ("pmslm", s->cfg.plant);
    EXPECT_EQ(SIM_LAW_SMRC, s->cfg.law);
    EXPECT_DOUBLE_EQ(0.8, s->cfg.rho);
    EXPECT_DOUBLE_EQ(0.005, s->cfg.eps);
    EXPECT_DOUBLE_EQ(0.01, s->cfg.delta);
    EXPECT_DOUBLE_EQ(-0.5, s->cfg.c1);
    EXPECT_EQ(400, s->cfg.n_period);
    EXPECT_DOUBLE_EQ(50.0, s->cfg.ref.amp_mm);
}

// Paper: "about 20 um and periodic" on hardware. Here: 15..35 um, correlation at lag N > 0.8.
TEST_F(Experiments, SmcSteadyTrackingErrorIsAbout20umAndPeriodic)
{
    const ExpRun &smc = get("track-smc");
    EXPECT_GT(smc.st.max_abs_e_mm, 0.015);
    EXPECT_LT(smc.st.max_abs_e_mm, 0.035);
    EXPECT_GT(smc.st.acf_lag_n, 0.8);
}

TEST_F(Experiments, SmrcSteadyMaxErrorIsWithinTwoCounts)
{
    EXPECT_LE(get("track-smrc").st.max_abs_e_mm, 2.0 * kCountMm);
}

TEST_F(Experiments, SmrcRmsIsAFifthOfSmcsAndOfThePids)
{
    const double smrc = get("track-smrc").st.rms_e_mm;
    EXPECT_LE(smrc, get("track-smc").st.rms_e_mm / 5.0);
    EXPECT_LE(smrc, get("track-pid").st.rms_e_mm / 5.0);
}

TEST_F(Experiments, SmrcErrorIsNoLongerPeriodic)
{
    const double smrc = get("track-smrc").st.acf_lag_n;
    EXPECT_LT(std::fabs(smrc), 0.3);
    EXPECT_LT(smrc, get("track-smc").st.acf_lag_n - 0.5);
}

TEST_F(Experiments, SmrcLearnsPeriodByPeriod)
{
    const ExpRun &r = get("track-smrc");
    // Window 0 runs the start-up SMC; after learning the RMS is far below it.
    EXPECT_LT(r.res.rms_e_mm[r.res.windows - 1], r.res.rms_e_mm[0] / 3.0);
}

TEST_F(Experiments, GaosExponentialLawRunsTheSameCodeWithDeltaZero)
{
    const ExpRun &r = get("track-smc-exp");
    EXPECT_DOUBLE_EQ(0.0, r.cfg.delta);
    EXPECT_EQ(SIM_LAW_SMC, r.cfg.law);
    EXPECT_LT(r.st.max_abs_e_mm, 0.05);
}

TEST_F(Experiments, CommandsStayInsideTheAmplifiersRange)
{
    for (const char *k : {"track-smc", "track-smrc", "track-pid", "pos-smc"}) {
        EXPECT_LE(get(k).st.max_abs_u, 10.0) << k;
    }
}

// The move ends at t = 3 s; from 3.5 s on the encoder reads 40 mm within +-2 counts, and the
// true position never passes 40 mm by more than 10 um.
TEST_F(Experiments, PositioningSettlesWithinTwoCountsWithoutOvershoot)
{
    const ExpRun &r = get("pos-smc");
    double worst_counts = 0.0;
    double over_mm = -1.0;
    for (int32_t k = 0; k < r.res.samples; ++k) {
        const double t = 0.01 * k;
        if (t >= 3.5) {
            worst_counts = std::fmax(worst_counts, std::fabs(r.res.y_mm[k] - 40.0) / kCountMm);
        }
        if (t > 3.0) {
            over_mm = std::fmax(over_mm, r.res.e_mm[k]); // r = 40 mm: e = x - 40 mm
        }
    }
    EXPECT_LE(worst_counts, 2.0 + 1e-9);
    EXPECT_LE(over_mm, 0.010);
}

} // namespace
