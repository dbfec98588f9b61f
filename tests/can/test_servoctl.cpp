// SPDX-License-Identifier: MIT
// servoctl end to end in-process: its core (host_sim/servoctl) talks to the real firmware on
// the host board through a transport whose send injects into the board's CAN queue and whose
// receive runs the drive's ticks until a frame comes out or the timeout passes in simulated
// time. Every command, scripts with waits longer than the drive's host timeout, the exit
// statuses; and the built program's command line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern "C" {
#include "board_host/host_hal.h"
#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"
#include "servo/app/servo_fault.h"
#include "servoctl.h"
#include "sim/plants.h"
}

namespace {

constexpr int kRateHz = 100;
constexpr int64_t kTickUs = 1000000 / kRateHz;

// The drive on the host board, as servoctl's bus.
struct SimBus {
    std::vector<hal_can_frame_t> sent;     // every frame servoctl sent
    std::deque<hal_can_frame_t> pending;   // drive frames not yet received by servoctl
    bool silent = false;                   // the drive's frames never reach servoctl
    // Frames an adapter held back: they reach servoctl right after its next GET_STATUS, ahead of
    // everything the drive sends after it (a delayed path, the one case a drain cannot clear).
    std::vector<hal_can_frame_t> late;
    int connects = 0;
    std::string iface;
    uint16_t node = 0;

    void tick()
    {
        servo_isr();
        host_hal_step_plant();
        servo_poll();
        hal_can_frame_t f;
        while (host_hal_can_take(&f)) {
            if (!silent) {
                pending.push_back(f);
            }
        }
    }

    int count_sent(uint16_t cmd) const
    {
        int n = 0;
        for (const auto &f : sent) {
            n += ((f.id & CAN_CODEC_CMD_MASK) == cmd) ? 1 : 0;
        }
        return n;
    }

