// SPDX-License-Identifier: MIT
// The capture recorder (issue 18, part 1) on its own: every trigger kind, pre-trigger order across
// the ring's wrap, decimation, the sample counter, refusals that change nothing, the CRC-32 check
// value and the CRC of a capture, a fault's last records, re-arm, stop, and the background's arm
// request arriving at every point relative to the interrupt's ticks.
//
// The interrupt is recorder_isr_sample, run through hal_fake_isr (so the barriers it calls are no
// preemption points); each tick n passes a record whose pos_counts is n, so a record says which
// tick it came from and every expected value below is a formula in n.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

extern "C" {
#include "fake/hal_fake.h"
#include "servo/app/recorder.h"
#include "servo/app/servo.h"
#include "servo/app/servo_fault.h"
#include "servo/servo_err.h"
}

namespace {

constexpr int32_t kCap = 64; // a small store: the ring wraps within a few hundred ticks

// The rig the interrupt and the preemption hook share (both are plain functions).
recorder_t g_rec;
recorder_record_t g_store[RECORDER_CAPACITY];
int32_t g_n;            // index of the next tick
uint16_t g_state;       // servo_state_t passed with the next ticks
uint16_t g_faults;      // fault bits passed with the next ticks
float g_err_mm;         // err channel of the next ticks (when g_err_ramp is false)
bool g_err_ramp;        // err_mm = 0.01 * n instead
int32_t g_hook_ticks;   // ticks the preemption hook runs

recorder_record_t sample(int32_t n)
{
    recorder_record_t x{};
    x.pos_counts = n;
    x.ref_mm = 0.5f * (float)n;
    x.err_mm = g_err_ramp ? 0.01f * (float)n : g_err_mm;
    x.cmd_v = -0.25f * (float)n;
    x.s_mm = 1.0f / (float)(n + 1);
    x.status = recorder_status(g_state, SERVO_FLAG_BAND, g_faults);
    return x;
}

void isr_body()
{
    const recorder_record_t x = sample(g_n);
    recorder_isr_sample(&g_rec, &x);
    g_n += 1;
}

void tick(int32_t count = 1)
{
    for (int32_t i = 0; i < count; ++i) {
        hal_fake_isr(isr_body);
    }
}

// The interrupt arriving at a preemption point of the background (g_hook_ticks of them).
void isr_at_point()
{
    for (int32_t i = 0; i < g_hook_ticks; ++i) {
        hal_fake.in_isr += 1;
        isr_body();
        hal_fake.in_isr -= 1;
    }
}

recorder_config_t cfg_of(recorder_trigger_t trig, int32_t length, int32_t pre, int32_t dec = 1)
{
    recorder_config_t c{};
    c.trigger = trig;
    c.channel = RECORDER_CH_POS_COUNTS;
    c.state = (uint16_t)SERVO_STATE_TRACKING;
    c.level = 0.0f;
    c.decimation = dec;
    c.length = length;
    c.pre = pre;
    return c;
}

std::vector<uint32_t> read_all(const recorder_header_t &h)
{
    std::vector<uint32_t> w((size_t)h.words);
    EXPECT_EQ(recorder_read_words(&g_rec, 0, w.data(), h.words), SERVO_OK);
    return w;
}

int32_t pos_of(const std::vector<uint32_t> &w, int32_t i)
{
    return (int32_t)w[(size_t)(i * RECORDER_RECORD_WORDS + RECORDER_CH_POS_COUNTS)];
}

uint32_t status_of(const std::vector<uint32_t> &w, int32_t i)
{
    return w[(size_t)(i * RECORDER_RECORD_WORDS + RECORDER_CH_STATUS)];
}

float f32_of(uint32_t bits)
{
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

// CRC-32 the textbook way (bit at a time, zlib's parameters): the reference for the nibble table.
uint32_t crc32_bitwise(const std::vector<uint32_t> &words)
{
    uint32_t c = 0xFFFFFFFFu;
    for (uint32_t w : words) {
        for (int b = 0; b < 4; ++b) {
            c ^= (w >> (8 * b)) & 0xFFu;
            for (int k = 0; k < 8; ++k) {
                c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : (c >> 1);
            }
        }
    }
    return ~c;
}

class Recorder : public ::testing::Test {
protected:
    void SetUp() override
    {
        hal_fake_reset();
        g_n = 0;
        g_state = (uint16_t)SERVO_STATE_HOLD;
        g_faults = 0u;
        g_err_mm = 0.0f;
        g_err_ramp = false;
        g_hook_ticks = 1;
        std::memset(g_store, 0, sizeof g_store);
        ASSERT_EQ(recorder_init(&g_rec, g_store, kCap), SERVO_OK);
    }

    // Arm (asserting it is accepted); returns the tick that takes it: the next one.
    int32_t arm(const recorder_config_t &c)
    {
        EXPECT_EQ(recorder_arm(&g_rec, &c), SERVO_OK);
        EXPECT_TRUE(recorder_pending(&g_rec));
        return g_n;
    }

    recorder_header_t header()
    {
        recorder_header_t h{};
        EXPECT_EQ(recorder_header(&g_rec, &h), SERVO_OK);
        return h;
    }

    // Every record i of the capture came from tick t0 + first_tick + i * decimation (t0: tick 0).
    void expect_ticks(const recorder_header_t &h, int32_t t0)
    {
        const std::vector<uint32_t> w = read_all(h);
        for (int32_t i = 0; i < h.records; ++i) {
            ASSERT_EQ(pos_of(w, i), t0 + (int32_t)h.first_tick + i * h.decimation) << "record " << i;
        }
    }
};

TEST(RecorderCrc, Crc32OfTheCheckStringIsCbf43926AndChains)
{
    const char *s = "123456789";
    std::vector<uint16_t> b;
    for (const char *p = s; *p != 0; ++p) {
        b.push_back((uint16_t)(unsigned char)*p);
    }
    EXPECT_EQ(recorder_crc32_bytes(0u, b.data(), 9), 0xCBF43926u);
    EXPECT_EQ(recorder_crc32_bytes(recorder_crc32_bytes(0u, b.data(), 4), b.data() + 4, 5), 0xCBF43926u)
        << "crc32(crc32(0, a), b) = crc32(0, a b)";
    EXPECT_EQ(recorder_crc32_bytes(0u, b.data(), 0), 0u) << "the CRC of nothing";
    // Words are fed least significant byte first: "12345678" as two little-endian words.
    const uint32_t w[2] = {0x34333231u, 0x38373635u};
    EXPECT_EQ(recorder_crc32_words(0u, w, 2), recorder_crc32_bytes(0u, b.data(), 8));
    EXPECT_EQ(recorder_crc32_words(0u, w, 2), crc32_bitwise({w[0], w[1]}));
}

TEST_F(Recorder, IdleTicksRecordNothingAndHeaderIsRefusedUntilACaptureEnds)
{
    tick(10);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_IDLE);
    recorder_header_t h{};
    EXPECT_EQ(recorder_header(&g_rec, &h), SERVO_E_STATE);
    uint32_t w = 0u;
    EXPECT_EQ(recorder_read_words(&g_rec, 0, &w, 1), SERVO_E_STATE);
    for (int32_t i = 0; i < kCap; ++i) {
        EXPECT_EQ(g_store[i].pos_counts, 0) << "no record written while idle";
    }
}

// NOW: the tick after the take is tick 0 and the trigger record; length records at decimation 1.
TEST_F(Recorder, NowTriggerRecordsLengthConsecutiveTicksFromTheTickAfterTheArm)
{
    const int32_t len = 20;
    tick(5);
    const int32_t take = arm(cfg_of(RECORDER_TRIG_NOW, len, 0));
    tick(1); // the take
    EXPECT_FALSE(recorder_pending(&g_rec));
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED);
    tick(len - 1);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED) << "one record still to come";
    tick(1);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    tick(30); // DONE: nothing more is written
    const recorder_header_t h = header();
    EXPECT_EQ(h.state, RECORDER_DONE);
    EXPECT_EQ(h.trigger, RECORDER_TRIG_NOW);
    EXPECT_EQ(h.triggered, 1);
    EXPECT_EQ(h.records, len);
    EXPECT_EQ(h.words, len * RECORDER_RECORD_WORDS);
    EXPECT_EQ(h.trigger_index, 0);
    EXPECT_EQ(h.trigger_tick, 0u);
    EXPECT_EQ(h.first_tick, 0u);
    expect_ticks(h, take + 1);
    // The channels are the sample's, word for word.
    const std::vector<uint32_t> w = read_all(h);
    const recorder_record_t x = sample(take + 1 + 3);
    EXPECT_EQ(f32_of(w[3 * RECORDER_RECORD_WORDS + RECORDER_CH_REF_MM]), x.ref_mm);
    EXPECT_EQ(f32_of(w[3 * RECORDER_RECORD_WORDS + RECORDER_CH_ERR_MM]), x.err_mm);
    EXPECT_EQ(f32_of(w[3 * RECORDER_RECORD_WORDS + RECORDER_CH_CMD_V]), x.cmd_v);
    EXPECT_EQ(f32_of(w[3 * RECORDER_RECORD_WORDS + RECORDER_CH_S_MM]), x.s_mm);
    EXPECT_EQ(status_of(w, 3), (uint32_t)SERVO_STATE_HOLD | ((uint32_t)SERVO_FLAG_BAND << 8));
}

