/* SPDX-License-Identifier: MIT */
/*
 * The board template's own header: what a port's board.h holds (its clock figures, the pins,
 * the board_*_init functions hal_board_init calls in order) plus, here only, the stand-ins
 * for the registers the stubs would write. A new port copies boards/template/ to
 * boards/<board>/, renames board_template/ and TEMPLATE_, and replaces every "PORT:" stand-in
 * by its register access. The template is compiled and run on the host by the cross tests
 * (cross.template_*), so it always matches hal/ and boards/common/.
 */
#ifndef BOARD_TEMPLATE_BOARD_H
#define BOARD_TEMPLATE_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "hal/hal_encoder.h"

#define TEMPLATE_SYSCLK_HZ INT32_C(100000000) /* PORT: the control timer's input clock */
#define TEMPLATE_NOMINAL_RATE_HZ 100           /* the paper's Ts = 10 ms */

/* Stand-ins for the registers (PORT: delete; each field names the register it replaces). */
typedef struct {
    uint32_t irq_mask;        /* PRIMASK / ST1.INTM: 1 = the control interrupt is blocked */
    uint32_t time_us;         /* a free-running 1 MHz counter */
    uint32_t timer_prescale;  /* timer prescaler register + 1 */
    uint32_t timer_period;    /* timer reload register + 1 */
    bool timer_running;       /* counter enable and the interrupt enable */
    bool timer_pending;       /* the timer's interrupt flag */
    bool timer_overrun;       /* set by the ISR when the flag was set again before it returned */
    int32_t encoder_counts;   /* the quadrature counter */
    bool encoder_error;       /* its error flag (write 0 clears) */
    uint16_t dac_code;        /* the DAC's data register */
    bool drive_enable_pin;    /* the enable output */
    bool drive_fault_pin;     /* the fault input, true = fault active */
    uint32_t can_filter_match;
    uint32_t can_filter_mask;
    bool can_bus_off;         /* the controller's bus-off status bit */
    uint16_t flash[256];      /* the two NVM flash regions (erased = 0xFFFF) */
    bool flash_fail;          /* makes the next rewrite fail (a test's fault) */
} template_regs_t;

extern template_regs_t g_template_regs;

/* The board's boot steps, in the order hal_board_init calls them. */
void board_timer_init(void);
void board_encoder_init(void);
void board_drive_init(void);
void board_can_init(void);
void board_nvm_init(void);

/* The control interrupt's entry (PORT: the vector table names it): clears the flag, runs
 * servo_isr, records an overrun. Interrupt context. */
void board_timer_isr(void);

/* PORT: delete. The host tests' stand-ins for the controller's side of the bus: a frame the
 * bus delivers (false when filtered out or the queue is full) and one the controller sent. */
bool template_can_deliver(const hal_can_frame_t *frame);
bool template_can_take_sent(hal_can_frame_t *frame);

#endif /* BOARD_TEMPLATE_BOARD_H */
