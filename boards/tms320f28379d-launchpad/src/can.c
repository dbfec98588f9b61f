/* SPDX-License-Identifier: MIT */
/*
 * hal_can.h on DCAN A, classic CAN 2.0A at the bus's BOARD_CAN_BITRATE_BPS (1 Mbit/s), the
 * bit timing computed from the CAN bit clock (PERx.SYSCLK = 200 MHz, CLKSRCCTL2.CANABCLKSEL = 00)
 * by boards/common's can_bit_timing_compute and packed into CAN_BTR here.
 * Message object 1 transmits; a software queue keeps the order of queued frames (the DCAN sends
 * the lowest-numbered pending object first, so more than one TX object could reorder replies).
 * Objects 2..17 form the receive FIFO (EOB on 17), all with the same acceptance filter:
 * ID & mask == match & mask, standard data frames only (MXTD = MDIR = 1).
 * IF1 writes message objects, IF2 reads them; both only from the background context.
 * Payload bytes are one per uint16_t (0..255), packed into IFxDATA/IFxDATB with shifts.
 *
 * A new filter never costs a received frame (issue 16, defect 7): hal_can_set_filter first
 * reads every object holding a frame into the software queue, then reprograms the objects
 * lowest first, each invalidated (MsgVal = 0) before its mask changes as SPRUHM8 requires while
 * the controller runs. An object whose frame does not fit the queue keeps it, and its old
 * filter, until can_rx_drain has read it; it is reprogrammed right after.
 */
#include "hal/hal_can.h"

#include "board_common/can_bit_timing.h"
#include "board_common/frame_queue.h"
#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"

#define CAN_REG(ofs) F28_REG32(CANA_BASE + (ofs))
#define CAN_TX_OBJ 1u
#define CAN_RX_FIRST 2u
#define CAN_RX_LAST 17u
#define CAN_BUSY_SPINS INT32_C(10000)
#define CAN_ABO_CYCLES UINT32_C(200000) /* auto bus-on 1 ms after bus-off */

/* SPRUHM8 DCAN bit timing: prescaler BRPE:BRP 1..1024, TSEG1 2..16 tq, TSEG2 1..8 tq (2 here:
 * the information processing time the manual allows for, 0..2 tq), SJW 1..4 tq. */
static const can_bit_timing_limits_t k_dcan_limits = {1024u, 2u, 16u, 2u, 8u, 4u};

static frame_queue_t g_tx;
static frame_queue_t g_rx;
static uint32_t g_rx_match; /* the filter the receive objects are (being) given */
static uint32_t g_rx_mask;
static uint32_t g_rx_stale; /* bit obj - 1: still on the previous filter, holding a frame */

static bool can_wait(uint16_t cmd_ofs)
{
    for (int32_t i = 0; i < CAN_BUSY_SPINS; ++i) {
        if ((CAN_REG(cmd_ofs) & CAN_IFCMD_BUSY) == 0u) {
            return true;
        }
    }
    return false;
}

static uint32_t can_pack(const uint16_t *d)
{
    return ((uint32_t)d[0] & 0xFFu) | (((uint32_t)d[1] & 0xFFu) << 8) |
           (((uint32_t)d[2] & 0xFFu) << 16) | (((uint32_t)d[3] & 0xFFu) << 24);
}

static void can_unpack(uint32_t w, uint16_t *d)
{
    for (uint16_t i = 0u; i < 4u; ++i) {
        d[i] = (uint16_t)((w >> (8u * i)) & 0xFFu);
    }
}

/* CAN_BTR from a timing (SPRUHM8 CAN_BTR: BRP 5:0, SJW 7:6, TSEG1 11:8, TSEG2 14:12, BRPE 19:16;
 * each field the functional value - 1, BRPE:BRP the prescaler - 1). */
static uint32_t can_btr(const can_bit_timing_t *t)
{
    const uint32_t brp = (uint32_t)t->brp - 1u;
    return (brp & UINT32_C(0x3F)) | (((uint32_t)t->sjw_tq - 1u) << 6) | (((uint32_t)t->tseg1_tq - 1u) << 8) |
           (((uint32_t)t->tseg2_tq - 1u) << 12) | (((brp >> 6) & UINT32_C(0xF)) << 16);
}

/* Program receive object obj with the filter (IF1): first MsgVal = 0 alone (an ARB transfer),
 * then mask, arbitration and control (NewDat = 0). SPRUHM8 / Bosch D_CAN: Msk, UMask, EoB and
 * Dir may change only while MsgVal = 0 (or in Init). */
