/* SPDX-License-Identifier: MIT */
/*
 * Pin multiplexing and the amplifier's enable / fault pins (bank A). SPRUHM8 "GPIO": a pin's
 * function is GMUX:MUX (2 bits each); change GMUX only while MUX is 0.
 */
#include "board_f28379d/board.h"
#include "board_f28379d/f28379d_regs.h"
#include "board_f28379d/ti_shim.h"

#include "servo/servo_config.h"

SERVO_STATIC_ASSERT(GPIO_GPAMUX1_OFS + 3u * GPIO_BANK_STRIDE == GPIO_GPDMUX1_OFS, gpio_bank_d_mux);
SERVO_STATIC_ASSERT(GPIO_GPAGMUX1_OFS + 3u * GPIO_BANK_STRIDE == GPIO_GPDGMUX1_OFS, gpio_bank_d_gmux);

/* function: the pin-mux table's position 0..15 (GMUX = function >> 2, MUX = function & 3). */
void board_gpio_mux(uint16_t pin, uint16_t function)
{
    const uint32_t bank = (uint32_t)(pin / 32u) * GPIO_BANK_STRIDE;
    const uint16_t in_bank = (uint16_t)(pin % 32u);
    const uint32_t mux = GPIOCTRL_BASE + bank + ((in_bank < 16u) ? GPIO_GPAMUX1_OFS : GPIO_GPAMUX2_OFS);
    const uint32_t gmux = GPIOCTRL_BASE + bank + ((in_bank < 16u) ? GPIO_GPAGMUX1_OFS : GPIO_GPAGMUX2_OFS);
    const uint16_t shift = (uint16_t)(2u * (in_bank % 16u));
    const uint32_t field = UINT32_C(0x3) << shift;
    F28_EALLOW;
    F28_REG32(mux) &= ~field;
    F28_REG32(gmux) = (F28_REG32(gmux) & ~field) | ((uint32_t)((function >> 2) & 3u) << shift);
    F28_REG32(mux) |= (uint32_t)(function & 3u) << shift;
    F28_EDIS;
}

void board_gpio_qual_async(uint16_t pin)
{
    const uint32_t bank = (uint32_t)(pin / 32u) * GPIO_BANK_STRIDE;
    const uint16_t in_bank = (uint16_t)(pin % 32u);
    const uint32_t qsel = GPIOCTRL_BASE + bank + ((in_bank < 16u) ? GPIO_GPAQSEL1_OFS : GPIO_GPAQSEL2_OFS);
    const uint16_t shift = (uint16_t)(2u * (in_bank % 16u));
    F28_EALLOW;
    F28_REG32(qsel) |= UINT32_C(0x3) << shift;
    F28_EDIS;
}

void board_gpio_write_a(uint16_t pin, bool high)
{
    const uint32_t bit = UINT32_C(1) << (pin & 31u);
    F28_REG32(GPIODATA_BASE + (high ? GPIO_GPASET_OFS : GPIO_GPACLEAR_OFS)) = bit;
}

bool board_gpio_read_a(uint16_t pin)
{
    return (F28_REG32(GPIODATA_BASE + GPIO_GPADAT_OFS) & (UINT32_C(1) << (pin & 31u))) != 0u;
}

void board_gpio_init(void)
{
    /* enable: GPIO, output, low (amplifier disabled) before the direction is set */
    board_gpio_mux(F28_PIN_ENABLE, 0u);
    board_gpio_write_a(F28_PIN_ENABLE, false);
    /* fault: GPIO, input, pull-up on (open-collector fault output), 6-sample qualification */
    board_gpio_mux(F28_PIN_FAULT, 0u);
    F28_EALLOW;
    F28_REG32(GPIOCTRL_BASE + GPIO_GPADIR_OFS) |= UINT32_C(1) << F28_PIN_ENABLE;
    F28_REG32(GPIOCTRL_BASE + GPIO_GPADIR_OFS) &= ~(UINT32_C(1) << F28_PIN_FAULT);
    F28_REG32(GPIOCTRL_BASE + GPIO_GPAPUD_OFS) &= ~(UINT32_C(1) << F28_PIN_FAULT);
    F28_REG32(GPIOCTRL_BASE + GPIO_GPACTRL_OFS) |= UINT32_C(0xFF) << 8;                   /* QUALPRD1 */
    F28_REG32(GPIOCTRL_BASE + GPIO_GPAQSEL1_OFS) =
        (F28_REG32(GPIOCTRL_BASE + GPIO_GPAQSEL1_OFS) & ~(UINT32_C(0x3) << (2u * F28_PIN_FAULT))) |
        (UINT32_C(0x2) << (2u * F28_PIN_FAULT));                                            /* 6 samples */
    F28_EDIS;
}
