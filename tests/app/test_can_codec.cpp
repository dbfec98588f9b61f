// SPDX-License-Identifier: MIT
// The CAN codec: IDs, little-endian packing, format checks of every host command.
#include <gtest/gtest.h>

#include <limits>

extern "C" {
#include "servo/app/can_codec.h"
#include "servo/app/recorder.h"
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
        if (c.cmd == CAN_CMD_UPLOAD) {
            c.up = {CAN_UPLOAD_ACK, 1, 127, 126, 0xFEDC, 0};
        }
        if (c.cmd == CAN_CMD_REC_ARM) {
            c.rec = {RECORDER_TRIG_FALL, RECORDER_CH_S_MM, 99, 0xFEDC, -2.5f};
        }
        if (c.cmd == CAN_CMD_EXCITE_CFG) {
            c.f0 = 4.5f;
            c.f1 = 0.75f;
        }
        if (c.cmd == CAN_CMD_EXCITE) {
            c.ex = {2.25f, 0xFEDC, 0x1FF0};
        }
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
        EXPECT_EQ(d.up.cs, c.up.cs) << msgs[i].name;
        EXPECT_EQ(d.up.object, c.up.object) << msgs[i].name;
        EXPECT_EQ(d.up.blksize, c.up.blksize) << msgs[i].name;
        EXPECT_EQ(d.up.ackseq, c.up.ackseq) << msgs[i].name;
        EXPECT_EQ(d.up.block, c.up.block) << msgs[i].name;
        EXPECT_EQ(d.up.reason, c.up.reason) << msgs[i].name;
        EXPECT_EQ(d.rec.trigger, c.rec.trigger) << msgs[i].name;
        EXPECT_EQ(d.rec.sel, c.rec.sel) << msgs[i].name;
        EXPECT_EQ(d.rec.pre_pct, c.rec.pre_pct) << msgs[i].name;
        EXPECT_EQ(d.rec.decimation, c.rec.decimation) << msgs[i].name;
        EXPECT_EQ(d.rec.level, c.rec.level) << msgs[i].name;
        EXPECT_EQ(d.ex.amp_v, c.ex.amp_v) << msgs[i].name;
        EXPECT_EQ(d.ex.bit_ticks, c.ex.bit_ticks) << msgs[i].name;
        EXPECT_EQ(d.ex.bits, c.ex.bits) << msgs[i].name;
        ++checked;
    }
    EXPECT_EQ(checked, 21);
}

// UPLOAD: every client command specifier round-trips with its fields at their byte offsets;
// a cs outside the list is refused (reason range) with the command known for the reply.
TEST(CanCodec, UploadRoundTripsEveryCsAndRefusesAnUnknownOne)
{
    const can_upload_t reqs[] = {
        {CAN_UPLOAD_INITIATE, 1, 127, 0, 0, 0}, {CAN_UPLOAD_START, 0, 0, 0, 0, 0},
        {CAN_UPLOAD_ACK, 0, 64, 17, 0xBEEF, 0}, {CAN_UPLOAD_END, 0, 0, 0, 0, 0},
        {CAN_UPLOAD_ABORT, 0, 0, 0, 0, SERVO_E_CRC},
    };
    for (const auto &r : reqs) {
        can_cmd_t c{};
        c.cmd = CAN_CMD_UPLOAD;
        c.up = r;
        hal_can_frame_t f{};
        can_codec_encode_cmd(3, &c, &f);
        EXPECT_EQ(f.id, 0x076u);
        EXPECT_EQ(f.dlc, 8u);
        EXPECT_EQ(f.data[0], r.cs);
        EXPECT_EQ(f.data[1], r.object);
        EXPECT_EQ(f.data[2], r.blksize);
        EXPECT_EQ(f.data[3], r.ackseq);
        EXPECT_EQ(f.data[4], r.block & 0xFF);
        EXPECT_EQ(f.data[5], r.block >> 8);
        EXPECT_EQ(f.data[6], r.reason);
        EXPECT_EQ(f.data[7], 0u);
        can_cmd_t d{};
        ASSERT_EQ(can_codec_decode(&f, &d), SERVO_OK) << r.cs;
        EXPECT_EQ(d.cmd, CAN_CMD_UPLOAD);
        EXPECT_EQ(d.up.cs, r.cs);
        EXPECT_EQ(d.up.object, r.object);
        EXPECT_EQ(d.up.blksize, r.blksize);
        EXPECT_EQ(d.up.ackseq, r.ackseq);
        EXPECT_EQ(d.up.block, r.block);
        EXPECT_EQ(d.up.reason, r.reason);
    }
    can_cmd_t c{};
    c.cmd = CAN_CMD_UPLOAD;
    c.up.cs = CAN_UPLOAD_CS_COUNT;
    hal_can_frame_t f{};
    can_codec_encode_cmd(1, &c, &f);
    can_cmd_t d{};
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_RANGE);
    EXPECT_EQ(d.cmd, CAN_CMD_UPLOAD);
    c.up.cs = CAN_UPLOAD_ACK;
    can_codec_encode_cmd(1, &c, &f);
    f.dlc = 7;
    EXPECT_EQ(can_codec_decode(&f, &d), SERVO_E_LENGTH);
}