TEST_F(Recorder, DecimationKeepsEveryDthTickAndTheCounterSaysWhich)
{
    for (int32_t dec : {2, 7, 65535}) {
        SetUp();
        const int32_t len = (dec == 65535) ? 3 : 12;
        const int32_t take = arm(cfg_of(RECORDER_TRIG_NOW, len, 0, dec));
        tick(1);
        // The last record is at tick (len - 1) * dec: DONE exactly then, not a tick before.
        tick((len - 1) * dec);
        EXPECT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED) << dec;
        tick(1);
        ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE) << dec;
        const recorder_header_t h = header();
        EXPECT_EQ(h.decimation, dec);
        EXPECT_EQ(h.records, len);
        expect_ticks(h, take + 1);
    }
}

// A level trigger long after the arm: the ring has wrapped many times; the pre records are the
// ones just before the trigger, oldest first, and the trigger record sits at index pre.
TEST_F(Recorder, RisingLevelKeepsPreRecordsInOrderAcrossTheRingWrap)
{
    for (int32_t dec : {1, 3}) {
        SetUp();
        const int32_t len = 10, pre = 4;
        recorder_config_t c = cfg_of(RECORDER_TRIG_RISE, len, pre, dec);
        c.channel = RECORDER_CH_POS_COUNTS;
        // pos = n and kept tick j is at n = t0 + j * dec: the first kept tick at the level is
        // j = k_trig, long after the ring of 10 has wrapped.
        const int32_t t0 = g_n + 1;
        const int32_t k_trig = 57;
        c.level = (float)(t0 + k_trig * dec);
        const int32_t take = arm(c);
        ASSERT_EQ(take + 1, t0);
        tick(1 + k_trig * dec); // the take, then kept ticks 0 .. k_trig - 1
        EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED);
        tick(1);
        EXPECT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED);
        tick((len - pre - 1) * dec);
        ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
        const recorder_header_t h = header();
        EXPECT_EQ(h.records, len);
        EXPECT_EQ(h.trigger_index, pre);
        EXPECT_EQ(h.trigger_tick, (uint32_t)(k_trig * dec));
        EXPECT_EQ(h.first_tick, (uint32_t)((k_trig - pre) * dec));
        expect_ticks(h, t0);
        const std::vector<uint32_t> w = read_all(h);
        EXPECT_GE((float)pos_of(w, pre), c.level) << "the trigger record is the first at the level";
        EXPECT_LT((float)pos_of(w, pre - 1), c.level);
        EXPECT_GT(k_trig, 2 * len) << "the ring wrapped before the trigger";
    }
}

