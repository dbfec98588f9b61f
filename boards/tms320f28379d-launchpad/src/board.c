/* SPDX-License-Identifier: MIT */
/*
 * TMS320F28379D LaunchPad, CPU1: hal_board.h (init, critical sections, barrier, microsecond
 * clock) and the device bring-up: watchdog, RAM functions copied from flash, flash wait states,
 * system PLL to 200 MHz, PIE, then each peripheral. Register names as in SPRUHM8.
 */
#include "hal/hal_board.h"

#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"

#define BOARD_LOCK_SPINS INT32_C(1000000) /* bounded waits: a dead PLL ends in the watchdog reset */
#define CPUSYS_PCLKCR0_CPUTIMER1 0x0010u
#define PIEVECT_FIRST_PERIPHERAL 0x0040u /* INT1.1 */
#define PIEVECT_WORDS 0x0200u            /* 256 vectors of 2 words */

/* Linker symbols of .TI.ramfunc (f28379d_flash.cmd). Declared as arrays of words. */
extern uint16_t RamfuncsLoadStart[];
extern uint16_t RamfuncsLoadEnd[];
extern uint16_t RamfuncsRunStart[];

static uint32_t g_wd_last_ticks;

static void board_spin(int32_t n)
{
    for (volatile int32_t i = 0; i < n; ++i) {
    }
}

/* Unused PIE vectors land here: stop with interrupts off and let the watchdog reset. */
static F28_INTERRUPT void board_unexpected_isr(void)
{
    (void)F28_DINT_SAVE();
    for (;;) {
    }
}

static void board_watchdog_init(void)
{
    F28_EALLOW;
    /* SCSR.WDENINT = 0: the watchdog resets the device. WDCLK = INTOSC1 / 512 = 19.53 kHz;
     * /64 gives 305 Hz, 256 counts: 0.84 s from the last service to the reset. */
    F28_REG16(WD_BASE + WD_SCSR_OFS) = 0x0000u;
    F28_REG16(WD_BASE + WD_WDCR_OFS) = (uint16_t)(WD_WDCR_WDCHK | WD_WDCR_WDPS_64);
    F28_EDIS;
}

void board_watchdog_kick(void)
{
    F28_EALLOW;
    F28_REG16(WD_BASE + WD_WDKEY_OFS) = 0x0055u;
    F28_REG16(WD_BASE + WD_WDKEY_OFS) = 0x00AAu;
    F28_EDIS;
}

void board_watchdog_service(void)
{
    const uint32_t t = board_timer_ticks();
    if (t != g_wd_last_ticks || !board_timer_running()) {
        g_wd_last_ticks = t;
        board_watchdog_kick();
    }
}

/* Copy .TI.ramfunc from its load address in flash to its run address in RAM. */
static void board_copy_ramfuncs(void)
{
    const uint16_t *src = RamfuncsLoadStart;
    uint16_t *dst = RamfuncsRunStart;
    while (src < RamfuncsLoadEnd) {
        *dst = *src;
        ++dst;
        ++src;
    }
}

/* Flash read timing for 200 MHz; runs from RAM (the flash is reconfigured under it). */
static F28_RAMFUNC void board_flash_init(void)
{
    F28_EALLOW;
    F28_REG32(FLASH0CTRL_BASE + FLASH_FPAC1_OFS) = UINT32_C(0x00000001);      /* pump active */
    F28_REG32(FLASH0CTRL_BASE + FLASH_FBFALLBACK_OFS) = UINT32_C(0x00000003); /* bank 0 active */
    F28_REG32(FLASH0CTRL_BASE + FLASH_FRD_INTF_CTRL_OFS) = UINT32_C(0x00000000);
    F28_REG32(FLASH0CTRL_BASE + FLASH_FRDCNTL_OFS) = (uint32_t)F28_FLASH_RWAIT_200MHZ << 8;
    F28_REG32(FLASH0CTRL_BASE + FLASH_FRD_INTF_CTRL_OFS) = UINT32_C(0x00000003); /* prefetch + cache */
    F28_EDIS;
    for (int16_t i = 0; i < 8; ++i) {
        F28_BARRIER(); /* let the pipeline drain before returning to flash */
    }
}

