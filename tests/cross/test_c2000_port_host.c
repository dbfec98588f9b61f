/* SPDX-License-Identifier: MIT */
/*
 * The TMS320F28379D port's logic on the host: its sources compiled with F28_HOST_REGS, so every
 * register access lands in f28_host_mem (the address space as an array of 16-bit words). Apart
 * from DCAN A's message objects (f28_host_regs.h: interface transfers, NewDat, the message
 * handler storing a received frame) no peripheral behaviour is emulated (no write-1-to-clear, no
 * busy bits); the test sets inputs in that memory and checks what the port writes: the values of
 * SPRUHM8's fields (clock, flash wait states, watchdog, PIE vector, eQEP, DAC, GPIO mux, DCAN bit
 * timing, objects and frames), the timer period, the overrun flag, the encoder count and error,
 * the DAC codes, the CAN packing of one octet per uint16_t, the receive objects across a filter
 * change (issue 16, defect 7), and the NVM (the firmware's parameter block saved and loaded on it).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_nvm.h"
#include "hal/hal_timer.h"
#include "servo/app/nvm_block.h"
#include "servo/app/params.h"

#include "f28_host_regs.h"

static int g_fail, g_checks;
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

/* servo_isr stand-in: what the "hardware" does while the control interrupt runs. */
static int g_isr_calls;
static int g_new_period_during_isr;
void servo_isr(void);
void servo_isr(void)
{
    ++g_isr_calls;
    uint16_t tcr = F28_REG16(CPUTIMER0_BASE + CPUTIMER_TCR_OFS);
    tcr = (uint16_t)(g_new_period_during_isr ? (tcr | CPUTIMER_TCR_TIF) : (tcr & ~CPUTIMER_TCR_TIF));
    F28_REG16(CPUTIMER0_BASE + CPUTIMER_TCR_OFS) = tcr; /* W1C done / timer expired again */
}

static uint32_t r32(uint32_t a) { return F28_REG32(a); }
static uint16_t r16(uint32_t a) { return F28_REG16(a); }