TEST_F(Recorder, FallingLevelOnAFloatChannelIncludesEqualityAndIgnoresNan)
{
    recorder_config_t c = cfg_of(RECORDER_TRIG_FALL, 8, 3);
    c.channel = RECORDER_CH_ERR_MM;
    c.level = -0.5f;
    g_err_mm = 1.0f;
    arm(c);
    tick(20);
    g_err_mm = NAN;
    tick(5);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED) << "NaN is neither side of the level";
    g_err_mm = 1.0f;
    tick(5);
    g_err_mm = -0.5f; // exactly the level: <= holds
    const int32_t n_trig = g_n;
    tick(1);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED);
    g_err_mm = -2.0f;
    tick(4);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    const std::vector<uint32_t> w = read_all(h);
    EXPECT_EQ(pos_of(w, h.trigger_index), n_trig);
    EXPECT_EQ(f32_of(w[(size_t)(h.trigger_index * RECORDER_RECORD_WORDS + RECORDER_CH_ERR_MM)]), -0.5f);
    EXPECT_EQ(h.records, 8);
}

TEST_F(Recorder, FallingLevelDoesNotFireOnARiseAndRisingDoesNotFireOnAFall)
{
    recorder_config_t c = cfg_of(RECORDER_TRIG_FALL, 8, 0);
    c.channel = RECORDER_CH_POS_COUNTS;
    c.level = 30.0f;
    arm(c);
    tick(100); // pos rises through 30 and beyond
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED);
    ASSERT_EQ(recorder_stop(&g_rec), SERVO_OK);
    tick(1);
    c.trigger = RECORDER_TRIG_RISE;
    c.channel = RECORDER_CH_CMD_V; // cmd = -0.25 n: falls
    c.level = -40.0f;
    arm(c);
    tick(300);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED);
}