static void can_rx_object(uint16_t obj, uint32_t match, uint32_t mask)
{
    (void)can_wait(CAN_IF1CMD_OFS);
    CAN_REG(CAN_IF1ARB_OFS) = 0u;
    CAN_REG(CAN_IF1CMD_OFS) = CAN_IFCMD_DIR | CAN_IFCMD_ARB | obj;
    (void)can_wait(CAN_IF1CMD_OFS);
    CAN_REG(CAN_IF1MSK_OFS) = CAN_IFMSK_MXTD | CAN_IFMSK_MDIR | ((mask & UINT32_C(0x7FF)) << CAN_IFARB_STD_SHIFT);
    CAN_REG(CAN_IF1ARB_OFS) = CAN_IFARB_MSGVAL | ((match & UINT32_C(0x7FF)) << CAN_IFARB_STD_SHIFT);
    CAN_REG(CAN_IF1MCTL_OFS) = (uint32_t)(CAN_IFMCTL_UMASK | 8u | ((obj == CAN_RX_LAST) ? CAN_IFMCTL_EOB : 0u));
    CAN_REG(CAN_IF1CMD_OFS) = CAN_IFCMD_DIR | CAN_IFCMD_MASK | CAN_IFCMD_ARB | CAN_IFCMD_CONTROL | obj;
    (void)can_wait(CAN_IF1CMD_OFS);
}

static bool can_tx_free(void)
{
    return (CAN_REG(CAN_TXRQ_21_OFS) & (UINT32_C(1) << (CAN_TX_OBJ - 1u))) == 0u;
}

static bool can_tx_load(const hal_can_frame_t *f)
{
    const uint16_t dlc = (f->dlc > 8u) ? 8u : f->dlc;
    if (!can_wait(CAN_IF1CMD_OFS)) {
        return false;
    }
    CAN_REG(CAN_IF1ARB_OFS) = CAN_IFARB_MSGVAL | CAN_IFARB_DIR | ((f->id & UINT32_C(0x7FF)) << CAN_IFARB_STD_SHIFT);
    CAN_REG(CAN_IF1MCTL_OFS) = (uint32_t)(CAN_IFMCTL_EOB | CAN_IFMCTL_TXRQST | dlc);
    CAN_REG(CAN_IF1DATA_OFS) = can_pack(&f->data[0]);
    CAN_REG(CAN_IF1DATB_OFS) = can_pack(&f->data[4]);
    CAN_REG(CAN_IF1CMD_OFS) = CAN_IFCMD_DIR | CAN_IFCMD_ARB | CAN_IFCMD_CONTROL | CAN_IFCMD_DATA_A |
                              CAN_IFCMD_DATA_B | CAN_IFCMD_TXRQST | CAN_TX_OBJ;
    return can_wait(CAN_IF1CMD_OFS);
}

/* Move queued frames to the TX object as it frees up; background context. */
static void can_tx_pump(void)
{
    hal_can_frame_t f;
    while (frame_queue_count(&g_tx) > 0u && can_tx_free()) {
        (void)frame_queue_pop(&g_tx, &f);
        if (!can_tx_load(&f)) {
            return;
        }
    }
}

/* Read every receive object holding new data, lowest first (the FIFO's order), into g_rx, as
 * far as g_rx has room; an object left on a previous filter is reprogrammed once read. */
static void can_rx_drain(void)
{
    const uint32_t nd = CAN_REG(CAN_NDAT_21_OFS);
    for (uint16_t obj = CAN_RX_FIRST; obj <= CAN_RX_LAST; ++obj) {
        const uint32_t bit = UINT32_C(1) << (obj - 1u);
        if ((nd & bit) == 0u || frame_queue_full(&g_rx)) {
            continue;
        }
        if (!can_wait(CAN_IF2CMD_OFS)) {
            return;
        }
        /* DIR = 0 (read); TXRQST on a read clears NewDat */
        CAN_REG(CAN_IF2CMD_OFS) = CAN_IFCMD_ARB | CAN_IFCMD_CONTROL | CAN_IFCMD_DATA_A | CAN_IFCMD_DATA_B |
                                  CAN_IFCMD_TXRQST | CAN_IFCMD_CLRINTPND | obj;
        if (!can_wait(CAN_IF2CMD_OFS)) {
            return;
        }
        hal_can_frame_t f;
        f.id = (CAN_REG(CAN_IF2ARB_OFS) >> CAN_IFARB_STD_SHIFT) & UINT32_C(0x7FF);
        const uint16_t dlc = (uint16_t)(CAN_REG(CAN_IF2MCTL_OFS) & CAN_IFMCTL_DLC_MASK);
        f.dlc = (dlc > 8u) ? 8u : dlc;
        can_unpack(CAN_REG(CAN_IF2DATA_OFS), &f.data[0]);
        can_unpack(CAN_REG(CAN_IF2DATB_OFS), &f.data[4]);
        (void)frame_queue_push(&g_rx, &f);
        if ((g_rx_stale & bit) != 0u) {
            can_rx_object(obj, g_rx_match, g_rx_mask);
            g_rx_stale &= ~bit;
        }
    }
}