static void check_init(void)
{
    for (uint32_t i = 0; i < 256u; ++i) { /* erased NVM sectors */
        f28_host_mem[0xBC000u + i] = 0xFFFFu;
        f28_host_mem[0xBE000u + i] = 0xFFFFu;
    }
    F28_REG32(CLKCFG_BASE + CLKCFG_CLKSRCCTL2_OFS) = 0x00000007u; /* as a boot loader may leave it: CAN on XTAL */
    hal_board_init();
    CHECK((r32(CLKCFG_BASE + CLKCFG_CLKSRCCTL2_OFS) & 0xFu) == 0x3u, "CANABCLKSEL = 00 (PERx.SYSCLK), the rest kept");
    CHECK(((r32(FLASH0CTRL_BASE + FLASH_FRDCNTL_OFS) >> 8) & 0xFu) == 3u, "flash RWAIT = 3 at 200 MHz");
    CHECK(r32(FLASH0CTRL_BASE + FLASH_FRD_INTF_CTRL_OFS) == 3u, "prefetch + data cache on");
    CHECK((r32(CLKCFG_BASE + CLKCFG_CLKSRCCTL1_OFS) & 0x13u) == 0x01u, "OSCCLK = crystal, crystal on");
    CHECK((r32(CLKCFG_BASE + CLKCFG_SYSPLLMULT_OFS) & 0x37Fu) == 40u, "IMULT 40, FMULT 0");
    CHECK((r32(CLKCFG_BASE + CLKCFG_SYSCLKDIVSEL_OFS) & 0x3Fu) == 1u, "PLLSYSCLKDIV = /2");
    CHECK((r32(CLKCFG_BASE + CLKCFG_SYSPLLCTL1_OFS) & 3u) == 3u, "PLL on and selected");
    CHECK(r16(WD_BASE + WD_WDCR_OFS) == 0x002Fu, "WDCR = WDCHK | /64, enabled (0x%04X)", r16(WD_BASE + WD_WDCR_OFS));
    CHECK(r16(PIECTRL_BASE + PIE_PIECTRL_OFS) == 1u, "PIE enabled");
    CHECK(r32(PIEVECTTABLE_BASE + PIEVECT_TIMER0_OFS) == (uint32_t)(uintptr_t)&board_timer0_isr, "TIMER0 vector");
    CHECK(r32(PIEVECTTABLE_BASE + 0x4Au) != 0u && r32(PIEVECTTABLE_BASE + 0x4Au) != r32(PIEVECTTABLE_BASE + 0x4Cu),
          "other vectors to the trap");
    CHECK((r32(CPUSYS_BASE + CPUSYS_PCLKCR0_OFS) & 0x18u) == 0x18u, "CPUTIMER0/1 clocks");
    CHECK((r32(CPUSYS_BASE + CPUSYS_PCLKCR4_OFS) & 1u) == 1u, "EQEP1 clock");
    CHECK((r32(CPUSYS_BASE + CPUSYS_PCLKCR10_OFS) & 1u) == 1u, "CAN_A clock");
    CHECK((r32(CPUSYS_BASE + CPUSYS_PCLKCR16_OFS) & 0x10000u) != 0u, "DAC_A clock");
    CHECK(r16(CPUTIMER1_BASE + CPUTIMER_TPR_OFS) == 199u, "time base 1 MHz");
    /* pins: GPIO20/21 mux 1 (GPAMUX2 bits 8..11), GPIO30/31 mux 1 (bits 28..31), GPIO99 5 */
    CHECK(((r32(GPIOCTRL_BASE + GPIO_GPAMUX2_OFS) >> 8) & 0xFu) == 0x5u, "EQEP1A/B mux");
    CHECK(((r32(GPIOCTRL_BASE + GPIO_GPAMUX2_OFS) >> 28) & 0xFu) == 0x5u, "CANRXA/TXA mux");
    CHECK(((r32(GPIOCTRL_BASE + GPIO_GPDMUX1_OFS) >> 6) & 3u) == 1u &&
              ((r32(GPIOCTRL_BASE + GPIO_GPDGMUX1_OFS) >> 6) & 3u) == 1u, "EQEP1I mux 5 on GPIO99");
    CHECK((r32(GPIOCTRL_BASE + GPIO_GPADIR_OFS) & 0xC000u) == 0x4000u, "GPIO14 out, GPIO15 in");
    CHECK((r32(GPIODATA_BASE + GPIO_GPACLEAR_OFS) & 0x4000u) != 0u, "enable low at boot");
    CHECK(r32(EQEP1_BASE + EQEP_QPOSMAX_OFS) == 0xFFFFFFFFu, "QPOSMAX");
    CHECK(r16(EQEP1_BASE + EQEP_QEPCTL_OFS) == 0x9018u, "QEPCTL 0x%04X", r16(EQEP1_BASE + EQEP_QEPCTL_OFS));
    CHECK(r16(DACA_BASE + DAC_DACVALS_OFS) == 2048u && r16(DACA_BASE + DAC_DACOUTEN_OFS) == 1u, "DAC at 0 V, on");
    /* Issue 16, defect 6: 1 Mbit/s, the bus's rate on every board, from the 200 MHz CAN clock
     * (CLKSRCCTL2.CANABCLKSEL = 00 at reset: PERx.SYSCLK). Worked out by hand from SPRUHM8's
     * CAN_BTR layout (BRP 5:0, SJW 7:6, TSEG1 11:8, TSEG2 14:12, BRPE 19:16; each field holds
     * the functional value - 1, BRPE:BRP the prescaler - 1): 200 MHz / 1 Mbit/s = 200 = prescaler
     * 10 x 20 tq; 20 tq = Sync 1 + TSEG1 15 + TSEG2 4, sample point 16/20 = 80 %; SJW 4 (= TSEG2,
     * the field's maximum). BRP 9 = 0x09 | SJW 3 << 6 = 0xC0 | TSEG1 14 << 8 = 0xE00 |
     * TSEG2 3 << 12 = 0x3000 | BRPE 0 = 0x3EC9. */
    const uint32_t btr = r32(CANA_BASE + CAN_BTR_OFS);
    CHECK(btr == 0x00003EC9u, "BTR 0x%X, want 0x3EC9 (1 Mbit/s at 200 MHz, 80 %% sample point)", (unsigned)btr);
    /* The same register read back with the manual's formula, bit rate = CAN clock /
     * ((BRPE:BRP + 1) x (TSEG1 + TSEG2 + 3)): 1 Mbit/s exactly. */
    const uint32_t btr_brp = ((btr & 0x3Fu) | (((btr >> 16) & 0xFu) << 6)) + 1u;
    const uint32_t btr_tq = ((btr >> 8) & 0xFu) + ((btr >> 12) & 0x7u) + 3u;
    CHECK(200000000u % (btr_brp * btr_tq) == 0u && 200000000u / (btr_brp * btr_tq) == 1000000u,
          "BTR decodes to %u / (%u x %u): not 1 Mbit/s", 200000000u, (unsigned)btr_brp, (unsigned)btr_tq);
    CHECK(r32(CANA_BASE + CAN_CTL_OFS) == (CAN_CTL_PMD_OFF | CAN_CTL_ABO), "CAN out of init, auto bus-on");
    CHECK(hal_nvm_size_words() >= NVM_BLOCK_BANK1_OFFSET + 4 + 2 * params_count() + 2, "NVM holds two banks");
}

