/* SPDX-License-Identifier: MIT */
/**
 * @file board.h
 * @brief What the TMS320F28379D LaunchPad board files share with each other and with main():
 *        clock constants, pin assignment, per-peripheral init, the watchdog service.
 *        Not part of the HAL: nothing in firmware/ sees this header.
 */
#ifndef BOARD_F28379D_BOARD_H
#define BOARD_F28379D_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "board_f28379d/ti_shim.h"

#define F28_SYSCLK_HZ INT32_C(200000000)   /* 10 MHz crystal x 40 / 2 */
#define F28_XTAL_HZ INT32_C(10000000)
#define F28_PLL_IMULT 40u
#define F28_PLL_SYSDIV_2 1u        /* PLLSYSCLKDIV: n -> /2n; 1 -> /2 */
#define F28_PLL_SYSDIV_4 2u
#define F28_FLASH_RWAIT_200MHZ 3u  /* F2837xD data sheet: 3 wait states up to 200 MHz */
#define F28_NOMINAL_RATE_HZ 100    /* the paper's Ts = 10 ms, which the default law model was
                                      identified at; ctrl_rate_hz selects 1..40000 Hz */
/* The recorder's capture buffer in 32-bit words (issue 18). CMakeLists.txt reads this line and
 * builds servo_app with SERVO_RECORDER_WORDS = it (servo/app/recorder.h). recorder.h's default
 * (8192 words = 16 K 16-bit words) would not fit: .bss is about 49 K of GS0..GS15's 64 K words
 * (f28379d_flash.cmd, CMakeLists.txt); 4096 (16 kB, 8 K words) leaves about 7 K words. */
#define F28_RECORDER_WORDS 4096
#if defined(SERVO_RECORDER_WORDS) && (SERVO_RECORDER_WORDS != F28_RECORDER_WORDS)
#error "SERVO_RECORDER_WORDS differs from F28_RECORDER_WORDS"
#endif
/* DCAN A's bit clock: PERx.SYSCLK (board_can_init sets CLKSRCCTL2.CANABCLKSEL = 00). The bit
 * rate is the bus's, BOARD_CAN_BITRATE_BPS (boards/common/include/board_common/can_bit_timing.h). */
#define F28_CAN_CLOCK_HZ F28_SYSCLK_HZ

/* Pins (LaunchPad LAUNCHXL-F28379D; check against its user's guide SPRUI77 before wiring). */
#define F28_PIN_ENABLE 14u         /* GPIO14, output, high = amplifier enabled */
#define F28_PIN_FAULT 15u          /* GPIO15, input with pull-up, low = amplifier fault */
#define F28_PIN_EQEP1A 20u         /* GPIO20, mux 1: EQEP1A */
#define F28_PIN_EQEP1B 21u         /* GPIO21, mux 1: EQEP1B */
#define F28_PIN_EQEP1I 99u         /* GPIO99, mux 5 (GMUX 1, MUX 1): EQEP1I */
#define F28_PIN_CANRXA 30u         /* GPIO30, mux 1: CANRXA */
#define F28_PIN_CANTXA 31u         /* GPIO31, mux 1: CANTXA (also LED D10 on the LaunchPad) */

/* Per-peripheral set-up, called in this order by hal_board_init (EALLOW is handled inside). */
void board_gpio_init(void);
void board_encoder_init(void);
void board_drive_init(void);
void board_can_init(void);
void board_nvm_init(void);
void board_timer_init(void);

/* Pin mux: function = the pin-mux table's position 0..15 (GMUX:MUX); async input qualification. */
void board_gpio_mux(uint16_t pin, uint16_t function);
void board_gpio_qual_async(uint16_t pin);

/* Pin helpers for bank A (GPIO0..31). */
void board_gpio_write_a(uint16_t pin, bool high);
bool board_gpio_read_a(uint16_t pin);

/* The control interrupt (CPU Timer 0 through PIE group 1, INTx7): clears TIF, calls servo_isr,
 * notes an overrun, acknowledges the PIE group. In .TI.ramfunc. */
F28_INTERRUPT void board_timer0_isr(void);

/* The control interrupt's tick count (incremented by the CPU Timer 0 ISR). */
uint32_t board_timer_ticks(void);
bool board_timer_running(void);

/*
 * Background: service the watchdog when the control interrupt has run since the last service
 * (or the timer is stopped on purpose). main() calls it after every servo_poll; the flash
 * routines call board_watchdog_kick between erase/program steps.
 */
void board_watchdog_service(void);
void board_watchdog_kick(void);

#endif /* BOARD_F28379D_BOARD_H */
