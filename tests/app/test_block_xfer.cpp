// SPDX-License-Identifier: MIT
// The block upload's drive side (block_xfer) against a small reference host written here (not
// servoctl's: that one is tested against block_xfer in test_servoctl_upload.cpp), over a bus
// that can drop, duplicate or refuse chosen frames. Time is the caller's ticks: one background
// poll per tick, the host counting its silence in the same ticks.
#include <gtest/gtest.h>

#include "recorder_test_util.h"

#include <cstdio>
#include <cstring>
#include <deque>
#include <functional>
#include <vector>

extern "C" {
#include "servo/app/block_xfer.h"
#include "servo/app/can_codec.h"
#include "servo/app/recorder.h"
}

namespace {

constexpr uint16_t kNode = 1;
constexpr uint32_t kDriveTimeoutTicks = 200;

uint32_t g_lcg = 1u;
uint32_t rnd()
{
    g_lcg = g_lcg * 1664525u + 1013904223u;
    return g_lcg;
}

// A capture of `records` records (trigger NOW, decimation 1) with uneven values.
struct Capture {
    std::vector<recorder_record_t> store;
    recorder_t r{};
    explicit Capture(int32_t records)
    {
        store.resize(RECORDER_CAPACITY);
        EXPECT_EQ(recorder_init(&r, store.data(), RECORDER_CAPACITY), SERVO_OK);
        const recorder_config_t cfg = {RECORDER_TRIG_NOW, RECORDER_CH_POS_COUNTS, 0u, 0.0f, 1, records, 0};
        EXPECT_EQ(recorder_arm(&r, &cfg), SERVO_OK);
        for (int32_t k = 0; k < records + 4 && recorder_state(&r) != RECORDER_DONE; ++k) {
            const recorder_record_t x = {(int32_t)rnd(), 0.37f * (float)k, -1.0e-3f * (float)(rnd() % 1000u),
                                         (float)(rnd() % 20001u) * 1.0e-3f - 10.0f, 3.0e-4f * (float)k,
                                         recorder_status((uint16_t)(k % 6), (uint16_t)rnd(), (uint16_t)rnd())};
            recorder_isr_sample(&r, &x);
        }
        EXPECT_EQ(recorder_state(&r), RECORDER_DONE);
    }
    std::vector<uint8_t> bytes() { return apptest::recorder_bytes(&r); }
};

// Any block of words as a source (the 16 kB board's capture size, an empty object, failures).
struct Words {
    std::vector<uint32_t> w;
    servo_err_t open_err = SERVO_OK;
    int32_t fail_read_at = -1; // the read that covers this word fails (SERVO_E_STATE)
    int reads = 0;
    static servo_err_t open(const block_xfer_source_t *src, int32_t *words, uint32_t *crc)
    {
        auto *s = static_cast<Words *>(src->ctx);
        if (s->open_err != SERVO_OK) {
            return s->open_err;
        }
        *words = (int32_t)s->w.size();
        *crc = recorder_crc32_words(0u, s->w.data(), (int32_t)s->w.size());
        return SERVO_OK;
    }
    static servo_err_t read(const block_xfer_source_t *src, int32_t off, uint32_t *dst, int32_t n)
    {
        auto *s = static_cast<Words *>(src->ctx);
        s->reads += 1;
        EXPECT_GE(n, 1);
        EXPECT_LE(n, 3);
        EXPECT_LE((size_t)(off + n), s->w.size());
        if (s->fail_read_at >= off && s->fail_read_at < off + n) {
            return SERVO_E_STATE;
        }
        for (int32_t i = 0; i < n; ++i) {
            dst[i] = s->w[(size_t)(off + i)];
        }
        return SERVO_OK;
    }
    block_xfer_source_t source() { return {open, read, nullptr, this}; }
    std::vector<uint8_t> bytes() const
    {
        std::vector<uint8_t> b;
        for (uint32_t v : w) {
            for (int i = 0; i < 4; ++i) {
                b.push_back((uint8_t)(v >> (8 * i)));
            }
        }
        return b;
    }
};

uint16_t cmd_of(const hal_can_frame_t &f) { return (uint16_t)(f.id & CAN_CODEC_CMD_MASK); }

// The drive's background as far as the upload goes, and the bus between it and the host.
struct Net {
    block_xfer_t x{};
    uint32_t now = 1000;
    int32_t max_per_poll = 8;
    std::deque<hal_can_frame_t> to_host;
    int drive_frames = 0, host_frames = 0, segs_sent = 0;
    // Chosen frames: by the index of the drive's (or host's) frame on the bus, 0-based.
    std::function<bool(int, const hal_can_frame_t &)> drop_drive = [](int, const hal_can_frame_t &) { return false; };
    std::function<bool(int, const hal_can_frame_t &)> dup_drive = [](int, const hal_can_frame_t &) { return false; };
    std::function<bool(int, const hal_can_frame_t &)> drop_host = [](int, const hal_can_frame_t &) { return false; };
    std::function<bool()> controller_full = [] { return false; };
    std::vector<can_reply_t> replies;   // every REPLY the drive sent
    std::vector<can_upload_t> host_log; // every UPLOAD the host sent
    std::vector<hal_can_frame_t> drive_log;

    Net() { EXPECT_EQ(block_xfer_init(&x, kDriveTimeoutTicks), SERVO_OK); }

