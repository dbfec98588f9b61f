// SPDX-License-Identifier: MIT
// The SocketCAN transport: the pure conversions both ways and their refusals, error frames,
// socketcan_open's statuses, and servo_sim drive --can's command line. Where the kernel has
// PF_CAN and a vcan0 (not on this project's machines: the guest test covers them), the socket
// and the drive run for real; elsewhere those tests check what this kernel allows, then skip.
#include <gtest/gtest.h>

#include <cstdlib>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <linux/can.h>
#include <linux/can/error.h>

extern "C" {
#include "sim/socketcan.h"
}

namespace {

hal_can_frame_t hal_frame(uint32_t id, uint16_t dlc, uint16_t seed)
{
    hal_can_frame_t f;
    std::memset(&f, 0, sizeof f);
    f.id = id;
    f.dlc = dlc;
    for (uint16_t i = 0; i < dlc && i < 8; ++i) { // dlc 9 is built to be refused
        f.data[i] = (uint16_t)((seed + 37u * i) & 0xFFu);
    }
    return f;
}

void expect_same(const hal_can_frame_t &a, const hal_can_frame_t &b)
{
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.dlc, b.dlc);
    for (int i = 0; i < 8; ++i) {
        EXPECT_EQ(a.data[i], b.data[i]) << "byte " << i;
    }
}

struct can_frame err_frame(uint32_t classes, uint8_t crtl)
{
    struct can_frame cf;
    std::memset(&cf, 0, sizeof cf);
    cf.can_id = CAN_ERR_FLAG | classes;
    cf.can_dlc = CAN_ERR_DLC;
    cf.data[1] = crtl;
    return cf;
}

// True when this kernel opens a raw CAN socket at all (not on this project's machines).
bool kernel_has_pf_can()
{
    const int fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (fd < 0) {
        return false;
    }
    close(fd);
    return true;
}

std::string temp_path(const std::string &what)
{
    const ::testing::TestInfo *ti = ::testing::UnitTest::GetInstance()->current_test_info();
    return ::testing::TempDir() + "socketcan_" + std::to_string(getpid()) + "_" + (ti != nullptr ? ti->name() : "x") +
           "_" + what;
}

std::string read_text(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

std::vector<std::string> lines_of(const std::string &text)
{
    std::vector<std::string> v;
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l)) {
        v.push_back(l);
    }
    return v;
}

// servo_sim drive ARGS as a child: stdout and stderr into files of the test's own.
struct Child {
    pid_t pid = -1;
    std::string out_path, err_path;
};

