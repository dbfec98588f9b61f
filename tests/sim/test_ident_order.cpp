// SPDX-License-Identifier: MIT
// The model order for the law (sim/ident_order.h): validation NRMSE, then the design step.
// Data: servo_sim identify's default experiment on the pmslm axes (PRBS, 20 ms bits, 30 s,
// seed 7), so each case is what `servo_sim identify --plant pmslm --axis ...` chooses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

extern "C" {
#include "servo/smrc_pp_design.h"
#include "sim/ident_order.h"
#include "sim/identify.h"
#include "sim/plant_pmslm.h"
#include "sim/plants.h"
}

namespace {

struct Data {
    std::vector<double> u, y;
    double ts_s = 0.0;
};

// The identify command's default excitation on the pmslm plant with the given overrides.
Data log_axis(const std::vector<std::string> &overrides)
{
    pmslm_params_t p;
    pmslm_params_default(&p);
    char err[256];
    for (const auto &o : overrides) {
        EXPECT_EQ(0, pmslm_params_set(&p, o.c_str(), err, sizeof err)) << err;
    }
    sim_plant_pmslm_params(&p);
    plant_t plant;
    EXPECT_EQ(0, sim_plant_open("pmslm", &plant));
    Data d;
    d.ts_s = plant.ts_s;
    const int32_t hold = (int32_t)std::lround(0.02 / d.ts_s);
    const int32_t n = (int32_t)std::floor(30.0 / d.ts_s + 0.5);
    d.u.resize((size_t)n);
    d.y.resize((size_t)n);
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, hold, 7u, n, d.ts_s);
    (void)ident_log_plant("pmslm", &x, n, 0.0, 7u, d.u.data(), d.y.data());
    pmslm_params_default(&p);
    sim_plant_pmslm_params(&p); // the next test starts on the default axis
    return d;
}

// Every property of the rule, checked against the candidates themselves.
void expect_rule(const ident_select_t &s, const ident_order_t &o)
{
    double best = INFINITY;
    for (int32_t i = 0; i < s.count; ++i) {
        const ident_candidate_t &c = s.cand[i];
        if (c.nb == 1 && c.ok) {
            EXPECT_EQ(IDENT_DESIGN_NO_ZERO, o.verdict[i]) << c.na << "," << c.nb;
        }
        if (o.verdict[i] == IDENT_DESIGN_CLEAN) {
            best = std::fmin(best, c.nrmse);
        }
    }
    ASSERT_GT(o.clean_count, 0);
    const ident_candidate_t &ch = s.cand[s.chosen];
    EXPECT_EQ(IDENT_DESIGN_CLEAN, o.verdict[s.chosen]);
    EXPECT_LE(ch.nrmse, IDENT_ORDER_SPREAD * best);
    for (int32_t i = 0; i < s.count; ++i) {
        const ident_candidate_t &c = s.cand[i];
        if (o.verdict[i] != IDENT_DESIGN_CLEAN || !(c.nrmse <= IDENT_ORDER_SPREAD * best)) {
            continue;
        }
        // nothing clean and within the spread is simpler, or as simple and better validated
        EXPECT_GE(c.na + c.nb, ch.na + ch.nb) << c.na << "," << c.nb;
        if (c.na + c.nb == ch.na + ch.nb) {
            EXPECT_GE(c.nrmse, ch.nrmse) << c.na << "," << c.nb;
        }
    }
    EXPECT_EQ(ch.na, s.fit.model.na);
    EXPECT_EQ(ch.nb, s.fit.model.nb);
    EXPECT_EQ(ch.nrmse, s.validation_nrmse);
}

int32_t index_of(const ident_select_t &s, int32_t na, int32_t nb)
{
    for (int32_t i = 0; i < s.count; ++i) {
        if (s.cand[i].na == na && s.cand[i].nb == nb) {
            return i;
        }
    }
    return -1;
}

// ident_arx_select then ident_order_choose on d, as `servo_sim identify` does; the NRMSE's own
// choice in *by_nrmse.
void select_and_choose(const Data &d, ident_select_t &s, ident_order_t &o, int32_t *by_nrmse)
{
    const int32_t n = (int32_t)d.u.size();
    char err[256];
    ASSERT_EQ(0, ident_arx_select(d.u.data(), d.y.data(), n, 4, 4, IDENT_FIT_FRACTION_DEFAULT, &s,
                                  err, sizeof err)) << err;
    *by_nrmse = s.chosen;
    ASSERT_EQ(0, ident_order_choose(d.u.data(), d.y.data(), n, d.ts_s, &s, &o, err, sizeof err))
        << err;
    EXPECT_EQ(*by_nrmse, o.nrmse_choice);
}

} // namespace

// The x2 velocity-scale axis: validation alone takes ARX(4,4), whose design cancels a complex
// zero pair at |z| = 0.78 only after widening the radius to 0.8 (axes_bench: 215 um); the rule
// takes a clean, simpler model instead.
TEST(IdentOrder, SkipsTheModelWhoseDesignWidensTheCancelRadius)
{
    const Data d = log_axis({"vel_scale_m_s_per_v=0.1248"});
    ident_select_t s{};
    ident_order_t o{};
    int32_t by_nrmse = -1;
    select_and_choose(d, s, o, &by_nrmse);
    EXPECT_EQ(IDENT_DESIGN_WIDENED, o.verdict[by_nrmse]) << "the NRMSE choice's design";
    EXPECT_NE(by_nrmse, s.chosen);
    expect_rule(s, o);
    EXPECT_EQ(IDENT_DESIGN_WIDENED, o.verdict[index_of(s, 4, 4)]);
}