static void check_timer(void)
{
    hal_timer_start(1000);
    CHECK(r32(CPUTIMER0_BASE + CPUTIMER_PRD_OFS) == 199999u, "PRD for 1 kHz");
    CHECK(r16(CPUTIMER0_BASE + CPUTIMER_TCR_OFS) == (CPUTIMER_TCR_TIE | CPUTIMER_TCR_FREE), "running, TIE");
    CHECK((r16(PIECTRL_BASE + PIE_PIEIER1_OFS) & PIE_INTX7) != 0u && (f28_shim_ier & 1u) != 0u, "INT1.7 enabled");
    CHECK(hal_timer_nominal_rate_hz() == 100, "nominal rate: the paper's 10 ms");
    const uint32_t t0 = board_timer_ticks();
    g_new_period_during_isr = 0;
    board_timer0_isr();
    CHECK(board_timer_ticks() == t0 + 1u && g_isr_calls == 1, "ISR calls servo_isr once");
    CHECK(r16(PIECTRL_BASE + PIE_PIEACK_OFS) == PIE_GROUP1, "PIE group 1 acknowledged");
    CHECK(!hal_timer_take_overrun(), "no overrun");
    g_new_period_during_isr = 1;
    board_timer0_isr();
    CHECK(hal_timer_take_overrun() && !hal_timer_take_overrun(), "overrun seen once");
    hal_timer_start(10000);
    CHECK(r32(CPUTIMER0_BASE + CPUTIMER_PRD_OFS) == 19999u, "PRD for 10 kHz");
    hal_timer_start(0);
    CHECK(r32(CPUTIMER0_BASE + CPUTIMER_PRD_OFS) == 199999999u, "rate clamped to 1 Hz");
    f28_host_mem[PIECTRL_BASE + PIE_PIEIFR1_OFS] = PIE_INTX7;
    f28_shim_ifr = 1u;
    hal_timer_stop();
    CHECK((r16(CPUTIMER0_BASE + CPUTIMER_TCR_OFS) & CPUTIMER_TCR_TSS) != 0u && !board_timer_running(), "stopped");
    CHECK((r16(PIECTRL_BASE + PIE_PIEIER1_OFS) & PIE_INTX7) == 0u && (r16(PIECTRL_BASE + PIE_PIEIFR1_OFS) & PIE_INTX7) == 0u &&
              (f28_shim_ifr & 1u) == 0u, "pending request discarded");
}