    void drive_out(const hal_can_frame_t &f)
    {
        const int i = drive_frames++;
        drive_log.push_back(f);
        if (cmd_of(f) == CAN_CMD_REPLY) {
            can_reply_t r;
            can_codec_decode_reply(&f, &r);
            replies.push_back(r);
        }
        if (drop_drive(i, f)) {
            return;
        }
        to_host.push_back(f);
        if (dup_drive(i, f)) {
            to_host.push_back(f);
        }
    }
    void reply(servo_err_t reason, uint16_t detail)
    {
        const can_reply_t r = {CAN_CMD_UPLOAD, (uint16_t)reason, detail, 0u};
        hal_can_frame_t f;
        can_codec_encode_reply(kNode, &r, &f);
        drive_out(f);
    }
    static bool send_cb(void *ctx, const hal_can_frame_t *f)
    {
        auto *n = static_cast<Net *>(ctx);
        if (n->controller_full()) {
            return false;
        }
        n->segs_sent += 1;
        n->drive_out(*f);
        return true;
    }
    // The host's frame on the bus, and the drive's answer to it (as the background would).
    void host_send(const can_upload_t &u)
    {
        can_cmd_t c{};
        c.cmd = CAN_CMD_UPLOAD;
        c.up = u;
        hal_can_frame_t f;
        can_codec_encode_cmd(kNode, &c, &f);
        const int i = host_frames++;
        host_log.push_back(u);
        if (drop_host(i, f)) {
            return;
        }
        can_cmd_t d;
        ASSERT_EQ(can_codec_decode(&f, &d), SERVO_OK);
        block_xfer_answer_t a;
        switch (block_xfer_command(&x, kNode, &d.up, now, &a)) {
        case BLOCK_XFER_ANS_REPLY: reply(a.reason, a.detail); break;
        case BLOCK_XFER_ANS_FRAME: drive_out(a.frame); break;
        default: break;
        }
    }
    // One background poll.
    void tick()
    {
        now += 1;
        const servo_err_t err = block_xfer_poll(&x, kNode, now, max_per_poll, send_cb, this);
        if (err != SERVO_OK) {
            reply(err, BLOCK_XFER_IDLE);
        }
    }
    // The next frame to the host within `ticks` polls.
    bool recv(hal_can_frame_t *f, int ticks)
    {
        for (int i = 0; to_host.empty() && i < ticks; ++i) {
            tick();
        }
        if (to_host.empty()) {
            return false;
        }
        *f = to_host.front();
        to_host.pop_front();
        return true;
    }
};

can_upload_t req(uint16_t cs, uint16_t object = 0, uint16_t blksize = 0, uint16_t ackseq = 0, uint16_t block = 0,
                 uint16_t reason = 0)
{
    return {cs, object, blksize, ackseq, block, reason};
}

// The reference host: CiA 301's client shape. Acknowledges a block when its last sequence
// number (or the object's last segment) came, or after `silence` ticks without a frame; with
// nothing at all after a request, repeats the request.
struct Upload {
    bool ok = false;
    servo_err_t reason = SERVO_OK; // the refusal or abort
    can_upload_info_t info{}, end{};
    std::vector<uint8_t> bytes;
    int acks = 0, resumes = 0, repeats = 0;
};

Upload upload(Net &n, uint16_t object, uint16_t blksize, int silence = 20, int max_repeats = 4)
{
    Upload u;
    hal_can_frame_t f;
    n.host_send(req(CAN_UPLOAD_INITIATE, object, blksize));
    for (;;) {
        if (!n.recv(&f, silence)) {
            u.reason = SERVO_E_TIMEOUT;
            return u;
        }
        if (cmd_of(f) == CAN_CMD_REPLY) {
            can_reply_t r;
            can_codec_decode_reply(&f, &r);
            if (r.cmd == CAN_CMD_UPLOAD) {
                u.reason = (servo_err_t)r.reason;
                return u;
            }
        } else if (cmd_of(f) == CAN_CMD_UPLOAD_INFO) {
            can_codec_decode_upload_info(&f, &u.info);
            break;
        }
    }
    const int32_t segs = block_xfer_segments((int32_t)u.info.words);
    std::vector<uint8_t> data((size_t)segs * CAN_UPLOAD_SEG_BYTES);
    int32_t pos = 0;
    uint16_t block = 0;
    can_upload_t last = req(CAN_UPLOAD_START);
    n.host_send(last);
    int repeats = 0;
    bool have_end = false;
    while (!have_end) {
        const int32_t count = std::min<int32_t>(blksize, segs - pos);
        int32_t expected = 1;
        bool heard = false;
        while (n.recv(&f, silence)) {
            if (cmd_of(f) == CAN_CMD_REPLY) {
                can_reply_t r;
                can_codec_decode_reply(&f, &r);
                if (r.cmd == CAN_CMD_UPLOAD && r.reason != 0 && r.detail == BLOCK_XFER_IDLE) {
                    u.reason = (servo_err_t)r.reason; // the drive aborted
                    return u;
                }
                continue; // a refusal of a repeated request: the transfer goes on
            }
            if (cmd_of(f) == CAN_CMD_UPLOAD_INFO) {
                can_codec_decode_upload_info(&f, &u.end);
                if (u.end.end == 1u && pos == segs) {
                    have_end = true;
                    break;
                }
                continue;
            }
            if (cmd_of(f) != CAN_CMD_UPLOAD_SEG || pos == segs) {
                continue;
            }
            heard = true;
            can_upload_seg_t s;
            can_codec_decode_upload_seg(&f, &s);
            if ((int32_t)s.seq == expected) {
                for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
                    data[(size_t)(pos + expected - 1) * CAN_UPLOAD_SEG_BYTES + i] = (uint8_t)s.data[i];
                }
                EXPECT_EQ(s.last, (pos + expected == segs) ? 1u : 0u);
                expected += 1;
            }
            // The block's end came (with a gap or not). Before anything of the block came in
            // order it may be a duplicate of the previous block's end (CAN's double reception):
            // ignored; a block whose first segment is lost is acknowledged with ackseq 0 after
            // the silence that follows it.
            if (((int32_t)s.seq >= count || s.last != 0u) && expected > 1) {
                break;
            }
        }
        if (have_end) {
            break;
        }
        if (!heard) {
            if (++repeats > max_repeats) {
                n.host_send(req(CAN_UPLOAD_ABORT, 0, 0, 0, 0, SERVO_E_TIMEOUT));
                u.reason = SERVO_E_TIMEOUT;
                return u;
            }
            u.repeats += 1;
            n.host_send(last); // nothing came: the request again
            continue;
        }
        repeats = 0;
        const uint16_t ackseq = (uint16_t)(expected - 1);
        u.resumes += (ackseq < count) ? 1 : 0;
        pos += ackseq;
        last = req(CAN_UPLOAD_ACK, 0, blksize, ackseq, block);
        block = (uint16_t)(block + 1u);
        u.acks += 1;
        n.host_send(last);
    }
    EXPECT_EQ(u.end.words, u.info.words);
    EXPECT_EQ(u.end.crc, u.info.crc);
    data.resize((size_t)u.info.words * 4u);
    uint32_t crc = 0u;
    for (uint8_t b : data) {
        const uint16_t b16 = b;
        crc = recorder_crc32_bytes(crc, &b16, 1);
    }
    if (crc != u.info.crc) {
        n.host_send(req(CAN_UPLOAD_ABORT, 0, 0, 0, 0, SERVO_E_CRC));
        u.reason = SERVO_E_CRC;
        return u;
    }
    n.host_send(req(CAN_UPLOAD_END));
    while (n.recv(&f, silence)) {
        can_reply_t r;
        if (cmd_of(f) == CAN_CMD_REPLY) {
            can_codec_decode_reply(&f, &r);
            if (r.cmd == CAN_CMD_UPLOAD) {
                u.reason = (servo_err_t)r.reason;
                u.ok = r.reason == 0;
                break;
            }
        }
    }
    u.bytes = data;
    return u;
}

