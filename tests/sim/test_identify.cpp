// SPDX-License-Identifier: MIT
// ARX(2,2) identification (host_sim/sim/src/identify.c) and the model parameter file.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <unistd.h>

extern "C" {
#include "sim/identify.h"
#include "sim/plants.h"
}

namespace {

const double kPaper[4] = {PLANT_PAPER_A1, PLANT_PAPER_A2, PLANT_PAPER_B1, PLANT_PAPER_B2};

double coef(const ident_result_t &f, int j)
{
    const double c[4] = {f.model.a1, f.model.a2, f.model.b1, f.model.b2};
    return c[j];
}

// An open-loop PRBS run of n samples on a plant opened by name; w[k] white, noise_sd (mm or N).
ident_result_t excite(const char *plant_name, int n, double noise_sd, unsigned seed)
{
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, seed, n, PLANT_PAPER_TS_S);
    std::vector<double> u(n), y(n);
    EXPECT_EQ(0, ident_log_plant(plant_name, &x, n, noise_sd, seed, u.data(), y.data()));
    ident_result_t f{};
    char err[256];
    EXPECT_EQ(0, ident_arx22(u.data(), y.data(), n, &f, err, sizeof err)) << err;
    return f;
}

TEST(Identify, NoiseFreePaperModelIsRecoveredToRoundoff)
{
    const ident_result_t f = excite("paper", 600, 0.0, 3);
    for (int j = 0; j < 4; ++j) {
        EXPECT_NEAR(kPaper[j], coef(f, j), 1e-9) << "coefficient " << j;
    }
}

// With white equation error (the ARX noise model) least squares is unbiased and its standard
// error is sigma * ||row of R^-1||. The tolerance is 4 standard errors (a false alarm about
// once in 16 000 per coefficient), and the run is long enough that 4 se < 0.01 on every one.
TEST(Identify, NoisyPaperModelIsRecoveredWithinFourStandardErrors)
{
    const double sd_mm = 0.01; // 2 encoder counts of equation noise per sample
    const ident_result_t f = excite("paper", 3000, sd_mm, 11);
    for (int j = 0; j < 4; ++j) {
        EXPECT_LT(4.0 * f.std_err[j], 0.01) << "coefficient " << j;
        EXPECT_NEAR(kPaper[j], coef(f, j), 4.0 * f.std_err[j]) << "coefficient " << j;
    }
    EXPECT_NEAR(sd_mm, f.residual_rms_mm, 0.1 * sd_mm);
}

// The physical axis is not an ARX(2,2) system (friction, cogging, a 1 ms latency and a PI
// velocity loop), so the fit is an approximation; calibrated to land within 0.02 of each of the
// paper's coefficients and within 2 % on the velocity gain (b1 + b2) / (1 - a2).
TEST(Identify, PmslmAxisLandsNearThePapersModel)
{
    const ident_result_t f = excite("pmslm", 3000, 0.0, 7);
    for (int j = 0; j < 4; ++j) {
        EXPECT_NEAR(kPaper[j], coef(f, j), 0.02) << "coefficient " << j;
    }
    const double gain = (f.model.b1 + f.model.b2) / (1.0 - f.model.a2);
    const double paper_gain = (PLANT_PAPER_B1 + PLANT_PAPER_B2) / (1.0 - PLANT_PAPER_A2);
    EXPECT_NEAR(paper_gain, gain, 0.02 * paper_gain);
    EXPECT_GT(f.r2_increment, 0.999);
}

TEST(Identify, ConstantInputIsRefusedAsNotExciting)
{
    std::vector<double> u(50, 1.0), y(50);
    for (int k = 0; k < 50; ++k) {
        y[k] = 0.5 * k;
    }
    ident_result_t f{};
    char err[256] = "";
    EXPECT_EQ(-1, ident_arx22(u.data(), y.data(), 50, &f, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("excite"));
}

// A temporary path of this process's own: ctest runs the plain and sanitized copies at once.
std::string tmp_path(const std::string &name)
{
    return std::string(::testing::TempDir()) + std::to_string(getpid()) + "_" + name;
}

std::string write_tmp(const char *name, const char *text)
{
    const std::string path = tmp_path(name);
    FILE *f = std::fopen(path.c_str(), "w");
    std::fputs(text, f);
    std::fclose(f);
    return path;
}

TEST(Identify, ModelFileRoundTrips)
{
    ident_result_t f{};
    f.model = {-0.87, -0.13, 0.51, 0.2};
    const std::string path = tmp_path("model_rt.txt");
    char err[256];
    ASSERT_EQ(0, ident_model_save(path.c_str(), &f, "test", err, sizeof err)) << err;
    sim_model_t m{};
    ASSERT_EQ(0, ident_model_load(path.c_str(), &m, err, sizeof err)) << err;
    EXPECT_DOUBLE_EQ(-0.87, m.a1);
    EXPECT_DOUBLE_EQ(0.2, m.b2);
}

struct BadFile {
    const char *text;
    const char *expect; // substring of the message after "FILE:"
};

TEST(Identify, MalformedModelFileIsRefusedWithLineAndReason)
{
    const BadFile cases[] = {
        {"a1 = -0.87\na2 = oops\nb1 = 0.5\nb2 = 0.2\n", ":2: value of 'a2' is not a finite"},
        {"a1 = -0.87\nfoo = 1\n", ":2: unknown key 'foo'"},
        {"a1 = -0.87\na1 = -0.8\n", ":2: key 'a1' given twice"},
        {"# c\na1 -0.87\n", ":2: expected 'key = value'"},
        {"a1 = -0.87\na2 = -0.13\nb1 = 0.5\n", ":3: end of file: key 'b2' is missing"},
        {"a1 = 1\na2 = 1\nb1 = 0\nb2 = 1\n", ": b1 = 0"},
    };
    int i = 0;
    for (const BadFile &c : cases) {
        const std::string path = write_tmp(("bad_model_" + std::to_string(i++)).c_str(), c.text);
        sim_model_t m = {1.0, 2.0, 3.0, 4.0};
        char err[512] = "";
        EXPECT_EQ(-1, ident_model_load(path.c_str(), &m, err, sizeof err)) << c.text;
        EXPECT_NE(std::string::npos, std::string(err).find(path + c.expect)) << err;
        EXPECT_DOUBLE_EQ(1.0, m.a1); // untouched
    }
}

TEST(Identify, MalformedCsvIsRefusedWithLineAndReason)
{
    const BadFile cases[] = {
        {"k,u,y\n0,1,2\n1,x,3\n", ":3: u is not a finite number"},
        {"k,u,y\n0,1,2\n1,1\n", ":3: 2 fields, the header has 3"},
        {"k,v,w\n0,1,2\n", ":1: header needs columns 'u' and 'y'"},
        {"u,y\n1,2\n", ":2: 1 data lines: need at least 8"},
    };
    int i = 0;
    for (const BadFile &c : cases) {
        const std::string path = write_tmp(("bad_csv_" + std::to_string(i++)).c_str(), c.text);
        double *u = nullptr, *y = nullptr;
        int32_t n = 0;
        char err[512] = "";
        EXPECT_EQ(-1, ident_csv_load(path.c_str(), &u, &y, &n, err, sizeof err)) << c.text;
        EXPECT_NE(std::string::npos, std::string(err).find(path + c.expect)) << err;
        EXPECT_EQ(nullptr, u);
    }
}

} // namespace
