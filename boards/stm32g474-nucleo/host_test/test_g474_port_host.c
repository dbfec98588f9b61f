/* SPDX-License-Identifier: MIT */
/*
 * The STM32G474 port's logic on the host (cross.stm32g474_port_on_host_registers): the board's
 * sources built with G4_HOST_REGS, every register access landing in arrays of words. No
 * peripheral is emulated: the test sets inputs (counter values, status flags, received elements)
 * and checks what the port writes against the field values worked out from RM0440.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "board_g474/board.h"
#include "board_g474/g474_regs.h"
#include "hal/hal_board.h"
#include "hal/hal_can.h"
#include "hal/hal_drive.h"
#include "hal/hal_encoder.h"
#include "hal/hal_nvm.h"
#include "hal/hal_timer.h"

static volatile uint32_t g_apb[0x30000u / 4u];   /* 0x40000000: APB1, APB2, AHB1 (RCC, FLASH) */
static volatile uint32_t g_gpio[0x2000u / 4u];   /* 0x48000000: GPIOA.. */
static volatile uint32_t g_ahb2[0x1000u / 4u];   /* 0x50000000: DAC1 */
static volatile uint32_t g_scs[0x1000u / 4u];    /* 0xE000E000: NVIC, SCB */
static volatile uint32_t g_flash[0x2000u / 4u];  /* 0x0807E000: the NVM pages */

volatile uint32_t *g4_host_reg(uint32_t addr)
{
    if ((addr & 3u) != 0u) {
        fprintf(stderr, "unaligned 32-bit access at 0x%08lx\n", (unsigned long)addr);
        abort();
    }
    if (addr >= UINT32_C(0x40000000) && addr < UINT32_C(0x40030000)) {
        return &g_apb[(addr - UINT32_C(0x40000000)) / 4u];
    }
    if (addr >= UINT32_C(0x48000000) && addr < UINT32_C(0x48002000)) {
        return &g_gpio[(addr - UINT32_C(0x48000000)) / 4u];
    }
    if (addr >= UINT32_C(0x50000000) && addr < UINT32_C(0x50001000)) {
        return &g_ahb2[(addr - UINT32_C(0x50000000)) / 4u];
    }
    if (addr >= UINT32_C(0xE000E000) && addr < UINT32_C(0xE000F000)) {
        return &g_scs[(addr - UINT32_C(0xE000E000)) / 4u];
    }
    if (addr >= UINT32_C(0x0807E000) && addr < UINT32_C(0x08080000)) {
        return &g_flash[(addr - UINT32_C(0x0807E000)) / 4u];
    }
    fprintf(stderr, "access outside the mapped registers: 0x%08lx\n", (unsigned long)addr);
    abort();
}

static int g_checks;
static int g_failed;

static void check(int ok, const char *what, unsigned long got, unsigned long want)
{
    ++g_checks;
    if (!ok) {
        ++g_failed;
        printf("FAIL %s: got 0x%08lx, want 0x%08lx\n", what, got, want);
    }
}
static void check_eq(const char *what, uint32_t got, uint32_t want)
{
    check(got == want, what, (unsigned long)got, (unsigned long)want);
}
#define CHECK_EQ(what, got, want) check_eq(what, (uint32_t)(got), (uint32_t)(want)) /* each evaluated once */

/* The control interrupt's body: one test makes it overrun (UIF set again during the work). */
static int g_isr_calls;
static int g_isr_overrun;
void servo_isr(void);
void servo_isr(void)
{
    ++g_isr_calls;
    if (g_isr_overrun) {
        G4_REG(TIM6_BASE + TIM_SR_OFS) |= TIM_SR_UIF;
    }
}