Child spawn_drive(const std::vector<std::string> &args)
{
    Child c;
    c.out_path = temp_path("out.txt");
    c.err_path = temp_path("err.txt");
    // The build's servo_sim, unless the environment names another (the guest kernel's image holds
    // it at /bin/servo_sim, and its /tmp hides a build tree that lives under /tmp).
    const char *exe = std::getenv("SERVO_SIM_EXE");
    std::vector<std::string> argv_s = {(exe != nullptr && exe[0] != '\0') ? exe : SERVO_SIM_EXE, "drive"};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    c.pid = fork();
    if (c.pid == 0) {
        const int o = open(c.out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        const int e = open(c.err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (o < 0 || e < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0) {
            _exit(127);
        }
        std::vector<char *> argv;
        for (std::string &s : argv_s) {
            argv.push_back(&s[0]);
        }
        argv.push_back(nullptr);
        execv(argv[0], argv.data());
        _exit(127);
    }
    return c;
}

struct Done {
    int status = -1; // exit status, -1 when killed by a signal
    std::string out, err;
};

Done wait_drive(const Child &c)
{
    Done d;
    int st = 0;
    if (c.pid > 0 && waitpid(c.pid, &st, 0) == c.pid && WIFEXITED(st)) {
        d.status = WEXITSTATUS(st);
    }
    d.out = read_text(c.out_path);
    d.err = read_text(c.err_path);
    std::remove(c.out_path.c_str());
    std::remove(c.err_path.c_str());
    return d;
}

Done run_drive(const std::vector<std::string> &args) { return wait_drive(spawn_drive(args)); }

// The summary line at exit, as the guest test parses it.
const std::regex kSummary("drive: ticks=([0-9]+) overruns=([0-9]+) late_max_us=([0-9.]+) late_rms_us=([0-9.]+) "
                          "rx=([0-9]+) tx=([0-9]+) tx_dropped=([0-9]+) bus_off=([01]) rx_dropped=([0-9]+) "
                          "err_frames=([0-9]+) stop=(duration|sigint|sigterm|error)");

// ---- the pure conversions ----

TEST(SocketcanCodec, EveryDlcRoundTripsAtBothEndsOfTheIdRange)
{
    for (uint32_t id : {0x000u, 0x021u, 0x7FFu}) {
        for (uint16_t dlc = 0; dlc <= 8; ++dlc) {
            const hal_can_frame_t in = hal_frame(id, dlc, (uint16_t)(200u + dlc));
            struct can_frame cf;
            ASSERT_TRUE(socketcan_encode(&in, &cf)) << "id " << id << " dlc " << dlc;
            EXPECT_EQ(cf.can_id, id); // no EFF, RTR or ERR flag
            EXPECT_EQ(cf.can_dlc, dlc);
            for (int i = 0; i < 8; ++i) {
                EXPECT_EQ(cf.data[i], i < dlc ? in.data[i] : 0u) << "byte " << i;
            }
            hal_can_frame_t back;
            std::memset(&back, 0xA5, sizeof back);
            ASSERT_EQ(socketcan_decode(&cf, &back, nullptr), SOCKETCAN_RX_FRAME);
            expect_same(in, back);
        }
    }
}

TEST(SocketcanCodec, DecodesKernelFramesAndClearsBytesBeyondTheLength)
{
    for (uint32_t id : {0x000u, 0x7FFu}) {
        for (uint8_t len = 0; len <= 8; ++len) {
            struct can_frame cf;
            std::memset(&cf, 0, sizeof cf);
            cf.can_id = id;
            cf.can_dlc = len;
            for (int i = 0; i < 8; ++i) {
                cf.data[i] = (uint8_t)(0xF0 + i); // bytes past len are stale in a real buffer
            }
            hal_can_frame_t f;
            std::memset(&f, 0xA5, sizeof f);
            ASSERT_EQ(socketcan_decode(&cf, &f, nullptr), SOCKETCAN_RX_FRAME);
            EXPECT_EQ(f.id, id);
            EXPECT_EQ(f.dlc, len);
            for (int i = 0; i < 8; ++i) {
                EXPECT_EQ(f.data[i], i < len ? 0xF0 + i : 0) << "len " << (int)len << " byte " << i;
            }
            struct can_frame again;
            ASSERT_TRUE(socketcan_encode(&f, &again));
            EXPECT_EQ(again.can_id, cf.can_id);
            EXPECT_EQ(again.can_dlc, cf.can_dlc);
            EXPECT_EQ(std::memcmp(again.data, cf.data, len), 0);
        }
    }
}

TEST(SocketcanCodec, EncodeRefusesWhatIsNotAClassicStandardFrame)
{
    struct can_frame cf;
    hal_can_frame_t f = hal_frame(0x800u, 8, 1);
    EXPECT_FALSE(socketcan_encode(&f, &cf)) << "id above 0x7FF";
    f = hal_frame(0x1FFFFFFFu, 8, 1);
    EXPECT_FALSE(socketcan_encode(&f, &cf)) << "a 29-bit id";
    f = hal_frame(0x021u, 9, 1);
    EXPECT_FALSE(socketcan_encode(&f, &cf)) << "dlc 9";
    f = hal_frame(0x021u, 8, 1);
    f.data[7] = 256;
    EXPECT_FALSE(socketcan_encode(&f, &cf)) << "byte 256";
    f = hal_frame(0x021u, 3, 1);
    f.data[0] = 0xFFFF;
    EXPECT_FALSE(socketcan_encode(&f, &cf)) << "byte 0xFFFF";
    // A byte past the length is not part of the frame: neither checked nor sent.
    f = hal_frame(0x021u, 3, 1);
    f.data[5] = 0x1234;
    ASSERT_TRUE(socketcan_encode(&f, &cf));
    EXPECT_EQ(cf.data[5], 0u);
}

TEST(SocketcanCodec, DecodeRefusesExtendedRemoteAndOversizeFrames)
{
    struct can_frame cf;
    std::memset(&cf, 0, sizeof cf);
    hal_can_frame_t f;
    cf.can_id = CAN_EFF_FLAG | 0x021u;
    cf.can_dlc = 8;
    EXPECT_EQ(socketcan_decode(&cf, &f, nullptr), SOCKETCAN_RX_FAIL) << "extended";
    cf.can_id = CAN_RTR_FLAG | 0x021u;
    cf.can_dlc = 0;
    EXPECT_EQ(socketcan_decode(&cf, &f, nullptr), SOCKETCAN_RX_FAIL) << "remote";
    cf.can_id = CAN_EFF_FLAG | CAN_RTR_FLAG | 0x021u;
    EXPECT_EQ(socketcan_decode(&cf, &f, nullptr), SOCKETCAN_RX_FAIL) << "extended remote";
    cf.can_id = 0x021u;
    for (uint8_t len : {9, 15, 64, 255}) {
        cf.can_dlc = len;
        EXPECT_EQ(socketcan_decode(&cf, &f, nullptr), SOCKETCAN_RX_FAIL) << "len " << (int)len;
    }
}

TEST(SocketcanCodec, ErrorFramesDecodeIntoTheirClasses)
{
    socketcan_err_t e;
    hal_can_frame_t f = hal_frame(0x123u, 2, 9);
    const hal_can_frame_t before = f;

    struct can_frame cf = err_frame(CAN_ERR_BUSOFF, 0);
    ASSERT_EQ(socketcan_decode(&cf, &f, &e), SOCKETCAN_RX_ERROR_FRAME);
    EXPECT_TRUE(e.bus_off);
    EXPECT_FALSE(e.error_passive);
    EXPECT_FALSE(e.restarted);
    EXPECT_EQ(e.class_bits, (uint32_t)CAN_ERR_BUSOFF);
    expect_same(f, before); // an error frame is no data frame

    cf = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
    ASSERT_EQ(socketcan_decode(&cf, &f, &e), SOCKETCAN_RX_ERROR_FRAME);
    EXPECT_FALSE(e.bus_off);
    EXPECT_TRUE(e.error_passive);
    cf = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE);
    ASSERT_EQ(socketcan_decode(&cf, &f, &e), SOCKETCAN_RX_ERROR_FRAME);
    EXPECT_TRUE(e.error_passive);
    cf = err_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING);
    ASSERT_EQ(socketcan_decode(&cf, &f, &e), SOCKETCAN_RX_ERROR_FRAME);
    EXPECT_FALSE(e.error_passive) << "a warning is not error passive";
    cf = err_frame(CAN_ERR_RESTARTED, 0);
    ASSERT_EQ(socketcan_decode(&cf, &f, &e), SOCKETCAN_RX_ERROR_FRAME);
    EXPECT_TRUE(e.restarted);
    EXPECT_FALSE(e.bus_off);

    // Several classes at once, as a controller reports bus-off with its state.
    cf = err_frame(CAN_ERR_BUSOFF | CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
    ASSERT_EQ(socketcan_decode(&cf, &f, &e), SOCKETCAN_RX_ERROR_FRAME);
    EXPECT_TRUE(e.bus_off);
    EXPECT_TRUE(e.error_passive);
    EXPECT_EQ(e.class_bits, (uint32_t)(CAN_ERR_BUSOFF | CAN_ERR_CRTL));

    cf = err_frame(CAN_ERR_BUSOFF, 0);
    EXPECT_EQ(socketcan_decode(&cf, &f, nullptr), SOCKETCAN_RX_ERROR_FRAME) << "err may be NULL";
}

// ---- the socket ----

TEST(SocketcanOpen, AMissingInterfaceIsNoIfaceOrNoCanWithOneLineWhy)
{
    socketcan_t s;
    char why[160];
    const socketcan_status_t st = socketcan_open(&s, "nosuchcan0", 0x020u, 0x7E0u, true, why, sizeof why);
    if (kernel_has_pf_can()) {
        EXPECT_EQ(st, SOCKETCAN_NO_IFACE);
    } else {
        EXPECT_TRUE(st == SOCKETCAN_NO_IFACE || st == SOCKETCAN_NO_CAN) << st;
    }
    EXPECT_EQ(s.fd, -1);
    EXPECT_GT(std::strlen(why), 0u);
    EXPECT_EQ(std::strchr(why, '\n'), nullptr);
    EXPECT_NE(std::string(why).find("nosuchcan0"), std::string::npos) << why;
    socketcan_close(&s); // idempotent on a socket that never opened
    socketcan_close(&s);
}

TEST(SocketcanOpen, BadNamesAreNoIface)
{
    socketcan_t s;
    char why[160];
    EXPECT_EQ(socketcan_open(&s, "", 0, 0, false, why, sizeof why), SOCKETCAN_NO_IFACE);
    EXPECT_EQ(socketcan_open(&s, "a_name_longer_than_ifnamsiz_allows", 0, 0, false, why, sizeof why),
              SOCKETCAN_NO_IFACE);
    // The name is looked up before the socket is made: NO_IFACE with or without PF_CAN.
    EXPECT_EQ(socketcan_open(&s, "nosuchcan0", 0, 0, false, nullptr, 0), SOCKETCAN_NO_IFACE) << "why may be NULL";
    EXPECT_EQ(s.fd, -1);
}

TEST(SocketcanOpen, AClosedSocketRefusesEverything)
{
    socketcan_t s = {-1, 0, ""};
    const hal_can_frame_t f = hal_frame(0x020u, 8, 0);
    hal_can_frame_t r;
    errno = 0;
    EXPECT_FALSE(socketcan_send(&s, &f));
    EXPECT_EQ(errno, EBADF);
    EXPECT_EQ(socketcan_recv(&s, &r, nullptr, 0), SOCKETCAN_RX_FAIL);
    EXPECT_FALSE(socketcan_set_filter(&s, 0x020u, 0x7E0u));
    const uint32_t m[1] = {0};
    EXPECT_FALSE(socketcan_set_filters(&s, m, m, 1));
}

TEST(SocketcanOpen, AnInterfaceThatIsNotCanIsRefused)
{
    // lo exists everywhere: without PF_CAN that is NO_CAN, with it bind refuses a non-CAN device.
    socketcan_t s;
    char why[160];
    const socketcan_status_t st = socketcan_open(&s, "lo", 0, 0, false, why, sizeof why);
    EXPECT_EQ(st, kernel_has_pf_can() ? SOCKETCAN_NO_IFACE : SOCKETCAN_NO_CAN) << why;
    EXPECT_EQ(s.fd, -1);
}

// On vcan0 where the kernel has one: the node filter, no own frames, several filters, none.
TEST(SocketcanVcan, FilterAndLoopbackOnVcan0)
{
    socketcan_t a, b;
    char why[160];
    const socketcan_status_t st = socketcan_open(&a, "vcan0", 0x020u, 0x7E0u, true, why, sizeof why);
    if (st != SOCKETCAN_OK) {
        // What this kernel allows is still checked: a clear status and reason, nothing left open.
        EXPECT_TRUE(st == SOCKETCAN_NO_CAN || st == SOCKETCAN_NO_IFACE) << why;
        if (st == SOCKETCAN_NO_CAN) {
            EXPECT_FALSE(kernel_has_pf_can()) << why; // NO_CAN only where socket(PF_CAN) fails
        }
        EXPECT_GT(std::strlen(why), 0u);
        EXPECT_EQ(a.fd, -1);
        GTEST_SKIP() << "no vcan0 here (" << why << "): the guest-kernel test runs this";
    }
    ASSERT_EQ(socketcan_open(&b, "vcan0", 0, 0, false, why, sizeof why), SOCKETCAN_OK) << why;
    hal_can_frame_t r;
    while (socketcan_recv(&a, &r, nullptr, 0) != SOCKETCAN_RX_TIMEOUT) { // stale traffic
    }
    for (uint32_t id : {0x040u, 0x7FFu, 0x021u, 0x03Fu, 0x000u}) {
        const hal_can_frame_t f = hal_frame(id, (uint16_t)(id & 7u), (uint16_t)id);
        ASSERT_TRUE(socketcan_send(&b, &f)) << std::strerror(errno);
    }
    socketcan_err_t e;
    ASSERT_EQ(socketcan_recv(&a, &r, &e, 1000), SOCKETCAN_RX_FRAME);
    expect_same(r, hal_frame(0x021u, 1, 0x021u));
    ASSERT_EQ(socketcan_recv(&a, &r, &e, 1000), SOCKETCAN_RX_FRAME);
    expect_same(r, hal_frame(0x03Fu, 7, 0x03Fu));
    EXPECT_EQ(socketcan_recv(&a, &r, &e, 100), SOCKETCAN_RX_TIMEOUT) << "other nodes filtered by the kernel";
    EXPECT_EQ(socketcan_recv(&b, &r, nullptr, 100), SOCKETCAN_RX_TIMEOUT) << "own frames are not looped back";

    const uint32_t match[2] = {0x020u, 0x040u}, mask[2] = {0x7E0u, 0x7E0u};
    ASSERT_TRUE(socketcan_set_filters(&a, match, mask, 2));
    const hal_can_frame_t f40 = hal_frame(0x041u, 8, 3), f60 = hal_frame(0x060u, 8, 4);
    ASSERT_TRUE(socketcan_send(&b, &f60));
    ASSERT_TRUE(socketcan_send(&b, &f40));
    ASSERT_EQ(socketcan_recv(&a, &r, &e, 1000), SOCKETCAN_RX_FRAME);
    expect_same(r, f40);
    ASSERT_TRUE(socketcan_set_filters(&a, match, mask, 0));
    ASSERT_TRUE(socketcan_send(&b, &f40));
    EXPECT_EQ(socketcan_recv(&a, &r, &e, 100), SOCKETCAN_RX_TIMEOUT) << "no filter: nothing";
    EXPECT_FALSE(socketcan_set_filters(&a, match, mask, SOCKETCAN_MAX_FILTERS + 1));
    socketcan_close(&a);
    socketcan_close(&b);
}

// ---- servo_sim drive --can ----

TEST(DriveCan, AMissingInterfaceIsOneLineAndStatus2)
{
    const Done d = run_drive({"--can", "nosuchcan0", "--duration", "1"});
    EXPECT_EQ(d.status, 2) << d.err;
    const std::vector<std::string> l = lines_of(d.err);
    ASSERT_EQ(l.size(), 1u) << d.err;
    EXPECT_NE(l[0].find("nosuchcan0"), std::string::npos) << l[0];
    EXPECT_EQ(d.out, "");
}

TEST(DriveCan, DurationIsValidated)
{
    for (const char *v : {"0", "-1", "nan", "inf", "abc", "1e12"}) {
        const Done d = run_drive({"--can", "nosuchcan0", "--duration", v});
        EXPECT_EQ(d.status, 2) << v << ": " << d.err;
        EXPECT_NE(d.err.find("--duration"), std::string::npos) << v << ": " << d.err;
    }
    const Done missing = run_drive({"--can", "nosuchcan0", "--duration"});
    EXPECT_EQ(missing.status, 2) << missing.err;
    const Done no_can = run_drive({"--duration", "1"});
    EXPECT_EQ(no_can.status, 2) << "--duration without --can: " << no_can.err;
    EXPECT_NE(no_can.err.find("--duration"), std::string::npos) << no_can.err;
}

TEST(DriveCan, LogAndCanAreMutuallyExclusive)
{
    for (const std::vector<std::string> &a : std::vector<std::vector<std::string>>{
             {"--can", "nosuchcan0", "--log", "-"},
             {"--log", "/dev/null", "--can", "nosuchcan0"},
             {"--can", "nosuchcan0", "--tail", "1"},
             {"--can", "nosuchcan0", "--max-gap", "10"}}) {
        const Done d = run_drive(a);
        EXPECT_EQ(d.status, 2) << a[2] << ": " << d.err;
        EXPECT_EQ(lines_of(d.err).size(), 1u) << d.err;
        EXPECT_NE(d.err.find("--can"), std::string::npos) << d.err;
    }
}

TEST(DriveCan, HelpNamesTheCanOptionsAndTheSummary)
{
    const Done d = run_drive({"--help"});
    EXPECT_EQ(d.status, 0);
    for (const char *w : {"--can IFACE", "--duration S", "SIGINT/SIGTERM", "late_max_us", "tx_dropped"}) {
        EXPECT_NE(d.out.find(w), std::string::npos) << w;
    }
}

// The drive on vcan0 for 2 s: it boots, answers ENABLE, heartbeats, stops by itself, summarises.
TEST(DriveCan, RunsOnVcan0WhereTheKernelHasIt)
{
    socketcan_t host;
    char why[160];
    const socketcan_status_t st = socketcan_open(&host, "vcan0", 0x020u, 0x7E0u, false, why, sizeof why);
    if (st != SOCKETCAN_OK) {
        // Here the drive must refuse the same interface with one line and status 2.
        const Done d = run_drive({"--can", "vcan0", "--duration", "1"});
        EXPECT_EQ(d.status, 2) << d.err;
        EXPECT_EQ(lines_of(d.err).size(), 1u) << d.err;
        GTEST_SKIP() << "no vcan0 here (" << why << "): the guest-kernel test runs the drive on one";
    }
    const Child c = spawn_drive({"--can", "vcan0", "--duration", "2"});
    hal_can_frame_t r;
    bool heartbeat = false;
    for (int i = 0; i < 200 && !heartbeat; ++i) {
        heartbeat = socketcan_recv(&host, &r, nullptr, 50) == SOCKETCAN_RX_FRAME && r.id == 0x020u;
    }
    EXPECT_TRUE(heartbeat) << "no heartbeat from node 1";
    hal_can_frame_t enable;
    std::memset(&enable, 0, sizeof enable);
    enable.id = 0x022u;
    enable.dlc = 8;
    ASSERT_TRUE(socketcan_send(&host, &enable)) << std::strerror(errno);
    bool replied = false;
    for (int i = 0; i < 100 && !replied; ++i) {
        replied = socketcan_recv(&host, &r, nullptr, 50) == SOCKETCAN_RX_FRAME && r.id == 0x031u;
    }
    ASSERT_TRUE(replied) << "no REPLY to ENABLE";
    EXPECT_EQ(r.data[0], 0x02u) << "the REPLY answers ENABLE";
    EXPECT_EQ(r.data[1], 0u) << "ENABLE accepted";
    socketcan_close(&host);
    const Done d = wait_drive(c);
    EXPECT_EQ(d.status, 0) << d.err;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(d.err, m, kSummary)) << d.err;
    EXPECT_EQ(m[1].str(), "200") << "2 s at 100 Hz";
    EXPECT_EQ(m[11].str(), "duration");
    EXPECT_GE(std::stoul(m[5].str()), 1u) << "rx counts ENABLE";
    EXPECT_NE(d.err.find("drive: ready iface=vcan0 node=1 rate_hz=100"), std::string::npos) << d.err;
}

