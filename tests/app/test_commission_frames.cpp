// SPDX-License-Identifier: MIT
// Issue 18 wired into the drive, on the recording fake HAL: REC_ARM, REC_STOP, CAPTURE_STATUS,
// EXCITE_CFG, EXCITE and the block upload of the capture, each frame's happy path and each
// refusal with nothing changed; a whole capture uploaded through servo_poll (CRC checked); a
// transfer the host abandons; the excitation's ends and aborts; the background preempted by the
// interrupt at every point of a REC_ARM and of an EXCITE_CFG + EXCITE.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "fake_drive_test.h"
#include "recorder_test_util.h"

extern "C" {
#include "servo/app/block_xfer.h"
#include "servo/app/excite.h"
#include "servo/app/recorder.h"
#include "servo/app/servo_bg.h"
#include "servo/app/servo_isr.h"
#include "servo/app/servo_link.h"
}

using namespace apptest;

namespace {

hal_can_frame_t rec_arm(uint16_t trigger, uint16_t sel, uint16_t pct, uint16_t decimation, float level)
{
    can_cmd_t c = cmd(CAN_CMD_REC_ARM);
    c.rec = {trigger, sel, pct, decimation, level};
    return frame(c);
}

hal_can_frame_t excite_cfg(float window_mm, float fe_max_mm)
{
    can_cmd_t c = cmd(CAN_CMD_EXCITE_CFG);
    c.f0 = window_mm;
    c.f1 = fe_max_mm;
    return frame(c);
}

hal_can_frame_t excite(float amp_v, uint16_t bit_ticks, uint16_t bits)
{
    can_cmd_t c = cmd(CAN_CMD_EXCITE);
    c.ex = {amp_v, bit_ticks, bits};
    return frame(c);
}

hal_can_frame_t upload(uint16_t cs, uint16_t blksize = 0, uint16_t ackseq = 0, uint16_t block = 0)
{
    can_cmd_t c = cmd(CAN_CMD_UPLOAD);
    c.up = {cs, BLOCK_XFER_OBJECT_CAPTURE, blksize, ackseq, block, 0};
    return frame(c);
}

/** Queue a frame for the drive. */
bool rx(const hal_can_frame_t &f)
{
    return hal_fake_rx(&f);
}

servo_err_t decode(const hal_can_frame_t &f, can_cmd_t *c)
{
    return can_codec_decode(&f, c);
}

float f32_of(uint32_t w)
{
    float f;
    std::memcpy(&f, &w, sizeof f);
    return f;
}

/** What a whole upload gave the host. */
struct Upload {
    bool done = false;            // END answered REPLY 0
    can_upload_info_t info{};     // the answer to INITIATE
    can_upload_info_t end{};      // the end (end = 1)
    std::vector<uint32_t> words;  // the object, from its bytes
    int ticks = 0;
};

class CommissionFrames : public FakeDriveTest {
protected:
    void SetUp() override
    {
        FakeDriveTest::SetUp();
        rec_ = servo_isr_recorder();
        rate_hz_ = g_servo_bg.rt.rate_hz;
    }

    /** The drive enabled in HOLD at rest, no watchdog (the long runs below send nothing), no stall
     *  trips: the fake's encoder stands still unless a test moves it. */
    void hold_at_rest()
    {
        set_float("host_timeout_s", 0.0f);
        enable();
        step(2);
        ASSERT_EQ(status().state, SERVO_STATE_HOLD);
        ASSERT_EQ(status().ref_rest, 1u);
    }

    /** The single REPLY to f, and f's own command in it. */
    can_reply_t reply_to(const hal_can_frame_t &f, int ticks = 3)
    {
        const auto r = replies(send(f, ticks));
        EXPECT_EQ(r.size(), 1u);
        if (r.empty()) {
            return can_reply_t{0xFFFF, 0xFFFF, 0xFFFF, 0xFFFF};
        }
        EXPECT_EQ(r[0].cmd, f.id & CAN_CODEC_CMD_MASK);
        return r[0];
    }

    /** CAPTURE_STATUS's detail. */
    uint16_t capture_status()
    {
        const can_reply_t r = reply_to(simple(CAN_CMD_CAPTURE_STATUS), 1);
        EXPECT_EQ(r.reason, SERVO_OK);
        return r.detail;
    }

    static uint16_t detail_of(recorder_state_t rec, excite_end_t ex)
    {
        return (uint16_t)((uint32_t)rec | ((uint32_t)ex << 8));
    }

    /** One tick, the frames the drive sent in it; the fake's log is emptied (it holds 4096). */
    std::vector<hal_can_frame_t> tick_frames()
    {
        hal_fake.tx_count = 0;
        step(1);
        std::vector<hal_can_frame_t> out(hal_fake.tx, hal_fake.tx + hal_fake.tx_count);
        hal_fake.tx_count = 0;
        return out;
    }

