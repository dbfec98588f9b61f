// SPDX-License-Identifier: MIT
// The drive's parameter file (host_sim/sim/src/params_file.c): the round trip, every refusal
// with its line, the SET_PARAM order, and the file's set as a servo_sim run configuration.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <unistd.h>

extern "C" {
#include "servo/app/params.h"
#include "servo/app/servo_derive.h"
#include "sim/params_file.h"
#include "sim/scenario.h"
#include "sim/sim_run.h"
}

namespace {

std::string tmp_path(const char *name)
{
    return std::string("/tmp/test_params_file_") + std::to_string((long)getpid()) + "_" + name;
}

std::string write_text(const char *name, const std::string &text)
{
    const std::string p = tmp_path(name);
    FILE *f = std::fopen(p.c_str(), "w");
    EXPECT_NE(nullptr, f);
    std::fputs(text.c_str(), f);
    std::fclose(f);
    return p;
}

int32_t index_of(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (std::strcmp(params_desc(i)->name, name) == 0) {
            return i;
        }
    }
    return -1;
}

// An ARX(3,3) set with every kind of value changed from its default.
servo_params_t changed_set()
{
    servo_params_t p;
    params_defaults(&p);
    p.model_na = 3;
    p.model_nb = 3;
    p.a1 = -1.6f;
    p.a2 = 0.68f;
    p.a3 = -0.08f;
    p.b1 = 0.5f;
    p.b2 = 0.2f;
    p.b3 = 0.01f;
    p.eps_mm = 0.00713f;
    p.big_delta_mm = 0.0512f;
    p.q_filter = 2;
    p.law_form = 2;
    p.sliding_pole_hz = 7.5f;
    p.cmd_limit_v = 9.5f;
    EXPECT_EQ(SERVO_OK, params_check(&p));
    return p;
}

} // namespace