// Bits of one classic CAN 2.0A data frame of `dlc` bytes: SOF, 11-bit ID, RTR, IDE, r0, DLC,
// data, CRC-15, CRC delimiter, ACK slot and delimiter, 7 EOF bits and the 3-bit intermission;
// with worst-case stuffing, one stuff bit per 4 bits after the first of the 34 + 8 dlc bits
// from SOF to the CRC (the region stuffing applies to).
int32_t can_frame_bits(int32_t dlc, bool worst_stuffing)
{
    const int32_t stuffed_region = 34 + 8 * dlc;
    return stuffed_region + 13 + (worst_stuffing ? (stuffed_region - 1) / 4 : 0);
}

TEST(BlockXfer, FullRecorderCaptureUploadsByteExactWithItsCrc)
{
    Capture cap(RECORDER_CAPACITY);
    Net n;
    block_xfer_source_t src;
    block_xfer_recorder_source(&cap.r, &src);
    ASSERT_EQ(block_xfer_set_source(&n.x, BLOCK_XFER_OBJECT_CAPTURE, &src), SERVO_OK);
    const Upload u = upload(n, BLOCK_XFER_OBJECT_CAPTURE, 127);
    ASSERT_TRUE(u.ok) << servo_err_name(u.reason);
    const std::vector<uint8_t> want = cap.bytes();
    EXPECT_EQ(u.bytes, want);
    recorder_header_t h;
    ASSERT_EQ(recorder_header(&cap.r, &h), SERVO_OK);
    EXPECT_EQ(u.info.words, (uint32_t)h.words);
    EXPECT_EQ(u.info.crc, h.crc);
    EXPECT_EQ(u.info.blksize, 127u);
    EXPECT_EQ(u.resumes, 0);
    EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE);
    // Every segment went out once: ceil(4 words / 7) of them, in ceil(segments / 127) blocks.
    const int32_t segs = block_xfer_segments(h.words);
    EXPECT_EQ(n.segs_sent, segs);
    EXPECT_EQ(u.acks, (segs + 126) / 127);
}

