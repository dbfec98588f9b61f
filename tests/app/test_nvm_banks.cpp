// SPDX-License-Identifier: MIT
// The parameter block's two NVM banks: a power cut at every word of a SAVE keeps the previous
// block, saves alternate banks and the newest valid one wins (sequence numbers, with the wrap),
// one corrupt bank falls back to the other, both corrupt is BAD, erased is BLANK; and the drive
// boots from the surviving block after a cut SAVE, without a fault.
// (Suite name in lower case so that `ctest -R nvm` selects it.)
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "app_test_util.h"

extern "C" {
#include "fake/hal_fake.h"
#include "servo/app/nvm_block.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"
}

using namespace apptest;

namespace {

constexpr int32_t kHeader = 4;                        // magic, version, count, sequence
constexpr int32_t kBank[2] = {0, NVM_BLOCK_BANK1_OFFSET}; // word offset of each bank

int32_t block_words() { return kHeader + 2 * params_count() + 2; }

servo_params_t with_eps(float eps_mm)
{
    servo_params_t p;
    params_defaults(&p);
    p.eps_mm = eps_mm;
    return p;
}

const servo_params_t kA = with_eps(0.02f);
const servo_params_t kB = with_eps(0.03f);
const servo_params_t kC = with_eps(0.04f);

bool same(const servo_params_t &a, const servo_params_t &b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::vector<uint16_t> nvm_image() { return std::vector<uint16_t>(hal_fake.nvm, hal_fake.nvm + HAL_FAKE_NVM_WORDS); }

void set_nvm_image(const std::vector<uint16_t> &img) { std::memcpy(hal_fake.nvm, img.data(), sizeof hal_fake.nvm); }

std::vector<uint16_t> bank_words(int bank)
{
    return std::vector<uint16_t>(hal_fake.nvm + kBank[bank], hal_fake.nvm + kBank[bank] + block_words());
}

/** The power comes back: no cut pending, writes work again. */
void power_on()
{
    hal_fake.nvm_cut_after_words = -1;
    hal_fake.nvm_power_lost = false;
}

uint16_t seq(int bank) { return hal_fake.nvm[kBank[bank] + 3]; }

/** Give bank a sequence number and a CRC that matches again (a valid block). */
void reseal(int bank, uint16_t s)
{
    uint16_t *w = hal_fake.nvm + kBank[bank];
    const int32_t n = block_words();
    w[3] = s;
    const uint32_t crc = nvm_block_crc32(w, n - 2);
    w[n - 2] = (uint16_t)(crc & 0xFFFFu);
    w[n - 1] = (uint16_t)(crc >> 16);
}

/** The block a save of p with sequence number s must write (the documented layout). */
std::vector<uint16_t> image_of(const servo_params_t &p, uint16_t s)
{
    std::vector<uint16_t> w;
    w.push_back(NVM_BLOCK_MAGIC);
    w.push_back(NVM_BLOCK_VERSION);
    w.push_back((uint16_t)params_count());
    w.push_back(s);
    for (int32_t i = 0; i < params_count(); ++i) {
        const uint32_t bits = params_get_bits(&p, i);
        w.push_back((uint16_t)(bits & 0xFFFFu));
        w.push_back((uint16_t)(bits >> 16));
    }
    const uint32_t crc = nvm_block_crc32(w.data(), (int32_t)w.size());
    w.push_back((uint16_t)(crc & 0xFFFFu));
    w.push_back((uint16_t)(crc >> 16));
    return w;
}

struct Loaded {
    nvm_block_status_t st;
    servo_err_t why;
    servo_params_t p;
};

/** Load into a sentinel-filled struct, so an untouched *out is visible. */
Loaded load()
{
    Loaded r{};
    std::memset(&r.p, 0xA5, sizeof r.p);
    r.why = SERVO_E_UNKNOWN;
    r.st = nvm_block_load(&r.p, &r.why);
    return r;
}

bool untouched(const servo_params_t &p)
{
    servo_params_t s;
    std::memset(&s, 0xA5, sizeof s);
    return same(p, s);
}

// The required test: A saved, then a SAVE of B cut after k words, k = 0..n; the block loaded
// afterwards is exactly A for every k < n and B for k = n; never defaults, never BAD. Run from
// the two starting states a SAVE meets: A alone in bank 0 (the next save goes to bank 1), and
// A in bank 1 over an older X in bank 0 (the next save overwrites X in bank 0).
TEST(nvm_banks, PowerCutAtEveryWordOfASaveKeepsThePreviousBlock)
{
    const int32_t n = block_words();
    int wrong[3] = {0, 0, 0}; // cuts that loaded the wrong block / BLANK / BAD
    for (int start = 0; start < 2; ++start) {
        hal_fake_reset();
        if (start == 1) {
            ASSERT_EQ(nvm_block_save(&kC), SERVO_OK); // X, older
        }
        ASSERT_EQ(nvm_block_save(&kA), SERVO_OK);
        const std::vector<uint16_t> after_a = nvm_image();
        const int a_bank = start; // where A is
        const std::vector<uint16_t> a_words = bank_words(a_bank);

        // The k = n-1 corner: a cut before the CRC's high word leaves it erased, which is the
        // complete block (B, rightly) only if that word is 0xFFFF: B is chosen so it is not.
        const std::vector<uint16_t> b_words = image_of(kB, (uint16_t)(seq(a_bank) + 1u));
        ASSERT_NE(b_words[(size_t)n - 1], 0xFFFFu) << "pick another B: its CRC ends in 0xFFFF";

        for (int32_t k = 0; k <= n; ++k) {
            SCOPED_TRACE(testing::Message() << "start " << start << ", cut after " << k << " of " << n);
            set_nvm_image(after_a);
            power_on();
            hal_fake.nvm_cut_after_words = k;
            EXPECT_EQ(nvm_block_save(&kB), k < n ? SERVO_E_NVM : SERVO_OK);
            power_on(); // reboot
            EXPECT_EQ(bank_words(a_bank), a_words) << "the bank holding A was touched";
            const Loaded r = load();
            const bool ok = r.st == NVM_BLOCK_LOADED && same(r.p, k < n ? kA : kB);
            EXPECT_TRUE(ok) << "status " << r.st << " reason " << r.why << " eps_mm "
                            << (r.st == NVM_BLOCK_LOADED ? r.p.eps_mm : -1.0f);
            wrong[r.st == NVM_BLOCK_LOADED ? 0 : (int)r.st] += ok ? 0 : 1;
            // The next SAVE after the cut completes and is the one loaded.
            EXPECT_EQ(nvm_block_save(&kC), SERVO_OK);
            const Loaded r2 = load();
            EXPECT_EQ(r2.st, NVM_BLOCK_LOADED);
            EXPECT_TRUE(same(r2.p, kC));
            if (k < n) {
                EXPECT_EQ(bank_words(a_bank), a_words) << "the retry must overwrite the cut bank";
            }
        }
    }
    EXPECT_EQ(wrong[0] + wrong[1] + wrong[2], 0)
        << "of 2 x " << (n + 1) << " cuts: " << wrong[0] << " loaded the wrong block, " << wrong[1]
        << " BLANK (saved parameters silently lost), " << wrong[2] << " BAD";
}

TEST(nvm_banks, FirstSaveGoesToBankZeroAndSavesAlternate)
{
    hal_fake_reset();
    const int32_t n = block_words();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK);
    EXPECT_EQ(bank_words(0), image_of(kA, seq(0))) << "bank 0, at word 0, the documented layout";
    for (int32_t w = 0; w < n; ++w) {
        EXPECT_EQ(hal_fake.nvm[kBank[1] + w], 0xFFFFu) << "bank 1 still erased, word " << w;
    }
    const uint16_t s0 = seq(0);
    Loaded r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kA));

    const std::vector<uint16_t> bank0 = bank_words(0);
    ASSERT_EQ(nvm_block_save(&kB), SERVO_OK);
    EXPECT_EQ(bank_words(0), bank0) << "the second save leaves bank 0 alone";
    EXPECT_EQ(bank_words(1), image_of(kB, (uint16_t)(s0 + 1u))) << "bank 1, sequence + 1";
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kB));

    const std::vector<uint16_t> bank1 = bank_words(1);
    ASSERT_EQ(nvm_block_save(&kC), SERVO_OK);
    EXPECT_EQ(bank_words(1), bank1) << "the third save leaves bank 1 alone";
    EXPECT_EQ(seq(0), (uint16_t)(s0 + 2u));
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kC));
}

