// SPDX-License-Identifier: MIT
// The PID baseline's tuning rule (host_sim/sim/src/pid_tune.c): feed-forward from the inverse
// model, the rule's gains on identified axes re-checked here independently (margins on a fine
// grid, stability by the Schur-Cohn recursion), a refusal, and closed loops run with the
// firmware's pid_step on the plain ARX recursion.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <cstring>
#include <vector>

extern "C" {
#include "servo/pid.h"
#include "sim/pid_tune.h"
}

namespace {

using cd = std::complex<double>;
const double kPi = 3.14159265358979323846;

struct Model {
    const char *name;
    std::vector<double> a, b;
    double ts;
};

// The three example axes of the issue and axes identified with
// `servo_sim identify --plant pmslm --axis ...` (ARX(2,2), coefficients as printed).
std::vector<Model> models()
{
    return {
        {"default 100 Hz", {-0.8771, -0.1228}, {0.5078, 0.2019}, 0.01},
        {"mass 6 kg", {-0.8250, -0.1744}, {0.3832, 0.4059}, 0.01},
        {"latency 4 ms", {-0.9319, -0.0680}, {0.3081, 0.3682}, 0.01},
        // --axis vel_scale_m_s_per_v=0.1248
        {"vel scale 0.1248", {-0.95183768, -0.0481256067}, {0.933039879, 0.381665013}, 0.01},
        // --axis mode=1
        {"current 100 Hz", {-1.93563093, 0.935632087}, {0.471578368, 0.727848587}, 0.01},
        // --axis latency_s=0.0001 --axis ts_s=0.001
        {"velocity 1 kHz", {-1.47484721, 0.475121812}, {0.0110266117, 0.0249948305}, 0.001},
        // --axis latency_s=0.0001 --axis ts_s=0.001 --axis mode=1
        {"current 1 kHz", {-1.98680312, 0.986794117}, {0.00309279024, 0.00873608572}, 0.001},
        // --axis latency_s=0.00002 --axis ts_s=0.0001 --axis mode=1 --hold 50 --samples 30000:
        // fitted through the encoder's quantisation, a zero outside the unit circle (z = 2.56)
        {"current 10 kHz", {-1.98230556, 0.982305284}, {-0.000103893204, 0.000266392316}, 0.0001},
    };
}

int tune(const Model &m, pid_tune_result_t *r, char *err, size_t n)
{
    return pid_tune(m.a.data(), (int32_t)m.a.size(), m.b.data(), (int32_t)m.b.size(), m.ts,
                    nullptr, r, err, n);
}

// ---- independent re-computation (nothing from pid_tune.c but the gains) ----------------

// pid.c's filter coefficients from tau, as sim_run.c fills pid_config_t.
void dcl(double ts, double tau, double *c1, double *c2)
{
    *c1 = 2.0 * ts / (ts + 2.0 * tau);
    *c2 = (ts - 2.0 * tau) / (ts + 2.0 * tau);
}

// pid.c's feedback path on y in x = z^-1: u = -C y with
// C = kp (1 + ki / (1 - x) + kd c1 (1 - x) / (1 + c2 x)).
cd ctl(const pid_tune_result_t &g, double ts, cd x)
{
    double c1, c2;
    dcl(ts, g.d_tau_s, &c1, &c2);
    cd c = 1.0;
    if (g.ki > 0.0) c += g.ki / (1.0 - x);
    if (g.kd > 0.0) c += g.kd * c1 * (1.0 - x) / (1.0 + c2 * x);
    return g.kp * c;
}

cd plant(const Model &m, cd x)
{
    cd A = 1.0, B = 0.0, xp = 1.0;
    for (double ai : m.a) {
        xp *= x;
        A += ai * xp;
    }
    xp = 1.0;
    for (double bi : m.b) {
        B += bi * xp;
        xp *= x;
    }
    return x * B / A;
}

struct Margins {
    double pm = 180.0, gm = INFINITY, ms = 0.0;
};

Margins margins(const Model &m, const pid_tune_result_t &g)
{
    Margins r;
    const int n = 200000;
    cd lp;
    double wp = 0.0;
    for (int i = 0; i < n; ++i) {
        const double w = 1e-6 * std::pow(kPi / 1e-6, (double)i / (n - 1));
        const cd x = std::exp(cd(0.0, -w));
        const cd l = ctl(g, m.ts, x) * plant(m, x);
        r.ms = std::max(r.ms, 1.0 / std::abs(1.0 + l));
        if (i > 0) {
            const double f0 = std::abs(lp) - 1.0, f1 = std::abs(l) - 1.0;
            if ((f0 > 0) != (f1 > 0)) {
                const double t = f0 / (f0 - f1);
                const cd lc = lp + t * (l - lp);
                r.pm = std::min(r.pm, 180.0 - std::abs(std::arg(lc)) * 180.0 / kPi);
            }
            if ((lp.imag() > 0) != (l.imag() > 0)) {
                const double t = lp.imag() / (lp.imag() - l.imag());
                const double re = lp.real() + t * (l.real() - lp.real());
                if (re < 0.0 && re > -1.0) r.gm = std::min(r.gm, -1.0 / re);
            }
        }
        if (i == n - 1 && l.real() < 0.0 && l.real() > -1.0) r.gm = std::min(r.gm, -1.0 / l.real());
        lp = l;
        wp = w;
    }
    (void)wp;
    return r;
}

std::vector<double> pmul(const std::vector<double> &p, const std::vector<double> &q)
{
    std::vector<double> r(p.size() + q.size() - 1, 0.0);
    for (size_t i = 0; i < p.size(); ++i)
        for (size_t j = 0; j < q.size(); ++j) r[i + j] += p[i] * q[j];
    return r;
}

// Closed-loop characteristic polynomial in x = z^-1: the loop y = G u, u = -C y with the
// controller's states written as pid.c holds them (integrator I, filter D).
std::vector<double> charpoly(const Model &m, const pid_tune_result_t &g)
{
    double c1, c2;
    dcl(m.ts, g.d_tau_s, &c1, &c2);
    std::vector<double> A{1.0};
    A.insert(A.end(), m.a.begin(), m.a.end());
    std::vector<double> xB{0.0};
    xB.insert(xB.end(), m.b.begin(), m.b.end());
    std::vector<double> Fi{1.0}, Fd{1.0};
    if (g.ki > 0) Fi = {1.0, -1.0};
    if (g.kd > 0) Fd = {1.0, c2};
    const std::vector<double> Dc = pmul(Fi, Fd);
    std::vector<double> Nc(3, 0.0);
    for (size_t j = 0; j < Dc.size(); ++j) Nc[j] += Dc[j];
    if (g.ki > 0)
        for (size_t j = 0; j < Fd.size(); ++j) Nc[j] += g.ki * Fd[j];
    if (g.kd > 0) {
        const std::vector<double> dd = pmul({1.0, -1.0}, Fi);
        for (size_t j = 0; j < dd.size(); ++j) Nc[j] += g.kd * c1 * dd[j];
    }
    for (double &c : Nc) c *= g.kp;
    std::vector<double> p1 = pmul(A, Dc), p2 = pmul(xB, Nc);
    std::vector<double> p(std::max(p1.size(), p2.size()), 0.0);
    for (size_t j = 0; j < p1.size(); ++j) p[j] += p1[j];
    for (size_t j = 0; j < p2.size(); ++j) p[j] += p2[j];
    return p;
}

// Schur-Cohn (step-down) test: all roots of z^n p(1/z) inside |z| < 1 iff every reflection
// coefficient of the recursion has modulus < 1.
bool schur_stable(std::vector<double> p)
{
    while (p.size() > 1 && p.back() == 0.0) p.pop_back();
    for (size_t n = p.size() - 1; n >= 1; --n) {
        const double k = p[n] / p[0];
        if (!(std::fabs(k) < 1.0)) return false;
        std::vector<double> q(n);
        for (size_t i = 0; i < n; ++i) q[i] = (p[i] - k * p[n - i]) / (1.0 - k * k);
        p = q;
    }
    return true;
}

// ---- closed loop with the firmware's pid_step on the ARX recursion ---------------------

pid_config_t config_of(const pid_tune_result_t &g, double ts, bool ff)
{
    pid_config_t c;
    double c1, c2;
    dcl(ts, g.d_tau_s, &c1, &c2);
    c.kp = (float)g.kp;
    c.ki = (float)g.ki;
    c.kd = (float)g.kd;
    c.kr = 1.0f;
    c.c1 = (float)c1;
    c.c2 = (float)c2;
    c.u_min = -1e9f;
    c.u_max = 1e9f;
    c.kff_v = ff ? (float)g.kff_v : 0.0f;
    c.kff_a = ff ? (float)g.kff_a : 0.0f;
    return c;
}

// y[k] for the reference ref(k), y starting at y0 with the axis at rest.
std::vector<double> run(const Model &m, const pid_config_t &cfg, int n, double (*ref)(int),
                        double y0)
{
    pid_state_t st;
    EXPECT_EQ(SERVO_OK, pid_init(&st, &cfg));
    const size_t na = m.a.size(), nb = m.b.size();
    std::vector<double> y(n + 1, 0.0), u(n, 0.0);
    y[0] = y0;
    for (int k = 0; k < n; ++k) {
        float uk = 0.0f;
        EXPECT_EQ(SERVO_OK, pid_step(&st, (float)ref(k), (float)ref(k + 1), (float)y[k], &uk));
        u[k] = uk;
        double yn = 0.0;
        for (size_t i = 0; i < na; ++i) yn -= m.a[i] * ((k - (int)i >= 0) ? y[k - i] : y0);
        for (size_t i = 0; i < nb; ++i) yn += m.b[i] * ((k - (int)i >= 0) ? u[k - i] : 0.0);
        y[k + 1] = yn;
        if (!(std::fabs(yn) < 1e9)) { // diverged: hold the last value (pid_step would refuse inf)
            std::fill(y.begin() + k + 1, y.end(), yn);
            break;
        }
    }
    return y;
}

double step_ref(int k) { return k >= 0 ? 1.0 : 0.0; }
// A ramp of 0.01 mm per sample entered with a constant acceleration over g_blend samples (a
// motion profile with a bounded acceleration: a velocity step needs an infinite jerk, which the
// two feed-forward terms cannot invert: the d^3 term and above are dropped).
int g_blend = 1;
double ramp_ref(int k)
{
    const double v = 0.01, K = g_blend;
    if (k <= 0) return 0.0;
    return (k < g_blend) ? v * k * k / (2.0 * K) : v * (k - 0.5 * K);
}

// ---- feed-forward ----------------------------------------------------------------------

TEST(PidTune, VelocityModeArx22FeedForwardIsTodaysFormula)
{
    // Proof: with 1 + a1 + a2 = 0, A(1 - d) = (1 - a2) d + a2 d^2 and B(1 - d) = (b1 + b2) - b2 d,
    // so A / B = (1 - a2)/(b1 + b2) d + [a2 + b2 (1 - a2)/(b1 + b2)] / (b1 + b2) d^2 + ...:
    // sim_run.c's kv and (a2 + b2 kv) / (b1 + b2). Checked on the three example axes' a2, b.
    const double cases[][3] = {{-0.1228, 0.5078, 0.2019}, {-0.1744, 0.3832, 0.4059},
                               {-0.0680, 0.3081, 0.3682}, {-0.1301, 0.5099, 0.1952}};
    for (const auto &c : cases) {
        const double a[2] = {-1.0 - c[0], c[0]}, b[2] = {c[1], c[2]};
        double kv, ka, h0;
        ASSERT_EQ(0, pid_tune_feed_forward(a, 2, b, 2, &kv, &ka, &h0));
        const double kv0 = (1.0 - a[1]) / (b[0] + b[1]);
        const double ka0 = (a[1] + b[1] * kv0) / (b[0] + b[1]);
        EXPECT_NEAR(kv, kv0, 1e-14 * std::fabs(kv0));
        EXPECT_NEAR(ka, ka0, 1e-13 * std::fabs(ka0));
        EXPECT_EQ(0.0, h0);
        // and pid_tune reports the same
        pid_tune_result_t r;
        char err[256];
        ASSERT_EQ(0, pid_tune(a, 2, b, 2, 0.01, nullptr, &r, err, sizeof err)) << err;
        EXPECT_NEAR(r.ff_model_v, kv0, 1e-14 * std::fabs(kv0));
        EXPECT_NEAR(r.ff_model_a, ka0, 1e-13 * std::fabs(ka0));
        EXPECT_EQ(0.0, r.kd); // these axes get a PI: pid_config_t's kff are today's
        EXPECT_EQ(r.ff_model_v, r.kff_v);
        EXPECT_EQ(r.ff_model_a, r.kff_a);
    }
}

TEST(PidTune, CurrentModeFeedForwardHasNoVelocityTerm)
{
    // A = (1 - x)^2 A'(x): kff_v = 0, kff_a = A'(1) / B(1). Double integrator with ZOH:
    // B = (1 + x) / 2, A' = 1 -> kff_a = 1.
    const double a[2] = {-2.0, 1.0}, b[2] = {0.5, 0.5};
    double kv, ka, h0;
    ASSERT_EQ(0, pid_tune_feed_forward(a, 2, b, 2, &kv, &ka, &h0));
    EXPECT_EQ(0.0, h0);
    EXPECT_NEAR(0.0, kv, 1e-15);
    EXPECT_NEAR(1.0, ka, 1e-15);
    // ARX(3, 3): A = (1 - x)^2 (1 + 0.4 x), A'(1) = 1.4, B(1) = 0.7
    const double a3[3] = {-1.6, 0.2, 0.4}, b3[3] = {0.2, 0.4, 0.1};
    ASSERT_EQ(0, pid_tune_feed_forward(a3, 3, b3, 3, &kv, &ka, &h0));
    EXPECT_NEAR(0.0, kv, 1e-15);
    EXPECT_NEAR(2.0, ka, 1e-14);
}

TEST(PidTune, FeedForwardInvertsAHigherOrderModelOnARamp)
{
    // ARX(3, 2) velocity mode A = (1 - x)(1 - 0.5 x + 0.2 x^2): in steady ramp r = v k the
    // inverse needs u = kff_v v; checked by the open loop reaching y[k+1] - y[k] = v.
    const double a[3] = {-1.5, 0.7, -0.2}, b[2] = {0.3, 0.1};
    double kv, ka, h0;
    ASSERT_EQ(0, pid_tune_feed_forward(a, 3, b, 2, &kv, &ka, &h0));
    EXPECT_NEAR((1.0 - 0.5 + 0.2) / 0.4, kv, 1e-12);
    std::vector<double> y(400, 0.0);
    const double v = 0.01;
    for (int k = 2; k + 1 < 400; ++k) y[k + 1] = 1.5 * y[k] - 0.7 * y[k - 1] + 0.2 * y[k - 2] + 0.4 * kv * v;
    EXPECT_NEAR(v, y[399] - y[398], 1e-12);
}

// ---- the rule on the axes --------------------------------------------------------------

TEST(PidTune, RuleMeetsItsConstraintsOnEveryAxis)
{
    for (const Model &m : models()) {
        SCOPED_TRACE(m.name);
        pid_tune_result_t r;
        char err[512] = "";
        ASSERT_EQ(0, tune(m, &r, err, sizeof err)) << err;
        EXPECT_GT(r.kp, 0.0);
        EXPECT_GT(r.ki, 0.0);
        EXPECT_GE(r.kd, 0.0);
        EXPECT_GE(r.d_tau_s, 0.5 * m.ts * (1 - 1e-12)); // filter capped below Nyquist
        // what the library says
        EXPECT_EQ(1, r.stable);
        EXPECT_LT(r.max_pole, 1.0);
        EXPECT_GE(r.pm_deg, 45.0);
        EXPECT_GE(r.gm_db, 6.0);
        EXPECT_LE(r.ms, 2.0);
        // recomputed here
        EXPECT_TRUE(schur_stable(charpoly(m, r)));
        const Margins g = margins(m, r);
        EXPECT_GE(g.pm, 45.0 - 0.01);
        EXPECT_GE(20.0 * std::log10(g.gm), 6.0 - 0.01);
        EXPECT_LE(g.ms, 2.0 + 1e-6);
        EXPECT_NEAR(g.pm, r.pm_deg, 0.05);
        EXPECT_NEAR(g.ms, r.ms, 1e-3 * r.ms);
        // the crossover is where |L| = 1
        const cd x = std::exp(cd(0.0, -2.0 * kPi * r.crossover_hz * m.ts));
        EXPECT_NEAR(1.0, std::abs(ctl(r, m.ts, x) * plant(m, x)), 1e-9);
        // the reported poles are roots of the characteristic polynomial
        const std::vector<double> p = charpoly(m, r);
        double mx = 0.0;
        for (int i = 0; i < r.n_poles; ++i) {
            const cd z(r.pole_re[i], r.pole_im[i]);
            mx = std::max(mx, std::abs(z));
            cd s = 0.0, zp = 1.0; // sum p_j z^(n-j)
            for (size_t j = p.size(); j-- > 0;) {
                s += p[j] * zp;
                zp *= z;
            }
            EXPECT_LT(std::abs(s), 1e-9 * std::abs(zp)) << "pole " << i;
        }
        EXPECT_NEAR(mx, r.max_pole, 1e-12);
        // the feed-forward pays back what the derivative on y takes when y follows r
        EXPECT_NEAR(r.kff_v, r.ff_model_v + r.kp * r.kd, 1e-12 * (1.0 + std::fabs(r.kff_v)));
        EXPECT_NEAR(r.kff_a, r.ff_model_a - r.kp * r.kd * (0.5 + r.d_tau_s / m.ts),
                    1e-12 * (1.0 + std::fabs(r.kff_a)));
    }
}

TEST(PidTune, HigherOrderModelWithACommonFactorGetsTheSameGains)
{
    // ARX(4, 4) = the default axis with A and B both multiplied by (1 + 0.5 x)(1 - 0.2 x): the
    // same G, so the same gains and feed-forward; the factor's roots join the closed-loop poles.
    const double f[3] = {1.0, 0.3, -0.1}, a2[3] = {1.0, -0.8771, -0.1228}, b2[2] = {0.5078, 0.2019};
    double A[5] = {0, 0, 0, 0, 0}, B[4] = {0, 0, 0, 0};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) A[i + j] += a2[i] * f[j];
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) B[i + j] += b2[i] * f[j];
    pid_tune_result_t r4, r2;
    char err[512];
    ASSERT_EQ(0, pid_tune(A + 1, 4, B, 4, 0.01, nullptr, &r4, err, sizeof err)) << err;
    ASSERT_EQ(0, pid_tune(a2 + 1, 2, b2, 2, 0.01, nullptr, &r2, err, sizeof err)) << err;
    EXPECT_NEAR(r2.kp, r4.kp, 1e-9 * r2.kp);
    EXPECT_NEAR(r2.ki, r4.ki, 1e-12);
    EXPECT_NEAR(r2.kff_v, r4.kff_v, 1e-9 * r2.kff_v);
    EXPECT_NEAR(r2.kff_a, r4.kff_a, 1e-9 * r2.kff_a);
    EXPECT_EQ(r2.n_poles + 2, r4.n_poles);
    EXPECT_NEAR(r2.max_pole, r4.max_pole, 1e-9);
    const Model m4{"arx44", {A[1], A[2], A[3], A[4]}, {B[0], B[1], B[2], B[3]}, 0.01};
    EXPECT_TRUE(schur_stable(charpoly(m4, r4)));
}

