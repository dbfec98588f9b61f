// SPDX-License-Identifier: MIT
// End to end: `servo_sim drive` replays a recorded host session (tests/app/data/session.log:
// configure tracking, enable, position to 40 mm, switch to tracking, learn for 4 periods,
// switch back to positioning at speed, disable) and its CAN output is checked frame by frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

extern "C" {
#include "servo/app/can_codec.h"
#include "servo/app/servo.h"
}

namespace {

struct Out {
    double t;
    hal_can_frame_t f;
};

struct DriveRun {
    std::vector<Out> frames;
    std::vector<std::string> lines; // stdout as printed
    std::string err;
    int status = -1; // as pclose returns it
};

// One file per process and test: ctest runs the plain and sanitized copies (and all tests) at
// once, and a shared name lets one run truncate another's.
std::string temp_path(const std::string &what)
{
    const ::testing::TestInfo *ti = ::testing::UnitTest::GetInstance()->current_test_info();
    return ::testing::TempDir() + "drive_replay_" + std::to_string(getpid()) + "_" +
           (ti != nullptr ? ti->name() : "x") + "_" + what;
}

// A file of the test's own, removed when the test ends.
struct TempFile {
    std::string path;
    TempFile(const std::string &what, const std::string &text) : path(temp_path(what))
    {
        std::ofstream(path, std::ios::binary) << text;
    }
    ~TempFile() { std::remove(path.c_str()); }
};

// max_lines cuts a runaway replay (epoch stamps once ran towards INT32_MAX ticks) off early.
DriveRun run_drive_log(const std::string &log_path, const std::string &extra, size_t max_lines = 20000)
{
    DriveRun r;
    const std::string err_path = temp_path("err.txt");
    const std::string cmd = std::string(SERVO_SIM_EXE) + " drive --log " + log_path + " " + extra + " 2>" + err_path;
    FILE *p = popen(cmd.c_str(), "r");
    if (p == nullptr) {
        return r;
    }
    char line[256];
    while (std::fgets(line, sizeof line, p) != nullptr) {
        if (r.lines.size() >= max_lines) {
            ADD_FAILURE() << "more than " << max_lines << " lines on stdout: stopped reading";
            break;
        }
        r.lines.emplace_back(line);
        Out o{};
        unsigned id = 0;
        char data[40] = {0};
        if (std::sscanf(line, "(%lf) can0 %3x#%32s", &o.t, &id, data) >= 2) {
            o.f.id = id;
            o.f.dlc = (uint16_t)(std::strlen(data) / 2);
            for (int i = 0; i < o.f.dlc; ++i) {
                unsigned b = 0;
                std::sscanf(data + 2 * i, "%2x", &b);
                o.f.data[i] = (uint16_t)b;
            }
            r.frames.push_back(o);
        } else {
            ADD_FAILURE() << "not a candump line on stdout: " << line;
        }
    }
    r.status = pclose(p);
    std::ifstream e(err_path);
    std::stringstream ss;
    ss << e.rdbuf();
    r.err = ss.str();
    std::remove(err_path.c_str());
    return r;
}

DriveRun run_drive(const std::string &extra) { return run_drive_log(SERVO_SESSION_LOG, extra); }

int exit_status(const DriveRun &r) { return WIFEXITED(r.status) ? WEXITSTATUS(r.status) : -1; }

uint32_t cmd_of(const hal_can_frame_t &f) { return f.id & 0x1F; }

std::string read_text(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// Add shift_s whole seconds to the stamp "(SECONDS.FRACTION)" opening each line (other lines as
// they are): exact, the fraction is copied as text.
std::string shift_stamps(const std::string &text, long long shift_s)
{
    std::istringstream in(text);
    std::string out, line;
    while (std::getline(in, line)) {
        const size_t dot = line.find('.');
        if (line.size() > 1 && line[0] == '(' && dot != std::string::npos && dot > 1 &&
            line.find_first_not_of("0123456789", 1) == dot) {
            line = "(" + std::to_string(std::stoll(line.substr(1, dot - 1)) + shift_s) + line.substr(dot);
        }
        out += line + "\n";
    }
    return out;
}

// session.log as candump -l writes it: wall-clock (epoch) stamps, here 2024-12-15 16:00:00 UTC.
constexpr long long kEpochS = 1734278400;

// ARX(2,2) of the pmslm axis as `servo_sim identify --plant pmslm --out` writes it.
const char *const kPmslmModel = "# ARX(2,2) of the pmslm axis (servo_sim identify --plant pmslm)\n"
                                "a1 = -0.87712744\na2 = -0.1227863\nb1 = 0.507806183\nb2 = 0.201943072\n"
                                "ts_s = 0.01\n";

TEST(DriveReplay, WholeSessionEndToEnd)
{
    const DriveRun r = run_drive("");
    ASSERT_EQ(r.status, 0) << r.err;
    // Malformed lines are reported with their line number; the drive never saw them.
    EXPECT_NE(r.err.find("line 4:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("line 9:"), std::string::npos) << r.err;

    std::vector<uint16_t> reply_cmds, states;
    bool smrc_seen = false;
    uint16_t faults_or = 0;
    float err_late_max = 0.0f, pos_last = NAN;
    for (const auto &o : r.frames) {
        EXPECT_EQ(o.f.id >> 5, 1u) << "every frame from node 1";
        EXPECT_EQ(o.f.dlc, 8);
        if (cmd_of(o.f) == CAN_CMD_REPLY) {
            can_reply_t rp{};
            can_codec_decode_reply(&o.f, &rp);
            EXPECT_EQ(rp.reason, 0) << "command " << rp.cmd << " refused at t = " << o.t;
            reply_cmds.push_back(rp.cmd);
        } else if (cmd_of(o.f) == CAN_CMD_HEARTBEAT) {
            can_heartbeat_t hb{};
            can_codec_decode_heartbeat(&o.f, &hb);
            if (states.empty() || states.back() != hb.state) {
                states.push_back(hb.state);
            }
            smrc_seen |= (hb.state == SERVO_STATE_TRACKING && (hb.flags & SERVO_FLAG_SMRC) != 0);
            faults_or = (uint16_t)(faults_or | hb.faults);
        } else if (cmd_of(o.f) == CAN_CMD_TELEM_POS) {
            float pos, err;
            can_codec_decode_f32_pair(&o.f, &pos, &err);
            if (o.t > 8.5 && o.t < 20.5) { // tracking periods 2..4
                err_late_max = std::fmax(err_late_max, std::fabs(err));
            }
            pos_last = pos;
        }
    }
    const std::vector<uint16_t> want_replies = {CAN_CMD_SET_TRACKING, CAN_CMD_SET_TRACKING_OFFSET, CAN_CMD_ENABLE,
                                                CAN_CMD_MOVE_TO,      CAN_CMD_SET_MODE,            CAN_CMD_MOVE_TO,
                                                CAN_CMD_DISABLE};
    EXPECT_EQ(reply_cmds, want_replies);
    const std::vector<uint16_t> want_states = {SERVO_STATE_DISABLED, SERVO_STATE_HOLD, SERVO_STATE_POSITIONING,
                                               SERVO_STATE_TRACKING, SERVO_STATE_POSITIONING, SERVO_STATE_DISABLED};
    EXPECT_EQ(states, want_states);
    EXPECT_TRUE(smrc_seen);
    EXPECT_EQ(faults_or, 0u);
    EXPECT_LT(err_late_max, 0.01f) << "tracking error within two encoder counts";
    EXPECT_NEAR(pos_last, 0.0f, 0.006f) << "back at 0 mm when disabled";
}

TEST(DriveReplay, SessionWithThePapersDisturbanceMeasuresItsDelta)
{
    const DriveRun r = run_drive("--disturbance paper");
    ASSERT_EQ(r.status, 0) << r.err;
    float delta = NAN, mid = NAN;
    for (const auto &o : r.frames) {
        if (cmd_of(o.f) == CAN_CMD_TELEM_METER && o.t > 12.0 && o.t < 20.5) {
            can_codec_decode_f32_pair(&o.f, &delta, &mid);
        }
    }
    std::printf("replayed session, paper xi: measured Delta %.4f mm, midpoint %.4f mm\n", delta, mid);
    EXPECT_NEAR(delta, 0.2f, 0.012f);
    EXPECT_NEAR(mid, 0.0f, 0.012f);
}

// A candump -l log carries epoch stamps: the replay runs in time relative to the first line and
// prints the drive's frames on the log's clock, so it is the original's shifted by kEpochS.
void expect_epoch_replay_matches(const std::string &extra, DriveRun *shifted_out = nullptr)
{
    const TempFile epoch("epoch.log", shift_stamps(read_text(SERVO_SESSION_LOG), kEpochS));
    const DriveRun orig = run_drive(extra);
    const DriveRun shifted = run_drive_log(epoch.path, extra);
    if (shifted_out != nullptr) {
        *shifted_out = shifted;
    }
    ASSERT_EQ(exit_status(orig), 0) << orig.err;
    ASSERT_EQ(exit_status(shifted), 0) << shifted.err;
    EXPECT_EQ(shifted.err, orig.err) << "the same malformed lines (4 and 9), nothing else";
    ASSERT_EQ(shifted.lines.size(), orig.lines.size());
    std::string back;
    for (const auto &l : shifted.lines) {
        back += l;
    }
    std::string want;
    for (const auto &l : orig.lines) {
        want += l;
    }
    EXPECT_EQ(shift_stamps(back, -kEpochS), want);
    size_t hb = 0;
    for (const auto &o : shifted.frames) {
        hb += (cmd_of(o.f) == CAN_CMD_HEARTBEAT) ? 1u : 0u;
    }
    // Heartbeats every hb_period_s (0.1 s) over 23.4 s of log and 1 s of tail, plus changes.
    EXPECT_GE(hb, 245u);
    EXPECT_LT(hb, 300u);
    ASSERT_FALSE(shifted.frames.empty());
    EXPECT_NEAR(shifted.frames.front().t, kEpochS + 0.1, 1e-6) << "the drive boots at the first line";
    EXPECT_NEAR(shifted.frames.back().t, kEpochS + 24.5, 0.06) << "last line (23.5 s) + 1 s of tail";
}

TEST(DriveReplay, EpochStampedLogReplaysLikeTheOriginal) { expect_epoch_replay_matches(""); }

TEST(DriveReplay, EpochStampedLogWithAModelReplaysLikeTheOriginal)
{
    const TempFile model("pmslm.model", kPmslmModel);
    DriveRun r;
    expect_epoch_replay_matches("--plant pmslm --model " + model.path, &r);
    if (HasFatalFailure()) {
        return;
    }
    // The model's SET_PARAM frames (a1, a2, b1, b2: indices 10..13) are answered at the first
    // line's time, before the log's first command (SET_TRACKING, also at that time).
    std::vector<can_reply_t> replies;
    for (const auto &o : r.frames) {
        if (cmd_of(o.f) == CAN_CMD_REPLY && replies.size() < 5) {
            can_reply_t rp{};
            can_codec_decode_reply(&o.f, &rp);
            replies.push_back(rp);
            EXPECT_NEAR(o.t, kEpochS + 0.1, 1e-6) << "reply to command " << rp.cmd;
        }
    }
    ASSERT_EQ(replies.size(), 5u);
    for (uint16_t j = 0; j < 4; ++j) {
        EXPECT_EQ(replies[j].cmd, CAN_CMD_SET_PARAM);
        EXPECT_EQ(replies[j].reason, 0);
        EXPECT_EQ(replies[j].detail, 10 + j);
    }
    EXPECT_EQ(replies[4].cmd, CAN_CMD_SET_TRACKING);
}

// Lines 2 and 3 are 3601 s apart: more than the default bound of 3600 s. Line 3 is GET_STATUS,
// at 3601.15 s from the first line, off the 0.1 s grid of the periodic heartbeats.
const char *const kGapLog = "(1734278400.000000) can0 02F#0000000000000000\n"
                            "(1734278400.150000) can0 02F#0000000000000000\n"
                            "(1734282001.150000) can0 030#0000000000000000\n";

TEST(DriveReplay, GapLongerThanMaxGapIsRefusedWithItsLineNumber)
{
    const TempFile log("gap.log", kGapLog);
    const DriveRun r = run_drive_log(log.path, "");
    EXPECT_EQ(exit_status(r), 2) << r.err;
    EXPECT_NE(r.err.find("line 3:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--max-gap"), std::string::npos) << r.err;
    EXPECT_TRUE(r.lines.empty()) << "nothing simulated";
}

TEST(DriveReplay, GapWithinMaxGapIsReplayed)
{
    const TempFile log("gap.log", kGapLog);
    const DriveRun r = run_drive_log(log.path, "--max-gap 4000", 1000000); // ~90 lines per s
    ASSERT_EQ(exit_status(r), 0) << r.err;
    EXPECT_EQ(r.err, "");
    // GET_STATUS on line 3 is delivered at its time and answered by a heartbeat then.
    bool answered = false;
    for (const auto &o : r.frames) {
        answered |= (cmd_of(o.f) == CAN_CMD_HEARTBEAT && std::fabs(o.t - 1734282001.15) < 1e-6);
    }
    EXPECT_TRUE(answered);
    ASSERT_FALSE(r.frames.empty());
    EXPECT_NEAR(r.frames.back().t, 1734282002.15, 0.06) << "last line + 1 s of tail";
}

TEST(DriveReplay, BadMaxGapIsAUsageError)
{
    for (const char *v : {"0", "-1", "abc", "inf", "1e9"}) {
        const DriveRun r = run_drive(std::string("--max-gap ") + v);
        EXPECT_EQ(exit_status(r), 2) << v << ": " << r.err;
        EXPECT_NE(r.err.find("--max-gap"), std::string::npos) << v << ": " << r.err;
        EXPECT_EQ(r.err.find("unknown option"), std::string::npos) << v << ": " << r.err;
        EXPECT_TRUE(r.lines.empty()) << v;
    }
}

TEST(DriveReplay, BackwardsTimestampIsRefusedWithItsLineNumber)
{
    const TempFile log("back.log", "(5.000000) can0 02F#0000000000000000\n"
                                   "(6.000000) can0 02F#0000000000000000\n"
                                   "\n"
                                   "(5.500000) can0 02F#0000000000000000\n");
    const DriveRun r = run_drive_log(log.path, "");
    EXPECT_EQ(exit_status(r), 2) << r.err;
    EXPECT_NE(r.err.find("line 4:"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("backwards"), std::string::npos) << r.err;
    EXPECT_TRUE(r.lines.empty()) << "nothing simulated";
}

// Bytes >= 0x80 in the identifier (a negative char where char is signed) are malformed lines:
// reported with their number and skipped, the drive sees only ENABLE and DISABLE.
TEST(DriveReplay, HighBytesInTheIdentifierAreMalformedLines)
{
    const TempFile log("high.log", "(0.100000) can0 02F#0000000000000000\n"
                                   "(0.200000) can0 0\x80" "2#0000000000000000\n"
                                   "(0.200000) can0 02\xE9#0000000000000000\n"
                                   "(0.200000) can0 \xFF" "23#0000000000000000\n"
                                   "(0.300000) can0 022#0000000000000000\n"
                                   "(0.400000) can0 023#0000000000000000\n");
    const DriveRun r = run_drive_log(log.path, "");
    ASSERT_EQ(exit_status(r), 0) << r.err;
    EXPECT_EQ(r.err, "servo_sim drive: line 2: identifier is not hex, skipped\n"
                     "servo_sim drive: line 3: identifier is not hex, skipped\n"
                     "servo_sim drive: line 4: identifier is not hex, skipped\n");
    std::vector<uint16_t> reply_cmds;
    for (const auto &o : r.frames) {
        if (cmd_of(o.f) == CAN_CMD_REPLY) {
            can_reply_t rp{};
            can_codec_decode_reply(&o.f, &rp);
            EXPECT_EQ(rp.reason, 0);
            reply_cmds.push_back(rp.cmd);
        }
    }
    EXPECT_EQ(reply_cmds, (std::vector<uint16_t>{CAN_CMD_ENABLE, CAN_CMD_DISABLE}));
}

} // namespace