    /**
     * The host's side of a block upload of the capture, one tick per round (the drive answers in
     * its poll): INITIATE, START, every block acknowledged with the last sequence number, END.
     * Gives up after max_ticks or, when stop_after_segs >= 0, goes silent after that many
     * segments (a host that vanished: returns at the end of that tick).
     */
    Upload run_upload(uint16_t blksize, int max_ticks, int stop_after_segs = -1)
    {
        Upload u;
        std::vector<uint8_t> bytes;
        bool started = false, ended = false, silent = false;
        int32_t first = 0;  // the current block's first segment
        uint16_t block = 0;
        uint16_t expect = 1; // next sequence number in order
        int segs_seen = 0;
        EXPECT_TRUE(rx(upload(CAN_UPLOAD_INITIATE, blksize)));
        for (u.ticks = 0; u.ticks < max_ticks && !u.done && !silent; ++u.ticks) {
            for (const auto &f : tick_frames()) {
                const uint32_t id = f.id & CAN_CODEC_CMD_MASK;
                if (silent) {
                    continue;
                }
                if (id == CAN_CMD_UPLOAD_INFO) {
                    can_upload_info_t info{};
                    can_codec_decode_upload_info(&f, &info);
                    if (!started) {
                        u.info = info;
                        bytes.assign((size_t)block_xfer_segments((int32_t)info.words) * CAN_UPLOAD_SEG_BYTES, 0u);
                        started = true;
                        EXPECT_TRUE(rx(upload(CAN_UPLOAD_START)));
                    } else if (info.end == 1u && !ended) {
                        u.end = info;
                        ended = true;
                        EXPECT_TRUE(rx(upload(CAN_UPLOAD_END)));
                    }
                } else if (id == CAN_CMD_UPLOAD_SEG) {
                    can_upload_seg_t s{};
                    can_codec_decode_upload_seg(&f, &s);
                    EXPECT_EQ(s.seq, expect) << "in order on a lossless bus";
                    const size_t at = (size_t)(first + s.seq - 1) * CAN_UPLOAD_SEG_BYTES;
                    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES && at + (size_t)i < bytes.size(); ++i) {
                        bytes[at + (size_t)i] = (uint8_t)s.data[i];
                    }
                    expect = (uint16_t)(s.seq + 1u);
                    segs_seen += 1;
                    if (stop_after_segs >= 0 && segs_seen >= stop_after_segs) {
                        silent = true;
                        continue;
                    }
                    if (s.seq == blksize || s.last == 1u) {
                        EXPECT_TRUE(rx(upload(CAN_UPLOAD_ACK, blksize, s.seq, block)));
                        first += s.seq;
                        block = (uint16_t)(block + 1u);
                        expect = 1;
                    }
                } else if (id == CAN_CMD_REPLY) {
                    can_reply_t r{};
                    can_codec_decode_reply(&f, &r);
                    if (r.cmd == CAN_CMD_UPLOAD) {
                        EXPECT_TRUE(ended) << "REPLY reason " << r.reason << " detail " << r.detail;
                        EXPECT_EQ(r.reason, SERVO_OK);
                        EXPECT_EQ(r.detail, BLOCK_XFER_IDLE);
                        u.done = ended && r.reason == SERVO_OK;
                    }
                }
            }
        }
        for (size_t w = 0; w < (size_t)u.info.words; ++w) {
            uint32_t v = 0;
            for (int i = 0; i < 4; ++i) {
                v |= (uint32_t)bytes[4 * w + (size_t)i] << (8 * i);
            }
            u.words.push_back(v);
        }
        return u;
    }

    /** The capture's records, read out as the host would decode them. */
    std::vector<recorder_record_t> records()
    {
        recorder_header_t h{};
        EXPECT_EQ(recorder_header(rec_, &h), SERVO_OK);
        std::vector<uint32_t> w((size_t)h.words);
        EXPECT_EQ(recorder_read_words(rec_, 0, w.data(), h.words), SERVO_OK);
        std::vector<recorder_record_t> out;
        for (int32_t i = 0; i < h.records; ++i) {
            const uint32_t *r = &w[(size_t)i * RECORDER_RECORD_WORDS];
            out.push_back({(int32_t)r[0], f32_of(r[1]), f32_of(r[2]), f32_of(r[3]), f32_of(r[4]), r[5]});
        }
        return out;
    }

    /** Ticks (one status read after each) the excitation reports RUNNING, up to max. */
    int running_ticks(int max)
    {
        int n = 0;
        for (int i = 0; i < max; ++i) {
            step(1);
            if (status().excite_state != EXCITE_RUNNING) {
                return n;
            }
            n += 1;
        }
        return n;
    }

    recorder_t *rec_ = nullptr;
    int32_t rate_hz_ = 0;
};

// ================================================================ the codec

TEST(CommissionFramesCodec, EachFrameHasItsBytesAndItsFormatChecks)
{
    // REC_ARM: byte 0 = trigger | sel << 4, byte 1 pre %, bytes 2-3 decimation, 4-7 level.
    hal_can_frame_t f = rec_arm(RECORDER_TRIG_FALL, RECORDER_CH_S_MM, 25, 0x1234, 1.0f);
    EXPECT_EQ(f.id, 0x020u + 0x19u);
    EXPECT_EQ(f.dlc, 8u);
    EXPECT_EQ(f.data[0], (uint16_t)(RECORDER_TRIG_FALL | (RECORDER_CH_S_MM << 4)));
    EXPECT_EQ(f.data[1], 25u);
    EXPECT_EQ(f.data[2], 0x34u);
    EXPECT_EQ(f.data[3], 0x12u);
    EXPECT_EQ(f.data[7], 0x3Fu); // 1.0f = 0x3F800000, little-endian
    can_cmd_t c{};
    ASSERT_EQ(can_codec_decode(&f, &c), SERVO_OK);
    EXPECT_EQ(c.rec.trigger, RECORDER_TRIG_FALL);
    EXPECT_EQ(c.rec.sel, RECORDER_CH_S_MM);
    EXPECT_EQ(c.rec.pre_pct, 25u);
    EXPECT_EQ(c.rec.decimation, 0x1234u);
    EXPECT_EQ(c.rec.level, 1.0f);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(decode(rec_arm(RECORDER_TRIG_COUNT, 0, 0, 1, 0.0f), &c), SERVO_E_RANGE);
    EXPECT_EQ(decode(rec_arm(RECORDER_TRIG_NOW, 1, 0, 1, 0.0f), &c), SERVO_E_RANGE);
    EXPECT_EQ(decode(rec_arm(RECORDER_TRIG_FAULT, 1, 0, 1, 0.0f), &c), SERVO_E_RANGE);
    EXPECT_EQ(decode(rec_arm(RECORDER_TRIG_RISE, 0, 100, 1, 0.0f), &c), SERVO_E_RANGE);
    EXPECT_EQ(decode(rec_arm(RECORDER_TRIG_RISE, 0, 99, 0, 0.0f), &c), SERVO_E_RANGE);
    EXPECT_EQ(decode(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, nan), &c), SERVO_E_NOT_FINITE)
        << "the level must be finite whatever the trigger";
    EXPECT_EQ(c.cmd, CAN_CMD_REC_ARM) << "known for the REPLY";
    f = rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f);
    f.dlc = 7;
    EXPECT_EQ(can_codec_decode(&f, &c), SERVO_E_LENGTH);

    // REC_STOP and CAPTURE_STATUS carry nothing: DLC 0 (any length 0..8 taken, 9+ refused).
    for (uint16_t id : {(uint16_t)CAN_CMD_REC_STOP, (uint16_t)CAN_CMD_CAPTURE_STATUS}) {
        f = simple(id);
        for (uint8_t dlc = 0; dlc <= 8; ++dlc) {
            f.dlc = dlc;
            EXPECT_EQ(can_codec_decode(&f, &c), SERVO_OK) << id << " dlc " << (int)dlc;
        }
        f.dlc = 9;
        EXPECT_EQ(can_codec_decode(&f, &c), SERVO_E_LENGTH) << id;
    }

    // EXCITE_CFG: two f32; EXCITE: f32, u16 bit_ticks, u16 bits.
    f = excite_cfg(5.0f, nan);
    EXPECT_EQ(can_codec_decode(&f, &c), SERVO_E_NOT_FINITE);
    f = excite(1.5f, 0x0102, 0x0304);
    EXPECT_EQ(f.data[4], 0x02u);
    EXPECT_EQ(f.data[5], 0x01u);
    EXPECT_EQ(f.data[6], 0x04u);
    EXPECT_EQ(f.data[7], 0x03u);
    ASSERT_EQ(can_codec_decode(&f, &c), SERVO_OK);
    EXPECT_EQ(c.ex.amp_v, 1.5f);
    EXPECT_EQ(c.ex.bit_ticks, 0x0102u);
    EXPECT_EQ(c.ex.bits, 0x0304u);
    f = excite(std::numeric_limits<float>::infinity(), 1, 1);
    EXPECT_EQ(can_codec_decode(&f, &c), SERVO_E_NOT_FINITE);
    f = excite(1.0f, 1, 1);
    f.dlc = 0;
    EXPECT_EQ(can_codec_decode(&f, &c), SERVO_E_LENGTH);
}