static void test_clock_and_init(void)
{
    G4_REG(RCC_BASE + RCC_CR_OFS) = RCC_CR_HSION | RCC_CR_HSIRDY;
    G4_REG(PWR_BASE + PWR_CR5_OFS) = PWR_CR5_R1MODE; /* reset value: range 1 normal */
    G4_REG(FLASH_R_BASE + FLASH_OPTR_OFS) = FLASH_OPTR_DBANK;
    G4_REG(FLASH_R_BASE + FLASH_CR_OFS) = FLASH_CR_LOCK;
    G4_REG(FDCAN1_BASE + FDCAN_CKDIV_OFS) = 0x3u; /* not the reset value: the port must set /1 */
    for (uint32_t i = 0u; i < 0x2000u / 4u; ++i) {
        g_flash[i] = UINT32_C(0xFFFFFFFF); /* erased */
    }
    hal_board_init();
    /* PLLSRC = 10 (HSI16), PLLM = 3 (/4), PLLN = 85, PLLR = 00 (/2), PLLREN */
    CHECK_EQ("RCC_PLLCFGR", G4_REG(RCC_BASE + RCC_PLLCFGR_OFS), UINT32_C(0x2) | (3u << 4) | (85u << 8) | (1u << 24));
    CHECK_EQ("RCC_CFGR SW = PLL, HPRE = /1, PPRE1/2 = /1", G4_REG(RCC_BASE + RCC_CFGR_OFS) & 0x3FF3u, 0x3u);
    CHECK_EQ("PWR_CR5.R1MODE = 0 (boost)", G4_REG(PWR_BASE + PWR_CR5_OFS) & PWR_CR5_R1MODE, 0u);
    CHECK_EQ("FLASH_ACR LATENCY 4, PRFTEN, ICEN, DCEN", G4_REG(FLASH_R_BASE + FLASH_ACR_OFS) & 0x70Fu, 0x704u);
    CHECK_EQ("RCC_CCIPR.FDCANSEL = PCLK1", (G4_REG(RCC_BASE + RCC_CCIPR_OFS) >> 24) & 3u, 2u);
    CHECK_EQ("FDCAN_CKDIV.PDIV = /1", G4_REG(FDCAN1_BASE + FDCAN_CKDIV_OFS), 0u);
    CHECK_EQ("TIM5 PSC for 1 MHz", G4_REG(TIM5_BASE + TIM_PSC_OFS), 169u);
    CHECK_EQ("TIM5 ARR", G4_REG(TIM5_BASE + TIM_ARR_OFS), UINT32_C(0xFFFFFFFF));
    G4_REG(TIM5_BASE + TIM_CNT_OFS) = 123456u;
    CHECK_EQ("hal_board_time_us", hal_board_time_us(), 123456u);
    CHECK_EQ("IWDG PR = /64", G4_REG(IWDG_BASE + IWDG_PR_OFS), 4u);
    CHECK_EQ("IWDG RLR = 1000 (2 s)", G4_REG(IWDG_BASE + IWDG_RLR_OFS), 1000u);
    CHECK_EQ("IWDG KR last = reload", G4_REG(IWDG_BASE + IWDG_KR_OFS), 0xAAAAu);
    /* pins: PA0/PA1 AF1, PA4 analog, PA11/PA12 AF9, PB10 output, PB4 input + pull-up */
    CHECK_EQ("GPIOA MODER 0,1 = AF, 4 = analog, 11,12 = AF",
             G4_REG(GPIOA_BASE + GPIO_MODER_OFS) & ((3u << 0) | (3u << 2) | (3u << 8) | (3u << 22) | (3u << 24)),
             (2u << 0) | (2u << 2) | (3u << 8) | (2u << 22) | (2u << 24));
    CHECK_EQ("GPIOA AFRL PA0/PA1 = AF1", G4_REG(GPIOA_BASE + GPIO_AFRL_OFS) & 0xFFu, 0x11u);
    CHECK_EQ("GPIOA AFRH PA11/PA12 = AF9", (G4_REG(GPIOA_BASE + GPIO_AFRH_OFS) >> 12) & 0xFFu, 0x99u);
    CHECK_EQ("GPIOB MODER PB10 = out, PB4 = in", G4_REG(GPIOB_BASE + GPIO_MODER_OFS) & ((3u << 20) | (3u << 8)), 1u << 20);
    CHECK_EQ("GPIOB PUPDR PB4 = pull-up", (G4_REG(GPIOB_BASE + GPIO_PUPDR_OFS) >> 8) & 3u, 1u);
    CHECK_EQ("TIM2 SMCR encoder mode 3", G4_REG(TIM2_BASE + TIM_SMCR_OFS), 3u);
    CHECK_EQ("TIM2 CCMR1 CC1S = CC2S = TI, filters 8", G4_REG(TIM2_BASE + TIM_CCMR1_OFS), 0x8181u);
    CHECK_EQ("TIM2 ARR", G4_REG(TIM2_BASE + TIM_ARR_OFS), UINT32_C(0xFFFFFFFF));
    CHECK_EQ("DAC_MCR HFSEL = 10, MODE1 = 000", G4_REG(DAC1_BASE + DAC_MCR_OFS), 0x8000u);
    CHECK_EQ("DAC_CR EN1", G4_REG(DAC1_BASE + DAC_CR_OFS), 1u);
    CHECK_EQ("NVIC_IPR13 byte 2 (IRQ 54) = 0x40", G4_REG(NVIC_IPR0 + 52u), UINT32_C(0x40) << 16);
}