TEST(CanCodec, UploadInfoAndSegmentRoundTripAndMaskTheirFields)
{
    hal_can_frame_t f{};
    const can_upload_info_t info = {100, 1, 0x00123456u, 0xDEADBEEFu};
    can_codec_encode_upload_info(2, &info, &f);
    EXPECT_EQ(f.id, 0x057u);
    EXPECT_EQ(f.dlc, 8u);
    EXPECT_EQ(f.data[0], 100u | 0x80u);
    EXPECT_EQ(f.data[1], 0x56u);
    EXPECT_EQ(f.data[3], 0x12u);
    EXPECT_EQ(f.data[4], 0xEFu);
    EXPECT_EQ(f.data[7], 0xDEu);
    can_upload_info_t i2{};
    can_codec_decode_upload_info(&f, &i2);
    EXPECT_EQ(i2.blksize, 100u);
    EXPECT_EQ(i2.end, 1u);
    EXPECT_EQ(i2.words, 0x00123456u);
    EXPECT_EQ(i2.crc, 0xDEADBEEFu);
    // Out-of-width values are masked, never spilled into the neighbour field.
    const can_upload_info_t wide = {0x1FF, 0, 0x7F000001u, 0};
    can_codec_encode_upload_info(1, &wide, &f);
    can_codec_decode_upload_info(&f, &i2);
    EXPECT_EQ(i2.blksize, 0x7Fu);
    EXPECT_EQ(i2.end, 0u);
    EXPECT_EQ(i2.words, 1u);

    can_upload_seg_t s{};
    s.seq = 127;
    s.last = 1;
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        s.data[i] = (uint16_t)(0x100 | (0x10 + i)); // a stray high bit in a 16-bit char is masked
    }
    can_codec_encode_upload_seg(1, &s, &f);
    EXPECT_EQ(f.id, 0x038u);
    EXPECT_EQ(f.data[0], 0xFFu);
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        EXPECT_EQ(f.data[1 + i], (uint16_t)(0x10 + i));
    }
    can_upload_seg_t s2{};
    can_codec_decode_upload_seg(&f, &s2);
    EXPECT_EQ(s2.seq, 127u);
    EXPECT_EQ(s2.last, 1u);
    for (int i = 0; i < CAN_UPLOAD_SEG_BYTES; ++i) {
        EXPECT_EQ(s2.data[i], (uint16_t)(0x10 + i));
    }
    s.seq = 1;
    s.last = 0;
    can_codec_encode_upload_seg(1, &s, &f);
    can_codec_decode_upload_seg(&f, &s2);
    EXPECT_EQ(s2.seq, 1u);
    EXPECT_EQ(s2.last, 0u);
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
