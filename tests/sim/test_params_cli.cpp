// SPDX-License-Identifier: MIT
// servo_sim run --params and drive --params (host_sim/servo_sim/cmd_run.c, cmd_drive.c) on files
// params_file_write wrote: the run is the --model run of the same model, number for number; the
// drive takes every frame; a bad file is refused with FILE:LINE and status 2, nothing else done.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

extern "C" {
#include "servo/app/params.h"
#include "sim/identify.h"
#include "sim/params_file.h"
}

namespace {

struct Out {
    int status;
    std::string out;
};

// Run servo_sim with args; stdout captured, stderr to err_path (when given).
Out servo_sim(const std::string &args, const std::string &err_path = "/dev/null")
{
    const std::string cmd = std::string(SERVO_SIM_EXE) + " " + args + " 2>" + err_path;
    FILE *p = popen(cmd.c_str(), "r");
    EXPECT_NE(nullptr, p);
    std::string out;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) {
        out.append(buf, n);
    }
    const int st = pclose(p);
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

std::string slurp(const std::string &path)
{
    std::string s;
    FILE *f = std::fopen(path.c_str(), "r");
    if (f != nullptr) {
        char buf[4096];
        size_t n;
        while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
            s.append(buf, n);
        }
        std::fclose(f);
    }
    return s;
}

std::string tmp(const char *name)
{
    return std::string("/tmp/test_params_cli_") + std::to_string((long)getpid()) + "_" + name;
}

// The model as the drive holds it: every coefficient rounded to float and written as that float's
// shortest decimal, in a model file (ident_model_save) and in a parameter file (params_file_write).
void write_both(const sim_model_t &m, const std::string &model_path, const std::string &params_path)
{
    ident_result_t fit{};
    fit.model = m;
    std::vector<commission_param_t> pairs = {{"model_na", (double)m.na}, {"model_nb", (double)m.nb}};
    const char *an[4] = {"a1", "a2", "a3", "a4"};
    const char *bn[4] = {"b1", "b2", "b3", "b4"};
    for (int i = 0; i < 4; ++i) {
        fit.model.a[i] = (i < m.na) ? params_file_float_decimal((float)m.a[i]) : 0.0;
        fit.model.b[i] = (i < m.nb) ? params_file_float_decimal((float)m.b[i]) : 0.0;
        pairs.push_back({an[i], fit.model.a[i]});
        pairs.push_back({bn[i], fit.model.b[i]});
    }
    char err[512];
    ASSERT_EQ(0, ident_model_save(model_path.c_str(), &fit, 0.01, "test", err, sizeof err)) << err;
    ASSERT_EQ(0, params_file_write(params_path.c_str(), pairs.data(), (int32_t)pairs.size(), err,
                                   sizeof err))
        << err;
}

// The section 5.2 gains, the drive's defaults, stated to the --model run.
const char *kDriveGains = "--rho 0.8 --eps 0.005 --delta 0.01 --c -0.5 --umax 10";

} // namespace

// The default axis's identified ARX(2,2) (law 18) and ARX(2,3) (smrc_pp), and the 6 kg carriage's
// ARX(3,3): the summaries are identical strings for the tracking (SMRC, SMC) and positioning runs.
TEST(ParamsCli, RunWithParamsIsTheRunWithTheSameModel)
{
    struct Case {
        const char *axis;
        int na, nb;
    };
    const Case cases[] = {{"", 2, 2}, {"", 2, 3}, {"--axis mass_kg=6", 3, 3}};
    for (const Case &c : cases) {
        const std::string mp = tmp("id.model");
        const Out id = servo_sim("identify --plant pmslm " + std::string(c.axis) + " --order " +
                                 std::to_string(c.na) + "," + std::to_string(c.nb) + " --out " + mp);
        ASSERT_EQ(0, id.status);
        sim_model_t m;
        char err[512];
        ASSERT_EQ(0, ident_model_load(mp.c_str(), &m, err, sizeof err)) << err;
        const std::string model = tmp("m.model"), params = tmp("m.params");
        write_both(m, model, params);
        for (const char *scn : {"pmslm-tracking-smrc", "pmslm-tracking-smc", "pmslm-positioning"}) {
            const std::string base = std::string("run --scenario ") + scn + " --periods 3 " + c.axis;
            const Out a = servo_sim(base + " --params " + params);
            const Out b = servo_sim(base + " --model " + model + " " + kDriveGains);
            EXPECT_EQ(0, a.status) << scn;
            EXPECT_EQ(0, b.status) << scn;
            EXPECT_FALSE(a.out.empty());
            EXPECT_EQ(b.out, a.out) << scn << " ARX(" << c.na << "," << c.nb << ") " << c.axis;
        }
        std::remove(mp.c_str());
        std::remove(model.c_str());
        std::remove(params.c_str());
    }
}

