// SPDX-License-Identifier: MIT
// The bounds of section 3 are true, not only transcribed: for random gains the switching
// dynamics (3), s[k+1] = (1-rho) s - eps s/(|s|+delta) + (d - d*), |d - d*| <= Delta, iterated
// in double, satisfy the three definitions of NOTES.md with the float bounds of smc_bounds,
// and each bound is the smallest one (shrunk by 0.1 % it fails its definition).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <random>
#include <vector>

#include "servo/smc_bounds.h"

namespace
{

struct Gains {
    float rho, eps, delta, dd; // dd = Delta
};

// Right-hand side of (3) in double with the disturbance term e = d - d*; the float gains are
// exact in double, so the only float rounding in a comparison is that of the bounds.
double next_s(const Gains &g, double s, double e)
{
    const double den = std::fabs(s) + g.delta;
    const double sw = (den > 0.0) ? g.eps * s / den : 0.0; // delta = 0, s = 0: sgn 0 = 0
    return (1.0 - g.rho) * s - sw + e;
}

// Slack on every bound: they are evaluated in float. The quadratic roots amplify the rounding
// of their linear coefficient by at most (rho delta + eps + Delta)/disc <= sqrt(Delta/(rho
// delta)) + 3 <= 50 in the sampled ranges (rho >= 0.05, delta, Delta >= 0.01), and D_dip's
// cancellation by at most (sqrt((1-rho)delta)+sqrt(eps))/sqrt(Delta) <= 40; times 2 * 2^-24
// that is <= 6e-6. 1e-5 relative covers it and is still 100x below the 1e-3 tightness probe.
constexpr double kSlack = 1e-5;
constexpr double kShrink = 1e-3; // tightness probe: a bound shrunk by 0.1 % must fail

// Random gains covering every regime of (11): eps up to 3x the threshold (1-rho)(delta+Delta)
// lands in regime 1 ~17 %, 2 ~16 %, 3 ~52 %, 4 ~15 % of the draws (fixed seed).
std::vector<Gains> random_gains(unsigned seed, int count)
{
    std::mt19937 gen(seed);
    std::uniform_real_distribution<float> rho(0.05f, 0.95f);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::uniform_real_distribution<float> width(0.01f, 1.0f);
    std::vector<Gains> out;
    for (int i = 0; i < count; ++i) {
        Gains g;
        g.rho = rho(gen);
        g.delta = width(gen);
        g.dd = width(gen);
        g.eps = 3.0f * (1.0f - g.rho) * (g.delta + g.dd) * unit(gen);
        out.push_back(g);
    }
    return out;
}

smc_bounds_t bounds_of(const Gains &g)
{
    const reaching_law_t law = {g.rho, g.eps, g.delta};
    smc_bounds_t b{};
    EXPECT_EQ(smc_bounds_compute(&law, g.dd, &b), SERVO_OK);
    return b;
}

testing::Message describe(const Gains &g)
{
    testing::Message m;
    m << std::setprecision(9) << "rho=" << g.rho << " eps=" << g.eps << " delta=" << g.delta
      << " Delta=" << g.dd;
    return m;
}

// Points of [-q, q]: a uniform grid, the ends, the extremum s_min of f (where the band's lower
// edge is decided) and points next to 0 (where the delta = 0 law jumps).
std::vector<double> band_grid(const Gains &g, double q, int n)
{
    std::vector<double> pts;
    for (int i = 0; i <= n; ++i) {
        pts.push_back(q * (2.0 * i / n - 1.0));
    }
    const double s_min = std::sqrt(g.eps * static_cast<double>(g.delta) / (1.0 - g.rho)) - g.delta;
    if (s_min > 0.0 && s_min <= q) {
        pts.push_back(s_min);
        pts.push_back(-s_min);
    }
    pts.push_back(1e-12 * q);
    pts.push_back(-1e-12 * q);
    return pts;
}

// Largest |s[k+1]| - q over the band |s| <= q, both extreme disturbances: <= 0 iff invariant.
double band_excess(const Gains &g, double q)
{
    double worst = -q;
    for (double s : band_grid(g, q, 800)) {
        for (double e : {-static_cast<double>(g.dd), static_cast<double>(g.dd)}) {
            worst = std::max(worst, std::fabs(next_s(g, s, e)) - q);
        }
    }
    return worst;
}

// Points with |s| > a (1 + kSlack), geometric up to 50 a, both signs.
std::vector<double> outside(double a)
{
    std::vector<double> pts;
    const double lo = a * (1.0 + 2.0 * kSlack);
    for (int i = 0; i <= 200; ++i) {
        const double s = lo * std::pow(50.0, i / 200.0);
        pts.push_back(s);
        pts.push_back(-s);
    }
    return pts;
}

bool falls_strictly(const Gains &g, double s, double e)
{
    return std::fabs(next_s(g, s, e)) < std::fabs(s);
}

bool keeps_sign_and_falls(const Gains &g, double s, double e)
{
    const double n = next_s(g, s, e);
    return (s > 0.0) ? (0.0 < n && n < s) : (s < n && n < 0.0);
}

TEST(SmcBoundsProperty, QsmBandIsInvariantInEveryRegime)
{
    int per_regime[5] = {0, 0, 0, 0, 0};
    for (const Gains &g : random_gains(11u, 3000)) {
        const smc_bounds_t b = bounds_of(g);
        per_regime[b.qsm_regime]++;
        EXPECT_LE(band_excess(g, b.qsm), kSlack * b.qsm)
            << describe(g) << " regime " << b.qsm_regime << " QSM " << b.qsm;
    }
    for (int r = 1; r <= 4; ++r) {
        EXPECT_GE(per_regime[r], 200) << "regime " << r << " under-sampled";
    }
}

TEST(SmcBoundsProperty, AbsoluteValueFallsStrictlyOutsideAbsoluteLayer)
{
    std::mt19937 gen(12u);
    for (const Gains &g : random_gains(12u, 3000)) {
        const smc_bounds_t b = bounds_of(g);
        std::uniform_real_distribution<double> e_rand(-g.dd, g.dd);
        for (double s : outside(b.al)) {
            for (double e : {-static_cast<double>(g.dd), static_cast<double>(g.dd), e_rand(gen)}) {
                ASSERT_TRUE(falls_strictly(g, s, e))
                    << describe(g) << " AL " << b.al << " s " << s << " e " << e;
            }
        }
    }
}

TEST(SmcBoundsProperty, SignKeptAndValueFallsOutsideMonotoneRegion)
{
    std::mt19937 gen(13u);
    for (const Gains &g : random_gains(13u, 3000)) {
        const smc_bounds_t b = bounds_of(g);
        std::uniform_real_distribution<double> e_rand(-g.dd, g.dd);
        for (double s : outside(b.mdr)) {
            for (double e : {-static_cast<double>(g.dd), static_cast<double>(g.dd), e_rand(gen)}) {
                ASSERT_TRUE(keeps_sign_and_falls(g, s, e))
                    << describe(g) << " MDR " << b.mdr << " s " << s << " e " << e;
            }
        }
    }
}

enum class Dist { Plus, Minus, Alternating, Adversarial, Random };

// Disturbance term d - d* for step k in the given mode (adversarial: the sign that makes
// |s[k+1]| largest).
double disturbance(const Gains &g, Dist mode, int k, double s, std::mt19937 &gen)
{
    const double dd = g.dd;
    switch (mode) {
    case Dist::Plus:
        return dd;
    case Dist::Minus:
        return -dd;
    case Dist::Alternating:
        return (k % 2 == 0) ? dd : -dd;
    case Dist::Adversarial:
        return (std::fabs(next_s(g, s, dd)) >= std::fabs(next_s(g, s, -dd))) ? dd : -dd;
    case Dist::Random:
        break;
    }
    return std::uniform_real_distribution<double>(-dd, dd)(gen);
}

TEST(SmcBoundsProperty, TrajectoriesUnderWorstCaseDisturbancesRespectAllThreeBounds)
{
    std::mt19937 gen(14u);
    int in_band_steps = 0;
    for (const Gains &g : random_gains(14u, 1000)) {
        const smc_bounds_t b = bounds_of(g);
        const double qsm = b.qsm * (1.0 + kSlack);
        const double al = b.al * (1.0 + kSlack);
        const double mdr = b.mdr * (1.0 + kSlack);
        for (Dist mode :
             {Dist::Plus, Dist::Minus, Dist::Alternating, Dist::Adversarial, Dist::Random}) {
            // Starts inside the band and far outside the monotone region.
            for (double s0 : {0.5 * b.qsm, -1.0 * b.qsm, 5.0 * b.mdr, -3.0 * b.mdr}) {
                double s = s0;
                for (int k = 0; k < 120; ++k) {
                    const double n = next_s(g, s, disturbance(g, mode, k, s, gen));
                    if (std::fabs(s) <= b.qsm) {
                        ++in_band_steps;
                        ASSERT_LE(std::fabs(n), qsm) << describe(g) << " k " << k << " s " << s;
                    }
                    if (std::fabs(s) > al) {
                        ASSERT_LT(std::fabs(n), std::fabs(s)) << describe(g) << " s " << s;
                    }
                    if (s > mdr) {
                        ASSERT_TRUE(0.0 < n && n < s) << describe(g) << " s " << s;
                    }
                    if (s < -mdr) {
                        ASSERT_TRUE(s < n && n < 0.0) << describe(g) << " s " << s;
                    }
                    s = n;
                }
            }
        }
    }
    EXPECT_GT(in_band_steps, 100000); // the band check was exercised, not skipped
}

// Each bound is the smallest with its property: the paper's formulas are exact thresholds
// (for QSM: the smallest symmetric invariant band), not merely safe ones.
TEST(SmcBoundsProperty, EveryBoundShrunkByATenthPercentFailsItsDefinition)
{
    for (const Gains &g : random_gains(15u, 2000)) {
        const smc_bounds_t b = bounds_of(g);
        EXPECT_GT(band_excess(g, b.qsm * (1.0 - kShrink)), 0.0)
            << describe(g) << " regime " << b.qsm_regime;
        const double s_al = b.al * (1.0 - kShrink);
        EXPECT_FALSE(falls_strictly(g, s_al, g.dd) && falls_strictly(g, s_al, -g.dd))
            << describe(g) << " AL " << b.al;
        const double s_mdr = b.mdr * (1.0 - kShrink);
        EXPECT_FALSE(keeps_sign_and_falls(g, s_mdr, g.dd) && keeps_sign_and_falls(g, s_mdr, -g.dd))
            << describe(g) << " MDR " << b.mdr;
    }
}

// The derivations of (5) and (8) end with Delta_AL = max(U, L) and Delta_MDR = max(U, O); the
// eps thresholds of (5) and (8) must pick that larger root (up to float ties, kSlack).
TEST(SmcBoundsProperty, BranchChoiceOfEq5AndEq8IsTheLargerRoot)
{
    for (const Gains &g : random_gains(16u, 20000)) {
        const smc_bounds_t b = bounds_of(g);
        EXPECT_GE(b.al, std::max(b.u, b.l) * (1.0 - kSlack)) << describe(g);
        EXPECT_GE(b.mdr, std::max(b.u, b.o) * (1.0 - kSlack)) << describe(g);
    }
}

// delta = 0 (Gao's exponential law): the closed forms hold and are tight too.
TEST(SmcBoundsProperty, ExponentialLawBoundsHoldAndAreTight)
{
    for (Gains g : random_gains(17u, 2000)) {
        g.delta = 0.0f;
        const smc_bounds_t b = bounds_of(g);
        EXPECT_LE(band_excess(g, b.qsm), kSlack * b.qsm) << describe(g);
        EXPECT_GT(band_excess(g, b.qsm * (1.0 - kShrink)), 0.0) << describe(g);
        for (double s : outside(b.al)) {
            ASSERT_TRUE(falls_strictly(g, s, g.dd) && falls_strictly(g, s, -g.dd)) << describe(g);
        }
        for (double s : outside(b.mdr)) {
            ASSERT_TRUE(keeps_sign_and_falls(g, s, g.dd) && keeps_sign_and_falls(g, s, -g.dd))
                << describe(g);
        }
    }
}

} // namespace
