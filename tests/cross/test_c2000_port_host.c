/* SPDX-License-Identifier: MIT */
/*
 * The TMS320F28379D port's logic on the host: its sources compiled with F28_HOST_REGS, so every
 * register access lands in f28_host_mem (the address space as an array of 16-bit words). No
 * peripheral behaviour is emulated (no write-1-to-clear, no busy bits); the test sets inputs in
 * that memory and checks what the port writes: the values of SPRUHM8's fields (clock, flash wait
 * states, watchdog, PIE vector, eQEP, DAC, GPIO mux, DCAN bit timing, objects and frames), the
 * timer period, the overrun flag, the encoder count and error, the DAC codes, the CAN packing of
 * one octet per uint16_t, and the NVM (the firmware's parameter block saved and loaded on it).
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

#define MEM_WORDS 0xC0000u
uint16_t f28_host_mem[MEM_WORDS] __attribute__((aligned(8)));
volatile uint16_t f28_shim_ier;
volatile uint16_t f28_shim_ifr;
uint16_t RamfuncsLoadStart[1]; /* RamfuncsLoadEnd = RamfuncsLoadStart (--defsym): nothing to copy */
uint16_t RamfuncsRunStart[1];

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
    hal_board_init();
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
    CHECK(r32(CANA_BASE + CAN_BTR_OFS) == 0x3ED3u, "BTR 0x%X (500 kbit/s at 200 MHz)", (unsigned)r32(CANA_BASE + CAN_BTR_OFS));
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

    F28_REG32(CANA_BASE + CAN_NDAT_21_OFS) = (1u << 1) | (1u << 3); /* objects 2 and 4 */
    F28_REG32(CANA_BASE + CAN_IF2ARB_OFS) = CAN_IFARB_MSGVAL | (0x02Au << 18);
    F28_REG32(CANA_BASE + CAN_IF2MCTL_OFS) = CAN_IFMCTL_NEWDAT | CAN_IFMCTL_UMASK | 6u;
    F28_REG32(CANA_BASE + CAN_IF2DATA_OFS) = 0xDDCCBBAAu;
    F28_REG32(CANA_BASE + CAN_IF2DATB_OFS) = 0x0000FFEEu;
    CHECK(hal_can_receive(&r) && r.id == 0x02Au && r.dlc == 6u, "received id 0x%X dlc %u", (unsigned)r.id, r.dlc);
    const uint16_t want[8] = {0xAAu, 0xBBu, 0xCCu, 0xDDu, 0xEEu, 0xFFu, 0u, 0u};
    CHECK(memcmp(r.data, want, sizeof want) == 0, "one octet per uint16_t, low first");
    CHECK((r32(CANA_BASE + CAN_IF2CMD_OFS) & 0xFFu) == 4u &&
              (r32(CANA_BASE + CAN_IF2CMD_OFS) & (CAN_IFCMD_DIR | CAN_IFCMD_TXRQST)) == CAN_IFCMD_TXRQST,
          "read objects 2 then 4, NewDat cleared");
    F28_REG32(CANA_BASE + CAN_NDAT_21_OFS) = 0u;
    CHECK(hal_can_receive(&r), "second frame from the drain");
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
    check_nvm();
    printf("c2000 port on host registers: %d checks, %d failures\n", g_checks, g_fail);
    return g_fail == 0 ? 0 : 1;
}
