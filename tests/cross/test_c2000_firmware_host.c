/* SPDX-License-Identifier: MIT */
/*
 * cross.c2000_firmware_on_host_registers: the whole drive (servo_init, servo_poll, the real
 * servo_isr through board_timer0_isr) on the TMS320F28379D port compiled for the host, its
 * registers in f28_host_mem with the DCAN message-object model of f28_host_regs.h. Issue 16,
 * defect 7 from the firmware's side: a SET_PARAM that leaves node_id alone must not touch the
 * receive objects (servo_cfg_apply_board calls hal_can_set_filter only on a new node ID), so a
 * frame that arrives while the drive handles it is answered; a SET_PARAM of node_id moves every
 * receive object to the new node after the reply went out from the old one.
 */
#include <stdio.h>
#include <string.h>

#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "hal/hal_can.h"
#include "servo/app/can_codec.h"
#include "servo/app/params.h"
#include "servo/app/servo.h"

#include "f28_host_regs.h"

static int g_checks, g_fail;
#define CHECK(cond, ...)                                 \
    do {                                                 \
        ++g_checks;                                      \
        if (!(cond)) {                                   \
            ++g_fail;                                    \
            printf("FAIL %s:%d: ", __FILE__, __LINE__); \
            printf(__VA_ARGS__);                         \
            printf("\n");                                \
        }                                                \
    } while (0)

static uint16_t param_index(const char *name)
{
    for (int32_t i = 0; i < params_count(); ++i) {
        if (strcmp(params_desc(i)->name, name) == 0) {
            return (uint16_t)i;
        }
    }
    return 0xFFFFu;
}

/* A host frame on the bus; the object the message handler put it in (0: refused). */
static uint16_t bus_send(uint16_t node, const can_cmd_t *c)
{
    hal_can_frame_t f;
    can_codec_encode_cmd(node, c, &f);
    return f28_dcan_receive(f.id, f.dlc, f.data);
}

/* Frames the drive sent since tx0 with this ID (and, for a REPLY, this first byte). */
static int sent_since(uint32_t tx0, uint32_t id, int data0)
{
    int n = 0;
    for (uint32_t k = tx0; k < f28_dcan.tx_count; ++k) {
        const uint32_t i = k % F28_DCAN_TX_LOG;
        n += (f28_dcan.tx_id[i] == id && (data0 < 0 || f28_dcan.tx_data0[i] == (uint16_t)data0)) ? 1 : 0;
    }
    return n;
}

static void tick(int n)
{
    for (int i = 0; i < n; ++i) {
        board_timer0_isr();
        servo_poll();
    }
}