// The 1 kHz velocity-mode axis: validation alone takes ARX(1,2), whose period memory learns
// with ||Q H||_1 > 0.8 (no lag-N bound); the rule takes a clean model.
TEST(IdentOrder, SkipsTheModelWithoutALagNBound)
{
    const Data d = log_axis({"latency_s=0.0001", "ts_s=0.001"});
    ident_select_t s{};
    ident_order_t o{};
    int32_t by_nrmse = -1;
    select_and_choose(d, s, o, &by_nrmse);
    EXPECT_EQ(IDENT_DESIGN_SLOW, o.verdict[o.nrmse_choice]);
    EXPECT_NE(o.nrmse_choice, s.chosen);
    expect_rule(s, o);
}

// Where the NRMSE's choice is clean and nothing simpler is within the spread (mass 6 kg: ARX(3,3),
// the only clean model within 3 x of the best), the choice stands and no refit is needed.
TEST(IdentOrder, KeepsACleanChoice)
{
    const Data d = log_axis({"mass_kg=6"});
    ident_select_t s{};
    ident_order_t o{};
    int32_t by_nrmse = -1;
    select_and_choose(d, s, o, &by_nrmse);
    expect_rule(s, o);
    EXPECT_EQ(by_nrmse, s.chosen);
    EXPECT_EQ(3, s.cand[s.chosen].na);
    EXPECT_EQ(3, s.cand[s.chosen].nb);
    // no refit: the fit is ident_arx_select's, bit for bit
    ident_select_t again{};
    char err[256];
    ASSERT_EQ(0, ident_arx_select(d.u.data(), d.y.data(), (int32_t)d.u.size(), 4, 4,
                                  IDENT_FIT_FRACTION_DEFAULT, &again, err, sizeof err)) << err;
    EXPECT_EQ(0, std::memcmp(&again.fit, &s.fit, sizeof s.fit));
}

// No clean candidate (10 kHz current mode: one tick of motion is half a count, every fit is poor
// and every design refused or slow): the NRMSE choice stands and clean_count says so.
TEST(IdentOrder, FallsBackToTheNrmseChoiceWhenNothingIsClean)
{
    const Data d = log_axis({"latency_s=0.00002", "ts_s=0.0001", "mode=1"});
    ident_select_t s{};
    ident_order_t o{};
    int32_t by_nrmse = -1;
    select_and_choose(d, s, o, &by_nrmse);
    EXPECT_EQ(0, o.clean_count);
    EXPECT_EQ(by_nrmse, s.chosen);
    for (int32_t i = 0; i < s.count; ++i) {
        EXPECT_NE(IDENT_DESIGN_CLEAN, o.verdict[i]) << i;
    }
}

TEST(IdentOrder, RefusesBadArgumentsAndChangesNothing)
{
    const Data d = log_axis({});
    const int32_t n = (int32_t)d.u.size();
    ident_select_t s{};
    char err[256];
    ASSERT_EQ(0, ident_arx_select(d.u.data(), d.y.data(), n, 4, 4, IDENT_FIT_FRACTION_DEFAULT, &s,
                                  err, sizeof err)) << err;
    const ident_select_t before = s;
    ident_order_t o{};
    o.clean_count = -7;
    for (double ts : {0.0, -0.01, (double)NAN, (double)INFINITY}) {
        err[0] = '\0';
        EXPECT_EQ(-1, ident_order_choose(d.u.data(), d.y.data(), n, ts, &s, &o, err, sizeof err));
        EXPECT_NE(std::string::npos, std::string(err).find("positive and finite")) << err;
    }
    s.chosen = -1;
    EXPECT_EQ(-1, ident_order_choose(d.u.data(), d.y.data(), n, d.ts_s, &s, &o, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("no order chosen")) << err;
    s.chosen = before.chosen;
    EXPECT_EQ(0, std::memcmp(&before, &s, sizeof s));
    EXPECT_EQ(-7, o.clean_count);
}

TEST(IdentOrder, VerdictNames)
{
    EXPECT_STREQ("clean", ident_design_verdict_name(IDENT_DESIGN_CLEAN));
    EXPECT_STREQ("no-zero", ident_design_verdict_name(IDENT_DESIGN_NO_ZERO));
    EXPECT_STREQ("refused", ident_design_verdict_name(IDENT_DESIGN_REFUSED));
    EXPECT_STREQ("widened", ident_design_verdict_name(IDENT_DESIGN_WIDENED));
    EXPECT_STREQ("slow", ident_design_verdict_name(IDENT_DESIGN_SLOW));
    EXPECT_STREQ("not-fit", ident_design_verdict_name(IDENT_DESIGN_NOT_FIT));
    EXPECT_STREQ("not-fit", ident_design_verdict_name(99));
}