// The frames and the bus time of a full capture at 1 Mbit/s, counted on the frames the drive
// and the reference host put on the bus: 32 kB (host/QEMU: 1365 records, 8190 words) and 16 kB
// (STM32G474, F28379D: 682 records, 4092 words). Printed for docs/can-protocol.md.
TEST(BlockXfer, FramesAndBusTimeOfAFullCaptureAtOneMbit)
{
    struct Case {
        const char *what;
        int32_t words;
        int expect_frames;
    } cases[] = {{"32 kB capture (8190 words)", 8190, 4723}, {"16 kB capture (4092 words)", 4092, 2364}};
    for (const auto &c : cases) {
        Words w;
        for (int32_t i = 0; i < c.words; ++i) {
            w.w.push_back(rnd());
        }
        Net n;
        const block_xfer_source_t src = w.source();
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        const Upload u = upload(n, 0, 127);
        ASSERT_TRUE(u.ok) << c.what;
        EXPECT_EQ(u.bytes, w.bytes());
        const int frames = n.drive_frames + n.host_frames;
        const int32_t segs = block_xfer_segments(c.words);
        const int32_t blocks = (segs + 126) / 127;
        // host: INITIATE, START, one ACK per block, END; drive: INFO, the segments, the end, END's REPLY
        EXPECT_EQ(n.host_frames, 3 + blocks) << c.what;
        EXPECT_EQ(n.drive_frames, 3 + segs) << c.what;
        EXPECT_EQ(frames, c.expect_frames) << c.what;
        const double worst_ms = frames * can_frame_bits(8, true) * 1e-3;  // 1 bit = 1 us
        const double none_ms = frames * can_frame_bits(8, false) * 1e-3;
        std::printf("%s: %d segments in %d blocks of 127, %d frames (%d drive, %d host): "
                    "%.1f ms at 1 Mbit/s with worst-case stuffing (135 bits/frame), %.1f ms without (111 bits); "
                    "payload %.1f kB/s worst case\n",
                    c.what, (int)segs, (int)blocks, frames, n.drive_frames, n.host_frames, worst_ms, none_ms,
                    c.words * 4.0 / worst_ms);
    }
    EXPECT_EQ(can_frame_bits(8, true), 135);
    EXPECT_EQ(can_frame_bits(8, false), 111);
    EXPECT_EQ(can_frame_bits(0, true), 55); // 47 bits + 8 stuff bits: the textbook figure
}

// A lost segment at every position of a block (the first, a middle one, the block's last, which
// the host notices only by silence, and the object's last): the host acknowledges what came in
// order and the drive resends from there; byte-exact every time.
TEST(BlockXfer, ADroppedSegmentAtEveryPositionOfABlockResumesAndCompletes)
{
    Capture cap(60); // 360 words, 1440 bytes: 206 segments, 13 blocks of 16 (the last of 14)
    const std::vector<uint8_t> want = cap.bytes();
    constexpr uint16_t kBlk = 16;
    const int32_t segs = block_xfer_segments(360);
    ASSERT_EQ(segs, 206);
    std::vector<int32_t> targets; // absolute segment index to lose (first transmission only)
    for (int32_t p = 0; p < kBlk; ++p) {
        targets.push_back(kBlk + p); // every position of block 1
    }
    targets.push_back(0);                // the very first
    targets.push_back(12 * kBlk + 5);    // in the last, partial block
    targets.push_back(segs - 1);         // the object's last segment
    for (int32_t t : targets) {
        Net n;
        block_xfer_source_t src;
        block_xfer_recorder_source(&cap.r, &src);
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        // Segment index: the segment's seq and the host's position are not visible on the bus,
        // so count segment frames: the t-th segment frame ever sent is segment t (none resent before it).
        int seg_frames = 0;
        n.drop_drive = [&seg_frames, t](int, const hal_can_frame_t &f) {
            if (cmd_of(f) != CAN_CMD_UPLOAD_SEG) {
                return false;
            }
            return seg_frames++ == t;
        };
        const Upload u = upload(n, 0, kBlk);
        ASSERT_TRUE(u.ok) << "lost segment " << t << ": " << servo_err_name(u.reason);
        EXPECT_EQ(u.bytes, want) << "lost segment " << t;
        // One ACK resumed (ackseq 0 when the block's first was lost), no request was repeated.
        EXPECT_EQ(u.resumes, 1) << "lost segment " << t;
        EXPECT_EQ(u.repeats, 0) << "lost segment " << t;
        // The drive resent from the lost one: one block's remainder more than the object.
        const int32_t in_block = t % kBlk;
        const int32_t block_len = std::min<int32_t>(kBlk, segs - (t - in_block));
        EXPECT_EQ(n.segs_sent, segs + (block_len - in_block)) << "lost segment " << t;
        // and the ACK that resumed carried the last sequence number received in order.
        bool found = false;
        for (const auto &h : n.host_log) {
            found = found || (h.cs == CAN_UPLOAD_ACK && h.ackseq == in_block && h.block == t / kBlk);
        }
        EXPECT_TRUE(found) << "lost segment " << t;
    }
}

