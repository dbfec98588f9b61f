/* SPDX-License-Identifier: MIT */
/*
 * hal_board.h on the STM32G474: clock tree to 170 MHz (HSI16 -> PLL, range 1 boost mode, 4 flash
 * wait states), TIM5 as the 1 MHz hal_board_time_us clock, PRIMASK critical sections, DMB, the
 * independent watchdog (IWDG). RM0440 sections are cited at each step.
 */
#include "hal/hal_board.h"

#include "board_g474/board.h"
#include "board_g474/g474_regs.h"

#define BOARD_SPINS INT32_C(1000000) /* bounded waits: a dead oscillator ends in the watchdog reset */
/* IWDG: LSI 32 kHz / 64 (PR = 4) = 500 Hz, RLR = 1000: 2 s, longer than one tick at 1 Hz. */
#define IWDG_PR_DIV64 UINT32_C(4)
#define IWDG_RELOAD UINT32_C(1000)

static uint32_t g_wd_last_ticks;

static void board_spin_until(uint32_t addr, uint32_t mask, uint32_t want)
{
    for (int32_t i = 0; i < BOARD_SPINS; ++i) {
        if ((G4_REG(addr) & mask) == want) {
            return;
        }
    }
}

static void board_delay_cycles(uint32_t n)
{
    for (uint32_t i = 0u; i < n; ++i) {
        G4_ASM("nop");
    }
}

/*
 * RM0440 6.1.5 (range 1 normal -> boost) and 7.2.7/3.3.3: with the AHB prescaler at /2, clear
 * PWR_CR5.R1MODE, raise the flash latency to 4 WS (checked by reading back), switch SYSCLK to the
 * PLL (HSI16 / 4 x 85 / 2 = 170 MHz), wait at least 1 us, then set AHB back to /1.
 */
static void board_clock_init(void)
{
    G4_REG(RCC_BASE + RCC_APB1ENR1_OFS) |= RCC_APB1ENR1_PWREN;
    (void)G4_REG(RCC_BASE + RCC_APB1ENR1_OFS);
    G4_REG(RCC_BASE + RCC_CR_OFS) |= RCC_CR_HSION;
    board_spin_until(RCC_BASE + RCC_CR_OFS, RCC_CR_HSIRDY, RCC_CR_HSIRDY);

    G4_REG(PWR_BASE + PWR_CR1_OFS) = (G4_REG(PWR_BASE + PWR_CR1_OFS) & ~PWR_CR1_VOS_MASK) | PWR_CR1_VOS_RANGE1;
    board_spin_until(PWR_BASE + PWR_SR2_OFS, PWR_SR2_VOSF, 0u);

    G4_REG(RCC_BASE + RCC_CFGR_OFS) = (G4_REG(RCC_BASE + RCC_CFGR_OFS) & ~RCC_CFGR_HPRE_MASK) | RCC_CFGR_HPRE_DIV2;
    G4_REG(PWR_BASE + PWR_CR5_OFS) &= ~PWR_CR5_R1MODE; /* boost mode */
    G4_REG(FLASH_R_BASE + FLASH_ACR_OFS) =
        (G4_REG(FLASH_R_BASE + FLASH_ACR_OFS) & ~FLASH_ACR_LATENCY_MASK) | G4_FLASH_LATENCY_170MHZ |
        FLASH_ACR_PRFTEN | FLASH_ACR_ICEN | FLASH_ACR_DCEN;
    board_spin_until(FLASH_R_BASE + FLASH_ACR_OFS, FLASH_ACR_LATENCY_MASK, G4_FLASH_LATENCY_170MHZ);

    G4_REG(RCC_BASE + RCC_CR_OFS) &= ~RCC_CR_PLLON;
    board_spin_until(RCC_BASE + RCC_CR_OFS, RCC_CR_PLLRDY, 0u);
    G4_REG(RCC_BASE + RCC_PLLCFGR_OFS) = RCC_PLLCFGR_PLLSRC_HSI16 |
                                         ((uint32_t)(G4_PLLM - 1u) << RCC_PLLCFGR_PLLM_SHIFT) |
                                         ((uint32_t)G4_PLLN << RCC_PLLCFGR_PLLN_SHIFT) |
                                         (UINT32_C(0) << RCC_PLLCFGR_PLLR_SHIFT) | RCC_PLLCFGR_PLLREN;
    G4_REG(RCC_BASE + RCC_CR_OFS) |= RCC_CR_PLLON;
    board_spin_until(RCC_BASE + RCC_CR_OFS, RCC_CR_PLLRDY, RCC_CR_PLLRDY);

    /* APB1 = APB2 = HCLK (PPRE = 0xx: /1), SYSCLK from the PLL */
    G4_REG(RCC_BASE + RCC_CFGR_OFS) =
        (G4_REG(RCC_BASE + RCC_CFGR_OFS) & ~(RCC_CFGR_SW_MASK | (UINT32_C(7) << RCC_CFGR_PPRE1_SHIFT) |
                                               (UINT32_C(7) << RCC_CFGR_PPRE2_SHIFT))) |
        RCC_CFGR_SW_PLL;
    board_spin_until(RCC_BASE + RCC_CFGR_OFS, RCC_CFGR_SW_MASK << RCC_CFGR_SWS_SHIFT,
                     RCC_CFGR_SW_PLL << RCC_CFGR_SWS_SHIFT);
    board_delay_cycles(200u); /* >= 1 us at 85 MHz HCLK */
    G4_REG(RCC_BASE + RCC_CFGR_OFS) &= ~RCC_CFGR_HPRE_MASK; /* AHB /1: 170 MHz */
}

