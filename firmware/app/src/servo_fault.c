/* SPDX-License-Identifier: MIT */
#include "servo/app/servo_fault.h"

const char *servo_fault_name(uint16_t bit)
{
    switch (bit) {
    case SERVO_FAULT_FOLLOWING: return "following";
    case SERVO_FAULT_ENCODER: return "encoder";
    case SERVO_FAULT_SOFT_LIMIT: return "soft_limit";
    case SERVO_FAULT_HOST_LOST: return "host_lost";
    case SERVO_FAULT_NOT_FINITE: return "not_finite";
    case SERVO_FAULT_OVERRUN: return "overrun";
    case SERVO_FAULT_AMPLIFIER: return "amplifier";
    case SERVO_FAULT_PARAM_CRC: return "param_crc";
    case SERVO_FAULT_ESTOP: return "estop";
    case SERVO_FAULT_STALL: return "stall";
    default: return "?";
    }
}
