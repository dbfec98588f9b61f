// SPDX-License-Identifier: MIT
// The pmslm axis (host_sim/plant/src/plant_pmslm.c): amplifier, encoder and integration contracts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>

extern "C" {
#include "sim/plant_pmslm.h"
#include "sim/plants.h"
}

namespace {

struct Axis {
    plant_pmslm_t m;
    plant_t p;
    explicit Axis(const pmslm_params_t &prm) { EXPECT_EQ(0, plant_pmslm_init(&p, &m, &prm)); }
    double step(double u, double w = 0.0)
    {
        p.ops->step(p.self, u, w);
        return p.ops->position_mm(p.self);
    }
};

pmslm_params_t defaults()
{
    pmslm_params_t prm;
    pmslm_params_default(&prm);
    return prm;
}

TEST(PmslmPlant, DefaultConstantsAreAdmissibleAndOpenByName)
{
    const pmslm_params_t prm = defaults();
    EXPECT_STREQ("", pmslm_params_check(&prm));
    plant_t p;
    ASSERT_EQ(0, sim_plant_open("pmslm", &p));
    EXPECT_DOUBLE_EQ(0.01, p.ts_s);
    EXPECT_STREQ("pmslm", p.ops->name);
}

TEST(PmslmPlant, RefusesStaticFrictionBelowCoulombAndLatencyOfAWholeTick)
{
    pmslm_params_t prm = defaults();
    prm.static_n = prm.coulomb_n - 0.1;
    EXPECT_STRNE("", pmslm_params_check(&prm));
    prm = defaults();
    prm.latency_s = prm.ts_s;
    EXPECT_STRNE("", pmslm_params_check(&prm));
}

TEST(PmslmPlant, VelocityModeSettlesAtTheCommandScale)
{
    Axis a(defaults());
    double x0 = 0.0;
    for (int k = 0; k < 100; ++k) {
        x0 = a.step(1.0);
    }
    const double x1 = a.step(1.0);
    // 62.4 mm/s per volt: 0.624 mm per 10 ms tick; cogging ripples it by a few per cent.
    EXPECT_NEAR(0.624, x1 - x0, 0.03);
}

TEST(PmslmPlant, CommandIsClampedAtTenVolts)
{
    Axis a(defaults());
    Axis b(defaults());
    for (int k = 0; k < 20; ++k) {
        EXPECT_DOUBLE_EQ(a.step(10.0), b.step(1000.0));
    }
}

TEST(PmslmPlant, NoMotorForceWhileDisabled)
{
    Axis a(defaults());
    Axis b(defaults());
    a.p.ops->set_enable(a.p.self, false);
    b.p.ops->set_enable(b.p.self, false);
    for (int k = 0; k < 50; ++k) {
        // Only cogging and friction act: the command makes no difference.
        EXPECT_DOUBLE_EQ(a.step(0.0), b.step(5.0));
    }
}

TEST(PmslmPlant, CommandReachesTheAxisAfterTheLatencyNotBefore)
{
    pmslm_params_t prm = defaults();
    prm.cogging_n = 0.0;
    prm.coulomb_n = prm.static_n = 0.0;
    prm.latency_s = 0.005; // half a tick
    Axis a(prm);
    const double x1 = a.step(1.0); // 5 ms of 0 V, then 5 ms of 1 V
    prm.latency_s = 0.0;
    Axis b(prm);
    const double y1 = b.step(1.0);
    EXPECT_GT(x1, 0.0);
    EXPECT_LT(x1, 0.5 * y1);
}

TEST(PmslmPlant, EncoderReadsWholeFiveMicrometreCountsWithinHalfACount)
{
    Axis a(defaults());
    for (int k = 0; k < 30; ++k) {
        a.step(0.3);
        const double y = a.p.ops->measure_mm(a.p.self);
        const double counts = y / 0.005;
        EXPECT_NEAR(std::round(counts), counts, 1e-6);
        EXPECT_LE(std::fabs(y - a.p.ops->position_mm(a.p.self)), 0.0025 + 1e-12);
    }
}

TEST(PmslmPlant, EncoderNoiseAndGlitchesRepeatForTheSameSeed)
{
    pmslm_params_t prm = defaults();
    prm.enc_noise_counts = 1.0;
    prm.enc_glitch_prob = 0.05;
    Axis a(prm);
    Axis b(prm);
    int glitches = 0;
    for (int k = 0; k < 400; ++k) {
        a.step(0.2);
        b.step(0.2);
        const double ya = a.p.ops->measure_mm(a.p.self);
        EXPECT_DOUBLE_EQ(ya, b.p.ops->measure_mm(b.p.self));
        glitches += (std::fabs(ya - a.p.ops->position_mm(a.p.self)) > 0.05) ? 1 : 0;
    }
    EXPECT_GT(glitches, 5);   // about 20 expected at 5 % per read
    EXPECT_LT(glitches, 50);
}

TEST(PmslmPlant, FrictionIsOddContinuousAndCoulombAtSpeed)
{
    const pmslm_params_t prm = defaults();
    EXPECT_DOUBLE_EQ(0.0, pmslm_friction_n(&prm, 0.0));
    EXPECT_DOUBLE_EQ(-pmslm_friction_n(&prm, 1e-3), pmslm_friction_n(&prm, -1e-3));
    // At 0.1 m/s the Stribeck term has died: Coulomb + viscous.
    EXPECT_NEAR(prm.coulomb_n + prm.visc_n_s_per_m * 0.1, pmslm_friction_n(&prm, 0.1), 0.01);
    // Near v_reg the friction rises steeply but continuously: no switch, no chatter.
    EXPECT_LT(pmslm_friction_n(&prm, 1e-6), 0.01);
}

TEST(PmslmPlant, CoggingRepeatsWithTheSlotPitch)
{
    const pmslm_params_t prm = defaults();
    const double slot = 2.0 * prm.pole_pitch_m / 3.0;
    for (double x = 0.0; x < 0.05; x += 0.0037) {
        EXPECT_NEAR(pmslm_cogging_n(&prm, x), pmslm_cogging_n(&prm, x + slot), 1e-4);
    }
}

} // namespace

