// SPDX-License-Identifier: MIT
// The DBC file against the codec, both ways: every codec message is in the DBC with the same
// ID, name, length and direction; every DBC message is a codec message; and every signal
// decodes with the same scaling (DBC-encoded frames through can_codec_decode, codec-encoded
// frames through the DBC's signal definitions). The DBC is read by a small parser below, which
// knows simple multiplexing (`SG_ type M : ...` is the multiplexor, `SG_ value_f32 m0 : ...`
// applies only when the multiplexor's raw value is 0): every check takes only the signals that
// apply to the frame at hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

extern "C" {
#include "servo/app/can_codec.h"
#include "servo/app/servo.h"
}

namespace {

struct Signal {
    std::string name;
    int mux = -1;          // -1 plain, -2 multiplexor, >= 0 multiplexed value
    int start = 0, len = 0;
    bool little = true, is_signed = false, is_float = false;
    double factor = 1, offset = 0, min = 0, max = 0;
    std::string unit;
};

struct Message {
    uint32_t id = 0;
    std::string name, sender;
    int dlc = 0;
    std::vector<Signal> sigs;
    const Signal *find(const std::string &n) const
    {
        for (const auto &s : sigs) {
            if (s.name == n) {
                return &s;
            }
        }
        return nullptr;
    }
};

std::map<uint32_t, Message> parse_dbc(const std::string &path)
{
    std::ifstream in(path);
    EXPECT_TRUE(in.good()) << path;
    std::map<uint32_t, Message> msgs;
    const std::regex bo(R"(^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+))");
    const std::regex sg(
        R"(^\s*SG_\s+(\w+)(?:\s+(M|m\d+))?\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(([^,]+),([^)]+)\)\s*\[([^|]+)\|([^\]]+)\]\s*"([^"]*)\")");
    const std::regex vt(R"(^SIG_VALTYPE_\s+(\d+)\s+(\w+)\s*:\s*(\d))");
    std::string line;
    Message *cur = nullptr;
    while (std::getline(in, line)) {
        std::smatch m;
        if (std::regex_search(line, m, bo)) {
            Message msg;
            msg.id = (uint32_t)std::stoul(m[1]);
            msg.name = m[2];
            msg.dlc = std::stoi(m[3]);
            msg.sender = m[4];
            cur = &(msgs[msg.id] = msg);
        } else if (cur != nullptr && std::regex_search(line, m, sg)) {
            Signal s;
            s.name = m[1];
            const std::string mux = m[2];
            s.mux = mux.empty() ? -1 : (mux == "M" ? -2 : std::stoi(mux.substr(1)));
            s.start = std::stoi(m[3]);
            s.len = std::stoi(m[4]);
            s.little = m[5] == "1";
            s.is_signed = m[6] == "-";
            s.factor = std::stod(m[7]);
            s.offset = std::stod(m[8]);
            s.min = std::stod(m[9]);
            s.max = std::stod(m[10]);
            s.unit = m[11];
            cur->sigs.push_back(s);
        } else if (std::regex_search(line, std::regex(R"(^\s*SG_\s)"))) {
            // Not understood (extended multiplexing such as m0M, a typo): never skip silently.
            ADD_FAILURE() << path << ": signal line not understood"
                          << (cur == nullptr ? " (outside a message)" : "") << ": " << line;
        } else if (std::regex_search(line, m, vt)) {
            auto it = msgs.find((uint32_t)std::stoul(m[1]));
            EXPECT_NE(it, msgs.end()) << line;
            if (it != msgs.end()) {
                for (auto &s : it->second.sigs) {
                    if (s.name == m[2].str()) {
                        s.is_float = m[3] == "1";
                    }
                }
            }
        } else if (line.rfind("BO_", 0) != 0 && line.find("SG_") == std::string::npos) {
            cur = line.empty() ? nullptr : cur;
        }
    }
    for (const auto &kv : msgs) {
        const Message &msg = kv.second;
        const Signal *muxer = nullptr;
        for (const auto &s : msg.sigs) {
            if (s.mux == -2) {
                EXPECT_EQ(muxer, nullptr) << msg.name << ": more than one multiplexor";
                EXPECT_FALSE(s.is_float) << msg.name << "." << s.name << ": a float multiplexor";
                muxer = &s;
            }
        }
        for (const auto &s : msg.sigs) {
            if (s.mux >= 0) {
                EXPECT_NE(muxer, nullptr) << msg.name << "." << s.name << ": m" << s.mux << " without a multiplexor";
                if (muxer != nullptr) {
                    EXPECT_TRUE(s.mux >= muxer->min && s.mux <= muxer->max)
                        << msg.name << "." << s.name << ": m" << s.mux << " outside the multiplexor's range";
                }
            }
        }
    }
    return msgs;
}

uint64_t raw_get(const hal_can_frame_t &f, const Signal &s)
{
    uint64_t all = 0;
    for (int i = 0; i < 8; ++i) {
        all |= (uint64_t)(f.data[i] & 0xFF) << (8 * i);
    }
    return (all >> s.start) & ((s.len == 64) ? ~0ull : ((1ull << s.len) - 1));
}

void raw_put(hal_can_frame_t &f, const Signal &s, uint64_t raw)
{
    uint64_t all = 0;
    for (int i = 0; i < 8; ++i) {
        all |= (uint64_t)(f.data[i] & 0xFF) << (8 * i);
    }
    const uint64_t mask = ((1ull << s.len) - 1) << s.start;
    all = (all & ~mask) | ((raw << s.start) & mask);
    for (int i = 0; i < 8; ++i) {
        f.data[i] = (uint16_t)((all >> (8 * i)) & 0xFF);
    }
}

double dbc_decode(const hal_can_frame_t &f, const Signal &s)
{
    const uint64_t raw = raw_get(f, s);
    if (s.is_float) {
        const uint32_t b = (uint32_t)raw;
        float v;
        std::memcpy(&v, &b, 4);
        return v;
    }
    double v = (double)raw;
    if (s.is_signed && (raw >> (s.len - 1)) != 0) {
        v = (double)(int64_t)(raw | (~0ull << s.len));
    }
    return v * s.factor + s.offset;
}

void dbc_encode(hal_can_frame_t &f, const Signal &s, double phys)
{
    if (s.is_float) {
        const float v = (float)phys;
        uint32_t b;
        std::memcpy(&b, &v, 4);
        raw_put(f, s, b);
        return;
    }
    const int64_t raw = (int64_t)std::llround((phys - s.offset) / s.factor);
    raw_put(f, s, (uint64_t)raw);
}

const std::map<uint32_t, Message> &dbc()
{
    static const std::map<uint32_t, Message> m = parse_dbc(std::getenv("SERVO_DBC") ? std::getenv("SERVO_DBC") : SERVO_DBC_PATH);
    return m;
}

const Signal *multiplexor(const Message &m)
{
    for (const auto &s : m.sigs) {
        if (s.mux == -2) {
            return &s;
        }
    }
    return nullptr;
}

// The signals of m that apply to frame f: the plain ones, the multiplexor, and those of the
// multiplexor's value.
std::vector<const Signal *> active(const Message &m, const hal_can_frame_t &f)
{
    const Signal *mx = multiplexor(m);
    const int64_t sel = (mx != nullptr) ? (int64_t)raw_get(f, *mx) : -1;
    std::vector<const Signal *> out;
    for (const auto &s : m.sigs) {
        if (s.mux < 0 || s.mux == sel) {
            out.push_back(&s);
        }
    }
    return out;
}

// Frame f decoded through the DBC: every signal that applies, by name.
std::map<std::string, double> dbc_decode_frame(const hal_can_frame_t &f)
{
    std::map<std::string, double> out;
    auto it = dbc().find(f.id);
    EXPECT_NE(it, dbc().end()) << "ID " << f.id;
    if (it != dbc().end()) {
        for (const Signal *s : active(it->second, f)) {
            out[s->name] = dbc_decode(f, *s);
        }
    }
    return out;
}

std::string names(const std::map<std::string, double> &m)
{
    std::string s;
    for (const auto &kv : m) {
        s += (s.empty() ? "" : " ") + kv.first;
    }
    return s;
}

TEST(Dbc, EveryCodecMessageIsInTheDbcWithItsIdNameLengthAndSender)
{
    int32_t n = 0;
    const can_codec_msg_t *msgs = can_codec_messages(&n);
    ASSERT_GT(n, 0);
    for (int32_t i = 0; i < n; ++i) {
        const uint32_t id = can_codec_id(1, msgs[i].cmd);
        auto it = dbc().find(id);
        ASSERT_NE(it, dbc().end()) << msgs[i].name;
        EXPECT_EQ(it->second.name, msgs[i].name);
        EXPECT_EQ(it->second.dlc, 8);
        EXPECT_EQ(it->second.sender, msgs[i].dir == CAN_DIR_TO_HOST ? "SERVO" : "HOST") << msgs[i].name;
    }
}

TEST(Dbc, EveryDbcMessageIsACodecMessage)
{
    EXPECT_EQ(dbc().size(), 30u);
    for (const auto &kv : dbc()) {
        EXPECT_EQ(kv.first >> 5, 1u) << kv.second.name << ": the DBC describes node 1";
        const can_codec_msg_t *m = can_codec_find(kv.first & 0x1F);
        ASSERT_NE(m, nullptr) << kv.second.name;
        EXPECT_EQ(kv.second.name, m->name);
    }
}

// Host -> drive: the DBC's encoding of each signal, decoded by the firmware, gives the value.
TEST(Dbc, CommandSignalsDecodeInTheFirmwareWithTheDbcScaling)
{
    struct Probe {
        uint16_t cmd;
        std::map<std::string, double> values;
        std::function<void(const can_cmd_t &)> check;
    };
    const std::vector<Probe> probes = {
        {CAN_CMD_SET_MODE, {{"mode", 3}}, [](const can_cmd_t &c) { EXPECT_EQ(c.mode, 3); }},
        {CAN_CMD_MOVE_TO, {{"target_mm", -12.25}}, [](const can_cmd_t &c) { EXPECT_FLOAT_EQ(c.f0, -12.25f); }},
        {CAN_CMD_SET_TRACKING, {{"amp_mm", 20}, {"freq_hz", 0.25}},
         [](const can_cmd_t &c) {
             EXPECT_FLOAT_EQ(c.f0, 20.0f);
             EXPECT_FLOAT_EQ(c.f1, 0.25f);
         }},
        {CAN_CMD_SET_TRACKING_OFFSET, {{"offset_mm", 7.5}}, [](const can_cmd_t &c) { EXPECT_FLOAT_EQ(c.f0, 7.5f); }},
        {CAN_CMD_SET_GAINS, {{"rho", 0.8}, {"eps_mm", 0.005}, {"delta_mm", 0.01}},
         [](const can_cmd_t &c) {
             EXPECT_NEAR(c.rho, 0.8f, 1e-6f);
             EXPECT_NEAR(c.eps_mm, 0.005f, 1e-9f);
             EXPECT_NEAR(c.delta_mm, 0.01f, 1e-9f);
         }},
        {CAN_CMD_GET_PARAM, {{"index", 17}}, [](const can_cmd_t &c) { EXPECT_EQ(c.index, 17); }},
        {CAN_CMD_SET_PARAM, {{"index", 3}, {"type", 0}, {"value_f32", 0.125}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.index, 3);
             EXPECT_EQ(c.value.type, PARAMS_FLOAT);
             EXPECT_FLOAT_EQ(c.value.f, 0.125f);
         }},
        {CAN_CMD_SET_PARAM, {{"index", 0}, {"type", 1}, {"value_i32", -5}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.value.type, PARAMS_INT);
             EXPECT_EQ(c.value.i, -5);
         }},
        {CAN_CMD_RESTORE, {{"source", 1}}, [](const can_cmd_t &c) { EXPECT_EQ(c.source, 1); }},
        {CAN_CMD_UPLOAD,
         {{"cs", CAN_UPLOAD_ACK}, {"object", 1}, {"blksize", 100}, {"ackseq", 93}, {"block", 0xA51C}, {"reason", 0}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.up.cs, CAN_UPLOAD_ACK);
             EXPECT_EQ(c.up.object, 1);
             EXPECT_EQ(c.up.blksize, 100);
             EXPECT_EQ(c.up.ackseq, 93);
             EXPECT_EQ(c.up.block, 0xA51C);
             EXPECT_EQ(c.up.reason, 0);
         }},
        {CAN_CMD_REC_ARM, {{"trigger", 3}, {"sel", 2}, {"pre_pct", 25}, {"decimation", 0xA51C}, {"level", -0.375}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.rec.trigger, 3);
             EXPECT_EQ(c.rec.sel, 2);
             EXPECT_EQ(c.rec.pre_pct, 25);
             EXPECT_EQ(c.rec.decimation, 0xA51C);
             EXPECT_EQ(c.rec.level, -0.375f);
         }},
        {CAN_CMD_EXCITE_CFG, {{"window_mm", 5.5}, {"fe_max_mm", 0.25}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.f0, 5.5f);
             EXPECT_EQ(c.f1, 0.25f);
         }},
        {CAN_CMD_EXCITE, {{"amp_v", 1.5}, {"bit_ticks", 0x1234}, {"bits", 1022}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.ex.amp_v, 1.5f);
             EXPECT_EQ(c.ex.bit_ticks, 0x1234);
             EXPECT_EQ(c.ex.bits, 1022);
         }},
        {CAN_CMD_UPLOAD,
         {{"cs", CAN_UPLOAD_ABORT}, {"object", 0}, {"blksize", 0}, {"ackseq", 0}, {"block", 0}, {"reason", SERVO_E_CRC}},
         [](const can_cmd_t &c) {
             EXPECT_EQ(c.up.cs, CAN_UPLOAD_ABORT);
             EXPECT_EQ(c.up.reason, SERVO_E_CRC);
         }},
    };
    for (const auto &p : probes) {
        const Message &m = dbc().at(can_codec_id(1, p.cmd));
        hal_can_frame_t f{};
        f.id = m.id;
        f.dlc = 8;
        const Signal *mx = multiplexor(m);
        if (mx != nullptr) {
            ASSERT_EQ(p.values.count(mx->name), 1u) << m.name << ": give the multiplexor " << mx->name;
            dbc_encode(f, *mx, p.values.at(mx->name));
        }
        for (const auto &kv : p.values) {
            const Signal *s = m.find(kv.first);
            ASSERT_NE(s, nullptr) << m.name << "." << kv.first;
            if (s->mux >= 0) {
                ASSERT_NE(mx, nullptr) << m.name << "." << s->name << ": m" << s->mux << " without a multiplexor";
                ASSERT_EQ((double)s->mux, p.values.at(mx->name))
                    << m.name << "." << s->name << " (m" << s->mux << ") does not apply when " << mx->name
                    << " = " << p.values.at(mx->name);
            }
            dbc_encode(f, *s, kv.second);
        }
        // Both ways: the signals that apply to this frame are exactly the ones given.
        std::map<std::string, double> applying;
        for (const Signal *s : active(m, f)) {
            applying[s->name] = 0;
        }
        EXPECT_EQ(names(applying), names(p.values)) << m.name;
        can_cmd_t c{};
        ASSERT_EQ(can_codec_decode(&f, &c), SERVO_OK) << m.name;
        p.check(c);
        // And back: the firmware's host-side encoder gives the same bytes.
        hal_can_frame_t g{};
        can_codec_encode_cmd(1, &c, &g);
        for (int i = 0; i < 8; ++i) {
            EXPECT_EQ(f.data[i], g.data[i]) << m.name << " byte " << i;
        }
    }
}

