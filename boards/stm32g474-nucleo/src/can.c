/* SPDX-License-Identifier: MIT */
/*
 * hal_can.h on FDCAN1 in classic CAN 2.0 mode (CCCR.FDOE = 0) at the bus's BOARD_CAN_BITRATE_BPS
 * (1 Mbit/s) from the kernel clock PCLK1 = 170 MHz (RCC_CCIPR.FDCANSEL = 10, FDCAN_CKDIV.PDIV
 * = 0000 at reset: /1), the bit timing computed by boards/common's can_bit_timing_compute and
 * packed into FDCAN_NBTP here. The message RAM layout is fixed on the STM32G4 (RM0440 44.3.3):
 * one standard ID filter element (RXGFC.LSS = 1) holds the acceptance filter as a classic
 * filter (SFT = 10: ID & SFID2 == SFID1 & SFID2) storing into Rx FIFO 0; everything else,
 * extended and remote frames included, is rejected (RXGFC.ANFS = ANFE = 10, RRFS = RRFE = 1).
 * Transmit through the 3-element Tx FIFO (TXBC.TFQM = 0: sent in the order queued) behind a
 * 16-frame software queue; receive from the 3-element Rx FIFO 0 into a 16-frame queue, both
 * pumped by every hal_can_* call (background context). Bus-off: the controller sets CCCR.INIT;
 * clearing it starts the recovery (129 occurrences of 11 recessive bits, RM0440 44.3.2).
 * Message RAM is accessed as 32-bit words only; payload bytes are little-endian in the words.
 */
#include "hal/hal_can.h"

#include "board_common/can_bit_timing.h"
#include "board_common/frame_queue.h"
#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

#define CAN_REG(ofs) G4_REG(FDCAN1_BASE + (ofs))
#define CAN_RAM(ofs) G4_REG(SRAMCAN_BASE + (ofs))
#define CAN_SPINS INT32_C(100000)
#define CAN_AF 9u

/* RM0440 FDCAN_NBTP: NBRP 1..512, NTSEG1 2..256 tq, NTSEG2 1..128 tq (the information
 * processing time is 0), NSJW 1..128 tq. */
static const can_bit_timing_limits_t k_fdcan_limits = {512u, 2u, 256u, 1u, 128u, 128u};


static frame_queue_t g_tx;
static frame_queue_t g_rx;

static uint32_t can_pack(const uint16_t *d)
{
    return ((uint32_t)d[0] & 0xFFu) | (((uint32_t)d[1] & 0xFFu) << 8) |
           (((uint32_t)d[2] & 0xFFu) << 16) | (((uint32_t)d[3] & 0xFFu) << 24);
}

static void can_unpack(uint32_t w, uint16_t *d)
{
    for (uint32_t i = 0u; i < 4u; ++i) {
        d[i] = (uint16_t)((w >> (8u * i)) & 0xFFu);
    }
}

/* FDCAN_NBTP from a timing (RM0440: NSJW 31:25, NBRP 24:16, NTSEG1 15:8, NTSEG2 6:0; each field
 * the functional value - 1). */
static uint32_t can_nbtp(const can_bit_timing_t *t)
{
    return (((uint32_t)t->sjw_tq - 1u) << 25) | (((uint32_t)t->brp - 1u) << 16) | (((uint32_t)t->tseg1_tq - 1u) << 8) |
           ((uint32_t)t->tseg2_tq - 1u);
}

static uint32_t can_filter_element(uint32_t match, uint32_t mask)
{
    return SFE_SFT_CLASSIC | SFE_SFEC_FIFO0 | ((match & UINT32_C(0x7FF)) << SFE_SFID1_SHIFT) |
           (mask & UINT32_C(0x7FF));
}

/* Bus-off leaves CCCR.INIT set; clear it to start the recovery sequence. */
static void can_recover(void)
{
    if ((CAN_REG(FDCAN_PSR_OFS) & FDCAN_PSR_BO) != 0u && (CAN_REG(FDCAN_CCCR_OFS) & FDCAN_CCCR_INIT) != 0u) {
        CAN_REG(FDCAN_CCCR_OFS) &= ~FDCAN_CCCR_INIT;
    }
}

static bool can_tx_load(const hal_can_frame_t *f)
{
    const uint32_t fqs = CAN_REG(FDCAN_TXFQS_OFS);
    if ((fqs & FDCAN_TXFQS_TFQF) != 0u) {
        return false;
    }
    const uint32_t pi = (fqs >> FDCAN_TXFQS_TFQPI_SHIFT) & 0x3u;
    const uint32_t e = SRAMCAN_TBSA_OFS + pi * SRAMCAN_ELEMENT_BYTES;
    const uint32_t dlc = (f->dlc > 8u) ? 8u : (uint32_t)f->dlc;
    CAN_RAM(e) = (f->id & UINT32_C(0x7FF)) << CANE_STDID_SHIFT; /* XTD = RTR = ESI = 0 */
    CAN_RAM(e + 4u) = dlc << CANE_DLC_SHIFT;                    /* FDF = BRS = EFC = 0 */
    CAN_RAM(e + 8u) = can_pack(&f->data[0]);
    CAN_RAM(e + 12u) = can_pack(&f->data[4]);
    CAN_REG(FDCAN_TXBAR_OFS) = UINT32_C(1) << pi;
    return true;
}

static void can_tx_pump(void)
{
    hal_can_frame_t f;
    while (frame_queue_count(&g_tx) > 0u && (CAN_REG(FDCAN_TXFQS_OFS) & FDCAN_TXFQS_TFQF) == 0u) {
        (void)frame_queue_pop(&g_tx, &f);
        (void)can_tx_load(&f);
    }
}

