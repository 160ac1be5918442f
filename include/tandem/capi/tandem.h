/* tandem C ABI: a knee controller (from its parameter file) behind the safety supervisor, callable
 * from C, Python (ctypes / cffi, e.g. the Open Source Leg library's compiled-controller loader) or
 * any language with a C FFI. Plain structs in and out, SI units, no exceptions across the boundary.
 * See docs/runtime.md, "C ABI", and examples/capi/.
 *
 *   tandem_controller* c = tandem_create_with_supervisor("params/clme/vallery2009_level.json",
 *                                                        "params/supervisor/vallery2009_knee.json", 1000.0);
 *   if (!c) { fprintf(stderr, "%s\n", tandem_last_error()); return 1; }
 *   tandem_enable(c);                        // soft start (the torque ramps in over 1 s)
 *   for (;;) { read sensors into s; tandem_step(c, &s, &cmd); send cmd.torque; }
 *   tandem_destroy(c);
 *
 * Threading: one handle is used by one thread at a time. tandem_last_error() is per thread.
 * tandem_step() does not allocate, lock or block (the real-time path).
 */
#ifndef TANDEM_CAPI_TANDEM_H
#define TANDEM_CAPI_TANDEM_H

#include <stdint.h>

#if defined(TANDEM_CAPI_BUILD)
#define TANDEM_API __attribute__((visibility("default")))
#else
#define TANDEM_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define TANDEM_ABI_VERSION 3
#define TANDEM_MAX_HUMAN_JOINTS 6

/* One sensor sample (mirrors tandem::Sample<double>). SI units: s, rad, rad/s, rad/s^2, N. */
typedef struct tandem_sample {
  double t;                                       /* s, timestamp (increasing) */
  uint32_t seq;                                   /* sequence number (+1 per sample) */
  uint32_t estop;                                 /* non-zero: emergency stop active */
  double human_angle[TANDEM_MAX_HUMAN_JOINTS];    /* rad, observed human joints (CLME: [0] hip, [1] knee) */
  double human_velocity[TANDEM_MAX_HUMAN_JOINTS]; /* rad/s */
  double human_accel[TANDEM_MAX_HUMAN_JOINTS];    /* rad/s^2 */
  double thigh_angle;                             /* rad, prosthetic-side thigh (MLCM input) */
  double load_fz;                                 /* N, load cell axial force, compression positive */
  double motor_angle;                             /* rad, motor side (before the transmission) */
  double motor_velocity;                          /* rad/s, motor side */
} tandem_sample;

/* What one step produces (mirrors tandem::Command<double>). torque is what to send to the motor. */
typedef struct tandem_command {
  double torque;        /* N m at the knee joint, after the supervisor's limits */
  double ref_angle;     /* rad */
  double ref_velocity;  /* rad/s */
  double raw_angle;     /* rad, diagnostics */
  double raw_velocity;  /* rad/s */
  double speed;         /* m/s */
  double period;        /* s */
  double lag;           /* s */
  uint32_t faults;      /* fault bits (tandem/core/types.hpp) */
  int32_t phase;        /* -1 when not applicable */
  int32_t heel_strike;  /* 1 when a heel strike was detected in this step */
  int32_t supervisor_mode; /* 0 disabled, 1 soft start, 2 active, 3 fade-out, 4 faulted, 5 estop */
} tandem_command;

typedef struct tandem_controller tandem_controller;

/* ABI version of the loaded library (TANDEM_ABI_VERSION it was built with). */
TANDEM_API int tandem_abi_version(void);

/* Loads the controller of `param_path` and its supervisor from `supervisor_path` (a supervisor
 * parameter file such as params/supervisor/vallery2009_knee.json; NULL or "": the parameter file's
 * "supervisor" block, else the defaults on the controller's transmission, never above the torque
 * limit the controller's own file states), for a control loop at rate_hz. rate_hz must be finite, in
 * 10..10000 Hz and within the rates the parameter file declares (control_rate, control_rate_range).
 * Every call of tandem_step() is one period 1/rate_hz: the torque changes by at most the
 * supervisor's torque_rate_limit / rate_hz per call, whatever the samples' timestamps say. NULL on
 * any error: see tandem_last_error(). The supervisor starts disabled (zero torque) until
 * tandem_enable(). (ABI version 2.) */
TANDEM_API tandem_controller* tandem_create_with_supervisor(const char* param_path, const char* supervisor_path,
                                                            double rate_hz);
/* tandem_create_with_supervisor(param_path, NULL, rate_hz). */
TANDEM_API tandem_controller* tandem_create(const char* param_path, double rate_hz);

/* The prosthetic side of a device (docs/glossary.md, "Prosthetic side"). */
#define TANDEM_PROSTHETIC_LEFT 1
#define TANDEM_PROSTHETIC_RIGHT 2

/* tandem_create_with_supervisor for a device on the leg `prosthetic_side` (TANDEM_PROSTHETIC_LEFT or
 * TANDEM_PROSTHETIC_RIGHT). Also NULL when the parameter file records the other prosthetic side
 * (its field "prosthetic_side", e.g. a CLME regression fitted on the left leg; a file without the
 * field or with "any", such as the paper presets, suits either side) or when `prosthetic_side` is
 * neither constant; tandem_last_error() names the file, the recorded and the requested side. The
 * other create calls do not check the side. (ABI version 3.) */
TANDEM_API tandem_controller* tandem_create_for_side(const char* param_path, const char* supervisor_path,
                                                     double rate_hz, int prosthetic_side);

/* One control step. Returns 0, or -1 for a NULL argument (then *out, if given, is a zero-torque
 * command). Bad sensor values never fail the call: they give fault bits and the safe state. */
TANDEM_API int tandem_step(tandem_controller* c, const tandem_sample* in, tandem_command* out);

/* Back to the initial state (disabled, primary controller, filters reset). A latched emergency stop
 * stays latched: only releasing the estop input and tandem_request_clear() end it. The torque still
 * ramps down from the last command at the rate limit. */
TANDEM_API void tandem_reset(tandem_controller* c);
/* Soft start / fade-out / ask to clear a latched fault or estop (docs/safety.md). */
TANDEM_API void tandem_enable(tandem_controller* c);
TANDEM_API void tandem_disable(tandem_controller* c);
TANDEM_API void tandem_request_clear(tandem_controller* c);

TANDEM_API void tandem_destroy(tandem_controller* c);

/* The message of the last failed call on this thread ("" if none). Valid until the next call. */
TANDEM_API const char* tandem_last_error(void);

/* Names (static strings, as in parameter files and logs) of one fault bit of tandem_command.faults,
 * e.g. tandem_fault_name(1u << 3) == "stale_input", and of a tandem_command.supervisor_mode, e.g.
 * tandem_mode_name(2) == "active". NULL for anything else (0, several bits, an unknown bit or mode),
 * so `for (b = 0; b < 32; ++b) if (mask & (1u << b)) puts(tandem_fault_name(1u << b));` names a mask. */
TANDEM_API const char* tandem_fault_name(uint32_t bit);
TANDEM_API const char* tandem_mode_name(int32_t mode);

#ifdef __cplusplus
}
#endif

#endif /* TANDEM_CAPI_TANDEM_H */
