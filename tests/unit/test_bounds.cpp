// SPDX-License-Identifier: MIT
// smc_bounds: the bounds (5), (8), (11) of section 3 against the paper's table, every branch
// against the paper's formulas written out literally (in double), the stated minima, the
// delta = 0 forms, refusals, and the eps tuning helper against a brute-force scan.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "unit_util.hpp"

#include "servo/smc_bounds.h"

namespace
{

// The paper's expressions exactly as printed (NOTES.md), in double: the textbook quadratic
// root, not the firmware's cancellation-free form, so the two are independent evaluations.
namespace paper
{
double u(double rho, double eps, double delta, double dd)
{
    const double b = rho * delta + eps - dd;
    return (-b + std::sqrt(b * b + 4.0 * rho * dd * delta)) / (2.0 * rho);
}
double l(double rho, double eps, double delta, double dd)
{
    const double b = (2.0 - rho) * delta - eps - dd;
    return (-b + std::sqrt(b * b + 4.0 * (2.0 - rho) * dd * delta)) / (2.0 * (2.0 - rho));
}
double o(double rho, double eps, double delta, double dd)
{
    const double b = eps + dd - (1.0 - rho) * delta;
    return (b + std::sqrt(b * b + 4.0 * (1.0 - rho) * dd * delta)) / (2.0 * (1.0 - rho));
}
double dip(double rho, double eps, double delta, double dd)
{
    const double r = std::sqrt((1.0 - rho) * delta) - std::sqrt(eps);
    return r * r + dd;
}
double s_min(double rho, double eps, double delta)
{
    return std::sqrt(eps * delta / (1.0 - rho)) - delta;
}
} // namespace paper

// Firmware (float) against the paper formula (double), for parameters where the formulas are
// well conditioned (all terms of size 0.01..1): a handful of float operations, each off by at
// most 2^-24 relative, then one square root; 1e-5 relative is about 170 float ulps of margin.
constexpr double kRelFormula = 1e-5;

smc_bounds_t compute_ok(float rho, float eps, float delta, float dd)
{
    const reaching_law_t law = {rho, eps, delta};
    smc_bounds_t b = unit::sentinel<smc_bounds_t>();
    EXPECT_EQ(smc_bounds_compute(&law, dd, &b), SERVO_OK);
    return b;
}

void expect_rel(double got, double want, double rel)
{
    EXPECT_NEAR(got, want, rel * std::fabs(want) + 1e-12) << "want " << want;
}

struct PaperCase {
    int id;
    float eps, delta;
    double al, qsm, mdr;
};

// Section 5.1, rho = 0.4 and Delta = 0.2 throughout; the paper prints four digits and rounds
// the last one, so the comparison is to 1e-4.
const PaperCase kPaperCases[] = {
    {1, 0.05f, 0.1f, 0.4, 0.4, 0.4},          {2, 0.10f, 0.1f, 0.3109, 0.3109, 0.4708},
    {3, 0.18f, 0.1f, 0.2, 0.2322, 0.5899},    {4, 0.20f, 0.1f, 0.2096, 0.2409, 0.6204},
    {5, 0.85f, 0.5f, 0.3401, 0.3401, 1.3715},
};

TEST(SmcBounds, PaperTableFiveCasesMatchTo1e4)
{
    for (const PaperCase &c : kPaperCases) {
        SCOPED_TRACE(testing::Message() << "case " << c.id);
        const smc_bounds_t b = compute_ok(0.4f, c.eps, c.delta, 0.2f);
        EXPECT_TRUE(b.has_ulo);
        EXPECT_NEAR(b.al, c.al, 1e-4);
        EXPECT_NEAR(b.qsm, c.qsm, 1e-4);
        EXPECT_NEAR(b.mdr, c.mdr, 1e-4);
    }
}

// Cases 1 and 3 sit exactly on a branch boundary of the paper (case 1: eps = (1-2rho)(2Delta +
// delta)/2 where U = O; case 3: eps = (1-rho)(delta+Delta) where U = L = Delta). There both
// expressions are equal, and which side float rounding of the threshold puts eps on is not a
// property of the law, so at those ties either branch is accepted; the values are checked above.
TEST(SmcBounds, PaperTableCasesReportThePaperBranches)
{
    const smc_bounds_t c1 = compute_ok(0.4f, 0.05f, 0.1f, 0.2f);
    EXPECT_EQ(c1.al_src, SMC_BOUND_U);
    EXPECT_TRUE(c1.mdr_src == SMC_BOUND_U || c1.mdr_src == SMC_BOUND_0);
    EXPECT_EQ(c1.qsm_regime, SMC_QSM_R1_U);
    EXPECT_EQ(c1.qsm_src, SMC_BOUND_U);

    const smc_bounds_t c2 = compute_ok(0.4f, 0.10f, 0.1f, 0.2f);
    EXPECT_EQ(c2.al_src, SMC_BOUND_U);
    EXPECT_EQ(c2.mdr_src, SMC_BOUND_0);
    EXPECT_EQ(c2.qsm_regime, SMC_QSM_R2_MAX);
    EXPECT_EQ(c2.qsm_src, SMC_BOUND_U);

    const smc_bounds_t c3 = compute_ok(0.4f, 0.18f, 0.1f, 0.2f);
    EXPECT_TRUE(c3.al_src == SMC_BOUND_U || c3.al_src == SMC_BOUND_L);
    EXPECT_EQ(c3.mdr_src, SMC_BOUND_0);
    EXPECT_TRUE(c3.qsm_regime == SMC_QSM_R2_MAX || c3.qsm_regime == SMC_QSM_R3_DIP);
    EXPECT_EQ(c3.qsm_src, SMC_BOUND_DIP); // regime 2 and 3 both give D_dip here

    const smc_bounds_t c4 = compute_ok(0.4f, 0.20f, 0.1f, 0.2f);
    EXPECT_EQ(c4.al_src, SMC_BOUND_L);
    EXPECT_EQ(c4.mdr_src, SMC_BOUND_0);
    EXPECT_EQ(c4.qsm_regime, SMC_QSM_R3_DIP);
    EXPECT_EQ(c4.qsm_src, SMC_BOUND_DIP);

    const smc_bounds_t c5 = compute_ok(0.4f, 0.85f, 0.5f, 0.2f);
    EXPECT_EQ(c5.al_src, SMC_BOUND_L);
    EXPECT_EQ(c5.mdr_src, SMC_BOUND_0);
    EXPECT_EQ(c5.qsm_regime, SMC_QSM_R4_L);
    EXPECT_EQ(c5.qsm_src, SMC_BOUND_L);
}

TEST(SmcBounds, UloMatchThePaperFormulas)
{
    const double rho = 0.3, eps = 0.07, delta = 0.15, dd = 0.25;
    const smc_bounds_t b = compute_ok(0.3f, 0.07f, 0.15f, 0.25f);
    // The float inputs differ from the decimal ones by 2^-24 relative: inside kRelFormula.
    expect_rel(b.u, paper::u(rho, eps, delta, dd), kRelFormula);
    expect_rel(b.l, paper::l(rho, eps, delta, dd), kRelFormula);
    expect_rel(b.o, paper::o(rho, eps, delta, dd), kRelFormula);
}

// (5): eps below (1-rho)(delta+Delta) gives Delta_U, at or above it Delta_L.
TEST(SmcBounds, AbsoluteLayerBranchFollowsEq5)
{
    const double rho = 0.3, delta = 0.2, dd = 0.1;
    const double eps_al = (1.0 - rho) * (delta + dd); // 0.21
    const float below = static_cast<float>(0.5 * eps_al);
    const float above = static_cast<float>(2.0 * eps_al);
    const smc_bounds_t bu = compute_ok(0.3f, below, 0.2f, 0.1f);
    EXPECT_EQ(bu.al_src, SMC_BOUND_U);
    expect_rel(bu.al, paper::u(rho, below, delta, dd), kRelFormula);
    const smc_bounds_t bl = compute_ok(0.3f, above, 0.2f, 0.1f);
    EXPECT_EQ(bl.al_src, SMC_BOUND_L);
    expect_rel(bl.al, paper::l(rho, above, delta, dd), kRelFormula);
}

// (8): eps below (1-2rho)(2Delta+delta)/2 gives Delta_U, at or above it Delta_0.
TEST(SmcBounds, MonotoneRegionBranchFollowsEq8)
{
    const double rho = 0.2, delta = 0.1, dd = 0.2;
    const double eps_mdr = (1.0 - 2.0 * rho) * (2.0 * dd + delta) / 2.0; // 0.15
    const float below = static_cast<float>(0.3 * eps_mdr);
    const float above = static_cast<float>(1.7 * eps_mdr);
    const smc_bounds_t bu = compute_ok(0.2f, below, 0.1f, 0.2f);
    EXPECT_EQ(bu.mdr_src, SMC_BOUND_U);
    expect_rel(bu.mdr, paper::u(rho, below, delta, dd), kRelFormula);
    const smc_bounds_t bo = compute_ok(0.2f, above, 0.1f, 0.2f);
    EXPECT_EQ(bo.mdr_src, SMC_BOUND_0);
    expect_rel(bo.mdr, paper::o(rho, above, delta, dd), kRelFormula);
}

// For rho >= 1/2 the threshold of (8) is <= 0: Delta_MDR = Delta_0 for every eps >= 0.
TEST(SmcBounds, MonotoneRegionIsDelta0WhenRhoAtLeastHalf)
{
    for (float eps : {0.0f, 0.01f, 0.3f}) {
        const smc_bounds_t b = compute_ok(0.7f, eps, 0.1f, 0.2f);
        EXPECT_EQ(b.mdr_src, SMC_BOUND_0) << "eps " << eps;
        expect_rel(b.mdr, paper::o(0.7, eps, 0.1, 0.2), kRelFormula);
    }
}

// Regime 1 of (11): 0 <= eps < (1-rho) delta -> Delta_U. eps = 0 is included.
TEST(SmcBounds, QsmRegime1IsDeltaUBelowOneMinusRhoDelta)
{
    const double rho = 0.5, delta = 0.4, dd = 0.3; // (1-rho) delta = 0.2
    for (float eps : {0.0f, 0.1f, 0.19f}) {
        SCOPED_TRACE(testing::Message() << "eps " << eps);
        const smc_bounds_t b = compute_ok(0.5f, eps, 0.4f, 0.3f);
        EXPECT_EQ(b.qsm_regime, SMC_QSM_R1_U);
        EXPECT_EQ(b.qsm_src, SMC_BOUND_U);
        expect_rel(b.qsm, paper::u(rho, eps, delta, dd), kRelFormula);
    }
}

// Regime 2: (1-rho) delta <= eps <= (1-rho)(delta+Delta) -> max(D_dip, Delta_U); at the
// lower end D_dip = Delta < Delta_U, at the upper end Delta_U = Delta < D_dip.
TEST(SmcBounds, QsmRegime2IsMaxOfDipAndDeltaU)
{
    const double rho = 0.4, delta = 0.1, dd = 0.2; // regime 2 is eps in [0.06, 0.18]
    const smc_bounds_t bu = compute_ok(0.4f, 0.07f, 0.1f, 0.2f);
    EXPECT_EQ(bu.qsm_regime, SMC_QSM_R2_MAX);
    EXPECT_EQ(bu.qsm_src, SMC_BOUND_U);
    ASSERT_GT(paper::u(rho, 0.07, delta, dd), paper::dip(rho, 0.07, delta, dd));
    expect_rel(bu.qsm, paper::u(rho, 0.07f, delta, dd), kRelFormula);

    const smc_bounds_t bd = compute_ok(0.4f, 0.17f, 0.1f, 0.2f);
    EXPECT_EQ(bd.qsm_regime, SMC_QSM_R2_MAX);
    EXPECT_EQ(bd.qsm_src, SMC_BOUND_DIP);
    ASSERT_GT(paper::dip(rho, 0.17, delta, dd), paper::u(rho, 0.17, delta, dd));
    expect_rel(bd.qsm, paper::dip(rho, 0.17f, delta, dd), kRelFormula);
}

// The boundary of (11): eps == (1-rho)(delta+Delta) belongs to regime 2 ("eps <= ..."), one float
// step above it to regime 3 or 4. rho = 0.5, delta = Delta = 0.25 make the product exact in
// float (0.5 * 0.5 = 0.25), so the comparison sees the equality itself.
TEST(SmcBounds, QsmRegimeAtTheThresholdIsRegime2AndAboveItIsNot)
{
    const float rho = 0.5f, delta = 0.25f, dd = 0.25f;
    const float eps_al = (1.0f - rho) * (delta + dd);
    ASSERT_EQ(eps_al, 0.25f);
    EXPECT_EQ(compute_ok(rho, eps_al, delta, dd).qsm_regime, SMC_QSM_R2_MAX);
    const smc_bounds_t above = compute_ok(rho, std::nextafter(eps_al, 1.0f), delta, dd);
    EXPECT_TRUE(above.qsm_regime == SMC_QSM_R3_DIP || above.qsm_regime == SMC_QSM_R4_L);
    EXPECT_EQ(compute_ok(rho, std::nextafter(eps_al, 0.0f), delta, dd).qsm_regime, SMC_QSM_R2_MAX);
}

// Regime 3: eps > (1-rho)(delta+Delta) and s_min <= Delta_L -> D_dip.
TEST(SmcBounds, QsmRegime3IsDipWhenMinimumInsideLayer)
{
    const double rho = 0.4, delta = 0.1, dd = 0.2;
    const float eps = 0.5f; // > 0.18
    ASSERT_LE(paper::s_min(rho, eps, delta), paper::l(rho, eps, delta, dd));
    const smc_bounds_t b = compute_ok(0.4f, eps, 0.1f, 0.2f);
    EXPECT_EQ(b.qsm_regime, SMC_QSM_R3_DIP);
    EXPECT_EQ(b.qsm_src, SMC_BOUND_DIP);
    expect_rel(b.qsm, paper::dip(rho, eps, delta, dd), kRelFormula);
}

// Regime 4: eps > (1-rho)(delta+Delta) and s_min > Delta_L -> Delta_L. It needs a wide
// boundary layer against a small Delta: with delta = 1, Delta = 0.05, rho = 0.4 the threshold is
// 0.63 and at eps = 1, s_min = sqrt(1/0.6) - 1 = 0.29 against Delta_L = 0.075.
TEST(SmcBounds, QsmRegime4IsDeltaLWhenMinimumBeyondLayer)
{
    const double rho = 0.4, delta = 1.0, dd = 0.05;
    const float eps = 1.0f;
    ASSERT_GT(eps, (1.0 - rho) * (delta + dd));
    ASSERT_GT(paper::s_min(rho, eps, delta), paper::l(rho, eps, delta, dd));
    const smc_bounds_t b = compute_ok(0.4f, eps, 1.0f, 0.05f);
    EXPECT_EQ(b.qsm_regime, SMC_QSM_R4_L);
    EXPECT_EQ(b.qsm_src, SMC_BOUND_L);
    expect_rel(b.qsm, paper::l(rho, eps, delta, dd), kRelFormula);
}

// delta = 0: Gao's exponential law; U, L, O do not apply and the closed forms of section 3 do.
TEST(SmcBounds, ExponentialLawUsesClosedForms)
{
    struct Row {
        float rho, eps, dd;
    };
    // Rows chosen so that each max() is won by each of its arguments at least once.
    const Row rows[] = {{0.4f, 0.1f, 0.2f}, {0.4f, 0.02f, 0.2f}, {0.8f, 0.3f, 0.1f}};
    for (const Row &r : rows) {
        SCOPED_TRACE(testing::Message() << "rho " << r.rho << " eps " << r.eps);
        const smc_bounds_t b = compute_ok(r.rho, r.eps, 0.0f, r.dd);
        const double rho = r.rho, eps = r.eps, dd = r.dd;
        EXPECT_FALSE(b.has_ulo);
        EXPECT_EQ(b.qsm_regime, SMC_QSM_EXP);
        EXPECT_EQ(b.al_src, SMC_BOUND_EXP);
        EXPECT_EQ(b.mdr_src, SMC_BOUND_EXP);
        EXPECT_EQ(b.qsm_src, SMC_BOUND_EXP);
        expect_rel(b.al, std::fmax((dd - eps) / rho, (dd + eps) / (2.0 - rho)), kRelFormula);
        expect_rel(b.mdr, std::fmax((dd - eps) / rho, (dd + eps) / (1.0 - rho)), kRelFormula);
        expect_rel(b.qsm, std::fmax((dd - eps) / rho, eps + dd), kRelFormula);
    }
    // Hand values for rho = 0.4, eps = 0.1, Delta = 0.2: AL = max(0.25, 0.1875),
    // MDR = max(0.25, 0.5), QSM = max(0.25, 0.3).
    const smc_bounds_t b = compute_ok(0.4f, 0.1f, 0.0f, 0.2f);
    EXPECT_NEAR(b.al, 0.25, 1e-6);
    EXPECT_NEAR(b.mdr, 0.5, 1e-6);
    EXPECT_NEAR(b.qsm, 0.3, 1e-6);
}

// Section 3.1: at eps = (1-rho)(delta+Delta), Delta_U = Delta_L = Delta, the smallest Delta_AL.
TEST(SmcBounds, AbsoluteLayerSmallestIsDeltaAtEpsStar)
{
    const float rho = 0.4f, delta = 0.1f, dd = 0.2f;
    const float eps_star = (1.0f - rho) * (delta + dd);
    const smc_bounds_t b = compute_ok(rho, eps_star, delta, dd);
    // U and L are roots whose quadratics both vanish at s = Delta; float rounding of eps_star
    // moves them by |dU/deps| * ulp(eps) ~ 1e-8: 1e-6 absolute is ample.
    EXPECT_NEAR(b.u, dd, 1e-6);
    EXPECT_NEAR(b.l, dd, 1e-6);
    EXPECT_NEAR(b.al, dd, 1e-6);
    for (int i = 0; i <= 400; ++i) {
        const float eps = 0.5f * static_cast<float>(i) / 400.0f;
        EXPECT_GE(compute_ok(rho, eps, delta, dd).al, dd - 1e-6) << "eps " << eps;
    }
}

// Section 3.2: for rho < 1/2, at eps = (1-2rho)(2Delta+delta)/2, U = O = 2 Delta, the
// smallest Delta_MDR.
TEST(SmcBounds, MonotoneRegionSmallestIsTwoDeltaAtEpsStar)
{
    const float rho = 0.2f, delta = 0.1f, dd = 0.2f;
    const float eps_star = 0.5f * (1.0f - 2.0f * rho) * (2.0f * dd + delta);
    const smc_bounds_t b = compute_ok(rho, eps_star, delta, dd);
    EXPECT_NEAR(b.u, 2.0 * dd, 1e-6);
    EXPECT_NEAR(b.o, 2.0 * dd, 1e-6);
    EXPECT_NEAR(b.mdr, 2.0 * dd, 1e-6);
    for (int i = 0; i <= 400; ++i) {
        const float eps = 0.5f * static_cast<float>(i) / 400.0f;
        EXPECT_GE(compute_ok(rho, eps, delta, dd).mdr, 2.0 * dd - 1e-6) << "eps " << eps;
    }
}

struct Refusal {
    const char *what;
    float rho, eps, delta, dd;
    servo_err_t err;
};

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

const Refusal kRefusals[] = {
    {"rho = 0", 0.0f, 0.1f, 0.1f, 0.2f, SERVO_E_RHO_RANGE},
    {"rho < 0", -0.2f, 0.1f, 0.1f, 0.2f, SERVO_E_RHO_RANGE},
    {"rho = 1", 1.0f, 0.1f, 0.1f, 0.2f, SERVO_E_RHO_RANGE},
    {"rho > 1", 1.5f, 0.1f, 0.1f, 0.2f, SERVO_E_RHO_RANGE},
    {"eps < 0", 0.4f, -0.01f, 0.1f, 0.2f, SERVO_E_EPS_RANGE},
    {"delta < 0", 0.4f, 0.1f, -0.01f, 0.2f, SERVO_E_DELTA_RANGE},
    {"Delta < 0", 0.4f, 0.1f, 0.1f, -0.01f, SERVO_E_BIG_DELTA_RANGE},
    {"rho NaN", kNan, 0.1f, 0.1f, 0.2f, SERVO_E_NOT_FINITE},
    {"eps NaN", 0.4f, kNan, 0.1f, 0.2f, SERVO_E_NOT_FINITE},
    {"delta NaN", 0.4f, 0.1f, kNan, 0.2f, SERVO_E_NOT_FINITE},
    {"Delta NaN", 0.4f, 0.1f, 0.1f, kNan, SERVO_E_NOT_FINITE},
    {"rho Inf", kInf, 0.1f, 0.1f, 0.2f, SERVO_E_NOT_FINITE},
    {"eps Inf", 0.4f, kInf, 0.1f, 0.2f, SERVO_E_NOT_FINITE},
    {"delta -Inf", 0.4f, 0.1f, -kInf, 0.2f, SERVO_E_NOT_FINITE},
    {"Delta Inf", 0.4f, 0.1f, 0.1f, kInf, SERVO_E_NOT_FINITE},
};

TEST(SmcBounds, RefusesInvalidParametersAndLeavesOutputUntouched)
{
    for (const Refusal &r : kRefusals) {
        SCOPED_TRACE(r.what);
        const reaching_law_t law = {r.rho, r.eps, r.delta};
        smc_bounds_t out = unit::sentinel<smc_bounds_t>();
        EXPECT_EQ(smc_bounds_compute(&law, r.dd, &out), r.err);
        EXPECT_TRUE(unit::same_bytes(out, unit::sentinel<smc_bounds_t>()));
    }
    const reaching_law_t ok = {0.4f, 0.1f, 0.1f};
    smc_bounds_t out = unit::sentinel<smc_bounds_t>();
    EXPECT_EQ(smc_bounds_compute(nullptr, 0.2f, &out), SERVO_E_NULL);
    EXPECT_TRUE(unit::same_bytes(out, unit::sentinel<smc_bounds_t>()));
    EXPECT_EQ(smc_bounds_compute(&ok, 0.2f, nullptr), SERVO_E_NULL);
}

// Smallest Delta_QSM over eps_i = i/(n-1) * eps_max, i = 0..n-1 (brute force).
struct ScanMin {
    double qsm;
    double eps;
};
ScanMin scan_qsm(float rho, float delta, float dd, float eps_max, int n)
{
    ScanMin best = {std::numeric_limits<double>::infinity(), 0.0};
    for (int i = 0; i < n; ++i) {
        const float eps = eps_max * static_cast<float>(i) / static_cast<float>(n - 1);
        const smc_bounds_t b = compute_ok(rho, eps, delta, dd);
        if (b.qsm < best.qsm) {
            best = {b.qsm, eps};
        }
    }
    return best;
}

// The scan and the tuned value are both float evaluations of the same V-shaped minimum; a few
// ulps (1e-6 relative, ~16 ulps) separate an exact crossing from its float image.
constexpr double kRelTune = 1e-6;

TEST(SmcBoundsTune, PaperGainsEpsBeatsBruteForceScanInRegime2)
{
    smc_tune_t t = unit::sentinel<smc_tune_t>();
    ASSERT_EQ(smc_bounds_tune_eps(0.4f, 0.1f, 0.2f, &t), SERVO_OK);
    const ScanMin scan = scan_qsm(0.4f, 0.1f, 0.2f, 1.0f, 20000);
    EXPECT_LE(t.qsm, scan.qsm * (1.0 + kRelTune));
    // The scan step is 5e-5; the V-shaped minimum sits within one step of the tuned eps.
    EXPECT_NEAR(t.eps, scan.eps, 1e-4);
    EXPECT_EQ(t.regime, SMC_QSM_R2_MAX);
    EXPECT_NEAR(t.eps_al_min, 0.6 * 0.3, 1e-7);
    // The reported qsm is the bound at the reported eps.
    EXPECT_EQ(t.qsm, compute_ok(0.4f, t.eps, 0.1f, 0.2f).qsm);
    // Paper context: the tuned band is below the paper's best listed case (case 3, 0.2322).
    EXPECT_LT(t.qsm, 0.2322);
}

TEST(SmcBoundsTune, OtherGainsEpsBeatsBruteForceScan)
{
    const float rows[][3] = {{0.1f, 0.05f, 0.5f}, {0.8f, 0.3f, 0.05f}, {0.5f, 1.0f, 1.0f}};
    for (const auto &r : rows) {
        SCOPED_TRACE(testing::Message() << "rho " << r[0] << " delta " << r[1] << " D " << r[2]);
        smc_tune_t t = unit::sentinel<smc_tune_t>();
        ASSERT_EQ(smc_bounds_tune_eps(r[0], r[1], r[2], &t), SERVO_OK);
        const ScanMin scan = scan_qsm(r[0], r[1], r[2], 4.0f, 20000);
        EXPECT_LE(t.qsm, scan.qsm * (1.0 + kRelTune));
        EXPECT_EQ(t.regime, SMC_QSM_R2_MAX);
    }
}

// delta = 0: QSM = max((Delta-eps)/rho, eps+Delta) is smallest where the two meet:
// eps = Delta (1-rho)/(1+rho), QSM = 2 Delta/(1+rho).
TEST(SmcBoundsTune, ExponentialLawClosedFormMatchesScan)
{
    const float rho = 0.4f, dd = 0.2f;
    smc_tune_t t = unit::sentinel<smc_tune_t>();
    ASSERT_EQ(smc_bounds_tune_eps(rho, 0.0f, dd, &t), SERVO_OK);
    EXPECT_NEAR(t.eps, 0.2 * 0.6 / 1.4, 1e-7);
    EXPECT_NEAR(t.qsm, 0.4 / 1.4, 1e-7);
    EXPECT_EQ(t.regime, SMC_QSM_EXP);
    const ScanMin scan = scan_qsm(rho, 0.0f, dd, 1.0f, 20000);
    EXPECT_LE(t.qsm, scan.qsm * (1.0 + kRelTune));
    EXPECT_NEAR(t.eps, scan.eps, 1e-4);
}

TEST(SmcBoundsTune, RefusesInvalidParametersAndLeavesOutputUntouched)
{
    struct Row {
        const char *what;
        float rho, delta, dd;
        servo_err_t err;
    };
    const Row rows[] = {
        {"rho = 0", 0.0f, 0.1f, 0.2f, SERVO_E_RHO_RANGE},
        {"rho = 1", 1.0f, 0.1f, 0.2f, SERVO_E_RHO_RANGE},
        {"delta < 0", 0.4f, -0.1f, 0.2f, SERVO_E_DELTA_RANGE},
        {"Delta < 0", 0.4f, 0.1f, -0.2f, SERVO_E_BIG_DELTA_RANGE},
        {"rho NaN", kNan, 0.1f, 0.2f, SERVO_E_NOT_FINITE},
        {"delta Inf", 0.4f, kInf, 0.2f, SERVO_E_NOT_FINITE},
        {"Delta NaN", 0.4f, 0.1f, kNan, SERVO_E_NOT_FINITE},
    };
    for (const Row &r : rows) {
        SCOPED_TRACE(r.what);
        smc_tune_t t = unit::sentinel<smc_tune_t>();
        EXPECT_EQ(smc_bounds_tune_eps(r.rho, r.delta, r.dd, &t), r.err);
        EXPECT_TRUE(unit::same_bytes(t, unit::sentinel<smc_tune_t>()));
    }
    EXPECT_EQ(smc_bounds_tune_eps(0.4f, 0.1f, 0.2f, nullptr), SERVO_E_NULL);
}

TEST(SmcBounds, SourceNamesAreStable)
{
    EXPECT_STREQ(smc_bound_src_name(SMC_BOUND_U), "U");
    EXPECT_STREQ(smc_bound_src_name(SMC_BOUND_L), "L");
    EXPECT_STREQ(smc_bound_src_name(SMC_BOUND_0), "0");
    EXPECT_STREQ(smc_bound_src_name(SMC_BOUND_DIP), "dip");
    EXPECT_STREQ(smc_bound_src_name(SMC_BOUND_EXP), "exp");
}

} // namespace
