// SPDX-License-Identifier: MIT
// The safety envelope (issue 16): on a healthy axis, whatever the host sends and whenever it falls
// silent, the reference comes to rest inside [pos_min_mm, pos_max_mm] and neither SOFT_LIMIT nor
// FOLLOWING (nor STALL, nor ENCODER) latches. A command that would break it is refused with its
// reason, or made safe. The real firmware on the host board against both plants (fault_harness.h).
//
// 1. The three reproductions of the review (each failed on the drive before the fix: the note on
//    issue 16 lists the FAULT lines they printed then).
// 2. A seeded random-session test: sessions of moves, resumed moves, retargets, limits narrowed and
//    widened in every state, tracking paths touching a limit, motion-limit changes, host silence,
//    DISABLE and CLEAR_FAULTS, checked every tick. `--sessions N --seed S` for the long benchmark.
#include "fault_harness.h"

extern "C" {
#include "servo/app/move_profile.h"
#include "servo/app/trk_ref.h"
#include "sim/disturbance.h"
}

#include <cstdint>
#include <cstdlib>
#include <cstring>

namespace {

using namespace fault;

int g_sessions = 150;         // per plant in the default run (--sessions)
uint64_t g_seed = 0x5EED16u;  // --seed
int g_session_ticks = 2000;   // 20 s at 100 Hz (--ticks)
uint64_t g_one_session = 0;   // --session SEED: only that session (a failure's seed), verbose

constexpr uint16_t kForbidden = SERVO_FAULT_SOFT_LIMIT | SERVO_FAULT_FOLLOWING | SERVO_FAULT_STALL |
                                SERVO_FAULT_ENCODER | SERVO_FAULT_NOT_FINITE;

uint16_t idx(const char *name) { return (uint16_t)param_index(name); }

class EnvelopeP : public ::testing::TestWithParam<const char *> {
protected:
    void SetUp() override { d.boot(); }
    Drive d{GetParam()};

    /** Run until the state is st (at most n ticks); true when reached. */
    bool run_until_state(uint16_t st, int n)
    {
        for (int i = 0; i < n; ++i) {
            if (d.last().state == st) {
                return true;
            }
            d.run(1);
        }
        return d.last().state == st;
    }

    /** Run until the reference rests (MOVE_DONE or ref_rest), at most n ticks. */
    bool run_until_rest(int n)
    {
        for (int i = 0; i < n; ++i) {
            if (d.last().ref_rest != 0u) {
                return true;
            }
            d.run(1);
        }
        return d.last().ref_rest != 0u;
    }
};

// Review defect 1: ENABLE, MOVE_TO 150, SET_MODE 1 while on the way (held near 63 mm), then
// pos_max_mm := 100 in HOLD at rest (accepted: the reference rests at 63 mm), then SET_MODE 2. It
// was accepted and resumed the old target: FAULT 0x004 at 100.5 mm at 100 mm/s, amplifier off.
// Required: SET_MODE 2 refused (range: the target lies outside the present limits), no fault.
TEST_P(EnvelopeP, ResumingATargetOutsideNarrowedLimitsIsRefused)
{
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(150.0f)), SERVO_OK);
    d.run(60);
    ASSERT_EQ(d.send(set_mode(SERVO_STATE_HOLD)), SERVO_OK);
    ASSERT_TRUE(run_until_rest(200));
    const float held = d.last().ref_mm;
    EXPECT_GT(held, 50.0f);
    EXPECT_LT(held, 100.0f);
    ASSERT_EQ(d.send(set_param_f(idx("pos_max_mm"), 100.0f)), SERVO_OK) << "narrowing at rest, inside";
    const int r = d.send(set_mode(SERVO_STATE_POSITIONING));
    d.run(300);
    std::printf("ENVELOPE-RESULT resume %s reply=%d state=%s faults=0x%03x ref_mm=%.3f pos_mm=%.3f\n",
                d.plant_name_.c_str(), r, state_name(d.last().state), (unsigned)d.last().faults, d.last().ref_mm,
                d.trace_.back().pos_mm);
    EXPECT_EQ(r, SERVO_E_RANGE);
    EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_EQ(d.last().ref_mm, held) << "nothing moved";
    // A target inside the limits resumes as before.
    ASSERT_EQ(d.send(move_to(90.0f)), SERVO_OK);
    d.run(300);
    ASSERT_EQ(d.send(set_mode(SERVO_STATE_HOLD)), SERVO_OK);
    EXPECT_EQ(d.send(set_mode(SERVO_STATE_POSITIONING)), SERVO_OK);
    d.run(50);
    EXPECT_EQ(d.last().ref_mm, 90.0f);
    EXPECT_EQ(d.last().faults, 0u);
}