// Entry into a state, not presence: armed while in the state, only a later entry fires.
TEST_F(Recorder, StateTriggerFiresOnEntryOnly)
{
    g_state = (uint16_t)SERVO_STATE_TRACKING;
    recorder_config_t c = cfg_of(RECORDER_TRIG_STATE, 16, 5);
    c.state = (uint16_t)SERVO_STATE_TRACKING;
    arm(c);
    tick(50);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED) << "already in TRACKING when armed";
    g_state = (uint16_t)SERVO_STATE_HOLD;
    tick(7);
    g_state = (uint16_t)SERVO_STATE_TRACKING;
    const int32_t n_entry = g_n;
    tick(11);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    const std::vector<uint32_t> w = read_all(h);
    EXPECT_EQ(h.trigger_index, 5);
    EXPECT_EQ(pos_of(w, 5), n_entry);
    EXPECT_EQ(status_of(w, 5) & 0xFFu, (uint32_t)SERVO_STATE_TRACKING);
    EXPECT_EQ(status_of(w, 4) & 0xFFu, (uint32_t)SERVO_STATE_HOLD);
}

// A fault's last records: pre = length - 4, armed long before; the capture ends 3 records after
// the fault and holds the length - 4 records before it, the newest last.
TEST_F(Recorder, FaultTriggerKeepsTheLastRecordsBeforeTheFault)
{
    const int32_t len = kCap, pre = kCap - 4;
    const int32_t take = arm(cfg_of(RECORDER_TRIG_FAULT, len, pre));
    tick(1000);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED);
    g_faults = SERVO_FAULT_FOLLOWING;
    g_state = (uint16_t)SERVO_STATE_FAULT;
    const int32_t n_fault = g_n;
    tick(3);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED);
    tick(1);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    EXPECT_EQ(h.records, len);
    EXPECT_EQ(h.trigger_index, pre);
    EXPECT_EQ(h.trigger_tick, (uint32_t)(n_fault - (take + 1)));
    expect_ticks(h, take + 1);
    const std::vector<uint32_t> w = read_all(h);
    EXPECT_EQ(pos_of(w, 0), n_fault - pre);
    EXPECT_EQ(pos_of(w, pre - 1), n_fault - 1) << "the last record before the fault";
    EXPECT_EQ(status_of(w, pre - 1) >> 16, 0u);
    EXPECT_EQ(status_of(w, pre) >> 16, (uint32_t)SERVO_FAULT_FOLLOWING);
}

// A fault before pre records exist: the capture holds the records there are before it.
TEST_F(Recorder, FaultSoonAfterTheArmKeepsWhatExistsBeforeIt)
{
    const int32_t pre = 40;
    const int32_t take = arm(cfg_of(RECORDER_TRIG_FAULT, 50, pre));
    tick(1 + 12); // take, kept ticks 0..11
    g_faults = SERVO_FAULT_ENCODER;
    tick(10);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    EXPECT_EQ(h.trigger_index, 12) << "only 12 records existed before the fault";
    EXPECT_EQ(h.records, 12 + (50 - pre));
    EXPECT_EQ(h.first_tick, 0u);
    expect_ticks(h, take + 1);
}

TEST_F(Recorder, FaultTriggerArmedWhileFaultedWaitsForTheNextFault)
{
    g_faults = SERVO_FAULT_STALL;
    arm(cfg_of(RECORDER_TRIG_FAULT, 8, 2));
    tick(30);
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_ARMED) << "a fault latched before the arm";
    g_faults = 0u; // CLEAR_FAULTS
    tick(5);
    g_faults = SERVO_FAULT_OVERRUN;
    const int32_t n_fault = g_n;
    tick(6);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    EXPECT_EQ(pos_of(read_all(h), h.trigger_index), n_fault);
}