static void test_drive_encoder(void)
{
    hal_drive_set_command(10.0f);
    CHECK_EQ("DAC +10 V", G4_REG(DAC1_BASE + DAC_DHR12R1_OFS), 4095u);
    hal_drive_set_command(-10.0f);
    CHECK_EQ("DAC -10 V", G4_REG(DAC1_BASE + DAC_DHR12R1_OFS), 1u);
    hal_drive_set_command(0.0f);
    CHECK_EQ("DAC 0 V", G4_REG(DAC1_BASE + DAC_DHR12R1_OFS), 2048u);
    hal_drive_set_command(nanf(""));
    CHECK_EQ("DAC NaN -> 0 V", G4_REG(DAC1_BASE + DAC_DHR12R1_OFS), 2048u);
    hal_drive_set_command(25.0f);
    CHECK_EQ("DAC clamp", G4_REG(DAC1_BASE + DAC_DHR12R1_OFS), 4095u);
    hal_drive_enable(true);
    CHECK_EQ("enable: BSRR set PB10", G4_REG(GPIOB_BASE + GPIO_BSRR_OFS), 1u << 10);
    hal_drive_enable(false);
    CHECK_EQ("disable: BSRR reset PB10", G4_REG(GPIOB_BASE + GPIO_BSRR_OFS), 1u << 26);
    G4_REG(GPIOB_BASE + GPIO_IDR_OFS) = 1u << 4;
    CHECK_EQ("fault inactive (PB4 high)", hal_drive_fault(), 0u);
    G4_REG(GPIOB_BASE + GPIO_IDR_OFS) = 0u;
    CHECK_EQ("fault active (PB4 low)", hal_drive_fault(), 1u);

    int32_t c = 0;
    G4_REG(TIM2_BASE + TIM_CNT_OFS) = UINT32_C(0xFFFFFFFE);
    G4_REG(TIM2_BASE + TIM_SR_OFS) = 0u;
    CHECK_EQ("encoder ok", hal_encoder_read(&c), HAL_ENCODER_OK);
    CHECK_EQ("encoder count wraps as int32", (uint32_t)(c + 2), 0u);
    G4_REG(TIM2_BASE + TIM_SR_OFS) = TIM_SR_TERRF;
    CHECK_EQ("encoder TERRF -> error", hal_encoder_read(&c), HAL_ENCODER_ERROR);
    CHECK_EQ("TERRF cleared by writing 0 to it", G4_REG(TIM2_BASE + TIM_SR_OFS), ~TIM_SR_TERRF);
}

