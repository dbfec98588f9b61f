/* SPDX-License-Identifier: MIT */
/* Boot: servo_init (board, parameters, laws, timer last), then the background loop forever.
 * PORT: serve the watchdog in the loop only when the control interrupt has run. */
#include "servo/app/servo.h"

int main(void)
{
    servo_init();
    for (;;) {
        servo_poll();
    }
}
