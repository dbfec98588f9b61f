// SPDX-License-Identifier: MIT
// The application's small modules on their own: move profile, tracking reference, band
// monitor, disturbance meter, parameter table, mailbox, NVM block.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

extern "C" {
#include "fake/hal_fake.h"
#include "servo/app/band_monitor.h"
#include "servo/app/dist_meter.h"
#include "servo/app/mailbox.h"
#include "servo/app/move_profile.h"
#include "servo/app/nvm_block.h"
#include "servo/app/params.h"
#include "servo/app/trk_ref.h"
}

namespace {

TEST(MoveProfile, StartsAtTheGivenStateAndLandsOnTheTargetWithoutOvershoot)
{
    move_profile_t mp;
    const move_profile_limits_t lim = {100.0f, 200.0f, 5, 0.01f};
    // Start moving at 50 mm/s away from a target behind: no jump, reverse, land exactly.
    EXPECT_EQ(move_profile_start(&mp, &lim, 10.0f, 50.0f), 10.0f);
    move_profile_set_target(&mp, 0.0f);
    float prev = 10.0f, v_prev = 50.0f, p_max = 10.0f, p_min = 10.0f;
    float v_first = 0.0f;
    for (int k = 0; k < 400; ++k) {
        const float p = move_profile_step(&mp);
        const float v = (p - prev) / 0.01f;
        if (k == 0) {
            v_first = v;
        }
        EXPECT_LE(std::fabs(v), 100.0f * 1.001f);
        EXPECT_LE(std::fabs(v - v_prev) / 0.01f, 200.0f * 1.05f) << k;
        p_max = std::fmax(p_max, p);
        p_min = std::fmin(p_min, p);
        prev = p;
        v_prev = v;
    }
    EXPECT_NEAR(v_first, 50.0f, 2.0f) << "entry velocity kept";
    EXPECT_TRUE(move_profile_done(&mp));
    EXPECT_EQ(prev, 0.0f);
    EXPECT_GE(p_min, -1e-6f) << "no overshoot past the target";
    EXPECT_GT(p_max, 10.0f) << "it braked forward before reversing";
}

// The output is the mean of the last ma_len inner positions: it is at rest only once all of them
// hold the landed position, i.e. ma_len - 1 ticks after the inner trapezoid lands.
TEST(MoveProfile, DoneOnlyOnceTheWholeAverageWindowHoldsTheTarget)
{
    move_profile_t mp;
    const int32_t m = 5;
    const move_profile_limits_t lim = {100.0f, 200.0f, m, 0.01f};
    move_profile_start(&mp, &lim, 0.0f, 0.0f);
    EXPECT_TRUE(move_profile_done(&mp)) << "started at rest";
    move_profile_set_target(&mp, 2.0f);
    EXPECT_FALSE(move_profile_done(&mp));
    int k = 0;
    for (; k < 500 && !(mp.v_raw_mm_s == 0.0f && mp.p_raw_mm == 2.0f); ++k) {
        (void)move_profile_step(&mp);
        EXPECT_FALSE(move_profile_done(&mp)) << k;
    }
    ASSERT_LT(k, 500) << "the inner trapezoid landed";
    for (int j = 1; j < m; ++j) {
        EXPECT_FALSE(move_profile_done(&mp)) << "window not yet settled, j=" << j;
        (void)move_profile_step(&mp);
    }
    EXPECT_TRUE(move_profile_done(&mp));
    EXPECT_EQ(mp.out_mm, 2.0f);
}

TEST(MoveProfile, StopDeceleratesAtTheLimitToRest)
{
    move_profile_t mp;
    const move_profile_limits_t lim = {100.0f, 200.0f, 1, 0.01f};
    move_profile_start(&mp, &lim, 0.0f, 100.0f);
    move_profile_stop(&mp);
    float prev = 0.0f;
    int k = 0;
    for (; k < 200 && !move_profile_done(&mp); ++k) {
        prev = move_profile_step(&mp);
    }
    EXPECT_EQ(k, 50); // 100 mm/s at 200 mm/s^2 = 0.5 s
    EXPECT_NEAR(prev, 100.0f * 100.0f / (2.0f * 200.0f), 1.0f);
}

// The profile that runs the approach (the drive's positioning profile; 8 KiB: static).
static move_profile_t g_approach;

// The approach and the path's limits are tested in test_trk_ref.cpp; here the outline.
TEST(TrkRef, EntersFromTheReferenceStateAndBecomesThePath)
{
    trk_ref_t t;
    const trk_path_t path = {0.0f, 20.0f, 400};
    const move_profile_limits_t lim = {100.0f, 200.0f, 5, 0.01f};
    EXPECT_EQ(trk_ref_enter(&t, &g_approach, &path, &lim, 35.0f, 50.0f), 35.0f);
    const float r1 = trk_ref_step(&t);
    EXPECT_NEAR(r1 - 35.0f, 0.5f, 0.01f) << "keeps the reference velocity (0.5 mm per tick)";
    for (int k = 0; k < 1000 && !trk_ref_on_path(&t); ++k) {
        trk_ref_step(&t);
    }
    ASSERT_TRUE(trk_ref_on_path(&t));
    EXPECT_NEAR(t.out_mm, 20.0f, 1e-5f) << "entered at the crest, the extreme nearer to the axis";
    for (int j = 1; j <= 400; ++j) {
        const float r = trk_ref_step(&t);
        EXPECT_NEAR(r, 20.0 * std::cos(2.0 * M_PI * j / 400.0), 2e-5) << j;
    }
}

TEST(BandMonitor, FlagsAfterMConsecutiveSamplesOutside)
{
    band_monitor_t bm;
    band_monitor_init(&bm, 3);
    EXPECT_FALSE(band_monitor_update(&bm, 0.3f, 0.2f));
    EXPECT_FALSE(band_monitor_update(&bm, 0.3f, 0.2f));
    EXPECT_FALSE(band_monitor_update(&bm, 0.1f, 0.2f)) << "inside: the count restarts";
    EXPECT_FALSE(band_monitor_update(&bm, 0.3f, 0.2f));
    EXPECT_FALSE(band_monitor_update(&bm, 0.3f, 0.2f));
    EXPECT_TRUE(band_monitor_update(&bm, 0.3f, 0.2f));
    EXPECT_TRUE(band_monitor_update(&bm, NAN, 0.2f)) << "NaN is never inside";
    EXPECT_EQ(bm.events, 1u);
}

TEST(DistMeter, ReportsHalfRangeAndMidpointPerWindowAndSkipsInvalidSamples)
{
    dist_meter_t dm;
    dist_meter_init(&dm, 4);
    EXPECT_EQ(dist_meter_update(&dm, 0.3f, 4), 0);
    EXPECT_EQ(dist_meter_update(&dm, 99.0f, 0), 0); // invalid: clamped command
    EXPECT_EQ(dist_meter_update(&dm, -0.1f, 4), 0);
    EXPECT_EQ(dist_meter_update(&dm, 0.1f, 4), 1);
    EXPECT_FLOAT_EQ(dm.delta_mm, 0.2f);
    EXPECT_FLOAT_EQ(dm.mid_mm, 0.1f);
    EXPECT_EQ(dm.result_valid, 3);
    EXPECT_EQ(dm.result_lag, 4);
}

TEST(Params, TableHasUniqueNamesUnitsAndAdmissibleDefaults)
{
    servo_params_t p;
    params_defaults(&p);
    EXPECT_EQ(params_check(&p), SERVO_OK);
    for (int32_t i = 0; i < params_count(); ++i) {
        const params_desc_t *d = params_desc(i);
        ASSERT_NE(d, nullptr);
        EXPECT_LE(d->min, d->def) << d->name;
        EXPECT_LE(d->def, d->max) << d->name;
        EXPECT_GT(std::strlen(d->unit), 0u) << d->name;
        for (int32_t j = 0; j < i; ++j) {
            EXPECT_STRNE(d->name, params_desc(j)->name);
        }
    }
    EXPECT_EQ(params_desc(params_count()), nullptr);
}

TEST(Params, RefusedSetLeavesTheSetUnchanged)
{
    servo_params_t p;
    params_defaults(&p);
    const servo_params_t before = p;
    params_value_t v{PARAMS_FLOAT, 1.0f, 0};
    EXPECT_EQ(params_set(&p, 2, &v), SERVO_E_RANGE); // rho = 1
    v.type = PARAMS_INT;
    EXPECT_EQ(params_set(&p, 2, &v), SERVO_E_TYPE);
    EXPECT_EQ(std::memcmp(&p, &before, sizeof p), 0);
}

TEST(Mailbox, DeliversInOrderAndRefusesWhenFull)
{
    hal_fake_reset();
    mailbox_t mb;
    mailbox_init(&mb);
    for (uint16_t i = 0; i < MAILBOX_DEPTH - 1; ++i) {
        const mailbox_msg_t m = {i, 0, 0.0f, SERVO_OK};
        EXPECT_TRUE(mailbox_post(&mb, &m));
    }
    const mailbox_msg_t extra = {99, 0, 0.0f, SERVO_OK};
    EXPECT_FALSE(mailbox_post(&mb, &extra));
    EXPECT_EQ(mailbox_count(&mb), MAILBOX_DEPTH - 1);
    for (uint16_t i = 0; i < MAILBOX_DEPTH - 1; ++i) {
        ASSERT_GT(mailbox_count(&mb), 0);
        mailbox_msg_t *m = mailbox_oldest(&mb);
        EXPECT_EQ(m->op, i);
        mailbox_answer(&mb, m, (i % 2u == 0u) ? SERVO_OK : SERVO_E_RANGE);
    }
    EXPECT_EQ(mailbox_count(&mb), 0);
    for (uint16_t i = 0; i < MAILBOX_DEPTH - 1; ++i) {
        mailbox_msg_t m;
        ASSERT_TRUE(mailbox_answer_take(&mb, &m));
        EXPECT_EQ(m.op, i);
        EXPECT_EQ(m.result, (i % 2u == 0u) ? SERVO_OK : SERVO_E_RANGE);
    }
    mailbox_msg_t m;
    EXPECT_FALSE(mailbox_answer_take(&mb, &m));
}

// Answered in place: a slot is free for a post only once its answer is read back, so the ring
// holds MAILBOX_DEPTH - 1 requests waiting or answered; mailbox_oldest shows the oldest waiting
// one, the same slot until it is answered, and answers come back in the order of the posts.
TEST(Mailbox, AnswersInPlaceAndFreesASlotOnlyWhenItsAnswerIsRead)
{
    hal_fake_reset();
    mailbox_t mb;
    mailbox_init(&mb);
    mailbox_msg_t out;
    EXPECT_EQ(mailbox_count(&mb), 0);
    EXPECT_FALSE(mailbox_answer_take(&mb, &out)) << "nothing answered";
    for (uint16_t i = 0; i < MAILBOX_DEPTH - 1; ++i) {
        const mailbox_msg_t m = {i, 7, 1.5f, SERVO_OK, 3};
        ASSERT_TRUE(mailbox_post(&mb, &m));
    }
    mailbox_msg_t *first = mailbox_oldest(&mb);
    EXPECT_EQ(first->op, 0);
    EXPECT_EQ(mailbox_oldest(&mb), first) << "the same request until it is answered";
    mailbox_answer(&mb, first, SERVO_E_STATE);
    const mailbox_msg_t more = {50, 0, 0.0f, SERVO_OK};
    EXPECT_FALSE(mailbox_post(&mb, &more)) << "answered, not read back: the slot is not free";
    EXPECT_EQ(mailbox_count(&mb), MAILBOX_DEPTH - 2) << "waiting requests";
    ASSERT_TRUE(mailbox_answer_take(&mb, &out));
    EXPECT_EQ(out.op, 0);
    EXPECT_EQ(out.arg, 7);
    EXPECT_EQ(out.value, 1.5f);
    EXPECT_EQ(out.arg2, 3);
    EXPECT_EQ(out.result, SERVO_E_STATE);
    EXPECT_FALSE(mailbox_answer_take(&mb, &out)) << "the next is not answered yet";
    EXPECT_TRUE(mailbox_post(&mb, &more)) << "read back: its slot is free";
    EXPECT_FALSE(mailbox_post(&mb, &more));
    // Around the ring: the wrapped post comes after the older ones.
    for (uint16_t i = 1; i < MAILBOX_DEPTH; ++i) {
        ASSERT_GT(mailbox_count(&mb), 0);
        mailbox_msg_t *m = mailbox_oldest(&mb);
        EXPECT_EQ(m->op, (i < MAILBOX_DEPTH - 1) ? i : 50);
        mailbox_answer(&mb, m, SERVO_OK);
        ASSERT_TRUE(mailbox_answer_take(&mb, &out));
        EXPECT_EQ(out.op, (i < MAILBOX_DEPTH - 1) ? i : 50);
    }
    EXPECT_EQ(mailbox_count(&mb), 0);
}

TEST(NvmBlock, CrcIsTheStandardCrc32)
{
    const uint16_t words[] = {0x3231, 0x3433, 0x3635, 0x3837, 0x0039}; // "123456789" + 0
    // CRC-32 of "123456789" is 0xCBF43926; over 9 bytes only, so compare a 4-word prefix form.
    const uint16_t w4[] = {0x3231, 0x3433, 0x3635, 0x3837};
    (void)words;
    EXPECT_EQ(nvm_block_crc32(w4, 4), 0x9AE0DAAFu); // CRC-32 of "12345678"
}

TEST(NvmBlock, SaveLoadRoundTripsAndEveryBitFlipIsDetected)
{
    hal_fake_reset();
    servo_params_t p, q;
    params_defaults(&p);
    p.eps_mm = 0.02f;
    p.node_id = 2;
    ASSERT_EQ(nvm_block_save(&p), SERVO_OK);
    servo_err_t why;
    ASSERT_EQ(nvm_block_load(&q, &why), NVM_BLOCK_LOADED);
    EXPECT_EQ(std::memcmp(&p, &q, sizeof p), 0);
    const int32_t words = 4 + 2 * params_count() + 2;
    for (int32_t w = 0; w < words; ++w) {
        hal_fake.nvm[w] ^= 0x0001u;
        EXPECT_EQ(nvm_block_load(&q, &why), NVM_BLOCK_BAD) << "word " << w;
        hal_fake.nvm[w] ^= 0x0001u;
    }
    hal_fake.nvm_fail = true;
    EXPECT_EQ(nvm_block_save(&p), SERVO_E_NVM);
}

} // namespace