static void test_timer(void)
{
    const int32_t rates[] = {1, 100, 1000, 10000, 40000};
    for (size_t i = 0; i < sizeof rates / sizeof rates[0]; ++i) {
        hal_timer_start(rates[i]);
        const uint32_t psc = G4_REG(TIM6_BASE + TIM_PSC_OFS);
        const uint32_t arr = G4_REG(TIM6_BASE + TIM_ARR_OFS);
        check(psc <= 0xFFFFu && arr <= 0xFFFFu, "TIM6 PSC, ARR in 16 bits", psc, arr);
        CHECK_EQ("TIM6 (PSC+1)(ARR+1) = 170 MHz / rate", (psc + 1u) * (arr + 1u), (uint32_t)(170000000 / rates[i]));
    }
    hal_timer_start(1000);
    CHECK_EQ("TIM6 CR1 CEN | URS | ARPE", G4_REG(TIM6_BASE + TIM_CR1_OFS), 0x85u);
    CHECK_EQ("TIM6 DIER UIE", G4_REG(TIM6_BASE + TIM_DIER_OFS), 1u);
    CHECK_EQ("NVIC_ISER1 bit 22 (IRQ 54)", G4_REG(NVIC_ISER0 + 4u), 1u << 22);
    CHECK_EQ("running", board_timer_running(), 1u);

    G4_REG(TIM6_BASE + TIM_SR_OFS) = TIM_SR_UIF;
    g_isr_overrun = 0;
    TIM6_DAC_IRQHandler();
    CHECK_EQ("ISR ran servo_isr", (uint32_t)g_isr_calls, 1u);
    CHECK_EQ("no overrun", hal_timer_take_overrun(), 0u);
    g_isr_overrun = 1;
    TIM6_DAC_IRQHandler();
    CHECK_EQ("overrun seen", hal_timer_take_overrun(), 1u);
    CHECK_EQ("overrun flag cleared by reading", hal_timer_take_overrun(), 0u);
    CHECK_EQ("ticks", board_timer_ticks(), 2u);

    hal_timer_stop();
    CHECK_EQ("stop: NVIC_ICER1 bit 22", G4_REG(NVIC_ICER0 + 4u), 1u << 22);
    CHECK_EQ("stop: NVIC_ICPR1 bit 22 (pending discarded)", G4_REG(NVIC_ICPR0 + 4u), 1u << 22);
    CHECK_EQ("stop: CR1 = 0", G4_REG(TIM6_BASE + TIM_CR1_OFS), 0u);
    CHECK_EQ("stop: UIF cleared", G4_REG(TIM6_BASE + TIM_SR_OFS), 0u);
    CHECK_EQ("stopped", board_timer_running(), 0u);
    CHECK_EQ("nominal rate", (uint32_t)hal_timer_nominal_rate_hz(), 100u);
}

