// SPDX-License-Identifier: MIT
// Helpers shared by the app tests: build command frames, read what the drive answered.
#ifndef APP_TEST_UTIL_H
#define APP_TEST_UTIL_H

#include <cstdint>
#include <string>
#include <vector>

extern "C" {
#include "servo/app/can_codec.h"
#include "servo/app/servo.h"
#include "servo/app/servo_fault.h"
}

namespace apptest {

constexpr uint16_t kNode = 1;

inline can_cmd_t cmd(uint16_t id)
{
    can_cmd_t c{};
    c.cmd = id;
    return c;
}

inline hal_can_frame_t frame(const can_cmd_t &c, uint16_t node = kNode)
{
    hal_can_frame_t f{};
    can_codec_encode_cmd(node, &c, &f);
    return f;
}

inline hal_can_frame_t simple(uint16_t id) { return frame(cmd(id)); }

inline hal_can_frame_t set_mode(uint16_t mode)
{
    can_cmd_t c = cmd(CAN_CMD_SET_MODE);
    c.mode = mode;
    return frame(c);
}

inline hal_can_frame_t move_to(float target_mm)
{
    can_cmd_t c = cmd(CAN_CMD_MOVE_TO);
    c.f0 = target_mm;
    return frame(c);
}

inline hal_can_frame_t set_tracking(float amp_mm, float freq_hz)
{
    can_cmd_t c = cmd(CAN_CMD_SET_TRACKING);
    c.f0 = amp_mm;
    c.f1 = freq_hz;
    return frame(c);
}

inline hal_can_frame_t set_offset(float offset_mm)
{
    can_cmd_t c = cmd(CAN_CMD_SET_TRACKING_OFFSET);
    c.f0 = offset_mm;
    return frame(c);
}

inline hal_can_frame_t set_param_f(uint16_t index, float v)
{
    can_cmd_t c = cmd(CAN_CMD_SET_PARAM);
    c.index = index;
    c.value.type = PARAMS_FLOAT;
    c.value.f = v;
    return frame(c);
}

inline hal_can_frame_t set_param_i(uint16_t index, int32_t v)
{
    can_cmd_t c = cmd(CAN_CMD_SET_PARAM);
    c.index = index;
    c.value.type = PARAMS_INT;
    c.value.i = v;
    return frame(c);
}

/** Index of a parameter by name (-1 when absent). */
inline int32_t param_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        const params_desc_t *d = params_desc(i);
        if (std::string(d->name) == name) {
            return i;
        }
    }
    return -1;
}

/** REPLY frames among frames. */
inline std::vector<can_reply_t> replies(const std::vector<hal_can_frame_t> &frames)
{
    std::vector<can_reply_t> out;
    for (const auto &f : frames) {
        if ((f.id & CAN_CODEC_CMD_MASK) == CAN_CMD_REPLY) {
            can_reply_t r{};
            can_codec_decode_reply(&f, &r);
            out.push_back(r);
        }
    }
    return out;
}

inline servo_status_t status()
{
    servo_status_t s{};
    servo_get_status(&s);
    return s;
}

}  // namespace apptest

#endif
