// SPDX-License-Identifier: MIT
// servoctl commission and scope end to end in-process (issue 18, part 4): servoctl's core talks to
// the real firmware on the host board through the transport of test_servoctl.cpp (a send injects
// into the board's CAN queue, a receive runs the drive's ticks until a frame comes out), on the
// paper's plant at 100 Hz. The drive starts from its defaults (NVM erased). Every bad input of the
// issue gets its reason and changes no parameter: a window too small for the excitation, an axis
// that does not move (amplifier off, encoder frozen), a reversed direction, a capture whose CRC
// fails, a transfer cut half way; and a dry run writes nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" {
#include "board_host/host_hal.h"
#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/recorder.h"
#include "servo/app/servo.h"
#include "servoctl.h"
#include "sim/plants.h"
}

namespace {

constexpr int kRateHz = 100;
constexpr int64_t kTickUs = 1000000 / kRateHz;

struct Bus {
    std::deque<hal_can_frame_t> pending;
    int corrupt_seg_at = -1; // the n-th UPLOAD_SEG reaching servoctl has a data byte flipped
    int cut_after_segs = -1; // after this many UPLOAD_SEGs the drive's frames stop reaching servoctl
    int segs = 0;
    bool cut = false;

    void tick()
    {
        servo_isr();
        host_hal_step_plant();
        servo_poll();
        hal_can_frame_t f;
        while (host_hal_can_take(&f)) {
            if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_UPLOAD_SEG) {
                segs += 1;
                if (segs == corrupt_seg_at) {
                    f.data[3] ^= 0x10u;
                }
                if (cut_after_segs >= 0 && segs > cut_after_segs) {
                    cut = true;
                }
            }
            if (!cut) {
                pending.push_back(f);
            }
        }
    }
};

bool bus_send(void *, const hal_can_frame_t *frame)
{
    host_hal_can_inject(frame);
    return true;
}