/* 10 MHz crystal, PLL x40, /2: 200 MHz (SPRUHM8 "System PLL" set-up order). */
static void board_clock_init(void)
{
    F28_EALLOW;
    /* crystal on (XTALOFF = 0), then OSCCLK from it (OSCCLKSRCSEL = 01) */
    uint32_t src = F28_REG32(CLKCFG_BASE + CLKCFG_CLKSRCCTL1_OFS);
    src &= ~UINT32_C(0x00000010);
    F28_REG32(CLKCFG_BASE + CLKCFG_CLKSRCCTL1_OFS) = src;
    board_spin(1000);
    src = (src & ~UINT32_C(0x00000003)) | UINT32_C(0x00000001);
    F28_REG32(CLKCFG_BASE + CLKCFG_CLKSRCCTL1_OFS) = src;
    /* bypass and power down the PLL, divider /1 while bypassed */
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSPLLCTL1_OFS) &= ~(uint32_t)CLKCFG_SYSPLLCTL1_PLLCLKEN;
    board_spin(100);
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSPLLCTL1_OFS) &= ~(uint32_t)CLKCFG_SYSPLLCTL1_PLLEN;
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSCLKDIVSEL_OFS) = UINT32_C(0x00000000);
    /* IMULT = 40, FMULT = 0: writing SYSPLLMULT starts the lock */
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSPLLCTL1_OFS) |= (uint32_t)CLKCFG_SYSPLLCTL1_PLLEN;
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSPLLMULT_OFS) = (uint32_t)F28_PLL_IMULT;
    for (int32_t i = 0; i < BOARD_LOCK_SPINS; ++i) {
        if ((F28_REG32(CLKCFG_BASE + CLKCFG_SYSPLLSTS_OFS) & CLKCFG_SYSPLLSTS_LOCKS) != 0u) {
            break;
        }
    }
    /* switch to the PLL at /4 first, then /2 (avoids a current step) */
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSCLKDIVSEL_OFS) = (uint32_t)F28_PLL_SYSDIV_4;
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSPLLCTL1_OFS) |= (uint32_t)CLKCFG_SYSPLLCTL1_PLLCLKEN;
    board_spin(100);
    F28_REG32(CLKCFG_BASE + CLKCFG_SYSCLKDIVSEL_OFS) = (uint32_t)F28_PLL_SYSDIV_2;
    F28_EDIS;
}

/* PIE on, every vector to the trap, the control interrupt's vector set by board_timer_init. */
static void board_pie_init(void)
{
    (void)F28_DINT_SAVE();
    F28_EALLOW;
    F28_REG16(PIECTRL_BASE + PIE_PIECTRL_OFS) = 0x0000u;
    F28_REG16(PIECTRL_BASE + PIE_PIEIER1_OFS) = 0x0000u;
    F28_REG16(PIECTRL_BASE + PIE_PIEIFR1_OFS) = 0x0000u;
    F28_IER = 0x0000u;
    F28_IFR = 0x0000u;
    const uint32_t trap = (uint32_t)(uintptr_t)&board_unexpected_isr;
    for (uint32_t w = PIEVECT_FIRST_PERIPHERAL; w < PIEVECT_WORDS; w += 2u) {
        F28_REG32(PIEVECTTABLE_BASE + w) = trap;
    }
    F28_REG16(PIECTRL_BASE + PIE_PIECTRL_OFS) = PIE_PIECTRL_ENPIE;
    F28_EDIS;
}

/* CPU Timer 1: free-running 1 MHz down-counter for hal_board_time_us. */
static void board_time_init(void)
{
    F28_EALLOW;
    F28_REG32(CPUSYS_BASE + CPUSYS_PCLKCR0_OFS) |= CPUSYS_PCLKCR0_CPUTIMER1;
    F28_EDIS;
    F28_REG16(CPUTIMER1_BASE + CPUTIMER_TCR_OFS) = CPUTIMER_TCR_TSS;
    F28_REG32(CPUTIMER1_BASE + CPUTIMER_PRD_OFS) = UINT32_C(0xFFFFFFFF);
    F28_REG16(CPUTIMER1_BASE + CPUTIMER_TPR_OFS) = (uint16_t)(F28_SYSCLK_HZ / INT32_C(1000000) - INT32_C(1));
    F28_REG16(CPUTIMER1_BASE + CPUTIMER_TPRH_OFS) = 0x0000u;
    F28_REG16(CPUTIMER1_BASE + CPUTIMER_TCR_OFS) = (uint16_t)(CPUTIMER_TCR_TRB | CPUTIMER_TCR_FREE);
}

void hal_board_init(void)
{
    board_watchdog_kick();
    board_copy_ramfuncs();
    board_flash_init();
    board_clock_init();
    board_pie_init();
    board_time_init();
    board_gpio_init();
    board_encoder_init();
    board_drive_init();
    board_can_init();
    board_nvm_init();
    board_timer_init();
    board_watchdog_init();
    F28_EINT;
}

uint32_t hal_board_critical_enter(void)
{
    return (uint32_t)F28_DINT_SAVE();
}

void hal_board_critical_exit(uint32_t saved)
{
    F28_INT_RESTORE((uint16_t)(saved & 0xFFFFu));
}

void hal_board_barrier(void)
{
    F28_BARRIER();
}

uint32_t hal_board_time_us(void)
{
    return UINT32_C(0xFFFFFFFF) - F28_REG32(CPUTIMER1_BASE + CPUTIMER_TIM_OFS);
}