TEST_F(Recorder, FullBoardCapacityHoldsTheBoardConstantsRecords)
{
    ASSERT_EQ(recorder_init(&g_rec, g_store, RECORDER_CAPACITY), SERVO_OK);
    const int32_t take = arm(cfg_of(RECORDER_TRIG_FAULT, RECORDER_CAPACITY, RECORDER_CAPACITY - 1));
    tick(3 * RECORDER_CAPACITY + 17);
    g_faults = SERVO_FAULT_AMPLIFIER;
    const int32_t n_fault = g_n;
    tick(1);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE) << "pre = capacity - 1: the fault's record ends it";
    const recorder_header_t h = header();
    EXPECT_EQ(h.records, SERVO_RECORDER_WORDS / RECORDER_RECORD_WORDS);
    EXPECT_EQ(h.words, RECORDER_CAPACITY * RECORDER_RECORD_WORDS);
    EXPECT_LE(h.words, SERVO_RECORDER_WORDS);
    const std::vector<uint32_t> w = read_all(h);
    EXPECT_EQ(pos_of(w, h.records - 1), n_fault);
    EXPECT_EQ(pos_of(w, 0), n_fault - (RECORDER_CAPACITY - 1));
    expect_ticks(h, take + 1);
}

TEST_F(Recorder, CrcOfACaptureIsTheCrc32OfItsWordsInReadOutOrder)
{
    g_err_ramp = true;
    recorder_config_t c = cfg_of(RECORDER_TRIG_RISE, 30, 20, 2);
    c.channel = RECORDER_CH_ERR_MM;
    c.level = 3.0f; // err = 0.01 n
    arm(c);
    tick(1000);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    const std::vector<uint32_t> w = read_all(h);
    EXPECT_EQ(h.crc, crc32_bitwise(w));
    EXPECT_EQ(h.crc, recorder_crc32_words(0u, w.data(), h.words));
    // Read in odd-sized pieces from odd offsets: the same words.
    std::vector<uint32_t> parts;
    for (int32_t off = 0; off < h.words;) {
        const int32_t n = std::min<int32_t>(7, h.words - off);
        std::vector<uint32_t> p((size_t)n);
        ASSERT_EQ(recorder_read_words(&g_rec, off, p.data(), n), SERVO_OK);
        parts.insert(parts.end(), p.begin(), p.end());
        off += n;
    }
    EXPECT_EQ(parts, w);
    // Another capture of other ticks has another CRC, recomputed at its header.
    arm(c);
    g_err_ramp = false;
    g_err_mm = 0.0f;
    tick(20);
    g_err_mm = 5.0f;
    tick(40);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h2 = header();
    EXPECT_EQ(h2.crc, crc32_bitwise(read_all(h2)));
    EXPECT_NE(h2.crc, h.crc);
}

TEST_F(Recorder, ReadOutOfRangeIsRefused)
{
    arm(cfg_of(RECORDER_TRIG_NOW, 5, 0));
    tick(6);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t h = header();
    uint32_t buf[64] = {0u};
    EXPECT_EQ(recorder_read_words(&g_rec, 0, buf, h.words), SERVO_OK);
    EXPECT_EQ(recorder_read_words(&g_rec, 1, buf, h.words), SERVO_E_RANGE);
    EXPECT_EQ(recorder_read_words(&g_rec, -1, buf, 1), SERVO_E_RANGE);
    EXPECT_EQ(recorder_read_words(&g_rec, 0, buf, -1), SERVO_E_RANGE);
    EXPECT_EQ(recorder_read_words(&g_rec, h.words, buf, 0), SERVO_OK);
    EXPECT_EQ(recorder_read_words(&g_rec, 0, nullptr, 1), SERVO_E_NULL);
}

TEST_F(Recorder, RearmAfterDoneStartsAFreshCapture)
{
    arm(cfg_of(RECORDER_TRIG_NOW, 10, 0));
    tick(11);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const uint32_t crc1 = header().crc;
    const int32_t take = arm(cfg_of(RECORDER_TRIG_NOW, 6, 0, 4));
    recorder_header_t h{};
    EXPECT_EQ(recorder_header(&g_rec, &h), SERVO_E_BUSY) << "the old capture is not readable once re-armed";
    tick(1 + 5 * 4 + 1);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    h = header();
    EXPECT_EQ(h.records, 6);
    EXPECT_EQ(h.decimation, 4);
    expect_ticks(h, take + 1);
    EXPECT_NE(h.crc, crc1);
}