// SIGTERM ends the run cleanly with the summary (vcan0 only); elsewhere the summary's format is
// still pinned by the regex above against a sample line.
TEST(DriveCan, SigtermStopsCleanlyWithTheSummary)
{
    const std::string sample = "drive: ticks=12 overruns=0 late_max_us=85.2 late_rms_us=12.0 rx=3 tx=40 tx_dropped=0 "
                               "bus_off=0 rx_dropped=0 err_frames=0 stop=sigterm";
    EXPECT_TRUE(std::regex_match(sample, kSummary));
    if (!kernel_has_pf_can()) {
        GTEST_SKIP() << "no PF_CAN in this kernel: the guest-kernel test signals the drive";
    }
    socketcan_t probe;
    char why[160];
    if (socketcan_open(&probe, "vcan0", 0, 0, false, why, sizeof why) != SOCKETCAN_OK) {
        GTEST_SKIP() << "no vcan0 (" << why << ")";
    }
    socketcan_close(&probe);
    const Child c = spawn_drive({"--can", "vcan0"});
    struct timespec pause = {0, 500000000L};
    nanosleep(&pause, nullptr);
    ASSERT_EQ(kill(c.pid, SIGTERM), 0);
    const Done d = wait_drive(c);
    EXPECT_EQ(d.status, 0) << d.err;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(d.err, m, kSummary)) << d.err;
    EXPECT_EQ(m[11].str(), "sigterm");
}

} // namespace
