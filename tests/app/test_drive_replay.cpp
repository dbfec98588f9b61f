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
    std::string err;
    int status = -1;
};

DriveRun run_drive(const std::string &extra)
{
    DriveRun r;
    // One stderr file per process and test: ctest runs the plain and sanitized copies (and both
    // tests) at once, and a shared name lets one run truncate another's.
    const ::testing::TestInfo *ti = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string err_path = ::testing::TempDir() + "drive_replay_" + std::to_string(getpid()) +
                                 "_" + (ti != nullptr ? ti->name() : "x") + "_err.txt";
    const std::string cmd = std::string(SERVO_SIM_EXE) + " drive --log " + SERVO_SESSION_LOG + " " + extra + " 2>" + err_path;
    FILE *p = popen(cmd.c_str(), "r");
    if (p == nullptr) {
        return r;
    }
    char line[256];
    while (std::fgets(line, sizeof line, p) != nullptr) {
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

uint32_t cmd_of(const hal_can_frame_t &f) { return f.id & 0x1F; }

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

} // namespace