TEST(PidTune, TodaysFixedGainsAreStableInVelocityModeOnlyAndDivergeInCurrentMode)
{
    for (const Model &m : models()) {
        SCOPED_TRACE(m.name);
        pid_tune_result_t r;
        char err[256];
        ASSERT_EQ(0, pid_tune_analyse(m.a.data(), 2, m.b.data(), 2, m.ts, 1.3, 0.02, 0.0, 0.002,
                                      &r, err, sizeof err))
            << err;
        const bool current = m.a[1] > 0.5; // A ~ (1 - x)(1 - p x), p near 1
        EXPECT_EQ(current ? 0 : 1, r.stable);
        EXPECT_EQ(r.stable != 0, schur_stable(charpoly(m, r)));
        if (current) {
            // the firmware loop diverges too
            const pid_config_t c = config_of(r, m.ts, false);
            const std::vector<double> y = run(m, c, 20000, step_ref, 0.0);
            EXPECT_GT(std::fabs(y.back() - 1.0), 1e3);
        }
    }
}

TEST(PidTune, RefusesWhatCannotBeStabilisedRobustly)
{
    pid_tune_result_t r;
    std::memset(&r, 0x5a, sizeof r);
    pid_tune_result_t before;
    std::memcpy(&before, &r, sizeof r);
    char err[512] = "";
    // unstable pole z = 1.5 and a zero outside the unit circle at z = 1.2: any stabilising
    // controller has Ms >= |1 - 1.5 * 1.2| / |1.2 - 1.5| = 2.67 > 2
    const double a[1] = {-1.5}, b[2] = {1.0, -1.2};
    EXPECT_EQ(-1, pid_tune(a, 1, b, 2, 0.01, nullptr, &r, err, sizeof err));
    EXPECT_NE(nullptr, std::strstr(err, "no crossover")) << err;
    EXPECT_EQ(0, std::memcmp(&r, &before, sizeof r));
    std::printf("refusal: %s\n", err);
    // unstable pole z = 1.2 behind two samples of delay: stabilisable, but not with Ms <= 2
    const double au[1] = {-1.2}, bu[2] = {0.0, 1.0};
    err[0] = '\0';
    EXPECT_EQ(-1, pid_tune(au, 1, bu, 2, 0.01, nullptr, &r, err, sizeof err));
    EXPECT_NE(nullptr, std::strstr(err, "the most robust stable candidate")) << err;
    EXPECT_EQ(0, std::memcmp(&r, &before, sizeof r));
    std::printf("refusal: %s\n", err);
    // no input path
    const double a2[2] = {-0.8771, -0.1228}, b0[2] = {0.0, 0.0};
    err[0] = '\0';
    EXPECT_EQ(-1, pid_tune(a2, 2, b0, 2, 0.01, nullptr, &r, err, sizeof err));
    EXPECT_NE(nullptr, std::strstr(err, "b is all zero")) << err;
    EXPECT_EQ(0, std::memcmp(&r, &before, sizeof r));
    // bad orders and sample time
    EXPECT_EQ(-1, pid_tune(a2, 5, b0, 2, 0.01, nullptr, &r, err, sizeof err));
    const double b1[2] = {0.5, 0.2};
    EXPECT_EQ(-1, pid_tune(a2, 2, b1, 2, 0.0, nullptr, &r, err, sizeof err));
    EXPECT_EQ(0, std::memcmp(&r, &before, sizeof r));
}