// ================================================================ REC_ARM, REC_STOP, CAPTURE_STATUS

// The happy path end to end: REC_ARM NOW at decimation 1 fills the whole buffer in RECORDER_CAPACITY
// ticks; CAPTURE_STATUS says DONE; the host uploads it block by block through servo_poll and gets
// every word, with the CRC the drive announced = recorder_crc32_words of the words received. A
// REC_ARM while the transfer runs is refused busy and changes nothing.
TEST_F(CommissionFrames, ArmCaptureAndUploadTheWholeBufferWithItsCrc)
{
    hal_fake.enc_counts = 0; // at rest, DISABLED: the records are all alike but for nothing moving
    can_reply_t r = reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1);
    EXPECT_EQ(r.reason, SERVO_OK);
    EXPECT_EQ(r.detail, RECORDER_IDLE) << "the state as of the last tick: the arm is not yet taken";
    step(1);
    EXPECT_EQ(capture_status(), detail_of(RECORDER_TRIGGERED, EXCITE_IDLE)) << "NOW: its first kept tick";
    step(RECORDER_CAPACITY); // tick 0 .. RECORDER_CAPACITY - 1 kept: the last record at the last of them
    EXPECT_EQ(capture_status(), detail_of(RECORDER_DONE, EXCITE_IDLE));
    recorder_header_t h{};
    ASSERT_EQ(recorder_header(rec_, &h), SERVO_OK);
    EXPECT_EQ(h.records, RECORDER_CAPACITY);
    EXPECT_EQ(h.words, RECORDER_CAPACITY * RECORDER_RECORD_WORDS);

    // Half a transfer, then a REC_ARM: refused busy (the arm would overwrite what is being read).
    const uint16_t blk = 127;
    const int32_t segs = block_xfer_segments(h.words);
    Upload part = run_upload(blk, 10 * 1000, (int)blk); // silent after the first block
    EXPECT_EQ(part.info.words, (uint32_t)h.words);
    EXPECT_EQ(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_WAIT_ACK);
    const uint32_t seq0 = rec_->req_seq;
    r = reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1);
    EXPECT_EQ(r.reason, SERVO_E_BUSY);
    EXPECT_EQ(r.detail, RECORDER_DONE);
    EXPECT_EQ(rec_->req_seq, seq0) << "nothing posted";
    EXPECT_EQ(recorder_state(rec_), RECORDER_DONE);
    ASSERT_EQ(reply_to(upload(CAN_UPLOAD_ABORT), 1).reason, SERVO_OK);

    // The whole transfer: ceil(segs / blk) blocks, one ACK a tick at most, 8 segments a poll.
    const int blocks = (segs + blk - 1) / blk;
    const int max_ticks = blocks * (blk / SERVO_BG_XFER_FRAMES + 3) + 10;
    const Upload u = run_upload(blk, max_ticks);
    ASSERT_TRUE(u.done) << "after " << u.ticks << " ticks";
    EXPECT_EQ(u.info.words, (uint32_t)h.words);
    EXPECT_EQ(u.info.blksize, blk);
    EXPECT_EQ(u.end.crc, u.info.crc);
    ASSERT_EQ(u.words.size(), (size_t)h.words);
    EXPECT_EQ(recorder_crc32_words(0u, u.words.data(), (int32_t)u.words.size()), u.info.crc);
    EXPECT_EQ(u.info.crc, h.crc);
    const std::vector<uint8_t> want = recorder_bytes(rec_);
    for (size_t w = 0; w < u.words.size(); ++w) {
        const uint32_t v = (uint32_t)want[4 * w] | ((uint32_t)want[4 * w + 1] << 8) |
                           ((uint32_t)want[4 * w + 2] << 16) | ((uint32_t)want[4 * w + 3] << 24);
        ASSERT_EQ(u.words[w], v) << "word " << w;
    }
    // The records are the drive's: DISABLED, at count 0, zero command.
    EXPECT_EQ(u.words[RECORDER_CH_STATUS] & 0xFFu, (uint32_t)SERVO_STATE_DISABLED);
    EXPECT_EQ(u.words[RECORDER_CH_POS_COUNTS], 0u);
    EXPECT_EQ(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_IDLE);
    // Done: the recorder can be armed again.
    EXPECT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
}

