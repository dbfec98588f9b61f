// SPDX-License-Identifier: MIT
// smrc_pp (the law that keeps the plant's zeros) and its design step (smrc_pp_design):
// - with R = 0 and S = 1 + c1 q^-1 it is law (18): it tracks smrc_arx tick for tick (float
//   rounding only) at lag 1 and lag N, with and without a Q filter;
// - the design places the requested poles (checked on the polynomials it returns), reproduces
//   (18) on the paper's model, and refuses what it cannot make stable, with the reason;
// - on a model whose sampled zero lies outside the unit circle, (18) diverges and smrc_pp
//   designed for it learns a periodic disturbance away.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <complex>
#include <vector>

#include "servo/smrc_arx.h"
#include "servo/smrc_pp.h"
#include "servo/smrc_pp_design.h"

namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr int kN = 400;

std::vector<float> g_store(2 * (kN + 1 + SMRC_PERIOD_EXTRA_MAX));
std::vector<float> g_store2(2 * (kN + 1 + SMRC_PERIOD_EXTRA_MAX));

smrc_pp_model_t paper_model()
{
    smrc_pp_model_t m{};
    m.na = 2;
    m.nb = 2;
    m.a[0] = -0.8699f;
    m.a[1] = -0.1301f;
    m.b[0] = 0.5099f;
    m.b[1] = 0.1952f;
    return m;
}

smrc_gains_t gains(int32_t n, int32_t q)
{
    smrc_gains_t g{};
    g.law.rho = 0.4f;
    g.law.eps = 0.1f;
    g.law.delta = 0.1f;
    g.period_n = n;
    g.q_filter = q;
    g.interp = SMRC_INTERP_CUBIC;
    return g;
}

// smrc_pp on model m with design d's surfaces (lag N's only when n > 1) at period n, Q filter q.
smrc_pp_config_t designed_config(const smrc_pp_model_t &m, const smrc_pp_design_t &d, int32_t n, int32_t q)
{
    smrc_pp_config_t pc{};
    pc.na = 2;
    pc.nb = 2;
    for (int i = 0; i < 4; ++i) {
        pc.a[i] = m.a[i];
        pc.b[i] = m.b[i];
    }
    pc.lag1 = d.lag1;
    pc.lagn = (n > 1) ? d.lagn : d.lag1;
    pc.gains = gains(n, q);
    return pc;
}

// Run smrc_arx and smrc_pp (R = 0, S = 1 - 0.5 q^-1) on the same ARX plant with a periodic
// disturbance; return the largest |u_pp - u_arx| relative to max |u|.
double lockstep(int32_t n, int32_t q)
{
    const smrc_pp_model_t m = paper_model();
    smrc_arx_config_t ac{};
    ac.a1 = m.a[0];
    ac.a2 = m.a[1];
    ac.b1 = m.b[0];
    ac.b2 = m.b[1];
    ac.c1 = -0.5f;
    ac.c2 = 1.0f;
    ac.gains = gains(n, q);
    smrc_pp_config_t pc{};
    pc.na = 2;
    pc.nb = 2;
    for (int i = 0; i < 4; ++i) {
        pc.a[i] = m.a[i];
        pc.b[i] = m.b[i];
    }
    pc.lag1.s[0] = 1.0f;
    pc.lag1.s[1] = -0.5f;
    pc.lagn = pc.lag1;
    pc.gains = ac.gains;
    smrc_arx_t arx;
    smrc_pp_t pp;
    EXPECT_EQ(SERVO_OK, smrc_arx_init(&arx, &ac, g_store.data(), (int32_t)g_store.size()));
    EXPECT_EQ(SERVO_OK, smrc_pp_init(&pp, &pc, g_store2.data(), (int32_t)g_store2.size()));
    double y = 0.0, y1 = 0.0, u1 = 0.0, worst = 0.0, umax = 0.0;
    int lag_n_ticks = 0;
    for (int k = 0; k < 6 * kN; ++k) {
        const double r = 20.0 * std::sin(2.0 * kPi * k / kN);
        const double rn = 20.0 * std::sin(2.0 * kPi * (k + 1) / kN);
        float ua = 0.0f, up = 0.0f;
        EXPECT_EQ(SERVO_OK, smrc_arx_compute(&arx, (float)y, (float)r, (float)rn, &ua));
        EXPECT_EQ(SERVO_OK, smrc_pp_compute(&pp, (float)y, (float)r, (float)rn, &up));
        // pp engages lag N SMRC_PP_HIST ticks after (18) (its d_N history must be of the
        // period): compare the ticks where both run the same lag.
        if (pp.tick.lag == arx.tick.lag) {
            worst = std::max(worst, std::fabs((double)up - ua));
        }
        umax = std::max(umax, std::fabs((double)ua));
        lag_n_ticks += (pp.tick.lag == n && n > 1) ? 1 : 0;
        // Both record the arx command: the histories stay the same plant's past.
        smrc_arx_record(&arx, (float)y, (float)r, ua);
        smrc_pp_record(&pp, (float)y, (float)r, ua);
        const double w = 0.05 * std::sin(2.0 * kPi * k / kN) + 0.02 * std::sin(6.0 * kPi * k / kN);
        const double yn = -m.a[0] * y - m.a[1] * y1 + m.b[0] * ua + m.b[1] * u1 + w;
        y1 = y;
        y = yn;
        u1 = ua;
    }
    if (n > 1) {
        EXPECT_GT(lag_n_ticks, 4 * kN); // lag N ran (it engages a few ticks after (18) does)
    }
    return worst / umax;
}

} // namespace