TEST(nvm_banks, EachBankCorruptAloneLoadsTheOther)
{
    hal_fake_reset();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK); // bank 0
    ASSERT_EQ(nvm_block_save(&kB), SERVO_OK); // bank 1, newest
    const int32_t n = block_words();
    for (int bank = 0; bank < 2; ++bank) {
        const servo_params_t &other = bank == 0 ? kB : kA;
        for (int32_t w = 0; w < n; ++w) {
            hal_fake.nvm[kBank[bank] + w] ^= 0x0100u;
            const Loaded r = load();
            EXPECT_EQ(r.st, NVM_BLOCK_LOADED) << "bank " << bank << " word " << w;
            EXPECT_TRUE(same(r.p, other)) << "bank " << bank << " word " << w;
            hal_fake.nvm[kBank[bank] + w] ^= 0x0100u;
        }
    }
    // The newest bank corrupt: the next save goes there, the good older block stays.
    hal_fake.nvm[kBank[1] + 10] ^= 0x0100u;
    const std::vector<uint16_t> bank0 = bank_words(0);
    ASSERT_EQ(nvm_block_save(&kC), SERVO_OK);
    EXPECT_EQ(bank_words(0), bank0);
    const Loaded r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kC));
}

TEST(nvm_banks, BothBanksCorruptIsBadWithTheReasonOfTheNewest)
{
    hal_fake_reset();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK); // bank 0
    ASSERT_EQ(nvm_block_save(&kB), SERVO_OK); // bank 1, newest
    const std::vector<uint16_t> good = nvm_image();

    hal_fake.nvm[kBank[0] + 10] ^= 0x0100u;
    hal_fake.nvm[kBank[1] + 10] ^= 0x0100u;
    Loaded r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_CRC);
    EXPECT_TRUE(untouched(r.p));

    set_nvm_image(good);
    hal_fake.nvm[kBank[0] + 10] ^= 0x0100u;                // older: CRC
    hal_fake.nvm[kBank[1] + 1] = NVM_BLOCK_VERSION + 1u;   // newer: another layout
    r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_VERSION);

    set_nvm_image(good);
    hal_fake.nvm[kBank[0] + 1] = NVM_BLOCK_VERSION + 1u;   // older: another layout
    hal_fake.nvm[kBank[1] + 10] ^= 0x0100u;                // newer: CRC
    r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_CRC);

    // A value out of range under a good CRC (a block from a wider table): RANGE, as before.
    set_nvm_image(good);
    for (int bank = 0; bank < 2; ++bank) {
        const int32_t eps = 3; // eps_mm, max 16 mm
        const float big = 100.0f;
        uint32_t bits;
        std::memcpy(&bits, &big, sizeof bits);
        hal_fake.nvm[kBank[bank] + kHeader + 2 * eps] = (uint16_t)(bits & 0xFFFFu);
        hal_fake.nvm[kBank[bank] + kHeader + 2 * eps + 1] = (uint16_t)(bits >> 16);
        reseal(bank, seq(bank));
    }
    r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_RANGE);

    // Only one bank ever written, and corrupt: BAD (the first save of a drive was cut).
    hal_fake_reset();
    hal_fake.nvm_cut_after_words = block_words() / 2;
    EXPECT_EQ(nvm_block_save(&kA), SERVO_E_NVM);
    power_on();
    r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_CRC);
}