// drive --params: every parameter of the file as a SET_PARAM frame the drive answers with reason
// 0 (REPLY 0x0A, the index, reason 0), an ARX(2,3) model included (--model takes ARX(2,2) only).
TEST(ParamsCli, DriveTakesEveryParameterOfTheFile)
{
    const std::string mp = tmp("d.model"), model = tmp("d2.model"), params = tmp("d.params");
    ASSERT_EQ(0, servo_sim("identify --plant pmslm --order 2,3 --out " + mp).status);
    sim_model_t m;
    char err[512];
    ASSERT_EQ(0, ident_model_load(mp.c_str(), &m, err, sizeof err)) << err;
    write_both(m, model, params);
    const Out d = servo_sim("drive --plant pmslm --params " + params + " --log " + SERVO_SESSION_LOG);
    EXPECT_EQ(0, d.status);
    for (const char *name : {"model_na", "model_nb", "a1", "a2", "a3", "a4", "b1", "b2", "b3", "b4"}) {
        int32_t idx = -1;
        for (int32_t i = 0; i < params_count(); ++i) {
            idx = (std::strcmp(params_desc(i)->name, name) == 0) ? i : idx;
        }
        char reply[64];
        std::snprintf(reply, sizeof reply, "031#0A%04X0000", (unsigned)idx);
        EXPECT_NE(std::string::npos, d.out.find(reply)) << name << ": " << reply;
    }
    std::remove(mp.c_str());
    std::remove(model.c_str());
    std::remove(params.c_str());
}

// A bad file: FILE:LINE: reason on stderr, status 2, and nothing on stdout (the drive never ran).
TEST(ParamsCli, BadFileIsRefusedWithItsLineAndStatusTwoAndNothingElse)
{
    const std::string bad = tmp("bad.params");
    FILE *f = std::fopen(bad.c_str(), "w");
    ASSERT_NE(nullptr, f);
    std::fputs("# a model of an order the drive takes\nmodel_nb = 3\nb3 = -0.07\nb3 = -0.08\n", f);
    std::fclose(f);
    const std::string errp = tmp("stderr.txt");
    const std::string csv = tmp("trace.csv");
    std::remove(csv.c_str());
    const Out d = servo_sim("drive --plant pmslm --params " + bad + " --csv " + csv + " --log " +
                                SERVO_SESSION_LOG,
                            errp);
    EXPECT_EQ(2, d.status);
    EXPECT_EQ("", d.out);
    EXPECT_NE(std::string::npos, slurp(errp).find(bad + ":4: duplicate 'b3' (first set on line 3)"))
        << slurp(errp);
    EXPECT_EQ(nullptr, std::fopen(csv.c_str(), "r")); // no trace file made
    const Out r = servo_sim("run --scenario pmslm-tracking-smrc --params " + bad + " --csv " + csv, errp);
    EXPECT_EQ(2, r.status);
    EXPECT_EQ("", r.out);
    EXPECT_NE(std::string::npos, slurp(errp).find(bad + ":4: duplicate 'b3'")) << slurp(errp);
    EXPECT_EQ(nullptr, std::fopen(csv.c_str(), "r"));
    std::remove(bad.c_str());
    std::remove(errp.c_str());
}