static void test_can(void)
{
    /* Issue 16, defect 6: the bus's 1 Mbit/s from the FDCAN kernel clock, PCLK1 = 170 MHz
     * (CCIPR.FDCANSEL = 10, CKDIV.PDIV = 0000 at reset: /1). Worked out by hand from RM0440's
     * FDCAN_NBTP layout (NSJW 31:25, NBRP 24:16, NTSEG1 15:8, NTSEG2 6:0; each field holds the
     * functional value - 1): 170 MHz / 1 Mbit/s = 170 = prescaler 17 x 10 tq (the other split
     * within 8..25 tq, 10 x 17 tq, puts the sample point at 14/17 = 82.4 % at best); 10 tq =
     * Sync 1 + NTSEG1 7 + NTSEG2 2, sample point 8/10 = 80 %; SJW 2 (= NTSEG2).
     * NSJW 1 << 25 = 0x02000000 | NBRP 16 << 16 = 0x00100000 | NTSEG1 6 << 8 = 0x600 |
     * NTSEG2 1 = 0x02100601. */
    const uint32_t nbtp = G4_REG(FDCAN1_BASE + FDCAN_NBTP_OFS);
    CHECK_EQ("FDCAN NBTP (1 Mbit/s at 170 MHz, 80 % sample point)", nbtp, UINT32_C(0x02100601));
    /* read back with the manual's formula: bit rate = clock / ((NBRP + 1) x (NTSEG1 + NTSEG2 + 3)) */
    const uint32_t nbtp_div = (((nbtp >> 16) & 0x1FFu) + 1u) * (((nbtp >> 8) & 0xFFu) + (nbtp & 0x7Fu) + 3u);
    CHECK_EQ("FDCAN NBTP decodes to 1 Mbit/s exactly", (170000000u % nbtp_div == 0u) ? 170000000u / nbtp_div : 0u,
             1000000u);
    CHECK_EQ("FDCAN RXGFC: LSS 1, reject non-matching and remote", G4_REG(FDCAN1_BASE + FDCAN_RXGFC_OFS),
             (1u << 16) | (2u << 4) | (2u << 2) | 3u);
    CHECK_EQ("FDCAN CCCR: running, classic", G4_REG(FDCAN1_BASE + FDCAN_CCCR_OFS) & 0x341u, 0u);
    hal_can_set_filter(0x120u, 0x7F0u);
    CHECK_EQ("standard filter element 0", G4_REG(SRAMCAN_BASE + SRAMCAN_FLSSA_OFS),
             (2u << 30) | (1u << 27) | (0x120u << 16) | 0x7F0u);

    hal_can_frame_t f = {0x123u, 8u, {1u, 2u, 3u, 4u, 5u, 6u, 7u, 0xFFu}};
    G4_REG(FDCAN1_BASE + FDCAN_TXFQS_OFS) = 1u << 16; /* put index 1, not full */
    CHECK_EQ("send", hal_can_send(&f), 1u);
    const uint32_t e = SRAMCAN_BASE + SRAMCAN_TBSA_OFS + 72u;
    CHECK_EQ("Tx element T0: ID << 18", G4_REG(e), 0x123u << 18);
    CHECK_EQ("Tx element T1: DLC 8, classic", G4_REG(e + 4u), 8u << 16);
    CHECK_EQ("Tx data 0..3", G4_REG(e + 8u), 0x04030201u);
    CHECK_EQ("Tx data 4..7", G4_REG(e + 12u), 0xFF070605u);
    CHECK_EQ("TXBAR bit 1", G4_REG(FDCAN1_BASE + FDCAN_TXBAR_OFS), 2u);
    G4_REG(FDCAN1_BASE + FDCAN_TXFQS_OFS) = FDCAN_TXFQS_TFQF;
    G4_REG(FDCAN1_BASE + FDCAN_TXBAR_OFS) = 0u;
    hal_can_frame_t g = f;
    g.id = 0x124u;
    CHECK_EQ("send while the FIFO is full: queued", hal_can_send(&g), 1u);
    CHECK_EQ("nothing requested while full", G4_REG(FDCAN1_BASE + FDCAN_TXBAR_OFS), 0u);
    G4_REG(FDCAN1_BASE + FDCAN_TXFQS_OFS) = 2u << 16;
    (void)hal_can_bus_off(); /* pumps the queue */
    CHECK_EQ("queued frame sent at put index 2", G4_REG(SRAMCAN_BASE + SRAMCAN_TBSA_OFS + 144u), 0x124u << 18);
    CHECK_EQ("TXBAR bit 2", G4_REG(FDCAN1_BASE + FDCAN_TXBAR_OFS), 4u);

    const uint32_t r = SRAMCAN_BASE + SRAMCAN_RF0SA_OFS + 2u * 72u;
    G4_REG(r) = 0x301u << 18;
    G4_REG(r + 4u) = (3u << 16) | 0x1234u;
    G4_REG(r + 8u) = 0x00CCBBAAu;
    G4_REG(FDCAN1_BASE + FDCAN_RXF0S_OFS) = (2u << 8) | 1u; /* one element at get index 2 */
    hal_can_frame_t in;
    memset(&in, 0, sizeof in);
    CHECK_EQ("receive", hal_can_receive(&in), 1u);
    CHECK_EQ("rx id", in.id, 0x301u);
    CHECK_EQ("rx dlc", in.dlc, 3u);
    CHECK_EQ("rx data", (uint32_t)in.data[0] | ((uint32_t)in.data[1] << 8) | ((uint32_t)in.data[2] << 16), 0xCCBBAAu);
    CHECK_EQ("RXF0A = get index", G4_REG(FDCAN1_BASE + FDCAN_RXF0A_OFS), 2u);
    G4_REG(FDCAN1_BASE + FDCAN_RXF0S_OFS) = 0u;
    while (hal_can_receive(&in)) {
    }

    G4_REG(FDCAN1_BASE + FDCAN_PSR_OFS) = FDCAN_PSR_BO;
    G4_REG(FDCAN1_BASE + FDCAN_CCCR_OFS) = FDCAN_CCCR_INIT;
    CHECK_EQ("bus-off seen", hal_can_bus_off(), 1u);
    CHECK_EQ("recovery started (INIT cleared)", G4_REG(FDCAN1_BASE + FDCAN_CCCR_OFS) & FDCAN_CCCR_INIT, 0u);
    G4_REG(FDCAN1_BASE + FDCAN_PSR_OFS) = 0u;
    CHECK_EQ("bus on", hal_can_bus_off(), 0u);
}

