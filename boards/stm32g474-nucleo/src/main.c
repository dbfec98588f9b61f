/* SPDX-License-Identifier: MIT */
/* Boot: servo_init (board, parameters, laws, timer last), then the background loop forever. */
#include "board_g474/board.h"
#include "servo/app/servo.h"

int main(void)
{
    servo_init();
    for (;;) {
        servo_poll();
        board_watchdog_service();
    }
}
