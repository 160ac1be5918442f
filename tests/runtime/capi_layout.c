/* Prints the layout of the C ABI's structs as the C compiler sees them (include/tandem/capi/tandem.h):
 * one line per field, "struct field offset size", then "struct sizeof size". The Python tests compare
 * it with the ctypes structs of examples/capi/osl_controller.py (python/tests/test_capi.py). */
#include <stddef.h>
#include <stdio.h>

#include "tandem/capi/tandem.h"

#define FIELD(s, f) printf("%s %s %zu %zu\n", #s, #f, offsetof(s, f), sizeof(((s*)0)->f))

int main(void) {
  FIELD(tandem_sample, t);
  FIELD(tandem_sample, seq);
  FIELD(tandem_sample, estop);
  FIELD(tandem_sample, human_angle);
  FIELD(tandem_sample, human_velocity);
  FIELD(tandem_sample, human_accel);
  FIELD(tandem_sample, thigh_angle);
  FIELD(tandem_sample, load_fz);
  FIELD(tandem_sample, motor_angle);
  FIELD(tandem_sample, motor_velocity);
  printf("tandem_sample sizeof %zu\n", sizeof(tandem_sample));
  FIELD(tandem_command, torque);
  FIELD(tandem_command, ref_angle);
  FIELD(tandem_command, ref_velocity);
  FIELD(tandem_command, raw_angle);
  FIELD(tandem_command, raw_velocity);
  FIELD(tandem_command, speed);
  FIELD(tandem_command, period);
  FIELD(tandem_command, lag);
  FIELD(tandem_command, faults);
  FIELD(tandem_command, phase);
  FIELD(tandem_command, heel_strike);
  FIELD(tandem_command, supervisor_mode);
  printf("tandem_command sizeof %zu\n", sizeof(tandem_command));
  return 0;
}