int bus_recv(void *ctx, hal_can_frame_t *frame, int timeout_ms)
{
    auto *b = static_cast<Bus *>(ctx);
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

int bus_connect(void *ctx, const char *, uint16_t, servoctl_io_t *io, FILE *)
{
    io->ctx = ctx;
    io->send = bus_send;
    io->recv = bus_recv;
    io->now_us = bus_now_us;
    return SERVOCTL_EXIT_OK;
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

std::string read_file(const std::string &path)
{
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string temp_path(const char *name)
{
    return ::testing::TempDir() + "commission_" + std::to_string((long)getpid()) + "_" + name;
}

// The paper plant with the command's sign reversed (a motor wired the other way round).
plant_t g_inner;
void rev_reset(void *, double y0) { g_inner.ops->reset(g_inner.self, y0); }
double rev_measure(void *) { return g_inner.ops->measure_mm(g_inner.self); }
double rev_position(const void *) { return g_inner.ops->position_mm(g_inner.self); }
void rev_step(void *, double u, double w) { g_inner.ops->step(g_inner.self, -u, w); }
void rev_enable(void *, bool on)
{
    if (g_inner.ops->set_enable != nullptr) {
        g_inner.ops->set_enable(g_inner.self, on);
    }
}
const plant_ops_t k_reversed_ops = {"reversed", rev_reset, rev_measure, rev_position, rev_step, rev_enable};

struct Result {
    int rc;
    std::string out, err;
};

class Commission : public ::testing::Test {
protected:
    void SetUp() override
    {
        ASSERT_EQ(sim_plant_open("paper", &plant_), 0);
        host_hal_nvm_erase();
        boot(&plant_);
    }

    void boot(plant_t *p)
    {
        host_hal_reset(p, 0.0, 0.005, kRateHz);
        servo_init();
        bus_ = Bus{};
        bus_.tick();
        bus_.pending.clear();
    }

    // scope and commission get the rate (the drive's ctrl_rate_hz is 0: the board's nominal).
    Result run(std::vector<std::string> args)
    {
        if (add_rate_ && !args.empty() && (args[0] == "scope" || args[0] == "commission")) {
            args.insert(args.begin() + 1, {"--rate-hz", std::to_string(kRateHz)});
        }
        args.insert(args.begin(), "servoctl");
        std::vector<char *> argv;
        for (auto &a : args) {
            argv.push_back(a.data());
        }
        argv.push_back(nullptr);
        FILE *out = std::tmpfile();
        FILE *err = std::tmpfile();
        const servoctl_env_t env = {bus_connect, nullptr, &bus_, out, err, stdin, false, nullptr};
        Result r;
        r.rc = servoctl_main((int)args.size(), argv.data(), &env);
        r.out = slurp(out);
        r.err = slurp(err);
        std::fclose(out);
        std::fclose(err);
        bus_.pending.clear();
        return r;
    }

    // Every parameter's value as `get` prints it.
    std::map<std::string, std::string> params()
    {
        std::map<std::string, std::string> m;
        for (int32_t i = 0; i < params_count(); ++i) {
            const std::string name = params_desc(i)->name;
            const Result r = run({"get", name});
            EXPECT_EQ(r.rc, 0) << name << ": " << r.err;
            m[name] = r.out;
        }
        return m;
    }

    uint16_t state()
    {
        const Result r = run({"status"});
        EXPECT_EQ(r.rc, 0);
        for (uint16_t s = 0; s <= SERVO_STATE_FAULT; ++s) {
            if (r.out.rfind(std::string("state=") + servoctl_state_name(s) + " ", 0) == 0) {
                return s;
            }
        }
        return 0xFFFFu;
    }

    // A failing commissioning: its status, the report's stage and reason, nothing changed.
    void expect_refused_unchanged(const std::vector<std::string> &extra, int rc, const std::string &stage,
                                  const std::string &reason_part)
    {
        const auto before = params();
        std::vector<std::string> args = {"commission", "--report", report_};
        args.insert(args.end(), extra.begin(), extra.end());
        const Result r = run(args);
        EXPECT_EQ(r.rc, rc) << r.err;
        const std::string rep = read_file(report_);
        EXPECT_NE(rep.find("\"result\":\"failed\""), std::string::npos) << rep;
        EXPECT_NE(rep.find("\"stage\":\"" + stage + "\""), std::string::npos) << rep;
        EXPECT_NE(rep.find(reason_part), std::string::npos) << rep << "\n" << r.err;
        EXPECT_EQ(params(), before) << "a failed commissioning leaves every parameter as it was";
        EXPECT_NE(state(), SERVO_STATE_TRACKING);
    }

    plant_t plant_{};
    Bus bus_;
    bool add_rate_ = true;
    std::string report_ = temp_path("report.json");
    std::string out_ = temp_path("params.txt");
};

// The recorder armed at once, the capture uploaded and written as CSV: a header and one row per
// record of the whole buffer (RECORDER_CAPACITY), the drive DISABLED in every row.
TEST_F(Commission, ScopeWritesTheWholeCaptureAsCsv)
{
    const std::string csv = temp_path("scope.csv");
    const Result r = run({"scope", "--csv", csv});
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.out.find("records=" + std::to_string(RECORDER_CAPACITY)), std::string::npos) << r.out;
    std::ifstream in(csv);
    std::string line;
    int rows = -1;
    while (std::getline(in, line)) {
        if (rows >= 0) {
            EXPECT_NE(line.find(",DISABLED,"), std::string::npos) << line;
        }
        rows += 1;
    }
    EXPECT_EQ(rows, RECORDER_CAPACITY);
}

// A trigger that never fires: stopped after --wait-s, what was recorded written, status 0.
TEST_F(Commission, ScopeStopsACaptureWhoseTriggerNeverFires)
{
    const std::string csv = temp_path("scope_stop.csv");
    const Result r = run({"scope", "--trigger", "state:TRACKING", "--pre", "50", "--wait-s", "1", "--csv", csv});
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.err.find("stopped"), std::string::npos) << r.err;
    EXPECT_NE(r.out.find("stopped="), std::string::npos) << r.out;
}

TEST_F(Commission, ScopeRefusesBadArgumentsBeforeSendingAnything)
{
    for (const auto &bad : std::vector<std::vector<std::string>>{
             {"scope"},                                           // no --csv
             {"scope", "--trigger", "state:NOPE", "--csv", "x"},  // unknown state
             {"scope", "--trigger", "rise:volts:1", "--csv", "x"}, // unknown channel
             {"scope", "--pre", "10", "--csv", "x"},              // pre-trigger with now
             {"scope", "--decimation", "0", "--csv", "x"}}) {
        const Result r = run(bad);
        EXPECT_EQ(r.rc, SERVOCTL_EXIT_USAGE) << bad.back();
    }
}

// From the defaults: identified, verified, saved. The parameter file holds the model the drive
// now runs, and the drive's NVM holds it too (RESTORE from NVM gives it back).
TEST_F(Commission, CommissionsThePaperAxisFromTheDefaults)
{
    const Result r = run({"commission", "--report", report_, "--out", out_});
    ASSERT_EQ(r.rc, 0) << r.err;
    const std::string rep = read_file(report_);
    EXPECT_NE(rep.find("\"result\":\"ok\""), std::string::npos) << rep;
    EXPECT_NE(rep.find("\"saved\":true"), std::string::npos) << rep;
    const std::string file = read_file(out_);
    ASSERT_NE(file.find("model_na"), std::string::npos) << file;
    EXPECT_EQ(state(), SERVO_STATE_DISABLED) << "commissioning from DISABLED ends DISABLED";
    const auto after = params();
    ASSERT_EQ(run({"restore"}).rc, 0);
    EXPECT_EQ(params(), after) << "what the drive runs is what it saved";
}

// ctrl_rate_hz 0 (the board's nominal rate, which no frame carries) and no --rate-hz: the rate is
// measured from the heartbeats (hb_period_s 1 s: consecutive heartbeats are rate ticks apart) and
// hb_period_s put back; the report says 100 Hz, the host board's rate here.
TEST_F(Commission, TheRateIsMeasuredWhenNoneIsGiven)
{
    add_rate_ = false;
    const auto before = params();
    const Result r = run({"commission", "--dry-run", "--report", report_, "--out", out_});
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(r.err.find("the drive runs at 100 Hz (measured"), std::string::npos) << r.err;
    EXPECT_NE(read_file(report_).find("\"rate_hz\":100,"), std::string::npos);
    EXPECT_EQ(params(), before) << "hb_period_s is put back";
}

TEST_F(Commission, DryRunWritesNothingToTheDrive)
{
    const auto before = params();
    const Result r = run({"commission", "--dry-run", "--report", report_, "--out", out_});
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_NE(read_file(report_).find("\"result\":\"dry-run\""), std::string::npos);
    EXPECT_NE(read_file(out_).find("model_na"), std::string::npos) << "the file is written: the parameters are not";
    EXPECT_EQ(params(), before);
    EXPECT_EQ(state(), SERVO_STATE_DISABLED);
}

TEST_F(Commission, AWindowTooSmallForTheExcitationIsRefused)
{
    // 1 V of PRBS moves the paper's axis by about a millimetre (b1 + b2 = 0.7 mm/V per tick of a
    // held bit): a 0.02 mm window (4 counts) is left at once.
    expect_refused_unchanged({"--window", "0.02"}, SERVOCTL_EXIT_REFUSED, "excitation", "window");
}

// An axis that does not move: HOLD's command runs into its clamp (the excitation ends at its
// saturation bound), and the records name the cause, not the symptom.
TEST_F(Commission, AnAxisWithTheAmplifierOffIsRefused)
{
    host_hal_set_output_limit(1e-9); // the amplifier outputs nothing (0 would mean no limit)
    expect_refused_unchanged({}, SERVOCTL_EXIT_REFUSED, "excitation", "did not move");
}

TEST_F(Commission, AFrozenEncoderIsRefused)
{
    host_hal_set_encoder_hold(true);
    expect_refused_unchanged({}, SERVOCTL_EXIT_REFUSED, "excitation", "did not move");
}

TEST_F(Commission, AReversedDirectionIsNamed)
{
    static plant_t reversed;
    g_inner = plant_;
    reversed = plant_;
    reversed.ops = &k_reversed_ops;
    boot(&reversed);
    const auto before = params();
    const Result r = run({"commission", "--report", report_});
    EXPECT_EQ(r.rc, SERVOCTL_EXIT_REFUSED) << r.err;
    EXPECT_NE(read_file(report_).find("direction reversed"), std::string::npos) << read_file(report_) << r.err;
    host_hal_reset(&reversed, 0.0, 0.005, kRateHz); // clear the fault the run-away left
    EXPECT_EQ(params(), before);
}

TEST_F(Commission, ACaptureWhoseCrcFailsStopsTheCommissioning)
{
    bus_.corrupt_seg_at = 40;
    const auto before = params();
    const Result r = run({"commission", "--report", report_});
    EXPECT_EQ(r.rc, SERVOCTL_EXIT_BAD_DATA) << r.err;
    EXPECT_NE(r.err.find("CRC"), std::string::npos) << r.err;
    EXPECT_EQ(params(), before);
}

TEST_F(Commission, ATransferCutHalfWayStopsTheCommissioningAndTheDriveStaysUsable)
{
    bus_.cut_after_segs = 300;
    const Result r = run({"commission", "--report", report_});
    EXPECT_EQ(r.rc, SERVOCTL_EXIT_NO_ANSWER) << r.err;
    bus_.cut = false;
    bus_.cut_after_segs = -1;
    // The drive times its transfer out (3 s) and answers again; with the host gone its watchdog
    // disabled the amplifier.
    for (int i = 0; i < 4 * kRateHz; ++i) {
        bus_.tick();
    }
    bus_.pending.clear();
    EXPECT_NE(state(), SERVO_STATE_TRACKING);
    const std::string csv = temp_path("after_cut.csv");
    EXPECT_EQ(run({"scope", "--csv", csv}).rc, 0) << "a new upload works after the cut one";
}

} // namespace
