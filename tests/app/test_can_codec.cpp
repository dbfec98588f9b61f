// SPDX-License-Identifier: MIT
// The CAN codec: IDs, little-endian packing, format checks of every host command.
#include <gtest/gtest.h>

#include <limits>

extern "C" {
#include "servo/app/can_codec.h"
#include "servo/app/wire.h"
}

namespace {

TEST(CanCodec, IdIsNodeShiftedFiveOrCommand)
{
    EXPECT_EQ(can_codec_id(1, CAN_CMD_HEARTBEAT), 0x020u);
    EXPECT_EQ(can_codec_id(3, CAN_CMD_TELEM_METER), 0x075u);
    EXPECT_EQ(can_codec_id(63, 0x1F), 0x7FFu);
}

TEST(CanCodec, FloatsAreLittleEndianIeee754InByteSizedWords)
{
    uint16_t b[8] = {0};
    wire_put_f32(b, 0, 1.0f); // 0x3F800000
    EXPECT_EQ(b[0], 0x00);
    EXPECT_EQ(b[1], 0x00);
    EXPECT_EQ(b[2], 0x80);
    EXPECT_EQ(b[3], 0x3F);
    EXPECT_EQ(wire_get_f32(b, 0), 1.0f);
    b[4] = 0x1FF; // a stray high bit in a 16-bit char is masked
    EXPECT_EQ(wire_get_uint(b, 4, 1), 0xFFu);
}

TEST(CanCodec, EveryHostCommandRoundTrips)
{
    int32_t n = 0;
    const can_codec_msg_t *msgs = can_codec_messages(&n);
    int checked = 0;
    for (int32_t i = 0; i < n; ++i) {
        if (msgs[i].dir != CAN_DIR_TO_DRIVE) {
            continue;
        }
        can_cmd_t c{};
        c.cmd = msgs[i].cmd;
        c.mode = 2;
        c.index = 5;
        c.source = 1;
        c.value = {PARAMS_FLOAT, 0.25f, 0};
        c.f0 = (c.cmd == CAN_CMD_MOVE_TO || c.cmd == CAN_CMD_SET_TRACKING || c.cmd == CAN_CMD_SET_TRACKING_OFFSET) ? 3.5f : 0.0f;
        c.f1 = (c.cmd == CAN_CMD_SET_TRACKING) ? 0.25f : 0.0f;
        c.rho = (c.cmd == CAN_CMD_SET_GAINS) ? 0.4f : 0.0f;
        c.eps_mm = (c.cmd == CAN_CMD_SET_GAINS) ? 0.18f : 0.0f;
        c.delta_mm = (c.cmd == CAN_CMD_SET_GAINS) ? 0.1f : 0.0f;
        hal_can_frame_t f{};
        can_codec_encode_cmd(1, &c, &f);
        can_cmd_t d{};
        ASSERT_EQ(can_codec_decode(&f, &d), SERVO_OK) << msgs[i].name;
        EXPECT_EQ(d.cmd, c.cmd);
        EXPECT_EQ(d.f0, c.f0) << msgs[i].name;
        EXPECT_EQ(d.f1, c.f1) << msgs[i].name;
        EXPECT_NEAR(d.rho, c.rho, 5e-5f);
        EXPECT_NEAR(d.eps_mm, c.eps_mm, 5e-7f);
        EXPECT_NEAR(d.delta_mm, c.delta_mm, 5e-7f);
        ++checked;
    }
    EXPECT_EQ(checked, 15);
}

TEST(CanCodec, FormatErrorsAreRefusedWithTheirReason)
{
    hal_can_frame_t f{};
    can_cmd_t c{};
    c.cmd = CAN_CMD_MOVE_TO;
    c.f0 = 1.0f;
    can_codec_encode_cmd(1, &c, &f);
    can_cmd_t d{};
    f.dlc = 7;
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_LENGTH);
    EXPECT_EQ(d.cmd, CAN_CMD_MOVE_TO) << "the command is known for the reply";
    f.dlc = 8;
    wire_put_f32(f.data, 0, std::numeric_limits<float>::infinity());
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_NOT_FINITE);
    wire_put_f32(f.data, 0, std::numeric_limits<float>::quiet_NaN());
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_NOT_FINITE);
    f.id = can_codec_id(1, 0x1E);
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_UNKNOWN);
    f.id = can_codec_id(1, CAN_CMD_HEARTBEAT);
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_UNKNOWN) << "drive messages are not commands";
    c = can_cmd_t{};
    c.cmd = CAN_CMD_SET_MODE;
    c.mode = 0;
    can_codec_encode_cmd(1, &c, &f);
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_RANGE);
    c.cmd = CAN_CMD_RESTORE;
    c.source = 2;
    can_codec_encode_cmd(1, &c, &f);
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_RANGE);
}

} // namespace
