/* SPDX-License-Identifier: MIT */
/**
 * @file params_file.h
 * @brief The drive's parameter file (issue 18): one `name = value` line per parameter, names
 *        from the firmware's table (params_desc), `#` comments and blank lines allowed. The
 *        reader takes the drive's defaults (params_defaults), applies the file and refuses what
 *        the firmware would refuse, with the firmware's own checks (params_set_bits for the type
 *        and range of one value, params_check for the whole set, servo_derive_check for the design
 *        at the rate). Also: the order in which SET_PARAM frames take a drive from its defaults
 *        to the file's set, and the file's set as a `servo_sim run` configuration. Host only.
 */
#ifndef SIM_PARAMS_FILE_H
#define SIM_PARAMS_FILE_H

#include <stddef.h>
#include <stdint.h>

#include "servo/app/params.h"
#include "sim/sim_run.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Most parameters a file names (the table has fewer: a file names each once). */
#define PARAMS_FILE_MAX 64

/** One parameter by the firmware's name (params_desc) and value (an integer parameter's value is
 *  a whole number): what commission_fit's candidates carry and params_file_write writes. */
typedef struct {
    const char *name;
    double value;
} commission_param_t;

/** A parameter file as read. */
typedef struct {
    servo_params_t set;             /**< the drive's defaults, then the file's values */
    int32_t count;                  /**< parameters the file sets */
    int32_t index[PARAMS_FILE_MAX]; /**< their table indices, in file order */
    int32_t line[PARAMS_FILE_MAX];  /**< the line of each */
    char path[512];                 /**< the file (for FILE:LINE messages) */
} params_file_t;

/**
 * Write the pairs p[0..n-1] as `name = value` lines (a float parameter's value rounded to float
 * and written as the shortest decimal that reads back as that float, 9 digits at most, so the
 * drive gets exactly that float; an integer
 * parameter's as an integer), after a header comment. Refused (-1, nothing written, the reason in
 * err): an unknown name, an integer parameter given a value that is not a whole number.
 */
int params_file_write(const char *path, const commission_param_t *p, int32_t n, char *err,
                      size_t err_len);

/**
 * Write parameters index[0..count-1] of p (all of the table, in table order, when index is NULL)
 * as `name = value` lines, floats as the shortest decimal that reads back as the same float (6 to
 * 9 significant digits: a float round-trips exactly), after
 * `# comment` (may be NULL; one line, no newline). Returns 0, or -1 with the reason in err.
 */
int params_file_write_set(const char *path, const servo_params_t *p, const int32_t *index,
                          int32_t count, const char *comment, char *err, size_t err_len);

/**
 * Read a parameter file into *out (untouched on refusal). Refused with "FILE:LINE: reason":
 * a line without '=', an unknown parameter, a value that is not a number (an integer for an
 * integer parameter), a parameter named twice, a value params_set_bits refuses (type, not
 * finite, outside the table's range), and a set params_check refuses (the line named is the
 * last one whose value, put back to its default, makes the set pass; else the file's last
 * line). nominal_rate_hz > 0: the set must also pass servo_derive_check at
 * servo_derive_rate_hz(set, nominal_rate_hz) (the design step; the line found the same way);
 * 0 skips that check. "FILE: cannot open" and "FILE:LINE: line too long" too. Returns 0 or -1.
 */
int params_file_read(const char *path, int32_t nominal_rate_hz, params_file_t *out, char *err,
                     size_t err_len);

/**
 * An order of the file's parameters (order[0..pf->count-1], table indices) in which SET_PARAM
 * frames take a drive from its defaults to pf->set with every frame accepted: each one passes
 * params_set and servo_derive_check at the rate the drive then runs (what servo_cfg does with
 * a SET_PARAM while disabled), the file's order kept wherever it works (an order is raised
 * before the coefficient past it, whatever the file's order). The drive is assumed to start
 * from params_defaults (no saved set). Returns 0, or -1 with "FILE: ..." in err when no order
 * works (the parameter that stays refused and why).
 */
int params_file_send_order(const params_file_t *pf, int32_t nominal_rate_hz, int32_t *order,
                           char *err, size_t err_len);

/**
 * Apply the file's set to a `servo_sim run` configuration whose plant steps at plant_ts_s, so
 * the run's law is the drive's: the model (model_na, model_nb, a1..a4, b1..b4; an order past 2
 * whose last coefficient is 0 is lowered, as the drive does), law_form (0 auto, 1 law 18, 2
 * smrc_pp), sliding_pole_hz, q_filter, rho, eps_mm, delta_mm, c1 (c2 = 1), cmd_limit_v (the
 * clamp), and by the run's law: dstar_mm and big_delta_mm for the SMRC, d1star_mm and
 * big_delta1_mm for the SMC and PID runs. Floats are taken as the shortest decimal that rounds
 * to the drive's float (so 0.8 stays 0.8 in the run's summary; the law computes in float and
 * sees the drive's value). cfg->model_ts_s is set to the rate's period.
 * ctrl_rate_hz must be 0 or the plant's rate (refused otherwise: "FILE:LINE: ...").
 * Accepted and ignored, because a run has no counterpart: node_id, hb_period_s, telem_period_s,
 * host_timeout_s (the CAN link), pos_min_mm, pos_max_mm, follow_err_max_mm, follow_err_time_s,
 * enc_v_max_mm_s, stall_travel_mm, band_m, meter_recentre (the drive's monitors and faults: a run
 * has none), move_v_max_mm_s, move_a_max_mm_s2, move_jerk_time_s (the MOVE profile: a run's
 * reference is its --reference), enc_mm_per_count (a run reads the plant in mm; the pmslm axis's
 * count is --axis enc_res_m). Returns 0, or -1 with the reason in err (cfg untouched).
 */
int params_file_run_cfg(const params_file_t *pf, double plant_ts_s, sim_run_cfg_t *cfg,
                        char *err, size_t err_len);

/** The shortest decimal (6..9 significant digits) that reads back as f, as a double. */
double params_file_float_decimal(float f);

#ifdef __cplusplus
}
#endif

#endif /* SIM_PARAMS_FILE_H */