int main(void)
{
    f28_host_regs_reset();
    for (uint32_t i = 0; i < 256u; ++i) { /* erased NVM sectors: the drive boots on defaults */
        f28_host_mem[0xBC000u + i] = 0xFFFFu;
        f28_host_mem[0xBE000u + i] = 0xFFFFu;
    }
    servo_init();
    tick(3);
    CHECK(sent_since(0u, can_codec_id(1u, CAN_CMD_HEARTBEAT), -1) >= 1, "boot heartbeat from node 1");
    CHECK(f28_dcan_obj_id(2u) == 0x020u && f28_dcan.obj[2].msk == (CAN_IFMSK_MXTD | CAN_IFMSK_MDIR | (0x7E0u << 18)),
          "receive objects on node 1's filter after servo_init");

    /* SET_PARAM cmd_limit_v = 9 V (node_id unchanged), and a GET_STATUS that arrives while the
     * drive reads the SET_PARAM out of its object (it lands in the object just freed). */
    const uint32_t rx_writes0 = f28_dcan.rx_writes;
    const uint32_t tx0 = f28_dcan.tx_count;
    can_cmd_t sp;
    memset(&sp, 0, sizeof sp);
    sp.cmd = CAN_CMD_SET_PARAM;
    sp.index = param_index("cmd_limit_v");
    sp.value.type = PARAMS_FLOAT;
    sp.value.f = 9.0f;
    CHECK(bus_send(1u, &sp) == 2u, "SET_PARAM in object 2");
    can_cmd_t gs;
    memset(&gs, 0, sizeof gs);
    gs.cmd = CAN_CMD_GET_STATUS;
    hal_can_frame_t gf;
    can_codec_encode_cmd(1u, &gs, &gf);
    f28_dcan.deliver_at_read = f28_dcan.reads + 1u;
    f28_dcan.deliver_id = gf.id;
    f28_dcan.deliver_dlc = gf.dlc;
    memcpy(f28_dcan.deliver_data, gf.data, sizeof gf.data);
    servo_poll();
    servo_poll();
    f28_dcan.deliver_at_read = 0u;
    CHECK(f28_dcan.delivered_obj != 0u, "GET_STATUS on the bus during the SET_PARAM");
    CHECK(sent_since(tx0, can_codec_id(1u, CAN_CMD_REPLY), CAN_CMD_SET_PARAM) == 1, "SET_PARAM answered");
    CHECK(servo_get_params()->cmd_limit_v == 9.0f, "cmd_limit_v taken");
    CHECK(sent_since(tx0, can_codec_id(1u, CAN_CMD_HEARTBEAT), -1) == 1,
          "the GET_STATUS behind the SET_PARAM answered (%d heartbeats): lost if the receive objects were rewritten",
          sent_since(tx0, can_codec_id(1u, CAN_CMD_HEARTBEAT), -1));
    CHECK(f28_dcan.rx_writes == rx_writes0,
          "SET_PARAM without a node change rewrote the receive objects (%u write transfers): hal_can_set_filter called",
          (unsigned)(f28_dcan.rx_writes - rx_writes0));

    /* RESTORE defaults (node 1 again): no filter change either */
    const uint32_t rx_writes1 = f28_dcan.rx_writes;
    const uint32_t tx1 = f28_dcan.tx_count;
    can_cmd_t rs;
    memset(&rs, 0, sizeof rs);
    rs.cmd = CAN_CMD_RESTORE;
    rs.source = 1u;
    (void)bus_send(1u, &rs);
    servo_poll();
    CHECK(sent_since(tx1, can_codec_id(1u, CAN_CMD_REPLY), CAN_CMD_RESTORE) == 1 && servo_get_params()->cmd_limit_v == 10.0f,
          "RESTORE defaults answered and taken");
    CHECK(f28_dcan.rx_writes == rx_writes1, "RESTORE with the same node rewrote the receive objects (%u transfers)",
          (unsigned)(f28_dcan.rx_writes - rx_writes1));

    /* SET_PARAM node_id = 3: the reply from node 1, then every receive object on node 3 */
    const uint32_t tx2 = f28_dcan.tx_count;
    sp.index = param_index("node_id");
    sp.value.type = PARAMS_INT;
    sp.value.i = 3;
    (void)bus_send(1u, &sp);
    servo_poll();
    CHECK(sent_since(tx2, can_codec_id(1u, CAN_CMD_REPLY), CAN_CMD_SET_PARAM) == 1, "node_id change answered from node 1");
    unsigned moved = 0u;
    for (uint16_t obj = 2u; obj <= 17u; ++obj) {
        moved += (f28_dcan_obj_id(obj) == 0x060u && (f28_dcan.obj[obj].arb & CAN_IFARB_MSGVAL) != 0u) ? 1u : 0u;
    }
    CHECK(moved == 16u, "%u of 16 receive objects on node 3", moved);
    CHECK(bus_send(1u, &gs) == 0u, "node 1 refused by the filter");
    CHECK(bus_send(3u, &gs) != 0u, "node 3 accepted");
    const uint32_t tx3 = f28_dcan.tx_count;
    servo_poll();
    CHECK(sent_since(tx3, can_codec_id(3u, CAN_CMD_HEARTBEAT), -1) == 1, "GET_STATUS to node 3 answered by node 3");
    CHECK(f28_dcan.violations == 0u, "%u message objects reconfigured while valid", (unsigned)f28_dcan.violations);

    printf("c2000 firmware on host registers: %d checks, %d failures\n", g_checks, g_fail);
    return g_fail == 0 ? 0 : 1;
}