// A host that goes silent half way: the drive aborts the transfer after 3 s of no progress (its
// own REPLY {UPLOAD, timeout, idle}), not a tick before, and stays usable: commands answered, a
// new upload from the start, a new arm.
TEST_F(CommissionFrames, ATransferTheHostAbandonsTimesOutAndTheDriveStaysUsable)
{
    ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
    step(RECORDER_CAPACITY + 1);
    ASSERT_EQ(recorder_state(rec_), RECORDER_DONE);
    const int32_t segs = block_xfer_segments(RECORDER_CAPACITY * RECORDER_RECORD_WORDS);
    const Upload part = run_upload(127, 200, segs / 2); // silent from the middle of a block on
    ASSERT_NE(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_IDLE);
    // The last progress: the last segment sent (the drive finishes the block it was sending).
    int ticks = 0;
    while (block_xfer_phase(&g_servo_bg.xfer) == BLOCK_XFER_SENDING && ticks < 100) {
        (void)tick_frames();
        ++ticks;
    }
    ASSERT_EQ(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_WAIT_ACK);
    const uint32_t last = g_servo_bg.xfer.last_ticks;
    const int timeout = (int)std::lround(SERVO_BG_XFER_TIMEOUT_S * (float)rate_hz_); // 3 s in ticks
    EXPECT_EQ(g_servo_bg.xfer.timeout_ticks, (uint32_t)timeout);
    int replied_at = -1;
    for (int t = 0; t < timeout + 10 && replied_at < 0; ++t) {
        const std::vector<hal_can_frame_t> frames = tick_frames();
        for (const auto &r : replies(frames)) {
            EXPECT_EQ(r.cmd, CAN_CMD_UPLOAD);
            EXPECT_EQ(r.reason, SERVO_E_TIMEOUT);
            EXPECT_EQ(r.detail, BLOCK_XFER_IDLE);
            replied_at = (int)(servo_isr_tick() - last);
        }
    }
    EXPECT_EQ(replied_at, timeout) << "the first poll with now - last >= timeout";
    EXPECT_EQ(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_IDLE);
    // Usable: a stale ACK is refused (state, idle), a new upload runs whole, the recorder re-arms.
    const can_reply_t stale = reply_to(upload(CAN_UPLOAD_ACK, 127, 127, 0), 1);
    EXPECT_EQ(stale.reason, SERVO_E_STATE);
    EXPECT_EQ(stale.detail, BLOCK_XFER_IDLE);
    const Upload u = run_upload(127, 2000);
    ASSERT_TRUE(u.done);
    EXPECT_EQ(recorder_crc32_words(0u, u.words.data(), (int32_t)u.words.size()), u.info.crc);
    EXPECT_EQ(reply_to(simple(CAN_CMD_ENABLE)).reason, SERVO_OK);
    EXPECT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
    (void)part;
}

// A refused UPLOAD frame (bad cs) answers with the transfer's phase as its detail, like the
// server's own refusals, and feeds the watchdog only when it decodes.
TEST_F(CommissionFrames, AnUploadRefusedByTheCodecCarriesThePhase)
{
    ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
    step(RECORDER_CAPACITY + 1);
    ASSERT_EQ(replies(send(upload(CAN_UPLOAD_INITIATE, 4), 1)).size(), 0u) << "answered by UPLOAD_INFO";
    ASSERT_EQ(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_WAIT_START);
    const can_reply_t r = reply_to(upload(CAN_UPLOAD_CS_COUNT), 1);
    EXPECT_EQ(r.reason, SERVO_E_RANGE);
    EXPECT_EQ(r.detail, BLOCK_XFER_WAIT_START);
    EXPECT_EQ(block_xfer_phase(&g_servo_bg.xfer), BLOCK_XFER_WAIT_START) << "nothing changed";
}

// UPLOAD frames the transfer takes feed the host watchdog as KEEPALIVE does: a host reading a
// capture while the drive holds keeps it enabled past the timeout; silence then trips it. A refused
// one feeds nothing (the rule for every command).
TEST_F(CommissionFrames, UploadFramesFeedTheWatchdog)
{
    ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
    step(RECORDER_CAPACITY + 1);
    enable();
    const int timeout = g_servo_bg.rt.host_timeout_ticks;
    ASSERT_GT(timeout, 0) << "the default watchdog is on";
    // A START repeated while block 0 is unacknowledged is harmless: one every timeout / 2 ticks.
    ASSERT_EQ(replies(send(upload(CAN_UPLOAD_INITIATE, 1), 1)).size(), 0u);
    for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(rx(upload(CAN_UPLOAD_START)));
        step(timeout / 2);
        ASSERT_EQ(status().state, SERVO_STATE_HOLD) << "after " << (i + 1) * (timeout / 2) << " ticks";
    }
    step(timeout + 2);
    EXPECT_NE(status().state, SERVO_STATE_HOLD) << "silence: the fault reaction";
    // Refused (END while block 0 is being sent: state): the feed count does not move.
    const uint32_t feed = servo_link_feed_seq();
    const can_reply_t r = reply_to(upload(CAN_UPLOAD_END), 1);
    EXPECT_EQ(r.reason, SERVO_E_STATE);
    EXPECT_EQ(servo_link_feed_seq(), feed);
}

// Refusals of REC_ARM, each with the recorder's request untouched (req_seq) and its state as it was.
TEST_F(CommissionFrames, RecArmRefusalsChangeNothing)
{
    struct Case {
        hal_can_frame_t f;
        servo_err_t reason;
        const char *why;
    };
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const std::vector<Case> cases = {
        {rec_arm(RECORDER_TRIG_RISE, RECORDER_CH_COUNT, 0, 1, 0.0f), SERVO_E_UNKNOWN, "no such channel"},
        {rec_arm(RECORDER_TRIG_RISE, RECORDER_CH_STATUS, 0, 1, 0.0f), SERVO_E_RANGE, "a level on the status word"},
        {rec_arm(RECORDER_TRIG_STATE, 9, 0, 1, 0.0f), SERVO_E_UNKNOWN, "no such state"},
        {rec_arm(RECORDER_TRIG_NOW, 0, 10, 1, 0.0f), SERVO_E_RANGE, "pre-trigger with NOW"},
        {rec_arm(RECORDER_TRIG_COUNT, 0, 0, 1, 0.0f), SERVO_E_RANGE, "no such trigger"},
        {rec_arm(RECORDER_TRIG_FALL, 0, 0, 0, 0.0f), SERVO_E_RANGE, "decimation 0"},
        {rec_arm(RECORDER_TRIG_FALL, 0, 100, 1, 0.0f), SERVO_E_RANGE, "pre-trigger 100 %"},
        {rec_arm(RECORDER_TRIG_FALL, 0, 0, 1, nan), SERVO_E_NOT_FINITE, "level NaN"},
    };
    for (const auto &c : cases) {
        const uint32_t seq = rec_->req_seq;
        const can_reply_t r = reply_to(c.f, 2);
        EXPECT_EQ(r.reason, c.reason) << c.why;
        EXPECT_EQ(rec_->req_seq, seq) << c.why;
        EXPECT_EQ(recorder_state(rec_), RECORDER_IDLE) << c.why;
    }
    // A capture running: refused (state); two arms in one pass: the second refused busy.
    ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_FAULT, 0, 50, 1, 0.0f), 2).reason, SERVO_OK);
    ASSERT_EQ(recorder_state(rec_), RECORDER_ARMED);
    const recorder_config_t run = rec_->run;
    EXPECT_EQ(run.length, RECORDER_CAPACITY);
    EXPECT_EQ(run.pre, RECORDER_CAPACITY * 50 / 100);
    can_reply_t r = reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 7, 0.0f), 2);
    EXPECT_EQ(r.reason, SERVO_E_STATE);
    EXPECT_EQ(r.detail, RECORDER_ARMED);
    EXPECT_EQ(rec_->run.decimation, run.decimation);
    ASSERT_EQ(reply_to(simple(CAN_CMD_REC_STOP), 2).reason, SERVO_OK);
    ASSERT_EQ(recorder_state(rec_), RECORDER_STOPPED);
    ASSERT_TRUE(rx(rec_arm(RECORDER_TRIG_FAULT, 0, 0, 3, 0.0f)));
    ASSERT_TRUE(rx(rec_arm(RECORDER_TRIG_FAULT, 0, 0, 5, 0.0f)));
    const int32_t mark = hal_fake.tx_count;
    servo_poll(); // both in one pass: the first posts, the second finds it pending
    const auto rr = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
    ASSERT_EQ(rr.size(), 2u);
    EXPECT_EQ(rr[0].reason, SERVO_OK);
    EXPECT_EQ(rr[1].reason, SERVO_E_BUSY);
    step(1);
    EXPECT_EQ(rec_->run.decimation, 3) << "the first arm's, whole";
}