static void check_encoder_drive(void)
{
    int32_t c = 0;
    F28_REG32(EQEP1_BASE + EQEP_QPOSCNT_OFS) = 0xFFFFFFFEu;
    F28_REG16(EQEP1_BASE + EQEP_QFLG_OFS) = 0u;
    CHECK(hal_encoder_read(&c) == HAL_ENCODER_OK && c == -2, "count -2 (%ld)", (long)c);
    F28_REG32(EQEP1_BASE + EQEP_QPOSCNT_OFS) = 0x7FFFFFFFu;
    CHECK(hal_encoder_read(&c) == HAL_ENCODER_OK && c == INT32_MAX, "count int32 max");
    F28_REG16(EQEP1_BASE + EQEP_QFLG_OFS) = EQEP_QFLG_PHE | EQEP_QFLG_IEL;
    F28_REG16(EQEP1_BASE + EQEP_QCLR_OFS) = 0u;
    CHECK(hal_encoder_read(&c) == HAL_ENCODER_ERROR && r16(EQEP1_BASE + EQEP_QCLR_OFS) == EQEP_QFLG_PHE,
          "phase error reported and cleared");
    F28_REG16(EQEP1_BASE + EQEP_QFLG_OFS) = EQEP_QFLG_PCE;
    CHECK(hal_encoder_read(&c) == HAL_ENCODER_ERROR, "position counter error reported");

    const float v[] = {0.0f, 10.0f, -10.0f, 5.0f, -5.0f, 1e9f, -1e9f, NAN, 0.0049f};
    const uint16_t code[] = {2048u, 4095u, 1u, 3072u, 1025u, 4095u, 1u, 2048u, 2049u}; /* round half up */
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; ++i) {
        hal_drive_set_command(v[i]);
        CHECK(r16(DACA_BASE + DAC_DACVALS_OFS) == code[i], "%g V -> code %u (want %u)", (double)v[i],
              r16(DACA_BASE + DAC_DACVALS_OFS), code[i]);
    }
    F28_REG32(GPIODATA_BASE + GPIO_GPASET_OFS) = 0u;
    hal_drive_enable(true);
    CHECK(r32(GPIODATA_BASE + GPIO_GPASET_OFS) == 0x4000u, "enable -> GPASET bit 14");
    F28_REG32(GPIODATA_BASE + GPIO_GPACLEAR_OFS) = 0u;
    hal_drive_enable(false);
    CHECK(r32(GPIODATA_BASE + GPIO_GPACLEAR_OFS) == 0x4000u, "disable -> GPACLEAR bit 14");
    F28_REG32(GPIODATA_BASE + GPIO_GPADAT_OFS) = 0x8000u;
    CHECK(!hal_drive_fault(), "GPIO15 high: no fault");
    F28_REG32(GPIODATA_BASE + GPIO_GPADAT_OFS) = 0x0000u;
    CHECK(hal_drive_fault(), "GPIO15 low: fault");
}