// Review defect 2a: cruising towards 150, MOVE_TO 90 at about 103 mm (the profile brakes past 103
// first), then pos_max := max(pos, ref) + 3. It was accepted: FAULT 0x004 at 107.36 mm, 96 mm/s.
// Required: refused (state: the reference moves, its stopping point is the interrupt's), no fault,
// the move ends on 90 mm.
TEST_P(EnvelopeP, NarrowingWhileTheReferenceBrakesPastTheNewLimitIsRefused)
{
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(150.0f)), SERVO_OK);
    for (int i = 0; i < 400 && d.last().ref_mm < 103.0f; ++i) {
        d.run(1);
    }
    ASSERT_EQ(d.send(move_to(90.0f)), SERVO_OK);
    const float lim = std::max(d.last().pos_mm, d.last().ref_mm) + 3.0f;
    const int r = d.send(set_param_f(idx("pos_max_mm"), lim));
    d.run(400);
    std::printf("ENVELOPE-RESULT narrow_braking %s limit=%.2f reply=%d state=%s faults=0x%03x final_mm=%.3f\n",
                d.plant_name_.c_str(), lim, r, state_name(d.last().state), (unsigned)d.last().faults,
                d.trace_.back().pos_mm);
    EXPECT_EQ(r, SERVO_E_STATE);
    EXPECT_EQ(d.last().faults, 0u);
    EXPECT_EQ(d.last().state, SERVO_STATE_POSITIONING);
    EXPECT_EQ(d.last().ref_mm, 90.0f);
    // At rest the same limit is taken (the reference rests at 90 mm, inside).
    EXPECT_EQ(d.send(set_param_f(idx("pos_max_mm"), lim)), SERVO_OK);
}

// Review defect 2b: in STOPPING after the host fell silent at cruise, pos_max := max(pos, ref) + 3.
// It was accepted: FAULT 0x00c at 28.42 mm, 97.6 mm/s. Required: refused (state); the quick stop
// ends in FAULT HOST_LOST alone, the reference at rest inside the limits.
TEST_P(EnvelopeP, NarrowingDuringTheQuickStopIsRefused)
{
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(190.0f)), SERVO_OK);
    d.run(20);
    for (int i = 0; i < 200 && d.last().state != SERVO_STATE_STOPPING; ++i) {
        d.run(1, false);
    }
    ASSERT_EQ(d.last().state, SERVO_STATE_STOPPING) << "the watchdog starts the quick stop";
    d.run(5, false); // braking from about 100 mm/s
    const float lim = std::max(d.last().pos_mm, d.last().ref_mm) + 3.0f;
    const hal_can_frame_t narrow = set_param_f(idx("pos_max_mm"), lim);
    host_hal_can_inject(&narrow);
    const size_t mark = d.tx_.size();
    d.run(3, false);
    const auto rr = replies(std::vector<hal_can_frame_t>(d.tx_.begin() + (long)mark, d.tx_.end()));
    const int r = rr.empty() ? -1 : rr[0].reason;
    ASSERT_TRUE(run_until_state(SERVO_STATE_FAULT, 400));
    std::printf("ENVELOPE-RESULT narrow_stopping %s limit=%.2f reply=%d faults=0x%03x final_ref_mm=%.3f\n",
                d.plant_name_.c_str(), lim, r, (unsigned)d.last().faults, d.last().ref_mm);
    EXPECT_EQ(r, SERVO_E_STATE);
    EXPECT_EQ(d.last().faults, SERVO_FAULT_HOST_LOST);
    EXPECT_LE(d.last().ref_mm, 200.0f);
}