    std::vector<uint16_t> sent_cmds() const
    {
        std::vector<uint16_t> out;
        for (const auto &f : sent) {
            if ((f.id & CAN_CODEC_CMD_MASK) != CAN_CMD_KEEPALIVE) {
                out.push_back((uint16_t)(f.id & CAN_CODEC_CMD_MASK));
            }
        }
        return out;
    }
};

bool bus_send(void *ctx, const hal_can_frame_t *frame)
{
    auto *b = static_cast<SimBus *>(ctx);
    b->sent.push_back(*frame);
    host_hal_can_inject(frame);
    if ((frame->id & CAN_CODEC_CMD_MASK) == CAN_CMD_GET_STATUS && !b->late.empty()) {
        b->pending.insert(b->pending.begin(), b->late.begin(), b->late.end());
        b->late.clear();
    }
    return true;
}

int bus_recv(void *ctx, hal_can_frame_t *frame, int timeout_ms)
{
    auto *b = static_cast<SimBus *>(ctx);
    const int ticks = (int)((timeout_ms * 1000 + kTickUs - 1) / kTickUs);
    for (int i = 0; b->pending.empty() && i < ticks; ++i) {
        b->tick();
    }
    if (b->pending.empty()) {
        return 0;
    }
    *frame = b->pending.front();
    b->pending.pop_front();
    return 1;
}

int64_t bus_now_us(void *) { return (int64_t)host_hal_ticks() * kTickUs; }

int bus_connect(void *ctx, const char *iface, uint16_t node, servoctl_io_t *io, FILE *)
{
    auto *b = static_cast<SimBus *>(ctx);
    b->connects += 1;
    b->iface = iface;
    b->node = node;
    io->ctx = b;
    io->send = bus_send;
    io->recv = bus_recv;
    io->now_us = bus_now_us;
    return SERVOCTL_EXIT_OK;
}

std::string unique_path(const char *name)
{
    return ::testing::TempDir() + "servoctl_" + std::to_string((long)getpid()) + "_" + name;
}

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

struct Result {
    int rc;
    std::string out, err;
};

class Servoctl : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_EQ(sim_plant_open("paper", &plant_), 0);
        host_hal_nvm_erase();
        host_hal_reset(&plant_, 0.0, 0.005, kRateHz);
        servo_init();
        bus_.tick();
        bus_.pending.clear();
    }

    Result run(std::vector<std::string> args, const std::string &stdin_text = "", bool tty = false)
    {
        args.insert(args.begin(), "servoctl");
        std::vector<char *> argv;
        for (auto &a : args) {
            argv.push_back(a.data());
        }
        argv.push_back(nullptr);
        FILE *out = std::tmpfile();
        FILE *err = std::tmpfile();
        FILE *in = std::tmpfile();
        std::fputs(stdin_text.c_str(), in);
        std::rewind(in);
        const servoctl_env_t env = {bus_connect, nullptr, &bus_, out, err, in, tty, &interrupted_};
        Result r;
        r.rc = servoctl_main((int)args.size(), argv.data(), &env);
        r.out = slurp(out);
        r.err = slurp(err);
        std::fclose(out);
        std::fclose(err);
        std::fclose(in);
        bus_.pending.clear(); // a new process starts with an empty socket
        return r;
    }

    // Ticks as a host would leave them between commands: a KEEPALIVE every 0.1 s.
    void idle(int ticks)
    {
        for (int i = 0; i < ticks; ++i) {
            if (host_hal_ticks() % 10 == 0) {
                hal_can_frame_t k{};
                can_cmd_t c{};
                c.cmd = CAN_CMD_KEEPALIVE;
                can_codec_encode_cmd(1, &c, &k);
                host_hal_can_inject(&k);
            }
            bus_.tick();
        }
        bus_.pending.clear();
    }

    // Ticks with the drive's frames left in servoctl's socket (as between two lines of a script
    // that do not read them), a KEEPALIVE every 0.1 s.
    void run_unread(int ticks)
    {
        for (int i = 0; i < ticks; ++i) {
            if (host_hal_ticks() % 10 == 0) {
                hal_can_frame_t k{};
                can_cmd_t c{};
                c.cmd = CAN_CMD_KEEPALIVE;
                can_codec_encode_cmd(1, &c, &k);
                host_hal_can_inject(&k);
            }
            bus_.tick();
        }
    }

    static unsigned long printed_tick(const std::string &out)
    {
        const size_t at = out.find(" tick=");
        return (at == std::string::npos) ? 0ul : std::stoul(out.substr(at + 6));
    }

    static servo_status_t status()
    {
        servo_status_t s{};
        servo_get_status(&s);
        return s;
    }

    // Per process: ctest runs the plain and sanitized copies side by side.
    std::string path(const char *name) const { return unique_path(name); }

    plant_t plant_{};
    SimBus bus_;
    volatile sig_atomic_t interrupted_ = 0;
};