TEST_F(Recorder, StopWhileArmedKeepsTheRingsNewestRecordsInOrder)
{
    const int32_t take = arm(cfg_of(RECORDER_TRIG_FAULT, 10, 5, 3));
    tick(1 + 3 * 25 + 1); // ticks 0 .. 75: 26 kept ticks into a ring of 10
    ASSERT_EQ(recorder_stop(&g_rec), SERVO_OK);
    EXPECT_EQ(recorder_stop(&g_rec), SERVO_E_BUSY);
    tick(1); // tick 76, not kept; then the stop
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_STOPPED);
    const recorder_header_t h = header();
    EXPECT_EQ(h.triggered, 0);
    EXPECT_EQ(h.records, 10);
    EXPECT_EQ(h.first_tick, (uint32_t)((26 - 10) * 3));
    expect_ticks(h, take + 1);
    EXPECT_EQ(recorder_stop(&g_rec), SERVO_E_STATE) << "nothing running";
}

TEST_F(Recorder, StopWhileTriggeredKeepsPreAndThePostRecordsWritten)
{
    const int32_t take = arm(cfg_of(RECORDER_TRIG_NOW, 40, 0));
    tick(1 + 9);
    ASSERT_EQ(recorder_stop(&g_rec), SERVO_OK);
    tick(1); // records its tick, then takes the stop
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_STOPPED);
    const recorder_header_t h = header();
    EXPECT_EQ(h.records, 10);
    EXPECT_EQ(h.triggered, 1);
    expect_ticks(h, take + 1);
}

TEST_F(Recorder, StopThatArrivesAsTheCaptureEndsLeavesItDone)
{
    arm(cfg_of(RECORDER_TRIG_NOW, 8, 0));
    tick(1 + 7); // one record to go
    ASSERT_EQ(recorder_stop(&g_rec), SERVO_OK);
    tick(1); // the last record (DONE), then the stop: too late
    EXPECT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    EXPECT_EQ(header().records, 8);
}

// Each refusal returns its reason and leaves every byte of the recorder and its store as it was.
TEST_F(Recorder, BadConfigurationIsRefusedWithAReasonAndChangesNothing)
{
    struct Bad {
        const char *what;
        recorder_config_t cfg;
        servo_err_t want;
    };
    auto with = [](recorder_config_t c, auto f) {
        f(c);
        return c;
    };
    const recorder_config_t ok = cfg_of(RECORDER_TRIG_FAULT, 32, 16);
    const Bad bad[] = {
        {"decimation 0", with(ok, [](recorder_config_t &c) { c.decimation = 0; }), SERVO_E_RANGE},
        {"decimation 65536", with(ok, [](recorder_config_t &c) { c.decimation = 65536; }), SERVO_E_RANGE},
        {"length 0", with(ok, [](recorder_config_t &c) { c.length = 0; }), SERVO_E_CAPACITY},
        {"length > capacity", with(ok, [](recorder_config_t &c) { c.length = kCap + 1; }), SERVO_E_CAPACITY},
        {"pre > capacity", with(ok, [](recorder_config_t &c) { c.pre = kCap + 1; }), SERVO_E_CAPACITY},
        {"pre = length", with(ok, [](recorder_config_t &c) { c.pre = 32; }), SERVO_E_RANGE},
        {"pre < 0", with(ok, [](recorder_config_t &c) { c.pre = -1; }), SERVO_E_RANGE},
        {"NOW with pre", with(ok, [](recorder_config_t &c) { c.trigger = RECORDER_TRIG_NOW; }), SERVO_E_RANGE},
        {"unknown trigger", with(ok, [](recorder_config_t &c) { c.trigger = (recorder_trigger_t)RECORDER_TRIG_COUNT; }),
         SERVO_E_UNKNOWN},
        {"unknown state", with(ok, [](recorder_config_t &c) {
             c.trigger = RECORDER_TRIG_STATE;
             c.state = (uint16_t)SERVO_STATE_FAULT + 1u;
         }), SERVO_E_UNKNOWN},
        {"unknown channel", with(ok, [](recorder_config_t &c) {
             c.trigger = RECORDER_TRIG_RISE;
             c.channel = (recorder_channel_t)RECORDER_CH_COUNT;
         }), SERVO_E_UNKNOWN},
        {"level on the status word", with(ok, [](recorder_config_t &c) {
             c.trigger = RECORDER_TRIG_FALL;
             c.channel = RECORDER_CH_STATUS;
         }), SERVO_E_RANGE},
        {"NaN level", with(ok, [](recorder_config_t &c) {
             c.trigger = RECORDER_TRIG_RISE;
             c.level = NAN;
         }), SERVO_E_NOT_FINITE},
        {"Inf level", with(ok, [](recorder_config_t &c) {
             c.trigger = RECORDER_TRIG_FALL;
             c.level = INFINITY;
         }), SERVO_E_NOT_FINITE},
    };
    // In every state a refusal can meet: IDLE, and DONE with a capture to keep.
    for (int phase = 0; phase < 2; ++phase) {
        if (phase == 1) {
            arm(cfg_of(RECORDER_TRIG_NOW, 9, 0));
            tick(10);
            ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
        }
        for (const Bad &b : bad) {
            recorder_t before_r;
            std::memcpy(&before_r, &g_rec, sizeof g_rec);
            std::vector<recorder_record_t> before_s(g_store, g_store + kCap);
            EXPECT_EQ(recorder_arm(&g_rec, &b.cfg), b.want) << b.what;
            EXPECT_EQ(std::memcmp(&before_r, &g_rec, sizeof g_rec), 0) << b.what;
            EXPECT_EQ(std::memcmp(before_s.data(), g_store, sizeof(recorder_record_t) * kCap), 0) << b.what;
            tick(3);
            EXPECT_NE(recorder_state(&g_rec), RECORDER_ARMED) << b.what << ": nothing was armed";
        }
    }
    EXPECT_EQ(recorder_arm(&g_rec, nullptr), SERVO_E_NULL);
    EXPECT_EQ(recorder_arm(&g_rec, &ok), SERVO_OK) << "the good one after them all";
}

