/* A plain C program driving a tandem controller through the C ABI (libtandem_capi.so).
 *
 *   ./build/tandem_capi_example params/clme/vallery2009_level.json [steps [SUPERVISOR_FILE]]
 *
 * (e.g. SUPERVISOR_FILE params/supervisor/vallery2009_knee.json; without it the parameter file's own
 * supervisor rule applies: tandem.h, tandem_create_with_supervisor).
 * It feeds a synthetic walking-like sample stream at 1 kHz (sound hip and knee as sinusoids at 1 Hz,
 * the prosthetic knee encoder following a slower sinusoid) and prints one line per step:
 *   step torque_Nm ref_angle_rad faults supervisor_mode
 * with %.17g so the output can be compared bit-exactly with the C++ controller
 * (tests/runtime/capi_test.cpp does exactly that). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tandem/capi/tandem.h"

/* The synthetic sample k (the test reproduces this formula in C++). */
static void make_sample(unsigned k, tandem_sample* s) {
  const double pi = 3.14159265358979323846;
  const double t = 0.001 * (double)k;
  const double w = 2.0 * pi; /* 1 Hz gait */
  memset(s, 0, sizeof(*s));
  s->t = t;
  s->seq = k;
  s->human_angle[0] = 0.35 * sin(w * t);              /* sound hip, rad */
  s->human_angle[1] = 0.5 + 0.45 * sin(w * t - 1.0);  /* sound knee, rad */
  s->human_velocity[0] = 0.35 * w * cos(w * t);
  s->human_velocity[1] = 0.45 * w * cos(w * t - 1.0);
  s->motor_angle = 91.0 * (0.5 + 0.3 * sin(0.5 * w * t)); /* motor side, ratio 91 */
  s->motor_velocity = 91.0 * 0.3 * 0.5 * w * cos(0.5 * w * t);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s PARAM_FILE [steps [SUPERVISOR_FILE]]\n", argv[0]);
    return 2;
  }
  const unsigned steps = argc > 2 ? (unsigned)strtoul(argv[2], NULL, 10) : 2000u;
  if (tandem_abi_version() != TANDEM_ABI_VERSION) {
    fprintf(stderr, "ABI version mismatch: library %d, header %d\n", tandem_abi_version(), TANDEM_ABI_VERSION);
    return 1;
  }
  tandem_controller* c = tandem_create_with_supervisor(argv[1], argc > 3 ? argv[3] : NULL, 1000.0);
  if (!c) {
    fprintf(stderr, "error: %s\n", tandem_last_error());
    return 1;
  }
  tandem_enable(c);
  for (unsigned k = 0; k < steps; ++k) {
    tandem_sample s;
    tandem_command cmd;
    make_sample(k, &s);
    if (tandem_step(c, &s, &cmd) != 0) {
      fprintf(stderr, "error: %s\n", tandem_last_error());
      tandem_destroy(c);
      return 1;
    }
    printf("%u %.17g %.17g %u %d\n", k, cmd.torque, cmd.ref_angle, (unsigned)cmd.faults, (int)cmd.supervisor_mode);
  }
  tandem_destroy(c);
  return 0;
}