// Float rounding only: the two forms add the same terms in a different order. The bound
// 2e-4 of max |u| is ~10^3 float ulps (the commands reach 1/(c2 b1) ~ 2x the error terms).
TEST(SmrcPp, IsLaw18WhenRIsZeroLag1)
{
    EXPECT_LT(lockstep(1, SMRC_Q_OFF), 2e-4);
}

TEST(SmrcPp, IsLaw18WhenRIsZeroLagN)
{
    EXPECT_LT(lockstep(kN, SMRC_Q_OFF), 2e-4);
}

TEST(SmrcPp, IsLaw18WhenRIsZeroLagNWithQFilter)
{
    EXPECT_LT(lockstep(kN, SMRC_Q_FIR9), 2e-4);
}

TEST(SmrcPpDesign, PaperModelIsLaw18)
{
    const smrc_pp_model_t m = paper_model();
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    sp.cancel_radius = 0.5f; // cancel the paper's zero (-0.383) as (18) does
    smrc_pp_design_t d{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    EXPECT_EQ(1, d.use_arx);
    EXPECT_EQ(1, d.n_cancelled);
    EXPECT_NEAR(-0.1952 / 0.5099, d.zero_re[0], 1e-5);
    EXPECT_NEAR(0.5, d.z_pole, 1e-4); // the paper's c1 = -0.5 at 100 Hz
    EXPECT_NEAR(-0.5, d.lag1.s[1], 1e-4);
    EXPECT_NEAR(-0.5, d.lagn.s[1], 1e-4);
    for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(0.0, d.lag1.r[j], 1e-5);
        EXPECT_NEAR(0.0, d.lagn.r[j], 1e-5);
    }
    EXPECT_NEAR(0.0, d.learn, 1e-5);     // H = A R / D = 0: one period learns
    EXPECT_NEAR(2.0, d.e_s1, 1e-3);      // 1 / (1 - |c1|): today's guard
    EXPECT_NEAR(2.0, smrc_pp_e_bound_lag1(&d, 1.0f, 0.0f), 1e-3);
}

namespace
{
// P(z) for p in q^-1 powers, at z.
std::complex<double> at(const std::vector<double> &p, std::complex<double> z)
{
    std::complex<double> acc = 0.0;
    for (size_t i = 0; i < p.size(); ++i) {
        acc += p[i] * std::pow(z, -(double)i);
    }
    return acc;
}
std::vector<double> conv(const std::vector<double> &a, const std::vector<double> &b)
{
    std::vector<double> o(a.size() + b.size() - 1, 0.0);
    for (size_t i = 0; i < a.size(); ++i) {
        for (size_t j = 0; j < b.size(); ++j) {
            o[i + j] += a[i] * b[j];
        }
    }
    return o;
}
std::vector<double> add(std::vector<double> a, const std::vector<double> &b)
{
    a.resize(std::max(a.size(), b.size()), 0.0);
    for (size_t i = 0; i < b.size(); ++i) {
        a[i] += b[i];
    }
    return a;
}
} // namespace

