#include "tandem/core/types.hpp"

namespace tandem {

const char* fault_name(std::uint32_t bit) {
  switch (bit) {
    case kFaultNonFiniteInput: return "non_finite_input";
    case kFaultInputOutOfRange: return "input_out_of_range";
    case kFaultTimeNonMonotonic: return "time_non_monotonic";
    case kFaultStaleInput: return "stale_input";
    case kFaultInnovationGated: return "innovation_gated";
    case kFaultFilterReset: return "filter_reset";
    case kFaultHeelStrikeMissing: return "heel_strike_missing";
    case kFaultPeriodOutOfRange: return "period_out_of_range";
    case kFaultSpeedLimited: return "speed_limited";
    case kFaultLoadCellStuck: return "load_cell_stuck";
    case kFaultHipJump: return "hip_jump";
    case kFaultTorqueLimited: return "torque_limited";
    case kFaultSafeState: return "safe_state";
    case kFaultEstop: return "estop";
    case kFaultNonFiniteOutput: return "non_finite_output";
    case kFaultLimitViolation: return "limit_violation";
    case kFaultSensorFrozen: return "sensor_frozen";
    case kFaultSensorJump: return "sensor_jump";
    case kFaultAngleLimit: return "angle_limit";
    case kFaultVelocityLimit: return "velocity_limit";
    case kFaultTorqueRateLimited: return "torque_rate_limited";
    case kFaultThermalLimit: return "thermal_limit";
    case kFaultFallback: return "fallback";
    case kFaultReferenceLimited: return "reference_limited";
    case kFaultNotReady: return "not_ready";
    case kFaultActuator: return "actuator";
    case kFaultPeriodAssumed: return "period_assumed";
    default: return "unknown";
  }
}

}  // namespace tandem