TEST(PidTune, ClosedLoopWithFirmwarePidSettlesAndFeedForwardCutsTheRampError)
{
    for (const Model &m : models()) {
        SCOPED_TRACE(m.name);
        pid_tune_result_t r;
        char err[512];
        ASSERT_EQ(0, tune(m, &r, err, sizeof err)) << err;
        // long enough for the slowest pole to decay by 1e-7
        const int n = (int)std::ceil(std::log(1e-7) / std::log(r.max_pole)) + 200;
        // step, no feed-forward: settles to within 1e-3 of the 1 mm step
        const std::vector<double> ys = run(m, config_of(r, m.ts, false), n, step_ref, 0.0);
        double tail = 0.0;
        for (int k = n - n / 10; k <= n; ++k) tail = std::max(tail, std::fabs(ys[k] - 1.0));
        EXPECT_LT(tail, 1e-3);
        // the decay rate matches the slowest pole: envelope over two windows
        const std::vector<double> yd = run(m, config_of(r, m.ts, false), n, [](int) { return 0.0; }, 1.0);
        const int k1 = (int)(std::log(1e-2) / std::log(r.max_pole));
        const int k2 = (int)(std::log(1e-4) / std::log(r.max_pole));
        const int w = std::max(20, (k2 - k1) / 4);
        double e1 = 0.0, e2 = 0.0;
        for (int k = k1; k < k1 + w && k <= n; ++k) e1 = std::max(e1, std::fabs(yd[k]));
        for (int k = k2; k < k2 + w && k <= n; ++k) e2 = std::max(e2, std::fabs(yd[k]));
        const double rho = std::pow(e2 / e1, 1.0 / (k2 - k1));
        EXPECT_NEAR(std::log(rho) / std::log(r.max_pole), 1.0, 0.25) << "rho " << rho;
        // ramp entered over one period of the crossover: RMS error with the feed-forward far
        // below the one without
        g_blend = (int)std::ceil(1.0 / (r.crossover_hz * m.ts));
        const std::vector<double> y0 = run(m, config_of(r, m.ts, false), n, ramp_ref, 0.0);
        const std::vector<double> y1 = run(m, config_of(r, m.ts, true), n, ramp_ref, 0.0);
        double s0 = 0.0, s1 = 0.0;
        for (int k = 0; k <= n; ++k) {
            s0 += (y0[k] - ramp_ref(k)) * (y0[k] - ramp_ref(k));
            s1 += (y1[k] - ramp_ref(k)) * (y1[k] - ramp_ref(k));
        }
        EXPECT_LT(std::sqrt(s1), 0.1 * std::sqrt(s0));
        std::printf("%-18s step tail %.2e, ramp (blend %d samples) RMS error %.3e mm without FF, "
                    "%.3e with\n", m.name, tail, g_blend, std::sqrt(s0 / (n + 1)),
                    std::sqrt(s1 / (n + 1)));
    }
}