// Host frames lost (START, an ACK, the last ACK, END's answer path) and the drive's INFO end:
// the host repeats its request after silence and the drive answers the repetition again.
TEST(BlockXfer, LostControlFramesAreRepeatedAndTheUploadCompletes)
{
    Capture cap(30); // 180 words, 720 bytes, 103 segments: 7 blocks of 16
    const std::vector<uint8_t> want = cap.bytes();
    struct Loss {
        const char *what;
        bool host;
        std::function<bool(const hal_can_frame_t &, int &)> pick;
    };
    const std::vector<Loss> losses = {
        {"START", true,
         [](const hal_can_frame_t &f, int &k) { return f.data[0] == CAN_UPLOAD_START && k++ == 0; }},
        {"the ACK of block 2", true,
         [](const hal_can_frame_t &f, int &) { return f.data[0] == CAN_UPLOAD_ACK && f.data[4] == 2; }},
        {"the last ACK", true,
         [](const hal_can_frame_t &f, int &k) { return f.data[0] == CAN_UPLOAD_ACK && f.data[4] == 6 && k++ == 0; }},
        {"the end (UPLOAD_INFO end 1)", false,
         [](const hal_can_frame_t &f, int &k) {
             return cmd_of(f) == CAN_CMD_UPLOAD_INFO && (f.data[0] & 0x80) != 0 && k++ == 0;
         }},
        {"every segment of block 3, once", false,
         [](const hal_can_frame_t &f, int &k) {
             return cmd_of(f) == CAN_CMD_UPLOAD_SEG && k++ / 16 == 3;
         }},
    };
    for (const auto &l : losses) {
        Net n;
        block_xfer_source_t src;
        block_xfer_recorder_source(&cap.r, &src);
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        int k = 0;
        bool dropped_ack2 = false;
        auto pick = [&](int, const hal_can_frame_t &f) {
            if (std::string(l.what) == "the ACK of block 2") { // only its first transmission
                if (l.pick(f, k) && !dropped_ack2) {
                    dropped_ack2 = true;
                    return true;
                }
                return false;
            }
            return l.pick(f, k);
        };
        if (l.host) {
            n.drop_host = pick;
        } else {
            n.drop_drive = pick;
        }
        const Upload u = upload(n, 0, 16);
        ASSERT_TRUE(u.ok) << l.what << ": " << servo_err_name(u.reason);
        EXPECT_EQ(u.bytes, want) << l.what;
        EXPECT_GE(u.repeats, 1) << l.what;
        EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE) << l.what;
    }
}

// A duplicated segment is taken once; a duplicated START or ACK (the host repeating a request
// the drive had taken) sends that block again, which the host takes in order.
TEST(BlockXfer, DuplicatedFramesChangeNothingInTheResult)
{
    Capture cap(30);
    const std::vector<uint8_t> want = cap.bytes();
    for (int variant = 0; variant < 3; ++variant) {
        Net n;
        block_xfer_source_t src;
        block_xfer_recorder_source(&cap.r, &src);
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        int segs_seen = 0;
        if (variant == 0) { // every 5th segment arrives twice
            n.dup_drive = [&](int, const hal_can_frame_t &f) {
                return cmd_of(f) == CAN_CMD_UPLOAD_SEG && (segs_seen++ % 5) == 0;
            };
        }
        Upload u;
        if (variant == 0) {
            u = upload(n, 0, 16);
        } else {
            // The host sends its request twice, back to back: START (variant 1) or the ACK of block 1 (2).
            int k = 0;
            n.drop_host = [&, variant](int, const hal_can_frame_t &f) {
                const bool pick = (variant == 1) ? f.data[0] == CAN_UPLOAD_START
                                                 : (f.data[0] == CAN_UPLOAD_ACK && f.data[4] == 1);
                if (pick && k++ == 0) {
                    // deliver it now, and once more right after: a duplicate on the bus
                    can_cmd_t d;
                    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_OK);
                    block_xfer_answer_t a;
                    EXPECT_EQ(block_xfer_command(&n.x, kNode, &d.up, n.now, &a), BLOCK_XFER_ANS_NONE);
                }
                return false;
            };
            u = upload(n, 0, 16);
        }
        ASSERT_TRUE(u.ok) << "variant " << variant << ": " << servo_err_name(u.reason);
        EXPECT_EQ(u.bytes, want) << "variant " << variant;
        EXPECT_EQ(u.resumes, 0) << "variant " << variant;
    }
}

// The host acknowledges before the block is all sent (a shorter ACK), and changes the block size.
TEST(BlockXfer, AnEarlyAckAndANewBlockSizeAreTaken)
{
    Words w;
    for (int i = 0; i < 100; ++i) {
        w.w.push_back(rnd());
    }
    Net n;
    const block_xfer_source_t src = w.source();
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    n.max_per_poll = 3;
    n.host_send(req(CAN_UPLOAD_INITIATE, 0, 20));
    n.host_send(req(CAN_UPLOAD_START));
    n.tick(); // 3 segments out
    EXPECT_EQ(n.segs_sent, 3);
    EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_SENDING);
    n.host_send(req(CAN_UPLOAD_ACK, 0, 20, 4, 0)); // more than sent: refused
    EXPECT_EQ(n.replies.back().reason, SERVO_E_SEQUENCE);
    EXPECT_EQ(n.replies.back().detail, BLOCK_XFER_SENDING);
    n.host_send(req(CAN_UPLOAD_ACK, 0, 5, 2, 0)); // 2 of the 3 taken, next blocks of 5
    n.to_host.clear();
    n.segs_sent = 0;
    for (int i = 0; i < 3; ++i) {
        n.tick();
    }
    EXPECT_EQ(n.segs_sent, 5);
    EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_WAIT_ACK);
    // the new block starts at segment 2, seq 1
    can_upload_seg_t s;
    can_codec_decode_upload_seg(&n.to_host.front(), &s);
    EXPECT_EQ(s.seq, 1u);
    const std::vector<uint8_t> b = w.bytes();
    for (int i = 0; i < 7; ++i) {
        EXPECT_EQ(s.data[i], b[14 + i]);
    }
}