// Drive -> host: frames the firmware encodes decode through the DBC to the same values.
TEST(Dbc, DriveFramesDecodeThroughTheDbcToTheFirmwareValues)
{
    hal_can_frame_t f{};
    const can_heartbeat_t hb = {SERVO_STATE_TRACKING, 0xA5, 0x0102, 123456789u};
    can_codec_encode_heartbeat(1, &hb, &f);
    EXPECT_EQ(names(dbc_decode_frame(f)), "faults flags state tick");
    const Message &h = dbc().at(f.id);
    EXPECT_EQ(dbc_decode(f, *h.find("state")), 3);
    EXPECT_EQ(dbc_decode(f, *h.find("flags")), 0xA5);
    EXPECT_EQ(dbc_decode(f, *h.find("faults")), 0x0102);
    EXPECT_EQ(dbc_decode(f, *h.find("tick")), 123456789.0);

    const can_reply_t r = {CAN_CMD_SET_TRACKING, SERVO_E_NOT_INTEGER_N, 9, SERVO_STATE_HOLD};
    can_codec_encode_reply(1, &r, &f);
    EXPECT_EQ(names(dbc_decode_frame(f)), "cmd detail reason state");
    const Message &rp = dbc().at(f.id);
    EXPECT_EQ(dbc_decode(f, *rp.find("cmd")), CAN_CMD_SET_TRACKING);
    EXPECT_EQ(dbc_decode(f, *rp.find("reason")), SERVO_E_NOT_INTEGER_N);
    EXPECT_EQ(dbc_decode(f, *rp.find("detail")), 9);
    EXPECT_EQ(dbc_decode(f, *rp.find("state")), SERVO_STATE_HOLD);

    // PARAM_VALUE is multiplexed on type: type 0 carries value_f32 only, type 1 value_i32 only.
    params_value_t v{PARAMS_FLOAT, 0.8f, 0};
    can_codec_encode_param_value(1, 2, &v, &f);
    std::map<std::string, double> d = dbc_decode_frame(f);
    EXPECT_EQ(names(d), "index type value_f32");
    EXPECT_EQ(d["index"], 2);
    EXPECT_EQ(d["type"], 0);
    EXPECT_EQ((float)d["value_f32"], 0.8f);
    v = {PARAMS_INT, 0.0f, -7};
    can_codec_encode_param_value(1, 0x0102, &v, &f);
    d = dbc_decode_frame(f);
    EXPECT_EQ(names(d), "index type value_i32");
    EXPECT_EQ(d["index"], 0x0102);
    EXPECT_EQ(d["type"], 1);
    EXPECT_EQ(d["value_i32"], -7);
    v = {PARAMS_INT, 0.0f, INT32_MIN};
    can_codec_encode_param_value(1, 0, &v, &f);
    EXPECT_EQ(dbc_decode_frame(f)["value_i32"], (double)INT32_MIN);

    // The block upload's drive frames.
    const can_upload_info_t info = {127, 1, 0x00ABCDEFu, 0xCBF43926u};
    can_codec_encode_upload_info(1, &info, &f);
    d = dbc_decode_frame(f);
    EXPECT_EQ(names(d), "blksize crc end words");
    EXPECT_EQ(d["blksize"], 127);
    EXPECT_EQ(d["end"], 1);
    EXPECT_EQ(d["words"], (double)0x00ABCDEFu);
    EXPECT_EQ(d["crc"], (double)0xCBF43926u);
    can_upload_seg_t seg{};
    seg.seq = 77;
    seg.last = 0;
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        seg.data[i] = (uint16_t)(0x31 * (i + 1));
    }
    can_codec_encode_upload_seg(1, &seg, &f);
    d = dbc_decode_frame(f);
    EXPECT_EQ(names(d), "data0 data1 data2 data3 data4 data5 data6 last seq");
    EXPECT_EQ(d["seq"], 77);
    EXPECT_EQ(d["last"], 0);
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        EXPECT_EQ(d["data" + std::to_string(i)], (0x31 * (i + 1)) & 0xFF) << i;
    }

    const std::vector<std::pair<uint16_t, std::pair<const char *, const char *>>> pairs = {
        {CAN_CMD_TELEM_POS, {"pos_mm", "err_mm"}},
        {CAN_CMD_TELEM_CTRL, {"s_mm", "cmd_v"}},
        {CAN_CMD_TELEM_BAND, {"band_mm", "meter_band_mm"}},
        {CAN_CMD_TELEM_METER, {"delta_mm", "mid_mm"}},
    };
    for (const auto &p : pairs) {
        can_codec_encode_f32_pair(1, p.first, 1.5f, -0.0625f, &f);
        const Message &m = dbc().at(f.id);
        std::map<std::string, double> t = dbc_decode_frame(f);
        EXPECT_EQ(names(t), names({{p.second.first, 0}, {p.second.second, 0}})) << m.name;
        EXPECT_EQ(t[p.second.first], 1.5) << m.name;
        EXPECT_EQ(t[p.second.second], -0.0625) << m.name;
    }
}