/* TIM5 (32 bits): 170 MHz / 170 = 1 MHz, free-running over the whole 32-bit range. */
static void board_time_init(void)
{
    G4_REG(RCC_BASE + RCC_APB1ENR1_OFS) |= RCC_APB1ENR1_TIM5EN;
    (void)G4_REG(RCC_BASE + RCC_APB1ENR1_OFS);
    G4_REG(TIM5_BASE + TIM_CR1_OFS) = 0u;
    G4_REG(TIM5_BASE + TIM_PSC_OFS) = (uint32_t)(G4_SYSCLK_HZ / INT32_C(1000000) - INT32_C(1));
    G4_REG(TIM5_BASE + TIM_ARR_OFS) = UINT32_C(0xFFFFFFFF);
    G4_REG(TIM5_BASE + TIM_EGR_OFS) = TIM_EGR_UG; /* load PSC */
    G4_REG(TIM5_BASE + TIM_CNT_OFS) = 0u;
    G4_REG(TIM5_BASE + TIM_CR1_OFS) = TIM_CR1_CEN;
}

/* RM0440 42.3: the key 0xCCCC starts the IWDG on the LSI (started by hardware); 0x5555 unlocks
 * PR and RLR; the new values are in force when SR.PVU/RVU clear. Once started it cannot stop. */
static void board_watchdog_init(void)
{
    G4_REG(IWDG_BASE + IWDG_KR_OFS) = IWDG_KEY_START;
    G4_REG(IWDG_BASE + IWDG_KR_OFS) = IWDG_KEY_ENABLE;
    G4_REG(IWDG_BASE + IWDG_PR_OFS) = IWDG_PR_DIV64;
    G4_REG(IWDG_BASE + IWDG_RLR_OFS) = IWDG_RELOAD;
    board_spin_until(IWDG_BASE + IWDG_SR_OFS, UINT32_C(0x7), 0u);
    G4_REG(IWDG_BASE + IWDG_KR_OFS) = IWDG_KEY_RELOAD;
}

void board_watchdog_kick(void)
{
    G4_REG(IWDG_BASE + IWDG_KR_OFS) = IWDG_KEY_RELOAD;
}

void board_watchdog_service(void)
{
    const uint32_t t = board_timer_ticks();
    if (t != g_wd_last_ticks || !board_timer_running()) {
        g_wd_last_ticks = t;
        board_watchdog_kick();
    }
}

void board_gpio_config(uint32_t port_base, uint32_t pin, uint32_t mode, uint32_t af)
{
    const uint32_t sh2 = 2u * pin;
    const uint32_t afr = port_base + ((pin < 8u) ? GPIO_AFRL_OFS : GPIO_AFRH_OFS);
    const uint32_t sh4 = 4u * (pin & 7u);
    G4_REG(afr) = (G4_REG(afr) & ~(UINT32_C(0xF) << sh4)) | ((af & 0xFu) << sh4);
    G4_REG(port_base + GPIO_OSPEEDR_OFS) |= (UINT32_C(0x2) << sh2); /* high speed */
    G4_REG(port_base + GPIO_MODER_OFS) =
        (G4_REG(port_base + GPIO_MODER_OFS) & ~(UINT32_C(0x3) << sh2)) | ((mode & 0x3u) << sh2);
}

void board_gpio_write(uint32_t port_base, uint32_t pin, bool high)
{
    G4_REG(port_base + GPIO_BSRR_OFS) = high ? (UINT32_C(1) << pin) : (UINT32_C(1) << (pin + 16u));
}

bool board_gpio_read(uint32_t port_base, uint32_t pin)
{
    return (G4_REG(port_base + GPIO_IDR_OFS) & (UINT32_C(1) << pin)) != 0u;
}

void board_gpio_init(void)
{
    G4_REG(RCC_BASE + RCC_AHB2ENR_OFS) |= RCC_AHB2ENR_GPIOAEN | RCC_AHB2ENR_GPIOBEN;
    (void)G4_REG(RCC_BASE + RCC_AHB2ENR_OFS);
    board_gpio_write(GPIOB_BASE, G4_PIN_ENABLE, false); /* disabled before the pin drives */
    board_gpio_config(GPIOB_BASE, G4_PIN_ENABLE, 1u, 0u);
    G4_REG(GPIOB_BASE + GPIO_PUPDR_OFS) =
        (G4_REG(GPIOB_BASE + GPIO_PUPDR_OFS) & ~(UINT32_C(0x3) << (2u * G4_PIN_FAULT))) |
        (UINT32_C(0x1) << (2u * G4_PIN_FAULT));
    board_gpio_config(GPIOB_BASE, G4_PIN_FAULT, 0u, 0u);
}

void hal_board_init(void)
{
    board_clock_init();
    board_time_init();
    board_gpio_init();
    board_encoder_init();
    board_drive_init();
    board_can_init();
    board_nvm_init();
    board_timer_init();
    board_watchdog_init();
    G4_ASM("cpsie i");
}

#if defined(G4_HOST_REGS)
static uint32_t g_host_primask; /* the host test's stand-in for PRIMASK */
#endif

uint32_t hal_board_critical_enter(void)
{
    uint32_t primask;
#if defined(G4_HOST_REGS)
    primask = g_host_primask;
    g_host_primask = 1u;
#else
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask)::"memory");
#endif
    return primask;
}

void hal_board_critical_exit(uint32_t saved)
{
#if defined(G4_HOST_REGS)
    g_host_primask = saved & 1u;
#else
    __asm__ volatile("msr primask, %0" ::"r"(saved & 1u) : "memory");
#endif
}

void hal_board_barrier(void)
{
    G4_ASM("dmb");
}

uint32_t hal_board_time_us(void)
{
    return G4_REG(TIM5_BASE + TIM_CNT_OFS);
}
