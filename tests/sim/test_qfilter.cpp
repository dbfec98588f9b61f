// SPDX-License-Identifier: MIT
// Issue 12's targets on the pmslm axis (servo_sim run's own code): the Q filter against encoder
// noise and fractional periods. The simulation is deterministic (the axis' noise has a fixed
// seed), so these are exact properties of this code, not statistics; the README's benchmark
// (host_sim/plots/qfilter_bench.py) reports the same figures over five seeds.
// Metric: the largest per-period RMS of e from period 3 on (servo_sim's steady_rms_e_mm), 12
// periods, as in the issue's table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

extern "C" {
#include "servo/smrc_period.h"
#include "sim/plant_pmslm.h"
#include "sim/plants.h"
#include "sim/scenario.h"
#include "sim/sim_run.h"
}

namespace {

constexpr int32_t kSteadyFrom = 2;

struct Figures {
    double rms_um;
    double max_um;
};

// One run of pmslm-tracking-smrc with Q filter q, encoder noise (counts RMS), reference f_hz.
Figures run(int32_t q, double noise_counts, double f_hz = 0.25, int32_t interp = SMRC_INTERP_CUBIC)
{
    pmslm_params_t axis;
    pmslm_params_default(&axis);
    axis.enc_noise_counts = noise_counts;
    sim_plant_pmslm_params(&axis);
    const sim_scenario_t *s = sim_scenario_find("pmslm-tracking-smrc");
    EXPECT_NE(s, nullptr);
    sim_run_cfg_t cfg = s->cfg;
    cfg.q_filter = q;
    cfg.interp = interp;
    cfg.periods = 12;
    cfg.ref.freq_hz = f_hz;
    const double n = 1.0 / (f_hz * 0.01);
    cfg.n_period = static_cast<int32_t>(std::floor(n + 1e-9));
    cfg.n_frac = (n - cfg.n_period > 1e-9) ? n - cfg.n_period : 0.0;
    sim_run_result_t res{};
    char err[256];
    EXPECT_EQ(sim_run(&cfg, nullptr, &res, err, sizeof err), 0) << err;
    Figures f{0.0, 0.0};
    for (int32_t w = kSteadyFrom; w < res.windows; ++w) {
        f.rms_um = std::max(f.rms_um, 1000.0 * res.rms_e_mm[w]);
        f.max_um = std::max(f.max_um, 1000.0 * res.max_abs_e_mm[w]);
    }
    sim_run_free(&res);
    pmslm_params_default(&axis);
    sim_plant_pmslm_params(&axis); // the next test starts on the default axis
    return f;
}

// The issue's table, reproduced: SMRC without Q at 0 / 1 count: 1.99 / 7.10 um (tolerance: the
// printed digits).
TEST(QFilter, PapersLawReproducesTheIssuesNoiseFigures)
{
    const Figures quiet = run(SMRC_Q_OFF, 0.0);
    const Figures noisy = run(SMRC_Q_OFF, 1.0);
    std::printf("Q off: RMS %.3f um (noise 0), %.3f um (1 count)\n", quiet.rms_um, noisy.rms_um);
    EXPECT_NEAR(quiet.rms_um, 1.99, 0.005);
    EXPECT_NEAR(noisy.rms_um, 7.10, 0.005);
}

// Target 1: at 1 count some Q gives <= 4.5 um with its noise-free RMS <= 2.4 um (fir13).
TEST(QFilter, Fir13MeetsTheNoiseTargetAndKeepsTheNoiseFreeError)
{
    const Figures quiet = run(SMRC_Q_FIR13, 0.0);
    const Figures noisy = run(SMRC_Q_FIR13, 1.0);
    std::printf("fir13: RMS %.3f um (noise 0), %.3f um (1 count)\n", quiet.rms_um, noisy.rms_um);
    EXPECT_LE(noisy.rms_um, 4.5);
    EXPECT_LE(quiet.rms_um, 2.4);
    // And it is the noise it removes: below the paper's law at 1 count by a third at least.
    EXPECT_LT(noisy.rms_um, run(SMRC_Q_OFF, 1.0).rms_um * 2.0 / 3.0);
}

// Target 2: 0.3 Hz (N = 333.33) tracks within 1.3x of the 0.25 Hz case's max error, with the
// paper's read (interpolation only) and with fir13.
TEST(QFilter, FractionalPeriodTracksWithinThirtyPercentOfTheWholePeriod)
{
    for (const int32_t q : {static_cast<int32_t>(SMRC_Q_OFF), static_cast<int32_t>(SMRC_Q_FIR13)}) {
        const Figures whole = run(q, 0.0, 0.25);
        const Figures frac = run(q, 0.0, 0.3);
        std::printf("%s: max %.2f um at 0.25 Hz, %.2f um at 0.3 Hz (ratio %.2f)\n", smrc_q_name(q),
                    whole.max_um, frac.max_um, frac.max_um / whole.max_um);
        EXPECT_LE(frac.max_um, 1.3 * whole.max_um) << smrc_q_name(q);
    }
}

// The cubic read is what keeps a Q filter within the target at 0.3 Hz: the linear one's gain
// droop at the harmonics, stacked on Q's, costs more (measured, not a bound: the README's table).
TEST(QFilter, CubicInterpolationBeatsLinearUnderAQFilter)
{
    const Figures lin = run(SMRC_Q_FIR9, 0.0, 0.3, SMRC_INTERP_LINEAR);
    const Figures cub = run(SMRC_Q_FIR9, 0.0, 0.3, SMRC_INTERP_CUBIC);
    std::printf("fir9 at 0.3 Hz: max %.2f um linear, %.2f um cubic\n", lin.max_um, cub.max_um);
    EXPECT_LT(cub.max_um, lin.max_um);
}

} // namespace