// --axis NAME=VALUE: one constant set by name, the whole set checked, nothing changed on refusal.
TEST(PmslmPlant, ConstantsSetByNameAreCheckedAndARefusalChangesNothing)
{
    pmslm_params_t p;
    pmslm_params_default(&p);
    char err[1400] = "";
    ASSERT_EQ(0, pmslm_params_set(&p, "cogging_n=0", err, sizeof err)) << err;
    EXPECT_EQ(0.0, p.cogging_n);
    ASSERT_EQ(0, pmslm_params_set(&p, "mode=1", err, sizeof err)) << err;
    EXPECT_EQ(PMSLM_AMP_CURRENT, p.mode);
    ASSERT_EQ(0, pmslm_params_set(&p, "seed=42", err, sizeof err)) << err;
    EXPECT_EQ(42u, p.seed);

    const pmslm_params_t before = p;
    const char *const bad[][2] = {
        {"cogging=1", "is not a constant of the pmslm axis"},
        {"mass_kg", "is not NAME=VALUE"},
        {"mass_kg=heavy", "is not a finite number"},
        {"mass_kg=nan", "is not a finite number"},
        {"mass_kg=-2", "must be positive"},
        {"static_n=1", "static friction below Coulomb friction"},
        {"substeps=2.5", "is not a whole number"},
        {"mode=7", "unknown amplifier mode"},
    };
    for (const auto &b : bad) {
        err[0] = '\0';
        EXPECT_EQ(-1, pmslm_params_set(&p, b[0], err, sizeof err)) << b[0];
        EXPECT_NE(std::string::npos, std::string(err).find(b[1])) << b[0] << ": " << err;
        EXPECT_EQ(0, std::memcmp(&before, &p, sizeof p)) << b[0] << " changed the set";
    }
}
