/* SPDX-License-Identifier: MIT */
/**
 * @file servo_err.h
 * @brief Reason codes returned by every function that can refuse its input.
 *
 * A refused call changes nothing; the code says which check failed. The numeric values are
 * part of the CAN protocol (refusal replies carry them), so append, never renumber.
 */
#ifndef SERVO_ERR_H
#define SERVO_ERR_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    SERVO_OK = 0,
    SERVO_E_NULL = 1,          /**< a required pointer was NULL */
    SERVO_E_NOT_FINITE = 2,    /**< a value was NaN or Inf */
    SERVO_E_RHO_RANGE = 3,     /**< rho outside (0, 1) */
    SERVO_E_EPS_RANGE = 4,     /**< eps < 0 */
    SERVO_E_DELTA_RANGE = 5,   /**< delta < 0 */
    SERVO_E_BIG_DELTA_RANGE = 6, /**< Delta (disturbance bound) < 0 */
    SERVO_E_N_RANGE = 7,       /**< period N outside 1..capacity */
    SERVO_E_NX_RANGE = 8,      /**< state count n outside 1..SMRC_NX_MAX */
    SERVO_E_CB_ZERO = 9,       /**< c^T b too close to zero to invert */
    SERVO_E_CAPACITY = 10,     /**< storage too small for the requested shape */
    SERVO_E_RANGE = 11,        /**< a value outside its documented range */
    SERVO_E_STATE = 12,        /**< not allowed in the present state */
    SERVO_E_NOT_INTEGER_N = 13,/**< 1/(f Ts) is not an integer number of samples */
    SERVO_E_LENGTH = 14,       /**< wrong frame or block length */
    SERVO_E_UNKNOWN = 15,      /**< unknown command or index */
    SERVO_E_CRC = 16,          /**< checksum mismatch */
    SERVO_E_VERSION = 17,      /**< unsupported layout version */
    SERVO_E_NO_RESULT = 18,    /**< a search found no admissible value */
    SERVO_E_BUSY = 19,         /**< a resource is in use (mailbox full, history being rebuilt); retry */
    SERVO_E_TYPE = 20,         /**< value type differs from the parameter's type */
    SERVO_E_NVM = 21,          /**< non-volatile storage read or write failed */
    SERVO_E_ABORTED = 22,      /**< superseded by a later ESTOP or DISABLE before it was run */
    SERVO_E_UNCONTROLLABLE = 23, /**< the model's A (1 - q^-1) and B share a root: no surface places the loop */
    SERVO_E_UNSTABLE = 24,     /**< the closed loop of this model and surface is not proven stable */
    SERVO_E_TIMEOUT = 25,      /**< the other side fell silent for longer than its timeout */
    SERVO_E_SEQUENCE = 26      /**< a frame out of its protocol's sequence (block number, sequence number) */
} servo_err_t;

/** Short, stable, human-readable name of a reason code ("rho_range", ...). Any context. */
const char *servo_err_name(servo_err_t err);

#ifdef __cplusplus
}
#endif

#endif /* SERVO_ERR_H */
