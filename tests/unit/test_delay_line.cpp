// SPDX-License-Identifier: MIT
// delay_line: the period-N ring of the repetitive law.
#include <gtest/gtest.h>

#include <algorithm>
#include <iterator>

#include <array>

#include "servo/delay_line.h"
#include "unit_util.hpp"

namespace
{

// A sample whose floats encode (push index, lane): what comes back says where it came from.
std::array<float, 4> sample(int push, int width)
{
    std::array<float, 4> v{};
    for (int i = 0; i < width; ++i) {
        v[static_cast<size_t>(i)] = static_cast<float>(100 * push + i);
    }
    return v;
}

void expect_sample(const float *p, int push, int width)
{
    ASSERT_NE(p, nullptr);
    for (int i = 0; i < width; ++i) {
        EXPECT_EQ(p[i], static_cast<float>(100 * push + i)) << "push " << push << " lane " << i;
    }
}

TEST(DelayLine, LengthOneHoldsOnlyTheLatestSample)
{
    float storage[2];
    delay_line_t dl;
    ASSERT_EQ(delay_line_init(&dl, storage, 2, 2, 1), SERVO_OK);
    EXPECT_EQ(delay_line_count(&dl), 0);
    EXPECT_EQ(delay_line_at(&dl, 1), nullptr);
    for (int k = 0; k < 5; ++k) {
        delay_line_push(&dl, sample(k, 2).data());
        EXPECT_EQ(delay_line_count(&dl), 1);
        expect_sample(delay_line_at(&dl, 1), k, 2);
        EXPECT_EQ(delay_line_at(&dl, 2), nullptr);
    }
}

// width * length == capacity is accepted and uses the storage to its last float, no further
// (the sanitized build would flag a write past the end of the array).
TEST(DelayLine, ShapeThatExactlyFillsStorageIsAccepted)
{
    float storage[12];
    delay_line_t dl;
    ASSERT_EQ(delay_line_init(&dl, storage, 12, 3, 4), SERVO_OK);
    for (int k = 0; k < 4; ++k) {
        delay_line_push(&dl, sample(k, 3).data());
    }
    EXPECT_EQ(delay_line_count(&dl), 4);
    for (int d = 1; d <= 4; ++d) {
        expect_sample(delay_line_at(&dl, d), 4 - d, 3);
    }
}

TEST(DelayLine, RefusesShapeLargerThanStorageAndLeavesRingUntouched)
{
    float storage[12];
    delay_line_t dl = unit::sentinel<delay_line_t>();
    EXPECT_EQ(delay_line_init(&dl, storage, 12, 3, 5), SERVO_E_CAPACITY);
    EXPECT_EQ(delay_line_init(&dl, storage, 12, 13, 1), SERVO_E_CAPACITY);
    // width * length overflows int32_t: still refused (checked by division).
    EXPECT_EQ(delay_line_init(&dl, storage, 12, 65536, 65536), SERVO_E_CAPACITY);
    EXPECT_TRUE(unit::same_bytes(dl, unit::sentinel<delay_line_t>()));
}

TEST(DelayLine, RefusesBadArgumentsAndLeavesRingUntouched)
{
    float storage[8];
    delay_line_t dl = unit::sentinel<delay_line_t>();
    EXPECT_EQ(delay_line_init(&dl, storage, 8, 0, 2), SERVO_E_RANGE);
    EXPECT_EQ(delay_line_init(&dl, storage, 8, 2, 0), SERVO_E_RANGE);
    EXPECT_EQ(delay_line_init(&dl, storage, 8, -1, 2), SERVO_E_RANGE);
    EXPECT_EQ(delay_line_init(&dl, storage, 0, 1, 1), SERVO_E_RANGE);
    EXPECT_EQ(delay_line_init(&dl, nullptr, 8, 2, 2), SERVO_E_NULL);
    EXPECT_TRUE(unit::same_bytes(dl, unit::sentinel<delay_line_t>()));
    EXPECT_EQ(delay_line_init(nullptr, storage, 8, 2, 2), SERVO_E_NULL);
}

// After more pushes than its length the ring keeps the newest `length` samples, in order.
TEST(DelayLine, WrapsAroundKeepingTheNewestSamples)
{
    float storage[10];
    delay_line_t dl;
    ASSERT_EQ(delay_line_init(&dl, storage, 10, 2, 5), SERVO_OK);
    for (int k = 0; k < 23; ++k) {
        delay_line_push(&dl, sample(k, 2).data());
        const int held = (k + 1 < 5) ? (k + 1) : 5;
        ASSERT_EQ(delay_line_count(&dl), held);
        for (int d = 1; d <= held; ++d) {
            expect_sample(delay_line_at(&dl, d), k + 1 - d, 2);
        }
    }
}

// delay_line_push2 is delay_line_put2 (store, head on) and the count's saturating increment:
// a put2 ring lays its samples where a push2 ring does and leaves the count to its caller.
TEST(DelayLine, Put2StoresLikePush2AndLeavesTheCount)
{
    float sa[10];
    float sb[10];
    delay_line_t a;
    delay_line_t b;
    ASSERT_EQ(delay_line_init(&a, sa, 10, 2, 5), SERVO_OK);
    ASSERT_EQ(delay_line_init(&b, sb, 10, 2, 5), SERVO_OK);
    for (int k = 0; k < 13; ++k) {
        const auto v = sample(k, 2);
        const int32_t kept = b.count;
        delay_line_push2(&a, v[0], v[1]);
        delay_line_put2(&b, v[0], v[1]);
        ASSERT_EQ(b.head, a.head) << k;
        ASSERT_EQ(delay_line_count(&b), kept) << k;
        ASSERT_EQ(delay_line_count(&a), std::min(k + 1, 5)) << k;
        b.count = a.count; // what the caller keeps
        for (int d = 1; d <= a.count; ++d) {
            expect_sample(delay_line_at(&a, d), k + 1 - d, 2);
            expect_sample(delay_line_at(&b, d), k + 1 - d, 2);
        }
    }
}

TEST(DelayLine, DelayZeroOrBeyondCountIsNull)
{
    float storage[6];
    delay_line_t dl;
    ASSERT_EQ(delay_line_init(&dl, storage, 6, 1, 6), SERVO_OK);
    delay_line_push(&dl, sample(0, 1).data());
    delay_line_push(&dl, sample(1, 1).data());
    EXPECT_EQ(delay_line_at(&dl, 0), nullptr);
    EXPECT_EQ(delay_line_at(&dl, -1), nullptr);
    EXPECT_NE(delay_line_at(&dl, 2), nullptr);
    EXPECT_EQ(delay_line_at(&dl, 3), nullptr); // beyond count, inside length
    EXPECT_EQ(delay_line_at(&dl, 7), nullptr); // beyond length
}

TEST(DelayLine, ResetForgetsEverySampleWithoutTouchingTheStorage)
{
    float storage[10];
    for (float &f : storage) {
        f = -7.0f;
    }
    delay_line_t dl;
    ASSERT_EQ(delay_line_init(&dl, storage, 10, 2, 4), SERVO_OK); // 8 of 10 floats in use
    for (int k = 0; k < 6; ++k) {
        delay_line_push(&dl, sample(k, 2).data());
    }
    float before[10];
    std::copy(std::begin(storage), std::end(storage), before);
    delay_line_reset(&dl);
    EXPECT_EQ(delay_line_count(&dl), 0);
    for (int d = 0; d <= 5; ++d) {
        EXPECT_EQ(delay_line_at(&dl, d), nullptr) << "no stale sample is readable at delay " << d;
    }
    for (int i = 0; i < 10; ++i) {
        EXPECT_EQ(storage[i], before[i]) << "O(1): nothing is written, " << i;
    }
    // And it works from scratch afterwards: only the new sample is visible.
    delay_line_push(&dl, sample(9, 2).data());
    EXPECT_EQ(delay_line_count(&dl), 1);
    expect_sample(delay_line_at(&dl, 1), 9, 2);
    EXPECT_EQ(delay_line_at(&dl, 2), nullptr);
}

} // namespace