static void check_can(void)
{
    hal_can_frame_t f = {0x031u, 8u, {0x11u, 0x22u, 0x33u, 0x44u, 0x55u, 0x66u, 0x77u, 0x88u}};
    F28_REG32(CANA_BASE + CAN_TXRQ_21_OFS) = 0u;
    CHECK(hal_can_send(&f), "send");
    CHECK(r32(CANA_BASE + CAN_IF1ARB_OFS) == (CAN_IFARB_MSGVAL | CAN_IFARB_DIR | (0x031u << 18)), "TX ARB");
    CHECK(r32(CANA_BASE + CAN_IF1MCTL_OFS) == (CAN_IFMCTL_EOB | CAN_IFMCTL_TXRQST | 8u), "TX MCTL");
    CHECK(r32(CANA_BASE + CAN_IF1DATA_OFS) == 0x44332211u && r32(CANA_BASE + CAN_IF1DATB_OFS) == 0x88776655u,
          "octets packed low first");
    CHECK((r32(CANA_BASE + CAN_IF1CMD_OFS) & 0xFFu) == 1u && (r32(CANA_BASE + CAN_IF1CMD_OFS) & CAN_IFCMD_DIR) != 0u,
          "written to object 1");
    F28_REG32(CANA_BASE + CAN_TXRQ_21_OFS) = 1u; /* object 1 busy: queue */
    int queued = 0;
    for (uint32_t id = 0x100u; id < 0x120u; ++id) {
        f.id = id;
        queued += hal_can_send(&f) ? 1 : 0;
    }
    CHECK(queued == 16, "16 frames queued while busy (%d)", queued);
    CHECK(r32(CANA_BASE + CAN_IF1ARB_OFS) == (CAN_IFARB_MSGVAL | CAN_IFARB_DIR | (0x031u << 18)), "nothing sent while busy");
    F28_REG32(CANA_BASE + CAN_TXRQ_21_OFS) = 0u;
    F28_REG32(CANA_BASE + CAN_NDAT_21_OFS) = 0u;
    hal_can_frame_t r;
    (void)hal_can_receive(&r); /* pumps the queue: all 16 go out, in order, the last one last */
    CHECK(r32(CANA_BASE + CAN_IF1ARB_OFS) == (CAN_IFARB_MSGVAL | CAN_IFARB_DIR | (0x10Fu << 18)), "queue drained in order");

    /* two frames on the bus while the boot's accept-all filter is set: the FIFO's objects 2, 3 */
    const uint16_t want[8] = {0xAAu, 0xBBu, 0xCCu, 0xDDu, 0xEEu, 0xFFu, 0u, 0u};
    const uint16_t second[8] = {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u};
    CHECK(f28_dcan_receive(0x02Au, 6u, want) == 2u && f28_dcan_receive(0x7FFu, 8u, second) == 3u,
          "received into objects 2 and 3");
    CHECK(r32(CANA_BASE + CAN_NDAT_21_OFS) == ((1u << 1) | (1u << 2)), "NewDat of objects 2 and 3");
    CHECK(hal_can_receive(&r) && r.id == 0x02Au && r.dlc == 6u, "received id 0x%X dlc %u", (unsigned)r.id, r.dlc);
    CHECK(memcmp(r.data, want, sizeof want) == 0, "one octet per uint16_t, low first");
    CHECK((r32(CANA_BASE + CAN_IF2CMD_OFS) & 0xFFu) == 3u &&
              (r32(CANA_BASE + CAN_IF2CMD_OFS) & (CAN_IFCMD_DIR | CAN_IFCMD_TXRQST)) == CAN_IFCMD_TXRQST &&
              r32(CANA_BASE + CAN_NDAT_21_OFS) == 0u,
          "read objects 2 then 3, NewDat cleared");
    CHECK(hal_can_receive(&r) && r.id == 0x7FFu && memcmp(r.data, second, sizeof second) == 0,
          "second frame from the drain");
    CHECK(!hal_can_receive(&r), "then none");
    hal_can_set_filter(0x020u, 0x7E0u);
    CHECK(r32(CANA_BASE + CAN_IF1MSK_OFS) == (CAN_IFMSK_MXTD | CAN_IFMSK_MDIR | (0x7E0u << 18)), "mask");
    CHECK(r32(CANA_BASE + CAN_IF1ARB_OFS) == (CAN_IFARB_MSGVAL | (0x020u << 18)), "match");
    CHECK(r32(CANA_BASE + CAN_IF1MCTL_OFS) == (CAN_IFMCTL_UMASK | CAN_IFMCTL_EOB | 8u) &&
              (r32(CANA_BASE + CAN_IF1CMD_OFS) & 0xFFu) == 17u, "last FIFO object 17 with EOB");
    F28_REG32(CANA_BASE + CAN_ES_OFS) = CAN_ES_BOFF;
    CHECK(hal_can_bus_off(), "bus-off");
    F28_REG32(CANA_BASE + CAN_ES_OFS) = 0u;
    CHECK(!hal_can_bus_off(), "bus on");
}

/* Issue 16, defect 7: hal_can_set_filter keeps every frame the receive objects hold: the same
 * filter again, a new filter, and a new filter while the software queue is full (the objects
 * still holding a frame are reprogrammed once read). Each object is invalidated (MsgVal = 0)
 * before its mask changes, as the manual requires while the controller runs. */
