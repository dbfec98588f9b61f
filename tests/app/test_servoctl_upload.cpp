// SPDX-License-Identifier: MIT
// servoctl's upload client (host_sim/servoctl/upload.c) against the drive's block_xfer in
// process, over a fake transport that can drop, corrupt or silence chosen frames: the capture
// arrives byte-exact through lost segments, a lost ACK and a lost end; a drive's abort, silence
// and a CRC mismatch are clear errors; and `servoctl upload --object capture --out FILE` writes
// the capture's bytes. One background poll per simulated millisecond.
#include <gtest/gtest.h>

#include "recorder_test_util.h"

#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" {
#include "servo/app/block_xfer.h"
#include "servo/app/can_codec.h"
#include "servo/app/recorder.h"
#include "servoctl.h"
#include "servoctl_internal.h"
}

namespace {

constexpr uint16_t kNode = 1;
constexpr int64_t kTickUs = 1000;

struct Capture {
    std::vector<recorder_record_t> store;
    recorder_t r{};
    explicit Capture(int32_t records)
    {
        store.resize(RECORDER_CAPACITY);
        EXPECT_EQ(recorder_init(&r, store.data(), RECORDER_CAPACITY), SERVO_OK);
        const recorder_config_t cfg = {RECORDER_TRIG_NOW, RECORDER_CH_POS_COUNTS, 0u, 0.0f, 1, records, 0};
        EXPECT_EQ(recorder_arm(&r, &cfg), SERVO_OK);
        uint32_t lcg = 7u;
        for (int32_t k = 0; k < records + 4 && recorder_state(&r) != RECORDER_DONE; ++k) {
            lcg = lcg * 1664525u + 1013904223u;
            const recorder_record_t x = {(int32_t)lcg, 0.25f * (float)k, -0.001f * (float)(lcg % 977u),
                                         0.5f, 1e-4f * (float)k, recorder_status(1, (uint16_t)k, 0)};
            recorder_isr_sample(&r, &x);
        }
        EXPECT_EQ(recorder_state(&r), RECORDER_DONE);
    }
    std::vector<uint8_t> bytes() { return apptest::recorder_bytes(&r); }
};

// The drive's background as far as the upload goes, as servoctl's transport.
struct Drive {
    block_xfer_t x{};
    uint32_t tick = 0;
    std::deque<hal_can_frame_t> to_host;
    int drive_frames = 0, seg_frames = 0;
    std::vector<can_upload_t> from_host; // every UPLOAD that reached the drive
    // Chosen frames: the drive's by their index among its segment frames (-1 for others).
    std::function<bool(int seg, const hal_can_frame_t &)> drop_drive = [](int, const hal_can_frame_t &) { return false; };
    std::function<void(int seg, hal_can_frame_t &)> corrupt = [](int, hal_can_frame_t &) {};
    std::function<bool(const can_upload_t &)> drop_host = [](const can_upload_t &) { return false; };