TEST(ParamsFile, EveryParameterRoundTripsBitForBit)
{
    const servo_params_t p = changed_set();
    const std::string path = tmp_path("all.params");
    char err[512];
    ASSERT_EQ(0, params_file_write_set(path.c_str(), &p, nullptr, 0, "test", err, sizeof err)) << err;
    params_file_t pf;
    ASSERT_EQ(0, params_file_read(path.c_str(), 100, &pf, err, sizeof err)) << err;
    EXPECT_EQ(0, std::memcmp(&p, &pf.set, sizeof p)); // 9 digits: a float reads back exactly
    EXPECT_EQ(params_count(), pf.count);
    EXPECT_EQ(0, pf.index[0]);
    EXPECT_EQ(3, pf.line[0]); // after the two comment lines
    // the (name, value) writer, as commission_fit's candidates carry them
    const commission_param_t pairs[] = {{"model_na", 3}, {"model_nb", 3}, {"a1", -1.6}, {"a2", 0.68},
                                        {"a3", -0.08}, {"b1", 0.5}, {"b2", 0.2}, {"b3", 0.01},
                                        {"q_filter", 2}, {"eps_mm", 0.00713}};
    const int32_t n = (int32_t)(sizeof pairs / sizeof pairs[0]);
    ASSERT_EQ(0, params_file_write(path.c_str(), pairs, n, err, sizeof err)) << err;
    ASSERT_EQ(0, params_file_read(path.c_str(), 100, &pf, err, sizeof err)) << err;
    EXPECT_EQ(n, pf.count);
    EXPECT_EQ(-0.08f, pf.set.a3);
    EXPECT_EQ(0.00713f, pf.set.eps_mm);
    EXPECT_EQ(2, pf.set.q_filter);
    EXPECT_EQ(0.8f, pf.set.rho); // not in the file: the drive's default
    const commission_param_t bad[] = {{"model_na", 2.5}};
    EXPECT_EQ(-1, params_file_write(path.c_str(), bad, 1, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("model_na = 2.5 is not a whole number"));
    const commission_param_t unknown[] = {{"gain", 1.0}};
    EXPECT_EQ(-1, params_file_write(path.c_str(), unknown, 1, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("the drive has no parameter 'gain'"));
    std::remove(path.c_str());
}

TEST(ParamsFile, CommentsBlanksAndSpacingAreAllowed)
{
    const std::string p = write_text("ok.params", "# header\n\n  rho=0.7   # the law\n\teps_mm =\t0.004\r\n"
                                                  "model_nb = 3\nb3 = -0.01\n");
    params_file_t pf;
    char err[512];
    ASSERT_EQ(0, params_file_read(p.c_str(), 100, &pf, err, sizeof err)) << err;
    EXPECT_EQ(4, pf.count);
    EXPECT_EQ(0.7f, pf.set.rho);
    EXPECT_EQ(0.004f, pf.set.eps_mm);
    EXPECT_EQ(3, pf.line[0]);
    EXPECT_EQ(6, pf.line[3]);
    std::remove(p.c_str());
}

// Each refusal names the file and the line, and gives nothing (out untouched).
TEST(ParamsFile, EveryRefusalNamesItsLineAndGivesNothing)
{
    struct Case {
        const char *text;
        int32_t rate_hz;
        const char *expect;
    };
    const Case cases[] = {
        {"rho = 0.8\n# c\nrho 0.7\n", 100, ":3: missing '=' (want name = value)"},
        {"\n= 0.7\n", 100, ":2: missing parameter name before '='"},
        {"rho = 0.8\ngain = 3\n", 100, ":2: unknown parameter 'gain'"},
        {"eps_mm = 0.01x\n", 100, ":1: value of 'eps_mm' is not a number: '0.01x'"},
        {"eps_mm =\n", 100, ":1: value of 'eps_mm' is not a number: ''"},
        {"eps_mm = nan\n", 100, ":1: value of 'eps_mm' is not a number: 'nan'"},
        {"band_m = 2.5\n", 100, ":1: value of 'band_m' is not an integer: '2.5'"},
        {"rho = 0.8\n\neps_mm = 0.004\nrho = 0.7\n", 100, ":4: duplicate 'rho' (first set on line 1)"},
        // the firmware's single-value check (params_set_bits: type, finite, the table's range)
        {"eps_mm = 17\n", 100, ":1: eps_mm = 17 refused by the drive (range): its range is 0..16"},
        {"rho = 1e39\n", 100, ":1: rho = 1e39 refused by the drive (not_finite)"},
        {"node_id = 64\n", 100, ":1: node_id = 64 refused by the drive (range): its range is 1..63"},
        // the firmware's whole-set check (params_check): the line whose value makes it fail
        {"pos_min_mm = 100\npos_max_mm = 50\n", 100,
         ":2: pos_max_mm = 50 refused by the drive's parameter check with the rest of the file: range"},
        {"model_na = 2\na3 = 0.1\nrho = 0.7\n", 100,
         ":2: a3 = 0.1 refused by the drive's parameter check with the rest of the file: range"},
        // the design at the rate (servo_derive_check): law (18) asked of an ARX(2,3) model
        {"model_nb = 3\nb3 = -0.01\nlaw_form = 1\n", 100,
         ":3: law_form = 1 refused by the drive's design step with the rest of the file: range"},
        {"sliding_pole_hz = 60\n", 100,
         ":1: sliding_pole_hz = 60 refused by the drive's design step with the rest of the file"},
    };
    for (const Case &c : cases) {
        const std::string p = write_text("bad.params", c.text);
        params_file_t pf;
        std::memset(&pf, 0x5A, sizeof pf);
        params_file_t before;
        std::memcpy(&before, &pf, sizeof pf);
        char err[512] = "";
        EXPECT_EQ(-1, params_file_read(p.c_str(), c.rate_hz, &pf, err, sizeof err)) << c.text;
        EXPECT_NE(std::string::npos, std::string(err).find(p + c.expect)) << err;
        EXPECT_EQ(0, std::memcmp(&before, &pf, sizeof pf)) << c.text;
        std::remove(p.c_str());
    }
    // the design check belongs to a rate: without one (0) the same files pass params_check
    const std::string p = write_text("rate.params", "model_nb = 3\nb3 = -0.01\nlaw_form = 1\n");
    params_file_t pf;
    char err[512];
    EXPECT_EQ(0, params_file_read(p.c_str(), 0, &pf, err, sizeof err)) << err;
    std::remove(p.c_str());
    EXPECT_EQ(-1, params_file_read("/nonexistent/x.params", 100, &pf, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("/nonexistent/x.params: cannot open"));
    const std::string lp = write_text("long.params", "rho = 0.8\n# " + std::string(1100, 'x') + "\n");
    EXPECT_EQ(-1, params_file_read(lp.c_str(), 100, &pf, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find(lp + ":2: line too long")) << err;
    std::remove(lp.c_str());
}

// The frames in the file's order would be refused (b3 before model_nb = 3, a4 before
// model_na = 4): the order found sends the orders first, and every frame of it is accepted by the
// drive's own checks from its defaults on, ending on the file's set.
TEST(ParamsFile, SendOrderTakesTheDriveFromItsDefaultsOneAcceptedFrameAtATime)
{
    const std::string p = write_text("order.params",
                                     "b3 = -0.07\na4 = 0.01\na3 = -0.1\nmodel_nb = 3\na1 = -1.5\n"
                                     "a2 = 0.59\nmodel_na = 4\nb1 = 0.51\nb2 = -0.09\n");
    params_file_t pf;
    char err[512];
    ASSERT_EQ(0, params_file_read(p.c_str(), 100, &pf, err, sizeof err)) << err;
    int32_t order[PARAMS_FILE_MAX];
    ASSERT_EQ(0, params_file_send_order(&pf, 100, order, err, sizeof err)) << err;
    servo_params_t cur;
    params_defaults(&cur);
    // the file's first frame alone is refused: that is why an order is needed
    {
        servo_params_t t = cur;
        params_value_t v;
        (void)params_get(&pf.set, index_of("b3"), &v);
        EXPECT_NE(SERVO_OK, params_set(&t, index_of("b3"), &v));
    }
    for (int32_t j = 0; j < pf.count; ++j) {
        params_value_t v;
        ASSERT_EQ(SERVO_OK, params_get(&pf.set, order[j], &v));
        ASSERT_EQ(SERVO_OK, params_set(&cur, order[j], &v)) << params_desc(order[j])->name;
        ASSERT_EQ(SERVO_OK, servo_derive_check(&cur, 100)) << params_desc(order[j])->name;
    }
    EXPECT_EQ(0, std::memcmp(&pf.set, &cur, sizeof cur));
    std::remove(p.c_str());
}

// The run takes the drive's law from the set: values as the shortest decimal of the drive's
// float, the order lowered as the drive lowers it, d* and Delta by the run's law.
TEST(ParamsFile, RunConfigurationIsTheDrivesLaw)
{
    const std::string p = write_text("run.params",
                                     "model_na = 3\nmodel_nb = 3\na1 = -0.8699\na2 = -0.1301\n"
                                     "b1 = 0.5099\nb2 = 0.1952\nb3 = 0.01\nrho = 0.7\neps_mm = 0.004\n"
                                     "dstar_mm = 0.001\nd1star_mm = 0.002\nbig_delta1_mm = 0.03\n"
                                     "law_form = 2\nsliding_pole_hz = 8\nq_filter = 3\n"
                                     "cmd_limit_v = 7.5\nc1 = -0.4\nnode_id = 5\n");
    params_file_t pf;
    char err[512];
    ASSERT_EQ(0, params_file_read(p.c_str(), 100, &pf, err, sizeof err)) << err;
    sim_run_cfg_t cfg = sim_scenario_find("pmslm-tracking-smrc")->cfg;
    ASSERT_EQ(0, params_file_run_cfg(&pf, 0.01, &cfg, err, sizeof err)) << err;
    EXPECT_EQ(2, cfg.model.na); // a3 = 0: ARX(2,3), as servo_derive_model takes it
    EXPECT_EQ(3, cfg.model.nb);
    EXPECT_EQ(-0.8699, cfg.model.a[0]); // the decimal, not (double)-0.8699f
    EXPECT_EQ(0.01, cfg.model.b[2]);
    EXPECT_EQ(0.0, cfg.model.a[2]);
    EXPECT_EQ(0.7, cfg.rho);
    EXPECT_EQ(0.004, cfg.eps);
    EXPECT_EQ(0.01, cfg.delta); // the drive's default
    EXPECT_EQ(-0.4, cfg.c1);
    EXPECT_EQ(1.0, cfg.c2);
    EXPECT_EQ(0.001, cfg.dstar); // SMRC: d*, Delta
    EXPECT_EQ(0.2, cfg.big_delta);
    EXPECT_EQ(SIM_FORM_PP, cfg.form);
    EXPECT_EQ(8.0, cfg.pole_hz);
    EXPECT_EQ(3, cfg.q_filter);
    EXPECT_EQ(7.5, cfg.u_max);
    EXPECT_EQ(0.01, cfg.model_ts_s);
    EXPECT_EQ(-1.0, cfg.cancel_radius);
    sim_run_cfg_t smc = sim_scenario_find("pmslm-tracking-smc")->cfg;
    ASSERT_EQ(0, params_file_run_cfg(&pf, 0.01, &smc, err, sizeof err)) << err;
    EXPECT_EQ(0.002, smc.dstar); // SMC: d1*, Delta1
    EXPECT_EQ(0.03, smc.big_delta);
    EXPECT_EQ(0.0, params_file_float_decimal(0.0f));
    EXPECT_EQ(0.1, params_file_float_decimal(0.1f));
    EXPECT_EQ(1e-6, params_file_float_decimal(1e-6f));
    std::remove(p.c_str());
    // a rate the plant does not run at is refused with its line
    const std::string q = write_text("rate.params", "rho = 0.8\nctrl_rate_hz = 1000\n");
    ASSERT_EQ(0, params_file_read(q.c_str(), 100, &pf, err, sizeof err)) << err;
    const sim_run_cfg_t before = cfg;
    EXPECT_EQ(-1, params_file_run_cfg(&pf, 0.01, &cfg, err, sizeof err));
    EXPECT_NE(std::string::npos,
              std::string(err).find(q + ":2: ctrl_rate_hz = 1000: the simulated plant steps at 100 Hz"))
        << err;
    EXPECT_EQ(0, std::memcmp(&before, &cfg, sizeof cfg));
    std::remove(q.c_str());
}