// The multiplexor of SET_PARAM / PARAM_VALUE is the codec's type: one value group per
// params_type_t, of the codec's representation, and a type with no group is refused.
TEST(Dbc, ParamMessagesAreMultiplexedOnTheCodecsType)
{
    for (uint16_t cmd : {(uint16_t)CAN_CMD_SET_PARAM, (uint16_t)CAN_CMD_PARAM_VALUE}) {
        const Message &m = dbc().at(can_codec_id(1, cmd));
        const Signal *mx = multiplexor(m);
        ASSERT_NE(mx, nullptr) << m.name;
        EXPECT_EQ(mx->name, "type");
        EXPECT_EQ(mx->start, 16);
        EXPECT_EQ(mx->len, 8);
        std::map<int, std::vector<std::string>> groups;
        for (const auto &s : m.sigs) {
            if (s.mux >= 0) {
                groups[s.mux].push_back(s.name);
            }
        }
        ASSERT_EQ(groups.size(), 2u) << m.name;
        EXPECT_EQ(groups[PARAMS_FLOAT], std::vector<std::string>{"value_f32"}) << m.name;
        EXPECT_EQ(groups[PARAMS_INT], std::vector<std::string>{"value_i32"}) << m.name;
        EXPECT_TRUE(m.find("value_f32")->is_float);
        EXPECT_FALSE(m.find("value_i32")->is_float);
        EXPECT_TRUE(m.find("value_i32")->is_signed);
        EXPECT_EQ(mx->min, 0);
        EXPECT_EQ(mx->max, 1);
    }
    // A SET_PARAM whose type has no group in the DBC: nothing applies but index and type, and
    // the drive refuses it.
    const Message &sp = dbc().at(can_codec_id(1, CAN_CMD_SET_PARAM));
    hal_can_frame_t f{};
    f.id = sp.id;
    f.dlc = 8;
    dbc_encode(f, *sp.find("index"), 3);
    dbc_encode(f, *sp.find("type"), 2);
    EXPECT_EQ(names(dbc_decode_frame(f)), "index type");
    can_cmd_t c{};
    EXPECT_EQ(can_codec_decode(&f, &c), SERVO_E_TYPE);
}