TEST_F(Recorder, ArmWhileCapturingOrPendingIsRefusedAndChangesNothing)
{
    const recorder_config_t c = cfg_of(RECORDER_TRIG_FAULT, 20, 10);
    ASSERT_EQ(recorder_arm(&g_rec, &c), SERVO_OK);
    recorder_t before;
    std::memcpy(&before, &g_rec, sizeof g_rec);
    EXPECT_EQ(recorder_arm(&g_rec, &c), SERVO_E_BUSY) << "the first request not yet taken";
    EXPECT_EQ(std::memcmp(&before, &g_rec, sizeof g_rec), 0);
    tick(30);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_ARMED);
    std::memcpy(&before, &g_rec, sizeof g_rec);
    EXPECT_EQ(recorder_arm(&g_rec, &c), SERVO_E_STATE);
    EXPECT_EQ(std::memcmp(&before, &g_rec, sizeof g_rec), 0);
    recorder_header_t h{};
    EXPECT_EQ(recorder_header(&g_rec, &h), SERVO_E_STATE) << "no read-out while capturing";
    g_faults = SERVO_FAULT_ESTOP;
    tick(1);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED);
    EXPECT_EQ(recorder_arm(&g_rec, &c), SERVO_E_STATE);
}

TEST_F(Recorder, InitRefusesAStoreOutsideTwoToTheBoardCapacity)
{
    recorder_t r;
    std::memset(&r, 0x5A, sizeof r);
    recorder_t before;
    std::memcpy(&before, &r, sizeof r);
    EXPECT_EQ(recorder_init(&r, g_store, 1), SERVO_E_CAPACITY);
    EXPECT_EQ(recorder_init(&r, g_store, RECORDER_CAPACITY + 1), SERVO_E_CAPACITY);
    EXPECT_EQ(recorder_init(&r, nullptr, 8), SERVO_E_NULL);
    EXPECT_EQ(recorder_init(nullptr, g_store, 8), SERVO_E_NULL);
    EXPECT_EQ(std::memcmp(&before, &r, sizeof r), 0);
    EXPECT_EQ(recorder_init(&r, g_store, 2), SERVO_OK);
    EXPECT_EQ(recorder_state(&r), RECORDER_IDLE);
}