// STATE trigger on HOLD, pre 50 %: the capture triggers on ENABLE; REC_STOP ends a running one
// (STOPPED, readable), is refused with none running (state) and behind a pending request (busy).
TEST_F(CommissionFrames, RecStopEndsARunningCaptureAndIsRefusedOtherwise)
{
    const can_reply_t idle = reply_to(simple(CAN_CMD_REC_STOP), 2);
    EXPECT_EQ(idle.reason, SERVO_E_STATE);
    EXPECT_EQ(idle.detail, RECORDER_IDLE);
    ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_STATE, SERVO_STATE_HOLD, 50, 2, 0.0f), 2).reason, SERVO_OK);
    EXPECT_EQ(capture_status(), detail_of(RECORDER_ARMED, EXCITE_IDLE));
    step(20);
    enable();
    step(4);
    EXPECT_EQ(capture_status(), detail_of(RECORDER_TRIGGERED, EXCITE_IDLE));
    const can_reply_t r = reply_to(simple(CAN_CMD_REC_STOP), 2);
    EXPECT_EQ(r.reason, SERVO_OK);
    EXPECT_EQ(r.detail, RECORDER_TRIGGERED) << "as of the tick before the stop is taken";
    EXPECT_EQ(capture_status(), detail_of(RECORDER_STOPPED, EXCITE_IDLE));
    recorder_header_t h{};
    ASSERT_EQ(recorder_header(rec_, &h), SERVO_OK);
    EXPECT_EQ(h.triggered, 1);
    EXPECT_EQ(h.decimation, 2);
    const auto recs = records();
    ASSERT_GT(h.trigger_index, 0);
    EXPECT_EQ(recs[(size_t)h.trigger_index].status & 0xFFu, (uint32_t)SERVO_STATE_HOLD);
    EXPECT_EQ(recs[(size_t)h.trigger_index - 1].status & 0xFFu, (uint32_t)SERVO_STATE_DISABLED);
    // Stopped: nothing running.
    EXPECT_EQ(reply_to(simple(CAN_CMD_REC_STOP), 2).reason, SERVO_E_STATE);
    // Behind a pending arm (same pass): busy.
    ASSERT_TRUE(rx(rec_arm(RECORDER_TRIG_FAULT, 0, 0, 1, 0.0f)));
    ASSERT_TRUE(rx(simple(CAN_CMD_REC_STOP)));
    const int32_t mark = hal_fake.tx_count;
    servo_poll();
    const auto rr = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
    ASSERT_EQ(rr.size(), 2u);
    EXPECT_EQ(rr[0].reason, SERVO_OK);
    EXPECT_EQ(rr[1].cmd, CAN_CMD_REC_STOP);
    EXPECT_EQ(rr[1].reason, SERVO_E_BUSY);
    step(1);
    EXPECT_EQ(recorder_state(rec_), RECORDER_ARMED) << "the arm went through, the stop did not";
}

// CAPTURE_STATUS of a DLC-0 frame, and that it is a read: it does not feed the watchdog.
TEST_F(CommissionFrames, CaptureStatusIsADlcZeroReadThatDoesNotFeedTheWatchdog)
{
    enable();
    const int timeout = g_servo_bg.rt.host_timeout_ticks;
    hal_can_frame_t f = simple(CAN_CMD_CAPTURE_STATUS);
    f.dlc = 0;
    for (int t = 0; t < timeout + 5; ++t) {
        ASSERT_TRUE(hal_fake_rx(&f));
        step(1);
    }
    EXPECT_EQ(status().state, SERVO_STATE_STOPPING) << "only KEEPALIVE and accepted commands feed it";
}

// CAPTURE_STATUS right behind an EXCITE, in the same pass: answered after it, with the run it
// started (it waits for the earlier command's answer, as the configuration commands do).
TEST_F(CommissionFrames, CaptureStatusBehindAnExciteSeesItStarted)
{
    hold_at_rest();
    ASSERT_TRUE(rx(excite(0.5f, 2, 100)));
    ASSERT_TRUE(rx(simple(CAN_CMD_CAPTURE_STATUS)));
    const int32_t mark = hal_fake.tx_count;
    step(3);
    const auto r = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
    ASSERT_EQ(r.size(), 2u);
    EXPECT_EQ(r[0].cmd, CAN_CMD_EXCITE);
    EXPECT_EQ(r[0].reason, SERVO_OK);
    EXPECT_EQ(r[1].cmd, CAN_CMD_CAPTURE_STATUS);
    EXPECT_EQ(r[1].detail, detail_of(RECORDER_IDLE, EXCITE_RUNNING));
}

// ================================================================ EXCITE_CFG