// The block upload's fields: each DBC signal covers exactly the bits the codec writes for it
// (the frame with the field all ones XOR the frame with it zero).
TEST(Dbc, UploadSignalsCoverExactlyTheCodecsBits)
{
    auto mask_of = [](const hal_can_frame_t &a, const hal_can_frame_t &b) {
        uint64_t m = 0;
        for (int i = 0; i < 8; ++i) {
            m |= (uint64_t)((a.data[i] ^ b.data[i]) & 0xFF) << (8 * i);
        }
        return m;
    };
    auto span_of = [](const Message &m, const char *sig) {
        const Signal *s = m.find(sig);
        EXPECT_NE(s, nullptr) << m.name << "." << sig;
        return (s == nullptr) ? 0ull : (((1ull << s->len) - 1) << s->start);
    };
    size_t checked = 0;
    {
        const Message &m = dbc().at(can_codec_id(1, CAN_CMD_UPLOAD));
        can_cmd_t z{};
        z.cmd = CAN_CMD_UPLOAD;
        hal_can_frame_t fz{}, fo{};
        can_codec_encode_cmd(1, &z, &fz);
        const std::vector<std::pair<const char *, uint16_t can_upload_t::*>> fields = {
            {"cs", &can_upload_t::cs},         {"object", &can_upload_t::object}, {"blksize", &can_upload_t::blksize},
            {"ackseq", &can_upload_t::ackseq}, {"block", &can_upload_t::block},   {"reason", &can_upload_t::reason}};
        for (const auto &fl : fields) {
            can_cmd_t o = z;
            o.up.*fl.second = 0xFFFF;
            can_codec_encode_cmd(1, &o, &fo);
            EXPECT_EQ(mask_of(fo, fz), span_of(m, fl.first)) << m.name << "." << fl.first;
            ++checked;
        }
        EXPECT_EQ(m.sigs.size(), fields.size());
    }
    {
        const Message &m = dbc().at(can_codec_id(1, CAN_CMD_UPLOAD_INFO));
        const can_upload_info_t z = {0, 0, 0, 0};
        hal_can_frame_t fz{}, fo{};
        can_codec_encode_upload_info(1, &z, &fz);
        can_upload_info_t o = z;
        o.blksize = 0xFFFF;
        can_codec_encode_upload_info(1, &o, &fo);
        EXPECT_EQ(mask_of(fo, fz), span_of(m, "blksize"));
        o = z;
        o.end = 0xFFFF;
        can_codec_encode_upload_info(1, &o, &fo);
        EXPECT_EQ(mask_of(fo, fz), span_of(m, "end"));
        o = z;
        o.words = 0xFFFFFFFFu;
        can_codec_encode_upload_info(1, &o, &fo);
        EXPECT_EQ(mask_of(fo, fz), span_of(m, "words"));
        o = z;
        o.crc = 0xFFFFFFFFu;
        can_codec_encode_upload_info(1, &o, &fo);
        EXPECT_EQ(mask_of(fo, fz), span_of(m, "crc"));
        checked += 4;
        EXPECT_EQ(m.sigs.size(), 4u);
    }
    {
        const Message &m = dbc().at(can_codec_id(1, CAN_CMD_UPLOAD_SEG));
        const can_upload_seg_t z{};
        hal_can_frame_t fz{}, fo{};
        can_codec_encode_upload_seg(1, &z, &fz);
        can_upload_seg_t o = z;
        o.seq = 0xFFFF;
        can_codec_encode_upload_seg(1, &o, &fo);
        EXPECT_EQ(mask_of(fo, fz), span_of(m, "seq"));
        o = z;
        o.last = 0xFFFF;
        can_codec_encode_upload_seg(1, &o, &fo);
        EXPECT_EQ(mask_of(fo, fz), span_of(m, "last"));
        for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
            o = z;
            o.data[i] = 0xFFFF;
            can_codec_encode_upload_seg(1, &o, &fo);
            EXPECT_EQ(mask_of(fo, fz), span_of(m, ("data" + std::to_string(i)).c_str())) << i;
        }
        checked += 2 + CAN_UPLOAD_SEG_BYTES;
        EXPECT_EQ(m.sigs.size(), 2u + CAN_UPLOAD_SEG_BYTES);
    }
    EXPECT_EQ(checked, 19u);
}

TEST(Dbc, SignalsFitTheirFramesAndDoNotOverlap)
{
    for (const auto &kv : dbc()) {
        std::map<int, std::vector<std::pair<int, int>>> by_mux;
        for (const auto &s : kv.second.sigs) {
            EXPECT_LE(s.start + s.len, 64) << kv.second.name << "." << s.name;
            EXPECT_TRUE(s.little) << "little-endian fields only";
            if (s.is_float) {
                EXPECT_EQ(s.len, 32);
            }
            by_mux[s.mux < 0 ? -1 : s.mux].push_back({s.start, s.start + s.len});
        }
        for (auto &g : by_mux) {
            if (g.first >= 0) {
                for (const auto &plain : by_mux[-1]) {
                    g.second.push_back(plain);
                }
            }
            auto spans = g.second;
            std::sort(spans.begin(), spans.end());
            for (size_t i = 1; i < spans.size(); ++i) {
                EXPECT_LE(spans[i - 1].second, spans[i].first) << kv.second.name;
            }
        }
    }
}

} // namespace