TEST(BlockXfer, AbortFromTheHostEndsTheTransferAndANewOneWorks)
{
    Capture cap(30);
    Net n;
    block_xfer_source_t src;
    block_xfer_recorder_source(&cap.r, &src);
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    n.host_send(req(CAN_UPLOAD_INITIATE, 0, 16));
    n.host_send(req(CAN_UPLOAD_START));
    for (int i = 0; i < 3; ++i) {
        n.tick();
    }
    ASSERT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_WAIT_ACK);
    n.host_send(req(CAN_UPLOAD_ABORT, 0, 0, 0, 0, SERVO_E_CRC));
    EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE);
    ASSERT_FALSE(n.replies.empty());
    EXPECT_EQ(n.replies.back().reason, SERVO_OK);
    EXPECT_EQ(n.replies.back().detail, BLOCK_XFER_IDLE);
    n.host_send(req(CAN_UPLOAD_ACK, 0, 16, 16, 0));
    EXPECT_EQ(n.replies.back().reason, SERVO_E_STATE) << "no transfer after the abort";
    const int before = n.segs_sent;
    for (int i = 0; i < 10; ++i) {
        n.tick();
    }
    EXPECT_EQ(n.segs_sent, before) << "nothing sent after the abort";
    n.to_host.clear();
    const Upload u = upload(n, 0, 16);
    ASSERT_TRUE(u.ok);
    EXPECT_EQ(u.bytes, cap.bytes());
}

// The drive aborts by itself when the object becomes unreadable (the recorder re-armed, a read
// refused): a REPLY with the reason and phase idle, which the host reports.
TEST(BlockXfer, AbortFromTheDriveWhenTheSourceFails)
{
    {
        Words w;
        for (int i = 0; i < 100; ++i) {
            w.w.push_back(rnd());
        }
        w.fail_read_at = 50;
        Net n;
        const block_xfer_source_t src = w.source();
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        const Upload u = upload(n, 0, 16);
        EXPECT_FALSE(u.ok);
        EXPECT_EQ(u.reason, SERVO_E_STATE);
        EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE);
        EXPECT_EQ(n.segs_sent, 28) << "segments 0..27 (bytes 0..195) went; 28 covers word 50";
    }
    {
        Capture cap(30);
        Net n;
        block_xfer_source_t src;
        block_xfer_recorder_source(&cap.r, &src);
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        n.host_send(req(CAN_UPLOAD_INITIATE, 0, 16));
        n.host_send(req(CAN_UPLOAD_START));
        n.tick();
        const recorder_config_t cfg = {RECORDER_TRIG_NOW, RECORDER_CH_POS_COUNTS, 0u, 0.0f, 1, 10, 0};
        ASSERT_EQ(recorder_arm(&cap.r, &cfg), SERVO_OK); // a request pending: the read-out is refused
        n.tick();
        EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE);
        ASSERT_FALSE(n.replies.empty());
        EXPECT_EQ(n.replies.back().reason, SERVO_E_BUSY);
        EXPECT_EQ(n.replies.back().detail, BLOCK_XFER_IDLE);
    }
}

TEST(BlockXfer, TheDriveTimesOutAfterItsTicksOfHostSilenceNotBefore)
{
    Capture cap(30);
    for (int phase = 0; phase < 3; ++phase) { // silent after INFO, after a block, after the end
        Net n;
        block_xfer_source_t src;
        block_xfer_recorder_source(&cap.r, &src);
        ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
        n.max_per_poll = 127;
        n.host_send(req(CAN_UPLOAD_INITIATE, 0, 127));
        block_xfer_phase_t expect = BLOCK_XFER_WAIT_START;
        if (phase >= 1) {
            n.host_send(req(CAN_UPLOAD_START));
            n.tick();
            expect = BLOCK_XFER_WAIT_ACK;
        }
        if (phase == 2) {
            n.host_send(req(CAN_UPLOAD_ACK, 0, 127, 103, 0));
            expect = BLOCK_XFER_WAIT_END;
        }
        const uint32_t t0 = n.now;
        while (n.now - t0 < kDriveTimeoutTicks - 1) {
            n.tick();
        }
        EXPECT_EQ(block_xfer_phase(&n.x), expect) << "phase " << phase << ": one tick before the timeout";
        n.tick();
        EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE) << "phase " << phase;
        ASSERT_FALSE(n.replies.empty());
        EXPECT_EQ(n.replies.back().reason, SERVO_E_TIMEOUT);
        EXPECT_EQ(n.replies.back().detail, BLOCK_XFER_IDLE);
    }
}

