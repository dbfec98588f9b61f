// SPDX-License-Identifier: MIT
// Reference test of the general SMRC law (4) with Eigen: random controllable n-state plants
// (n = 1..6) integrated in double, the firmware's float law in the loop. The realised s[k+1]
// is the ideal switching dynamics (3), s[k+1] = T(s[k]) + d[k] - d*, d[k] = c^T b (w[k] -
// w[k-L]), L the active lag, up to float rounding; an exactly periodic disturbance is rejected,
// while the SMC (16) (the same code with N = 1) keeps an error of the size of its d1.
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "servo/smrc.h"
#include "unit_util.hpp"

namespace
{

using Mat = Eigen::MatrixXd;
using Vec = Eigen::VectorXd;

constexpr int kPeriod = 50; // N, samples
const reaching_law_t kLaw = {0.3f, 0.01f, 0.05f};
// |T(s)| <= kappa |s| with kappa = max(1 - rho, eps/delta - (1 - rho)) = 0.7.
constexpr double kKappa = 0.7;

// Plant data held as float values (the firmware's config), used in double by the plant: the
// law then has the plant's exact model and every mismatch is float rounding inside the law.
struct Plant {
    int n = 0;
    Mat a;
    Vec b, c;
    double cb = 0.0;
    Vec ca_abs; // (|c|^T |A|)_j = sum_i |c_i a_ij|: size of the terms of c^T A dx
};

double to_float(double v)
{
    return static_cast<double>(static_cast<float>(v));
}

Mat controllability(const Mat &a, const Vec &b)
{
    const int n = static_cast<int>(a.rows());
    Mat ctrb(n, n);
    Vec col = b;
    for (int j = 0; j < n; ++j) {
        ctrb.col(j) = col;
        col = a * col;
    }
    return ctrb;
}

// A random controllable plant with spectral radius 1.02 (slightly unstable: the law must
// stabilise it), and a sliding vector c. A random c would give random, often unstable, zero
// dynamics c^T (zI - A)^-1 b = 0, and x would diverge on the surface; so c is random through
// random sliding poles p_i in (-0.5, 0.5): Ackermann places A - b K at {0, p_1..p_{n-1}} and
// c^T is the left null vector of A - b K (then K = (c^T b)^-1 c^T A: the equivalent control).
Plant random_plant(int n, std::mt19937 &gen)
{
    std::normal_distribution<double> normal(0.0, 1.0);
    std::uniform_real_distribution<double> pole(-0.5, 0.5);
    for (;;) {
        Mat a = Mat::NullaryExpr(n, n, [&]() { return normal(gen); });
        a *= 1.02 / a.eigenvalues().cwiseAbs().maxCoeff();
        Vec b = Vec::NullaryExpr(n, [&]() { return normal(gen); });
        const Mat ctrb = controllability(a, b);
        Eigen::FullPivLU<Mat> lu(ctrb);
        lu.setThreshold(1e-9);
        if (lu.rank() < n) {
            continue;
        }
        Mat phi = a; // desired characteristic polynomial z * prod(z - p_i), evaluated at A
        for (int i = 1; i < n; ++i) {
            phi = phi * (a - pole(gen) * Mat::Identity(n, n));
        }
        const Vec e_n = Vec::Unit(n, n - 1);
        const Eigen::RowVectorXd k_row = ctrb.transpose().fullPivLu().solve(e_n).transpose() * phi;
        const Mat closed = a - b * k_row;
        Eigen::JacobiSVD<Mat> svd(closed, Eigen::ComputeFullU);
        Vec c = svd.matrixU().col(n - 1);
        if (c.dot(b) < 0.0) {
            c = -c;
        }
        Plant p;
        p.n = n;
        p.a = a.unaryExpr(&to_float);
        p.b = b.unaryExpr(&to_float);
        p.c = c.unaryExpr(&to_float);
        p.cb = p.c.dot(p.b);
        if (std::fabs(p.cb) < 0.1 * p.b.norm() * p.c.norm()) {
            continue; // |c^T b| not tiny
        }
        p.ca_abs = (p.c.cwiseAbs().transpose() * p.a.cwiseAbs()).transpose();
        // The float-rounded data keep the sliding dynamics stable.
        const Mat a_eq = (Mat::Identity(n, n) - p.b * p.c.transpose() / p.cb) * p.a;
        if (a_eq.eigenvalues().cwiseAbs().maxCoeff() > 0.6) {
            continue;
        }
        return p;
    }
}

Vec random_vec(int n, std::mt19937 &gen)
{
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    return Vec::NullaryExpr(n, [&]() { return uni(gen); });
}

smrc_config_t config_of(const Plant &p, int32_t period)
{
    smrc_config_t cfg{};
    cfg.n = p.n;
    for (int i = 0; i < p.n; ++i) {
        for (int j = 0; j < p.n; ++j) {
            cfg.a[i][j] = static_cast<float>(p.a(i, j));
        }
        cfg.b[i] = static_cast<float>(p.b(i));
        cfg.c[i] = static_cast<float>(p.c(i));
    }
    cfg.gains.law = kLaw;
    cfg.gains.dstar = 0.0f;
    cfg.gains.period_n = period;
    return cfg;
}

// w[k]: three harmonics of period N, plus (optionally) a bounded aperiodic part.
std::vector<double> disturbance(int steps, double aperiodic, std::mt19937 &gen)
{
    std::uniform_real_distribution<double> phase(0.0, 6.283185307179586);
    std::uniform_real_distribution<double> noise(-aperiodic, aperiodic);
    const double ph[3] = {phase(gen), phase(gen), phase(gen)};
    std::vector<double> w(static_cast<size_t>(steps));
    for (int k = 0; k < steps; ++k) {
        double v = 0.0;
        for (int j = 0; j < 3; ++j) {
            v += 0.6 / (j + 1) * std::sin(6.283185307179586 * (j + 1) * k / kPeriod + ph[j]);
        }
        w[static_cast<size_t>(k)] = v + ((aperiodic > 0.0) ? noise(gen) : 0.0);
    }
    return w;
}

struct Trace {
    std::vector<Vec> x;       // x[0..steps]
    std::vector<double> u;    // applied u[0..steps-1]
    std::vector<int32_t> lag; // lag of each compute
};

// Closed loop: the float law (no clamp) on the double plant x[k+1] = A x + b (u + w).
Trace run(const Plant &p, int32_t period, const std::vector<double> &w, const Vec &x0)
{
    static float storage[SMRC_HIST_FLOATS(kPeriod, SMRC_NX_MAX)];
    const smrc_config_t cfg = config_of(p, period);
    smrc_t st;
    EXPECT_EQ(smrc_init(&st, &cfg, storage, SMRC_HIST_FLOATS(kPeriod, SMRC_NX_MAX)), SERVO_OK);
    Trace tr;
    Vec x = x0;
    for (size_t k = 0; k < w.size(); ++k) {
        float xf[SMRC_NX_MAX];
        for (int i = 0; i < p.n; ++i) {
            xf[i] = static_cast<float>(x(i));
        }
        float u = 0.0f;
        EXPECT_EQ(smrc_compute(&st, xf, &u), SERVO_OK);
        smrc_record(&st, xf, u);
        tr.x.push_back(x);
        tr.u.push_back(u);
        tr.lag.push_back(smrc_lag(&st));
        x = p.a * x + p.b * (static_cast<double>(u) + w[k]);
    }
    tr.x.push_back(x);
    return tr;
}

double reaching(double s)
{
    return (1.0 - kLaw.rho) * s - kLaw.eps * s / (std::fabs(s) + kLaw.delta);
}

// Float rounding budget of the law at tick k with lag L. Every term the law forms is one of:
// c_i x_i for s[k] and s[k+1-L], (c^T A)_j (x_j[k] - x_j[k-L]), c^T b u[k-L] (and the result
// c^T b u[k]); x is rounded to float on entry (one 2^-24 each), c^T A is a float sum of n
// products (n 2^-24), the dot products add n more, and the bracket, the 1/(c^T b) product and
// the final sum a handful: a first-order bound (2n + 8) 2^-24 M with M the sum of the
// magnitudes below; multiplying by c^T b in the plant maps the u error into s[k+1].
// The test allows twice that: 4 (n + 4) 2^-24 M.
double tolerance(const Plant &p, const Trace &tr, size_t k, int lag)
{
    const size_t kl = k - static_cast<size_t>(lag);
    const size_t kn = k + 1 - static_cast<size_t>(lag);
    const Vec &x = tr.x[k];
    const Vec &xl = tr.x[kl];
    double m = std::fabs(p.cb) * (std::fabs(tr.u[k]) + std::fabs(tr.u[kl]));
    m += p.ca_abs.dot(x.cwiseAbs() + xl.cwiseAbs());
    m += p.c.cwiseAbs().dot(x.cwiseAbs() + tr.x[kn].cwiseAbs());
    m += kLaw.eps;
    return 4.0 * (p.n + 4) * unit::kU * m;
}

// Checks s[k+1] = T(s[k]) + c^T b (w[k] - w[k-L]) for k in [k_from, k_to) at the given lag.
void expect_eq3(const Plant &p, const Trace &tr, const std::vector<double> &w, size_t k_from,
                size_t k_to, int lag, double *worst_ratio)
{
    for (size_t k = k_from; k < k_to; ++k) {
        ASSERT_EQ(tr.lag[k], lag) << "k " << k;
        const double s = p.c.dot(tr.x[k]);
        const double d = p.cb * (w[k] - w[k - static_cast<size_t>(lag)]);
        const double ideal = reaching(s) + d;
        const double real = p.c.dot(tr.x[k + 1]);
        const double tol = tolerance(p, tr, k, lag);
        ASSERT_NEAR(real, ideal, tol) << "n " << p.n << " k " << k;
        *worst_ratio = std::max(*worst_ratio, std::fabs(real - ideal) / tol);
    }
}

// One closed-loop experiment: a random plant of n states, its disturbance and start state.
struct Case {
    Plant p;
    std::vector<double> w;
    Vec x0;
    size_t steps;
};

Case make_case(int n, unsigned seed, int periods, double aperiodic)
{
    std::mt19937 gen(seed + static_cast<unsigned>(n));
    Case c;
    c.p = random_plant(n, gen);
    c.steps = static_cast<size_t>(periods * kPeriod);
    c.w = disturbance(periods * kPeriod, aperiodic, gen);
    c.x0 = random_vec(n, gen);
    return c;
}

TEST(SmrcEigen, RealisedSwitchingDynamicsIsEq3ForStateCounts1To6)
{
    for (int n = 1; n <= SMRC_NX_MAX; ++n) {
        SCOPED_TRACE(testing::Message() << "n = " << n);
        const Case c = make_case(n, 100u, 8, 0.05);
        const Trace tr = run(c.p, kPeriod, c.w, c.x0);
        double worst = 0.0;
        // Start-up SMC (lag 1) from the second tick (the first assumes rest before k = 0).
        expect_eq3(c.p, tr, c.w, 1, kPeriod, 1, &worst);
        // Repetitive law from the first tick that has a period of history.
        expect_eq3(c.p, tr, c.w, kPeriod, c.steps, kPeriod, &worst);
        EXPECT_LT(worst, 1.0);
    }
}

TEST(SmrcEigen, SmcRealisesEq3WithStepToStepDisturbance)
{
    for (int n = 1; n <= SMRC_NX_MAX; ++n) {
        SCOPED_TRACE(testing::Message() << "n = " << n);
        const Case c = make_case(n, 200u, 4, 0.05);
        const Trace tr = run(c.p, 1, c.w, c.x0);
        double worst = 0.0;
        expect_eq3(c.p, tr, c.w, 1, c.steps, 1, &worst);
        EXPECT_LT(worst, 1.0);
    }
}

double max_abs_s(const Plant &p, const Trace &tr, size_t from, size_t to)
{
    double m = 0.0;
    for (size_t k = from; k < to; ++k) {
        m = std::max(m, std::fabs(p.c.dot(tr.x[k])));
    }
    return m;
}

// Exactly N-periodic w: the repetitive law's d[k] = 0 from the second period on, so s and x
// decay to float noise (c^T b u ~ 1 times 2^-24, ~1e-7); the SMC sees d1 = c^T b (w[k] -
// w[k-1]) every tick, and s[k+1] = T(s[k]) + d1[k] with |T(s)| <= kappa |s| gives
// max|s| >= max|d1| / (1 + kappa) over any window in steady state.
TEST(SmrcEigen, PeriodicDisturbanceIsRejectedWhileSmcKeepsStepChangeSizedError)
{
    for (int n = 1; n <= SMRC_NX_MAX; ++n) {
        SCOPED_TRACE(testing::Message() << "n = " << n);
        const Case c = make_case(n, 300u, 10, 0.0);
        const Plant &p = c.p;

        const Trace rc = run(p, kPeriod, c.w, c.x0);
        const size_t settled = 5 * kPeriod;
        double x_max = 0.0;
        for (size_t k = settled; k <= c.steps; ++k) {
            x_max = std::max(x_max, rc.x[k].cwiseAbs().maxCoeff());
        }
        const double s_rc = max_abs_s(p, rc, settled, c.steps + 1);
        EXPECT_LT(s_rc, 1e-4);
        EXPECT_LT(x_max, 1e-4);

        const Trace smc = run(p, 1, c.w, c.x0);
        const size_t last = c.steps - kPeriod;
        double d1_max = 0.0;
        for (size_t k = last; k < c.steps; ++k) {
            d1_max = std::max(d1_max, std::fabs(p.cb * (c.w[k] - c.w[k - 1])));
        }
        const double s_smc = max_abs_s(p, smc, last, c.steps + 1);
        EXPECT_GE(s_smc, 0.999 * d1_max / (1.0 + kKappa));
        EXPECT_GT(s_smc, 100.0 * s_rc);
    }
}

} // namespace