TEST_F(CommissionFrames, ExciteCfgStoresTheLimitsForTheNextExciteAndRefusesBadOnes)
{
    excite_cfg_t def{};
    excite_cfg_default(&def, rate_hz_);
    EXPECT_EQ(g_servo_bg.excite_window_mm, def.window_mm);
    EXPECT_EQ(g_servo_bg.excite_fe_max_mm, def.fe_max_mm);
    EXPECT_EQ(g_servo_bg.rt.excite.window_mm, 5.0f) << "excite_cfg_default's";
    EXPECT_EQ(g_servo_bg.rt.excite.fe_max_mm, 2.0f);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const struct {
        float w, fe;
        servo_err_t reason;
    } bad[] = {{nan, 1.0f, SERVO_E_NOT_FINITE}, {1.0f, std::numeric_limits<float>::infinity(), SERVO_E_NOT_FINITE},
               {0.0f, 1.0f, SERVO_E_RANGE},     {1.0f, 0.0f, SERVO_E_RANGE},
               {-1.0f, 1.0f, SERVO_E_RANGE},    {1.0f, -0.5f, SERVO_E_RANGE}};
    for (const auto &b : bad) {
        EXPECT_EQ(reply_to(excite_cfg(b.w, b.fe)).reason, b.reason) << b.w << " " << b.fe;
        EXPECT_EQ(g_servo_bg.excite_window_mm, def.window_mm);
        EXPECT_EQ(g_servo_bg.excite_fe_max_mm, def.fe_max_mm);
        EXPECT_EQ(g_servo_bg.dirty, 0);
    }
    EXPECT_EQ(reply_to(excite_cfg(0.75f, 0.25f)).reason, SERVO_OK);
    EXPECT_EQ(g_servo_bg.excite_window_mm, 0.75f);
    EXPECT_EQ(g_servo_bg.excite_fe_max_mm, 0.25f);
    EXPECT_EQ(g_servo_bg.rt.excite.window_mm, 0.75f) << "handed over";
    EXPECT_EQ(g_servo_bg.rt.excite.fe_max_mm, 0.25f);
    EXPECT_FALSE(servo_link_config_pending());

    // While a run runs: refused (state), nothing changed; accepted again after it ended.
    hold_at_rest();
    ASSERT_EQ(reply_to(excite(0.5f, 1, 1000)).reason, SERVO_OK);
    ASSERT_EQ(status().excite_state, EXCITE_RUNNING);
    EXPECT_EQ(reply_to(excite_cfg(3.0f, 1.0f)).reason, SERVO_E_STATE);
    EXPECT_EQ(g_servo_bg.excite_window_mm, 0.75f);
    EXPECT_EQ(g_servo_bg.rt.excite.window_mm, 0.75f);
    ASSERT_EQ(reply_to(set_mode(SERVO_STATE_HOLD)).reason, SERVO_OK);
    ASSERT_EQ(status().excite_state, EXCITE_END_ABORTED);
    EXPECT_EQ(reply_to(excite_cfg(3.0f, 1.0f)).reason, SERVO_OK);
    EXPECT_EQ(g_servo_bg.rt.excite.window_mm, 3.0f);
}

// ================================================================ EXCITE