// Every refusal answers its reason (detail: the phase) and leaves the server as it was, byte
// for byte (the timeout's clock too).
TEST(BlockXfer, RefusalsAnswerTheirReasonAndChangeNothing)
{
    Capture cap(30);
    Net n;
    block_xfer_source_t src;
    block_xfer_recorder_source(&cap.r, &src);
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    auto refused = [&](const can_upload_t &u, servo_err_t why, const char *what) {
        block_xfer_t before;
        std::memcpy(&before, &n.x, sizeof before);
        const size_t replies = n.replies.size();
        n.now += 7;
        n.host_send(u);
        ASSERT_EQ(n.replies.size(), replies + 1) << what;
        EXPECT_EQ(n.replies.back().reason, why) << what;
        EXPECT_EQ(n.replies.back().detail, (uint16_t)before.phase) << what;
        EXPECT_EQ(std::memcmp(&before, &n.x, sizeof before), 0) << what << ": changed the server";
    };
    // Idle.
    refused(req(CAN_UPLOAD_INITIATE, 1, 16), SERVO_E_UNKNOWN, "the parameter set: no source");
    refused(req(CAN_UPLOAD_INITIATE, 2, 16), SERVO_E_UNKNOWN, "no such object");
    refused(req(CAN_UPLOAD_INITIATE, 0, 0), SERVO_E_RANGE, "blksize 0");
    refused(req(CAN_UPLOAD_INITIATE, 0, 128), SERVO_E_RANGE, "blksize 128");
    refused(req(CAN_UPLOAD_START), SERVO_E_STATE, "START while idle");
    refused(req(CAN_UPLOAD_ACK, 0, 16, 0, 0), SERVO_E_STATE, "ACK while idle");
    refused(req(CAN_UPLOAD_END), SERVO_E_STATE, "END while idle");
    // The recorder not readable: running, or a request pending.
    const recorder_config_t trig = {RECORDER_TRIG_FAULT, RECORDER_CH_POS_COUNTS, 0u, 0.0f, 1, 10, 0};
    ASSERT_EQ(recorder_arm(&cap.r, &trig), SERVO_OK);
    refused(req(CAN_UPLOAD_INITIATE, 0, 16), SERVO_E_BUSY, "the recorder's arm pending");
    const recorder_record_t z{};
    recorder_isr_sample(&cap.r, &z);
    ASSERT_EQ(recorder_state(&cap.r), RECORDER_ARMED);
    refused(req(CAN_UPLOAD_INITIATE, 0, 16), SERVO_E_STATE, "the recorder armed");
    ASSERT_EQ(recorder_stop(&cap.r), SERVO_OK);
    recorder_isr_sample(&cap.r, &z);
    ASSERT_EQ(recorder_state(&cap.r), RECORDER_STOPPED);
    // STOPPED is readable (what was recorded: a record or two).
    n.host_send(req(CAN_UPLOAD_INITIATE, 0, 16));
    ASSERT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_WAIT_START);
    n.host_send(req(CAN_UPLOAD_ABORT));
    // A capture of 30 records (103 segments): the refusals while a transfer runs.
    Capture cap2(30);
    block_xfer_recorder_source(&cap2.r, &src);
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    n.host_send(req(CAN_UPLOAD_INITIATE, 0, 16));
    ASSERT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_WAIT_START);
    refused(req(CAN_UPLOAD_INITIATE, 0, 16), SERVO_E_BUSY, "a transfer already running");
    refused(req(CAN_UPLOAD_ACK, 0, 16, 0, 0), SERVO_E_STATE, "ACK before START");
    refused(req(CAN_UPLOAD_END), SERVO_E_STATE, "END before the end");
    n.host_send(req(CAN_UPLOAD_START));
    n.tick();
    ASSERT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_SENDING);
    refused(req(CAN_UPLOAD_ACK, 0, 16, 0, 1), SERVO_E_SEQUENCE, "ACK of a block not sent");
    refused(req(CAN_UPLOAD_ACK, 0, 16, 9, 0), SERVO_E_SEQUENCE, "ackseq past the segments sent");
    refused(req(CAN_UPLOAD_ACK, 0, 0, 0, 0), SERVO_E_RANGE, "ACK with blksize 0");
    refused(req(CAN_UPLOAD_ACK, 0, 128, 0, 0), SERVO_E_RANGE, "ACK with blksize 128");
    n.tick();
    ASSERT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_WAIT_ACK);
    n.host_send(req(CAN_UPLOAD_ACK, 0, 16, 16, 0));
    ASSERT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_SENDING);
    refused(req(CAN_UPLOAD_START), SERVO_E_STATE, "START after block 0");
    refused(req(CAN_UPLOAD_ACK, 0, 16, 15, 0), SERVO_E_SEQUENCE, "an old ACK that is no repetition");
    refused(req(CAN_UPLOAD_INITIATE, 0, 16), SERVO_E_BUSY, "INITIATE while sending");
}

// The host vanishes half way: the drive keeps its block, times out, goes idle, and a new upload
// (a new host) completes byte-exact.
TEST(BlockXfer, ATransferCutHalfWayLeavesTheDriveIdleAfterTheTimeoutAndANewUploadWorks)
{
    Capture cap(RECORDER_CAPACITY);
    Net n;
    block_xfer_source_t src;
    block_xfer_recorder_source(&cap.r, &src);
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    // The host takes half the blocks, then is gone (its frames no longer reach the drive).
    int acks = 0;
    n.drop_host = [&acks](int, const hal_can_frame_t &f) {
        acks += (f.data[0] == CAN_UPLOAD_ACK) ? 1 : 0;
        return acks > 18; // the 19th ACK and everything after it (its ABORT too) never arrive
    };
    const Upload cut = upload(n, 0, 127, 20, 2);
    EXPECT_FALSE(cut.ok);
    EXPECT_NE(block_xfer_phase(&n.x), BLOCK_XFER_IDLE) << "the host's ABORT was lost too";
    for (uint32_t i = 0; i < kDriveTimeoutTicks && block_xfer_phase(&n.x) != BLOCK_XFER_IDLE; ++i) {
        n.tick();
    }
    EXPECT_EQ(block_xfer_phase(&n.x), BLOCK_XFER_IDLE);
    EXPECT_EQ(n.replies.back().reason, SERVO_E_TIMEOUT);
    n.drop_host = [](int, const hal_can_frame_t &) { return false; };
    n.to_host.clear();
    const Upload u = upload(n, 0, 127);
    ASSERT_TRUE(u.ok) << servo_err_name(u.reason);
    EXPECT_EQ(u.bytes, cap.bytes());
}

