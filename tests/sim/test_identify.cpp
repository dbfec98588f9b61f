// SPDX-License-Identifier: MIT
// ARX(na, nb) identification (host_sim/sim/src/identify.c): the fit, the order chosen by
// validation, the zeros, and the model parameter file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <unistd.h>

extern "C" {
#include "sim/identify.h"
#include "sim/plant_pmslm.h"
#include "sim/plants.h"
}

namespace {

const double kPaper[4] = {PLANT_PAPER_A1, PLANT_PAPER_A2, PLANT_PAPER_B1, PLANT_PAPER_B2};

double coef(const ident_result_t &f, int j)
{
    const double c[4] = {f.model.a[0], f.model.a[1], f.model.b[0], f.model.b[1]};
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
    const double gain = (f.model.b[0] + f.model.b[1]) / (1.0 - f.model.a[1]);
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

sim_model_t model_of(int na, int nb, const std::vector<double> &a, const std::vector<double> &b)
{
    sim_model_t m{};
    m.na = na;
    m.nb = nb;
    for (int i = 0; i < na; ++i) {
        m.a[i] = a[i];
    }
    for (int j = 0; j < nb; ++j) {
        m.b[j] = b[j];
    }
    return m;
}

TEST(Identify, ModelFileRoundTripsForEveryOrder)
{
    const sim_model_t models[] = {
        model_of(1, 1, {-0.99}, {0.61}),
        model_of(2, 2, {-0.87, -0.13}, {0.51, 0.2}),
        model_of(4, 4, {-1.5, 0.25, 0.125, 0.1234567}, {0.5, -0.25, 0.0625, 1e-3}),
    };
    int i = 0;
    for (const sim_model_t &want : models) {
        ident_result_t f{};
        f.model = want;
        const std::string path = tmp_path("model_rt_" + std::to_string(i++) + ".txt");
        char err[256];
        ASSERT_EQ(0, ident_model_save(path.c_str(), &f, 0.001, "test", err, sizeof err)) << err;
        sim_model_t m{};
        double ts = -1.0;
        ASSERT_EQ(0, ident_model_load_ts(path.c_str(), &m, &ts, err, sizeof err)) << err;
        EXPECT_EQ(want.na, m.na);
        EXPECT_EQ(want.nb, m.nb);
        for (int j = 0; j < SIM_ARX_ORDER_MAX; ++j) {
            EXPECT_EQ(want.a[j], m.a[j]) << "a" << j + 1; // 9 digits written: exact for these
            EXPECT_EQ(want.b[j], m.b[j]) << "b" << j + 1;
        }
        EXPECT_DOUBLE_EQ(0.001, ts);
        // ident_model_load serves the 100 Hz simulation: a 1 kHz model is refused there.
        EXPECT_EQ(-1, ident_model_load(path.c_str(), &m, err, sizeof err));
        EXPECT_NE(std::string::npos, std::string(err).find("ts_s = 0.001, but the simulation"))
            << err;
    }
    ident_result_t f{};
    f.model = models[1];
    const std::string path = tmp_path("model_rt_paper.txt");
    char err[256];
    ASSERT_EQ(0, ident_model_save(path.c_str(), &f, PLANT_PAPER_TS_S, "test", err, sizeof err));
    sim_model_t m{};
    ASSERT_EQ(0, ident_model_load(path.c_str(), &m, err, sizeof err)) << err;
    EXPECT_DOUBLE_EQ(-0.87, m.a[0]);
    EXPECT_DOUBLE_EQ(0.2, m.b[1]);
}

// Files written before the order existed have no na, nb: they are ARX(2,2).
TEST(Identify, ModelFileWithoutOrderLoadsAsArx22)
{
    const std::string path = write_tmp("old_model.txt",
                                       "# ARX(2,2)\na1 = -0.87712744\na2 = -0.1227863\n"
                                       "b1 = 0.507806183\nb2 = 0.201943072\nts_s = 0.01\n");
    sim_model_t m{};
    double ts = 0.0;
    char err[256];
    ASSERT_EQ(0, ident_model_load_ts(path.c_str(), &m, &ts, err, sizeof err)) << err;
    EXPECT_EQ(2, m.na);
    EXPECT_EQ(2, m.nb);
    EXPECT_EQ(-0.87712744, m.a[0]);
    EXPECT_EQ(0.201943072, m.b[1]);
    EXPECT_EQ(0.0, m.a[2]);
    EXPECT_EQ(0.0, m.b[3]);
    EXPECT_EQ(0.01, ts);
    ASSERT_EQ(0, ident_model_load(path.c_str(), &m, err, sizeof err)) << err;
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
        {"a1 = -0.87\na2 = -0.13\nb1 = 0.5\n", ": missing b2"},
        {"a1 = 1\na2 = 1\nb1 = 0\nb2 = 1\n", ": b1 = 0"},
        {"na = 5\nnb = 2\na1 = 1\n", ":1: na = 5: the order must be an integer in 1..4"},
        {"na = 0\n", ":1: na = 0: the order must be an integer in 1..4"},
        {"nb = 1.5\n", ":1: nb = 1.5: the order must be an integer in 1..4"},
        {"na = 2\na1 = -0.9\na2 = 0.1\na3 = 0.01\nb1 = 0.5\nb2 = 0.2\n",
         ":4: a3 is beyond the order: the file is ARX(2,2)"},
        {"a1 = -0.9\na2 = 0.1\nb1 = 0.5\nb2 = 0.2\nb3 = 0.1\n",
         ":5: b3 is beyond the order: the file is ARX(2,2) (no nb: 2)"},
        {"a2 = 0.1\nb1 = 0.5\nb2 = 0.2\nb3 = 0.1\nna = 1\nnb = 3\n",
         ":1: a2 is beyond the order: the file is ARX(1,3)"},
        {"na = 3\nnb = 3\na1 = 1\na2 = 1\na3 = 1\nb1 = 1\nb3 = 1\n", ": missing b2"},
        {"na = 1\nnb = 1\na1 = 1\nb1 = 1\nnb = 1\n", ":5: key 'nb' given twice"},
        {"na = 1\nnb = 1\na1 = nan\nb1 = 1\n", ":3: value of 'a1' is not a finite number"},
        {"na = 1\nnb = 1\na1 = 1\nb1 = inf\n", ":4: value of 'b1' is not a finite number"},
        {"na = 1\nnb = 1\na1 = 1\nb1 = 1e999\n", ":4: value of 'b1' is not a finite number"},
        {"na = 1\nnb = 1\na1 = 1\nb1 = 1\nts_s = 0\n", ":5: ts_s = 0: the sampling period"},
    };
    int i = 0;
    for (const BadFile &c : cases) {
        const std::string path = write_tmp(("bad_model_" + std::to_string(i++)).c_str(), c.text);
        sim_model_t m = model_of(3, 1, {1.0, 2.0, 3.0}, {4.0});
        const sim_model_t before = m;
        char err[512] = "";
        EXPECT_EQ(-1, ident_model_load(path.c_str(), &m, err, sizeof err)) << c.text;
        EXPECT_NE(std::string::npos, std::string(err).find(path + c.expect)) << err;
        EXPECT_EQ(0, std::memcmp(&before, &m, sizeof m)) << c.text; // untouched
        double ts = 7.0;
        EXPECT_EQ(-1, ident_model_load_ts(path.c_str(), &m, &ts, err, sizeof err)) << c.text;
        EXPECT_EQ(0, std::memcmp(&before, &m, sizeof m)) << c.text;
        EXPECT_EQ(7.0, ts);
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

// ---- General ARX(na, nb) ----------------------------------------------------------------------

// White noise of unit variance, deterministic (Irwin-Hall of 12 uniforms from a 64-bit LCG).
struct Noise {
    uint64_t s;
    explicit Noise(uint64_t seed) : s(seed * 2654435761ULL + 12345ULL) {}
    double next()
    {
        double acc = 0.0;
        for (int i = 0; i < 12; ++i) {
            s = s * 6364136223846793005ULL + 1442695040888963407ULL;
            acc += (double)(s >> 11) * (1.0 / 9007199254740992.0);
        }
        return acc - 6.0;
    }
};

// y[k+1] = -sum a_i y[k+1-i] + sum b_j u[k+1-j] + sd e[k], u a PRBS (+-1, 1 sample per bit),
// started at rest.
void simulate(const sim_model_t &m, int n, double sd, unsigned seed, std::vector<double> &u,
              std::vector<double> &y)
{
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 1, seed, n, PLANT_PAPER_TS_S);
    Noise w(seed);
    u.assign(n, 0.0);
    y.assign(n, 0.0);
    for (int k = 0; k < n; ++k) {
        u[k] = ident_excitation_next(&x, k);
    }
    for (int k = 0; k + 1 < n; ++k) {
        double next = sd * w.next();
        for (int i = 0; i < m.na && k - i >= 0; ++i) {
            next -= m.a[i] * y[k - i];
        }
        for (int j = 0; j < m.nb && k - j >= 0; ++j) {
            next += m.b[j] * u[k - j];
        }
        y[k + 1] = next;
    }
}

double coef_of(const sim_model_t &m, int j)
{
    return (j < m.na) ? m.a[j] : m.b[j - m.na];
}

// Poles 0.9, 0.5, -0.3 and zeros of 0.5 z^2 + 0.3 z - 0.1.
const sim_model_t kArx33 = model_of(3, 3, {-1.1, 0.03, 0.135}, {0.5, 0.3, -0.1});
// Poles 0.95, 0.7, 0.6 +- 0.3i: slow and lightly damped, a hard case for the regressors.
const sim_model_t kArx42 = model_of(4, 2, {-2.85, 3.095, -1.5405, 0.29925}, {0.2, 0.1});

TEST(Identify, NoiseFreeArx33AndArx42AreRecoveredToRoundoff)
{
    for (const sim_model_t &m : {kArx33, kArx42}) {
        std::vector<double> u, y;
        simulate(m, 2000, 0.0, 5, u, y);
        ident_result_t f{};
        char err[256];
        ASSERT_EQ(0, ident_arx(u.data(), y.data(), 2000, m.na, m.nb, &f, err, sizeof err)) << err;
        EXPECT_EQ(m.na, f.model.na);
        EXPECT_EQ(m.nb, f.model.nb);
        for (int j = 0; j < m.na + m.nb; ++j) {
            EXPECT_NEAR(coef_of(m, j), coef_of(f.model, j), 1e-9) << "ARX(" << m.na << "," << m.nb
                                                                   << ") coefficient " << j;
        }
        for (int j = m.na; j < SIM_ARX_ORDER_MAX; ++j) {
            EXPECT_EQ(0.0, f.model.a[j]);
        }
        for (int j = m.nb; j < SIM_ARX_ORDER_MAX; ++j) {
            EXPECT_EQ(0.0, f.model.b[j]);
        }
        EXPECT_EQ(2000 - std::max(m.na, m.nb), f.rows);
    }
}

// White equation error is the ARX noise model, so least squares is unbiased and std_err is its
// standard deviation: 5 standard errors (a false alarm about once in 1.7 million per
// coefficient; the data are seeded, so the outcome is fixed) and every standard error below
// 0.01 so that the check means something.
TEST(Identify, NoisyArx33AndArx42AreRecoveredWithinFiveStandardErrors)
{
    for (const sim_model_t &m : {kArx33, kArx42}) {
        std::vector<double> u, y;
        const double sd = 0.02;
        simulate(m, 5000, sd, 17, u, y);
        ident_result_t f{};
        char err[256];
        ASSERT_EQ(0, ident_arx(u.data(), y.data(), 5000, m.na, m.nb, &f, err, sizeof err)) << err;
        for (int j = 0; j < m.na + m.nb; ++j) {
            EXPECT_GT(f.std_err[j], 0.0);
            EXPECT_LT(f.std_err[j], 0.01) << "coefficient " << j;
            EXPECT_NEAR(coef_of(m, j), coef_of(f.model, j), 5.0 * f.std_err[j])
                << "ARX(" << m.na << "," << m.nb << ") coefficient " << j;
        }
        for (int j = m.na + m.nb; j < IDENT_NP_MAX; ++j) {
            EXPECT_EQ(0.0, f.std_err[j]);
        }
        EXPECT_NEAR(sd, f.residual_rms_mm, 0.05 * sd);
    }
}

// The ARX(2,2) fit as it was before the general one (a verbatim copy of the 4-parameter Givens
// QR): ident_arx(.., 2, 2, ..) and ident_arx22 must reproduce it bit for bit.
struct Old22 {
    double th[4], std_err[4], rms, r2, nrmse;
};

Old22 old_arx22(const double *u, const double *y, int32_t n)
{
    double r[4][4] = {}, qt[4] = {};
    for (int32_t k = 1; k + 1 < n; ++k) {
        double a[5] = {-y[k], -y[k - 1], u[k], u[k - 1], y[k + 1]};
        for (int j = 0; j < 4; ++j) {
            if (a[j] == 0.0) {
                continue;
            }
            const double h = sqrt(r[j][j] * r[j][j] + a[j] * a[j]);
            const double c = r[j][j] / h;
            const double s = a[j] / h;
            r[j][j] = h;
            for (int l = j + 1; l < 4; ++l) {
                const double rl = r[j][l];
                r[j][l] = c * rl + s * a[l];
                a[l] = -s * rl + c * a[l];
            }
            const double q = qt[j];
            qt[j] = c * q + s * a[4];
            a[4] = -s * q + c * a[4];
        }
    }
    Old22 o{};
    for (int j = 3; j >= 0; --j) {
        double acc = qt[j];
        for (int l = j + 1; l < 4; ++l) {
            acc -= r[j][l] * o.th[l];
        }
        o.th[j] = acc / r[j][j];
    }
    const int32_t rows = n - 2;
    double se = 0.0, sd = 0.0, sd2 = 0.0;
    for (int32_t k = 1; k + 1 < n; ++k) {
        const double phi[4] = {-y[k], -y[k - 1], u[k], u[k - 1]};
        const double pred =
            o.th[0] * phi[0] + o.th[1] * phi[1] + o.th[2] * phi[2] + o.th[3] * phi[3];
        const double e = y[k + 1] - pred;
        const double d = y[k + 1] - y[k];
        se += e * e;
        sd += d;
        sd2 += d * d;
    }
    const double mean_d = sd / (double)rows;
    const double var_d = sd2 / (double)rows - mean_d * mean_d;
    o.rms = sqrt(se / (double)rows);
    o.r2 = 1.0 - (se / (double)rows) / var_d;
    o.nrmse = o.rms / sqrt(var_d);
    const double sigma = sqrt(se / (double)(rows - 4));
    for (int j = 0; j < 4; ++j) {
        double col[4];
        for (int l = 3; l >= 0; --l) {
            double acc = (l == j) ? 1.0 : 0.0;
            for (int m = l + 1; m < 4; ++m) {
                acc -= r[l][m] * col[m];
            }
            col[l] = acc / r[l][l];
        }
        for (int l = 0; l < 4; ++l) {
            o.std_err[l] = ((j == 0) ? 0.0 : o.std_err[l]) + col[l] * col[l];
        }
    }
    for (int l = 0; l < 4; ++l) {
        o.std_err[l] = sigma * sqrt(o.std_err[l]);
    }
    return o;
}

TEST(Identify, GeneralFitOfOrder22IsBitIdenticalToArx22)
{
    const int n = 3000;
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 7, n, PLANT_PAPER_TS_S);
    std::vector<double> u(n), y(n);
    ASSERT_EQ(0, ident_log_plant("pmslm", &x, n, 0.0, 7, u.data(), y.data()));
    ident_result_t g{}, f{};
    char err[256];
    ASSERT_EQ(0, ident_arx(u.data(), y.data(), n, 2, 2, &g, err, sizeof err)) << err;
    ASSERT_EQ(0, ident_arx22(u.data(), y.data(), n, &f, err, sizeof err)) << err;
    EXPECT_EQ(0, std::memcmp(&g, &f, sizeof f));
    const Old22 o = old_arx22(u.data(), y.data(), n);
    for (int j = 0; j < 4; ++j) {
        EXPECT_EQ(o.th[j], coef_of(g.model, j)) << "coefficient " << j; // bit for bit
        EXPECT_EQ(o.std_err[j], g.std_err[j]) << "std_err " << j;
    }
    EXPECT_EQ(o.rms, g.residual_rms_mm);
    EXPECT_EQ(o.r2, g.r2_increment);
    EXPECT_EQ(o.nrmse, g.nrmse_increment);
    EXPECT_EQ(2998, g.rows);
    // The numbers servo_sim identify --plant pmslm printed before the general fit existed.
    EXPECT_NEAR(-0.87712744, g.model.a[0], 5e-9);
    EXPECT_NEAR(0.201943072, g.model.b[1], 5e-10);
}

TEST(Identify, FitRefusesBadOrderShortOrNonFiniteDataAndLeavesTheResult)
{
    std::vector<double> u, y;
    simulate(kArx33, 200, 0.01, 3, u, y);
    ident_result_t f{};
    f.rows = -42;
    const ident_result_t before = f;
    struct Case {
        int32_t n, na, nb;
        const char *expect;
    };
    const Case cases[] = {
        {200, 0, 2, "ARX(0,2): na and nb must be in 1..4"},
        {200, 2, 5, "ARX(2,5): na and nb must be in 1..4"},
        {7, 1, 1, "7 samples: need at least 8"},
        {12, 4, 4, "12 samples: need at least 13 for ARX(4,4)"},
    };
    for (const Case &c : cases) {
        char err[256] = "";
        EXPECT_EQ(-1, ident_arx(u.data(), y.data(), c.n, c.na, c.nb, &f, err, sizeof err));
        EXPECT_NE(std::string::npos, std::string(err).find(c.expect)) << err;
        EXPECT_EQ(0, std::memcmp(&before, &f, sizeof f));
    }
    char err[256] = "";
    EXPECT_EQ(0, ident_arx(u.data(), y.data(), 13, 4, 4, &f, err, sizeof err)) << err;
    f = before;
    y[77] = NAN;
    EXPECT_EQ(-1, ident_arx(u.data(), y.data(), 200, 3, 3, &f, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("sample 77 is not finite")) << err;
    EXPECT_EQ(0, std::memcmp(&before, &f, sizeof f));
    // An input that is a pure one-sample delay of itself cannot tell b1 from b2: u constant.
    std::vector<double> uc(100, 1.0), yc(100);
    for (int k = 0; k < 100; ++k) {
        yc[k] = 0.5 * k;
    }
    EXPECT_EQ(-1, ident_arx(uc.data(), yc.data(), 100, 1, 3, &f, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("do not excite")) << err;
    EXPECT_EQ(0, std::memcmp(&before, &f, sizeof f));
}

TEST(Identify, SimulatedOutputNrmseIgnoresTheStartOffsetAndPunishesAWrongGain)
{
    std::vector<double> u, y;
    simulate(kArx33, 1000, 0.0, 9, u, y);
    // The true model simulates the data exactly, whatever the absolute level of y.
    EXPECT_NEAR(0.0, ident_sim_nrmse(&kArx33, u.data(), y.data(), 700, 1000), 1e-9);
    // An integrating model (A(1) = 0, poles 1 and 0.6) is blind to where the axis starts: the
    // same data 250 mm further on simulate exactly too.
    const sim_model_t integ = model_of(2, 2, {-1.6, 0.6}, {0.3, 0.1});
    std::vector<double> ui, yi;
    simulate(integ, 1000, 0.0, 9, ui, yi);
    EXPECT_NEAR(0.0, ident_sim_nrmse(&integ, ui.data(), yi.data(), 700, 1000), 1e-9);
    for (double &v : yi) {
        v += 250.0;
    }
    EXPECT_NEAR(0.0, ident_sim_nrmse(&integ, ui.data(), yi.data(), 700, 1000), 1e-9);
    sim_model_t wrong = kArx33;
    wrong.b[0] *= 1.1;
    const double e = ident_sim_nrmse(&wrong, u.data(), y.data(), 700, 1000);
    EXPECT_GT(e, 0.01);
    EXPECT_LT(e, 1.0);
    // An unstable model diverges: infinite error, never chosen.
    sim_model_t unstable = model_of(1, 1, {-3.0}, {1.0});
    std::vector<double> ul(2000, 1.0), yl(2000, 0.0);
    for (int k = 1; k < 2000; ++k) {
        yl[k] = yl[k - 1] + 0.001 * ((k % 7) - 3);
    }
    EXPECT_EQ(INFINITY, ident_sim_nrmse(&unstable, ul.data(), yl.data(), 0, 2000));
    // Arguments it cannot use.
    EXPECT_TRUE(std::isnan(ident_sim_nrmse(&kArx33, u.data(), y.data(), 1, 1000))); // from < 2
    EXPECT_TRUE(std::isnan(ident_sim_nrmse(&kArx33, u.data(), y.data(), 500, 501)));
}

void print_candidates(const char *what, const ident_select_t &s)
{
    std::printf("%s: fit on %d samples, validation on the rest\n  na nb  validation NRMSE\n",
                what, (int)s.fit_samples);
    for (int32_t i = 0; i < s.count; ++i) {
        const ident_candidate_t &c = s.cand[i];
        std::printf("  %2d %2d  %.6g%s\n", (int)c.na, (int)c.nb, c.nrmse,
                    (i == s.chosen) ? "  <- chosen" : "");
    }
}

const ident_candidate_t &candidate(const ident_select_t &s, int na, int nb)
{
    for (int32_t i = 0; i < s.count; ++i) {
        if (s.cand[i].na == na && s.cand[i].nb == nb) {
            return s.cand[i];
        }
    }
    static ident_candidate_t none{};
    ADD_FAILURE() << "no candidate (" << na << "," << nb << ")";
    return none;
}

// Data of an ARX(3,2) model (poles 0.9, 0.6, -0.5) with a little equation noise (sd 0.01
// against y of RMS about 1.5). The orders that cannot hold the third pole validate clearly worse
// (measured: (2,3) 0.0192, where a zero stands in for the pole, (4,1) 0.0268, (2,2) 0.038,
// against (3,2) 0.01566; required: more than 10 % worse, five times the 2 % band). The higher
// orders fit the same system plus noise and land within 0.5 per mille of (3,2) (some a hair
// better or worse by the noise), so it is the parsimony rule (the lowest na + nb within 2 % of
// the best) that picks (3,2) over (3,3), (4,2), ...: the test checks both halves of that.
TEST(Identify, OrderSelectionFindsArx32)
{
    const sim_model_t m = model_of(3, 2, {-1.0, -0.21, 0.27}, {0.4, 0.25});
    std::vector<double> u, y;
    simulate(m, 4000, 0.01, 21, u, y);
    ident_select_t s{};
    char err[256];
    ASSERT_EQ(0, ident_arx_select(u.data(), y.data(), 4000, 4, 4, IDENT_FIT_FRACTION_DEFAULT, &s,
                                  err, sizeof err))
        << err;
    print_candidates("ARX(3,2) data", s);
    EXPECT_EQ(16, s.count);
    EXPECT_EQ(2800, s.fit_samples);
    double best = INFINITY;
    for (int32_t i = 0; i < s.count; ++i) {
        ASSERT_TRUE(s.cand[i].ok) << i;
        best = std::min(best, s.cand[i].nrmse);
    }
    const ident_candidate_t &c32 = candidate(s, 3, 2);
    EXPECT_LE(c32.nrmse, best * (1.0 + IDENT_PARSIMONY_REL));
    for (int32_t i = 0; i < s.count; ++i) {
        const ident_candidate_t &c = s.cand[i];
        if (c.na + c.nb < 5 || (c.na + c.nb == 5 && c.na != 3)) {
            EXPECT_GT(c.nrmse, 1.1 * c32.nrmse) << "(" << c.na << "," << c.nb << ")";
        }
    }
    EXPECT_EQ(3, s.fit.model.na);
    EXPECT_EQ(2, s.fit.model.nb);
    EXPECT_EQ(&s.cand[s.chosen], &candidate(s, 3, 2));
    EXPECT_EQ(c32.nrmse, s.validation_nrmse);
    EXPECT_EQ(4000 - 3, s.fit.rows); // refit on all the data
    for (int j = 0; j < 5; ++j) {
        EXPECT_NEAR(coef_of(m, j), coef_of(s.fit.model, j), 5.0 * s.fit.std_err[j]) << j;
    }
}

TEST(Identify, OrderSelectionRefusesBadArgumentsAndLeavesTheResult)
{
    std::vector<double> u, y;
    simulate(kArx33, 100, 0.01, 3, u, y);
    ident_select_t s{};
    s.chosen = -9;
    char err[256] = "";
    EXPECT_EQ(-1, ident_arx_select(u.data(), y.data(), 100, 5, 2, 0.7, &s, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("na and nb must be in 1..4")) << err;
    EXPECT_EQ(-1, ident_arx_select(u.data(), y.data(), 100, 2, 2, 1.0, &s, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("fit fraction 1 is outside")) << err;
    EXPECT_EQ(-1, ident_arx_select(u.data(), y.data(), 20, 2, 2, 0.7, &s, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("need at least 8 to fit and 8")) << err;
    EXPECT_EQ(-9, s.chosen);
}

// The heavier axis (6 kg: the velocity loop slower and less damped) is not ARX(2,2); the
// chosen order must validate at least as well as ARX(2,2) (it is one of the candidates, so
// this holds by construction unless the selection is broken) and the table is printed.
TEST(Identify, PmslmHeavierAxisSelectionValidatesNoWorseThanArx22)
{
    pmslm_params_t p;
    pmslm_params_default(&p);
    char err[512];
    ASSERT_EQ(0, pmslm_params_set(&p, "mass_kg=6", err, sizeof err)) << err;
    sim_plant_pmslm_params(&p);
    const int n = 3000;
    ident_excitation_t x;
    ident_excitation_init(&x, IDENT_PRBS, 1.0, 2, 7, n, p.ts_s);
    std::vector<double> u(n), y(n);
    const int rc = ident_log_plant("pmslm", &x, n, 0.0, 7, u.data(), y.data());
    sim_plant_pmslm_params(nullptr);
    ASSERT_EQ(0, rc);
    ident_select_t s{};
    ASSERT_EQ(0, ident_arx_select(u.data(), y.data(), n, 4, 4, IDENT_FIT_FRACTION_DEFAULT, &s, err,
                                  sizeof err))
        << err;
    print_candidates("pmslm, mass_kg=6", s);
    const ident_candidate_t &c22 = candidate(s, 2, 2);
    ASSERT_TRUE(c22.ok);
    EXPECT_LE(s.validation_nrmse, c22.nrmse);
    // Measured: ARX(3,3) 0.0046 against ARX(2,2) 0.180: the extra pole of the slower loop.
    EXPECT_LT(s.validation_nrmse, 0.5 * c22.nrmse);
    double re[SIM_ARX_ORDER_MAX], im[SIM_ARX_ORDER_MAX];
    const int nz = ident_model_zeros(&s.fit.model, re, im);
    ASSERT_EQ(s.fit.model.nb - 1, nz);
    std::printf("chosen ARX(%d,%d), validation NRMSE %.4g, zeros:", (int)s.fit.model.na,
                (int)s.fit.model.nb, s.validation_nrmse);
    for (int i = 0; i < nz; ++i) {
        std::printf(" %.4f%+.4fi", re[i], im[i]);
    }
    std::printf("\n");
}

// B(z) at a complex point, for checking roots.
double b_abs_at(const sim_model_t &m, double re, double im)
{
    double pr = 0.0, pi = 0.0;
    for (int j = 0; j < m.nb; ++j) { // Horner: p = p z + b_j
        const double nr = pr * re - pi * im + m.b[j];
        const double ni = pr * im + pi * re;
        pr = nr;
        pi = ni;
    }
    return std::hypot(pr, pi);
}

TEST(Identify, ZerosOfTheNumerator)
{
    double re[SIM_ARX_ORDER_MAX], im[SIM_ARX_ORDER_MAX];
    EXPECT_EQ(1, ident_model_zeros(&kArx42, re, im)); // nb = 2: one zero
    EXPECT_DOUBLE_EQ(-0.5, re[0]);
    EXPECT_EQ(0.0, im[0]);
    const sim_model_t one = model_of(1, 1, {-1.0}, {0.3});
    EXPECT_EQ(0, ident_model_zeros(&one, re, im));
    sim_model_t bad = one;
    bad.nb = 5;
    EXPECT_EQ(-1, ident_model_zeros(&bad, re, im));
    // Quadratic: real roots without cancellation (1e-8 and -1e8 from 1 z^2 + (1e8 - 1e-8) z - 1).
    const sim_model_t q = model_of(1, 3, {-1.0}, {1.0, 1e8 - 1e-8, -1.0});
    ASSERT_EQ(2, ident_model_zeros(&q, re, im));
    EXPECT_DOUBLE_EQ(-1e8, re[0]);
    EXPECT_NEAR(1e-8, re[1], 1e-22);
    // Complex pair 0.3 +- 0.4i: z^2 - 0.6 z + 0.25.
    const sim_model_t c = model_of(1, 3, {-1.0}, {2.0, -1.2, 0.5});
    ASSERT_EQ(2, ident_model_zeros(&c, re, im));
    EXPECT_NEAR(0.3, re[0], 1e-15);
    EXPECT_NEAR(0.4, im[0], 1e-15);
    EXPECT_EQ(re[0], re[1]);
    EXPECT_EQ(-im[0], im[1]);
    // Cubics: three real roots 2, -0.5, 0.25 (times 0.8), and 0.9 with a pair -0.2 +- 0.7i.
    const sim_model_t r3 = model_of(1, 4, {-1.0}, {0.8, 0.8 * -1.75, 0.8 * -0.625, 0.8 * 0.25});
    const sim_model_t c3 = model_of(1, 4, {-1.0}, {1.0, -0.5, 0.17, -0.477});
    for (const sim_model_t &m : {r3, c3}) {
        ASSERT_EQ(3, ident_model_zeros(&m, re, im));
        for (int i = 0; i < 3; ++i) {
            EXPECT_LT(b_abs_at(m, re[i], im[i]), 1e-13) << re[i] << " " << im[i];
        }
    }
    ASSERT_EQ(3, ident_model_zeros(&c3, re, im));
    EXPECT_NEAR(0.9, re[0], 1e-14);
    EXPECT_EQ(0.0, im[0]);
    EXPECT_NEAR(-0.2, re[1], 1e-14);
    EXPECT_NEAR(0.7, im[1], 1e-14);
    EXPECT_EQ(-im[1], im[2]);
    // A zero leading coefficient: the degree drops (one zero at infinity, not listed).
    const sim_model_t lead0 = model_of(1, 3, {-1.0}, {0.0, 0.5, 0.25});
    ASSERT_EQ(1, ident_model_zeros(&lead0, re, im));
    EXPECT_DOUBLE_EQ(-0.5, re[0]);
}

} // namespace

// The integrating fit on data of an integrating ARX(3,2) (A = (1 - q^-1)(1 - 0.6 q^-1 + 0.08 q^-2),
// poles 1, 0.4, 0.2): the coefficients within 5 standard errors of the truth, A(1) = 0 to
// rounding, and the orders it refuses.
TEST(Identify, IntegratingFitImposesThePoleAtOne)
{
    // (1 - q^-1)(1 - 0.6 q^-1 + 0.08 q^-2) = 1 - 1.6 q^-1 + 0.68 q^-2 - 0.08 q^-3
    const sim_model_t m = model_of(3, 2, {-1.6, 0.68, -0.08}, {0.5, 0.2});
    std::vector<double> u, y;
    simulate(m, 4000, 0.01, 5, u, y);
    ident_result_t f{};
    char err[256];
    ASSERT_EQ(0, ident_arx_integrating(u.data(), y.data(), 4000, 3, 2, &f, err, sizeof err)) << err;
    EXPECT_EQ(3, f.model.na);
    EXPECT_EQ(2, f.model.nb);
    EXPECT_NEAR(0.0, 1.0 + f.model.a[0] + f.model.a[1] + f.model.a[2], 1e-12);
    // a' = (-0.6, 0.08): its errors are in the a slots 0, 1; slot 2 (the integrator) is 0
    EXPECT_NEAR(-0.6, f.model.a[0] + 1.0, 5.0 * f.std_err[0]);
    EXPECT_NEAR(0.08, -f.model.a[2], 5.0 * f.std_err[1]);
    EXPECT_EQ(0.0, f.std_err[2]);
    EXPECT_NEAR(0.5, f.model.b[0], 5.0 * f.std_err[3]);
    EXPECT_NEAR(0.2, f.model.b[1], 5.0 * f.std_err[4]);
    ident_result_t g{};
    g.rows = -5;
    EXPECT_EQ(-1, ident_arx_integrating(u.data(), y.data(), 4000, 1, 2, &g, err, sizeof err));
    EXPECT_NE(std::string::npos, std::string(err).find("na must be in 2..4")) << err;
    EXPECT_EQ(-1, ident_arx_integrating(u.data(), y.data(), 4000, 2, 5, &g, err, sizeof err));
    EXPECT_EQ(-1, ident_arx_integrating(u.data(), y.data(), 1, 2, 2, &g, err, sizeof err));
    EXPECT_EQ(-5, g.rows);
}