// Refused outside HOLD at rest (state) and with a bad amplitude or length (range); each refusal
// leaves the state, the excitation and the command as they were.
TEST_F(CommissionFrames, ExciteIsRefusedOutsideHoldAtRestAndWithBadArguments)
{
    set_float("host_timeout_s", 0.0f);
    set_float("follow_err_max_mm", 1000.0f);
    set_float("stall_travel_mm", 0.0f);
    // DISABLED.
    EXPECT_EQ(reply_to(excite(1.0f, 2, 10)).reason, SERVO_E_STATE);
    EXPECT_EQ(status().excite_state, EXCITE_IDLE);
    EXPECT_EQ(status().state, SERVO_STATE_DISABLED);
    enable();
    step(2);
    // Bad arguments in HOLD at rest.
    const float lim = servo_get_params()->cmd_limit_v;
    const struct {
        float amp;
        uint16_t bt, bits;
        const char *why;
    } bad[] = {{0.0f, 2, 10, "amp 0"},
               {-1.0f, 2, 10, "amp < 0"},
               {std::nextafter(lim, 2.0f * lim), 2, 10, "amp above cmd_limit_v"},
               {1.0f, 0, 10, "bit_ticks 0"},
               {1.0f, 2, 0, "bits 0"},
               {1.0f, 2, (uint16_t)(EXCITE_BITS_MAX + 1), "bits above EXCITE_BITS_MAX"}};
    for (const auto &b : bad) {
        const float cmd_before = status().cmd_v;
        EXPECT_EQ(reply_to(excite(b.amp, b.bt, b.bits)).reason, SERVO_E_RANGE) << b.why;
        EXPECT_EQ(status().excite_state, EXCITE_IDLE) << b.why;
        EXPECT_EQ(status().state, SERVO_STATE_HOLD) << b.why;
        EXPECT_EQ(status().cmd_v, cmd_before) << b.why << ": no dither";
    }
    // POSITIONING while moving.
    ASSERT_EQ(reply_to(move_to(20.0f)).reason, SERVO_OK);
    ASSERT_EQ(status().state, SERVO_STATE_POSITIONING);
    ASSERT_EQ(status().ref_rest, 0u);
    EXPECT_EQ(reply_to(excite(1.0f, 2, 10)).reason, SERVO_E_STATE);
    EXPECT_EQ(status().excite_state, EXCITE_IDLE);
    // HOLD entered while the profile still brakes: not at rest.
    ASSERT_EQ(reply_to(set_mode(SERVO_STATE_HOLD), 2).reason, SERVO_OK);
    ASSERT_EQ(status().ref_rest, 0u);
    EXPECT_EQ(reply_to(excite(1.0f, 2, 10), 2).reason, SERVO_E_STATE);
    EXPECT_EQ(status().excite_state, EXCITE_IDLE);
    // TRACKING.
    step(500);
    ASSERT_EQ(reply_to(set_tracking(1.0f, 0.25f)).reason, SERVO_OK);
    ASSERT_EQ(reply_to(set_mode(SERVO_STATE_TRACKING)).reason, SERVO_OK);
    ASSERT_EQ(status().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(reply_to(excite(1.0f, 2, 10)).reason, SERVO_E_STATE);
    EXPECT_EQ(status().excite_state, EXCITE_IDLE);
    EXPECT_EQ(status().state, SERVO_STATE_TRACKING);
    // The largest amplitude is taken: (0, cmd_limit_v] is closed above.
    ASSERT_EQ(reply_to(set_mode(SERVO_STATE_HOLD)).reason, SERVO_OK);
    step(500);
    ASSERT_EQ(status().ref_rest, 1u);
    EXPECT_EQ(reply_to(excite(lim, 1, 1)).reason, SERVO_OK);
}

// The run: RUNNING for exactly bits x bit_ticks excited ticks after the tick that takes it, then DONE in HOLD with no fault. The capture
// shows it: the same drive without the EXCITE records the very same ticks up to the start (the
// fake's axis rests on its reference, so the law asks 0 V there), and at the first excited tick the
// applied command is the PRBS's first bit, +-amp exactly (0 + d in float is d).
TEST_F(CommissionFrames, AnExcitationRunsToDoneAndTheCaptureShowsTheDither)
{
    const float amp = 1.25f;
    const uint16_t bit_ticks = 3, bits = 20;
    std::vector<std::vector<recorder_record_t>> runs;
    for (int with = 0; with < 2; ++with) {
        hal_fake_reset();
        servo_init();
        step(1);
        hold_at_rest();
        ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
        step(1);
        if (with != 0) {
            ASSERT_TRUE(rx(excite(amp, bit_ticks, bits)));
            servo_poll(); // the next tick takes it (after its control); the one after is the first excited
            EXPECT_EQ(running_ticks(1000), bit_ticks * bits + 1) << "the taking tick and bits x bit_ticks";
            EXPECT_EQ(status().excite_state, EXCITE_END_DONE);
            EXPECT_EQ(status().state, SERVO_STATE_HOLD);
            EXPECT_EQ(status().faults, 0u);
            EXPECT_EQ(capture_status(), detail_of(RECORDER_TRIGGERED, EXCITE_END_DONE));
        } else {
            servo_poll();
            step(bit_ticks * bits + 3);
        }
        ASSERT_EQ(reply_to(simple(CAN_CMD_REC_STOP), 2).reason, SERVO_OK);
        runs.push_back(records());
    }
    const auto &b = runs[0], &a = runs[1];
    ASSERT_EQ(a.size(), b.size());
    size_t k0 = 0;
    while (k0 < a.size() && std::memcmp(&a[k0], &b[k0], sizeof a[k0]) == 0) {
        ++k0;
    }
    ASSERT_LT(k0, a.size()) << "the excitation changed the capture";
    for (const auto &r : b) {
        ASSERT_EQ(r.cmd_v, 0.0f) << "the premise: at rest on its reference the law asks 0 V";
    }
    excite_t oracle{};
    excite_cfg_t cfg{};
    excite_cfg_default(&cfg, rate_hz_);
    cfg.amp_v = amp;
    cfg.bit_ticks = bit_ticks;
    cfg.bits = bits;
    ASSERT_EQ(excite_start(&oracle, &cfg, 0.0f), SERVO_OK);
    EXPECT_EQ(a[k0].cmd_v, excite_step(&oracle, 0.0f, 0.0f, 0)) << "the PRBS's first bit at record " << k0;
    EXPECT_EQ(std::fabs(a[k0].cmd_v), amp);
    // Records of the run all carry a command the law alone would not give (it gave 0 at rest).
    const size_t n = (size_t)bit_ticks * bits;
    ASSERT_LE(k0 + n, a.size());
    for (size_t k = k0; k < k0 + n; ++k) {
        EXPECT_NE(a[k].cmd_v, 0.0f) << k;
        EXPECT_EQ(a[k].status & 0xFFu, (uint32_t)SERVO_STATE_HOLD) << k;
    }
}

// Each abort path ends a running excitation ABORTED: SET_MODE (the drive stays in HOLD), DISABLE,
// ESTOP, the host watchdog; CAPTURE_STATUS reports it in its excite byte.
TEST_F(CommissionFrames, EachAbortPathEndsTheExcitationAborted)
{
    struct Path {
        const char *name;
        uint16_t state_after;
    };
    const Path paths[] = {{"SET_MODE", SERVO_STATE_HOLD}, {"DISABLE", SERVO_STATE_DISABLED},
                          {"ESTOP", SERVO_STATE_FAULT},   {"watchdog", SERVO_STATE_STOPPING}};
    for (const auto &p : paths) {
        hal_fake_reset();
        servo_init();
        step(1);
        const bool watchdog = std::string(p.name) == "watchdog";
        if (!watchdog) {
            set_float("host_timeout_s", 0.0f);
        }
        enable();
        step(2);
        ASSERT_EQ(reply_to(excite(0.5f, 2, 1000)).reason, SERVO_OK) << p.name;
        ASSERT_EQ(status().excite_state, EXCITE_RUNNING) << p.name;
        if (std::string(p.name) == "SET_MODE") {
            EXPECT_EQ(reply_to(set_mode(SERVO_STATE_HOLD)).reason, SERVO_OK);
        } else if (std::string(p.name) == "DISABLE") {
            EXPECT_EQ(reply_to(simple(CAN_CMD_DISABLE)).reason, SERVO_OK);
        } else if (std::string(p.name) == "ESTOP") {
            EXPECT_EQ(reply_to(simple(CAN_CMD_ESTOP)).reason, SERVO_OK);
        } else {
            const int timeout = g_servo_bg.rt.host_timeout_ticks;
            ASSERT_GT(timeout, 0);
            step(timeout - 4); // the accepted EXCITE fed it 3 ticks ago: still running
            ASSERT_EQ(status().excite_state, EXCITE_RUNNING) << "fed by the accepted EXCITE";
            step(5);
        }
        EXPECT_EQ(status().excite_state, EXCITE_END_ABORTED) << p.name;
        EXPECT_EQ(status().state, p.state_after) << p.name;
        EXPECT_EQ(capture_status() >> 8, (uint16_t)EXCITE_END_ABORTED) << p.name;
    }
}

// The window end: the fake's encoder walks away from the start, a count a tick, and the run ends
// at the first position beyond the window (a count past it), the drive still holding, no fault;
// CAPTURE_STATUS says WINDOW. The following end likewise with a following-error limit below it.
TEST_F(CommissionFrames, LeavingTheWindowOrTheFollowingLimitEndsTheRunInHold)
{
    hold_at_rest();
    const float mm = servo_get_params()->enc_mm_per_count;
    const int window_counts = 12;
    // Half a count past 12 counts: the 13th count is the first outside.
    ASSERT_EQ(reply_to(excite_cfg(((float)window_counts + 0.5f) * mm, 100.0f * mm)).reason, SERVO_OK);
    const int32_t start = hal_fake.enc_counts;
    ASSERT_EQ(reply_to(excite(0.25f, 1, 5000)).reason, SERVO_OK);
    int ended_at = -1;
    for (int c = 1; c <= 3 * window_counts && ended_at < 0; ++c) {
        hal_fake.enc_counts = start + c;
        step(1);
        if (status().excite_state != EXCITE_RUNNING) {
            ended_at = c;
        }
    }
    EXPECT_EQ(ended_at, window_counts + 1);
    EXPECT_EQ(status().excite_state, EXCITE_END_WINDOW);
    EXPECT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_EQ(status().faults, 0u);
    EXPECT_EQ(capture_status(), detail_of(RECORDER_IDLE, EXCITE_END_WINDOW));

    // Following: window wide, fe_max 4.5 counts: the 5th count of error ends it.
    hal_fake.enc_counts = start;
    step(3);
    ASSERT_EQ(reply_to(excite_cfg(1000.0f * mm, 4.5f * mm)).reason, SERVO_OK);
    ASSERT_EQ(reply_to(excite(0.25f, 1, 5000)).reason, SERVO_OK);
    ended_at = -1;
    for (int c = 1; c <= 20 && ended_at < 0; ++c) {
        hal_fake.enc_counts = start - c;
        step(1);
        if (status().excite_state != EXCITE_RUNNING) {
            ended_at = c;
        }
    }
    EXPECT_EQ(ended_at, 5);
    EXPECT_EQ(status().excite_state, EXCITE_END_FOLLOWING);
    EXPECT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_EQ(status().faults, 0u);
}

// The saturation end, and that excite_step is told whether the PREVIOUS tick's command was
// clamped. On the fake's axis (it does not move) the HOLD loop takes the dither for a disturbance
// and adds to it, so with amp = cmd_limit_v the first excited tick is exactly at the limit (not
// clamped: 0 + amp = amp) and every later one asks beyond it (clamped). Tick i (0-based) then sees
// i - 1 saturated ticks in a row, and the run ends at the first i with i - 1 > sat_ticks_max:
// RUNNING for sat_ticks_max + 2 excited ticks after the tick that takes it. In HOLD, no fault.
TEST_F(CommissionFrames, ACommandClampedPastTheToleranceEndsTheRunSaturated)
{
    hold_at_rest();
    const float lim = servo_get_params()->cmd_limit_v;
    const int sat_max = g_servo_bg.rt.excite.sat_ticks_max;
    ASSERT_EQ(reply_to(rec_arm(RECORDER_TRIG_NOW, 0, 0, 1, 0.0f), 1).reason, SERVO_OK);
    step(1);
    ASSERT_TRUE(rx(excite(lim, 1000, 10)));
    servo_poll();
    EXPECT_EQ(running_ticks(100), sat_max + 3) << "the taking tick (its control ran first) and sat_max + 2 excited";
    EXPECT_EQ(status().excite_state, EXCITE_END_SATURATION);
    EXPECT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_EQ(status().faults, 0u);
    ASSERT_EQ(reply_to(simple(CAN_CMD_REC_STOP), 2).reason, SERVO_OK);
    const auto recs = records();
    size_t k0 = 0;
    while (k0 < recs.size() && recs[k0].cmd_v == 0.0f) {
        ++k0;
    }
    ASSERT_LT(k0 + (size_t)sat_max + 2, recs.size());
    // The premise: every excited tick at the limit, the same side (one PRBS bit of 1000 ticks).
    for (size_t k = k0; k < k0 + (size_t)sat_max + 2; ++k) {
        EXPECT_EQ(std::fabs(recs[k].cmd_v), lim) << k;
        EXPECT_EQ(recs[k].cmd_v, recs[k0].cmd_v) << k;
    }
}

// ================================================================ preemption

// A REC_ARM whose pass the interrupt preempts at any point: answered once, OK, and the interrupt
// takes that arm whole (its distinct decimation), never a torn or a stale request.
TEST_F(CommissionFrames, ARecArmIsTakenWholeWhereverThePassIsPreempted)
{
    int covered = 0;
    for (int at = 1; at < 40; ++at) {
        const uint16_t dec = (uint16_t)(at + 1);
        const int32_t mark = hal_fake.tx_count;
        ASSERT_TRUE(rx(rec_arm(RECORDER_TRIG_FAULT, 0, (uint16_t)(at % 100), dec, 0.0f)));
        const int points = poll_preempted_at(at);
        step(2);
        const auto r = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
        ASSERT_EQ(r.size(), 1u) << "point " << at;
        EXPECT_EQ(r[0].reason, SERVO_OK) << "point " << at;
        ASSERT_EQ(recorder_state(rec_), RECORDER_ARMED) << "point " << at;
        EXPECT_EQ(rec_->run.decimation, dec) << "preempted at point " << at << " of " << points;
        EXPECT_EQ(rec_->run.pre, RECORDER_CAPACITY * (at % 100) / 100) << "point " << at;
        ASSERT_EQ(reply_to(simple(CAN_CMD_REC_STOP), 2).reason, SERVO_OK);
        if (at <= points) {
            ++covered;
        }
    }
    EXPECT_GT(covered, 3);
}

// EXCITE_CFG then EXCITE in one pass, the interrupt at any point of it: the run starts with that
// EXCITE_CFG's window (distinct each time), never the one before: it ends at the first count past
// it. The configuration reaches the interrupt before the command (servo_bg_to_isr waits for it).
TEST_F(CommissionFrames, AnExciteUsesTheExciteCfgSentBeforeItWhereverThePassIsPreempted)
{
    hold_at_rest();
    const float mm = servo_get_params()->enc_mm_per_count;
    const int32_t start = hal_fake.enc_counts;
    int covered = 0;
    for (int at = 1; at < 40; ++at) {
        const int window_counts = 2 + (at % 7);
        ASSERT_TRUE(rx(excite_cfg(((float)window_counts + 0.5f) * mm, 1000.0f * mm)));
        ASSERT_TRUE(rx(excite(0.25f, 1, 5000)));
        const int32_t mark = hal_fake.tx_count;
        const int points = poll_preempted_at(at);
        step(4);
        const auto r = replies(std::vector<hal_can_frame_t>(hal_fake.tx + mark, hal_fake.tx + hal_fake.tx_count));
        ASSERT_EQ(r.size(), 2u) << "point " << at;
        EXPECT_EQ(r[0].cmd, CAN_CMD_EXCITE_CFG);
        EXPECT_EQ(r[0].reason, SERVO_OK) << "point " << at;
        EXPECT_EQ(r[1].cmd, CAN_CMD_EXCITE);
        EXPECT_EQ(r[1].reason, SERVO_OK) << "point " << at;
        ASSERT_EQ(status().excite_state, EXCITE_RUNNING) << "point " << at;
        int ended_at = -1;
        for (int c = 1; c <= 20 && ended_at < 0; ++c) {
            hal_fake.enc_counts = start + c;
            step(1);
            if (status().excite_state != EXCITE_RUNNING) {
                ended_at = c;
            }
        }
        EXPECT_EQ(ended_at, window_counts + 1) << "preempted at point " << at << " of " << points;
        EXPECT_EQ(status().excite_state, EXCITE_END_WINDOW);
        hal_fake.enc_counts = start;
        step(2);
        ASSERT_EQ(status().state, SERVO_STATE_HOLD);
        if (at <= points) {
            ++covered;
        }
    }
    EXPECT_GT(covered, 3);
}

} // namespace