TEST(nvm_banks, SequenceNumbersWrap)
{
    hal_fake_reset();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK); // bank 0
    ASSERT_EQ(nvm_block_save(&kC), SERVO_OK); // bank 1
    reseal(0, 0xFFFFu);                       // A newest, just before the wrap
    reseal(1, 0xFFFEu);
    Loaded r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kA));

    ASSERT_EQ(nvm_block_save(&kB), SERVO_OK); // over the older bank 1, sequence 0xFFFF + 1
    EXPECT_EQ(seq(1), 0x0000u);
    EXPECT_EQ(seq(0), 0xFFFFu);
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kB)) << "0x0000 is newer than 0xFFFF";

    ASSERT_EQ(nvm_block_save(&kC), SERVO_OK);
    EXPECT_EQ(seq(0), 0x0001u);
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kC));

    // The same comparison the other way round, and half-way across the circle.
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK); // bank 1
    reseal(0, 0x7FFFu);                       // C
    reseal(1, 0x0000u);                       // A: 0x7FFF is newer than 0x0000
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kC));
    reseal(0, 0x8001u);                       // 0x0000 is newer than 0x8001
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kA));
}

TEST(nvm_banks, ErasedIsBlankAndACutBeforeTheFirstWordStaysBlank)
{
    hal_fake_reset();
    Loaded r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BLANK);
    EXPECT_EQ(r.why, SERVO_OK);
    EXPECT_TRUE(untouched(r.p));

    hal_fake.nvm_cut_after_words = 0; // erased, nothing programmed
    EXPECT_EQ(nvm_block_save(&kA), SERVO_E_NVM);
    power_on();
    r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BLANK);

    // Erased header but a stray programmed word further in: not blank.
    hal_fake.nvm[kBank[1] + 20] = 0x1234u;
    r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
}