TEST_F(Servoctl, EnableMoveStatusHoldDisable)
{
    Result r = run({"enable"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=HOLD\n");
    EXPECT_EQ(bus_.iface, "can0");
    EXPECT_EQ(bus_.node, 1);

    r = run({"status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("state=HOLD faults=none flags="), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("watchdog"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" pos_mm=0.000000 err_mm="), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(" tick="), std::string::npos) << r.out;
    std::printf("status: %s", r.out.c_str());

    r = run({"move", "40"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=POSITIONING\n");
    idle(400);
    EXPECT_NEAR(host_hal_position_mm(), 40.0, 0.01);
    r = run({"status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("state=POSITIONING faults=none"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("move_done"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("pos_mm=40.0"), std::string::npos) << r.out;

    r = run({"hold"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=HOLD\n");
    r = run({"disable"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=DISABLED\n");
    EXPECT_FALSE(host_hal_enabled());
}

TEST_F(Servoctl, TrackSendsOffsetTrackingModeAndHoldsFirstWhenAlreadyTracking)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    bus_.sent.clear();
    Result r = run({"track", "5", "0.5", "10"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=TRACKING\n");
    const std::vector<uint16_t> want = {CAN_CMD_SET_TRACKING_OFFSET, CAN_CMD_SET_TRACKING, CAN_CMD_SET_MODE};
    EXPECT_EQ(bus_.sent_cmds(), want);
    can_cmd_t c{};
    ASSERT_EQ(can_codec_decode(&bus_.sent[0], &c), SERVO_OK);
    EXPECT_EQ(c.f0, 10.0f);
    ASSERT_EQ(can_codec_decode(&bus_.sent[1], &c), SERVO_OK);
    EXPECT_EQ(c.f0, 5.0f);
    EXPECT_EQ(c.f1, 0.5f);
    ASSERT_EQ(can_codec_decode(&bus_.sent[2], &c), SERVO_OK);
    EXPECT_EQ(c.mode, 3u);
    idle(300);
    EXPECT_EQ(status().state, SERVO_STATE_TRACKING);

    // A new path while tracking: the drive refuses configuration then (state), so track holds first.
    bus_.sent.clear();
    r = run({"track", "2", "1"});
    EXPECT_EQ(r.rc, 0) << r.err;
    const std::vector<uint16_t> want2 = {CAN_CMD_SET_TRACKING, CAN_CMD_SET_MODE, CAN_CMD_SET_TRACKING,
                                         CAN_CMD_SET_MODE};
    EXPECT_EQ(bus_.sent_cmds(), want2);
    EXPECT_EQ(status().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(status().faults, 0u);

    // move from tracking switches to positioning on its own.
    r = run({"move", "-20"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=POSITIONING\n");

    // A path beyond the limits is refused with its reason.
    r = run({"track", "5", "0.5", "199"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("SET_TRACKING_OFFSET refused: range"), std::string::npos) << r.err;
}

// Issue 12 from the host tool: the Q filter by name, and a path whose period is not a whole number
// of ticks (0.3 Hz at 100 Hz: N = 333.33), which the drive runs with the interpolated period read.
TEST_F(Servoctl, QFilterAndAFractionalPeriodPath)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    Result r = run({"set", "q_filter", "4"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(servo_get_params()->q_filter, SMRC_Q_FIR13);
    r = run({"track", "5", "0.3"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=TRACKING\n");
    idle(400);
    EXPECT_EQ(status().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(status().faults, 0u);
    // While tracking a new Q is refused with the reason in words, and nothing changes.
    r = run({"set", "q_filter", "1"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("SET_PARAM refused: state"), std::string::npos) << r.err;
    EXPECT_EQ(servo_get_params()->q_filter, SMRC_Q_FIR13);
    r = run({"get", "q_filter"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "q_filter=4\n");
}

TEST_F(Servoctl, GainsGetSetSaveRestore)
{
    Result r = run({"gains", "0.5", "0.004", "0.02"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=DISABLED\n");
    EXPECT_NEAR(servo_get_params()->rho, 0.5f, 1e-6f);
    EXPECT_NEAR(servo_get_params()->eps_mm, 0.004f, 1e-7f);
    EXPECT_NEAR(servo_get_params()->delta_mm, 0.02f, 1e-7f);
    r = run({"get", "rho"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "rho=0.5\n");
    r = run({"gains", "0", "0.004", "0.02"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("SET_GAINS refused: range"), std::string::npos) << r.err; // the table's own range

    r = run({"get", "band_m"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "band_m=5\n");
    r = run({"set", "band_m", "7"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(servo_get_params()->band_m, 7);
    r = run({"set", "move_v_max_mm_s", "50.25"});
    EXPECT_EQ(r.rc, 0) << r.err;
    r = run({"get", "move_v_max_mm_s"});
    EXPECT_EQ(r.out, "move_v_max_mm_s=50.25\n");
    r = run({"get", "eps_mm"});
    EXPECT_EQ(r.out, "eps_mm=0.004\n");
    r = run({"set", "band_m", "0"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("SET_PARAM refused: range"), std::string::npos) << r.err;

    r = run({"save"});
    EXPECT_EQ(r.rc, 0) << r.err;
    ASSERT_EQ(run({"set", "band_m", "9"}).rc, 0);
    r = run({"restore"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(run({"get", "band_m"}).out, "band_m=7\n");
    r = run({"restore", "defaults"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(run({"get", "band_m"}).out, "band_m=5\n");
    EXPECT_NE(run({"status"}).out.find("defaults"), std::string::npos);

    // Refused while enabled: parameters marked disabled-only, and SAVE.
    ASSERT_EQ(run({"enable"}).rc, 0);
    r = run({"set", "node_id", "2"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("SET_PARAM refused: state (state=HOLD)"), std::string::npos) << r.err;
    r = run({"save"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("SAVE refused: state"), std::string::npos) << r.err;
}

TEST_F(Servoctl, EstopStatusClear)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    Result r = run({"estop"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=FAULT\n"); // the state of the heartbeat that shows the estop
    EXPECT_FALSE(host_hal_enabled());
    r = run({"status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out.rfind("state=FAULT faults=estop flags=", 0), 0u) << r.out;
    r = run({"enable"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_NE(r.err.find("ENABLE refused: state (state=FAULT)"), std::string::npos) << r.err;
    r = run({"clear"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out, "ok state=DISABLED\n");
    EXPECT_EQ(run({"status"}).out.rfind("state=DISABLED faults=none", 0), 0u);
}

TEST_F(Servoctl, RefusedMoveIsStatusOneWithTheReasonInWords)
{
    Result r = run({"move", "40"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_EQ(r.err, "servoctl: MOVE_TO refused: state (state=DISABLED)\n");
    ASSERT_EQ(run({"enable"}).rc, 0);
    r = run({"move", "500"});
    EXPECT_EQ(r.rc, 1);
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(r.err, "servoctl: MOVE_TO refused: range (state=HOLD)\n");
}

TEST_F(Servoctl, StatusWithoutTelemetrySaysNa)
{
    ASSERT_EQ(run({"set", "telem_period_s", "0"}).rc, 0);
    Result r = run({"--timeout", "0.2", "status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("state=DISABLED faults=none flags=defaults pos_mm=n/a err_mm=n/a tick="), std::string::npos)
        << r.out;
}

// Issue 16, defect 10: frames queued in the socket before GET_STATUS went out are not its
// answer. 1.5 s of a 40 mm move left unread (heartbeats of POSITIONING from the move's start,
// TELEM_POS from 0 mm on); status reports the drive as it is when asked: at 40 mm, move_done,
// a tick no older than the drive's tick when the command was sent.
TEST_F(Servoctl, StatusIsNotAnsweredByFramesQueuedBeforeIt)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    ASSERT_EQ(run({"move", "40"}).rc, 0);
    run_unread(150);
    ASSERT_GT(bus_.pending.size(), 100u); // heartbeats and telemetry since the move began
    const uint32_t tick_asked = status().tick;
    ASSERT_NEAR(host_hal_position_mm(), 40.0, 0.01);
    const Result r = run({"status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("state=POSITIONING faults=none"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("move_done"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("pos_mm=40.0"), std::string::npos) << r.out;
    EXPECT_GE(printed_tick(r.out), (unsigned long)tick_asked) << r.out;
}

// The tick: a heartbeat older than the last one servoctl has heard from the drive is never the
// answer, nor a TELEM_POS ahead of the answer (here both held back by the "adapter" and handed
// over right after GET_STATUS, so no drain can remove them).
TEST_F(Servoctl, StatusTakesNoHeartbeatOlderThanOneAlreadyHeard)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    ASSERT_EQ(run({"move", "40"}).rc, 0);
    idle(300);
    run_unread(20); // recent heartbeats in the socket: the newest tick servoctl hears before asking
    can_heartbeat_t old_hb{};
    old_hb.state = SERVO_STATE_HOLD;
    old_hb.tick = 5u;
    hal_can_frame_t f{};
    can_codec_encode_heartbeat(1, &old_hb, &f);
    bus_.late.push_back(f);
    can_codec_encode_f32_pair(1, CAN_CMD_TELEM_POS, 1.25f, 0.5f, &f);
    bus_.late.push_back(f);
    const uint32_t tick_asked = status().tick;
    const Result r = run({"status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out.rfind("state=POSITIONING faults=none", 0), 0u) << r.out;
    EXPECT_NE(r.out.find("pos_mm=40.0"), std::string::npos) << r.out;
    EXPECT_GE(printed_tick(r.out), (unsigned long)tick_asked) << r.out;
    EXPECT_TRUE(bus_.late.empty());
}

// Issue 16 (mutants ctl.answer_any_node, ctl.drain_any_node): another node's heartbeats, one
// queued before the request and one arriving after it with a later tick, are neither heard nor
// the answer: the status is node 1's.
TEST_F(Servoctl, StatusTakesNothingFromAnotherNode)
{
    can_heartbeat_t other{};
    other.state = SERVO_STATE_FAULT;
    other.faults = SERVO_FAULT_ESTOP;
    other.tick = 1000000u;
    hal_can_frame_t f{};
    can_codec_encode_heartbeat(2, &other, &f);
    bus_.pending.push_back(f); // in the socket before the request
    other.tick = 2000000u;
    can_codec_encode_heartbeat(2, &other, &f);
    bus_.late.push_back(f); // right after it
    const Result r = run({"--timeout", "0.5", "status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out.rfind("state=DISABLED faults=none flags=defaults", 0), 0u) << r.out;
}

// Issue 16 (mutants ctl.flags_seven_bits, ctl.words_no_separator): every flag and fault bit is
// printed by name, comma-separated, bit 7 (meter) too.
TEST_F(Servoctl, StatusPrintsEveryFlagAndFaultByNameWithCommas)
{
    can_heartbeat_t hb{};
    hb.state = SERVO_STATE_FAULT;
    hb.flags = 0xFFu;
    hb.faults = (uint16_t)(SERVO_FAULT_ESTOP | SERVO_FAULT_STALL);
    hb.tick = status().tick + 1000u; // newer than anything heard: the answer
    hal_can_frame_t f{};
    can_codec_encode_heartbeat(1, &hb, &f);
    bus_.late.push_back(f);
    const Result r = run({"status"});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find(" flags=band,smrc,move_done,defaults,bus_off,trk_ready,watchdog,meter "), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("faults=estop,stall "), std::string::npos) << r.out;
}

TEST_F(Servoctl, NoAnswerIsStatusThreeAfterTheTimeout)
{
    bus_.silent = true;
    const int32_t t0 = host_hal_ticks();
    Result r = run({"--timeout", "0.3", "enable"});
    EXPECT_EQ(r.rc, 3);
    EXPECT_EQ(r.err, "servoctl: no answer from node 1 on can0 to ENABLE within 0.3 s\n");
    EXPECT_GE(host_hal_ticks() - t0, 30);
    EXPECT_LE(host_hal_ticks() - t0, 32);
    r = run({"status"});
    EXPECT_EQ(r.rc, 3);
    EXPECT_NE(r.err.find("to GET_STATUS within 1 s"), std::string::npos) << r.err;

    // Another node: the drive (node 1) ignores it.
    bus_.silent = false;
    r = run({"--node", "2", "--timeout", "0.2", "--iface=vcan0", "get", "rho"});
    EXPECT_EQ(r.rc, 3);
    EXPECT_EQ(bus_.node, 2);
    EXPECT_EQ(bus_.iface, "vcan0");
    EXPECT_NE(r.err.find("no answer from node 2 on vcan0 to GET_PARAM"), std::string::npos) << r.err;
}

TEST_F(Servoctl, UsageErrorsAreStatusTwoAndSendNothing)
{
    const std::vector<std::vector<std::string>> bad = {
        {},
        {"bogus"},
        {"--frob", "status"},
        {"--node", "0", "status"},
        {"--node", "64", "status"},
        {"--node", "1x", "status"},
        {"--timeout", "0", "status"},
        {"--timeout", "-1", "status"},
        {"--timeout"},
        {"enable", "now"},
        {"move"},
        {"move", "abc"},
        {"move", "nan"},
        {"move", "inf"},
        {"move", "1e40"},
        {"move", "40", "50"},
        {"track", "5"},
        {"track", "5", "1", "x"},
        {"gains", "0.5", "-1", "0"},
        {"gains", "0.5", "0.1", "17"},
        {"gains", "7", "0.1", "0.1"},
        {"get", "nosuch"},
        {"get"},
        {"set", "band_m", "1.5"},
        {"set", "rho", "x"},
        {"set", "rho"},
        {"restore", "flash"},
        {"log", "0", "f.csv"},
        {"log", "x", "f.csv"},
        {"log", "1"},
        {"script", "/nonexistent/servoctl.txt"},
        {"wait", "1"},
    };
    for (const auto &args : bad) {
        const Result r = run(args);
        std::string joined;
        for (const auto &a : args) {
            joined += a + " ";
        }
        EXPECT_EQ(r.rc, 2) << joined;
        EXPECT_FALSE(r.err.empty()) << joined;
        EXPECT_EQ(r.out, "") << joined;
    }
    EXPECT_EQ(bus_.connects, 0);
    EXPECT_TRUE(bus_.sent.empty());

    // A bad line anywhere in a script: nothing of it is sent.
    const Result r = run({"script", "-"}, "enable\n# fine\nmove 40\nmove forty\n");
    EXPECT_EQ(r.rc, 2);
    EXPECT_EQ(r.err, "servoctl: line 4: move: bad argument 'forty' (move MM)\n");
    const Result n = run({"script", "-"}, "enable\nscript other.txt\n");
    EXPECT_EQ(n.rc, 2);
    EXPECT_NE(n.err.find("line 2"), std::string::npos) << n.err;
    EXPECT_EQ(bus_.connects, 0);
    EXPECT_TRUE(bus_.sent.empty());
}

TEST_F(Servoctl, HelpIsStatusZero)
{
    Result r = run({"--help"});
    EXPECT_EQ(r.rc, 0);
    EXPECT_EQ(r.out.rfind("usage: servoctl [--iface IFACE] [--node N] [--timeout S] COMMAND [ARGS]\n", 0), 0u);
    EXPECT_NE(r.out.find("default can0"), std::string::npos);
    r = run({"move", "--help"});
    EXPECT_EQ(r.rc, 0);
    EXPECT_NE(r.out.find("move MM"), std::string::npos);
    r = run({"set", "--help"});
    EXPECT_EQ(r.rc, 0);
    for (int32_t i = 0; i < params_count(); ++i) {
        EXPECT_NE(r.out.find(params_desc(i)->name), std::string::npos) << params_desc(i)->name;
    }
    EXPECT_EQ(bus_.connects, 0);
}

// The drive's watchdog (host_timeout_s 0.5 s) stays fed through a 1.5 s wait and between lines.
TEST_F(Servoctl, ScriptWithWaitsAndCommentsKeepsTheWatchdogFed)
{
    const std::string file = path("session.txt");
    {
        std::ofstream f(file);
        f << "# a session\n"
             "enable\n"
             "\n"
             "move 20   # to the work position\n"
             "wait 1.5\n"
             "status\n"
             "track 5 0.5 20\n"
             "  wait 2\n"
             "status\n"
             "hold\n"
             "wait 0.8\n"
             "disable\n";
    }
    const int32_t t0 = host_hal_ticks();
    const Result r = run({"script", file});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.err, "");
    const int32_t ticks = host_hal_ticks() - t0;
    EXPECT_GE(ticks, 430);
    // A KEEPALIVE every 0.1 s from the start (one per 10 ticks).
    EXPECT_GE(bus_.count_sent(CAN_CMD_KEEPALIVE), ticks / 10 - 1);
    std::istringstream out(r.out);
    std::vector<std::string> lines;
    for (std::string l; std::getline(out, l);) {
        lines.push_back(l);
    }
    ASSERT_EQ(lines.size(), 7u) << r.out;
    EXPECT_EQ(lines[0], "ok state=HOLD");
    EXPECT_EQ(lines[1], "ok state=POSITIONING");
    EXPECT_EQ(lines[2].rfind("state=POSITIONING faults=none flags=", 0), 0u) << lines[2];
    EXPECT_NE(lines[2].find("pos_mm=20.0"), std::string::npos) << lines[2];
    EXPECT_EQ(lines[3], "ok state=TRACKING");
    EXPECT_EQ(lines[4].rfind("state=TRACKING faults=none flags=", 0), 0u) << lines[4];
    EXPECT_EQ(lines[5], "ok state=HOLD");
    EXPECT_EQ(lines[6], "ok state=DISABLED");
    EXPECT_EQ(status().faults, 0u);
}

TEST_F(Servoctl, ScriptStopsAtTheFirstRefusalWithItsLine)
{
    const Result r = run({"script", "-"}, "enable\n\n# too far\nmove 500\nmove 10\n");
    EXPECT_EQ(r.rc, 1);
    EXPECT_EQ(r.out, "ok state=HOLD\n");
    EXPECT_EQ(r.err, "servoctl: line 4: MOVE_TO refused: range (state=HOLD)\n");
    EXPECT_EQ(bus_.count_sent(CAN_CMD_MOVE_TO), 1);
}

// Without servoctl's KEEPALIVE the same wait trips the watchdog (the test above proves something).
TEST_F(Servoctl, WithoutKeepaliveTheDriveStopsOnHostLost)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    for (int i = 0; i < 150; ++i) {
        bus_.tick();
    }
    bus_.pending.clear();
    EXPECT_NE(status().faults & SERVO_FAULT_HOST_LOST, 0u);
    const Result r = run({"status"});
    EXPECT_NE(r.out.find("faults=host_lost"), std::string::npos) << r.out;
}

TEST_F(Servoctl, LogWritesCsvAndFeedsTheWatchdog)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    const std::string file = path("log.csv");
    const int32_t t0 = host_hal_ticks();
    const Result r = run({"log", "1.2", file});
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out.rfind("ok frames=", 0), 0u) << r.out;
    EXPECT_GE(host_hal_ticks() - t0, 120);
    EXPECT_GE(bus_.count_sent(CAN_CMD_KEEPALIVE), 11);
    EXPECT_EQ(status().state, SERVO_STATE_HOLD);
    EXPECT_EQ(status().faults, 0u);
    std::ifstream f(file);
    std::string line;
    ASSERT_TRUE(std::getline(f, line));
    EXPECT_EQ(line, "t_s,msg,state,flags,faults,tick,pos_mm,err_mm,s_mm,cmd_v,band_mm,meter_band_mm,delta_mm,mid_mm");
    int hb = 0, pos = 0, ctrl = 0, band = 0, meter = 0, rows = 0;
    while (std::getline(f, line)) {
        rows += 1;
        int commas = 0;
        for (char ch : line) {
            commas += (ch == ',') ? 1 : 0;
        }
        EXPECT_EQ(commas, 13) << line;
        hb += line.find(",HEARTBEAT,HOLD,") != std::string::npos ? 1 : 0;
        pos += line.find(",TELEM_POS,") != std::string::npos ? 1 : 0;
        ctrl += line.find(",TELEM_CTRL,") != std::string::npos ? 1 : 0;
        band += line.find(",TELEM_BAND,") != std::string::npos ? 1 : 0;
        meter += line.find(",TELEM_METER,") != std::string::npos ? 1 : 0;
    }
    EXPECT_GE(hb, 11);   // every 0.1 s
    EXPECT_GE(pos, 22);  // every 0.05 s
    EXPECT_GE(ctrl, 22);
    EXPECT_GE(band, 22);
    EXPECT_GE(meter, 22);
    EXPECT_EQ(r.out, "ok frames=" + std::to_string(rows) + " file=" + file + "\n");

    // Nothing heard from the node in the whole log: status 3.
    bus_.silent = true;
    const Result s = run({"log", "0.3", "-"});
    EXPECT_EQ(s.rc, 3);
    EXPECT_NE(s.err.find("no frame from node 1"), std::string::npos) << s.err;
}

TEST_F(Servoctl, LogOnATerminalRewritesOneStatusLine)
{
    ASSERT_EQ(run({"enable"}).rc, 0);
    const Result r = run({"log", "0.5", "-"}, "", true);
    EXPECT_EQ(r.rc, 0) << r.err;
    EXPECT_EQ(r.out.rfind("t_s,msg,", 0), 0u);
    EXPECT_EQ(r.err.rfind("\rlog ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("state=HOLD"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err; // one line, ended once
    EXPECT_GE(std::count(r.err.begin(), r.err.end(), '\r'), 5);
}

TEST_F(Servoctl, InterruptEndsALogWithItsFileAndAScriptWithStatusThree)
{
    interrupted_ = 1;
    ASSERT_EQ(run({"enable"}).rc, 3);
    Result r = run({"script", "-"}, "status\n");
    EXPECT_EQ(r.rc, 3);
    EXPECT_EQ(r.err, "servoctl: line 1: interrupted\n");
    interrupted_ = 0;
    ASSERT_EQ(run({"log", "0.2", "-"}).rc, 0);
}

#ifdef SERVOCTL_EXE
Result run_exe(const std::string &args)
{
    const std::string out = unique_path("exe.out");
    const std::string err = unique_path("exe.err");
    const std::string cmd = std::string(SERVOCTL_EXE) + " " + args + " >" + out + " 2>" + err + " </dev/null";
    const int st = std::system(cmd.c_str());
    Result r;
    r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    std::ifstream o(out), e(err);
    std::stringstream so, se;
    so << o.rdbuf();
    se << e.rdbuf();
    r.out = so.str();
    r.err = se.str();
    return r;
}

TEST(ServoctlExe, MissingInterfaceIsStatusThreeWithOneMessage)
{
    const Result r = run_exe("--iface nosuchcan0 status");
    EXPECT_EQ(r.rc, 3) << r.err;
    EXPECT_EQ(r.out, "");
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err; // one line
    EXPECT_NE(r.err.find("nosuchcan0"), std::string::npos) << r.err;
    std::printf("%s", r.err.c_str());
}

TEST(ServoctlExe, HelpAndUsage)
{
    Result r = run_exe("--help");
    EXPECT_EQ(r.rc, 0);
    EXPECT_EQ(r.out.rfind("usage: servoctl ", 0), 0u) << r.out;
    r = run_exe("status --help");
    EXPECT_EQ(r.rc, 0);
    r = run_exe("bogus");
    EXPECT_EQ(r.rc, 2);
    EXPECT_NE(r.err.find("unknown command bogus"), std::string::npos) << r.err;
    r = run_exe("--iface nosuchcan0 move abc");
    EXPECT_EQ(r.rc, 2); // checked before the interface is opened
}
#endif

}  // namespace