// A controller that refuses frames (full mailboxes) delays segments, never loses one; at most
// max_frames per poll.
TEST(BlockXfer, AFullControllerDelaysSegmentsAndAPollSendsAtMostItsShare)
{
    Capture cap(30);
    Net n;
    block_xfer_source_t src;
    block_xfer_recorder_source(&cap.r, &src);
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    int calls = 0;
    n.controller_full = [&calls] { return (calls++ % 3) == 2; };
    n.max_per_poll = 4;
    const Upload u = upload(n, 0, 16);
    ASSERT_TRUE(u.ok);
    EXPECT_EQ(u.bytes, cap.bytes());
    EXPECT_EQ(u.resumes, 0);
    EXPECT_EQ(n.segs_sent, block_xfer_segments(180));
    // One poll: at most max_frames.
    Net m;
    ASSERT_EQ(block_xfer_set_source(&m.x, 0, &src), SERVO_OK);
    m.max_per_poll = 4;
    m.host_send(req(CAN_UPLOAD_INITIATE, 0, 16));
    m.host_send(req(CAN_UPLOAD_START));
    m.tick();
    EXPECT_EQ(m.segs_sent, 4);
}

TEST(BlockXfer, AnEmptyObjectEndsAtStart)
{
    Words w; // no words
    Net n;
    const block_xfer_source_t src = w.source();
    ASSERT_EQ(block_xfer_set_source(&n.x, 0, &src), SERVO_OK);
    const Upload u = upload(n, 0, 16);
    ASSERT_TRUE(u.ok);
    EXPECT_EQ(u.info.words, 0u);
    EXPECT_EQ(u.info.crc, 0u); // zlib's crc32 of nothing
    EXPECT_TRUE(u.bytes.empty());
    EXPECT_EQ(n.segs_sent, 0);
    EXPECT_EQ(w.reads, 0);
}

TEST(BlockXfer, SourcesAndArgumentsAreChecked)
{
    block_xfer_t x;
    EXPECT_EQ(block_xfer_init(nullptr, 1), SERVO_E_NULL);
    ASSERT_EQ(block_xfer_init(&x, 5), SERVO_OK);
    Words w;
    w.w = {1, 2, 3};
    const block_xfer_source_t src = w.source();
    EXPECT_EQ(block_xfer_set_source(nullptr, 0, &src), SERVO_E_NULL);
    EXPECT_EQ(block_xfer_set_source(&x, BLOCK_XFER_OBJECTS, &src), SERVO_E_UNKNOWN);
    ASSERT_EQ(block_xfer_set_source(&x, BLOCK_XFER_OBJECT_PARAMS, &src), SERVO_OK);
    block_xfer_answer_t a;
    const can_upload_t init = req(CAN_UPLOAD_INITIATE, BLOCK_XFER_OBJECT_PARAMS, 4);
    ASSERT_EQ(block_xfer_command(&x, 1, &init, 0, &a), BLOCK_XFER_ANS_FRAME);
    can_upload_info_t info;
    can_codec_decode_upload_info(&a.frame, &info);
    EXPECT_EQ(a.frame.id, can_codec_id(1, CAN_CMD_UPLOAD_INFO));
    EXPECT_EQ(info.words, 3u);
    EXPECT_EQ(info.blksize, 4u);
    EXPECT_EQ(info.end, 0u);
    EXPECT_EQ(block_xfer_set_source(&x, BLOCK_XFER_OBJECT_PARAMS, nullptr), SERVO_E_BUSY) << "while it runs";
    const can_upload_t ab = req(CAN_UPLOAD_ABORT);
    EXPECT_EQ(block_xfer_command(&x, 1, &ab, 0, &a), BLOCK_XFER_ANS_REPLY);
    EXPECT_EQ(block_xfer_set_source(&x, BLOCK_XFER_OBJECT_PARAMS, nullptr), SERVO_OK);
    EXPECT_EQ(block_xfer_command(&x, 1, &init, 0, &a), BLOCK_XFER_ANS_REPLY);
    EXPECT_EQ(a.reason, SERVO_E_UNKNOWN);
    w.open_err = SERVO_E_NVM;
    ASSERT_EQ(block_xfer_set_source(&x, 0, &src), SERVO_OK);
    const can_upload_t init0 = req(CAN_UPLOAD_INITIATE, 0, 4);
    EXPECT_EQ(block_xfer_command(&x, 1, &init0, 0, &a), BLOCK_XFER_ANS_REPLY);
    EXPECT_EQ(a.reason, SERVO_E_NVM) << "the source's own refusal";
    EXPECT_EQ(block_xfer_segments(0), 0);
    EXPECT_EQ(block_xfer_segments(1), 1);
    EXPECT_EQ(block_xfer_segments(7), 4);
    EXPECT_EQ(block_xfer_segments(8190), 4680);
    EXPECT_EQ(block_xfer_segments(4092), 2339);
}

} // namespace
