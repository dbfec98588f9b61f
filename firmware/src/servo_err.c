/* SPDX-License-Identifier: MIT */
#include "servo/servo_err.h"

const char *servo_err_name(servo_err_t err)
{
    switch (err) {
    case SERVO_OK: return "ok";
    case SERVO_E_NULL: return "null";
    case SERVO_E_NOT_FINITE: return "not_finite";
    case SERVO_E_RHO_RANGE: return "rho_range";
    case SERVO_E_EPS_RANGE: return "eps_range";
    case SERVO_E_DELTA_RANGE: return "delta_range";
    case SERVO_E_BIG_DELTA_RANGE: return "Delta_range";
    case SERVO_E_N_RANGE: return "N_range";
    case SERVO_E_NX_RANGE: return "n_range";
    case SERVO_E_CB_ZERO: return "cb_zero";
    case SERVO_E_CAPACITY: return "capacity";
    case SERVO_E_RANGE: return "range";
    case SERVO_E_STATE: return "state";
    case SERVO_E_NOT_INTEGER_N: return "N_not_integer";
    case SERVO_E_LENGTH: return "length";
    case SERVO_E_UNKNOWN: return "unknown";
    case SERVO_E_CRC: return "crc";
    case SERVO_E_VERSION: return "version";
    case SERVO_E_NO_RESULT: return "no_result";
    case SERVO_E_BUSY: return "busy";
    case SERVO_E_TYPE: return "type";
    case SERVO_E_NVM: return "nvm";
    case SERVO_E_ABORTED: return "aborted";
    case SERVO_E_UNCONTROLLABLE: return "uncontrollable";
    case SERVO_E_UNSTABLE: return "unstable";
    case SERVO_E_TIMEOUT: return "timeout";
    case SERVO_E_SEQUENCE: return "sequence";
    default: return "?";
    }
}