// Review defect 3: offset 150, A = 50 mm at 0.318 Hz with pos_max 200 was accepted (offset + A fits),
// but a quick stop from the path's velocity travels v^2/(2 a) + v Tj/2 more: host silent at 20
// phases, 3 of 20 faulted (FAULT 0x00c at 200.05 mm), 6 of 20 with a 0.5 s jerk time.
// Required: such a path refused (range); with pos_max at offset + trk_ref_stop_reach (the bound the
// drive uses) accepted, and a host loss at any of 20 phases ends in FAULT HOST_LOST alone.
TEST_P(EnvelopeP, ATrackingPathWhoseQuickStopOvershootsIsRefused)
{
    for (const float jerk_s : {0.05f, 0.5f}) {
        ASSERT_NO_FATAL_FAILURE(d.boot());
        ASSERT_EQ(d.send(set_param_f(idx("move_jerk_time_s"), jerk_s)), SERVO_OK);
        ASSERT_EQ(d.send(set_offset(150.0f)), SERVO_OK);
        EXPECT_EQ(d.send(set_tracking(50.0f, 0.318f)), SERVO_E_RANGE) << "jerk " << jerk_s;
        // The same path with the limit at the reach the drive computes.
        const int32_t n_sub = (int32_t)(256.0f / (0.318f * kTs) + 0.5f);
        const trk_path_t path = {150.0f, 50.0f, n_sub / 256, n_sub % 256};
        const float reach = trk_ref_stop_reach(&path, kTs, kAmax, move_profile_ma_len_for(jerk_s, kTs));
        ASSERT_GT(reach, 50.0f);
        const float pmax = 150.0f + reach;
        std::printf("ENVELOPE-RESULT reach %s jerk_s=%.2f reach_mm=%.3f (A = 50)\n", d.plant_name_.c_str(), jerk_s,
                    reach);
        for (int phase = 0; phase < 20; ++phase) {
            ASSERT_NO_FATAL_FAILURE(d.boot());
            ASSERT_EQ(d.send(set_param_f(idx("move_jerk_time_s"), jerk_s)), SERVO_OK);
            ASSERT_EQ(d.send(set_param_f(idx("pos_max_mm"), pmax)), SERVO_OK);
            ASSERT_EQ(d.send(set_offset(150.0f)), SERVO_OK);
            ASSERT_EQ(d.send(set_tracking(50.0f, 0.318f)), SERVO_OK) << "pos_max " << pmax;
            ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
            ASSERT_EQ(d.send(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
            for (int i = 0; i < 2000 && d.last().on_path == 0u; ++i) {
                d.run(1);
            }
            ASSERT_NE(d.last().on_path, 0u);
            d.run(315 + phase * 315 / 20); // one period (314.5 ticks) on the path, then the phase
            d.run(200, false);
            ASSERT_TRUE(run_until_state(SERVO_STATE_FAULT, 600));
            float ref_max = -1e9f;
            double pos_max_seen = -1e9;
            for (const auto &t : d.trace_) {
                ref_max = std::max(ref_max, t.st.ref_mm);
                pos_max_seen = std::max(pos_max_seen, t.pos_mm);
            }
            EXPECT_EQ(d.last().faults, SERVO_FAULT_HOST_LOST) << "phase " << phase << " jerk " << jerk_s;
            EXPECT_LE(ref_max, pmax) << "phase " << phase;
            if (phase == 0 || d.last().faults != SERVO_FAULT_HOST_LOST) {
                std::printf("ENVELOPE-RESULT track_stop %s jerk_s=%.2f phase=%d faults=0x%03x ref_max=%.3f "
                            "pos_max_seen=%.3f limit=%.3f\n",
                            d.plant_name_.c_str(), jerk_s, phase, (unsigned)d.last().faults, ref_max, pos_max_seen,
                            pmax);
            }
        }
    }
}

// HOLD during the tracking approach's deceleration continues the running profile, which stops
// at or before the entry point. A fresh S-curve from the output's (r, v) would brake past it: the
// output lags the inner trapezoid, with a 0.5 s jerk time by about a quarter second of travel
// (0 -> trough 99 mm at 100 mm/s: the fresh stop point lies up to about 12 mm beyond 99). The
// limit, 102.5 mm, admits the 1 mm path at 0.5 Hz (offset 100 +- its reach of 1.8 mm) and not that.
TEST_P(EnvelopeP, LeavingTheApproachKeepsItsStoppingPoint)
{
    const float pmax = 102.5f;
    for (int hold_at = 90; hold_at <= 200; hold_at += 10) {
        ASSERT_NO_FATAL_FAILURE(d.boot());
        ASSERT_EQ(d.send(set_param_f(idx("move_jerk_time_s"), 0.5f)), SERVO_OK);
        ASSERT_EQ(d.send(set_param_f(idx("pos_max_mm"), pmax)), SERVO_OK);
        ASSERT_EQ(d.send(set_offset(100.0f)), SERVO_OK);
        ASSERT_EQ(d.send(set_tracking(1.0f, 0.5f)), SERVO_OK);
        ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
        ASSERT_EQ(d.send(set_mode(SERVO_STATE_TRACKING)), SERVO_OK);
        d.run(hold_at);
        if (d.last().on_path != 0u) {
            break; // the approach has ended: the rest of the grid has nothing to leave
        }
        ASSERT_EQ(d.send(set_mode(SERVO_STATE_HOLD)), SERVO_OK);
        d.run(300);
        float ref_max = -1e9f;
        for (const auto &t : d.trace_) {
            ref_max = std::max(ref_max, t.st.ref_mm);
        }
        EXPECT_LE(ref_max, 99.0f + 1e-4f) << "HOLD " << hold_at << " ticks into the approach";
        EXPECT_EQ(d.last().faults, 0u) << hold_at;
        EXPECT_EQ(d.last().state, SERVO_STATE_HOLD) << hold_at;
    }
}

// The stall monitor stays quiet where the count legitimately stands or creeps (issue 16): a hold
// against a load that engages static friction, a move at 0.1 mm/s (a count every 50 ms), and the
// paper's tracking experiment (20 mm at 0.25 Hz with the paper's disturbance xi, 8 periods).
double g_load = 0.0;
double load_fn(int32_t k, void *)
{
    // pmslm: N, a slow +-2.5 N cycle around the 2.6 N breakaway; paper: mm per tick, a slow
    // +-0.1 mm cycle (half the design bound Delta1 = 0.2 mm).
    return g_load * std::sin(2.0 * M_PI * (double)k / 400.0);
}
double xi_fn(int32_t k, void *) { return dist_paper_xi(k, 400); }

TEST_P(EnvelopeP, StallMonitorIsQuietOnAHoldASlowMoveAndThePapersTracking)
{
    const bool pmslm = std::strcmp(GetParam(), "pmslm") == 0;
    g_load = pmslm ? 2.5 : 0.1;
    host_hal_set_disturbance(load_fn, nullptr);
    ASSERT_EQ(d.send(simple(CAN_CMD_ENABLE)), SERVO_OK);
    d.run(1000); // 10 s holding against the load
    EXPECT_EQ(d.last().state, SERVO_STATE_HOLD);
    EXPECT_EQ(d.last().faults, 0u) << "hold against the load";
    host_hal_set_disturbance(nullptr, nullptr);
    ASSERT_EQ(d.send(set_param_f(idx("move_v_max_mm_s"), 0.1f)), SERVO_OK);
    ASSERT_EQ(d.send(set_param_f(idx("enc_v_max_mm_s"), 100.0f)), SERVO_OK);
    ASSERT_EQ(d.send(move_to(d.last().ref_mm + 1.0f)), SERVO_OK);
    d.run(1100); // 1 mm at 0.1 mm/s: 10 s and the jerk window
    EXPECT_NE(d.last().flags & SERVO_FLAG_MOVE_DONE, 0u);
    EXPECT_EQ(d.last().faults, 0u) << "move at 0.1 mm/s";
    ASSERT_NO_FATAL_FAILURE(d.boot());
    host_hal_set_disturbance(xi_fn, nullptr);
    ASSERT_NO_FATAL_FAILURE(d.track());
    d.run(400 * 8);
    EXPECT_EQ(d.last().state, SERVO_STATE_TRACKING);
    EXPECT_EQ(d.last().faults, 0u) << "the paper's tracking experiment";
    host_hal_set_disturbance(nullptr, nullptr);
    std::printf("ENVELOPE-RESULT stall_quiet %s state=%s faults=0x%03x\n", GetParam(), state_name(d.last().state),
                (unsigned)d.last().faults);
}

// ---- the random sessions ----

/** splitmix64: the same numbers on every platform (std distributions are not). */
struct Rng {
    uint64_t s;
    uint64_t next()
    {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double u01() { return (double)(next() >> 11) * (1.0 / 9007199254740992.0); }
    float uni(float lo, float hi) { return lo + (float)u01() * (hi - lo); }
    int pick(int n) { return (int)(next() % (uint64_t)n); }
    bool chance(double p) { return u01() < p; }
};

struct SessionStats {
    long sessions = 0, ticks = 0, commands = 0, refused = 0, narrowed_ok = 0, narrowed_refused = 0,
         host_losses = 0, tracking_ticks = 0, paths_at_limit = 0;
    double max_excess_mm = -1e9; // largest (ref or position) beyond a limit; <= 0 inside
    double max_speed_ratio = 0.0; // largest |y[k] - y[k-1]| / (move_v_max Ts) while enabled
};

/** One session; returns a failure description ("" when the invariant held throughout). */
std::string run_session(Drive &d, Rng &rng, int ticks, SessionStats &stats)
{
    d.boot();
    const servo_params_t *p = servo_get_params();
    int silent_left = 0;
    int next_cmd = 5;
    float vmax_eff = p->move_v_max_mm_s;
    std::string fail;
    int k_now = 0;
    auto cmd_frame = [&](const hal_can_frame_t &f) {
        host_hal_can_inject(&f);
        stats.commands += 1;
        if (g_one_session != 0u) {
            std::printf("  tick %d: cmd 0x%02x data", k_now, (unsigned)(f.id & CAN_CODEC_CMD_MASK));
            for (uint16_t b = 0; b < f.dlc; ++b) {
                std::printf(" %02x", (unsigned)f.data[b]);
            }
            std::printf("  (state %s ref %.5f pos %.5f)\n", state_name(d.last().state), d.last().ref_mm,
                        d.last().pos_mm);
        }
    };
    if (rng.chance(0.3)) {
        // The encoder's credible speed at the least admissible margin over the fastest move below.
        cmd_frame(set_param_f(idx("enc_v_max_mm_s"), PARAMS_ENC_V_MARGIN * 200.0f));
    }
    cmd_frame(simple(CAN_CMD_ENABLE));
    for (int k = 0; k < ticks && fail.empty(); ++k) {
        k_now = k;
        const bool silent = silent_left > 0;
        if (silent) {
            silent_left -= 1;
        }
        if (!silent && k >= next_cmd) {
            const servo_status_t st = d.last();
            // Commands every 0.1-1.5 s; a running path is left alone three times as long.
            next_cmd = k + 1 + rng.pick(rng.chance(0.3) ? 20 : 150) * (st.state == SERVO_STATE_TRACKING ? 3 : 1);
            const float lo = p->pos_min_mm, hi = p->pos_max_mm;
            const float here = st.ref_mm;
            switch (rng.pick(14)) {
            case 0:
            case 1: { // a move: inside, at a limit, or outside (refused)
                const int kind = rng.pick(10);
                const float t = (kind == 0) ? hi : (kind == 1) ? lo : (kind == 2) ? hi + 1.0f : rng.uni(lo, hi);
                cmd_frame(move_to(t));
                break;
            }
            case 2: // a short retarget near the present reference (reversals at speed)
                cmd_frame(move_to(std::min(hi, std::max(lo, here + rng.uni(-30.0f, 30.0f)))));
                break;
            case 3:
                cmd_frame(set_mode(SERVO_STATE_HOLD));
                break;
            case 4:
                cmd_frame(set_mode(SERVO_STATE_POSITIONING)); // resume the last target
                break;
            case 5: { // a path the motion limits admit: sometimes touching a limit, sometimes beyond
                const float f = rng.uni(0.1f, 1.0f);
                const float w = 6.2831853f * f;
                const float a_fit = std::min(0.9f * p->move_v_max_mm_s / w, 0.9f * p->move_a_max_mm_s2 / (w * w));
                const float amp = std::min(60.0f, rng.uni(0.3f, 1.0f) * a_fit);
                float off = rng.uni(lo + amp, hi - amp);
                if (rng.chance(0.3)) {
                    off = rng.chance(0.5) ? hi - amp : lo + amp;
                    stats.paths_at_limit += 1;
                }
                if (st.state != SERVO_STATE_TRACKING) {
                    cmd_frame(set_offset(off));
                }
                cmd_frame(set_tracking(amp, f));
                if (rng.chance(0.6)) {
                    cmd_frame(set_mode(SERVO_STATE_TRACKING));
                }
                break;
            }
            case 6:
                cmd_frame(set_mode(SERVO_STATE_TRACKING));
                break;
            case 7:
            case 8: { // a limit narrowed next to where the axis is, or widened
                const bool upper = rng.chance(0.5);
                const float edge = upper ? std::max(st.pos_mm, st.ref_mm) : std::min(st.pos_mm, st.ref_mm);
                float v;
                if (rng.chance(0.6)) {
                    v = upper ? std::min(250.0f, edge + rng.uni(0.0f, 30.0f)) : std::max(-250.0f, edge - rng.uni(0.0f, 30.0f));
                } else {
                    v = upper ? std::min(250.0f, hi + rng.uni(0.0f, 50.0f)) : std::max(-250.0f, lo - rng.uni(0.0f, 50.0f));
                }
                cmd_frame(set_param_f(idx(upper ? "pos_max_mm" : "pos_min_mm"), v));
                break;
            }
            case 9: { // motion limits
                switch (rng.pick(3)) {
                case 0:
                    cmd_frame(set_param_f(idx("move_v_max_mm_s"), rng.uni(5.0f, 200.0f)));
                    break;
                case 1:
                    cmd_frame(set_param_f(idx("move_a_max_mm_s2"), rng.uni(20.0f, 1000.0f)));
                    break;
                default:
                    cmd_frame(set_param_f(idx("move_jerk_time_s"), rng.uni(0.0f, 0.5f)));
                    break;
                }
                break;
            }
            case 10: // host silence: long enough for the watchdog, or not
                silent_left = rng.chance(0.5) ? 60 + rng.pick(200) : 1 + rng.pick(40);
                break;
            case 11:
                cmd_frame(simple(CAN_CMD_DISABLE));
                break;
            case 12:
                cmd_frame(simple(CAN_CMD_CLEAR_FAULTS));
                cmd_frame(simple(CAN_CMD_ENABLE));
                break;
            default:
                cmd_frame(simple(CAN_CMD_ENABLE));
                break;
            }
        }
        const servo_params_t before = *p;
        d.run(1, !silent);
        const Tick &t = d.trace_.back();
        stats.ticks += 1;
        if (t.st.state == SERVO_STATE_TRACKING) {
            stats.tracking_ticks += 1;
        }
        if (before.pos_max_mm != p->pos_max_mm || before.pos_min_mm != p->pos_min_mm) {
            const bool narrowed = p->pos_max_mm < before.pos_max_mm || p->pos_min_mm > before.pos_min_mm;
            stats.narrowed_ok += narrowed ? 1 : 0;
        }
        if ((t.st.faults & kForbidden) != 0u) {
            char b[200];
            std::snprintf(b, sizeof b, "tick %d: faults 0x%03x state %s ref %.3f pos %.3f limits [%.2f, %.2f]", k,
                          (unsigned)t.st.faults, state_name(t.st.state), t.st.ref_mm, t.pos_mm, p->pos_min_mm,
                          p->pos_max_mm);
            fail = b;
        }
        if (t.st.state >= SERVO_STATE_HOLD && t.st.state <= SERVO_STATE_STOPPING && d.trace_.size() > 1) {
            const double dy = std::fabs(t.pos_mm - d.trace_[d.trace_.size() - 2].pos_mm);
            // Motion limits apply from the next rest (servo_mode.c): the largest in force since then.
            vmax_eff = t.st.ref_rest != 0u ? p->move_v_max_mm_s : std::max(vmax_eff, p->move_v_max_mm_s);
            const double v_lim = vmax_eff;
            stats.max_speed_ratio = std::max(stats.max_speed_ratio, dy / (v_lim * kTs));
            const double ex = std::max({(double)t.st.ref_mm - p->pos_max_mm, (double)p->pos_min_mm - t.st.ref_mm});
            stats.max_excess_mm = std::max(stats.max_excess_mm, ex);
            // A reversal from the exact braking curve towards a limit touches that limit to within
            // the rounding of the profile's float arithmetic (2 ulp seen in 4 million ticks: 2 nm at
            // 14.6 mm); 4 ulp of the limit is allowed, far inside the 0.488 mm SOFT_LIMIT guard.
            const float lim_ulp = std::max(std::nextafter(std::fabs(p->pos_max_mm), INFINITY) - std::fabs(p->pos_max_mm),
                                           std::nextafter(std::fabs(p->pos_min_mm), INFINITY) - std::fabs(p->pos_min_mm));
            if (ex > 4.0 * (double)lim_ulp) {
                char b[200];
                std::snprintf(b, sizeof b, "tick %d: reference %.6f outside [%.6f, %.6f] in %s", k, t.st.ref_mm,
                              p->pos_min_mm, p->pos_max_mm, state_name(t.st.state));
                fail = b;
            }
        }
        if (t.st.faults == SERVO_FAULT_HOST_LOST && d.trace_.size() > 1 &&
            d.trace_[d.trace_.size() - 2].st.faults == 0u) {
            stats.host_losses += 1;
        }
    }
    for (const auto &f : d.tx_) {
        if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_REPLY) {
            can_reply_t r{};
            can_codec_decode_reply(&f, &r);
            stats.refused += (r.reason != SERVO_OK) ? 1 : 0;
            if ((r.cmd == CAN_CMD_SET_PARAM) && r.reason == SERVO_E_STATE) {
                stats.narrowed_refused += 1;
            }
        }
    }
    stats.sessions += 1;
    return fail;
}

TEST_P(EnvelopeP, RandomSessionsComeToRestInsideTheLimitsWithoutAFault)
{
    SessionStats stats;
    Rng rng{g_seed ^ (std::strcmp(GetParam(), "paper") == 0 ? 0u : 0xABCDu)};
    int failed = 0;
    for (int i = 0; i < g_sessions; ++i) {
        const uint64_t session_seed = (g_one_session != 0u) ? g_one_session : rng.next();
        if (g_one_session != 0u && i > 0) {
            break;
        }
        Rng srng{session_seed};
        const std::string fail = run_session(d, srng, g_session_ticks, stats);
        if (!fail.empty()) {
            failed += 1;
            if (failed <= 5) {
                ADD_FAILURE() << "session " << i << " (seed 0x" << std::hex << session_seed << std::dec
                              << "): " << fail;
            }
        }
    }
    std::printf("ENVELOPE-RESULT sessions %s sessions=%ld ticks=%ld commands=%ld refused=%ld "
                "limit_changes_taken=%ld set_param_refused_state=%ld host_losses=%ld tracking_ticks=%ld "
                "paths_at_limit=%ld max_ref_excess_mm=%.7f max_axis_speed_over_v_max=%.4f failed=%d\n",
                GetParam(), stats.sessions, stats.ticks, stats.commands, stats.refused, stats.narrowed_ok,
                stats.narrowed_refused, stats.host_losses, stats.tracking_ticks, stats.paths_at_limit,
                stats.max_excess_mm, stats.max_speed_ratio, failed);
    EXPECT_EQ(failed, 0);
}

INSTANTIATE_TEST_SUITE_P(Plants, EnvelopeP, ::testing::Values("paper", "pmslm"),
                         [](const ::testing::TestParamInfo<const char *> &i) { return std::string(i.param); });

} // namespace

int main(int argc, char **argv)
{
    ::testing::InitGoogleTest(&argc, argv);
    for (int i = 1; i + 1 < argc; ++i) {
        if (std::strcmp(argv[i], "--sessions") == 0) {
            g_sessions = std::atoi(argv[i + 1]);
        } else if (std::strcmp(argv[i], "--seed") == 0) {
            g_seed = std::strtoull(argv[i + 1], nullptr, 0);
        } else if (std::strcmp(argv[i], "--session") == 0) {
            g_one_session = std::strtoull(argv[i + 1], nullptr, 0);
        } else if (std::strcmp(argv[i], "--ticks") == 0) {
            g_session_ticks = std::atoi(argv[i + 1]);
        }
    }
    return RUN_ALL_TESTS();
}