void board_can_init(void)
{
    F28_EALLOW;
    F28_REG32(CPUSYS_BASE + CPUSYS_PCLKCR10_OFS) |= UINT32_C(0x00000001); /* CAN_A */
    /* CANABCLKSEL (CLKSRCCTL2 3:2) = 00: the bit clock is PERx.SYSCLK, the clock the timing below
     * is computed for (the reset value; a boot loader may have chosen the crystal) */
    F28_REG32(CLKCFG_BASE + CLKCFG_CLKSRCCTL2_OFS) &= ~CLKCFG_CLKSRCCTL2_CANABCLKSEL_MASK;
    F28_EDIS;
    board_gpio_mux(F28_PIN_CANRXA, 1u);
    board_gpio_qual_async(F28_PIN_CANRXA);
    board_gpio_mux(F28_PIN_CANTXA, 1u);
    CAN_REG(CAN_CTL_OFS) = CAN_CTL_INIT | CAN_CTL_PMD_OFF;
    CAN_REG(CAN_CTL_OFS) = CAN_CTL_INIT | CAN_CTL_CCE | CAN_CTL_PMD_OFF | CAN_CTL_SWR;
    for (int32_t i = 0; i < CAN_BUSY_SPINS && (CAN_REG(CAN_CTL_OFS) & CAN_CTL_SWR) != 0u; ++i) {
    }
    CAN_REG(CAN_RAM_INIT_OFS) = CAN_RAM_INIT_KEY | CAN_RAM_INIT_START;
    for (int32_t i = 0; i < CAN_BUSY_SPINS && (CAN_REG(CAN_RAM_INIT_OFS) & CAN_RAM_INIT_DONE) == 0u; ++i) {
    }
    CAN_REG(CAN_CTL_OFS) = CAN_CTL_INIT | CAN_CTL_CCE | CAN_CTL_PMD_OFF | CAN_CTL_ABO;
    frame_queue_reset(&g_tx);
    frame_queue_reset(&g_rx);
    g_rx_match = 0u;
    g_rx_mask = 0u;
    g_rx_stale = 0u;
    can_bit_timing_t t;
    if (!can_bit_timing_compute((uint32_t)F28_CAN_CLOCK_HZ, BOARD_CAN_BITRATE_BPS, &k_dcan_limits, &t)) {
        return; /* no exact timing for this clock: stay in Init, off the bus, rather than at a wrong rate */
    }
    CAN_REG(CAN_BTR_OFS) = can_btr(&t);
    CAN_REG(CAN_ABOTR_OFS) = CAN_ABO_CYCLES;
    for (uint16_t obj = CAN_RX_FIRST; obj <= CAN_RX_LAST; ++obj) {
        can_rx_object(obj, 0u, 0u); /* accept all until servo_init sets the node's filter */
    }
    CAN_REG(CAN_CTL_OFS) = CAN_CTL_PMD_OFF | CAN_CTL_ABO; /* INIT = CCE = 0: join the bus */
}

bool hal_can_send(const hal_can_frame_t *frame)
{
    can_tx_pump();
    if (frame_queue_count(&g_tx) == 0u && can_tx_free()) {
        return can_tx_load(frame);
    }
    return frame_queue_push(&g_tx, frame);
}

bool hal_can_receive(hal_can_frame_t *frame)
{
    can_tx_pump();
    if (frame_queue_count(&g_rx) == 0u) {
        can_rx_drain();
    }
    return frame_queue_pop(&g_rx, frame);
}

/* Lowest object first, each one's NewDat looked at just before it is invalidated: a frame that
 * arrives meanwhile and passes the new filter is stored in the lowest free valid object, one
 * already reprogrammed; one that came since the drain keeps its object until read. What is left
 * is a frame completing in the instant between that look and the invalidation. */
void hal_can_set_filter(uint32_t match, uint32_t mask)
{
    g_rx_match = match;
    g_rx_mask = mask;
    can_rx_drain(); /* the frames already received, into g_rx (reprograms objects left stale before) */
    for (uint16_t obj = CAN_RX_FIRST; obj <= CAN_RX_LAST; ++obj) {
        const uint32_t bit = UINT32_C(1) << (obj - 1u);
        if ((CAN_REG(CAN_NDAT_21_OFS) & bit) != 0u) {
            g_rx_stale |= bit; /* g_rx full, or just arrived: the frame stays until can_rx_drain reads it */
        } else {
            can_rx_object(obj, match, mask);
            g_rx_stale &= ~bit;
        }
    }
}

bool hal_can_bus_off(void)
{
    can_tx_pump();
    return (CAN_REG(CAN_ES_OFS) & CAN_ES_BOFF) != 0u;
}