TEST(nvm_banks, StorageMustHoldBothBanks)
{
    hal_fake_reset();
    hal_fake.nvm_size_words = kBank[1] + block_words() - 1;
    EXPECT_EQ(nvm_block_save(&kA), SERVO_E_CAPACITY);
    for (int32_t w = 0; w < HAL_FAKE_NVM_WORDS; ++w) {
        ASSERT_EQ(hal_fake.nvm[w], 0xFFFFu) << "nothing written, word " << w;
    }
    Loaded r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_CAPACITY);

    hal_fake.nvm_size_words = kBank[1] + block_words();
    EXPECT_EQ(nvm_block_save(&kA), SERVO_OK);
    EXPECT_EQ(nvm_block_save(&kB), SERVO_OK);
    r = load();
    ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
    EXPECT_TRUE(same(r.p, kB));
}

// A bank that does not take the block (a worn cell) must fail the SAVE every time: else each
// save would go to that bank, "succeed", and the older block in the other bank would load.
TEST(nvm_banks, ASaveThatDoesNotReadBackIsRefused)
{
    hal_fake_reset();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK); // bank 0
    const int32_t w = kBank[1] + kHeader + 2 * 3 + 1; // eps_mm, high word, in bank 1
    ASSERT_NE(image_of(kB, (uint16_t)(seq(0) + 1u))[(size_t)(w - kBank[1])], 0xFFFFu);
    hal_fake.nvm_stuck_word = w + 1;
    hal_fake.nvm_stuck_bits = 0xFFFFu;
    for (int attempt = 0; attempt < 2; ++attempt) {
        EXPECT_EQ(nvm_block_save(&kB), SERVO_E_NVM) << "attempt " << attempt;
        const Loaded r = load();
        ASSERT_EQ(r.st, NVM_BLOCK_LOADED);
        EXPECT_TRUE(same(r.p, kA));
    }
}

TEST(nvm_banks, DeviceErrorOnBothBanksIsBad)
{
    hal_fake_reset();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK);
    hal_fake.nvm_fail = true;
    EXPECT_EQ(nvm_block_save(&kB), SERVO_E_NVM);
    const Loaded r = load();
    EXPECT_EQ(r.st, NVM_BLOCK_BAD);
    EXPECT_EQ(r.why, SERVO_E_NVM);
    EXPECT_TRUE(untouched(r.p));
}

// The drive: servo_init after a SAVE cut at any word boots on A, with no fault.
TEST(nvm_banks, DriveBootsOnThePreviousBlockAfterACutSave)
{
    const int32_t n = block_words();
    hal_fake_reset();
    ASSERT_EQ(nvm_block_save(&kA), SERVO_OK);
    const std::vector<uint16_t> after_a = nvm_image();
    for (int32_t k = 0; k < n; ++k) {
        SCOPED_TRACE(testing::Message() << "cut after " << k << " of " << n);
        hal_fake_reset();
        set_nvm_image(after_a);
        hal_fake.nvm_cut_after_words = k;
        EXPECT_EQ(nvm_block_save(&kB), SERVO_E_NVM);
        power_on();
        servo_init();
        hal_fake_isr(servo_isr);
        servo_poll();
        EXPECT_FLOAT_EQ(servo_get_params()->eps_mm, 0.02f);
        EXPECT_TRUE(same(*servo_get_params(), kA));
        EXPECT_EQ(status().faults, 0u);
        EXPECT_EQ(status().state, SERVO_STATE_DISABLED);
    }
}

} // namespace