TEST(PidTune, PrintsTheTable)
{
    std::printf("%-18s %-5s %9s %8s %8s %9s %5s %8s %6s %6s %6s %6s %8s %9s %9s\n", "axis", "gains",
                "kp V/mm", "ki", "kd", "tau s", "beta", "fc Hz", "PM", "GM dB", "GMlo", "Ms",
                "max|p|", "kff_v", "kff_a");
    for (const Model &m : models()) {
        pid_tune_result_t r[2];
        char err[512];
        ASSERT_EQ(0, tune(m, &r[0], err, sizeof err)) << err;
        ASSERT_EQ(0, pid_tune_analyse(m.a.data(), 2, m.b.data(), 2, m.ts, 1.3, 0.02, 0.0, 0.002,
                                      &r[1], err, sizeof err));
        for (int j = 0; j < 2; ++j) {
            std::printf("%-18s %-5s %9.4g %8.4g %8.4g %9.3g %5g %8.3g %6.1f %6.1f %6.1f %6.3f "
                        "%8.5f %9.4g %9.4g%s\n",
                        j == 0 ? m.name : "", j == 0 ? "rule" : "fixed", r[j].kp, r[j].ki,
                        r[j].kd, r[j].d_tau_s, r[j].lead_ratio, r[j].crossover_hz, r[j].pm_deg,
                        r[j].gm_db, r[j].gm_low_db, r[j].ms, r[j].max_pole, r[j].kff_v,
                        r[j].kff_a, r[j].stable ? "" : "  UNSTABLE");
        }
    }
}

} // namespace