    explicit Drive(recorder_t *r)
    {
        EXPECT_EQ(block_xfer_init(&x, 3000), SERVO_OK); // 3 s: longer than servoctl's 1 s and its repeats
        block_xfer_source_t src;
        block_xfer_recorder_source(r, &src);
        EXPECT_EQ(block_xfer_set_source(&x, BLOCK_XFER_OBJECT_CAPTURE, &src), SERVO_OK);
    }
    void out(hal_can_frame_t f)
    {
        drive_frames += 1;
        const bool seg = (f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_UPLOAD_SEG;
        const int k = seg ? seg_frames++ : -1;
        if (drop_drive(k, f)) {
            return;
        }
        if (seg) {
            corrupt(k, f);
        }
        to_host.push_back(f);
    }
    void reply(servo_err_t reason, uint16_t detail)
    {
        const can_reply_t r = {CAN_CMD_UPLOAD, (uint16_t)reason, detail, 0u};
        hal_can_frame_t f;
        can_codec_encode_reply(kNode, &r, &f);
        out(f);
    }
    static bool take(void *ctx, const hal_can_frame_t *f)
    {
        static_cast<Drive *>(ctx)->out(*f);
        return true;
    }
    void poll()
    {
        tick += 1;
        const servo_err_t err = block_xfer_poll(&x, kNode, tick, 8, take, this);
        if (err != SERVO_OK) {
            reply(err, BLOCK_XFER_IDLE);
        }
    }
    static bool send(void *ctx, const hal_can_frame_t *f)
    {
        auto *d = static_cast<Drive *>(ctx);
        can_cmd_t c;
        if (can_codec_decode(f, &c) != SERVO_OK || c.cmd != CAN_CMD_UPLOAD) {
            return true; // KEEPALIVE and the like: not the upload's
        }
        if (d->drop_host(c.up)) {
            return true;
        }
        d->from_host.push_back(c.up);
        block_xfer_answer_t a;
        switch (block_xfer_command(&d->x, kNode, &c.up, d->tick, &a)) {
        case BLOCK_XFER_ANS_REPLY: d->reply(a.reason, a.detail); break;
        case BLOCK_XFER_ANS_FRAME: d->out(a.frame); break;
        default: break;
        }
        return true;
    }
    static int recv(void *ctx, hal_can_frame_t *f, int timeout_ms)
    {
        auto *d = static_cast<Drive *>(ctx);
        for (int i = 0; d->to_host.empty() && i < timeout_ms; ++i) {
            d->poll();
        }
        if (d->to_host.empty()) {
            return 0;
        }
        *f = d->to_host.front();
        d->to_host.pop_front();
        return 1;
    }
    static int64_t now_us(void *ctx) { return (int64_t)static_cast<Drive *>(ctx)->tick * kTickUs; }
    servoctl_io_t io() { return {this, send, recv, now_us}; }
    static int connect(void *ctx, const char *, uint16_t, servoctl_io_t *io, FILE *)
    {
        *io = static_cast<Drive *>(ctx)->io();
        return SERVOCTL_EXIT_OK;
    }
};

std::string slurp(FILE *f)
{
    std::string s;
    std::rewind(f);
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
        s.append(buf, n);
    }
    return s;
}

// servoctl_upload on a session over d; err receives the messages.
struct Client {
    FILE *out = std::tmpfile(), *err = std::tmpfile();
    servoctl_env_t env{};
    servoctl_io_t io{};
    servoctl_session_t s{};
    explicit Client(Drive &d)
    {
        env.out = out;
        env.err = err;
        io = d.io();
        s.io = &io;
        s.env = &env;
        s.iface = "fake0";
        s.node = kNode;
        s.timeout_us = 100000; // 0.1 s of silence ends a block
    }
    ~Client()
    {
        std::fclose(out);
        std::fclose(err);
    }
    std::string errors() { return slurp(err); }
};

std::vector<uint8_t> got(const servoctl_upload_t &st) { return std::vector<uint8_t>(st.data, st.data + st.bytes); }

TEST(ServoctlUpload, AFullCaptureArrivesByteExact)
{
    Capture cap(RECORDER_CAPACITY);
    Drive d(&cap.r);
    Client c(d);
    servoctl_upload_t st;
    ASSERT_EQ(servoctl_upload(&c.s, BLOCK_OBJECT_CAPTURE, 127, &st), SERVOCTL_EXIT_OK) << c.errors();
    EXPECT_EQ(got(st), cap.bytes());
    recorder_header_t h;
    ASSERT_EQ(recorder_header(&cap.r, &h), SERVO_OK);
    EXPECT_EQ(st.words, (uint32_t)h.words);
    EXPECT_EQ(st.crc, h.crc);
    EXPECT_EQ(st.resumes, 0);
    EXPECT_EQ(st.repeats, 0);
    EXPECT_EQ(st.blocks, (block_xfer_segments(h.words) + 126) / 127);
    EXPECT_EQ(block_xfer_phase(&d.x), BLOCK_XFER_IDLE) << "END taken";
    free(st.data);
}

// A lossy bus: segments lost at chosen places (first, middle and last of a block, the object's
// last), an ACK lost, the end lost. Every loss recovers and the bytes are exact.
TEST(ServoctlUpload, LostFramesAreResumedAndTheCaptureArrivesByteExact)
{
    Capture cap(200); // 1200 words, 4800 bytes: 686 segments, 22 blocks of 32
    const std::vector<uint8_t> want = cap.bytes();
    const int32_t segs = block_xfer_segments(1200);
    ASSERT_EQ(segs, 686);
    struct Case {
        const char *what;
        std::vector<int> lost_segs; // by their index among the segment frames sent
        int lose_ack_of_block;      // -1: none
        bool lose_end;
        int resumes, repeats;
    };
    const std::vector<Case> cases = {
        {"a block's first segment", {64}, -1, false, 1, 0},
        {"a middle segment", {64 + 13}, -1, false, 1, 0},
        {"a block's last segment", {64 + 31}, -1, false, 1, 0},
        {"the object's last segment", {segs - 1}, -1, false, 1, 0},
        {"three in three blocks", {5, 40, 300}, -1, false, 3, 0},
        {"the ACK of block 4", {}, 4, false, 0, 1},
        {"the end", {}, -1, true, 0, 1},
    };
    for (const auto &k : cases) {
        Drive d(&cap.r);
        d.drop_drive = [&k](int seg, const hal_can_frame_t &) {
            for (int l : k.lost_segs) {
                if (seg >= 0 && l == seg) {
                    return true;
                }
            }
            return false;
        };
        bool end_lost = false;
        if (k.lose_end) {
            d.drop_drive = [&end_lost](int seg, const hal_can_frame_t &f) {
                const bool end = seg < 0 && (f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_UPLOAD_INFO && (f.data[0] & 0x80) != 0;
                if (end && !end_lost) {
                    end_lost = true;
                    return true;
                }
                return false;
            };
        }
        bool ack_lost = false;
        if (k.lose_ack_of_block >= 0) {
            d.drop_host = [&](const can_upload_t &u) {
                if (u.cs == CAN_UPLOAD_ACK && u.block == k.lose_ack_of_block && !ack_lost) {
                    ack_lost = true;
                    return true;
                }
                return false;
            };
        }
        Client c(d);
        servoctl_upload_t st;
        ASSERT_EQ(servoctl_upload(&c.s, BLOCK_OBJECT_CAPTURE, 32, &st), SERVOCTL_EXIT_OK) << k.what << ": " << c.errors();
        EXPECT_EQ(got(st), want) << k.what;
        EXPECT_EQ(st.resumes, k.resumes) << k.what;
        EXPECT_EQ(st.repeats, k.repeats) << k.what;
        EXPECT_EQ(block_xfer_phase(&d.x), BLOCK_XFER_IDLE) << k.what;
        EXPECT_EQ(k.lose_end, end_lost) << k.what;
        EXPECT_EQ(k.lose_ack_of_block >= 0, ack_lost) << k.what;
        free(st.data);
    }
}

TEST(ServoctlUpload, ARefusalIsReportedWithItsReason)
{
    Capture cap(20);
    const recorder_config_t cfg = {RECORDER_TRIG_FAULT, RECORDER_CH_POS_COUNTS, 0u, 0.0f, 1, 10, 0};
    ASSERT_EQ(recorder_arm(&cap.r, &cfg), SERVO_OK);
    const recorder_record_t z{};
    recorder_isr_sample(&cap.r, &z); // ARMED: not readable
    Drive d(&cap.r);
    Client c(d);
    servoctl_upload_t st;
    EXPECT_EQ(servoctl_upload(&c.s, BLOCK_OBJECT_CAPTURE, 127, &st), SERVOCTL_EXIT_REFUSED);
    EXPECT_NE(c.errors().find("upload refused: state"), std::string::npos) << c.errors();
    Client c2(d);
    EXPECT_EQ(servoctl_upload(&c2.s, BLOCK_OBJECT_PARAMS, 127, &st), SERVOCTL_EXIT_REFUSED);
    EXPECT_NE(c2.errors().find("upload refused: unknown"), std::string::npos) << c2.errors();
}

TEST(ServoctlUpload, TheDrivesAbortIsReportedWithItsReason)
{
    Capture cap(100);
    Drive d(&cap.r);
    Client c(d);
    // The recorder re-armed half way: the drive's next read is refused and it aborts.
    d.drop_drive = [&cap](int seg, const hal_can_frame_t &) {
        if (seg == 100) {
            const recorder_config_t cfg = {RECORDER_TRIG_FAULT, RECORDER_CH_POS_COUNTS, 0u, 0.0f, 1, 10, 0};
            EXPECT_EQ(recorder_arm(&cap.r, &cfg), SERVO_OK);
        }
        return false;
    };
    servoctl_upload_t st;
    EXPECT_EQ(servoctl_upload(&c.s, BLOCK_OBJECT_CAPTURE, 127, &st), SERVOCTL_EXIT_REFUSED);
    EXPECT_NE(c.errors().find("upload aborted by the drive: busy"), std::string::npos) << c.errors();
    EXPECT_EQ(block_xfer_phase(&d.x), BLOCK_XFER_IDLE);
}

// The drive falls silent half way (unplugged): servoctl repeats its request, then gives up with
// a timeout, and tells the drive (ABORT) should it still hear.
TEST(ServoctlUpload, SilenceIsATimeoutAfterTheRepeats)
{
    Capture cap(100);
    Drive d(&cap.r);
    d.drop_drive = [](int seg, const hal_can_frame_t &) { return seg >= 150; };
    Client c(d);
    servoctl_upload_t st;
    EXPECT_EQ(servoctl_upload(&c.s, BLOCK_OBJECT_CAPTURE, 127, &st), SERVOCTL_EXIT_NO_ANSWER);
    EXPECT_NE(c.errors().find("upload: timeout after 150 of"), std::string::npos) << c.errors();
    ASSERT_FALSE(d.from_host.empty());
    EXPECT_EQ(d.from_host.back().cs, CAN_UPLOAD_ABORT);
    EXPECT_EQ(d.from_host.back().reason, SERVO_E_TIMEOUT);
    EXPECT_EQ(block_xfer_phase(&d.x), BLOCK_XFER_IDLE);
    int repeats = 0;
    for (const auto &u : d.from_host) {
        repeats += (u.cs == CAN_UPLOAD_ACK && u.block == 1) ? 1 : 0;
    }
    EXPECT_EQ(repeats, 1 + SERVOCTL_UPLOAD_REPEATS);
}

// A segment corrupted on the way (the bus's CRC missed it, or a bad adapter): the CRC-32 over
// the capture catches it; the drive is told (ABORT crc) and is idle.
TEST(ServoctlUpload, ACorruptedSegmentIsACrcMismatch)
{
    Capture cap(100);
    Drive d(&cap.r);
    d.corrupt = [](int seg, hal_can_frame_t &f) {
        if (seg == 77) {
            f.data[3] ^= 0x10u;
        }
    };
    Client c(d);
    servoctl_upload_t st;
    EXPECT_EQ(servoctl_upload(&c.s, BLOCK_OBJECT_CAPTURE, 127, &st), SERVOCTL_EXIT_BAD_DATA);
    EXPECT_NE(c.errors().find("upload: CRC mismatch"), std::string::npos) << c.errors();
    ASSERT_FALSE(d.from_host.empty());
    EXPECT_EQ(d.from_host.back().cs, CAN_UPLOAD_ABORT);
    EXPECT_EQ(d.from_host.back().reason, SERVO_E_CRC);
    EXPECT_EQ(block_xfer_phase(&d.x), BLOCK_XFER_IDLE);
}

struct CliRun {
    int rc;
    std::string out, err;
};

CliRun servoctl(Drive &d, std::vector<std::string> args)
{
    args.insert(args.begin(), "servoctl");
    std::vector<char *> argv;
    for (auto &a : args) {
        argv.push_back(a.data());
    }
    argv.push_back(nullptr);
    FILE *out = std::tmpfile(), *err = std::tmpfile(), *in = std::tmpfile();
    const servoctl_env_t env = {Drive::connect, nullptr, &d, out, err, in, false, nullptr};
    CliRun r;
    r.rc = servoctl_main((int)args.size(), argv.data(), &env);
    r.out = slurp(out);
    r.err = slurp(err);
    std::fclose(out);
    std::fclose(err);
    std::fclose(in);
    return r;
}

TEST(ServoctlUpload, TheUploadCommandWritesTheCaptureToItsFile)
{
    Capture cap(300);
    Drive d(&cap.r);
    d.drop_drive = [](int seg, const hal_can_frame_t &) { return seg == 200; };
    const std::string path = ::testing::TempDir() + "upload_" + std::to_string((long)getpid()) + ".bin";
    const CliRun r = servoctl(d, {"--iface", "fake0", "upload", "--object", "capture", "--out", path});
    ASSERT_EQ(r.rc, SERVOCTL_EXIT_OK) << r.err;
    std::ifstream f(path, std::ios::binary);
    const std::vector<uint8_t> file((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    EXPECT_EQ(file, cap.bytes());
    EXPECT_EQ(r.out.rfind("ok words=1800 bytes=7200 crc=0x", 0), 0u) << r.out;
    EXPECT_NE(r.out.find(" resumes=1 "), std::string::npos) << r.out;
    std::remove(path.c_str());
    // Usage errors send nothing.
    const size_t sent = d.from_host.size();
    EXPECT_EQ(servoctl(d, {"upload"}).rc, SERVOCTL_EXIT_USAGE);
    EXPECT_EQ(servoctl(d, {"upload", "--object", "capture"}).rc, SERVOCTL_EXIT_USAGE);
    const CliRun bad = servoctl(d, {"upload", "--object", "scope", "--out", path});
    EXPECT_EQ(bad.rc, SERVOCTL_EXIT_USAGE);
    EXPECT_NE(bad.err.find("bad argument 'scope'"), std::string::npos) << bad.err;
    EXPECT_EQ(servoctl(d, {"upload", "--out", path, "extra"}).rc, SERVOCTL_EXIT_USAGE);
    EXPECT_EQ(d.from_host.size(), sent);
    EXPECT_NE(servoctl(d, {"--help"}).out.find("upload [--object capture|params] --out FILE"), std::string::npos);
}

} // namespace