static void test_nvm(void)
{
    CHECK_EQ("nvm size", (uint32_t)hal_nvm_size_words(), 256u);
    uint16_t w[256];
    uint16_t back[256];
    for (int i = 0; i < 256; ++i) {
        w[i] = (uint16_t)(0x1000 + 7 * i);
    }
    CHECK_EQ("out of range refused", hal_nvm_write(200, w, 100), 0u);
    CHECK_EQ("write bank 0 region", hal_nvm_write(0, w, 128), 1u);
    CHECK_EQ("bank 1 region untouched", g_flash[0x1000u / 4u], UINT32_C(0xFFFFFFFF));
    CHECK_EQ("flash word 0 = words 0,1 little-endian", g_flash[0], (uint32_t)w[0] | ((uint32_t)w[1] << 16));
    CHECK_EQ("write across both", hal_nvm_write(100, &w[100], 156), 1u);
    CHECK_EQ("read", hal_nvm_read(0, back, 256), 1u);
    CHECK_EQ("round trip", (uint32_t)memcmp(w, back, sizeof w), 0u);
    CHECK_EQ("bank 1 word 128 in page at 0x0807F000", g_flash[0x1000u / 4u] & 0xFFFFu, w[128]);
    /* dual bank: bank 2 page 126 (0x0807F000), BKER; the last CR value is LOCK */
    CHECK_EQ("flash locked after the write", G4_REG(FLASH_R_BASE + FLASH_CR_OFS), FLASH_CR_LOCK);
    CHECK_EQ("flash unlocked with KEY1, KEY2", G4_REG(FLASH_R_BASE + FLASH_KEYR_OFS), FLASH_KEY2);
    /* a fresh boot reads the image back from flash */
    board_nvm_init();
    memset(back, 0, sizeof back);
    (void)hal_nvm_read(0, back, 256);
    CHECK_EQ("reload from flash", (uint32_t)memcmp(w, back, sizeof w), 0u);
    G4_REG(FLASH_R_BASE + FLASH_SR_OFS) = FLASH_SR_BSY | FLASH_SR_WRPERR; /* stuck: never completes */
    CHECK_EQ("a write that never completes fails", hal_nvm_write(0, w, 4), 0u);
    G4_REG(FLASH_R_BASE + FLASH_SR_OFS) = 0u;
}

int main(void)
{
    test_clock_and_init();
    test_drive_encoder();
    test_timer();
    test_can();
    test_nvm();
    printf("stm32g474 port on host registers: %d checks, %d failed\n", g_checks, g_failed);
    return g_failed == 0 ? 0 : 1;
}