// The background's arm with the interrupt arriving at each of its preemption points (the
// barriers: before the state check, and between writing the request and publishing it), after
// k ticks of an idle recorder, and with no preemption at all. The interrupt reads only the seq
// before the request is published, so any point inside the request's write is one of these.
// Whatever the point, the capture is the same shape: its tick 0 is the tick after the first
// interrupt that runs once recorder_arm has returned.
TEST_F(Recorder, ArmRequestAtEveryPointRelativeToTheTicksGivesAConsistentCapture)
{
    const int32_t len = 12, dec = 3;
    int32_t points_seen = 0;
    for (int32_t k = 0; k < 2 * dec + 1; ++k) {
        for (int32_t at = 0; at <= 3; ++at) {
            SetUp();
            tick(k);
            hal_fake.preempt_hook = isr_at_point;
            hal_fake.preempt_at = at;
            hal_fake.preempt_points = 0;
            const int32_t n_before = g_n;
            const recorder_config_t c = cfg_of(RECORDER_TRIG_NOW, len, 0, dec);
            ASSERT_EQ(recorder_arm(&g_rec, &c), SERVO_OK);
            hal_fake.preempt_hook = nullptr;
            const int32_t ran = g_n - n_before; // ticks the interrupt ran inside the arm
            EXPECT_EQ(ran, (at >= 1 && at <= 2) ? 1 : 0) << "k=" << k << " at=" << at;
            points_seen = std::max(points_seen, hal_fake.preempt_points);
            EXPECT_TRUE(recorder_pending(&g_rec)) << "not taken inside the arm";
            const int32_t take = g_n;
            tick(1 + (len - 1) * dec + 1);
            ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE) << "k=" << k << " at=" << at;
            const recorder_header_t h = header();
            EXPECT_EQ(h.records, len);
            expect_ticks(h, take + 1);
            EXPECT_EQ(h.crc, crc32_bitwise(read_all(h)));
        }
    }
    EXPECT_EQ(points_seen, 2) << "recorder_arm has two preemption points";
}

// Re-arm while the last capture is one record from its end: the interrupt at the arm's first
// point ends it (DONE: the arm is taken); with no preemption the arm sees TRIGGERED and is
// refused, the running capture untouched and complete at its next tick. Either way a whole
// capture and a reason, never a mix.
TEST_F(Recorder, ArmRacingTheEndOfTheLastCaptureIsTakenWholeOrRefused)
{
    for (int32_t at = 0; at <= 1; ++at) {
        SetUp();
        arm(cfg_of(RECORDER_TRIG_NOW, 8, 0));
        tick(1 + 7);
        ASSERT_EQ(recorder_state(&g_rec), RECORDER_TRIGGERED);
        hal_fake.preempt_hook = isr_at_point;
        hal_fake.preempt_at = at;
        hal_fake.preempt_points = 0;
        const recorder_config_t c2 = cfg_of(RECORDER_TRIG_NOW, 5, 0, 2);
        const servo_err_t e = recorder_arm(&g_rec, &c2);
        hal_fake.preempt_hook = nullptr;
        if (at == 1) {
            EXPECT_EQ(e, SERVO_OK);
            const int32_t take = g_n;
            tick(1 + 4 * 2 + 1);
            ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
            const recorder_header_t h = header();
            EXPECT_EQ(h.records, 5);
            EXPECT_EQ(h.decimation, 2);
            expect_ticks(h, take + 1);
        } else {
            EXPECT_EQ(e, SERVO_E_STATE);
            tick(1);
            ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
            EXPECT_EQ(header().records, 8);
        }
    }
}

// The header and the read-out with the interrupt at each of their preemption points: a DONE
// capture does not change under them.
TEST_F(Recorder, ReadOutWithTheInterruptAtEveryPointReadsTheSameCapture)
{
    arm(cfg_of(RECORDER_TRIG_NOW, 16, 0));
    tick(17);
    ASSERT_EQ(recorder_state(&g_rec), RECORDER_DONE);
    const recorder_header_t ref = header();
    const std::vector<uint32_t> ref_w = read_all(ref);
    g_hook_ticks = 5;
    for (int32_t at = 1; at <= 4; ++at) {
        hal_fake.preempt_hook = isr_at_point;
        hal_fake.preempt_at = at;
        hal_fake.preempt_points = 0;
        recorder_header_t h{};
        ASSERT_EQ(recorder_header(&g_rec, &h), SERVO_OK);
        std::vector<uint32_t> w((size_t)h.words);
        ASSERT_EQ(recorder_read_words(&g_rec, 0, w.data(), h.words), SERVO_OK);
        hal_fake.preempt_hook = nullptr;
        EXPECT_EQ(std::memcmp(&h, &ref, sizeof h), 0) << at;
        EXPECT_EQ(w, ref_w) << at;
    }
}

} // namespace