static void check_can_filter_keeps_frames(void)
{
    hal_can_frame_t r;
    uint16_t d[8] = {0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    while (hal_can_receive(&r)) {
    }
    /* node 1's filter (match 0x020, mask 0x7E0, set by check_can): three frames pending */
    for (uint16_t i = 0u; i < 3u; ++i) {
        d[0] = i;
        const uint16_t obj = f28_dcan_receive(0x025u + i, 8u, d);
        CHECK(obj == 2u + i, "frame %u in object %u (%u)", (unsigned)i, 2u + i, (unsigned)obj);
    }
    hal_can_set_filter(0x020u, 0x7E0u); /* the same filter again */
    for (uint16_t i = 0u; i < 3u; ++i) {
        const bool got = hal_can_receive(&r);
        CHECK(got && r.id == 0x025u + i && r.data[0] == i, "frame %u pending across the same filter: %s id 0x%X",
              (unsigned)i, got ? "got" : "lost", got ? (unsigned)r.id : 0u);
    }
    CHECK(!hal_can_receive(&r), "then none");

    /* node 1 -> node 2 with three frames pending: delivered after the change, in order */
    for (uint16_t i = 0u; i < 3u; ++i) {
        d[0] = (uint16_t)(10u + i);
        (void)f28_dcan_receive(0x021u + i, 8u, d);
    }
    hal_can_set_filter(0x040u, 0x7E0u);
    for (uint16_t i = 0u; i < 3u; ++i) {
        const bool got = hal_can_receive(&r);
        CHECK(got && r.id == 0x021u + i && r.data[0] == 10u + i, "frame %u received before the change: %s",
              (unsigned)i, got ? "kept" : "lost");
    }
    CHECK(!hal_can_receive(&r), "then none");
    unsigned wrong = 0u;
    for (uint16_t obj = 2u; obj <= 17u; ++obj) {
        const f28_dcan_obj_t *o = &f28_dcan.obj[obj];
        wrong += (o->msk != (CAN_IFMSK_MXTD | CAN_IFMSK_MDIR | (0x7E0u << 18)) || f28_dcan_obj_id(obj) != 0x040u ||
                  (o->arb & CAN_IFARB_MSGVAL) == 0u || (o->mctl & 0x7FFFu) != (CAN_IFMCTL_UMASK | 8u | (obj == 17u ? CAN_IFMCTL_EOB : 0u)))
                     ? 1u
                     : 0u;
    }
    CHECK(wrong == 0u, "%u of the 16 receive objects not on node 2's filter", wrong);
    CHECK(f28_dcan_receive(0x041u, 8u, d) == 2u, "node 2 accepted");
    CHECK(f28_dcan_receive(0x021u, 8u, d) == 0u, "node 1 refused");
    CHECK(hal_can_receive(&r) && r.id == 0x041u && !hal_can_receive(&r), "node 2's frame received");

    /* node 2 -> node 3 with the software queue full: 16 frames fill every object, one is taken
     * (the other 15 wait in the queue), three more arrive (objects 2..4); the change drains one
     * (object 2), objects 3 and 4 keep theirs until the queue has room. */
    for (uint16_t i = 0u; i < 16u; ++i) {
        d[0] = (uint16_t)(100u + i);
        (void)f28_dcan_receive(0x042u, 8u, d);
    }
    CHECK(hal_can_receive(&r) && r.data[0] == 100u, "the first of 16");
    for (uint16_t i = 0u; i < 3u; ++i) {
        d[0] = (uint16_t)(116u + i);
        const uint16_t obj = f28_dcan_receive(0x043u, 8u, d);
        CHECK(obj == 2u + i, "late frame %u in object %u (%u)", (unsigned)i, 2u + i, (unsigned)obj);
    }
    hal_can_set_filter(0x060u, 0x7E0u);
    CHECK((f28_dcan.obj[3].mctl & CAN_IFMCTL_NEWDAT) != 0u && (f28_dcan.obj[4].mctl & CAN_IFMCTL_NEWDAT) != 0u &&
              f28_dcan_obj_id(3u) == 0x043u && f28_dcan_obj_id(4u) == 0x043u,
          "objects 3 and 4 keep their frames while the queue is full");
    CHECK(f28_dcan_obj_id(2u) == 0x060u && f28_dcan_obj_id(5u) == 0x060u && f28_dcan_obj_id(17u) == 0x060u,
          "the free objects on node 3's filter at once");
    uint16_t next = 101u;
    bool in_order = true;
    while (hal_can_receive(&r)) {
        in_order = in_order && r.data[0] == next;
        next = (uint16_t)(next + 1u);
    }
    CHECK(in_order && next == 119u, "every frame delivered once, in order (up to %u)", (unsigned)next);
    CHECK(f28_dcan_obj_id(3u) == 0x060u && f28_dcan_obj_id(4u) == 0x060u &&
              (f28_dcan.obj[3].arb & CAN_IFARB_MSGVAL) != 0u,
          "objects 3 and 4 on node 3's filter once read");
    CHECK(f28_dcan_receive(0x043u, 8u, d) == 0u && f28_dcan_receive(0x061u, 8u, d) == 2u, "node 2 refused, node 3 accepted");
    CHECK(hal_can_receive(&r) && r.id == 0x061u, "node 3's frame received");

    /* node 3 -> node 4, and a frame for node 4 completes while objects 2..4 are already
     * reprogrammed (after the 6th write transfer, two per object): it lands in object 2 and
     * stays there (object 5 onwards are reprogrammed around it) */
    f28_dcan.deliver_id = 0x084u;
    f28_dcan.deliver_dlc = 8u;
    memset(f28_dcan.deliver_data, 0, sizeof f28_dcan.deliver_data);
    f28_dcan.deliver_data[0] = 77u;
    f28_dcan.deliver_at_rx_write = f28_dcan.rx_writes + 6u;
    hal_can_set_filter(0x080u, 0x7E0u);
    f28_dcan.deliver_at_rx_write = 0u;
    CHECK(f28_dcan.delivered_obj == 2u, "the frame arriving during the change went to object %u", (unsigned)f28_dcan.delivered_obj);
    CHECK(hal_can_receive(&r) && r.id == 0x084u && r.data[0] == 77u && !hal_can_receive(&r),
          "the frame that arrived during the change is received");
    CHECK(f28_dcan.violations == 0u, "%u message objects reconfigured while valid (MsgVal = 1, Init = 0)",
          (unsigned)f28_dcan.violations);
}

static void check_nvm(void)
{
    uint16_t w[8] = {1, 2, 3, 4, 5, 6, 7, 8}, r[8];
    CHECK(hal_nvm_read(0, r, 8) && r[0] == 0xFFFFu && r[7] == 0xFFFFu, "erased at boot");
    CHECK(hal_nvm_write(124, w, 8) && hal_nvm_read(124, r, 8) && memcmp(w, r, sizeof w) == 0, "across both regions");
    CHECK(!hal_nvm_write(250, w, 8) && !hal_nvm_read(-1, r, 1) && !hal_nvm_read(0, r, -1), "out of range refused");
    uint16_t blank[8] = {0xFFFFu, 0xFFFFu, 0xFFFFu, 0xFFFFu, 0xFFFFu, 0xFFFFu, 0xFFFFu, 0xFFFFu};
    CHECK(hal_nvm_write(124, blank, 8), "erase back");
    servo_params_t p, q;
    params_defaults(&p);
    servo_err_t why = SERVO_OK;
    CHECK(nvm_block_load(&q, &why) == NVM_BLOCK_BLANK, "blank before the first save");
    CHECK(nvm_block_save(&p) == SERVO_OK && nvm_block_save(&p) == SERVO_OK, "two saves (both banks)");
    CHECK(nvm_block_load(&q, &why) == NVM_BLOCK_LOADED, "loads back");
}

int main(void)
{
    check_init();
    check_timer();
    check_encoder_drive();
    check_can();
    check_can_filter_keeps_frames();
    check_nvm();
    printf("c2000 port on host registers: %d checks, %d failures\n", g_checks, g_fail);
    return g_fail == 0 ? 0 : 1;
}