// A zero outside the unit circle (mass 6 kg axis, b2/b1 = 1.04): kept. The returned surfaces
// solve A (1 - q^-1) R1 + B S1 = k D1 and A R_N + B S_N = k D_N with D's roots where asked.
TEST(SmrcPpDesign, PlacesThePolesAndKeepsAnOutsideZero)
{
    smrc_pp_model_t m{};
    m.na = 2;
    m.nb = 2;
    m.a[0] = -0.86285f;
    m.a[1] = -0.12243f;
    m.b[0] = 0.37671f;
    m.b[1] = 0.39288f;
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    sp.pole_hz = 25.0f;
    sp.cancel_radius = 0.5f;
    smrc_pp_design_t d{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    EXPECT_EQ(0, d.use_arx);
    EXPECT_EQ(0, d.n_cancelled);
    const double zp = std::exp(-2.0 * kPi * 25.0 * 0.01);
    EXPECT_NEAR(zp, d.z_pole, 1e-5);
    const std::vector<double> a = {1.0, m.a[0], m.a[1]};
    const std::vector<double> b = {m.b[0], m.b[1]};
    const std::vector<double> a1 = conv(a, {1.0, -1.0});
    const std::vector<double> r1 = {d.lag1.r[0], d.lag1.r[1]};
    const std::vector<double> s1 = {d.lag1.s[0], d.lag1.s[1], d.lag1.s[2]};
    const std::vector<double> d1 = add(conv(a1, r1), conv(b, s1));
    // D1 = k (1 - zp q^-1) (deadbeat rest): a root at zp, and at 0 (coefficients past 1 vanish).
    EXPECT_NEAR(0.0, std::abs(at(d1, zp)) / std::abs(d1[0]), 1e-4);
    for (size_t i = 2; i < d1.size(); ++i) {
        EXPECT_NEAR(0.0, d1[i] / d1[0], 1e-4) << i;
    }
    const std::vector<double> rn = {d.lagn.r[0], d.lagn.r[1]};
    const std::vector<double> sn = {d.lagn.s[0], d.lagn.s[1]};
    const std::vector<double> dn = add(conv(a, rn), conv(b, sn));
    EXPECT_NEAR(0.0, std::abs(at(dn, zp)) / std::abs(dn[0]), 1e-4);
    EXPECT_NEAR(0.0, dn[2] / dn[0], 1e-4);
    // The zero stays: 1 + (b2/b1) q^-1 is not a factor of D (which is (1 - zp q^-1) alone).
    EXPECT_NEAR(-m.b[1] / m.b[0], d.zero_re[0], 1e-5);
    // Maximum modulus: max |H| >= 1 without a Q filter, so the design needs one.
    EXPECT_GE(d.learn_q[SMRC_Q_OFF], 1.0f);
    EXPECT_NE(SMRC_Q_OFF, d.q_filter);
    EXPECT_LE(d.learn, SMRC_PP_LEARN_MAX);
}

TEST(SmrcPpDesign, AutoPoleReachesTheLearningMargin)
{
    smrc_pp_model_t m{};
    m.na = 2;
    m.nb = 2;
    m.a[0] = -0.86285f;
    m.a[1] = -0.12243f;
    m.b[0] = 0.37671f;
    m.b[1] = 0.39288f;
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    smrc_pp_design_t d{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    EXPECT_LE(d.h1, SMRC_PP_H1_MAX);
    EXPECT_GT(d.pole_hz, SMRC_PP_POLE_HZ_MIN);
    // The slowest such pole: one step slower misses the margin.
    sp.pole_hz = d.pole_hz / SMRC_PP_POLE_STEP;
    smrc_pp_design_t slower{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &slower));
    EXPECT_GT(slower.h1, SMRC_PP_H1_MAX);
    EXPECT_GT(smrc_pp_e_bound_lagn(&d, 1.0f, 1.0f), 0.0f);
}

TEST(SmrcPpDesign, Refusals)
{
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    smrc_pp_design_t d{};
    d.pole_hz = 123.0f;
    smrc_pp_model_t m = paper_model();
    m.b[0] = 0.0f;
    EXPECT_EQ(SERVO_E_CB_ZERO, smrc_pp_design(&m, 0.01f, &sp, &d));
    m = paper_model();
    m.a[1] = NAN;
    EXPECT_EQ(SERVO_E_NOT_FINITE, smrc_pp_design(&m, 0.01f, &sp, &d));
    m = paper_model();
    m.na = 5;
    EXPECT_EQ(SERVO_E_NX_RANGE, smrc_pp_design(&m, 0.01f, &sp, &d));
    // B with a zero at z = 1 shares the root of A (1 - q^-1): no surface places that pole.
    m = paper_model();
    m.b[1] = -m.b[0];
    EXPECT_EQ(SERVO_E_UNCONTROLLABLE, smrc_pp_design(&m, 0.01f, &sp, &d));
    m = paper_model();
    sp.pole_hz = 60.0f; // 0.6 of the sample rate: above Nyquist
    EXPECT_EQ(SERVO_E_RANGE, smrc_pp_design(&m, 0.01f, &sp, &d));
    // A zero outside, a slow pole and no Q filter allowed: max |H| >= 1, refused.
    smrc_pp_spec_default(&sp);
    sp.pole_hz = 11.0f;
    sp.q_filter = SMRC_Q_OFF;
    m.b[1] = 1.5f * m.b[0];
    EXPECT_EQ(SERVO_E_UNSTABLE, smrc_pp_design(&m, 0.01f, &sp, &d));
    EXPECT_EQ(123.0f, d.pole_hz); // untouched by every refusal
}

TEST(SmrcPpDesign, Roots)
{
    // (z - 0.5)(z + 0.25)(z^2 + 0.81) = z^4 - 0.25 z^3 + 0.685 z^2 - 0.2025 z - 0.10125
    const float p[5] = {1.0f, -0.25f, 0.685f, -0.2025f, -0.10125f};
    float re[4], im[4];
    ASSERT_EQ(4, smrc_pp_roots(p, 4, re, im));
    int found = 0;
    for (int i = 0; i < 4; ++i) {
        const std::complex<double> z(re[i], im[i]);
        for (std::complex<double> want : {std::complex<double>(0.5, 0), std::complex<double>(-0.25, 0),
                                          std::complex<double>(0, 0.9), std::complex<double>(0, -0.9)}) {
            found += (std::abs(z - want) < 1e-4) ? 1 : 0;
        }
    }
    EXPECT_EQ(4, found);
}

// The axis (18) cannot run: b2/b1 = 1.5 (zero at -1.5). A periodic disturbance; (18) diverges,
// smrc_pp from the design step learns it: the last period's error is below 2 % of the first's.
TEST(SmrcPp, LearnsWhereLaw18Diverges)
{
    smrc_pp_model_t m = paper_model();
    m.b[1] = 1.5f * m.b[0];
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    smrc_pp_design_t d{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    ASSERT_EQ(0, d.use_arx);
    auto run = [&](bool use_pp, double *first, double *last) {
        smrc_pp_config_t pc = designed_config(m, d, kN, d.q_filter);
        pc.gains.law.eps = 0.0f; // linear reaching: the learning alone
        smrc_arx_config_t ac{};
        ac.a1 = m.a[0];
        ac.a2 = m.a[1];
        ac.b1 = m.b[0];
        ac.b2 = m.b[1];
        ac.c1 = -0.5f;
        ac.c2 = 1.0f;
        ac.gains = pc.gains;
        smrc_pp_t pp;
        smrc_arx_t arx;
        EXPECT_EQ(SERVO_OK, smrc_pp_init(&pp, &pc, g_store.data(), (int32_t)g_store.size()));
        EXPECT_EQ(SERVO_OK, smrc_arx_init(&arx, &ac, g_store2.data(), (int32_t)g_store2.size()));
        double y = 0.0, y1 = 0.0, u1 = 0.0;
        *first = 0.0;
        *last = 0.0;
        for (int k = 0; k < 12 * kN; ++k) {
            float u = 0.0f;
            const servo_err_t e = use_pp ? smrc_pp_compute(&pp, (float)y, 0.0f, 0.0f, &u)
                                         : smrc_arx_compute(&arx, (float)y, 0.0f, 0.0f, &u);
            if (e != SERVO_OK || std::fabs(y) > 1e6) {
                *last = INFINITY;
                return;
            }
            if (use_pp) {
                smrc_pp_record(&pp, (float)y, 0.0f, u);
            } else {
                smrc_arx_record(&arx, (float)y, 0.0f, u);
            }
            const double w = 0.05 * std::sin(2.0 * kPi * k / kN) + 0.02 * std::sin(6.0 * kPi * k / kN);
            const double yn = -m.a[0] * y - m.a[1] * y1 + m.b[0] * u + m.b[1] * u1 + w;
            y1 = y;
            y = yn;
            u1 = u;
            if (k >= kN && k < 2 * kN) {
                *first = std::max(*first, std::fabs(y));
            }
            if (k >= 11 * kN) {
                *last = std::max(*last, std::fabs(y));
            }
        }
    };
    double f18 = 0.0, l18 = 0.0, fpp = 0.0, lpp = 0.0;
    run(false, &f18, &l18);
    run(true, &fpp, &lpp);
    EXPECT_FALSE(std::isfinite(l18) && l18 < 1.0) << "law (18) on a zero at -1.5: " << l18;
    ASSERT_TRUE(std::isfinite(lpp));
    EXPECT_LT(lpp, 0.02 * fpp) << "first period " << fpp << " last " << lpp;
}

// The law chosen does not depend on smrc_pp's cancel radius: (18) on the paper's model at the
// default radius (0.2, which keeps its zero for smrc_pp), smrc_pp once |b2/b1| >= 0.5.
TEST(SmrcPpDesign, Law18IsChosenByItsOwnRadius)
{
    smrc_pp_model_t m = paper_model();
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    smrc_pp_design_t d{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    EXPECT_EQ(1, d.use_arx);
    EXPECT_EQ(0, d.n_cancelled); // kept by smrc_pp's surfaces at radius 0.2
    m.b[1] = 0.51f * m.b[0];
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    EXPECT_EQ(0, d.use_arx);
}

namespace
{

// The law as the header states it, in double, from the same history (identity period read):
// s_L[k] = S e[k] + R d_L u[k-1..], and u[k] from s_L[k+1] = T(s_L[k]) - d* with the model's
// y[k+1] = y[k+1-L] + d_L y[k+1]. The history holds every tick from k = 0 (index = tick).
struct Direct {
    const smrc_pp_config_t *c;
    std::vector<double> y, u, r;
    double dl(const std::vector<double> &v, int k, int lag) const
    {
        return v[k] - v[k - lag];
    }
    // u[k] for the tick k whose y[k], r[k] (and r[k+1] = rn) are already in y, r.
    double u_at(int k, int lag, double rn, double *s_out) const
    {
        const smrc_pp_surface_t &sf = (lag == 1) ? c->lag1 : c->lagn;
        double s = 0.0;
        for (int i = 0; i < SMRC_PP_HIST; ++i) {
            s += sf.s[i] * (y[k - i] - r[k - i]);
        }
        for (int i = 1; i <= SMRC_PP_ORDER_MAX; ++i) {
            s += sf.r[i - 1] * dl(u, k - i, lag);
        }
        const smrc_gains_t &g = c->gains;
        const double dstar = (lag == 1) ? ((g.period_n == 1) ? g.dstar : 0.0) : g.dstar;
        const double target = (1.0 - g.law.rho) * s - g.law.eps * s / (std::fabs(s) + g.law.delta) - dstar;
        // s[k+1] = e[k+1] + sum_{i>=1} S_i e[k+1-i] + R_1 du[k] + sum_{i>=2} R_i du[k+1-i],
        // e[k+1] = y[k+1-L] + dy[k+1] - rn, dy[k+1] = -sum a_i dy[k+1-i] + b_1 du[k] + ...
        double rest = y[k + 1 - lag] - rn;
        for (int i = 1; i <= SMRC_PP_ORDER_MAX; ++i) {
            rest -= c->a[i - 1] * dl(y, k + 1 - i, lag);
        }
        for (int i = 2; i <= SMRC_PP_ORDER_MAX; ++i) {
            rest += (c->b[i - 1] + sf.r[i - 1]) * dl(u, k + 1 - i, lag);
        }
        for (int i = 1; i < SMRC_PP_HIST; ++i) {
            rest += sf.s[i] * (y[k + 1 - i] - r[k + 1 - i]);
        }
        *s_out = s;
        return u[k - lag] + (target - rest) / (c->b[0] + sf.r[0]);
    }
};

// Every coefficient the orders allow nonzero (surfaces need not be designed for this check).
smrc_pp_config_t direct_config(int32_t na, int32_t nb, int32_t n)
{
    smrc_pp_config_t c{};
    c.na = na;
    c.nb = nb;
    const float a[4] = {-1.1f, 0.35f, -0.12f, 0.04f};
    const float b[4] = {0.45f, 0.3f, -0.15f, 0.07f};
    for (int i = 0; i < 4; ++i) {
        c.a[i] = (i < na) ? a[i] : 0.0f;
        c.b[i] = (i < nb) ? b[i] : 0.0f;
    }
    const float s1[5] = {1.0f, -0.6f, 0.25f, -0.11f, 0.05f};
    const float r1[4] = {0.2f, -0.13f, 0.09f, -0.04f};
    for (int i = 0; i < 5; ++i) {
        c.lag1.s[i] = (i <= na) ? s1[i] : 0.0f;       // S1: na + 1 terms
        c.lagn.s[i] = (i < na) ? 0.8f * s1[i] : 0.0f; // S_N: na terms
    }
    c.lagn.s[0] = 1.0f;
    for (int i = 0; i < 4; ++i) {
        c.lag1.r[i] = (i < nb) ? r1[i] : 0.0f;
        c.lagn.r[i] = (i < nb) ? -0.7f * r1[i] : 0.0f;
    }
    c.gains = gains(n, SMRC_Q_OFF);
    c.gains.dstar = 0.01f;
    return c;
}

// Run smrc_pp on a bounded y, r (no plant: the law only reads them) with the applied command
// clamped, against Direct; the largest |u - u_direct| relative to max |u| over the ticks whose
// history is real (lag 1 after SMRC_PP_HIST ticks, every lag-N tick).
double direct_worst(int32_t na, int32_t nb, int32_t n, int *lag_n_ticks)
{
    const smrc_pp_config_t c = direct_config(na, nb, n);
    smrc_pp_t pp;
    EXPECT_EQ(SERVO_OK, smrc_pp_init(&pp, &c, g_store.data(), (int32_t)g_store.size()));
    Direct ref{&c, {}, {}, {}};
    const int ticks = 5 * n + 40;
    auto sig_y = [](int k) { return 3.0 * std::sin(0.21 * k) + 0.7 * std::cos(0.05 * k * k); };
    auto sig_r = [](int k) { return 2.5 * std::sin(0.19 * k + 0.3); };
    double worst = 0.0, umax = 1e-9;
    *lag_n_ticks = 0;
    for (int k = 0; k < ticks; ++k) {
        ref.y.push_back((float)sig_y(k));
        ref.r.push_back((float)sig_r(k));
        const float rn = (float)sig_r(k + 1);
        float u = 0.0f;
        EXPECT_EQ(SERVO_OK, smrc_pp_compute(&pp, (float)ref.y[k], (float)ref.r[k], rn, &u));
        const int lag = pp.tick.lag;
        if (k > 2 * SMRC_PP_HIST && (lag == 1 || k > n + 2 * SMRC_PP_HIST)) {
            double s = 0.0;
            const double ud = ref.u_at(k, lag, rn, &s);
            worst = std::max(worst, std::fabs((double)u - ud));
            umax = std::max(umax, std::fabs(ud));
            EXPECT_NEAR(s, pp.tick.s, 1e-4 * (1.0 + std::fabs(s))) << "tick " << k;
        }
        *lag_n_ticks += (lag == n) ? 1 : 0;
        const float ua = std::max(-5.0f, std::min(5.0f, u));
        ref.u.push_back(ua);
        smrc_pp_record(&pp, (float)ref.y[k], (float)ref.r[k], ua);
    }
    return worst / umax;
}

} // namespace

// The step against the header's equations, every order class of its sums (kernels (2,1) ..
// (4,4)): the coefficients past the orders are skipped, not the ones within.
TEST(SmrcPp, MatchesTheDirectFormula)
{
    const int32_t orders[][2] = {{3, 3}, {4, 4}, {2, 4}, {2, 2}, {1, 2}, {4, 1}, {3, 2}};
    for (const auto &o : orders) {
        int lag_n_ticks = 0;
        EXPECT_LT(direct_worst(o[0], o[1], 20, &lag_n_ticks), 1e-4) << o[0] << "," << o[1];
        EXPECT_GT(lag_n_ticks, 3 * 20) << o[0] << "," << o[1];
        EXPECT_LT(direct_worst(o[0], o[1], 1, &lag_n_ticks), 1e-4) << o[0] << "," << o[1] << " N = 1";
    }
}

// Engagement: lag N once the ring holds a period recorded since the start (or the last mark) and
// SMRC_PP_HIST more ticks, not before; smrc_pp_mark returns to lag 1 at once, the same count again.
TEST(SmrcPp, EngagesLagNAfterAPeriodAndTheHistory)
{
    const int32_t n = 20;
    const smrc_pp_config_t c = direct_config(3, 3, n);
    smrc_pp_t pp;
    ASSERT_EQ(SERVO_OK, smrc_pp_init(&pp, &c, g_store.data(), (int32_t)g_store.size()));
    auto first_lag_n = [&](int from) {
        for (int k = 0; k < 4 * n; ++k) {
            float u = 0.0f;
            EXPECT_EQ(SERVO_OK, smrc_pp_compute(&pp, 0.1f * std::sin(0.3f * (float)(from + k)), 0.0f, 0.0f, &u));
            if (pp.tick.lag == n) {
                return k;
            }
            EXPECT_EQ(1, pp.tick.lag);
            smrc_pp_record(&pp, 0.1f * std::sin(0.3f * (float)(from + k)), 0.0f, std::max(-1.0f, std::min(1.0f, u)));
        }
        return -1;
    };
    // The ring holds N + 1 samples (the paper's read): lag N at the compute after N + 1 + HIST records.
    EXPECT_EQ(n + 1 + SMRC_PP_HIST, first_lag_n(0));
    for (int k = 0; k < 3; ++k) {
        float u = 0.0f;
        EXPECT_EQ(SERVO_OK, smrc_pp_compute(&pp, 0.0f, 0.0f, 0.0f, &u));
        EXPECT_EQ(n, pp.tick.lag);
        smrc_pp_record(&pp, 0.0f, 0.0f, 0.0f);
    }
    smrc_pp_mark(&pp);
    EXPECT_EQ(n + 1 + SMRC_PP_HIST, first_lag_n(100));
}

// Issue 19: the drive records only the instance that runs and seeds the other when its role
// begins. An instance seeded from another that recorded the same ticks steps exactly as one that
// recorded them itself (and was then marked, as the seed marks): every u bit for bit and every
// lag, through lag N's engagement (a full ring and SMRC_PP_HIST ticks after the seed), with the
// design's Q filter on the tracking instance, in both directions and for any history held; and
// with the largest orders (4, 4: the sums read the short history back to age
// SMRC_PP_ORDER_MAX - 1, all the seed copies) and fir9.
TEST(SmrcPpSeed, StepsAsAnInstanceThatRecordedEveryTick)
{
    smrc_pp_model_t m = paper_model();
    m.b[1] = 1.5f * m.b[0]; // a zero outside the unit circle: R != 0, the design's own Q filter
    smrc_pp_spec_t sp;
    smrc_pp_spec_default(&sp);
    smrc_pp_design_t d{};
    ASSERT_EQ(SERVO_OK, smrc_pp_design(&m, 0.01f, &sp, &d));
    ASSERT_NE(SMRC_Q_OFF, d.q_filter);
    for (const int32_t order : {2, SMRC_PP_ORDER_MAX}) {
        SCOPED_TRACE(testing::Message() << "orders " << order);
        auto config = [&](int32_t n) {
            if (order == 2) {
                return designed_config(m, d, n, (n > 1) ? d.q_filter : (int32_t)SMRC_Q_OFF);
            }
            smrc_pp_config_t c = direct_config(order, order, n); // not designed: no plant here
            c.gains.q_filter = (n > 1) ? (int32_t)SMRC_Q_FIR9 : (int32_t)SMRC_Q_OFF;
            return c;
        };
        const int32_t n_trk = 12;
        static std::vector<float> st_src(2 * (kN + 1 + SMRC_PERIOD_EXTRA_MAX));
        static std::vector<float> st_ref(2 * (kN + 1 + SMRC_PERIOD_EXTRA_MAX));
        static std::vector<float> st_dst(2 * (kN + 1 + SMRC_PERIOD_EXTRA_MAX));
        auto y_at = [](int k) {
            return 0.02f * std::sin(0.37f * (float)k) + 0.004f * (float)(k % 5);
        };
        auto r_at = [](int k) { return 0.2f * std::sin(0.05f * (float)k); };
        for (const int32_t dst_n : {n_trk, 1}) {
            const int32_t src_n = (dst_n == 1) ? n_trk : 1;
            for (const int held : {0, 1, 2, 5, 40}) {
                SCOPED_TRACE(testing::Message() << "dst N " << dst_n << ", held " << held);
                const smrc_pp_config_t cs = config(src_n);
                const smrc_pp_config_t cd = config(dst_n);
                smrc_pp_t src{};
                smrc_pp_t ref{};
                smrc_pp_t dst{};
                ASSERT_EQ(SERVO_OK, smrc_pp_init(&src, &cs, st_src.data(), (int32_t)st_src.size()));
                ASSERT_EQ(SERVO_OK, smrc_pp_init(&ref, &cd, st_ref.data(), (int32_t)st_ref.size()));
                ASSERT_EQ(SERVO_OK, smrc_pp_init(&dst, &cd, st_dst.data(), (int32_t)st_dst.size()));
                for (int k = 0; k < 60; ++k) { // stale history and tick state in the destination
                    float u = 0.0f;
                    ASSERT_EQ(SERVO_OK,
                              smrc_pp_compute(&dst, 0.1f * (float)(k % 7), 0.0f, 0.0f, &u));
                    smrc_pp_record(&dst, 0.1f * (float)(k % 7), 0.0f,
                                   std::max(-1.0f, std::min(1.0f, u)));
                }
                for (int k = 0; k < held; ++k) { // src runs; ref only records, as both did before
                    float u = 0.0f;
                    ASSERT_EQ(SERVO_OK, smrc_pp_compute(&src, y_at(k), r_at(k), r_at(k + 1), &u));
                    u = std::max(-1.0f, std::min(1.0f, u));
                    smrc_pp_record(&src, y_at(k), r_at(k), u);
                    smrc_pp_record(&ref, y_at(k), r_at(k), u);
                }
                smrc_pp_mark(&ref);
                smrc_pp_seed(&dst, &src);
                EXPECT_EQ(ref.hist.count >= 1, dst.hist.count >= 1);
                bool lag_n_seen = false;
                for (int k = held;
                     k < held + 3 * (n_trk + 1 + SMRC_PERIOD_EXTRA_MAX + SMRC_PP_HIST); ++k) {
                    float ur = 0.0f;
                    float ud = 0.0f;
                    ASSERT_EQ(SERVO_OK, smrc_pp_compute(&ref, y_at(k), r_at(k), r_at(k + 1), &ur));
                    ASSERT_EQ(SERVO_OK, smrc_pp_compute(&dst, y_at(k), r_at(k), r_at(k + 1), &ud));
                    ASSERT_EQ(0, std::memcmp(&ur, &ud, sizeof ur))
                        << "tick " << k << ": " << ur << " vs " << ud;
                    ASSERT_EQ(ref.tick.lag, dst.tick.lag) << "tick " << k;
                    lag_n_seen = lag_n_seen || (dst_n > 1 && dst.tick.lag == dst_n);
                    const float u = std::max(-1.0f, std::min(1.0f, ur));
                    smrc_pp_record(&ref, y_at(k), r_at(k), u);
                    smrc_pp_record(&dst, y_at(k), r_at(k), u);
                }
                EXPECT_EQ(dst_n > 1, lag_n_seen) << "lag N engaged on the tracking instance";
            }
        }
    }
}

// Issue 19: a filtered lag-N step takes (P y)[k-N] and (P u)[k-N] from the last step's reads one
// tick ahead (pk_ok) instead of walking the kernel for them. Bit for bit the whole walk: the same
// run with the read-ahead cleared before every step gives every u identically, for every Q
// filter, with and without a fractional period (the cubic read), through ticks that record
// without a step (the read-ahead must not survive them) and a refused step (NaN: refused, and
// the next step is the same as with no refusal).
TEST(SmrcPp, TheReadAheadIsTheWholeWalkBitForBit)
{
    for (const int32_t q : {(int32_t)SMRC_Q_FIR3, (int32_t)SMRC_Q_FIR5, (int32_t)SMRC_Q_FIR9, (int32_t)SMRC_Q_FIR13}) {
        for (const float frac : {0.0f, 0.37f}) {
            SCOPED_TRACE(testing::Message() << "q " << q << ", frac " << frac);
            smrc_pp_config_t c = direct_config(3, 3, 30);
            c.gains.q_filter = q;
            c.gains.period_frac = frac;
            smrc_pp_t a{};
            smrc_pp_t b{};
            ASSERT_EQ(SERVO_OK, smrc_pp_init(&a, &c, g_store.data(), (int32_t)g_store.size()));
            ASSERT_EQ(SERVO_OK, smrc_pp_init(&b, &c, g_store2.data(), (int32_t)g_store2.size()));
            int ahead = 0;
            for (int k = 0; k < 400; ++k) {
                const float y = 0.03f * std::sin(0.21f * (float)k) + 0.002f * (float)(k % 3);
                const float r = 0.05f * std::sin(0.2f * (float)k);
                const float rn = 0.05f * std::sin(0.2f * (float)(k + 1));
                if (k % 97 == 50) { // a tick that records without a step
                    smrc_pp_record(&a, y, r, 0.1f);
                    smrc_pp_record(&b, y, r, 0.1f);
                    continue;
                }
                if (k % 89 == 60) { // a refused step (NaN), then the tick's own
                    float u_nan = 0.0f;
                    EXPECT_EQ(SERVO_E_NOT_FINITE, smrc_pp_compute(&a, NAN, r, rn, &u_nan));
                }
                ahead += (a.pk_ok != 0) ? 1 : 0;
                b.pk_ok = 0; // b walks the whole kernel every tick
                float ua = 0.0f;
                float ub = 0.0f;
                ASSERT_EQ(SERVO_OK, smrc_pp_compute(&a, y, r, rn, &ua));
                ASSERT_EQ(SERVO_OK, smrc_pp_compute(&b, y, r, rn, &ub));
                ASSERT_EQ(0, std::memcmp(&ua, &ub, sizeof ua)) << "tick " << k << ": " << ua << " vs " << ub;
                ASSERT_EQ(a.tick.lag, b.tick.lag);
                const float u = std::max(-1.0f, std::min(1.0f, ua));
                smrc_pp_record(&a, y, r, u);
                smrc_pp_record(&b, y, r, u);
            }
            EXPECT_GT(ahead, 250) << "the read-ahead ran (lag N from tick ~40 on)";
        }
    }
}

// Issue 19: smrc_pp_reset is O(1) and leaves the short history to the first record after it,
// which writes all of it (e at every age, every difference 0: at rest before the first sample).
// An instance reset after a run steps exactly as a new one from there on, every u bit for bit.
TEST(SmrcPp, AResetInstanceStepsAsANewOne)
{
    const smrc_pp_config_t c = direct_config(4, 4, 20);
    smrc_pp_t used{};
    smrc_pp_t fresh{};
    ASSERT_EQ(SERVO_OK, smrc_pp_init(&used, &c, g_store.data(), (int32_t)g_store.size()));
    for (int k = 0; k < 80; ++k) { // a history of its own in every field of the short rings
        float u = 0.0f;
        const float y = 0.07f * std::sin(0.4f * (float)k) - 0.01f;
        ASSERT_EQ(SERVO_OK, smrc_pp_compute(&used, y, 0.0f, 0.0f, &u));
        smrc_pp_record(&used, y, 0.0f, std::max(-1.0f, std::min(1.0f, u)));
    }
    smrc_pp_reset(&used);
    ASSERT_EQ(SERVO_OK, smrc_pp_init(&fresh, &c, g_store2.data(), (int32_t)g_store2.size()));
    for (int k = 0; k < 60; ++k) {
        const float y = 0.02f * std::cos(0.3f * (float)k);
        const float r = 0.01f * (float)(k % 4);
        float ua = 0.0f;
        float ub = 0.0f;
        ASSERT_EQ(SERVO_OK, smrc_pp_compute(&used, y, r, r, &ua));
        ASSERT_EQ(SERVO_OK, smrc_pp_compute(&fresh, y, r, r, &ub));
        ASSERT_EQ(0, std::memcmp(&ua, &ub, sizeof ua)) << "tick " << k << ": " << ua << " vs " << ub;
        const float u = std::max(-1.0f, std::min(1.0f, ua));
        smrc_pp_record(&used, y, r, u);
        smrc_pp_record(&fresh, y, r, u);
    }
}