static void can_rx_drain(void)
{
    while ((CAN_REG(FDCAN_RXF0S_OFS) & FDCAN_RXF0S_F0FL_MASK) != 0u && !frame_queue_full(&g_rx)) {
        const uint32_t gi = (CAN_REG(FDCAN_RXF0S_OFS) >> FDCAN_RXF0S_F0GI_SHIFT) & 0x3u;
        const uint32_t e = SRAMCAN_RF0SA_OFS + gi * SRAMCAN_ELEMENT_BYTES;
        const uint32_t r0 = CAN_RAM(e);
        const uint32_t r1 = CAN_RAM(e + 4u);
        if ((r0 & (CANE_XTD | CANE_RTR)) == 0u && (r1 & CANE_FDF) == 0u) {
            hal_can_frame_t f;
            f.id = (r0 >> CANE_STDID_SHIFT) & UINT32_C(0x7FF);
            const uint32_t dlc = (r1 >> CANE_DLC_SHIFT) & 0xFu;
            f.dlc = (uint16_t)((dlc > 8u) ? 8u : dlc);
            can_unpack(CAN_RAM(e + 8u), &f.data[0]);
            can_unpack(CAN_RAM(e + 12u), &f.data[4]);
            (void)frame_queue_push(&g_rx, &f);
        }
        CAN_REG(FDCAN_RXF0A_OFS) = gi;
    }
}

static void can_pump(void)
{
    can_recover();
    can_tx_pump();
    can_rx_drain();
}

void board_can_init(void)
{
    G4_REG(RCC_BASE + RCC_CCIPR_OFS) =
        (G4_REG(RCC_BASE + RCC_CCIPR_OFS) & ~RCC_CCIPR_FDCANSEL_MASK) | RCC_CCIPR_FDCANSEL_PCLK1;
    G4_REG(RCC_BASE + RCC_APB1ENR1_OFS) |= RCC_APB1ENR1_FDCANEN;
    (void)G4_REG(RCC_BASE + RCC_APB1ENR1_OFS);
    board_gpio_config(GPIOA_BASE, G4_PIN_CAN_RX, 2u, CAN_AF);
    board_gpio_config(GPIOA_BASE, G4_PIN_CAN_TX, 2u, CAN_AF);

    /* RM0440 44.3.2: INIT = 1 (wait for it to read back), then CCE = 1 opens the protected
     * registers; INIT = 0 later clears CCE and joins the bus after 11 recessive bits. */
    CAN_REG(FDCAN_CCCR_OFS) |= FDCAN_CCCR_INIT;
    for (int32_t i = 0; i < CAN_SPINS && (CAN_REG(FDCAN_CCCR_OFS) & FDCAN_CCCR_INIT) == 0u; ++i) {
    }
    CAN_REG(FDCAN_CCCR_OFS) |= FDCAN_CCCR_CCE;
    CAN_REG(FDCAN_CCCR_OFS) &= ~(FDCAN_CCCR_FDOE | FDCAN_CCCR_BRSE | FDCAN_CCCR_DAR);
    for (uint32_t w = 0u; w < SRAMCAN_SIZE; w += 4u) {
        CAN_RAM(w) = 0u;
    }
    frame_queue_reset(&g_tx);
    frame_queue_reset(&g_rx);
    can_bit_timing_t t;
    if (!can_bit_timing_compute((uint32_t)G4_CAN_CLOCK_HZ, BOARD_CAN_BITRATE_BPS, &k_fdcan_limits, &t)) {
        return; /* no exact timing for this clock: stay in INIT, off the bus, rather than at a wrong rate */
    }
    CAN_REG(FDCAN_CKDIV_OFS) = 0u; /* PDIV = 0000: kernel clock /1, the clock the timing is for */
    CAN_REG(FDCAN_NBTP_OFS) = can_nbtp(&t);
    CAN_RAM(SRAMCAN_FLSSA_OFS) = can_filter_element(0u, 0u); /* accept all until servo_init sets the filter */
    CAN_REG(FDCAN_RXGFC_OFS) = (UINT32_C(1) << FDCAN_RXGFC_LSS_SHIFT) | FDCAN_RXGFC_ANFS_REJECT |
                               FDCAN_RXGFC_ANFE_REJECT | FDCAN_RXGFC_RRFS | FDCAN_RXGFC_RRFE;
    CAN_REG(FDCAN_TXBC_OFS) = 0u; /* TFQM = 0: Tx FIFO */
    CAN_REG(FDCAN_IE_OFS) = 0u;   /* polled */
    CAN_REG(FDCAN_IR_OFS) = UINT32_C(0xFFFFFFFF);
    CAN_REG(FDCAN_CCCR_OFS) &= ~FDCAN_CCCR_INIT;
}

bool hal_can_send(const hal_can_frame_t *frame)
{
    can_pump();
    if (frame_queue_count(&g_tx) == 0u && can_tx_load(frame)) {
        return true;
    }
    return frame_queue_push(&g_tx, frame);
}

bool hal_can_receive(hal_can_frame_t *frame)
{
    can_pump();
    return frame_queue_pop(&g_rx, frame);
}

void hal_can_set_filter(uint32_t match, uint32_t mask)
{
    /* RM0440 44.3.12: a filter element may be changed while the FDCAN runs (one element,
     * one word: the update is atomic). */
    CAN_RAM(SRAMCAN_FLSSA_OFS) = can_filter_element(match, mask);
}

bool hal_can_bus_off(void)
{
    const bool off = (CAN_REG(FDCAN_PSR_OFS) & FDCAN_PSR_BO) != 0u;
    can_pump();
    return off;
}
